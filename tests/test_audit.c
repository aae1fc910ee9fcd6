/* tests/test_audit.c: the scene-graph audit (analysis/audit.h,
 * `hiersah audit`): good hierarchies pass, a random and a flattened one
 * fail, a node made bad on purpose is named, the figures' prediction
 * agrees with the measured build on every generated family, duplicates and
 * degenerate triangles are counted exactly, the build sample is a valid
 * hierarchy, and the command's exit codes and JSON. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include "analysis/audit.h"
#include "check.h"
#include "jsonv.h"
#include "scenes/flatten.h"
#include "scenes/gen.h"
#include "scenes/gltf.h"
#include "testutil.h"

#define N 20000

static hs_scene *family(const char *f, uint64_t n) {
    hs_gen_params p = {f, n, 1, 0, 0};
    hs_scene *s = NULL;
    hs_err err = {{0}};
    if (hs_gen(&p, &s, &err) != HS_OK) fprintf(stderr, "gen %s: %s\n", f, err.msg);
    return s;
}

/* Audits s with the defaults; 0 on failure. */
static int audit(const hs_scene *s, hs_audit *a) {
    hs_hier *h = NULL;
    hs_err err = {{0}};
    if (hs_hier_from_scene(s, NULL, &h, &err) != HS_OK) {
        fprintf(stderr, "hier: %s\n", err.msg);
        return 0;
    }
    hs_audit_opts o;
    hs_audit_opts_default(&o);
    hs_status st = hs_audit_run(&o, h, s, a, &err);
    if (st != HS_OK) fprintf(stderr, "audit: %s\n", err.msg);
    hs_hier_free(h);
    return st == HS_OK;
}

static int audit_family(const char *f, uint64_t n, hs_audit *a) {
    hs_scene *s = family(f, n);
    int ok = s && audit(s, a);
    hs_scene_free(s);
    return ok;
}

static hs_audit A; /* large: static */
static char out_buf[1 << 20];
static int run(const char *args);

/* ==== scene surgery ===================================================== */

/* The scene flattened (scenes/flatten.h), or NULL. */
static hs_scene *flat(const hs_scene *s, hs_flatten_mode mode) {
    hs_scene *d = NULL;
    hs_err err = {{0}};
    if (hs_scene_flatten(s, mode, &d, &err) != HS_OK) fprintf(stderr, "flatten: %s\n", err.msg);
    return d;
}
#define flatten(s) flat((s), HS_FLATTEN_INSTANCES)
#define flatten_tris(s) flat((s), HS_FLATTEN_TRIANGLES)

/* k small cubes (12 triangles each) on a regular grid in one node of k
 * children: wide (F_I = k, far above any mesh) but spatially coherent. */
