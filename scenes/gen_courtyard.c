/* scenes/gen_courtyard.c: the courtyard family, after the paper's
 * "Courtyard 64" (541,023 triangles; "the fanout at some of the leaf nodes
 * is 1568"; a scene graph that is "not a particularly good one").
 *
 * Courts on a grid of 130 m cells (at least 5 per row, more for large n so
 * the site stays roughly square). A court is a cell paved with 3.25 m
 * flagstones, a fountain in the middle, eight trees around it, twelve
 * buildings in a ring facing inwards (three per side, gates at the corners)
 * and a fence across each corner gate. Four building types, each a shared
 * subtree of four meshes of 120-2700 triangles (front facade, the other
 * walls, roof, columns or belfry; 2500-5300 triangles a building):
 *   hall    three floors, pilasters, mullioned windows, a six-column portico
 *   house   five floors, balconies, string courses, dormers, a porch
 *   arcade  two floors over a ground-floor arcade of eleven columns
 *   chapel  tall mullioned windows, buttresses, a belfry and spire
 * Walls are tessellated around their window openings (recessed panes,
 * reveals, sills), as modelled facades are. About ten courts at the
 * default n. Hierarchy: courtyard -> courtK -> {ground, fountain,
 * courtK/buildingJ -> type -> front | body | roof | columns, courtK/trees
 * -> trees, courtK/fences -> fences}. Mesh leaves have fanouts of 96-3200
 * (the paper: "the fanout at some of the leaf nodes is 1568"); F_I is the
 * ground tile's 3200.
 * Elements are added court by court in a fixed order while they fit the
 * budget; a paving filler in the last court makes the count exact.
 * Views (designed after the paper's Figure 3, near 1.7% and far 16% of the
 * primitives visible): "near" looks across court 0 from 12 m up in its
 * south-west corner; "far" looks down on the site from above its corner.
 * Distinct triangles hit by one primary ray per pixel, default n:
 *   near  1.5% at 512x384, 2.0% at 1024x768, 2.3% at 2048x1536
 *   far   8.9% at 512x384, 16% at 1024x768, 22% at 2048x1536
 * (small triangles are missed at low resolution). */
#include "gen_arch.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define CELL 130.0 /* court pitch */
#define RING 50.0  /* distance of building centres from the court centre */
#define SLOT 28.0  /* spacing of the three buildings along a side */

typedef struct btype {
    const char *name;
    uint32_t node; /* shared subtree */
    uint32_t tris; /* triangles of one instance */
} btype;

/* Links a new mesh node under the type node. */
static uint32_t part(hs__gen *g, hs__mb *b, uint32_t type_node, const char *name, uint32_t *tris) {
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
    case 0:
        f.o[0] = -W / 2;
        f.o[2] = D / 2;
        f.ua = 0;
        f.us = 1;
        f.na = 2;
        f.ns = 1;
        break;
    case 1:
        f.o[0] = W / 2;
        f.o[2] = -D / 2;
        f.ua = 0;
        f.us = -1;
        f.na = 2;
        f.ns = -1;
        break;
    case 2:
        f.o[0] = W / 2;
        f.o[2] = D / 2;
        f.ua = 2;
        f.us = -1;
        f.na = 0;
        f.ns = 1;
        break;
    default:
        f.o[0] = -W / 2;
        f.o[2] = -D / 2;
        f.ua = 2;
        f.us = 1;
        f.na = 0;
        f.ns = -1;
        break;
    }
    return f;
}

/* The walls of a W x D body of the given height: the front (court side,
 * facade 0) with spec fr, the back with bk, the sides with sd; from facade
 * k0 to k1 - 1. */
static void walls(hs__mb *b, double W, double D, double height, const hs__wallspec *fr,
                  const hs__wallspec *bk, const hs__wallspec *sd, int k0, int k1) {
    for (int k = k0; k < k1; k++) {
        hs__facade f = facade(k, W, D);
        hs__wall(b, &f, k < 2 ? W : D, height, k == 0 ? fr : k == 1 ? bk : sd);
    }
}

