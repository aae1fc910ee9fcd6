/* tests/test_experiment.c: the experiment modules (analysis/table1.h,
 * analysis/sweep.h) on tiny generated scenes, and the
 * lean-child timing protocol (analysis/leanrun.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/leanrun.h"
#include "analysis/metrics.h"
#include "analysis/sweep.h"
#include "analysis/table1.h"
#include "check.h"
#include "scenes/gen.h"

/* ---- A small JSON reader: flattens one object into (path, value) pairs,
 * e.g. "run.build.candidates" -> "123", "view" -> "near" (unescaped). */
typedef struct jpair {
    char path[96], val[128];
} jpair;
typedef struct jdoc {
    jpair p[256];
    int n, bad;
    const char *s;
} jdoc;

static void jws(jdoc *d) {
    while (*d->s == ' ' || *d->s == '\t' || *d->s == '\n' || *d->s == '\r') d->s++;
}
static int jstring(jdoc *d, char *out, size_t cap) {
    size_t k = 0;
    if (*d->s != '"') return 0;
    for (d->s++; *d->s != '"'; d->s++) {
        char c = *d->s;
        if (!c || (unsigned char)c < 0x20) return 0;
        if (c == '\\') {
            c = *++d->s;
            if (c == 'u') {
                unsigned u;
                if (sscanf(d->s + 1, "%4x", &u) != 1) return 0;
                c = (char)u;
                d->s += 4;
            } else if (c != '"' && c != '\\' && c != '/') {
                return 0;
            }
        }
        if (k + 1 < cap) out[k++] = c;
    }
    out[k] = 0;
    d->s++;
    return 1;
}
static void jadd(jdoc *d, const char *path, const char *val) {
    if (d->n >= 256) {
        d->bad = 1;
        return;
    }
    snprintf(d->p[d->n].path, sizeof d->p[d->n].path, "%s", path);
    snprintf(d->p[d->n].val, sizeof d->p[d->n].val, "%s", val);
    d->n++;
}
static int jvalue(jdoc *d, const char *path);
static int jobject(jdoc *d, const char *path) {
    d->s++;
    jws(d);
    if (*d->s == '}') {
        d->s++;
        return 1;
    }
    for (;;) {
        char key[64], sub[96];
        jws(d);
        if (!jstring(d, key, sizeof key)) return 0;
        jws(d);
        if (*d->s++ != ':') return 0;
        snprintf(sub, sizeof sub, "%s%s%s", path, *path ? "." : "", key);
        if (!jvalue(d, sub)) return 0;
        jws(d);
        if (*d->s == ',') {
            d->s++;
            continue;
        }
        if (*d->s == '}') {
            d->s++;
            return 1;
        }
        return 0;
    }
}
static int jvalue(jdoc *d, const char *path) {
    jws(d);
    char buf[128];
    if (*d->s == '{') return jobject(d, path);
    if (*d->s == '"') {
        if (!jstring(d, buf, sizeof buf)) return 0;
        jadd(d, path, buf);
        return 1;
    }
    const char *lits[] = {"true", "false", "null"};
    for (int i = 0; i < 3; i++)
        if (!strncmp(d->s, lits[i], strlen(lits[i]))) {
            d->s += strlen(lits[i]);
            jadd(d, path, lits[i]);
            return 1;
        }
    char *end;
    strtod(d->s, &end);
    if (end == d->s || (*d->s != '-' && (*d->s < '0' || *d->s > '9'))) return 0;
    snprintf(buf, sizeof buf, "%.*s", (int)(end - d->s), d->s);
    d->s = end;
    jadd(d, path, buf);
    return 1;
}
/* Parses one line holding one object; 0 if it is not exactly that. */
static int jparse(const char *line, jdoc *d) {
    memset(d, 0, sizeof *d);
    d->s = line;
    jws(d);
    if (*d->s != '{' || !jvalue(d, "")) return 0;
    jws(d);
    return !*d->s && !d->bad;
}
static const char *jget(const jdoc *d, const char *path) {
    for (int i = 0; i < d->n; i++)
        if (!strcmp(d->p[i].path, path)) return d->p[i].val;
    return NULL;
}
static double jnum(const jdoc *d, const char *path) {
    const char *v = jget(d, path);
    return v ? strtod(v, NULL) : NAN;
}

