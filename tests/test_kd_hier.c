/* tests/test_kd_hier.c: the from-hierarchy k-d methods `hier` and
 * `hier-scan` (builders/kd_hier.c) on hand-made scenes: validity, the cut
 * bound x < a + F_I, lazy == eager, locality (never below the cut), the
 * sorted-order lever, and quality against a soup build. */
#include "check.h"
#include "kd_testlib.h"
#include "builders/kd_hier.h"
#include "builders/kd_trace.h"
#include "builders/sah_eval.h"
#include "scenes/gen.h"
#include "builders/kd_build.h"

#include "kd_opts.h"

static hs_kd_tree *build_p(const hs_hier *h, const hs_kd_params *p, hs_counters *c) {
    hs_kd_tree *t = NULL;
    hs_err err;
    if (c) memset(c, 0, sizeof *c);
    if (tbuild(h, p, c, &t, &err) != HS_OK) {
        fprintf(stderr, "build: %s\n", err.msg);
        return NULL;
    }
    return t;
}

static hs_kd_tree *build(const hs_hier *h, hs_kd_method m, hs_refine_order o, unsigned dig,
                         int lazy, hs_counters *c) {
    hs_kd_params p;
    hs_kd_params_default(&p, m);
    p.order = o;
    p.dig = dig;
    p.lazy = lazy;
    return build_p(h, &p, c);
}

static hs_hier *scene_hier(hs_scene *s, uint32_t group) {
    hs_hier *h = tl_hier(s, group);
    hs_scene_free(s);
    return h;
}

/* Valid tree, repeatable counters, the cut bound x < a + F_I at every node
 * of the paper's algorithm (dig = 0, safety net off); with the net on
 * (dig = 0), valid and no node over the bound outside the net's subtrees
 * (it takes the allowance's place there); with the default allowance and
 * the net, valid, no node over the bound outside both. *net: that last
 * build's fallbacks (safety-net uses). */
static void check_method_n(hs_hier *h, hs_kd_method m, hs_refine_order o, uint64_t *net) {
    *net = 0;
    CHECK(h);
    hs_counters c1, c2;
    int was = set_opt(&t_opts.net, 0);
    hs_kd_tree *t = build(h, m, o, 0, 0, &c1), *t2 = build(h, m, o, 0, 0, &c2);
    set_opt(&t_opts.net, was);
    CHECK(t && t2);
    char msg[512];
    CHECK_MSG(tl_validate(t, msg), "%s", msg);
    CHECK(memcmp(&c1, &c2, sizeof c1) == 0);
    CHECK(tl_same_node(t->root, t2->root, msg));
    uint64_t bound = t->params.a + h->fanout_max;
    CHECK_EQ_U(c1.cut_over, 0);
    CHECK_MSG(c1.cut_max < bound, "cut_max %llu, a + F_I = %llu", (unsigned long long)c1.cut_max,
              (unsigned long long)bound);
    CHECK_EQ_U(c1.cut_nodes, t->nodes);
    CHECK_EQ_U(c1.allowance, 0);
    CHECK_EQ_U(c1.fallbacks, 0);
    CHECK(c1.refinements > 0);
    hs_kd_free(t);
    hs_kd_free(t2);
    /* The safety net alone. */
    t = build(h, m, o, 0, 0, &c1);
    CHECK(t);
    CHECK_MSG(tl_validate(t, msg), "dig 0 + net: %s", msg);
    CHECK_EQ_U(c1.cut_over, 0);
    CHECK_EQ_U(c1.allowance, 0);
    printf("%s %s dig 0: %llu fallbacks\n", hs_kd_method_name(m),
           o == HS_REFINE_AREA ? "area" : "fifo", (unsigned long long)c1.fallbacks);
    hs_kd_free(t);
    /* Default allowance. */
    t = build(h, m, o, 4, 0, &c1);
    CHECK(t);
    CHECK_MSG(tl_validate(t, msg), "dig 4: %s", msg);
    CHECK_EQ_U(c1.cut_over, 0);
    *net = c1.fallbacks;
    hs_kd_free(t);
}
/* The same on a well-structured scene: the safety net stays unused. */
static void check_method(hs_hier *h, hs_kd_method m, hs_refine_order o) {
    uint64_t net;
    check_method_n(h, m, o, &net);
    CHECK_EQ_U(net, 0);
}
/* The same on a bad hierarchy: the safety net fires. */
static void check_method_net(hs_hier *h, hs_kd_method m, hs_refine_order o) {
    uint64_t net;
    check_method_n(h, m, o, &net);
    CHECK(net > 0);
}

