/* cli/cmd_pareto.c: `hiersah pareto FAMILY|FILE`: build time and counted
 * work against the C_SAM and ray-cost error over builder configurations,
 * with the Pareto fronts (analysis/pareto.h). Counting builds run here;
 * times come from hiersah-lean (counters compiled out) run as a child
 * over the same configurations (analysis/leanrun.h: configuration i is
 * cell i). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "analysis/leanrun.h"
#include "analysis/pareto.h"
#include "scenes/progress.h"
#include "gridopts.h"
#include "kdopts.h"
#include "scenes/gen.h"
#include "scenes/outfile.h"

#define DEFAULT_A "4,16,50,200,1000"
#define DEFAULT_SAMPLES "4,8,16,32,64"

static void help(FILE *f) {
    fprintf(
        f, "usage: hiersah pareto FAMILY|FILE [--n N] [--seed S] [--builders LIST] [--a LIST]\n"
           "                      [--samples LIST] [--view V] [--res WxH] [--threads T]\n"
           "                      [--repeat R] [--json] [--out DIR] [--quiet]\n"
           "\nSpeed against error: builds every configuration (each builder, crossed with\n"
           "the cut sizes a and scan samples of the builders that read them) on the scene\n"
           "and reports its build time (hiersah-lean, fastest of R), its counted work, its\n"
           "C_SAM and its measured ray cost (nodes + triangles per primary ray on the\n"
           "view), the errors of both against the reference tree of the same structure\n"
           "(sort-clip for k-d trees, bvh-sweep for BVHs), and marks the Pareto fronts\n"
           "(T: time vs C_SAM error, W: work vs C_SAM error). It says whether the default\n"
           "configuration is on each front, and if not, which configuration beats it.\n"
           "\n  FAMILY|FILE        a generated family (see `hiersah gen --help`) or a glTF file\n"
           "  --n N              family triangles (default: the family's)\n"
           "  --seed S           family seed (default 1)\n"
           "  --builders LIST    registered builders, or all | kd | bvh (default all)\n"
           "  --a LIST           cut sizes (default " DEFAULT_A ")\n"
           "                     (also A..B:K, K values geometric from A to B)\n"
           "  --samples LIST     scan samples (default " DEFAULT_SAMPLES ")\n"
           "  --view V           view for the ray cost (default near)\n"
           "  --res WxH          rays (default 512x384)\n"
           "  --threads T        tracing threads (default 1)\n"
           "  --repeat R         lean builds per configuration, fastest kept (default 1)\n"
           "  --json             JSON lines (" HS_PARETO_SCHEMA ") on stdout instead of the table\n"
           "  --out DIR          also write DIR/pareto.jsonl, DIR/pareto-time.svg,\n"
           "                     DIR/pareto-work.svg (for `hiersah report DIR`)\n"
           "  --quiet            no progress meter\n");
}

typedef struct popts {
    cli_scene_src src;
    const char *scene, *view, *res, *out;
    const hs_accel_builder **b;
    size_t nb;
    unsigned *a, *s;
    size_t na, ns;
    unsigned threads, repeat;
    int json, quiet, timing_lines;
} popts;

static void parse(cli_args *a, popts *o) {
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
        if (cli_opt(a, "--view", &o->view)) continue;
        if (cli_opt(a, "--res", &o->res)) continue;
        if (cli_opt(a, "--out", &o->out)) continue;
        if (cli_opt(a, "--builders", &v)) {
            o->b = cli_builder_list(a, "--builders", v, &o->nb);
            continue;
        }
        if (cli_opt(a, "--a", &v)) {
            o->a = cli_ulist32(a, "--a", v, 2, 1u << 24, &o->na);
            continue;
        }
        if (cli_opt(a, "--samples", &v)) {
            o->s = cli_ulist32(a, "--samples", v, 2, 4096, &o->ns);
            continue;
        }
        if (cli_opt(a, "--threads", &v)) {
            o->threads = (unsigned)cli_uint("--threads", v, 1, 256);
            continue;
        }
        if (cli_opt(a, "--repeat", &v)) {
            o->repeat = (unsigned)cli_uint("--repeat", v, 1, 100);
            continue;
        }
        if (cli_scene_opt(a, &o->src)) continue;
        const char *arg = a->argv[a->i];
        if (arg[0] == '-' && arg[1]) cli_die(a, CLI_USAGE, "unknown option '%s' (see --help)", arg);
        if (o->src.file || (o->src.family && o->scene))
            cli_die(a, CLI_USAGE, "one scene only ('%s' is a second)", arg);
        if (hs_gen_family_help(arg))
            o->src.family = arg;
        else
            o->src.file = arg;
        o->scene = arg;
        a->i++;
    }
    if (!o->src.file && !o->src.family)
        cli_die(a, CLI_USAGE, "no scene: give FAMILY or FILE (see --help)");
    if (!o->scene) o->scene = o->src.family;
    if (!o->b) o->b = cli_builder_list(a, "--builders", "all", &o->nb);
    if (!o->a) o->a = cli_ulist32(a, "--a", DEFAULT_A, 2, 1u << 24, &o->na);
    if (!o->s) o->s = cli_ulist32(a, "--samples", DEFAULT_SAMPLES, 2, 4096, &o->ns);
}

/* This command's arguments without outputs, plus --timing-lines --quiet. */
static char **child_args(const cli_args *a) {
    char **args = hs_xcalloc((size_t)a->argc + 3, sizeof *args);
    int n = 0;
    for (int k = 0; k < a->argc; k++) {
        const char *s = a->argv[k];
        if (!strcmp(s, "--out")) {
            k++;
            continue;
        }
        if (!strncmp(s, "--out=", 6) || !strcmp(s, "--json") || !strcmp(s, "--quiet")) continue;
        args[n++] = a->argv[k];
    }
    args[n++] = "--timing-lines";
    args[n++] = "--quiet";
    return args;
}

