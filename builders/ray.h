/* builders/ray.h: rays, hits and the watertight ray/triangle test shared by
 * every acceleration structure (builders/accel.h) and the brute force
 * reference.
 *
 * Triangle test: Woop, Benthin & Wald 2013, "Watertight ray/triangle
 * intersection" (JCGT 2(1)): the vertices are translated to the ray origin,
 * permuted so that the ray's dominant axis is z (x and y swapped when that
 * component is negative, to keep the winding), sheared and scaled so that
 * the ray becomes the +z axis; the 2D edge functions U, V, W are then
 * recomputed in double when any of them is exactly 0. An edge or vertex
 * shared by two triangles is therefore hit by at least one of them (no
 * ray slips through a closed mesh). Backfaces count (no culling). A
 * degenerate triangle (hs_tri_degenerate: zero area in double) never hits.
 * Hits are accepted for tmin <= t <= tmax. Ties (equal t, e.g. at a shared
 * edge) go to the lower primitive index, so every traversal and the brute
 * force report the same primitive.
 *
 * The functions are implemented in builders/kd_trace.c, beside the k-d
 * traversal that inlines the same test into its leaf loop.
 * Ownership: rays, hits and prepared rays are plain values.
 * Thread-safety: reentrant. Complexity: O(1) per test, brute force O(n). */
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

/* Per-ray set-up of the watertight test (dominant axis, shear). */
typedef struct hs_ray_pre {
    int kx, ky, kz;
    float sx, sy, sz;
    float org[3], dir[3], inv[3];
    int neg[3]; /* sign bit of dir: the child a ray enters first */
} hs_ray_pre;

/* 0 if the ray is unusable (a non-finite component, zero direction, NaN
 * tmin/tmax): such a ray hits nothing. A direction component under 2^-128
 * in magnitude (its reciprocal overflows float) is taken as zero. */
int hs_ray_prepare(const hs_ray *ray, hs_ray_pre *pre);

/* Tests one triangle against a prepared ray. On a hit with tmin <= t <= tmax
 * returns 1 and sets *t, *u, *v; otherwise returns 0. */
int hs_ray_tri(const hs_ray_pre *pre, const hs_tri *tri, float tmin, float tmax, float *t, float *u,
               float *v);

/* Convenience: the same for one ray and one triangle (prim set to 0). */
int hs_intersect_tri(const hs_ray *ray, const hs_tri *tri, hs_hit *hit);

/* Reference: closest hit over all triangles of h with the same triangle
 * test (and the same tie rule). O(n). Returns 1 on a hit. */
int hs_brute_intersect(const hs_hier *h, const hs_ray *ray, hs_hit *hit);

#ifdef __cplusplus
}
#endif
#endif
