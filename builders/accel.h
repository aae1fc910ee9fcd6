/* builders/accel.h: hs_accel, the one interface of every acceleration
 * structure (k-d trees today, BVHs later), and the registry of builders by
 * name.
 *
 * Everything above builders/ (metrics, dumps, images, checks, the CLI)
 * sees a structure only through this header: build it by registered name
 * from an input hierarchy and a parameter block, trace rays through it
 * (closest hit, any hit), expand a lazy one, walk its nodes, read its
 * figures, validate it, free it. A structure implements hs_accel_ops; a
 * builder is one hs_accel_builder entry (name, structure, the options it
 * reads, defaults, a one-line help, a build function) listed once in the
 * registry (builders/accel_registry.h), in the spirit of pbrt-v4, which creates its
 * aggregates by name from a parameter dictionary. docs/builders.md shows
 * how to add one.
 *
 * Nodes are walked by value: hs_accel_root gives the root as an
 * hs_accel_node (a private handle, the node's region and depth) and
 * hs_accel_node_get tells its kind, its children (each again a handle with
 * its region: the k-d child voxel, or the BVH child box) and a leaf's
 * primitive ids. A k-d inner node's axis and plane come from
 * hs_accel_kd_split. Regions nest: every child's region lies inside its
 * parent's.
 *
 * Ownership: hs_accel_build returns an object owned by the caller, freed
 * with hs_accel_free; it borrows the hierarchy h, which must outlive it and
 * stay unchanged (primitive ids index h->tris). Node handles stay valid
 * while the structure lives, also across lazy expansion. Registry entries
 * are static.
 * Thread-safety: an eager structure is read-only; tracing (which expands a
 * lazy structure) may run on any number of threads at once, each with its
 * own hs_counters. Walking, validating and metrics must not run while
 * another thread expands the structure unless the structure says so.
 * Complexity: that of the builder and the traversal; a walk step is O(1). */
#ifndef HS_ACCEL_H
#define HS_ACCEL_H

#include <stddef.h>

#include "counters.h"
#include "ray.h"
#include "sah.h"
#include "scenes/hier.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ==== parameters ======================================================= */

/* Cut refinement order of the from-hierarchy builders. */
enum {
    HS_ACCEL_ORDER_FIFO = 0, /* breadth first, as in the paper */
    HS_ACCEL_ORDER_AREA = 1  /* best first by surface area (paper's footnote 1) */
};

/* The options a builder may read (hs_accel_builder.options). */
enum {
    HS_AOPT_SAH = 1u << 0,       /* sah: cost constants */
    HS_AOPT_MAX_DEPTH = 1u << 1, /* max_depth */
    HS_AOPT_A = 1u << 2,         /* a: cut size */
    HS_AOPT_ORDER = 1u << 3,     /* order: cut refinement order */
    HS_AOPT_SAMPLES = 1u << 4,   /* samples: scan samples per axis */
    HS_AOPT_DIG = 1u << 5,       /* dig: section-9 allowance */
    HS_AOPT_LAZY = 1u << 6,      /* lazy: build on demand */
    HS_AOPT_PREV = 1u << 7       /* prev: built from the previous frame's
                                    structure (refit, temporal) */
};

/* One parameter block for every builder; a builder reads the fields its
 * options name and ignores the others. Defaults come from its entry. */
typedef struct hs_accel_params {
    hs_sah sah;         /* cost constants (sah.h) */
    unsigned max_depth; /* 0: the builder's cap (k-d: hs_depth_cap(n)) */
    unsigned a;         /* from-hierarchy: refine the cut to >= a nodes */
    int order;          /* HS_ACCEL_ORDER_* */
    unsigned samples;   /* scan: samples per axis */
    unsigned dig;       /* from-hierarchy: section-9 allowance factor */
    int lazy;           /* 1: build nodes only when traversal asks */
    /* from-hierarchy: NULL, or a record of the cut and of every element
     * read, node by node (build_record.h), for `check cut`. Borrowed; a
     * lazy structure keeps calling it while it expands. */
    const struct hs_build_record *record;
    /* HS_AOPT_PREV builders: the previous frame's structure, over a
     * hierarchy with the same triangles in the same order (its positions
     * may differ: scenes/gen.h hs_gen_frame). Borrowed for the build only;
     * NULL builds from scratch. */
    const struct hs_accel *prev;
} hs_accel_params;

/* ==== nodes ============================================================ */

#define HS_ACCEL_MAX_CHILDREN 8 /* largest fanout any structure may have */

