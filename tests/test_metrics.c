/* tests/test_metrics.c: C_SAM, q and shape figures of k-d trees, measured
 * ray cost, the JSON writer, and the PNG render and heatmap. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <math.h>
#include <png.h>
#include <unistd.h>

#include "analysis/hier_quality.h"
#include "analysis/image.h"
#include "analysis/metrics.h"
#include "check.h"
#include "jsonv.h"
#include "kd_as_accel.h"
#include "refbuild.h"
#include "scenes/gen.h"

/* ==== hand-made trees ================================================= */

/* A tree whose nodes the test lays out itself (no driver): root + leaves. */
typedef struct handmade {
    hs_kd_tree *t;
    hs_kd_node *nodes;
    uint32_t *refs;
} handmade;

static void handmade_free(handmade *m) {
    hs_free(m->nodes);
    hs_free(m->refs);
    hs_kd_free(m->t); /* no impl: frees the struct only */
}

static hs_kd_tree *bare_tree(const hs_hier *h, hs_aabb bounds) {
    hs_kd_tree *t = hs_xcalloc(1, sizeof *t);
    t->hier = h;
    t->bounds = bounds;
    hs_kd_params_default(&t->params, HS_KD_SORT);
    t->params.max_depth = 20;
    return t;
}

static hs_aabb box(float x0, float y0, float z0, float x1, float y1, float z1) {
    hs_aabb b = {{x0, y0, z0}, {x1, y1, z1}};
    return b;
}

/* n small triangles spread along x in [0, len]. */
static hs_hier *row_hier(uint32_t n, float len) {
    hs_tri *t = hs_xmalloc(n * sizeof(hs_tri));
    for (uint32_t i = 0; i < n; i++) {
        float x = len * (i + 0.5f) / n;
        t[i].v[0] = rb_v(x, 0, 0);
        t[i].v[1] = rb_v(x, 1, 0);
        t[i].v[2] = rb_v(x, 0, 1);
    }
    t[0].v[0].x = 0;
    t[n - 1].v[0].x = len;
    hs_hier *h = rb_hier(t, n);
    hs_free(t);
    return h;
}

/* Root split at x = 1 of [0,4]x[0,1]x[0,1]: left leaf 2 refs, right 5. */
static void csam_one_split(void) {
    hs_hier *h = row_hier(6, 4.0f);
    handmade m = {bare_tree(h, box(0, 0, 0, 4, 1, 1)), hs_xcalloc(3, sizeof(hs_kd_node)),
                  hs_xmalloc(7 * sizeof(uint32_t))};
    uint32_t r[7] = {0, 1, 1, 2, 3, 4, 5};
    memcpy(m.refs, r, sizeof r);
    m.nodes[0].kind = 0;
    m.nodes[0].u.split = 1.0f;
    m.nodes[0].p.child = &m.nodes[1];
    m.nodes[1].kind = HS_KD_LEAF;
    m.nodes[1].u.count = 2;
    m.nodes[1].p.refs = m.refs;
    m.nodes[2].kind = HS_KD_LEAF;
    m.nodes[2].u.count = 5;
    m.nodes[2].p.refs = m.refs + 2;
    m.t->root = &m.nodes[0];
    hs_kd_metrics km;
    hs_err err;
    CHECK_OK(hs_metrics_get(TA(m.t), &km, &err), &err);
    /* SA = 2(4 + 1 + 4) = 18, SA_L = 2(1 + 1 + 1) = 6, SA_R = 2(3 + 1 + 3) = 14. */
    const hs_sah sets[2] = {hs_sah_default(), hs_sah_pbrt()};
    const hs_kd_cost *got[2] = {&km.cost_default, &km.cost_pbrt};
    for (int i = 0; i < 2; i++) {
        double want = sets[i].c_i + 6.0 / 18.0 * sets[i].k_i * 2 + 14.0 / 18.0 * sets[i].k_i * 5;
        CHECK_MSG(fabs(got[i]->c_sam - want) < 1e-12 * want, "%s: C_SAM %.17g want %.17g",
                  sets[i].name, got[i]->c_sam, want);
        CHECK(fabs(got[i]->inner_part - sets[i].c_i) < 1e-15);
        double c = sets[i].k_i * 3.5;
        CHECK(fabs(got[i]->c_leaf - c) < 1e-12);
        /* q uses the fixed leaf bound c = F = 2, not the mean leaf cost. */
        double q = pow(want / sets[i].k_i / (2.0 * 6.0), 1.0 / log2(6.0));
        CHECK_MSG(fabs(got[i]->q - q) < 1e-12, "q %.17g want %.17g", got[i]->q, q);
        CHECK(strcmp(got[i]->sah.name, sets[i].name) == 0);
    }
    CHECK(km.cost_tree.c_sam == km.cost_default.c_sam);
    CHECK_EQ_U(km.prims, 6);
    CHECK_EQ_U(km.nodes, 3);
    CHECK_EQ_U(km.inner, 1);
    CHECK_EQ_U(km.leaves, 2);
    CHECK_EQ_U(km.empty_leaves, 0);
    CHECK_EQ_U(km.refs, 7);
    CHECK_EQ_U(km.distinct, 6);
    CHECK_EQ_U(km.depth_max, 1);
    CHECK(km.depth_mean == 1.0);
    CHECK(fabs(km.refs_per_prim - 7.0 / 6.0) < 1e-15);
    CHECK(km.refs_per_leaf == 3.5);
    CHECK_EQ_U(km.leaf_max, 5);
    CHECK_EQ_U(km.leaf_hist[2], 1); /* 2 refs: bucket [2, 4) */
    CHECK_EQ_U(km.leaf_hist[3], 1); /* 5 refs: bucket [4, 8) */
    CHECK(km.complete && km.unbuilt == 0);
    hs_kd_cost kc;
    hs_sah pb = hs_sah_pbrt();
    CHECK_OK(hs_metrics_cost(TA(m.t), &pb, &kc, &err), &err);
    CHECK(kc.c_sam == km.cost_pbrt.c_sam);
    /* An empty leaf costs nothing, counts as a leaf, not in c. */
    m.nodes[1].u.count = 0;
    CHECK_OK(hs_metrics_get(TA(m.t), &km, &err), &err);
    double want = 1.0 + 14.0 / 18.0 * 1.5 * 5;
    CHECK(fabs(km.cost_default.c_sam - want) < 1e-12);
    CHECK(fabs(km.cost_default.c_leaf - 1.5 * 5) < 1e-12);
    CHECK_EQ_U(km.empty_leaves, 1);
    CHECK_EQ_U(km.leaf_hist[0], 1);
    CHECK_EQ_U(km.distinct, 5);
    /* A reference past the hierarchy is reported, not followed. */
    m.refs[3] = 99;
    CHECK(hs_metrics_get(TA(m.t), &km, &err) == HS_ERR_INTERNAL && strstr(err.msg, "99"));
    handmade_free(&m);
    hs_hier_free(h);
}

