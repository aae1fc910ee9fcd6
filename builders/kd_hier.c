/* builders/kd_hier.c: the `hier` and `hier-scan` k-d methods: SAH k-d
 * trees built from the input hierarchy (Hunt, Mark & Fussell 2007, sections
 * 5, 7 and 9).
 *
 * Per-node state: the cut, a list of hs_href (hierarchy nodes and
 * primitives) whose geometry together covers the node's geometry inside
 * its voxel, each with its box clipped to the voxel and weighted by the
 * primitives below it; in FIFO order (the order elements entered the cut);
 * and, when available, each axis's start/end/planar events in sorted order.
 *
 * decide():
 *  1. refine: while the cut has fewer than a elements, replace a node by its
 *     children (FIFO: the oldest node first, as in the paper; AREA: the one
 *     whose clipped box has the largest surface area), dropping children
 *     whose box misses the closed voxel. The cut then has x < a + F_I
 *     elements, or is fully refined with fewer (section 5).
 *  2. choose the plane over the cut's weighted boxes: exact sweep (`hier`)
 *     or scan (`hier-scan`, section 7; the sweep when x <= 2 S). The sweep
 *     runs on the events kept sorted from the parent: only refined-in
 *     elements are sorted and merged, straddlers' clipped bounds move to the
 *     plane, which keeps the order; so a node's work is O(x) plus the sort
 *     of what it refined.
 *  3. no plane beats the leaf cost K_I * (total weight): the section-9
 *     allowance refines a copy of the cut on up to dig * (a + F_I) elements
 *     and tries again (counted in `allowance`). The children inherit that
 *     deeper cut; a node's cut is >= a + F_I only below such an allowance
 *     (else cut_over counts it: Observation 2's bound broken).
 *  4. leaf: the cut is expanded down to primitives whose triangle bounds
 *     overlap the closed voxel. Split: each element goes below, above, or
 *     (straddling) to both, its box clipped to the child voxel (sift).
 * The method never reads below the cut: hierarchy nodes are read only when
 * their parent is refined (and the root at init), triangles only when they
 * enter the cut or a leaf; all reads go through rd_node / rd_tri, which
 * count prims_touched and feed the audit of kd_hier.h.
 *
 * Complexity (Observation 2): O(x log x) per node for a cut that refines
 * much, O(x) otherwise, so O(n) for a tree of O(n) nodes; a lazy build does
 * O(v + log n) (Observation 3). Memory per state: 32 bytes per element plus
 * 8 per event (48 per element when events are kept).
 * Failure: decide() leaves its state intact when it fails (HS_ERR_NOMEM or
 * HS_ERR_LIMIT), so a lazy node simply stays unbuilt. */
#include "kd_hier.h"

#include <stdlib.h>

#include "kd_build.h"
#include "sah_eval.h"

static hs_kd_hier_audit *g_audit;

void hs__kd_hier_set_audit(hs_kd_hier_audit *a) { g_audit = a; }

/* ==== states ============================================================
 * States come from a pool of size classes (4 per power of two) with free
 * lists: a build allocates two and frees one per node, mostly small, and
 * malloc's per-call cost and heap trimming showed up in profiles. */

typedef struct hstate {
    uint64_t wsum;   /* total weight of the cut */
    uint32_t n;      /* cut elements */
    uint32_t nnode;  /* of which hierarchy nodes (refinable) */
    uint32_t has_ev; /* 1: the events below are valid */
    uint32_t nev[3];
    uint16_t dug;    /* 1: the cut holds elements refined by a section-9
                        allowance above (and still >= a + F_I of them) */
    uint16_t cls;    /* pool size class */
    uint32_t pad;
    /* then: hs_wbox el[n + 1]; hs_sah_event ev[nev[0] + nev[1] + nev[2] + 1]
     * (one slack slot each for branch-free writes) */
} hstate;

enum { POOL_CLASSES = 80, POOL_BIG = 0xffff };

typedef struct pool {
    void *head[POOL_CLASSES];
} pool;

/* Size class of n bytes: sizes 64, 80, 96, 112, 128, 160, ... */
static unsigned pool_class(size_t n, size_t *size) {
    if (n <= 64) {
        *size = 64;
        return 0;
    }
    size_t v = n - 1;
    unsigned e = 63u - (unsigned)__builtin_clzll((unsigned long long)v); /* 2^e <= v */
    unsigned q = (unsigned)(v >> (e - 2)) & 3u;
    *size = (size_t)(5 + q) << (e - 2);
    return 4 * (e - 6) + q + 1;
}

