/* analysis/pareto.c: speed against error, Pareto fronts (pareto.h). */
#include "pareto.h"

#include <math.h>
#include <string.h>

#include "json_out.h"
#include "metrics.h"
#include "svgplot.h"

static const char *ref_name(const char *structure) {
    return !strcmp(structure, "bvh") ? "bvh-sweep" : "sort-clip";
}
static int st_index(const char *structure) { return !strcmp(structure, "bvh") ? 1 : 0; }

static int same_cfg(const hs_pareto_cfg *x, const hs_accel_builder *b, unsigned a, unsigned s) {
    return x->b == b && x->a == a && x->samples == s;
}

static hs_status add(hs_pareto *p, size_t *cap, const hs_accel_builder *b, unsigned a, unsigned s,
                     hs_err *err) {
    for (size_t i = 0; i < p->m; i++)
        if (same_cfg(&p->c[i], b, a, s)) return HS_OK;
    if (p->m == *cap) {
        size_t nc = *cap ? *cap * 2 : 64;
        hs_pareto_cfg *n = hs_tryrealloc(p->c, nc * sizeof *n);
        if (!n) return hs_fail(err, HS_ERR_NOMEM, "out of memory (%zu configurations)", p->m);
        p->c = n;
        *cap = nc;
    }
    hs_pareto_cfg *c = &p->c[p->m++];
    memset(c, 0, sizeof *c);
    c->b = b;
    hs_accel_params_default(b, &c->p);
    c->p.lazy = 0;
    if (a) c->p.a = a;
    if (s) c->p.samples = s;
    c->a = a;
    c->samples = s;
    c->work = c->c_sam = c->cost_per_ray = NAN;
    c->build_s = c->count_build_s = NAN;
    return HS_OK;
}

static unsigned read_a(const hs_accel_builder *b, const hs_accel_params *p) {
    return b->options & HS_AOPT_A ? p->a : 0;
}
static unsigned read_s(const hs_accel_builder *b, const hs_accel_params *p) {
    return b->options & HS_AOPT_SAMPLES ? p->samples : 0;
}

hs_status hs_pareto_configs(hs_pareto *p, const hs_accel_builder *const *builders, size_t nb,
                            const unsigned *a, size_t na, const unsigned *samples, size_t ns,
                            const hs_accel_builder *def, const hs_accel_params *defp, hs_err *err) {
    p->c = NULL;
    p->m = 0;
    size_t cap = 0;
    if (!nb) return hs_fail(err, HS_ERR_INPUT, "pareto: no builder given");
    hs_status st = HS_OK;
    for (size_t i = 0; i < nb && st == HS_OK; i++) {
        const hs_accel_builder *b = builders[i];
        hs_accel_params dp;
        hs_accel_params_default(b, &dp);
        int ra = (b->options & HS_AOPT_A) != 0, rs = (b->options & HS_AOPT_SAMPLES) != 0;
        size_t ka = ra && na ? na : 1, ks = rs && ns ? ns : 1;
        for (size_t ia = 0; ia < ka && st == HS_OK; ia++)
            for (size_t is = 0; is < ks && st == HS_OK; is++)
                st = add(p, &cap, b, ra ? (na ? a[ia] : dp.a) : 0,
                         rs ? (ns ? samples[is] : dp.samples) : 0, err);
    }
    /* The reference of every structure present. */
    for (int k = 0; k < 2 && st == HS_OK; k++) {
        const char *stn = k ? "bvh" : "kd";
        int present = 0;
        for (size_t i = 0; i < p->m; i++) present |= !strcmp(p->c[i].b->structure, stn);
        const hs_accel_builder *rb = present ? hs_accel_builder_find(stn, ref_name(stn)) : NULL;
        if (rb) {
            hs_accel_params rp;
            hs_accel_params_default(rb, &rp);
            st = add(p, &cap, rb, read_a(rb, &rp), read_s(rb, &rp), err);
        }
    }
    if (st == HS_OK && def) st = add(p, &cap, def, read_a(def, defp), read_s(def, defp), err);
    if (st == HS_OK && def)
        for (size_t i = 0; i < p->m; i++)
            p->c[i].is_default = same_cfg(&p->c[i], def, read_a(def, defp), read_s(def, defp));
    if (st != HS_OK) hs_pareto_free(p);
    return st;
}

