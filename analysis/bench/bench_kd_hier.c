/* tests/bench_kd_hier.c: timing program for the k-d methods (not a test).
 *
 *   bench_kd_hier [--scene FAMILY|tl-courtyard|tl-conference|tl-soup] [--n N]
 *                 [--seed S] [--mesh-group K] [--reps R] [--a A] [--samples S]
 *                 [--dig D] [--order fifo|area] [--resort] [--no-faces]
 *                 [--lazy-root] [--no-net] [method...]
 *
 * Makes a scene of about N triangles (default 10^6): a generated family
 * (scenes/gen.h: courtyard, conference, ...; default courtyard) or one of
 * the hand-made scenes of tests/kd_testlib.h (tl-*); its hierarchy with
 * --mesh-group K (default 0: off); then builds each method (default: sort
 * scan hier hier-scan) R
 * times (default 3), and prints one line per method: best wall time, best
 * thread CPU time, Mtri/s (from the CPU time), C_SAM, nodes, leaves, references per primitive, depth, and, when
 * counters are compiled in, work figures and cut statistics. Use a lean
 * Release build (-DHS_COUNTERS=OFF) for the times; a counters build for the
 * work figures. --resort turns off the sorted-order lever of hier (for
 * before/after numbers); --no-faces the evaluators' face candidates (as
 * the sort method has none, for like-for-like trees). --no-net turns off
 * the hier methods' safety net (builders/kd_hier.c; the "before" of it).
 * --lazy-root builds lazily and expands only the root. */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <time.h>

#include <stdio.h>
#include "kd_testlib.h"
#include "builders/kd_build.h"
#include "builders/kd_hier.h"
#include "builders/sah_eval.h"
#include "scenes/gen.h"

/* Thread CPU seconds: less disturbed than wall time by other processes
 * sharing the cores. */
static double cpu_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Long (about 140 lines) on purpose: a timing program read top to bottom
 * (options, scene, rounds over the methods, the table). */
