/* cli/cmd_sweep.c: `hiersah sweep n` (the paper's Figure 5),
 * `hiersah sweep v` (Figure 6), and the generic sweep (a grid of
 * configurations written as resumable JSON lines, or emitted as
 * independent jobs; cli/cmd_sweep_grid.c). The measurement is
 * analysis/sweep.h; this file parses, runs and prints. */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "analysis/leanrun.h"
#include "analysis/sweep.h"
#include "gridopts.h"
#include "kdopts.h"
#include "scenes/gen.h"

static void help(FILE *f) {
    fprintf(
        f,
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
        "Times come from hiersah-lean when it is next to this program.\n"
        "\nThe generic form (a grid of configurations, resumable, or as jobs):\n"
        "       hiersah sweep [FILE...] [--family LIST] [--n LIST] [--builders LIST] ... -o OUT\n"
        "(see `hiersah sweep --grid-help`).\n\n"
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
        "  --svg              write an SVG plot instead of PNG\n"
        "  --json             print the records (as in PREFIX.jsonl) instead of the table\n"
        "  --quiet            no progress meter\n\n%s",
        cli_kd_help);
}

typedef struct sweep_opts {
    hs_sweep_params p;
    cli_builder kd;
    const char *prefix, *res;
    int svg, timing_lines, json;
} sweep_opts;

static void parse(cli_args *a, sweep_opts *o) {
    hs_sweep_params *p = &o->p;
    const char *v;
    while (a->i < a->argc) {
        if (cli_flag(a, "--help") || cli_flag(a, "-h")) {
            help(stdout);
            exit(0);
        }
        if (cli_flag(a, "--svg")) {
            o->svg = 1;
            continue;
        }
        if (cli_flag(a, "--json")) {
            o->json = 1;
            continue;
        }
        if (cli_quiet_opt(a, &p->quiet)) continue;
        if (cli_flag(a, "--timing-lines")) {
            o->timing_lines = 1;
            continue;
        } /* internal */
        if (cli_opt(a, "--family", &p->family)) continue;
        if (cli_opt(a, "--view", &p->view)) continue;
        if (cli_opt(a, "-o", &o->prefix)) continue;
        if (cli_opt(a, "--res", &o->res)) continue;
        if (cli_opt(a, "--seed", &v)) {
            p->seed = cli_uint("--seed", v, 0, UINT64_MAX);
            continue;
        }
        if (cli_opt(a, "--base", &v)) {
            p->base = cli_uint("--base", v, 1, HS_HIER_MAX_PRIMS);
            continue;
        }
        if (cli_opt(a, "--max", &v)) {
            p->max_n = cli_uint("--max", v, 1, HS_HIER_MAX_PRIMS);
            continue;
        }
        if (cli_opt(a, "--n", &v)) {
            p->n = cli_uint("--n", v, 1, HS_HIER_MAX_PRIMS);
            continue;
        }
        if (cli_opt(a, "--points", &v)) {
            p->points = (unsigned)cli_uint("--points", v, 2, 100);
            continue;
        }
        if (cli_opt(a, "--threads", &v)) {
            p->threads = (unsigned)cli_uint("--threads", v, 1, 256);
            continue;
        }
        if (cli_builder_opt(a, &o->kd)) continue;
        cli_die(a, CLI_USAGE, "unknown argument '%s' (see --help)", a->argv[a->i]);
    }
    if (p->kind == HS_SWEEP_N && p->max_n <= p->base)
        cli_die(a, CLI_USAGE, "--max (%llu) must exceed --base (%llu)", p->max_n, p->base);
    if (!hs_gen_family_help(p->family)) cli_die(a, CLI_USAGE, "unknown family '%s'", p->family);
    cli_res(a, o->res, &p->w, &p->h);
    p->builder = o->kd.b;
    p->accel = o->kd.p;
    if (!o->prefix) o->prefix = p->kind == HS_SWEEP_V ? "out/sweep-v" : "out/sweep-n";
}

/* The scene's view, or one made from its bounds (cli_view; exits 2 when
 * there is none). */
static hs_status view_of(void *ctx, const hs_scene *s, const hs_hier *h, const char *name,
                         hs_view *out, hs_err *err) {
    (void)err;
    *out = *cli_view((const cli_args *)ctx, s, h, name);
    return HS_OK;
}

/* Times the same points with hiersah-lean: this command's arguments
 * without -o, plus --timing-lines (leanrun.h protocol). */
static void lean_times(const cli_args *a, hs_sweep *sw) {
    char **args = hs_xcalloc((size_t)a->argc + 2, sizeof(char *));
    int na = 0;
    for (int k = 0; k < a->argc; k++) {
        if (!strcmp(a->argv[k], "-o")) {
            k++;
            continue;
        }
        args[na++] = a->argv[k];
    }
    args[na++] = "--timing-lines";
    fprintf(stderr, "hiersah sweep: timing the same points with %s\n", hs_lean_path());
    double *b = hs_xcalloc(sw->m, sizeof(double)), *t = hs_xcalloc(sw->m, sizeof(double));
    hs_err err = {{0}};
    hs_status st = hs_lean_times(hs_lean_path(), args, sw->m, b, t, &err);
    hs_free(args);
    if (st != HS_OK) cli_die(a, CLI_INTERNAL, "the lean timing run failed: %s", err.msg);
    hs_sweep_set_times(sw, b, t);
    hs_free(b);
    hs_free(t);
}

