/* tests/test_bvh4.c: the 4-wide BVH `bvh4-binned` (builders/bvh4.c, the
 * collapse of bvh-binned) through hs_accel: on every generated family it
 * validates, keeps the binary tree's leaves (the same partition of the
 * primitives), has 2..4 children per inner node and fewer than 4 only
 * where no child is inner (the collapse could open nothing), counts its
 * collapse (4-wide inner nodes + binary nodes opened = binary inner
 * nodes); closest hits (primitive, t, u, v bit for bit) and any hits equal
 * the binary tree's and brute force on view rays, segments, axis rays with
 * +-0 components and -0 oblique rays; the same on hard cases (boxes at
 * 1e30, rays at box corners and edges, direction components of 2^-128
 * and 2^-127, rays in face planes; float overflow at +-2e38 and of
 * 1 / 2^-128 where only the double slab test is right);
 * a corrupted box or reference fails validation; bad parameters are
 * refused by name. */
#include <float.h>
#include <math.h>
#include <string.h>

#include "builders/accel.h"
#include "builders/bvh.h"
#include "builders/view_trace.h"
#include "check.h"
#include "refbuild.h"
#include "scenes/gen.h"
#include "scenes/views.h"

static const hs_accel_builder *B(const char *name) { return hs_accel_builder_find("bvh", name); }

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

/* ==== rays ============================================================== */

static int same_hit(const hs_hit *a, const hs_hit *b) {
    return a->prim == b->prim && !memcmp(&a->t, &b->t, sizeof a->t) &&
           !memcmp(&a->u, &b->u, sizeof a->u) && !memcmp(&a->v, &b->v, sizeof a->v);
}

/* 1 if w's closest and any hits equal the binary tree's and brute force's. */
static int ray_ok(hs_accel *w, hs_accel *bin, const hs_hier *h, const hs_ray *r, unsigned *hits,
                  int verbose) {
    hs_hit hw, hb, hx;
    int kw = hs_accel_intersect(w, r, &hw, NULL), kb = hs_accel_intersect(bin, r, &hb, NULL),
        kx = hs_brute_intersect(h, r, &hx);
    int ow = hs_accel_occluded(w, r, NULL);
    *hits += (unsigned)kx;
    int ok = kw == kx && kb == kx && ow == kx && same_hit(&hw, &hx) && same_hit(&hb, &hx);
    if (!ok && verbose)
        fprintf(stderr,
                "  ray o (%a %a %a) d (%a %a %a) [%g %g]: bvh4 %d prim %u t %.9g, binary %d "
                "prim %u, brute %d prim %u t %.9g, occluded %d\n",
                r->org.x, r->org.y, r->org.z, r->dir.x, r->dir.y, r->dir.z, r->tmin, r->tmax, kw,
                hw.prim, hw.t, kb, hb.prim, kx, hx.prim, hx.t, ow);
    return ok;
}

/* View rays (near, far), segments between triangle points, axis rays
 * towards vertices and triangle centres (+0 and -0 in the other
 * components), oblique rays with one -0 component. Returns the rays that
 * disagree. */
static unsigned rays_all(hs_accel *w, hs_accel *bin, const hs_hier *h, unsigned *hits) {
    unsigned bad = 0;
    *hits = 0;
    for (int far = 0; far < 2; far++) {
        hs_view v;
        hs_camera cam;
        hs_err err;
        if (!hs_view_from_bounds(h->bounds, far, &v) ||
            hs_camera_init(&cam, &v, 32, 24, &err) != HS_OK)
            return 1000;
        for (uint32_t y = 0; y < 24; y++)
            for (uint32_t x = 0; x < 32; x++) {
                hs_ray r = hs_camera_ray(&cam, x, y);
                bad += !ray_ok(w, bin, h, &r, hits, bad < 3);
            }
    }
    hs_rng rng;
    hs_rng_seed(&rng, 11);
    for (int i = 0; i < 200; i++) {
        const hs_tri *t0 = &h->tris[hs_rng_below(&rng, h->ntris)];
        const hs_tri *t1 = &h->tris[hs_rng_below(&rng, h->ntris)];
        hs_ray r;
        r.org = t0->v[0];
        r.dir = (hs_vec3){t1->v[1].x - r.org.x, t1->v[1].y - r.org.y, t1->v[1].z - r.org.z};
        r.tmin = 1e-3f;
        r.tmax = 2.0f;
        bad += !ray_ok(w, bin, h, &r, hits, bad < 3);
    }
    hs_aabb b = h->bounds;
    float span = (float)(fmax(fmax(b.hi.x - b.lo.x, b.hi.y - b.lo.y), b.hi.z - b.lo.z) + 1.0);
    for (int i = 0; i < 240; i++) {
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
        bad += !ray_ok(w, bin, h, &r, hits, bad < 3);
    }
    for (int i = 0; i < 90; i++) {
        const hs_tri *t = &h->tris[hs_rng_below(&rng, h->ntris)];
        float d[3] = {(float)hs_rng_range(&rng, -1, 1), (float)hs_rng_range(&rng, -1, 1),
                      (float)hs_rng_range(&rng, -1, 1)};
        d[i % 3] = -0.0f;
        float o[3] = {t->v[0].x - d[0] * span, t->v[0].y - d[1] * span, t->v[0].z - d[2] * span};
        hs_ray r = {{o[0], o[1], o[2]}, {d[0], d[1], d[2]}, 0.0f, 4.0f * span};
        bad += !ray_ok(w, bin, h, &r, hits, bad < 3);
    }
    return bad;
}

