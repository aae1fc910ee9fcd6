/* builders/kd_trace.c: watertight ray/triangle test (ray.h), k-d traversal
 * and brute force (see kd_trace.h). */
#include "kd_trace.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The edge functions must be evaluated exactly as written (one rounding per
 * product and per difference) for the watertightness argument to hold. */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif

/* gamma(3) = 3 eps / (1 - 3 eps), eps = 2^-24: the relative error of a
 * slab distance (subtraction, reciprocal, product). */
#define GAMMA3 (3.0f * 0x1p-24f / (1.0f - 3.0f * 0x1p-24f))
#define ROOT_FAR (1.0f + 2.0f * GAMMA3)
/* Relative margin of the node interval decisions (>= 4 gamma(3)). */
#define NODE_HI (1.0f + 0x1p-20f)
#define NODE_LO (1.0f - 0x1p-20f)
/* A stacked node is skipped only if it starts beyond t_best * TERM: far
 * above the rounding of both the plane distances and the hit distance. */
#define TERM (1.0f + 0x1p-16f)
/* Stack entries: one per inner level at most; trees are <= 200 deep. */
#define STACK_MAX 256

/* ==== ray set-up and the triangle test ================================ */

int hs_ray_prepare(const hs_ray *ray, hs_ray_pre *p) {
    float o[3] = {ray->org.x, ray->org.y, ray->org.z};
    float d[3] = {ray->dir.x, ray->dir.y, ray->dir.z};
    for (int a = 0; a < 3; a++) {
        if (!isfinite(o[a]) || !isfinite(d[a])) return 0;
        /* A component whose reciprocal overflows (|d| < 2^-128, subnormal)
         * is taken as zero, keeping its sign: the slab distances would be
         * (x - o) * inf = inf for planes the ray does reach (fuzz_kd found
         * a ray with d.x = 1.9e-39 that brute force saw hit a vertex at
         * x = 0 and every tree missed). The ray moves by under 2^-128 t
         * across that axis, and tree and brute force see the same ray. */
        if (fabsf(d[a]) < 0x1p-128f) d[a] = copysignf(0.0f, d[a]);
        p->org[a] = o[a];
        p->dir[a] = d[a];
        p->inv[a] = 1.0f / d[a]; /* +-inf for +-0: the sign is kept */
        p->neg[a] = signbit(d[a]) ? 1 : 0;
    }
    if (isnan(ray->tmin) || isnan(ray->tmax)) return 0;
    float ax = fabsf(d[0]), ay = fabsf(d[1]), az = fabsf(d[2]);
    int kz = ax >= ay ? (ax >= az ? 0 : 2) : (ay >= az ? 1 : 2);
    if (d[kz] == 0.0f) return 0;
    int kx = kz + 1 == 3 ? 0 : kz + 1;
    int ky = kx + 1 == 3 ? 0 : kx + 1;
    if (d[kz] < 0.0f) { /* keep the winding: swap x and y */
        int s = kx;
        kx = ky;
        ky = s;
    }
    p->kx = kx;
    p->ky = ky;
    p->kz = kz;
    p->sx = d[kx] / d[kz];
    p->sy = d[ky] / d[kz];
    p->sz = 1.0f / d[kz];
    return 1;
}

/* The test proper, inlined into the leaf loops. The vertex components are
 * read through the triangle's float storage (hs_tri is 9 packed floats) so
 * that the permuted axes index memory directly. */
_Static_assert(sizeof(hs_tri) == 9 * sizeof(float), "hs_tri must be 9 packed floats");

#if defined(__GNUC__)
#define HS_INLINE inline __attribute__((always_inline))
#else
#define HS_INLINE inline
#endif
/* The sign of the hit distance of the ray through triangle f (9 floats),
 * recomputed in double precision in the same sheared frame: 1 if the hit
 * lies ahead of the origin (t > 0). Called only when the float t is within
 * its error bound of zero (tri_test). */
static int t_ahead_double(const hs_ray_pre *p, const float *f) {
    const int kx = p->kx, ky = p->ky, kz = p->kz;
    const double ox = p->org[kx], oy = p->org[ky], oz = p->org[kz];
    const double sx = p->sx, sy = p->sy, sz = p->sz;
    const double Az = f[kz] - oz, Bz = f[3 + kz] - oz, Cz = f[6 + kz] - oz;
    const double ax = (f[kx] - ox) - sx * Az, ay = (f[ky] - oy) - sy * Az;
    const double bx = (f[3 + kx] - ox) - sx * Bz, by = (f[3 + ky] - oy) - sy * Bz;
    const double cx = (f[6 + kx] - ox) - sx * Cz, cy = (f[6 + ky] - oy) - sy * Cz;
    const double U = cx * by - cy * bx, V = ax * cy - ay * cx, W = bx * ay - by * ax;
    const double det = U + V + W;
    if (det == 0.0) return 0;
    const double T = U * (sz * Az) + V * (sz * Bz) + W * (sz * Cz);
    return det > 0.0 ? T > 0.0 : T < 0.0;
}

