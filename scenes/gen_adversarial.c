/* scenes/gen_adversarial.c: the structure-adversarial families: soup (no
 * hierarchy), random (a hierarchy that is a bad sort), chain (fanout-1
 * chains), wide (one node of fanout n) and overlap (siblings whose boxes
 * all cover the scene). Geometry is simple on purpose: what is hard here is
 * the hierarchy. All are Y-up in a box of about 100 m. */
#include "gen_internal.h"
#include "progress.h"

#include <math.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Views on a cube [0, L]^3: far from a corner above, near close to the
 * middle of the -z face. */
static void cube_views(hs__gen *g, double L) {
    double up[3] = {0, 1, 0};
    double c[3] = {0.5 * L, 0.5 * L, 0.5 * L};
    double far_eye[3] = {1.6 * L, 1.3 * L, -1.1 * L};
    hs__gen_view(g, "far", far_eye, c, up, 45);
    double near_eye[3] = {0.45 * L, 0.55 * L, -0.12 * L};
    double near_t[3] = {0.5 * L, 0.5 * L, 0.3 * L};
    hs__gen_view(g, "near", near_eye, near_t, up, 50);
}

/* A random rotation (uniform quaternion, Shoemake) with scale s and
 * translation t, as a column-major matrix. */
static void random_rigid(hs_rng *r, const double t[3], double s, double m[16]) {
    double u1 = hs_rng_unit(r), u2 = 2 * M_PI * hs_rng_unit(r), u3 = 2 * M_PI * hs_rng_unit(r);
    double a = sqrt(1 - u1), b = sqrt(u1);
    double q[4] = {a * sin(u2), a * cos(u2), b * sin(u3), b * cos(u3)};
    double sc[3] = {s, s, s};
    hs_mat_from_trs(t, q, sc, m);
}

/* ==== soup ============================================================ */

/* One root node holding one mesh of n independent small triangles placed
 * uniformly in a 100 m cube, sized to the mean spacing: no hierarchy. */
hs_status hs__gen_soup(hs__gen *g) {
    const double L = 100;
    uint64_t n = g->n;
    double d = L / cbrt((double)n); /* mean spacing */
    hs__mb b;
    hs__mb_init(&b);
    hs__mb_reserve(&b, 3 * n, n);
    hs_prog pr;
    hs_prog_init(&pr, "gen soup (triangles)", n, 0);
    for (uint64_t i = 0; i < n && !b.oom; i++) {
        double c[3]; /* one draw per statement: initializers are unsequenced */
        c[0] = hs_rng_range(&g->rng, 0, L);
        c[1] = hs_rng_range(&g->rng, 0, L);
        c[2] = hs_rng_range(&g->rng, 0, L);
        double r = d * hs_rng_range(&g->rng, 0.2, 0.8);
        uint32_t v[3];
        for (int k = 0; k < 3; k++) {
            /* A random direction (Marsaglia) times r. */
            double x, y, s;
            do {
                x = hs_rng_range(&g->rng, -1, 1);
                y = hs_rng_range(&g->rng, -1, 1);
                s = x * x + y * y;
            } while (s >= 1 || s == 0);
            double f = 2 * sqrt(1 - s);
            v[k] = hs__mb_v(&b, c[0] + r * x * f, c[1] + r * y * f, c[2] + r * (1 - 2 * s));
        }
        hs__mb_t(&b, v[0], v[1], v[2]);
        if ((i & 0xFFFF) == 0) hs_prog_set(&pr, i);
    }
    hs_prog_end(&pr);
    uint32_t m = hs__mb_commit(g, &b, "soup");
    g->root = hs__gen_node(g, HS_NONE, "soup", NULL, m);
    if (g->root != HS_NONE && hs_scene_add_root(g->s, g->root) != HS_OK)
        hs__gen_fail(g, HS_ERR_NOMEM, "out of memory");
    cube_views(g, L);
    return g->st;
}

/* ==== random ========================================================== */

