/* builders/sah_eval.h: cheapest split plane over weighted boxes (the SAH of
 * sah.h), exact (sweep) or approximate (scan). Private to builders/; used by
 * the scan, hier and hier-scan k-d methods.
 *
 * Input: m weighted boxes, each clipped to the node's voxel (so every bound
 * lies in [vox.lo, vox.hi]); weight = primitives the box stands for (1 for a
 * primitive, a hierarchy node's nprims for a cut node). A candidate plane
 * on axis k at s splits the voxel; a box is counted below when lo_k < s,
 * above when hi_k > s (a straddler on both sides), and a box flat in k lying
 * exactly on s goes to the cheaper side (Wald & Havran 2006's planar rule;
 * hs_split.planar_below says which). Only planes strictly inside the voxel
 * are candidates (children of zero width are never proposed).
 *
 *  sweep  exact: per axis, start/end/planar events at the box bounds are
 *         sorted and swept; every distinct event position strictly inside
 *         the voxel is costed. O(m log m). Callers that keep their events
 *         sorted from node to node (the hier method) call hs_sah_sweep_axis
 *         directly on them: O(m).
 *  scan   approximate (Hunt, Mark & Stoll 2006, "Fast kd-tree construction
 *         with an adaptive error-bounded heuristic"): S samples per axis at
 *         equal spacing, counts from binning each box's min and max bound
 *         (O(m + S) per axis, exact at the samples), then an exact sweep of
 *         the box bounds that fall between the best sample's two neighbours
 *         on each axis (adaptive refinement: without it fixed samples can
 *         never cut exactly at a flat sheet or at a vertex shared by many
 *         triangles; DESIGN.md pitfalls). For m <= 2 S it is the sweep.
 * The result depends only on the multiset of boxes (weights are summed in
 * integers; ties go to the first candidate in (axis, position) order, planar
 * below before above), so callers may pass boxes in any order and get the
 * same plane: this is what lets lazy and eager builds agree.
 *
 * Counters: candidates (distinct planes costed), sorted and sort_work (each
 * event sort). The caller counts sift, refinements and prims_touched.
 * Ownership: boxes are borrowed for the call; a scratch holds reusable
 * buffers (one per thread, freed with hs_sah_scratch_free).
 * Thread-safety: reentrant with one scratch per thread.
 * Limits: m < 2^30 boxes per call (HS_SAH_MAX_ELEMS), else HS_ERR_LIMIT. */
#ifndef HS_SAH_EVAL_H
#define HS_SAH_EVAL_H

#include <math.h>
#include <string.h>

#include "counters.h"
#include "sah.h"

typedef struct hs_wbox {
    hs_aabb box;     /* clipped to the voxel; never empty */
    uint32_t weight; /* primitives represented, >= 1 */
    uint32_t id;     /* caller's tag (primitive index, hs_href); not read */
} hs_wbox;

typedef struct hs_split {
    int found;        /* 1: a candidate exists (its cost may exceed a leaf) */
    int axis;         /* 0, 1, 2 */
    float pos;        /* strictly inside the voxel on axis */
    int planar_below; /* boxes flat on the plane: 1 below, 0 above */
    double cost;      /* hs_sah_split of the plane; +inf when !found */
    double nl, nr;    /* weighted counts below / above (planar included) */
    uint64_t candidates; /* planes costed by this call */
    /* internal: ranking (cost * area / 2) and the chosen plane's inputs, so
     * that hs_sah_split runs once per call, not per improvement */
    double rank, hl_, hr_, area_;
    const hs_sah *sah_;
    int flat_, dirty_;
} hs_split;

#define HS_SAH_MAX_ELEMS (1u << 30)

/* ==== events ============================================================
 * An event is one 64-bit key: the position's order-preserving bit pattern
 * in the high word, then (element index << 2 | type). Sorting keys sorts by
 * position; -0 is stored as +0 so equal positions have equal high words. */
typedef uint64_t hs_sah_event;
enum { HS_EV_END = 0, HS_EV_PLANAR = 1, HS_EV_START = 2 };

static inline uint32_t hs__sah_fkey(float f) {
    uint32_t u;
    if (f == 0.0f) f = 0.0f; /* -0 -> +0 */
    memcpy(&u, &f, 4);
    return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}
