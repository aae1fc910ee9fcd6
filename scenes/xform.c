/* scenes/xform.c: transform maths (xform.h). The decomposition is ported
 * unchanged from the glTF exporter: the files it writes, and so the pinned
 * scene hashes, depend on every rounding step here. */
#include "xform.h"

#include <math.h>
#include <string.h>

/* std::max semantics (b if a < b, else a), not fmax's NaN handling. */
static double dmax(double a, double b) { return a < b ? b : a; }

static void cross3(const double a[3], const double b[3], double o[3]) {
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}
static double dot3(const double a[3], const double b[3]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static double norm3(const double a[3]) { return sqrt(dot3(a, a)); }

/* ==== matrices ======================================================== */

void hs_mat_identity(double m[16]) {
    memset(m, 0, 16 * sizeof(double));
    m[0] = m[5] = m[10] = m[15] = 1.0;
}

void hs_mat_mul(const double a[16], const double b[16], double out[16]) {
    for (int c = 0; c < 4; c++)
        for (int r = 0; r < 4; r++) {
            double v = 0;
            for (int k = 0; k < 4; k++) v += a[k * 4 + r] * b[c * 4 + k];
            out[c * 4 + r] = v;
        }
}

void hs_mat_from_trs(const double t[3], const double q[4], const double s[3], double m[16]) {
    double x = q[0], y = q[1], z = q[2], w = q[3];
    double n = sqrt(x * x + y * y + z * z + w * w);
    if (n > 0) {
        x /= n;
        y /= n;
        z /= n;
        w /= n;
    }
    double r[9] = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w),     2 * (x * z - y * w),
                   2 * (x * y - z * w),     1 - 2 * (x * x + z * z), 2 * (y * z + x * w),
                   2 * (x * z + y * w),     2 * (y * z - x * w),     1 - 2 * (x * x + y * y)};
    for (int c = 0; c < 3; c++) {
        for (int rr = 0; rr < 3; rr++) m[c * 4 + rr] = r[c * 3 + rr] * s[c];
        m[c * 4 + 3] = 0;
    }
    m[12] = t[0];
    m[13] = t[1];
    m[14] = t[2];
    m[15] = 1;
}

void hs_mat_apply(const double m[16], const double p[3], double out[3]) {
    for (int r = 0; r < 3; r++)
        out[r] = m[r] * p[0] + m[4 + r] * p[1] + m[8 + r] * p[2] + m[12 + r];
}

int hs_xform_is_identity(const double m[16]) {
    for (int i = 0; i < 16; i++)
        if (m[i] != ((i % 5) == 0 ? 1.0 : 0.0)) return 0;
    return 1;
}

int hs_xform_is_affine(const double m[16]) {
    const double tol = 1e-9;
    return fabs(m[3]) <= tol && fabs(m[7]) <= tol && fabs(m[11]) <= tol && fabs(m[15] - 1.0) <= tol;
}

/* ==== rotations ======================================================= */

void hs_xform_quat_from_rot(const double R[9], double q[4]) {
#define M_(r, c) R[(c)*3 + (r)]
    double tr = M_(0, 0) + M_(1, 1) + M_(2, 2), S;
    if (tr > 0) {
        S = sqrt(tr + 1.0) * 2;
        q[3] = 0.25 * S;
        q[0] = (M_(2, 1) - M_(1, 2)) / S;
        q[1] = (M_(0, 2) - M_(2, 0)) / S;
        q[2] = (M_(1, 0) - M_(0, 1)) / S;
    } else if (M_(0, 0) > M_(1, 1) && M_(0, 0) > M_(2, 2)) {
        S = sqrt(1.0 + M_(0, 0) - M_(1, 1) - M_(2, 2)) * 2;
        q[3] = (M_(2, 1) - M_(1, 2)) / S;
        q[0] = 0.25 * S;
        q[1] = (M_(0, 1) + M_(1, 0)) / S;
        q[2] = (M_(0, 2) + M_(2, 0)) / S;
    } else if (M_(1, 1) > M_(2, 2)) {
        S = sqrt(1.0 + M_(1, 1) - M_(0, 0) - M_(2, 2)) * 2;
        q[3] = (M_(0, 2) - M_(2, 0)) / S;
        q[0] = (M_(0, 1) + M_(1, 0)) / S;
        q[1] = 0.25 * S;
        q[2] = (M_(1, 2) + M_(2, 1)) / S;
    } else {
        S = sqrt(1.0 + M_(2, 2) - M_(0, 0) - M_(1, 1)) * 2;
        q[3] = (M_(1, 0) - M_(0, 1)) / S;
        q[0] = (M_(0, 2) + M_(2, 0)) / S;
        q[1] = (M_(1, 2) + M_(2, 1)) / S;
        q[2] = 0.25 * S;
    }
#undef M_
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; i++) q[i] /= n;
    if (q[3] < 0)
        for (int i = 0; i < 4; i++) q[i] = -q[i];
}

