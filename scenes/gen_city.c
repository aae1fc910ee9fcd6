/* scenes/gen_city.c: the geo-referenced city.
 *
 * Blocks of 100 m x 100 m (80 m built, 20 m streets) laid out on a grid in
 * latitude and longitude around Austin, Texas (30.2672 N, 97.7431 W, 150 m
 * above the WGS84 ellipsoid), filled from the centre outwards. A block has
 * a ground tile and two to four of four building meshes (slab tower,
 * stepped tower, round tower, low-rise; about 600-2600 triangles) on a 2 x 2
 * grid of lots. Each lot's latitude and longitude go through GeographicLib:
 *   ecef = 0: LocalCartesian east-north-up metres around the centre; a
 *             building's axes are its own local ENU axes expressed in the
 *             centre's frame (so far buildings lean with the Earth's
 *             curvature, as they really do in a tangent-plane frame);
 *   ecef = 1: Geocentric WGS84 metres (coordinates near 6.4e6); a building's
 *             axes are its local ENU axes in ECEF.
 * Both are the same geometry up to the rigid ENU <-> ECEF transform of the
 * centre, views included. Node matrices carry the offsets in double; mesh
 * vertices are local (within 150 m), so only the world-space float
 * triangles see the huge coordinates.
 * Hierarchy: root -> districts (4 x 4 blocks) -> blocks -> ground and
 * building instances. Meshes are Z-up (ENU). */
#include "gen_internal.h"
#include "geo.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define CITY_LAT 30.2672
#define CITY_LON (-97.7431)
#define CITY_H 150.0
#define BLOCK 100.0
#define LOT 20.0 /* lot centres at +-LOT from the block centre */

/* Y-up helper primitives drawn Z-up: (x, y, z) -> (x, -z, y). */
static void zup(hs__mb *b, double tx, double ty, double tz) {
    double m[16] = {1, 0, 0, 0, 0, 0, 1, 0, 0, -1, 0, 0, tx, ty, tz, 1};
    hs__mb_xf(b, m);
}

/* Bands (one box per floor, proud of the walls) and fins (full-height
 * boxes along each side) on a rectangular tier [-wx, wx] x [-wy, wy]
 * from z0 to z1. */
static void tier(hs__mb *b, double wx, double wy, double z0, double z1, uint32_t floors,
                 uint32_t fx, uint32_t fy) {
    hs__mb_box(b, -wx, -wy, z0, wx, wy, z1);
    double fh = (z1 - z0) / floors;
    for (uint32_t f = 1; f <= floors; f++) {
        double z = z0 + f * fh;
        hs__mb_box(b, -wx - 0.3, -wy - 0.3, z - 0.5, wx + 0.3, wy + 0.3, z);
    }
    for (uint32_t i = 0; i < fx; i++) {
        double x = -wx + 2 * wx * (i + 0.5) / fx;
        hs__mb_box(b, x - 0.2, -wy - 0.6, z0, x + 0.2, -wy, z1);
        hs__mb_box(b, x - 0.2, wy, z0, x + 0.2, wy + 0.6, z1);
    }
    for (uint32_t i = 0; i < fy; i++) {
        double y = -wy + 2 * wy * (i + 0.5) / fy;
        hs__mb_box(b, -wx - 0.6, y - 0.2, z0, -wx, y + 0.2, z1);
        hs__mb_box(b, wx, y - 0.2, z0, wx + 0.6, y + 0.2, z1);
    }
}

static uint32_t slab_tower(hs__gen *g, hs__mb *b) {
    tier(b, 12, 8, 0, 72, 20, 7, 4);
    hs__mb_box(b, -12, -8, 72, 12, -7.5, 73.5); /* parapet */
    hs__mb_box(b, -12, 7.5, 72, 12, 8, 73.5);
    hs__mb_box(b, -12, -8, 72, -11.5, 8, 73.5);
    hs__mb_box(b, 11.5, -8, 72, 12, 8, 73.5);
    hs__mb_box(b, -6, -4, 72, 0, 3, 76); /* plant rooms */
    hs__mb_box(b, 2, -3, 72, 7, 2, 75);
    zup(b, 8, 4, 72);
    hs__mb_cyl(b, 0, 0, 0, 6, 1.2, 16, 1); /* water tank */
    hs__mb_xf(b, NULL);
    return hs__mb_commit(g, b, "city/slab-tower");
}

