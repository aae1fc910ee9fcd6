/* builders/sah_eval.h: the SAH engine: split events, their sort, and the
 * cheapest split plane over weighted elements (the SAH of sah.h), exact
 * (sweep) or approximate (scan). Private to builders/; used by every k-d
 * method (sort, sort-clip: kd_sort.c; hier, hier-scan: kd_hier.c; scan:
 * kd_scan.c). Sources: sah_sort.c (sort, merge, scratch), sah_sweep.c (the
 * exact sweep, the box API's events), sah_scan.c (binning, refinement).
 *
 * Elements are boxes with weights (primitives represented: 1 for a
 * primitive, a hierarchy node's nprims for a cut node). A candidate plane on
 * axis k at s splits the voxel; an element counts below when lo_k < s, above
 * when hi_k > s (a straddler on both sides), and an element flat in k lying
 * exactly on s goes to the cheaper side (Wald & Havran 2006's planar rule;
 * hs_split.planar_below says which). Only planes strictly inside the voxel
 * are candidates, so no child of zero width is ever proposed (flat elements
 * on a voxel face get a plane just inside it, 2^-20 of the extent away),
 * and none that leaves a child only a few floats thin beside elements or
 * cuts only empty space off a slab (the thin-slab and slab rules, below).
 * Bounds outside
 * the voxel are fine (an element straddling the voxel keeps its bounds; the
 * counts at positions inside the voxel are the same as with clipped ones).
 *
 * Per axis an element gives a start and an end event at its bounds, or one
 * planar event when flat there; an event is one 64-bit word (position key,
 * type, 30-bit element id) and the caller says how ids map to weights.
 *  sweep  exact: events sorted by position are swept and every distinct
 *         position strictly inside the voxel is costed: O(m) on sorted
 *         events (callers keep them sorted from node to node), plus
 *         O(m log m) to sort them.
 *  scan   approximate (Hunt, Mark & Stoll 2006, "Fast kd-tree construction
 *         with an adaptive error-bounded heuristic"): S samples per axis at
 *         equal spacing, counts from binning each event (O(m + S) per axis,
 *         exact at the samples, events in any order), then adaptive
 *         refinement on each axis between the best sample's two
 *         neighbours: their events are binned again at S samples inside
 *         that interval, and so on, until at most 4 S events are left (or
 *         the interval stops halving: many events at one position), which
 *         are sorted and swept exactly. O(m) per axis: each level keeps
 *         about 2 / (S + 1) of the events. (Fixed samples alone can never
 *         cut exactly at a flat sheet or at a vertex shared by many
 *         triangles.)
 * The result depends only on the multiset of elements (weights are summed
 * in integers; among equal costs the first candidate in (axis, position)
 * order wins, planar-below before planar-above), so the order of elements
 * and events never changes the plane: lazy and eager builds agree.
 *
 * Counters: candidates (distinct planes costed), events (events read: a
 * sweep reads each once, a scan each once to bin and its refinement those
 * it passes over), sorted and sort_work (each event sort). Callers count
 * sift, refinements and prims_touched.
 * Ownership: inputs are borrowed for the call; a scratch holds reusable
 * buffers (one per thread, freed with hs_sah_scratch_free).
 * Thread-safety: reentrant with one scratch per thread.
 * Limits: ids < 2^30 (HS_SAH_MAX_IDS); the box API takes m < 2^30 boxes. */
#ifndef HS_SAH_EVAL_H
#define HS_SAH_EVAL_H

#include <math.h>
#include <string.h>

#include "counters.h"
#include "sah.h"

typedef struct hs_split {
    int found;           /* 1: a candidate exists (its cost may exceed a leaf) */
    int axis;            /* 0, 1, 2 */
    float pos;           /* strictly inside the voxel on axis */
    int planar_below;    /* elements flat on the plane: 1 below, 0 above */
    double cost;         /* hs_sah_split of the plane; +inf when !found */
    double nl, nr;       /* weighted counts below / above (planar included) */
    uint64_t candidates; /* planes costed by this call */
    /* internal: ranking (cost * area / 2) and the chosen plane's inputs, so
     * that hs_sah_split runs once per call, not per improvement */
    double rank, hl_, hr_, area_;
    const hs_sah *sah_;
    int flat_, dirty_;
} hs_split;

