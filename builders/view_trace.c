/* builders/view_trace.c: pinhole camera rays and the threaded view tracer
 * over any acceleration structure (see view_trace.h). */
#define _POSIX_C_SOURCE 200809L
#include "view_trace.h"

#include <float.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* ==== camera ========================================================== */

static double dot3(const double a[3], const double b[3]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static void cross3(const double a[3], const double b[3], double o[3]) {
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}
static int finite3(const double a[3]) { return isfinite(a[0]) && isfinite(a[1]) && isfinite(a[2]); }

hs_status hs_camera_init(hs_camera *c, const hs_view *v, uint32_t w, uint32_t h, hs_err *err) {
    memset(c, 0, sizeof *c);
    const char *name = v->name ? v->name : "(unnamed)";
    if (w == 0 || h == 0)
        return hs_fail(err, HS_ERR_INPUT, "image size %ux%u: both sides must be at least 1", w, h);
    if (w > HS_TRACE_MAX_SIDE || h > HS_TRACE_MAX_SIDE || (uint64_t)w * h > HS_TRACE_MAX_PIXELS)
        return hs_fail(err, HS_ERR_LIMIT,
                       "image size %ux%u is above the limit (side %u, %u pixels)", w, h,
                       HS_TRACE_MAX_SIDE, HS_TRACE_MAX_PIXELS);
    if (!finite3(v->eye) || !finite3(v->target) || !finite3(v->up) || !isfinite(v->fov_y) ||
        !isfinite(v->aspect))
        return hs_fail(err, HS_ERR_INPUT, "view %s: non-finite eye, target, up, fov or aspect",
                       name);
    if (!(v->fov_y > 0.0 && v->fov_y < 180.0))
        return hs_fail(err, HS_ERR_INPUT, "view %s: fov_y %g must be in (0, 180) degrees", name,
                       v->fov_y);
    if (v->aspect < 0.0)
        return hs_fail(err, HS_ERR_INPUT, "view %s: negative aspect %g", name, v->aspect);
    double f[3] = {v->target[0] - v->eye[0], v->target[1] - v->eye[1], v->target[2] - v->eye[2]};
    double fl = sqrt(dot3(f, f));
    if (!(fl > 0.0) || !isfinite(fl))
        return hs_fail(err, HS_ERR_INPUT, "view %s: eye and target coincide", name);
    double ul = sqrt(dot3(v->up, v->up));
    if (!(ul > 0.0) || !isfinite(ul))
        return hs_fail(err, HS_ERR_INPUT, "view %s: zero up vector", name);
    for (int i = 0; i < 3; i++) c->fwd[i] = f[i] / fl;
    double up[3] = {v->up[0] / ul, v->up[1] / ul, v->up[2] / ul}, r[3];
    cross3(c->fwd, up, r);
    double rl = sqrt(dot3(r, r));
    if (!(rl > 1e-9))
        return hs_fail(err, HS_ERR_INPUT, "view %s: up vector is parallel to the view direction",
                       name);
    for (int i = 0; i < 3; i++) c->right[i] = r[i] / rl;
    cross3(c->right, c->fwd, c->up);
    for (int i = 0; i < 3; i++) c->eye[i] = v->eye[i];
    if (!isfinite((float)v->eye[0]) || !isfinite((float)v->eye[1]) || !isfinite((float)v->eye[2]))
        return hs_fail(err, HS_ERR_INPUT, "view %s: eye overflows float", name);
    c->tan_half_y = tan(v->fov_y * (3.14159265358979323846 / 360.0));
    c->aspect = v->aspect > 0.0 ? v->aspect : (double)w / (double)h;
    c->w = w;
    c->h = h;
    return HS_OK;
}

hs_ray hs_camera_ray(const hs_camera *c, uint32_t x, uint32_t y) {
    double px = (2.0 * (x + 0.5) / c->w - 1.0) * c->tan_half_y * c->aspect;
    double py = (1.0 - 2.0 * (y + 0.5) / c->h) * c->tan_half_y;
    double d[3];
    for (int i = 0; i < 3; i++) d[i] = c->fwd[i] + px * c->right[i] + py * c->up[i];
    double l = sqrt(dot3(d, d));
    hs_ray r;
    r.org = (hs_vec3){(float)c->eye[0], (float)c->eye[1], (float)c->eye[2]};
    r.dir = (hs_vec3){(float)(d[0] / l), (float)(d[1] / l), (float)(d[2] / l)};
    r.tmin = 0.0f;
    r.tmax = FLT_MAX;
    return r;
}

/* ==== tracing a view ================================================== */

unsigned hs_trace_default_threads(void) {
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (unsigned)(n > 1024 ? 1024 : n) : 1u;
}

typedef struct job {
    _Alignas(64) hs_counters ctr; /* own cache lines: no false sharing */
    hs_accel *a;
    const hs_camera *cam;
    hs_hit *hits;
    uint32_t *cost;
    unsigned k, nthreads;
    uint64_t nhits, fallbacks, nodes, tris;
    uint32_t cost_max;
    pthread_t tid;
    int started;
} job;

static void *run_rows(void *arg) {
    job *j = arg;
    const hs_camera *cam = j->cam;
    const uint32_t w = cam->w, h = cam->h;
    for (uint32_t y = j->k; y < h; y += j->nthreads) {
        for (uint32_t x = 0; x < w; x++) {
            hs_ray r = hs_camera_ray(cam, x, y);
            hs_hit hit;
            hs_ray_cost rc;
            j->nhits += (uint64_t)hs_accel_intersect_cost(j->a, &r, &hit, &j->ctr, &rc);
            j->fallbacks += (hit.flags & HS_HIT_FALLBACK) != 0;
            j->nodes += rc.nodes;
            j->tris += rc.tris;
            if (rc.nodes + rc.tris > j->cost_max) j->cost_max = rc.nodes + rc.tris;
            size_t i = (size_t)y * w + x;
            if (j->hits) j->hits[i] = hit;
            if (j->cost) j->cost[i] = rc.nodes + rc.tris;
        }
    }
    return NULL;
}

hs_status hs_view_trace(hs_accel *a, const hs_view *v, uint32_t w, uint32_t h, unsigned threads,
                        hs_hit *hits, uint32_t *cost, hs_counters *ctr, hs_trace_stats *stats,
                        hs_err *err) {
    hs_camera cam;
    hs_status st = hs_camera_init(&cam, v, w, h, err);
    if (st != HS_OK) return st;
    if (threads == 0) threads = hs_trace_default_threads();
    if (threads > h) threads = h;
    if (threads > 1024) threads = 1024;
    job *jobs = aligned_alloc(64, sizeof(job) * threads);
    if (!jobs) return hs_fail(err, HS_ERR_NOMEM, "out of memory (%u trace threads)", threads);
    memset(jobs, 0, sizeof(job) * threads);
    double t0 = hs_now();
    for (unsigned k = 0; k < threads; k++) {
        jobs[k].a = a;
        jobs[k].cam = &cam;
        jobs[k].hits = hits;
        jobs[k].cost = cost;
        jobs[k].k = k;
        jobs[k].nthreads = threads;
    }
    /* Thread 0's rows run on the calling thread. */
    for (unsigned k = 1; k < threads; k++)
        jobs[k].started = pthread_create(&jobs[k].tid, NULL, run_rows, &jobs[k]) == 0;
    run_rows(&jobs[0]);
    for (unsigned k = 1; k < threads; k++) {
        if (jobs[k].started)
            pthread_join(jobs[k].tid, NULL);
        else
            run_rows(&jobs[k]);
    }
    double secs = hs_now() - t0;
    hs_trace_stats s;
    memset(&s, 0, sizeof s);
    s.rays = (uint64_t)w * h;
    s.threads = threads;
    s.seconds = secs;
    s.rays_per_s = secs > 0.0 ? (double)s.rays / secs : 0.0;
    for (unsigned k = 0; k < threads; k++) {
        if (ctr) hs_counters_add(ctr, &jobs[k].ctr);
        s.hits += jobs[k].nhits;
        s.fallbacks += jobs[k].fallbacks;
        s.nodes_visited += jobs[k].nodes;
        s.tris_tested += jobs[k].tris;
        if (jobs[k].cost_max > s.cost_max) s.cost_max = jobs[k].cost_max;
    }
    free(jobs);
    if (stats) *stats = s;
    return HS_OK;
}
