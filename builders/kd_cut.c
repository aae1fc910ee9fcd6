/* builders/kd_cut.c: the phases of a cut-based k-d node that do not
 * refine (kd_cut.h): evaluation, leaves, children; and the context. */
#include "kd_cut.h"

/* ==== evaluation ======================================================== */

static int cmp_u64(const void *a, const void *b) {
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Audit: kept events must be exactly the cut's own (as multisets) and in
 * position order. Reads the hierarchy directly (not the method's reads). */
static void verify_events(hctx *x, const cutv *cv) {
    x->audit->events_verified++;
    int bad = 0;
    size_t cap = 2 * (size_t)cv->nel + 2;
    uint64_t *a = malloc(cap * sizeof *a), *b = malloc(cap * sizeof *b);
    if (!a || !b) bad = 1;
    for (int k = 0; k < 3 && !bad; k++) {
        size_t na = 0;
        const hs_sah_event *e = cv->ev[k];
        for (size_t j = 0; j < cv->cnt[k]; j++) {
            if (j && hs_sah_event_order(e[j]) < hs_sah_event_order(e[j - 1])) bad = 1;
            if (cv->sorted && j + 1 == cv->cnt[k] && e[j + 1] != HS_SAH_SENTINEL) bad = 1;
            if (hs_sah_event_type(e[j]) == HS_EV_END) continue;
            uint32_t id = hs_sah_event_id(e[j]);
            hs_aabb bx = id < x->n ? hs_tri_bounds(&x->h->tris[id]) : x->h->nodes[id - x->n].box;
            if (na + 2 > cap) {
                bad = 1;
                break;
            }
            na = (size_t)(hs_sah_emit(a + na, &bx, k, id) - a);
        }
        if (bad || na != cv->cnt[k]) {
            bad = 1;
            break;
        }
        memcpy(b, e, na * sizeof *b);
        qsort(a, na, sizeof *a, cmp_u64);
        qsort(b, na, sizeof *b, cmp_u64);
        bad = memcmp(a, b, na * sizeof *a) != 0;
    }
    free(a);
    free(b);
    if (bad) x->audit->event_mismatch++;
}

/* One evaluation of cut *cv under rules *ru. */
static hs_status evaluate_once(hctx *x, cutv *cv, hs_aabb vox, const hs_sah_rules *ru,
                               hs_counters *c, hs_split *sp, hs_err *err) {
    hs_sah_weights wt = weights(x, cv);
    if (!cv->sorted || x->resort) {
        if (x->scan && cv->nel > x->samples2)
            return hs_sah_scan_events(cv->ev, cv->cnt, wt, cv->wsum, vox, ru,
                                      x->t->params.scan_samples, x->scr, c, sp, err);
        for (int k = 0; k < 3; k++) {
            hs_status st = hs_sah_sort(cv->ev[k], cv->cnt[k], 0, x->scr, c, err);
            if (st != HS_OK) return st;
        }
        cv->sorted = 1;
    } else if (x->audit && x->audit->verify) {
        verify_events(x, cv);
    }
    hs_split_none(sp);
    hs_sah_sweep3(cv->ev, wt, cv->wsum, vox, ru, c, sp);
    return HS_OK;
}

/* The primitives (ids below n) of cut *cv that straddle the plane of *sp
 * (lo < pos < hi), from one pass over the split axis' events in any
 * order: starts below the plane less ends at or below it. */
static uint64_t prims_straddling(const hctx *x, const cutv *cv, const hs_split *sp,
                                 hs_counters *c) {
    const hs_sah_event *e = cv->ev[sp->axis];
    size_t m = cv->cnt[sp->axis];
    uint32_t kp = hs_sah_fkey(sp->pos);
    uint64_t starts = 0, ends = 0;
    for (size_t j = 0; j < m; j++) {
        hs_sah_event ev = e[j];
        uint32_t k = hs_sah_event_key(ev);
        unsigned t = hs_sah_event_type(ev);
        unsigned prim = hs_sah_event_id(ev) < x->n;
        starts += prim & (t == HS_EV_START) & (k < kp);
        ends += prim & (t == HS_EV_END) & (k <= kp);
    }
    HS_COUNT(c, events, m);
    return starts - ends;
}

/* The flat rule (sah_eval.h) on a cut that holds hierarchy nodes: its
 * second pass weighs every straddler, and a cut node that straddles a
 * thin voxel is usually refined further down (weighing it at once made
 * conference's trees costlier: C_SAM +4.6% hier, +5.3% hier-scan at 20k).
 * So the first pass decides
 * whether the second is due on the cut's primitives alone: more than half
 * of them (at least HS_SAH_FLAT_MIN) straddle its plane, besides the
 * rule's own test on the whole weight. Over a poor hierarchy whose nodes
 * overlap a coplanar layer (16 meshes, each spanning the whole layer: the
 * nodes are never refined before the safety net), the second pass then
 * fires as it does for a cut of primitives, and the tree stays what the
 * soup builders make (1e-3-thick coplanar, README: 169 references per
 * triangle before, 11 after). */
hs_status hs__cut_evaluate(hctx *x, cutv *cv, hs_aabb vox, hs_counters *c, hs_split *sp,
                           hs_err *err) {
    hs_sah_rules ru = x->rules;
    int nodes = ru.flat == 2 && cv->nnode;
    if (nodes) ru.flat = 1;
    hs_status st = evaluate_once(x, cv, vox, &ru, c, sp, err);
    if (st != HS_OK || !nodes) return st;
    ru.flat = 2;
    uint64_t np = (uint64_t)cv->nel - cv->nnode;
    if (np < HS_SAH_FLAT_MIN || !hs_sah_flat_again(&ru, vox, cv->wsum, sp)) return HS_OK;
    if (!((double)prims_straddling(x, cv, sp, c) > HS_SAH_FLAT_STRADDLE * (double)np)) return HS_OK;
    uint64_t cands = sp->candidates;
    st = evaluate_once(x, cv, vox, &ru, c, sp, err);
    sp->candidates += cands;
    return st;
}

/* ==== leaves ============================================================ */

/* The cut's primitives, then its nodes expanded down to the primitives that
 * overlap the closed voxel (depth first, children in order). */
hs_status hs__cut_make_leaf(hctx *x, hstate *s, const cutv *cv, hs_aabb vox, hs_counters *c,
                            hs_kd_decision *out, hs_err *err) {
    size_t nref = 0, rcap = (size_t)cv->nel + 64;
    uint32_t *refs = vgrow(&x->refs, rcap * sizeof(uint32_t));
    if (!refs) goto oom;
    for (size_t j = 0; j < cv->cnt[0]; j++) {
        hs_sah_event e = cv->ev[0][j];
        uint32_t id = hs_sah_event_id(e);
        if (hs_sah_event_type(e) != HS_EV_END && id < x->n) refs[nref++] = id;
    }
    for (uint32_t i = 0; i < cv->nnode; i++) {
        size_t sp = 0, scap = 64;
        uint32_t *stk = vgrow(&x->stk, scap * sizeof(uint32_t));
        if (!stk) goto oom;
        stk[sp++] = cv->nodes[i];
        while (sp) {
            uint32_t ni = stk[--sp];
            const hs_hnode *nd = rd_node(x, ni);
            mark_refined(x, ni, c);
            if (nref + nd->ndirect > rcap) {
                while (nref + nd->ndirect > rcap) rcap *= 2;
                if (!(refs = vgrow(&x->refs, rcap * sizeof(uint32_t)))) goto oom;
            }
            for (uint32_t k = 0; k < nd->ndirect; k++) {
                uint32_t p = nd->prim_first + k;
                hs_aabb b = rd_tri(x, p, c);
                if (belongs(&b, &vox)) refs[nref++] = p;
            }
            if (sp + nd->nchildren > scap) {
                while (sp + nd->nchildren > scap) scap *= 2;
                if (!(stk = vgrow(&x->stk, scap * sizeof(uint32_t)))) goto oom;
            }
            for (uint32_t k = nd->nchildren; k-- > 0;) {
                uint32_t ci = nd->child_first + k;
                const hs_hnode *ch = rd_node(x, ci);
                if (ch->nprims && belongs(&ch->box, &vox)) stk[sp++] = ci;
            }
        }
    }
    if (nref > UINT32_MAX) return hs_fail(err, HS_ERR_LIMIT, "leaf of %zu references", nref);
    /* Canonical order (by index): a leaf does not depend on event order. */
    if (nref <= 16) {
        for (size_t i = 1; i < nref; i++) {
            uint32_t v = refs[i];
            size_t j = i;
            for (; j > 0 && refs[j - 1] > v; j--) refs[j] = refs[j - 1];
            refs[j] = v;
        }
    } else {
        qsort(refs, nref, sizeof(uint32_t), cmp_u32);
    }
    uint32_t *dst = NULL;
    if (nref) {
        if (!(dst = hs__kd_refs(x->t, (uint32_t)nref))) goto oom;
        memcpy(dst, refs, nref * sizeof(uint32_t));
    }
    out->leaf = 1;
    out->refs = dst;
    out->nrefs = (uint32_t)nref;
    state_free(&x->pool, s);
    return HS_OK;
oom:
    return hs_fail(err, HS_ERR_NOMEM, "out of memory (leaf below a cut of %u)", cv->nel);
}

/* ==== split ============================================================= */

/* A child's stall count (kd_hier.c, the stall rule): one more than its
 * parent's when the parent's cut held hierarchy nodes and the split only
 * peeled the other side off (this side keeps at least 63/64 of the weight,
 * the other has some); the parent's when the other side is empty (a cut of
 * empty space neither peels nor divides); else 0. */
static uint8_t stall_next(uint8_t up, const cutv *cv, uint64_t w, uint64_t other) {
    if (!cv->nnode || !other) return other ? 0 : up;
    if (64 * w < 63 * cv->wsum) return 0;
    return up < UINT8_MAX ? (uint8_t)(up + 1) : up;
}

hs_status hs__cut_make_children(hctx *x, hstate *s, const cutv *cv, const hs_split *sp, int dug,
                                int net, hs_counters *c, hs_kd_decision *out, hs_err *err) {
    int axis = sp->axis;
    uint8_t *cls = x->cls;
    uint32_t kp = hs_sah_fkey(sp->pos);
    uint8_t in_plane = sp->planar_below ? C_L : C_R;
    const hs_sah_event *ea = cv->ev[axis];
    size_t ma = cv->cnt[axis];
    /* Classify in one pass (an element's start precedes its end). An
     * element's class is final at its end or planar event: there it adds
     * its events per axis and itself to the children's sizes, from a table
     * of packed 16-bit counts (flushed before they can overflow). */
    size_t cl[3] = {0, 0, 0}, cr[3] = {0, 0, 0};
    uint64_t wl = 0, wr = 0, el = 0, er = 0;
    hs_sah_weights wt = weights(x, cv);
    uint64_t accl = 0, accr = 0;
    size_t since = 0;
    for (size_t j = 0; j < ma; j++) {
        hs_sah_event e = ea[j];
        uint32_t k = hs_sah_event_key(e), id = hs_sah_event_id(e);
        unsigned t = hs_sah_event_type(e);
        unsigned v = cls[id], keep = v & ~(unsigned)C_SIDE;
        if (t == HS_EV_START) {
            cls[id] = (uint8_t)(keep | (k >= kp ? C_R : C_B));
            continue;
        }
        if (t == HS_EV_END)
            v = k <= kp ? keep | C_L : v;
        else
            v = keep | (k < kp ? C_L : (k > kp ? C_R : in_plane));
        cls[id] = (uint8_t)v;
        accl += x->pack[0][v];
        accr += x->pack[1][v];
        if (wt.w) {
            uint64_t w = hs_sah_weight(wt, id);
            wl += (v & 1u) * w;
            wr += ((v >> 1) & 1u) * w;
        }
        if (++since == 16384) {
            for (int a = 0; a < 3; a++) {
                cl[a] += (accl >> (16 * a)) & 0xffff;
                cr[a] += (accr >> (16 * a)) & 0xffff;
            }
            el += accl >> 48;
            er += accr >> 48;
            accl = accr = 0;
            since = 0;
        }
    }
    for (int a = 0; a < 3; a++) {
        cl[a] += (accl >> (16 * a)) & 0xffff;
        cr[a] += (accr >> (16 * a)) & 0xffff;
    }
    el += accl >> 48;
    er += accr >> 48;
    if (!wt.w) {
        wl = el;
        wr = er;
    }
    HS_COUNT(c, sift, cv->nel);
    HS_COUNT_MAX(c, node_sift_max, cv->nel);
    uint32_t nl = 0, nr = 0;
    for (uint32_t i = 0; i < cv->nnode; i++) {
        unsigned k = cls[x->n + cv->nodes[i]] & C_SIDE;
        nl += k & 1u;
        nr += k >> 1;
    }
    hstate *L = state_new(&x->pool, nl, cl), *R = L ? state_new(&x->pool, nr, cr) : NULL;
    if (!L || !R) {
        if (L) state_free(&x->pool, L);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (children of a cut of %u)", cv->nel);
    }
    int sorted = cv->sorted && !x->resort;
    L->nel = (uint32_t)el;
    R->nel = (uint32_t)er;
    L->wsum = wl;
    R->wsum = wr;
    L->sorted = R->sorted = (uint16_t)sorted;
    L->dug = (uint8_t)(dug && el >= x->a + x->fi);
    R->dug = (uint8_t)(dug && er >= x->a + x->fi);
    L->net = R->net = (uint8_t)(net != 0);
    L->stall = stall_next(s->stall, cv, wl, wr);
    R->stall = stall_next(s->stall, cv, wr, wl);
    if (x->rec) {
        L->rec = ++x->rec_next;
        R->rec = ++x->rec_next;
        x->rec->child(x->rec->ctx, L->rec);
        x->rec->child(x->rec->ctx, R->rec);
    }
    uint32_t *ln = st_nodes(L), *rn = st_nodes(R), a = 0, b = 0;
    for (uint32_t i = 0; i < cv->nnode; i++) {
        uint32_t ni = cv->nodes[i];
        unsigned k = cls[x->n + ni] & C_SIDE;
        ln[a] = ni;
        a += k & 1u;
        rn[b] = ni;
        b += k >> 1;
    }
    for (int k = 0; k < 3; k++) {
        hs_sah_event *evl = st_ev(L, k), *evr = st_ev(R, k);
        hs_sah_splice(cv->ev[k], cv->cnt[k], cls, &evl, &evr);
        HS_CHECK(evl == st_ev(L, k) + cl[k] && evr == st_ev(R, k) + cr[k]);
        *evl = HS_SAH_SENTINEL;
        *evr = HS_SAH_SENTINEL;
    }
    state_free(&x->pool, s);
    out->leaf = 0;
    out->axis = axis;
    out->pos = sp->pos;
    out->below = L;
    out->above = R;
    return HS_OK;
}

/* ==== context =========================================================== */

void hs__cut_fini(void *vctx) {
    hctx *x = vctx;
    if (!x) return;
    hs_sah_scratch_free(x->scr);
    hs_pool_fini(&x->pool);
    hs_free(x->cls);
    hs_free(x->wnode);
    for (int s = 0; s < 3; s++) {
        hs_free(x->sl[s].nodes.p);
        for (int k = 0; k < 3; k++) hs_free(x->sl[s].ev[k].p);
    }
    vbuf *bs[] = {&x->work,     &x->heap,  &x->evnew[0], &x->evnew[1],
                  &x->evnew[2], &x->evtmp, &x->refs,     &x->stk};
    for (size_t i = 0; i < sizeof bs / sizeof bs[0]; i++) hs_free(bs[i]->p);
    hs_free(x);
}

/* The children's size table (hctx.pack). */
static void init_pack(hctx *x) {
    for (unsigned v = 0; v < 64; v++) {
        unsigned f = v >> C_FLAT_SHIFT;
        uint64_t ev = (uint64_t)(2 - (f & 1u)) | (uint64_t)(2 - ((f >> 1) & 1u)) << 16 |
                      (uint64_t)(2 - ((f >> 2) & 1u)) << 32 | (uint64_t)1 << 48;
        x->pack[0][v] = (v & C_L) ? ev : 0;
        x->pack[1][v] = (v & C_R) ? ev : 0;
    }
}

hctx *hs__cut_ctx_new(hs_kd_tree *t, size_t ncls, size_t nw, int scan) {
    hctx *x = hs_trycalloc(1, sizeof *x);
    if (!x) return NULL;
    x->scr = hs_sah_scratch_new();
    x->cls = hs_trycalloc(ncls, 1);
    if (nw) x->wnode = hs_trycalloc(nw, sizeof(uint32_t));
    if (!x->scr || !x->cls || (nw && !x->wnode)) {
        hs__cut_fini(x);
        return NULL;
    }
    const hs_kd_params *p = &t->params;
    const hs_kd_opts *o = hs__kd_opts(t);
    x->t = t;
    x->h = t->hier;
    x->n = t->hier->ntris;
    x->scan = scan;
    x->samples2 = 2 * (size_t)p->scan_samples;
    x->sah = p->sah;
    hs_sah_rules_default(&x->rules, &x->sah);
    x->rules.thin = o->thin;
    x->rules.flat = o->flat_off ? 0 : 2;
    x->rules.faces = o->faces;
    x->pool.budget = o->state_budget;
    init_pack(x);
    return x;
}

void hs__cut_free_state(void *ctx, void *st) {
    hctx *x = ctx;
    state_free(&x->pool, st);
}
