/* builders/bvh_split.c: the split choice of the `bvh-binned` / `bvh-hier`
 * builders (bvh_cut.c decides nodes with it): binned SAH over centroid
 * bounds with a second, finer pass around the chosen boundary on large
 * nodes, the exact sweep over small ones, and the partition by the chosen
 * split. Counters as bvh_cut.c's header says. Needs SSE2. */
#include <stdlib.h>
#include <string.h>

#include "bvh_cut_int.h"

static inline __m128 bin_of(const belem *e, __m128 cmin, __m128 scale, __m128 top) {
    __m128 cc = _mm_add_ps(_mm_load_ps(e->lo), _mm_load_ps(e->hi));
    __m128 f = _mm_mul_ps(_mm_sub_ps(cc, cmin), scale);
    return _mm_min_ps(_mm_max_ps(f, _mm_setzero_ps()), top);
}

/* Bins for m elements: 4 + m / BIN_FILL, at most the bins parameter (as
 * Embree's BinMapping: 4 + 0.05 m): a node's fixed cost (clearing and
 * sweeping 3 B bins) stays in proportion to its elements. */
static inline unsigned bins_for(const cctx *x, size_t m) {
    size_t b = 4 + m / BIN_FILL;
    return b < x->bins ? (unsigned)b : x->bins;
}

/* Areas of three boxes (lo k, hi k, k = 0..2) in lanes 0..2: the sweeps
 * cost the three axes at once. */
static inline __m128 area3(__m128 l0, __m128 l1, __m128 l2, __m128 h0, __m128 h1, __m128 h2) {
    __m128 d0 = _mm_sub_ps(h0, l0), d1 = _mm_sub_ps(h1, l1), d2 = _mm_sub_ps(h2, l2);
    __m128 d3 = _mm_setzero_ps();
    _MM_TRANSPOSE4_PS(d0, d1, d2, d3); /* d0: the boxes' x extents, d1: y, d2: z */
    __m128 s = _mm_add_ps(_mm_add_ps(_mm_mul_ps(d0, d1), _mm_mul_ps(d1, d2)), _mm_mul_ps(d2, d0));
    return _mm_add_ps(s, s);
}

/* Costs C_I + K_I (A_L W_L + A_R W_R) / A per axis lane (hs_sah_split's,
 * both sides non-empty: no bonus; A = 0: halves). */
static inline __m128 cost3(const cctx *x, float inv, __m128 al, __m128i wl, __m128 ar, __m128i wr) {
    __m128 fl = _mm_cvtepi32_ps(wl), fr = _mm_cvtepi32_ps(wr);
    __m128 t;
    if (inv > 0)
        t = _mm_mul_ps(_mm_add_ps(_mm_mul_ps(al, fl), _mm_mul_ps(ar, fr)), _mm_set1_ps(inv));
    else
        t = _mm_mul_ps(_mm_add_ps(fl, fr), _mm_set1_ps(0.5f));
    return _mm_add_ps(_mm_set1_ps((float)x->sah.c_i),
                      _mm_mul_ps(_mm_set1_ps((float)x->sah.k_i), t));
}

/* Refined binning: 0 below the fine range, 1 + fine bin inside it,
 * nfine + 1 above (doubled centroids, as the coarse bins). */
static inline unsigned fine_idx(const belem *e, int k, float r0, float fscale, unsigned nf) {
    float t = (e->lo[k] + e->hi[k] - r0) * fscale;
    if (!(t >= 0.0f)) return 0;
    if (t >= (float)nf) return nf + 1;
    return 1 + (unsigned)t;
}

/* Second pass for large nodes: nfine bins over the two coarse bins
 * beside the chosen boundary; takes the best fine boundary when it is
 * cheaper than the coarse one (the plane then need not lie on a coarse
 * bin boundary: 32 bins over a conference room's 10^6 centroids missed
 * splits the full sweep finds, C_SAM +6%). */