static void valid_fifo(void) {
    hs_hier *h = scene_hier(tl_courtyard(4, 4, 8, 1), 0);
    check_method(h, HS_KD_HIER, HS_REFINE_FIFO);
    hs_hier_free(h);
}
static void valid_area(void) {
    hs_hier *h = scene_hier(tl_courtyard(4, 4, 8, 1), 0);
    check_method(h, HS_KD_HIER, HS_REFINE_AREA);
    hs_hier_free(h);
}
static void valid_scan_fifo(void) {
    hs_hier *h = scene_hier(tl_courtyard(4, 4, 8, 1), 0);
    check_method(h, HS_KD_HIER_SCAN, HS_REFINE_FIFO);
    hs_hier_free(h);
}
static void valid_scan_area(void) {
    hs_hier *h = scene_hier(tl_conference(9, 6, 6, 2), 0);
    check_method(h, HS_KD_HIER_SCAN, HS_REFINE_AREA);
    hs_hier_free(h);
}
static void valid_conference(void) {
    hs_hier *h = scene_hier(tl_conference(9, 6, 6, 2), 0);
    check_method(h, HS_KD_HIER, HS_REFINE_FIFO);
    hs_hier_free(h);
}
/* Mesh grouping (--mesh-group 16): deep binary-ish hierarchy in meshes. */
static void valid_grouped(void) {
    hs_hier *h = scene_hier(tl_courtyard(4, 4, 8, 5), 16);
    CHECK(h && h->fanout_max <= 16);
    check_method(h, HS_KD_HIER, HS_REFINE_FIFO);
    check_method(h, HS_KD_HIER_SCAN, HS_REFINE_FIFO);
    hs_hier_free(h);
}
static void valid_hard(void) {
    hs_hier *h = scene_hier(tl_hard(3), 0);
    check_method(h, HS_KD_HIER, HS_REFINE_FIFO);
    check_method(h, HS_KD_HIER_SCAN, HS_REFINE_AREA);
    hs_hier_free(h);
}

/* A random (bad) hierarchy: every group spans the whole scene. The tree
 * must still be valid; the safety net fires (quality: safety_net_*). */
static void random_hierarchy(void) {
    hs_hier *h = scene_hier(tl_soup(6000, 40, 1, 1.0, 7), 0);
    check_method_net(h, HS_KD_HIER, HS_REFINE_FIFO);
    check_method_net(h, HS_KD_HIER_SCAN, HS_REFINE_AREA);
    hs_hier_free(h);
}

/* The section-9 allowance: 12 groups of ~250 triangles, each spanning the
 * whole scene, a = 4. No plane beats the leaf over the regular cut (the
 * groups straddle every plane); digging on 16 (a + F_I) elements refines
 * them all and the build goes on below, inheriting the deep cut. With the
 * safety net off and dig = 0 the tree is one leaf; with the net on and
 * dig = 0 the net does what the allowance did (one use, at the root). */
static void allowance(void) {
    hs_hier *h = scene_hier(tl_soup(3000, 12, 1, 1.0, 8), 0);
    CHECK(h);
    hs_kd_params p;
    hs_kd_params_default(&p, HS_KD_HIER);
    p.a = 4;
    p.dig = 0;
    hs_counters c0, c4, cn;
    int was = set_opt(&t_opts.net, 0);
    hs_kd_tree *t0 = build_p(h, &p, &c0);
    set_opt(&t_opts.net, was);
    hs_kd_tree *tn = build_p(h, &p, &cn);
    p.dig = 16;
    hs_kd_tree *t4 = build_p(h, &p, &c4);
    CHECK(t0 && t4 && tn);
    char msg[512];
    CHECK_MSG(tl_validate(t0, msg), "%s", msg);
    CHECK_MSG(tl_validate(t4, msg), "%s", msg);
    CHECK_MSG(tl_validate(tn, msg), "%s", msg);
    CHECK_EQ_U(c0.allowance, 0);
    CHECK_EQ_U(c0.cut_over, 0);
    CHECK_EQ_U(c0.fallbacks, 0);
    CHECK(c4.allowance > 0);
    CHECK_EQ_U(c4.fallbacks, 0); /* the allowance found splits first */
    CHECK_EQ_U(c4.cut_over, 0);  /* big cuts only below an allowance */
    CHECK_EQ_U(cn.allowance, 0);
    CHECK_EQ_U(cn.fallbacks, 1);
    CHECK_EQ_U(cn.cut_over, 0); /* big cuts only below the net */
    double kn = tl_csam(tn);
    CHECK(kn < tl_csam(t0) / 10);
    hs_kd_free(tn);
    double k0 = tl_csam(t0), k4 = tl_csam(t4);
    printf("C_SAM dig 0: %.2f (%llu nodes), dig 16: %.2f (%llu nodes, %llu allowances)\n", k0,
           (unsigned long long)t0->nodes, k4, (unsigned long long)t4->nodes,
           (unsigned long long)c4.allowance);
    CHECK_EQ_U(t0->nodes, 1); /* one leaf of everything */
    CHECK(k4 < k0 / 10);      /* digging beats the big leaf */
    hs_kd_free(t0);
    hs_kd_free(t4);
    hs_hier_free(h);
}