/* One leaf holding all n primitives: C_SAM = K_I n, so under either SAH
 * set q = (n / (2 n))^(1 / log2 n) = 2^(-1 / log2 n): 1/2 at n = 2,
 * 0.933 at n = 1024, approaching 1 as n grows; undefined for n = 1. */
static void q_leaf_only(void) {
    uint32_t ns[4] = {2, 10, 1000, 65536};
    for (int i = 0; i < 4; i++) {
        uint32_t n = ns[i];
        hs_hier *h = row_hier(n, 3.0f);
        handmade m = {bare_tree(h, h->bounds), hs_xcalloc(1, sizeof(hs_kd_node)),
                      hs_xmalloc(n * sizeof(uint32_t))};
        for (uint32_t k = 0; k < n; k++) m.refs[k] = k;
        m.nodes[0].kind = HS_KD_LEAF;
        m.nodes[0].u.count = n;
        m.nodes[0].p.refs = m.refs;
        m.t->root = m.nodes;
        hs_kd_metrics km;
        hs_err err;
        CHECK_OK(hs_metrics_get(TA(m.t), &km, &err), &err);
        CHECK(fabs(km.cost_default.c_sam - 1.5 * n) < 1e-9 * n);
        CHECK(fabs(km.cost_pbrt.c_sam - 80.0 * n) < 1e-9 * n);
        double want = pow(2.0, -1.0 / log2((double)n));
        CHECK_MSG(fabs(km.cost_default.q - want) < 1e-12, "n %u: q %.17g want %.17g", n,
                  km.cost_default.q, want);
        CHECK(fabs(km.cost_pbrt.q - want) < 1e-12);
        CHECK(km.cost_default.q >= 0.5 && km.cost_default.q < 1.0);
        CHECK_EQ_U(km.depth_max, 0);
        CHECK_EQ_U(km.leaf_hist[32 - __builtin_clz(n)], 1);
        handmade_free(&m);
        hs_hier_free(h);
    }
    CHECK(fabs(hs_quality(1.5 * 1024, 1.5, 1024, 2) - pow(2.0, -0.1)) < 1e-15);
    CHECK(fabs(hs_quality(1.5 * 2, 1.5, 2, 2) - 0.5) < 1e-15);
    /* The definition read back: a binary tree of cost 2 n^(1 + log2 q) has
     * quality q; an F-ary one of cost F n^(1 + log_F q) too. */
    double qs[3] = {0.3, 0.55, 0.9}, ns2[3] = {100, 1e4, 1e7}, fs[3] = {2, 4, 64};
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
            for (int c = 0; c < 3; c++) {
                double F = fs[c], n = ns2[b], q = qs[a];
                double cost = 1.5 * F * pow(n, 1.0 + log(q) / log(F));
                double got = hs_quality(cost, 1.5, n, F);
                CHECK_MSG(fabs(got - q) < 1e-12, "F %g n %g q %g: got %.17g", F, n, q, got);
            }
    /* One F-ary leaf node of n primitives: q = F^(-1 / log_F n). */
    CHECK(fabs(hs_quality(80.0 * 4096, 80.0, 4096, 8) - pow(8.0, -1.0 / 4.0)) < 1e-15);
    /* C_SAM = F n primitive tests is the bound q = 1. */
    CHECK(fabs(hs_quality(2.0 * 500, 1.0, 500, 2) - 1.0) < 1e-15);
    CHECK(isnan(hs_quality(1.5, 1.5, 1.0, 2)));
    CHECK(isnan(hs_quality(0.0, 1.5, 10.0, 2)));
    CHECK(isnan(hs_quality(3.0, 0.0, 10.0, 2)));
    CHECK(isnan(hs_quality(3.0, 1.5, 10.0, 1)));
    CHECK(isnan(hs_quality(INFINITY, 1.5, 10.0, 2)));
    CHECK(fabs(hs_quality(8.0, 1.0, 64.0, 2) - pow(8.0 / 128.0, 1.0 / 6.0)) < 1e-15);
}

