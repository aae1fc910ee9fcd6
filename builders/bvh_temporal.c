/* builders/bvh_temporal.c: BVHs of an animation frame made from the
 * previous frame's BVH (hs_accel_params.prev, HS_AOPT_PREV; paper section
 * 9: "build the acceleration structure of a frame from the previous
 * frame's"). The previous structure must be a complete BVH over a
 * hierarchy with the same triangles in the same order (scenes/gen.h
 * hs_gen_frame; positions may differ). Both builders are eager.
 *
 *  bvh-refit     keeps the previous BVH's topology and leaves and
 *                recomputes every box from this frame's triangles, bottom
 *                up: O(n) with no split decision. Its quality drifts as
 *                things move (measured by `hiersah anim`).
 *  bvh-temporal  refits the previous BVH the same way and rebuilds over it
 *                as the input hierarchy: the refitted subtrees that are
 *                still sound and small (at most a primitives, default 64)
 *                are kept whole, everything else is regrouped by a full
 *                SAH over that frontier (see "bvh-temporal" below): O(n)
 *                for the refit plus an SAH build over about n / a
 *                elements where little changed. 100 frames of anim at
 *                100k: 7.5x less work than bvh-binned, C_SAM within 4.5%
 *                (README "anim").
 * Without a previous structure (prev NULL) both build from scratch with
 * bvh-binned (its defaults for bins), so that every registered builder can
 * build any scene; the figures say which happened (refits = 0).
 * Counters: refits (one per node whose box is recomputed) and
 * prims_touched (one per triangle read) for the refit; candidates, events,
 * sorted, sort_work, sift and refinements for the rebuild, as the other
 * builders count them; nodes, leaves and leaf_refs for every node of the
 * result, kept ones included.
 * Ownership and thread-safety as bvh.h; the refitted copy lives only
 * during the build. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "accel_registry.h"
#include "bvh.h"

/* ==== the previous frame =============================================== */

static hs_status check_prev(const hs_accel_builder *b, const hs_hier *h, const hs_accel *prev,
                            hs_err *err) {
    if (strcmp(hs_accel_structure(prev), "bvh") != 0)
        return hs_fail(err, HS_ERR_INPUT, "%s: the previous frame's structure is a %s, not a BVH",
                       b->name, hs_accel_structure(prev));
    if (!hs__bvh_is(prev)) /* a "bvh" of another layout (bvh-instanced's two levels) */
        return hs_fail(err, HS_ERR_INPUT,
                       "%s: the previous frame's BVH was built by %s, whose two-level layout "
                       "is not a BVH %s can refit (use bvh-binned, bvh-hier or bvh-sweep)",
                       b->name, hs_accel_name(prev), b->name);
    if (prev->hier->ntris != h->ntris)
        return hs_fail(err, HS_ERR_INPUT,
                       "%s: the previous frame has %u triangles, this one %u: not one animation",
                       b->name, prev->hier->ntris, h->ntris);
    hs_accel_stats s;
    hs_accel_stats_get(prev, &s);
    if (s.unbuilt)
        return hs_fail(err, HS_ERR_INPUT,
                       "%s: the previous frame's BVH has %llu unbuilt nodes (expand it first)",
                       b->name, (unsigned long long)s.unbuilt);
    return HS_OK;
}

/* Scratch: bvh-binned with b's SAH and depth, presented as b's. */
static hs_status scratch(const hs_accel_builder *b, const hs_hier *h, const hs_accel_params *p,
                         hs_counters *c, hs_accel **out, hs_err *err) {
    const hs_accel_builder *bb = &hs__bvh_binned_builder;
    hs_accel_params q;
    hs_accel_params_default(bb, &q);
    q.sah = p->sah;
    q.max_depth = p->max_depth;
    hs_status st = hs_accel_build(bb, h, &q, c, out, err);
    if (st == HS_OK) {
        (*out)->builder = b;
        (*out)->params.prev = NULL;
    }
    return st;
}

static inline hs_aabb tri_box(const hs_hier *h, uint32_t p, hs_counters *c) {
    HS_COUNT(c, prims_touched, 1);
    return hs_tri_bounds(&h->tris[p]);
}

/* ==== bvh-refit ========================================================= */

