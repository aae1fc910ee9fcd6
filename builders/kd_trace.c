/* builders/kd_trace.c: watertight ray/triangle test (ray.h), k-d traversal
 * and brute force (see kd_trace.h). */
#include "kd_trace.h"
#include "ray_exact.h"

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
    double s = 0.0;
    for (int a = 0; a < 3; a++) {
        if (!isfinite(o[a]) || !isfinite(d[a])) return 0;
        /* A component whose reciprocal overflows (|d| < 2^-128, subnormal)
         * is taken as zero, keeping its sign: the slab distances would be
         * (x - o) * inf = inf for planes the ray does reach (fuzz_kd found
         * a ray with d.x = 1.9e-39 that brute force saw hit a vertex at
         * x = 0 and every tree missed). The ray moves by under 2^-128 t
         * across that axis, and tree and brute force see the same ray. It
         * also keeps every product in the triangle test normal (ray_exact.h). */
        if (fabsf(d[a]) < 0x1p-128f) d[a] = copysignf(0.0f, d[a]);
        p->org[a] = o[a];
        p->dir[a] = d[a];
        p->inv[a] = 1.0f / d[a]; /* +-inf for +-0: the sign is kept */
        p->neg[a] = signbit(d[a]) ? 1 : 0;
        p->od[a] = o[a];
        p->dd[a] = d[a];
        p->invd[a] = 1.0 / (double)d[a];
        s += fabs((double)d[a]);
    }
    if (isnan(ray->tmin) || isnan(ray->tmax)) return 0;
    if (!(s > 0.0)) return 0;
    p->dsum = s;
    const double ax = fabs(p->dd[0]), ay = fabs(p->dd[1]), az = fabs(p->dd[2]);
    p->k = ax >= ay ? (ax >= az ? 0 : 2) : (ay >= az ? 1 : 2);
    return 1;
}

/* The test proper, inlined into the leaf loops. hs_tri is 9 packed floats. */
_Static_assert(sizeof(hs_tri) == 9 * sizeof(float), "hs_tri must be 9 packed floats");

#if defined(__GNUC__)
#define HS_INLINE inline __attribute__((always_inline))
#else
#define HS_INLINE inline
#endif

/* Exact sign of one of the four determinants of the test (which = 0, 1, 2:
 * the edge functions U, V, W; 3: T), with its value rounded. Rare: only
 * when the double filter leaves the sign open (ray_exact.h). */
static double exact_det(const hs_ray_pre *p, const float *f, int which) {
    hs__xvec x[3], d;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            hs__two_diff(f[3 * i + k], p->od[k], &x[i].c[k][0], &x[i].c[k][1]);
    for (int k = 0; k < 3; k++) {
        d.c[k][0] = p->dd[k];
        d.c[k][1] = 0.0;
    }
    double v;
    if (which == 3)
        hs__det3_sign(&x[0], &x[1], &x[2], &v);
    else
        hs__det3_sign(&d, &x[(which + 1) % 3], &x[(which + 2) % 3], &v);
    return v;
}

