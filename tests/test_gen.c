/* tests/test_gen.c: the generated scene families (scenes/gen.h) and the
 * GeographicLib adapter (scenes/geo.h).
 *
 * Every family is generated at small sizes (10^4 - 10^5 triangles) and
 * checked for: exact triangle counts, determinism (a hash of all world-space
 * triangles), validity of the scene and of its input hierarchy, and its own
 * structural promise (F_I, depth, degeneracies, overlap, ...). The occluded
 * box is checked to be sealed and out of every view with the same camera
 * rays the tracer shoots; the view design of courtyard and conference is
 * checked against the visible fractions it was made for. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <unistd.h>

#include "builders/kd_trace.h"
#include "builders/kdtree.h"
#include "check.h"
#include "kd_as_accel.h"
#include "testutil.h"
#include "scenes/gen.h"
#include "scenes/geo.h"
#include "scenes/gltf.h"
#include "scenes/hier.h"

/* ==== helpers ========================================================= */

static hs_scene *gen(const char *family, uint64_t n, uint64_t seed, uint64_t occ, int ecef) {
    hs_gen_params p = {family, n, seed, occ, ecef};
    hs_scene *s = NULL;
    hs_err err;
    if (hs_gen(&p, &s, &err) != HS_OK) {
        fprintf(stderr, "hs_gen(%s, n=%llu, occluded=%llu): %s\n", family, (unsigned long long)n,
                (unsigned long long)occ, err.msg);
        exit(1);
    }
    return s;
}

static hs_hier *hier(const hs_scene *s) {
    hs_hier *h = NULL;
    hs_err err;
    if (hs_hier_from_scene(s, NULL, &h, &err) != HS_OK) {
        fprintf(stderr, "hs_hier_from_scene(%s): %s\n", s->family, err.msg);
        exit(1);
    }
    return h;
}

/* Hash of the first ntris world-space triangles (bit patterns). */
static uint64_t tri_hash(const hs_hier *h, uint32_t ntris) {
    return tu_fnv(1469598103934665603ull, h->tris, sizeof(hs_tri) * (size_t)ntris);
}

static const char *const *fams(void) { return hs_gen_families(); }

/* The small size each family is tested at (its minimum may be larger). */
static uint64_t small_n(const char *f, int which) {
    uint64_t a = which ? 37017 : 12003;
    uint64_t m = hs_gen_min_n(f);
    return a < m ? m : a;
}

/* ==== family table, parameters and bad input ========================== */

static void families_listed(void) {
    const char *const *f = fams();
    const char *want[] = {"courtyard", "conference", "city",    "forest", "soup", "random",
                          "chain",     "wide",       "overlap", "hard",   "anim"};
    size_t k = 0;
    for (; f[k]; k++) {
        CHECK(k < 11);
        CHECK_MSG(strcmp(f[k], want[k]) == 0, "family %zu is %s", k, f[k]);
        CHECK(hs_gen_family_help(f[k]) != NULL && strlen(hs_gen_family_help(f[k])) > 10);
        CHECK(hs_gen_min_n(f[k]) >= 1);
        CHECK(hs_gen_default_n(f[k]) >= hs_gen_min_n(f[k]));
    }
    CHECK_EQ_U(k, 11);
    CHECK_EQ_U(hs_gen_default_n("courtyard"), 500000);
    CHECK_EQ_U(hs_gen_default_n("conference"), 500000);
    CHECK(hs_gen_family_help("nope") == NULL);
    CHECK_EQ_U(hs_gen_default_n("nope"), 0);
}

static void bad_input(void) {
    hs_scene *s = (hs_scene *)1;
    hs_err err;
    hs_gen_params p = {"castle", 1000, 1, 0, 0};
    CHECK(hs_gen(&p, &s, &err) == HS_ERR_INPUT);
    CHECK(s == NULL);
    CHECK_MSG(strstr(err.msg, "unknown") && strstr(err.msg, "castle") &&
                  strstr(err.msg, "courtyard"),
              "message: %s", err.msg);
    p.family = NULL;
    CHECK(hs_gen(&p, &s, &err) == HS_ERR_INPUT);
    CHECK(hs_gen(NULL, &s, &err) == HS_ERR_INPUT);
    p.family = "courtyard";
    p.n = 100; /* below the minimum */
    CHECK(hs_gen(&p, &s, &err) == HS_ERR_INPUT);
    CHECK_MSG(strstr(err.msg, "range") && strstr(err.msg, "5000"), "message: %s", err.msg);
    p.n = HS_GEN_MAX_N + 1;
    CHECK(hs_gen(&p, &s, &err) == HS_ERR_INPUT);
    p.family = "wide";
    p.n = 1;
    CHECK(hs_gen(&p, &s, &err) == HS_ERR_INPUT);
    p.n = 1000;
    p.occluded = 5; /* smaller than the sealing box */
    CHECK(hs_gen(&p, &s, &err) == HS_ERR_INPUT);
    CHECK_MSG(strstr(err.msg, "occluded"), "message: %s", err.msg);
    p.occluded = 0;
    p.ecef = 1; /* only the city has an Earth-centred variant */
    CHECK(hs_gen(&p, &s, &err) == HS_ERR_INPUT);
    CHECK_MSG(strstr(err.msg, "ecef"), "message: %s", err.msg);
    CHECK(s == NULL);
}

/* ==== counts, determinism, validity ==================================== */

static void counts_exact(void) {
    for (const char *const *f = fams(); *f; f++)
        for (int w = 0; w < 2; w++) {
            uint64_t n = small_n(*f, w);
            hs_scene *s = gen(*f, n, 7, 0, 0);
            hs_scene_stats ss;
            hs_scene_stats_get(s, &ss);
            CHECK_MSG(ss.triangles == n, "%s: %llu triangles for n = %llu", *f,
                      (unsigned long long)ss.triangles, (unsigned long long)n);
            CHECK_EQ_U(s->requested_n, n);
            CHECK_EQ_U(s->seed, 7);
            CHECK_EQ_U(s->occluded_tris, 0);
            CHECK(s->family && strcmp(s->family, *f) == 0);
            hs_hier *h = hier(s);
            CHECK_EQ_U(h->ntris, n);
            hs_hier_free(h);
            hs_scene_free(s);
        }
    /* The smallest sizes each family accepts, and odd ones, with and
     * without the smallest occluded box. */
    for (const char *const *f = fams(); *f; f++) {
        uint64_t m = hs_gen_min_n(*f), ns[3] = {m, m + 1, 2 * m + 3};
        for (int k = 0; k < 3; k++)
            for (uint64_t occ = 0; occ <= HS_GEN_OCCLUDED_MIN; occ += HS_GEN_OCCLUDED_MIN) {
                hs_scene *s = gen(*f, ns[k], (uint64_t)k, occ, 0);
                hs_scene_stats ss;
                hs_scene_stats_get(s, &ss);
                CHECK_MSG(ss.triangles == ns[k] + occ, "%s: %llu triangles for n = %llu + %llu", *f,
                          (unsigned long long)ss.triangles, (unsigned long long)ns[k],
                          (unsigned long long)occ);
                hs_scene_free(s);
            }
    }
    /* n = 0 means the family's default. */
    hs_scene *s = gen("overlap", 0, 1, 0, 0);
    CHECK_EQ_U(s->requested_n, hs_gen_default_n("overlap"));
    hs_scene_stats ss;
    hs_scene_stats_get(s, &ss);
    CHECK_EQ_U(ss.triangles, hs_gen_default_n("overlap"));
    hs_scene_free(s);
}

