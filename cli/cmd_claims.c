/* cli/cmd_claims.c: `hiersah check linear` (Observation 2), `hiersah
 * check lazy` (Observation 3): complexity claims measured on generated
 * scene families and judged by proofs_check/claim_linear.h and
 * proofs_check/claim_lazy.h; `check assumptions` and `check quality`
 * (Observation 1 and its assumptions, claim_assumptions.h,
 * claim_quality.h) on a family or FILE; `check cut` (the cut bound and
 * locality, claim_cut.h) on a family or FILE; `check all`, every check with its
 * defaults and one verdict table. cmd_check dispatches here.
 * Output: the points table, the fits and the verdict summary
 * (proofs_check/verdict.h); --json one hiersah-check/1 object instead;
 * --junit FILE also writes JUnit XML. Exit status: the verdict's (0
 * holds, 1 fails, 2 bad input, 3 assumptions not met). */
#include <stdlib.h>
#include <string.h>

#include "kdopts.h"
#include "proofs_check/claim_cut.h"
#include "proofs_check/claim_lazy.h"
#include "proofs_check/claim_linear.h"
#include "proofs_check/claim_quality.h"
#include "proofs_check/kd_exact.h"
#include "scenes/gen.h"

static void help_linear(FILE *f) {
    fprintf(
        f,
        "usage: hiersah check linear [--family F] [--kd M] [--base N] [--max N]\n"
        "                            [--points K] [--occluded-growth] [--json] [--junit FILE]\n"
        "                            [--quiet]\n"
        "\nObservation 2 (section 5.2): building from the input hierarchy is O(n).\n"
        "Builds the family eagerly at K sizes from N to MAX (geometric), counts the\n"
        "build work (exact, not timed) and chooses its class against n by AICc\n"
        "(analysis/fit.h). The claim holds when the class is n or slower (or every\n"
        "class above n loses by the margin), fails when it is n log n or faster;\n"
        "a fit that cannot decide fails too, asking for a wider range.\n"
        "Builders that read the hierarchy (registry option a: hier, hier-scan) are\n"
        "expected to hold; soup builders (sort, sort-clip, scan) are expected to be\n"
        "O(n log n) and fail: `--kd sort` is the negative control.\n"
        "Exit status: 0 holds, 1 fails, 2 bad input, 3 assumptions not met.\n\n"
        "  --family F         scene family (default courtyard)\n"
        "  --seed S           generator seed (default 1)\n"
        "  --base N           smallest n (default 20k)\n"
        "  --max N            largest n (default 320k)\n"
        "  --points K         sizes (default 5; 5 or more can decide)\n"
        "  --occluded-growth  grow n by occluded triangles at a fixed visible scene\n"
        "                     of N triangles (the paper's Figure 5) instead of\n"
        "                     generating the family at each size\n"
        "  --margin M         AICc margin that decides (default 6)\n"
        "  --json             one hiersah-check/1 JSON object on stdout\n"
        "  --junit FILE       also write JUnit XML to FILE\n"
        "  --quiet            no progress on stderr (shown only when stderr is a terminal)\n\n%s",
        cli_kd_help);
}

static void help_lazy(FILE *f) {
    fprintf(
        f,
        "usage: hiersah check lazy [--family F] [--kd M] [--n N] [--max N] [--points K]\n"
        "                          [--view V] [--res WxH] [--json] [--junit FILE] [--quiet]\n"
        "\nObservation 3 (section 6): a lazy build from the hierarchy is O(v + log n).\n"
        "Builds lazily by tracing one view and counts the work (exact), in two sweeps:\n"
        "  (a) n from N to MAX by occluded triangles (sealed out of every view) at\n"
        "      view V: v stays fixed, so the work must be flat (1 or log n);\n"
        "  (b) the camera moved from near to far at n = N: work must not grow\n"
        "      faster than v (undecided is reported: the camera moves v a few times);\n"
        "  (c) every point pooled: work = a + b v + c h(n) must need no term in n\n"
        "      beyond log n. The depth descended before the first visible primitive\n"
        "      (k-d depth of the first built leaf, input-hierarchy depth of the\n"
        "      referenced primitives) is reported per point as the log n term.\n"
        "Holds for lazy hier and hier-scan; lazy sort and scan (no hierarchy) must\n"
        "fail. v not fixed in (a), or v growing less than 2x in (b), is\n"
        "'assumptions not met' (exit 3). A fit that cannot decide fails.\n"
        "Exit status: 0 holds, 1 fails, 2 bad input, 3 assumptions not met.\n\n"
        "  --family F         scene family (default courtyard)\n"
        "  --seed S           generator seed (default 1)\n"
        "  --n N              scene triangles (default 100k)\n"
        "  --max N            (a): largest total n (default 1.6M)\n"
        "  --points K         points per sweep (default 6, at least 3)\n"
        "  --view V           (a): traced view (default near)\n"
        "  --res WxH          rays per point (default 256x192)\n"
        "  --margin M         AICc margin that decides (default 6)\n"
        "  --json             one hiersah-check/1 JSON object on stdout\n"
        "  --junit FILE       also write JUnit XML to FILE\n"
        "  --quiet            no progress on stderr (shown only when stderr is a terminal)\n\n%s",
        cli_kd_help);
}

