/* tests/test_kd_trace.c: watertight triangle test, k-d traversal against the
 * brute force, camera rays, threaded view tracing, lazy trees.
 *
 * Every traversal case runs on every tree kind in trees[] (the median-split
 * reference builder of refbuild.h, eager and lazy, and the real builders),
 * and compares each ray's first hit with hs_brute_intersect: same primitive,
 * t within 1e-5 relative. */
#include <math.h>

#include "builders/kd_trace.h"
#include "proofs_check/exact.h"
#include "builders/kd_validate.h"
#include "check.h"
#include "kd_as_accel.h"
#include "refbuild.h"

/* ==== tree kinds ====================================================== */

typedef struct tree_kind {
    const char *name;
    int ref; /* 1: refbuild median split; 0: hs_kd_build(method) */
    hs_kd_method method;
    int lazy;
} tree_kind;

static const tree_kind kinds[] = {
    {"median", 1, HS_KD_SORT, 0},         {"median-lazy", 1, HS_KD_SORT, 1},
    {"sort", 0, HS_KD_SORT, 0},           {"sort-lazy", 0, HS_KD_SORT, 1},
    {"sort-clip", 0, HS_KD_SORT_CLIP, 0}, {"sort-clip-lazy", 0, HS_KD_SORT_CLIP, 1},
    {"scan", 0, HS_KD_SCAN, 0},           {"scan-lazy", 0, HS_KD_SCAN, 1},
    {"hier", 0, HS_KD_HIER, 0},           {"hier-lazy", 0, HS_KD_HIER, 1},
    {"hier-scan", 0, HS_KD_HIER_SCAN, 0}, {"hier-scan-lazy", 0, HS_KD_HIER_SCAN, 1},
};
#define NKINDS (sizeof kinds / sizeof kinds[0])

/* 1 if kind k makes perfect-split (clipped) trees: hs_kd_validate mode. */
static int kind_clipped(const tree_kind *k) { return !k->ref && k->method == HS_KD_SORT_CLIP; }

/* Builds (and validates, hs_kd_validate) a tree of kind k; exits on error. */
static hs_kd_tree *make_tree(const hs_hier *h, const tree_kind *k) {
    hs_kd_tree *t = NULL;
    hs_err err;
    if (k->ref) {
        t = rb_build(h, k->lazy);
    } else {
        hs_kd_params p;
        hs_kd_params_default(&p, k->method);
        p.lazy = k->lazy;
        if (hs_kd_build(h, &p, NULL, &t, &err) != HS_OK) {
            fprintf(stderr, "build %s: %s\n", k->name, err.msg);
            exit(1);
        }
    }
    if (hs_kd_validate(t, kind_clipped(k), &err) != HS_OK) {
        fprintf(stderr, "%s tree does not validate: %s\n", k->name, err.msg);
        exit(1);
    }
    return t;
}

static int close_t(float a, float b) { return fabsf(a - b) <= 1e-5f * fmaxf(fabsf(a), fabsf(b)); }

static hs_ray mkray(hs_vec3 o, hs_vec3 d) {
    hs_ray r = {o, d, 0.0f, FLT_MAX};
    return r;
}

static hs_vec3 rand_in(hs_rng *r, float lo, float hi) {
    return rb_v((float)hs_rng_range(r, lo, hi), (float)hs_rng_range(r, lo, hi),
                (float)hs_rng_range(r, lo, hi));
}

static hs_vec3 sub(hs_vec3 a, hs_vec3 b) { return rb_v(a.x - b.x, a.y - b.y, a.z - b.z); }

static void set_axis(hs_vec3 *v, int a, float x) {
    if (a == 0)
        v->x = x;
    else if (a == 1)
        v->y = x;
    else
        v->z = x;
}

/* ==== split planes ==================================================== */

typedef struct plane {
    int axis;
    float pos;
} plane;

/* Appends t's split planes (depth first) to out[*n..cap). */
static void tree_planes(const hs_kd_tree *t, plane *out, uint32_t *n, uint32_t cap) {
    const hs_kd_node *stk[512];
    uint32_t sp = 0;
    stk[sp++] = t->root;
    while (sp && *n < cap) {
        const hs_kd_node *nd = stk[--sp];
        uint32_t k = hs_kd_kind(nd);
        if (k >= 3) continue;
        out[(*n)++] = (plane){(int)k, nd->u.split};
        stk[sp++] = &nd->p.child[0];
        stk[sp++] = &nd->p.child[1];
    }
}

/* The split planes of every eager kind's tree over h (a lazy tree has its
 * eager twin's planes), at most cap / (eager kinds) from each; only planes
 * strictly inside (lo, hi) on their axis. */
static uint32_t pool_planes(const hs_hier *h, plane *out, uint32_t cap, float lo, float hi) {
    uint32_t n = 0, eager = 0;
    for (size_t k = 0; k < NKINDS; k++) eager += !kinds[k].lazy;
    for (size_t k = 0; k < NKINDS; k++) {
        if (kinds[k].lazy) continue;
        hs_kd_tree *t = make_tree(h, &kinds[k]);
        uint32_t from = n, lim = n + cap / eager;
        tree_planes(t, out, &n, lim < cap ? lim : cap);
        uint32_t keep = from;
        for (uint32_t i = from; i < n; i++)
            if (out[i].pos > lo && out[i].pos < hi) out[keep++] = out[i];
        n = keep;
        hs_kd_free(t);
    }
    return n;
}

/* ==== ray sets: one brute force, every tree kind ====================== */

typedef struct rayset {
    hs_ray *r;
    hs_hit *bf;    /* brute-force first hits */
    uint8_t *must; /* 1: the ray must hit (it starts inside a closed box) */
    uint32_t n, cap;
    uint32_t bf_hits;
} rayset;

static void rs_add(rayset *s, hs_ray r, int must_hit) {
    if (s->n == s->cap) {
        s->cap = s->cap ? 2 * s->cap : 1024;
        s->r = hs_xrealloc(s->r, s->cap * sizeof *s->r);
        s->must = hs_xrealloc(s->must, s->cap);
    }
    s->must[s->n] = (uint8_t)must_hit;
    s->r[s->n++] = r;
}

static void rs_free(rayset *s) {
    hs_free(s->r);
    hs_free(s->bf);
    hs_free(s->must);
    memset(s, 0, sizeof *s);
}

static void print_ray(const char *what, const hs_ray *r, const hs_hit *a, const hs_hit *b) {
    fprintf(stderr,
            "%s: ray org (%a %a %a) dir (%a %a %a) [%g %g]: tree prim %u t %.9g, brute prim "
            "%u t %.9g\n",
            what, (double)r->org.x, (double)r->org.y, (double)r->org.z, (double)r->dir.x,
            (double)r->dir.y, (double)r->dir.z, (double)r->tmin, (double)r->tmax, a->prim,
            (double)a->t, b->prim, (double)b->t);
}

