/* analysis/sweep.h: the paper's Figure 5 (sweep n) and Figure 6 (sweep v)
 * as measurements (Hunt, Mark & Fussell 2007, section 8).
 *
 * sweep n: point i of m generates the base scene (params.base triangles of
 *   the family) plus occluded geometry (sealed out of every view) so that
 *   the total grows geometrically from base to max_n, and runs
 *   params.builder (with params.accel) on params.view: x = n. Eager work
 *   should grow as n log n; lazy work should stay flat, since v does not
 *   grow (Observation 3).
 * sweep v: one scene of params.n triangles; point i traces the view
 *   interpolated from "near" (i = 0) to "far" (i = m - 1), lazily by
 *   default: x = v, the distinct primitives referenced by the built part.
 * Each point is one hs_run (analysis/experiment.h); its times can be
 * replaced by the lean program's (analysis/leanrun.h: point i is cell i).
 * The derived series (x, work, time = build_s, work per x) and the fits
 * work = a + b x, time = a + b x and work ~ x^k (analysis/fit.h) are
 * recomputed whenever the times change.
 * Ownership: hs_sweep_run fills a caller-owned hs_sweep whose arrays it
 * allocates; hs_sweep_free releases them. params.family and view strings
 * are borrowed for the life of the result. Thread-safety: reentrant.
 * Complexity: m scene generations (sweep n) or one (sweep v), m runs. */
#ifndef HS_SWEEP_H
#define HS_SWEEP_H

#include <stdio.h>

#include "analysis/experiment.h"
#include "analysis/fit.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum hs_sweep_kind { HS_SWEEP_N = 0, HS_SWEEP_V = 1 } hs_sweep_kind;

/* Finds the view `name` of a scene into *out; a caller may make views that
 * the scene lacks. HS_ERR_INPUT with a message if there is none. */
typedef hs_status (*hs_sweep_view_fn)(void *ctx, const hs_scene *s, const hs_hier *h,
                                      const char *name, hs_view *out, hs_err *err);

typedef struct hs_sweep_params {
    hs_sweep_kind kind;
    const char *family;              /* generated family (scenes/gen.h) */
    unsigned long long seed;         /* generator seed (0 means 1) */
    unsigned long long base, max_n;  /* sweep n: base and largest total n */
    unsigned long long n;            /* sweep v: scene triangles */
    unsigned points;                 /* m >= 2 */
    const char *view;                /* sweep n: the view traced */
    uint32_t w, h;                   /* rays per point: w x h */
    unsigned threads;                /* tracing threads */
    const hs_accel_builder *builder; /* registered (builders/accel.h) */
    hs_accel_params accel;           /* its parameters (and lazy or not) */
    hs_sweep_view_fn view_fn;        /* NULL: the scene's own views only */
    void *view_ctx;
    int quiet; /* 1: no progress meter (scenes/progress.h) */
} hs_sweep_params;

typedef struct hs_sweep_point {
    hs_run r;
    double build_s, trace_s; /* the run's times, or the lean program's */
} hs_sweep_point;

typedef struct hs_sweep {
    hs_sweep_params p;
    unsigned m;         /* points */
    hs_sweep_point *pt; /* [m] */
    /* Derived (hs_sweep_refit): */
    double *x;          /* n (triangles) or v */
    double *work;       /* hs_counters_work of the build counters */
    double *time;       /* build_s */
    double *work_per_x; /* work / n, or work / v (v = 0 counts as 1) */
    hs_fit fit_work, fit_time, fit_power;
    int ok_work, ok_time, ok_power; /* 1 if the fit exists */
} hs_sweep;

/* The scene of point i of a sweep n: base triangles plus *occluded (0, or
 * at least HS_GEN_OCCLUDED_MIN). */
void hs_sweep_n_size(const hs_sweep_params *p, unsigned i, unsigned long long *base,
                     unsigned long long *occluded);

/* Runs the sweep. HS_ERR_INPUT on bad parameters (m < 2, max_n <= base,
 * unknown family, missing view, no builder); the generator's and
 * builders' errors.
 * On failure *out is freed. Shows progress on stderr when it is a
 * terminal, unless p->quiet (scenes/progress.h). */
hs_status hs_sweep_run(const hs_sweep_params *p, hs_sweep *out, hs_err *err);