/* Writes the result (summary or JSON, and JUnit) and returns its exit code. */
static int finish(const cli_args *a, const hs_check_result *r, int json, const char *junit) {
    if (json)
        hs_check_json(r, stdout);
    else
        hs_check_print(r, stdout);
    fflush(stdout);
    if (junit) {
        hs_err err = {{0}};
        const hs_check_result *rs[1] = {r};
        if (hs_check_junit_write(rs, 1, "hiersah.claims", junit, &err) != HS_OK)
            cli_die(a, CLI_USAGE, "%s", err.msg);
    }
    return hs_verdict_exit(r->verdict);
}

/* A run that could not measure: bad input (exit 2) as a result record, or
 * exit 3 for out of memory and internal errors. */
static int run_failed(const cli_args *a, hs_status st, const hs_err *err, hs_check_result *r,
                      const char *claim, const char *title, const char *section, int json,
                      const char *junit) {
    if (st != HS_ERR_INPUT && st != HS_ERR_LIMIT) cli_die(a, cli_code(st), "%s", err->msg);
    hs_err e2 = {{0}};
    hs_check_free(r);
    if (hs_check_init(r, claim, title, section, &e2) != HS_OK ||
        hs_check_set_verdict(r, HS_VERDICT_BAD_INPUT, &e2, "%s", err->msg) != HS_OK)
        cli_die(a, CLI_INTERNAL, "%s", e2.msg);
    fprintf(stderr, "hiersah %s: %s\n", a->verb, err->msg);
    int code = finish(a, r, json, junit);
    hs_check_free(r);
    return code;
}

static int check_linear(cli_args *a) {
    hs_claim_linear_opts o;
    hs_claim_linear_opts_default(&o);
    cli_builder cb;
    cli_builder_defaults(&cb);
    int json = 0;
    const char *junit = NULL, *v;
    while (a->i < a->argc) {
        if (cli_flag(a, "--help") || cli_flag(a, "-h")) {
            help_linear(stdout);
            return CLI_OK;
        }
        if (cli_flag(a, "--json")) {
            json = 1;
            continue;
        }
        if (cli_quiet_opt(a, NULL)) continue;
        if (cli_flag(a, "--occluded-growth")) {
            o.occluded_growth = 1;
            continue;
        }
        if (cli_opt(a, "--junit", &junit)) continue;
        if (cli_opt(a, "--family", &o.family)) continue;
        if (cli_opt(a, "--seed", &v)) {
            o.seed = cli_uint("--seed", v, 0, UINT64_MAX);
            continue;
        }
        if (cli_opt(a, "--base", &v)) {
            o.base = cli_uint("--base", v, 1, HS_GEN_MAX_N);
            continue;
        }
        if (cli_opt(a, "--max", &v)) {
            o.max_n = cli_uint("--max", v, 1, HS_GEN_MAX_N);
            continue;
        }
        if (cli_opt(a, "--points", &v)) {
            o.points = (unsigned)cli_uint("--points", v, 2, 100);
            continue;
        }
        if (cli_opt(a, "--margin", &v)) {
            o.fit.margin = cli_double("--margin", v, 1e-3, 1e6);
            continue;
        }
        if (cli_builder_opt(a, &cb)) continue;
        cli_die(a, CLI_USAGE, "unknown argument '%s' (see check linear --help)", a->argv[a->i]);
    }
    if (cb.p.lazy)
        cli_die(a, CLI_USAGE, "--lazy: check linear measures eager builds (see check lazy)");
    if (o.max_n <= o.base)
        cli_die(a, CLI_USAGE, "--max (%llu) must exceed --base (%llu)", o.max_n, o.base);
    if (!hs_gen_family_help(o.family)) cli_die(a, CLI_USAGE, "unknown family '%s'", o.family);
    o.builder = cb.b;
    o.accel = cb.p;
    o.progress = 1;
    hs_claim_linear x;
    hs_check_result r;
    hs_err err = {{0}};
    hs_status st = hs_claim_linear_run(&o, &x, &r, &err);
    if (st != HS_OK)
        return run_failed(a, st, &err, &r, "linear", HS_CLAIM_LINEAR_TITLE, HS_CLAIM_LINEAR_SECTION,
                          json, junit);
    if (!json) {
        printf("check linear: %s, %s (%s), %s growth\n", o.family, o.builder->name,
               x.from_hierarchy ? "reads the hierarchy: expected O(n)"
                                : "no hierarchy: expected O(n log n)",
               o.occluded_growth ? "occluded" : "family");
        hs_claim_linear_print(&x, stdout);
        printf("\n");
    }
    int code = finish(a, &r, json, junit);
    hs_claim_linear_free(&x);
    hs_check_free(&r);
    return code;
}