/* Brute force on every ray (must-hit rays must hit), then every kind's tree
 * on every ray: same primitive, t within 1e-5 relative. */
static void rs_check(const hs_hier *h, rayset *s, const char *what) {
    s->bf = hs_xrealloc(s->bf, (s->n ? s->n : 1) * sizeof *s->bf);
    s->bf_hits = 0;
    uint32_t bad = 0;
    for (uint32_t i = 0; i < s->n; i++) {
        s->bf_hits += (uint32_t)hs_brute_intersect(h, &s->r[i], &s->bf[i]);
        if (s->must[i] && s->bf[i].prim == HS_NONE && bad++ < 5)
            print_ray("brute force missed a closed surface", &s->r[i], &s->bf[i], &s->bf[i]);
    }
    CHECK_MSG(bad == 0, "%s: brute force: %u rays escaped", what, bad);
    for (size_t k = 0; k < NKINDS; k++) {
        hs_kd_tree *t = make_tree(h, &kinds[k]);
        for (uint32_t i = 0; i < s->n; i++) {
            hs_hit a;
            const hs_hit *b = &s->bf[i];
            int ha = hs_kd_intersect(t, &s->r[i], &a, NULL);
            if (ha == (b->prim != HS_NONE) && a.prim == b->prim && (!ha || close_t(a.t, b->t)) &&
                !a.flags)
                continue;
            if (bad++ < 5) print_ray(kinds[k].name, &s->r[i], &a, b);
        }
        hs_kd_free(t);
        CHECK_MSG(bad == 0, "%s: %s: %u rays differ from the brute force", what, kinds[k].name,
                  bad);
    }
}

/* ==== the triangle test =============================================== */

static void tri_basic(void) {
    hs_tri tr = {{rb_v(0, 0, 0), rb_v(1, 0, 0), rb_v(0, 1, 0)}};
    hs_hit h;
    /* Front and back: no culling. */
    hs_ray r = mkray(rb_v(0.25f, 0.5f, 2.0f), rb_v(0, 0, -1));
    CHECK(hs_intersect_tri(&r, &tr, &h));
    CHECK(h.t == 2.0f && h.u == 0.25f && h.v == 0.5f);
    r = mkray(rb_v(0.25f, 0.5f, -3.0f), rb_v(0, 0, 2));
    CHECK(hs_intersect_tri(&r, &tr, &h));
    CHECK(h.t == 1.5f);
    /* Outside, behind, beyond tmax, before tmin. */
    r = mkray(rb_v(0.75f, 0.5f, 2.0f), rb_v(0, 0, -1));
    CHECK(!hs_intersect_tri(&r, &tr, &h) && h.prim == HS_NONE);
    r = mkray(rb_v(0.25f, 0.25f, 2.0f), rb_v(0, 0, 1));
    CHECK(!hs_intersect_tri(&r, &tr, &h));
    r = mkray(rb_v(0.25f, 0.25f, 2.0f), rb_v(0, 0, -1));
    r.tmax = 1.5f;
    CHECK(!hs_intersect_tri(&r, &tr, &h));
    r.tmax = 2.0f; /* tmax is inclusive */
    CHECK(hs_intersect_tri(&r, &tr, &h));
    r.tmin = 2.5f;
    r.tmax = FLT_MAX;
    CHECK(!hs_intersect_tri(&r, &tr, &h));
    /* Vertices and edges are hit (closed triangle). */
    hs_vec3 pts[6] = {rb_v(0, 0, 0),    rb_v(1, 0, 0),    rb_v(0, 1, 0),
                      rb_v(0.5f, 0, 0), rb_v(0, 0.5f, 0), rb_v(0.5f, 0.5f, 0)};
    for (int i = 0; i < 6; i++) {
        r = mkray(rb_v(pts[i].x, pts[i].y, 1.0f), rb_v(0, 0, -1));
        CHECK_MSG(hs_intersect_tri(&r, &tr, &h) && h.t == 1.0f, "point %d", i);
    }
    /* A ray lying in the triangle's plane sees a segment: no hit. */
    r = mkray(rb_v(-1, 0.25f, 0), rb_v(1, 0, 0));
    CHECK(!hs_intersect_tri(&r, &tr, &h));
    /* Unusable rays hit nothing. */
    r = mkray(rb_v(0.25f, 0.25f, 1), rb_v(0, 0, 0));
    CHECK(!hs_intersect_tri(&r, &tr, &h));
    r = mkray(rb_v(NAN, 0.25f, 1), rb_v(0, 0, -1));
    CHECK(!hs_intersect_tri(&r, &tr, &h));
    r = mkray(rb_v(0.25f, 0.25f, 1), rb_v(0, INFINITY, -1));
    CHECK(!hs_intersect_tri(&r, &tr, &h));
}

/* Degenerate triangles never hit, whatever the ray. */
static void tri_degenerate(void) {
    hs_tri d[4] = {
        {{rb_v(0, 0, 0), rb_v(1, 1, 1), rb_v(2, 2, 2)}},                             /* collinear */
        {{rb_v(0, 0, 0), rb_v(0, 0, 0), rb_v(1, 0, 0)}},                             /* two equal */
        {{rb_v(0.3f, 0.3f, 0), rb_v(0.3f, 0.3f, 0), rb_v(0.3f, 0.3f, 0)}},           /* point */
        {{rb_v(0, 0, 0), rb_v(0.125f, 0.75f, 0.375f), rb_v(0.375f, 2.25f, 1.125f)}}, /* collinear */
    };
    hs_rng rng;
    hs_rng_seed(&rng, 7);
    for (int k = 0; k < 4; k++) {
        CHECK(hs_tri_degenerate(&d[k]));
        for (int i = 0; i < 2000; i++) {
            /* Aim at a vertex, or at a point of the segment. */
            float s = (float)hs_rng_unit(&rng);
            hs_vec3 a = d[k].v[i % 3], b = d[k].v[(i + 1) % 3];
            hs_vec3 tgt = i & 1 ? a
                                : rb_v(a.x + s * (b.x - a.x), a.y + s * (b.y - a.y),
                                       a.z + s * (b.z - a.z));
            hs_vec3 o = rand_in(&rng, -3, 3);
            hs_ray r = mkray(o, sub(tgt, o));
            hs_hit h;
            CHECK_MSG(!hs_intersect_tri(&r, &d[k], &h), "triangle %d ray %d", k, i);
        }
    }
    /* In a scene, a degenerate triangle in front does not hide the one behind. */
    hs_tri sc[2] = {d[1], {{rb_v(-1, -1, -1), rb_v(2, -1, -1), rb_v(-1, 2, -1)}}};
    hs_hier *h = rb_hier(sc, 2);
    CHECK_EQ_U(h->degenerate, 1);
    for (size_t k = 0; k < NKINDS; k++) {
        hs_kd_tree *t = make_tree(h, &kinds[k]);
        hs_ray r = mkray(rb_v(0.5f, 0, 1), rb_v(0, 0, -1));
        hs_hit hit;
        CHECK(hs_kd_intersect(t, &r, &hit, NULL) && hit.prim == 1 && hit.t == 2.0f);
        hs_kd_free(t);
    }
    hs_hier_free(h);
}

