/* builders/kd_validate.c: structural, soundness and completeness checks of a
 * k-d tree (see kd_validate.h).
 *
 * Two passes. The structural walk (depth first, recursive: depth is bounded
 * by the depth cap <= HS_KD_MAX_DEPTH) checks nodes and leaves and records, for every
 * primitive, the leaves that reference it (a CSR of leaf pointers, each
 * primitive's list sorted when long). The completeness pass then descends
 * once per primitive, following only the children its extent reaches, and
 * looks the leaves it arrives at up in that list: O(n * depth) descent steps
 * (a primitive lying in a plane follows both children, at most once per
 * axis) plus O(refs log refs) for the lists. */
#include "kd_validate.h"

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "clip.h"

#define PATH_MAX_LEN (HS_KD_MAX_DEPTH + 8) /* "root." + one digit per level */

typedef struct vstate {
    const hs_kd_tree *t;
    const hs_tri *tris;
    uint32_t n;
    int clipped;
    unsigned maxd;
    hs_err *err;
    hs_status st;
    char path[PATH_MAX_LEN];
    uint64_t inner, leaves, refs, unbuilt, depth_max;
    uint32_t *stamp;          /* per primitive: id of the last leaf seen referencing it */
    size_t *off;              /* CSR: n + 1 offsets (counts during the walk) */
    const hs_kd_node **leafs; /* CSR payload */
    /* Completeness failure, recorded at the leaf that misses a reference. */
    const hs_kd_node *fleaf;
    hs_aabb fvox;
    unsigned fdepth;
    char fpath[PATH_MAX_LEN];
} vstate;

/* ==== messages ======================================================== */

static const char *pathstr(const vstate *v, unsigned depth, char *buf) {
    memcpy(buf, "root", 4);
    if (depth) buf[4] = '.';
    memcpy(buf + 5, v->path, depth);
    buf[depth ? depth + 5 : 4] = '\0';
    return buf;
}

static const char *boxstr(hs_aabb b, char *buf, size_t sz) {
    if (hs_aabb_is_empty(b))
        snprintf(buf, sz, "(empty)");
    else
        snprintf(buf, sz, "[%.9g %.9g %.9g]-[%.9g %.9g %.9g]", (double)b.lo.x, (double)b.lo.y,
                 (double)b.lo.z, (double)b.hi.x, (double)b.hi.y, (double)b.hi.z);
    return buf;
}

static const char axis_name[3] = {'x', 'y', 'z'};

/* ==== structural walk ================================================= */

static int check_leaf(vstate *v, const hs_kd_node *nd, hs_aabb vox, unsigned depth) {
    char pb[PATH_MAX_LEN], b1[128], b2[128];
    uint32_t c = nd->u.count;
    const uint32_t *r = nd->p.refs;
    if (c && !r) {
        v->st = hs_fail(v->err, HS_ERR_INTERNAL,
                        "leaf %s (depth %u) has %u references but no array", pathstr(v, depth, pb),
                        depth, c);
        return 0;
    }
    if (v->leaves >= UINT32_MAX - 1) {
        v->st = hs_fail(v->err, HS_ERR_LIMIT, "tree has more than %u leaves", UINT32_MAX - 2);
        return 0;
    }
    uint32_t id = (uint32_t)v->leaves + 1;
    v->leaves++;
    v->refs += c;
    for (uint32_t i = 0; i < c; i++) {
        uint32_t p = r[i];
        if (p >= v->n) {
            v->st = hs_fail(v->err, HS_ERR_INTERNAL,
                            "leaf %s (depth %u) references primitive %u; there "
                            "are %u",
                            pathstr(v, depth, pb), depth, p, v->n);
            return 0;
        }
        if (v->stamp[p] == id) {
            v->st = hs_fail(v->err, HS_ERR_INTERNAL,
                            "leaf %s (depth %u) references primitive %u twice",
                            pathstr(v, depth, pb), depth, p);
            return 0;
        }
        v->stamp[p] = id;
        v->off[p]++;
        const hs_tri *tri = &v->tris[p];
        hs_aabb pb2 = hs_tri_bounds(tri);
        int ok;
        if (v->clipped) {
            /* Exact where the clip's sides are decided (clip.h): the
             * triangle meets the closed voxel iff something is left. */
            hs_poly q;
            hs_poly_from_tri(&q, tri);
            hs_poly_clip_box(&q, vox);
            ok = q.unsure ? hs_tri_box_overlap(tri, vox, hs_clip_scale(tri, vox) * 0x1p-21)
                          : q.n > 0;
        } else
            ok = hs_aabb_overlaps(pb2, vox);
        if (!ok) {
            v->st = hs_fail(v->err, HS_ERR_INTERNAL,
                            "leaf %s (depth %u, voxel %s) references primitive "
                            "%u (bounds %s) but its %s the voxel",
                            pathstr(v, depth, pb), depth, boxstr(vox, b1, sizeof b1), p,
                            boxstr(pb2, b2, sizeof b2),
                            v->clipped ? "triangle misses" : "bounds miss");
            return 0;
        }
    }
    return 1;
}