/* Independent recursive C_SAM (the definition, read literally). */
static double rec_cost(const hs_kd_node *n, hs_aabb vox, const hs_sah *s) {
    uint32_t k = hs_kd_kind(n);
    if (k == HS_KD_LEAF) return s->k_i * n->u.count;
    if (k == HS_KD_UNBUILT) return 0.0;
    hs_aabb lo = vox, hi = vox;
    if (k == 0) {
        lo.hi.x = n->u.split;
        hi.lo.x = n->u.split;
    } else if (k == 1) {
        lo.hi.y = n->u.split;
        hi.lo.y = n->u.split;
    } else {
        lo.hi.z = n->u.split;
        hi.lo.z = n->u.split;
    }
    double a = hs_aabb_area(vox);
    double pl = a > 0 ? hs_aabb_area(lo) / a : 0.5, ph = a > 0 ? hs_aabb_area(hi) / a : 0.5;
    return s->c_i + pl * rec_cost(&n->p.child[0], lo, s) + ph * rec_cost(&n->p.child[1], hi, s);
}

static void csam_recursive(void) {
    uint32_t n = 5000;
    hs_tri *tris = rb_random_tris(n, 0.05f, 81);
    hs_hier *h = rb_hier(tris, n);
    hs_kd_tree *t = rb_build(h, 0);
    hs_kd_metrics km;
    hs_err err;
    CHECK_OK(hs_metrics_get(TA(t), &km, &err), &err);
    hs_sah d = hs_sah_default(), p = hs_sah_pbrt();
    double cd = rec_cost(t->root, t->bounds, &d), cp = rec_cost(t->root, t->bounds, &p);
    CHECK_MSG(fabs(km.cost_default.c_sam - cd) < 1e-9 * cd, "%.17g vs %.17g", km.cost_default.c_sam,
              cd);
    CHECK(fabs(km.cost_pbrt.c_sam - cp) < 1e-9 * cp);
    /* Shape figures agree with the driver's own counts. */
    CHECK_EQ_U(km.nodes, t->nodes);
    CHECK_EQ_U(km.leaves, t->leaves);
    CHECK_EQ_U(km.refs, t->refs);
    CHECK_EQ_U(km.depth_max, t->depth_max);
    CHECK_EQ_U(km.distinct, hs_kd_distinct_refs(t));
    CHECK_EQ_U(km.distinct, n);
    CHECK_EQ_U(km.inner + km.leaves, km.nodes);
    uint64_t hsum = 0;
    for (int i = 0; i < HS_METRICS_HIST; i++) hsum += km.leaf_hist[i];
    CHECK_EQ_U(hsum, km.leaves);
    /* q from the recursive cost and the definition (c = F = 2). */
    double q = pow(cd / 1.5 / (2.0 * n), 1.0 / log2((double)n));
    CHECK_MSG(fabs(km.cost_default.q - q) < 1e-9, "q %.17g want %.17g", km.cost_default.q, q);
    /* Far cheaper than one leaf (K_I n), and q says so: the leaf's q is
     * 2^(-1 / log2 n). */
    CHECK(cd < 0.05 * 1.5 * n);
    CHECK(km.cost_default.q > 0 && km.cost_default.q < pow(2.0, -1.0 / log2((double)n)));
    CHECK(km.refs_per_leaf > 1 && km.refs_per_leaf <= 4.0 + 1e-9);
    CHECK(km.refs_per_prim >= 1.0);
    /* Every builder's tree: the walk equals the recursion, and the exact
     * SAH builders beat the median split on the SAH they minimise. */
    double median_cost = cd;
    for (int m = 0; m < HS_KD_NMETHODS; m++) {
        hs_kd_params bp;
        hs_kd_params_default(&bp, (hs_kd_method)m);
        hs_kd_tree *bt;
        CHECK_OK(hs_kd_build(h, &bp, NULL, &bt, &err), &err);
        hs_kd_metrics bm;
        CHECK_OK(hs_metrics_get(TA(bt), &bm, &err), &err);
        double r = rec_cost(bt->root, bt->bounds, &d);
        CHECK_MSG(fabs(bm.cost_default.c_sam - r) < 1e-9 * r, "%s: %.17g vs %.17g",
                  hs_kd_method_name((hs_kd_method)m), bm.cost_default.c_sam, r);
        CHECK_EQ_U(bm.nodes, bt->nodes);
        CHECK_EQ_U(bm.distinct, n);
        CHECK(bm.complete && isfinite(bm.cost_default.q) && isfinite(bm.cost_pbrt.q));
        if (m == HS_KD_SORT || m == HS_KD_SORT_CLIP)
            CHECK_MSG(bm.cost_default.c_sam < median_cost, "%s C_SAM %g, median %g",
                      hs_kd_method_name((hs_kd_method)m), bm.cost_default.c_sam, median_cost);
        hs_kd_free(bt);
    }
    hs_kd_free(t);
    hs_hier_free(h);
    hs_free(tris);
}