/* Calls write(ctx, f) on a temporary file and returns its text (malloc'd). */
static char *capture(void (*write)(const void *, FILE *), const void *ctx) {
    FILE *f = tmpfile();
    if (!f) return NULL;
    write(ctx, f);
    long len = ftell(f);
    rewind(f);
    char *buf = calloc((size_t)len + 1, 1);
    if (buf && fread(buf, 1, (size_t)len, f) != (size_t)len) {
        free(buf);
        buf = NULL;
    }
    fclose(f);
    return buf;
}

/* ---- Table 1 on a tiny courtyard. */
static hs_scene *g_scene;
static hs_hier *g_hier;
static int tiny_scene(const char *family, unsigned long long n) {
    hs_err err = {{0}};
    hs_gen_params gp = {family, n, 1, 0, 0};
    if (hs_gen(&gp, &g_scene, &err) != HS_OK ||
        hs_hier_from_scene(g_scene, NULL, &g_hier, &err) != HS_OK) {
        fprintf(stderr, "%s\n", err.msg);
        return 0;
    }
    return 1;
}
static void tiny_free(void) {
    hs_hier_free(g_hier);
    hs_scene_free(g_scene);
    g_hier = NULL;
    g_scene = NULL;
}

static hs_status tiny_table1(hs_table1 *t, hs_err *err) {
    const hs_view *views[2] = {hs_scene_find_view(g_scene, "near"),
                               hs_scene_find_view(g_scene, "far")};
    if (!views[0] || !views[1]) return hs_fail(err, HS_ERR_INPUT, "no near/far view");
    hs_t1_params p = {32, 24, 1, 50, 32, 2};
    return hs_table1_run(g_hier, views, &p, t, err);
}

/* The counters a lazy structure of builder b needs to be complete (expanded
 * everywhere): the eager one's, by the builders' contract. */
static hs_status lazy_all_work(const hs_accel_builder *b, uint64_t *work, uint64_t *nodes,
                               hs_err *err) {
    hs_accel_params p;
    hs_accel_params_default(b, &p);
    p.lazy = 1;
    hs_counters c;
    memset(&c, 0, sizeof c);
    hs_accel *t;
    hs_status st = hs_accel_build(b, g_hier, &p, &c, &t, err);
    if (st != HS_OK) return st;
    st = hs_accel_expand_all(t, &c, err);
    *work = hs_counters_work(&c);
    hs_accel_stats as;
    hs_accel_stats_get(t, &as);
    *nodes = as.nodes;
    hs_accel_free(t);
    return st;
}

/* Eager cells are view-independent and equal the fully expanded lazy tree;
 * lazy cells build a part of it. */
