/* builders/bvh_inst_walk.c: `bvh-instanced` traversal (world-space top
 * level, local-space bottom levels with inflated boxes, world triangles),
 * the one-tree walk, figures and validation (see bvh_inst.h and
 * docs/builders.md "bvh-instanced"). */
#include <float.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "bvh_inst.h"
#include "bvh_inst_int.h"
#include "bvh_slab.h"

_Static_assert(sizeof(uintptr_t) >= 8, "walk handles pack two 31-bit indices");

/* ==== traversal ========================================================= */

/* Float roundings of v towards -inf and +inf. */
static float down(double v) {
    float f = (float)v;
    return (double)f > v ? nextafterf(f, -INFINITY) : f;
}
static float up(double v) {
    float f = (float)v;
    return (double)f < v ? nextafterf(f, INFINITY) : f;
}

static ibvh *impl(const hs_accel *a) { return hs__bvh_inst_impl(a); }

typedef struct best_hit {
    float best; /* float rounding of bestd: prunes */
    double bestd;
    uint32_t bp;
    float u, v;
    uint32_t nodes, tris;
} best_hit;

static inline void leaf_tris(const hs_tri *tris, const hs__bvh_tray *r, const inode *n,
                             const uint32_t *refs, uint32_t base, best_hit *b) {
    for (uint32_t i = 0; i < n->count; i++) {
        double th;
        float u, v;
        uint32_t p = base + refs[n->first + i];
        b->tris++;
        if (hs_ray_tri_d(&r->pre, &tris[p], r->tmin, b->best, &th, &u, &v) &&
            (th < b->bestd || (th == b->bestd && p < b->bp))) {
            b->bestd = th;
            b->best = (float)th;
            b->bp = p;
            b->u = u;
            b->v = v;
        }
    }
}

/* An inlined instance: its world-space BVH with the world ray, as bvh.c. */
static void trace_world(const hs_tri *tris, const hs__bvh_tray *r, const itree *t, uint32_t base,
                        int any, best_hit *b) {
    struct {
        uint32_t n;
        float tn;
    } st[HS_BVH_STACK];
    int sp = 0;
    uint32_t n = 0;
    float tn;
    if (!hs__bvh_box_test(&t->n[0].box, r, any ? b->best : b->best * HS__BVH_TIE_SLACK, &tn))
        return;
    for (;;) {
        const inode *x = &t->n[n];
        b->nodes++;
        if (x->kind == HS_BVH_LEAF) {
            leaf_tris(tris, r, x, t->refs, base, b);
            if (any && b->bp != HS_NONE) return;
        } else {
            uint32_t nr = x->first + (uint32_t)r->pre.neg[x->kind],
                     fr = x->first + 1 - (uint32_t)r->pre.neg[x->kind];
            float tnn, tnf, lim = any ? b->best : b->best * HS__BVH_TIE_SLACK;
            int hn = hs__bvh_box_test(&t->n[nr].box, r, lim, &tnn),
                hf = hs__bvh_box_test(&t->n[fr].box, r, lim, &tnf);
            if (hn && hf) {
                st[sp].n = fr;
                st[sp].tn = tnf;
                sp++;
                n = nr;
                continue;
            }
            if (hn || hf) {
                n = hn ? nr : fr;
                continue;
            }
        }
        for (;;) {
            if (sp == 0) return;
            sp--;
            if (st[sp].tn <= b->best * HS__BVH_TIE_SLACK) break;
        }
        n = st[sp].n;
    }
}

/* The ray in an instance's local space (double). */
typedef struct lray {
    double o[3], d[3], inv[3];
    int neg[3];
    double delta; /* box inflation */
    double tmin;
} lray;

static void lray_make(const iinst *in, const hs__bvh_tray *r, lray *l) {
    double w[3], d[3];
    for (int k = 0; k < 3; k++) w[k] = r->pre.od[k] - in->tr[k];
    for (int k = 0; k < 3; k++) {
        const double *I = &in->inv[3 * k];
        l->o[k] = I[0] * w[0] + I[1] * w[1] + I[2] * w[2];
        d[k] = I[0] * r->pre.dd[0] + I[1] * r->pre.dd[1] + I[2] * r->pre.dd[2];
        l->d[k] = d[k];
        l->inv[k] = 1.0 / d[k];
        l->neg[k] = signbit(d[k]) != 0;
    }
    double om = hs__vmax3(l->o);
    l->delta = in->dgeom + in->kap2 * (in->mag_l + in->dgeom + 2 * om) +
               in->korg * (hs__vmax3(r->pre.od) + in->mag_tr) + 0x1p-48 * (in->mag_l + om);
    if (hs__bvh_inst_no_inflate) l->delta = 0;
    l->tmin = r->tmin;
}

