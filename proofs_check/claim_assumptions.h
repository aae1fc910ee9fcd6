/* proofs_check/claim_assumptions.h: `hiersah check assumptions`, the two
 * assumptions of Observation 1 of Hunt, Mark & Fussell 2007 (section 5.1),
 * measured on one scene (a family or a file) against a quality bound Q.
 *
 * Q: a constant, HS_CLAIM_Q_DEFAULT = 0.85 unless given, as the paper
 * states Observation 1 for one Q over every size; or (Q = NaN, `--Q sort`)
 * the quality q of the full SAH tree (a soup builder from the registry,
 * `sort`) over the same scene, the strictest Q the observation's premise
 * allows. q is the fixed-c q of docs/definitions.md, q = (C_SAM / K_I /
 * (2 n))^(1 / log2 n). Why 0.85 (README "Observation 1"): it lies above
 * every full SAH tree measured (0.54-0.70 on every family at 3k-1M) and
 * below a one-leaf tree over more than 64 elements (2^(-1/log2 x) > 0.85
 * for x > 71), so a collection or a tree that admits no split fails it;
 * at Q = q(sort) no family meets the assumptions (the hierarchy's q_I,
 * 0.72-0.77 on the good families, is always above its own full SAH tree's
 * 0.58-0.63), and the observation would never be tested.
 *
 * Assumption 1 (the hierarchy's own cost is F_I n^(1 + log_F_I q_I) with
 * q_I <= Q): C_SAM of the input hierarchy read as a tree whose leaves are
 * the primitives (analysis/hier_quality.h), turned into q_I under one of
 * two readings:
 *   binary (default)  q_I with F = 2, the same measure as the output
 *                     tree's q, so that q_I <= Q compares like with like;
 *   fanout            q_I with F = F_I (the largest fanout), the paper's
 *                     literal form.
 * The fanout reading cannot fail in practice: F_I is the largest fanout of
 * any node (a mesh node holding thousands of triangles directly), so
 * log_F_I n is about 1-2 and q_I comes out near 0 on every family, good or
 * adversarial (docs/definitions.md); a check that cannot fail proves
 * nothing. The binary reading charges the hierarchy per binary level, as
 * the output tree is charged, and separates a rough sort of the geometry
 * from a random grouping. Both values are always reported.
 *
 * Assumption 2 (an SAH tree over each refined collection of x < a + F_I
 * cut nodes has quality <= Q): the collections are those the
 * from-hierarchy build decides on. The from-hierarchy structure is built
 * eagerly (registry builder, its options; it must read the hierarchy,
 * HS_AOPT_A) and walked through hs_accel; for every node the cut is
 * reproduced by the documented rule (docs/definitions.md "Cut"): the
 * parent's cut, less the elements that do not reach into the node's
 * region, refined FIFO (smallest hierarchy index first) while it has
 * fewer than a elements (the root starts from the hierarchy root). The
 * section-9 allowance and the safety net are not reproduced (they refine
 * further only where assumption 2 already failed); the reproduced mean and
 * largest x over every node are reported beside the builder's own counters
 * (cut_sum / cut_nodes, cut_max, fallbacks) so that the reproduction can
 * be compared with what the build did. A collection counts
 * when it holds at least one hierarchy node and x >= 2 elements (a cut of
 * primitives only is the full SAH's own problem). Up to `samples`
 * collections, evenly spaced in walk order, are evaluated: each element's
 * box clipped to the node's region becomes one primitive of a small
 * one-node hierarchy (a triangle whose bounds are that box), an SAH tree
 * is built over it by a registered soup builder (`sort`, which references
 * by bounds: the SAH tree over the boxes) and its q is taken with n = x
 * (each element one primitive test, c = 2). The assumption holds when
 * at most a fraction `a2_tolerance` (default HS_CLAIM_A2_TOL_DEFAULT, 1%)
 * of the evaluated collections have q > Q (0: every one must meet Q):
 * the paper assumes a reasonable hierarchy, not a perfect one, and the
 * builder's safety net handles the few nodes where the assumption fails
 * (they are reported, with how many there are); the worst collections are named by the output
 * node's path, x, and the hierarchy path of the cut's common ancestor.
 * Also counted: collections whose SAH tree is no better than one leaf
 * (every element spans the region: the `random` family's case).
 *
 * Verdict: holds when both hold, fails when one fails (reason names
 * which), bad_input for a hierarchy that cannot be measured.
 * What it cannot show: collections that were not sampled (their number is
 * reported); the paper's c (the average cost of an element) is fixed at 2
 * here, as everywhere in the project; small collections (x of about a)
 * have q biased upwards by the 2 n normalisation (one leaf over x = 20
 * scores 0.79), so assumption 2 is a strict test at small a.
 * Ownership: caller-owned results (hs_claim_assumptions_free,
 * hs_check_free). Thread-safety: reentrant. Complexity: two builds over
 * the scene, a walk of the from-hierarchy tree (O(nodes * (a + F_I))),
 * `samples` small SAH builds. */
