/* tests/test_claims.c: the complexity-claim checks (proofs_check/
 * claim_linear.h, claim_lazy.h): the verdict rules on synthetic series,
 * the from-hierarchy test by registry options, the measured positive
 * controls (hier-scan: linear holds, lazy holds) and negative controls
 * (sort fails linear; lazy sort and lazy scan fail lazy) on small
 * courtyard scenes, and `hiersah check linear|lazy` end to end (exit
 * codes, JSON, JUnit, bad input). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"
#include "jsonv.h"
#include "proofs_check/claim_lazy.h"
#include "proofs_check/claim_linear.h"

/* ==== synthetic series: the rules ===================================== */

/* n doubling from 10k; y = f(n) with a deterministic +-0.5% wiggle. */
static void series(int kind, size_t m, double *n, double *y) {
    for (size_t i = 0; i < m; i++) {
        n[i] = 10000.0 * pow(2.0, (double)i);
        double g = kind == 0 ? n[i] : kind == 1 ? n[i] * log2(n[i]) : n[i] * n[i] / 1000.0;
        y[i] = (500.0 + 50.0 * g) * (1.0 + ((i % 2) ? 0.005 : -0.005));
    }
}

static hs_verdict judge_linear(int kind, size_t m, hs_claim_linear *x, hs_check_result *r) {
    double n[16], y[16];
    series(kind, m, n, y);
    hs_err err = {{0}};
    hs_status st = hs_claim_linear_judge(n, y, NULL, m, 1, NULL, x, r, &err);
    if (st != HS_OK) {
        fprintf(stderr, "judge: %s\n", err.msg);
        return HS_VERDICT_BAD_INPUT;
    }
    return r->verdict;
}

static void linear_rules(void) {
    hs_claim_linear x;
    hs_check_result r;
    /* linear work holds */
    CHECK(judge_linear(0, 7, &x, &r) == HS_VERDICT_HOLDS);
    CHECK(x.split == HS_CLAIM_WITHIN);
    const hs_check_value *c = hs_check_find(&r, "fit_class");
    CHECK(c && !strcmp(c->str, "n"));
    CHECK(hs_check_find(&r, "exponent") && fabs(hs_check_find(&r, "exponent")->num - 1) < 0.02);
    CHECK(!strcmp(r.claim, "linear") && strstr(r.section, "Observation 2"));
    hs_claim_linear_free(&x);
    hs_check_free(&r);
    /* n log n and n^2 fail */
    CHECK(judge_linear(1, 7, &x, &r) == HS_VERDICT_FAILS);
    CHECK(x.split == HS_CLAIM_ABOVE);
    CHECK(strstr(r.reason, "faster than n"));
    hs_claim_linear_free(&x);
    hs_check_free(&r);
    CHECK(judge_linear(2, 6, &x, &r) == HS_VERDICT_FAILS);
    hs_claim_linear_free(&x);
    hs_check_free(&r);
    /* too few points: not shown, never a pass */
    CHECK(judge_linear(0, 4, &x, &r) == HS_VERDICT_FAILS);
    CHECK(strstr(r.reason, "not shown"));
    hs_claim_linear_free(&x);
    hs_check_free(&r);
}

static void linear_undecided(void) {
    /* Between n and n log n over a short range with noise: cannot decide,
     * which fails ("not shown") rather than passing. */
    double n[5], y[5];
    const double wig[5] = {0.03, -0.03, 0.02, -0.02, 0.03};
    for (int i = 0; i < 5; i++) {
        n[i] = 100000.0 * pow(1.2, i);
        y[i] = n[i] * log2(n[i]) * (1 + wig[i]);
    }
    hs_claim_linear x;
    hs_check_result r;
    hs_err err = {{0}};
    CHECK_OK(hs_claim_linear_judge(n, y, NULL, 5, 1, NULL, &x, &r, &err), &err);
    CHECK_MSG(x.split == HS_CLAIM_UNDECIDED, "split %d sep %g", (int)x.split, x.sep);
    CHECK(r.verdict == HS_VERDICT_FAILS);
    CHECK(strstr(r.reason, "cannot decide") && strstr(r.reason, "widen"));
    hs_claim_linear_free(&x);
    hs_check_free(&r);
}

/* Lazy points: (a) n from 100k x2 at v = v0, (b) v growing 1k..8k at n 100k;
 * work = 1000 + 100 v + slope * n. */
static void lazy_points(hs_claim_lazy_point *pt, unsigned m, double slope, double v0_spread,
                        double v_hi) {
    memset(pt, 0, 2 * m * sizeof *pt);
    for (unsigned i = 0; i < m; i++) {
        hs_claim_lazy_point *p = &pt[i];
        p->n = 100000.0 * pow(2.0, i);
        p->v = 5000.0 * (1 + v0_spread * i / (m - 1));
        p->work = (1000 + 100 * p->v + slope * p->n) * (1 + ((i % 2) ? 0.003 : -0.003));
        hs_claim_lazy_point *q = &pt[m + i];
        q->sweep = 1;
        q->n = 100000.0;
        q->v = 1000.0 * pow(v_hi / 1000.0, (double)i / (m - 1));
        q->work = (1000 + 100 * q->v + slope * q->n) * (1 + ((i % 2) ? -0.003 : 0.003));
    }
}

