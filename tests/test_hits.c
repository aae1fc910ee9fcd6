/* tests/test_hits.c: per-pixel hit files (analysis/hits.h) and `check
 * hits` (proofs_check/claim_hits.h): round trip, strict reading of
 * malformed files, and the exact verdicts on hits made right and made
 * wrong on purpose. */
#include "runcli.h" /* first: it sets _POSIX_C_SOURCE */

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "analysis/hits.h"
#include "builders/accel.h"
#include "builders/view_trace.h"
#include "check.h"
#include "kd_testlib.h"
#include "proofs_check/claim_hits.h"
#include "proofs_check/exact.h"

/* A 10 x 10 ground of 32 triangles at z = 0, and one triangle at z = 1
 * instanced twice at the same place (two identical world triangles: an
 * exact tie wherever it is hit). */
static hs_scene *scene(void) {
    hs_scene *s = hs_scene_new();
    tl_mesh g = {0}, b = {0};
    for (int y = 0; y <= 4; y++)
        for (int x = 0; x <= 4; x++) tl_vert(&g, 2.5 * x, 2.5 * y, 0);
    for (int y = 0; y < 4; y++)
        for (int x = 0; x < 4; x++) {
            uint32_t v = (uint32_t)(5 * y + x);
            tl_tri(&g, v, v + 1, v + 6);
            tl_tri(&g, v, v + 6, v + 5);
        }
    tl_tri(&b, tl_vert(&b, 2, 2, 1), tl_vert(&b, 8, 3, 1), tl_vert(&b, 4, 8, 1));
    uint32_t mg = tl_mesh_add(s, &g, "ground"), mb = tl_mesh_add(s, &b, "top");
    double id[16];
    hs_mat_identity(id);
    uint32_t root = hs_scene_add_node(s, "root", id, HS_NONE);
    hs_scene_add_child(s, root, hs_scene_add_node(s, "g", id, mg));
    hs_scene_add_child(s, root, hs_scene_add_node(s, "b1", id, mb));
    hs_scene_add_child(s, root, hs_scene_add_node(s, "b2", id, mb));
    hs_scene_add_root(s, root);
    return s;
}

static const hs_view cam = {"camera", {5, 5, 12}, {5, 5, 0}, {0, 1, 0}, 60, 0};

/* hs_hits of the view traced through builder k over h. */
static int traced(const hs_hier *h, const char *k, uint32_t w, uint32_t hh, hs_hits *out) {
    hs_err err;
    hs_accel_params p;
    const hs_accel_builder *b = hs_accel_builder_find(NULL, k);
    if (!b) return 0;
    hs_accel_params_default(b, &p);
    hs_accel *a = NULL;
    if (hs_accel_build(b, h, &p, NULL, &a, &err) != HS_OK) return 0;
    hs_hit *hits = malloc(sizeof *hits * w * hh);
    int ok = hits && hs_view_trace(a, &cam, w, hh, 1, hits, NULL, NULL, NULL, &err) == HS_OK &&
             hs_hits_init(out, w, hh, k, &cam, &err) == HS_OK;
    for (uint32_t i = 0; ok && i < w * hh; i++)
        if (hits[i].prim != HS_NONE) {
            out->prim[i] = (int32_t)hits[i].prim;
            out->t[i] = hits[i].t;
        }
    free(hits);
    hs_accel_free(a);
    return ok;
}

static void round_trip(void) {
    hs_scene *s = scene();
    hs_hier *h = tl_hier(s, 0);
    CHECK(h);
    hs_hits a, b;
    CHECK(traced(h, "sort", 32, 24, &a));
    const char *dir = rc_tmpdir("hits");
    char path[300];
    snprintf(path, sizeof path, "%s/a.txt", dir);
    hs_err err;
    CHECK_OK(hs_hits_write(path, &a, &err), &err);
    CHECK_OK(hs_hits_read(path, &b, &err), &err);
    CHECK(b.w == 32 && b.h == 24 && !strcmp(b.builder, "sort"));
    CHECK(!memcmp(b.view.eye, cam.eye, sizeof cam.eye) && b.view.fov_y == cam.fov_y);
    uint32_t hits = 0;
    for (uint32_t i = 0; i < 32 * 24; i++) {
        CHECK(a.prim[i] == b.prim[i]);
        CHECK(a.t[i] == b.t[i] || (isinf(a.t[i]) && isinf(b.t[i])));
        hits += a.prim[i] >= 0;
    }
    CHECK(hits > 100 && hits < 32 * 24); /* the view sees the scene and past it */
    hs_hits_free(&a);
    hs_hits_free(&b);
    rc_rmdir(dir);
    hs_hier_free(h);
    hs_scene_free(s);
}

