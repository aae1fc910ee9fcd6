/* scenes/gen_conference.c: the conference family, after the paper's
 * Conference room (494,706 triangles; near view 13,031 visible = 2.6%, far
 * view 156,437 = 31.6%).
 *
 * One closed hall, 7 m high (floor of 0.3 m carpet tiles, ceiling tiles
 * with light troffers, walls of 0.75 m acoustic panels, all instanced
 * patches of about 6 m so no mesh grows with the hall; windows, doors, a
 * screen and a whiteboard), holding a grid of furniture clusters on a
 * 5 m x 4.2 m pitch: two thirds of them a rectangular table with eight
 * office chairs and one third a round table with six, each with a table
 * setting (laptops, glasses, notepads, microphones, jugs) and a pendant
 * lamp above; and bookshelves along the back wall. An office chair (five
 * casters and legs, gas column, a cushioned seat, a two-sided back pad, arm
 * pads) has 1522 triangles, most of them on the seat and back surfaces.
 * The grid is the smallest one (about 3:2) that holds n; the hall is sized
 * to it (7 x 5 clusters, 39 m x 25 m, at the default n). Hierarchy:
 * conference -> room -> {floor -> rows -> patches, ceiling -> rows ->
 * patches, walls -> sides -> patches, fittings}; clusterK -> {table type ->
 * frame | setting, clusterK/chairs -> chairs, lamp}; shelves -> shelves.
 * Elements are added while they fit (clusters first, keeping room for the
 * shelves), and a rug of the remainder makes the count exact.
 * Views: "near" sits behind a chair of the first cluster and looks across
 * its table; "far" looks over the whole hall from high in a corner.
 * Distinct triangles hit by one primary ray per pixel, default n:
 *   near  1.9% at 512x384, 2.9% at 1024x768, 4.0% at 2048x1536
 *   far   7.9% at 512x384, 16% at 1024x768, 25% at 2048x1536 */
#include "gen_arch.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define PITCH_X 5.0
#define PITCH_Z 4.2
#define ROOM_H 7.0
#define MARGIN 2.2 /* between the cluster grid and the walls */

/* Adds mesh b as a child node of parent; returns its triangle count. */
static uint32_t child_mesh(hs__gen *g, hs__mb *b, uint32_t parent, const char *name) {
    uint32_t t = b->nt, m = hs__mb_commit(g, b, name);
    hs__gen_node(g, parent, name, NULL, m);
    return t;
}

static uint32_t chair_mesh(hs__gen *g, hs__mb *b, uint32_t *tris) {
    double m[16];
    for (int k = 0; k < 5; k++) {
        double a = 2 * M_PI * k / 5;
        double cpos[3] = {0.3 * cos(a), 0.03, 0.3 * sin(a)}, cr[3] = {0.03, 0.03, 0.03};
        hs__mb_sphere(b, cpos, cr, 3, 4); /* caster */
        hs__mat_try(m, 0, 0, 0, a, 1);
        hs__mb_xf(b, m);
        hs__mb_box(b, 0, 0.06, -0.02, 0.3, 0.09, 0.02); /* leg (along local +x) */
        hs__mb_xf(b, NULL);
    }
    hs__mb_cyl(b, 0, 0, 0.06, 0.25, 0.04, 8, 1);         /* sleeve */
    hs__mb_cyl(b, 0, 0, 0.25, 0.42, 0.025, 8, 1);        /* gas column */
    hs__mb_box(b, -0.22, 0.42, -0.21, 0.22, 0.45, 0.21); /* seat pan */
    hs__mat_t(m, 0, 0.45, 0);
    hs__mb_xf(b, m);
    hs__cushion(b, 0.5, 0.48, 0.08, 12, 12); /* seat */
    /* Back: a cushion stood up (local y -> world +z), tilted back 10 deg. */
    double tilt = 80.0 * M_PI / 180.0, c = cos(tilt), sn = sin(tilt);
    double bm[16] = {1, 0, 0, 0, 0, -sn, c, 0, 0, c, sn, 0, 0, 0.84, -0.30, 1};
    hs__mb_xf(b, bm);
    hs__pad(b, 0.46, 0.52, 0.06, 12, 14);
    hs__mb_xf(b, NULL);
    hs__mb_box(b, -0.03, 0.45, -0.3, 0.03, 0.62, -0.26); /* back bar */
    for (int s = -1; s <= 1; s += 2) {
        hs__mb_box(b, s * 0.25 - 0.015, 0.45, -0.02, s * 0.25 + 0.015, 0.65, 0.02);
        hs__mat_t(m, s * 0.25, 0.65, 0.02);
        hs__mb_xf(b, m);
        hs__cushion(b, 0.07, 0.26, 0.03, 2, 6);
        hs__mb_xf(b, NULL);
    }
    *tris = b->nt;
    return hs__mb_commit(g, b, "chair");
}

