/* builders/sah_eval.c: the sweep and scan split evaluators of sah_eval.h.
 *
 * Workload: called once per k-d node with the node's boxes: a few to a few
 * thousand per call in from-hierarchy builds (the cut), up to n (10^6+) at
 * the top of a soup scan. Every buffer comes from the scratch, grown
 * geometrically, so steady-state calls do not allocate. */
#include "sah_eval.h"

#include <math.h>
#include <stdlib.h>

struct hs_sah_scratch {
    hs_sah_event *ev[3]; /* per-axis event lists (sweep, scan refinement) */
    size_t evcap[3];
    hs_sah_event *tmp; /* radix sort buffer */
    size_t tmpcap;
    float *samp;       /* 3 * S sample positions */
    uint64_t *bins;    /* 3 * 3 * (S + 1) counters */
    size_t sampcap;    /* S the two above have room for */
};

hs_sah_scratch *hs_sah_scratch_new(void) {
    return hs_trycalloc(1, sizeof(hs_sah_scratch));
}

void hs_sah_scratch_free(hs_sah_scratch *s) {
    if (!s) return;
    for (int k = 0; k < 3; k++) hs_free(s->ev[k]);
    hs_free(s->tmp);
    hs_free(s->samp);
    hs_free(s->bins);
    hs_free(s);
}

/* Grows *buf to at least n events. */
static int grow(hs_sah_event **buf, size_t *cap, size_t n) {
    if (n <= *cap) return 1;
    size_t nc = *cap ? *cap : 256;
    while (nc < n) nc *= 2;
    hs_sah_event *p = hs_tryrealloc(*buf, nc * sizeof(hs_sah_event));
    if (!p) return 0;
    *buf = p;
    *cap = nc;
    return 1;
}

void hs_split_none(hs_split *s) {
    memset(s, 0, sizeof *s);
    s->cost = INFINITY;
    s->rank = INFINITY;
    s->planar_below = 1;
}

size_t hs_sah_events(const hs_wbox *b, size_t m, uint32_t base, int axis,
                     hs_sah_event *out) {
    size_t n = 0;
    for (size_t i = 0; i < m; i++) {
        float lo = hs_vget(b[i].box.lo, axis), hi = hs_vget(b[i].box.hi, axis);
        uint32_t e = base + (uint32_t)i;
        if (lo == hi) {
            out[n++] = hs_sah_event_make(lo, e, HS_EV_PLANAR);
        } else {
            out[n++] = hs_sah_event_make(lo, e, HS_EV_START);
            out[n++] = hs_sah_event_make(hi, e, HS_EV_END);
        }
    }
    return n;
}

/* ==== sorting ========================================================== */

static void insertion_sort(hs_sah_event *a, size_t n) {
    for (size_t i = 1; i < n; i++) {
        hs_sah_event v = a[i];
        size_t j = i;
        while (j > 0 && a[j - 1] > v) {
            a[j] = a[j - 1];
            j--;
        }
        a[j] = v;
    }
}

/* LSD radix sort on the position word (4 byte passes, a pass skipped when
 * all keys share that byte). Stable, so the element order within one
 * position is the input order. */
static void radix_sort(hs_sah_event *a, size_t n, hs_sah_event *tmp) {
    uint32_t hist[4][256];
    memset(hist, 0, sizeof hist);
    for (size_t i = 0; i < n; i++) {
        uint32_t k = (uint32_t)(a[i] >> 32);
        hist[0][k & 255]++;
        hist[1][(k >> 8) & 255]++;
        hist[2][(k >> 16) & 255]++;
        hist[3][k >> 24]++;
    }
    hs_sah_event *src = a, *dst = tmp;
    for (int p = 0; p < 4; p++) {
        uint32_t first = (uint32_t)(src[0] >> (32 + 8 * p)) & 255;
        if (hist[p][first] == n) continue; /* one bucket: nothing moves */
        uint32_t sum = 0;
        for (int b = 0; b < 256; b++) {
            uint32_t c = hist[p][b];
            hist[p][b] = sum;
            sum += c;
        }
        for (size_t i = 0; i < n; i++) {
            uint32_t b = (uint32_t)(src[i] >> (32 + 8 * p)) & 255;
            dst[hist[p][b]++] = src[i];
        }
        hs_sah_event *t = src;
        src = dst;
        dst = t;
    }
    if (src != a) memcpy(a, src, n * sizeof *a);
}

