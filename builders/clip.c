/* builders/clip.c: Sutherland-Hodgman clipping of triangles to boxes with
 * error radii and exact side decisions, and the separating-axis
 * triangle/box test, in double.
 *
 * Sides. A vertex's side of a plane is decided by its double coordinate
 * when that is exact (radius 0) or farther from the plane than its
 * radius; otherwise exactly, from what the vertex is (hs_pdef: a triangle
 * vertex, an edge cut by a plane, or the triangle's plane cut by two
 * planes: a float comparison, orient2d or orient3d on the float input).
 * So every clip makes the decisions exact arithmetic would make, and the
 * computed polygon keeps the exact polygon's vertices in order. A vertex
 * found exactly on the plane gets that coordinate exactly (radius 0).
 *
 * Error bound of one intersection (hs_poly_clip_half). The exact polygon's
 * vertices a*, b* lie within radii ra, rb of the computed a, b, on known,
 * strictly opposite sides. With alpha, beta the computed distances to the
 * plane on those sides (clamped at 0: a computed vertex on the wrong side
 * is within its radius of the plane), and s the plane's axis, the exact
 * new vertex is o* = a* + t* (b* - a*), t* = alpha* / (alpha* + beta*),
 * and the computed one o = a + t (b - a), t = alpha / (alpha + beta). Then
 * on an axis k != s
 *   o - o* = (1 - t)(a - a*) + t (b - b*) + (t - t*)(b* - a*) + rounding,
 * and t(alpha, beta) has partial derivatives at most 1 / (alpha + beta) in
 * size, so over the possible exact distances
 *   |t - t*| <= dt = (ra_s + rb_s) / (max(0, alpha - ra_s) + max(0, beta - rb_s))
 * (dt = 1 when that denominator is 0: t and t* both lie in [0, 1]), and
 *   |o_k - o*_k| <= max(ra_k, rb_k) + dt (|b_k - a_k| + ra_k + rb_k)
 *                   + 2^-50 t |b_k - a_k| + 2^-52 |o_k|
 * (the last two: the rounding of t and of the interpolation, several
 * times the 7 and 1 units of 2^-53 they need; none when b_k = a_k, where
 * o_k = a_k exactly). The radius is stored times (1 + 2^-48), which covers
 * the rounding of this formula itself. dt is the amplification: small when
 * the edge crosses the plane steeply, up to |n_s / n_k| for a triangle
 * nearly parallel to the plane. */
#include "clip.h"
#include "sah_eval.h"

#include <math.h>
#include <string.h>

/* (fmin / fmax are library calls where NaN rules apply; no NaN reaches
 * here.) */
static inline double dmax(double a, double b) { return a > b ? a : b; }
static inline double dmin(double a, double b) { return a < b ? a : b; }

static void vset(hs_vec3 *v, int axis, float x) {
    if (axis == 0)
        v->x = x;
    else if (axis == 1)
        v->y = x;
    else
        v->z = x;
}

/* ==== exact signs ========================================================
 * Sums of products of floats, summed exactly as a nonoverlapping expansion
 * (Shewchuk 1997, Grow-Expansion with zero elimination): the sign of the
 * sum is the sign of its largest component. A product of two floats is
 * exact in double (48 bits); one of three is exact as hi + lo with
 * lo = fma(h, z, -hi). Magnitudes stay within double range: |float|^3 <
 * 4e115, and the smallest products' error terms stay above 1e-150. */

static int exp_sign(const double *x, int m) {
    double e[64];
    int n = 0;
    for (int i = 0; i < m; i++) {
        double q = x[i];
        int k = 0;
        for (int j = 0; j < n; j++) {
            double sum = q + e[j], bv = sum - q;
            double err = (q - (sum - bv)) + (e[j] - bv);
            q = sum;
            if (err != 0) e[k++] = err;
        }
        if (q != 0) e[k++] = q;
        n = k;
    }
    return n ? (e[n - 1] > 0) - (e[n - 1] < 0) : 0;
}

int hs_orient2d_exact(float ax, float ay, float bx, float by, float cx, float cy) {
    /* (bx - ax)(cy - ay) - (by - ay)(cx - ax), expanded (the ax ay terms
     * cancel). */
    double t[6] = {(double)bx * cy,  -(double)bx * ay, -(double)ax * cy,
                   -(double)by * cx, (double)by * ax,  (double)ay * cx};
    return exp_sign(t, 6);
}

