/* analysis/metrics.c: C_SAM, q, tree shape and measured ray cost of any
 * acceleration structure (walked through hs_accel); JSON and text output
 * (see metrics.h). */
#include "metrics.h"
#include "json_out.h"

#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ==== the tree walk =================================================== */

/* One depth-first walk gathers what every SAH set needs: C_SAM is linear in
 * (C_I, K_I), C_SAM = C_I * sum_inner P(node) + K_I * sum_leaf P(leaf) N,
 * where P is the product of the child/parent area ratios down the path. */
typedef struct walk_out {
    double inner_prob, leaf_ref_prob, unbuilt_prob;
    double leaf_prob, leaf_depth_prob;
    uint64_t nodes, inner, leaves, empty, unbuilt, refs, distinct, leaf_max, depth_sum;
    uint32_t depth_max;
    uint64_t hist[HS_METRICS_HIST];
} walk_out;

typedef struct item {
    hs_accel_node n; /* handle, region (vox) and depth */
    double prob;
} item;

static int hist_bucket(uint64_t n) {
    int b = 0;
    while (n) {
        b++;
        n >>= 1;
    }
    return b < HS_METRICS_HIST ? b : HS_METRICS_HIST - 1;
}

static hs_status walk(const hs_accel *t, int want_distinct, walk_out *o, hs_err *err) {
    memset(o, 0, sizeof *o);
    if (!t || !t->hier) return hs_fail(err, HS_ERR_INPUT, "no tree");
    const uint64_t np = t->hier->ntris;
    uint8_t *seen = NULL;
    if (want_distinct) {
        seen = hs_trycalloc((size_t)(np / 8 + 1), 1);
        if (!seen) return hs_fail(err, HS_ERR_NOMEM, "out of memory (metrics)");
    }
    hs_accel_stats ts;
    hs_accel_stats_get(t, &ts);
    size_t cap = (size_t)t->params.max_depth + (size_t)ts.depth_max + 16, sp = 0;
    item *stk = hs_trymalloc(cap * sizeof *stk);
    if (!stk) {
        hs_free(seen);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (metrics)");
    }
    hs_status st = HS_OK;
    hs_accel_node_info in;
    stk[sp++] = (item){hs_accel_root(t), 1.0};
    while (sp) {
        item it = stk[--sp];
        st = hs_accel_node_get(t, &it.n, &in, err);
        if (st != HS_OK) goto out;
        const uint32_t depth = it.n.depth;
        if (in.kind == HS_ACCEL_UNBUILT) {
            o->unbuilt++;
            o->unbuilt_prob += it.prob;
            continue;
        }
        o->nodes++;
        if (in.kind == HS_ACCEL_LEAF) {
            uint64_t cnt = in.nprims;
            o->leaves++;
            o->refs += cnt;
            o->empty += cnt == 0;
            if (cnt > o->leaf_max) o->leaf_max = cnt;
            o->hist[hist_bucket(cnt)]++;
            o->leaf_ref_prob += it.prob * (double)cnt;
            o->leaf_prob += it.prob;
            o->leaf_depth_prob += it.prob * depth;
            o->depth_sum += depth;
            if (depth > o->depth_max) o->depth_max = depth;
            for (uint64_t i = 0; i < cnt; i++) {
                uint32_t r = in.prims[i];
                if (r >= np) {
                    st = hs_fail(err, HS_ERR_INTERNAL,
                                 "leaf at depth %u references primitive %u of %" PRIu64, depth, r,
                                 np);
                    goto out;
                }
                if (seen && !(seen[r >> 3] & (1u << (r & 7)))) {
                    seen[r >> 3] |= (uint8_t)(1u << (r & 7));
                    o->distinct++;
                }
            }
            continue;
        }
        o->inner++;
        o->inner_prob += it.prob;
        /* A child's probability is its region's area over the parent's;
         * a zero-area region shares it equally (hs_sah_split). */
        double a = hs_aabb_area(it.n.bounds);
        if (sp + in.nchildren > cap) {
            size_t nc = 2 * cap + in.nchildren;
            item *ns = hs_tryrealloc(stk, nc * sizeof *stk);
            if (!ns) {
                st = hs_fail(err, HS_ERR_NOMEM, "out of memory (metrics)");
                goto out;
            }
            stk = ns;
            cap = nc;
        }
        for (uint32_t k = in.nchildren; k-- > 0;) {
            double pk = a > 0 ? hs_aabb_area(in.child[k].bounds) / a : 1.0 / in.nchildren;
            stk[sp++] = (item){in.child[k], it.prob * pk};
        }
    }
out:
    hs_free(stk);
    hs_free(seen);
    return st;
}

double hs_quality(double c_sam, double k_i, double n, double fanout) {
    if (!(n >= 2) || !(fanout >= 2) || !(k_i > 0) || !(c_sam > 0) || !isfinite(c_sam) ||
        !isfinite(fanout))
        return NAN;
    /* q = (C_SAM / K_I / (F n))^(1 / log_F n), log_F n = ln n / ln F. */
    return exp(log(c_sam / k_i / (fanout * n)) * log(fanout) / log(n));
}

