/* proofs_check/claim_lazy.c: Observation 3 measured and judged
 * (claim_lazy.h). */
#include "claim_lazy.h"

#include <math.h>
#include <string.h>

#include "builders/view_trace.h"
#include "scenes/gen.h"
#include "scenes/progress.h"

#define LAZY_V_SPREAD 0.10 /* (a): v may vary this much and still count as fixed */
#define LAZY_V_RANGE 2.0   /* (b): v must grow by this factor */

void hs_claim_lazy_opts_default(hs_claim_lazy_opts *o) {
    memset(o, 0, sizeof *o);
    o->family = "courtyard";
    o->seed = 1;
    o->builder = hs_accel_builder_find(NULL, "hier-scan");
    if (o->builder) hs_accel_params_default(o->builder, &o->accel);
    o->accel.lazy = 1;
    o->n = 100000;
    o->max_n = 1600000;
    o->points = 6;
    o->view = "near";
    o->w = 256;
    o->h = 192;
    hs_fit_opts_default(&o->fit);
}

void hs_claim_lazy_free(hs_claim_lazy *x) {
    if (!x) return;
    hs_free(x->pt);
    memset(x, 0, sizeof *x);
}

#define TRY(e)                              \
    do {                                    \
        if ((st = (e)) != HS_OK) return st; \
    } while (0)

static hs_status add_figures(const hs_claim_lazy *x, hs_check_result *r, hs_err *err) {
    hs_status st = HS_OK;
    char k[40];
    TRY(hs_check_add_bool(r, "from_hierarchy", x->from_hierarchy, err));
    TRY(hs_check_add_str(r, "expected", x->from_hierarchy ? "v + log n" : "grows with n", err));
    TRY(hs_check_add_int(r, "points_n", (int64_t)x->m_n, NULL, err));
    TRY(hs_check_add_int(r, "points_v", (int64_t)x->m_v, NULL, err));
    for (unsigned i = 0; i < x->m_n + x->m_v; i++) {
        const hs_claim_lazy_point *p = &x->pt[i];
        const char *sw = p->sweep ? "v" : "n";
        unsigned j = p->sweep ? i - x->m_n : i;
        snprintf(k, sizeof k, "%s_sweep_n_%u", sw, j);
        TRY(hs_check_add_int(r, k, (int64_t)p->n, "triangles", err));
        snprintf(k, sizeof k, "%s_sweep_v_%u", sw, j);
        TRY(hs_check_add_int(r, k, (int64_t)p->v, "primitives", err));
        snprintf(k, sizeof k, "%s_sweep_work_%u", sw, j);
        TRY(hs_check_add_int(r, k, (int64_t)p->work, "work units", err));
        snprintf(k, sizeof k, "%s_sweep_hier_depth_%u", sw, j);
        TRY(hs_check_add_int(r, k, (int64_t)p->hier_depth_max, "levels", err));
        snprintf(k, sizeof k, "%s_sweep_kd_first_depth_%u", sw, j);
        TRY(hs_check_add_int(r, k, (int64_t)p->kd_first_depth, "levels", err));
    }
    TRY(hs_check_add_num(r, "v_spread_n_sweep", x->v_spread, NULL, err));
    TRY(hs_check_add_num(r, "v_range_v_sweep", x->v_range, NULL, err));
    TRY(hs_claim_add_choice(r, "fit_n", &x->fit_n, err));
    TRY(hs_check_add_num(r, "separation_n", x->sep_n, "AICc", err));
    TRY(hs_check_add_str(r, "rule_n", hs_claim_split_name(x->split_n), err));
    TRY(hs_claim_add_choice(r, "fit_v", &x->fit_v, err));
    TRY(hs_check_add_num(r, "separation_v", x->sep_v, "AICc", err));
    TRY(hs_check_add_str(r, "rule_v", hs_claim_split_name(x->split_v), err));
    const hs_fit_lazy *fl = &x->fit_lazy;
    TRY(hs_check_add_str(r, "fit_lazy_class",
                         fl->best < HS_FIT_LAZY_NCLASSES ? hs_fit_lazy_name(fl->best) : "none",
                         err));
    TRY(hs_check_add_bool(r, "fit_lazy_decided", fl->decided, err));
    TRY(hs_check_add_num(r, "fit_lazy_margin", fl->margin, "AICc", err));
    TRY(hs_check_add_str(
        r, "fit_lazy_runner_up",
        fl->runner_up < HS_FIT_LAZY_NCLASSES ? hs_fit_lazy_name(fl->runner_up) : "none", err));
    TRY(hs_check_add_num(r, "fit_lazy_margin_vlogn", fl->margin_vlogn, "AICc", err));
    TRY(hs_check_add_num(r, "fit_lazy_nterm_bound", fl->nterm_bound, NULL, err));
    const hs_fit_lazy_model *lm = &fl->model[HS_FIT_LAZY_V_LOGN];
    TRY(hs_check_add_num(r, "log_n_coef", lm->ok ? lm->coef[2] : NAN, "work units per log2 n",
                         err));
    TRY(hs_check_add_num(r, "log_n_coef_se", lm->ok ? lm->se[2] : NAN, "work units per log2 n",
                         err));
    TRY(hs_check_add_num(r, "v_coef", lm->ok ? lm->coef[1] : NAN, "work units per primitive", err));
    TRY(hs_check_add_str(r, "rule_lazy", hs_claim_split_name(x->split_lazy), err));
    return st;
}

