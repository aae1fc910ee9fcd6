/* builders/kd_scan.c: the `scan` k-d method: sampled SAH over primitive
 * soup (Hunt, Mark & Stoll 2006, "Fast kd-tree construction with an
 * adaptive error-bounded heuristic"). It is the cut machinery of
 * kd_cut.h started from a cut of every primitive and no hierarchy node, so
 * nothing is ever refined: init reads all n triangles (a lazy scan build
 * touches all n before its first split, the paper's section 6), cuts above
 * 2 S are scanned unsorted (the engine's binned scan and refinement,
 * sah_eval.h), and a cut's events are sorted once when it drops to 2 S or
 * fewer and kept in order below (O(n) per tree level, O(n log n) in all).
 * No cut figures are recorded (no hierarchy, no cut).
 * decide(): a leaf at the depth cap or for an empty cut; else the cheapest
 * plane, taken when it beats the leaf cost K_I * N.
 * Ownership and thread-safety: kd_cut.h. */
#include "kd_cut.h"

/* The `scan` method's root: every primitive that belongs in the root voxel
 * (all of them: the bounds cover the scene), read once to count its events
 * and once to emit them; prims_touched = n. */
static hs_status init_soup_scan(hs_kd_tree *t, hs_counters *c, void **ctx, void **root,
                                hs_err *err) {
    *ctx = NULL;
    *root = NULL;
    const hs_hier *h = t->hier;
    if (h->ntris >= HS_SAH_MAX_IDS)
        return hs_fail(err, HS_ERR_LIMIT, "scan builder: %u primitives (limit %u)", h->ntris,
                       HS_SAH_MAX_IDS - 1);
    hctx *x = hs__cut_ctx_new(t, (size_t)h->ntris + 1, 0, 1);
    if (!x) return hs_fail(err, HS_ERR_NOMEM, "out of memory (scan root, %u primitives)", h->ntris);
    x->soup = 1;
    /* Pass 1: which primitives belong, and their flat axes (their class). */
    size_t cnt[3] = {0, 0, 0};
    uint32_t nel = 0;
    for (uint32_t i = 0; i < h->ntris; i++) {
        hs_aabb b = hs_tri_bounds(&h->tris[i]);
        if (!belongs(&b, &t->bounds)) continue; /* cannot happen: bounds cover all */
        unsigned f = flat_bits(&b);
        x->cls[i] = (uint8_t)(f << C_FLAT_SHIFT | 0x80);
        for (int k = 0; k < 3; k++) cnt[k] += 2 - ((f >> k) & 1u);
        nel++;
    }
    HS_COUNT(c, prims_touched, h->ntris);
    hstate *s = state_new(&x->pool, 0, cnt);
    if (!s) {
        hs__cut_fini(x);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (scan root, %u primitives)", h->ntris);
    }
    s->nel = nel;
    s->wsum = nel;
    s->sorted = 0;
    hs_sah_event *o[3] = {st_ev(s, 0), st_ev(s, 1), st_ev(s, 2)};
    for (uint32_t i = 0; i < h->ntris; i++) {
        if (!(x->cls[i] & 0x80)) continue;
        x->cls[i] &= 0x7f;
        hs_aabb b = hs_tri_bounds(&h->tris[i]);
        for (int k = 0; k < 3; k++) o[k] = hs_sah_emit(o[k], &b, k, i);
    }
    for (int k = 0; k < 3; k++) *o[k] = HS_SAH_SENTINEL;
    *ctx = x;
    *root = s;
    return HS_OK;
}

static hs_status decide(void *vctx, void *vst, hs_aabb vox, unsigned depth, hs_counters *c,
                        hs_kd_decision *out, hs_err *err) {
    hctx *x = vctx;
    hstate *s = vst;
    cutv w = view_of(s);
    if (w.nel == 0 || depth >= x->t->params.max_depth)
        return hs__cut_make_leaf(x, s, &w, vox, c, out, err);
    hs_split sp;
    hs_status st = hs__cut_evaluate(x, &w, vox, c, &sp, err);
    if (st != HS_OK) return st;
    HS_COUNT_MAX(c, node_candidates_max, sp.candidates);
    if (sp.found && sp.cost < hs_sah_leaf(&x->sah, (double)w.wsum))
        return hs__cut_make_children(x, s, &w, &sp, 0, 0, c, out, err);
    return hs__cut_make_leaf(x, s, &w, vox, c, out, err);
}

const hs_kd_ops hs__kd_scan_ops = {init_soup_scan, decide, hs__cut_free_state, hs__cut_fini};
