/* builders/kd_cut.h: what the cut-based k-d methods share (`hier`,
 * `hier-scan`: kd_hier.c; `scan`: kd_scan.c): the per-node state (a cut of
 * weighted elements stored as its events), the context, the reads of the
 * hierarchy, and the phases of a node that do not refine (evaluate, make
 * a leaf, make the children: kd_cut.c). Private to those files.
 *
 * A cut element is an id (primitive p is id p, hierarchy node i is id
 * n + i) weighted by the primitives below it, stored only as its
 * start/end/planar events on the three axes (sah_eval.h), at its own
 * bounds. The cut's hierarchy nodes are also listed, in index order.
 * Ownership: states come from the context's pool and go back to it;
 * hs__cut_fini frees the context. Thread-safety: decide() calls never
 * overlap (the driver serialises them) and share the context's buffers. */
#ifndef HS_KD_CUT_H
#define HS_KD_CUT_H

#include <stdlib.h>

#include "build_record.h"
#include "kd_build.h"
#include "kd_hier.h"
#include "pool.h"
#include "sah_eval.h"

/* ==== states ============================================================ */

typedef struct hstate {
    uint64_t wsum;   /* total weight of the cut */
    uint32_t nel;    /* cut elements x */
    uint32_t nnode;  /* of which hierarchy nodes */
    uint32_t cnt[3]; /* events per axis */
    uint16_t sorted; /* events sorted by position */
    uint8_t dug;     /* deep cut inherited from a section-9 allowance */
    uint8_t net;     /* below a safety-net split: a cut of primitives only */
    uint8_t stall;   /* peeling splits in a row above (kd_hier.c's stall rule) */
    uint32_t cls;    /* hs_pool class */
    uint32_t rec;    /* the build record's key of this node (build_record.h) */
    /* then: uint32_t nodes[node_slots(nnode)];
     *       hs_sah_event ev[cnt[0] + 1], [cnt[1] + 1], [cnt[2] + 1]
     * (one slack slot per list for the branch-free splice) */
} hstate;

static inline size_t node_slots(uint32_t nnode) { return ((size_t)nnode + 2) & ~(size_t)1; }
static inline uint32_t *st_nodes(hstate *s) { return (uint32_t *)(s + 1); }
static inline hs_sah_event *st_ev(hstate *s, int k) {
    hs_sah_event *e = (hs_sah_event *)(st_nodes(s) + node_slots(s->nnode));
    for (int j = 0; j < k; j++) e += (size_t)s->cnt[j] + 1;
    return e;
}

static inline hstate *state_new(hs_pool *p, uint32_t nnode, const size_t cnt[3]) {
    size_t bytes = sizeof(hstate) + node_slots(nnode) * sizeof(uint32_t) +
                   (cnt[0] + cnt[1] + cnt[2] + 3) * sizeof(hs_sah_event);
    uint32_t cls;
    hstate *s = hs_pool_get(p, bytes, &cls);
    if (!s) return NULL;
    memset(s, 0, sizeof *s);
    s->nnode = nnode;
    for (int k = 0; k < 3; k++) s->cnt[k] = (uint32_t)cnt[k];
    s->cls = cls;
    return s;
}

static inline void state_free(hs_pool *p, hstate *s) {
    if (s) hs_pool_put(p, s, s->cls);
}

/* A cut being worked on: points into a state or into the context. */
typedef struct cutv {
    uint64_t wsum;
    uint32_t nel, nnode;
    int sorted;
    uint32_t *nodes;
    hs_sah_event *ev[3];
    size_t cnt[3];
} cutv;

static inline cutv view_of(hstate *s) {
    cutv v;
    v.wsum = s->wsum;
    v.nel = s->nel;
    v.nnode = s->nnode;
    v.sorted = s->sorted;
    v.nodes = st_nodes(s);
    for (int k = 0; k < 3; k++) {
        v.ev[k] = st_ev(s, k);
        v.cnt[k] = s->cnt[k];
    }
    return v;
}

/* ==== context =========================================================== */

typedef struct vbuf {
    void *p;
    size_t cap; /* bytes */
} vbuf;

static inline void *vgrow(vbuf *b, size_t bytes) {
    if (bytes <= b->cap) return b->p;
    size_t nc = b->cap ? b->cap : 4096;
    while (nc < bytes) nc *= 2;
    void *p = hs_tryrealloc(b->p, nc);
    if (!p) return NULL;
    b->p = p;
    b->cap = nc;
    return p;
}

/* Element classes (cls[id]): side after the split in bits 0-1, "refined
 * away" in bit 2 (during one refinement only), flat axes in bits 3-5 (fixed
 * per element: they give the children's list sizes). */
enum { C_L = 1, C_R = 2, C_B = 3, C_SIDE = 3, C_DEAD = 4, C_FLAT_SHIFT = 3 };

/* Output buffers of one refinement slot (0: the node's cut, 1: allowance,
 * 2: safety net). */
typedef struct slot {
    vbuf nodes, ev[3];
} slot;

