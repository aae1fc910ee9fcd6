/* tests/test_bvh.c: the BVH builders (builders/bvh.h: bvh-sweep,
 * bvh-binned, bvh-hier) through hs_accel: every builder over every
 * generated family, eager and (where the builder has it) lazy, validates;
 * first hits and any hits equal brute force on view rays, random segments,
 * axis-parallel rays and rays with -0.0 direction components; expand-all
 * equals eager node for node; C_SAM of bvh-binned and bvh-hier is within
 * a few percent of bvh-sweep; counters are deterministic; a corrupted box
 * or a lost primitive makes validation fail; the hier builder's cut
 * figures are filled and bounded. */
#include <math.h>
#include <string.h>

#include "analysis/metrics.h"
#include "builders/accel.h"
#include "builders/bvh.h"
#include "check.h"
#include "proofs_check/claim_fit.h"
#include "scenes/gen.h"
#include "scenes/views.h"

typedef struct scene_fx {
    hs_scene *s;
    hs_hier *h;
} scene_fx;

static int fx_make(scene_fx *f, const char *family, uint64_t n, hs_err *err) {
    memset(f, 0, sizeof *f);
    hs_gen_params gp = {family, n, 1, 0, 0};
    if (hs_gen(&gp, &f->s, err) != HS_OK) return 0;
    return hs_hier_from_scene(f->s, NULL, &f->h, err) == HS_OK;
}

static void fx_free(scene_fx *f) {
    hs_hier_free(f->h);
    hs_scene_free(f->s);
}

static const char *const bvh_names[] = {"bvh-sweep", "bvh-binned", "bvh-hier"};

/* ==== rays ============================================================== */

/* 1 if the structure's closest and any hit agree with brute force. */
static int ray_ok(hs_accel *a, const hs_hier *h, const hs_ray *r, hs_counters *c, unsigned *hits,
                  int verbose) {
    hs_hit ha, hb;
    int ka = hs_accel_intersect(a, r, &ha, c), kb = hs_brute_intersect(h, r, &hb);
    int ko = hs_accel_occluded(a, r, c);
    *hits += (unsigned)kb;
    int ok = ka == kb && ha.prim == hb.prim && (!kb || ha.t == hb.t) && ko == kb;
    if (!ok && verbose)
        fprintf(stderr,
                "  ray o (%a %a %a) d (%a %a %a) [%g %g]: %s %d prim %u t %.9g, brute %d prim %u "
                "t %.9g, occluded %d\n",
                r->org.x, r->org.y, r->org.z, r->dir.x, r->dir.y, r->dir.z, r->tmin, r->tmax,
                hs_accel_name(a), ka, ha.prim, ha.t, kb, hb.prim, hb.t, ko);
    return ok;
}

/* View rays (near, far), random segments between triangle points,
 * axis-parallel rays through vertices and face centres (both directions,
 * +0 and -0 in the other components), and rays with one -0 component.
 * Returns the rays that disagree. */