static void refine_split(cctx *x, size_t lo, size_t top, float r0, float r1, float inv, float bestc,
                         csplit *sp, hs_counters *c) {
    const belem *e = x->buf;
    const unsigned nf = x->bins;
    const int k = sp->axis;
    float fscale = (float)nf * (1.0f - 0x1p-12f) / (r1 - r0);
    if (!(fscale > 0) || !isfinite(fscale)) return;
    __m128 fl[MAX_BINS + 2], fh[MAX_BINS + 2];
    uint64_t fw[MAX_BINS + 2];
    const __m128 inf = _mm_set1_ps(HUGE_VALF), ninf = _mm_set1_ps(-HUGE_VALF);
    for (unsigned b = 0; b < nf + 2; b++) {
        fl[b] = inf;
        fh[b] = ninf;
        fw[b] = 0;
    }
    for (size_t i = lo; i < top; i++) {
        unsigned b = fine_idx(&e[i], k, r0, fscale, nf);
        fl[b] = _mm_min_ps(fl[b], _mm_load_ps(e[i].lo));
        fh[b] = _mm_max_ps(fh[b], _mm_load_ps(e[i].hi));
        fw[b] += e[i].w;
    }
    HS_COUNT(c, events, top - lo);
    float ra[MAX_BINS + 2];
    uint64_t rw[MAX_BINS + 2];
    __m128 l = inf, h = ninf;
    uint64_t w = 0;
    for (unsigned j = nf + 1; j >= 1; j--) {
        l = _mm_min_ps(l, fl[j]);
        h = _mm_max_ps(h, fh[j]);
        w += fw[j];
        rw[j] = w;
        ra[j] = w ? area4(l, h) : 0.0f;
    }
    l = inf;
    h = ninf;
    w = 0;
    int got = 0;
    unsigned bj = 0;
    uint64_t bwl = 0;
    for (unsigned j = 1; j <= nf + 1; j++) {
        l = _mm_min_ps(l, fl[j - 1]);
        h = _mm_max_ps(h, fh[j - 1]);
        w += fw[j - 1];
        if (!w || !rw[j]) continue;
        HS_COUNT(c, candidates, 1);
        float fwl = (float)w, fwr = (float)rw[j];
        float t = inv > 0 ? (area4(l, h) * fwl + ra[j] * fwr) * inv : (fwl + fwr) * 0.5f;
        float cost = (float)x->sah.c_i + (float)x->sah.k_i * t;
        if (cost < bestc) {
            got = 1;
            bestc = cost;
            bj = j;
            bwl = w;
        }
    }
    if (!got) return;
    l = inf;
    h = ninf;
    for (unsigned j = 0; j < bj; j++) {
        l = _mm_min_ps(l, fl[j]);
        h = _mm_max_ps(h, fh[j]);
    }
    sp->lbox = box4(l, h);
    l = inf;
    h = ninf;
    for (unsigned j = bj; j <= nf + 1; j++) {
        l = _mm_min_ps(l, fl[j]);
        h = _mm_max_ps(h, fh[j]);
    }
    sp->rbox = box4(l, h);
    sp->fine = 1;
    sp->nfine = nf;
    sp->fj = bj;
    sp->fr0 = r0;
    sp->fscale = fscale;
    sp->wl = bwl;
    sp->wr = rw[bj];
    sp->cost = bestc;
    sp->plane = 0.5f * (r0 + (float)(bj - 1) / fscale);
}

/* Binned SAH over [lo, top) (summary ci); 0 if every axis has one
 * centroid only. */