static void *pool_get(pool *p, size_t n, uint16_t *cls) {
    size_t size;
    unsigned c = pool_class(n, &size);
    if (c >= POOL_CLASSES) {
        *cls = POOL_BIG;
        return hs_trymalloc(n);
    }
    *cls = (uint16_t)c;
    void *b = p->head[c];
    if (b) {
        memcpy(&p->head[c], b, sizeof(void *));
        return b;
    }
    return hs_trymalloc(size);
}

static void pool_put(pool *p, void *b, uint16_t cls) {
    if (!b) return;
    if (cls == POOL_BIG) {
        hs_free(b);
        return;
    }
    memcpy(b, &p->head[cls], sizeof(void *));
    p->head[cls] = b;
}

static void pool_free(pool *p) {
    for (unsigned c = 0; c < POOL_CLASSES; c++)
        while (p->head[c]) {
            void *b = p->head[c];
            memcpy(&p->head[c], b, sizeof(void *));
            hs_free(b);
        }
}

static inline hs_wbox *st_el(hstate *s) { return (hs_wbox *)(s + 1); }
static inline hs_sah_event *st_ev(hstate *s, int k) {
    hs_sah_event *e = (hs_sah_event *)(st_el(s) + s->n + 1);
    for (int j = 0; j < k; j++) e += s->nev[j];
    return e;
}

static hstate *state_new(pool *p, uint32_t n, int has_ev, const uint32_t nev[3]) {
    size_t evs = has_ev ? (size_t)nev[0] + nev[1] + nev[2] + 1 : 0;
    uint16_t cls;
    hstate *s = pool_get(p, sizeof(hstate) + ((size_t)n + 1) * sizeof(hs_wbox) +
                                evs * sizeof(hs_sah_event),
                         &cls);
    if (!s) return NULL;
    s->n = n;
    s->has_ev = has_ev ? 1 : 0;
    for (int k = 0; k < 3; k++) s->nev[k] = has_ev ? nev[k] : 0;
    s->dug = 0;
    s->cls = cls;
    s->pad = 0;
    s->nnode = 0;
    s->wsum = 0;
    return s;
}

static void state_free(pool *p, hstate *s) {
    if (s) pool_put(p, s, s->cls);
}

/* A cut being worked on: points into a state or into the context's buffers. */
typedef struct cutv {
    hs_wbox *el;
    uint32_t n, nnode;
    uint64_t wsum;
    int has_ev;
    hs_sah_event *ev[3];
    uint32_t nev[3];
} cutv;

static cutv view_of(hstate *s) {
    cutv v;
    v.el = st_el(s);
    v.n = s->n;
    v.nnode = s->nnode;
    v.wsum = s->wsum;
    v.has_ev = (int)s->has_ev;
    for (int k = 0; k < 3; k++) {
        v.ev[k] = s->has_ev ? st_ev(s, k) : NULL;
        v.nev[k] = s->has_ev ? s->nev[k] : 0;
    }
    return v;
}

/* ==== context and buffers ============================================== */

typedef struct vbuf {
    void *p;
    size_t cap; /* bytes */
} vbuf;

static void *vgrow(vbuf *b, size_t bytes) {
    if (bytes <= b->cap) return b->p;
    size_t nc = b->cap ? b->cap : 4096;
    while (nc < bytes) nc *= 2;
    void *p = hs_tryrealloc(b->p, nc);
    if (!p) return NULL;
    b->p = p;
    b->cap = nc;
    return p;
}

/* Output buffers of one refinement slot (0: the node's cut, 1: allowance). */
typedef struct slot {
    vbuf el, ev[3];
} slot;

typedef struct hctx {
    hs_kd_tree *t;
    const hs_hier *h;
    int scan;
    size_t a, samples2, fi, allow;
    hs_sah sah;
    hs_sah_scratch *scr;
    slot sl[2];
    vbuf raw, dead, remap, heap, evtmp, evnew, side, rb, ra, refs, stk;
    hs_kd_hier_audit *audit;
    int resort;
    pool pool;
} hctx;

/* ==== reads of the hierarchy (the only ones the method makes) ========== */

static inline const hs_hnode *rd_node(hctx *x, uint32_t i) {
    if (x->audit) {
        x->audit->nodes_read++;
        if (x->audit->node_read) x->audit->node_read[i] = 1;
    }
    return &x->h->nodes[i];
}

static inline hs_aabb rd_tri(hctx *x, uint32_t p, hs_counters *c) {
    HS_COUNT(c, prims_touched, 1);
    if (x->audit) {
        x->audit->prims_read++;
        if (x->audit->prim_read) x->audit->prim_read[p] = 1;
    }
    return hs_tri_bounds(&x->h->tris[p]);
}