static hs_verdict judge_lazy(double slope, double spread, double v_hi, hs_claim_lazy *x,
                             hs_check_result *r) {
    hs_claim_lazy_point pt[14];
    lazy_points(pt, 7, slope, spread, v_hi);
    hs_err err = {{0}};
    if (hs_claim_lazy_judge(pt, 7, 7, 1, NULL, x, r, &err) != HS_OK) {
        fprintf(stderr, "judge: %s\n", err.msg);
        return HS_VERDICT_BAD_INPUT;
    }
    return r->verdict;
}

static void lazy_rules(void) {
    hs_claim_lazy x;
    hs_check_result r;
    CHECK_MSG(judge_lazy(0, 0, 8000, &x, &r) == HS_VERDICT_HOLDS, "%s", r.reason);
    CHECK(x.split_n == HS_CLAIM_WITHIN && x.split_lazy == HS_CLAIM_WITHIN);
    CHECK(!strcmp(r.claim, "lazy") && strstr(r.section, "Observation 3"));
    hs_claim_lazy_free(&x);
    hs_check_free(&r);
    /* work growing with n at fixed v: fails in (a) */
    CHECK_MSG(judge_lazy(20, 0, 8000, &x, &r) == HS_VERDICT_FAILS, "%s", r.reason);
    CHECK(x.split_n == HS_CLAIM_ABOVE);
    CHECK(strstr(r.reason, "(a)"));
    hs_claim_lazy_free(&x);
    hs_check_free(&r);
    /* v not fixed in (a), or too narrow in (b): not tested */
    CHECK(judge_lazy(0, 0.5, 8000, &x, &r) == HS_VERDICT_ASSUMPTIONS_NOT_MET);
    CHECK(strstr(r.reason, "not fixed"));
    hs_claim_lazy_free(&x);
    hs_check_free(&r);
    CHECK(judge_lazy(0, 0, 1500, &x, &r) == HS_VERDICT_ASSUMPTIONS_NOT_MET);
    hs_claim_lazy_free(&x);
    hs_check_free(&r);
}

static void from_hierarchy(void) {
    CHECK(hs_claim_from_hierarchy(hs_accel_builder_find("kd", "hier")));
    CHECK(hs_claim_from_hierarchy(hs_accel_builder_find("kd", "hier-scan")));
    CHECK(!hs_claim_from_hierarchy(hs_accel_builder_find("kd", "sort")));
    CHECK(!hs_claim_from_hierarchy(hs_accel_builder_find("kd", "sort-clip")));
    CHECK(!hs_claim_from_hierarchy(hs_accel_builder_find("kd", "scan")));
    CHECK(!hs_claim_from_hierarchy(NULL));
}

/* ==== measured controls ================================================ */

static hs_verdict measure_linear(const char *kd, hs_claim_linear *x, hs_check_result *r) {
    hs_claim_linear_opts o;
    hs_claim_linear_opts_default(&o);
    o.builder = hs_accel_builder_find("kd", kd);
    hs_accel_params_default(o.builder, &o.accel);
    o.base = 10000;
    o.max_n = 160000;
    hs_err err = {{0}};
    if (hs_claim_linear_run(&o, x, r, &err) != HS_OK) {
        fprintf(stderr, "linear %s: %s\n", kd, err.msg);
        return HS_VERDICT_BAD_INPUT;
    }
    printf("linear %s: %s: %s\n", kd, hs_verdict_key(r->verdict), r->reason);
    return r->verdict;
}

static void linear_hier_scan_holds(void) {
    hs_claim_linear x;
    hs_check_result r;
    CHECK(measure_linear("hier-scan", &x, &r) == HS_VERDICT_HOLDS);
    CHECK(x.from_hierarchy);
    hs_claim_linear_free(&x);
    hs_check_free(&r);
}

static void linear_sort_fails(void) {
    hs_claim_linear x;
    hs_check_result r;
    CHECK(measure_linear("sort", &x, &r) == HS_VERDICT_FAILS);
    CHECK(!x.from_hierarchy);
    CHECK(x.per_n_ok && x.per_n.trend == 1); /* work per n grows with log n */
    hs_claim_linear_free(&x);
    hs_check_free(&r);
}

static void linear_occluded_holds(void) {
    hs_claim_linear_opts o;
    hs_claim_linear_opts_default(&o);
    o.base = 10000;
    o.max_n = 160000;
    o.occluded_growth = 1;
    hs_claim_linear x;
    hs_check_result r;
    hs_err err = {{0}};
    CHECK_OK(hs_claim_linear_run(&o, &x, &r, &err), &err);
    printf("linear occluded: %s: %s\n", hs_verdict_key(r.verdict), r.reason);
    CHECK(r.verdict == HS_VERDICT_HOLDS);
    CHECK(fabs(x.n[0] - 10000) < 1 && fabs(x.n[4] - 160000) < 1);
    hs_claim_linear_free(&x);
    hs_check_free(&r);
}

