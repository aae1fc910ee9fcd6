/* builders/bvh_cut.c: the `bvh-binned` and `bvh-hier` BVH builders, eager
 * and lazy (see bvh.h for the structure).
 *
 * Both work on a cut: a set of weighted elements, each a primitive
 * (weight 1) or an input-hierarchy node (weight: the primitives below it),
 * stored as its box. `bvh-binned` starts from every primitive (a soup
 * build, the analogue of Embree's medium-quality binned SAH builder);
 * `bvh-hier` from the hierarchy's root (Hunt, Mark & Fussell 2007, applied
 * to a BVH as its section 2.2 proposes).
 *
 * One node's decision:
 *  1. bvh-hier: refine the cut to at least a elements, FIFO (the node of
 *     smallest index first: the hierarchy is numbered breadth first), as
 *     the k-d hier builder does; x < a + F_I follows (step 3 may grow the
 *     cut past that: cut_max reports it). A cut whose weight is
 *     at most HS_BVH_MAX_LEAF (or at the depth cap) is refined down to its
 *     primitives: a leaf lists primitives.
 *  2. choose the split: each element goes to one side by its centroid (no
 *     duplication). Over at most SMALL elements the exact sweep (elements
 *     sorted by centroid per axis, every boundary costed); above, binning
 *     over the centroid bounds with `bins` bins per axis (samples
 *     parameter, default 32), the SAH of each bin boundary from the bins'
 *     boxes and weights. Cost: C_I + K_I (A_L W_L + A_R W_R) / A, A the
 *     node's box, A_L, A_R the boxes of the elements on each side. Nodes of
 *     at least REFINE_MIN (4096) elements get a second binning pass over
 *     the two bins beside the chosen boundary (refine_split).
 *  3. bvh-hier, straddlers: a cut node whose box crosses the chosen
 *     plane (on the split axis) by more than HS_BVH_STRADDLE (1/8) of the
 *     node's extent on that axis on both sides (min(s - lo, hi - s) > extent/8)
 *     is refined (replaced by its children), and the split is chosen again;
 *     at most STRADDLE_ROUNDS (2) rounds per node. Such a node would
 *     stretch its side's box far across the other side's; a node that
 *     pokes only a little over the plane stays whole. Refinements count
 *     in `refinements`, the cut in cut_max / cut_sum / cut_nodes.
 *  4. leaf when the cut is all primitives, at most HS_BVH_MAX_LEAF of them,
 *     and K_I * N is no more than the split's cost; else partition the
 *     elements in place (Hoare) and recurse. No split (all centroids equal):
 *     refine every cut node; primitives are halved in order.
 * Neither builder reads below the cut: a hierarchy node's record is read
 * when its parent is refined, a triangle when it enters a cut. bvh-hier
 * reports every read, refinement and cut to hs_accel_params.record
 * (build_record.h) for `check cut`: the plain cut of step 1 and, as
 * HS_REC_CUT_STRADDLE, the cut after each straddle round of step 3.
 *
 * The eager build recurses on one buffer: a node's elements are the
 * range [lo, top) at the buffer's end, refinement appends at top, the right
 * child is built first (it is then at the end), then the left. A lazy node
 * keeps its elements in its own state and is decided by the same code on a
 * copy at the buffer's start, so expanding every node gives the eager tree
 * node for node. Capacity n + nnodes elements (a cut never holds a node and
 * its descendants).
 * Counters: prims_touched (triangle bounds read), events (element-axis
 * binnings and sweep reads), candidates, sorted / sort_work (small sweeps),
 * sift (elements partitioned), refinements, cut figures, nodes, leaves,
 * leaf_refs, depth_max.
 * Complexity: bvh-binned O(n log n) (O(m) per node); bvh-hier O(x) per node
 * above the mesh level, then what bvh-binned does inside the refined
 * meshes; lazy: the expanded nodes' share.
 * Needs SSE2 (x86-64). */
