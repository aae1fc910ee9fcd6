/* analysis/table1.h: the paper's Table 1 (Hunt, Mark & Fussell 2007,
 * section 8) as a measurement: the 8 configurations lazy x scan x hier
 * (builders sort, scan, hier, hier-scan; eager and lazy), each run on a
 * near and a far view (16 cells, each one hs_run of analysis/experiment.h),
 * and the ratios the paper quotes, computed from the stored cells.
 *
 * Cell times are the fastest of `runs` runs; the work figures are those of
 * the first run (counts are exact, so every run counts the same). A
 * counting program gets its times from the lean one instead
 * (analysis/leanrun.h): cell (c, k) has protocol index c * 2 + k.
 * Ownership: hs_table1 holds no pointers; inputs are borrowed for the
 * call. Thread-safety: reentrant. Complexity: 16 * runs hs_run_config. */
#ifndef HS_TABLE1_H
#define HS_TABLE1_H

#include <stdio.h>

#include "analysis/experiment.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { HS_T1_CONFIGS = 8, HS_T1_VIEWS = 2, HS_T1_CELLS = HS_T1_CONFIGS * HS_T1_VIEWS };

typedef struct hs_t1_config {
    int lazy, scan, hier;
} hs_t1_config;

/* Row order of the paper's Table 1: + + +, + + -, + - +, ... - - -:
 * config 0 is lazy+scan+hier, 1 lazy+scan, 7 the non-lazy sort; configs
 * 2j and 2j+1 differ only in hier. */
extern const hs_t1_config hs_t1_configs[HS_T1_CONFIGS];
/* View names: "near", "far". */
extern const char *const hs_t1_view_names[HS_T1_VIEWS];
/* The registered k-d builder of a configuration (builders/accel.h): sort,
 * scan, hier or hier-scan by scan and hier (lazy is a parameter). */
const hs_accel_builder *hs_t1_builder(const hs_t1_config *c);

typedef struct hs_t1_params {
    uint32_t w, h;    /* image size: w * h primary rays per trace */
    unsigned threads; /* tracing threads */
    unsigned a;       /* hs_accel_params.a of every builder */
    unsigned samples; /* hs_accel_params.samples */
    unsigned runs;    /* runs per cell (>= 1): times are the fastest */
} hs_t1_params;

typedef struct hs_t1_cell {
    hs_run r;                /* the first run: work, v, C_SAM, ... */
    double build_s, trace_s; /* fastest build and trace (or lean) times */
} hs_t1_cell;

typedef struct hs_table1 {
    hs_t1_params p;
    uint32_t ntris; /* primitives of the hierarchy */
    hs_t1_cell cell[HS_T1_CONFIGS][HS_T1_VIEWS];
} hs_table1;

/* The ratios of one view. Times are ratios of cell build_s (trace_vs_sort
 * of trace_s), work of hs_counters_work of the cells' build counters; a
 * work ratio is NaN when lazy+scan+hier counted no work (lean build). */
typedef struct hs_t1_ratios {
    double time_ls, work_ls;             /* lazy+scan over lazy+scan+hier */
    double time_sort, work_sort;         /* non-lazy sort over lazy+scan+hier */
    double time_hier[HS_T1_CONFIGS / 2]; /* config 2j+1 over 2j (no hier over hier) */
    double trace_vs_sort[HS_T1_CONFIGS]; /* percent: 100 (trace_s / sort's - 1) */
    uint64_t reads;                      /* primitive reads of lazy+scan+hier */
    double reads_pct;                    /* 100 reads / n */
    double reads_per_v;                  /* reads / v (0 when v = 0) */
    /* The model of the lazy speed-ups, for the lazy pairs j = 0 (scan) and
     * 1 (sort); NaN for the eager pairs 2, 3 (hs_table1_model). */
    double work_hier[HS_T1_CONFIGS / 2];       /* work: config 2j+1 over 2j */
    double model_time_hier[HS_T1_CONFIGS / 2]; /* 1 + F / T of build times */
    double model_work_hier[HS_T1_CONFIGS / 2]; /* 1 + F / T of counted work */
} hs_t1_ratios;

/* The model that explains a lazy pair's ratio (README "Table 1"): the lazy
 * soup build (config 2j+1) costs F + b v on a view, F its O(n) top levels
 * and b per primitive it sees, fitted exactly through its near and far
 * cells (v = the cell's v); the lazy hierarchy build (config 2j) costs T
 * for what the rays see, so soup over hierarchy should be 1 + F / T. A
 * user sees whether the model explains their scene by putting pred beside
 * the measured ratio. All NaN when the pair is eager (j >= 2), when both
 * views have the same v (no fit), or when a cost is zero (lean work). */
typedef struct hs_t1_model {
    double f, b;                /* soup cost = f + b v */
    double pred[HS_T1_VIEWS];   /* 1 + f / T_k */
    double actual[HS_T1_VIEWS]; /* measured soup_k / T_k */
} hs_t1_model;

/* work 0: build times; 1: counted work (hs_counters_work). */
void hs_table1_model(const hs_table1 *t, int pair, int work, hs_t1_model *out);

/* Measures the 16 cells on h with views[0] (near) and views[1] (far).
 * Shows progress on stderr (scenes/progress.h; silenced by hs_prog_quiet_all). */
hs_status hs_table1_run(const hs_hier *h, const hs_view *const views[HS_T1_VIEWS],
                        const hs_t1_params *p, hs_table1 *out, hs_err *err);

/* Replaces the cell times by build_s[i], trace_s[i], i = c * 2 + k. */
void hs_table1_set_times(hs_table1 *t, const double *build_s, const double *trace_s);
/* Writes the 16 cell times as lean protocol lines (leanrun.h). */
void hs_table1_emit_times(const hs_table1 *t, FILE *f);

/* The ratios of view k. */
void hs_table1_ratios(const hs_table1 *t, int k, hs_t1_ratios *out);

/* One JSON object per cell and line (configuration-major, near first):
 * scene, view, lazy, scan, hier, kd, width, height, threads,
 * lean_build_s, lean_trace_s (the cell times) and run (hs_run_json). */
void hs_table1_json(const hs_table1 *t, const char *scene, FILE *f);

#ifdef __cplusplus
}
#endif
#endif
