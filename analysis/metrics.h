/* analysis/metrics.h: quality and shape figures of an acceleration
 * structure (any hs_accel: a k-d tree, a BVH), and its measured ray cost on
 * a view, with a JSON writer. A node's probability is its region's area
 * over its parent's (k-d voxels, BVH boxes).
 *
 * C_SAM (docs/definitions.md, builders/sah.h): the root's recursive cost, an inner
 * node C_I + sum_children (SA_child / SA) cost(child), a leaf K_I * N
 * (N = references held; an empty leaf costs 0). No empty bonus: that is a
 * build heuristic, not part of a tree's cost. When a node's voxel has zero
 * area (all geometry on a line) each child gets ratio 1/2, as in
 * hs_sah_split.
 * Lazy trees: unbuilt nodes are not looked into. C_SAM then is the cost of
 * the built part only (an unbuilt node costs 0, a lower bound), the
 * conditional probability mass of the unbuilt nodes is reported
 * (unbuilt_prob: sum of SA_node / SA_root along the built path) and q is
 * not given (NaN; JSON null) unless the tree is complete.
 * Quality q (paper section 4, docs/definitions.md): for a binary tree
 * q = (C_SAM / K_I / (2 n))^(1 / log2 n), with n the hierarchy's
 * primitives, C_SAM in units of one primitive test (divided by K_I) and
 * the paper's fixed leaf bound c = F = 2 (Observation 1 states the cost of
 * a binary tree of quality q as 2 n^(1 + log2 q)). Derived values: a tree
 * that is one leaf has C_SAM / K_I = n, so q = 2^(-1 / log2 n) (0.5 at
 * n = 2, 0.933 at n = 1024, tending to 1); q <= 1 whenever C_SAM / K_I <=
 * 2 n, in particular for any tree the SAH prefers to one leaf
 * (C_SAM / K_I <= n, q <= 2^(-1 / log2 n)); q is undefined (NaN) for
 * n < 2 or C_SAM = 0. The mean leaf cost (c_leaf) is reported beside it
 * as a shape figure only: q does not use it.
 * q is reported for the tree's own SAH set and for the "default" and
 * "pbrt" sets (sah.h); lower is better.
 *
 * Ownership: results are plain values; inputs are borrowed for the call.
 * Thread-safety: hs_metrics_get reads the tree only (safe on a k-d tree
 * while other threads expand it: it reads kinds with acquire semantics and
 * treats what is unbuilt at that moment as unbuilt). hs_metrics_rays
 * traces (and so expands lazy trees). Complexity: O(nodes built) plus the
 * rays traced. */
#ifndef HS_METRICS_H
#define HS_METRICS_H

#include <stdio.h>

#include "builders/accel.h"
#include "builders/sah.h"
#include "builders/view_trace.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Leaf-size histogram: bucket 0 holds empty leaves, bucket k >= 1 leaves of
 * 2^(k-1) .. 2^k - 1 references. */
#define HS_METRICS_HIST 33

typedef struct hs_kd_cost {
    hs_sah sah;                   /* the set used (name is a static string) */
    double c_sam;                 /* root's recursive cost (built part of a lazy tree) */
    double c_leaf;                /* K_I * mean references per non-empty leaf (a shape
                        figure; q does not use it) */
    double q;                     /* quality, NaN when undefined or the tree is incomplete */
    double inner_part, leaf_part; /* c_sam = inner_part + leaf_part */
} hs_kd_cost;

typedef struct hs_kd_metrics {
    uint64_t prims; /* n: primitives of the hierarchy */
    uint64_t nodes, inner, leaves, empty_leaves, unbuilt;
    uint64_t refs;        /* references stored in leaves */
    uint64_t distinct;    /* distinct primitives referenced (v) */
    uint64_t leaf_max;    /* largest leaf */
    uint32_t depth_max;   /* deepest leaf (root = 0) */
    double depth_mean;    /* mean depth over all leaves, empty ones included */
    double depth_mean_sa; /* mean leaf depth weighted by SA_leaf / SA_root */
    double refs_per_prim; /* refs / n */
    double refs_per_leaf; /* refs / non-empty leaves */
    double unbuilt_prob;  /* sum over unbuilt nodes of SA_node / SA_root */
    uint64_t leaf_hist[HS_METRICS_HIST];
    int complete;         /* 1 if no node is unbuilt */
    hs_kd_cost cost_tree; /* under the tree's own params.sah */
    hs_kd_cost cost_default, cost_pbrt;
} hs_kd_metrics;

/* Measured ray cost of primary rays on one view. */
typedef struct hs_ray_metrics {
    const char *view; /* borrowed view name (may be NULL) */
    uint32_t width, height;
    uint64_t rays, hits;
    double nodes_per_ray, tris_per_ray, cost_per_ray; /* cost = nodes + tris */
    uint64_t cost_max;                                /* largest nodes + triangles of one ray */
    uint64_t expansions;                              /* lazy nodes built while tracing */
    unsigned threads;
    double rays_per_s; /* wall clock: not repeatable */
} hs_ray_metrics;

/* C_SAM and q of t under the SAH set s. */
hs_status hs_metrics_cost(const hs_accel *t, const hs_sah *s, hs_kd_cost *out, hs_err *err);

/* Everything except the ray figures. HS_ERR_NOMEM on OOM, HS_ERR_INTERNAL
 * for a node whose kind is unknown. */
hs_status hs_metrics_get(const hs_accel *t, hs_kd_metrics *m, hs_err *err);

/* Traces view v at w x h on `threads` threads (0: one per processor) and
 * fills r (all fields). On a lazy tree this builds what the rays reach:
 * call hs_metrics_get afterwards to see the built part. ctr may be
 * NULL. Errors: those of hs_view_trace. */
hs_status hs_metrics_rays(hs_accel *t, const hs_view *v, uint32_t w, uint32_t h, unsigned threads,
                          hs_ray_metrics *r, hs_counters *ctr, hs_err *err);

/* The paper's quality of an F-ary tree over n primitives whose cost is
 * c_sam under an SAH set with primitive-test cost k_i:
 * q = (c_sam / k_i / (F n))^(1 / log_F n) (paper section 4, with c = F).
 * fanout = 2 for k-d trees and binary BVHs, F_I for the input hierarchy
 * (analysis/hier_quality.h). NaN when n < 2, fanout < 2, k_i <= 0 or
 * c_sam <= 0 or not finite. */
double hs_quality(double c_sam, double k_i, double n, double fanout);

/* Writes m (and r, under "rays"; null when r is NULL) as one JSON object,
 * no trailing newline; non-finite numbers are written as null. */
void hs_kd_metrics_json(const hs_kd_metrics *m, const hs_ray_metrics *r, FILE *f);
/* Human summary, one "name value" line each, indented by 'indent'; r may
 * be NULL. */
void hs_kd_metrics_print(const hs_kd_metrics *m, const hs_ray_metrics *r, FILE *f, int indent);

#ifdef __cplusplus
}
#endif
#endif