static HS_INLINE int tri_test(const hs_ray_pre *p, const hs_tri *tri, float tmin, float tmax,
                              float *tout, float *uout, float *vout) {
    const float *f = &tri->v[0].x;
    const int kx = p->kx, ky = p->ky, kz = p->kz;
    const float ox = p->org[kx], oy = p->org[ky], oz = p->org[kz];
    const float Az = f[kz] - oz, Bz = f[3 + kz] - oz, Cz = f[6 + kz] - oz;
    const float ax = (f[kx] - ox) - p->sx * Az, ay = (f[ky] - oy) - p->sy * Az;
    const float bx = (f[3 + kx] - ox) - p->sx * Bz, by = (f[3 + ky] - oy) - p->sy * Bz;
    const float cx = (f[6 + kx] - ox) - p->sx * Cz, cy = (f[6 + ky] - oy) - p->sy * Cz;
    float U = cx * by - cy * bx;
    float V = ax * cy - ay * cx;
    float W = bx * ay - by * ax;
    /* A nonzero float edge value has the exact sign (rounding is monotonic),
     * so mixed signs are a miss before any fallback. */
    if ((U < 0.0f || V < 0.0f || W < 0.0f) && (U > 0.0f || V > 0.0f || W > 0.0f)) return 0;
    if (U == 0.0f || V == 0.0f || W == 0.0f) {
        /* Products of two floats are exact in double; one rounding left. */
        U = (float)((double)cx * (double)by - (double)cy * (double)bx);
        V = (float)((double)ax * (double)cy - (double)ay * (double)cx);
        W = (float)((double)bx * (double)ay - (double)by * (double)ax);
        if ((U < 0.0f || V < 0.0f || W < 0.0f) && (U > 0.0f || V > 0.0f || W > 0.0f)) return 0;
    }
    const float det = U + V + W;
    if (det == 0.0f) return 0;
    const float T = U * (p->sz * Az) + V * (p->sz * Bz) + W * (p->sz * Cz);
    if (det > 0.0f ? T < 0.0f : T > 0.0f) return 0; /* behind the origin */
    float t = T / det + 0.0f;                       /* -0 becomes +0 */
    if (!(t >= tmin && t <= tmax)) return 0;
    /* t must be above zero for certain (compare Pharr, Jakob and Humphreys,
     * pbrt 3rd ed., section 3.9.6): T sums three products that cancel when
     * the triangle's plane passes near the ray origin, and with vertices far
     * larger than their distance to the ray (a sliver of 10^8 units seen
     * edge-on) rounding can turn a hit behind the origin into one ahead of
     * it, far outside the triangle (found by fuzz_kd). dT bounds the error
     * of t from the errors of the translated and sheared vertices, of the
     * edge functions and of T. Where t <= dT, the sign of t is decided
     * again in double precision (errors 2^-29 of the float ones), so that
     * a ray leaving a closed surface from just inside still hits it
     * (tests/test_kd_trace.c split_planes) while the false hit goes. Only
     * hit candidates pay for the bound; very few for the recomputation. */
    {
        const float g2 = 2.0f * 0x1p-24f / (1.0f - 2.0f * 0x1p-24f);
        const float g5 = 5.0f * 0x1p-24f / (1.0f - 5.0f * 0x1p-24f);
        const float maxZt = fmaxf(fabsf(Az), fmaxf(fabsf(Bz), fabsf(Cz))) * fabsf(p->sz);
        const float maxXt = fmaxf(fabsf(ax), fmaxf(fabsf(bx), fabsf(cx)));
        const float maxYt = fmaxf(fabsf(ay), fmaxf(fabsf(by), fabsf(cy)));
        const float dZ = GAMMA3 * maxZt, dX = g5 * (maxXt + maxZt), dY = g5 * (maxYt + maxZt);
        const float dE = 2.0f * (g2 * maxXt * maxYt + dY * maxXt + dX * maxYt);
        const float maxE = fmaxf(fabsf(U), fmaxf(fabsf(V), fabsf(W)));
        const float dT = 3.0f * (GAMMA3 * maxE * maxZt + dE * maxZt + dZ * maxE) / fabsf(det);
        if (!(t > dT) && !t_ahead_double(p, f)) return 0;
    }
    /* Rounding can give a zero-area triangle a sliver of sheared area. */
    if (hs_tri_degenerate(tri)) return 0;
    *tout = t;
    *uout = V / det;
    *vout = W / det;
    return 1;
}

