/* proofs_check/kd_exact.h: exact (CGAL) checks of k-d trees: leaf contents
 * against exact triangle/voxel intersection, and first hits against the
 * exact ray oracle (README "check: exact (CGAL) checks of a tree").
 *
 * hs_proof_kd_exact: "every leaf references exactly the primitives meeting
 * its voxel (exact, CGAL)". Over the built part of the tree:
 *  - soundness: every reference is a valid primitive index, at most once
 *    per leaf, whose bounds meet the leaf's closed voxel. For a clipped tree
 *    (perfect splits, sort-clip) the triangle itself must meet the closed
 *    voxel exactly. Builders without clipping reference a primitive where
 *    its bounds reach, so there a triangle that misses the voxel is not a
 *    violation: it is counted as a loose reference. A clipped tree's
 *    builder rounds clipped bounds outward (builders/clip.h), so it may keep
 *    a triangle that misses the voxel by rounding: one that meets the voxel
 *    grown by HS_KDX_ROUND_ULPS float ulps on every side is counted as a
 *    rounding reference, not a violation, unless opts.strict is set.
 *  - completeness: every triangle that meets a leaf voxel's interior
 *    exactly is referenced by that leaf. Flat geometry is held to the same
 *    rule one dimension down: a triangle lying in a split plane (or in a
 *    face of the root voxel) must be referenced, for the relatively open
 *    face cells of the voxels it meets there, by the leaves on at least one
 *    side of each such plane (the leaves of one side must cover it on their
 *    own: a builder sends an in-plane primitive to one side as a whole).
 *    Method: each primitive descends the tree from the root carrying the
 *    cell it must be found in (open on each axis, or pinned to a plane it
 *    lies in). At an inner node the primitive goes to a child when it meets
 *    that child's part of the cell. Vertex coordinates decide most nodes
 *    exactly in float (all vertices on one side, or one strictly inside);
 *    the rest are decided by hs_exact_tri_cell. A primitive that meets the
 *    cell and does not lie in the plane meets one of the two open parts
 *    (its points in the plane are limits of points off it), so the plane
 *    part needs no test of its own; one that lies in the plane goes to
 *    either side with the plane pinned. Exact tests are O(refs + n depth)
 *    at most, and in practice about one per extra reference.
 *  Unbuilt nodes of a lazy tree are not checked (their requirements are
 *  counted as unbuilt_reached).
 *
 * hs_proof_kd_rays: "first hits equal the exact oracle". For m sampled
 * rays, the structure's closest hit (hs_accel_intersect: any structure) is compared with hs_exact_oracle_first_hit
 * (proofs_check/exact.h). A ray agrees when both miss, or when the float
 * hit's primitive is in the exact tie set (all primitives at the minimal
 * exact distance) and its t lies within the tolerance of the exact t.
 * Tolerance: with L the ray's local scale for a triangle (the largest
 * coordinate of v - o over its vertices v: the float test starts from v - o,
 * which is rounded relative to itself, and all its later errors are
 * relative to that scale, about 2^-22 L in all) and eps (default 2^-18,
 * some 16 times that error): positions within delta = eps * L are not told
 * apart, and
 *     |t_float - t_exact| |d| <= delta * kappa / max(|cos theta|, 2^-10),
 * theta the angle between the ray and the triangle's normal (a grazing hit
 * moves along the ray as far as its plane's error allows) and kappa the
 * triangle's shape factor (sqrt 3 / 2) D^2 / (2 A) (D the longest edge, A
 * the area; 1 for an equilateral triangle): the float test's barycentrics,
 * from which it interpolates t, err in proportion to it. Measured on the
 * generated families the largest t error stays under 0.3 of this
 * tolerance. Where triangles are smaller than delta (far
 * away in huge coordinates: the `hard` family) the float tracer cannot tell
 * neighbours apart and most disagreements are excused as boundary hits:
 * the check is as strict as float resolution permits, no more.
 * Excused (counted, not failures), because no float tracer can decide
 * them the exact way: near ties (the float primitive is hit exactly within
 * the t tolerance of the minimum) and boundary hits (the exact first hit,
 * or the float hit, lies within delta of its triangle's boundary, where
 * the float test's rounding can flip hit and miss). Everything else is a
 * failure: a wrong primitive, a hit where the exact ray misses everything,
 * a miss where it hits, or a t outside the tolerance.
 * Rays: random (default) or from a view. Random rays are a seeded mix:
 * 1/2 from a uniform point of the scene bounds (grown by 20%) to a uniform
 * point of a random triangle; 1/4 axis-parallel through such a point; 1/4
 * lying in the axis plane of a random triangle vertex (a likely split
 * plane) and aimed at that vertex. View rays go through uniformly chosen
 * pixels of a width x height image of the view.
 *
 * Both fill a report struct, print a human summary and write one JSON
 * object. They return HS_OK when the check ran (report->holds says whether
 * the claim held), HS_ERR_INPUT for bad arguments, HS_ERR_NOMEM, or
 * HS_ERR_INTERNAL when the exact arithmetic failed.
 * Ownership: the trees are borrowed for the call; reports are plain values.
 * Thread-safety: the tree must not be expanded by another thread during a
 * check. hs_proof_kd_exact runs on opts->threads threads (results do not
 * depend on the number) and resets the calling thread's hs_exact_stats;
 * hs_proof_kd_rays runs on the calling thread (it expands a lazy tree as
 * rays reach it).
 * Complexity: kd_exact O(nodes + refs log + n depth) plus its exact tests
 * (about 1 us each): a 10^6-triangle courtyard tree (3.4 M references)
 * takes about 3 s on 2 threads. kd_rays O(m n) for the prefilter (about
 * 3 ms per ray per 10^6 triangles) plus a few exact tests per ray. Memory:
 * 16 bytes per node, 40 per leaf, 4 per reference; the ray oracle 24 bytes
 * per triangle. */