static void table1_cells(void) {
    CHECK(tiny_scene("courtyard", 5000));
    static hs_table1 t;
    hs_err err = {{0}};
    CHECK_OK(tiny_table1(&t, &err), &err);
    CHECK_EQ_U(t.ntris, g_hier->ntris);
    for (int c = 0; c < HS_T1_CONFIGS; c++) {
        const hs_t1_config *cf = &hs_t1_configs[c];
        int e = cf->lazy ? c + 4 : c; /* the eager config of the same builder */
        CHECK(hs_t1_configs[e].scan == cf->scan && hs_t1_configs[e].hier == cf->hier &&
              !hs_t1_configs[e].lazy);
        for (int k = 0; k < HS_T1_VIEWS; k++) {
            const hs_t1_cell *cell = &t.cell[c][k], *eager = &t.cell[e][k];
            CHECK(cell->build_s > 0 && cell->trace_s > 0);
            CHECK(cell->build_s <= cell->r.build_s && cell->trace_s <= cell->r.trace_s);
            CHECK_EQ_U(cell->r.rays, 32 * 24);
            if (!cf->lazy) {
                uint64_t w, nodes;
                CHECK_OK(lazy_all_work(hs_t1_builder(cf), &w, &nodes, &err), &err);
                CHECK_EQ_U(hs_counters_work(&cell->r.build), w);
                CHECK_EQ_U(cell->r.nodes_built, nodes);
                CHECK(cell->r.complete);
                CHECK_EQ_U(hs_counters_work(&cell->r.build),
                           hs_counters_work(&t.cell[c][1 - k].r.build));
                CHECK_EQ_U(cell->r.v, t.cell[c][1 - k].r.v);
            } else {
                CHECK(cell->r.nodes_built <= eager->r.nodes_built);
                CHECK(cell->r.v <= eager->r.v);
            }
            /* Same view, same rays: every builder finds the same hits. */
            CHECK_EQ_U(cell->r.hits, t.cell[7][k].r.hits);
            CHECK_EQ_U(cell->r.distinct_hit, t.cell[7][k].r.distinct_hit);
        }
    }
    tiny_free();
}

