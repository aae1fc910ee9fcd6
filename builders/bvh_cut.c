/* builders/bvh_cut.c: the `bvh-binned` and `bvh-hier` BVH builders, eager
 * and lazy (see bvh.h for the structure): the cut, the node decision, the
 * eager and lazy drivers; the split choice of step 2 and the partition are
 * in bvh_split.c (shared types: bvh_cut_int.h).
 *
 * Both work on a cut: a set of weighted elements, each a primitive
 * (weight 1) or an input-hierarchy node (weight: the primitives below it),
 * stored as its box. `bvh-binned` starts from every primitive (a soup
 * build, the analogue of Embree's medium-quality binned SAH builder);
 * `bvh-hier` from the hierarchy's root (Hunt, Mark & Fussell 2007, applied
 * to a BVH as its section 2.2 proposes).
 *
 * One node's decision:
 *  1. bvh-hier: refine the cut to at least a elements, FIFO (the node of
 *     smallest index first: the hierarchy is numbered breadth first), as
 *     the k-d hier builder does; x < a + F_I follows (step 3 may grow the
 *     cut past that: cut_max reports it). A cut whose weight is
 *     at most HS_BVH_MAX_LEAF (or at the depth cap) is refined down to its
 *     primitives: a leaf lists primitives.
 *  2. choose the split: each element goes to one side by its centroid (no
 *     duplication). Over at most SMALL elements the exact sweep (elements
 *     sorted by centroid per axis, every boundary costed); above, binning
 *     over the centroid bounds with `bins` bins per axis (samples
 *     parameter, default 32), the SAH of each bin boundary from the bins'
 *     boxes and weights. Cost: C_I + K_I (A_L W_L + A_R W_R) / A, A the
 *     node's box, A_L, A_R the boxes of the elements on each side. Nodes of
 *     at least REFINE_MIN (4096) elements get a second binning pass over
 *     the two bins beside the chosen boundary (refine_split).
 *  3. bvh-hier, straddlers: a cut node whose box crosses the chosen
 *     plane (on the split axis) by more than HS_BVH_STRADDLE (1/8) of the
 *     node's extent on that axis on both sides (min(s - lo, hi - s) > extent/8)
 *     is refined (replaced by its children), and the split is chosen again;
 *     at most STRADDLE_ROUNDS (2) rounds per node. Such a node would
 *     stretch its side's box far across the other side's; a node that
 *     pokes only a little over the plane stays whole. Refinements count
 *     in `refinements`, the cut in cut_max / cut_sum / cut_nodes.
 *  4. leaf when the cut is all primitives, at most HS_BVH_MAX_LEAF of them,
 *     and K_I * N is no more than the split's cost; else partition the
 *     elements in place (Hoare) and recurse. No split (all centroids equal):
 *     refine every cut node; primitives are halved in order.
 * Neither builder reads below the cut: a hierarchy node's record is read
 * when its parent is refined, a triangle when it enters a cut. bvh-hier
 * reports every read, refinement and cut to hs_accel_params.record
 * (build_record.h) for `check cut`: the plain cut of step 1 and, as
 * HS_REC_CUT_STRADDLE, the cut after each straddle round of step 3.
 *
 * The eager build recurses on one buffer: a node's elements are the
 * range [lo, top) at the buffer's end, refinement appends at top, the right
 * child is built first (it is then at the end), then the left. A lazy node
 * keeps its elements in its own state and is decided by the same code on a
 * copy at the buffer's start, so expanding every node gives the eager tree
 * node for node. Capacity n + nnodes elements (a cut never holds a node and
 * its descendants).
 * Counters: prims_touched (triangle bounds read), events (element-axis
 * binnings and sweep reads), candidates, sorted / sort_work (small sweeps),
 * sift (elements partitioned), refinements, cut figures, nodes, leaves,
 * leaf_refs, depth_max.
 * Complexity: bvh-binned O(n log n) (O(m) per node); bvh-hier O(x) per node
 * above the mesh level, then what bvh-binned does inside the refined
 * meshes; lazy: the expanded nodes' share.
 * Needs SSE2 (x86-64). */
#include <emmintrin.h>
#include <stdlib.h>
#include <string.h>

#include "accel_registry.h"
#include "bvh_cut_int.h"

/* ==== elements ========================================================== */

