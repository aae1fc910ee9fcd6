/* tests/test_anim.c: BVHs of an animation frame made from the previous
 * frame's (builders/bvh_temporal.c: bvh-refit, bvh-temporal) and the
 * driver that compares them with scratch builds (analysis/anim.h,
 * `hiersah anim`): refit keeps the previous topology and leaves with this
 * frame's boxes; both validate and agree with brute force on this frame's
 * rays; their work is counted (refits, prims_touched) and far below a
 * scratch build; temporal stays close to scratch in C_SAM over a run of
 * frames where refit drifts; bad previous structures are refused; without
 * one they build from scratch; the driver's rows, summary and JSON; the
 * command end to end. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <string.h>
#include <sys/wait.h>

#include "analysis/anim.h"
#include "analysis/metrics.h"
#include "builders/accel.h"
#include "check.h"
#include "jsonv.h"
#include "scenes/gen.h"

#define N 20000

static hs_hier *frame(uint32_t t, hs_scene **s) {
    hs_gen_params gp = {"anim", N, 5, 0, 0};
    hs_err err;
    hs_hier *h = NULL;
    *s = NULL;
    if (hs_gen_frame(&gp, t, s, &err) != HS_OK || hs_hier_from_scene(*s, NULL, &h, &err) != HS_OK) {
        fprintf(stderr, "frame %u: %s\n", t, err.msg);
        return NULL;
    }
    return h;
}

static const hs_accel_builder *B(const char *name) { return hs_accel_builder_find("bvh", name); }

static double csam(const hs_accel *a) {
    hs_kd_cost c;
    hs_err err;
    hs_sah s = hs_sah_default();
    return hs_metrics_cost(a, &s, &c, &err) == HS_OK ? c.c_sam : NAN;
}

/* Rays from above the scene down at random points, and along the axes. */
static unsigned bad_rays(hs_accel *a, const hs_hier *h) {
    hs_rng rng;
    hs_rng_seed(&rng, 11);
    unsigned bad = 0;
    for (int i = 0; i < 400; i++) {
        hs_ray r;
        memset(&r, 0, sizeof r);
        const hs_tri *t = &h->tris[hs_rng_below(&rng, h->ntris)];
        hs_vec3 c = {(t->v[0].x + t->v[1].x + t->v[2].x) / 3,
                     (t->v[0].y + t->v[1].y + t->v[2].y) / 3,
                     (t->v[0].z + t->v[1].z + t->v[2].z) / 3};
        int ax = i % 4;
        r.org = c;
        if (ax == 3) {
            r.org.y = h->bounds.hi.y + 5;
            r.dir = (hs_vec3){(float)hs_rng_range(&rng, -0.2, 0.2), -1,
                              (float)hs_rng_range(&rng, -0.2, 0.2)};
        } else {
            float *o = ax == 0 ? &r.org.x : (ax == 1 ? &r.org.y : &r.org.z);
            float *d = ax == 0 ? &r.dir.x : (ax == 1 ? &r.dir.y : &r.dir.z);
            *o = hs_vget(h->bounds.lo, ax) - 1;
            *d = 1;
        }
        r.tmin = 0;
        r.tmax = INFINITY;
        hs_hit x, y;
        int kx = hs_accel_intersect(a, &r, &x, NULL), ky = hs_brute_intersect(h, &r, &y);
        bad += kx != ky || x.prim != y.prim || (ky && x.t != y.t);
    }
    return bad;
}

/* Walks two BVHs side by side: the same shape and the same leaves. */
static int same_shape(const hs_accel *x, const hs_accel *y) {
    hs_accel_node sx[256], sy[256];
    int sp = 0;
    sx[sp] = hs_accel_root(x), sy[sp] = hs_accel_root(y), sp++;
    hs_err err;
    while (sp) {
        sp--;
        hs_accel_node a = sx[sp], b = sy[sp];
        hs_accel_node_info ia, ib;
        if (hs_accel_node_get(x, &a, &ia, &err) != HS_OK ||
            hs_accel_node_get(y, &b, &ib, &err) != HS_OK || ia.kind != ib.kind)
            return 0;
        if (ia.kind == HS_ACCEL_LEAF) {
            if (ia.nprims != ib.nprims || memcmp(ia.prims, ib.prims, ia.nprims * 4)) return 0;
            continue;
        }
        if (ia.nchildren != ib.nchildren || sp + 2 > 256) return 0;
        for (uint32_t c = 0; c < ia.nchildren; c++)
            sx[sp] = ia.child[c], sy[sp] = ib.child[c], sp++;
    }
    return 1;
}

