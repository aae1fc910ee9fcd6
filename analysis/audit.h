/* analysis/audit.h: `hiersah audit`, the quality report of an input scene
 * graph (docs/audit.md): will the from-hierarchy builders (hier,
 * hier-scan: paper sections 5, 7, 9) give a good tree on it, and which
 * nodes to fix if not.
 *
 * Figures of the hierarchy (analysis/hier_quality.h, docs/definitions.md):
 *  - its C_SAM as an F_I-ary tree and q with F = F_I (the paper's literal
 *    assumption 1) and with F = 2 (the reading `check assumptions` uses by
 *    default, proofs_check/claim_assumptions.h), beside the one-leaf q at n;
 *  - fanout histogram and the largest-fanout nodes; fanout-1 chains; depth;
 *  - sibling overlap of a node with >= 2 child nodes: sum of the children's
 *    surface areas over its own (1 or less: disjoint small children; a
 *    child spanning the parent adds 1), and each worst node's largest child;
 *  - degenerate (zero-area) and non-finite triangles, and coincident
 *    duplicates (same three vertices in any order), with the node holding
 *    most of them;
 *  - worst subtrees by own share of C_SAM (P(node) (C_I + K_I ndirect)
 *    over C_SAM: where the hierarchy's cost comes from), by fanout, by
 *    overlap; each named by the file's node names and path;
 *  - for a mesh node holding many triangles directly: what grouping its
 *    triangles in index order (--mesh-group K) would make of its cost.
 * Measured build: the from-hierarchy builder (default hier-scan) and its
 * soup counterpart (default scan) built eagerly through hs_accel over the
 * same hierarchy, or over a sample of it when n exceeds build_n (every
 * k1-th node holding triangles and every k2-th of their triangles, k1
 * about sqrt(n / build_n); every node that keeps a triangle is kept, boxes
 * recomputed: hs_audit_sample). Reported: q' and q_soup, C_SAM ratio,
 * counted work ratio (hs_counters_work), the builder's safety-net uses.
 * Verdict (the rule in docs/audit.md):
 *   measured good  = no safety-net use, q' <= q_soup + dq_max and
 *                    work ratio <= work_max;
 *   predicted good = from the figures alone: q_binary below the one-leaf
 *                    q by q_margin, and no node holding more than
 *                    flat_max of the triangles below one fanout (as child
 *                    nodes or direct triangles: a flat scene);
 *   verdict        = measured when built, else predicted; `agree` says
 *                    whether the two agree, or the measurement lies within
 *                    border_work of work_max or border_dq of dq_max
 *                    (`borderline`: the figures cannot resolve it).
 * Fixes: one line per finding, naming the node ("node X holds 72,590
 * triangles directly in one mesh (41% of C_SAM): split it or use
 * --mesh-group 64").
 *
 * Ownership: hs_audit is a plain value (fixed-size lists); h and s are
 * borrowed for the call. Thread-safety: reentrant. Complexity: O(n log n)
 * for the duplicate search (a sort of 16-byte keys), O(nodes + n)
 * otherwise, plus the two builds over about build_n triangles; memory
 * 20 bytes per triangle and 32 per node while it runs, plus the sample. */
#ifndef HS_AUDIT_H
#define HS_AUDIT_H

#include <stdio.h>

#include "analysis/hier_quality.h"
#include "builders/accel.h"
#include "scenes/hier.h"
#include "scenes/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HS_AUDIT_WORST 10 /* longest worst list */
#define HS_AUDIT_FIXES 10

typedef struct hs_audit_opts {
    const hs_accel_builder *hier; /* from-hierarchy builder; default hier-scan */
    const hs_accel_builder *soup; /* soup builder; default scan */
    hs_accel_params params;       /* both builders' parameters (each reads its own) */
    uint64_t build_n;             /* above this many triangles, build over a sample of
                                     about as many (default 250000); 0: no build */
    unsigned worst;               /* entries per worst list, <= HS_AUDIT_WORST (default 5) */
    double dq_max;                /* default 0.01 */
    double work_max;              /* default 0.95 */
    double q_margin;              /* default 0.02 */
    double flat_max;              /* default 0.5 */
    double border_work;           /* default 0.03 */
    double border_dq;             /* default 0.002 */
    unsigned mesh_group;          /* K suggested in fixes (default 64) */
    int progress;                 /* step meter on stderr (scenes/progress.h) */
} hs_audit_opts;

