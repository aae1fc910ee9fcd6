/* analysis/table1.c: the 16 cells of Table 1 and their ratios. */
#include "table1.h"

#include <math.h>
#include <string.h>

#include "leanrun.h"
#include "scenes/progress.h"

const hs_t1_config hs_t1_configs[HS_T1_CONFIGS] = {{1, 1, 1}, {1, 1, 0}, {1, 0, 1}, {1, 0, 0},
                                                   {0, 1, 1}, {0, 1, 0}, {0, 0, 1}, {0, 0, 0}};
const char *const hs_t1_view_names[HS_T1_VIEWS] = {"near", "far"};

const hs_accel_builder *hs_t1_builder(const hs_t1_config *c) {
    return hs_accel_builder_find("kd", c->hier ? (c->scan ? "hier-scan" : "hier")
                                               : (c->scan ? "scan" : "sort"));
}

/* One cell: the fastest of p->runs runs, the work of the first. */
static hs_status run_cell(const hs_hier *h, const hs_t1_config *c, const hs_view *v,
                          const hs_t1_params *p, hs_t1_cell *cell, hs_err *err) {
    const hs_accel_builder *b = hs_t1_builder(c);
    if (!b) return hs_fail(err, HS_ERR_INTERNAL, "table1: a builder is not registered");
    hs_accel_params ap;
    hs_accel_params_default(b, &ap);
    ap.lazy = c->lazy;
    ap.a = p->a;
    ap.samples = p->samples;
    unsigned runs = p->runs ? p->runs : 1;
    for (unsigned rep = 0; rep < runs; rep++) {
        hs_run r;
        hs_status st = hs_run_config(h, b, &ap, v, p->w, p->h, p->threads, &r, err);
        if (st != HS_OK) return st;
        if (rep == 0 || r.build_s < cell->build_s) cell->build_s = r.build_s;
        if (rep == 0 || r.trace_s < cell->trace_s) cell->trace_s = r.trace_s;
        if (rep == 0) cell->r = r;
    }
    return HS_OK;
}

hs_status hs_table1_run(const hs_hier *h, const hs_view *const views[HS_T1_VIEWS],
                        const hs_t1_params *p, hs_table1 *out, hs_err *err) {
    memset(out, 0, sizeof *out);
    out->p = *p;
    out->ntris = h->ntris;
    hs_prog pr;
    hs_prog_init(&pr, "table1 (cells)", HS_T1_CELLS, 0);
    for (int c = 0; c < HS_T1_CONFIGS; c++)
        for (int k = 0; k < HS_T1_VIEWS; k++) {
            hs_status st = run_cell(h, &hs_t1_configs[c], views[k], p, &out->cell[c][k], err);
            if (st != HS_OK) {
                hs_prog_end(&pr);
                return st;
            }
            hs_prog_step(&pr);
        }
    hs_prog_end(&pr);
    return HS_OK;
}

void hs_table1_set_times(hs_table1 *t, const double *build_s, const double *trace_s) {
    for (int c = 0; c < HS_T1_CONFIGS; c++)
        for (int k = 0; k < HS_T1_VIEWS; k++) {
            t->cell[c][k].build_s = build_s[c * HS_T1_VIEWS + k];
            t->cell[c][k].trace_s = trace_s[c * HS_T1_VIEWS + k];
        }
}

void hs_table1_emit_times(const hs_table1 *t, FILE *f) {
    for (int c = 0; c < HS_T1_CONFIGS; c++)
        for (int k = 0; k < HS_T1_VIEWS; k++)
            hs_lean_emit(f, (unsigned)(c * HS_T1_VIEWS + k), t->cell[c][k].build_s,
                         t->cell[c][k].trace_s);
}

static double cell_cost(const hs_t1_cell *c, int work) {
    return work ? (double)hs_counters_work(&c->r.build) : c->build_s;
}

void hs_table1_model(const hs_table1 *t, int pair, int work, hs_t1_model *m) {
    m->f = m->b = NAN;
    for (int k = 0; k < HS_T1_VIEWS; k++) m->pred[k] = m->actual[k] = NAN;
    if (pair < 0 || pair >= HS_T1_CONFIGS / 2 || !hs_t1_configs[2 * pair].lazy) return;
    const hs_t1_cell *hier = t->cell[2 * pair], *soup = t->cell[2 * pair + 1];
    for (int k = 0; k < HS_T1_VIEWS; k++)
        if (!(cell_cost(&hier[k], work) > 0) || !(cell_cost(&soup[k], work) > 0)) return;
    for (int k = 0; k < HS_T1_VIEWS; k++)
        m->actual[k] = cell_cost(&soup[k], work) / cell_cost(&hier[k], work);
    double v0 = (double)soup[0].r.v, v1 = (double)soup[1].r.v;
    if (v0 == v1) return;
    m->b = (cell_cost(&soup[1], work) - cell_cost(&soup[0], work)) / (v1 - v0);
    m->f = cell_cost(&soup[0], work) - m->b * v0;
    for (int k = 0; k < HS_T1_VIEWS; k++) m->pred[k] = 1 + m->f / cell_cost(&hier[k], work);
}

