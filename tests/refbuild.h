/* tests/refbuild.h: test-only reference k-d builder and scene helpers.
 *
 * rb_build: a median-split k-d tree (split the voxel's longest axis at the
 * median primitive centroid, until a node holds <= 4 primitives or is 20
 * deep), run through the real k-d driver (hs__kd_build_opts) so that it can
 * be built eagerly or lazily and is freed with hs_kd_free. It is no SAH
 * builder: it is simple enough to be obviously right, and its trees have
 * many straddling references and planes through vertices, which is what
 * traversal tests want. A primitive goes below when its bounds reach the
 * plane from below (lo <= s), above when they reach it from above (hi >= s):
 * every primitive whose bounds meet a child voxel is referenced there.
 *
 * Scene helpers build an hs_hier from a triangle soup (one mesh, one node).
 * Everything aborts on OOM (tests only). */
#ifndef HS_TEST_REFBUILD_H
#define HS_TEST_REFBUILD_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "builders/kd_build.h"
#include "scenes/hier.h"
#include "scenes/scene.h"

typedef struct rb_state {
    uint32_t n;
    uint32_t *prims;
} rb_state;

typedef struct rb_ctx {
    hs_kd_tree *t;
    hs_aabb *pb; /* primitive bounds */
    float *key;  /* scratch for the median */
    unsigned leaf_max, depth_cap;
} rb_ctx;

static unsigned rb_leaf_max = 4, rb_depth_cap = 20;

static rb_state *rb_state_new(uint32_t n) {
    rb_state *s = hs_xmalloc(sizeof *s);
    s->n = n;
    s->prims = hs_xmalloc((n ? n : 1) * sizeof(uint32_t));
    return s;
}
static void rb_state_free(void *ctx, void *st) {
    (void)ctx;
    rb_state *s = st;
    if (!s) return;
    hs_free(s->prims);
    hs_free(s);
}

static hs_status rb_init(hs_kd_tree *t, hs_counters *c, void **ctxp, void **root, hs_err *err) {
    (void)c;
    (void)err;
    const hs_hier *h = t->hier;
    rb_ctx *x = hs_xcalloc(1, sizeof *x);
    x->t = t;
    x->leaf_max = rb_leaf_max;
    x->depth_cap = rb_depth_cap;
    x->pb = hs_xmalloc((h->ntris ? h->ntris : 1) * sizeof(hs_aabb));
    x->key = hs_xmalloc((h->ntris ? h->ntris : 1) * sizeof(float));
    rb_state *s = rb_state_new(h->ntris);
    for (uint32_t i = 0; i < h->ntris; i++) {
        x->pb[i] = hs_tri_bounds(&h->tris[i]);
        s->prims[i] = i;
    }
    *ctxp = x;
    *root = s;
    return HS_OK;
}

static int rb_cmpf(const void *a, const void *b) {
    float x = *(const float *)a, y = *(const float *)b;
    return x < y ? -1 : x > y;
}

static hs_status rb_leaf(rb_ctx *x, rb_state *s, hs_kd_decision *out, hs_err *err) {
    out->leaf = 1;
    out->nrefs = s->n;
    out->refs = NULL;
    if (s->n) {
        out->refs = hs__kd_refs(x->t, s->n);
        if (!out->refs) {
            rb_state_free(x, s);
            return hs_fail(err, HS_ERR_NOMEM, "out of memory");
        }
        memcpy(out->refs, s->prims, s->n * sizeof(uint32_t));
    }
    rb_state_free(x, s);
    return HS_OK;
}

