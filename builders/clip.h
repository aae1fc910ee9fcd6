/* builders/clip.h: triangle/box clipping and overlap in double precision.
 *
 * Used by the perfect-split k-d builder (sort-clip) to shrink a straddling
 * triangle's bounds to a child voxel, and by the k-d validator to decide
 * whether a triangle meets a voxel. Not exact (proofs_check/ has the CGAL
 * oracle): the computations run in double on float input, so their error is
 * a few double ulps of the largest coordinate involved, far below one float
 * ulp; every result that is rounded back to float is rounded outward, so
 * clipped bounds stay conservative (they contain the exact clipped polygon).
 *
 * Polygons are convex (a triangle clipped by half-spaces); clipping a
 * triangle by the 6 faces of a box gives at most 9 vertices.
 * Ownership: all values, nothing allocated. Thread-safety: pure functions.
 * Complexity: O(vertices) per half-space, O(1) per triangle/box test. */
#ifndef HS_CLIP_H
#define HS_CLIP_H

#include "scenes/base.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HS_POLY_MAX 12

typedef struct hs_poly {
    int n;                      /* vertices; 0 = empty */
    double v[HS_POLY_MAX][3];
} hs_poly;

void hs_poly_from_tri(hs_poly *p, const hs_tri *t);

/* out = the part of 'in' with coordinate 'axis' <= s (keep_above = 0) or
 * >= s (keep_above = 1), boundary included (a polygon touching the plane
 * keeps the touching points). New vertices lie exactly on the plane.
 * out and in must not alias. */
void hs_poly_clip_half(hs_poly *out, const hs_poly *in, int axis, double s,
                       int keep_above);

/* Clips p to the closed box b in place (6 half-spaces). */
void hs_poly_clip_box(hs_poly *p, hs_aabb b);

/* Min and max of the polygon's coordinate on 'axis' (p->n > 0). */
void hs_poly_range(const hs_poly *p, int axis, double *lo, double *hi);

/* Largest absolute coordinate of the triangle and the box: the scale that
 * error bounds are relative to. Empty boxes count as 0. */
double hs_clip_scale(const hs_tri *t, hs_aabb b);

/* Bounds of the triangle clipped to the closed box b, rounded outward to
 * float (with a margin covering the double rounding error) and then
 * intersected with b and with 'hint' (a box known to contain the exact
 * clipped polygon, e.g. the triangle's current bounds; pass b if none).
 * Returns an empty box (hs_aabb_is_empty) when the triangle misses b. */
hs_aabb hs_clip_tri_bounds(const hs_tri *t, hs_aabb b, hs_aabb hint);

/* 1 if the triangle meets the closed box b grown by tol on every side
 * (separating-axis test in double, Akenine-Moeller 2001). Degenerate
 * triangles (segments, points) are handled: their zero axes are skipped. */
int hs_tri_box_overlap(const hs_tri *t, hs_aabb b, double tol);

/* Largest float <= x and smallest float >= x (x finite). */
float hs_round_down(double x);
float hs_round_up(double x);

#ifdef __cplusplus
}
#endif
#endif