static int walk(vstate *v, const hs_kd_node *nd, hs_aabb vox, unsigned depth) {
    char pb[PATH_MAX_LEN], b1[128];
    for (;;) {
        uint32_t k = hs_kd_kind(nd);
        if (k == HS_KD_UNBUILT) {
            v->unbuilt++;
            return 1;
        }
        if (depth > v->depth_max) v->depth_max = depth;
        if (k == HS_KD_LEAF) return check_leaf(v, nd, vox, depth);
        if (!hs_kd_is_inner(k)) {
            v->st = hs_fail(v->err, HS_ERR_INTERNAL,
                            "node %s (depth %u) has kind %u (0..2 = inner, %d = "
                            "leaf, %d = unbuilt)",
                            pathstr(v, depth, pb), depth, k, HS_KD_LEAF, HS_KD_UNBUILT);
            return 0;
        }
        if (depth >= v->maxd) {
            v->st = hs_fail(v->err, HS_ERR_INTERNAL,
                            "node %s is an inner node at depth %u; the depth "
                            "cap %u requires a leaf there",
                            pathstr(v, depth, pb), depth, v->maxd);
            return 0;
        }
        float s = nd->u.split;
        float lo = hs_vget(vox.lo, (int)k), hi = hs_vget(vox.hi, (int)k);
        if (!(s > lo && s < hi)) {
            v->st = hs_fail(v->err, HS_ERR_INTERNAL,
                            "node %s (depth %u, voxel %s): plane %c = %.9g is not "
                            "strictly inside the voxel's [%.9g, %.9g]",
                            pathstr(v, depth, pb), depth, boxstr(vox, b1, sizeof b1), axis_name[k],
                            (double)s, (double)lo, (double)hi);
            return 0;
        }
        if (!nd->p.child) {
            v->st = hs_fail(v->err, HS_ERR_INTERNAL,
                            "node %s (depth %u) is an inner node without children",
                            pathstr(v, depth, pb), depth);
            return 0;
        }
        v->inner++;
        hs_aabb lv, hv;
        hs_aabb_split(vox, (int)k, s, &lv, &hv);
        const hs_kd_node *ch = nd->p.child;
        v->path[depth] = '0';
        if (!walk(v, &ch[0], lv, depth + 1)) return 0;
        v->path[depth] = '1';
        nd = &ch[1];
        vox = hv;
        depth++;
    }
}

/* Second walk: fills the CSR payload in leaf order. */
static void fill(vstate *v, const hs_kd_node *nd, size_t *pos) {
    for (;;) {
        uint32_t k = hs_kd_kind(nd);
        if (k == HS_KD_UNBUILT) return;
        if (k == HS_KD_LEAF) {
            for (uint32_t i = 0; i < nd->u.count; i++) v->leafs[pos[nd->p.refs[i]]++] = nd;
            return;
        }
        fill(v, &nd->p.child[0], pos);
        nd = &nd->p.child[1];
    }
}