/* A place setting at (x, z) facing +z rotated by yaw: laptop, glass,
 * notepad, microphone (204 triangles). */
static void setting(hs__mb *b, double x, double z, double yaw, double top) {
    double m[16];
    hs__mat_try(m, x, top, z, yaw, 1);
    hs__mb_xf(b, m);
    hs__mb_box(b, -0.17, 0, -0.12, 0.17, 0.02, 0.12);     /* laptop base */
    hs__mb_box(b, -0.17, 0.02, -0.13, 0.17, 0.24, -0.12); /* screen */
    hs__mb_cyl(b, 0.28, 0.05, 0, 0.12, 0.035, 16, 1);     /* glass */
    hs__mb_box(b, -0.42, 0, -0.05, -0.22, 0.01, 0.2);     /* notepad */
    hs__mb_cyl(b, 0.05, -0.3, 0, 0.02, 0.05, 12, 1);      /* mic base */
    hs__mb_cyl(b, 0.05, -0.3, 0.02, 0.32, 0.006, 8, 0);   /* gooseneck */
    double hc[3] = {0.05, 0.34, -0.3}, hr[3] = {0.02, 0.03, 0.02};
    hs__mb_sphere(b, hc, hr, 4, 8); /* mic head */
    hs__mb_xf(b, NULL);
}

static void jug(hs__mb *b, double x, double z, double top) {
    hs__mb_cyl(b, x, z, top, top + 0.25, 0.07, 24, 1);
    hs__mb_box(b, x + 0.07, top + 0.06, z - 0.01, x + 0.11, top + 0.2, z + 0.01);
}

typedef struct ttype {
    uint32_t node, tris; /* shared table subtree (frame + setting) */
    uint32_t nchairs;
    double chair[8][3]; /* x, z, yaw of each chair */
} ttype;