int hs__orient3d_slow = 0;

/* The float x as a signed integer times 2^e (e its lowest set bit); 0 for
 * a zero; returns 0 for inf or NaN. lo, hi: x's lowest and one past its
 * highest set bit, as powers of two. */
static int float_bits(float x, int64_t *m, int *lo, int *hi) {
    uint32_t u;
    memcpy(&u, &x, sizeof u);
    uint32_t E = (u >> 23) & 0xffu, M = u & 0x7fffffu;
    if (E == 0xffu) return 0;
    if (E) M |= 0x800000u;
    int e = E ? (int)E - 150 : -149;
    if (!M) {
        *m = 0;
        return 1;
    }
    int tz = __builtin_ctz(M);
    M >>= tz;
    e += tz;
    *lo = e;
    *hi = e + 32 - __builtin_clz(M);
    *m = (u >> 31) ? -(int64_t)M : (int64_t)M;
    return 1;
}

/* orient3d in integers: when the twelve coordinates, as integers times
 * 2^kmin (kmin the lowest set bit among them), stay below 2^40, the
 * differences stay below 2^41, each 2x2 minor below 2^83 and the
 * determinant below 2^126: exact in __int128. 2 when that does not hold.
 * Grid-aligned input (the common case of exact zeros, where no float
 * filter can decide) takes this path. */
static int orient3d_int(const hs_vec3 *const P[4]) {
    int64_t m[4][3];
    int lo[4][3], hi[4][3], kmin = INT32_MAX, kmax = INT32_MIN;
    for (int i = 0; i < 4; i++)
        for (int k = 0; k < 3; k++) {
            lo[i][k] = INT32_MAX;
            hi[i][k] = INT32_MIN;
            if (!float_bits(hs_vget(*P[i], k), &m[i][k], &lo[i][k], &hi[i][k])) return 2;
            if (m[i][k]) {
                if (lo[i][k] < kmin) kmin = lo[i][k];
                if (hi[i][k] > kmax) kmax = hi[i][k];
            }
        }
    if (kmin == INT32_MAX) return 0; /* every coordinate 0 */
    if (kmax - kmin > 40) return 2;
    __int128 v[4][3];
    for (int i = 0; i < 4; i++)
        for (int k = 0; k < 3; k++)
            v[i][k] = m[i][k] ? (__int128)m[i][k] * ((__int128)1 << (lo[i][k] - kmin)) : 0;
    __int128 e1[3], e2[3], w[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = v[1][k] - v[0][k];
        e2[k] = v[2][k] - v[0][k];
        w[k] = v[3][k] - v[0][k];
    }
    __int128 det = w[0] * (e1[1] * e2[2] - e1[2] * e2[1]) + w[1] * (e1[2] * e2[0] - e1[0] * e2[2]) +
                   w[2] * (e1[0] * e2[1] - e1[1] * e2[0]);
    return (det > 0) - (det < 0);
}

/* orient3d in double with Shewchuk's (1997) error bound for double input
 * (floats are exact doubles): the sign when |det| exceeds the bound, else
 * 2. */
static int orient3d_filter(const hs_vec3 *a, const hs_vec3 *b, const hs_vec3 *c, const hs_vec3 *d) {
    double adx = (double)a->x - d->x, bdx = (double)b->x - d->x, cdx = (double)c->x - d->x;
    double ady = (double)a->y - d->y, bdy = (double)b->y - d->y, cdy = (double)c->y - d->y;
    double adz = (double)a->z - d->z, bdz = (double)b->z - d->z, cdz = (double)c->z - d->z;
    double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy, cdxady = cdx * ady, adxcdy = adx * cdy;
    double adxbdy = adx * bdy, bdxady = bdx * ady;
    double det = adz * (bdxcdy - cdxbdy) + bdz * (cdxady - adxcdy) + cdz * (adxbdy - bdxady);
    double perm = (fabs(bdxcdy) + fabs(cdxbdy)) * fabs(adz) +
                  (fabs(cdxady) + fabs(adxcdy)) * fabs(bdz) +
                  (fabs(adxbdy) + fabs(bdxady)) * fabs(cdz);
    double bound = (7.0 + 56.0 * 0x1p-53) * 0x1p-53 * perm;
    if (!isfinite(det) || !isfinite(perm)) return 2;
    if (det > bound) return 1;
    if (-det > bound) return -1;
    return 2;
}

