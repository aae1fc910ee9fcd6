/* tests/test_accel.c: the hs_accel interface and its builder registry
 * (builders/accel.h), through hs_accel alone: every registered builder
 * (the median example of docs/builders.md included) builds eager and lazy
 * on small generated families; expand-all equals eager node for node; both
 * validate; first hits (and any hits) equal brute force. A structure that
 * is not a k-d tree (a two-level 4-ary box tree made here) shows that the
 * walk, validation, metrics and view tracer are structure-neutral, and that
 * validation catches a child outside its parent, a lost primitive and a
 * repeated reference. Views from bounds (scenes/views.h). */
#include <math.h>
#include <string.h>

#include "analysis/kd_dump.h"
#include "analysis/metrics.h"
#include "builders/accel.h"
#include "builders/view_trace.h"
#include "check.h"
#include "proofs_check/kd_exact.h"
#include "scenes/gen.h"
#include "scenes/views.h"

/* ==== helpers =========================================================== */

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

static int same_box(hs_aabb a, hs_aabb b) { return !memcmp(&a, &b, sizeof a); }

/* Node for node through the walk: kinds, regions, k-d planes, leaf lists. */
static int same_tree(const hs_accel *x, const hs_accel_node *nx, const hs_accel *y,
                     const hs_accel_node *ny, char *msg, size_t cap) {
    hs_accel_node_info ix, iy;
    hs_err err;
    if (hs_accel_node_get(x, nx, &ix, &err) != HS_OK ||
        hs_accel_node_get(y, ny, &iy, &err) != HS_OK) {
        snprintf(msg, cap, "walk: %.100s", err.msg);
        return 0;
    }
    if (ix.kind != iy.kind || !same_box(nx->bounds, ny->bounds) || nx->depth != ny->depth) {
        snprintf(msg, cap, "depth %u: kinds %d/%d or regions differ", nx->depth, ix.kind, iy.kind);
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
    if (ix.kind != HS_ACCEL_INNER) return 1;
    int ax, ay;
    float px, py;
    int kx = hs_accel_kd_split(x, nx, &ax, &px), ky = hs_accel_kd_split(y, ny, &ay, &py);
    if (kx != ky || (kx && (ax != ay || px != py)) || ix.nchildren != iy.nchildren) {
        snprintf(msg, cap, "depth %u: splits differ", nx->depth);
        return 0;
    }
    for (uint32_t k = 0; k < ix.nchildren; k++)
        if (!same_tree(x, &ix.child[k], y, &iy.child[k], msg, cap)) return 0;
    return 1;
}

/* Rays: camera rays of the near and far views (from the bounds) and
 * segments between random triangle points. Closest hits must equal brute
 * force exactly (primitive and t: the traversal's contract), any hits must
 * agree with whether brute force hits. Returns the rays that disagree. */
static unsigned rays_vs_brute(hs_accel *a, const hs_hier *h, unsigned *hits) {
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
                hs_hit ha, hb;
                int ka = hs_accel_intersect(a, &r, &ha, NULL), kb = hs_brute_intersect(h, &r, &hb);
                int ko = hs_accel_occluded(a, &r, NULL);
                *hits += (unsigned)kb;
                bad += ka != kb || ha.prim != hb.prim || (kb && ha.t != hb.t) || ko != kb;
            }
    }
    hs_rng rng;
    hs_rng_seed(&rng, 7);
    for (int i = 0; i < 200; i++) {
        const hs_tri *t0 = &h->tris[hs_rng_below(&rng, h->ntris)];
        const hs_tri *t1 = &h->tris[hs_rng_below(&rng, h->ntris)];
        hs_ray r;
        r.org = t0->v[0];
        r.dir = (hs_vec3){t1->v[1].x - r.org.x, t1->v[1].y - r.org.y, t1->v[1].z - r.org.z};
        r.tmin = 1e-3f;
        r.tmax = 2.0f;
        hs_hit ha, hb;
        int ka = hs_accel_intersect(a, &r, &ha, NULL), kb = hs_brute_intersect(h, &r, &hb);
        int ko = hs_accel_occluded(a, &r, NULL);
        *hits += (unsigned)kb;
        bad += ka != kb || ha.prim != hb.prim || (kb && ha.t != hb.t) || ko != kb;
    }
    return bad;
}

