/* tests/test_kd_families.c: the builders' acceptance test. For every builder
 * (sort, sort-clip, scan, hier, hier-scan), eager and lazy, on several
 * generated families and on 2CylinderEngine.glb:
 *  - the tree passes hs_kd_validate (soundness and completeness);
 *  - first hits of 2000 rays (1000 aimed at triangles from random points,
 *    1000 camera rays of the near view) equal a brute-force linear scan:
 *    the same primitive, or one at the same t (ties);
 *  - counters are identical across two builds and across 1 and 2 tracing
 *    threads; a lazy tree expanded by the view's rays validates too and,
 *    expanded fully, has the eager tree's node and reference counts. */
#include <math.h>

#include "builders/kd_trace.h"
#include "builders/kd_validate.h"
#include "check.h"
#include "kd_as_accel.h"
#include "scenes/gen.h"
#include "scenes/gltf.h"

#define NRAND 1000
#define CAM_W 40
#define CAM_H 25

typedef struct rayset {
    hs_ray r[NRAND + CAM_W * CAM_H];
    hs_hit ref[NRAND + CAM_W * CAM_H];
    int n;
} rayset;

static rayset rs;

static void make_rays(const hs_hier *h, const hs_view *v) {
    hs_rng g;
    hs_rng_seed(&g, 12345);
    hs_aabb b = h->bounds;
    rs.n = 0;
    for (int i = 0; i < NRAND; i++) {
        const hs_tri *t = &h->tris[hs_rng_below(&g, h->ntris)];
        double u = hs_rng_unit(&g), w = hs_rng_unit(&g);
        if (u + w > 1) {
            u = 1 - u;
            w = 1 - w;
        }
        hs_vec3 p = {
            (float)(t->v[0].x + u * (t->v[1].x - t->v[0].x) + w * (t->v[2].x - t->v[0].x)),
            (float)(t->v[0].y + u * (t->v[1].y - t->v[0].y) + w * (t->v[2].y - t->v[0].y)),
            (float)(t->v[0].z + u * (t->v[1].z - t->v[0].z) + w * (t->v[2].z - t->v[0].z))};
        hs_vec3 o = {(float)hs_rng_range(&g, b.lo.x, b.hi.x),
                     (float)hs_rng_range(&g, b.lo.y, b.hi.y),
                     (float)hs_rng_range(&g, b.lo.z, b.hi.z)};
        hs_ray r = {o, {p.x - o.x, p.y - o.y, p.z - o.z}, 0.0f, INFINITY};
        if (i % 7 == 0) {
            r.dir.y = 0;
        } /* some axis-parallel components */
        rs.r[rs.n++] = r;
    }
    hs_camera cam;
    hs_err err;
    if (hs_camera_init(&cam, v, CAM_W, CAM_H, &err) == HS_OK)
        for (uint32_t y = 0; y < CAM_H; y++)
            for (uint32_t x = 0; x < CAM_W; x++) rs.r[rs.n++] = hs_camera_ray(&cam, x, y);
    for (int i = 0; i < rs.n; i++) hs_brute_intersect(h, &rs.r[i], &rs.ref[i]);
}

static int same_hit(const hs_hit *a, const hs_hit *b) {
    if (a->prim == b->prim) return a->prim == HS_NONE || a->t == b->t;
    if (a->prim == HS_NONE || b->prim == HS_NONE) return 0;
    return fabsf(a->t - b->t) <= 1e-6f * fmaxf(1.0f, fabsf(b->t));
}

/* Traces the ray set; returns the number of disagreements with brute force. */
static int check_hits(hs_kd_tree *t, const char *what, hs_counters *c) {
    int bad = 0;
    for (int i = 0; i < rs.n; i++) {
        hs_hit hit;
        hs_kd_intersect(t, &rs.r[i], &hit, c);
        if (!same_hit(&hit, &rs.ref[i])) {
            if (bad < 3)
                fprintf(stderr, "%s ray %d: tree prim %u t %.9g, brute prim %u t %.9g\n", what, i,
                        hit.prim, (double)hit.t, rs.ref[i].prim, (double)rs.ref[i].t);
            bad++;
        }
    }
    return bad;
}