static ttype rect_table(hs__gen *g, hs__mb *b) {
    ttype t;
    memset(&t, 0, sizeof t);
    t.node = hs__gen_node(g, HS_NONE, "table-rect", NULL, HS_NONE);
    const double L = 3.6, Wd = 1.4, top = 0.74;
    /* Veneer top (tessellated) over a board. */
    double to[3] = {-L / 2, top, Wd / 2}, tu[3] = {L, 0, 0}, tv[3] = {0, 0, -Wd};
    hs__mb_panel(b, to, tu, tv, 24, 8);
    hs__mb_box(b, -L / 2, top - 0.04, -Wd / 2, L / 2, top - 0.001, Wd / 2);
    hs__mb_box(b, -L / 2 - 0.02, top - 0.06, -Wd / 2 - 0.02, L / 2 + 0.02, top - 0.04,
               -Wd / 2 + 0.02);
    hs__mb_box(b, -L / 2 - 0.02, top - 0.06, Wd / 2 - 0.02, L / 2 + 0.02, top - 0.04,
               Wd / 2 + 0.02);
    hs__mb_box(b, -L / 2 - 0.02, top - 0.06, -Wd / 2, -L / 2 + 0.02, top - 0.04, Wd / 2);
    hs__mb_box(b, L / 2 - 0.02, top - 0.06, -Wd / 2, L / 2 + 0.02, top - 0.04, Wd / 2);
    for (int k = 0; k < 4; k++) {
        double x = (k & 1) ? L / 2 - 0.15 : -L / 2 + 0.15,
               z = (k & 2) ? Wd / 2 - 0.15 : -Wd / 2 + 0.15;
        hs__mb_cyl(b, x, z, 0, top - 0.06, 0.04, 16, 1);
    }
    hs__mb_box(b, -L / 2 + 0.15, top - 0.16, -Wd / 2 + 0.12, L / 2 - 0.15, top - 0.06,
               -Wd / 2 + 0.14);
    hs__mb_box(b, -L / 2 + 0.15, top - 0.16, Wd / 2 - 0.14, L / 2 - 0.15, top - 0.06,
               Wd / 2 - 0.12);
    hs__mb_box(b, -L / 2 + 0.3, 0.3, -0.01, L / 2 - 0.3, top - 0.16, 0.01); /* modesty panel */
    t.tris += child_mesh(g, b, t.node, "table-rect/frame");
    t.nchairs = 8;
    for (int i = 0; i < 3; i++) {
        double x = -1.2 + 1.2 * i;
        t.chair[i][0] = x;
        t.chair[i][1] = -1.2;
        t.chair[i][2] = 0;
        t.chair[3 + i][0] = x;
        t.chair[3 + i][1] = 1.2;
        t.chair[3 + i][2] = M_PI;
    }
    t.chair[6][0] = -2.3;
    t.chair[6][1] = 0;
    t.chair[6][2] = 0.5 * M_PI;
    t.chair[7][0] = 2.3;
    t.chair[7][1] = 0;
    t.chair[7][2] = -0.5 * M_PI;
    for (uint32_t c = 0; c < t.nchairs; c++) {
        /* The setting in front of the chair, on the table. */
        double yaw = t.chair[c][2];
        double fx = sin(yaw), fz = cos(yaw);
        double d = c < 6 ? 0.9 : 1.15;
        setting(b, t.chair[c][0] + d * fx, t.chair[c][1] + d * fz, yaw, top);
    }
    jug(b, -0.6, 0, top);
    jug(b, 0.6, 0, top);
    t.tris += child_mesh(g, b, t.node, "table-rect/setting");
    return t;
}

static ttype round_table(hs__gen *g, hs__mb *b) {
    ttype t;
    memset(&t, 0, sizeof t);
    t.node = hs__gen_node(g, HS_NONE, "table-round", NULL, HS_NONE);
    const double R = 0.9, top = 0.74;
    hs__mb_cyl(b, 0, 0, top - 0.04, top, R, 48, 1);
    hs__mb_cyl(b, 0, 0, 0.05, top - 0.04, 0.06, 24, 1);
    hs__mb_cone(b, 0, 0, 0, 0.05, 0.35, 0.3, 24, 1);
    t.tris += child_mesh(g, b, t.node, "table-round/frame");
    t.nchairs = 6;
    for (uint32_t c = 0; c < 6; c++) {
        double a = 2 * M_PI * c / 6;
        /* Chair at radius 1.35 facing the centre. */
        t.chair[c][0] = 1.35 * sin(a);
        t.chair[c][1] = 1.35 * cos(a);
        t.chair[c][2] = a + M_PI;
        setting(b, 0.55 * sin(a), 0.55 * cos(a), a + M_PI, top);
    }
    jug(b, 0, 0, top);
    t.tris += child_mesh(g, b, t.node, "table-round/setting");
    return t;
}