hs_status hs_pareto_measure(hs_pareto_cfg *c, const hs_hier *h, const hs_view *v, uint32_t w,
                            uint32_t hh, unsigned threads, hs_err *err) {
    hs_counters ctr;
    memset(&ctr, 0, sizeof ctr);
    hs_accel *t = NULL;
    double t0 = hs_now();
    hs_status st = hs_accel_build(c->b, h, &c->p, &ctr, &t, err);
    c->count_build_s = hs_now() - t0;
    if (st != HS_OK) return st;
    c->work = (double)hs_counters_work(&ctr);
    hs_kd_cost cost;
    st = hs_metrics_cost(t, &t->params.sah, &cost, err);
    c->c_sam = cost.c_sam;
    hs_accel_stats as;
    hs_accel_stats_get(t, &as);
    c->nodes = as.nodes;
    c->leaves = as.leaves;
    c->refs = as.refs;
    hs_ray_metrics rm;
    if (st == HS_OK) st = hs_metrics_rays(t, v, w, hh, threads, &rm, NULL, err);
    if (st == HS_OK) c->cost_per_ray = rm.cost_per_ray;
    if (!isfinite(c->build_s)) c->build_s = c->count_build_s;
    hs_accel_free(t);
    return st;
}

hs_status hs_pareto_time(const hs_pareto_cfg *c, const hs_hier *h, unsigned repeats, double *secs,
                         hs_err *err) {
    double best = INFINITY;
    for (unsigned r = 0; r < (repeats ? repeats : 1); r++) {
        hs_accel *t = NULL;
        double t0 = hs_now();
        hs_status st = hs_accel_build(c->b, h, &c->p, NULL, &t, err);
        double dt = hs_now() - t0;
        hs_accel_free(t);
        if (st != HS_OK) return st;
        if (dt < best) best = dt;
    }
    *secs = best;
    return HS_OK;
}

void hs_pareto_front(const double *x, const double *y, size_t m, int *on) {
    for (size_t i = 0; i < m; i++) {
        on[i] = isfinite(x[i]) && isfinite(y[i]);
        for (size_t j = 0; j < m && on[i]; j++) {
            if (j == i || !isfinite(x[j]) || !isfinite(y[j])) continue;
            if (x[j] <= x[i] && y[j] <= y[i] && (x[j] < x[i] || y[j] < y[i])) on[i] = 0;
        }
    }
}