/* Copies src's subtree into dst (a node of t) with boxes from t->h. */
static hs_status copy_refit(hs_bvh *t, const hs_bvh_node *src, hs_bvh_node *dst, unsigned depth,
                            hs_counters *c, hs_err *err) {
    uint32_t k = hs_bvh_kind(src);
    HS_COUNT(c, refits, 1);
    if (k == HS_BVH_LEAF) {
        hs_aabb b = hs_aabb_empty();
        for (uint32_t i = 0; i < src->count; i++)
            b = hs_aabb_union(b, tri_box(t->h, src->p.refs[i], c));
        dst->box = b;
        uint32_t stackbuf[HS_BVH_MAX_LEAF], *tmp = stackbuf;
        if (src->count > HS_BVH_MAX_LEAF && !(tmp = malloc(src->count * sizeof *tmp)))
            return hs_fail(err, HS_ERR_NOMEM, "out of memory (BVH leaf)");
        if (src->count) memcpy(tmp, src->p.refs, src->count * sizeof *tmp);
        hs_status st = hs__bvh_leaf(t, dst, tmp, src->count, depth, c, err);
        if (tmp != stackbuf) free(tmp);
        return st;
    }
    if (k > 2) return hs_fail(err, HS_ERR_INTERNAL, "bvh-refit: an unbuilt node in a built BVH");
    hs_bvh_node *ch = hs__bvh_pair(t);
    if (!ch) return hs_fail(err, HS_ERR_NOMEM, "out of memory (BVH nodes)");
    for (int i = 0; i < 2; i++) {
        hs_status st = copy_refit(t, &src->p.child[i], &ch[i], depth + 1, c, err);
        if (st != HS_OK) return st;
    }
    dst->box = hs_aabb_union(ch[0].box, ch[1].box);
    hs__bvh_inner(t, dst, (int)k, ch, depth, c);
    return HS_OK;
}

static void refit_defaults(const hs_accel_builder *b, hs_accel_params *p) {
    (void)b;
    p->max_depth = 0;
}

static hs_status refit_build(const hs_accel_builder *b, const hs_hier *h,
                             const hs_accel_params *pin, hs_counters *c, hs_accel **out,
                             hs_err *err) {
    *out = NULL;
    hs_accel_params p = *pin;
    hs_status st = hs__bvh_check_params(b, h, &p, err);
    if (st != HS_OK) return st;
    if (!p.prev) return scratch(b, h, &p, c, out, err);
    if ((st = check_prev(b, h, p.prev, err)) != HS_OK) return st;
    const hs_bvh *pt = p.prev->impl;
    double t0 = hs_now();
    hs_bvh *t = hs__bvh_new(h, pt->max_depth > p.max_depth ? pt->max_depth : p.max_depth);
    if (!t) return hs_fail(err, HS_ERR_NOMEM, "out of memory (%s)", b->name);
    st = copy_refit(t, &pt->root, &t->root, 0, c, err);
    if (st != HS_OK) {
        hs__bvh_free(t);
        return st;
    }
    /* The root's region is the hierarchy's bounds (bvh.h); the refitted
     * box lies inside them (the same triangles). */
    t->root.box = h->bounds;
    t->build_seconds = hs_now() - t0;
    p.prev = NULL;
    return hs__bvh_accel(t, b, &p, out, err);
}

/* ==== bvh-temporal ====================================================== */

/* The previous BVH is first refitted into a private copy (rtree: node
 * pairs in one block, with per-node figures beside them). An inner node of
 * a tree this builder makes keeps, in its count field (unused for inner
 * nodes, bvh.h), the float bits of its box's area when it was made (by a
 * split decision); a node that carries none (0: made by another builder)
 * takes its first refitted area as its reference. A refitted subtree is
 * sound when no inner node's area grew past reference (1 + TMP_DRIFT):
 * parts that drift apart, and rotation, which loosens axis-aligned boxes
 * that were tight, grow areas; translation does not. Kept nodes keep their
 * reference, so the bound holds against the split each node was made with,
 * not against last frame's.
 * The build then takes a frontier of elements, top down: a sound subtree
 * of at most a primitives (the a parameter, default TMP_REUSE_DEFAULT) is
 * one element, kept whole; an unsound one is descended, and where that
 * reaches a leaf, the leaf's primitives become elements of their own (they
 * are regrouped). Over the elements a full SAH build runs (exact sweep
 * over centroids on three axes at every node), as a soup build does over
 * primitives; a node of one element is that element (its subtree copied);
 * a node of at most HS_BVH_MAX_LEAF primitives becomes a leaf when no split
 * beats it. Work: the refit (O(n)) plus the SAH build over the elements,
 * whose number is about n / a where little changed and grows where the
 * motion spoiled the previous tree. */
