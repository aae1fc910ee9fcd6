/* cli/cmd_sweep_grid.c: the generic `hiersah sweep`: a grid of
 * configurations (analysis/sweep.h "generic sweeps") run into a JSON-lines
 * file that is resumable (cells already there are skipped), or emitted
 * as independent jobs (--emit-jobs: one command per line for GNU
 * parallel, or --slurm: a Slurm job-array script), whose outputs
 * `hiersah merge` joins. Times come from hiersah-lean (one child per
 * scene, run over that scene's pending cells). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "analysis/jsonl_in.h"
#include "analysis/leanrun.h"
#include "scenes/progress.h"
#include "analysis/sweep.h"
#include "gridopts.h"
#include "kdopts.h"
#include "scenes/gen.h"

static void grid_help(FILE *f) {
    fprintf(
        f, "usage: hiersah sweep [FILE...] [--family LIST [--n LIST] [--seed S]] [--views LIST]\n"
           "                     [--builders LIST] [--a LIST] [--samples LIST] [--lazy]\n"
           "                     [--repeats R] [--res WxH] [--threads T] [--json] [--quiet]\n"
           "                     -o OUT.jsonl [--emit-jobs [--slurm] [--jobs-dir DIR]] [--cell K]\n"
           "\nRuns every cell of the grid scene x view x builder x a x samples x repeat\n"
           "(a and samples only for the builders that read them) and appends one JSON\n"
           "record per cell (schema " HS_SWEEP_SCHEMA ", keyed by its configuration) to OUT.\n"
           "Resumable: cells whose key is already in OUT are skipped, so an interrupted\n"
           "sweep continues where it stopped. Counted work from this program, times from\n"
           "hiersah-lean when it is next to it.\n"
           "\n  FILE...            .glb/.gltf scenes\n"
           "  --family LIST      generated families (comma list), at each --n\n"
           "  --n LIST           triangles: 10k,20k,40k or 10k..1M:5 (5 values, geometric)\n"
           "                     (default: the family's own)\n"
           "  --seed S           family seed (default 1)\n"
           "  --views LIST       views traced (default near)\n"
           "  --builders LIST    registered builders, or all | kd | bvh (default hier-scan)\n"
           "  --a LIST           cut sizes for builders that read a (default theirs)\n"
           "  --samples LIST     scan samples for builders that read them (default theirs)\n"
           "  --lazy             lazy builds (builders that can), traced from each view\n"
           "  --repeats R        runs of every configuration (default 1)\n"
           "  --res WxH          rays per cell (default 512x384)\n"
           "  --threads T        tracing threads (default 1)\n"
           "  -o OUT             the record file (appended to; required)\n"
           "  --json             print the new records on stdout instead of a table\n"
           "  --quiet            no progress meter, table or summary (errors only)\n"
           "  --cell K           run only cell K (0-based; what a job runs)\n"
           "  --emit-jobs        print one independent command per pending cell, for\n"
           "                     `... | parallel -j N`; each writes DIR/cell-K.jsonl\n"
           "  --slurm            with --emit-jobs: a Slurm job-array script instead\n"
           "  --jobs-dir DIR     where the jobs write (default OUT.jobs)\n"
           "then: hiersah merge OUT DIR/cell-*.jsonl -o OUT\n");
}

typedef struct gopts {
    hs_grid g;
    const char **files;
    size_t nfiles;
    const char **families;
    size_t nfam;
    unsigned long long *ns;
    size_t nn;
    const char *out, *jobs_dir, *res, *cells;
    long long cell;
    int emit, slurm, json, quiet, timing_lines;
} gopts;

static void parse(cli_args *a, gopts *o) {
    hs_grid *g = &o->g;
    const char *v;
    o->files = cli_keep(hs_xcalloc((size_t)a->argc, sizeof *o->files));
    while (a->i < a->argc) {
        if (cli_flag(a, "--help") || cli_flag(a, "-h") || cli_flag(a, "--grid-help")) {
            grid_help(stdout);
            exit(0);
        }
        if (cli_flag(a, "--lazy")) {
            g->lazy = 1;
            continue;
        }
        if (cli_flag(a, "--emit-jobs")) {
            o->emit = 1;
            continue;
        }
        if (cli_flag(a, "--slurm")) {
            o->slurm = 1;
            continue;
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
        if (cli_opt(a, "--cells", &o->cells)) continue; /* internal */
        if (cli_opt(a, "-o", &o->out)) continue;
        if (cli_opt(a, "--jobs-dir", &o->jobs_dir)) continue;
        if (cli_opt(a, "--res", &o->res)) continue;
        if (cli_opt(a, "--family", &v)) {
            o->families = cli_str_list(a, "--family", v, &o->nfam);
            for (size_t i = 0; i < o->nfam; i++)
                if (!hs_gen_family_help(o->families[i]))
                    cli_die(a, CLI_USAGE, "--family: unknown family '%s'", o->families[i]);
            continue;
        }
        if (cli_opt(a, "--n", &v)) {
            o->ns = cli_ulist(a, "--n", v, 1, HS_HIER_MAX_PRIMS, &o->nn);
            continue;
        }
        if (cli_opt(a, "--seed", &v)) {
            g->seed = cli_uint("--seed", v, 0, UINT64_MAX);
            continue;
        }
        if (cli_opt(a, "--views", &v) || cli_opt(a, "--view", &v)) {
            g->views = cli_str_list(a, "--views", v, &g->nviews);
            continue;
        }
        if (cli_opt(a, "--builders", &v)) {
            g->builders = cli_builder_list(a, "--builders", v, &g->nbuilders);
            continue;
        }
        if (cli_opt(a, "--a", &v)) {
            g->a = cli_ulist32(a, "--a", v, 2, 1u << 24, &g->na);
            continue;
        }
        if (cli_opt(a, "--samples", &v)) {
            g->samples = cli_ulist32(a, "--samples", v, 2, 4096, &g->nsamples);
            continue;
        }
        if (cli_opt(a, "--repeats", &v)) {
            g->repeats = (unsigned)cli_uint("--repeats", v, 1, 1000);
            continue;
        }
        if (cli_opt(a, "--threads", &v)) {
            g->threads = (unsigned)cli_uint("--threads", v, 1, 256);
            continue;
        }
        if (cli_opt(a, "--cell", &v)) {
            o->cell = (long long)cli_uint("--cell", v, 0, 1ull << 40);
            continue;
        }
        const char *arg = a->argv[a->i];
        if (arg[0] == '-' && arg[1]) cli_die(a, CLI_USAGE, "unknown option '%s' (see --help)", arg);
        o->files[o->nfiles++] = arg;
        a->i++;
    }
    if (!o->nfiles && !o->nfam) cli_die(a, CLI_USAGE, "no scene: give FILE... or --family LIST");
    if (o->nn && !o->nfam) cli_die(a, CLI_USAGE, "--n needs --family (files have their own n)");
    if (!o->out && !o->timing_lines) cli_die(a, CLI_USAGE, "-o OUT.jsonl is required");
    if (o->out && !strcmp(o->out, "-"))
        cli_die(a, CLI_USAGE,
                "-o -: the record file must be a file (it is read to resume); "
                "use --json for the records on stdout");
    if (o->slurm && !o->emit) cli_die(a, CLI_USAGE, "--slurm goes with --emit-jobs");
    if (o->emit && o->cell >= 0) cli_die(a, CLI_USAGE, "--emit-jobs and --cell do not go together");
    cli_res(a, o->res, &g->w, &g->h);
    /* Scenes: files first, then families x n. */
    size_t nn = o->nn ? o->nn : 1, ns = o->nfiles + o->nfam * nn;
    const char **label = cli_keep(hs_xcalloc(ns, sizeof *label));
    int *isf = cli_keep(hs_xcalloc(ns, sizeof *isf));
    unsigned long long *sn = cli_keep(hs_xcalloc(ns, sizeof *sn));
    size_t k = 0;
    for (size_t i = 0; i < o->nfiles; i++, k++) label[k] = o->files[i], isf[k] = 1;
    for (size_t f = 0; f < o->nfam; f++)
        for (size_t j = 0; j < nn; j++, k++) {
            label[k] = o->families[f];
            sn[k] = o->nn ? o->ns[j] : 0; /* 0: the family default */
        }
    g->nscenes = ns;
    g->scene_label = label;
    g->scene_is_file = isf;
    g->scene_n = sn;
    if (!g->nviews) {
        static const char *near[] = {"near"};
        g->views = near;
        g->nviews = 1;
    }
    if (!g->nbuilders) {
        static const hs_accel_builder *def[1];
        cli_builder c;
        cli_builder_defaults(&c);
        def[0] = c.b;
        g->builders = def;
        g->nbuilders = 1;
    }
    if (!g->repeats) g->repeats = 1;
    if (!g->threads) g->threads = 1;
    size_t m = hs_grid_count(g);
    if (o->cell >= 0 && (size_t)o->cell >= m)
        cli_die(a, CLI_USAGE, "--cell %lld: the grid has %zu cells (0..%zu)", o->cell, m, m - 1);
}

