/* builders/counters.h: work counters shared by every builder and traversal.
 *
 * Units (README "Definitions", docs/definitions.md "Work"), counted per event, exact and repeatable:
 *  nodes        output tree nodes created (inner + leaves), lazy: built ones
 *  leaves       leaves created (empty leaves included)
 *  candidates   split candidates whose SAH cost was evaluated
 *  events       split events read by the plane evaluators: each pass of a
 *               sweep over an axis' sorted events, of a scan's binning and
 *               of its refinement (sah_eval.h) adds the events it reads
 *  sorted       elements passed to a sort (a sort of m elements adds m)
 *  sort_work    sum over sorts of m * ceil(log2 m): comparison-model cost
 *  sift         element classifications left / right / both after a split
 *  refinements  input-hierarchy nodes replaced by their children
 *  clips        triangle-voxel clips (perfect splits)
 *  prims_touched primitive records read by a builder (bounds or vertices)
 *  leaf_refs    primitive references stored in leaves
 *  expansions   lazy nodes expanded by traversal
 *  refits       nodes whose box was recomputed from its children or
 *               primitives without a split decision (bvh-refit, and the
 *               refit of the previous frame's BVH in bvh-temporal)
 * Per-node maxima: cut_max (largest cut x at one node), cut_over (nodes whose
 * cut reached a + F_I or more outside the section-9 allowance and the
 * safety net), allowance (nodes that used that allowance), fallbacks
 * (nodes where the from-hierarchy safety net refined a cut down to its
 * primitives because a large leaf loomed: assumption 2 failing, see
 * builders/kd_hier.c), depth_max, node_candidates_max,
 * node_sift_max.
 * Traversal (per trace call, summed over rays): rays, nodes_visited,
 * tris_tested, hits.
 *
 * Counting must not change the tree: HS_COUNT only adds to the struct.
 * With HS_ENABLE_COUNTERS=0 (lean timing builds) HS_COUNT compiles out.
 * Ownership: caller-owned; pass NULL for none. Not thread-safe: use one
 * struct per thread and hs_counters_add them. */
#ifndef HS_COUNTERS_H
#define HS_COUNTERS_H

#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_counters {
    uint64_t nodes, leaves, candidates, events, sorted, sort_work, sift, refinements, clips,
        prims_touched, leaf_refs, expansions, refits;
    uint64_t cut_max, cut_sum, cut_nodes, cut_over, allowance, fallbacks, depth_max,
        node_candidates_max, node_sift_max;
    uint64_t rays, nodes_visited, tris_tested, hits;
} hs_counters;

#ifndef HS_ENABLE_COUNTERS
#define HS_ENABLE_COUNTERS 1
#endif

#if HS_ENABLE_COUNTERS
#define HS_COUNT(c, f, n)               \
    do {                                \
        if (c) (c)->f += (uint64_t)(n); \
    } while (0)
#define HS_COUNT_MAX(c, f, v)                                      \
    do {                                                           \
        if ((c) && (uint64_t)(v) > (c)->f) (c)->f = (uint64_t)(v); \
    } while (0)
#else
#define HS_COUNT(c, f, n) ((void)sizeof(c), (void)sizeof(n))
#define HS_COUNT_MAX(c, f, v) ((void)sizeof(c), (void)sizeof(v))
#endif

/* m * ceil(log2 m), the comparison-model cost of sorting m elements. */
static inline uint64_t hs_sort_cost(uint64_t m) {
    uint64_t lg = 0;
    while ((1ull << lg) < m) lg++;
    return m * lg;
}

/* Total build work in one unit: candidates + events + sort_work + sift +
 * refinements + clips + prims_touched + refits. Complexity checks fit this
 * figure. */
static inline uint64_t hs_counters_work(const hs_counters *c) {
    return c->candidates + c->events + c->sort_work + c->sift + c->refinements + c->clips +
           c->prims_touched + c->refits;
}

/* a += b (sums add, maxima take the max). */
void hs_counters_add(hs_counters *a, const hs_counters *b);
/* One JSON object, no trailing newline. */
void hs_counters_json(const hs_counters *c, FILE *f);
/* Human table, one "name value" line each, indented by 'indent' spaces. */
void hs_counters_print(const hs_counters *c, FILE *f, int indent);

#ifdef __cplusplus
}
#endif
#endif