#include <emmintrin.h>
#include <stdlib.h>
#include <string.h>

#include "accel_registry.h"
#include "build_record.h"
#include "bvh.h"

#define SMALL 16 /* exact sweep up to this many elements */
#define HS_BVH_STRADDLE 0.125
#define STRADDLE_ROUNDS 2
#define MAX_BINS 256
#ifndef HS_BVH_BIN_FILL
#define HS_BVH_BIN_FILL 4 /* elements per bin below which a node gets fewer bins */
#endif
#define BIN_FILL HS_BVH_BIN_FILL
#ifndef HS_BVH_REFINE_MIN
#define HS_BVH_REFINE_MIN 4096 /* nodes this large get refine_split's second pass */
#endif
#define REFINE_MIN HS_BVH_REFINE_MIN

typedef struct belem {
    _Alignas(16) float lo[3];
    uint32_t ref; /* href: node index, or primitive | HS_HREF_PRIM */
    float hi[3];
    uint32_t w; /* primitives represented */
} belem;
_Static_assert(sizeof(belem) == 32, "belem is two SSE words");

typedef struct cctx {
    hs_bvh *t;
    const hs_hier *h;
    int hier;
    unsigned a, bins;
    hs_sah sah;
    belem *buf;
    size_t cap;
    uint32_t *refs; /* leaf list scratch */
    size_t refs_cap;
    /* bvh-hier: the build record (build_record.h) or NULL; the node-id
     * scratch of its calls (one per hierarchy node); the next output
     * node's key; a + F_I + overshoot when the record asks for overshoot */
    const hs_build_record *rec;
    uint32_t *ids;
    uint32_t next_key;
    size_t target;
} cctx;

typedef struct csplit {
    int axis;
    double cost;
    float plane; /* world coordinate on axis */
    /* binned: bin boundary; exact: rank */
    unsigned bin, nbins;
    size_t rank;
    int exact;
    uint64_t wl, wr; /* binned: the sides' weights */
    __m128 cmin, scale;
    /* refined (fine != 0): fine bins over [fr0, ...) on axis, boundary fj */
    int fine;
    unsigned nfine, fj;
    float fr0, fscale;
    hs_aabb lbox, rbox;
} csplit;

/* ==== elements ========================================================== */

static inline void el_prim(cctx *x, belem *e, uint32_t p, hs_counters *c) {
    hs_aabb b = hs_tri_bounds(&x->h->tris[p]);
    HS_COUNT(c, prims_touched, 1);
    if (x->rec) x->rec->read_prim(x->rec->ctx, p);
    e->lo[0] = b.lo.x;
    e->lo[1] = b.lo.y;
    e->lo[2] = b.lo.z;
    e->hi[0] = b.hi.x;
    e->hi[1] = b.hi.y;
    e->hi[2] = b.hi.z;
    e->ref = hs_href_prim(p);
    e->w = 1;
}

static inline void el_node(cctx *x, belem *e, uint32_t i) {
    const hs_hnode *nd = &x->h->nodes[i];
    if (x->rec) x->rec->read_node(x->rec->ctx, i);
    e->lo[0] = nd->box.lo.x;
    e->lo[1] = nd->box.lo.y;
    e->lo[2] = nd->box.lo.z;
    e->hi[0] = nd->box.hi.x;
    e->hi[1] = nd->box.hi.y;
    e->hi[2] = nd->box.hi.z;
    e->ref = i;
    e->w = nd->nprims;
}

static inline int is_node(const belem *e) { return !hs_href_is_prim(e->ref); }

/* Replaces node element buf[i] by its children (the first in place, the
 * others at *top); returns how many node elements that adds (may be < 0). */