/* The geometry is a grid of spheres (RND_T triangles each); triangle i of
 * the scene is triangle i % RND_T of sphere i / RND_T. A random permutation
 * deals the triangles into meshes of 64-256, and a random tree of fanout
 * 2-8 groups the meshes: every mesh's box covers nearly the whole scene. */
#define RND_LAT 6u
#define RND_LON 10u
#define RND_T (2u * RND_LON * (RND_LAT - 1))

hs_status hs__gen_random(hs__gen *g) {
    const double L = 100;
    uint64_t n = g->n;
    uint64_t nobj = (n + RND_T - 1) / RND_T;
    uint64_t side = 1;
    while (side * side * side < nobj) side++;
    double sp = L / (double)side;

    /* Template sphere (unit radius). */
    hs__mb t;
    hs__mb_init(&t);
    double c0[3] = {0, 0, 0}, r1[3] = {1, 1, 1};
    hs__mb_sphere(&t, c0, r1, RND_LAT, RND_LON);
    if (t.oom || t.nt != RND_T) {
        hs__mb_free(&t);
        return hs__gen_fail(g, HS_ERR_NOMEM, "out of memory");
    }
    uint32_t *perm = hs_trymalloc(sizeof(uint32_t) * n);
    if (!perm) {
        hs__mb_free(&t);
        return hs__gen_fail(g, HS_ERR_NOMEM, "out of memory (%llu triangles)",
                            (unsigned long long)n);
    }
    for (uint64_t i = 0; i < n; i++) perm[i] = (uint32_t)i;
    for (uint64_t i = n; i > 1; i--) {
        uint32_t j = hs_rng_below(&g->rng, (uint32_t)i);
        uint32_t x = perm[i - 1];
        perm[i - 1] = perm[j];
        perm[j] = x;
    }
    uint64_t seed_obj = hs_rng_next(&g->rng);

    /* Meshes, as leaf nodes not yet linked. */
    uint32_t cap = 1024, nleaf = 0;
    uint32_t *level = hs_trymalloc(sizeof(uint32_t) * cap);
    if (!level) hs__gen_fail(g, HS_ERR_NOMEM, "out of memory");
    uint64_t at = 0;
    while (at < n && HS__GEN_OK(g)) {
        uint64_t sz = 64 + hs_rng_below(&g->rng, 193);
        if (sz > n - at) sz = n - at;
        hs__mb b;
        hs__mb_init(&b);
        hs__mb_reserve(&b, 3 * sz, sz);
        for (uint64_t k = 0; k < sz; k++) {
            uint32_t tri = perm[at + k];
            uint64_t o = tri / RND_T, ti = tri % RND_T;
            /* Sphere o: grid cell, jitter and radius from its own stream. */
            hs_rng orng;
            hs_rng_seed(&orng, seed_obj ^ (o * 0x9E3779B97F4A7C15ull));
            double cx = sp * ((double)(o % side) + hs_rng_range(&orng, 0.3, 0.7));
            double cy = sp * ((double)((o / side) % side) + hs_rng_range(&orng, 0.3, 0.7));
            double cz = sp * ((double)(o / (side * side)) + hs_rng_range(&orng, 0.3, 0.7));
            double rad = sp * hs_rng_range(&orng, 0.15, 0.3);
            uint32_t v[3];
            for (int q = 0; q < 3; q++) {
                const float *p = &t.pos[3 * (size_t)t.idx[3 * ti + q]];
                v[q] = hs__mb_v(&b, cx + rad * p[0], cy + rad * p[1], cz + rad * p[2]);
            }
            hs__mb_t(&b, v[0], v[1], v[2]);
        }
        uint32_t m = hs__mb_commit(g, &b, NULL);
        uint32_t nd = hs__gen_node(g, HS_NONE, NULL, NULL, m);
        if (!HS__GEN_OK(g)) break;
        if (nleaf == cap) {
            uint32_t *p = hs_tryrealloc(level, sizeof(uint32_t) * (cap *= 2));
            if (!p) {
                hs__gen_fail(g, HS_ERR_NOMEM, "out of memory");
                break;
            }
            level = p;
        }
        level[nleaf++] = nd;
        at += sz;
    }
    hs_free(perm);
    hs__mb_free(&t);

    /* Random tree: group each level in runs of 2-8 until one node is left. */
    uint32_t cnt = nleaf, depth = 0;
    char name[48];
    while (cnt > 1 && HS__GEN_OK(g)) {
        uint32_t out = 0;
        for (uint32_t i = 0; i < cnt && HS__GEN_OK(g);) {
            uint32_t f = 2 + hs_rng_below(&g->rng, 7);
            if (f > cnt - i) f = cnt - i;
            uint32_t gn = hs__gen_node(g, HS_NONE, NULL, NULL, HS_NONE);
            for (uint32_t k = 0; k < f; k++) hs__gen_link(g, gn, level[i + k]);
            level[out++] = gn;
            i += f;
        }
        cnt = out;
        depth++;
    }
    if (HS__GEN_OK(g)) {
        /* The top group becomes the named root. */
        g->root = level[0];
        hs_free(g->s->nodes[g->root].name);
        g->s->nodes[g->root].name = hs_strdup(hs__name(name, sizeof name, "random/depth", depth));
        if (hs_scene_add_root(g->s, g->root) != HS_OK)
            hs__gen_fail(g, HS_ERR_NOMEM, "out of memory");
    }
    hs_free(level);
    cube_views(g, L);
    return g->st;
}

