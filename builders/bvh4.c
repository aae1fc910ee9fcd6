/* builders/bvh4.c: the 4-wide BVH, an hs_accel structure ("bvh4") made by
 * collapsing a built binary BVH (builders/bvh.h), and its registry entry
 * `bvh4-binned` (the collapse of `bvh-binned`). Private to builders/; the
 * header of the structure is this comment.
 *
 * Collapse (eager): a binary inner node becomes a 4-wide node whose
 * children are found by opening, while it has fewer than 4 children, the
 * inner child of largest surface area (ties: the first), which is replaced
 * in place by its two children (the standard collapse, e.g. Wald, Benthin
 * & Boulos 2008 "Getting rid of packets"; Embree's BVH4 builders). Each
 * child that stays inner is collapsed the same way; binary leaves are kept
 * as they are (their references copied, in depth-first order, into one
 * array). So every primitive is in exactly one leaf, as in the binary
 * tree, and every child box is a binary node's box: boxes nest.
 * Counters of a build: the binary build's work (candidates, events, sorts,
 * sift, prims_touched), then the collapse's: refinements = binary inner
 * nodes opened (replaced by their children, the binary tree being the
 * collapse's input hierarchy) and candidates += the children compared to
 * choose each one. nodes, leaves, leaf_refs and depth_max are those of
 * the 4-wide output (the binary tree is freed once collapsed).
 *
 * Node: 128 bytes, 64-aligned: the four child boxes in SoA (lo.x, lo.y,
 * lo.z, hi.x, hi.y, hi.z, four lanes each), four child codes (an inner
 * node's index, or HS4_LEAF | a leaf's index), the child count (2..4);
 * unused slots hold the inverted box (lo +inf, hi -inf), never hit.
 *
 * Traversal: stack-based; one SSE slab test of the four child boxes,
 * lane by lane the arithmetic of bvh.c's box test (near faces by the
 * direction's signs, (face - org) * inv, near distances rounded down by
 * 1 - 2 gamma_3 and far ones up by 1 + 2 gamma_3, NaN lanes from 0 * inf
 * keeping the running bound), and the same double test where float would
 * overflow (face - org beyond 2^127, or 1 / dir of a component near
 * 2^-128); hit children visited nearest entry first (sorted by entry
 * distance); boxes culled against the best hit widened by the same tie
 * slack as bvh.c; the triangle test hs_ray_tri_d with ray.h's tie rule
 * (double t, then the lower primitive). The culling is conservative and
 * the hit order-independent, so closest hits are those of the binary tree
 * and of brute force, bit for bit.
 *
 * Ownership: the structure owns its node, leaf and reference arrays and
 * borrows the hierarchy, which must outlive it. Eager only; read-only
 * after the build: tracing and walking may run on any number of threads.
 * Complexity: the collapse O(binary nodes) time, 128 bytes per 4-wide
 * node + 8 per leaf + 4 per reference; a trace O(depth) nodes per hit
 * candidate. SSE2 (x86-64's baseline). */
#include <emmintrin.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "accel_registry.h"
#include "bvh.h"

#define HS4_LEAF 0x80000000u
/* A trace pushes at most 3 entries per level. */
#define HS4_STACK (3 * HS_BVH_DEPTH_MAX + 8)

typedef struct b4node {
    float b[6][4];     /* lo.x lo.y lo.z hi.x hi.y hi.z of children 0..3 */
    uint32_t child[4]; /* inner index, or HS4_LEAF | leaf index */
    uint32_t n;        /* children: 2..4 */
    uint32_t depth;    /* of this node (root 0) */
    uint32_t pad[2];
} b4node;

typedef struct b4leaf {
    uint32_t off, count; /* refs[off .. off + count) */
} b4leaf;

typedef struct hs_bvh4 {
    const hs_hier *h;
    hs_aabb root_box;
    float root_mag; /* largest |coordinate| of root_box */
    uint32_t root;  /* code of the root */
    b4node *nodes;
    b4leaf *leaves;
    uint32_t *refs;
    uint32_t nnodes, nleaves, nrefs, depth_max;
    double build_seconds;
} hs_bvh4;