static inline float hs__sah_funkey(uint32_t k) {
    uint32_t u = (k & 0x80000000u) ? (k & 0x7fffffffu) : ~k;
    float f;
    memcpy(&f, &u, 4);
    return f;
}
static inline hs_sah_event hs_sah_event_make(float pos, uint32_t elem,
                                             unsigned type) {
    return ((uint64_t)hs__sah_fkey(pos) << 32) | ((uint64_t)elem << 2) | type;
}
static inline float hs_sah_event_pos(hs_sah_event e) {
    return hs__sah_funkey((uint32_t)(e >> 32));
}
static inline uint32_t hs_sah_event_elem(hs_sah_event e) {
    return (uint32_t)e >> 2;
}
static inline unsigned hs_sah_event_type(hs_sah_event e) {
    return (unsigned)e & 3u;
}
/* Same element index replaced (keeps position and type). */
static inline hs_sah_event hs_sah_event_renumber(hs_sah_event e, uint32_t elem) {
    return (e & 0xffffffff00000003ull) | ((uint64_t)elem << 2);
}

/* Writes the events of boxes b[0..m) on axis (1 per flat box, 2 otherwise;
 * element index = position in b, plus 'base') to out (room for 2 m) and
 * returns how many. Unsorted. */
size_t hs_sah_events(const hs_wbox *b, size_t m, uint32_t base, int axis,
                     hs_sah_event *out);

typedef struct hs_sah_scratch hs_sah_scratch;
hs_sah_scratch *hs_sah_scratch_new(void); /* NULL on OOM */
void hs_sah_scratch_free(hs_sah_scratch *s);

/* Sorts n events by position (radix sort; insertion sort when small).
 * Counts sorted += n, sort_work += hs_sort_cost(n). HS_ERR_NOMEM on OOM. */
hs_status hs_sah_sort(hs_sah_event *ev, size_t n, hs_sah_scratch *s,
                      hs_counters *c, hs_err *err);

/* Merges two sorted event arrays into out (na + nb slots). */
void hs_sah_merge(const hs_sah_event *a, size_t na, const hs_sah_event *b,
                  size_t nb, hs_sah_event *out);

/* Sweeps n position-sorted events of one axis (element indices index
 * b[0..m); wsum = their total weight) and replaces *best when a plane is
 * strictly cheaper. Order of events at one position does not matter.
 * Counts candidates (also into best->candidates). */
void hs_sah_sweep_axis(const hs_sah_event *ev, size_t n, const hs_wbox *b,
                       size_t m, uint64_t wsum, int axis, hs_aabb vox,
                       const hs_sah *sah, hs_counters *c, hs_split *best);

/* Sets *s to "no candidate" (cost +inf). */
void hs_split_none(hs_split *s);

/* Exact cheapest plane over b[0..m). */
hs_status hs_sah_sweep(const hs_wbox *b, size_t m, hs_aabb vox,
                       const hs_sah *sah, hs_sah_scratch *s, hs_counters *c,
                       hs_split *out, hs_err *err);

/* Approximate cheapest plane: 'samples' per axis (2..4096), refined near the
 * best sample of each axis; the exact sweep when m <= 2 * samples. */
hs_status hs_sah_scan(const hs_wbox *b, size_t m, hs_aabb vox,
                      const hs_sah *sah, unsigned samples, hs_sah_scratch *s,
                      hs_counters *c, hs_split *out, hs_err *err);

/* Where a box goes after the split (the rule the evaluators count by). */
enum { HS_SIDE_NONE = 0, HS_SIDE_BELOW = 1, HS_SIDE_ABOVE = 2, HS_SIDE_BOTH = 3 };
static inline int hs_sah_side(const hs_aabb *b, int axis, float pos,
                              int planar_below) {
    float lo = hs_vget(b->lo, axis), hi = hs_vget(b->hi, axis);
    if (lo == pos && hi == pos) return planar_below ? HS_SIDE_BELOW : HS_SIDE_ABOVE;
    return (lo < pos ? HS_SIDE_BELOW : 0) | (hi > pos ? HS_SIDE_ABOVE : 0);
}

/* Box b clipped to the child voxel on the split axis. */
static inline hs_aabb hs_sah_clip_below(hs_aabb b, int axis, float pos) {
    if (axis == 0) b.hi.x = hs_minf(b.hi.x, pos);
    else if (axis == 1) b.hi.y = hs_minf(b.hi.y, pos);
    else b.hi.z = hs_minf(b.hi.z, pos);
    return b;
}
static inline hs_aabb hs_sah_clip_above(hs_aabb b, int axis, float pos) {
    if (axis == 0) b.lo.x = hs_maxf(b.lo.x, pos);
    else if (axis == 1) b.lo.y = hs_maxf(b.lo.y, pos);
    else b.lo.z = hs_maxf(b.lo.z, pos);
    return b;
}

#endif