static unsigned rays_vs_brute(hs_accel *a, const hs_hier *h, hs_counters *c, unsigned *hits) {
    unsigned bad = 0;
    *hits = 0;
    for (int far = 0; far < 2; far++) {
        hs_view v;
        hs_camera cam;
        hs_err err;
        if (!hs_view_from_bounds(h->bounds, far, &v) ||
            hs_camera_init(&cam, &v, 20, 15, &err) != HS_OK)
            return 1000;
        for (uint32_t y = 0; y < 15; y++)
            for (uint32_t x = 0; x < 20; x++) {
                hs_ray r = hs_camera_ray(&cam, x, y);
                bad += !ray_ok(a, h, &r, c, hits, bad < 3);
            }
    }
    hs_rng rng;
    hs_rng_seed(&rng, 7);
    for (int i = 0; i < 150; i++) {
        const hs_tri *t0 = &h->tris[hs_rng_below(&rng, h->ntris)];
        const hs_tri *t1 = &h->tris[hs_rng_below(&rng, h->ntris)];
        hs_ray r;
        r.org = t0->v[0];
        r.dir = (hs_vec3){t1->v[1].x - r.org.x, t1->v[1].y - r.org.y, t1->v[1].z - r.org.z};
        r.tmin = 1e-3f;
        r.tmax = 2.0f;
        bad += !ray_ok(a, h, &r, c, hits, bad < 3);
    }
    /* Axis-parallel rays from outside the bounds towards a vertex or a
     * triangle's centre: they run along flat boxes and split planes. */
    hs_aabb B = h->bounds;
    float span = (float)(fmax(fmax(B.hi.x - B.lo.x, B.hi.y - B.lo.y), B.hi.z - B.lo.z) + 1.0);
    for (int i = 0; i < 120; i++) {
        const hs_tri *t = &h->tris[hs_rng_below(&rng, h->ntris)];
        hs_vec3 p = t->v[i % 3];
        if (i % 2)
            p = (hs_vec3){(t->v[0].x + t->v[1].x + t->v[2].x) / 3.0f,
                          (t->v[0].y + t->v[1].y + t->v[2].y) / 3.0f,
                          (t->v[0].z + t->v[1].z + t->v[2].z) / 3.0f};
        int axis = i % 3, sgn = (i / 3) % 2 ? -1 : 1;
        float zero = (i / 6) % 2 ? -0.0f : 0.0f;
        float d[3] = {zero, zero, zero}, o[3] = {p.x, p.y, p.z};
        d[axis] = (float)sgn;
        o[axis] -= (float)sgn * span;
        hs_ray r = {{o[0], o[1], o[2]}, {d[0], d[1], d[2]}, 0.0f, 4.0f * span};
        bad += !ray_ok(a, h, &r, c, hits, bad < 3);
    }
    /* Oblique rays with one -0 component. */
    for (int i = 0; i < 60; i++) {
        const hs_tri *t = &h->tris[hs_rng_below(&rng, h->ntris)];
        float d[3] = {(float)hs_rng_range(&rng, -1, 1), (float)hs_rng_range(&rng, -1, 1),
                      (float)hs_rng_range(&rng, -1, 1)};
        d[i % 3] = -0.0f;
        float o[3] = {t->v[0].x - d[0] * span, t->v[0].y - d[1] * span, t->v[0].z - d[2] * span};
        hs_ray r = {{o[0], o[1], o[2]}, {d[0], d[1], d[2]}, 0.0f, 4.0f * span};
        bad += !ray_ok(a, h, &r, c, hits, bad < 3);
    }
    return bad;
}

/* ==== node for node ===================================================== */

static int same_tree(const hs_accel *x, const hs_accel_node *nx, const hs_accel *y,
                     const hs_accel_node *ny, char *msg, size_t cap) {
    hs_accel_node_info ix, iy;
    hs_err err;
    if (hs_accel_node_get(x, nx, &ix, &err) != HS_OK ||
        hs_accel_node_get(y, ny, &iy, &err) != HS_OK) {
        snprintf(msg, cap, "walk: %.100s", err.msg);
        return 0;
    }
    if (ix.kind != iy.kind || memcmp(&nx->bounds, &ny->bounds, sizeof nx->bounds) ||
        nx->depth != ny->depth) {
        snprintf(msg, cap, "depth %u: kinds %d/%d or boxes differ", nx->depth, ix.kind, iy.kind);
        return 0;
    }
    if (ix.kind == HS_ACCEL_LEAF) {
        if (ix.nprims != iy.nprims ||
            (ix.nprims && memcmp(ix.prims, iy.prims, ix.nprims * sizeof *ix.prims))) {
            snprintf(msg, cap, "depth %u: leaves differ", nx->depth);
            return 0;
        }
        return 1;
    }
    if (ix.kind != HS_ACCEL_INNER || ix.nchildren != iy.nchildren) return ix.kind == iy.kind;
    for (uint32_t k = 0; k < ix.nchildren; k++)
        if (!same_tree(x, &ix.child[k], y, &iy.child[k], msg, cap)) return 0;
    return 1;
}