/* A class of the fit against v, named in v. */
static const char *v_class_name(hs_fit_class c) {
    static const char *const names[HS_FIT_NCLASSES] = {"1",       "log v",     "v",
                                                       "v log v", "v log^2 v", "v^2"};
    return c < HS_FIT_NCLASSES ? names[c] : "none";
}

/* The part that failed, or was undecided, for the reason. */
static const char *part_name(int k) {
    return k == 0   ? "(a) flat in n at fixed v"
           : k == 1 ? "(b) linear in v"
                    : "(c) pooled v + log n";
}

hs_status hs_claim_lazy_judge(const hs_claim_lazy_point *pt, unsigned m_n, unsigned m_v,
                              int from_hierarchy, const hs_fit_opts *fit, hs_claim_lazy *x,
                              hs_check_result *r, hs_err *err) {
    memset(x, 0, sizeof *x);
    hs_status st = hs_check_init(r, "lazy", HS_CLAIM_LAZY_TITLE, HS_CLAIM_LAZY_SECTION, err);
    if (st != HS_OK) return st;
    if (m_n < 3 || m_v < 3)
        return hs_fail(err, HS_ERR_INPUT,
                       "the lazy check needs 3 points per sweep at least (%u, %u)", m_n, m_v);
    unsigned m = m_n + m_v;
    x->pt = hs_trycalloc(m, sizeof *x->pt);
    double *n = hs_trycalloc(m, sizeof(double)), *v = hs_trycalloc(m, sizeof(double)),
           *w = hs_trycalloc(m, sizeof(double));
    if (!x->pt || !n || !v || !w) {
        hs_free(n);
        hs_free(v);
        hs_free(w);
        hs_claim_lazy_free(x);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    }
    memcpy(x->pt, pt, m * sizeof *pt);
    x->m_n = m_n;
    x->m_v = m_v;
    x->from_hierarchy = from_hierarchy;
    double vmin = INFINITY, vmax = 0, bmin = INFINITY, bmax = 0;
    for (unsigned i = 0; i < m; i++) {
        n[i] = pt[i].n;
        v[i] = pt[i].v;
        w[i] = pt[i].work;
        if (i < m_n) {
            vmin = fmin(vmin, v[i]);
            vmax = fmax(vmax, v[i]);
        } else {
            bmin = fmin(bmin, v[i]);
            bmax = fmax(bmax, v[i]);
        }
    }
    x->v_spread = vmin > 0 ? vmax / vmin - 1 : INFINITY;
    x->v_range = bmin > 0 ? bmax / bmin : 0;
    st = hs_fit_choose(n, w, m_n, fit, &x->fit_n, err);
    if (st == HS_OK) {
        if (bmin > 0)
            st = hs_fit_choose(v + m_n, w + m_n, m_v, fit, &x->fit_v, err);
        else
            st = hs_fail(err, HS_ERR_INPUT, "a v sweep point has v = 0 (nothing visible)");
    }
    if (st == HS_OK) st = hs_fit_lazy_choose(v, n, w, m, fit, &x->fit_lazy, err);
    hs_free(n);
    hs_free(v);
    hs_free(w);
    if (st != HS_OK) {
        hs_claim_lazy_free(x);
        return st;
    }
    x->split_n = hs_claim_split_choice(&x->fit_n, HS_FIT_LOG, &x->sep_n);
    x->split_v = hs_claim_split_choice(&x->fit_v, HS_FIT_N, &x->sep_v);
    x->split_lazy = hs_claim_split_lazy(&x->fit_lazy, &x->sep_lazy);
    TRY(add_figures(x, r, err));
    TRY(hs_check_set_bound(r, NAN, err,
                           "(a) work against n in {1, log n}; (b) work against v in {1, log v, v}; "
                           "(c) work = a + b v + c h(n) with h in {none, log n} (AICc margin %g)",
                           x->fit_n.opts.margin));
    const char *expect = from_hierarchy ? "expected to hold: the builder reads the hierarchy"
                                        : "expected to fail: the builder reads no hierarchy";
    if (x->v_spread > LAZY_V_SPREAD)
        return hs_check_set_verdict(r, HS_VERDICT_ASSUMPTIONS_NOT_MET, err,
                                    "v was not fixed in the n sweep (spread %.0f%% > %.0f%%); "
                                    "claim not tested",
                                    100 * x->v_spread, 100 * LAZY_V_SPREAD);
    if (x->v_range < LAZY_V_RANGE)
        return hs_check_set_verdict(r, HS_VERDICT_ASSUMPTIONS_NOT_MET, err,
                                    "the v sweep moved v by a factor %.2f only (%.0f needed); "
                                    "claim not tested",
                                    x->v_range, LAZY_V_RANGE);
    hs_claim_split sp[3] = {x->split_n, x->split_v, x->split_lazy};
    for (int k = 0; k < 3; k++)
        if (sp[k] == HS_CLAIM_ABOVE) {
            const char *cls = k == 0   ? hs_fit_class_name(x->fit_n.best)
                              : k == 1 ? v_class_name(x->fit_v.best)
                                       : hs_fit_lazy_name(x->fit_lazy.best);
            return hs_check_set_verdict(r, HS_VERDICT_FAILS, err,
                                        "%s fails: work grows as %s (separation a %.1f, b %.1f, "
                                        "c %.1f AICc); %s",
                                        part_name(k), cls, x->sep_n, x->sep_v, x->sep_lazy, expect);
        }
    /* (b) may stay undecided: a camera sweep moves v by a few times only,
     * too little to tell v from v log v; it fails only when shown above
     * O(v). (a) and (c) decide the verdict and must be shown within. */
    for (int k = 0; k < 3; k++)
        if (sp[k] == HS_CLAIM_UNDECIDED && k != 1)
            return hs_check_set_verdict(r, HS_VERDICT_FAILS, err,
                                        "not shown: %s cannot decide (separation a %.1f, b %.1f, "
                                        "c %.1f AICc; margin %g needed); widen the range (--n, "
                                        "--max) or add --points; %s",
                                        part_name(k), x->sep_n, x->sep_v, x->sep_lazy,
                                        x->fit_n.opts.margin, expect);
    return hs_check_set_verdict(
        r, HS_VERDICT_HOLDS, err,
        "(a) work against n is %s at fixed v, (b) %s in v%s, (c) pooled "
        "fit %s (separations %.1f, %.1f, %.1f AICc); %s",
        hs_fit_class_name(x->fit_n.best), v_class_name(x->fit_v.best),
        x->split_v == HS_CLAIM_WITHIN ? "" : " (undecided: consistent, not shown)",
        hs_fit_lazy_name(x->fit_lazy.best), x->sep_n, x->sep_v, x->sep_lazy, expect);
}

