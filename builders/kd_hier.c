/* builders/kd_hier.c: the `hier` and `hier-scan` k-d methods: SAH k-d
 * trees built from the input hierarchy (Hunt, Mark & Fussell 2007, sections
 * 5, 7 and 9). This file holds what is their own: refinement of the cut,
 * the section-9 allowance, the safety net, the cut figures and the audit
 * hooks; the state, evaluation, leaves and children are kd_cut.c's, shared
 * with the `scan` method (kd_scan.c).
 *
 * Per-node state: the cut, a set of hierarchy nodes and primitives that
 * together cover the node's geometry inside its voxel. Each element is an
 * id (a primitive p is id p, hierarchy node i is id n + i) weighted by the
 * primitives below it, and is stored only as its start/end/planar events on
 * the three axes (sah_eval.h), at its own bounds (a straddler keeps its
 * bounds: counts inside the voxel do not change, Wald & Havran 2006). The
 * cut's hierarchy nodes are also listed, in index order, which is the order
 * FIFO refinement reaches them (the hierarchy is numbered breadth first).
 * Events are kept sorted by position from parent to child (`hier`, and
 * `hier-scan` below 2 S elements), or in pairs in no order (`hier-scan`
 * above 2 S, where they are only binned).
 *
 * decide():
 *  1. refine: while the cut has fewer than a elements, replace a node by its
 *     children (FIFO: smallest index first, i.e. breadth first as in the
 *     paper; AREA: the node whose box clipped to the voxel has the largest
 *     surface area), dropping children that do not reach into the voxel
 *     (belongs(): the rule the split itself applies).
 *     The cut then has x < a + F_I elements, or fewer when fully refined
 *     (section 5). The new elements' events are sorted and merged into the
 *     kept ones: the parent's order is never re-sorted (the constant-factor
 *     lever; kd_hier.h's resort switch measures it).
 *  2. choose the plane over the weighted cut: exact sweep (`hier`), scan
 *     (`hier-scan`, section 7, cuts above 2 S; the sweep below).
 *  3. no plane beats the leaf cost K_I * (total weight): the section-9
 *     allowance refines the cut further, up to dig * (a + F_I) elements, and
 *     tries again (`allowance`). If that finds a plane, the children inherit
 *     the deeper cut (marked `dug` while it stays >= a + F_I; outside that a
 *     cut of a + F_I or more counts in cut_over: Observation 2 broken).
 *  4. safety net (section 9's "avoid pitfalls in case assumptions about the
 *     scene fail"): a leaf is due, but its cut still holds hierarchy nodes
 *     and weighs more than max(2 a, 64) primitives. Assumption 2 has failed
 *     here (the refined collection admits no good split at this cut: e.g.
 *     every cut node spans the voxel, the `random` and `overlap` families),
 *     and a leaf would be made on what the builder could not see. The cut
 *     is refined down to its primitives (the ones that belong in the voxel)
 *     and decided again by the same evaluator; a split found there makes a
 *     soup build of this node's subtree (children marked `net`; their cuts
 *     hold primitives only, so the net fires at most once per root-to-leaf
 *     path and its subtrees are disjoint). Otherwise the leaf stands, now a
 *     leaf the full SAH also accepts. Each use counts in `fallbacks`, so an
 *     audit sees assumption 2 failing. The tree is then never worse than
 *     the soup build where the hierarchy is useless; the bound ignores F_I
 *     (a leaf of thousands is no better for a hierarchy of fanout
 *     thousands). Cost: a refinement and sort of the w primitives, where
 *     the leaf would read them anyway, then a soup build of O(w log w).
 *     On courtyard and conference (1M) it never fires (fallbacks = 0).
 *     Cuts below a net split count in cut_max but not in cut_over.
 *     The build option `net` (kd_build.h) turns it off.
 *  4b. stall rule: the net also fires before a leaf is due, at a node whose
 *     last STALL_MAX (8) ancestors' splits were peels: each kept at least
 *     63/64 of the weight on this side and put a little on the other, with
 *     hierarchy nodes in the cut (kd_cut.c, stall_next; cuts of empty space
 *     are not counted either way). That is a chain (a mesh at every level
 *     of a fanout-1 path, each level's node box holding all the levels
 *     below): refinement reaches only the next a levels, the best plane
 *     peels them off, and the tree grows one peel per level down to the
 *     depth cap, where one leaf takes the rest (a 10^5-level chain: 99,510
 *     triangles in one leaf, C_SAM 147,843 against the soup build's 7.1).
 *     Assumption 2 fails there in the paper's sense (the collection's tree
 *     is a path, not a q <= Q tree), and it counts in `fallbacks` like the
 *     net. On courtyard, conference and city it never fires (README).
 *  5. leaf: the cut's nodes are expanded down to the primitives that reach
 *     into the voxel (belongs(); every such primitive is found, so the leaf
 *     is complete). Split: each element goes below, above, or
 *     (straddling) both, classified in one pass over the split axis' events
 *     (sift), and the three lists are spliced into the children in order.
 * The method never reads below the cut: a hierarchy node record is read only
 * once its parent is refined (the root at init) and a triangle only when it
 * enters the cut or a leaf; every read goes through rd_node / rd_tri, which
 * count prims_touched and feed the audit of kd_hier.h.
 *
 * Complexity (Observation 2): a node costs O(x) plus the sort of what it
 * refined, so O(n) for a tree of O(n) nodes; a lazy build O(v + log n)
 * (Observation 3). Where the safety net fires, its subtree costs what a
 * soup build of its w primitives does, O(w log w): Observation 2 does not
 * hold there, and `fallbacks` says so. Memory per state: 8 bytes per event (<= 6 per element)
 * and 4 per cut node; the context holds n + nnodes bytes of element classes
 * and nnodes weights.
 * Failure: decide() leaves its state a valid state of the same node when it
 * fails (HS_ERR_NOMEM, HS_ERR_LIMIT), so a lazy node stays unbuilt.
 * Thread-safety: decide() calls never overlap (the driver serialises them)
 * and share the context's buffers and class array; the audit is the
 * build's option (kd_build.h), read at init. Ownership: states come from the
 * context's pool and go back to it (free_state); fini frees the pool. */