typedef enum hs_accel_kind {
    HS_ACCEL_INNER = 0,
    HS_ACCEL_LEAF = 1,
    HS_ACCEL_UNBUILT = 2 /* lazy: not built yet (no children, no prims) */
} hs_accel_kind;

/* A node as the walk sees it. */
typedef struct hs_accel_node {
    const void *ref; /* structure-private handle */
    hs_aabb bounds;  /* its region: k-d voxel, BVH box */
    uint32_t depth;  /* root = 0 */
} hs_accel_node;

typedef struct hs_accel_node_info {
    hs_accel_kind kind;
    uint32_t nchildren;                         /* inner: 2 (k-d) .. MAX */
    hs_accel_node child[HS_ACCEL_MAX_CHILDREN]; /* inner; k-d: 0 below, 1 above */
    uint32_t nprims;                            /* leaf: primitive references */
    const uint32_t *prims;                      /* leaf: nprims ids into h->tris */
} hs_accel_node_info;

/* ==== the object ======================================================= */

typedef struct hs_accel hs_accel;
typedef struct hs_accel_builder hs_accel_builder;

/* Figures of the part built so far (a lazy structure grows them). */
typedef struct hs_accel_stats {
    uint64_t nodes, leaves, refs, unbuilt, depth_max;
    double build_seconds;  /* eager build, or lazy set-up, wall clock */
    double expand_seconds; /* lazy: wall clock spent expanding nodes */
} hs_accel_stats;

/* What a structure implements. Every function gets the hs_accel it
 * belongs to; optional entries may be NULL where said. */
typedef struct hs_accel_ops {
    const char *structure; /* "kd" | "bvh" */
    /* Closest hit (cost may be NULL). Returns 1 on a hit; hit always set. */
    int (*intersect)(hs_accel *a, const hs_ray *ray, hs_hit *hit, hs_counters *c,
                     hs_ray_cost *cost);
    /* Any hit in [tmin, tmax]: 1 if the ray hits something. */
    int (*occluded)(hs_accel *a, const hs_ray *ray, hs_counters *c, hs_ray_cost *cost);
    hs_accel_node (*root)(const hs_accel *a);
    hs_status (*node)(const hs_accel *a, const hs_accel_node *n, hs_accel_node_info *out,
                      hs_err *err);
    /* k-d inner node: axis and plane; NULL for other structures. */
    int (*kd_split)(const hs_accel *a, const hs_accel_node *n, int *axis, float *pos);
    /* Lazy: builds n if unbuilt; returns its kind afterwards (UNBUILT when
     * it could not be built, e.g. out of memory). */
    hs_accel_kind (*expand)(hs_accel *a, const hs_accel_node *n, hs_counters *c);
    hs_status (*expand_all)(hs_accel *a, hs_counters *c, hs_err *err);
    void (*stats)(const hs_accel *a, hs_accel_stats *s);
    uint64_t (*distinct_refs)(const hs_accel *a);
    /* Structure-specific validation beyond hs_accel_validate's; may be NULL. */
    hs_status (*validate)(const hs_accel *a, hs_err *err);
    void (*destroy)(hs_accel *a); /* frees impl (when owned) */
} hs_accel_ops;

struct hs_accel {
    const hs_accel_ops *ops;
    const hs_accel_builder *builder; /* the registry entry that built it */
    const hs_hier *hier;             /* borrowed */
    hs_aabb bounds;                  /* root region (= hierarchy bounds) */
    hs_accel_params params;          /* as resolved (max_depth filled in) */
    void *impl;                      /* the structure's own object */
    int owns_impl;                   /* hs_accel_free frees impl */
};

/* Flags of a builder (hs_accel_builder.flags). */
enum {
    HS_ACCEL_CLIPPED = 1u << 0 /* k-d: leaves reference by the triangle clipped
                                  to the voxel (perfect splits), not by bounds */
};

/* A registered builder. */
struct hs_accel_builder {
    const char *name;      /* what --kd (or --bvh) takes: "hier-scan" */
    const char *structure; /* "kd" | "bvh" */
    const char *help;      /* one line */
    unsigned options;      /* HS_AOPT_* it reads */
    unsigned flags;        /* HS_ACCEL_* */
    void (*defaults)(const hs_accel_builder *b, hs_accel_params *p);
    /* Builds over all primitives of h; c may be NULL. HS_ERR_INPUT for bad
     * parameters, HS_ERR_NOMEM on OOM. */
    hs_status (*build)(const hs_accel_builder *b, const hs_hier *h, const hs_accel_params *p,
                       hs_counters *c, hs_accel **out, hs_err *err);
    const void *impl; /* builder-private (k-d: its split method) */
};