/* q of one tree of t's family under the default set. */
static double tree_q(hs_kd_tree *t, double *c_sam) {
    hs_kd_metrics km;
    hs_err err;
    *c_sam = NAN;
    if (hs_metrics_get(TA(t), &km, &err) != HS_OK) {
        fprintf(stderr, "metrics: %s\n", err.msg);
        return NAN;
    }
    *c_sam = km.cost_default.c_sam;
    return km.cost_default.q;
}

/* On every generated family q ranks the trees as their cost does: one leaf
 * (q = 2^(-1 / log2 n)) > an SAH tree cut off at depth 1 > a median-split
 * tree (tests/refbuild.h) > the full SAH tree (sort). */
static void q_order_families(void) {
    const char *const *fam = hs_gen_families();
    int nf = 0;
    for (; fam[nf]; nf++) {
        uint64_t want = hs_gen_min_n(fam[nf]) > 3000 ? hs_gen_min_n(fam[nf]) : 3000;
        hs_gen_params gp = {fam[nf], want, 7, 0, 0};
        hs_scene *sc;
        hs_hier *h;
        hs_err err;
        CHECK_OK(hs_gen(&gp, &sc, &err), &err);
        CHECK_OK(hs_hier_from_scene(sc, NULL, &h, &err), &err);
        hs_scene_free(sc);
        double n = h->ntris;
        /* One leaf, through the driver: the reference method with no
         * leaf-size limit. */
        unsigned keep = rb_leaf_max;
        rb_leaf_max = UINT32_MAX;
        hs_kd_tree *leaf = rb_build(h, 0);
        rb_leaf_max = keep;
        hs_kd_tree *med = rb_build(h, 0), *sah, *d1;
        hs_kd_params p;
        hs_kd_params_default(&p, HS_KD_SORT);
        CHECK_OK(hs_kd_build(h, &p, NULL, &sah, &err), &err);
        p.max_depth = 1;
        CHECK_OK(hs_kd_build(h, &p, NULL, &d1, &err), &err);
        double c0 = NAN, c1 = NAN, cm = NAN, cs = NAN;
        double q0 = tree_q(leaf, &c0), q1 = tree_q(d1, &c1), qm = tree_q(med, &cm),
               qs = tree_q(sah, &cs);
        hs_hier_cost hc;
        hs_sah d = hs_sah_default();
        CHECK_OK(hs_hier_cost_get(h, &d, &hc, &err), &err);
        printf(
            "%-10s n %6.0f  one leaf q %.4f (C_SAM %.6g)  depth 1 q %.4f (%.6g)  "
            "median q %.4f (%.6g)  sah q %.4f (%.6g)  hierarchy F_I %.0f q_I %.4f (F = 2: %.4f)\n",
            fam[nf], n, q0, c0, q1, c1, qm, cm, qs, cs, hc.fanout, hc.q, hc.q_binary);
        CHECK_EQ_U(leaf->leaves, 1);
        CHECK_MSG(fabs(q0 - pow(2.0, -1.0 / log2(n))) < 1e-12, "%s: one leaf q %.17g", fam[nf], q0);
        CHECK_MSG(q0 >= q1 && q1 > qm && qm > qs, "%s: q leaf %g, depth 1 %g, median %g, sah %g",
                  fam[nf], q0, q1, qm, qs);
        /* ... and the order of q is the order of C_SAM (same n). */
        CHECK(c0 >= c1 && c1 > cm && cm > cs);
        CHECK(qs > 0 && q0 < 1);
        hs_kd_free(leaf);
        hs_kd_free(med);
        hs_kd_free(sah);
        hs_kd_free(d1);
        hs_hier_free(h);
    }
    CHECK(nf == 11); /* every family of scenes/gen.h, anim included */
}

/* ==== the input hierarchy's own quality (assumption 1) =============== */

/* A scene-graph node over tris[lo, hi): a mesh of the triangles when there
 * are at most 16, else 4 child nodes over equal quarters. */
static uint32_t quad_node(hs_scene *s, const hs_tri *tris, uint32_t lo, uint32_t hi) {
    uint32_t m = hi - lo;
    if (m <= 16) {
        float *pos = hs_xmalloc(9 * m * sizeof(float));
        uint32_t *idx = hs_xmalloc(3 * m * sizeof(uint32_t));
        memcpy(pos, tris + lo, 9 * m * sizeof(float));
        for (uint32_t k = 0; k < 3 * m; k++) idx[k] = k;
        return hs_scene_add_node(s, "leaf", NULL, hs_scene_add_mesh(s, "g", 3 * m, pos, m, idx));
    }
    uint32_t nd = hs_scene_add_node(s, "inner", NULL, HS_NONE);
    for (uint32_t q = 0; q < 4; q++)
        hs_scene_add_child(s, nd, quad_node(s, tris, lo + q * (m / 4), lo + (q + 1) * (m / 4)));
    return nd;
}