/* Writes text to dir/name and returns 1 if hs_hits_read refuses it with a
 * message that contains want. */
static int refused(const char *dir, const char *name, const char *text, const char *want) {
    char path[300];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    if (!f) return 0;
    fputs(text, f);
    fclose(f);
    hs_hits x;
    hs_err err = {{0}};
    hs_status st = hs_hits_read(path, &x, &err);
    if (st == HS_OK) {
        hs_hits_free(&x);
        fprintf(stderr, "%s: read without an error\n", name);
        return 0;
    }
    if (!strstr(err.msg, want) || !strstr(err.msg, path)) {
        fprintf(stderr, "%s: message '%s' lacks '%s' or the path\n", name, err.msg, want);
        return 0;
    }
    return x.prim == NULL;
}

#define HDR "# hiersah-hits 1 width 2 height 1 builder sort camera 0,0,5,0,0,0,0,1,0,60\n"

static void malformed(void) {
    const char *dir = rc_tmpdir("hitsbad");
    CHECK(refused(dir, "empty", "", "empty file"));
    CHECK(refused(dir, "magic", "# hiersah-hits 2 width 2 height 1\n", ":1: not a hiersah-hits"));
    CHECK(refused(dir, "cam9",
                  "# hiersah-hits 1 width 2 height 1 builder sort camera 0,0,5,0,0,0,0,1,0\n",
                  ":1: the camera needs 10"));
    CHECK(refused(dir, "camnan",
                  "# hiersah-hits 1 width 2 height 1 builder sort camera 0,0,5,0,0,nan,0,1,0,60\n",
                  ":1: camera value 6"));
    CHECK(refused(dir, "eye_is_target",
                  "# hiersah-hits 1 width 2 height 1 builder s camera 0,0,0,0,0,0,0,1,0,60\n",
                  ":1: camera"));
    CHECK(
        refused(dir, "huge",
                "# hiersah-hits 1 width 40000 height 40000 builder s camera 0,0,5,0,0,0,0,1,0,60\n",
                "limit"));
    CHECK(refused(dir, "short", HDR "0 -1 inf\n", ":3: the file ends after 1 of 2"));
    CHECK(refused(dir, "order", HDR "1 -1 inf\n0 -1 inf\n", ":2: pixel 1 where pixel 0"));
    CHECK(refused(dir, "extra", HDR "0 -1 inf\n1 -1 inf\n2 -1 inf\n", ":4: text after"));
    CHECK(refused(dir, "prim", HDR "0 -2 inf\n1 -1 inf\n", ":2: not a pixel record"));
    CHECK(refused(dir, "t_neg", HDR "0 3 -1.5\n1 -1 inf\n", ":2: not a pixel record"));
    CHECK(refused(dir, "t_nan", HDR "0 3 nan\n1 -1 inf\n", ":2: not a pixel record"));
    CHECK(refused(dir, "miss_t", HDR "0 -1 2.5\n1 -1 inf\n", ":2: a miss (-1) must"));
    CHECK(refused(dir, "hit_inf", HDR "0 4 inf\n1 -1 inf\n", ":2: a miss (-1) must"));
    CHECK(refused(dir, "junk", HDR "0 4 2.5 x\n1 -1 inf\n", ":2: not a pixel record"));
    /* not regular files: a directory, and a FIFO with no writer (must not
     * block) */
    hs_hits x;
    hs_err err;
    CHECK(hs_hits_read(dir, &x, &err) == HS_ERR_IO && strstr(err.msg, "not a regular file"));
    char fifo[300];
    snprintf(fifo, sizeof fifo, "%s/fifo", dir);
    CHECK(mkfifo(fifo, 0600) == 0);
    CHECK(hs_hits_read(fifo, &x, &err) == HS_ERR_IO && strstr(err.msg, "not a regular file"));
    /* and a good one of the same shape reads */
    char good[300];
    snprintf(good, sizeof good, "%s/good", dir);
    FILE *f = fopen(good, "w");
    CHECK(f);
    fputs(HDR "0 4 2.5\n1 -1 inf\n", f);
    fclose(f);
    CHECK_OK(hs_hits_read(good, &x, &err), &err);
    CHECK(x.prim[0] == 4 && x.t[0] == 2.5f && x.prim[1] == -1);
    hs_hits_free(&x);
    rc_rmdir(dir);
}

