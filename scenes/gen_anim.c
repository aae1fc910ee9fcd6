/* scenes/gen_anim.c: the anim family: frames of an animated scene, each a
 * pure function of (seed, n, frame). Frame t shows the scene at time
 * t / 30 s:
 *  - a static ground of flat tiles (about a tenth of n, tiles of up to
 *    2 x 16 x 16 triangles) and a ring of static pillars;
 *  - rigid motion through scene-graph transforms: carousels (group nodes
 *    turning about their own centre and bobbing) carrying movers (instances
 *    of four meshes, 52-132 triangles, each orbiting its carousel's centre
 *    and spinning): two levels of moving transforms, nothing re-meshed;
 *  - one deforming mesh, a flag of about a fifth of n triangles held at its
 *    left edge, split into tiles of at most 2 x 16 x 16 triangles whose
 *    vertices move with travelling waves.
 * Every random draw happens before the frame is applied, so frames of one
 * (seed, n) have the same meshes, nodes and triangle order and differ only
 * in node matrices and the flag's vertices: frame t's triangles correspond
 * one to one to frame t-1's, which a refit or a temporal rebuild needs.
 * Hierarchy: root -> ground -> rows -> tiles; root -> pillars; root ->
 * carousels -> rows -> carousel -> movers; root -> flag -> rows -> tiles:
 * no fanout grows faster than sqrt(n). Y is up. */
#include "gen_internal.h"

#include <math.h>
#include <stdio.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define FPS 30.0
#define TILE 16 /* cells per tile side (2 * TILE^2 triangles) */

/* A carousel: centre, radius, turn rate (rad/s), bob amplitude and phase. */
typedef struct carousel {
    double cx, cz, r, w, bob, ph;
} carousel;

/* The flag's surface at grid point (u, v) in [0,1]^2 at time s. */
static void flag_at(double u, double v, double s, double W, double H, double y0, double out[3]) {
    double amp = 0.08 * W * u; /* fixed at the pole, free at the far edge */
    double z = amp * (sin(2 * M_PI * (1.7 * u - 0.9 * s)) +
                      0.35 * sin(2 * M_PI * (3.1 * u + 1.3 * v - 1.6 * s)));
    double y = y0 + H * v - 0.04 * H * u * u * (1 + sin(2 * M_PI * (0.5 * s + u)));
    out[0] = W * u;
    out[1] = y;
    out[2] = z;
}

/* Long (about 150 lines) on purpose: the family's random draws happen in
 * one fixed order (meshes, ground, pillars, carousels and movers, flag,
 * views) that every frame must repeat; one function keeps it in sight. */