static int check_lazy(cli_args *a) {
    hs_claim_lazy_opts o;
    hs_claim_lazy_opts_default(&o);
    cli_builder cb;
    cli_builder_defaults(&cb);
    int json = 0;
    const char *junit = NULL, *v, *res = NULL;
    while (a->i < a->argc) {
        if (cli_flag(a, "--help") || cli_flag(a, "-h")) {
            help_lazy(stdout);
            return CLI_OK;
        }
        if (cli_flag(a, "--json")) {
            json = 1;
            continue;
        }
        if (cli_quiet_opt(a, NULL)) continue;
        if (cli_opt(a, "--junit", &junit)) continue;
        if (cli_opt(a, "--family", &o.family)) continue;
        if (cli_opt(a, "--view", &o.view)) continue;
        if (cli_opt(a, "--res", &res)) continue;
        if (cli_opt(a, "--seed", &v)) {
            o.seed = cli_uint("--seed", v, 0, UINT64_MAX);
            continue;
        }
        if (cli_opt(a, "--n", &v)) {
            o.n = cli_uint("--n", v, 1, HS_GEN_MAX_N);
            continue;
        }
        if (cli_opt(a, "--max", &v)) {
            o.max_n = cli_uint("--max", v, 1, HS_GEN_MAX_N);
            continue;
        }
        if (cli_opt(a, "--points", &v)) {
            o.points = (unsigned)cli_uint("--points", v, 3, 100);
            continue;
        }
        if (cli_opt(a, "--margin", &v)) {
            o.fit.margin = cli_double("--margin", v, 1e-3, 1e6);
            continue;
        }
        if (cli_builder_opt(a, &cb)) continue;
        cli_die(a, CLI_USAGE, "unknown argument '%s' (see check lazy --help)", a->argv[a->i]);
    }
    if (res) cli_res(a, res, &o.w, &o.h);
    if (o.max_n <= o.n) cli_die(a, CLI_USAGE, "--max (%llu) must exceed --n (%llu)", o.max_n, o.n);
    if (!hs_gen_family_help(o.family)) cli_die(a, CLI_USAGE, "unknown family '%s'", o.family);
    o.builder = cb.b;
    o.accel = cb.p;
    o.accel.lazy = 1;
    o.progress = 1;
    hs_claim_lazy x;
    hs_check_result r;
    hs_err err = {{0}};
    hs_status st = hs_claim_lazy_run(&o, &x, &r, &err);
    if (st != HS_OK)
        return run_failed(a, st, &err, &r, "lazy", HS_CLAIM_LAZY_TITLE, HS_CLAIM_LAZY_SECTION, json,
                          junit);
    if (!json) {
        printf("check lazy: %s, %s (lazy; %s), %ux%u rays\n", o.family, o.builder->name,
               x.from_hierarchy ? "reads the hierarchy: expected to hold"
                                : "no hierarchy: expected to grow with n",
               o.w, o.h);
        hs_claim_lazy_print(&x, stdout);
        printf("\n");
    }
    int code = finish(a, &r, json, junit);
    hs_claim_lazy_free(&x);
    hs_check_free(&r);
    return code;
}

/* ==== check assumptions, check quality ================================= */

static void help_obs1(FILE *f, int quality) {
    if (quality)
        fprintf(f,
                "usage: hiersah check quality [FILE|--family F] [--kd M] [--a A] [--Q Q]\n"
                "                             [--tol T] [--reading binary|fanout] [--samples K]\n"
                "                             [--json] [--junit FILE] [--quiet]\n"
                "\nObservation 1 (section 5.1): if the full SAH tree has q <= Q and assumptions\n"
                "1 and 2 hold, the tree built from the hierarchy has q' <= Q. Q is 0.85 unless\n"
                "--Q (--Q sort: q of the full SAH tree); measures q of the full SAH tree\n"
                "(`sort`) and q' (the --kd tree, default hier-scan), both q = (C_SAM / K_I / (2 "
                "n))^(1 / log2 n) (docs/definitions.md),\n"
                "after running the assumption checks of `check assumptions`. When an\n"
                "assumption fails the claim is not tested: exit 3. Else holds when\n"
                "q' <= Q + T, fails otherwise.\n"
                "Exit status: 0 holds, 1 fails, 2 bad input, 3 assumptions not met.\n\n");
    else
        fprintf(f, "usage: hiersah check assumptions [FILE|--family F] [--kd M] [--a A] [--Q Q]\n"
                   "                                 [--reading binary|fanout] [--samples K]\n"
                   "                                 [--json] [--junit FILE] [--quiet]\n"
                   "\nThe assumptions of Observation 1 (section 5.1), against Q (default 0.85;\n"
                   "--Q sort: q of the full SAH tree, `sort`, on the same scene):\n"
                   "  1. the input hierarchy's own quality q_I <= Q. Reading used by default:\n"
                   "     binary, q_I with F = 2 (the output tree's own measure). The literal\n"
                   "     reading F = F_I (--reading fanout) divides by log_F_I n with F_I the\n"
                   "     largest fanout (a mesh of thousands of triangles) and gives q_I near 0\n"
                   "     on every family, good or random: it cannot fail. Both are printed.\n"
                   "  2. an SAH tree over each refined collection of x < a + F_I cut nodes has\n"
                   "     q <= Q: the --kd tree (from-hierarchy) is walked, each node's cut is\n"
                   "     reproduced (parent's cut in the node's region, refined FIFO to >= a),\n"
                   "     up to K collections holding a hierarchy node are sampled, and `sort`\n"
                   "     builds an SAH tree over their boxes (clipped to the node); q with n = x.\n"
                   "     It holds when at most --a2-tolerance (default 1%%) of them exceed Q.\n"
                   "     The worst collections are named (output node path, hierarchy path).\n"
                   "Exit status: 0 both hold, 1 one fails, 2 bad input.\n\n");
    fprintf(f,
            "  FILE | --family F  scene (default --family courtyard --n 100k)\n"
            "  --Q Q|sort         quality bound in (0, 1] (default 0.85: above every full\n"
            "                     SAH tree measured, below a one-leaf tree over more than 71\n"
            "                     elements); sort: q of the full SAH tree (the strictest)\n"
            "  --a2-tolerance F   fraction of sampled collections that may exceed Q\n"
            "                     (default 0.01; 0: every one must meet it)\n"
            "  --reading R        assumption 1: binary (default) or fanout\n"
            "  --samples K        collections evaluated at most (default 1000)\n"
            "%s"
            "  --json             one hiersah-check/1 JSON object per check on stdout\n"
            "  --junit FILE       also write JUnit XML to FILE\n"
            "  --quiet            no progress on stderr (shown only when stderr is a "
            "terminal)\n\n%s\n%s",
            quality ? "  --tol T            q' <= Q + T (default 0)\n" : "", cli_scene_help,
            cli_kd_help);
}

