/* analysis/kd_dump.c: JSON dump of a k-d tree. */
#define _POSIX_C_SOURCE 200809L
#include "kd_dump.h"
#include "scenes/outfile.h"

#include <stdio.h>

static void vec(FILE *f, hs_vec3 v) { fprintf(f, "[%.9g,%.9g,%.9g]", v.x, v.y, v.z); }

hs_status hs_kd_dump_json(const hs_kd_tree *t, int triangles, const char *path,
                          hs_err *err) {
    hs_outfile out;
    hs_status st = hs_outfile_open(&out, path, err);
    if (st != HS_OK) return st;
    FILE *f = out.fp;
    const hs_kd_params *p = &t->params;
    fprintf(f, "{\"format\":\"hiersah-kdtree\",\"version\":1,\"method\":\"%s\",\"lazy\":%d,",
            hs_kd_method_name(p->method), p->lazy);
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
    size_t cap = 2 * ((size_t)p->max_depth + 4), sp = 0;
    const hs_kd_node **stk = hs_xmalloc(cap * sizeof *stk);
    /* Pass 1: subtree sizes in preorder, stored in preorder. */
    uint64_t total = t->nodes + t->unbuilt;
    uint64_t *size = hs_xcalloc(total ? total : 1, sizeof(uint64_t));
    uint64_t *parent = hs_xmalloc((total ? total : 1) * sizeof(uint64_t));
    uint64_t next = 0;
    stk[sp++] = t->root;
    uint64_t *pstk = hs_xmalloc(cap * sizeof(uint64_t));
    pstk[0] = UINT64_MAX;
    while (sp) {
        const hs_kd_node *n = stk[--sp];
        uint64_t par = pstk[sp], me = next++;
        HS_CHECK(me < total);
        parent[me] = par;
        uint32_t k = hs_kd_kind(n);
        if (k < 3) {
            pstk[sp] = me;
            stk[sp++] = &n->p.child[1];
            pstk[sp] = me;
            stk[sp++] = &n->p.child[0];
        }
    }
    for (uint64_t i = next; i-- > 0;) {
        size[i] += 1;
        if (parent[i] != UINT64_MAX) size[parent[i]] += size[i];
    }
    /* Pass 2: write. */
    sp = 0;
    next = 0;
    stk[sp++] = t->root;
    while (sp) {
        const hs_kd_node *n = stk[--sp];
        uint64_t me = next++;
        uint32_t k = hs_kd_kind(n);
        if (me) fputs(",\n", f);
        if (k < 3) {
            uint64_t below = me + 1, above = me + 1 + size[me + 1];
            fprintf(f, "{\"axis\":%u,\"split\":%.9g,\"below\":%llu,\"above\":%llu}", k,
                    n->u.split, (unsigned long long)below, (unsigned long long)above);
            stk[sp++] = &n->p.child[1];
            stk[sp++] = &n->p.child[0];
        } else if (k == HS_KD_LEAF) {
            fprintf(f, "{\"leaf\":[");
            for (uint32_t i = 0; i < n->u.count; i++)
                fprintf(f, "%s%u", i ? "," : "", n->p.refs[i]);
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
