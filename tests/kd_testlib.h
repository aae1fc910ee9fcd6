/* tests/kd_testlib.h: scenes and tree checks shared by the kd_scan and
 * kd_hier suites (and the bench_kd_hier timing program).
 *
 * Scenes are built by hand through the scene API, deterministic from their
 * arguments: a courtyard-like grid of instanced buildings (meshes of ~1500
 * triangles with axis-aligned walls: leaf fanout in the thousands), a
 * conference-like room of clustered furniture, triangle soup, a soup under a
 * random (bad) grouping, and a scene of numerically awkward geometry.
 * Checks: structure (planes strictly inside voxels, counts), soundness
 * (every reference's bounds meet its leaf's closed voxel), completeness
 * (every primitive's bounds are covered by leaves referencing it, with the
 * plane rule of hs_sah_side), node-for-node tree equality and C_SAM.
 * All functions abort the test case through the CHECK macros' caller: they
 * return 0 and fill msg on failure. Single-threaded; test use only. */
#ifndef HS_KD_TESTLIB_H
#define HS_KD_TESTLIB_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "builders/kd_validate.h"
#include "builders/kdtree.h"
#include "scenes/hier.h"
#include "scenes/scene.h"

/* ==== scenes ============================================================ */

static inline void tl_translate(double m[16], double x, double y, double z) {
    hs_mat_identity(m);
    m[12] = x;
    m[13] = y;
    m[14] = z;
}

/* Mesh under construction. */
typedef struct tl_mesh {
    float *pos;
    uint32_t *idx;
    uint32_t nv, nt, capv, capt;
} tl_mesh;

static inline uint32_t tl_vert(tl_mesh *m, double x, double y, double z) {
    if (m->nv == m->capv) {
        m->capv = m->capv ? 2 * m->capv : 256;
        m->pos = hs_xrealloc(m->pos, 3 * sizeof(float) * m->capv);
    }
    m->pos[3 * m->nv] = (float)x;
    m->pos[3 * m->nv + 1] = (float)y;
    m->pos[3 * m->nv + 2] = (float)z;
    return m->nv++;
}
static inline void tl_tri(tl_mesh *m, uint32_t a, uint32_t b, uint32_t c) {
    if (m->nt == m->capt) {
        m->capt = m->capt ? 2 * m->capt : 256;
        m->idx = hs_xrealloc(m->idx, 3 * sizeof(uint32_t) * m->capt);
    }
    m->idx[3 * m->nt] = a;
    m->idx[3 * m->nt + 1] = b;
    m->idx[3 * m->nt + 2] = c;
    m->nt++;
}
static inline uint32_t tl_mesh_add(hs_scene *s, tl_mesh *m, const char *name) {
    return hs_scene_add_mesh(s, name, m->nv, m->pos, m->nt, m->idx);
}

/* A grid-tessellated quad: corner o, edges u and v, r x r cells, each vertex
 * pushed along the normal n by jitter * random. */
static inline void tl_quad(tl_mesh *m, const double o[3], const double u[3], const double v[3],
                           const double n[3], int r, double jitter, hs_rng *rng) {
    uint32_t base = m->nv;
    for (int j = 0; j <= r; j++)
        for (int i = 0; i <= r; i++) {
            double a = (double)i / r, b = (double)j / r;
            double d = (jitter > 0 && i > 0 && i < r && j > 0 && j < r)
                           ? jitter * hs_rng_range(rng, -1, 1)
                           : 0;
            tl_vert(m, o[0] + a * u[0] + b * v[0] + d * n[0], o[1] + a * u[1] + b * v[1] + d * n[1],
                    o[2] + a * u[2] + b * v[2] + d * n[2]);
        }
    for (int j = 0; j < r; j++)
        for (int i = 0; i < r; i++) {
            uint32_t p = base + (uint32_t)(j * (r + 1) + i);
            tl_tri(m, p, p + 1, p + (uint32_t)r + 2);
            tl_tri(m, p, p + (uint32_t)r + 2, p + (uint32_t)r + 1);
        }
}

