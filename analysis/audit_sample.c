/* analysis/audit_sample.c: the audit's build sample, a thinned copy of a
 * hierarchy (hs_audit_sample, audit.h). */
#include "audit.h"

hs_status hs_audit_sample(const hs_hier *h, uint32_t node_stride, uint32_t tri_stride,
                          hs_hier **out, hs_err *err) {
    *out = NULL;
    if (!node_stride) node_stride = 1;
    if (!tri_stride) tri_stride = 1;
    hs_hier *s = hs_trycalloc(1, sizeof *s);
    uint32_t *map = hs_trymalloc(((size_t)h->nnodes + 1) * sizeof *map);
    uint32_t *before = hs_trymalloc(((size_t)h->nnodes + 1) * sizeof *before);
    uint32_t *pre = hs_trymalloc(((size_t)h->ntris + 1) * sizeof *pre);
    if (!s || !map || !before || !pre) goto nomem;
    /* pre[t]: triangles kept before t */
    uint32_t owners = 0;
    for (uint32_t i = 0; i < h->nnodes; i++) {
        const hs_hnode *nd = &h->nodes[i];
        if (!nd->ndirect) continue;
        int keep_node = owners++ % node_stride == 0;
        for (uint32_t t = 0; t < nd->ndirect; t++)
            pre[nd->prim_first + t] = (uint32_t)(keep_node && t % tri_stride == 0);
    }
    uint32_t acc = 0;
    for (uint32_t t = 0; t < h->ntris; t++) {
        uint32_t k = pre[t];
        pre[t] = acc;
        acc += k;
    }
    pre[h->ntris] = acc;
#define kept(a, b) (pre[(b)] - pre[(a)])
    uint32_t nn = 0;
    for (uint32_t i = 0; i < h->nnodes; i++) {
        const hs_hnode *nd = &h->nodes[i];
        before[i] = nn;
        if (kept(nd->prim_first, nd->prim_first + nd->nprims))
            map[i] = nn++;
        else
            map[i] = HS_NONE;
    }
    before[h->nnodes] = nn;
    s->pruned_empty = h->pruned_empty;
    s->ntris = acc;
    s->nnodes = nn;
    s->tris = hs_trymalloc((size_t)s->ntris * sizeof *s->tris);
    s->nodes = hs_trycalloc(nn, sizeof *s->nodes);
    if (!s->tris || !s->nodes) goto nomem;
    for (uint32_t t = 0; t < h->ntris; t++)
        if (pre[t + 1] > pre[t]) s->tris[pre[t]] = h->tris[t];
    for (uint32_t i = 0; i < h->nnodes; i++) {
        if (map[i] == HS_NONE) continue;
        const hs_hnode *nd = &h->nodes[i];
        hs_hnode *m = &s->nodes[map[i]];
        *m = *nd;
        m->prim_first = pre[nd->prim_first];
        m->nprims = kept(nd->prim_first, nd->prim_first + nd->nprims);
        m->ndirect = kept(nd->prim_first, nd->prim_first + nd->ndirect);
        m->parent = nd->parent == HS_NONE ? HS_NONE : map[nd->parent];
        /* where its children start (for a node without any: where they
         * would, as hs_hier_from_scene numbers them) */
        m->child_first = nd->child_first <= h->nnodes ? before[nd->child_first] : nn;
        m->nchildren = 0;
        for (uint32_t c = 0; c < nd->nchildren; c++)
            m->nchildren += map[nd->child_first + c] != HS_NONE;
    }
    /* boxes bottom-up: children follow their parents */
    for (uint32_t i = nn; i-- > 0;) {
        hs_hnode *m = &s->nodes[i];
        hs_aabb b = hs_aabb_empty();
        for (uint32_t t = 0; t < m->ndirect; t++)
            b = hs_aabb_union(b, hs_tri_bounds(&s->tris[m->prim_first + t]));
        for (uint32_t c = 0; c < m->nchildren; c++)
            b = hs_aabb_union(b, s->nodes[m->child_first + c].box);
        m->box = b;
        uint32_t f = m->nchildren + m->ndirect;
        if (f > s->fanout_max) s->fanout_max = f;
        if (m->depth > s->depth_max) s->depth_max = m->depth;
    }
    for (uint32_t t = 0; t < s->ntris; t++)
        s->degenerate += (uint32_t)hs_tri_degenerate(&s->tris[t]);
    s->bounds = nn ? s->nodes[0].box : hs_aabb_empty();
#undef kept
    hs_free(map);
    hs_free(before);
    hs_free(pre);
    *out = s;
    return HS_OK;
nomem:
    hs_free(map);
    hs_free(before);
    hs_free(pre);
    hs_hier_free(s);
    return hs_fail(err, HS_ERR_NOMEM, "out of memory (audit sample)");
}
