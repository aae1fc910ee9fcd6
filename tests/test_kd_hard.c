/* tests/test_kd_hard.c: the k-d builders on the hard build cases of issue
 * 11, built directly in C: overlapping coplanar triangles (flat, and a
 * 1e-3-thick variant), where every builder grew complete to the depth cap
 * before the duplication rule (builders/sah_eval.h), and deep chains (a
 * mesh at every level of a fanout-1 path), where hier and hier-scan made
 * one leaf of nearly everything before the stall rule (builders/kd_hier.c).
 * Bounds are on counts from the trees (nodes, references, largest leaf,
 * C_SAM), never on time. */
#include "check.h"
#include "kd_testlib.h"
#include "analysis/metrics.h"
#include "builders/accel.h"
#include "builders/kd_build.h"
#include "scenes/gltf.h"

#include "kd_opts.h"

static const hs_kd_method all_methods[] = {HS_KD_SORT, HS_KD_SCAN, HS_KD_SORT_CLIP, HS_KD_HIER,
                                           HS_KD_HIER_SCAN};
#define NMETHODS (sizeof all_methods / sizeof all_methods[0])

/* n triangles with vertices uniform in the square [0, 100]^2 of z = 0 (z
 * uniform in [0, 100 thick] when thick > 0), dealt in index order into
 * `meshes` meshes under one root: every triangle overlaps about 8% of the
 * others (mean area of such a triangle: 11/144 of the square). */
static hs_scene *coplanar(uint32_t n, double thick, uint32_t meshes, uint64_t seed) {
    hs_scene *s = hs_scene_new();
    hs_rng rng;
    hs_rng_seed(&rng, seed);
    uint32_t root = hs_scene_add_node(s, "coplanar", NULL, HS_NONE);
    for (uint32_t g = 0; g < meshes; g++) {
        tl_mesh m = {0};
        uint32_t lo = (uint32_t)((uint64_t)n * g / meshes),
                 hi = (uint32_t)((uint64_t)n * (g + 1) / meshes);
        for (uint32_t i = lo; i < hi; i++) {
            uint32_t v[3];
            for (int k = 0; k < 3; k++) {
                double x = hs_rng_range(&rng, 0, 100), y = hs_rng_range(&rng, 0, 100);
                double z = thick > 0 ? hs_rng_range(&rng, 0, 100 * thick) : 0;
                v[k] = tl_vert(&m, x, y, z);
            }
            tl_tri(&m, v[0], v[1], v[2]);
        }
        uint32_t me = tl_mesh_add(s, &m, NULL);
        hs_scene_add_child(s, root, hs_scene_add_node(s, NULL, NULL, me));
    }
    hs_scene_add_root(s, root);
    return s;
}

/* A chain of `levels` nodes, each a child of the one before, translated by
 * (1, 0, 0) from it and holding one instance of a one-triangle mesh: the
 * triangles lie in a row, node i's box holds triangles i..levels-1. */
static hs_scene *chain(uint32_t levels) {
    hs_scene *s = hs_scene_new();
    tl_mesh m = {0};
    tl_tri(&m, tl_vert(&m, 0, 0, 0), tl_vert(&m, 0.8, 0, 0), tl_vert(&m, 0.4, 0.7, 0.3));
    uint32_t me = tl_mesh_add(s, &m, "tri");
    double t[16];
    tl_translate(t, 1, 0, 0);
    uint32_t at = hs_scene_add_node(s, "chain", NULL, me);
    hs_scene_add_root(s, at);
    for (uint32_t i = 1; i < levels; i++) {
        uint32_t nd = hs_scene_add_node(s, NULL, t, me);
        hs_scene_add_child(s, at, nd);
        at = nd;
    }
    return s;
}

/* n slivers 50 long and 1e-5 wide, at random positions and directions in
 * [0, 100]^3, in `meshes` meshes (the sliver case, for the README
 * figures of sort against sort-clip). */
