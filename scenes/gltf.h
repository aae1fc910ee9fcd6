/* scenes/gltf.h: glTF 2.0 import and export (.gltf and .glb), through
 * tinygltf (Debian libtinygltf-dev): gltf_json.cpp (JSON checks),
 * gltf_load.cpp (the tinygltf adapter, decoding), gltf_save.cpp (export),
 * gltf_check.c (byte ranges, uris, files) and xform.c (transform maths).
 *
 * Import keeps only what acceleration structures need: node transforms
 * (matrix or TRS), meshes' TRIANGLES primitives (uint8/16/32 indices or
 * non-indexed; strided, offset, normalized and sparse accessors; integer
 * positions with KHR_mesh_quantization), instancing, and cameras
 * (perspective ones become views). Other primitive modes (points, lines,
 * strips, fans) are skipped and counted. glTF node i becomes hs_node i and
 * glTF mesh i becomes hs_mesh i (its TRIANGLES primitives merged). A node
 * listed as the child of several parents is instancing (a DAG); a cycle is
 * an error. A root node that holds only a camera becomes a view, not a
 * scene root. Scene: the default one, else scene 0, else the parentless
 * nodes (with a warning); a scene without nodes is an error. Skins, morph
 * targets and animations are ignored: a mesh is placed by its node.
 *
 * Validation: tinygltf accepts many malformed files silently, so the JSON
 * is checked first (asset.version 2.x, the type and reference of every core
 * glTF property anywhere in the file, required extensions, the byte ranges
 * of buffers, bufferViews and accessors, .glb chunk lengths), then the data
 * that is used: index ranges and types, finite positions and transforms,
 * affine matrices, cameras, the node graph. Problems in data hiersah does
 * not use (normals, texture coordinates, materials) are not errors; missing
 * images are warnings (images are never opened). The first problem found
 * is reported; nothing partial is returned.
 *
 * Safety (hs_gltf_opts): byte offsets and lengths are checked without
 * overflow; buffer uris resolve inside the scene file's folder only, unless
 * allowed; images are never opened; declared sizes and the instanced
 * triangle count are checked against a memory budget before allocating.
 * Views whose eye or target overflow float are errors naming the camera.
 *
 * Export writes the node hierarchy, meshes (float32 POSITION with min/max,
 * uint32 indices, one buffer: the .glb BIN chunk or a data URI) and views as
 * perspective cameras on extra root nodes (-Z towards the target, +Y up as
 * close to the view's up as orthogonality allows). A node shared by several
 * parents is written once per parent path (glTF nodes have one parent), so
 * the same hs_hier results. Transforms are written as matrices where glTF
 * and the Khronos validator accept them, else as TRS; a sheared matrix
 * becomes two nodes (T*R*S, then a rotation), which adds one hierarchy node
 * per path on reload. Meshes without triangles are not written. Output is
 * opened with scenes/outfile.h: a regular file is replaced by rename (no
 * partial file, ever), a character device, FIFO or "-" is written through.
 *
 * Ownership: the loaded scene is the caller's (hs_scene_free). s and path
 * are borrowed for the call. Thread-safety: reentrant. C++ exceptions never
 * cross this interface. Complexity: load O(file size + nodes + indices);
 * save O(geometry + written nodes), the geometry streamed, not copied. */
#ifndef HS_GLTF_H
#define HS_GLTF_H

#include "scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Largest number of glTF nodes hs_gltf_save writes (the DAG expanded once
 * per path, plus views); beyond it HS_ERR_LIMIT. */
#define HS_GLTF_MAX_SAVE_NODES (1u << 26)

typedef struct hs_gltf_report {
    uint32_t skipped_primitives; /* not loaded: a mode other than TRIANGLES,
                                    or TRIANGLES without POSITION */
    uint32_t skipped_cameras;    /* orthographic camera nodes reached */
    uint32_t warnings;           /* tinygltf and loader warnings (e.g. a
                                    missing image, no scene) */
    char first_warning[256];
} hs_gltf_report;

/* Limits and permissions of a load: what a scene file may make hiersah
 * read and allocate (docs/formats.md "What a scene file may do"). */
typedef struct hs_gltf_opts {
    /* 0 (default): a buffer uri must name a regular file inside the scene
     * file's folder (relative, no ".." above it, no symbolic link leading
     * out). 1: any regular file (CLI --allow-uri-outside). */
    int allow_uri_outside;
    /* Memory budget in bytes (CLI --max-memory): the scene file, its
     * buffers, the decoded meshes (12 bytes per vertex and per triangle)
     * and the hierarchy built from it (hs_hier_size_get) must fit, else
     * HS_ERR_LIMIT before anything large is allocated. */
    uint64_t max_bytes;
    /* Mesh instances, counted once per path through the node graph
     * (CLI --max-instances). */
    uint64_t max_instances;
    /* World-space triangles (instances expanded), at most
     * HS_HIER_MAX_PRIMS. */
    uint64_t max_triangles;
} hs_gltf_opts;

#define HS_GLTF_DEFAULT_MAX_BYTES (4ull << 30)
#define HS_GLTF_DEFAULT_MAX_INSTANCES (1ull << 26)

/* Fills o with the defaults: uris inside the folder, a 4 GiB budget, 2^26
 * instances, HS_HIER_MAX_PRIMS triangles. */
void hs_gltf_opts_default(hs_gltf_opts *o);

/* Loads path (.gltf or .glb, decided by content) with the limits in opts
 * (NULL: the defaults). rep may be NULL; it is filled on success (on
 * failure it holds what was counted before the error). *out is NULL on
 * failure. Images are never opened or read. Nothing that is not a regular
 * file is read (a FIFO or device is refused, without blocking).
 * Errors: HS_ERR_IO (cannot read the file or an external buffer),
 * HS_ERR_INPUT (malformed, or a uri outside the folder; err->msg says what
 * and where, e.g. a JSON pointer, without the file name: callers prefix
 * it), HS_ERR_LIMIT (4 GiB files, 2^32 vertices in a mesh, a limit of
 * opts: the message names it), HS_ERR_NOMEM. */
hs_status hs_gltf_load_opts(const char *path, const hs_gltf_opts *opts, hs_scene **out,
                            hs_gltf_report *rep, hs_err *err);
/* hs_gltf_load_opts with the defaults. */
hs_status hs_gltf_load(const char *path, hs_scene **out, hs_gltf_report *rep, hs_err *err);

/* Saves s (which must pass hs_scene_validate) to path; binary .glb when
 * path ends in ".glb" (any case), else .gltf with the buffer embedded as a
 * data URI. Errors: HS_ERR_INPUT (invalid scene, a view whose target is its
 * eye, a projective node transform), HS_ERR_IO, HS_ERR_LIMIT (more than
 * HS_GLTF_MAX_SAVE_NODES nodes, 4 GiB of geometry), HS_ERR_NOMEM. */
hs_status hs_gltf_save(const hs_scene *s, const char *path, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
