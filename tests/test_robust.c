/* tests/test_robust.c: the exact triangle test (builders/ray.h,
 * builders/ray_exact.h) against CGAL on degenerate, sliver and far
 * geometry; the oracle's own large-coordinate fix (proofs_check/exact.h);
 * the excused-ray rate on the hard family; and the hard-case suite
 * (proofs_check/robust.h, `hiersah robust`). */
#define _POSIX_C_SOURCE 200809L
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include "builders/accel.h"
#include "builders/ray_exact.h"
#include "check.h"
#include "proofs_check/exact.h"
#include "proofs_check/kd_exact.h"
#include "proofs_check/robust.h"
#include "refbuild.h"
#include "scenes/gen.h"

static hs_vec3 v3(double x, double y, double z) {
    hs_vec3 v = {(float)x, (float)y, (float)z};
    return v;
}

/* A ray from a random point of [-20, 120]^3 aimed at a point of t (its
 * barycentric mix, rounded to float). */
static hs_ray aim(hs_rng *r, const hs_tri *t) {
    double a = hs_rng_unit(r), b = hs_rng_unit(r) * (1 - a), q[3];
    const float *f = &t->v[0].x;
    for (int k = 0; k < 3; k++) q[k] = f[k] + a * (f[3 + k] - f[k]) + b * (f[6 + k] - f[k]);
    hs_vec3 o = v3(hs_rng_range(r, -20, 120), hs_rng_range(r, -20, 120), hs_rng_range(r, -20, 120));
    hs_ray ray = {o, v3(q[0] - o.x, q[1] - o.y, q[2] - o.z), 0.0f, FLT_MAX};
    return ray;
}

/* hs_ray_tri and CGAL agree on hit and miss for every ray; returns the
 * number of exact hits (or -1 after a failed CHECK). */
static long agree(const hs_tri *tris, uint32_t n, uint32_t rays, uint64_t seed, long *hits) {
    hs_rng r;
    hs_rng_seed(&r, seed);
    *hits = 0;
    for (uint32_t i = 0; i < rays; i++) {
        const hs_tri *t = &tris[hs_rng_below(&r, n)];
        hs_ray ray = aim(&r, t);
        hs_ray_pre p;
        if (!hs_ray_prepare(&ray, &p)) continue;
        float th, u, v;
        int got = hs_ray_tri(&p, t, 0.0f, FLT_MAX, &th, &u, &v);
        hs_exact_rt x;
        hs_err err;
        if (hs_exact_ray_tri(&ray, t, &x, &err) != HS_OK) return -1;
        if (got != x.hit) {
            fprintf(stderr, "ray %u: float %d, exact %d (degenerate %d)\n", i, got, x.hit,
                    x.degenerate);
            return -1;
        }
        *hits += x.hit;
    }
    return 0;
}

/* Exactly collinear and coincident triangles (float vertices on a line
 * with dyadic steps) are never hit, by rays aimed along them. */
static void degenerate_never_hit(void) {
    hs_rng r;
    hs_rng_seed(&r, 11);
    enum { N = 400 };
    hs_tri t[N];
    for (int i = 0; i < N; i++) {
        double p[3], e[3];
        for (int k = 0; k < 3; k++) {
            p[k] = hs_rng_below(&r, 400) * 0.25;
            e[k] = ((int)hs_rng_below(&r, 17) - 8) * 0.0625;
        }
        double s = i % 3 == 2 ? 0.0 : 2.0; /* coincident v0 = v2 every third */
        t[i].v[0] = v3(p[0], p[1], p[2]);
        t[i].v[1] = v3(p[0] + e[0], p[1] + e[1], p[2] + e[2]);
        t[i].v[2] = v3(p[0] + s * e[0], p[1] + s * e[1], p[2] + s * e[2]);
        hs_exact_rt x;
        hs_err err;
        hs_ray probe = {v3(0, 0, 0), v3(1, 1, 1), 0, FLT_MAX};
        CHECK_OK(hs_exact_ray_tri(&probe, &t[i], &x, &err), &err);
        CHECK(x.degenerate); /* CGAL: exactly collinear */
    }
    long hits;
    CHECK(agree(t, N, 20000, 3, &hits) == 0);
    CHECK_EQ_U(hits, 0);
}

/* Slivers 1e-5 wide and 50 long, and near-collinear triangles rounded
 * from double lines: hit exactly where CGAL says. The sheared float test
 * (before) gave 103 and 98 false hits per 2,000 check kd rays on such
 * meshes; here 20,000 rays must agree one by one. */
