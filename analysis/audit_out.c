/* analysis/audit_out.c: the audit report for people (hs_audit_print) and
 * as one JSON object (hs_audit_json); audit.h. */
#include "audit.h"

#include "analysis/json_out.h"

static const char *kind_name(unsigned k) {
    return k == HS_HNODE_MESH ? "mesh" : k == HS_HNODE_GROUP ? "group" : "node";
}

static void print_list(const char *title, const hs_audit_node *l, unsigned n, FILE *f) {
    fprintf(f, "\n%s\n  %-8s %8s %8s %9s %7s %7s %7s  %s\n", title, "value", "fanout", "children",
            "triangles", "self%", "sub%", "overlap", "node (path)");
    for (unsigned i = 0; i < n && l[i].value > 0; i++) {
        const hs_audit_node *e = &l[i];
        fprintf(f, "  %-8.6g %8u %8u %9u %7.2f %7.2f %7.2f  %s\n", e->value, e->fanout,
                e->nchildren, e->nprims, 100 * e->self_share, 100 * e->sub_share, e->overlap,
                e->path);
        if (e->note[0]) fprintf(f, "  %8s %s\n", "", e->note);
    }
}

void hs_audit_print(const hs_audit *a, const char *input, FILE *f) {
    fprintf(f, "audit of %s: %s%s\n", input ? input : "(scene)", a->good ? "GOOD" : "BAD",
            a->borderline ? " (borderline)" : "");
    fprintf(f, "  %s\n", a->reason);
    fprintf(f, "\nhierarchy\n");
    fprintf(f,
            "  triangles           %u\n  nodes               %u (%u with children or "
            "triangles)\n",
            a->n, a->nodes, a->inner);
    fprintf(f, "  depth               %u\n  F_I                 %u (mean fanout %.2f)\n",
            a->depth_max, a->fanout_max, a->fanout_mean);
    fprintf(f, "  C_SAM               %.2f primitive tests (%s set)\n",
            a->cost.c_sam / a->cost.sah.k_i, a->cost.sah.name);
    fprintf(f, "  q (F = F_I)         %.4f   (assumption 1 as the paper states it)\n", a->cost.q);
    fprintf(f, "  q_binary (F = 2)    %.4f   (one leaf over n: %.4f)\n", a->cost.q_binary,
            a->q_one_leaf);
    fprintf(f, "  flattest node       %.1f%% of the triangles below one fanout\n",
            100 * a->flat_share);
    fprintf(f, "  fanout              ");
    for (int k = 0; k < HS_HIER_HIST; k++)
        if (a->fanout_hist[k]) {
            if (k == 0)
                fprintf(f, " 1:%llu", (unsigned long long)a->fanout_hist[k]);
            else
                fprintf(f, " %u-%u:%llu", 1u << k, (2u << k) - 1,
                        (unsigned long long)a->fanout_hist[k]);
        }
    fprintf(f, "\n  fanout-1 chains     %u nodes, longest %u\n", a->chain_nodes, a->chain_max);
    fprintf(f,
            "  sibling overlap     %u nodes with 2+ child nodes: mean %.2f, weighted %.2f, "
            "max %.2f\n",
            a->overlap_nodes, a->overlap_mean, a->overlap_weighted, a->overlap_max);
    fprintf(f, "  degenerate          %u zero-area, %u non-finite\n", a->degenerate, a->non_finite);
    fprintf(f, "  duplicates          %llu triangles equal to another\n",
            (unsigned long long)a->duplicates);
    print_list("worst subtrees by own share of C_SAM (value = share)", a->by_cost, a->nworst, f);
    print_list("largest fanout (value = fanout)", a->by_fanout, a->nworst, f);
    print_list("most sibling overlap (value = sum child SA / SA)", a->by_overlap, a->nworst, f);
    if (a->built) {
        fprintf(f, "\nmeasured build (%u triangles%s)\n", a->build_tris,
                a->build_tris < a->n ? ", a sample" : "");
        fprintf(f, "  %-10s %8s %12s %14s %9s %6s\n", "builder", "q", "C_SAM", "work", "seconds",
                "net");
        const hs_audit_build *b[2] = {&a->hier, &a->soup};
        for (int i = 0; i < 2; i++)
            fprintf(f, "  %-10s %8.4f %12.2f %14llu %9.3f %6llu\n", b[i]->builder, b[i]->q,
                    b[i]->c_sam, (unsigned long long)b[i]->work, b[i]->seconds,
                    (unsigned long long)b[i]->fallbacks);
        fprintf(f,
                "  q' - q_soup %+.4f (limit %+.4f), C_SAM ratio %.3f, work ratio %.3f (limit "
                "%.2f)\n",
                a->dq, a->opts.dq_max, a->c_sam_ratio, a->work_ratio, a->opts.work_max);
    }
    fprintf(f, "\nwhat would fix it\n");
    if (!a->nfix) fprintf(f, "  nothing found\n");
    for (unsigned i = 0; i < a->nfix; i++) fprintf(f, "  - %s\n", a->fix[i]);
    fprintf(f, "\ntime %.2f s (builds %.2f s)\n", a->seconds, a->seconds_build);
}