static uint32_t stepped_tower(hs__gen *g, hs__mb *b) {
    tier(b, 15, 15, 0, 30, 8, 4, 4);
    tier(b, 11, 11, 30, 60, 8, 4, 4);
    tier(b, 7, 7, 60, 84, 7, 3, 3);
    zup(b, 0, 0, 84);
    hs__mb_cone(b, 0, 0, 0, 22, 2.5, 0, 16, 1); /* spire */
    hs__mb_xf(b, NULL);
    return hs__mb_commit(g, b, "city/stepped-tower");
}

static uint32_t round_tower(hs__gen *g, hs__mb *b) {
    zup(b, 0, 0, 0);
    hs__mb_cyl(b, 0, 0, 0, 90, 12, 48, 1);
    for (int f = 1; f <= 25; f++) hs__mb_cyl(b, 0, 0, 3.6 * f - 0.4, 3.6 * f, 12.4, 48, 0);
    hs__mb_cone(b, 0, 0, 90, 96, 12, 6, 48, 1); /* crown */
    hs__mb_xf(b, NULL);
    return hs__mb_commit(g, b, "city/round-tower");
}

static uint32_t low_rise(hs__gen *g, hs__mb *b) {
    const double wx = 18, wy = 14, h = 12;
    hs__mb_box(b, -wx, -wy, 0, wx, wy, h);
    /* Gable roof: a prism along x (2 slopes + 2 gable ends + eaves). */
    uint32_t a = hs__mb_v(b, -wx, -wy, h), c = hs__mb_v(b, wx, -wy, h), d = hs__mb_v(b, wx, wy, h),
             e = hs__mb_v(b, -wx, wy, h), r0 = hs__mb_v(b, -wx, 0, h + 6),
             r1 = hs__mb_v(b, wx, 0, h + 6);
    hs__mb_quad(b, a, c, r1, r0);
    hs__mb_quad(b, d, e, r0, r1);
    hs__mb_t(b, e, a, r0);
    hs__mb_t(b, c, d, r1);
    /* Windows: a frame box per window, 3 floors. */
    for (int f = 0; f < 3; f++) {
        double z = 1.2 + 3.6 * f;
        for (int i = 0; i < 9; i++) {
            double x = -wx + 2 * wx * (i + 0.5) / 9;
            hs__mb_box(b, x - 1.0, -wy - 0.3, z, x + 1.0, -wy, z + 1.8);
            hs__mb_box(b, x - 1.0, wy, z, x + 1.0, wy + 0.3, z + 1.8);
        }
        for (int i = 0; i < 7; i++) {
            double y = -wy + 2 * wy * (i + 0.5) / 7;
            hs__mb_box(b, -wx - 0.3, y - 1.0, z, -wx, y + 1.0, z + 1.8);
            hs__mb_box(b, wx, y - 1.0, z, wx + 0.3, y + 1.0, z + 1.8);
        }
    }
    hs__mb_box(b, -10, -2, h + 2, -8, 0, h + 8); /* chimneys */
    hs__mb_box(b, 8, 0, h + 2, 10, 2, h + 8);
    return hs__mb_commit(g, b, "city/low-rise");
}

typedef struct bk {
    int i, j; /* east, north block index */
} bk;

static int bk_cmp(const void *pa, const void *pb) {
    const bk *a = pa, *b = pb;
    long da = (long)a->i * a->i + (long)a->j * a->j, db = (long)b->i * b->i + (long)b->j * b->j;
    if (da != db) return da < db ? -1 : 1;
    if (a->j != b->j) return a->j < b->j ? -1 : 1;
    return a->i < b->i ? -1 : (a->i > b->i);
}

/* World matrix of a lot: its local ENU axes (rot, row-major, in the target
 * frame) times a yaw about up and a scale, at position p. */
static void lot_matrix(const double rot[9], const double p[3], double yaw, double s, double m[16]) {
    double c = cos(yaw) * s, sn = sin(yaw) * s;
    /* local = Rz(yaw) * s: columns (c, sn, 0), (-sn, c, 0), (0, 0, s). */
    double L[3][3] = {{c, sn, 0}, {-sn, c, 0}, {0, 0, s}}; /* L[col][row] */
    hs_mat_identity(m);
    for (int col = 0; col < 3; col++)
        for (int row = 0; row < 3; row++) {
            double v = 0;
            for (int k = 0; k < 3; k++) v += rot[row * 3 + k] * L[col][k];
            m[col * 4 + row] = v;
        }
    m[12] = p[0];
    m[13] = p[1];
    m[14] = p[2];
}