/* Near an edge the test must decide exactly (ray.h): rays aimed at a point
 * of an edge, nudged by 0-3 ulps, hit iff the exact (CGAL) test says so. */
static void tri_exact_edges(void) {
    hs_rng rng;
    hs_rng_seed(&rng, 141);
    uint32_t hits = 0, misses = 0, checked = 0;
    for (int i = 0; i < 50000; i++) {
        hs_tri tr;
        for (int j = 0; j < 3; j++) tr.v[j] = rand_in(&rng, -1, 1);
        tr.v[0].z = tr.v[0].z * 0.1f - 3.0f; /* in front of the origin */
        tr.v[1].z = tr.v[1].z * 0.1f - 3.0f;
        tr.v[2].z = tr.v[2].z * 0.1f - 3.0f;
        if (hs_tri_degenerate(&tr)) continue;
        /* Aim at a point of edge v0-v1, nudged by a few ulps. */
        float s = (float)hs_rng_unit(&rng);
        hs_vec3 q = rb_v(tr.v[0].x + s * (tr.v[1].x - tr.v[0].x),
                         tr.v[0].y + s * (tr.v[1].y - tr.v[0].y),
                         tr.v[0].z + s * (tr.v[1].z - tr.v[0].z));
        for (int k = (int)hs_rng_below(&rng, 4); k > 0; k--)
            q.x = nextafterf(q.x, (i & 1) ? 2.0f : -2.0f);
        hs_vec3 o = rand_in(&rng, -0.01f, 0.01f);
        hs_ray r = mkray(o, sub(q, o));
        hs_ray_pre p;
        CHECK(hs_ray_prepare(&r, &p));
        hs_exact_rt x;
        hs_err err;
        CHECK(hs_exact_ray_tri(&r, &tr, &x, &err) == HS_OK);
        float t, u, v;
        int got = hs_ray_tri(&p, &tr, 0.0f, FLT_MAX, &t, &u, &v);
        CHECK_MSG(got == x.hit, "ray %d: float %d, exact %d", i, got, x.hit);
        hits += x.hit;
        misses += !x.hit;
        checked++;
    }
    CHECK(checked > 40000);
    /* Both outcomes well represented: the rays do straddle the edges. */
    CHECK_MSG(hits > 5000 && misses > 5000, "%u hits, %u misses", hits, misses);
}

/* A tie across two leaves: duplicates lying in the split plane, the lower
 * index referenced only by the far child. The traversal must visit the far
 * child (it starts exactly at the best hit) and report the lower index. */
static void tie_across_nodes(void) {
    hs_tri tr = {{rb_v(0, 0, 0.5f), rb_v(1, 0, 0.5f), rb_v(0, 1, 0.5f)}};
    hs_tri two[3] = {tr, tr, {{rb_v(0, 0, 0), rb_v(1, 0, 0), rb_v(0, 0, 1)}}};
    hs_hier *h = rb_hier(two, 3);
    hs_kd_tree *t = hs_xcalloc(1, sizeof *t);
    hs_kd_node nodes[3];
    memset(nodes, 0, sizeof nodes);
    uint32_t below[2] = {1, 2}, above[2] = {0, 2};
    nodes[0].kind = 2;
    nodes[0].u.split = 0.5f;
    nodes[0].p.child = &nodes[1];
    nodes[1].kind = HS_KD_LEAF;
    nodes[1].u.count = 2;
    nodes[1].p.refs = below;
    nodes[2].kind = HS_KD_LEAF;
    nodes[2].u.count = 2;
    nodes[2].p.refs = above;
    t->root = nodes;
    t->hier = h;
    t->bounds = h->bounds;
    hs_kd_params_default(&t->params, HS_KD_SORT);
    t->params.max_depth = 4;
    t->nodes = 3;
    t->leaves = 2;
    t->refs = 4;
    t->depth_max = 1;
    hs_err err;
    CHECK_OK(hs_kd_validate(t, 0, &err), &err);
    hs_rng rng;
    hs_rng_seed(&rng, 151);
    for (int i = 0; i < 200; i++) {
        hs_vec3 o = rand_in(&rng, 0.05f, 0.4f), tg = rand_in(&rng, 0.05f, 0.4f);
        o.z = 0.1f;
        tg.z = 0.5f;
        hs_ray r = mkray(o, sub(tg, o)), rd = r;
        rd.dir.z = -rd.dir.z; /* and from above, downwards */
        rd.org.z = 0.9f;
        hs_hit a, b;
        CHECK(hs_kd_intersect(t, &r, &a, NULL) && hs_brute_intersect(h, &r, &b));
        CHECK_MSG(a.prim == 0 && b.prim == 0 && a.t == b.t, "ray %d: prim %u / %u", i, a.prim,
                  b.prim);
        CHECK(hs_kd_intersect(t, &rd, &a, NULL) && a.prim == 0);
    }
    hs_kd_free(t); /* no impl: frees the struct only */
    hs_hier_free(h);
}

/* ==== traversal against the brute force =============================== */

static void random_vs_brute(void) {
    uint32_t n = 3000;
    hs_tri *tris = rb_random_tris(n, 0.08f, 11);
    hs_hier *h = rb_hier(tris, n);
    hs_rng rng;
    hs_rng_seed(&rng, 12);
    rayset rs = {0};
    for (int i = 0; i < 4000; i++) {
        hs_vec3 o = rand_in(&rng, -0.5f, 1.5f), tg = rand_in(&rng, 0, 1);
        hs_ray r = mkray(o, sub(tg, o));
        if (i % 4 == 3) { /* finite segments */
            r.tmin = (float)hs_rng_range(&rng, 0, 0.5);
            r.tmax = (float)hs_rng_range(&rng, 0.5, 1.0);
        }
        rs_add(&rs, r, 0);
    }
    rs_check(h, &rs, "random");
    /* The case means something only if most rays hit. */
    CHECK_MSG(rs.bf_hits > 2000, "only %u hits", rs.bf_hits);
    rs_free(&rs);
    hs_hier_free(h);
    hs_free(tris);
}

