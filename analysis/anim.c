/* analysis/anim.c: scratch, refit and temporal builds over an animation's
 * frames (anim.h). */
#include "anim.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "json_out.h"
#include "metrics.h"
#include "plot.h"
#include "scenes/gen.h"
#include "scenes/hier.h"
#include "scenes/progress.h"

const char *const hs_anim_mode_names[HS_ANIM_MODES] = {"scratch", "refit", "temporal"};

/* One frame's scene and hierarchy. */
typedef struct frame {
    hs_scene *s;
    hs_hier *h;
} frame;

static void frame_free(frame *f) {
    hs_hier_free(f->h);
    hs_scene_free(f->s);
    f->h = NULL;
    f->s = NULL;
}

static hs_status frame_make(const hs_anim_params *p, uint32_t t, frame *f, hs_err *err) {
    memset(f, 0, sizeof *f);
    hs_gen_params gp = {p->family ? p->family : "anim", p->n, p->seed ? p->seed : 1, 0, 0};
    hs_status st = hs_gen_frame(&gp, t, &f->s, err);
    if (st == HS_OK) st = hs_hier_from_scene(f->s, NULL, &f->h, err);
    if (st != HS_OK) frame_free(f);
    return st;
}

/* Builds, measures and fills a row; *out is the new structure. */
static hs_status measure(const hs_anim_params *p, int mode, const hs_accel_builder *b,
                         const hs_accel *prev, const frame *f, uint32_t t, hs_accel **out,
                         hs_anim_row *row, hs_err *err) {
    hs_accel_params ap = p->p[mode];
    ap.prev = prev;
    hs_counters c;
    memset(&c, 0, sizeof c);
    double t0 = hs_now();
    hs_status st = hs_accel_build(b, f->h, &ap, &c, out, err);
    if (st != HS_OK) return st;
    memset(row, 0, sizeof *row);
    row->frame = t;
    row->mode = mode;
    row->builder = b->name;
    row->build_s = hs_now() - t0;
    row->work = hs_counters_work(&c);
    hs_kd_cost cost;
    const hs_sah sah = hs_sah_default();
    if ((st = hs_metrics_cost(*out, &sah, &cost, err)) != HS_OK) return st;
    row->c_sam = cost.c_sam;
    row->q = cost.q;
    hs_accel_stats as;
    hs_accel_stats_get(*out, &as);
    row->nodes = as.nodes;
    const hs_view *v = hs_scene_find_view(f->s, p->view ? p->view : "near");
    if (!v) return hs_fail(err, HS_ERR_INPUT, "anim: the scene has no view '%s'", p->view);
    hs_ray_metrics rm;
    if ((st = hs_metrics_rays(*out, v, p->w ? p->w : 256, p->h ? p->h : 192, 1, &rm, NULL, err)) !=
        HS_OK)
        return st;
    row->cost_per_ray = rm.cost_per_ray;
    row->rays = rm.rays;
    row->hits = rm.hits;
    return HS_OK;
}

hs_status hs_anim_run(const hs_anim_params *p, hs_anim *out, hs_err *err) {
    memset(out, 0, sizeof *out);
    if (!p->frames) return hs_fail(err, HS_ERR_INPUT, "anim: frames must be at least 1");
    int any = 0;
    for (int m = 0; m < HS_ANIM_MODES; m++) any |= p->b[m] != NULL;
    if (!any) return hs_fail(err, HS_ERR_INPUT, "anim: no mode to run");
    for (int m = HS_ANIM_REFIT; m < HS_ANIM_MODES; m++)
        if (p->b[m] && !(p->b[m]->options & HS_AOPT_PREV))
            return hs_fail(err, HS_ERR_INPUT,
                           "anim: %s does not build from the previous frame (it would be a "
                           "scratch build)",
                           p->b[m]->name);
    /* The chains' first frame is a scratch build by the scratch builder,
     * or, without one, by the mode's own builder from no previous frame. */
    out->rows = calloc((size_t)p->frames * HS_ANIM_MODES, sizeof *out->rows);
    if (!out->rows) return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    out->frames = p->frames;
    frame cur, prevf;
    memset(&prevf, 0, sizeof prevf);
    hs_accel *prev[HS_ANIM_MODES] = {NULL, NULL, NULL};
    hs_status st = HS_OK;
    hs_prog pr;
    hs_prog_init(&pr, "anim (frames)", p->frames, !p->progress);
    for (uint32_t t = 0; t < p->frames && st == HS_OK; t++) {
        if ((st = frame_make(p, t, &cur, err)) != HS_OK) break;
        if (t == 0) out->ntris = cur.h->ntris;
        if (cur.h->ntris != out->ntris) {
            st = hs_fail(err, HS_ERR_INPUT,
                         "anim: frame %u has %u triangles, frame 0 %u: not one animation", t,
                         cur.h->ntris, out->ntris);
            frame_free(&cur);
            break;
        }
        hs_accel *made[HS_ANIM_MODES] = {NULL, NULL, NULL};
        for (int m = 0; m < HS_ANIM_MODES && st == HS_OK; m++) {
            if (!p->b[m]) continue;
            const hs_accel_builder *b = p->b[m];
            int mode_used = m;
            if (t == 0 && m != HS_ANIM_SCRATCH && p->b[HS_ANIM_SCRATCH]) {
                b = p->b[HS_ANIM_SCRATCH];
                mode_used = HS_ANIM_SCRATCH;
            }
            hs_anim_row *row = &out->rows[out->nrows];
            hs_anim_params pp = *p;
            if (mode_used != m) pp.p[m] = p->p[HS_ANIM_SCRATCH];
            st = measure(&pp, m, b, t ? prev[m] : NULL, &cur, t, &made[m], row, err);
            if (st == HS_OK) out->nrows++;
        }
        for (int m = 0; m < HS_ANIM_MODES; m++) {
            hs_accel_free(prev[m]);
            prev[m] = made[m];
        }
        frame_free(&prevf);
        prevf = cur;
        hs_prog_set(&pr, t + 1);
    }
    hs_prog_end(&pr);
    for (int m = 0; m < HS_ANIM_MODES; m++) hs_accel_free(prev[m]);
    frame_free(&prevf);
    if (st != HS_OK) hs_anim_free(out);
    return st;
}