static hs_hier *quad_hier(const hs_tri *tris, uint32_t n) {
    hs_scene *s = hs_scene_new();
    hs_scene_add_root(s, quad_node(s, tris, 0, n));
    hs_hier *h;
    hs_err err;
    if (hs_scene_validate(s, &err) != HS_OK || hs_hier_from_scene(s, NULL, &h, &err) != HS_OK) {
        fprintf(stderr, "quad_hier: %s\n", err.msg);
        exit(1);
    }
    hs_scene_free(s);
    return h;
}

/* A 4-ary hierarchy over Morton-ordered triangles (a good "rough sort")
 * and the same hierarchy over the same triangles in random order: the
 * random one costs more and has the worse q_I. The cost is checked
 * against a recursion over the nodes; one node over everything has
 * q_I = 1/n. */
static double hier_rec(const hs_hier *h, uint32_t i, const hs_sah *s) {
    const hs_hnode *nd = &h->nodes[i];
    double c = s->k_i * nd->ndirect + (nd->nchildren ? s->c_i : 0.0);
    for (uint32_t k = 0; k < nd->nchildren; k++)
        c += hs_aabb_area(h->nodes[nd->child_first + k].box) / hs_aabb_area(nd->box) *
             hier_rec(h, nd->child_first + k, s);
    return c;
}

static void hier_q_balanced_random(void) {
    uint32_t n = 16 * 256;
    hs_tri *good = rb_random_tris(n, 0.02f, 5), *bad = hs_xmalloc(n * sizeof(hs_tri));
    memcpy(bad, good, n * sizeof(hs_tri));
    hs_rng r;
    hs_rng_seed(&r, 9);
    for (uint32_t i = n - 1; i > 0; i--) {
        uint32_t j = hs_rng_below(&r, i + 1);
        hs_tri t = bad[i];
        bad[i] = bad[j];
        bad[j] = t;
    }
    hs_hier *hg = quad_hier(good, n), *hb = quad_hier(bad, n);
    CHECK_EQ_U(hg->fanout_max, hb->fanout_max);
    CHECK(hg->fanout_max == 16);
    hs_sah d = hs_sah_default();
    hs_hier_cost cg, cb;
    hs_err err;
    CHECK_OK(hs_hier_cost_get(hg, &d, &cg, &err), &err);
    CHECK_OK(hs_hier_cost_get(hb, &d, &cb, &err), &err);
    double rg = hier_rec(hg, 0, &d), rb = hier_rec(hb, 0, &d);
    CHECK_MSG(fabs(cg.c_sam - rg) < 1e-9 * rg && fabs(cb.c_sam - rb) < 1e-9 * rb,
              "%.17g vs %.17g, %.17g vs %.17g", cg.c_sam, rg, cb.c_sam, rb);
    CHECK(fabs(cg.inner_part + cg.leaf_part - cg.c_sam) < 1e-9 * cg.c_sam);
    double qg = pow(cg.c_sam / 1.5 / (16.0 * n), log(16.0) / log((double)n));
    CHECK(fabs(cg.q - qg) < 1e-12 && cg.fanout == 16 && cg.n == n);
    CHECK(fabs(cg.q_binary - hs_quality(cg.c_sam, 1.5, n, 2)) < 1e-15);
    printf(
        "balanced: C_SAM %.6g q_I %.4f (binary %.4f); random: C_SAM %.6g q_I %.4f (binary %.4f)\n",
        cg.c_sam, cg.q, cg.q_binary, cb.c_sam, cb.q, cb.q_binary);
    CHECK(cb.c_sam > 2 * cg.c_sam);
    CHECK(cg.q < cb.q && cg.q > 0 && cb.q < 1);
    /* One node over all n primitives (rb_hier with no grouping). */
    hs_scene *s = hs_scene_new();
    float *pos = hs_xmalloc(9 * n * sizeof(float));
    uint32_t *idx = hs_xmalloc(3 * n * sizeof(uint32_t));
    memcpy(pos, good, 9 * n * sizeof(float));
    for (uint32_t k = 0; k < 3 * n; k++) idx[k] = k;
    hs_scene_add_root(
        s, hs_scene_add_node(s, "all", NULL, hs_scene_add_mesh(s, "m", 3 * n, pos, n, idx)));
    hs_hier *h1;
    CHECK_OK(hs_hier_from_scene(s, NULL, &h1, &err), &err);
    hs_hier_cost c1;
    CHECK_OK(hs_hier_cost_get(h1, &d, &c1, &err), &err);
    /* scene node -> mesh node (n direct primitives): C_I + K_I n, F_I = n. */
    CHECK(c1.fanout == n && fabs(c1.c_sam - (1.0 + 1.5 * n)) < 1e-9 * n);
    CHECK(fabs(c1.q - (1.0 + 1.5 * n) / 1.5 / ((double)n * n)) < 1e-12);
    hs_hier empty = {0};
    CHECK(hs_hier_cost_get(&empty, &d, &c1, &err) == HS_ERR_INPUT);
    hs_scene_free(s);
    hs_hier_free(h1);
    hs_hier_free(hg);
    hs_hier_free(hb);
    hs_free(good);
    hs_free(bad);
}