/* ==== structure ========================================================= */

typedef struct shape {
    uint64_t inner, leaves, refs, under4, bad_fanout, bad_under4;
    uint32_t *leaf_of; /* primitive -> leaf number in walk order */
    uint32_t *leaf_size;
    uint64_t nleaf;
} shape;

/* Walks a; counts inner nodes with fewer than 4 children, and those among
 * them with an inner child (the collapse should have opened it). */
static int walk(const hs_accel *a, const hs_accel_node *n, shape *s, hs_err *err) {
    hs_accel_node_info in;
    if (hs_accel_node_get(a, n, &in, err) != HS_OK) return 0;
    if (in.kind == HS_ACCEL_LEAF) {
        uint64_t id = s->nleaf++;
        s->leaves++;
        s->refs += in.nprims;
        s->leaf_size[id] = in.nprims;
        for (uint32_t i = 0; i < in.nprims; i++) s->leaf_of[in.prims[i]] = (uint32_t)id;
        return 1;
    }
    if (in.kind != HS_ACCEL_INNER) return 0;
    s->inner++;
    if (in.nchildren < 2 || in.nchildren > 4) s->bad_fanout++;
    int any_inner = 0;
    for (uint32_t k = 0; k < in.nchildren; k++) {
        hs_accel_node_info ic;
        if (hs_accel_node_get(a, &in.child[k], &ic, err) != HS_OK) return 0;
        any_inner |= ic.kind == HS_ACCEL_INNER;
        if (!walk(a, &in.child[k], s, err)) return 0;
    }
    if (in.nchildren < 4) {
        s->under4++;
        s->bad_under4 += (uint64_t)any_inner;
    }
    return 1;
}

static int shape_of(const hs_accel *a, uint32_t n, shape *s, hs_err *err) {
    memset(s, 0, sizeof *s);
    s->leaf_of = calloc((size_t)n + 1, sizeof *s->leaf_of);
    s->leaf_size = calloc((size_t)2 * n + 2, sizeof *s->leaf_size);
    hs_accel_node r = hs_accel_root(a);
    return s->leaf_of && s->leaf_size && walk(a, &r, s, err);
}

static void shape_free(shape *s) {
    free(s->leaf_of);
    free(s->leaf_size);
}

/* ==== families ========================================================== */

