/* scenes/gen_hard.c: the numerically adversarial family.
 *
 * Seven parts under the root, each a share of n, each made exactly:
 *   floor      a tiled floor, every vertex exactly at y = 0        20%
 *   walls      axis-aligned walls at x = 0, x = 40 and z = 0, with a
 *              second, differently tiled wall coplanar with x = 0     10%
 *   slivers    triangles of aspect 1e-6 (some round to zero area)    10%
 *   zero-area  exactly collinear (axis and dyadic diagonal lines),
 *              fully coincident and two-coincident vertices           10%
 *   duplicates the same triangles repeated: same indices, separate
 *              vertices, reversed winding, and one mesh instanced
 *              twice under identical matrices                         10%
 *   fans       discs of up to 4096 triangles sharing one vertex        15%
 *   offsets    small objects under node translations of 1e6 to 1e7
 *              (float spacing there is 0.06 to 1 m), and one mesh
 *              whose float vertices already sit at 5e6                the rest
 * Everything but the offsets lies in [0, 40] x [0, 10] x [0, 40]. All
 * coordinates are finite. No mesh holds more than 4096 triangles (parts are
 * split into meshes of at most that), so F_I stays bounded. Y is up. */
#include "gen_internal.h"

#include <math.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define HARD_W 40.0
#define CHUNK 4096u /* triangles per mesh at most: no mesh grows with n */

/* A filler of exactly ntris triangles on (o, u, v), split along v into
 * bands of at most CHUNK triangles, each its own mesh. */
static void chunked_filler(hs__gen *g, uint32_t parent, const char *name, const double o[3],
                           const double u[3], const double v[3], uint64_t ntris) {
    uint64_t k = (ntris + CHUNK - 1) / CHUNK;
    for (uint64_t j = 0; j < k && HS__GEN_OK(g); j++) {
        double oj[3], vj[3];
        for (int q = 0; q < 3; q++) {
            oj[q] = o[q] + v[q] * (double)j / (double)k;
            vj[q] = v[q] / (double)k;
        }
        hs__gen_filler(g, parent, name, oj, u, vj, ntris / k + (j < ntris % k));
    }
}

/* Commits b as a mesh under parent when it holds CHUNK triangles (or at
 * the end, force). */
static void flush(hs__gen *g, hs__mb *b, uint32_t parent, const char *name, int force) {
    if (!b->nt || (!force && b->nt < CHUNK)) return;
    uint32_t m = hs__mb_commit(g, b, name);
    hs__gen_node(g, parent, name, NULL, m);
}

static uint32_t part(hs__gen *g, const char *name) {
    return hs__gen_node(g, g->root, name, NULL, HS_NONE);
}

static void floor_part(hs__gen *g, uint64_t budget) {
    uint32_t nd = part(g, "floor");
    double o[3] = {0, 0, 0}, u[3] = {HARD_W, 0, 0}, v[3] = {0, 0, HARD_W};
    chunked_filler(g, nd, "floor/tiles", o, u, v, budget);
}

static void walls_part(hs__gen *g, uint64_t budget) {
    uint32_t nd = part(g, "walls");
    uint64_t a = budget / 2, b = budget / 4, c = budget - a - b;
    double o0[3] = {0, 0, 0}, uz[3] = {0, 0, HARD_W}, vy[3] = {0, 10, 0};
    chunked_filler(g, nd, "walls/x0", o0, uz, vy, a);
    /* Coplanar with x = 0, overlapping it, tiled differently. */
    double o1[3] = {0, 2.5, 5}, uz1[3] = {0, 0, 20}, vy1[3] = {0, 5, 0};
    chunked_filler(g, nd, "walls/x0-overlay", o1, uz1, vy1, b);
    uint64_t c1 = c / 2;
    double o2[3] = {0, 0, 0}, ux[3] = {HARD_W, 0, 0};
    chunked_filler(g, nd, "walls/z0", o2, ux, vy, c1);
    double o3[3] = {HARD_W, 0, 0};
    chunked_filler(g, nd, "walls/x40", o3, uz, vy, c - c1);
}

static void unit_dir(hs_rng *r, double d[3]) {
    double s;
    do {
        for (int k = 0; k < 3; k++) d[k] = hs_rng_range(r, -1, 1);
        s = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    } while (s > 1 || s < 1e-6);
    s = sqrt(s);
    for (int k = 0; k < 3; k++) d[k] /= s;
}

