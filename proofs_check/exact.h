/* proofs_check/exact.h: exact geometric oracles (CGAL 5.5) for the k-d
 * checkers: triangle/box intersection (closed box, interior, or any mix of
 * open and closed axes), exact clipped bounds, and the exact ray oracle
 * (nearest triangle along a ray, with all ties).
 *
 * Exactness. Inputs are float (hs_tri, hs_aabb, hs_ray), read as the exact
 * rationals they denote; every decision below is the decision of exact
 * real arithmetic on those rationals, never a rounded one.
 *  - Triangle/box: the triangle is clipped by the box's six closed
 *    half-spaces (Sutherland-Hodgman; each new vertex is constructed
 *    exactly on its plane). The triangle meets the closed box iff something
 *    is left. It meets a cell that is open on some axes iff the vertex
 *    centroid of what is left lies strictly inside on those axes: the
 *    clipped set is convex, and a convex subset of a closed box that has a
 *    point inside an open face has its whole relative interior there, which
 *    contains that centroid. The clip runs first in CGAL::Interval_nt
 *    (rounding upward); if any comparison is uncertain it is rerun in
 *    CGAL::Exact_rational (GMP). Degenerate triangles (segments, points)
 *    and flat boxes are handled by the same clip.
 *  - Ray oracle: CGAL::intersection(Ray_3, Triangle_3) in the exact
 *    constructions kernel (Epeck), after a do_intersect filter in the exact
 *    predicates kernel (Epick) and an exact coplanarity test; the hit
 *    distance t = (p - o)_k / d_k along
 *    the ray's dominant axis k is an exact number, so distances compare
 *    exactly and ties are found exactly. The candidates come from a
 *    conservative double-precision slab test against every triangle's
 *    bounds (grown by 2^-30 of the scene scale, far more than the rounding
 *    of the test), visited by increasing entry distance until an entry lies
 *    beyond the best exact hit.
 *
 * Conventions shared with the float tracer (builders/ray.h): the ray
 * is o + t d for tmin' <= t <= tmax with tmin' = max(tmin, 0) (tmax may be
 * +inf); backfaces count; a triangle whose vertices are exactly collinear
 * (zero area) is never hit, and neither is a triangle whose plane contains
 * the ray (edge-on: the float test decides the same way, builders/ray.h).
 *
 * Errors: every function catches every C++ exception (CGAL failures, GMP or
 * allocation failures) and reports it as an hs_status (HS_ERR_NOMEM for
 * std::bad_alloc, HS_ERR_INTERNAL otherwise); non-finite input is
 * HS_ERR_INPUT. Nothing aborts.
 * Ownership: all arguments are borrowed for the call; an hs_exact_oracle
 * borrows its hierarchy (it must outlive the oracle and stay unchanged).
 * Thread-safety: the triangle/box functions are reentrant (the interval
 * filter sets the FPU rounding mode of the calling thread only, and
 * restores it). The ray functions use CGAL's lazy kernel: call them from
 * one thread at a time.
 * Complexity: a triangle/box test is O(1) (about 0.2-1 us filtered, tens
 * of us when the exact fallback runs); a first-hit query is O(n) double
 * slab tests plus O(k log k + e) for the k candidate boxes the ray meets
 * and the e exact tests made. */
#ifndef HS_EXACT_H
#define HS_EXACT_H

#include "builders/ray.h"
#include "scenes/base.h"
#include "scenes/hier.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ==== triangle / box =================================================== */

/* Axis bits of an open-axis mask: a set bit makes that axis's interval
 * open, (lo, hi); a clear bit closed, [lo, hi]. */
#define HS_EXACT_OPEN_X 1u
#define HS_EXACT_OPEN_Y 2u
#define HS_EXACT_OPEN_Z 4u
#define HS_EXACT_OPEN_ALL 7u

/* 1 if the triangle meets the closed box b (open = 0) or the box's
 * interior (open = 1), 0 if not, -1 if an input is not finite or the exact
 * computation failed (out of memory). Touching counts for the closed box
 * and not for the interior; a flat box (lo == hi on an axis) has an empty
 * interior; an empty box (lo > hi) meets nothing. */
int hs_exact_tri_box(const hs_tri *t, hs_aabb b, int open);

/* The general form: *meets = 1 iff the triangle meets the cell whose axis
 * a is the open interval (lo, hi) when bit a of open_mask is set, else the
 * closed interval [lo, hi] (a point when lo == hi). */
hs_status hs_exact_tri_cell(const hs_tri *t, hs_aabb b, unsigned open_mask, int *meets,
                            hs_err *err);

