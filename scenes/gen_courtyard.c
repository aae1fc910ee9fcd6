/* scenes/gen_courtyard.c: the courtyard family, after the paper's
 * "Courtyard 64" (541,023 triangles; "the fanout at some of the leaf nodes
 * is 1568"; a scene graph that is "not a particularly good one").
 *
 * Courts on a grid of 110 m cells (at least 5 per row, more for large n so
 * the site stays roughly square). A court is a paved cell with a fountain
 * in the middle, eight trees around it, twelve buildings in a ring facing
 * inwards (three per side, gates at the corners) and a fence across each
 * corner gate. Four building types, each a shared subtree of two or three
 * meshes (about 1200-2400 triangles a building, body meshes 760-2150):
 *   hall    three floors, gabled roof, a six-column portico
 *   house   five floors, string courses, dormers, a two-column porch
 *   arcade  two floors over a ground-floor arcade of eight columns
 *   chapel  tall mullioned windows, buttresses, a belfry and spire
 * Hierarchy: courtyard -> courtK -> {ground, fountain, courtK/buildingJ ->
 * type -> body | roof | columns, courtK/trees -> trees, courtK/fences ->
 * fences}; F_I is the largest body mesh (2152 triangles).
 * Elements are added court by court in a fixed order while they fit the
 * budget; a paving filler in the last court makes the count exact.
 * Views (designed after the paper's Figure 3, where the near view sees 1.7%
 * and the far view 16% of the primitives): "near" stands in court 0 and
 * looks across it at the inner facades; "far" looks down on the first rows
 * of courts from above a corner of the site. */
#include "gen_arch.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define CELL 110.0  /* court pitch */
#define RING 42.0   /* distance of building centres from the court centre */
#define SLOT 24.0   /* spacing of the three buildings along a side */

typedef struct btype {
    const char *name;
    uint32_t node;  /* shared subtree */
    uint32_t tris;  /* triangles of one instance */
} btype;

/* Links a new mesh node under the type node. */
static uint32_t part(hs__gen *g, hs__mb *b, uint32_t type_node, const char *name,
                     uint32_t *tris) {
    *tris += b->nt;
    uint32_t m = hs__mb_commit(g, b, name);
    return hs__gen_node(g, type_node, name, NULL, m);
}

/* Facades of a W x D box centred on the origin: 0 front (+z), 1 back (-z),
 * 2 right (+x), 3 left (-x); s runs from the facade's left edge. */
static hs__facade facade(int k, double W, double D) {
    hs__facade f;
    memset(&f, 0, sizeof f);
    switch (k) {
    case 0: f.o[0] = -W / 2; f.o[2] = D / 2; f.ua = 0; f.us = 1; f.na = 2; f.ns = 1; break;
    case 1: f.o[0] = W / 2; f.o[2] = -D / 2; f.ua = 0; f.us = -1; f.na = 2; f.ns = -1; break;
    case 2: f.o[0] = W / 2; f.o[2] = D / 2; f.ua = 2; f.us = -1; f.na = 0; f.ns = 1; break;
    default: f.o[0] = -W / 2; f.o[2] = -D / 2; f.ua = 2; f.us = 1; f.na = 0; f.ns = -1; break;
    }
    return f;
}

/* Rows of windows on the four facades: per floor nf front/back and ns on
 * the sides. */
static void windows(hs__mb *b, double W, double D, uint32_t floors, double fh,
                    double y0, uint32_t nf, uint32_t ns, double ww, double wh,
                    int mullion) {
    for (int k = 0; k < 4; k++) {
        hs__facade f = facade(k, W, D);
        double len = k < 2 ? W : D;
        uint32_t cnt = k < 2 ? nf : ns;
        for (uint32_t fl = 0; fl < floors; fl++)
            for (uint32_t i = 0; i < cnt; i++)
                hs__window(b, &f, len * (i + 0.5) / cnt, y0 + fl * fh + 0.9, ww, wh, mullion);
    }
}

