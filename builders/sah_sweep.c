/* builders/sah_sweep.c: the one exact SAH sweep (sah_eval.h), used by
 * every k-d method: over the sort methods' per-node lists, over a cut's
 * events (hier), and at the end of the scan's refinement; and the box API's
 * events.
 *
 * Workload: once per node, over every event of the node's three lists (a
 * few to 10^6+). The lists are sorted by (position, type), so the events
 * at one position come as three runs, ends, planars, starts (W&H 2006).
 * Weighted events (hier's cuts) are read as three runs: one compare per
 * event and an exit from each run (weighing each event into its type
 * without a branch, per-event multiplies, was 10-15% slower on hier at 1M
 * triangles). Unit weights (the sort methods) are read as one loop over
 * the position's events that sums their types, with no branch on the type:
 * with the three runs, a sort build of conference 10^5 ran 4% fewer
 * instructions but mispredicted 13.7 M times against 12.1 M (cachegrind;
 * README "Before/after"). A plane costs a few multiplications (no division:
 * planes are ranked, see sah_impl.h); everything on the path from a node
 * to its planes is inlined into one instance per (unit, stop). */
#include "sah_impl.h"

/* Weight of event e: 1 (unit) or the element's weight. */
#define EV_W(unit, wt, e) ((unit) ? 1u : hs_sah_weight((wt), hs_sah_event_id(e)))

/* The sweep below is instantiated per (unit, stop) with both constant, so
 * each instance is a loop of its own with no test of either per event (as
 * a plain `static inline`, gcc kept one generic out-of-line copy and tested
 * both per event: a quarter slower). */
#if defined(__GNUC__)
#define SWEEP_INLINE static inline __attribute__((always_inline))
#else
#define SWEEP_INLINE static inline
#endif

/* Reads the group of events at e's position into the weights of its ends,
 * planars and starts; returns the first event past it. */
SWEEP_INLINE const hs_sah_event *sweep_group(const hs_sah_event *e, hs_sah_weights wt, int unit,
                                             uint64_t *pe, uint64_t *pp, uint64_t *ps) {
    uint64_t o = hs_sah_event_order(*e) & ~(uint64_t)3;
    uint64_t we = 0, wp = 0, ws = 0;
    if (unit) {
        /* One loop over the group, no branch on the type: the sum of the
         * types (planar 1, start 2) and the number of starts give the
         * three counts. */
        const hs_sah_event *e0 = e;
        uint32_t key = hs_sah_event_key(*e);
        uint64_t tsum = 0, starts = 0;
        do {
            uint32_t ty = (uint32_t)*e >> 30;
            tsum += ty;
            starts += ty >> 1;
            e++;
        } while (hs_sah_event_key(*e) == key);
        *ps = starts;
        *pp = tsum - 2 * starts;
        *pe = (uint64_t)(e - e0) - tsum + starts;
        return e;
    }
    while (hs_sah_event_order(*e) == o) {
        we += EV_W(unit, wt, *e);
        e++;
    }
    while (hs_sah_event_order(*e) == o + 1) {
        wp += EV_W(unit, wt, *e);
        e++;
    }
    while (hs_sah_event_order(*e) == o + 2) {
        ws += EV_W(unit, wt, *e);
        e++;
    }
    *pe = we;
    *pp = wp;
    *ps = ws;
    return e;
}

/* The candidates of one axis, W&H's typed runs (ends, planars, starts at
 * one position). Besides the positions strictly inside the voxel, flat
 * elements lying on a voxel face get a candidate just inside that face, at
 * 2^-20 of the voxel's extent from it (g->kin above lo, g->kdn below hi;
 * hs_sah_face_keys): it cuts the empty space off a ground plane or a wall
 * that lies on the voxel's boundary, which no element bound inside the
 * voxel can do (sah_eval.h, hs_sah_face_keys). It is taken only when no
 * event lies between the face and the plane, so the counts are those of
 * the face. The list is read in four parts, so that the loop over the
 * positions inside the voxel tests nothing but its end: the events below
 * the low face, the group at the low face (its face candidate), the
 * positions strictly inside (the planes), the group at the high face (its
 * face candidate); with stop = 0 the rest up to the sentinel is read too
 * (it changes no count a plane sees, only the `events` counter).
 * unit and stop are constants at each instance below, so each gets its
 * own loops. */
