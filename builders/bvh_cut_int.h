/* builders/bvh_cut_int.h: what the `bvh-binned` / `bvh-hier` builders'
 * two files share (private to them): the element and context types, the
 * split description, the summaries, and the split choice and partition of
 * builders/bvh_split.c used by builders/bvh_cut.c's node decision. See
 * bvh_cut.c's header comment for the method. Needs SSE2 (x86-64). */
#ifndef HS_BVH_CUT_INT_H
#define HS_BVH_CUT_INT_H

#include <emmintrin.h>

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

static inline int is_node(const belem *e) { return !hs_href_is_prim(e->ref); }

/* The best split of the elements [lo, top) of x->buf (summary ci, node
 * box area): the exact sweep over at most SMALL elements, else binning
 * (with refine_split's second pass above REFINE_MIN). 0 when no split
 * exists (every centroid equal). */
int hs__bvhc_choose(cctx *x, size_t lo, size_t top, const cinfo *ci, double area, csplit *sp,
                    hs_counters *c);
/* Partitions [lo, top) by the binned split sp (Hoare); cl, cr get the
 * sides' summaries. Returns the boundary. */
size_t hs__bvhc_partition_binned(cctx *x, size_t lo, size_t top, const csplit *sp, cinfo *cl,
                                 cinfo *cr);
/* Orders [lo, top) by centroid on axis k (the exact split's order). */
void hs__bvhc_order_exact(cctx *x, size_t lo, size_t top, int k);

#endif