hs_status hs__gen_anim(hs__gen *g) {
    uint64_t n = g->n;
    double s = (double)g->frame / FPS;
    hs__gen_root(g, "anim");
    char name[48];
    /* Mover meshes. */
    hs__mb b;
    hs__mb_init(&b);
    uint32_t mesh[4], mt[4];
    hs__mb_box(&b, -0.8, 0.3, -0.5, 0.8, 1.0, 0.5); /* cart: body and four wheels */
    for (int k = 0; k < 4; k++) {
        double m[16];
        hs_mat_identity(m);
        /* wheel: a cylinder along Z (rotate +Y to +Z) at a corner */
        m[5] = 0, m[6] = 1, m[9] = -1, m[10] = 0;
        m[12] = k & 1 ? 0.55 : -0.55, m[13] = 0.3, m[14] = k & 2 ? 0.5 : -0.6;
        hs__mb_xf(&b, m);
        hs__mb_cyl(&b, 0, 0, 0, 0.1, 0.3, 8, 1);
        hs__mb_xf(&b, NULL);
    }
    mt[0] = b.nt;
    mesh[0] = hs__mb_commit(g, &b, "cart");
    double c1[3] = {0, 0.7, 0}, r1[3] = {0.7, 0.7, 0.7};
    hs__mb_sphere(&b, c1, r1, 6, 10);
    mt[1] = b.nt;
    mesh[1] = hs__mb_commit(g, &b, "ball");
    hs__mb_cone(&b, 0, 0, 0, 1.8, 0.6, 0, 16, 1);
    hs__mb_cyl(&b, 0, 0, -0.2, 0.0, 0.7, 16, 1);
    mt[2] = b.nt;
    mesh[2] = hs__mb_commit(g, &b, "cone");
    hs__mb_box(&b, -0.3, 0, -0.3, 0.3, 1.6, 0.3); /* robot: body, head, arms */
    double c2[3] = {0, 1.9, 0}, r2[3] = {0.25, 0.25, 0.25};
    hs__mb_sphere(&b, c2, r2, 4, 8);
    hs__mb_box(&b, -0.5, 0.8, -0.1, -0.3, 1.5, 0.1);
    hs__mb_box(&b, 0.3, 0.8, -0.1, 0.5, 1.5, 0.1);
    mt[3] = b.nt;
    mesh[3] = hs__mb_commit(g, &b, "robot");
    if (!HS__GEN_OK(g)) return g->st;
    uint32_t tmin = mt[0];
    for (int k = 1; k < 4; k++)
        if (mt[k] < tmin) tmin = mt[k];

    /* Ground: about n / 10 triangles on a square that grows with n so that
     * the movers' density stays about one per 30 m^2. */
    uint32_t G = (uint32_t)sqrt((double)n * 0.05);
    if (G < 2) G = 2;
    if (G > 4096) G = 4096;
    uint64_t gt = 2ull * G * G;
    uint32_t FU = (uint32_t)sqrt((double)n * 0.1); /* flag cells per side */
    if (FU < 2) FU = 2;
    uint64_t ft = 2ull * FU * FU;
    while (gt + ft + 24 * 12 + tmin > n && (G > 2 || FU > 2)) {
        if (G > 2) G--;
        if (FU > 2) FU--;
        gt = 2ull * G * G;
        ft = 2ull * FU * FU;
    }
    uint64_t left = n > gt + ft ? n - gt - ft : 0;
    double nmov = (double)left / 90.0;
    double S = sqrt(nmov * 30.0);
    if (S < 40) S = 40;
    uint32_t gn = hs__gen_node(g, g->root, "ground", NULL, HS_NONE);
    uint32_t ntile = (G + TILE - 1) / TILE;
    for (uint32_t tj = 0; tj < ntile && HS__GEN_OK(g); tj++) {
        uint32_t row = hs__gen_node(g, gn, hs__name(name, sizeof name, "ground/row", tj), NULL,
                                    HS_NONE);
        for (uint32_t ti = 0; ti < ntile && HS__GEN_OK(g); ti++) {
            uint32_t i0 = ti * TILE, j0 = tj * TILE;
            uint32_t ni = G - i0 < TILE ? G - i0 : TILE, nj = G - j0 < TILE ? G - j0 : TILE;
            double o[3] = {S * i0 / G, 0, S * j0 / G}, u[3] = {S * ni / G, 0, 0},
                   v[3] = {0, 0, S * nj / G};
            hs__mb_panel(&b, o, v, u, nj, ni);
            hs__gen_node(g, row, NULL, NULL, hs__mb_commit(g, &b, NULL));
        }
    }
    /* Pillars: a ring of 24 static boxes around the middle. */
    uint32_t pn = hs__gen_node(g, g->root, "pillars", NULL, HS_NONE);
    if (left >= 24 * HS__BOX_TRIS + tmin) {
        for (int k = 0; k < 24; k++) {
            double a = 2 * M_PI * k / 24, x = 0.5 * S + 0.45 * S * cos(a),
                   z = 0.5 * S + 0.45 * S * sin(a), h = hs_rng_range(&g->rng, 2, 6);
            hs__mb_box(&b, x - 0.4, 0, z - 0.4, x + 0.4, h, z + 0.4);
        }
        hs__gen_node(g, pn, NULL, NULL, hs__mb_commit(g, &b, "pillars"));
        left -= 24 * HS__BOX_TRIS;
    }

    /* Carousels of about 32 movers each, on a grid of cells. */
    uint32_t ncar = (uint32_t)(nmov / 32.0);
    if (ncar < 1) ncar = 1;
    uint32_t side = (uint32_t)ceil(sqrt((double)ncar));
    double cell = S / side;
    uint32_t cn = hs__gen_node(g, g->root, "carousels", NULL, HS_NONE), crow = HS_NONE;
    for (uint32_t k = 0; k < ncar && left >= tmin && HS__GEN_OK(g); k++) {
        if (k % side == 0)
            crow = hs__gen_node(g, cn, hs__name(name, sizeof name, "carousels/row", k / side), NULL,
                                HS_NONE);
        carousel c;
        c.cx = cell * (k % side + 0.5);
        c.cz = cell * (k / side + 0.5);
        c.r = hs_rng_range(&g->rng, 0.25, 0.45) * cell;
        c.w = hs_rng_range(&g->rng, -0.6, 0.6);
        c.bob = hs_rng_range(&g->rng, 0, 0.5);
        c.ph = hs_rng_range(&g->rng, 0, 2 * M_PI);
        double m[16];
        hs__mat_try(m, c.cx, c.bob * (1 + sin(2 * M_PI * 0.3 * s + c.ph)), c.cz, c.w * s, 1);
        uint32_t node = hs__gen_node(g, crow, hs__name(name, sizeof name, "carousel", k), m,
                                     HS_NONE);
        for (uint32_t j = 0; j < 32 && HS__GEN_OK(g); j++) {
            uint32_t kind = hs_rng_below(&g->rng, 4);
            double rr = hs_rng_range(&g->rng, 0.2, 1.0) * c.r,
                   a0 = hs_rng_range(&g->rng, 0, 2 * M_PI);
            double wo = hs_rng_range(&g->rng, -1.2, 1.2), spin = hs_rng_range(&g->rng, -2, 2);
            double sc = hs_rng_range(&g->rng, 0.6, 1.4);
            if (mt[kind] > left) continue;
            double a = a0 + wo * s;
            hs__mat_try(m, rr * cos(a), 0, rr * sin(a), a0 + spin * s, sc);
            hs__gen_node(g, node, NULL, m, mesh[kind]);
            left -= mt[kind];
        }
    }
    if (left) {
        /* The remainder: a static strip beside the flag pole. */
        double o[3] = {-3, 0.01, 2}, u[3] = {2, 0, 0}, v[3] = {0, 0, 1.5};
        hs__gen_filler(g, g->root, "strip", o, u, v, left);
    }

    /* The flag: tiles of at most TILE x TILE cells, every vertex moving. */
    double FW = 0.3 * S, FH = 0.6 * FW, y0 = 0.5 * FW;
    double pm[16];
    hs__mat_t(pm, -1.0, 0, 0.5 * S);
    uint32_t fn = hs__gen_node(g, g->root, "flag", pm, HS_NONE);
    uint32_t fnt = (FU + TILE - 1) / TILE;
    for (uint32_t tj = 0; tj < fnt && HS__GEN_OK(g); tj++) {
        uint32_t frow = hs__gen_node(g, fn, hs__name(name, sizeof name, "flag/row", tj), NULL,
                                     HS_NONE);
        for (uint32_t ti = 0; ti < fnt && HS__GEN_OK(g); ti++) {
            uint32_t i0 = ti * TILE, j0 = tj * TILE;
            uint32_t ni = FU - i0 < TILE ? FU - i0 : TILE, nj = FU - j0 < TILE ? FU - j0 : TILE;
            for (uint32_t j = 0; j <= nj; j++)
                for (uint32_t i = 0; i <= ni; i++) {
                    double q[3];
                    flag_at((double)(i0 + i) / FU, (double)(j0 + j) / FU, s, FW, FH, y0, q);
                    hs__mb_v(&b, q[0], q[1], q[2]);
                }
            for (uint32_t j = 0; j < nj; j++)
                for (uint32_t i = 0; i < ni; i++) {
                    uint32_t a = j * (ni + 1) + i;
                    hs__mb_quad(&b, a, a + 1, a + ni + 2, a + ni + 1);
                }
            snprintf(name, sizeof name, "flag/tile%u_%u", ti, tj);
            hs__gen_node(g, frow, name, NULL, hs__mb_commit(g, &b, NULL));
        }
    }

    /* Views: near among the carousels, far over the whole square. */
    double up[3] = {0, 1, 0};
    double ne[3] = {0.5 * S - 0.5 * cell, 1.7, 0.5 * S - 0.5 * cell},
           nt[3] = {0.5 * S + cell, 1.0, 0.5 * S + 0.7 * cell};
    hs__gen_view(g, "near", ne, nt, up, 60);
    double fe[3] = {-0.2 * S, 0.6 * S + 10, -0.2 * S}, ftg[3] = {0.55 * S, 0, 0.55 * S};
    hs__gen_view(g, "far", fe, ftg, up, 55);
    return g->st;
}