static inline void mark_refined(hctx *x, uint32_t i, hs_counters *c) {
    HS_COUNT(c, refinements, 1);
    if (x->audit && x->audit->node_refined) x->audit->node_refined[i] = 1;
}

/* Appends node ni's children that overlap vox to raw[*total...] (room for
 * its fanout must exist). Returns how many were appended. */
static uint32_t expand_node(hctx *x, uint32_t ni, hs_aabb vox, hs_wbox *raw,
                            size_t *total, hs_counters *c) {
    const hs_hnode *nd = rd_node(x, ni);
    mark_refined(x, ni, c);
    uint32_t added = 0;
    for (uint32_t k = 0; k < nd->ndirect; k++) {
        uint32_t p = nd->prim_first + k;
        hs_aabb b = rd_tri(x, p, c);
        if (!hs_aabb_overlaps(b, vox)) continue;
        hs_wbox *e = &raw[(*total)++];
        e->box = hs_aabb_intersect(b, vox);
        e->weight = 1;
        e->id = hs_href_prim(p);
        added++;
    }
    for (uint32_t k = 0; k < nd->nchildren; k++) {
        uint32_t ci = nd->child_first + k;
        const hs_hnode *ch = rd_node(x, ci);
        if (!ch->nprims || !hs_aabb_overlaps(ch->box, vox)) continue;
        hs_wbox *e = &raw[(*total)++];
        e->box = hs_aabb_intersect(ch->box, vox);
        e->weight = ch->nprims;
        e->id = ci;
        added++;
    }
    return added;
}

/* ==== refinement ======================================================== */

/* Max-heap on (clipped area, then smaller href) over raw indices. */
static inline int heap_before(const hs_wbox *raw, uint32_t i, uint32_t j) {
    double ai = hs_aabb_area(raw[i].box), aj = hs_aabb_area(raw[j].box);
    if (ai != aj) return ai > aj;
    return raw[i].id < raw[j].id;
}
static void heap_push(uint32_t *hp, size_t *n, const hs_wbox *raw, uint32_t v) {
    size_t i = (*n)++;
    while (i > 0) {
        size_t p = (i - 1) / 2;
        if (!heap_before(raw, v, hp[p])) break;
        hp[i] = hp[p];
        i = p;
    }
    hp[i] = v;
}
static uint32_t heap_pop(uint32_t *hp, size_t *n, const hs_wbox *raw) {
    uint32_t top = hp[0], v = hp[--(*n)];
    size_t i = 0;
    for (;;) {
        size_t l = 2 * i + 1, r = l + 1, b = i;
        uint32_t bv = v;
        if (l < *n && heap_before(raw, hp[l], bv)) { b = l; bv = hp[l]; }
        if (r < *n && heap_before(raw, hp[r], bv)) { b = r; bv = hp[r]; }
        if (b == i) break;
        hp[i] = hp[b];
        i = b;
    }
    if (*n) hp[i] = v;
    return top;
}

/* Refines cut *cv until it holds >= target elements or nothing is left to
 * refine; the result goes to slot sl's buffers and *cv points at it.
 * Events: kept sorted (filter + sort of the new ones + merge) when the input
 * has them and they will be used; *refined counts the nodes refined. */
