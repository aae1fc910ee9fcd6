/* proofs_check/robust.c: the hard-case suite (robust.h). */
#include "robust.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/json_out.h"
#include "scenes/progress.h"
#include "builders/accel.h"
#include "kd_exact.h"
#include "scenes/gen.h"
#include "scenes/scene.h"

static const char *const case_names[] = {"sliver",    "zero-area",     "offset-1e7", "far-1e13",
                                         "far-1e20",  "far-1e30",      "span-3e38",  "city-enu",
                                         "city-ecef", "city-ecef~enu", "planar",     "duplicates",
                                         "huge",      "chain",         "closed",     NULL};

const char *const *hs_robust_cases(void) { return case_names; }

/* ==== triangle soups ================================================== */

typedef struct soup {
    float *v; /* 9 per triangle */
    uint32_t n, cap;
} soup;

static void soup_tri(soup *s, const double a[3], const double b[3], const double c[3]) {
    if (s->n == s->cap) {
        s->cap = s->cap ? 2 * s->cap : 1024;
        float *nv = hs_xmalloc((size_t)s->cap * 9 * sizeof(float));
        if (s->n) memcpy(nv, s->v, (size_t)s->n * 9 * sizeof(float));
        hs_free(s->v);
        s->v = nv;
    }
    float *f = s->v + 9 * (size_t)s->n++;
    for (int k = 0; k < 3; k++) {
        f[k] = (float)a[k];
        f[3 + k] = (float)b[k];
        f[6 + k] = (float)c[k];
    }
}

/* A closed box surface: each face a k x k grid of quads, two triangles
 * each, every shared vertex computed by the same expression (so it is the
 * same float in every triangle that uses it). */
static void soup_box(soup *s, const double lo[3], const double hi[3], int k) {
    for (int ax = 0; ax < 3; ax++)
        for (int side = 0; side < 2; side++) {
            int u = (ax + 1) % 3, w = (ax + 2) % 3;
            for (int i = 0; i < k; i++)
                for (int j = 0; j < k; j++) {
                    double p[4][3];
                    for (int q = 0; q < 4; q++) {
                        int di = i + (q == 1 || q == 2), dj = j + (q >= 2);
                        p[q][ax] = side ? hi[ax] : lo[ax];
                        p[q][u] = lo[u] + (hi[u] - lo[u]) * di / k;
                        p[q][w] = lo[w] + (hi[w] - lo[w]) * dj / k;
                    }
                    soup_tri(s, p[0], p[1], p[2]);
                    soup_tri(s, p[0], p[2], p[3]);
                }
        }
}

static hs_status soup_hier(soup *s, hs_hier **out, hs_err *err) {
    *out = NULL;
    hs_scene *sc = hs_scene_new();
    if (!sc) return hs_fail(err, HS_ERR_NOMEM, "robust: out of memory");
    uint32_t *idx = hs_xmalloc((size_t)(s->n ? s->n : 1) * 3 * sizeof(uint32_t));
    for (uint32_t i = 0; i < 3 * s->n; i++) idx[i] = i;
    uint32_t m = hs_scene_add_mesh(sc, "soup", 3 * s->n, s->v, s->n, idx);
    s->v = NULL;
    s->n = s->cap = 0;
    hs_status st = HS_ERR_NOMEM;
    if (m != HS_NONE) {
        uint32_t nd = hs_scene_add_node(sc, "root", NULL, m);
        st = nd == HS_NONE ? HS_ERR_NOMEM : hs_scene_add_root(sc, nd);
    }
    hs_hier_opts ho = {16};
    if (st == HS_OK) st = hs_scene_validate(sc, err);
    if (st == HS_OK)
        st = hs_hier_from_scene(sc, &ho, out, err);
    else if (st == HS_ERR_NOMEM)
        hs_fail(err, st, "robust: out of memory");
    hs_scene_free(sc);
    return st;
}

/* ==== cases =========================================================== */

typedef struct rcase {
    hs_hier *h;
    hs_ray *rays; /* the case's own rays */
    uint8_t *must_hit;
    uint32_t nrays, cap;
} rcase;

static void add_ray(rcase *c, hs_vec3 o, hs_vec3 d, int must) {
    if (c->nrays == c->cap) {
        c->cap = c->cap ? 2 * c->cap : 256;
        hs_ray *nr = hs_xmalloc(c->cap * sizeof(hs_ray));
        uint8_t *nm = hs_xmalloc(c->cap);
        if (c->nrays) {
            memcpy(nr, c->rays, c->nrays * sizeof(hs_ray));
            memcpy(nm, c->must_hit, c->nrays);
        }
        hs_free(c->rays);
        hs_free(c->must_hit);
        c->rays = nr;
        c->must_hit = nm;
    }
    c->rays[c->nrays] = (hs_ray){o, d, 0.0f, FLT_MAX};
    c->must_hit[c->nrays++] = (uint8_t)must;
}