static int choose_binned(cctx *x, size_t lo, size_t top, const cinfo *ci, double area, csplit *sp,
                         hs_counters *c) {
    const belem *e = x->buf;
    const unsigned B = bins_for(x, top - lo);
    float mn[4], mx[4], sc[4];
    _mm_storeu_ps(mn, ci->cmin);
    _mm_storeu_ps(mx, ci->cmax);
    int any = 0;
    for (int k = 0; k < 3; k++) {
        float ext = mx[k] - mn[k];
        sc[k] = ext > 0 ? (float)B * (1.0f - 0x1p-12f) / ext : 0.0f;
        if (!(sc[k] > 0) || !isfinite(sc[k])) sc[k] = 0.0f;
        any |= sc[k] > 0;
    }
    sc[3] = 0.0f;
    if (!any) return 0;
    __m128 cmin = ci->cmin, scale = _mm_loadu_ps(sc), btop = _mm_set1_ps((float)(B - 1));
    __m128 blo[3][MAX_BINS], bhi[3][MAX_BINS];
    _Alignas(16) uint32_t bw[MAX_BINS][4];
    const __m128 inf = _mm_set1_ps(HUGE_VALF), ninf = _mm_set1_ps(-HUGE_VALF);
    for (unsigned b = 0; b < B; b++) {
        for (int k = 0; k < 3; k++) {
            blo[k][b] = inf;
            bhi[k][b] = ninf;
        }
        _mm_store_si128((__m128i *)bw[b], _mm_setzero_si128());
    }
    for (size_t i = lo; i < top; i++) {
        __m128 l = _mm_load_ps(e[i].lo), h = _mm_load_ps(e[i].hi);
        __m128i bi = _mm_cvttps_epi32(bin_of(&e[i], cmin, scale, btop));
        int b0 = _mm_cvtsi128_si32(bi), b1 = _mm_extract_epi16(bi, 2),
            b2 = _mm_extract_epi16(bi, 4);
        uint32_t w = e[i].w;
        blo[0][b0] = _mm_min_ps(blo[0][b0], l);
        bhi[0][b0] = _mm_max_ps(bhi[0][b0], h);
        bw[b0][0] += w;
        blo[1][b1] = _mm_min_ps(blo[1][b1], l);
        bhi[1][b1] = _mm_max_ps(bhi[1][b1], h);
        bw[b1][1] += w;
        blo[2][b2] = _mm_min_ps(blo[2][b2], l);
        bhi[2][b2] = _mm_max_ps(bhi[2][b2], h);
        bw[b2][2] += w;
    }
    HS_COUNT(c, events, 3 * (top - lo));
    __m128 ra[MAX_BINS];
    __m128i rw[MAX_BINS];
    {
        __m128 l0 = inf, l1 = inf, l2 = inf, h0 = ninf, h1 = ninf, h2 = ninf;
        __m128i w = _mm_setzero_si128();
        for (unsigned b = B - 1; b >= 1; b--) {
            l0 = _mm_min_ps(l0, blo[0][b]);
            l1 = _mm_min_ps(l1, blo[1][b]);
            l2 = _mm_min_ps(l2, blo[2][b]);
            h0 = _mm_max_ps(h0, bhi[0][b]);
            h1 = _mm_max_ps(h1, bhi[1][b]);
            h2 = _mm_max_ps(h2, bhi[2][b]);
            w = _mm_add_epi32(w, _mm_load_si128((const __m128i *)bw[b]));
            rw[b] = w;
            ra[b] = area3(l0, l1, l2, h0, h1, h2);
        }
    }
    const float inv = area > 0 ? (float)(1.0 / area) : 0.0f;
    int found = 0;
    float bestc = 0;
    {
        __m128 l0 = inf, l1 = inf, l2 = inf, h0 = ninf, h1 = ninf, h2 = ninf;
        __m128i w = _mm_setzero_si128();
        for (unsigned b = 1; b < B; b++) {
            l0 = _mm_min_ps(l0, blo[0][b - 1]);
            l1 = _mm_min_ps(l1, blo[1][b - 1]);
            l2 = _mm_min_ps(l2, blo[2][b - 1]);
            h0 = _mm_max_ps(h0, bhi[0][b - 1]);
            h1 = _mm_max_ps(h1, bhi[1][b - 1]);
            h2 = _mm_max_ps(h2, bhi[2][b - 1]);
            w = _mm_add_epi32(w, _mm_load_si128((const __m128i *)bw[b - 1]));
            __m128 cost = cost3(x, inv, area3(l0, l1, l2, h0, h1, h2), w, ra[b], rw[b]);
            _Alignas(16) float cs[4];
            _Alignas(16) uint32_t wl[4], wr[4];
            _mm_store_ps(cs, cost);
            _mm_store_si128((__m128i *)wl, w);
            _mm_store_si128((__m128i *)wr, rw[b]);
            for (int k = 0; k < 3; k++) {
                if (!(sc[k] > 0) || !wl[k] || !wr[k]) continue;
                HS_COUNT(c, candidates, 1);
                if (!found || cs[k] < bestc) {
                    found = 1;
                    bestc = cs[k];
                    sp->axis = k;
                    sp->bin = b;
                    sp->wl = wl[k];
                    sp->wr = wr[k];
                }
            }
        }
    }
    if (!found) return 0;
    sp->cost = bestc;
    int k = sp->axis;
    __m128 l = inf, h = ninf;
    for (unsigned b = 0; b < sp->bin; b++) {
        l = _mm_min_ps(l, blo[k][b]);
        h = _mm_max_ps(h, bhi[k][b]);
    }
    sp->lbox = box4(l, h);
    l = inf;
    h = ninf;
    for (unsigned b = sp->bin; b < B; b++) {
        l = _mm_min_ps(l, blo[k][b]);
        h = _mm_max_ps(h, bhi[k][b]);
    }
    sp->rbox = box4(l, h);
    sp->exact = 0;
    sp->fine = 0;
    sp->nbins = B;
    sp->cmin = cmin;
    sp->scale = scale;
    sp->plane = 0.5f * (mn[k] + (float)sp->bin / sc[k]);
    if (top - lo >= REFINE_MIN) {
        float r0 = mn[k] + (float)(sp->bin - 1) / sc[k], r1 = mn[k] + (float)(sp->bin + 1) / sc[k];
        if (r1 > r0) refine_split(x, lo, top, r0, r1, inv, bestc, sp, c);
    }
    return 1;
}

