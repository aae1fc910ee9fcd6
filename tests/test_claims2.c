/* tests/test_claims2.c: Observation 1 and its assumptions
 * (proofs_check/claim_assumptions.h, claim_quality.h): the quality rule on
 * made-up figures; measured positive controls on courtyard (assumptions
 * and quality hold at Q = 0.85; the literal F = F_I reading of assumption
 * 1 gives q_I near 0, the binary reading does not); the negative control
 * random (a random hierarchy: assumptions fail, quality is not tested,
 * exit 3); `hiersah check assumptions|quality|all` end to end (exit codes,
 * JSON lines, JUnit, bad input). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"
#include "jsonv.h"
#include "proofs_check/claim_fit.h"
#include "proofs_check/claim_quality.h"

/* The Q at which the controls run: courtyard's hierarchy (q_I binary
 * 0.81-0.82 at 20k-50k) and its worst collection (0.73) lie below it,
 * random's (0.95, 0.89) above. */
#define CTRL_Q 0.85
#define CTRL_N 30000

/* CHECK for helpers that return a value: counts the failure and returns v. */
#define CHECK_OR(cond, v)                                                            \
    do {                                                                             \
        if (!(cond)) {                                                               \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
            hs_test_failures++;                                                      \
            return v;                                                                \
        }                                                                            \
    } while (0)

/* ==== the rule ========================================================= */

static hs_verdict judge(double q_prime, double Q, double q_full, int given, int a1, int a2,
                        double tol) {
    hs_claim_assumptions x;
    memset(&x, 0, sizeof x);
    x.q_prime = q_prime;
    x.Q = Q;
    x.q_full = q_full;
    x.Q_given = given;
    x.a1_holds = a1;
    x.a2_holds = a2;
    x.q_i = 0.5;
    x.q2_max = 0.5;
    x.hier.n = 1000;
    x.builder = "hier-scan";
    x.full_builder = "sort";
    hs_check_result r;
    hs_err err = {{0}};
    CHECK_OR(hs_claim_quality_judge(&x, tol, "synthetic", &r, &err) == HS_OK, (hs_verdict)99);
    hs_verdict v = r.verdict;
    CHECK_OR(r.reason && *r.reason, (hs_verdict)99);
    if (v == HS_VERDICT_ASSUMPTIONS_NOT_MET)
        CHECK_OR(strstr(r.reason, "not tested"), (hs_verdict)99);
    hs_check_free(&r);
    return v;
}

static void quality_rules(void) {
    CHECK(judge(0.60, 0.62, 0.62, 0, 1, 1, 0) == HS_VERDICT_HOLDS);
    CHECK(judge(0.62, 0.62, 0.62, 0, 1, 1, 0) == HS_VERDICT_HOLDS);
    CHECK(judge(0.63, 0.62, 0.62, 0, 1, 1, 0) == HS_VERDICT_FAILS);
    CHECK(judge(0.63, 0.62, 0.62, 0, 1, 1, 0.02) == HS_VERDICT_HOLDS);
    CHECK(judge(0.60, 0.62, 0.62, 0, 0, 1, 0) == HS_VERDICT_ASSUMPTIONS_NOT_MET);
    CHECK(judge(0.60, 0.62, 0.62, 0, 1, 0, 0) == HS_VERDICT_ASSUMPTIONS_NOT_MET);
    CHECK(judge(0.70, 0.62, 0.62, 0, 0, 0, 0) == HS_VERDICT_ASSUMPTIONS_NOT_MET);
    /* a given Q below the full tree's q: the premise fails */
    CHECK(judge(0.50, 0.55, 0.60, 1, 1, 1, 0) == HS_VERDICT_ASSUMPTIONS_NOT_MET);
    CHECK(judge(NAN, 0.62, 0.62, 0, 1, 1, 0) == HS_VERDICT_BAD_INPUT);
}

/* ==== measured controls ================================================ */

