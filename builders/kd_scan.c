/* builders/kd_scan.c: the `scan` k-d method: sampled SAH over primitive
 * soup (Hunt, Mark & Stoll 2006), no hierarchy.
 *
 * Per-node state: the node's primitives, each with its triangle bounds
 * clipped to the node's voxel (boxes are clipped, triangles are not).
 * decide() costs planes with hs_sah_scan (weights 1; the exact sweep for
 * small nodes), classifies every primitive (sift) and gives each child a
 * fresh list. The root list is made at init by reading every triangle, so a
 * lazy scan build touches all n primitives before its first split (the
 * paper's point in section 6): prims_touched = n after init.
 * Complexity: O(n) per tree level, O(n log n) in all. Memory: a state is
 * 32 bytes per primitive reference (hs_wbox), freed once decided.
 * Failure: decide() leaves its state intact when it fails (HS_ERR_NOMEM), so
 * a lazy node simply stays unbuilt. */
#include "kd_build.h"
#include "sah_eval.h"

typedef struct sstate {
    uint32_t n;
    hs_wbox el[]; /* id = primitive index, weight = 1 */
} sstate;

typedef struct sctx {
    hs_kd_tree *t;
    hs_sah_scratch *scr;
} sctx;

static sstate *state_new(uint32_t n) {
    sstate *s = hs_trymalloc(sizeof(sstate) + (size_t)n * sizeof(hs_wbox));
    if (s) s->n = n;
    return s;
}

static void fini(void *vctx) {
    sctx *x = vctx;
    if (!x) return;
    hs_sah_scratch_free(x->scr);
    hs_free(x);
}

static hs_status init(hs_kd_tree *t, hs_counters *c, void **ctx, void **root,
                      hs_err *err) {
    *ctx = NULL;
    *root = NULL;
    const hs_hier *h = t->hier;
    if (h->ntris >= HS_SAH_MAX_IDS)
        return hs_fail(err, HS_ERR_LIMIT, "scan builder: %u primitives (limit %u)",
                       h->ntris, HS_SAH_MAX_IDS - 1);
    sctx *x = hs_trycalloc(1, sizeof *x);
    sstate *s = x ? state_new(h->ntris) : NULL;
    if (x) x->scr = hs_sah_scratch_new();
    if (!x || !s || !x->scr) {
        hs_free(s);
        fini(x);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (scan root, %u primitives)",
                       h->ntris);
    }
    x->t = t;
    uint32_t k = 0;
    for (uint32_t i = 0; i < h->ntris; i++) {
        hs_aabb b = hs_aabb_intersect(hs_tri_bounds(&h->tris[i]), t->bounds);
        if (hs_aabb_is_empty(b)) continue; /* cannot happen: bounds cover all */
        s->el[k].box = b;
        s->el[k].weight = 1;
        s->el[k].id = i;
        k++;
    }
    s->n = k;
    HS_COUNT(c, prims_touched, h->ntris);
    *ctx = x;
    *root = s;
    return HS_OK;
}

static hs_status make_leaf(sctx *x, sstate *s, hs_kd_decision *out, hs_err *err) {
    uint32_t *refs = NULL;
    if (s->n) {
        refs = hs__kd_refs(x->t, s->n);
        if (!refs) return hs_fail(err, HS_ERR_NOMEM, "out of memory (leaf of %u)", s->n);
        for (uint32_t i = 0; i < s->n; i++) refs[i] = s->el[i].id;
    }
    out->leaf = 1;
    out->refs = refs;
    out->nrefs = s->n;
    hs_free(s);
    return HS_OK;
}

static hs_status decide(void *vctx, void *vst, hs_aabb vox, unsigned depth,
                        hs_counters *c, hs_kd_decision *out, hs_err *err) {
    sctx *x = vctx;
    sstate *s = vst;
    const hs_kd_params *p = &x->t->params;
    if (depth >= p->max_depth || s->n == 0) return make_leaf(x, s, out, err);
    hs_split sp;
    hs_status st = hs_sah_scan(s->el, s->n, vox, &p->sah, p->scan_samples, x->scr, c,
                               &sp, err);
    if (st != HS_OK) return st;
    HS_COUNT_MAX(c, node_candidates_max, sp.candidates);
    if (!sp.found || !(sp.cost < hs_sah_leaf(&p->sah, (double)s->n)))
        return make_leaf(x, s, out, err);

    uint32_t nb = 0, na = 0;
    for (uint32_t i = 0; i < s->n; i++) {
        int side = hs_sah_side(&s->el[i].box, sp.axis, sp.pos, sp.planar_below);
        nb += (side & HS_SIDE_BELOW) != 0;
        na += (side & HS_SIDE_ABOVE) != 0;
    }
    HS_COUNT(c, sift, s->n);
    HS_COUNT_MAX(c, node_sift_max, s->n);
    sstate *lo = state_new(nb), *hi = state_new(na);
    if (!lo || !hi) {
        hs_free(lo);
        hs_free(hi);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (children of %u + %u)", nb, na);
    }
    uint32_t ib = 0, ia = 0;
    for (uint32_t i = 0; i < s->n; i++) {
        const hs_wbox *e = &s->el[i];
        int side = hs_sah_side(&e->box, sp.axis, sp.pos, sp.planar_below);
        if (side & HS_SIDE_BELOW) {
            lo->el[ib] = *e;
            lo->el[ib++].box = hs_sah_clip_below(e->box, sp.axis, sp.pos);
        }
        if (side & HS_SIDE_ABOVE) {
            hi->el[ia] = *e;
            hi->el[ia++].box = hs_sah_clip_above(e->box, sp.axis, sp.pos);
        }
    }
    hs_free(s);
    out->leaf = 0;
    out->axis = sp.axis;
    out->pos = sp.pos;
    out->below = lo;
    out->above = hi;
    return HS_OK;
}

static void free_state(void *ctx, void *st) {
    (void)ctx;
    hs_free(st);
}

const hs_kd_ops hs__kd_scan_ops = {init, decide, free_state, fini};