static hs_verdict measure_lazy(const char *kd, hs_claim_lazy *x, hs_check_result *r) {
    hs_claim_lazy_opts o;
    hs_claim_lazy_opts_default(&o);
    o.builder = hs_accel_builder_find("kd", kd);
    hs_accel_params_default(o.builder, &o.accel);
    o.accel.lazy = 1;
    o.n = 100000;
    o.max_n = 1600000;
    o.points = 6;
    o.w = 192;
    o.h = 144;
    hs_err err = {{0}};
    if (hs_claim_lazy_run(&o, x, r, &err) != HS_OK) {
        fprintf(stderr, "lazy %s: %s\n", kd, err.msg);
        return HS_VERDICT_BAD_INPUT;
    }
    printf("lazy %s: %s: %s\n", kd, hs_verdict_key(r->verdict), r->reason);
    return r->verdict;
}

static void lazy_hier_scan_holds(void) {
    hs_claim_lazy x;
    hs_check_result r;
    CHECK(measure_lazy("hier-scan", &x, &r) == HS_VERDICT_HOLDS);
    CHECK(x.v_spread < 0.05);
    /* the log n term is measured: depths are filled in */
    CHECK(x.pt[0].kd_first_depth > 0 && x.pt[0].hier_depth_max > 0);
    hs_claim_lazy_free(&x);
    hs_check_free(&r);
}

static void lazy_sort_fails(void) {
    hs_claim_lazy x;
    hs_check_result r;
    CHECK(measure_lazy("sort", &x, &r) == HS_VERDICT_FAILS);
    CHECK(x.split_n == HS_CLAIM_ABOVE);
    hs_claim_lazy_free(&x);
    hs_check_free(&r);
}

static void lazy_scan_fails(void) {
    hs_claim_lazy x;
    hs_check_result r;
    CHECK(measure_lazy("scan", &x, &r) == HS_VERDICT_FAILS);
    CHECK(x.split_n != HS_CLAIM_WITHIN);
    /* work clearly grows with n at fixed v */
    CHECK(x.pt[x.m_n - 1].work > 1.5 * x.pt[0].work);
    hs_claim_lazy_free(&x);
    hs_check_free(&r);
}

/* ==== the command ====================================================== */

static char out_buf[1 << 18];

static int run(const char *args) {
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "%s %s 2>/dev/null", HS_HIERSAH_EXE, args);
    FILE *p = popen(cmd, "r");
    if (!p) return -1;
    size_t n = fread(out_buf, 1, sizeof out_buf - 1, p);
    out_buf[n] = 0;
    int st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void cli_claims(void) {
    CHECK(run("check --help") == 0 && strstr(out_buf, "check linear") &&
          strstr(out_buf, "check lazy"));
    CHECK(run("check linear --help") == 0 && strstr(out_buf, "Observation 2"));
    CHECK(run("check lazy --help") == 0 && strstr(out_buf, "Observation 3"));
    CHECK(run("check linear --base 10k --max 160k --json") == 0);
    CHECK(json_valid(out_buf));
    CHECK(strstr(out_buf, "\"schema\":\"hiersah-check/1\"") &&
          strstr(out_buf, "\"verdict\":\"holds\""));
    char junit[128], a[256];
    snprintf(junit, sizeof junit, "/tmp/hs_claims_%ld.xml", (long)getpid());
    snprintf(a, sizeof a, "check linear --kd sort --base 10k --max 160k --junit %s", junit);
    CHECK(run(a) == 1);
    CHECK(strstr(out_buf, "FAILS") && strstr(out_buf, "n log n"));
    FILE *f = fopen(junit, "r");
    CHECK(f);
    size_t n = fread(out_buf, 1, sizeof out_buf - 1, f);
    out_buf[n] = 0;
    fclose(f);
    remove(junit);
    CHECK(strstr(out_buf, "<testsuite") && strstr(out_buf, "<failure"));
    CHECK(run("check lazy --kd scan --json") == 1);
    CHECK(json_valid(out_buf) && strstr(out_buf, "\"verdict\":\"fails\""));
    /* bad input: a usage error, and an unmakeable size as a bad_input record */
    CHECK(run("check linear --family nope") == 2);
    CHECK(run("check linear --base 100 --max 50") == 2);
    CHECK(run("check linear --lazy") == 2);
    CHECK(run("check linear --base 1 --max 20 --json") == 2);
    CHECK(strstr(out_buf, "\"verdict\":\"bad_input\""));
    CHECK(run("check lazy --view nowhere --json") == 2);
    CHECK(run("check what") == 2);
}

HS_TEST_MAIN(HS_CASE(linear_rules), HS_CASE(linear_undecided), HS_CASE(lazy_rules),
             HS_CASE(from_hierarchy), HS_CASE(linear_hier_scan_holds), HS_CASE(linear_sort_fails),
             HS_CASE(linear_occluded_holds), HS_CASE(lazy_hier_scan_holds),
             HS_CASE(lazy_sort_fails), HS_CASE(lazy_scan_fails), HS_CASE(cli_claims))