void hs_pareto_finish(hs_pareto *p) {
    for (int k = 0; k < 2; k++) {
        const char *stn = k ? "bvh" : "kd";
        p->ref[k] = NULL;
        p->ref_fallback[k] = 0;
        const hs_pareto_cfg *best = NULL;
        for (size_t i = 0; i < p->m; i++) {
            hs_pareto_cfg *c = &p->c[i];
            if (strcmp(c->b->structure, stn)) continue;
            c->is_reference = 0;
            if (!strcmp(c->b->name, ref_name(stn)) && !p->ref[k]) p->ref[k] = c;
            if (isfinite(c->c_sam) && (!best || c->c_sam < best->c_sam)) best = c;
        }
        if (!p->ref[k] && best) {
            p->ref[k] = best;
            p->ref_fallback[k] = 1;
        }
        if (p->ref[k]) ((hs_pareto_cfg *)p->ref[k])->is_reference = 1;
    }
    double *x = hs_xcalloc(p->m ? p->m : 1, sizeof *x), *w = hs_xcalloc(p->m ? p->m : 1, sizeof *w),
           *y = hs_xcalloc(p->m ? p->m : 1, sizeof *y);
    int *on = hs_xcalloc(p->m ? p->m : 1, sizeof *on);
    for (size_t i = 0; i < p->m; i++) {
        hs_pareto_cfg *c = &p->c[i];
        const hs_pareto_cfg *r = p->ref[st_index(c->b->structure)];
        c->csam_err = r && r->c_sam > 0 ? (c->c_sam - r->c_sam) / r->c_sam : NAN;
        c->ray_err = r && r->cost_per_ray > 0
                         ? (c->cost_per_ray - r->cost_per_ray) / r->cost_per_ray
                         : NAN;
        x[i] = c->build_s;
        w[i] = c->work;
        y[i] = c->csam_err;
    }
    hs_pareto_front(x, y, p->m, on);
    for (size_t i = 0; i < p->m; i++) p->c[i].front_time = on[i];
    hs_pareto_front(w, y, p->m, on);
    for (size_t i = 0; i < p->m; i++) p->c[i].front_work = on[i];
    hs_free(x);
    hs_free(w);
    hs_free(y);
    hs_free(on);
}

void hs_pareto_label(const hs_pareto_cfg *c, char *buf, size_t cap) {
    size_t n = (size_t)snprintf(buf, cap, "%s", c->b->name);
    if (c->a && n < cap) n += (size_t)snprintf(buf + n, cap - n, " a=%u", c->a);
    if (c->samples && n < cap) snprintf(buf + n, cap - n, " s=%u", c->samples);
}

void hs_pareto_key(const hs_pareto *p, const hs_pareto_cfg *c, char *buf, size_t cap) {
    char av[16] = "-", sv[16] = "-";
    if (c->a) snprintf(av, sizeof av, "%u", c->a);
    if (c->samples) snprintf(sv, sizeof sv, "%u", c->samples);
    snprintf(buf, cap, "pareto;scene=%s;n=%u;view=%s;res=%ux%u;builder=%s;a=%s;samples=%s",
             p->scene, p->n, p->view, p->w, p->h, c->b->name, av, sv);
}

static void json_uint_or_null(FILE *f, unsigned v) {
    if (v)
        fprintf(f, "%u", v);
    else
        fputs("null", f);
}

void hs_pareto_jsonl(const hs_pareto *p, FILE *f) {
    for (size_t i = 0; i < p->m; i++) {
        const hs_pareto_cfg *c = &p->c[i];
        const hs_pareto_cfg *r = p->ref[st_index(c->b->structure)];
        char key[1024];
        hs_pareto_key(p, c, key, sizeof key);
        fprintf(f, "{\"schema\":\"%s\",\"key\":", HS_PARETO_SCHEMA);
        hs_json_str(f, key);
        fprintf(f, ",\"scene\":");
        hs_json_str(f, p->scene);
        fprintf(f, ",\"n\":%u,\"view\":", p->n);
        hs_json_str(f, p->view);
        fprintf(f, ",\"res\":\"%ux%u\",\"builder\":", p->w, p->h);
        hs_json_str(f, c->b->name);
        fprintf(f, ",\"structure\":");
        hs_json_str(f, c->b->structure);
        fprintf(f, ",\"a\":");
        json_uint_or_null(f, c->a);
        fprintf(f, ",\"samples\":");
        json_uint_or_null(f, c->samples);
        fprintf(f, ",\"default\":%s,\"reference\":%s,\"reference_builder\":",
                c->is_default ? "true" : "false", c->is_reference ? "true" : "false");
        hs_json_str_or_null(f, r ? r->b->name : NULL);
        fprintf(f, ",\"build_s\":");
        hs_json_num(f, c->build_s);
        fprintf(f,
                ",\"time_from\":\"%s\",\"count_build_s\":", p->lean ? "hiersah-lean" : "counting");
        hs_json_num(f, c->count_build_s);
        fprintf(f, ",\"work\":");
        hs_json_num(f, c->work);
        fprintf(f, ",\"c_sam\":");
        hs_json_num(f, c->c_sam);
        fprintf(f, ",\"cost_per_ray\":");
        hs_json_num(f, c->cost_per_ray);
        fprintf(f, ",\"csam_err\":");
        hs_json_num(f, c->csam_err);
        fprintf(f, ",\"ray_err\":");
        hs_json_num(f, c->ray_err);
        fprintf(f, ",\"nodes\":%llu,\"leaves\":%llu,\"refs\":%llu", (unsigned long long)c->nodes,
                (unsigned long long)c->leaves, (unsigned long long)c->refs);
        fprintf(f, ",\"front_time\":%s,\"front_work\":%s}\n", c->front_time ? "true" : "false",
                c->front_work ? "true" : "false");
    }
}

