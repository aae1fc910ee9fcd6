/* analysis/kdbench.h: the k-d benchmark of analysis/bench/bench_kd.c as a
 * measurement: for one generated scene, every k-d builder (sort,
 * sort-clip, scan, hier, hier-scan) built eagerly, single-threaded: the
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

#include "builders/kdtree.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { HS_KDBENCH_METHODS = 5 };
/* The builders, sort first (the ratios are against it). */
extern const hs_kd_method hs_kdbench_methods[HS_KDBENCH_METHODS];

typedef struct hs_kdbench_row {
    double build_s;   /* fastest of `repeat` builds */
    double csam;      /* C_SAM, tree's SAH set */
    double cost_ray;  /* (nodes visited + triangles tested) / rays */
    double mrays;     /* best of `repeat` traces, 10^6 rays/s, 1 thread */
    uint64_t nodes;
} hs_kdbench_row;

typedef struct hs_kdbench {
    const char *family;
    uint32_t ntris;
    unsigned repeat;
    uint32_t w, h;
    hs_kdbench_row row[HS_KDBENCH_METHODS];
} hs_kdbench;

/* Generates family with n triangles (seed 1) and measures every builder
 * with `repeat` (>= 1) builds and traces at w x h. HS_ERR_INPUT if the
 * scene has no view "near"; the generator's and builders' errors. */
hs_status hs_kdbench_run(const char *family, unsigned long long n, unsigned repeat, uint32_t w,
                         uint32_t h, hs_kdbench *out, hs_err *err);

/* One JSON object (and newline) for builder m: bench ("kd"), family, n,
 * kd, build_s, mtri_per_s, c_sam, cost_per_ray, mrays_per_s_1thread,
 * nodes, repeat, res. */
void hs_kdbench_json(const hs_kdbench *b, int m, FILE *f);

#ifdef __cplusplus
}
#endif
#endif