static hs_scene *load_scene(const cli_args *a, const gopts *o, size_t s, hs_hier **h) {
    cli_scene_src src;
    memset(&src, 0, sizeof src);
    if (o->g.scene_is_file[s])
        src.file = o->g.scene_label[s];
    else {
        src.family = o->g.scene_label[s];
        src.n = o->g.scene_n[s];
        src.seed = o->g.seed ? o->g.seed : 1;
    }
    return cli_scene_load(a, &src, h);
}

/* Runs the cells cells[0..m) (all of one scene) into runs[]. */
static void run_cells(const cli_args *a, const gopts *o, const size_t *cells, size_t m,
                      hs_run *runs, hs_prog *pr) {
    if (!m) return;
    hs_grid_cell c;
    hs_grid_cell_at(&o->g, cells[0], &c);
    hs_hier *h = NULL;
    hs_scene *s = load_scene(a, o, c.scene, &h);
    for (size_t i = 0; i < m; i++) {
        hs_grid_cell_at(&o->g, cells[i], &c);
        hs_view v = *cli_view(a, s, h, o->g.views[c.view]);
        hs_accel_params p;
        hs_grid_params(&o->g, &c, &p);
        hs_err err = {{0}};
        hs_status st = hs_run_config(h, o->g.builders[c.builder], &p, &v, o->g.w, o->g.h,
                                     o->g.threads, &runs[i], &err);
        if (st != HS_OK)
            cli_die(a, cli_code(st), "cell %zu (%s): %s", cells[i], o->g.builders[c.builder]->name,
                    err.msg);
        if (pr) hs_prog_step(pr);
    }
    hs_hier_free(h);
    hs_scene_free(s);
}