static HS_INLINE int tri_test(const hs_ray_pre *p, const hs_tri *tri, float tmin, float tmax,
                              double *tout, float *uout, float *vout) {
    const float *f = &tri->v[0].x;
    const double ox = p->od[0], oy = p->od[1], oz = p->od[2];
    const double dx = p->dd[0], dy = p->dd[1], dz = p->dd[2];
    /* Vertices relative to the origin: A, B, C (each rounded once at most;
     * exact when the vertex and the origin are within 2^29 of each other
     * in magnitude, i.e. nearly always). */
    const double ax = f[0] - ox, ay = f[1] - oy, az = f[2] - oz;
    const double bx = f[3] - ox, by = f[4] - oy, bz = f[5] - oz;
    const double cx = f[6] - ox, cy = f[7] - oy, cz = f[8] - oz;
    /* Edge functions U = d.(B x C), V = d.(C x A), W = d.(A x B): the ray
     * meets the triangle iff they have no mixed signs and are not all 0
     * (then U + V + W = d.n != 0), at t = T / (U + V + W), T = A.(B x C),
     * with barycentrics (U, V, W) / (U + V + W). */
    /* Error bound of the three (the differences' rounding included): each
     * is a sum of products of three inputs, 7 roundings deep, so its error
     * is below gamma(7) (|d| . (|B| x |C|) summed as absolute values)
     * <= 14 2^-53 s m^2 (s = sum |d_i|, m = the largest |coordinate| of
     * A, B, C); 2^-48 s m^2 has a factor of two to spare for the rounding
     * of the bound itself. No intermediate underflows or overflows
     * (ray_exact.h), so the bound holds for every finite input. */
    const double m = fmax(fmax(fmax(fabs(ax), fabs(ay)), fmax(fabs(az), fabs(bx))),
                          fmax(fmax(fabs(by), fabs(bz)), fmax(fmax(fabs(cx), fabs(cy)), fabs(cz))));
    const double e = 0x1p-48 * p->dsum * m * m;
    /* U first, then V: two certain opposite signs are a miss without the
     * third (most tests are misses). */
    const double bc0 = by * cz - bz * cy, bc1 = bz * cx - bx * cz, bc2 = bx * cy - by * cx;
    double U = dx * bc0 + dy * bc1 + dz * bc2;
    const double ca0 = cy * az - cz * ay, ca1 = cz * ax - cx * az, ca2 = cx * ay - cy * ax;
    double V = dx * ca0 + dy * ca1 + dz * ca2;
    if ((U > e && V < -e) || (U < -e && V > e)) return 0;
    const double ab0 = ay * bz - az * by, ab1 = az * bx - ax * bz, ab2 = ax * by - ay * bx;
    double W = dx * ab0 + dy * ab1 + dz * ab2;
    /* Certain opposite signs: a miss, with no exact arithmetic. */
    if ((U > e || V > e || W > e) && (U < -e || V < -e || W < -e)) return 0;
    if (!(fabs(U) > e)) U = exact_det(p, f, 0);
    if (!(fabs(V) > e)) V = exact_det(p, f, 1);
    if (!(fabs(W) > e)) W = exact_det(p, f, 2);
    if ((U < 0.0 || V < 0.0 || W < 0.0) && (U > 0.0 || V > 0.0 || W > 0.0)) return 0;
    /* All zero: the ray lies in the triangle's plane, or the triangle has
     * zero area (collinear or coincident vertices; then U + V + W = d.n = 0
     * exactly, so no-mixed-signs means all zero). Never a hit. */
    const double det = U + V + W; /* one sign: no cancellation */
    if (det == 0.0) return 0;
    double T = ax * bc0 + ay * bc1 + az * bc2;
    /* Same bound for T = A.(B x C): gamma(7) 6 m^3 < 2^-47 m^3. */
    if (!(fabs(T) > 0x1p-46 * m * m * m)) T = exact_det(p, f, 3);
    if (det > 0.0 ? T < 0.0 : T > 0.0) return 0; /* behind the origin */
    /* t from the barycentric interpolation of the vertices' coordinate
     * along the ray's dominant axis k, not from T / det: T cancels badly
     * when the triangle is small against its distance (a 1 cm object at
     * 5e6 m), while the interpolation is a weighted mean of A_k, B_k, C_k
     * (the weights have one sign), whose error is a tiny fraction of the
     * triangle's extent along k. Clamped at 0 when T says it is ahead. */
    const int k = p->k;
    const double Ak = k == 0 ? ax : (k == 1 ? ay : az), Bk = k == 0 ? bx : (k == 1 ? by : bz),
                 Ck = k == 0 ? cx : (k == 1 ? cy : cz);
    const double num = U * Ak + V * Bk + W * Ck;
    double td = T == 0.0 ? 0.0 : num / (det * p->dd[k]), dt = det;
    /* The mean cancels when the hit is near the origin against the
     * triangle's extent (t ~ 1e-38 on a triangle 30 long: fuzz_kd), and
     * the weights err by up to e each: relative error about
     * e (|A_k| + |B_k| + |C_k|) / |num| + 3 e / |det|. Where that bound is
     * above 2^-30, t = T / (U + V + W) is recomputed from the exact
     * determinants (each rounded once), good to a few ulps of t itself:
     * traversal and brute force order hits by this t, and a node is
     * skipped only if it starts beyond the best t by a relative margin. */
    if (T != 0.0 && !(fabs(num) * 0x1p-30 > e * (fabs(Ak) + fabs(Bk) + fabs(Ck)) &&
                      fabs(det) * 0x1p-30 > 3.0 * e)) {
        const double Ux = exact_det(p, f, 0), Vx = exact_det(p, f, 1), Wx = exact_det(p, f, 2);
        const double Tx = exact_det(p, f, 3);
        dt = Ux + Vx + Wx; /* one sign, no cancellation */
        td = Tx / dt;
        V = Vx;
        W = Wx;
    }
    if (!(td > 0.0)) td = 0.0;
    const float t = (float)td;
    if (!(t >= tmin && t <= tmax)) return 0;
    *tout = td;
    *uout = (float)(V / dt);
    *vout = (float)(W / dt);
    return 1;
}

int hs_ray_tri(const hs_ray_pre *p, const hs_tri *tri, float tmin, float tmax, float *tout,
               float *uout, float *vout) {
    double t;
    if (!tri_test(p, tri, tmin, tmax, &t, uout, vout)) return 0;
    *tout = (float)t;
    return 1;
}

int hs_ray_tri_d(const hs_ray_pre *p, const hs_tri *tri, float tmin, float tmax, double *tout,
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

/* Brute force over tris[0..n) on a prepared ray: the closest hit by the
 * double t, ties to the lower index. */
static int brute(const hs_tri *tris, uint32_t n, const hs_ray_pre *p, float tmin, hs_hit *hit) {
    float best = hit->t;
    double bestd = INFINITY;
    uint32_t bp = HS_NONE;
    for (uint32_t i = 0; i < n; i++) {
        double t;
        float u, v;
        /* Same rule as the traversal: closer, or first at equal t. */
        if (tri_test(p, &tris[i], tmin, best, &t, &u, &v) && t < bestd) {
            bestd = t;
            best = (float)t;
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
        /* In double: lo - org overflows float when the two are of opposite
         * signs near FLT_MAX (a ray from -3e38 to a box at +3e38). */
        float tn = (float)(((double)lo[a] - p->od[a]) * p->invd[a]);
        float tf = (float)(((double)hi[a] - p->od[a]) * p->invd[a]);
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
        /* Hits are ordered by their double t (bestd), pruned by its float
         * rounding (best). */
        float best = ray->tmax, bu = 0.0f, bv = 0.0f;
        double bestd = INFINITY;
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
                /* In double, for the same reason as the root clip; the
                 * rounding to float is monotonic and within the margins. */
                const float ts = (float)(((double)n->u.split - p.od[k]) * p.invd[k]);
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
                    double th;
                    float u, v;
                    if (tri_test(&p, &tris[pr], tmin, best, &th, &u, &v) &&
                        (th < bestd || (th == bestd && pr < bp))) {
                        bestd = th;
                        best = (float)th;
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