static hs_status rb_decide(void *ctx, void *st, hs_aabb vox, unsigned depth, hs_counters *c,
                           hs_kd_decision *out, hs_err *err) {
    (void)c;
    rb_ctx *x = ctx;
    rb_state *s = st;
    if (s->n <= x->leaf_max || depth >= x->depth_cap || depth >= x->t->params.max_depth)
        return rb_leaf(x, s, out, err);
    double ext[3] = {(double)vox.hi.x - vox.lo.x, (double)vox.hi.y - vox.lo.y,
                     (double)vox.hi.z - vox.lo.z};
    int a = ext[0] >= ext[1] ? (ext[0] >= ext[2] ? 0 : 2) : (ext[1] >= ext[2] ? 1 : 2);
    for (uint32_t i = 0; i < s->n; i++) {
        hs_aabb b = x->pb[s->prims[i]];
        x->key[i] = 0.5f * (hs_vget(b.lo, a) + hs_vget(b.hi, a));
    }
    qsort(x->key, s->n, sizeof(float), rb_cmpf);
    float pos = x->key[s->n / 2];
    if (!(pos > hs_vget(vox.lo, a) && pos < hs_vget(vox.hi, a))) return rb_leaf(x, s, out, err);
    rb_state *lo = rb_state_new(s->n), *hi = rb_state_new(s->n);
    lo->n = hi->n = 0;
    for (uint32_t i = 0; i < s->n; i++) {
        uint32_t p = s->prims[i];
        if (hs_vget(x->pb[p].lo, a) <= pos) lo->prims[lo->n++] = p;
        if (hs_vget(x->pb[p].hi, a) >= pos) hi->prims[hi->n++] = p;
    }
    if (lo->n == s->n && hi->n == s->n) { /* no progress: everything straddles */
        rb_state_free(x, lo);
        rb_state_free(x, hi);
        return rb_leaf(x, s, out, err);
    }
    rb_state_free(x, s);
    out->leaf = 0;
    out->axis = a;
    out->pos = pos;
    out->below = lo;
    out->above = hi;
    return HS_OK;
}

static void rb_fini(void *ctx) {
    rb_ctx *x = ctx;
    if (!x) return;
    hs_free(x->pb);
    hs_free(x->key);
    hs_free(x);
}

static const hs_kd_ops rb_ops = {rb_init, rb_decide, rb_state_free, rb_fini};

/* Median-split tree over h (lazy: only the root, expanded by traversal). */
static inline hs_kd_tree *rb_build(const hs_hier *h, int lazy) {
    hs_kd_params p;
    hs_kd_params_default(&p, HS_KD_SORT);
    p.lazy = lazy;
    p.max_depth = rb_depth_cap;
    hs_kd_tree *t = NULL;
    hs_err err;
    if (hs__kd_build_opts(h, &p, NULL, &rb_ops, NULL, &t, &err) != HS_OK) {
        fprintf(stderr, "rb_build: %s\n", err.msg);
        exit(1);
    }
    return t;
}

/* ==== scenes ========================================================== */

/* A hierarchy over a triangle soup: one mesh, one node, its triangles
 * grouped by 16 in index order (hs_hier_opts.mesh_group), so that the
 * from-hierarchy builders have a hierarchy to refine; primitive i is
 * tris[i]. */
static inline hs_hier *rb_hier(const hs_tri *tris, uint32_t n) {
    hs_scene *s = hs_scene_new();
    float *pos = hs_xmalloc((size_t)(n ? n : 1) * 9 * sizeof(float));
    uint32_t *idx = hs_xmalloc((size_t)(n ? n : 1) * 3 * sizeof(uint32_t));
    for (uint32_t i = 0; i < n; i++) {
        memcpy(pos + 9 * (size_t)i, &tris[i], 9 * sizeof(float));
        for (int k = 0; k < 3; k++) idx[3 * (size_t)i + k] = 3 * i + (uint32_t)k;
    }
    uint32_t m = hs_scene_add_mesh(s, "soup", 3 * n, pos, n, idx);
    uint32_t nd = hs_scene_add_node(s, "root", NULL, m);
    hs_scene_add_root(s, nd);
    hs_err err;
    hs_hier *h = NULL;
    hs_hier_opts ho = {16};
    if (hs_scene_validate(s, &err) != HS_OK || hs_hier_from_scene(s, &ho, &h, &err) != HS_OK) {
        fprintf(stderr, "rb_hier: %s\n", err.msg);
        exit(1);
    }
    hs_scene_free(s);
    for (uint32_t i = 0; i < n; i++)
        if (memcmp(&h->tris[i], &tris[i], sizeof(hs_tri)) != 0) {
            fprintf(stderr, "rb_hier: triangle %u moved\n", i);
            exit(1);
        }
    return h;
}

static inline hs_vec3 rb_v(float x, float y, float z) {
    hs_vec3 v = {x, y, z};
    return v;
}