/* The ratios are the stored cells' figures divided. */
static void table1_ratios(void) {
    CHECK(tiny_scene("courtyard", 5000));
    static hs_table1 t;
    hs_err err = {{0}};
    CHECK_OK(tiny_table1(&t, &err), &err);
    for (int k = 0; k < HS_T1_VIEWS; k++) {
        hs_t1_ratios q;
        hs_table1_ratios(&t, k, &q);
        double wl = (double)hs_counters_work(&t.cell[0][k].r.build);
        CHECK(wl > 0);
        CHECK(q.time_ls == t.cell[1][k].build_s / t.cell[0][k].build_s);
        CHECK(q.work_ls == hs_counters_work(&t.cell[1][k].r.build) / wl);
        CHECK(q.time_sort == t.cell[7][k].build_s / t.cell[0][k].build_s);
        CHECK(q.work_sort == hs_counters_work(&t.cell[7][k].r.build) / wl);
        for (int j = 0; j < HS_T1_CONFIGS / 2; j++)
            CHECK(q.time_hier[j] == t.cell[2 * j + 1][k].build_s / t.cell[2 * j][k].build_s);
        CHECK(q.trace_vs_sort[7] == 0);
        CHECK(q.trace_vs_sort[0] == 100.0 * (t.cell[0][k].trace_s / t.cell[7][k].trace_s - 1));
        CHECK_EQ_U(q.reads, t.cell[0][k].r.build.prims_touched);
        CHECK(q.reads_per_v == (double)q.reads / (double)t.cell[0][k].r.v);
        CHECK(fabs(q.reads_pct - 100.0 * (double)q.reads / g_hier->ntris) < 1e-9);
        /* New times: the time ratios follow them, the work ratios do not. */
        double b[HS_T1_CELLS], tr[HS_T1_CELLS];
        for (int i = 0; i < HS_T1_CELLS; i++) {
            b[i] = 1 + i;
            tr[i] = 0.5 + i;
        }
        static hs_table1 u;
        u = t;
        hs_table1_set_times(&u, b, tr);
        hs_t1_ratios q2;
        hs_table1_ratios(&u, k, &q2);
        CHECK(q2.time_ls == (double)(1 + 2 + k) / (1 + k));
        CHECK(q2.time_sort == (double)(1 + 14 + k) / (1 + k));
        CHECK(q2.work_ls == q.work_ls && q2.work_sort == q.work_sort);
        for (int j = 0; j < HS_T1_CONFIGS / 2; j++) {
            double w = (double)hs_counters_work(&t.cell[2 * j][k].r.build);
            CHECK(q.work_hier[j] == hs_counters_work(&t.cell[2 * j + 1][k].r.build) / w);
            CHECK(j < 2 ? !isnan(q.model_work_hier[j]) : isnan(q.model_work_hier[j]));
            CHECK(j < 2 || isnan(q.model_time_hier[j]));
        }
    }
    /* The model 1 + F / T: a soup build that costs exactly F + b v on each
     * view, against a hierarchy build that costs b v, is predicted exactly;
     * the fit goes through both cells. */
    for (int pair = 0; pair < 2; pair++) {
        static hs_table1 u;
        u = t;
        double F = 0.25, bb = 1e-4;
        double v[2] = {(double)u.cell[2 * pair + 1][0].r.v, (double)u.cell[2 * pair + 1][1].r.v};
        CHECK(v[0] != v[1]);
        for (int k = 0; k < HS_T1_VIEWS; k++) {
            u.cell[2 * pair + 1][k].build_s = F + bb * v[k];
            u.cell[2 * pair][k].build_s = bb * v[k];
        }
        hs_t1_model m;
        hs_table1_model(&u, pair, 0, &m);
        CHECK(fabs(m.f - F) < 1e-9 && fabs(m.b - bb) < 1e-12);
        for (int k = 0; k < HS_T1_VIEWS; k++) {
            CHECK(fabs(m.pred[k] - m.actual[k]) < 1e-9 * m.actual[k]);
            CHECK(fabs(m.actual[k] - (F + bb * v[k]) / (bb * v[k])) < 1e-9 * m.actual[k]);
            hs_t1_ratios q3;
            hs_table1_ratios(&u, k, &q3);
            CHECK(q3.model_time_hier[pair] == m.pred[k]);
        }
        /* A hierarchy build twice as dear: the model says so (ratio smaller). */
        for (int k = 0; k < HS_T1_VIEWS; k++) u.cell[2 * pair][k].build_s *= 2;
        hs_t1_model m2;
        hs_table1_model(&u, pair, 0, &m2);
        for (int k = 0; k < HS_T1_VIEWS; k++) CHECK(m2.pred[k] < m.pred[k]);
        /* Work: the fit is made from the counted work of the same cells. */
        hs_table1_model(&t, pair, 1, &m2);
        for (int k = 0; k < HS_T1_VIEWS; k++)
            CHECK(fabs(m2.f + m2.b * v[k] -
                       (double)hs_counters_work(&t.cell[2 * pair + 1][k].r.build)) <
                  1e-6 * (double)hs_counters_work(&t.cell[2 * pair + 1][k].r.build));
    }
    /* Eager pairs have no model. */
    hs_t1_model me;
    hs_table1_model(&t, 2, 0, &me);
    CHECK(isnan(me.f) && isnan(me.pred[0]) && isnan(me.pred[1]));
    tiny_free();
}

static void write_t1(const void *t, FILE *f) {
    hs_table1_json((const hs_table1 *)t, "tiny \"yard\"", f);
}
static void emit_t1(const void *t, FILE *f) { hs_table1_emit_times((const hs_table1 *)t, f); }