static long refine(cctx *x, size_t i, size_t *top, hs_counters *c) {
    const hs_hnode *nd = &x->h->nodes[x->buf[i].ref];
    HS_COUNT(c, refinements, 1);
    if (x->rec) x->rec->refine(x->rec->ctx, x->buf[i].ref);
    size_t slot = i;
    int first = 1;
    for (uint32_t k = 0; k < nd->ndirect; k++) {
        belem *e = first ? &x->buf[slot] : &x->buf[(*top)++];
        el_prim(x, e, nd->prim_first + k, c);
        first = 0;
    }
    for (uint32_t k = 0; k < nd->nchildren; k++) {
        belem *e = first ? &x->buf[slot] : &x->buf[(*top)++];
        el_node(x, e, nd->child_first + k);
        first = 0;
    }
    return (long)nd->nchildren - 1;
}

/* Refines node elements of [lo, top) until none is left. */
static void refine_all(cctx *x, size_t lo, size_t *top, hs_counters *c) {
    for (size_t i = lo; i < *top; i++)
        while (is_node(&x->buf[i])) refine(x, i, top, c);
}

/* ==== the build record ================================================== */

/* The hierarchy nodes of [lo, top) into x->ids; returns how many. */
static uint32_t cut_ids(cctx *x, size_t lo, size_t top) {
    uint32_t n = 0;
    for (size_t i = lo; i < top; i++)
        if (is_node(&x->buf[i])) x->ids[n++] = x->buf[i].ref;
    return n;
}

static void rec_begin(cctx *x, uint32_t key, size_t lo, size_t top) {
    if (!x->rec) return;
    uint32_t n = cut_ids(x, lo, top);
    x->rec->begin(x->rec->ctx, key, x->ids, n, (uint32_t)(top - lo));
}

static void rec_cut(cctx *x, int kind, size_t lo, size_t top) {
    if (!x->rec) return;
    uint32_t n = cut_ids(x, lo, top);
    x->rec->cut(x->rec->ctx, kind, (uint32_t)(top - lo), x->ids, n);
}

/* A decided node's end: leaf, or two children with fresh keys kl, kr. */
static void rec_end(cctx *x, int leaf, uint32_t *kl, uint32_t *kr) {
    if (!leaf) {
        *kl = ++x->next_key;
        *kr = ++x->next_key;
    }
    if (!x->rec) return;
    if (!leaf) {
        x->rec->child(x->rec->ctx, *kl);
        x->rec->child(x->rec->ctx, *kr);
    }
    x->rec->end(x->rec->ctx, leaf);
}

/* ==== summaries ========================================================= */

/* What a node's decision needs of its elements, computed by the parent's
 * partition (no extra pass over the elements): doubled-centroid bounds,
 * total weight, node elements. */
typedef struct cinfo {
    __m128 cmin, cmax;
    uint64_t wsum;
    uint64_t nnode;
} cinfo;

typedef struct cdec {
    int leaf, axis;
    size_t mid, top;
    hs_aabb lbox, rbox;
    cinfo ci[2]; /* the children's summaries */
} cdec;

static inline float area4(__m128 lo, __m128 hi) {
    float d[4];
    _mm_storeu_ps(d, _mm_sub_ps(hi, lo));
    return 2.0f * (d[0] * d[1] + d[1] * d[2] + d[2] * d[0]);
}

static inline hs_aabb box4(__m128 lo, __m128 hi) {
    float l[4], h[4];
    _mm_storeu_ps(l, lo);
    _mm_storeu_ps(h, hi);
    hs_aabb b = {{l[0], l[1], l[2]}, {h[0], h[1], h[2]}};
    return b;
}

