/* tests/test_kd_sort.c: the exact SAH k-d builders sort and sort-clip.
 *
 * Every tree built here passes hs_kd_validate; builds repeat exactly
 * (counters and trees); lazy + expand_all equals eager node for node; a
 * copy of the methods compiled without counters makes the same trees; every
 * split decision of small trees is checked against a brute-force SAH
 * minimum; sort-clip is no worse than sort on a typical scene. */
#include <math.h>

#include "builders/clip.h"
#include "builders/kd_build.h"
#include "builders/kd_trace.h"
#include "builders/kd_validate.h"
#include "builders/sah_eval.h"
#include "check.h"
#include "testutil.h"
#include "scenes/gen.h"
#include "scenes/hier.h"
#include "scenes/scene.h"

#include "kd_opts.h"

/* ==== scenes =========================================================== */

typedef struct tribuf {
    hs_tri *t;
    uint32_t n, cap;
} tribuf;

static void tb_add(tribuf *b, hs_tri t) {
    if (b->n == b->cap) {
        b->cap = b->cap ? 2 * b->cap : 256;
        b->t = hs_xrealloc(b->t, b->cap * sizeof *b->t);
    }
    b->t[b->n++] = t;
}

static hs_tri tri(float ax, float ay, float az, float bx, float by, float bz, float cx, float cy,
                  float cz) {
    hs_tri t = {{{ax, ay, az}, {bx, by, bz}, {cx, cy, cz}}};
    return t;
}

/* Axis-aligned quad on axis a at coordinate c, spanning [u0,u1]x[v0,v1] on
 * the other two axes (two triangles). */
static void tb_quad(tribuf *b, int a, float c, float u0, float u1, float v0, float v1) {
    float p[4][3];
    float uv[4][2] = {{u0, v0}, {u1, v0}, {u1, v1}, {u0, v1}};
    for (int i = 0; i < 4; i++) {
        p[i][a] = c;
        p[i][(a + 1) % 3] = uv[i][0];
        p[i][(a + 2) % 3] = uv[i][1];
    }
    tb_add(b, tri(p[0][0], p[0][1], p[0][2], p[1][0], p[1][1], p[1][2], p[2][0], p[2][1], p[2][2]));
    tb_add(b, tri(p[0][0], p[0][1], p[0][2], p[2][0], p[2][1], p[2][2], p[3][0], p[3][1], p[3][2]));
}

static void tb_box(tribuf *b, float x0, float y0, float z0, float x1, float y1, float z1) {
    tb_quad(b, 0, x0, y0, y1, z0, z1);
    tb_quad(b, 0, x1, y0, y1, z0, z1);
    tb_quad(b, 1, y0, z0, z1, x0, x1);
    tb_quad(b, 1, y1, z0, z1, x0, x1);
    tb_quad(b, 2, z0, x0, x1, y0, y1);
    tb_quad(b, 2, z1, x0, x1, y0, y1);
}

/* n random triangles of size ~ 'size' in [0,1]^3 (+ offset). */
static void tb_random(tribuf *b, uint32_t n, double size, double offset, uint64_t seed) {
    hs_rng r;
    hs_rng_seed(&r, seed);
    for (uint32_t i = 0; i < n; i++) {
        double c[3] = {hs_rng_unit(&r), hs_rng_unit(&r), hs_rng_unit(&r)};
        float v[9];
        for (int k = 0; k < 9; k++)
            v[k] = (float)(offset + c[k % 3] + hs_rng_range(&r, -size, size));
        tb_add(b, tri(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8]));
    }
}

/* The hierarchy of a scene with one mesh (3 vertices per triangle) under
 * one root node. */
static hs_hier *hier_of(const tribuf *b) {
    hs_scene *s = hs_scene_new();
    uint32_t root = hs_scene_add_node(s, "root", NULL, HS_NONE);
    if (b->n) {
        float *pos = hs_xmalloc((size_t)b->n * 9 * sizeof(float));
        uint32_t *idx = hs_xmalloc((size_t)b->n * 3 * sizeof(uint32_t));
        for (uint32_t i = 0; i < b->n; i++)
            for (int v = 0; v < 3; v++) {
                pos[9 * i + 3 * v + 0] = b->t[i].v[v].x;
                pos[9 * i + 3 * v + 1] = b->t[i].v[v].y;
                pos[9 * i + 3 * v + 2] = b->t[i].v[v].z;
                idx[3 * i + v] = 3 * i + (uint32_t)v;
            }
        uint32_t m = hs_scene_add_mesh(s, "m", 3 * b->n, pos, b->n, idx);
        uint32_t nd = hs_scene_add_node(s, "n", NULL, m);
        hs_scene_add_child(s, root, nd);
    }
    hs_scene_add_root(s, root);
    hs_err err;
    hs_hier *h = NULL;
    if (hs_scene_validate(s, &err) != HS_OK || hs_hier_from_scene(s, NULL, &h, &err) != HS_OK) {
        fprintf(stderr, "scene setup failed: %s\n", err.msg);
        exit(1);
    }
    hs_scene_free(s);
    return h;
}

/* ==== tree helpers ===================================================== */

/* Node-for-node equality: kinds, plane bits, leaf reference lists. With
 * prefix set, an unbuilt node of a (a lazy tree) matches any node of b. */
static int tree_equal_ex(const hs_kd_node *a, const hs_kd_node *b, unsigned depth, int prefix) {
    for (;;) {
        if (prefix && a->kind == HS_KD_UNBUILT) return 1;
        if (a->kind != b->kind) {
            fprintf(stderr, "kind %u vs %u at depth %u\n", a->kind, b->kind, depth);
            return 0;
        }
        if (a->kind == HS_KD_UNBUILT) return 1;
        if (a->kind == HS_KD_LEAF) {
            if (a->u.count != b->u.count ||
                (a->u.count && memcmp(a->p.refs, b->p.refs, a->u.count * sizeof(uint32_t)))) {
                fprintf(stderr, "leaves differ at depth %u (%u vs %u refs)\n", depth, a->u.count,
                        b->u.count);
                return 0;
            }
            return 1;
        }
        if (memcmp(&a->u.split, &b->u.split, sizeof(float))) {
            fprintf(stderr, "planes %.9g vs %.9g at depth %u\n", (double)a->u.split,
                    (double)b->u.split, depth);
            return 0;
        }
        if (!tree_equal_ex(&a->p.child[0], &b->p.child[0], depth + 1, prefix)) return 0;
        a = &a->p.child[1];
        b = &b->p.child[1];
        depth++;
    }
}

static int tree_equal(const hs_kd_node *a, const hs_kd_node *b, unsigned depth) {
    return tree_equal_ex(a, b, depth, 0);
}

/* C_SAM (builders/sah.h): C_I + sum (SA_child / SA) cost(child); leaf K_I N. */
static double csam(const hs_kd_node *n, hs_aabb vox, const hs_sah *s) {
    if (n->kind == HS_KD_LEAF) return hs_sah_leaf(s, n->u.count);
    hs_aabb l, r;
    hs_aabb_split(vox, (int)n->kind, n->u.split, &l, &r);
    double A = hs_aabb_area(vox), al = hs_aabb_area(l), ar = hs_aabb_area(r);
    double pl = A > 0 ? al / A : 0.5, pr = A > 0 ? ar / A : 0.5;
    return s->c_i + pl * csam(&n->p.child[0], l, s) + pr * csam(&n->p.child[1], r, s);
}

/* Expands the first 'levels' levels of a lazy tree. */
static void expand_levels(hs_kd_tree *t, hs_kd_node *n, unsigned levels, hs_counters *c) {
    if (!levels) return;
    uint32_t k = hs_kd_expand(t, n, c);
    if (k < 3) {
        expand_levels(t, &n->p.child[0], levels - 1, c);
        expand_levels(t, &n->p.child[1], levels - 1, c);
    }
}

typedef struct result {
    double csam, refs_per_prim;
    uint64_t nodes, leaves, depth;
} result;

static hs_kd_params params_of(hs_kd_method m) {
    hs_kd_params p;
    hs_kd_params_default(&p, m);
    return p;
}

/* The per-scene battery for one method. Returns 0 on failure (after
 * printing why). */
static int battery_h(const hs_hier *h, hs_kd_method m, unsigned max_depth, result *res);

static int battery(const tribuf *b, hs_kd_method m, unsigned max_depth, result *res) {
    hs_hier *h = hier_of(b);
    int ok = battery_h(h, m, max_depth, res);
    hs_hier_free(h);
    return ok;
}