static hs_view test_view(void) {
    hs_view v;
    memset(&v, 0, sizeof v);
    v.name = "metrics \"view\"";
    v.eye[0] = 0.5;
    v.eye[1] = 0.6;
    v.eye[2] = -1.6;
    v.target[0] = 0.5;
    v.target[1] = 0.5;
    v.target[2] = 0.5;
    v.up[1] = 1;
    v.fov_y = 40;
    return v;
}

/* A lazy tree: the built part's cost, unbuilt mass, q withheld; once fully
 * expanded, the eager tree's figures exactly. */
static void lazy_partial(void) {
    uint32_t n = 5000;
    hs_tri *tris = rb_random_tris(n, 0.05f, 91);
    hs_hier *h = rb_hier(tris, n);
    hs_kd_tree *e = rb_build(h, 0), *l = rb_build(h, 1);
    hs_kd_metrics me, ml;
    hs_ray_metrics rm;
    hs_err err;
    CHECK_OK(hs_metrics_get(TA(e), &me, &err), &err);
    CHECK_OK(hs_metrics_get(TA(l), &ml, &err), &err);
    CHECK(!ml.complete && ml.unbuilt == 1 && ml.nodes == 0 && ml.unbuilt_prob == 1.0);
    CHECK(ml.cost_default.c_sam == 0.0 && isnan(ml.cost_default.q));
    hs_view v = test_view();
    v.fov_y = 8; /* a narrow view: part of the tree */
    CHECK_OK(hs_metrics_rays(TA(l), &v, 16, 16, 2, &rm, NULL, &err), &err);
    CHECK(rm.expansions > 0 && rm.expansions == l->nodes);
    CHECK_OK(hs_metrics_get(TA(l), &ml, &err), &err);
    CHECK(!ml.complete && ml.unbuilt > 0);
    CHECK(ml.unbuilt_prob > 0 && ml.unbuilt_prob < 1.0 * ml.unbuilt);
    CHECK(ml.nodes < me.nodes);
    CHECK(ml.cost_default.c_sam > 0 && ml.cost_default.c_sam < me.cost_default.c_sam);
    CHECK(isnan(ml.cost_default.q) && isnan(ml.cost_pbrt.q));
    CHECK_OK(hs_kd_expand_all(l, NULL, &err), &err);
    CHECK_OK(hs_metrics_get(TA(l), &ml, &err), &err);
    CHECK(ml.complete);
    CHECK(ml.cost_default.c_sam == me.cost_default.c_sam);
    CHECK(ml.cost_pbrt.q == me.cost_pbrt.q);
    CHECK(memcmp(ml.leaf_hist, me.leaf_hist, sizeof me.leaf_hist) == 0);
    hs_kd_free(e);
    hs_kd_free(l);
    hs_hier_free(h);
    hs_free(tris);
}

/* Mean nodes and triangles per ray equal the counters; repeatable across
 * thread counts. */
static void ray_metrics(void) {
    uint32_t n = 3000;
    hs_tri *tris = rb_random_tris(n, 0.08f, 101);
    hs_hier *h = rb_hier(tris, n);
    hs_kd_tree *t = rb_build(h, 0);
    hs_view v = test_view();
    hs_ray_metrics a, b;
    hs_counters c;
    memset(&c, 0, sizeof c);
    hs_err err;
    CHECK_OK(hs_metrics_rays(TA(t), &v, 40, 30, 1, &a, &c, &err), &err);
    CHECK_OK(hs_metrics_rays(TA(t), &v, 40, 30, 2, &b, NULL, &err), &err);
    CHECK_EQ_U(a.rays, 1200);
    CHECK_EQ_U(a.hits, c.hits);
    CHECK(fabs(a.nodes_per_ray * 1200 - (double)c.nodes_visited) < 1e-6);
    CHECK(fabs(a.tris_per_ray * 1200 - (double)c.tris_tested) < 1e-6);
    CHECK(a.nodes_per_ray == b.nodes_per_ray && a.tris_per_ray == b.tris_per_ray);
    CHECK(a.cost_max == b.cost_max && a.hits == b.hits);
    CHECK(a.nodes_per_ray > 1 && a.tris_per_ray > 1 && a.cost_max >= a.cost_per_ray);
    CHECK(a.expansions == 0 && a.threads == 1 && b.threads == 2);
    hs_view bad = v;
    bad.fov_y = 200;
    CHECK(hs_metrics_rays(TA(t), &bad, 40, 30, 1, &a, NULL, &err) == HS_ERR_INPUT);
    hs_kd_free(t);
    hs_hier_free(h);
    hs_free(tris);
}

/* ==== JSON ============================================================ */

static char *json_of(const hs_kd_metrics *m, const hs_ray_metrics *r) {
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    hs_kd_metrics_json(m, r, f);
    fclose(f);
    return buf;
}