/* Summary and box of [lo, top). */
static void summarize(const cctx *x, size_t lo, size_t top, cinfo *ci, hs_aabb *box) {
    const belem *e = x->buf;
    __m128 cmin = _mm_set1_ps(HUGE_VALF), cmax = _mm_set1_ps(-HUGE_VALF);
    __m128 bl = cmin, bh = cmax;
    uint64_t w = 0, nn = 0;
    for (size_t i = lo; i < top; i++) {
        __m128 l = _mm_load_ps(e[i].lo), h = _mm_load_ps(e[i].hi), cc = _mm_add_ps(l, h);
        cmin = _mm_min_ps(cmin, cc);
        cmax = _mm_max_ps(cmax, cc);
        bl = _mm_min_ps(bl, l);
        bh = _mm_max_ps(bh, h);
        w += e[i].w;
        nn += is_node(&e[i]);
    }
    ci->cmin = cmin;
    ci->cmax = cmax;
    ci->wsum = w;
    ci->nnode = nn;
    if (box) *box = box4(bl, bh);
}

/* ==== split choice ====================================================== */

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

static int choose(cctx *x, size_t lo, size_t top, const cinfo *ci, double area, csplit *sp,
                  hs_counters *c) {
    return top - lo <= SMALL ? choose_exact(x, lo, top, area, sp, c)
                             : choose_binned(x, lo, top, ci, area, sp, c);
}

/* Refines the node elements of [lo, top) that straddle the plane by more
 * than HS_BVH_STRADDLE of the node's extent on both sides; returns how
 * many it refined. */
static size_t refine_straddlers(cctx *x, size_t lo, size_t *top, const csplit *sp, hs_aabb box,
                                hs_counters *c) {
    int k = sp->axis;
    float ext = hs_vget(box.hi, k) - hs_vget(box.lo, k), s = sp->plane;
    double lim = HS_BVH_STRADDLE * ext;
    size_t end = *top, done = 0;
    for (size_t i = lo; i < end; i++) {
        belem *e = &x->buf[i];
        if (!is_node(e)) continue;
        if ((double)s - e->lo[k] > lim && (double)e->hi[k] - s > lim) {
            refine(x, i, top, c);
            done++;
        }
    }
    return done;
}

/* ==== partition ========================================================= */

/* Hoare partition by bin on the split axis; the children's summaries on
 * the way (every element is classified once). Returns the boundary. */
/* The side an element goes to: the rule its bins were counted by. */
static inline int left_of(const belem *e, const csplit *sp, __m128 btop, float fb) {
    if (sp->fine) return fine_idx(e, sp->axis, sp->fr0, sp->fscale, sp->nfine) < sp->fj;
    float f[4];
    _mm_storeu_ps(f, bin_of(e, sp->cmin, sp->scale, btop));
    return (float)(int)f[sp->axis] < fb;
}

