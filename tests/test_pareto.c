/* tests/test_pareto.c: speed against error (analysis/pareto.h and
 * `hiersah pareto`): the front rule on made-up points, the configuration
 * list, and a small run whose front marks are recomputed from its own
 * JSON records. */
#include "runcli.h"

#include <jansson.h>
#include <math.h>

#include "analysis/pareto.h"
#include "check.h"

static void front_rule(void) {
    double x[] = {1, 2, 3, 4, 2, NAN, 5, 2};
    double y[] = {5, 3, 3, 1, 6, 0, 1, 3};
    int want[] = {1, 1, 0, 1, 0, 0, 0, 1}; /* the duplicate (2,3) stays: no strict win */
    int on[8];
    hs_pareto_front(x, y, 8, on);
    for (int i = 0; i < 8; i++) CHECK_MSG(on[i] == want[i], "point %d: %d", i, on[i]);
    hs_pareto_front(x, y, 1, on);
    CHECK(on[0] == 1);
    double lo, hi, e[] = {0, 2, 345, -1};
    hs_pareto_plot_range(e, 4, &lo, &hi);
    CHECK(lo == -1 && hi > 2 && hi < 3);
    hs_pareto_plot_range(e, 2, &lo, &hi);
    CHECK(lo == 0 && hi == 0);
}

/* The reference of the structure and the default configuration are
 * added once each. */
static void configs(void) {
    const hs_accel_builder *hier = hs_accel_builder_find("kd", "hier"),
                           *hs = hs_accel_builder_find("kd", "hier-scan"),
                           *sc = hs_accel_builder_find("kd", "sort-clip");
    CHECK(hier && hs && sc);
    hs_accel_params dp;
    hs_accel_params_default(hs, &dp);
    unsigned a[2] = {10, 50}, s[2] = {8, 32};
    hs_pareto p;
    memset(&p, 0, sizeof p);
    hs_err err = {{0}};
    CHECK_OK(hs_pareto_configs(&p, &hier, 1, a, 2, s, 2, hs, &dp, &err), &err);
    CHECK_EQ_U(p.m, 4); /* hier a=10, a=50, sort-clip, hier-scan default */
    int ndef = 0, nref = 0;
    for (size_t i = 0; i < p.m; i++) {
        ndef += p.c[i].is_default;
        nref += p.c[i].b == sc;
        CHECK(!p.c[i].p.lazy);
    }
    CHECK(ndef == 1 && nref == 1);
    CHECK(p.c[3].b == hs && p.c[3].a == dp.a && p.c[3].samples == dp.samples);
    hs_pareto_free(&p);
    const hs_accel_builder *two[2] = {sc, hs};
    CHECK_OK(hs_pareto_configs(&p, two, 2, a, 2, s, 2, hs, &dp, &err), &err);
    CHECK_EQ_U(p.m, 1 + 4); /* the default is one of the grid's cells */
    ndef = 0;
    for (size_t i = 0; i < p.m; i++) ndef += p.c[i].is_default;
    CHECK(ndef == 1);
    hs_pareto_free(&p);
    CHECK(hs_pareto_configs(&p, two, 0, a, 2, s, 2, hs, &dp, &err) == HS_ERR_INPUT);
}

#define RUN                                                                             \
    "pareto courtyard --n 20k --builders sort,hier,hier-scan --a 10,50 --samples 8,32 " \
    "--res 32x24"

static void small_run(void) {
    const char *d = rc_tmpdir("pareto");
    char cmd[1024], f[300];
    snprintf(cmd, sizeof cmd, "$H " RUN " --json --out %s", d);
    CHECK_MSG(rc_sh(cmd) == 0, "%s", rc_err);
    CHECK_EQ_U(rc_lines(rc_out), 8); /* sort, sort-clip, hier x2, hier-scan x4 */
    json_t *r[8];
    double t[8], w[8], e[8];
    int nd = 0;
    const char *p = rc_out;
    for (int i = 0; i < 8; i++) {
        const char *nl = strchr(p, '\n');
        json_error_t je;
        r[i] = json_loadb(p, (size_t)(nl - p), 0, &je);
        CHECK_MSG(r[i], "line %d: %s", i + 1, je.text);
        p = nl + 1;
        CHECK(!strcmp(json_string_value(json_object_get(r[i], "schema")), HS_PARETO_SCHEMA));
        t[i] = json_number_value(json_object_get(r[i], "build_s"));
        w[i] = json_number_value(json_object_get(r[i], "work"));
        e[i] = json_number_value(json_object_get(r[i], "csam_err"));
        CHECK(t[i] > 0 && w[i] > 0 && isfinite(e[i]));
        nd += json_is_true(json_object_get(r[i], "default"));
        const char *b = json_string_value(json_object_get(r[i], "builder"));
        if (!strcmp(b, "sort-clip")) {
            CHECK(json_is_true(json_object_get(r[i], "reference")));
            CHECK(e[i] == 0 && json_number_value(json_object_get(r[i], "ray_err")) == 0);
        }
        CHECK(!strcmp(json_string_value(json_object_get(r[i], "reference_builder")), "sort-clip"));
    }
    CHECK_EQ_U(nd, 1);
    int ft[8], fw[8], any = 0;
    hs_pareto_front(t, e, 8, ft);
    hs_pareto_front(w, e, 8, fw);
    for (int i = 0; i < 8; i++) {
        CHECK_MSG(ft[i] == json_is_true(json_object_get(r[i], "front_time")), "time front %d", i);
        CHECK_MSG(fw[i] == json_is_true(json_object_get(r[i], "front_work")), "work front %d", i);
        any += ft[i];
        json_decref(r[i]);
    }
    CHECK(any >= 1);
    snprintf(f, sizeof f, "%s/pareto.jsonl", d);
    char *j = rc_slurp(f);
    CHECK(j && rc_lines(j) == 8);
    free(j);
    for (int k = 0; k < 2; k++) {
        snprintf(f, sizeof f, "%s/pareto-%s.svg", d, k ? "work" : "time");
        char *s = rc_slurp(f);
        CHECK_MSG(s && !strncmp(s, "<svg xmlns=", 11) && strstr(s, "Pareto front") &&
                      strstr(s, "</svg>"),
                  "%s", f);
        free(s);
    }
    /* the table says where the default configuration stands */
    CHECK_MSG(rc_sh("$H " RUN) == 0, "%s", rc_err);
    CHECK_MSG(strstr(rc_out, "default configuration hier-scan a=50 s=32 is") &&
                  strstr(rc_out, "time front") && strstr(rc_out, "work front") &&
                  strstr(rc_out, "reference (k-d): sort-clip"),
              "%s", rc_out);
    rc_rmdir(d);
}

static void bad_input(void) {
    struct {
        const char *args, *msg;
    } bad[] = {{"pareto", "no scene"},
               {"pareto courtyard --builders nosuch", "unknown builder 'nosuch'"},
               {"pareto /nonexistent/x.glb", "/nonexistent/x.glb"},
               {"pareto courtyard conference", "one scene only"},
               {"pareto courtyard --a 1", "--a"},
               {"pareto courtyard --view nosuch --n 5000 --builders sort", "no view named"}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char cmd[512];
        snprintf(cmd, sizeof cmd, "$H %s", bad[i].args);
        CHECK_MSG(rc_sh(cmd) == 2 && strstr(rc_err, bad[i].msg), "%s: %s", bad[i].args, rc_err);
    }
}

HS_TEST_MAIN(HS_CASE(front_rule), HS_CASE(configs), HS_CASE(small_run), HS_CASE(bad_input))
