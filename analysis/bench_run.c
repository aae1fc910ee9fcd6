/* analysis/bench_run.c: builders and peers side by side (bench_run.h). */
#include "bench_run.h"

#include <math.h>
#include <string.h>

#include "analysis/json_out.h"
#include "analysis/metrics.h"
#if HS_HAVE_EMBREE
#include "analysis/peer_embree.h"
#endif
#include "scenes/progress.h"

int hs_bench_have_embree(void) { return HS_HAVE_EMBREE ? 1 : 0; }

const char *hs_bench_embree_version(void) {
#if HS_HAVE_EMBREE
    return hs_embree_version();
#else
    return NULL;
#endif
}

static void row_clear(hs_bench_row *r) {
    memset(r, 0, sizeof *r);
    r->build_s = r->trace_s = NAN;
    r->c_sam = r->q = r->cost_ray = NAN;
    r->traced = 1;
}

static hs_status add_builder(hs_bench *b, const hs_accel_builder *e, hs_err *err) {
    for (unsigned i = 0; i < b->nrows; i++)
        if (b->row[i].builder == e)
            return hs_fail(err, HS_ERR_INPUT, "--builders: '%s' is named twice", e->name);
    if (b->nrows == HS_BENCH_MAX_ROWS)
        return hs_fail(err, HS_ERR_LIMIT, "more than %d rows", HS_BENCH_MAX_ROWS);
    hs_bench_row *r = &b->row[b->nrows++];
    row_clear(r);
    r->name = e->name;
    r->structure = e->structure;
    r->builder = e;
    return HS_OK;
}

hs_status hs_bench_init(hs_bench *b, const char *list, int peer_embree, uint32_t w, uint32_t h,
                        unsigned repeat, hs_err *err) {
    memset(b, 0, sizeof *b);
    b->w = w;
    b->h = h;
    b->repeat = repeat ? repeat : 1;
    b->sah = hs_sah_default();
    hs_status st = HS_OK;
    if (!list || !*list) {
        for (size_t i = 0; i < hs_accel_builder_count() && st == HS_OK; i++)
            if (hs_accel_builder_standalone(hs_accel_builder_at(i)))
                st = add_builder(b, hs_accel_builder_at(i), err);
    } else {
        const char *p = list;
        while (st == HS_OK) {
            const char *q = strchr(p, ',');
            size_t len = q ? (size_t)(q - p) : strlen(p);
            char name[64];
            if (len == 0 || len >= sizeof name) {
                st = hs_fail(err, HS_ERR_INPUT,
                             "--builders: bad list '%s' (names separated by ',')", list);
                break;
            }
            memcpy(name, p, len);
            name[len] = 0;
            const hs_accel_builder *e = hs_accel_builder_find(NULL, name);
            if (!e) {
                char kd[512], bvh[512];
                hs_accel_builder_names("kd", ", ", kd, sizeof kd);
                hs_accel_builder_names("bvh", ", ", bvh, sizeof bvh);
                st = hs_fail(err, HS_ERR_INPUT, "--builders: no builder '%s' (kd: %s; bvh: %s)",
                             name, kd, *bvh ? bvh : "none registered");
                break;
            }
            st = add_builder(b, e, err);
            if (!q) break;
            p = q + 1;
        }
    }
    b->nours = b->nrows;
    if (st != HS_OK || !peer_embree) return st;
#if HS_HAVE_EMBREE
    for (unsigned i = 0; i < HS_EMBREE_ROWS; i++) {
        if (b->nrows == HS_BENCH_MAX_ROWS)
            return hs_fail(err, HS_ERR_LIMIT, "more than %d rows", HS_BENCH_MAX_ROWS);
        hs_bench_row *r = &b->row[b->nrows++];
        row_clear(r);
        r->name = hs_embree_row_name(i);
        r->structure = "bvh";
        r->peer = 1;
        r->traced = hs_embree_row_traced(i);
    }
    return HS_OK;
#else
    return hs_fail(err, HS_ERR_INPUT,
                   "--peer embree: this hiersah was built without Embree; install it "
                   "(apt-get install libembree-dev), then reconfigure and rebuild "
                   "(cmake -S . -B build && cmake --build build)");
#endif
}

/* The meter (scenes/progress.h) names the row being run. */
static void progress_row(hs_prog *p, char *what, size_t cap, const char *phase, const hs_bench *b,
                         unsigned i, uint64_t done) {
    snprintf(what, cap, "bench (%s %s)", phase, b->row[i].name);
    p->what = what;
    hs_prog_set(p, done);
}

static hs_accel_params eager_params(const hs_accel_builder *e) {
    hs_accel_params p;
    hs_accel_params_default(e, &p);
    p.lazy = 0;
    return p;
}

/* ==== counted figures =================================================== */