/* Lazy + expand_all is the eager tree node for node, with the same work. */
static void lazy_case(hs_hier *h, hs_kd_method m, hs_refine_order o) {
    hs_counters ce, cl, cx;
    hs_kd_tree *e = build(h, m, o, 4, 0, &ce), *l = build(h, m, o, 4, 1, &cl);
    CHECK(e && l);
    memset(&cx, 0, sizeof cx);
    hs_err err;
    CHECK_OK(hs_kd_expand_all(l, &cx, &err), &err);
    char msg[512];
    CHECK_MSG(tl_same_node(e->root, l->root, msg), "%s %s: %s", hs_kd_method_name(m),
              o == HS_REFINE_AREA ? "area" : "fifo", msg);
    CHECK_EQ_U(e->nodes, l->nodes);
    CHECK_EQ_U(e->refs, l->refs);
    hs_counters_add(&cl, &cx);
    CHECK_EQ_U(cl.candidates, ce.candidates);
    CHECK_EQ_U(cl.refinements, ce.refinements);
    CHECK_EQ_U(cl.prims_touched, ce.prims_touched);
    CHECK_EQ_U(cl.cut_sum, ce.cut_sum);
    CHECK_EQ_U(cx.expansions, e->nodes);
    hs_kd_free(e);
    hs_kd_free(l);
}

static void lazy_equals_eager(void) {
    hs_hier *h = scene_hier(tl_courtyard(4, 4, 8, 9), 0);
    CHECK(h);
    lazy_case(h, HS_KD_HIER, HS_REFINE_FIFO);
    lazy_case(h, HS_KD_HIER, HS_REFINE_AREA);
    lazy_case(h, HS_KD_HIER_SCAN, HS_REFINE_FIFO);
    lazy_case(h, HS_KD_HIER_SCAN, HS_REFINE_AREA);
    hs_hier_free(h);
    h = scene_hier(tl_soup(4000, 12, 1, 1.0, 8), 0); /* with allowances */
    CHECK(h);
    lazy_case(h, HS_KD_HIER, HS_REFINE_FIFO);
    lazy_case(h, HS_KD_HIER_SCAN, HS_REFINE_FIFO);
    hs_hier_free(h);
}

/* Audit: every node record read is the root or a child of a refined node,
 * every triangle read is a direct primitive of a refined node. */
static int audit_ok(const hs_hier *h, const hs_kd_hier_audit *a, char *msg) {
    for (uint32_t i = 1; i < h->nnodes; i++)
        if (a->node_read[i] && !a->node_refined[h->nodes[i].parent]) {
            sprintf(msg, "node %u read but its parent %u was never refined", i, h->nodes[i].parent);
            return 0;
        }
    for (uint32_t i = 0; i < h->nnodes; i++) {
        const hs_hnode *n = &h->nodes[i];
        for (uint32_t k = 0; k < n->ndirect; k++)
            if (a->prim_read[n->prim_first + k] && !a->node_refined[i]) {
                sprintf(msg, "primitive %u read but its node %u was never refined",
                        n->prim_first + k, i);
                return 0;
            }
        if (a->node_refined[i] && !a->node_read[i]) {
            sprintf(msg, "node %u refined without being read", i);
            return 0;
        }
    }
    return 1;
}

static void audit_new(hs_kd_hier_audit *a, const hs_hier *h) {
    memset(a, 0, sizeof *a);
    a->node_read = hs_xcalloc(h->nnodes, 1);
    a->node_refined = hs_xcalloc(h->nnodes, 1);
    a->prim_read = hs_xcalloc(h->ntris ? h->ntris : 1, 1);
}
static void audit_free(hs_kd_hier_audit *a) {
    hs_free(a->node_read);
    hs_free(a->node_refined);
    hs_free(a->prim_read);
}
static uint64_t count_set(const uint8_t *v, uint32_t n) {
    uint64_t k = 0;
    for (uint32_t i = 0; i < n; i++) k += v[i];
    return k;
}

/* The lazy hier build's first split reads a handful of nodes and far fewer
 * than n triangles (here none: the cut stops at the buildings), and
 * everything it reads is justified by a refinement; the eager build's reads
 * are too, and prims_touched counts exactly the triangle reads. */
