/* builders/kd_trace.h: rays, watertight ray/triangle tests, k-d traversal
 * (eager and lazy trees), brute force reference, pinhole camera rays and
 * multi-threaded primary-ray tracing of a view.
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
 * k-d traversal: stack based, front to back. The ray is clipped to the root
 * box with the slab test, the exit distance enlarged by 1 + 2 gamma(3)
 * (Ize 2013, "Robust BVH ray traversal"); a ray parallel to a slab is
 * inside it or not by its origin (faces included). At an inner node the child the ray
 * enters first is chosen by the sign bit of the direction and the plane
 * distance ts decides which children the interval [t0, t1] reaches, with a
 * relative margin of 2^-20 so that no child the exact ray touches is
 * skipped (origins on split planes and flat voxels included). A zero
 * direction component (+0 or -0) makes ts = +-inf, which sends the ray to
 * the side its origin is on, or NaN when the ray lies in the plane, which
 * sends it to both children with its whole interval (IEEE arithmetic; do
 * not build this file with -ffast-math).
 * Overlapping references: a primitive may sit in several leaves. The
 * traversal keeps the best hit found so far, whatever leaf it came from,
 * and skips every stacked node that starts beyond it (entry > t_best
 * (1 + 2^-16)); it stops when the stack is empty. A hit is never rejected
 * for lying outside the current leaf, so the result is the exact minimum
 * over all primitives the ray's leaves reference, which is the brute force
 * minimum. (The stack is not sorted by entry: a ray lying in a split plane
 * stacks the second child with its whole interval, so a node beyond the
 * hit does not mean that every node below it on the stack is.)
 * Lazy trees: a node of kind HS_KD_UNBUILT is expanded on the spot with
 * hs_kd_expand (thread-safe) and traversal continues into it. If expansion
 * fails (out of memory) the ray falls back to the brute force over all
 * primitives (correct, slow) and the hit says so (HS_HIT_FALLBACK).
 *
 * Counters (hs_counters, builders/counters.h): rays, nodes_visited (nodes
 * whose kind was read, leaves included), tris_tested (ray/triangle tests),
 * hits; lazy expansion adds its build work to the same struct.
 *
 * Ownership: rays, hits and cameras are plain values. Traversal borrows the
 * tree and never allocates (its stack is a fixed array on the C stack:
 * trees are at most 200 deep, kdtree.h). hs_trace_view allocates only its
 * per-thread records. Thread-safety: any number of threads may trace one
 * tree at once (lazy trees too); each thread needs its own hs_counters.
 * Complexity: a ray costs O(nodes visited + triangles tested); brute force
 * O(n). */
#ifndef HS_KD_TRACE_H
#define HS_KD_TRACE_H

#include "counters.h"
#include "kdtree.h"
#include "scenes/hier.h"
#include "scenes/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_ray {
    hs_vec3 org, dir;  /* dir need not be normalised; t is in units of dir */
    float tmin, tmax;  /* accepted hits: tmin <= t <= tmax; tmin < 0 acts as 0 */
} hs_ray;

enum { HS_HIT_FALLBACK = 1 }; /* hs_hit.flags: brute force after a failed expansion */

typedef struct hs_hit {
    float t;       /* ray parameter of the hit (tmax when none) */
    float u, v;    /* barycentric weights of v[1] and v[2]: p = (1-u-v) v0 + u v1 + v v2 */
    uint32_t prim; /* primitive index into hier->tris, HS_NONE if none */
    uint32_t flags;
} hs_hit;

/* Per-ray set-up of the watertight test (dominant axis, shear). */
typedef struct hs_ray_pre {
    int kx, ky, kz;
    float sx, sy, sz;
    float org[3], dir[3], inv[3];
    int neg[3]; /* sign bit of dir: the child a ray enters first */
} hs_ray_pre;

/* 0 if the ray is unusable (a non-finite component, zero direction, NaN
 * tmin/tmax): such a ray hits nothing. */
int hs_ray_prepare(const hs_ray *ray, hs_ray_pre *pre);

/* Tests one triangle against a prepared ray. On a hit with tmin <= t <= tmax
 * returns 1 and sets *t, *u, *v; otherwise returns 0. */