static double c_sam(const hs_accel *a) {
    hs_kd_cost k;
    hs_err err;
    hs_sah s = hs_sah_default();
    if (hs_metrics_cost(a, &s, &k, &err) != HS_OK) return NAN;
    return k.c_sam;
}

/* ==== every builder x every family ====================================== */

static void family(const char *fam, uint64_t n) {
    scene_fx f;
    hs_err err;
    CHECK_MSG(fx_make(&f, fam, n, &err), "%s: %s", fam, err.msg);
    for (size_t i = 0; i < sizeof bvh_names / sizeof *bvh_names; i++) {
        const hs_accel_builder *b = hs_accel_builder_find("bvh", bvh_names[i]);
        CHECK_MSG(b != NULL, "%s not registered", bvh_names[i]);
        hs_accel_params p;
        hs_accel_params_default(b, &p);
        hs_accel *e = NULL, *l = NULL;
        hs_counters ce, ce2, cl;
        memset(&ce, 0, sizeof ce);
        memset(&ce2, 0, sizeof ce2);
        memset(&cl, 0, sizeof cl);
        CHECK_OK(hs_accel_build(b, f.h, &p, &ce, &e, &err), &err);
        CHECK_MSG(hs_accel_validate(e, &err) == HS_OK, "%s %s: %s", fam, b->name, err.msg);
        CHECK(!strcmp(hs_accel_structure(e), "bvh"));
        hs_accel_stats se;
        hs_accel_stats_get(e, &se);
        /* No duplication: every primitive in exactly one leaf. */
        CHECK_EQ_U(se.refs, f.h->ntris);
        CHECK_EQ_U(hs_accel_distinct_refs(e), f.h->ntris);
        CHECK(se.nodes == 2 * se.leaves - 1 && ce.nodes == se.nodes && ce.leaf_refs == se.refs);
        unsigned hits, bad = rays_vs_brute(e, f.h, NULL, &hits);
        CHECK_MSG(bad == 0 && hits > 50, "%s %s eager: %u rays disagree (%u hits)", fam, b->name,
                  bad, hits);
        /* Deterministic counters and tree. */
        hs_accel *e2 = NULL;
        CHECK_OK(hs_accel_build(b, f.h, &p, &ce2, &e2, &err), &err);
        CHECK_MSG(!memcmp(&ce, &ce2, sizeof ce), "%s %s: counters differ between builds", fam,
                  b->name);
        char msg[160] = "";
        hs_accel_node r1 = hs_accel_root(e), r2 = hs_accel_root(e2);
        CHECK_MSG(same_tree(e, &r1, e2, &r2, msg, sizeof msg), "%s %s: rebuild differs: %s", fam,
                  b->name, msg);
        hs_accel_free(e2);
        if (b->options & HS_AOPT_LAZY) {
            p.lazy = 1;
            CHECK_OK(hs_accel_build(b, f.h, &p, &cl, &l, &err), &err);
            hs_accel_stats sl;
            hs_accel_stats_get(l, &sl);
            CHECK(sl.nodes == 0 && sl.unbuilt == 1);
            bad = rays_vs_brute(l, f.h, &cl, &hits);
            CHECK_MSG(bad == 0, "%s %s lazy: %u rays disagree", fam, b->name, bad);
            CHECK_MSG(hs_accel_validate(l, &err) == HS_OK, "%s %s lazy part: %s", fam, b->name,
                      err.msg);
            hs_accel_stats_get(l, &sl);
            CHECK(sl.nodes > 0 && sl.nodes <= se.nodes);
            CHECK_OK(hs_accel_expand_all(l, &cl, &err), &err);
            hs_accel_stats_get(l, &sl);
            CHECK(sl.unbuilt == 0 && sl.nodes == se.nodes && sl.refs == se.refs &&
                  cl.expansions > 0);
            hs_accel_node re = hs_accel_root(e), rl = hs_accel_root(l);
            CHECK_MSG(same_tree(e, &re, l, &rl, msg, sizeof msg), "%s %s: expand-all != eager: %s",
                      fam, b->name, msg);
            CHECK_MSG(hs_accel_validate(l, &err) == HS_OK, "%s %s expanded: %s", fam, b->name,
                      err.msg);
            /* The lazy build did the eager build's work, node for node. */
            CHECK_EQ_U(cl.nodes, ce.nodes);
            CHECK_EQ_U(cl.refinements, ce.refinements);
            CHECK_EQ_U(cl.candidates, ce.candidates);
            CHECK(c_sam(l) == c_sam(e));
            hs_accel_free(l);
        } else {
            p.lazy = 1;
            CHECK(hs_accel_build(b, f.h, &p, NULL, &l, &err) == HS_ERR_INPUT && !l);
        }
        hs_accel_free(e);
    }
    fx_free(&f);
}