static void locality(void) {
    hs_hier *h = scene_hier(tl_courtyard(8, 8, 8, 10), 0);
    CHECK(h);
    char msg[512];
    for (int m = 0; m < 2; m++) {
        hs_kd_method meth = m ? HS_KD_HIER_SCAN : HS_KD_HIER;
        hs_kd_hier_audit a;
        audit_new(&a, h);
        t_opts.audit = &a;
        hs_counters c;
        hs_kd_tree *l = build(h, meth, HS_REFINE_FIFO, 4, 1, &c);
        CHECK(l);
        CHECK(hs_kd_expand(l, l->root, &c) < 3);
        uint64_t nodes_read = count_set(a.node_read, h->nnodes);
        printf("%s lazy root: %llu of %u primitives touched, %llu of %u nodes read, "
               "%llu refinements\n",
               hs_kd_method_name(meth), (unsigned long long)c.prims_touched, h->ntris,
               (unsigned long long)nodes_read, h->nnodes, (unsigned long long)c.refinements);
        CHECK(c.prims_touched * 20 < h->ntris);
        CHECK_EQ_U(c.prims_touched, a.prims_read);
        CHECK(nodes_read < h->nnodes);
        CHECK_MSG(audit_ok(h, &a, msg), "lazy root: %s", msg);
        /* Expanding one path to a leaf keeps reads justified. */
        hs_kd_node *n = l->root;
        while (hs_kd_expand(l, n, &c) < 3) n = &n->p.child[0];
        CHECK_MSG(audit_ok(h, &a, msg), "lazy path: %s", msg);
        CHECK(count_set(a.prim_read, h->ntris) < h->ntris / 4);
        hs_kd_free(l);
        audit_free(&a);

        audit_new(&a, h);
        t_opts.audit = &a;
        hs_kd_tree *e = build(h, meth, HS_REFINE_AREA, 4, 0, &c);
        t_opts.audit = NULL;
        CHECK(e);
        CHECK_EQ_U(c.prims_touched, a.prims_read);
        CHECK_MSG(audit_ok(h, &a, msg), "eager: %s", msg);
        /* Every primitive is read at least once by a full build. */
        CHECK_EQ_U(count_set(a.prim_read, h->ntris), h->ntris);
        hs_kd_free(e);
        audit_free(&a);
    }
    hs_hier_free(h);
}

/* The sorted-order lever: inherited events equal a fresh sort at every node,
 * re-sorting every node gives the identical tree, and it costs more sort
 * work. */
static void sorted_order(void) {
    hs_hier *h = scene_hier(tl_courtyard(4, 4, 8, 11), 0);
    CHECK(h);
    for (int m = 0; m < 2; m++) {
        hs_kd_method meth = m ? HS_KD_HIER_SCAN : HS_KD_HIER;
        hs_kd_hier_audit a;
        memset(&a, 0, sizeof a);
        a.verify = 1;
        t_opts.audit = &a;
        hs_counters ci, cr;
        hs_kd_tree *ti = build(h, meth, HS_REFINE_FIFO, 4, 0, &ci);
        CHECK(ti);
        CHECK(a.events_verified > ti->nodes / 2);
        CHECK_EQ_U(a.event_mismatch, 0);
        a.verify = 0;
        a.resort = 1;
        hs_kd_tree *tr = build(h, meth, HS_REFINE_FIFO, 4, 0, &cr);
        t_opts.audit = NULL;
        CHECK(tr);
        char msg[512];
        CHECK_MSG(tl_same_node(ti->root, tr->root, msg), "%s", msg);
        CHECK_EQ_U(ci.candidates, cr.candidates);
        printf("%s sort_work: inherited %llu, re-sorted %llu\n", hs_kd_method_name(meth),
               (unsigned long long)ci.sort_work, (unsigned long long)cr.sort_work);
        CHECK(ci.sort_work * 2 < cr.sort_work);
        hs_kd_free(ti);
        hs_kd_free(tr);
    }
    hs_hier_free(h);
}

/* On well-structured scenes the hierarchy trees cost about what a soup
 * build over all primitives with the same evaluator costs (the paper:
 * "virtually indistinguishable"): hier against the exact soup sweep (hier
 * with a = 2^30: one cut of every primitive from the root on), hier-scan
 * against scan; and the two evaluators against each other. (Greedy SAH
 * trees move by a few percent with small changes of the candidates, in
 * both directions.) */
