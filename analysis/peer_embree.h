/* analysis/peer_embree.h: Embree 3 as a peer of our builders, on the same
 * triangles in the same process (the `hiersah bench --peer embree` rows).
 *
 * Compiled only when CMake finds Embree 3 (HS_HAVE_EMBREE; libembree-dev),
 * so nothing else may include this header unless HS_HAVE_EMBREE is 1. All
 * rows run on one device made with "threads=1" (single-threaded builds,
 * as ours). The rows (hs_embree_rows):
 *   embree-low, -medium, -high    rtcCommitScene of one triangle geometry
 *                                 holding the hierarchy's world-space
 *                                 triangles, at RTC_BUILD_QUALITY_LOW
 *                                 (Morton), MEDIUM (binned SAH), HIGH
 *                                 (binned SAH with spatial splits);
 *   embree-inst-low, -medium, -high  two-level: one scene per distinct
 *                                 mesh reached (its local triangles),
 *                                 committed at the quality, and a top scene
 *                                 of instance geometries (one per mesh
 *                                 instance of the scene graph, its world
 *                                 matrix); build time = all commits;
 *   embree-bvh-low, -medium, -high   rtcBuildBVH, binary, our SAH
 *                                 constants (traversalCost = C_I,
 *                                 intersectionCost = K_I), nodes made by
 *                                 our callbacks so that C_SAM is computed
 *                                 by our metric (analysis/metrics.h: inner
 *                                 C_I + sum SA_child/SA cost(child), leaf
 *                                 K_I * references); high gets a split
 *                                 callback that splits the triangle at
 *                                 the plane (as Embree's own triangle
 *                                 splitter does), so its leaves may
 *                                 reference a triangle more than once.
 *                                 These rows are not traced (our callbacks
 *                                 make a tree Embree cannot trace).
 * Tracing: rtcIntersect1 on the primary rays of our camera (hs_camera_ray,
 * the same rays as hs_view_trace), one thread, closest hit.
 *
 * Ownership: hs_embree_open returns a device freed by hs_embree_close;
 * hs_embree_build returns a structure freed by hs_embree_free (before the
 * device). The scene and hierarchy are borrowed and must outlive the
 * structure. Thread-safety: one thread per device. Complexity: Embree's
 * builds, O(n log n); copies of the triangles, O(n), are made once per
 * structure outside the timed part only for the vertex buffers (Embree
 * needs 16 bytes readable past the last vertex). */
#ifndef HS_PEER_EMBREE_H
#define HS_PEER_EMBREE_H

#include "builders/sah.h"
#include "builders/view_trace.h"
#include "scenes/hier.h"
#include "scenes/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { HS_EMBREE_ROWS = 9 };

/* Name of row i (< HS_EMBREE_ROWS): "embree-medium" etc. */
const char *hs_embree_row_name(unsigned i);
/* 1 if row i can be traced (the commit rows), 0 (the rtcBuildBVH rows). */
int hs_embree_row_traced(unsigned i);
/* 1 if row i has a C_SAM (the rtcBuildBVH rows). */
int hs_embree_row_has_cost(unsigned i);
/* Embree's version string ("3.13.5"). */
const char *hs_embree_version(void);

typedef struct hs_embree hs_embree;
typedef struct hs_embree_accel hs_embree_accel;

/* A "threads=1" device. HS_ERR_INTERNAL with Embree's error if it cannot
 * be made. */
hs_status hs_embree_open(hs_embree **out, hs_err *err);
void hs_embree_close(hs_embree *e); /* NULL is fine */

/* Builds row i over h (and, for the two-level rows, s's scene graph: s
 * must be the scene h was made from). *build_s: wall clock of the build
 * (scene set-up and commits; rtcBuildBVH with filling its primitive
 * array). HS_ERR_INPUT for a scene Embree cannot take (more than 2^32
 * instances); HS_ERR_NOMEM; HS_ERR_INTERNAL with Embree's error. */
hs_status hs_embree_build(hs_embree *e, unsigned row, const hs_scene *s, const hs_hier *h,
                          const hs_sah *sah, hs_embree_accel **out, double *build_s, hs_err *err);
void hs_embree_free(hs_embree_accel *a); /* NULL is fine */

/* Traces the camera's w x h primary rays with rtcIntersect1 on one thread:
 * *seconds (wall clock), *hits. HS_ERR_INPUT for a row that is not
 * traced. */
hs_status hs_embree_trace(hs_embree_accel *a, const hs_camera *cam, double *seconds, uint64_t *hits,
                          hs_err *err);

/* The figures of an rtcBuildBVH row's tree under its SAH set. */
typedef struct hs_embree_cost {
    double c_sam;
    uint64_t nodes, leaves, refs;
    uint32_t depth_max;
} hs_embree_cost;
/* HS_ERR_INPUT for a row without a tree of ours. O(nodes). */
hs_status hs_embree_cost_get(const hs_embree_accel *a, hs_embree_cost *out, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