/* Rays from inside a closed box at its grid vertices and edges. */
static void box_watertight(void) {
    uint32_t n;
    hs_tri *tris = rb_box_tris(4, &n);
    hs_hier *h = rb_hier(tris, n);
    hs_rng rng;
    hs_rng_seed(&rng, 21);
    rayset rs = {0};
    for (int o_i = 0; o_i < 24; o_i++) {
        hs_vec3 o = o_i == 0 ? rb_v(0.5f, 0.5f, 0.5f) : rand_in(&rng, 0.05f, 0.95f);
        if (o_i == 1) o = rb_v(0.25f, 0.5f, 0.75f); /* on grid planes */
        for (int a = 0; a < 3; a++)
            for (int side = 0; side < 2; side++)
                for (int i = 0; i <= 4; i++)
                    for (int j = 0; j <= 4; j++)
                        /* grid vertex, then a point on the edge after it */
                        for (int e = 0; e < 2; e++) {
                            float q[3];
                            q[a] = (float)side;
                            q[(a + 1) % 3] = i / 4.0f;
                            q[(a + 2) % 3] = j / 4.0f;
                            if (e) q[(a + 2) % 3] = (float)hs_rng_unit(&rng);
                            rs_add(&rs, mkray(o, sub(rb_v(q[0], q[1], q[2]), o)), 1);
                        }
    }
    /* From outside, touching the box only at a point of one of its edges:
     * o = E + s (p u - q v), d = q v - p u with E on the edge, u and v its
     * two outward face normals, s a power of two and p, q odd integers, so
     * that the ray passes exactly through E at t = s while the slab
     * distances (s p) * (1/p) and (s q) * (1/q) round differently: the root
     * clip must not lose the edge (Ize's enlarged exit). Such a ray is
     * tangent to the surface (both faces lie on one side of it), so a hit
     * is not owed; the tree must only agree with the brute force. */
    for (int i = 0; i < 3000; i++) {
        float sc = ldexpf(1.0f, -(int)hs_rng_below(&rng, 6) - 1), z = (float)hs_rng_unit(&rng);
        /* p (1/p) rounds to 1 for p = 3, 5, ..., below 1 for 41, 47, ...: the
         * entry then lies past the exit unless the exit is enlarged. */
        static const float exact[6] = {3, 5, 7, 9, 11, 13},
                           low[8] = {41, 47, 55, 61, 83, 97, 107, 109};
        float pp = exact[hs_rng_below(&rng, 6)], qq = low[hs_rng_below(&rng, 8)];
        if (i & 1) {
            float sw = pp;
            pp = qq;
            qq = sw;
        }
        int corner = (int)hs_rng_below(&rng, 4), axis = (int)hs_rng_below(&rng, 3);
        float cx = (float)(corner & 1), cy = (float)(corner >> 1);
        float ux = cx ? 1.0f : -1.0f, vy = cy ? 1.0f : -1.0f; /* outward normals */
        if (i % 4 == 0) z = (float)hs_rng_below(&rng, 2);     /* at a corner */
        hs_vec3 o = rb_v(cx + sc * pp * ux, cy - sc * qq * vy, z),
                d = rb_v(-pp * ux, qq * vy, 0.0f);
        hs_vec3 oo = o, dd = d;
        if (axis == 1) {
            oo = rb_v(o.z, o.x, o.y);
            dd = rb_v(d.z, d.x, d.y);
        }
        if (axis == 2) {
            oo = rb_v(o.y, o.z, o.x);
            dd = rb_v(d.y, d.z, d.x);
        }
        rs_add(&rs, mkray(oo, dd), 0);
    }
    CHECK(rs.n > 10000);
    rs_check(h, &rs, "box");
    CHECK_MSG(rs.bf_hits > rs.n - 3000 + 1000, "only %u tangent hits", rs.bf_hits - (rs.n - 3000));
    rs_free(&rs);
    hs_hier_free(h);
    hs_free(tris);
}

/* +-x, +-y, +-z rays, in a soup inside the closed box. */
static void axis_parallel(void) {
    uint32_t nb;
    hs_tri *box = rb_box_tris(4, &nb);
    uint32_t n = 2000;
    hs_tri *all = rb_random_tris(n, 0.1f, 5);
    all = hs_xrealloc(all, (n + nb) * sizeof(hs_tri));
    memcpy(all + n, box, nb * sizeof(hs_tri));
    hs_hier *h = rb_hier(all, n + nb);
    static plane pl[16384];
    uint32_t np = pool_planes(h, pl, 16384, 0.0f, 1.0f);
    CHECK(np > 1000);
    hs_vec3 dirs[6] = {rb_v(1, 0, 0),  rb_v(-1, 0, 0), rb_v(0, 1, 0),
                       rb_v(0, -1, 0), rb_v(0, 0, 1),  rb_v(0, 0, -1)};
    hs_rng rng;
    hs_rng_seed(&rng, 6);
    rayset rs = {0};
    for (int i = 0; i < 3000; i++) {
        hs_vec3 o = rand_in(&rng, 0.001f, 0.999f);
        if (i % 3 == 1) { /* origin on a split plane inside the box */
            plane p = pl[hs_rng_below(&rng, np)];
            set_axis(&o, p.axis, p.pos);
        }
        rs_add(&rs, mkray(o, dirs[i % 6]), 1);
    }
    rs_check(h, &rs, "axis-parallel");
    rs_free(&rs);
    hs_hier_free(h);
    hs_free(all);
    hs_free(box);
}

/* -0.0 direction components behave like +0.0 ones. */
static void negative_zero(void) {
    uint32_t n = 2000;
    hs_tri *tris = rb_random_tris(n, 0.1f, 9);
    hs_hier *h = rb_hier(tris, n);
    static plane pl[16384];
    uint32_t np = pool_planes(h, pl, 16384, -FLT_MAX, FLT_MAX);
    hs_rng rng;
    hs_rng_seed(&rng, 10);
    rayset rs = {0};
    for (int i = 0; i < 2000; i++) {
        hs_vec3 o = rand_in(&rng, 0, 1);
        if (i & 1) {
            plane p = pl[hs_rng_below(&rng, np)];
            set_axis(&o, p.axis, p.pos);
        }
        float c[3];
        for (int a = 0; a < 3; a++) c[a] = (float)hs_rng_range(&rng, -1, 1);
        /* zero one or two components, with either sign */
        int z1 = (int)hs_rng_below(&rng, 3), z2 = (int)hs_rng_below(&rng, 3);
        c[z1] = 0.0f;
        if (i % 3 == 0) c[z2] = 0.0f;
        float m[3];
        for (int a = 0; a < 3; a++) m[a] = c[a] == 0.0f ? -0.0f : c[a];
        rs_add(&rs, mkray(o, rb_v(c[0], c[1], c[2])), 0);
        rs_add(&rs, mkray(o, rb_v(m[0], m[1], m[2])), 0);
    }
    rs_check(h, &rs, "-0");
    /* Each (+0, -0) pair hits the same (every kind agrees with these). */
    for (uint32_t i = 0; i < rs.n; i += 2)
        CHECK_MSG(rs.bf[i].prim == rs.bf[i + 1].prim && rs.bf[i].t == rs.bf[i + 1].t,
                  "ray pair %u: +0 and -0 differ", i / 2);
    CHECK_MSG(rs.bf_hits > 600, "only %u hits", rs.bf_hits);
    rs_free(&rs);
    hs_hier_free(h);
    hs_free(tris);
}