static inline void el_prim(cctx *x, belem *e, uint32_t p, hs_counters *c) {
    hs_aabb b = hs_tri_bounds(&x->h->tris[p]);
    HS_COUNT(c, prims_touched, 1);
    if (x->rec) x->rec->read_prim(x->rec->ctx, p);
    e->lo[0] = b.lo.x;
    e->lo[1] = b.lo.y;
    e->lo[2] = b.lo.z;
    e->hi[0] = b.hi.x;
    e->hi[1] = b.hi.y;
    e->hi[2] = b.hi.z;
    e->ref = hs_href_prim(p);
    e->w = 1;
}

static inline void el_node(cctx *x, belem *e, uint32_t i) {
    const hs_hnode *nd = &x->h->nodes[i];
    if (x->rec) x->rec->read_node(x->rec->ctx, i);
    e->lo[0] = nd->box.lo.x;
    e->lo[1] = nd->box.lo.y;
    e->lo[2] = nd->box.lo.z;
    e->hi[0] = nd->box.hi.x;
    e->hi[1] = nd->box.hi.y;
    e->hi[2] = nd->box.hi.z;
    e->ref = i;
    e->w = nd->nprims;
}

/* Replaces node element buf[i] by its children (the first in place, the
 * others at *top); returns how many node elements that adds (may be < 0). */
static long refine(cctx *x, size_t i, size_t *top, hs_counters *c) {
    const hs_hnode *nd = &x->h->nodes[x->buf[i].ref];
    HS_COUNT(c, refinements, 1);
    if (x->rec) x->rec->refine(x->rec->ctx, x->buf[i].ref);
    size_t slot = i;
    int first = 1;
    for (uint32_t k = 0; k < nd->ndirect; k++) {
        belem *e = first ? &x->buf[slot] : &x->buf[(*top)++];
        el_prim(x, e, nd->prim_first + k, c);
        first = 0;
    }
    for (uint32_t k = 0; k < nd->nchildren; k++) {
        belem *e = first ? &x->buf[slot] : &x->buf[(*top)++];
        el_node(x, e, nd->child_first + k);
        first = 0;
    }
    return (long)nd->nchildren - 1;
}

/* Refines node elements of [lo, top) until none is left. */
static void refine_all(cctx *x, size_t lo, size_t *top, hs_counters *c) {
    for (size_t i = lo; i < *top; i++)
        while (is_node(&x->buf[i])) refine(x, i, top, c);
}

/* ==== the build record ================================================== */

/* The hierarchy nodes of [lo, top) into x->ids; returns how many. */
static uint32_t cut_ids(cctx *x, size_t lo, size_t top) {
    uint32_t n = 0;
    for (size_t i = lo; i < top; i++)
        if (is_node(&x->buf[i])) x->ids[n++] = x->buf[i].ref;
    return n;
}

static void rec_begin(cctx *x, uint32_t key, size_t lo, size_t top) {
    if (!x->rec) return;
    uint32_t n = cut_ids(x, lo, top);
    x->rec->begin(x->rec->ctx, key, x->ids, n, (uint32_t)(top - lo));
}

static void rec_cut(cctx *x, int kind, size_t lo, size_t top) {
    if (!x->rec) return;
    uint32_t n = cut_ids(x, lo, top);
    x->rec->cut(x->rec->ctx, kind, (uint32_t)(top - lo), x->ids, n);
}

/* A decided node's end: leaf, or two children with fresh keys kl, kr. */
static void rec_end(cctx *x, int leaf, uint32_t *kl, uint32_t *kr) {
    if (!leaf) {
        *kl = ++x->next_key;
        *kr = ++x->next_key;
    }
    if (!x->rec) return;
    if (!leaf) {
        x->rec->child(x->rec->ctx, *kl);
        x->rec->child(x->rec->ctx, *kr);
    }
    x->rec->end(x->rec->ctx, leaf);
}

/* ==== summaries ========================================================= */

/* Summary and box of [lo, top). */
static void summarize(const cctx *x, size_t lo, size_t top, cinfo *ci, hs_aabb *box) {
    const belem *e = x->buf;
    __m128 cmin = _mm_set1_ps(HUGE_VALF), cmax = _mm_set1_ps(-HUGE_VALF);
    __m128 bl = cmin, bh = cmax;
    uint64_t w = 0, nn = 0;
    for (size_t i = lo; i < top; i++) {
        __m128 l = _mm_load_ps(e[i].lo), h = _mm_load_ps(e[i].hi), cc = _mm_add_ps(l, h);
        cmin = _mm_min_ps(cmin, cc);
        cmax = _mm_max_ps(cmax, cc);
        bl = _mm_min_ps(bl, l);
        bh = _mm_max_ps(bh, h);
        w += e[i].w;
        nn += is_node(&e[i]);
    }
    ci->cmin = cmin;
    ci->cmax = cmax;
    ci->wsum = w;
    ci->nnode = nn;
    if (box) *box = box4(bl, bh);
}

