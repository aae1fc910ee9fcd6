/* builders/bvh.c: the BVH structure (see bvh.h): node storage, lazy
 * expansion, traversal, the hs_accel ops and the BVH's own validation. */
#include "bvh.h"
#include "bvh_slab.h"

#include <emmintrin.h>
#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ==== storage ========================================================== */

hs_bvh *hs__bvh_new(const hs_hier *h, unsigned max_depth) {
    hs_bvh *t = calloc(1, sizeof *t);
    if (!t) return NULL;
    t->arena = hs_arena_new(0);
    if (!t->arena) {
        free(t);
        return NULL;
    }
    t->h = h;
    t->max_depth = max_depth;
    t->root.box = h->bounds;
    t->root.kind = HS_BVH_LEAF;
    pthread_mutex_init(&t->lock, NULL);
    return t;
}

/* Frees the states of unbuilt nodes (a depth-first walk). */
static void free_states(hs_bvh *t) {
    if (!t->lazy || !t->unbuilt) return;
    size_t cap = 256, sp = 0;
    hs_bvh_node **st = malloc(cap * sizeof *st);
    if (!st) return; /* states leak rather than crash */
    st[sp++] = &t->root;
    while (sp) {
        hs_bvh_node *n = st[--sp];
        if (n->kind == HS_BVH_UNBUILT) {
            t->lazy->free_state(t->ctx, n->p.state);
            n->p.state = NULL;
        } else if (n->kind < 3) {
            if (sp + 2 > cap) {
                hs_bvh_node **g = realloc(st, 2 * cap * sizeof *st);
                if (!g) break;
                st = g;
                cap *= 2;
            }
            st[sp++] = &n->p.child[0];
            st[sp++] = &n->p.child[1];
        }
    }
    free(st);
}

void hs__bvh_free(hs_bvh *t) {
    if (!t) return;
    free_states(t);
    if (t->lazy && t->lazy->fini) t->lazy->fini(t->ctx);
    hs_arena_free(t->arena);
    pthread_mutex_destroy(&t->lock);
    free(t);
}

hs_bvh_node *hs__bvh_pair(hs_bvh *t) { return hs_arena_alloc(t->arena, 2 * sizeof(hs_bvh_node)); }

static int cmp_u32(const void *a, const void *b) {
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : x > y;
}

static void note_node(hs_bvh *t, unsigned depth, hs_counters *c) {
    t->nodes++;
    if (depth > t->depth_max) t->depth_max = depth;
    HS_COUNT(c, nodes, 1);
    HS_COUNT_MAX(c, depth_max, depth);
}

hs_status hs__bvh_leaf(hs_bvh *t, hs_bvh_node *n, uint32_t *refs, uint32_t m, unsigned depth,
                       hs_counters *c, hs_err *err) {
    uint32_t *r = m ? hs_arena_alloc(t->arena, (size_t)m * sizeof *r) : NULL;
    if (m && !r) return hs_fail(err, HS_ERR_NOMEM, "out of memory (BVH leaf)");
    if (m > 1) {
        /* Small leaves: insertion sort; large (depth cap) ones: qsort. */
        if (m <= 32) {
            for (uint32_t i = 1; i < m; i++) {
                uint32_t v = refs[i], j = i;
                while (j > 0 && refs[j - 1] > v) {
                    refs[j] = refs[j - 1];
                    j--;
                }
                refs[j] = v;
            }
        } else {
            qsort(refs, m, sizeof *refs, cmp_u32);
        }
    }
    if (m) memcpy(r, refs, (size_t)m * sizeof *r);
    n->p.refs = r;
    n->count = m;
    note_node(t, depth, c);
    t->leaves++;
    t->refs += m;
    HS_COUNT(c, leaves, 1);
    HS_COUNT(c, leaf_refs, m);
    __atomic_store_n(&n->kind, HS_BVH_LEAF, __ATOMIC_RELEASE);
    return HS_OK;
}

void hs__bvh_inner(hs_bvh *t, hs_bvh_node *n, int axis, hs_bvh_node *ch, unsigned depth,
                   hs_counters *c) {
    n->p.child = ch;
    n->count = 0;
    note_node(t, depth, c);
    __atomic_store_n(&n->kind, (uint32_t)axis, __ATOMIC_RELEASE);
}