static hs_status refine(hctx *x, cutv *cv, size_t target, hs_aabb vox, int sl,
                        hs_counters *c, uint64_t *refined, hs_err *err) {
    *refined = 0;
    if (cv->n >= target || !cv->nnode) return HS_OK;
    size_t i0 = 0, n0 = cv->n;
    while (i0 < n0 && hs_href_is_prim(cv->el[i0].id)) i0++;
    if (i0 == n0) return HS_OK;

    size_t cap = n0 + x->fi + 16;
    hs_wbox *raw = vgrow(&x->raw, cap * sizeof(hs_wbox));
    if (!raw) goto oom;
    memcpy(raw, cv->el, n0 * sizeof(hs_wbox));
    size_t total = n0, alive = n0;
    uint8_t *dead = vgrow(&x->dead, cap);
    if (!dead) goto oom;
    memset(dead, 0, n0);

#define ENSURE_ROOM()                                                         \
    do {                                                                      \
        if (total + x->fi + 1 > cap) {                                        \
            cap = 2 * (total + x->fi + 1);                                    \
            raw = vgrow(&x->raw, cap * sizeof(hs_wbox));                      \
            dead = vgrow(&x->dead, cap);                                      \
            if (!raw || !dead) goto oom;                                      \
        }                                                                     \
    } while (0)

    if (x->t->params.order == HS_REFINE_AREA) {
        uint32_t *hp = vgrow(&x->heap, cap * sizeof(uint32_t));
        if (!hp) goto oom;
        size_t nh = 0;
        for (size_t i = i0; i < n0; i++)
            if (!hs_href_is_prim(raw[i].id)) heap_push(hp, &nh, raw, (uint32_t)i);
        while (nh && alive < target) {
            ENSURE_ROOM();
            hp = vgrow(&x->heap, cap * sizeof(uint32_t));
            if (!hp) goto oom;
            uint32_t i = heap_pop(hp, &nh, raw);
            size_t before = total;
            uint32_t add = expand_node(x, raw[i].id, vox, raw, &total, c);
            memset(dead + before, 0, add);
            dead[i] = 1;
            alive = alive - 1 + add;
            (*refined)++;
            for (size_t j = before; j < total; j++)
                if (!hs_href_is_prim(raw[j].id)) heap_push(hp, &nh, raw, (uint32_t)j);
        }
    } else {
        for (size_t i = i0; i < total && alive < target; i++) {
            if (hs_href_is_prim(raw[i].id)) continue;
            ENSURE_ROOM();
            size_t before = total;
            uint32_t add = expand_node(x, raw[i].id, vox, raw, &total, c);
            memset(dead + before, 0, add);
            dead[i] = 1;
            alive = alive - 1 + add;
            (*refined)++;
        }
    }
#undef ENSURE_ROOM
    if (alive >= HS_SAH_MAX_ELEMS)
        return hs_fail(err, HS_ERR_LIMIT, "cut of %zu elements (limit %u)", alive,
                       HS_SAH_MAX_ELEMS - 1);

    /* Compact (stable: old survivors first, in order, then the new ones). */
    slot *S = &x->sl[sl];
    hs_wbox *out = vgrow(&S->el, (alive ? alive : 1) * sizeof(hs_wbox));
    uint32_t *remap = vgrow(&x->remap, (n0 ? n0 : 1) * sizeof(uint32_t));
    if (!out || !remap) goto oom;
    size_t m = 0;
    uint32_t nnode = 0;
    uint64_t wsum = 0;
    for (size_t i = 0; i < total; i++) {
        if (dead[i]) continue;
        if (i < n0) remap[i] = (uint32_t)m;
        nnode += !hs_href_is_prim(raw[i].id);
        wsum += raw[i].weight;
        out[m++] = raw[i];
    }
    size_t m_old = 0;
    for (size_t i = 0; i < n0; i++) m_old += !dead[i];

    int keep = cv->has_ev && !x->resort && !(x->scan && m > x->samples2);
    cutv r;
    memset(&r, 0, sizeof r);
    r.el = out;
    r.n = (uint32_t)m;
    r.nnode = nnode;
    r.wsum = wsum;
    r.has_ev = keep;
    if (keep) {
        size_t nnew = m - m_old;
        hs_sah_event *tmp = vgrow(&x->evtmp, (2 * (size_t)n0 + 1) * sizeof(hs_sah_event));
        hs_sah_event *nw = vgrow(&x->evnew, (2 * nnew + 1) * sizeof(hs_sah_event));
        if (!tmp || !nw) goto oom;
        for (int k = 0; k < 3; k++) {
            size_t f = 0;
            for (uint32_t j = 0; j < cv->nev[k]; j++) {
                hs_sah_event e = cv->ev[k][j];
                uint32_t i = hs_sah_event_elem(e);
                if (!dead[i]) tmp[f++] = hs_sah_event_renumber(e, remap[i]);
            }
            size_t nn = hs_sah_events(out + m_old, nnew, (uint32_t)m_old, k, nw);
            hs_status st = hs_sah_sort(nw, nn, x->scr, c, err);
            if (st != HS_OK) return st;
            hs_sah_event *dst = vgrow(&S->ev[k], (f + nn + 1) * sizeof(hs_sah_event));
            if (!dst) goto oom;
            hs_sah_merge(tmp, f, nw, nn, dst);
            HS_COUNT(c, sort_work, f + nn);
            r.ev[k] = dst;
            r.nev[k] = (uint32_t)(f + nn);
        }
    }
    *cv = r;
    return HS_OK;
oom:
    return hs_fail(err, HS_ERR_NOMEM, "out of memory (refining a cut of %u)", cv->n);
}

/* ==== evaluation ======================================================== */