static void courtyard(void) { family("courtyard", 8000); }
static void conference(void) { family("conference", 10000); }
static void city(void) { family("city", 6000); }
static void forest(void) { family("forest", 6000); }
static void soup(void) { family("soup", 4000); }
static void random_family(void) { family("random", 4000); }
static void chain(void) { family("chain", 3000); }
static void wide(void) { family("wide", 3000); }
static void overlap(void) { family("overlap", 3000); }
static void hard(void) { family("hard", 4000); }

/* ==== quality =========================================================== */

/* C_SAM of bvh-binned (and of bvh-hier) within a few percent of the
 * full sweep's on the paper's two scene kinds. */
static void quality_one(const char *fam, double tol_binned, double tol_hier) {
    scene_fx f;
    hs_err err;
    CHECK_MSG(fx_make(&f, fam, 30000, &err), "%s", err.msg);
    double cs[3];
    for (int i = 0; i < 3; i++) {
        hs_accel *a = NULL;
        CHECK_OK(
            hs_accel_build(hs_accel_builder_find("bvh", bvh_names[i]), f.h, NULL, NULL, &a, &err),
            &err);
        cs[i] = c_sam(a);
        hs_accel_free(a);
    }
    fprintf(stderr, "%s: C_SAM sweep %.4f binned %.4f hier %.4f\n", fam, cs[0], cs[1], cs[2]);
    CHECK_MSG(cs[0] > 1 && cs[1] <= cs[0] * (1 + tol_binned), "%s: binned %g vs sweep %g", fam,
              cs[1], cs[0]);
    CHECK_MSG(cs[2] <= cs[0] * (1 + tol_hier), "%s: hier %g vs sweep %g", fam, cs[2], cs[0]);
    fx_free(&f);
}

static void quality(void) {
    quality_one("courtyard", 0.03, 0.05);
    quality_one("conference", 0.03, 0.05);
}

/* ==== metrics =========================================================== */

/* C_SAM by hand from the BVH's own nodes: an inner node costs C_I plus
 * its children's costs weighted by their box areas over its own; a leaf
 * K_I * N. */
static double csam_rec(const hs_bvh_node *n, const hs_sah *s) {
    if (n->kind == HS_BVH_LEAF) return s->k_i * n->count;
    double a = hs_aabb_area(n->box), c = s->c_i;
    for (int k = 0; k < 2; k++) {
        double p = a > 0 ? hs_aabb_area(n->p.child[k].box) / a : 0.5;
        c += p * csam_rec(&n->p.child[k], s);
    }
    return c;
}

/* analysis/metrics walks a BVH through hs_accel: its C_SAM is the SAH of
 * the BVH's own boxes, q uses F = 2 and is below 1, better than a one-leaf
 * tree's, for both SAH sets. */
