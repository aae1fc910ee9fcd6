/* builders/bvh_sweep.c: the `bvh-sweep` BVH builder, the reference
 * quality: full-sweep SAH over primitive centroids (see bvh.h).
 *
 * The primitives' centroids are sorted once per axis (the SAH engine's
 * radix sort, hs_sah_sort, over one planar event per primitive and axis:
 * ties in primitive order). Each of the three orders is kept as an array
 * of (box, id) records, so a node's sweep reads its range sequentially. At
 * a node of m primitives every boundary of every axis' order is costed
 * (C_I + K_I (A_L N_L + A_R N_R) / A, sah.h, with the children's own
 * boxes: a right-to-left pass of suffix areas, then a left-to-right one),
 * the cheapest is taken unless a leaf (at most HS_BVH_MAX_LEAF primitives)
 * is no dearer, and the other two orders are partitioned stably down the
 * tree by a side mark per primitive: never re-sorted.
 * Counters: prims_touched n, sorted / sort_work (the three sorts), events
 * 2 m per axis per node (the two passes), candidates 3 (m - 1), sift m.
 * Complexity: O(n log n): the sorts, then O(m) per node, O(n) per level.
 * Memory: 3 x 32 n bytes of orders, 32 n of partition scratch, 8 n of
 * suffix areas, n side marks. Eager only (no lazy variant). */
#include <stdlib.h>
#include <string.h>

#include "accel_registry.h"
#include "bvh.h"
#include "sah_eval.h"

typedef struct srec {
    hs_aabb box;
    uint32_t id, pad;
} srec;

typedef struct sctx {
    hs_bvh *t;
    hs_sah sah;
    srec *ord[3], *tmp;
    double *ra;
    uint8_t *side;
    uint32_t *refs;
} sctx;

static hs_status rec(sctx *x, hs_bvh_node *n, size_t lo, size_t hi, unsigned depth, hs_counters *c,
                     hs_err *err) {
    size_t m = hi - lo;
    if (m <= 1 || depth >= x->t->max_depth) {
        for (size_t i = 0; i < m; i++) x->refs[i] = x->ord[0][lo + i].id;
        return hs__bvh_leaf(x->t, n, x->refs, (uint32_t)m, depth, c, err);
    }
    double area = hs_aabb_area(n->box), best = HUGE_VAL;
    int bk = -1;
    size_t br = 0;
    for (int k = 0; k < 3; k++) {
        const srec *o = x->ord[k];
        hs_aabb b = hs_aabb_empty();
        for (size_t i = hi - 1; i > lo; i--) {
            b = hs_aabb_union(b, o[i].box);
            x->ra[i] = hs_aabb_area(b);
        }
        b = hs_aabb_empty();
        for (size_t i = lo + 1; i < hi; i++) {
            b = hs_aabb_union(b, o[i - 1].box);
            double nl = (double)(i - lo);
            double cost = hs_sah_split(&x->sah, area, hs_aabb_area(b), x->ra[i], nl, (double)m - nl,
                                       0);
            if (cost < best) {
                best = cost;
                bk = k;
                br = i;
            }
        }
        HS_COUNT(c, events, 2 * m);
        HS_COUNT(c, candidates, m - 1);
    }
    if (m <= HS_BVH_MAX_LEAF && hs_sah_leaf(&x->sah, (double)m) <= best) {
        for (size_t i = 0; i < m; i++) x->refs[i] = x->ord[0][lo + i].id;
        return hs__bvh_leaf(x->t, n, x->refs, (uint32_t)m, depth, c, err);
    }
    HS_COUNT(c, sift, m);
    /* Sides from the chosen order, then the others partitioned stably. */
    for (size_t i = lo; i < hi; i++) x->side[x->ord[bk][i].id] = i >= br;
    for (int k = 0; k < 3; k++) {
        if (k == bk) continue;
        srec *o = x->ord[k];
        size_t l = lo, r = 0;
        for (size_t i = lo; i < hi; i++) {
            if (x->side[o[i].id])
                x->tmp[r++] = o[i];
            else
                o[l++] = o[i];
        }
        memcpy(o + l, x->tmp, r * sizeof *o);
    }
    hs_bvh_node *ch = hs__bvh_pair(x->t);
    if (!ch) return hs_fail(err, HS_ERR_NOMEM, "out of memory (BVH nodes)");
    memset(ch, 0, 2 * sizeof *ch);
    hs_aabb lb = hs_aabb_empty(), rb = hs_aabb_empty();
    for (size_t i = lo; i < br; i++) lb = hs_aabb_union(lb, x->ord[bk][i].box);
    for (size_t i = br; i < hi; i++) rb = hs_aabb_union(rb, x->ord[bk][i].box);
    ch[0].box = lb;
    ch[1].box = rb;
    ch[0].kind = ch[1].kind = HS_BVH_LEAF;
    hs__bvh_inner(x->t, n, bk, ch, depth, c);
    hs_status st = rec(x, &ch[0], lo, br, depth + 1, c, err);
    if (st != HS_OK) return st;
    return rec(x, &ch[1], br, hi, depth + 1, c, err);
}