void hs__bvh_unbuilt(hs_bvh *t, hs_bvh_node *n, void *state, unsigned depth) {
    n->p.state = state;
    n->count = depth;
    t->unbuilt++;
    __atomic_store_n(&n->kind, HS_BVH_UNBUILT, __ATOMIC_RELEASE);
}

/* ==== lazy expansion ==================================================== */

/* Expands n if unbuilt; returns its kind afterwards. */
static uint32_t expand_node(hs_bvh *t, hs_bvh_node *n, hs_counters *c, hs_err *err, hs_status *st) {
    uint32_t k = hs_bvh_kind(n);
    *st = HS_OK;
    if (k != HS_BVH_UNBUILT) return k;
    pthread_mutex_lock(&t->lock);
    if (n->kind == HS_BVH_UNBUILT) {
        double t0 = hs_now();
        void *state = n->p.state;
        *st = t->lazy ? t->lazy->expand(t->ctx, n, c, err)
                      : hs_fail(err, HS_ERR_INTERNAL, "unbuilt node in an eager BVH");
        if (*st == HS_OK) {
            t->unbuilt--;
            t->lazy->free_state(t->ctx, state);
            HS_COUNT(c, expansions, 1);
        }
        t->expand_seconds += hs_now() - t0;
    }
    k = n->kind;
    pthread_mutex_unlock(&t->lock);
    return k;
}

/* ==== traversal ========================================================= */

static hs_bvh *tree(const hs_accel *a) { return (hs_bvh *)a->impl; }

typedef struct sentry {
    const hs_bvh_node *n;
    float tn;
} sentry;

/* any: stop at the first hit. Returns -1 when a node could not be
 * expanded (the caller falls back to brute force). */
static int trace(hs_bvh *t, const hs__bvh_tray *r, float tmax, int any, hs_hit *hit, hs_counters *c,
                 hs_ray_cost *cost) {
    const hs_tri *tris = t->h->tris;
    sentry st[HS_BVH_STACK];
    int sp = 0;
    /* Hits are ordered by their double t (bestd), then by the lower
     * primitive, as the k-d traversal and the brute force do (ray.h); best,
     * its float rounding, prunes. */
    float best = tmax, tn;
    double bestd = INFINITY;
    uint32_t bp = HS_NONE;
    uint32_t nodes = 0, ntris = 0;
    const hs_bvh_node *n = &t->root;
    int rc = 0;
    if (!hs__bvh_box_test(&n->box, r, best, &tn)) goto done;
    for (;;) {
        uint32_t k = hs_bvh_kind(n);
        if (k == HS_BVH_UNBUILT) {
            hs_status s;
            hs_err err;
            k = expand_node(t, (hs_bvh_node *)n, c, &err, &s);
            if (k == HS_BVH_UNBUILT) {
                rc = -1;
                goto done;
            }
        }
        nodes++;
        if (k == HS_BVH_LEAF) {
            const uint32_t *ref = n->p.refs;
            for (uint32_t i = 0; i < n->count; i++) {
                double th;
                float u, v;
                uint32_t p = ref[i];
                ntris++;
                if (hs_ray_tri_d(&r->pre, &tris[p], r->tmin, best, &th, &u, &v) &&
                    (th < bestd || (th == bestd && p < bp))) {
                    bestd = th;
                    best = (float)th;
                    bp = p;
                    hit->u = u;
                    hit->v = v;
                    if (any) goto done;
                }
            }
        } else {
            const hs_bvh_node *ch = n->p.child;
            const hs_bvh_node *nr = ch + r->pre.neg[k], *fr = ch + (1 - r->pre.neg[k]);
            float tnn, tnf;
            float lim = any ? best : best * HS__BVH_TIE_SLACK;
            int hn = hs__bvh_box_test(&nr->box, r, lim, &tnn),
                hf = hs__bvh_box_test(&fr->box, r, lim, &tnf);
            if (hn && hf) {
                st[sp].n = fr;
                st[sp].tn = tnf;
                sp++;
                n = nr;
                continue;
            }
            if (hn) {
                n = nr;
                continue;
            }
            if (hf) {
                n = fr;
                continue;
            }
        }
        for (;;) {
            if (sp == 0) goto done;
            sp--;
            if (st[sp].tn <= best * HS__BVH_TIE_SLACK) break;
        }
        n = st[sp].n;
    }
done:
    if (rc == 0) {
        hit->t = best;
        hit->prim = bp;
        rc = bp != HS_NONE;
    }
    if (cost) {
        cost->nodes = nodes;
        cost->tris = ntris;
    }
    return rc;
}

