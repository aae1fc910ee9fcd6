/* analysis/sweep_grid.c: the cells, keys and records of a generic sweep
 * (sweep.h "generic sweeps"). */
#include <string.h>

#include "sweep.h"

static int reads(const hs_accel_builder *b, unsigned opt) { return (b->options & opt) != 0; }

/* Values of a (or samples) cell count for builder b: the list, or one. */
static size_t dim(const hs_accel_builder *b, unsigned opt, size_t n) {
    return reads(b, opt) && n ? n : 1;
}

static size_t per_builder(const hs_grid *g, const hs_accel_builder *b) {
    return dim(b, HS_AOPT_A, g->na) * dim(b, HS_AOPT_SAMPLES, g->nsamples) *
           (g->repeats ? g->repeats : 1);
}

static size_t per_view(const hs_grid *g) {
    size_t s = 0;
    for (size_t i = 0; i < g->nbuilders; i++) s += per_builder(g, g->builders[i]);
    return s;
}

size_t hs_grid_count(const hs_grid *g) { return g->nscenes * g->nviews * per_view(g); }

void hs_grid_cell_at(const hs_grid *g, size_t k, hs_grid_cell *c) {
    memset(c, 0, sizeof *c);
    c->index = k;
    size_t pv = per_view(g);
    c->scene = k / (g->nviews * pv);
    k %= g->nviews * pv;
    c->view = k / pv;
    k %= pv;
    size_t b = 0;
    while (b + 1 < g->nbuilders && k >= per_builder(g, g->builders[b])) {
        k -= per_builder(g, g->builders[b]);
        b++;
    }
    c->builder = b;
    const hs_accel_builder *bb = g->builders[b];
    unsigned reps = g->repeats ? g->repeats : 1;
    size_t ns = dim(bb, HS_AOPT_SAMPLES, g->nsamples);
    c->repeat = (unsigned)(k % reps);
    k /= reps;
    size_t si = k % ns, ai = k / ns;
    hs_accel_params p;
    hs_accel_params_default(bb, &p);
    if (reads(bb, HS_AOPT_A)) c->a = g->na && g->a[ai] ? g->a[ai] : p.a;
    if (reads(bb, HS_AOPT_SAMPLES))
        c->samples = g->nsamples && g->samples[si] ? g->samples[si] : p.samples;
}

void hs_grid_params(const hs_grid *g, const hs_grid_cell *c, hs_accel_params *p) {
    const hs_accel_builder *b = g->builders[c->builder];
    hs_accel_params_default(b, p);
    p->lazy = g->lazy && reads(b, HS_AOPT_LAZY);
    if (c->a) p->a = c->a;
    if (c->samples) p->samples = c->samples;
}

/* Appends "name=value;" for a number, or "name=-;" for 0. */
static size_t put_u(char *buf, size_t cap, size_t n, const char *name, unsigned long long v) {
    if (n >= cap) return n;
    return n + (size_t)(v ? snprintf(buf + n, cap - n, "%s=%llu;", name, v)
                          : snprintf(buf + n, cap - n, "%s=-;", name));
}

void hs_grid_key(const hs_grid *g, const hs_grid_cell *c, char *buf, size_t cap) {
    size_t n = 0;
    if (g->scene_is_file[c->scene])
        n = (size_t)snprintf(buf, cap, "file=%s;", g->scene_label[c->scene]);
    else if (g->scene_n[c->scene])
        n = (size_t)snprintf(buf, cap, "family=%s;n=%llu;seed=%llu;", g->scene_label[c->scene],
                             g->scene_n[c->scene], g->seed ? g->seed : 1);
    else
        n = (size_t)snprintf(buf, cap, "family=%s;n=default;seed=%llu;", g->scene_label[c->scene],
                             g->seed ? g->seed : 1);
    hs_accel_params p;
    hs_grid_params(g, c, &p);
    if (n < cap)
        n += (size_t)snprintf(buf + n, cap - n, "view=%s;builder=%s;lazy=%d;", g->views[c->view],
                              g->builders[c->builder]->name, p.lazy);
    n = put_u(buf, cap, n, "a", c->a);
    n = put_u(buf, cap, n, "samples", c->samples);
    if (n < cap) snprintf(buf + n, cap - n, "res=%ux%u;repeat=%u", g->w, g->h, c->repeat);
}

void hs_grid_record(const hs_grid *g, const hs_grid_cell *c, const hs_run *r, double build_s,
                    double trace_s, FILE *f) {
    char key[1024];
    hs_grid_key(g, c, key, sizeof key);
    hs_accel_params p;
    hs_grid_params(g, c, &p);
    const hs_accel_builder *b = g->builders[c->builder];
    fprintf(f, "{\"schema\":\"%s\",\"key\":", HS_SWEEP_SCHEMA);
    hs_json_str(f, key);
    fprintf(f, ",\"cell\":%zu,\"file\":", c->index);
    hs_json_str_or_null(f, g->scene_is_file[c->scene] ? g->scene_label[c->scene] : NULL);
    fprintf(f, ",\"family\":");
    hs_json_str_or_null(f, g->scene_is_file[c->scene] ? NULL : g->scene_label[c->scene]);
    fprintf(f, ",\"n\":%u,\"seed\":%llu,\"view\":", r->n, g->seed ? g->seed : 1);
    hs_json_str(f, g->views[c->view]);
    fprintf(f, ",\"builder\":");
    hs_json_str(f, b->name);
    fprintf(f, ",\"structure\":");
    hs_json_str(f, b->structure);
    fprintf(f, ",\"lazy\":%d,\"a\":", p.lazy);
    if (c->a)
        fprintf(f, "%u", c->a);
    else
        fprintf(f, "null");
    fprintf(f, ",\"samples\":");
    if (c->samples)
        fprintf(f, "%u", c->samples);
    else
        fprintf(f, "null");
    fprintf(f, ",\"repeat\":%u,\"res\":\"%ux%u\",\"x\":%llu,\"work\":%llu,\"c_sam\":", c->repeat,
            g->w, g->h, p.lazy ? (unsigned long long)r->v : (unsigned long long)r->n,
            (unsigned long long)hs_counters_work(&r->build));
    hs_json_num(f, r->c_sam);
    fprintf(f, ",\"lean_build_s\":");
    hs_json_num(f, build_s);
    fprintf(f, ",\"lean_trace_s\":");
    hs_json_num(f, trace_s);
    fprintf(f, ",\"run\":");
    hs_run_json(r, f);
    fprintf(f, "}\n");
}
