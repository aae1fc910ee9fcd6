/* tests/test_scene.c: scene model, validation and the input hierarchy. */
#include <math.h>

#include "check.h"
#include "testutil.h"
#include "scenes/hier.h"
#include "scenes/scene.h"

/* A unit quad (2 triangles) in the xy plane, as a new mesh. */
static uint32_t add_quad(hs_scene *s) {
    float *p = hs_xmalloc(12 * sizeof(float));
    float v[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    memcpy(p, v, sizeof v);
    uint32_t *ix = hs_xmalloc(6 * sizeof(uint32_t));
    uint32_t i[6] = {0, 1, 2, 0, 2, 3};
    memcpy(ix, i, sizeof i);
    return hs_scene_add_mesh(s, "quad", 4, p, 2, ix);
}

static void translate(double m[16], double x, double y, double z) {
    hs_mat_identity(m);
    m[12] = x;
    m[13] = y;
    m[14] = z;
}

static void mat_trs(void) {
    double t[3] = {1, 2, 3}, q[4] = {0, 0, 0.70710678118654752, 0.70710678118654752},
           s[3] = {2, 2, 2}, m[16], p[3] = {1, 0, 0}, o[3];
    hs_mat_from_trs(t, q, s, m);
    hs_mat_apply(m, p, o);
    /* 90 degrees about z maps x to y; scale 2; then translate. */
    CHECK(fabs(o[0] - 1) < 1e-12 && fabs(o[1] - 4) < 1e-12 && fabs(o[2] - 3) < 1e-12);
    double a[16], b[16], ab[16];
    translate(a, 1, 0, 0);
    translate(b, 0, 5, 0);
    hs_mat_mul(a, b, ab);
    CHECK(ab[12] == 1 && ab[13] == 5);
}

static void cycle_detected(void) {
    hs_scene *s = hs_scene_new();
    uint32_t a = hs_scene_add_node(s, "a", NULL, HS_NONE);
    uint32_t b = hs_scene_add_node(s, "b", NULL, HS_NONE);
    uint32_t c = hs_scene_add_node(s, "c", NULL, HS_NONE);
    hs_scene_add_child(s, a, b);
    hs_scene_add_child(s, b, c);
    hs_scene_add_child(s, c, a);
    hs_scene_add_root(s, a);
    hs_err err;
    CHECK(hs_scene_validate(s, &err) == HS_ERR_INPUT);
    CHECK(strstr(err.msg, "cycle") != NULL);
    hs_scene_free(s);
}

static void bad_index(void) {
    hs_scene *s = hs_scene_new();
    uint32_t m = add_quad(s);
    s->meshes[m].idx[4] = 9;
    uint32_t n = hs_scene_add_node(s, "n", NULL, m);
    hs_scene_add_root(s, n);
    hs_err err;
    CHECK(hs_scene_validate(s, &err) == HS_ERR_INPUT);
    CHECK(strstr(err.msg, "vertex 9") != NULL);
    s->meshes[m].idx[4] = 2;
    s->meshes[m].pos[3] = NAN;
    CHECK(hs_scene_validate(s, &err) == HS_ERR_INPUT);
    CHECK(strstr(err.msg, "non-finite") != NULL);
    hs_scene_free(s);
}

/* A subtree (node with a mesh) shared by two parents: legal instancing. */
static void instancing_dag(void) {
    hs_scene *s = hs_scene_new();
    uint32_t m = add_quad(s);
    double t[16];
    uint32_t leaf = hs_scene_add_node(s, "leaf", NULL, m);
    translate(t, 10, 0, 0);
    uint32_t p1 = hs_scene_add_node(s, "p1", NULL, HS_NONE);
    uint32_t p2 = hs_scene_add_node(s, "p2", t, HS_NONE);
    uint32_t root = hs_scene_add_node(s, "root", NULL, HS_NONE);
    hs_scene_add_child(s, p1, leaf);
    hs_scene_add_child(s, p2, leaf);
    hs_scene_add_child(s, root, p1);
    hs_scene_add_child(s, root, p2);
    hs_scene_add_root(s, root);
    hs_err err;
    CHECK_OK(hs_scene_validate(s, &err), &err);
    hs_scene_stats st;
    hs_scene_stats_get(s, &st);
    CHECK_EQ_U(st.triangles, 4);
    CHECK_EQ_U(st.instances, 2);
    CHECK_EQ_U(st.depth, 3);
    hs_hier *h;
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    CHECK_OK(hs_hier_validate(h, &err), &err);
    CHECK_EQ_U(h->ntris, 4);
    CHECK(h->bounds.lo.x == 0 && h->bounds.hi.x == 11);
    /* root, p1, p2, leaf x2, mesh x2 */
    CHECK_EQ_U(h->nnodes, 7);
    CHECK_EQ_U(h->fanout_max, 2);
    hs_hier_free(h);
    hs_scene_free(s);
}

static void hier_layout(void) {
    hs_scene *s = hs_scene_new();
    uint32_t m = add_quad(s);
    uint32_t root = hs_scene_add_node(s, "root", NULL, m);
    for (int i = 0; i < 5; i++) {
        double t[16];
        translate(t, 0, 0, i + 1);
        uint32_t c = hs_scene_add_node(s, NULL, t, m);
        hs_scene_add_child(s, root, c);
    }
    hs_scene_add_root(s, root);
    hs_err err;
    CHECK_OK(hs_scene_validate(s, &err), &err);
    hs_hier *h;
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    CHECK_OK(hs_hier_validate(h, &err), &err);
    CHECK_EQ_U(h->ntris, 12);
    CHECK_EQ_U(h->nodes[0].nchildren, 6); /* mesh instance + 5 nodes */
    CHECK_EQ_U(h->nodes[0].kind, HS_HNODE_SCENE);
    CHECK_EQ_U(h->nodes[1].kind, HS_HNODE_MESH);
    CHECK(h->bounds.hi.z == 5);
    hs_hier_stats hst;
    CHECK_OK(hs_hier_stats_get(h, &hst, &err), &err);
    CHECK_EQ_U(hst.levels, 3);
    CHECK_EQ_U(hst.level_nodes[0], 1);
    CHECK_EQ_U(hst.level_fanout_max[0], 6);
    hs_hier_stats_free(&hst);
    hs_hier_free(h);
    hs_scene_free(s);
}

/* Grouping a 1000-triangle mesh by 10: three levels of groups, index order. */
static void mesh_group(void) {
    hs_scene *s = hs_scene_new();
    uint32_t nt = 1000;
    float *p = hs_xmalloc(sizeof(float) * 9 * nt);
    uint32_t *ix = hs_xmalloc(sizeof(uint32_t) * 3 * nt);
    for (uint32_t i = 0; i < nt; i++) {
        float x = (float)i;
        float v[9] = {x, 0, 0, x + 1, 0, 0, x, 1, 0};
        memcpy(p + 9 * i, v, sizeof v);
        for (int k = 0; k < 3; k++) ix[3 * i + k] = 3 * i + k;
    }
    uint32_t m = hs_scene_add_mesh(s, "strip", 3 * nt, p, nt, ix);
    hs_scene_add_root(s, hs_scene_add_node(s, NULL, NULL, m));
    hs_err err;
    hs_hier *h;
    hs_hier_opts o = {10};
    CHECK_OK(hs_hier_from_scene(s, &o, &h, &err), &err);
    CHECK_OK(hs_hier_validate(h, &err), &err);
    CHECK_EQ_U(h->fanout_max, 10);
    /* scene, mesh, 10 groups of 100, 100 groups of 10 */
    CHECK_EQ_U(h->nnodes, 2 + 10 + 100);
    /* Index order kept: triangle k of the mesh is primitive k. */
    for (uint32_t i = 0; i < nt; i++) CHECK(h->tris[i].v[0].x == (float)i);
    hs_hier_free(h);
    hs_hier_opts bad = {1};
    CHECK(hs_hier_from_scene(s, &bad, &h, &err) == HS_ERR_INPUT);
    hs_scene_free(s);
}

static void multi_root(void) {
    hs_scene *s = hs_scene_new();
    uint32_t m = add_quad(s);
    hs_scene_add_root(s, hs_scene_add_node(s, NULL, NULL, m));
    hs_scene_add_root(s, hs_scene_add_node(s, NULL, NULL, m));
    hs_err err;
    hs_hier *h;
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    CHECK_OK(hs_hier_validate(h, &err), &err);
    CHECK_EQ_U(h->nodes[0].nchildren, 2);
    CHECK_EQ_U(h->nodes[0].src, HS_NONE);
    CHECK_EQ_U(h->ntris, 4);
    hs_hier_free(h);
    hs_scene_free(s);
}

static void prune_empty(void) {
    hs_scene *s = hs_scene_new();
    uint32_t m = add_quad(s);
    uint32_t root = hs_scene_add_node(s, NULL, NULL, HS_NONE);
    hs_scene_add_child(s, root, hs_scene_add_node(s, "empty", NULL, HS_NONE));
    hs_scene_add_child(s, root, hs_scene_add_node(s, "full", NULL, m));
    hs_scene_add_root(s, root);
    hs_err err;
    hs_hier *h;
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    CHECK_OK(hs_hier_validate(h, &err), &err);
    CHECK_EQ_U(h->pruned_empty, 1);
    CHECK_EQ_U(h->nodes[0].nchildren, 1);
    hs_hier_free(h);
    hs_scene_free(s);
}

/* A strip of ntris triangles (no libm: exact coordinates). */
static uint32_t add_strip(hs_scene *s, uint32_t ntris) {
    uint32_t nv = ntris + 2;
    float *p = hs_xmalloc(3 * sizeof(float) * nv);
    for (uint32_t i = 0; i < nv; i++) {
        p[3 * i] = 0.25f * (float)i;
        p[3 * i + 1] = (float)(i % 2) - 0.5f * (float)(i % 3);
        p[3 * i + 2] = 0.125f * (float)(i % 5);
    }
    uint32_t *ix = hs_xmalloc(3 * sizeof(uint32_t) * ntris);
    for (uint32_t t = 0; t < ntris; t++) {
        ix[3 * t] = t;
        ix[3 * t + 1] = t + 1 + (t % 2);
        ix[3 * t + 2] = t + 2 - (t % 2);
    }
    return hs_scene_add_mesh(s, "strip", nv, p, ntris, ix);
}

/* Shared subtrees reached along several paths, a node that is both a root
 * and a child, repeated roots, empty subtrees (an empty mesh among them),
 * rotations, scales and negative zeros in the matrices: the hierarchy of
 * each root selection and --mesh-group K against hashes pinned from the
 * first implementation of hs_hier_from_scene (bit-identical output). */
static void hier_pinned_dag(void) {
    hs_scene *s = hs_scene_new();
    uint32_t quad = add_quad(s), strip = add_strip(s, 37);
    uint32_t none = hs_scene_add_mesh(s, "none", 0, NULL, 0, NULL);
    double m[16], t[3] = {3, -0.0, 1.5}, q[4] = {0.1, 0.7, -0.2, 0.6}, sc[3] = {1.5, 0.5, 2};
    hs_mat_from_trs(t, q, sc, m);
    uint32_t a = hs_scene_add_node(s, "A", m, strip);
    translate(m, -0.0, 2, -7.25);
    uint32_t b = hs_scene_add_node(s, "B", m, quad);
    uint32_t e = hs_scene_add_node(s, "E", NULL, HS_NONE);
    uint32_t e2 = hs_scene_add_node(s, "E2", m, none);
    double t2[3] = {-1, 4, 0.5}, q2[4] = {-0.3, 0.2, 0.9, 0.1}, sc2[3] = {2, 2, 0.75};
    hs_mat_from_trs(t2, q2, sc2, m);
    uint32_t r = hs_scene_add_node(s, "R", m, quad);
    CHECK(hs_scene_add_child(s, a, b) == HS_OK);
    CHECK(hs_scene_add_child(s, a, e) == HS_OK);
    CHECK(hs_scene_add_child(s, a, b) == HS_OK);
    CHECK(hs_scene_add_child(s, e, e2) == HS_OK);
    CHECK(hs_scene_add_child(s, r, e) == HS_OK);
    CHECK(hs_scene_add_child(s, r, a) == HS_OK);
    CHECK(hs_scene_add_child(s, r, b) == HS_OK);
    CHECK(hs_scene_add_child(s, r, a) == HS_OK);
    /* Root selections: several (with repeats and an empty one), one, one
     * empty. */
    const uint32_t sel[3][4] = {{r, a, e, r}, {r, 0, 0, 0}, {e, 0, 0, 0}};
    const uint32_t nsel[3] = {4, 1, 1};
    const uint32_t K[4] = {0, 2, 3, 16};
    static const uint64_t want[3][4] = {
        {0x50c82af5798a7a93ull, 0x65aaf543cc85252bull, 0x13d14b9d70029636ull,
         0xc3059bb777ef8092ull},
        {0x207d2d519387c9adull, 0x5c1bc2a662a47accull, 0x8495ed1c59caab33ull,
         0x881e8a9d7e64e977ull},
        {0x6acfe9b5fe6bbb7cull, 0x6acfe9b5fe6bbb7cull, 0x6acfe9b5fe6bbb7cull,
         0x6acfe9b5fe6bbb7cull},
    };
    hs_err err;
    int bad = 0;
    for (int k = 0; k < 3; k++) {
        s->nroots = 0;
        for (uint32_t i = 0; i < nsel[k]; i++) CHECK(hs_scene_add_root(s, sel[k][i]) == HS_OK);
        CHECK_OK(hs_scene_validate(s, &err), &err);
        for (int g = 0; g < 4; g++) {
            hs_hier_opts o = {K[g]};
            hs_hier *h = NULL;
            CHECK_OK(hs_hier_from_scene(s, &o, &h, &err), &err);
            CHECK_OK(hs_hier_validate(h, &err), &err);
            uint64_t got = tu_hier_hash(h);
            if (got != want[k][g]) {
                fprintf(
                    stderr,
                    "roots %d mesh_group %u: hierarchy hash 0x%016llxull, pinned 0x%016llxull\n", k,
                    K[g], (unsigned long long)got, (unsigned long long)want[k][g]);
                bad++;
            }
            hs_hier_free(h);
        }
    }
    CHECK_EQ_U(bad, 0);
    hs_scene_free(s);
}

/* ==== scene statistics: forests and DAGs against brute force ========== */

static void brute_visit(const hs_scene *s, uint32_t v, uint32_t d, hs_scene_stats *o) {
    o->node_visits++;
    if (d > o->depth) o->depth = d;
    if (s->nodes[v].mesh != HS_NONE) {
        o->instances++;
        o->triangles += s->meshes[s->nodes[v].mesh].ntris;
    }
    for (uint32_t c = 0; c < s->nodes[v].nchildren; c++)
        brute_visit(s, s->nodes[v].children[c], d + 1, o);
}

/* hs_scene_stats_get counts forests with one walk and other graphs by path
 * counts in topological order: random forests (each node below one parent
 * or a root), the same with a repeated root, a shared node or a root that
 * is also a child, and random DAGs, all against enumerating every path. */
static void stats_paths(void) {
    uint64_t rng = 12345;
#define NEXT() (rng = rng * 6364136223846793005ull + 1442695040888963407ull, (uint32_t)(rng >> 33))
    for (int trial = 0; trial < 200; trial++) {
        hs_scene *s = hs_scene_new();
        uint32_t q = add_quad(s), none = hs_scene_add_mesh(s, NULL, 0, NULL, 0, NULL);
        uint32_t n = 1 + NEXT() % 24;
        for (uint32_t i = 0; i < n; i++) {
            uint32_t k = NEXT() % 3;
            hs_scene_add_node(s, NULL, NULL, k == 0 ? HS_NONE : k == 1 ? q : none);
        }
        int kind = trial % 5; /* 0, 1: forest; 2: + repeated root; 3: + shared; 4: DAG */
        for (uint32_t i = 1; i < n; i++) {
            if (NEXT() % 4 == 0) {
                CHECK(hs_scene_add_root(s, i) == HS_OK);
                continue;
            }
            CHECK(hs_scene_add_child(s, NEXT() % i, i) == HS_OK);
            if (kind == 4 && NEXT() % 3 == 0) CHECK(hs_scene_add_child(s, NEXT() % i, i) == HS_OK);
        }
        CHECK(hs_scene_add_root(s, 0) == HS_OK);
        if (kind == 2) CHECK(hs_scene_add_root(s, s->roots[NEXT() % s->nroots]) == HS_OK);
        if (kind == 3 && n > 1) {
            uint32_t c = 1 + NEXT() % (n - 1);
            CHECK(hs_scene_add_child(s, NEXT() % c, c) == HS_OK);
        }
        hs_err err;
        CHECK_OK(hs_scene_validate(s, &err), &err);
        hs_scene_stats got, want;
        memset(&want, 0, sizeof want);
        for (uint32_t r = 0; r < s->nroots; r++) brute_visit(s, s->roots[r], 1, &want);
        hs_scene_stats_get(s, &got);
        CHECK_MSG(got.node_visits == want.node_visits && got.instances == want.instances &&
                      got.triangles == want.triangles && got.depth == want.depth,
                  "trial %d: visits %llu/%llu instances %llu/%llu triangles %llu/%llu depth %u/%u",
                  trial, (unsigned long long)got.node_visits, (unsigned long long)want.node_visits,
                  (unsigned long long)got.instances, (unsigned long long)want.instances,
                  (unsigned long long)got.triangles, (unsigned long long)want.triangles, got.depth,
                  want.depth);
        CHECK_EQ_U(got.nodes, n);
        CHECK_EQ_U(got.meshes, 2);
        CHECK_EQ_U(got.mesh_triangles, 2);
        /* The hierarchy agrees on the triangles. */
        hs_hier *h;
        CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
        CHECK_OK(hs_hier_validate(h, &err), &err);
        CHECK_EQ_U(h->ntris, want.triangles);
        hs_hier_free(h);
        hs_scene_free(s);
    }
#undef NEXT
}

/* A chain of levels nodes above node 0 (which holds mesh), each with two
 * references to the one below: 2^levels paths to node 0. */
static hs_scene *doubling_chain(int levels, int mesh_tris) {
    hs_scene *s = hs_scene_new();
    uint32_t m = HS_NONE;
    if (mesh_tris == 2) m = add_quad(s);
    if (mesh_tris == 3) {
        float *p = hs_xmalloc(15 * sizeof(float));
        float v[15] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 2, 1};
        memcpy(p, v, sizeof v);
        uint32_t *ix = hs_xmalloc(9 * sizeof(uint32_t));
        uint32_t i[9] = {0, 1, 2, 0, 2, 3, 3, 2, 4};
        memcpy(ix, i, sizeof i);
        m = hs_scene_add_mesh(s, "three", 5, p, 3, ix);
    }
    uint32_t below = hs_scene_add_node(s, NULL, NULL, m);
    for (int l = 0; l < levels; l++) {
        uint32_t n = hs_scene_add_node(s, NULL, NULL, HS_NONE);
        hs_scene_add_child(s, n, below);
        hs_scene_add_child(s, n, below);
        below = n;
    }
    hs_scene_add_root(s, below);
    return s;
}