static void run_scene(hs_scene *s) {
    hs_err err;
    CHECK_OK(hs_scene_validate(s, &err), &err);
    hs_hier *h;
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    const hs_view *v = hs_scene_find_view(s, "near");
    hs_view made;
    if (!v) {
        memset(&made, 0, sizeof made);
        hs_aabb b = h->bounds;
        double d = hs_maxf(hs_maxf(b.hi.x - b.lo.x, b.hi.y - b.lo.y), b.hi.z - b.lo.z);
        made.name = "made";
        made.target[0] = 0.5 * (b.lo.x + b.hi.x);
        made.target[1] = 0.5 * (b.lo.y + b.hi.y);
        made.target[2] = 0.5 * (b.lo.z + b.hi.z);
        for (int k = 0; k < 3; k++) made.eye[k] = made.target[k] + (k == 2 ? 1.5 : 0.7) * d;
        made.up[1] = 1;
        made.fov_y = 50;
        v = &made;
    }
    make_rays(h, v);
    for (int m = 0; m < HS_KD_NMETHODS; m++) {
        hs_kd_params p;
        hs_kd_params_default(&p, (hs_kd_method)m);
        const char *name = hs_kd_method_name((hs_kd_method)m);
        hs_counters c1, c2;
        memset(&c1, 0, sizeof c1);
        memset(&c2, 0, sizeof c2);
        hs_kd_tree *t1, *t2;
        CHECK_OK(hs_kd_build(h, &p, &c1, &t1, &err), &err);
        CHECK_OK(hs_kd_build(h, &p, &c2, &t2, &err), &err);
        CHECK_MSG(memcmp(&c1, &c2, sizeof c1) == 0, "%s: counters differ across runs", name);
        CHECK_MSG(hs_kd_validate(t1, m == HS_KD_SORT_CLIP, &err) == HS_OK, "%s: %s", name, err.msg);
        int bad = check_hits(t1, name, NULL);
        CHECK_MSG(bad == 0, "%s: %d of %d rays disagree with brute force", name, bad, rs.n);
        /* Threads: same counters and hits for 1 and 2 threads. */
        hs_counters a1, a2;
        memset(&a1, 0, sizeof a1);
        memset(&a2, 0, sizeof a2);
        hs_trace_stats s1, s2;
        CHECK_OK(hs_view_trace(TA(t1), v, 64, 48, 1, NULL, NULL, &a1, &s1, &err), &err);
        CHECK_OK(hs_view_trace(TA(t2), v, 64, 48, 2, NULL, NULL, &a2, &s2, &err), &err);
        CHECK_MSG(memcmp(&a1, &a2, sizeof a1) == 0 && s1.hits == s2.hits,
                  "%s: 1 vs 2 threads differ", name);
        /* Lazy: trace (expands what the rays reach), validate the built part,
         * hits agree; then expand all and compare with the eager tree. */
        p.lazy = 1;
        hs_kd_tree *tl;
        hs_counters cl;
        memset(&cl, 0, sizeof cl);
        CHECK_OK(hs_kd_build(h, &p, &cl, &tl, &err), &err);
        bad = check_hits(tl, name, &cl); /* expansion work counts */
        CHECK_MSG(bad == 0, "lazy %s: %d rays disagree", name, bad);
        CHECK_MSG(hs_kd_validate(tl, m == HS_KD_SORT_CLIP, &err) == HS_OK, "lazy %s: %s", name,
                  err.msg);
        CHECK_OK(hs_kd_expand_all(tl, &cl, &err), &err);
        CHECK_MSG(tl->nodes == t1->nodes && tl->refs == t1->refs && tl->leaves == t1->leaves &&
                      tl->unbuilt == 0,
                  "lazy %s expanded: %llu nodes %llu refs vs eager %llu %llu", name,
                  (unsigned long long)tl->nodes, (unsigned long long)tl->refs,
                  (unsigned long long)t1->nodes, (unsigned long long)t1->refs);
        CHECK_MSG(hs_counters_work(&cl) == hs_counters_work(&c1),
                  "lazy %s: work %llu vs eager %llu", name,
                  (unsigned long long)hs_counters_work(&cl),
                  (unsigned long long)hs_counters_work(&c1));
        printf("  %-9s n=%u nodes=%llu refs=%llu work=%llu rays=%d ok\n", name, h->ntris,
               (unsigned long long)t1->nodes, (unsigned long long)t1->refs,
               (unsigned long long)hs_counters_work(&c1), rs.n);
        hs_kd_free(tl);
        hs_kd_free(t1);
        hs_kd_free(t2);
    }
    hs_hier_free(h);
}

static void family(const char *f, uint64_t n) {
    hs_gen_params gp = {f, n, 7, 0, 0};
    hs_scene *s;
    hs_err err;
    if (hs_gen(&gp, &s, &err) != HS_OK) {
        fprintf(stderr, "%s: %s\n", f, err.msg);
        hs_test_failures++;
        return;
    }
    run_scene(s);
    hs_scene_free(s);
}

static void courtyard(void) { family("courtyard", 20000); }
static void conference(void) { family("conference", 20000); }
static void city(void) { family("city", 20000); }
static void forest(void) { family("forest", 20000); }
static void hard(void) { family("hard", 20000); }
static void random(void) { family("random", 5000); }

static void engine(void) {
    char path[512];
    snprintf(path, sizeof path, "%s/2CylinderEngine-glTF-Binary/2CylinderEngine.glb",
             HS_ASSIMP_GLTF2);
    hs_scene *s;
    hs_err err;
    CHECK_MSG(hs_gltf_load(path, &s, NULL, &err) == HS_OK,
              "%s: %s (install the Debian package assimp-testmodels)", path, err.msg);
    run_scene(s);
    hs_scene_free(s);
}

HS_TEST_MAIN(HS_CASE(courtyard), HS_CASE(conference), HS_CASE(city), HS_CASE(forest), HS_CASE(hard),
             HS_CASE(random), HS_CASE(engine))
