/* analysis/bench/bench_kd.c: the k-d benchmark, measured side by
 * side in one run on the lean build (counters compiled out).
 *
 * For each scene (courtyard, conference; n = 10^6 by default) and
 * registered k-d SAH builder (hs_kdbench_builders: sort, sort-clip, scan,
 * hier, hier-scan): best-of-R single-threaded build
 * time, Mtri/s, C_SAM (default SAH set), the measured ray cost of the near
 * view (nodes + triangles per primary ray, counted by the traversal even
 * in lean builds), and primary-ray throughput on one thread; then the
 * ratios against sort that the targets are stated in. One JSON line per
 * scene and builder on stdout, then a table. The measurement is
 * analysis/kdbench.h; this program parses, runs and prints.
 *
 * usage: bench_kd [--n N] [--repeat R] [--res WxH] [--family F]... */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/kdbench.h"

static void print_table(const hs_kdbench *b) {
    printf("\n%s, n = %u (best of %u, one thread, lean build)\n", b->family, b->ntris, b->repeat);
    printf("%-10s %9s %8s %9s %10s %9s %11s %10s %9s\n", "builder", "build s", "Mtri/s", "speedup",
           "C_SAM", "C_SAM/x", "cost/ray", "cost/x", "Mrays/s");
    for (unsigned m = 0; m < b->nrows; m++) {
        const hs_kdbench_row *r = &b->row[m], *s = &b->row[0];
        printf("%-10s %9.3f %8.2f %8.2fx %10.3f %9.3f %11.2f %10.3f %9.2f\n", r->builder->name,
               r->build_s, b->ntris / r->build_s / 1e6, s->build_s / r->build_s, r->csam,
               r->csam / s->csam, r->cost_ray, r->cost_ray / s->cost_ray, r->mrays);
    }
    printf("(speedup, C_SAM/x and cost/x are against sort)\n\n");
}

int main(int argc, char **argv) {
    unsigned long long n = 1000000;
    int repeat = 3;
    unsigned w = 1024, h = 768;
    const char *fams[8];
    int nf = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--n") && i + 1 < argc)
            n = strtoull(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "--repeat") && i + 1 < argc)
            repeat = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--res") && i + 1 < argc) {
            if (sscanf(argv[++i], "%ux%u", &w, &h) != 2) {
                fprintf(stderr, "bench_kd: bad --res\n");
                return 2;
            }
        } else if (!strcmp(argv[i], "--family") && i + 1 < argc && nf < 8)
            fams[nf++] = argv[++i];
        else {
            fprintf(stderr, "usage: bench_kd [--n N] [--repeat R] [--res WxH] [--family F]...\n");
            return 2;
        }
    }
    if (!nf) {
        fams[nf++] = "courtyard";
        fams[nf++] = "conference";
    }
    if (repeat < 1) repeat = 1;
    for (int f = 0; f < nf; f++) {
        hs_kdbench b;
        hs_err err = {{0}};
        if (hs_kdbench_run(fams[f], n, (unsigned)repeat, w, h, &b, &err) != HS_OK) {
            fprintf(stderr, "bench_kd: %s\n", err.msg);
            return 2;
        }
        for (unsigned m = 0; m < b.nrows; m++) hs_kdbench_json(&b, (int)m, stdout);
        print_table(&b);
        fflush(stdout);
    }
    return 0;
}