#include "kd_cut.h"

/* Safety net: the smallest weight bound (see the header comment). */
#define NET_FLOOR 64
/* The stall rule: peeling splits in a row before the net fires (4b). */
#define STALL_MAX 8

/* ==== refinement ======================================================== */

/* Max-heap of node ids on (clipped area, then smaller index). */
typedef struct hitem {
    double area;
    uint32_t node;
} hitem;
static inline int hbefore(const hitem *a, const hitem *b) {
    return a->area != b->area ? a->area > b->area : a->node < b->node;
}
static void heap_push(hitem *hp, size_t *n, hitem v) {
    size_t i = (*n)++;
    while (i > 0) {
        size_t p = (i - 1) / 2;
        if (!hbefore(&v, &hp[p])) break;
        hp[i] = hp[p];
        i = p;
    }
    hp[i] = v;
}
static hitem heap_pop(hitem *hp, size_t *n) {
    hitem top = hp[0], v = hp[--(*n)];
    size_t i = 0;
    for (;;) {
        size_t l = 2 * i + 1, r = l + 1, b = i;
        const hitem *bv = &v;
        if (l < *n && hbefore(&hp[l], bv)) {
            b = l;
            bv = &hp[l];
        }
        if (r < *n && hbefore(&hp[r], bv)) {
            b = r;
            bv = &hp[r];
        }
        if (b == i) break;
        hp[i] = hp[b];
        i = b;
    }
    if (*n) hp[i] = v;
    return top;
}

/* Refines cut *cv until it holds >= target elements or no node is left;
 * the result goes to slot sl's buffers and *cv points at it. *refined
 * counts the nodes refined. The new events are sorted and merged when the
 * cut is sorted and stays so (hier; hier-scan up to 2 S), else appended.
 * Long (about 145 lines) on purpose: the FIFO refinement, the survivors'
 * compaction and the sorted merge share the queue and the per-axis event
 * cursors, and the out-of-memory path must unmark exactly what was marked. */
