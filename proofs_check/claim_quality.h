/* proofs_check/claim_quality.h: `hiersah check quality`, Observation 1 of
 * Hunt, Mark & Fussell 2007 (section 5.1): if the full SAH tree has
 * quality q <= Q and assumptions 1 and 2 hold, the tree built from the
 * hierarchy has q' <= Q.
 *
 * Measurement: hs_claim_assumptions_run (claim_assumptions.h) builds the
 * full SAH tree (`sort`: Q is its q unless given), the from-hierarchy tree
 * (q') and tests both assumptions; q and q' are the fixed-c quality of
 * docs/definitions.md, q = (C_SAM / K_I / (2 n))^(1 / log2 n), under the
 * builder's SAH set.
 * Verdict: assumptions_not_met (exit 3, the claim NOT tested) when an
 * assumption fails, or when a given Q lies below the full tree's q (the
 * observation's premise q <= Q); else holds when q' <= Q + tol, fails
 * otherwise. tol (default 0) is stated in the bound.
 * What it cannot show: the observation on other scenes; collections the
 * assumption check did not sample; ray cost (q is the SAM's estimate).
 * Ownership: caller-owned results. Thread-safety: reentrant. Complexity:
 * that of hs_claim_assumptions_run. */
#ifndef HS_CLAIM_QUALITY_H
#define HS_CLAIM_QUALITY_H

#include "proofs_check/claim_assumptions.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HS_CLAIM_QUALITY_TITLE \
    "the from-hierarchy tree has quality q' <= Q when the full SAH tree has q <= Q"
#define HS_CLAIM_QUALITY_SECTION "section 5.1, Observation 1"

typedef struct hs_claim_quality_opts {
    hs_claim_assumptions_opts as;
    double tol; /* q' <= Q + tol (default 0) */
} hs_claim_quality_opts;

void hs_claim_quality_opts_default(hs_claim_quality_opts *o);

/* Runs the assumption checks (their record into *ar, claim
 * "assumptions") and judges the observation into r (claim "quality").
 * Errors: those of hs_claim_assumptions_run, HS_ERR_INPUT for a negative
 * tol. */
hs_status hs_claim_quality_run(const hs_claim_quality_opts *o, const hs_hier *h, const hs_scene *s,
                               const char *input, hs_claim_assumptions *x, hs_check_result *ar,
                               hs_check_result *r, hs_err *err);

/* The verdict from measured figures (x as the assumption check filled it);
 * r is initialised here. */
hs_status hs_claim_quality_judge(const hs_claim_assumptions *x, double tol, const char *input,
                                 hs_check_result *r, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