static void quality_case(hs_hier *h, const char *name, double tol) {
    hs_counters c;
    hs_kd_params p;
    hs_kd_params_default(&p, HS_KD_HIER);
    p.a = 1u << 30;
    hs_kd_tree *ex = build_p(h, &p, &c);
    hs_kd_tree *s = build(h, HS_KD_SCAN, HS_REFINE_FIFO, 4, 0, &c);
    hs_kd_tree *a = build(h, HS_KD_HIER, HS_REFINE_FIFO, 4, 0, &c);
    hs_kd_tree *b = build(h, HS_KD_HIER_SCAN, HS_REFINE_FIFO, 4, 0, &c);
    hs_kd_tree *d = build(h, HS_KD_HIER, HS_REFINE_AREA, 4, 0, &c);
    CHECK(ex && s && a && b && d);
    double cex = tl_csam(ex), cs = tl_csam(s), ca = tl_csam(a), cb = tl_csam(b), cd = tl_csam(d);
    printf("%s: C_SAM exact soup %.2f scan %.2f hier %.2f hier-scan %.2f hier/area %.2f\n", name,
           cex, cs, ca, cb, cd);
    CHECK_MSG(ca <= cex * tol, "hier %g vs exact soup %g", ca, cex);
    CHECK_MSG(cd <= cex * tol, "hier/area %g vs exact soup %g", cd, cex);
    CHECK_MSG(cb <= cs * tol, "hier-scan %g vs scan %g", cb, cs);
    CHECK_MSG(ca <= cs * tol, "hier %g vs scan %g", ca, cs);
    /* Across evaluators the greedy trees differ more (9% on the hand-made
     * conference room): a sanity bound only. */
    CHECK_MSG(cs <= cex * 1.15 && cex <= cs * 1.15, "scan %g vs exact %g", cs, cex);
    hs_kd_free(ex);
    hs_kd_free(s);
    hs_kd_free(a);
    hs_kd_free(b);
    hs_kd_free(d);
}

static void quality(void) {
    hs_hier *h = scene_hier(tl_courtyard(8, 8, 8, 12), 0);
    CHECK(h);
    quality_case(h, "courtyard", 1.05);
    hs_hier_free(h);
    h = scene_hier(tl_conference(16, 6, 6, 13), 0);
    CHECK(h);
    quality_case(h, "conference", 1.05);
    hs_hier_free(h);
}

/* The generated families (scenes/gen.h): valid trees from both orders and
 * both evaluators, lazy == eager, and costs close to the exact soup's
 * (measured at 40k triangles, seeds 1-5: courtyard 1-3% cheaper, conference
 * 3-6% dearer with a = 50, 1-2% with hier-scan; bound 10%). */
static void generated(void) {
    const char *fam[] = {"courtyard", "conference"};
    for (int f = 0; f < 2; f++) {
        hs_gen_params gp;
        memset(&gp, 0, sizeof gp);
        gp.family = fam[f];
        gp.n = 40000;
        gp.seed = 3;
        hs_scene *s = NULL;
        hs_err err;
        CHECK_OK(hs_gen(&gp, &s, &err), &err);
        hs_hier *h = scene_hier(s, 0);
        CHECK(h);
        check_method(h, HS_KD_HIER, HS_REFINE_FIFO);
        check_method(h, HS_KD_HIER_SCAN, HS_REFINE_AREA);
        lazy_case(h, HS_KD_HIER, HS_REFINE_AREA);
        quality_case(h, fam[f], 1.10);
        hs_hier_free(h);
    }
}

/* ==== safety net (kd_hier.c step 4) ==================================== */

static uint32_t max_leaf(const hs_kd_node *n) {
    uint32_t k = hs_kd_kind(n);
    if (k == HS_KD_LEAF) return n->u.count;
    if (k > 2) return 0;
    uint32_t a = max_leaf(&n->p.child[0]), b = max_leaf(&n->p.child[1]);
    return a > b ? a : b;
}

/* On a hierarchy whose nodes all span the scene, hier and hier-scan (FIFO
 * and AREA, default dig) come within 20% of the soup scan builder's C_SAM
 * with small leaves, using the net; without it, one leaf of everything. */
static void net_case(hs_hier *h, const char *name) {
    CHECK(h);
    if (!h) return;
    hs_counters cs;
    hs_kd_params p;
    hs_kd_params_default(&p, HS_KD_SCAN);
    hs_kd_tree *ref = build_p(h, &p, &cs);
    CHECK(ref);
    if (!ref) return;
    double kref = tl_csam(ref);
    uint32_t lref = max_leaf(ref->root);
    hs_kd_free(ref);
    hs_kd_method ms[2] = {HS_KD_HIER, HS_KD_HIER_SCAN};
    for (int mi = 0; mi < 2; mi++)
        for (int o = 0; o < 2; o++) {
            hs_counters c;
            hs_kd_tree *t = build(h, ms[mi], o ? HS_REFINE_AREA : HS_REFINE_FIFO, 4, 0, &c);
            CHECK(t);
            if (!t) continue;
            char msg[512];
            CHECK_MSG(tl_validate(t, msg), "%s", msg);
            double k = tl_csam(t);
            uint32_t l = max_leaf(t->root);
            printf("%s %s %s: C_SAM %.2f (scan %.2f), largest leaf %u (scan %u), "
                   "fallbacks %llu, cut_over %llu\n",
                   name, hs_kd_method_name(ms[mi]), o ? "area" : "fifo", k, kref, l, lref,
                   (unsigned long long)c.fallbacks, (unsigned long long)c.cut_over);
            CHECK(c.fallbacks > 0);
            CHECK_EQ_U(c.cut_over, 0);
            CHECK_MSG(k <= 1.2 * kref, "C_SAM %.2f vs scan %.2f", k, kref);
            CHECK_MSG(l <= 2 * lref + 8, "largest leaf %u vs scan %u", l, lref);
            hs_kd_free(t);
        }
    int was = set_opt(&t_opts.net, 0);
    hs_counters c;
    hs_kd_tree *t = build(h, HS_KD_HIER, HS_REFINE_FIFO, 4, 0, &c);
    set_opt(&t_opts.net, was);
    CHECK(t);
    if (t) {
        CHECK_EQ_U(c.fallbacks, 0);
        CHECK_EQ_U(t->nodes, 1); /* the failure the net exists for */
        hs_kd_free(t);
    }
}