/* Double slab test of box b inflated by delta (NaN lanes, a ray in a face
 * plane, keep the running bound, as bvh_slab.h's double form). */
static inline int lbox_hit(const hs_aabb *bx, const lray *l, double tmax, double *tnear) {
    double t0 = l->tmin, t1 = tmax;
    for (int k = 0; k < 3; k++) {
        double lo = (double)hs_vget(bx->lo, k) - l->delta,
               hi = (double)hs_vget(bx->hi, k) + l->delta;
        double nr = l->neg[k] ? hi : lo, fr = l->neg[k] ? lo : hi;
        double a = (nr - l->o[k]) * l->inv[k] * (1 - 0x1p-50),
               f = (fr - l->o[k]) * l->inv[k] * (1 + 0x1p-50);
        if (a > t0) t0 = a;
        if (f < t1) t1 = f;
    }
    *tnear = t0;
    return t0 <= t1;
}

/* The float form of the local ray when it is safe: every non-zero
 * direction component in [2^-100, 2^100] (no overflowing inverse, relative
 * rounding) and the magnitudes below 2^100 (face - org stays finite). The
 * float ray o_f + t d_f is within 2^-24 (|o'| + t |d'|) <= 2^-24 (2 |o'| +
 * |local| + delta) of the double one where the double one meets an
 * inflated box, so delta grows by 2^-22 of that (twice: the float
 * inflation's own rounding too). 0: use the double test. */
static int lray_float(const lray *l, const iinst *in, hs__bvh_tray *f, __m128 *dv) {
    double om = hs__vmax3(l->o);
    if (!(om < 0x1p100) || !(in->mag_l < 0x1p100) || !(l->delta < 0x1p100)) return 0;
    float o[3], iv[3];
    int ng[3];
    for (int k = 0; k < 3; k++) {
        double d = l->d[k], a = fabs(d);
        if (a != 0 && !(a >= 0x1p-100 && a <= 0x1p100)) return 0;
        o[k] = (float)l->o[k];
        iv[k] = 1.0f / (float)d;
        ng[k] = l->neg[k];
    }
    memset(f, 0, sizeof *f);
    for (int k = 0; k < 3; k++) f->pre.neg[k] = ng[k];
    f->org = _mm_setr_ps(o[0], o[1], o[2], 0.0f);
    f->inv = _mm_setr_ps(iv[0], iv[1], iv[2], 0.0f);
    f->neg = _mm_castsi128_ps(_mm_setr_epi32(-ng[0], -ng[1], -ng[2], 0));
    f->tmin = (float)l->tmin;
    double df = l->delta + 0x1p-22 * (2 * om + in->mag_l + l->delta) + 0x1p-140;
    if (hs__bvh_inst_no_inflate) df = 0;
    *dv = _mm_set1_ps(up(df));
    return 1;
}

/* The local BVH with the float local ray (lray_float) and boxes inflated
 * by dv; the world triangles with the world ray. */
static void trace_local_f(const hs_tri *tris, const hs__bvh_tray *r, const hs__bvh_tray *lr,
                          __m128 dv, const iinst *in, const itree *t, int any, best_hit *b) {
    struct {
        uint32_t n;
        float tn;
    } st[HS_BVH_STACK];
    int sp = 0;
    uint32_t n = 0;
    float tn;
    if (!hs__bvh_box_hit_fi(&t->n[0].box, lr, any ? b->best : b->best * HS__BVH_TIE_SLACK, &tn, dv))
        return;
    for (;;) {
        const inode *x = &t->n[n];
        b->nodes++;
        if (x->kind == HS_BVH_LEAF) {
            leaf_tris(tris, r, x, t->refs, in->prim_first, b);
            if (any && b->bp != HS_NONE) return;
        } else {
            uint32_t nr = x->first + (uint32_t)lr->pre.neg[x->kind],
                     fr = x->first + 1 - (uint32_t)lr->pre.neg[x->kind];
            float tnn, tnf, lim = any ? b->best : b->best * HS__BVH_TIE_SLACK;
            int hn = hs__bvh_box_hit_fi(&t->n[nr].box, lr, lim, &tnn, dv),
                hf = hs__bvh_box_hit_fi(&t->n[fr].box, lr, lim, &tnf, dv);
            if (hn && hf) {
                st[sp].n = fr;
                st[sp].tn = tnf;
                sp++;
                n = nr;
                continue;
            }
            if (hn || hf) {
                n = hn ? nr : fr;
                continue;
            }
        }
        for (;;) {
            if (sp == 0) return;
            sp--;
            if (st[sp].tn <= b->best * HS__BVH_TIE_SLACK) break;
        }
        n = st[sp].n;
    }
}