int hs_ray_tri(const hs_ray_pre *pre, const hs_tri *tri, float tmin, float tmax,
               float *t, float *u, float *v);

/* Convenience: the same for one ray and one triangle (prim set to 0). */
int hs_intersect_tri(const hs_ray *ray, const hs_tri *tri, hs_hit *hit);

/* Closest hit in a k-d tree (lazy nodes are expanded on the way, which is
 * why the tree is not const). Returns 1 on a hit. hit is always written.
 * ctr may be NULL. */
int hs_kd_intersect(hs_kd_tree *t, const hs_ray *ray, hs_hit *hit, hs_counters *ctr);

/* The same with the ray's traversal cost returned (nodes visited, triangles
 * tested), also when counters are compiled out. cost may be NULL. */
typedef struct hs_ray_cost {
    uint32_t nodes, tris;
} hs_ray_cost;
int hs_kd_intersect_cost(hs_kd_tree *t, const hs_ray *ray, hs_hit *hit,
                         hs_counters *ctr, hs_ray_cost *cost);

/* Reference: closest hit over all triangles of h with the same triangle
 * test (and the same tie rule). O(n). Returns 1 on a hit. */
int hs_brute_intersect(const hs_hier *h, const hs_ray *ray, hs_hit *hit);

/* ==== camera ========================================================== */

/* Pinhole camera: eye, orthonormal basis (right, up, -forward), tan(fov/2).
 * Pixel (x, y), y = 0 at the top, shoots through its centre. */
typedef struct hs_camera {
    double eye[3], fwd[3], right[3], up[3];
    double tan_half_y, aspect;
    uint32_t w, h;
} hs_camera;

/* Largest image the tracer accepts (side, pixels). */
#define HS_TRACE_MAX_SIDE 32768u
#define HS_TRACE_MAX_PIXELS (1u << 28)

/* Sets up the camera of view v for a w x h image. aspect = v->aspect, or
 * w / h when that is 0. HS_ERR_INPUT for a non-finite view, eye == target,
 * an up vector parallel to the view direction, fov_y outside (0, 180),
 * a negative aspect or a zero image size; HS_ERR_LIMIT above the limits. */
hs_status hs_camera_init(hs_camera *c, const hs_view *v, uint32_t w, uint32_t h,
                         hs_err *err);
/* Primary ray through pixel (x, y): origin at the eye, unit direction,
 * tmin 0, tmax FLT_MAX. */
hs_ray hs_camera_ray(const hs_camera *c, uint32_t x, uint32_t y);

/* ==== tracing a view ================================================== */

typedef struct hs_trace_stats {
    uint64_t rays, hits;
    /* Traversal cost, kept also when counters are compiled out. */
    uint64_t nodes_visited, tris_tested;
    uint32_t cost_max;   /* largest nodes + triangles of one ray */
    uint64_t fallbacks;  /* rays that fell back to brute force (OOM) */
    unsigned threads;    /* threads actually used */
    double seconds;      /* wall clock of the trace */
    double rays_per_s;   /* rays / seconds (0 if too fast to time) */
} hs_trace_stats;

/* Number of online processors (at least 1). */
unsigned hs_trace_default_threads(void);

/* Traces the w x h primary rays of view v. threads: 0 = one per processor.
 * Rows are dealt to the threads statically and interleaved (row y goes to
 * thread y mod threads); per-thread counters are summed at the end, so
 * hits, costs and counters are the same for every thread count. A lazy
 * tree is expanded as rays reach it.
 * hits (may be NULL): w*h records, row-major, y = 0 at the top.
 * cost (may be NULL): w*h values, nodes visited + triangles tested per ray.
 * ctr, stats may be NULL. Errors: those of hs_camera_init. If a thread
 * cannot be started, its rows are traced by the calling thread. */
hs_status hs_trace_view(hs_kd_tree *t, const hs_view *v, uint32_t w, uint32_t h,
                        unsigned threads, hs_hit *hits, uint32_t *cost,
                        hs_counters *ctr, hs_trace_stats *stats, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
