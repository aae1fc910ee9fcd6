/* scenes/hier.h: the input hierarchy hs_hier (README "Definitions").
 *
 * A tree whose leaves are world-space primitives and whose inner nodes carry
 * an AABB and the number of primitives below. Built from a scene with one
 * node per reached scene-graph node and one per mesh instance; optionally a
 * large mesh's triangles are grouped in index order (no sorting) into nodes
 * of at most K triangles ("--mesh-group K").
 *
 * Layout (what builders rely on):
 *  - node 0 is the root; the children of node i are the consecutive nodes
 *    [child_first, child_first + nchildren);
 *  - triangles are stored in depth-first order, so the primitives of node i's
 *    whole subtree are tris[prim_first .. prim_first + nprims), and its direct
 *    primitive children are the first ndirect of them;
 *  - fanout(i) = nchildren + ndirect; F_I = the largest fanout;
 *  - nodes with no primitive below them are pruned (counted in stats).
 * A cut element is an hs_href: a node index, or a primitive index tagged with
 * HS_HREF_PRIM (see the helpers below).
 *
 * Instance table (optional: hs_hier_from_scene always fills it; every
 * other producer of an hs_hier leaves it NULL / 0): one hs_hinst per MESH node, in primitive order, with the world matrix
 * that made its world triangles (the same doubles: tris[prim_first + k] is
 * the float rounding of hs_mat_apply(m, local triangle k) vertex by vertex,
 * which hs_hier_validate checks bit for bit), and the distinct meshes'
 * mesh-local triangles (float, as the scene stores them) with per-mesh
 * offsets and local bounds. With --mesh-group the GROUP nodes sit under
 * the MESH node; the instance is still the MESH node (its triangles are the
 * mesh's in index order). Builders that build once per distinct mesh
 * (bvh-instanced) read it.
 *
 * Ownership: the hierarchy owns its arrays; it borrows nothing from the
 * scene after hs_hier_from_scene returns. Thread-safety: read-only after
 * construction. Complexity: O(world triangles + scene nodes reached) time;
 * memory: the output (36 bytes per triangle, 56 per node), allocated once
 * at its exact size, plus 12 bytes per scene node (not per instance) while
 * counting and a world matrix per depth while transforming; the instance
 * table adds 136 bytes per instance and 36 per distinct mesh-local
 * triangle plus 40 per distinct mesh (hs_hier_size_get does not count
 * it). */
#ifndef HS_HIER_H
#define HS_HIER_H

#include "base.h"
#include "scene.h"