static hs_scene *slivers(uint32_t n, uint32_t meshes, uint64_t seed) {
    hs_scene *s = hs_scene_new();
    hs_rng rng;
    hs_rng_seed(&rng, seed);
    uint32_t root = hs_scene_add_node(s, "slivers", NULL, HS_NONE);
    for (uint32_t g = 0; g < meshes; g++) {
        tl_mesh m = {0};
        uint32_t lo = (uint32_t)((uint64_t)n * g / meshes),
                 hi = (uint32_t)((uint64_t)n * (g + 1) / meshes);
        for (uint32_t i = lo; i < hi; i++) {
            double c[3], d[3], e[3], len = 0;
            for (int k = 0; k < 3; k++) c[k] = hs_rng_range(&rng, 25, 75);
            do {
                len = 0;
                for (int k = 0; k < 3; k++) {
                    d[k] = hs_rng_range(&rng, -1, 1);
                    len += d[k] * d[k];
                }
            } while (len > 1 || len < 1e-2);
            len = sqrt(len);
            for (int k = 0; k < 3; k++) d[k] /= len;
            /* e: a unit vector across d */
            e[0] = -d[1];
            e[1] = d[0];
            e[2] = 0;
            double el = sqrt(e[0] * e[0] + e[1] * e[1]);
            if (el < 1e-3) {
                e[0] = 1;
                e[1] = 0;
                el = 1;
            }
            uint32_t a = tl_vert(&m, c[0] - 25 * d[0], c[1] - 25 * d[1], c[2] - 25 * d[2]);
            uint32_t b = tl_vert(&m, c[0] + 25 * d[0], c[1] + 25 * d[1], c[2] + 25 * d[2]);
            uint32_t w = tl_vert(&m, c[0] + 1e-5 * e[0] / el, c[1] + 1e-5 * e[1] / el, c[2]);
            tl_tri(&m, a, b, w);
        }
        uint32_t me = tl_mesh_add(s, &m, NULL);
        hs_scene_add_child(s, root, hs_scene_add_node(s, NULL, NULL, me));
    }
    hs_scene_add_root(s, root);
    return s;
}

static hs_hier *hier_of(hs_scene *s) {
    hs_hier *h = tl_hier(s, 0);
    hs_scene_free(s);
    return h;
}

static hs_kd_tree *build(const hs_hier *h, hs_kd_method m, int lazy, unsigned max_depth,
                         hs_counters *c) {
    hs_kd_params p;
    hs_kd_params_default(&p, m);
    p.lazy = lazy;
    p.max_depth = max_depth;
    hs_kd_tree *t = NULL;
    hs_err err;
    if (c) memset(c, 0, sizeof *c);
    if (tbuild(h, &p, c, &t, &err) != HS_OK) {
        fprintf(stderr, "build %s: %s\n", hs_kd_method_name(m), err.msg);
        return NULL;
    }
    if (lazy && hs_kd_expand_all(t, c, &err) != HS_OK) {
        fprintf(stderr, "expand %s: %s\n", hs_kd_method_name(m), err.msg);
        hs_kd_free(t);
        return NULL;
    }
    return t;
}

static uint32_t max_leaf(const hs_kd_node *n) {
    uint32_t k = hs_kd_kind(n);
    if (k == HS_KD_LEAF) return n->u.count;
    if (k > 2) return 0;
    uint32_t a = max_leaf(&n->p.child[0]), b = max_leaf(&n->p.child[1]);
    return a > b ? a : b;
}

/* ==== coplanar ========================================================== */

/* tl_validate, whose completeness test is by bounds: a clipped tree
 * (sort-clip) drops a triangle from voxels its box reaches but it misses,
 * so there the project's validator alone (exact clipping). */
static int valid(const hs_kd_tree *t, char *msg) {
    if (t->params.method != HS_KD_SORT_CLIP) return tl_validate(t, msg);
    hs_err err;
    if (hs_kd_validate(t, 1, &err) == HS_OK) return 1;
    snprintf(msg, 512, "%.500s", err.msg);
    return 0;
}

/* Every builder, eager and lazy (expanded), at the depth cap `depth` (0:
 * the default): valid, lazy == eager, at most refs_per_tri references per
 * triangle. Prints the figures the README quotes. */