/* The generated adversarial family `random` (scenes/gen.h). */
static void net_random_family(void) {
    hs_gen_params gp;
    memset(&gp, 0, sizeof gp);
    gp.family = "random";
    gp.n = 20000;
    gp.seed = 2;
    hs_scene *s = NULL;
    hs_err err;
    CHECK_OK(hs_gen(&gp, &s, &err), &err);
    hs_hier *h = scene_hier(s, 0);
    net_case(h, "random");
    hs_hier_free(h);
}

/* Hand-made: 40 meshes of random triangles (each spans the scene), split
 * further into index-order groups of 16 (mesh-group 16): every node at
 * every level spans the scene. */
static void net_spanning(void) {
    hs_hier *h = scene_hier(tl_soup(8000, 40, 1, 1.0, 11), 16);
    CHECK(h && h->nnodes > 400);
    net_case(h, "spanning");
    hs_hier_free(h);
}

/* Lazy + expand_all equals eager where the net fires. */
static void net_lazy_equals_eager(void) {
    hs_hier *h = scene_hier(tl_soup(5000, 30, 1, 1.0, 12), 16);
    CHECK(h);
    lazy_case(h, HS_KD_HIER, HS_REFINE_FIFO);
    lazy_case(h, HS_KD_HIER_SCAN, HS_REFINE_AREA);
    hs_counters c;
    hs_kd_tree *t = build(h, HS_KD_HIER, HS_REFINE_FIFO, 4, 1, &c);
    CHECK(t);
    hs_err err;
    CHECK_OK(hs_kd_expand_all(t, &c, &err), &err);
    CHECK(c.fallbacks > 0);
    hs_kd_free(t);
    hs_hier_free(h);
}

/* Well-structured scenes never need the net: generated courtyard and
 * conference (40k), both evaluators, both orders, default dig. */
static void net_unused_on_good_scenes(void) {
    const char *fam[] = {"courtyard", "conference"};
    for (int f = 0; f < 2; f++) {
        hs_gen_params gp;
        memset(&gp, 0, sizeof gp);
        gp.family = fam[f];
        gp.n = 40000;
        gp.seed = 1;
        hs_scene *s = NULL;
        hs_err err;
        CHECK_OK(hs_gen(&gp, &s, &err), &err);
        hs_hier *h = scene_hier(s, 0);
        CHECK(h);
        if (!h) continue;
        for (int m = 0; m < 2; m++)
            for (int o = 0; o < 2; o++) {
                hs_counters c;
                hs_kd_tree *t = build(h, m ? HS_KD_HIER_SCAN : HS_KD_HIER,
                                      o ? HS_REFINE_AREA : HS_REFINE_FIFO, 4, 0, &c);
                CHECK(t);
                CHECK_MSG(c.fallbacks == 0, "%s: %llu fallbacks", fam[f],
                          (unsigned long long)c.fallbacks);
                CHECK_EQ_U(c.cut_over, 0);
                hs_kd_free(t);
            }
        hs_hier_free(h);
    }
}

/* With a cut that holds everything from the root on (a = 2^30), hier is the
 * exact soup sweep: the very tree of the independent `sort` method (which
 * has no face candidates: they are turned off here). */
