/* proofs_check/claim_linear.c: Observation 2 measured and judged
 * (claim_linear.h). */
#include "claim_linear.h"

#include <math.h>
#include <string.h>

#include "scenes/gen.h"
#include "scenes/progress.h"

void hs_claim_linear_opts_default(hs_claim_linear_opts *o) {
    memset(o, 0, sizeof *o);
    o->family = "courtyard";
    o->seed = 1;
    o->builder = hs_accel_builder_find(NULL, "hier-scan");
    if (o->builder) hs_accel_params_default(o->builder, &o->accel);
    o->base = 20000;
    o->max_n = 320000;
    o->points = 5;
    hs_fit_opts_default(&o->fit);
}

void hs_claim_linear_free(hs_claim_linear *x) {
    if (!x) return;
    hs_free(x->n);
    hs_free(x->work);
    hs_free(x->seconds);
    hs_free(x->ratio);
    memset(x, 0, sizeof *x);
}

static hs_status alloc_series(hs_claim_linear *x, size_t m, hs_err *err) {
    x->m = (unsigned)m;
    x->n = hs_trycalloc(m ? m : 1, sizeof(double));
    x->work = hs_trycalloc(m ? m : 1, sizeof(double));
    x->seconds = hs_trycalloc(m ? m : 1, sizeof(double));
    x->ratio = hs_trycalloc(m ? m : 1, sizeof(double));
    if (!x->n || !x->work || !x->seconds || !x->ratio)
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (%zu points)", m);
    return HS_OK;
}

/* The figures into r. */
static hs_status add_figures(const hs_claim_linear *x, hs_check_result *r, hs_err *err) {
    hs_status st = HS_OK;
    char k[32];
#define TRY(e)                              \
    do {                                    \
        if ((st = (e)) != HS_OK) return st; \
    } while (0)
    TRY(hs_check_add_bool(r, "from_hierarchy", x->from_hierarchy, err));
    TRY(hs_check_add_str(r, "expected", x->from_hierarchy ? "n" : "n log n", err));
    TRY(hs_check_add_int(r, "points", (int64_t)x->m, NULL, err));
    for (unsigned i = 0; i < x->m; i++) {
        snprintf(k, sizeof k, "n_%u", i);
        TRY(hs_check_add_int(r, k, (int64_t)x->n[i], "triangles", err));
        snprintf(k, sizeof k, "work_%u", i);
        TRY(hs_check_add_int(r, k, (int64_t)x->work[i], "work units", err));
    }
    TRY(hs_claim_add_choice(r, "fit", &x->choice, err));
    TRY(hs_check_add_num(r, "separation", x->sep, "AICc", err));
    TRY(hs_check_add_str(r, "bound_rule", hs_claim_split_name(x->split), err));
    TRY(hs_check_add_num(r, "exponent", x->expo_ok ? x->expo.k : NAN, NULL, err));
    TRY(hs_check_add_num(r, "exponent_lo", x->expo_ok ? x->expo.lo : NAN, NULL, err));
    TRY(hs_check_add_num(r, "exponent_hi", x->expo_ok ? x->expo.hi : NAN, NULL, err));
    TRY(hs_check_add_num(r, "per_n_log_rel", x->per_n_ok ? x->per_n.rel : NAN, "per doubling",
                         err));
    TRY(hs_check_add_num(r, "per_n_log_rel_lo", x->per_n_ok ? x->per_n.rel_lo : NAN, "per doubling",
                         err));
    TRY(hs_check_add_num(r, "per_n_log_rel_hi", x->per_n_ok ? x->per_n.rel_hi : NAN, "per doubling",
                         err));
    TRY(hs_check_add_int(r, "per_n_log_trend", x->per_n_ok ? x->per_n.trend : 0, NULL, err));
    if (x->m >= 2) {
        TRY(hs_check_add_num(r, "work_per_n_first", x->work[0] / x->n[0], "work units", err));
        TRY(hs_check_add_num(r, "work_per_n_last", x->work[x->m - 1] / x->n[x->m - 1], "work units",
                             err));
    }
    if (x->nratio) {
        double g = 0;
        for (size_t i = 0; i < x->nratio; i++) g += log(x->ratio[i]);
        TRY(hs_check_add_num(r, "doubling_ratio_mean", exp(g / (double)x->nratio), NULL, err));
    }
#undef TRY
    return st;
}