static void unit(hs_rng *r, double d[3]) {
    double l;
    do {
        for (int k = 0; k < 3; k++) d[k] = hs_rng_range(r, -1, 1);
        l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    } while (l < 0.1 || l > 1);
    for (int k = 0; k < 3; k++) d[k] /= l;
}

static uint32_t scaled(double scale, uint32_t n, uint32_t floor_n) {
    double m = n * scale;
    return m < floor_n ? floor_n : (uint32_t)m;
}

static hs_status gen_family(const char *fam, uint64_t n, int ecef, hs_hier **out, hs_err *err) {
    hs_gen_params gp = {fam, n, 1, 0, ecef};
    hs_scene *s = NULL;
    hs_status st = hs_gen(&gp, &s, err);
    if (st != HS_OK) return st;
    st = hs_hier_from_scene(s, NULL, out, err);
    hs_scene_free(s);
    return st;
}

static hs_status make_case(const char *name, double scale, uint64_t seed, rcase *c, hs_err *err) {
    memset(c, 0, sizeof *c);
    soup s = {NULL, 0, 0};
    hs_rng r;
    hs_rng_seed(&r, seed * 7919 + 17);
    if (!strcmp(name, "sliver")) {
        uint32_t n = scaled(scale, 2000, 300);
        for (uint32_t i = 0; i < n; i++) {
            double p[3], d[3], e[3], a[3], b[3], m[3];
            for (int k = 0; k < 3; k++) p[k] = hs_rng_range(&r, 0, 100);
            unit(&r, d);
            unit(&r, e);
            for (int k = 0; k < 3; k++) {
                a[k] = p[k] + 50 * d[k];
                m[k] = p[k] + 25 * d[k] + 1e-5 * e[k];
                b[k] = p[k];
            }
            soup_tri(&s, b, a, m);
        }
    } else if (!strcmp(name, "zero-area")) {
        uint32_t n = scaled(scale, 2000, 300);
        for (uint32_t i = 0; i < n; i++) {
            double p[3], e[3], a[3], b[3];
            for (int k = 0; k < 3; k++) {
                p[k] = (double)hs_rng_below(&r, 64) * 0.25;
                e[k] = (double)((int)hs_rng_below(&r, 9) - 4) * 0.125;
            }
            for (int k = 0; k < 3; k++) {
                a[k] = p[k] + e[k];
                b[k] = p[k] + (i % 4 == 1 ? 0.0 : 2 * e[k]); /* exactly collinear / coincident */
            }
            if (i % 4 == 3) { /* near-collinear: a line rounded from double */
                double d[3];
                unit(&r, d);
                double t1 = hs_rng_range(&r, 0.5, 3), t2 = hs_rng_range(&r, -3, -0.5);
                for (int k = 0; k < 3; k++) {
                    a[k] = p[k] + t1 * d[k];
                    b[k] = p[k] + t2 * d[k];
                }
            }
            soup_tri(&s, p, a, b);
        }
    } else if (!strcmp(name, "offset-1e7")) {
        uint32_t boxes = scaled(scale, 400, 60);
        for (uint32_t i = 0; i < boxes; i++) {
            double off = pow(10.0, 3.0 + 4.0 * (double)i / (boxes - 1));
            double size = pow(10.0, -2.0 + 3.0 * hs_rng_unit(&r)), lo[3], hi[3];
            for (int k = 0; k < 3; k++) {
                lo[k] = off + hs_rng_range(&r, 0, 50);
                hi[k] = lo[k] + size;
            }
            soup_box(&s, lo, hi, 1);
        }
    } else if (!strncmp(name, "far-", 4)) {
        double off = strtod(name + 4, NULL), sz = off * 1e-3;
        uint32_t boxes = scaled(scale, 300, 40);
        for (uint32_t i = 0; i < boxes; i++) {
            double lo[3], hi[3];
            for (int k = 0; k < 3; k++) {
                lo[k] = off + sz * hs_rng_range(&r, 0, 100);
                hi[k] = lo[k] + sz * hs_rng_range(&r, 0.5, 4);
            }
            soup_box(&s, lo, hi, 1);
        }
    } else if (!strcmp(name, "span-3e38")) {
        /* Boxes near both ends of the float range on x: slab and plane
         * distances (x - o) overflow float across the scene. */
        uint32_t boxes = scaled(scale, 200, 40);
        for (uint32_t i = 0; i < boxes; i++) {
            double lo[3], hi[3], sz = 1e36;
            lo[0] = (i & 1 ? 3e38 : -3.3e38) + sz * hs_rng_range(&r, 0, 20);
            for (int k = 1; k < 3; k++) lo[k] = sz * hs_rng_range(&r, -50, 50);
            for (int k = 0; k < 3; k++) hi[k] = lo[k] + sz * hs_rng_range(&r, 0.5, 4);
            soup_box(&s, lo, hi, 1);
        }
        /* Rays across the whole span: from x = -3.38e38 to points of the
         * boxes near +3e38, the direction scaled down (in double) so that
         * it stays finite; x - o overflows float for every plane there. */
        for (uint32_t i = 0; i < 2 * boxes; i++) {
            uint32_t tri = (12 * (2 * hs_rng_below(&r, boxes / 2) + 1) + hs_rng_below(&r, 12)) * 9;
            if (tri + 9 > 9 * s.n) continue;
            const float *f = s.v + tri;
            double a = hs_rng_unit(&r), bb = hs_rng_unit(&r) * (1 - a), q[3];
            for (int k = 0; k < 3; k++)
                q[k] = f[k] + a * (f[3 + k] - f[k]) + bb * (f[6 + k] - f[k]);
            hs_vec3 o = {-3.38e38f, (float)(1e36 * hs_rng_range(&r, -60, 60)), 0.0f};
            add_ray(c, o,
                    (hs_vec3){(float)((q[0] - o.x) * 1e-30), (float)((q[1] - o.y) * 1e-30),
                              (float)((q[2] - o.z) * 1e-30)},
                    0);
        }
    } else if (!strcmp(name, "city-enu") || !strcmp(name, "city-ecef")) {
        return gen_family("city", scaled(scale, 200000, 5000), name[5] == 'e' && name[6] == 'c',
                          &c->h, err);
    } else if (!strcmp(name, "planar")) {
        uint32_t n = scaled(scale, 500, 100);
        for (uint32_t i = 0; i < n; i++) {
            double a[3], b[3], cc[3];
            for (int k = 0; k < 2; k++) {
                a[k] = hs_rng_range(&r, 0, 10);
                b[k] = a[k] + hs_rng_range(&r, -3, 3);
                cc[k] = a[k] + hs_rng_range(&r, -3, 3);
            }
            a[2] = b[2] = cc[2] = 0;
            soup_tri(&s, a, b, cc);
        }
    } else if (!strcmp(name, "duplicates")) {
        uint32_t n = scaled(scale, 10000, 500);
        double a[3] = {1, 1, 1}, b[3] = {9, 1, 2}, cc[3] = {2, 9, 3};
        for (uint32_t i = 0; i < n; i++) soup_tri(&s, a, b, cc);
        double lo[3] = {0, 0, -1}, hi[3] = {10, 10, 0};
        soup_box(&s, lo, hi, 4);
    } else if (!strcmp(name, "huge")) {
        uint32_t n = scaled(scale, 1000000, 2000);
        double a[3] = {-10, -10, 0.5}, b[3] = {30, -10, 0.5}, cc[3] = {-10, 30, 0.5};
        soup_tri(&s, a, b, cc);
        for (uint32_t i = 0; i < n; i++) {
            double p[3] = {hs_rng_range(&r, 0, 10), hs_rng_range(&r, 0, 10), hs_rng_unit(&r)};
            double q[3] = {p[0] + 0.01, p[1], p[2]}, w[3] = {p[0], p[1] + 0.01, p[2] + 0.003};
            soup_tri(&s, p, q, w);
        }
    } else if (!strcmp(name, "chain")) {
        return gen_family("chain", scaled(scale, 20000, 2000), 0, &c->h, err);
    } else if (!strcmp(name, "closed")) {
        const int k = 8;
        double lo[3] = {-1, -1, -1}, hi[3] = {1, 1, 1};
        soup_box(&s, lo, hi, k);
        /* Rays from outside aimed exactly at grid vertices and edge points
         * (dyadic: exact floats), and axis rays with +-0.0 components
         * through grid lines: all enter the closed surface. */
        for (int i = 0; i <= 2 * k; i++)
            for (int j = 0; j <= 2 * k; j++) {
                float x = (float)(-1.0 + (double)i / k), y = (float)(-1.0 + (double)j / k);
                double d[3];
                unit(&r, d);
                hs_vec3 o = {(float)(5 * d[0]), (float)(5 * d[1]), 5.0f + (float)fabs(d[2])};
                hs_vec3 q = {x, y, 1.0f};
                /* Not at the cube's own edges: a rounded direction may graze
                 * past them. */
                if (i > 0 && i < 2 * k && j > 0 && j < 2 * k)
                    add_ray(c, o, (hs_vec3){q.x - o.x, q.y - o.y, q.z - o.z}, 1);
                float zx = (i & 1) ? -0.0f : 0.0f, zy = (j & 1) ? -0.0f : 0.0f;
                add_ray(c, (hs_vec3){x, y, 3.0f}, (hs_vec3){zx, zy, -1.0f}, 1);
                add_ray(c, (hs_vec3){x, -3.0f, y}, (hs_vec3){zx, 1.0f, zy}, 1);
                add_ray(c, (hs_vec3){-3.0f, x, y}, (hs_vec3){1.0f, zy, zx}, 1);
            }
    } else {
        return hs_fail(err, HS_ERR_INPUT, "robust: unknown case '%s'", name);
    }
    return soup_hier(&s, &c->h, err);
}