/* Fresh sorted events of cv into slot sl. */
static hs_status fresh_events(hctx *x, cutv *cv, int sl, hs_counters *c, hs_err *err) {
    for (int k = 0; k < 3; k++) {
        hs_sah_event *e = vgrow(&x->sl[sl].ev[k], (2 * (size_t)cv->n + 1) * sizeof(hs_sah_event));
        if (!e) return hs_fail(err, HS_ERR_NOMEM, "out of memory (events of %u)", cv->n);
        size_t n = hs_sah_events(cv->el, cv->n, 0, k, e);
        hs_status st = hs_sah_sort(e, n, x->scr, c, err);
        if (st != HS_OK) return st;
        cv->ev[k] = e;
        cv->nev[k] = (uint32_t)n;
    }
    cv->has_ev = 1;
    return HS_OK;
}

static int cmp_u64(const void *a, const void *b) {
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Audit: inherited events must be exactly the fresh ones (as a multiset). */
static void verify_events(hctx *x, const cutv *cv) {
    x->audit->events_verified++;
    int bad = 0;
    for (int k = 0; k < 3 && !bad; k++) {
        size_t n = 2 * (size_t)cv->n + 1;
        uint64_t *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b);
        if (!a || !b) {
            free(a);
            free(b);
            bad = 1;
            break;
        }
        size_t na = hs_sah_events(cv->el, cv->n, 0, k, a);
        if (na != cv->nev[k]) bad = 1;
        for (size_t j = 1; j < cv->nev[k] && !bad; j++)
            if ((cv->ev[k][j] >> 32) < (cv->ev[k][j - 1] >> 32)) bad = 1;
        if (!bad) {
            memcpy(b, cv->ev[k], na * sizeof *b);
            qsort(a, na, sizeof *a, cmp_u64);
            qsort(b, na, sizeof *b, cmp_u64);
            bad = memcmp(a, b, na * sizeof *a) != 0;
        }
        free(a);
        free(b);
    }
    if (bad) x->audit->event_mismatch++;
}

static hs_status evaluate(hctx *x, cutv *cv, int sl, hs_aabb vox, uint64_t wsum,
                          hs_counters *c, hs_split *sp, hs_err *err) {
    if (x->scan && cv->n > x->samples2) {
        cv->has_ev = 0;
        return hs_sah_scan(cv->el, cv->n, vox, &x->sah, x->t->params.scan_samples,
                           x->scr, c, sp, err);
    }
    if (!cv->has_ev || x->resort) {
        hs_status st = fresh_events(x, cv, sl, c, err);
        if (st != HS_OK) return st;
    } else if (x->audit && x->audit->verify) {
        verify_events(x, cv);
    }
    hs_split_none(sp);
    for (int k = 0; k < 3; k++)
        hs_sah_sweep_axis(cv->ev[k], cv->nev[k], cv->el, cv->n, wsum, k, vox, &x->sah, c,
                          sp);
    return HS_OK;
}

/* ==== leaves ============================================================ */

/* Expands cv down to primitives overlapping the closed voxel. */
static hs_status make_leaf(hctx *x, hstate *s, const cutv *cv, hs_aabb vox,
                           hs_counters *c, hs_kd_decision *out, hs_err *err) {
    size_t nref = 0, rcap = (size_t)cv->n + 64;
    uint32_t *refs = vgrow(&x->refs, rcap * sizeof(uint32_t));
    if (!refs) goto oom;
    for (uint32_t i = 0; i < cv->n; i++) {
        hs_href r = cv->el[i].id;
        if (hs_href_is_prim(r)) {
            if (nref == rcap) {
                rcap *= 2;
                if (!(refs = vgrow(&x->refs, rcap * sizeof(uint32_t)))) goto oom;
            }
            refs[nref++] = hs_href_index(r);
            continue;
        }
        /* Depth-first below a cut node, children in order. */
        size_t sp = 0, scap = 64;
        uint32_t *stk = vgrow(&x->stk, scap * sizeof(uint32_t));
        if (!stk) goto oom;
        stk[sp++] = r;
        while (sp) {
            uint32_t ni = stk[--sp];
            const hs_hnode *nd = rd_node(x, ni);
            mark_refined(x, ni, c);
            if (nref + nd->ndirect > rcap) {
                while (nref + nd->ndirect > rcap) rcap *= 2;
                if (!(refs = vgrow(&x->refs, rcap * sizeof(uint32_t)))) goto oom;
            }
            for (uint32_t k = 0; k < nd->ndirect; k++) {
                uint32_t p = nd->prim_first + k;
                if (hs_aabb_overlaps(rd_tri(x, p, c), vox)) refs[nref++] = p;
            }
            if (sp + nd->nchildren > scap) {
                while (sp + nd->nchildren > scap) scap *= 2;
                if (!(stk = vgrow(&x->stk, scap * sizeof(uint32_t)))) goto oom;
            }
            for (uint32_t k = nd->nchildren; k-- > 0;) {
                uint32_t ci = nd->child_first + k;
                const hs_hnode *ch = rd_node(x, ci);
                if (ch->nprims && hs_aabb_overlaps(ch->box, vox)) stk[sp++] = ci;
            }
        }
    }
    if (nref > UINT32_MAX) return hs_fail(err, HS_ERR_LIMIT, "leaf of %zu references", nref);
    uint32_t *dst = NULL;
    if (nref) {
        dst = hs__kd_refs(x->t, (uint32_t)nref);
        if (!dst) goto oom;
        memcpy(dst, refs, nref * sizeof(uint32_t));
    }
    out->leaf = 1;
    out->refs = dst;
    out->nrefs = (uint32_t)nref;
    state_free(&x->pool, s);
    return HS_OK;
oom:
    return hs_fail(err, HS_ERR_NOMEM, "out of memory (leaf below a cut of %u)", cv->n);
}