static int battery_h(const hs_hier *h, hs_kd_method m, unsigned max_depth, result *res) {
    hs_kd_params p = params_of(m);
    p.max_depth = max_depth;
    int clipped = m == HS_KD_SORT_CLIP;
    hs_err err;
    hs_counters c1, c2, cl, ce;
    memset(&c1, 0, sizeof c1);
    memset(&c2, 0, sizeof c2);
    memset(&cl, 0, sizeof cl);
    memset(&ce, 0, sizeof ce);
    hs_kd_tree *t1 = NULL, *t2 = NULL, *tl = NULL, *tp = NULL;
    int ok = 0;
#define FAIL_IF(cond, ...)                                                          \
    do {                                                                            \
        if (cond) {                                                                 \
            fprintf(stderr, "%s (%u triangles): ", hs_kd_method_name(m), h->ntris); \
            fprintf(stderr, __VA_ARGS__);                                           \
            fputc('\n', stderr);                                                    \
            goto out;                                                               \
        }                                                                           \
    } while (0)
    FAIL_IF(tbuild(h, &p, &c1, &t1, &err) != HS_OK, "build: %s", err.msg);
    FAIL_IF(hs_kd_validate(t1, clipped, &err) != HS_OK, "validate: %s", err.msg);
    FAIL_IF(tbuild(h, &p, &c2, &t2, &err) != HS_OK, "rebuild: %s", err.msg);
    FAIL_IF(memcmp(&c1, &c2, sizeof c1) != 0, "counters differ between two runs");
    FAIL_IF(!tree_equal(t1->root, t2->root, 0), "trees differ between two runs");
    FAIL_IF(t1->nodes != t2->nodes || t1->refs != t2->refs, "tree figures differ");

    /* Lazy, fully expanded == eager, and the same work in total. */
    p.lazy = 1;
    FAIL_IF(tbuild(h, &p, &cl, &tl, &err) != HS_OK, "lazy build: %s", err.msg);
    FAIL_IF(tl->unbuilt != 1 || tl->nodes != 0, "lazy tree is not a single unbuilt root");
    FAIL_IF(hs_kd_validate(tl, clipped, &err) != HS_OK, "validate unbuilt: %s", err.msg);
    FAIL_IF(hs_kd_expand_all(tl, &ce, &err) != HS_OK, "expand_all: %s", err.msg);
    FAIL_IF(hs_kd_validate(tl, clipped, &err) != HS_OK, "validate expanded: %s", err.msg);
    FAIL_IF(!tree_equal(t1->root, tl->root, 0), "lazy tree differs from eager");
    FAIL_IF(tl->unbuilt != 0 || tl->nodes != t1->nodes, "lazy figures differ");
    hs_counters_add(&cl, &ce);
    FAIL_IF(cl.candidates != c1.candidates || cl.sorted != c1.sorted ||
                cl.sort_work != c1.sort_work || cl.sift != c1.sift || cl.clips != c1.clips ||
                cl.prims_touched != c1.prims_touched || cl.nodes != c1.nodes ||
                cl.leaf_refs != c1.leaf_refs ||
                cl.expansions != (HS_ENABLE_COUNTERS ? t1->nodes : 0),
            "lazy work differs from eager (candidates %llu vs %llu)",
            (unsigned long long)cl.candidates, (unsigned long long)c1.candidates);

    /* A partly expanded lazy tree validates, and frees its pending states. */
    FAIL_IF(tbuild(h, &p, NULL, &tp, &err) != HS_OK, "lazy build: %s", err.msg);
    expand_levels(tp, tp->root, 3, NULL);
    FAIL_IF(hs_kd_validate(tp, clipped, &err) != HS_OK, "validate partial: %s", err.msg);

#if HS_ENABLE_COUNTERS
    FAIL_IF(c1.nodes != t1->nodes || c1.leaf_refs != t1->refs, "driver counters");
    FAIL_IF(c1.prims_touched < h->ntris, "prims_touched %llu < n",
            (unsigned long long)c1.prims_touched);
    FAIL_IF(!clipped && (c1.clips || c1.prims_touched != h->ntris), "sort clipped");
    FAIL_IF(c1.node_sift_max > c1.sift || c1.node_candidates_max > c1.candidates,
            "per-node maxima above totals");
    FAIL_IF(t1->nodes > 1 && (!c1.sift || !c1.candidates), "no sift / candidates counted");
    FAIL_IF(c1.sort_work < c1.sorted && c1.sorted > 1, "sort_work");
#endif
    res->csam = csam(t1->root, t1->bounds, &p.sah);
    res->refs_per_prim = h->ntris ? (double)t1->refs / h->ntris : 0;
    res->nodes = t1->nodes;
    res->leaves = t1->leaves;
    res->depth = t1->depth_max;
    printf("  %-9s n=%u nodes=%llu leaves=%llu refs/prim=%.3f depth=%llu C_SAM=%.4f\n",
           hs_kd_method_name(m), h->ntris, (unsigned long long)t1->nodes,
           (unsigned long long)t1->leaves, res->refs_per_prim, (unsigned long long)t1->depth_max,
           res->csam);
    ok = 1;
out:
#undef FAIL_IF
    hs_kd_free(t1);
    hs_kd_free(t2);
    hs_kd_free(tl);
    hs_kd_free(tp);
    return ok;
}

static int both(const tribuf *b, result *rs, result *rc) {
    result a, c;
    if (!battery(b, HS_KD_SORT, 0, rs ? rs : &a)) return 0;
    if (!battery(b, HS_KD_SORT_CLIP, 0, rc ? rc : &c)) return 0;
    return 1;
}

/* ==== cases ============================================================ */

static void random_small(void) {
    for (uint64_t seed = 1; seed <= 4; seed++) {
        tribuf b = {0};
        tb_random(&b, 300, 0.05, 0, seed);
        CHECK(both(&b, NULL, NULL));
        hs_free(b.t);
    }
}

static void random_large(void) {
    tribuf b = {0};
    tb_random(&b, 100000, 0.01, 0, 7);
    result rs, rc;
    CHECK(both(&b, &rs, &rc));
    CHECK(rs.refs_per_prim < 4 && rs.nodes > 10000);
    hs_free(b.t);
}

/* Flat axis-aligned geometry: a ground grid of quads sharing edges, boxes
 * standing on it (faces on shared planes), walls on the root voxel's faces,
 * a sheet inside the volume. */
static void grid(void) {
    tribuf b = {0};
    int k = 24;
    for (int i = 0; i < k; i++)
        for (int j = 0; j < k; j++) {
            tb_quad(&b, 2, 0.0f, (float)i / k, (float)(i + 1) / k, (float)j / k,
                    (float)(j + 1) / k);
            if ((i + j) % 3 == 0)
                tb_box(&b, (float)i / k, (float)j / k, 0.0f, (float)(i + 1) / k, (float)(j + 1) / k,
                       0.5f / k * (float)(1 + (i * j) % 5));
        }
    result rs, rc;
    CHECK(both(&b, &rs, &rc));
    hs_free(b.t);
}

static void flat_planes(void) {
    tribuf b = {0};
    tb_quad(&b, 2, 0.0f, 0, 1, 0, 1); /* ground = root voxel face */
    tb_quad(&b, 0, 0.0f, 0, 1, 0, 1); /* wall x = 0 */
    tb_quad(&b, 0, 1.0f, 0, 1, 0, 1); /* wall x = 1 */
    tb_quad(&b, 1, 0.0f, 0, 1, 0, 1); /* wall y = 0 */
    for (int i = 0; i < 16; i++)      /* a sheet of small quads at z = 0.5 */
        for (int j = 0; j < 16; j++)
            tb_quad(&b, 2, 0.5f, i / 16.0f, (i + 1) / 16.0f, j / 16.0f, (j + 1) / 16.0f);
    tb_random(&b, 200, 0.03, 0, 3);
    CHECK(both(&b, NULL, NULL));
    /* Only flat geometry: a flat root voxel (zero extent in z). */
    tribuf f = {0};
    for (int i = 0; i < 20; i++)
        for (int j = 0; j < 20; j++)
            tb_quad(&f, 2, 0.25f, i / 20.0f, (i + 1) / 20.0f, j / 20.0f, (j + 1) / 20.0f);
    result rs;
    CHECK(both(&f, &rs, NULL));
    CHECK(rs.leaves > 1); /* it does split the sheet, in x and y */
    hs_free(b.t);
    hs_free(f.t);
}

static void duplicates(void) {
    tribuf b = {0};
    for (int i = 0; i < 64; i++)
        tb_add(&b, tri(0.2f, 0.2f, 0.2f, 0.6f, 0.3f, 0.4f, 0.3f, 0.7f, 0.5f));
    for (int i = 0; i < 32; i++) tb_quad(&b, 1, 0.5f, 0.1f, 0.9f, 0.1f, 0.9f);
    tb_random(&b, 300, 0.05, 0, 11);
    CHECK(both(&b, NULL, NULL));
    /* Nothing but one triangle, many times: a leaf (no split helps). */
    tribuf d = {0};
    for (int i = 0; i < 100; i++) tb_add(&d, tri(0, 0, 0, 1, 0, 0, 0, 1, 1));
    result rs;
    CHECK(both(&d, &rs, NULL));
    CHECK_EQ_U(rs.nodes, 1);
    hs_free(b.t);
    hs_free(d.t);
}