static void json_list(const char *key, const hs_audit_node *l, unsigned n, FILE *f) {
    fprintf(f, ",\"%s\":[", key);
    for (unsigned i = 0, k = 0; i < n && l[i].value > 0; i++, k++) {
        const hs_audit_node *e = &l[i];
        fprintf(f, "%s{\"node\":%u,\"name\":", k ? "," : "", e->node);
        hs_json_str(f, e->name);
        fprintf(f, ",\"path\":");
        hs_json_str(f, e->path);
        fprintf(f, ",\"kind\":\"%s\",\"value\":", kind_name(e->kind));
        hs_json_num(f, e->value);
        fprintf(f,
                ",\"fanout\":%u,\"children\":%u,\"direct\":%u,\"triangles\":%u,\"depth\":%u,"
                "\"self_share\":",
                e->fanout, e->nchildren, e->ndirect, e->nprims, e->depth);
        hs_json_num(f, e->self_share);
        fprintf(f, ",\"sub_share\":");
        hs_json_num(f, e->sub_share);
        fprintf(f, ",\"overlap\":");
        hs_json_num(f, e->overlap);
        fprintf(f, ",\"note\":");
        hs_json_str_or_null(f, e->note[0] ? e->note : NULL);
        fputc('}', f);
    }
    fputc(']', f);
}

static void json_build(const char *key, const hs_audit_build *b, FILE *f) {
    fprintf(f, ",\"%s\":{\"builder\":", key);
    hs_json_str(f, b->builder);
    fprintf(f, ",\"q\":");
    hs_json_num(f, b->q);
    fprintf(f, ",\"c_sam\":");
    hs_json_num(f, b->c_sam);
    fprintf(f, ",\"work\":%llu,\"nodes\":%llu,\"fallbacks\":%llu,\"cut_max\":%llu,\"seconds\":",
            (unsigned long long)b->work, (unsigned long long)b->nodes,
            (unsigned long long)b->fallbacks, (unsigned long long)b->cut_max);
    hs_json_num(f, b->seconds);
    fputc('}', f);
}

#define JNUM(k, v)                 \
    do {                           \
        fprintf(f, ",\"" k "\":"); \
        hs_json_num(f, (v));       \
    } while (0)

void hs_audit_json(const hs_audit *a, const char *input, FILE *f) {
    fprintf(f, "{\"audit\":");
    hs_json_str(f, input);
    fprintf(f, ",\"verdict\":\"%s\",\"good\":%s,\"predicted_good\":%s,\"measured_good\":",
            a->good ? "good" : "bad", a->good ? "true" : "false",
            a->predicted_good ? "true" : "false");
    fprintf(f, "%s,\"agree\":%s,\"borderline\":%s,\"reason\":",
            a->built ? (a->measured_good ? "true" : "false") : "null", a->agree ? "true" : "false",
            a->borderline ? "true" : "false");
    hs_json_str(f, a->reason);
    fprintf(f, ",\"n\":%u,\"nodes\":%u,\"inner\":%u,\"depth\":%u,\"f_i\":%u,\"sah\":", a->n,
            a->nodes, a->inner, a->depth_max, a->fanout_max);
    hs_json_str(f, a->cost.sah.name);
    JNUM("c_sam", a->cost.c_sam / a->cost.sah.k_i);
    JNUM("q", a->cost.q);
    JNUM("q_binary", a->cost.q_binary);
    JNUM("q_one_leaf", a->q_one_leaf);
    JNUM("fanout_mean", a->fanout_mean);
    JNUM("flat_share", a->flat_share);
    fprintf(f, ",\"fanout_hist\":[");
    int last = 0;
    for (int k = 0; k < HS_HIER_HIST; k++)
        if (a->fanout_hist[k]) last = k;
    for (int k = 0; k <= last; k++)
        fprintf(f, "%s%llu", k ? "," : "", (unsigned long long)a->fanout_hist[k]);
    fprintf(f, "],\"chain_nodes\":%u,\"chain_max\":%u,\"overlap_nodes\":%u", a->chain_nodes,
            a->chain_max, a->overlap_nodes);
    JNUM("overlap_mean", a->overlap_mean);
    JNUM("overlap_weighted", a->overlap_weighted);
    JNUM("overlap_max", a->overlap_max);
    fprintf(f, ",\"degenerate\":%u,\"non_finite\":%u,\"duplicates\":%llu", a->degenerate,
            a->non_finite, (unsigned long long)a->duplicates);
    json_list("worst_cost", a->by_cost, a->nworst, f);
    json_list("worst_fanout", a->by_fanout, a->nworst, f);
    json_list("worst_overlap", a->by_overlap, a->nworst, f);
    if (a->built) {
        fprintf(f, ",\"build\":{\"triangles\":%u,\"node_stride\":%u,\"tri_stride\":%u",
                a->build_tris, a->build_node_stride, a->build_stride);
        json_build("hier", &a->hier, f);
        json_build("soup", &a->soup, f);
        JNUM("dq", a->dq);
        JNUM("c_sam_ratio", a->c_sam_ratio);
        JNUM("work_ratio", a->work_ratio);
        fputc('}', f);
    } else {
        fprintf(f, ",\"build\":null");
    }
    fprintf(f, ",\"limits\":{\"dq_max\":");
    hs_json_num(f, a->opts.dq_max);
    JNUM("work_max", a->opts.work_max);
    JNUM("q_margin", a->opts.q_margin);
    JNUM("flat_max", a->opts.flat_max);
    fprintf(f, "},\"fixes\":[");
    for (unsigned i = 0; i < a->nfix; i++) {
        if (i) fputc(',', f);
        hs_json_str(f, a->fix[i]);
    }
    fprintf(f, "]");
    JNUM("seconds", a->seconds);
    JNUM("seconds_build", a->seconds_build);
    fputc('}', f);
}