static hs_status refine(hctx *x, cutv *cv, size_t target, hs_aabb vox, int sl, hs_counters *c,
                        uint64_t *refined, hs_err *err) {
    *refined = 0;
    if (cv->nel >= target || !cv->nnode) return HS_OK;
    size_t wcap = (size_t)cv->nnode + x->fi + 16;
    uint32_t *W = vgrow(&x->work, wcap * sizeof(uint32_t));
    if (!W) goto oom;
    memcpy(W, cv->nodes, cv->nnode * sizeof(uint32_t));
    size_t nw = cv->nnode, q = 0; /* FIFO: W[0..q) refined, W[q..nw) queued */
    size_t ecap = 2 * (size_t)x->fi + 16, ne[3] = {0, 0, 0};
    hs_sah_event *ev[3];
    for (int k = 0; k < 3; k++)
        if (!(ev[k] = vgrow(&x->evnew[k], ecap * sizeof(hs_sah_event)))) goto oom;
    uint64_t nel = cv->nel, wsum = cv->wsum;
    int area = x->t->params.order == HS_REFINE_AREA;
    hitem *hp = NULL;
    size_t nh = 0;
    if (area) {
        if (!(hp = vgrow(&x->heap, wcap * sizeof(hitem)))) goto oom;
        for (size_t i = 0; i < nw; i++) {
            hitem it = {hs_aabb_area(hs_aabb_intersect(rd_node(x, W[i])->box, vox)), W[i]};
            heap_push(hp, &nh, it);
        }
    }
    for (;;) {
        if (nel >= target) break;
        uint32_t ni;
        if (area) {
            if (!nh) break;
            ni = heap_pop(hp, &nh).node;
        } else {
            if (q == nw) break;
            ni = W[q++];
        }
        const hs_hnode *nd = rd_node(x, ni);
        /* Room for the children: events and queue entries. */
        size_t need = (size_t)nd->ndirect + nd->nchildren;
        if (ne[0] + 2 * need > ecap || ne[1] + 2 * need > ecap || ne[2] + 2 * need > ecap) {
            ecap = 2 * (ne[0] + ne[1] + ne[2] + 2 * need);
            for (int k = 0; k < 3; k++)
                if (!(ev[k] = vgrow(&x->evnew[k], ecap * sizeof(hs_sah_event)))) goto oom;
        }
        if (nw + need > wcap) {
            wcap = 2 * (nw + need);
            uint32_t *W2 = vgrow(&x->work, wcap * sizeof(uint32_t));
            if (!W2) goto oom; /* W stays valid for the unmarking below */
            W = W2;
            if (area && !(hp = vgrow(&x->heap, wcap * sizeof(hitem)))) goto oom;
        }
        mark_refined(x, ni, c);
        (*refined)++;
        x->cls[x->n + ni] |= C_DEAD;
        nel--;
        wsum -= x->wnode[ni];
        for (uint32_t k = 0; k < nd->ndirect; k++) {
            uint32_t p = nd->prim_first + k;
            hs_aabb b = rd_tri(x, p, c);
            if (!belongs(&b, &vox)) continue;
            enter(x, p, &b, ev, ne);
            nel++;
            wsum++;
        }
        for (uint32_t k = 0; k < nd->nchildren; k++) {
            uint32_t ci = nd->child_first + k;
            const hs_hnode *ch = rd_node(x, ci);
            if (!ch->nprims || !belongs(&ch->box, &vox)) continue;
            enter(x, x->n + ci, &ch->box, ev, ne);
            x->wnode[ci] = ch->nprims;
            nel++;
            wsum += ch->nprims;
            W[nw++] = ci;
            if (area) {
                hitem it = {hs_aabb_area(hs_aabb_intersect(ch->box, vox)), ci};
                heap_push(hp, &nh, it);
            }
        }
    }
    if (nel >= HS_SAH_MAX_IDS) {
        for (size_t i = 0; i < nw; i++) x->cls[x->n + W[i]] &= (uint8_t)~C_DEAD;
        return hs_fail(err, HS_ERR_LIMIT, "cut of %llu elements", (unsigned long long)nel);
    }

    /* The surviving nodes, in index order: FIFO appends in order already
     * (a refined node's children come after every queued node, breadth-first
     * numbering); AREA needs a sort. */
    slot *S = &x->sl[sl];
    uint32_t *nodes = vgrow(&S->nodes, (nw + 1) * sizeof(uint32_t));
    if (!nodes) goto oom;
    size_t nn = 0;
    for (size_t i = area ? 0 : q; i < nw; i++)
        if (!(x->cls[x->n + W[i]] & C_DEAD)) nodes[nn++] = W[i];
    if (area) qsort(nodes, nn, sizeof(uint32_t), cmp_u32);

    /* hier-scan: a big batch of new elements in a big cut is left unsorted
     * (the cut is scanned); otherwise the new elements are merged in. */
    size_t old_dead = 0;
    for (uint32_t i = 0; i < cv->nnode; i++)
        old_dead += (x->cls[x->n + cv->nodes[i]] & C_DEAD) != 0;
    uint64_t nnew = nel - (cv->nel - old_dead);
    int keep = cv->sorted && !(x->scan && nel > x->samples2 && nnew > x->samples2);
    cutv r;
    r.wsum = wsum;
    r.nel = (uint32_t)nel;
    r.nnode = (uint32_t)nn;
    r.sorted = keep;
    r.nodes = nodes;
    hs_status st = HS_OK;
    for (int k = 0; k < 3; k++) {
        hs_sah_event *out = vgrow(&S->ev[k], (cv->cnt[k] + ne[k] + 1) * sizeof(hs_sah_event));
        hs_sah_event *tmp = keep ? vgrow(&x->evtmp, (cv->cnt[k] + 1) * sizeof(hs_sah_event)) : out;
        if (!out || !tmp) goto oom;
        size_t f = 0;
        for (size_t j = 0; j < cv->cnt[k]; j++) {
            hs_sah_event e = cv->ev[k][j];
            tmp[f] = e;
            f += !(x->cls[hs_sah_event_id(e)] & C_DEAD);
        }
        /* New elements refined in this same call leave too. */
        size_t g = 0;
        for (size_t j = 0; j < ne[k]; j++) {
            hs_sah_event e = ev[k][j];
            ev[k][g] = e;
            g += !(x->cls[hs_sah_event_id(e)] & C_DEAD);
        }
        ne[k] = g;
        if (keep) {
            st = hs_sah_sort(ev[k], ne[k], 0, x->scr, c, err);
            if (st != HS_OK) break;
            hs_sah_merge(tmp, f, ev[k], ne[k], out);
            HS_COUNT(c, sort_work, f + ne[k]); /* the merge's comparisons */
        } else {
            memcpy(out + f, ev[k], ne[k] * sizeof(hs_sah_event));
        }
        r.ev[k] = out;
        r.cnt[k] = f + ne[k];
        out[r.cnt[k]] = HS_SAH_SENTINEL;
    }
    for (size_t i = 0; i < nw; i++) x->cls[x->n + W[i]] &= (uint8_t)~C_DEAD;
    if (st != HS_OK) return st;
    *cv = r;
    return HS_OK;
oom:
    for (size_t i = 0; W && i < nw; i++) x->cls[x->n + W[i]] &= (uint8_t)~C_DEAD;
    return hs_fail(err, HS_ERR_NOMEM, "out of memory (refining a cut of %u)", cv->nel);
}