static hs_verdict measure(const char *family, double Q, hs_a1_reading reading,
                          hs_claim_assumptions *x, hs_verdict *quality) {
    hs_scene *s = NULL;
    hs_hier *h = NULL;
    hs_err err = {{0}};
    CHECK_OR(hs_claim_scene(family, CTRL_N, 1, 0, &s, &h, &err) == HS_OK, (hs_verdict)99);
    hs_claim_quality_opts o;
    hs_claim_quality_opts_default(&o);
    o.as.Q = Q;
    o.as.reading = reading;
    o.as.samples = 400;
    hs_check_result ar, qr;
    hs_status st = hs_claim_quality_run(&o, h, s, family, x, &ar, &qr, &err);
    if (st != HS_OK) fprintf(stderr, "%s: %s\n", family, err.msg);
    CHECK_OR(st == HS_OK, (hs_verdict)99);
    printf("%s: assumptions %s: %s\n", family, hs_verdict_key(ar.verdict), ar.reason);
    printf("%s: quality %s: %s\n", family, hs_verdict_key(qr.verdict), qr.reason);
    printf("%s: q_I binary %.4f fanout %.4f, q_full %.4f, q' %.4f, collections %llu evaluated "
           "%llu, q max %.4f\n",
           family, x->hier.q_binary, x->hier.q, x->q_full, x->q_prime,
           (unsigned long long)x->collections, (unsigned long long)x->evaluated, x->q2_max);
    CHECK_OR(hs_check_find(&ar, "q_i_binary") && hs_check_find(&ar, "worst_0"), (hs_verdict)99);
    hs_verdict v = ar.verdict;
    *quality = qr.verdict;
    hs_check_free(&ar);
    hs_check_free(&qr);
    hs_hier_free(h);
    hs_scene_free(s);
    return v;
}

static void courtyard_holds(void) {
    hs_claim_assumptions x;
    hs_verdict q;
    CHECK(measure("courtyard", CTRL_Q, HS_A1_BINARY, &x, &q) == HS_VERDICT_HOLDS);
    CHECK(q == HS_VERDICT_HOLDS);
    CHECK(x.a1_holds && x.a2_holds && x.q_prime <= x.Q);
    CHECK(x.evaluated > 0 && x.evaluated <= 400 && x.evaluated <= x.collections);
    CHECK(x.nworst > 0 && strstr(x.worst[0].hier_path, "/courtyard"));
    CHECK(x.q_full < x.Q);
    /* the literal reading: q_I near 0 (it cannot fail), the binary one not */
    CHECK(x.hier.q < 0.01 && x.hier.q_binary > 0.5);
}