/* ==== registry ========================================================= */

size_t hs_accel_builder_count(void);
/* i-th entry in registration order; NULL past the end. */
const hs_accel_builder *hs_accel_builder_at(size_t i);
/* The entry named name of structure st ("kd", "bvh"; NULL: any); NULL if
 * none. */
const hs_accel_builder *hs_accel_builder_find(const char *st, const char *name);
/* Writes the names of structure st's builders separated by sep into buf
 * (truncated to cap); returns buf. */
char *hs_accel_builder_names(const char *st, const char *sep, char *buf, size_t cap);
/* p = b's defaults. */
void hs_accel_params_default(const hs_accel_builder *b, hs_accel_params *p);
/* 1 if b builds a scene on its own, 0 if it is made to build from a
 * previous frame's structure (HS_AOPT_PREV: hiersah anim measures it; with
 * no previous frame it repeats a scratch build under its own name). Lists
 * of "every builder" (bench, pareto and sweep groups, robust) take the
 * standalone ones; they are registered before the others. */
static inline int hs_accel_builder_standalone(const hs_accel_builder *b) {
    return b && !(b->options & HS_AOPT_PREV);
}

/* ==== using a structure ================================================ */

/* b->build. A lazy structure comes back with only its root (unbuilt). p may
 * be NULL (b's defaults). */
hs_status hs_accel_build(const hs_accel_builder *b, const hs_hier *h, const hs_accel_params *p,
                         hs_counters *c, hs_accel **out, hs_err *err);
void hs_accel_free(hs_accel *a); /* NULL is fine */

const char *hs_accel_name(const hs_accel *a);      /* builder name */
const char *hs_accel_structure(const hs_accel *a); /* "kd" | "bvh" */
int hs_accel_clipped(const hs_accel *a);           /* builder has HS_ACCEL_CLIPPED */

static inline int hs_accel_intersect(hs_accel *a, const hs_ray *r, hs_hit *hit, hs_counters *c) {
    return a->ops->intersect(a, r, hit, c, NULL);
}
static inline int hs_accel_intersect_cost(hs_accel *a, const hs_ray *r, hs_hit *hit, hs_counters *c,
                                          hs_ray_cost *cost) {
    return a->ops->intersect(a, r, hit, c, cost);
}
static inline int hs_accel_occluded(hs_accel *a, const hs_ray *r, hs_counters *c) {
    return a->ops->occluded(a, r, c, NULL);
}

hs_accel_node hs_accel_root(const hs_accel *a);
/* HS_ERR_INTERNAL for a node the structure cannot read (unknown kind). */
hs_status hs_accel_node_get(const hs_accel *a, const hs_accel_node *n, hs_accel_node_info *out,
                            hs_err *err);
/* 1 and *axis, *pos if n is a k-d inner node; 0 otherwise. */
int hs_accel_kd_split(const hs_accel *a, const hs_accel_node *n, int *axis, float *pos);

hs_accel_kind hs_accel_expand(hs_accel *a, const hs_accel_node *n, hs_counters *c);
/* Expands every unbuilt node: a lazy structure becomes the eager one. */
hs_status hs_accel_expand_all(hs_accel *a, hs_counters *c, hs_err *err);

void hs_accel_stats_get(const hs_accel *a, hs_accel_stats *s);
/* v: distinct primitives referenced by built leaves. O(nodes + refs + n). */
uint64_t hs_accel_distinct_refs(const hs_accel *a);

/* Structure-neutral validation of the built part, then the structure's own
 * (k-d: soundness and completeness of every leaf, builders/kd_validate.h):
 * node kinds readable; every child region inside its parent's; leaf ids
 * valid and none twice in one leaf; stats match the walk; when nothing is
 * unbuilt, every primitive with non-empty bounds referenced by some leaf.
 * HS_ERR_INTERNAL names the node by path ("root.01": child digits) on the
 * first failure; HS_ERR_NOMEM. O(nodes + refs + n). */
hs_status hs_accel_validate(const hs_accel *a, hs_err *err);

/* ==== k-d trees built without the registry ============================= */

struct hs_kd_tree;
/* Makes *out a borrowed view of a tree from hs_kd_build (kdtree.h): no
 * allocation, hs_accel_free must not be called on it; t must outlive it.
 * For the k-d tree's own tests and bench programs, which build trees by
 * hand or with a reference builder (tests/kd_as_accel.h); everything
 * above builders/ builds through hs_accel_build. */
void hs_accel_borrow_kd(struct hs_kd_tree *t, hs_accel *out);

#ifdef __cplusplus
}
#endif
#endif