/* The scene options and the assumption options shared by assumptions,
 * quality and all; returns 1 if argv[i] was one. */
typedef struct obs1_args {
    cli_scene_src src;
    cli_builder cb;
    hs_claim_quality_opts q;
} obs1_args;

static void obs1_defaults(obs1_args *o) {
    memset(o, 0, sizeof *o);
    cli_builder_defaults(&o->cb);
    hs_claim_quality_opts_default(&o->q);
}

static int obs1_opt(cli_args *a, obs1_args *o, int quality) {
    const char *v;
    if (cli_opt(a, "--Q", &v)) {
        o->q.as.Q = !strcmp(v, "sort") ? NAN : cli_double("--Q", v, 1e-9, 1.0);
        return 1;
    }
    if (cli_opt(a, "--a2-tolerance", &v)) {
        o->q.as.a2_tolerance = cli_double("--a2-tolerance", v, 0, 0.5);
        return 1;
    }
    if (quality && cli_opt(a, "--tol", &v)) {
        o->q.tol = cli_double("--tol", v, 0, 1.0);
        return 1;
    }
    if (cli_opt(a, "--samples", &v)) {
        o->q.as.samples = (unsigned)cli_uint("--samples", v, 1, 1u << 24);
        return 1;
    }
    if (cli_opt(a, "--reading", &v)) {
        if (!strcmp(v, "binary"))
            o->q.as.reading = HS_A1_BINARY;
        else if (!strcmp(v, "fanout"))
            o->q.as.reading = HS_A1_FANOUT;
        else
            cli_die(a, CLI_USAGE, "--reading: binary or fanout, not '%s'", v);
        return 1;
    }
    if (cli_scene_opt(a, &o->src) || cli_builder_opt(a, &o->cb)) return 1;
    if (a->argv[a->i][0] != '-') {
        if (o->src.file) cli_die(a, CLI_USAGE, "more than one FILE given ('%s')", a->argv[a->i]);
        o->src.file = a->argv[a->i++];
        return 1;
    }
    return 0;
}

/* Loads the scene (default family courtyard at 100k) and fixes the
 * options; *input describes it. */
static hs_scene *obs1_load(cli_args *a, obs1_args *o, hs_hier **h, char *input, size_t cap) {
    if (!o->src.file && !o->src.family) o->src.family = "courtyard";
    if (o->src.family && !o->src.n) o->src.n = 100000;
    if (o->cb.p.lazy)
        cli_die(a, CLI_USAGE, "--lazy: the assumption and quality checks build eagerly");
    hs_scene *s = cli_scene_load(a, &o->src, h);
    if (o->src.file)
        snprintf(input, cap, "%s (%u triangles)", o->src.file, (*h)->ntris);
    else
        snprintf(input, cap, "%s seed %llu, %u triangles", o->src.family,
                 o->src.seed ? o->src.seed : 1, (*h)->ntris);
    o->q.as.builder = o->cb.b;
    o->q.as.accel = o->cb.p;
    return s;
}

/* Writes several results (summaries or JSON lines, and one JUnit suite). */
static int finish_all(const cli_args *a, hs_check_result *const *rs, size_t n, int json,
                      const char *junit) {
    hs_verdict v[16];
    for (size_t i = 0; i < n; i++) {
        if (json)
            hs_check_json(rs[i], stdout);
        else {
            hs_check_print(rs[i], stdout);
            if (i + 1 < n) printf("\n");
        }
        v[i] = rs[i]->verdict;
    }
    fflush(stdout);
    if (junit) {
        hs_err err = {{0}};
        if (hs_check_junit_write((const hs_check_result *const *)rs, n, "hiersah.claims", junit,
                                 &err) != HS_OK)
            cli_die(a, CLI_USAGE, "%s", err.msg);
    }
    return hs_verdict_exit(hs_verdict_worst(v, n));
}