/* Lerp of two views (t in [0,1]), as analysis/sweep.c moves the camera. */
static hs_view lerp_view(const hs_view *a, const hs_view *b, double t) {
    hs_view r = *a;
    for (int k = 0; k < 3; k++) {
        r.eye[k] = a->eye[k] + t * (b->eye[k] - a->eye[k]);
        r.target[k] = a->target[k] + t * (b->target[k] - a->target[k]);
        r.up[k] = a->up[k] + t * (b->up[k] - a->up[k]);
    }
    r.fov_y = a->fov_y + t * (b->fov_y - a->fov_y);
    return r;
}

/* Depth figures of the built part, walked through hs_accel. */
static hs_status walk_depths(const hs_accel *a, const hs_hier *h, hs_claim_lazy_point *p,
                             hs_err *err) {
    uint16_t *pd = hs_trycalloc(h->ntris ? h->ntris : 1, sizeof *pd);
    size_t cap = 256, top = 0;
    hs_accel_node *stack = hs_trymalloc(cap * sizeof *stack);
    if (!pd || !stack) {
        hs_free(pd);
        hs_free(stack);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (depth walk)");
    }
    for (uint32_t k = 0; k < h->nnodes; k++) {
        const hs_hnode *hn = &h->nodes[k];
        uint16_t d = hn->depth < 65535 ? (uint16_t)(hn->depth + 1) : 65535;
        for (uint32_t j = 0; j < hn->ndirect; j++) pd[hn->prim_first + j] = d;
    }
    p->kd_first_depth = UINT32_MAX;
    p->hier_depth_min = UINT32_MAX;
    p->hier_depth_max = 0;
    p->hier_depth = h->depth_max;
    hs_status st = HS_OK;
    stack[top++] = hs_accel_root(a);
    while (top && st == HS_OK) {
        hs_accel_node nd = stack[--top];
        hs_accel_node_info info;
        st = hs_accel_node_get(a, &nd, &info, err);
        if (st != HS_OK) break;
        if (info.kind == HS_ACCEL_LEAF && info.nprims) {
            if (nd.depth < p->kd_first_depth) p->kd_first_depth = nd.depth;
            for (uint32_t j = 0; j < info.nprims; j++) {
                uint32_t d = pd[info.prims[j]];
                if (d < p->hier_depth_min) p->hier_depth_min = d;
                if (d > p->hier_depth_max) p->hier_depth_max = d;
            }
        } else if (info.kind == HS_ACCEL_INNER) {
            if (top + info.nchildren > cap) {
                size_t nc = 2 * cap + info.nchildren;
                hs_accel_node *ns = hs_tryrealloc(stack, nc * sizeof *stack);
                if (!ns) {
                    st = hs_fail(err, HS_ERR_NOMEM, "out of memory (depth walk)");
                    break;
                }
                stack = ns;
                cap = nc;
            }
            for (uint32_t c = 0; c < info.nchildren; c++) stack[top++] = info.child[c];
        }
    }
    if (p->kd_first_depth == UINT32_MAX) p->kd_first_depth = 0;
    if (p->hier_depth_min == UINT32_MAX) p->hier_depth_min = 0;
    hs_free(pd);
    hs_free(stack);
    return st;
}

