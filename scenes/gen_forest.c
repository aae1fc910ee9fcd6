/* scenes/gen_forest.c: the forest family: thousands of instances of four
 * tree meshes (two conifers, a broadleaf, a bush; 48-104 triangles) on a
 * rolling heightfield terrain (about a tenth of n, in tiles of up to 2048
 * triangles), grouped by square tiles: root -> terrain -> rows -> tiles;
 * root -> trees -> rows -> tiles -> tree instances (at most 64 x 64 tiles).
 * The terrain grows with n so that tree density stays about one per 25 m^2;
 * no mesh grows with n. Y is up. */
#include "gen_internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

typedef struct terrain {
    uint32_t G; /* cells per side */
    double S;   /* side in metres */
    double *h;  /* (G+1)^2 heights, row j (z) major */
} terrain;

/* Height of the terrain mesh (not of the smooth function) at (x, z), on
 * the same diagonal split as hs__mb_panel's quads. */
static double terrain_at(const terrain *t, double x, double z) {
    double cs = t->S / t->G;
    double fx = x / cs, fz = z / cs;
    if (fx < 0) fx = 0;
    if (fz < 0) fz = 0;
    uint32_t i = (uint32_t)fx, j = (uint32_t)fz;
    if (i >= t->G) i = t->G - 1;
    if (j >= t->G) j = t->G - 1;
    double s = fx - i, u = fz - j;
    if (s > 1) s = 1;
    if (u > 1) u = 1;
    uint32_t W = t->G + 1;
    double h00 = t->h[j * W + i], h10 = t->h[j * W + i + 1], h01 = t->h[(j + 1) * W + i],
           h11 = t->h[(j + 1) * W + i + 1];
    if (s >= u) return h00 + s * (h10 - h00) + u * (h11 - h10);
    return h00 + u * (h01 - h00) + s * (h11 - h01);
}

/* Long (about 150 lines) on purpose: the family's random draws happen in
 * one fixed order (tree meshes, terrain, trees, views) and the scene hashes
 * the tests pin depend on that order; one function keeps it in plain
 * sight. */