static int check_obs1(cli_args *a, int quality) {
    obs1_args o;
    obs1_defaults(&o);
    int json = 0;
    const char *junit = NULL;
    while (a->i < a->argc) {
        if (cli_flag(a, "--help") || cli_flag(a, "-h")) {
            help_obs1(stdout, quality);
            return CLI_OK;
        }
        if (cli_flag(a, "--json")) {
            json = 1;
            continue;
        }
        if (cli_quiet_opt(a, NULL)) continue;
        if (cli_opt(a, "--junit", &junit)) continue;
        if (obs1_opt(a, &o, quality)) continue;
        cli_die(a, CLI_USAGE, "unknown argument '%s' (see %s --help)", a->argv[a->i], a->verb);
    }
    hs_hier *h = NULL;
    char input[512];
    hs_scene *s = obs1_load(a, &o, &h, input, sizeof input);
    o.q.as.progress = 1;
    hs_claim_assumptions x;
    hs_check_result ar, qr;
    memset(&qr, 0, sizeof qr);
    hs_err err = {{0}};
    hs_status st = quality ? hs_claim_quality_run(&o.q, h, s, input, &x, &ar, &qr, &err)
                           : hs_claim_assumptions_run(&o.q.as, h, s, input, &x, &ar, &err);
    hs_hier_free(h);
    hs_scene_free(s);
    if (st != HS_OK) {
        hs_check_free(&ar);
        if (quality)
            return run_failed(a, st, &err, &qr, "quality", HS_CLAIM_QUALITY_TITLE,
                              HS_CLAIM_QUALITY_SECTION, json, junit);
        return run_failed(a, st, &err, &ar, "assumptions", HS_CLAIM_ASSUMPTIONS_TITLE,
                          HS_CLAIM_ASSUMPTIONS_SECTION, json, junit);
    }
    if (!json) {
        printf("check %s: %s, %s (a %u); assumption 1 read with F = %s\n",
               quality ? "quality" : "assumptions", input, x.builder, x.a,
               x.reading == HS_A1_BINARY
                   ? "2 (binary: the output tree's measure; F = F_I gives "
                     "q_I near 0 everywhere and cannot fail)"
                   : "F_I (fanout: the literal form; cannot fail in practice)");
        hs_claim_assumptions_print(&x, stdout);
        printf("\n");
    }
    int code;
    if (quality) {
        hs_check_result *rs[2] = {&ar, &qr};
        /* the verdict is the observation's; the assumptions' record is shown
         * beside it */
        (void)finish_all(a, rs, 2, json, junit);
        code = hs_verdict_exit(qr.verdict);
    } else {
        code = finish(a, &ar, json, junit);
    }
    hs_check_free(&ar);
    hs_check_free(&qr);
    return code;
}

/* ==== check cut ========================================================= */

static void help_cut(FILE *f) {
    fprintf(f,
            "usage: hiersah check cut [FILE|--family F] [--kd M] [--a A] [--dig D] [--lazy]\n"
            "                         [--json] [--junit FILE] [--quiet]\n"
            "\nThe cut of the from-hierarchy build (section 5): every split is chosen from\n"
            "a cut of x < a + F_I elements (or fewer when everything is refined), and the\n"
            "builder never reads below the cut. The --kd tree (a from-hierarchy builder,\n"
            "default hier-scan) is built with a record of every output node's starting\n"
            "cut, the node and primitive records it reads, the nodes it refines and the\n"
            "cut it splits (builders/build_record.h); the record is replayed against the\n"
            "hierarchy alone (proofs_check/claim_cut.h): a node read only inside the cut\n"
            "or below a node refined there, a primitive only when its node was refined\n"
            "there, refinements only of cut nodes, children's cuts inside their parent's,\n"
            "and x < a + F_I (section-9 allowance cuts: x < dig (a + F_I) + F_I; cuts\n"
            "below a safety-net split hold primitives only). --lazy expands the whole\n"
            "tree, node by node, as traversal would. Exit status: 0 holds, 1 fails, 2\n"
            "bad input (e.g. a soup builder, which records nothing).\n\n"
            "  FILE | --family F  scene (default --family courtyard --n 100k)\n"
            "  --json             one hiersah-check/1 JSON object on stdout\n"
            "  --junit FILE       also write JUnit XML to FILE\n"
            "  --quiet            no progress on stderr (shown only when stderr is a "
            "terminal)\n\n%s\n%s",
            cli_scene_help, cli_kd_help);
}

/* check cut on scene h as a result record (x as measured). */
static hs_status run_cut(const cli_builder *cb, const hs_hier *h, const char *input,
                         hs_claim_cut *x, hs_check_result *r, hs_err *err) {
    hs_claim_cut_opts co;
    hs_claim_cut_opts_default(&co);
    co.builder = cb->b;
    co.accel = cb->p;
    double t0 = hs_now();
    hs_status st = hs_claim_cut_run(&co, h, input, x, r, err);
    if (st == HS_OK) r->seconds = hs_now() - t0;
    return st;
}

static int check_cut(cli_args *a) {
    cli_scene_src src;
    memset(&src, 0, sizeof src);
    cli_builder cb;
    cli_builder_defaults(&cb);
    int json = 0;
    const char *junit = NULL;
    while (a->i < a->argc) {
        if (cli_flag(a, "--help") || cli_flag(a, "-h")) {
            help_cut(stdout);
            return CLI_OK;
        }
        if (cli_flag(a, "--json")) {
            json = 1;
            continue;
        }
        if (cli_quiet_opt(a, NULL)) continue;
        if (cli_opt(a, "--junit", &junit)) continue;
        if (cli_scene_opt(a, &src) || cli_builder_opt(a, &cb)) continue;
        if (a->argv[a->i][0] != '-') {
            if (src.file) cli_die(a, CLI_USAGE, "more than one FILE given ('%s')", a->argv[a->i]);
            src.file = a->argv[a->i++];
            continue;
        }
        cli_die(a, CLI_USAGE, "unknown argument '%s' (see check cut --help)", a->argv[a->i]);
    }
    if (!src.file && !src.family) src.family = "courtyard";
    if (src.family && !src.n) src.n = 100000;
    hs_hier *h = NULL;
    hs_scene *s = cli_scene_load(a, &src, &h);
    char input[512];
    if (src.file)
        snprintf(input, sizeof input, "%s (%u triangles)", src.file, h->ntris);
    else
        snprintf(input, sizeof input, "%s seed %llu, %u triangles", src.family,
                 src.seed ? src.seed : 1, h->ntris);
    hs_claim_cut x;
    hs_check_result r;
    hs_err err = {{0}};
    hs_status st = run_cut(&cb, h, input, &x, &r, &err);
    hs_hier_free(h);
    hs_scene_free(s);
    if (st != HS_OK)
        return run_failed(a, st, &err, &r, "cut", HS_CLAIM_CUT_TITLE, HS_CLAIM_CUT_SECTION, json,
                          junit);
    if (!json) {
        printf("check cut: %s, %s%s (a %u, F_I %u, dig %u)\n", input, cb.b->name,
               cb.p.lazy ? " lazy, expanded whole" : "", x.a, x.f_i, x.dig);
        for (unsigned i = 0; i < x.nexamples; i++) printf("  violation: %s\n", x.example[i]);
        printf("\n");
    }
    int code = finish(a, &r, json, junit);
    hs_check_free(&r);
    return code;
}

