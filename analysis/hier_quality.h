/* analysis/hier_quality.h: the SAM cost and quality of the input hierarchy
 * itself, read as an F_I-ary tree (the paper's assumption 1, section 5.1).
 *
 * The hierarchy's nodes are the tree's inner nodes and its primitives are
 * the leaves; the cost uses the one SAH set of builders/sah.h
 * (docs/definitions.md): a node with child nodes costs
 *   C_I + K_I * ndirect + sum_children (SA_child / SA_node) cost(child),
 * a node without child nodes (all its primitives direct) K_I * ndirect,
 * i.e. a ray that enters a node tests its direct primitives (one primitive
 * test each) and enters a child node with the conditional probability of
 * its box. C_SAM is the root's cost. A node whose box has zero area gives
 * each child node ratio 1 (a ray that meets it meets everything in it).
 * Quality: q_I = hs_quality(C_SAM, K_I, n, F) with F = F_I (at least 2),
 * that is q_I = (C_SAM / K_I / (F_I n))^(1 / log_F_I n): assumption 1
 * states the hierarchy's cost as F_I n^(1 + log_F_I q). Lower is better.
 * The measure bounds the work per level only: a hierarchy whose one node
 * holds all n primitives has F_I = n, C_SAM = K_I n and q_I = 1/n, so a
 * check must report F_I beside q_I (q_binary reads the same cost with
 * F = 2 for comparison with the output tree's q).
 *
 * Ownership: results are plain values; h is borrowed for the call.
 * Thread-safety: reads h only. Complexity: O(nodes) time and memory. */
#ifndef HS_HIER_QUALITY_H
#define HS_HIER_QUALITY_H

#include "builders/sah.h"
#include "scenes/hier.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_hier_cost {
    hs_sah sah;        /* the set used */
    double c_sam;      /* root's recursive cost */
    double inner_part; /* C_I terms; c_sam = inner_part + leaf_part */
    double leaf_part;  /* K_I terms (primitive tests) */
    double fanout;     /* F used: max(F_I, 2) */
    double n;          /* primitives */
    double q;          /* quality as an F-ary tree; NaN if undefined */
    double q_binary;   /* the same cost read with F = 2 (for comparison) */
} hs_hier_cost;

/* Fills out for h under SAH set s. HS_ERR_INPUT for an empty hierarchy,
 * HS_ERR_NOMEM on OOM. */
hs_status hs_hier_cost_get(const hs_hier *h, const hs_sah *s, hs_hier_cost *out, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