hs_status hs_sah_sort(hs_sah_event *ev, size_t n, hs_sah_scratch *s,
                      hs_counters *c, hs_err *err) {
    HS_COUNT(c, sorted, n);
    HS_COUNT(c, sort_work, hs_sort_cost(n));
    if (n <= 48) {
        insertion_sort(ev, n);
        return HS_OK;
    }
    if (n > UINT32_MAX) return hs_fail(err, HS_ERR_LIMIT, "event sort of %zu events", n);
    if (!grow(&s->tmp, &s->tmpcap, n))
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (sort of %zu events)", n);
    radix_sort(ev, n, s->tmp);
    return HS_OK;
}

void hs_sah_merge(const hs_sah_event *a, size_t na, const hs_sah_event *b,
                  size_t nb, hs_sah_event *out) {
    size_t i = 0, j = 0, k = 0;
    while (i < na && j < nb) out[k++] = (b[j] >> 32) < (a[i] >> 32) ? b[j++] : a[i++];
    while (i < na) out[k++] = a[i++];
    while (j < nb) out[k++] = b[j++];
}

/* ==== sweep ============================================================ */

/* Voxel geometry for costing planes on one axis. Candidates are ranked by
 * cost * (area / 2), which needs no division per plane:
 *   rank = C_I * H + K_I * (h_l * N_L + h_r * N_R)   (times 1 - bonus)
 * with h the half areas of the children and H the voxel's; the chosen
 * plane's cost is then computed with hs_sah_split itself. A voxel of zero
 * area (flat on two axes) has hs_sah_split's p = 1/2 for both children. */
typedef struct axis_geom {
    const hs_sah *sah;
    double lo, hi, s12, p12; /* other axes' extents: sum and product */
    double area, cih, ki, keep;
    int flat, zero;
} axis_geom;

static axis_geom geom(hs_aabb vox, int axis, const hs_sah *sah) {
    axis_geom g;
    g.sah = sah;
    g.area = hs_aabb_area(vox);
    g.flat = hs_aabb_flat(vox);
    g.zero = !(g.area > 0);
    g.lo = hs_vget(vox.lo, axis);
    g.hi = hs_vget(vox.hi, axis);
    int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    double d1 = (double)hs_vget(vox.hi, a1) - hs_vget(vox.lo, a1);
    double d2 = (double)hs_vget(vox.hi, a2) - hs_vget(vox.lo, a2);
    g.s12 = d1 + d2;
    g.p12 = d1 * d2;
    g.cih = sah->c_i * (g.zero ? 1.0 : g.area / 2);
    g.ki = sah->k_i;
    g.keep = 1.0 - sah->empty_bonus;
    return g;
}

static inline void take(const axis_geom *g, int axis, float p, int below,
                        double nl, double nr, double hl, double hr, double rank,
                        hs_split *best) {
    best->found = 1;
    best->axis = axis;
    best->pos = p;
    best->planar_below = below;
    best->rank = rank;
    best->nl = nl;
    best->nr = nr;
    best->hl_ = hl;
    best->hr_ = hr;
    best->area_ = g->area;
    best->flat_ = g->flat;
    best->sah_ = g->sah;
    best->dirty_ = 1;
}

/* The chosen plane's cost, by the one definition (sah.h). */
static void finish(hs_split *best) {
    if (!best->dirty_) return;
    best->cost = hs_sah_split(best->sah_, best->area_, 2 * best->hl_, 2 * best->hr_,
                              best->nl, best->nr, best->flat_);
    best->dirty_ = 0;
}

/* Costs the plane at p with counts below nl, above nr and np flat boxes on
 * it (tried on either side); updates best on a strictly better rank. */