static void metrics(void) {
    scene_fx f;
    hs_err err;
    CHECK_MSG(fx_make(&f, "conference", 20000, &err), "%s", err.msg);
    for (size_t i = 0; i < sizeof bvh_names / sizeof *bvh_names; i++) {
        hs_accel *a = NULL;
        CHECK_OK(
            hs_accel_build(hs_accel_builder_find("bvh", bvh_names[i]), f.h, NULL, NULL, &a, &err),
            &err);
        hs_kd_metrics m;
        CHECK_OK(hs_metrics_get(a, &m, &err), &err);
        const hs_bvh *t = a->impl;
        hs_sah sd = hs_sah_default(), sp = hs_sah_pbrt();
        double want = csam_rec(&t->root, &sd), wantp = csam_rec(&t->root, &sp);
        CHECK_MSG(fabs(m.cost_default.c_sam - want) <= 1e-9 * want,
                  "%s: C_SAM %.12g, by hand %.12g", bvh_names[i], m.cost_default.c_sam, want);
        CHECK(fabs(m.cost_pbrt.c_sam - wantp) <= 1e-9 * wantp);
        double n = f.h->ntris;
        double q = exp(log(want / sd.k_i / (2 * n)) / log2(n));
        CHECK_MSG(fabs(m.cost_default.q - q) <= 1e-12 && q > 0 && q < 1, "%s: q %g, by hand %g",
                  bvh_names[i], m.cost_default.q, q);
        CHECK(q < pow(2.0, -1.0 / log2(n))); /* a one-leaf tree's q */
        CHECK(m.refs == f.h->ntris && m.distinct == f.h->ntris && m.nodes == 2 * m.leaves - 1);
        hs_accel_free(a);
    }
    fx_free(&f);
}

/* A lazy BVH traced on two threads at once (expansion under the tree's
 * lock), then expanded: the eager tree, node for node; the rays saw what
 * brute force sees. */
static void threads(void) {
    scene_fx f;
    hs_err err;
    CHECK_MSG(fx_make(&f, "courtyard", 20000, &err), "%s", err.msg);
    for (int i = 1; i < 3; i++) {
        const hs_accel_builder *b = hs_accel_builder_find("bvh", bvh_names[i]);
        hs_accel_params p;
        hs_accel_params_default(b, &p);
        hs_accel *e = NULL, *l = NULL;
        CHECK_OK(hs_accel_build(b, f.h, &p, NULL, &e, &err), &err);
        p.lazy = 1;
        CHECK_OK(hs_accel_build(b, f.h, &p, NULL, &l, &err), &err);
        hs_view v;
        CHECK(hs_view_from_bounds(f.h->bounds, 0, &v));
        hs_ray_metrics re, rl;
        CHECK_OK(hs_metrics_rays(e, &v, 96, 72, 2, &re, NULL, &err), &err);
        CHECK_OK(hs_metrics_rays(l, &v, 96, 72, 2, &rl, NULL, &err), &err);
        CHECK(re.hits == rl.hits && re.rays == rl.rays && rl.expansions > 0);
        CHECK(re.nodes_per_ray == rl.nodes_per_ray && re.tris_per_ray == rl.tris_per_ray);
        CHECK_MSG(hs_accel_validate(l, &err) == HS_OK, "%s", err.msg);
        CHECK_OK(hs_accel_expand_all(l, NULL, &err), &err);
        char msg[160] = "";
        hs_accel_node r1 = hs_accel_root(e), r2 = hs_accel_root(l);
        CHECK_MSG(same_tree(e, &r1, l, &r2, msg, sizeof msg), "%s: %s", b->name, msg);
        hs_accel_free(e);
        hs_accel_free(l);
    }
    fx_free(&f);
}

/* Lazy bvh-hier traced through the scene's near view reads only what the
 * rays reach, as the lazy k-d hier builder does: triangle bounds read
 * (prims_touched) are at least v, well under n, and no more than the
 * k-d builder's on the same rays (both refine whole meshes: courtyard's
 * are flat lists of up to 3,200 triangles); lazy bvh-binned reads every
 * triangle at set-up (a soup build) and none while tracing. */
