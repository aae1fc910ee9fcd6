/* tests/testutil.h: small helpers shared by several test suites: FNV-1a
 * hashing, the hash of a whole input hierarchy, and the distance between two
 * floats in floats. Header-only; test use only. */
#ifndef HS_TESTUTIL_H
#define HS_TESTUTIL_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "scenes/hier.h"

/* FNV-1a over n bytes, continuing from h. */
static inline uint64_t tu_fnv(uint64_t h, const void *p, size_t n) {
    const unsigned char *c = p;
    for (size_t i = 0; i < n; i++) h = (h ^ c[i]) * 1099511628211ull;
    return h;
}

/* Hash of everything hs_hier_from_scene produces: the header, every node
 * field by field (float boxes as bit patterns) and every triangle. */
static inline uint64_t tu_hier_hash(const hs_hier *h) {
    uint64_t x = 1469598103934665603ull;
    uint32_t hd[6] = {h->ntris,     h->nnodes,     h->fanout_max,
                      h->depth_max, h->degenerate, h->pruned_empty};
    x = tu_fnv(x, hd, sizeof hd);
    x = tu_fnv(x, &h->bounds, sizeof h->bounds);
    for (uint32_t i = 0; i < h->nnodes; i++) {
        const hs_hnode *n = &h->nodes[i];
        uint32_t f[9] = {n->prim_first, n->nprims, n->ndirect, n->child_first, n->nchildren,
                         n->parent,     n->src,    n->depth,   n->kind};
        x = tu_fnv(x, &n->box, sizeof n->box);
        x = tu_fnv(x, f, sizeof f);
    }
    return tu_fnv(x, h->tris, sizeof(hs_tri) * (size_t)h->ntris);
}

/* Floats from a up to b (a <= b; a zero bound or plane counts as +0): the
 * width the thin-slab rule of builders/sah_eval.h measures, written out
 * with nextafterf. Stops at 1000. */
static inline uint32_t tu_floats_between(float a, float b) {
    if (a == 0.0f) a = 0.0f;
    if (b == 0.0f) b = 0.0f;
    uint32_t k = 0;
    while (k < 1000 && !(a == b && signbit(a) == signbit(b))) {
        a = a == 0.0f && signbit(a) ? 0.0f : nextafterf(a, INFINITY);
        k++;
    }
    return k;
}

#endif