/* Replaces the point times by build_s[i], trace_s[i] and refits. */
void hs_sweep_set_times(hs_sweep *s, const double *build_s, const double *trace_s);
/* Recomputes the derived series and the fits from the points. */
void hs_sweep_refit(hs_sweep *s);
/* Writes the point times as lean protocol lines (leanrun.h). */
void hs_sweep_emit_times(const hs_sweep *s, FILE *f);

/* "n" or "v". */
const char *hs_sweep_xname(hs_sweep_kind k);

/* One JSON object per point and line: sweep ("n" | "v"), family, kd (the
 * builder's name), lazy, point, x, lean_build_s, lean_trace_s (the point
 * times), run. */
void hs_sweep_jsonl(const hs_sweep *s, FILE *f);
/* The records to a file. HS_ERR_IO "PATH: cannot write". */
hs_status hs_sweep_write_jsonl(const hs_sweep *s, const char *path, hs_err *err);
/* Plots work (with its linear fit) and build time against x (.png or .svg,
 * analysis/plot.h). */
hs_status hs_sweep_plot(const hs_sweep *s, const char *path, hs_err *err);

void hs_sweep_free(hs_sweep *s);

/* ==== generic sweeps: a grid of independent configurations ============
 *
 * `hiersah sweep` without n or v: the cross product of scenes (files, or
 * families at several n), views, builders (any registered structure), the
 * cut size a (builders that read it), scan samples (builders that read
 * them) and repeats, run eagerly or lazily. Each cell is one hs_run and
 * one JSON record (schema hiersah-sweep/1) keyed by its configuration, so
 * a sweep can be resumed (cells whose key is already in the output are
 * skipped), split into independent jobs (one cell each: --cell K) and its
 * outputs merged by key. Cell K is the K-th of the cross product in the
 * order scene, view, builder, a, samples, repeat (the last fastest); a
 * builder that does not read a (or samples) has one value there, "-".
 * A grid's strings and arrays are borrowed from the caller. */

typedef struct hs_grid {
    size_t nscenes;
    const char *const *scene_label;    /* [nscenes]: "courtyard" or a file path */
    const int *scene_is_file;          /* [nscenes] */
    const unsigned long long *scene_n; /* [nscenes]: family n (0: its default; files 0) */
    unsigned long long seed;           /* family seed */
    size_t nviews;
    const char *const *views; /* [nviews] */
    size_t nbuilders;
    const hs_accel_builder *const *builders; /* [nbuilders] */
    size_t na;
    const unsigned *a; /* [na]: cut sizes (0 entries: the builder default) */
    size_t nsamples;
    const unsigned *samples; /* [nsamples] (0 entries: default) */
    unsigned repeats;        /* >= 1 */
    int lazy;
    uint32_t w, h;    /* rays per cell */
    unsigned threads; /* tracing threads */
} hs_grid;

typedef struct hs_grid_cell {
    size_t index; /* K */
    size_t scene, view, builder;
    unsigned a, samples; /* 0: the builder does not read it */
    unsigned repeat;
} hs_grid_cell;

/* Number of cells. */
size_t hs_grid_count(const hs_grid *g);
/* Cell k (k < hs_grid_count). */
void hs_grid_cell_at(const hs_grid *g, size_t k, hs_grid_cell *out);
/* The cell's builder parameters: the builder's defaults, then lazy, a and
 * samples. */
void hs_grid_params(const hs_grid *g, const hs_grid_cell *c, hs_accel_params *out);
/* The configuration key, e.g. "family=courtyard;n=100000;seed=1;view=near;
 * builder=hier-scan;lazy=0;a=50;samples=32;res=512x384;repeat=0". */
void hs_grid_key(const hs_grid *g, const hs_grid_cell *c, char *buf, size_t cap);
/* One record (one line, newline included): schema, key, cell, the
 * configuration's fields, x (n, or v for lazy runs), lean_build_s,
 * lean_trace_s (the times used: the lean program's when it ran) and run
 * (hs_run_json). */
void hs_grid_record(const hs_grid *g, const hs_grid_cell *c, const hs_run *r, double build_s,
                    double trace_s, FILE *f);

#define HS_SWEEP_SCHEMA "hiersah-sweep/1"

#ifdef __cplusplus
}
#endif
#endif