static btype hall(hs__gen *g, hs__mb *b) {
    btype t = {"hall", hs__gen_node(g, HS_NONE, "hall", NULL, HS_NONE), 0};
    const double W = 24, D = 14, H = 12.6;
    hs__wallspec fr = {8, 3, 0.6, 4.0, 1.0, 1.5, 2.2, 1, 0, 1, 1, 1, 1};
    hs__wallspec bk = {8, 3, 0.6, 4.0, 1.0, 1.5, 2.2, 0, 0, 0, 1, 0, 1};
    hs__wallspec sd = {4, 3, 0.6, 4.0, 1.0, 1.5, 2.2, 0, 0, 0, 1, 0, 1};
    walls(b, W, D, H, &fr, &bk, &sd, 0, 1);
    part(g, b, t.node, "hall/front", &t.tris);
    walls(b, W, D, H, &fr, &bk, &sd, 1, 4);
    hs__mb_box(b, -W / 2 - 0.2, 0, -D / 2 - 0.2, W / 2 + 0.2, 0.6, D / 2 + 0.2); /* plinth */
    part(g, b, t.node, "hall/body", &t.tris);
    hs__gable(b, -W / 2 - 0.5, W / 2 + 0.5, -D / 2 - 0.5, D / 2 + 0.5, H, 5, 24, 8);
    for (int i = 0; i < 4; i++) {
        double x = -7.5 + 5 * i;
        hs__mb_box(b, x - 0.9, H + 0.8, D / 2 - 2.2, x + 0.9, H + 2.6, D / 2 - 1.0); /* dormer */
        hs__gable(b, x - 1.0, x + 1.0, D / 2 - 2.3, D / 2 - 0.9, H + 2.6, 0.9, 1, 1);
    }
    hs__mb_box(b, -8, H + 2, -3, -7, H + 7, -2); /* chimneys */
    hs__mb_box(b, 7, H + 2, -3, 8, H + 7, -2);
    part(g, b, t.node, "hall/roof", &t.tris);
    for (int i = 0; i < 6; i++) hs__column(b, -6.5 + 2.6 * i, D / 2 + 2.6, 0, 8.2, 0.36, 16);
    hs__mb_box(b, -7.6, 8.2, D / 2 + 1.4, 7.6, 9.2, D / 2 + 3.4);      /* entablature */
    hs__gable(b, -7.6, 7.6, D / 2 + 1.4, D / 2 + 3.4, 9.2, 1.5, 2, 1); /* pediment */
    part(g, b, t.node, "hall/portico", &t.tris);
    return t;
}

static btype house(hs__gen *g, hs__mb *b) {
    btype t = {"house", hs__gen_node(g, HS_NONE, "house", NULL, HS_NONE), 0};
    const double W = 18, D = 12, H = 16.7;
    hs__wallspec fr = {6, 5, 0.4, 3.2, 0.9, 1.2, 1.8, 1, 1, 0, 1, 1, 1};
    hs__wallspec bk = {6, 5, 0.4, 3.2, 0.9, 1.2, 1.8, 0, 0, 0, 1, 0, 0};
    hs__wallspec sd = {3, 5, 0.4, 3.2, 0.9, 1.2, 1.8, 0, 0, 0, 0, 0, 0};
    walls(b, W, D, H, &fr, &bk, &sd, 0, 1);
    part(g, b, t.node, "house/front", &t.tris);
    walls(b, W, D, H, &fr, &bk, &sd, 1, 4);
    hs__mb_box(b, -W / 2 - 0.2, 0, -D / 2 - 0.2, W / 2 + 0.2, 0.4, D / 2 + 0.2);
    part(g, b, t.node, "house/body", &t.tris);
    hs__gable(b, -W / 2 - 0.3, W / 2 + 0.3, -D / 2 - 0.3, D / 2 + 0.3, H, 4.5, 18, 8);
    for (int i = 0; i < 3; i++) {
        double x = -5 + 5 * i;
        hs__mb_box(b, x - 0.9, H + 0.6, D / 2 - 1.8, x + 0.9, H + 2.2, D / 2 - 0.7);
        hs__gable(b, x - 1.0, x + 1.0, D / 2 - 1.9, D / 2 - 0.6, H + 2.2, 0.8, 1, 1);
    }
    hs__mb_box(b, -4, H + 1.5, -1.5, -3, H + 6, -0.5);
    part(g, b, t.node, "house/roof", &t.tris);
    hs__column(b, -1.6, D / 2 + 1.8, 0, 3.4, 0.2, 16);
    hs__column(b, 1.6, D / 2 + 1.8, 0, 3.4, 0.2, 16);
    hs__mb_box(b, -2.3, 3.4, D / 2, 2.3, 3.7, D / 2 + 2.4);
    part(g, b, t.node, "house/porch", &t.tris);
    return t;
}