static void family(const char *fam, uint64_t n) {
    scene_fx f;
    hs_err err;
    CHECK_MSG(fx_make(&f, fam, n, &err), "%s", err.msg);
    hs_accel *bin = NULL, *w = NULL;
    hs_counters cb, cw;
    memset(&cb, 0, sizeof cb);
    memset(&cw, 0, sizeof cw);
    CHECK_OK(hs_accel_build(B("bvh-binned"), f.h, NULL, &cb, &bin, &err), &err);
    CHECK_OK(hs_accel_build(B("bvh4-binned"), f.h, NULL, &cw, &w, &err), &err);
    CHECK(!strcmp(hs_accel_name(w), "bvh4-binned") && !strcmp(hs_accel_structure(w), "bvh4"));
    CHECK_MSG(hs_accel_validate(w, &err) == HS_OK, "%s: %s", fam, err.msg);
    CHECK_EQ_U(hs_accel_distinct_refs(w), f.h->ntris);
    CHECK(!memcmp(&w->bounds, &bin->bounds, sizeof w->bounds));

    hs_accel_stats sb, sw;
    hs_accel_stats_get(bin, &sb);
    hs_accel_stats_get(w, &sw);
    shape xb, xw;
    CHECK_MSG(shape_of(bin, f.h->ntris, &xb, &err), "%s binary walk: %s", fam, err.msg);
    CHECK_MSG(shape_of(w, f.h->ntris, &xw, &err), "%s bvh4 walk: %s", fam, err.msg);
    /* The binary leaves, kept: the same partition of the primitives. */
    CHECK_EQ_U(xw.leaves, xb.leaves);
    CHECK_EQ_U(xw.refs, f.h->ntris);
    /* Binary leaf -> 4-wide leaf must be one map, sizes equal: a bijection. */
    unsigned moved = 0;
    uint32_t *map = malloc((xb.nleaf + 1) * sizeof *map);
    CHECK(map != NULL);
    memset(map, 0xff, (xb.nleaf + 1) * sizeof *map);
    for (uint32_t i = 0; i < f.h->ntris; i++) {
        uint32_t lb = xb.leaf_of[i], lw = xw.leaf_of[i];
        if (map[lb] == UINT32_MAX) map[lb] = lw;
        moved += map[lb] != lw || xw.leaf_size[lw] != xb.leaf_size[lb];
    }
    free(map);
    CHECK_MSG(moved == 0, "%s: %u primitives in a leaf unlike the binary tree's", fam, moved);
    /* 2..4 children; fewer than 4 only where no child is inner. */
    CHECK_EQ_U(xw.bad_fanout, 0);
    CHECK_MSG(xw.bad_under4 == 0, "%s: %llu nodes with < 4 children and an inner child", fam,
              (unsigned long long)xw.bad_under4);
    CHECK(xw.inner < xb.inner && xw.inner > 0);
    CHECK_EQ_U(sw.nodes, xw.inner + xw.leaves);
    CHECK(sw.depth_max < sb.depth_max);
    /* Counters: the output's nodes, the binary build's work, the collapse. */
    CHECK_EQ_U(cw.nodes, sw.nodes);
    CHECK_EQ_U(cw.leaves, sw.leaves);
    CHECK_EQ_U(cw.leaf_refs, f.h->ntris);
    CHECK_EQ_U(cw.events, cb.events);
    CHECK_EQ_U(cw.sift, cb.sift);
    CHECK_EQ_U(cw.prims_touched, cb.prims_touched);
    CHECK_EQ_U(cw.refinements + xw.inner, xb.inner);
    CHECK(cw.candidates > cb.candidates && cw.candidates <= cb.candidates + 4 * xb.inner);
    shape_free(&xb);
    shape_free(&xw);

    unsigned hits, bad = rays_all(w, bin, f.h, &hits);
    CHECK_MSG(bad == 0 && hits > 50, "%s: %u rays disagree (%u hits)", fam, bad, hits);
    /* Cost counters: fewer node visits than the binary tree, the same
     * triangles on the view rays (the same leaves, culled alike). */
    hs_view v;
    hs_camera cam;
    CHECK(hs_view_from_bounds(f.h->bounds, 0, &v));
    CHECK_OK(hs_camera_init(&cam, &v, 64, 48, &err), &err);
    hs_counters tb, tw;
    memset(&tb, 0, sizeof tb);
    memset(&tw, 0, sizeof tw);
    for (uint32_t y = 0; y < 48; y++)
        for (uint32_t x = 0; x < 64; x++) {
            hs_ray r = hs_camera_ray(&cam, x, y);
            hs_hit hh;
            hs_accel_intersect(bin, &r, &hh, &tb);
            hs_accel_intersect(w, &r, &hh, &tw);
        }
    CHECK_EQ_U(tw.rays, tb.rays);
    CHECK_EQ_U(tw.hits, tb.hits);
    CHECK_MSG(tw.nodes_visited < tb.nodes_visited, "%s: bvh4 visits %llu nodes, binary %llu", fam,
              (unsigned long long)tw.nodes_visited, (unsigned long long)tb.nodes_visited);
    hs_accel_free(w);
    hs_accel_free(bin);
    fx_free(&f);
}

