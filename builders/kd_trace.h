/* builders/kd_trace.h: k-d traversal (closest hit and any hit, eager and
 * lazy trees) and the brute force reference. Rays, hits and the watertight
 * triangle test are declared in builders/ray.h (implemented here, inlined
 * into the leaf loop); the camera and the view tracer, which take any
 * structure, are in builders/view_trace.h.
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
 * Ownership: traversal borrows the tree and never allocates (its stack is
 * a fixed array on the C stack: trees are at most 200 deep, kdtree.h).
 * Thread-safety: any number of threads may trace one tree at once (lazy
 * trees too); each thread needs its own hs_counters.
 * Complexity: a ray costs O(nodes visited + triangles tested); brute force
 * O(n). */
#ifndef HS_KD_TRACE_H
#define HS_KD_TRACE_H

#include "counters.h"
#include "kdtree.h"
#include "ray.h"
#include "view_trace.h"
#include "scenes/hier.h"
#include "scenes/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Closest hit in a k-d tree (lazy nodes are expanded on the way, which is
 * why the tree is not const). Returns 1 on a hit. hit is always written.
 * ctr may be NULL. */
int hs_kd_intersect(hs_kd_tree *t, const hs_ray *ray, hs_hit *hit, hs_counters *ctr);

/* The same with the ray's traversal cost returned (nodes visited, triangles
 * tested, hs_ray_cost), also when counters are compiled out. cost may be
 * NULL. */
int hs_kd_intersect_cost(hs_kd_tree *t, const hs_ray *ray, hs_hit *hit, hs_counters *ctr,
                         hs_ray_cost *cost);

/* Any hit: 1 if some primitive is hit with tmin <= t <= tmax (the first
 * found, not the closest). Same traversal, stopping at the first hit. */
int hs_kd_occluded(hs_kd_tree *t, const hs_ray *ray, hs_counters *ctr, hs_ray_cost *cost);

#ifdef __cplusplus
}
#endif
#endif
