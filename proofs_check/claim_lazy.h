/* proofs_check/claim_lazy.h: `hiersah check lazy`, Observation 3 of Hunt,
 * Mark & Fussell 2007 (section 6): a lazy SAH build from the input
 * hierarchy does O(v + log n) work, v the visible primitives.
 *
 * Measurement: every point builds the structure lazily with a registered
 * builder (parameters with lazy = 1), traces one view once at w x h
 * (building what the rays enter) and takes the counted work of the
 * set-up and that first trace (the build work of hs_run_config,
 * analysis/experiment.h), v (distinct primitives referenced by the built
 * leaves, docs/definitions.md "v") and the depths below. Two sweeps:
 *   (a) n sweep at fixed v: the family at `n` triangles plus occluded
 *       triangles (scenes/gen.h: sealed out of every view; the visible
 *       scene and the views stay bit-identical) so that the total grows
 *       geometrically to max_n, traced from `view`. Occluded growth is
 *       chosen because it keeps v fixed by construction; growing the
 *       family itself would change what the view sees. v is measured
 *       anyway, and a spread of more than 10% makes the check
 *       assumptions_not_met (the sweep did not hold v fixed).
 *   (b) v sweep at fixed n: the family at `n` triangles, the camera moved
 *       from the "near" view to the "far" one in m steps (as `sweep v`);
 *       v must grow by a factor 2 at least (else assumptions_not_met).
 *   (c) the log n term: the depth a build descends before it reaches the
 *       first visible primitive, measured per point from the built part
 *       through hs_accel (structure-neutral): the smallest depth of a
 *       built leaf holding a primitive, and the input-hierarchy depth of
 *       the referenced primitives (a primitive that is a direct child of a
 *       node at depth d lies at depth d + 1); then all points of (a) and
 *       (b) are pooled and fitted as y = a + b v + c h(n)
 *       (hs_fit_lazy_choose).
 * Verdict (bound rule of claim_fit.h for each part):
 *   (a) work against n must be within O(log n) (classes 1, log n);
 *   (b) work against v within O(v) (classes 1, log v, v);
 *   (c) the pooled fit within O(v + log n) (models v, v + log n; or a
 *       term in n shown to add at most flat_tol over the range).
 *   holds when (a) and (c) are within and (b) is not above; fails when
 *   one is above; fails too ("not shown") when (a) or (c) cannot decide,
 *   asking for a wider range, for the reason given in claim_linear.h.
 *   (b) alone may stay undecided (reported as "consistent, not shown"):
 *   moving the camera changes v by a few times only (x3.6 on courtyard at
 *   100k), too little to tell v from v log v by AICc. The negative controls are the
 *   soup builders: lazy sort sorts all n primitives before the first
 *   split and lazy scan scans them, so their work grows with n at fixed
 *   v and (a) fails.
 * What it cannot show: the log n term separately from a constant when,
 *   as with occluded growth here, the hierarchy above the visible
 *   primitives does not deepen as n grows (the depths are reported so
 *   that this can be seen); behaviour outside the measured range; time.
 * Ownership: caller-owned results, freed with hs_claim_lazy_free and
 * hs_check_free. Thread-safety: reentrant. Complexity: 2 m scene
 * generations (the v sweep reuses one scene), 2 m lazy builds and traces. */
#ifndef HS_CLAIM_LAZY_H
#define HS_CLAIM_LAZY_H

#include "builders/accel.h"
#include "proofs_check/claim_fit.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HS_CLAIM_LAZY_TITLE "lazy from-hierarchy SAH build work is O(v + log n)"
#define HS_CLAIM_LAZY_SECTION "section 6, Observation 3"

typedef struct hs_claim_lazy_opts {
    const char *family;              /* scene family (scenes/gen.h) */
    unsigned long long seed;         /* 0 means 1 */
    const hs_accel_builder *builder; /* registered, with HS_AOPT_LAZY */
    hs_accel_params accel;           /* lazy is set */
    unsigned long long n;            /* scene triangles (v sweep; base of n sweep) */
    unsigned long long max_n;        /* n sweep: largest total, > n */
    unsigned points;                 /* per sweep, >= 3 (6 pooled decide) */
    const char *view;                /* n sweep: traced view (near) */
    uint32_t w, h;                   /* rays per point */
    hs_fit_opts fit;
    int progress;
} hs_claim_lazy_opts;

/* Defaults: courtyard, seed 1, hier-scan, n 100k, max_n 1.6M, 6 points per
 * sweep, view near, 256 x 192 rays. */
void hs_claim_lazy_opts_default(hs_claim_lazy_opts *o);

typedef struct hs_claim_lazy_point {
    int sweep;               /* 0: n sweep (a), 1: v sweep (b) */
    double n, v, work;       /* triangles, visible (referenced) primitives, work */
    double seconds;          /* set-up + first trace, wall clock */
    uint32_t kd_first_depth; /* smallest depth of a built leaf with a primitive */
    uint32_t kd_depth_max;   /* deepest built node */
    uint32_t hier_depth_min; /* input-hierarchy depth of referenced prims */
    uint32_t hier_depth_max;
    uint32_t hier_depth; /* deepest node of the whole input hierarchy */
    uint64_t nodes;      /* nodes built */
} hs_claim_lazy_point;

typedef struct hs_claim_lazy {
    unsigned m_n, m_v;       /* points of (a) and (b) */
    hs_claim_lazy_point *pt; /* [m_n + m_v], (a) first */
    hs_fit_choice fit_n, fit_v;
    hs_fit_lazy fit_lazy;
    hs_claim_split split_n, split_v, split_lazy;
    double sep_n, sep_v, sep_lazy;
    double v_spread; /* (a): max v / min v - 1 */
    double v_range;  /* (b): max v / min v */
    int from_hierarchy;
} hs_claim_lazy;

/* The verdict on measured (or synthetic) points: pt[0 .. m_n - 1] the n
 * sweep, pt[m_n ..] the v sweep (copied into x). r is initialised here
 * (claim "lazy"). HS_ERR_INPUT for too few points or bad values,
 * HS_ERR_NOMEM. */
hs_status hs_claim_lazy_judge(const hs_claim_lazy_point *pt, unsigned m_n, unsigned m_v,
                              int from_hierarchy, const hs_fit_opts *fit, hs_claim_lazy *x,
                              hs_check_result *r, hs_err *err);

/* Measures (a) and (b) and judges. HS_ERR_INPUT for bad options (no
 * builder, a builder that cannot build lazily, max_n <= n, points < 3,
 * unknown family or view), the generator's, builders' and tracer's
 * errors. On error x is freed. */
hs_status hs_claim_lazy_run(const hs_claim_lazy_opts *o, hs_claim_lazy *x, hs_check_result *r,
                            hs_err *err);

void hs_claim_lazy_free(hs_claim_lazy *x);

/* The two points tables and the fits, for people. */
void hs_claim_lazy_print(const hs_claim_lazy *x, FILE *f);

#ifdef __cplusplus
}
#endif
#endif
