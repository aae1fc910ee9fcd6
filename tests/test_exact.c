/* tests/test_exact.c: the exact (CGAL) oracles of proofs_check/exact.h and
 * the k-d checks of proofs_check/kd_exact.h.
 *
 * Predicates on hand-made cases that sit exactly on box faces, edges and
 * corners (touching counts for the closed box, never for the interior),
 * triangles lying in faces, degenerate triangles and flat boxes; lattice
 * cases whose contact point is exact but which double arithmetic cannot
 * represent; random cases against CGAL's own Triangle_3/Iso_cuboid_3 code;
 * exact clipped bounds against the builders' conservative ones. Ray oracle
 * on hand-made ties, edge-on and degenerate triangles, and against the
 * float brute force. Trees: sort-clip and hier-scan on a 10^4-triangle
 * courtyard and on `hard` pass both checks; broken trees (a reference
 * removed, an extra one, hand-built in-plane cases) fail them; a wrong hit
 * is caught by the ray judge. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <sys/wait.h>

#include "builders/clip.h"
#include "builders/accel.h"
#include "builders/kd_trace.h"
#include "builders/kd_validate.h"
#include "check.h"
#include "kd_as_accel.h"
#include "proofs_check/kd_exact.h"
#include "scenes/gen.h"

static hs_tri tri3(double ax, double ay, double az, double bx, double by, double bz, double cx,
                   double cy, double cz) {
    hs_tri t = {{{(float)ax, (float)ay, (float)az},
                 {(float)bx, (float)by, (float)bz},
                 {(float)cx, (float)cy, (float)cz}}};
    return t;
}

static hs_aabb box6(double x0, double y0, double z0, double x1, double y1, double z1) {
    hs_aabb b = {{(float)x0, (float)y0, (float)z0}, {(float)x1, (float)y1, (float)z1}};
    return b;
}

/* Expects closed / open results and, where CGAL's code applies, the same
 * answers from it. */
