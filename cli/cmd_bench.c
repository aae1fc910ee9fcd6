/* cli/cmd_bench.c: `hiersah bench FAMILY|FILE`: every registered builder
 * (k-d trees and BVHs) on one scene side by side in one run, and with
 * --peer embree Embree on the same triangles. The measurement is
 * analysis/bench_run.h; this file parses, runs and prints. Times come from
 * hiersah-lean run as a child process (analysis/leanrun.h: one T line per
 * row), counts from this build. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "analysis/bench_run.h"
#include "analysis/leanrun.h"
#include "kdopts.h"
#include "scenes/gen.h"

static void help(FILE *f) {
    fprintf(f, "usage: hiersah bench FAMILY|FILE [--n N] [--builders a,b,...] [--repeat R]\n"
               "                     [--view near|far|NAME] [--res WxH] [--peer embree]\n"
               "                     [--json] [--quiet]\n"
               "\nBuilds every registered builder (k-d trees and BVHs; `hiersah --help` lists\n"
               "them) on one scene, one after another in one run, on one thread: the\n"
               "fastest of R builds, the counted work, C_SAM and q (default SAH set), nodes,\n"
               "references per triangle, nodes + triangles per ray and the rays/s of the\n"
               "view's primary rays (first hit, fastest of R traces). Times come from\n"
               "hiersah-lean (counters compiled out), run as a child process; work figures\n"
               "from this build. Lazy builders are built eagerly.\n"
               "With --peer embree (when built with Embree 3, libembree-dev), Embree on\n"
               "the same triangles in the same process, one thread: rtcCommitScene at\n"
               "low/medium/high (flat; and two-level: one scene per distinct mesh plus\n"
               "instances), and rtcBuildBVH low/medium/high with our SAH constants, whose\n"
               "C_SAM our metric computes; then the build-time, rays/s and C_SAM ratios of\n"
               "every builder against every Embree row.\n\n"
               "  FAMILY|FILE        a generated family (`hiersah gen --help`) or a glTF file\n"
               "  --n N              triangles of a family (default 1M)\n"
               "  --seed S           generator seed (default 1)\n"
               "  --mesh-group K     group mesh triangles into hierarchy nodes of K\n"
               "  --builders a,b     only these builders, in this order (default: all)\n"
               "  --repeat R         fastest of R builds and traces (default 3)\n"
               "  --view V           near (default) | far | a view name of the scene\n"
               "  --res WxH          image size of the traced view (default 1024x768)\n"
               "  --peer embree      add the Embree rows and the ratios\n"
               "  --json             one JSON object per row instead of the table\n"
               "  --quiet            no progress lines on stderr\n");
}

typedef struct bench_opts {
    cli_scene_src src;
    const char *builders, *view, *peer;
    unsigned repeat;
    uint32_t w, h;
    int json, quiet, timing_lines;
} bench_opts;

static void parse(cli_args *a, bench_opts *o) {
    const char *v;
    while (a->i < a->argc) {
        if (cli_flag(a, "--help") || cli_flag(a, "-h")) {
            help(stdout);
            exit(0);
        }
        if (cli_flag(a, "--json")) {
            o->json = 1;
            continue;
        }
        if (cli_quiet_opt(a, &o->quiet)) continue;
        if (cli_flag(a, "--timing-lines")) { /* internal: the lean child */
            o->timing_lines = 1;
            continue;
        }
        if (cli_opt(a, "--builders", &o->builders)) continue;
        if (cli_opt(a, "--view", &o->view)) continue;
        if (cli_opt(a, "--peer", &o->peer)) {
            if (strcmp(o->peer, "embree"))
                cli_die(a, CLI_USAGE, "--peer: unknown peer '%s' (the one peer is embree)",
                        o->peer);
            continue;
        }
        if (cli_opt(a, "--repeat", &v)) {
            o->repeat = (unsigned)cli_uint("--repeat", v, 1, 100);
            continue;
        }
        if (cli_opt(a, "--res", &v)) {
            cli_res(a, v, &o->w, &o->h);
            continue;
        }
        if (cli_scene_opt(a, &o->src)) continue;
        const char *arg = a->argv[a->i];
        if (arg[0] == '-') cli_die(a, CLI_USAGE, "unknown option '%s' (see --help)", arg);
        if (o->src.file || o->src.family)
            cli_die(a, CLI_USAGE, "more than one scene given ('%s')", arg);
        if (hs_gen_family_help(arg))
            o->src.family = arg;
        else
            o->src.file = arg;
        a->i++;
    }
    if (!o->src.file && !o->src.family)
        cli_die(a, CLI_USAGE, "no scene: give a FAMILY or a FILE (see --help)");
    if (o->src.family && !o->src.n) o->src.n = 1000000;
}

