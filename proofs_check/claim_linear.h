/* proofs_check/claim_linear.h: `hiersah check linear`, Observation 2 of
 * Hunt, Mark & Fussell 2007 (section 5.2): building an SAH structure from
 * the input hierarchy is O(n) work for n primitives.
 *
 * Measurement: for m sizes n_i growing geometrically from base to max_n,
 * generate the scene, build it eagerly with a registered builder
 * (builders/accel.h; any structure, by registry name) and take the
 * counted build work (hs_counters_work, docs/definitions.md "Work"; exact,
 * never timed). Two ways to grow n:
 *   family growth (default): the family generated at n_i triangles (more
 *     buildings, furniture, trees: the scene itself grows);
 *   occluded growth: the family at `base` triangles plus n_i - base
 *     occluded triangles sealed out of every view (scenes/gen.h), the
 *     paper's Figure 5 set-up; the visible scene stays bit-identical.
 * Decision: hs_fit_choose (analysis/fit.h) picks the class of work
 * against n; the claim "work is O(n)" is judged by the bound rule of
 * claim_fit.h with bound class n:
 *   holds  the fit chose n or a slower class, or (undecided) every class
 *          above n loses to one within by the margin;
 *   fails  the fit chose n log n or faster, or every class within loses
 *          by the margin to one above;
 *   fails  also when it cannot decide, with a reason that says so and
 *          asks for a wider range or more points: an unproven claim must
 *          not pass, and exit 3 ("assumptions not met") would claim the
 *          input broke the paper's assumptions, which is not what an
 *          inconclusive fit shows.
 * Supporting figures (reported, not used by the verdict): the power-law
 * exponent with its bootstrap interval, work per n against log n (trend
 * +1: grows like log n per element), and the doubling ratios.
 * The claim is the paper's for from-hierarchy builders. Which builders
 * read the hierarchy is taken from the registry: a builder whose options
 * include HS_AOPT_A (the cut size a, section 5) builds from the input
 * hierarchy and is expected to hold; any other builds from the polygon
 * soup, is expected to be O(n log n) (section 5.2, the O(n log n) SAH
 * builds it cites) and the check still tests O(n), so that `--kd sort`
 * is the negative control (it fails, exit 1). The expectation is
 * reported beside the verdict.
 * What it cannot show: asymptotics beyond the measured range; work, not
 * time (caches are not modelled); n log n and n are told apart only when
 * log n changes enough over the range (a factor 16 in n moves log2 n by 4).
 * Ownership: hs_claim_linear_run fills caller-owned results, freed with
 * hs_claim_linear_free and hs_check_free. Thread-safety: reentrant.
 * Complexity: m scene generations and eager builds. */
#ifndef HS_CLAIM_LINEAR_H
#define HS_CLAIM_LINEAR_H

#include "builders/accel.h"
#include "proofs_check/claim_fit.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HS_CLAIM_LINEAR_TITLE "from-hierarchy SAH build work is O(n)"
#define HS_CLAIM_LINEAR_SECTION "section 5.2, Observation 2"

typedef struct hs_claim_linear_opts {
    const char *family;              /* scene family (scenes/gen.h) */
    unsigned long long seed;         /* generator seed (0 means 1) */
    const hs_accel_builder *builder; /* registered builder */
    hs_accel_params accel;           /* its parameters; lazy is cleared */
    unsigned long long base, max_n;  /* range of n: base < max_n */
    unsigned points;                 /* m >= 2 (5 or more can decide) */
    int occluded_growth;             /* 1: grow by occluded triangles */
    hs_fit_opts fit;                 /* fit options */
    int progress;                    /* 1: progress on stderr (a terminal) */
} hs_claim_linear_opts;

/* Defaults: courtyard, seed 1, hier-scan with its defaults, 20k..320k in
 * 5 points, family growth, default fit options. */
void hs_claim_linear_opts_default(hs_claim_linear_opts *o);

typedef struct hs_claim_linear {
    unsigned m;
    double *n, *work, *seconds; /* [m]: triangles, counted work, build time */
    double *ratio;              /* [m - 1]: doubling ratios (0: none) */
    size_t nratio;
    hs_fit_choice choice;
    hs_fit_exponent expo;
    int expo_ok;
    hs_fit_per_n per_n;
    int per_n_ok;
    hs_claim_split split; /* the bound rule's answer */
    double sep;           /* its separation (AICc) */
    int from_hierarchy;   /* builder reads the hierarchy (HS_AOPT_A) */
} hs_claim_linear;

/* The verdict on a measured (or synthetic) series: fits work against n,
 * applies the rule above, and fills x (its arrays are allocated and
 * copied from n, work; seconds may be NULL) and r (initialised here: claim
 * "linear", its title, section, figures, bound and verdict; input set by
 * the caller or left NULL). from_hierarchy only chooses the expectation
 * reported. HS_ERR_INPUT for bad points (the fit's errors), HS_ERR_NOMEM. */
hs_status hs_claim_linear_judge(const double *n, const double *work, const double *seconds,
                                size_t m, int from_hierarchy, const hs_fit_opts *fit,
                                hs_claim_linear *x, hs_check_result *r, hs_err *err);

/* Measures and judges. Errors: HS_ERR_INPUT for bad options (no builder,
 * max_n <= base, points < 2, unknown family, a size the family cannot
 * make), the generator's and builder's errors. On error x is freed and r
 * may be partly filled (hs_check_free it). */
hs_status hs_claim_linear_run(const hs_claim_linear_opts *o, hs_claim_linear *x, hs_check_result *r,
                              hs_err *err);

void hs_claim_linear_free(hs_claim_linear *x);

/* The points table and the supporting figures, for people. */
void hs_claim_linear_print(const hs_claim_linear *x, FILE *f);

#ifdef __cplusplus
}
#endif
#endif