static hs_scene *wide_spatial(uint32_t side) {
    hs_scene *d = hs_scene_new();
    if (!d) return NULL;
    static const float cv[8][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0},
                                   {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
    static const uint32_t ci[36] = {0, 1, 3, 0, 3, 2, 4, 7, 5, 4, 6, 7, 0, 4, 5, 0, 5, 1,
                                    2, 3, 7, 2, 7, 6, 0, 2, 6, 0, 6, 4, 1, 5, 7, 1, 7, 3};
    float *pos = malloc(sizeof cv);
    uint32_t *idx = malloc(sizeof ci);
    if (!pos || !idx) {
        free(pos);
        free(idx);
        hs_scene_free(d);
        return NULL;
    }
    memcpy(pos, cv, sizeof cv);
    memcpy(idx, ci, sizeof ci);
    uint32_t me = hs_scene_add_mesh(d, "cube", 8, pos, 12, idx);
    uint32_t w = me == HS_NONE ? HS_NONE : hs_scene_add_node(d, "grid", NULL, HS_NONE);
    if (w == HS_NONE || hs_scene_add_root(d, w) != HS_OK) goto fail;
    for (uint32_t i = 0; i < side * side; i++) {
        double m[16];
        hs_mat_identity(m);
        m[12] = 3.0 * (i % side);
        m[13] = 0.5 * ((i * 7) % 3);
        m[14] = 3.0 * (i / side);
        uint32_t c = hs_scene_add_node(d, NULL, m, me);
        if (c == HS_NONE || hs_scene_add_child(d, w, c) != HS_OK) goto fail;
    }
    return d;
fail:
    hs_scene_free(d);
    return NULL;
}

/* Adds, under the scene's first root, a node `name` holding a mesh of m
 * triangles scattered at random over the scene's bounds b. */
static int add_scattered(hs_scene *s, const char *name, uint32_t m, hs_aabb b) {
    float *pos = malloc((size_t)m * 9 * sizeof *pos);
    uint32_t *idx = malloc((size_t)m * 3 * sizeof *idx);
    if (!pos || !idx) return 0;
    hs_rng r;
    hs_rng_seed(&r, 99);
    for (uint32_t t = 0; t < m; t++) {
        double c[3] = {hs_rng_range(&r, b.lo.x, b.hi.x), hs_rng_range(&r, b.lo.y, b.hi.y),
                       hs_rng_range(&r, b.lo.z, b.hi.z)};
        for (int v = 0; v < 3; v++) {
            for (int k = 0; k < 3; k++) pos[9 * t + 3 * v + k] = (float)(c[k] + hs_rng_unit(&r));
            idx[3 * t + v] = 3 * t + (uint32_t)v;
        }
    }
    uint32_t me = hs_scene_add_mesh(s, name, 3 * m, pos, m, idx);
    uint32_t nd = me == HS_NONE ? HS_NONE : hs_scene_add_node(s, name, NULL, me);
    return nd != HS_NONE && hs_scene_add_child(s, s->roots[0], nd) == HS_OK;
}

/* Adds a node `name` with k children of one small triangle each, spread
 * over b (one node of huge fanout). */
static int add_wide(hs_scene *s, const char *name, uint32_t k, hs_aabb b) {
    float *pos = malloc(9 * sizeof *pos);
    uint32_t *idx = malloc(3 * sizeof *idx);
    if (!pos || !idx) return 0;
    const float tri[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    memcpy(pos, tri, sizeof tri);
    for (int i = 0; i < 3; i++) idx[i] = (uint32_t)i;
    uint32_t me = hs_scene_add_mesh(s, "speck", 3, pos, 1, idx);
    uint32_t w = me == HS_NONE ? HS_NONE : hs_scene_add_node(s, name, NULL, HS_NONE);
    if (w == HS_NONE || hs_scene_add_child(s, s->roots[0], w) != HS_OK) return 0;
    hs_rng r;
    hs_rng_seed(&r, 5);
    for (uint32_t i = 0; i < k; i++) {
        double m[16];
        hs_mat_identity(m);
        m[12] = hs_rng_range(&r, b.lo.x, b.hi.x);
        m[13] = hs_rng_range(&r, b.lo.y, b.hi.y);
        m[14] = hs_rng_range(&r, b.lo.z, b.hi.z);
        uint32_t c = hs_scene_add_node(s, NULL, m, me);
        if (c == HS_NONE || hs_scene_add_child(s, w, c) != HS_OK) return 0;
    }
    return 1;
}

static hs_aabb bounds_of(const hs_scene *s) {
    hs_hier *h = NULL;
    hs_err err = {{0}};
    hs_aabb b = hs_aabb_empty();
    if (hs_hier_from_scene(s, NULL, &h, &err) == HS_OK) b = h->bounds;
    hs_hier_free(h);
    return b;
}

/* ==== cases ============================================================= */

static void good_families(void) {
    const char *f[] = {"courtyard", "conference", "forest"};
    for (int i = 0; i < 3; i++) {
        CHECK(audit_family(f[i], N, &A));
        CHECK_MSG(A.good && A.predicted_good && A.measured_good && A.agree, "%s: %s", f[i],
                  A.reason);
        CHECK_MSG(A.work_ratio < 0.95 && A.hier.fallbacks == 0, "%s: work %.3f", f[i],
                  A.work_ratio);
        CHECK(A.build_stride == 1 && A.build_node_stride == 1 && A.build_tris == N);
        CHECK(A.cost.q_binary < A.q_one_leaf - 0.1);
    }
}

static void random_fails(void) {
    CHECK(audit_family("random", N, &A));
    CHECK_MSG(!A.good && !A.predicted_good && !A.measured_good, "%s", A.reason);
    CHECK(A.cost.q_binary > A.q_one_leaf - 0.02);
    CHECK(A.overlap_weighted > 3);
    CHECK(A.nfix >= 1 && strstr(A.fix[0], "no better than one leaf"));
}

/* Every mesh instance directly under one root. The hierarchy's C_SAM
 * barely moves (a mesh's P is SA_mesh / SA_root however deep it sits), and
 * the measured from-hierarchy build is as good as on the grouped scene at
 * this size: the flattened root's few hundred children are a cut the
 * builder splits cheaply. The audit must say so (good, in agreement with
 * the build) and report the root's fanout; see docs/audit.md. */
static void flattened_measured(void) {
    const char *f[] = {"courtyard", "forest"};
    for (int i = 0; i < 2; i++) {
        hs_scene *s = family(f[i], 100000), *fl = s ? flatten(s) : NULL;
        CHECK(fl);
        hs_scene_stats st;
        hs_scene_stats_get(s, &st);
        int ok = audit(s, &A);
        double wr = A.work_ratio, qb = A.cost.q_binary;
        ok = ok && audit(fl, &A);
        hs_scene_free(s);
        hs_scene_free(fl);
        CHECK(ok);
        printf("  %s: grouped work %.3f q_binary %.4f; flattened work %.3f q_binary %.4f, root "
               "fanout %llu\n",
               f[i], wr, qb, A.work_ratio, A.cost.q_binary, (unsigned long long)st.instances);
        CHECK_MSG(A.agree && A.good && A.measured_good, "%s flattened: %s", f[i], A.reason);
        CHECK(fabs(A.cost.q_binary - qb) < 0.01);
        int root_listed = 0;
        for (unsigned k = 0; k < A.nworst; k++)
            root_listed |= A.by_fanout[k].node == 0 && A.by_fanout[k].nchildren == st.instances;
        CHECK_MSG(root_listed || A.by_fanout[A.nworst - 1].fanout >= st.instances,
                  "%s: root fanout %llu not reported", f[i], (unsigned long long)st.instances);
    }
}

/* Flattened to the triangle level (all world triangles in one mesh under
 * one root: what an exporter that "flattens" or bakes a scene writes), the
 * same geometry as courtyard, conference and forest fails: predicted (the
 * one node holds all n triangles, q_binary at the one-leaf value) and
 * measured (the hierarchy has nothing to spare the soup build). The fix
 * names the node and suggests --mesh-group or a split; the command exits 1
 * on such a file. See docs/audit.md, "A flattened hierarchy". */
static void flattened_fails(void) {
    const char *f[] = {"courtyard", "conference", "forest"};
    for (int i = 0; i < 3; i++) {
        hs_scene *s = family(f[i], N), *fl = s ? flatten_tris(s) : NULL;
        hs_scene_free(s);
        CHECK(fl);
        int ok = audit(fl, &A);
        CHECK(ok);
        printf("  %s triangle-flattened: %s (work %.3f, dq %+.4f, q_binary %.4f / %.4f, flat "
               "%.3f, F_I %u)\n",
               f[i], A.good ? "good" : "bad", A.work_ratio, A.dq, A.cost.q_binary, A.q_one_leaf,
               A.flat_share, A.fanout_max);
        CHECK_MSG(!A.good && !A.predicted_good && !A.measured_good && A.agree, "%s: %s", f[i],
                  A.reason);
        CHECK(A.flat_share > 0.99 && A.cost.q_binary > A.q_one_leaf - 0.02);
        CHECK(A.work_ratio > 0.95);
        CHECK(A.nfix >= 1 && strstr(A.fix[0], "flat-root") && strstr(A.fix[0], "--mesh-group") &&
              strstr(A.fix[0], "split"));
        /* No fix blames a grouping of far-apart triangles: there is none. */
        for (unsigned j = 0; j < A.nfix; j++)
            CHECK_MSG(!strstr(A.fix[j], "far apart"), "fix %u: %s", j, A.fix[j]);
        if (i == 0) {
            char path[128], a[256];
            snprintf(path, sizeof path, "/tmp/hs_audit_flat_%ld.glb", (long)getpid());
            hs_err err = {{0}};
            CHECK_OK(hs_gltf_save(fl, path, &err), &err);
            snprintf(a, sizeof a, "%s", path);
            int rc = run(a);
            CHECK_MSG(rc == 1, "exit %d", rc);
            CHECK_MSG(strstr(out_buf, "BAD") && strstr(out_buf, "flat-root") &&
                          strstr(out_buf, "--mesh-group 64"),
                      "%.600s", out_buf);
            const char *fx = strstr(out_buf, "what would fix it");
            printf("  hiersah audit %s: exit %d; %.*s", path, rc,
                   fx ? (int)(strstr(fx, "\n\n") ? strstr(fx, "\n\n") - fx + 1 : 400) : 0,
                   fx ? fx : "");
            snprintf(a, sizeof a, "%s --json", path);
            rc = run(a);
            CHECK(rc == 1 && json_valid(out_buf) && strstr(out_buf, "\"verdict\":\"bad\""));
            /* the suggested fix works: grouped by 64 in file order, it passes */
            snprintf(a, sizeof a, "%s --mesh-group 64", path);
            rc = run(a);
            remove(path);
            CHECK_MSG(rc == 0, "--mesh-group 64: exit %d: %.600s", rc, out_buf);
            const char *wk = strstr(out_buf, "measured on");
            printf("  with --mesh-group 64: exit %d (%.*s)\n", rc, wk ? (int)strcspn(wk, "\n") : 0,
                   wk ? wk : "");
        }
        hs_scene_free(fl);
    }
}

/* Wide but spatial: one node of 4,096 child nodes (small cubes on a grid),
 * F_I 4,096, far above the default a = 4 and any mesh here. Its fanout is
 * reported, but the verdict is good: the rule is not "F_I large" (the
 * flat figure is the node's fanout over n, 1/12 here) and the measured
 * build agrees. */
static void wide_spatial_passes(void) {
    hs_scene *s = wide_spatial(64);
    CHECK(s);
    int ok = audit(s, &A);
    hs_scene_free(s);
    CHECK(ok);
    printf("  wide spatial: %s (work %.3f, dq %+.4f, q_binary %.4f / %.4f, flat %.3f, F_I %u)\n",
           A.good ? "good" : "bad", A.work_ratio, A.dq, A.cost.q_binary, A.q_one_leaf, A.flat_share,
           A.fanout_max);
    CHECK_EQ_U(A.fanout_max, 4096);
    CHECK_MSG(A.good && A.predicted_good && A.measured_good && A.agree, "%s", A.reason);
    CHECK(strstr(A.by_fanout[0].path, "grid") && A.by_fanout[0].nchildren == 4096);
}

/* hs_scene_flatten keeps the geometry: the same world triangles (in the
 * same order, bit for bit, for triangles; the same count and bounds for
 * instances), one mesh under one node or every instance under one root;
 * views kept. `hiersah gen --flatten` writes it. */
static void flatten_modes(void) {
    hs_scene *s = family("conference", N);
    CHECK(s);
    hs_scene_stats st;
    hs_scene_stats_get(s, &st);
    hs_hier *h = NULL, *hf = NULL;
    hs_err err = {{0}};
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    hs_scene *ft = flatten_tris(s), *fi = flatten(s);
    CHECK(ft && fi);
    CHECK(ft->nmeshes == 1 && ft->nnodes == 1 && ft->nroots == 1 && ft->nviews == s->nviews);
    CHECK_OK(hs_scene_validate(ft, &err), &err);
    CHECK_OK(hs_hier_from_scene(ft, NULL, &hf, &err), &err);
    CHECK(hf->ntris == h->ntris && !memcmp(hf->tris, h->tris, (size_t)h->ntris * sizeof *h->tris));
    hs_hier_free(hf);
    CHECK_OK(hs_scene_validate(fi, &err), &err);
    CHECK(fi->nroots == 1 && fi->nodes[fi->roots[0]].nchildren == st.instances &&
          fi->nmeshes == s->nmeshes && fi->nviews == s->nviews);
    CHECK_OK(hs_hier_from_scene(fi, NULL, &hf, &err), &err);
    CHECK(hf->ntris == h->ntris && !memcmp(&hf->bounds, &h->bounds, sizeof h->bounds));
    hs_hier_free(hf);
    hs_hier_free(h);
    hs_scene_free(ft);
    hs_scene_free(fi);
    hs_scene_free(s);
    hs_flatten_mode m;
    CHECK(hs_flatten_parse("triangles", &m) && m == HS_FLATTEN_TRIANGLES);
    CHECK(hs_flatten_parse("instances", &m) && m == HS_FLATTEN_INSTANCES);
    CHECK(!hs_flatten_parse("meshes", &m));
    /* the command */
    char cmd[512];
    snprintf(cmd, sizeof cmd,
             "%s gen conference --n 20k --flatten triangles -o /tmp/hs_audit_gf_%ld.glb --json "
             "2>/dev/null",
             HS_HIERSAH_EXE, (long)getpid());
    FILE *p = popen(cmd, "r");
    size_t n = p ? fread(out_buf, 1, sizeof out_buf - 1, p) : 0;
    out_buf[n] = 0;
    CHECK(p && pclose(p) == 0);
    CHECK_MSG(json_valid(out_buf) && strstr(out_buf, "\"flatten\":\"triangles\""), "%s", out_buf);
    snprintf(cmd, sizeof cmd, "/tmp/hs_audit_gf_%ld.glb", (long)getpid());
    remove(cmd);
    snprintf(cmd, sizeof cmd, "%s gen conference --flatten meshes -o /tmp/x.glb 2>/dev/null",
             HS_HIERSAH_EXE);
    int rc = system(cmd);
    CHECK(WIFEXITED(rc) && WEXITSTATUS(rc) == 2);
}

static void bad_node_named(void) {
    hs_scene *s = family("courtyard", N);
    CHECK(s);
    hs_aabb b = bounds_of(s);
    CHECK(add_scattered(s, "bad-terrain", 3000, b));
    CHECK(audit(s, &A));
    hs_scene_free(s);
    CHECK_MSG(strstr(A.by_cost[0].path, "bad-terrain"), "worst: %s", A.by_cost[0].path);
    CHECK(A.by_cost[0].self_share > 0.3);
    int fixed = 0;
    for (unsigned i = 0; i < A.nfix; i++) fixed |= strstr(A.fix[i], "bad-terrain") != NULL;
    CHECK(fixed);
    /* one node of huge fanout */
    s = family("courtyard", N);
    CHECK(s);
    CHECK(add_wide(s, "wide-node", 60000, b));
    CHECK(audit(s, &A));
    hs_scene_free(s);
    CHECK_MSG(strstr(A.by_fanout[0].path, "wide-node"), "widest: %s", A.by_fanout[0].path);
    CHECK_EQ_U(A.by_fanout[0].nchildren, 60000);
    CHECK_MSG(!A.good && !A.predicted_good && A.agree, "%s", A.reason);
    int fixed2 = 0;
    for (unsigned i = 0; i < A.nfix; i++) fixed2 |= strstr(A.fix[i], "wide-node") != NULL;
    CHECK(fixed2);
}

/* The figures' prediction agrees with the measured build on every family
 * (at two seeds); only city may be borderline (its work ratio sits at
 * 0.91-0.95, near the 0.95 limit: docs/audit.md), and then the
 * measurement decides. */
static void verdict_agrees_families(void) {
    for (uint64_t seed = 1; seed <= 2; seed++)
        for (const char *const *f = hs_gen_families(); *f; f++) {
            uint64_t n = hs_gen_min_n(*f) > N ? hs_gen_min_n(*f) : N;
            hs_gen_params p = {*f, n, seed, 0, 0};
            hs_scene *s = NULL;
            hs_err err = {{0}};
            CHECK_OK(hs_gen(&p, &s, &err), &err);
            int ok = audit(s, &A);
            hs_scene_free(s);
            CHECK(ok);
            printf("  %-10s seed %llu: %s%s (work %.3f, dq %+.4f, net %llu; q_binary %.4f / %.4f, "
                   "flat %.3f)\n",
                   *f, (unsigned long long)seed, A.good ? "good" : "bad",
                   A.borderline ? " borderline" : "", A.work_ratio, A.dq,
                   (unsigned long long)A.hier.fallbacks, A.cost.q_binary, A.q_one_leaf,
                   A.flat_share);
            CHECK_MSG(A.agree, "%s: %s", *f, A.reason);
            CHECK_MSG(!A.borderline || !strcmp(*f, "city"), "%s borderline: %s", *f, A.reason);
            if (!A.borderline) CHECK_MSG(A.predicted_good == A.measured_good, "%s", *f);
        }
}

static void duplicates_exact(void) {
    hs_scene *s = family("courtyard", N);
    CHECK(s);
    CHECK(audit(s, &A));
    CHECK_EQ_U(A.duplicates, 0);
    /* a scene node's own mesh instanced a second time by an identity child */
    hs_hier *h = NULL;
    hs_err err = {{0}};
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    uint32_t m = HS_NONE, parent = HS_NONE;
    for (uint32_t i = 1; i < h->nnodes && m == HS_NONE; i++) {
        const hs_hnode *k = &h->nodes[i], *p = &h->nodes[k->parent];
        if (k->kind == HS_HNODE_MESH && p->kind == HS_HNODE_SCENE &&
            s->nodes[p->src].mesh == k->src)
            m = k->src, parent = p->src;
    }
    hs_hier_free(h);
    CHECK(m != HS_NONE);
    hs_scene_stats before, after;
    hs_scene_stats_get(s, &before);
    uint32_t twin = hs_scene_add_node(s, "twin", NULL, m);
    CHECK(twin != HS_NONE && hs_scene_add_child(s, parent, twin) == HS_OK);
    hs_scene_stats_get(s, &after);
    uint64_t inst = after.instances - before.instances; /* one per instance of parent */
    CHECK(inst >= 1);
    CHECK(audit(s, &A));
    CHECK_EQ_U(A.duplicates, inst * s->meshes[m].ntris);
    int named = 0;
    for (unsigned i = 0; i < A.nfix; i++) named |= strstr(A.fix[i], "duplicate") != NULL;
    CHECK_MSG(named, "%u fixes, first: %s", A.nfix, A.nfix ? A.fix[0] : "");
    hs_scene_free(s);
    /* hard: zero-area triangles counted as the hierarchy counts them */
    s = family("hard", N);
    CHECK(s);
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    uint32_t deg = h->degenerate;
    hs_hier_free(h);
    CHECK(audit(s, &A));
    hs_scene_free(s);
    CHECK(deg > 0 && A.degenerate == deg && A.duplicates > 0 && A.non_finite == 0);
}

/* The fix the audit suggests for courtyard's big mesh leaves (--mesh-group)
 * lowers the hierarchy's cost and the measured work. */
static void mesh_group_fix(void) {
    hs_scene *s = family("courtyard", N);
    CHECK(s);
    CHECK(audit(s, &A));
    int says = 0;
    for (unsigned i = 0; i < A.nfix; i++) says |= strstr(A.fix[i], "--mesh-group 64") != NULL;
    double wr = A.work_ratio, qb = A.cost.q_binary;
    hs_hier *h = NULL;
    hs_err err = {{0}};
    hs_hier_opts ho = {64};
    hs_status st = hs_hier_from_scene(s, &ho, &h, &err);
    hs_audit_opts o;
    hs_audit_opts_default(&o);
    if (st == HS_OK) st = hs_audit_run(&o, h, s, &A, &err);
    hs_hier_free(h);
    hs_scene_free(s);
    CHECK_OK(st, &err);
    CHECK(says);
    CHECK_MSG(A.good && A.work_ratio < wr - 0.05 && A.cost.q_binary < qb - 0.05,
              "work %.3f -> %.3f, q_binary %.4f -> %.4f", wr, A.work_ratio, qb, A.cost.q_binary);
}

static void sample_valid(void) {
    hs_scene *s = family("conference", N);
    hs_hier *h = NULL, *x = NULL;
    hs_err err = {{0}};
    CHECK(s);
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    hs_scene_free(s);
    CHECK_OK(hs_audit_sample(h, 1, 1, &x, &err), &err);
    CHECK(tu_hier_hash(x) == tu_hier_hash(h));
    hs_hier_free(x);
    /* every 3rd node holding triangles, every 7th of their triangles */
    uint32_t owners = 0, expect = 0;
    for (uint32_t i = 0; i < h->nnodes; i++)
        if (h->nodes[i].ndirect && owners++ % 3 == 0) expect += (h->nodes[i].ndirect + 6) / 7;
    CHECK_OK(hs_audit_sample(h, 3, 7, &x, &err), &err);
    CHECK_OK(hs_hier_validate(x, &err), &err);
    CHECK_EQ_U(x->ntris, expect);
    CHECK(x->nnodes < h->nnodes && x->nnodes > 0);
    /* the first node holding triangles (kept): its triangles 0, 7, 14 come
     * after the kept triangles of the kept nodes stored before it */
    uint32_t first = 0, at = 0;
    while (!h->nodes[first].ndirect) first++;
    owners = 0;
    for (uint32_t i = 0; i < h->nnodes; i++)
        if (h->nodes[i].ndirect && owners++ % 3 == 0 &&
            h->nodes[i].prim_first < h->nodes[first].prim_first)
            at += (h->nodes[i].ndirect + 6) / 7;
    for (uint32_t t = 0; t < 3 && 7 * t < h->nodes[first].ndirect; t++)
        CHECK(!memcmp(&x->tris[at + t], &h->tris[h->nodes[first].prim_first + 7 * t],
                      sizeof x->tris[0]));
    hs_hier_free(x);
    /* the audit builds over a sample when n exceeds build_n */
    hs_audit_opts o;
    hs_audit_opts_default(&o);
    o.build_n = 5000;
    CHECK_OK(hs_audit_run(&o, h, NULL, &A, &err), &err);
    CHECK_MSG(A.built && A.build_node_stride == 2 && A.build_stride == 2 && A.build_tris < N / 2 &&
                  A.build_tris > N / 8,
              "strides %u %u, %u triangles", A.build_node_stride, A.build_stride, A.build_tris);
    o.build_n = 0;
    CHECK_OK(hs_audit_run(&o, h, NULL, &A, &err), &err);
    CHECK(!A.built && A.good == A.predicted_good);
    o.worst = 0;
    CHECK(hs_audit_run(&o, h, NULL, &A, &err) == HS_ERR_INPUT);
    hs_hier_free(h);
}

/* ==== the command ======================================================= */

static int run(const char *args) {
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "%s audit %s 2>/dev/null", HS_HIERSAH_EXE, args);
    FILE *p = popen(cmd, "r");
    if (!p) return -1;
    size_t n = fread(out_buf, 1, sizeof out_buf - 1, p);
    out_buf[n] = 0;
    int st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void command(void) {
    CHECK(run("--family courtyard --n 20k --json") == 0);
    CHECK(json_valid(out_buf) && strstr(out_buf, "\"verdict\":\"good\""));
    CHECK(run("--family random --n 20k --json") == 1);
    CHECK(json_valid(out_buf) && strstr(out_buf, "\"verdict\":\"bad\""));
    CHECK(run("--family random --n 20k") == 1 && strstr(out_buf, "audit of random: BAD"));
    CHECK(run("--family courtyard --n 20k --build-n 0 --json") == 0 &&
          strstr(out_buf, "\"build\":null"));
    /* a file made bad in one node is named in the JSON */
    char path[128];
    snprintf(path, sizeof path, "/tmp/hs_audit_%ld.glb", (long)getpid());
    hs_scene *s = family("courtyard", N);
    CHECK(s && add_scattered(s, "bad-terrain", 3000, bounds_of(s)));
    hs_err err = {{0}};
    CHECK_OK(hs_gltf_save(s, path, &err), &err);
    hs_scene_free(s);
    char a[256];
    snprintf(a, sizeof a, "%s --json", path);
    int rc = run(a);
    remove(path);
    CHECK(rc == 0 || rc == 1);
    CHECK(json_valid(out_buf));
    CHECK_MSG(strstr(out_buf, "\"worst_cost\":[{\"node\":") &&
                  strstr(out_buf, "\"name\":\"bad-terrain\""),
              "%.300s", out_buf);
    /* bad input and usage */
    CHECK(run("/nonexistent/x.glb") == 2 && !out_buf[0]);
    CHECK(run("--family courtyard --n 20k --worst 0") == 2 && !out_buf[0]);
    CHECK(run("--family courtyard --n 20k --kd scan") == 2 && !out_buf[0]);
    CHECK(run("") == 2);
    CHECK(run("--help") == 0 && strstr(out_buf, "usage: hiersah audit"));
}

HS_TEST_MAIN({"good_families", good_families}, {"random_fails", random_fails},
             {"flattened_measured", flattened_measured}, {"flattened_fails", flattened_fails},
             {"flatten_modes", flatten_modes}, {"wide_spatial_passes", wide_spatial_passes},
             {"bad_node_named", bad_node_named},
             {"verdict_agrees_families", verdict_agrees_families},
             {"duplicates_exact", duplicates_exact}, {"mesh_group_fix", mesh_group_fix},
             {"sample_valid", sample_valid}, {"command", command})