/* What a caller asks of an evaluation (a build's options, fixed for the
 * build, so lazy and eager trees agree):
 *  sah           the cost constants
 *  thin          1: the thin-slab and slab rules (below) apply; 0: every
 *                plane strictly inside the voxel is a candidate
 *  faces         1: face candidates (below); 0: none
 *  stop_at_face  sweep: 1 reads each list only up to the voxel's high face
 *                (the sort methods' lists keep straddlers' far events,
 *                where no candidate lies); 0 reads to the sentinel. The
 *                plane is the same; only the `events` count differs.
 *  part          the partition semantics (how an element is counted on
 *                the two sides and what the children's areas are):
 *                HS_SAH_PART_VOXEL, the k-d split: an element counts on
 *                every side its bounds reach into (straddlers on both) and
 *                the children are the voxel's halves. A partition without
 *                straddlers (a BVH's centroid split) gives each element
 *                one planar event at its centroid, so the same sort,
 *                binning and sweep count every element on one side; its
 *                children's areas are the bounds of their elements, a
 *                second value of `part` with its own area rule in
 *                cost_face (sah_impl.h), the one place areas are computed.
 *                Only HS_SAH_PART_VOXEL exists today. */
typedef enum hs_sah_part { HS_SAH_PART_VOXEL = 0 } hs_sah_part;

typedef struct hs_sah_rules {
    const hs_sah *sah;
    int thin, faces, stop_at_face;
    int flat; /* the flat rule (below): 0 off, 1 flat voxels, 2 thin ones too */
    hs_sah_part part;
} hs_sah_rules;

/* The flat rule (hs_sah_rules.flat): straddlers must cost something in
 * flat and thin voxels.
 *  flat >= 1: in a voxel of zero extent on some axis (and nonzero area),
 *     planes are costed as if that extent were HS_SAH_FLAT_EXT (1/4) of
 *     the voxel's largest extent dmax: the children's areas and the
 *     voxel's come from the raised extents; the planes themselves and
 *     every other rule see the real voxel.
 *  flat == 2, also: in a voxel whose extent on some axis is nonzero but
 *     under HS_SAH_FLAT_REL (1/16) of dmax, holding a weight of at least
 *     HS_SAH_FLAT_MIN (64), when the cheapest plane makes more than
 *     HS_SAH_FLAT_STRADDLE (1/2) of the weight straddle it
 *     (nl + nr - w > w / 2), the planes are costed again with every such
 *     extent raised the same way, and the cheapest of that second pass is
 *     the answer (then compared with the leaf as usual).
 * Why: the SAH charges a straddler on both sides by the children's areas,
 * SA_L/SA + SA_R/SA = 1 + (the new face's area) / SA. In a flat voxel that
 * sum is exactly 1 and in a thin one next to 1, so straddlers cost nothing
 * and any plane that separates a few elements pays: over overlapping
 * coplanar triangles every builder grew the tree complete to the depth
 * cap (5,000 triangles at depth 16: 129k nodes and 71.8 M references; at
 * the default cap out of memory; 1e-3 thick, 153 M). With the raised
 * extent a straddler costs about what it costs in a cube-like voxel.
 * No generated family has a flat voxel (planes are strictly inside, so a
 * child is flat only where the root is), and their thin voxels (floors,
 * walls, the slabs the face candidates cut off sheets on a face) have few
 * straddlers at their best plane or small weights, so their trees do not
 * change but for a few nodes (README "Hard cases: coplanar"). The cost is
 * a second evaluation where the second pass applies. On a cut that holds
 * hierarchy nodes the from-hierarchy methods run the second pass only
 * when, besides this test, more than half of the cut's primitives (at
 * least HS_SAH_FLAT_MIN) straddle the first pass's plane (builders/
 * kd_cut.c: a cut node straddling a thin voxel is usually refined further
 * down; weighing it at once made conference's hier trees 4.6% costlier).
 * sort-clip adds a stop of its own (builders/kd_sort.c, clip_stop). */