static void slivers_exact(void) {
    hs_rng r;
    hs_rng_seed(&r, 12);
    enum { N = 1000 };
    static hs_tri t[N];
    for (int i = 0; i < N; i++) {
        double p[3], d[3], e[3], l = 0, m = 0;
        for (int k = 0; k < 3; k++) {
            p[k] = hs_rng_range(&r, 0, 100);
            d[k] = hs_rng_range(&r, -1, 1);
            e[k] = hs_rng_range(&r, -1, 1);
            l += d[k] * d[k];
            m += e[k] * e[k];
        }
        l = sqrt(l);
        m = sqrt(m);
        double w = i & 1 ? 1e-5 : 0.0; /* odd: sliver; even: a rounded line */
        t[i].v[0] = v3(p[0], p[1], p[2]);
        t[i].v[1] = v3(p[0] + 50 * d[0] / l, p[1] + 50 * d[1] / l, p[2] + 50 * d[2] / l);
        t[i].v[2] = v3(p[0] + 20 * d[0] / l + w * e[0] / m, p[1] + 20 * d[1] / l + w * e[1] / m,
                       p[2] + 20 * d[2] / l + w * e[2] / m);
    }
    long hits;
    CHECK(agree(t, N, 20000, 4, &hits) == 0);
    CHECK_MSG(hits > 1000, "only %ld exact hits", hits); /* the rays do reach them */
}

/* Closed boxes at 1e13 - 1e30 (size 1e-3 of the offset): every aimed ray
 * agrees with CGAL, and the brute force hits what the exact oracle hits
 * (the float test's products overflowed from ~1e19: 0 hits at 1e20). */
static void far_coordinates(void) {
    const double offs[] = {1e13, 1e20, 1e30, 1e36};
    for (int c = 0; c < 4; c++) {
        double off = offs[c], sz = off * 1e-3;
        enum { B = 40 };
        hs_tri t[12 * B];
        uint32_t n = 0;
        hs_rng r;
        hs_rng_seed(&r, 20 + (uint64_t)c);
        for (int b = 0; b < B; b++) {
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
                    t[n].v[0] = v3(q[0][0], q[0][1], q[0][2]);
                    t[n].v[1] = v3(q[1][0], q[1][1], q[1][2]);
                    t[n++].v[2] = v3(q[2][0], q[2][1], q[2][2]);
                    t[n].v[0] = v3(q[0][0], q[0][1], q[0][2]);
                    t[n].v[1] = v3(q[2][0], q[2][1], q[2][2]);
                    t[n++].v[2] = v3(q[3][0], q[3][1], q[3][2]);
                }
        }
        hs_hier *h = rb_hier(t, n);
        hs_exact_oracle *o;
        hs_err err;
        CHECK_OK(hs_exact_oracle_new(h, &o, &err), &err);
        uint32_t hits = 0, rays = 400;
        for (uint32_t i = 0; i < rays; i++) {
            const hs_tri *tt = &t[hs_rng_below(&r, n)];
            double a = hs_rng_unit(&r), bb = hs_rng_unit(&r) * (1 - a), q[3];
            const float *f = &tt->v[0].x;
            for (int k = 0; k < 3; k++)
                q[k] = f[k] + a * (f[3 + k] - f[k]) + bb * (f[6 + k] - f[k]);
            hs_vec3 org = v3(off + sz * hs_rng_range(&r, -20, 120),
                             off + sz * hs_rng_range(&r, -20, 120),
                             off + sz * hs_rng_range(&r, -20, 120));
            hs_ray ray = {org, v3(q[0] - org.x, q[1] - org.y, q[2] - org.z), 0.0f, FLT_MAX};
            if (i % 3 == 0) { /* axis rays too: dir (0, -1, 0) with |org| = 1e30 */
                ray.dir = v3(0, q[1] >= org.y ? 1 : -1, 0);
                ray.org.x = (float)q[0];
                ray.org.z = (float)q[2];
            }
            hs_hit fh;
            int fhit = hs_brute_intersect(h, &ray, &fh);
            hs_exact_hit x;
            CHECK_OK(hs_exact_oracle_first_hit(o, &ray, &x, &err), &err);
            CHECK_MSG(fhit == x.hit, "offset %g ray %u: float %d, exact %d", off, i, fhit, x.hit);
            if (x.hit) {
                int tie = 0;
                for (uint32_t k = 0; k < x.nties && k < HS_EXACT_MAX_TIES; k++)
                    tie |= x.ties[k] == fh.prim;
                CHECK_MSG(tie, "offset %g ray %u: prim %u, exact %u", off, i, fh.prim, x.prim);
                CHECK_MSG(fabs(fh.t - x.t) <= 1e-6 * x.t, "offset %g ray %u: t %g, exact %g", off,
                          i, fh.t, x.t);
            }
            hits += x.hit;
        }
        CHECK_MSG(hits > rays / 2, "offset %g: %u hits", off, hits);
        hs_exact_oracle_free(o);
        hs_hier_free(h);
    }
}