static uint64_t lazy_touched(const scene_fx *f, const hs_view *v, const char *st, const char *name,
                             hs_counters *cb, uint64_t *vv) {
    const hs_accel_builder *b = hs_accel_builder_find(st, name);
    hs_accel_params p;
    hs_accel_params_default(b, &p);
    p.lazy = 1;
    hs_counters ct;
    memset(cb, 0, sizeof *cb);
    memset(&ct, 0, sizeof ct);
    hs_accel *l = NULL;
    hs_err err;
    hs_ray_metrics rm;
    if (hs_accel_build(b, f->h, &p, cb, &l, &err) != HS_OK ||
        hs_metrics_rays(l, v, 64, 48, 1, &rm, &ct, &err) != HS_OK || !ct.expansions) {
        hs_accel_free(l);
        return UINT64_MAX;
    }
    *vv = hs_accel_distinct_refs(l);
    hs_accel_free(l);
    return ct.prims_touched;
}

static void lazy_work(void) {
    scene_fx f;
    hs_err err;
    CHECK_MSG(fx_make(&f, "courtyard", 100000, &err), "%s", err.msg);
    const hs_view *v = hs_scene_find_view(f.s, "near");
    CHECK(v != NULL);
    hs_counters cb;
    uint64_t vh = 0, vk = 0, vb = 0;
    uint64_t th = lazy_touched(&f, v, "bvh", "bvh-hier", &cb, &vh);
    CHECK_EQ_U(cb.prims_touched, 0);
    uint64_t tk = lazy_touched(&f, v, "kd", "hier", &cb, &vk);
    uint64_t tb = lazy_touched(&f, v, "bvh", "bvh-binned", &cb, &vb);
    CHECK_EQ_U(cb.prims_touched, f.h->ntris);
    CHECK_EQ_U(tb, 0);
    fprintf(stderr,
            "lazy near view: bvh-hier read %llu triangles (v %llu), k-d hier %llu (v %llu)\n",
            (unsigned long long)th, (unsigned long long)vh, (unsigned long long)tk,
            (unsigned long long)vk);
    CHECK_MSG(th != UINT64_MAX && tk != UINT64_MAX && th >= vh && vh > 0 && th < f.h->ntris * 0.7 &&
                  th <= tk,
              "bvh-hier lazy read %llu triangles (v %llu), k-d hier %llu, n %u",
              (unsigned long long)th, (unsigned long long)vh, (unsigned long long)tk, f.h->ntris);
    fx_free(&f);
}

/* ==== negative tests ==================================================== */

/* A child box that no longer contains a primitive, and a primitive taken
 * out of its leaf, each make validation fail; a correct tree passes. */
static void corrupt(void) {
    scene_fx f;
    hs_err err;
    CHECK_MSG(fx_make(&f, "conference", 10000, &err), "%s", err.msg);
    hs_accel *a = NULL;
    CHECK_OK(hs_accel_build(hs_accel_builder_find("bvh", "bvh-binned"), f.h, NULL, NULL, &a, &err),
             &err);
    CHECK_OK(hs_accel_validate(a, &err), &err);
    hs_bvh *t = a->impl;
    /* Find a leaf: follow child 0. */
    hs_bvh_node *n = &t->root;
    while (n->kind < 3) n = &n->p.child[0];
    CHECK(n->kind == HS_BVH_LEAF && n->count > 0);
    hs_aabb saved = n->box;
    n->box.hi.x = n->box.lo.x; /* the leaf's box loses its primitives' extent */
    if (saved.hi.x == saved.lo.x) n->box.lo.x = n->box.hi.x = saved.lo.x + 1.0f;
    CHECK(hs_accel_validate(a, &err) == HS_ERR_INTERNAL);
    CHECK_MSG(strstr(err.msg, "outside") || strstr(err.msg, "region"), "%s", err.msg);
    n->box = saved;
    CHECK_OK(hs_accel_validate(a, &err), &err);
    /* An inner node's box shrunk below a child's. */
    hs_bvh_node *in = &t->root.p.child[0];
    CHECK(in->kind < 3);
    saved = in->box;
    in->box.hi.y = in->box.lo.y;
    CHECK(hs_accel_validate(a, &err) == HS_ERR_INTERNAL);
    in->box = saved;
    /* A primitive referenced twice (in two leaves). */
    uint32_t keep = n->p.refs[0];
    hs_bvh_node *m = &t->root;
    while (m->kind < 3) m = &m->p.child[1];
    CHECK(m != n && m->count > 0);
    uint32_t keep2 = m->p.refs[0];
    m->p.refs[0] = keep;
    CHECK(hs_accel_validate(a, &err) == HS_ERR_INTERNAL);
    m->p.refs[0] = keep2;
    CHECK_OK(hs_accel_validate(a, &err), &err);
    hs_accel_free(a);
    fx_free(&f);
}