/* A box building [0,w]x[0,d]x[0,h], 6 faces of r x r cells (12 r^2
 * triangles), walls jittered by 'jitter' (0: exact axis-aligned walls). */
static inline void tl_building(tl_mesh *m, double w, double d, double h, int r, double jitter,
                               hs_rng *rng) {
    double o[3], u[3], v[3], n[3];
#define TL_Q(ox, oy, oz, ux, uy, uz, vx, vy, vz, nx, ny, nz) \
    do {                                                     \
        o[0] = ox;                                           \
        o[1] = oy;                                           \
        o[2] = oz;                                           \
        u[0] = ux;                                           \
        u[1] = uy;                                           \
        u[2] = uz;                                           \
        v[0] = vx;                                           \
        v[1] = vy;                                           \
        v[2] = vz;                                           \
        n[0] = nx;                                           \
        n[1] = ny;                                           \
        n[2] = nz;                                           \
        tl_quad(m, o, u, v, n, r, jitter, rng);              \
    } while (0)
    TL_Q(0, 0, 0, w, 0, 0, 0, d, 0, 0, 0, -1); /* floor */
    TL_Q(0, 0, h, w, 0, 0, 0, d, 0, 0, 0, 1);  /* roof */
    TL_Q(0, 0, 0, w, 0, 0, 0, 0, h, 0, -1, 0); /* south */
    TL_Q(0, d, 0, w, 0, 0, 0, 0, h, 0, 1, 0);  /* north */
    TL_Q(0, 0, 0, 0, d, 0, 0, 0, h, -1, 0, 0); /* west */
    TL_Q(w, 0, 0, 0, d, 0, 0, 0, h, 1, 0, 0);  /* east */
#undef TL_Q
}

/* Courtyard-like: 'variants' building meshes of 12 r^2 triangles, instanced
 * on a gx x gy grid grouped in blocks of 4 x 4 instances, on a tessellated
 * ground plane. Triangles: gx * gy * 12 r^2 + 2 * 32^2. */
static inline hs_scene *tl_courtyard(int gx, int gy, int r, uint64_t seed) {
    hs_scene *s = hs_scene_new();
    hs_rng rng;
    hs_rng_seed(&rng, seed);
    enum { NVAR = 4 };
    uint32_t mesh[NVAR];
    for (int k = 0; k < NVAR; k++) {
        tl_mesh m = {0};
        double w = 6 + 2 * k, d = 8 - k, h = 10 + 5 * k;
        tl_building(&m, w, d, h, r, k % 2 ? 0.2 : 0.0, &rng);
        mesh[k] = tl_mesh_add(s, &m, "building");
    }
    tl_mesh g = {0};
    double o[3] = {-5, -5, 0}, u[3] = {gx * 14.0 + 10, 0, 0}, v[3] = {0, gy * 14.0 + 10, 0},
           n[3] = {0, 0, 1};
    tl_quad(&g, o, u, v, n, 32, 0, &rng);
    uint32_t ground = tl_mesh_add(s, &g, "ground");
    uint32_t root = hs_scene_add_node(s, "courtyard", NULL, ground);
    for (int by = 0; by < gy; by += 4)
        for (int bx = 0; bx < gx; bx += 4) {
            uint32_t blk = hs_scene_add_node(s, "block", NULL, HS_NONE);
            hs_scene_add_child(s, root, blk);
            for (int y = by; y < by + 4 && y < gy; y++)
                for (int x = bx; x < bx + 4 && x < gx; x++) {
                    double t[16];
                    tl_translate(t, x * 14.0, y * 14.0, 0);
                    uint32_t k = hs_rng_below(&rng, NVAR);
                    hs_scene_add_child(s, blk, hs_scene_add_node(s, NULL, t, mesh[k]));
                }
        }
    hs_scene_add_root(s, root);
    return s;
}

