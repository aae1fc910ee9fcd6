/* tests/test_bvh_inst.c: `bvh-instanced` (builders/bvh_inst.h) and the
 * hierarchy's instance table (scenes/hier.h) on hand-made instanced
 * scenes: rotations, reflections, non-uniform scales, shears, a singular
 * scale, a far translation, a deep DAG of shared nodes, with and without
 * --mesh-group. Closest and any hits equal brute force over the world
 * triangles (prim and t bit for bit); the walk validates and is binary;
 * the bottom BVHs are built once per distinct mesh (counters: work
 * independent of the instance count); a negative control shows that rays
 * are lost without the box inflation of the local-space slab test. */
#include <math.h>
#include <string.h>

#include "analysis/metrics.h"
#include "builders/accel.h"
#include "builders/bvh_inst.h"
#include "check.h"
#include "scenes/hier.h"
#include "scenes/scene.h"
#include "scenes/views.h"

static const hs_accel_builder *inst_builder(void) {
    return hs_accel_builder_find("bvh", "bvh-instanced");
}

/* ==== scenes ============================================================ */

/* m random small triangles in [-1, 1]^3. */
static uint32_t mesh_soup(hs_scene *s, hs_rng *rng, uint32_t m) {
    float *pos = hs_xmalloc(9 * (size_t)m * sizeof *pos);
    uint32_t *idx = hs_xmalloc(3 * (size_t)m * sizeof *idx);
    for (uint32_t t = 0; t < m; t++) {
        double c[3];
        for (int k = 0; k < 3; k++) c[k] = hs_rng_range(rng, -0.9, 0.9);
        for (int v = 0; v < 3; v++) {
            for (int k = 0; k < 3; k++)
                pos[9 * t + 3 * v + k] = (float)(c[k] + hs_rng_range(rng, -0.1, 0.1));
            idx[3 * t + v] = 3 * t + v;
        }
    }
    return hs_scene_add_mesh(s, "soup", 3 * m, pos, m, idx);
}

/* A flat g x g grid of quads in z = 0 over [-1, 1]^2 (2 g^2 triangles). */
static uint32_t mesh_grid(hs_scene *s, uint32_t g) {
    uint32_t nv = (g + 1) * (g + 1), nt = 2 * g * g;
    float *pos = hs_xmalloc(3 * (size_t)nv * sizeof *pos);
    uint32_t *idx = hs_xmalloc(3 * (size_t)nt * sizeof *idx);
    for (uint32_t y = 0; y <= g; y++)
        for (uint32_t x = 0; x <= g; x++) {
            float *p = &pos[3 * (y * (g + 1) + x)];
            p[0] = -1.0f + 2.0f * (float)x / (float)g;
            p[1] = -1.0f + 2.0f * (float)y / (float)g;
            p[2] = 0.0f;
        }
    uint32_t t = 0;
    for (uint32_t y = 0; y < g; y++)
        for (uint32_t x = 0; x < g; x++) {
            uint32_t a = y * (g + 1) + x, b = a + 1, c = a + g + 1, d = c + 1;
            uint32_t q[6] = {a, b, d, a, d, c};
            memcpy(&idx[3 * t], q, sizeof q);
            t += 2;
        }
    return hs_scene_add_mesh(s, "grid", nv, pos, nt, idx);
}

/* Column-major M = T * R(axis, angle) * S * H (shear xy by sh). */
static void xform(double m[16], const double t[3], const double axis[3], double ang,
                  const double sc[3], double sh) {
    double n = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    double x = axis[0] / n, y = axis[1] / n, z = axis[2] / n, c = cos(ang), s = sin(ang), C = 1 - c;
    double R[3][3] = {{c + x * x * C, x * y * C - z * s, x * z * C + y * s},
                      {y * x * C + z * s, c + y * y * C, y * z * C - x * s},
                      {z * x * C - y * s, z * y * C + x * s, c + z * z * C}};
    double H[3][3] = {{1, sh, 0}, {0, 1, 0}, {0, 0, 1}};
    memset(m, 0, 16 * sizeof *m);
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++) {
            double v = 0;
            for (int j = 0; j < 3; j++) v += R[r][j] * sc[j] * H[j][k];
            m[4 * k + r] = v;
        }
    for (int r = 0; r < 3; r++) m[12 + r] = t[r];
    m[15] = 1;
}