/* ==== split ============================================================= */

static inline void clip_hi(hs_aabb *b, int axis, float pos) {
    if (axis == 0) b->hi.x = hs_minf(b->hi.x, pos);
    else if (axis == 1) b->hi.y = hs_minf(b->hi.y, pos);
    else b->hi.z = hs_minf(b->hi.z, pos);
}
static inline void clip_lo(hs_aabb *b, int axis, float pos) {
    if (axis == 0) b->lo.x = hs_maxf(b->lo.x, pos);
    else if (axis == 1) b->lo.y = hs_maxf(b->lo.y, pos);
    else b->lo.z = hs_maxf(b->lo.z, pos);
}

/* Sift: every element goes below, above or both; the children's lists keep
 * the cut's order and, when events are kept, the events' sorted order.
 * Writes are branch-free (each output has one slack slot): the sides are
 * data-dependent and mispredicted branches dominated this loop. */
static hs_status make_children(hctx *x, hstate *s, const cutv *cv,
                               const hs_split *sp, int dug, hs_counters *c,
                               hs_kd_decision *out, hs_err *err) {
    uint32_t n = cv->n;
    int inherit = cv->has_ev && !x->resort;
    int axis = sp->axis;
    float pos = sp->pos;
    uint8_t *side = vgrow(&x->side, (size_t)n + 1);
    uint32_t *rb = vgrow(&x->rb, ((size_t)n + 1) * sizeof(uint32_t));
    uint32_t *ra = vgrow(&x->ra, ((size_t)n + 1) * sizeof(uint32_t));
    if (!side || !rb || !ra)
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (sift of %u)", n);
    uint32_t nb = 0, na = 0, evb[3] = {0, 0, 0}, eva[3] = {0, 0, 0};
    uint32_t kb = 0, ka = 0;
    uint64_t wb = 0, wa = 0;
    for (uint32_t i = 0; i < n; i++) {
        const hs_aabb *b = &cv->el[i].box;
        unsigned sd = (unsigned)hs_sah_side(b, axis, pos, sp->planar_below);
        unsigned below = sd & 1u, above = sd >> 1;
        unsigned isnode = !hs_href_is_prim(cv->el[i].id);
        uint64_t w = cv->el[i].weight;
        side[i] = (uint8_t)sd;
        rb[i] = nb;
        ra[i] = na;
        nb += below;
        na += above;
        kb += below & isnode;
        ka += above & isnode;
        wb += below * w;
        wa += above * w;
        if (inherit) {
            uint32_t e0 = 2u - (b->lo.x == b->hi.x), e1 = 2u - (b->lo.y == b->hi.y),
                     e2 = 2u - (b->lo.z == b->hi.z);
            evb[0] += below * e0;
            evb[1] += below * e1;
            evb[2] += below * e2;
            eva[0] += above * e0;
            eva[1] += above * e1;
            eva[2] += above * e2;
        }
    }
    HS_COUNT(c, sift, n);
    HS_COUNT_MAX(c, node_sift_max, n);
    /* Children always carry their events: measured, a fresh sort of even
     * a few elements costs more than copying them. */
    hstate *lo = state_new(&x->pool, nb, inherit, evb);
    hstate *hi = state_new(&x->pool, na, inherit, eva);
    if (!lo || !hi) {
        state_free(&x->pool, lo);
        state_free(&x->pool, hi);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (children of %u + %u)", nb, na);
    }
    lo->dug = dug && nb >= x->a + x->fi;
    hi->dug = dug && na >= x->a + x->fi;
    lo->nnode = kb;
    hi->nnode = ka;
    lo->wsum = wb;
    hi->wsum = wa;
    hs_wbox *elb = st_el(lo), *ela = st_el(hi);
    for (uint32_t i = 0; i < n; i++) {
        hs_wbox e = cv->el[i];
        hs_wbox f = e;
        clip_hi(&e.box, axis, pos);
        clip_lo(&f.box, axis, pos);
        elb[rb[i]] = e; /* not below: rb[i] is the next slot (or the slack) */
        ela[ra[i]] = f;
    }
    if (inherit) {
        uint32_t pk = (uint32_t)(hs_sah_event_make(pos, 0, 0) >> 32);
        hs_sah_event endk = hs_sah_event_make(pos, 0, HS_EV_END);
        hs_sah_event startk = hs_sah_event_make(pos, 0, HS_EV_START);
        for (int k = 0; k < 3; k++) {
            const hs_sah_event *ev = cv->ev[k];
            hs_sah_event *ob = st_ev(lo, k), *oa = st_ev(hi, k);
            uint32_t jb = 0, ja = 0, ne = cv->nev[k];
            if (k != axis) {
                for (uint32_t j = 0; j < ne; j++) {
                    hs_sah_event e = ev[j];
                    uint32_t i = hs_sah_event_elem(e);
                    unsigned sd = side[i];
                    ob[jb] = hs_sah_event_renumber(e, rb[i]);
                    jb += sd & 1u;
                    oa[ja] = hs_sah_event_renumber(e, ra[i]);
                    ja += sd >> 1;
                }
            } else {
                /* Below: events up to the plane keep their order; the only
                 * later events of below-going elements are straddlers' ends,
                 * which move to the plane (the end of the list). Above: the
                 * only earlier events are straddlers' starts, which move to
                 * the plane (the front). */
                for (uint32_t j = 0; j < ne; j++) {
                    hs_sah_event e = ev[j];
                    uint32_t i = hs_sah_event_elem(e);
                    uint32_t key = (uint32_t)(e >> 32);
                    unsigned sd = side[i];
                    hs_sah_event eb = key <= pk ? e : endk;
                    hs_sah_event ea = key >= pk ? e : startk;
                    ob[jb] = hs_sah_event_renumber(eb, rb[i]);
                    jb += sd & 1u;
                    oa[ja] = hs_sah_event_renumber(ea, ra[i]);
                    ja += sd >> 1;
                }
            }
            HS_CHECK(jb == evb[k] && ja == eva[k]);
        }
    }
    state_free(&x->pool, s);
    out->leaf = 0;
    out->axis = axis;
    out->pos = pos;
    out->below = lo;
    out->above = hi;
    return HS_OK;
}