static inline void cost_plane(const axis_geom *g, int axis, float p, uint64_t nl,
                              uint64_t nr, uint64_t np, hs_split *best) {
    double hl = 0.5, hr = 0.5;
    if (!g->zero) {
        hl = ((double)p - g->lo) * g->s12 + g->p12;
        hr = (g->hi - (double)p) * g->s12 + g->p12;
    }
    double a = (double)(nl + np), b = (double)nr;
    double r = g->cih + g->ki * (hl * a + hr * b);
    if ((a == 0 || b == 0) && !g->flat) r *= g->keep;
    if (r < best->rank) take(g, axis, p, 1, a, b, hl, hr, r, best);
    if (np) {
        a = (double)nl;
        b = (double)(nr + np);
        r = g->cih + g->ki * (hl * a + hr * b);
        if ((a == 0 || b == 0) && !g->flat) r *= g->keep;
        if (r < best->rank) take(g, axis, p, 0, a, b, hl, hr, r, best);
    }
}

/* Sweep from a state just above some position: nl boxes start at or below
 * it, nr end above it. Events must be sorted by position. b == NULL: every
 * weight is 1. */
static uint64_t sweep_from(const hs_sah_event *ev, size_t n, const hs_wbox *b,
                           uint64_t nl, uint64_t nr, int axis,
                           const axis_geom *g, hs_split *best) {
    uint64_t cands = 0;
    size_t i = 0;
    while (i < n) {
        uint32_t key = (uint32_t)(ev[i] >> 32);
        uint64_t cnt[4] = {0, 0, 0, 0};
        if (b) {
            do {
                cnt[hs_sah_event_type(ev[i])] += b[hs_sah_event_elem(ev[i])].weight;
                i++;
            } while (i < n && (uint32_t)(ev[i] >> 32) == key);
        } else {
            do {
                cnt[hs_sah_event_type(ev[i])]++;
                i++;
            } while (i < n && (uint32_t)(ev[i] >> 32) == key);
        }
        nr -= cnt[HS_EV_END] + cnt[HS_EV_PLANAR];
        float p = hs__sah_funkey(key);
        if ((double)p > g->lo && (double)p < g->hi) {
            cands++;
            cost_plane(g, axis, p, nl, nr, cnt[HS_EV_PLANAR], best);
        }
        nl += cnt[HS_EV_START] + cnt[HS_EV_PLANAR];
    }
    return cands;
}

void hs_sah_sweep_axis(const hs_sah_event *ev, size_t n, const hs_wbox *b,
                       size_t m, uint64_t wsum, int axis, hs_aabb vox,
                       const hs_sah *sah, hs_counters *c, hs_split *best) {
    if (!(hs_vget(vox.lo, axis) < hs_vget(vox.hi, axis))) return;
    axis_geom g = geom(vox, axis, sah);
    uint64_t k = sweep_from(ev, n, wsum == m ? NULL : b, 0, wsum, axis, &g, best);
    finish(best);
    best->candidates += k;
    HS_COUNT(c, candidates, k);
}

static uint64_t weight_sum(const hs_wbox *b, size_t m) {
    uint64_t w = 0;
    for (size_t i = 0; i < m; i++) w += b[i].weight;
    return w;
}

hs_status hs_sah_sweep(const hs_wbox *b, size_t m, hs_aabb vox,
                       const hs_sah *sah, hs_sah_scratch *s, hs_counters *c,
                       hs_split *out, hs_err *err) {
    hs_split_none(out);
    if (m >= HS_SAH_MAX_ELEMS)
        return hs_fail(err, HS_ERR_LIMIT, "%zu boxes in one node (limit %u)", m,
                       HS_SAH_MAX_ELEMS);
    if (m == 0) return HS_OK;
    uint64_t wsum = weight_sum(b, m);
    for (int k = 0; k < 3; k++) {
        if (!(hs_vget(vox.lo, k) < hs_vget(vox.hi, k))) continue;
        if (!grow(&s->ev[k], &s->evcap[k], 2 * m))
            return hs_fail(err, HS_ERR_NOMEM, "out of memory (events of %zu boxes)", m);
        size_t n = hs_sah_events(b, m, 0, k, s->ev[k]);
        hs_status st = hs_sah_sort(s->ev[k], n, s, c, err);
        if (st != HS_OK) return st;
        hs_sah_sweep_axis(s->ev[k], n, b, m, wsum, k, vox, sah, c, out);
    }
    return HS_OK;
}