/* A transformed instance: its local BVH with the local ray and inflated
 * boxes, the world triangles with the world ray. */
static void trace_local(const hs_tri *tris, const hs__bvh_tray *r, const iinst *in, const itree *t,
                        int any, best_hit *b) {
    lray l;
    lray_make(in, r, &l);
    hs__bvh_tray lf;
    __m128 dv;
    if (!hs__bvh_inst_force_double && lray_float(&l, in, &lf, &dv)) {
        trace_local_f(tris, r, &lf, dv, in, t, any, b);
        return;
    }
    struct {
        uint32_t n;
        double tn;
    } st[HS_BVH_STACK];
    int sp = 0;
    uint32_t n = 0;
    double tn;
    if (!lbox_hit(&t->n[0].box, &l, any ? b->best : (double)b->best * HS__BVH_TIE_SLACK, &tn))
        return;
    for (;;) {
        const inode *x = &t->n[n];
        b->nodes++;
        if (x->kind == HS_BVH_LEAF) {
            leaf_tris(tris, r, x, t->refs, in->prim_first, b);
            if (any && b->bp != HS_NONE) return;
        } else {
            uint32_t nr = x->first + (uint32_t)l.neg[x->kind],
                     fr = x->first + 1 - (uint32_t)l.neg[x->kind];
            double tnn, tnf, lim = any ? b->best : (double)b->best * HS__BVH_TIE_SLACK;
            int hn = lbox_hit(&t->n[nr].box, &l, lim, &tnn),
                hf = lbox_hit(&t->n[fr].box, &l, lim, &tnf);
            if (hn && hf) {
                st[sp].n = fr;
                st[sp].tn = tnf;
                sp++;
                n = nr;
                continue;
            }
            if (hn || hf) {
                n = hn ? nr : fr;
                continue;
            }
        }
        for (;;) {
            if (sp == 0) return;
            sp--;
            if (st[sp].tn <= (double)b->best * HS__BVH_TIE_SLACK) break;
        }
        n = st[sp].n;
    }
}

static int inst_trace(hs_accel *a, const hs_ray *ray, int any, hs_hit *hit, hs_counters *c,
                      hs_ray_cost *cost) {
    ibvh *x = impl(a);
    const hs_tri *tris = x->h->tris;
    hs_hit local;
    if (!hit) hit = &local;
    hit->t = ray->tmax;
    hit->u = hit->v = 0.0f;
    hit->prim = HS_NONE;
    hit->flags = 0;
    best_hit b = {ray->tmax, INFINITY, HS_NONE, 0, 0, 0, 0};
    hs__bvh_tray r;
    if (hs__bvh_tray_init(ray, &r)) {
        float om = fmaxf(fmaxf(fabsf(r.pre.org[0]), fabsf(r.pre.org[1])), fabsf(r.pre.org[2]));
        r.wide = !(hs__bvh_box_mag(&x->top.n[0].box) + om < 0x1p127f);
        for (int k = 0; k < 3; k++) r.wide |= r.pre.dir[k] != 0.0f && isinf(r.pre.inv[k]);
        struct {
            uint32_t n;
            float tn;
        } st[HS_BVH_STACK];
        int sp = 0;
        uint32_t n = 0;
        float tn;
        const itree *T = &x->top;
        if (!hs__bvh_box_test(&T->n[0].box, &r, b.best, &tn)) goto done;
        for (;;) {
            const inode *nd = &T->n[n];
            b.nodes++;
            if (nd->kind == HS_BVH_LEAF) {
                for (uint32_t j = 0; j < nd->count; j++) {
                    const iinst *in = &x->inst[T->refs[nd->first + j]];
                    float lim = any ? b.best : b.best * HS__BVH_TIE_SLACK, ti;
                    if (nd->count > 1 && !hs__bvh_box_test(&in->wbox, &r, lim, &ti)) continue;
                    if (in->inl)
                        trace_world(tris, &r, &x->trees[in->tree], in->prim_first, any, &b);
                    else
                        trace_local(tris, &r, in, &x->trees[in->tree], any, &b);
                    if (any && b.bp != HS_NONE) goto done;
                }
            } else {
                uint32_t nr = nd->first + (uint32_t)r.pre.neg[nd->kind],
                         fr = nd->first + 1 - (uint32_t)r.pre.neg[nd->kind];
                float tnn, tnf, lim = any ? b.best : b.best * HS__BVH_TIE_SLACK;
                int hn = hs__bvh_box_test(&T->n[nr].box, &r, lim, &tnn),
                    hf = hs__bvh_box_test(&T->n[fr].box, &r, lim, &tnf);
                if (hn && hf) {
                    st[sp].n = fr;
                    st[sp].tn = tnf;
                    sp++;
                    n = nr;
                    continue;
                }
                if (hn || hf) {
                    n = hn ? nr : fr;
                    continue;
                }
            }
            for (;;) {
                if (sp == 0) goto done;
                sp--;
                if (st[sp].tn <= b.best * HS__BVH_TIE_SLACK) break;
            }
            n = st[sp].n;
        }
    }
done:;
    int got = b.bp != HS_NONE;
    if (got) {
        hit->t = b.best;
        hit->prim = b.bp;
        hit->u = b.u;
        hit->v = b.v;
    }
    HS_COUNT(c, rays, 1);
    HS_COUNT(c, nodes_visited, b.nodes);
    HS_COUNT(c, tris_tested, b.tris);
    HS_COUNT(c, hits, got);
    if (cost) {
        cost->nodes = b.nodes;
        cost->tris = b.tris;
    }
    return got;
}