/* A closed box of 12 triangles [x0,x1]x[y0,y1]x[z0,z1] appended to m. */
static inline void tl_box(tl_mesh *m, double x0, double y0, double z0, double x1, double y1,
                          double z1) {
    uint32_t b = m->nv;
    for (int i = 0; i < 8; i++) tl_vert(m, i & 1 ? x1 : x0, i & 2 ? y1 : y0, i & 4 ? z1 : z0);
    static const int f[12][3] = {{0, 1, 3}, {0, 3, 2}, {4, 6, 7}, {4, 7, 5}, {0, 4, 5}, {0, 5, 1},
                                 {2, 3, 7}, {2, 7, 6}, {0, 2, 6}, {0, 6, 4}, {1, 5, 7}, {1, 7, 3}};
    for (int i = 0; i < 12; i++) tl_tri(m, b + f[i][0], b + f[i][1], b + f[i][2]);
}

/* Conference-like: a room (inward walls) holding ntables groups of a table
 * and 'chairs' chairs, each chair a mesh of tessellated boxes (~'res'
 * detail), grouped per table; triangles grow with ntables * chairs * res^2. */
static inline hs_scene *tl_conference(int ntables, int chairs, int res, uint64_t seed) {
    hs_scene *s = hs_scene_new();
    hs_rng rng;
    hs_rng_seed(&rng, seed);
    tl_mesh ch = {0};
    { /* chair: seat, back, 4 legs, tessellated */
        double o[3], u[3], v[3], n[3] = {0, 0, 1};
        o[0] = 0;
        o[1] = 0;
        o[2] = 0.45;
        u[0] = 0.45;
        u[1] = 0;
        u[2] = 0;
        v[0] = 0;
        v[1] = 0.45;
        v[2] = 0;
        tl_quad(&ch, o, u, v, n, res, 0.005, &rng);
        o[2] = 0.5;
        tl_quad(&ch, o, u, v, n, res, 0.005, &rng);
        double o2[3] = {0, 0.45, 0.5}, u2[3] = {0.45, 0, 0}, v2[3] = {0, 0, 0.5}, n2[3] = {0, 1, 0};
        tl_quad(&ch, o2, u2, v2, n2, res, 0.005, &rng);
        for (int l = 0; l < 4; l++) {
            double lx = l & 1 ? 0.4 : 0.0, ly = l & 2 ? 0.4 : 0.0;
            tl_box(&ch, lx, ly, 0, lx + 0.05, ly + 0.05, 0.45);
        }
    }
    uint32_t chair = tl_mesh_add(s, &ch, "chair");
    tl_mesh tb = {0};
    {
        double o[3] = {0, 0, 0.75}, u[3] = {2, 0, 0}, v[3] = {0, 1, 0}, n[3] = {0, 0, 1};
        tl_quad(&tb, o, u, v, n, 2 * res, 0.0, &rng);
        for (int l = 0; l < 4; l++) {
            double lx = l & 1 ? 1.9 : 0.0, ly = l & 2 ? 0.9 : 0.0;
            tl_box(&tb, lx, ly, 0, lx + 0.1, ly + 0.1, 0.75);
        }
    }
    uint32_t table = tl_mesh_add(s, &tb, "table");
    int side = (int)ceil(sqrt((double)ntables));
    double W = side * 4.0 + 2, H = 3.5;
    tl_mesh room = {0};
    {
        double o[3] = {0, 0, 0}, n[3] = {0, 0, 1};
        double ux[3] = {W, 0, 0}, vy[3] = {0, W, 0}, vz[3] = {0, 0, H};
        tl_quad(&room, o, ux, vy, n, 16, 0, &rng); /* floor */
        double oc[3] = {0, 0, H};
        tl_quad(&room, oc, ux, vy, n, 16, 0, &rng); /* ceiling */
        tl_quad(&room, o, ux, vz, n, 16, 0, &rng);  /* walls */
        double on[3] = {0, W, 0};
        tl_quad(&room, on, ux, vz, n, 16, 0, &rng);
        tl_quad(&room, o, vy, vz, n, 16, 0, &rng);
        double oe[3] = {W, 0, 0};
        tl_quad(&room, oe, vy, vz, n, 16, 0, &rng);
    }
    uint32_t rm = tl_mesh_add(s, &room, "room");
    uint32_t root = hs_scene_add_node(s, "conference", NULL, rm);
    for (int t = 0; t < ntables; t++) {
        double gx = 1 + (t % side) * 4.0 + hs_rng_range(&rng, 0, 0.5);
        double gy = 1 + (t / side) * 4.0 + hs_rng_range(&rng, 0, 0.5);
        double m[16];
        tl_translate(m, gx, gy, 0);
        uint32_t grp = hs_scene_add_node(s, "group", m, HS_NONE);
        hs_scene_add_child(s, root, grp);
        tl_translate(m, 0.3, 0.6, 0);
        hs_scene_add_child(s, grp, hs_scene_add_node(s, NULL, m, table));
        for (int c = 0; c < chairs; c++) {
            double cx = 0.2 + (c % (chairs / 2 > 0 ? chairs / 2 : 1)) * 0.6;
            double cy = c < chairs / 2 ? 0.0 : 1.85;
            tl_translate(m, cx, cy, 0);
            hs_scene_add_child(s, grp, hs_scene_add_node(s, NULL, m, chair));
        }
    }
    hs_scene_add_root(s, root);
    return s;
}