static uint32_t lamp_mesh(hs__gen *g, hs__mb *b, uint32_t *tris) {
    /* Hangs from y = 0 (the ceiling) down. */
    hs__mb_cyl(b, 0, 0, -0.05, 0, 0.08, 16, 1);
    hs__mb_cyl(b, 0, 0, -3.6, -0.05, 0.005, 6, 0);
    hs__mb_cone(b, 0, 0, -3.9, -3.6, 0.35, 0.08, 32, 0);
    double c[3] = {0, -3.75, 0}, r[3] = {0.07, 0.09, 0.07};
    hs__mb_sphere(b, c, r, 8, 16);
    *tris = b->nt;
    return hs__mb_commit(g, b, "lamp");
}

static uint32_t shelf_mesh(hs__gen *g, hs__mb *b, const char *name, uint32_t *tris) {
    const double W = 2.0, D = 0.4, H = 2.2;
    hs__mb_box(b, -W / 2, 0, 0, -W / 2 + 0.03, H, D);
    hs__mb_box(b, W / 2 - 0.03, 0, 0, W / 2, H, D);
    hs__mb_box(b, -W / 2, 0, 0, W / 2, H, 0.01); /* back (against the wall) */
    for (int s = 0; s <= 5; s++) {
        double y = s * (H - 0.03) / 5;
        hs__mb_box(b, -W / 2 + 0.03, y, 0.01, W / 2 - 0.03, y + 0.03, D);
    }
    for (int s = 0; s < 5; s++) {
        double y = s * (H - 0.03) / 5 + 0.03, x = -W / 2 + 0.05;
        for (int k = 0; k < 20; k++) {
            double w = hs_rng_range(&g->rng, 0.03, 0.08) * (1.9 / 20 / 0.055);
            double h = hs_rng_range(&g->rng, 0.2, 0.36), d = hs_rng_range(&g->rng, 0.22, 0.34);
            if (x + w > W / 2 - 0.04) w = W / 2 - 0.04 - x;
            if (w < 0.005) w = 0.005;
            hs__mb_box(b, x, y, 0.02, x + w, y + h, 0.02 + d);
            x += w + 0.002;
        }
    }
    *tris = b->nt;
    return hs__mb_commit(g, b, name);
}

/* A grid of kx x kz instances of mesh m (one patch of px x pz) at height
 * y under parent, grouped in rows; returns the triangles made. */
static uint64_t patches(hs__gen *g, uint32_t parent, const char *name, uint32_t m, uint32_t kx,
                        uint32_t kz, double x0, double z0, double px, double pz, double y) {
    char nm[64];
    double mt[16];
    uint32_t grp = hs__gen_node(g, parent, name, NULL, HS_NONE);
    for (uint32_t j = 0; j < kz && HS__GEN_OK(g); j++) {
        snprintf(nm, sizeof nm, "%s/row%u", name, j);
        uint32_t row = hs__gen_node(g, grp, nm, NULL, HS_NONE);
        for (uint32_t i = 0; i < kx; i++) {
            hs__mat_t(mt, x0 + px * i, y, z0 + pz * j);
            hs__gen_node(g, row, NULL, mt, m);
        }
    }
    return HS__GEN_OK(g) ? (uint64_t)kx * kz * g->s->meshes[m].ntris : 0;
}

/* The room shell, sized rw x rd centred on the origin, floor at y = 0:
 * floor, ceiling and walls are patches of about 6 m instanced over the
 * room (mesh sizes do not grow with it), plus one mesh of fittings. */