/* ==== the method ======================================================== */

/* The safety net's weight bound max(2 a, NET_FLOOR) (see the header
 * comment). F_I plays no part: a leaf of thousands of primitives is no
 * better for a hierarchy of fanout thousands. */
static uint64_t net_bound(size_t a) {
    uint64_t b = 2 * (uint64_t)a;
    return b > NET_FLOOR ? b : NET_FLOOR;
}

static hs_status init_common(hs_kd_tree *t, void **ctx, void **root, int scan, hs_err *err) {
    *ctx = NULL;
    *root = NULL;
    const hs_hier *h = t->hier;
    if (!h->nnodes) return hs_fail(err, HS_ERR_INPUT, "hierarchy has no root node");
    if ((uint64_t)h->ntris + h->nnodes >= HS_SAH_MAX_IDS)
        return hs_fail(err, HS_ERR_LIMIT,
                       "from-hierarchy builds take fewer than %u primitives and nodes "
                       "(got %u + %u)",
                       HS_SAH_MAX_IDS, h->ntris, h->nnodes);
    hctx *x = hs__cut_ctx_new(t, (size_t)h->ntris + h->nnodes, h->nnodes, scan);
    if (!x)
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (%u primitives, %u nodes)", h->ntris,
                       h->nnodes);
    const hs_kd_params *p = &t->params;
    const hs_kd_opts *o = hs__kd_opts(t);
    x->a = p->a;
    x->fi = h->fanout_max ? h->fanout_max : 1;
    x->allow = (size_t)p->dig * (x->a + x->fi);
    x->net_min = o->net ? net_bound(x->a) : 0;
    x->audit = o->audit;
    x->rec = o->record;
    x->resort = x->audit ? x->audit->resort : 0;

    const hs_hnode *r = rd_node(x, 0);
    int keep = r->nprims && hs_aabb_overlaps(r->box, t->bounds);
    size_t cnt[3] = {0, 0, 0};
    unsigned f = flat_bits(&r->box);
    for (int k = 0; k < 3; k++) cnt[k] = keep ? 2 - ((f >> k) & 1u) : 0;
    hstate *s = state_new(&x->pool, keep ? 1 : 0, cnt);
    if (!s) {
        hs__cut_fini(x);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    }
    s->sorted = !x->resort;
    if (keep) {
        s->nel = 1;
        s->wsum = r->nprims;
        st_nodes(s)[0] = 0;
        x->wnode[0] = r->nprims;
        x->cls[x->n] = (uint8_t)(f << C_FLAT_SHIFT);
        for (int k = 0; k < 3; k++) hs_sah_emit(st_ev(s, k), &r->box, k, x->n);
    }
    for (int k = 0; k < 3; k++) st_ev(s, k)[cnt[k]] = HS_SAH_SENTINEL;
    *ctx = x;
    *root = s;
    return HS_OK;
}

