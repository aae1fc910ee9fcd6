/* proofs_check/claim_fit.c: the bound rule, one point's scene, fit figures
 * as check values (claim_fit.h). */
#include "claim_fit.h"

#include <math.h>
#include <stdio.h>

#include "scenes/gen.h"

/* From-hierarchy builders are recognised by the registry's options, not by
 * name: HS_AOPT_A (the cut size a of section 5) is read only by builders
 * that refine a cut of the input hierarchy (hier, hier-scan today; any
 * BVH-from-hierarchy builder registered later declares it too). */
int hs_claim_from_hierarchy(const hs_accel_builder *b) {
    return b && (b->options & HS_AOPT_A) != 0;
}

const char *hs_claim_split_name(hs_claim_split s) {
    switch (s) {
    case HS_CLAIM_ABOVE: return "above the bound";
    case HS_CLAIM_WITHIN: return "within the bound";
    default: return "cannot decide";
    }
}

/* min AICc over candidate classes [lo, hi]; INFINITY if none. */
static double best_aicc(const hs_fit_choice *c, int lo, int hi) {
    double b = INFINITY;
    for (int k = lo; k <= hi; k++)
        if (c->model[k].candidate && isfinite(c->model[k].aicc) && c->model[k].aicc < b)
            b = c->model[k].aicc;
    return b;
}

hs_claim_split hs_claim_split_choice(const hs_fit_choice *c, hs_fit_class bound, double *sep) {
    double in = best_aicc(c, HS_FIT_CONST, (int)bound);
    double out = best_aicc(c, (int)bound + 1, HS_FIT_NCLASSES - 1);
    double s = (isfinite(in) && isfinite(out)) ? out - in : NAN;
    if (sep) *sep = s;
    if (c->decided && c->best < HS_FIT_NCLASSES)
        return c->best <= bound ? HS_CLAIM_WITHIN : HS_CLAIM_ABOVE;
    if (c->m < 5) return HS_CLAIM_UNDECIDED; /* fit.h: fewer than 5 never decide */
    double margin = c->opts.margin;
    if (isfinite(in) && !isfinite(out)) return HS_CLAIM_WITHIN; /* nothing above fits */
    if (!isfinite(in) && isfinite(out)) return HS_CLAIM_ABOVE;
    if (!isfinite(s)) return HS_CLAIM_UNDECIDED;
    if (s >= margin) return HS_CLAIM_WITHIN;
    if (s <= -margin) return HS_CLAIM_ABOVE;
    return HS_CLAIM_UNDECIDED;
}

static double best_lazy(const hs_fit_lazy *c, int lo, int hi) {
    double b = INFINITY;
    for (int k = lo; k <= hi; k++)
        if (c->model[k].candidate && isfinite(c->model[k].aicc) && c->model[k].aicc < b)
            b = c->model[k].aicc;
    return b;
}

hs_claim_split hs_claim_split_lazy(const hs_fit_lazy *c, double *sep) {
    double in = best_lazy(c, HS_FIT_LAZY_V, HS_FIT_LAZY_V_LOGN);
    double out = best_lazy(c, HS_FIT_LAZY_V_N, HS_FIT_LAZY_NCLASSES - 1);
    double s = (isfinite(in) && isfinite(out)) ? out - in : NAN;
    if (sep) *sep = s;
    if (c->decided && c->best < HS_FIT_LAZY_NCLASSES)
        return c->best <= HS_FIT_LAZY_V_LOGN ? HS_CLAIM_WITHIN : HS_CLAIM_ABOVE;
    if (c->m < 6) return HS_CLAIM_UNDECIDED; /* fit.h: the lazy fit needs 6 */
    double margin = c->opts.margin;
    if (isfinite(s) && s >= margin) return HS_CLAIM_WITHIN;
    if (isfinite(s) && s <= -margin) return HS_CLAIM_ABOVE;
    if (isfinite(c->nterm_bound) && c->nterm_bound <= c->opts.flat_tol) return HS_CLAIM_WITHIN;
    if (isfinite(in) && !isfinite(out)) return HS_CLAIM_WITHIN;
    if (!isfinite(in) && isfinite(out)) return HS_CLAIM_ABOVE;
    return HS_CLAIM_UNDECIDED;
}

hs_status hs_claim_scene(const char *family, uint64_t n, uint64_t seed, uint64_t occluded,
                         hs_scene **s, hs_hier **h, hs_err *err) {
    hs_gen_params gp = {family, n, seed ? seed : 1, occluded, 0};
    *s = NULL;
    *h = NULL;
    hs_status st = hs_gen(&gp, s, err);
    if (st == HS_OK) st = hs_scene_validate(*s, err);
    if (st == HS_OK) {
        hs_hier_opts ho = {0};
        st = hs_hier_from_scene(*s, &ho, h, err);
        if (st == HS_OK && (*h)->ntris == 0)
            st = hs_fail(err, HS_ERR_INPUT, "the scene has no triangles");
        if (st != HS_OK) hs_err_prefix(err, family);
    }
    if (st != HS_OK) {
        hs_hier_free(*h);
        hs_scene_free(*s);
        *h = NULL;
        *s = NULL;
    }
    return st;
}

hs_status hs_claim_add_choice(hs_check_result *r, const char *prefix, const hs_fit_choice *c,
                              hs_err *err) {
    char k[64];
    hs_status st;
    snprintf(k, sizeof k, "%s_class", prefix);
    if ((st = hs_check_add_str(
             r, k, c->best < HS_FIT_NCLASSES ? hs_fit_class_name(c->best) : "none", err)) != HS_OK)
        return st;
    snprintf(k, sizeof k, "%s_decided", prefix);
    if ((st = hs_check_add_bool(r, k, c->decided, err)) != HS_OK) return st;
    snprintf(k, sizeof k, "%s_margin", prefix);
    if ((st = hs_check_add_num(r, k, c->margin, "AICc", err)) != HS_OK) return st;
    snprintf(k, sizeof k, "%s_runner_up", prefix);
    if ((st = hs_check_add_str(
             r, k, c->runner_up < HS_FIT_NCLASSES ? hs_fit_class_name(c->runner_up) : "none",
             err)) != HS_OK)
        return st;
    snprintf(k, sizeof k, "%s_why", prefix);
    return hs_check_add_str(r, k, c->why ? c->why : "", err);
}