/* Times of every row from hiersah-lean: the same arguments plus
 * --timing-lines. */
static void lean_times(const cli_args *a, hs_bench *b) {
    char **args = hs_xcalloc((size_t)a->argc + 2, sizeof *args);
    int na = 0;
    args[na++] = "bench";
    args[na++] = "--timing-lines";
    for (int i = 1; i < a->argc; i++) args[na++] = a->argv[i];
    args[na] = NULL;
    double bs[HS_BENCH_MAX_ROWS], ts[HS_BENCH_MAX_ROWS];
    hs_err err = {{0}};
    hs_status st = hs_lean_times(hs_lean_path(), args, b->nrows, bs, ts, &err);
    free(args);
    if (st != HS_OK) cli_die(a, CLI_INTERNAL, "the lean timing run failed: %s", err.msg);
    hs_bench_times_set(b, bs, ts);
}

static void num(double x, int width, int prec) {
    if (isfinite(x))
        printf(" %*.*f", width, prec, x);
    else
        printf(" %*s", width, "-");
}

static void print_table(const hs_bench *b, const char *what, const hs_hier *h, const hs_view *view,
                        const char *timing) {
    printf("bench: %s, n = %u triangles (input hierarchy: %u nodes, F_I %u)\n", what, b->ntris,
           h->nnodes, h->fanout_max);
    printf("view %s at %ux%u, first hit; fastest of %u builds and traces, one thread\n", view->name,
           b->w, b->h, b->repeat);
    printf("times: %s; work, C_SAM, q: counted (SAH set %s: C_I %g, K_I %g)\n\n", timing,
           b->sah.name, b->sah.c_i, b->sah.k_i);
    printf("%-19s %-4s %8s %7s %12s %11s %6s %9s %7s %8s %8s %9s\n", "row", "str", "build s",
           "Mtri/s", "work", "C_SAM", "q", "nodes", "refs/n", "cost/ray", "Mrays/s", "hits");
    for (unsigned i = 0; i < b->nrows; i++) {
        const hs_bench_row *r = &b->row[i];
        if (i == b->nours) printf("\n");
        printf("%-19s %-4s", r->name, r->structure);
        num(r->build_s, 8, 3);
        num(b->ntris / r->build_s / 1e6, 7, 2);
        if (r->counted)
            printf(" %12llu", (unsigned long long)hs_counters_work(&r->ctr));
        else
            printf(" %12s", "-");
        num(r->c_sam, 11, 3);
        num(r->q, 6, 4);
        if (r->nodes)
            printf(" %9llu %7.3f", (unsigned long long)r->nodes, (double)r->refs / b->ntris);
        else
            printf(" %9s %7s", "-", "-");
        num(r->cost_ray, 8, 2);
        num(hs_bench_mrays(b, i), 8, 2);
        if (r->traced)
            printf(" %9llu\n", (unsigned long long)r->hits);
        else
            printf(" %9s\n", "-");
    }
}

/* One matrix of ratios: our rows against the peer rows that have the
 * figure. which: 0 speedup (peer build s / ours), 1 rays/s ratio (ours /
 * peer's), 2 C_SAM ratio (ours / peer's). */