/* The table and the fits. */
static void print_sweep(const hs_sweep *sw, const char *timing) {
    const hs_sweep_params *p = &sw->p;
    int over_v = p->kind == HS_SWEEP_V;
    const char *xn = hs_sweep_xname(p->kind);
    unsigned m = sw->m;
    printf("sweep %s: %s, %s%s, %ux%u rays, times from %s\n", xn, p->family, p->builder->name,
           p->accel.lazy ? " (lazy)" : "", p->w, p->h, timing);
    printf("%10s %10s %10s %14s %12s %10s %10s\n", "n", "v", "hit", "work",
           over_v ? "work/v" : "work/n", "build_s", "trace_s");
    for (unsigned i = 0; i < m; i++)
        printf("%10u %10llu %10llu %14.0f %12.2f %10.4f %10.4f\n", sw->pt[i].r.n,
               (unsigned long long)sw->pt[i].r.v, (unsigned long long)sw->pt[i].r.distinct_hit,
               sw->work[i], sw->work_per_x[i], sw->pt[i].build_s, sw->pt[i].trace_s);
    if (sw->ok_work)
        printf("fit work = %.4g + %.4g %s (r^2 %.4f)\n", sw->fit_work.a, sw->fit_work.b, xn,
               sw->fit_work.r2);
    if (sw->ok_power) printf("fit work ~ %s^%.3f (log-log)\n", xn, sw->fit_power.b);
    if (sw->ok_time)
        printf("fit time = %.4g + %.4g %s s (r^2 %.4f)\n", sw->fit_time.a, sw->fit_time.b, xn,
               sw->fit_time.r2);
    if (!over_v)
        printf("work per triangle: %.2f at n = %u, %.2f at n = %u (ratio %.3f); total work ratio "
               "%.3f\n",
               sw->work_per_x[0], sw->pt[0].r.n, sw->work_per_x[m - 1], sw->pt[m - 1].r.n,
               sw->work_per_x[m - 1] / sw->work_per_x[0], sw->work[m - 1] / sw->work[0]);
}

int cmd_sweep(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "sweep"};
    if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
        help(argc < 2 ? stderr : stdout);
        return argc < 2 ? CLI_USAGE : 0;
    }
    int over_v = !strcmp(argv[1], "v");
    if (!over_v && strcmp(argv[1], "n")) {
        struct stat sb;
        if (argv[1][0] == '-' || stat(argv[1], &sb) == 0) return cmd_sweep_grid(argc, argv);
        cli_die(&a, CLI_USAGE,
                "sweep what? 'n', 'v', or a grid (FILE... or --family ...), not '%s'", argv[1]);
    }
    a.i = 2;
    sweep_opts o;
    memset(&o, 0, sizeof o);
    o.res = "512x384";
    hs_sweep_params *p = &o.p;
    p->kind = over_v ? HS_SWEEP_V : HS_SWEEP_N;
    p->family = "courtyard";
    p->view = "near";
    p->base = 100000;
    p->max_n = 10000000;
    p->n = 500000;
    p->seed = 1;
    p->points = over_v ? 10 : 7;
    p->threads = 1;
    cli_builder_defaults(&o.kd);
    if (over_v) o.kd.p.lazy = 1;
    p->view_fn = view_of;
    p->view_ctx = &a;
    parse(&a, &o);
    hs_sweep sw;
    hs_err err = {{0}};
    hs_status st = hs_sweep_run(p, &sw, &err);
    if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
    if (o.timing_lines) {
        hs_sweep_emit_times(&sw, stdout);
        hs_sweep_free(&sw);
        return 0;
    }
    const char *timing = "this build";
    if (HS_ENABLE_COUNTERS && hs_lean_path()) {
        lean_times(&a, &sw);
        timing = "hiersah-lean";
    }
    char path[4096];
    snprintf(path, sizeof path, "%s.jsonl", o.prefix);
    if (hs_sweep_write_jsonl(&sw, path, &err) != HS_OK) cli_die(&a, CLI_USAGE, "%s", err.msg);
    if (o.json)
        hs_sweep_jsonl(&sw, stdout);
    else
        print_sweep(&sw, timing);
    snprintf(path, sizeof path, "%s.%s", o.prefix, o.svg ? "svg" : "png");
    if (hs_sweep_plot(&sw, path, &err) != HS_OK)
        fprintf(stderr, "hiersah sweep: warning: no plot: %s\n", err.msg);
    else if (!o.json)
        printf("wrote %s.jsonl and %s\n", o.prefix, path);
    hs_sweep_free(&sw);
    return 0;
}