static void case_free(rcase *c) {
    hs_hier_free(c->h);
    hs_free(c->rays);
    hs_free(c->must_hit);
    memset(c, 0, sizeof *c);
}

/* ==== judging ========================================================= */

static void tally(hs_robust_row *row, const hs_kdr_judgement *j, const hs_hit *fh, int fhit) {
    row->rays++;
    switch (j->verdict) {
    case HS_KDR_MISSED: row->false_miss++; break;
    case HS_KDR_FALSE_HIT:
    case HS_KDR_WRONG_PRIM: row->false_hit++; break;
    case HS_KDR_T_ERROR: row->t_errors++; break;
    case HS_KDR_NEAR_TIE:
    case HS_KDR_BOUNDARY: row->excused++; break;
    default: break;
    }
    if (j->verdict == HS_KDR_AGREE && fhit && j->exact_hit) {
        if (j->t_tol > 0 && j->t_err / j->t_tol > row->t_err_tol)
            row->t_err_tol = j->t_err / j->t_tol;
        /* Relative to t, or to 2^-20 for hits at the origin (t ~ 0). */
        double rel = fabs((double)fh->t - j->exact_t) / fmax(j->exact_t, 0x1p-20);
        if (rel > row->t_err_rel) row->t_err_rel = rel;
    }
}