/* Order-preserving integer key of a float (-0 as +0). */
static inline uint32_t fkey(float f) {
    uint32_t u;
    if (f == 0.0f) f = 0.0f;
    memcpy(&u, &f, 4);
    return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}

/* ids[0..m) = 0..m-1 sorted by (centroid on axis k, position): one
 * insertion sort of 64-bit words (ties keep the elements' order, which
 * eager and lazy builds share). */
static void sort_small(const belem *e, uint32_t *ids, size_t m, int k) {
    uint64_t w[SMALL];
    for (size_t i = 0; i < m; i++) {
        uint64_t v = (uint64_t)fkey(e[i].lo[k] + e[i].hi[k]) << 32 | i;
        size_t j = i;
        while (j > 0 && w[j - 1] > v) {
            w[j] = w[j - 1];
            j--;
        }
        w[j] = v;
    }
    for (size_t i = 0; i < m; i++) ids[i] = (uint32_t)w[i];
}

/* Exact sweep over [lo, top), m = top - lo in 2..SMALL: the three axes'
 * orders swept in lockstep. */
static int choose_exact(cctx *x, size_t lo, size_t top, double area, csplit *sp, hs_counters *c) {
    const belem *e = x->buf + lo;
    size_t m = top - lo;
    uint32_t ids[3][SMALL];
    __m128 ra[SMALL];
    __m128i rw[SMALL];
    for (int k = 0; k < 3; k++) sort_small(e, ids[k], m, k);
    HS_COUNT(c, sorted, 3 * m);
    HS_COUNT(c, sort_work, 3 * hs_sort_cost(m));
    const __m128 inf = _mm_set1_ps(HUGE_VALF), ninf = _mm_set1_ps(-HUGE_VALF);
    {
        __m128 l0 = inf, l1 = inf, l2 = inf, h0 = ninf, h1 = ninf, h2 = ninf;
        __m128i w = _mm_setzero_si128();
        for (size_t i = m - 1; i >= 1; i--) {
            const belem *a = &e[ids[0][i]], *b = &e[ids[1][i]], *d = &e[ids[2][i]];
            l0 = _mm_min_ps(l0, _mm_load_ps(a->lo));
            l1 = _mm_min_ps(l1, _mm_load_ps(b->lo));
            l2 = _mm_min_ps(l2, _mm_load_ps(d->lo));
            h0 = _mm_max_ps(h0, _mm_load_ps(a->hi));
            h1 = _mm_max_ps(h1, _mm_load_ps(b->hi));
            h2 = _mm_max_ps(h2, _mm_load_ps(d->hi));
            w = _mm_add_epi32(w, _mm_set_epi32(0, (int)d->w, (int)b->w, (int)a->w));
            rw[i] = w;
            ra[i] = area3(l0, l1, l2, h0, h1, h2);
        }
    }
    const float inv = area > 0 ? (float)(1.0 / area) : 0.0f;
    int found = 0;
    float bestc = 0;
    __m128 l0 = inf, l1 = inf, l2 = inf, h0 = ninf, h1 = ninf, h2 = ninf;
    __m128i w = _mm_setzero_si128();
    for (size_t i = 1; i < m; i++) {
        const belem *a = &e[ids[0][i - 1]], *b = &e[ids[1][i - 1]], *d = &e[ids[2][i - 1]];
        l0 = _mm_min_ps(l0, _mm_load_ps(a->lo));
        l1 = _mm_min_ps(l1, _mm_load_ps(b->lo));
        l2 = _mm_min_ps(l2, _mm_load_ps(d->lo));
        h0 = _mm_max_ps(h0, _mm_load_ps(a->hi));
        h1 = _mm_max_ps(h1, _mm_load_ps(b->hi));
        h2 = _mm_max_ps(h2, _mm_load_ps(d->hi));
        w = _mm_add_epi32(w, _mm_set_epi32(0, (int)d->w, (int)b->w, (int)a->w));
        _Alignas(16) float cs[4];
        _mm_store_ps(cs, cost3(x, inv, area3(l0, l1, l2, h0, h1, h2), w, ra[i], rw[i]));
        for (int k = 0; k < 3; k++) {
            if (!found || cs[k] < bestc) {
                found = 1;
                bestc = cs[k];
                sp->axis = k;
                sp->rank = i;
            }
        }
    }
    HS_COUNT(c, candidates, 3 * (m - 1));
    HS_COUNT(c, events, 6 * m);
    int k = sp->axis;
    sp->cost = bestc;
    sp->plane = 0.25f * (e[ids[k][sp->rank - 1]].lo[k] + e[ids[k][sp->rank - 1]].hi[k] +
                         e[ids[k][sp->rank]].lo[k] + e[ids[k][sp->rank]].hi[k]);
    sp->exact = 1;
    return found;
}

