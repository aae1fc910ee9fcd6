/* proofs_check/claim_fit.h: the pieces the complexity-claim checks share
 * (claim_linear.h, claim_lazy.h): the rule that turns a fit into "within
 * the bound / above it / cannot tell", scene generation for one point, and
 * the fit figures as named values of a check result.
 *
 * The bound rule. A claim "work is O(g)" is tested against the classes of
 * analysis/fit.h split into those within the bound (g or slower: for
 * O(n) the classes 1, log n, n) and those above it (n log n, n log^2 n,
 * n^2). With sep = (best AICc above) - (best AICc within):
 *   - the fit decided (hs_fit_choice.decided): within if the chosen class
 *     is within the bound, above otherwise;
 *   - it did not decide: within if sep >= margin (every class above the
 *     bound loses to some class within it by the decision margin, so the
 *     bound holds whichever of the close classes is right), above if
 *     sep <= -margin, and undecided otherwise.
 * An undecided split is reported as a failure to show the claim (see the
 * checks' headers), never as a pass.
 * Ownership: no allocation except the scene and hierarchy of
 * hs_claim_scene, which the caller frees. Thread-safety: reentrant. */
#ifndef HS_CLAIM_FIT_H
#define HS_CLAIM_FIT_H

#include "analysis/fit.h"
#include "builders/accel.h"
#include "proofs_check/verdict.h"
#include "scenes/hier.h"
#include "scenes/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum hs_claim_split {
    HS_CLAIM_ABOVE = -1,    /* shown to grow faster than the bound */
    HS_CLAIM_UNDECIDED = 0, /* the measurements cannot tell */
    HS_CLAIM_WITHIN = 1     /* shown to be within the bound */
} hs_claim_split;

/* "above the bound", "cannot decide", "within the bound". */
const char *hs_claim_split_name(hs_claim_split s);

/* The bound rule above for one-variable fits; bound is the largest class
 * within the bound. *sep (may be NULL) gets the separation (NaN when one
 * side has no candidate model). */
hs_claim_split hs_claim_split_choice(const hs_fit_choice *c, hs_fit_class bound, double *sep);

/* The same for the lazy model y = a + b v + c h(n) with the bound
 * O(v + log n): within = {v, v + log n}. Undecided fits also count as
 * within when nterm_bound <= flat_tol (a term in n adds at most that much
 * over the range, at conf). */
hs_claim_split hs_claim_split_lazy(const hs_fit_lazy *c, double *sep);

/* 1 if builder b builds from the input hierarchy: its registry options
 * include HS_AOPT_A (the cut size a of section 5), which only builders
 * refining a cut of the input hierarchy read (hier, hier-scan). */
int hs_claim_from_hierarchy(const hs_accel_builder *b);

/* Generates family at n triangles plus occluded sealed-in ones (0, or at
 * least HS_GEN_OCCLUDED_MIN) and its hierarchy. HS_ERR_INPUT (prefixed
 * with the family) for an unknown family, an n it cannot make, or an
 * empty scene. On failure both outputs are NULL. */
hs_status hs_claim_scene(const char *family, uint64_t n, uint64_t seed, uint64_t occluded,
                         hs_scene **s, hs_hier **h, hs_err *err);

/* Adds the figures of a one-variable fit under prefix ("fit"):
 * PREFIX_class, PREFIX_decided, PREFIX_margin, PREFIX_runner_up,
 * PREFIX_why. */
hs_status hs_claim_add_choice(hs_check_result *r, const char *prefix, const hs_fit_choice *c,
                              hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