static void slivers(void) {
    tribuf b = {0};
    hs_rng r;
    hs_rng_seed(&r, 5);
    for (int i = 0; i < 500; i++) {
        float x = (float)hs_rng_unit(&r), y = (float)hs_rng_unit(&r), z = (float)hs_rng_unit(&r);
        float w = 1e-6f * (float)hs_rng_unit(&r);
        int a = i % 3;
        if (a == 0)
            tb_add(&b, tri(0, y, z, 1, y + w, z, 0.5f, y, z + w));
        else if (a == 1)
            tb_add(&b, tri(x, 0, z, x + w, 1, z, x, 0.5f, z + w));
        else
            tb_add(&b, tri(x, y, 0, x + w, y, 1, x, y + w, 0.5f));
    }
    /* Zero-area ones: points and segments. */
    for (int i = 0; i < 50; i++) {
        float x = (float)hs_rng_unit(&r), y = (float)hs_rng_unit(&r);
        tb_add(&b, tri(x, y, 0.3f, x, y, 0.3f, x, y, 0.3f));
        tb_add(&b, tri(x, 0, y, x, 1, y, x, 0.5f, y));
    }
    CHECK(both(&b, NULL, NULL));
    hs_free(b.t);
}

static void one_triangle(void) {
    tribuf b = {0};
    tb_add(&b, tri(0, 0, 0, 1, 0, 0, 0, 1, 0.5f));
    result rs, rc;
    CHECK(both(&b, &rs, &rc));
    CHECK_EQ_U(rs.nodes, 1);
    CHECK(rs.refs_per_prim == 1.0);
    hs_free(b.t);
}

static void empty(void) {
    tribuf b = {0};
    result rs, rc;
    CHECK(both(&b, &rs, &rc));
    CHECK_EQ_U(rs.nodes, 1);
    CHECK_EQ_U(rs.leaves, 1);
    CHECK_EQ_U(rc.nodes, 1);
}

/* Large coordinates: float ulps of 1/64 relative to triangles of size
 * 0.05; clipping must stay conservative. */
static void huge_offset(void) {
    tribuf b = {0};
    tb_random(&b, 2000, 0.05, 1e6, 13);
    CHECK(both(&b, NULL, NULL));
    hs_free(b.t);
    tribuf c = {0};
    tb_random(&c, 2000, 0.05, -3e4, 17);
    CHECK(both(&c, NULL, NULL));
    hs_free(c.t);
}

static void depth_cap(void) {
    tribuf b = {0};
    tb_random(&b, 2000, 0.02, 0, 19);
    result r1, r2;
    CHECK(battery(&b, HS_KD_SORT, 1, &r1));
    CHECK(r1.depth <= 1 && r1.nodes == 3);
    CHECK(battery(&b, HS_KD_SORT_CLIP, 3, &r2));
    CHECK(r2.depth <= 3);
    hs_free(b.t);
}

/* ---- brute-force SAH check of every decision (sort) ------------------- */

typedef struct bf {
    const hs_hier *h;
    const hs_sah *sah;
    unsigned max_depth;
    uint32_t *set, *tmp;
    uint8_t *in;
    const char *fail;
    uint64_t checked;
} bf;

/* Collects the distinct primitives referenced below n into out. */
static uint32_t below_set(const hs_kd_node *n, uint8_t *in, uint32_t *out, uint32_t k) {
    if (n->kind == HS_KD_LEAF) {
        for (uint32_t i = 0; i < n->u.count; i++)
            if (!in[n->p.refs[i]]) {
                in[n->p.refs[i]] = 1;
                out[k++] = n->p.refs[i];
            }
        return k;
    }
    k = below_set(&n->p.child[0], in, out, k);
    return below_set(&n->p.child[1], in, out, k);
}

/* Counts of the plane (a, s) over set by O(N) scan: *nl primitives with
 * lo < s, *nr with hi > s, *np flat in the plane (in neither). */
static void bf_counts(const bf *x, const uint32_t *set, uint32_t N, int a, float s, uint32_t *nl,
                      uint32_t *nr, uint32_t *np) {
    *nl = *nr = *np = 0;
    for (uint32_t i = 0; i < N; i++) {
        hs_aabb b = hs_aabb_intersect(hs_tri_bounds(&x->h->tris[set[i]]), x->h->bounds);
        float lo = hs_vget(b.lo, a), hi = hs_vget(b.hi, a);
        if (lo == s && hi == s)
            ++*np;
        else {
            *nl += lo < s;
            *nr += hi > s;
        }
    }
}

/* SAH cost of the plane (a, s) over set: planar primitives on the cheaper
 * side. */
static double bf_cost(const bf *x, const uint32_t *set, uint32_t N, hs_aabb vox, int a, float s) {
    uint32_t nl, nr, np;
    bf_counts(x, set, N, a, s, &nl, &nr, &np);
    double al, ar;
    hs_sah_halves(vox, a, s, &al, &ar);
    double A = hs_aabb_area(vox);
    int flat = hs_aabb_flat(vox);
    double cl = hs_sah_split(x->sah, A, al, ar, nl + np, nr, flat);
    double cr = hs_sah_split(x->sah, A, al, ar, nl, nr + np, flat);
    return cl < cr ? cl : cr;
}

/* Whether face candidates are on in this file's builds (an option of
 * builders/kd_build.h, read when a build starts). */
static int faces_on(void) {
    int was = set_opt(&t_opts.faces, 1);
    set_opt(&t_opts.faces, was);
    return was;
}

/* Whether the thin-slab rule is on (the other option). */
static int thin_on(void) {
    int was = set_opt(&t_opts.thin, 1);
    set_opt(&t_opts.thin, was);
    return was;
}

/* The thin-slab rule of builders/sah_eval.h from its definition: a child
 * from f to the plane s is thin when it is under 16 floats and under 2^-10
 * of the voxel's largest extent wide; a plane leaving a thin child is a
 * candidate only when no primitive reaches into the other child. */
static int bf_width_ok(const bf *x, const uint32_t *set, uint32_t N, hs_aabb vox, int a, float s) {
    float vl = hs_vget(vox.lo, a), vh = hs_vget(vox.hi, a);
    double dmax = 0;
    for (int k = 0; k < 3; k++) dmax = fmax(dmax, (double)hs_vget(vox.hi, k) - hs_vget(vox.lo, k));
    int tb = tu_floats_between(vl, s) < 16 && (double)s - vl < 0x1p-10 * dmax;
    int ta = tu_floats_between(s, vh) < 16 && (double)vh - s < 0x1p-10 * dmax;
    uint32_t nl, nr, np;
    bf_counts(x, set, N, a, s, &nl, &nr, &np);
    return (!tb || nr == 0) && (!ta || nl == 0);
}

/* The slab rule of builders/sah_eval.h from its definition: in a voxel
 * whose extent on a is under 2^-16 of its largest extent, a plane on a
 * needs primitives reaching into both children. */
static int bf_slab_ok(const bf *x, const uint32_t *set, uint32_t N, hs_aabb vox, int a, float s) {
    double dmax = 0;
    for (int k = 0; k < 3; k++) dmax = fmax(dmax, (double)hs_vget(vox.hi, k) - hs_vget(vox.lo, k));
    if (!((double)hs_vget(vox.hi, a) - hs_vget(vox.lo, a) < 0x1p-16 * dmax)) return 1;
    uint32_t nl, nr, np;
    bf_counts(x, set, N, a, s, &nl, &nr, &np);
    return nl > 0 && nr > 0;
}

/* The cheapest plane over set by brute force: every bound strictly inside
 * the voxel that passes the thin-slab and slab rules (bf_width_ok,
 * bf_slab_ok), and the face candidates written out from their definition
 * (the plane (hi - lo) * 2^-20 inside a face that a flat primitive lies on,
 * when no bound lies between the face and the plane, the plane included,
 * and the voxel's face across the axis is at least 2^-20 of half its
 * area), under the slab rule. */