/* The JSON lines parse back to the stored figures; the timing lines too. */
static void table1_json(void) {
    CHECK(tiny_scene("courtyard", 5000));
    static hs_table1 t;
    hs_err err = {{0}};
    CHECK_OK(tiny_table1(&t, &err), &err);
    char *text = capture(write_t1, &t);
    CHECK(text);
    int line = 0;
    for (char *s = strtok(text, "\n"); s; s = strtok(NULL, "\n"), line++) {
        static jdoc d;
        CHECK_MSG(jparse(s, &d), "line %d is not one JSON object: %s", line, s);
        CHECK(line < HS_T1_CELLS);
        int c = line / 2, k = line % 2;
        const hs_t1_cell *cell = &t.cell[c][k];
        CHECK(!strcmp(jget(&d, "scene"), "tiny \"yard\""));
        CHECK(!strcmp(jget(&d, "view"), hs_t1_view_names[k]));
        CHECK(!strcmp(jget(&d, "kd"), hs_t1_builder(&hs_t1_configs[c])->name));
        CHECK(jnum(&d, "lazy") == hs_t1_configs[c].lazy &&
              jnum(&d, "scan") == hs_t1_configs[c].scan &&
              jnum(&d, "hier") == hs_t1_configs[c].hier);
        CHECK(jnum(&d, "width") == 32 && jnum(&d, "height") == 24 && jnum(&d, "threads") == 1);
        CHECK(fabs(jnum(&d, "lean_build_s") - cell->build_s) < 1e-6);
        CHECK(fabs(jnum(&d, "lean_trace_s") - cell->trace_s) < 1e-6);
        CHECK(jnum(&d, "run.work") == (double)hs_counters_work(&cell->r.build));
        CHECK(jnum(&d, "run.v") == (double)cell->r.v);
        CHECK(jnum(&d, "run.nodes_built") == (double)cell->r.nodes_built);
        CHECK(jnum(&d, "run.build.prims_touched") == (double)cell->r.build.prims_touched);
        CHECK(!strcmp(jget(&d, "run.complete"), cell->r.complete ? "true" : "false"));
        const hs_t1_config *cf = &hs_t1_configs[c];
        if (cf->lazy && !cf->hier) {
            hs_t1_model m;
            hs_table1_model(&t, c / 2, 1, &m);
            CHECK(fabs(jnum(&d, "vs_hier.model_work") - m.pred[k]) < 1e-9 * m.pred[k]);
            CHECK(fabs(jnum(&d, "vs_hier.work") - m.actual[k]) < 1e-9 * m.actual[k]);
            CHECK(fabs(jnum(&d, "vs_hier.f_work") - m.f) <= 1e-9 * fabs(m.f));
        } else {
            CHECK(!jget(&d, "vs_hier.work"));
        }
    }
    CHECK_EQ_U(line, HS_T1_CELLS);
    free(text);
    /* Timing lines: what the lean child prints, read back cell for cell. */
    text = capture(emit_t1, &t);
    CHECK(text);
    double b[HS_T1_CELLS], tr[HS_T1_CELLS];
    CHECK_OK(hs_lean_parse(text, HS_T1_CELLS, b, tr, &err), &err);
    for (int i = 0; i < HS_T1_CELLS; i++) {
        CHECK(fabs(b[i] - t.cell[i / 2][i % 2].build_s) < 1e-9);
        CHECK(fabs(tr[i] - t.cell[i / 2][i % 2].trace_s) < 1e-9);
    }
    free(text);
    tiny_free();
}

/* ---- Sweeps. */
static void sweep_params(hs_sweep_params *p, hs_sweep_kind kind) {
    memset(p, 0, sizeof *p);
    p->kind = kind;
    p->family = "courtyard";
    p->seed = 1;
    p->base = 5000;
    p->max_n = 20000;
    p->n = 8000;
    p->points = 3;
    p->view = "near";
    p->w = 24;
    p->h = 16;
    p->threads = 1;
    p->builder = hs_accel_builder_find("kd", "hier-scan");
    hs_accel_params_default(p->builder, &p->accel);
}

static void check_fits(const hs_sweep *s) {
    hs_fit f;
    CHECK(s->ok_work == hs_fit_linear(s->x, s->work, s->m, &f));
    CHECK(!s->ok_work || (f.a == s->fit_work.a && f.b == s->fit_work.b));
    CHECK(s->ok_time == hs_fit_linear(s->x, s->time, s->m, &f));
    CHECK(!s->ok_time || (f.a == s->fit_time.a && f.b == s->fit_time.b));
}

static void write_sw(const void *s, FILE *f) { hs_sweep_jsonl((const hs_sweep *)s, f); }