static btype arcade(hs__gen *g, hs__mb *b) {
    btype t = {"arcade", hs__gen_node(g, HS_NONE, "arcade", NULL, HS_NONE), 0};
    const double W = 26, D = 14, H = 9.0, R = 3.0; /* R: arcade depth */
    /* Upper floor: the full footprint from 4.4 m up. */
    hs__wallspec up = {10, 1, 0.0, 4.6, 1.0, 1.3, 2.2, 1, 0, 0, 0, 0, 1};
    hs__facade f = facade(0, W, D);
    f.o[1] = 4.4;
    hs__wall(b, &f, W, H - 4.4, &up);
    /* Ground floor front: recessed behind the arcade, with a door. */
    hs__wallspec gr = {10, 1, 0.0, 4.4, 0.9, 1.3, 2.4, 0, 0, 0, 0, 1, 0};
    hs__facade fi = facade(0, W, D - 2 * R);
    fi.o[2] -= R;
    hs__wall(b, &fi, W, 4.4, &gr);
    /* Underside of the upper floor over the arcade. */
    double uo[3] = {-W / 2, 4.4, D / 2 - R}, uu[3] = {W, 0, 0}, uv[3] = {0, 0, R};
    hs__mb_panel(b, uo, uu, uv, 10, 1);
    part(g, b, t.node, "arcade/front", &t.tris);
    /* Back and sides: two floors. */
    hs__wallspec bk = {10, 2, 0.2, 4.4, 1.0, 1.3, 2.2, 0, 0, 0, 1, 0, 1};
    hs__wallspec sd = {4, 2, 0.2, 4.4, 1.0, 1.3, 2.2, 0, 0, 0, 1, 0, 1};
    for (int k = 1; k < 4; k++) {
        hs__facade fk = facade(k, W, D);
        hs__wall(b, &fk, k == 1 ? W : D, H, k == 1 ? &bk : &sd);
    }
    part(g, b, t.node, "arcade/body", &t.tris);
    double ro[3] = {-W / 2, H, D / 2}, ru[3] = {W, 0, 0}, rv[3] = {0, 0, -D};
    hs__mb_panel(b, ro, ru, rv, 24, 12);
    hs__mb_box(b, -W / 2, H, D / 2 - 0.3, W / 2, H + 0.15, D / 2);       /* parapet base */
    hs__mb_box(b, -W / 2, H + 0.9, D / 2 - 0.3, W / 2, H + 1.05, D / 2); /* rail */
    for (int i = 0; i < 24; i++) {
        double x = -W / 2 + 0.5 + (W - 1) * i / 23;
        hs__mb_box(b, x - 0.08, H + 0.15, D / 2 - 0.25, x + 0.08, H + 0.9, D / 2 - 0.05);
    }
    hs__mb_box(b, -W / 2, H, -D / 2, W / 2, H + 1.0, -D / 2 + 0.3);
    hs__mb_box(b, -W / 2, H, -D / 2, -W / 2 + 0.3, H + 1.0, D / 2);
    hs__mb_box(b, W / 2 - 0.3, H, -D / 2, W / 2, H + 1.0, D / 2);
    part(g, b, t.node, "arcade/roof", &t.tris);
    for (int i = 0; i <= 10; i++)
        hs__column(b, -W / 2 + 0.4 + (W - 0.8) * i / 10, D / 2 - 0.4, 0, 4.0, 0.3, 16);
    hs__mb_box(b, -W / 2, 4.0, D / 2 - 0.8, W / 2, 4.4, D / 2); /* beam */
    part(g, b, t.node, "arcade/columns", &t.tris);
    return t;
}