static hs_status judge_ray(hs_accel *a, const hs_exact_oracle *o, const hs_ray *ray, int must,
                           hs_robust_row *row, hs_err *err) {
    if (!hs_exact_ray_ok(ray)) return HS_OK;
    hs_hit fh;
    int fhit = hs_accel_intersect(a, ray, &fh, NULL);
    hs_kdr_judgement j;
    hs_status st = hs_proof_ray_judge(o, a->hier, ray, fhit, &fh, 0, &j, err);
    if (st != HS_OK) return st;
    if (must && !fhit && j.verdict != HS_KDR_MISSED) j.verdict = HS_KDR_MISSED;
    if (getenv("HS_ROBUST_DEBUG") && j.verdict >= HS_KDR_WRONG_PRIM)
        fprintf(stderr, "ray %a %a %a dir %a %a %a: float %d prim %u t %g, exact %d prim %u t %g\n",
                ray->org.x, ray->org.y, ray->org.z, ray->dir.x, ray->dir.y, ray->dir.z, fhit,
                fhit ? fh.prim : HS_NONE, fhit ? fh.t : 0.0, j.exact_hit, j.exact_prim, j.exact_t);
    tally(row, &j, &fh, fhit);
    return HS_OK;
}

/* Walks the built structure: the largest leaf and, for k-d trees, up to
 * cap split planes (axis, position). */
static hs_status walk(const hs_accel *a, hs_robust_row *row, int *axes, float *pos, uint32_t cap,
                      uint32_t *nplanes, hs_err *err) {
    hs_accel_node stk[512];
    uint32_t sp = 0;
    *nplanes = 0;
    stk[sp++] = hs_accel_root(a);
    while (sp) {
        hs_accel_node n = stk[--sp];
        hs_accel_node_info info;
        hs_status st = hs_accel_node_get(a, &n, &info, err);
        if (st != HS_OK) return st;
        if (info.kind == HS_ACCEL_LEAF) {
            if (info.nprims > row->max_leaf) row->max_leaf = info.nprims;
        } else if (info.kind == HS_ACCEL_INNER) {
            int ax;
            float p;
            if (*nplanes < cap && hs_accel_kd_split(a, &n, &ax, &p)) {
                axes[*nplanes] = ax;
                pos[(*nplanes)++] = p;
            }
            for (uint32_t i = 0; i < info.nchildren && sp < 512; i++) stk[sp++] = info.child[i];
        }
    }
    return HS_OK;
}

