/* builders/kd_build.h: the contract between the k-d driver (kdtree.c) and
 * the split methods (kd_sort.c: sort, sort-clip; kd_hier.c: hier,
 * hier-scan; kd_scan.c: scan). Private to builders/ and tests.
 *
 * A method works one node at a time. The driver owns the output nodes and
 * the order of work; the method owns the per-node build state (an event
 * list, a primitive list, a cut). decide() looks at one node's state and
 * voxel and either makes a leaf (filling refs from hs__kd_refs) or picks a
 * plane and produces the two children's states. The eager driver applies it
 * depth first; the lazy driver stores the state in an unbuilt node and
 * applies it when traversal asks. decide() must therefore depend only on
 * (state, voxel, depth) and the method's read-only context, never on the
 * order in which nodes are decided: that is what makes lazy == eager.
 *
 * Counting: the driver counts nodes, leaves, leaf_refs, depth_max and
 * expansions; a method counts candidates, sorted, sort_work, sift,
 * refinements, clips, prims_touched and the cut figures. */
#ifndef HS_KD_BUILD_H
#define HS_KD_BUILD_H

#include "kdtree.h"

typedef struct hs_kd_decision {
    int leaf;       /* 1: leaf with refs/nrefs; 0: split */
    uint32_t *refs; /* leaf: from hs__kd_refs (may be NULL when nrefs = 0) */
    uint32_t nrefs;
    int axis;            /* split */
    float pos;           /* split plane; strictly inside the voxel on axis */
    void *below, *above; /* split: the children's states */
} hs_kd_decision;

typedef struct hs_kd_ops {
    /* Creates the method's context and the root's state (voxel t->bounds). */
    hs_status (*init)(hs_kd_tree *t, hs_counters *c, void **ctx, void **root, hs_err *err);
    /* Decides one node and consumes st (frees it or hands it to a child).
     * On failure st is NOT consumed and no child state exists: the eager
     * driver frees st, a lazy node keeps it and stays unbuilt.
     * depth: root = 0; at depth >= t->params.max_depth it must make a leaf. */
    hs_status (*decide)(void *ctx, void *st, hs_aabb vox, unsigned depth, hs_counters *c,
                        hs_kd_decision *out, hs_err *err);
    /* Frees a state that will never be decided (unbuilt nodes at free). */
    void (*free_state)(void *ctx, void *st);
    void (*fini)(void *ctx);
} hs_kd_ops;

/* Leaf storage of n references in the tree's arena; NULL on OOM. Call only
 * from decide(). */
uint32_t *hs__kd_refs(hs_kd_tree *t, uint32_t n);

/* A build's private options: switches for tests and before/after
 * measurements, fixed for the build (a method reads them at init, so a
 * lazy tree decides every node with the same ones). One struct per build:
 * builds with different options may run at the same time.
 *  thin          1: the thin-slab and slab rules of sah_eval.h (default)
 *  faces         1: the face candidates of sah_eval.h (default)
 *  net           hier*: 1: the safety net of kd_hier.c (default)
 *  flat_off      1: the flat rule of sah_eval.h is off (0, the zero
 *                value, is the default: on)
 *  audit         hier*: NULL, or the locality audit of kd_hier.h (the
 *                caller owns it; it must outlive the tree)
 *  record        hier*: NULL, or the build record of build_record.h
 *                (hs_accel_params.record; the caller owns it)
 *  state_budget  test: the number of per-node build states the method may
 *                allocate (hs_pool budget); later ones fail as out of
 *                memory would. 0: no limit (default). */
struct hs_kd_hier_audit;
struct hs_build_record;
typedef struct hs_kd_opts {
    int thin, faces, net, flat_off;
    struct hs_kd_hier_audit *audit;
    const struct hs_build_record *record;
    uint64_t state_budget;
} hs_kd_opts;

void hs__kd_opts_default(hs_kd_opts *o);

/* The options of t's build (valid while t lives). */
const hs_kd_opts *hs__kd_opts(const hs_kd_tree *t);

/* hs_kd_build with options (NULL: the defaults) and an explicit split
 * method (NULL: the one params->method names). Tests drive the real
 * driver, eager and lazy, with options or with a reference method of their
 * own (tests/refbuild.h). */
hs_status hs__kd_build_opts(const hs_hier *h, const hs_kd_params *params, const hs_kd_opts *opts,
                            const hs_kd_ops *method, hs_counters *c, hs_kd_tree **out, hs_err *err);

/* The methods, by hs_kd_method (kdtree.c holds the one table of names and
 * ops). */
extern const hs_kd_ops hs__kd_sort_ops, hs__kd_sort_clip_ops, hs__kd_scan_ops, hs__kd_hier_ops,
    hs__kd_hier_scan_ops;

#endif
