/* builders/accel.c: the builder registry, the hs_accel entry points and the
 * structure-neutral validation (see accel.h). */
#include "accel.h"

#include <inttypes.h>
#include <stdlib.h>
#include <string.h>

#include "accel_registry.h"

/* ==== registry ========================================================= */

/* Every builder (accel_registry.h: the list, one line per builder). */
#define ENTRY(b) &b,
static const hs_accel_builder *const registry[] = {HS_ACCEL_BUILDERS(ENTRY)};
#undef ENTRY

size_t hs_accel_builder_count(void) { return sizeof registry / sizeof registry[0]; }

const hs_accel_builder *hs_accel_builder_at(size_t i) {
    return i < hs_accel_builder_count() ? registry[i] : NULL;
}

const hs_accel_builder *hs_accel_builder_find(const char *st, const char *name) {
    if (!name) return NULL;
    for (size_t i = 0; i < hs_accel_builder_count(); i++)
        if ((!st || !strcmp(st, registry[i]->structure)) && !strcmp(name, registry[i]->name))
            return registry[i];
    return NULL;
}

char *hs_accel_builder_names(const char *st, const char *sep, char *buf, size_t cap) {
    size_t n = 0;
    if (cap) buf[0] = '\0';
    for (size_t i = 0; i < hs_accel_builder_count() && cap; i++) {
        if (st && strcmp(st, registry[i]->structure)) continue;
        int k = snprintf(buf + n, cap - n, "%s%s", n ? sep : "", registry[i]->name);
        if (k < 0 || (size_t)k >= cap - n) break;
        n += (size_t)k;
    }
    return buf;
}

void hs_accel_params_default(const hs_accel_builder *b, hs_accel_params *p) {
    memset(p, 0, sizeof *p);
    p->sah = hs_sah_default();
    if (b && b->defaults) b->defaults(b, p);
}

/* ==== entry points ===================================================== */

hs_status hs_accel_build(const hs_accel_builder *b, const hs_hier *h, const hs_accel_params *p,
                         hs_counters *c, hs_accel **out, hs_err *err) {
    *out = NULL;
    if (!b || !b->build) return hs_fail(err, HS_ERR_INPUT, "no builder");
    if (!h) return hs_fail(err, HS_ERR_INPUT, "%s: no hierarchy", b->name);
    hs_accel_params d;
    if (!p) {
        hs_accel_params_default(b, &d);
        p = &d;
    }
    return b->build(b, h, p, c, out, err);
}

void hs_accel_free(hs_accel *a) {
    if (!a) return;
    if (a->ops && a->ops->destroy) a->ops->destroy(a);
    free(a);
}

const char *hs_accel_name(const hs_accel *a) { return a->builder ? a->builder->name : "?"; }
const char *hs_accel_structure(const hs_accel *a) { return a->ops->structure; }
int hs_accel_clipped(const hs_accel *a) {
    return a->builder && (a->builder->flags & HS_ACCEL_CLIPPED) != 0;
}

hs_accel_node hs_accel_root(const hs_accel *a) { return a->ops->root(a); }

hs_status hs_accel_node_get(const hs_accel *a, const hs_accel_node *n, hs_accel_node_info *out,
                            hs_err *err) {
    return a->ops->node(a, n, out, err);
}

int hs_accel_kd_split(const hs_accel *a, const hs_accel_node *n, int *axis, float *pos) {
    return a->ops->kd_split ? a->ops->kd_split(a, n, axis, pos) : 0;
}

hs_accel_kind hs_accel_expand(hs_accel *a, const hs_accel_node *n, hs_counters *c) {
    return a->ops->expand(a, n, c);
}

hs_status hs_accel_expand_all(hs_accel *a, hs_counters *c, hs_err *err) {
    return a->ops->expand_all(a, c, err);
}

void hs_accel_stats_get(const hs_accel *a, hs_accel_stats *s) {
    memset(s, 0, sizeof *s);
    a->ops->stats(a, s);
}

uint64_t hs_accel_distinct_refs(const hs_accel *a) { return a->ops->distinct_refs(a); }

/* ==== structure-neutral validation ===================================== */

typedef struct vwalk {
    const hs_accel *a;
    uint32_t n;
    uint32_t *stamp; /* per primitive: last leaf (1-based) that listed it */
    uint8_t *seen;   /* per primitive: referenced somewhere */
    uint32_t leaf_no;
    hs_accel_stats got;
    char path[4096];
    hs_err *err;
} vwalk;

static int inside(hs_aabb in, hs_aabb out) {
    if (hs_aabb_is_empty(in)) return 1; /* an empty BVH box bounds nothing */
    return in.lo.x >= out.lo.x && in.lo.y >= out.lo.y && in.lo.z >= out.lo.z &&
           in.hi.x <= out.hi.x && in.hi.y <= out.hi.y && in.hi.z <= out.hi.z;
}

static const char *vpath(const vwalk *w) { return w->path; }