/* sweep n: the sizes grow geometrically from base to max; eager work grows
 * with n; the records parse back. */
static void sweep_n(void) {
    hs_sweep_params p;
    sweep_params(&p, HS_SWEEP_N);
    hs_sweep s;
    hs_err err = {{0}};
    CHECK_OK(hs_sweep_run(&p, &s, &err), &err);
    CHECK_EQ_U(s.m, 3);
    unsigned long long b, occ;
    hs_sweep_n_size(&p, 0, &b, &occ);
    CHECK(b == 5000 && occ == 0);
    hs_sweep_n_size(&p, 2, &b, &occ);
    CHECK(b == 5000 && occ == 15000);
    for (unsigned i = 0; i < s.m; i++) {
        CHECK(s.x[i] == s.pt[i].r.n);
        CHECK(s.work[i] == (double)hs_counters_work(&s.pt[i].r.build) && s.work[i] > 0);
        CHECK(s.work_per_x[i] == s.work[i] / s.pt[i].r.n);
        CHECK(s.time[i] == s.pt[i].build_s && s.pt[i].build_s == s.pt[i].r.build_s);
        CHECK(s.pt[i].r.complete);
        if (i) CHECK(s.x[i] > s.x[i - 1] && s.work[i] > s.work[i - 1]);
    }
    check_fits(&s);
    char *text = capture(write_sw, &s);
    CHECK(text);
    unsigned line = 0;
    for (char *l = strtok(text, "\n"); l; l = strtok(NULL, "\n"), line++) {
        static jdoc d;
        CHECK_MSG(jparse(l, &d), "record %u is not one JSON object: %s", line, l);
        CHECK(line < s.m);
        CHECK(!strcmp(jget(&d, "sweep"), "n") && !strcmp(jget(&d, "family"), "courtyard"));
        CHECK(!strcmp(jget(&d, "kd"), "hier-scan") && jnum(&d, "lazy") == 0);
        CHECK(jnum(&d, "point") == line && jnum(&d, "x") == s.x[line]);
        CHECK(jnum(&d, "run.work") == s.work[line] && jnum(&d, "run.n") == s.pt[line].r.n);
    }
    CHECK_EQ_U(line, s.m);
    free(text);
    /* New times refit the time series only. */
    double bt[3] = {1, 2, 3}, tt[3] = {4, 5, 6};
    hs_fit fw = s.fit_work;
    hs_sweep_set_times(&s, bt, tt);
    CHECK(s.time[2] == 3 && s.pt[2].trace_s == 6);
    CHECK(fw.a == s.fit_work.a && fw.b == s.fit_work.b);
    check_fits(&s);
    hs_sweep_free(&s);
}

/* sweep n, lazy: the view stays the same and the occluded triangles are
 * never hit, so the hits do not change with n, and v and the work change
 * little (the occluded geometry moves a few planes of the built part)
 * while n grows fourfold. */
static void sweep_n_lazy(void) {
    hs_sweep_params p;
    sweep_params(&p, HS_SWEEP_N);
    p.accel.lazy = 1;
    hs_sweep s;
    hs_err err = {{0}};
    CHECK_OK(hs_sweep_run(&p, &s, &err), &err);
    for (unsigned i = 1; i < s.m; i++) {
        CHECK(s.x[i] > s.x[i - 1]);
        CHECK_EQ_U(s.pt[i].r.hits, s.pt[0].r.hits);
        CHECK_EQ_U(s.pt[i].r.distinct_hit, s.pt[0].r.distinct_hit);
        CHECK_MSG(fabs((double)s.pt[i].r.v / s.pt[0].r.v - 1) < 0.15, "v %llu vs %llu",
                  (unsigned long long)s.pt[i].r.v, (unsigned long long)s.pt[0].r.v);
        CHECK_MSG(s.work[i] < 1.5 * s.work[0], "work %.0f vs %.0f", s.work[i], s.work[0]);
    }
    CHECK(s.x[s.m - 1] >= 3.9 * s.x[0]);
    hs_sweep_free(&s);
}