/* ==== scan ============================================================= */

/* Number of samples s[0..ns) that are <= x (le = 1) or < x (le = 0), from a
 * uniform-grid guess corrected against the actual sample values. */
static inline uint32_t bin_of(const float *s, uint32_t ns, float x, double lo,
                              double scale, int le) {
    double f = ((double)x - lo) * scale;
    uint32_t j = f <= 0 ? 0 : (f >= ns ? ns : (uint32_t)f);
    if (le) {
        while (j < ns && s[j] <= x) j++;
        while (j > 0 && s[j - 1] > x) j--;
    } else {
        while (j < ns && s[j] < x) j++;
        while (j > 0 && s[j - 1] >= x) j--;
    }
    return j;
}

hs_status hs_sah_scan(const hs_wbox *b, size_t m, hs_aabb vox,
                      const hs_sah *sah, unsigned samples, hs_sah_scratch *s,
                      hs_counters *c, hs_split *out, hs_err *err) {
    if (samples < 2 || samples > 4096)
        return hs_fail(err, HS_ERR_INPUT, "scan samples must be in 2..4096 (got %u)", samples);
    if (m <= 2 * (size_t)samples) return hs_sah_sweep(b, m, vox, sah, s, c, out, err);
    hs_split_none(out);
    if (m >= HS_SAH_MAX_ELEMS)
        return hs_fail(err, HS_ERR_LIMIT, "%zu boxes in one node (limit %u)", m,
                       HS_SAH_MAX_ELEMS);
    size_t S = samples;
    if (S > s->sampcap) {
        float *sp = hs_tryrealloc(s->samp, 3 * S * sizeof(float));
        if (sp) s->samp = sp;
        uint64_t *bp = hs_tryrealloc(s->bins, 9 * (S + 1) * sizeof(uint64_t));
        if (bp) s->bins = bp;
        if (!sp || !bp) return hs_fail(err, HS_ERR_NOMEM, "out of memory (scan bins)");
        s->sampcap = S;
    }
    /* Samples strictly inside the voxel, strictly increasing (tiny voxels
     * may have fewer distinct floats than samples). */
    uint32_t ns[3];
    double scale[3], vlo[3];
    axis_geom g[3];
    float *samp[3];
    uint64_t *locnt[3], *hicnt[3], *plan[3];
    for (int k = 0; k < 3; k++) {
        g[k] = geom(vox, k, sah);
        samp[k] = s->samp + k * S;
        locnt[k] = s->bins + (3 * k + 0) * (S + 1);
        hicnt[k] = s->bins + (3 * k + 1) * (S + 1);
        plan[k] = s->bins + (3 * k + 2) * (S + 1);
        memset(locnt[k], 0, 3 * (S + 1) * sizeof(uint64_t));
        ns[k] = 0;
        vlo[k] = g[k].lo;
        scale[k] = 0;
        if (!(g[k].lo < g[k].hi)) continue;
        for (size_t i = 1; i <= S; i++) {
            float p = (float)(g[k].lo + (g[k].hi - g[k].lo) * (double)i / (double)(S + 1));
            if ((double)p > g[k].lo && (double)p < g[k].hi &&
                (ns[k] == 0 || p > samp[k][ns[k] - 1]))
                samp[k][ns[k]++] = p;
        }
        scale[k] = (double)(S + 1) / (g[k].hi - g[k].lo);
        if (ns[k] != S) scale[k] = (double)ns[k] / (g[k].hi - g[k].lo);
    }
    /* Binning: locnt[j] = weight of boxes with j samples <= lo, hicnt[j] =
     * weight with j samples < hi, plan[j] = flat boxes lying on sample j-1
     * (1-based j). Then below(sample i) = sum locnt[0..i], above(sample i) =
     * sum hicnt[i+1..ns] (0-based i). */
    for (size_t e = 0; e < m; e++) {
        uint64_t w = b[e].weight;
        for (int k = 0; k < 3; k++) {
            if (!ns[k]) continue;
            float lo = hs_vget(b[e].box.lo, k), hi = hs_vget(b[e].box.hi, k);
            uint32_t bl = bin_of(samp[k], ns[k], lo, vlo[k], scale[k], 1);
            uint32_t bh = lo == hi ? (bl && samp[k][bl - 1] == lo ? bl - 1 : bl)
                                   : bin_of(samp[k], ns[k], hi, vlo[k], scale[k], 0);
            locnt[k][bl] += w;
            hicnt[k][bh] += w;
            if (bl != bh) plan[k][bl] += w; /* flat, exactly on sample bl-1 */
        }
    }
    uint64_t wsum = weight_sum(b, m);
    int bestidx[3] = {-1, -1, -1};
    uint64_t cands = 0;
    for (int k = 0; k < 3; k++) {
        if (!ns[k]) continue;
        hs_split ax;
        hs_split_none(&ax);
        uint64_t nl = 0, nr = wsum;
        for (uint32_t i = 0; i < ns[k]; i++) {
            nl += locnt[k][i];
            nr -= hicnt[k][i];
            /* nl: boxes with lo < s_i (fewer than i+1 samples <= lo);
             * nr: boxes with hi > s_i (at least i+1 samples < hi). Flat boxes
             * on s_i are in neither. */
            double before = ax.rank;
            cost_plane(&g[k], k, samp[k][i], nl, nr, plan[k][i + 1], &ax);
            if (ax.rank < before) bestidx[k] = (int)i;
            cands++;
        }
        if (ax.rank < out->rank) *out = ax;
    }
    /* Refinement: exact candidates at box bounds strictly between the best
     * sample's neighbours, swept from the exact counts at the lower
     * neighbour A: below = lo <= A, above = hi > A. */
    double A[3], B[3];
    uint64_t nl0[3] = {0, 0, 0}, nr0[3] = {0, 0, 0};
    size_t nev[3] = {0, 0, 0};
    for (int k = 0; k < 3; k++) {
        if (bestidx[k] < 0) continue;
        int i = bestidx[k];
        A[k] = i > 0 ? (double)samp[k][i - 1] : g[k].lo;
        B[k] = (uint32_t)i + 1 < ns[k] ? (double)samp[k][i + 1] : g[k].hi;
        if (!grow(&s->ev[k], &s->evcap[k], 2 * m))
            return hs_fail(err, HS_ERR_NOMEM, "out of memory (scan refinement)");
    }
    for (size_t e = 0; e < m; e++) {
        uint64_t w = b[e].weight;
        for (int k = 0; k < 3; k++) {
            if (bestidx[k] < 0) continue;
            double lo = hs_vget(b[e].box.lo, k), hi = hs_vget(b[e].box.hi, k);
            if (lo <= A[k]) nl0[k] += w;
            if (hi > A[k]) nr0[k] += w;
            if (lo == hi) {
                if (lo > A[k] && lo < B[k])
                    s->ev[k][nev[k]++] = hs_sah_event_make((float)lo, (uint32_t)e, HS_EV_PLANAR);
            } else {
                if (lo > A[k] && lo < B[k])
                    s->ev[k][nev[k]++] = hs_sah_event_make((float)lo, (uint32_t)e, HS_EV_START);
                if (hi > A[k] && hi < B[k])
                    s->ev[k][nev[k]++] = hs_sah_event_make((float)hi, (uint32_t)e, HS_EV_END);
            }
        }
    }
    for (int k = 0; k < 3; k++) {
        if (bestidx[k] < 0 || !nev[k]) continue;
        hs_status st = hs_sah_sort(s->ev[k], nev[k], s, c, err);
        if (st != HS_OK) return st;
        cands += sweep_from(s->ev[k], nev[k], wsum == m ? NULL : b, nl0[k], nr0[k], k,
                            &g[k], out);
    }
    finish(out);
    out->candidates += cands;
    HS_COUNT(c, candidates, cands);
    return HS_OK;
}