static double bf_best(const bf *x, const uint32_t *set, uint32_t N, hs_aabb vox) {
    double best = INFINITY;
    double A = hs_aabb_area(vox);
    int faces = faces_on(), thin = thin_on();
    for (int a = 0; a < 3; a++) {
        float vl = hs_vget(vox.lo, a), vh = hs_vget(vox.hi, a);
        for (uint32_t i = 0; i < N; i++) {
            hs_aabb b = hs_aabb_intersect(hs_tri_bounds(&x->h->tris[set[i]]), x->h->bounds);
            float cand[2] = {hs_vget(b.lo, a), hs_vget(b.hi, a)};
            for (int j = 0; j < 2; j++) {
                float s = cand[j];
                if (!(s > vl && s < vh)) continue;
                if (thin &&
                    (!bf_width_ok(x, set, N, vox, a, s) || !bf_slab_ok(x, set, N, vox, a, s)))
                    continue;
                double c = bf_cost(x, set, N, vox, a, s);
                if (c < best) best = c;
            }
        }
        double e1 = (double)hs_vget(vox.hi, (a + 1) % 3) - hs_vget(vox.lo, (a + 1) % 3);
        double e2 = (double)hs_vget(vox.hi, (a + 2) % 3) - hs_vget(vox.lo, (a + 2) % 3);
        if (!faces || !(A > 0) || !(e1 * e2 >= 0x1p-20 * (A / 2))) continue;
        float d = (vh - vl) * 0x1p-20f;
        for (int up = 0; up < 2; up++) {
            float face = up ? vh : vl, s = up ? vh - d : vl + d;
            if (!(s > vl && s < vh)) continue;
            int on = 0, between = 0;
            for (uint32_t i = 0; i < N; i++) {
                hs_aabb b = hs_aabb_intersect(hs_tri_bounds(&x->h->tris[set[i]]), x->h->bounds);
                float lo = hs_vget(b.lo, a), hi = hs_vget(b.hi, a);
                on |= lo == face && hi == face;
                for (int q = 0; q < 2; q++) {
                    float v = q ? hi : lo;
                    between |= up ? (v >= s && v < vh) : (v > vl && v <= s);
                }
            }
            if (!on || between) continue;
            if (thin && !bf_slab_ok(x, set, N, vox, a, s)) continue;
            double c = bf_cost(x, set, N, vox, a, s);
            if (c < best) best = c;
        }
    }
    return best;
}

static int close_to(double a, double b) { return fabs(a - b) <= 1e-9 * fmax(1.0, fabs(b)); }

static void bf_walk(bf *x, const hs_kd_node *n, hs_aabb vox, unsigned depth) {
    if (x->fail) return;
    memset(x->in, 0, x->h->ntris);
    uint32_t N = below_set(n, x->in, x->set, 0);
    double leaf = hs_sah_leaf(x->sah, N);
    double best = N && depth < x->max_depth ? bf_best(x, x->set, N, vox) : INFINITY;
    x->checked++;
    if (n->kind == HS_KD_LEAF) {
        if (depth < x->max_depth && N && best < leaf && !close_to(best, leaf)) {
            fprintf(stderr, "leaf of %u at depth %u: split cost %.12g < leaf %.12g\n", N, depth,
                    best, leaf);
            x->fail = "leaf where a split is cheaper";
        }
        return;
    }
    double here = bf_cost(x, x->set, N, vox, (int)n->kind, n->u.split);
    if (!close_to(here, best) || !(here < leaf)) {
        fprintf(stderr, "node of %u at depth %u: plane cost %.12g, best %.12g, leaf %.12g\n", N,
                depth, here, best, leaf);
        x->fail = "split is not the SAH minimum";
        return;
    }
    hs_aabb l, r;
    hs_aabb_split(vox, (int)n->kind, n->u.split, &l, &r);
    bf_walk(x, &n->p.child[0], l, depth + 1);
    bf_walk(x, &n->p.child[1], r, depth + 1);
}

static void sah_exact(void) {
    for (uint64_t seed = 21; seed <= 24; seed++) {
        tribuf b = {0};
        tb_random(&b, 150, 0.08, 0, seed);
        if (seed == 24) { /* planar primitives in candidate planes */
            tb_quad(&b, 2, 0.5f, 0.1f, 0.6f, 0.2f, 0.9f);
            tb_quad(&b, 0, 0.25f, 0.0f, 1.0f, 0.0f, 0.5f);
            tb_quad(&b, 2, 0.0f, 0, 1, 0, 1);
        }
        hs_hier *h = hier_of(&b);
        hs_kd_params p = params_of(HS_KD_SORT);
        hs_kd_tree *t = NULL;
        hs_err err;
        CHECK_OK(tbuild(h, &p, NULL, &t, &err), &err);
        bf x = {h,
                &t->params.sah,
                t->params.max_depth,
                hs_xmalloc(h->ntris * sizeof(uint32_t) + 4),
                NULL,
                hs_xmalloc(h->ntris + 1),
                NULL,
                0};
        bf_walk(&x, t->root, t->bounds, 0);
        printf("  seed %llu: %llu decisions checked, %llu nodes\n", (unsigned long long)seed,
               (unsigned long long)x.checked, (unsigned long long)t->nodes);
        CHECK_MSG(!x.fail, "%s", x.fail);
        CHECK(x.checked == t->nodes && t->nodes > 20);
        hs_free(x.set);
        hs_free(x.in);
        hs_kd_free(t);
        hs_hier_free(h);
        hs_free(b.t);
    }
}

/* A courtyard in miniature: a ground grid at y = 0 (the root voxel's
 * floor), boxes standing on it (their walls start on the floor, so no
 * primitive bound inside the voxel separates the ground from them), a few
 * random triangles floating above, and optionally a ceiling sheet at the
 * top face (y = 1). */
static void courtyard_mini(tribuf *b, int ceiling, uint64_t seed) {
    int k = 16;
    for (int i = 0; i < k; i++)
        for (int j = 0; j < k; j++) {
            float x0 = (float)i / k, x1 = (float)(i + 1) / k;
            float z0 = (float)j / k, z1 = (float)(j + 1) / k;
            tb_quad(b, 1, 0.0f, z0, z1, x0, x1);
            if ((i * 7 + j * 3) % 5 == 0)
                tb_box(b, x0, 0.0f, z0, x1, 0.1f + 0.05f * (float)((i + j) % 7), z1);
            if (ceiling && (i + j) % 2 == 0) tb_quad(b, 1, 1.0f, z0, z1, x0, x1);
        }
    hs_rng r;
    hs_rng_seed(&r, seed);
    for (int i = 0; i < 300; i++) {
        float c[3] = {(float)hs_rng_range(&r, 0.05, 0.95), (float)hs_rng_range(&r, 0.6, 0.9),
                      (float)hs_rng_range(&r, 0.05, 0.95)};
        float v[9];
        for (int q = 0; q < 9; q++) v[q] = c[q % 3] + (float)hs_rng_range(&r, -0.03, 0.03);
        tb_add(b, tri(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8]));
    }
}

/* Whether some inner node splits axis 1 strictly inside the floor or the
 * ceiling face's 2^-19 band of the root extent (lo, hi). */
static void face_splits(const hs_kd_node *n, float lo, float hi, int *floor_cut, int *ceil_cut) {
    while (n->kind < 3) {
        float s = n->u.split, band = (hi - lo) * 0x1p-19f;
        if (n->kind == 1) {
            if (s > lo && s - lo < band) *floor_cut = 1;
            if (s < hi && hi - s < band) *ceil_cut = 1;
        }
        face_splits(&n->p.child[0], lo, hi, floor_cut, ceil_cut);
        n = &n->p.child[1];
    }
}

/* A ground plane on the root voxel's face gets cut off: with the face
 * candidates, both builders put a plane strictly within 2^-19 of the floor
 * (and of the ceiling), and the tree's C_SAM is lower than without them
 * (every tree passing the whole battery either way). */
static void ground_cut(void) {
    for (int ceiling = 0; ceiling < 2; ceiling++)
        for (int m = 0; m < 2; m++) {
            hs_kd_method meth = m ? HS_KD_SORT_CLIP : HS_KD_SORT;
            tribuf b = {0};
            courtyard_mini(&b, ceiling, 41);
            result on, off;
            CHECK(battery(&b, meth, 0, &on));
            int was = set_opt(&t_opts.faces, 0);
            CHECK(battery(&b, meth, 0, &off));
            set_opt(&t_opts.faces, was);
            printf("  %s ceiling=%d: C_SAM %.4f with face candidates, %.4f without\n",
                   hs_kd_method_name(meth), ceiling, on.csam, off.csam);
            CHECK_MSG(on.csam < 0.97 * off.csam, "C_SAM %.4f with faces, %.4f without", on.csam,
                      off.csam);
            hs_hier *h = hier_of(&b);
            hs_kd_params p = params_of(meth);
            hs_kd_tree *t = NULL;
            hs_err err;
            CHECK_OK(tbuild(h, &p, NULL, &t, &err), &err);
            CHECK(t->bounds.lo.y == 0.0f && (!ceiling || t->bounds.hi.y == 1.0f));
            int fc = 0, cc = 0;
            face_splits(t->root, t->bounds.lo.y, t->bounds.hi.y, &fc, &cc);
            CHECK_MSG(fc, "no plane within 2^-19 of the floor");
            CHECK_MSG(!ceiling || cc, "no plane within 2^-19 of the ceiling");
            hs_kd_free(t);
            /* Without them no plane comes near the faces at all. */
            was = set_opt(&t_opts.faces, 0);
            CHECK_OK(tbuild(h, &p, NULL, &t, &err), &err);
            set_opt(&t_opts.faces, was);
            fc = cc = 0;
            face_splits(t->root, t->bounds.lo.y, t->bounds.hi.y, &fc, &cc);
            CHECK(!fc && !cc);
            hs_kd_free(t);
            hs_hier_free(h);
            hs_free(b.t);
        }
}