static void courtyard(void) { family("courtyard", 10000); }
static void conference(void) { family("conference", 10000); }
static void city(void) { family("city", 6000); }
static void forest(void) { family("forest", 6000); }
static void soup(void) { family("soup", 4000); }
static void random_family(void) { family("random", 4000); }
static void chain(void) { family("chain", 3000); }
static void wide(void) { family("wide", 3000); }
static void overlap(void) { family("overlap", 3000); }
static void hard_family(void) { family("hard", 4000); }

/* ==== hard cases ======================================================== */

/* Closed boxes (12 triangles each) at offset off, size sz each. */
static uint32_t boxes(hs_tri *t, int nb, double off, double sz, uint64_t seed) {
    hs_rng r;
    hs_rng_seed(&r, seed);
    uint32_t n = 0;
    for (int b = 0; b < nb; b++) {
        double lo[3], hi[3];
        for (int k = 0; k < 3; k++) {
            lo[k] = off + sz * hs_rng_range(&r, 0, 100);
            hi[k] = lo[k] + sz * hs_rng_range(&r, 0.5, 4);
        }
        for (int ax = 0; ax < 3; ax++)
            for (int side = 0; side < 2; side++) {
                int u = (ax + 1) % 3, w = (ax + 2) % 3;
                double q[4][3];
                for (int i = 0; i < 4; i++) {
                    q[i][ax] = side ? hi[ax] : lo[ax];
                    q[i][u] = (i == 1 || i == 2) ? hi[u] : lo[u];
                    q[i][w] = i >= 2 ? hi[w] : lo[w];
                }
                int tri[2][3] = {{0, 1, 2}, {0, 2, 3}};
                for (int j = 0; j < 2; j++, n++)
                    for (int c = 0; c < 3; c++)
                        t[n].v[c] = rb_v((float)q[tri[j][c]][0], (float)q[tri[j][c]][1],
                                         (float)q[tri[j][c]][2]);
            }
    }
    return n;
}

/* Rays at boxes of the scene: towards points on random triangles from
 * random origins, axis rays (+-0 in the other components), rays along
 * the face planes of the boxes (a flat child box, NaN slab lanes), and
 * directions with a component of 2^-128 or 2^-127 (the float inverse
 * overflows or nearly so). */
static unsigned hard_rays(hs_accel *w, hs_accel *bin, const hs_hier *h, double off, double sz,
                          unsigned *hits) {
    hs_rng r;
    hs_rng_seed(&r, 99);
    unsigned bad = 0;
    *hits = 0;
    for (int i = 0; i < 600; i++) {
        const hs_tri *tt = &h->tris[hs_rng_below(&r, h->ntris)];
        double a = hs_rng_unit(&r), bb = hs_rng_unit(&r) * (1 - a), q[3];
        const float *fv = &tt->v[0].x;
        for (int k = 0; k < 3; k++)
            q[k] = fv[k] + a * (fv[3 + k] - fv[k]) + bb * (fv[6 + k] - fv[k]);
        hs_vec3 org = rb_v((float)(off + sz * hs_rng_range(&r, -20, 120)),
                           (float)(off + sz * hs_rng_range(&r, -20, 120)),
                           (float)(off + sz * hs_rng_range(&r, -20, 120)));
        hs_ray ray = {org,
                      rb_v((float)(q[0] - org.x), (float)(q[1] - org.y), (float)(q[2] - org.z)),
                      0.0f, INFINITY};
        int kind = i % 5;
        if (kind == 4) { /* at a vertex or an edge's midpoint: box corners and edges */
            int v0 = (i / 5) % 3, v1 = (i / 15) % 2 ? v0 : (v0 + 1) % 3;
            for (int k = 0; k < 3; k++)
                q[k] = (hs_vget(tt->v[v0], k) + (double)hs_vget(tt->v[v1], k)) / 2;
            ray.dir = rb_v((float)(q[0] - org.x), (float)(q[1] - org.y), (float)(q[2] - org.z));
        } else if (kind == 1) { /* axis ray through q, +-0 elsewhere */
            int ax = (i / 5) % 3;
            float o[3] = {(float)q[0], (float)q[1], (float)q[2]}, d[3];
            for (int k = 0; k < 3; k++) d[k] = (i / 15) % 2 ? -0.0f : 0.0f;
            d[ax] = (i / 30) % 2 ? 1.0f : -1.0f;
            o[ax] -= d[ax] * (float)(sz * 200);
            ray.org = rb_v(o[0], o[1], o[2]);
            ray.dir = rb_v(d[0], d[1], d[2]);
        } else if (kind == 2) { /* in the plane of a face: along a vertex' coordinate */
            int ax = (i / 5) % 3;
            float o[3] = {org.x, org.y, org.z}, d[3] = {ray.dir.x, ray.dir.y, ray.dir.z};
            o[ax] = hs_vget(tt->v[0], ax);
            d[ax] = (i / 15) % 2 ? -0.0f : 0.0f;
            ray.org = rb_v(o[0], o[1], o[2]);
            ray.dir = rb_v(d[0], d[1], d[2]);
        } else if (kind == 3) { /* a tiny component */
            float d[3] = {ray.dir.x, ray.dir.y, ray.dir.z};
            d[(i / 5) % 3] = (i / 15) % 2 ? 0x1p-128f : -0x1p-127f;
            ray.dir = rb_v(d[0], d[1], d[2]);
        }
        bad += !ray_ok(w, bin, h, &ray, hits, bad < 3);
    }
    return bad;
}

