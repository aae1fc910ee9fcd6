/* builders/ray_exact.h: exact signs of 3x3 determinants of float-derived
 * vectors, the fallback of the ray/triangle test (builders/ray.h) when its
 * double-precision filter cannot decide a sign.
 *
 * Each vector component is an exact sum hi + lo of two doubles (a float
 * difference f - o split with hs__two_diff, or a plain double with lo = 0).
 * The determinant is evaluated with floating-point expansions (Shewchuk
 * 1997, "Adaptive precision floating-point arithmetic and fast robust
 * geometric predicates": Two-Sum, Dekker's Two-Product, Grow- and
 * Scale-Expansion with zero elimination), which is exact as long as no
 * intermediate product underflows or overflows. For components that are
 * differences of floats (|x| in [2^-149, 2^129)) and directions with
 * |d| >= 2^-128, every product of three lies in [2^-426, 2^390], far
 * inside double's normal range, so the sign is exact for every finite
 * float input the tracer accepts.
 * Ownership: plain values; no allocation (expansions live on the stack,
 * at most 192 doubles). Thread-safety: reentrant.
 * Complexity: O(1), a few thousand flops; called only for the rare signs
 * the filter leaves open (rays through edges and vertices, slivers). */
#ifndef HS_RAY_EXACT_H
#define HS_RAY_EXACT_H

/* x = fl(a - b) and y with a - b = x + y exactly (Knuth's Two-Sum). */
static inline void hs__two_diff(double a, double b, double *x, double *y) {
    double s = a - b, bv = a - s, av = s + bv;
    *x = s;
    *y = (a - av) + (bv - b);
}

/* A vector whose component k is the exact sum c[k][0] + c[k][1]. */
typedef struct hs__xvec {
    double c[3][2];
} hs__xvec;

/* Sign (-1, 0, +1) of det [p; q; r] = p . (q x r), computed exactly. If
 * approx is not NULL it receives the determinant rounded (to within a few
 * ulps, and with the exact sign: 0 exactly when the determinant is 0). */
int hs__det3_sign(const hs__xvec *p, const hs__xvec *q, const hs__xvec *r, double *approx);

#endif