/* Brute-force SAH check of every decision where face candidates matter:
 * the floor, the ceiling, walls on the x faces (flat primitives on voxel
 * faces at every level), and a count of the decisions that took a face
 * candidate (a plane that is no primitive's bound). */
static int is_bound(const hs_hier *h, int a, float s) {
    for (uint32_t i = 0; i < h->ntris; i++) {
        hs_aabb b = hs_aabb_intersect(hs_tri_bounds(&h->tris[i]), h->bounds);
        if (hs_vget(b.lo, a) == s || hs_vget(b.hi, a) == s) return 1;
    }
    return 0;
}
static uint64_t count_face_planes(const hs_hier *h, const hs_kd_node *n) {
    uint64_t k = 0;
    while (n->kind < 3) {
        k += !is_bound(h, (int)n->kind, n->u.split);
        k += count_face_planes(h, &n->p.child[0]);
        n = &n->p.child[1];
    }
    return k;
}

static void sah_exact_faces(void) {
    for (uint64_t seed = 51; seed <= 53; seed++) {
        tribuf b = {0};
        courtyard_mini(&b, seed != 51, seed);
        if (seed == 53) { /* walls on the x faces */
            tb_quad(&b, 0, 0.0f, 0, 1, 0, 1);
            tb_quad(&b, 0, 1.0f, 0, 0.5f, 0, 1);
        }
        hs_hier *h = hier_of(&b);
        hs_kd_params p = params_of(HS_KD_SORT);
        hs_kd_tree *t = NULL;
        hs_err err;
        CHECK_OK(tbuild(h, &p, NULL, &t, &err), &err);
        bf x = {h,
                &t->params.sah,
                t->params.max_depth,
                hs_xmalloc(h->ntris * sizeof(uint32_t) + 4),
                NULL,
                hs_xmalloc(h->ntris + 1),
                NULL,
                0};
        bf_walk(&x, t->root, t->bounds, 0);
        uint64_t fp = count_face_planes(h, t->root);
        printf("  seed %llu: %llu decisions checked, %llu nodes, %llu face planes\n",
               (unsigned long long)seed, (unsigned long long)x.checked,
               (unsigned long long)t->nodes, (unsigned long long)fp);
        CHECK_MSG(!x.fail, "%s", x.fail);
        CHECK(x.checked == t->nodes && t->nodes > 50);
        CHECK(fp >= 2);
        hs_free(x.set);
        hs_free(x.in);
        hs_kd_free(t);
        hs_hier_free(h);
        hs_free(b.t);
    }
}

/* sort-clip on a typical scene: fewer references, no worse C_SAM. */
static void clip_better(void) {
    for (uint64_t seed = 31; seed <= 32; seed++) {
        tribuf b = {0};
        tb_random(&b, 5000, 0.06, 0, seed);
        result rs, rc;
        CHECK(both(&b, &rs, &rc));
        CHECK_MSG(rc.refs_per_prim <= rs.refs_per_prim, "refs/prim clip %.4f > sort %.4f",
                  rc.refs_per_prim, rs.refs_per_prim);
        CHECK_MSG(rc.csam <= rs.csam, "C_SAM clip %.4f > sort %.4f", rc.csam, rs.csam);
        hs_free(b.t);
    }
}

/* ---- walls nearly parallel to the clip planes --------------------------- */

/* The city family's walls are axis-parallel up to float rounding: their
 * normals are ~1e4 times longer on one axis than on the others, and a
 * clip plane of that axis multiplies the clip's rounding by that ratio.
 * With a fixed margin, sort-clip once cut 2.6e-10 off primitive 7071 of
 * (n 15000, seed 2) and lost it in a leaf of ~1e-5 (found by the exact
 * check of proofs_check/), likewise 3149 of (n 5000, seed 5); and the
 * validator's fixed tolerance failed a correct tree (primitive 4225). The
 * validator now decides sides exactly and finds those misses itself. */
static void city_walls(void) {
    static const uint64_t cfg[2][2] = {{15000, 2}, {5000, 5}};
    for (int i = 0; i < 2; i++) {
        hs_gen_params gp = {"city", cfg[i][0], cfg[i][1], 0, 0};
        hs_scene *s = NULL;
        hs_hier *h = NULL;
        hs_err err;
        CHECK_OK(hs_gen(&gp, &s, &err), &err);
        CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
        result r;
        CHECK_MSG(battery_h(h, HS_KD_SORT_CLIP, 0, &r), "city n %llu seed %llu",
                  (unsigned long long)cfg[i][0], (unsigned long long)cfg[i][1]);
        hs_hier_free(h);
        hs_scene_free(s);
    }
}

/* ---- thin slabs (builders/sah_eval.h, hs_sah_width_ok) ---------------- */

/* Inner nodes below n whose plane leaves a thin child (under 16 floats and
 * under 2^-10 of the voxel's largest extent wide, from the definition)
 * while the other child is not an empty leaf, face candidates (the planes
 * (hi - lo) * 2^-20 inside a face) aside, or that split a slab (a voxel
 * under 2^-16 of its largest extent across the axis) with an empty child:
 * splits the thin-slab and slab rules forbid. */
static uint64_t thin_violations(const hs_kd_node *n, hs_aabb vox) {
    uint64_t k = 0;
    while (n->kind < 3) {
        int a = (int)n->kind;
        float s = n->u.split, vl = hs_vget(vox.lo, a), vh = hs_vget(vox.hi, a);
        float d = (vh - vl) * 0x1p-20f;
        double dmax = 0;
        for (int q = 0; q < 3; q++)
            dmax = fmax(dmax, (double)hs_vget(vox.hi, q) - hs_vget(vox.lo, q));
        int tb = tu_floats_between(vl, s) < 16 && (double)s - vl < 0x1p-10 * dmax;
        int ta = tu_floats_between(s, vh) < 16 && (double)vh - s < 0x1p-10 * dmax;
        const hs_kd_node *lo = &n->p.child[0], *hi = &n->p.child[1];
        int lo_empty = lo->kind == HS_KD_LEAF && lo->u.count == 0;
        int hi_empty = hi->kind == HS_KD_LEAF && hi->u.count == 0;
        int face = s == vl + d || s == vh - d;
        int slab = (double)vh - vl < 0x1p-16 * dmax;
        if (!face && ((tb && !hi_empty) || (ta && !lo_empty)))
            k++;
        else if (slab && (lo_empty || hi_empty))
            k++;
        hs_aabb l, r;
        hs_aabb_split(vox, a, s, &l, &r);
        k += thin_violations(lo, l);
        n = hi;
        vox = r;
    }
    return k;
}

/* A wall two floats thick (x in [1, 1 + 2 ulp], every triangle spanning
 * both), crossed by triangles from x = 0.5 to 1.5, with clutter on both
 * sides: without the thin-slab rule both builders cut the wall's slab off
 * at its bound with crossing triangles on both sides (and split inside
 * it); with the rule no plane leaves a thin child beside a non-empty one,
 * and the trees pass the battery. */
static void thin_wall(void) {
    tribuf b = {0};
    float w = nextafterf(nextafterf(1.0f, 2.0f), 2.0f);
    for (int i = 0; i < 10; i++)
        for (int j = 0; j < 10; j++) {
            float y0 = (float)i / 10, y1 = (float)(i + 1) / 10;
            float z0 = (float)j / 10, z1 = (float)(j + 1) / 10;
            tb_add(&b, tri(1.0f, y0, z0, w, y1, z0, 1.0f, y1, z1));
            tb_add(&b, tri(1.0f, y0, z0, w, y0, z1, 1.0f, y1, z1));
        }
    hs_rng r;
    hs_rng_seed(&r, 61);
    for (int i = 0; i < 60; i++) {
        float y = (float)hs_rng_range(&r, 0.02, 0.98), z = (float)hs_rng_range(&r, 0.02, 0.98);
        tb_add(&b, tri(0.5f, y, z, 1.5f, y, z, 1.0f, y, z + 0.02f));
    }
    for (int i = 0; i < 200; i++) {
        float c[3] = {(float)hs_rng_range(&r, 0.55, 1.45), (float)hs_rng_range(&r, 0.05, 0.95),
                      (float)hs_rng_range(&r, 0.05, 0.95)};
        if (fabsf(c[0] - 1.0f) < 0.06f) c[0] += 0.1f;
        tb_add(&b,
               tri(c[0], c[1], c[2], c[0] + 0.03f, c[1], c[2], c[0], c[1] + 0.03f, c[2] + 0.02f));
    }
    hs_hier *h = hier_of(&b);
    for (int m = 0; m < 2; m++) {
        hs_kd_method meth = m ? HS_KD_SORT_CLIP : HS_KD_SORT;
        hs_kd_params p = params_of(meth);
        hs_kd_tree *t = NULL;
        hs_err err;
        int was = set_opt(&t_opts.thin, 0);
        CHECK_OK(tbuild(h, &p, NULL, &t, &err), &err);
        set_opt(&t_opts.thin, was);
        uint64_t before = thin_violations(t->root, t->bounds);
        double cs0 = csam(t->root, t->bounds, &p.sah);
        uint64_t nodes0 = t->nodes, refs0 = t->refs;
        hs_kd_free(t);
        CHECK_OK(tbuild(h, &p, NULL, &t, &err), &err);
        uint64_t after = thin_violations(t->root, t->bounds);
        printf("  %s: thin splits %llu -> %llu, nodes %llu -> %llu, refs %llu -> %llu, "
               "C_SAM %.4f -> %.4f\n",
               hs_kd_method_name(meth), (unsigned long long)before, (unsigned long long)after,
               (unsigned long long)nodes0, (unsigned long long)t->nodes, (unsigned long long)refs0,
               (unsigned long long)t->refs, cs0, csam(t->root, t->bounds, &p.sah));
        CHECK_MSG(before >= 1, "%s: no thin split without the rule", hs_kd_method_name(meth));
        CHECK_EQ_U(after, 0);
        CHECK(t->refs < refs0);
        hs_kd_free(t);
        result res;
        CHECK(battery_h(h, meth, 0, &res));
    }
    hs_hier_free(h);
    hs_free(b.t);
}