#ifndef HS_KD_EXACT_H
#define HS_KD_EXACT_H

#include <stdio.h>

#include "builders/accel.h"
#include "builders/view_trace.h"
#include "exact.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Clipped trees: how far (in float ulps of the voxel's coordinates) a
 * referenced triangle may miss its voxel and count as rounding. */
#define HS_KDX_ROUND_ULPS 2
/* Violations kept in a report (all are counted). */
#define HS_KDX_MAX_VIOL 16
/* Longest node path: "root." and one digit per level (trees <= 200 deep). */
#define HS_KDX_PATH 216

enum hs_kdx_kind {
    HS_KDX_BAD_REF = 1, /* reference index out of range, or twice in a leaf */
    HS_KDX_BOUNDS,      /* a reference whose bounds miss the closed voxel */
    HS_KDX_UNSOUND,     /* clipped tree: a referenced triangle misses the closed voxel */
    HS_KDX_MISSING,     /* a triangle meets the leaf's cell but is not referenced */
    HS_KDX_PLANAR,      /* a triangle in a split plane is covered on neither side */
    HS_KDX_OUTSIDE      /* a primitive is not inside the root voxel */
};
const char *hs_kdx_kind_name(int kind); /* "bad-ref", "bounds", ... */

typedef struct hs_kdx_viol {
    int kind; /* enum hs_kdx_kind */
    uint32_t prim;
    uint32_t depth;     /* of the node named by path */
    hs_aabb voxel;      /* the node's voxel */
    unsigned open_mask; /* MISSING, PLANAR: the cell's open axes; the others
                           are pinned to the planes in pinned[] */
    float pinned[3];
    char path[HS_KDX_PATH]; /* "root", "root.0110" (0 below, 1 above) */
} hs_kdx_viol;

typedef struct hs_kd_exact_opts {
    int clipped;       /* -1: from the tree (sort-clip), 0: bounds, 1: triangles */
    unsigned threads;  /* 0: one per processor */
    unsigned max_viol; /* violations kept (0: HS_KDX_MAX_VIOL) */
    int strict;        /* 1: rounding references are violations too */
} hs_kd_exact_opts;

typedef struct hs_kd_exact_report {
    int clipped;                           /* the soundness rule used */
    uint32_t prims;                        /* n */
    uint64_t nodes, leaves, refs, unbuilt; /* built part, as walked */
    /* soundness */
    uint64_t bad_refs, bounds_miss, unsound;
    uint64_t loose;    /* unclipped trees: triangle misses its voxel */
    uint64_t rounding; /* clipped trees: misses it by rounding only */
    int strict;
    uint32_t nround; /* the first rounding references (not violations) */
    hs_kdx_viol round[4];
    /* completeness */
    uint64_t required; /* (leaf, primitive) requirements checked */
    uint64_t missing, planar_lost, outside;
    uint64_t planar_nodes;    /* in-plane decisions (either side may cover) */
    uint64_t unbuilt_reached; /* requirements that reached an unbuilt node */
    /* work */
    uint64_t exact_tests;     /* hs_exact_tri_cell calls that clipped */
    uint64_t exact_fallbacks; /* of which the interval filter could not decide */
    unsigned threads;
    double seconds;
    uint64_t violations; /* all of the kinds above but loose */
    uint32_t nviol;
    hs_kdx_viol viol[HS_KDX_MAX_VIOL];
    int holds; /* violations == 0 */
} hs_kd_exact_report;