/* ==== check all ========================================================= */

static void help_all(FILE *f) {
    fprintf(f,
            "usage: hiersah check all [FILE|--family F] [--n N] [--kd M] [--rays M] [--quick]\n"
            "                         [--json] [--junit FILE] [--quiet]\n"
            "\nRuns every claim check with its defaults and prints one verdict table:\n"
            "  kd           exact leaf contents and first hits (check kd, --rays rays)\n"
            "  linear       Observation 2 (check linear; generated family only)\n"
            "  lazy         Observation 3 (check lazy; generated family only)\n"
            "  assumptions  assumptions 1 and 2 of Observation 1 (check assumptions)\n"
            "  quality      Observation 1 (check quality)\n"
            "  cut          the cut bound and locality (check cut; from-hierarchy --kd)\n"
            "kd, assumptions, quality and cut run on the scene (default --family courtyard\n"
            "--n 100k); linear and lazy grow the family themselves and are left out for\n"
            "a FILE. --quick shrinks linear (10k..160k) and lazy (n sweep 100k..800k)\n"
            "for smoke tests. Exit status: the worst verdict (bad input > fails >\n"
            "assumptions not met > holds): 0, 1, 2, 3.\n\n"
            "  --rays M           kd: sampled rays (default 200)\n"
            "  --quick            small linear and lazy ranges\n"
            "  --json             one hiersah-check/1 JSON object per check (JSON Lines)\n"
            "  --junit FILE       one JUnit testsuite with every check\n"
            "  --quiet            no progress on stderr (shown only when stderr is a "
            "terminal)\n\n%s\n%s",
            cli_scene_help, cli_kd_help);
}

#define TRYR(e)                             \
    do {                                    \
        if ((st = (e)) != HS_OK) return st; \
    } while (0)

/* check kd as a result record: exact leaves and first hits. */
static hs_status run_kd(const obs1_args *o, const hs_hier *h, const char *input, uint64_t rays,
                        hs_check_result *r, hs_err *err) {
    hs_status st = hs_check_init(r, "kd",
                                 "k-d tree leaves hold exactly the primitives meeting "
                                 "their voxel, first hits equal the exact oracle",
                                 "section 2 (structure soundness; exact CGAL check)", err);
    if (st != HS_OK) return st;
    TRYR(hs_check_set_input(r, input, err));
    double t0 = hs_now();
    hs_accel *t = NULL;
    hs_accel_params p = o->cb.p;
    p.lazy = 0;
    TRYR(hs_accel_build(o->cb.b, h, &p, NULL, &t, err));
    hs_kd_rays_report rr;
    memset(&rr, 0, sizeof rr);
    hs_kd_rays_opts ro;
    memset(&ro, 0, sizeof ro);
    ro.rays = rays;
    ro.seed = o->src.seed ? o->src.seed : 1;
    ro.eps = 0x1p-18;
    if (rays) st = hs_proof_kd_rays(t, &ro, &rr, err);
    hs_kd_exact_opts xo = {-1, 0, 0, 0};
    hs_kd_exact_report xr;
    memset(&xr, 0, sizeof xr);
    if (st == HS_OK) st = hs_proof_kd_exact(t, &xo, &xr, err);
    hs_accel_free(t);
    if (st != HS_OK) return st;
    r->seconds = hs_now() - t0;
    TRYR(hs_check_add_str(r, "builder", o->cb.b->name, err));
    TRYR(hs_check_add_int(r, "leaves", (int64_t)xr.leaves, NULL, err));
    TRYR(hs_check_add_int(r, "leaf_violations", (int64_t)xr.violations, NULL, err));
    TRYR(hs_check_add_int(r, "rays", (int64_t)rr.rays, NULL, err));
    TRYR(hs_check_add_int(r, "ray_failures", (int64_t)rr.failures, NULL, err));
    TRYR(hs_check_add_int(r, "rays_excused",
                          (int64_t)(rr.count[HS_KDR_NEAR_TIE] + rr.count[HS_KDR_BOUNDARY]), NULL,
                          err));
    uint64_t excused = rr.count[HS_KDR_NEAR_TIE] + rr.count[HS_KDR_BOUNDARY];
    double frac = rr.rays ? (double)excused / (double)rr.rays : 0.0;
    TRYR(hs_check_set_bound(r, 0, err,
                            "0 leaf violations, 0 ray failures, at most %.0f%% of the rays excused",
                            100 * HS_KD_MAX_EXCUSED_DEFAULT));
    int holds = xr.holds && (!rays || (rr.holds && frac <= HS_KD_MAX_EXCUSED_DEFAULT));
    return hs_check_set_verdict(
        r, holds ? HS_VERDICT_HOLDS : HS_VERDICT_FAILS, err,
        "%llu leaf violations over %llu leaves, %llu of %llu rays wrong "
        "(%llu excused)",
        (unsigned long long)xr.violations, (unsigned long long)xr.leaves,
        (unsigned long long)rr.failures, (unsigned long long)rr.rays,
        (unsigned long long)(rr.count[HS_KDR_NEAR_TIE] + rr.count[HS_KDR_BOUNDARY]));
}

