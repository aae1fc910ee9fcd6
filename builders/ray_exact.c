/* builders/ray_exact.c: exact 3x3 determinant signs by floating-point
 * expansions (see ray_exact.h). An expansion is an array of doubles whose
 * exact sum is the value, nonoverlapping, in increasing magnitude, with no
 * zero components: its sign is the sign of its last component. */
#include "ray_exact.h"

/* Every operation below must be rounded once, as written. */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif

enum { XMAX = 192 }; /* largest expansion of a 3x3 determinant of 2-term entries */

static void two_sum(double a, double b, double *x, double *y) {
    double s = a + b, bv = s - a, av = s - bv;
    *x = s;
    *y = (a - av) + (b - bv);
}

static void fast_two_sum(double a, double b, double *x, double *y) { /* |a| >= |b| */
    double s = a + b;
    *x = s;
    *y = b - (s - a);
}

/* Dekker's splitting and product: a b = x + y exactly (no FMA needed). */
static void split(double a, double *hi, double *lo) {
    double c = 134217729.0 * a; /* 2^27 + 1 */
    double big = c - a;
    *hi = c - big;
    *lo = a - *hi;
}

static void two_prod(double a, double b, double *x, double *y) {
    double p = a * b, ah, al, bh, bl;
    split(a, &ah, &al);
    split(b, &bh, &bl);
    *x = p;
    *y = al * bl - (((p - ah * bh) - al * bh) - ah * bl);
}

/* h = e + b (Grow-Expansion, zeros eliminated). h has room for n + 1. */
static int grow(const double *e, int n, double b, double *h) {
    double q = b, s;
    int k = 0;
    for (int i = 0; i < n; i++) {
        two_sum(q, e[i], &q, &s);
        if (s != 0.0) h[k++] = s;
    }
    if (q != 0.0) h[k++] = q;
    return k;
}

/* h = e + f by repeated growth; h has room for n + m. h may not alias. */
static int add(const double *e, int n, const double *f, int m, double *h) {
    double a[XMAX], b[XMAX];
    double *cur = a, *nxt = b;
    int k = n;
    for (int i = 0; i < n; i++) a[i] = e[i];
    for (int j = 0; j < m; j++) {
        k = grow(cur, k, f[j], nxt);
        double *t = cur;
        cur = nxt;
        nxt = t;
    }
    for (int i = 0; i < k; i++) h[i] = cur[i];
    return k;
}

/* h = e * b (Scale-Expansion, zeros eliminated); h has room for 2 n. */
static int scale(const double *e, int n, double b, double *h) {
    if (n == 0 || b == 0.0) return 0;
    double q, s, pt, ps;
    int k = 0;
    two_prod(e[0], b, &q, &s);
    if (s != 0.0) h[k++] = s;
    for (int i = 1; i < n; i++) {
        two_prod(e[i], b, &pt, &ps);
        two_sum(q, ps, &q, &s);
        if (s != 0.0) h[k++] = s;
        fast_two_sum(pt, q, &q, &s);
        if (s != 0.0) h[k++] = s;
    }
    if (q != 0.0) h[k++] = q;
    return k;
}

/* h = e * f; h has room for 2 n m. */
static int mul(const double *e, int n, const double *f, int m, double *h) {
    double acc[XMAX], part[XMAX], sum[XMAX];
    int k = 0;
    for (int j = 0; j < m; j++) {
        int np = scale(e, n, f[j], part);
        int ns = add(acc, k, part, np, sum);
        for (int i = 0; i < ns; i++) acc[i] = sum[i];
        k = ns;
    }
    for (int i = 0; i < k; i++) h[i] = acc[i];
    return k;
}

/* A component as an expansion: lo, hi in increasing magnitude, zeros out.
 * hs__two_diff's (x, y) is nonoverlapping with |y| <= ulp(x) / 2. */
static int comp(const double c[2], double *e) {
    int k = 0;
    if (c[1] != 0.0) e[k++] = c[1];
    if (c[0] != 0.0) e[k++] = c[0];
    return k;
}

/* e = p_i (q_j r_k - q_k r_j) */
static int cofactor_term(const hs__xvec *p, const hs__xvec *q, const hs__xvec *r, int i, int j,
                         int k, double *e) {
    double pi[2], qj[2], qk[2], rj[2], rk[2], a[8], b[8], d[16];
    int npi = comp(p->c[i], pi), nqj = comp(q->c[j], qj), nqk = comp(q->c[k], qk);
    int nrj = comp(r->c[j], rj), nrk = comp(r->c[k], rk);
    int na = mul(qj, nqj, rk, nrk, a);
    int nb = mul(qk, nqk, rj, nrj, b);
    for (int t = 0; t < nb; t++) b[t] = -b[t];
    int nd = add(a, na, b, nb, d);
    return mul(d, nd, pi, npi, e);
}

int hs__det3_sign(const hs__xvec *p, const hs__xvec *q, const hs__xvec *r, double *approx) {
    double t0[64], t1[64], t2[64], s01[128], s[XMAX];
    int n0 = cofactor_term(p, q, r, 0, 1, 2, t0);
    int n1 = cofactor_term(p, q, r, 1, 2, 0, t1);
    int n2 = cofactor_term(p, q, r, 2, 0, 1, t2);
    int n01 = add(t0, n0, t1, n1, s01);
    int n = add(s01, n01, t2, n2, s);
    if (approx) {
        double a = 0.0;
        for (int i = 0; i < n; i++) a += s[i];
        /* The rounded sum of a nonoverlapping expansion has its sign. */
        *approx = a;
    }
    return n == 0 ? 0 : (s[n - 1] > 0.0 ? 1 : -1);
}