static hs_status init_hier(hs_kd_tree *t, hs_counters *c, void **ctx, void **root, hs_err *err) {
    (void)c;
    return init_common(t, ctx, root, 0, err);
}
static hs_status init_hier_scan(hs_kd_tree *t, hs_counters *c, void **ctx, void **root,
                                hs_err *err) {
    (void)c;
    return init_common(t, ctx, root, 1, err);
}

/* Cut figures of one node; cut_over flags a cut at or above a + F_I that
 * neither an allowance nor the safety net explains (Observation 2's bound
 * broken: a bug). */
static void record_cut(hctx *x, const cutv *w, const hstate *s, hs_counters *c) {
    size_t n = w->nel;
    if (x->rec) x->rec->cut(x->rec->ctx, HS_REC_CUT_PLAIN, w->nel, w->nodes, w->nnode);
    HS_COUNT_MAX(c, cut_max, n);
    HS_COUNT(c, cut_sum, n);
    HS_COUNT(c, cut_nodes, 1);
    if (n >= x->a + x->fi && !s->dug && !s->net) HS_COUNT(c, cut_over, 1);
}

/* A leaf is due over cut *cv. The safety net: when the cut still holds
 * hierarchy nodes and its weight exceeds net_min, refine it down to its
 * primitives (slot 2) and decide again with the same evaluator; a split
 * found there is a soup build of this node (the children hold primitives
 * only and are marked `net`). */
static hs_status net_decide(hctx *x, hstate *s, const cutv *cv, hs_aabb vox, hs_counters *c,
                            hs_kd_decision *out, hs_err *err) {
    cutv w = *cv;
    uint64_t nref;
    hs_status st = refine(x, &w, SIZE_MAX, vox, 2, c, &nref, err);
    if (st != HS_OK) return st;
    HS_COUNT(c, fallbacks, 1);
    HS_COUNT_MAX(c, cut_max, w.nel);
    if (x->rec) x->rec->cut(x->rec->ctx, HS_REC_CUT_NET, w.nel, w.nodes, w.nnode);
    if (w.nel == 0) return hs__cut_make_leaf(x, s, &w, vox, c, out, err);
    hs_split sp;
    st = hs__cut_evaluate(x, &w, vox, c, &sp, err);
    if (st != HS_OK) return st;
    HS_COUNT_MAX(c, node_candidates_max, sp.candidates);
    if (sp.found && sp.cost < hs_sah_leaf(&x->sah, (double)w.wsum))
        return hs__cut_make_children(x, s, &w, &sp, 0, 1, c, out, err);
    return hs__cut_make_leaf(x, s, &w, vox, c, out, err);
}