static void refit_keeps_topology(void) {
    hs_scene *s0, *s1;
    hs_hier *h0 = frame(0, &s0), *h1 = frame(7, &s1);
    CHECK(h0 && h1);
    hs_err err;
    hs_accel *a0 = NULL, *a1 = NULL, *sc = NULL;
    hs_counters c0, c1;
    memset(&c0, 0, sizeof c0);
    memset(&c1, 0, sizeof c1);
    CHECK_OK(hs_accel_build(B("bvh-binned"), h0, NULL, &c0, &a0, &err), &err);
    hs_accel_params p;
    hs_accel_params_default(B("bvh-refit"), &p);
    p.prev = a0;
    CHECK_OK(hs_accel_build(B("bvh-refit"), h1, &p, &c1, &a1, &err), &err);
    CHECK_OK(hs_accel_validate(a1, &err), &err);
    CHECK(a1->hier == h1 && !strcmp(hs_accel_name(a1), "bvh-refit") && !a1->params.prev);
    CHECK(same_shape(a0, a1));
    hs_accel_stats st0, st1;
    hs_accel_stats_get(a0, &st0);
    hs_accel_stats_get(a1, &st1);
    CHECK_EQ_U(st1.nodes, st0.nodes);
    CHECK_EQ_U(c1.refits, st1.nodes);
    CHECK_EQ_U(c1.prims_touched, h1->ntris);
    CHECK_EQ_U(hs_counters_work(&c1), st1.nodes + h1->ntris);
    CHECK(hs_counters_work(&c1) * 20 < hs_counters_work(&c0));
    CHECK_EQ_U(bad_rays(a1, h1), 0);
    /* The previous frame's boxes would miss this frame's triangles. */
    CHECK(bad_rays(a0, h1) > 0);
    /* Scratch on the same frame: refit is no better. */
    CHECK_OK(hs_accel_build(B("bvh-binned"), h1, NULL, NULL, &sc, &err), &err);
    printf("refit C_SAM %.4f, scratch %.4f, frame 0 %.4f\n", csam(a1), csam(sc), csam(a0));
    CHECK(csam(a1) >= 0.98 * csam(sc));
    hs_accel_free(sc);
    hs_accel_free(a1);
    hs_accel_free(a0);
    hs_hier_free(h0);
    hs_hier_free(h1);
    hs_scene_free(s0);
    hs_scene_free(s1);
}

/* Over 24 frames: temporal chained on itself stays within 6% of scratch
 * in C_SAM on average (10% at worst, at 20k triangles) with far less work, where refit
 * chained on itself drifts further; both stay exact. */
static void temporal_chain(void) {
    hs_err err;
    hs_scene *s;
    hs_hier *h = frame(0, &s), *hp = NULL;
    hs_scene *sp = NULL;
    CHECK(h);
    hs_accel *tmp = NULL, *ref = NULL;
    CHECK_OK(hs_accel_build(B("bvh-binned"), h, NULL, NULL, &tmp, &err), &err);
    CHECK_OK(hs_accel_build(B("bvh-binned"), h, NULL, NULL, &ref, &err), &err);
    double worst_t = 0, worst_r = 0, sum_t = 0, sum_w = 0;
    const uint32_t frames = 24;
    for (uint32_t t = 1; t <= frames; t++) {
        hs_hier_free(hp);
        hs_scene_free(sp);
        hp = h;
        sp = s;
        h = frame(t, &s);
        CHECK(h);
        hs_accel_params pt, pr;
        hs_accel_params_default(B("bvh-temporal"), &pt);
        hs_accel_params_default(B("bvh-refit"), &pr);
        pt.prev = tmp;
        pr.prev = ref;
        hs_counters ct, cs;
        memset(&ct, 0, sizeof ct);
        memset(&cs, 0, sizeof cs);
        hs_accel *nt = NULL, *nr = NULL, *sc = NULL;
        CHECK_OK(hs_accel_build(B("bvh-temporal"), h, &pt, &ct, &nt, &err), &err);
        CHECK_OK(hs_accel_build(B("bvh-refit"), h, &pr, NULL, &nr, &err), &err);
        CHECK_OK(hs_accel_build(B("bvh-binned"), h, NULL, &cs, &sc, &err), &err);
        CHECK_OK(hs_accel_validate(nt, &err), &err);
        CHECK_OK(hs_accel_validate(nr, &err), &err);
        CHECK(ct.refits > 0 && cs.refits == 0);
        double rt = csam(nt) / csam(sc), rr = csam(nr) / csam(sc),
               w = (double)hs_counters_work(&cs) / (double)hs_counters_work(&ct);
        if (rt > worst_t) worst_t = rt;
        if (rr > worst_r) worst_r = rr;
        sum_t += rt;
        sum_w += w;
        if (t % 8 == 0) {
            CHECK_EQ_U(bad_rays(nt, h), 0);
            CHECK_EQ_U(bad_rays(nr, h), 0);
        }
        hs_accel_free(sc);
        hs_accel_free(tmp);
        hs_accel_free(ref);
        tmp = nt;
        ref = nr;
    }
    printf("%u frames: temporal C_SAM mean %.4f, worst %.4f of scratch, refit worst %.4f; "
           "temporal work %.2fx less on average\n",
           frames, sum_t / frames, worst_t, worst_r, sum_w / frames);
    CHECK(sum_t / frames < 1.06 && worst_t < 1.10); /* 20k; 100k: README */
    CHECK(worst_r > worst_t);
    CHECK(sum_w / frames > 3);
    hs_accel_free(tmp);
    hs_accel_free(ref);
    hs_hier_free(hp);
    hs_scene_free(sp);
    hs_hier_free(h);
    hs_scene_free(s);
}