#ifndef HS_CLAIM_ASSUMPTIONS_H
#define HS_CLAIM_ASSUMPTIONS_H

#include "analysis/hier_quality.h"
#include "builders/accel.h"
#include "proofs_check/verdict.h"
#include "scenes/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HS_CLAIM_ASSUMPTIONS_TITLE                                                          \
    "assumptions 1 and 2 of Observation 1: hierarchy quality q_I <= Q, SAH trees over cut " \
    "collections q <= Q"
#define HS_CLAIM_ASSUMPTIONS_SECTION "section 5.1, assumptions 1 and 2"

typedef enum hs_a1_reading {
    HS_A1_BINARY = 0, /* q_I with F = 2 (default: can fail) */
    HS_A1_FANOUT = 1  /* q_I with F = F_I (the literal form; near 0 everywhere) */
} hs_a1_reading;

const char *hs_a1_reading_name(hs_a1_reading r); /* "binary", "fanout" */

#define HS_CLAIM_WORST 5

#define HS_CLAIM_Q_DEFAULT 0.85
#define HS_CLAIM_A2_TOL_DEFAULT 0.01

typedef struct hs_claim_assumptions_opts {
    const hs_accel_builder *builder; /* from-hierarchy (HS_AOPT_A); default hier-scan */
    hs_accel_params accel;           /* its parameters (lazy cleared; FIFO order) */
    const hs_accel_builder *full;    /* full SAH builder for Q; default sort (for a
                                        BVH builder: bvh-sweep, unless a BVH given) */
    const hs_accel_builder *sub;     /* SAH builder over collections; default as full */
    double Q;                        /* default HS_CLAIM_Q_DEFAULT; NaN: q of the full
                                        SAH tree */
    double a2_tolerance;             /* fraction of evaluated collections that may
                                        exceed Q (default HS_CLAIM_A2_TOL_DEFAULT) */
    hs_a1_reading reading;
    unsigned samples; /* collections evaluated at most (default 1000) */
    int progress;
} hs_claim_assumptions_opts;

void hs_claim_assumptions_opts_default(hs_claim_assumptions_opts *o);

typedef struct hs_claim_offender {
    double q;
    uint32_t x, nnode;   /* elements, of which hierarchy nodes */
    uint32_t depth;      /* output node depth */
    char kd_path[80];    /* "root.0110" (child digits; truncated deep down) */
    char hier_path[200]; /* the cut nodes' common ancestor, by name */
} hs_claim_offender;

typedef struct hs_claim_assumptions {
    hs_hier_cost hier; /* the hierarchy's cost, both readings */
    hs_a1_reading reading;
    double q_i;     /* the chosen reading */
    double Q;       /* the bound used */
    int Q_given;    /* 1: from the options, 0: q of the full tree */
    double q_full;  /* q of the full SAH tree (NaN if not built) */
    double q_prime; /* q of the from-hierarchy tree */
    double seconds_full, seconds_hier;
    uint32_t a, fi;     /* cut size and F_I */
    uint64_t out_nodes; /* from-hierarchy nodes walked */
    double cut_mean;    /* reproduced cut x, mean over every node */
    uint32_t cut_max;
    double builder_cut_mean;  /* the builder's counters (cut_sum / cut_nodes), */
    uint64_t builder_cut_max; /* to compare with the reproduction */
    uint64_t builder_fallbacks, builder_allowance;
    uint64_t collections;  /* collections that count */
    uint64_t evaluated;    /* of which evaluated */
    uint64_t over;         /* evaluated with q > Q */
    double a2_tolerance;   /* as given */
    uint64_t over_allowed; /* floor(a2_tolerance * evaluated) */
    uint64_t one_leaf;     /* evaluated whose SAH tree is no better than one
                                leaf (C_SAM / K_I >= x: no split helps) */
    double q2_max, q2_mean, q2_min;
    uint32_t x_max;
    double x_mean;
    unsigned nworst;
    hs_claim_offender worst[HS_CLAIM_WORST];
    int a1_holds, a2_holds;
    const char *builder, *full_builder, *sub_builder;
} hs_claim_assumptions;

/* Measures both assumptions on h (s may be NULL: then hierarchy nodes are
 * named by index) and fills x and r (claim "assumptions"; input is set to
 * `input` when non-NULL). HS_ERR_INPUT for bad options (no builder, a
 * builder that does not read the hierarchy, a non-FIFO order), an empty
 * hierarchy, the builders' errors; HS_ERR_NOMEM. */
hs_status hs_claim_assumptions_run(const hs_claim_assumptions_opts *o, const hs_hier *h,
                                   const hs_scene *s, const char *input, hs_claim_assumptions *x,
                                   hs_check_result *r, hs_err *err);

/* Adds x's figures to r (used by check assumptions and check quality). */
hs_status hs_claim_assumptions_figures(const hs_claim_assumptions *x, hs_check_result *r,
                                       hs_err *err);

/* The figures and the worst collections, for people. */
void hs_claim_assumptions_print(const hs_claim_assumptions *x, FILE *f);

#ifdef __cplusplus
}
#endif
#endif