static float vget3(hs_vec3 v, int a) { return a == 0 ? v.x : (a == 1 ? v.y : v.z); }
static void vset3(hs_vec3 *v, int a, float x) {
    if (a == 0)
        v->x = x;
    else if (a == 1)
        v->y = x;
    else
        v->z = x;
}

static hs_status run_builder(const hs_accel_builder *b, const rcase *c, const hs_robust_opts *o,
                             const hs_exact_oracle *orc, hs_robust_row *row, hs_err *err) {
    hs_accel *a = NULL;
    hs_accel_params p;
    hs_accel_params_default(b, &p);
    double t0 = hs_now();
    hs_status st = hs_accel_build(b, c->h, &p, NULL, &a, err);
    if (st != HS_OK) return st;
    row->build_s = hs_now() - t0;
    hs_accel_stats as;
    hs_accel_stats_get(a, &as);
    row->n = c->h->ntris;
    row->depth = (uint32_t)as.depth_max;
    row->depth_cap = a->params.max_depth;
    row->depth_capped = a->params.max_depth && as.depth_max >= a->params.max_depth;
    row->nodes_per_prim = row->n ? (double)as.nodes / row->n : 0;
    row->refs_per_prim = row->n ? (double)as.refs / row->n : 0;
    enum { PLANES = 256 };
    int axes[PLANES];
    float pos[PLANES];
    uint32_t np = 0;
    st = walk(a, row, axes, pos, PLANES, &np, err);
    /* Random rays (the ray check's sampler), judged exactly. */
    if (st == HS_OK && c->h->ntris) {
        hs_kd_rays_opts ro;
        memset(&ro, 0, sizeof ro);
        ro.rays = o->rays;
        ro.seed = o->seed;
        hs_kd_rays_report rr;
        st = hs_proof_kd_rays(a, &ro, &rr, err);
        if (st == HS_OK) {
            row->rays += rr.rays;
            row->false_miss += rr.count[HS_KDR_MISSED];
            row->false_hit += rr.count[HS_KDR_FALSE_HIT] + rr.count[HS_KDR_WRONG_PRIM];
            row->t_errors += rr.count[HS_KDR_T_ERROR];
            row->excused += rr.count[HS_KDR_NEAR_TIE] + rr.count[HS_KDR_BOUNDARY];
            if (rr.t_err_max > row->t_err_tol) row->t_err_tol = rr.t_err_max;
        }
    }
    for (uint32_t i = 0; st == HS_OK && i < c->nrays; i++)
        st = judge_ray(a, orc, &c->rays[i], c->must_hit[i], row, err);
    /* Origins exactly on split planes: aimed at a triangle point, or lying
     * in the plane (the plane axis of the direction +0 or -0). */
    hs_rng r;
    hs_rng_seed(&r, o->seed + 99);
    for (uint32_t i = 0; st == HS_OK && i < 2 * np && c->h->ntris; i++) {
        const hs_tri *t = &c->h->tris[hs_rng_below(&r, c->h->ntris)];
        int ax = axes[i / 2];
        hs_vec3 q = t->v[hs_rng_below(&r, 3)], org;
        for (int k = 0; k < 3; k++)
            vset3(&org, k,
                  (float)hs_rng_range(&r, vget3(c->h->bounds.lo, k), vget3(c->h->bounds.hi, k)));
        vset3(&org, ax, pos[i / 2]);
        hs_vec3 d = {q.x - org.x, q.y - org.y, q.z - org.z};
        if (i & 1) vset3(&d, ax, (i & 2) ? -0.0f : 0.0f);
        hs_ray ray = {org, d, 0.0f, FLT_MAX};
        st = judge_ray(a, orc, &ray, 0, row, err);
    }
    hs_accel_free(a);
    row->fails = row->false_miss || row->false_hit || row->t_errors;
    return st;
}