/* Bounds of the triangle clipped to the closed box b, computed exactly and
 * rounded outward to float (so they contain the exact clipped polygon and
 * are the smallest float box that does). *out is empty (hs_aabb_is_empty)
 * when the triangle misses b. */
hs_status hs_exact_clip_bounds(const hs_tri *t, hs_aabb b, hs_aabb *out, hs_err *err);

/* Independent reference for tests: the same question answered with CGAL's
 * own Triangle_3/Iso_cuboid_3 code: do_intersect in Epick (closed), and
 * intersection in Epeck plus the centroid rule (open). CGAL requires a
 * non-degenerate triangle and a box with lo < hi on every axis: returns -1
 * (with no error) for other input; 1 or 0 otherwise. Slow (tens of us). */
int hs_exact_tri_box_cgal(const hs_tri *t, hs_aabb b, int open);

/* Work done by the triangle/box functions in the calling thread since the
 * last reset: tests (calls that reached the clip), and how many of them
 * the interval filter could not decide (exact fallbacks). */
typedef struct hs_exact_stats {
    uint64_t tests, fallbacks;
} hs_exact_stats;
void hs_exact_stats_get(hs_exact_stats *out);
void hs_exact_stats_reset(void);

/* ==== rays ============================================================= */

/* One exact ray/triangle test. */
typedef struct hs_exact_rt {
    int hit;          /* 1: the ray meets the triangle at some t in range */
    int coplanar;     /* the ray lies in the triangle's plane and meets it
                         (not a hit) */
    int degenerate;   /* the triangle is exactly degenerate (never hit) */
    double t;         /* hit: the exact t rounded to the nearest double */
    double edge_dist; /* hit: distance from the (rounded) hit point to the
                         triangle's boundary, in double: how far the ray
                         is from a decision the float test could flip */
} hs_exact_rt;

/* 0 if the ray is unusable (a non-finite org or dir component, a zero
 * direction, NaN tmin or tmax), as hs_ray_prepare decides. */
int hs_exact_ray_ok(const hs_ray *r);

/* Exact test of one triangle. HS_ERR_INPUT for an unusable ray or a
 * non-finite vertex. */
hs_status hs_exact_ray_tri(const hs_ray *r, const hs_tri *t, hs_exact_rt *out, hs_err *err);

/* Compares the exact hit distances of two triangles that both hit the ray:
 * *cmp = -1, 0, +1 as t(a) <, =, > t(b). HS_ERR_INPUT if either misses. */
hs_status hs_exact_ray_cmp(const hs_ray *r, const hs_tri *a, const hs_tri *b, int *cmp,
                           hs_err *err);

/* Largest tie set an hs_exact_hit lists (nties counts them all). */
#define HS_EXACT_MAX_TIES 32

typedef struct hs_exact_hit {
    int hit;                          /* 1 if some triangle is hit */
    double t;                         /* the minimal exact t, rounded to nearest double */
    uint32_t prim;                    /* lowest primitive index at that t (HS_NONE: none) */
    uint32_t nties;                   /* primitives at exactly that t (>= 1 on a hit) */
    uint32_t ties[HS_EXACT_MAX_TIES]; /* the first of them, ascending */
    double edge_dist;                 /* hs_exact_rt.edge_dist of prim */
    uint32_t coplanar_skipped;        /* candidates met edge-on (ray in their plane) */
    uint64_t candidates;              /* boxes the ray met (slab prefilter) */
    uint64_t exact_tests;             /* exact triangle tests made */
} hs_exact_hit;

/* A reusable oracle over a hierarchy's triangles: keeps their bounds in
 * structure-of-arrays form (24 bytes per triangle) for the prefilter. */
typedef struct hs_exact_oracle hs_exact_oracle;

hs_status hs_exact_oracle_new(const hs_hier *h, hs_exact_oracle **out, hs_err *err);
void hs_exact_oracle_free(hs_exact_oracle *o);

/* The exact first hit of the ray among all triangles of the oracle's
 * hierarchy. hit is always written (hit->hit = 0 and prim = HS_NONE when
 * nothing is hit). HS_ERR_INPUT for an unusable ray. */
hs_status hs_exact_oracle_first_hit(const hs_exact_oracle *o, const hs_ray *ray, hs_exact_hit *hit,
                                    hs_err *err);

/* One-shot form over h (builds and frees an oracle: O(n) extra memory). */
hs_status hs_exact_first_hit(const hs_hier *h, const hs_ray *ray, hs_exact_hit *hit, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
