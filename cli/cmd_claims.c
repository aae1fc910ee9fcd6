/* cli/cmd_claims.c: `hiersah check linear` (Observation 2) and `hiersah
 * check lazy` (Observation 3): complexity claims measured on generated
 * scene families and judged by proofs_check/claim_linear.h and
 * proofs_check/claim_lazy.h. cmd_check dispatches here.
 * Output: the points table, the fits and the verdict summary
 * (proofs_check/verdict.h); --json one hiersah-check/1 object instead;
 * --junit FILE also writes JUnit XML. Exit status: the verdict's (0
 * holds, 1 fails, 2 bad input, 3 assumptions not met). */
#include <stdlib.h>
#include <string.h>

#include "kdopts.h"
#include "proofs_check/claim_lazy.h"
#include "proofs_check/claim_linear.h"
#include "scenes/gen.h"

static void help_linear(FILE *f) {
    fprintf(f,
            "usage: hiersah check linear [--family F] [--kd M] [--base N] [--max N]\n"
            "                            [--points K] [--occluded-growth] [--json] [--junit FILE]\n"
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
            "  --junit FILE       also write JUnit XML to FILE\n\n%s",
            cli_kd_help);
}

static void help_lazy(FILE *f) {
    fprintf(f,
            "usage: hiersah check lazy [--family F] [--kd M] [--n N] [--max N] [--points K]\n"
            "                          [--view V] [--res WxH] [--json] [--junit FILE]\n"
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
            "  --junit FILE       also write JUnit XML to FILE\n\n%s",
            cli_kd_help);
}

/* Writes the result (summary or JSON, and JUnit) and returns its exit code. */
static int finish(const cli_args *a, const hs_check_result *r, int json, const char *junit) {
    if (json) hs_check_json(r, stdout);
    else hs_check_print(r, stdout);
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
        if (cli_flag(a, "--help") || cli_flag(a, "-h")) { help_linear(stdout); return CLI_OK; }
        if (cli_flag(a, "--json")) { json = 1; continue; }
        if (cli_flag(a, "--occluded-growth")) { o.occluded_growth = 1; continue; }
        if (cli_opt(a, "--junit", &junit)) continue;
        if (cli_opt(a, "--family", &o.family)) continue;
        if (cli_opt(a, "--seed", &v)) { o.seed = cli_uint("--seed", v, 0, UINT64_MAX); continue; }
        if (cli_opt(a, "--base", &v)) { o.base = cli_uint("--base", v, 1, HS_GEN_MAX_N); continue; }
        if (cli_opt(a, "--max", &v)) { o.max_n = cli_uint("--max", v, 1, HS_GEN_MAX_N); continue; }
        if (cli_opt(a, "--points", &v)) { o.points = (unsigned)cli_uint("--points", v, 2, 100); continue; }
        if (cli_opt(a, "--margin", &v)) { o.fit.margin = cli_double("--margin", v, 1e-3, 1e6); continue; }
        if (cli_builder_opt(a, &cb)) continue;
        cli_die(a, CLI_USAGE, "unknown argument '%s' (see check linear --help)", a->argv[a->i]);
    }
    if (cb.p.lazy) cli_die(a, CLI_USAGE, "--lazy: check linear measures eager builds (see check lazy)");
    if (o.max_n <= o.base) cli_die(a, CLI_USAGE, "--max (%llu) must exceed --base (%llu)", o.max_n, o.base);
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
        if (cli_flag(a, "--help") || cli_flag(a, "-h")) { help_lazy(stdout); return CLI_OK; }
        if (cli_flag(a, "--json")) { json = 1; continue; }
        if (cli_opt(a, "--junit", &junit)) continue;
        if (cli_opt(a, "--family", &o.family)) continue;
        if (cli_opt(a, "--view", &o.view)) continue;
        if (cli_opt(a, "--res", &res)) continue;
        if (cli_opt(a, "--seed", &v)) { o.seed = cli_uint("--seed", v, 0, UINT64_MAX); continue; }
        if (cli_opt(a, "--n", &v)) { o.n = cli_uint("--n", v, 1, HS_GEN_MAX_N); continue; }
        if (cli_opt(a, "--max", &v)) { o.max_n = cli_uint("--max", v, 1, HS_GEN_MAX_N); continue; }
        if (cli_opt(a, "--points", &v)) { o.points = (unsigned)cli_uint("--points", v, 3, 100); continue; }
        if (cli_opt(a, "--margin", &v)) { o.fit.margin = cli_double("--margin", v, 1e-3, 1e6); continue; }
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
                                : "no hierarchy: expected to grow with n", o.w, o.h);
        hs_claim_lazy_print(&x, stdout);
        printf("\n");
    }
    int code = finish(a, &r, json, junit);
    hs_claim_lazy_free(&x);
    hs_check_free(&r);
    return code;
}

int cmd_check_claim(int argc, char **argv) {
    cli_args a = {argc, 2, argv, "check"};
    if (!strcmp(argv[1], "linear")) {
        a.verb = "check linear";
        return check_linear(&a);
    }
    a.verb = "check lazy";
    return check_lazy(&a);
}