static void print_ratio_matrix(const hs_bench *b, int which, const char *title) {
    printf("\n%s\n%-19s", title, "");
    for (unsigned k = b->nours; k < b->nrows; k++) {
        const hs_bench_row *p = &b->row[k];
        if ((which == 1 && !p->traced) || (which == 2 && !isfinite(p->c_sam))) continue;
        printf(" %*s", which == 0 ? 11 : 12, p->name + strlen("embree-"));
    }
    printf("\n");
    for (unsigned i = 0; i < b->nours; i++) {
        const hs_bench_row *r = &b->row[i];
        printf("%-19s", r->name);
        for (unsigned k = b->nours; k < b->nrows; k++) {
            const hs_bench_row *p = &b->row[k];
            if ((which == 1 && !p->traced) || (which == 2 && !isfinite(p->c_sam))) continue;
            double x = which == 0   ? p->build_s / r->build_s
                       : which == 1 ? hs_bench_mrays(b, i) / hs_bench_mrays(b, k)
                                    : r->c_sam / p->c_sam;
            if (isfinite(x))
                printf(" %*.3gx", which == 0 ? 10 : 11, x);
            else
                printf(" %*s", which == 0 ? 11 : 12, "-");
        }
        printf("\n");
    }
}

int cmd_bench(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "bench"};
    bench_opts o;
    memset(&o, 0, sizeof o);
    o.view = "near";
    o.repeat = 3;
    o.w = 1024;
    o.h = 768;
    parse(&a, &o);
    static hs_bench b;
    hs_err err = {{0}};
    /* Rows first: a bad --builders or a missing peer is told before a
     * 10^6-triangle scene is made. */
    hs_status st = hs_bench_init(&b, o.builders, o.peer != NULL, o.w, o.h, o.repeat, &err);
    if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
    hs_hier *h = NULL;
    hs_scene *s = cli_scene_load(&a, &o.src, &h);
    hs_view view = *cli_view(&a, s, h, o.view);
    FILE *progress = !o.quiet && isatty(2) ? stderr : NULL;
    if (o.timing_lines) {
        st = hs_bench_time(&b, s, h, &view, progress, &err);
        if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
        for (unsigned i = 0; i < b.nrows; i++) {
            double bs, ts;
            hs_bench_times_get(&b, i, &bs, &ts);
            hs_lean_emit(stdout, i, bs, ts);
        }
    } else {
        int lean_child = HS_ENABLE_COUNTERS && hs_lean_path();
        st = hs_bench_count(&b, s, h, &view, progress, &err);
        if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
        const char *timing;
        if (lean_child) {
            if (progress) fprintf(stderr, "hiersah bench: timing with %s\n", hs_lean_path());
            lean_times(&a, &b);
            timing = "hiersah-lean (counters compiled out)";
        } else {
            st = hs_bench_time(&b, s, h, &view, progress, &err);
            if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
            timing = HS_ENABLE_COUNTERS ? "counting build (no hiersah-lean found)"
                                        : "this lean build (no work counts: counters compiled out)";
        }
        const char *what = o.src.file ? o.src.file : o.src.family;
        if (o.json) {
            for (unsigned i = 0; i < b.nrows; i++)
                hs_bench_json(&b, i, what, view.name, lean_child ? "lean" : "this build", stdout);
        } else {
            print_table(&b, what, h, &view, timing);
            if (b.nrows > b.nours) {
                printf("\nEmbree %s, device \"threads=1\"\n", hs_bench_embree_version());
                print_ratio_matrix(&b, 0,
                                   "build speedup against Embree (Embree's build time / ours):");
                print_ratio_matrix(&b, 1, "rays/s against Embree (ours / Embree's):");
                print_ratio_matrix(&b, 2,
                                   "C_SAM against Embree's rtcBuildBVH (ours / Embree's; "
                                   "lower is better):");
            }
        }
    }
    hs_hier_free(h);
    hs_scene_free(s);
    return 0;
}