/* ==== registry ========================================================== */

static void registry(void) {
    size_t n = hs_accel_builder_count();
    CHECK(n >= 6);
    const char *want[] = {"sort", "sort-clip", "scan", "hier", "hier-scan", "median"};
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++) {
        const hs_accel_builder *b = hs_accel_builder_find("kd", want[i]);
        CHECK_MSG(b != NULL, "%s not registered", want[i]);
        if (b) CHECK(!strcmp(b->name, want[i]) && hs_accel_builder_find(NULL, want[i]) == b);
    }
    CHECK(hs_accel_builder_find("kd", "nope") == NULL);
    CHECK(hs_accel_builder_find("bvh", "sort") == NULL);
    CHECK(hs_accel_builder_at(n) == NULL);
    char names[1024];
    hs_accel_builder_names(NULL, ",", names, sizeof names);
    for (size_t i = 0; i < n; i++) {
        const hs_accel_builder *b = hs_accel_builder_at(i);
        CHECK(b && b->name && b->help && b->help[0] && b->build && b->defaults);
        CHECK(!strcmp(b->structure, "kd") || !strcmp(b->structure, "bvh"));
        CHECK_MSG(strstr(names, b->name) != NULL, "%s missing from '%s'", b->name, names);
        for (size_t j = 0; j < i; j++) CHECK(strcmp(hs_accel_builder_at(j)->name, b->name) != 0);
        hs_accel_params p;
        hs_accel_params_default(b, &p);
        CHECK(p.sah.k_i > 0 && !p.lazy);
    }
    const hs_accel_builder *sc = hs_accel_builder_find("kd", "sort-clip");
    CHECK(sc && (sc->flags & HS_ACCEL_CLIPPED));
    CHECK(!(hs_accel_builder_find("kd", "sort")->flags & HS_ACCEL_CLIPPED));
}

/* ==== every builder, eager and lazy ===================================== */

