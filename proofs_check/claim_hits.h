/* proofs_check/claim_hits.h: `hiersah check hits`, per-pixel hit files
 * (analysis/hits.h) judged against the exact ray oracle (exact.h).
 *
 * Given the scene and one hits file A (from `hiersah trace --hits-out`, or
 * from another renderer writing the same format, e.g.
 * analysis/bench/embree_hits -o), and optionally a second file B of the
 * same camera and size, the camera's rays are made again bit for bit
 * (builders/view_trace.h hs_camera_ray) and judged exactly:
 *  - every pixel where A and B name different primitives (or one hits and
 *    the other misses), up to max_judge of them in pixel order;
 *  - `sample` further pixels drawn from a seeded generator (all pixels
 *    when sample >= W H).
 * A pixel's record (primitive p or a miss) is, against the exact first
 * hit (the minimal exact t over all triangles, and the set of triangles
 * tied at exactly that t):
 *  - exact: a miss where nothing is hit, or p the lowest index of the tie
 *    set (hiersah's tie rule);
 *  - tie_other: p another member of the tie set (right, but the other
 *    renderer broke the tie differently);
 *  - farther: p is hit, exactly, but farther than the first hit (gap =
 *    its exact t over the minimal one, minus 1: a few ulps on a shared
 *    edge when a float triangle test let the nearer neighbour slip);
 *  - false_hit: p is not hit by the ray at all;
 *  - false_miss: a miss where some triangle is hit.
 * Verdict (claim "hits"): holds when every judged pixel of A is exact or
 * tie_other; fails otherwise; bad_input for files that do not fit the
 * scene (a primitive index past its triangles) or each other (camera or
 * size). B is reported, not judged: put the file to be held to the claim
 * first.
 * What it cannot show: pixels that were not judged (the sample is
 * random; pixels where A and B agree may both be wrong).
 * Ownership: caller-owned results (hs_claim_hits_free, hs_check_free).
 * Thread-safety: reentrant. Complexity: O(n) per judged ray (the oracle
 * tests every triangle whose box the ray meets) plus O(W H). */
#ifndef HS_CLAIM_HITS_H
#define HS_CLAIM_HITS_H

#include "analysis/hits.h"
#include "proofs_check/verdict.h"
#include "scenes/hier.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HS_CLAIM_HITS_TITLE "every judged pixel's hit is the exact first hit"
#define HS_CLAIM_HITS_SECTION "per-pixel hits (docs/formats.md), exact oracle"

typedef enum hs_hits_verdict {
    HS_HJ_EXACT = 0,
    HS_HJ_TIE_OTHER,
    HS_HJ_FARTHER,
    HS_HJ_FALSE_HIT,
    HS_HJ_FALSE_MISS,
    HS_HJ_COUNT
} hs_hits_verdict;

/* "exact", "tie_other", "farther", "false_hit", "false_miss". */
const char *hs_hits_verdict_key(hs_hits_verdict v);

typedef struct hs_claim_hits_opts {
    uint64_t sample;    /* random pixels judged besides the differing ones */
    uint64_t seed;      /* their generator's seed */
    uint64_t max_judge; /* differing pixels judged at most (pixel order) */
    unsigned list_max;  /* judged pixels listed in detail at most */
} hs_claim_hits_opts;

void hs_claim_hits_opts_default(hs_claim_hits_opts *o); /* 1000, 1, 10000, 20 */

/* One judged pixel as listed. */
typedef struct hs_hits_pixel {
    uint64_t pixel;
    int32_t prim[2]; /* A, B (B: -1 when there is no B) */
    float t[2];
    hs_hits_verdict verdict[2];
    double gap[2];      /* farther: exact t / minimal exact t - 1; else 0 */
    int32_t exact_prim; /* -1: nothing hit */
    uint32_t nties;     /* triangles at the minimal exact t */
    double exact_t;     /* minimal exact t (rounded to double); inf for a miss */
    double edge_dist;   /* the exact first hit's distance to its triangle's boundary */
    int differ;         /* A and B name different primitives */
} hs_hits_pixel;

typedef struct hs_claim_hits {
    uint64_t pixels;                /* W H */
    int have_b;                     /* a second file was given */
    uint64_t differ;                /* pixels where A and B differ */
    uint64_t judged_differ;         /* of them judged (max_judge) */
    uint64_t judged;                /* all judged pixels (differing + sampled, distinct) */
    uint64_t count[2][HS_HJ_COUNT]; /* per file, over the judged pixels */
    double gap_max[2];              /* largest `farther` gap per file */
    hs_hits_pixel *list;            /* the first list_max judged pixels that are not
                                       exact in A or in B, in pixel order */
    size_t nlist;
} hs_claim_hits;

/* Judges a (and b, may be NULL) over h's triangles; fills x and r (claim
 * "hits"; r initialised here). input names the scene for the report.
 * Errors: HS_ERR_INPUT for files that do not fit (r says bad_input),
 * HS_ERR_NOMEM, the oracle's errors. */
hs_status hs_claim_hits_run(const hs_hier *h, const hs_hits *a, const hs_hits *b,
                            const hs_claim_hits_opts *o, const char *input, hs_claim_hits *x,
                            hs_check_result *r, hs_err *err);
void hs_claim_hits_free(hs_claim_hits *x);

#ifdef __cplusplus
}
#endif
#endif
