/* builders/bvh.h: the binary BVH as an hs_accel structure (builders/accel.h),
 * and what its builders share (private to builders/).
 *
 * A node is 40 bytes: its box, its kind (inner with the split axis 0..2,
 * leaf, unbuilt), and its children (an inner node's two children are one
 * pair in the arena; child 0 holds the lower centroids on the axis), its
 * leaf references (ids into hier->tris, ascending, in the arena) or its
 * lazy build state. Every primitive is referenced by exactly one leaf (no
 * duplication); a leaf holds at most HS_BVH_MAX_LEAF primitives unless the
 * depth cap forced it. Child boxes are the unions of their primitives'
 * bounds (or of the hierarchy nodes' boxes they were built from), so they
 * nest inside the parent's; the root's box is the hierarchy's bounds.
 *
 * Builders (registry entries in bvh_sweep.c and bvh_cut.c): `bvh-sweep`
 * (full-sweep SAH over centroids sorted once per axis), `bvh-binned`
 * (binned SAH over centroid bounds) and `bvh-hier` (from the input
 * hierarchy); the last two also lazily. The SAH is sah.h's, with a child's
 * area the area of its own box: C_I + K_I (A_L N_L + A_R N_R) / A.
 *
 * Traversal: stack-based, the near child first by the sign of the ray
 * direction on the node's split axis, with a conservative slab test (the
 * far distance rounded up by 1 + 2 gamma_3, Ize 2013 "Robust BVH ray
 * traversal"; a zero or -0 direction component gives +-inf slab distances,
 * and a ray lying in a face plane of a flat box is inside it), and the
 * watertight triangle test hs_ray_tri with the tie rule of ray.h.
 *
 * Ownership: the tree owns its arena (nodes and references) and the lazy
 * states; it borrows the hierarchy, which must outlive it. Node pointers
 * stay valid across lazy expansion (arena chunks never move).
 * Thread-safety: tracing may run on any number of threads; a lazy node is
 * expanded under the tree's lock and published with a release store of its
 * kind (readers load it with acquire). Walking and validating must not
 * overlap expansion.
 * Complexity: a trace visits O(depth) nodes per hit candidate; the builders
 * say theirs. The slab test and the binned builders use SSE2 (x86-64's
 * baseline). */
#ifndef HS_BVH_H
#define HS_BVH_H

#include <pthread.h>

#include "accel.h"
#include "arena.h"

enum { HS_BVH_LEAF = 3, HS_BVH_UNBUILT = 4 }; /* kinds 0..2: inner, split axis */

#define HS_BVH_MAX_LEAF 8     /* primitives per leaf the SAH may choose */
#define HS_BVH_DEPTH_CAP 64u  /* default max_depth */
#define HS_BVH_DEPTH_MAX 200u /* largest max_depth accepted */
#define HS_BVH_STACK 256      /* traversal stack (> HS_BVH_DEPTH_MAX) */

typedef struct hs_bvh_node {
    hs_aabb box;    /* first: the slab test loads it as two unaligned SSE words */
    uint32_t kind;  /* atomic: 0..2 inner (axis), HS_BVH_LEAF, HS_BVH_UNBUILT */
    uint32_t count; /* leaf: references; unbuilt: depth; inner: 0, or (bvh-temporal)
                       the float bits of its area when made */
    union {
        struct hs_bvh_node *child; /* inner: child[0], child[1] */
        uint32_t *refs;            /* leaf */
        void *state;               /* unbuilt: the builder's state */
    } p;
} hs_bvh_node;

/* The builder behind a lazy tree: expands one unbuilt node (lock held).
 * On failure the node stays unbuilt with its state. */
typedef struct hs_bvh_lazy_ops {
    hs_status (*expand)(void *ctx, hs_bvh_node *n, hs_counters *c, hs_err *err);
    void (*free_state)(void *ctx, void *state);
    void (*fini)(void *ctx);
} hs_bvh_lazy_ops;

typedef struct hs_bvh {
    const hs_hier *h;
    hs_bvh_node root;
    hs_arena *arena;
    uint64_t nodes, leaves, refs, unbuilt, depth_max;
    double build_seconds, expand_seconds;
    unsigned max_depth;
    pthread_mutex_t lock;
    const hs_bvh_lazy_ops *lazy; /* NULL: eager */
    void *ctx;                   /* lazy builder context */
} hs_bvh;

static inline uint32_t hs_bvh_kind(const hs_bvh_node *n) {
    return __atomic_load_n(&n->kind, __ATOMIC_ACQUIRE);
}

/* A tree with an unset root (box = h->bounds); NULL on OOM. */
hs_bvh *hs__bvh_new(const hs_hier *h, unsigned max_depth);
void hs__bvh_free(hs_bvh *t);
/* Two child nodes from the arena; NULL on OOM. */
hs_bvh_node *hs__bvh_pair(hs_bvh *t);
/* Node n becomes a leaf of refs[0..m) (copied, sorted ascending) at depth;
 * counts nodes, leaves, leaf_refs, depth_max. HS_ERR_NOMEM. */
hs_status hs__bvh_leaf(hs_bvh *t, hs_bvh_node *n, uint32_t *refs, uint32_t m, unsigned depth,
                       hs_counters *c, hs_err *err);
/* Node n becomes inner on axis with children ch (boxes set by the caller);
 * counts nodes, depth_max. Published with a release store. */
void hs__bvh_inner(hs_bvh *t, hs_bvh_node *n, int axis, hs_bvh_node *ch, unsigned depth,
                   hs_counters *c);
/* Node n becomes unbuilt with state at depth. */
void hs__bvh_unbuilt(hs_bvh *t, hs_bvh_node *n, void *state, unsigned depth);

/* Wraps t (owned) as an hs_accel built by b with params p. */
hs_status hs__bvh_accel(hs_bvh *t, const hs_accel_builder *b, const hs_accel_params *p,
                        hs_accel **out, hs_err *err);
/* 1 if a was made by hs__bvh_accel (its impl is an hs_bvh), else 0: other
 * "bvh" structures (bvh-instanced's two levels) are not. */
int hs__bvh_is(const hs_accel *a);

/* The options every BVH builder reads. */
#define HS__BVH_OPTS_COMMON (HS_AOPT_SAH | HS_AOPT_MAX_DEPTH)

/* Resolves p->max_depth (0: HS_BVH_DEPTH_CAP); HS_ERR_INPUT past
 * HS_BVH_DEPTH_MAX or for primitives beyond 2^30. */
hs_status hs__bvh_check_params(const hs_accel_builder *b, const hs_hier *h, hs_accel_params *p,
                               hs_err *err);

#endif