/* city-ecef~enu: the same rays in both frames; exact first primitives. */
static hs_status cross_city(double scale, const hs_robust_opts *o, hs_robust_row *row,
                            hs_err *err) {
    hs_hier *he = NULL, *hc = NULL;
    hs_exact_oracle *oe = NULL, *oc = NULL;
    uint64_t n = scaled(scale, 200000, 5000);
    double org[3], rot[9];
    hs_status st = gen_family("city", n, 0, &he, err);
    if (st == HS_OK) st = gen_family("city", n, 1, &hc, err);
    if (st == HS_OK) st = hs_gen_city_frame(org, rot, err);
    if (st == HS_OK) st = hs_exact_oracle_new(he, &oe, err);
    if (st == HS_OK) st = hs_exact_oracle_new(hc, &oc, err);
    if (st == HS_OK && he->ntris != hc->ntris)
        st = hs_fail(err, HS_ERR_INTERNAL, "robust: the ENU and ECEF cities differ in size");
    hs_rng r;
    hs_rng_seed(&r, o->seed + 5);
    row->n = st == HS_OK ? he->ntris : 0;
    if (st == HS_OK) {
        /* Float rounding moves an ECEF coordinate of magnitude < 2^e by at
         * most half an ulp, 2^(e - 25); a vertex by sqrt(3) of that. */
        double m = 0;
        for (int k = 0; k < 3; k++)
            m = fmax(m, fmax(fabs(vget3(hc->bounds.lo, k)), fabs(vget3(hc->bounds.hi, k))));
        int e;
        frexp(m, &e);
        row->snap = sqrt(3.0) * ldexp(1.0, e - 25);
    }
    for (uint64_t i = 0; st == HS_OK && i < o->rays; i++) {
        /* From a point above the city to a point of a random triangle, in
         * double ENU, then each frame rounds its own ray to float. */
        const hs_tri *t = &he->tris[hs_rng_below(&r, he->ntris)];
        double a = hs_rng_unit(&r), bb = hs_rng_unit(&r) * (1 - a), q[3], p[3], qe[3], pe[3];
        for (int k = 0; k < 3; k++) {
            const float *f = &t->v[0].x;
            q[k] = f[k] + a * (f[3 + k] - f[k]) + bb * (f[6 + k] - f[k]);
            p[k] = (double)vget3(he->bounds.lo, k) +
                   hs_rng_unit(&r) * ((double)vget3(he->bounds.hi, k) - vget3(he->bounds.lo, k));
        }
        p[2] = (double)he->bounds.hi.z + 10 + 100 * hs_rng_unit(&r);
        for (int k = 0; k < 3; k++) {
            qe[k] = org[k] + rot[3 * k] * q[0] + rot[3 * k + 1] * q[1] + rot[3 * k + 2] * q[2];
            pe[k] = org[k] + rot[3 * k] * p[0] + rot[3 * k + 1] * p[1] + rot[3 * k + 2] * p[2];
        }
        /* The ECEF ray first (its origin snaps by up to 0.25 m at 5.5e6
         * m), then the same float ray mapped back to ENU, where rounding
         * is ~1e-4 m: both frames trace nearly the same line. */
        hs_ray rc = {{(float)pe[0], (float)pe[1], (float)pe[2]},
                     {(float)(qe[0] - pe[0]), (float)(qe[1] - pe[1]), (float)(qe[2] - pe[2])},
                     0,
                     FLT_MAX};
        const float *co = &rc.org.x, *cd = &rc.dir.x;
        double eo[3], ed[3];
        for (int k = 0; k < 3; k++) { /* rot is orthonormal: its inverse is its transpose */
            eo[k] = rot[k] * ((double)co[0] - org[0]) + rot[3 + k] * ((double)co[1] - org[1]) +
                    rot[6 + k] * ((double)co[2] - org[2]);
            ed[k] = rot[k] * cd[0] + rot[3 + k] * cd[1] + rot[6 + k] * cd[2];
        }
        hs_ray re = {{(float)eo[0], (float)eo[1], (float)eo[2]},
                     {(float)ed[0], (float)ed[1], (float)ed[2]},
                     0,
                     FLT_MAX};
        hs_exact_hit xe, xc;
        st = hs_exact_oracle_first_hit(oe, &re, &xe, err);
        if (st == HS_OK) st = hs_exact_oracle_first_hit(oc, &rc, &xc, err);
        if (st != HS_OK) break;
        row->rays++;
        if (xe.prim != xc.prim) {
            row->differ++;
            double len = sqrt((q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) +
                              (q[2] - p[2]) * (q[2] - p[2]));
            /* Each differing ray is put in the first class that explains it. */
            double edge = fmin(xe.hit ? xe.edge_dist : INFINITY, xc.hit ? xc.edge_dist : INFINITY);
            if (xe.hit && xc.hit && fabs(xe.t - xc.t) * len <= 1.0)
                row->differ_near++;
            else if ((xe.prim != HS_NONE && hs_tri_degenerate(&hc->tris[xe.prim])) ||
                     (xc.prim != HS_NONE && hs_tri_degenerate(&he->tris[xc.prim])))
                row->differ_degenerate++;
            else if (edge <= row->snap)
                row->differ_edge++;
            else
                row->differ_other++;
            if (getenv("HS_ROBUST_DEBUG"))
                fprintf(stderr,
                        "ecef~enu ray %llu: enu prim %d t %.9g edge %.4g; ecef prim %d t %.9g edge "
                        "%.4g; len %.4g dt*len %.4g\n",
                        (unsigned long long)i, xe.hit ? (int)xe.prim : -1, xe.t, xe.edge_dist,
                        xc.hit ? (int)xc.prim : -1, xc.t, xc.edge_dist, len,
                        xe.hit && xc.hit ? fabs(xe.t - xc.t) * len : -1.0);
        }
    }
    hs_exact_oracle_free(oe);
    hs_exact_oracle_free(oc);
    hs_hier_free(he);
    hs_hier_free(hc);
    return st;
}