int hs_orient3d_exact(const hs_vec3 *a, const hs_vec3 *b, const hs_vec3 *c, const hs_vec3 *d) {
    if (!hs__orient3d_slow) {
        const hs_vec3 *const Q[4] = {a, b, c, d};
        int o = orient3d_int(Q);
        if (o != 2) return o;
        /* Shewchuk's orient3d(a, b, c, d) is det[a - d; b - d; c - d],
         * which is -det[b - a; c - a; d - a]. */
        o = orient3d_filter(a, b, c, d);
        if (o != 2) return -o;
    }
    /* det[b - a; c - a; d - a] = -det[[a 1]; [b 1]; [c 1]; [d 1]]: the sum
     * over the 24 permutations (p, q, r, s) of the four points of
     * sgn * p_x q_y r_z (s gives the column of ones). */
    const hs_vec3 *P[4] = {a, b, c, d};
    double t[48];
    int m = 0;
    for (int p = 0; p < 4; p++)
        for (int q = 0; q < 4; q++) {
            if (q == p) continue;
            for (int r = 0; r < 4; r++) {
                if (r == p || r == q) continue;
                int s = 6 - p - q - r;
                /* parity of the permutation (p, q, r, s) */
                int perm[4] = {p, q, r, s}, inv = 0;
                for (int i = 0; i < 4; i++)
                    for (int j = i + 1; j < 4; j++) inv += perm[i] > perm[j];
                double h = (double)P[p]->x * P[q]->y;
                double z = P[r]->z;
                double hi = h * z, lo = fma(h, z, -hi);
                /* the minus of det[b-a; ...] = -det4 */
                if (inv & 1) {
                    t[m++] = hi;
                    t[m++] = lo;
                } else {
                    t[m++] = -hi;
                    t[m++] = -lo;
                }
            }
        }
    return exp_sign(t, m);
}

/* Exact sign of (X_axis - s) for the point X that def describes on the
 * triangle; 2 when it cannot be decided (a degenerate configuration). */
static int def_side(const hs_tri *t, const hs_pdef *d, int axis, float s) {
    switch (d->kind) {
    case HS_PDEF_V: {
        float x = hs_vget(t->v[d->k], axis);
        return (x > s) - (x < s);
    }
    case HS_PDEF_E: {
        int a = d->a1;
        if (axis == a) return (d->s1 > s) - (d->s1 < s);
        const hs_vec3 *P = &t->v[d->k], *Q = &t->v[(d->k + 1) % 3];
        float pa = hs_vget(*P, a), qa = hs_vget(*Q, a);
        if (pa == qa) return 2; /* the edge is parallel to the plane */
        /* X = P + (s1 - Pa) / (Qa - Pa) (Q - P); in the (a, axis) plane,
         * X_axis - s = -orient2d(P, Q, (s1, s)) / (Qa - Pa). */
        int o = hs_orient2d_exact(pa, hs_vget(*P, axis), qa, hs_vget(*Q, axis), d->s1, s);
        return qa > pa ? -o : o;
    }
    case HS_PDEF_P: {
        if (axis == d->a1) return (d->s1 > s) - (d->s1 < s);
        if (axis == d->a2) return (d->s2 > s) - (d->s2 < s);
        /* X lies on the line (a1 = s1, a2 = s2) in the triangle's plane;
         * Y on that line at axis = s: n . (Y - v0) = n_axis (s - X_axis),
         * n = (v1 - v0) x (v2 - v0). */
        int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
        /* n_axis = orient2d of the vertices projected on (a1, a2) */
        int nc = hs_orient2d_exact(hs_vget(t->v[0], a1), hs_vget(t->v[0], a2), hs_vget(t->v[1], a1),
                                   hs_vget(t->v[1], a2), hs_vget(t->v[2], a1),
                                   hs_vget(t->v[2], a2));
        if (nc == 0) return 2; /* the plane is parallel to the line */
        hs_vec3 Y = t->v[0];
        vset(&Y, d->a1, d->s1);
        vset(&Y, d->a2, d->s2);
        vset(&Y, axis, s);
        int o = hs_orient3d_exact(&t->v[0], &t->v[1], &t->v[2], &Y);
        return -o * nc;
    }
    default: return 2;
    }
}