/* One point: lazy build, one trace, counted work (set-up + first trace's
 * build fields, as hs_run_config counts it), v and depths. */
static hs_status run_point(const hs_claim_lazy_opts *o, const hs_hier *h, const hs_view *view,
                           hs_claim_lazy_point *p, hs_err *err) {
    hs_accel_params prm = o->accel;
    prm.lazy = 1;
    hs_counters build, tr;
    memset(&build, 0, sizeof build);
    memset(&tr, 0, sizeof tr);
    hs_accel *a = NULL;
    double t0 = hs_now();
    hs_status st = hs_accel_build(o->builder, h, &prm, &build, &a, err);
    if (st != HS_OK) return st;
    hs_trace_stats ts;
    st = hs_view_trace(a, view, o->w, o->h, 1, NULL, NULL, &tr, &ts, err);
    p->seconds = hs_now() - t0;
    if (st == HS_OK) {
        tr.rays = tr.nodes_visited = tr.tris_tested = tr.hits = 0; /* not work */
        hs_counters_add(&build, &tr);
        hs_accel_stats as;
        hs_accel_stats_get(a, &as);
        p->n = (double)h->ntris;
        p->work = (double)hs_counters_work(&build);
        p->v = (double)hs_accel_distinct_refs(a);
        p->nodes = as.nodes;
        p->kd_depth_max = (uint32_t)as.depth_max;
        st = walk_depths(a, h, p, err);
    }
    hs_accel_free(a);
    return st;
}

