/* tests/test_xform.c: transform maths (scenes/xform.h).
 *
 * Tolerances (relative to the largest element of the 3x3 part, or to the
 * largest singular value for shears): TRS compose/decompose round trips
 * within 1e-12 (translation exact), quaternions within 1e-12 of the
 * original up to sign, sheared matrices recomposed from T R S R2 within
 * (1e-12 + 1e-14 cond^2) times the largest singular value, cond the ratio
 * of the largest to the smallest (the SVD works on A^T A, so precision goes
 * with the squared condition number; measured worst: 3.8e-16 cond^2 over
 * these 20,000 matrices), Jacobi eigenvectors
 * orthonormal and reconstructing within 1e-12. Random cases come from
 * hs_rng with fixed seeds. */
#include <math.h>

#include "check.h"
#include "scenes/xform.h"

/* ==== helpers ========================================================= */

static void rand_quat(hs_rng *r, double q[4]) {
    double n;
    do {
        for (int k = 0; k < 4; k++) q[k] = hs_rng_range(r, -1, 1);
        n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    } while (n < 0.1 || n > 1);
    for (int k = 0; k < 4; k++) q[k] /= n;
    if (q[3] < 0)
        for (int k = 0; k < 4; k++) q[k] = -q[k];
}

/* Largest |element| of the 3x3 parts, and of their difference. */
static double lin_max(const double a[16]) {
    double m = 0;
    for (int c = 0; c < 3; c++)
        for (int r = 0; r < 3; r++) m = fmax(m, fabs(a[c * 4 + r]));
    return m;
}
static double mat_diff(const double a[16], const double b[16]) {
    double m = 0;
    for (int i = 0; i < 16; i++) m = fmax(m, fabs(a[i] - b[i]));
    return m;
}
static double qdot(const double a[4], const double b[4]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
}
static int unit_w_pos(const double q[4]) { return fabs(sqrt(qdot(q, q)) - 1) < 1e-12 && q[3] >= 0; }

/* Encodes m and checks that the encoding recomposes to m within tol times
 * its largest 3x3 element (and 1e-300 absolute). */
static int encode_ok(const double m[16], double tol, hs_xform_enc *e) {
    hs_err err;
    if (hs_xform_encode(m, 7, e, &err) != HS_OK) {
        fprintf(stderr, "encode failed: %s\n", err.msg);
        return 0;
    }
    double back[16];
    hs_xform_compose(e, m, back);
    double d = mat_diff(back, m), lim = tol * fmax(lin_max(m), 1e-300);
    if (!(d <= lim)) {
        fprintf(stderr, "kind %d: recomposed within %g, need %g\n", e->kind, d, lim);
        return 0;
    }
    if (!unit_w_pos(e->q) || !unit_w_pos(e->q2)) {
        fprintf(stderr, "kind %d: quaternion not unit or w < 0\n", e->kind);
        return 0;
    }
    return 1;
}

/* ==== cases =========================================================== */

/* Random T R S (positive scales over six decades) -> matrix -> T R S. */
static void trs_roundtrip(void) {
    hs_rng r;
    hs_rng_seed(&r, 11);
    int kinds[4] = {0, 0, 0, 0};
    for (int it = 0; it < 20000; it++) {
        double t[3], q[4], s[3], m[16];
        for (int k = 0; k < 3; k++) {
            t[k] = hs_rng_range(&r, -1e3, 1e3);
            s[k] = pow(10, hs_rng_range(&r, -3, 3));
        }
        rand_quat(&r, q);
        hs_mat_from_trs(t, q, s, m);
        hs_xform_enc e;
        CHECK_MSG(encode_ok(m, 1e-12, &e), "case %d", it);
        CHECK_MSG(e.kind == HS_XF_MATRIX || e.kind == HS_XF_TRS, "case %d: kind %d", it, e.kind);
        kinds[e.kind]++;
        if (e.kind != HS_XF_TRS) continue;
        for (int k = 0; k < 3; k++) {
            CHECK_MSG(e.t[k] == t[k], "case %d: translation", it);
            CHECK_MSG(fabs(e.s[k] - s[k]) <= 1e-12 * s[k], "case %d: scale %d %.17g vs %.17g", it,
                      k, e.s[k], s[k]);
        }
        CHECK_MSG(fabs(qdot(e.q, q)) >= 1 - 1e-12, "case %d: rotation", it);
    }
    /* Both paths are exercised: validator-accepted matrices and TRS. */
    CHECK_MSG(kinds[HS_XF_MATRIX] > 100 && kinds[HS_XF_TRS] > 100, "matrix %d trs %d",
              kinds[HS_XF_MATRIX], kinds[HS_XF_TRS]);
    printf("  %d matrices, %d TRS\n", kinds[HS_XF_MATRIX], kinds[HS_XF_TRS]);
}