int hs_ray_tri(const hs_ray_pre *p, const hs_tri *tri, float tmin, float tmax, float *tout,
               float *uout, float *vout) {
    return tri_test(p, tri, tmin, tmax, tout, uout, vout);
}

static void hit_clear(hs_hit *hit, float tmax) {
    hit->t = tmax;
    hit->u = hit->v = 0.0f;
    hit->prim = HS_NONE;
    hit->flags = 0;
}

int hs_intersect_tri(const hs_ray *ray, const hs_tri *tri, hs_hit *hit) {
    hit_clear(hit, ray->tmax);
    hs_ray_pre p;
    if (!hs_ray_prepare(ray, &p)) return 0;
    float tmin = ray->tmin > 0.0f ? ray->tmin : 0.0f, t, u, v;
    if (!hs_ray_tri(&p, tri, tmin, ray->tmax, &t, &u, &v)) return 0;
    hit->t = t;
    hit->u = u;
    hit->v = v;
    hit->prim = 0;
    return 1;
}

/* Brute force over tris[0..n) on a prepared ray; ties to the lower index. */
static int brute(const hs_tri *tris, uint32_t n, const hs_ray_pre *p, float tmin, hs_hit *hit) {
    float best = hit->t;
    uint32_t bp = HS_NONE;
    for (uint32_t i = 0; i < n; i++) {
        float t, u, v;
        /* Same rule as the traversal: closer, or first at equal t. */
        if (tri_test(p, &tris[i], tmin, best, &t, &u, &v) && (t < best || bp == HS_NONE)) {
            best = t;
            bp = i;
            hit->u = u;
            hit->v = v;
        }
    }
    hit->t = best;
    hit->prim = bp;
    return bp != HS_NONE;
}

int hs_brute_intersect(const hs_hier *h, const hs_ray *ray, hs_hit *hit) {
    hit_clear(hit, ray->tmax);
    hs_ray_pre p;
    if (!hs_ray_prepare(ray, &p)) return 0;
    float tmin = ray->tmin > 0.0f ? ray->tmin : 0.0f;
    return brute(h->tris, h->ntris, &p, tmin, hit);
}

/* ==== k-d traversal =================================================== */

/* Slab test against the root box. A ray parallel to a slab (direction +0
 * or -0) is inside it or not for all t: its origin decides (with
 * inv = -inf, an origin on the face would give 0 * -inf = NaN for one
 * bound and -inf for the other). The exit is enlarged by 1 + 2 gamma(3)
 * (Ize 2013), so that rounding never loses a ray that touches the box. */
static HS_INLINE int clip_box(const hs_aabb *b, const hs_ray_pre *p, float *t0, float *t1) {
    const float lo[3] = {b->lo.x, b->lo.y, b->lo.z}, hi[3] = {b->hi.x, b->hi.y, b->hi.z};
    float n0 = *t0, n1 = *t1;
    for (int a = 0; a < 3; a++) {
        if (p->dir[a] == 0.0f) {
            if (p->org[a] < lo[a] || p->org[a] > hi[a]) return 0;
            continue;
        }
        float tn = (lo[a] - p->org[a]) * p->inv[a];
        float tf = (hi[a] - p->org[a]) * p->inv[a];
        if (tn > tf) {
            float s = tn;
            tn = tf;
            tf = s;
        }
        tf *= ROOT_FAR;
        if (tn > n0) n0 = tn;
        if (tf < n1) n1 = tf;
    }
    *t0 = n0;
    *t1 = n1;
    return n0 <= n1;
}

typedef struct entry {
    hs_kd_node *n;
    float t0, t1;
} entry;

/* The traversal. any = 1 (a constant at both call sites, so each gets its
 * own copy without the other's test): stop at the first hit found. */