/* A result that could not be measured, as bad_input. */
static void as_bad(hs_check_result *r, const char *claim, const char *title, const char *section,
                   const hs_err *err) {
    hs_err e2 = {{0}};
    hs_check_free(r);
    if (hs_check_init(r, claim, title, section, &e2) != HS_OK ||
        hs_check_set_verdict(r, HS_VERDICT_BAD_INPUT, &e2, "%s", err->msg) != HS_OK)
        exit(CLI_INTERNAL);
}

/* The table's key figure of a result. */
static void key_figure(const hs_check_result *r, char *out, size_t cap) {
    const hs_check_value *v1, *v2, *v3;
    out[0] = 0;
    if (!strcmp(r->claim, "kd") && (v1 = hs_check_find(r, "leaf_violations")) &&
        (v2 = hs_check_find(r, "ray_failures")))
        snprintf(out, cap, "%lld leaf violations, %lld ray failures", (long long)v1->i,
                 (long long)v2->i);
    else if (!strcmp(r->claim, "linear") && (v1 = hs_check_find(r, "fit_class")))
        snprintf(out, cap, "work ~ %s", v1->str);
    else if (!strcmp(r->claim, "lazy") && (v1 = hs_check_find(r, "fit_lazy_class")) &&
             (v2 = hs_check_find(r, "fit_n_class")))
        snprintf(out, cap, "work ~ %s; at fixed v ~ %s", v1->str, v2->str);
    else if (!strcmp(r->claim, "assumptions") && (v1 = hs_check_find(r, "q_i")) &&
             (v2 = hs_check_find(r, "a2_q_max")) && (v3 = hs_check_find(r, "big_q")))
        snprintf(out, cap, "q_I %.4f, worst collection %.4f, Q %.4f", v1->num, v2->num, v3->num);
    else if (!strcmp(r->claim, "cut") && (v1 = hs_check_find(r, "x_max_plain")) &&
             (v2 = hs_check_find(r, "reads_below_cut")) && (v3 = hs_check_find(r, "f_i")))
        snprintf(out, cap, "largest cut %lld (a + F_I = %lld), %lld reads below it",
                 (long long)v1->i, (long long)(v3->i + hs_check_find(r, "a")->i), (long long)v2->i);
    else if (!strcmp(r->claim, "quality") && (v1 = hs_check_find(r, "q_prime")) &&
             (v2 = hs_check_find(r, "big_q")))
        snprintf(out, cap, "q' %.4f, Q %.4f", v1->num, v2->num);
    if (!out[0]) snprintf(out, cap, "%.60s", r->reason ? r->reason : "");
}