/* The configuration that dominates c on (x = time or work, y = error)
 * with the smallest x; NULL if none. */
static const hs_pareto_cfg *dominator(const hs_pareto *p, const hs_pareto_cfg *c, int work) {
    const hs_pareto_cfg *best = NULL;
    double cx = work ? c->work : c->build_s;
    for (size_t i = 0; i < p->m; i++) {
        const hs_pareto_cfg *d = &p->c[i];
        double dx = work ? d->work : d->build_s;
        if (d == c || !(dx <= cx && d->csam_err <= c->csam_err) ||
            !(dx < cx || d->csam_err < c->csam_err))
            continue;
        if (!best || dx < (work ? best->work : best->build_s)) best = d;
    }
    return best;
}

void hs_pareto_print(const hs_pareto *p, FILE *f) {
    fprintf(f, "pareto: %s, n = %u, view %s at %ux%u, build times from %s\n", p->scene, p->n,
            p->view, p->w, p->h, p->lean ? "hiersah-lean (counters compiled out)" : "this build");
    for (int k = 0; k < 2; k++)
        if (p->ref[k]) {
            char l[128];
            hs_pareto_label(p->ref[k], l, sizeof l);
            fprintf(f, "reference (%s): %s%s, C_SAM %.4f, cost/ray %.2f\n", k ? "BVH" : "k-d", l,
                    p->ref_fallback[k] ? " (lowest C_SAM: the usual reference is not registered)"
                                       : "",
                    p->ref[k]->c_sam, p->ref[k]->cost_per_ray);
        }
    fprintf(f, "%-26s %10s %14s %10s %9s %9s %9s %5s\n", "configuration", "build_s", "work",
            "C_SAM", "C_SAM err", "cost/ray", "ray err", "front");
    for (size_t i = 0; i < p->m; i++) {
        const hs_pareto_cfg *c = &p->c[i];
        char l[128], mark[8];
        hs_pareto_label(c, l, sizeof l);
        snprintf(mark, sizeof mark, "%s%s", c->front_time ? "T" : "", c->front_work ? "W" : "");
        fprintf(f, "%-26s %10.4f %14.0f %10.4f %+8.2f%% %9.2f %+8.2f%% %5s%s%s\n", l, c->build_s,
                c->work, c->c_sam, 100 * c->csam_err, c->cost_per_ray, 100 * c->ray_err, mark,
                c->is_default ? " default" : "", c->is_reference ? " ref" : "");
    }
    fprintf(f, "front: T = build time vs C_SAM error, W = counted work vs C_SAM error\n");
    for (size_t i = 0; i < p->m; i++) {
        const hs_pareto_cfg *c = &p->c[i];
        if (!c->is_default) continue;
        char l[128];
        hs_pareto_label(c, l, sizeof l);
        for (int w = 0; w < 2; w++) {
            int on = w ? c->front_work : c->front_time;
            const hs_pareto_cfg *d = on ? NULL : dominator(p, c, w);
            if (on)
                fprintf(f, "default configuration %s is on the %s front\n", l, w ? "work" : "time");
            else if (d) {
                char dl[128];
                hs_pareto_label(d, dl, sizeof dl);
                if (w)
                    fprintf(f,
                            "default configuration %s is NOT on the work front: %s does %.0f "
                            "work (%.0f) at C_SAM error %+.2f%% (%+.2f%%)\n",
                            l, dl, d->work, c->work, 100 * d->csam_err, 100 * c->csam_err);
                else
                    fprintf(f,
                            "default configuration %s is NOT on the time front: %s builds in "
                            "%.4f s (%.4f s) at C_SAM error %+.2f%% (%+.2f%%)\n",
                            l, dl, d->build_s, c->build_s, 100 * d->csam_err, 100 * c->csam_err);
            }
        }
    }
}