static int ptr_cmp(const void *a, const void *b) {
    uintptr_t x = (uintptr_t) * (const hs_kd_node *const *)a,
              y = (uintptr_t) * (const hs_kd_node *const *)b;
    return x < y ? -1 : x > y;
}

#define LINEAR_MAX 8

static int has_ref(const vstate *v, uint32_t p, const hs_kd_node *leaf) {
    const hs_kd_node *const *l = v->leafs + v->off[p];
    size_t m = v->off[p + 1] - v->off[p];
    if (m <= LINEAR_MAX) {
        for (size_t i = 0; i < m; i++)
            if (l[i] == leaf) return 1;
        return 0;
    }
    size_t a = 0, b = m;
    uintptr_t key = (uintptr_t)leaf;
    while (a < b) {
        size_t mid = a + (b - a) / 2;
        uintptr_t x = (uintptr_t)l[mid];
        if (x == key) return 1;
        if (x < key)
            a = mid + 1;
        else
            b = mid;
    }
    return 0;
}

/* ==== completeness ==================================================== */

static void record_miss(vstate *v, const hs_kd_node *leaf, hs_aabb vox, unsigned depth) {
    v->fleaf = leaf;
    v->fvox = vox;
    v->fdepth = depth;
    pathstr(v, depth, v->fpath);
}

static hs_aabb box_meet(hs_aabb a, hs_aabb b) { return hs_aabb_intersect(a, b); }

/* Bounds mode: ext = the primitive's bounds clipped to vox. */
static int need_box(vstate *v, uint32_t p, const hs_kd_node *nd, hs_aabb vox, hs_aabb ext,
                    unsigned depth) {
    for (;;) {
        uint32_t k = hs_kd_kind(nd);
        if (k == HS_KD_UNBUILT) return 1;
        if (k == HS_KD_LEAF) {
            if (has_ref(v, p, nd)) return 1;
            record_miss(v, nd, vox, depth);
            return 0;
        }
        float s = nd->u.split;
        int below = hs_vget(ext.lo, (int)k)<s, above = hs_vget(ext.hi, (int)k)> s;
        hs_aabb lv, hv;
        hs_aabb_split(vox, (int)k, s, &lv, &hv);
        const hs_kd_node *ch = nd->p.child;
        if (!below && !above) {
            /* In the plane: either side will do. */
            v->path[depth] = '0';
            if (need_box(v, p, &ch[0], lv, ext, depth + 1)) return 1;
        } else if (below) {
            v->path[depth] = '0';
            if (!above) {
                nd = &ch[0];
                vox = lv;
                ext = box_meet(ext, lv);
                depth++;
                continue;
            }
            if (!need_box(v, p, &ch[0], lv, box_meet(ext, lv), depth + 1)) return 0;
        }
        v->path[depth] = '1';
        nd = &ch[1];
        vox = hv;
        ext = box_meet(ext, hv);
        depth++;
    }
}

/* Triangle mode: poly = the triangle clipped to vox, with error radii and
 * exact side decisions (clip.h), so that it has the exact clipped
 * polygon's vertices. A child is required where some exact vertex lies
 * strictly beyond the plane (decided exactly); a polygon lying exactly in
 * the plane may be in either child. A fixed tolerance could not do this:
 * a wall nearly parallel to a clip plane multiplies the clip's rounding
 * by up to |n_a / n_k| (~1e4 on the city family), and a wall 2 ulps thick
 * once looked as if it lay in a plane it crosses, so the whole, unclipped
 * polygon went on into a child and "reached" a leaf that the exact
 * triangle misses. The triangle is clipped afresh (6 planes instead of
 * the path) every 8 levels, which keeps the radii small, and whenever the
 * polygon is unsure; a side that cannot be decided even then (a
 * degenerate configuration) leaves that voxel unchecked. */