/* ==== clipping ========================================================== */

void hs_poly_from_tri(hs_poly *p, const hs_tri *t) {
    p->n = 3;
    p->unsure = 0;
    p->tri = *t;
    for (int i = 0; i < 3; i++) {
        p->v[i][0] = t->v[i].x;
        p->v[i][1] = t->v[i].y;
        p->v[i][2] = t->v[i].z;
        p->r[i][0] = p->r[i][1] = p->r[i][2] = 0.0;
        p->def[i].kind = HS_PDEF_V;
        p->def[i].k = (int8_t)i;
        p->def[i].a1 = p->def[i].a2 = 0;
        p->def[i].s1 = p->def[i].s2 = 0.0f;
        p->sup[i].kind = 0;
        p->sup[i].k = (int8_t)i;
        p->sup[i].s = 0.0f;
    }
}

/* Exact side of vertex i: +1 strictly outside, 0 on the plane, -1
 * strictly inside; *dout = the signed distance in double (> 0 outside). A
 * radius of 0 means the coordinate is exact, and then the sign of
 * fl(v - s) is the exact sign (a difference of doubles rounds to 0 only
 * when it is 0); otherwise |v - s| >= |fl(v - s)| (1 - 2^-53) must exceed
 * the radius, or the side is decided exactly from the vertex's definition.
 * 2: undecidable (a degenerate definition, or s not a float). */
static int side_of(const hs_poly *p, int i, int axis, double s, int fs_ok, float fs, double sg,
                   double *dout) {
    double d = sg * (p->v[i][axis] - s);
    double r = p->r[i][axis];
    *dout = d;
    if (r == 0 || fabs(d) * (1.0 - 0x1p-50) > r) return (d > 0) - (d < 0);
    if (!fs_ok) return 2;
    int e = def_side(&p->tri, &p->def[i], axis, fs);
    return e == 2 ? 2 : (int)sg * e;
}

int hs_poly_side(const hs_poly *p, int i, int axis, float s) {
    double d;
    return side_of(p, i, axis, s, 1, s, 1.0, &d);
}

static inline int push(hs_poly *out) {
    if (out->n < HS_POLY_MAX) return out->n++;
    out->unsure = 1; /* cannot happen for a convex polygon; never drop silently */
    return -1;
}

/* The intersection of edge (ia, ib) with the plane (see the file comment):
 * sa, sb the exact sides (strictly opposite), da, db the computed signed
 * distances. */
static void cut(hs_poly *out, const hs_poly *in, int ia, int ib, int sa, int sb, double da,
                double db, int axis, double s, int fs_ok, float fs, int exit) {
    int w = push(out);
    if (w < 0) return;
    const double *a = in->v[ia], *b = in->v[ib], *ra = in->r[ia], *rb = in->r[ib];
    double *o = out->v[w], *ro = out->r[w];
    /* Distances on the known sides (a computed distance of the wrong sign
     * is within the radius of 0, and 0 is closer to the exact one). */
    double al = dmax(0.0, sa * da), be = dmax(0.0, sb * db);
    double t = al + be > 0 ? al / (al + be) : 0.5;
    double rs = ra[axis] + rb[axis], dt = 0.0;
    if (rs > 0) {
        double den = dmax(0.0, al * (1.0 - 0x1p-50) - ra[axis]) +
                     dmax(0.0, be * (1.0 - 0x1p-50) - rb[axis]);
        dt = den > 0 ? rs / den : 1.0; /* t and t* both lie in [0, 1] */
    }
    for (int k = 0; k < 3; k++) {
        if (k == axis) {
            o[k] = s;
            ro[k] = 0.0;
            continue;
        }
        double dk = b[k] - a[k], adk = fabs(dk);
        o[k] = a[k] + t * dk;
        double e = dmax(ra[k], rb[k]);
        if (dt > 0) e += dt * (adk + ra[k] + rb[k]);
        if (dk != 0) e += 0x1p-50 * (t * adk) + 0x1p-52 * fabs(o[k]);
        ro[k] = e * (1.0 + 0x1p-48);
    }
    /* What it is: the edge's line cut by the plane. */
    const hs_psup *sp = &in->sup[ia];
    hs_pdef *df = &out->def[w];
    df->k = sp->k;
    df->a1 = (int8_t)axis;
    df->s1 = fs;
    df->a2 = 0;
    df->s2 = 0.0f;
    if (!fs_ok || sp->kind < 0)
        df->kind = HS_PDEF_NONE;
    else if (sp->kind == 0)
        df->kind = HS_PDEF_E;
    else if (sp->k == axis)
        df->kind = HS_PDEF_NONE; /* a line in a parallel plane: degenerate */
    else {
        df->kind = HS_PDEF_P;
        df->a1 = sp->k;
        df->s1 = sp->s;
        df->a2 = (int8_t)axis;
        df->s2 = fs;
    }
    /* Leaving an exit point: along the plane; an entry point: along the
     * edge it lies on. */
    if (exit) {
        out->sup[w].kind = fs_ok ? 1 : -1;
        out->sup[w].k = (int8_t)axis;
        out->sup[w].s = fs;
    } else {
        out->sup[w] = *sp;
    }
}