void hs_audit_opts_default(hs_audit_opts *o);

typedef struct hs_audit_node {
    uint32_t node; /* hierarchy index */
    double value;  /* what the list ranks by */
    uint32_t fanout, nchildren, ndirect, nprims, depth;
    uint8_t kind;      /* enum hs_hnode_kind */
    double self_share; /* own share of the hierarchy's C_SAM */
    double sub_share;  /* its subtree's share */
    double overlap;    /* sum child SA / own SA (0 without 2 child nodes) */
    char name[96];
    char path[320];
    char note[200]; /* overlap: largest child; mesh: what --mesh-group makes of it */
} hs_audit_node;

typedef struct hs_audit_build {
    const char *builder; /* registry name */
    double c_sam, q, seconds;
    uint64_t work, nodes, fallbacks, cut_max;
} hs_audit_build;

typedef struct hs_audit {
    uint32_t n, nodes, inner, depth_max, fanout_max;
    hs_hier_cost cost; /* C_SAM, q (F = F_I), q_binary (F = 2) */
    double q_one_leaf; /* binary q of one leaf over n */
    double fanout_mean;
    uint64_t fanout_hist[HS_HIER_HIST];                 /* as hs_hier_stats */
    uint32_t chain_nodes;                               /* inner nodes of fanout 1 */
    uint32_t chain_max;                                 /* longest run of them */
    uint32_t chain_node;                                /* the bottom of that run */
    uint32_t overlap_nodes;                             /* nodes with >= 2 child nodes */
    double overlap_max, overlap_mean, overlap_weighted; /* weighted by P(node) */
    uint32_t degenerate, non_finite;
    uint64_t duplicates; /* triangles equal to an earlier one */
    uint32_t dup_node;   /* node holding most of them directly (HS_NONE: none) */
    uint64_t dup_node_count;
    uint32_t degen_node; /* node holding most zero-area triangles */
    uint64_t degen_node_count;
    uint32_t flat_node; /* largest fanout over n: the flattest node */
    double flat_share;
    unsigned nworst;
    hs_audit_node by_cost[HS_AUDIT_WORST], by_fanout[HS_AUDIT_WORST], by_overlap[HS_AUDIT_WORST];
    /* measured build */
    int built;
    uint32_t build_tris;        /* triangles built over */
    uint32_t build_node_stride; /* the sample's strides (1, 1: all) */
    uint32_t build_stride;
    hs_audit_build hier, soup;
    double work_ratio, c_sam_ratio, dq;
    /* verdict */
    int predicted_good, measured_good, good, agree;
    int borderline; /* measured within border_work / border_dq of a limit */
    char reason[512];
    unsigned nfix;
    char fix[HS_AUDIT_FIXES][600];
    double seconds, seconds_build;
    hs_audit_opts opts;
} hs_audit;

/* Audits h (s names the nodes; may be NULL). HS_ERR_INPUT for a hierarchy
 * of fewer than 2 triangles or bad options, the builders' errors,
 * HS_ERR_NOMEM. */
hs_status hs_audit_run(const hs_audit_opts *o, const hs_hier *h, const hs_scene *s, hs_audit *out,
                       hs_err *err);

/* A thinned copy of h: of the nodes holding triangles directly, every
 * node_stride-th in index order (the first included), and of each such
 * node's direct triangles every tri_stride-th (its first included). Nodes
 * that keep a triangle are kept in order, boxes recomputed: a valid hs_hier
 * (hs_hier_validate) that the caller frees with hs_hier_free. Strides
 * 1, 1 copy h. HS_ERR_NOMEM. O(n + nodes) time, 4 bytes per triangle. */
hs_status hs_audit_sample(const hs_hier *h, uint32_t node_stride, uint32_t tri_stride,
                          hs_hier **out, hs_err *err);

/* The report for people (a table per section), and one JSON object on one
 * line (no trailing newline; "input" names the scene). */
void hs_audit_print(const hs_audit *a, const char *input, FILE *f);
void hs_audit_json(const hs_audit *a, const char *input, FILE *f);

#ifdef __cplusplus
}
#endif
#endif
