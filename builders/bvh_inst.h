/* builders/bvh_inst.h: `bvh-instanced`, a two-level BVH (private to
 * builders/ and its tests; everything else sees it through hs_accel).
 *
 * Bottom level: one binary BVH per distinct mesh, in mesh-local space,
 * built once however many instances use the mesh (bvh-binned's builder,
 * bvh_cut.c, run over the hierarchy's mesh-local triangles, scenes/hier.h
 * instance table). An instance whose mesh no other instance uses, or
 * whose transform is ill-conditioned (singular, non-finite inverse, or
 * condition number ||A|| ||A^-1|| above HS_BVH_INST_KAPPA_MAX in the
 * infinity norm), is inlined: its BVH is built over its world triangles
 * and traversed with the world ray, as a plain BVH is.
 * Top level: a BVH over the instances built from the input hierarchy
 * (bvh-hier's builder over the hierarchy's scene-graph nodes above the
 * MESH nodes, each instance one element with its world box), so the cut,
 * the a parameter and the straddle rule are bvh-hier's.
 * A hierarchy without an instance table (not made by hs_hier_from_scene)
 * is one inlined instance over all its triangles.
 *
 * Traversal: the top level in world space with bvh.c's slab test; an
 * instance's world box is tested, then the ray is taken to local space in
 * double (x_l = A^-1 (x - t)) and the bottom BVH is traversed with a
 * slab test (bvh_slab.h's float one on the ray rounded to float when its
 * range allows, with delta grown by that rounding; else a double one)
 * against each box inflated by a per-ray bound delta on
 * (1) how far the float world triangles lie from the exact image of the
 * local ones (2^-23 of the instance's largest world coordinate plus the
 * double error of the matrix product, taken back through ||A^-1||) and
 * (2) the rounding of the local ray (kappa^2 2^-44 of the local
 * magnitudes, kappa 2^-44 ||A^-1|| of the world ones). Leaves test the
 * WORLD triangles h->tris[prim_first + local id] with hs_ray_tri_d and the
 * tie rule of ray.h, so closest hits equal brute force over h->tris bit for
 * bit. The argument is in docs/builders.md ("bvh-instanced").
 *
 * Walk (hs_accel_root / hs_accel_node_get): one binary tree; the top
 * tree's inner nodes, then a top leaf of k > 1 instances as a chain of
 * k - 1 inner nodes (each: one instance, the rest), then each instance's
 * bottom BVH walked once per instance with world ids (prim_first + local
 * id) in its leaves. A bottom node's region is the world box of its
 * transformed local box (rounded outward by a bound on the rounding),
 * intersected with the instance's world box and the parent's region, so
 * regions nest and contain their triangles. Handles (hs_accel_node.ref)
 * are integers, not pointers: tag (2 bits: top node, chain, instance
 * node) | index << 2 | index << 33. The leaves' world-id lists are made on
 * the first walk (4 bytes per world triangle, under a lock), not by the
 * build.
 * Figures: hs_accel_stats and the counters nodes / leaves / leaf_refs /
 * depth_max are those of the walked tree (each instance's BVH counted per
 * instance, as every consumer of the walk sees it); the stored tree (one
 * BVH per distinct mesh) is in hs_bvh_inst_figures. Work counters
 * (prims_touched, events, candidates, sift, sorted, ...) are the sum of the
 * bottom builds (each distinct mesh once) and of the top build (the
 * instances: prims_touched counts each once).
 *
 * Ownership: the structure owns its flattened trees and the world-id
 * table; it borrows the hierarchy. Thread-safety: tracing may run on any
 * number of threads; walks too (the world-id table is made under a lock).
 * Complexity: build O(d log d) for d distinct triangles plus the top
 * build's O(x) per node over the instances; memory 40 bytes per stored node,
 * 4 per stored reference, 168 per instance (+ 4 per world triangle after a
 * walk). Eager only. */
#ifndef HS_BVH_INST_H
#define HS_BVH_INST_H

#include "accel.h"

/* Instances with a larger infinity-norm condition number are inlined. */
#define HS_BVH_INST_KAPPA_MAX 1024.0

/* Test-only switch (tests/test_bvh_inst.c negative control): non-zero
 * drops the box inflation of the local-space slab test, so rays that graze
 * an instanced triangle can miss it. Real builds and traces leave it 0. */
extern int hs__bvh_inst_no_inflate;
/* Test-only switch: non-zero makes every local-space slab test the double
 * one (the float one is used when lray_float's range checks pass). */
extern int hs__bvh_inst_force_double;

typedef struct hs_bvh_inst_figures {
    uint32_t instances, inlined; /* all instances; inlined ones */
    uint32_t trees;              /* bottom BVHs stored (distinct meshes + inlined) */
    uint64_t stored_nodes;       /* top + bottom nodes as stored */
    uint64_t stored_refs;        /* references in stored bottom leaves */
    uint64_t top_nodes;          /* of which in the top BVH */
    uint64_t walked_nodes;       /* = hs_accel_stats.nodes */
} hs_bvh_inst_figures;

/* 1 and *f if a is a bvh-instanced structure, else 0. */
int hs_bvh_inst_figures_get(const hs_accel *a, hs_bvh_inst_figures *f);

#endif