static void bvh4_free(hs_bvh4 *t) {
    if (!t) return;
    free(t->nodes);
    free(t->leaves);
    free(t->refs);
    free(t);
}

static hs_aabb slot_box(const b4node *n, unsigned i) {
    hs_aabb b = {{n->b[0][i], n->b[1][i], n->b[2][i]}, {n->b[3][i], n->b[4][i], n->b[5][i]}};
    return b;
}

/* ==== collapse ========================================================== */

typedef struct cx {
    hs_bvh4 *t;
    uint32_t cap_nodes, cap_leaves, cap_refs;
    uint64_t opened, compared;
} cx;

/* Code of the 4-wide subtree made from binary node n at depth. */
static hs_status collapse(cx *x, const hs_bvh_node *n, unsigned depth, uint32_t *code,
                          hs_err *err) {
    hs_bvh4 *t = x->t;
    if (depth > t->depth_max) t->depth_max = depth;
    uint32_t k = hs_bvh_kind(n);
    if (k == HS_BVH_LEAF) {
        if (t->nleaves >= x->cap_leaves || n->count > x->cap_refs - t->nrefs)
            return hs_fail(err, HS_ERR_INTERNAL, "bvh4: binary tree larger than its stats");
        b4leaf *l = &t->leaves[t->nleaves];
        l->off = t->nrefs;
        l->count = n->count;
        if (n->count) memcpy(&t->refs[t->nrefs], n->p.refs, (size_t)n->count * sizeof *t->refs);
        t->nrefs += n->count;
        *code = HS4_LEAF | t->nleaves++;
        return HS_OK;
    }
    if (k >= 3) return hs_fail(err, HS_ERR_INTERNAL, "bvh4: unbuilt node in the binary tree");
    const hs_bvh_node *kid[4] = {&n->p.child[0], &n->p.child[1], NULL, NULL};
    unsigned m = 2;
    while (m < 4) {
        int best = -1;
        double ba = -1.0;
        for (unsigned i = 0; i < m; i++) {
            if (hs_bvh_kind(kid[i]) >= 3) continue;
            double a = hs_aabb_area(kid[i]->box);
            if (a > ba) {
                ba = a;
                best = (int)i;
            }
        }
        x->compared += m;
        if (best < 0) break;
        const hs_bvh_node *g = kid[best]->p.child;
        for (unsigned i = m; i > (unsigned)best + 1; i--) kid[i] = kid[i - 1];
        kid[best] = &g[0];
        kid[best + 1] = &g[1];
        m++;
        x->opened++;
    }
    if (t->nnodes >= x->cap_nodes)
        return hs_fail(err, HS_ERR_INTERNAL, "bvh4: binary tree larger than its stats");
    uint32_t me = t->nnodes++;
    b4node *nd = &t->nodes[me];
    memset(nd, 0, sizeof *nd);
    nd->n = m;
    nd->depth = depth;
    for (unsigned i = 0; i < 4; i++) {
        hs_aabb b = i < m ? kid[i]->box
                          : (hs_aabb){{INFINITY, INFINITY, INFINITY},
                                      {-INFINITY, -INFINITY, -INFINITY}};
        for (int a = 0; a < 3; a++) {
            nd->b[a][i] = hs_vget(b.lo, a);
            nd->b[3 + a][i] = hs_vget(b.hi, a);
        }
    }
    for (unsigned i = 0; i < m; i++) {
        uint32_t cc;
        hs_status st = collapse(x, kid[i], depth + 1, &cc, err);
        if (st != HS_OK) return st;
        t->nodes[me].child[i] = cc; /* (nodes never move: sized up front) */
    }
    *code = me;
    return HS_OK;
}

/* ==== traversal ========================================================= */

#define GAMMA3 (3.0f * 0x1p-24f / (1.0f - 3.0f * 0x1p-24f))
static const float far_up = 1.0f + 2.0f * GAMMA3, near_down = 1.0f - 2.0f * GAMMA3;
#define TIE_SLACK (1.0f + 0x1p-16f) /* as bvh.c: ties must survive the culling */