/* sweep v: one scene, x = v; lazy builds reference at most n primitives. */
static void sweep_v(void) {
    hs_sweep_params p;
    sweep_params(&p, HS_SWEEP_V);
    p.accel.lazy = 1;
    hs_sweep s;
    hs_err err = {{0}};
    CHECK_OK(hs_sweep_run(&p, &s, &err), &err);
    for (unsigned i = 0; i < s.m; i++) {
        CHECK(s.x[i] == (double)s.pt[i].r.v && s.x[i] > 0 && s.x[i] <= s.pt[i].r.n);
        CHECK_EQ_U(s.pt[i].r.n, s.pt[0].r.n);
        CHECK(s.work_per_x[i] == s.work[i] / s.x[i]);
        CHECK(!s.pt[i].r.complete || s.pt[i].r.v == s.pt[i].r.n);
    }
    check_fits(&s);
    hs_sweep_free(&s);
}

static void sweep_bad(void) {
    hs_sweep_params p;
    hs_sweep s;
    hs_err err = {{0}};
    sweep_params(&p, HS_SWEEP_N);
    p.points = 1;
    CHECK(hs_sweep_run(&p, &s, &err) == HS_ERR_INPUT && strstr(err.msg, "2 points"));
    sweep_params(&p, HS_SWEEP_N);
    p.max_n = p.base;
    CHECK(hs_sweep_run(&p, &s, &err) == HS_ERR_INPUT && strstr(err.msg, "--max"));
    sweep_params(&p, HS_SWEEP_V);
    p.family = "nosuch";
    CHECK(hs_sweep_run(&p, &s, &err) == HS_ERR_INPUT && strstr(err.msg, "nosuch"));
    sweep_params(&p, HS_SWEEP_N);
    p.view = "sideways";
    CHECK(hs_sweep_run(&p, &s, &err) == HS_ERR_INPUT && strstr(err.msg, "sideways"));
    CHECK(s.pt == NULL && s.x == NULL);
}

/* ---- The lean protocol. */
/* The first 4 lines recorded from `hiersah table1 --n 20k --res 64x48
 * --timing-lines`, reordered (any order is allowed), read as 4 cells. */
static const char recorded[] = "T 2 0.020520294 0.000593306\n"
                               "T 0 0.010121553 0.000538211\n"
                               "T 3 0.012738570 0.000281534\n"
                               "T 1 0.009130014 0.000269852\n";

static void lean_parse(void) {
    double b[4], t[4];
    hs_err err = {{0}};
    CHECK_OK(hs_lean_parse(recorded, 4, b, t, &err), &err);
    CHECK(b[0] == 0.010121553 && t[0] == 0.000538211);
    CHECK(b[1] == 0.009130014 && t[1] == 0.000269852);
    CHECK(b[2] == 0.020520294 && t[2] == 0.000593306);
    CHECK(b[3] == 0.012738570 && t[3] == 0.000281534);
    CHECK_OK(hs_lean_parse("", 0, b, t, &err), &err);
}