hs_status hs_claim_linear_judge(const double *n, const double *work, const double *seconds,
                                size_t m, int from_hierarchy, const hs_fit_opts *fit,
                                hs_claim_linear *x, hs_check_result *r, hs_err *err) {
    memset(x, 0, sizeof *x);
    hs_status st = hs_check_init(r, "linear", HS_CLAIM_LINEAR_TITLE, HS_CLAIM_LINEAR_SECTION, err);
    if (st == HS_OK) st = alloc_series(x, m, err);
    if (st != HS_OK) {
        hs_claim_linear_free(x);
        return st;
    }
    x->from_hierarchy = from_hierarchy;
    for (size_t i = 0; i < m; i++) {
        x->n[i] = n[i];
        x->work[i] = work[i];
        x->seconds[i] = seconds ? seconds[i] : NAN;
    }
    st = hs_fit_choose(x->n, x->work, m, fit, &x->choice, err);
    if (st != HS_OK) {
        hs_claim_linear_free(x);
        return st;
    }
    hs_err e2 = {{0}};
    x->expo_ok = hs_fit_exponent_get(x->n, x->work, m, fit, &x->expo, &e2) == HS_OK;
    x->per_n_ok = hs_fit_per_n_log(x->n, x->work, m, fit, &x->per_n, &e2) == HS_OK;
    x->nratio = hs_fit_doubling(x->n, x->work, m, x->ratio);
    x->split = hs_claim_split_choice(&x->choice, HS_FIT_N, &x->sep);
    if ((st = add_figures(x, r, err)) != HS_OK) return st;
    st = hs_check_set_bound(r, NAN, err,
                            "work = a + b g(n) with g in {1, log n, n} (classes n log n, "
                            "n log^2 n, n^2 rejected by AICc margin %g)",
                            x->choice.opts.margin);
    if (st != HS_OK) return st;
    const char *best = x->choice.best < HS_FIT_NCLASSES ? hs_fit_class_name(x->choice.best)
                                                        : "none";
    const char *runner = x->choice.runner_up < HS_FIT_NCLASSES
                             ? hs_fit_class_name(x->choice.runner_up)
                             : "none";
    const char *expect = from_hierarchy ? "expected O(n): the builder reads the hierarchy"
                                        : "expected: the builder reads no hierarchy (O(n log n))";
    if (m < 5)
        return hs_check_set_verdict(r, HS_VERDICT_FAILS, err,
                                    "not shown: %zu points cannot decide (5 or more needed; "
                                    "use --points 5 or more)",
                                    m);
    if (x->split == HS_CLAIM_WITHIN)
        return hs_check_set_verdict(
            r, HS_VERDICT_HOLDS, err,
            "work grows as %s%s (runner-up %s, margin %.1f; separation "
            "from the classes above n %.1f); %s",
            best, x->choice.decided ? "" : " (undecided among classes within O(n))", runner,
            x->choice.margin, x->sep, expect);
    if (x->split == HS_CLAIM_ABOVE)
        return hs_check_set_verdict(r, HS_VERDICT_FAILS, err,
                                    "work grows as %s, faster than n (runner-up %s, margin %.1f; "
                                    "separation %.1f); %s",
                                    best, runner, x->choice.margin, x->sep, expect);
    return hs_check_set_verdict(r, HS_VERDICT_FAILS, err,
                                "not shown: cannot decide between %s and %s (separation %.1f, "
                                "margin %g needed); widen the range (--base, --max) or add "
                                "--points; %s",
                                best, runner, x->sep, x->choice.opts.margin, expect);
}

/* Size of point i: n_i = base (max/base)^(i/(m-1)), rounded. */
static unsigned long long point_n(const hs_claim_linear_opts *o, unsigned i) {
    double f = (double)i / (double)(o->points - 1);
    return (unsigned long long)llround((double)o->base *
                                       pow((double)o->max_n / (double)o->base, f));
}