/* ==== chain =========================================================== */

/* Objects on a grid in the xz plane, grouped per row; each object's node
 * sits at the end of a chain of 20-100 fanout-1 nodes. The translation is split over two
 * random links of the chain and the rotation is on the last one, so the
 * double-precision matrix product along the chain matters. */
#define CHAIN_MIN 20u
#define CHAIN_MAX 100u

hs_status hs__gen_chain(hs__gen *g) {
    uint64_t n = g->n;
    /* Object meshes: a sphere, a capped cylinder, a cone, a box stack. */
    uint32_t mesh[4], mt[4];
    hs__mb b;
    hs__mb_init(&b);
    double c[3] = {0, 1, 0}, r[3] = {1, 1, 1};
    hs__mb_sphere(&b, c, r, 16, 32);
    mt[0] = b.nt;
    mesh[0] = hs__mb_commit(g, &b, "sphere");
    hs__mb_cyl(&b, 0, 0, 0, 2, 0.8, 48, 1);
    hs__mb_cyl(&b, 0, 0, 2, 2.2, 1.0, 48, 1);
    mt[1] = b.nt;
    mesh[1] = hs__mb_commit(g, &b, "column");
    hs__mb_cone(&b, 0, 0, 0, 2.5, 1.0, 0, 64, 1);
    hs__mb_cone(&b, 0, 0, 0.8, 2.0, 0.9, 0.2, 64, 1);
    mt[2] = b.nt;
    mesh[2] = hs__mb_commit(g, &b, "spire");
    for (int k = 0; k < 40; k++) {
        double w = 1.0 - 0.02 * k;
        hs__mb_box(&b, -w, 0.05 * k, -w, w, 0.05 * k + 0.05, w);
    }
    mt[3] = b.nt;
    mesh[3] = hs__mb_commit(g, &b, "stack");
    if (!HS__GEN_OK(g)) return g->st;
    uint32_t tmin = mt[0];
    for (int k = 1; k < 4; k++)
        if (mt[k] < tmin) tmin = mt[k];

    uint32_t root = hs__gen_root(g, "chain");
    uint64_t est = n / 600 + 1, side = 1;
    while (side * side < est) side++;
    const double sp = 2.6;
    uint64_t left = n, obj = 0;
    char name[48];
    uint32_t row = HS_NONE; /* chains are grouped per grid row */
    while (left && HS__GEN_OK(g)) {
        uint32_t k = hs_rng_below(&g->rng, 4);
        uint64_t tris = mt[k];
        int filler = 0;
        if (left < tmin) {
            filler = 1;
            tris = left;
        } else if (tris > left) {
            continue; /* pick another mesh that fits */
        }
        uint32_t len = CHAIN_MIN + hs_rng_below(&g->rng, CHAIN_MAX - CHAIN_MIN + 1);
        uint32_t cut1 = hs_rng_below(&g->rng, len), cut2 = hs_rng_below(&g->rng, len);
        double x = sp * (double)(obj % side), z = sp * (double)(obj / side);
        double fx = hs_rng_unit(&g->rng), yaw = hs_rng_range(&g->rng, 0, 2 * M_PI);
        if (obj % side == 0)
            row = hs__gen_node(g, root, hs__name(name, sizeof name, "row", obj / side), NULL,
                               HS_NONE);
        uint32_t at = row;
        for (uint32_t i = 0; i < len && HS__GEN_OK(g); i++) {
            double m[16];
            hs_mat_identity(m);
            if (i == cut1) {
                m[12] += fx * x;
                m[14] += fx * z;
            }
            if (i == cut2) {
                m[12] += (1 - fx) * x;
                m[14] += (1 - fx) * z;
            }
            at = hs__gen_node(g, at, i == 0 ? hs__name(name, sizeof name, "chain", obj) : NULL, m,
                              HS_NONE);
        }
        double m[16];
        hs__mat_try(m, 0, 0, 0, yaw, 1);
        if (filler) {
            double o[3] = {-1, 0.01, -1}, u[3] = {2, 0, 0}, v[3] = {0, 0, 2};
            hs__mb_strip(&b, o, u, v, tris);
            uint32_t fm = hs__mb_commit(g, &b, "filler");
            hs__gen_node(g, at, NULL, m, fm);
        } else {
            hs__gen_node(g, at, NULL, m, mesh[k]);
        }
        left -= tris;
        obj++;
    }
    double W = sp * (double)side;
    double up[3] = {0, 1, 0};
    double fe[3] = {-0.15 * W - 2, 0.55 * W + 4, -0.15 * W - 2}, ft[3] = {0.45 * W, 0, 0.45 * W};
    hs__gen_view(g, "far", fe, ft, up, 50);
    double ne[3] = {-2, 3, -2}, nt[3] = {6, 1, 6};
    hs__gen_view(g, "near", ne, nt, up, 60);
    return g->st;
}