/* The part of `in` on the side the signs sd[] (+1 outside, 0 on the
 * plane, -1 inside, exact) and distances d[] (> 0 outside) describe, into
 * out; the body of hs_poly_clip_half. */
static void clip_sides(hs_poly *out, const hs_poly *in, int axis, double s, int fs_ok, float fs,
                       const int *sd, const double *d, int unsure) {
    out->n = 0;
    out->unsure = unsure;
    out->tri = in->tri;
    int n = in->n;
    for (int i = 0; i < n; i++) {
        int j = i + 1 == n ? 0 : i + 1;
        if (sd[i] <= 0) {
            int w = push(out);
            if (w >= 0) {
                memcpy(out->v[w], in->v[i], sizeof out->v[w]);
                memcpy(out->r[w], in->r[i], sizeof out->r[w]);
                out->def[w] = in->def[i];
                out->sup[w] = in->sup[i];
                if (sd[i] == 0) {
                    /* Exactly on the plane (its def still names it). */
                    out->v[w][axis] = s;
                    out->r[w][axis] = 0.0;
                    if (sd[j] > 0) { /* next edge leaves: along the plane */
                        out->sup[w].kind = fs_ok ? 1 : -1;
                        out->sup[w].k = (int8_t)axis;
                        out->sup[w].s = fs;
                    }
                }
            }
        }
        /* Strictly on opposite sides: a vertex on the plane is kept as it
         * is, and no copy of it is made. */
        if ((sd[i] < 0 && sd[j] > 0) || (sd[i] > 0 && sd[j] < 0))
            cut(out, in, i, j, sd[i], sd[j], d[i], d[j], axis, s, fs_ok, fs, sd[i] < 0);
    }
}

void hs_poly_clip_half(hs_poly *out, const hs_poly *in, int axis, double s, int keep_above) {
    if (in->n == 0) {
        out->n = 0;
        out->unsure = in->unsure;
        out->tri = in->tri;
        return;
    }
    double sg = keep_above ? -1.0 : 1.0;
    float fs = (float)s;
    int fs_ok = (double)fs == s;
    double d[HS_POLY_MAX];
    int sd[HS_POLY_MAX], unsure = in->unsure;
    for (int i = 0; i < in->n; i++) {
        sd[i] = side_of(in, i, axis, s, fs_ok, fs, sg, &d[i]);
        if (sd[i] == 2) {
            unsure = 1;
            sd[i] = (d[i] > 0) - (d[i] < 0);
        }
    }
    clip_sides(out, in, axis, s, fs_ok, fs, sd, d, unsure);
}