static void deterministic(void) {
    for (const char *const *f = fams(); *f; f++) {
        uint64_t n = small_n(*f, 0);
        hs_scene *a = gen(*f, n, 42, 0, 0), *b = gen(*f, n, 42, 0, 0), *c = gen(*f, n, 43, 0, 0);
        hs_hier *ha = hier(a), *hb = hier(b), *hc = hier(c);
        CHECK_EQ_U(ha->ntris, hb->ntris);
        CHECK_EQ_U(ha->nnodes, hb->nnodes);
        CHECK_MSG(tri_hash(ha, ha->ntris) == tri_hash(hb, hb->ntris), "%s differs between runs",
                  *f);
        CHECK_EQ_U(a->nnodes, b->nnodes);
        CHECK_EQ_U(a->nviews, b->nviews);
        for (uint32_t v = 0; v < a->nviews; v++)
            CHECK(memcmp(a->views[v].eye, b->views[v].eye, sizeof a->views[v].eye) == 0);
        /* Another seed gives another scene. */
        CHECK_MSG(tri_hash(ha, ha->ntris) != tri_hash(hc, hc->ntris), "%s ignores the seed", *f);
        hs_hier_free(ha);
        hs_hier_free(hb);
        hs_hier_free(hc);
        hs_scene_free(a);
        hs_scene_free(b);
        hs_scene_free(c);
    }
}

/* The same scene bytes from every compiler and build type: each family's
 * world triangles at a small size, seed 42, with 1500 occluded triangles,
 * hash to values pinned from a gcc Release build (the generators draw one
 * random number per statement: C leaves the order of function arguments
 * unspecified, and gcc and clang once made different courtyard and hard
 * scenes from the same seed). */
static void pinned(void) {
    static const struct {
        const char *f;
        uint64_t h;
    } want[] = {{"courtyard", 0xa3dbbd86b039ef5dull}, {"conference", 0x39addb1a1182213aull},
                {"city", 0x1adcfd0a7c9eab74ull},      {"forest", 0xe6f3c1965b026a15ull},
                {"soup", 0x11b416094069c964ull},      {"random", 0x72f26f9ef1f0845eull},
                {"chain", 0x90b94184b2d8977full},     {"wide", 0x4e7b832a294291c8ull},
                {"overlap", 0xe22f6f30b5ed81a3ull},   {"hard", 0x3bf3c870504f2e6dull},
                {"anim", 0x7e3eb811e954a666ull}};
    enum { NF = sizeof want / sizeof want[0] };
    uint64_t got[NF];
    for (size_t i = 0; i < NF; i++) {
        hs_scene *s = gen(want[i].f, small_n(want[i].f, 0), 42, 1500, 0);
        hs_hier *h = hier(s);
        got[i] = tri_hash(h, h->ntris);
        printf("{\"%s\", 0x%016llxull},\n", want[i].f, (unsigned long long)got[i]);
        hs_hier_free(h);
        hs_scene_free(s);
    }
    for (size_t i = 0; i < NF; i++)
        CHECK_MSG(got[i] == want[i].h, "%s: scene hash 0x%016llx, pinned 0x%016llx", want[i].f,
                  (unsigned long long)got[i], (unsigned long long)want[i].h);
}

static void all_valid(void) {
    for (const char *const *f = fams(); *f; f++)
        for (int ecef = 0; ecef <= (strcmp(*f, "city") == 0); ecef++) {
            hs_scene *s = gen(*f, small_n(*f, 1), 3, 0, ecef);
            hs_err err;
            CHECK_OK(hs_scene_validate(s, &err), &err);
            hs_hier *h = hier(s);
            CHECK_OK(hs_hier_validate(h, &err), &err);
            for (uint32_t i = 0; i < h->ntris; i++)
                for (int v = 0; v < 3; v++)
                    CHECK_MSG(isfinite(h->tris[i].v[v].x) && isfinite(h->tris[i].v[v].y) &&
                                  isfinite(h->tris[i].v[v].z),
                              "%s triangle %u", *f, i);
            /* Both views exist and make cameras the tracer accepts. */
            const char *vn[2] = {"near", "far"};
            for (int k = 0; k < 2; k++) {
                const hs_view *v = hs_scene_find_view(s, vn[k]);
                CHECK_MSG(v != NULL, "%s has no %s view", *f, vn[k]);
                hs_camera cam;
                CHECK_OK(hs_camera_init(&cam, v, 64, 48, &err), &err);
            }
            /* Names: the root is named; no name is empty. */
            CHECK(s->nroots == 1 && s->nodes[s->roots[0]].name != NULL);
            for (uint32_t i = 0; i < s->nnodes; i++)
                CHECK(!s->nodes[i].name || s->nodes[i].name[0]);
            hs_hier_free(h);
            hs_scene_free(s);
        }
}

/* Every family's views look at its geometry: a good share of the rays of
 * each view hit something (k-d tree, 128 x 96). */
static void views_see_geometry(void) {
    for (const char *const *f = fams(); *f; f++) {
        hs_scene *s = gen(*f, small_n(*f, 0), 5, 0, 0);
        hs_hier *h = hier(s);
        hs_kd_tree *t = NULL;
        hs_err err;
        CHECK_OK(hs_kd_build(h, NULL, NULL, &t, &err), &err);
        for (uint32_t v = 0; v < s->nviews; v++) {
            hs_trace_stats ts;
            CHECK_OK(hs_view_trace(TA(t), &s->views[v], 128, 96, 1, NULL, NULL, NULL, &ts, &err),
                     &err);
            CHECK_MSG(ts.hits * 10 >= ts.rays, "%s view %s: %llu of %llu rays hit", *f,
                      s->views[v].name, (unsigned long long)ts.hits, (unsigned long long)ts.rays);
        }
        hs_kd_free(t);
        hs_hier_free(h);
        hs_scene_free(s);
    }
}

/* ==== structure of each family ========================================= */

/* F_I does not grow with n (except in soup and wide, where F_I = n by
 * design): meshes and groups are bounded, so Observation 2's O(n) bound
 * applies across a family's sizes. */
static void fanout_bounded(void) {
    for (const char *const *f = fams(); *f; f++) {
        if (!strcmp(*f, "soup") || !strcmp(*f, "wide")) continue;
        uint32_t fi[2];
        for (int k = 0; k < 2; k++) {
            hs_scene *s = gen(*f, k ? 1000000 : 100000, 2, 0, 0);
            hs_hier *h = hier(s);
            fi[k] = h->fanout_max;
            hs_hier_free(h);
            hs_scene_free(s);
        }
        CHECK_MSG(fi[1] <= 4096 && fi[1] <= 2 * fi[0], "%s: F_I %u at 1e5, %u at 1e6", *f, fi[0],
                  fi[1]);
    }
}

static void courtyard_structure(void) {
    hs_scene *s = gen("courtyard", 100000, 1, 0, 0);
    hs_hier *h = hier(s);
    /* The paper's scene graph has leaf fanouts in the thousands. */
    CHECK_MSG(h->fanout_max >= 1000 && h->fanout_max < 10000, "F_I = %u", h->fanout_max);
    uint32_t big = 0, leaves = 0;
    for (uint32_t i = 0; i < h->nnodes; i++)
        if (h->nodes[i].kind == HS_HNODE_MESH) {
            leaves++;
            if (h->nodes[i].ndirect >= 1000) big++;
        }
    CHECK_MSG(big * 10 >= leaves, "%u of %u mesh leaves have >= 1000 triangles", big, leaves);
    /* courtyard -> court -> placement -> building type -> mesh node -> mesh. */
    CHECK_EQ_U(h->depth_max, 5);
    /* Building instances share their subtrees: few meshes, many instances. */
    hs_scene_stats ss;
    hs_scene_stats_get(s, &ss);
    CHECK(ss.meshes < 40 && ss.instances > 5 * ss.meshes);
    CHECK(ss.mesh_triangles * 4 < ss.triangles);
    int named = 0;
    for (uint32_t i = 0; i < s->nnodes; i++)
        if (s->nodes[i].name && strcmp(s->nodes[i].name, "court1/building7") == 0) named = 1;
    CHECK(named);
    hs_hier_free(h);
    hs_scene_free(s);
}

static void wide_fanout(void) {
    for (int k = 0; k < 2; k++) {
        uint64_t n = k ? 30011 : 10000;
        hs_scene *s = gen("wide", n, 1, 0, 0);
        hs_hier *h = hier(s);
        CHECK_EQ_U(h->fanout_max, n);
        CHECK_EQ_U(hs_hier_fanout(h, 0), n);
        hs_hier_free(h);
        hs_scene_free(s);
    }
}