/* Origins exactly on split planes; rays lying in split planes. */
static void split_planes(void) {
    uint32_t nb;
    hs_tri *box = rb_box_tris(8, &nb); /* triangles lie in planes x, y, z = 0 or 1 */
    uint32_t n = 2000;
    hs_tri *all = rb_random_tris(n, 0.15f, 31);
    for (uint32_t i = 0; i < n; i++) /* into [0.1, 0.9]^3: inside the box */
        for (int j = 0; j < 3; j++)
            all[i].v[j] = rb_v(0.1f + 0.8f * all[i].v[j].x, 0.1f + 0.8f * all[i].v[j].y,
                               0.1f + 0.8f * all[i].v[j].z);
    all = hs_xrealloc(all, (n + nb) * sizeof(hs_tri));
    memcpy(all + n, box, nb * sizeof(hs_tri));
    hs_hier *h = rb_hier(all, n + nb);
    static plane pl[16384];
    uint32_t np = pool_planes(h, pl, 16384, 0.0f, 1.0f);
    CHECK(np > 1000);
    hs_rng rng;
    hs_rng_seed(&rng, 32);
    rayset rs = {0};
    for (int i = 0; i < 4000; i++) {
        plane p = pl[hs_rng_below(&rng, np)];
        hs_vec3 o = rand_in(&rng, 0.01f, 0.99f);
        set_axis(&o, p.axis, p.pos);
        hs_vec3 d = rand_in(&rng, -1, 1);
        if (i & 1) set_axis(&d, p.axis, (i & 2) ? 0.0f : -0.0f); /* in the plane */
        rs_add(&rs, mkray(o, d), 1); /* from the inside, every ray hits the box */
    }
    /* Rays in the plane x = 0.5, which holds grid lines of the box's walls:
     * they hit the walls exactly on edges shared by triangles. */
    for (int i = 0; i < 500; i++) {
        hs_vec3 o = rb_v(0.5f, 0.25f, (float)hs_rng_range(&rng, 0.01, 0.99));
        float ang = (float)hs_rng_range(&rng, 0, 6.283185307179586);
        rs_add(&rs, mkray(o, rb_v(0.0f, cosf(ang), sinf(ang))), 1);
    }
    rs_check(h, &rs, "split planes");
    rs_free(&rs);
    hs_hier_free(h);
    hs_free(all);
    hs_free(box);
}

/* All triangles in z = 0: a flat root voxel, flat leaves. */
static void flat_scene(void) {
    uint32_t n = 3000;
    hs_tri *tris = rb_random_tris(n, 0.06f, 41);
    for (uint32_t i = 0; i < n; i++)
        for (int j = 0; j < 3; j++) tris[i].v[j].z = 0.0f;
    hs_hier *h = rb_hier(tris, n);
    CHECK(h->bounds.lo.z == 0.0f && h->bounds.hi.z == 0.0f);
    hs_rng rng;
    hs_rng_seed(&rng, 42);
    rayset rs = {0};
    for (int i = 0; i < 4000; i++) {
        hs_vec3 tg = rand_in(&rng, 0, 1);
        tg.z = 0.0f;
        hs_vec3 o = rand_in(&rng, -1, 2);
        if (i % 4 == 1) o.z = 0.0f;                                   /* grazing: in the plane */
        if (i % 4 == 2) o.z = (float)hs_rng_range(&rng, -1e-6, 1e-6); /* almost */
        if (i % 8 == 3) o = rb_v(tg.x, tg.y, 1.0f);                   /* straight down */
        hs_vec3 d = sub(tg, o);
        if (i % 8 == 7) d = rb_v(0.0f, -0.0f, -1.0f);
        rs_add(&rs, mkray(o, d), 0);
    }
    rs_check(h, &rs, "flat");
    CHECK_MSG(rs.bf_hits > 1000, "only %u hits", rs.bf_hits);
    rs_free(&rs);
    hs_hier_free(h);
    hs_free(tris);
}

/* Rays that start inside the scene, end early, or miss the root box. */
static void segments_and_misses(void) {
    uint32_t n = 1500;
    hs_tri *tris = rb_random_tris(n, 0.1f, 51);
    hs_hier *h = rb_hier(tris, n);
    hs_rng rng;
    hs_rng_seed(&rng, 52);
    rayset rs = {0};
    for (int i = 0; i < 2000; i++) {
        hs_ray r = mkray(rand_in(&rng, -2, 3), rand_in(&rng, -1, 1));
        r.tmin = (float)hs_rng_range(&rng, -1, 1);
        r.tmax = (float)hs_rng_range(&rng, 0, 4);
        rs_add(&rs, r, 0);
    }
    rs_check(h, &rs, "segments");
    for (size_t k = 0; k < NKINDS; k++) {
        hs_kd_tree *t = make_tree(h, &kinds[k]);
        /* Away from the box; zero and NaN directions. */
        hs_ray r = mkray(rb_v(5, 5, 5), rb_v(1, 1, 1));
        hs_hit hit;
        hs_counters c;
        memset(&c, 0, sizeof c);
        CHECK(!hs_kd_intersect(t, &r, &hit, &c) && hit.prim == HS_NONE);
        CHECK_EQ_U(c.rays, 1);
        CHECK_EQ_U(c.nodes_visited, 0);
        r.dir = rb_v(0, 0, 0);
        CHECK(!hs_kd_intersect(t, &r, &hit, NULL));
        r = mkray(rb_v(0.5f, 0.5f, 0.5f), rb_v(NAN, 1, 0));
        CHECK(!hs_kd_intersect(t, &r, &hit, NULL));
        hs_kd_free(t);
    }
    rs_free(&rs);
    hs_hier_free(h);
    hs_free(tris);
}

/* Numerically hard geometry: a scene far from the origin, slivers,
 * coincident duplicates (the tie rule picks the lower index), and
 * axis-aligned planar triangles lying on each other's planes. */