static void hard(void) {
    const double offs[] = {1.0, 1e13, 1e30, 1e36, -3e37};
    for (int c = 0; c < 5; c++) {
        double off = offs[c], sz = fabs(off) * 1e-3;
        enum { NB = 150 };
        static hs_tri t[12 * NB];
        uint32_t n = boxes(t, NB, off, sz, 5 + (uint64_t)c);
        hs_hier *h = rb_hier(t, n);
        hs_accel *bin = NULL, *w = NULL;
        hs_err err;
        CHECK_OK(hs_accel_build(B("bvh-binned"), h, NULL, NULL, &bin, &err), &err);
        CHECK_OK(hs_accel_build(B("bvh4-binned"), h, NULL, NULL, &w, &err), &err);
        CHECK_MSG(hs_accel_validate(w, &err) == HS_OK, "offset %g: %s", off, err.msg);
        hs_accel_stats s;
        hs_accel_stats_get(w, &s);
        CHECK(s.nodes > s.leaves + 10); /* a real tree, not one leaf */
        unsigned hits, bad = hard_rays(w, bin, h, off, sz, &hits);
        CHECK_MSG(bad == 0 && hits > 150, "offset %g: %u rays disagree (%u hits)", off, bad, hits);
        hs_accel_free(w);
        hs_accel_free(bin);
        hs_hier_free(h);
    }
}

/* Where float slab distances overflow: clusters of boxes at +2e38 and
 * -2.2e38 (face - org reaches 4e38 > FLT_MAX) traced from one cluster to
 * the other with directions of length 4 and tmax inf or FLT_MAX; and a direction component of 2^-128
 * (float inverse +inf) from an origin a subnormal below a leaf box's
 * lower face, which the ray enters at t ~ 2^-21: only the double slab
 * test sees both. */