void hs_xform_sym_eigen3(double a[3][3], double v[3][3], double w[3]) {
    static const int P[3][2] = {{0, 1}, {0, 2}, {1, 2}};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) v[i][j] = i == j ? 1.0 : 0.0;
    for (int sweep = 0; sweep < 64; sweep++) {
        double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        double diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
        if (off == 0 || off <= 1e-34 * diag) break;
        for (int pi = 0; pi < 3; pi++) {
            int p = P[pi][0], q = P[pi][1];
            if (a[p][q] == 0) continue;
            double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
            double t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1));
            if (!isfinite(t)) t = 0.5 / theta;
            double c = 1 / sqrt(t * t + 1), s = t * c;
            for (int k = 0; k < 3; k++) {
                double akp = a[k][p], akq = a[k][q];
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for (int k = 0; k < 3; k++) {
                double apk = a[p][k], aqk = a[q][k];
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for (int k = 0; k < 3; k++) {
                double vkp = v[k][p], vkq = v[k][q];
                v[k][p] = c * vkp - s * vkq;
                v[k][q] = s * vkp + c * vkq;
            }
        }
    }
    for (int i = 0; i < 3; i++) w[i] = a[i][i];
}

/* Completes orthonormal columns: cols[i] is valid where ok[i]. */
static void complete_basis(double cols[3][3], int ok[3]) {
    int nok = !!ok[0] + !!ok[1] + !!ok[2];
    if (nok == 0) {
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) cols[i][j] = i == j;
        return;
    }
    if (nok == 1) {
        int i = ok[0] ? 0 : (ok[1] ? 1 : 2);
        const double *a = cols[i];
        /* Any vector perpendicular to a: cross with the least aligned axis. */
        double e[3] = {0, 0, 0};
        int k = fabs(a[0]) <= fabs(a[1]) && fabs(a[0]) <= fabs(a[2])
                    ? 0
                    : (fabs(a[1]) <= fabs(a[2]) ? 1 : 2);
        e[k] = 1;
        int j = (i + 1) % 3;
        cross3(a, e, cols[j]);
        double n = norm3(cols[j]);
        for (int c = 0; c < 3; c++) cols[j][c] /= n;
        ok[j] = 1;
    }
    /* Two valid columns: the third is their cross product, right-handed. */
    for (int i = 0; i < 3; i++)
        if (!ok[i]) {
            cross3(cols[(i + 1) % 3], cols[(i + 2) % 3], cols[i]);
            double n = norm3(cols[i]);
            for (int c = 0; c < 3; c++) cols[i][c] /= n;
            ok[i] = 1;
        }
}

/* ==== the Khronos validator's test ==================================== */

/* Determinant as node.dart computes it (its variable reuse kept). */
static double v_det(const float *s) {
    double r = s[0], q = s[5], p = s[1], o = s[4], n = r * q - p * o, m = s[6], l = s[2],
           k = r * m - l * o, j = s[7], i = s[3], h = r * j - i * o, g = p * m - l * q,
           f = p * j - i * q, e = l * j - i * m;
    m = s[8];
    i = s[9];
    j = s[10];
    l = s[11];
    return -(i * e - j * f + l * g) * s[12] + (m * e - j * h + l * k) * s[13] -
           (m * f - i * h + l * n) * s[14] + (m * g - i * k + j * n) * s[15];
}
static double v_colnorm(const float *s) {
    double q = 0;
    for (int c = 0; c < 4; c++) {
        double r = 0;
        for (int k = 0; k < 4; k++) r += fabs((double)s[c * 4 + k]);
        if (r > q) q = r;
    }
    return q;
}
static double v_len(float x, float y, float z) {
    return sqrt((double)x * x + (double)y * y + (double)z * z);
}