void hs_poly_split(const hs_poly *in, int axis, float s, hs_poly *below, hs_poly *above) {
    if (in->n == 0) {
        below->n = above->n = 0;
        below->unsure = above->unsure = in->unsure;
        below->tri = above->tri = in->tri;
        return;
    }
    double d[HS_POLY_MAX], da[HS_POLY_MAX];
    int sd[HS_POLY_MAX], sa[HS_POLY_MAX], unsure = in->unsure;
    for (int i = 0; i < in->n; i++) {
        sd[i] = side_of(in, i, axis, s, 1, s, 1.0, &d[i]);
        if (sd[i] == 2) {
            unsure = 1;
            sd[i] = (d[i] > 0) - (d[i] < 0);
        }
        sa[i] = -sd[i]; /* the same decisions seen from above */
        da[i] = -d[i];
    }
    clip_sides(below, in, axis, s, 1, s, sd, d, unsure);
    clip_sides(above, in, axis, s, 1, s, sa, da, unsure);
}

/* 1 if every vertex is certainly inside the half-space or on its plane
 * (nothing to clip). */
static int all_inside(const hs_poly *p, int axis, double s, int keep_above) {
    double sg = keep_above ? -1.0 : 1.0, d;
    float fs = (float)s;
    int fs_ok = (double)fs == s;
    for (int i = 0; i < p->n; i++) {
        int e = side_of(p, i, axis, s, fs_ok, fs, sg, &d);
        if (e > 0) return 0; /* outside, or undecided (2): clip and flag */
    }
    return 1;
}

static void poly_copy(hs_poly *dst, const hs_poly *src) {
    int n = src->n;
    dst->n = n;
    dst->unsure = src->unsure;
    dst->tri = src->tri;
    memcpy(dst->v, src->v, (size_t)n * sizeof src->v[0]);
    memcpy(dst->r, src->r, (size_t)n * sizeof src->r[0]);
    memcpy(dst->def, src->def, (size_t)n * sizeof src->def[0]);
    memcpy(dst->sup, src->sup, (size_t)n * sizeof src->sup[0]);
}

void hs_poly_clip_box(hs_poly *p, hs_aabb b) {
    if (hs_aabb_is_empty(b)) {
        p->n = 0;
        return;
    }
    hs_poly buf, *cur = p, *nxt = &buf;
    for (int a = 0; a < 3 && cur->n; a++) {
        for (int above = 1; above >= 0 && cur->n; above--) {
            double s = above ? hs_vget(b.lo, a) : hs_vget(b.hi, a);
            /* Skip planes the polygon is certainly inside of (the common
             * case). */
            if (all_inside(cur, a, s, above)) continue;
            hs_poly_clip_half(nxt, cur, a, s, above);
            hs_poly *t = cur;
            cur = nxt;
            nxt = t;
        }
    }
    if (cur != p) poly_copy(p, cur);
}

void hs_poly_range(const hs_poly *p, int axis, double *lo, double *hi) {
    double mn = p->v[0][axis], mx = mn;
    for (int i = 1; i < p->n; i++) {
        double x = p->v[i][axis];
        if (x < mn) mn = x;
        if (x > mx) mx = x;
    }
    *lo = mn;
    *hi = mx;
}

/* Narrows [*lo, *hi] (floats enclosing the exact coordinate on 'axis' of
 * vertex i) to the two adjacent floats around it, or to the coordinate
 * itself when it is a float, by bisection with the exact side test.
 * Leaves the interval as it is where a side cannot be decided. */
static void exact_round(const hs_poly *p, int i, int axis, float *lo, float *hi) {
    uint32_t a = hs_sah_fkey(*lo), b = hs_sah_fkey(*hi);
    while (b - a > 1) {
        uint32_t m = a + (b - a) / 2;
        float f = hs_sah_funkey(m);
        int e = def_side(&p->tri, &p->def[i], axis, f); /* sign(X - f) */
        if (e == 2) return;
        if (e == 0) {
            a = b = m;
            break;
        }
        if (e > 0)
            a = m;
        else
            b = m;
    }
    *lo = hs_sah_funkey(a);
    *hi = hs_sah_funkey(b);
}

/* The neighbours of a float by its key (no library call; the keys of -0
 * and +0 are adjacent, so zero steps to +-FLT_TRUE_MIN directly); the
 * results saturate at +-FLT_MAX. */
static inline float round_down(double x) {
    if (x < -(double)FLT_MAX) return -FLT_MAX;
    if (x > (double)FLT_MAX) return FLT_MAX;
    float f = (float)x;
    if ((double)f > x) f = f == 0.0f ? -FLT_TRUE_MIN : hs_sah_funkey(hs_sah_fkey(f) - 1);
    return f;
}