static void slivers_part(hs__gen *g, uint64_t budget) {
    uint32_t nd = part(g, "slivers");
    hs__mb b;
    hs__mb_init(&b);
    for (uint64_t i = 0; i < budget && HS__GEN_OK(g); i++) {
        flush(g, &b, nd, "slivers", 0);
        double p[3]; /* one draw per statement: initializers are unsequenced */
        p[0] = hs_rng_range(&g->rng, 1, HARD_W - 1);
        p[1] = hs_rng_range(&g->rng, 0.5, 9);
        p[2] = hs_rng_range(&g->rng, 1, HARD_W - 1);
        double d[3], e[3], t[3];
        if (i % 4 == 0) {
            /* Axis-aligned sliver: long along one axis, thin along another. */
            int ax = (int)(i / 4 % 3);
            memset(d, 0, sizeof d);
            memset(e, 0, sizeof e);
            d[ax] = 1;
            e[(ax + 1) % 3] = 1;
        } else {
            unit_dir(&g->rng, d);
            unit_dir(&g->rng, t);
            /* e = normalised component of t orthogonal to d. */
            double dt = d[0] * t[0] + d[1] * t[1] + d[2] * t[2];
            for (int k = 0; k < 3; k++) e[k] = t[k] - dt * d[k];
            double l = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
            if (l < 1e-9) {
                e[0] = -d[1];
                e[1] = d[0];
                e[2] = 0;
                l = sqrt(e[0] * e[0] + e[1] * e[1]);
                if (l < 1e-9) {
                    e[0] = 1;
                    e[1] = 0;
                    l = 1;
                }
            }
            for (int k = 0; k < 3; k++) e[k] /= l;
        }
        double L = hs_rng_range(&g->rng, 0.5, 4), h = L * 1e-6;
        uint32_t a = hs__mb_v(&b, p[0], p[1], p[2]);
        uint32_t c = hs__mb_v(&b, p[0] + L * d[0], p[1] + L * d[1], p[2] + L * d[2]);
        uint32_t m = hs__mb_v(&b, p[0] + 0.5 * L * d[0] + h * e[0],
                              p[1] + 0.5 * L * d[1] + h * e[1], p[2] + 0.5 * L * d[2] + h * e[2]);
        hs__mb_t(&b, a, c, m);
    }
    flush(g, &b, nd, "slivers", 1);
}

static void zero_area_part(hs__gen *g, uint64_t budget) {
    uint32_t nd = part(g, "zero-area");
    hs__mb b;
    hs__mb_init(&b);
    for (uint64_t i = 0; i < budget && HS__GEN_OK(g); i++) {
        flush(g, &b, nd, "zero-area", 0);
        /* Dyadic coordinates (multiples of 1/8 below 64): exact in float, so
         * collinear stays collinear and the area is exactly zero. */
        double p[3]; /* one draw per statement: initializers are unsequenced */
        p[0] = hs_rng_below(&g->rng, 300) / 8.0 + 1;
        p[1] = hs_rng_below(&g->rng, 60) / 8.0 + 0.5;
        p[2] = hs_rng_below(&g->rng, 300) / 8.0 + 1;
        double s1 = (1 + hs_rng_below(&g->rng, 16)) / 8.0,
               s2 = (1 + hs_rng_below(&g->rng, 16)) / 8.0;
        uint32_t a, c, d;
        switch (i % 5) {
        case 0: /* collinear along an axis */
        case 1: {
            int ax = (int)(i / 5 % 3);
            double q[3], r[3];
            memcpy(q, p, sizeof q);
            memcpy(r, p, sizeof r);
            q[ax] += s1;
            r[ax] += s1 + s2;
            a = hs__mb_v(&b, p[0], p[1], p[2]);
            c = hs__mb_v(&b, r[0], r[1], r[2]); /* middle vertex last */
            d = hs__mb_v(&b, q[0], q[1], q[2]);
            break;
        }
        case 2: /* collinear along the dyadic diagonal (1, 1, 1)/8 */
            a = hs__mb_v(&b, p[0], p[1], p[2]);
            c = hs__mb_v(&b, p[0] + s1, p[1] + s1, p[2] + s1);
            d = hs__mb_v(&b, p[0] + s1 + s2, p[1] + s1 + s2, p[2] + s1 + s2);
            break;
        case 3: /* all three vertices coincident (separate vertices) */
            a = hs__mb_v(&b, p[0], p[1], p[2]);
            c = hs__mb_v(&b, p[0], p[1], p[2]);
            d = hs__mb_v(&b, p[0], p[1], p[2]);
            break;
        default: /* two coincident, and one index used twice */
            a = hs__mb_v(&b, p[0], p[1], p[2]);
            c = hs__mb_v(&b, p[0] + s1, p[1], p[2] + s2);
            d = a;
            break;
        }
        hs__mb_t(&b, a, c, d);
    }
    flush(g, &b, nd, "zero-area", 1);
}