#ifdef __cplusplus
extern "C" {
#endif

enum hs_hnode_kind {
    HS_HNODE_SCENE = 0, /* a scene-graph node */
    HS_HNODE_MESH = 1,  /* a mesh instance */
    HS_HNODE_GROUP = 2  /* a group of a mesh's triangles (--mesh-group) */
};

typedef struct hs_hnode {
    hs_aabb box;          /* world-space bounds of the subtree */
    uint32_t prim_first;  /* first primitive of the subtree in tris[] */
    uint32_t nprims;      /* primitives in the subtree */
    uint32_t ndirect;     /* direct primitive children (first of the range) */
    uint32_t child_first; /* first child node; children are consecutive */
    uint32_t nchildren;   /* child nodes */
    uint32_t parent;      /* HS_NONE for the root */
    uint32_t src;         /* scene node (SCENE), mesh (MESH/GROUP) index */
    uint16_t depth;       /* root = 0; saturates at 65535 */
    uint8_t kind;         /* enum hs_hnode_kind */
    uint8_t pad;
} hs_hnode;

/* Cut element: node index, or primitive index | HS_HREF_PRIM. */
typedef uint32_t hs_href;
#define HS_HREF_PRIM 0x80000000u
static inline int hs_href_is_prim(hs_href r) { return (r & HS_HREF_PRIM) != 0; }
static inline uint32_t hs_href_index(hs_href r) { return r & ~HS_HREF_PRIM; }
static inline hs_href hs_href_prim(uint32_t p) { return p | HS_HREF_PRIM; }

/* A mesh instance (one per MESH node). */
typedef struct hs_hinst {
    double m[16];  /* world matrix, column-major (xform.h), as applied to make
                      the world triangles */
    uint32_t mesh; /* distinct mesh: index into mesh_first / mesh_box */
    uint32_t node; /* its MESH node; its triangles are the node's range */
} hs_hinst;

/* Largest number of world-space triangles a hierarchy may hold. */
#define HS_HIER_MAX_PRIMS 0x7fffffffu

typedef struct hs_hier {
    hs_tri *tris; /* ntris world-space triangles, depth-first order */
    uint32_t ntris;
    hs_hnode *nodes;
    uint32_t nnodes;
    uint32_t fanout_max;   /* F_I */
    uint32_t depth_max;    /* deepest node (root = 0) */
    uint32_t degenerate;   /* zero-area triangles (kept) */
    uint32_t pruned_empty; /* empty scene nodes left out */
    hs_aabb bounds;
    /* Instance table (see the top of this file); all NULL / 0 when absent. */
    hs_hinst *inst; /* ninst instances, by ascending prim_first */
    uint32_t ninst;
    uint32_t nmeshes;     /* distinct meshes with triangles */
    uint32_t *mesh_first; /* nmeshes + 1 offsets into ltris */
    uint32_t *mesh_src;   /* each distinct mesh's scene mesh index */
    hs_aabb *mesh_box;    /* each distinct mesh's local bounds */
    hs_tri *ltris;        /* mesh_first[nmeshes] mesh-local triangles */
} hs_hier;

typedef struct hs_hier_opts {
    uint32_t mesh_group; /* 0: off; else group mesh triangles by K, K >= 2 */
} hs_hier_opts;

/* Builds the hierarchy of everything reachable from the scene's roots.
 * The scene must pass hs_scene_validate. Returns HS_ERR_INPUT for a scene
 * whose world-space coordinates overflow float, HS_ERR_LIMIT above
 * HS_HIER_MAX_PRIMS triangles, node instances or hierarchy nodes. opts may
 * be NULL (defaults). */
hs_status hs_hier_from_scene(const hs_scene *s, const hs_hier_opts *opts, hs_hier **out,
                             hs_err *err);
void hs_hier_free(hs_hier *h);

/* What hs_hier_from_scene would allocate for s, without building it:
 * world-space triangles, hierarchy nodes and their bytes (36 per triangle,
 * 56 per node), each count saturating at UINT32_MAX. Same requirements as
 * hs_hier_from_scene; O(scene nodes reached), 12 bytes per scene node.
 * Errors: HS_ERR_INPUT (mesh_group 1), HS_ERR_NOMEM. */
typedef struct hs_hier_size {
    uint64_t tris, nodes, bytes;
} hs_hier_size;
hs_status hs_hier_size_get(const hs_scene *s, const hs_hier_opts *opts, hs_hier_size *out,
                           hs_err *err);

static inline uint32_t hs_hier_fanout(const hs_hier *h, uint32_t node) {
    return h->nodes[node].nchildren + h->nodes[node].ndirect;
}

/* Per-depth fanout summary and a fanout histogram in powers of two:
 * bucket k counts inner nodes with fanout in [2^k, 2^(k+1)), bucket 0 also
 * holds fanout 1. */
#define HS_HIER_HIST 32
typedef struct hs_hier_stats {
    uint32_t nodes, inner_with_prims, depth, fanout_max;
    double fanout_mean;
    uint64_t fanout_hist[HS_HIER_HIST];
    uint32_t levels;       /* number of depth levels recorded below */
    uint32_t *level_nodes; /* nodes at each depth (levels entries) */
    uint32_t *level_fanout_max;
    double *level_fanout_mean;
} hs_hier_stats;

hs_status hs_hier_stats_get(const hs_hier *h, hs_hier_stats *out, hs_err *err);
void hs_hier_stats_free(hs_hier_stats *st);

/* Checks every layout invariant above (ranges, consecutive children, boxes
 * containing their triangles and children, counts) and, when present, the
 * instance table (one instance per MESH node in primitive order, mesh
 * indices and offsets in range, instance and mesh triangle counts equal,
 * local bounds, and every world triangle equal bit for bit to its local
 * triangle transformed by the instance's matrix). O(n). */
hs_status hs_hier_validate(const hs_hier *h, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