static void rand_xform(hs_rng *rng, double m[16], double spread, double off, int kind) {
    double t[3] = {off + hs_rng_range(rng, -spread, spread), hs_rng_range(rng, -spread, spread),
                   hs_rng_range(rng, -spread, spread)};
    double ax[3] = {hs_rng_range(rng, -1, 1), hs_rng_range(rng, -1, 1), 0.3};
    double sc[3] = {1, 1, 1}, sh = 0;
    switch (kind % 5) {
    case 1: sc[0] = -1; break;                           /* reflection */
    case 2: sc[0] = 3, sc[1] = 0.25, sc[2] = 1.5; break; /* non-uniform */
    case 3: sh = 0.7, sc[2] = 2; break;                  /* shear */
    case 4: sc[0] = sc[1] = sc[2] = 1e-2 + hs_rng_unit(rng); break;
    default: break;
    }
    xform(m, t, ax, hs_rng_range(rng, 0, 6.28), sc, sh);
}

/* The test scene: a soup mesh and a grid mesh, each instanced by many
 * transformed nodes; a DAG of depth `dag` where every level's node holds
 * two children that share one node (2^dag paths to its instances); a
 * once-used mesh (inlined) and a singular instance (scale z = 0: inlined). */
static hs_scene *make_scene(uint64_t seed, uint32_t ninst, uint32_t dag, double off) {
    hs_rng rng;
    hs_rng_seed(&rng, seed);
    hs_scene *s = hs_scene_new();
    uint32_t soup = mesh_soup(s, &rng, 150), grid = mesh_grid(s, 4), once = mesh_soup(s, &rng, 40);
    uint32_t root = hs_scene_add_node(s, "root", NULL, HS_NONE);
    hs_scene_add_root(s, root);
    for (uint32_t i = 0; i < ninst; i++) {
        double m[16];
        rand_xform(&rng, m, 12, off, (int)i);
        uint32_t nd = hs_scene_add_node(s, NULL, m, i % 2 ? grid : soup);
        hs_scene_add_child(s, root, nd);
    }
    double m[16];
    rand_xform(&rng, m, 12, off, 0);
    hs_scene_add_child(s, root, hs_scene_add_node(s, "once", m, once));
    double t[3] = {off, 0, 20}, ax[3] = {1, 2, 3}, sc[3] = {2, 2, 0};
    xform(m, t, ax, 0.5, sc, 0);
    hs_scene_add_child(s, root, hs_scene_add_node(s, "flat", m, soup));
    /* The DAG: level k's node has two children, both the node of level
     * k + 1 under different transforms (through two wrapper nodes). */
    uint32_t below = hs_scene_add_node(s, "leaf", NULL, grid);
    for (uint32_t k = 0; k < dag; k++) {
        uint32_t up = hs_scene_add_node(s, NULL, NULL, k % 3 == 0 ? soup : HS_NONE);
        for (int j = 0; j < 2; j++) {
            double w[16];
            double tt[3] = {j ? 2.5 : -2.5, 0.3 * k, 0.1}, a2[3] = {0, 1, 1}, s2[3] = {1, 1, 1};
            xform(w, tt, a2, j ? 0.4 : -0.3, s2, 0);
            uint32_t wrap = hs_scene_add_node(s, NULL, w, HS_NONE);
            hs_scene_add_child(s, wrap, below);
            hs_scene_add_child(s, up, wrap);
        }
        below = up;
    }
    double tt[3] = {off, -30, 0}, a2[3] = {0, 0, 1}, s2[3] = {0.5, 0.5, 0.5};
    xform(m, tt, a2, 0, s2, 0);
    uint32_t top = hs_scene_add_node(s, "dag", m, HS_NONE);
    hs_scene_add_child(s, top, below);
    hs_scene_add_child(s, root, top);
    return s;
}