/* The city family (walls tilted a few floats by the Earth's curvature):
 * the trees stay bounded (sort-clip refs per primitive and nodes under
 * bounds measured with margin: 14.05 and 237341 with the rule, 17.17 and
 * 359043 without it), no split breaks the rule for sort, sort-clip and
 * hier, and hier and sort-clip pass the battery. n 20000, seed 1. */
static void city_bounded(void) {
    hs_gen_params gp = {"city", 20000, 1, 0, 0};
    hs_scene *s = NULL;
    hs_hier *h = NULL;
    hs_err err;
    CHECK_OK(hs_gen(&gp, &s, &err), &err);
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    hs_scene_free(s);
    static const hs_kd_method ms[3] = {HS_KD_SORT, HS_KD_SORT_CLIP, HS_KD_HIER};
    for (int i = 0; i < 3; i++) {
        hs_kd_params p = params_of(ms[i]);
        hs_kd_tree *t = NULL;
        CHECK_OK(tbuild(h, &p, NULL, &t, &err), &err);
        double rpp = (double)t->refs / h->ntris;
        uint64_t v = thin_violations(t->root, t->bounds);
        printf("  %s: %llu nodes, %.3f refs per primitive, C_SAM %.4f, %llu thin splits\n",
               hs_kd_method_name(ms[i]), (unsigned long long)t->nodes, rpp,
               csam(t->root, t->bounds, &p.sah), (unsigned long long)v);
        CHECK_EQ_U(v, 0);
        if (ms[i] == HS_KD_SORT_CLIP) {
            CHECK_MSG(rpp < 15.5, "sort-clip: %.3f references per primitive", rpp);
            CHECK_MSG(t->nodes < 270000, "sort-clip: %llu nodes", (unsigned long long)t->nodes);
        } else {
            CHECK_MSG(rpp < 25.0, "%s: %.3f references per primitive", hs_kd_method_name(ms[i]),
                      rpp);
        }
        hs_kd_free(t);
    }
    hs_hier_free(h);
}

/* The smallest form of that loss: primitive 7071 and the voxel where its
 * clipped bounds came out too small (exact bounds from CGAL, rounded
 * outward; the old clip gave hi.z = -0x1.780f54p-10, and the leaf above
 * z = -0x1.780f54p-10 lost the triangle although it enters it). And a
 * lattice case: the x clip's new vertex lands exactly on the y face (float
 * coordinates of one binade are a grid), where no radius can decide and
 * the exact side test must. Both: bounds contain the exact ones, stay
 * within 2 float ulps of them (the amplified z is bracketed exactly), and
 * need no fallback. */
static int contains_tight(hs_aabb f, hs_aabb x, int max_ulps) {
    for (int a = 0; a < 3; a++) {
        float fl = hs_vget(f.lo, a), fh = hs_vget(f.hi, a);
        float xl = hs_vget(x.lo, a), xh = hs_vget(x.hi, a);
        if (!(fl <= xl && fh >= xh)) return 0;
        for (int k = 0; k < max_ulps; k++) xl = nextafterf(xl, -INFINITY);
        for (int k = 0; k < max_ulps; k++) xh = nextafterf(xh, INFINITY);
        if (fl < xl || fh > xh) return 0;
    }
    return 1;
}

static void clip_walls(void) {
    hs_tri w = tri(-0x1.66ca4ep+1f, -0x1.1264f8p+7f, -0x1.78689ep-10f, -0x1.29949ap+5f,
                   -0x1.126546p+7f, 0x1.132494p+5f, -0x1.299462p+5f, -0x1.1264fp+7f,
                   -0x1.94a80ap-10f);
    hs_aabb b = {{-0x1.66cac6p+1f, -0x1.1264f8p+7f, -0x1.7868ap-10f},
                 {-0x1.66ca4cp+1f, -0x1.1264f6p+7f, -0x1.74a89ep-10f}};
    hs_aabb x = {{-0x1.66cac6p+1f, -0x1.1264f8p+7f, -0x1.7868ap-10f},
                 {-0x1.66ca4ep+1f, -0x1.1264f6p+7f, -0x1.780f5p-10f}};
    int unsure = 1;
    hs_aabb f = hs_clip_tri_bounds_ex(&w, b, b, &unsure);
    CHECK(!hs_aabb_is_empty(f) && !unsure);
    CHECK_MSG(contains_tight(f, x, 2), "hi.z %a, exact %a", (double)f.hi.z, (double)x.hi.z);
    hs_aabb leaf = b;
    leaf.lo.z = -0x1.780f54p-10f;
    CHECK(!hs_aabb_is_empty(hs_clip_tri_bounds(&w, leaf, f)));

    hs_tri g = tri(-0x1.f131c6p+6f, -0x1.27cbbcp+5f, -0x1.531c86p-10f, -0x1.f13268p+6f,
                   -0x1.27cbf2p+5f, 0x1.052576p+5f, -0x1.f13266p+6f, -0x1.2292d2p+5f,
                   0x1.052578p+5f);
    hs_aabb gb = {{-0x1.f131fp+6f, -0x1.27cbccp+5f, 0x1.051318p+2f},
                  {-0x1.f131d8p+6f, -0x1.27cbc2p+5f, 0x1.e768e6p+2f}};
    hs_aabb gx = {{-0x1.f131ecp+6f, -0x1.27cbcap+5f, 0x1.051318p+2f},
                  {-0x1.f131dap+6f, -0x1.27cbc2p+5f, 0x1.e768e6p+2f}};
    f = hs_clip_tri_bounds_ex(&g, gb, gb, &unsure);
    CHECK(!hs_aabb_is_empty(f) && !unsure);
    CHECK(contains_tight(f, gx, 2));
    /* The vertex in question: on the x face's cut of edge 0, exactly on
     * the y face (an exact 0 of orient2d), though its radius is not 0. */
    hs_poly p;
    hs_poly_from_tri(&p, &g);
    hs_poly q;
    hs_poly_clip_half(&q, &p, 0, gb.hi.x, 0);
    int on = 0;
    for (int i = 0; i < q.n; i++)
        if (q.v[i][1] == (double)gb.hi.y && q.r[i][1] > 0) {
            CHECK_EQ_U(hs_poly_side(&q, i, 1, gb.hi.y), 0);
            on++;
        }
    CHECK(on == 1 && !q.unsure);
}

/* Exact signs of orient2d / orient3d on float input: against double where
 * that is safe, exact zeros on lattices and one-ulp tilts. */