static HS_INLINE int traverse(hs_kd_tree *t, const hs_ray *ray, hs_hit *hit, hs_counters *ctr,
                              hs_ray_cost *cost, const int any) {
    hit_clear(hit, ray->tmax);
    uint32_t nv = 0, nt = 0;
    hs_ray_pre p;
    const hs_hier *h = t->hier;
    int ok = hs_ray_prepare(ray, &p);
    const float tmin = ray->tmin > 0.0f ? ray->tmin : 0.0f;
    float t0 = tmin, t1 = ray->tmax;
    if (!ok || !h->ntris || !t->root || !clip_box(&t->bounds, &p, &t0, &t1)) goto done;
    {
        const hs_tri *tris = h->tris;
        float best = ray->tmax, bu = 0.0f, bv = 0.0f;
        uint32_t bp = HS_NONE;
        entry stk[STACK_MAX];
        unsigned sp = 0;
        hs_kd_node *n = t->root;
        for (;;) {
            uint32_t k = hs_kd_kind(n);
            if (__builtin_expect(k == HS_KD_UNBUILT, 0)) {
                k = hs_kd_expand(t, n, ctr);
                if (k == HS_KD_UNBUILT) goto fallback;
            }
            nv++;
            if (k < 3) {
                hs_kd_node *ch = n->p.child;
                /* A zero direction component (+0 or -0) needs no branch:
                 * inv = +-inf makes ts = +-inf, so the interval tests send
                 * the ray to the side its origin is on, and an origin in
                 * the plane gives ts = 0 * inf = NaN, which fails both
                 * tests: both children, with the whole interval. */
                const float ts = (n->u.split - p.org[k]) * p.inv[k];
                const int f = p.neg[k]; /* child entered first */
                if (ts > t1 * NODE_HI) {
                    n = &ch[f];
                } else if (ts < t0 * NODE_LO) {
                    n = &ch[f ^ 1];
                } else {
                    if (sp == STACK_MAX) goto fallback;
                    stk[sp++] = (entry){&ch[f ^ 1], ts > t0 ? ts : t0, t1};
                    if (ts < t1) t1 = ts;
                    n = &ch[f];
                }
                continue;
            }
            if (k == HS_KD_LEAF) {
                const uint32_t cnt = n->u.count;
                const uint32_t *refs = n->p.refs;
                nt += cnt;
                for (uint32_t i = 0; i < cnt; i++) {
                    const uint32_t pr = refs[i];
                    float th, u, v;
                    if (tri_test(&p, &tris[pr], tmin, best, &th, &u, &v) &&
                        (th < best || pr < bp)) {
                        best = th;
                        bp = pr;
                        bu = u;
                        bv = v;
                        if (any) {
                            nt -= cnt - 1 - i; /* the tests not made */
                            break;
                        }
                    }
                }
                if (any && bp != HS_NONE) break;
            }
            /* Next node on the stack that starts before the best hit. Entries
             * are not sorted: a ray in a split plane stacks the above child
             * with the whole interval, below entries pushed later that start
             * further on. So a node starting beyond the hit is skipped, not
             * taken as the end (the stack is at most ~200 deep). */
            while (sp && stk[sp - 1].t0 > best * TERM) sp--;
            if (!sp) break;
            sp--;
            n = stk[sp].n;
            t0 = stk[sp].t0;
            t1 = stk[sp].t1;
        }
        hit->t = best;
        hit->u = bu;
        hit->v = bv;
        hit->prim = bp;
        goto done;
    }
fallback:
    hit_clear(hit, ray->tmax);
    hit->flags = HS_HIT_FALLBACK;
    brute(h->tris, h->ntris, &p, tmin, hit);
    nt += h->ntris;
done:
    HS_COUNT(ctr, rays, 1);
    HS_COUNT(ctr, nodes_visited, nv);
    HS_COUNT(ctr, tris_tested, nt);
    HS_COUNT(ctr, hits, hit->prim != HS_NONE);
    if (cost) {
        cost->nodes = nv;
        cost->tris = nt;
    }
    return hit->prim != HS_NONE;
}

int hs_kd_intersect_cost(hs_kd_tree *t, const hs_ray *ray, hs_hit *hit, hs_counters *ctr,
                         hs_ray_cost *cost) {
    return traverse(t, ray, hit, ctr, cost, 0);
}

int hs_kd_intersect(hs_kd_tree *t, const hs_ray *ray, hs_hit *hit, hs_counters *ctr) {
    return hs_kd_intersect_cost(t, ray, hit, ctr, NULL);
}

int hs_kd_occluded(hs_kd_tree *t, const hs_ray *ray, hs_counters *ctr, hs_ray_cost *cost) {
    hs_hit hit;
    return traverse(t, ray, &hit, ctr, cost, 1);
}