SWEEP_INLINE uint64_t sweep_axis(const hs_sah_event *e, hs_sah_weights wt, int unit, uint64_t nl,
                                 uint64_t nr, const axis_geom *g, int k, int stop, hs_split *best,
                                 uint64_t *evs) {
    const hs_sah_event *e_start = e;
    const uint32_t klo = g->klo, khi = g->khi, kin = g->kin, kdn = g->kdn;
    uint64_t cands = 0, pe, pp, ps;
    /* Events below the low face (straddlers' starts and whatever ends
     * there) only move the counts: no candidate lies below klo, and a
     * position below klo is below kdn too, so prev may stay 0. */
    for (; hs_sah_event_key(*e) < klo; e++) { /* the sentinel's key is above all */
        unsigned ty = hs_sah_event_type(*e);
        uint64_t w = EV_W(unit, wt, *e);
        nl += ty != HS_EV_END ? w : 0;
        nr -= ty != HS_EV_START ? w : 0;
    }
    uint32_t prev = 0;                 /* last position seen (0: below everything) */
    if (hs_sah_event_key(*e) == klo) { /* no plane; the low face's candidate */
        e = sweep_group(e, wt, unit, &pe, &pp, &ps);
        nr -= pe + pp;
        nl += ps + pp;
        if (pp && kin && hs_sah_event_key(*e) > kin)
            cands += (uint64_t)cost_face_cand(g, k, hs_sah_funkey(kin), nl, nr, best);
        prev = klo;
    }
    for (;;) { /* positions strictly inside: the planes (the sentinel is above khi) */
        uint32_t key = hs_sah_event_key(*e);
        if (key >= khi) break;
        e = sweep_group(e, wt, unit, &pe, &pp, &ps);
        nr -= pe + pp;
        cands += (uint64_t)cost_plane_key(g, k, hs_sah_funkey(key), key, nl, nr, pp, best);
        nl += ps + pp;
        prev = key;
    }
    /* The high face's group: its candidate, when flat elements lie there
     * and no event lies between kdn and the face. */
    if (hs_sah_event_key(*e) == khi && kdn && prev < kdn) {
        e = sweep_group(e, wt, unit, &pe, &pp, &ps);
        if (pp) cands += (uint64_t)cost_face_cand(g, k, hs_sah_funkey(kdn), nl, nr, best);
    }
    if (!stop)
        while (*e != HS_SAH_SENTINEL) e++;
    *evs += (uint64_t)(e - e_start);
    return cands;
}

#define SWEEP_INSTANCE(UNIT, STOP)                                                            \
    static uint64_t sweep_axis_u##UNIT##s##STOP(const hs_sah_event *e, hs_sah_weights wt,     \
                                                uint64_t nl, uint64_t nr, const axis_geom *g, \
                                                int k, hs_split *best, uint64_t *evs) {       \
        return sweep_axis(e, wt, UNIT, nl, nr, g, k, STOP, best, evs);                        \
    }
SWEEP_INSTANCE(0, 0)
SWEEP_INSTANCE(0, 1)
SWEEP_INSTANCE(1, 0)
SWEEP_INSTANCE(1, 1)
#undef SWEEP_INSTANCE

uint64_t hs__sah_sweep_axis(const hs_sah_event *e, hs_sah_weights wt, uint64_t nl, uint64_t nr,
                            const axis_geom *g, int k, int stop, hs_split *best, uint64_t *evs) {
    if (!wt.w)
        return stop ? sweep_axis_u1s1(e, wt, nl, nr, g, k, best, evs)
                    : sweep_axis_u1s0(e, wt, nl, nr, g, k, best, evs);
    return stop ? sweep_axis_u0s1(e, wt, nl, nr, g, k, best, evs)
                : sweep_axis_u0s0(e, wt, nl, nr, g, k, best, evs);
}

/* One node: the three axes, and the flat rule's second pass (sah_eval.h)
 * where it applies; the axis sweep inlined (an instance per unit, stop). */
SWEEP_INLINE void sweep_node(hs_sah_event *const ev[3], hs_sah_weights wt, int unit, int stop,
                             uint64_t wsum, hs_aabb vox, const hs_sah_rules *ru, uint64_t *cands,
                             uint64_t *evs, hs_split *best) {
    axis_geom g;
    hs_split in = *best;
    for (int raise = 0; raise < 2; raise++) {
        if (raise) { /* the flat rule's second pass (sah_eval.h) */
            if (!hs__sah_flat_again(ru, vox, wsum, best)) break;
            *best = in;
        }
        hs__sah_geom_node(&g, vox, ru, raise);
        for (int k = 0; k < 3; k++) {
            if (!(hs_vget(vox.lo, k) < hs_vget(vox.hi, k))) continue;
            hs__sah_geom_axis(&g, vox, k, ru);
            *cands += sweep_axis(ev[k], wt, unit, 0, wsum, &g, k, stop, best, evs);
        }
    }
}