/* ==== the run ========================================================= */

static int in_list(const char *list, const char *name) {
    if (!list) return 1;
    size_t l = strlen(name);
    for (const char *p = list; *p;) {
        const char *e = strchr(p, ',');
        size_t m = e ? (size_t)(e - p) : strlen(p);
        if (m == l && !strncmp(p, name, l)) return 1;
        if (!e) break;
        p = e + 1;
    }
    return 0;
}

/* Every name of list is one of names (NULL-terminated), else an error. */
static hs_status check_list(const char *list, const char *what, int (*known)(const char *, size_t),
                            hs_err *err) {
    if (!list) return HS_OK;
    for (const char *p = list; *p;) {
        const char *e = strchr(p, ',');
        size_t m = e ? (size_t)(e - p) : strlen(p);
        if (!known(p, m))
            return hs_fail(err, HS_ERR_INPUT, "robust: unknown %s '%.*s'", what, (int)m, p);
        if (!e) break;
        p = e + 1;
    }
    return HS_OK;
}

static int known_case(const char *p, size_t m) {
    for (int i = 0; case_names[i]; i++)
        if (strlen(case_names[i]) == m && !strncmp(case_names[i], p, m)) return 1;
    return 0;
}

static int known_builder(const char *p, size_t m) {
    for (size_t i = 0; hs_accel_builder_at(i); i++) {
        const char *nm = hs_accel_builder_at(i)->name;
        if (strlen(nm) == m && !strncmp(nm, p, m)) return 1;
    }
    return 0;
}

static void print_row(const hs_robust_row *w, int json, FILE *f) {
    if (json) {
        fprintf(f, "{\"check\":\"robust\",\"case\":");
        hs_json_str(f, w->name);
        fprintf(f, ",\"builder\":");
        hs_json_str_or_null(f, w->builder[0] ? w->builder : NULL);
        fprintf(f,
                ",\"n\":%llu,\"rays\":%llu,\"false_miss\":%llu,\"false_hit\":%llu,"
                "\"t_errors\":%llu,\"excused\":%llu,\"excused_fraction\":",
                (unsigned long long)w->n, (unsigned long long)w->rays,
                (unsigned long long)w->false_miss, (unsigned long long)w->false_hit,
                (unsigned long long)w->t_errors, (unsigned long long)w->excused);
        hs_json_num(f, w->rays ? (double)w->excused / w->rays : 0);
        fprintf(f, ",\"t_err_tol\":");
        hs_json_num(f, w->t_err_tol);
        fprintf(f, ",\"t_err_rel\":");
        hs_json_num(f, w->t_err_rel);
        fprintf(f, ",\"depth\":%u,\"depth_cap\":%u,\"depth_capped\":%s,\"max_leaf\":%llu,",
                w->depth, w->depth_cap, w->depth_capped ? "true" : "false",
                (unsigned long long)w->max_leaf);
        fprintf(f, "\"nodes_per_prim\":");
        hs_json_num(f, w->nodes_per_prim);
        fprintf(f, ",\"refs_per_prim\":");
        hs_json_num(f, w->refs_per_prim);
        fprintf(f, ",\"build_s\":");
        hs_json_num(f, w->build_s);
        fprintf(f,
                ",\"differ\":%llu,\"differ_near\":%llu,\"differ_degenerate\":%llu,"
                "\"differ_edge\":%llu,\"differ_other\":%llu,\"snap\":",
                (unsigned long long)w->differ, (unsigned long long)w->differ_near,
                (unsigned long long)w->differ_degenerate, (unsigned long long)w->differ_edge,
                (unsigned long long)w->differ_other);
        hs_json_num(f, w->snap);
        fprintf(f, ",\"holds\":%s}\n", w->fails ? "false" : "true");
    } else if (!w->builder[0]) {
        fprintf(f,
                "%-14s %-14s %8llu %7llu  exact first primitive differs on %llu rays: %llu "
                "with hit points within 1 m, %llu on a zero-area triangle, %llu with a hit within "
                "%.2f m (ECEF float snapping) of its triangle's edge, %llu unexplained\n",
                w->name, "(oracle)", (unsigned long long)w->n, (unsigned long long)w->rays,
                (unsigned long long)w->differ, (unsigned long long)w->differ_near,
                (unsigned long long)w->differ_degenerate, (unsigned long long)w->differ_edge,
                w->snap, (unsigned long long)w->differ_other);
    } else {
        fprintf(f,
                "%-14s %-14s %8llu %7llu %5llu %5llu %5llu %7.2f%% %9.2g %9.2g %3u/%-3u%s %7llu "
                "%6.2f %6.2f  %s\n",
                w->name, w->builder, (unsigned long long)w->n, (unsigned long long)w->rays,
                (unsigned long long)w->false_miss, (unsigned long long)w->false_hit,
                (unsigned long long)w->t_errors,
                w->rays ? 100.0 * (double)w->excused / w->rays : 0.0, w->t_err_tol, w->t_err_rel,
                w->depth, w->depth_cap, w->depth_capped ? "*" : " ",
                (unsigned long long)w->max_leaf, w->nodes_per_prim, w->refs_per_prim,
                w->fails ? "FAILS" : "ok");
    }
    fflush(f);
}