static void room(hs__gen *g, hs__mb *b, double rw, double rd, uint64_t *left) {
    uint32_t rn = hs__gen_node(g, g->root, "room", NULL, HS_NONE);
    uint32_t kx = (uint32_t)ceil(rw / 6), kz = (uint32_t)ceil(rd / 6);
    double px = rw / kx, pz = rd / kz, mt[16];
    /* Floor: 0.3 m carpet tiles. */
    double fo[3] = {0, 0, 0}, fu[3] = {px, 0, 0}, fv[3] = {0, 0, pz};
    hs__mb_panel(b, fo, fu, fv, 20, 20);
    uint32_t floor = hs__mb_commit(g, b, "room/floor");
    /* Ceiling: 0.6 m tiles and a light troffer per patch. */
    double co[3] = {0, 0, pz}, cu[3] = {px, 0, 0}, cv[3] = {0, 0, -pz};
    hs__mb_panel(b, co, cu, cv, 10, 10);
    hs__mb_box(b, 0.5 * px - 0.6, -0.05, 0.5 * pz - 0.3, 0.5 * px + 0.6, 0, 0.5 * pz + 0.3);
    uint32_t ceiling = hs__mb_commit(g, b, "room/ceiling");
    /* Walls: 0.75 m acoustic panels, one patch per floor patch along it. */
    double wo[3] = {0, 0, 0}, wux[3] = {px, 0, 0}, wuz[3] = {pz, 0, 0}, wv[3] = {0, ROOM_H, 0};
    hs__mb_panel(b, wo, wux, wv, 8, 9);
    uint32_t wall_x = hs__mb_commit(g, b, "room/wall-x");
    hs__mb_panel(b, wo, wuz, wv, 8, 9);
    uint32_t wall_z = hs__mb_commit(g, b, "room/wall-z");
    if (!HS__GEN_OK(g)) return;
    *left -= patches(g, rn, "room/floor", floor, kx, kz, -rw / 2, -rd / 2, px, pz, 0);
    *left -= patches(g, rn, "room/ceiling", ceiling, kx, kz, -rw / 2, -rd / 2, px, pz, ROOM_H);
    uint32_t wn = hs__gen_node(g, rn, "room/walls", NULL, HS_NONE);
    for (int w = 0; w < 4 && HS__GEN_OK(g); w++) {
        /* 0: z = -rd/2 (panels along +x), 1: z = +rd/2, 2: x = -rw/2 (along
         * +z), 3: x = +rw/2. The patch runs along its local +x. */
        uint32_t k = w < 2 ? kx : kz, m = w < 2 ? wall_x : wall_z;
        double step = w < 2 ? px : pz;
        uint32_t side = hs__gen_node(g, wn, NULL, NULL, HS_NONE);
        for (uint32_t i = 0; i < k; i++) {
            switch (w) {
            case 0: hs__mat_try(mt, -rw / 2 + step * i, 0, -rd / 2, 0, 1); break;
            case 1: hs__mat_try(mt, -rw / 2 + step * (i + 1), 0, rd / 2, M_PI, 1); break;
            case 2: hs__mat_try(mt, -rw / 2, 0, -rd / 2 + step * (i + 1), 0.5 * M_PI, 1); break;
            default: hs__mat_try(mt, rw / 2, 0, -rd / 2 + step * i, -0.5 * M_PI, 1); break;
            }
            hs__gen_node(g, side, NULL, mt, m);
            *left -= g->s->meshes[m].ntris;
        }
    }
    /* Fittings: baseboards and crown moulding, windows on +z, doors on -x,
     * a screen and a whiteboard on +x. */
    for (int k = 0; k < 2; k++) {
        double y0 = k ? ROOM_H - 0.12 : 0, y1 = k ? ROOM_H : 0.1;
        hs__mb_box(b, -rw / 2, y0, -rd / 2, rw / 2, y1, -rd / 2 + 0.02);
        hs__mb_box(b, -rw / 2, y0, rd / 2 - 0.02, rw / 2, y1, rd / 2);
        hs__mb_box(b, -rw / 2, y0, -rd / 2, -rw / 2 + 0.02, y1, rd / 2);
        hs__mb_box(b, rw / 2 - 0.02, y0, -rd / 2, rw / 2, y1, rd / 2);
    }
    /* Windows on the +z wall, seen from inside: the facade's normal -z. */
    hs__facade win = {{rw / 2, 0, rd / 2}, 0, -1, 2, -1};
    for (int i = 0; i < 8; i++) hs__window(b, &win, rw * (i + 0.5) / 8, 1.0, 1.6, 2.2, 1);
    hs__facade dw = {{-rw / 2, 0, rd / 2}, 2, -1, 0, 1};
    for (int i = 0; i < 2; i++) {
        double s = rd * (i + 1) / 3;
        hs__fbox(b, &dw, s - 0.55, s + 0.55, 0, 2.2, 0, 0.05); /* leaf */
        hs__fbox(b, &dw, s - 0.65, s - 0.55, 0, 2.3, 0, 0.08); /* frame */
        hs__fbox(b, &dw, s + 0.55, s + 0.65, 0, 2.3, 0, 0.08);
        hs__fbox(b, &dw, s - 0.65, s + 0.65, 2.2, 2.3, 0, 0.08);
    }
    hs__facade sw = {{rw / 2, 0, -rd / 2}, 2, 1, 0, -1};
    hs__fbox(b, &sw, rd / 2 - 2.0, rd / 2 + 2.0, 1.2, 3.6, 0, 0.02); /* screen */
    hs__fbox(b, &sw, rd / 2 - 2.1, rd / 2 + 2.1, 3.6, 3.75, 0, 0.12);
    hs__fbox(b, &sw, rd / 2 + 2.6, rd / 2 + 4.4, 1.0, 2.2, 0, 0.03); /* whiteboard */
    *left -= child_mesh(g, b, rn, "room/fittings");
}