static btype hall(hs__gen *g, hs__mb *b) {
    btype t = {"hall", hs__gen_node(g, HS_NONE, "hall", NULL, HS_NONE), 0};
    const double W = 18, D = 12, H = 10.8;
    hs__mb_box(b, -W / 2, 0.6, -D / 2, W / 2, H, D / 2);
    hs__mb_box(b, -W / 2 - 0.2, 0, -D / 2 - 0.2, W / 2 + 0.2, 0.6, D / 2 + 0.2);
    hs__mb_box(b, -W / 2 - 0.3, H - 0.4, -D / 2 - 0.3, W / 2 + 0.3, H, D / 2 + 0.3);
    windows(b, W, D, 3, 3.4, 0.6, 6, 4, 1.3, 1.9, 0);
    part(g, b, t.node, "hall/body", &t.tris);
    hs__gable(b, -W / 2 - 0.4, W / 2 + 0.4, -D / 2 - 0.4, D / 2 + 0.4, H, 4, 8, 3);
    hs__mb_box(b, -5, H + 1, -2, -4, H + 5, -1);
    hs__mb_box(b, 4, H + 1, 1, 5, H + 5, 2);
    part(g, b, t.node, "hall/roof", &t.tris);
    for (int i = 0; i < 6; i++) hs__column(b, -6.5 + 2.6 * i, D / 2 + 2.2, 0, 7.2, 0.32, 12);
    hs__mb_box(b, -7.4, 7.2, D / 2 + 1.2, 7.4, 8.0, D / 2 + 3.0); /* entablature */
    hs__gable(b, -7.4, 7.4, D / 2 + 1.2, D / 2 + 3.0, 8.0, 1.2, 1, 1); /* pediment */
    part(g, b, t.node, "hall/portico", &t.tris);
    return t;
}

static btype house(hs__gen *g, hs__mb *b) {
    btype t = {"house", hs__gen_node(g, HS_NONE, "house", NULL, HS_NONE), 0};
    const double W = 14, D = 11, H = 16.4;
    hs__mb_box(b, -W / 2, 0.4, -D / 2, W / 2, H, D / 2);
    hs__mb_box(b, -W / 2 - 0.2, 0, -D / 2 - 0.2, W / 2 + 0.2, 0.4, D / 2 + 0.2);
    for (int f = 1; f <= 4; f++)
        hs__mb_box(b, -W / 2 - 0.12, 0.4 + 3.2 * f - 0.15, -D / 2 - 0.12, W / 2 + 0.12,
                   0.4 + 3.2 * f + 0.1, D / 2 + 0.12);
    windows(b, W, D, 5, 3.2, 0.4, 5, 3, 1.1, 1.7, 0);
    part(g, b, t.node, "house/body", &t.tris);
    hs__gable(b, -W / 2 - 0.3, W / 2 + 0.3, -D / 2 - 0.3, D / 2 + 0.3, H, 4.5, 6, 3);
    for (int i = 0; i < 3; i++) {
        double x = -4 + 4 * i;
        hs__mb_box(b, x - 0.9, H + 0.6, D / 2 - 1.6, x + 0.9, H + 2.2, D / 2 - 0.6);
        hs__gable(b, x - 1.0, x + 1.0, D / 2 - 1.7, D / 2 - 0.5, H + 2.2, 0.8, 1, 1);
    }
    part(g, b, t.node, "house/roof", &t.tris);
    hs__column(b, -1.4, D / 2 + 1.6, 0, 3.2, 0.18, 12);
    hs__column(b, 1.4, D / 2 + 1.6, 0, 3.2, 0.18, 12);
    hs__mb_box(b, -2, 3.2, D / 2, 2, 3.5, D / 2 + 2.1);
    part(g, b, t.node, "house/porch", &t.tris);
    return t;
}

