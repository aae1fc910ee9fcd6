/* tests/kd_sort_bench.c: timing program for the sort / sort-clip k-d
 * builders (not a test). Builds one tree over a generated scene and prints
 * one machine-readable line:
 *   kd_sort_bench method=sort scene=soup n=1000000 seconds=... mtris=...
 *     nodes=... leaves=... refs_per_prim=... depth=... csam=... hash=...
 * hash is an FNV-1a digest of the tree (kinds, planes, leaf references in
 * depth-first order): equal hashes from a counters-on and a counters-off
 * build show that counting does not change the tree.
 *
 * seconds is wall clock, user and sys the process' CPU time over the build
 * (wall clock is unreliable on a shared machine), faults the minor page
 * faults taken during the build.
 *
 * usage: kd_sort_bench [--method sort|sort-clip] [--scene soup|spheres|FAMILY]
 *                      [--n N] [--seed S] [--validate] [--counters]
 *                      [--no-faces] [--no-thin]
 * --no-faces turns the face candidates off (builders/sah_eval.h; before /
 * after figures in one binary). face_planes counts the inner nodes whose
 * plane lies strictly within 2^-19 of the voxel's extent from one of its
 * faces on the split axis, nested_face_planes those among them that lie in
 * the thin side of such a plane on the same axis (a slab of a slab).
 * cap_leaves counts the leaves at the depth cap (cap_share: their share of
 * the leaves). --no-thin turns the thin-slab rule off (sah_eval.h; both are
 * build options of builders/kd_build.h).
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <sys/resource.h>

#define PI 3.14159265358979323846
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "builders/kd_build.h"
#include "builders/kd_validate.h"
#include "builders/kdtree.h"
#include "scenes/hier.h"
#include "scenes/gen.h"
#include "scenes/scene.h"

static uint64_t fnv(uint64_t h, const void *p, size_t n) {
    const unsigned char *c = p;
    for (size_t i = 0; i < n; i++) h = (h ^ c[i]) * 1099511628211ull;
    return h;
}

static uint64_t tree_hash(const hs_kd_node *n, uint64_t h) {
    for (;;) {
        h = fnv(h, &n->kind, sizeof n->kind);
        if (n->kind == HS_KD_LEAF) {
            h = fnv(h, &n->u.count, sizeof n->u.count);
            return fnv(h, n->p.refs, n->u.count * sizeof(uint32_t));
        }
        if (n->kind == HS_KD_UNBUILT) return h;
        h = fnv(h, &n->u.split, sizeof n->u.split);
        h = tree_hash(&n->p.child[0], h);
        n = &n->p.child[1];
    }
}

static double csam(const hs_kd_node *n, hs_aabb vox, const hs_sah *s) {
    if (n->kind == HS_KD_LEAF) return hs_sah_leaf(s, n->u.count);
    hs_aabb l = vox, r = vox;
    float p = n->u.split;
    if (n->kind == 0) {
        l.hi.x = p;
        r.lo.x = p;
    } else if (n->kind == 1) {
        l.hi.y = p;
        r.lo.y = p;
    } else {
        l.hi.z = p;
        r.lo.z = p;
    }
    double A = hs_aabb_area(vox);
    double pl = A > 0 ? hs_aabb_area(l) / A : 0.5, pr = A > 0 ? hs_aabb_area(r) / A : 0.5;
    return s->c_i + pl * csam(&n->p.child[0], l, s) + pr * csam(&n->p.child[1], r, s);
}

/* Face planes (see the top); thin: the node is the thin side of a face
 * plane on axis thin_axis. */
static void face_planes(const hs_kd_node *n, hs_aabb vox, int thin_axis, unsigned long long *fp,
                        unsigned long long *nested) {
    while (n->kind < 3) {
        int a = (int)n->kind;
        float lo = hs_vget(vox.lo, a), hi = hs_vget(vox.hi, a), sp = n->u.split;
        float band = (hi - lo) * 0x1p-19f;
        int below = sp > lo && sp - lo < band, above = sp < hi && hi - sp < band;
        if (below || above) {
            ++*fp;
            if (thin_axis == a) ++*nested;
        }
        hs_aabb l = vox, r = vox;
        if (a == 0) {
            l.hi.x = sp;
            r.lo.x = sp;
        } else if (a == 1) {
            l.hi.y = sp;
            r.lo.y = sp;
        } else {
            l.hi.z = sp;
            r.lo.z = sp;
        }
        face_planes(&n->p.child[0], l, below ? a : -1, fp, nested);
        n = &n->p.child[1];
        vox = r;
        thin_axis = above ? a : -1;
    }
}