static hs_status vnode(vwalk *w, const hs_accel_node *n, size_t plen) {
    hs_accel_node_info in;
    hs_status st = hs_accel_node_get(w->a, n, &in, w->err);
    if (st != HS_OK) return st;
    if (in.kind == HS_ACCEL_UNBUILT) {
        w->got.unbuilt++;
        return HS_OK;
    }
    w->got.nodes++;
    if (n->depth > w->got.depth_max) w->got.depth_max = n->depth;
    if (in.kind == HS_ACCEL_LEAF) {
        w->got.leaves++;
        w->got.refs += in.nprims;
        w->leaf_no++;
        if (in.nprims && !in.prims)
            return hs_fail(w->err, HS_ERR_INTERNAL, "leaf %s: %u references but no list", vpath(w),
                           in.nprims);
        for (uint32_t i = 0; i < in.nprims; i++) {
            uint32_t r = in.prims[i];
            if (r >= w->n)
                return hs_fail(w->err, HS_ERR_INTERNAL,
                               "leaf %s (depth %u) references primitive %u of %u", vpath(w),
                               n->depth, r, w->n);
            if (w->stamp[r] == w->leaf_no)
                return hs_fail(w->err, HS_ERR_INTERNAL,
                               "leaf %s (depth %u) references primitive %u twice", vpath(w),
                               n->depth, r);
            w->stamp[r] = w->leaf_no;
            w->seen[r] = 1;
        }
        return HS_OK;
    }
    if (in.nchildren < 2 || in.nchildren > HS_ACCEL_MAX_CHILDREN)
        return hs_fail(w->err, HS_ERR_INTERNAL, "node %s (depth %u) has %u children", vpath(w),
                       n->depth, in.nchildren);
    for (uint32_t k = 0; k < in.nchildren; k++) {
        const hs_accel_node *ch = &in.child[k];
        size_t at = plen == 4 ? 5 : plen, next = plen; /* "root" -> "root.0" */
        if (at + 1 < sizeof w->path) {
            w->path[4] = '.';
            w->path[at] = (char)('0' + k);
            w->path[at + 1] = '\0';
            next = at + 1;
        }
        if (ch->depth != n->depth + 1)
            return hs_fail(w->err, HS_ERR_INTERNAL, "node %s: depth %u below a node of depth %u",
                           vpath(w), ch->depth, n->depth);
        if (!inside(ch->bounds, n->bounds))
            return hs_fail(w->err, HS_ERR_INTERNAL,
                           "node %s: region [%g %g %g]..[%g %g %g] is not inside its parent's "
                           "[%g %g %g]..[%g %g %g]",
                           vpath(w), ch->bounds.lo.x, ch->bounds.lo.y, ch->bounds.lo.z,
                           ch->bounds.hi.x, ch->bounds.hi.y, ch->bounds.hi.z, n->bounds.lo.x,
                           n->bounds.lo.y, n->bounds.lo.z, n->bounds.hi.x, n->bounds.hi.y,
                           n->bounds.hi.z);
        st = vnode(w, ch, next);
        if (st != HS_OK) return st;
        w->path[plen] = '\0';
    }
    return HS_OK;
}

hs_status hs_accel_validate(const hs_accel *a, hs_err *err) {
    if (!a || !a->hier) return hs_fail(err, HS_ERR_INPUT, "validate: no structure");
    vwalk *w = calloc(1, sizeof *w);
    uint32_t n = a->hier->ntris;
    if (w) {
        w->stamp = calloc((size_t)n + 1, sizeof *w->stamp);
        w->seen = calloc((size_t)n + 1, 1);
    }
    if (!w || !w->stamp || !w->seen) {
        if (w) {
            free(w->stamp);
            free(w->seen);
        }
        free(w);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (validate)");
    }
    w->a = a;
    w->n = n;
    w->err = err;
    hs_accel_node root = hs_accel_root(a);
    hs_status st = HS_OK;
    if (!inside(a->hier->bounds, root.bounds) || root.depth != 0)
        st = hs_fail(err, HS_ERR_INTERNAL, "root region does not contain the scene bounds");
    memcpy(w->path, "root", 5);
    if (st == HS_OK) st = vnode(w, &root, 4);
    if (st == HS_OK) {
        hs_accel_stats s;
        hs_accel_stats_get(a, &s);
        if (s.nodes != w->got.nodes || s.leaves != w->got.leaves || s.refs != w->got.refs ||
            s.unbuilt != w->got.unbuilt || s.depth_max != w->got.depth_max)
            st = hs_fail(err, HS_ERR_INTERNAL,
                         "stats say %" PRIu64 " nodes, %" PRIu64 " leaves, %" PRIu64
                         " refs, %" PRIu64 " unbuilt, depth %" PRIu64 "; the walk found %" PRIu64
                         ", %" PRIu64 ", %" PRIu64 ", %" PRIu64 ", %" PRIu64,
                         s.nodes, s.leaves, s.refs, s.unbuilt, s.depth_max, w->got.nodes,
                         w->got.leaves, w->got.refs, w->got.unbuilt, w->got.depth_max);
    }
    if (st == HS_OK && w->got.unbuilt == 0) {
        for (uint32_t i = 0; i < n; i++) {
            if (w->seen[i]) continue;
            hs_aabb b = hs_tri_bounds(&a->hier->tris[i]);
            if (!hs_aabb_is_empty(b)) {
                st = hs_fail(err, HS_ERR_INTERNAL, "primitive %u is referenced by no leaf", i);
                break;
            }
        }
    }
    free(w->stamp);
    free(w->seen);
    free(w);
    if (st == HS_OK && a->ops->validate) st = a->ops->validate(a, err);
    return st;
}
