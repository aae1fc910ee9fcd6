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
 * Also here: the per-node terms of that cost and the names and paths of
 * hierarchy nodes as the scene file names them (used by the audit and the
 * claim checks).
 * Thread-safety: reads h only. Complexity: O(nodes) time and memory. */
#ifndef HS_HIER_QUALITY_H
#define HS_HIER_QUALITY_H

#include <stddef.h>

#include "builders/sah.h"
#include "scenes/hier.h"
#include "scenes/scene.h"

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

/* Per-node terms of the same cost, for finding where it comes from
 * (analysis/audit.h). prob[i] = P(node i): the product of the child/parent
 * area ratios from the root (each capped at 1, as above); self[i] =
 * prob[i] * (C_I [if it has child nodes] + K_I ndirect), its own part of
 * C_SAM; sub[i] = the sum of self over its subtree (sub[0] = C_SAM).
 * Arrays of h->nnodes doubles, caller-allocated; sub may be NULL. Errors
 * as hs_hier_cost_get. O(nodes). */
hs_status hs_hier_cost_terms(const hs_hier *h, const hs_sah *s, double *prob, double *self,
                             double *sub, hs_err *err);

/* The quality a single leaf over all n primitives scores as a binary tree
 * (C_SAM / K_I = n): 2^(-1 / log2 n); NaN for n < 2. A hierarchy whose
 * q_binary reaches it spares a ray nothing over testing every primitive. */
double hs_hier_q_one_leaf(double n);

/* Name of hierarchy node i as the file names it: its scene node's name
 * (kind SCENE) or its mesh's name (MESH; GROUP adds "(group)"), else "#i"
 * (s may be NULL: then always "#i"). Truncated to cap. */
void hs_hier_node_name(const hs_hier *h, const hs_scene *s, uint32_t i, char *out, size_t cap);
/* "/root/a/b" from the root down to node i, each step named as above;
 * truncated at the end when longer than cap, with "..." there. */
void hs_hier_node_path(const hs_hier *h, const hs_scene *s, uint32_t i, char *out, size_t cap);

#ifdef __cplusplus
}
#endif
#endif