/* ==== the method ======================================================== */

static void fini(void *vctx) {
    hctx *x = vctx;
    if (!x) return;
    hs_sah_scratch_free(x->scr);
    pool_free(&x->pool);
    for (int s = 0; s < 2; s++) {
        hs_free(x->sl[s].el.p);
        for (int k = 0; k < 3; k++) hs_free(x->sl[s].ev[k].p);
    }
    vbuf *bs[] = {&x->raw, &x->dead, &x->remap, &x->heap, &x->evtmp, &x->evnew,
                  &x->side, &x->rb, &x->ra, &x->refs, &x->stk};
    for (size_t i = 0; i < sizeof bs / sizeof bs[0]; i++) hs_free(bs[i]->p);
    hs_free(x);
}

static hs_status init_common(hs_kd_tree *t, hs_counters *c, void **ctx,
                             void **root, int scan, hs_err *err) {
    (void)c;
    *ctx = NULL;
    *root = NULL;
    const hs_hier *h = t->hier;
    if (!h->nnodes) return hs_fail(err, HS_ERR_INPUT, "hierarchy has no root node");
    hctx *x = hs_trycalloc(1, sizeof *x);
    if (!x || !(x->scr = hs_sah_scratch_new())) {
        fini(x);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    }
    const hs_kd_params *p = &t->params;
    x->t = t;
    x->h = h;
    x->scan = scan;
    x->a = p->a;
    x->samples2 = 2 * (size_t)p->scan_samples;
    x->fi = h->fanout_max ? h->fanout_max : 1;
    x->allow = (size_t)p->dig * (x->a + x->fi);
    x->sah = p->sah;
    x->audit = g_audit;
    x->resort = g_audit ? g_audit->resort : 0;

    const hs_hnode *r = rd_node(x, 0);
    hs_aabb b = hs_aabb_intersect(r->box, t->bounds);
    int keep = r->nprims && hs_aabb_overlaps(r->box, t->bounds);
    uint32_t nev[3];
    for (int k = 0; k < 3; k++)
        nev[k] = keep ? (hs_vget(b.lo, k) == hs_vget(b.hi, k) ? 1 : 2) : 0;
    hstate *s = state_new(&x->pool, keep ? 1 : 0, !x->resort, nev);
    if (!s) {
        fini(x);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    }
    if (keep) {
        hs_wbox *e = st_el(s);
        e->box = b;
        e->weight = r->nprims;
        e->id = 0;
        s->nnode = 1;
        s->wsum = r->nprims;
        if (s->has_ev)
            for (int k = 0; k < 3; k++) hs_sah_events(e, 1, 0, k, st_ev(s, k));
    }
    *ctx = x;
    *root = s;
    return HS_OK;
}