static void random_fails(void) {
    hs_claim_assumptions x;
    hs_verdict q;
    CHECK(measure("random", CTRL_Q, HS_A1_BINARY, &x, &q) == HS_VERDICT_FAILS);
    CHECK(!x.a1_holds && !x.a2_holds && x.over > 0);
    CHECK(q == HS_VERDICT_ASSUMPTIONS_NOT_MET);
    /* the literal reading lets random pass assumption 1: why it is not used */
    hs_verdict q2;
    (void)measure("random", CTRL_Q, HS_A1_FANOUT, &x, &q2);
    CHECK(x.a1_holds && x.q_i < 0.1);
    CHECK(q2 == HS_VERDICT_ASSUMPTIONS_NOT_MET); /* assumption 2 still fails */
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

/* Every line of out_buf is one valid JSON object; returns the line count
 * and the worst exit_code in *worst. */
static int json_lines(int *worst) {
    int lines = 0;
    *worst = -1;
    hs_verdict v[16];
    char *save = NULL;
    for (char *l = strtok_r(out_buf, "\n", &save); l; l = strtok_r(NULL, "\n", &save)) {
        if (!json_valid(l) || lines >= 16) return -1;
        const char *e = strstr(l, "\"exit_code\":");
        if (!e) return -1;
        v[lines++] = (hs_verdict)atoi(e + 12);
    }
    *worst = hs_verdict_exit(hs_verdict_worst(v, (size_t)lines));
    return lines;
}

static void cli_obs1(void) {
    CHECK(run("check --help") == 0 && strstr(out_buf, "check assumptions") &&
          strstr(out_buf, "check quality") && strstr(out_buf, "check all"));
    CHECK(run("check assumptions --help") == 0 && strstr(out_buf, "binary"));
    CHECK(run("check quality --help") == 0 && strstr(out_buf, "Observation 1"));
    CHECK(run("check all --help") == 0 && strstr(out_buf, "worst"));
    int worst;
    CHECK(run("check assumptions --family courtyard --n 30k --Q 0.85 --json") == 0);
    CHECK(json_lines(&worst) == 1 && worst == 0);
    CHECK(run("check assumptions --family courtyard --n 30k --Q 0.85") == 0);
    CHECK(strstr(out_buf, "reading used: binary") && strstr(out_buf, "worst 1:") &&
          strstr(out_buf, "HOLDS"));
    CHECK(run("check quality --family courtyard --n 30k --Q 0.85 --json") == 0);
    CHECK(json_lines(&worst) == 2);
    /* a BVH builder is compared with the full SAH tree of its own structure */
    CHECK(run("check quality --family courtyard --n 30k --Q 0.85 --bvh bvh-hier --json") == 0);
    CHECK(strstr(out_buf, "\"full_builder\":\"bvh-sweep\"") &&
          strstr(out_buf, "\"builder\":\"bvh-hier\""));
    CHECK(run("check quality --family courtyard --n 30k --Q 0.85 --json") == 0);
    CHECK(strstr(out_buf, "\"full_builder\":\"sort\""));
    char junit[128], a[512];
    snprintf(junit, sizeof junit, "/tmp/hs_claims2_%ld.xml", (long)getpid());
    snprintf(a, sizeof a, "check assumptions --family random --n 30k --Q 0.85 --junit %s", junit);
    CHECK(run(a) == 1 && strstr(out_buf, "FAILS"));
    CHECK(run("check quality --family random --n 30k --Q 0.85") == 3);
    CHECK(strstr(out_buf, "claim not tested"));
    CHECK(run("check quality --family random --n 30k --Q 0.85 --json") == 3);
    CHECK(json_lines(&worst) == 2 && worst == 1); /* the assumptions' line fails */
    FILE *f = fopen(junit, "r");
    CHECK(f);
    size_t n = fread(out_buf, 1, sizeof out_buf - 1, f);
    out_buf[n] = 0;
    fclose(f);
    remove(junit);
    CHECK(strstr(out_buf, "<testsuite") && strstr(out_buf, "<failure"));
    /* check all: one table, JSON lines, one JUnit suite with every check */
    snprintf(a, sizeof a,
             "check all --quick --family courtyard --n 20k --Q 0.85 --rays 100 --json --junit %s",
             junit);
    int code = run(a);
    CHECK(json_lines(&worst) == 6 && worst == code);
    f = fopen(junit, "r");
    CHECK(f);
    n = fread(out_buf, 1, sizeof out_buf - 1, f);
    out_buf[n] = 0;
    fclose(f);
    remove(junit);
    int cases = 0;
    for (const char *p = out_buf; (p = strstr(p, "<testcase")); p++) cases++;
    CHECK(cases == 6);
    CHECK(run("check all --quick --family courtyard --n 20k --Q 0.85 --rays 100") == code);
    CHECK(strstr(out_buf, "key figure") && strstr(out_buf, "assumptions") &&
          strstr(out_buf, "quality") && strstr(out_buf, "cut ") && strstr(out_buf, "worst"));
    /* a FILE: the same scene written as glTF; linear and lazy are left out */
    char glb[128];
    snprintf(glb, sizeof glb, "/tmp/hs_claims2_%ld.glb", (long)getpid());
    snprintf(a, sizeof a, "gen courtyard --n 20k -o %s", glb);
    CHECK(run(a) == 0);
    snprintf(a, sizeof a, "check assumptions %s --Q 0.85", glb);
    CHECK(run(a) == 0 && strstr(out_buf, "triangles") && strstr(out_buf, "under /"));
    snprintf(a, sizeof a, "check all %s --Q 0.85 --rays 50 --json", glb);
    code = run(a);
    remove(glb);
    CHECK(json_lines(&worst) == 4 && worst == code && code == 0);
    /* bad input */
    /* The defaults: Q = 0.85 and 1% of the collections may exceed it. */
    CHECK(run("check quality --family courtyard --n 30k") == 0 && strstr(out_buf, "Q 0.8500"));
    CHECK(run("check assumptions --family forest --n 30k --json") == 0);
    CHECK(strstr(out_buf, "\"a2_tolerance\":0.01") && strstr(out_buf, "\"over_q_allowed\":7"));
    /* ... forest has 4 collections over Q: without the tolerance it fails */
    CHECK(run("check assumptions --family forest --n 30k --a2-tolerance 0") == 1 &&
          strstr(out_buf, "(0 allowed)"));
    CHECK(run("check quality --family random --n 30k") == 3);
    /* --Q sort: the full tree's own q, which no family's hierarchy meets */
    CHECK(run("check assumptions --family courtyard --n 30k --Q sort") == 1 &&
          strstr(out_buf, "q of the full SAH tree"));
    CHECK(run("check quality --family courtyard --n 30k --Q sort") == 3);
    CHECK(run("check assumptions --family courtyard --n 30k --a2-tolerance 0.6") == 2);
    CHECK(run("check assumptions --kd sort --family courtyard --n 20k --json") == 2);
    CHECK(strstr(out_buf, "\"verdict\":\"bad_input\""));
    CHECK(run("check quality --Q 2") == 2);
    CHECK(run("check assumptions --reading sideways") == 2);
    CHECK(run("check quality --family nope") == 2);
    CHECK(run("check assumptions /nonexistent.gltf") == 2);
}

HS_TEST_MAIN(HS_CASE(quality_rules), HS_CASE(courtyard_holds), HS_CASE(random_fails),
             HS_CASE(cli_obs1))