/* Scenes whose expansion passes a limit are refused with the exact count,
 * after work linear in the scene graph (not in the expansion). */
static void hier_limits(void) {
    hs_err err;
    hs_hier *h = (hs_hier *)1;
    hs_scene *s = doubling_chain(32, 2); /* 2^33 triangles */
    CHECK_OK(hs_scene_validate(s, &err), &err);
    CHECK(hs_hier_from_scene(s, NULL, &h, &err) == HS_ERR_LIMIT);
    CHECK(h == NULL);
    CHECK_MSG(strstr(err.msg, "8589934592 world-space triangles"), "message: %s", err.msg);
    hs_scene_free(s);
    s = doubling_chain(31, 0); /* 2^32 - 1 node instances, no triangle */
    CHECK(hs_hier_from_scene(s, NULL, &h, &err) == HS_ERR_LIMIT);
    CHECK_MSG(strstr(err.msg, "4294967295 node instances"), "message: %s", err.msg);
    hs_scene_free(s);
    /* 3 * 2^29 triangles are allowed, but grouped by 2 (a mesh node and 2
     * groups per instance) they need more than 2^31 nodes. */
    s = doubling_chain(29, 3);
    hs_hier_opts o = {2};
    CHECK(hs_hier_from_scene(s, &o, &h, &err) == HS_ERR_LIMIT);
    CHECK_MSG(strstr(err.msg, "hierarchy nodes"), "message: %s", err.msg);
    hs_scene_free(s);
    /* The same chain, short enough to build: counts agree with the stats. */
    s = doubling_chain(6, 3);
    CHECK_OK(hs_hier_from_scene(s, &o, &h, &err), &err);
    CHECK_OK(hs_hier_validate(h, &err), &err);
    CHECK_EQ_U(h->ntris, 3 * 64);
    CHECK_EQ_U(h->nnodes, 127 + 64 * 3); /* scene nodes; mesh + 2 groups each */
    CHECK_EQ_U(h->fanout_max, 2);
    hs_hier_free(h);
    hs_scene_free(s);
}

HS_TEST_MAIN(HS_CASE(mat_trs), HS_CASE(cycle_detected), HS_CASE(bad_index), HS_CASE(instancing_dag),
             HS_CASE(hier_layout), HS_CASE(mesh_group), HS_CASE(multi_root), HS_CASE(prune_empty),
             HS_CASE(hier_pinned_dag), HS_CASE(stats_paths), HS_CASE(hier_limits))