static void random_tri(hs__gen *g, hs__mb *b, uint32_t v[3]) {
    double p[3]; /* one draw per statement: initializers are unsequenced */
    p[0] = hs_rng_range(&g->rng, 2, HARD_W - 2);
    p[1] = hs_rng_range(&g->rng, 1, 8);
    p[2] = hs_rng_range(&g->rng, 2, HARD_W - 2);
    for (int k = 0; k < 3; k++) {
        /* One draw per statement (argument order is unspecified): z, y, x. */
        double dz = hs_rng_range(&g->rng, -0.6, 0.6);
        double dy = hs_rng_range(&g->rng, -0.6, 0.6);
        double dx = hs_rng_range(&g->rng, -0.6, 0.6);
        v[k] = hs__mb_v(b, p[0] + dx, p[1] + dy, p[2] + dz);
    }
}

static void duplicates_part(hs__gen *g, uint64_t budget) {
    uint32_t nd = part(g, "duplicates");
    hs__mb b;
    hs__mb_init(&b);
    for (uint64_t left = budget; left && HS__GEN_OK(g);) {
        uint64_t c = left < CHUNK ? left : CHUNK;
        left -= c;
        uint64_t d1 = c / 4, d2 = c - 2 * d1;
        /* d1: pairs that repeat the same three indices. */
        for (uint64_t i = 0; i < d1 && !b.oom; i += 2) {
            uint32_t v[3];
            random_tri(g, &b, v);
            hs__mb_t(&b, v[0], v[1], v[2]);
            if (i + 1 < d1) hs__mb_t(&b, v[0], v[1], v[2]);
        }
        if (d1) {
            uint32_t m1 = hs__mb_commit(g, &b, "duplicates/same-index");
            /* Instanced twice under identical matrices: duplicates across
             * nodes. */
            double m[16];
            hs__mat_t(m, 0.25, 0, 0.25);
            hs__gen_node(g, nd, "duplicates/a", m, m1);
            hs__gen_node(g, nd, "duplicates/b", m, m1);
        }
        /* d2: copies with separate vertices, half with reversed winding. */
        for (uint64_t i = 0; i < d2 && !b.oom; i += 2) {
            uint32_t v[3];
            random_tri(g, &b, v);
            if (b.oom) break;
            hs__mb_t(&b, v[0], v[1], v[2]);
            if (i + 1 < d2) {
                const float *p0 = &b.pos[3 * (size_t)v[0]], *p1 = &b.pos[3 * (size_t)v[1]],
                            *p2 = &b.pos[3 * (size_t)v[2]];
                float q[9] = {p0[0], p0[1], p0[2], p1[0], p1[1], p1[2], p2[0], p2[1], p2[2]};
                uint32_t w0 = hs__mb_v(&b, q[0], q[1], q[2]), w1 = hs__mb_v(&b, q[3], q[4], q[5]),
                         w2 = hs__mb_v(&b, q[6], q[7], q[8]);
                if ((i / 2) % 2)
                    hs__mb_t(&b, w1, w0, w2);
                else
                    hs__mb_t(&b, w0, w1, w2);
            }
        }
        uint32_t m2 = hs__mb_commit(g, &b, "duplicates/copies");
        hs__gen_node(g, nd, "duplicates/c", NULL, m2);
    }
}

static void fans_part(hs__gen *g, uint64_t budget) {
    uint32_t nd = part(g, "fans");
    hs__mb b;
    hs__mb_init(&b);
    uint64_t left = budget, f = 0;
    while (left && HS__GEN_OK(g)) {
        uint64_t k = 512u << (f % 4); /* 512 .. 4096 */
        if (k > left) k = left;
        double c[3]; /* one draw per statement: initializers are unsequenced */
        c[0] = hs_rng_range(&g->rng, 6, HARD_W - 6);
        c[1] = hs_rng_range(&g->rng, 1, 9);
        c[2] = hs_rng_range(&g->rng, 6, HARD_W - 6);
        double r = hs_rng_range(&g->rng, 1, 4);
        /* Fan plane: horizontal (exactly y = const), vertical, or tilted. */
        double e1[3] = {1, 0, 0}, e2[3] = {0, 0, 1};
        if (f % 3 == 1) {
            e2[0] = 0;
            e2[1] = 1;
            e2[2] = 0;
        } else if (f % 3 == 2) {
            unit_dir(&g->rng, e1);
            double t[3];
            unit_dir(&g->rng, t);
            e2[0] = e1[1] * t[2] - e1[2] * t[1];
            e2[1] = e1[2] * t[0] - e1[0] * t[2];
            e2[2] = e1[0] * t[1] - e1[1] * t[0];
            double l = sqrt(e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2]);
            if (l < 1e-6) {
                e2[0] = 0;
                e2[1] = 1;
                e2[2] = 0;
                l = 1;
            }
            for (int q = 0; q < 3; q++) e2[q] /= l;
        }
        uint32_t centre = hs__mb_v(&b, c[0], c[1], c[2]);
        uint32_t first = b.nv;
        /* A full disc needs k rim vertices for k triangles. */
        for (uint64_t i = 0; i < k; i++) {
            double a = 2 * M_PI * (double)i / (double)k, ca = cos(a) * r, sa = sin(a) * r;
            hs__mb_v(&b, c[0] + ca * e1[0] + sa * e2[0], c[1] + ca * e1[1] + sa * e2[1],
                     c[2] + ca * e1[2] + sa * e2[2]);
        }
        for (uint64_t i = 0; i < k; i++)
            hs__mb_t(&b, centre, first + (uint32_t)i, first + (uint32_t)((i + 1) % k));
        left -= k;
        f++;
        uint32_t me = hs__mb_commit(g, &b, "fan"); /* one mesh per fan */
        hs__gen_node(g, nd, NULL, NULL, me);
    }
}

