/* analysis/sweep.c: sweep n and sweep v (Figures 5 and 6). */
#include "sweep.h"

#include <math.h>
#include <string.h>

#include "leanrun.h"
#include "plot.h"
#include "scenes/progress.h"
#include "scenes/outfile.h"
#include "scenes/gen.h"

const char *hs_sweep_xname(hs_sweep_kind k) { return k == HS_SWEEP_V ? "v" : "n"; }

void hs_sweep_n_size(const hs_sweep_params *p, unsigned i, unsigned long long *base,
                     unsigned long long *occluded) {
    double f = (double)i / (p->points - 1);
    unsigned long long total = (unsigned long long)llround(p->base *
                                                           pow((double)p->max_n / p->base, f));
    *base = p->base;
    *occluded = total > p->base ? total - p->base : 0;
    if (*occluded && *occluded < HS_GEN_OCCLUDED_MIN) *occluded = HS_GEN_OCCLUDED_MIN;
}

/* Lerp of two views (t in [0,1]). */
static hs_view lerp_view(const hs_view *a, const hs_view *b, double t) {
    hs_view v = *a;
    for (int k = 0; k < 3; k++) {
        v.eye[k] = a->eye[k] + t * (b->eye[k] - a->eye[k]);
        v.target[k] = a->target[k] + t * (b->target[k] - a->target[k]);
        v.up[k] = a->up[k] + t * (b->up[k] - a->up[k]);
    }
    v.fov_y = a->fov_y + t * (b->fov_y - a->fov_y);
    return v;
}

static hs_status find_view(const hs_sweep_params *p, const hs_scene *s, const hs_hier *h,
                           const char *name, hs_view *out, hs_err *err) {
    if (p->view_fn) return p->view_fn(p->view_ctx, s, h, name, out, err);
    const hs_view *v = hs_scene_find_view(s, name);
    if (!v) return hs_fail(err, HS_ERR_INPUT, "%s: no view named '%s'", p->family, name);
    *out = *v;
    return HS_OK;
}

/* Generates point i's scene and hierarchy (a family scene as `hiersah
 * gen` makes it, hierarchy from the scene graph). */
static hs_status load_scene(const hs_sweep_params *p, unsigned i, hs_scene **s, hs_hier **h,
                            hs_err *err) {
    unsigned long long n = p->n, occ = 0;
    if (p->kind == HS_SWEEP_N) hs_sweep_n_size(p, i, &n, &occ);
    hs_gen_params gp = {p->family, n, p->seed ? p->seed : 1, occ, 0};
    *s = NULL;
    *h = NULL;
    hs_status st = hs_gen(&gp, s, err);
    if (st == HS_OK) st = hs_scene_validate(*s, err);
    if (st != HS_OK) return st; /* gen messages name the family */
    hs_hier_opts ho = {0};
    st = hs_hier_from_scene(*s, &ho, h, err);
    if (st == HS_OK && (*h)->ntris == 0) {
        hs_hier_free(*h);
        *h = NULL;
        st = hs_fail(err, HS_ERR_INPUT, "the scene has no triangles");
    }
    if (st != HS_OK) hs_err_prefix(err, p->family);
    return st;
}

static hs_status check_params(const hs_sweep_params *p, hs_err *err) {
    if (p->points < 2)
        return hs_fail(err, HS_ERR_INPUT, "a sweep needs at least 2 points, not %u", p->points);
    if (!p->family || !hs_gen_family_help(p->family))
        return hs_fail(err, HS_ERR_INPUT, "unknown family '%s'", p->family ? p->family : "");
    if (p->kind == HS_SWEEP_N && (!p->base || p->max_n <= p->base))
        return hs_fail(err, HS_ERR_INPUT, "--max (%llu) must exceed --base (%llu)", p->max_n,
                       p->base);
    if (p->kind == HS_SWEEP_N && !p->view)
        return hs_fail(err, HS_ERR_INPUT, "sweep n: no view given");
    if (!p->builder) return hs_fail(err, HS_ERR_INPUT, "sweep: no builder given");
    return HS_OK;
}

static hs_status alloc_sweep(hs_sweep *s, unsigned m, hs_err *err) {
    s->m = m;
    s->pt = hs_trycalloc(m, sizeof *s->pt);
    s->x = hs_trycalloc(m, sizeof(double));
    s->work = hs_trycalloc(m, sizeof(double));
    s->time = hs_trycalloc(m, sizeof(double));
    s->work_per_x = hs_trycalloc(m, sizeof(double));
    if (!s->pt || !s->x || !s->work || !s->time || !s->work_per_x)
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (%u sweep points)", m);
    return HS_OK;
}