static void sweep_defaults(const hs_accel_builder *b, hs_accel_params *p) {
    (void)b;
    p->max_depth = 0;
}

static void sctx_free(sctx *x) {
    for (int k = 0; k < 3; k++) free(x->ord[k]);
    free(x->tmp);
    free(x->ra);
    free(x->side);
    free(x->refs);
}

static hs_status sweep_build(const hs_accel_builder *b, const hs_hier *h,
                             const hs_accel_params *pin, hs_counters *c, hs_accel **out,
                             hs_err *err) {
    hs_accel_params p = *pin;
    *out = NULL;
    hs_status st = hs__bvh_check_params(b, h, &p, err);
    if (st != HS_OK) return st;
    if (p.lazy)
        return hs_fail(err, HS_ERR_INPUT,
                       "%s has no lazy variant (lazy BVH builders: bvh-binned, bvh-hier)", b->name);
    double t0 = hs_now();
    size_t n = h->ntris;
    sctx x;
    memset(&x, 0, sizeof x);
    x.sah = p.sah;
    x.t = hs__bvh_new(h, p.max_depth);
    hs_sah_event *ev = hs_trymalloc((n + 1) * sizeof *ev);
    hs_sah_scratch *scr = hs_sah_scratch_new();
    for (int k = 0; k < 3; k++) x.ord[k] = hs_trymalloc((n + 1) * sizeof(srec));
    x.tmp = hs_trymalloc((n + 1) * sizeof(srec));
    x.ra = hs_trymalloc((n + 1) * sizeof(double));
    x.side = hs_trymalloc(n + 1);
    x.refs = hs_trymalloc((n + 1) * sizeof(uint32_t));
    if (!x.t || !ev || !scr || !x.ord[0] || !x.ord[1] || !x.ord[2] || !x.tmp || !x.ra || !x.side ||
        !x.refs) {
        st = hs_fail(err, HS_ERR_NOMEM, "out of memory (%s)", b->name);
        goto fail;
    }
    srec *base = x.tmp; /* boxes by id, then reused as scratch */
    for (uint32_t i = 0; i < n; i++) {
        base[i].box = hs_tri_bounds(&h->tris[i]);
        base[i].id = i;
        base[i].pad = 0;
    }
    HS_COUNT(c, prims_touched, n);
    for (int k = 0; k < 3; k++) {
        for (uint32_t i = 0; i < n; i++) {
            float cen = 0.5f * (hs_vget(base[i].box.lo, k) + hs_vget(base[i].box.hi, k));
            ev[i] = hs_sah_event_make(cen, HS_EV_PLANAR, i);
        }
        st = hs_sah_sort(ev, n, 1, scr, c, err);
        if (st != HS_OK) goto fail;
        for (size_t i = 0; i < n; i++) x.ord[k][i] = base[hs_sah_event_id(ev[i])];
    }
    free(ev);
    ev = NULL;
    hs_sah_scratch_free(scr);
    scr = NULL;
    st = rec(&x, &x.t->root, 0, n, 0, c, err);
    if (st != HS_OK) goto fail;
    sctx_free(&x);
    x.t->build_seconds = hs_now() - t0;
    return hs__bvh_accel(x.t, b, &p, out, err);
fail:
    free(ev);
    hs_sah_scratch_free(scr);
    hs__bvh_free(x.t);
    sctx_free(&x);
    return st;
}

const hs_accel_builder hs__bvh_sweep_builder = {
    "bvh-sweep",         "bvh", "full-sweep SAH over centroids sorted once per axis (reference)",
    HS__BVH_OPTS_COMMON, 0,     sweep_defaults,
    sweep_build,         NULL};