static void family_all_builders(const char *family) {
    scene_fx f;
    hs_err err;
    CHECK_MSG(fx_make(&f, family, 10000, &err), "%s", err.msg);
    for (size_t i = 0; i < hs_accel_builder_count(); i++) {
        const hs_accel_builder *b = hs_accel_builder_at(i);
        hs_accel_params p;
        hs_accel_params_default(b, &p);
        hs_accel *e = NULL, *l = NULL;
        hs_counters ce, cl;
        memset(&ce, 0, sizeof ce);
        memset(&cl, 0, sizeof cl);
        CHECK_OK(hs_accel_build(b, f.h, &p, &ce, &e, &err), &err);
        if (!e) continue;
        CHECK(!strcmp(hs_accel_name(e), b->name) && e->hier == f.h);
        CHECK_MSG(hs_accel_validate(e, &err) == HS_OK, "%s %s eager: %s", family, b->name, err.msg);
        hs_accel_stats se;
        hs_accel_stats_get(e, &se);
        CHECK(se.nodes > 1 && se.unbuilt == 0 && ce.nodes == se.nodes);
        CHECK_EQ_U(hs_accel_distinct_refs(e), f.h->ntris);
        unsigned hits, bad = rays_vs_brute(e, f.h, &hits);
        CHECK_MSG(bad == 0 && hits > 20, "%s %s eager: %u of the rays disagree (%u hits)", family,
                  b->name, bad, hits);

        if (!(b->options & HS_AOPT_LAZY)) { /* no lazy variant (bvh-sweep) */
            hs_accel_free(e);
            continue;
        }
        p.lazy = 1;
        CHECK_OK(hs_accel_build(b, f.h, &p, &cl, &l, &err), &err);
        if (!l) {
            hs_accel_free(e);
            continue;
        }
        hs_accel_stats sl;
        hs_accel_stats_get(l, &sl);
        CHECK(sl.nodes == 0 && sl.unbuilt == 1);
        hs_accel_node root = hs_accel_root(l);
        hs_accel_node_info in;
        CHECK_OK(hs_accel_node_get(l, &root, &in, &err), &err);
        CHECK(in.kind == HS_ACCEL_UNBUILT);
        /* Rays expand it as they go, and see what brute force sees. */
        bad = rays_vs_brute(l, f.h, &hits);
        CHECK_MSG(bad == 0, "%s %s lazy: %u of the rays disagree", family, b->name, bad);
        hs_accel_stats_get(l, &sl);
        CHECK(sl.nodes > 0 && sl.nodes <= se.nodes);
        CHECK_MSG(hs_accel_validate(l, &err) == HS_OK, "%s %s lazy part: %s", family, b->name,
                  err.msg);
        CHECK_OK(hs_accel_expand_all(l, &cl, &err), &err);
        hs_accel_stats_get(l, &sl);
        CHECK(sl.unbuilt == 0 && sl.nodes == se.nodes && sl.refs == se.refs &&
              sl.depth_max == se.depth_max);
        char msg[128] = "";
        hs_accel_node re = hs_accel_root(e), rl = hs_accel_root(l);
        CHECK_MSG(same_tree(e, &re, l, &rl, msg, sizeof msg), "%s %s: expand-all != eager: %s",
                  family, b->name, msg);
        CHECK_MSG(hs_accel_validate(l, &err) == HS_OK, "%s %s expanded: %s", family, b->name,
                  err.msg);
        /* Metrics see the same tree. */
        hs_kd_metrics me, ml;
        CHECK_OK(hs_metrics_get(e, &me, &err), &err);
        CHECK_OK(hs_metrics_get(l, &ml, &err), &err);
        CHECK(me.nodes == se.nodes && me.refs == se.refs &&
              me.cost_tree.c_sam == ml.cost_tree.c_sam && me.cost_tree.c_sam > 0);
        hs_accel_free(e);
        hs_accel_free(l);
    }
    fx_free(&f);
}

static void courtyard(void) { family_all_builders("courtyard"); }
static void conference(void) { family_all_builders("conference"); }
static void hard(void) { family_all_builders("hard"); }
static void random_family(void) { family_all_builders("random"); }

/* The example builder is a real k-d tree: deeper than one leaf, small
 * leaves, and its SAH cost is no better than the SAH builder's. */
static void median_example(void) {
    scene_fx f;
    hs_err err;
    CHECK_MSG(fx_make(&f, "conference", 10000, &err), "%s", err.msg);
    hs_accel *m = NULL, *s = NULL;
    CHECK_OK(hs_accel_build(hs_accel_builder_find("kd", "median"), f.h, NULL, NULL, &m, &err),
             &err);
    CHECK_OK(hs_accel_build(hs_accel_builder_find("kd", "sort"), f.h, NULL, NULL, &s, &err), &err);
    if (m && s) {
        hs_kd_metrics mm, ms;
        CHECK_OK(hs_metrics_get(m, &mm, &err), &err);
        CHECK_OK(hs_metrics_get(s, &ms, &err), &err);
        CHECK(mm.depth_max >= 8 && mm.complete);
        CHECK_MSG(mm.cost_default.c_sam > ms.cost_default.c_sam, "median C_SAM %g, sort %g",
                  mm.cost_default.c_sam, ms.cost_default.c_sam);
        CHECK(hs_accel_kd_split(m, &(hs_accel_node){0}, &(int){0}, &(float){0}) == 0);
    }
    hs_accel_free(m);
    hs_accel_free(s);
    fx_free(&f);
}

/* ==== a structure that is not a k-d tree ================================ */

/* A root box with four leaf boxes; leaf k holds the primitives i with
 * i mod 4 == k. */
typedef struct quad {
    hs_aabb box[4];
    uint32_t *ids[4], n[4];
} quad;