static btype chapel(hs__gen *g, hs__mb *b) {
    btype t = {"chapel", hs__gen_node(g, HS_NONE, "chapel", NULL, HS_NONE), 0};
    const double W = 22, D = 14, H = 10;
    hs__wallspec fr = {6, 1, 0.3, 9.7, 1.4, 1.9, 5.6, 1, 0, 1, 0, 1, 1};
    hs__wallspec bk = {6, 1, 0.3, 9.7, 1.4, 1.9, 5.6, 1, 0, 1, 0, 0, 1};
    hs__wallspec sd = {2, 1, 0.3, 9.7, 1.4, 2.4, 6.2, 1, 0, 0, 0, 0, 1};
    walls(b, W, D, H, &fr, &bk, &sd, 0, 1);
    part(g, b, t.node, "chapel/front", &t.tris);
    walls(b, W, D, H, &fr, &bk, &sd, 1, 4);
    for (int i = 0; i <= 6; i++) {
        /* Buttresses on the long walls. */
        double x = -W / 2 + W * i / 6;
        hs__mb_box(b, x - 0.35, 0, D / 2, x + 0.35, 7.0, D / 2 + 1.0);
        hs__mb_box(b, x - 0.35, 0, -D / 2 - 1.0, x + 0.35, 7.0, -D / 2);
    }
    part(g, b, t.node, "chapel/body", &t.tris);
    hs__gable(b, -W / 2 - 0.5, W / 2 + 0.5, -D / 2 - 0.5, D / 2 + 0.5, H, 8, 22, 10);
    part(g, b, t.node, "chapel/roof", &t.tris);
    double bx = -W / 2 + 3;
    hs__mb_box(b, bx - 1.8, H + 3, -1.8, bx + 1.8, H + 10, 1.8);
    for (int k = 0; k < 4; k++)
        hs__column(b, bx + ((k & 1) ? 1.45 : -1.45), (k & 2) ? 1.45 : -1.45, H + 10, H + 13.5, 0.25,
                   16);
    hs__mb_box(b, bx - 1.9, H + 13.5, -1.9, bx + 1.9, H + 14.1, 1.9);
    hs__mb_cone(b, bx, 0, H + 14.1, H + 21, 1.9, 0, 24, 1);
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
    hs__mb_panel(&b, go, gu, gv, 40, 40); /* 3.25 m flagstones */
    uint32_t ground_t = b.nt, ground = hs__mb_commit(g, &b, "ground");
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
    for (int k = 0; k < 4; k++)
        hs__mb_cone(&b, 0, 0, 1.6 + 1.3 * k, 4.2 + 1.3 * k, 1.9 - 0.4 * k, 0, 16, 1);
    tree_t[1] = b.nt;
    tree[1] = hs__mb_commit(g, &b, "tree/yew");
    for (int i = 0; i < 6; i++)
        hs__mb_box(&b, -5 + 2 * i - 0.08, 0, -0.08, -5 + 2 * i + 0.08, 1.4, 0.08);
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
            /* One draw per statement: argument order is unspecified in C
             * (scale first keeps the scenes this family always made). */
            double scale = hs_rng_range(&g->rng, 0.85, 1.15);
            double yaw = hs_rng_range(&g->rng, 0, 2 * M_PI);
            hs__mat_try(m, 17 * cos(a), 0, 17 * sin(a), yaw, scale);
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
    double ne[3] = {-35, 12, -35}, nt[3] = {30, 2, 30};
    hs__gen_view(g, "near", ne, nt, up, 60);
    double fe[3] = {-95, 140, -95}, ft[3] = {170, 0, 120};
    hs__gen_view(g, "far", fe, ft, up, 55);
    return g->st;
}