/* Counters of one ray; lazy expansion counts into c as well. */
static int bvh_trace(hs_accel *a, const hs_ray *ray, int any, hs_hit *hit, hs_counters *c,
                     hs_ray_cost *cost) {
    hs_bvh *t = tree(a);
    hs_hit local;
    if (!hit) hit = &local;
    hit->t = ray->tmax;
    hit->u = hit->v = 0.0f;
    hit->prim = HS_NONE;
    hit->flags = 0;
    hs_ray_cost rc = {0, 0};
    hs__bvh_tray r;
    int got = 0;
    if (hs__bvh_tray_init(ray, &r)) {
        /* face - org stays finite in float when |face| + |org| < 2^127. */
        float om = fmaxf(fmaxf(fabsf(r.pre.org[0]), fabsf(r.pre.org[1])), fabsf(r.pre.org[2]));
        r.wide = !(hs__bvh_box_mag(&t->root.box) + om < 0x1p127f);
        /* ... and 1 / dir is finite in float (a component of 2^-128 has an
         * inverse of 2^128: +-inf in float, finite in double). */
        for (int k = 0; k < 3; k++) r.wide |= r.pre.dir[k] != 0.0f && isinf(r.pre.inv[k]);
        got = trace(t, &r, ray->tmax, any, hit, c, &rc);
        if (got < 0) {
            got = hs_brute_intersect(t->h, ray, hit);
            hit->flags |= HS_HIT_FALLBACK;
        }
    }
    HS_COUNT(c, rays, 1);
    HS_COUNT(c, nodes_visited, rc.nodes);
    HS_COUNT(c, tris_tested, rc.tris);
    HS_COUNT(c, hits, got);
    if (cost) *cost = rc;
    return got;
}

static int bvh_intersect(hs_accel *a, const hs_ray *r, hs_hit *hit, hs_counters *c,
                         hs_ray_cost *cost) {
    return bvh_trace(a, r, 0, hit, c, cost);
}

static int bvh_occluded(hs_accel *a, const hs_ray *r, hs_counters *c, hs_ray_cost *cost) {
    return bvh_trace(a, r, 1, NULL, c, cost);
}

/* ==== walk ============================================================== */

static hs_accel_node bvh_root(const hs_accel *a) {
    hs_accel_node n = {&tree(a)->root, tree(a)->root.box, 0};
    return n;
}

static hs_status bvh_node(const hs_accel *a, const hs_accel_node *n, hs_accel_node_info *out,
                          hs_err *err) {
    (void)a;
    const hs_bvh_node *bn = n->ref;
    if (!bn) return hs_fail(err, HS_ERR_INTERNAL, "no node (depth %u)", n->depth);
    uint32_t k = hs_bvh_kind(bn);
    out->nchildren = 0;
    out->nprims = 0;
    out->prims = NULL;
    if (k < 3) {
        if (!bn->p.child)
            return hs_fail(err, HS_ERR_INTERNAL, "inner node without children at depth %u",
                           n->depth);
        out->kind = HS_ACCEL_INNER;
        out->nchildren = 2;
        for (int i = 0; i < 2; i++)
            out->child[i] = (hs_accel_node){&bn->p.child[i], bn->p.child[i].box, n->depth + 1};
        return HS_OK;
    }
    if (k == HS_BVH_LEAF) {
        out->kind = HS_ACCEL_LEAF;
        out->nprims = bn->count;
        out->prims = bn->p.refs;
        return HS_OK;
    }
    if (k == HS_BVH_UNBUILT) {
        out->kind = HS_ACCEL_UNBUILT;
        return HS_OK;
    }
    return hs_fail(err, HS_ERR_INTERNAL, "node of unknown kind %u at depth %u", k, n->depth);
}