static void json_output(void) {
    /* The validator itself rejects what it must. */
    CHECK(json_valid("{\"a\":[1,2.5e-3,null,true],\"b\":{\"c\":\"x\\\"y\"}}"));
    CHECK(!json_valid("{\"a\":nan}") && !json_valid("{\"a\":1,}") && !json_valid("{\"a\" 1}"));
    uint32_t n = 2000;
    hs_tri *tris = rb_random_tris(n, 0.08f, 111);
    hs_hier *h = rb_hier(tris, n);
    hs_kd_tree *t = rb_build(h, 1);
    hs_kd_metrics km;
    hs_ray_metrics rm;
    hs_err err;
    hs_view v = test_view();
    CHECK_OK(hs_metrics_rays(TA(t), &v, 20, 20, 1, &rm, NULL, &err), &err);
    CHECK_OK(hs_metrics_get(TA(t), &km, &err), &err);
    /* Incomplete lazy tree: q is NaN and must come out as null. */
    char *s = json_of(&km, &rm);
    CHECK_MSG(json_valid(s), "%s", s);
    CHECK(strstr(s, "\"q\":null") && strstr(s, "\"complete\":false"));
    CHECK(strstr(s, "\"view\":\"metrics \\\"view\\\"\""));
    CHECK(strstr(s, "\"rays\":{") && strstr(s, "\"nodes_per_ray\":"));
    CHECK(!strstr(s, "nan") && !strstr(s, "inf"));
    free(s);
    CHECK_OK(hs_kd_expand_all(t, NULL, &err), &err);
    CHECK_OK(hs_metrics_get(TA(t), &km, &err), &err);
    s = json_of(&km, NULL);
    CHECK_MSG(json_valid(s), "%s", s);
    CHECK(!strstr(s, "\"q\":null") && strstr(s, "\"complete\":true"));
    CHECK(strstr(s, "\"rays\":null}"));
    CHECK(strstr(s, "\"sah\":{\"name\":\"pbrt\",\"c_i\":1,\"k_i\":80,\"empty_bonus\":0.5}"));
    CHECK(strstr(s, "\"sah\":{\"name\":\"default\""));
    CHECK(!strncmp(s, "{\"format\":\"hiersah-kdmetrics\",\"version\":1,", 40));
    char want[64];
    snprintf(want, sizeof want, "\"prims\":%u,", n);
    CHECK(strstr(s, want));
    free(s);
    /* The text summary names the figures. */
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    hs_kd_metrics_print(&km, &rm, f, 2);
    fclose(f);
    CHECK(strstr(buf, "C_SAM") && strstr(buf, "q ") && strstr(buf, "rays"));
    free(buf);
    hs_kd_free(t);
    hs_hier_free(h);
    hs_free(tris);
}

/* ==== images ========================================================== */

typedef struct png_data {
    uint32_t w, h;
    uint8_t *rgb;
} png_data;

static int png_load(const char *path, png_data *out) {
    png_image img;
    memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&img, path)) return 0;
    img.format = PNG_FORMAT_RGB;
    out->w = img.width;
    out->h = img.height;
    out->rgb = hs_xmalloc(PNG_IMAGE_SIZE(img));
    if (!png_image_finish_read(&img, NULL, out->rgb, 0, NULL)) {
        hs_free(out->rgb);
        return 0;
    }
    return 1;
}

static uint32_t distinct_colours(const png_data *p, uint32_t y0, uint32_t y1) {
    /* Up to 64 distinct colours is enough to tell "not constant". */
    uint32_t seen[64], ns = 0;
    for (uint32_t y = y0; y < y1; y++)
        for (uint32_t x = 0; x < p->w; x++) {
            const uint8_t *c = p->rgb + 3 * ((size_t)y * p->w + x);
            uint32_t v = (uint32_t)c[0] << 16 | (uint32_t)c[1] << 8 | c[2];
            uint32_t i = 0;
            while (i < ns && seen[i] != v) i++;
            if (i == ns && ns < 64) seen[ns++] = v;
        }
    return ns;
}

/* Files in dir other than '.' and '..'. */
static int dir_entries(const char *dir) {
    DIR *d = opendir(dir);
    int n = 0;
    for (struct dirent *e; d && (e = readdir(d));)
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) n++;
    if (d) closedir(d);
    return n;
}