#define NODE_INSTANCE(UNIT, STOP)                                                               \
    static void sweep_node_u##UNIT##s##STOP(hs_sah_event *const ev[3], hs_sah_weights wt,       \
                                            uint64_t wsum, hs_aabb vox, const hs_sah_rules *ru, \
                                            uint64_t *cands, uint64_t *evs, hs_split *best) {   \
        sweep_node(ev, wt, UNIT, STOP, wsum, vox, ru, cands, evs, best);                        \
    }
NODE_INSTANCE(0, 0)
NODE_INSTANCE(0, 1)
NODE_INSTANCE(1, 0)
NODE_INSTANCE(1, 1)
#undef NODE_INSTANCE

void hs_sah_sweep3(hs_sah_event *const ev[3], hs_sah_weights wt, uint64_t wsum, hs_aabb vox,
                   const hs_sah_rules *ru, hs_counters *c, hs_split *best) {
    uint64_t cands = 0, evs = 0;
    if (!wt.w) {
        if (ru->stop_at_face)
            sweep_node_u1s1(ev, wt, wsum, vox, ru, &cands, &evs, best);
        else
            sweep_node_u1s0(ev, wt, wsum, vox, ru, &cands, &evs, best);
    } else {
        if (ru->stop_at_face)
            sweep_node_u0s1(ev, wt, wsum, vox, ru, &cands, &evs, best);
        else
            sweep_node_u0s0(ev, wt, wsum, vox, ru, &cands, &evs, best);
    }
    hs__sah_finish(best);
    best->candidates += cands;
    HS_COUNT(c, candidates, cands);
    HS_COUNT(c, events, evs);
}

/* ==== box API ========================================================== */

/* Events of b[0..m) per axis (id = index) and their weights, in scratch. */
hs_status hs__sah_box_events(const hs_wbox *b, size_t m, hs_sah_scratch *s, size_t nev[3],
                             hs_sah_weights *wt, uint64_t *wsum, hs_err *err) {
    if (m >= HS_SAH_MAX_IDS)
        return hs_fail(err, HS_ERR_LIMIT, "%zu boxes in one node (limit %u)", m,
                       HS_SAH_MAX_IDS - 1);
    uint64_t sum = 0;
    for (size_t i = 0; i < m; i++) sum += b[i].weight;
    *wsum = sum;
    wt->unit = 0;
    wt->w = NULL;
    if (sum != m) { /* not all 1 */
        if (m > s->wcap) {
            uint32_t *w = hs_tryrealloc(s->w, m * sizeof *w);
            if (!w) return hs_fail(err, HS_ERR_NOMEM, "out of memory (%zu boxes)", m);
            s->w = w;
            s->wcap = m;
        }
        for (size_t i = 0; i < m; i++) s->w[i] = b[i].weight;
        wt->unit = 0;
        wt->w = s->w;
    }
    for (int k = 0; k < 3; k++) {
        if (!hs__sah_grow(&s->ev[k], &s->evcap[k], 2 * m + 1))
            return hs_fail(err, HS_ERR_NOMEM, "out of memory (events of %zu boxes)", m);
        hs_sah_event *o = s->ev[k];
        for (size_t i = 0; i < m; i++) o = hs_sah_emit(o, &b[i].box, k, (uint32_t)i);
        nev[k] = (size_t)(o - s->ev[k]);
        *o = HS_SAH_SENTINEL;
    }
    return HS_OK;
}

hs_status hs_sah_sweep(const hs_wbox *b, size_t m, hs_aabb vox, const hs_sah_rules *ru,
                       hs_sah_scratch *s, hs_counters *c, hs_split *out, hs_err *err) {
    hs_split_none(out);
    if (m == 0) return HS_OK;
    size_t nev[3];
    hs_sah_weights wt;
    uint64_t wsum;
    hs_status st = hs__sah_box_events(b, m, s, nev, &wt, &wsum, err);
    if (st != HS_OK) return st;
    for (int k = 0; k < 3; k++) {
        if (!(hs_vget(vox.lo, k) < hs_vget(vox.hi, k))) continue;
        st = hs_sah_sort(s->ev[k], nev[k], 0, s, c, err);
        if (st != HS_OK) return st;
    }
    hs_sah_event *evs[3] = {s->ev[0], s->ev[1], s->ev[2]};
    hs_sah_sweep3(evs, wt, wsum, vox, ru, c, out);
    return HS_OK;
}