/* The grid-defining arguments of this command (without outputs, jobs and
 * cell selection), for the lean child and the emitted jobs. */
static char **grid_args(const cli_args *a, int extra, int *na) {
    char **args = hs_xcalloc((size_t)a->argc + (size_t)extra + 1, sizeof *args);
    int n = 0;
    for (int k = 0; k < a->argc; k++) {
        const char *s = a->argv[k];
        if (!strcmp(s, "-o") || !strcmp(s, "--jobs-dir") || !strcmp(s, "--cell") ||
            !strcmp(s, "--cells")) {
            k++;
            continue;
        }
        if (!strncmp(s, "-o=", 3) || !strncmp(s, "--jobs-dir=", 11) || !strncmp(s, "--cell=", 7) ||
            !strncmp(s, "--cells=", 8) || !strcmp(s, "--emit-jobs") || !strcmp(s, "--slurm") ||
            !strcmp(s, "--json") || !strcmp(s, "--quiet") || !strcmp(s, "--timing-lines"))
            continue;
        args[n++] = a->argv[k];
    }
    *na = n;
    return args;
}

/* Lean times of the cells (one child for all of them). 0 if there is no
 * lean program (times then come from this build). */
static int lean_times(const cli_args *a, const size_t *cells, size_t m, double *b, double *t) {
    if (!HS_ENABLE_COUNTERS || !hs_lean_path() || !m) return 0;
    int na;
    char **args = grid_args(a, 4, &na);
    size_t cap = m * 21 + 1, len = 0;
    char *list = hs_xcalloc(cap, 1);
    for (size_t i = 0; i < m; i++)
        len += (size_t)snprintf(list + len, cap - len, "%s%zu", i ? "," : "", cells[i]);
    args[na++] = "--timing-lines";
    args[na++] = "--cells";
    args[na++] = list;
    hs_err err = {{0}};
    hs_status st = hs_lean_times(hs_lean_path(), args, (unsigned)m, b, t, &err);
    hs_free(args);
    hs_free(list);
    if (st != HS_OK) cli_die(a, CLI_INTERNAL, "the lean timing run failed: %s", err.msg);
    return 1;
}