typedef struct tray4 {
    hs_ray_pre pre;
    __m128 org[3], inv[3];
    int nr[3], fr[3]; /* SoA rows of the near and far faces per axis, in floats */
    float tmin;
    int wide; /* the double slab test */
} tray4;

/* The four child boxes of n against the ray up to tmax: a lane mask of
 * hits (bit i: child i) and their entry distances. _mm_max_ps / min_ps
 * return their second operand when a lane is NaN, so a NaN (the ray in a
 * face plane) keeps the running bound, as bvh.c's max_ss / min_ss do. */
static inline int box4(const b4node *n, const tray4 *r, float tmax, float tn[4]) {
    const __m128 nd = _mm_set1_ps(near_down), fu = _mm_set1_ps(far_up);
    const float *b = n->b[0]; /* rows at r->nr[k], r->fr[k] floats (unrolled: z, y, x) */
    __m128 az = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(b + r->nr[2]), r->org[2]), r->inv[2]);
    __m128 fz = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(b + r->fr[2]), r->org[2]), r->inv[2]);
    __m128 ay = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(b + r->nr[1]), r->org[1]), r->inv[1]);
    __m128 fy = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(b + r->fr[1]), r->org[1]), r->inv[1]);
    __m128 ax = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(b + r->nr[0]), r->org[0]), r->inv[0]);
    __m128 fx = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(b + r->fr[0]), r->org[0]), r->inv[0]);
    __m128 t0 = _mm_max_ps(_mm_mul_ps(az, nd), _mm_set1_ps(r->tmin));
    __m128 t1 = _mm_min_ps(_mm_mul_ps(fz, fu), _mm_set1_ps(tmax));
    t0 = _mm_max_ps(_mm_mul_ps(ay, nd), t0);
    t1 = _mm_min_ps(_mm_mul_ps(fy, fu), t1);
    t0 = _mm_max_ps(_mm_mul_ps(ax, nd), t0);
    t1 = _mm_min_ps(_mm_mul_ps(fx, fu), t1);
    _mm_storeu_ps(tn, t0);
    /* Empty slots (lo +inf, hi -inf) never pass: their near distance is
     * +inf and far -inf for either direction sign, +-0 included. */
    return _mm_movemask_ps(_mm_cmple_ps(t0, t1));
}

/* The same in double for one box (bvh.c's box_hit_d on an SoA lane). */
static int box1_d(const float lo[3], const float hi[3], const tray4 *r, float tmax, float *tnear) {
    double t0 = r->tmin, t1 = tmax;
    for (int k = 0; k < 3; k++) {
        double l = lo[k], h = hi[k];
        double nr = r->pre.neg[k] ? h : l, fr = r->pre.neg[k] ? l : h;
        double a = (nr - r->pre.od[k]) * r->pre.invd[k] * (1 - 0x1p-50),
               f = (fr - r->pre.od[k]) * r->pre.invd[k] * (1 + 0x1p-50);
        if (a > t0) t0 = a;
        if (f < t1) t1 = f;
    }
    *tnear = (float)t0;
    return t0 <= t1;
}

static int box4_d(const b4node *n, const tray4 *r, float tmax, float tn[4]) {
    int mask = 0;
    for (unsigned i = 0; i < n->n; i++) {
        float lo[3] = {n->b[0][i], n->b[1][i], n->b[2][i]},
              hi[3] = {n->b[3][i], n->b[4][i], n->b[5][i]};
        if (box1_d(lo, hi, r, tmax, &tn[i])) mask |= 1 << i;
    }
    return mask;
}

static inline int box4_test(const b4node *n, const tray4 *r, float tmax, float tn[4]) {
    return __builtin_expect(r->wide, 0) ? box4_d(n, r, tmax, tn) : box4(n, r, tmax, tn);
}