static void cost_from(const walk_out *o, const hs_sah *s, uint64_t n, hs_kd_cost *c) {
    memset(c, 0, sizeof *c);
    c->sah = *s;
    c->inner_part = s->c_i * o->inner_prob;
    c->leaf_part = s->k_i * o->leaf_ref_prob;
    c->c_sam = c->inner_part + c->leaf_part;
    uint64_t full = o->leaves - o->empty;
    c->c_leaf = full ? s->k_i * (double)o->refs / (double)full : 0.0;
    c->q = o->unbuilt ? NAN : hs_quality(c->c_sam, s->k_i, (double)n, 2.0);
}

hs_status hs_metrics_cost(const hs_accel *t, const hs_sah *s, hs_kd_cost *out, hs_err *err) {
    walk_out o;
    hs_status st = walk(t, 0, &o, err);
    if (st != HS_OK) return st;
    cost_from(&o, s, t->hier->ntris, out);
    return HS_OK;
}

hs_status hs_metrics_get(const hs_accel *t, hs_kd_metrics *m, hs_err *err) {
    walk_out o;
    hs_status st = walk(t, 1, &o, err);
    if (st != HS_OK) return st;
    memset(m, 0, sizeof *m);
    uint64_t n = t->hier->ntris;
    m->prims = n;
    m->nodes = o.nodes;
    m->inner = o.inner;
    m->leaves = o.leaves;
    m->empty_leaves = o.empty;
    m->unbuilt = o.unbuilt;
    m->refs = o.refs;
    m->distinct = o.distinct;
    m->leaf_max = o.leaf_max;
    m->depth_max = o.depth_max;
    m->depth_mean = o.leaves ? (double)o.depth_sum / (double)o.leaves : 0.0;
    m->depth_mean_sa = o.leaf_prob > 0 ? o.leaf_depth_prob / o.leaf_prob : 0.0;
    m->refs_per_prim = n ? (double)o.refs / (double)n : 0.0;
    m->refs_per_leaf = o.leaves > o.empty ? (double)o.refs / (double)(o.leaves - o.empty) : 0.0;
    m->unbuilt_prob = o.unbuilt_prob;
    memcpy(m->leaf_hist, o.hist, sizeof o.hist);
    m->complete = o.unbuilt == 0;
    hs_sah d = hs_sah_default(), p = hs_sah_pbrt();
    cost_from(&o, &t->params.sah, n, &m->cost_tree);
    cost_from(&o, &d, n, &m->cost_default);
    cost_from(&o, &p, n, &m->cost_pbrt);
    return HS_OK;
}

hs_status hs_metrics_rays(hs_accel *t, const hs_view *v, uint32_t w, uint32_t h, unsigned threads,
                          hs_ray_metrics *r, hs_counters *ctr, hs_err *err) {
    hs_trace_stats s;
    hs_accel_stats before, after;
    hs_accel_stats_get(t, &before);
    hs_status st = hs_view_trace(t, v, w, h, threads, NULL, NULL, ctr, &s, err);
    if (st != HS_OK) return st;
    hs_accel_stats_get(t, &after);
    memset(r, 0, sizeof *r);
    r->view = v->name;
    r->width = w;
    r->height = h;
    r->rays = s.rays;
    r->hits = s.hits;
    r->nodes_per_ray = s.rays ? (double)s.nodes_visited / (double)s.rays : 0.0;
    r->tris_per_ray = s.rays ? (double)s.tris_tested / (double)s.rays : 0.0;
    r->cost_per_ray = r->nodes_per_ray + r->tris_per_ray;
    r->cost_max = s.cost_max;
    r->rays_per_s = s.rays_per_s;
    r->threads = s.threads;
    r->expansions = after.nodes - before.nodes;
    return HS_OK;
}

/* ==== output ========================================================== */

static void jcost(FILE *f, const hs_kd_cost *c) {
    fputs("{\"sah\":{\"name\":", f);
    hs_json_str_or_null(f, c->sah.name);
    fputs(",\"c_i\":", f);
    hs_json_num(f, c->sah.c_i);
    fputs(",\"k_i\":", f);
    hs_json_num(f, c->sah.k_i);
    fputs(",\"empty_bonus\":", f);
    hs_json_num(f, c->sah.empty_bonus);
    fputs("},\"c_sam\":", f);
    hs_json_num(f, c->c_sam);
    fputs(",\"c_sam_inner\":", f);
    hs_json_num(f, c->inner_part);
    fputs(",\"c_sam_leaves\":", f);
    hs_json_num(f, c->leaf_part);
    fputs(",\"c_leaf\":", f);
    hs_json_num(f, c->c_leaf);
    fputs(",\"q\":", f);
    hs_json_num(f, c->q);
    fputc('}', f);
}