#define HS_SAH_FLAT_REL 0x1p-4
#define HS_SAH_FLAT_EXT 0.25
#define HS_SAH_FLAT_STRADDLE 0.5
#define HS_SAH_FLAT_MIN 64

/* The flat rule's test: 1 when the plane *b, found by the first pass over
 * voxel vox (elements of total weight wsum), is to be costed again with
 * the extents raised (flat == 2, a thin voxel, more than half of the
 * weight straddling, at least the least weight). */
static inline int hs_sah_flat_again(const hs_sah_rules *ru, hs_aabb vox, uint64_t wsum,
                                    const hs_split *b) {
    /* The test that is false at nearly every node of ordinary scenes
     * first (a well-predicted branch). */
    if (ru->flat < 2 || !b->found) return 0;
    if (!(b->nl + b->nr - (double)wsum > HS_SAH_FLAT_STRADDLE * (double)wsum)) return 0;
    if (wsum < HS_SAH_FLAT_MIN || !(hs_aabb_area(vox) > 0)) return 0;
    double dm = 0, lo = INFINITY;
    for (int k = 0; k < 3; k++) {
        double e = (double)hs_vget(vox.hi, k) - hs_vget(vox.lo, k);
        dm = e > dm ? e : dm;
        lo = e < lo ? e : lo;
    }
    return lo < HS_SAH_FLAT_REL * dm && lo > 0;
}

/* sah, thin = faces = 1, flat = 2, stop_at_face = 0, HS_SAH_PART_VOXEL. */
void hs_sah_rules_default(hs_sah_rules *r, const hs_sah *sah);

/* Sets *s to "no candidate" (cost +inf). */
void hs_split_none(hs_split *s);

/* ==== events ============================================================
 * Bits 63..32: the position's order-preserving key (-0 stored as +0, so
 * equal positions have equal keys); 31..30: type; 29..0: element id. The
 * word order is (position, type, id): end < planar < start at one place. */
typedef uint64_t hs_sah_event;
enum { HS_EV_END = 0, HS_EV_PLANAR = 1, HS_EV_START = 2 };
#define HS_SAH_MAX_IDS (1u << 30)
#define HS_SAH_ID_MASK (HS_SAH_MAX_IDS - 1u)
/* Ends a sorted list for hs_sah_sweep3 (greater than every event). */
#define HS_SAH_SENTINEL UINT64_MAX

static inline uint32_t hs_sah_fkey(float f) {
    uint32_t u;
    if (f == 0.0f) f = 0.0f; /* -0 -> +0 */
    memcpy(&u, &f, 4);
    return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}
static inline float hs_sah_funkey(uint32_t k) {
    uint32_t u = (k & 0x80000000u) ? (k & 0x7fffffffu) : ~k;
    float f;
    memcpy(&f, &u, 4);
    return f;
}
static inline hs_sah_event hs_sah_event_make(float pos, unsigned type, uint32_t id) {
    return ((uint64_t)hs_sah_fkey(pos) << 32) | ((uint64_t)type << 30) | id;
}
static inline uint32_t hs_sah_event_key(hs_sah_event e) { return (uint32_t)(e >> 32); }
static inline float hs_sah_event_pos(hs_sah_event e) { return hs_sah_funkey((uint32_t)(e >> 32)); }
static inline unsigned hs_sah_event_type(hs_sah_event e) { return (unsigned)(e >> 30) & 3u; }
static inline uint32_t hs_sah_event_id(hs_sah_event e) { return (uint32_t)e & HS_SAH_ID_MASK; }
/* The sort order: (position, type). */
static inline uint64_t hs_sah_event_order(hs_sah_event e) { return e >> 30; }

/* ==== face candidates ====================================================
 * The one definition shared by every exact evaluator (this file's sweep and
 * scan refinement, and the sort / sort-clip k-d methods): on an axis with
 * voxel extent [lo, hi], the planes lo + d and hi - d with d = (hi - lo) *
 * 2^-20 computed in float (a relative offset, not the next float: a plane
 * one float off a face at 0 would be a denormal). A plane is a candidate
 * where flat elements lie on its face and no event lies between the face
 * and the plane (inclusive of the plane). Keys are hs_sah_fkey's; 0 where
 * the offset vanishes in float (the plane would not be strictly inside). */
