/* builders/kdtree.h: SAH k-d trees over an input hierarchy, eager or lazy.
 *
 * Builders (docs/builders.md), all over the one SAH of sah.h:
 *   sort       exact SAH, one up-front event sort (Wald & Havran 2006),
 *              O(n log n)
 *   sort-clip  the same with perfect splits: triangles clipped to the voxel
 *   scan       sampled SAH counts per axis (Hunt, Mark & Stoll 2006)
 *   hier       from the input hierarchy (Hunt, Mark & Fussell 2007, sec. 5):
 *              split candidates from a refined cut of >= a hierarchy nodes
 *   hier-scan  the same cut, scanned instead of sorted (sec. 7)
 * A lazy tree (params.lazy) leaves every node unbuilt, holding its build
 * state, until hs_kd_expand is called on it (traversal does that when a ray
 * enters it). Expanding makes exactly the decision the eager builder makes,
 * so a fully expanded lazy tree equals the eager tree node for node.
 *
 * Node convention: inner node on axis k with plane s: child[0] is the voxel
 * part with coordinate <= s ("below"), child[1] the part >= s ("above").
 * A primitive lying in the plane is referenced where the builder put it.
 *
 * Ownership: the tree owns its nodes and references (one arena, freed by
 * hs_kd_free). It borrows the hierarchy: h must outlive the tree and stay
 * unchanged; primitive indices index h->tris. Node pointers stay valid while
 * the tree lives, also across lazy expansion.
 * Thread-safety: an eager tree is read-only. hs_kd_expand may be called from
 * several threads (it serialises on the tree's lock; readers see a node's
 * children only after they are complete).
 * Complexity: see each builder; every builder fills hs_counters. */
#ifndef HS_KDTREE_H
#define HS_KDTREE_H

#include "counters.h"
#include "sah.h"
#include "scenes/hier.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum hs_kd_method {
    HS_KD_SORT = 0,
    HS_KD_SORT_CLIP,
    HS_KD_SCAN,
    HS_KD_HIER,
    HS_KD_HIER_SCAN,
    HS_KD_NMETHODS
} hs_kd_method;

const char *hs_kd_method_name(hs_kd_method m);            /* "sort", "sort-clip", ... */
int hs_kd_method_parse(const char *s, hs_kd_method *out); /* 1 if known */

typedef enum hs_refine_order {
    HS_REFINE_FIFO = 0, /* breadth first, as in the paper */
    HS_REFINE_AREA = 1  /* best first by surface area (paper's footnote 1) */
} hs_refine_order;

typedef struct hs_kd_params {
    hs_kd_method method;
    hs_sah sah;            /* cost constants (default set) */
    unsigned max_depth;    /* 0: hs_depth_cap(n) = 8 + 1.3 log2 n; at most
                              HS_KD_MAX_DEPTH */
    unsigned a;            /* hier*: refine the cut to >= a nodes (50; >= 2) */
    hs_refine_order order; /* hier*: FIFO (default) or AREA */
    unsigned scan_samples; /* scan, hier-scan: samples per axis (32; 2..4096) */
    unsigned dig;          /* hier*: section-9 allowance: when no split beats
                              the leaf, refine on up to dig * (a + F_I) cut
                              nodes before giving up (4; 0 = off) */
    int lazy;              /* 1: build nodes only when hs_kd_expand asks */
} hs_kd_params;

/* Fills p with the defaults above for method m. */
void hs_kd_params_default(hs_kd_params *p, hs_kd_method m);

/* The largest depth cap a build accepts (traversal stacks and the
 * builders' stacks are sized from it). */
#define HS_KD_MAX_DEPTH 200u

enum { HS_KD_LEAF = 3, HS_KD_UNBUILT = 4 };

/* 1 if a node kind is an inner node's (its split axis 0, 1 or 2). */
static inline int hs_kd_is_inner(uint32_t kind) { return kind < 3; }

typedef struct hs_kd_node {
    uint32_t kind; /* 0, 1, 2: inner node's axis; HS_KD_LEAF; HS_KD_UNBUILT */
    union {
        float split;    /* inner: plane position */
        uint32_t count; /* leaf: number of primitive references */
    } u;
    union {
        struct hs_kd_node *child; /* inner: child[0] below, child[1] above */
        const uint32_t *refs;     /* leaf: count primitive indices */
        void *pending;            /* unbuilt: the build state (private) */
    } p;
} hs_kd_node;

typedef struct hs_kd_tree {
    hs_kd_node *root;
    hs_aabb bounds;      /* root voxel = hierarchy bounds */
    const hs_hier *hier; /* borrowed */
    hs_kd_params params; /* as resolved (max_depth filled in) */
    /* Built so far (a lazy tree grows these as it is expanded). */
    uint64_t nodes, leaves, refs, unbuilt, depth_max;
    double build_seconds;    /* eager build, or lazy set-up, wall clock */
    double expand_seconds;   /* lazy: wall clock spent deciding nodes in
                              hs_kd_expand (under the lock), summed */
    struct hs_kd_impl *impl; /* private */
} hs_kd_tree;

/* Builds a tree over all primitives of h. A lazy tree comes back with only
 * its root (unbuilt). params may be NULL (sort defaults). ctr may be NULL.
 * Returns HS_ERR_INPUT for bad parameters, HS_ERR_NOMEM on OOM. */
hs_status hs_kd_build(const hs_hier *h, const hs_kd_params *params, hs_counters *ctr,
                      hs_kd_tree **out, hs_err *err);
void hs_kd_free(hs_kd_tree *t);

/* Lazy trees: builds node n (which must belong to t) if it is unbuilt; its
 * children come back unbuilt. Returns the node's kind after expansion.
 * Thread-safe. ctr may be NULL; it receives the expansion's work. When the
 * node cannot be built (out of memory, a limit of the method) it stays
 * unbuilt and HS_KD_UNBUILT is returned; hs_kd_expand_node says why. */
uint32_t hs_kd_expand(hs_kd_tree *t, hs_kd_node *n, hs_counters *ctr);
/* The same with a status: HS_OK and *kind the node's kind after
 * expansion, or HS_ERR_NOMEM / HS_ERR_LIMIT / HS_ERR_INTERNAL (err filled,
 * *kind = HS_KD_UNBUILT, the node unbuilt: a later call may succeed when
 * memory is back, except after HS_ERR_INTERNAL, a bug, which stays). */
hs_status hs_kd_expand_node(hs_kd_tree *t, hs_kd_node *n, hs_counters *ctr, uint32_t *kind,
                            hs_err *err);
/* Expands every unbuilt node (turns a lazy tree into the eager one). On
 * failure returns the first failing node's status; the nodes built so far
 * stay built, the rest unbuilt. */
hs_status hs_kd_expand_all(hs_kd_tree *t, hs_counters *ctr, hs_err *err);

/* Reads a node's kind with acquire semantics (for lazy trees read while
 * other threads expand them). */
static inline uint32_t hs_kd_kind(const hs_kd_node *n) {
    return __atomic_load_n(&n->kind, __ATOMIC_ACQUIRE);
}

/* Distinct primitives referenced by built leaves (v of docs/definitions.md). O(nodes +
 * refs + n). Returns UINT64_MAX when the n-bit scratch cannot be had
 * (hs_kd_count_distinct says so with a status). */
uint64_t hs_kd_distinct_refs(const hs_kd_tree *t);
/* The same with a status (HS_ERR_NOMEM, *out untouched). */
hs_status hs_kd_count_distinct(const hs_kd_tree *t, uint64_t *out, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