static hs_accel_kind kind_of(uint32_t k) {
    return k < 3 ? HS_ACCEL_INNER : k == HS_BVH_LEAF ? HS_ACCEL_LEAF : HS_ACCEL_UNBUILT;
}

static hs_accel_kind bvh_expand(hs_accel *a, const hs_accel_node *n, hs_counters *c) {
    hs_err err;
    hs_status st;
    return kind_of(expand_node(tree(a), (hs_bvh_node *)n->ref, c, &err, &st));
}

static hs_status bvh_expand_all(hs_accel *a, hs_counters *c, hs_err *err) {
    hs_bvh *t = tree(a);
    if (!t->unbuilt) return HS_OK;
    size_t cap = 256, sp = 0;
    hs_bvh_node **st = malloc(cap * sizeof *st);
    if (!st) return hs_fail(err, HS_ERR_NOMEM, "out of memory (expand all)");
    st[sp++] = &t->root;
    hs_status s = HS_OK;
    while (sp && s == HS_OK) {
        hs_bvh_node *n = st[--sp];
        uint32_t k = expand_node(t, n, c, err, &s);
        if (s != HS_OK) break;
        if (k < 3) {
            if (sp + 2 > cap) {
                hs_bvh_node **g = realloc(st, 2 * cap * sizeof *st);
                if (!g) {
                    s = hs_fail(err, HS_ERR_NOMEM, "out of memory (expand all)");
                    break;
                }
                st = g;
                cap *= 2;
            }
            st[sp++] = &n->p.child[1];
            st[sp++] = &n->p.child[0];
        }
    }
    free(st);
    return s;
}

static void bvh_stats(const hs_accel *a, hs_accel_stats *s) {
    const hs_bvh *t = tree(a);
    s->nodes = t->nodes;
    s->leaves = t->leaves;
    s->refs = t->refs;
    s->unbuilt = t->unbuilt;
    s->depth_max = t->depth_max;
    s->build_seconds = t->build_seconds;
    s->expand_seconds = t->expand_seconds;
}

/* Calls f on every built leaf (depth first); 0 on OOM. */
static int each_leaf(const hs_bvh *t, int (*f)(void *, const hs_bvh_node *), void *arg) {
    size_t cap = 256, sp = 0;
    const hs_bvh_node **st = malloc(cap * sizeof *st);
    if (!st) return 0;
    st[sp++] = &t->root;
    int ok = 1;
    while (sp && ok) {
        const hs_bvh_node *n = st[--sp];
        uint32_t k = hs_bvh_kind(n);
        if (k == HS_BVH_LEAF) {
            ok = f(arg, n);
        } else if (k < 3) {
            if (sp + 2 > cap) {
                const hs_bvh_node **g = realloc(st, 2 * cap * sizeof *st);
                if (!g) {
                    ok = 0;
                    break;
                }
                st = g;
                cap *= 2;
            }
            st[sp++] = &n->p.child[1];
            st[sp++] = &n->p.child[0];
        }
    }
    free(st);
    return ok;
}

typedef struct seen_arg {
    uint32_t *cnt; /* per primitive: leaves that list it (saturating) */
    uint32_t n;
    uint64_t distinct;
    const hs_tri *tris;
    uint32_t bad_prim; /* a reference outside its leaf's box, or out of range */
} seen_arg;

static int count_refs(void *arg, const hs_bvh_node *n) {
    seen_arg *s = arg;
    for (uint32_t i = 0; i < n->count; i++) {
        uint32_t p = n->p.refs[i];
        if (p >= s->n) {
            s->bad_prim = p;
            return 1;
        }
        if (s->cnt[p] == 0) s->distinct++;
        if (s->cnt[p] < UINT32_MAX) s->cnt[p]++;
        if (s->tris && s->bad_prim == HS_NONE) {
            hs_aabb b = hs_tri_bounds(&s->tris[p]), x = n->box;
            if (b.lo.x < x.lo.x || b.lo.y < x.lo.y || b.lo.z < x.lo.z || b.hi.x > x.hi.x ||
                b.hi.y > x.hi.y || b.hi.z > x.hi.z)
                s->bad_prim = p;
        }
    }
    return 1;
}