static void chain_depth(void) {
    hs_scene *s = gen("chain", 40000, 1, 0, 0);
    hs_hier *h = hier(s);
    hs_scene_stats ss;
    hs_scene_stats_get(s, &ss);
    /* Chains are 20-100 nodes long above every mesh. */
    /* chain -> row -> 20..100 chain nodes -> mesh node -> mesh. */
    CHECK_MSG(h->depth_max >= 20 + 3 && h->depth_max <= 100 + 3, "depth %u", h->depth_max);
    CHECK(ss.depth >= 22);
    uint32_t meshes = 0, longest = 0;
    for (uint32_t i = 0; i < h->nnodes; i++) {
        const hs_hnode *n = &h->nodes[i];
        if (n->kind != HS_HNODE_MESH) continue;
        meshes++;
        CHECK_MSG(n->depth >= 23, "mesh node %u at depth %u", i, n->depth);
        if (n->depth > longest) longest = n->depth;
        /* Walk up: every ancestor below the row has fanout 1. */
        for (uint32_t p = n->parent; h->nodes[p].depth > 1; p = h->nodes[p].parent)
            CHECK_EQ_U(hs_hier_fanout(h, p), 1);
    }
    CHECK(meshes >= 10);
    CHECK(longest >= 60);
    hs_hier_free(h);
    hs_scene_free(s);
}

static void soup_and_random(void) {
    hs_scene *s = gen("soup", 20000, 1, 0, 0);
    hs_hier *h = hier(s);
    CHECK_EQ_U(s->nnodes, 1);
    CHECK_EQ_U(s->nmeshes, 1);
    CHECK_EQ_U(h->nnodes, 2); /* the root and its mesh: no hierarchy */
    CHECK_EQ_U(h->fanout_max, 20000);
    hs_hier_free(h);
    hs_scene_free(s);

    /* random: every mesh's box covers most of the scene (a bad sort). */
    s = gen("random", 30000, 1, 0, 0);
    h = hier(s);
    double all = hs_aabb_area(h->bounds), sum = 0;
    uint32_t cnt = 0;
    for (uint32_t i = 0; i < h->nnodes; i++)
        if (h->nodes[i].kind == HS_HNODE_MESH) {
            sum += hs_aabb_area(h->nodes[i].box) / all;
            cnt++;
        }
    CHECK(cnt >= 100);
    CHECK_MSG(sum / cnt > 0.7, "mean mesh box area is %.2f of the scene's", sum / cnt);
    CHECK(h->depth_max >= 4);
    hs_hier_free(h);
    hs_scene_free(s);
}

/* overlap: sibling boxes overlap heavily (pairwise intersection area). */
static void overlap_siblings(void) {
    hs_scene *s = gen("overlap", 50000, 1, 0, 0);
    hs_hier *h = hier(s);
    double sum = 0;
    uint32_t pairs = 0;
    for (uint32_t i = 0; i < h->nnodes; i++) {
        const hs_hnode *n = &h->nodes[i];
        for (uint32_t a = 0; a < n->nchildren; a++)
            for (uint32_t b = a + 1; b < n->nchildren; b++) {
                hs_aabb x = h->nodes[n->child_first + a].box, y = h->nodes[n->child_first + b].box;
                double m = fmin(hs_aabb_area(x), hs_aabb_area(y));
                sum += hs_aabb_area(hs_aabb_intersect(x, y)) / m;
                pairs++;
            }
    }
    CHECK(pairs >= 50);
    CHECK_MSG(sum / pairs > 0.8, "mean sibling overlap %.2f", sum / pairs);
    hs_hier_free(h);
    hs_scene_free(s);
}

static int tri_cmp(const void *a, const void *b) { return memcmp(a, b, sizeof(hs_tri)); }

static void hard_numerics(void) {
    hs_scene *s = gen("hard", 40000, 1, 0, 0);
    hs_hier *h = hier(s);
    CHECK_MSG(h->degenerate > 1000, "%u degenerate", h->degenerate);
    uint32_t floor0 = 0, huge = 0, slivers = 0;
    for (uint32_t i = 0; i < h->ntris; i++) {
        const hs_tri *t = &h->tris[i];
        int flat = 1;
        for (int v = 0; v < 3; v++) {
            CHECK(isfinite(t->v[v].x) && isfinite(t->v[v].y) && isfinite(t->v[v].z));
            if (t->v[v].y != 0.0f) flat = 0;
            if (fabsf(t->v[v].x) >= 1e6f || fabsf(t->v[v].y) >= 1e6f || fabsf(t->v[v].z) >= 1e6f)
                huge++;
        }
        floor0 += flat;
        /* Sliver: nonzero area, height / longest edge below 1e-5. */
        double e[3][3];
        for (int k = 0; k < 3; k++) {
            const hs_vec3 *p = &t->v[k], *q = &t->v[(k + 1) % 3];
            e[k][0] = (double)q->x - p->x;
            e[k][1] = (double)q->y - p->y;
            e[k][2] = (double)q->z - p->z;
        }
        double cx = e[0][1] * e[1][2] - e[0][2] * e[1][1],
               cy = e[0][2] * e[1][0] - e[0][0] * e[1][2],
               cz = e[0][0] * e[1][1] - e[0][1] * e[1][0];
        double area2 = sqrt(cx * cx + cy * cy + cz * cz), lmax = 0;
        for (int k = 0; k < 3; k++)
            lmax = fmax(lmax, sqrt(e[k][0] * e[k][0] + e[k][1] * e[k][1] + e[k][2] * e[k][2]));
        if (area2 > 0 && lmax > 0 && area2 / (lmax * lmax) < 1e-5) slivers++;
    }
    CHECK_MSG(floor0 >= 40000 / 5, "%u triangles in y = 0", floor0);
    CHECK(huge > 100);
    CHECK_MSG(slivers > 1000, "%u slivers", slivers);
    /* Coincident duplicates. */
    hs_tri *c = hs_xmalloc(sizeof(hs_tri) * h->ntris);
    memcpy(c, h->tris, sizeof(hs_tri) * h->ntris);
    qsort(c, h->ntris, sizeof(hs_tri), tri_cmp);
    uint32_t dup = 0;
    for (uint32_t i = 1; i < h->ntris; i++)
        if (memcmp(&c[i], &c[i - 1], sizeof(hs_tri)) == 0 && !hs_tri_degenerate(&c[i])) dup++;
    hs_free(c);
    CHECK_MSG(dup > 1000, "%u duplicates", dup);
    /* Fans: some vertex of a mesh is shared by >= 512 triangles. */
    uint32_t best = 0;
    for (uint32_t m = 0; m < s->nmeshes; m++) {
        const hs_mesh *me = &s->meshes[m];
        uint32_t *deg = hs_xcalloc(me->nverts ? me->nverts : 1, sizeof(uint32_t));
        for (uint64_t k = 0; k < 3ull * me->ntris; k++)
            if (++deg[me->idx[k]] > best) best = deg[me->idx[k]];
        hs_free(deg);
    }
    CHECK_MSG(best >= 512, "largest fan %u", best);
    hs_hier_free(h);
    hs_scene_free(s);
}

/* ==== occluded geometry ================================================ */

/* The occluded subtree comes last in the hierarchy (the root's last
 * child), so the first n triangles are the scene without it; the first 12
 * after them are the sealing box. */