static void hard_geometry(void) {
    hs_rng rng;
    hs_rng_seed(&rng, 131);
    /* (a) 2000 triangles of size ~40 in a 1000^3 cube at 1e6 (float ulp 0.06). */
    uint32_t n = 2000;
    hs_tri *far_t = rb_random_tris(n, 0.04f, 132);
    for (uint32_t i = 0; i < n; i++)
        for (int j = 0; j < 3; j++) {
            hs_vec3 *v = &far_t[i].v[j];
            *v = rb_v(1e6f + 1000.0f * v->x, -2e6f + 1000.0f * v->y, 5e5f + 1000.0f * v->z);
        }
    /* (b) slivers, duplicates, planar axis-aligned triangles in [0,1]^3. */
    uint32_t m = 3000, k = 0;
    hs_tri *hard = hs_xmalloc(m * sizeof(hs_tri));
    while (k < m) {
        hs_vec3 c = rand_in(&rng, 0, 1);
        uint32_t kind = hs_rng_below(&rng, 3);
        if (kind == 0) { /* sliver: long and 1e-6 wide */
            hs_vec3 d = rand_in(&rng, -0.1f, 0.1f);
            hard[k++] = (hs_tri){
                {c, rb_v(c.x + d.x, c.y + d.y, c.z + d.z),
                 rb_v(c.x + 0.5f * d.x, c.y + 0.5f * d.y + 1e-6f, c.z + 0.5f * d.z)}};
        } else if (kind == 1 && k + 2 <= m) { /* a triangle and its exact duplicate */
            hs_tri t = {{c, rb_v(c.x + 0.05f, c.y, c.z), rb_v(c.x, c.y + 0.05f, c.z + 0.02f)}};
            hard[k++] = t;
            hard[k++] = t;
        } else { /* axis-aligned, on a coarse grid of planes */
            int a = (int)hs_rng_below(&rng, 3);
            float q = (float)hs_rng_below(&rng, 8) / 8.0f;
            hs_vec3 p0 = c, p1 = rb_v(c.x + 0.06f, c.y + 0.03f, c.z + 0.06f),
                    p2 = rb_v(c.x - 0.02f, c.y + 0.06f, c.z + 0.03f);
            set_axis(&p0, a, q);
            set_axis(&p1, a, q);
            set_axis(&p2, a, q);
            hard[k++] = (hs_tri){{p0, p1, p2}};
        }
    }
    struct {
        hs_tri *t;
        uint32_t n;
        float scale, off[3];
    } sc[2] = {{far_t, n, 1000.0f, {1e6f, -2e6f, 5e5f}}, {hard, m, 1.0f, {0, 0, 0}}};
    for (int si = 0; si < 2; si++) {
        hs_hier *h = rb_hier(sc[si].t, sc[si].n);
        static plane pl[16384];
        uint32_t np = pool_planes(h, pl, 16384, -FLT_MAX, FLT_MAX);
        rayset rs = {0};
#define MAP(v)                                                                       \
    rb_v(sc[si].off[0] + sc[si].scale * (v).x, sc[si].off[1] + sc[si].scale * (v).y, \
         sc[si].off[2] + sc[si].scale * (v).z)
        for (int i = 0; i < 3000; i++) {
            hs_vec3 o = rand_in(&rng, -0.5f, 1.5f), tg = rand_in(&rng, 0, 1);
            o = MAP(o);
            tg = MAP(tg);
            if (i % 5 == 1 && np) {
                plane p = pl[hs_rng_below(&rng, np)];
                set_axis(&o, p.axis, p.pos);
            }
            hs_ray r = mkray(o, sub(tg, o));
            if (i % 7 == 3) set_axis(&r.dir, (int)hs_rng_below(&rng, 3), -0.0f);
            rs_add(&rs, r, 0);
        }
#undef MAP
        rs_check(h, &rs, si ? "slivers and duplicates" : "far from the origin");
        CHECK_MSG(rs.bf_hits > 300, "scene %d: %u hits", si, rs.bf_hits);
        if (si == 1) {
            /* A duplicate pair is hit at its first member, never its second. */
            uint32_t dup_hits = 0;
            for (uint32_t i = 0; i < rs.n; i++) {
                uint32_t p = rs.bf[i].prim;
                if (p == HS_NONE) continue;
                if (p + 1 < m && !memcmp(&hard[p], &hard[p + 1], sizeof(hs_tri))) dup_hits++;
                CHECK(p == 0 || memcmp(&hard[p], &hard[p - 1], sizeof(hs_tri)));
            }
            CHECK_MSG(dup_hits > 50, "%u duplicate hits", dup_hits);
        }
        rs_free(&rs);
        hs_hier_free(h);
    }
    hs_free(far_t);
    hs_free(hard);
}

/* Axis-aligned quad {axis = w} x [u0, u1] x [v0, v1] as two triangles. */
static void add_quad(hs_tri *t, uint32_t *k, int axis, float w, float u0, float u1, float v0,
                     float v1) {
    float uv[4][2] = {{u0, v0}, {u1, v0}, {u1, v1}, {u0, v1}};
    hs_vec3 q[4];
    for (int c = 0; c < 4; c++) {
        float p[3];
        p[axis] = w;
        p[(axis + 1) % 3] = uv[c][0];
        p[(axis + 2) % 3] = uv[c][1];
        q[c] = rb_v(p[0], p[1], p[2]);
    }
    t[(*k)++] = (hs_tri){{q[0], q[1], q[2]}};
    t[(*k)++] = (hs_tri){{q[0], q[2], q[3]}};
}

/* A ground grid with boxes standing on it (their bottoms coplanar with the
 * ground, edges on the grid lines), and rays lying in the grid planes hitting
 * the ground on those shared edges: ties between triangles in leaves on
 * both sides of a split plane the ray lies in. Regression: the in-plane ray
 * stacks the second child with its whole interval, so nodes on the stack
 * are not sorted by entry and traversal must not stop at the first one
 * that starts beyond the hit. */
static void plane_ties(void) {
    hs_tri *t = hs_xmalloc(12 * 12 * 14 * sizeof(hs_tri));
    uint32_t n = 0;
    for (int i = 0; i < 12; i++)
        for (int j = 0; j < 12; j++) {
            float x0 = i / 12.0f, x1 = (i + 1) / 12.0f, y0 = j / 12.0f, y1 = (j + 1) / 12.0f;
            add_quad(t, &n, 2, 0.0f, x0, x1, y0, y1);
            if ((i + j) % 2) {
                float bx = (i + 0.7f) / 12.0f, by = (j + 0.5f) / 12.0f;
                add_quad(t, &n, 2, 0.0f, x0, bx, y0, by);
                add_quad(t, &n, 2, 0.1f, x0, bx, y0, by);
                add_quad(t, &n, 0, x0, y0, by, 0.0f, 0.1f);
                add_quad(t, &n, 0, bx, y0, by, 0.0f, 0.1f);
                add_quad(t, &n, 1, y0, 0.0f, 0.1f, x0, bx);
                add_quad(t, &n, 1, by, 0.0f, 0.1f, x0, bx);
            }
        }
    hs_hier *h = rb_hier(t, n);
    hs_rng rng;
    hs_rng_seed(&rng, 161);
    rayset rs = {0};
    for (int i = 0; i < 4000; i++) {
        int a = (int)hs_rng_below(&rng, 2); /* the plane x = g/12 or y = g/12 */
        float g = (float)hs_rng_below(&rng, 13) / 12.0f;
        if (i % 3 == 0)
            g = (float)(hs_rng_below(&rng, 12) + 0.5f + (float)hs_rng_below(&rng, 2) * 0.2f) /
                12.0f;
        hs_vec3 o = rand_in(&rng, -0.2f, 1.2f), tg = rand_in(&rng, 0, 1);
        o.z = (float)hs_rng_range(&rng, -0.3, 0.5);
        tg.z = i & 1 ? 0.0f : 0.1f;
        set_axis(&o, a, g);
        set_axis(&tg, a, g);
        hs_vec3 d = sub(tg, o);
        set_axis(&d, a, (i & 2) ? 0.0f : -0.0f);
        rs_add(&rs, mkray(o, d), 0);
    }
    rs_check(h, &rs, "plane ties");
    CHECK_MSG(rs.bf_hits > 2000, "only %u hits", rs.bf_hits);
    rs_free(&rs);
    hs_hier_free(h);
    hs_free(t);
}