hs_status hs_claim_linear_run(const hs_claim_linear_opts *o, hs_claim_linear *x, hs_check_result *r,
                              hs_err *err) {
    memset(x, 0, sizeof *x);
    memset(r, 0, sizeof *r);
    if (!o->builder) return hs_fail(err, HS_ERR_INPUT, "no builder given");
    if (o->points < 2)
        return hs_fail(err, HS_ERR_INPUT, "--points must be at least 2, not %u", o->points);
    if (!o->family || !hs_gen_family_help(o->family))
        return hs_fail(err, HS_ERR_INPUT, "unknown family '%s'", o->family ? o->family : "");
    if (!o->base || o->max_n <= o->base)
        return hs_fail(err, HS_ERR_INPUT, "--max (%llu) must exceed --base (%llu)", o->max_n,
                       o->base);
    unsigned m = o->points;
    double *n = hs_trycalloc(m, sizeof(double)), *w = hs_trycalloc(m, sizeof(double)),
           *sec = hs_trycalloc(m, sizeof(double));
    hs_status st = (n && w && sec) ? HS_OK : hs_fail(err, HS_ERR_NOMEM, "out of memory");
    hs_accel_params p = o->accel;
    p.lazy = 0;
    double t0 = hs_now();
    hs_prog pr;
    hs_prog_init(&pr, "check linear (sizes)", m, !o->progress);
    for (unsigned i = 0; i < m && st == HS_OK; i++) {
        unsigned long long ni = point_n(o, i), fam_n = ni, occ = 0;
        if (o->occluded_growth) {
            fam_n = o->base;
            occ = ni > o->base ? ni - o->base : 0;
            if (occ && occ < HS_GEN_OCCLUDED_MIN) occ = HS_GEN_OCCLUDED_MIN;
        }
        hs_scene *s = NULL;
        hs_hier *h = NULL;
        st = hs_claim_scene(o->family, fam_n, o->seed, occ, &s, &h, err);
        if (st != HS_OK) break;
        hs_counters c;
        memset(&c, 0, sizeof c);
        hs_accel *a = NULL;
        double tb = hs_now();
        st = hs_accel_build(o->builder, h, &p, &c, &a, err);
        sec[i] = hs_now() - tb;
        n[i] = (double)h->ntris;
        w[i] = (double)hs_counters_work(&c);
        hs_accel_free(a);
        hs_hier_free(h);
        hs_scene_free(s);
        hs_prog_set(&pr, i + 1);
        if (st == HS_OK && i > 0 && !(n[i] > n[i - 1]))
            st = hs_fail(err, HS_ERR_INPUT,
                         "%s: sizes do not grow (%.0f then %.0f triangles); widen "
                         "the range",
                         o->family, n[i - 1], n[i]);
        if (st == HS_OK && !(w[i] > 0))
            st = hs_fail(err, HS_ERR_INPUT, "no counted work at n = %.0f (a lean build?)", n[i]);
    }
    hs_prog_end(&pr);
    if (st == HS_OK)
        st = hs_claim_linear_judge(n, w, sec, m, hs_claim_from_hierarchy(o->builder), &o->fit, x, r,
                                   err);
    if (st == HS_OK) {
        char in[512];
        snprintf(in, sizeof in, "%s seed %llu, %s growth %llu..%llu in %u points, %s%s", o->family,
                 o->seed ? o->seed : 1, o->occluded_growth ? "occluded" : "family", o->base,
                 o->max_n, m, o->builder->name, " (eager)");
        st = hs_check_set_input(r, in, err);
        if (st == HS_OK) st = hs_check_add_str(r, "builder", o->builder->name, err);
        if (st == HS_OK)
            st = hs_check_add_str(r, "growth", o->occluded_growth ? "occluded" : "family", err);
        r->seconds = hs_now() - t0;
    }
    hs_free(n);
    hs_free(w);
    hs_free(sec);
    if (st != HS_OK) hs_claim_linear_free(x);
    return st;
}

void hs_claim_linear_print(const hs_claim_linear *x, FILE *f) {
    fprintf(f, "%12s %16s %12s %10s %10s\n", "n", "work", "work/n", "ratio", "build_s");
    for (unsigned i = 0; i < x->m; i++) {
        fprintf(f, "%12.0f %16.0f %12.3f ", x->n[i], x->work[i], x->work[i] / x->n[i]);
        if (i > 0 && i - 1 < x->nratio)
            fprintf(f, "%10.3f ", x->ratio[i - 1]);
        else
            fprintf(f, "%10s ", "-");
        fprintf(f, "%10.3f\n", x->seconds[i]);
    }
    fprintf(f, "fit of work against n:\n");
    hs_fit_choice_print(&x->choice, f, 2);
    if (x->expo_ok)
        fprintf(f, "power law: work ~ n^%.3f (%.0f%% interval %.3f .. %.3f)\n", x->expo.k,
                100 * x->choice.opts.conf, x->expo.lo, x->expo.hi);
    if (x->per_n_ok)
        fprintf(f,
                "work per n against log2 n: %+.2f%% per doubling (%.2f%% .. %.2f%%), trend %+d "
                "(0: consistent with O(n), +1: grows like log n per element)\n",
                100 * x->per_n.rel, 100 * x->per_n.rel_lo, 100 * x->per_n.rel_hi, x->per_n.trend);
    fprintf(f, "bound rule (O(n)): %s (separation %.1f AICc)\n", hs_claim_split_name(x->split),
            x->sep);
}