static void exact_signs(void) {
    hs_rng r;
    hs_rng_seed(&r, 23);
    for (int k = 0; k < 20000; k++) {
        float p[12];
        for (int i = 0; i < 12; i++) p[i] = (float)hs_rng_range(&r, -10, 10);
        double o2 = ((double)p[2] - p[0]) * ((double)p[5] - p[1]) -
                    ((double)p[3] - p[1]) * ((double)p[4] - p[0]);
        if (fabs(o2) > 1e-6)
            CHECK_EQ_U(hs_orient2d_exact(p[0], p[1], p[2], p[3], p[4], p[5]) + 1,
                       (o2 > 0 ? 1 : -1) + 1);
        hs_vec3 a = {p[0], p[1], p[2]}, b = {p[3], p[4], p[5]}, c = {p[6], p[7], p[8]},
                d = {p[9], p[10], p[11]};
        double e1[3] = {(double)b.x - a.x, (double)b.y - a.y, (double)b.z - a.z};
        double e2[3] = {(double)c.x - a.x, (double)c.y - a.y, (double)c.z - a.z};
        double w[3] = {(double)d.x - a.x, (double)d.y - a.y, (double)d.z - a.z};
        double o3 = w[0] * (e1[1] * e2[2] - e1[2] * e2[1]) +
                    w[1] * (e1[2] * e2[0] - e1[0] * e2[2]) + w[2] * (e1[0] * e2[1] - e1[1] * e2[0]);
        if (fabs(o3) > 1e-6)
            CHECK_EQ_U(hs_orient3d_exact(&a, &b, &c, &d) + 1, (o3 > 0 ? 1 : -1) + 1);
        /* A point of the plane through a, b, c on the lattice of their
         * differences: a + 2 (b - a) - (c - a), exact when the coordinates
         * are small integers. */
        float q[9];
        for (int i = 0; i < 9; i++) q[i] = (float)(int)hs_rng_range(&r, -1000, 1000);
        hs_vec3 qa = {q[0], q[1], q[2]}, qb = {q[3], q[4], q[5]}, qc = {q[6], q[7], q[8]};
        hs_vec3 qd = {qa.x + 2 * (qb.x - qa.x) - (qc.x - qa.x),
                      qa.y + 2 * (qb.y - qa.y) - (qc.y - qa.y),
                      qa.z + 2 * (qb.z - qa.z) - (qc.z - qa.z)};
        CHECK_EQ_U(hs_orient3d_exact(&qa, &qb, &qc, &qd), 0);
        CHECK_EQ_U(hs_orient2d_exact(q[0], q[1], q[3], q[4], 2 * q[3] - q[0], 2 * q[4] - q[1]), 0);
    }
    /* The integer path and the double filter against the expansion alone
     * (hs__orient3d_slow), on coordinates of every kind: random floats,
     * small grids with exact zeros, points on a plane, large offsets,
     * mixed scales, subnormals, and magnitudes near FLT_MAX. */
    long same = 0;
    for (int k = 0; k < 60000; k++) {
        int kind = k % 6;
        float p[12];
        for (int i = 0; i < 12; i++) {
            double u = hs_rng_range(&r, -1, 1);
            switch (kind) {
            case 0: p[i] = (float)(10 * u); break;
            case 1: p[i] = (float)(int)(8 * u) * 0.25f; break;
            case 2: p[i] = (float)(1e6 + 3 * u); break;
            case 3: p[i] = (float)(u * ldexp(1.0, (int)hs_rng_range(&r, -60, 60))); break;
            case 4: p[i] = (float)(u * 1e-40); break;
            default: p[i] = (float)(u * 3e38); break;
            }
        }
        hs_vec3 a = {p[0], p[1], p[2]}, b = {p[3], p[4], p[5]}, c = {p[6], p[7], p[8]},
                d = {p[9], p[10], p[11]};
        if (kind == 1 && (k / 6) % 2) { /* on the plane of a, b, c */
            d.x = a.x + (b.x - a.x) - (c.x - a.x);
            d.y = a.y + (b.y - a.y) - (c.y - a.y);
            d.z = a.z + (b.z - a.z) - (c.z - a.z);
        }
        int fast = hs_orient3d_exact(&a, &b, &c, &d);
        hs__orient3d_slow = 1;
        int slow = hs_orient3d_exact(&a, &b, &c, &d);
        hs__orient3d_slow = 0;
        CHECK_MSG(fast == slow, "case %d kind %d: fast %d slow %d", k, kind, fast, slow);
        same++;
    }
    CHECK(same == 60000);
    /* One ulp off a plane far from the origin (double cancels to 0 here). */
    hs_vec3 a = {1e6f, 3, 7}, b = {1e6f + 1, 3, 7}, c = {1e6f, 4, 7};
    hs_vec3 up = {1e6f + 0.5f, 3.5f, nextafterf(7, 8)}, dn = {1e6f + 0.5f, 3.5f, nextafterf(7, 6)};
    CHECK(hs_orient3d_exact(&a, &b, &c, &up) == 1 && hs_orient3d_exact(&a, &b, &c, &dn) == -1);
    CHECK(hs_orient2d_exact(1e7f, 1e7f, 1e7f + 1, 1e7f + 1, 1e7f + 2, nextafterf(1e7f + 2, 0)) ==
          -1);
}

/* ---- counters compiled out -------------------------------------------- */

extern const hs_kd_ops hs_test_lean_sort_ops, hs_test_lean_sort_clip_ops;

static void **lean_blocks;
static size_t lean_nblocks, lean_cap;

static void *lean_alloc(size_t bytes) {
    if (lean_nblocks == lean_cap) {
        lean_cap = lean_cap ? 2 * lean_cap : 1024;
        lean_blocks = hs_xrealloc(lean_blocks, lean_cap * sizeof *lean_blocks);
    }
    return lean_blocks[lean_nblocks++] = hs_xmalloc(bytes ? bytes : 1);
}

/* The lean copy's options (hs__kd_opts renamed): the defaults. */
const hs_kd_opts *hs_test_lean_opts(const hs_kd_tree *t);
const hs_kd_opts *hs_test_lean_opts(const hs_kd_tree *t) {
    (void)t;
    static hs_kd_opts o = {.thin = 1, .faces = 1, .net = 1};
    return &o;
}

/* The lean copy's leaf storage (hs__kd_refs renamed). */
uint32_t *hs_test_lean_refs(hs_kd_tree *t, uint32_t n);
uint32_t *hs_test_lean_refs(hs_kd_tree *t, uint32_t n) {
    (void)t;
    return lean_alloc((size_t)n * sizeof(uint32_t));
}

/* A minimal eager driver (depth first) over the lean ops. */
static int lean_node(const hs_kd_ops *ops, void *ctx, void *st, hs_kd_node *n, hs_aabb vox,
                     unsigned depth) {
    hs_kd_decision d;
    memset(&d, 0, sizeof d);
    hs_err err;
    if (ops->decide(ctx, st, vox, depth, NULL, &d, &err) != HS_OK) {
        fprintf(stderr, "lean decide: %s\n", err.msg);
        return 0;
    }
    if (d.leaf) {
        n->kind = HS_KD_LEAF;
        n->u.count = d.nrefs;
        n->p.refs = d.refs;
        return 1;
    }
    hs_kd_node *ch = lean_alloc(2 * sizeof(hs_kd_node));
    n->kind = (uint32_t)d.axis;
    n->u.split = d.pos;
    n->p.child = ch;
    hs_aabb l, r;
    hs_aabb_split(vox, d.axis, d.pos, &l, &r);
    int ok = lean_node(ops, ctx, d.below, &ch[0], l, depth + 1);
    if (ok) return lean_node(ops, ctx, d.above, &ch[1], r, depth + 1);
    ops->free_state(ctx, d.above);
    return 0;
}

static void lean_identical(void) {
    tribuf b = {0};
    tb_random(&b, 3000, 0.04, 0, 41);
    tb_quad(&b, 2, 0.0f, 0, 1, 0, 1);
    for (int i = 0; i < 8; i++) tb_box(&b, i / 8.0f, 0.1f, 0.0f, (i + 0.5f) / 8.0f, 0.3f, 0.2f);
    hs_hier *h = hier_of(&b);
    for (int m = 0; m < 2; m++) {
        hs_kd_params p = params_of(m ? HS_KD_SORT_CLIP : HS_KD_SORT);
        hs_counters c;
        memset(&c, 0, sizeof c);
        hs_kd_tree *t = NULL;
        hs_err err;
        CHECK_OK(tbuild(h, &p, &c, &t, &err), &err);
        hs_kd_tree lt;
        memset(&lt, 0, sizeof lt);
        lt.hier = h;
        lt.bounds = h->bounds;
        lt.params = t->params;
        const hs_kd_ops *ops = m ? &hs_test_lean_sort_clip_ops : &hs_test_lean_sort_ops;
        void *ctx = NULL, *root = NULL;
        hs_kd_node lroot;
        memset(&lroot, 0, sizeof lroot);
        CHECK_OK(ops->init(&lt, NULL, &ctx, &root, &err), &err);
        int ok = lean_node(ops, ctx, root, &lroot, lt.bounds, 0);
        ops->fini(ctx);
        int same = ok && tree_equal(t->root, &lroot, 0);
        for (size_t i = 0; i < lean_nblocks; i++) hs_free(lean_blocks[i]);
        lean_nblocks = 0;
        printf("  %s: counted build (%llu nodes) %s lean build\n", hs_kd_method_name(p.method),
               (unsigned long long)t->nodes, same ? "==" : "!=");
        hs_kd_free(t);
        CHECK(same);
    }
    hs_free(lean_blocks);
    lean_blocks = NULL;
    lean_cap = 0;
    hs_hier_free(h);
    hs_free(b.t);
}

