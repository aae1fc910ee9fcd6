/* proofs_check/robust.h: the hard-case suite (`hiersah robust`): numerically
 * and structurally hard scenes, traced by every registered builder
 * (hs_accel_builder_at: BVH builders are picked up with no edit here) and
 * judged ray by ray against the exact oracle (proofs_check/exact.h through
 * hs_proof_ray_judge, kd_exact.h).
 *
 * Cases (n scaled by opts.scale, at least a few hundred triangles each):
 *   sliver       2,000 triangles 1e-5 wide and 50 long, random directions
 *   zero-area    exactly collinear and coincident-vertex triangles (never
 *                hit) beside near-collinear ones rounded from double
 *   offset-1e7   closed 1 cm to 10 m boxes at offsets of 1e3 to 1e7 m
 *                (float spacing 1 m at 1e7: the small ones snap flat)
 *   far-1e13, far-1e20, far-1e30   closed boxes of size 1e-3 of the offset
 *   span-3e38    closed boxes near x = -3.3e38 and x = +3e38 (differences
 *                of coordinates overflow float across the scene)
 *   city-enu, city-ecef, city-ecef~enu   the city family in east-north-up
 *                and Earth-centred metres; the last row traces the same
 *                rays (made in ENU, mapped with hs_gen_city_frame) in both
 *                and counts the rays whose exact first primitive differs
 *   planar       500 overlapping axis-aligned triangles in z = 0 (small:
 *                the coplanar build blow-up is a separate issue)
 *   duplicates   10^4 coincident copies of one triangle, with a floor
 *   huge         one huge triangle over 10^6 small ones (scaled)
 *   chain        the chain family (fanout-1 chains above every mesh)
 *   closed       a closed cube surface of shared-vertex triangles; rays
 *                aimed exactly at its vertices and edge points from
 *                outside, and axis rays with +-0.0 components, must hit
 * Rays per case and builder: opts.rays random rays (hs_proof_kd_rays: a
 * quarter axis-parallel, a quarter in a vertex's axis plane), the case's
 * own rays (closed: must hit), and for k-d trees rays whose origins lie
 * exactly on split planes (half of them lying in the plane: a +-0.0
 * direction component).
 * Per row: rays, false misses (the float traversal misses, the exact ray
 * hits), false hits (the float primitive is not hit, or is not the first
 * exact hit: another is clearly nearer), t errors, the largest hit-distance
 * error as a fraction of its tolerance and relative to t, the excused
 * fraction (near ties and boundary hits, kd_exact.h), and build anomalies:
 * depth cap reached, the largest leaf, nodes and references per primitive.
 * A row fails on any false miss, false hit or t error (for
 * city-ecef~enu: never; it reports, README says why rays differ).
 * HS_ROBUST_DEBUG=1 in the environment prints every failing ray (hex
 * floats) to stderr.
 * Ownership: everything is made and freed inside hs_robust_run.
 * Thread-safety: one run per thread (the ray oracle is single-threaded).
 * Complexity: per case O(n log n) per build plus O(rays n) for the
 * oracle's prefilter (exact.h). */
#ifndef HS_ROBUST_H
#define HS_ROBUST_H

#include <stdio.h>

#include "scenes/base.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_robust_opts {
    const char *builders; /* comma-separated names; NULL: every registered one */
    const char *cases;    /* comma-separated case names; NULL: all */
    uint64_t rays;        /* random rays per case and builder (0: 500) */
    double scale;         /* n multiplier in (0, 1] (0: 1) */
    uint64_t seed;
    int json; /* 1: one JSON object per row, else a table */
} hs_robust_opts;

typedef struct hs_robust_row {
    char name[24];    /* case */
    char builder[32]; /* "kd/sort", ... */
    uint64_t n, rays;
    uint64_t false_miss, false_hit, t_errors, excused;
    double t_err_tol; /* largest |t - t_exact| / tolerance over agreeing hits */
    double t_err_rel; /* largest |t - t_exact| / max(t_exact, 2^-20) */
    int depth_capped; /* the tree reached its depth cap */
    uint32_t depth, depth_cap;
    uint64_t max_leaf;
    double nodes_per_prim, refs_per_prim, build_s;
    uint64_t differ;            /* city-ecef~enu: rays whose exact first primitive differs */
    uint64_t differ_near;       /* of which the two hit points are within 1 m */
    uint64_t differ_degenerate; /* of the others, one side is a zero-area triangle */
    uint64_t differ_edge;       /* of the others, a frame's first hit lies within snap of
                                   its triangle's boundary (snap: the largest distance the
                                   ECEF float rounding moves a vertex, sqrt(3)/2 ulp) */
    uint64_t differ_other;      /* the rest: not explained by the three above */
    double snap;                /* that distance, metres */
    int fails;
} hs_robust_row;

typedef struct hs_robust_summary {
    uint64_t rows, failed_rows, false_miss, false_hit, t_errors;
} hs_robust_summary;

/* NULL-terminated list of the case names above. */
const char *const *hs_robust_cases(void);

/* Runs the suite, printing each row to out as it is done. HS_ERR_INPUT for
 * an unknown builder or case name (the message names it). */
hs_status hs_robust_run(const hs_robust_opts *opts, FILE *out, hs_robust_summary *sum, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