void hs_anim_free(hs_anim *a) {
    free(a->rows);
    memset(a, 0, sizeof *a);
}

static const hs_anim_row *find(const hs_anim *a, uint32_t t, int mode) {
    for (size_t i = 0; i < a->nrows; i++)
        if (a->rows[i].frame == t && a->rows[i].mode == mode) return &a->rows[i];
    return NULL;
}

void hs_anim_summarise(const hs_anim *a, int mode, hs_anim_summary *s) {
    memset(s, 0, sizeof *s);
    double sw = 0, sc = 0, sr = 0;
    s->work_ratio_min = INFINITY;
    s->csam_ratio_max = s->cost_ratio_max = -INFINITY;
    for (uint32_t t = 1; t < a->frames; t++) {
        const hs_anim_row *x = find(a, t, HS_ANIM_SCRATCH), *y = find(a, t, mode);
        if (!x || !y) continue;
        double w = y->work ? (double)x->work / (double)y->work : INFINITY;
        double c = y->c_sam / x->c_sam, r = y->cost_per_ray / x->cost_per_ray;
        sw += w;
        sc += c;
        sr += r;
        if (w < s->work_ratio_min) s->work_ratio_min = w;
        if (c > s->csam_ratio_max) s->csam_ratio_max = c;
        if (r > s->cost_ratio_max) s->cost_ratio_max = r;
        s->frames++;
    }
    if (!s->frames) {
        s->work_ratio_mean = s->work_ratio_min = s->csam_ratio_mean = s->csam_ratio_max =
            s->cost_ratio_mean = s->cost_ratio_max = NAN;
        return;
    }
    s->work_ratio_mean = sw / s->frames;
    s->csam_ratio_mean = sc / s->frames;
    s->cost_ratio_mean = sr / s->frames;
}

void hs_anim_json(const hs_anim *a, const hs_anim_params *p, FILE *f) {
    for (size_t i = 0; i < a->nrows; i++) {
        const hs_anim_row *r = &a->rows[i];
        fprintf(f, "{\"family\":");
        hs_json_str(f, p->family ? p->family : "anim");
        fprintf(f, ",\"n\":%u,\"frame\":%u,\"mode\":\"%s\",\"builder\":", a->ntris, r->frame,
                hs_anim_mode_names[r->mode]);
        hs_json_str(f, r->builder);
        fprintf(f, ",\"build_s\":");
        hs_json_num(f, r->build_s);
        fprintf(f, ",\"work\":%llu,\"nodes\":%llu,\"c_sam\":", (unsigned long long)r->work,
                (unsigned long long)r->nodes);
        hs_json_num(f, r->c_sam);
        fprintf(f, ",\"q\":");
        hs_json_num(f, r->q);
        fprintf(f, ",\"cost_per_ray\":");
        hs_json_num(f, r->cost_per_ray);
        fprintf(f, ",\"rays\":%llu,\"hits\":%llu}\n", (unsigned long long)r->rays,
                (unsigned long long)r->hits);
    }
}

hs_status hs_anim_plot(const hs_anim *a, const char *path, hs_err *err) {
    double *x = calloc(3 * (size_t)a->frames * HS_ANIM_MODES + 1, sizeof *x);
    if (!x) return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    double *yw = x + (size_t)a->frames * HS_ANIM_MODES,
           *yc = yw + (size_t)a->frames * HS_ANIM_MODES;
    hs_plot_series sw[HS_ANIM_MODES], sc[HS_ANIM_MODES];
    size_t ns = 0;
    for (int m = 0; m < HS_ANIM_MODES; m++) {
        size_t base = (size_t)m * a->frames, k = 0;
        for (uint32_t t = 0; t < a->frames; t++) {
            const hs_anim_row *r = find(a, t, m);
            if (!r) continue;
            x[base + k] = t;
            yw[base + k] = r->work ? (double)r->work : 1;
            yc[base + k] = r->c_sam;
            k++;
        }
        if (!k) continue;
        memset(&sw[ns], 0, sizeof sw[ns]);
        sw[ns].title = hs_anim_mode_names[m];
        sw[ns].x = x + base;
        sw[ns].y = yw + base;
        sw[ns].m = k;
        sc[ns] = sw[ns];
        sc[ns].y = yc + base;
        ns++;
    }
    hs_plot pw = {"build work per frame", "frame", "counted work", NULL, 0, 1, sw, ns};
    hs_status st = hs_plot_write(&pw, path, err);
    if (st == HS_OK) {
        char p2[4096];
        const char *dot = strrchr(path, '.');
        size_t stem = dot ? (size_t)(dot - path) : strlen(path);
        if (stem + 16 >= sizeof p2) {
            st = hs_fail(err, HS_ERR_INPUT, "anim: plot path too long");
        } else {
            snprintf(p2, sizeof p2, "%.*s-csam%s", (int)stem, path, dot ? dot : ".svg");
            hs_plot pc = {"C_SAM per frame", "frame", "C_SAM", NULL, 0, 0, sc, ns};
            st = hs_plot_write(&pc, p2, err);
        }
    }
    free(x);
    return st;
}