static int q_intersect(hs_accel *a, const hs_ray *r, hs_hit *hit, hs_counters *c,
                       hs_ray_cost *cost) {
    (void)c;
    if (cost) cost->nodes = 5, cost->tris = a->hier->ntris;
    return hs_brute_intersect(a->hier, r, hit);
}
static int q_occluded(hs_accel *a, const hs_ray *r, hs_counters *c, hs_ray_cost *cost) {
    hs_hit h;
    return q_intersect(a, r, &h, c, cost);
}
static hs_accel_node q_root(const hs_accel *a) { return (hs_accel_node){a->impl, a->bounds, 0}; }
static hs_status q_node(const hs_accel *a, const hs_accel_node *n, hs_accel_node_info *o,
                        hs_err *err) {
    (void)err;
    quad *q = a->impl;
    memset(o, 0, sizeof *o);
    if (n->ref == q) {
        o->kind = HS_ACCEL_INNER;
        o->nchildren = 4;
        for (int k = 0; k < 4; k++) o->child[k] = (hs_accel_node){&q->ids[k], q->box[k], 1};
        return HS_OK;
    }
    int k = (int)((uint32_t *const *)n->ref - q->ids);
    o->kind = HS_ACCEL_LEAF;
    o->nprims = q->n[k];
    o->prims = q->ids[k];
    return HS_OK;
}
static hs_accel_kind q_expand(hs_accel *a, const hs_accel_node *n, hs_counters *c) {
    (void)c;
    return n->ref == a->impl ? HS_ACCEL_INNER : HS_ACCEL_LEAF;
}
static hs_status q_expand_all(hs_accel *a, hs_counters *c, hs_err *err) {
    (void)a, (void)c, (void)err;
    return HS_OK;
}
static void q_stats(const hs_accel *a, hs_accel_stats *s) {
    const quad *q = a->impl;
    s->nodes = 5;
    s->leaves = 4;
    s->refs = q->n[0] + q->n[1] + q->n[2] + q->n[3];
    s->depth_max = 1;
}
static uint64_t q_distinct(const hs_accel *a) { return a->hier->ntris; }

static const hs_accel_ops quad_ops = {"bvh",    q_intersect,  q_occluded, q_root,     q_node, NULL,
                                      q_expand, q_expand_all, q_stats,    q_distinct, NULL,   NULL};