static int inst_intersect(hs_accel *a, const hs_ray *r, hs_hit *hit, hs_counters *c,
                          hs_ray_cost *cost) {
    return inst_trace(a, r, 0, hit, c, cost);
}

static int inst_occluded(hs_accel *a, const hs_ray *r, hs_counters *c, hs_ray_cost *cost) {
    return inst_trace(a, r, 1, NULL, c, cost);
}

/* ==== walk ============================================================== */

enum { TAG_TOP = 1, TAG_CHAIN = 2, TAG_INST = 3 };

static const void *enc(uint32_t tag, uint32_t a, uint32_t b) {
    return (const void *)(uintptr_t)(((uint64_t)a << 33) | ((uint64_t)b << 2) | tag);
}
static void dec(const void *ref, uint32_t *tag, uint32_t *a, uint32_t *b) {
    uint64_t v = (uint64_t)(uintptr_t)ref;
    *tag = (uint32_t)(v & 3);
    *b = (uint32_t)((v >> 2) & 0x7fffffffu);
    *a = (uint32_t)(v >> 33);
}

static hs_aabb clip(hs_aabb b, hs_aabb p) {
    b.lo = hs_vmax(b.lo, p.lo);
    b.hi = hs_vmin(b.hi, p.hi);
    return b;
}

/* The world region of node k of instance i's bottom BVH below a parent
 * region P: the world box of the transformed local box, rounded outward
 * by ewalk, within the instance's world box and P. */
static hs_aabb region(const ibvh *x, uint32_t i, uint32_t k, hs_aabb P) {
    const iinst *in = &x->inst[i];
    const hs_aabb lb = x->trees[in->tree].n[k].box;
    hs_aabb w;
    if (in->inl) {
        w = lb;
    } else {
        double c[3], e[3];
        for (int j = 0; j < 3; j++) {
            c[j] = 0.5 * ((double)hs_vget(lb.lo, j) + (double)hs_vget(lb.hi, j));
            e[j] = 0.5 * ((double)hs_vget(lb.hi, j) - (double)hs_vget(lb.lo, j));
        }
        float lo[3], hi[3];
        for (int r = 0; r < 3; r++) {
            const double *A = &in->A[3 * r];
            double wc = A[0] * c[0] + A[1] * c[1] + A[2] * c[2] + in->tr[r];
            double we = fabs(A[0]) * e[0] + fabs(A[1]) * e[1] + fabs(A[2]) * e[2];
            double s = (fabs(wc) + we) * 0x1p-50 + in->ewalk;
            lo[r] = down(wc - we - s);
            hi[r] = up(wc + we + s);
        }
        w = (hs_aabb){{lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]}};
    }
    return clip(clip(w, in->wbox), P);
}

/* Instance i's bottom root as a walk node below a region P. */
static hs_accel_node inst_root(const ibvh *x, uint32_t i, hs_aabb P, uint32_t depth) {
    return (hs_accel_node){enc(TAG_INST, i, 0), region(x, i, 0, P), depth};
}