/* n random triangles of size ~'size' in [0,100]^3, split into 'groups'
 * meshes under one root. groups = 1: pure soup (one mesh of fanout n).
 * random_groups = 1: each triangle's mesh is chosen at random, so every
 * mesh spans the whole scene (a deliberately bad hierarchy). */
static inline hs_scene *tl_soup(uint32_t n, uint32_t groups, int random_groups, double size,
                                uint64_t seed) {
    hs_scene *s = hs_scene_new();
    hs_rng rng;
    hs_rng_seed(&rng, seed);
    tl_mesh *ms = hs_xcalloc(groups, sizeof(tl_mesh));
    for (uint32_t i = 0; i < n; i++) {
        uint32_t g = random_groups ? hs_rng_below(&rng, groups)
                                   : (uint32_t)((uint64_t)i * groups / n);
        double cx = hs_rng_range(&rng, 0, 100), cy = hs_rng_range(&rng, 0, 100),
               cz = hs_rng_range(&rng, 0, 100);
        if (!random_groups && groups > 1) {
            /* spatially coherent groups: slab g of x */
            cx = (g + hs_rng_unit(&rng)) * 100.0 / groups;
        }
        uint32_t a = tl_vert(&ms[g], cx + size * hs_rng_range(&rng, -1, 1),
                             cy + size * hs_rng_range(&rng, -1, 1),
                             cz + size * hs_rng_range(&rng, -1, 1));
        uint32_t b = tl_vert(&ms[g], cx + size * hs_rng_range(&rng, -1, 1),
                             cy + size * hs_rng_range(&rng, -1, 1),
                             cz + size * hs_rng_range(&rng, -1, 1));
        uint32_t c = tl_vert(&ms[g], cx + size * hs_rng_range(&rng, -1, 1),
                             cy + size * hs_rng_range(&rng, -1, 1),
                             cz + size * hs_rng_range(&rng, -1, 1));
        tl_tri(&ms[g], a, b, c);
    }
    uint32_t root = hs_scene_add_node(s, "soup", NULL, HS_NONE);
    for (uint32_t g = 0; g < groups; g++) {
        if (!ms[g].nt) {
            hs_free(ms[g].pos);
            hs_free(ms[g].idx);
            continue;
        }
        uint32_t m = tl_mesh_add(s, &ms[g], NULL);
        hs_scene_add_child(s, root, hs_scene_add_node(s, NULL, NULL, m));
    }
    hs_free(ms);
    hs_scene_add_root(s, root);
    return s;
}

/* Awkward geometry: axis-aligned planar sheets (several coplanar layers,
 * one on the scene boundary), coincident duplicates, zero-area triangles
 * (points and segments), slivers, a far-away offset instance. */
