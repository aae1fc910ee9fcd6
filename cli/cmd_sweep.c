/* cli/cmd_sweep.c: `hiersah sweep n` (the paper's Figure 5) and
 * `hiersah sweep v` (Figure 6). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/experiment.h"
#include "analysis/fit.h"
#include "analysis/plot.h"
#include "kdopts.h"
#include "lean.h"
#include "scenes/gen.h"
#include "scenes/outfile.h"

static void help(FILE *f) {
    fprintf(f,
            "usage: hiersah sweep n [--family F] [--base N] [--max N] [--points K] [--lazy]\n"
            "                       [--view V] [options] [-o PREFIX]\n"
            "       hiersah sweep v [--family F] [--n N] [--points K] [options] [-o PREFIX]\n"
            "\nsweep n (Figure 5): grows n by adding occluded geometry (sealed out of\n"
            "every view) to a base scene and builds with --kd (default hier-scan) at\n"
            "each size: counted work, work per triangle, time, and a fit work = a + b n.\n"
            "With --lazy the tree is built lazily by tracing --view (default near):\n"
            "v stays fixed while n grows, so the work should stay flat (Observation 3).\n"
            "\nsweep v (Figure 6): lazy build (default hier-scan) as v grows by moving\n"
            "the camera from the near view to the far view in K steps: v, hits, work,\n"
            "time, and a fit work = a + b v.\n"
            "\nBoth write PREFIX.jsonl (one record per point) and PREFIX.png (or .svg\n"
            "with --svg) plotting work and time, and print a table and the fit.\n"
            "Times come from hiersah-lean when it is next to this program.\n\n"
            "  --family F         base scene family (default courtyard)\n"
            "  --seed S           seed (default 1)\n"
            "  --base N           sweep n: base scene triangles (default 100k)\n"
            "  --max N            sweep n: largest total n (default 10M)\n"
            "  --n N              sweep v: scene triangles (default 500k)\n"
            "  --points K         number of points (default 7 for n, 10 for v)\n"
            "  --view V           sweep n --lazy: view to trace (default near)\n"
            "  --res WxH          rays per point (default 512x384)\n"
            "  --threads T        tracing threads (default 1)\n"
            "  -o PREFIX          output prefix (default out/sweep-n or out/sweep-v)\n"
            "  --svg              write an SVG plot instead of PNG\n\n%s",
            cli_kd_help);
}

typedef struct point {
    double x;       /* n or v */
    hs_run r;
    double build_s, trace_s;
} point;

/* Lerp of two views (t in [0,1]). */
static hs_view lerp_view(const hs_view *a, const hs_view *b, double t) {
    hs_view v = *a;
    for (int k = 0; k < 3; k++) {
        v.eye[k] = a->eye[k] + t * (b->eye[k] - a->eye[k]);
        v.target[k] = a->target[k] + t * (b->target[k] - a->target[k]);
        v.up[k] = a->up[k] + t * (b->up[k] - a->up[k]);
    }
    v.fov_y = a->fov_y + t * (b->fov_y - a->fov_y);
    return v;
}