/* Top node j as a walk node below a region P (a one-instance leaf is its
 * instance's bottom root). */
static hs_accel_node top_node(const ibvh *x, uint32_t j, hs_aabb P, uint32_t depth) {
    const inode *n = &x->top.n[j];
    if (n->kind == HS_BVH_LEAF && n->count == 1)
        return inst_root(x, x->top.refs[n->first], clip(n->box, P), depth);
    return (hs_accel_node){enc(TAG_TOP, 0, j), clip(n->box, P), depth};
}

static hs_accel_node inst_walk_root(const hs_accel *a) {
    const ibvh *x = impl(a);
    hs_accel_node r = top_node(x, 0, a->bounds, 0);
    r.bounds = a->bounds; /* the root's region is the scene's bounds */
    return r;
}

/* World ids of every instance's leaves (wid[prim_first + leaf offset]). */
static const uint32_t *world_ids(const ibvh *xc) {
    ibvh *x = (ibvh *)xc;
    uint32_t *w = __atomic_load_n(&x->wid, __ATOMIC_ACQUIRE);
    if (w) return w;
    pthread_mutex_lock(&x->lock);
    if (!x->wid) {
        w = hs_trymalloc(((size_t)x->h->ntris + 1) * sizeof *w);
        if (w) {
            for (uint32_t i = 0; i < x->ninst; i++) {
                const iinst *in = &x->inst[i];
                const itree *t = &x->trees[in->tree];
                for (uint32_t k = 0; k < t->nrefs && k < in->ntris; k++)
                    w[in->prim_first + k] = in->prim_first + t->refs[k];
            }
            __atomic_store_n(&x->wid, w, __ATOMIC_RELEASE);
        }
    }
    w = x->wid;
    pthread_mutex_unlock(&x->lock);
    return w;
}

static hs_status inst_node(const hs_accel *a, const hs_accel_node *n, hs_accel_node_info *out,
                           hs_err *err) {
    const ibvh *x = impl(a);
    uint32_t tag, ia, ib;
    dec(n->ref, &tag, &ia, &ib);
    out->nchildren = 0;
    out->nprims = 0;
    out->prims = NULL;
    uint32_t d = n->depth + 1;
    if (tag == TAG_TOP && ib < x->top.nn) {
        const inode *t = &x->top.n[ib];
        if (t->kind < 3) {
            out->kind = HS_ACCEL_INNER;
            out->nchildren = 2;
            out->child[0] = top_node(x, t->first, n->bounds, d);
            out->child[1] = top_node(x, t->first + 1, n->bounds, d);
            return HS_OK;
        }
        if (t->count == 0) {
            out->kind = HS_ACCEL_LEAF;
            return HS_OK;
        }
        tag = TAG_CHAIN; /* a leaf of k > 1 instances: chain link 0 */
        ia = ib;
        ib = 0;
    }
    if (tag == TAG_CHAIN && ia < x->top.nn && x->top.n[ia].kind == HS_BVH_LEAF &&
        ib + 1 < x->top.n[ia].count) {
        const inode *t = &x->top.n[ia];
        const uint32_t *ids = x->top.refs + t->first;
        out->kind = HS_ACCEL_INNER;
        out->nchildren = 2;
        out->child[0] = inst_root(x, ids[ib], n->bounds, d);
        if (ib + 2 == t->count) {
            out->child[1] = inst_root(x, ids[ib + 1], n->bounds, d);
        } else {
            hs_aabb u = hs_aabb_empty();
            for (uint32_t j = ib + 1; j < t->count; j++) u = hs_aabb_union(u, x->inst[ids[j]].wbox);
            out->child[1] = (hs_accel_node){enc(TAG_CHAIN, ia, ib + 1), clip(u, n->bounds), d};
        }
        return HS_OK;
    }
    if (tag == TAG_INST && ia < x->ninst && ib < x->trees[x->inst[ia].tree].nn) {
        const iinst *in = &x->inst[ia];
        const inode *t = &x->trees[in->tree].n[ib];
        if (t->kind < 3) {
            out->kind = HS_ACCEL_INNER;
            out->nchildren = 2;
            for (uint32_t k = 0; k < 2; k++)
                out->child[k] = (hs_accel_node){enc(TAG_INST, ia, t->first + k),
                                                region(x, ia, t->first + k, n->bounds), d};
            return HS_OK;
        }
        const uint32_t *w = world_ids(x);
        if (!w) return hs_fail(err, HS_ERR_NOMEM, "out of memory (bvh-instanced: leaf ids)");
        out->kind = HS_ACCEL_LEAF;
        out->nprims = t->count;
        out->prims = w + in->prim_first + t->first;
        return HS_OK;
    }
    return hs_fail(err, HS_ERR_INTERNAL, "bvh-instanced: no node %u.%u.%u (depth %u)", tag, ia, ib,
                   n->depth);
}