/* ==== straddlers (the split choice: bvh_split.c) ========================= */

/* Refines the node elements of [lo, top) that straddle the plane by more
 * than HS_BVH_STRADDLE of the node's extent on both sides; returns how
 * many it refined. */
static size_t refine_straddlers(cctx *x, size_t lo, size_t *top, const csplit *sp, hs_aabb box,
                                hs_counters *c) {
    int k = sp->axis;
    float ext = hs_vget(box.hi, k) - hs_vget(box.lo, k), s = sp->plane;
    double lim = HS_BVH_STRADDLE * ext;
    size_t end = *top, done = 0;
    for (size_t i = lo; i < end; i++) {
        belem *e = &x->buf[i];
        if (!is_node(e)) continue;
        if ((double)s - e->lo[k] > lim && (double)e->hi[k] - s > lim) {
            refine(x, i, top, c);
            done++;
        }
    }
    return done;
}

/* ==== one node ========================================================== */

/* ci: the summary of [lo, top) (updated here when refinement changes
 * the cut); d gets the children's. */
static hs_status decide(cctx *x, size_t lo, size_t top, hs_aabb box, unsigned depth, cinfo *ci,
                        hs_counters *c, cdec *d) {
    d->leaf = 0;
    if (x->hier) {
        int changed = 0;
        while (top - lo < x->target && ci->nnode) {
            size_t best = SIZE_MAX;
            for (size_t i = lo; i < top; i++)
                if (is_node(&x->buf[i]) && (best == SIZE_MAX || x->buf[i].ref < x->buf[best].ref))
                    best = i;
            ci->nnode = (uint64_t)((long)ci->nnode + refine(x, best, &top, c));
            changed = 1;
        }
        rec_cut(x, HS_REC_CUT_PLAIN, lo, top);
        if (ci->nnode && (ci->wsum <= HS_BVH_MAX_LEAF || depth >= x->t->max_depth)) {
            refine_all(x, lo, &top, c);
            changed = 1;
        }
        if (changed) summarize(x, lo, top, ci, NULL);
        HS_COUNT_MAX(c, cut_max, top - lo);
        HS_COUNT(c, cut_sum, top - lo);
        HS_COUNT(c, cut_nodes, 1);
    }
    d->top = top;
    if (top - lo <= 1 || depth >= x->t->max_depth) {
        if (ci->nnode) refine_all(x, lo, &top, c);
        d->top = top;
        d->leaf = 1;
        return HS_OK;
    }
    double area = hs_aabb_area(box);
    csplit sp;
    memset(&sp, 0, sizeof sp);
    for (int round = 0;; round++) {
        if (!hs__bvhc_choose(x, lo, top, ci, area, &sp, c)) {
            if (ci->nnode) {
                refine_all(x, lo, &top, c);
                summarize(x, lo, top, ci, NULL);
                continue;
            }
            d->top = top;
            if (top - lo <= HS_BVH_MAX_LEAF) {
                d->leaf = 1;
                return HS_OK;
            }
            /* Every centroid equal: halves, in order. */
            d->axis = 0;
            d->mid = lo + (top - lo) / 2;
            HS_COUNT(c, sift, top - lo);
            summarize(x, lo, d->mid, &d->ci[0], &d->lbox);
            summarize(x, d->mid, top, &d->ci[1], &d->rbox);
            return HS_OK;
        }
        if (ci->nnode && round < STRADDLE_ROUNDS) {
            size_t r = refine_straddlers(x, lo, &top, &sp, box, c);
            if (r) {
                rec_cut(x, HS_REC_CUT_STRADDLE, lo, top);
                summarize(x, lo, top, ci, NULL);
                continue;
            }
        }
        break;
    }
    d->top = top;
    if (!ci->nnode && top - lo <= HS_BVH_MAX_LEAF &&
        hs_sah_leaf(&x->sah, (double)ci->wsum) <= sp.cost) {
        d->leaf = 1;
        return HS_OK;
    }
    d->axis = sp.axis;
    HS_COUNT(c, sift, top - lo);
    if (sp.exact) {
        hs__bvhc_order_exact(x, lo, top, sp.axis);
        d->mid = lo + sp.rank;
        summarize(x, lo, d->mid, &d->ci[0], &d->lbox);
        summarize(x, d->mid, top, &d->ci[1], &d->rbox);
    } else {
        d->mid = hs__bvhc_partition_binned(x, lo, top, &sp, &d->ci[0], &d->ci[1]);
        d->lbox = sp.lbox;
        d->rbox = sp.rbox;
    }
    return HS_OK;
}