static inline void hs_sah_face_keys(float lo, float hi, uint32_t *kin, uint32_t *kdn) {
    float d = (hi - lo) * 0x1p-20f;
    float pin = lo + d, pdn = hi - d;
    *kin = pin > lo && pin < hi ? hs_sah_fkey(pin) : 0;
    *kdn = pdn > lo && pdn < hi ? hs_sah_fkey(pdn) : 0;
}

/* The sliver guard: face candidates on an axis only when the voxel's face
 * across that axis (p12 = the product of the other two extents, in double)
 * is at least 2^-20 of half the voxel's area (hs_aabb_area): a child of a
 * sliver would have next to no area and hide its elements at no cost
 * area <= 0: never. */
static inline int hs_sah_face_guard(double p12, double area) {
    return area > 0 && p12 >= 0x1p-20 * (area / 2);
}

/* ==== thin slabs =========================================================
 * The two rules shared by every evaluator (this file's sweep, scan samples
 * and refinement, and the sort / sort-clip k-d methods), one definition.
 * Thin-slab rule: on an axis whose voxel faces are lo < hi (keys
 * klo < khi), a plane at p (key kp, strictly inside) leaves a thin child
 * below when that child is both fewer than HS_SAH_MIN_WIDTH floats wide
 * (kp - klo < 16 in hs_sah_fkey steps: one per float in order, -0 and +0
 * two of them) and narrower than HS_SAH_MIN_REL (2^-10) of the voxel's
 * largest extent dmax (p - lo < 2^-10 dmax, in double); likewise above (khi - kp, hi - p). A plane that leaves a thin child is a
 * candidate only when the other child is reached by no element (thin below:
 * nr == 0, no element has hi > p; thin above: nl == 0, none has lo < p;
 * elements flat in the plane go to either side as usual): it cuts the
 * empty space off a nearly flat sheet, and nothing else. (So a voxel
 * thinner than that on both sides of every plane is not split on that
 * axis.) The face candidates (above) are exempt: they are the planes that
 * cut empty space off an exactly flat sheet on a face.
 * Why: walls and floors tilted by float rounding (or by a few floats'
 * worth of real tilt) are slabs a few floats thick. A split at such a
 * slab's bound leaves a child slab that every primitive crossing the wall
 * straddles, and inside it each cut across the slab makes children the
 * SAH sees as nearly free, so it splits to the depth cap, copying the
 * crossing primitives each time (city: 17-26 references per primitive);
 * and a sliver of empty space cut off a full voxel looks profitable only
 * through the empty bonus. Both parts are needed: floats alone would
 * forbid real structure where coordinates are huge (ECEF, 1e6 offsets: a
 * float is 0.06-1 m there), the relative test alone real thin features
 * (the hard family's slivers). Counts nl, nr are weights (0 iff no
 * element). */
#define HS_SAH_MIN_WIDTH 16u
#define HS_SAH_MIN_REL 0x1p-10

static inline double hs_sah_max3(double a, double b, double c) {
    double m = a > b ? a : b;
    return m > c ? m : c;
}

/* The slab rule, the other half: a voxel whose extent dk on an axis is
 * under HS_SAH_SLAB_REL (2^-16) of its largest extent dmax is a slab
 * across that axis, and a plane on that axis, face candidates included,
 * is a candidate there only when elements reach into both children
 * (nl > 0 and nr > 0, as above): cutting empty space off a slab spares no
 * ray, and looks cheaper than a leaf only through the empty bonus, which
 * would take it again and again, thinner each time, down to the depth cap
 * (nested face candidates, 2^-20 thinner each time, were a third of
 * courtyard's face planes; the scan's first sample, 1/33 thinner each
 * time, did the same and left the ground in leaves of hundreds of
 * triangles at the cap). Planes that separate elements across the slab
 * stay. */
#define HS_SAH_SLAB_REL 0x1p-16
static inline int hs_sah_slab(double dk, double dmax) { return dk < HS_SAH_SLAB_REL * dmax; }
static inline int hs_sah_slab_ok(int slab, uint64_t nl, uint64_t nr) { return !slab || (nl && nr); }

