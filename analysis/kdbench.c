/* analysis/kdbench.c: the registered k-d builders side by side on one scene. */
#include "kdbench.h"

#include <math.h>
#include <string.h>

#include "analysis/metrics.h"
#include "builders/view_trace.h"
#include "scenes/gen.h"

/* Example builders of the registry that are not SAH builders: listed by
 * name, since the registry has no flag for them. "median" (builders/
 * kd_median.c) is docs/builders.md's example of how to add a builder: it
 * splits at the median centroid without the SAH, so it has no place among
 * the SAH builders compared here. */
static int is_example(const hs_accel_builder *b) { return !strcmp(b->name, "median"); }

size_t hs_kdbench_builders(const hs_accel_builder **out, size_t cap) {
    size_t k = 0;
    const hs_accel_builder *sort = hs_accel_builder_find("kd", "sort");
    if (sort && k < cap) out[k++] = sort;
    for (size_t i = 0; i < hs_accel_builder_count() && k < cap; i++) {
        const hs_accel_builder *b = hs_accel_builder_at(i);
        if (strcmp(b->structure, "kd") || b == sort || is_example(b)) continue;
        out[k++] = b;
    }
    return k;
}

/* Builder b on (h, view): fastest build, then the best trace of the
 * structure. */
static hs_status bench_one(const hs_hier *hi, const hs_view *view, const hs_accel_builder *b,
                           unsigned repeat, uint32_t w, uint32_t h, hs_kdbench_row *r,
                           hs_err *err) {
    hs_accel_params p;
    hs_accel_params_default(b, &p);
    r->builder = b;
    r->build_s = INFINITY;
    hs_accel *keep = NULL;
    for (unsigned k = 0; k < repeat; k++) {
        hs_accel *t;
        double t0 = hs_now();
        hs_status st = hs_accel_build(b, hi, &p, NULL, &t, err);
        if (st != HS_OK) {
            hs_accel_free(keep);
            hs_err_prefix(err, b->name);
            return st;
        }
        double dt = hs_now() - t0;
        if (dt < r->build_s) r->build_s = dt;
        hs_accel_free(keep);
        keep = t;
    }
    hs_kd_cost c;
    hs_status st = hs_metrics_cost(keep, &keep->params.sah, &c, err);
    r->csam = c.c_sam;
    hs_accel_stats as;
    hs_accel_stats_get(keep, &as);
    r->nodes = as.nodes;
    double best = 0;
    hs_trace_stats ts;
    memset(&ts, 0, sizeof ts);
    for (unsigned k = 0; k < repeat && st == HS_OK; k++) {
        st = hs_view_trace(keep, view, w, h, 1, NULL, NULL, NULL, &ts, err);
        if (st == HS_OK && ts.rays_per_s > best) best = ts.rays_per_s;
    }
    r->mrays = best / 1e6;
    r->cost_ray = ts.rays ? (double)(ts.nodes_visited + ts.tris_tested) / ts.rays : 0;
    hs_accel_free(keep);
    return st;
}

hs_status hs_kdbench_run(const char *family, unsigned long long n, unsigned repeat, uint32_t w,
                         uint32_t h, hs_kdbench *out, hs_err *err) {
    memset(out, 0, sizeof *out);
    out->family = family;
    out->repeat = repeat ? repeat : 1;
    out->w = w;
    out->h = h;
    hs_scene *s = NULL;
    hs_hier *hi = NULL;
    hs_gen_params gp = {family, n, 1, 0, 0};
    hs_status st = hs_gen(&gp, &s, err);
    if (st == HS_OK) {
        st = hs_hier_from_scene(s, NULL, &hi, err);
        if (st != HS_OK) hs_err_prefix(err, family);
    }
    const hs_view *view = st == HS_OK ? hs_scene_find_view(s, "near") : NULL;
    if (st == HS_OK && !view) st = hs_fail(err, HS_ERR_INPUT, "%s has no near view", family);
    if (st == HS_OK) out->ntris = hi->ntris;
    const hs_accel_builder *bs[HS_KDBENCH_MAX];
    size_t nb = hs_kdbench_builders(bs, HS_KDBENCH_MAX);
    if (st == HS_OK && (nb == 0 || strcmp(bs[0]->name, "sort")))
        st = hs_fail(err, HS_ERR_INTERNAL, "kdbench: no sort builder registered");
    for (size_t m = 0; m < nb && st == HS_OK; m++) {
        st = bench_one(hi, view, bs[m], out->repeat, w, h, &out->row[m], err);
        if (st == HS_OK) out->nrows = (unsigned)(m + 1);
    }
    hs_hier_free(hi);
    hs_scene_free(s);
    return st;
}

void hs_kdbench_json(const hs_kdbench *b, int m, FILE *f) {
    const hs_kdbench_row *r = &b->row[m];
    fprintf(f,
            "{\"bench\":\"kd\",\"family\":\"%s\",\"n\":%u,\"kd\":\"%s\",\"build_s\":%.6f,"
            "\"mtri_per_s\":%.4f,\"c_sam\":%.6f,\"cost_per_ray\":%.4f,\"mrays_per_s_1thread\":%.4f,"
            "\"nodes\":%llu,\"repeat\":%u,\"res\":\"%ux%u\"}\n",
            b->family, b->ntris, r->builder ? r->builder->name : "?", r->build_s,
            b->ntris / r->build_s / 1e6, r->csam, r->cost_ray, r->mrays,
            (unsigned long long)r->nodes, b->repeat, b->w, b->h);
}