static hs_status make_leaf(cctx *x, hs_bvh_node *n, size_t lo, size_t top, unsigned depth,
                           hs_counters *c, hs_err *err) {
    size_t m = top - lo;
    if (m > x->refs_cap) {
        uint32_t *r = hs_tryrealloc(x->refs, m * sizeof *r);
        if (!r) return hs_fail(err, HS_ERR_NOMEM, "out of memory (BVH leaf)");
        x->refs = r;
        x->refs_cap = m;
    }
    for (size_t i = 0; i < m; i++) x->refs[i] = hs_href_index(x->buf[lo + i].ref);
    return hs__bvh_leaf(x->t, n, x->refs, (uint32_t)m, depth, c, err);
}

/* A lazy node's state: its elements and their summary. */
typedef struct lstate {
    cinfo ci;
    uint64_t m;
    uint32_t key, pad; /* the build record's key of the node */
    belem e[];
} lstate;

/* ==== eager ============================================================= */

static hs_status build_rec(cctx *x, hs_bvh_node *n, uint32_t key, size_t lo, size_t top,
                           unsigned depth, cinfo *ci, hs_counters *c, hs_err *err) {
    cdec d;
    rec_begin(x, key, lo, top);
    hs_status st = decide(x, lo, top, n->box, depth, ci, c, &d);
    if (st != HS_OK) return st;
    uint32_t kl = 0, kr = 0;
    rec_end(x, d.leaf, &kl, &kr);
    if (d.leaf) return make_leaf(x, n, lo, d.top, depth, c, err);
    hs_bvh_node *ch = hs__bvh_pair(x->t);
    if (!ch) return hs_fail(err, HS_ERR_NOMEM, "out of memory (BVH nodes)");
    memset(ch, 0, 2 * sizeof *ch);
    ch[0].box = d.lbox;
    ch[1].box = d.rbox;
    ch[0].kind = ch[1].kind = HS_BVH_LEAF;
    hs__bvh_inner(x->t, n, d.axis, ch, depth, c);
    st = build_rec(x, &ch[1], kr, d.mid, d.top, depth + 1, &d.ci[1], c, err);
    if (st != HS_OK) return st;
    return build_rec(x, &ch[0], kl, lo, d.mid, depth + 1, &d.ci[0], c, err);
}

/* ==== lazy ============================================================== */

static lstate *state_new(const belem *e, size_t m, const cinfo *ci, uint32_t key) {
    lstate *s = hs_trymalloc(sizeof *s + m * sizeof *e);
    if (!s) return NULL;
    s->ci = *ci;
    s->m = m;
    s->key = key;
    s->pad = 0;
    memcpy(s->e, e, m * sizeof *e);
    return s;
}

static void lazy_free_state(void *ctx, void *state) {
    (void)ctx;
    free(state);
}

static void ctx_free(cctx *x) {
    if (!x) return;
    free(x->buf);
    free(x->refs);
    free(x->ids);
    free(x);
}

static void lazy_fini(void *ctx) { ctx_free(ctx); }

static hs_status lazy_expand(void *ctx, hs_bvh_node *n, hs_counters *c, hs_err *err) {
    cctx *x = ctx;
    const lstate *s = n->p.state;
    unsigned depth = n->count;
    memcpy(x->buf, s->e, s->m * sizeof *s->e);
    cdec d;
    cinfo ci = s->ci;
    rec_begin(x, s->key, 0, s->m);
    hs_status st = decide(x, 0, s->m, n->box, depth, &ci, c, &d);
    if (st != HS_OK) return st;
    uint32_t kl = 0, kr = 0;
    rec_end(x, d.leaf, &kl, &kr);
    if (d.leaf) return make_leaf(x, n, 0, d.top, depth, c, err);
    hs_bvh_node *ch = hs__bvh_pair(x->t);
    lstate *ls = ch ? state_new(x->buf, d.mid, &d.ci[0], kl) : NULL;
    lstate *rs = ls ? state_new(x->buf + d.mid, d.top - d.mid, &d.ci[1], kr) : NULL;
    if (!rs) {
        free(ls);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (expanding a BVH node)");
    }
    memset(ch, 0, 2 * sizeof *ch);
    ch[0].box = d.lbox;
    ch[1].box = d.rbox;
    hs__bvh_unbuilt(x->t, &ch[0], ls, depth + 1);
    hs__bvh_unbuilt(x->t, &ch[1], rs, depth + 1);
    hs__bvh_inner(x->t, n, d.axis, ch, depth, c);
    return HS_OK;
}

