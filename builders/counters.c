/* builders/counters.c: combining and printing hs_counters. */
#include "counters.h"

#include <inttypes.h>

/* One table drives add, JSON and print so the three cannot drift apart. */
/* One counter a line; clang-format 14 does not settle on this macro. */
/* clang-format off */
#define SUMS(X) \
    X(nodes) \
    X(leaves) \
    X(candidates) \
    X(events) \
    X(sorted) \
    X(sort_work) \
    X(sift) \
    X(refinements) \
    X(clips) \
    X(prims_touched) \
    X(leaf_refs) \
    X(expansions) \
    X(refits) \
    X(cut_sum) \
    X(cut_nodes) \
    X(cut_over) \
    X(allowance) \
    X(fallbacks) \
    X(rays) \
    X(nodes_visited) \
    X(tris_tested) \
    X(hits)
/* clang-format on */
#define MAXES(X) X(cut_max) X(depth_max) X(node_candidates_max) X(node_sift_max)

void hs_counters_add(hs_counters *a, const hs_counters *b) {
#define ADD(f) a->f += b->f;
#define MAX(f) \
    if (b->f > a->f) a->f = b->f;
    SUMS(ADD)
    MAXES(MAX)
#undef ADD
#undef MAX
}

void hs_counters_json(const hs_counters *c, FILE *f) {
    fprintf(f, "{\"work\":%" PRIu64, hs_counters_work(c));
#define J(x) fprintf(f, ",\"" #x "\":%" PRIu64, c->x);
    SUMS(J)
    MAXES(J)
#undef J
    fputc('}', f);
}

void hs_counters_print(const hs_counters *c, FILE *f, int indent) {
    fprintf(f, "%*s%-20s %" PRIu64 "\n", indent, "", "work", hs_counters_work(c));
#define P(x) \
    if (c->x) fprintf(f, "%*s%-20s %" PRIu64 "\n", indent, "", #x, c->x);
    SUMS(P)
    MAXES(P)
#undef P
}
