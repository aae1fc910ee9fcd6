/* tests/test_bench.c: `hiersah bench` end to end on a small generated
 * scene: one JSON line per registered builder (every structure), each a
 * valid JSON object with the counted figures, the times from the lean
 * child, --builders choosing and ordering rows, the table, bad options
 * (exit 2, nothing on stdout), and --peer embree: the Embree rows when
 * Embree is compiled in (HS_HAVE_EMBREE), else exit 2 with the install
 * hint. No timing is asserted. Runs the built executable (HS_HIERSAH_EXE). */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include "analysis/bench_run.h"
#include "analysis/metrics.h"
#include "builders/accel.h"
#include "check.h"
#include "jsonv.h"
#include "scenes/gen.h"

static char out_buf[1 << 20], err_buf[1 << 16];

/* Runs "hiersah ARGS", capturing stdout and stderr; returns the exit
 * status (or -1). */
static int run(const char *args) {
    char cmd[4096], ef[64];
    snprintf(ef, sizeof ef, "/tmp/hs_bench_err_%ld", (long)getpid());
    snprintf(cmd, sizeof cmd, "%s %s 2>%s", HS_HIERSAH_EXE, args, ef);
    FILE *p = popen(cmd, "r");
    if (!p) return -1;
    size_t n = fread(out_buf, 1, sizeof out_buf - 1, p);
    out_buf[n] = 0;
    int st = pclose(p);
    FILE *e = fopen(ef, "r");
    n = e ? fread(err_buf, 1, sizeof err_buf - 1, e) : 0;
    err_buf[n] = 0;
    if (e) fclose(e);
    remove(ef);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

#define SMALL "bench courtyard --n 5000 --repeat 1 --res 32x24 --quiet"

/* Splits out_buf into lines (in place); returns how many (at most cap). */
static int split_lines(char **line, int cap) {
    int n = 0;
    for (char *p = out_buf; *p && n < cap;) {
        char *nl = strchr(p, '\n');
        if (!nl) {
            line[n++] = p;
            break;
        }
        *nl = 0;
        line[n++] = p;
        p = nl + 1;
    }
    return n;
}

/* The raw text of "key": in a one-level JSON line (up to ',' or '}' at
 * the same level; strings without their quotes), into buf. 0 if absent. */
static int field(const char *line, const char *key, char *buf, size_t cap) {
    char k[64];
    snprintf(k, sizeof k, "\"%s\":", key);
    const char *p = strstr(line, k);
    if (!p) return 0;
    p += strlen(k);
    size_t n = 0;
    if (*p == '"') {
        p++;
        while (*p && *p != '"' && n + 1 < cap) buf[n++] = *p++;
    } else {
        while (*p && *p != ',' && *p != '}' && n + 1 < cap) buf[n++] = *p++;
    }
    buf[n] = 0;
    return 1;
}

static int is_number(const char *s) {
    char *end;
    strtod(s, &end);
    return *s && !*end;
}

/* The line whose "row" is name, or NULL. */
static const char *row_line(char **line, int n, const char *name) {
    char b[64];
    for (int i = 0; i < n; i++)
        if (field(line[i], "row", b, sizeof b) && !strcmp(b, name)) return line[i];
    return NULL;
}

/* The rows of a default bench: the standalone builders, registered first. */
static size_t nstandalone(void) {
    size_t n = 0;
    while (hs_accel_builder_standalone(hs_accel_builder_at(n))) n++;
    for (size_t i = n; i < hs_accel_builder_count(); i++)
        if (hs_accel_builder_standalone(hs_accel_builder_at(i))) {
            fprintf(stderr, "builder %s is standalone but registered after one that is not\n",
                    hs_accel_builder_at(i)->name);
            hs_test_failures++;
        }
    return n;
}

static void json_rows(void) {
    CHECK_MSG(run(SMALL " --json") == 0, "%s", err_buf);
    char *line[256] = {0};
    int n = split_lines(line, 256);
    size_t nb = nstandalone();
    CHECK_EQ_U(n, nb);
    for (int i = 0; i < n; i++) CHECK_MSG(json_valid(line[i]), "line %d: %s", i, line[i]);
    for (size_t i = 0; i < nb; i++) {
        const hs_accel_builder *b = hs_accel_builder_at(i);
        const char *l = row_line(line, n, b->name);
        CHECK_MSG(l, "no row for builder %s", b->name);
        CHECK_MSG(l == line[i], "row %s out of registration order", b->name);
        char v[64];
        CHECK(field(l, "structure", v, sizeof v) && !strcmp(v, b->structure));
        CHECK(field(l, "timing", v, sizeof v) && !strcmp(v, "lean"));
        CHECK(field(l, "peer", v, sizeof v) && !strcmp(v, "null"));
        CHECK(field(l, "n", v, sizeof v) && atoi(v) >= 5000);
        /* Counted figures: work > 0, C_SAM > 0, q in (0, 1], nodes >= 1. */
        CHECK_MSG(field(l, "work", v, sizeof v) && is_number(v) && atof(v) > 0, "%s", l);
        CHECK_MSG(field(l, "c_sam", v, sizeof v) && is_number(v) && atof(v) > 0, "%s", l);
        CHECK_MSG(field(l, "q", v, sizeof v) && is_number(v) && atof(v) > 0 && atof(v) <= 1, "%s",
                  l);
        CHECK(field(l, "nodes", v, sizeof v) && is_number(v) && atof(v) >= 1);
        CHECK(field(l, "build_s", v, sizeof v) && is_number(v) && atof(v) >= 0);
        CHECK(field(l, "cost_per_ray", v, sizeof v) && is_number(v) && atof(v) > 0);
        CHECK(field(l, "hits", v, sizeof v) && is_number(v) && atof(v) > 0);
        CHECK(!strstr(l, "\"vs\""));
    }
    /* Every builder traces the same rays to the same first hits: equal
     * hit counts. */
    char h0[32], hi[32];
    CHECK(field(line[0], "hits", h0, sizeof h0));
    for (int i = 1; i < n; i++) {
        CHECK(field(line[i], "hits", hi, sizeof hi));
        CHECK_MSG(!strcmp(h0, hi), "hits %s vs %s: %s", h0, hi, line[i]);
    }
}

static void builders_option(void) {
    CHECK_MSG(run(SMALL " --json --builders hier,sort") == 0, "%s", err_buf);
    char *line[16] = {0};
    int n = split_lines(line, 16);
    CHECK_EQ_U(n, 2);
    char v[64];
    CHECK(field(line[0], "row", v, sizeof v) && !strcmp(v, "hier"));
    CHECK(field(line[1], "row", v, sizeof v) && !strcmp(v, "sort"));
}

static void table(void) {
    CHECK_MSG(run(SMALL) == 0, "%s", err_buf);
    CHECK(strstr(out_buf, "hiersah-lean"));
    for (size_t i = 0; i < nstandalone(); i++) {
        char pat[80];
        snprintf(pat, sizeof pat, "\n%s ", hs_accel_builder_at(i)->name);
        CHECK_MSG(strstr(out_buf, pat), "no row %s in\n%s", hs_accel_builder_at(i)->name, out_buf);
    }
}

static void bad_options(void) {
    static const struct {
        const char *args, *msg;
    } bad[] = {
        {"bench", "no scene"},
        {"bench courtyard --n 5000 --repeat 0", "--repeat"},
        {"bench courtyard --n 5000 --repeat x", "--repeat"},
        {"bench courtyard --n 5000 --builders nosuch", "nosuch"},
        {"bench courtyard --n 5000 --builders sort,,hier", "--builders"},
        {"bench courtyard --n 5000 --builders sort,sort", "twice"},
        {"bench courtyard --n 5000 --peer ospray", "ospray"},
        {"bench courtyard --n 5000 --res 10", "--res"},
        {"bench courtyard --n 5000 --view nosuch", "nosuch"},
        {"bench courtyard --n 5000 --frobnicate", "--frobnicate"},
        {"bench courtyard conference --n 5000", "more than one scene"},
        {"bench /nonexistent/scene.glb", "/nonexistent/scene.glb"},
        {"bench courtyard --n 5000 --peer", "--peer"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        int rc = run(bad[i].args);
        CHECK_MSG(rc == 2, "'%s' exited %d", bad[i].args, rc);
        CHECK_MSG(!out_buf[0], "'%s' wrote to stdout: %s", bad[i].args, out_buf);
        CHECK_MSG(strstr(err_buf, bad[i].msg), "'%s': stderr does not name '%s': %s", bad[i].args,
                  bad[i].msg, err_buf);
    }
}

static void peer_embree(void) {
    int rc = run(SMALL " --json --peer embree");
#if HS_HAVE_EMBREE
    CHECK_MSG(rc == 0, "%s", err_buf);
    char *line[256] = {0};
    int n = split_lines(line, 256);
    size_t nb = nstandalone();
    static const char *const rows[] = {"embree-low",      "embree-medium",      "embree-high",
                                       "embree-inst-low", "embree-inst-medium", "embree-inst-high",
                                       "embree-bvh-low",  "embree-bvh-medium",  "embree-bvh-high"};
    size_t nr = sizeof rows / sizeof rows[0];
    CHECK_EQ_U(n, nb + nr);
    for (int i = 0; i < n; i++) CHECK_MSG(json_valid(line[i]), "line %d: %s", i, line[i]);
    char v[64], ours[32];
    CHECK(field(line[0], "hits", ours, sizeof ours));
    for (size_t k = 0; k < nr; k++) {
        const char *l = row_line(line, n, rows[k]);
        CHECK_MSG(l, "no row %s", rows[k]);
        CHECK(field(l, "peer", v, sizeof v) && !strcmp(v, "embree"));
        CHECK(field(l, "work", v, sizeof v) && !strcmp(v, "null"));
        CHECK(field(l, "build_s", v, sizeof v) && is_number(v));
        int bvh = !strncmp(rows[k], "embree-bvh", 10);
        /* The rtcBuildBVH rows: C_SAM from our walk, every triangle
         * referenced (at least n references), no rays. */
        CHECK_MSG(field(l, "c_sam", v, sizeof v) && is_number(v) == bvh, "%s", l);
        if (bvh) {
            CHECK(atof(v) > 0);
            char r[32], nn[32];
            CHECK(field(l, "refs", r, sizeof r) && field(l, "n", nn, sizeof nn));
            CHECK_MSG(atof(r) >= atof(nn), "%s", l);
        }
        CHECK_MSG(field(l, "mrays_per_s_1thread", v, sizeof v) && is_number(v) == !bvh, "%s", l);
        /* Traced rows hit what ours hit (Embree's triangle test is not
         * ours: allow 1% of the 768 rays). */
        if (!bvh) {
            CHECK(field(l, "hits", v, sizeof v));
            CHECK_MSG(abs(atoi(v) - atoi(ours)) <= 8, "%s hits %s, ours %s", rows[k], v, ours);
        }
    }
    /* Our rows carry the ratios against every Embree row. */
    for (size_t i = 0; i < nb; i++) {
        CHECK_MSG(strstr(line[i], "\"vs\":{\"embree-low\":{\"speedup\":"), "%s", line[i]);
        CHECK(strstr(line[i], "\"embree-bvh-medium\":{\"speedup\":"));
    }
    CHECK(run(SMALL " --peer embree") == 0);
    CHECK(strstr(out_buf, "build speedup against Embree") && strstr(out_buf, "embree-medium"));
#else
    CHECK_MSG(rc == 2, "exit %d", rc);
    CHECK(!out_buf[0]);
    CHECK_MSG(strstr(err_buf, "apt-get install libembree-dev") && strstr(err_buf, "reconfigure"),
              "%s", err_buf);
#endif
}

/* ---- The measurement in process: its rows are the builders' trees
 * (counted figures equal a direct build's), times are set, and the peer
 * rows exist exactly when Embree is compiled in. */
static void bench_run_rows(void) {
    hs_err err = {{0}};
    hs_scene *s = NULL;
    hs_hier *h = NULL;
    hs_gen_params gp = {"conference", 10000, 1, 0, 0};
    CHECK_OK(hs_gen(&gp, &s, &err), &err);
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    const hs_view *view = hs_scene_find_view(s, "near");
    CHECK(view);
    static hs_bench b;
    CHECK_OK(hs_bench_init(&b, NULL, 0, 24, 16, 2, &err), &err);
    CHECK_EQ_U(b.nrows, nstandalone());
    CHECK_EQ_U(b.nours, b.nrows);
    CHECK_OK(hs_bench_count(&b, s, h, view, NULL, &err), &err);
    CHECK_OK(hs_bench_time(&b, s, h, view, NULL, &err), &err);
    for (unsigned i = 0; i < b.nrows; i++) {
        const hs_bench_row *r = &b.row[i];
        CHECK(r->builder == hs_accel_builder_at(i) && !r->peer && r->traced);
        CHECK(r->build_s > 0 && r->trace_s > 0 && hs_bench_mrays(&b, i) > 0);
        CHECK(r->counted && hs_counters_work(&r->ctr) > 0 && r->cost_ray > 0 && r->hits > 0);
        hs_accel *t;
        CHECK_OK(hs_accel_build(r->builder, h, NULL, NULL, &t, &err), &err);
        hs_kd_cost c;
        hs_status st = hs_metrics_cost(t, &b.sah, &c, &err);
        hs_accel_stats as;
        hs_accel_stats_get(t, &as);
        hs_accel_free(t);
        CHECK_OK(st, &err);
        CHECK_EQ_U(r->nodes, as.nodes);
        CHECK_EQ_U(r->refs, as.refs);
        CHECK_MSG(r->c_sam == c.c_sam, "%s: %g vs %g", r->name, r->c_sam, c.c_sam);
        CHECK(r->q == c.q);
    }
    /* Times survive the lean protocol's round trip. */
    double bs[HS_BENCH_MAX_ROWS], ts[HS_BENCH_MAX_ROWS];
    for (unsigned i = 0; i < b.nrows; i++) hs_bench_times_get(&b, i, &bs[i], &ts[i]);
    hs_bench_times_set(&b, bs, ts);
    for (unsigned i = 0; i < b.nrows; i++) CHECK(b.row[i].build_s == bs[i]);
    hs_hier_free(h);
    hs_scene_free(s);
    hs_status st = hs_bench_init(&b, "sort", 1, 8, 8, 1, &err);
#if HS_HAVE_EMBREE
    CHECK_OK(st, &err);
    CHECK_EQ_U(b.nours, 1);
    CHECK(b.nrows > 1 && b.row[1].peer);
#else
    CHECK(st == HS_ERR_INPUT && strstr(err.msg, "libembree-dev"));
#endif
    CHECK(hs_bench_init(&b, "sort,nosuch", 0, 8, 8, 1, &err) == HS_ERR_INPUT &&
          strstr(err.msg, "nosuch"));
}

HS_TEST_MAIN(HS_CASE(bench_run_rows), HS_CASE(json_rows), HS_CASE(builders_option), HS_CASE(table),
             HS_CASE(bad_options), HS_CASE(peer_embree))