static const hs_bvh_lazy_ops lazy_ops = {lazy_expand, lazy_free_state, lazy_fini};

/* ==== the builders ====================================================== */

typedef struct cut_impl {
    int hier;
} cut_impl;

static void cut_defaults(const hs_accel_builder *b, hs_accel_params *p) {
    const cut_impl *im = b->impl;
    p->max_depth = 0;
    p->samples = 32;
    p->a = im->hier ? 16 : 0;
    p->order = HS_ACCEL_ORDER_FIFO;
}

static hs_status cut_build(const hs_accel_builder *b, const hs_hier *h, const hs_accel_params *pin,
                           hs_counters *c, hs_accel **out, hs_err *err) {
    const cut_impl *im = b->impl;
    hs_accel_params p = *pin;
    *out = NULL;
    hs_status st = hs__bvh_check_params(b, h, &p, err);
    if (st != HS_OK) return st;
    if (p.samples < 2 || p.samples > MAX_BINS)
        return hs_fail(err, HS_ERR_INPUT, "%s: %u bins (--samples): 2..%d", b->name, p.samples,
                       MAX_BINS);
    if (im->hier && p.a < 1) return hs_fail(err, HS_ERR_INPUT, "%s: a must be >= 1", b->name);
    if (im->hier && p.order != HS_ACCEL_ORDER_FIFO)
        return hs_fail(err, HS_ERR_INPUT, "%s: only the fifo refinement order is implemented",
                       b->name);
    double t0 = hs_now();
    hs_bvh *t = hs__bvh_new(h, p.max_depth);
    cctx *x = calloc(1, sizeof *x);
    size_t cap = (size_t)h->ntris + h->nnodes + 2;
    if (x) x->buf = hs_trymalloc(cap * sizeof *x->buf);
    if (!t || !x || !x->buf) {
        hs__bvh_free(t);
        ctx_free(x);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (%s)", b->name);
    }
    x->t = t;
    x->h = h;
    x->hier = im->hier;
    x->a = p.a;
    x->bins = p.samples;
    x->sah = p.sah;
    x->cap = cap;
    x->target = p.a;
    if (im->hier && p.record) {
        x->rec = p.record;
        x->ids = hs_trymalloc(((size_t)h->nnodes + 1) * sizeof *x->ids);
        if (!x->ids) {
            hs__bvh_free(t);
            ctx_free(x);
            return hs_fail(err, HS_ERR_NOMEM, "out of memory (%s)", b->name);
        }
        if (p.record->overshoot) x->target = (size_t)p.a + h->fanout_max + p.record->overshoot;
    }
    size_t m0;
    if (im->hier && h->nnodes && h->ntris) { /* (empty scene: no element, one empty leaf) */
        el_node(x, &x->buf[0], 0);
        m0 = 1;
    } else {
        for (uint32_t i = 0; i < h->ntris; i++) el_prim(x, &x->buf[i], i, c);
        m0 = h->ntris;
    }
    cinfo ci;
    summarize(x, 0, m0, &ci, NULL);
    if (p.lazy) {
        lstate *s = state_new(x->buf, m0, &ci, 0);
        if (!s) {
            hs__bvh_free(t);
            ctx_free(x);
            return hs_fail(err, HS_ERR_NOMEM, "out of memory (%s)", b->name);
        }
        t->lazy = &lazy_ops;
        t->ctx = x;
        hs__bvh_unbuilt(t, &t->root, s, 0);
    } else {
        st = build_rec(x, &t->root, 0, 0, m0, 0, &ci, c, err);
        ctx_free(x);
        if (st != HS_OK) {
            hs__bvh_free(t);
            return st;
        }
    }
    t->build_seconds = hs_now() - t0;
    return hs__bvh_accel(t, b, &p, out, err);
}

static const cut_impl binned_impl = {0}, hier_impl = {1};

const hs_accel_builder hs__bvh_binned_builder = {
    "bvh-binned",
    "bvh",
    "binned SAH over centroid bounds (--samples = bins, default 32)",
    HS__BVH_OPTS_COMMON | HS_AOPT_SAMPLES | HS_AOPT_LAZY,
    0,
    cut_defaults,
    cut_build,
    &binned_impl};

const hs_accel_builder hs__bvh_hier_builder = {
    "bvh-hier",
    "bvh",
    "from the input hierarchy: a cut of >= a nodes, one side by centroid",
    HS__BVH_OPTS_COMMON | HS_AOPT_A | HS_AOPT_SAMPLES | HS_AOPT_LAZY,
    0,
    cut_defaults,
    cut_build,
    &hier_impl};