void hs_kd_metrics_json(const hs_kd_metrics *m, const hs_ray_metrics *r, FILE *f) {
    fprintf(f,
            "{\"format\":\"hiersah-kdmetrics\",\"version\":1,\"prims\":%" PRIu64
            ",\"nodes\":%" PRIu64 ",\"inner\":%" PRIu64 ",\"leaves\":%" PRIu64
            ",\"empty_leaves\":%" PRIu64 ",\"unbuilt\":%" PRIu64 ",\"refs\":%" PRIu64
            ",\"distinct\":%" PRIu64 ",\"leaf_max\":%" PRIu64 ",\"depth_max\":%u",
            m->prims, m->nodes, m->inner, m->leaves, m->empty_leaves, m->unbuilt, m->refs,
            m->distinct, m->leaf_max, m->depth_max);
    fputs(",\"depth_mean\":", f);
    hs_json_num(f, m->depth_mean);
    fputs(",\"depth_mean_sa\":", f);
    hs_json_num(f, m->depth_mean_sa);
    fputs(",\"refs_per_prim\":", f);
    hs_json_num(f, m->refs_per_prim);
    fputs(",\"refs_per_leaf\":", f);
    hs_json_num(f, m->refs_per_leaf);
    fputs(",\"unbuilt_prob\":", f);
    hs_json_num(f, m->unbuilt_prob);
    fprintf(f, ",\"complete\":%s", m->complete ? "true" : "false");
    /* Histogram up to the last non-empty bucket. */
    int last = 0;
    for (int i = 0; i < HS_METRICS_HIST; i++)
        if (m->leaf_hist[i]) last = i;
    fputs(",\"leaf_hist\":[", f);
    for (int i = 0; i <= last; i++) fprintf(f, "%s%" PRIu64, i ? "," : "", m->leaf_hist[i]);
    fputs("],\"cost\":{\"tree\":", f);
    jcost(f, &m->cost_tree);
    fputs(",\"default\":", f);
    jcost(f, &m->cost_default);
    fputs(",\"pbrt\":", f);
    jcost(f, &m->cost_pbrt);
    fputs("},\"rays\":", f);
    if (!r) {
        fputs("null}", f);
        return;
    }
    fputs("{\"view\":", f);
    hs_json_str_or_null(f, r->view);
    fprintf(f, ",\"width\":%u,\"height\":%u,\"rays\":%" PRIu64 ",\"hits\":%" PRIu64, r->width,
            r->height, r->rays, r->hits);
    fputs(",\"nodes_per_ray\":", f);
    hs_json_num(f, r->nodes_per_ray);
    fputs(",\"tris_per_ray\":", f);
    hs_json_num(f, r->tris_per_ray);
    fputs(",\"cost_per_ray\":", f);
    hs_json_num(f, r->cost_per_ray);
    fprintf(f, ",\"cost_max\":%" PRIu64 ",\"expansions\":%" PRIu64 ",\"threads\":%u", r->cost_max,
            r->expansions, r->threads);
    fputs(",\"rays_per_s\":", f);
    hs_json_num(f, r->rays_per_s);
    fputs("}}", f);
}

void hs_kd_metrics_print(const hs_kd_metrics *m, const hs_ray_metrics *r, FILE *f, int indent) {
#define LINE(name, fmt, ...) fprintf(f, "%*s%-16s " fmt "\n", indent, "", name, __VA_ARGS__)
    LINE("prims", "%" PRIu64, m->prims);
    LINE("nodes", "%" PRIu64 " (%" PRIu64 " inner, %" PRIu64 " leaves, %" PRIu64 " empty)",
         m->nodes, m->inner, m->leaves, m->empty_leaves);
    if (!m->complete)
        LINE("unbuilt", "%" PRIu64 " nodes, SA mass %.4g (costs below: built part only)",
             m->unbuilt, m->unbuilt_prob);
    LINE("refs", "%" PRIu64 " (%.3f per prim, %.3f per non-empty leaf, max %" PRIu64 ")", m->refs,
         m->refs_per_prim, m->refs_per_leaf, m->leaf_max);
    LINE("distinct", "%" PRIu64, m->distinct);
    LINE("depth", "max %u, mean %.2f, SA-weighted mean %.2f", m->depth_max, m->depth_mean,
         m->depth_mean_sa);
    const hs_kd_cost *cs[3] = {&m->cost_tree, &m->cost_default, &m->cost_pbrt};
    const char *lab[3] = {"cost (tree)", "cost (default)", "cost (pbrt)"};
    for (int i = 0; i < 3; i++)
        LINE(lab[i],
             "C_SAM %.6g (inner %.6g, leaves %.6g), mean leaf %.4g, q %.4f  [%s C_I %g K_I %g]",
             cs[i]->c_sam, cs[i]->inner_part, cs[i]->leaf_part, cs[i]->c_leaf, cs[i]->q,
             cs[i]->sah.name ? cs[i]->sah.name : "?", cs[i]->sah.c_i, cs[i]->sah.k_i);
    if (r)
        LINE("rays",
             "%s %ux%u: %" PRIu64 " rays, %" PRIu64 " hits, %.2f nodes + %.2f tris per ray "
             "(max %" PRIu64 "), %.3g rays/s on %u threads",
             r->view ? r->view : "(view)", r->width, r->height, r->rays, r->hits, r->nodes_per_ray,
             r->tris_per_ray, r->cost_max, r->rays_per_s, r->threads);
#undef LINE
}