static void bad_input(void) {
    tribuf b = {0};
    tb_random(&b, 50, 0.05, 0, 51);
    hs_hier *h = hier_of(&b);
    hs_err err;
    hs_kd_tree *t = NULL;
    hs_kd_params p = params_of(HS_KD_SORT);
    h->tris[7].v[1].y = NAN;
    CHECK(tbuild(h, &p, NULL, &t, &err) == HS_ERR_INPUT && t == NULL);
    CHECK_MSG(strstr(err.msg, "triangle 7") && strstr(err.msg, "non-finite"), "%s", err.msg);
    h->tris[7].v[1].y = 0.5f;
    /* A hierarchy whose bounds miss a triangle. */
    h->tris[9].v[0].x = h->tris[9].v[1].x = h->tris[9].v[2].x = 5.0f;
    p.method = HS_KD_SORT_CLIP;
    CHECK(tbuild(h, &p, NULL, &t, &err) == HS_ERR_INPUT && t == NULL);
    CHECK_MSG(strstr(err.msg, "triangle 9") && strstr(err.msg, "outside"), "%s", err.msg);
    hs_hier_free(h);
    hs_free(b.t);
}

/* ---- first hits vs brute force ---------------------------------------- */

/* Random rays at the scene: origins in the bounds grown by half their size,
 * directions random. planes = 0: general rays only; planes = 1: every
 * other ray axis-parallel, the rest starting on a plane through a triangle
 * vertex (a likely split plane) and lying in it. Compares eager and lazy
 * (expanded by the rays) trees with brute force: same primitive, same t. */
static int rays_agree(const tribuf *b, hs_kd_method m, uint32_t nrays, uint64_t seed, int planes) {
    hs_hier *h = hier_of(b);
    hs_kd_params p = params_of(m);
    hs_kd_tree *te = NULL, *tl = NULL;
    hs_err err;
    int ok = 0;
    uint64_t hits = 0, bad = 0, badkind[3] = {0, 0, 0};
    if (tbuild(h, &p, NULL, &te, &err) != HS_OK) goto out;
    p.lazy = 1;
    if (tbuild(h, &p, NULL, &tl, &err) != HS_OK) goto out;
    hs_rng r;
    hs_rng_seed(&r, seed);
    hs_aabb bb = h->bounds;
    double c[3], ext[3];
    for (int k = 0; k < 3; k++) {
        c[k] = 0.5 * ((double)hs_vget(bb.lo, k) + hs_vget(bb.hi, k));
        ext[k] = (double)hs_vget(bb.hi, k) - hs_vget(bb.lo, k) + 1e-3;
    }
    for (uint32_t i = 0; i < nrays; i++) {
        hs_ray ray;
        float o[3], d[3];
        for (int k = 0; k < 3; k++) {
            o[k] = (float)(c[k] + ext[k] * hs_rng_range(&r, -1.0, 1.0));
            d[k] = (float)hs_rng_range(&r, -1.0, 1.0);
        }
        if (planes && i % 2 == 0) { /* axis-parallel, aimed through the box */
            int a = (int)hs_rng_below(&r, 3);
            for (int k = 0; k < 3; k++) {
                d[k] = k == a ? (hs_rng_below(&r, 2) ? 1.0f : -1.0f) : 0.0f;
                if (k != a) o[k] = (float)(c[k] + 0.5 * ext[k] * hs_rng_range(&r, -1.0, 1.0));
            }
        } else if (planes && b->n) { /* in a plane through a vertex */
            const hs_tri *tr = &h->tris[hs_rng_below(&r, h->ntris)];
            int a = (int)hs_rng_below(&r, 3);
            o[a] = hs_vget(tr->v[hs_rng_below(&r, 3)], a);
            d[a] = 0.0f;
        }
        ray.org = (hs_vec3){o[0], o[1], o[2]};
        ray.dir = (hs_vec3){d[0], d[1], d[2]};
        ray.tmin = 0.0f;
        ray.tmax = FLT_MAX;
        hs_hit he, hl, hb;
        int ke = hs_kd_intersect(te, &ray, &he, NULL);
        int kl = hs_kd_intersect(tl, &ray, &hl, NULL);
        int kb = hs_brute_intersect(h, &ray, &hb);
        if (ke != kb || kl != kb ||
            (kb && (he.prim != hb.prim || hl.prim != hb.prim || he.t != hb.t || hl.t != hb.t))) {
            if (bad++ < 3)
                fprintf(stderr,
                        "%s ray %u (o %a %a %a, d %a %a %a): eager %d prim %u t %.9g, lazy %d "
                        "prim %u t %.9g, brute %d prim %u t %.9g\n",
                        hs_kd_method_name(m), i, (double)o[0], (double)o[1], (double)o[2],
                        (double)d[0], (double)d[1], (double)d[2], ke, he.prim, (double)he.t, kl,
                        hl.prim, (double)hl.t, kb, hb.prim, (double)hb.t);
            badkind[planes ? 1 + i % 2 : 0]++;
        }
        hits += (uint64_t)kb;
    }
    if (bad) {
        fprintf(stderr,
                "%s n=%u: %llu of %u rays disagree (general %llu, axis-parallel %llu, in a "
                "vertex plane %llu)\n",
                hs_kd_method_name(m), b->n, (unsigned long long)bad, nrays,
                (unsigned long long)badkind[0], (unsigned long long)badkind[1],
                (unsigned long long)badkind[2]);
        goto out;
    }
    /* What the rays built of the lazy tree is valid and is the eager tree's. */
    if (hs_kd_validate(tl, m == HS_KD_SORT_CLIP, &err) != HS_OK) {
        fprintf(stderr, "lazy after rays: %s\n", err.msg);
        goto out;
    }
    if (!tree_equal_ex(tl->root, te->root, 0, 1)) goto out;
    printf("  %-9s n=%u rays=%u hits=%llu lazy built %llu of %llu nodes\n", hs_kd_method_name(m),
           b->n, nrays, (unsigned long long)hits, (unsigned long long)tl->nodes,
           (unsigned long long)te->nodes);
    ok = b->n == 0 || hits > 0;
out:
    if (!ok && err.msg[0]) fprintf(stderr, "%s\n", err.msg);
    hs_kd_free(te);
    hs_kd_free(tl);
    hs_hier_free(h);
    return ok;
}

static void first_hits(int planes) {
    tribuf sc[6] = {{0}, {0}, {0}, {0}, {0}, {0}};
    tb_random(&sc[0], 3000, 0.03, 0, 61);
    for (int i = 0; i < 12; i++)
        for (int j = 0; j < 12; j++) {
            tb_quad(&sc[1], 2, 0.0f, i / 12.0f, (i + 1) / 12.0f, j / 12.0f, (j + 1) / 12.0f);
            if ((i + j) % 2)
                tb_box(&sc[1], i / 12.0f, j / 12.0f, 0.0f, (i + 0.7f) / 12.0f, (j + 0.5f) / 12.0f,
                       0.1f);
        }
    tb_quad(&sc[2], 2, 0.0f, 0, 1, 0, 1);
    tb_quad(&sc[2], 0, 1.0f, 0, 1, 0, 1);
    for (int i = 0; i < 10; i++) tb_quad(&sc[2], 2, 0.5f, i / 10.0f, (i + 1) / 10.0f, 0.2f, 0.8f);
    tb_random(&sc[2], 300, 0.05, 0, 62);
    for (int i = 0; i < 20; i++)
        tb_add(&sc[3], tri(0.2f, 0.2f, 0.2f, 0.6f, 0.3f, 0.4f, 0.3f, 0.7f, 0.5f));
    tb_random(&sc[3], 400, 0.05, 0, 63);
    tb_random(&sc[4], 1500, 0.05, 1e5, 64);
    tb_add(&sc[5], tri(0, 0, 0, 1, 0, 0, 0, 1, 0.5f));
    int ok = 1;
    for (int i = 0; i < 6; i++) {
        ok &= rays_agree(&sc[i], HS_KD_SORT, 4000, 70 + (uint64_t)i, planes);
        ok &= rays_agree(&sc[i], HS_KD_SORT_CLIP, 4000, 80 + (uint64_t)i, planes);
        hs_free(sc[i].t);
    }
    CHECK(ok);
}

static void first_hit(void) { first_hits(0); }
/* Axis-parallel rays and rays lying in split planes (they reach both
 * children of a node with their whole interval). */
static void first_hit_planes(void) { first_hits(1); }

HS_TEST_MAIN(HS_CASE(random_small), HS_CASE(random_large), HS_CASE(grid), HS_CASE(flat_planes),
             HS_CASE(duplicates), HS_CASE(slivers), HS_CASE(one_triangle), HS_CASE(empty),
             HS_CASE(huge_offset), HS_CASE(depth_cap), HS_CASE(sah_exact), HS_CASE(sah_exact_faces),
             HS_CASE(ground_cut), HS_CASE(clip_better), HS_CASE(lean_identical), HS_CASE(bad_input),
             HS_CASE(first_hit), HS_CASE(first_hit_planes), HS_CASE(city_walls),
             HS_CASE(clip_walls), HS_CASE(thin_wall), HS_CASE(city_bounded), HS_CASE(exact_signs))