/* Reflections: an odd number of negative scales becomes a negative x
 * scale (and a rotation); an even number is a rotation. */
static void reflections(void) {
    hs_rng r;
    hs_rng_seed(&r, 12);
    for (int it = 0; it < 4000; it++) {
        double t[3] = {1, 2, 3}, q[4], s[3], m[16];
        int neg = 0;
        for (int k = 0; k < 3; k++) {
            s[k] = pow(10, hs_rng_range(&r, 1, 3)); /* large: the validator refuses, TRS is used */
            if (hs_rng_below(&r, 2)) {
                s[k] = -s[k];
                neg++;
            }
        }
        rand_quat(&r, q);
        hs_mat_from_trs(t, q, s, m);
        hs_xform_enc e;
        CHECK_MSG(encode_ok(m, 1e-12, &e), "case %d", it);
        if (e.kind != HS_XF_TRS) continue;
        CHECK_MSG((e.s[0] < 0) == (neg % 2 == 1) && e.s[1] > 0 && e.s[2] > 0,
                  "case %d: scales %g %g %g (%d negative)", it, e.s[0], e.s[1], e.s[2], neg);
        for (int k = 0; k < 3; k++) CHECK(fabs(fabs(e.s[k]) - fabs(s[k])) <= 1e-12 * fabs(s[k]));
    }
}

/* Shears: A = U S V^T, written as T R(U) S and a child R(V^T). */
static void shears(void) {
    hs_rng r;
    hs_rng_seed(&r, 13);
    int split = 0;
    for (int it = 0; it < 20000; it++) {
        double m[16];
        hs_mat_identity(m);
        for (int c = 0; c < 3; c++)
            for (int k = 0; k < 3; k++) m[c * 4 + k] = hs_rng_range(&r, -10, 10);
        for (int k = 0; k < 3; k++) m[12 + k] = hs_rng_range(&r, -5, 5);
        hs_xform_enc e;
        CHECK_MSG(encode_ok(m, 1e-3, &e), "case %d", it);
        double smax = fmax(fabs(e.s[0]), fmax(fabs(e.s[1]), fabs(e.s[2])));
        double smin = fmin(fabs(e.s[0]), fmin(fabs(e.s[1]), fabs(e.s[2])));
        double back[16], cond = smax / smin;
        hs_xform_compose(&e, m, back);
        if (e.kind == HS_XF_SPLIT)
            CHECK_MSG(mat_diff(back, m) <= smax * (1e-12 + 1e-14 * cond * cond),
                      "case %d: error %g, cond %g", it, mat_diff(back, m), cond);
        if (e.kind == HS_XF_SPLIT) {
            split++;
            /* Singular values: |s| sorted or not, but their product is |det A|. */
            double det = m[0] * (m[5] * m[10] - m[6] * m[9]) - m[4] * (m[1] * m[10] - m[2] * m[9]) +
                         m[8] * (m[1] * m[6] - m[2] * m[5]);
            double prod = e.s[0] * e.s[1] * e.s[2];
            CHECK_MSG(fabs(prod - det) <= 1e-9 * fmax(fabs(det), 1) * 1e3,
                      "case %d: det %g, product %g", it, det, prod);
        }
    }
    CHECK_MSG(split > 19000, "%d of 20000 random matrices split", split);
}

/* Degenerate matrices: a zero axis, all zero, rank one with a shear. */
static void degenerate(void) {
    hs_xform_enc e;
    double t[3] = {1, -2, 3}, q[4] = {0.1, 0.2, 0.3, 0.9}, m[16];
    double n = sqrt(qdot(q, q));
    for (int k = 0; k < 4; k++) q[k] /= n;
    static const double sc[][3] = {{2, 0, 3}, {0, 0, 5}, {0, 0, 0}, {1e-20, 1, 1}};
    for (size_t i = 0; i < sizeof sc / sizeof sc[0]; i++) {
        hs_mat_from_trs(t, q, sc[i], m);
        CHECK_MSG(encode_ok(m, 1e-12, &e), "scale %zu", i);
        CHECK_MSG(e.kind == HS_XF_TRS || (i == 3 && e.kind == HS_XF_MATRIX), "scale %zu: kind %d",
                  i, e.kind);
        for (int k = 0; e.kind == HS_XF_TRS && k < 3; k++)
            CHECK_MSG(sc[i][k] == 0 ? e.s[k] == 0 : fabs(e.s[k] - sc[i][k]) <= 1e-12 * sc[i][k],
                      "scale %zu axis %d: %g", i, k, e.s[k]);
    }
    /* Rank one, columns not orthogonal: A = u v^T. */
    double u[3] = {1, 2, 3}, v[3] = {0.5, -1, 2};
    hs_mat_identity(m);
    for (int c = 0; c < 3; c++)
        for (int rr = 0; rr < 3; rr++) m[c * 4 + rr] = u[rr] * v[c];
    CHECK(encode_ok(m, 1e-9, &e));
    CHECK(e.kind == HS_XF_SPLIT);
    int zeros = (e.s[0] == 0) + (e.s[1] == 0) + (e.s[2] == 0);
    CHECK_MSG(zeros == 2, "singular values %g %g %g", e.s[0], e.s[1], e.s[2]);
}