static inline float round_up(double x) {
    if (x > (double)FLT_MAX) return FLT_MAX;
    if (x < -(double)FLT_MAX) return -FLT_MAX;
    float f = (float)x;
    if ((double)f < x) f = f == 0.0f ? FLT_TRUE_MIN : hs_sah_funkey(hs_sah_fkey(f) + 1);
    return f;
}

float hs_round_down(double x) { return round_down(x); }
float hs_round_up(double x) { return round_up(x); }

void hs_poly_bounds(const hs_poly *p, int axis, float *lo, float *hi) {
    double mn = INFINITY, mx = -INFINITY;
    int wide = 0;
    for (int i = 0; i < p->n; i++) {
        double x = p->v[i][axis], r = p->r[i][axis];
        if (x - r < mn) mn = x - r;
        if (x + r > mx) mx = x + r;
        /* 2 r above 2^-23 |x| (a float ulp or less) may span more than
         * two floats. */
        wide |= r > 0x1p-24 * fabs(x);
    }
    /* One rounding per sum (none when r = 0). */
    *lo = round_down(mn - 0x1p-52 * fabs(mn));
    *hi = round_up(mx + 0x1p-52 * fabs(mx));
    if (!wide) return;
    /* Amplified rounding: bracket each vertex's coordinate exactly. */
    float fmn = INFINITY, fmx = -INFINITY;
    for (int i = 0; i < p->n; i++) {
        double x = p->v[i][axis], r = p->r[i][axis];
        double dl = x - r, dh = x + r;
        float l = round_down(dl - 0x1p-52 * fabs(dl));
        float h = round_up(dh + 0x1p-52 * fabs(dh));
        if (r > 0 && hs_sah_fkey(h) - hs_sah_fkey(l) > 2) exact_round(p, i, axis, &l, &h);
        if (l < fmn) fmn = l;
        if (h > fmx) fmx = h;
    }
    *lo = fmn;
    *hi = fmx;
}

double hs_clip_scale(const hs_tri *t, hs_aabb b) {
    double m = 0;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) {
            double x = fabs((double)hs_vget(t->v[i], k));
            if (x > m) m = x;
        }
    if (!hs_aabb_is_empty(b))
        for (int k = 0; k < 3; k++) {
            double x = fabs((double)hs_vget(b.lo, k)), y = fabs((double)hs_vget(b.hi, k));
            if (x > m) m = x;
            if (y > m) m = y;
        }
    return m;
}

hs_aabb hs_clip_tri_bounds_ex(const hs_tri *t, hs_aabb b, hs_aabb hint, int *unsure) {
    if (unsure) *unsure = 0;
    if (hs_aabb_is_empty(b)) return hs_aabb_empty();
    hs_poly p;
    hs_poly_from_tri(&p, t);
    hs_poly_clip_box(&p, b);
    hs_aabb r;
    if (p.unsure) {
        /* Rounding could have flipped a side decision, so the polygon
         * bounds nothing. hint contains the exact clipped polygon of a
         * larger box, hence of b's; drop the triangle only when the
         * separating-axis test shows that it misses b. */
        if (unsure) *unsure = 1;
        if (!hs_tri_box_overlap(t, b, hs_clip_scale(t, b) * 0x1p-44)) return hs_aabb_empty();
        r = hs_aabb_intersect(hint, b);
        return hs_aabb_is_empty(r) ? hs_aabb_empty() : r;
    }
    if (!p.n) return hs_aabb_empty();
    for (int a = 0; a < 3; a++) {
        float lo, hi;
        hs_poly_bounds(&p, a, &lo, &hi);
        vset(&r.lo, a, lo);
        vset(&r.hi, a, hi);
    }
    r = hs_aabb_intersect(r, b);
    r = hs_aabb_intersect(r, hint);
    return hs_aabb_is_empty(r) ? hs_aabb_empty() : r;
}

/* Float bounds of polygon p (n > 0, not unsure), intersected with b and
 * hint; empty when that is empty. */