#define TMP_REUSE_DEFAULT 64
#define TMP_DRIFT 0.1f /* allowed growth of a kept node's area */

typedef struct rtree {
    hs_bvh_node *n; /* n[0] the root, then child pairs */
    uint32_t *w;    /* primitives below */
    float *ref;     /* inner: the reference rho */
    uint8_t *ok;    /* the subtree is sound */
    size_t used, cap;
} rtree;

static inline size_t ridx(const rtree *r, const hs_bvh_node *n) { return (size_t)(n - r->n); }

/* Refits src (the previous tree) into r at index i. */
static hs_status refit_mark(const hs_hier *h, rtree *r, const hs_bvh_node *src, size_t i,
                            hs_counters *c, hs_err *err) {
    uint32_t k = hs_bvh_kind(src);
    hs_bvh_node *d = &r->n[i];
    HS_COUNT(c, refits, 1);
    if (k == HS_BVH_LEAF) {
        hs_aabb b = hs_aabb_empty();
        for (uint32_t j = 0; j < src->count; j++)
            b = hs_aabb_union(b, tri_box(h, src->p.refs[j], c));
        d->box = b;
        d->p.refs = src->p.refs; /* the previous tree's, read only */
        d->count = src->count;
        d->kind = HS_BVH_LEAF;
        r->w[i] = src->count;
        r->ok[i] = 1;
        return HS_OK;
    }
    if (k > 2 || r->used + 2 > r->cap)
        return hs_fail(err, HS_ERR_INTERNAL, "bvh-temporal: the previous BVH is malformed");
    size_t ci = r->used;
    r->used += 2;
    d->p.child = &r->n[ci];
    d->kind = k;
    for (int q = 0; q < 2; q++) {
        hs_status st = refit_mark(h, r, &src->p.child[q], ci + (size_t)q, c, err);
        if (st != HS_OK) return st;
    }
    const hs_bvh_node *l = &r->n[ci], *rr = &r->n[ci + 1];
    d->box = hs_aabb_union(l->box, rr->box);
    r->w[i] = r->w[ci] + r->w[ci + 1];
    float area = (float)hs_aabb_area(d->box), ref;
    memcpy(&ref, &src->count, sizeof ref);
    if (!(ref > 0 && ref < 1e30f)) ref = area;
    r->ref[i] = ref;
    r->ok[i] = r->ok[ci] && r->ok[ci + 1] && area <= ref * (1 + TMP_DRIFT);
    d->count = 0;
    return HS_OK;
}

/* An element: a refitted subtree (node) or one primitive (node NULL). */
typedef struct telem {
    hs_aabb box;
    float cen[3];
    uint32_t w, prim;
    const hs_bvh_node *node;
} telem;

typedef struct tctx {
    hs_bvh *t;
    const rtree *r;
    hs_sah sah;
    unsigned max_depth;
    uint32_t reuse;
    telem *el; /* the frontier */
    size_t nel, cap;
    uint32_t *ord; /* 3 sorted orders of the node being decided, reused */
    double *ra;
    size_t ocap;
} tctx;

static hs_status push_el(tctx *x, telem e, hs_err *err) {
    if (x->nel == x->cap) {
        size_t nc = x->cap ? 2 * x->cap : 1024;
        telem *p = realloc(x->el, nc * sizeof *p);
        if (!p) return hs_fail(err, HS_ERR_NOMEM, "out of memory (bvh-temporal elements)");
        x->el = p;
        x->cap = nc;
    }
    for (int k = 0; k < 3; k++) e.cen[k] = hs_vget(e.box.lo, k) + hs_vget(e.box.hi, k);
    x->el[x->nel++] = e;
    return HS_OK;
}

