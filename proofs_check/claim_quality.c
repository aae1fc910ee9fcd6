/* proofs_check/claim_quality.c: Observation 1 measured and judged
 * (claim_quality.h). */
#include "claim_quality.h"

#include <math.h>
#include <string.h>

void hs_claim_quality_opts_default(hs_claim_quality_opts *o) {
    memset(o, 0, sizeof *o);
    hs_claim_assumptions_opts_default(&o->as);
    o->tol = 0;
}

#define TRY(e)                              \
    do {                                    \
        if ((st = (e)) != HS_OK) return st; \
    } while (0)

hs_status hs_claim_quality_judge(const hs_claim_assumptions *x, double tol, const char *input,
                                 hs_check_result *r, hs_err *err) {
    memset(r, 0, sizeof *r);
    hs_status st = hs_check_init(r, "quality", HS_CLAIM_QUALITY_TITLE, HS_CLAIM_QUALITY_SECTION,
                                 err);
    if (st != HS_OK) return st;
    if (input) TRY(hs_check_set_input(r, input, err));
    TRY(hs_check_add_num(r, "q_prime", x->q_prime, NULL, err));
    TRY(hs_check_add_num(r, "big_q", x->Q, NULL, err));
    TRY(hs_check_add_num(r, "q_full", x->q_full, NULL, err));
    TRY(hs_check_add_num(r, "tol", tol, NULL, err));
    TRY(hs_check_add_num(r, "q_i", x->q_i, NULL, err));
    TRY(hs_check_add_str(r, "a1_reading", hs_a1_reading_name(x->reading), err));
    TRY(hs_check_add_bool(r, "a1_holds", x->a1_holds, err));
    TRY(hs_check_add_num(r, "a2_q_max", x->q2_max, NULL, err));
    TRY(hs_check_add_bool(r, "a2_holds", x->a2_holds, err));
    TRY(hs_check_add_str(r, "builder", x->builder, err));
    TRY(hs_check_add_str(r, "full_builder", x->full_builder, err));
    TRY(hs_check_add_int(r, "n", (int64_t)x->hier.n, "triangles", err));
    TRY(hs_check_set_bound(r, x->Q + tol, err, "q' <= Q + tol = %.4f + %g (Q %s)", x->Q, tol,
                           x->Q_given ? "given" : "= q of the full SAH tree"));
    if (!(x->q_prime == x->q_prime) || !(x->Q == x->Q))
        return hs_check_set_verdict(r, HS_VERDICT_BAD_INPUT, err, "q' or Q is undefined (n %.0f)",
                                    x->hier.n);
    if (x->Q_given && x->q_full > x->Q)
        return hs_check_set_verdict(r, HS_VERDICT_ASSUMPTIONS_NOT_MET, err,
                                    "the full SAH tree has q %.4f > Q %.4f: the observation's "
                                    "premise fails; claim not tested",
                                    x->q_full, x->Q);
    if (!x->a1_holds || !x->a2_holds)
        return hs_check_set_verdict(
            r, HS_VERDICT_ASSUMPTIONS_NOT_MET, err,
            "%s%s%s (q_I %.4f, worst collection q %.4f, Q %.4f); claim "
            "not tested (q' %.4f reported only)",
            x->a1_holds ? "" : "assumption 1 fails", !x->a1_holds && !x->a2_holds ? ", " : "",
            x->a2_holds ? "" : "assumption 2 fails", x->q_i, x->q2_max, x->Q, x->q_prime);
    if (x->q_prime <= x->Q + tol)
        return hs_check_set_verdict(r, HS_VERDICT_HOLDS, err,
                                    "q' %.4f <= Q %.4f%s (full SAH tree q %.4f); assumptions hold",
                                    x->q_prime, x->Q, tol > 0 ? " + tol" : "", x->q_full);
    return hs_check_set_verdict(
        r, HS_VERDICT_FAILS, err,
        "q' %.4f > Q %.4f%s (full SAH tree q %.4f) although the assumptions "
        "hold",
        x->q_prime, x->Q, tol > 0 ? " + tol" : "", x->q_full);
}

hs_status hs_claim_quality_run(const hs_claim_quality_opts *o, const hs_hier *h, const hs_scene *s,
                               const char *input, hs_claim_assumptions *x, hs_check_result *ar,
                               hs_check_result *r, hs_err *err) {
    memset(r, 0, sizeof *r);
    if (!(o->tol >= 0)) return hs_fail(err, HS_ERR_INPUT, "--tol must be >= 0, not %g", o->tol);
    hs_status st = hs_claim_assumptions_run(&o->as, h, s, input, x, ar, err);
    if (st != HS_OK) return st;
    st = hs_claim_quality_judge(x, o->tol, input, r, err);
    if (st == HS_OK) r->seconds = ar->seconds;
    return st;
}