static hs_status leaf_or_net(hctx *x, hstate *s, const cutv *cv, hs_aabb vox, hs_counters *c,
                             hs_kd_decision *out, hs_err *err) {
    if (!x->net_min || !cv->nnode || cv->wsum <= x->net_min)
        return hs__cut_make_leaf(x, s, cv, vox, c, out, err);
    return net_decide(x, s, cv, vox, c, out, err);
}

static hs_status decide_cut(hctx *x, hstate *s, hs_aabb vox, unsigned depth, hs_counters *c,
                            hs_kd_decision *out, hs_err *err) {
    cutv w = view_of(s);
    if (w.nel == 0 || depth >= x->t->params.max_depth) {
        record_cut(x, &w, s, c);
        return hs__cut_make_leaf(x, s, &w, vox, c, out, err);
    }
    uint64_t nref;
    /* The record's test-only overshoot refines past the bound (a negative
     * control for `check cut`). */
    size_t target = x->rec && x->rec->overshoot ? x->a + x->fi + x->rec->overshoot : x->a;
    hs_status st = refine(x, &w, target, vox, 0, c, &nref, err);
    if (st != HS_OK) return st;
    record_cut(x, &w, s, c);
    if (w.nel == 0) return hs__cut_make_leaf(x, s, &w, vox, c, out, err);
    /* The stall rule (header comment, 4b): a chain is peeling the tree. */
    if (s->stall >= STALL_MAX && x->net_min && !s->net && w.nnode && w.wsum > x->net_min) {
        return net_decide(x, s, &w, vox, c, out, err);
    }

    hs_split sp;
    st = hs__cut_evaluate(x, &w, vox, c, &sp, err);
    if (st != HS_OK) return st;
    HS_COUNT_MAX(c, node_candidates_max, sp.candidates);
    if (sp.found && sp.cost < hs_sah_leaf(&x->sah, (double)w.wsum))
        return hs__cut_make_children(x, s, &w, &sp, s->dug, s->net, c, out, err);

    /* Section 9: dig deeper before giving up. */
    if (x->allow > w.nel) {
        cutv w2 = w;
        st = refine(x, &w2, x->allow, vox, 1, c, &nref, err);
        if (st != HS_OK) return st;
        if (nref) {
            HS_COUNT(c, allowance, 1);
            HS_COUNT_MAX(c, cut_max, w2.nel);
            if (x->rec) x->rec->cut(x->rec->ctx, HS_REC_CUT_ALLOWANCE, w2.nel, w2.nodes, w2.nnode);
            if (w2.nel == 0) return hs__cut_make_leaf(x, s, &w2, vox, c, out, err);
            hs_split sp2;
            st = hs__cut_evaluate(x, &w2, vox, c, &sp2, err);
            if (st != HS_OK) return st;
            HS_COUNT_MAX(c, node_candidates_max, sp2.candidates);
            if (sp2.found && sp2.cost < hs_sah_leaf(&x->sah, (double)w2.wsum))
                return hs__cut_make_children(x, s, &w2, &sp2, 1, s->net, c, out, err);
            return leaf_or_net(x, s, &w2, vox, c, out, err);
        }
    }
    return leaf_or_net(x, s, &w, vox, c, out, err);
}

/* decide_cut between the record's begin and end (build_record.h). */
static hs_status decide(void *vctx, void *vst, hs_aabb vox, unsigned depth, hs_counters *c,
                        hs_kd_decision *out, hs_err *err) {
    hctx *x = vctx;
    hstate *s = vst;
    if (!x->rec) return decide_cut(x, s, vox, depth, c, out, err);
    x->rec->begin(x->rec->ctx, s->rec, st_nodes(s), s->nnode, s->nel);
    hs_status st = decide_cut(x, s, vox, depth, c, out, err);
    x->rec->end(x->rec->ctx, st == HS_OK && out->leaf);
    return st;
}

const hs_kd_ops hs__kd_hier_ops = {init_hier, decide, hs__cut_free_state, hs__cut_fini};
const hs_kd_ops hs__kd_hier_scan_ops = {init_hier_scan, decide, hs__cut_free_state, hs__cut_fini};