static void occluded_family(const char *f, uint64_t n, uint64_t M, int ecef) {
    /* Full resolution for the two families whose views are designed. */
    uint32_t W = 512, H = 384;
    if (strcmp(f, "courtyard") == 0 || strcmp(f, "conference") == 0) {
        W = 1024;
        H = 768;
    }
    hs_scene *a = gen(f, n, 9, 0, ecef), *b = gen(f, n, 9, M, ecef);
    hs_scene_stats sa, sb;
    hs_scene_stats_get(a, &sa);
    hs_scene_stats_get(b, &sb);
    CHECK_EQ_U(sb.triangles, sa.triangles + M);
    CHECK_EQ_U(b->occluded_tris, M);
    CHECK_EQ_U(b->requested_n, n);
    /* Views identical. */
    CHECK_EQ_U(a->nviews, b->nviews);
    for (uint32_t v = 0; v < a->nviews; v++) {
        CHECK(strcmp(a->views[v].name, b->views[v].name) == 0);
        CHECK(memcmp(a->views[v].eye, b->views[v].eye, 3 * sizeof(double)) == 0);
        CHECK(memcmp(a->views[v].target, b->views[v].target, 3 * sizeof(double)) == 0);
        CHECK(memcmp(a->views[v].up, b->views[v].up, 3 * sizeof(double)) == 0);
        CHECK(a->views[v].fov_y == b->views[v].fov_y);
    }
    hs_hier *ha = hier(a), *hb = hier(b);
    CHECK_EQ_U(hb->ntris, ha->ntris + M);
    CHECK_MSG(memcmp(ha->tris, hb->tris, sizeof(hs_tri) * ha->ntris) == 0,
              "%s: the scene changed with --occluded", f);
    /* Sealed: every occluded triangle strictly inside the box's bounds. */
    const hs_tri *box = &hb->tris[ha->ntris];
    hs_aabb bb = hs_aabb_empty();
    for (int k = 0; k < 12; k++) bb = hs_aabb_union(bb, hs_tri_bounds(&box[k]));
    for (uint64_t i = ha->ntris + 12; i < hb->ntris; i++) {
        hs_aabb t = hs_tri_bounds(&hb->tris[i]);
        CHECK_MSG(t.lo.x > bb.lo.x && t.lo.y > bb.lo.y && t.lo.z > bb.lo.z && t.hi.x < bb.hi.x &&
                      t.hi.y < bb.hi.y && t.hi.z < bb.hi.z,
                  "%s: occluded triangle %llu outside its box", f, (unsigned long long)i);
    }
    /* The box is out of every view: no primary ray meets any of its 12
     * triangles (and so none meets what is inside). */
    hs_err err;
    for (uint32_t v = 0; v < b->nviews; v++) {
        hs_camera cam;
        CHECK_OK(hs_camera_init(&cam, &b->views[v], W, H, &err), &err);
        uint64_t hits = 0;
        for (uint32_t y = 0; y < H; y++)
            for (uint32_t x = 0; x < W; x++) {
                hs_ray r = hs_camera_ray(&cam, x, y);
                hs_ray_pre pre;
                if (!hs_ray_prepare(&r, &pre)) continue;
                float t, u, w;
                for (int k = 0; k < 12; k++)
                    hits += hs_ray_tri(&pre, &box[k], 0, FLT_MAX, &t, &u, &w);
            }
        CHECK_MSG(hits == 0, "%s view %s: %llu rays meet the occluded box", f, b->views[v].name,
                  (unsigned long long)hits);
    }
    hs_hier_free(ha);
    hs_hier_free(hb);
    hs_scene_free(a);
    hs_scene_free(b);
}

static void occluded(void) {
    /* Two dense instances and a remainder, on every family. */
    const uint64_t M = 12 + 2 * 4096 + 301;
    for (const char *const *f = fams(); *f; f++) {
        int before = hs_test_failures;
        occluded_family(*f, small_n(*f, 0), M, 0);
        if (hs_test_failures != before) return;
    }
    occluded_family("city", 12003, M, 1);
    /* Just the box and one triangle; and a large M. */
    occluded_family("courtyard", 20000, HS_GEN_OCCLUDED_MIN, 0);
    occluded_family("forest", 20000, 200000, 0);
}

/* ==== city: ENU against ECEF =========================================== */

/* World matrices of all mesh instances, in scene order (double). */
static size_t instances(const hs_scene *s, double (*out)[16], size_t cap) {
    size_t n = 0, sp = 0;
    uint32_t stk[64];
    double mst[64][16];
    stk[sp] = s->roots[0];
    hs_mat_identity(mst[sp]);
    sp++;
    while (sp) {
        sp--;
        uint32_t nd = stk[sp];
        double w[16];
        hs_mat_mul(mst[sp], s->nodes[nd].m, w);
        if (s->nodes[nd].mesh != HS_NONE && n < cap) memcpy(out[n++], w, sizeof w);
        for (uint32_t c = s->nodes[nd].nchildren; c-- > 0 && sp < 64;) {
            stk[sp] = s->nodes[nd].children[c];
            memcpy(mst[sp], w, sizeof w);
            sp++;
        }
    }
    return n;
}

static void city_enu_ecef(void) {
    hs_scene *e = gen("city", 150000, 4, 0, 0), *x = gen("city", 150000, 4, 0, 1);
    CHECK_EQ_U(e->nnodes, x->nnodes);
    CHECK_EQ_U(e->nmeshes, x->nmeshes);
    static double me[4096][16], mx[4096][16];
    size_t ne = instances(e, me, 4096), nx = instances(x, mx, 4096);
    CHECK_EQ_U(ne, nx);
    CHECK(ne > 20);
    /* ECEF = O + R * ENU for the centre's frame, positions and axes. */
    hs_geo_pos c = {30.2672, -97.7431, 150};
    double O[3], R[9];
    hs_err err;
    CHECK_OK(hs_geo_to_ecef(c, O, R, &err), &err);
    for (size_t i = 0; i < ne; i++) {
        double p[3] = {me[i][12], me[i][13], me[i][14]};
        CHECK(sqrt(p[0] * p[0] + p[1] * p[1]) < 5000 && fabs(p[2]) < 10); /* local */
        double q[3] = {mx[i][12], mx[i][13], mx[i][14]};
        double r = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
        CHECK_MSG(r > 6.36e6 && r < 6.39e6, "ECEF radius %g", r);
        for (int k = 0; k < 3; k++) {
            double w = O[k] + R[3 * k] * p[0] + R[3 * k + 1] * p[1] + R[3 * k + 2] * p[2];
            CHECK_MSG(fabs(w - q[k]) < 1e-3, "instance %zu axis %d: %.6f vs %.6f", i, k, w, q[k]);
            /* Axes too (columns of the 3x3 part). */
            for (int col = 0; col < 3; col++) {
                double a = R[3 * k] * me[i][4 * col] + R[3 * k + 1] * me[i][4 * col + 1] +
                           R[3 * k + 2] * me[i][4 * col + 2];
                CHECK(fabs(a - mx[i][4 * col + k]) < 1e-9);
            }
        }
    }
    /* Distances between building centres agree: exactly in double, and to
     * 1e-3 relative from the float world-space hierarchy (pairs > 300 m,
     * where float spacing at 6.4e6 is 0.5 m). */
    for (size_t i = 0; i + 1 < ne; i += 3) {
        size_t j = ne - 1 - i / 2;
        double de = 0, dx = 0;
        for (int k = 0; k < 3; k++) {
            de += (me[i][12 + k] - me[j][12 + k]) * (me[i][12 + k] - me[j][12 + k]);
            dx += (mx[i][12 + k] - mx[j][12 + k]) * (mx[i][12 + k] - mx[j][12 + k]);
        }
        if (de > 0) CHECK(fabs(sqrt(de) - sqrt(dx)) <= 1e-9 * sqrt(de) + 1e-6);
    }
    hs_hier *he = hier(e), *hx = hier(x);
    CHECK_EQ_U(he->ntris, hx->ntris);
    uint32_t mesh_e[4096], mesh_x[4096], ke = 0, kx = 0;
    for (uint32_t i = 0; i < he->nnodes && ke < 4096; i++)
        if (he->nodes[i].kind == HS_HNODE_MESH) mesh_e[ke++] = i;
    for (uint32_t i = 0; i < hx->nnodes && kx < 4096; i++)
        if (hx->nodes[i].kind == HS_HNODE_MESH) mesh_x[kx++] = i;
    CHECK_EQ_U(ke, kx);
    /* Centroid of each instance's world-space vertices (float, as stored):
     * it commutes with the rigid ENU <-> ECEF map, unlike box centres. */
    double(*cen)[2][3] = hs_xcalloc(ke, sizeof *cen);
    for (uint32_t a = 0; a < ke; a++)
        for (int q = 0; q < 2; q++) {
            const hs_hier *hh = q ? hx : he;
            const hs_hnode *nd = &hh->nodes[q ? mesh_x[a] : mesh_e[a]];
            for (uint32_t t = 0; t < nd->ndirect; t++)
                for (int v = 0; v < 3; v++)
                    for (int k = 0; k < 3; k++)
                        cen[a][q][k] += hs_vget(hh->tris[nd->prim_first + t].v[v], k);
            for (int k = 0; k < 3; k++) cen[a][q][k] /= 3.0 * nd->ndirect;
        }
    uint32_t compared = 0;
    for (uint32_t a = 0; a < ke; a += 3)
        for (uint32_t b = a + 1; b < ke; b += 5) {
            double de = 0, dx = 0;
            for (int k = 0; k < 3; k++) {
                de += pow(cen[a][0][k] - cen[b][0][k], 2);
                dx += pow(cen[a][1][k] - cen[b][1][k], 2);
            }
            de = sqrt(de);
            dx = sqrt(dx);
            if (de < 300) continue;
            CHECK_MSG(fabs(de - dx) <= 1e-3 * de, "distance %.3f (ENU) vs %.3f (ECEF)", de, dx);
            compared++;
        }
    hs_free(cen);
    CHECK(compared > 50);
    /* Views: the same camera in both frames. */
    for (uint32_t v = 0; v < e->nviews; v++)
        for (int k = 0; k < 3; k++) {
            const double *p = e->views[v].eye;
            double w = O[k] + R[3 * k] * p[0] + R[3 * k + 1] * p[1] + R[3 * k + 2] * p[2];
            CHECK(fabs(w - x->views[v].eye[k]) < 1e-6);
        }
    hs_hier_free(he);
    hs_hier_free(hx);
    hs_scene_free(e);
    hs_scene_free(x);
}

