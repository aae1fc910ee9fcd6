/* builders/kd_accel.c: the k-d tree as the first hs_accel implementation,
 * over the public k-d API (kdtree.h, kd_trace.h, kd_validate.h), and the
 * registry entries of the five k-d builders (see kd_accel.h). */
#include "kd_accel.h"

#include <stdlib.h>
#include <string.h>

#include "accel_registry.h"
#include "kd_trace.h"
#include "kd_validate.h"
#include "kdtree.h"

/* ==== the structure ==================================================== */

static hs_kd_tree *tree(const hs_accel *a) { return (hs_kd_tree *)a->impl; }

static int kd_intersect(hs_accel *a, const hs_ray *r, hs_hit *hit, hs_counters *c,
                        hs_ray_cost *cost) {
    return hs_kd_intersect_cost(tree(a), r, hit, c, cost);
}

static int kd_occluded(hs_accel *a, const hs_ray *r, hs_counters *c, hs_ray_cost *cost) {
    return hs_kd_occluded(tree(a), r, c, cost);
}

static hs_accel_node kd_root(const hs_accel *a) {
    hs_accel_node n = {tree(a)->root, tree(a)->bounds, 0};
    return n;
}

static hs_accel_kind kind_of(uint32_t k) {
    return k < 3 ? HS_ACCEL_INNER : k == HS_KD_LEAF ? HS_ACCEL_LEAF : HS_ACCEL_UNBUILT;
}

static hs_status kd_node(const hs_accel *a, const hs_accel_node *n, hs_accel_node_info *out,
                         hs_err *err) {
    (void)a;
    const hs_kd_node *kn = n->ref;
    if (!kn) return hs_fail(err, HS_ERR_INTERNAL, "no node (depth %u)", n->depth);
    const uint32_t k = hs_kd_kind(kn);
    out->nchildren = 0;
    out->nprims = 0;
    out->prims = NULL;
    if (k < 3) {
        if (!kn->p.child)
            return hs_fail(err, HS_ERR_INTERNAL, "inner node without children at depth %u",
                           n->depth);
        /* Child voxels: the parent's, cut at the plane (kdtree.h). */
        const float s = kn->u.split;
        hs_aabb lo, hi;
        hs_aabb_split(n->bounds, (int)k, s, &lo, &hi);
        out->kind = HS_ACCEL_INNER;
        out->nchildren = 2;
        out->child[0] = (hs_accel_node){&kn->p.child[0], lo, n->depth + 1};
        out->child[1] = (hs_accel_node){&kn->p.child[1], hi, n->depth + 1};
        return HS_OK;
    }
    if (k == HS_KD_LEAF) {
        out->kind = HS_ACCEL_LEAF;
        out->nprims = kn->u.count;
        out->prims = kn->p.refs;
        return HS_OK;
    }
    if (k == HS_KD_UNBUILT) {
        out->kind = HS_ACCEL_UNBUILT;
        return HS_OK;
    }
    return hs_fail(err, HS_ERR_INTERNAL, "node of unknown kind %u at depth %u", k, n->depth);
}

static int kd_split(const hs_accel *a, const hs_accel_node *n, int *axis, float *pos) {
    (void)a;
    const hs_kd_node *kn = n->ref;
    const uint32_t k = kn ? hs_kd_kind(kn) : HS_KD_UNBUILT;
    if (k >= 3) return 0;
    *axis = (int)k;
    *pos = kn->u.split;
    return 1;
}

static hs_accel_kind kd_expand(hs_accel *a, const hs_accel_node *n, hs_counters *c) {
    return kind_of(hs_kd_expand(tree(a), (hs_kd_node *)n->ref, c));
}

static hs_status kd_expand_all(hs_accel *a, hs_counters *c, hs_err *err) {
    return hs_kd_expand_all(tree(a), c, err);
}

static void kd_stats(const hs_accel *a, hs_accel_stats *s) {
    const hs_kd_tree *t = tree(a);
    s->nodes = t->nodes;
    s->leaves = t->leaves;
    s->refs = t->refs;
    s->unbuilt = t->unbuilt;
    s->depth_max = t->depth_max;
    s->build_seconds = t->build_seconds;
    s->expand_seconds = t->expand_seconds;
}

static uint64_t kd_distinct(const hs_accel *a) { return hs_kd_distinct_refs(tree(a)); }

static hs_status kd_validate(const hs_accel *a, hs_err *err) {
    return hs_kd_validate(tree(a), hs_accel_clipped(a), err);
}

static void kd_destroy(hs_accel *a) {
    if (a->owns_impl) hs_kd_free(tree(a));
    a->impl = NULL;
}

static const hs_accel_ops kd_ops = {
    "kd",      kd_intersect,  kd_occluded, kd_root,     kd_node,     kd_split,
    kd_expand, kd_expand_all, kd_stats,    kd_distinct, kd_validate, kd_destroy,
};