static void coplanar_case(uint32_t n, double thick, unsigned depth, double refs_per_tri,
                          size_t nmethods) {
    hs_hier *h = hier_of(coplanar(n, thick, 16, 11));
    CHECK(h);
    for (size_t mi = 0; mi < nmethods; mi++) {
        hs_counters c;
        hs_kd_tree *t = build(h, all_methods[mi], 0, depth, &c);
        CHECK(t);
        char msg[512];
        CHECK_MSG(valid(t, msg), "%s: %s", hs_kd_method_name(all_methods[mi]), msg);
        double k = tl_csam(t) / t->params.sah.k_i;
        printf("%s n=%u thick=%g: %llu nodes, %llu refs (%.1f per triangle), depth %llu of %u, "
               "C_SAM/K_I %.1f\n",
               hs_kd_method_name(all_methods[mi]), n, thick, (unsigned long long)t->nodes,
               (unsigned long long)t->refs, (double)t->refs / n, (unsigned long long)t->depth_max,
               t->params.max_depth, k);
        CHECK_MSG((double)t->refs <= refs_per_tri * n, "%s: %llu refs for %u triangles",
                  hs_kd_method_name(all_methods[mi]), (unsigned long long)t->refs, n);
        /* A tree that helps: cheaper than one leaf of everything. */
        CHECK_MSG(k < 0.8 * n, "%s: C_SAM/K_I %.1f", hs_kd_method_name(all_methods[mi]), k);
        hs_counters cl;
        hs_kd_tree *lz = build(h, all_methods[mi], 1, depth, &cl);
        CHECK(lz);
        CHECK_MSG(tl_same_node(t->root, lz->root, msg), "%s lazy: %s",
                  hs_kd_method_name(all_methods[mi]), msg);
        hs_kd_free(lz);
        hs_kd_free(t);
    }
    hs_hier_free(h);
}

/* 2,000 flat triangles at depth cap 16 (before the rule, sort: complete
 * to the cap, some 2^16 leaves and hundreds of references per triangle). */
static void coplanar_flat(void) { coplanar_case(2000, 0, 16, 64, NMETHODS); }
/* The same 1e-3 thick (the voxel a slab, no longer flat), 5,000 at the
 * default cap, every builder: before the flat rule weighed the primitives
 * of cuts with hierarchy nodes (kd_cut.c) and sort-clip's second pass
 * took small thin voxels (kd_sort.c), hier made 169, hier-scan 186 and
 * sort-clip 296 references per triangle (README "Hard cases: coplanar");
 * now 11, 11 and 42. */
static void coplanar_thick(void) { coplanar_case(5000, 1e-3, 0, 64, NMETHODS); }
/* sort-clip's work on 20,000 flat triangles (the clip stop of
 * builders/kd_sort.c): before it, 995k clips (50 per triangle) and 25.9
 * references per triangle (at 10^6: 58 M clips, 30 per triangle); now
 * 11 and 6.6. Counted, eager and lazy: clips and references per
 * triangle bounded, lazy == eager. */
static void coplanar_clip_work(void) {
    const uint32_t n = 20000;
    hs_hier *h = hier_of(coplanar(n, 0, 16, 11));
    CHECK(h);
    hs_counters c, cl;
    hs_kd_tree *t = build(h, HS_KD_SORT_CLIP, 0, 0, &c);
    CHECK(t);
    printf("sort-clip n=%u flat: %llu nodes, %.1f refs and %.1f clips per triangle\n", n,
           (unsigned long long)t->nodes, (double)t->refs / n, (double)c.clips / n);
    CHECK_MSG(c.clips <= 20ull * n, "%llu clips", (unsigned long long)c.clips);
    CHECK_MSG(t->refs <= 12ull * n, "%llu refs", (unsigned long long)t->refs);
    hs_kd_tree *lz = build(h, HS_KD_SORT_CLIP, 1, 0, &cl);
    CHECK(lz);
    char msg[512];
    CHECK_MSG(tl_same_node(t->root, lz->root, msg), "lazy: %s", msg);
    CHECK_EQ_U(cl.clips, c.clips);
    hs_kd_free(lz);
    hs_kd_free(t);
    hs_hier_free(h);
}

/* 8,000 at the default cap (25), every builder. */
static void coplanar_default_cap(void) { coplanar_case(8000, 0, 0, 64, NMETHODS); }