/* Identity, projective rows, and the validator's test. */
static void special(void) {
    double m[16];
    hs_xform_enc e;
    hs_err err;
    hs_mat_identity(m);
    CHECK(hs_xform_is_identity(m) && hs_xform_is_affine(m));
    CHECK_OK(hs_xform_encode(m, 0, &e, &err), &err);
    CHECK(e.kind == HS_XF_IDENTITY);
    CHECK(hs_xform_validator_accepts(m));
    m[3] = 0.5;
    CHECK(!hs_xform_is_affine(m));
    CHECK(hs_xform_encode(m, 4, &e, &err) == HS_ERR_INPUT &&
          strstr(err.msg, "node 4 has a projective"));
    CHECK(!hs_xform_validator_accepts(m));
    hs_mat_identity(m);
    m[15] = 1 + 1e-10; /* within the affine tolerance */
    CHECK(hs_xform_is_affine(m) && !hs_xform_is_identity(m));
    hs_mat_identity(m);
    m[5] = 0; /* singular */
    CHECK(!hs_xform_validator_accepts(m));
    /* A shear the validator would accept (it compares norms only) is not
     * written as a matrix. */
    hs_mat_identity(m);
    m[4] = 1e-3;
    CHECK(encode_ok(m, 1e-9, &e));
    CHECK(e.kind == HS_XF_SPLIT);
}

/* Quaternions of random rotations recompose them; w >= 0. */
static void quat_from_rot(void) {
    hs_rng r;
    hs_rng_seed(&r, 14);
    for (int it = 0; it < 20000; it++) {
        double q[4], t[3] = {0, 0, 0}, one[3] = {1, 1, 1}, m[16], R[9], q2[4];
        rand_quat(&r, q);
        if (it % 4 == 0) q[3] = 0; /* 180-degree turns: the trace <= 0 branches */
        double n = sqrt(qdot(q, q));
        for (int k = 0; k < 4; k++) q[k] /= n;
        hs_mat_from_trs(t, q, one, m);
        for (int c = 0; c < 3; c++)
            for (int rr = 0; rr < 3; rr++) R[c * 3 + rr] = m[c * 4 + rr];
        hs_xform_quat_from_rot(R, q2);
        CHECK_MSG(unit_w_pos(q2), "case %d", it);
        CHECK_MSG(fabs(qdot(q, q2)) >= 1 - 1e-12, "case %d: %g", it, fabs(qdot(q, q2)));
    }
}

/* Jacobi: V diag(w) V^T = A, V orthonormal. */
static void sym_eigen(void) {
    hs_rng r;
    hs_rng_seed(&r, 15);
    for (int it = 0; it < 20000; it++) {
        double a[3][3], a0[3][3], v[3][3], w[3];
        for (int i = 0; i < 3; i++)
            for (int j = i; j < 3; j++) a[i][j] = a[j][i] = hs_rng_range(&r, -100, 100);
        if (it % 5 == 0) a[0][1] = a[1][0] = a[0][2] = a[2][0] = 0; /* partly diagonal */
        memcpy(a0, a, sizeof a);
        hs_xform_sym_eigen3(a, v, w);
        double amax = 0, err = 0, orth = 0;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                amax = fmax(amax, fabs(a0[i][j]));
                double x = 0, o = 0;
                for (int k = 0; k < 3; k++) {
                    x += v[i][k] * w[k] * v[j][k];
                    o += v[k][i] * v[k][j];
                }
                err = fmax(err, fabs(x - a0[i][j]));
                orth = fmax(orth, fabs(o - (i == j)));
            }
        CHECK_MSG(err <= 1e-12 * amax && orth <= 1e-12, "case %d: error %g, orthogonality %g", it,
                  err, orth);
    }
}

HS_TEST_MAIN(HS_CASE(trs_roundtrip), HS_CASE(reflections), HS_CASE(shears), HS_CASE(degenerate),
             HS_CASE(special), HS_CASE(quat_from_rot), HS_CASE(sym_eigen))