static btype arcade(hs__gen *g, hs__mb *b) {
    btype t = {"arcade", hs__gen_node(g, HS_NONE, "arcade", NULL, HS_NONE), 0};
    const double W = 20, D = 12, H = 8.4;
    /* Ground floor recessed 3 m behind the arcade; upper floor full depth. */
    hs__mb_box(b, -W / 2, 0, -D / 2, W / 2, 4.2, D / 2 - 3);
    hs__mb_box(b, -W / 2, 4.2, -D / 2, W / 2, H, D / 2);
    hs__mb_box(b, -W / 2 - 0.2, 4.0, -D / 2 - 0.2, W / 2 + 0.2, 4.3, D / 2 + 0.2);
    windows(b, W, D, 1, 4.2, 4.2, 8, 5, 1.2, 1.8, 0);
    /* Ground-floor windows on the back and the sides. */
    for (int k = 1; k < 4; k++) {
        hs__facade f = facade(k, W, k == 1 ? D : D);
        double len = k == 1 ? W : D - 3;
        uint32_t cnt = k == 1 ? 8 : 4;
        if (k >= 2) f.o[2] += k == 2 ? -3 : 0;
        for (uint32_t i = 0; i < cnt; i++) hs__window(b, &f, len * (i + 0.5) / cnt, 0.9, 1.2, 1.8, 0);
    }
    hs__facade inner = facade(0, W, D - 6); /* the recessed wall, z = D/2 - 3 */
    for (uint32_t i = 0; i < 8; i++) hs__window(b, &inner, W * (i + 0.5) / 8, 0.9, 1.2, 2.0, 0);
    part(g, b, t.node, "arcade/body", &t.tris);
    hs__mb_box(b, -W / 2, H, -D / 2, W / 2, H + 0.2, D / 2);
    hs__mb_box(b, -W / 2 - 0.3, H - 0.4, -D / 2 - 0.3, W / 2 + 0.3, H, D / 2 + 0.3);
    hs__mb_box(b, -W / 2, H, D / 2 - 0.3, W / 2, H + 1.0, D / 2);
    hs__mb_box(b, -W / 2, H, -D / 2, W / 2, H + 1.0, -D / 2 + 0.3);
    hs__mb_box(b, -W / 2, H, -D / 2, -W / 2 + 0.3, H + 1.0, D / 2);
    hs__mb_box(b, W / 2 - 0.3, H, -D / 2, W / 2, H + 1.0, D / 2);
    part(g, b, t.node, "arcade/roof", &t.tris);
    for (int i = 0; i < 8; i++) hs__column(b, -8.75 + 2.5 * i, D / 2 - 0.5, 0, 4.0, 0.28, 16);
    hs__mb_box(b, -W / 2, 3.8, D / 2 - 1.0, W / 2, 4.2, D / 2); /* beam */
    part(g, b, t.node, "arcade/columns", &t.tris);
    return t;
}

static btype chapel(hs__gen *g, hs__mb *b) {
    btype t = {"chapel", hs__gen_node(g, HS_NONE, "chapel", NULL, HS_NONE), 0};
    const double W = 20, D = 12, H = 9;
    hs__mb_box(b, -W / 2, 0, -D / 2, W / 2, H, D / 2);
    hs__facade fr = facade(0, W, D), bk = facade(1, W, D), l = facade(2, W, D),
               r = facade(3, W, D);
    for (int i = 0; i < 5; i++) {
        hs__window(b, &fr, W * (i + 0.5) / 5, 1.6, 1.6, 5.2, 1);
        hs__window(b, &bk, W * (i + 0.5) / 5, 1.6, 1.6, 5.2, 1);
    }
    hs__window(b, &l, D / 2, 1.6, 2.4, 6.0, 1);
    hs__window(b, &r, D / 2, 1.6, 2.4, 6.0, 1);
    for (int i = 0; i <= 5; i++) {
        double x = -W / 2 + W * i / 5;
        hs__fbox(b, &fr, x + W / 2 - 0.35, x + W / 2 + 0.35, 0, 6.5, 0, 0.9);
        hs__fbox(b, &bk, x + W / 2 - 0.35, x + W / 2 + 0.35, 0, 6.5, 0, 0.9);
    }
    part(g, b, t.node, "chapel/body", &t.tris);
    hs__gable(b, -W / 2 - 0.5, W / 2 + 0.5, -D / 2 - 0.5, D / 2 + 0.5, H, 7, 10, 4);
    part(g, b, t.node, "chapel/roof", &t.tris);
    /* Belfry over the west end: a base, four posts, a spire. */
    double bx = -W / 2 + 2.5;
    hs__mb_box(b, bx - 1.6, H + 2, -1.6, bx + 1.6, H + 8.5, 1.6);
    for (int k = 0; k < 4; k++)
        hs__column(b, bx + ((k & 1) ? 1.3 : -1.3), (k & 2) ? 1.3 : -1.3, H + 8.5, H + 11.5,
                   0.22, 12);
    hs__mb_box(b, bx - 1.7, H + 11.5, -1.7, bx + 1.7, H + 12, 1.7);
    hs__mb_cone(b, bx, 0, H + 12, H + 18, 1.7, 0, 16, 1);
    part(g, b, t.node, "chapel/belfry", &t.tris);
    return t;
}

