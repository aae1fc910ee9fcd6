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
 * On failure *out is freed. Shows progress on stderr. */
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

#ifdef __cplusplus
}
#endif
#endif