/* Writes one output file of --out DIR through fn. */
static void write_out(const cli_args *a, const char *dir, const char *name, const hs_pareto *p,
                      int what) {
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    hs_outfile of;
    hs_err err = {{0}};
    if (hs_outfile_open(&of, path, &err) != HS_OK) cli_die(a, CLI_USAGE, "%s", err.msg);
    if (what < 0)
        hs_pareto_jsonl(p, of.fp);
    else
        hs_pareto_svg(p, what, 1, of.fp);
    if (hs_outfile_commit(&of, &err) != HS_OK) cli_die(a, CLI_USAGE, "%s", err.msg);
}

int cmd_pareto(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "pareto"};
    popts o;
    memset(&o, 0, sizeof o);
    o.view = "near";
    o.res = "512x384";
    o.threads = 1;
    o.repeat = 1;
    parse(&a, &o);
    hs_pareto p;
    memset(&p, 0, sizeof p);
    cli_res(&a, o.res, &p.w, &p.h);
    if (o.out && !o.timing_lines && mkdir(o.out, 0777) != 0 && errno != EEXIST)
        cli_die(&a, CLI_USAGE, "--out %s: cannot make the folder: %s", o.out, strerror(errno));
    cli_builder def;
    cli_builder_defaults(&def);
    hs_err err = {{0}};
    hs_status st = hs_pareto_configs(&p, o.b, o.nb, o.a, o.na, o.s, o.ns, def.b, &def.p, &err);
    if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
    double t0 = hs_now();
    hs_hier *h = NULL;
    hs_scene *s = cli_scene_load(&a, &o.src, &h);
    p.scene = o.scene;
    p.n = h->ntris;
    p.view = o.view;
    if (o.timing_lines) {
        for (size_t i = 0; i < p.m; i++) {
            double secs;
            if ((st = hs_pareto_time(&p.c[i], h, o.repeat, &secs, &err)) != HS_OK)
                cli_die(&a, cli_code(st), "%s: %s", p.c[i].b->name, err.msg);
            hs_lean_emit(stdout, (unsigned)i, secs, 0);
        }
        hs_pareto_free(&p);
        hs_hier_free(h);
        hs_scene_free(s);
        return 0;
    }
    hs_view v = *cli_view(&a, s, h, o.view);
    hs_prog pr;
    hs_prog_init(&pr, "pareto (counting builds)", p.m, o.quiet);
    for (size_t i = 0; i < p.m; i++) {
        if ((st = hs_pareto_measure(&p.c[i], h, &v, p.w, p.h, o.threads, &err)) != HS_OK) {
            char l[128];
            hs_pareto_label(&p.c[i], l, sizeof l);
            cli_die(&a, cli_code(st), "%s: %s", l, err.msg);
        }
        hs_prog_step(&pr);
    }
    hs_prog_end(&pr);
    double t_count = hs_now() - t0;
    if (HS_ENABLE_COUNTERS && hs_lean_path()) {
        if (!o.quiet)
            fprintf(stderr, "hiersah pareto: timing %zu configurations with %s\n", p.m,
                    hs_lean_path());
        char **args = child_args(&a);
        double *b = hs_xcalloc(p.m, sizeof *b), *t = hs_xcalloc(p.m, sizeof *t);
        st = hs_lean_times(hs_lean_path(), args, (unsigned)p.m, b, t, &err);
        hs_free(args);
        if (st != HS_OK) cli_die(&a, CLI_INTERNAL, "the lean timing run failed: %s", err.msg);
        for (size_t i = 0; i < p.m; i++) p.c[i].build_s = b[i];
        p.lean = 1;
        hs_free(b);
        hs_free(t);
    }
    hs_pareto_finish(&p);
    if (o.json)
        hs_pareto_jsonl(&p, stdout);
    else
        hs_pareto_print(&p, stdout);
    if (o.out) {
        write_out(&a, o.out, "pareto.jsonl", &p, -1);
        write_out(&a, o.out, "pareto-time.svg", &p, 0);
        write_out(&a, o.out, "pareto-work.svg", &p, 1);
    }
    if (!o.quiet)
        fprintf(
            stderr,
            "hiersah pareto: %zu configurations, %.1f s (counting builds and traces %.1f s)%s%s\n",
            p.m, hs_now() - t0, t_count, o.out ? "; wrote " : "", o.out ? o.out : "");
    hs_pareto_free(&p);
    hs_hier_free(h);
    hs_scene_free(s);
    return 0;
}
