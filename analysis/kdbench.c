/* analysis/kdbench.c: the k-d builders side by side on one scene. */
#include "kdbench.h"

#include <math.h>
#include <string.h>

#include "analysis/metrics.h"
#include "builders/kd_trace.h"
#include "scenes/gen.h"

const hs_kd_method hs_kdbench_methods[HS_KDBENCH_METHODS] = {HS_KD_SORT, HS_KD_SORT_CLIP, HS_KD_SCAN,
                                                             HS_KD_HIER, HS_KD_HIER_SCAN};

/* Builder m on (h, view): fastest build, then the best trace of the tree. */
static hs_status bench_one(const hs_hier *hi, const hs_view *view, hs_kd_method m, unsigned repeat,
                           uint32_t w, uint32_t h, hs_kdbench_row *r, hs_err *err) {
    hs_kd_params p;
    hs_kd_params_default(&p, m);
    r->build_s = INFINITY;
    hs_kd_tree *keep = NULL;
    for (unsigned k = 0; k < repeat; k++) {
        hs_kd_tree *t;
        double t0 = hs_now();
        hs_status st = hs_kd_build(hi, &p, NULL, &t, err);
        if (st != HS_OK) {
            hs_kd_free(keep);
            hs_err_prefix(err, hs_kd_method_name(m));
            return st;
        }
        double dt = hs_now() - t0;
        if (dt < r->build_s) r->build_s = dt;
        hs_kd_free(keep);
        keep = t;
    }
    hs_kd_cost c;
    hs_status st = hs_kd_cost_get(keep, &keep->params.sah, &c, err);
    r->csam = c.c_sam;
    r->nodes = keep->nodes;
    double best = 0;
    hs_trace_stats ts;
    memset(&ts, 0, sizeof ts);
    for (unsigned k = 0; k < repeat && st == HS_OK; k++) {
        st = hs_trace_view(keep, view, w, h, 1, NULL, NULL, NULL, &ts, err);
        if (st == HS_OK && ts.rays_per_s > best) best = ts.rays_per_s;
    }
    r->mrays = best / 1e6;
    r->cost_ray = ts.rays ? (double)(ts.nodes_visited + ts.tris_tested) / ts.rays : 0;
    hs_kd_free(keep);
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
    for (int m = 0; m < HS_KDBENCH_METHODS && st == HS_OK; m++)
        st = bench_one(hi, view, hs_kdbench_methods[m], out->repeat, w, h, &out->row[m], err);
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
            b->family, b->ntris, hs_kd_method_name(hs_kdbench_methods[m]), r->build_s,
            b->ntris / r->build_s / 1e6, r->csam, r->cost_ray, r->mrays, (unsigned long long)r->nodes,
            b->repeat, b->w, b->h);
}