static inline hs_scene *tl_hard(uint64_t seed) {
    hs_scene *s = hs_scene_new();
    hs_rng rng;
    hs_rng_seed(&rng, seed);
    tl_mesh m = {0};
    double n[3] = {0, 0, 1};
    for (int layer = 0; layer < 3; layer++) {
        double o[3] = {0, 0, layer * 2.5}, u[3] = {10, 0, 0}, v[3] = {0, 10, 0};
        tl_quad(&m, o, u, v, n, 8, 0, &rng); /* z = 0 is the scene boundary */
    }
    { /* vertical sheets at x = 5 (shared by many triangles) */
        double o[3] = {5, 0, 0}, u[3] = {0, 10, 0}, v[3] = {0, 0, 5}, nx[3] = {1, 0, 0};
        tl_quad(&m, o, u, v, nx, 10, 0, &rng);
        tl_quad(&m, o, u, v, nx, 10, 0, &rng); /* coincident duplicate sheet */
    }
    for (int i = 0; i < 200; i++) { /* zero-area: points and segments */
        double x = hs_rng_range(&rng, 0, 10), y = hs_rng_range(&rng, 0, 10),
               z = hs_rng_range(&rng, 0, 5);
        uint32_t a = tl_vert(&m, x, y, z);
        uint32_t b = i % 2 ? tl_vert(&m, x + 1, y, z) : a;
        tl_tri(&m, a, b, a);
    }
    for (int i = 0; i < 200; i++) { /* slivers */
        double x = hs_rng_range(&rng, 0, 10), y = hs_rng_range(&rng, 0, 10),
               z = hs_rng_range(&rng, 0, 5);
        uint32_t a = tl_vert(&m, x, y, z), b = tl_vert(&m, x + 3, y + 1e-5, z),
                 c = tl_vert(&m, x + 6, y, z + 1e-6);
        tl_tri(&m, a, b, c);
    }
    uint32_t me = tl_mesh_add(s, &m, "hard");
    uint32_t root = hs_scene_add_node(s, "hard", NULL, me);
    double t[16];
    tl_translate(t, 1e5, -3e4, 7e3); /* far instance: coarse float spacing */
    hs_scene_add_child(s, root, hs_scene_add_node(s, NULL, t, me));
    hs_scene_add_root(s, root);
    return s;
}

static inline hs_hier *tl_hier(hs_scene *s, uint32_t mesh_group) {
    hs_err err;
    hs_hier *h = NULL;
    hs_hier_opts o = {mesh_group};
    if (hs_scene_validate(s, &err) != HS_OK || hs_hier_from_scene(s, &o, &h, &err) != HS_OK) {
        fprintf(stderr, "scene: %s\n", err.msg);
        return NULL;
    }
    return h;
}

/* ==== checks ============================================================ */

typedef struct tl_stats {
    uint64_t inner, leaves, refs, unbuilt, depth_max, empty_leaves;
} tl_stats;

/* Structure and soundness over the built part of the tree. */
static inline int tl_walk(const hs_kd_tree *t, const hs_kd_node *n, hs_aabb vox, unsigned depth,
                          tl_stats *st, char *msg) {
    uint32_t k = hs_kd_kind(n);
    if (depth > st->depth_max) st->depth_max = depth;
    if (k == HS_KD_UNBUILT) {
        st->unbuilt++;
        return 1;
    }
    if (k == HS_KD_LEAF) {
        st->leaves++;
        st->refs += n->u.count;
        if (!n->u.count) st->empty_leaves++;
        for (uint32_t i = 0; i < n->u.count; i++) {
            uint32_t p = n->p.refs[i];
            if (p >= t->hier->ntris) {
                sprintf(msg, "leaf at depth %u references primitive %u of %u", depth, p,
                        t->hier->ntris);
                return 0;
            }
            if (!hs_aabb_overlaps(hs_tri_bounds(&t->hier->tris[p]), vox)) {
                sprintf(msg, "leaf at depth %u: primitive %u misses the voxel", depth, p);
                return 0;
            }
            for (uint32_t j = 0; j < i; j++)
                if (n->p.refs[j] == p) {
                    sprintf(msg, "leaf at depth %u references %u twice", depth, p);
                    return 0;
                }
        }
        return 1;
    }
    if (k > 2) {
        sprintf(msg, "node kind %u", k);
        return 0;
    }
    st->inner++;
    float lo = hs_vget(vox.lo, (int)k), hi = hs_vget(vox.hi, (int)k);
    if (!(n->u.split > lo && n->u.split < hi)) {
        sprintf(msg, "plane %g on axis %u outside voxel [%g, %g] at depth %u", (double)n->u.split,
                k, (double)lo, (double)hi, depth);
        return 0;
    }
    if (depth >= t->params.max_depth) {
        sprintf(msg, "inner node at depth %u >= cap %u", depth, t->params.max_depth);
        return 0;
    }
    hs_aabb a, b;
    hs_aabb_split(vox, (int)k, n->u.split, &a, &b);
    return tl_walk(t, &n->p.child[0], a, depth + 1, st, msg) &&
           tl_walk(t, &n->p.child[1], b, depth + 1, st, msg);
}