int hs__bvhc_choose(cctx *x, size_t lo, size_t top, const cinfo *ci, double area, csplit *sp,
                    hs_counters *c) {
    return top - lo <= SMALL ? choose_exact(x, lo, top, area, sp, c)
                             : choose_binned(x, lo, top, ci, area, sp, c);
}

/* ==== partition ========================================================= */

/* The side an element goes to: the rule its bins were counted by. */
static inline int left_of(const belem *e, const csplit *sp, __m128 btop, float fb) {
    if (sp->fine) return fine_idx(e, sp->axis, sp->fr0, sp->fscale, sp->nfine) < sp->fj;
    float f[4];
    _mm_storeu_ps(f, bin_of(e, sp->cmin, sp->scale, btop));
    return (float)(int)f[sp->axis] < fb;
}

/* Hoare partition by bin on the split axis; the children's summaries on
 * the way (every element is classified once). Returns the boundary. */
size_t hs__bvhc_partition_binned(cctx *x, size_t lo, size_t top, const csplit *sp, cinfo *cl,
                                 cinfo *cr) {
    belem *e = x->buf;
    __m128 btop = _mm_set1_ps((float)(sp->nbins - 1));
    const float fb = (float)sp->bin;
    __m128 lmin = _mm_set1_ps(HUGE_VALF), lmax = _mm_set1_ps(-HUGE_VALF), rmin = lmin, rmax = lmax;
    uint64_t ln = 0, rn = 0;
    size_t i = lo, j = top;
    for (;;) {
        for (;;) {
            if (i == j) goto out;
            if (!left_of(&e[i], sp, btop, fb)) break;
            __m128 cc = _mm_add_ps(_mm_load_ps(e[i].lo), _mm_load_ps(e[i].hi));
            lmin = _mm_min_ps(lmin, cc);
            lmax = _mm_max_ps(lmax, cc);
            ln += is_node(&e[i]);
            i++;
        }
        for (;;) {
            if (i == j) goto out;
            if (left_of(&e[j - 1], sp, btop, fb)) break;
            __m128 cc = _mm_add_ps(_mm_load_ps(e[j - 1].lo), _mm_load_ps(e[j - 1].hi));
            rmin = _mm_min_ps(rmin, cc);
            rmax = _mm_max_ps(rmax, cc);
            rn += is_node(&e[j - 1]);
            j--;
        }
        belem tmp = e[i];
        e[i] = e[j - 1];
        e[j - 1] = tmp;
        /* now e[i] is left, e[j - 1] right */
        __m128 cl4 = _mm_add_ps(_mm_load_ps(e[i].lo), _mm_load_ps(e[i].hi));
        __m128 cr4 = _mm_add_ps(_mm_load_ps(e[j - 1].lo), _mm_load_ps(e[j - 1].hi));
        lmin = _mm_min_ps(lmin, cl4);
        lmax = _mm_max_ps(lmax, cl4);
        rmin = _mm_min_ps(rmin, cr4);
        rmax = _mm_max_ps(rmax, cr4);
        ln += is_node(&e[i]);
        rn += is_node(&e[j - 1]);
        i++;
        j--;
    }
out:
    cl->cmin = lmin;
    cl->cmax = lmax;
    cl->wsum = sp->wl;
    cl->nnode = ln;
    cr->cmin = rmin;
    cr->cmax = rmax;
    cr->wsum = sp->wr;
    cr->nnode = rn;
    return i;
}

/* Puts [lo, top) in the exact sweep's order on axis k. */
void hs__bvhc_order_exact(cctx *x, size_t lo, size_t top, int k) {
    size_t m = top - lo;
    uint32_t ids[SMALL];
    belem tmp[SMALL];
    const belem *e = x->buf + lo;
    sort_small(e, ids, m, k);
    for (size_t i = 0; i < m; i++) tmp[i] = e[ids[i]];
    memcpy(&x->buf[lo], tmp, m * sizeof *tmp);
}
