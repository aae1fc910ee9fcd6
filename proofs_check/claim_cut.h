/* proofs_check/claim_cut.h: `hiersah check cut`, the locality of the
 * from-hierarchy build (Hunt, Mark & Fussell 2007, section 5): every split
 * is chosen from a cut of x < a + F_I input-hierarchy elements (or fewer,
 * when everything is refined), and the builder never reads below the cut.
 *
 * Measurement: the structure is built through hs_accel (builders/accel.h,
 * any registered from-hierarchy builder) with a record of the build
 * (builders/build_record.h): for every output node, the cut it inherits,
 * every hierarchy node and primitive record it reads, every cut node it
 * refines, and the cut its split is chosen from. A lazy structure is
 * expanded whole (hs_accel_expand_all) so that every node is recorded in
 * the order expansion reaches it. The checker replays the record against
 * the hierarchy alone, independently of the builder's own guards and
 * counters:
 *  - reads: a node record may be read when it is in the current cut or
 *    its parent was refined at this output node (the root at the root);
 *    a primitive record only when the node that holds it directly was
 *    refined at this output node. Anything else is a read below (or
 *    outside) the cut.
 *  - refinement: only a node of the current cut, once.
 *  - inheritance: a node's starting cut lists only nodes of the cut its
 *    parent's split was chosen from; the root starts from {root}.
 *  - bound: a plain cut has x < a + F_I (F_I: the hierarchy's largest
 *    fanout, children plus direct primitives); a cut inherited unrefined
 *    from a section-9 allowance cut, and an allowance cut itself, have
 *    x < dig (a + F_I) + F_I; a safety-net cut, and every cut below a
 *    safety-net split, lists no hierarchy nodes (those cuts are the
 *    documented exception where assumption 2 failed: they hold primitives
 *    only and have no bound; cuts_net counts them); a straddle cut (BVH:
 *    bvh-hier refines cut nodes that straddle its chosen plane, at most two
 *    rounds) has no bound either: its locality is checked, its size
 *    reported (x_max_straddle).
 * Verdict: holds when the record shows no violation; fails otherwise,
 * naming the first few (output node key, hierarchy node, rule);
 * bad_input when the builder does not build from the hierarchy (it
 * records nothing).
 * What it cannot show: reads that bypass the record (the builders route
 * every read through one accessor that records it; a read made some other
 * way is invisible here); other scenes; the claim's consequence for work
 * (that is `check linear`).
 * Ownership: caller-owned results (hs_check_free). Thread-safety:
 * reentrant. Complexity: the build plus O(record + nodes of h). */
#ifndef HS_CLAIM_CUT_H
#define HS_CLAIM_CUT_H

#include "builders/accel.h"
#include "builders/build_record.h"
#include "proofs_check/verdict.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HS_CLAIM_CUT_TITLE \
    "every split is chosen from a cut of x < a + F_I elements and nothing below it is read"
#define HS_CLAIM_CUT_SECTION "section 5, the cut"

typedef struct hs_claim_cut_opts {
    const hs_accel_builder *builder; /* registered from-hierarchy builder */
    hs_accel_params accel;           /* its parameters (lazy: expand all) */
    uint32_t overshoot;              /* test only: hs_build_record.overshoot */
} hs_claim_cut_opts;

void hs_claim_cut_opts_default(hs_claim_cut_opts *o);

enum { HS_CLAIM_CUT_EXAMPLES = 5 };

typedef struct hs_claim_cut {
    uint32_t a, f_i, dig;
    uint64_t bound_plain, bound_allowance; /* a + F_I, dig (a + F_I) + F_I */
    uint64_t nodes, leaves;                /* output nodes decided */
    uint64_t node_reads, prim_reads, refinements;
    uint64_t cuts[HS_REC_CUT_KINDS];  /* by kind: plain, allowance, net (net: also
                                         every cut below a safety-net split),
                                         straddle (BVH) */
    uint64_t x_max[HS_REC_CUT_KINDS]; /* largest x by kind (plain: not inherited
                                         from an allowance cut) */
    uint64_t x_max_dug;               /* largest plain cut inherited unrefined from an
                           allowance cut */
    /* violations */
    uint64_t reads_below, prims_below, bad_refines, bad_inherit, over_plain, over_allowance,
        net_with_nodes, bad_sequence;
    uint64_t violations; /* their sum */
    char example[HS_CLAIM_CUT_EXAMPLES][160];
    unsigned nexamples;
    hs_counters build; /* the build's counters (reported beside) */
} hs_claim_cut;

/* Builds and checks; fills x and r (claim "cut"). Errors: HS_ERR_INPUT for
 * no builder or a soup builder (r then says bad_input), the build's
 * errors. */
hs_status hs_claim_cut_run(const hs_claim_cut_opts *o, const hs_hier *h, const char *input,
                           hs_claim_cut *x, hs_check_result *r, hs_err *err);

/* The replay itself, for builders and tests that feed a record by hand:
 * hs_claim_cut_recorder returns a record whose callbacks check against h
 * with bounds from a, dig; hs_claim_cut_finish fills x from it and frees
 * it. NULL on out of memory. */
typedef struct hs_cut_replay hs_cut_replay;
hs_cut_replay *hs_claim_cut_recorder(const hs_hier *h, uint32_t a, uint32_t dig,
                                     hs_build_record *rec);
/* 0 when it ran out of memory while replaying (x is then incomplete). */
int hs_claim_cut_finish(hs_cut_replay *rp, hs_claim_cut *x);

/* The verdict from x; r is initialised here. */
hs_status hs_claim_cut_judge(const hs_claim_cut *x, const char *builder, const char *input,
                             hs_check_result *r, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
