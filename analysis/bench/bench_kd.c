/* analysis/bench/bench_kd.c: issue 3's k-d benchmark, measured side by
 * side in one run on the lean build (counters compiled out).
 *
 * For each scene (courtyard, conference; n = 10^6 by default) and builder
 * (sort, sort-clip, scan, hier, hier-scan): best-of-R single-threaded build
 * time, Mtri/s, C_SAM (default SAH set), the measured ray cost of the near
 * view (nodes + triangles per primary ray, counted by the traversal even
 * in lean builds), and primary-ray throughput on one thread; then the
 * ratios against sort that the targets are stated in. One JSON line per
 * scene and builder on stdout, then a table.
 *
 * usage: bench_kd [--n N] [--repeat R] [--res WxH] [--family F]... */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/metrics.h"
#include "builders/kd_trace.h"
#include "builders/kdtree.h"
#include "scenes/gen.h"

typedef struct result {
    double build_s, csam, cost_ray, mrays;
    uint64_t nodes;
} result;

static void die(const char *what, const hs_err *e) {
    fprintf(stderr, "bench_kd: %s: %s\n", what, e->msg);
    exit(2);
}

int main(int argc, char **argv) {
    unsigned long long n = 1000000;
    int repeat = 3;
    unsigned w = 1024, h = 768;
    const char *fams[8];
    int nf = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--n") && i + 1 < argc) n = strtoull(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--res") && i + 1 < argc) {
            if (sscanf(argv[++i], "%ux%u", &w, &h) != 2) { fprintf(stderr, "bench_kd: bad --res\n"); return 2; }
        } else if (!strcmp(argv[i], "--family") && i + 1 < argc && nf < 8) fams[nf++] = argv[++i];
        else { fprintf(stderr, "usage: bench_kd [--n N] [--repeat R] [--res WxH] [--family F]...\n"); return 2; }
    }
    if (!nf) { fams[nf++] = "courtyard"; fams[nf++] = "conference"; }
    if (repeat < 1) repeat = 1;
    const hs_kd_method ms[] = {HS_KD_SORT, HS_KD_SORT_CLIP, HS_KD_SCAN, HS_KD_HIER, HS_KD_HIER_SCAN};
    const int nm = 5;
    result res[8][5];
    for (int f = 0; f < nf; f++) {
        hs_err err = {{0}};
        hs_scene *s;
        hs_gen_params gp = {fams[f], n, 1, 0, 0};
        if (hs_gen(&gp, &s, &err) != HS_OK) die(fams[f], &err);
        hs_hier *hi;
        if (hs_hier_from_scene(s, NULL, &hi, &err) != HS_OK) die(fams[f], &err);
        const hs_view *view = hs_scene_find_view(s, "near");
        if (!view) { fprintf(stderr, "bench_kd: %s has no near view\n", fams[f]); return 2; }
        for (int m = 0; m < nm; m++) {
            hs_kd_params p;
            hs_kd_params_default(&p, ms[m]);
            result *r = &res[f][m];
            r->build_s = INFINITY;
            hs_kd_tree *keep = NULL;
            for (int k = 0; k < repeat; k++) {
                hs_kd_tree *t;
                double t0 = hs_now();
                if (hs_kd_build(hi, &p, NULL, &t, &err) != HS_OK) die(hs_kd_method_name(ms[m]), &err);
                double dt = hs_now() - t0;
                if (dt < r->build_s) r->build_s = dt;
                if (keep) hs_kd_free(keep);
                keep = t;
            }
            hs_kd_cost c;
            if (hs_kd_cost_get(keep, &keep->params.sah, &c, &err) != HS_OK) die("cost", &err);
            r->csam = c.c_sam;
            r->nodes = keep->nodes;
            double best = 0;
            hs_trace_stats ts;
            for (int k = 0; k < repeat; k++) {
                if (hs_trace_view(keep, view, w, h, 1, NULL, NULL, NULL, &ts, &err) != HS_OK) die("trace", &err);
                if (ts.rays_per_s > best) best = ts.rays_per_s;
            }
            r->mrays = best / 1e6;
            r->cost_ray = ts.rays ? (double)(ts.nodes_visited + ts.tris_tested) / ts.rays : 0;
            printf("{\"bench\":\"kd\",\"family\":\"%s\",\"n\":%u,\"kd\":\"%s\",\"build_s\":%.6f,"
                   "\"mtri_per_s\":%.4f,\"c_sam\":%.6f,\"cost_per_ray\":%.4f,\"mrays_per_s_1thread\":%.4f,"
                   "\"nodes\":%llu,\"repeat\":%d,\"res\":\"%ux%u\"}\n",
                   fams[f], hi->ntris, hs_kd_method_name(ms[m]), r->build_s,
                   hi->ntris / r->build_s / 1e6, r->csam, r->cost_ray, r->mrays,
                   (unsigned long long)r->nodes, repeat, w, h);
            fflush(stdout);
            hs_kd_free(keep);
        }
        printf("\n%s, n = %u (best of %d, one thread, lean build)\n", fams[f], hi->ntris, repeat);
        printf("%-10s %9s %8s %9s %10s %9s %11s %10s %9s\n", "builder", "build s", "Mtri/s",
               "speedup", "C_SAM", "C_SAM/x", "cost/ray", "cost/x", "Mrays/s");
        for (int m = 0; m < nm; m++) {
            result *r = &res[f][m], *b = &res[f][0];
            printf("%-10s %9.3f %8.2f %8.2fx %10.3f %9.3f %11.2f %10.3f %9.2f\n",
                   hs_kd_method_name(ms[m]), r->build_s, hi->ntris / r->build_s / 1e6,
                   b->build_s / r->build_s, r->csam, r->csam / b->csam, r->cost_ray,
                   r->cost_ray / b->cost_ray, r->mrays);
        }
        printf("(speedup, C_SAM/x and cost/x are against sort)\n\n");
        hs_hier_free(hi);
        hs_scene_free(s);
    }
    return 0;
}