/* ==== rays ============================================================== */

static int ray_ok(hs_accel *a, const hs_hier *h, const hs_ray *r, unsigned *hits, int verbose) {
    hs_hit ha, hb;
    int ka = hs_accel_intersect(a, r, &ha, NULL), kb = hs_brute_intersect(h, r, &hb);
    int ko = hs_accel_occluded(a, r, NULL);
    *hits += (unsigned)kb;
    int ok = ka == kb && ha.prim == hb.prim && (!kb || ha.t == hb.t) && ko == kb;
    if (!ok && verbose)
        fprintf(stderr,
                "  ray o (%a %a %a) d (%a %a %a): %d prim %u t %.9g, brute %d prim %u t %.9g, "
                "occluded %d\n",
                r->org.x, r->org.y, r->org.z, r->dir.x, r->dir.y, r->dir.z, ka, ha.prim, ha.t, kb,
                hb.prim, hb.t, ko);
    return ok;
}

/* View rays, segments between triangle points, axis-parallel rays, and
 * rays from far away aimed at points within 1e-4 (barycentric) of a
 * triangle's vertices and edges: the points where a local box that ignored
 * the world triangles' rounding would lose the triangle. */
static unsigned rays_vs_brute(hs_accel *a, const hs_hier *h, unsigned nnear, unsigned *hits,
                              int verbose) {
    unsigned bad = 0;
    *hits = 0;
    for (int far = 0; far < 2; far++) {
        hs_view v;
        hs_camera cam;
        hs_err err;
        if (!hs_view_from_bounds(h->bounds, far, &v) ||
            hs_camera_init(&cam, &v, 24, 18, &err) != HS_OK)
            return 1000;
        for (uint32_t y = 0; y < 18; y++)
            for (uint32_t x = 0; x < 24; x++) {
                hs_ray r = hs_camera_ray(&cam, x, y);
                bad += !ray_ok(a, h, &r, hits, verbose && bad < 3);
            }
    }
    hs_rng rng;
    hs_rng_seed(&rng, 11);
    hs_aabb B = h->bounds;
    double cx = 0.5 * ((double)B.lo.x + B.hi.x), cy = 0.5 * ((double)B.lo.y + B.hi.y),
           cz = 0.5 * ((double)B.lo.z + B.hi.z);
    double span = fmax(fmax(B.hi.x - B.lo.x, B.hi.y - B.lo.y), B.hi.z - B.lo.z) + 1.0;
    for (unsigned i = 0; i < 300; i++) {
        const hs_tri *t0 = &h->tris[hs_rng_below(&rng, h->ntris)];
        const hs_tri *t1 = &h->tris[hs_rng_below(&rng, h->ntris)];
        hs_ray r = {t0->v[0],
                    {t1->v[1].x - t0->v[0].x, t1->v[1].y - t0->v[0].y, t1->v[1].z - t0->v[0].z},
                    1e-3f,
                    2.0f};
        bad += !ray_ok(a, h, &r, hits, verbose && bad < 3);
        const hs_tri *t = &h->tris[hs_rng_below(&rng, h->ntris)];
        int axis = (int)(i % 3);
        float d[3] = {0, 0, 0}, o[3] = {t->v[i % 3].x, t->v[i % 3].y, t->v[i % 3].z};
        d[axis] = i % 2 ? -1.0f : 1.0f;
        o[axis] -= d[axis] * (float)span;
        hs_ray q = {{o[0], o[1], o[2]}, {d[0], d[1], d[2]}, 0.0f, 4.0f * (float)span};
        bad += !ray_ok(a, h, &q, hits, verbose && bad < 3);
    }
    for (unsigned i = 0; i < nnear; i++) {
        const hs_tri *t = &h->tris[hs_rng_below(&rng, h->ntris)];
        double e = 1e-4, b[3];
        int v0 = (int)(i % 3);
        b[v0] = i % 2 ? 1 - 2 * e : 0.5 - e; /* near a vertex, or near an edge's middle */
        b[(v0 + 1) % 3] = i % 2 ? e : 0.5;
        b[(v0 + 2) % 3] = e;
        double p[3];
        for (int k = 0; k < 3; k++)
            p[k] = b[0] * hs_vget(t->v[0], k) + b[1] * hs_vget(t->v[1], k) +
                   b[2] * hs_vget(t->v[2], k);
        double u[3] = {hs_rng_range(&rng, -1, 1), hs_rng_range(&rng, -1, 1),
                       hs_rng_range(&rng, -1, 1)};
        double o[3] = {cx + span * u[0], cy + span * u[1], cz + span * u[2]};
        hs_ray r = {{(float)o[0], (float)o[1], (float)o[2]},
                    {(float)(p[0] - o[0]), (float)(p[1] - o[1]), (float)(p[2] - o[2])},
                    0.0f,
                    2.0f};
        bad += !ray_ok(a, h, &r, hits, verbose && bad < 3);
    }
    return bad;
}