static size_t partition_binned(cctx *x, size_t lo, size_t top, const csplit *sp, cinfo *cl,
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
static void order_exact(cctx *x, size_t lo, size_t top, int k) {
    size_t m = top - lo;
    uint32_t ids[SMALL];
    belem tmp[SMALL];
    const belem *e = x->buf + lo;
    sort_small(e, ids, m, k);
    for (size_t i = 0; i < m; i++) tmp[i] = e[ids[i]];
    memcpy(&x->buf[lo], tmp, m * sizeof *tmp);
}

/* ==== one node ========================================================== */

/* ci: the summary of [lo, top) (updated here when refinement changes
 * the cut); d gets the children's. */
static hs_status decide(cctx *x, size_t lo, size_t top, hs_aabb box, unsigned depth, cinfo *ci,
                        hs_counters *c, cdec *d) {
    d->leaf = 0;
    if (x->hier) {
        int changed = 0;
        while (top - lo < x->target && ci->nnode) {
            size_t best = SIZE_MAX;
            for (size_t i = lo; i < top; i++)
                if (is_node(&x->buf[i]) && (best == SIZE_MAX || x->buf[i].ref < x->buf[best].ref))
                    best = i;
            ci->nnode = (uint64_t)((long)ci->nnode + refine(x, best, &top, c));
            changed = 1;
        }
        rec_cut(x, HS_REC_CUT_PLAIN, lo, top);
        if (ci->nnode && (ci->wsum <= HS_BVH_MAX_LEAF || depth >= x->t->max_depth)) {
            refine_all(x, lo, &top, c);
            changed = 1;
        }
        if (changed) summarize(x, lo, top, ci, NULL);
        HS_COUNT_MAX(c, cut_max, top - lo);
        HS_COUNT(c, cut_sum, top - lo);
        HS_COUNT(c, cut_nodes, 1);
    }
    d->top = top;
    if (top - lo <= 1 || depth >= x->t->max_depth) {
        if (ci->nnode) refine_all(x, lo, &top, c);
        d->top = top;
        d->leaf = 1;
        return HS_OK;
    }
    double area = hs_aabb_area(box);
    csplit sp;
    memset(&sp, 0, sizeof sp);
    for (int round = 0;; round++) {
        if (!choose(x, lo, top, ci, area, &sp, c)) {
            if (ci->nnode) {
                refine_all(x, lo, &top, c);
                summarize(x, lo, top, ci, NULL);
                continue;
            }
            d->top = top;
            if (top - lo <= HS_BVH_MAX_LEAF) {
                d->leaf = 1;
                return HS_OK;
            }
            /* Every centroid equal: halves, in order. */
            d->axis = 0;
            d->mid = lo + (top - lo) / 2;
            HS_COUNT(c, sift, top - lo);
            summarize(x, lo, d->mid, &d->ci[0], &d->lbox);
            summarize(x, d->mid, top, &d->ci[1], &d->rbox);
            return HS_OK;
        }
        if (ci->nnode && round < STRADDLE_ROUNDS) {
            size_t r = refine_straddlers(x, lo, &top, &sp, box, c);
            if (r) {
                rec_cut(x, HS_REC_CUT_STRADDLE, lo, top);
                summarize(x, lo, top, ci, NULL);
                continue;
            }
        }
        break;
    }
    d->top = top;
    if (!ci->nnode && top - lo <= HS_BVH_MAX_LEAF &&
        hs_sah_leaf(&x->sah, (double)ci->wsum) <= sp.cost) {
        d->leaf = 1;
        return HS_OK;
    }
    d->axis = sp.axis;
    HS_COUNT(c, sift, top - lo);
    if (sp.exact) {
        order_exact(x, lo, top, sp.axis);
        d->mid = lo + sp.rank;
        summarize(x, lo, d->mid, &d->ci[0], &d->lbox);
        summarize(x, d->mid, top, &d->ci[1], &d->rbox);
    } else {
        d->mid = partition_binned(x, lo, top, &sp, &d->ci[0], &d->ci[1]);
        d->lbox = sp.lbox;
        d->rbox = sp.rbox;
    }
    return HS_OK;
}

static hs_status make_leaf(cctx *x, hs_bvh_node *n, size_t lo, size_t top, unsigned depth,
                           hs_counters *c, hs_err *err) {
    size_t m = top - lo;
    if (m > x->refs_cap) {
        uint32_t *r = hs_tryrealloc(x->refs, m * sizeof *r);
        if (!r) return hs_fail(err, HS_ERR_NOMEM, "out of memory (BVH leaf)");
        x->refs = r;
        x->refs_cap = m;
    }
    for (size_t i = 0; i < m; i++) x->refs[i] = hs_href_index(x->buf[lo + i].ref);
    return hs__bvh_leaf(x->t, n, x->refs, (uint32_t)m, depth, c, err);
}

/* A lazy node's state: its elements and their summary. */
typedef struct lstate {
    cinfo ci;
    uint64_t m;
    uint32_t key, pad; /* the build record's key of the node */
    belem e[];
} lstate;

/* ==== eager ============================================================= */

static hs_status build_rec(cctx *x, hs_bvh_node *n, uint32_t key, size_t lo, size_t top,
                           unsigned depth, cinfo *ci, hs_counters *c, hs_err *err) {
    cdec d;
    rec_begin(x, key, lo, top);
    hs_status st = decide(x, lo, top, n->box, depth, ci, c, &d);
    if (st != HS_OK) return st;
    uint32_t kl = 0, kr = 0;
    rec_end(x, d.leaf, &kl, &kr);
    if (d.leaf) return make_leaf(x, n, lo, d.top, depth, c, err);
    hs_bvh_node *ch = hs__bvh_pair(x->t);
    if (!ch) return hs_fail(err, HS_ERR_NOMEM, "out of memory (BVH nodes)");
    memset(ch, 0, 2 * sizeof *ch);
    ch[0].box = d.lbox;
    ch[1].box = d.rbox;
    ch[0].kind = ch[1].kind = HS_BVH_LEAF;
    hs__bvh_inner(x->t, n, d.axis, ch, depth, c);
    st = build_rec(x, &ch[1], kr, d.mid, d.top, depth + 1, &d.ci[1], c, err);
    if (st != HS_OK) return st;
    return build_rec(x, &ch[0], kl, lo, d.mid, depth + 1, &d.ci[0], c, err);
}

/* ==== lazy ============================================================== */

static lstate *state_new(const belem *e, size_t m, const cinfo *ci, uint32_t key) {
    lstate *s = hs_trymalloc(sizeof *s + m * sizeof *e);
    if (!s) return NULL;
    s->ci = *ci;
    s->m = m;
    s->key = key;
    s->pad = 0;
    memcpy(s->e, e, m * sizeof *e);
    return s;
}

static void lazy_free_state(void *ctx, void *state) {
    (void)ctx;
    free(state);
}

static void ctx_free(cctx *x) {
    if (!x) return;
    free(x->buf);
    free(x->refs);
    free(x->ids);
    free(x);
}

static void lazy_fini(void *ctx) { ctx_free(ctx); }

static hs_status lazy_expand(void *ctx, hs_bvh_node *n, hs_counters *c, hs_err *err) {
    cctx *x = ctx;
    const lstate *s = n->p.state;
    unsigned depth = n->count;
    memcpy(x->buf, s->e, s->m * sizeof *s->e);
    cdec d;
    cinfo ci = s->ci;
    rec_begin(x, s->key, 0, s->m);
    hs_status st = decide(x, 0, s->m, n->box, depth, &ci, c, &d);
    if (st != HS_OK) return st;
    uint32_t kl = 0, kr = 0;
    rec_end(x, d.leaf, &kl, &kr);
    if (d.leaf) return make_leaf(x, n, 0, d.top, depth, c, err);
    hs_bvh_node *ch = hs__bvh_pair(x->t);
    lstate *ls = ch ? state_new(x->buf, d.mid, &d.ci[0], kl) : NULL;
    lstate *rs = ls ? state_new(x->buf + d.mid, d.top - d.mid, &d.ci[1], kr) : NULL;
    if (!rs) {
        free(ls);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (expanding a BVH node)");
    }
    memset(ch, 0, 2 * sizeof *ch);
    ch[0].box = d.lbox;
    ch[1].box = d.rbox;
    hs__bvh_unbuilt(x->t, &ch[0], ls, depth + 1);
    hs__bvh_unbuilt(x->t, &ch[1], rs, depth + 1);
    hs__bvh_inner(x->t, n, d.axis, ch, depth, c);
    return HS_OK;
}

static const hs_bvh_lazy_ops lazy_ops = {lazy_expand, lazy_free_state, lazy_fini};

/* ==== the builders ====================================================== */

typedef struct cut_impl {
    int hier;
} cut_impl;

static void cut_defaults(const hs_accel_builder *b, hs_accel_params *p) {
    const cut_impl *im = b->impl;
    p->max_depth = 0;
    p->samples = 32;
    p->a = im->hier ? 16 : 0;
    p->order = HS_ACCEL_ORDER_FIFO;
}

static hs_status cut_build(const hs_accel_builder *b, const hs_hier *h, const hs_accel_params *pin,
                           hs_counters *c, hs_accel **out, hs_err *err) {
    const cut_impl *im = b->impl;
    hs_accel_params p = *pin;
    *out = NULL;
    hs_status st = hs__bvh_check_params(b, h, &p, err);
    if (st != HS_OK) return st;
    if (p.samples < 2 || p.samples > MAX_BINS)
        return hs_fail(err, HS_ERR_INPUT, "%s: %u bins (--samples): 2..%d", b->name, p.samples,
                       MAX_BINS);
    if (im->hier && p.a < 1) return hs_fail(err, HS_ERR_INPUT, "%s: a must be >= 1", b->name);
    if (im->hier && p.order != HS_ACCEL_ORDER_FIFO)
        return hs_fail(err, HS_ERR_INPUT, "%s: only the fifo refinement order is implemented",
                       b->name);
    double t0 = hs_now();
    hs_bvh *t = hs__bvh_new(h, p.max_depth);
    cctx *x = calloc(1, sizeof *x);
    size_t cap = (size_t)h->ntris + h->nnodes + 2;
    if (x) x->buf = hs_trymalloc(cap * sizeof *x->buf);
    if (!t || !x || !x->buf) {
        hs__bvh_free(t);
        ctx_free(x);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (%s)", b->name);
    }
    x->t = t;
    x->h = h;
    x->hier = im->hier;
    x->a = p.a;
    x->bins = p.samples;
    x->sah = p.sah;
    x->cap = cap;
    x->target = p.a;
    if (im->hier && p.record) {
        x->rec = p.record;
        x->ids = hs_trymalloc(((size_t)h->nnodes + 1) * sizeof *x->ids);
        if (!x->ids) {
            hs__bvh_free(t);
            ctx_free(x);
            return hs_fail(err, HS_ERR_NOMEM, "out of memory (%s)", b->name);
        }
        if (p.record->overshoot) x->target = (size_t)p.a + h->fanout_max + p.record->overshoot;
    }
    size_t m0;
    if (im->hier && h->nnodes && h->ntris) { /* (empty scene: no element, one empty leaf) */
        el_node(x, &x->buf[0], 0);
        m0 = 1;
    } else {
        for (uint32_t i = 0; i < h->ntris; i++) el_prim(x, &x->buf[i], i, c);
        m0 = h->ntris;
    }
    cinfo ci;
    summarize(x, 0, m0, &ci, NULL);
    if (p.lazy) {
        lstate *s = state_new(x->buf, m0, &ci, 0);
        if (!s) {
            hs__bvh_free(t);
            ctx_free(x);
            return hs_fail(err, HS_ERR_NOMEM, "out of memory (%s)", b->name);
        }
        t->lazy = &lazy_ops;
        t->ctx = x;
        hs__bvh_unbuilt(t, &t->root, s, 0);
    } else {
        st = build_rec(x, &t->root, 0, 0, m0, 0, &ci, c, err);
        ctx_free(x);
        if (st != HS_OK) {
            hs__bvh_free(t);
            return st;
        }
    }
    t->build_seconds = hs_now() - t0;
    return hs__bvh_accel(t, b, &p, out, err);
}

static const cut_impl binned_impl = {0}, hier_impl = {1};

const hs_accel_builder hs__bvh_binned_builder = {
    "bvh-binned",
    "bvh",
    "binned SAH over centroid bounds (--samples = bins, default 32)",
    HS__BVH_OPTS_COMMON | HS_AOPT_SAMPLES | HS_AOPT_LAZY,
    0,
    cut_defaults,
    cut_build,
    &binned_impl};

const hs_accel_builder hs__bvh_hier_builder = {
    "bvh-hier",
    "bvh",
    "from the input hierarchy: a cut of >= a nodes, one side by centroid",
    HS__BVH_OPTS_COMMON | HS_AOPT_A | HS_AOPT_SAMPLES | HS_AOPT_LAZY,
    0,
    cut_defaults,
    cut_build,
    &hier_impl};
