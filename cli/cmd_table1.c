/* cli/cmd_table1.c: `hiersah table1`: the paper's Table 1 (section 8):
 * the 8 configurations lazy x scan x hier on a near and a far view. The
 * measurement is analysis/table1.h; this file parses, runs and prints. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/leanrun.h"
#include "analysis/table1.h"
#include "kdopts.h"

static void help(FILE *f) {
    fprintf(f, "usage: hiersah table1 [--scene courtyard|conference|FILE] [--n N] [--seed S]\n"
               "                      [--res WxH] [--threads T] [--a N] [--samples S]\n"
               "                      [--mesh-group K] [--json] [--quiet]\n"
               "\nReproduces Table 1 of Hunt, Mark & Fussell 2007: build and trace time of\n"
               "the 8 configurations lazy x scan x hier (builders sort, scan, hier,\n"
               "hier-scan, eager and lazy) on the scene's near and far views, with the\n"
               "counted work, v, and C_SAM of the built part, and the ratios the paper\n"
               "quotes. Times come from hiersah-lean (counters compiled out), run as a\n"
               "child process; work figures from this build. Tracing is single-threaded\n"
               "by default, as in the paper.\n\n"
               "  --scene S          courtyard (default) | conference | a glTF FILE\n"
               "  --n N              triangles of a generated scene (default 500k)\n"
               "  --seed S           generator seed (default 1)\n"
               "  --res WxH          image size (default 1024x768)\n"
               "  --threads T        tracing threads (default 1)\n"
               "  --a N, --samples S as for build\n"
               "  --mesh-group K     group each mesh's triangles in index order into\n"
               "                     hierarchy nodes of at most K (default 0: the scene\n"
               "                     graph as it is, mesh leaves of fanout up to F_I)\n"
               "  --repeat R         timings: the fastest of R runs (default 3)\n"
               "  --json             one JSON object per configuration and view\n"
               "  --quiet            no progress on stderr (shown only when stderr is a\n"
               "                     terminal, never on stdout)\n");
}

/* Options, and their text as given (for the lean child's argv). */
typedef struct t1_opts {
    cli_scene_src src;
    const char *scene, *res;
    int json, timing_lines, quiet;
    unsigned threads, a, samples, repeat;
    char nbuf[32], sbuf[32], mgbuf[32];
} t1_opts;

static void parse(cli_args *a, t1_opts *o) {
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
        if (cli_flag(a, "--timing-lines")) {
            o->timing_lines = 1;
            continue;
        } /* internal */
        if (cli_opt(a, "--scene", &o->scene)) continue;
        if (cli_opt(a, "--n", &v)) {
            o->src.n = cli_uint("--n", v, 1, HS_HIER_MAX_PRIMS);
            snprintf(o->nbuf, sizeof o->nbuf, "%llu", o->src.n);
            continue;
        }
        if (cli_opt(a, "--seed", &v)) {
            o->src.seed = cli_uint("--seed", v, 0, UINT64_MAX);
            snprintf(o->sbuf, sizeof o->sbuf, "%llu", o->src.seed);
            continue;
        }
        if (cli_opt(a, "--res", &o->res)) continue;
        if (cli_opt(a, "--threads", &v)) {
            o->threads = (unsigned)cli_uint("--threads", v, 1, 256);
            continue;
        }
        if (cli_opt(a, "--a", &v)) {
            o->a = (unsigned)cli_uint("--a", v, 2, 1u << 24);
            continue;
        }
        if (cli_opt(a, "--samples", &v)) {
            o->samples = (unsigned)cli_uint("--samples", v, 2, 4096);
            continue;
        }
        if (cli_opt(a, "--repeat", &v)) {
            o->repeat = (unsigned)cli_uint("--repeat", v, 1, 100);
            continue;
        }
        if (cli_opt(a, "--mesh-group", &v)) {
            o->src.mesh_group = (unsigned)cli_uint("--mesh-group", v, 0, 1u << 30);
            if (o->src.mesh_group == 1)
                cli_die(a, CLI_USAGE, "--mesh-group must be 0 (off) or at least 2");
            snprintf(o->mgbuf, sizeof o->mgbuf, "%u", o->src.mesh_group);
            continue;
        }
        cli_die(a, CLI_USAGE, "unknown argument '%s' (see --help)", a->argv[a->i]);
    }
    if (!strcmp(o->scene, "courtyard") || !strcmp(o->scene, "conference"))
        o->src.family = o->scene;
    else
        o->src.file = o->scene;
    if (o->src.family && !o->src.n) o->src.n = 500000;
}