static uint64_t bvh_distinct(const hs_accel *a) {
    const hs_bvh *t = tree(a);
    seen_arg s = {calloc((size_t)t->h->ntris + 1, sizeof(uint32_t)), t->h->ntris, 0, NULL, HS_NONE};
    if (!s.cnt) return 0;
    each_leaf(t, count_refs, &s);
    free(s.cnt);
    return s.distinct;
}

/* Beyond hs_accel_validate: every leaf's box contains its primitives'
 * bounds, no primitive is in two leaves, and with nothing unbuilt every
 * primitive is in exactly one (degenerate ones included). */
static hs_status bvh_validate(const hs_accel *a, hs_err *err) {
    const hs_bvh *t = tree(a);
    seen_arg s = {calloc((size_t)t->h->ntris + 1, sizeof(uint32_t)), t->h->ntris, 0, t->h->tris,
                  HS_NONE};
    if (!s.cnt) return hs_fail(err, HS_ERR_NOMEM, "out of memory (BVH validate)");
    hs_status st = HS_OK;
    if (!each_leaf(t, count_refs, &s)) {
        st = hs_fail(err, HS_ERR_NOMEM, "out of memory (BVH validate)");
    } else if (s.bad_prim != HS_NONE) {
        st = hs_fail(err, HS_ERR_INTERNAL,
                     "BVH: primitive %u is outside the box of a leaf that lists it", s.bad_prim);
    } else {
        for (uint32_t i = 0; i < t->h->ntris; i++) {
            if (s.cnt[i] > 1) {
                st = hs_fail(err, HS_ERR_INTERNAL, "BVH: primitive %u is in %u leaves", i,
                             s.cnt[i]);
                break;
            }
            if (!t->unbuilt && s.cnt[i] == 0) {
                st = hs_fail(err, HS_ERR_INTERNAL, "BVH: primitive %u is in no leaf", i);
                break;
            }
        }
    }
    free(s.cnt);
    return st;
}

static void bvh_destroy(hs_accel *a) {
    if (a->owns_impl) hs__bvh_free(tree(a));
    a->impl = NULL;
}

static const hs_accel_ops bvh_ops = {
    "bvh",      bvh_intersect,  bvh_occluded, bvh_root,     bvh_node,     NULL,
    bvh_expand, bvh_expand_all, bvh_stats,    bvh_distinct, bvh_validate, bvh_destroy,
};

int hs__bvh_is(const hs_accel *a) { return a && a->ops == &bvh_ops; }

hs_status hs__bvh_accel(hs_bvh *t, const hs_accel_builder *b, const hs_accel_params *p,
                        hs_accel **out, hs_err *err) {
    hs_accel *a = calloc(1, sizeof *a);
    if (!a) {
        hs__bvh_free(t);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    }
    a->ops = &bvh_ops;
    a->builder = b;
    a->hier = t->h;
    a->bounds = t->root.box;
    a->params = *p;
    a->params.max_depth = t->max_depth;
    a->impl = t;
    a->owns_impl = 1;
    *out = a;
    return HS_OK;
}

hs_status hs__bvh_check_params(const hs_accel_builder *b, const hs_hier *h, hs_accel_params *p,
                               hs_err *err) {
    if (p->max_depth == 0) p->max_depth = HS_BVH_DEPTH_CAP;
    if (p->max_depth > HS_BVH_DEPTH_MAX)
        return hs_fail(err, HS_ERR_INPUT, "%s: max depth %u is above %u", b->name, p->max_depth,
                       HS_BVH_DEPTH_MAX);
    if (h->ntris >= (1u << 30))
        return hs_fail(err, HS_ERR_LIMIT, "%s: %u primitives (at most 2^30 - 1)", b->name,
                       h->ntris);
    if (!(p->sah.k_i > 0) || !(p->sah.c_i >= 0))
        return hs_fail(err, HS_ERR_INPUT, "%s: SAH constants must have K_I > 0, C_I >= 0", b->name);
    return HS_OK;
}