/* Completeness of one primitive: its bounds (clipped) below the plane must
 * be covered below, above it above, lying in it on one side at least. */
static inline int tl_covered(const hs_kd_node *n, hs_aabb b, uint32_t p) {
    uint32_t k = hs_kd_kind(n);
    if (k == HS_KD_UNBUILT) return 1;
    if (k == HS_KD_LEAF) {
        for (uint32_t i = 0; i < n->u.count; i++)
            if (n->p.refs[i] == p) return 1;
        return 0;
    }
    float s = n->u.split, lo = hs_vget(b.lo, (int)k), hi = hs_vget(b.hi, (int)k);
    hs_aabb bl = b, bh = b;
    if (k == 0) {
        bl.hi.x = hs_minf(bl.hi.x, s);
        bh.lo.x = hs_maxf(bh.lo.x, s);
    } else if (k == 1) {
        bl.hi.y = hs_minf(bl.hi.y, s);
        bh.lo.y = hs_maxf(bh.lo.y, s);
    } else {
        bl.hi.z = hs_minf(bl.hi.z, s);
        bh.lo.z = hs_maxf(bh.lo.z, s);
    }
    if (lo == s && hi == s)
        return tl_covered(&n->p.child[0], bl, p) || tl_covered(&n->p.child[1], bh, p);
    if (lo < s && !tl_covered(&n->p.child[0], bl, p)) return 0;
    if (hi > s && !tl_covered(&n->p.child[1], bh, p)) return 0;
    return 1;
}

/* Full validation: structure, counts, soundness, completeness; then the
 * project's validator (builders/kd_validate.h) on top. */
static inline int tl_validate_own(const hs_kd_tree *t, char *msg);
static inline int tl_validate(const hs_kd_tree *t, char *msg) {
    if (!tl_validate_own(t, msg)) return 0;
    hs_err err;
    if (hs_kd_validate(t, 0, &err) != HS_OK) {
        snprintf(msg, 512, "hs_kd_validate: %.480s", err.msg);
        return 0;
    }
    return 1;
}
static inline int tl_validate_own(const hs_kd_tree *t, char *msg) {
    tl_stats st;
    memset(&st, 0, sizeof st);
    msg[0] = 0;
    if (!tl_walk(t, t->root, t->bounds, 0, &st, msg)) return 0;
    if (st.inner + st.leaves != t->nodes || st.leaves != t->leaves || st.refs != t->refs ||
        st.unbuilt != t->unbuilt) {
        sprintf(msg,
                "counts: walk %llu inner + %llu leaves, %llu refs, %llu unbuilt; tree "
                "%llu nodes, %llu leaves, %llu refs, %llu unbuilt",
                (unsigned long long)st.inner, (unsigned long long)st.leaves,
                (unsigned long long)st.refs, (unsigned long long)st.unbuilt,
                (unsigned long long)t->nodes, (unsigned long long)t->leaves,
                (unsigned long long)t->refs, (unsigned long long)t->unbuilt);
        return 0;
    }
    for (uint32_t p = 0; p < t->hier->ntris; p++) {
        hs_aabb b = hs_aabb_intersect(hs_tri_bounds(&t->hier->tris[p]), t->bounds);
        if (!tl_covered(t->root, b, p)) {
            sprintf(msg, "primitive %u is not covered by the leaves its bounds reach", p);
            return 0;
        }
    }
    return 1;
}

