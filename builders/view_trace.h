/* builders/view_trace.h: pinhole camera rays and multi-threaded primary-ray
 * tracing of a view through any acceleration structure (builders/accel.h).
 *
 * Ownership: cameras are plain values. hs_view_trace borrows the structure
 * and the view for the call and allocates only its per-thread records.
 * Thread-safety: reentrant; several views may be traced at once on one
 * structure (lazy ones too: their expansion is thread-safe).
 * Complexity: O(w h) rays, each the structure's traversal cost. */
#ifndef HS_VIEW_TRACE_H
#define HS_VIEW_TRACE_H

#include "accel.h"
#include "counters.h"
#include "ray.h"
#include "scenes/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ==== camera ========================================================== */

/* Pinhole camera: eye, orthonormal basis (right, up, -forward), tan(fov/2).
 * Pixel (x, y), y = 0 at the top, shoots through its centre. */
typedef struct hs_camera {
    double eye[3], fwd[3], right[3], up[3];
    double tan_half_y, aspect;
    uint32_t w, h;
} hs_camera;

/* Largest image the tracer accepts (side, pixels). */
#define HS_TRACE_MAX_SIDE 32768u
#define HS_TRACE_MAX_PIXELS (1u << 28)

/* Sets up the camera of view v for a w x h image. aspect = v->aspect, or
 * w / h when that is 0. HS_ERR_INPUT for a non-finite view, eye == target,
 * an up vector parallel to the view direction, fov_y outside (0, 180),
 * a negative aspect or a zero image size; HS_ERR_LIMIT above the limits. */
hs_status hs_camera_init(hs_camera *c, const hs_view *v, uint32_t w, uint32_t h, hs_err *err);
/* Primary ray through pixel (x, y): origin at the eye, unit direction,
 * tmin 0, tmax FLT_MAX. */
hs_ray hs_camera_ray(const hs_camera *c, uint32_t x, uint32_t y);

/* ==== tracing a view ================================================== */

typedef struct hs_trace_stats {
    uint64_t rays, hits;
    /* Traversal cost, kept also when counters are compiled out. */
    uint64_t nodes_visited, tris_tested;
    uint32_t cost_max;  /* largest nodes + triangles of one ray */
    uint64_t fallbacks; /* rays that fell back to brute force (OOM) */
    unsigned threads;   /* threads actually used */
    double seconds;     /* wall clock of the trace */
    double rays_per_s;  /* rays / seconds (0 if too fast to time) */
} hs_trace_stats;

/* Number of online processors (at least 1). */
unsigned hs_trace_default_threads(void);

/* Traces the w x h primary rays of view v through a (closest hits).
 * threads: 0 = one per processor. Rows are dealt to the threads statically
 * and interleaved (row y goes to thread y mod threads); per-thread counters
 * are summed at the end, so hits, costs and counters are the same for
 * every thread count. A lazy structure is expanded as rays reach it.
 * hits (may be NULL): w*h records, row-major, y = 0 at the top.
 * cost (may be NULL): w*h values, nodes visited + triangles tested per ray.
 * ctr, stats may be NULL. Errors: those of hs_camera_init; HS_ERR_NOMEM.
 * If a thread cannot be started, its rows are traced by the calling
 * thread. */
hs_status hs_view_trace(hs_accel *a, const hs_view *v, uint32_t w, uint32_t h, unsigned threads,
                        hs_hit *hits, uint32_t *cost, hs_counters *ctr, hs_trace_stats *stats,
                        hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