static void geo_adapter(void) {
    hs_err err;
    double p[3], R[9];
    hs_geo_pos eq = {0, 0, 0}, pole = {90, 0, 0};
    CHECK_OK(hs_geo_to_ecef(eq, p, R, &err), &err);
    CHECK(fabs(p[0] - 6378137.0) < 1e-6 && fabs(p[1]) < 1e-6 && fabs(p[2]) < 1e-6);
    /* At (0, 0): east = +y, north = +z, up = +x (columns of R). */
    CHECK(fabs(R[3 * 1 + 0] - 1) < 1e-12 && fabs(R[3 * 2 + 1] - 1) < 1e-12 &&
          fabs(R[3 * 0 + 2] - 1) < 1e-12);
    CHECK_OK(hs_geo_to_ecef(pole, p, NULL, &err), &err);
    CHECK(fabs(p[2] - 6356752.314245) < 1e-5);
    /* ENU of a point 0.01 degree north: about 1108 m north, slightly down. */
    hs_geo_pos o = {30, -97, 100}, q = {30.01, -97, 100};
    double enu[3], rot[9];
    CHECK_OK(hs_geo_to_enu(o, 1, &q, enu, rot, &err), &err);
    CHECK(fabs(enu[0]) < 1e-6 && enu[1] > 1100 && enu[1] < 1115 && enu[2] < 0 && enu[2] > -1);
    double pl, pn;
    CHECK_OK(hs_geo_metres_per_degree(o, &pl, &pn, &err), &err);
    CHECK(fabs(enu[1] - 0.01 * pl) < 0.5);
    CHECK(pn > 96000 && pn < 97000);
    hs_geo_pos bad = {91, 0, 0}, nan_pos = {NAN, 0, 0};
    CHECK(hs_geo_to_ecef(bad, p, NULL, &err) == HS_ERR_INPUT);
    CHECK_MSG(strstr(err.msg, "latitude"), "message: %s", err.msg);
    CHECK(hs_geo_to_ecef(nan_pos, p, NULL, &err) == HS_ERR_INPUT);
    CHECK(hs_geo_to_enu(bad, 1, &q, enu, NULL, &err) == HS_ERR_INPUT);
    CHECK(hs_geo_to_enu(o, 1, &bad, enu, NULL, &err) == HS_ERR_INPUT);
}

/* ==== glTF ============================================================== */

/* Every family survives a .glb round trip: the same world-space triangles
 * bit for bit (shared subtrees are written once per parent), the views. */
static void gltf_roundtrip(void) {
    for (const char *const *f = fams(); *f; f++)
        for (int ecef = 0; ecef <= (strcmp(*f, "city") == 0); ecef++) {
            hs_scene *s = gen(*f, small_n(*f, 0), 11, ecef ? 0 : 4096 + 12, ecef);
            char path[256];
            snprintf(path, sizeof path, "/tmp/hs_test_gen_%ld_%s%d.glb", (long)getpid(), *f, ecef);
            hs_err err;
            CHECK_OK(hs_gltf_save(s, path, &err), &err);
            hs_scene *r = NULL;
            hs_status st = hs_gltf_load(path, &r, NULL, &err);
            unlink(path);
            CHECK_OK(st, &err);
            hs_hier *a = hier(s), *b = hier(r);
            CHECK_EQ_U(a->ntris, b->ntris);
            CHECK_MSG(tri_hash(a, a->ntris) == tri_hash(b, b->ntris), "%s%s: triangles differ", *f,
                      ecef ? " (ecef)" : "");
            CHECK_EQ_U(a->fanout_max, b->fanout_max);
            for (int k = 0; k < 2; k++) {
                const char *vn = k ? "far" : "near";
                const hs_view *va = hs_scene_find_view(s, vn), *vb = hs_scene_find_view(r, vn);
                CHECK_MSG(vb != NULL, "%s: view %s lost", *f, vn);
                for (int q = 0; q < 3; q++)
                    CHECK(fabs(va->eye[q] - vb->eye[q]) <= 1e-6 * (1 + fabs(va->eye[q])));
            }
            hs_hier_free(a);
            hs_hier_free(b);
            hs_scene_free(r);
            hs_scene_free(s);
        }
}

/* ==== view design: visible fractions and memory ========================= */

/* Distinct primitives hit by the 1024 x 768 primary rays of a view. */
static uint64_t visible(hs_kd_tree *t, const hs_view *v, uint32_t n) {
    hs_hit *hits = hs_xmalloc(sizeof(hs_hit) * 1024 * 768);
    hs_err err;
    if (hs_view_trace(TA(t), v, 1024, 768, 0, hits, NULL, NULL, NULL, &err) != HS_OK) {
        fprintf(stderr, "trace: %s\n", err.msg);
        exit(1);
    }
    uint8_t *seen = hs_xcalloc(n, 1);
    uint64_t d = 0;
    for (size_t i = 0; i < 1024u * 768u; i++)
        if (hits[i].prim != HS_NONE && !seen[hits[i].prim]) {
            seen[hits[i].prim] = 1;
            d++;
        }
    hs_free(seen);
    hs_free(hits);
    return d;
}

/* The views were designed (like the paper's Figures 3 and 4) so that at
 * the default n and 1024 x 768 "near" sees about 2% and "far" 15-30%. */
static void view_fractions(void) {
    const char *f[2] = {"courtyard", "conference"};
    const double near_lo[2] = {0.015, 0.015}, near_hi[2] = {0.035, 0.035};
    for (int k = 0; k < 2; k++) {
        hs_scene *s = gen(f[k], 0, 1, 0, 0);
        hs_hier *h = hier(s);
        hs_kd_tree *t = NULL;
        hs_err err;
        CHECK_OK(hs_kd_build(h, NULL, NULL, &t, &err), &err);
        double vn = (double)visible(t, hs_scene_find_view(s, "near"), h->ntris) / h->ntris;
        double vf = (double)visible(t, hs_scene_find_view(s, "far"), h->ntris) / h->ntris;
        printf("%s: near %.2f%%, far %.2f%% of %u visible at 1024x768\n", f[k], 100 * vn, 100 * vf,
               h->ntris);
        CHECK_MSG(vn >= near_lo[k] && vn <= near_hi[k], "%s near %.4f", f[k], vn);
        CHECK_MSG(vf >= 0.15 && vf <= 0.30, "%s far %.4f", f[k], vf);
        hs_kd_free(t);
        hs_hier_free(h);
        hs_scene_free(s);
    }
}

