/* analysis/kd_dump.c: JSON dump of a k-d tree, walked through hs_accel. */
#define _POSIX_C_SOURCE 200809L
#include "kd_dump.h"
#include "scenes/outfile.h"

#include <stdio.h>
#include <string.h>

static void vec(FILE *f, hs_vec3 v) { fprintf(f, "[%.9g,%.9g,%.9g]", v.x, v.y, v.z); }

hs_status hs_kd_dump_json(const hs_accel *t, int triangles, const char *path, hs_err *err) {
    if (strcmp(hs_accel_structure(t), "kd") != 0)
        return hs_fail(err, HS_ERR_INPUT, "%s: the dump format holds k-d trees only (this is a %s)",
                       path, hs_accel_structure(t));
    const hs_accel_params *p = &t->params;
    /* Scratch first (no file is made when it cannot be had). */
    size_t cap = 2 * ((size_t)p->max_depth + 4), sp = 0;
    hs_accel_stats ts;
    hs_accel_stats_get(t, &ts);
    uint64_t total = ts.nodes + ts.unbuilt;
    hs_accel_node *stk = hs_trymalloc(cap * sizeof *stk);
    uint64_t *size = hs_trycalloc(total ? total : 1, sizeof(uint64_t));
    uint64_t *parent = hs_trymalloc((total ? total : 1) * sizeof(uint64_t));
    uint64_t *pstk = hs_trymalloc(cap * sizeof(uint64_t));
    hs_outfile out;
    hs_status st = stk && size && parent && pstk
                       ? hs_outfile_open(&out, path, err)
                       : hs_fail(err, HS_ERR_NOMEM, "%s: out of memory (%llu nodes)", path,
                                 (unsigned long long)total);
    if (st != HS_OK) {
        hs_free(stk);
        hs_free(size);
        hs_free(parent);
        hs_free(pstk);
        return st;
    }
    FILE *f = out.fp;
    fprintf(f, "{\"format\":\"hiersah-kdtree\",\"version\":1,\"method\":\"%s\",\"lazy\":%d,",
            hs_accel_name(t), p->lazy);
    fprintf(f, "\"sah\":{\"name\":\"%s\",\"c_i\":%.17g,\"k_i\":%.17g,\"empty_bonus\":%.17g},",
            p->sah.name ? p->sah.name : "", p->sah.c_i, p->sah.k_i, p->sah.empty_bonus);
    fprintf(f, "\"n\":%u,\"bounds\":[", t->hier->ntris);
    vec(f, t->bounds.lo);
    fputc(',', f);
    vec(f, t->bounds.hi);
    fprintf(f, "],\"nodes\":[\n");
    /* Preorder with explicit stack; a node's children get the next numbers
     * in the order they are written, so record each inner node's children
     * indices by counting subtree sizes first. Simpler: two passes. */
    hs_accel_node_info in;
    /* Pass 1: subtree sizes in preorder, stored in preorder. */
    uint64_t next = 0;
    stk[sp++] = hs_accel_root(t);
    pstk[0] = UINT64_MAX;
    st = HS_OK;
    while (sp && st == HS_OK) {
        hs_accel_node n = stk[--sp];
        uint64_t par = pstk[sp], me = next++;
        HS_CHECK(me < total);
        parent[me] = par;
        st = hs_accel_node_get(t, &n, &in, err);
        if (st == HS_OK && in.kind == HS_ACCEL_INNER) {
            HS_CHECK(in.nchildren == 2 && sp + 2 <= cap);
            pstk[sp] = me;
            stk[sp++] = in.child[1];
            pstk[sp] = me;
            stk[sp++] = in.child[0];
        }
    }
    for (uint64_t i = next; i-- > 0;) {
        size[i] += 1;
        if (parent[i] != UINT64_MAX) size[parent[i]] += size[i];
    }
    /* Pass 2: write. */
    sp = 0;
    next = 0;
    if (st == HS_OK) stk[sp++] = hs_accel_root(t);
    while (sp && st == HS_OK) {
        hs_accel_node n = stk[--sp];
        uint64_t me = next++;
        st = hs_accel_node_get(t, &n, &in, err);
        if (st != HS_OK) break;
        if (me) fputs(",\n", f);
        int axis;
        float split;
        if (in.kind == HS_ACCEL_INNER && hs_accel_kd_split(t, &n, &axis, &split)) {
            uint64_t below = me + 1, above = me + 1 + size[me + 1];
            fprintf(f, "{\"axis\":%d,\"split\":%.9g,\"below\":%llu,\"above\":%llu}", axis, split,
                    (unsigned long long)below, (unsigned long long)above);
            stk[sp++] = in.child[1];
            stk[sp++] = in.child[0];
        } else if (in.kind == HS_ACCEL_LEAF) {
            fprintf(f, "{\"leaf\":[");
            for (uint32_t i = 0; i < in.nprims; i++) fprintf(f, "%s%u", i ? "," : "", in.prims[i]);
            fprintf(f, "]}");
        } else {
            fprintf(f, "{\"unbuilt\":true}");
        }
    }
    fprintf(f, "\n]");
    hs_free(stk);
    hs_free(pstk);
    hs_free(size);
    hs_free(parent);
    if (st != HS_OK) {
        hs_outfile_abort(&out);
        return st;
    }
    if (triangles) {
        fprintf(f, ",\"triangles\":[\n");
        for (uint32_t i = 0; i < t->hier->ntris; i++) {
            const hs_tri *tr = &t->hier->tris[i];
            fprintf(f, "%s[%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g]", i ? ",\n" : "",
                    tr->v[0].x, tr->v[0].y, tr->v[0].z, tr->v[1].x, tr->v[1].y, tr->v[1].z,
                    tr->v[2].x, tr->v[2].y, tr->v[2].z);
        }
        fprintf(f, "\n]");
    }
    fprintf(f, "}\n");
    return hs_outfile_commit(&out, err); /* reports ferror and flush errors */
}