static hs_status find_view(const hs_scene *s, const char *family, const char *name, hs_view *out,
                           hs_err *err) {
    const hs_view *v = hs_scene_find_view(s, name);
    if (!v) return hs_fail(err, HS_ERR_INPUT, "%s: no view named '%s'", family, name);
    *out = *v;
    return HS_OK;
}

hs_status hs_claim_lazy_run(const hs_claim_lazy_opts *o, hs_claim_lazy *x, hs_check_result *r,
                            hs_err *err) {
    memset(x, 0, sizeof *x);
    memset(r, 0, sizeof *r);
    if (!o->builder) return hs_fail(err, HS_ERR_INPUT, "no builder given");
    if (!(o->builder->options & HS_AOPT_LAZY))
        return hs_fail(err, HS_ERR_INPUT, "builder '%s' cannot build lazily", o->builder->name);
    if (o->points < 3)
        return hs_fail(err, HS_ERR_INPUT, "--points must be at least 3, not %u", o->points);
    if (!o->family || !hs_gen_family_help(o->family))
        return hs_fail(err, HS_ERR_INPUT, "unknown family '%s'", o->family ? o->family : "");
    if (!o->n || o->max_n <= o->n)
        return hs_fail(err, HS_ERR_INPUT, "--max (%llu) must exceed --n (%llu)", o->max_n, o->n);
    if (!o->w || !o->h) return hs_fail(err, HS_ERR_INPUT, "empty image");
    unsigned m = o->points;
    hs_claim_lazy_point *pt = hs_trycalloc(2 * (size_t)m, sizeof *pt);
    if (!pt) return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    double t0 = hs_now();
    hs_status st = HS_OK;
    hs_scene *s = NULL;
    hs_hier *h = NULL;
    hs_prog pr;
    hs_prog_init(&pr, "check lazy (n sweep, then v sweep)", 2 * (uint64_t)m, !o->progress);
    /* (a): n sweep by occluded triangles, fixed view. */
    for (unsigned i = 0; i < m && st == HS_OK; i++) {
        double f = (double)i / (double)(m - 1);
        unsigned long long tot = (unsigned long long)llround(
            (double)o->n * pow((double)o->max_n / (double)o->n, f));
        unsigned long long occ = tot > o->n ? tot - o->n : 0;
        if (occ && occ < HS_GEN_OCCLUDED_MIN) occ = HS_GEN_OCCLUDED_MIN;
        st = hs_claim_scene(o->family, o->n, o->seed, occ, &s, &h, err);
        hs_view view;
        if (st == HS_OK) st = find_view(s, o->family, o->view, &view, err);
        if (st == HS_OK) st = run_point(o, h, &view, &pt[i], err);
        pt[i].sweep = 0;
        hs_hier_free(h);
        hs_scene_free(s);
        h = NULL;
        s = NULL;
        hs_prog_set(&pr, i + 1);
    }
    /* (b): v sweep, near to far, one scene. */
    if (st == HS_OK) st = hs_claim_scene(o->family, o->n, o->seed, 0, &s, &h, err);
    hs_view v0, v1;
    memset(&v0, 0, sizeof v0);
    memset(&v1, 0, sizeof v1);
    if (st == HS_OK) st = find_view(s, o->family, "near", &v0, err);
    if (st == HS_OK) st = find_view(s, o->family, "far", &v1, err);
    for (unsigned i = 0; i < m && st == HS_OK; i++) {
        hs_view cam = lerp_view(&v0, &v1, (double)i / (double)(m - 1));
        st = run_point(o, h, &cam, &pt[m + i], err);
        pt[m + i].sweep = 1;
        hs_prog_set(&pr, (uint64_t)m + i + 1);
    }
    hs_prog_end(&pr);
    hs_hier_free(h);
    hs_scene_free(s);
    for (unsigned i = 0; i < 2 * m && st == HS_OK; i++)
        if (!(pt[i].work > 0)) st = hs_fail(err, HS_ERR_INPUT, "no counted work (a lean build?)");
    if (st == HS_OK)
        st = hs_claim_lazy_judge(pt, m, m, hs_claim_from_hierarchy(o->builder), &o->fit, x, r, err);
    hs_free(pt);
    if (st == HS_OK) {
        char in[512];
        snprintf(in, sizeof in,
                 "%s seed %llu, %s (lazy), %ux%u rays; (a) n %llu..%llu by occluded triangles, "
                 "view %s; (b) n %llu, view near..far in %u steps",
                 o->family, o->seed ? o->seed : 1, o->builder->name, o->w, o->h, o->n, o->max_n,
                 o->view, o->n, m);
        st = hs_check_set_input(r, in, err);
        if (st == HS_OK) st = hs_check_add_str(r, "builder", o->builder->name, err);
        r->seconds = hs_now() - t0;
    }
    if (st != HS_OK) hs_claim_lazy_free(x);
    return st;
}