/* Morton sort key (10 bits per axis of the centroid in [-0.5, 1.5]^3). */
typedef struct rb_key {
    uint32_t code, index;
} rb_key;
static inline uint32_t rb_spread(uint32_t x) {
    x &= 0x3ff;
    x = (x | x << 16) & 0x30000ff;
    x = (x | x << 8) & 0x300f00f;
    x = (x | x << 4) & 0x30c30c3;
    x = (x | x << 2) & 0x9249249;
    return x;
}
static inline int rb_cmpkey(const void *a, const void *b) {
    const rb_key *x = a, *y = b;
    if (x->code != y->code) return x->code < y->code ? -1 : 1;
    return x->index < y->index ? -1 : x->index > y->index;
}

/* n random triangles in [0,1]^3, edges up to 'size' long, in Morton order
 * of their centroids: the index-order groups of rb_hier are then spatially
 * coherent, a hierarchy worth building from. */
static inline hs_tri *rb_random_tris(uint32_t n, float size, uint64_t seed) {
    hs_rng r;
    hs_rng_seed(&r, seed);
    hs_tri *t = hs_xmalloc((n ? n : 1) * sizeof(hs_tri));
    for (uint32_t i = 0; i < n; i++) {
        float c[3];
        for (int k = 0; k < 3; k++) c[k] = (float)hs_rng_unit(&r);
        for (int j = 0; j < 3; j++)
            t[i].v[j] = rb_v(c[0] + size * (float)hs_rng_range(&r, -0.5, 0.5),
                             c[1] + size * (float)hs_rng_range(&r, -0.5, 0.5),
                             c[2] + size * (float)hs_rng_range(&r, -0.5, 0.5));
    }
    rb_key *k = hs_xmalloc((n ? n : 1) * sizeof *k);
    for (uint32_t i = 0; i < n; i++) {
        uint32_t q[3];
        for (int a = 0; a < 3; a++) {
            float c = (hs_vget(t[i].v[0], a) + hs_vget(t[i].v[1], a) + hs_vget(t[i].v[2], a)) /
                      3.0f;
            float u = (c + 0.5f) / 2.0f * 1024.0f;
            q[a] = u <= 0 ? 0u : (u >= 1023 ? 1023u : (uint32_t)u);
        }
        k[i].code = rb_spread(q[0]) | rb_spread(q[1]) << 1 | rb_spread(q[2]) << 2;
        k[i].index = i;
    }
    qsort(k, n, sizeof *k, rb_cmpkey);
    hs_tri *o = hs_xmalloc((n ? n : 1) * sizeof(hs_tri));
    for (uint32_t i = 0; i < n; i++) o[i] = t[k[i].index];
    hs_free(t);
    hs_free(k);
    return o;
}

/* The closed surface of the box [0,1]^3 (whose corners are exact), each face
 * a g x g grid of quads split into 2 triangles: 12 g^2 triangles sharing
 * every edge and vertex exactly. */
static inline hs_tri *rb_box_tris(uint32_t g, uint32_t *n_out) {
    uint32_t n = 12 * g * g, k = 0;
    hs_tri *t = hs_xmalloc(n * sizeof(hs_tri));
    for (int axis = 0; axis < 3; axis++)
        for (int side = 0; side < 2; side++)
            for (uint32_t i = 0; i < g; i++)
                for (uint32_t j = 0; j < g; j++) {
                    float u0 = (float)i / g, u1 = (float)(i + 1) / g;
                    float v0 = (float)j / g, v1 = (float)(j + 1) / g;
                    float w = (float)side;
                    float q[4][3];
                    float uv[4][2] = {{u0, v0}, {u1, v0}, {u1, v1}, {u0, v1}};
                    for (int c = 0; c < 4; c++) {
                        q[c][axis] = w;
                        q[c][(axis + 1) % 3] = uv[c][0];
                        q[c][(axis + 2) % 3] = uv[c][1];
                    }
                    int tri_idx[2][3] = {{0, 1, 2}, {0, 2, 3}};
                    for (int s = 0; s < 2; s++) {
                        for (int c = 0; c < 3; c++) {
                            float *p = q[tri_idx[s][c]];
                            t[k].v[c] = rb_v(p[0], p[1], p[2]);
                        }
                        k++;
                    }
                }
    *n_out = n;
    return t;
}

#endif