/* Leaves at depth >= cap below n (at depth d). */
static unsigned long long cap_leaves(const hs_kd_node *n, unsigned d, unsigned cap) {
    unsigned long long k = 0;
    while (n->kind < 3) {
        k += cap_leaves(&n->p.child[0], d + 1, cap);
        n = &n->p.child[1];
        d++;
    }
    return k + (n->kind == HS_KD_LEAF && d >= cap);
}

/* soup: n random triangles of edge ~ 2 / cbrt(n) in the unit cube.
 * spheres: n / 800 tessellated spheres (20 x 20 x 2 triangles, shared
 * vertices) of random radius at random places. Any other name: the hs_gen
 * family of that name (scenes/gen.h). */
static hs_scene *make_scene(const char *kind, uint32_t n, uint64_t seed) {
    if (strcmp(kind, "soup") && strcmp(kind, "spheres")) {
        hs_gen_params gp = {kind, n, seed, 0, 0};
        hs_scene *g = NULL;
        hs_err e;
        if (hs_gen(&gp, &g, &e) != HS_OK) {
            fprintf(stderr, "%s\n", e.msg);
            exit(2);
        }
        return g;
    }
    hs_rng r;
    hs_rng_seed(&r, seed);
    hs_scene *s = hs_scene_new();
    uint32_t root = hs_scene_add_node(s, "root", NULL, HS_NONE);
    if (strcmp(kind, "soup") == 0) {
        float *pos = hs_xmalloc((size_t)n * 9 * sizeof(float));
        uint32_t *idx = hs_xmalloc((size_t)n * 3 * sizeof(uint32_t));
        double size = 2.0 / cbrt((double)n);
        for (uint32_t i = 0; i < n; i++) {
            double c[3] = {hs_rng_unit(&r), hs_rng_unit(&r), hs_rng_unit(&r)};
            for (int k = 0; k < 9; k++)
                pos[9 * (size_t)i + k] = (float)(c[k % 3] + hs_rng_range(&r, -size, size) / 2);
            for (int k = 0; k < 3; k++) idx[3 * (size_t)i + k] = 3 * i + (uint32_t)k;
        }
        uint32_t m = hs_scene_add_mesh(s, "soup", 3 * n, pos, n, idx);
        hs_scene_add_child(s, root, hs_scene_add_node(s, "soup", NULL, m));
    } else {
        const int U = 20, V = 20; /* 800 triangles per sphere */
        uint32_t nv = (uint32_t)((U + 1) * (V + 1)), nt = (uint32_t)(2 * U * V);
        uint32_t k = n / nt ? n / nt : 1;
        double rad = 0.6 / cbrt((double)k);
        for (uint32_t q = 0; q < k; q++) {
            float *pos = hs_xmalloc(nv * 3 * sizeof(float));
            uint32_t *idx = hs_xmalloc(nt * 3 * sizeof(uint32_t));
            double c[3] = {hs_rng_unit(&r), hs_rng_unit(&r), hs_rng_unit(&r)};
            double rr = rad * (0.3 + hs_rng_unit(&r));
            for (int i = 0; i <= U; i++)
                for (int j = 0; j <= V; j++) {
                    double th = PI * i / U, ph = 2 * PI * j / V;
                    float *p = pos + 3 * (i * (V + 1) + j);
                    p[0] = (float)(c[0] + rr * sin(th) * cos(ph));
                    p[1] = (float)(c[1] + rr * sin(th) * sin(ph));
                    p[2] = (float)(c[2] + rr * cos(th));
                }
            uint32_t t = 0;
            for (int i = 0; i < U; i++)
                for (int j = 0; j < V; j++) {
                    uint32_t a = (uint32_t)(i * (V + 1) + j), b = a + 1, cc = a + (uint32_t)(V + 1),
                             d = cc + 1;
                    uint32_t tri2[6] = {a, cc, b, b, cc, d};
                    memcpy(idx + 3 * t, tri2, sizeof tri2);
                    t += 2;
                }
            uint32_t m = hs_scene_add_mesh(s, "sphere", nv, pos, nt, idx);
            hs_scene_add_child(s, root, hs_scene_add_node(s, NULL, NULL, m));
        }
    }
    hs_scene_add_root(s, root);
    return s;
}