/* Bytes the scene holds (arrays it owns, without allocator overhead). */
static double scene_bytes(const hs_scene *s) {
    double b = sizeof *s + (double)s->cap_meshes * sizeof(hs_mesh) +
               (double)s->cap_nodes * sizeof(hs_node) + s->cap_roots * 4.0;
    for (uint32_t i = 0; i < s->nmeshes; i++)
        b += 12.0 * s->meshes[i].nverts + 12.0 * s->meshes[i].ntris +
             (s->meshes[i].name ? strlen(s->meshes[i].name) + 1 : 0);
    for (uint32_t i = 0; i < s->nnodes; i++)
        b += 4.0 * s->nodes[i].cap + (s->nodes[i].name ? strlen(s->nodes[i].name) + 1 : 0);
    return b;
}

/* Instanced families store no per-instance vertices: scene + hierarchy
 * stay under 100 bytes per triangle (the hierarchy's 36 dominate). */
static void memory_lean(void) {
    const char *f[4] = {"courtyard", "conference", "city", "forest"};
    for (int k = 0; k < 4; k++) {
        hs_scene *s = gen(f[k], 1000000, 1, 0, 0);
        hs_hier *h = hier(s);
        double sb = scene_bytes(s) / h->ntris;
        double hb = ((double)h->ntris * sizeof(hs_tri) + (double)h->nnodes * sizeof(hs_hnode)) /
                    h->ntris;
        printf("%s n=1e6: scene %.2f + hierarchy %.2f bytes per triangle\n", f[k], sb, hb);
        CHECK_MSG(sb + hb < 100, "%s: %.1f bytes per triangle", f[k], sb + hb);
        CHECK_MSG(sb < 10, "%s: scene %.1f bytes per triangle", f[k], sb);
        hs_hier_free(h);
        hs_scene_free(s);
    }
}

/* ==== pinned input hierarchies ======================================== */

/* The first implementation of hs_hier_from_scene, kept verbatim (names
 * prefixed ref_) as the oracle of hier_vs_oracle: it expands the scene DAG
 * into a temporary tree with a world matrix per mesh instance, then numbers
 * it breadth-first. The library's construction must give the same
 * hierarchy bit for bit. */

typedef struct ref_tnode {
    uint32_t parent, first_child, last_child, next;
    uint32_t src, ref_inst;   /* mesh instance, or HS_NONE */
    uint32_t tri_lo, tri_cnt; /* direct triangles: mesh triangle range */
    uint64_t nprims;          /* subtree primitives */
    uint32_t out;             /* output index, HS_NONE if pruned */
    uint8_t kind;
} ref_tnode;

typedef struct ref_inst {
    uint32_t mesh;
    double m[16];
} ref_inst;

typedef struct ref_builder {
    ref_tnode *t;
    size_t nt, capt;
    ref_inst *in;
    size_t nin, capin;
} ref_builder;

static uint32_t ref_tnew(ref_builder *b, uint32_t parent, uint8_t kind, uint32_t src) {
    if (b->nt == b->capt) {
        size_t nc = b->capt ? b->capt * 2 : 1024;
        if (nc > HS_NONE - 1) return HS_NONE;
        ref_tnode *p = hs_tryrealloc(b->t, nc * sizeof(ref_tnode));
        if (!p) return HS_NONE;
        b->t = p;
        b->capt = nc;
    }
    uint32_t i = (uint32_t)b->nt++;
    ref_tnode *n = &b->t[i];
    memset(n, 0, sizeof *n);
    n->parent = parent;
    n->first_child = n->last_child = n->next = HS_NONE;
    n->src = src;
    n->ref_inst = HS_NONE;
    n->out = HS_NONE;
    n->kind = kind;
    if (parent != HS_NONE) {
        ref_tnode *p = &b->t[parent];
        if (p->last_child == HS_NONE)
            p->first_child = i;
        else
            b->t[p->last_child].next = i;
        p->last_child = i;
    }
    return i;
}

/* Gives node 'node' the triangles [lo, lo+cnt) of its instance: directly when
 * cnt <= K (or K == 0), else as a tree of groups of at most K children. */
static int ref_group(ref_builder *b, uint32_t node, uint32_t lo, uint32_t cnt, uint32_t K) {
    ref_tnode *n = &b->t[node];
    uint32_t in = n->ref_inst, src = n->src;
    if (K == 0 || cnt <= K) {
        n->tri_lo = lo;
        n->tri_cnt = cnt;
        return 1;
    }
    uint64_t s = 1;
    while (s * K < cnt) s *= K;
    for (uint64_t off = 0; off < cnt; off += s) {
        uint32_t c = ref_tnew(b, node, HS_HNODE_GROUP, src);
        if (c == HS_NONE) return 0;
        b->t[c].ref_inst = in;
        uint64_t m = cnt - off < s ? cnt - off : s;
        if (!ref_group(b, c, lo + (uint32_t)off, (uint32_t)m, K)) return 0;
    }
    return 1;
}

typedef struct ref_frame {
    uint32_t snode, tparent;
    size_t mat; /* parent's world matrix in ref_mats[] (0: identity) */
} ref_frame;

/* World matrices of expanded nodes that have children, shared by all their
 * children's frames (a ref_frame holds an index, not a copy: a node of fanout
 * 10^7 must not cost 10^7 matrices). */
typedef struct ref_mats {
    double (*m)[16];
    size_t n, cap;
} ref_mats;

static size_t ref_mat_push(ref_mats *ms, const double m[16]) {
    if (ms->n == ms->cap) {
        size_t nc = ms->cap ? ms->cap * 2 : 64;
        double(*p)[16] = hs_tryrealloc(ms->m, nc * sizeof *p);
        if (!p) return SIZE_MAX;
        ms->m = p;
        ms->cap = nc;
    }
    memcpy(ms->m[ms->n], m, sizeof ms->m[0]);
    return ms->n++;
}

