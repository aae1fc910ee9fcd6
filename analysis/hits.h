/* analysis/hits.h: per-pixel hit files (docs/formats.md "Per-pixel hits"),
 * the ray-by-ray exchange format between hiersah and other renderers
 * (`hiersah trace --hits-out`, analysis/bench/embree_hits, `hiersah check
 * hits`).
 *
 * A file is a header line
 *   # hiersah-hits 1 width W height H builder NAME camera ex,ey,ez,tx,ty,tz,ux,uy,uz,fov
 * and then W * H lines "PIXEL PRIM T" in row-major order from the top row:
 * PRIM a primitive index (the input hierarchy's depth-first triangle
 * order) or -1 for a miss, T the float hit distance along the unit ray
 * direction (or "inf" for a miss). The camera's numbers are written with 17
 * significant digits, so the rays can be made again bit for bit
 * (builders/view_trace.h hs_camera_ray).
 * Reading is strict: a file that is not a regular file, a bad header, a
 * size over HS_TRACE_MAX_PIXELS, a missing, extra or out-of-order pixel, a
 * hit with a non-finite or negative T or a miss with a finite one is an
 * error naming the file and the line.
 * Ownership: hs_hits owns its arrays (hs_hits_free). Thread-safety:
 * reentrant. Complexity: O(W H) time, 8 bytes per pixel. */
#ifndef HS_HITS_H
#define HS_HITS_H

#include <stdint.h>

#include "scenes/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_hits {
    uint32_t w, h;
    char builder[64]; /* who traced it (a registered builder, "embree-robust", ...) */
    hs_view view;     /* the camera (name "camera", aspect 0 = w / h) */
    int32_t *prim;    /* w*h: primitive or -1 */
    float *t;         /* w*h: hit distance, INFINITY for a miss */
} hs_hits;

/* Allocates an empty record set of w x h pixels (all misses) for builder
 * and view (copied; the view's name is not). HS_ERR_LIMIT over
 * HS_TRACE_MAX_PIXELS, HS_ERR_INPUT for a zero size or a builder name with
 * white space or over 63 characters, HS_ERR_NOMEM. */
hs_status hs_hits_init(hs_hits *out, uint32_t w, uint32_t h, const char *builder, const hs_view *v,
                       hs_err *err);
/* Reads path into out (initialised here). HS_ERR_IO when it cannot be
 * read or is not a regular file, HS_ERR_INPUT for a malformed file,
 * HS_ERR_LIMIT, HS_ERR_NOMEM; out is empty then. */
hs_status hs_hits_read(const char *path, hs_hits *out, hs_err *err);
/* Writes hits to path through scenes/outfile.h (a regular file is
 * replaced whole; '-' is stdout). */
hs_status hs_hits_write(const char *path, const hs_hits *hits, hs_err *err);
void hs_hits_free(hs_hits *hits);

#ifdef __cplusplus
}
#endif
#endif