/* ==== the hierarchy builder's cut ======================================= */

/* bvh-hier keeps cut figures like the k-d hier builder, refines (it reads
 * hierarchy nodes below the root), and does less build work than the
 * binned soup build on a scene with a real hierarchy. */
static void hier_cut(void) {
    scene_fx f;
    hs_err err;
    CHECK_MSG(fx_make(&f, "courtyard", 20000, &err), "%s", err.msg);
    hs_counters ch, cb;
    memset(&ch, 0, sizeof ch);
    memset(&cb, 0, sizeof cb);
    hs_accel *a = NULL, *b = NULL;
    CHECK_OK(hs_accel_build(hs_accel_builder_find("bvh", "bvh-hier"), f.h, NULL, &ch, &a, &err),
             &err);
    CHECK_OK(hs_accel_build(hs_accel_builder_find("bvh", "bvh-binned"), f.h, NULL, &cb, &b, &err),
             &err);
    CHECK(ch.refinements > 0 && ch.refinements <= f.h->nnodes);
    CHECK(ch.cut_nodes == ch.nodes && ch.cut_sum >= ch.cut_nodes && ch.cut_max >= 16);
    CHECK(cb.refinements == 0 && cb.cut_nodes == 0);
    CHECK_MSG(hs_counters_work(&ch) < hs_counters_work(&cb), "hier work %llu, binned %llu",
              (unsigned long long)hs_counters_work(&ch), (unsigned long long)hs_counters_work(&cb));
    CHECK(ch.prims_touched == f.h->ntris && cb.prims_touched == f.h->ntris);
    /* The claims checks judge bvh-hier as a from-hierarchy builder. */
    CHECK(hs_claim_from_hierarchy(hs_accel_builder_find("bvh", "bvh-hier")));
    CHECK(!hs_claim_from_hierarchy(hs_accel_builder_find("bvh", "bvh-binned")));
    CHECK(!hs_claim_from_hierarchy(hs_accel_builder_find("bvh", "bvh-sweep")));
    hs_accel_free(a);
    hs_accel_free(b);
    fx_free(&f);
}

/* Bad parameters are refused with HS_ERR_INPUT. */
static void bad_params(void) {
    scene_fx f;
    hs_err err;
    CHECK_MSG(fx_make(&f, "soup", 500, &err), "%s", err.msg);
    const hs_accel_builder *b = hs_accel_builder_find("bvh", "bvh-binned");
    hs_accel_params p;
    hs_accel_params_default(b, &p);
    hs_accel *a = NULL;
    p.samples = 1000;
    CHECK(hs_accel_build(b, f.h, &p, NULL, &a, &err) == HS_ERR_INPUT && !a);
    CHECK(strstr(err.msg, "bins") != NULL);
    hs_accel_params_default(b, &p);
    p.max_depth = 500;
    CHECK(hs_accel_build(b, f.h, &p, NULL, &a, &err) == HS_ERR_INPUT && !a);
    fx_free(&f);
}

HS_TEST_MAIN({"courtyard", courtyard}, {"conference", conference}, {"city", city},
             {"forest", forest}, {"soup", soup}, {"random", random_family}, {"chain", chain},
             {"wide", wide}, {"overlap", overlap}, {"hard", hard}, {"quality", quality},
             {"corrupt", corrupt}, {"metrics", metrics}, {"threads", threads},
             {"lazy_work", lazy_work}, {"hier_cut", hier_cut}, {"bad_params", bad_params})