hs_status hs__gen_courtyard(hs__gen *g) {
    uint64_t n = g->n;
    hs__gen_root(g, "courtyard");
    hs__mb b;
    hs__mb_init(&b);
    btype types[4];
    types[0] = hall(g, &b);
    types[1] = house(g, &b);
    types[2] = arcade(g, &b);
    types[3] = chapel(g, &b);
    /* Court furniture: ground, fountain, two trees, a fence. */
    double go[3] = {-CELL / 2, 0, -CELL / 2}, gu[3] = {CELL, 0, 0}, gv[3] = {0, 0, CELL};
    hs__mb_panel(&b, go, gu, gv, 16, 16);
    uint32_t ground = hs__mb_commit(g, &b, "ground"), ground_t = 512;
    hs__mb_cyl(&b, 0, 0, 0, 0.6, 4, 32, 1);
    hs__mb_cyl(&b, 0, 0, 0.6, 2.0, 0.4, 16, 1);
    hs__mb_cone(&b, 0, 0, 2.0, 2.6, 0.5, 1.6, 32, 1);
    double sc[3] = {0, 3.0, 0}, sr[3] = {0.5, 0.5, 0.5};
    hs__mb_sphere(&b, sc, sr, 6, 12);
    uint32_t fountain_t = b.nt, fountain = hs__mb_commit(g, &b, "fountain");
    hs__mb_cyl(&b, 0, 0, 0, 3.0, 0.2, 8, 0);
    double cc[3] = {0, 4.6, 0}, cr[3] = {2.2, 2.0, 2.2};
    hs__mb_sphere(&b, cc, cr, 8, 12);
    uint32_t tree_t[2], tree[2];
    tree_t[0] = b.nt;
    tree[0] = hs__mb_commit(g, &b, "tree/lime");
    hs__mb_cyl(&b, 0, 0, 0, 2.0, 0.2, 8, 0);
    for (int k = 0; k < 4; k++) hs__mb_cone(&b, 0, 0, 1.6 + 1.3 * k, 4.2 + 1.3 * k, 1.9 - 0.4 * k, 0, 16, 1);
    tree_t[1] = b.nt;
    tree[1] = hs__mb_commit(g, &b, "tree/yew");
    for (int i = 0; i < 6; i++) hs__mb_box(&b, -5 + 2 * i - 0.08, 0, -0.08, -5 + 2 * i + 0.08, 1.4, 0.08);
    hs__mb_box(&b, -5, 0.4, -0.03, 5, 0.5, 0.03);
    hs__mb_box(&b, -5, 1.1, -0.03, 5, 1.2, 0.03);
    uint32_t fence_t = b.nt, fence = hs__mb_commit(g, &b, "fence");
    if (!HS__GEN_OK(g)) return g->st;

    uint32_t emin = fence_t;
    if (tree_t[0] < emin) emin = tree_t[0];
    if (tree_t[1] < emin) emin = tree_t[1];
    double per_court = ground_t + fountain_t + 4.0 * (tree_t[0] + tree_t[1]) + 4.0 * fence_t;
    for (int k = 0; k < 4; k++) per_court += 3.0 * types[k].tris;
    uint64_t est = (uint64_t)(n / per_court) + 1, cols = 5;
    while (cols * cols < est) cols++;

    uint64_t left = n, court = 0;
    char name[64];
    uint32_t cnode = HS_NONE;
    double m[16];
    while (left >= emin && HS__GEN_OK(g)) {
        double cx = CELL * (double)(court % cols), cz = CELL * (double)(court / cols);
        hs__mat_t(m, cx, 0, cz);
        cnode = hs__gen_node(g, g->root, hs__name(name, sizeof name, "court", court), m, HS_NONE);
        if (ground_t <= left) {
            hs__gen_node(g, cnode, NULL, NULL, ground);
            left -= ground_t;
        }
        if (fountain_t <= left) {
            hs__gen_node(g, cnode, NULL, NULL, fountain);
            left -= fountain_t;
        }
        /* Twelve buildings: side s (0 +z, 1 +x, 2 -z, 3 -x), slot k. */
        for (int s = 0; s < 4 && HS__GEN_OK(g); s++)
            for (int k = 0; k < 3; k++) {
                btype *t = &types[hs_rng_below(&g->rng, 4)];
                if (t->tris > left) continue;
                double off = SLOT * (k - 1), ang = 0.5 * M_PI * s;
                /* Local +z (the front) must face the court centre. */
                double px = sin(ang) * RING + cos(ang) * off;
                double pz = cos(ang) * RING - sin(ang) * off;
                hs__mat_try(m, px, 0, pz, ang + M_PI, 1);
                snprintf(name, sizeof name, "court%llu/building%d", (unsigned long long)court,
                         3 * s + k);
                uint32_t bn = hs__gen_node(g, cnode, name, m, HS_NONE);
                hs__gen_link(g, bn, t->node);
                left -= t->tris;
            }
        snprintf(name, sizeof name, "court%llu/trees", (unsigned long long)court);
        uint32_t tn = HS_NONE;
        for (int i = 0; i < 8 && HS__GEN_OK(g); i++) {
            int kind = i & 1;
            if (tree_t[kind] > left) continue;
            if (tn == HS_NONE) tn = hs__gen_node(g, cnode, name, NULL, HS_NONE);
            double a = 2 * M_PI * (i + 0.5) / 8;
            hs__mat_try(m, 17 * cos(a), 0, 17 * sin(a), hs_rng_range(&g->rng, 0, 2 * M_PI),
                        hs_rng_range(&g->rng, 0.85, 1.15));
            hs__gen_node(g, tn, NULL, m, tree[kind]);
            left -= tree_t[kind];
        }
        snprintf(name, sizeof name, "court%llu/fences", (unsigned long long)court);
        uint32_t fn = HS_NONE;
        for (int c = 0; c < 4 && HS__GEN_OK(g); c++) {
            if (fence_t > left) continue;
            if (fn == HS_NONE) fn = hs__gen_node(g, cnode, name, NULL, HS_NONE);
            double sx = (c & 1) ? 1 : -1, sz = (c & 2) ? 1 : -1;
            hs__mat_try(m, sx * RING, 0, sz * RING, sx * sz > 0 ? -M_PI / 4 : M_PI / 4, 1);
            hs__gen_node(g, fn, NULL, m, fence);
            left -= fence_t;
        }
        court++;
    }
    if (left && HS__GEN_OK(g)) {
        /* Paving slabs by the fountain of the last court. */
        double o[3] = {6, 0.02, -2}, u[3] = {4, 0, 0}, v[3] = {0, 0, 4};
        hs__gen_filler(g, cnode, "paving", o, u, v, left);
    }

    /* Views (see the header comment). */
    double up[3] = {0, 1, 0};
    double ne[3] = {-22, 1.7, -24}, nt[3] = {14, 6.5, 24};
    hs__gen_view(g, "near", ne, nt, up, 60);
    double fe[3] = {-95, 140, -95}, ft[3] = {170, 0, 120};
    hs__gen_view(g, "far", fe, ft, up, 55);
    return g->st;
}
