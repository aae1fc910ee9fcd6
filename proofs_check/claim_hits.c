/* proofs_check/claim_hits.c: per-pixel hit files judged by the exact
 * oracle (claim_hits.h). */
#include "claim_hits.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "builders/view_trace.h"
#include "proofs_check/exact.h"

static const char *const verdict_keys[HS_HJ_COUNT] = {"exact", "tie_other", "farther", "false_hit",
                                                      "false_miss"};

const char *hs_hits_verdict_key(hs_hits_verdict v) {
    return (unsigned)v < HS_HJ_COUNT ? verdict_keys[v] : "unknown";
}

void hs_claim_hits_opts_default(hs_claim_hits_opts *o) {
    memset(o, 0, sizeof *o);
    o->sample = 1000;
    o->seed = 1;
    o->max_judge = 10000;
    o->list_max = 20;
}

void hs_claim_hits_free(hs_claim_hits *x) {
    if (!x) return;
    free(x->list);
    x->list = NULL;
    x->nlist = 0;
}

/* 1 if p is in the exact hit's tie set (asking the oracle again when the
 * set is longer than it lists). */
static hs_status in_ties(const hs_exact_hit *x, const hs_hier *h, const hs_ray *ray, uint32_t p,
                         int *tie, hs_err *err) {
    uint32_t m = x->nties < HS_EXACT_MAX_TIES ? x->nties : HS_EXACT_MAX_TIES;
    *tie = 0;
    for (uint32_t i = 0; i < m; i++)
        if (x->ties[i] == p) {
            *tie = 1;
            return HS_OK;
        }
    if (x->nties <= HS_EXACT_MAX_TIES) return HS_OK;
    hs_exact_rt rt;
    hs_status st = hs_exact_ray_tri(ray, &h->tris[p], &rt, err);
    if (st != HS_OK || !rt.hit) return st;
    int c;
    st = hs_exact_ray_cmp(ray, &h->tris[p], &h->tris[x->prim], &c, err);
    if (st == HS_OK) *tie = c == 0;
    return st;
}

/* The verdict of one record (prim p, -1 for a miss) against x. */
static hs_status judge_one(const hs_exact_hit *x, const hs_hier *h, const hs_ray *ray, int32_t p,
                           hs_hits_verdict *v, double *gap, hs_err *err) {
    *gap = 0;
    if (p < 0) {
        *v = x->hit ? HS_HJ_FALSE_MISS : HS_HJ_EXACT;
        return HS_OK;
    }
    if (!x->hit) {
        *v = HS_HJ_FALSE_HIT;
        return HS_OK;
    }
    if ((uint32_t)p == x->prim) {
        *v = HS_HJ_EXACT;
        return HS_OK;
    }
    int tie;
    hs_status st = in_ties(x, h, ray, (uint32_t)p, &tie, err);
    if (st != HS_OK) return st;
    if (tie) {
        *v = HS_HJ_TIE_OTHER;
        return HS_OK;
    }
    hs_exact_rt rt;
    st = hs_exact_ray_tri(ray, &h->tris[p], &rt, err);
    if (st != HS_OK) return st;
    if (!rt.hit) {
        *v = HS_HJ_FALSE_HIT;
        return HS_OK;
    }
    *v = HS_HJ_FARTHER;
    *gap = x->t > 0 ? rt.t / x->t - 1.0 : INFINITY;
    return HS_OK;
}

static int same_camera(const hs_hits *a, const hs_hits *b) {
    return a->w == b->w && a->h == b->h && !memcmp(a->view.eye, b->view.eye, sizeof a->view.eye) &&
           !memcmp(a->view.target, b->view.target, sizeof a->view.target) &&
           !memcmp(a->view.up, b->view.up, sizeof a->view.up) && a->view.fov_y == b->view.fov_y;
}

static hs_status bad_input(hs_check_result *r, hs_err *err, const char *msg) {
    hs_err e2;
    hs_check_set_verdict(r, HS_VERDICT_BAD_INPUT, &e2, "%s", msg);
    return hs_fail(err, HS_ERR_INPUT, "%s", msg);
}