/* ==== camera and view tracing ========================================= */

static hs_view test_view(void) {
    hs_view v;
    memset(&v, 0, sizeof v);
    v.name = "test";
    v.eye[0] = 0.5;
    v.eye[1] = 0.4;
    v.eye[2] = -1.5;
    v.target[0] = 0.5;
    v.target[1] = 0.5;
    v.target[2] = 0.5;
    v.up[1] = 1;
    v.fov_y = 45;
    return v;
}

static void camera(void) {
    hs_view v = test_view();
    hs_camera c;
    hs_err err;
    CHECK_OK(hs_camera_init(&c, &v, 63, 31, &err), &err);
    /* The centre pixel looks at the target. */
    hs_ray r = hs_camera_ray(&c, 31, 15);
    double f[3] = {0, 0.1, 2.0}, fl = sqrt(0.01 + 4.0);
    CHECK(fabs(r.dir.x - f[0] / fl) < 1e-6 && fabs(r.dir.y - f[1] / fl) < 1e-6 &&
          fabs(r.dir.z - f[2] / fl) < 1e-6);
    CHECK(r.org.x == 0.5f && r.org.y == 0.4f && r.org.z == -1.5f);
    /* Top and bottom row centres span fov * (h-1)/h of the image plane. */
    hs_ray top = hs_camera_ray(&c, 31, 0), bot = hs_camera_ray(&c, 31, 30);
    double cosang = (double)top.dir.x * bot.dir.x + (double)top.dir.y * bot.dir.y +
                    (double)top.dir.z * bot.dir.z;
    double want = 2.0 * atan(tan(45.0 * 3.14159265358979323846 / 360.0) * 30.0 / 31.0);
    CHECK_MSG(fabs(acos(cosang) - want) < 1e-5, "angle %g want %g", acos(cosang), want);
    /* y = 0 is the top: the top ray points up (world +y). */
    CHECK(top.dir.y > bot.dir.y);
    /* x grows to the right: looking down +z with up +y, right is -x. */
    CHECK(hs_camera_ray(&c, 62, 15).dir.x < hs_camera_ray(&c, 0, 15).dir.x);
    /* Aspect from the view. */
    v.aspect = 1.0;
    CHECK_OK(hs_camera_init(&c, &v, 63, 31, &err), &err);
    CHECK(c.aspect == 1.0);
    /* Bad views and sizes. */
    hs_view b = test_view();
    b.target[0] = b.eye[0];
    b.target[1] = b.eye[1];
    b.target[2] = b.eye[2];
    CHECK(hs_camera_init(&c, &b, 8, 8, &err) == HS_ERR_INPUT && strstr(err.msg, "coincide"));
    b = test_view();
    b.up[0] = 0;
    b.up[1] = 0;
    b.up[2] = 2.0;
    b.eye[1] = 0.5;
    CHECK(hs_camera_init(&c, &b, 8, 8, &err) == HS_ERR_INPUT && strstr(err.msg, "parallel"));
    b = test_view();
    b.fov_y = 180;
    CHECK(hs_camera_init(&c, &b, 8, 8, &err) == HS_ERR_INPUT && strstr(err.msg, "fov"));
    b.fov_y = 0;
    CHECK(hs_camera_init(&c, &b, 8, 8, &err) == HS_ERR_INPUT);
    b = test_view();
    b.eye[2] = NAN;
    CHECK(hs_camera_init(&c, &b, 8, 8, &err) == HS_ERR_INPUT && strstr(err.msg, "non-finite"));
    b = test_view();
    b.up[1] = 0;
    CHECK(hs_camera_init(&c, &b, 8, 8, &err) == HS_ERR_INPUT);
    b = test_view();
    b.aspect = -1;
    CHECK(hs_camera_init(&c, &b, 8, 8, &err) == HS_ERR_INPUT);
    CHECK(hs_camera_init(&c, &v, 0, 8, &err) == HS_ERR_INPUT);
    CHECK(hs_camera_init(&c, &v, 40000, 8, &err) == HS_ERR_LIMIT);
    CHECK(hs_camera_init(&c, &v, 20000, 20000, &err) == HS_ERR_LIMIT);
}

static int same_counters(const hs_counters *a, const hs_counters *b) {
    return a->rays == b->rays && a->nodes_visited == b->nodes_visited &&
           a->tris_tested == b->tris_tested && a->hits == b->hits && a->nodes == b->nodes &&
           a->leaves == b->leaves && a->expansions == b->expansions && a->leaf_refs == b->leaf_refs;
}

/* Counters, hits and costs: identical across runs and thread counts, for
 * eager trees and for fresh lazy trees; and the view's hits equal the
 * brute force's. */