/* The pixel index of the first hit of prim p in a (or -1). */
static long first_of(const hs_hits *a, int32_t p) {
    for (uint32_t i = 0; i < a->w * a->h; i++)
        if (a->prim[i] == p) return (long)i;
    return -1;
}

static void verdicts(void) {
    hs_scene *s = scene();
    hs_hier *h = tl_hier(s, 0);
    CHECK(h);
    CHECK_EQ_U(h->ntris, 34);
    /* the top triangle twice, as the last two primitives (depth-first) */
    CHECK(!memcmp(&h->tris[32], &h->tris[33], sizeof h->tris[32]));
    const char *builders[] = {"sort", "hier-scan", "bvh-binned"};
    hs_claim_hits_opts o;
    hs_claim_hits_opts_default(&o);
    o.sample = 1u << 20; /* every pixel */
    hs_err err;
    for (int k = 0; k < 3; k++) {
        hs_hits a;
        CHECK(traced(h, builders[k], 32, 24, &a));
        hs_claim_hits x;
        hs_check_result r;
        CHECK_OK(hs_claim_hits_run(h, &a, NULL, &o, "test", &x, &r, &err), &err);
        CHECK_MSG(r.verdict == HS_VERDICT_HOLDS, "%s: %s", builders[k], r.reason);
        CHECK_EQ_U(x.judged, 32 * 24);
        CHECK_EQ_U(x.count[0][HS_HJ_EXACT], 32 * 24);
        hs_claim_hits_free(&x);
        hs_check_free(&r);
        hs_hits_free(&a);
    }
    /* made wrong on purpose, one pixel each */
    hs_hits a, b;
    CHECK(traced(h, "sort", 32, 24, &a));
    CHECK(traced(h, "sort", 32, 24, &b));
    long top = first_of(&a, 32), ground = first_of(&a, 0), miss = first_of(&a, -1);
    CHECK(top >= 0 && ground >= 0 && miss >= 0);
    CHECK(first_of(&a, 33) < 0); /* the tie goes to the lower index */
    b.prim[top] = 33;            /* the other member of the tie */
    /* a ground triangle behind the top one on that ray */
    hs_camera c;
    CHECK_OK(hs_camera_init(&c, &cam, 32, 24, &err), &err);
    long farther = -1;
    int32_t behind = -1;
    for (uint32_t i = 0; i < 32 * 24 && behind < 0; i++) {
        if (a.prim[i] != 32 || (long)i == top) continue;
        hs_ray ray = hs_camera_ray(&c, i % 32, i / 32);
        for (int32_t g = 0; g < 32 && behind < 0; g++) {
            hs_exact_rt rt;
            CHECK_OK(hs_exact_ray_tri(&ray, &h->tris[g], &rt, &err), &err);
            if (rt.hit && !rt.degenerate && rt.edge_dist > 1e-3) {
                farther = (long)i;
                behind = g;
            }
        }
    }
    CHECK(behind >= 0);
    b.prim[farther] = behind;
    b.t[farther] = 19.0f;
    long hit2 = first_of(&a, 5);
    CHECK(hit2 >= 0 && hit2 != ground);
    b.prim[ground] = -1; /* false miss */
    b.t[ground] = INFINITY;
    b.prim[miss] = 7; /* false hit: that ray leaves the scene */
    b.t[miss] = 30.0f;
    b.prim[hit2] = 31; /* false hit: a ground triangle elsewhere */
    for (int order = 0; order < 2; order++) {
        const hs_hits *first = order ? &b : &a, *second = order ? &a : &b;
        hs_claim_hits x;
        hs_check_result r;
        o.sample = 0; /* only the differing pixels */
        CHECK_OK(hs_claim_hits_run(h, first, second, &o, "test", &x, &r, &err), &err);
        CHECK_EQ_U(x.differ, 5);
        CHECK_EQ_U(x.judged, 5);
        const uint64_t *cb = x.count[order ? 0 : 1], *ca = x.count[order ? 1 : 0];
        CHECK_EQ_U(ca[HS_HJ_EXACT], 5);
        CHECK_EQ_U(cb[HS_HJ_TIE_OTHER], 1);
        CHECK_EQ_U(cb[HS_HJ_FARTHER], 1);
        CHECK_EQ_U(cb[HS_HJ_FALSE_MISS], 1);
        CHECK_EQ_U(cb[HS_HJ_FALSE_HIT], 2);
        CHECK(x.gap_max[order ? 0 : 1] > 0.01); /* 1 to 0 in height, seen from 12 */
        CHECK_EQ_U(x.nlist, 5);
        /* the wrong file first fails, the right one first holds */
        CHECK_MSG(r.verdict == (order ? HS_VERDICT_FAILS : HS_VERDICT_HOLDS), "%s", r.reason);
        hs_claim_hits_free(&x);
        hs_check_free(&r);
    }
    /* a tie_other alone holds */
    hs_hits_free(&b);
    CHECK(traced(h, "sort", 32, 24, &b));
    b.prim[top] = 33;
    hs_claim_hits x;
    hs_check_result r;
    CHECK_OK(hs_claim_hits_run(h, &b, &a, &o, "test", &x, &r, &err), &err);
    CHECK(r.verdict == HS_VERDICT_HOLDS && x.count[0][HS_HJ_TIE_OTHER] == 1);
    hs_claim_hits_free(&x);
    hs_check_free(&r);
    /* files that do not fit */
    b.prim[top] = 34;
    CHECK(hs_claim_hits_run(h, &b, NULL, &o, "test", &x, &r, &err) == HS_ERR_INPUT);
    CHECK(r.verdict == HS_VERDICT_BAD_INPUT && strstr(err.msg, "primitive 34"));
    hs_claim_hits_free(&x);
    hs_check_free(&r);
    b.prim[top] = 32;
    b.view.fov_y = 61;
    CHECK(hs_claim_hits_run(h, &a, &b, &o, "test", &x, &r, &err) == HS_ERR_INPUT);
    CHECK(r.verdict == HS_VERDICT_BAD_INPUT);
    hs_claim_hits_free(&x);
    hs_check_free(&r);
    hs_hits_free(&a);
    hs_hits_free(&b);
    hs_hier_free(h);
    hs_scene_free(s);
}