/* 1: the plane at kp may be costed under the thin-slab rule above (dmax:
 * the voxel's largest extent); callers also apply hs_sah_slab_ok. */
static inline int hs_sah_width_ok(uint32_t klo, uint32_t khi, uint32_t kp, uint64_t nl, uint64_t nr,
                                  double dmax) {
    int nb = kp - klo < HS_SAH_MIN_WIDTH, na = khi - kp < HS_SAH_MIN_WIDTH;
    if (!nb && !na) return 1; /* the common case: no float arithmetic */
    double p = hs_sah_funkey(kp);
    int tb = nb && p - (double)hs_sah_funkey(klo) < HS_SAH_MIN_REL * dmax;
    int ta = na && (double)hs_sah_funkey(khi) - p < HS_SAH_MIN_REL * dmax;
    return (!tb || nr == 0) && (!ta || nl == 0);
}

/* The keys [*wlo, *whi] where hs_sah_width_ok is 1 whatever the counts
 * (planes at least HS_SAH_MIN_WIDTH floats from both faces): a sweep tests
 * only the planes outside it (empty when the voxel is narrow). */
static inline void hs_sah_wide_window(uint32_t klo, uint32_t khi, uint32_t *wlo, uint32_t *whi) {
    *wlo = klo <= UINT32_MAX - HS_SAH_MIN_WIDTH ? klo + HS_SAH_MIN_WIDTH : UINT32_MAX;
    *whi = khi >= HS_SAH_MIN_WIDTH ? khi - HS_SAH_MIN_WIDTH : 0;
}

/* Appends the events of bounds b on axis to o (start before end); returns
 * the new end. */
static inline hs_sah_event *hs_sah_emit(hs_sah_event *o, const hs_aabb *b, int axis, uint32_t id) {
    float lo = hs_vget(b->lo, axis), hi = hs_vget(b->hi, axis);
    if (lo == hi) {
        *o++ = hs_sah_event_make(lo, HS_EV_PLANAR, id);
    } else {
        *o++ = hs_sah_event_make(lo, HS_EV_START, id);
        *o++ = hs_sah_event_make(hi, HS_EV_END, id);
    }
    return o;
}

/* Weights of ids: an id below 'unit' weighs 1, id >= unit weighs
 * w[id - unit]. w = NULL: every element weighs 1 (the fast path). */
typedef struct hs_sah_weights {
    uint32_t unit;
    const uint32_t *w;
} hs_sah_weights;

static inline uint64_t hs_sah_weight(hs_sah_weights wt, uint32_t id) {
    return !wt.w || id < wt.unit ? 1u : wt.w[id - wt.unit];
}

typedef struct hs_sah_scratch hs_sah_scratch;
hs_sah_scratch *hs_sah_scratch_new(void); /* NULL on OOM */
void hs_sah_scratch_free(hs_sah_scratch *s);
/* Frees the sort buffer (after a large one-off sort). */
void hs_sah_scratch_trim(hs_sah_scratch *s);

/* Sorts n events by (position, type) (radix sort; quicksort or insertion
 * sort when small). stable: 1 keeps events of equal (position, type) in
 * their input order (the sort methods' leaves list their references in
 * event order); 0 lets them come out in any order (faster for mid sizes).
 * Counts sorted += n, sort_work += hs_sort_cost(n). HS_ERR_NOMEM on OOM. */
hs_status hs_sah_sort(hs_sah_event *ev, size_t n, int stable, hs_sah_scratch *s, hs_counters *c,
                      hs_err *err);

/* Merges two sorted event arrays into out (na + nb slots); of equal
 * (position, type), a's come first. */
void hs_sah_merge(const hs_sah_event *a, size_t na, const hs_sah_event *b, size_t nb,
                  hs_sah_event *out);

/* Sweeps the three axes' events, each list sorted by (position, type) and
 * followed by HS_SAH_SENTINEL (wsum = the elements' total weight), and
 * replaces *best when a plane ranks strictly better. Candidates: every
 * event position strictly inside the voxel, and, where flat elements lie
 * on a voxel face, a plane 2^-20 of the extent inside that face (it cuts
 * the empty space off a ground plane or wall on the boundary; only when no
 * event lies in between, and not in a voxel that is a sliver across the
 * axis), under the thin-slab and slab rules (hs_sah_width_ok,
 * hs_sah_slab_ok).
 * Counts candidates (also into best->candidates). */