/* t must be a k-d tree (hs_accel_structure "kd"; HS_ERR_INPUT otherwise),
 * walked through hs_accel. opts may be NULL (defaults). */
hs_status hs_proof_kd_exact(const hs_accel *t, const hs_kd_exact_opts *opts, hs_kd_exact_report *r,
                            hs_err *err);
void hs_proof_kd_exact_print(const hs_kd_exact_report *r, FILE *f);
/* One JSON object, no trailing newline. */
void hs_proof_kd_exact_json(const hs_kd_exact_report *r, FILE *f);

/* ==== rays ============================================================ */

enum hs_kdr_verdict {
    HS_KDR_AGREE = 0,  /* same primitive (or a tie), t in tolerance; or both miss */
    HS_KDR_NEAR_TIE,   /* excused: float primitive within t tolerance of the minimum */
    HS_KDR_BOUNDARY,   /* excused: a hit within delta of its triangle's boundary */
    HS_KDR_WRONG_PRIM, /* failure: another primitive, clearly farther */
    HS_KDR_FALSE_HIT,  /* failure: float hit, the exact ray hits nothing there */
    HS_KDR_MISSED,     /* failure: float miss, the exact ray hits */
    HS_KDR_T_ERROR,    /* failure: right primitive, t outside the tolerance */
    HS_KDR_NVERDICTS
};
const char *hs_kdr_verdict_name(int v); /* "agree", "near-tie", ... */

typedef struct hs_kdr_judgement {
    int verdict; /* enum hs_kdr_verdict */
    int exact_hit;
    double exact_t;
    uint32_t exact_prim; /* lowest index of the tie set */
    uint32_t nties;
    double t_tol;           /* the t tolerance of this ray (0 when no exact hit) */
    double t_err;           /* |t_float - t_exact| when both hit */
    double delta;           /* the position tolerance eps * L */
    double exact_edge_dist; /* exact hit: its distance to its triangle's boundary */
    uint64_t candidates, exact_tests;
} hs_kdr_judgement;

/* Judges one float result (hit != 0 with fh, or a miss) of ray against the
 * exact oracle o over h (the oracle's hierarchy). eps <= 0: 2^-18. */
hs_status hs_proof_ray_judge(const hs_exact_oracle *o, const hs_hier *h, const hs_ray *ray, int hit,
                             const hs_hit *fh, double eps, hs_kdr_judgement *j, hs_err *err);

typedef struct hs_kdr_viol {
    int verdict;
    uint64_t index; /* ray number in the sample */
    hs_ray ray;
    uint32_t float_prim; /* HS_NONE: miss */
    float float_t;
    uint32_t exact_prim; /* HS_NONE: miss */
    double exact_t, t_tol;
    uint32_t nties;
} hs_kdr_viol;

typedef struct hs_kd_rays_opts {
    const hs_view *view;    /* NULL: random rays */
    uint32_t width, height; /* view: the image sampled (0: 640 x 480) */
    uint64_t rays;          /* 0: 1000 */
    uint64_t seed;
    double eps;        /* <= 0: 2^-18 */
    unsigned max_viol; /* 0: HS_KDX_MAX_VIOL */
} hs_kd_rays_opts;

/* Default limit on the fraction of excused rays (near ties and boundary
 * hits are not judged): above it the ray claim is not shown (check kd
 * --max-excused, check all). */
#define HS_KD_MAX_EXCUSED_DEFAULT 0.5

typedef struct hs_kd_rays_report {
    int from_view;
    uint64_t rays, seed;
    double eps;
    uint64_t float_hits, exact_hits;
    uint64_t count[HS_KDR_NVERDICTS]; /* rays per verdict */
    uint64_t ties;                    /* agreeing hits whose exact tie set has > 1 primitive */
    uint64_t failures;                /* WRONG_PRIM + FALSE_HIT + MISSED + T_ERROR */
    double t_err_max;                 /* largest t_err / t_tol over agreeing hits */
    uint64_t candidates, exact_tests; /* oracle work, summed */
    double seconds;
    uint32_t nviol;
    hs_kdr_viol viol[HS_KDX_MAX_VIOL];
    int holds; /* failures == 0 */
} hs_kd_rays_report;

/* Samples the rays, traces each with hs_accel_intersect (expanding a lazy
 * structure) and judges it. Structure-neutral: runs on any hs_accel. opts may be NULL (random rays, seed 0). */
hs_status hs_proof_kd_rays(hs_accel *t, const hs_kd_rays_opts *opts, hs_kd_rays_report *r,
                           hs_err *err);
void hs_proof_kd_rays_print(const hs_kd_rays_report *r, FILE *f);
void hs_proof_kd_rays_json(const hs_kd_rays_report *r, FILE *f);

#ifdef __cplusplus
}
#endif
#endif