/* The frontier below n (descended because n is unsound or too big). */
static hs_status frontier(tctx *x, const hs_bvh_node *n, int broken, hs_counters *c, hs_err *err) {
    size_t i = ridx(x->r, n);
    uint32_t k = hs_bvh_kind(n);
    if (k == HS_BVH_LEAF) {
        if (!broken || n->count < 2) {
            telem e = {n->box, {0, 0, 0}, n->count, 0, n};
            return push_el(x, e, err);
        }
        /* A leaf under an unsound node: its primitives are regrouped. */
        for (uint32_t j = 0; j < n->count; j++) {
            telem e = {
                hs_tri_bounds(&x->t->h->tris[n->p.refs[j]]), {0, 0, 0}, 1, n->p.refs[j], NULL};
            hs_status st = push_el(x, e, err);
            if (st != HS_OK) return st;
        }
        HS_COUNT(c, prims_touched, n->count);
        return HS_OK;
    }
    if (x->r->ok[i] && x->r->w[i] <= x->reuse) {
        telem e = {n->box, {0, 0, 0}, x->r->w[i], 0, n};
        return push_el(x, e, err);
    }
    HS_COUNT(c, refinements, 1);
    int br = broken || !x->r->ok[i];
    hs_status st = frontier(x, &n->p.child[0], br, c, err);
    return st == HS_OK ? frontier(x, &n->p.child[1], br, c, err) : st;
}

/* Appends the primitives of element e to refs[*m]. */
static void gather_node(const hs_bvh_node *n, uint32_t *refs, uint32_t *m) {
    if (hs_bvh_kind(n) == HS_BVH_LEAF) {
        memcpy(refs + *m, n->p.refs, n->count * sizeof *refs);
        *m += n->count;
        return;
    }
    gather_node(&n->p.child[0], refs, m);
    gather_node(&n->p.child[1], refs, m);
}

/* Copies the refitted subtree n into out (t's arena). */
static hs_status keep(tctx *x, hs_bvh_node *out, const hs_bvh_node *n, hs_err *err) {
    out->box = n->box;
    if (hs_bvh_kind(n) == HS_BVH_LEAF) {
        uint32_t *r = n->count ? hs_arena_alloc(x->t->arena, n->count * sizeof *r) : NULL;
        if (n->count && !r) return hs_fail(err, HS_ERR_NOMEM, "out of memory (BVH leaf)");
        if (n->count) memcpy(r, n->p.refs, n->count * sizeof *r);
        out->p.refs = r;
        out->count = n->count;
        out->kind = HS_BVH_LEAF;
        return HS_OK;
    }
    hs_bvh_node *ch = hs__bvh_pair(x->t);
    if (!ch) return hs_fail(err, HS_ERR_NOMEM, "out of memory (BVH nodes)");
    for (int q = 0; q < 2; q++) {
        hs_status st = keep(x, &ch[q], &n->p.child[q], err);
        if (st != HS_OK) return st;
    }
    float ref = x->r->ref[ridx(x->r, n)];
    memcpy(&out->count, &ref, sizeof ref);
    out->p.child = ch;
    out->kind = hs_bvh_kind(n);
    return HS_OK;
}

/* Sorts idx[0..m) by element centroid on axis k (heap sort; C11 has no
 * qsort_r). */
static void sort_axis(const telem *el, uint32_t *idx, uint32_t m, int k) {
#define KEY(i) (el[idx[i]].cen[k])
    if (m <= 24) {
        for (uint32_t i = 1; i < m; i++) {
            uint32_t v = idx[i], j = i;
            float cv = el[v].cen[k];
            while (j > 0 && KEY(j - 1) > cv) {
                idx[j] = idx[j - 1];
                j--;
            }
            idx[j] = v;
        }
        return;
    }
    for (uint32_t start = m / 2; start-- > 0;)
        for (uint32_t r = start;;) {
            uint32_t ch = 2 * r + 1;
            if (ch >= m) break;
            if (ch + 1 < m && KEY(ch + 1) > KEY(ch)) ch++;
            if (!(KEY(ch) > KEY(r))) break;
            uint32_t t = idx[r];
            idx[r] = idx[ch];
            idx[ch] = t;
            r = ch;
        }
    for (uint32_t end = m; end-- > 1;) {
        uint32_t t = idx[0];
        idx[0] = idx[end];
        idx[end] = t;
        for (uint32_t r = 0;;) {
            uint32_t ch = 2 * r + 1;
            if (ch >= end) break;
            if (ch + 1 < end && KEY(ch + 1) > KEY(ch)) ch++;
            if (!(KEY(ch) > KEY(r))) break;
            uint32_t u = idx[r];
            idx[r] = idx[ch];
            idx[ch] = u;
            r = ch;
        }
    }
#undef KEY
}

/* Node out (its box set, at depth) over elements ids[0..m) (indices into
 * x->el, reordered). */