static void png_images(void) {
    char dir[] = "/tmp/hs_metrics_XXXXXX";
    CHECK(mkdtemp(dir));
    char rpath[256], hpath[256];
    snprintf(rpath, sizeof rpath, "%s/render.png", dir);
    snprintf(hpath, sizeof hpath, "%s/heat.png", dir);
    uint32_t n = 3000;
    hs_tri *tris = rb_random_tris(n, 0.08f, 121);
    hs_hier *h = rb_hier(tris, n);
    hs_kd_tree *t = rb_build(h, 0);
    hs_view v = test_view();
    hs_err err;
    const uint32_t W = 160, H = 120;
    CHECK_OK(hs_render_png(TA(t), &v, W, H, rpath, &err), &err);
    CHECK_OK(hs_heatmap_png(TA(t), &v, W, H, hpath, &err), &err);
    CHECK_EQ_U(dir_entries(dir), 2); /* no temporary files left */
    png_data r, m;
    CHECK(png_load(rpath, &r));
    CHECK_EQ_U(r.w, W);
    CHECK_EQ_U(r.h, H);
    CHECK(distinct_colours(&r, 0, H) > 8);
    /* Corner pixel: the view misses the cube there (background). */
    CHECK(r.rgb[0] == 18 && r.rgb[1] == 20 && r.rgb[2] == 28);
    CHECK(png_load(hpath, &m));
    CHECK_EQ_U(m.w, W);
    CHECK_EQ_U(m.h, H + hs_heatmap_legend_height(W));
    CHECK(distinct_colours(&m, 0, H) > 8);
    /* The scale bar runs from viridis(0) to viridis(1). */
    uint8_t v0[3], v1[3];
    hs_viridis(0, v0);
    hs_viridis(1, v1);
    size_t bar = (size_t)(H + 4 + 5) * W;
    CHECK(memcmp(m.rgb + 3 * (bar + 4), v0, 3) == 0);
    CHECK(memcmp(m.rgb + 3 * (bar + W - 5), v1, 3) == 0);
    /* Labels: light text pixels under both ends of the bar. */
    int left = 0, right = 0;
    for (uint32_t y = H + 18; y < m.h; y++)
        for (uint32_t x = 0; x < W; x++) {
            const uint8_t *c = m.rgb + 3 * ((size_t)y * W + x);
            if (c[0] == 232 && c[1] == 232 && c[2] == 232) {
                if (x < W / 4) left++;
                if (x > 3 * W / 4) right++;
            }
        }
    CHECK(left > 5 && right > 5);
    hs_free(r.rgb);
    hs_free(m.rgb);
    /* Errors leave nothing behind. */
    char bad[300];
    snprintf(bad, sizeof bad, "%s/no/such/dir/x.png", dir);
    CHECK(hs_render_png(TA(t), &v, W, H, bad, &err) == HS_ERR_IO);
    CHECK(hs_heatmap_png(TA(t), &v, W, H, bad, &err) == HS_ERR_IO);
    hs_view bv = v;
    bv.fov_y = 0;
    char p3[256];
    snprintf(p3, sizeof p3, "%s/bad.png", dir);
    CHECK(hs_render_png(TA(t), &bv, W, H, p3, &err) == HS_ERR_INPUT);
    CHECK(hs_heatmap_png(TA(t), &bv, W, H, p3, &err) == HS_ERR_INPUT);
    CHECK(hs_heatmap_png(TA(t), &v, 0, H, p3, &err) == HS_ERR_INPUT);
    CHECK_EQ_U(dir_entries(dir), 2);
    /* A larger image switches the legend to scale 2. */
    CHECK(hs_heatmap_legend_height(640) == 2 * hs_heatmap_legend_height(W));
    remove(rpath);
    remove(hpath);
    rmdir(dir);
    hs_kd_free(t);
    hs_hier_free(h);
    hs_free(tris);
}

/* viridis: matplotlib's end points and a monotone lightness. */
static void colormap(void) {
    uint8_t c[3];
    hs_viridis(0.0, c);
    CHECK(abs(c[0] - 68) <= 4 && abs(c[1] - 1) <= 4 && abs(c[2] - 84) <= 4);
    hs_viridis(1.0, c);
    CHECK(abs(c[0] - 253) <= 4 && abs(c[1] - 231) <= 4 && abs(c[2] - 37) <= 4);
    hs_viridis(0.5, c); /* matplotlib: (33, 145, 140) */
    CHECK(abs(c[0] - 33) <= 4 && abs(c[1] - 145) <= 4 && abs(c[2] - 140) <= 4);
    double prev = -1;
    for (int i = 0; i <= 64; i++) {
        hs_viridis(i / 64.0, c);
        double luma = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
        CHECK_MSG(luma > prev, "step %d", i);
        prev = luma;
    }
    uint8_t lo[3], nanc[3];
    hs_viridis(-5, lo);
    hs_viridis(NAN, nanc);
    hs_viridis(0, c);
    CHECK(!memcmp(lo, c, 3) && !memcmp(nanc, c, 3));
}

/* A constant cost image still gets a valid heatmap. */
static void heatmap_constant(void) {
    char dir[] = "/tmp/hs_heat_XXXXXX";
    CHECK(mkdtemp(dir));
    char path[256];
    snprintf(path, sizeof path, "%s/c.png", dir);
    uint32_t cost[12 * 7];
    for (int i = 0; i < 12 * 7; i++) cost[i] = 17;
    hs_err err;
    CHECK_OK(hs_heatmap_write(path, cost, 12, 7, NULL, &err), &err);
    png_data p;
    CHECK(png_load(path, &p));
    CHECK_EQ_U(p.w, 12);
    CHECK_EQ_U(p.h, 7 + hs_heatmap_legend_height(12));
    CHECK_EQ_U(distinct_colours(&p, 0, 7), 1);
    hs_free(p.rgb);
    remove(path);
    rmdir(dir);
}

HS_TEST_MAIN(HS_CASE(csam_one_split), HS_CASE(q_leaf_only), HS_CASE(csam_recursive),
             HS_CASE(q_order_families), HS_CASE(hier_q_balanced_random), HS_CASE(lazy_partial),
             HS_CASE(ray_metrics), HS_CASE(json_output), HS_CASE(png_images), HS_CASE(colormap),
             HS_CASE(heatmap_constant))