/* The root box (a scalar test through the same double / float forms). */
static int root_hit(const hs_aabb *b, const tray4 *r, float tmax) {
    float lo[3] = {b->lo.x, b->lo.y, b->lo.z}, hi[3] = {b->hi.x, b->hi.y, b->hi.z}, tn;
    if (r->wide) return box1_d(lo, hi, r, tmax, &tn);
    double t0 = r->tmin, t1 = tmax;
    for (int k = 0; k < 3; k++) {
        float nr = r->pre.neg[k] ? hi[k] : lo[k], fr = r->pre.neg[k] ? lo[k] : hi[k];
        float a = (nr - r->pre.org[k]) * r->pre.inv[k] * near_down,
              f = (fr - r->pre.org[k]) * r->pre.inv[k] * far_up;
        if (a > t0) t0 = a; /* NaN: keeps the bound */
        if (f < t1) t1 = f;
    }
    return t0 <= t1;
}

static float box_mag(const hs_aabb *b) {
    float m = 0;
    for (int k = 0; k < 3; k++) {
        float x = fabsf(hs_vget(b->lo, k)), y = fabsf(hs_vget(b->hi, k));
        if (x > m) m = x;
        if (y > m) m = y;
    }
    return m;
}

typedef struct sentry {
    uint32_t code;
    float tn;
} sentry;

