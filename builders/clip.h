/* builders/clip.h: triangle/box clipping and overlap in double precision,
 * with rigorous error bounds.
 *
 * Used by the perfect-split k-d builder (sort-clip) to shrink a straddling
 * triangle's bounds to a child voxel, and by the k-d validator to decide
 * whether a triangle meets a voxel. Not exact (proofs_check/ has the CGAL
 * oracle), but conservative: clipped bounds always contain the exact
 * clipped polygon (the float input read as exact rationals).
 *
 * Why error radii. Sutherland-Hodgman in double errs by a few double ulps
 * of the coordinates per step only while the clip planes cut the polygon's
 * edges at a good angle. A triangle nearly parallel to a clip plane (a
 * wall tilted by float rounding, its normal n with |n_y| >> |n_z|) turns
 * an error of e in a vertex's y into an error of e |n_y / n_z| in z where
 * a y plane cuts it: 5e4 times on the city family, where a fixed margin of
 * 2^-44 of the scale once let a clipped bound cut off 2.6e-10 of a
 * triangle and a leaf lose it. So every vertex carries an error radius per
 * coordinate, propagated through each intersection with a first-principles
 * bound (see hs_poly_clip_half), and every side decision is checked
 * against it. Where the radius cannot decide (common: float coordinates
 * in one binade lie on a grid, and an edge often meets a plane exactly at
 * a grid point that is also another plane), the side is decided exactly
 * from what the vertex is (hs_pdef). Only degenerate configurations that
 * neither can decide make the polygon 'unsure' (its vertices then bound
 * nothing), and callers fall back to something coarser but safe
 * (hs_clip_tri_bounds: the hint).
 *
 * Polygons are convex (a triangle clipped by half-spaces); clipping a
 * triangle by the 6 faces of a box gives at most 9 vertices (a vertex on
 * a plane is never duplicated); any number of nested clips stays within
 * HS_POLY_MAX, and overflowing it makes the polygon unsure, never wrong.
 * Ownership: all values, nothing allocated. Thread-safety: pure functions.
 * Complexity: O(vertices) per half-space, O(1) per triangle/box test. */
#ifndef HS_CLIP_H
#define HS_CLIP_H

#include "scenes/base.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HS_POLY_MAX 16

/* What a polygon vertex is, exactly: a triangle vertex (V), a triangle
 * edge cut by a plane (E), or the triangle's plane cut by the line where
 * two planes meet (P). Its side of a further plane is then a sign of an
 * exactly computable polynomial in the float input (orient2d for E,
 * orient3d for P), which decides where the error radius cannot. */
enum { HS_PDEF_NONE = -1, HS_PDEF_V = 0, HS_PDEF_E = 1, HS_PDEF_P = 2 };
typedef struct hs_pdef {
    int8_t kind;   /* HS_PDEF_*; NONE: unknown (degenerate configuration) */
    int8_t k;      /* V: triangle vertex; E: edge from vertex k to k + 1 */
    int8_t a1, a2; /* E: the plane's axis (a1); P: the two planes' axes */
    float s1, s2;  /* their positions */
} hs_pdef;

/* The line an edge of the polygon lies on: a triangle edge or a plane. */
typedef struct hs_psup {
    int8_t kind; /* 0: triangle edge k (from vertex k to k + 1); 1: plane
                    (axis, s); -1: unknown */
    int8_t k;
    float s;
} hs_psup;

/* Invariant (unless unsure): the same clips done in exact arithmetic give
 * a polygon of the same n vertices w[0..n), in this order, with
 * |w[i][k] - v[i][k]| <= r[i][k] on every axis k; w[i] is the point
 * def[i] describes, and the edge from w[i] to w[i + 1] lies on sup[i]. In
 * particular the exact polygon is empty iff n == 0. */
typedef struct hs_poly {
    int n;      /* vertices; 0 = empty */
    int unsure; /* 1: a side decision could be made neither
                                   by the radius nor exactly (a degenerate
                                   configuration, or overflow): v, r and n
                                   no longer bound the exact polygon */
    hs_tri tri; /* the clipped triangle (for def) */
    double v[HS_POLY_MAX][3];
    double r[HS_POLY_MAX][3]; /* error radii (0 for input vertices) */
    hs_pdef def[HS_POLY_MAX];
    hs_psup sup[HS_POLY_MAX];
} hs_poly;

void hs_poly_from_tri(hs_poly *p, const hs_tri *t);

/* out = the part of 'in' with coordinate 'axis' <= s (keep_above = 0) or
 * >= s (keep_above = 1), boundary included (a polygon touching the plane
 * keeps the touching points; a vertex exactly on it is kept, never
 * duplicated). New vertices lie exactly on the plane (error radius 0 on
 * 'axis'), and so do kept vertices found to lie on it exactly. s should be
 * a float value (a voxel face or split plane): with any other double the
 * exact side test is not available and an undecidable side makes out
 * unsure. out and in must not alias; an unsure 'in' gives an unsure 'out'. */
void hs_poly_clip_half(hs_poly *out, const hs_poly *in, int axis, double s, int keep_above);