static hs_status init_hier(hs_kd_tree *t, hs_counters *c, void **ctx, void **root,
                           hs_err *err) {
    return init_common(t, c, ctx, root, 0, err);
}
static hs_status init_hier_scan(hs_kd_tree *t, hs_counters *c, void **ctx,
                                void **root, hs_err *err) {
    return init_common(t, c, ctx, root, 1, err);
}

/* Cut figures of one node; cut_over flags a cut at or above a + F_I that no
 * allowance explains (Observation 2's bound broken: a bug). */
static void record_cut(hctx *x, size_t n, int dug, hs_counters *c) {
    HS_COUNT_MAX(c, cut_max, n);
    HS_COUNT(c, cut_sum, n);
    HS_COUNT(c, cut_nodes, 1);
    if (n >= x->a + x->fi && !dug) HS_COUNT(c, cut_over, 1);
}

static hs_status decide(void *vctx, void *vst, hs_aabb vox, unsigned depth,
                        hs_counters *c, hs_kd_decision *out, hs_err *err) {
    hctx *x = vctx;
    hstate *s = vst;
    cutv w = view_of(s);
    if (w.n == 0) {
        record_cut(x, 0, 0, c);
        return make_leaf(x, s, &w, vox, c, out, err);
    }
    if (depth >= x->t->params.max_depth) {
        record_cut(x, w.n, (int)s->dug, c);
        return make_leaf(x, s, &w, vox, c, out, err);
    }
    uint64_t nref;
    hs_status st = refine(x, &w, x->a, vox, 0, c, &nref, err);
    if (st != HS_OK) return st;
    record_cut(x, w.n, (int)s->dug, c);
    if (w.n == 0) return make_leaf(x, s, &w, vox, c, out, err);

    uint64_t wsum = w.wsum;
    hs_split sp;
    st = evaluate(x, &w, 0, vox, wsum, c, &sp, err);
    if (st != HS_OK) return st;
    HS_COUNT_MAX(c, node_candidates_max, sp.candidates);
    if (sp.found && sp.cost < hs_sah_leaf(&x->sah, (double)wsum))
        return make_children(x, s, &w, &sp, (int)s->dug, c, out, err);

    /* Section 9: dig deeper before giving up. The children inherit the
     * deeper cut (marked dug while it stays >= a + F_I), so they do not
     * repeat the digging. */
    if (x->allow > w.n) {
        cutv w2 = w;
        st = refine(x, &w2, x->allow, vox, 1, c, &nref, err);
        if (st != HS_OK) return st;
        if (nref) {
            HS_COUNT(c, allowance, 1);
            HS_COUNT_MAX(c, cut_max, w2.n);
            uint64_t wsum2 = w2.wsum;
            hs_split sp2;
            st = evaluate(x, &w2, 1, vox, wsum2, c, &sp2, err);
            if (st != HS_OK) return st;
            HS_COUNT_MAX(c, node_candidates_max, sp2.candidates);
            if (w2.n && sp2.found && sp2.cost < hs_sah_leaf(&x->sah, (double)wsum2))
                return make_children(x, s, &w2, &sp2, 1, c, out, err);
            return make_leaf(x, s, &w2, vox, c, out, err);
        }
    }
    return make_leaf(x, s, &w, vox, c, out, err);
}

static void free_state(void *ctx, void *st) {
    hctx *x = ctx;
    state_free(&x->pool, st);
}

const hs_kd_ops hs__kd_hier_ops = {init_hier, decide, free_state, fini};
const hs_kd_ops hs__kd_hier_scan_ops = {init_hier_scan, decide, free_state, fini};