/* ==== building ========================================================= */

static void params_from_tree(const hs_kd_params *kp, hs_accel_params *p) {
    memset(p, 0, sizeof *p);
    p->sah = kp->sah;
    p->max_depth = kp->max_depth;
    p->a = kp->a;
    p->order = kp->order == HS_REFINE_AREA ? HS_ACCEL_ORDER_AREA : HS_ACCEL_ORDER_FIFO;
    p->samples = kp->scan_samples;
    p->dig = kp->dig;
    p->lazy = kp->lazy;
}

void hs__kd_accel_defaults(const hs_accel_builder *b, hs_accel_params *p) {
    const hs__kd_accel_impl *im = b->impl;
    hs_kd_params kp;
    hs_kd_params_default(&kp, im->method);
    params_from_tree(&kp, p);
}

hs_status hs__kd_accel_build(const hs_accel_builder *b, const hs_hier *h, const hs_accel_params *p,
                             hs_counters *c, hs_accel **out, hs_err *err) {
    const hs__kd_accel_impl *im = b->impl;
    *out = NULL;
    hs_kd_params kp;
    hs_kd_params_default(&kp, im->method);
    kp.sah = p->sah;
    kp.max_depth = p->max_depth;
    kp.a = p->a;
    kp.order = p->order == HS_ACCEL_ORDER_AREA ? HS_REFINE_AREA : HS_REFINE_FIFO;
    kp.scan_samples = p->samples;
    kp.dig = p->dig;
    kp.lazy = p->lazy;
    hs_accel *a = calloc(1, sizeof *a);
    if (!a) return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    hs_kd_tree *t = NULL;
    hs_kd_opts o;
    hs__kd_opts_default(&o);
    o.record = p->record;
    hs_status st = hs__kd_build_opts(h, &kp, &o, im->ops, c, &t, err);
    if (st != HS_OK) {
        free(a);
        return st;
    }
    a->ops = &kd_ops;
    a->builder = b;
    a->hier = h;
    a->bounds = t->bounds;
    params_from_tree(&t->params, &a->params);
    a->impl = t;
    a->owns_impl = 1;
    *out = a;
    return HS_OK;
}

static const hs__kd_accel_impl sort_impl = {HS_KD_SORT, NULL},
                               sort_clip_impl = {HS_KD_SORT_CLIP, NULL},
                               scan_impl = {HS_KD_SCAN, NULL}, hier_impl = {HS_KD_HIER, NULL},
                               hier_scan_impl = {HS_KD_HIER_SCAN, NULL};

#define HIER_OPTS (HS__KD_OPTS_COMMON | HS_AOPT_A | HS_AOPT_ORDER | HS_AOPT_DIG)

const hs_accel_builder hs__kd_sort_builder = {"sort",
                                              "kd",
                                              "exact SAH, one up-front event sort, O(n log n)",
                                              HS__KD_OPTS_COMMON,
                                              0,
                                              hs__kd_accel_defaults,
                                              hs__kd_accel_build,
                                              &sort_impl};
const hs_accel_builder hs__kd_sort_clip_builder = {
    "sort-clip",
    "kd",
    "exact SAH, perfect splits (triangles clipped to voxels)",
    HS__KD_OPTS_COMMON,
    HS_ACCEL_CLIPPED,
    hs__kd_accel_defaults,
    hs__kd_accel_build,
    &sort_clip_impl};
const hs_accel_builder hs__kd_scan_builder = {"scan",
                                              "kd",
                                              "sampled SAH counts per axis (Hunt et al. 2006)",
                                              HS__KD_OPTS_COMMON | HS_AOPT_SAMPLES,
                                              0,
                                              hs__kd_accel_defaults,
                                              hs__kd_accel_build,
                                              &scan_impl};
const hs_accel_builder hs__kd_hier_builder = {
    "hier",
    "kd",
    "from the input hierarchy: a cut of >= a nodes (sec. 5)",
    HIER_OPTS,
    0,
    hs__kd_accel_defaults,
    hs__kd_accel_build,
    &hier_impl};
const hs_accel_builder hs__kd_hier_scan_builder = {
    "hier-scan",
    "kd",
    "from the input hierarchy, the cut scanned (sec. 7)",
    HIER_OPTS | HS_AOPT_SAMPLES,
    0,
    hs__kd_accel_defaults,
    hs__kd_accel_build,
    &hier_scan_impl};

/* ==== trees built without the registry (tests) ========================= */

void hs_accel_borrow_kd(struct hs_kd_tree *t, hs_accel *out) {
    memset(out, 0, sizeof *out);
    out->ops = &kd_ops;
    out->builder = hs_accel_builder_find("kd", hs_kd_method_name(t->params.method));
    out->hier = t->hier;
    out->bounds = t->bounds;
    params_from_tree(&t->params, &out->params);
    out->impl = t;
    out->owns_impl = 0;
}