static void lean_malformed(void) {
    static const struct {
        const char *out, *why;
    } bad[] = {
        {"T 0 1.0 2.0\nT 1 1.0 2.0\nT 2 1.0 2.0\n", "3 of 4"}, /* a cell missing */
        {"T 0 1 2\nT 1 1 2\nT 1 1 2\nT 3 1 2\n", "line 3: cell 1 given twice"},
        {"T 0 1 2\nT 1 1 2\nT 2 1 2\nT 4 1 2\n", "line 4: cell 4 out of range"},
        {"T 0 1 2\nT 1 1 2\nT 2 1 2\nT 3 1 2", "line 4: no end of line"},
        {"T 0 1 2\n\nT 1 1 2\nT 2 1 2\nT 3 1 2\n", "line 2"},            /* empty line */
        {"table1: 50%\nT 0 1 2\nT 1 1 2\nT 2 1 2\nT 3 1 2\n", "line 1"}, /* other text */
        {"T 0 1 2\nT 1 -1 2\nT 2 1 2\nT 3 1 2\n", "line 2"},             /* negative */
        {"T 0 1 2\nT 1 nan 2\nT 2 1 2\nT 3 1 2\n", "line 2"},
        {"T 0 1 2\nT 1 1 inf\nT 2 1 2\nT 3 1 2\n", "line 2"},
        {"T 0 1 2 3\nT 1 1 2\nT 2 1 2\nT 3 1 2\n", "line 1"}, /* extra field */
        {"T 0 1\nT 1 1 2\nT 2 1 2\nT 3 1 2\n", "line 1"},     /* missing field */
        {"T 0 0 1 2\nT 1 1 2\nT 2 1 2\nT 3 1 2\n", "line 1"}, /* the old 2-index form */
        {"T -1 1 2\nT 1 1 2\nT 2 1 2\nT 3 1 2\n", "line 1"},
        {"T  0 1 2\nT 1 1 2\nT 2 1 2\nT 3 1 2\n", "line 1"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        double b[4], t[4];
        hs_err err = {{0}};
        hs_status st = hs_lean_parse(bad[i].out, 4, b, t, &err);
        CHECK_MSG(st == HS_ERR_INPUT, "case %zu accepted", i);
        CHECK_MSG(strstr(err.msg, bad[i].why) != NULL, "case %zu: '%s' lacks '%s'", i, err.msg,
                  bad[i].why);
    }
}

/* The real child: hiersah-lean prints what hs_lean_times reads; a child
 * that fails or prints the wrong cells is an error. */
static void lean_child(void) {
    const char *exe = HS_HIERSAH_LEAN_EXE;
    char *t1[] = {"table1",   "--n", "5000",           "--res", "16x12",
                  "--repeat", "1",   "--timing-lines", NULL};
    double b[HS_T1_CELLS], t[HS_T1_CELLS];
    hs_err err = {{0}};
    CHECK_OK(hs_lean_times(exe, t1, HS_T1_CELLS, b, t, &err), &err);
    for (int i = 0; i < HS_T1_CELLS; i++) CHECK(b[i] > 0 && t[i] > 0);
    CHECK(hs_lean_times(exe, t1, HS_T1_CELLS - 1, b, t, &err) == HS_ERR_INTERNAL);
    CHECK_MSG(strstr(err.msg, "out of range") && strstr(err.msg, "hiersah-lean"), "%s", err.msg);
    char *sw[] = {"sweep",    "n", "--base", "5000",  "--max",          "20000",
                  "--points", "3", "--res",  "16x12", "--timing-lines", NULL};
    CHECK_OK(hs_lean_times(exe, sw, 3, b, t, &err), &err);
    char *bad[] = {"table1", "--bogus", NULL};
    CHECK(hs_lean_times(exe, bad, HS_T1_CELLS, b, t, &err) == HS_ERR_INTERNAL);
    CHECK_MSG(strstr(err.msg, "exit status 2"), "%s", err.msg);
    CHECK(hs_lean_times("/nonexistent/hiersah-lean", t1, HS_T1_CELLS, b, t, &err) ==
          HS_ERR_INTERNAL);
    CHECK_MSG(strstr(err.msg, "/nonexistent/hiersah-lean"), "%s", err.msg);
}

HS_TEST_MAIN(HS_CASE(table1_cells), HS_CASE(table1_ratios), HS_CASE(table1_json), HS_CASE(sweep_n),
             HS_CASE(sweep_n_lazy), HS_CASE(sweep_v), HS_CASE(sweep_bad), HS_CASE(lean_parse),
             HS_CASE(lean_malformed), HS_CASE(lean_child))