/* The oracle itself at 1e30: Epick's Ray_3(o, d) stores o + d rounded,
 * so a ray with d = (0, -1, 0) from 1e30 became degenerate and missed a
 * triangle it goes through (CGAL's own Epeck, unfiltered, says hit). */
static void oracle_small_dir(void) {
    hs_tri t = {{v3(1.00914312e+30, 1.00044195e+30, 1.0004962e+30),
                 v3(1.00960659e+30, 1.00044195e+30, 1.0004962e+30),
                 v3(1.00914312e+30, 1.0009055e+30, 1.00072802e+30)}};
    hs_ray r = {v3(1.00917531e+30, 1.00477437e+30, 1.00051192e+30), v3(0, -1, 0), 0, FLT_MAX};
    hs_exact_rt x;
    hs_err err;
    CHECK_OK(hs_exact_ray_tri(&r, &t, &x, &err), &err);
    CHECK(x.hit && !x.coplanar && !x.degenerate);
    CHECK(fabs(x.t - 4.30099e27) < 1e-4 * 4.30099e27);
    hs_hit h;
    CHECK(hs_intersect_tri(&r, &t, &h) && fabs(h.t - x.t) <= 1e-6 * x.t);
    /* The same ray with d = (0, -1e30, 0): both kernels always agreed. */
    r.dir = v3(0, -1e30, 0);
    CHECK_OK(hs_exact_ray_tri(&r, &t, &x, &err), &err);
    CHECK(x.hit);
}

/* hs__det3_sign against 128-bit integer determinants: random integer
 * vectors below 2^40 times a power of two per vector, each component given
 * as two nonoverlapping doubles, and exactly dependent triples (r = p + q,
 * r = p) whose determinant is 0. */
static void expansion_signs(void) {
    hs_rng r;
    hs_rng_seed(&r, 13);
    uint32_t zeros = 0;
    for (int i = 0; i < 200000; i++) {
        int64_t iv[3][3];
        hs__xvec x[3];
        int e[3];
        for (int a = 0; a < 3; a++) {
            e[a] = (int)hs_rng_below(&r, 120) - 60;
            for (int k = 0; k < 3; k++) {
                int64_t m = (int64_t)(hs_rng_next(&r) >> (i % 2 ? 24 : 54)) -
                            (i % 2 ? (1ll << 39) : 512);
                iv[a][k] = m;
            }
        }
        if (i % 5 == 0)
            for (int k = 0; k < 3; k++) iv[2][k] = iv[0][k] + iv[1][k];
        if (i % 7 == 0)
            for (int k = 0; k < 3; k++) iv[2][k] = iv[0][k];
        if (i % 5 == 0 || i % 7 == 0) e[2] = e[0] = e[1]; /* keep them dependent */
        for (int a = 0; a < 3; a++)
            for (int k = 0; k < 3; k++) {
                /* Split m 2^e into two nonoverlapping doubles, as a float
                 * difference comes out of hs__two_diff: hi = m rounded to
                 * 20 significant bits, lo = the (signed) rest. */
                int64_t m = iv[a][k], hi = m;
                if (llabs(m) >= (1ll << 20)) {
                    int64_t q = 1ll << (63 - __builtin_clzll((unsigned long long)llabs(m)) - 19);
                    hi = (int64_t)llround((double)m / (double)q) * q;
                }
                x[a].c[k][0] = ldexp((double)hi, e[a]);
                x[a].c[k][1] = ldexp((double)(m - hi), e[a]);
            }
        __int128 d = 0;
        int perm[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}};
        for (int p = 0; p < 6; p++) {
            __int128 t = (__int128)iv[0][perm[p][0]] * iv[1][perm[p][1]] * iv[2][perm[p][2]];
            d += p < 3 ? t : -t;
        }
        int want = d > 0 ? 1 : (d < 0 ? -1 : 0);
        double approx;
        int got = hs__det3_sign(&x[0], &x[1], &x[2], &approx);
        CHECK_MSG(got == want, "case %d: sign %d, exact %d", i, got, want);
        CHECK((approx > 0) - (approx < 0) == want);
        zeros += want == 0;
    }
    CHECK(zeros > 20000);
}