/* The verb: trace --hits-out, check hits; a corrupted copy fails; bad
 * files exit 2 naming the file. */
static void command(void) {
    const char *dir = rc_tmpdir("hitscli");
    char cmd[2048];
    snprintf(cmd, sizeof cmd,
             "cd %s && $H trace --family soup --n 3000 --kd sort --view near --res 24x16 "
             "--hits-out a.txt >/dev/null && $H check hits --family soup --n 3000 --hits a.txt "
             "--sample 100000",
             dir);
    CHECK_MSG(rc_sh(cmd) == 0, "%s%s", rc_out, rc_err);
    CHECK(strstr(rc_out, "HOLDS") && strstr(rc_out, "judged                       384 pixels"));
    /* the first hit line made a miss */
    snprintf(cmd, sizeof cmd,
             "cd %s && awk 'NR>1 && $2 != -1 && !d {print $1, -1, \"inf\"; d=1; next} {print}' "
             "a.txt > b.txt && $H check hits --family soup --n 3000 --hits b.txt --hits a.txt "
             "--sample 0 --json",
             dir);
    CHECK_MSG(rc_sh(cmd) == 1, "%s%s", rc_out, rc_err);
    CHECK(strstr(rc_out, "\"verdict\":\"fails\"") && strstr(rc_out, "\"a_false_miss\":1") &&
          strstr(rc_out, "\"record\":\"pixel\"") && strstr(rc_out, "\"a_verdict\":\"false_miss\""));
    snprintf(cmd, sizeof cmd,
             "cd %s && sed '3s/^1 /7 /' a.txt > c.txt && $H check hits --family soup --n 3000 "
             "--hits c.txt",
             dir);
    CHECK_MSG(rc_sh(cmd) == 2, "%s%s", rc_out, rc_err);
    CHECK(strstr(rc_err, "c.txt:3: pixel 7 where pixel 1 was due"));
    snprintf(cmd, sizeof cmd, "cd %s && $H check hits --family soup --n 3000 --hits %s", dir, dir);
    CHECK_MSG(rc_sh(cmd) == 2 && strstr(rc_err, "not a regular file"), "%s", rc_err);
    snprintf(cmd, sizeof cmd, "cd %s && $H check hits --family soup --n 3000", dir);
    CHECK_MSG(rc_sh(cmd) == 2 && strstr(rc_err, "no --hits"), "%s", rc_err);
    rc_rmdir(dir);
}

HS_TEST_MAIN({"round_trip", round_trip}, {"malformed", malformed}, {"verdicts", verdicts},
             {"command", command})
