/* scenes/gltf.cpp: glTF 2.0 import and export through tinygltf (gltf.h).
 *
 * tinygltf 2.7.0 accepts many malformed files silently (DESIGN.md) and reads
 * out of bounds on some of them, so import runs in four phases, each one
 * rejecting what the next would mishandle:
 *  1. container: read the file; check the .glb header and chunk lengths;
 *  2. JSON (nlohmann): asset.version, the type and the references of every
 *     core glTF 2.0 property (a schema walk, like the Khronos validator's
 *     TYPE_MISMATCH / UNRESOLVED_REFERENCE checks), required extensions, and
 *     the byte ranges of buffers, bufferViews and accessors;
 *  3. tinygltf: loads the buffers (BIN chunk, data URIs, external files);
 *     images are never decoded (the image callback ignores them), missing
 *     images are warnings;
 *  4. geometry: decode POSITION and indices (strides, offsets, normalized
 *     and sparse accessors), check their values, the node graph (cycles),
 *     transforms and cameras, and build the hs_scene.
 * Schema errors are rejected anywhere in the file; semantic checks cover
 * what hiersah uses (geometry, transforms, cameras), not materials.
 *
 * Mapping: glTF node i is hs_node i and glTF mesh i is hs_mesh i (all its
 * TRIANGLES primitives merged; a POSITION accessor shared by primitives is
 * decoded once). A node listed as a child of several parents is instancing
 * (a DAG), not an error; a cycle is.
 *
 * Export builds a tinygltf::Model (two bufferViews and accessors per mesh
 * with triangles: float32 POSITION with min/max, uint32 indices; the DAG
 * written once per path; a camera node per view) whose one buffer is a
 * placeholder: tinygltf serializes the JSON, and the geometry is streamed
 * from the scene into the file (raw into the .glb BIN chunk, or base64 into
 * the data URI), so it is never copied. The output is opened with
 * scenes/outfile.h: a regular file is written to a temporary file, fsync'ed
 * and renamed into place; a character device, FIFO or "-" is written
 * through. */
#include "scenes/gltf.h"
#include "scenes/outfile.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <new>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

using json = nlohmann::json;