int cmd_sweep(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "sweep"};
    if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
        help(argc < 2 ? stderr : stdout);
        return argc < 2 ? CLI_USAGE : 0;
    }
    int over_v = !strcmp(argv[1], "v");
    if (!over_v && strcmp(argv[1], "n")) cli_die(&a, CLI_USAGE, "sweep what? 'n' or 'v', not '%s'", argv[1]);
    a.i = 2;
    const char *family = "courtyard", *view = "near", *prefix = NULL, *v, *res = "512x384";
    unsigned long long base = 100000, maxn = 10000000, nv = 500000, seed = 1;
    unsigned points = over_v ? 10 : 7, threads = 1;
    int svg = 0, timing_lines = 0;
    hs_kd_params p;
    cli_kd_defaults(&p);
    if (over_v) p.lazy = 1;
    while (a.i < argc) {
        if (cli_flag(&a, "--help") || cli_flag(&a, "-h")) { help(stdout); return 0; }
        if (cli_flag(&a, "--svg")) { svg = 1; continue; }
        if (cli_flag(&a, "--timing-lines")) { timing_lines = 1; continue; } /* internal */
        if (cli_opt(&a, "--family", &family)) continue;
        if (cli_opt(&a, "--view", &view)) continue;
        if (cli_opt(&a, "-o", &prefix)) continue;
        if (cli_opt(&a, "--res", &res)) continue;
        if (cli_opt(&a, "--seed", &v)) { seed = cli_uint("--seed", v, 0, UINT64_MAX); continue; }
        if (cli_opt(&a, "--base", &v)) { base = cli_uint("--base", v, 1, HS_HIER_MAX_PRIMS); continue; }
        if (cli_opt(&a, "--max", &v)) { maxn = cli_uint("--max", v, 1, HS_HIER_MAX_PRIMS); continue; }
        if (cli_opt(&a, "--n", &v)) { nv = cli_uint("--n", v, 1, HS_HIER_MAX_PRIMS); continue; }
        if (cli_opt(&a, "--points", &v)) { points = (unsigned)cli_uint("--points", v, 2, 100); continue; }
        if (cli_opt(&a, "--threads", &v)) { threads = (unsigned)cli_uint("--threads", v, 1, 256); continue; }
        if (cli_kd_opt(&a, &p)) continue;
        cli_die(&a, CLI_USAGE, "unknown argument '%s' (see --help)", argv[a.i]);
    }
    if (!over_v && maxn <= base) cli_die(&a, CLI_USAGE, "--max (%llu) must exceed --base (%llu)", maxn, base);
    if (!hs_gen_family_help(family)) cli_die(&a, CLI_USAGE, "unknown family '%s'", family);
    uint32_t w, hh;
    cli_res(&a, res, &w, &hh);
    if (!prefix) prefix = over_v ? "out/sweep-v" : "out/sweep-n";
    point *pt = hs_xcalloc(points, sizeof(point));
    hs_scene *s = NULL;
    hs_hier *h = NULL;
    hs_view v0, v1;
    memset(&v0, 0, sizeof v0);
    memset(&v1, 0, sizeof v1);
    for (unsigned i = 0; i < points; i++) {
        cli_scene_src src;
        memset(&src, 0, sizeof src);
        src.family = family;
        src.seed = seed;
        if (over_v) {
            src.n = nv;
        } else {
            double f = (double)i / (points - 1);
            unsigned long long total = (unsigned long long)llround(base * pow((double)maxn / base, f));
            src.n = base;
            src.occluded = total > base ? total - base : 0;
            if (src.occluded && src.occluded < HS_GEN_OCCLUDED_MIN) src.occluded = HS_GEN_OCCLUDED_MIN;
        }
        if (!s || !over_v) {
            hs_hier_free(h);
            hs_scene_free(s);
            s = cli_scene_load(&a, &src, &h);
            v0 = *cli_view(&a, s, h, over_v ? "near" : view);
            if (over_v) v1 = *cli_view(&a, s, h, "far");
        }
        hs_view cam = over_v ? lerp_view(&v0, &v1, (double)i / (points - 1)) : v0;
        hs_err err = {{0}};
        hs_status st = hs_run_config(h, &p, &cam, w, hh, threads, &pt[i].r, &err);
        if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
        pt[i].x = over_v ? (double)pt[i].r.v : (double)h->ntris;
        pt[i].build_s = pt[i].r.build_s;
        pt[i].trace_s = pt[i].r.trace_s;
        if (timing_lines) printf("T %u %.9f %.9f\n", i, pt[i].build_s, pt[i].trace_s);
        hs_progress("sweep", (double)(i + 1) / points);
    }
    hs_progress_done();
    hs_hier_free(h);
    hs_scene_free(s);
    if (timing_lines) {
        hs_free(pt);
        return 0;
    }
    const char *timing = "this build";
    if (HS_ENABLE_COUNTERS && cli_lean_path()) {
        /* Same sweep, lean: times only. */
        char **args = hs_xcalloc((size_t)argc + 2, sizeof(char *));
        int na = 0;
        for (int k = 0; k < argc; k++) {
            if (!strcmp(argv[k], "-o")) { k++; continue; }
            args[na++] = argv[k];
        }
        args[na++] = "--timing-lines";
        fprintf(stderr, "hiersah sweep: timing the same points with %s\n", cli_lean_path());
        char *out = cli_lean_run(args);
        hs_free(args);
        if (!out) cli_die(&a, CLI_INTERNAL, "the lean timing run failed");
        unsigned got = 0;
        for (char *line = strtok(out, "\n"); line; line = strtok(NULL, "\n")) {
            unsigned i;
            double b, t;
            if (sscanf(line, "T %u %lf %lf", &i, &b, &t) == 3 && i < points) {
                pt[i].build_s = b;
                pt[i].trace_s = t;
                got++;
            }
        }
        free(out);
        if (got != points) cli_die(&a, CLI_INTERNAL, "the lean run gave %u of %u points", got, points);
        timing = "hiersah-lean";
    }
    /* Records, fit, table, plot. */
    char path[4096];
    snprintf(path, sizeof path, "%s.jsonl", prefix);
    hs_outfile jo;
    hs_err jerr;
    if (hs_outfile_open(&jo, path, &jerr) != HS_OK) cli_die(&a, CLI_USAGE, "%s", jerr.msg);
    FILE *jf = jo.fp;
    double *xs = hs_xmalloc(points * sizeof(double)), *ws = hs_xmalloc(points * sizeof(double)),
           *ts = hs_xmalloc(points * sizeof(double)), *wpx = hs_xmalloc(points * sizeof(double));
    for (unsigned i = 0; i < points; i++) {
        xs[i] = pt[i].x;
        ws[i] = (double)hs_counters_work(&pt[i].r.build);
        ts[i] = pt[i].build_s;
        wpx[i] = over_v ? ws[i] / (xs[i] > 0 ? xs[i] : 1) : ws[i] / pt[i].r.n;
        fprintf(jf, "{\"sweep\":\"%s\",\"family\":\"%s\",\"kd\":\"%s\",\"lazy\":%d,\"point\":%u,"
                    "\"x\":%.0f,\"lean_build_s\":%.6f,\"lean_trace_s\":%.6f,\"run\":",
                over_v ? "v" : "n", family, hs_kd_method_name(p.method), p.lazy, i, xs[i],
                pt[i].build_s, pt[i].trace_s);
        hs_run_json(&pt[i].r, jf);
        fprintf(jf, "}\n");
    }
    if (hs_outfile_commit(&jo, &jerr) != HS_OK) cli_die(&a, CLI_USAGE, "%s", jerr.msg);
    hs_fit fw, ft, fp;
    int okw = hs_fit_linear(xs, ws, points, &fw), okt = hs_fit_linear(xs, ts, points, &ft);
    int okp = hs_fit_power(xs, ws, points, &fp);
    const char *xn = over_v ? "v" : "n";
    printf("sweep %s: %s, %s%s, %ux%u rays, times from %s\n", xn, family, hs_kd_method_name(p.method),
           p.lazy ? " (lazy)" : "", w, hh, timing);
    printf("%10s %10s %10s %14s %12s %10s %10s\n", "n", "v", "hit", "work", over_v ? "work/v" : "work/n",
           "build_s", "trace_s");
    for (unsigned i = 0; i < points; i++)
        printf("%10u %10llu %10llu %14.0f %12.2f %10.4f %10.4f\n", pt[i].r.n,
               (unsigned long long)pt[i].r.v, (unsigned long long)pt[i].r.distinct_hit, ws[i], wpx[i],
               pt[i].build_s, pt[i].trace_s);
    if (okw)
        printf("fit work = %.4g + %.4g %s (r^2 %.4f)\n", fw.a, fw.b, xn, fw.r2);
    if (okp) printf("fit work ~ %s^%.3f (log-log)\n", xn, fp.b);
    if (okt) printf("fit time = %.4g + %.4g %s s (r^2 %.4f)\n", ft.a, ft.b, xn, ft.r2);
    if (!over_v)
        printf("work per triangle: %.2f at n = %u, %.2f at n = %u (ratio %.3f); total work ratio %.3f\n",
               wpx[0], pt[0].r.n, wpx[points - 1], pt[points - 1].r.n, wpx[points - 1] / wpx[0],
               ws[points - 1] / ws[0]);
    hs_plot_series se[2] = {{"counted work", xs, ws, points, okw, fw.a, fw.b, 0},
                            {"build time (s)", xs, ts, points, 0, 0, 0, 1}};
    char title[256];
    snprintf(title, sizeof title, "sweep %s: %s %s%s", xn, family, hs_kd_method_name(p.method),
             p.lazy ? " (lazy)" : "");
    hs_plot pl = {title, over_v ? "v (distinct primitives referenced)" : "n (triangles)", "work",
                  "build time (s)", 0, 0, se, 2};
    snprintf(path, sizeof path, "%s.%s", prefix, svg ? "svg" : "png");
    hs_err err = {{0}};
    if (hs_plot_write(&pl, path, &err) != HS_OK)
        fprintf(stderr, "hiersah sweep: warning: no plot: %s\n", err.msg);
    else
        printf("wrote %s.jsonl and %s\n", prefix, path);
    hs_free(xs);
    hs_free(ws);
    hs_free(ts);
    hs_free(wpx);
    hs_free(pt);
    return 0;
}
