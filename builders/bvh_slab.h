/* builders/bvh_slab.h: the BVH's conservative ray/box slab test (private
 * to builders/), shared by the binary BVH's traversal (bvh.c) and the
 * instanced BVH's top level (bvh_inst.c). See bvh.h "Traversal" for the
 * rounding argument (Ize 2013; pbrt-v4). Ownership: none; no state.
 * Complexity: O(1) per box. Needs SSE2. */
#ifndef HS_BVH_SLAB_H
#define HS_BVH_SLAB_H

#include <emmintrin.h>
#include <math.h>

#include "ray.h"

/* 1 + 2 gamma_3 (pbrt-v4 / Ize 2013): the slab test's far distances are
 * rounded up by this, so that float rounding never loses a box the ray
 * touches. */
#define HS__BVH_GAMMA3 (3.0f * 0x1p-24f / (1.0f - 3.0f * 0x1p-24f))
#define hs__bvh_far_up (1.0f + 2.0f * HS__BVH_GAMMA3)
#define hs__bvh_near_down (1.0f - 2.0f * HS__BVH_GAMMA3)
/* Boxes are culled against the best hit so far widened by HS__BVH_TIE_SLACK: a
 * triangle at exactly the best t (a tie, which goes to the lower index)
 * must still be tested although its box's entry distance and the
 * triangle's t are rounded differently. */
#define HS__BVH_TIE_SLACK (1.0f + 0x1p-16f)

typedef struct hs__bvh_tray {
    hs_ray_pre pre;
    __m128 org, inv, neg; /* neg: all-ones lanes where the direction's sign bit is set */
    float tmin;
    int wide; /* box - org may overflow float: the double slab test */
} hs__bvh_tray;

/* The slab test of one box (SSE2): near faces by the direction's sign,
 * (face - org) * inv rounded by hs__bvh_near_down / hs__bvh_far_up as in the scalar
 * form, lanes 0..2 reduced with max_ss / min_ss, which keep the running
 * bound when a lane is NaN (0 * inf: the ray lies in that face plane).
 * Both loads stay inside the box (lo.x..hi.x and lo.z..hi.z); lane 3
 * holds a copy of a coordinate and is never used. */
static inline int hs__bvh_slab_f(__m128 lo, __m128 hi, const hs__bvh_tray *r, float tmax,
                                 float *tnear) {
    __m128 nr = _mm_or_ps(_mm_and_ps(r->neg, hi), _mm_andnot_ps(r->neg, lo));
    __m128 fr = _mm_or_ps(_mm_and_ps(r->neg, lo), _mm_andnot_ps(r->neg, hi));
    __m128 a = _mm_mul_ps(_mm_mul_ps(_mm_sub_ps(nr, r->org), r->inv),
                          _mm_set1_ps(hs__bvh_near_down));
    __m128 f = _mm_mul_ps(_mm_mul_ps(_mm_sub_ps(fr, r->org), r->inv), _mm_set1_ps(hs__bvh_far_up));
    __m128 t0 = _mm_max_ss(_mm_shuffle_ps(a, a, 2), _mm_set_ss(r->tmin));
    t0 = _mm_max_ss(_mm_shuffle_ps(a, a, 1), t0);
    t0 = _mm_max_ss(a, t0);
    __m128 t1 = _mm_min_ss(_mm_shuffle_ps(f, f, 2), _mm_set_ss(tmax));
    t1 = _mm_min_ss(_mm_shuffle_ps(f, f, 1), t1);
    t1 = _mm_min_ss(f, t1);
    *tnear = _mm_cvtss_f32(t0);
    return _mm_comile_ss(t0, t1);
}

/* Box bx (lanes 0..2 of the two loads). */
static inline int hs__bvh_box_hit_f(const hs_aabb *bx, const hs__bvh_tray *r, float tmax,
                                    float *tnear) {
    __m128 lo = _mm_loadu_ps(&bx->lo.x), hz = _mm_loadu_ps(&bx->lo.z);
    return hs__bvh_slab_f(lo, _mm_shuffle_ps(hz, hz, _MM_SHUFFLE(3, 3, 2, 1)), r, tmax, tnear);
}

/* Box bx inflated by d on every side (d >= 0; the caller's bound covers
 * the rounding of the float subtraction and addition). */
static inline int hs__bvh_box_hit_fi(const hs_aabb *bx, const hs__bvh_tray *r, float tmax,
                                     float *tnear, __m128 d) {
    __m128 lo = _mm_loadu_ps(&bx->lo.x), hz = _mm_loadu_ps(&bx->lo.z);
    __m128 hi = _mm_shuffle_ps(hz, hz, _MM_SHUFFLE(3, 3, 2, 1));
    return hs__bvh_slab_f(_mm_sub_ps(lo, d), _mm_add_ps(hi, d), r, tmax, tnear);
}

/* The same in double (pre.od, pre.invd), for rays in scenes whose
 * coordinates and origin are so large that face - org overflows float
 * (a scene spanning +-3e38), and for directions whose float inverse
 * overflows (a component of 2^-128); NaN lanes (0 * inf) keep the running
 * bound as in the float form. */
static inline int hs__bvh_box_hit_d(const hs_aabb *bx, const hs__bvh_tray *r, float tmax,
                                    float *tnear) {
    double t0 = r->tmin, t1 = tmax;
    for (int k = 0; k < 3; k++) {
        double lo = hs_vget(bx->lo, k), hi = hs_vget(bx->hi, k);
        double nr = r->pre.neg[k] ? hi : lo, fr = r->pre.neg[k] ? lo : hi;
        double a = (nr - r->pre.od[k]) * r->pre.invd[k] * (1 - 0x1p-50),
               f = (fr - r->pre.od[k]) * r->pre.invd[k] * (1 + 0x1p-50);
        if (a > t0) t0 = a;
        if (f < t1) t1 = f;
    }
    *tnear = (float)t0;
    return t0 <= t1;
}

static inline int hs__bvh_box_test(const hs_aabb *bx, const hs__bvh_tray *r, float tmax,
                                   float *tnear) {
    return __builtin_expect(r->wide, 0) ? hs__bvh_box_hit_d(bx, r, tmax, tnear)
                                        : hs__bvh_box_hit_f(bx, r, tmax, tnear);
}

/* Largest |coordinate| of a box. */
static inline float hs__bvh_box_mag(const hs_aabb *b) {
    float m = 0;
    for (int k = 0; k < 3; k++) {
        float x = fabsf(hs_vget(b->lo, k)), y = fabsf(hs_vget(b->hi, k));
        if (x > m) m = x;
        if (y > m) m = y;
    }
    return m;
}

static inline int hs__bvh_tray_init(const hs_ray *ray, hs__bvh_tray *r) {
    if (!hs_ray_prepare(ray, &r->pre)) return 0;
    r->org = _mm_setr_ps(r->pre.org[0], r->pre.org[1], r->pre.org[2], 0.0f);
    r->inv = _mm_setr_ps(r->pre.inv[0], r->pre.inv[1], r->pre.inv[2], 0.0f);
    r->neg = _mm_castsi128_ps(_mm_setr_epi32(-r->pre.neg[0], -r->pre.neg[1], -r->pre.neg[2], 0));
    r->tmin = ray->tmin > 0.0f ? ray->tmin : 0.0f;
    r->wide = 0;
    return 1;
}

#endif