static hs_status check_prims(const hs_hits *f, const char *which, const hs_hier *h,
                             hs_check_result *r, hs_err *err) {
    for (uint64_t i = 0; i < (uint64_t)f->w * f->h; i++)
        if (f->prim[i] >= 0 && (uint32_t)f->prim[i] >= h->ntris) {
            char msg[200];
            snprintf(msg, sizeof msg, "%s: pixel %llu names primitive %d; the scene has %u", which,
                     (unsigned long long)i, (int)f->prim[i], h->ntris);
            return bad_input(r, err, msg);
        }
    return HS_OK;
}

/* Judges pixel i; appends it to the list when it is not exact in A or B. */
static hs_status judge_pixel(const hs_exact_oracle *o, const hs_hier *h, const hs_camera *cam,
                             const hs_hits *a, const hs_hits *b, uint64_t i,
                             const hs_claim_hits_opts *opt, hs_claim_hits *x, hs_err *err) {
    hs_ray ray = hs_camera_ray(cam, (uint32_t)(i % a->w), (uint32_t)(i / a->w));
    hs_exact_hit eh;
    hs_status st = hs_exact_oracle_first_hit(o, &ray, &eh, err);
    if (st != HS_OK) return st;
    hs_hits_pixel px;
    memset(&px, 0, sizeof px);
    px.pixel = i;
    px.prim[0] = a->prim[i];
    px.t[0] = a->t[i];
    px.prim[1] = b ? b->prim[i] : -1;
    px.t[1] = b ? b->t[i] : INFINITY;
    px.exact_prim = eh.hit ? (int32_t)eh.prim : -1;
    px.nties = eh.nties;
    px.exact_t = eh.hit ? eh.t : INFINITY;
    px.edge_dist = eh.hit ? eh.edge_dist : 0;
    px.differ = b && a->prim[i] != b->prim[i];
    int listed = 0;
    for (int f = 0; f < (b ? 2 : 1); f++) {
        st = judge_one(&eh, h, &ray, px.prim[f], &px.verdict[f], &px.gap[f], err);
        if (st != HS_OK) return st;
        x->count[f][px.verdict[f]]++;
        if (px.verdict[f] == HS_HJ_FARTHER && px.gap[f] > x->gap_max[f]) x->gap_max[f] = px.gap[f];
        if (px.verdict[f] != HS_HJ_EXACT) listed = 1;
    }
    x->judged++;
    if (listed && x->nlist < opt->list_max) x->list[x->nlist++] = px;
    return HS_OK;
}

static int cmp_u64(const void *p, const void *q) {
    uint64_t a = *(const uint64_t *)p, b = *(const uint64_t *)q;
    return (a > b) - (a < b);
}

/* The pixels to judge, ascending and distinct: differing ones (at most
 * max_judge) and `sample` random ones. */
static hs_status pick(const hs_hits *a, const hs_hits *b, const hs_claim_hits_opts *o,
                      hs_claim_hits *x, uint64_t **out, size_t *nout, hs_err *err) {
    uint64_t n = x->pixels, ns = o->sample < n ? o->sample : n;
    for (uint64_t i = 0; b && i < n; i++)
        if (a->prim[i] != b->prim[i]) x->differ++;
    x->judged_differ = x->differ < o->max_judge ? x->differ : o->max_judge;
    size_t cap = (size_t)(x->judged_differ + ns);
    uint64_t *p = malloc((cap ? cap : 1) * sizeof *p);
    if (!p) return hs_fail(err, HS_ERR_NOMEM, "out of memory choosing pixels");
    size_t k = 0;
    for (uint64_t i = 0; b && i < n && k < x->judged_differ; i++)
        if (a->prim[i] != b->prim[i]) p[k++] = i;
    if (ns == n) {
        k = 0;
        for (uint64_t i = 0; i < n; i++) p[k++] = i;
    } else {
        hs_rng rng;
        hs_rng_seed(&rng, o->seed);
        for (uint64_t s = 0; s < ns; s++) p[k++] = hs_rng_next(&rng) % n;
    }
    qsort(p, k, sizeof *p, cmp_u64);
    size_t m = 0;
    for (size_t i = 0; i < k; i++)
        if (m == 0 || p[i] != p[m - 1]) p[m++] = p[i];
    *out = p;
    *nout = m;
    return HS_OK;
}

