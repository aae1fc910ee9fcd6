/* scenes/xform.h: affine transform maths: 4x4 column-major matrices (glTF
 * layout: m[col * 4 + row]), glTF TRS composition, and the decomposition
 * of a matrix back into what glTF can store (xform.c).
 *
 * Decomposition (hs_xform_encode) of an affine matrix M = [A t; 0 1]:
 *  - identity: nothing to store (HS_XF_IDENTITY);
 *  - near-orthogonal columns (pairwise |cos| <= 1e-5) that the Khronos
 *    validator's NODE_MATRIX_NON_TRS test accepts: M itself (HS_XF_MATRIX);
 *  - orthogonal columns (|cos| <= 1e-9): A = R S with S the column lengths,
 *    R a rotation (HS_XF_TRS). A reflection (det A < 0) becomes a negative
 *    x scale. A zero (or negligible: below 1e-15 of the longest, or below
 *    1e-300) column gets scale 0 and R is completed to a right-handed
 *    basis, so a degenerate A is still exact;
 *  - otherwise (shear): the singular value decomposition A = U S V^T from
 *    the eigenvectors of A^T A (cyclic Jacobi), U and V made rotations (a
 *    reflection goes into a negative first singular value), stored as a
 *    parent T R S with R = U and a child rotation q2 = V^T (HS_XF_SPLIT).
 *    The product U S V^T is checked against A (max element error <= 1e-9
 *    times the largest singular value) before it is returned, else
 *    HS_ERR_INTERNAL. The quaternions of U and V^T are less exact when A
 *    is nearly singular (the eigenvectors come from A^T A): T R S R2
 *    recomposes A within about 4e-16 smax cond^2, cond = smax / smin
 *    (tests/test_xform.c measures it);
 * A projective last row (|m[3]|, |m[7]|, |m[11]|, |m[15] - 1| > 1e-9)
 * cannot be stored: HS_ERR_INPUT. Quaternions are (x, y, z, w), unit,
 * with w >= 0.
 *
 * Ownership: callers own all arrays. Thread-safety: reentrant, no state.
 * Complexity: O(1) each (the Jacobi loop is capped at 64 sweeps). */
#ifndef HS_XFORM_H
#define HS_XFORM_H

#include "base.h"

#ifdef __cplusplus
extern "C" {
#endif

void hs_mat_identity(double m[16]);
/* out = a * b (column-major); out may alias neither. */
void hs_mat_mul(const double a[16], const double b[16], double out[16]);
/* glTF TRS: translation t, rotation quaternion q = (x,y,z,w) (normalized
 * here; the zero quaternion is taken as is), scale s: M = T * R * S. */
void hs_mat_from_trs(const double t[3], const double q[4], const double s[3], double out[16]);
/* Applies m to point p (w = 1). */
void hs_mat_apply(const double m[16], const double p[3], double out[3]);

/* 1 if m is exactly the identity. */
int hs_xform_is_identity(const double m[16]);
/* 1 if the last row is (0 0 0 1) within 1e-9 (hs_mat_apply ignores it). */
int hs_xform_is_affine(const double m[16]);

/* Unit quaternion (x, y, z, w), w >= 0, of a rotation matrix R
 * (column-major 3x3: R[c * 3 + r]), Shepperd's method. */
void hs_xform_quat_from_rot(const double R[9], double q[4]);

/* Eigen-decomposition of a symmetric 3x3 matrix by cyclic Jacobi rotations:
 * a is destroyed (its diagonal becomes the eigenvalues w), the columns of v
 * (v[row][col]) are the eigenvectors. */
void hs_xform_sym_eigen3(double a[3][3], double v[3][3], double w[3]);

/* The Khronos validator's NODE_MATRIX_NON_TRS test (glTF-Validator 2.0,
 * node.dart isTrs), with its float32 storage: 1 if it accepts m. */
int hs_xform_validator_accepts(const double m[16]);

typedef enum hs_xform_kind {
    HS_XF_IDENTITY = 0,
    HS_XF_MATRIX = 1,
    HS_XF_TRS = 2,
    HS_XF_SPLIT = 3
} hs_xform_kind;

/* How a local transform is written to glTF (see the top of this file):
 * MATRIX: the matrix; TRS: T(t) R(q) S(s); SPLIT: T(t) R(q) S(s) R(q2). */
typedef struct hs_xform_enc {
    hs_xform_kind kind;
    double t[3], q[4], s[3];
    double q2[4];
} hs_xform_enc;

/* Decomposes m into *out. node only names the node in err's message
 * (HS_NONE: none). Errors: HS_ERR_INPUT (projective), HS_ERR_INTERNAL (the
 * SVD failed its check). */
hs_status hs_xform_encode(const double m[16], uint32_t node, hs_xform_enc *out, hs_err *err);

/* The matrix an encoding stands for (TRS and SPLIT recomposed; MATRIX
 * needs the original and returns m_matrix). */
void hs_xform_compose(const hs_xform_enc *e, const double m_matrix[16], double out[16]);

#ifdef __cplusplus
}
#endif
#endif
