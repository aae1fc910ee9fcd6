/* scenes/gltf.h: glTF 2.0 import and export (.gltf and .glb), through
 * tinygltf (Debian libtinygltf-dev) in gltf.cpp.
 *
 * Import keeps only what acceleration structures need: node transforms
 * (matrix or TRS), meshes' TRIANGLES primitives (uint8/16/32 indices or
 * non-indexed), instancing, and cameras (perspective ones become views).
 * Other primitive modes are skipped and counted. Because tinygltf accepts
 * many malformed files silently, everything is validated after loading:
 * accessor and buffer-view bounds, component types, index ranges, finite
 * positions and matrices, node cycles, scene and root references. The first
 * problem found is reported; nothing partial is returned.
 * Export writes the node hierarchy, meshes (float32 positions, uint32
 * indices) and views as cameras; a node shared by several parents is written
 * once per parent (glTF nodes have one parent), so the same hs_hier results.
 * Output goes to a temporary file renamed into place: no partial file.
 * Ownership: the loaded scene is the caller's. Thread-safety: reentrant.
 * C++ exceptions never cross this interface. */
#ifndef HS_GLTF_H
#define HS_GLTF_H

#include "scene.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_gltf_report {
    uint32_t skipped_primitives; /* primitives of a mode other than TRIANGLES */
    uint32_t skipped_cameras;    /* orthographic cameras */
    uint32_t warnings;           /* tinygltf warnings (e.g. missing images) */
    char first_warning[256];
} hs_gltf_report;

/* Loads path (.gltf or .glb, decided by content). rep may be NULL.
 * Errors: HS_ERR_IO (cannot read), HS_ERR_INPUT (malformed; err->msg says
 * what, without the file name: callers prefix it). */
hs_status hs_gltf_load(const char *path, hs_scene **out, hs_gltf_report *rep,
                       hs_err *err);

/* Saves s to path; binary .glb when path ends in ".glb", else .gltf with the
 * buffer embedded as a data URI. */
hs_status hs_gltf_save(const hs_scene *s, const char *path, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