namespace {

/* ==== errors ========================================================== */

/* Thrown inside this file only; caught at the C boundary. */
struct Fail {
    hs_status st;
    std::string msg;
};

[[noreturn]] void fail(hs_status st, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
void fail(hs_status st, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    throw Fail{st, buf};
}

struct Warnings {
    uint32_t n = 0;
    std::string first;
    void add(const std::string &w) {
        if (n == 0) first = w;
        n++;
    }
};

/* A message from tinygltf: first line only, never a whole data URI. */
std::string clean_msg(const std::string &m) {
    std::string s = m.substr(0, m.find('\n'));
    size_t d = s.find("data:");
    if (d != std::string::npos && s.size() > d + 48) s = s.substr(0, d + 48) + "...";
    if (s.size() > 300) s = s.substr(0, 300) + "...";
    return s;
}

/* An nlohmann message without its "[json.exception...] " tag, and with
 * "last read: '...'" cut to a readable length. */
std::string json_msg(const std::exception &e) {
    std::string w = e.what();
    size_t p = w.find("] ");
    if (w.compare(0, 16, "[json.exception.") == 0 && p != std::string::npos) w = w.substr(p + 2);
    size_t lr = w.find("; last read: '");
    if (lr != std::string::npos && w.size() > lr + 14 + 40) w = w.substr(0, lr + 14 + 40) + "...'";
    return w;
}

/* hs_free deleter for arrays handed to the scene. */
struct HsFree {
    void operator()(void *p) const { hs_free(p); }
};
template <class T> using hs_ptr = std::unique_ptr<T, HsFree>;

/* ==== small maths ===================================================== */

const double kPi = 3.14159265358979323846;

bool is_identity(const double m[16]) {
    for (int i = 0; i < 16; i++)
        if (m[i] != ((i % 5) == 0 ? 1.0 : 0.0)) return false;
    return true;
}

/* Affine within rounding (hs_mat_apply ignores the last row, so a
 * projective row would be silently dropped: reject it instead). */
bool is_affine(const double m[16]) {
    const double tol = 1e-9;
    return std::fabs(m[3]) <= tol && std::fabs(m[7]) <= tol &&
           std::fabs(m[11]) <= tol && std::fabs(m[15] - 1.0) <= tol;
}

void cross3(const double a[3], const double b[3], double o[3]) {
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}
double dot3(const double a[3], const double b[3]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
double norm3(const double a[3]) { return std::sqrt(dot3(a, a)); }

/* Quaternion (x, y, z, w) of a rotation matrix R (column-major 3x3:
 * R[c * 3 + r]), Shepperd's method. */
void quat_from_rot(const double R[9], double q[4]) {
    auto m = [&](int r, int c) { return R[c * 3 + r]; };
    double tr = m(0, 0) + m(1, 1) + m(2, 2), S;
    if (tr > 0) {
        S = std::sqrt(tr + 1.0) * 2;
        q[3] = 0.25 * S;
        q[0] = (m(2, 1) - m(1, 2)) / S;
        q[1] = (m(0, 2) - m(2, 0)) / S;
        q[2] = (m(1, 0) - m(0, 1)) / S;
    } else if (m(0, 0) > m(1, 1) && m(0, 0) > m(2, 2)) {
        S = std::sqrt(1.0 + m(0, 0) - m(1, 1) - m(2, 2)) * 2;
        q[3] = (m(2, 1) - m(1, 2)) / S;
        q[0] = 0.25 * S;
        q[1] = (m(0, 1) + m(1, 0)) / S;
        q[2] = (m(0, 2) + m(2, 0)) / S;
    } else if (m(1, 1) > m(2, 2)) {
        S = std::sqrt(1.0 + m(1, 1) - m(0, 0) - m(2, 2)) * 2;
        q[3] = (m(0, 2) - m(2, 0)) / S;
        q[0] = (m(0, 1) + m(1, 0)) / S;
        q[1] = 0.25 * S;
        q[2] = (m(1, 2) + m(2, 1)) / S;
    } else {
        S = std::sqrt(1.0 + m(2, 2) - m(0, 0) - m(1, 1)) * 2;
        q[3] = (m(1, 0) - m(0, 1)) / S;
        q[0] = (m(0, 2) + m(2, 0)) / S;
        q[1] = (m(1, 2) + m(2, 1)) / S;
        q[2] = 0.25 * S;
    }
    double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; i++) q[i] /= n;
    if (q[3] < 0)
        for (int i = 0; i < 4; i++) q[i] = -q[i];
}

/* Eigen-decomposition of a symmetric 3x3 matrix by cyclic Jacobi rotations:
 * a is destroyed (its diagonal becomes the eigenvalues w), the columns of v
 * (v[row][col]) are the eigenvectors. */
void sym_eigen3(double a[3][3], double v[3][3], double w[3]) {
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) v[i][j] = i == j ? 1.0 : 0.0;
    for (int sweep = 0; sweep < 64; sweep++) {
        double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        double diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
        if (off == 0 || off <= 1e-34 * diag) break;
        static const int P[3][2] = {{0, 1}, {0, 2}, {1, 2}};
        for (const auto &pq : P) {
            int p = pq[0], q = pq[1];
            if (a[p][q] == 0) continue;
            double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
            double t = (theta >= 0 ? 1.0 : -1.0) /
                       (std::fabs(theta) + std::sqrt(theta * theta + 1));
            if (!std::isfinite(t)) t = 0.5 / theta;
            double c = 1 / std::sqrt(t * t + 1), s = t * c;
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
void complete_basis(double cols[3][3], bool ok[3]) {
    int nok = ok[0] + ok[1] + ok[2];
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
        int k = std::fabs(a[0]) <= std::fabs(a[1]) && std::fabs(a[0]) <= std::fabs(a[2])
                    ? 0
                    : (std::fabs(a[1]) <= std::fabs(a[2]) ? 1 : 2);
        e[k] = 1;
        int j = (i + 1) % 3;
        cross3(a, e, cols[j]);
        double n = norm3(cols[j]);
        for (int c = 0; c < 3; c++) cols[j][c] /= n;
        ok[j] = true;
    }
    /* Two valid columns: the third is their cross product, right-handed. */
    for (int i = 0; i < 3; i++)
        if (!ok[i]) {
            cross3(cols[(i + 1) % 3], cols[(i + 2) % 3], cols[i]);
            double n = norm3(cols[i]);
            for (int c = 0; c < 3; c++) cols[i][c] /= n;
            ok[i] = true;
        }
}

/* The Khronos validator's NODE_MATRIX_NON_TRS test (glTF-Validator 2.0,
 * node.dart isTrs), ported step by step with its float32 storage: the matrix
 * is decomposed to TRS and recomposed in float32, and the max-column-sum
 * norms must agree within 5e-5. Exact TRS matrices with large scales fail
 * it, so export writes those as TRS properties instead. */
bool validator_accepts_matrix(const double md[16]) {
    float b[16];
    for (int i = 0; i < 16; i++) b[i] = (float)md[i];
    if (b[3] != 0 || b[7] != 0 || b[11] != 0 || b[15] != 1) return false;
    auto det = [](const float *s) {
        double r = s[0], q = s[5], p = s[1], o = s[4], n = r * q - p * o, m = s[6],
               l = s[2], k = r * m - l * o, j = s[7], i = s[3], h = r * j - i * o,
               g = p * m - l * q, f = p * j - i * q, e = l * j - i * m;
        m = s[8];
        i = s[9];
        j = s[10];
        l = s[11];
        return -(i * e - j * f + l * g) * s[12] + (m * e - j * h + l * k) * s[13] -
               (m * f - i * h + l * n) * s[14] + (m * g - i * k + j * n) * s[15];
    };
    auto colnorm = [](const float *s) {
        double q = 0;
        for (int c = 0; c < 4; c++) {
            double r = 0;
            for (int k = 0; k < 4; k++) r += std::fabs((double)s[c * 4 + k]);
            if (r > q) q = r;
        }
        return q;
    };
    double d = det(b);
    if (d == 0) return false;
    auto len = [](float x, float y, float z) {
        return std::sqrt((double)x * x + (double)y * y + (double)z * z);
    };
    double o = len(b[0], b[1], b[2]), n = len(b[4], b[5], b[6]), m = len(b[8], b[9], b[10]);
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
        double c = std::sqrt(dd + 1);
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
        double c = std::sqrt((double)f[bb * 3 + bb] - f[a * 3 + a] - f[a0 * 3 + a0] + 1);
        r[bb] = (float)(c * 0.5);
        c = 0.5 / c;
        r[3] = (float)(((double)f[a * 3 + a0] - f[a0 * 3 + a]) * c);
        r[a] = (float)(((double)f[bb * 3 + a] + f[a * 3 + bb]) * c);
        r[a0] = (float)(((double)f[bb * 3 + a0] + f[a0 * 3 + bb]) * c);
    }
    float sc[3] = {(float)o, (float)n, (float)m};
    double a1 = r[0], a2 = r[1], a3 = r[2], a4 = r[3];
    double a5 = a1 + a1, a6 = a2 + a2, a7 = a3 + a3, a8 = a1 * a5, a9 = a1 * a6,
           b0 = a1 * a7, b1 = a2 * a6, b2 = a2 * a7, b3 = a3 * a7, b4 = a4 * a5,
           b5 = a4 * a6, b6 = a4 * a7;
    float x[16] = {(float)(1 - (b1 + b3)), (float)(a9 + b6), (float)(b0 - b5), 0,
                   (float)(a9 - b6), (float)(1 - (a8 + b3)), (float)(b2 + b4), 0,
                   (float)(b0 + b5), (float)(b2 - b4), (float)(1 - (a8 + b1)), 0,
                   tr[0], tr[1], tr[2], 1};
    for (int c = 0; c < 3; c++)
        for (int q = 0; q < 4; q++) x[c * 4 + q] = (float)(x[c * 4 + q] * sc[c]);
    return std::fabs(colnorm(x) - colnorm(b)) < 0.00005;
}

/* How a local transform is written to glTF. */
struct Encoded {
    enum Kind { IDENTITY, MATRIX, TRS, SPLIT } kind = IDENTITY;
    double t[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
    double q2[4] = {0, 0, 0, 1}; /* SPLIT: the child node's rotation */
};

/* glTF matrices must decompose to TRS. A matrix that the validator accepts
 * is written as is (exact); an orthogonal-column one as TRS properties; a
 * sheared one M = T * U * S * V^T (SVD) as a parent node (T, U, S) and a
 * child node (rotation V^T) that carries the mesh and the children. */
Encoded encode_transform(const double m[16], uint32_t node) {
    Encoded e;
    if (is_identity(m)) return e;
    if (!is_affine(m))
        fail(HS_ERR_INPUT,
             "node %u has a projective transform (last row %g %g %g %g); glTF "
             "needs affine ones",
             node, m[3], m[7], m[11], m[15]);
    double mm[16];
    memcpy(mm, m, sizeof mm);
    mm[3] = mm[7] = mm[11] = 0;
    mm[15] = 1;
    double col[3][3], len[3];
    for (int c = 0; c < 3; c++) {
        for (int r = 0; r < 3; r++) col[c][r] = mm[c * 4 + r];
        len[c] = norm3(col[c]);
    }
    for (int r = 0; r < 3; r++) e.t[r] = mm[12 + r];
    double lmax = std::max(len[0], std::max(len[1], len[2])), shear = 0;
    for (int i = 0; i < 3; i++)
        for (int j = i + 1; j < 3; j++)
            if (len[i] > 0 && len[j] > 0)
                shear = std::max(shear, std::fabs(dot3(col[i], col[j])) / (len[i] * len[j]));
    /* The validator's own test only compares norms and lets shears pass:
     * require near-orthogonal columns too (1e-5 absorbs matrices printed
     * with 6-7 digits, as exporters do; the matrix is written exactly). */
    if (shear <= 1e-5 && validator_accepts_matrix(mm)) {
        e.kind = Encoded::MATRIX;
        return e;
    }
    bool ortho = shear <= 1e-9; /* TRS loses what it cannot express: keep it tiny */
    if (ortho) {
        bool ok[3];
        double rc[3][3];
        for (int c = 0; c < 3; c++) {
            ok[c] = len[c] > 1e-300 && len[c] > 1e-15 * lmax;
            for (int r = 0; r < 3; r++) rc[c][r] = ok[c] ? col[c][r] / len[c] : 0;
            e.s[c] = ok[c] ? len[c] : 0;
        }
        complete_basis(rc, ok);
        double x[3];
        cross3(rc[1], rc[2], x);
        if (dot3(rc[0], x) < 0) { /* a reflection: negative x scale */
            for (int r = 0; r < 3; r++) rc[0][r] = -rc[0][r];
            e.s[0] = -e.s[0];
        }
        double R[9];
        for (int c = 0; c < 3; c++)
            for (int r = 0; r < 3; r++) R[c * 3 + r] = rc[c][r];
        quat_from_rot(R, e.q);
        e.kind = Encoded::TRS;
        return e;
    }
    /* Shear: A = U S V^T from the eigenvectors of A^T A. */
    double ata[3][3], V[3][3], w[3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) ata[i][j] = dot3(col[i], col[j]);
    sym_eigen3(ata, V, w);
    double sig[3], smax = 0;
    for (int i = 0; i < 3; i++) {
        sig[i] = std::sqrt(std::max(w[i], 0.0));
        smax = std::max(smax, sig[i]);
    }
    double vc[3][3], uc[3][3];
    bool uok[3], vok[3] = {true, true, true};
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
            errmax = std::max(errmax, std::fabs(a - col[c][r]));
        }
    if (!(errmax <= 1e-9 * std::max(smax, 1e-300)))
        fail(HS_ERR_INTERNAL, "node %u: cannot decompose its sheared matrix (error %g)",
             node, errmax);
    quat_from_rot(U, e.q);
    quat_from_rot(Vt, e.q2);
    for (int i = 0; i < 3; i++) e.s[i] = sig[i];
    e.kind = Encoded::SPLIT;
    return e;
}

void set_trs(tinygltf::Node &n, const double t[3], const double q[4], const double s[3]) {
    if (t[0] != 0 || t[1] != 0 || t[2] != 0) n.translation.assign(t, t + 3);
    if (q[0] != 0 || q[1] != 0 || q[2] != 0 || q[3] != 1) n.rotation.assign(q, q + 4);
    if (s[0] != 1 || s[1] != 1 || s[2] != 1) n.scale.assign(s, s + 3);
}

/* ==== file and container ============================================== */

std::vector<unsigned char> read_file(const char *path) {
    FILE *f = fopen(path, "rb");
    if (!f) fail(HS_ERR_IO, "cannot open: %s", strerror(errno));
    struct stat st;
    if (fstat(fileno(f), &st) != 0) {
        int e = errno;
        fclose(f);
        fail(HS_ERR_IO, "cannot stat: %s", strerror(e));
    }
    if (S_ISDIR(st.st_mode)) {
        fclose(f);
        fail(HS_ERR_IO, "is a directory");
    }
    if ((uint64_t)st.st_size >= 0xFFFFFFFFull) {
        fclose(f);
        fail(HS_ERR_LIMIT, "file is %llu bytes; glTF files of 4 GiB or more are not supported",
             (unsigned long long)st.st_size);
    }
    std::vector<unsigned char> data((size_t)st.st_size);
    size_t got = data.empty() ? 0 : fread(data.data(), 1, data.size(), f);
    bool bad = ferror(f) != 0;
    int e = errno;
    fclose(f);
    if (bad) fail(HS_ERR_IO, "read error: %s", strerror(e));
    if (got != data.size()) fail(HS_ERR_IO, "file shrank while reading (%zu of %zu bytes)", got, data.size());
    if (data.empty()) fail(HS_ERR_INPUT, "empty file");
    return data;
}

std::string dir_of(const std::string &path) {
    size_t p = path.find_last_of('/');
    return p == std::string::npos ? std::string() : path.substr(0, p);
}

uint32_t rd32(const unsigned char *p) {
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

struct Container {
    bool glb = false;
    const char *json = nullptr;
    size_t json_len = 0;
    size_t bin_len = 0; /* GLB BIN chunk payload, 0 if none */
    bool has_bin = false;
};

const uint32_t kChunkJson = 0x4E4F534A, kChunkBin = 0x004E4942;

Container parse_container(const std::vector<unsigned char> &d) {
    Container c;
    if (d.size() >= 4 && memcmp(d.data(), "glTF", 4) == 0) {
        c.glb = true;
        if (d.size() < 12)
            fail(HS_ERR_INPUT, "truncated .glb: %zu bytes, the header alone needs 12", d.size());
        uint32_t version = rd32(&d[4]), length = rd32(&d[8]);
        if (version == 1)
            fail(HS_ERR_INPUT, "binary glTF 1.0 (.glb version 1) is not supported; only glTF 2.0 is");
        if (version != 2) fail(HS_ERR_INPUT, "unsupported .glb version %u (only 2)", version);
        if (length > d.size())
            fail(HS_ERR_INPUT, "truncated .glb: the header says %u bytes but the file has %zu",
                 length, d.size());
        if (length < d.size())
            fail(HS_ERR_INPUT, "the .glb header says %u bytes but the file has %zu", length, d.size());
        if (length < 20)
            fail(HS_ERR_INPUT, "truncated .glb: %u bytes, no room for the JSON chunk header", length);
        uint32_t jlen = rd32(&d[12]), jtype = rd32(&d[16]);
        if (jtype != kChunkJson)
            fail(HS_ERR_INPUT, "the first .glb chunk has type 0x%08x, not JSON", jtype);
        if (jlen == 0) fail(HS_ERR_INPUT, "the .glb JSON chunk is empty");
        if (20ull + jlen > length)
            fail(HS_ERR_INPUT, "truncated .glb: the JSON chunk has %u bytes but only %u follow its header",
                 jlen, length - 20);
        c.json = (const char *)&d[20];
        c.json_len = jlen;
        uint64_t at = 20ull + jlen;
        if (at < length) {
            if (at + 8 > length)
                fail(HS_ERR_INPUT, "truncated .glb: the chunk after JSON has no complete header");
            uint32_t blen = rd32(&d[at]), btype = rd32(&d[at + 4]);
            if (btype != kChunkBin)
                fail(HS_ERR_INPUT, "the second .glb chunk has type 0x%08x, not BIN", btype);
            if (at + 8 + blen > length)
                fail(HS_ERR_INPUT,
                     "truncated .glb: the BIN chunk has %u bytes but only %llu follow its header",
                     blen, (unsigned long long)(length - at - 8));
            if (blen < 4 || blen % 4)
                fail(HS_ERR_INPUT, "the .glb BIN chunk length %u is not a positive multiple of 4", blen);
            c.has_bin = true;
            c.bin_len = blen;
        }
        return c;
    }
    size_t i = 0;
    if (d.size() >= 3 && d[0] == 0xEF && d[1] == 0xBB && d[2] == 0xBF) i = 3; /* BOM */
    while (i < d.size() && (d[i] == ' ' || d[i] == '\t' || d[i] == '\r' || d[i] == '\n')) i++;
    if (i == d.size() || d[i] != '{')
        fail(HS_ERR_INPUT, "not a glTF file: neither a .glb header nor a JSON object");
    c.json = (const char *)d.data();
    c.json_len = d.size();
    return c;
}

/* Long strings are cut before parsing (precut): the checks need the start
 * of a data URI and its decoded length only. In the DOM a cut string is its
 * first 256 bytes and "\x01<k>", k indexing Parsed::cut. In a .gltf, long
 * base64 data URIs under "uri" are also decoded here (tinygltf 2.7.0's
 * decoder and its string copies took 30 s for 10^7 triangles) and the JSON
 * given to tinygltf names them "\u0001hsmem<k>" instead, served from memory
 * by the file callbacks. Other cut strings reach tinygltf unchanged. */
struct CutString {
    size_t len;      /* length (unescaped) */
    size_t pad;      /* trailing '=' characters */
    int64_t blob;    /* index in Parsed::blobs, -1 if not decoded here */
    bool bad;        /* decoded here, but not valid base64 */
    size_t start, end; /* raw span of the JSON string, quotes included */
};

struct Parsed {
    json root;
    std::vector<CutString> cut;
    std::vector<std::vector<unsigned char>> blobs;
};

/* Strict base64 (standard alphabet, '=' only at the end); false if invalid. */
bool base64_decode_strict(const char *s, size_t n, std::vector<unsigned char> &out) {
    static const struct Table {
        int8_t v[256];
        Table() {
            memset(v, -1, sizeof v);
            const char *a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
            for (int i = 0; i < 64; i++) v[(unsigned char)a[i]] = (int8_t)i;
        }
    } table; /* initialized once, thread-safely (C++11 statics) */
    const int8_t *T = table.v;
    if (n % 4) return false;
    size_t pad = 0;
    while (pad < 2 && n > pad && s[n - 1 - pad] == '=') pad++;
    out.resize(n / 4 * 3 - pad);
    size_t o = 0;
    for (size_t i = 0; i < n; i += 4) {
        int v[4];
        for (int k = 0; k < 4; k++) {
            unsigned char c = (unsigned char)s[i + k];
            v[k] = (c == '=' && i + k >= n - pad) ? 0 : T[c];
            if (v[k] < 0) return false;
        }
        uint32_t w = (uint32_t)v[0] << 18 | (uint32_t)v[1] << 12 | (uint32_t)v[2] << 6 | (uint32_t)v[3];
        if (o < out.size()) out[o++] = (unsigned char)(w >> 16);
        if (o < out.size()) out[o++] = (unsigned char)(w >> 8);
        if (o < out.size()) out[o++] = (unsigned char)w;
    }
    return true;
}

/* Builds the DOM like nlohmann's json_sax_dom_parser, but cuts long
 * strings and stops at a nesting limit (tinygltf recurses on extras). The
 * callback-based parse is not an option: its end_object scans the parent,
 * quadratic in the number of nodes. */
struct DomSax {
    Parsed &out;
    const char *base; /* the original text (cut spans index it) */
    bool decode_uris;
    std::vector<json *> stack;
    json *elem = nullptr;
    std::string last_key, error;
    static const size_t kMaxDepth = 256;

    template <class V> json *put(V &&v) {
        if (stack.empty()) {
            out.root = json(std::forward<V>(v));
            return &out.root;
        }
        json *top = stack.back();
        if (top->is_array()) {
            top->emplace_back(std::forward<V>(v));
            return &top->back();
        }
        *elem = json(std::forward<V>(v));
        return elem;
    }
    bool null() { put(nullptr); return true; }
    bool boolean(bool v) { put(v); return true; }
    bool number_integer(json::number_integer_t v) { put(v); return true; }
    bool number_unsigned(json::number_unsigned_t v) { put(v); return true; }
    bool number_float(json::number_float_t v, const std::string &) { put(v); return true; }
    bool string(std::string &v) {
        size_t k = cut_index(v);
        if (k == SIZE_MAX) {
            put(std::move(v));
            return true;
        }
        /* A string cut by precut(): decode it if it is a data URI. */
        CutString &c = out.cut[k];
        const char *str = base + c.start + 1;
        size_t n = c.end - c.start - 2;
        std::string unesc;
        if (memchr(str, '\\', n)) { /* escapes (rare): unescape a copy */
            try {
                unesc = json::parse(std::string(base + c.start, c.end - c.start)).get<std::string>();
            } catch (const json::exception &e) {
                std::string m = json_msg(e);
                size_t col = m.find("line 1, column ");
                if (col != std::string::npos) m = m.substr(m.find(':', col) + 2);
                error = "JSON syntax error in the string at byte " + std::to_string(c.start) + ": " + m;
                return false;
            }
            str = unesc.data();
            n = unesc.size();
        }
        c.len = n;
        while (c.pad < 2 && c.pad < n && str[n - 1 - c.pad] == '=') c.pad++;
        const char *b64 = n > 5 && memcmp(str, "data:", 5) == 0 ? strstr_n(str, n, ";base64,") : nullptr;
        if (decode_uris && b64 && !stack.empty() && stack.back()->is_object() && last_key == "uri") {
            out.blobs.emplace_back();
            c.bad = !base64_decode_strict(b64 + 8, n - (size_t)(b64 + 8 - str), out.blobs.back());
            for (const char *q = str; q < b64; q++) /* the media type: printable ASCII */
                if ((unsigned char)*q < 0x20 || (unsigned char)*q > 0x7e) c.bad = true;
            c.blob = (int64_t)out.blobs.size() - 1;
        }
        put(std::string(str, std::min<size_t>(n, 256)) + '\x01' + std::to_string(k));
        return true;
    }
    static const char *strstr_n(const char *s, size_t n, const char *needle) {
        size_t m = strlen(needle);
        for (size_t i = 0; i + m <= n && i < 512; i++)
            if (memcmp(s + i, needle, m) == 0) return s + i;
        return nullptr;
    }
    /* The index of a precut() placeholder "\x01cut<k>", or SIZE_MAX. */
    size_t cut_index(const std::string &v) const {
        if (v.size() < 5 || v.size() > 24 || v.compare(0, 4, "\x01" "cut") != 0) return SIZE_MAX;
        char *e = nullptr;
        unsigned long long k = strtoull(v.c_str() + 4, &e, 10);
        return e && !*e && k < out.cut.size() ? (size_t)k : SIZE_MAX;
    }
    bool binary(json::binary_t &) {
        error = "binary value in JSON";
        return false;
    }
    bool start_object(size_t) {
        if (stack.size() >= kMaxDepth) return deep();
        stack.push_back(put(json::value_t::object));
        return true;
    }
    bool key(std::string &k) {
        elem = &(*stack.back())[k];
        last_key = k;
        return true;
    }
    bool end_object() {
        stack.pop_back();
        return true;
    }
    bool start_array(size_t) {
        if (stack.size() >= kMaxDepth) return deep();
        stack.push_back(put(json::value_t::array));
        return true;
    }
    bool end_array() {
        stack.pop_back();
        return true;
    }
    bool deep() {
        error = "JSON is nested deeper than " + std::to_string(kMaxDepth) + " levels";
        return false;
    }
    template <class E> bool parse_error(size_t, const std::string &, const E &ex) {
        error = std::string(ex.id == 406 ? "JSON number out of range: " : "JSON syntax error: ") + json_msg(ex);
        return false;
    }
};

bool has_control(const char *s, size_t n) {
    for (size_t i = 0; i < n; i++)
        if ((unsigned char)s[i] < 0x20) return true;
    return false;
}

/* Copies the JSON text with every string token longer than 4096 bytes
 * replaced by "\u0001cut<k>" (its raw span recorded in out.cut): nlohmann's
 * lexer then never copies a data URI character by character. The scan only
 * tracks quotes and escapes; the parser validates everything else. */
std::string precut(const char *s, size_t n, Parsed &out) {
    std::string o;
    size_t at = 0, i = 0;
    while (i < n) {
        if (s[i] != '"') {
            i++;
            continue;
        }
        size_t start = i++;
        while (i < n && s[i] != '"') i += s[i] == '\\' ? 2 : 1;
        if (i >= n) break; /* unterminated: left to the parser */
        size_t end = ++i;
        /* Raw control characters are left for the parser to reject. */
        if (end - start - 2 > 4096 && !has_control(s + start, end - start)) {
            if (o.empty()) o.reserve(n / 8);
            o.append(s + at, start - at);
            o += "\"\\u0001cut" + std::to_string(out.cut.size()) + "\"";
            out.cut.push_back(CutString{end - start - 2, 0, -1, false, start, end});
            at = end;
        }
    }
    if (out.cut.empty()) return std::string();
    o.append(s + at, n - at);
    return o;
}

void parse_json(const char *s, size_t n, bool decode_uris, Parsed &out) {
    std::string cut = precut(s, n, out);
    const char *t = cut.empty() ? s : cut.data();
    size_t tn = cut.empty() ? n : cut.size();
    DomSax sax{out, s, decode_uris, {}, nullptr, {}, {}};
    bool ok = json::sax_parse(t, t + tn, &sax, json::input_format_t::json, true, false);
    if (!ok || !sax.error.empty())
        fail(HS_ERR_INPUT, "%s", sax.error.empty() ? "JSON syntax error" : sax.error.c_str());
    if (!out.root.is_object()) fail(HS_ERR_INPUT, "the JSON root is not an object");
}

/* The JSON text for tinygltf: decoded data URIs replaced by their names. */
std::string rewrite_json(const char *s, size_t n, const Parsed &p) {
    std::string o;
    size_t at = 0;
    for (const CutString &c : p.cut) {
        if (c.blob < 0) continue;
        o.append(s + at, c.start - at);
        o += "\"\\u0001hsmem" + std::to_string(c.blob) + "\"";
        at = c.end;
    }
    o.append(s + at, n - at);
    return o;
}

const char kMemPrefix[] = "\x01hsmem";

/* The blob a tinygltf file name refers to, or -1. */
int64_t mem_blob(const std::string &path, const Parsed &p) {
    size_t slash = path.find_last_of('/');
    std::string b = slash == std::string::npos ? path : path.substr(slash + 1);
    if (b.compare(0, sizeof kMemPrefix - 1, kMemPrefix) != 0) return -1;
    char *e = nullptr;
    unsigned long long k = strtoull(b.c_str() + sizeof kMemPrefix - 1, &e, 10);
    return e && !*e && k < p.blobs.size() ? (int64_t)k : -1;
}

bool mem_exists(const std::string &path, void *u) {
    return mem_blob(path, *(Parsed *)u) >= 0 || tinygltf::FileExists(path, nullptr);
}
std::string mem_expand(const std::string &path, void *) { return path; }
bool mem_read(std::vector<unsigned char> *out, std::string *err, const std::string &path, void *u) {
    Parsed &p = *(Parsed *)u;
    int64_t k = mem_blob(path, p);
    if (k < 0) return tinygltf::ReadWholeFile(out, err, path, nullptr);
    out->swap(p.blobs[(size_t)k]); /* read once: the buffer takes it over */
    return true;
}
bool mem_write(std::string *err, const std::string &path, const std::vector<unsigned char> &d, void *) {
    return tinygltf::WriteWholeFile(err, path, d, nullptr);
}

/* Decoded length of a base64 data URI, or -1 if it is not one tinygltf
 * decodes (";base64," and a payload of whole 4-character groups). */
int64_t data_uri_bytes(const std::string &uri, const std::vector<CutString> &cut) {
    size_t b = uri.find(";base64,");
    if (b == std::string::npos) return -1;
    size_t len = uri.size(), pad = 0;
    size_t mark = uri.find('\x01');
    if (mark != std::string::npos && mark == 256) {
        size_t k = strtoull(uri.c_str() + mark + 1, nullptr, 10);
        if (k < cut.size()) {
            len = cut[k].len;
            pad = cut[k].pad;
        }
    } else {
        while (pad < 2 && pad < len && uri[len - 1 - pad] == '=') pad++;
    }
    size_t payload = len - (b + 8);
    if (payload % 4) return -1;
    return (int64_t)(payload / 4 * 3) - (int64_t)pad;
}

/* ==== JSON checks ===================================================== */

std::string snippet(const json &v) {
    std::string s = v.dump(-1, ' ', false, json::error_handler_t::replace);
    if (s.size() > 60) s = s.substr(0, 57) + "...";
    return s;
}

const char *type_desc(const json &v) {
    switch (v.type()) {
    case json::value_t::object: return "an object";
    case json::value_t::array: return "an array";
    case json::value_t::string: return "a string";
    case json::value_t::boolean: return "a boolean";
    case json::value_t::null: return "null";
    case json::value_t::number_float: return "a number";
    default: return "an integer";
    }
}

[[noreturn]] void mismatch(const json &v, const char *want, const std::string &path) {
    fail(HS_ERR_INPUT, "%s: expected %s, got %s %s", path.c_str(), want, type_desc(v),
         snippet(v).c_str());
}

bool is_uint(const json &v) {
    return v.is_number_unsigned() || (v.is_number_integer() && v.get<int64_t>() >= 0);
}

void check_version(const json &root) {
    auto a = root.find("asset");
    if (a == root.end())
        fail(HS_ERR_INPUT, "no 'asset' object: not a glTF 2.0 file (glTF 2.0 requires asset.version)");
    if (!a->is_object()) mismatch(*a, "an object", "/asset");
    auto v = a->find("version");
    if (v == a->end()) fail(HS_ERR_INPUT, "asset.version is missing: not a glTF 2.0 file");
    if (!v->is_string()) {
        if (v->is_number())
            fail(HS_ERR_INPUT,
                 "asset.version is the number %s: a glTF 1.0 file? Only glTF 2.0 is supported",
                 snippet(*v).c_str());
        mismatch(*v, "a string", "/asset/version");
    }
    const std::string &vs = v->get_ref<const std::string &>();
    unsigned major = 0, minor = 0;
    char tail;
    if (sscanf(vs.c_str(), "%u.%u%c", &major, &minor, &tail) != 2)
        fail(HS_ERR_INPUT, "asset.version \"%s\" is not of the form major.minor", vs.c_str());
    if (major < 2)
        fail(HS_ERR_INPUT, "glTF %s files are not supported (asset.version \"%s\"); only glTF 2.0 is",
             vs.c_str(), vs.c_str());
    if (major > 2)
        fail(HS_ERR_INPUT, "unsupported glTF version \"%s\" (only 2.x)", vs.c_str());
    auto mv = a->find("minVersion");
    if (mv != a->end() && mv->is_string()) {
        unsigned M = 0, m = 0;
        if (sscanf(mv->get_ref<const std::string &>().c_str(), "%u.%u", &M, &m) == 2 &&
            (M > 2 || (M == 2 && m > 0)))
            fail(HS_ERR_INPUT, "the file requires glTF %u.%u (asset.minVersion); only 2.0 is supported", M, m);
    }
}

/* The glTF 2.0 core schema, as far as types and references go. */
enum Kind : uint8_t { K_ANY, K_STR, K_BOOL, K_NUM, K_INT, K_UINT, K_ID, K_OBJ, K_ARR };

struct Schema;
struct Field {
    const char *key;
    Kind kind;
    Kind elem;          /* K_ARR: kind of the elements */
    bool req;
    const Schema *sub;  /* K_OBJ, or K_ARR of K_OBJ */
    const char *ref;    /* K_ID, or K_ARR of K_ID: root collection */
    uint8_t len;        /* K_ARR: exact length, 0 = any */
};
struct Schema {
    const Field *f;
    size_t n;
    Kind wild;          /* kind of every unlisted member (K_ANY: unchecked) */
    const char *wild_ref;
};

#define F(key, kind) {key, kind, K_ANY, false, nullptr, nullptr, 0}
#define FR(key, kind) {key, kind, K_ANY, true, nullptr, nullptr, 0}
#define FID(key, ref) {key, K_ID, K_ANY, false, nullptr, ref, 0}
#define FIDR(key, ref) {key, K_ID, K_ANY, true, nullptr, ref, 0}
#define FOBJ(key, sub) {key, K_OBJ, K_ANY, false, &sub, nullptr, 0}
#define FOBJR(key, sub) {key, K_OBJ, K_ANY, true, &sub, nullptr, 0}
#define FARR(key, elem, len) {key, K_ARR, elem, false, nullptr, nullptr, len}
#define FARRID(key, ref) {key, K_ARR, K_ID, false, nullptr, ref, 0}
#define FARROBJ(key, sub, req) {key, K_ARR, K_OBJ, req, &sub, nullptr, 0}
#define SCHEMA(name, ...)                                            \
    const Field name##_f[] = {__VA_ARGS__};                          \
    const Schema name = {name##_f, sizeof name##_f / sizeof name##_f[0], K_ANY, nullptr}

SCHEMA(S_texinfo, FIDR("index", "textures"), F("texCoord", K_UINT));
SCHEMA(S_normaltex, FIDR("index", "textures"), F("texCoord", K_UINT), F("scale", K_NUM));
SCHEMA(S_occltex, FIDR("index", "textures"), F("texCoord", K_UINT), F("strength", K_NUM));
SCHEMA(S_pbr, FARR("baseColorFactor", K_NUM, 4), FOBJ("baseColorTexture", S_texinfo),
       F("metallicFactor", K_NUM), F("roughnessFactor", K_NUM),
       FOBJ("metallicRoughnessTexture", S_texinfo));
SCHEMA(S_material, FOBJ("pbrMetallicRoughness", S_pbr), FOBJ("normalTexture", S_normaltex),
       FOBJ("occlusionTexture", S_occltex), FOBJ("emissiveTexture", S_texinfo),
       FARR("emissiveFactor", K_NUM, 3), F("alphaMode", K_STR), F("alphaCutoff", K_NUM),
       F("doubleSided", K_BOOL), F("name", K_STR));
SCHEMA(S_sp_indices, FIDR("bufferView", "bufferViews"), F("byteOffset", K_UINT),
       FR("componentType", K_INT));
SCHEMA(S_sp_values, FIDR("bufferView", "bufferViews"), F("byteOffset", K_UINT));
SCHEMA(S_sparse, FR("count", K_INT), FOBJR("indices", S_sp_indices), FOBJR("values", S_sp_values));
SCHEMA(S_accessor, FID("bufferView", "bufferViews"), F("byteOffset", K_UINT),
       FR("componentType", K_INT), F("normalized", K_BOOL), FR("count", K_INT),
       FR("type", K_STR), FARR("max", K_NUM, 0), FARR("min", K_NUM, 0),
       FOBJ("sparse", S_sparse), F("name", K_STR));
SCHEMA(S_target, FID("node", "nodes"), FR("path", K_STR));
SCHEMA(S_channel, FR("sampler", K_UINT), FOBJR("target", S_target));
SCHEMA(S_asampler, FIDR("input", "accessors"), F("interpolation", K_STR),
       FIDR("output", "accessors"));
SCHEMA(S_animation, FARROBJ("channels", S_channel, true), FARROBJ("samplers", S_asampler, true),
       F("name", K_STR));
SCHEMA(S_asset, F("copyright", K_STR), F("generator", K_STR), FR("version", K_STR),
       F("minVersion", K_STR));
SCHEMA(S_buffer, F("uri", K_STR), FR("byteLength", K_INT), F("name", K_STR));
SCHEMA(S_bufferview, FIDR("buffer", "buffers"), F("byteOffset", K_UINT), FR("byteLength", K_INT),
       F("byteStride", K_INT), F("target", K_INT), F("name", K_STR));
SCHEMA(S_ortho, FR("xmag", K_NUM), FR("ymag", K_NUM), FR("zfar", K_NUM), FR("znear", K_NUM));
SCHEMA(S_persp, F("aspectRatio", K_NUM), FR("yfov", K_NUM), F("zfar", K_NUM), FR("znear", K_NUM));
SCHEMA(S_camera, FOBJ("orthographic", S_ortho), FOBJ("perspective", S_persp), FR("type", K_STR),
       F("name", K_STR));
SCHEMA(S_image, F("uri", K_STR), F("mimeType", K_STR), FID("bufferView", "bufferViews"),
       F("name", K_STR));
const Field S_attributes_f[] = {F("extensions", K_ANY)};
const Schema S_attributes = {S_attributes_f, 1, K_ID, "accessors"};
SCHEMA(S_primitive, FOBJR("attributes", S_attributes), FID("indices", "accessors"),
       FID("material", "materials"), F("mode", K_INT), FARROBJ("targets", S_attributes, false));
SCHEMA(S_mesh, FARROBJ("primitives", S_primitive, true), FARR("weights", K_NUM, 0), F("name", K_STR));
SCHEMA(S_node, FID("camera", "cameras"), FARRID("children", "nodes"), FID("skin", "skins"),
       FARR("matrix", K_NUM, 16), FID("mesh", "meshes"), FARR("rotation", K_NUM, 4),
       FARR("scale", K_NUM, 3), FARR("translation", K_NUM, 3), FARR("weights", K_NUM, 0),
       F("name", K_STR));
SCHEMA(S_sampler, F("magFilter", K_INT), F("minFilter", K_INT), F("wrapS", K_INT),
       F("wrapT", K_INT), F("name", K_STR));
SCHEMA(S_scene, FARRID("nodes", "nodes"), F("name", K_STR));
SCHEMA(S_skin, FID("inverseBindMatrices", "accessors"), FID("skeleton", "nodes"),
       {"joints", K_ARR, K_ID, true, nullptr, "nodes", 0}, F("name", K_STR));
SCHEMA(S_texture, FID("sampler", "samplers"), FID("source", "images"), F("name", K_STR));
SCHEMA(S_root, FARR("extensionsUsed", K_STR, 0), FARR("extensionsRequired", K_STR, 0),
       FOBJR("asset", S_asset), FARROBJ("accessors", S_accessor, false),
       FARROBJ("animations", S_animation, false), FARROBJ("buffers", S_buffer, false),
       FARROBJ("bufferViews", S_bufferview, false), FARROBJ("cameras", S_camera, false),
       FARROBJ("images", S_image, false), FARROBJ("materials", S_material, false),
       FARROBJ("meshes", S_mesh, false), FARROBJ("nodes", S_node, false),
       FARROBJ("samplers", S_sampler, false), FID("scene", "scenes"),
       FARROBJ("scenes", S_scene, false), FARROBJ("skins", S_skin, false),
       FARROBJ("textures", S_texture, false));

#undef F
#undef FR
#undef FID
#undef FIDR
#undef FOBJ
#undef FOBJR
#undef FARR
#undef FARRID
#undef FARROBJ
#undef SCHEMA

struct SchemaWalk {
    const json &root;

    size_t count(const char *coll) const {
        auto it = root.find(coll);
        return it != root.end() && it->is_array() ? it->size() : 0;
    }

    void value(const json &v, Kind k, const Schema *sub, const char *ref,
               const std::string &path) const {
        switch (k) {
        case K_ANY: return;
        case K_STR:
            if (!v.is_string()) mismatch(v, "a string", path);
            return;
        case K_BOOL:
            if (!v.is_boolean()) mismatch(v, "a boolean", path);
            return;
        case K_NUM:
            if (!v.is_number()) mismatch(v, "a number", path);
            return;
        case K_INT:
            if (!v.is_number_integer()) mismatch(v, "an integer", path);
            return;
        case K_UINT:
            if (!is_uint(v)) mismatch(v, "a non-negative integer", path);
            return;
        case K_ID: {
            if (!is_uint(v)) mismatch(v, "an index (a non-negative integer)", path);
            uint64_t i = v.get<uint64_t>();
            size_t n = count(ref);
            if (i >= n)
                fail(HS_ERR_INPUT, "%s: refers to %s[%llu] but the file has %zu %s", path.c_str(),
                     ref, (unsigned long long)i, n, ref);
            return;
        }
        case K_OBJ:
            if (!v.is_object()) mismatch(v, "an object", path);
            object(v, *sub, path);
            return;
        case K_ARR: return; /* arrays are handled by the field */
        }
    }

    void object(const json &o, const Schema &s, const std::string &path) const {
        for (size_t i = 0; i < s.n; i++) {
            const Field &f = s.f[i];
            auto it = o.find(f.key);
            if (it == o.end()) {
                if (f.req)
                    fail(HS_ERR_INPUT, "%s: required property '%s' is missing",
                         path.empty() ? "(root)" : path.c_str(), f.key);
                continue;
            }
            std::string p = path + "/" + f.key;
            if (f.kind == K_ARR) {
                if (!it->is_array()) mismatch(*it, "an array", p);
                if (f.len && it->size() != f.len)
                    fail(HS_ERR_INPUT, "%s: expected %u numbers, got %zu", p.c_str(), f.len, it->size());
                size_t k = 0;
                for (const json &e : *it) value(e, f.elem, f.sub, f.ref, p + "/" + std::to_string(k++));
            } else {
                value(*it, f.kind, f.sub, f.ref, p);
            }
        }
        if (s.wild != K_ANY)
            for (auto it = o.begin(); it != o.end(); ++it) {
                if (it.key() == "extensions" || it.key() == "extras") continue;
                value(it.value(), s.wild, nullptr, s.wild_ref, path + "/" + it.key());
            }
        auto e = o.find("extensions");
        if (e != o.end()) {
            if (!e->is_object()) mismatch(*e, "an object", path + "/extensions");
            for (auto it = e->begin(); it != e->end(); ++it)
                if (!it->is_object()) mismatch(*it, "an object", path + "/extensions/" + it.key());
        }
    }
};

bool str_in(const json &root, const char *list, const char *name) {
    auto it = root.find(list);
    if (it == root.end() || !it->is_array()) return false;
    for (const json &e : *it)
        if (e.is_string() && e.get_ref<const std::string &>() == name) return true;
    return false;
}

/* Required extensions that change no geometry or transform, or that this
 * file implements (KHR_mesh_quantization). Anything else is refused. */
bool ext_supported(const std::string &e) {
    static const char *const ok[] = {
        "KHR_mesh_quantization", "KHR_texture_transform", "KHR_texture_basisu",
        "EXT_texture_webp", "EXT_texture_avif", "KHR_lights_punctual",
        "KHR_materials_variants", "KHR_xmp_json_ld", "EXT_lights_image_based",
        "MSFT_texture_dds", "KHR_materials_pbrSpecularGlossiness", "KHR_technique_webgl",
        "KHR_techniques_webgl", "KHR_materials_common"};
    for (const char *k : ok)
        if (e == k) return true;
    return e.compare(0, 14, "KHR_materials_") == 0;
}

void check_extensions(const json &root, Warnings &warn) {
    auto it = root.find("extensionsRequired");
    if (it != root.end())
        for (const json &e : *it) {
            const std::string &n = e.get_ref<const std::string &>();
            if (n == "KHR_draco_mesh_compression")
                fail(HS_ERR_INPUT,
                     "required extension KHR_draco_mesh_compression is not supported "
                     "(Draco-compressed meshes cannot be read; re-export without Draco)");
            if (n == "EXT_meshopt_compression")
                fail(HS_ERR_INPUT,
                     "required extension EXT_meshopt_compression is not supported "
                     "(compressed buffers cannot be read)");
            if (!ext_supported(n))
                fail(HS_ERR_INPUT, "required extension %s is not supported", n.c_str());
        }
    static const char *const geo[] = {"EXT_mesh_gpu_instancing", "EXT_meshopt_compression"};
    for (const char *g : geo)
        if (str_in(root, "extensionsUsed", g) && !str_in(root, "extensionsRequired", g))
            warn.add(std::string(g) + " is used but not supported: its fallback is loaded");
}

/* ==== byte layout checks (before tinygltf reads anything) ============= */

int comp_size(int ct) {
    switch (ct) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0; /* INT (5124) and DOUBLE are not glTF 2.0 accessor types */
    }
}

const char *comp_name(int ct) {
    switch (ct) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return "BYTE";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
    case TINYGLTF_COMPONENT_TYPE_SHORT: return "SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
    case TINYGLTF_COMPONENT_TYPE_INT: return "INT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "UNSIGNED_INT";
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return "FLOAT";
    case TINYGLTF_COMPONENT_TYPE_DOUBLE: return "DOUBLE";
    default: return "unknown";
    }
}

/* Components of an accessor type string; 0 if unknown. cols: matrix columns. */
int type_comps(const std::string &t, int *cols) {
    static const struct { const char *n; int c, cols; } T[] = {
        {"SCALAR", 1, 1}, {"VEC2", 2, 1}, {"VEC3", 3, 1}, {"VEC4", 4, 1},
        {"MAT2", 4, 2},   {"MAT3", 9, 3}, {"MAT4", 16, 4}};
    for (const auto &x : T)
        if (t == x.n) {
            *cols = x.cols;
            return x.c;
        }
    return 0;
}

/* Bytes of one element: matrix columns start on 4-byte boundaries. */
uint64_t elem_size(int comps, int cols, int cs) {
    if (cols == 1) return (uint64_t)comps * cs;
    uint64_t col = (uint64_t)(comps / cols) * cs;
    col = (col + 3) & ~3ull;
    return col * cols;
}

uint64_t ju(const json &o, const char *k, uint64_t def = 0) {
    auto it = o.find(k);
    return it == o.end() ? def : it->get<uint64_t>();
}
int64_t ji(const json &o, const char *k, int64_t def = 0) {
    auto it = o.find(k);
    return it == o.end() ? def : it->get<int64_t>();
}

std::string url_decode(const std::string &s) { /* as tinygltf's dlib::urldecode */
    std::string r;
    auto hex = [](char c) {
        return c >= '0' && c <= '9' ? c - '0'
               : (c >= 'a' && c <= 'f') ? c - 'a' + 10
               : (c >= 'A' && c <= 'F') ? c - 'A' + 10 : 0;
    };
    for (size_t i = 0; i < s.size(); i++) {
        if (s[i] == '+')
            r += ' ';
        else if (s[i] == '%' && i + 2 < s.size()) {
            r += (char)(hex(s[i + 1]) << 4 | hex(s[i + 2]));
            i += 2;
        } else
            r += s[i];
    }
    return r;
}

/* Returns the declared byteLength of every buffer. */
std::vector<uint64_t> check_layout(const Parsed &pj, const Container &c, const std::string &basedir) {
    const json &root = pj.root;
    const std::vector<CutString> &cut = pj.cut;
    std::vector<uint64_t> buf_len, bv_off, bv_len, bv_stride;
    if (root.contains("buffers")) {
        size_t i = 0;
        for (const json &b : root["buffers"]) {
            int64_t len = ji(b, "byteLength");
            if (len < 1) fail(HS_ERR_INPUT, "/buffers/%zu/byteLength: %lld, must be at least 1", i, (long long)len);
            auto u = b.find("uri");
            if (u == b.end()) {
                if (!c.glb)
                    fail(HS_ERR_INPUT, "buffer %zu has no uri (only a .glb may store a buffer in its BIN chunk)", i);
                if (i != 0)
                    fail(HS_ERR_INPUT, "buffer %zu has no uri (only buffer 0 may use the .glb BIN chunk)", i);
                if (!c.has_bin)
                    fail(HS_ERR_INPUT, "buffer 0 refers to the .glb BIN chunk but the file has none");
                if ((uint64_t)len > c.bin_len)
                    fail(HS_ERR_INPUT, "buffer 0 has byteLength %lld but the .glb BIN chunk has only %zu bytes",
                         (long long)len, c.bin_len);
            } else {
                const std::string &uri = u->get_ref<const std::string &>();
                if (uri.compare(0, 5, "data:") == 0) {
                    if (uri.find(";base64,") == std::string::npos)
                        fail(HS_ERR_INPUT, "buffer %zu: only base64 data URIs are supported", i);
                    int64_t dl = data_uri_bytes(uri, cut);
                    size_t mark = uri.find('\x01');
                    if (mark == 256) { /* decoded while parsing: its size is exact */
                        size_t k = strtoull(uri.c_str() + mark + 1, nullptr, 10);
                        if (k < cut.size() && cut[k].blob >= 0)
                            dl = cut[k].bad ? -1 : (int64_t)pj.blobs[(size_t)cut[k].blob].size();
                    }
                    if (dl < 0)
                        fail(HS_ERR_INPUT, "buffer %zu: its data URI is not valid base64", i);
                    if (dl != len)
                        fail(HS_ERR_INPUT, "buffer %zu: its data URI decodes to %lld bytes but byteLength is %lld",
                             i, (long long)dl, (long long)len);
                } else {
                    std::string dec = url_decode(uri);
                    std::string p = dec.empty() || dec[0] == '/' || basedir.empty() ? dec : basedir + "/" + dec;
                    struct stat st;
                    if (dec.empty() || stat(p.c_str(), &st) != 0)
                        fail(HS_ERR_IO, "buffer %zu: cannot open '%s': %s", i, uri.c_str(),
                             dec.empty() ? "empty uri" : strerror(errno));
                    if (!S_ISREG(st.st_mode))
                        fail(HS_ERR_IO, "buffer %zu: '%s' is not a regular file", i, uri.c_str());
                    if ((uint64_t)st.st_size != (uint64_t)len)
                        fail(HS_ERR_INPUT, "buffer %zu: '%s' has %llu bytes but byteLength is %lld", i,
                             uri.c_str(), (unsigned long long)st.st_size, (long long)len);
                }
            }
            buf_len.push_back((uint64_t)len);
            i++;
        }
    }
    if (root.contains("bufferViews")) {
        size_t i = 0;
        for (const json &v : root["bufferViews"]) {
            uint64_t b = ju(v, "buffer"), off = ju(v, "byteOffset");
            int64_t len = ji(v, "byteLength"), stride = ji(v, "byteStride", 0);
            if (len < 1) fail(HS_ERR_INPUT, "/bufferViews/%zu/byteLength: %lld, must be at least 1", i, (long long)len);
            if (off + (uint64_t)len > buf_len[b])
                fail(HS_ERR_INPUT, "bufferView %zu (bytes %llu..%llu) runs past the end of buffer %llu (%llu bytes)",
                     i, (unsigned long long)off, (unsigned long long)(off + len), (unsigned long long)b,
                     (unsigned long long)buf_len[b]);
            if (v.contains("byteStride") && (stride < 4 || stride > 252 || stride % 4))
                fail(HS_ERR_INPUT, "bufferView %zu: byteStride %lld is not a multiple of 4 in [4, 252]", i,
                     (long long)stride);
            bv_off.push_back(off);
            bv_len.push_back((uint64_t)len);
            bv_stride.push_back(v.contains("byteStride") ? (uint64_t)stride : 0);
            i++;
        }
    }
    if (root.contains("accessors")) {
        size_t i = 0;
        for (const json &a : root["accessors"]) {
            int64_t ct = ji(a, "componentType"), count = ji(a, "count");
            int cs = comp_size((int)ct), cols = 1;
            if (!cs)
                fail(HS_ERR_INPUT, "accessor %zu: componentType %lld (%s) is not allowed in glTF 2.0", i,
                     (long long)ct, comp_name((int)ct));
            const std::string &type = a["type"].get_ref<const std::string &>();
            int comps = type_comps(type, &cols);
            if (!comps) fail(HS_ERR_INPUT, "accessor %zu: unknown type \"%s\"", i, type.c_str());
            if (count < 1) fail(HS_ERR_INPUT, "accessor %zu: count %lld, must be at least 1", i, (long long)count);
            uint64_t es = elem_size(comps, cols, cs);
            uint64_t aoff = ju(a, "byteOffset");
            if (a.contains("bufferView")) {
                uint64_t bv = ju(a, "bufferView");
                uint64_t stride = bv_stride[bv] ? bv_stride[bv] : es;
                if (stride < es)
                    fail(HS_ERR_INPUT, "accessor %zu: bufferView %llu's byteStride %llu is smaller than one %s %s element (%llu bytes)",
                         i, (unsigned long long)bv, (unsigned long long)stride, type.c_str(),
                         comp_name((int)ct), (unsigned long long)es);
                uint64_t need = aoff + stride * (uint64_t)(count - 1) + es;
                if (need > bv_len[bv])
                    fail(HS_ERR_INPUT,
                         "accessor %zu: %lld elements of %llu bytes from offset %llu need %llu bytes but bufferView %llu has %llu",
                         i, (long long)count, (unsigned long long)es, (unsigned long long)aoff,
                         (unsigned long long)need, (unsigned long long)bv, (unsigned long long)bv_len[bv]);
            } else if (aoff) {
                fail(HS_ERR_INPUT, "accessor %zu has a byteOffset but no bufferView", i);
            }
            auto sp = a.find("sparse");
            if (sp != a.end()) {
                int64_t sc = ji(*sp, "count");
                if (sc < 1 || sc > count)
                    fail(HS_ERR_INPUT, "accessor %zu: sparse count %lld is not in [1, %lld]", i, (long long)sc,
                         (long long)count);
                const json &ix = (*sp)["indices"], &vx = (*sp)["values"];
                int ict = (int)ji(ix, "componentType");
                if (ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                    ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
                    fail(HS_ERR_INPUT, "accessor %zu: sparse indices have componentType %d (%s), not an unsigned type",
                         i, ict, comp_name(ict));
                uint64_t ibv = ju(ix, "bufferView"), ioff = ju(ix, "byteOffset");
                uint64_t vbv = ju(vx, "bufferView"), voff = ju(vx, "byteOffset");
                if (ioff > 0x7fffffff || voff > 0x7fffffff)
                    fail(HS_ERR_LIMIT, "accessor %zu: sparse byteOffset above 2^31 is not supported", i);
                if (ioff + (uint64_t)sc * comp_size(ict) > bv_len[ibv])
                    fail(HS_ERR_INPUT, "accessor %zu: %lld sparse indices from offset %llu run past bufferView %llu (%llu bytes)",
                         i, (long long)sc, (unsigned long long)ioff, (unsigned long long)ibv,
                         (unsigned long long)bv_len[ibv]);
                if (voff + (uint64_t)sc * es > bv_len[vbv])
                    fail(HS_ERR_INPUT, "accessor %zu: %lld sparse values from offset %llu run past bufferView %llu (%llu bytes)",
                         i, (long long)sc, (unsigned long long)voff, (unsigned long long)vbv,
                         (unsigned long long)bv_len[vbv]);
            }
            i++;
        }
    }
    /* Primitive modes, cameras, node transforms: values tinygltf passes on
     * unchecked. */
    if (root.contains("meshes")) {
        size_t mi = 0;
        for (const json &m : root["meshes"]) {
            size_t pi = 0;
            for (const json &p : m["primitives"]) {
                int64_t mode = ji(p, "mode", 4);
                if (mode < 0 || mode > 6)
                    fail(HS_ERR_INPUT, "mesh %zu primitive %zu: mode %lld is not a glTF primitive mode", mi, pi,
                         (long long)mode);
                auto ex = p.find("extensions");
                if (ex != p.end() && ex->contains("KHR_draco_mesh_compression")) {
                    /* Used but not required: the uncompressed fallback must exist. */
                    const json &acc = root["accessors"];
                    bool ok = true;
                    auto chk = [&](uint64_t ai) {
                        const json &a = acc[ai];
                        if (!a.contains("bufferView") && !a.contains("sparse")) ok = false;
                    };
                    for (auto it = p["attributes"].begin(); it != p["attributes"].end(); ++it)
                        if (it.key() == "POSITION") chk(it->get<uint64_t>());
                    if (p.contains("indices")) chk(p["indices"].get<uint64_t>());
                    if (!ok)
                        fail(HS_ERR_INPUT,
                             "mesh %zu primitive %zu is compressed with KHR_draco_mesh_compression (not "
                             "supported) and has no uncompressed fallback",
                             mi, pi);
                }
                pi++;
            }
            mi++;
        }
    }
    if (root.contains("cameras")) {
        size_t i = 0;
        for (const json &cam : root["cameras"]) {
            const std::string &t = cam["type"].get_ref<const std::string &>();
            if (t != "perspective" && t != "orthographic")
                fail(HS_ERR_INPUT, "camera %zu: type \"%s\" is neither perspective nor orthographic", i, t.c_str());
            if (!cam.contains(t)) fail(HS_ERR_INPUT, "camera %zu: type is %s but '%s' is missing", i, t.c_str(), t.c_str());
            i++;
        }
    }
    if (root.contains("nodes")) {
        size_t i = 0;
        for (const json &n : root["nodes"]) {
            if (n.contains("matrix") && (n.contains("translation") || n.contains("rotation") || n.contains("scale")))
                fail(HS_ERR_INPUT, "node %zu has both a matrix and translation/rotation/scale", i);
            i++;
        }
    }
    return buf_len;
}

/* ==== tinygltf ======================================================== */

bool skip_image(tinygltf::Image *, const int, std::string *, std::string *, int, int,
                const unsigned char *, int, void *) {
    return true; /* no pixels needed */
}

/* ==== accessor decoding =============================================== */

double read_comp(const unsigned char *p, int ct, bool norm) {
    switch (ct) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
        int8_t v;
        memcpy(&v, p, 1);
        return norm ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return norm ? *p / 255.0 : *p;
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
        int16_t v;
        memcpy(&v, p, 2);
        return norm ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t v;
        memcpy(&v, p, 2);
        return norm ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        uint32_t v;
        memcpy(&v, p, 4);
        return v;
    }
    default: {
        float v;
        memcpy(&v, p, 4);
        return v;
    }
    }
}

uint32_t read_uint(const unsigned char *p, int ct) {
    if (ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) return *p;
    if (ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
        uint16_t v;
        memcpy(&v, p, 2);
        return v;
    }
    uint32_t v;
    memcpy(&v, p, 4);
    return v;
}

const unsigned char *view_ptr(const tinygltf::Model &m, int bv, size_t off) {
    const tinygltf::BufferView &v = m.bufferViews[(size_t)bv];
    return m.buffers[(size_t)v.buffer].data.data() + v.byteOffset + off;
}

/* Applies a sparse accessor's substitutions: for each (index, value),
 * set(element, pointer to the packed value). */
template <class Set>
void apply_sparse(const tinygltf::Model &m, const tinygltf::Accessor &a, size_t esize,
                  const char *what, Set set) {
    const auto &sp = a.sparse;
    const unsigned char *ip = view_ptr(m, sp.indices.bufferView, (size_t)sp.indices.byteOffset);
    const unsigned char *vp = view_ptr(m, sp.values.bufferView, (size_t)sp.values.byteOffset);
    int ics = comp_size(sp.indices.componentType);
    uint64_t prev = 0;
    for (size_t k = 0; k < (size_t)sp.count; k++) {
        uint32_t e = read_uint(ip + k * ics, sp.indices.componentType);
        if (e >= a.count)
            fail(HS_ERR_INPUT, "%s: sparse index %zu is %u but the accessor has %zu elements", what, k, e,
                 a.count);
        if (k && e <= prev)
            fail(HS_ERR_INPUT, "%s: sparse indices are not strictly increasing (%u after %llu)", what, e,
                 (unsigned long long)prev);
        prev = e;
        set((size_t)e, vp + k * esize);
    }
}

/* Decodes a POSITION accessor to float x y z into out[3 * count]. */
void decode_positions(const tinygltf::Model &m, int ai, bool quantized, float *out, const char *what) {
    const tinygltf::Accessor &a = m.accessors[(size_t)ai];
    if (a.type != TINYGLTF_TYPE_VEC3)
        fail(HS_ERR_INPUT, "%s: POSITION accessor %d is not VEC3", what, ai);
    int ct = a.componentType;
    if (ct != TINYGLTF_COMPONENT_TYPE_FLOAT) {
        if (!quantized)
            fail(HS_ERR_INPUT,
                 "%s: POSITION accessor %d has componentType %s; glTF 2.0 requires FLOAT "
                 "(integer positions need KHR_mesh_quantization)",
                 what, ai, comp_name(ct));
        if (ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            fail(HS_ERR_INPUT, "%s: POSITION accessor %d has componentType UNSIGNED_INT, not allowed", what, ai);
    } else if (a.normalized) {
        fail(HS_ERR_INPUT, "%s: POSITION accessor %d is FLOAT but marked normalized", what, ai);
    }
    size_t n = a.count, cs = (size_t)comp_size(ct), es = 3 * cs;
    if (a.bufferView < 0) {
        memset(out, 0, n * 3 * sizeof(float));
    } else {
        const tinygltf::BufferView &bv = m.bufferViews[(size_t)a.bufferView];
        size_t stride = bv.byteStride ? bv.byteStride : es;
        const unsigned char *p = view_ptr(m, a.bufferView, a.byteOffset);
        if (ct == TINYGLTF_COMPONENT_TYPE_FLOAT && stride == 12) {
            memcpy(out, p, n * 12);
        } else {
            for (size_t i = 0; i < n; i++, p += stride)
                for (int c = 0; c < 3; c++) out[3 * i + c] = (float)read_comp(p + c * cs, ct, a.normalized);
        }
    }
    if (a.sparse.isSparse)
        apply_sparse(m, a, es, what, [&](size_t e, const unsigned char *v) {
            for (int c = 0; c < 3; c++) out[3 * e + c] = (float)read_comp(v + c * cs, ct, a.normalized);
        });
    for (size_t i = 0; i < 3 * n; i++)
        if (!std::isfinite(out[i]))
            fail(HS_ERR_INPUT, "%s: POSITION accessor %d: vertex %zu has a non-finite coordinate (%g)", what, ai,
                 i / 3, (double)out[i]);
}

/* Decodes an index accessor (or the implicit 0..n-1) to out[count], each
 * value checked against nverts and offset by base. */
void decode_indices(const tinygltf::Model &m, int ai, uint32_t nverts, uint32_t base, uint32_t *out,
                    const char *what) {
    const tinygltf::Accessor &a = m.accessors[(size_t)ai];
    if (a.type != TINYGLTF_TYPE_SCALAR)
        fail(HS_ERR_INPUT, "%s: indices accessor %d is not SCALAR", what, ai);
    int ct = a.componentType;
    if (ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
        fail(HS_ERR_INPUT,
             "%s: indices accessor %d has componentType %s; indices must be UNSIGNED_BYTE, "
             "UNSIGNED_SHORT or UNSIGNED_INT",
             what, ai, comp_name(ct));
    if (a.normalized) fail(HS_ERR_INPUT, "%s: indices accessor %d is marked normalized", what, ai);
    size_t n = a.count, cs = (size_t)comp_size(ct);
    if (a.bufferView < 0) {
        memset(out, 0, n * sizeof(uint32_t));
    } else {
        const tinygltf::BufferView &bv = m.bufferViews[(size_t)a.bufferView];
        size_t stride = bv.byteStride ? bv.byteStride : cs;
        const unsigned char *p = view_ptr(m, a.bufferView, a.byteOffset);
        if (cs == 4 && stride == 4)
            memcpy(out, p, n * 4);
        else
            for (size_t i = 0; i < n; i++, p += stride) out[i] = read_uint(p, ct);
    }
    if (a.sparse.isSparse)
        apply_sparse(m, a, cs, what, [&](size_t e, const unsigned char *v) { out[e] = read_uint(v, ct); });
    uint32_t restart = cs == 1 ? 0xFFu : (cs == 2 ? 0xFFFFu : 0xFFFFFFFFu);
    for (size_t i = 0; i < n; i++) {
        if (out[i] >= nverts)
            fail(HS_ERR_INPUT, "%s: index %zu is %u but POSITION has %u vertices", what, i, out[i], nverts);
        if (out[i] == restart)
            fail(HS_ERR_INPUT, "%s: index %zu is the primitive-restart value %u, not allowed in glTF", what, i,
                 out[i]);
        out[i] += base;
    }
}

/* ==== building the scene ============================================== */

struct SceneFree {
    void operator()(hs_scene *s) const { hs_scene_free(s); }
};

void convert_mesh(const tinygltf::Model &model, size_t mi, bool quantized, hs_scene *s,
                  hs_gltf_report &rep, Warnings &warn) {
    const tinygltf::Mesh &gm = model.meshes[mi];
    std::map<int, uint32_t> pos_at; /* POSITION accessor -> first vertex */
    std::vector<int> pos_order;
    uint64_t nverts = 0, nidx = 0;
    std::vector<size_t> prims;
    char what[96];
    for (size_t pi = 0; pi < gm.primitives.size(); pi++) {
        const tinygltf::Primitive &p = gm.primitives[pi];
        int mode = p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode;
        if (mode != TINYGLTF_MODE_TRIANGLES) {
            rep.skipped_primitives++;
            continue;
        }
        auto it = p.attributes.find("POSITION");
        if (it == p.attributes.end()) {
            rep.skipped_primitives++;
            warn.add("mesh " + std::to_string(mi) + " primitive " + std::to_string(pi) +
                     " has no POSITION: skipped");
            continue;
        }
        const tinygltf::Accessor &pa = model.accessors[(size_t)it->second];
        uint64_t ni = p.indices >= 0 ? model.accessors[(size_t)p.indices].count : pa.count;
        if (ni % 3)
            fail(HS_ERR_INPUT, "mesh %zu primitive %zu: TRIANGLES needs a multiple of 3 %s, got %llu", mi, pi,
                 p.indices >= 0 ? "indices" : "vertices", (unsigned long long)ni);
        if (!pos_at.count(it->second)) {
            pos_at[it->second] = (uint32_t)std::min<uint64_t>(nverts, UINT32_MAX);
            pos_order.push_back(it->second);
            nverts += pa.count;
        }
        nidx += ni;
        prims.push_back(pi);
    }
    if (nverts >= HS_NONE || nidx / 3 >= HS_NONE)
        fail(HS_ERR_LIMIT, "mesh %zu has %llu vertices and %llu triangles; the limit is %u each", mi,
             (unsigned long long)nverts, (unsigned long long)(nidx / 3), HS_NONE - 1);
    hs_ptr<float> pos((float *)hs_trymalloc((size_t)nverts * 3 * sizeof(float)));
    hs_ptr<uint32_t> idx((uint32_t *)hs_trymalloc((size_t)nidx * sizeof(uint32_t)));
    if (!pos || !idx) fail(HS_ERR_NOMEM, "out of memory for mesh %zu (%llu triangles)", mi, (unsigned long long)(nidx / 3));
    for (int ai : pos_order) {
        snprintf(what, sizeof what, "mesh %zu", mi);
        decode_positions(model, ai, quantized, pos.get() + 3 * (size_t)pos_at[ai], what);
    }
    size_t at = 0;
    for (size_t pi : prims) {
        const tinygltf::Primitive &p = gm.primitives[pi];
        int pai = p.attributes.at("POSITION");
        uint32_t nv = (uint32_t)model.accessors[(size_t)pai].count, base = pos_at[pai];
        snprintf(what, sizeof what, "mesh %zu primitive %zu", mi, pi);
        if (p.indices >= 0) {
            decode_indices(model, p.indices, nv, base, idx.get() + at, what);
            at += model.accessors[(size_t)p.indices].count;
        } else {
            for (uint32_t k = 0; k < nv; k++) idx.get()[at++] = base + k;
        }
    }
    uint32_t r = hs_scene_add_mesh(s, gm.name.empty() ? nullptr : gm.name.c_str(), (uint32_t)nverts,
                                   pos.release(), (uint32_t)(nidx / 3), idx.release());
    if (r == HS_NONE) fail(HS_ERR_NOMEM, "out of memory adding mesh %zu", mi);
}

void node_matrix(const tinygltf::Node &n, size_t i, double m[16], Warnings &warn) {
    if (!n.matrix.empty()) {
        for (int k = 0; k < 16; k++) {
            m[k] = n.matrix[(size_t)k];
            if (!std::isfinite(m[k])) fail(HS_ERR_INPUT, "node %zu: matrix element %d is not finite", i, k);
        }
        if (!is_affine(m))
            fail(HS_ERR_INPUT, "node %zu: matrix is not affine (last row %g %g %g %g)", i, m[3], m[7], m[11], m[15]);
        m[3] = m[7] = m[11] = 0;
        m[15] = 1;
        return;
    }
    double t[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
    for (size_t k = 0; k < n.translation.size() && k < 3; k++) t[k] = n.translation[k];
    for (size_t k = 0; k < n.rotation.size() && k < 4; k++) q[k] = n.rotation[k];
    for (size_t k = 0; k < n.scale.size() && k < 3; k++) s[k] = n.scale[k];
    for (int k = 0; k < 3; k++)
        if (!std::isfinite(t[k]) || !std::isfinite(s[k]))
            fail(HS_ERR_INPUT, "node %zu: translation or scale is not finite", i);
    double ql = 0;
    for (int k = 0; k < 4; k++) {
        if (!std::isfinite(q[k])) fail(HS_ERR_INPUT, "node %zu: rotation is not finite", i);
        ql += q[k] * q[k];
    }
    ql = std::sqrt(ql);
    if (ql == 0) fail(HS_ERR_INPUT, "node %zu: rotation is the zero quaternion", i);
    if (std::fabs(ql - 1) > 0.00769) /* the validator's tolerance */
        warn.add("node " + std::to_string(i) + ": rotation quaternion is not unit length; normalized");
    hs_mat_from_trs(t, q, s, m);
}

/* Cycles among all nodes (reachable or not), reported with their path. */
void check_node_cycles(const tinygltf::Model &model) {
    size_t n = model.nodes.size();
    std::vector<uint8_t> col(n, 0);
    std::vector<std::pair<size_t, size_t>> stk; /* node, next child */
    for (size_t r = 0; r < n; r++) {
        if (col[r]) continue;
        stk.push_back({r, 0});
        col[r] = 1;
        while (!stk.empty()) {
            auto &top = stk.back();
            const auto &ch = model.nodes[top.first].children;
            if (top.second < ch.size()) {
                size_t c = (size_t)ch[top.second++];
                if (col[c] == 1) {
                    std::string path;
                    size_t k = 0;
                    while (stk[k].first != c) k++;
                    for (size_t j = k; j < stk.size() && j < k + 8; j++)
                        path += "node " + std::to_string(stk[j].first) + " -> ";
                    if (stk.size() - k > 8) path += "... -> ";
                    path += "node " + std::to_string(c);
                    fail(HS_ERR_INPUT, "node graph has a cycle: %s", path.c_str());
                }
                if (col[c] == 0) {
                    col[c] = 1;
                    stk.push_back({c, 0});
                }
            } else {
                col[top.first] = 2;
                stk.pop_back();
            }
        }
    }
}

std::string unique_view_name(const hs_scene *s, std::string name) {
    if (!hs_scene_find_view(s, name.c_str())) return name;
    for (int k = 2;; k++) {
        std::string c = name + "#" + std::to_string(k);
        if (!hs_scene_find_view(s, c.c_str())) return c;
    }
}

/* Views from the perspective cameras reachable from the roots; each node is
 * expanded once (its first depth-first path), so a DAG costs O(nodes). */
void convert_cameras(const tinygltf::Model &model, const std::vector<uint32_t> &roots, hs_scene *s,
                     hs_gltf_report &rep) {
    if (model.cameras.empty()) return;
    struct Fr {
        uint32_t node;
        double w[16];
    };
    std::vector<uint8_t> seen(s->nnodes, 0);
    std::vector<Fr> stk;
    for (size_t r = roots.size(); r-- > 0;) {
        Fr f;
        f.node = roots[r];
        hs_mat_identity(f.w);
        stk.push_back(f);
    }
    while (!stk.empty()) {
        Fr f = stk.back();
        stk.pop_back();
        if (seen[f.node]) continue;
        seen[f.node] = 1;
        const hs_node &sn = s->nodes[f.node];
        double w[16];
        hs_mat_mul(f.w, sn.m, w);
        int ci = model.nodes[f.node].camera;
        if (ci >= 0) {
            const tinygltf::Camera &c = model.cameras[(size_t)ci];
            if (c.type != "perspective") {
                rep.skipped_cameras++;
            } else {
                double yfov = c.perspective.yfov, ar = c.perspective.aspectRatio;
                if (!(yfov > 0 && yfov < kPi) || !std::isfinite(yfov))
                    fail(HS_ERR_INPUT, "camera %d: yfov %g is not in (0, pi) radians", ci, yfov);
                if (!(ar >= 0) || !std::isfinite(ar))
                    fail(HS_ERR_INPUT, "camera %d: aspectRatio %g is not positive", ci, ar);
                hs_view v;
                memset(&v, 0, sizeof v);
                double fwd[3] = {-w[8], -w[9], -w[10]}, up[3] = {w[4], w[5], w[6]};
                double fl = norm3(fwd);
                if (!(fl > 0) || !std::isfinite(fl))
                    fail(HS_ERR_INPUT, "camera node %u has a degenerate world transform", f.node);
                for (int k = 0; k < 3; k++) fwd[k] /= fl;
                double d = dot3(up, fwd);
                for (int k = 0; k < 3; k++) up[k] -= d * fwd[k];
                double ul = norm3(up);
                if (!(ul > 1e-12 * norm3(&w[4])) || !std::isfinite(ul))
                    fail(HS_ERR_INPUT, "camera node %u: its up axis is parallel to its view direction", f.node);
                for (int k = 0; k < 3; k++) {
                    v.eye[k] = w[12 + k];
                    v.target[k] = w[12 + k] + fwd[k];
                    v.up[k] = up[k] / ul;
                }
                v.fov_y = yfov * 180.0 / kPi;
                v.aspect = ar;
                std::string name = !c.name.empty() ? c.name
                                   : !model.nodes[f.node].name.empty()
                                       ? model.nodes[f.node].name
                                       : "camera" + std::to_string(f.node);
                name = unique_view_name(s, name);
                v.name = const_cast<char *>(name.c_str());
                if (hs_scene_add_view(s, &v) != HS_OK) fail(HS_ERR_NOMEM, "out of memory adding a view");
            }
        }
        for (uint32_t k = sn.nchildren; k-- > 0;) {
            Fr c;
            c.node = sn.children[k];
            memcpy(c.w, w, sizeof w);
            stk.push_back(c);
        }
    }
}

hs_scene *load_impl(const char *path, hs_gltf_report &rep) {
    Warnings warn;
    std::vector<unsigned char> data = read_file(path);
    Container c = parse_container(data);
    std::string basedir = dir_of(path);
    bool quantized;
    std::vector<uint64_t> buf_len;
    Parsed pj;
    {
        parse_json(c.json, c.json_len, !c.glb, pj);
        const json &root = pj.root;
        check_version(root);
        SchemaWalk{root}.object(root, S_root, "");
        check_extensions(root, warn);
        buf_len = check_layout(pj, c, basedir);
        quantized = str_in(root, "extensionsUsed", "KHR_mesh_quantization") ||
                    str_in(root, "extensionsRequired", "KHR_mesh_quantization");
        if (root.contains("nodes") && root["nodes"].size() >= HS_NONE)
            fail(HS_ERR_LIMIT, "too many nodes");
    }
    pj.root = json(); /* the DOM is not needed any more */
    std::string text;
    if (!pj.blobs.empty()) text = rewrite_json(c.json, c.json_len, pj);

    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(skip_image, nullptr);
    tinygltf::FsCallbacks fs = {mem_exists, mem_expand, mem_read, mem_write, &pj};
    loader.SetFsCallbacks(fs);
    tinygltf::Model model;
    std::string terr, twarn;
    bool ok = c.glb ? loader.LoadBinaryFromMemory(&model, &terr, &twarn, data.data(),
                                                  (unsigned int)data.size(), basedir)
                    : text.empty() ? loader.LoadASCIIFromString(&model, &terr, &twarn, c.json,
                                                                (unsigned int)c.json_len, basedir)
                                   : loader.LoadASCIIFromString(&model, &terr, &twarn, text.data(),
                                                                (unsigned int)text.size(), basedir);
    {
        size_t a = 0;
        while (a < twarn.size()) {
            size_t b = twarn.find('\n', a);
            if (b == std::string::npos) b = twarn.size();
            if (b > a) warn.add(clean_msg(twarn.substr(a, b - a)));
            a = b + 1;
        }
    }
    if (!ok) fail(HS_ERR_INPUT, "%s", terr.empty() ? "tinygltf failed to load the file" : clean_msg(terr).c_str());
    std::vector<unsigned char>().swap(data); /* buffers are copies */
    if (model.buffers.size() != buf_len.size())
        fail(HS_ERR_INTERNAL, "tinygltf loaded %zu buffers, the file declares %zu", model.buffers.size(),
             buf_len.size());
    for (size_t i = 0; i < model.buffers.size(); i++)
        if (model.buffers[i].data.size() < buf_len[i])
            fail(HS_ERR_INPUT, "buffer %zu: %zu bytes loaded but byteLength is %llu", i,
                 model.buffers[i].data.size(), (unsigned long long)buf_len[i]);

    check_node_cycles(model);

    std::unique_ptr<hs_scene, SceneFree> s(hs_scene_new());
    if (!s) fail(HS_ERR_NOMEM, "out of memory");
    for (size_t mi = 0; mi < model.meshes.size(); mi++) convert_mesh(model, mi, quantized, s.get(), rep, warn);
    for (size_t i = 0; i < model.nodes.size(); i++) {
        const tinygltf::Node &n = model.nodes[i];
        double m[16];
        node_matrix(n, i, m, warn);
        if (hs_scene_add_node(s.get(), n.name.empty() ? nullptr : n.name.c_str(), m,
                              n.mesh >= 0 ? (uint32_t)n.mesh : HS_NONE) == HS_NONE)
            fail(HS_ERR_NOMEM, "out of memory adding node %zu", i);
    }
    for (size_t i = 0; i < model.nodes.size(); i++)
        for (int ch : model.nodes[i].children)
            if (hs_scene_add_child(s.get(), (uint32_t)i, (uint32_t)ch) != HS_OK)
                fail(HS_ERR_NOMEM, "out of memory");
    /* Roots: the default scene, else scene 0, else the parentless nodes.
     * A root that holds only a camera is a view, not geometry: it is not
     * made a scene root (so a saved scene's camera nodes do not add roots
     * to the hierarchy on reload). */
    std::vector<uint32_t> groots;
    if (!model.scenes.empty()) {
        size_t si = model.defaultScene >= 0 ? (size_t)model.defaultScene : 0;
        if (model.defaultScene < 0 && model.scenes.size() > 1)
            warn.add("no default scene among " + std::to_string(model.scenes.size()) + " scenes: loading scene 0");
        if (model.scenes[si].nodes.empty()) fail(HS_ERR_INPUT, "scene %zu has no nodes: nothing to load", si);
        for (int r : model.scenes[si].nodes) groots.push_back((uint32_t)r);
    } else {
        if (model.nodes.empty()) fail(HS_ERR_INPUT, "the file has no scenes and no nodes: nothing to load");
        std::vector<uint8_t> child(model.nodes.size(), 0);
        for (const auto &n : model.nodes)
            for (int ch : n.children) child[(size_t)ch] = 1;
        for (size_t i = 0; i < model.nodes.size(); i++)
            if (!child[i]) groots.push_back((uint32_t)i);
        warn.add("the file has no scene: using its " + std::to_string(groots.size()) + " parentless nodes as roots");
    }
    for (uint32_t r : groots) {
        const tinygltf::Node &n = model.nodes[r];
        if (n.camera >= 0 && n.mesh < 0 && n.children.empty()) continue;
        if (hs_scene_add_root(s.get(), r) != HS_OK) fail(HS_ERR_NOMEM, "out of memory");
    }
    if (s->nroots == 0) fail(HS_ERR_INPUT, "the scene has only camera nodes: nothing to load");
    convert_cameras(model, groots, s.get(), rep);

    hs_err e;
    hs_status st = hs_scene_validate(s.get(), &e);
    if (st != HS_OK) fail(st, "%s", e.msg);
    rep.warnings = warn.n;
    snprintf(rep.first_warning, sizeof rep.first_warning, "%s", warn.first.c_str());
    return s.release();
}

/* ==== export ========================================================== */

bool ends_with_glb(const char *p) {
    size_t n = strlen(p);
    return n >= 4 && p[n - 4] == '.' && (p[n - 3] | 32) == 'g' && (p[n - 2] | 32) == 'l' &&
           (p[n - 1] | 32) == 'b';
}

/* Names go into JSON: replace bytes that are not valid UTF-8. */
std::string utf8_clean(const char *s) {
    std::string o;
    const unsigned char *p = (const unsigned char *)s;
    while (*p) {
        int n = *p < 0x80 ? 1 : (*p >> 5) == 6 ? 2 : (*p >> 4) == 14 ? 3 : (*p >> 3) == 30 ? 4 : 0;
        bool ok = n > 0;
        for (int k = 1; ok && k < n; k++) ok = (p[k] >> 6) == 2;
        if (ok) {
            o.append((const char *)p, (size_t)n);
            p += n;
        } else {
            o += '?';
            p++;
        }
    }
    return o;
}

/* Closes and removes the temporary file unless committed. */
/* An hs_outfile (scenes/outfile.h) aborted unless committed, so a thrown
 * error removes the temporary file. */
struct OutFile {
    hs_outfile o;
    bool open = false;
    ~OutFile() {
        if (open) hs_outfile_abort(&o);
    }
};

/* Streams bytes, optionally base64-encoded, to a FILE. */
struct Out {
    FILE *f;
    const std::string &name;
    Out(FILE *file, const std::string &n) : f(file), name(n) {}
    bool b64 = false;
    unsigned char carry[3] = {0, 0, 0};
    size_t ncarry = 0;
    uint64_t written = 0;

    void raw(const void *d, size_t n) {
        if (n && fwrite(d, 1, n, f) != n)
            fail(HS_ERR_IO, "write error on '%s': %s", name.c_str(), strerror(errno));
        written += n;
    }
    void put(const void *d, size_t n) {
        if (!b64) {
            raw(d, n);
            return;
        }
        static const char T[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        const unsigned char *p = (const unsigned char *)d;
        char buf[4 * 4096];
        size_t o = 0;
        while (n) {
            while (ncarry < 3 && n) {
                carry[ncarry++] = *p++;
                n--;
            }
            if (ncarry < 3) break;
            /* whole groups straight from the input */
            uint32_t w = (uint32_t)carry[0] << 16 | (uint32_t)carry[1] << 8 | carry[2];
            ncarry = 0;
            buf[o++] = T[w >> 18];
            buf[o++] = T[w >> 12 & 63];
            buf[o++] = T[w >> 6 & 63];
            buf[o++] = T[w & 63];
            for (; n >= 3 && o + 4 <= sizeof buf; n -= 3, p += 3) {
                w = (uint32_t)p[0] << 16 | (uint32_t)p[1] << 8 | p[2];
                buf[o++] = T[w >> 18];
                buf[o++] = T[w >> 12 & 63];
                buf[o++] = T[w >> 6 & 63];
                buf[o++] = T[w & 63];
            }
            if (o + 4 > sizeof buf) {
                raw(buf, o);
                o = 0;
            }
        }
        raw(buf, o);
    }
    void b64_end() {
        static const char T[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        if (ncarry) {
            uint32_t w = (uint32_t)carry[0] << 16 | (ncarry > 1 ? (uint32_t)carry[1] << 8 : 0);
            char q[4] = {T[w >> 18], T[w >> 12 & 63], ncarry > 1 ? T[w >> 6 & 63] : '=', '='};
            raw(q, 4);
            ncarry = 0;
        }
        b64 = false;
    }
};

void put32(Out &o, uint32_t v) {
    unsigned char b[4] = {(unsigned char)v, (unsigned char)(v >> 8), (unsigned char)(v >> 16),
                          (unsigned char)(v >> 24)};
    o.raw(b, 4);
}

/* The geometry bytes in bufferView order: per mesh with triangles, its
 * positions then its indices (both multiples of 4 bytes). */
void put_geometry(Out &o, const hs_scene *s) {
    for (uint32_t i = 0; i < s->nmeshes; i++) {
        const hs_mesh &m = s->meshes[i];
        if (!m.ntris) continue;
        o.put(m.pos, 12 * (size_t)m.nverts);
        o.put(m.idx, 12 * (size_t)m.ntris);
    }
}

/* Serializes the model with tinygltf, swaps its placeholder buffer for the
 * real one and writes .gltf (data URI) or .glb (BIN chunk) to a temporary
 * file that is renamed into place. */
void write_file(const tinygltf::Model &model, const hs_scene *s, uint64_t bytes, bool glb, const char *path) {
    std::ostringstream js;
    tinygltf::TinyGLTF w;
    w.WriteGltfSceneToStream(&model, js, false, false);
    std::string text = js.str();
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    const std::string ph = "{\"byteLength\":1,\"uri\":\"data:application/octet-stream;base64,AA==\"}";
    size_t at = std::string::npos;
    if (!model.buffers.empty()) {
        at = text.find(ph);
        if (at == std::string::npos || text.find(ph, at + 1) != std::string::npos)
            fail(HS_ERR_INTERNAL, "tinygltf output has no unique buffer placeholder");
    }
    OutFile of;
    {
        hs_err e;
        hs_status st = hs_outfile_open(&of.o, path, &e);
        if (st != HS_OK) fail(st, "%s", e.msg);
    }
    of.open = true;
    FILE *f = of.o.fp;
    const std::string name(path);
    Out o(f, name);
    if (!glb) {
        if (at == std::string::npos) {
            o.raw(text.data(), text.size());
        } else {
            std::string head = text.substr(0, at) + "{\"byteLength\":" + std::to_string(bytes) +
                               ",\"uri\":\"data:application/octet-stream;base64,";
            o.raw(head.data(), head.size());
            o.b64 = true;
            put_geometry(o, s);
            o.b64_end();
            o.raw("\"}", 2);
            o.raw(text.data() + at + ph.size(), text.size() - at - ph.size());
        }
        o.raw("\n", 1);
    } else {
        if (at != std::string::npos)
            text = text.substr(0, at) + "{\"byteLength\":" + std::to_string(bytes) + "}" + text.substr(at + ph.size());
        while (text.size() % 4) text += ' ';
        uint64_t total = 12 + 8 + text.size() + (at != std::string::npos ? 8 + bytes : 0);
        if (total > 0xFFFFFFFFull) fail(HS_ERR_LIMIT, "the .glb would be %llu bytes; the format's limit is 4 GiB",
                                        (unsigned long long)total);
        o.raw("glTF", 4);
        put32(o, 2);
        put32(o, (uint32_t)total);
        put32(o, (uint32_t)text.size());
        put32(o, kChunkJson);
        o.raw(text.data(), text.size());
        if (at != std::string::npos) {
            put32(o, (uint32_t)bytes);
            put32(o, kChunkBin);
            put_geometry(o, s);
        }
        if (o.written != total) fail(HS_ERR_INTERNAL, "wrote %llu bytes, expected %llu",
                                     (unsigned long long)o.written, (unsigned long long)total);
    }
    of.open = false;
    hs_err e;
    hs_status st = hs_outfile_commit(&of.o, &e); /* flush, fsync, rename */
    if (st != HS_OK) fail(st, "%s", e.msg);
}

void save_impl(const hs_scene *s, const char *path) {
    if (!s || !path || !*path) fail(HS_ERR_INPUT, "no scene or no path");
    {
        hs_err e;
        hs_status st = hs_scene_validate(s, &e);
        if (st != HS_OK) fail(st, "cannot save an invalid scene: %s", e.msg);
    }
    const uint64_t kMaxNodes = HS_GLTF_MAX_SAVE_NODES;
    hs_scene_stats stats;
    hs_scene_stats_get(s, &stats);
    if (stats.node_visits + s->nviews > kMaxNodes)
        fail(HS_ERR_LIMIT,
             "the scene expands to %llu glTF nodes (a shared subtree is written once per parent); "
             "the limit is %llu",
             (unsigned long long)stats.node_visits, (unsigned long long)kMaxNodes);
    bool glb = ends_with_glb(path);

    tinygltf::Model model;
    model.asset.version = "2.0";
    model.asset.generator = std::string("hiersah ") + HS_VERSION;

    /* Geometry: positions then indices per mesh, all 4-byte aligned. */
    uint64_t bytes = 0;
    for (uint32_t i = 0; i < s->nmeshes; i++)
        if (s->meshes[i].ntris) bytes += 12ull * s->meshes[i].nverts + 12ull * s->meshes[i].ntris;
    if (bytes > 0xFFFFFFFFull - (1u << 20) * 64)
        fail(HS_ERR_LIMIT, "the scene's geometry is %llu bytes; glTF buffers are limited to 4 GiB here",
             (unsigned long long)bytes);
    /* The buffer is a 1-byte placeholder in the model: the geometry is
     * streamed from the scene into the file (write_file), never copied. */
    model.buffers.resize(1);
    model.buffers[0].data.assign(1, 0);
    std::vector<int> mesh_map(s->nmeshes, -1);
    std::vector<hs_aabb> mesh_box(s->nmeshes, hs_aabb_empty());
    size_t at = 0;
    for (uint32_t i = 0; i < s->nmeshes; i++) {
        const hs_mesh &m = s->meshes[i];
        if (!m.ntris) continue;
        hs_aabb box = hs_aabb_empty();
        for (uint32_t v = 0; v < m.nverts; v++) {
            hs_vec3 p = {m.pos[3 * v], m.pos[3 * v + 1], m.pos[3 * v + 2]};
            box = hs_aabb_add(box, p);
        }
        mesh_box[i] = box;
        int bvp = (int)model.bufferViews.size();
        tinygltf::BufferView vp, vi;
        vp.buffer = 0;
        vp.byteOffset = at;
        vp.byteLength = 12ull * m.nverts;
        vp.target = TINYGLTF_TARGET_ARRAY_BUFFER;
        at += vp.byteLength;
        vi.buffer = 0;
        vi.byteOffset = at;
        vi.byteLength = 12ull * m.ntris;
        vi.target = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
        at += vi.byteLength;
        model.bufferViews.push_back(vp);
        model.bufferViews.push_back(vi);
        tinygltf::Accessor ap, ai;
        ap.bufferView = bvp;
        ap.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
        ap.count = m.nverts;
        ap.type = TINYGLTF_TYPE_VEC3;
        ap.minValues = {box.lo.x, box.lo.y, box.lo.z};
        ap.maxValues = {box.hi.x, box.hi.y, box.hi.z};
        ai.bufferView = bvp + 1;
        ai.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
        ai.count = 3ull * m.ntris;
        ai.type = TINYGLTF_TYPE_SCALAR;
        int api = (int)model.accessors.size();
        model.accessors.push_back(ap);
        model.accessors.push_back(ai);
        tinygltf::Mesh gm;
        if (m.name) gm.name = utf8_clean(m.name);
        tinygltf::Primitive pr;
        pr.attributes["POSITION"] = api;
        pr.indices = api + 1;
        pr.mode = TINYGLTF_MODE_TRIANGLES;
        gm.primitives.push_back(pr);
        mesh_map[i] = (int)model.meshes.size();
        model.meshes.push_back(std::move(gm));
    }

    /* Nodes: the DAG expanded once per path, preorder. */
    model.scenes.resize(1);
    model.defaultScene = 0;
    tinygltf::Scene &scene = model.scenes[0];
    scene.name = s->family ? utf8_clean(s->family) : "hiersah";
    hs_aabb world = hs_aabb_empty();
    struct Fr {
        uint32_t node;
        int parent;
        double w[16];
    };
    std::vector<Fr> stk;
    model.nodes.reserve((size_t)stats.node_visits + s->nviews);
    for (uint32_t r = s->nroots; r-- > 0;) {
        Fr f;
        f.node = s->roots[r];
        f.parent = -1;
        hs_mat_identity(f.w);
        stk.push_back(f);
    }
    std::vector<Encoded> enc(s->nnodes);
    std::vector<uint8_t> enc_done(s->nnodes, 0);
    while (!stk.empty()) {
        Fr f = stk.back();
        stk.pop_back();
        const hs_node &n = s->nodes[f.node];
        if (!enc_done[f.node]) {
            enc[f.node] = encode_transform(n.m, f.node);
            enc_done[f.node] = 1;
        }
        const Encoded &e = enc[f.node];
        int top = (int)model.nodes.size();
        model.nodes.emplace_back();
        {
            tinygltf::Node &gn = model.nodes.back();
            if (n.name) gn.name = utf8_clean(n.name);
            if (e.kind == Encoded::MATRIX) {
                gn.matrix.assign(n.m, n.m + 16);
                gn.matrix[3] = gn.matrix[7] = gn.matrix[11] = 0;
                gn.matrix[15] = 1;
            }
            if (e.kind == Encoded::TRS || e.kind == Encoded::SPLIT) set_trs(gn, e.t, e.q, e.s);
        }
        int attach = top;
        if (e.kind == Encoded::SPLIT) {
            attach = (int)model.nodes.size();
            model.nodes.emplace_back();
            static const double z[3] = {0, 0, 0}, one[3] = {1, 1, 1};
            set_trs(model.nodes.back(), z, e.q2, one);
            model.nodes[(size_t)top].children.push_back(attach);
        }
        if (f.parent >= 0)
            model.nodes[(size_t)f.parent].children.push_back(top);
        else
            scene.nodes.push_back(top);
        double w[16];
        hs_mat_mul(f.w, n.m, w);
        if (n.mesh != HS_NONE && mesh_map[n.mesh] >= 0) {
            model.nodes[(size_t)attach].mesh = mesh_map[n.mesh];
            const hs_aabb &b = mesh_box[n.mesh];
            for (int k = 0; k < 8; k++) {
                double p[3] = {k & 1 ? b.hi.x : b.lo.x, k & 2 ? b.hi.y : b.lo.y, k & 4 ? b.hi.z : b.lo.z}, q[3];
                hs_mat_apply(w, p, q);
                hs_vec3 v = {(float)q[0], (float)q[1], (float)q[2]};
                world = hs_aabb_add(world, v);
            }
        }
        {
            tinygltf::Node &gn = model.nodes[(size_t)top];
            /* tinygltf writes a node without properties as null: give it one. */
            if (gn.name.empty() && e.kind == Encoded::IDENTITY && n.nchildren == 0 &&
                (n.mesh == HS_NONE || mesh_map[n.mesh] < 0)) {
                double id[16];
                hs_mat_identity(id);
                gn.matrix.assign(id, id + 16);
            }
        }
        for (uint32_t k = n.nchildren; k-- > 0;) {
            Fr c;
            c.node = n.children[k];
            c.parent = attach;
            memcpy(c.w, w, sizeof w);
            stk.push_back(c);
        }
    }

    /* Views: a perspective camera on a root node looking down its -Z. */
    for (uint32_t v = 0; v < s->nviews; v++) {
        hs_vec3 e = {(float)s->views[v].eye[0], (float)s->views[v].eye[1], (float)s->views[v].eye[2]};
        world = hs_aabb_add(world, e);
    }
    double diag = 1;
    if (!hs_aabb_is_empty(world)) {
        double dx = (double)world.hi.x - world.lo.x, dy = (double)world.hi.y - world.lo.y,
               dz = (double)world.hi.z - world.lo.z;
        double d = std::sqrt(dx * dx + dy * dy + dz * dz);
        if (d > 0 && std::isfinite(d)) diag = d;
    }
    for (uint32_t vi = 0; vi < s->nviews; vi++) {
        const hs_view &v = s->views[vi];
        double fwd[3], up[3], right[3], up2[3];
        for (int k = 0; k < 3; k++) {
            fwd[k] = v.target[k] - v.eye[k];
            up[k] = v.up[k];
        }
        double fl = norm3(fwd);
        if (!(fl > 0))
            fail(HS_ERR_INPUT, "view %u (%s): target equals eye, no view direction", vi, v.name ? v.name : "");
        for (int k = 0; k < 3; k++) fwd[k] /= fl;
        cross3(fwd, up, right);
        double rl = norm3(right);
        if (!(rl > 1e-9 * norm3(up))) { /* up parallel to the view: any perpendicular */
            double ax[3] = {0, 0, 0};
            ax[std::fabs(fwd[1]) < 0.9 ? 1 : 2] = 1;
            cross3(fwd, ax, right);
            rl = norm3(right);
        }
        for (int k = 0; k < 3; k++) right[k] /= rl;
        cross3(right, fwd, up2);
        double m[16] = {right[0], right[1], right[2], 0, up2[0], up2[1], up2[2], 0,
                        -fwd[0],  -fwd[1],  -fwd[2],  0, v.eye[0], v.eye[1], v.eye[2], 1};
        tinygltf::Camera cam;
        cam.type = "perspective";
        if (v.name) cam.name = utf8_clean(v.name);
        cam.perspective.yfov = v.fov_y * kPi / 180.0;
        cam.perspective.aspectRatio = v.aspect > 0 ? v.aspect : 0;
        cam.perspective.znear = 1e-4 * diag;
        cam.perspective.zfar = 1e3 * diag;
        int ci = (int)model.cameras.size();
        model.cameras.push_back(cam);
        tinygltf::Node gn;
        if (v.name) gn.name = utf8_clean(v.name);
        gn.camera = ci;
        Encoded e = encode_transform(m, HS_NONE);
        if (e.kind == Encoded::MATRIX)
            gn.matrix.assign(m, m + 16);
        else
            set_trs(gn, e.t, e.q, e.s); /* orthonormal: never SPLIT */
        scene.nodes.push_back((int)model.nodes.size());
        model.nodes.push_back(std::move(gn));
    }
    if (model.nodes.size() > kMaxNodes) /* sheared nodes are written twice */
        fail(HS_ERR_LIMIT, "the scene needs %zu glTF nodes; the limit is %llu", model.nodes.size(),
             (unsigned long long)kMaxNodes);
    if (model.meshes.empty()) model.buffers.clear();
    write_file(model, s, bytes, glb, path);
}

template <class F> hs_status guarded(hs_err *err, F f) {
    try {
        f();
        return HS_OK;
    } catch (const Fail &e) {
        return hs_fail(err, e.st, "%s", e.msg.c_str());
    } catch (const std::bad_alloc &) {
        return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    } catch (const std::exception &e) {
        return hs_fail(err, HS_ERR_INTERNAL, "unexpected error: %s", e.what());
    } catch (...) {
        return hs_fail(err, HS_ERR_INTERNAL, "unexpected C++ exception");
    }
}

} // namespace

extern "C" hs_status hs_gltf_load(const char *path, hs_scene **out, hs_gltf_report *rep, hs_err *err) {
    hs_gltf_report local;
    memset(&local, 0, sizeof local);
    if (out) *out = nullptr;
    hs_status st = guarded(err, [&] {
        if (!path || !out) fail(HS_ERR_INPUT, "no path or no output");
        *out = load_impl(path, local);
    });
    if (rep) *rep = local;
    return st;
}

extern "C" hs_status hs_gltf_save(const hs_scene *s, const char *path, hs_err *err) {
    return guarded(err, [&] { save_impl(s, path); });
}