/* ==== cases ============================================================= */

static hs_accel *build_checked(const hs_hier *h, hs_counters *c) {
    hs_err err;
    hs_accel *a = NULL;
    if (hs_accel_build(inst_builder(), h, NULL, c, &a, &err) != HS_OK) {
        fprintf(stderr, "build: %s\n", err.msg);
        return NULL;
    }
    if (hs_accel_validate(a, &err) != HS_OK) {
        fprintf(stderr, "validate: %s\n", err.msg);
        hs_accel_free(a);
        return NULL;
    }
    return a;
}

/* Every transform kind, the DAG, the inlined instances, with and without
 * mesh groups: the instance table validates, hits equal brute force. */
static void brute(void) {
    hs_err err;
    hs_scene *s = make_scene(1, 40, 6, 0);
    CHECK_OK(hs_scene_validate(s, &err), &err);
    for (uint32_t K = 0; K <= 16; K += 16) {
        hs_hier_opts o = {K};
        hs_hier *h = NULL;
        CHECK_OK(hs_hier_from_scene(s, &o, &h, &err), &err);
        CHECK_OK(hs_hier_validate(h, &err), &err);
        /* 40 + once + flat + 2^6 DAG leaves + the DAG's soups (levels 0, 3) */
        CHECK_EQ_U(h->ninst, 40 + 2 + 64 + 32 + 4);
        CHECK_EQ_U(h->nmeshes, 3);
        hs_counters c;
        memset(&c, 0, sizeof c);
        hs_accel *a = build_checked(h, &c);
        CHECK(a != NULL);
        hs_bvh_inst_figures f;
        CHECK(hs_bvh_inst_figures_get(a, &f));
        /* the once-used mesh and the singular instance are inlined */
        CHECK_EQ_U(f.inlined, 2);
        CHECK_EQ_U(f.trees, 2 + 2);
        hs_accel_stats st;
        hs_accel_stats_get(a, &st);
        CHECK(st.nodes == 2 * st.leaves - 1 && st.refs == h->ntris && c.nodes == st.nodes);
        CHECK_EQ_U(hs_accel_distinct_refs(a), h->ntris);
        unsigned hits, bad = rays_vs_brute(a, h, 3000, &hits, 1);
        CHECK_MSG(bad == 0 && hits > 1500, "K %u: %u rays disagree (%u hits)", K, bad, hits);
        hs__bvh_inst_force_double = 1;
        bad = rays_vs_brute(a, h, 3000, &hits, 1);
        hs__bvh_inst_force_double = 0;
        CHECK_MSG(bad == 0, "K %u, double slab test: %u rays disagree", K, bad);
        hs_kd_metrics m;
        CHECK_OK(hs_metrics_get(a, &m, &err), &err);
        CHECK(m.nodes == st.nodes && m.cost_tree.c_sam > 0 && isfinite(m.cost_tree.c_sam));
        hs_accel_free(a);
        hs_hier_free(h);
    }
    hs_scene_free(s);
}