static hs_status ebuild(tctx *x, hs_bvh_node *out, uint32_t *ids, uint32_t m, unsigned depth,
                        hs_counters *c, hs_err *err) {
    if (m == 1 && x->el[ids[0]].node) return keep(x, out, x->el[ids[0]].node, err);
    uint64_t w = 0;
    for (uint32_t i = 0; i < m; i++) w += x->el[ids[i]].w;
    int bk = -1;
    uint32_t bi = 0;
    double bc = HUGE_VAL, leaf = hs_sah_leaf(&x->sah, (double)w);
    if (m >= 2 && depth < x->max_depth) {
        if ((size_t)m > x->ocap) {
            uint32_t *o = realloc(x->ord, 3 * (size_t)m * sizeof *o);
            double *ra = realloc(x->ra, (size_t)m * sizeof *ra);
            if (o) x->ord = o;
            if (ra) x->ra = ra;
            if (!o || !ra) return hs_fail(err, HS_ERR_NOMEM, "out of memory (bvh-temporal)");
            x->ocap = m;
        }
        double area = hs_aabb_area(out->box);
        for (int k = 0; k < 3; k++) {
            uint32_t *o = x->ord + (size_t)k * m;
            memcpy(o, ids, m * sizeof *o);
            sort_axis(x->el, o, m, k);
            HS_COUNT(c, sorted, m);
            HS_COUNT(c, sort_work, hs_sort_cost(m));
            HS_COUNT(c, events, m);
            hs_aabb rb = hs_aabb_empty();
            double rw = 0;
            for (uint32_t i = m; i-- > 1;) {
                rb = hs_aabb_union(rb, x->el[o[i]].box);
                rw += x->el[o[i]].w;
                x->ra[i] = hs_aabb_area(rb) * rw;
            }
            hs_aabb lb = hs_aabb_empty();
            double lw = 0;
            for (uint32_t i = 1; i < m; i++) {
                lb = hs_aabb_union(lb, x->el[o[i - 1]].box);
                lw += x->el[o[i - 1]].w;
                double cost = area > 0 ? x->sah.c_i +
                                             x->sah.k_i * (hs_aabb_area(lb) * lw + x->ra[i]) / area
                                       : HUGE_VAL;
                HS_COUNT(c, candidates, 1);
                if (cost < bc) {
                    bc = cost;
                    bk = k;
                    bi = i;
                }
            }
        }
    }
    if (bk < 0 || (w <= HS_BVH_MAX_LEAF && leaf <= bc)) {
        uint32_t small[HS_BVH_MAX_LEAF], *refs = small, n = 0;
        if (w > HS_BVH_MAX_LEAF && !(refs = malloc(w * sizeof *refs)))
            return hs_fail(err, HS_ERR_NOMEM, "out of memory (BVH leaf)");
        for (uint32_t i = 0; i < m; i++) {
            const telem *e = &x->el[ids[i]];
            if (e->node)
                gather_node(e->node, refs, &n);
            else
                refs[n++] = e->prim;
        }
        hs_status st = hs__bvh_leaf(x->t, out, refs, n, depth, c, err);
        if (refs != small) free(refs);
        return st;
    }
    /* ids in the chosen axis' order: the two sides are its two runs. */
    memcpy(ids, x->ord + (size_t)bk * m, m * sizeof *ids);
    HS_COUNT(c, sift, m);
    hs_bvh_node *ch = hs__bvh_pair(x->t);
    if (!ch) return hs_fail(err, HS_ERR_NOMEM, "out of memory (BVH nodes)");
    hs_aabb lb = hs_aabb_empty(), rb = hs_aabb_empty();
    for (uint32_t i = 0; i < m; i++) {
        const telem *e = &x->el[ids[i]];
        if (i < bi)
            lb = hs_aabb_union(lb, e->box);
        else
            rb = hs_aabb_union(rb, e->box);
    }
    ch[0].box = lb;
    ch[1].box = rb;
    hs_status st = ebuild(x, &ch[0], ids, bi, depth + 1, c, err);
    if (st == HS_OK) st = ebuild(x, &ch[1], ids + bi, m - bi, depth + 1, c, err);
    if (st != HS_OK) return st;
    hs__bvh_inner(x->t, out, bk, ch, depth, c);
    float ref = (float)hs_aabb_area(out->box);
    memcpy(&out->count, &ref, sizeof ref);
    return HS_OK;
}

/* Final figures by a walk: kept subtrees were copied, not counted. */
static void finish(hs_bvh *t, const hs_bvh_node *n, unsigned depth) {
    if (depth > t->depth_max) t->depth_max = depth;
    t->nodes++;
    if (hs_bvh_kind(n) == HS_BVH_LEAF) {
        t->leaves++;
        t->refs += n->count;
        return;
    }
    finish(t, &n->p.child[0], depth + 1);
    finish(t, &n->p.child[1], depth + 1);
}