static void poly_fresh(hs_poly *cur, const hs_tri *tri, hs_aabb vox) {
    hs_poly_from_tri(cur, tri);
    hs_poly_clip_box(cur, vox);
}

static int need_poly(vstate *v, uint32_t p, const hs_kd_node *nd, hs_aabb vox, const hs_poly *in,
                     unsigned depth) {
    const hs_tri *tri = &v->tris[p];
    hs_poly cur = *in, tmp;
    unsigned since = 0; /* clips since the last fresh one */
    int fresh = 0;      /* cur was clipped afresh to this vox */
    for (;;) {
        uint32_t k = hs_kd_kind(nd);
        if (k == HS_KD_UNBUILT) return 1;
        if (!fresh && (cur.unsure || since >= 8)) {
            poly_fresh(&cur, tri, vox);
            since = 0;
            fresh = 1;
        }
        if (cur.unsure) return 1; /* undecidable here */
        if (!cur.n) return 1;     /* the exact triangle misses vox */
        if (k == HS_KD_LEAF) {
            if (has_ref(v, p, nd)) return 1;
            record_miss(v, nd, vox, depth);
            return 0;
        }
        float s = nd->u.split;
        int below = 0, above = 0, undecided = 0;
        for (int i = 0; i < cur.n; i++) {
            int e = hs_poly_side(&cur, i, (int)k, s);
            undecided |= e == 2;
            below |= e < 0;
            above |= e == 1;
        }
        if (undecided) {
            if (fresh) return 1; /* undecidable here */
            since = 8;           /* retry with a fresh clip */
            continue;
        }
        fresh = 0;
        hs_aabb lv, hv;
        hs_aabb_split(vox, (int)k, s, &lv, &hv);
        const hs_kd_node *ch = nd->p.child;
        if (!below && !above) {
            /* Exactly in the plane: either side. (The clip only sets the
             * coordinate to s exactly.) */
            hs_poly_clip_half(&tmp, &cur, (int)k, s, 0);
            v->path[depth] = '0';
            if (need_poly(v, p, &ch[0], lv, &tmp, depth + 1)) return 1;
            cur = tmp;
            since++;
            v->path[depth] = '1';
            nd = &ch[1];
            vox = hv;
            depth++;
            continue;
        }
        if (below && above) {
            hs_poly_clip_half(&tmp, &cur, (int)k, s, 0);
            v->path[depth] = '0';
            if (!need_poly(v, p, &ch[0], lv, &tmp, depth + 1)) return 0;
        }
        hs_poly_clip_half(&tmp, &cur, (int)k, s, above);
        cur = tmp;
        since++;
        v->path[depth] = above ? '1' : '0';
        nd = &ch[above];
        vox = above ? hv : lv;
        depth++;
    }
}

/* ==== driver ========================================================== */