static hs_status count_ours(hs_bench *b, hs_bench_row *r, const hs_hier *h, const hs_view *view,
                            hs_err *err) {
    hs_accel_params p = eager_params(r->builder);
    hs_accel *t = NULL;
    memset(&r->ctr, 0, sizeof r->ctr);
    hs_status st = hs_accel_build(r->builder, h, &p, &r->ctr, &t, err);
    if (st != HS_OK) {
        hs_err_prefix(err, r->name);
        return st;
    }
    r->counted = HS_ENABLE_COUNTERS;
    hs_kd_cost c;
    st = hs_metrics_cost(t, &b->sah, &c, err);
    if (st == HS_OK) {
        r->c_sam = c.c_sam;
        r->q = c.q;
        hs_accel_stats as;
        hs_accel_stats_get(t, &as);
        r->nodes = as.nodes;
        r->refs = as.refs;
        hs_trace_stats ts;
        st = hs_view_trace(t, view, b->w, b->h, 1, NULL, NULL, NULL, &ts, err);
        if (st == HS_OK) {
            r->hits = ts.hits;
            r->cost_ray = ts.rays ? (double)(ts.nodes_visited + ts.tris_tested) / ts.rays : 0;
        }
    }
    if (st != HS_OK) hs_err_prefix(err, r->name);
    hs_accel_free(t);
    return st;
}

#if HS_HAVE_EMBREE
static hs_status count_peer(hs_bench *b, hs_embree *e, unsigned k, const hs_scene *s,
                            const hs_hier *h, const hs_camera *cam, hs_err *err) {
    hs_bench_row *r = &b->row[b->nours + k];
    hs_embree_accel *a = NULL;
    double bs;
    hs_status st = hs_embree_build(e, k, s, h, &b->sah, &a, &bs, err);
    if (st == HS_OK && hs_embree_row_has_cost(k)) {
        hs_embree_cost c;
        st = hs_embree_cost_get(a, &c, err);
        r->c_sam = c.c_sam;
        r->q = hs_quality(c.c_sam, b->sah.k_i, (double)h->ntris, 2.0);
        r->nodes = c.nodes;
        r->refs = c.refs;
    }
    if (st == HS_OK && r->traced) {
        double ts;
        st = hs_embree_trace(a, cam, &ts, &r->hits, err);
    }
    hs_embree_free(a);
    return st;
}
#endif

hs_status hs_bench_count(hs_bench *b, const hs_scene *s, const hs_hier *h, const hs_view *view,
                         FILE *progress, hs_err *err) {
    b->ntris = h->ntris;
    hs_status st = HS_OK;
    hs_prog pr;
    char what[96];
    hs_prog_init(&pr, "bench (counting)", b->nrows, progress == NULL);
    for (unsigned i = 0; i < b->nours && st == HS_OK; i++) {
        progress_row(&pr, what, sizeof what, "counting", b, i, i);
        st = count_ours(b, &b->row[i], h, view, err);
    }
#if HS_HAVE_EMBREE
    if (st != HS_OK || b->nrows == b->nours) {
        hs_prog_end(&pr);
        return st;
    }
    hs_camera cam;
    st = hs_camera_init(&cam, view, b->w, b->h, err);
    hs_embree *e = NULL;
    if (st == HS_OK) st = hs_embree_open(&e, err);
    for (unsigned i = b->nours; i < b->nrows && st == HS_OK; i++) {
        progress_row(&pr, what, sizeof what, "counting", b, i, i);
        st = count_peer(b, e, i - b->nours, s, h, &cam, err);
    }
    hs_embree_close(e);
#else
    (void)s;
#endif
    hs_prog_end(&pr);
    return st;
}

/* ==== times ============================================================= */

/* One pass of row r: one build, then one trace of what it built; the
 * fastest of the passes is kept. */
static hs_status pass_ours(hs_bench *b, hs_bench_row *r, const hs_hier *h, const hs_view *view,
                           hs_err *err) {
    hs_accel_params p = eager_params(r->builder);
    hs_accel *t = NULL;
    double t0 = hs_now();
    hs_status st = hs_accel_build(r->builder, h, &p, NULL, &t, err);
    double dt = hs_now() - t0;
    if (st == HS_OK) {
        if (!(dt >= r->build_s)) r->build_s = dt;
        hs_trace_stats ts;
        st = hs_view_trace(t, view, b->w, b->h, 1, NULL, NULL, NULL, &ts, err);
        if (st == HS_OK && !(ts.seconds >= r->trace_s)) r->trace_s = ts.seconds;
    }
    if (st != HS_OK) hs_err_prefix(err, r->name);
    hs_accel_free(t);
    return st;
}

#if HS_HAVE_EMBREE
static hs_status pass_peer(hs_bench *b, hs_embree *e, unsigned k, const hs_scene *s,
                           const hs_hier *h, const hs_camera *cam, hs_err *err) {
    hs_bench_row *r = &b->row[b->nours + k];
    hs_embree_accel *a = NULL;
    double dt;
    hs_status st = hs_embree_build(e, k, s, h, &b->sah, &a, &dt, err);
    if (st == HS_OK) {
        if (!(dt >= r->build_s)) r->build_s = dt;
        if (r->traced) {
            double ts;
            uint64_t hits;
            st = hs_embree_trace(a, cam, &ts, &hits, err);
            if (st == HS_OK && !(ts >= r->trace_s)) r->trace_s = ts;
        }
    }
    hs_embree_free(a);
    return st;
}
#endif