typedef struct hctx {
    hs_kd_tree *t;
    const hs_hier *h;
    uint32_t n; /* primitives: ids below n */
    int scan;
    int soup; /* the `scan` method: a cut of every primitive, no nodes */
    size_t a, samples2, fi, allow;
    uint64_t net_min; /* safety net: leaves above this weight (0: off) */
    hs_sah sah;
    hs_sah_rules rules; /* the build's evaluation options */
    hs_sah_scratch *scr;
    uint8_t *cls;    /* n + nnodes element classes */
    uint32_t *wnode; /* nnodes: nprims of the nodes that entered a cut */
    slot sl[3];
    vbuf work, heap, evnew[3], evtmp, refs, stk;
    hs_kd_hier_audit *audit;
    const hs_build_record *rec; /* NULL, or the build record */
    uint32_t rec_next;          /* its last key given out */
    int resort;
    hs_pool pool;
    /* pack[side][cls]: events per axis (16 bits each) and the element
     * (bits 48..63) that an element of class cls adds below (0) or above
     * (1) */
    uint64_t pack[2][64];
} hctx;

/* Weights of a cut's ids; a cut of primitives only takes the fast path. */
static inline hs_sah_weights weights(const hctx *x, const cutv *cv) {
    hs_sah_weights w = {x->n, cv->nnode ? x->wnode : NULL};
    return w;
}

/* ==== reads of the hierarchy (the only ones the method makes) ========== */

static inline const hs_hnode *rd_node(hctx *x, uint32_t i) {
    if (x->rec) x->rec->read_node(x->rec->ctx, i);
    if (x->audit) {
        x->audit->nodes_read++;
        if (x->audit->node_read) x->audit->node_read[i] = 1;
    }
    return &x->h->nodes[i];
}

static inline hs_aabb rd_tri(hctx *x, uint32_t p, hs_counters *c) {
    HS_COUNT(c, prims_touched, 1);
    if (x->rec) x->rec->read_prim(x->rec->ctx, p);
    if (x->audit) {
        x->audit->prims_read++;
        if (x->audit->prim_read) x->audit->prim_read[p] = 1;
    }
    return hs_tri_bounds(&x->h->tris[p]);
}

static inline void mark_refined(hctx *x, uint32_t i, hs_counters *c) {
    HS_COUNT(c, refinements, 1);
    if (x->rec) x->rec->refine(x->rec->ctx, i);
    if (x->audit && x->audit->node_refined) x->audit->node_refined[i] = 1;
}

static inline unsigned flat_bits(const hs_aabb *b) {
    return (unsigned)(b->lo.x == b->hi.x) | (unsigned)(b->lo.y == b->hi.y) << 1 |
           (unsigned)(b->lo.z == b->hi.z) << 2;
}

/* Whether an element with bounds b belongs in voxel v: on every axis it
 * reaches into v's interior, or it is flat there and lies in v's closed
 * extent. This is the rule the split itself applies (an element that only
 * touches the plane from one side goes to that side alone), so refinement
 * does not bring back what a split left out. A flat element on a face is
 * kept on both sides: which side a split above gave it is not known here
 * (it was inside a node then). */
static inline int belongs(const hs_aabb *b, const hs_aabb *v) {
    for (int k = 0; k < 3; k++) {
        float lo = hs_vget(b->lo, k), hi = hs_vget(b->hi, k);
        float vl = hs_vget(v->lo, k), vh = hs_vget(v->hi, k);
        if (lo == hi ? (lo < vl || lo > vh) : !(lo < vh && hi > vl)) return 0;
    }
    return 1;
}

/* An element enters a cut: its class and events (to evnew[k] at *ne). */
static inline void enter(hctx *x, uint32_t id, const hs_aabb *b, hs_sah_event *ev[3],
                         size_t ne[3]) {
    x->cls[id] = (uint8_t)(flat_bits(b) << C_FLAT_SHIFT);
    for (int k = 0; k < 3; k++) ne[k] = (size_t)(hs_sah_emit(ev[k] + ne[k], b, k, id) - ev[k]);
}

static inline int cmp_u32(const void *a, const void *b) {
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : x > y;
}

/* A context for tree t with ncls element classes (n + nnodes, or n + 1 for
 * the soup scan) and, when nw > 0, nw node weights; the build's options,
 * SAH and sample count filled in. NULL on OOM. */
hctx *hs__cut_ctx_new(hs_kd_tree *t, size_t ncls, size_t nw, int scan);
/* The ops' fini and free_state. */
void hs__cut_fini(void *ctx);
void hs__cut_free_state(void *ctx, void *st);

/* The cheapest plane over cut *cv: scanned (hier-scan, scan: unsorted cuts
 * above 2 S elements) or swept (sorting the cut first when it is not). */
hs_status hs__cut_evaluate(hctx *x, cutv *cv, hs_aabb vox, hs_counters *c, hs_split *sp,
                           hs_err *err);
/* A leaf of the cut's primitives and of its nodes expanded down to the
 * primitives in vox; consumes s on success. */
hs_status hs__cut_make_leaf(hctx *x, hstate *s, const cutv *cv, hs_aabb vox, hs_counters *c,
                            hs_kd_decision *out, hs_err *err);
/* The children of a split of cut *cv (dug, net: their flags); consumes s
 * on success. */
hs_status hs__cut_make_children(hctx *x, hstate *s, const cutv *cv, const hs_split *sp, int dug,
                                int net, hs_counters *c, hs_kd_decision *out, hs_err *err);

#endif