/* Indices of the front sorted by x. */
static size_t front_sorted(const hs_pareto *p, int work, double *fx, double *fy) {
    size_t k = 0;
    for (size_t i = 0; i < p->m; i++) {
        const hs_pareto_cfg *c = &p->c[i];
        if (!(work ? c->front_work : c->front_time)) continue;
        double x = work ? c->work : c->build_s;
        size_t j = k++;
        while (j > 0 && fx[j - 1] > x) {
            fx[j] = fx[j - 1];
            fy[j] = fy[j - 1];
            j--;
        }
        fx[j] = x;
        fy[j] = 100 * c->csam_err;
    }
    return k;
}

void hs_pareto_svg(const hs_pareto *p, int which, int standalone, FILE *f) {
    size_t m = p->m ? p->m : 1;
    double *x = hs_xcalloc(m, sizeof *x), *y = hs_xcalloc(m, sizeof *y);
    double *fx = hs_xcalloc(m, sizeof *fx), *fy = hs_xcalloc(m, sizeof *fy);
    double dx[1], dy[1];
    size_t nd = 0;
    for (size_t i = 0; i < p->m; i++) {
        x[i] = which ? p->c[i].work : p->c[i].build_s;
        y[i] = 100 * p->c[i].csam_err;
        if (p->c[i].is_default && !nd) dx[0] = x[i], dy[0] = y[i], nd = 1;
    }
    size_t nf = front_sorted(p, which, fx, fy);
    hs_svg_series se[3] = {{"configurations", x, y, p->m, HS_SVG_POINTS, "#1f77b4", 3},
                           {"Pareto front", fx, fy, nf, HS_SVG_POINTS | HS_SVG_LINE, "#d62728", 4},
                           {"default configuration", dx, dy, nd, HS_SVG_POINTS, "#2ca02c", 6}};
    char title[256];
    snprintf(title, sizeof title, "%s n=%u: %s vs C_SAM error", p->scene, p->n,
             which ? "counted work" : "build time");
    hs_svg_plot pl = {title,
                      which ? "counted work" : (p->lean ? "lean build time (s)" : "build time (s)"),
                      "C_SAM error vs reference (%)",
                      1,
                      0,
                      0,
                      0,
                      0,
                      0,
                      se,
                      3};
    hs_pareto_plot_range(y, p->m, &pl.ylo, &pl.yhi);
    hs_svg_write(&pl, standalone, f);
    hs_free(x);
    hs_free(y);
    hs_free(fx);
    hs_free(fy);
}

void hs_pareto_plot_range(const double *y, size_t m, double *lo, double *hi) {
    double a = INFINITY, b = -INFINITY;
    int out = 0;
    for (size_t i = 0; i < m; i++) {
        if (!isfinite(y[i])) continue;
        if (y[i] > 50) {
            out = 1;
            continue;
        }
        a = fmin(a, y[i]);
        b = fmax(b, y[i]);
    }
    *lo = *hi = 0;
    if (out && a < b) {
        *lo = a;
        *hi = b + 0.1 * (b - a);
    }
}

void hs_pareto_free(hs_pareto *p) {
    hs_free(p->c);
    p->c = NULL;
    p->m = 0;
}