/* The same far from the origin (world coordinates near 1e5, whose float
 * rounding is 1e-2: large against the meshes' size), and the negative
 * control: without the inflation, rays aimed near vertices and edges are
 * lost. */
static void far_and_control(void) {
    hs_err err;
    hs_scene *s = make_scene(2, 30, 3, 1e5);
    hs_hier *h = NULL;
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    CHECK_OK(hs_hier_validate(h, &err), &err);
    hs_accel *a = build_checked(h, NULL);
    CHECK(a != NULL);
    unsigned hits, bad = rays_vs_brute(a, h, 4000, &hits, 1);
    CHECK_MSG(bad == 0 && hits > 2000, "%u rays disagree (%u hits)", bad, hits);
    /* Both local slab tests: the float one (where its range checks pass)
     * and the double one. */
    for (int fd = 0; fd < 2; fd++) {
        hs__bvh_inst_force_double = fd;
        bad = rays_vs_brute(a, h, 4000, &hits, 1);
        hs__bvh_inst_no_inflate = 1;
        unsigned hits2, lost = rays_vs_brute(a, h, 4000, &hits2, 0);
        hs__bvh_inst_no_inflate = 0;
        hs__bvh_inst_force_double = 0;
        CHECK_MSG(bad == 0, "%s slab test: %u rays disagree", fd ? "double" : "float", bad);
        CHECK_MSG(lost > 0,
                  "%s slab test: no ray lost without the inflation (%u hits): the control "
                  "cannot fail",
                  fd ? "double" : "float", hits2);
        printf("  %s slab test without inflation: %u of the rays disagree with brute force\n",
               fd ? "double" : "float", lost);
    }
    hs_accel_free(a);
    hs_hier_free(h);
    hs_scene_free(s);
}

/* One mesh instanced k times: the bottom BVH is built once. prims_touched
 * is the distinct triangles plus one per instance (the top level), the
 * stored references are the mesh's, and the work grows with k only by the
 * top level's, while bvh-binned's grows with the world triangles. */
static void built_once(void) {
    hs_err err;
    uint64_t work[3], bwork[3];
    const uint32_t ks[3] = {2, 16, 128};
    for (int i = 0; i < 3; i++) {
        hs_rng rng;
        hs_rng_seed(&rng, 5);
        hs_scene *s = hs_scene_new();
        uint32_t mesh = mesh_soup(s, &rng, 2000);
        uint32_t root = hs_scene_add_node(s, NULL, NULL, HS_NONE);
        hs_scene_add_root(s, root);
        for (uint32_t k = 0; k < ks[i]; k++) {
            double m[16];
            rand_xform(&rng, m, 40, 0, (int)k);
            hs_scene_add_child(s, root, hs_scene_add_node(s, NULL, m, mesh));
        }
        hs_hier *h = NULL;
        CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
        hs_counters c, cb;
        memset(&c, 0, sizeof c);
        memset(&cb, 0, sizeof cb);
        hs_accel *a = build_checked(h, &c), *b = NULL;
        CHECK(a != NULL);
        CHECK_OK(hs_accel_build(hs_accel_builder_find("bvh", "bvh-binned"), h, NULL, &cb, &b, &err),
                 &err);
        hs_bvh_inst_figures f;
        CHECK(hs_bvh_inst_figures_get(a, &f));
        CHECK_EQ_U(c.prims_touched, 2000 + ks[i]);
        CHECK_EQ_U(f.trees, 1);
        CHECK_EQ_U(f.stored_refs, 2000);
        CHECK_EQ_U(c.leaf_refs, 2000ull * ks[i]);
        CHECK(f.walked_nodes > f.stored_nodes || ks[i] == 1);
        work[i] = hs_counters_work(&c);
        bwork[i] = hs_counters_work(&cb);
        if (ks[i] <= 16) { /* (brute force over 128 instances is slow) */
            unsigned hits, bad = rays_vs_brute(a, h, 500, &hits, 1);
            CHECK_MSG(bad == 0, "k %u: %u rays disagree", ks[i], bad);
        }
        hs_accel_free(a);
        hs_accel_free(b);
        hs_hier_free(h);
        hs_scene_free(s);
    }
    printf("  work for 2, 16, 128 instances: bvh-instanced %llu %llu %llu, bvh-binned %llu %llu "
           "%llu\n",
           (unsigned long long)work[0], (unsigned long long)work[1], (unsigned long long)work[2],
           (unsigned long long)bwork[0], (unsigned long long)bwork[1],
           (unsigned long long)bwork[2]);
    /* 64x the triangles: the instanced build's work grows by the top level
     * only (a few hundred units per instance), bvh-binned's about 64x. */
    CHECK(work[2] < work[0] + 1000 * 128);
    CHECK(work[2] < 2 * work[0]);
    CHECK(bwork[2] > 40 * bwork[0]);
}