hs_status hs_sweep_run(const hs_sweep_params *p, hs_sweep *out, hs_err *err) {
    memset(out, 0, sizeof *out);
    hs_status st = check_params(p, err);
    if (st != HS_OK) return st;
    out->p = *p;
    if ((st = alloc_sweep(out, p->points, err)) != HS_OK) {
        hs_sweep_free(out);
        return st;
    }
    int over_v = p->kind == HS_SWEEP_V;
    hs_scene *s = NULL;
    hs_hier *h = NULL;
    hs_view v0, v1;
    memset(&v0, 0, sizeof v0);
    memset(&v1, 0, sizeof v1);
    hs_prog pr;
    hs_prog_init(&pr, over_v ? "sweep v" : "sweep n", p->points, p->quiet);
    for (unsigned i = 0; i < p->points && st == HS_OK; i++) {
        if (!s || !over_v) {
            hs_hier_free(h);
            hs_scene_free(s);
            st = load_scene(p, i, &s, &h, err);
            if (st == HS_OK) st = find_view(p, s, h, over_v ? "near" : p->view, &v0, err);
            if (st == HS_OK && over_v) st = find_view(p, s, h, "far", &v1, err);
            if (st != HS_OK) break;
        }
        hs_view cam = over_v ? lerp_view(&v0, &v1, (double)i / (p->points - 1)) : v0;
        hs_sweep_point *pt = &out->pt[i];
        st = hs_run_config(h, p->builder, &p->accel, &cam, p->w, p->h, p->threads, &pt->r, err);
        pt->build_s = pt->r.build_s;
        pt->trace_s = pt->r.trace_s;
        hs_prog_step(&pr);
    }
    hs_prog_end(&pr);
    hs_hier_free(h);
    hs_scene_free(s);
    if (st != HS_OK) {
        hs_sweep_free(out);
        return st;
    }
    hs_sweep_refit(out);
    return HS_OK;
}

void hs_sweep_refit(hs_sweep *s) {
    int over_v = s->p.kind == HS_SWEEP_V;
    for (unsigned i = 0; i < s->m; i++) {
        const hs_sweep_point *pt = &s->pt[i];
        s->x[i] = over_v ? (double)pt->r.v : (double)pt->r.n;
        s->work[i] = (double)hs_counters_work(&pt->r.build);
        s->time[i] = pt->build_s;
        s->work_per_x[i] = over_v ? s->work[i] / (s->x[i] > 0 ? s->x[i] : 1) : s->work[i] / pt->r.n;
    }
    s->ok_work = hs_fit_linear(s->x, s->work, s->m, &s->fit_work);
    s->ok_time = hs_fit_linear(s->x, s->time, s->m, &s->fit_time);
    s->ok_power = hs_fit_power(s->x, s->work, s->m, &s->fit_power);
}

void hs_sweep_set_times(hs_sweep *s, const double *build_s, const double *trace_s) {
    for (unsigned i = 0; i < s->m; i++) {
        s->pt[i].build_s = build_s[i];
        s->pt[i].trace_s = trace_s[i];
    }
    hs_sweep_refit(s);
}

void hs_sweep_emit_times(const hs_sweep *s, FILE *f) {
    for (unsigned i = 0; i < s->m; i++) hs_lean_emit(f, i, s->pt[i].build_s, s->pt[i].trace_s);
}

void hs_sweep_jsonl(const hs_sweep *s, FILE *f) {
    for (unsigned i = 0; i < s->m; i++) {
        fprintf(f, "{\"sweep\":\"%s\",\"family\":", hs_sweep_xname(s->p.kind));
        hs_json_str(f, s->p.family);
        fprintf(f,
                ",\"kd\":\"%s\",\"lazy\":%d,\"point\":%u,\"x\":%.0f,\"lean_build_s\":%.6f,"
                "\"lean_trace_s\":%.6f,\"run\":",
                s->p.builder->name, s->p.accel.lazy, i, s->x[i], s->pt[i].build_s,
                s->pt[i].trace_s);
        hs_run_json(&s->pt[i].r, f);
        fprintf(f, "}\n");
    }
}

hs_status hs_sweep_write_jsonl(const hs_sweep *s, const char *path, hs_err *err) {
    hs_outfile out;
    hs_status st = hs_outfile_open(&out, path, err);
    if (st != HS_OK) return st;
    hs_sweep_jsonl(s, out.fp);
    return hs_outfile_commit(&out, err); /* reports ferror and flush errors */
}

hs_status hs_sweep_plot(const hs_sweep *s, const char *path, hs_err *err) {
    int over_v = s->p.kind == HS_SWEEP_V;
    hs_plot_series se[2] = {
        {"counted work", s->x, s->work, s->m, s->ok_work, s->fit_work.a, s->fit_work.b, 0},
        {"build time (s)", s->x, s->time, s->m, 0, 0, 0, 1}};
    char title[256];
    snprintf(title, sizeof title, "sweep %s: %s %s%s", hs_sweep_xname(s->p.kind), s->p.family,
             s->p.builder->name, s->p.accel.lazy ? " (lazy)" : "");
    hs_plot pl = {title,  over_v ? "v (distinct primitives referenced)" : "n (triangles)",
                  "work", "build time (s)",
                  0,      0,
                  se,     2};
    return hs_plot_write(&pl, path, err);
}

void hs_sweep_free(hs_sweep *s) {
    hs_free(s->pt);
    hs_free(s->x);
    hs_free(s->work);
    hs_free(s->time);
    hs_free(s->work_per_x);
    memset(s, 0, sizeof *s);
}
