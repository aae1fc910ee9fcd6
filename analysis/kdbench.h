/* analysis/kdbench.h: the k-d benchmark of analysis/bench/bench_kd.c as a
 * measurement: for one generated scene, every registered k-d SAH builder
 * (builders/accel.h; today sort, sort-clip, scan, hier, hier-scan) built
 * eagerly with its registry defaults, single-threaded: the
 * best-of-R build time, C_SAM of the tree (its own SAH set), node count,
 * the measured ray cost of the scene's near view (nodes + triangles per
 * primary ray, counted by the traversal even in lean builds) and the best
 * primary-ray throughput on one thread. Times mean something only in the
 * lean build (counters compiled out).
 * Ownership: the result holds no pointers except the borrowed family name.
 * Thread-safety: reentrant. Complexity: R builds and R traces per builder. */
#ifndef HS_KDBENCH_H
#define HS_KDBENCH_H

#include <stdio.h>

#include "builders/accel.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Most rows a bench holds. */
enum { HS_KDBENCH_MAX = 16 };

/* The builders benched, into out[0..cap): every registered "kd" builder in
 * registration order, "sort" first (the ratios are against it), except
 * example builders that are not SAH builders (docs/builders.md's
 * "median"). Returns how many (at most cap). */
size_t hs_kdbench_builders(const hs_accel_builder **out, size_t cap);

typedef struct hs_kdbench_row {
    const hs_accel_builder *builder; /* registry entry (static) */
    double build_s;                  /* fastest of `repeat` builds */
    double csam;                     /* C_SAM, tree's SAH set */
    double cost_ray;                 /* (nodes visited + triangles tested) / rays */
    double mrays;                    /* best of `repeat` traces, 10^6 rays/s, 1 thread */
    uint64_t nodes;
} hs_kdbench_row;

typedef struct hs_kdbench {
    const char *family;
    uint32_t ntris;
    unsigned repeat;
    uint32_t w, h;
    unsigned nrows; /* hs_kdbench_builders' count; row[0] is sort */
    hs_kdbench_row row[HS_KDBENCH_MAX];
} hs_kdbench;

/* Generates family with n triangles (seed 1) and measures every builder
 * with `repeat` (>= 1) builds and traces at w x h. HS_ERR_INPUT if the
 * scene has no view "near"; the generator's and builders' errors. */
hs_status hs_kdbench_run(const char *family, unsigned long long n, unsigned repeat, uint32_t w,
                         uint32_t h, hs_kdbench *out, hs_err *err);

/* One JSON object (and newline) for row m: bench ("kd"), family, n,
 * kd, build_s, mtri_per_s, c_sam, cost_per_ray, mrays_per_s_1thread,
 * nodes, repeat, res. */
void hs_kdbench_json(const hs_kdbench *b, int m, FILE *f);

#ifdef __cplusplus
}
#endif
#endif