hs_status hs_robust_run(const hs_robust_opts *opts, FILE *out, hs_robust_summary *sum,
                        hs_err *err) {
    hs_robust_opts o;
    memset(&o, 0, sizeof o);
    if (opts) o = *opts;
    if (!o.rays) o.rays = 500;
    if (!(o.scale > 0)) o.scale = 1;
    if (o.scale > 1) return hs_fail(err, HS_ERR_INPUT, "robust: scale %g is above 1", o.scale);
    memset(sum, 0, sizeof *sum);
    hs_status st = check_list(o.cases, "case", known_case, err);
    if (st == HS_OK) st = check_list(o.builders, "builder", known_builder, err);
    if (st != HS_OK) return st;
    if (!o.json)
        fprintf(out, "%-14s %-14s %8s %7s %5s %5s %5s %8s %9s %9s %7s %7s %6s %6s\n", "case",
                "builder", "n", "rays", "miss", "fhit", "terr", "excused", "dt/tol", "dt/t",
                "depth", "maxleaf", "nod/n", "ref/n");
    /* the rows to come, for the meter: one per case and selected builder */
    uint64_t total = 0;
    for (int ci = 0; case_names[ci]; ci++) {
        if (!in_list(o.cases, case_names[ci])) continue;
        if (!strcmp(case_names[ci], "city-ecef~enu")) {
            total++;
            continue;
        }
        for (size_t bi = 0; hs_accel_builder_at(bi); bi++) {
            const hs_accel_builder *b = hs_accel_builder_at(bi);
            total += in_list(o.builders, b->name) && (o.builders || hs_accel_builder_standalone(b));
        }
    }
    hs_prog pr;
    hs_prog_init(&pr, "robust (case x builder rows)", total, 0);
    for (int ci = 0; case_names[ci] && st == HS_OK; ci++) {
        const char *cn = case_names[ci];
        if (!in_list(o.cases, cn)) continue;
        if (!strcmp(cn, "city-ecef~enu")) {
            hs_robust_row row;
            memset(&row, 0, sizeof row);
            snprintf(row.name, sizeof row.name, "%s", cn);
            st = cross_city(o.scale, &o, &row, err);
            if (st == HS_OK) {
                hs_prog_clear(&pr);
                print_row(&row, o.json, out);
                sum->rows++;
                hs_prog_step(&pr);
            }
            continue;
        }
        rcase c;
        st = make_case(cn, o.scale, o.seed, &c, err);
        hs_exact_oracle *orc = NULL;
        if (st == HS_OK) st = hs_exact_oracle_new(c.h, &orc, err);
        for (size_t bi = 0; st == HS_OK && hs_accel_builder_at(bi); bi++) {
            const hs_accel_builder *b = hs_accel_builder_at(bi);
            /* By default the standalone builders (accel.h); a builder made
             * for a previous frame only repeats a scratch build here. */
            if (!in_list(o.builders, b->name) || (!o.builders && !hs_accel_builder_standalone(b)))
                continue;
            hs_robust_row row;
            memset(&row, 0, sizeof row);
            snprintf(row.name, sizeof row.name, "%s", cn);
            snprintf(row.builder, sizeof row.builder, "%s/%s", b->structure, b->name);
            st = run_builder(b, &c, &o, orc, &row, err);
            if (st != HS_OK) break;
            hs_prog_clear(&pr);
            print_row(&row, o.json, out);
            sum->rows++;
            hs_prog_step(&pr);
            sum->failed_rows += row.fails != 0;
            sum->false_miss += row.false_miss;
            sum->false_hit += row.false_hit;
            sum->t_errors += row.t_errors;
        }
        hs_exact_oracle_free(orc);
        case_free(&c);
    }
    hs_prog_end(&pr);
    return st;
}