static void overflow(void) {
    enum { NB = 60 };
    static hs_tri t[24 * NB + 2];
    uint32_t n = boxes(t, NB, 2e38, 1e35, 31);
    n += boxes(t + n, NB, -2.2e38, 1e35, 32);
    hs_hier *h = rb_hier(t, n);
    hs_accel *bin = NULL, *w = NULL;
    hs_err err;
    CHECK_OK(hs_accel_build(B("bvh-binned"), h, NULL, NULL, &bin, &err), &err);
    CHECK_OK(hs_accel_build(B("bvh4-binned"), h, NULL, NULL, &w, &err), &err);
    CHECK_OK(hs_accel_validate(w, &err), &err);
    hs_rng r;
    hs_rng_seed(&r, 41);
    unsigned bad = 0, hits = 0;
    for (int i = 0; i < 400; i++) {
        const hs_tri *tt = &h->tris[hs_rng_below(&r, h->ntris)];
        double a = hs_rng_unit(&r), bb = hs_rng_unit(&r) * (1 - a), q[3], o[3], d[3], l = 0;
        for (int k = 0; k < 3; k++) {
            double x0 = hs_vget(tt->v[0], k), x1 = hs_vget(tt->v[1], k), x2 = hs_vget(tt->v[2], k);
            q[k] = x0 + a * (x1 - x0) + bb * (x2 - x0);
            /* from the other cluster */
            o[k] = (q[k] > 0 ? -2.2e38 : 2e38) + 1e35 * hs_rng_range(&r, 0, 100);
            d[k] = q[k] - o[k];
            l += d[k] * d[k];
        }
        l = sqrt(l) / 4; /* |d| = 4: hits at t ~ 1.6e38 < FLT_MAX */
        hs_ray ray = {rb_v((float)o[0], (float)o[1], (float)o[2]),
                      rb_v((float)(d[0] / l), (float)(d[1] / l), (float)(d[2] / l)), 0.0f,
                      (i % 2) ? FLT_MAX : INFINITY}; /* (an infinite slab is "hit" at inf) */
        bad += !ray_ok(w, bin, h, &ray, &hits, bad < 3);
    }
    fprintf(stderr, "+-2e38: %u hits of 400 rays\n", hits);
    CHECK_MSG(bad == 0 && hits > 100, "+-2e38: %u rays disagree (%u hits)", bad, hits);
    hs_accel_free(w);
    hs_accel_free(bin);
    hs_hier_free(h);

    /* Quads at x = 2..9 over y in [0, 1], far from boxes at y < -10. */
    n = boxes(t, NB, -1000, 1, 33);
    uint32_t q0 = n;
    for (int j = 0; j < 8; j++) {
        float x = 2.0f + (float)j;
        t[n].v[0] = rb_v(x, 0, -1);
        t[n].v[1] = rb_v(x, 1, -1);
        t[n++].v[2] = rb_v(x, 1, 1);
        t[n].v[0] = rb_v(x, 0, -1);
        t[n].v[1] = rb_v(x, 1, 1);
        t[n++].v[2] = rb_v(x, 0, 1);
    }
    h = rb_hier(t, n);
    CHECK_OK(hs_accel_build(B("bvh-binned"), h, NULL, NULL, &bin, &err), &err);
    CHECK_OK(hs_accel_build(B("bvh4-binned"), h, NULL, NULL, &w, &err), &err);
    bad = hits = 0;
    for (int i = 0; i < 16; i++) {
        hs_ray ray = {rb_v(1.5f + (float)(i / 2), -0x1p-149f, 0.25f - 0.5f * (float)(i % 2)),
                      rb_v(1, 0x1p-128f, 0), 0.0f, INFINITY};
        bad += !ray_ok(w, bin, h, &ray, &hits, bad < 3);
        hs_hit hw;
        CHECK(hs_accel_intersect(w, &ray, &hw, NULL) && hw.prim >= q0);
    }
    CHECK_MSG(bad == 0 && hits == 16, "2^-128: %u rays disagree (%u hits)", bad, hits);
    hs_accel_free(w);
    hs_accel_free(bin);
    hs_hier_free(h);
}

/* Tiny scenes: empty, one triangle, a leaf's worth (the root a leaf). */
static void tiny(void) {
    hs_tri t[12 * 2];
    uint32_t n = boxes(t, 2, 0.0, 1.0, 3);
    const uint32_t sizes[] = {0, 1, 3, n};
    for (int c = 0; c < 4; c++) {
        hs_hier *h = rb_hier(t, sizes[c]);
        hs_accel *w = NULL;
        hs_err err;
        CHECK_OK(hs_accel_build(B("bvh4-binned"), h, NULL, NULL, &w, &err), &err);
        CHECK_MSG(hs_accel_validate(w, &err) == HS_OK, "%u triangles: %s", sizes[c], err.msg);
        CHECK_EQ_U(hs_accel_distinct_refs(w), sizes[c]);
        hs_ray r = {{50, 50, -1000}, {0, 0, 1}, 0, INFINITY};
        for (uint32_t i = 0; i < sizes[c] && i < 24; i++) {
            const hs_tri *tt = &t[i];
            r.dir = rb_v((tt->v[0].x + tt->v[1].x + tt->v[2].x) / 3 - r.org.x,
                         (tt->v[0].y + tt->v[1].y + tt->v[2].y) / 3 - r.org.y,
                         (tt->v[0].z + tt->v[1].z + tt->v[2].z) / 3 - r.org.z);
            hs_hit a, b;
            int ka = hs_accel_intersect(w, &r, &a, NULL), kb = hs_brute_intersect(h, &r, &b);
            CHECK(ka == kb && same_hit(&a, &b));
        }
        hs_accel_free(w);
        hs_hier_free(h);
    }
}

/* ==== corruption, parameters ============================================ */