static void prev_refused(void) {
    hs_scene *s0, *s1, *s2;
    hs_hier *h0 = frame(0, &s0), *h1 = frame(1, &s1);
    hs_gen_params gp = {"anim", N + 100, 5, 0, 0};
    hs_err err;
    hs_hier *h2 = NULL;
    CHECK_OK(hs_gen(&gp, &s2, &err), &err);
    CHECK_OK(hs_hier_from_scene(s2, NULL, &h2, &err), &err);
    hs_accel *kd = NULL, *lazy = NULL, *other = NULL, *out = NULL, *inst = NULL, *wide = NULL;
    CHECK_OK(hs_accel_build(hs_accel_builder_find("kd", "sort"), h0, NULL, NULL, &kd, &err), &err);
    /* Structures of other layouts: before the check on the ops, bvh-refit
     * read bvh-instanced's two levels as an hs_bvh ("an unbuilt node in a
     * built BVH", garbage read). */
    CHECK_OK(hs_accel_build(B("bvh-instanced"), h0, NULL, NULL, &inst, &err), &err);
    CHECK_OK(hs_accel_build(B("bvh4-binned"), h0, NULL, NULL, &wide, &err), &err);
    hs_accel_params lp;
    hs_accel_params_default(B("bvh-binned"), &lp);
    lp.lazy = 1;
    CHECK_OK(hs_accel_build(B("bvh-binned"), h0, &lp, NULL, &lazy, &err), &err);
    CHECK_OK(hs_accel_build(B("bvh-binned"), h2, NULL, NULL, &other, &err), &err);
    const char *names[2] = {"bvh-refit", "bvh-temporal"};
    for (int i = 0; i < 2; i++) {
        hs_accel_params p;
        hs_accel_params_default(B(names[i]), &p);
        p.prev = kd;
        CHECK(hs_accel_build(B(names[i]), h1, &p, NULL, &out, &err) == HS_ERR_INPUT &&
              strstr(err.msg, "not a BVH"));
        p.prev = inst;
        CHECK_MSG(hs_accel_build(B(names[i]), h1, &p, NULL, &out, &err) == HS_ERR_INPUT &&
                      strstr(err.msg, "built by bvh-instanced"),
                  "%s over bvh-instanced: %s", names[i], err.msg);
        p.prev = wide;
        CHECK(hs_accel_build(B(names[i]), h1, &p, NULL, &out, &err) == HS_ERR_INPUT &&
              strstr(err.msg, "not a BVH"));
        p.prev = lazy;
        CHECK(hs_accel_build(B(names[i]), h1, &p, NULL, &out, &err) == HS_ERR_INPUT &&
              strstr(err.msg, "unbuilt"));
        p.prev = other;
        CHECK(hs_accel_build(B(names[i]), h1, &p, NULL, &out, &err) == HS_ERR_INPUT &&
              strstr(err.msg, "triangles"));
        /* No previous frame: a scratch build, presented as this builder. */
        p.prev = NULL;
        hs_counters c;
        memset(&c, 0, sizeof c);
        CHECK_OK(hs_accel_build(B(names[i]), h1, &p, &c, &out, &err), &err);
        CHECK(!strcmp(hs_accel_name(out), names[i]) && c.refits == 0);
        CHECK_OK(hs_accel_validate(out, &err), &err);
        hs_accel_free(out);
    }
    hs_accel_params p;
    hs_accel_params_default(B("bvh-temporal"), &p);
    p.a = 0;
    CHECK(hs_accel_build(B("bvh-temporal"), h1, &p, NULL, &out, &err) == HS_ERR_INPUT);
    CHECK(B("bvh-refit")->options & HS_AOPT_PREV);
    CHECK(!(B("bvh-binned")->options & HS_AOPT_PREV));
    hs_accel_free(kd);
    hs_accel_free(inst);
    hs_accel_free(wide);
    hs_accel_free(lazy);
    hs_accel_free(other);
    hs_hier_free(h0);
    hs_hier_free(h1);
    hs_hier_free(h2);
    hs_scene_free(s0);
    hs_scene_free(s1);
    hs_scene_free(s2);
}