/* Times the same 16 cells with hiersah-lean (leanrun.h protocol). */
static void lean_times(const cli_args *a, const t1_opts *o, hs_table1 *t) {
    char tbuf[32], abuf[32], smbuf[32], rbuf[32];
    snprintf(tbuf, sizeof tbuf, "%u", o->threads);
    snprintf(abuf, sizeof abuf, "%u", o->a);
    snprintf(smbuf, sizeof smbuf, "%u", o->samples);
    snprintf(rbuf, sizeof rbuf, "%u", o->repeat);
    char *args[24];
    int na = 0;
    args[na++] = "table1";
    args[na++] = "--timing-lines";
    args[na++] = "--scene";
    args[na++] = (char *)o->scene;
    if (*o->nbuf) {
        args[na++] = "--n";
        args[na++] = (char *)o->nbuf;
    }
    if (*o->sbuf) {
        args[na++] = "--seed";
        args[na++] = (char *)o->sbuf;
    }
    args[na++] = "--res";
    args[na++] = (char *)o->res;
    args[na++] = "--threads";
    args[na++] = tbuf;
    args[na++] = "--a";
    args[na++] = abuf;
    args[na++] = "--samples";
    args[na++] = smbuf;
    args[na++] = "--repeat";
    args[na++] = rbuf;
    if (*o->mgbuf) {
        args[na++] = "--mesh-group";
        args[na++] = (char *)o->mgbuf;
    }
    if (o->quiet) args[na++] = "--quiet";
    args[na] = NULL;
    if (!o->quiet)
        fprintf(stderr, "hiersah table1: timing the same runs with %s\n", hs_lean_path());
    double b[HS_T1_CELLS], tr[HS_T1_CELLS];
    hs_err err = {{0}};
    if (hs_lean_times(hs_lean_path(), args, HS_T1_CELLS, b, tr, &err) != HS_OK)
        cli_die(a, CLI_INTERNAL, "the lean timing run failed: %s", err.msg);
    hs_table1_set_times(t, b, tr);
}

static char sign(int x) { return x ? '+' : '-'; }

/* The header and the table of times. */
static void print_times(const t1_opts *o, const hs_hier *h, const hs_table1 *t,
                        const char *timing) {
    const char *what = o->src.file ? o->src.file : o->src.family;
    printf("Table 1: %s, n = %u; %ux%u primary rays, %u thread%s; a = %u, %u scan samples\n", what,
           h->ntris, t->p.w, t->p.h, o->threads, o->threads > 1 ? "s" : "", o->a, o->samples);
    printf("input hierarchy: %u nodes, depth %u, F_I %u%s\n", h->nnodes, h->depth_max,
           h->fanout_max,
           o->src.mesh_group ? " (meshes grouped by --mesh-group)" : " (the scene graph)");
    printf(
        "times from %s, fastest of %u runs; lazy build time = set-up + time spent\n"
        "expanding nodes during the first trace; trace time = a second trace of the built tree\n\n",
        timing, o->repeat);
    printf("%-16s", "");
    for (int k = 0; k < HS_T1_VIEWS; k++)
        printf("| %-9s v=%-8llu hit=%-8llu ", hs_t1_view_names[k],
               (unsigned long long)t->cell[0][k].r.v,
               (unsigned long long)t->cell[7][k].r.distinct_hit);
    printf("\n%-16s", "Lazy Scan Hier");
    for (int k = 0; k < HS_T1_VIEWS; k++) printf("| %11s %11s %8s ", "build", "trace", "");
    printf("\n");
    for (int c = 0; c < HS_T1_CONFIGS; c++) {
        const hs_t1_config *cf = &hs_t1_configs[c];
        printf("  %c    %c    %c   ", sign(cf->lazy), sign(cf->scan), sign(cf->hier));
        for (int k = 0; k < HS_T1_VIEWS; k++)
            printf("| %9.3f s %9.3f s %8s ", t->cell[c][k].build_s, t->cell[c][k].trace_s, "");
        printf("\n");
    }
}

/* The counted work of every cell. */
static void print_work(const hs_table1 *t) {
    printf("\nCounted work (builders/counters.h) per configuration and view\n");
    printf("%-5s %-10s %-5s %13s %12s %12s %11s %13s %9s %9s %9s %10s\n", "L S H", "builder",
           "view", "work", "candidates", "sift", "refine", "prims_touch", "nodes", "v", "hit",
           "C_SAM");
    for (int c = 0; c < HS_T1_CONFIGS; c++)
        for (int k = 0; k < HS_T1_VIEWS; k++) {
            const hs_t1_config *cf = &hs_t1_configs[c];
            const hs_run *r = &t->cell[c][k].r;
            printf("%c %c %c %-10s %-5s %13llu %12llu %12llu %11llu %13llu %9llu %9llu %9llu "
                   "%10.3f%s\n",
                   sign(cf->lazy), sign(cf->scan), sign(cf->hier), hs_t1_builder(cf)->name,
                   hs_t1_view_names[k], (unsigned long long)hs_counters_work(&r->build),
                   (unsigned long long)r->build.candidates, (unsigned long long)r->build.sift,
                   (unsigned long long)r->build.refinements,
                   (unsigned long long)r->build.prims_touched, (unsigned long long)r->nodes_built,
                   (unsigned long long)r->v, (unsigned long long)r->distinct_hit, r->c_sam,
                   r->complete ? "" : " (built part)");
        }
}