/* A hierarchy without an instance table is one inlined instance. */
static void no_table(void) {
    hs_err err;
    hs_scene *s = make_scene(3, 10, 2, 0);
    hs_hier *h = NULL;
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    hs_hier bare = *h; /* shallow: the same arrays, no table */
    bare.inst = NULL;
    bare.ninst = bare.nmeshes = 0;
    bare.mesh_first = bare.mesh_src = NULL;
    bare.mesh_box = NULL;
    bare.ltris = NULL;
    CHECK_OK(hs_hier_validate(&bare, &err), &err);
    hs_accel *a = build_checked(&bare, NULL);
    CHECK(a != NULL);
    hs_bvh_inst_figures f;
    CHECK(hs_bvh_inst_figures_get(a, &f) && f.instances == 1 && f.inlined == 1);
    unsigned hits, bad = rays_vs_brute(a, &bare, 500, &hits, 1);
    CHECK_MSG(bad == 0 && hits > 100, "%u rays disagree", bad);
    hs_accel_free(a);
    hs_hier_free(h);
    hs_scene_free(s);
}

/* A corrupted instance table is caught by hs_hier_validate. */
static void table_corrupt(void) {
    hs_err err;
    hs_scene *s = make_scene(4, 6, 1, 0);
    hs_hier *h = NULL;
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    CHECK_OK(hs_hier_validate(h, &err), &err);
    double keep = h->inst[1].m[12];
    h->inst[1].m[12] += 1e-3; /* not the matrix that made its triangles */
    CHECK(hs_hier_validate(h, &err) == HS_ERR_INTERNAL && strstr(err.msg, "transformed"));
    h->inst[1].m[12] = keep;
    h->inst[2].mesh = 99;
    CHECK(hs_hier_validate(h, &err) == HS_ERR_INTERNAL && strstr(err.msg, "out of range"));
    hs_hier_free(h);
    hs_scene_free(s);
}

static void bad_params(void) {
    hs_err err;
    hs_scene *s = make_scene(5, 4, 1, 0);
    hs_hier *h = NULL;
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    hs_accel_params p;
    hs_accel_params_default(inst_builder(), &p);
    hs_accel *a = NULL;
    p.lazy = 1;
    CHECK(hs_accel_build(inst_builder(), h, &p, NULL, &a, &err) == HS_ERR_INPUT && !a);
    hs_accel_params_default(inst_builder(), &p);
    p.samples = 1;
    CHECK(hs_accel_build(inst_builder(), h, &p, NULL, &a, &err) == HS_ERR_INPUT && !a);
    hs_accel_params_default(inst_builder(), &p);
    p.a = 0;
    CHECK(hs_accel_build(inst_builder(), h, &p, NULL, &a, &err) == HS_ERR_INPUT && !a);
    hs_hier_free(h);
    hs_scene_free(s);
}

HS_TEST_MAIN({"brute", brute}, {"far_and_control", far_and_control}, {"built_once", built_once},
             {"no_table", no_table}, {"table_corrupt", table_corrupt}, {"bad_params", bad_params})