int hs_xform_validator_accepts(const double md[16]) {
    float b[16];
    for (int i = 0; i < 16; i++) b[i] = (float)md[i];
    if (b[3] != 0 || b[7] != 0 || b[11] != 0 || b[15] != 1) return 0;
    double d = v_det(b);
    if (d == 0) return 0;
    double o = v_len(b[0], b[1], b[2]), n = v_len(b[4], b[5], b[6]), m = v_len(b[8], b[9], b[10]);
    if (d < 0) o = -o;
    float tr[3] = {b[12], b[13], b[14]};
    double l = 1 / o, k = 1 / n, j = 1 / m;
    float h[16];
    memcpy(h, b, sizeof h);
    for (int c = 0; c < 3; c++) {
        h[c] = (float)(h[c] * l);
        h[4 + c] = (float)(h[4 + c] * k);
        h[8 + c] = (float)(h[8 + c] * j);
    }
    float f[9] = {h[0], h[1], h[2], h[4], h[5], h[6], h[8], h[9], h[10]};
    float r[4];
    double dd = 0.0 + f[0] + f[4] + f[8];
    if (dd > 0) {
        double c = sqrt(dd + 1);
        r[3] = (float)(c * 0.5);
        c = 0.5 / c;
        r[0] = (float)((f[5] - f[7]) * c);
        r[1] = (float)((f[6] - f[2]) * c);
        r[2] = (float)((f[1] - f[3]) * c);
    } else {
        int bb;
        if (f[0] < f[4])
            bb = f[4] < f[8] ? 2 : 1;
        else
            bb = f[0] < f[8] ? 2 : 0;
        int a = (bb + 1) % 3, a0 = (bb + 2) % 3;
        double c = sqrt((double)f[bb * 3 + bb] - f[a * 3 + a] - f[a0 * 3 + a0] + 1);
        r[bb] = (float)(c * 0.5);
        c = 0.5 / c;
        r[3] = (float)(((double)f[a * 3 + a0] - f[a0 * 3 + a]) * c);
        r[a] = (float)(((double)f[bb * 3 + a] + f[a * 3 + bb]) * c);
        r[a0] = (float)(((double)f[bb * 3 + a0] + f[a0 * 3 + bb]) * c);
    }
    float sc[3] = {(float)o, (float)n, (float)m};
    double a1 = r[0], a2 = r[1], a3 = r[2], a4 = r[3];
    double a5 = a1 + a1, a6 = a2 + a2, a7 = a3 + a3, a8 = a1 * a5, a9 = a1 * a6, b0 = a1 * a7,
           b1 = a2 * a6, b2 = a2 * a7, b3 = a3 * a7, b4 = a4 * a5, b5 = a4 * a6, b6 = a4 * a7;
    float x[16] = {(float)(1 - (b1 + b3)),
                   (float)(a9 + b6),
                   (float)(b0 - b5),
                   0,
                   (float)(a9 - b6),
                   (float)(1 - (a8 + b3)),
                   (float)(b2 + b4),
                   0,
                   (float)(b0 + b5),
                   (float)(b2 - b4),
                   (float)(1 - (a8 + b1)),
                   0,
                   tr[0],
                   tr[1],
                   tr[2],
                   1};
    for (int c = 0; c < 3; c++)
        for (int q = 0; q < 4; q++) x[c * 4 + q] = (float)(x[c * 4 + q] * sc[c]);
    return fabs(v_colnorm(x) - v_colnorm(b)) < 0.00005;
}

/* ==== decomposition =================================================== */

static void enc_init(hs_xform_enc *e) {
    memset(e, 0, sizeof *e);
    e->kind = HS_XF_IDENTITY;
    e->q[3] = e->q2[3] = 1;
    e->s[0] = e->s[1] = e->s[2] = 1;
}