static hs_aabb poly_box(const hs_poly *p, hs_aabb b, hs_aabb hint) {
    hs_aabb r;
    for (int a = 0; a < 3; a++) {
        float lo, hi;
        hs_poly_bounds(p, a, &lo, &hi);
        vset(&r.lo, a, lo);
        vset(&r.hi, a, hi);
    }
    r = hs_aabb_intersect(r, b);
    r = hs_aabb_intersect(r, hint);
    return hs_aabb_is_empty(r) ? hs_aabb_empty() : r;
}

void hs_clip_tri_split_bounds(const hs_tri *t, hs_aabb vox, int axis, float pos, hs_aabb hint,
                              hs_aabb *below, hs_aabb *above) {
    hs_aabb cb = vox, ca = vox;
    vset(&cb.hi, axis, pos);
    vset(&ca.lo, axis, pos);
    hs_poly p, pb, pa;
    hs_poly_from_tri(&p, t);
    hs_poly_clip_box(&p, vox);
    if (p.unsure) { /* the coarser, safe paths, one child at a time */
        *below = hs_clip_tri_bounds(t, cb, hint);
        *above = hs_clip_tri_bounds(t, ca, hint);
        return;
    }
    hs_poly_split(&p, axis, pos, &pb, &pa);
    *below = pb.unsure ? hs_clip_tri_bounds(t, cb, hint)
             : pb.n    ? poly_box(&pb, cb, hint)
                       : hs_aabb_empty();
    *above = pa.unsure ? hs_clip_tri_bounds(t, ca, hint)
             : pa.n    ? poly_box(&pa, ca, hint)
                       : hs_aabb_empty();
}

hs_aabb hs_clip_tri_bounds(const hs_tri *t, hs_aabb b, hs_aabb hint) {
    return hs_clip_tri_bounds_ex(t, b, hint, NULL);
}

static int separated3(double p0, double p1, double p2, double r) {
    double mn = dmin(p0, dmin(p1, p2)), mx = dmax(p0, dmax(p1, p2));
    return mn > r || mx < -r;
}

int hs_tri_box_overlap(const hs_tri *t, hs_aabb b, double tol) {
    if (hs_aabb_is_empty(b)) return 0;
    double c[3], h[3], v[3][3];
    for (int k = 0; k < 3; k++) {
        double lo = hs_vget(b.lo, k), hi = hs_vget(b.hi, k);
        c[k] = 0.5 * (lo + hi);
        h[k] = 0.5 * (hi - lo) + tol;
    }
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) v[i][k] = (double)hs_vget(t->v[i], k) - c[k];
    /* Box face normals. */
    for (int k = 0; k < 3; k++)
        if (separated3(v[0][k], v[1][k], v[2][k], h[k])) return 0;
    double e[3][3];
    for (int k = 0; k < 3; k++) {
        e[0][k] = v[1][k] - v[0][k];
        e[1][k] = v[2][k] - v[1][k];
        e[2][k] = v[0][k] - v[2][k];
    }
    /* Triangle normal (zero for a degenerate triangle: never separating). */
    double n[3] = {e[0][1] * e[1][2] - e[0][2] * e[1][1], e[0][2] * e[1][0] - e[0][0] * e[1][2],
                   e[0][0] * e[1][1] - e[0][1] * e[1][0]};
    double d = n[0] * v[0][0] + n[1] * v[0][1] + n[2] * v[0][2];
    double r = h[0] * fabs(n[0]) + h[1] * fabs(n[1]) + h[2] * fabs(n[2]);
    if (fabs(d) > r) return 0;
    /* Edge x box-axis cross products. */
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double ax[3] = {0, 0, 0};
            /* u_j x e_i */
            int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
            ax[j1] = -e[i][j2];
            ax[j2] = e[i][j1];
            double p0 = ax[0] * v[0][0] + ax[1] * v[0][1] + ax[2] * v[0][2];
            double p1 = ax[0] * v[1][0] + ax[1] * v[1][1] + ax[2] * v[1][2];
            double p2 = ax[0] * v[2][0] + ax[1] * v[2][1] + ax[2] * v[2][2];
            double rr = h[0] * fabs(ax[0]) + h[1] * fabs(ax[1]) + h[2] * fabs(ax[2]);
            if (separated3(p0, p1, p2, rr)) return 0;
        }
    return 1;
}