hs_status hs_kd_validate(const hs_kd_tree *t, int clipped, hs_err *err) {
    char b1[128], b2[128];
    if (!t || !t->root || !t->hier)
        return hs_fail(err, HS_ERR_INTERNAL, "tree has no root or no hierarchy");
    vstate v;
    memset(&v, 0, sizeof v);
    v.t = t;
    v.tris = t->hier->tris;
    v.n = t->hier->ntris;
    v.clipped = clipped;
    v.err = err;
    v.st = HS_OK;
    v.maxd = t->params.max_depth;
    if (v.maxd == 0 || v.maxd > HS_KD_MAX_DEPTH)
        return hs_fail(err, HS_ERR_INTERNAL, "tree's depth cap %u is not in 1..%u", v.maxd,
                       HS_KD_MAX_DEPTH);
    if (v.n && !v.tris)
        return hs_fail(err, HS_ERR_INTERNAL, "hierarchy has %u triangles but no array", v.n);

    for (uint32_t p = 0; p < v.n; p++) {
        hs_aabb b = hs_tri_bounds(&v.tris[p]);
        if (!(b.lo.x >= t->bounds.lo.x && b.lo.y >= t->bounds.lo.y && b.lo.z >= t->bounds.lo.z &&
              b.hi.x <= t->bounds.hi.x && b.hi.y <= t->bounds.hi.y && b.hi.z <= t->bounds.hi.z))
            return hs_fail(err, HS_ERR_INTERNAL,
                           "primitive %u (bounds %s) is not inside the root "
                           "voxel %s",
                           p, boxstr(b, b1, sizeof b1), boxstr(t->bounds, b2, sizeof b2));
    }

    v.stamp = hs_trycalloc(v.n ? v.n : 1, sizeof(uint32_t));
    v.off = hs_trycalloc((size_t)v.n + 1, sizeof(size_t));
    if (!v.stamp || !v.off) {
        hs_free(v.stamp);
        hs_free(v.off);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (validator, %u primitives)", v.n);
    }
    hs_status st = HS_OK;
    if (!walk(&v, t->root, t->bounds, 0)) {
        st = v.st;
        goto done;
    }

    /* Counters. */
    if (t->nodes != v.inner + v.leaves || t->leaves != v.leaves || t->refs != v.refs ||
        t->depth_max != v.depth_max || t->unbuilt != v.unbuilt) {
        st = hs_fail(err, HS_ERR_INTERNAL,
                     "tree counters disagree with its nodes: nodes %" PRIu64 " (counted %" PRIu64
                     " inner + %" PRIu64 " leaves), leaves %" PRIu64 " (%" PRIu64 "), refs %" PRIu64
                     " (%" PRIu64 "), depth_max %" PRIu64 " (%" PRIu64 "), unbuilt %" PRIu64
                     " (%" PRIu64 ")",
                     t->nodes, v.inner, v.leaves, t->leaves, v.leaves, t->refs, v.refs,
                     t->depth_max, v.depth_max, t->unbuilt, v.unbuilt);
        goto done;
    }

    /* CSR of leaves per primitive: counts -> offsets. */
    {
        size_t acc = 0;
        for (uint32_t p = 0; p < v.n; p++) {
            size_t c = v.off[p];
            v.off[p] = acc;
            acc += c;
        }
        v.off[v.n] = acc;
        v.leafs = hs_trymalloc((acc ? acc : 1) * sizeof *v.leafs);
        size_t *pos = hs_trymalloc(((size_t)v.n + 1) * sizeof(size_t));
        if (!v.leafs || !pos) {
            hs_free(pos);
            st = hs_fail(err, HS_ERR_NOMEM, "out of memory (validator, %zu references)", acc);
            goto done;
        }
        memcpy(pos, v.off, ((size_t)v.n + 1) * sizeof(size_t));
        fill(&v, t->root, pos);
        hs_free(pos);
        for (uint32_t p = 0; p < v.n; p++) {
            size_t m = v.off[p + 1] - v.off[p];
            if (m > LINEAR_MAX) qsort(v.leafs + v.off[p], m, sizeof *v.leafs, ptr_cmp);
        }
    }

    /* Completeness. */
    for (uint32_t p = 0; p < v.n; p++) {
        const hs_tri *tri = &v.tris[p];
        int ok;
        if (clipped) {
            hs_poly poly;
            hs_poly_from_tri(&poly, tri);
            ok = need_poly(&v, p, t->root, t->bounds, &poly, 0);
        } else {
            ok = need_box(&v, p, t->root, t->bounds, hs_tri_bounds(tri), 0);
        }
        if (!ok) {
            st = hs_fail(err, HS_ERR_INTERNAL,
                         "primitive %u (bounds %s) reaches into leaf %s (depth %u, "
                         "voxel %s) but that leaf does not reference it",
                         p, boxstr(hs_tri_bounds(tri), b1, sizeof b1), v.fpath, v.fdepth,
                         boxstr(v.fvox, b2, sizeof b2));
            goto done;
        }
    }

done:
    hs_free(v.stamp);
    hs_free(v.off);
    hs_free(v.leafs);
    return st;
}