static void offsets_part(hs__gen *g, uint64_t budget) {
    uint32_t nd = part(g, "offsets");
    hs__mb b;
    hs__mb_init(&b);
    hs__mb_box(&b, -20, 0, -20, 20, 30, 20);
    uint32_t box = hs__mb_commit(g, &b, "offsets/block");
    double c[3] = {0, 5, 0}, r[3] = {5, 5, 5};
    hs__mb_sphere(&b, c, r, 8, 16);
    uint32_t sph = hs__mb_commit(g, &b, "offsets/ball");
    double c2[3] = {0, 0.5, 0}, r2[3] = {0.5, 0.5, 0.5};
    hs__mb_sphere(&b, c2, r2, 6, 10);
    uint32_t tiny = hs__mb_commit(g, &b, "offsets/pebble"); /* sub-ulp at 1e7 */
    if (!HS__GEN_OK(g)) return;
    const uint32_t mt[3] = {HS__BOX_TRIS, hs__sphere_tris(8, 16), hs__sphere_tris(6, 10)};
    const uint32_t ms[3] = {box, sph, tiny};
    /* A quarter of the budget: one mesh whose float vertices sit at 5e6. */
    uint64_t baked = budget / 4, left = budget - baked;
    uint64_t i = 0;
    uint32_t grp = HS_NONE; /* objects in groups of 256: bounded fanout */
    while (left >= HS__BOX_TRIS && HS__GEN_OK(g)) {
        if (i % 256 == 0) grp = hs__gen_node(g, nd, NULL, NULL, HS_NONE);
        uint32_t k = (uint32_t)(i % 3);
        if (mt[k] > left) k = 0;
        double dir[3];
        double mag = pow(10.0, hs_rng_range(&g->rng, 6, 7));
        if (i % 5 == 0) {
            /* Exactly along an axis, either sign. */
            memset(dir, 0, sizeof dir);
            dir[(i / 5) % 3] = (i / 15) % 2 ? -1 : 1;
        } else {
            unit_dir(&g->rng, dir);
        }
        double m[16];
        hs__mat_try(m, mag * dir[0], mag * dir[1], mag * dir[2], hs_rng_range(&g->rng, 0, 2 * M_PI),
                    1);
        hs__gen_node(g, grp, NULL, m, ms[k]);
        left -= mt[k];
        i++;
    }
    baked += left;
    double o[3] = {5e6, 1e6, -3e6}, u[3] = {200, 0, 0}, v[3] = {0, 37.5, 100};
    chunked_filler(g, nd, "offsets/baked", o, u, v, baked);
}

hs_status hs__gen_hard(hs__gen *g) {
    uint64_t n = g->n;
    hs__gen_root(g, "hard");
    uint64_t fl = n / 5, wa = n / 10, sl = n / 10, za = n / 10, du = n / 10, fa = n * 3 / 20;
    uint64_t of = n - fl - wa - sl - za - du - fa;
    floor_part(g, fl);
    walls_part(g, wa);
    slivers_part(g, sl);
    zero_area_part(g, za);
    duplicates_part(g, du);
    fans_part(g, fa);
    offsets_part(g, of);
    double up[3] = {0, 1, 0};
    double ne[3] = {9, 2.5, 7}, nt[3] = {0, 1.5, 0};
    hs__gen_view(g, "near", ne, nt, up, 60);
    double fe[3] = {1.6 * HARD_W, 0.9 * HARD_W, -0.7 * HARD_W},
           ft[3] = {0.5 * HARD_W, 2, 0.5 * HARD_W};
    hs__gen_view(g, "far", fe, ft, up, 50);
    return g->st;
}