/* The hard family (slivers, zero-area, duplicates, 1e7 offsets): no ray
 * fails and at most 1% are excused (before the exact test: 52.5%, 1,050
 * of 2,000, with the default builder). */
static void hard_family_excused(void) {
    hs_gen_params gp = {"hard", 20000, 1, 0, 0};
    hs_scene *s;
    hs_hier *h;
    hs_err err;
    CHECK_OK(hs_gen(&gp, &s, &err), &err);
    CHECK_OK(hs_hier_from_scene(s, NULL, &h, &err), &err);
    const char *names[] = {"sort", "hier-scan"};
    for (int b = 0; b < 2; b++) {
        hs_accel *a;
        CHECK_OK(hs_accel_build(hs_accel_builder_find("kd", names[b]), h, NULL, NULL, &a, &err),
                 &err);
        hs_kd_rays_opts ro;
        memset(&ro, 0, sizeof ro);
        ro.rays = 1000;
        ro.seed = 1;
        hs_kd_rays_report rr;
        CHECK_OK(hs_proof_kd_rays(a, &ro, &rr, &err), &err);
        uint64_t exc = rr.count[HS_KDR_NEAR_TIE] + rr.count[HS_KDR_BOUNDARY];
        CHECK_MSG(rr.failures == 0 && exc * 100 <= rr.rays, "%s: %llu failures, %llu excused",
                  names[b], (unsigned long long)rr.failures, (unsigned long long)exc);
        hs_accel_free(a);
    }
    hs_hier_free(h);
    hs_scene_free(s);
}

/* The whole suite at a small size: every case for every registered
 * builder, no false miss, false hit or t error. */
static void suite_small(void) {
    hs_robust_opts o;
    memset(&o, 0, sizeof o);
    o.rays = 100;
    o.scale = 0.01;
    o.seed = 2;
    o.json = 1;
    FILE *f = tmpfile();
    CHECK(f);
    hs_robust_summary sum;
    hs_err err;
    CHECK_OK(hs_robust_run(&o, f, &sum, &err), &err);
    uint64_t ncases = 0;
    for (const char *const *c = hs_robust_cases(); *c; c++) ncases++;
    uint64_t nb = 0;
    for (size_t i = 0; hs_accel_builder_at(i); i++)
        nb += hs_accel_builder_standalone(hs_accel_builder_at(i));
    CHECK_EQ_U(sum.rows, (ncases - 1) * nb + 1);
    CHECK_MSG(sum.failed_rows == 0, "%llu rows fail: %llu false misses, %llu false hits",
              (unsigned long long)sum.failed_rows, (unsigned long long)sum.false_miss,
              (unsigned long long)sum.false_hit);
    fclose(f);
    o.cases = "closed,nope";
    CHECK(hs_robust_run(&o, stdout, &sum, &err) == HS_ERR_INPUT && strstr(err.msg, "'nope'"));
    o.cases = NULL;
    o.builders = "sort,bogus";
    CHECK(hs_robust_run(&o, stdout, &sum, &err) == HS_ERR_INPUT && strstr(err.msg, "'bogus'"));
}