/* The lean child: --cells LIST, T lines in list order. */
static int timing_child(const cli_args *a, const gopts *o) {
    if (!o->cells) cli_die(a, CLI_USAGE, "--timing-lines needs --cells");
    size_t m;
    unsigned long long *cl = cli_ulist(a, "--cells", o->cells, 0, hs_grid_count(&o->g) - 1, &m);
    size_t *cells = hs_xcalloc(m, sizeof *cells);
    for (size_t i = 0; i < m; i++) cells[i] = (size_t)cl[i];
    hs_run *runs = hs_xcalloc(m, sizeof *runs);
    for (size_t i = 0; i < m;) { /* scene by scene */
        hs_grid_cell c0, c;
        hs_grid_cell_at(&o->g, cells[i], &c0);
        size_t j = i;
        while (j < m && (hs_grid_cell_at(&o->g, cells[j], &c), c.scene == c0.scene)) j++;
        run_cells(a, o, cells + i, j - i, runs + i, NULL);
        i = j;
    }
    for (size_t i = 0; i < m; i++)
        hs_lean_emit(stdout, (unsigned)i, runs[i].build_s, runs[i].trace_s);
    hs_free(runs);
    hs_free(cells);
    return 0;
}

/* Reads OUT (when it exists) for resuming: its keys, sorted. A record cut
 * short at the end (an interrupted run) is truncated away. */
static void read_done(const cli_args *a, const char *out, int truncate_tail, hs_jrecs *done) {
    memset(done, 0, sizeof *done);
    struct stat sb;
    if (stat(out, &sb) != 0) {
        if (errno == ENOENT) return;
        cli_die(a, CLI_USAGE, "%s: %s", out, strerror(errno));
    }
    if (!S_ISREG(sb.st_mode)) cli_die(a, CLI_USAGE, "%s: not a regular file", out);
    hs_err err = {{0}};
    long long valid = 0;
    hs_status st = hs_jsonl_load(out, 1, 1, done, &valid, &err);
    if (st != HS_OK)
        cli_die(a, cli_code(st), "%s (resume reads the records already there)", err.msg);
    if (truncate_tail && valid < (long long)sb.st_size) {
        fprintf(stderr, "hiersah sweep: %s: dropping a record cut short at byte %lld\n", out,
                valid);
        if (truncate(out, (off_t)valid) != 0)
            cli_die(a, CLI_USAGE, "%s: cannot truncate: %s", out, strerror(errno));
    }
    hs_jrecs_dedupe(done, NULL);
}

static void emit_jobs(const cli_args *a, const gopts *o, const size_t *pend, size_t np,
                      size_t had) {
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", o->jobs_dir ? o->jobs_dir : "");
    if (!o->jobs_dir) snprintf(dir, sizeof dir, "%s.jobs", o->out);
    if (mkdir(dir, 0777) != 0 && errno != EEXIST)
        cli_die(a, CLI_USAGE, "--jobs-dir %s: cannot make it: %s", dir, strerror(errno));
    int na;
    char **args = grid_args(a, 0, &na);
    if (!np) {
        printf("# hiersah sweep: nothing to do: all %zu cells are in %s\n", hs_grid_count(&o->g),
               o->out);
        hs_free(args);
        return;
    }
    if (o->slurm) {
        printf("#!/bin/bash\n# hiersah sweep as a Slurm job array: sbatch this file, then\n"
               "#   hiersah merge ");
        cli_shell_quote(stdout, o->out);
        printf(" %s/cell-*.jsonl -o ", dir);
        cli_shell_quote(stdout, o->out);
        printf("\n#SBATCH --job-name=hiersah-sweep\n#SBATCH --cpus-per-task=1\n");
        printf("#SBATCH --array=0-%zu\n", np - 1);
        printf("CELLS=(");
        for (size_t i = 0; i < np; i++) printf("%s%zu", i ? " " : "", pend[i]);
        printf(")\nK=${CELLS[$SLURM_ARRAY_TASK_ID]}\nexec ");
    }
    for (size_t i = 0; i < (o->slurm ? 1 : np); i++) {
        cli_shell_quote(stdout, cli_self_path());
        for (int k = 0; k < na; k++) {
            fputc(' ', stdout);
            cli_shell_quote(stdout, args[k]);
        }
        char path[4200];
        if (o->slurm) {
            printf(" --quiet --cell \"$K\" -o ");
            cli_shell_quote(stdout, dir);
            printf("/cell-\"$K\".jsonl\n");
        } else {
            snprintf(path, sizeof path, "%s/cell-%zu.jsonl", dir, pend[i]);
            printf(" --quiet --cell %zu -o ", pend[i]);
            cli_shell_quote(stdout, path);
            printf("\n");
        }
    }
    hs_free(args);
    if (!o->quiet)
        fprintf(stderr,
                "hiersah sweep: %zu jobs of %zu cells; then: hiersah merge %s%s%s/cell-*.jsonl "
                "-o %s\n",
                np, hs_grid_count(&o->g), had ? o->out : "", had ? " " : "", dir, o->out);
}

