/* scenes/scene.h: the scene model (meshes, node graph, instancing, views).
 *
 * Only what acceleration structures need: triangle meshes, a node graph with
 * double-precision local transforms, and named views. No materials.
 *
 * Instancing: a mesh may be referenced by many nodes, and a node (a whole
 * subtree) may be the child of several parents, so the node graph is a DAG.
 * A cycle is an error (hs_scene_validate). The scene owns every array it
 * points to; hs_scene_free releases all of it.
 * Thread-safety: a scene may be read from many threads, built from one.
 * Complexity: validation and counting are O(meshes + nodes + edges + indices). */
#ifndef HS_SCENE_H
#define HS_SCENE_H

#include "base.h"
#include "xform.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HS_NONE UINT32_MAX

typedef struct hs_mesh {
    char *name; /* may be NULL */
    uint32_t nverts;
    uint32_t ntris;
    float *pos;    /* 3 * nverts floats, x y z */
    uint32_t *idx; /* 3 * ntris vertex indices, each < nverts */
} hs_mesh;

typedef struct hs_node {
    char *name;    /* may be NULL */
    double m[16];  /* local-to-parent transform, column-major (glTF) */
    uint32_t mesh; /* index into meshes, or HS_NONE */
    uint32_t nchildren;
    uint32_t cap;
    uint32_t *children; /* indices into nodes */
} hs_node;

/* A camera. fov_y in degrees; aspect 0 means "from the image size". */
typedef struct hs_view {
    char *name;
    double eye[3], target[3], up[3];
    double fov_y;
    double aspect;
} hs_view;

typedef struct hs_scene {
    hs_mesh *meshes;
    uint32_t nmeshes, cap_meshes;
    hs_node *nodes;
    uint32_t nnodes, cap_nodes;
    uint32_t *roots;
    uint32_t nroots, cap_roots;
    hs_view *views;
    uint32_t nviews, cap_views;
    /* Provenance for generated scenes (printed by `info`); 0/NULL if loaded. */
    char *family;
    uint64_t seed;
    uint64_t requested_n;
    uint64_t occluded_tris; /* triangles placed out of every default view */
} hs_scene;

hs_scene *hs_scene_new(void); /* NULL on OOM */
void hs_scene_free(hs_scene *s);

/* Adds a mesh and takes ownership of pos and idx (malloc'd, freed with the
 * scene even on failure). Returns the mesh index, or HS_NONE on OOM. */
uint32_t hs_scene_add_mesh(hs_scene *s, const char *name, uint32_t nverts, float *pos,
                           uint32_t ntris, uint32_t *idx);
/* Adds a node with local matrix m (NULL = identity) and mesh (HS_NONE for
 * none). Returns its index or HS_NONE on OOM. */
uint32_t hs_scene_add_node(hs_scene *s, const char *name, const double *m, uint32_t mesh);
hs_status hs_scene_add_child(hs_scene *s, uint32_t parent, uint32_t child);
hs_status hs_scene_add_root(hs_scene *s, uint32_t node);
/* Copies the view (its name too). */
hs_status hs_scene_add_view(hs_scene *s, const hs_view *v);
const hs_view *hs_scene_find_view(const hs_scene *s, const char *name);

/* Checks indices (mesh vertex indices, node mesh and child references),
 * finite vertex positions and matrices, and that the node graph reachable
 * from the roots has no cycle. Fills err with the first problem found. */
hs_status hs_scene_validate(const hs_scene *s, hs_err *err);

/* Transforms (hs_mat_*): xform.h. */

/* ==== statistics ====================================================== */

typedef struct hs_scene_stats {
    uint64_t triangles;      /* world-space triangles (instances expanded) */
    uint64_t mesh_triangles; /* triangles stored in meshes (once each) */
    uint64_t vertices;       /* vertices stored in meshes */
    uint32_t meshes, nodes, views;
    uint64_t instances;   /* mesh references reached from the roots */
    uint64_t node_visits; /* nodes reached, counted once per path */
    uint32_t depth;       /* longest root-to-node path, in nodes */
} hs_scene_stats;

/* Requires a validated scene (no cycles). */
void hs_scene_stats_get(const hs_scene *s, hs_scene_stats *out);

#ifdef __cplusplus
}
#endif
#endif