void hs_claim_lazy_print(const hs_claim_lazy *x, FILE *f) {
    for (int sw = 0; sw < 2; sw++) {
        fprintf(f, "%s\n",
                sw ? "(b) v sweep at fixed n (camera near -> far):"
                   : "(a) n sweep at fixed v (occluded triangles added):");
        fprintf(f, "%10s %8s %12s %9s %7s %9s %9s %9s\n", "n", "v", "work", "work/v", "log2n",
                "kd_first", "hier_vis", "hier_max");
        unsigned lo = sw ? x->m_n : 0, hi = sw ? x->m_n + x->m_v : x->m_n;
        for (unsigned i = lo; i < hi; i++) {
            const hs_claim_lazy_point *p = &x->pt[i];
            fprintf(f, "%10.0f %8.0f %12.0f %9.2f %7.2f %9u %4u..%-4u %9u\n", p->n, p->v, p->work,
                    p->v > 0 ? p->work / p->v : 0, log2(p->n), p->kd_first_depth, p->hier_depth_min,
                    p->hier_depth_max, p->hier_depth);
        }
    }
    fprintf(f, "(a) fit of work against n (v fixed; spread %.1f%%):\n", 100 * x->v_spread);
    hs_fit_choice_print(&x->fit_n, f, 2);
    fprintf(f, "    bound O(log n): %s (separation %.1f AICc)\n", hs_claim_split_name(x->split_n),
            x->sep_n);
    fprintf(f, "(b) fit of work against v (v range x%.2f):\n", x->v_range);
    hs_fit_choice_print(&x->fit_v, f, 2);
    fprintf(f, "    bound O(v): %s (separation %.1f AICc)\n", hs_claim_split_name(x->split_v),
            x->sep_v);
    fprintf(f, "(c) pooled fit work = a + b v + c h(n):\n");
    hs_fit_lazy_print(&x->fit_lazy, f, 2);
    fprintf(f, "    bound O(v + log n): %s (separation %.1f AICc)\n",
            hs_claim_split_name(x->split_lazy), x->sep_lazy);
}