static void temporal_defaults(const hs_accel_builder *b, hs_accel_params *p) {
    (void)b;
    p->max_depth = 0;
    p->a = TMP_REUSE_DEFAULT;
}

static hs_status temporal_build(const hs_accel_builder *b, const hs_hier *h,
                                const hs_accel_params *pin, hs_counters *c, hs_accel **out,
                                hs_err *err) {
    *out = NULL;
    hs_accel_params p = *pin;
    hs_status st = hs__bvh_check_params(b, h, &p, err);
    if (st != HS_OK) return st;
    if (p.a < 1) return hs_fail(err, HS_ERR_INPUT, "%s: a must be >= 1", b->name);
    if (p.lazy) return hs_fail(err, HS_ERR_INPUT, "%s: builds eagerly only", b->name);
    if (!p.prev) return scratch(b, h, &p, c, out, err);
    if ((st = check_prev(b, h, p.prev, err)) != HS_OK) return st;
    const hs_bvh *pt = p.prev->impl;
    double t0 = hs_now();
    rtree r;
    memset(&r, 0, sizeof r);
    r.cap = pt->nodes + 1;
    r.n = hs_trycalloc(r.cap, sizeof *r.n);
    r.w = hs_trymalloc(r.cap * sizeof *r.w);
    r.ref = hs_trymalloc(r.cap * sizeof *r.ref);
    r.ok = hs_trymalloc(r.cap);
    hs_bvh *t = hs__bvh_new(h, p.max_depth);
    tctx x;
    memset(&x, 0, sizeof x);
    uint32_t *ids = NULL;
    if (!t || !r.n || !r.w || !r.ref || !r.ok) {
        st = hs_fail(err, HS_ERR_NOMEM, "out of memory (%s, %llu nodes)", b->name,
                     (unsigned long long)pt->nodes);
    } else {
        r.used = 1;
        st = refit_mark(h, &r, &pt->root, 0, c, err);
    }
    if (st == HS_OK) {
        x.t = t;
        x.r = &r;
        x.sah = p.sah;
        x.max_depth = p.max_depth;
        x.reuse = p.a;
        st = frontier(&x, &r.n[0], 0, c, err);
    }
    if (st == HS_OK && !(ids = hs_trymalloc((x.nel + 1) * sizeof *ids)))
        st = hs_fail(err, HS_ERR_NOMEM, "out of memory (bvh-temporal)");
    if (st == HS_OK) {
        for (size_t i = 0; i < x.nel; i++) ids[i] = (uint32_t)i;
        st = ebuild(&x, &t->root, ids, (uint32_t)x.nel, 0, c, err);
    }
    hs_free(ids);
    free(x.el);
    free(x.ord);
    free(x.ra);
    hs_free(r.n);
    hs_free(r.w);
    hs_free(r.ref);
    hs_free(r.ok);
    if (st != HS_OK) {
        hs__bvh_free(t);
        return st;
    }
    uint64_t made = t->nodes, made_leaves = t->leaves, made_refs = t->refs;
    t->nodes = t->leaves = t->refs = 0;
    t->depth_max = 0;
    finish(t, &t->root, 0);
    /* Kept subtrees count as made nodes too: the structure has them. */
    HS_COUNT(c, nodes, t->nodes - made);
    HS_COUNT(c, leaves, t->leaves - made_leaves);
    HS_COUNT(c, leaf_refs, t->refs - made_refs);
    HS_COUNT_MAX(c, depth_max, t->depth_max);
    t->root.box = h->bounds;
    t->build_seconds = hs_now() - t0;
    p.prev = NULL;
    return hs__bvh_accel(t, b, &p, out, err);
}

#define PREV_OPTS (HS__BVH_OPTS_COMMON | HS_AOPT_PREV)

const hs_accel_builder hs__bvh_refit_builder = {
    "bvh-refit", "bvh", "the previous frame's BVH, boxes refitted (anim; scratch without one)",
    PREV_OPTS,   0,     refit_defaults,
    refit_build, NULL};

const hs_accel_builder hs__bvh_temporal_builder = {
    "bvh-temporal", "bvh", "rebuilt over the previous frame's refitted BVH (sec. 9; anim)",
    PREV_OPTS,      0,     temporal_defaults,
    temporal_build, NULL};