static int run_cli(const char *args, char *out, size_t cap) {
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s %s 2>&1", HS_HIERSAH_EXE, args);
    FILE *p = popen(cmd, "r");
    if (!p) return -1;
    size_t n = fread(out, 1, cap - 1, p);
    out[n] = 0;
    int st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void cli_robust(void) {
    static char out[1 << 16];
    CHECK(run_cli("robust --help", out, sizeof out) == 0 && strstr(out, "usage: hiersah robust"));
    CHECK(run_cli("robust --cases closed,sliver --builders sort,hier --scale 0.01 --rays 50 --json",
                  out, sizeof out) == 0);
    CHECK(out[0] == '{' && strstr(out, "\"case\":\"closed\"") &&
          strstr(out, "\"builder\":\"kd/hier\""));
    CHECK(strstr(out, "\"false_miss\":0,") && !strstr(out, "\"holds\":false"));
    CHECK(run_cli("robust --cases city-ecef~enu --scale 0.01 --rays 50", out, sizeof out) == 0);
    CHECK(strstr(out, "exact first primitive differs on"));
    /* Every ray whose exact first primitive differs between the frames is
     * explained: hit points within 1 m, a zero-area triangle, or a hit
     * within the ECEF snapping distance of its triangle's edge. */
    CHECK(run_cli("robust --cases city-ecef~enu --scale 0.05 --rays 300 --json", out, sizeof out) ==
          0);
    CHECK_MSG(strstr(out, "\"differ_other\":0,") && !strstr(out, "\"differ\":0,"), "%s", out);
    CHECK(run_cli("robust --builders nope", out, sizeof out) == 2 && strstr(out, "'nope'"));
    CHECK(run_cli("robust --scale 2", out, sizeof out) == 2);
    CHECK(run_cli("robust --rays x", out, sizeof out) == 2);
    CHECK(run_cli("robust --frob", out, sizeof out) == 2);
}

/* --camera and --hits-out: the view's camera written in the header, fed
 * back with --camera, reproduces every pixel; the file has one line per
 * pixel; bad cameras and several views are refused (exit 2). */
static void cli_camera_hits(void) {
    static char out[1 << 16];
    char path1[64], path2[64], cmd[1024];
    snprintf(path1, sizeof path1, "/tmp/hs_robust_hits_%d_a.txt", (int)getpid());
    snprintf(path2, sizeof path2, "/tmp/hs_robust_hits_%d_b.txt", (int)getpid());
    snprintf(cmd, sizeof cmd, "trace --family courtyard --n 5000 --res 40x30 --hits-out %s", path1);
    CHECK(run_cli(cmd, out, sizeof out) == 0);
    FILE *f = fopen(path1, "r");
    CHECK(f);
    char head[512];
    CHECK(fgets(head, sizeof head, f) &&
          !strncmp(head, "# hiersah-hits 1 width 40 height 30 ", 36));
    char *cam = strstr(head, " camera ");
    CHECK(cam);
    cam += 8;
    cam[strcspn(cam, "\n")] = 0;
    unsigned long long lines = 0, hits = 0, pix;
    int prim;
    char tbuf[64];
    while (fscanf(f, "%llu %d %63s", &pix, &prim, tbuf) == 3) {
        CHECK_EQ_U(pix, lines);
        if (prim >= 0) {
            hits++;
            CHECK(strtod(tbuf, NULL) > 0);
        } else {
            CHECK(!strcmp(tbuf, "inf"));
        }
        lines++;
    }
    fclose(f);
    CHECK_EQ_U(lines, 1200);
    CHECK(hits > 100);
    snprintf(cmd, sizeof cmd,
             "trace --family courtyard --n 5000 --res 40x30 --camera %s --hits-out %s", cam, path2);
    CHECK(run_cli(cmd, out, sizeof out) == 0);
    snprintf(cmd, sizeof cmd, "tail -n +2 %s | cmp -s - <(tail -n +2 %s)", path1, path2);
    char bash[1200];
    snprintf(bash, sizeof bash, "bash -c '%s'", cmd);
    CHECK_MSG(system(bash) == 0, "the --camera rerun differs from the view");
    remove(path1);
    remove(path2);
    CHECK(run_cli("trace --family courtyard --n 5000 --camera 1,2,3", out, sizeof out) == 2 &&
          strstr(out, "want 10"));
    CHECK(run_cli("trace --family courtyard --n 5000 --camera 0,0,0,0,0,0,0,1,0,60", out,
                  sizeof out) == 2 &&
          strstr(out, "coincide"));
    CHECK(run_cli("trace --family courtyard --n 5000 --camera 0,0,0,1,0,0,0,1,0,180", out,
                  sizeof out) == 2);
    CHECK(run_cli("trace --family courtyard --n 5000 --camera 0,0,0,1,0,0,0,1,0,60 --view far", out,
                  sizeof out) == 2);
    CHECK(run_cli("trace --family courtyard --n 5000 --view all --hits-out /dev/null", out,
                  sizeof out) == 2);
    CHECK(run_cli("render --family courtyard --n 5000 --res 40x30 --camera "
                  "-35,12,-35,30,2,30,0,1,0,60 -o /dev/null",
                  out, sizeof out) == 0 &&
          strstr(out, "view camera"));
}

HS_TEST_MAIN(HS_CASE(degenerate_never_hit), HS_CASE(slivers_exact), HS_CASE(far_coordinates),
             HS_CASE(oracle_small_dir), HS_CASE(expansion_signs), HS_CASE(hard_family_excused),
             HS_CASE(suite_small), HS_CASE(cli_robust), HS_CASE(cli_camera_hits))