static void view_repeatable(void) {
    uint32_t n = 4000;
    hs_tri *tris = rb_random_tris(n, 0.08f, 61);
    hs_hier *h = rb_hier(tris, n);
    hs_view v = test_view();
    const uint32_t W = 64, H = 48, np = W * H;
    hs_hit *hit[3];
    uint32_t *cost[3];
    for (int i = 0; i < 3; i++) {
        hit[i] = hs_xmalloc(np * sizeof(hs_hit));
        cost[i] = hs_xmalloc(np * sizeof(uint32_t));
    }
    hs_err err;
    /* The brute force's view, once. */
    hs_hit *bf = hs_xmalloc(np * sizeof(hs_hit));
    hs_camera cam;
    CHECK_OK(hs_camera_init(&cam, &v, W, H, &err), &err);
    for (uint32_t y = 0; y < H; y++)
        for (uint32_t x = 0; x < W; x++) {
            hs_ray r = hs_camera_ray(&cam, x, y);
            hs_brute_intersect(h, &r, &bf[y * W + x]);
        }
    for (size_t k = 0; k < NKINDS; k++) {
        hs_counters c[3];
        hs_trace_stats st[3];
        unsigned threads[3] = {1, 2, 1};
        hs_kd_tree *t = make_tree(h, &kinds[k]);
        for (int run = 0; run < 3; run++) {
            /* A lazy tree is rebuilt so that every run expands from scratch. */
            if (kinds[k].lazy && run) {
                hs_kd_free(t);
                t = make_tree(h, &kinds[k]);
            }
            memset(&c[run], 0, sizeof c[run]);
            CHECK_OK(hs_view_trace(TA(t), &v, W, H, threads[run], hit[run], cost[run], &c[run],
                                   &st[run], &err),
                     &err);
            CHECK_EQ_U(st[run].threads, threads[run]);
            CHECK_EQ_U(st[run].rays, np);
            CHECK_EQ_U(st[run].fallbacks, 0);
        }
        for (int run = 1; run < 3; run++) {
            CHECK_MSG(same_counters(&c[0], &c[run]), "%s: run %d counters differ", kinds[k].name,
                      run);
            CHECK(memcmp(hit[0], hit[run], np * sizeof(hs_hit)) == 0);
            CHECK(memcmp(cost[0], cost[run], np * sizeof(uint32_t)) == 0);
            CHECK_EQ_U(st[0].hits, st[run].hits);
        }
        CHECK_EQ_U(c[0].rays, np);
        CHECK_EQ_U(c[0].hits, st[0].hits);
        CHECK(c[0].hits > np / 4 && c[0].hits < np);
        uint64_t sum = 0;
        for (uint32_t i = 0; i < np; i++) sum += cost[0][i];
        CHECK_EQ_U(sum, c[0].nodes_visited + c[0].tris_tested);
        if (kinds[k].lazy) CHECK(c[0].expansions > 0 && c[0].expansions == c[0].nodes);
        /* Against the brute force, pixel by pixel. */
        for (uint32_t i = 0; i < np; i++) {
            const hs_hit *a = &hit[0][i], *b = &bf[i];
            CHECK_MSG(a->prim == b->prim && (b->prim == HS_NONE || close_t(a->t, b->t)),
                      "%s: pixel %u,%u", kinds[k].name, i % W, i / W);
        }
        hs_kd_free(t);
    }
    /* Bad view: an error, no crash. */
    hs_kd_tree *t = make_tree(h, &kinds[0]);
    hs_view b = test_view();
    b.fov_y = -3;
    CHECK(hs_view_trace(TA(t), &b, W, H, 2, NULL, NULL, NULL, NULL, &err) == HS_ERR_INPUT);
    hs_kd_free(t);
    for (int i = 0; i < 3; i++) {
        hs_free(hit[i]);
        hs_free(cost[i]);
    }
    hs_free(bf);
    hs_hier_free(h);
    hs_free(tris);
}

/* A lazy tree traced by random rays gives the eager tree's hits, builds no
 * more than the eager tree, and expands to it. */
static void lazy_equals_eager(void) {
    uint32_t n = 5000;
    hs_tri *tris = rb_random_tris(n, 0.05f, 71);
    hs_hier *h = rb_hier(tris, n);
    for (size_t k = 0; k < NKINDS; k++) {
        if (!kinds[k].lazy) continue;
        tree_kind ek = kinds[k];
        ek.lazy = 0;
        hs_kd_tree *e = make_tree(h, &ek), *l = make_tree(h, &kinds[k]);
        CHECK_EQ_U(l->nodes, 0);
        hs_rng rng;
        hs_rng_seed(&rng, 72);
        hs_counters c;
        memset(&c, 0, sizeof c);
        for (int i = 0; i < 300; i++) {
            /* A narrow bundle: only part of the lazy tree gets built. */
            hs_vec3 o = rb_v(-1, 0.2f, 0.2f), tg = rand_in(&rng, 0.1f, 0.3f);
            tg.x = 0.5f;
            hs_ray r = mkray(o, sub(tg, o));
            hs_hit a, b;
            int ha = hs_kd_intersect(e, &r, &a, NULL), hb = hs_kd_intersect(l, &r, &b, &c);
            CHECK_MSG(ha == hb && a.prim == b.prim && a.t == b.t, "ray %d", i);
        }
        CHECK(l->nodes > 0 && l->nodes < e->nodes / 2);
        CHECK_EQ_U(c.expansions, l->nodes);
        CHECK(l->unbuilt > 0);
        hs_err err;
        CHECK_OK(hs_kd_validate(l, kind_clipped(&kinds[k]), &err), &err); /* partly built */
        CHECK_OK(hs_kd_expand_all(l, NULL, &err), &err);
        CHECK_OK(hs_kd_validate(l, kind_clipped(&kinds[k]), &err), &err);
        CHECK_EQ_U(l->nodes, e->nodes);
        CHECK_EQ_U(l->leaves, e->leaves);
        CHECK_EQ_U(l->refs, e->refs);
        CHECK_EQ_U(l->unbuilt, 0);
        hs_kd_free(e);
        hs_kd_free(l);
    }
    hs_hier_free(h);
    hs_free(tris);
}

/* An empty hierarchy: every ray misses, nothing crashes. */
static void empty_scene(void) {
    hs_hier *h = rb_hier(NULL, 0);
    CHECK_EQ_U(h->ntris, 0);
    hs_kd_tree *t = rb_build(h, 0);
    hs_ray r = mkray(rb_v(0, 0, 0), rb_v(1, 0, 0));
    hs_hit hit;
    CHECK(!hs_kd_intersect(t, &r, &hit, NULL) && hit.prim == HS_NONE);
    CHECK(!hs_brute_intersect(h, &r, &hit));
    hs_view v = test_view();
    hs_err err;
    hs_counters c;
    memset(&c, 0, sizeof c);
    CHECK_OK(hs_view_trace(TA(t), &v, 8, 8, 2, NULL, NULL, &c, NULL, &err), &err);
    CHECK_EQ_U(c.rays, 64);
    CHECK_EQ_U(c.hits, 0);
    hs_kd_free(t);
    hs_hier_free(h);
}

HS_TEST_MAIN(HS_CASE(tri_basic), HS_CASE(tri_degenerate), HS_CASE(tri_exact_edges),
             HS_CASE(tie_across_nodes), HS_CASE(random_vs_brute), HS_CASE(box_watertight),
             HS_CASE(axis_parallel), HS_CASE(negative_zero), HS_CASE(split_planes),
             HS_CASE(flat_scene), HS_CASE(segments_and_misses), HS_CASE(hard_geometry),
             HS_CASE(plane_ties), HS_CASE(camera), HS_CASE(view_repeatable),
             HS_CASE(lazy_equals_eager), HS_CASE(empty_scene))