/* The rule is what bounds it: off, sort at depth 12 fills the cap. */
static void coplanar_rule_off(void) {
    hs_hier *h = hier_of(coplanar(2000, 0, 16, 11));
    CHECK(h);
    int was = set_opt(&t_opts.flat_off, 1);
    hs_counters c;
    hs_kd_tree *t = build(h, HS_KD_SORT, 0, 12, &c);
    set_opt(&t_opts.flat_off, was);
    CHECK(t);
    printf("rule off: %llu nodes, %llu refs, depth %llu\n", (unsigned long long)t->nodes,
           (unsigned long long)t->refs, (unsigned long long)t->depth_max);
    CHECK_EQ_U(t->depth_max, 12);
    CHECK(t->refs > 64 * 2000);
    hs_kd_free(t);
    hs_hier_free(h);
}

/* `median`, the registry's example builder (builders/kd_median.c: no SAH,
 * leaves of at most 4), through hs_accel, eager and lazy (expanded), at
 * the depth cap `depth` (0: the default): valid, the two trees the same,
 * at most 64 references per triangle, cheaper than one leaf. Before its
 * duplication budget it grew complete to the cap: 2,000 flat triangles at
 * cap 16 gave 19.7 M references (9,845 per triangle), 5,000 1e-3-thick
 * ones 89.8 M at cap 16 and 3.1 G at the default cap (24). */
static void median_case(uint32_t n, double thick, unsigned depth) {
    hs_hier *h = hier_of(coplanar(n, thick, 16, 11));
    CHECK(h);
    const hs_accel_builder *b = hs_accel_builder_find("kd", "median");
    CHECK(b);
    if (!h || !b) {
        hs_hier_free(h);
        return;
    }
    hs_accel_params p;
    hs_accel_params_default(b, &p);
    p.max_depth = depth;
    hs_accel *e = NULL, *l = NULL;
    hs_err err;
    CHECK_OK(hs_accel_build(b, h, &p, NULL, &e, &err), &err);
    p.lazy = 1;
    CHECK_OK(hs_accel_build(b, h, &p, NULL, &l, &err), &err);
    if (e && l) {
        CHECK_MSG(hs_accel_validate(e, &err) == HS_OK, "eager: %s", err.msg);
        CHECK_OK(hs_accel_expand_all(l, NULL, &err), &err);
        hs_accel_stats se, sl;
        hs_accel_stats_get(e, &se);
        hs_accel_stats_get(l, &sl);
        hs_kd_metrics me, ml;
        CHECK_OK(hs_metrics_get(e, &me, &err), &err);
        CHECK_OK(hs_metrics_get(l, &ml, &err), &err);
        double k = me.cost_tree.c_sam / p.sah.k_i;
        printf("median n=%u thick=%g cap %u: %llu nodes, %llu refs (%.1f per triangle), depth "
               "%llu, C_SAM/K_I %.1f\n",
               n, thick, depth, (unsigned long long)se.nodes, (unsigned long long)se.refs,
               (double)se.refs / n, (unsigned long long)se.depth_max, k);
        CHECK_MSG((double)se.refs <= 64.0 * n, "%llu refs for %u triangles",
                  (unsigned long long)se.refs, n);
        CHECK_MSG(k < 0.8 * n, "C_SAM/K_I %.1f", k);
        CHECK(sl.unbuilt == 0 && sl.nodes == se.nodes && sl.refs == se.refs &&
              sl.depth_max == se.depth_max && ml.cost_tree.c_sam == me.cost_tree.c_sam);
    }
    hs_accel_free(e);
    hs_accel_free(l);
    hs_hier_free(h);
}

static void coplanar_median(void) {
    median_case(2000, 0, 16);
    median_case(5000, 1e-3, 16);
    median_case(5000, 1e-3, 0);
    median_case(20000, 0, 0);
}

/* ==== chains ============================================================ */

/* hier and hier-scan, eager and lazy, on a chain: the largest leaf is
 * small and C_SAM within 2x of sort's; net: the stall rule fires
 * (fallbacks; before it, 20,000 levels gave one leaf of 18,500 triangles). */