static hs_accel_kind inst_expand(hs_accel *a, const hs_accel_node *n, hs_counters *c) {
    (void)c;
    hs_accel_node_info in;
    hs_err err;
    if (inst_node(a, n, &in, &err) != HS_OK) return HS_ACCEL_UNBUILT;
    return in.kind;
}

static hs_status inst_expand_all(hs_accel *a, hs_counters *c, hs_err *err) {
    (void)a;
    (void)c;
    (void)err;
    return HS_OK; /* eager */
}

static void inst_stats(const hs_accel *a, hs_accel_stats *s) { *s = impl(a)->st; }

static uint64_t inst_distinct(const hs_accel *a) {
    const ibvh *x = impl(a);
    const uint32_t *w = world_ids(x);
    uint8_t *seen = calloc((size_t)x->h->ntris + 1, 1);
    uint64_t n = 0;
    if (w && seen)
        for (uint32_t i = 0; i < x->ninst; i++)
            for (uint32_t k = 0; k < x->inst[i].ntris; k++) {
                uint32_t p = w[x->inst[i].prim_first + k];
                if (p < x->h->ntris && !seen[p]) {
                    seen[p] = 1;
                    n++;
                }
            }
    free(seen);
    return n;
}

/* Beyond hs_accel_validate: every bottom tree references each of its
 * triangles once, and every leaf's region (as walked) contains its world
 * triangles' bounds. */
static hs_status inst_validate(const hs_accel *a, hs_err *err) {
    const ibvh *x = impl(a);
    for (uint32_t i = 0; i < x->ninst; i++) {
        const iinst *in = &x->inst[i];
        if (in->tree >= x->ntrees || x->trees[in->tree].nrefs != in->ntris)
            return hs_fail(err, HS_ERR_INTERNAL,
                           "bvh-instanced: instance %u: %u triangles, its "
                           "BVH references %u",
                           i, in->ntris, in->tree < x->ntrees ? x->trees[in->tree].nrefs : 0);
    }
    size_t cap = 256, sp = 0;
    hs_accel_node *st = malloc(cap * sizeof *st);
    if (!st) return hs_fail(err, HS_ERR_NOMEM, "out of memory (bvh-instanced validate)");
    st[sp++] = inst_walk_root(a);
    hs_status s = HS_OK;
    while (sp && s == HS_OK) {
        hs_accel_node n = st[--sp];
        hs_accel_node_info in;
        s = inst_node(a, &n, &in, err);
        if (s != HS_OK) break;
        if (in.kind == HS_ACCEL_LEAF) {
            for (uint32_t k = 0; k < in.nprims; k++) {
                hs_aabb b = hs_tri_bounds(&x->h->tris[in.prims[k]]), r = n.bounds;
                if (b.lo.x < r.lo.x || b.lo.y < r.lo.y || b.lo.z < r.lo.z || b.hi.x > r.hi.x ||
                    b.hi.y > r.hi.y || b.hi.z > r.hi.z) {
                    s = hs_fail(err, HS_ERR_INTERNAL,
                                "bvh-instanced: primitive %u lies outside its leaf's region "
                                "(depth %u)",
                                in.prims[k], n.depth);
                    break;
                }
            }
            continue;
        }
        if (sp + in.nchildren > cap) {
            hs_accel_node *g = realloc(st, 2 * cap * sizeof *st);
            if (!g) {
                s = hs_fail(err, HS_ERR_NOMEM, "out of memory (bvh-instanced validate)");
                break;
            }
            st = g;
            cap *= 2;
        }
        for (uint32_t k = 0; k < in.nchildren; k++) st[sp++] = in.child[k];
    }
    free(st);
    return s;
}

static void inst_destroy(hs_accel *a) {
    if (a->owns_impl) hs__bvh_inst_free(impl(a));
    a->impl = NULL;
}

const hs_accel_ops hs__bvh_inst_ops = {
    "bvh",       inst_intersect,  inst_occluded, inst_walk_root, inst_node,     NULL,
    inst_expand, inst_expand_all, inst_stats,    inst_distinct,  inst_validate, inst_destroy,
};