hs_status hs__gen_conference(hs__gen *g) {
    uint64_t n = g->n;
    hs__gen_root(g, "conference");
    hs__mb b;
    hs__mb_init(&b);
    uint32_t chair_t, lamp_t, shelf_t[2];
    uint32_t chair = chair_mesh(g, &b, &chair_t);
    uint32_t lamp = lamp_mesh(g, &b, &lamp_t);
    uint32_t shelf[2];
    shelf[0] = shelf_mesh(g, &b, "shelf/a", &shelf_t[0]);
    shelf[1] = shelf_mesh(g, &b, "shelf/b", &shelf_t[1]);
    ttype tt[2];
    tt[0] = rect_table(g, &b);
    tt[1] = round_table(g, &b);
    if (!HS__GEN_OK(g)) return g->st;
    /* Fittings; floor, ceiling and walls are added per room size below. */
    const uint64_t fit_t = 8 * 12 + 8 * HS__WINDOW_MULLION_TRIS + 2 * 4 * 12 + 3 * 12;
    double cluster_t = (2.0 * (tt[0].tris + 8.0 * chair_t) + (tt[1].tris + 6.0 * chair_t)) / 3.0 +
                       lamp_t;
    double shelf_avg = 0.5 * (shelf_t[0] + shelf_t[1]);

    /* Smallest grid (cols ~ 1.5 rows) whose clusters and shelves hold n. */
    uint32_t cols = 1, rows = 1;
    double rw = 0, rd = 0;
    uint32_t nshelf_x = 0;
    for (;;) {
        rw = cols * PITCH_X + 2 * MARGIN;
        rd = rows * PITCH_Z + 2 * MARGIN;
        nshelf_x = (uint32_t)((rw - 2) / 2.4); /* along the -z wall */
        double kx = ceil(rw / 6), kz = ceil(rd / 6);
        double shell = fit_t + kx * kz * (800.0 + 212.0) + 2.0 * (kx + kz) * 144.0;
        double cap = shell + (double)cols * rows * cluster_t + shelf_avg * nshelf_x;
        if (cap >= (double)n || cols * rows > 4000000u) break;
        if (cols <= 1.5 * rows)
            cols++;
        else
            rows++;
    }
    uint64_t left = n;
    room(g, &b, rw, rd, &left);
    if (!HS__GEN_OK(g)) return g->st;
    if (left > n) return hs__gen_fail(g, HS_ERR_INTERNAL, "conference: room larger than n");

    uint64_t shelves_all = (uint64_t)(shelf_avg * nshelf_x);
    char name[64];
    uint32_t ncl = cols * rows, cl = 0;
    double m[16];
    /* Clusters: whole ones while the shelves still fit behind them, then
     * the shelves, then the elements of further clusters while they fit. */
    uint32_t kinds[3] = {0, 0, 1};
    for (int phase = 0; phase < 2 && HS__GEN_OK(g); phase++) {
        for (; cl < ncl && HS__GEN_OK(g); cl++) {
            const ttype *t = &tt[kinds[hs_rng_below(&g->rng, 3)]];
            uint64_t whole = t->tris + (uint64_t)t->nchairs * chair_t + lamp_t;
            if (phase == 0 && whole + shelves_all > left) break;
            if (phase == 1 && left < chair_t) break;
            uint32_t c = cl % cols, r = cl / cols;
            double cx = -rw / 2 + MARGIN + PITCH_X * (c + 0.5);
            double cz = -rd / 2 + MARGIN + PITCH_Z * (r + 0.5);
            hs__mat_t(m, cx, 0, cz);
            uint32_t cn = hs__gen_node(g, g->root, hs__name(name, sizeof name, "cluster", cl), m,
                                       HS_NONE);
            if (t->tris <= left) {
                hs__gen_link(g, cn, t->node);
                left -= t->tris;
            }
            snprintf(name, sizeof name, "cluster%u/chairs", cl);
            uint32_t chn = HS_NONE;
            for (uint32_t k = 0; k < t->nchairs && chair_t <= left; k++) {
                if (chn == HS_NONE) chn = hs__gen_node(g, cn, name, NULL, HS_NONE);
                /* Pushed back and turned a little, as people leave them. */
                double back = hs_rng_range(&g->rng, 0, 0.15);
                double yaw = t->chair[k][2] + hs_rng_range(&g->rng, -0.35, 0.35);
                double x = t->chair[k][0] - back * sin(t->chair[k][2]);
                double z = t->chair[k][1] - back * cos(t->chair[k][2]);
                hs__mat_try(m, x, 0, z, yaw, 1);
                hs__gen_node(g, chn, NULL, m, chair);
                left -= chair_t;
            }
            if (lamp_t <= left) {
                hs__mat_t(m, 0, ROOM_H, 0);
                hs__gen_node(g, cn, NULL, m, lamp);
                left -= lamp_t;
            }
        }
        if (phase == 0) {
            uint32_t sn = HS_NONE;
            for (uint32_t k = 0; k < nshelf_x && HS__GEN_OK(g); k++) {
                uint32_t which = hs_rng_below(&g->rng, 2);
                if (shelf_t[which] > left) which ^= 1;
                if (shelf_t[which] > left) break;
                if (sn == HS_NONE) sn = hs__gen_node(g, g->root, "shelves", NULL, HS_NONE);
                hs__mat_t(m, -rw / 2 + 1 + 2.4 * (k + 0.5), 0, -rd / 2 + 0.02);
                hs__gen_node(g, sn, NULL, m, shelf[which]);
                left -= shelf_t[which];
            }
        }
    }
    if (left && HS__GEN_OK(g)) {
        /* A rug in front of the screen (slightly above the floor). */
        double o[3] = {rw / 2 - 4.0, 0.01, -1.5}, u[3] = {3.0, 0, 0}, v[3] = {0, 0, 3.0};
        hs__gen_filler(g, g->root, "rug", o, u, v, left);
    }

    double up[3] = {0, 1, 0};
    /* Near: seated at the first cluster's table, looking across it. */
    double x0 = -rw / 2 + MARGIN + PITCH_X * 0.5, z0 = -rd / 2 + MARGIN + PITCH_Z * 0.5;
    double ne[3] = {x0 - 0.3, 1.15, z0 - 2.4}, nt[3] = {x0 + 1.0, 0.7, z0 + 3.0};
    hs__gen_view(g, "near", ne, nt, up, 50);
    double fe[3] = {-rw / 2 + 2.7, ROOM_H - 0.4, -rd / 2 + 0.7}, ft[3] = {0, 0, 0};
    hs__gen_view(g, "far", fe, ft, up, 60);
    return g->st;
}
