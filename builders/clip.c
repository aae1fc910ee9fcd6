/* builders/clip.c: Sutherland-Hodgman clipping of triangles to boxes and the
 * separating-axis triangle/box test, in double. */
#include "clip.h"

#include <math.h>

void hs_poly_from_tri(hs_poly *p, const hs_tri *t) {
    p->n = 3;
    for (int i = 0; i < 3; i++) {
        p->v[i][0] = t->v[i].x;
        p->v[i][1] = t->v[i].y;
        p->v[i][2] = t->v[i].z;
    }
}

void hs_poly_clip_half(hs_poly *out, const hs_poly *in, int axis, double s,
                       int keep_above) {
    out->n = 0;
    int n = in->n;
    if (n == 0) return;
    /* Signed distance, <= 0 inside. */
    double sg = keep_above ? -1.0 : 1.0;
    for (int i = 0; i < n; i++) {
        const double *a = in->v[i], *b = in->v[(i + 1) % n];
        double da = sg * (a[axis] - s), db = sg * (b[axis] - s);
        int ina = da <= 0, inb = db <= 0;
        if (ina && out->n < HS_POLY_MAX) {
            double *o = out->v[out->n++];
            o[0] = a[0];
            o[1] = a[1];
            o[2] = a[2];
        }
        if (ina != inb && out->n < HS_POLY_MAX) {
            /* One strictly outside, so da != db. */
            double t = da / (da - db);
            double *o = out->v[out->n++];
            for (int k = 0; k < 3; k++) o[k] = a[k] + t * (b[k] - a[k]);
            o[axis] = s;
        }
    }
}

void hs_poly_clip_box(hs_poly *p, hs_aabb b) {
    if (hs_aabb_is_empty(b)) {
        p->n = 0;
        return;
    }
    hs_poly tmp;
    for (int a = 0; a < 3 && p->n; a++) {
        double lo = hs_vget(b.lo, a), hi = hs_vget(b.hi, a);
        double mn, mx;
        hs_poly_range(p, a, &mn, &mx);
        /* Skip planes the polygon is entirely inside of (the common case). */
        if (mn < lo) {
            hs_poly_clip_half(&tmp, p, a, lo, 1);
            *p = tmp;
            if (!p->n) return;
        }
        if (mx > hi) {
            hs_poly_clip_half(&tmp, p, a, hi, 0);
            *p = tmp;
        }
    }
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

float hs_round_down(double x) {
    float f = (float)x;
    if ((double)f > x) f = nextafterf(f, -INFINITY);
    if (isinf(f)) f = f < 0 ? -FLT_MAX : FLT_MAX;
    return f;
}

float hs_round_up(double x) {
    float f = (float)x;
    if ((double)f < x) f = nextafterf(f, INFINITY);
    if (isinf(f)) f = f < 0 ? -FLT_MAX : FLT_MAX;
    return f;
}

static void vset(hs_vec3 *v, int axis, float x) {
    if (axis == 0) v->x = x;
    else if (axis == 1) v->y = x;
    else v->z = x;
}

hs_aabb hs_clip_tri_bounds(const hs_tri *t, hs_aabb b, hs_aabb hint) {
    hs_poly p;
    hs_poly_from_tri(&p, t);
    hs_poly_clip_box(&p, b);
    if (!p.n) return hs_aabb_empty();
    /* Each clip step errs by a few double ulps of the scale; six steps stay
     * far below 2^-44 of it, itself far below one float ulp (2^-23). */
    double margin = hs_clip_scale(t, b) * 0x1p-44;
    hs_aabb r;
    for (int a = 0; a < 3; a++) {
        double lo, hi;
        hs_poly_range(&p, a, &lo, &hi);
        vset(&r.lo, a, hs_round_down(lo - margin));
        vset(&r.hi, a, hs_round_up(hi + margin));
    }
    r = hs_aabb_intersect(r, b);
    r = hs_aabb_intersect(r, hint);
    return hs_aabb_is_empty(r) ? hs_aabb_empty() : r;
}

static int separated3(double p0, double p1, double p2, double r) {
    double mn = fmin(p0, fmin(p1, p2)), mx = fmax(p0, fmax(p1, p2));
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
    double n[3] = {e[0][1] * e[1][2] - e[0][2] * e[1][1],
                   e[0][2] * e[1][0] - e[0][0] * e[1][2],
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
