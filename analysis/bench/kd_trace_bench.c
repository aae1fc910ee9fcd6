/* analysis/bench/kd_trace_bench.c: timing program for primary-ray traversal (not a
 * test). Builds one k-d tree over a generated scene, traces one view and
 * prints one machine-readable line per thread count:
 *   kd_trace_bench scene=heightfield n=999698 method=sort build_s=...
 *     w=1024 h=1024 threads=1 rays=... hits=... nodes_per_ray=...
 *     tris_per_ray=... wall_s=... cpu_s=... mrays_wall=... mrays_cpu=...
 * mrays_cpu is millions of rays per CPU second (user + sys of the process
 * over the trace): on a shared machine it is the steadier figure, and for
 * one thread it is the per-core rate. The view is traced once at 256x256
 * before the timed run (warm caches, lazy trees expanded where it looks).
 *
 * Scenes (deterministic): heightfield (a g x g grid, 2 g^2 triangles of a
 * smooth terrain seen from a low oblique camera; about n triangles), soup
 * (n random triangles of edge 0.01 in the unit cube: volumetric, the hard
 * case for primary rays), or any generator family of scenes/gen.h
 * (courtyard, conference, city, ...; seed 1, every view of the scene).
 *
 * usage: kd_trace_bench [--scene heightfield|soup|FAMILY] [--n N]
 *                       [--method sort|sort-clip|scan|hier|hier-scan|median]
 *                       [--lazy] [--w W] [--h H] [--threads T[,T...]]
 * median is the test-only reference builder of tests/refbuild.h. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <sys/resource.h>

#include "builders/kd_trace.h"
#include "kd_as_accel.h"
#include "scenes/gen.h"
#include "refbuild.h"

static double cpu_now(void) {
    struct rusage u;
    getrusage(RUSAGE_SELF, &u);
    return (double)u.ru_utime.tv_sec + 1e-6 * (double)u.ru_utime.tv_usec +
           (double)u.ru_stime.tv_sec + 1e-6 * (double)u.ru_stime.tv_usec;
}

static float height(float x, float y) {
    return 0.08f * sinf(12.0f * x) * cosf(9.0f * y) + 0.02f * sinf(40.0f * x * y);
}

static hs_tri *heightfield(uint64_t want, uint32_t *n_out, hs_view *v) {
    uint32_t g = (uint32_t)sqrt((double)want / 2.0);
    if (g < 1) g = 1;
    uint32_t n = 2 * g * g, k = 0;
    hs_tri *t = hs_xmalloc((size_t)n * sizeof *t);
    for (uint32_t i = 0; i < g; i++)
        for (uint32_t j = 0; j < g; j++) {
            float x0 = (float)i / g, x1 = (float)(i + 1) / g, y0 = (float)j / g,
                  y1 = (float)(j + 1) / g;
            hs_vec3 a = {x0, y0, height(x0, y0)}, b = {x1, y0, height(x1, y0)},
                    c = {x1, y1, height(x1, y1)}, d = {x0, y1, height(x0, y1)};
            t[k++] = (hs_tri){{a, b, c}};
            t[k++] = (hs_tri){{a, c, d}};
        }
    v->eye[0] = -0.3;
    v->eye[1] = -0.2;
    v->eye[2] = 0.5;
    v->target[0] = 0.6;
    v->target[1] = 0.6;
    v->target[2] = 0.0;
    v->up[2] = 1;
    v->fov_y = 50;
    *n_out = n;
    return t;
}

static hs_tri *soup(uint64_t want, uint32_t *n_out, hs_view *v) {
    uint32_t n = (uint32_t)want;
    v->eye[0] = 0.5;
    v->eye[1] = 0.5;
    v->eye[2] = -1.2;
    v->target[0] = 0.5;
    v->target[1] = 0.5;
    v->target[2] = 0.5;
    v->up[1] = 1;
    v->fov_y = 45;
    *n_out = n;
    return rb_random_tris(n, 0.01f, 3);
}

int main(int argc, char **argv) {
    const char *scene = "heightfield", *method = "sort", *threads_s = "1,2";
    uint64_t want = 1000000;
    uint32_t w = 1024, h = 1024;
    int lazy = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--lazy")) {
            lazy = 1;
            continue;
        }
        if (!val) {
            fprintf(stderr, "kd_trace_bench: %s needs a value\n", a);
            return 2;
        }
        if (!strcmp(a, "--scene"))
            scene = val;
        else if (!strcmp(a, "--n"))
            want = strtoull(val, NULL, 10);
        else if (!strcmp(a, "--method"))
            method = val;
        else if (!strcmp(a, "--w"))
            w = (uint32_t)strtoul(val, NULL, 10);
        else if (!strcmp(a, "--h"))
            h = (uint32_t)strtoul(val, NULL, 10);
        else if (!strcmp(a, "--threads"))
            threads_s = val;
        else {
            fprintf(stderr, "kd_trace_bench: unknown option %s\n", a);
            return 2;
        }
        i++;
    }
    if (want < 1 || want > 100000000) {
        fprintf(stderr, "kd_trace_bench: --n out of range\n");
        return 2;
    }
    hs_view v;
    memset(&v, 0, sizeof v);
    v.name = "bench";
    const hs_view *views = &v;
    uint32_t n, nviews = 1;
    hs_hier *hi = NULL;
    hs_scene *sc = NULL;
    hs_err err;
    if (!strcmp(scene, "heightfield") || !strcmp(scene, "soup")) {
        hs_tri *tris = scene[0] == 'h' ? heightfield(want, &n, &v) : soup(want, &n, &v);
        hi = rb_hier(tris, n);
        hs_free(tris);
    } else if (hs_gen_family_help(scene)) {
        hs_gen_params gp;
        memset(&gp, 0, sizeof gp);
        gp.family = scene;
        gp.n = want;
        gp.seed = 1;
        if (hs_gen(&gp, &sc, &err) != HS_OK || hs_hier_from_scene(sc, NULL, &hi, &err) != HS_OK) {
            fprintf(stderr, "kd_trace_bench: %s: %s\n", scene, err.msg);
            return 1;
        }
        n = hi->ntris;
        views = sc->views;
        nviews = sc->nviews;
        if (!nviews) {
            fprintf(stderr, "kd_trace_bench: %s has no view\n", scene);
            return 1;
        }
    } else {
        fprintf(stderr, "kd_trace_bench: unknown scene %s\n", scene);
        return 2;
    }
    hs_kd_tree *t = NULL;
    double t0 = hs_now();
    if (!strcmp(method, "median")) {
        t = rb_build(hi, lazy);
    } else {
        hs_kd_method m;
        if (!hs_kd_method_parse(method, &m)) {
            fprintf(stderr, "kd_trace_bench: unknown method %s\n", method);
            return 2;
        }
        hs_kd_params p;
        hs_kd_params_default(&p, m);
        p.lazy = lazy;
        if (hs_kd_build(hi, &p, NULL, &t, &err) != HS_OK) {
            fprintf(stderr, "kd_trace_bench: build %s: %s\n", method, err.msg);
            return 1;
        }
    }
    double build_s = hs_now() - t0;
    for (uint32_t vi = 0; vi < nviews; vi++) {
        const hs_view *vw = &views[vi];
        if (hs_view_trace(TA(t), vw, 256, 256, 1, NULL, NULL, NULL, NULL, &err) != HS_OK) {
            fprintf(stderr, "kd_trace_bench: %s\n", err.msg);
            return 1;
        }
        for (const char *p = threads_s; *p;) {
            unsigned th = (unsigned)strtoul(p, (char **)&p, 10);
            if (*p == ',') p++;
            hs_trace_stats st;
            double c0 = cpu_now();
            if (hs_view_trace(TA(t), vw, w, h, th, NULL, NULL, NULL, &st, &err) != HS_OK) {
                fprintf(stderr, "kd_trace_bench: %s\n", err.msg);
                return 1;
            }
            double cpu = cpu_now() - c0;
            printf("kd_trace_bench scene=%s view=%s n=%u method=%s%s build_s=%.3f w=%u h=%u "
                   "threads=%u rays=%llu hits=%llu nodes_per_ray=%.2f tris_per_ray=%.2f "
                   "wall_s=%.3f cpu_s=%.3f mrays_wall=%.3f mrays_cpu=%.3f\n",
                   scene, vw->name ? vw->name : "?", n, method, lazy ? " lazy=1" : "", build_s, w,
                   h, st.threads, (unsigned long long)st.rays, (unsigned long long)st.hits,
                   (double)st.nodes_visited / (double)st.rays,
                   (double)st.tris_tested / (double)st.rays, st.seconds, cpu, st.rays_per_s * 1e-6,
                   cpu > 0 ? (double)st.rays / cpu * 1e-6 : 0.0);
            fflush(stdout);
        }
    }
    hs_kd_free(t);
    hs_hier_free(hi);
    hs_scene_free(sc);
    return 0;
}