#define EXPECT_TB(t, b, want_closed, want_open)                                                   \
    do {                                                                                          \
        hs_tri t_ = (t);                                                                          \
        hs_aabb b_ = (b);                                                                         \
        int c_ = hs_exact_tri_box(&t_, b_, 0), o_ = hs_exact_tri_box(&t_, b_, 1);                 \
        CHECK_MSG(c_ == (want_closed) && o_ == (want_open), "%s: closed %d open %d", #t, c_, o_); \
        int rc_ = hs_exact_tri_box_cgal(&t_, b_, 0), ro_ = hs_exact_tri_box_cgal(&t_, b_, 1);     \
        CHECK_MSG(rc_ < 0 || rc_ == c_, "%s: CGAL closed %d", #t, rc_);                           \
        CHECK_MSG(ro_ < 0 || ro_ == o_, "%s: CGAL open %d", #t, ro_);                             \
    } while (0)

/* ==== predicates ======================================================= */

static void tri_box_touching(void) {
    hs_aabb B = box6(0, 0, 0, 1, 1, 1);
    EXPECT_TB(tri3(0.2, 0.2, 0.2, 0.8, 0.3, 0.4, 0.5, 0.9, 0.6), B, 1, 1);
    /* A vertex on the corner, the rest outside. */
    EXPECT_TB(tri3(1, 1, 1, 2, 1.5, 1.25, 1.5, 2, 3), B, 1, 0);
    /* An edge along the box edge y = z = 1. */
    EXPECT_TB(tri3(0.25, 1, 1, 0.75, 1, 1, 0.5, 2, 2), B, 1, 0);
    /* An edge crossing the box edge y = z = 1 at one interior point. */
    EXPECT_TB(tri3(0.5, 0.5, 1.5, 0.5, 1.5, 0.5, 3, 3, 3), B, 1, 0);
    /* Lying in the face z = 1, inside it and beyond it. */
    EXPECT_TB(tri3(0.2, 0.2, 1, 0.8, 0.2, 1, 0.5, 0.8, 1), B, 1, 0);
    EXPECT_TB(tri3(-1, -1, 1, 3, -1, 1, 0.5, 4, 1), B, 1, 0);
    /* Lying in the plane z = 1 outside the face, touching its corner. */
    EXPECT_TB(tri3(1, 1, 1, 2, 1, 1, 1, 2, 1), B, 1, 0);
    EXPECT_TB(tri3(1.0000001, 1, 1, 2, 1, 1, 1.0000001, 2, 1), B, 0, 0);
    /* Slicing through with no vertex inside (the exact path decides). */
    EXPECT_TB(tri3(-5, -5, 0.5, 5, -5, 0.5, 0, 8, 0.5), B, 1, 1);
    /* Plane x + y + z = 3 touches the corner (1,1,1) only, which lies
     * inside the triangle; a float ulp either way decides. */
    EXPECT_TB(tri3(3, 0, 0, 0, 3, 0, 0, 0, 3), B, 1, 0);
    float up = nextafterf(3.0f, 4.0f), dn = nextafterf(3.0f, 2.0f);
    EXPECT_TB(tri3(up, 0, 0, 0, up, 0, 0, 0, up), B, 0, 0);
    EXPECT_TB(tri3(dn, 0, 0, 0, dn, 0, 0, 0, dn), B, 1, 1);
    /* Separated only by an edge-cross-edge axis, (1,1,0): no face axis and
     * not the normal separate them; then touching the box edge x = y = 1. */
    EXPECT_TB(tri3(2, 0.5, 0.5, 0.5, 2, 0.5, 3, 3, 0.5), B, 0, 0);
    EXPECT_TB(tri3(1.5, 0.5, 0.5, 0.5, 1.5, 0.5, 3, 3, 0.5), B, 1, 0);
    /* Empty box, non-finite input. */
    hs_tri t = tri3(0.2, 0.2, 0.2, 0.8, 0.3, 0.4, 0.5, 0.9, 0.6);
    CHECK(hs_exact_tri_box(&t, hs_aabb_empty(), 0) == 0);
    CHECK(hs_exact_tri_box(&t, box6(1, 0, 0, 0, 1, 1), 0) == 0);
    hs_tri bad = t;
    bad.v[1].y = NAN;
    CHECK(hs_exact_tri_box(&bad, B, 0) == -1);
    bad.v[1].y = INFINITY;
    CHECK(hs_exact_tri_box(&bad, B, 1) == -1);
    hs_aabb bb = B;
    bb.hi.z = NAN;
    CHECK(hs_exact_tri_box(&t, bb, 0) == -1);
    int m = 7;
    hs_err err;
    CHECK(hs_exact_tri_cell(&bad, B, 0, &m, &err) == HS_ERR_INPUT && m == 0);
    CHECK(strstr(err.msg, "non-finite") != NULL);
}

static void degenerate_and_flat(void) {
    hs_aabb B = box6(0, 0, 0, 1, 1, 1);
    /* Points. */
    EXPECT_TB(tri3(0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5), B, 1, 1);
    EXPECT_TB(tri3(1, 1, 1, 1, 1, 1, 1, 1, 1), B, 1, 0);
    EXPECT_TB(tri3(0.5, 0.5, 1, 0.5, 0.5, 1, 0.5, 0.5, 1), B, 1, 0);
    EXPECT_TB(tri3(0.5, 0.5, 1.5, 0.5, 0.5, 1.5, 0.5, 0.5, 1.5), B, 0, 0);
    /* Segments (collinear vertices, a repeated vertex). */
    EXPECT_TB(tri3(-1, 0.5, 0.5, 2, 0.5, 0.5, 2, 0.5, 0.5), B, 1, 1);
    EXPECT_TB(tri3(-1, 0.5, 0.5, 2, 0.5, 0.5, 0.5, 0.5, 0.5), B, 1, 1);
    EXPECT_TB(tri3(-1, 1, 1, 2, 1, 1, 0.5, 1, 1), B, 1, 0);
    EXPECT_TB(tri3(-1, 1, 0.5, 2, 1, 0.5, 3, 1, 0.5), B, 1, 0);
    EXPECT_TB(tri3(-1, 1.25, 0.5, 2, 1.25, 0.5, 3, 1.25, 0.5), B, 0, 0);
    /* A segment passing the corner diagonally at distance 0 / just off. */
    EXPECT_TB(tri3(0, 2, 1, 2, 0, 1, 1, 1, 1), B, 1, 0);
    EXPECT_TB(tri3(0, 2, 1.25, 2, 0, 0.75, 1, 1, 1), B, 1, 0);
    EXPECT_TB(tri3(0, 2.5, 1, 2.5, 0, 1, 0, 2.5, 1), B, 0, 0);
    /* Flat box z = 0.5: the interior is empty, the closed box a square. */
    hs_aabb F = box6(0, 0, 0.5, 1, 1, 0.5);
    EXPECT_TB(tri3(0.2, 0.2, 0, 0.8, 0.3, 1, 0.5, 0.9, 1), F, 1, 0);
    EXPECT_TB(tri3(0.2, 0.2, 0.6, 0.8, 0.3, 1, 0.5, 0.9, 1), F, 0, 0);
    hs_err err;
    int m;
    hs_tri t = tri3(0.2, 0.2, 0, 0.8, 0.3, 1, 0.5, 0.9, 1);
    CHECK_OK(hs_exact_tri_cell(&t, F, HS_EXACT_OPEN_X | HS_EXACT_OPEN_Y, &m, &err), &err);
    CHECK(m == 1);
    CHECK_OK(hs_exact_tri_cell(&t, F, HS_EXACT_OPEN_Z, &m, &err), &err);
    CHECK(m == 0);
    /* Mixed cells of the unit box: the face z = 1 as a relatively open
     * square, the edge y = z = 1 as an open segment. */
    hs_aabb Fz = box6(0, 0, 1, 1, 1, 1), Ez = box6(0, 1, 1, 1, 1, 1);
    hs_tri inface = tri3(0.2, 0.2, 1, 0.8, 0.2, 1, 0.5, 0.8, 1);
    hs_tri onedge = tri3(1, 1, 1, 2, 1, 1, 1, 2, 1); /* touches the corner only */
    hs_tri alongedge = tri3(0.25, 1, 1, 0.75, 1, 1, 0.5, 2, 2);
    CHECK_OK(hs_exact_tri_cell(&inface, Fz, HS_EXACT_OPEN_X | HS_EXACT_OPEN_Y, &m, &err), &err);
    CHECK(m == 1);
    CHECK_OK(hs_exact_tri_cell(&onedge, Fz, HS_EXACT_OPEN_X | HS_EXACT_OPEN_Y, &m, &err), &err);
    CHECK(m == 0);
    CHECK_OK(hs_exact_tri_cell(&onedge, Fz, 0, &m, &err), &err);
    CHECK(m == 1);
    CHECK_OK(hs_exact_tri_cell(&alongedge, Ez, HS_EXACT_OPEN_X, &m, &err), &err);
    CHECK(m == 1);
    CHECK_OK(hs_exact_tri_cell(&inface, Ez, HS_EXACT_OPEN_X, &m, &err), &err);
    CHECK(m == 0);
    /* An open axis of zero width is empty. */
    CHECK_OK(hs_exact_tri_cell(&inface, Fz, HS_EXACT_OPEN_Z, &m, &err), &err);
    CHECK(m == 0);
}

/* Lattice cases: a triangle whose plane (normal n = (p,q,r), all > 0,
 * ~2^18) passes exactly through the box corner C, which is the triangle's
 * centroid; the box lies on the positive side, so the triangle touches it
 * at C alone. Coordinates are multiples of 2^-3 around 2^20 (24 bits) and
 * edges ~2^16, so the plane equation needs ~62 bits: double rounds it. */
static void lattice_touching(void) {
    hs_rng rng;
    hs_rng_seed(&rng, 7);
    int sat_wrong = 0, dbl_wrong = 0, n = 300;
    hs_exact_stats_reset();
    for (int k = 0; k < n; k++) {
        double s = 0.125;
        double p = (1 << 18) + hs_rng_below(&rng, 1 << 18),
               q = (1 << 18) + hs_rng_below(&rng, 1 << 18),
               r = (1 << 18) + hs_rng_below(&rng, 1 << 18);
        double C[3];
        for (int a = 0; a < 3; a++) C[a] = (double)((1u << 23) + hs_rng_below(&rng, 1u << 22)) * s;
        double w1[3] = {q * s, -p * s, 0}, w2[3] = {0, r * s, -q * s};
        double P[3][3];
        for (int a = 0; a < 3; a++) {
            P[0][a] = C[a] - w1[a] - w2[a];
            P[1][a] = C[a] + 2 * w1[a] - w2[a];
            P[2][a] = C[a] - w1[a] + 2 * w2[a];
        }
        hs_tri t = tri3(P[0][0], P[0][1], P[0][2], P[1][0], P[1][1], P[1][2], P[2][0], P[2][1],
                        P[2][2]);
        for (int i = 0; i < 3; i++)
            for (int a = 0; a < 3; a++) CHECK((double)hs_vget(t.v[i], a) == P[i][a]);
        /* Large boxes: their centre lies far from C, so a test relative to
         * the centre (as double SATs are) needs all the bits. */
        double e = k % 2 ? 1000 : 0x1p21;
        hs_aabb touch = box6(C[0], C[1], C[2], C[0] + e, C[1] + e, C[2] + e);
        hs_aabb in = box6(C[0] - s, C[1] - s, C[2] - s, C[0] + e, C[1] + e, C[2] + e);
        hs_aabb off = box6(C[0] + s, C[1], C[2], C[0] + e, C[1] + e, C[2] + e);
        EXPECT_TB(t, touch, 1, 0);
        EXPECT_TB(t, in, 1, 1);
        EXPECT_TB(t, off, 0, 0);
        /* The plane through the vertices, evaluated at C in double from
         * the box's centre as a SAT would: exactly 0, rarely so in double. */
        double e1[3], e2[3];
        for (int a = 0; a < 3; a++) {
            e1[a] = P[1][a] - P[0][a];
            e2[a] = P[2][a] - P[0][a];
        }
        double nx = e1[1] * e2[2] - e1[2] * e2[1], ny = e1[2] * e2[0] - e1[0] * e2[2],
               nz = e1[0] * e2[1] - e1[1] * e2[0];
        double side = nx * (C[0] - 0.5 * ((double)touch.lo.x + touch.hi.x)) +
                      ny * (C[1] - 0.5 * ((double)touch.lo.y + touch.hi.y)) +
                      nz * (C[2] - 0.5 * ((double)touch.lo.z + touch.hi.z)) -
                      (nx * (P[0][0] - 0.5 * ((double)touch.lo.x + touch.hi.x)) +
                       ny * (P[0][1] - 0.5 * ((double)touch.lo.y + touch.hi.y)) +
                       nz * (P[0][2] - 0.5 * ((double)touch.lo.z + touch.hi.z)));
        dbl_wrong += side != 0.0;
        sat_wrong += hs_tri_box_overlap(&t, touch, 0.0) != 1;
        sat_wrong += hs_tri_box_overlap(&t, off, 0.0) != 0;
    }
    hs_exact_stats st;
    hs_exact_stats_get(&st);
    printf("  %d lattice cases: the corner's plane side is nonzero in double on %d; double SAT "
           "(clip.h, tol 0) wrong on %d of %d; %llu exact tests, %llu exact-rational fallbacks\n",
           n, dbl_wrong, sat_wrong, 2 * n, (unsigned long long)st.tests,
           (unsigned long long)st.fallbacks);
    /* The cases are beyond double: most evaluations of the plane miss 0. */
    CHECK(dbl_wrong > n / 4);
    /* Exact contact cannot be decided by intervals: the fallback ran. */
    CHECK(st.fallbacks >= (uint64_t)n);
}

/* Random cases on a coarse grid (many exact contacts, coplanar faces) and
 * in general position, against CGAL's own code. */
static void random_vs_cgal(void) {
    hs_rng rng;
    hs_rng_seed(&rng, 11);
    int counts[2][2] = {{0, 0}, {0, 0}}, compared = 0;
    for (int k = 0; k < 6000; k++) {
        int grid = k % 2 == 0;
        double v[12];
        for (int i = 0; i < 12; i++)
            v[i] = grid ? (double)hs_rng_below(&rng, 9) / 8.0 : hs_rng_range(&rng, -0.2, 1.2);
        hs_tri t = tri3(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8]);
        double lo[3], hi[3];
        for (int a = 0; a < 3; a++) {
            double x = grid ? (double)hs_rng_below(&rng, 8) / 8.0 : hs_rng_range(&rng, 0, 0.7);
            lo[a] = x;
            hi[a] = x + (grid ? (1 + hs_rng_below(&rng, 3)) / 8.0 : hs_rng_range(&rng, 0.05, 0.5));
        }
        hs_aabb b = box6(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
        int c = hs_exact_tri_box(&t, b, 0), o = hs_exact_tri_box(&t, b, 1);
        CHECK(c >= 0 && o >= 0);
        CHECK_MSG(!o || c, "open without closed (case %d)", k);
        counts[c][o]++;
        int rc = hs_exact_tri_box_cgal(&t, b, 0), ro = hs_exact_tri_box_cgal(&t, b, 1);
        if (rc >= 0) {
            compared++;
            CHECK_MSG(rc == c && ro == o, "case %d (%s): exact %d/%d, CGAL %d/%d", k,
                      grid ? "grid" : "general", c, o, rc, ro);
        }
    }
    printf("  6000 cases, %d compared with CGAL: %d miss, %d touch only, %d enter the interior\n",
           compared, counts[0][0], counts[1][0], counts[1][1]);
    CHECK(counts[1][0] > 100 && counts[1][1] > 100 && counts[0][0] > 100);
    CHECK(compared > 4000);
}

/* hs_clip_tri_split_bounds (sort-clip's one clip per straddler and
 * split): each child's bounds contain the exact clipped polygon and are
 * empty only where the triangle misses that child. */
static int split_checked;
static void split_check(const hs_tri *t, hs_aabb b, int k, hs_rng *rng) {
    int axis = k % 3;
    float lo = hs_vget(b.lo, axis), hi = hs_vget(b.hi, axis);
    float pos = (float)(lo + (hi - lo) * (k % 5 == 0 ? 0.5 : hs_rng_range(rng, 0.05, 0.95)));
    if (!(pos > lo && pos < hi)) return;
    hs_aabb ch[2] = {b, b}, got[2];
    if (axis == 0) ch[0].hi.x = ch[1].lo.x = pos;
    if (axis == 1) ch[0].hi.y = ch[1].lo.y = pos;
    if (axis == 2) ch[0].hi.z = ch[1].lo.z = pos;
    hs_clip_tri_split_bounds(t, b, axis, pos, b, &got[0], &got[1]);
    hs_err err;
    for (int side = 0; side < 2; side++) {
        hs_aabb x;
        CHECK_OK(hs_exact_clip_bounds(t, ch[side], &x, &err), &err);
        int meets = hs_exact_tri_box(t, ch[side], 0);
        CHECK_MSG(meets == !hs_aabb_is_empty(x), "case %d side %d: exact bounds", k, side);
        if (!meets) continue;
        split_checked++;
        for (int a = 0; a < 3; a++)
            CHECK_MSG(!hs_aabb_is_empty(got[side]) &&
                          hs_vget(got[side].lo, a) <= hs_vget(x.lo, a) &&
                          hs_vget(got[side].hi, a) >= hs_vget(x.hi, a),
                      "case %d side %d axis %d: split bounds miss the exact polygon", k, side, a);
    }
}

/* The builders' clipped bounds (clip.h) contain the exact clipped polygon,
 * and the exact bounds are as tight as float allows. */
static void clip_bounds(void) {
    hs_rng rng;
    hs_rng_seed(&rng, 5);
    hs_err err;
    int nonempty = 0;
    for (int k = 0; k < 4000; k++) {
        int grid = k % 2 == 0;
        double v[9];
        for (int i = 0; i < 9; i++)
            v[i] = grid ? (double)hs_rng_below(&rng, 9) / 8.0 : hs_rng_range(&rng, -0.2, 1.2);
        if (k % 7 == 3) v[2] = v[5] = v[8] = 0.5; /* flat in z */
        hs_tri t = tri3(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8]);
        double lo[3], hi[3];
        for (int a = 0; a < 3; a++) {
            lo[a] = grid ? (double)hs_rng_below(&rng, 8) / 8.0 : hs_rng_range(&rng, 0, 0.7);
            hi[a] = lo[a] +
                    (grid ? (1 + hs_rng_below(&rng, 3)) / 8.0 : hs_rng_range(&rng, 0.05, 0.5));
        }
        if (k % 11 == 5) hi[0] = lo[0]; /* flat voxel */
        hs_aabb b = box6(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
        hs_aabb x;
        CHECK_OK(hs_exact_clip_bounds(&t, b, &x, &err), &err);
        int meets = hs_exact_tri_box(&t, b, 0);
        CHECK_MSG(meets == !hs_aabb_is_empty(x), "case %d: meets %d, exact bounds empty %d", k,
                  meets, hs_aabb_is_empty(x));
        hs_aabb f = hs_clip_tri_bounds(&t, b, b);
        split_check(&t, b, k, &rng);
        if (!meets) continue;
        nonempty++;
        hs_aabb tb = hs_tri_bounds(&t);
        for (int a = 0; a < 3; a++) {
            float xl = hs_vget(x.lo, a), xh = hs_vget(x.hi, a);
            CHECK_MSG(xl >= hs_vget(b.lo, a) && xh <= hs_vget(b.hi, a), "case %d: outside the box",
                      k);
            CHECK_MSG(xl >= hs_vget(tb.lo, a) && xh <= hs_vget(tb.hi, a),
                      "case %d: outside the triangle", k);
            CHECK_MSG(!hs_aabb_is_empty(f) && hs_vget(f.lo, a) <= xl && hs_vget(f.hi, a) >= xh,
                      "case %d axis %d: clip.h bounds [%.9g, %.9g] miss exact [%.9g, %.9g]", k, a,
                      hs_aabb_is_empty(f) ? 0.0 : hs_vget(f.lo, a),
                      hs_aabb_is_empty(f) ? 0.0 : hs_vget(f.hi, a), xl, xh);
        }
        /* Tight: the exact polygon reaches below the next float above each
         * lower bound (the slab up to it meets the triangle). */
        for (int a = 0; a < 3; a++) {
            hs_aabb slab = b;
            float nx = hs_minf(nextafterf(hs_vget(x.lo, a), INFINITY), hs_vget(b.hi, a));
            if (a == 0) slab.hi.x = nx;
            if (a == 1) slab.hi.y = nx;
            if (a == 2) slab.hi.z = nx;
            CHECK_MSG(hs_exact_tri_box(&t, slab, 0) == 1, "case %d axis %d: bounds not tight", k,
                      a);
        }
    }
    printf("  4000 cases, %d clipped polygons: clip.h bounds contain every one; %d split "
           "children\n",
           nonempty, split_checked);
    CHECK(nonempty > 600);
    CHECK(split_checked > 600);
}

/* ==== ray oracle ======================================================= */

static hs_hier *hier_of(const hs_tri *tris, uint32_t n) {
    hs_hier *h = hs_xcalloc(1, sizeof *h);
    h->tris = hs_xmalloc((n ? n : 1) * sizeof *tris);
    if (n) memcpy(h->tris, tris, n * sizeof *tris);
    h->ntris = n;
    h->bounds = hs_aabb_empty();
    for (uint32_t i = 0; i < n; i++) h->bounds = hs_aabb_union(h->bounds, hs_tri_bounds(&tris[i]));
    return h;
}
static void hier_free(hs_hier *h) {
    hs_free(h->tris);
    hs_free(h);
}

static hs_ray ray6(double ox, double oy, double oz, double dx, double dy, double dz) {
    hs_ray r = {{(float)ox, (float)oy, (float)oz}, {(float)dx, (float)dy, (float)dz}, 0, FLT_MAX};
    return r;
}

static void ray_oracle_cases(void) {
    hs_tri tr[7] = {
        tri3(0, 0, 0, 1, 0, 0, 1, 1, 0), /* 0, 1: a quad split on x = y */
        tri3(0, 0, 0, 1, 1, 0, 0, 1, 0),
        tri3(0, 0, -1, 1, 0, -1, 1, 1, -1), /* 2 behind, 3 its duplicate */
        tri3(0, 0, -1, 1, 0, -1, 1, 1, -1),
        tri3(0.2, 0.2, 0.5, 0.6, 0.6, 0.5, 0.9, 0.9, 0.5), /* 4: degenerate, in front */
        tri3(5, 0, 0, 6, 0, 0, 5, 1, 0),                   /* 5: in z = 0, off to the side */
        tri3(0, 0, -2, 4, 0, -2, 0, 4, -2),                /* 6: far back */
    };
    hs_hier *h = hier_of(tr, 7);
    hs_exact_oracle *o;
    hs_err err;
    CHECK_OK(hs_exact_oracle_new(h, &o, &err), &err);
    hs_exact_hit x;
    /* Interior hit: exact t, one primitive. */
    hs_ray r = ray6(0.75, 0.25, 1, 0, 0, -1);
    CHECK_OK(hs_exact_oracle_first_hit(o, &r, &x, &err), &err);
    CHECK(x.hit && x.prim == 0 && x.nties == 1 && x.t == 1.0);
    CHECK(fabs(x.edge_dist - 0.25) < 1e-12);
    /* Through the shared diagonal: both tie; the degenerate triangle in
     * front (collinear along x = y at z = 0.5) is never hit. */
    r = ray6(0.5, 0.5, 1, 0, 0, -1);
    CHECK_OK(hs_exact_oracle_first_hit(o, &r, &x, &err), &err);
    CHECK(x.hit && x.prim == 0 && x.nties == 2 && x.ties[0] == 0 && x.ties[1] == 1 && x.t == 1.0);
    CHECK(x.edge_dist == 0.0);
    /* Starting past the quad: the duplicates behind tie. */
    r.tmin = 1.5f;
    CHECK_OK(hs_exact_oracle_first_hit(o, &r, &x, &err), &err);
    CHECK(x.hit && x.prim == 2 && x.nties == 2 && x.ties[1] == 3 && x.t == 2.0);
    /* tmax just short of the quad, exactly at it. */
    r.tmin = 0;
    r.tmax = nextafterf(1.0f, 0.0f);
    CHECK_OK(hs_exact_oracle_first_hit(o, &r, &x, &err), &err);
    CHECK(!x.hit && x.prim == HS_NONE && x.nties == 0);
    r.tmax = 1.0f;
    CHECK_OK(hs_exact_oracle_first_hit(o, &r, &x, &err), &err);
    CHECK(x.hit && x.t == 1.0);
    r.tmax = INFINITY;
    CHECK_OK(hs_exact_oracle_first_hit(o, &r, &x, &err), &err);
    CHECK(x.hit && x.t == 1.0);
    /* A ray lying in z = 0 meets triangles 0, 1 and 5 edge-on: no hit
     * (the float test's convention). */
    r = ray6(-1, 0.3, 0, 1, 0, 0);
    CHECK_OK(hs_exact_oracle_first_hit(o, &r, &x, &err), &err);
    CHECK(!x.hit && x.coplanar_skipped >= 2);
    hs_exact_rt rt;
    CHECK_OK(hs_exact_ray_tri(&r, &tr[0], &rt, &err), &err);
    CHECK(!rt.hit && rt.coplanar);
    CHECK_OK(hs_exact_ray_tri(&r, &tr[4], &rt, &err), &err);
    CHECK(!rt.hit && rt.degenerate);
    /* Origin on the triangle: t = 0 (not -0). */
    r = ray6(0.75, 0.25, 0, 0, 0, -1);
    CHECK_OK(hs_exact_oracle_first_hit(o, &r, &x, &err), &err);
    CHECK(x.hit && x.prim == 0 && x.t == 0.0 && !signbit(x.t));
    /* A non-representable t is still compared exactly: 1/3 and 2/3. */
    hs_tri tt[2] = {tri3(-1, -1, 1, 3, -1, 1, -1, 3, 1), tri3(-1, -1, 2, 3, -1, 2, -1, 3, 2)};
    r = ray6(0, 0, 0, 0, 0, 3);
    int c;
    CHECK_OK(hs_exact_ray_cmp(&r, &tt[0], &tt[1], &c, &err), &err);
    CHECK(c == -1);
    CHECK_OK(hs_exact_ray_cmp(&r, &tt[1], &tt[0], &c, &err), &err);
    CHECK(c == 1);
    CHECK_OK(hs_exact_ray_cmp(&r, &tt[1], &tt[1], &c, &err), &err);
    CHECK(c == 0);
    CHECK(hs_exact_ray_cmp(&r, &tt[0], &tr[5], &c, &err) == HS_ERR_INPUT);
    CHECK_OK(hs_exact_ray_tri(&r, &tt[0], &rt, &err), &err);
    CHECK(rt.hit && fabs(rt.t - 1.0 / 3.0) < 1e-16);
    /* Unusable rays and bad input are errors, not crashes. */
    hs_ray bad = ray6(0, 0, 0, 0, 0, 0);
    CHECK(!hs_exact_ray_ok(&bad));
    CHECK(hs_exact_oracle_first_hit(o, &bad, &x, &err) == HS_ERR_INPUT && x.prim == HS_NONE);
    bad = ray6(0, 0, 0, 0, 0, 1);
    bad.org.x = NAN;
    CHECK(hs_exact_oracle_first_hit(o, &bad, &x, &err) == HS_ERR_INPUT);
    bad = ray6(0, 0, 0, 0, 0, 1);
    bad.tmax = NAN;
    CHECK(hs_exact_ray_tri(&bad, &tr[0], &rt, &err) == HS_ERR_INPUT);
    CHECK(hs_exact_oracle_first_hit(NULL, &r, &x, &err) == HS_ERR_INPUT);
    hs_tri nf = tr[0];
    nf.v[2].z = INFINITY;
    CHECK(hs_exact_ray_tri(&r, &nf, &rt, &err) == HS_ERR_INPUT);
    hs_hier *hb = hier_of(&nf, 1);
    hs_exact_oracle *ob = NULL;
    CHECK(hs_exact_oracle_new(hb, &ob, &err) == HS_ERR_INPUT && ob == NULL);
    hier_free(hb);
    /* The one-shot form agrees. */
    r = ray6(0.5, 0.5, 1, 0, 0, -1);
    hs_exact_hit y;
    CHECK_OK(hs_exact_first_hit(h, &r, &y, &err), &err);
    CHECK(y.hit && y.prim == 0 && y.nties == 2);
    hs_exact_oracle_free(o);
    hier_free(h);
}

/* Random rays against the float brute force: the float result must be
 * judged acceptable (agree or excused) on every ray, and agree on most. */
static void ray_oracle_vs_brute(void) {
    hs_gen_params gp = {"soup", 3000, 3, 0, 0};
    hs_scene *s = NULL;
    hs_hier *h = NULL;
    hs_err err;
    CHECK_OK(hs_gen(&gp, &s, &err), &err);
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    hs_exact_oracle *o;
    CHECK_OK(hs_exact_oracle_new(h, &o, &err), &err);
    hs_rng rng;
    hs_rng_seed(&rng, 9);
    int verdicts[HS_KDR_NVERDICTS] = {0}, hits = 0;
    hs_aabb b = h->bounds;
    for (int k = 0; k < 600; k++) {
        const hs_tri *t = &h->tris[hs_rng_below(&rng, h->ntris)];
        double u = hs_rng_unit(&rng) * 0.8 + 0.1, v = (1 - u) * (hs_rng_unit(&rng) * 0.8 + 0.1);
        double q[3], org[3];
        for (int a = 0; a < 3; a++) {
            q[a] = (1 - u - v) * hs_vget(t->v[0], a) + u * hs_vget(t->v[1], a) +
                   v * hs_vget(t->v[2], a);
            org[a] = hs_rng_range(&rng, hs_vget(b.lo, a) - 1, hs_vget(b.hi, a) + 1);
        }
        hs_ray r = ray6(org[0], org[1], org[2], q[0] - org[0], q[1] - org[1], q[2] - org[2]);
        if (k % 5 == 0) r.dir = (hs_vec3){(float)-r.dir.x, (float)-r.dir.y, (float)-r.dir.z};
        hs_hit fh;
        int fhit = hs_brute_intersect(h, &r, &fh);
        hits += fhit;
        hs_kdr_judgement j;
        CHECK_OK(hs_proof_ray_judge(o, h, &r, fhit, &fh, 0, &j, &err), &err);
        verdicts[j.verdict]++;
        CHECK_MSG(j.verdict < HS_KDR_WRONG_PRIM, "ray %d: %s (float %u t %.9g, exact %u t %.17g)",
                  k, hs_kdr_verdict_name(j.verdict), fhit ? fh.prim : HS_NONE, fh.t, j.exact_prim,
                  j.exact_t);
    }
    printf("  600 rays, %d float hits: %d agree, %d near ties, %d boundary\n", hits,
           verdicts[HS_KDR_AGREE], verdicts[HS_KDR_NEAR_TIE], verdicts[HS_KDR_BOUNDARY]);
    CHECK(verdicts[HS_KDR_AGREE] >= 570 && hits > 300);
    hs_exact_oracle_free(o);
    hs_hier_free(h);
    hs_scene_free(s);
}

/* ==== k-d trees ======================================================== */

typedef struct tree_fx {
    hs_scene *s;
    hs_hier *h;
    hs_kd_tree *t;
} tree_fx;

static int fx_build_seed(tree_fx *f, const char *family, uint64_t n, uint64_t seed, hs_kd_method m,
                         int lazy, hs_err *err) {
    memset(f, 0, sizeof *f);
    hs_gen_params gp = {family, n, seed, 0, 0};
    if (hs_gen(&gp, &f->s, err) != HS_OK) return 0;
    if (hs_hier_from_scene(f->s, NULL, &f->h, err) != HS_OK) return 0;
    hs_kd_params p;
    hs_kd_params_default(&p, m);
    p.lazy = lazy;
    return hs_kd_build(f->h, &p, NULL, &f->t, err) == HS_OK;
}

static int fx_build(tree_fx *f, const char *family, uint64_t n, hs_kd_method m, int lazy,
                    hs_err *err) {
    return fx_build_seed(f, family, n, 1, m, lazy, err);
}

static void fx_free(tree_fx *f) {
    hs_kd_free(f->t);
    hs_hier_free(f->h);
    hs_scene_free(f->s);
}

static void both_checks(const char *family, hs_kd_method m) {
    tree_fx f;
    hs_err err;
    CHECK_MSG(fx_build(&f, family, 10000, m, 0, &err), "%s", err.msg);
    CHECK_OK(hs_kd_validate(f.t, m == HS_KD_SORT_CLIP, &err), &err);
    hs_kd_exact_report xr;
    CHECK_OK(hs_proof_kd_exact(TA(f.t), NULL, &xr, &err), &err);
    hs_proof_kd_exact_print(&xr, stdout);
    CHECK(xr.holds && xr.violations == 0 && xr.nviol == 0);
    CHECK(xr.clipped == (m == HS_KD_SORT_CLIP));
    CHECK_EQ_U(xr.refs, f.t->refs);
    CHECK_EQ_U(xr.leaves, f.t->leaves);
    CHECK_EQ_U(xr.nodes, f.t->nodes);
    CHECK(xr.required >= f.h->ntris - f.h->degenerate && xr.exact_tests > 0);
    if (m == HS_KD_SORT_CLIP) CHECK(xr.loose == 0);
    hs_kd_rays_opts ro;
    memset(&ro, 0, sizeof ro);
    ro.rays = 1000;
    ro.seed = 3;
    hs_kd_rays_report rr;
    CHECK_OK(hs_proof_kd_rays(TA(f.t), &ro, &rr, &err), &err);
    hs_proof_kd_rays_print(&rr, stdout);
    CHECK(rr.holds && rr.failures == 0);
    CHECK_EQ_U(rr.rays, 1000);
    CHECK(rr.count[HS_KDR_AGREE] > 500 && rr.exact_hits > 800);
    /* View rays too. */
    ro.view = hs_scene_find_view(f.s, "near");
    CHECK(ro.view != NULL);
    ro.rays = 300;
    CHECK_OK(hs_proof_kd_rays(TA(f.t), &ro, &rr, &err), &err);
    CHECK(rr.holds && rr.from_view && rr.rays == 300);
    fx_free(&f);
}

static void courtyard_sort_clip(void) { both_checks("courtyard", HS_KD_SORT_CLIP); }
static void courtyard_hier_scan(void) { both_checks("courtyard", HS_KD_HIER_SCAN); }
static void hard_sort_clip(void) { both_checks("hard", HS_KD_SORT_CLIP); }
static void hard_hier_scan(void) { both_checks("hard", HS_KD_HIER_SCAN); }

/* Walls nearly parallel to an axis plane (normals 1e2..1e6 times longer
 * on one axis, as walls after float rounding), clipped to small boxes
 * around points on them and around vertices with a face of the wall's
 * axis through the vertex (as split planes lie at vertex coordinates):
 * there that face cuts the wall at a grazing angle to the other faces'
 * cuts, the clip's rounding is amplified by the normal's ratio, and new
 * vertices often land exactly on a face (float coordinates of one binade
 * are a grid). clip.h's bounds contain the exact ones,
 * are at most 2 float ulps looser, are empty exactly when the triangle
 * misses the box, and need no fallback. (The old fixed margin of 2^-44 of
 * the scale cut exact bounds off here.) */
static void clip_bounds_walls(void) {
    hs_rng rng;
    hs_rng_seed(&rng, 29);
    hs_err err;
    int nonempty = 0, lattice = 0, fallbacks = 0, loose_max = 0;
    for (int k = 0; k < 6000; k++) {
        int a = k % 3, u = (a + 1) % 3, w = (a + 2) % 3;
        double L = hs_rng_range(&rng, 1, 40);
        double tilt = pow(10.0, -hs_rng_range(&rng, 2, 6)) * L;
        double c = hs_rng_range(&rng, -200, 200), pu = hs_rng_range(&rng, -150, 150),
               pw = hs_rng_range(&rng, -150, 150);
        float v[3][3];
        for (int i = 0; i < 3; i++) {
            v[i][a] = (float)(c + hs_rng_range(&rng, -tilt, tilt));
            v[i][u] = (float)(pu + hs_rng_range(&rng, -L, L));
            v[i][w] = (float)(pw + hs_rng_range(&rng, -L, L));
            /* Every other wall stands on the ground, w ~ 0, as in the city
             * (there the float grid of w is fine enough to show the error
             * of a clip at the large coordinates of axis a). */
            if (k % 2 == 1) v[i][w] = (float)(i < 2 ? hs_rng_range(&rng, -2e-3, 2e-3) : L);
        }
        hs_tri t = {{{v[0][0], v[0][1], v[0][2]},
                     {v[1][0], v[1][1], v[1][2]},
                     {v[2][0], v[2][1], v[2][2]}}};
        /* A point on the triangle; a box of 1e-2..1e-7 of L around it. */
        double b1 = hs_rng_unit(&rng), b2 = hs_rng_unit(&rng);
        if (b1 + b2 > 1) {
            b1 = 1 - b1;
            b2 = 1 - b2;
        }
        double pt[3], lo[3], hi[3];
        for (int q = 0; q < 3; q++) {
            pt[q] = v[0][q] + b1 * ((double)v[1][q] - v[0][q]) + b2 * ((double)v[2][q] - v[0][q]);
            double h = pow(10.0, -hs_rng_range(&rng, 2, 7)) * L;
            lo[q] = pt[q] - h * hs_rng_unit(&rng);
            hi[q] = pt[q] + h * hs_rng_unit(&rng);
        }
        hs_aabb b = box6(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
        if (k % 2 == 1) {
            /* Around a vertex, with a face of the wall's axis through it
             * (split planes lie at vertex coordinates): that face cuts the
             * wall along a line that the other faces' cuts meet at a
             * grazing angle. */
            int e = hs_rng_below(&rng, 2); /* a corner on the ground */
            double h = pow(10.0, -hs_rng_range(&rng, 4, 7)) * L;
            float *blo = (float *)&b.lo, *bhi = (float *)&b.hi;
            for (int q = 0; q < 3; q++) {
                blo[q] = (float)(v[e][q] - h * hs_rng_range(&rng, -0.2, 1));
                bhi[q] = (float)(v[e][q] + h * hs_rng_range(&rng, -0.2, 1));
            }
            if (hs_rng_below(&rng, 2))
                blo[a] = v[e][a];
            else
                bhi[a] = v[e][a];
            lattice++;
        }
        if (hs_aabb_is_empty(b)) continue;
        hs_aabb x;
        CHECK_OK(hs_exact_clip_bounds(&t, b, &x, &err), &err);
        int unsure = 0;
        hs_aabb f = hs_clip_tri_bounds_ex(&t, b, b, &unsure);
        fallbacks += unsure;
        CHECK_MSG(hs_aabb_is_empty(f) == hs_aabb_is_empty(x),
                  "case %d: clip.h empty %d, exact empty %d", k, hs_aabb_is_empty(f),
                  hs_aabb_is_empty(x));
        if (hs_aabb_is_empty(x)) continue;
        nonempty++;
        for (int q = 0; q < 3; q++) {
            float fl = hs_vget(f.lo, q), fh = hs_vget(f.hi, q);
            float xl = hs_vget(x.lo, q), xh = hs_vget(x.hi, q);
            CHECK_MSG(fl <= xl && fh >= xh,
                      "case %d axis %d (wall axis %d): clip.h [%a, %a] misses exact [%a, %a]", k, q,
                      a, (double)fl, (double)fh, (double)xl, (double)xh);
            int ul = 0;
            for (float y = xl; y > fl && ul < 1000; y = nextafterf(y, -INFINITY)) ul++;
            for (float y = xh; y < fh && ul < 1000; y = nextafterf(y, INFINITY)) ul++;
            if (ul > loose_max) loose_max = ul;
        }
    }
    printf("  %d boxes met (%d around a vertex), %d fallbacks; clip.h bounds at most %d float "
           "ulps looser than exact\n",
           nonempty, lattice, fallbacks, loose_max);
    CHECK(nonempty > 3000 && lattice > 2000);
    CHECK_EQ_U(fallbacks, 0);
    CHECK(loose_max <= 2); /* amplified vertices are bracketed exactly */
}

/* The city family's walls in a whole tree: sort-clip lost primitive 7071
 * of (n 15000, seed 2) and 3149 of (n 5000, seed 5) in leaves of ~1e-5;
 * both checks hold now, and the validator agrees. */
static void city_sort_clip(void) {
    static const uint64_t cfg[2][2] = {{15000, 2}, {5000, 5}};
    for (int i = 0; i < 2; i++) {
        tree_fx f;
        hs_err err;
        CHECK_MSG(fx_build_seed(&f, "city", cfg[i][0], cfg[i][1], HS_KD_SORT_CLIP, 0, &err), "%s",
                  err.msg);
        CHECK_OK(hs_kd_validate(f.t, 1, &err), &err);
        hs_kd_exact_report xr;
        CHECK_OK(hs_proof_kd_exact(TA(f.t), NULL, &xr, &err), &err);
        hs_proof_kd_exact_print(&xr, stdout);
        CHECK(xr.holds && xr.violations == 0 && xr.missing == 0 && xr.unsound == 0);
        CHECK(xr.clipped == 1 && xr.loose == 0 && xr.refs == f.t->refs);
        hs_kd_rays_opts ro;
        memset(&ro, 0, sizeof ro);
        ro.rays = 500;
        ro.seed = 7;
        hs_kd_rays_report rr;
        CHECK_OK(hs_proof_kd_rays(TA(f.t), &ro, &rr, &err), &err);
        CHECK(rr.holds && rr.failures == 0);
        fx_free(&f);
    }
}

/* A lazy tree: the built part after a small trace passes; the unbuilt part
 * is counted, not checked. */
static void lazy_built_part(void) {
    tree_fx f;
    hs_err err;
    CHECK_MSG(fx_build(&f, "courtyard", 10000, HS_KD_HIER_SCAN, 1, &err), "%s", err.msg);
    const hs_view *v = hs_scene_find_view(f.s, "near");
    CHECK(v != NULL);
    CHECK_OK(hs_view_trace(TA(f.t), v, 48, 36, 1, NULL, NULL, NULL, NULL, &err), &err);
    hs_kd_exact_report xr;
    CHECK_OK(hs_proof_kd_exact(TA(f.t), NULL, &xr, &err), &err);
    CHECK(xr.holds && xr.unbuilt > 0 && xr.unbuilt_reached > 0 && xr.leaves > 0);
    CHECK_EQ_U(xr.unbuilt, f.t->unbuilt);
    uint64_t before = f.t->nodes;
    hs_kd_rays_opts ro;
    memset(&ro, 0, sizeof ro);
    ro.rays = 300;
    hs_kd_rays_report rr;
    CHECK_OK(hs_proof_kd_rays(TA(f.t), &ro, &rr, &err), &err);
    CHECK(rr.holds && f.t->nodes > before); /* the rays built more */
    CHECK_OK(hs_proof_kd_exact(TA(f.t), NULL, &xr, &err), &err);
    CHECK(xr.holds && xr.nodes == f.t->nodes);
    fx_free(&f);
}

/* Finds a leaf and a primitive it references whose triangle meets the
 * leaf's voxel interior and no other leaf references. */
typedef struct leaf_pick {
    hs_kd_node *leaf;
    hs_aabb vox;
    uint32_t prim;
    int found;
} leaf_pick;

static void count_refs(const hs_kd_node *n, uint32_t *cnt) {
    if (n->kind == HS_KD_LEAF) {
        for (uint32_t i = 0; i < n->u.count; i++) cnt[n->p.refs[i]]++;
    } else if (n->kind <= 2) {
        count_refs(&n->p.child[0], cnt);
        count_refs(&n->p.child[1], cnt);
    }
}

static void pick_leaf(hs_kd_node *n, hs_aabb vox, const hs_hier *h, const uint32_t *cnt,
                      leaf_pick *lp) {
    if (lp->found) return;
    if (n->kind == HS_KD_LEAF) {
        for (uint32_t i = 0; i < n->u.count && n->u.count >= 2; i++) {
            uint32_t p = n->p.refs[i];
            const hs_tri *t = &h->tris[p];
            if (cnt[p] == 1 && !hs_tri_degenerate(t) && hs_exact_tri_box(t, vox, 1) == 1 &&
                hs_aabb_area(hs_tri_bounds(t)) > 1e-3) {
                lp->leaf = n;
                lp->vox = vox;
                lp->prim = p;
                lp->found = 1;
                return;
            }
        }
        return;
    }
    if (n->kind > 2) return;
    hs_aabb lo = vox, hi = vox;
    float s = n->u.split;
    if (n->kind == 0) {
        lo.hi.x = s;
        hi.lo.x = s;
    } else if (n->kind == 1) {
        lo.hi.y = s;
        hi.lo.y = s;
    } else {
        lo.hi.z = s;
        hi.lo.z = s;
    }
    pick_leaf(&n->p.child[0], lo, h, cnt, lp);
    pick_leaf(&n->p.child[1], hi, h, cnt, lp);
}

/* Long (about 130 lines) on purpose: one fixture, broken in turn in each
 * way the exact checks must name (numbered below), restored between. */
static void broken_tree(void) {
    tree_fx f;
    hs_err err;
    CHECK_MSG(fx_build(&f, "courtyard", 10000, HS_KD_SORT_CLIP, 0, &err), "%s", err.msg);
    uint32_t *cnt = hs_xcalloc(f.h->ntris, sizeof *cnt);
    count_refs(f.t->root, cnt);
    leaf_pick lp = {0};
    pick_leaf(f.t->root, f.t->bounds, f.h, cnt, &lp);
    hs_free(cnt);
    CHECK(lp.found);
    const uint32_t *orig = lp.leaf->p.refs;
    uint32_t n = lp.leaf->u.count;
    uint32_t *copy = hs_xmalloc((n + 1) * sizeof *copy), m = 0;
    for (uint32_t i = 0; i < n; i++)
        if (orig[i] != lp.prim) copy[m++] = orig[i];
    /* 1. A reference removed: completeness fails, naming it. */
    lp.leaf->p.refs = copy;
    lp.leaf->u.count = m;
    hs_kd_exact_report xr;
    CHECK_OK(hs_proof_kd_exact(TA(f.t), NULL, &xr, &err), &err);
    hs_proof_kd_exact_print(&xr, stdout);
    CHECK(!xr.holds && xr.missing == 1 && xr.violations == 1 && xr.nviol == 1);
    CHECK(xr.viol[0].kind == HS_KDX_MISSING && xr.viol[0].prim == lp.prim);
    CHECK(xr.viol[0].open_mask == HS_EXACT_OPEN_ALL && !strncmp(xr.viol[0].path, "root", 4));
    CHECK(!memcmp(&xr.viol[0].voxel, &lp.vox, sizeof lp.vox));
    CHECK(strlen(xr.viol[0].path) == (xr.viol[0].depth ? 5 + xr.viol[0].depth : 4));
    /* The same with threads 1 and 2: identical reports but for timing. */
    hs_kd_exact_opts o1 = {-1, 1, 0, 0}, o2 = {-1, 2, 0, 0};
    hs_kd_exact_report r1, r2;
    CHECK_OK(hs_proof_kd_exact(TA(f.t), &o1, &r1, &err), &err);
    CHECK_OK(hs_proof_kd_exact(TA(f.t), &o2, &r2, &err), &err);
    CHECK(r1.threads == 1 && r2.threads == 2);
    r1.seconds = r2.seconds = 0;
    r1.threads = r2.threads = 0;
    CHECK(!memcmp(&r1, &r2, sizeof r1));
    /* The ray judge: a ray onto the removed triangle from just in front of
     * it finds it missing. */
    const hs_tri *tp = &f.h->tris[lp.prim];
    double e1[3], e2[3];
    for (int a = 0; a < 3; a++) {
        e1[a] = (double)hs_vget(tp->v[1], a) - hs_vget(tp->v[0], a);
        e2[a] = (double)hs_vget(tp->v[2], a) - hs_vget(tp->v[0], a);
    }
    double nrm[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                     e1[0] * e2[1] - e1[1] * e2[0]};
    double nl = sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
    int judged = 0, failed = 0;
    hs_exact_oracle *orc;
    CHECK_OK(hs_exact_oracle_new(f.h, &orc, &err), &err);
    hs_rng rng;
    hs_rng_seed(&rng, 2);
    for (int k = 0; k < 40; k++) {
        /* Random points of the triangle within the leaf voxel. */
        double u = hs_rng_unit(&rng), v = hs_rng_unit(&rng);
        if (u + v > 1) {
            u = 1 - u;
            v = 1 - v;
        }
        double p[3];
        int inside = 1;
        for (int a = 0; a < 3; a++) {
            p[a] = hs_vget(tp->v[0], a) + u * e1[a] + v * e2[a];
            inside &= p[a] > hs_vget(lp.vox.lo, a) && p[a] < hs_vget(lp.vox.hi, a);
        }
        if (!inside) continue;
        hs_ray r = ray6(p[0] + 1e-3 * nrm[0] / nl, p[1] + 1e-3 * nrm[1] / nl,
                        p[2] + 1e-3 * nrm[2] / nl, -nrm[0] / nl, -nrm[1] / nl, -nrm[2] / nl);
        hs_hit fh;
        int fhit = hs_kd_intersect(f.t, &r, &fh, NULL);
        hs_kdr_judgement j;
        CHECK_OK(hs_proof_ray_judge(orc, f.h, &r, fhit, &fh, 0, &j, &err), &err);
        if (j.exact_prim != lp.prim) continue;
        judged++;
        failed += j.verdict == HS_KDR_MISSED || j.verdict == HS_KDR_WRONG_PRIM;
    }
    printf("  rays onto the removed triangle: %d judged, %d caught\n", judged, failed);
    CHECK(judged > 0 && failed == judged);
    hs_exact_oracle_free(orc);
    /* 2. An extra reference whose bounds miss the voxel, and (clipped) one
     * whose bounds meet it but whose triangle misses: soundness fails. */
    copy[m] = lp.prim; /* restore the removed one */
    lp.leaf->u.count = m + 1;
    CHECK_OK(hs_proof_kd_exact(TA(f.t), NULL, &xr, &err), &err);
    CHECK(xr.holds);
    uint32_t far = HS_NONE, loose = HS_NONE;
    for (uint32_t p = 0; p < f.h->ntris && (far == HS_NONE || loose == HS_NONE); p++) {
        const hs_tri *t = &f.h->tris[p];
        int ov = hs_aabb_overlaps(hs_tri_bounds(t), lp.vox);
        if (!ov && far == HS_NONE) far = p;
        hs_aabb g = lp.vox; /* grown by 4 ulps: not a rounding case */
        for (int i = 0; i < 4; i++) {
            g.lo = (hs_vec3){nextafterf(g.lo.x, -INFINITY), nextafterf(g.lo.y, -INFINITY),
                             nextafterf(g.lo.z, -INFINITY)};
            g.hi = (hs_vec3){nextafterf(g.hi.x, INFINITY), nextafterf(g.hi.y, INFINITY),
                             nextafterf(g.hi.z, INFINITY)};
        }
        if (ov && loose == HS_NONE && hs_exact_tri_box(t, g, 0) == 0) loose = p;
    }
    CHECK(far != HS_NONE);
    uint32_t *big = hs_xmalloc((n + 2) * sizeof *big);
    memcpy(big, copy, (m + 1) * sizeof *big);
    big[m + 1] = far;
    lp.leaf->p.refs = big;
    lp.leaf->u.count = m + 2;
    CHECK_OK(hs_proof_kd_exact(TA(f.t), NULL, &xr, &err), &err);
    CHECK(!xr.holds && xr.bounds_miss == 1 && xr.viol[0].kind == HS_KDX_BOUNDS &&
          xr.viol[0].prim == far);
    if (loose != HS_NONE) {
        big[m + 1] = loose;
        CHECK_OK(hs_proof_kd_exact(TA(f.t), NULL, &xr, &err), &err);
        CHECK(!xr.holds && xr.unsound == 1 && xr.viol[0].kind == HS_KDX_UNSOUND);
        hs_kd_exact_opts ob = {0, 0, 0, 0}; /* by bounds it is only loose */
        CHECK_OK(hs_proof_kd_exact(TA(f.t), &ob, &xr, &err), &err);
        CHECK(xr.holds && xr.loose == 1);
    }
    /* A repeated and an out-of-range reference. */
    big[m + 1] = copy[0];
    CHECK_OK(hs_proof_kd_exact(TA(f.t), NULL, &xr, &err), &err);
    CHECK(!xr.holds && xr.bad_refs == 1 && xr.viol[0].kind == HS_KDX_BAD_REF);
    big[m + 1] = f.h->ntris + 5;
    CHECK_OK(hs_proof_kd_exact(TA(f.t), NULL, &xr, &err), &err);
    CHECK(!xr.holds && xr.bad_refs == 1 && xr.viol[0].prim == f.h->ntris + 5);
    /* A leaf with references and no array is bad input. */
    lp.leaf->p.refs = NULL;
    CHECK(hs_proof_kd_exact(TA(f.t), NULL, &xr, &err) == HS_ERR_INPUT);
    CHECK(strstr(err.msg, "no array") != NULL);
    lp.leaf->p.refs = orig;
    lp.leaf->u.count = n;
    CHECK_OK(hs_proof_kd_exact(TA(f.t), NULL, &xr, &err), &err);
    CHECK(xr.holds);
    hs_free(copy);
    hs_free(big);
    fx_free(&f);
}

/* Hand-built trees for the in-plane rules: triangles lying in a split
 * plane and in a root face. */
typedef struct hand {
    hs_hier h;
    hs_tri tris[6];
    hs_kd_tree t;
    hs_kd_node nodes[16];
    uint32_t refs[8][8];
    int nn, nl;
} hand;

static void hand_init(hand *f, const hs_tri *tr, uint32_t n) {
    memset(f, 0, sizeof *f);
    if (n) memcpy(f->tris, tr, n * sizeof *tr);
    f->h.tris = f->tris;
    f->h.ntris = n;
    f->h.bounds = hs_aabb_empty();
    for (uint32_t i = 0; i < n; i++)
        f->h.bounds = hs_aabb_union(f->h.bounds, hs_tri_bounds(&tr[i]));
    f->t.hier = &f->h;
    f->t.bounds = f->h.bounds;
    f->t.params.method = HS_KD_SORT_CLIP;
    f->t.params.max_depth = 8;
    f->t.root = &f->nodes[0];
    f->nn = 1;
}
static hs_kd_node *hand_split(hand *f, hs_kd_node *n, int axis, float pos) {
    n->kind = (uint32_t)axis;
    n->u.split = pos;
    n->p.child = &f->nodes[f->nn];
    f->nn += 2;
    return n->p.child;
}
static void hand_leaf(hand *f, hs_kd_node *n, uint32_t cnt, const uint32_t *r) {
    n->kind = HS_KD_LEAF;
    n->u.count = cnt;
    if (cnt) memcpy(f->refs[f->nl], r, cnt * sizeof *r);
    n->p.refs = f->refs[f->nl++];
}

/* Unit cube: 0 the floor y = 0 (a root face), 1 in the plane x = 0.5,
 * 2 straddling x = 0.5, 3 touching x = 0.5 from below with an edge, 4 the
 * ceiling corner piece to keep the bounds a cube. */
static void hand_scene(hand *f) {
    hs_tri tr[5] = {
        tri3(0, 0, 0, 1, 0, 0, 0, 0, 1),
        tri3(0.5, 0.2, 0.2, 0.5, 0.8, 0.2, 0.5, 0.5, 0.9),
        tri3(0.3, 0.4, 0.4, 0.7, 0.5, 0.5, 0.4, 0.6, 0.6),
        tri3(0.1, 0.3, 0.3, 0.5, 0.3, 0.7, 0.5, 0.7, 0.3),
        tri3(1, 1, 1, 0.9, 1, 1, 1, 1, 0.9),
    };
    hand_init(f, tr, 5);
}

static void hand_planar(void) {
    hand f;
    hs_err err;
    hs_kd_exact_report xr;
    /* Correct: x = 0.5; below {0, 1, 2, 3}, above {0, 2, 4}. */
    static const uint32_t lo[4] = {0, 1, 2, 3}, hi[3] = {0, 2, 4};
    hand_scene(&f);
    hs_kd_node *c = hand_split(&f, f.t.root, 0, 0.5f);
    hand_leaf(&f, &c[0], 4, lo);
    hand_leaf(&f, &c[1], 3, hi);
    CHECK_OK(hs_proof_kd_exact(TA(&f.t), NULL, &xr, &err), &err);
    CHECK_MSG(xr.holds, "violations %llu", (unsigned long long)xr.violations);
    CHECK(xr.planar_nodes == 1);
    /* The in-plane one above instead: also fine. */
    static const uint32_t lo2[3] = {0, 2, 3}, hi2[4] = {0, 1, 2, 4};
    hand_scene(&f);
    c = hand_split(&f, f.t.root, 0, 0.5f);
    hand_leaf(&f, &c[0], 3, lo2);
    hand_leaf(&f, &c[1], 4, hi2);
    CHECK_OK(hs_proof_kd_exact(TA(&f.t), NULL, &xr, &err), &err);
    CHECK(xr.holds);
    /* On neither side: PLANAR at the root, in the plane x = 0.5. */
    static const uint32_t hi3[3] = {0, 2, 4};
    hand_scene(&f);
    c = hand_split(&f, f.t.root, 0, 0.5f);
    hand_leaf(&f, &c[0], 3, lo2);
    hand_leaf(&f, &c[1], 3, hi3);
    CHECK_OK(hs_proof_kd_exact(TA(&f.t), NULL, &xr, &err), &err);
    hs_proof_kd_exact_print(&xr, stdout);
    CHECK(!xr.holds && xr.planar_lost == 1 && xr.viol[0].kind == HS_KDX_PLANAR);
    CHECK(xr.viol[0].prim == 1 && !strcmp(xr.viol[0].path, "root"));
    CHECK(xr.viol[0].open_mask == (HS_EXACT_OPEN_Y | HS_EXACT_OPEN_Z) &&
          xr.viol[0].pinned[0] == 0.5f);
    /* Split by the other side's leaves only in part: below holds the part
     * y < 0.5, above the part y > 0.5 (pointwise covered, but neither side
     * alone covers it: the rule of kd_exact.h calls that lost). */
    hand_scene(&f);
    c = hand_split(&f, f.t.root, 0, 0.5f);
    hs_kd_node *d = hand_split(&f, &c[0], 1, 0.5f);
    hs_kd_node *e = hand_split(&f, &c[1], 1, 0.5f);
    static const uint32_t a0[4] = {0, 1, 2, 3}, a1[2] = {2, 3}, b0[2] = {0, 2}, b1[3] = {1, 2, 4};
    hand_leaf(&f, &d[0], 4, a0);
    hand_leaf(&f, &d[1], 2, a1);
    hand_leaf(&f, &e[0], 2, b0);
    hand_leaf(&f, &e[1], 3, b1);
    CHECK_OK(hs_proof_kd_exact(TA(&f.t), NULL, &xr, &err), &err);
    CHECK(!xr.holds && xr.planar_lost == 1 && xr.missing == 0);
    /* The toucher (3) only below: fine; the straddler (2) missing above: a
     * MISSING in leaf root.1 (interior). */
    static const uint32_t hi4[2] = {0, 4};
    hand_scene(&f);
    c = hand_split(&f, f.t.root, 0, 0.5f);
    hand_leaf(&f, &c[0], 4, lo);
    hand_leaf(&f, &c[1], 2, hi4);
    CHECK_OK(hs_proof_kd_exact(TA(&f.t), NULL, &xr, &err), &err);
    CHECK(!xr.holds && xr.missing == 1 && xr.viol[0].prim == 2 &&
          !strcmp(xr.viol[0].path, "root.1"));
    CHECK(xr.viol[0].open_mask == HS_EXACT_OPEN_ALL);
    /* The floor (a root face, y = 0) missing above: MISSING in a pinned
     * cell (y = 0), though it meets no voxel's interior. */
    static const uint32_t hi5[2] = {2, 4};
    hand_scene(&f);
    c = hand_split(&f, f.t.root, 0, 0.5f);
    hand_leaf(&f, &c[0], 4, lo);
    hand_leaf(&f, &c[1], 2, hi5);
    CHECK_OK(hs_proof_kd_exact(TA(&f.t), NULL, &xr, &err), &err);
    CHECK(!xr.holds && xr.missing == 1 && xr.viol[0].prim == 0);
    CHECK(xr.viol[0].open_mask == (HS_EXACT_OPEN_X | HS_EXACT_OPEN_Z) &&
          xr.viol[0].pinned[1] == 0.0f);
    /* A split plane on the voxel boundary (broken tree) does not crash. */
    hand_scene(&f);
    c = hand_split(&f, f.t.root, 1, 0.0f);
    static const uint32_t all[5] = {0, 1, 2, 3, 4};
    hand_leaf(&f, &c[0], 1, all);
    hand_leaf(&f, &c[1], 5, all);
    CHECK_OK(hs_proof_kd_exact(TA(&f.t), NULL, &xr, &err), &err);
    CHECK(xr.holds);
    /* A primitive outside the root voxel. */
    hand_scene(&f);
    f.t.bounds.hi.x = 0.95f;
    hand_leaf(&f, f.t.root, 5, all);
    CHECK_OK(hs_proof_kd_exact(TA(&f.t), NULL, &xr, &err), &err);
    CHECK(!xr.holds && xr.outside == 2);
}

/* The ray judge catches deliberately wrong results. */
static void wrong_hits(void) {
    tree_fx f;
    hs_err err;
    CHECK_MSG(fx_build(&f, "courtyard", 10000, HS_KD_HIER_SCAN, 0, &err), "%s", err.msg);
    hs_exact_oracle *o;
    CHECK_OK(hs_exact_oracle_new(f.h, &o, &err), &err);
    const hs_view *v = hs_scene_find_view(f.s, "near");
    hs_camera cam;
    CHECK_OK(hs_camera_init(&cam, v, 64, 48, &err), &err);
    int tested = 0, sky = 0;
    for (uint32_t y = 0; y < 48; y += 3)
        for (uint32_t x = 0; x < 64; x += 3) {
            hs_ray r = hs_camera_ray(&cam, x, y);
            hs_hit fh;
            int fhit = hs_kd_intersect(f.t, &r, &fh, NULL);
            hs_kdr_judgement j;
            CHECK_OK(hs_proof_ray_judge(o, f.h, &r, fhit, &fh, 0, &j, &err), &err);
            CHECK(j.verdict < HS_KDR_WRONG_PRIM);
            if (!fhit && j.verdict == HS_KDR_AGREE) {
                /* A hit invented in the sky. */
                hs_hit w = {10.0f, 0.3f, 0.3f, 0, 0};
                CHECK_OK(hs_proof_ray_judge(o, f.h, &r, 1, &w, 0, &j, &err), &err);
                CHECK(j.verdict == HS_KDR_FALSE_HIT);
                sky++;
                continue;
            }
            /* Clear cases only: a well-conditioned hit away from edges. */
            if (!fhit || j.verdict != HS_KDR_AGREE || j.exact_t < 1e-3 || j.nties != 1 ||
                j.t_tol > 1e-3 * j.exact_t || j.exact_edge_dist < 100 * j.delta)
                continue;
            tested++;
            /* Missed. */
            CHECK_OK(hs_proof_ray_judge(o, f.h, &r, 0, NULL, 0, &j, &err), &err);
            CHECK(j.verdict == HS_KDR_MISSED);
            /* The right primitive at a wrong t. */
            hs_hit w = fh;
            w.t = fh.t * 1.01f;
            CHECK_OK(hs_proof_ray_judge(o, f.h, &r, 1, &w, 0, &j, &err), &err);
            CHECK(j.verdict == HS_KDR_T_ERROR);
            /* A primitive far from the ray. */
            w = fh;
            w.prim = (fh.prim + f.h->ntris / 2) % f.h->ntris;
            CHECK_OK(hs_proof_ray_judge(o, f.h, &r, 1, &w, 0, &j, &err), &err);
            CHECK_MSG(j.verdict == HS_KDR_WRONG_PRIM, "verdict %s", hs_kdr_verdict_name(j.verdict));
            /* An invalid index. */
            w.prim = f.h->ntris;
            CHECK_OK(hs_proof_ray_judge(o, f.h, &r, 1, &w, 0, &j, &err), &err);
            CHECK(j.verdict == HS_KDR_WRONG_PRIM);
        }
    printf("  %d hits and %d sky rays made wrong on purpose: all caught\n", tested, sky);
    CHECK(tested > 100);
    CHECK(hs_proof_ray_judge(NULL, f.h, NULL, 0, NULL, 0, &(hs_kdr_judgement){0}, &err) ==
          HS_ERR_INPUT);
    hs_exact_oracle_free(o);
    fx_free(&f);
}

static void bad_input(void) {
    hs_err err;
    hs_kd_exact_report xr;
    hs_kd_rays_report rr;
    CHECK(hs_proof_kd_exact(NULL, NULL, &xr, &err) == HS_ERR_INPUT);
    CHECK(hs_proof_kd_rays(NULL, NULL, &rr, &err) == HS_ERR_INPUT);
    hand f;
    hand_scene(&f);
    static const uint32_t all[5] = {0, 1, 2, 3, 4};
    hand_leaf(&f, f.t.root, 5, all);
    f.nodes[0].kind = 9;
    CHECK(hs_proof_kd_exact(TA(&f.t), NULL, &xr, &err) == HS_ERR_INPUT);
    CHECK(strstr(err.msg, "root") != NULL);
    f.nodes[0].kind = HS_KD_LEAF;
    hs_view v;
    memset(&v, 0, sizeof v);
    v.name = (char *)"bad";
    v.fov_y = 45; /* eye == target */
    hs_kd_rays_opts ro;
    memset(&ro, 0, sizeof ro);
    ro.view = &v;
    ro.rays = 10;
    CHECK(hs_proof_kd_rays(TA(&f.t), &ro, &rr, &err) == HS_ERR_INPUT);
    /* A hierarchy without triangles: random rays have nothing to aim at. */
    hand e;
    hand_init(&e, NULL, 0);
    hand_leaf(&e, e.t.root, 0, all);
    ro.view = NULL;
    CHECK(hs_proof_kd_rays(TA(&e.t), &ro, &rr, &err) == HS_ERR_INPUT);
    CHECK_OK(hs_proof_kd_exact(TA(&e.t), NULL, &xr, &err), &err);
    CHECK(xr.holds && xr.leaves == 1);
    /* Good small tree, good report. */
    CHECK_OK(hs_proof_kd_exact(TA(&f.t), NULL, &xr, &err), &err);
    CHECK(xr.holds);
    ro.rays = 50;
    CHECK_OK(hs_proof_kd_rays(TA(&f.t), &ro, &rr, &err), &err);
    CHECK(rr.holds && rr.rays == 50);
}

/* The check verb, once cli/main.c registers it (skipped before). */
static int run_cli(const char *args, char *out, size_t cap) {
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s %s 2>&1", HS_HIERSAH_EXE, args);
    FILE *p = popen(cmd, "r");
    if (!p) return -1;
    size_t n = fread(out, 1, cap - 1, p);
    out[n] = 0;
    int st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void cli_check(void) {
    static char out[1 << 16];
    int st = run_cli("check --help", out, sizeof out);
    if (st == 2 && strstr(out, "unknown verb")) {
        printf("  the check verb is not registered in cli/main.c: skipped\n");
        exit(77);
    }
    CHECK(st == 0 && strstr(out, "usage: hiersah check kd"));
    CHECK(run_cli("check kd --family courtyard --n 5000 --kd sort-clip --rays 200", out,
                  sizeof out) == 0);
    CHECK(strstr(out,
                 "every leaf references exactly the primitives meeting its voxel (exact, CGAL)"));
    CHECK(strstr(out, "first hits equal the exact oracle") && strstr(out, "both claims hold"));
    CHECK(run_cli("check kd --family hard --n 5000 --lazy --rays 100 --json", out, sizeof out) ==
          0);
    CHECK(out[0] == '{' && strstr(out, "\"holds\":true") && strstr(out, "\"lazy\":1"));
    /* The triangle test decides hit and miss exactly and orders hits by
     * their double t (builders/ray.h): on hard (slivers, zero-area
     * triangles, duplicates, 1e7 offsets) no ray is left excused, so even
     * --max-excused 0 holds (before the exact test: 52% excused). */
    CHECK(strstr(out, "\"excused_fraction\":") && strstr(out, "\"excused\":0,"));
    CHECK(run_cli("check kd --family hard --n 5000 --lazy --rays 100 --max-excused 0", out,
                  sizeof out) == 0);
    CHECK(!strstr(out, "OVER: the ray claim is not shown") && strstr(out, "both claims hold"));
    CHECK(run_cli("check kd --family hard --max-excused 2", out, sizeof out) == 2);
    CHECK(run_cli("check kd --family nope", out, sizeof out) == 2);
    CHECK(run_cli("check kd --family courtyard --rays x", out, sizeof out) == 2);
    CHECK(run_cli("check bvh --family courtyard", out, sizeof out) == 2);
    CHECK(run_cli("check", out, sizeof out) == 2);
    CHECK(run_cli("check kd /nonexistent.glb", out, sizeof out) == 2);
}

HS_TEST_MAIN(HS_CASE(tri_box_touching), HS_CASE(degenerate_and_flat), HS_CASE(lattice_touching),
             HS_CASE(random_vs_cgal), HS_CASE(clip_bounds), HS_CASE(ray_oracle_cases),
             HS_CASE(ray_oracle_vs_brute), HS_CASE(courtyard_sort_clip),
             HS_CASE(courtyard_hier_scan), HS_CASE(hard_sort_clip), HS_CASE(hard_hier_scan),
             HS_CASE(clip_bounds_walls), HS_CASE(city_sort_clip), HS_CASE(lazy_built_part),
             HS_CASE(broken_tree), HS_CASE(hand_planar), HS_CASE(wrong_hits), HS_CASE(bad_input),
             HS_CASE(cli_check))