/* Positions and frames of npts geodetic points in the chosen frame. */
static hs_status place(hs__gen *g, hs_geo_pos origin, size_t npts, const hs_geo_pos *pts,
                       double *pos, double *rot) {
    if (g->p->ecef) {
        for (size_t i = 0; i < npts; i++) {
            hs_status st = hs_geo_to_ecef(pts[i], pos + 3 * i, rot + 9 * i, g->err);
            if (st != HS_OK) return g->st = st;
        }
        return HS_OK;
    }
    hs_status st = hs_geo_to_enu(origin, npts, pts, pos, rot, g->err);
    if (st != HS_OK) g->st = st;
    return st;
}

/* Long (about 150 lines) on purpose: meshes, blocks by distance from the
 * centre, districts, lots through GeographicLib and the views share the
 * centre's frame and one fixed order of random draws, which the scene
 * hashes the tests pin depend on; one function keeps it in plain sight. */
hs_status hs__gen_city(hs__gen *g) {
    uint64_t n = g->n;
    hs__gen_root(g, g->p->ecef ? "city-ecef" : "city-enu");
    hs_geo_pos origin = {CITY_LAT, CITY_LON, CITY_H};
    double per_lat, per_lon;
    hs_status st = hs_geo_metres_per_degree(origin, &per_lat, &per_lon, g->err);
    if (st != HS_OK) return g->st = st;

    hs__mb b;
    hs__mb_init(&b);
    uint32_t mesh[4], mt[4];
    mesh[0] = slab_tower(g, &b);
    mesh[1] = stepped_tower(g, &b);
    mesh[2] = round_tower(g, &b);
    mesh[3] = low_rise(g, &b);
    for (int k = 0; k < 4; k++) mt[k] = HS__GEN_OK(g) ? g->s->meshes[mesh[k]].ntris : 0;
    /* Ground tile: the block and half of each street around it. */
    double go[3] = {-0.5 * BLOCK, -0.5 * BLOCK, 0}, gu[3] = {BLOCK, 0, 0}, gv[3] = {0, BLOCK, 0};
    hs__mb_panel(&b, go, gu, gv, 4, 4);
    uint32_t ground = hs__mb_commit(g, &b, "city/ground");
    if (!HS__GEN_OK(g)) return g->st;
    const uint64_t gt = 32;
    uint32_t tmin = mt[0];
    for (int k = 1; k < 4; k++)
        if (mt[k] < tmin) tmin = mt[k];

    /* Blocks in order of distance from the centre. */
    double per_block = gt + 3.0 * (mt[0] + mt[1] + mt[2] + mt[3]) / 4.0;
    uint64_t est = (uint64_t)(n / per_block) + 2, side = 1;
    while (side * side < est) side++;
    side += 2;
    bk *order = hs_trymalloc(sizeof(bk) * side * side);
    if (!order) return hs__gen_fail(g, HS_ERR_NOMEM, "out of memory");
    for (uint64_t k = 0; k < side * side; k++) {
        order[k].i = (int)(k % side) - (int)(side / 2);
        order[k].j = (int)(k / side) - (int)(side / 2);
    }
    qsort(order, side * side, sizeof(bk), bk_cmp);

    /* Frame of the centre: views and "up" are converted with it. */
    double o_ecef[3], o_rot[9];
    st = hs_geo_to_ecef(origin, o_ecef, o_rot, g->err);
    if (st != HS_OK) {
        hs_free(order);
        return g->st = st;
    }

    uint64_t left = n;
    int reach = 0; /* the farthest block used, in blocks (Chebyshev) */
    const int half = (int)(side / 2);
    const uint64_t dside = side / 4 + 2;
    uint32_t *districts = hs_trymalloc(sizeof(uint32_t) * dside * dside);
    if (!districts) {
        hs_free(order);
        return hs__gen_fail(g, HS_ERR_NOMEM, "out of memory");
    }
    for (uint64_t k = 0; k < dside * dside; k++) districts[k] = HS_NONE;
    char name[64];
    for (uint64_t k = 0; k < side * side && left >= gt + tmin && HS__GEN_OK(g); k++) {
        bk q = order[k];
        if (abs(q.i) > reach) reach = abs(q.i);
        if (abs(q.j) > reach) reach = abs(q.j);
        /* District: 4 x 4 blocks, counted from the south-west corner. */
        int di = (q.i + half) / 4, dj = (q.j + half) / 4;
        uint64_t dkey = (uint64_t)dj * dside + (uint64_t)di;
        if (districts[dkey] == HS_NONE) {
            snprintf(name, sizeof name, "district%d_%d", di, dj);
            districts[dkey] = hs__gen_node(g, g->root, name, NULL, HS_NONE);
        }
        snprintf(name, sizeof name, "block%d_%d", q.i, q.j);
        uint32_t blk = hs__gen_node(g, districts[dkey], name, NULL, HS_NONE);
        /* Block centre and the four lots, as latitude/longitude. */
        hs_geo_pos pts[5];
        double ce = BLOCK * q.i, cn = BLOCK * q.j;
        for (int l = 0; l < 5; l++) {
            double e = ce, nn = cn;
            if (l) {
                e += (l & 1) ? LOT : -LOT;
                nn += (l & 2) ? LOT : -LOT;
            }
            pts[l].lat = CITY_LAT + nn / per_lat;
            pts[l].lon = CITY_LON + e / per_lon;
            pts[l].h = CITY_H;
        }
        double pos[15], rot[45], m[16];
        if (place(g, origin, 5, pts, pos, rot) != HS_OK) break;
        lot_matrix(rot, pos, 0, 1, m);
        hs__gen_node(g, blk, NULL, m, ground);
        left -= gt;
        uint32_t want = 2 + hs_rng_below(&g->rng, 3);
        uint32_t lots[4] = {0, 1, 2, 3};
        for (int l = 3; l > 0; l--) {
            uint32_t r = hs_rng_below(&g->rng, (uint32_t)l + 1), x = lots[l];
            lots[l] = lots[r];
            lots[r] = x;
        }
        for (uint32_t w = 0; w < want && left >= tmin && HS__GEN_OK(g); w++) {
            uint32_t t = hs_rng_below(&g->rng, 4);
            while (mt[t] > left) t = (t + 1) % 4;
            double yaw = 0.5 * M_PI * hs_rng_below(&g->rng, 4);
            double sc = hs_rng_range(&g->rng, 0.85, 1.15);
            uint32_t l = 1 + lots[w];
            lot_matrix(rot + 9 * l, pos + 3 * l, yaw, sc, m);
            hs__gen_node(g, blk, NULL, m, mesh[t]);
            left -= mt[t];
        }
        if (left < gt + tmin && left) {
            /* Paving in the last block's street corner holds the rest. */
            double fo[3] = {0.40 * BLOCK, 0.40 * BLOCK, 0.05};
            double fu[3] = {0.08 * BLOCK, 0, 0}, fv[3] = {0, 0.08 * BLOCK, 0};
            lot_matrix(rot, pos, 0, 1, m);
            uint32_t fnode = hs__gen_node(g, blk, "paving", m, HS_NONE);
            hs__gen_filler(g, fnode, "paving", fo, fu, fv, left);
            left = 0;
        }
    }
    hs_free(order);
    hs_free(districts);
    if (HS__GEN_OK(g) && left)
        return hs__gen_fail(g, HS_ERR_INTERNAL, "city: %llu triangles left over",
                            (unsigned long long)left);

    /* Views in ENU, converted with the centre's frame for ECEF. Near: in
     * the street east of the centre block, looking north; far: aerial from
     * the south-west. */
    double ne[3] = {0.5 * BLOCK, -0.4 * BLOCK, 1.7}, nt[3] = {0.45 * BLOCK, 2.5 * BLOCK, 12};
    /* The far view frames the blocks actually built. */
    double fr = (reach + 1.0) / 8.0;
    double fe[3] = {-6.5 * BLOCK * fr, -7.5 * BLOCK * fr, 4.5 * BLOCK * fr}, ft[3] = {0, 0, 0};
    double up[3] = {0, 0, 1};
    if (g->p->ecef) {
        double *pts[4] = {ne, nt, fe, ft};
        for (int k = 0; k < 4; k++) {
            double v[3];
            for (int r = 0; r < 3; r++)
                v[r] = o_ecef[r] + o_rot[r * 3 + 0] * pts[k][0] + o_rot[r * 3 + 1] * pts[k][1] +
                       o_rot[r * 3 + 2] * pts[k][2];
            memcpy(pts[k], v, sizeof v);
        }
        for (int r = 0; r < 3; r++) up[r] = o_rot[r * 3 + 2];
    }
    memcpy(g->up, up, sizeof up);
    hs__gen_view(g, "near", ne, nt, up, 60);
    hs__gen_view(g, "far", fe, ft, up, 50);
    return g->st;
}

hs_status hs_gen_city_frame(double o_ecef[3], double rot[9], hs_err *err) {
    hs_geo_pos origin = {CITY_LAT, CITY_LON, CITY_H};
    return hs_geo_to_ecef(origin, o_ecef, rot, err);
}