void hs_table1_ratios(const hs_table1 *t, int k, hs_t1_ratios *o) {
    memset(o, 0, sizeof *o);
    const hs_t1_cell *lsh = &t->cell[0][k], *ls = &t->cell[1][k], *sort = &t->cell[7][k];
    double wl = (double)hs_counters_work(&lsh->r.build);
    o->time_ls = ls->build_s / lsh->build_s;
    o->work_ls = wl > 0 ? hs_counters_work(&ls->r.build) / wl : NAN;
    o->time_sort = sort->build_s / lsh->build_s;
    o->work_sort = wl > 0 ? hs_counters_work(&sort->r.build) / wl : NAN;
    for (int c = 0; c < HS_T1_CONFIGS; c += 2)
        o->time_hier[c / 2] = t->cell[c + 1][k].build_s / t->cell[c][k].build_s;
    for (int j = 0; j < HS_T1_CONFIGS / 2; j++) {
        double w = (double)hs_counters_work(&t->cell[2 * j][k].r.build);
        o->work_hier[j] = w > 0 ? hs_counters_work(&t->cell[2 * j + 1][k].r.build) / w : NAN;
        hs_t1_model m;
        hs_table1_model(t, j, 0, &m);
        o->model_time_hier[j] = m.pred[k];
        hs_table1_model(t, j, 1, &m);
        o->model_work_hier[j] = m.pred[k];
    }
    for (int c = 0; c < HS_T1_CONFIGS; c++)
        o->trace_vs_sort[c] = 100.0 * (t->cell[c][k].trace_s / sort->trace_s - 1);
    o->reads = lsh->r.build.prims_touched;
    o->reads_pct = 100.0 * (double)o->reads / (t->ntris ? t->ntris : 1);
    o->reads_per_v = lsh->r.v ? (double)o->reads / (double)lsh->r.v : 0;
}

/* A lazy soup cell's ratio over its hierarchy partner, and the model's. */
static void model_json(const hs_table1 *t, int pair, int k, FILE *f) {
    static const char *const key[2] = {"time", "work"};
    fprintf(f, ",\"vs_hier\":{");
    for (int work = 0; work < 2; work++) {
        hs_t1_model m;
        hs_table1_model(t, pair, work, &m);
        fprintf(f, "%s\"%s\":", work ? "," : "", key[work]);
        hs_json_num(f, m.actual[k]);
        fprintf(f, ",\"model_%s\":", key[work]);
        hs_json_num(f, m.pred[k]);
        fprintf(f, ",\"f_%s\":", key[work]);
        hs_json_num(f, m.f);
        fprintf(f, ",\"b_%s\":", key[work]);
        hs_json_num(f, m.b);
    }
    fprintf(f, "}");
}

void hs_table1_json(const hs_table1 *t, const char *scene, FILE *f) {
    for (int c = 0; c < HS_T1_CONFIGS; c++)
        for (int k = 0; k < HS_T1_VIEWS; k++) {
            const hs_t1_config *cf = &hs_t1_configs[c];
            const hs_t1_cell *cell = &t->cell[c][k];
            fprintf(f, "{\"scene\":");
            hs_json_str(f, scene);
            fprintf(f,
                    ",\"view\":\"%s\",\"lazy\":%d,\"scan\":%d,\"hier\":%d,\"kd\":\"%s\","
                    "\"width\":%u,\"height\":%u,\"threads\":%u,\"lean_build_s\":%.6f,"
                    "\"lean_trace_s\":%.6f,\"run\":",
                    hs_t1_view_names[k], cf->lazy, cf->scan, cf->hier, hs_t1_builder(cf)->name,
                    t->p.w, t->p.h, t->p.threads, cell->build_s, cell->trace_s);
            hs_run_json(&cell->r, f);
            if (cf->lazy && !cf->hier) model_json(t, c / 2, k, f);
            fprintf(f, "}\n");
        }
}