/* Both halves of 'in' at the plane s on 'axis' at once (the side of each
 * vertex decided once): below = the part with coordinate <= s, above = the
 * part >= s, as two hs_poly_clip_half calls would give them. */
void hs_poly_split(const hs_poly *in, int axis, float s, hs_poly *below, hs_poly *above);

/* Exact side of vertex i of p (not unsure) with respect to the plane at
 * s (a float) on 'axis': sign of (exact vertex coordinate - s), -1, 0 or
 * 1; 2 when it cannot be decided (a degenerate configuration). */
int hs_poly_side(const hs_poly *p, int i, int axis, float s);

/* Clips p to the closed box b in place (6 half-spaces). */
void hs_poly_clip_box(hs_poly *p, hs_aabb b);

/* Min and max of the polygon's computed coordinate on 'axis' (p->n > 0). */
void hs_poly_range(const hs_poly *p, int axis, double *lo, double *hi);

/* Float bounds of the exact polygon on 'axis' (p->n > 0, p not unsure):
 * min(v - r) and max(v + r) rounded outward; where a vertex's radius
 * spans more than two floats (amplified rounding), its coordinate is
 * bracketed by the two floats around it with the exact side test
 * (bisection, O(log) tests), so the result is the tightest float box
 * wherever the vertices' definitions are known. */
void hs_poly_bounds(const hs_poly *p, int axis, float *lo, float *hi);

/* Largest absolute coordinate of the triangle and the box: the scale that
 * tolerances are relative to. Empty boxes count as 0. */
double hs_clip_scale(const hs_tri *t, hs_aabb b);

/* Bounds of the triangle clipped to the closed box b, rounded outward to
 * float and then intersected with b and with 'hint' (a box known to
 * contain the exact clipped polygon, e.g. the triangle's current clipped
 * bounds; pass b if none). Always contains the exact clipped polygon.
 * Returns an empty box (hs_aabb_is_empty) only when the triangle misses b.
 * When the double clip is unsure (rounding could flip a side decision)
 * the result is hint intersected with b, or empty if the separating-axis
 * test (hs_tri_box_overlap, with a tolerance covering its rounding) shows
 * that the triangle misses b. */
hs_aabb hs_clip_tri_bounds(const hs_tri *t, hs_aabb b, hs_aabb hint);

/* The bounds of the triangle clipped to the two children of voxel vox
 * split at pos on axis (below: hi = pos, above: lo = pos), as
 * hs_clip_tri_bounds gives them for each child, with the same guarantee
 * (each contains the exact clipped polygon; empty only when the triangle
 * misses that child), from one clip to vox and one split of the polygon
 * instead of two clips to the children (the clips of the common planes
 * are shared: about half the work). The computed vertices may differ
 * from the two separate clips' in the last double bits (the planes come
 * in another order), so the float bounds may differ by a float where a
 * vertex lies within a rounding of a float boundary. Where the polygon
 * is unsure, each child takes hs_clip_tri_bounds' path. */
void hs_clip_tri_split_bounds(const hs_tri *t, hs_aabb vox, int axis, float pos, hs_aabb hint,
                              hs_aabb *below, hs_aabb *above);

/* The same, and *unsure = 1 when the fallback was taken (test hook and
 * statistics; unsure may be NULL). */
hs_aabb hs_clip_tri_bounds_ex(const hs_tri *t, hs_aabb b, hs_aabb hint, int *unsure);

/* 1 if the triangle meets the closed box b grown by tol on every side
 * (separating-axis test in double, Akenine-Moeller 2001). Degenerate
 * triangles (segments, points) are handled: their zero axes are skipped.
 * With tol >= 2^-44 hs_clip_scale(t, b) (far more than the test's own
 * rounding, a few 2^-53 of that scale), 0 means the triangle misses b. */
int hs_tri_box_overlap(const hs_tri *t, hs_aabb b, double tol);

/* Exact signs (-1, 0, 1) on float input, by expansion arithmetic
 * (Shewchuk 1997): orient2d of points (ax, ay), (bx, by), (cx, cy) is
 * sign((bx - ax)(cy - ay) - (by - ay)(cx - ax)); orient3d of a, b, c, d is
 * sign(det[b - a; c - a; d - a]) = sign(d - a . (b - a) x (c - a)). */
int hs_orient2d_exact(float ax, float ay, float bx, float by, float cx, float cy);
int hs_orient3d_exact(const hs_vec3 *a, const hs_vec3 *b, const hs_vec3 *c, const hs_vec3 *d);
/* orient3d decides in __int128 when the coordinates span at most 40 bits
 * (grid-aligned input: its exact zeros defeat any float filter), else by
 * a double filter with Shewchuk's error bound, else by the expansion.
 * Test-only: non-zero forces the expansion (tests compare the paths). */
extern int hs__orient3d_slow;

/* Largest float <= x and smallest float >= x (x finite). */
float hs_round_down(double x);
float hs_round_up(double x);

#ifdef __cplusplus
}
#endif
#endif