static void driver(void) {
    hs_anim_params p;
    memset(&p, 0, sizeof p);
    p.family = "anim";
    p.n = N;
    p.seed = 5;
    p.frames = 4;
    p.w = 64;
    p.h = 48;
    const char *names[3] = {"bvh-binned", "bvh-refit", "bvh-temporal"};
    for (int m = 0; m < 3; m++) {
        p.b[m] = B(names[m]);
        hs_accel_params_default(p.b[m], &p.p[m]);
    }
    hs_anim r;
    hs_err err;
    CHECK_OK(hs_anim_run(&p, &r, &err), &err);
    CHECK_EQ_U(r.nrows, 12);
    CHECK_EQ_U(r.frames, 4);
    /* Frame 0 is the scratch build for every mode. */
    for (int m = 1; m < 3; m++) {
        CHECK(!strcmp(r.rows[m].builder, "bvh-binned"));
        CHECK(r.rows[m].work == r.rows[0].work && r.rows[m].c_sam == r.rows[0].c_sam);
    }
    for (size_t i = 3; i < r.nrows; i++) {
        CHECK(!strcmp(r.rows[i].builder, names[r.rows[i].mode]));
        CHECK(r.rows[i].rays == 64 * 48 && r.rows[i].c_sam > 0 && r.rows[i].cost_per_ray > 0);
    }
    hs_anim_summary s;
    hs_anim_summarise(&r, HS_ANIM_REFIT, &s);
    CHECK(s.frames == 3 && s.work_ratio_min > 20 && s.csam_ratio_max >= s.csam_ratio_mean);
    hs_anim_summarise(&r, HS_ANIM_TEMPORAL, &s);
    CHECK(s.frames == 3 && s.work_ratio_mean > 3 && s.csam_ratio_max < 1.05);
    FILE *f = tmpfile();
    CHECK(f);
    hs_anim_json(&r, &p, f);
    rewind(f);
    char line[1024];
    int lines = 0;
    while (fgets(line, sizeof line, f)) {
        CHECK(json_valid(line) && strstr(line, "\"mode\":") && strstr(line, "\"work\":"));
        lines++;
    }
    fclose(f);
    CHECK_EQ_U(lines, 12);
    hs_anim_free(&r);
    /* A refit mode with a builder that does not read the previous frame. */
    p.b[HS_ANIM_REFIT] = B("bvh-binned");
    CHECK(hs_anim_run(&p, &r, &err) == HS_ERR_INPUT && strstr(err.msg, "previous frame"));
    p.frames = 0;
    CHECK(hs_anim_run(&p, &r, &err) == HS_ERR_INPUT);
}

static char out_buf[1 << 16];

static int run(const char *args) {
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s %s 2>&1", HS_HIERSAH_EXE, args);
    FILE *p = popen(cmd, "r");
    if (!p) return -1;
    size_t n = fread(out_buf, 1, sizeof out_buf - 1, p);
    out_buf[n] = 0;
    int st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void cli_anim(void) {
    CHECK(run("anim --help") == 0 && strstr(out_buf, "temporal"));
    CHECK(run("anim --n 20k --frames 3 --res 32x24 --quiet") == 0);
    CHECK(strstr(out_buf, "bvh-temporal") && strstr(out_buf, "work") && strstr(out_buf, "less"));
    CHECK(run("anim --n 20k --frames 2 --res 32x24 --json --quiet") == 0);
    int lines = 0;
    for (char *l = strtok(out_buf, "\n"); l; l = strtok(NULL, "\n")) {
        CHECK(json_valid(l));
        lines++;
    }
    CHECK_EQ_U(lines, 6);
    CHECK(run("anim --n 20k --frames 2 --res 32x24 --refit none --temporal none --quiet") == 0 &&
          !strstr(out_buf, "bvh-refit"));
    CHECK(run("anim --bvh nope") == 2 && strstr(out_buf, "registered"));
    CHECK(run("anim --refit bvh-binned") == 2 && strstr(out_buf, "previous frame"));
    CHECK(run("anim castle") == 2);
    CHECK(run("anim --frames 0") == 2);
    CHECK(run("anim --n 100") == 2);
}

HS_TEST_MAIN(HS_CASE(refit_keeps_topology), HS_CASE(temporal_chain), HS_CASE(prev_refused),
             HS_CASE(driver), HS_CASE(cli_anim))
