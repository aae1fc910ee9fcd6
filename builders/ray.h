/* builders/ray.h: rays, hits and the watertight ray/triangle test shared by
 * every acceleration structure (builders/accel.h) and the brute force
 * reference.
 *
 * Triangle test: exact decisions. With A, B, C the vertices relative to
 * the ray origin o (in double) and d the direction, the edge functions
 * U = d.(B x C), V = d.(C x A), W = d.(A x B) and T = A.(B x C) are
 * evaluated in double with a forward error bound (a static filter in the
 * manner of Shewchuk 1997); a sign the bound leaves open is recomputed
 * exactly with floating-point expansions (builders/ray_exact.h). So the
 * test decides hit or miss exactly as real arithmetic on the float inputs
 * does (the CGAL oracle of proofs_check/exact.h, checked by tests/
 * test_robust.c): the ray meets the closed triangle iff U, V, W have no
 * mixed signs and are not all zero, and the hit is ahead iff T has the
 * sign of U + V + W (t = 0 counts). Consequences: an edge or vertex shared
 * by two triangles is hit by both (no ray slips through a closed mesh); a
 * triangle with zero area (collinear or coincident vertices, exactly) is
 * never hit, nor is one whose plane contains the ray; slivers are hit
 * exactly where they are. Only t and the barycentrics are rounded: t is
 * the barycentric mean of the vertices' coordinate along the ray's
 * dominant axis in double, or, where its error bound exceeds 2^-30 of t
 * (a hit near the origin on a long triangle, grazing rays), T / (U + V + W)
 * from the exact determinants; either way within 2^-30 of t relatively. This replaces Woop, Benthin & Wald's sheared float test
 * (JCGT 2013), whose decisions were exact only for the sheared ray and
 * gave false hits on slivers and zero-area triangles and lost every hit
 * past 1e19 (float overflow of its products). Backfaces count (no
 * culling). Hits are accepted for tmin <= t <= tmax (float t). Hits are
 * ordered by their double t; ties (equal t, e.g. at a shared edge) go to
 * the lower primitive index, so every traversal and the brute force report
 * the same primitive.
 *
 * The functions are implemented in builders/kd_trace.c, beside the k-d
 * traversal that inlines the same test into its leaf loop.
 * Ownership: rays, hits and prepared rays are plain values.
 * Thread-safety: reentrant. Complexity: O(1) per test (about 60 flops in
 * double; the exact fallback a few thousand, rare), brute force O(n). */
#ifndef HS_RAY_H
#define HS_RAY_H

#include "scenes/hier.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_ray {
    hs_vec3 org, dir; /* dir need not be normalised; t is in units of dir */
    float tmin, tmax; /* accepted hits: tmin <= t <= tmax; tmin < 0 acts as 0 */
} hs_ray;

enum { HS_HIT_FALLBACK = 1 }; /* hs_hit.flags: brute force after a failed expansion */

typedef struct hs_hit {
    float t;       /* ray parameter of the hit (tmax when none) */
    float u, v;    /* barycentric weights of v[1] and v[2]: p = (1-u-v) v0 + u v1 + v v2 */
    uint32_t prim; /* primitive index into hier->tris, HS_NONE if none */
    uint32_t flags;
} hs_hit;

/* Traversal cost of one ray (nodes visited, triangles tested), kept also
 * when counters are compiled out. */
typedef struct hs_ray_cost {
    uint32_t nodes, tris;
} hs_ray_cost;

/* Per-ray set-up of the triangle test and the slab tests. */
typedef struct hs_ray_pre {
    float org[3], dir[3], inv[3];
    int neg[3];          /* sign bit of dir: the child a ray enters first */
    double od[3], dd[3]; /* org and dir in double (exact copies) */
    double invd[3];      /* 1 / dd (+-inf for +-0) */
    double dsum;         /* |dir.x| + |dir.y| + |dir.z| */
    int k;               /* dominant axis of dir (t is interpolated along it) */
} hs_ray_pre;

/* 0 if the ray is unusable (a non-finite component, zero direction, NaN
 * tmin/tmax): such a ray hits nothing. A direction component under 2^-128
 * in magnitude (its reciprocal overflows float) is taken as zero. */
int hs_ray_prepare(const hs_ray *ray, hs_ray_pre *pre);

/* Tests one triangle against a prepared ray. On a hit with tmin <= t <= tmax
 * returns 1 and sets *t, *u, *v; otherwise returns 0. */
int hs_ray_tri(const hs_ray_pre *pre, const hs_tri *tri, float tmin, float tmax, float *t, float *u,
               float *v);

/* The same with t in double (before its rounding to float; tmin and tmax
 * are still applied to the float t). Structures should order hits by this
 * t, then by primitive index, as the k-d traversal and the brute force do:
 * two surfaces crossing near the hit then come out in their exact order
 * (float t's would tie and the lower index would win). */
int hs_ray_tri_d(const hs_ray_pre *pre, const hs_tri *tri, float tmin, float tmax, double *t,
                 float *u, float *v);

/* Convenience: the same for one ray and one triangle (prim set to 0). */
int hs_intersect_tri(const hs_ray *ray, const hs_tri *tri, hs_hit *hit);

/* Reference: closest hit over all triangles of h with the same triangle
 * test (and the same tie rule). O(n). Returns 1 on a hit. */
int hs_brute_intersect(const hs_hier *h, const hs_ray *ray, hs_hit *hit);

#ifdef __cplusplus
}
#endif
#endif