static hs_status report(const hs_claim_hits *x, const hs_hits *a, const hs_hits *b,
                        hs_check_result *r, hs_err *err) {
    hs_status st = HS_OK;
#define ADD_INT(name, v, unit)                                                    \
    do {                                                                          \
        if (st == HS_OK) st = hs_check_add_int(r, name, (int64_t)(v), unit, err); \
    } while (0)
    if (st == HS_OK) st = hs_check_add_str(r, "file_a_builder", a->builder, err);
    if (b && st == HS_OK) st = hs_check_add_str(r, "file_b_builder", b->builder, err);
    ADD_INT("pixels", x->pixels, "pixels");
    if (b) ADD_INT("differ", x->differ, "pixels");
    if (b) ADD_INT("judged_differ", x->judged_differ, "pixels");
    ADD_INT("judged", x->judged, "pixels");
    for (int f = 0; f < (b ? 2 : 1); f++)
        for (int v = 0; v < HS_HJ_COUNT; v++) {
            char name[48];
            snprintf(name, sizeof name, "%s_%s", f ? "b" : "a", verdict_keys[v]);
            ADD_INT(name, x->count[f][v], "pixels");
        }
    for (int f = 0; f < (b ? 2 : 1); f++)
        if (st == HS_OK)
            st = hs_check_add_num(r, f ? "b_gap_max" : "a_gap_max", x->gap_max[f],
                                  "relative exact t", err);
#undef ADD_INT
    return st;
}

hs_status hs_claim_hits_run(const hs_hier *h, const hs_hits *a, const hs_hits *b,
                            const hs_claim_hits_opts *o, const char *input, hs_claim_hits *x,
                            hs_check_result *r, hs_err *err) {
    memset(x, 0, sizeof *x);
    hs_claim_hits_opts dflt;
    if (!o) {
        hs_claim_hits_opts_default(&dflt);
        o = &dflt;
    }
    hs_status st = hs_check_init(r, "hits", HS_CLAIM_HITS_TITLE, HS_CLAIM_HITS_SECTION, err);
    if (st != HS_OK) return st;
    if (input && (st = hs_check_set_input(r, input, err)) != HS_OK) return st;
    if ((st = hs_check_set_bound(r, 0, err, "no judged pixel of %s wrong", a->builder)) != HS_OK)
        return st;
    x->pixels = (uint64_t)a->w * a->h;
    x->have_b = b != NULL;
    if (b && !same_camera(a, b))
        return bad_input(r, err, "the two hits files have different cameras or sizes");
    if ((st = check_prims(a, "file A", h, r, err)) != HS_OK) return st;
    if (b && (st = check_prims(b, "file B", h, r, err)) != HS_OK) return st;
    hs_camera cam;
    if ((st = hs_camera_init(&cam, &a->view, a->w, a->h, err)) != HS_OK) return st;
    x->list = malloc(((size_t)o->list_max + 1) * sizeof *x->list);
    if (!x->list) return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    uint64_t *pix = NULL;
    size_t np = 0;
    if ((st = pick(a, b, o, x, &pix, &np, err)) != HS_OK) return st;
    hs_exact_oracle *orc = NULL;
    st = hs_exact_oracle_new(h, &orc, err);
    for (size_t i = 0; i < np && st == HS_OK; i++)
        st = judge_pixel(orc, h, &cam, a, b, pix[i], o, x, err);
    hs_exact_oracle_free(orc);
    free(pix);
    if (st != HS_OK) return st;
    if ((st = report(x, a, b, r, err)) != HS_OK) return st;
    uint64_t wrong = x->count[0][HS_HJ_FARTHER] + x->count[0][HS_HJ_FALSE_HIT] +
                     x->count[0][HS_HJ_FALSE_MISS];
    if (wrong)
        return hs_check_set_verdict(r, HS_VERDICT_FAILS, err,
                                    "%llu of %llu judged pixels of %s are not the exact first hit "
                                    "(%llu farther, %llu false hits, %llu false misses)",
                                    (unsigned long long)wrong, (unsigned long long)x->judged,
                                    a->builder, (unsigned long long)x->count[0][HS_HJ_FARTHER],
                                    (unsigned long long)x->count[0][HS_HJ_FALSE_HIT],
                                    (unsigned long long)x->count[0][HS_HJ_FALSE_MISS]);
    return hs_check_set_verdict(
        r, HS_VERDICT_HOLDS, err,
        "all %llu judged pixels of %s are the exact first hit (%llu the tie's lowest index, %llu "
        "another member of the tie)",
        (unsigned long long)x->judged, a->builder, (unsigned long long)x->count[0][HS_HJ_EXACT],
        (unsigned long long)x->count[0][HS_HJ_TIE_OTHER]);
}