/* `repeat` passes over all rows, each row built and traced once per pass
 * with nothing else alive: a change of machine load during the run then
 * falls on every row alike instead of on the rows timed at that moment,
 * and the fastest of a row's passes is kept. */
hs_status hs_bench_time(hs_bench *b, const hs_scene *s, const hs_hier *h, const hs_view *view,
                        FILE *progress, hs_err *err) {
    b->ntris = h->ntris;
    hs_status st = HS_OK;
#if HS_HAVE_EMBREE
    hs_camera cam;
    hs_embree *e = NULL;
    if (b->nrows > b->nours) {
        st = hs_camera_init(&cam, view, b->w, b->h, err);
        if (st == HS_OK) st = hs_embree_open(&e, err);
    }
#else
    (void)s;
#endif
    hs_prog pr;
    char what[96];
    hs_prog_init(&pr, "bench (timing)", (uint64_t)b->repeat * b->nrows, progress == NULL);
    for (unsigned k = 0; k < b->repeat && st == HS_OK; k++)
        for (unsigned i = 0; i < b->nrows && st == HS_OK; i++) {
            progress_row(&pr, what, sizeof what, "timing", b, i, (uint64_t)k * b->nrows + i);
            if (i < b->nours) st = pass_ours(b, &b->row[i], h, view, err);
#if HS_HAVE_EMBREE
            else
                st = pass_peer(b, e, i - b->nours, s, h, &cam, err);
#endif
        }
#if HS_HAVE_EMBREE
    hs_embree_close(e);
#endif
    hs_prog_end(&pr);
    return st;
}

void hs_bench_times_get(const hs_bench *b, unsigned i, double *build_s, double *trace_s) {
    const hs_bench_row *r = &b->row[i];
    *build_s = r->build_s;
    *trace_s = r->traced ? r->trace_s : 0;
}

void hs_bench_times_set(hs_bench *b, const double *build_s, const double *trace_s) {
    for (unsigned i = 0; i < b->nrows; i++) {
        b->row[i].build_s = build_s[i];
        b->row[i].trace_s = b->row[i].traced ? trace_s[i] : NAN;
    }
}

double hs_bench_mrays(const hs_bench *b, unsigned i) {
    const hs_bench_row *r = &b->row[i];
    if (!r->traced || !(r->trace_s > 0)) return NAN;
    return (double)b->w * b->h / r->trace_s / 1e6;
}

/* ==== JSON ============================================================== */

static void key_num(FILE *f, const char *k, double x) {
    fprintf(f, ",\"%s\":", k);
    hs_json_num(f, x);
}

void hs_bench_json(const hs_bench *b, unsigned i, const char *scene, const char *view,
                   const char *timing, FILE *f) {
    const hs_bench_row *r = &b->row[i];
    fputs("{\"bench\":\"accel\",\"scene\":", f);
    hs_json_str(f, scene);
    fputs(",\"view\":", f);
    hs_json_str(f, view);
    fprintf(f, ",\"n\":%u,\"row\":", b->ntris);
    hs_json_str(f, r->name);
    fprintf(f, ",\"structure\":\"%s\",\"peer\":%s,\"timing\":", r->structure,
            r->peer ? "\"embree\"" : "null");
    hs_json_str(f, timing);
    fprintf(f, ",\"repeat\":%u,\"res\":\"%ux%u\"", b->repeat, b->w, b->h);
    key_num(f, "build_s", r->build_s);
    key_num(f, "mtri_per_s", b->ntris / r->build_s / 1e6);
    if (r->counted)
        fprintf(f, ",\"work\":%llu", (unsigned long long)hs_counters_work(&r->ctr));
    else
        fputs(",\"work\":null", f);
    key_num(f, "c_sam", r->c_sam);
    key_num(f, "q", r->q);
    if (r->nodes)
        fprintf(f, ",\"nodes\":%llu,\"refs\":%llu", (unsigned long long)r->nodes,
                (unsigned long long)r->refs);
    else
        fputs(",\"nodes\":null,\"refs\":null", f);
    key_num(f, "cost_per_ray", r->cost_ray);
    key_num(f, "mrays_per_s_1thread", hs_bench_mrays(b, i));
    if (r->traced)
        fprintf(f, ",\"hits\":%llu", (unsigned long long)r->hits);
    else
        fputs(",\"hits\":null", f);
    if (!r->peer && b->nrows > b->nours) {
        fputs(",\"vs\":{", f);
        for (unsigned k = b->nours; k < b->nrows; k++) {
            const hs_bench_row *p = &b->row[k];
            fprintf(f, "%s\"%s\":{\"speedup\":", k > b->nours ? "," : "", p->name);
            hs_json_num(f, p->build_s / r->build_s);
            fputs(",\"rays_ratio\":", f);
            hs_json_num(f, hs_bench_mrays(b, i) / hs_bench_mrays(b, k));
            fputs(",\"c_sam_ratio\":", f);
            hs_json_num(f, r->c_sam / p->c_sam);
            fputc('}', f);
        }
        fputc('}', f);
    }
    fputs("}\n", f);
}