static void neutral_structure(void) {
    scene_fx f;
    hs_err err;
    CHECK_MSG(fx_make(&f, "courtyard", 10000, &err), "%s", err.msg);
    uint32_t n = f.h->ntris;
    quad q;
    memset(&q, 0, sizeof q);
    for (int k = 0; k < 4; k++) {
        q.ids[k] = hs_xmalloc((n / 4 + 2) * sizeof(uint32_t));
        q.box[k] = hs_aabb_empty();
    }
    for (uint32_t i = 0; i < n; i++) {
        q.ids[i % 4][q.n[i % 4]++] = i;
        q.box[i % 4] = hs_aabb_union(q.box[i % 4], hs_tri_bounds(&f.h->tris[i]));
    }
    hs_accel a;
    memset(&a, 0, sizeof a);
    a.ops = &quad_ops;
    a.hier = f.h;
    a.bounds = f.h->bounds;
    a.params.sah = hs_sah_default();
    a.impl = &q;
    CHECK(!strcmp(hs_accel_structure(&a), "bvh") && !strcmp(hs_accel_name(&a), "?"));
    CHECK_MSG(hs_accel_validate(&a, &err) == HS_OK, "%s", err.msg);
    /* Metrics walk a fanout-4 node: child probabilities are box areas. */
    hs_kd_metrics m;
    CHECK_OK(hs_metrics_get(&a, &m, &err), &err);
    CHECK(m.nodes == 5 && m.inner == 1 && m.leaves == 4 && m.refs == n && m.distinct == n);
    double want = 1.0;
    for (int k = 0; k < 4; k++)
        want += 1.5 * q.n[k] * hs_aabb_area(q.box[k]) / hs_aabb_area(f.h->bounds);
    CHECK_MSG(fabs(m.cost_default.c_sam - want) <= 1e-9 * want, "C_SAM %.17g, want %.17g",
              m.cost_default.c_sam, want);
    /* The view tracer takes any structure. */
    hs_view v;
    CHECK(hs_view_from_bounds(f.h->bounds, 1, &v));
    hs_hit hits[16 * 12];
    hs_trace_stats ts;
    CHECK_OK(hs_view_trace(&a, &v, 16, 12, 2, hits, NULL, NULL, &ts, &err), &err);
    CHECK(ts.rays == 16 * 12 && ts.hits > 0 && ts.nodes_visited == 5 * ts.rays);
    /* k-d only tools refuse it, and say why. */
    CHECK(hs_kd_dump_json(&a, 0, "/nonexistent/never.json", &err) == HS_ERR_INPUT &&
          strstr(err.msg, "k-d") != NULL);
    hs_kd_exact_report xr;
    CHECK(hs_proof_kd_exact(&a, NULL, &xr, &err) == HS_ERR_INPUT);
    /* Validation catches a child outside its parent ... */
    hs_aabb keep = q.box[2];
    q.box[2].hi.x = f.h->bounds.hi.x + 1.0f;
    CHECK(hs_accel_validate(&a, &err) == HS_ERR_INTERNAL && strstr(err.msg, "root.2") &&
          strstr(err.msg, "not inside"));
    q.box[2] = keep;
    /* ... a primitive no leaf references ... */
    q.n[1]--;
    CHECK(hs_accel_validate(&a, &err) == HS_ERR_INTERNAL && strstr(err.msg, "no leaf"));
    q.n[1]++;
    /* ... and a reference repeated within a leaf. */
    uint32_t was = q.ids[3][1];
    q.ids[3][1] = q.ids[3][0];
    CHECK(hs_accel_validate(&a, &err) == HS_ERR_INTERNAL && strstr(err.msg, "twice"));
    q.ids[3][1] = was;
    CHECK_MSG(hs_accel_validate(&a, &err) == HS_OK, "%s", err.msg);
    for (int k = 0; k < 4; k++) hs_free(q.ids[k]);
    fx_free(&f);
}

/* ==== views from bounds ================================================= */

static void views_from_bounds(void) {
    hs_aabb b = {{-1, 0, 2}, {3, 2, 6}};
    hs_view nv, fv;
    CHECK(hs_view_from_bounds(b, 0, &nv) && hs_view_from_bounds(b, 1, &fv));
    CHECK(!strcmp(nv.name, "near") && !strcmp(fv.name, "far"));
    double diag = sqrt(16.0 + 4.0 + 16.0), c[3] = {1, 1, 4};
    double dn = 0, df = 0;
    for (int k = 0; k < 3; k++) {
        CHECK(nv.target[k] == c[k] && fv.target[k] == c[k]);
        dn += (nv.eye[k] - c[k]) * (nv.eye[k] - c[k]);
        df += (fv.eye[k] - c[k]) * (fv.eye[k] - c[k]);
    }
    double dlen = sqrt(0.6 * 0.6 + 0.5 * 0.5 + 0.62 * 0.62);
    CHECK(fabs(sqrt(dn) - 0.4 * diag * dlen) < 1e-12 && fabs(sqrt(df) - 1.6 * diag * dlen) < 1e-12);
    CHECK(nv.fov_y == 45 && nv.up[1] == 1 && nv.aspect == 0);
    hs_camera cam;
    hs_err err;
    CHECK_OK(hs_camera_init(&cam, &fv, 8, 6, &err), &err);
    CHECK(!hs_view_from_bounds(hs_aabb_empty(), 1, &nv));
}

HS_TEST_MAIN(HS_CASE(registry), HS_CASE(courtyard), HS_CASE(conference), HS_CASE(hard),
             HS_CASE(random_family), HS_CASE(median_example), HS_CASE(neutral_structure),
             HS_CASE(views_from_bounds))
