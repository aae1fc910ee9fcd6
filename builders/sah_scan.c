/* builders/sah_scan.c: the binned SAH scan and its refinement (sah_eval.h;
 * Hunt, Mark & Stoll 2006), ending in the exact sweep of sah_sweep.c.
 *
 * Workload: the `scan` and `hier-scan` methods' nodes above 2 S elements
 * (up to every primitive at a soup scan's root, 10^6+): O(m + S) per axis
 * to bin, then each refinement level keeps about 2 / (S + 1) of the
 * events. Buffers come from the scratch, grown geometrically. */
#include "sah_impl.h"

/* Bins one event of weight w against ns sample keys: a start or planar
 * event counts in locnt[j], j the number of samples <= its key, an end in
 * hicnt[j], j the number of samples < its key; a planar event lying on a
 * sample also counts in plan (sample j - 1 stored at j). f is the event's
 * position in sample spacings: the guess is corrected against the keys, so
 * the bin is exact. */
static inline void bin_event(uint32_t key, unsigned t, uint64_t w, float f, const uint32_t *skey,
                             uint32_t ns, uint64_t *locnt, uint64_t *hicnt, uint64_t *plan) {
    uint32_t b = f > 0 ? (f < (float)ns ? (uint32_t)f : ns) : 0;
    if (t == HS_EV_END) { /* samples < hi */
        while (b < ns && skey[b] < key) b++;
        while (b > 0 && skey[b - 1] >= key) b--;
        hicnt[b] += w;
        return;
    }
    while (b < ns && skey[b] <= key) b++; /* samples <= lo */
    while (b > 0 && skey[b - 1] > key) b--;
    locnt[b] += w;
    if (t == HS_EV_PLANAR) {
        uint32_t bh = b && skey[b - 1] == key ? b - 1 : b;
        hicnt[bh] += w;
        if (bh != b) plan[b] += w;
    }
}

/* Costs the ns binned samples from counts nl below / nr above the first
 * one's left (adds the samples costed to *cands); returns the index of the
 * best (-1 if none beat *best). */
static int cost_samples(const axis_geom *g, int k, const float *samp, uint32_t ns,
                        const uint64_t *locnt, const uint64_t *hicnt, const uint64_t *plan,
                        uint64_t nl, uint64_t nr, hs_split *best, uint64_t *cands) {
    int bi = -1;
    for (uint32_t i = 0; i < ns; i++) {
        nl += locnt[i];
        nr -= hicnt[i];
        double before = best->rank;
        *cands += (uint64_t)cost_plane(g, k, samp[i], nl, nr, plan[i + 1], best);
        if (best->rank < before) bi = (int)i;
    }
    return bi;
}

/* Below this many events a refinement interval is sorted and swept. */
#define REFINE_SWEEP_EVENTS(S) (4 * (size_t)(S))

/* Refinement of one axis around its best sample: the candidates at the
 * events strictly between the sample's neighbours A and B (keys kA < kB).
 * The interval's events are extracted (one pass); if few, they are sorted
 * and swept exactly from the counts at A; if many, they are binned again at
 * S samples spaced inside (A, B), those are costed, and the refinement goes
 * on between the best one's neighbours, until the interval is small or
 * stops shrinking by half (many events at one position: a flat sheet or a
 * shared vertex, swept exactly). Each level keeps about 2 / (S + 1) of the
 * events, so an axis of m events costs O(m) and one small sort.
 * nlA: weight of elements starting at or below A that are no longer in the
 * list; nrB: of elements ending at or above B that are not. */