hs_status hs_xform_encode(const double m[16], uint32_t node, hs_xform_enc *e, hs_err *err) {
    enc_init(e);
    if (hs_xform_is_identity(m)) return HS_OK;
    if (!hs_xform_is_affine(m)) {
        if (node == UINT32_MAX)
            return hs_fail(err, HS_ERR_INPUT,
                           "a projective transform (last row %g %g %g %g); glTF needs affine ones",
                           m[3], m[7], m[11], m[15]);
        return hs_fail(err, HS_ERR_INPUT,
                       "node %u has a projective transform (last row %g %g %g %g); glTF "
                       "needs affine ones",
                       node, m[3], m[7], m[11], m[15]);
    }
    double mm[16];
    memcpy(mm, m, sizeof mm);
    mm[3] = mm[7] = mm[11] = 0;
    mm[15] = 1;
    double col[3][3], len[3];
    for (int c = 0; c < 3; c++) {
        for (int r = 0; r < 3; r++) col[c][r] = mm[c * 4 + r];
        len[c] = norm3(col[c]);
    }
    for (int r = 0; r < 3; r++) e->t[r] = mm[12 + r];
    double lmax = dmax(len[0], dmax(len[1], len[2])), shear = 0;
    for (int i = 0; i < 3; i++)
        for (int j = i + 1; j < 3; j++)
            if (len[i] > 0 && len[j] > 0)
                shear = dmax(shear, fabs(dot3(col[i], col[j])) / (len[i] * len[j]));
    /* The validator's own test only compares norms and lets shears pass:
     * require near-orthogonal columns too (1e-5 absorbs matrices printed
     * with 6-7 digits, as exporters do; the matrix is written exactly). */
    if (shear <= 1e-5 && hs_xform_validator_accepts(mm)) {
        e->kind = HS_XF_MATRIX;
        return HS_OK;
    }
    if (shear <= 1e-9) { /* TRS loses what it cannot express: keep it tiny */
        int ok[3];
        double rc[3][3];
        for (int c = 0; c < 3; c++) {
            ok[c] = len[c] > 1e-300 && len[c] > 1e-15 * lmax;
            for (int r = 0; r < 3; r++) rc[c][r] = ok[c] ? col[c][r] / len[c] : 0;
            e->s[c] = ok[c] ? len[c] : 0;
        }
        complete_basis(rc, ok);
        double x[3];
        cross3(rc[1], rc[2], x);
        if (dot3(rc[0], x) < 0) { /* a reflection: negative x scale */
            for (int r = 0; r < 3; r++) rc[0][r] = -rc[0][r];
            e->s[0] = -e->s[0];
        }
        double R[9];
        for (int c = 0; c < 3; c++)
            for (int r = 0; r < 3; r++) R[c * 3 + r] = rc[c][r];
        hs_xform_quat_from_rot(R, e->q);
        e->kind = HS_XF_TRS;
        return HS_OK;
    }
    /* Shear: A = U S V^T from the eigenvectors of A^T A. */
    double ata[3][3], V[3][3], w[3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) ata[i][j] = dot3(col[i], col[j]);
    hs_xform_sym_eigen3(ata, V, w);
    double sig[3], smax = 0;
    for (int i = 0; i < 3; i++) {
        sig[i] = sqrt(dmax(w[i], 0.0));
        smax = dmax(smax, sig[i]);
    }
    double vc[3][3], uc[3][3];
    int uok[3], vok[3] = {1, 1, 1};
    for (int i = 0; i < 3; i++)
        for (int r = 0; r < 3; r++) vc[i][r] = V[r][i];
    for (int i = 0; i < 3; i++) {
        uok[i] = sig[i] > 1e-12 * smax && sig[i] > 0;
        for (int r = 0; r < 3; r++) {
            double a = 0;
            for (int c = 0; c < 3; c++) a += col[c][r] * vc[i][c];
            uc[i][r] = uok[i] ? a / sig[i] : 0;
        }
        if (!uok[i]) sig[i] = 0;
    }
    complete_basis(uc, uok);
    complete_basis(vc, vok);
    double x[3];
    cross3(vc[1], vc[2], x);
    if (dot3(vc[0], x) < 0) /* det V = -1: flip v0 and u0 together */
        for (int r = 0; r < 3; r++) {
            vc[0][r] = -vc[0][r];
            uc[0][r] = -uc[0][r];
        }
    cross3(uc[1], uc[2], x);
    if (dot3(uc[0], x) < 0) { /* det U = -1: a negative scale */
        for (int r = 0; r < 3; r++) uc[0][r] = -uc[0][r];
        sig[0] = -sig[0];
    }
    double U[9], Vt[9];
    for (int c = 0; c < 3; c++)
        for (int r = 0; r < 3; r++) {
            U[c * 3 + r] = uc[c][r];
            Vt[c * 3 + r] = vc[r][c]; /* (V^T)[r][c] = V[c][r] */
        }
    /* Check U S V^T against A before trusting it. */
    double errmax = 0;
    for (int c = 0; c < 3; c++)
        for (int r = 0; r < 3; r++) {
            double a = 0;
            for (int k = 0; k < 3; k++) a += uc[k][r] * sig[k] * vc[k][c];
            errmax = dmax(errmax, fabs(a - col[c][r]));
        }
    if (!(errmax <= 1e-9 * dmax(smax, 1e-300)))
        return hs_fail(err, HS_ERR_INTERNAL,
                       "node %u: cannot decompose its sheared matrix (error %g)", node, errmax);
    hs_xform_quat_from_rot(U, e->q);
    hs_xform_quat_from_rot(Vt, e->q2);
    for (int i = 0; i < 3; i++) e->s[i] = sig[i];
    e->kind = HS_XF_SPLIT;
    return HS_OK;
}

void hs_xform_compose(const hs_xform_enc *e, const double mat[16], double out[16]) {
    static const double z[3] = {0, 0, 0}, one[3] = {1, 1, 1};
    switch (e->kind) {
    case HS_XF_IDENTITY: hs_mat_identity(out); return;
    case HS_XF_MATRIX: memcpy(out, mat, 16 * sizeof(double)); return;
    case HS_XF_TRS: hs_mat_from_trs(e->t, e->q, e->s, out); return;
    case HS_XF_SPLIT: {
        double a[16], b[16];
        hs_mat_from_trs(e->t, e->q, e->s, a);
        hs_mat_from_trs(z, e->q2, one, b);
        hs_mat_mul(a, b, out);
        return;
    }
    }
    hs_mat_identity(out);
}