static int check_all(cli_args *a) {
    obs1_args o;
    obs1_defaults(&o);
    int json = 0, quick = 0;
    const char *junit = NULL, *v;
    uint64_t rays = 200;
    while (a->i < a->argc) {
        if (cli_flag(a, "--help") || cli_flag(a, "-h")) {
            help_all(stdout);
            return CLI_OK;
        }
        if (cli_flag(a, "--json")) {
            json = 1;
            continue;
        }
        if (cli_quiet_opt(a, NULL)) continue;
        if (cli_flag(a, "--quick")) {
            quick = 1;
            continue;
        }
        if (cli_opt(a, "--junit", &junit)) continue;
        if (cli_opt(a, "--rays", &v)) {
            rays = cli_uint("--rays", v, 0, 1ull << 32);
            continue;
        }
        if (obs1_opt(a, &o, 0)) continue;
        cli_die(a, CLI_USAGE, "unknown argument '%s' (see check all --help)", a->argv[a->i]);
    }
    hs_hier *h = NULL;
    char input[512];
    hs_scene *s = obs1_load(a, &o, &h, input, sizeof input);
    hs_check_result res[6];
    hs_check_result *rs[6];
    size_t n = 0;
    memset(res, 0, sizeof res);
    hs_err err = {{0}};
    hs_status st;
    /* kd */
    if (!json) fprintf(stderr, "check all: kd\n");
    if ((st = run_kd(&o, h, input, rays, &res[n], &err)) != HS_OK) {
        if (st != HS_ERR_INPUT && st != HS_ERR_LIMIT) cli_die(a, cli_code(st), "kd: %s", err.msg);
        as_bad(&res[n], "kd", "k-d tree exact check", "section 2", &err);
    }
    rs[n] = &res[n];
    n++;
    if (o.src.family) {
        hs_claim_linear_opts lo;
        hs_claim_linear_opts_default(&lo);
        lo.family = o.src.family;
        lo.seed = o.src.seed ? o.src.seed : 1;
        lo.builder = o.cb.b;
        lo.accel = o.cb.p;
        lo.progress = 1;
        if (quick) {
            lo.base = 10000;
            lo.max_n = 160000;
        }
        hs_claim_linear lx;
        if (!json) fprintf(stderr, "check all: linear\n");
        if ((st = hs_claim_linear_run(&lo, &lx, &res[n], &err)) != HS_OK) {
            if (st != HS_ERR_INPUT && st != HS_ERR_LIMIT)
                cli_die(a, cli_code(st), "linear: %s", err.msg);
            as_bad(&res[n], "linear", HS_CLAIM_LINEAR_TITLE, HS_CLAIM_LINEAR_SECTION, &err);
        } else {
            hs_claim_linear_free(&lx);
        }
        rs[n] = &res[n];
        n++;
        hs_claim_lazy_opts zo;
        hs_claim_lazy_opts_default(&zo);
        zo.family = o.src.family;
        zo.seed = lo.seed;
        if (o.cb.b->options & HS_AOPT_LAZY) {
            zo.builder = o.cb.b;
            zo.accel = o.cb.p;
            zo.accel.lazy = 1;
        }
        zo.progress = 1;
        if (quick) {
            zo.max_n = 800000;
        }
        hs_claim_lazy zx;
        if (!json) fprintf(stderr, "check all: lazy\n");
        if ((st = hs_claim_lazy_run(&zo, &zx, &res[n], &err)) != HS_OK) {
            if (st != HS_ERR_INPUT && st != HS_ERR_LIMIT)
                cli_die(a, cli_code(st), "lazy: %s", err.msg);
            as_bad(&res[n], "lazy", HS_CLAIM_LAZY_TITLE, HS_CLAIM_LAZY_SECTION, &err);
        } else {
            hs_claim_lazy_free(&zx);
        }
        rs[n] = &res[n];
        n++;
    } else if (!json) {
        fprintf(stderr, "check all: linear and lazy need a generated family (--family); not run "
                        "on a FILE\n");
    }
    if (!json) fprintf(stderr, "check all: assumptions, quality\n");
    o.q.as.progress = 1;
    hs_claim_assumptions x;
    st = hs_claim_quality_run(&o.q, h, s, input, &x, &res[n], &res[n + 1], &err);
    if (st != HS_OK) {
        if (st != HS_ERR_INPUT && st != HS_ERR_LIMIT)
            cli_die(a, cli_code(st), "assumptions: %s", err.msg);
        as_bad(&res[n], "assumptions", HS_CLAIM_ASSUMPTIONS_TITLE, HS_CLAIM_ASSUMPTIONS_SECTION,
               &err);
        as_bad(&res[n + 1], "quality", HS_CLAIM_QUALITY_TITLE, HS_CLAIM_QUALITY_SECTION, &err);
    }
    rs[n] = &res[n];
    rs[n + 1] = &res[n + 1];
    n += 2;
    if (o.cb.b->options & HS_AOPT_A) {
        if (!json) fprintf(stderr, "check all: cut\n");
        hs_claim_cut cx;
        if ((st = run_cut(&o.cb, h, input, &cx, &res[n], &err)) != HS_OK) {
            if (st != HS_ERR_INPUT && st != HS_ERR_LIMIT)
                cli_die(a, cli_code(st), "cut: %s", err.msg);
            as_bad(&res[n], "cut", HS_CLAIM_CUT_TITLE, HS_CLAIM_CUT_SECTION, &err);
        }
        rs[n] = &res[n];
        n++;
    } else if (!json) {
        fprintf(stderr, "check all: cut applies to from-hierarchy builders; not run for %s\n",
                o.cb.b->name);
    }
    hs_hier_free(h);
    hs_scene_free(s);
    int code;
    if (json) {
        code = finish_all(a, rs, n, 1, junit);
    } else {
        hs_verdict vs[6];
        printf("check all: %s, %s\n\n", input, o.cb.b->name);
        printf("%-12s %-20s %8s  %s\n", "claim", "verdict", "seconds", "key figure");
        for (size_t i = 0; i < n; i++) {
            char kf[256];
            key_figure(rs[i], kf, sizeof kf);
            printf("%-12s %-20s %8.1f  %s\n", rs[i]->claim, hs_verdict_key(rs[i]->verdict),
                   rs[i]->seconds == rs[i]->seconds ? rs[i]->seconds : 0.0, kf);
            vs[i] = rs[i]->verdict;
        }
        hs_verdict w = hs_verdict_worst(vs, n);
        printf("\nworst        %s (exit %d)\n", hs_verdict_key(w), hs_verdict_exit(w));
        for (size_t i = 0; i < n; i++)
            printf("  %s: %s\n", rs[i]->claim, rs[i]->reason ? rs[i]->reason : "");
        if (junit) {
            if (hs_check_junit_write((const hs_check_result *const *)rs, n, "hiersah.claims", junit,
                                     &err) != HS_OK)
                cli_die(a, CLI_USAGE, "%s", err.msg);
        }
        code = hs_verdict_exit(w);
    }
    for (size_t i = 0; i < n; i++) hs_check_free(&res[i]);
    return code;
}

int cmd_check_claim(int argc, char **argv) {
    cli_args a = {argc, 2, argv, "check"};
    if (!strcmp(argv[1], "linear")) {
        a.verb = "check linear";
        return check_linear(&a);
    }
    if (!strcmp(argv[1], "assumptions")) {
        a.verb = "check assumptions";
        return check_obs1(&a, 0);
    }
    if (!strcmp(argv[1], "quality")) {
        a.verb = "check quality";
        return check_obs1(&a, 1);
    }
    if (!strcmp(argv[1], "cut")) {
        a.verb = "check cut";
        return check_cut(&a);
    }
    if (!strcmp(argv[1], "all")) {
        a.verb = "check all";
        return check_all(&a);
    }
    a.verb = "check lazy";
    return check_lazy(&a);
}