static void unbounded_cut_is_sort(void) {
    hs_hier *h = scene_hier(tl_conference(9, 6, 6, 13), 0);
    CHECK(h);
    set_opt(&t_opts.faces, 0);
    hs_kd_params p;
    hs_kd_params_default(&p, HS_KD_HIER);
    p.a = 1u << 30;
    hs_counters c;
    hs_kd_tree *a = build_p(h, &p, &c);
    hs_kd_params_default(&p, HS_KD_SORT);
    hs_kd_tree *b = build_p(h, &p, NULL);
    set_opt(&t_opts.faces, 1);
    CHECK(a && b);
    char msg[512];
    CHECK_EQ_U(c.cut_max, h->ntris);
    CHECK_EQ_U(a->nodes, b->nodes);
    CHECK_EQ_U(a->refs, b->refs);
    CHECK(tl_csam(a) == tl_csam(b));
    CHECK_MSG(tl_same_sets(a->root, b->root, msg), "%s", msg);
    hs_kd_free(a);
    hs_kd_free(b);
    hs_hier_free(h);
}

static void empty_scene(void) {
    hs_scene *s = hs_scene_new();
    hs_scene_add_root(s, hs_scene_add_node(s, "empty", NULL, HS_NONE));
    hs_hier *h = scene_hier(s, 0);
    CHECK(h);
    for (int m = 0; m < 2; m++) {
        hs_counters c;
        hs_kd_tree *t = build(h, m ? HS_KD_HIER_SCAN : HS_KD_HIER, HS_REFINE_FIFO, 4, 0, &c);
        CHECK(t);
        CHECK(hs_kd_kind(t->root) == HS_KD_LEAF && t->root->u.count == 0);
        CHECK_EQ_U(t->nodes, 1);
        hs_kd_free(t);
    }
    hs_hier_free(h);
}

/* One triangle, and one mesh of many identical triangles (nothing can
 * separate them: a leaf, not a dive to the depth cap). */
static void tiny_and_duplicates(void) {
    hs_scene *s = hs_scene_new();
    tl_mesh m = {0};
    for (int i = 0; i < 40; i++)
        tl_tri(&m, tl_vert(&m, 0, 0, 0), tl_vert(&m, 1, 0, 0), tl_vert(&m, 0, 1, 0.5));
    uint32_t me = tl_mesh_add(s, &m, "dups");
    tl_mesh one = {0};
    tl_tri(&one, tl_vert(&one, 5, 5, 5), tl_vert(&one, 6, 5, 5), tl_vert(&one, 5, 6, 5));
    uint32_t mo = tl_mesh_add(s, &one, "one");
    uint32_t r = hs_scene_add_node(s, NULL, NULL, me);
    hs_scene_add_child(s, r, hs_scene_add_node(s, NULL, NULL, mo));
    hs_scene_add_root(s, r);
    hs_hier *h = scene_hier(s, 0);
    CHECK(h);
    for (int k = 0; k < 2; k++) {
        hs_counters c;
        hs_kd_tree *t = build(h, k ? HS_KD_HIER_SCAN : HS_KD_HIER, HS_REFINE_FIFO, 4, 0, &c);
        CHECK(t);
        char msg[512];
        CHECK_MSG(tl_validate(t, msg), "%s", msg);
        CHECK(t->depth_max < t->params.max_depth);
        hs_kd_free(t);
    }
    hs_hier_free(h);
}

static void bad_params(void) {
    hs_hier *h = scene_hier(tl_soup(100, 4, 0, 1.0, 1), 0);
    CHECK(h);
    hs_kd_params p;
    hs_kd_params_default(&p, HS_KD_HIER);
    p.a = 1;
    hs_kd_tree *t = NULL;
    hs_err err;
    CHECK(hs_kd_build(h, &p, NULL, &t, &err) == HS_ERR_INPUT && !t);
    hs_kd_params_default(&p, HS_KD_HIER_SCAN);
    p.scan_samples = 5000;
    CHECK(hs_kd_build(h, &p, NULL, &t, &err) == HS_ERR_INPUT && !t);
    hs_hier_free(h);
}

/* The first unbuilt node below n (depth first), or NULL. */
static hs_kd_node *first_unbuilt(hs_kd_node *n) {
    uint32_t k = hs_kd_kind(n);
    if (k == HS_KD_UNBUILT) return n;
    if (!hs_kd_is_inner(k)) return NULL;
    hs_kd_node *u = first_unbuilt(&n->p.child[0]);
    return u ? u : first_unbuilt(&n->p.child[1]);
}

/* A node that cannot be built stays unbuilt, for every method: with a
 * state budget (the method's pool refuses per-node states after the first
 * few, as out of memory would), a lazy tree expands until the budget is
 * spent; then expansion reports HS_ERR_NOMEM and leaves the node unbuilt
 * (asking again changes nothing), the tree stays valid, rays that reach it
 * fall back to brute force (HS_HIT_FALLBACK) with the eager tree's hits,
 * and nothing aborts. An eager build under the same budget returns
 * HS_ERR_NOMEM and no tree. */