/* ==== wide ============================================================ */

/* One root node with n children, each an instance of the same one-triangle
 * mesh under its own random rotation, scale and position: F_I = n at the
 * root. About 315 bytes per triangle at peak in `hiersah info` (a 160-byte
 * scene node, two 56-byte hierarchy nodes and a 36-byte triangle each;
 * 10^7 in 11.6 s): an adversarial shape, not a memory-lean one. */
hs_status hs__gen_wide(hs__gen *g) {
    const double L = 100;
    uint64_t n = g->n;
    hs__mb b;
    hs__mb_init(&b);
    uint32_t a = hs__mb_v(&b, -0.5, -0.3, 0), c = hs__mb_v(&b, 0.5, -0.3, 0),
             d = hs__mb_v(&b, 0, 0.6, 0);
    hs__mb_t(&b, a, c, d);
    uint32_t tri = hs__mb_commit(g, &b, "triangle");
    hs__gen_reserve_nodes(g, n + 1);
    uint32_t root = hs__gen_root(g, "wide");
    if (!HS__GEN_OK(g)) return g->st;
    hs_node *rn = &g->s->nodes[root];
    rn->children = hs_trymalloc(sizeof(uint32_t) * n);
    if (!rn->children) return hs__gen_fail(g, HS_ERR_NOMEM, "out of memory");
    rn->cap = (uint32_t)n;
    double size = 1.2 * L / cbrt((double)n);
    hs_prog pr;
    hs_prog_init(&pr, "gen wide (nodes)", n, 0);
    for (uint64_t i = 0; i < n && HS__GEN_OK(g); i++) {
        double t[3]; /* one draw per statement: initializers are unsequenced */
        t[0] = hs_rng_range(&g->rng, 0, L);
        t[1] = hs_rng_range(&g->rng, 0, L);
        t[2] = hs_rng_range(&g->rng, 0, L);
        double m[16];
        random_rigid(&g->rng, t, size * hs_rng_range(&g->rng, 0.5, 1.5), m);
        hs__gen_node(g, root, NULL, m, tri);
        if ((i & 0xFFFF) == 0) hs_prog_set(&pr, i);
    }
    hs_prog_end(&pr);
    cube_views(g, L);
    return g->st;
}