/* The structure is private to bvh4.c: corrupt it through what the walk
 * hands out (a leaf's references are the tree's own array). A primitive
 * in two leaves (and one in none) fails; two references swapped between
 * leaves fail the structure's own check (outside the leaf's box). */
static void corrupt(void) {
    scene_fx f;
    hs_err err;
    CHECK_MSG(fx_make(&f, "conference", 10000, &err), "%s", err.msg);
    hs_accel *w = NULL;
    CHECK_OK(hs_accel_build(B("bvh4-binned"), f.h, NULL, NULL, &w, &err), &err);
    CHECK_OK(hs_accel_validate(w, &err), &err);
    /* Two leaves of 2+ references far apart in the walk. */
    hs_accel_node st[256];
    int sp = 0;
    st[sp++] = hs_accel_root(w);
    uint32_t *la = NULL, *lb = NULL;
    while (sp) { /* la: the first leaf of the walk, lb: the last */
        hs_accel_node n = st[--sp];
        hs_accel_node_info in;
        CHECK_OK(hs_accel_node_get(w, &n, &in, &err), &err);
        if (in.kind == HS_ACCEL_LEAF && in.nprims >= 2) {
            if (!la)
                la = (uint32_t *)in.prims;
            else
                lb = (uint32_t *)in.prims;
        }
        for (uint32_t k = 0; k < in.nchildren && sp < 256; k++) st[sp++] = in.child[k];
    }
    CHECK(la && lb);
    uint32_t keep = la[0];
    la[0] = lb[0]; /* in two leaves, and keep in none */
    CHECK(hs_accel_validate(w, &err) != HS_OK);
    la[0] = keep;
    CHECK_OK(hs_accel_validate(w, &err), &err);
    /* Swapped: each still once, but (leaves far apart) outside its box;
     * only the structure's own validation sees it. */
    la[0] = lb[0];
    lb[0] = keep;
    CHECK(hs_accel_validate(w, &err) != HS_OK);
    CHECK_MSG(strstr(err.msg, "bvh4: primitive") && strstr(err.msg, "outside the box"), "%s",
              err.msg);
    lb[0] = la[0];
    la[0] = keep;
    CHECK_OK(hs_accel_validate(w, &err), &err);
    hs_accel_free(w);
    fx_free(&f);
}

static void bad_params(void) {
    scene_fx f;
    hs_err err;
    CHECK_MSG(fx_make(&f, "soup", 500, &err), "%s", err.msg);
    const hs_accel_builder *b = B("bvh4-binned");
    CHECK(b && !(b->options & HS_AOPT_LAZY) && (b->options & HS_AOPT_SAMPLES));
    hs_accel_params p;
    hs_accel_params_default(b, &p);
    CHECK(p.samples == 32 && p.lazy == 0);
    hs_accel *a = NULL;
    p.samples = 1000;
    CHECK(hs_accel_build(b, f.h, &p, NULL, &a, &err) == HS_ERR_INPUT && !a);
    CHECK(strstr(err.msg, "bvh4-binned") && strstr(err.msg, "bins"));
    hs_accel_params_default(b, &p);
    p.max_depth = 500;
    CHECK(hs_accel_build(b, f.h, &p, NULL, &a, &err) == HS_ERR_INPUT && !a);
    CHECK(strstr(err.msg, "bvh4-binned") != NULL);
    /* bvh-refit / bvh-temporal refuse a 4-wide previous frame. */
    hs_accel_params_default(b, &p);
    CHECK_OK(hs_accel_build(b, f.h, &p, NULL, &a, &err), &err);
    hs_accel_params pr;
    hs_accel_params_default(B("bvh-refit"), &pr);
    pr.prev = a;
    hs_accel *o = NULL;
    CHECK(hs_accel_build(B("bvh-refit"), f.h, &pr, NULL, &o, &err) == HS_ERR_INPUT && !o);
    hs_accel_free(a);
    fx_free(&f);
}

HS_TEST_MAIN({"courtyard", courtyard}, {"conference", conference}, {"city", city},
             {"forest", forest}, {"soup", soup}, {"random", random_family}, {"chain", chain},
             {"wide", wide}, {"overlap", overlap}, {"hard_family", hard_family}, {"hard", hard},
             {"overflow", overflow}, {"tiny", tiny}, {"corrupt", corrupt},
             {"bad_params", bad_params})
