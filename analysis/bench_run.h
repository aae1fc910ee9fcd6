/* analysis/bench_run.h: the measurement of `hiersah bench`: registered
 * builders (every structure: "kd" and "bvh") side by side on one scene, and
 * optionally Embree on the same triangles (analysis/peer_embree.h).
 *
 * Two phases, so that counts come from the counting build and times from
 * the lean one (analysis/leanrun.h):
 *   hs_bench_count  each builder once with counters (counted work, C_SAM,
 *                   q, nodes, references) and one single-threaded trace of
 *                   the view (hits, nodes + triangles per ray); each Embree
 *                   row once (C_SAM of the rtcBuildBVH rows by our metric,
 *                   hits of the traced rows);
 *   hs_bench_time   `repeat` passes over all rows in the same process, each
 *                   row built once and its tree traced once (one thread)
 *                   per pass with no other structure alive: the fastest
 *                   build and the fastest trace of the view (rays/s) of
 *                   its passes. Interleaving puts a change of machine load
 *                   on every row alike.
 * A lazy builder is built eagerly (params.lazy = 0): the bench compares
 * whole builds.
 *
 * Ownership: a hs_bench holds pointers to static registry entries and row
 * names only. The scene, hierarchy and view are borrowed for each call.
 * Thread-safety: reentrant; everything runs on the calling thread.
 * Complexity: rows x (builds + traces). */
#ifndef HS_BENCH_RUN_H
#define HS_BENCH_RUN_H

#include <stdio.h>

#include "builders/accel.h"
#include "builders/view_trace.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { HS_BENCH_MAX_ROWS = 64 };

typedef struct hs_bench_row {
    const char *name;                /* builder or Embree row name (static) */
    const char *structure;           /* "kd" | "bvh" */
    const hs_accel_builder *builder; /* NULL for a peer row */
    int peer;                        /* 1: an Embree row */
    int traced;                      /* 0: no rays/s (Embree rtcBuildBVH rows) */
    /* hs_bench_time (NaN until measured) */
    double build_s, trace_s; /* fastest of repeat; trace: the w x h rays */
    /* hs_bench_count (NaN / 0 when the row has none) */
    int counted;     /* 1: ctr and work hold the counted build */
    hs_counters ctr; /* the build's counters */
    double c_sam, q; /* NaN: Embree commit rows (their trees are opaque) */
    double cost_ray; /* nodes visited + triangles tested per ray; NaN for peers */
    uint64_t nodes, refs, hits;
} hs_bench_row;

typedef struct hs_bench {
    unsigned nrows, nours; /* rows [0, nours) are ours, the rest peers */
    hs_bench_row row[HS_BENCH_MAX_ROWS];
    uint32_t ntris, w, h;
    unsigned repeat;
    hs_sah sah; /* the set of the rtcBuildBVH rows (default) */
} hs_bench;

/* 1 if Embree was compiled in (HS_HAVE_EMBREE), else 0. */
int hs_bench_have_embree(void);
/* Embree's version, or NULL without it. */
const char *hs_bench_embree_version(void);

/* Sets up the rows: the builders named in `list` (comma-separated names
 * of any structure; NULL or "" = every standalone registered builder,
 * hs_accel_builder_standalone, in registration order), then with peer_embree the Embree rows. HS_ERR_INPUT naming an
 * unknown or repeated builder (the message lists the registered ones), or
 * peer_embree without Embree compiled in. */
hs_status hs_bench_init(hs_bench *b, const char *list, int peer_embree, uint32_t w, uint32_t h,
                        unsigned repeat, hs_err *err);

/* progress (may be NULL: none): non-NULL shows the meter of
 * scenes/progress.h (the row being run, rows done/total, rate, ETA) on
 * stderr when it is a terminal. s is the scene h
 * was made from (Embree's two-level rows walk its graph). */
hs_status hs_bench_count(hs_bench *b, const hs_scene *s, const hs_hier *h, const hs_view *view,
                         FILE *progress, hs_err *err);
hs_status hs_bench_time(hs_bench *b, const hs_scene *s, const hs_hier *h, const hs_view *view,
                        FILE *progress, hs_err *err);

/* Times of row i as the lean protocol carries them (a row that is not
 * traced has trace time 0 there), and back. */
void hs_bench_times_get(const hs_bench *b, unsigned i, double *build_s, double *trace_s);
void hs_bench_times_set(hs_bench *b, const double *build_s, const double *trace_s);

/* 10^6 rays/s of row i, NaN if it is not traced or too fast to time. */
double hs_bench_mrays(const hs_bench *b, unsigned i);

/* One JSON object and a newline for row i: bench, scene, view, n, row,
 * structure, peer, timing, repeat, res, build_s, mtri_per_s, work (null
 * for peers), c_sam, q, nodes, refs, cost_per_ray, mrays_per_s_1thread,
 * hits, and for our rows when there are peers "vs": {peer: {speedup
 * (peer build_s / ours), rays_ratio (our rays/s / peer's), c_sam_ratio
 * (ours / peer's)}} (null where a figure is missing). */
void hs_bench_json(const hs_bench *b, unsigned i, const char *scene, const char *view,
                   const char *timing, FILE *f);

#ifdef __cplusplus
}
#endif
#endif
