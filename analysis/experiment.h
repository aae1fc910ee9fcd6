/* analysis/experiment.h: one measured run of a builder configuration (a
 * registered builder, builders/accel.h, and its hs_accel_params) on a
 * view, the unit of Table 1 and of the sweeps (paper section 8).
 *
 * A run builds the structure (eager: all of it; lazy: the root only),
 * traces the view's primary rays once (a lazy structure is built as rays
 * enter it), then traces them again over the now-built structure:
 *   build_s = build time                        (eager)
 *           = set-up time + expansion time        (lazy: the wall clock
 *             spent expanding nodes during trace 1, hs_accel_stats
 *             expand_seconds)
 *   trace_s = trace2_s (the same warm trace for every configuration)
 * Work is counted exactly: build work = work(build) + work(first trace),
 * which for lazy trees is the expansion work (counters.h "work"). In a lean
 * build (counters compiled out) the work figures are 0 and only times mean
 * something; in the counting build times include counting overhead.
 * Ownership: the result holds no pointers. Thread-safety: reentrant. */
#ifndef HS_EXPERIMENT_H
#define HS_EXPERIMENT_H

#include <stdio.h>

#include "builders/accel.h"
#include "builders/view_trace.h"
#include "json_out.h" /* hs_json_str */

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_run {
    uint32_t n; /* primitives */
    double setup_s, expand_s, trace1_s, trace2_s;
    double build_s, trace_s;
    hs_counters build; /* build + expansion work of the first trace */
    hs_counters trace; /* traversal counters of the second trace */
    uint64_t nodes_built, v, distinct_hit, rays, hits;
    double nodes_per_ray, tris_per_ray;
    double c_sam; /* C_SAM of the built part (its own SAH set) */
    int complete; /* 1: no node left unbuilt */
} hs_run;

/* Runs builder b with parameters p (NULL: b's defaults) on view v at
 * w x h with `threads` tracing threads. HS_ERR_INPUT for no builder; the
 * builder's and the tracer's errors. */
hs_status hs_run_config(const hs_hier *h, const hs_accel_builder *b, const hs_accel_params *p,
                        const hs_view *v, uint32_t w, uint32_t hh, unsigned threads, hs_run *out,
                        hs_err *err);

/* Distinct primitives among m hits (prim HS_NONE = miss) of a hierarchy of
 * n primitives. O(m + n); 0 on OOM. */
uint64_t hs_distinct_hits(const hs_hit *hits, size_t m, uint32_t n);

/* One JSON object (no newline) with every field of r. */
void hs_run_json(const hs_run *r, FILE *f);

#ifdef __cplusplus
}
#endif
#endif