void hs_sah_sweep3(hs_sah_event *const ev[3], hs_sah_weights wt, uint64_t wsum, hs_aabb vox,
                   const hs_sah_rules *ru, hs_counters *c, hs_split *best);

/* Scan over the three axes' events, in any order (an element's events may
 * be anywhere in its axis' list). samples in 2..4096. */
hs_status hs_sah_scan_events(hs_sah_event *const ev[3], const size_t nev[3], hs_sah_weights wt,
                             uint64_t wsum, hs_aabb vox, const hs_sah_rules *ru, unsigned samples,
                             hs_sah_scratch *s, hs_counters *c, hs_split *out, hs_err *err);

/* ==== box API ============================================================
 * The same over m weighted boxes (any bounds; the builders clip them). */
typedef struct hs_wbox {
    hs_aabb box;
    uint32_t weight; /* >= 1 */
    uint32_t id;     /* caller's tag; not read */
} hs_wbox;

/* Exact cheapest plane over b[0..m). */
hs_status hs_sah_sweep(const hs_wbox *b, size_t m, hs_aabb vox, const hs_sah_rules *ru,
                       hs_sah_scratch *s, hs_counters *c, hs_split *out, hs_err *err);

/* Approximate cheapest plane: 'samples' per axis (2..4096), refined near the
 * best sample of each axis; the exact sweep when m <= 2 * samples. */
hs_status hs_sah_scan(const hs_wbox *b, size_t m, hs_aabb vox, const hs_sah_rules *ru,
                      unsigned samples, hs_sah_scratch *s, hs_counters *c, hs_split *out,
                      hs_err *err);

/* Where an element with bounds b goes after the split (the rule the
 * evaluators count by). */
enum { HS_SIDE_NONE = 0, HS_SIDE_BELOW = 1, HS_SIDE_ABOVE = 2, HS_SIDE_BOTH = 3 };
static inline int hs_sah_side(const hs_aabb *b, int axis, float pos, int planar_below) {
    float lo = hs_vget(b->lo, axis), hi = hs_vget(b->hi, axis);
    if (lo == pos && hi == pos) return planar_below ? HS_SIDE_BELOW : HS_SIDE_ABOVE;
    return (lo < pos ? HS_SIDE_BELOW : 0) | (hi > pos ? HS_SIDE_ABOVE : 0);
}

/* Copies one sorted list into the two children's lists by element class
 * (cls[id] & 3: 1 below, 2 above, 3 both), keeping order; returns the new
 * ends. Each event is written to both outputs and the cursors advance by
 * the class bits (no branch: sides are data dependent), so each output
 * needs one slot of slack past its end (the sentinel's). */
static inline void hs_sah_splice(const hs_sah_event *e, size_t m, const uint8_t *cls,
                                 hs_sah_event **wl, hs_sah_event **wr) {
    hs_sah_event *l = *wl, *r = *wr;
    for (size_t i = 0; i < m; i++) {
        hs_sah_event ev = e[i];
        unsigned k = cls[hs_sah_event_id(ev)] & 3u;
        *l = ev;
        l += k & 1u;
        *r = ev;
        r += k >> 1;
    }
    *wl = l;
    *wr = r;
}

/* Box b clipped to the child voxel on the split axis. */
static inline hs_aabb hs_sah_clip_below(hs_aabb b, int axis, float pos) {
    if (axis == 0)
        b.hi.x = hs_minf(b.hi.x, pos);
    else if (axis == 1)
        b.hi.y = hs_minf(b.hi.y, pos);
    else
        b.hi.z = hs_minf(b.hi.z, pos);
    return b;
}
static inline hs_aabb hs_sah_clip_above(hs_aabb b, int axis, float pos) {
    if (axis == 0)
        b.lo.x = hs_maxf(b.lo.x, pos);
    else if (axis == 1)
        b.lo.y = hs_maxf(b.lo.y, pos);
    else
        b.lo.z = hs_maxf(b.lo.z, pos);
    return b;
}

#endif