hs_status hs__gen_forest(hs__gen *g) {
    uint64_t n = g->n;
    hs__gen_root(g, "forest");
    /* Tree meshes. */
    hs__mb b;
    hs__mb_init(&b);
    uint32_t mesh[4], mt[4];
    /* conifer: trunk and three stacked cones */
    hs__mb_cyl(&b, 0, 0, -0.5, 2.0, 0.18, 6, 0);
    for (int k = 0; k < 3; k++)
        hs__mb_cone(&b, 0, 0, 1.5 + 1.6 * k, 4.5 + 1.6 * k, 1.8 - 0.45 * k, 0, 10, 1);
    mt[0] = b.nt;
    mesh[0] = hs__mb_commit(g, &b, "conifer");
    /* broadleaf: trunk and an ellipsoid crown */
    hs__mb_cyl(&b, 0, 0, -0.5, 3.0, 0.25, 6, 0);
    double cc[3] = {0, 4.6, 0}, cr[3] = {2.4, 2.0, 2.4};
    hs__mb_sphere(&b, cc, cr, 5, 10);
    mt[1] = b.nt;
    mesh[1] = hs__mb_commit(g, &b, "broadleaf");
    /* tall conifer: four cones */
    hs__mb_cyl(&b, 0, 0, -0.5, 3.0, 0.22, 8, 0);
    for (int k = 0; k < 4; k++)
        hs__mb_cone(&b, 0, 0, 2.5 + 2.0 * k, 6.5 + 2.0 * k, 2.0 - 0.4 * k, 0, 12, 1);
    mt[2] = b.nt;
    mesh[2] = hs__mb_commit(g, &b, "fir");
    /* bush */
    double bc[3] = {0, 0.5, 0}, br[3] = {1.0, 0.8, 1.0};
    hs__mb_sphere(&b, bc, br, 4, 8);
    mt[3] = b.nt;
    mesh[3] = hs__mb_commit(g, &b, "bush");
    if (!HS__GEN_OK(g)) return g->st;
    uint32_t tmin = mt[0];
    for (int k = 1; k < 4; k++)
        if (mt[k] < tmin) tmin = mt[k];

    /* Terrain: about n/10 triangles, side from the expected tree count. */
    terrain t;
    t.G = (uint32_t)sqrt((double)n * 0.05);
    if (t.G < 4) t.G = 4;
    if (t.G > 2048) t.G = 2048;
    uint64_t tt = 2ull * t.G * t.G;
    if (tt + tmin > n) { /* tiny n: shrink the terrain to leave a tree */
        while (t.G > 1 && 2ull * t.G * t.G + tmin > n) t.G--;
        tt = 2ull * t.G * t.G;
    }
    double ntrees = (double)(n - tt) / 80.0;
    t.S = sqrt(ntrees * 25.0);
    if (t.S < 30) t.S = 30;
    uint32_t W = t.G + 1;
    t.h = hs_trymalloc(sizeof(double) * W * W);
    if (!t.h) return hs__gen_fail(g, HS_ERR_NOMEM, "out of memory");
    /* Rolling hills: four sine waves of random direction and phase. */
    double wd[4][2], wp[4], wl[4], wa[4];
    for (int k = 0; k < 4; k++) {
        double a = hs_rng_range(&g->rng, 0, 2 * M_PI);
        wd[k][0] = cos(a);
        wd[k][1] = sin(a);
        wp[k] = hs_rng_range(&g->rng, 0, 2 * M_PI);
        wl[k] = t.S / (1.5 + 1.7 * k) + 20;
        wa[k] = (0.02 * t.S + 2) / (1 + k);
    }
    for (uint32_t j = 0; j <= t.G; j++)
        for (uint32_t i = 0; i <= t.G; i++) {
            double x = t.S * i / t.G, z = t.S * j / t.G, h = 0;
            for (int k = 0; k < 4; k++)
                h += wa[k] * sin(2 * M_PI * (wd[k][0] * x + wd[k][1] * z) / wl[k] + wp[k]);
            /* Stored as the float the mesh will hold. */
            t.h[j * W + i] = (float)h;
        }
    /* Terrain tiles of up to TILE x TILE cells (2 * TILE^2 triangles), in
     * rows: no mesh and no fanout grows with n. */
    const uint32_t TILE = 32;
    uint32_t ntile = (t.G + TILE - 1) / TILE;
    uint32_t tn = hs__gen_node(g, g->root, "terrain", NULL, HS_NONE);
    char name[48];
    for (uint32_t tj = 0; tj < ntile && HS__GEN_OK(g); tj++) {
        uint32_t row = hs__gen_node(g, tn, hs__name(name, sizeof name, "terrain/row", tj), NULL,
                                    HS_NONE);
        for (uint32_t ti = 0; ti < ntile && HS__GEN_OK(g); ti++) {
            uint32_t i0 = ti * TILE, j0 = tj * TILE;
            uint32_t ni = t.G - i0 < TILE ? t.G - i0 : TILE, nj = t.G - j0 < TILE ? t.G - j0 : TILE;
            for (uint32_t j = 0; j <= nj; j++)
                for (uint32_t i = 0; i <= ni; i++)
                    hs__mb_v(&b, t.S * (i0 + i) / t.G, t.h[(j0 + j) * W + i0 + i],
                             t.S * (j0 + j) / t.G);
            for (uint32_t j = 0; j < nj; j++)
                for (uint32_t i = 0; i < ni; i++) {
                    uint32_t a = j * (ni + 1) + i;
                    hs__mb_quad(&b, a, a + 1, a + ni + 2, a + ni + 1);
                }
            uint32_t tm = hs__mb_commit(g, &b, NULL);
            hs__gen_node(g, row, NULL, NULL, tm);
        }
    }

    /* Trees, grouped into T x T tiles made when first used. */
    uint64_t left = n - tt;
    uint32_t T = (uint32_t)sqrt(ntrees / 64.0);
    if (T < 1) T = 1;
    if (T > 64) T = 64;
    uint32_t tile[64 * 64], rows[64];
    for (uint32_t k = 0; k < T * T; k++) tile[k] = HS_NONE;
    for (uint32_t k = 0; k < T; k++) rows[k] = HS_NONE;
    uint32_t trees = hs__gen_node(g, g->root, "trees", NULL, HS_NONE);
    double hmax = -DBL_MAX;
    while (left >= tmin && HS__GEN_OK(g)) {
        uint32_t k = hs_rng_below(&g->rng, 4);
        if (mt[k] > left) continue;
        double x = hs_rng_range(&g->rng, 1, t.S - 1), z = hs_rng_range(&g->rng, 1, t.S - 1);
        double yaw = hs_rng_range(&g->rng, 0, 2 * M_PI), sc = hs_rng_range(&g->rng, 0.7, 1.3);
        double y = terrain_at(&t, x, z);
        if (y > hmax) hmax = y;
        uint32_t ti = (uint32_t)(x / t.S * T), tj = (uint32_t)(z / t.S * T);
        if (ti >= T) ti = T - 1;
        if (tj >= T) tj = T - 1;
        uint32_t *tp = &tile[tj * T + ti];
        if (*tp == HS_NONE) {
            if (rows[tj] == HS_NONE)
                rows[tj] = hs__gen_node(g, trees, hs__name(name, sizeof name, "trees/row", tj),
                                        NULL, HS_NONE);
            snprintf(name, sizeof name, "trees/tile%u_%u", ti, tj);
            *tp = hs__gen_node(g, rows[tj], name, NULL, HS_NONE);
        }
        double m[16];
        hs__mat_try(m, x, y, z, yaw, sc);
        hs__gen_node(g, *tp, NULL, m, mesh[k]);
        left -= mt[k];
    }
    if (left) {
        /* A flat rock slab holds the remainder. */
        double x = 0.37 * t.S, z = 0.61 * t.S, y = terrain_at(&t, x, z) + 0.3;
        double o[3] = {x, y, z}, u[3] = {1.5, 0.2, 0}, v[3] = {0, 0.1, 1.2};
        hs__gen_filler(g, g->root, "rock", o, u, v, left);
    }
    /* Views: near at eye height in the middle, far above a corner. */
    double up[3] = {0, 1, 0};
    double cx = 0.5 * t.S, cz = 0.5 * t.S, ch = terrain_at(&t, cx, cz);
    double ne[3] = {cx, ch + 1.7, cz};
    double nx = cx + 25, nz = cz + 18;
    double nt[3] = {nx, terrain_at(&t, nx, nz) + 3.0, nz};
    hs__gen_view(g, "near", ne, nt, up, 60);
    double top = hmax > -DBL_MAX ? hmax : ch;
    double fe[3] = {-0.15 * t.S, top + 0.45 * t.S + 20, -0.15 * t.S};
    double ft[3] = {0.55 * t.S, ch, 0.55 * t.S};
    hs__gen_view(g, "far", fe, ft, up, 55);
    hs_free(t.h);
    return g->st;
}