static void expand_failure(void) {
    hs_hier *h = scene_hier(tl_courtyard(4, 4, 8, 11), 0);
    CHECK(h);
    char msg[512];
    for (int m = 0; m < HS_KD_NMETHODS; m++) {
        const char *name = hs_kd_method_name((hs_kd_method)m);
        hs_kd_params p;
        hs_kd_params_default(&p, (hs_kd_method)m);
        hs_kd_opts o;
        hs__kd_opts_default(&o);
        o.state_budget = 7; /* the root's state and three splits */
        hs_kd_tree *t = NULL, *ref = NULL, *e = NULL;
        hs_err err;
        CHECK_OK(hs_kd_build(h, &p, NULL, &ref, &err), &err);
        CHECK_MSG(hs__kd_build_opts(h, &p, &o, NULL, NULL, &e, &err) == HS_ERR_NOMEM && !e,
                  "%s: eager build under the budget", name);
        p.lazy = 1;
        CHECK_OK(hs__kd_build_opts(h, &p, &o, NULL, NULL, &t, &err), &err);
        hs_status st = hs_kd_expand_all(t, NULL, &err);
        CHECK_MSG(st == HS_ERR_NOMEM, "%s: expand_all gave status %d", name, (int)st);
        printf("  %s: %llu nodes built, %llu unbuilt: %s\n", name, (unsigned long long)t->nodes,
               (unsigned long long)t->unbuilt, err.msg);
        CHECK(t->unbuilt > 0 && t->nodes >= 3);
        hs_kd_node *u = first_unbuilt(t->root);
        CHECK(u);
        uint32_t k = 0;
        CHECK(hs_kd_expand_node(t, u, NULL, &k, &err) == HS_ERR_NOMEM && k == HS_KD_UNBUILT);
        CHECK(hs_kd_expand(t, u, NULL) == HS_KD_UNBUILT && hs_kd_kind(u) == HS_KD_UNBUILT);
        CHECK_MSG(tl_validate(t, msg), "%s: %s", name, msg);
        /* Rays from around the scene towards points inside it. */
        hs_rng r;
        hs_rng_seed(&r, 5 + (uint64_t)m);
        hs_aabb b = h->bounds;
        hs_vec3 c = {(b.lo.x + b.hi.x) / 2, (b.lo.y + b.hi.y) / 2, (b.lo.z + b.hi.z) / 2};
        float rad = (b.hi.x - b.lo.x) + (b.hi.y - b.lo.y) + (b.hi.z - b.lo.z);
        unsigned fallbacks = 0, hits = 0;
        for (int i = 0; i < 400; i++) {
            hs_vec3 q = {(float)hs_rng_range(&r, b.lo.x, b.hi.x),
                         (float)hs_rng_range(&r, b.lo.y, b.hi.y),
                         (float)hs_rng_range(&r, b.lo.z, b.hi.z)};
            double th = hs_rng_range(&r, 0, 6.283185307179586), z = hs_rng_range(&r, -1, 1);
            double rr = sqrt(1 - z * z);
            hs_vec3 org = {c.x + rad * (float)(rr * cos(th)), c.y + rad * (float)z,
                           c.z + rad * (float)(rr * sin(th))};
            hs_ray ray = {org, {q.x - org.x, q.y - org.y, q.z - org.z}, 0.0f, INFINITY};
            hs_hit a, want;
            int ha = hs_kd_intersect(t, &ray, &a, NULL),
                hw = hs_kd_intersect(ref, &ray, &want, NULL);
            CHECK_MSG(ha == hw && (!ha || a.t == want.t), "%s ray %d: hit %d t %g, eager %d t %g",
                      name, i, ha, (double)a.t, hw, (double)want.t);
            fallbacks += (a.flags & HS_HIT_FALLBACK) != 0;
            hits += (unsigned)ha;
        }
        printf("  %s: %u of 400 rays fell back, %u hits\n", name, fallbacks, hits);
        CHECK(fallbacks > 0 && hits > 0);
        hs_kd_free(t);
        hs_kd_free(ref);
    }
    hs_hier_free(h);
}

HS_TEST_MAIN(HS_CASE(valid_fifo), HS_CASE(valid_area), HS_CASE(valid_scan_fifo),
             HS_CASE(valid_scan_area), HS_CASE(valid_conference), HS_CASE(valid_grouped),
             HS_CASE(valid_hard), HS_CASE(random_hierarchy), HS_CASE(allowance),
             HS_CASE(lazy_equals_eager), HS_CASE(locality), HS_CASE(sorted_order), HS_CASE(quality),
             HS_CASE(generated), HS_CASE(unbounded_cut_is_sort), HS_CASE(empty_scene),
             HS_CASE(tiny_and_duplicates), HS_CASE(bad_params), HS_CASE(net_random_family),
             HS_CASE(net_spanning), HS_CASE(net_lazy_equals_eager),
             HS_CASE(net_unused_on_good_scenes), HS_CASE(expand_failure))
