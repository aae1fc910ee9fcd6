/* analysis/anim.h: a structure maintained over the frames of an animated
 * scene (scenes/gen.h hs_gen_frame; the anim family), three ways side by
 * side (paper section 9: build frame t from frame t-1's structure):
 *   scratch   every frame built from its own input hierarchy by a
 *             registered builder (default bvh-binned);
 *   refit     frame 0 as scratch, then every frame a builder that reads
 *             the previous frame's structure (HS_AOPT_PREV, accel.h) and
 *             keeps its topology with the new boxes (default bvh-refit);
 *   temporal  frame 0 as scratch, then every frame a builder that uses
 *             the previous frame's structure, refitted, as its input
 *             hierarchy (default bvh-temporal).
 * Per frame and mode: build work (hs_counters_work, exact), build wall
 * time (counting build), C_SAM and q of the structure (analysis/metrics.h)
 * and the measured ray cost (nodes visited + triangles tested per ray) on
 * one view. A mode whose builder is NULL is left out.
 * Ownership: hs_anim_run fills a caller-owned result (hs_anim_free).
 * Thread-safety: reentrant. Complexity: frames x (generation + builds +
 * one trace per mode); two frames' scenes and structures live at once. */
#ifndef HS_ANIM_H
#define HS_ANIM_H

#include <stdio.h>

#include "builders/accel.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { HS_ANIM_SCRATCH = 0, HS_ANIM_REFIT = 1, HS_ANIM_TEMPORAL = 2, HS_ANIM_MODES = 3 };
extern const char *const hs_anim_mode_names[HS_ANIM_MODES]; /* "scratch", ... */

typedef struct hs_anim_params {
    const char *family; /* scenes/gen.h (default anim) */
    uint64_t n, seed;
    uint32_t frames;                          /* >= 1 */
    const hs_accel_builder *b[HS_ANIM_MODES]; /* NULL: mode left out */
    hs_accel_params p[HS_ANIM_MODES];         /* prev is set by the run */
    const char *view;                         /* ray cost view (default near) */
    uint32_t w, h;                            /* its image size */
    int progress;                             /* frames done on stderr (terminal) */
} hs_anim_params;

typedef struct hs_anim_row {
    uint32_t frame;
    int mode;            /* HS_ANIM_* */
    const char *builder; /* the registry entry's name (static) */
    double build_s;
    uint64_t work; /* hs_counters_work of the build */
    uint64_t nodes;
    double c_sam, q;
    double cost_per_ray; /* nodes visited + triangles tested, per ray */
    uint64_t rays, hits;
} hs_anim_row;

typedef struct hs_anim {
    uint32_t ntris, frames;
    hs_anim_row *rows; /* frame-major, modes in order; nrows of them */
    size_t nrows;
} hs_anim;

/* Runs the frames. HS_ERR_INPUT for bad parameters (no mode, a refit or
 * temporal builder without HS_AOPT_PREV, an unknown family or view,
 * frames whose triangle counts differ); the builders' errors. */
hs_status hs_anim_run(const hs_anim_params *p, hs_anim *out, hs_err *err);
void hs_anim_free(hs_anim *a);

/* Summary of one mode against scratch over frames 1..K-1 (frame 0 is
 * scratch for every mode): work ratio scratch / mode (mean of per-frame
 * ratios and the smallest one), C_SAM ratio mode / scratch (mean, largest)
 * and ray-cost ratio mode / scratch (mean, largest). NaN without scratch
 * or with one frame. */
typedef struct hs_anim_summary {
    double work_ratio_mean, work_ratio_min;
    double csam_ratio_mean, csam_ratio_max;
    double cost_ratio_mean, cost_ratio_max;
    uint32_t frames; /* compared */
} hs_anim_summary;
void hs_anim_summarise(const hs_anim *a, int mode, hs_anim_summary *s);

/* One JSON object per row and line: frame, mode, builder, build_s, work,
 * nodes, c_sam, q, cost_per_ray, rays, hits, family, n. */
void hs_anim_json(const hs_anim *a, const hs_anim_params *p, FILE *f);

/* Two plots of the run: work per frame (log y) and C_SAM per frame, each
 * mode a series; path ends in .svg or .png; a second file PATH-csam.EXT
 * holds the C_SAM plot. Errors: hs_plot_write's. */
hs_status hs_anim_plot(const hs_anim *a, const char *path, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