/* ==== overlap ========================================================= */

/* Rods 0.25 m thick running the whole 100 m of the cube along x, y or z,
 * at random positions across it. Every sibling mesh (about 1200 triangles)
 * takes rods of one axis from everywhere, and groups take siblings of all
 * axes: every box of the hierarchy is nearly the whole cube. */
#define OVL_ROD_TRIS 12u
hs_status hs__gen_overlap(hs__gen *g) {
    const double L = 100, w = 0.25;
    uint64_t n = g->n;
    uint64_t rods = n / OVL_ROD_TRIS, rem = n % OVL_ROD_TRIS;
    const uint64_t per_mesh = 100; /* rods per sibling */
    uint64_t nmesh = (rods + per_mesh - 1) / per_mesh;
    uint64_t ngroup = 1;
    while (ngroup * ngroup < nmesh) ngroup++; /* fanouts ~ sqrt(meshes) */
    uint32_t root = hs__gen_root(g, "overlap");
    uint32_t *grp = hs_trymalloc(sizeof(uint32_t) * ngroup);
    if (!grp) return hs__gen_fail(g, HS_ERR_NOMEM, "out of memory");
    char name[48];
    for (uint64_t i = 0; i < ngroup; i++)
        grp[i] = hs__gen_node(g, root, hs__name(name, sizeof name, "group", i), NULL, HS_NONE);
    for (uint64_t mi = 0; mi < nmesh && HS__GEN_OK(g); mi++) {
        /* The k-th sibling of group gi runs along axis (k + gi) % 3. */
        int axis = (int)((mi / ngroup + mi % ngroup) % 3);
        uint64_t cnt = rods - mi * per_mesh < per_mesh ? rods - mi * per_mesh : per_mesh;
        hs__mb b;
        hs__mb_init(&b);
        hs__mb_reserve(&b, 8 * cnt, OVL_ROD_TRIS * cnt);
        for (uint64_t r = 0; r < cnt; r++) {
            double p = hs_rng_range(&g->rng, 0, L - w), q = hs_rng_range(&g->rng, 0, L - w);
            double lo[3], hi[3];
            lo[axis] = 0;
            hi[axis] = L;
            lo[(axis + 1) % 3] = p;
            hi[(axis + 1) % 3] = p + w;
            lo[(axis + 2) % 3] = q;
            hi[(axis + 2) % 3] = q + w;
            hs__mb_box(&b, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
        }
        uint32_t m = hs__mb_commit(g, &b, NULL);
        /* Siblings dealt round-robin into the groups: each group mixes axes. */
        hs__gen_node(g, grp[mi % ngroup], hs__name(name, sizeof name, "rods", mi), NULL, m);
    }
    if (rem) {
        /* A long diagonal ribbon across the cube holds the remainder. */
        double o[3] = {0, 0, 0.5 * L}, u[3] = {L, L, 0}, v[3] = {0, 0, w};
        hs__gen_filler(g, grp[0], "ribbon", o, u, v, rem);
    }
    hs_free(grp);
    cube_views(g, L);
    return g->st;
}
