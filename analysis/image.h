/* analysis/image.h: PNG renders and traversal-cost heatmaps of a view.
 *
 * hs_render_png: a grey image shaded by |n . d| (geometric normal n, unit
 * ray direction d; backfaces as bright as front faces), background dark
 * blue-grey. hs_heatmap_png: the traversal cost of each primary ray (nodes
 * visited + triangles tested) through the viridis colour map (van der
 * Walt & Smith 2015: perceptually uniform, readable in grey and by colour
 * blind readers; polynomial fit), linear from the image's minimum to its
 * maximum, with a legend strip below the image: a colour scale bar with
 * the minimum and maximum written under its ends (stb_easy_font glyphs).
 * The heatmap file is therefore w x (h + hs_heatmap_legend_height(w))
 * pixels; the render is w x h. Both trace on one thread per processor.
 *
 * Files are opened with scenes/outfile.h: a regular file is written through
 * a temporary file in the same directory and renamed into place (on any
 * error no file and no partial file is left at path; mode 0666 & ~umask);
 * a character device, FIFO or "-" is written through.
 * Ownership: inputs borrowed for the call. Thread-safety: reentrant.
 * Complexity: O(w h) rays plus O(w h) pixels. */
#ifndef HS_IMAGE_H
#define HS_IMAGE_H

#include <stdint.h>

#include "builders/view_trace.h"

#ifdef __cplusplus
extern "C" {
#endif

hs_status hs_render_png(hs_accel *t, const hs_view *v, uint32_t w, uint32_t h, const char *path,
                        hs_err *err);
hs_status hs_heatmap_png(hs_accel *t, const hs_view *v, uint32_t w, uint32_t h, const char *path,
                         hs_err *err);

/* Either of the two (heatmap = 1: hs_heatmap_png), also counting the
 * traversal's work into ctr and returning the trace's statistics (rays,
 * hits, seconds, nodes and triangles per ray; builders/view_trace.h) in
 * stats; each may be NULL. */
hs_status hs_image_png(hs_accel *t, const hs_view *v, uint32_t w, uint32_t h, int heatmap,
                       const char *path, hs_counters *ctr, hs_trace_stats *stats, hs_err *err);

/* Height of the heatmap's legend strip for an image w pixels wide. */
uint32_t hs_heatmap_legend_height(uint32_t w);

/* Lower level, for callers that traced already. */
/* Writes an 8-bit RGB (channels 3) or grey (channels 1) image, rows top
 * first, stride w * channels. HS_ERR_IO when the file cannot be written. */
hs_status hs_png_write(const char *path, uint32_t w, uint32_t h, int channels,
                       const uint8_t *pixels, hs_err *err);
/* Heatmap of a w x h cost image (row-major, top first) with its legend;
 * 'what' labels the legend (e.g. "nodes + tris per ray"; may be NULL). */
hs_status hs_heatmap_write(const char *path, const uint32_t *cost, uint32_t w, uint32_t h,
                           const char *what, hs_err *err);
/* viridis(x) for x in [0, 1] (clamped), 8-bit sRGB. */
void hs_viridis(double x, uint8_t rgb[3]);

#ifdef __cplusplus
}
#endif
#endif