/* The model 1 + F / T beside a lazy pair's measured ratios (table1.h). */
static void print_model(const hs_table1 *t, int pair, int k) {
    hs_t1_model mt, mw;
    hs_table1_model(t, pair, 0, &mt);
    hs_table1_model(t, pair, 1, &mw);
    printf("        model 1 + F/T (F fitted from the lazy %s near and far cells):\n"
           "        time %.2fx (F %.4g s, %.3g s per v), work %.2fx (F %.4g, %.3g per v)\n",
           pair ? "sort" : "scan", mt.pred[k], mt.f, mt.b, mw.pred[k], mw.f, mw.b);
}

/* The ratios the paper quotes, per view. */
static void print_ratios(const hs_hier *h, const hs_table1 *t, int lean) {
    printf("\nRatios (time from %s; work counted)\n", lean ? "lean" : "this build");
    for (int k = 0; k < HS_T1_VIEWS; k++) {
        const char *vn = hs_t1_view_names[k];
        hs_t1_ratios q;
        hs_table1_ratios(t, k, &q);
        printf("  %s: lazy+scan+hier vs lazy+scan: time %.2fx, work %.2fx\n", vn, q.time_ls,
               q.work_ls);
        print_model(t, 0, k);
        printf("  %s: lazy+scan+hier vs sort (non-lazy): time %.2fx, work %.2fx\n", vn, q.time_sort,
               q.work_sort);
        for (int c = 0; c < HS_T1_CONFIGS; c += 2) {
            printf("  %s: hier vs no hier (lazy %c, scan %c): time %.2fx, work %.2fx\n", vn,
                   sign(hs_t1_configs[c].lazy), sign(hs_t1_configs[c].scan), q.time_hier[c / 2],
                   q.work_hier[c / 2]);
            if (c == 2) print_model(t, 1, k);
        }
        if (HS_ENABLE_COUNTERS && t->cell[0][k].r.v)
            printf("  %s: lazy+scan+hier made %llu primitive reads (%.1f%% of n = %u), %.1f per v\n"
                   "        (a hierarchy leaf that rays enter is read whole; F_I = %u)\n",
                   vn, (unsigned long long)q.reads, q.reads_pct, h->ntris, q.reads_per_v,
                   h->fanout_max);
        printf("  %s: trace time vs non-lazy sort:", vn);
        for (int c = 0; c < HS_T1_CONFIGS; c++) {
            const hs_t1_config *cf = &hs_t1_configs[c];
            printf(" %c%c%c %+.1f%%", sign(cf->lazy), sign(cf->scan), sign(cf->hier),
                   q.trace_vs_sort[c]);
        }
        printf("\n");
    }
}

int cmd_table1(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "table1"};
    t1_opts o;
    memset(&o, 0, sizeof o);
    o.scene = "courtyard";
    o.res = "1024x768";
    o.threads = 1;
    o.a = 50;
    o.samples = 32;
    o.repeat = 3;
    parse(&a, &o);
    hs_t1_params p = {0, 0, o.threads, o.a, o.samples, o.repeat};
    cli_res(&a, o.res, &p.w, &p.h);
    hs_hier *h = NULL;
    cli_steps_begin("table1", 2);
    hs_scene *s = cli_scene_load(&a, &o.src, &h);
    cli_steps_end();
    hs_view vcopy[HS_T1_VIEWS];
    const hs_view *views[HS_T1_VIEWS];
    for (int k = 0; k < HS_T1_VIEWS; k++) {
        vcopy[k] = *cli_view(&a, s, h, hs_t1_view_names[k]);
        views[k] = &vcopy[k];
    }
    /* The counting run needs one pass (counts are exact); timing passes keep
     * the fastest of `repeat` runs. */
    int lean_child = HS_ENABLE_COUNTERS && !o.timing_lines && hs_lean_path();
    if (lean_child) p.runs = 1;
    static hs_table1 t;
    hs_err err = {{0}};
    hs_status st = hs_table1_run(h, views, &p, &t, &err);
    if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
    if (o.timing_lines) {
        hs_table1_emit_times(&t, stdout);
    } else {
        const char *timing = "counting build (no hiersah-lean found)";
        if (lean_child) {
            lean_times(&a, &o, &t);
            timing = "hiersah-lean (counters compiled out)";
        } else if (!HS_ENABLE_COUNTERS) {
            timing = "this lean build (work figures are 0: counters compiled out)";
        }
        if (o.json) {
            hs_table1_json(&t, o.src.file ? o.src.file : o.src.family, stdout);
        } else {
            print_times(&o, h, &t, timing);
            print_work(&t);
            print_ratios(h, &t, HS_ENABLE_COUNTERS && hs_lean_path());
        }
    }
    hs_hier_free(h);
    hs_scene_free(s);
    return 0;
}