int main(int argc, char **argv) {
    const char *method = "sort", *scene = "soup";
    uint32_t n = 1000000;
    uint64_t seed = 1;
    int validate = 0, counters = 0;
    hs_kd_opts opts;
    hs__kd_opts_default(&opts);
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--method") && i + 1 < argc)
            method = argv[++i];
        else if (!strcmp(argv[i], "--scene") && i + 1 < argc)
            scene = argv[++i];
        else if (!strcmp(argv[i], "--n") && i + 1 < argc)
            n = (uint32_t)strtoul(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "--seed") && i + 1 < argc)
            seed = strtoull(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "--validate"))
            validate = 1;
        else if (!strcmp(argv[i], "--counters"))
            counters = 1;
        else if (!strcmp(argv[i], "--no-faces"))
            opts.faces = 0;
        else if (!strcmp(argv[i], "--no-thin"))
            opts.thin = 0;
        else {
            fprintf(stderr,
                    "usage: %s [--method sort|sort-clip] [--scene soup|spheres|FAMILY] [--n N] "
                    "[--seed S] [--validate] [--counters] [--no-faces] [--no-thin]\n",
                    argv[0]);
            return 2;
        }
    }
    hs_kd_params p;
    hs_kd_method m;
    if (!hs_kd_method_parse(method, &m) || (m != HS_KD_SORT && m != HS_KD_SORT_CLIP)) {
        fprintf(stderr, "unknown method %s\n", method);
        return 2;
    }
    hs_kd_params_default(&p, m);
    hs_scene *s = make_scene(scene, n, seed);
    hs_err err;
    hs_hier *h = NULL;
    if (hs_scene_validate(s, &err) != HS_OK || hs_hier_from_scene(s, NULL, &h, &err) != HS_OK) {
        fprintf(stderr, "%s\n", err.msg);
        return 1;
    }
    hs_scene_free(s);
    hs_counters c;
    memset(&c, 0, sizeof c);
    hs_kd_tree *t = NULL;
    struct rusage r0, r1;
    getrusage(RUSAGE_SELF, &r0);
    double t0 = hs_now();
    if (hs__kd_build_opts(h, &p, &opts, NULL, counters ? &c : NULL, &t, &err) != HS_OK) {
        fprintf(stderr, "build: %s\n", err.msg);
        return 1;
    }
    double sec = hs_now() - t0;
    getrusage(RUSAGE_SELF, &r1);
    double usr = (r1.ru_utime.tv_sec - r0.ru_utime.tv_sec) +
                 1e-6 * (r1.ru_utime.tv_usec - r0.ru_utime.tv_usec);
    double sys = (r1.ru_stime.tv_sec - r0.ru_stime.tv_sec) +
                 1e-6 * (r1.ru_stime.tv_usec - r0.ru_stime.tv_usec);
    long faults = r1.ru_minflt - r0.ru_minflt;
    double vsec = 0;
    int vok = 1;
    if (validate) {
        double v0 = hs_now();
        vok = hs_kd_validate(t, m == HS_KD_SORT_CLIP, &err) == HS_OK;
        vsec = hs_now() - v0;
        if (!vok) fprintf(stderr, "validate: %s\n", err.msg);
    }
    printf("kd_sort_bench method=%s scene=%s n=%u counters_compiled=%d seconds=%.3f mtris=%.3f "
           "user=%.3f sys=%.3f faults=%ld nodes=%llu leaves=%llu refs_per_prim=%.3f depth=%llu "
           "csam=%.4f hash=%016llx",
           method, scene, h->ntris, HS_ENABLE_COUNTERS, sec, h->ntris / sec / 1e6, usr, sys, faults,
           (unsigned long long)t->nodes, (unsigned long long)t->leaves,
           h->ntris ? (double)t->refs / h->ntris : 0.0, (unsigned long long)t->depth_max,
           csam(t->root, t->bounds, &p.sah),
           (unsigned long long)tree_hash(t->root, 1469598103934665603ull));
    unsigned long long fp = 0, nested = 0;
    face_planes(t->root, t->bounds, -1, &fp, &nested);
    printf(" faces=%d face_planes=%llu nested_face_planes=%llu", opts.faces, fp, nested);
    unsigned long long cl = cap_leaves(t->root, 0, t->params.max_depth);
    printf(" thin=%d cap_leaves=%llu cap_share=%.4f", opts.thin, cl,
           t->leaves ? (double)cl / (double)t->leaves : 0.0);
    if (validate) printf(" validate=%s validate_seconds=%.3f", vok ? "ok" : "FAIL", vsec);
    if (counters) {
        printf(" counters=");
        hs_counters_json(&c, stdout);
    }
    printf("\n");
    hs_kd_free(t);
    hs_hier_free(h);
    return vok ? 0 : 1;
}