int main(int argc, char **argv) {
    const char *scene = "courtyard";
    uint64_t n = 1000000, seed = 1;
    uint32_t group = 0;
    int reps = 3, resort = 0, lazy_root = 0;
    hs_kd_params base;
    hs_kd_params_default(&base, HS_KD_HIER);
    hs_kd_opts opts;
    hs__kd_opts_default(&opts);
    const char *methods[8];
    int nm = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--scene") && i + 1 < argc)
            scene = argv[++i];
        else if (!strcmp(a, "--n") && i + 1 < argc)
            n = strtoull(argv[++i], NULL, 10);
        else if (!strcmp(a, "--reps") && i + 1 < argc)
            reps = atoi(argv[++i]);
        else if (!strcmp(a, "--seed") && i + 1 < argc)
            seed = strtoull(argv[++i], NULL, 10);
        else if (!strcmp(a, "--mesh-group") && i + 1 < argc)
            group = (uint32_t)atoi(argv[++i]);
        else if (!strcmp(a, "--a") && i + 1 < argc)
            base.a = (unsigned)atoi(argv[++i]);
        else if (!strcmp(a, "--samples") && i + 1 < argc)
            base.scan_samples = (unsigned)atoi(argv[++i]);
        else if (!strcmp(a, "--dig") && i + 1 < argc)
            base.dig = (unsigned)atoi(argv[++i]);
        else if (!strcmp(a, "--order") && i + 1 < argc)
            base.order = !strcmp(argv[++i], "area") ? HS_REFINE_AREA : HS_REFINE_FIFO;
        else if (!strcmp(a, "--resort"))
            resort = 1;
        else if (!strcmp(a, "--no-faces"))
            opts.faces = 0;
        else if (!strcmp(a, "--lazy-root"))
            lazy_root = 1;
        else if (!strcmp(a, "--no-net"))
            opts.net = 0;
        else if (a[0] != '-' && nm < 8)
            methods[nm++] = a;
        else {
            fprintf(stderr, "usage: see tests/bench_kd_hier.c\n");
            return 2;
        }
    }
    if (!nm) {
        methods[nm++] = "sort";
        methods[nm++] = "scan";
        methods[nm++] = "hier";
        methods[nm++] = "hier-scan";
    }
    hs_scene *s = NULL;
    if (!strcmp(scene, "tl-courtyard")) {
        int r = 11, g = (int)ceil(sqrt((double)n / (12.0 * r * r)));
        s = tl_courtyard(g, g, r, seed);
    } else if (!strcmp(scene, "tl-conference")) {
        int t = (int)ceil((double)n / 1920.0);
        s = tl_conference(t, 6, 6, seed);
    } else if (!strcmp(scene, "tl-soup")) {
        s = tl_soup((uint32_t)n, 1, 0, 100.0 / cbrt((double)n), seed);
    } else {
        hs_gen_params gp;
        memset(&gp, 0, sizeof gp);
        gp.family = scene;
        gp.n = n;
        gp.seed = seed;
        hs_err err;
        if (hs_gen(&gp, &s, &err) != HS_OK) {
            fprintf(stderr, "gen %s: %s\n", scene, err.msg);
            return 2;
        }
    }
    hs_hier *h = tl_hier(s, group);
    hs_scene_free(s);
    if (!h) return 1;
    printf("# scene %s (seed %llu, mesh-group %u): %u triangles, %u hierarchy nodes, F_I %u, "
           "counters %s\n",
           scene, (unsigned long long)seed, group, h->ntris, h->nnodes, h->fanout_max,
           HS_ENABLE_COUNTERS ? "on" : "off");
    hs_kd_hier_audit audit;
    memset(&audit, 0, sizeof audit);
    audit.resort = resort;
    if (resort) opts.audit = &audit;
    /* Rounds over the methods, so that a load change on a shared machine
     * hits every method alike; each keeps its best time. */
    hs_kd_params p[8];
    double best[8], best_cpu[8];
    hs_counters cnt[8];
    int failed[8];
    for (int mi = 0; mi < nm; mi++) {
        p[mi] = base;
        if (!hs_kd_method_parse(methods[mi], &p[mi].method)) {
            fprintf(stderr, "unknown method %s\n", methods[mi]);
            return 2;
        }
        p[mi].lazy = lazy_root;
        best[mi] = best_cpu[mi] = 1e30;
        failed[mi] = 0;
    }
    for (int r = 0; r < reps; r++) {
        for (int mi = 0; mi < nm; mi++) {
            if (failed[mi]) continue;
            hs_counters c;
            memset(&c, 0, sizeof c);
            hs_kd_tree *t = NULL;
            hs_err err;
            double t0 = hs_now(), c0 = cpu_now();
            hs_status st = hs__kd_build_opts(h, &p[mi], &opts, NULL, &c, &t, &err);
            if (st == HS_OK && lazy_root) hs_kd_expand(t, t->root, &c);
            double dt = hs_now() - t0, dc = cpu_now() - c0;
            if (st != HS_OK) {
                printf("%-10s failed: %s\n", methods[mi], err.msg);
                failed[mi] = 1;
                continue;
            }
            if (dc < best_cpu[mi]) best_cpu[mi] = dc;
            if (dt < best[mi]) best[mi] = dt;
            cnt[mi] = c;
            if (r + 1 == reps) {
                printf("%-10s n %u time %.3f s (cpu %.3f s)  %.2f Mtri/s  C_SAM %.2f  nodes %llu "
                       "leaves %llu refs/prim %.2f depth %llu",
                       methods[mi], h->ntris, best[mi], best_cpu[mi], h->ntris / best_cpu[mi] / 1e6,
                       lazy_root ? 0 : tl_csam(t), (unsigned long long)t->nodes,
                       (unsigned long long)t->leaves, (double)t->refs / (h->ntris ? h->ntris : 1),
                       (unsigned long long)t->depth_max);
                if (HS_ENABLE_COUNTERS)
                    printf("  work %llu cand %llu sort_work %llu sift %llu refine %llu touched "
                           "%llu cut_max %llu cut_mean %.1f allowance %llu fallbacks %llu cut_over "
                           "%llu",
                           (unsigned long long)hs_counters_work(&c),
                           (unsigned long long)c.candidates, (unsigned long long)c.sort_work,
                           (unsigned long long)c.sift, (unsigned long long)c.refinements,
                           (unsigned long long)c.prims_touched, (unsigned long long)c.cut_max,
                           c.cut_nodes ? (double)c.cut_sum / c.cut_nodes : 0.0,
                           (unsigned long long)c.allowance, (unsigned long long)c.fallbacks,
                           (unsigned long long)c.cut_over);
                printf("\n");
                fflush(stdout);
            }
            hs_kd_free(t);
        }
    }
    if (nm >= 2 && !failed[0])
        for (int mi = 1; mi < nm; mi++)
            if (!failed[mi])
                printf("# %s / %s: %.2fx (cpu)\n", methods[0], methods[mi],
                       best_cpu[0] / best_cpu[mi]);
    (void)cnt;
    hs_hier_free(h);
    return 0;
}