static hs_status ref_expand(ref_builder *b, const hs_scene *s, uint32_t K, uint32_t troot,
                            hs_err *err) {
    size_t cap = 64, sp = 0;
    ref_frame *stk = hs_trymalloc(cap * sizeof(ref_frame));
    ref_mats ms = {NULL, 0, 0};
    double id[16];
    hs_mat_identity(id);
    if (!stk || ref_mat_push(&ms, id) == SIZE_MAX) {
        hs_free(stk);
        hs_free(ms.m);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    }
    hs_status st = HS_OK;
    if (s->nroots > cap) {
        ref_frame *p = hs_tryrealloc(stk, (cap = s->nroots) * sizeof(ref_frame));
        if (!p)
            st = hs_fail(err, HS_ERR_NOMEM, "out of memory");
        else
            stk = p;
    }
    for (uint32_t r = s->nroots; r-- > 0 && st == HS_OK;) {
        stk[sp].snode = s->roots[r];
        stk[sp].tparent = troot;
        stk[sp].mat = 0;
        sp++;
    }
    while (sp && st == HS_OK) {
        ref_frame f = stk[--sp];
        const hs_node *sn = &s->nodes[f.snode];
        double world[16];
        hs_mat_mul(ms.m[f.mat], sn->m, world);
        uint32_t me = ref_tnew(b, f.tparent, HS_HNODE_SCENE, f.snode);
        if (me == HS_NONE) {
            st = hs_fail(err, HS_ERR_NOMEM, "out of memory");
            break;
        }
        if (sn->mesh != HS_NONE && s->meshes[sn->mesh].ntris) {
            uint32_t mi = ref_tnew(b, me, HS_HNODE_MESH, sn->mesh);
            if (mi == HS_NONE) {
                st = hs_fail(err, HS_ERR_NOMEM, "out of memory");
                break;
            }
            if (b->nin == b->capin) {
                size_t nc = b->capin ? b->capin * 2 : 256;
                ref_inst *p = hs_tryrealloc(b->in, nc * sizeof(ref_inst));
                if (!p) {
                    st = hs_fail(err, HS_ERR_NOMEM, "out of memory");
                    break;
                }
                b->in = p;
                b->capin = nc;
            }
            b->in[b->nin].mesh = sn->mesh;
            memcpy(b->in[b->nin].m, world, sizeof world);
            b->t[mi].ref_inst = (uint32_t)b->nin++;
            if (!ref_group(b, mi, 0, s->meshes[sn->mesh].ntris, K)) {
                st = hs_fail(err, HS_ERR_NOMEM, "out of memory");
                break;
            }
        }
        if (!sn->nchildren) continue;
        size_t wm = ref_mat_push(&ms, world);
        if (wm == SIZE_MAX) {
            st = hs_fail(err, HS_ERR_NOMEM, "out of memory");
            break;
        }
        /* Children pushed in reverse so that they come out in order. */
        if (sp + sn->nchildren > cap) {
            while (sp + sn->nchildren > cap) cap *= 2;
            ref_frame *p = hs_tryrealloc(stk, cap * sizeof(ref_frame));
            if (!p) {
                st = hs_fail(err, HS_ERR_NOMEM, "out of memory");
                break;
            }
            stk = p;
        }
        for (uint32_t c = sn->nchildren; c-- > 0;) {
            stk[sp].snode = sn->children[c];
            stk[sp].tparent = me;
            stk[sp].mat = wm;
            sp++;
        }
    }
    hs_free(stk);
    hs_free(ms.m);
    return st;
}

/* Long (about 130 lines) on purpose: an independent reference for
 * hs_hier_from_scene written as one straight pass (prune, number
 * breadth-first, primitive ranges, world-space triangles), so that it can be
 * read against the definition in README "Definitions". */
static hs_status ref_emit(ref_builder *b, const hs_scene *s, uint32_t troot, hs_hier **out,
                          hs_err *err) {
    /* Subtree counts: children always have larger temp indices (preorder). */
    for (size_t i = b->nt; i-- > 0;) {
        ref_tnode *n = &b->t[i];
        n->nprims += n->tri_cnt;
        if (n->parent != HS_NONE) b->t[n->parent].nprims += n->nprims;
    }
    if (b->t[troot].nprims > HS_HIER_MAX_PRIMS)
        return hs_fail(err, HS_ERR_LIMIT, "scene has %llu world-space triangles; the limit is %u",
                       (unsigned long long)b->t[troot].nprims, HS_HIER_MAX_PRIMS);
    hs_hier *h = hs_trycalloc(1, sizeof *h);
    if (!h) return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    uint32_t pruned = 0;
    size_t kept = 0;
    for (size_t i = 0; i < b->nt; i++) {
        if (b->t[i].nprims || i == troot)
            kept++;
        else if (b->t[i].kind == HS_HNODE_SCENE && b->t[i].src != HS_NONE)
            pruned++; /* src HS_NONE: the sentinel above a single root */
    }
    h->ntris = (uint32_t)b->t[troot].nprims;
    h->nodes = hs_trycalloc(kept, sizeof(hs_hnode));
    h->tris = hs_trymalloc((size_t)h->ntris * sizeof(hs_tri));
    uint32_t *order = hs_trymalloc(kept * sizeof(uint32_t)); /* out -> temp */
    if (!h->nodes || !h->tris || !order) {
        hs_free(order);
        hs_hier_free(h);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (%u triangles)", h->ntris);
    }
    h->pruned_empty = pruned;
    /* Breadth-first numbering: each node's kept children are consecutive. */
    size_t qh = 0, qt = 0;
    order[qt] = troot;
    b->t[troot].out = (uint32_t)qt++;
    while (qh < qt) {
        uint32_t ti = order[qh];
        uint32_t oi = (uint32_t)qh++;
        hs_hnode *o = &h->nodes[oi];
        const ref_tnode *tn = &b->t[ti];
        o->child_first = (uint32_t)qt;
        o->ndirect = tn->tri_cnt;
        o->nprims = (uint32_t)tn->nprims;
        o->kind = tn->kind;
        o->src = tn->kind == HS_HNODE_SCENE ? tn->src : b->in[tn->ref_inst].mesh;
        o->parent = tn->parent == HS_NONE ? HS_NONE : b->t[tn->parent].out;
        o->depth = oi == 0 ? 0
                           : (uint16_t)(h->nodes[o->parent].depth < 65535
                                            ? h->nodes[o->parent].depth + 1
                                            : 65535);
        if (o->depth > h->depth_max) h->depth_max = o->depth;
        for (uint32_t c = tn->first_child; c != HS_NONE; c = b->t[c].next) {
            if (!b->t[c].nprims) continue;
            b->t[c].out = (uint32_t)qt;
            order[qt++] = c;
            o->nchildren++;
        }
        uint32_t f = o->nchildren + o->ndirect;
        if (f > h->fanout_max) h->fanout_max = f;
    }
    h->nnodes = (uint32_t)qt;
    /* Depth-first primitive ranges: direct triangles first, then children. */
    {
        uint32_t *stk = hs_trymalloc(qt * sizeof(uint32_t));
        if (!stk) {
            hs_free(order);
            hs_hier_free(h);
            return hs_fail(err, HS_ERR_NOMEM, "out of memory");
        }
        size_t sp = 0;
        uint32_t cursor = 0;
        stk[sp++] = 0;
        while (sp) {
            hs_hnode *o = &h->nodes[stk[--sp]];
            o->prim_first = cursor;
            cursor += o->ndirect;
            for (uint32_t c = o->nchildren; c-- > 0;) stk[sp++] = o->child_first + c;
        }
        hs_free(stk);
        HS_CHECK(cursor == h->ntris);
    }
    /* Triangles in world space (double transform, then float). */
    hs_status st = HS_OK;
    for (uint32_t oi = 0; oi < h->nnodes && st == HS_OK; oi++) {
        hs_hnode *o = &h->nodes[oi];
        hs_aabb box = hs_aabb_empty();
        if (o->ndirect) {
            const ref_tnode *tn = &b->t[order[oi]];
            const ref_inst *in = &b->in[tn->ref_inst];
            const hs_mesh *m = &s->meshes[in->mesh];
            for (uint32_t k = 0; k < o->ndirect; k++) {
                hs_tri *tri = &h->tris[o->prim_first + k];
                const uint32_t *ix = &m->idx[3 * ((size_t)tn->tri_lo + k)];
                for (int v = 0; v < 3; v++) {
                    const float *p = &m->pos[3 * (size_t)ix[v]];
                    double pd[3] = {p[0], p[1], p[2]}, w[3];
                    hs_mat_apply(in->m, pd, w);
                    hs_vec3 q = {(float)w[0], (float)w[1], (float)w[2]};
                    if (!isfinite(q.x) || !isfinite(q.y) || !isfinite(q.z)) {
                        st = hs_fail(err, HS_ERR_INPUT,
                                     "mesh %u triangle %u: world-space vertex "
                                     "(%g, %g, %g) is not representable as float",
                                     in->mesh, tn->tri_lo + k, w[0], w[1], w[2]);
                        break;
                    }
                    tri->v[v] = q;
                    box = hs_aabb_add(box, q);
                }
                if (st != HS_OK) break;
                if (hs_tri_degenerate(tri)) h->degenerate++;
            }
        }
        o->box = box;
    }
    hs_free(order);
    if (st != HS_OK) {
        hs_hier_free(h);
        return st;
    }
    for (uint32_t oi = h->nnodes; oi-- > 1;) {
        hs_hnode *p = &h->nodes[h->nodes[oi].parent];
        p->box = hs_aabb_union(p->box, h->nodes[oi].box);
    }
    h->bounds = h->nodes[0].box;
    *out = h;
    return HS_OK;
}

