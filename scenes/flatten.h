/* scenes/flatten.h: the same geometry with its scene graph flattened, as
 * exporters write it, for auditing what flattening does to the
 * from-hierarchy builders (docs/audit.md "A flattened hierarchy";
 * `hiersah gen ... --flatten MODE`).
 *
 *  - HS_FLATTEN_INSTANCES: every mesh instance directly under one root
 *    node "flat-root", its world matrix baked into its node (meshes are
 *    shared, not copied); node names kept.
 *  - HS_FLATTEN_TRIANGLES: all world-space triangles in one mesh
 *    "flattened" held by the only node, "flat-root" (an exporter that
 *    bakes every transform); triangles in the scene graph's depth-first
 *    order (the input hierarchy's, scenes/hier.h), three vertices each.
 *
 * Views and provenance (family, seed, requested n, occluded count) are
 * copied. The input must be a validated scene.
 * Ownership: *out is a new scene (hs_scene_free); s is borrowed.
 * Errors: HS_ERR_NOMEM; HS_ERR_LIMIT above 2^26 instances or (triangles)
 * above 2^30 world triangles (3 n vertices must fit 32-bit indices);
 * HS_ERR_INPUT for a scene without triangles (triangles mode).
 * Complexity: O(meshes + instances) (instances), O(n) time and 48 n bytes
 * (triangles). */
#ifndef HS_FLATTEN_H
#define HS_FLATTEN_H

#include "scene.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum hs_flatten_mode { HS_FLATTEN_INSTANCES, HS_FLATTEN_TRIANGLES } hs_flatten_mode;

/* "instances" / "triangles" -> mode; 0 if unknown. */
int hs_flatten_parse(const char *name, hs_flatten_mode *mode);

hs_status hs_scene_flatten(const hs_scene *s, hs_flatten_mode mode, hs_scene **out, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