static void chain_case(uint32_t levels, int net) {
    hs_hier *h = hier_of(chain(levels));
    CHECK(h);
    hs_counters cs;
    hs_kd_tree *ref = build(h, HS_KD_SORT, 0, 0, &cs);
    CHECK(ref);
    double kref = tl_csam(ref) / ref->params.sah.k_i;
    uint32_t lref = max_leaf(ref->root);
    hs_kd_free(ref);
    hs_kd_method ms[2] = {HS_KD_HIER, HS_KD_HIER_SCAN};
    for (int mi = 0; mi < 2; mi++) {
        hs_counters c;
        hs_kd_tree *t = build(h, ms[mi], 0, 0, &c);
        CHECK(t);
        char msg[512];
        CHECK_MSG(tl_validate(t, msg), "%s", msg);
        double k = tl_csam(t) / t->params.sah.k_i;
        uint32_t l = max_leaf(t->root);
        printf("chain %u %s: C_SAM/K_I %.2f (sort %.2f), largest leaf %u (sort %u), "
               "fallbacks %llu, depth %llu\n",
               levels, hs_kd_method_name(ms[mi]), k, kref, l, lref, (unsigned long long)c.fallbacks,
               (unsigned long long)t->depth_max);
        CHECK(net ? c.fallbacks > 0 : c.fallbacks == 0);
        CHECK_MSG(l <= 2 * lref + 32, "largest leaf %u vs sort's %u", l, lref);
        CHECK_MSG(k <= 2 * kref, "C_SAM/K_I %.2f vs sort's %.2f", k, kref);
        hs_counters cl;
        hs_kd_tree *lz = build(h, ms[mi], 1, 0, &cl);
        CHECK(lz);
        CHECK_MSG(tl_same_node(t->root, lz->root, msg), "lazy: %s", msg);
        hs_kd_free(lz);
        hs_kd_free(t);
    }
    hs_hier_free(h);
}

/* 1,000 levels: a peel takes 1/20 of what is left, no stall; the tree is
 * fine without the net. */
static void chain_1k(void) { chain_case(1000, 0); }
static void chain_20k(void) { chain_case(20000, 1); }

/* ==== files for the README figures =====================================
 * `test_kd_hard write coplanar N THICK FILE.glb`, `... write chain LEVELS
 * FILE.glb` and `... write slivers N FILE.glb` save the scenes above, so that `hiersah build`
 * can be timed on them (README "Hard cases"). */
static int write_scene(int argc, char **argv) {
    hs_scene *s = NULL;
    const char *path = NULL;
    if (argc == 6 && strcmp(argv[2], "coplanar") == 0) {
        s = coplanar((uint32_t)strtoul(argv[3], NULL, 10), atof(argv[4]), 16, 11);
        path = argv[5];
    } else if (argc == 5 && strcmp(argv[2], "slivers") == 0) {
        s = slivers((uint32_t)strtoul(argv[3], NULL, 10), 16, 5);
        path = argv[4];
    } else if (argc == 5 && strcmp(argv[2], "chain") == 0) {
        s = chain((uint32_t)strtoul(argv[3], NULL, 10));
        path = argv[4];
    } else {
        fprintf(stderr, "usage: test_kd_hard write coplanar N THICK FILE | chain LEVELS FILE | "
                        "slivers N FILE\n");
        return 2;
    }
    hs_err err;
    hs_status st = hs_gltf_save(s, path, &err);
    hs_scene_free(s);
    if (st != HS_OK) {
        fprintf(stderr, "%s: %s\n", path, err.msg);
        return 1;
    }
    return 0;
}

int main(int argc, char **argv) {
    static const hs_test_case cases[] = {
        HS_CASE(coplanar_flat),     HS_CASE(coplanar_thick),     HS_CASE(coplanar_default_cap),
        HS_CASE(coplanar_rule_off), HS_CASE(coplanar_clip_work), HS_CASE(coplanar_median),
        HS_CASE(chain_1k),          HS_CASE(chain_20k)};
    if (argc >= 2 && strcmp(argv[1], "write") == 0) return write_scene(argc, argv);
    return hs_test_main(argc, argv, cases, sizeof cases / sizeof cases[0]);
}