static hs_status refine_axis(const hs_sah_event *e, size_t n, hs_sah_weights wt, const axis_geom *g,
                             int k, uint32_t kA, uint32_t kB, size_t S, hs_sah_scratch *s,
                             hs_counters *c, hs_split *out, uint64_t *cands, uint64_t *evs,
                             hs_err *err) {
    if (!hs__sah_grow(&s->rev, &s->revcap, n + 1))
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (scan refinement)");
    hs_sah_event *in = s->rev;
    float *samp = s->samp + k * S;
    uint64_t *locnt = s->bins + (3 * k + 0) * (S + 1), *hicnt = locnt + (S + 1),
             *plan = hicnt + (S + 1);
    uint32_t *skey = (uint32_t *)(s->bins + 9 * (S + 1));
    uint64_t nlA = 0, nrB = 0;
    const hs_sah_event *list = e;
    size_t len = n, prev = SIZE_MAX;
    for (;;) {
        /* Extract the events strictly inside (A, B). */
        uint64_t ends = 0; /* weight of elements ending inside: above A */
        size_t q = 0;
        for (size_t j = 0; j < len; j++) {
            hs_sah_event ej = list[j];
            uint32_t key = hs_sah_event_key(ej);
            unsigned t = hs_sah_event_type(ej);
            uint64_t w = hs_sah_weight(wt, hs_sah_event_id(ej));
            if (key > kA && key < kB) {
                in[q++] = ej;
                if (t != HS_EV_START) ends += w;
            } else if (key <= kA) {
                if (t != HS_EV_END) nlA += w;
            } else if (t != HS_EV_START) {
                nrB += w;
            }
        }
        *evs += len;
        if (!q) return HS_OK;
        float fA = hs_sah_funkey(kA), fB = hs_sah_funkey(kB);
        uint32_t ns = 0;
        if (q > REFINE_SWEEP_EVENTS(S) && 2 * q <= prev) {
            for (size_t i = 1; i <= S; i++) {
                float p = (float)((double)fA + ((double)fB - fA) * (double)i / (double)(S + 1));
                if (p > fA && p < fB && (ns == 0 || p > samp[ns - 1])) {
                    skey[ns] = hs_sah_fkey(p);
                    samp[ns++] = p;
                }
            }
        }
        if (!ns) { /* small, or not shrinking: exact */
            hs_status st = hs_sah_sort(in, q, 0, s, c, err);
            if (st != HS_OK) return st;
            in[q] = HS_SAH_SENTINEL; /* no face is inside (A, B): a plain sweep */
            uint64_t read = 0;
            *cands += hs__sah_sweep_axis(in, wt, nlA, nrB + ends, g, k, 0, out, &read);
            *evs += q;
            return HS_OK;
        }
        /* Bin the interval's events at the samples inside it and cost them
         * (below: nlA + starts <= sample, above: nrB + ends beyond it). */
        memset(locnt, 0, 3 * (S + 1) * sizeof(uint64_t));
        float fscale = (float)((double)(ns == S ? S + 1 : ns) / ((double)fB - fA));
        for (size_t j = 0; j < q; j++) {
            hs_sah_event ej = in[j];
            uint32_t key = hs_sah_event_key(ej);
            unsigned t = hs_sah_event_type(ej);
            uint64_t w = hs_sah_weight(wt, hs_sah_event_id(ej));
            bin_event(key, t, w, (hs_sah_funkey(key) - fA) * fscale, skey, ns, locnt, hicnt, plan);
        }
        *evs += q;
        hs_split lv;
        hs_split_none(&lv);
        int bi = cost_samples(g, k, samp, ns, locnt, hicnt, plan, nlA, nrB + ends, &lv, cands);
        if (lv.rank < out->rank) *out = lv;
        if (bi < 0) return HS_OK;
        kA = bi > 0 ? skey[bi - 1] : kA;
        kB = (uint32_t)bi + 1 < ns ? skey[bi + 1] : kB;
        list = in;
        prev = len = q;
    }
}