static hs_status ref_hier_from_scene(const hs_scene *s, const hs_hier_opts *opts, hs_hier **out,
                                     hs_err *err) {
    *out = NULL;
    uint32_t K = opts ? opts->mesh_group : 0;
    if (K == 1) return hs_fail(err, HS_ERR_INPUT, "--mesh-ref_group must be 0 (off) or at least 2");
    hs_scene_stats ss;
    hs_scene_stats_get(s, &ss);
    if (ss.triangles > HS_HIER_MAX_PRIMS)
        return hs_fail(err, HS_ERR_LIMIT,
                       "scene expands to %llu world-space triangles; the limit is %u",
                       (unsigned long long)ss.triangles, HS_HIER_MAX_PRIMS);
    if (ss.node_visits > HS_HIER_MAX_PRIMS)
        return hs_fail(err, HS_ERR_LIMIT, "scene expands to %llu node instances; the limit is %u",
                       (unsigned long long)ss.node_visits, HS_HIER_MAX_PRIMS);
    ref_builder b;
    memset(&b, 0, sizeof b);
    /* One scene root becomes the hierarchy root; several get a common one. */
    uint32_t troot;
    hs_status st;
    if (s->nroots == 1) {
        /* Expand with a sentinel parent, then drop it: the root's node. */
        troot = ref_tnew(&b, HS_NONE, HS_HNODE_SCENE, HS_NONE);
        st = troot == HS_NONE ? hs_fail(err, HS_ERR_NOMEM, "out of memory")
                              : ref_expand(&b, s, K, troot, err);
        if (st == HS_OK && b.nt > 1) {
            /* Node 1 is the single root's node: make it the root. */
            troot = 1;
            b.t[1].parent = HS_NONE;
        }
    } else {
        troot = ref_tnew(&b, HS_NONE, HS_HNODE_SCENE, HS_NONE);
        st = troot == HS_NONE ? hs_fail(err, HS_ERR_NOMEM, "out of memory")
                              : ref_expand(&b, s, K, troot, err);
    }
    if (st == HS_OK) st = ref_emit(&b, s, troot, out, err);
    hs_free(b.t);
    hs_free(b.in);
    return st;
}

/* The input hierarchy of every family (seed 7, the small size), plain and
 * with --mesh-group 2 and 16, against the oracle above: nodes and triangles
 * bit for bit. (Hashes of generated scenes are not pinned here: they vary
 * with the compiler, gcc and clang differ on courtyard and hard; the
 * hand-made DAG of test_scene.hier_pinned_dag is pinned.) */
/* anim: frames of one (seed, n) have the same triangles in the same order,
 * moved a little from frame to frame (rigid movers and the flag move, the
 * ground does not); frame 0 is hs_gen's scene; other families refuse a
 * frame. */
static void anim_frames(void) {
    hs_gen_params p = {"anim", 30011, 3, 0, 0};
    hs_err err;
    hs_scene *s[3] = {NULL, NULL, NULL};
    CHECK_OK(hs_gen(&p, &s[0], &err), &err);
    CHECK_OK(hs_gen_frame(&p, 1, &s[1], &err), &err);
    CHECK_OK(hs_gen_frame(&p, 2, &s[2], &err), &err);
    hs_hier *h[3];
    for (int k = 0; k < 3; k++) h[k] = hier(s[k]);
    hs_scene *z = NULL;
    CHECK_OK(hs_gen_frame(&p, 0, &z, &err), &err);
    hs_hier *hz = hier(z);
    CHECK(tri_hash(hz, hz->ntris) == tri_hash(h[0], h[0]->ntris));
    double diag = 0;
    for (int a = 0; a < 3; a++) {
        double d = hs_vget(h[0]->bounds.hi, a) - hs_vget(h[0]->bounds.lo, a);
        diag += d * d;
    }
    diag = sqrt(diag);
    for (int k = 1; k < 3; k++) {
        CHECK_EQ_U(h[k]->ntris, h[0]->ntris);
        CHECK_EQ_U(h[k]->nnodes, h[0]->nnodes);
        CHECK_EQ_U(s[k]->nmeshes, s[0]->nmeshes);
        CHECK(tri_hash(h[k], h[k]->ntris) != tri_hash(h[k - 1], h[k - 1]->ntris));
        uint32_t moved = 0;
        double dmax = 0;
        for (uint32_t i = 0; i < h[k]->ntris; i++) {
            for (int v = 0; v < 3; v++)
                for (int a = 0; a < 3; a++) {
                    double d = fabs((double)hs_vget(h[k]->tris[i].v[v], a) -
                                    hs_vget(h[k - 1]->tris[i].v[v], a));
                    if (d > dmax) dmax = d;
                }
            moved += memcmp(&h[k]->tris[i], &h[k - 1]->tris[i], sizeof(hs_tri)) != 0;
        }
        /* the ground stays, most of the rest moves, and only a little */
        CHECK_MSG(moved > h[k]->ntris / 2 && moved < h[k]->ntris, "frame %d: %u of %u moved", k,
                  moved, h[k]->ntris);
        CHECK_MSG(dmax < 0.02 * diag, "frame %d: a vertex moved %g (diagonal %g)", k, dmax, diag);
        /* the hierarchy's shape is the same: only boxes move */
        for (uint32_t i = 0; i < h[k]->nnodes; i++)
            CHECK(h[k]->nodes[i].nprims == h[0]->nodes[i].nprims &&
                  h[k]->nodes[i].nchildren == h[0]->nodes[i].nchildren);
    }
    hs_gen_params q = {"courtyard", 5000, 1, 0, 0};
    hs_scene *c = NULL;
    CHECK(hs_gen_frame(&q, 1, &c, &err) == HS_ERR_INPUT && strstr(err.msg, "anim"));
    hs_hier_free(hz);
    hs_scene_free(z);
    for (int k = 0; k < 3; k++) {
        hs_hier_free(h[k]);
        hs_scene_free(s[k]);
    }
}

static void hier_vs_oracle(void) {
    int bad = 0;
    for (const char *const *f = fams(); *f; f++) {
        hs_scene *s = gen(*f, small_n(*f, 0), 7, 0, 0);
        static const uint32_t K[3] = {0, 2, 16};
        for (int g = 0; g < 3; g++) {
            hs_hier_opts o = {K[g]};
            hs_hier *h = NULL, *r = NULL;
            hs_err err;
            CHECK_OK(hs_hier_from_scene(s, &o, &h, &err), &err);
            CHECK_OK(ref_hier_from_scene(s, &o, &r, &err), &err);
            CHECK_OK(hs_hier_validate(h, &err), &err);
            uint64_t got = tu_hier_hash(h), want = tu_hier_hash(r);
            if (got != want) {
                fprintf(stderr, "%s mesh_group %u: hierarchy hash 0x%016llx, oracle 0x%016llx\n",
                        *f, o.mesh_group, (unsigned long long)got, (unsigned long long)want);
                bad++;
            }
            hs_hier_free(h);
            hs_hier_free(r);
        }
        hs_scene_free(s);
    }
    CHECK_EQ_U(bad, 0);
}

HS_TEST_MAIN(HS_CASE(families_listed), HS_CASE(bad_input), HS_CASE(counts_exact),
             HS_CASE(deterministic), HS_CASE(pinned), HS_CASE(all_valid),
             HS_CASE(views_see_geometry), HS_CASE(fanout_bounded), HS_CASE(courtyard_structure),
             HS_CASE(wide_fanout), HS_CASE(chain_depth), HS_CASE(soup_and_random),
             HS_CASE(overlap_siblings), HS_CASE(hard_numerics), HS_CASE(occluded),
             HS_CASE(city_enu_ecef), HS_CASE(geo_adapter), HS_CASE(gltf_roundtrip),
             HS_CASE(view_fractions), HS_CASE(memory_lean), HS_CASE(hier_vs_oracle),
             HS_CASE(anim_frames))