static void print_row(const hs_grid *g, const hs_grid_cell *c, const hs_run *r, double b) {
    char av[16] = "-", sv[16] = "-";
    if (c->a) snprintf(av, sizeof av, "%u", c->a);
    if (c->samples) snprintf(sv, sizeof sv, "%u", c->samples);
    printf("%6zu %-12s %10u %-6s %-10s %6s %7s %3u %14llu %10.3f %10.4f\n", c->index,
           g->scene_label[c->scene], r->n, g->views[c->view], g->builders[c->builder]->name, av, sv,
           c->repeat, (unsigned long long)hs_counters_work(&r->build), r->c_sam, b);
}

int cmd_sweep_grid(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "sweep"};
    gopts o;
    memset(&o, 0, sizeof o);
    o.cell = -1;
    o.res = "512x384";
    parse(&a, &o);
    if (o.timing_lines) return timing_child(&a, &o);
    size_t m = hs_grid_count(&o.g);
    hs_jrecs done;
    read_done(&a, o.out, !o.emit, &done);
    size_t *pend = hs_xcalloc(m, sizeof *pend), np = 0;
    for (size_t k = (o.cell >= 0 ? (size_t)o.cell : 0); k < (o.cell >= 0 ? (size_t)o.cell + 1 : m);
         k++) {
        hs_grid_cell c;
        char key[1024];
        hs_grid_cell_at(&o.g, k, &c);
        hs_grid_key(&o.g, &c, key, sizeof key);
        if (!hs_jrecs_has(&done, key)) pend[np++] = k;
    }
    size_t had = done.n;
    hs_jrecs_free(&done);
    if (o.emit) {
        emit_jobs(&a, &o, pend, np, had);
        hs_free(pend);
        return 0;
    }
    FILE *f = fopen(o.out, "a");
    if (!f) cli_die(&a, CLI_USAGE, "%s: cannot append: %s", o.out, strerror(errno));
    int table = !o.json && !o.quiet && np;
    if (table)
        printf("%6s %-12s %10s %-6s %-10s %6s %7s %3s %14s %10s %10s\n", "cell", "scene", "n",
               "view", "builder", "a", "samples", "rep", "work", "C_SAM", "build_s");
    hs_prog pr;
    hs_prog_init(&pr, "sweep", np, o.quiet);
    const char *timing = np ? "this build" : "(none run)";
    for (size_t i = 0; i < np;) { /* scene by scene: load once, one lean child */
        hs_grid_cell c0, c;
        hs_grid_cell_at(&o.g, pend[i], &c0);
        size_t j = i;
        while (j < np && (hs_grid_cell_at(&o.g, pend[j], &c), c.scene == c0.scene)) j++;
        size_t k = j - i;
        hs_run *runs = hs_xcalloc(k, sizeof *runs);
        double *b = hs_xcalloc(k, sizeof *b), *t = hs_xcalloc(k, sizeof *t);
        run_cells(&a, &o, pend + i, k, runs, &pr);
        if (lean_times(&a, pend + i, k, b, t))
            timing = "hiersah-lean";
        else
            for (size_t q = 0; q < k; q++) b[q] = runs[q].build_s, t[q] = runs[q].trace_s;
        for (size_t q = 0; q < k; q++) {
            hs_grid_cell_at(&o.g, pend[i + q], &c);
            hs_grid_record(&o.g, &c, &runs[q], b[q], t[q], f);
            if (o.json)
                hs_grid_record(&o.g, &c, &runs[q], b[q], t[q], stdout);
            else if (table)
                print_row(&o.g, &c, &runs[q], b[q]);
        }
        if (fflush(f) != 0 || ferror(f) || fsync(fileno(f)) != 0)
            cli_die(&a, CLI_USAGE, "%s: cannot write: %s", o.out, strerror(errno));
        hs_free(runs);
        hs_free(b);
        hs_free(t);
        i = j;
    }
    hs_prog_end(&pr);
    if (fclose(f) != 0) cli_die(&a, CLI_USAGE, "%s: cannot write", o.out);
    if (!o.quiet)
        fprintf(stderr, "hiersah sweep: %zu cells run, %zu were already in %s; times from %s\n", np,
                had, o.out, timing);
    hs_free(pend);
    return 0;
}