static inline int tl_cmp_u32(const void *a, const void *b) {
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : x > y;
}

/* Same planes and leaves holding the same primitive sets (any order). */
static inline int tl_same_sets(const hs_kd_node *a, const hs_kd_node *b, char *msg) {
    uint32_t ka = hs_kd_kind(a), kb = hs_kd_kind(b);
    if (ka != kb) {
        sprintf(msg, "kinds differ: %u vs %u", ka, kb);
        return 0;
    }
    if (ka == HS_KD_LEAF) {
        uint32_t n = a->u.count;
        if (n != b->u.count) {
            sprintf(msg, "leaves differ (%u vs %u refs)", n, b->u.count);
            return 0;
        }
        uint32_t *x = hs_xmalloc((n + 1) * sizeof *x), *y = hs_xmalloc((n + 1) * sizeof *y);
        if (n) {
            memcpy(x, a->p.refs, n * sizeof *x);
            memcpy(y, b->p.refs, n * sizeof *y);
        }
        qsort(x, n, sizeof *x, tl_cmp_u32);
        qsort(y, n, sizeof *y, tl_cmp_u32);
        int same = !n || memcmp(x, y, n * sizeof *x) == 0;
        hs_free(x);
        hs_free(y);
        if (!same) sprintf(msg, "leaves of %u refs hold different primitives", n);
        return same;
    }
    if (ka == HS_KD_UNBUILT) return 1;
    if (a->u.split != b->u.split) {
        sprintf(msg, "planes differ: %g vs %g", (double)a->u.split, (double)b->u.split);
        return 0;
    }
    return tl_same_sets(&a->p.child[0], &b->p.child[0], msg) &&
           tl_same_sets(&a->p.child[1], &b->p.child[1], msg);
}

/* Node-for-node equality of two trees (both fully built). */
static inline int tl_same_node(const hs_kd_node *a, const hs_kd_node *b, char *msg) {
    uint32_t ka = hs_kd_kind(a), kb = hs_kd_kind(b);
    if (ka != kb) {
        sprintf(msg, "kinds differ: %u vs %u", ka, kb);
        return 0;
    }
    if (ka == HS_KD_LEAF) {
        if (a->u.count != b->u.count ||
            (a->u.count && memcmp(a->p.refs, b->p.refs, a->u.count * sizeof(uint32_t)))) {
            sprintf(msg, "leaves differ (%u vs %u refs)", a->u.count, b->u.count);
            return 0;
        }
        return 1;
    }
    if (ka == HS_KD_UNBUILT) return 1;
    if (a->u.split != b->u.split) {
        sprintf(msg, "planes differ: %g vs %g", (double)a->u.split, (double)b->u.split);
        return 0;
    }
    return tl_same_node(&a->p.child[0], &b->p.child[0], msg) &&
           tl_same_node(&a->p.child[1], &b->p.child[1], msg);
}

/* C_SAM: the root's recursive SAH cost (builders/sah.h). */
static inline double tl_csam_node(const hs_kd_node *n, hs_aabb vox, const hs_sah *s) {
    uint32_t k = hs_kd_kind(n);
    if (k == HS_KD_LEAF) return hs_sah_leaf(s, n->u.count);
    if (k > 2) return 0;
    hs_aabb a, b;
    hs_aabb_split(vox, (int)k, n->u.split, &a, &b);
    double A = hs_aabb_area(vox);
    double pa = A > 0 ? hs_aabb_area(a) / A : 0.5, pb = A > 0 ? hs_aabb_area(b) / A : 0.5;
    return s->c_i + pa * tl_csam_node(&n->p.child[0], a, s) +
           pb * tl_csam_node(&n->p.child[1], b, s);
}
static inline double tl_csam(const hs_kd_tree *t) {
    return tl_csam_node(t->root, t->bounds, &t->params.sah);
}

#endif