static int trace(const hs_bvh4 *t, const tray4 *r, float tmax, int any, hs_hit *hit,
                 hs_ray_cost *cost) {
    const hs_tri *tris = t->h->tris;
    sentry st[HS4_STACK];
    int sp = 0;
    float best = tmax;
    double bestd = INFINITY;
    uint32_t bp = HS_NONE, nodes = 0, ntris = 0;
    uint32_t cur = t->root;
    if (!root_hit(&t->root_box, r, best)) goto done;
    for (;;) {
        nodes++;
        if (cur & HS4_LEAF) {
            const b4leaf *l = &t->leaves[cur & ~HS4_LEAF];
            const uint32_t *ref = t->refs + l->off;
            for (uint32_t i = 0; i < l->count; i++) {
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
            const b4node *n = &t->nodes[cur];
            float tn[4];
            int mask = box4_test(n, r, any ? best : best * TIE_SLACK, tn);
            if (mask) {
                sentry e[4];
                int m = 0;
                for (unsigned bits = (unsigned)mask; bits; bits &= bits - 1) {
                    int i = __builtin_ctz(bits);
                    sentry s = {n->child[i], tn[i]};
                    int j = m++;
                    while (j > 0 && e[j - 1].tn > s.tn) {
                        e[j] = e[j - 1];
                        j--;
                    }
                    e[j] = s;
                }
                for (int j = m - 1; j > 0; j--) st[sp++] = e[j];
                cur = e[0].code;
                continue;
            }
        }
        for (;;) {
            if (sp == 0) goto done;
            sp--;
            if (st[sp].tn <= best * TIE_SLACK) break;
        }
        cur = st[sp].code;
    }
done:
    hit->t = best;
    hit->prim = bp;
    cost->nodes = nodes;
    cost->tris = ntris;
    return bp != HS_NONE;
}

static hs_bvh4 *tree4(const hs_accel *a) { return (hs_bvh4 *)a->impl; }

static int bvh4_trace(hs_accel *a, const hs_ray *ray, int any, hs_hit *hit, hs_counters *c,
                      hs_ray_cost *cost) {
    const hs_bvh4 *t = tree4(a);
    hs_hit local;
    if (!hit) hit = &local;
    hit->t = ray->tmax;
    hit->u = hit->v = 0.0f;
    hit->prim = HS_NONE;
    hit->flags = 0;
    hs_ray_cost rc = {0, 0};
    tray4 r;
    int got = 0;
    if (hs_ray_prepare(ray, &r.pre)) {
        for (int k = 0; k < 3; k++) {
            r.org[k] = _mm_set1_ps(r.pre.org[k]);
            r.inv[k] = _mm_set1_ps(r.pre.inv[k]);
            r.nr[k] = 4 * (k + 3 * r.pre.neg[k]);
            r.fr[k] = 4 * (k + 3 * (1 - r.pre.neg[k]));
        }
        r.tmin = ray->tmin > 0.0f ? ray->tmin : 0.0f;
        float om = fmaxf(fmaxf(fabsf(r.pre.org[0]), fabsf(r.pre.org[1])), fabsf(r.pre.org[2]));
        r.wide = !(t->root_mag + om < 0x1p127f);
        for (int k = 0; k < 3; k++) r.wide |= r.pre.dir[k] != 0.0f && isinf(r.pre.inv[k]);
        got = trace(t, &r, ray->tmax, any, hit, &rc);
    }
    HS_COUNT(c, rays, 1);
    HS_COUNT(c, nodes_visited, rc.nodes);
    HS_COUNT(c, tris_tested, rc.tris);
    HS_COUNT(c, hits, got);
    if (cost) *cost = rc;
    return got;
}

static int bvh4_intersect(hs_accel *a, const hs_ray *r, hs_hit *hit, hs_counters *c,
                          hs_ray_cost *cost) {
    return bvh4_trace(a, r, 0, hit, c, cost);
}

static int bvh4_occluded(hs_accel *a, const hs_ray *r, hs_counters *c, hs_ray_cost *cost) {
    return bvh4_trace(a, r, 1, NULL, c, cost);
}

/* ==== walk ============================================================== */

/* Handles: the child code + 1 (never NULL). */
static const void *handle(uint32_t code) { return (const void *)((uintptr_t)code + 1); }
static uint32_t code_of(const void *ref) { return (uint32_t)((uintptr_t)ref - 1); }

static hs_accel_node bvh4_root(const hs_accel *a) {
    const hs_bvh4 *t = tree4(a);
    hs_accel_node n = {handle(t->root), t->root_box, 0};
    return n;
}

static hs_status bvh4_node(const hs_accel *a, const hs_accel_node *n, hs_accel_node_info *out,
                           hs_err *err) {
    const hs_bvh4 *t = tree4(a);
    out->nchildren = 0;
    out->nprims = 0;
    out->prims = NULL;
    if (!n->ref) return hs_fail(err, HS_ERR_INTERNAL, "bvh4: no node (depth %u)", n->depth);
    uint32_t code = code_of(n->ref);
    if (code & HS4_LEAF) {
        uint32_t i = code & ~HS4_LEAF;
        if (i >= t->nleaves)
            return hs_fail(err, HS_ERR_INTERNAL, "bvh4: leaf %u of %u at depth %u", i, t->nleaves,
                           n->depth);
        out->kind = HS_ACCEL_LEAF;
        out->nprims = t->leaves[i].count;
        out->prims = t->refs + t->leaves[i].off;
        return HS_OK;
    }
    if (code >= t->nnodes)
        return hs_fail(err, HS_ERR_INTERNAL, "bvh4: node %u of %u at depth %u", code, t->nnodes,
                       n->depth);
    const b4node *nd = &t->nodes[code];
    if (nd->n < 2 || nd->n > 4)
        return hs_fail(err, HS_ERR_INTERNAL, "bvh4: node with %u children at depth %u", nd->n,
                       n->depth);
    out->kind = HS_ACCEL_INNER;
    out->nchildren = nd->n;
    for (unsigned i = 0; i < nd->n; i++)
        out->child[i] = (hs_accel_node){handle(nd->child[i]), slot_box(nd, i), n->depth + 1};
    return HS_OK;
}

static hs_accel_kind bvh4_expand(hs_accel *a, const hs_accel_node *n, hs_counters *c) {
    (void)c;
    (void)a;
    return code_of(n->ref) & HS4_LEAF ? HS_ACCEL_LEAF : HS_ACCEL_INNER;
}

static hs_status bvh4_expand_all(hs_accel *a, hs_counters *c, hs_err *err) {
    (void)a, (void)c, (void)err;
    return HS_OK; /* eager */
}

static void bvh4_stats(const hs_accel *a, hs_accel_stats *s) {
    const hs_bvh4 *t = tree4(a);
    s->nodes = (uint64_t)t->nnodes + t->nleaves;
    s->leaves = t->nleaves;
    s->refs = t->nrefs;
    s->unbuilt = 0;
    s->depth_max = t->depth_max;
    s->build_seconds = t->build_seconds;
    s->expand_seconds = 0;
}

static uint64_t bvh4_distinct(const hs_accel *a) {
    const hs_bvh4 *t = tree4(a);
    uint8_t *seen = calloc((size_t)t->h->ntris + 1, 1);
    if (!seen) return 0;
    uint64_t d = 0;
    for (uint32_t i = 0; i < t->nrefs; i++) {
        uint32_t p = t->refs[i];
        if (p < t->h->ntris && !seen[p]) {
            seen[p] = 1;
            d++;
        }
    }
    free(seen);
    return d;
}

static int tri_in(const hs_tri *tri, const hs_aabb *x) {
    hs_aabb b = hs_tri_bounds(tri);
    return !(b.lo.x < x->lo.x || b.lo.y < x->lo.y || b.lo.z < x->lo.z || b.hi.x > x->hi.x ||
             b.hi.y > x->hi.y || b.hi.z > x->hi.z);
}

/* Beyond hs_accel_validate: every leaf is the child of exactly one slot
 * (or the root), its box (the parent's slot) contains its primitives'
 * bounds, every inner node but the root has one parent, and every
 * primitive is in exactly one leaf. */
static hs_status bvh4_validate(const hs_accel *a, hs_err *err) {
    const hs_bvh4 *t = tree4(a);
    uint32_t n = t->h->ntris;
    uint8_t *seen = calloc((size_t)n + 1, 1);
    uint8_t *lp = calloc((size_t)t->nleaves + 1, 1), *np = calloc((size_t)t->nnodes + 1, 1);
    hs_status st = HS_OK;
    if (!seen || !lp || !np) {
        st = hs_fail(err, HS_ERR_NOMEM, "out of memory (bvh4 validate)");
        goto out;
    }
    /* Parents of leaves and nodes, with the box each leaf is tested in. */
    for (uint32_t i = 0; i <= t->nnodes && st == HS_OK; i++) {
        int root = i == t->nnodes;
        unsigned m = root ? 1 : t->nodes[i].n;
        for (unsigned j = 0; j < m && st == HS_OK; j++) {
            uint32_t code = root ? t->root : t->nodes[i].child[j];
            hs_aabb box = root ? t->root_box : slot_box(&t->nodes[i], j);
            if (!(code & HS4_LEAF)) {
                if (code >= t->nnodes || np[code]++)
                    st = hs_fail(err, HS_ERR_INTERNAL, "bvh4: node %u has two parents or none",
                                 code);
                continue;
            }
            uint32_t li = code & ~HS4_LEAF;
            if (li >= t->nleaves || lp[li]++) {
                st = hs_fail(err, HS_ERR_INTERNAL, "bvh4: leaf %u listed twice", li);
                break;
            }
            const b4leaf *l = &t->leaves[li];
            if (l->off > t->nrefs || l->count > t->nrefs - l->off) {
                st = hs_fail(err, HS_ERR_INTERNAL, "bvh4: leaf %u outside the references", li);
                break;
            }
            for (uint32_t r = 0; r < l->count; r++) {
                uint32_t p = t->refs[l->off + r];
                if (p >= n || seen[p]++) {
                    st = hs_fail(err, HS_ERR_INTERNAL, "bvh4: primitive %u is in two leaves", p);
                    break;
                }
                if (!tri_in(&t->h->tris[p], &box)) {
                    st = hs_fail(err, HS_ERR_INTERNAL,
                                 "bvh4: primitive %u is outside the box of its leaf", p);
                    break;
                }
            }
        }
    }
    for (uint32_t i = 0; i < n && st == HS_OK; i++)
        if (!seen[i]) st = hs_fail(err, HS_ERR_INTERNAL, "bvh4: primitive %u is in no leaf", i);
    for (uint32_t i = 0; i < t->nleaves && st == HS_OK; i++)
        if (!lp[i]) st = hs_fail(err, HS_ERR_INTERNAL, "bvh4: leaf %u is unreachable", i);
out:
    free(seen);
    free(lp);
    free(np);
    return st;
}

static void bvh4_destroy(hs_accel *a) {
    if (a->owns_impl) bvh4_free(tree4(a));
    a->impl = NULL;
}

/* "bvh4", not "bvh": code that reads a "bvh" structure's hs_bvh (the
 * previous frame of bvh-refit / bvh-temporal) refuses this one. */
static const hs_accel_ops bvh4_ops = {
    "bvh4",      bvh4_intersect,  bvh4_occluded, bvh4_root,     bvh4_node,     NULL,
    bvh4_expand, bvh4_expand_all, bvh4_stats,    bvh4_distinct, bvh4_validate, bvh4_destroy,
};

/* ==== the builder ======================================================= */

static void bvh4_defaults(const hs_accel_builder *b, hs_accel_params *p) {
    const hs_accel_builder *bin = b->impl;
    bin->defaults(bin, p);
    p->lazy = 0;
}

static hs_status bvh4_build(const hs_accel_builder *b, const hs_hier *h, const hs_accel_params *pin,
                            hs_counters *c, hs_accel **out, hs_err *err) {
    const hs_accel_builder *bin = b->impl;
    hs_accel_params p = *pin;
    *out = NULL;
    hs_status st = hs__bvh_check_params(b, h, &p, err);
    if (st != HS_OK) return st;
    p.lazy = 0;
    p.prev = NULL;
    double t0 = hs_now();
    hs_counters cb;
    memset(&cb, 0, sizeof cb);
    hs_accel *ba = NULL;
    hs_err e2;
    st = hs_accel_build(bin, h, &p, c ? &cb : NULL, &ba, &e2);
    if (st != HS_OK) return hs_fail(err, st, "%s (a collapsed %s): %s", b->name, bin->name, e2.msg);
    const hs_bvh *bt = ba->impl;
    hs_bvh4 *t = calloc(1, sizeof *t);
    cx x = {t, 0, 0, 0, 0, 0};
    if (t) {
        /* A 4-wide node replaces at least one binary inner node. */
        uint64_t inner = bt->nodes - bt->leaves;
        x.cap_nodes = (uint32_t)inner;
        x.cap_leaves = (uint32_t)bt->leaves;
        x.cap_refs = (uint32_t)bt->refs;
        t->h = h;
        t->root_box = bt->root.box;
        t->root_mag = box_mag(&t->root_box);
        t->nodes = aligned_alloc(64, (inner ? inner : 1) * sizeof *t->nodes);
        t->leaves = malloc((bt->leaves ? bt->leaves : 1) * sizeof *t->leaves);
        t->refs = malloc((bt->refs ? bt->refs : 1) * sizeof *t->refs);
    }
    if (!t || !t->nodes || !t->leaves || !t->refs) {
        bvh4_free(t);
        hs_accel_free(ba);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (%s)", b->name);
    }
    st = collapse(&x, &bt->root, 0, &t->root, err);
    hs_accel_free(ba);
    if (st != HS_OK) {
        bvh4_free(t);
        return st;
    }
    t->build_seconds = hs_now() - t0;
    if (c) {
        /* The binary build's work, the collapse's, the 4-wide output. */
        cb.nodes = (uint64_t)t->nnodes + t->nleaves;
        cb.leaves = t->nleaves;
        cb.leaf_refs = t->nrefs;
        cb.depth_max = t->depth_max;
        cb.refinements += x.opened;
        cb.candidates += x.compared;
        hs_counters_add(c, &cb);
    }
    hs_accel *a = calloc(1, sizeof *a);
    if (!a) {
        bvh4_free(t);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    }
    a->ops = &bvh4_ops;
    a->builder = b;
    a->hier = h;
    a->bounds = t->root_box;
    a->params = p;
    a->impl = t;
    a->owns_impl = 1;
    *out = a;
    return HS_OK;
}

const hs_accel_builder hs__bvh4_binned_builder = {
    "bvh4-binned",
    "bvh",
    "4-wide: bvh-binned collapsed to 4 children per node (SoA boxes, one SSE test)",
    HS__BVH_OPTS_COMMON | HS_AOPT_SAMPLES,
    0,
    bvh4_defaults,
    bvh4_build,
    &hs__bvh_binned_builder};