/* One pass of the scan (raise: the flat rule's second, sah_eval.h). */
static hs_status scan_pass(hs_sah_event *const ev[3], const size_t nev[3], hs_sah_weights wt,
                           uint64_t wsum, hs_aabb vox, const hs_sah_rules *ru, unsigned samples,
                           int raise, hs_sah_scratch *s, hs_counters *c, hs_split *out,
                           hs_err *err) {
    hs_split_none(out);
    if (samples < 2 || samples > 4096)
        return hs_fail(err, HS_ERR_INPUT, "scan samples must be in 2..4096 (got %u)", samples);
    size_t S = samples;
    if (S > s->sampcap) {
        float *sp = hs_tryrealloc(s->samp, 3 * S * sizeof(float));
        if (sp) s->samp = sp;
        uint64_t *bp = hs_tryrealloc(s->bins, 9 * (S + 1) * sizeof(uint64_t) + S * 4);
        if (bp) s->bins = bp;
        if (!sp || !bp) return hs_fail(err, HS_ERR_NOMEM, "out of memory (scan bins)");
        s->sampcap = S;
    }
    uint64_t cands = 0, evs = 0;
    for (int k = 0; k < 3; k++) {
        axis_geom g = hs__sah_geom(vox, k, ru, raise);
        if (!(g.lo < g.hi)) continue;
        /* Samples strictly inside the voxel, strictly increasing (a tiny
         * voxel may hold fewer distinct floats than samples), and their
         * keys: all comparisons below are on keys. */
        float *samp = s->samp + k * S;
        uint64_t *locnt = s->bins + (3 * k + 0) * (S + 1), *hicnt = locnt + (S + 1),
                 *plan = hicnt + (S + 1);
        uint32_t *skey = (uint32_t *)(s->bins + 9 * (S + 1));
        memset(locnt, 0, 3 * (S + 1) * sizeof(uint64_t));
        uint32_t ns = 0;
        for (size_t i = 1; i <= S; i++) {
            float p = (float)(g.lo + (g.hi - g.lo) * (double)i / (double)(S + 1));
            if ((double)p > g.lo && (double)p < g.hi && (ns == 0 || p > samp[ns - 1])) {
                skey[ns] = hs_sah_fkey(p);
                samp[ns++] = p;
            }
        }
        if (!ns) continue;
        float flo = (float)g.lo;
        float fscale = (float)((double)(ns == S ? S + 1 : ns) / (g.hi - g.lo));
        /* Binning: locnt[j] = weight of elements with j samples <= lo,
         * hicnt[j] = with j samples < hi, plan[j] = flat elements lying on
         * sample j-1. Then below(sample i) = sum locnt[0..i] and
         * above(sample i) = wsum - sum hicnt[0..i]. The bin is guessed from
         * the position and corrected against the sample keys (exact). */
        const hs_sah_event *e = ev[k];
        evs += nev[k];
        /* Face candidates as in the sweep (lo+ and hi-): the counts of the
         * elements at or beyond each face, and whether an event sits on the
         * float next to it. */
        uint32_t klo = hs_sah_fkey(flo), khi = hs_sah_fkey((float)g.hi);
        uint32_t kin = g.kin, kdn = g.kdn; /* 0 without face candidates */
        uint64_t lo_start = 0, lo_end = 0, lo_flat = 0, hi_start = 0, hi_end = 0, hi_flat = 0;
        int lo_block = 0, hi_block = 0;
        for (size_t j = 0; j < nev[k]; j++) {
            hs_sah_event ej = e[j];
            uint32_t key = hs_sah_event_key(ej);
            unsigned t = hs_sah_event_type(ej);
            uint64_t w = hs_sah_weight(wt, hs_sah_event_id(ej));
            if (key <= klo) {
                if (t != HS_EV_END) lo_start += w;
                if (t != HS_EV_START) lo_end += w;
                if (t == HS_EV_PLANAR && key == klo) lo_flat += w;
            } else if (key >= khi) {
                if (t != HS_EV_END) hi_start += w;
                if (t != HS_EV_START) hi_end += w;
                if (t == HS_EV_PLANAR && key == khi) hi_flat += w;
            }
            lo_block |= key > klo && key <= kin;
            hi_block |= key >= kdn && key < khi;
            bin_event(key, t, w, (hs_sah_funkey(key) - flo) * fscale, skey, ns, locnt, hicnt, plan);
        }
        hs_split ax;
        hs_split_none(&ax);
        int bi = cost_samples(&g, k, samp, ns, locnt, hicnt, plan, 0, wsum, &ax, &cands);
        if (lo_flat && !lo_block && kin)
            cands += (uint64_t)cost_face_cand(&g, k, hs_sah_funkey(kin), lo_start, wsum - lo_end,
                                              &ax);
        if (hi_flat && !hi_block && kdn)
            cands += (uint64_t)cost_face_cand(&g, k, hs_sah_funkey(kdn), wsum - hi_start, hi_end,
                                              &ax);
        if (ax.rank < out->rank) *out = ax;
        if (bi < 0) continue;
        hs_status st = refine_axis(e, nev[k], wt, &g, k, bi > 0 ? skey[bi - 1] : klo,
                                   (uint32_t)bi + 1 < ns ? skey[bi + 1] : khi, S, s, c, out, &cands,
                                   &evs, err);
        if (st != HS_OK) return st;
    }
    hs__sah_finish(out);
    out->candidates += cands;
    HS_COUNT(c, candidates, cands);
    HS_COUNT(c, events, evs);
    return HS_OK;
}

hs_status hs_sah_scan_events(hs_sah_event *const ev[3], const size_t nev[3], hs_sah_weights wt,
                             uint64_t wsum, hs_aabb vox, const hs_sah_rules *ru, unsigned samples,
                             hs_sah_scratch *s, hs_counters *c, hs_split *out, hs_err *err) {
    hs_status st = scan_pass(ev, nev, wt, wsum, vox, ru, samples, 0, s, c, out, err);
    if (st != HS_OK || !hs__sah_flat_again(ru, vox, wsum, out)) return st;
    uint64_t cands = out->candidates;
    st = scan_pass(ev, nev, wt, wsum, vox, ru, samples, 1, s, c, out, err);
    out->candidates += cands;
    return st;
}

hs_status hs_sah_scan(const hs_wbox *b, size_t m, hs_aabb vox, const hs_sah_rules *ru,
                      unsigned samples, hs_sah_scratch *s, hs_counters *c, hs_split *out,
                      hs_err *err) {
    if (samples < 2 || samples > 4096) {
        hs_split_none(out);
        return hs_fail(err, HS_ERR_INPUT, "scan samples must be in 2..4096 (got %u)", samples);
    }
    if (m <= 2 * (size_t)samples) return hs_sah_sweep(b, m, vox, ru, s, c, out, err);
    size_t nev[3];
    hs_sah_weights wt;
    uint64_t wsum;
    hs_status st = hs__sah_box_events(b, m, s, nev, &wt, &wsum, err);
    if (st != HS_OK) return st;
    hs_sah_event *evs[3] = {s->ev[0], s->ev[1], s->ev[2]};
    return hs_sah_scan_events(evs, nev, wt, wsum, vox, ru, samples, s, c, out, err);
}
