/* proofs_check/kd_exact.c: exact leaf-content and ray checks of k-d trees
 * (see kd_exact.h). Sections: the flattened tree, soundness, completeness,
 * the threaded driver and report, rays. */
#define _POSIX_C_SOURCE 200809L
#include "kd_exact.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

const char *hs_kdx_kind_name(int kind) {
    switch (kind) {
    case HS_KDX_BAD_REF: return "bad-ref";
    case HS_KDX_BOUNDS: return "bounds";
    case HS_KDX_UNSOUND: return "unsound";
    case HS_KDX_MISSING: return "missing";
    case HS_KDX_PLANAR: return "planar";
    case HS_KDX_OUTSIDE: return "outside";
    default: return "?";
    }
}

static float vget(hs_vec3 v, int a) { return a == 0 ? v.x : (a == 1 ? v.y : v.z); }
static void vset(hs_vec3 *v, int a, float x) {
    if (a == 0)
        v->x = x;
    else if (a == 1)
        v->y = x;
    else
        v->z = x;
}

/* ==== the flattened tree ==============================================
 * The built part of the tree copied into index form: children of an inner
 * node are consecutive (a, a + 1), each node knows its parent (for paths),
 * each leaf its voxel and its references sorted (membership by binary
 * search). O(nodes + refs log) time, 16 bytes per node, 40 per leaf and 4
 * per reference. */

typedef struct fnode {
    uint32_t kind; /* 0..2 (inner: axis), FN_LEAF, FN_UNBUILT */
    float split;
    uint32_t a;      /* inner: first child; leaf: leaf index */
    uint32_t parent; /* HS_NONE for the root */
} fnode;

typedef struct fleaf {
    uint64_t off; /* first reference in flat.refs */
    uint32_t count;
    uint32_t node;
    hs_aabb vox;
} fleaf;

typedef struct flat {
    fnode *nodes;
    size_t nn, capn;
    fleaf *leaves;
    size_t nl, capl;
    uint32_t *refs;
    uint64_t nrefs, caprefs;
    uint64_t unbuilt;
} flat;

static void flat_free(flat *f) {
    hs_free(f->nodes);
    hs_free(f->leaves);
    hs_free(f->refs);
    memset(f, 0, sizeof *f);
}

static int grow(void **p, size_t *cap, size_t need, size_t elem) {
    if (need <= *cap) return 1;
    size_t c = *cap ? *cap : 64;
    while (c < need) c *= 2;
    void *q = hs_tryrealloc(*p, c * elem);
    if (!q) return 0;
    *p = q;
    *cap = c;
    return 1;
}

/* "root" or "root." followed by one digit per level; returns the depth. */
static uint32_t node_path(const flat *f, uint32_t idx, char *out, size_t cap) {
    char rev[HS_KDX_PATH];
    uint32_t d = 0;
    while (f->nodes[idx].parent != HS_NONE && d + 8 < sizeof rev) {
        uint32_t par = f->nodes[idx].parent;
        rev[d++] = (char)('0' + (idx - f->nodes[par].a));
        idx = par;
    }
    size_t n = (size_t)snprintf(out, cap, "root");
    if (d && n + 1 < cap) out[n++] = '.';
    for (uint32_t i = 0; i < d && n + 1 < cap; i++) out[n++] = rev[d - 1 - i];
    out[n < cap ? n : cap - 1] = 0;
    return d;
}

static int cmp_u32(const void *a, const void *b) {
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : x > y;
}

typedef struct wentry {
    hs_accel_node n; /* handle, voxel, depth */
    uint32_t idx;
} wentry;

#define WALK_MAX_DEPTH 256
/* fnode kinds besides the axes 0..2. */
enum { FN_LEAF = 3, FN_UNBUILT = 4 };

static hs_status flatten(const hs_accel *t, flat *f, hs_err *err) {
    memset(f, 0, sizeof *f);
    wentry *stack = NULL;
    size_t sn = 0, scap = 0;
    hs_status st = HS_OK;
    char path[HS_KDX_PATH];
    size_t cr0 = 0;
    /* refs is never NULL (the pointer arithmetic on it must be defined). */
    if (!grow((void **)&f->nodes, &f->capn, 1, sizeof *f->nodes) ||
        !grow((void **)&f->refs, &cr0, 1, sizeof *f->refs))
        goto oom;
    f->caprefs = cr0;
    f->nodes[0] = (fnode){FN_UNBUILT, 0, 0, HS_NONE};
    f->nn = 1;
    if (!grow((void **)&stack, &scap, 1, sizeof *stack)) goto oom;
    stack[sn++] = (wentry){hs_accel_root(t), 0};
    while (sn) {
        wentry e = stack[--sn];
        hs_accel_node_info in;
        int axis = 0;
        float split = 0.0f;
        uint32_t kind;
        hs_err why = {{0}};
        if (hs_accel_node_get(t, &e.n, &in, &why) != HS_OK) {
            node_path(f, e.idx, path, sizeof path);
            st = hs_fail(err, HS_ERR_INPUT, "node %s: %s (run hs_kd_validate)", path, why.msg);
            goto done;
        }
        if (in.kind == HS_ACCEL_UNBUILT)
            kind = FN_UNBUILT;
        else if (in.kind == HS_ACCEL_LEAF)
            kind = FN_LEAF;
        else if (hs_accel_kd_split(t, &e.n, &axis, &split))
            kind = (uint32_t)axis;
        else {
            node_path(f, e.idx, path, sizeof path);
            st = hs_fail(err, HS_ERR_INPUT, "node %s: not a k-d inner node", path);
            goto done;
        }
        fnode *fn = &f->nodes[e.idx];
        fn->kind = kind;
        if (kind == FN_UNBUILT) {
            f->unbuilt++;
            continue;
        }
        if (kind == FN_LEAF) {
            uint32_t cnt = in.nprims;
            if (cnt && !in.prims) {
                node_path(f, e.idx, path, sizeof path);
                st = hs_fail(err, HS_ERR_INPUT, "leaf %s has %u references and no array", path,
                             cnt);
                goto done;
            }
            if (!grow((void **)&f->leaves, &f->capl, f->nl + 1, sizeof *f->leaves)) goto oom;
            size_t need = (size_t)(f->nrefs + cnt);
            size_t cr = (size_t)f->caprefs;
            if (!grow((void **)&f->refs, &cr, need, sizeof *f->refs)) goto oom;
            f->caprefs = cr;
            fleaf *L = &f->leaves[f->nl];
            L->off = f->nrefs;
            L->count = cnt;
            L->node = e.idx;
            L->vox = e.n.bounds;
            if (cnt) {
                memcpy(f->refs + f->nrefs, in.prims, cnt * sizeof(uint32_t));
                qsort(f->refs + f->nrefs, cnt, sizeof(uint32_t), cmp_u32);
            }
            f->nrefs += cnt;
            fn->a = (uint32_t)f->nl++;
            continue;
        }
        if (in.nchildren != 2 || !in.child[0].ref || !in.child[1].ref) {
            node_path(f, e.idx, path, sizeof path);
            st = hs_fail(err, HS_ERR_INPUT,
                         "node %s: inner node without children (run "
                         "hs_kd_validate)",
                         path);
            goto done;
        }
        if (e.n.depth + 1 >= WALK_MAX_DEPTH) {
            node_path(f, e.idx, path, sizeof path);
            st = hs_fail(err, HS_ERR_LIMIT, "node %s: tree deeper than %d levels", path,
                         WALK_MAX_DEPTH);
            goto done;
        }
        if (f->nn + 2 > UINT32_MAX - 1) {
            st = hs_fail(err, HS_ERR_LIMIT, "tree has more than 2^32 nodes");
            goto done;
        }
        if (!grow((void **)&f->nodes, &f->capn, f->nn + 2, sizeof *f->nodes)) goto oom;
        fn = &f->nodes[e.idx];
        fn->split = split;
        fn->a = (uint32_t)f->nn;
        f->nodes[f->nn] = (fnode){FN_UNBUILT, 0, 0, e.idx};
        f->nodes[f->nn + 1] = (fnode){FN_UNBUILT, 0, 0, e.idx};
        f->nn += 2;
        /* The children's voxels (in.child[k].bounds) are the parent's cut
         * at the plane, as the checks below assume. */
        if (!grow((void **)&stack, &scap, sn + 2, sizeof *stack)) goto oom;
        stack[sn++] = (wentry){in.child[1], fn->a + 1};
        stack[sn++] = (wentry){in.child[0], fn->a};
    }
    goto done;
oom:
    st = hs_fail(err, HS_ERR_NOMEM, "exact k-d check: out of memory copying the tree");
done:
    hs_free(stack);
    if (st != HS_OK) flat_free(f);
    return st;
}

static int leaf_has(const flat *f, const fleaf *L, uint32_t p) {
    const uint32_t *r = f->refs + L->off;
    size_t lo = 0, hi = L->count;
    while (lo < hi) {
        size_t m = (lo + hi) / 2;
        if (r[m] < p)
            lo = m + 1;
        else
            hi = m;
    }
    return lo < L->count && r[lo] == p;
}

/* ==== workers ========================================================= */

typedef struct vlist {
    hs_kdx_viol v[HS_KDX_MAX_VIOL];
    unsigned n;
} vlist;

typedef struct worker {
    const hs_accel *t;
    const flat *f;
    int clipped, strict;
    unsigned max_viol;
    size_t leaf0, leaf1;
    uint32_t prim0, prim1;
    /* results */
    uint64_t bad_refs, bounds_miss, unsound, loose, rounding, required, missing, planar_lost,
        outside, planar_nodes, unbuilt_reached, exact_tests, exact_fallbacks;
    vlist sound, complete, round;
    hs_status st;
    hs_err err;
} worker;

struct cell {
    unsigned open; /* axes open; the others pinned at val */
    float val[3];
};
typedef struct cell cell;

static void record(worker *w, vlist *l, int kind, uint32_t prim, uint32_t node, hs_aabb vox,
                   const cell *c) {
    if (l->n >= (l == &w->round ? 4u : w->max_viol)) return;
    hs_kdx_viol *v = &l->v[l->n++];
    memset(v, 0, sizeof *v);
    v->kind = kind;
    v->prim = prim;
    v->voxel = vox;
    if (c) {
        v->open_mask = c->open;
        memcpy(v->pinned, c->val, sizeof v->pinned);
    }
    v->depth = node == HS_NONE ? 0 : node_path(w->f, node, v->path, sizeof v->path);
    if (node == HS_NONE) snprintf(v->path, sizeof v->path, "-");
}

static int meets(worker *w, const hs_tri *tri, hs_aabb b, unsigned open) {
    int m = 1;
    if (w->st != HS_OK) return 1;
    hs_status st = hs_exact_tri_cell(tri, b, open, &m, &w->err);
    if (st != HS_OK) {
        w->st = st;
        return 1;
    }
    return m;
}

static hs_aabb grow_ulps(hs_aabb b, int k) {
    for (int a = 0; a < 3; a++) {
        float lo = vget(b.lo, a), hi = vget(b.hi, a);
        for (int i = 0; i < k; i++) {
            lo = nextafterf(lo, -INFINITY);
            hi = nextafterf(hi, INFINITY);
        }
        vset(&b.lo, a, lo);
        vset(&b.hi, a, hi);
    }
    return b;
}

static void soundness(worker *w) {
    const flat *f = w->f;
    const hs_hier *h = w->t->hier;
    for (size_t li = w->leaf0; li < w->leaf1 && w->st == HS_OK; li++) {
        const fleaf *L = &f->leaves[li];
        const uint32_t *r = f->refs + L->off;
        for (uint32_t k = 0; k < L->count; k++) {
            uint32_t p = r[k];
            if (p >= h->ntris || (k && r[k - 1] == p)) {
                w->bad_refs++;
                record(w, &w->sound, HS_KDX_BAD_REF, p, L->node, L->vox, NULL);
                continue;
            }
            const hs_tri *tri = &h->tris[p];
            if (!hs_aabb_overlaps(hs_tri_bounds(tri), L->vox)) {
                w->bounds_miss++;
                record(w, &w->sound, HS_KDX_BOUNDS, p, L->node, L->vox, NULL);
                continue;
            }
            if (meets(w, tri, L->vox, 0)) continue;
            if (!w->clipped) {
                w->loose++;
            } else if (!w->strict && meets(w, tri, grow_ulps(L->vox, HS_KDX_ROUND_ULPS), 0)) {
                w->rounding++;
                record(w, &w->round, HS_KDX_UNSOUND, p, L->node, L->vox, NULL);
            } else {
                w->unsound++;
                record(w, &w->sound, HS_KDX_UNSOUND, p, L->node, L->vox, NULL);
            }
        }
    }
}

static hs_aabb cell_box(hs_aabb vox, const cell *c) {
    for (int a = 0; a < 3; a++)
        if (!((c->open >> a) & 1u)) {
            vset(&vox.lo, a, c->val[a]);
            vset(&vox.hi, a, c->val[a]);
        }
    return vox;
}

/* Is primitive p found wherever it meets cell c of node ni (voxel vox)?
 * The caller knows that p meets c. rec = 0 explores an in-plane
 * alternative without recording violations. */
static int cover(worker *w, uint32_t p, const hs_tri *tri, const float vmn[3], const float vmx[3],
                 uint32_t ni, hs_aabb vox, cell c, int rec) {
    const flat *f = w->f;
    const fnode *n = &f->nodes[ni];
    if (w->st != HS_OK) return 1;
    if (n->kind == FN_UNBUILT) {
        w->unbuilt_reached++;
        return 1;
    }
    if (n->kind == FN_LEAF) {
        const fleaf *L = &f->leaves[n->a];
        w->required++;
        if (leaf_has(f, L, p)) return 1;
        if (rec) {
            w->missing++;
            record(w, &w->complete, HS_KDX_MISSING, p, ni, vox, &c);
        }
        return 0;
    }
    int ax = (int)n->kind;
    float s = n->split;
    hs_aabb vb = vox, va = vox;
    vset(&vb.hi, ax, s);
    vset(&va.lo, ax, s);
    int planar;
    if (!((c.open >> ax) & 1u)) {
        float v = c.val[ax];
        if (v < s) return cover(w, p, tri, vmn, vmx, n->a, vb, c, rec);
        if (v > s) return cover(w, p, tri, vmn, vmx, n->a + 1, va, c, rec);
        planar = 1; /* a plane on the voxel's boundary: only in a broken tree */
    } else {
        float lo = vmn[ax], hi = vmx[ax];
        planar = lo == s && hi == s;
        if (!planar) {
            int mb, ma;
            if (hi <= s) {
                mb = 1;
                ma = 0;
            } else if (lo >= s) {
                mb = 0;
                ma = 1;
            } else {
                mb = meets(w, tri, cell_box(vb, &c), c.open);
                ma = mb ? meets(w, tri, cell_box(va, &c), c.open) : 1;
            }
            int ok = 1;
            if (mb) ok &= cover(w, p, tri, vmn, vmx, n->a, vb, c, rec);
            if (ma) ok &= cover(w, p, tri, vmn, vmx, n->a + 1, va, c, rec);
            return ok;
        }
    }
    /* The primitive lies in the plane: either side may hold it. */
    (void)planar;
    w->planar_nodes++;
    cell c2 = c;
    c2.open &= ~(1u << ax);
    c2.val[ax] = s;
    if (cover(w, p, tri, vmn, vmx, n->a, vb, c2, 0)) return 1;
    if (cover(w, p, tri, vmn, vmx, n->a + 1, va, c2, 0)) return 1;
    if (rec) {
        w->planar_lost++;
        record(w, &w->complete, HS_KDX_PLANAR, p, ni, vox, &c2);
    }
    return 0;
}

static void completeness(worker *w) {
    const hs_hier *h = w->t->hier;
    hs_aabb root = w->t->bounds;
    for (uint32_t p = w->prim0; p < w->prim1 && w->st == HS_OK; p++) {
        const hs_tri *tri = &h->tris[p];
        float vmn[3], vmx[3];
        int ok = 1;
        cell c = {0, {0, 0, 0}};
        for (int a = 0; a < 3; a++) {
            float x0 = vget(tri->v[0], a), x1 = vget(tri->v[1], a), x2 = vget(tri->v[2], a);
            float lo = vget(root.lo, a), hi = vget(root.hi, a);
            if (!isfinite(x0) || !isfinite(x1) || !isfinite(x2)) ok = 0;
            vmn[a] = hs_minf(hs_minf(x0, x1), x2);
            vmx[a] = hs_maxf(hs_maxf(x0, x1), x2);
            if (!(vmn[a] >= lo && vmx[a] <= hi)) ok = 0;
            /* The root cell: pinned where the root is flat or the primitive
             * lies in a root face, else open (kd_exact.h). */
            if (lo == hi || (vmn[a] == vmx[a] && (vmn[a] == lo || vmn[a] == hi))) {
                c.val[a] = lo == hi ? lo : vmn[a];
            } else {
                c.open |= 1u << a;
            }
        }
        if (!ok) {
            w->outside++;
            record(w, &w->complete, HS_KDX_OUTSIDE, p, 0, root, NULL);
            continue;
        }
        cover(w, p, tri, vmn, vmx, 0, root, c, 1);
    }
}

static void *work(void *arg) {
    worker *w = arg;
    hs_exact_stats_reset();
    soundness(w);
    completeness(w);
    hs_exact_stats s;
    hs_exact_stats_get(&s);
    w->exact_tests = s.tests;
    w->exact_fallbacks = s.fallbacks;
    return NULL;
}

static void merge_list(hs_kd_exact_report *r, const vlist *l, unsigned max) {
    for (unsigned i = 0; i < l->n && r->nviol < max; i++) r->viol[r->nviol++] = l->v[i];
}

hs_status hs_proof_kd_exact(const hs_accel *t, const hs_kd_exact_opts *opts, hs_kd_exact_report *r,
                            hs_err *err) {
    memset(r, 0, sizeof *r);
    if (!t || !t->hier) return hs_fail(err, HS_ERR_INPUT, "exact k-d check: no tree");
    if (strcmp(hs_accel_structure(t), "kd") != 0)
        return hs_fail(err, HS_ERR_INPUT, "exact k-d check: a %s is not a k-d tree",
                       hs_accel_structure(t));
    if (t->hier->ntris && !t->hier->tris)
        return hs_fail(err, HS_ERR_INPUT, "exact k-d check: hierarchy without triangles");
    hs_kd_exact_opts o = {-1, 0, 0, 0};
    if (opts) o = *opts;
    if (o.max_viol == 0 || o.max_viol > HS_KDX_MAX_VIOL) o.max_viol = HS_KDX_MAX_VIOL;
    int clipped = o.clipped < 0 ? hs_accel_clipped(t) : o.clipped != 0;
    unsigned nth = o.threads ? o.threads : hs_trace_default_threads();
    if (nth > 64) nth = 64;
    double t0 = hs_now();
    flat f;
    hs_status st = flatten(t, &f, err);
    if (st != HS_OK) return st;
    uint32_t n = t->hier->ntris;
    if (nth > 1 && (uint64_t)n + f.nrefs < 4096) nth = 1;
    worker *w = hs_trycalloc(nth, sizeof *w);
    pthread_t *th = hs_trycalloc(nth, sizeof *th);
    int *started = hs_trycalloc(nth, sizeof *started);
    if (!w || !th || !started) {
        hs_free(w);
        hs_free(th);
        hs_free(started);
        flat_free(&f);
        return hs_fail(err, HS_ERR_NOMEM, "exact k-d check: out of memory");
    }
    for (unsigned k = 0; k < nth; k++) {
        w[k].t = t;
        w[k].f = &f;
        w[k].clipped = clipped;
        w[k].strict = o.strict != 0;
        w[k].max_viol = o.max_viol;
        w[k].leaf0 = f.nl * k / nth;
        w[k].leaf1 = f.nl * (k + 1) / nth;
        w[k].prim0 = (uint32_t)((uint64_t)n * k / nth);
        w[k].prim1 = (uint32_t)((uint64_t)n * (k + 1) / nth);
        w[k].st = HS_OK;
    }
    /* Thread 0's share runs on the calling thread; a thread that cannot
     * start has its share run here too. Results do not depend on nth. */
    for (unsigned k = 1; k < nth; k++) started[k] = pthread_create(&th[k], NULL, work, &w[k]) == 0;
    work(&w[0]);
    for (unsigned k = 1; k < nth; k++) {
        if (started[k])
            pthread_join(th[k], NULL);
        else
            work(&w[k]);
    }
    r->clipped = clipped;
    r->prims = n;
    r->threads = nth;
    r->leaves = f.nl;
    r->nodes = f.nn - f.unbuilt;
    r->unbuilt = f.unbuilt;
    r->refs = f.nrefs;
    for (unsigned k = 0; k < nth; k++) {
        if (w[k].st != HS_OK && st == HS_OK) {
            st = w[k].st;
            if (err) *err = w[k].err;
        }
        r->bad_refs += w[k].bad_refs;
        r->bounds_miss += w[k].bounds_miss;
        r->unsound += w[k].unsound;
        r->loose += w[k].loose;
        r->rounding += w[k].rounding;
        r->required += w[k].required;
        r->missing += w[k].missing;
        r->planar_lost += w[k].planar_lost;
        r->outside += w[k].outside;
        r->planar_nodes += w[k].planar_nodes;
        r->unbuilt_reached += w[k].unbuilt_reached;
        r->exact_tests += w[k].exact_tests;
        r->exact_fallbacks += w[k].exact_fallbacks;
    }
    for (unsigned k = 0; k < nth; k++) merge_list(r, &w[k].sound, o.max_viol);
    for (unsigned k = 0; k < nth; k++) merge_list(r, &w[k].complete, o.max_viol);
    for (unsigned k = 0; k < nth; k++)
        for (unsigned i = 0; i < w[k].round.n && r->nround < 4; i++)
            r->round[r->nround++] = w[k].round.v[i];
    r->strict = o.strict != 0;
    r->violations = r->bad_refs + r->bounds_miss + r->unsound + r->missing + r->planar_lost +
                    r->outside;
    r->holds = st == HS_OK && r->violations == 0;
    r->seconds = hs_now() - t0;
    hs_free(w);
    hs_free(th);
    hs_free(started);
    flat_free(&f);
    return st;
}

/* ==== report ========================================================== */

static void print_box(FILE *f, hs_aabb b) {
    fprintf(f, "[%.9g %.9g %.9g]-[%.9g %.9g %.9g]", b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y, b.hi.z);
}

static void print_cell(FILE *f, const hs_kdx_viol *v) {
    if (v->kind != HS_KDX_MISSING && v->kind != HS_KDX_PLANAR) return;
    if (v->open_mask == HS_EXACT_OPEN_ALL) {
        fprintf(f, " (meets the %s)",
                v->kind == HS_KDX_MISSING ? "voxel's interior" : "node's interior");
        return;
    }
    fprintf(f, " (lies in");
    const char *ax = "xyz";
    int first = 1;
    for (int a = 0; a < 3; a++)
        if (!((v->open_mask >> a) & 1u)) {
            fprintf(f, "%s %c = %.9g", first ? "" : ",", ax[a], (double)v->pinned[a]);
            first = 0;
        }
    fprintf(f, ")");
}

static const char *viol_text(int kind) {
    switch (kind) {
    case HS_KDX_BAD_REF: return "invalid or repeated reference to";
    case HS_KDX_BOUNDS: return "references, though its bounds miss the closed voxel,";
    case HS_KDX_UNSOUND: return "references, though it misses the closed voxel exactly,";
    case HS_KDX_MISSING: return "does not reference";
    case HS_KDX_PLANAR: return "has on neither side of its plane the in-plane";
    case HS_KDX_OUTSIDE: return "root voxel does not contain";
    default: return "?";
    }
}

void hs_proof_kd_exact_print(const hs_kd_exact_report *r, FILE *f) {
    fprintf(f, "claim           every leaf references exactly the primitives meeting its voxel "
               "(exact, CGAL)\n");
    fprintf(f, "  soundness     %s\n",
            r->clipped ? "each referenced triangle meets its leaf's closed voxel (clipped tree)"
                       : "each reference's bounds meet its leaf's closed voxel (unclipped tree; "
                         "triangles that miss it are counted as loose)");
    fprintf(f, "  completeness  each triangle meeting a leaf voxel's interior (or, lying in a "
               "split plane or root face, that face's interior) is referenced there\n");
    fprintf(f,
            "tree            %u primitives; built %llu nodes, %llu leaves, %llu references; "
            "%llu unbuilt\n",
            r->prims, (unsigned long long)r->nodes, (unsigned long long)r->leaves,
            (unsigned long long)r->refs, (unsigned long long)r->unbuilt);
    if (r->clipped)
        fprintf(
            f,
            "soundness       %llu bad references, %llu bounds misses, %llu unsound; %llu within "
            "%d ulps of the voxel (%s)\n",
            (unsigned long long)r->bad_refs, (unsigned long long)r->bounds_miss,
            (unsigned long long)r->unsound, (unsigned long long)r->rounding, HS_KDX_ROUND_ULPS,
            r->strict ? "strict: counted as unsound" : "the builder's outward rounding");
    else
        fprintf(f,
                "soundness       %llu bad references, %llu bounds misses; %llu loose (%.2f%% of "
                "references)\n",
                (unsigned long long)r->bad_refs, (unsigned long long)r->bounds_miss,
                (unsigned long long)r->loose,
                r->refs ? 100.0 * (double)r->loose / (double)r->refs : 0.0);
    for (unsigned i = 0; i < r->nround; i++) {
        fprintf(f, "  rounding      leaf %s references primitive %u, which misses the voxel ",
                r->round[i].path, r->round[i].prim);
        print_box(f, r->round[i].voxel);
        fprintf(f, " by rounding only\n");
    }
    fprintf(f,
            "completeness    %llu requirements checked: %llu missing, %llu in-plane lost, %llu "
            "outside the root; %llu in-plane decisions, %llu reached unbuilt nodes\n",
            (unsigned long long)r->required, (unsigned long long)r->missing,
            (unsigned long long)r->planar_lost, (unsigned long long)r->outside,
            (unsigned long long)r->planar_nodes, (unsigned long long)r->unbuilt_reached);
    fprintf(f,
            "work            %llu exact tests (%llu exact-rational fallbacks), %.3f s on %u "
            "threads\n",
            (unsigned long long)r->exact_tests, (unsigned long long)r->exact_fallbacks, r->seconds,
            r->threads);
    for (unsigned i = 0; i < r->nviol; i++) {
        const hs_kdx_viol *v = &r->viol[i];
        fprintf(f, "  violation     [%s] %s %s %s primitive %u; voxel ", hs_kdx_kind_name(v->kind),
                v->kind == HS_KDX_PLANAR ? "node" : "leaf", v->path, viol_text(v->kind), v->prim);
        print_box(f, v->voxel);
        fprintf(f, ", depth %u", v->depth);
        print_cell(f, v);
        fputc('\n', f);
    }
    if (r->violations > r->nviol)
        fprintf(f, "  ...           and %llu more\n",
                (unsigned long long)(r->violations - r->nviol));
    fprintf(f, "verdict         %s (%llu violations)\n", r->holds ? "holds" : "FAILS",
            (unsigned long long)r->violations);
}

static void json_box(FILE *f, hs_aabb b) {
    fprintf(f, "[[%.9g,%.9g,%.9g],[%.9g,%.9g,%.9g]]", b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y,
            b.hi.z);
}

void hs_proof_kd_exact_json(const hs_kd_exact_report *r, FILE *f) {
    fprintf(f,
            "{\"claim\":\"every leaf references exactly the primitives meeting its voxel (exact, "
            "CGAL)\",\"holds\":%s,\"clipped\":%d,\"prims\":%u,\"nodes\":%llu,\"leaves\":%llu,"
            "\"refs\":%llu,\"unbuilt\":%llu,\"bad_refs\":%llu,\"bounds_miss\":%llu,"
            "\"unsound\":%llu,\"loose\":%llu,\"rounding\":%llu,\"strict\":%d,\"required\":%llu,"
            "\"missing\":%llu,"
            "\"planar_lost\":%llu,\"outside\":%llu,\"planar_nodes\":%llu,"
            "\"unbuilt_reached\":%llu,\"exact_tests\":%llu,\"exact_fallbacks\":%llu,"
            "\"threads\":%u,\"seconds\":%.6f,\"violations\":%llu,\"first\":[",
            r->holds ? "true" : "false", r->clipped, r->prims, (unsigned long long)r->nodes,
            (unsigned long long)r->leaves, (unsigned long long)r->refs,
            (unsigned long long)r->unbuilt, (unsigned long long)r->bad_refs,
            (unsigned long long)r->bounds_miss, (unsigned long long)r->unsound,
            (unsigned long long)r->loose, (unsigned long long)r->rounding, r->strict,
            (unsigned long long)r->required, (unsigned long long)r->missing,
            (unsigned long long)r->planar_lost, (unsigned long long)r->outside,
            (unsigned long long)r->planar_nodes, (unsigned long long)r->unbuilt_reached,
            (unsigned long long)r->exact_tests, (unsigned long long)r->exact_fallbacks, r->threads,
            r->seconds, (unsigned long long)r->violations);
    for (unsigned i = 0; i < r->nviol; i++) {
        const hs_kdx_viol *v = &r->viol[i];
        fprintf(f,
                "%s{\"kind\":\"%s\",\"node\":\"%s\",\"depth\":%u,\"prim\":%u,\"open\":%u,"
                "\"pinned\":[%.9g,%.9g,%.9g],\"voxel\":",
                i ? "," : "", hs_kdx_kind_name(v->kind), v->path, v->depth, v->prim, v->open_mask,
                v->pinned[0], v->pinned[1], v->pinned[2]);
        json_box(f, v->voxel);
        fputc('}', f);
    }
    fprintf(f, "]}");
}

/* ==== rays ============================================================ */

const char *hs_kdr_verdict_name(int v) {
    static const char *names[HS_KDR_NVERDICTS] = {"agree",     "near-tie", "boundary", "wrong-prim",
                                                  "false-hit", "missed",   "t-error"};
    return v >= 0 && v < HS_KDR_NVERDICTS ? names[v] : "?";
}

static double dlen(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/* The ray's local scale for the triangle: the largest |v - o| coordinate.
 * The float test's first step, v - o, errs by half an ulp of that result,
 * and every later step is relative to it (kd_exact.h). */
static double ray_scale(const hs_ray *r, const hs_tri *t) {
    double s = 0;
    for (int i = 0; i < 3; i++)
        s = fmax(
            s, fmax(fabs((double)t->v[i].x - r->org.x),
                    fmax(fabs((double)t->v[i].y - r->org.y), fabs((double)t->v[i].z - r->org.z))));
    return s;
}

/* |cos| of the angle between the ray and the triangle's normal (0 when
 * the normal vanishes in double). */
static double ray_cos(const hs_ray *r, const hs_tri *t) {
    double e1[3] = {(double)t->v[1].x - t->v[0].x, (double)t->v[1].y - t->v[0].y,
                    (double)t->v[1].z - t->v[0].z};
    double e2[3] = {(double)t->v[2].x - t->v[0].x, (double)t->v[2].y - t->v[0].y,
                    (double)t->v[2].z - t->v[0].z};
    double nn[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                    e1[0] * e2[1] - e1[1] * e2[0]};
    double d[3] = {r->dir.x, r->dir.y, r->dir.z};
    double ln = dlen(nn), ld = dlen(d);
    if (!(ln > 0) || !(ld > 0)) return 0;
    return fabs(nn[0] * d[0] + nn[1] * d[1] + nn[2] * d[2]) / (ln * ld);
}

/* Shape factor of the float test's t error: (sqrt 3 / 2) D^2 / (2 A), D
 * the longest edge and A the area, 1 for an equilateral triangle and large
 * for slivers, whose barycentrics the float test gets least accurately
 * (kd_exact.h). At most 2^20. */
static double tri_shape(const hs_tri *t) {
    double e[3][3], l2max = 0;
    for (int i = 0; i < 3; i++) {
        const hs_vec3 a = t->v[i], b = t->v[(i + 1) % 3];
        e[i][0] = (double)b.x - a.x;
        e[i][1] = (double)b.y - a.y;
        e[i][2] = (double)b.z - a.z;
        l2max = fmax(l2max, e[i][0] * e[i][0] + e[i][1] * e[i][1] + e[i][2] * e[i][2]);
    }
    double c[3] = {e[0][1] * e[1][2] - e[0][2] * e[1][1], e[0][2] * e[1][0] - e[0][0] * e[1][2],
                   e[0][0] * e[1][1] - e[0][1] * e[1][0]};
    double twice_area = dlen(c);
    double k = twice_area > 0 ? 0.8660254037844386 * l2max / twice_area : 0x1p20;
    return fmin(fmax(k, 1.0), 0x1p20);
}

static double seg_dist(const double p[3], const double a[3], const double b[3]) {
    double ab[3], ap[3], l2 = 0, dt = 0;
    for (int k = 0; k < 3; k++) {
        ab[k] = b[k] - a[k];
        ap[k] = p[k] - a[k];
        l2 += ab[k] * ab[k];
        dt += ap[k] * ab[k];
    }
    double u = l2 > 0 ? fmin(1.0, fmax(0.0, dt / l2)) : 0.0, s = 0;
    for (int k = 0; k < 3; k++) {
        double e = ap[k] - u * ab[k];
        s += e * e;
    }
    return sqrt(s);
}

/* Distance from p to the triangle (double; an estimate good to rounding). */
static double tri_dist(const hs_tri *t, const double p[3]) {
    double v[3][3];
    for (int i = 0; i < 3; i++) {
        v[i][0] = t->v[i].x;
        v[i][1] = t->v[i].y;
        v[i][2] = t->v[i].z;
    }
    double e1[3], e2[3], w[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = v[1][k] - v[0][k];
        e2[k] = v[2][k] - v[0][k];
        w[k] = p[k] - v[0][k];
    }
    double a = e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2];
    double b = e1[0] * e2[0] + e1[1] * e2[1] + e1[2] * e2[2];
    double c = e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2];
    double d = w[0] * e1[0] + w[1] * e1[1] + w[2] * e1[2];
    double e = w[0] * e2[0] + w[1] * e2[1] + w[2] * e2[2];
    double det = a * c - b * b;
    double edge = fmin(seg_dist(p, v[0], v[1]),
                       fmin(seg_dist(p, v[1], v[2]), seg_dist(p, v[2], v[0])));
    if (det > 0) {
        double s = (c * d - b * e) / det, u = (a * e - b * d) / det;
        if (s >= 0 && u >= 0 && s + u <= 1) {
            double q[3], r2 = 0;
            for (int k = 0; k < 3; k++) {
                q[k] = v[0][k] + s * e1[k] + u * e2[k] - p[k];
                r2 += q[k] * q[k];
            }
            return fmin(sqrt(r2), edge);
        }
    }
    return edge;
}

static int in_ties(const hs_exact_hit *x, uint32_t p) {
    uint32_t m = x->nties < HS_EXACT_MAX_TIES ? x->nties : HS_EXACT_MAX_TIES;
    for (uint32_t i = 0; i < m; i++)
        if (x->ties[i] == p) return 1;
    return 0;
}

hs_status hs_proof_ray_judge(const hs_exact_oracle *o, const hs_hier *h, const hs_ray *ray, int hit,
                             const hs_hit *fh, double eps, hs_kdr_judgement *j, hs_err *err) {
    memset(j, 0, sizeof *j);
    j->exact_prim = HS_NONE;
    if (!o || !h || !ray || (hit && !fh))
        return hs_fail(err, HS_ERR_INPUT, "ray judge: missing argument");
    if (!(eps > 0)) eps = 0x1p-18;
    hs_exact_hit x;
    hs_status st = hs_exact_oracle_first_hit(o, ray, &x, err);
    if (st != HS_OK) return st;
    j->exact_hit = x.hit;
    j->exact_t = x.t;
    j->exact_prim = x.prim;
    j->nties = x.nties;
    j->candidates = x.candidates;
    j->exact_tests = x.exact_tests;
    j->exact_edge_dist = x.edge_dist;
    double d[3] = {ray->dir.x, ray->dir.y, ray->dir.z}, dn = dlen(d);
    double dx = 0, tol = 0;
    if (x.hit) {
        const hs_tri *tw = &h->tris[x.prim];
        dx = eps * ray_scale(ray, tw);
        tol = dx * tri_shape(tw) / fmax(ray_cos(ray, tw), 0x1p-10) / dn;
        j->delta = dx;
        j->t_tol = tol;
    }
    if (!hit && !x.hit) {
        j->verdict = HS_KDR_AGREE;
        return HS_OK;
    }
    if (!hit) {
        j->verdict = x.edge_dist <= dx ? HS_KDR_BOUNDARY : HS_KDR_MISSED;
        return HS_OK;
    }
    if (fh->prim >= h->ntris) {
        j->verdict = x.hit ? HS_KDR_WRONG_PRIM : HS_KDR_FALSE_HIT;
        return HS_OK;
    }
    const hs_tri *tf = &h->tris[fh->prim];
    double df = eps * ray_scale(ray, tf);
    double pf[3] = {ray->org.x + (double)fh->t * d[0], ray->org.y + (double)fh->t * d[1],
                    ray->org.z + (double)fh->t * d[2]};
    if (!x.hit) {
        if (!j->delta) j->delta = df;
        j->verdict = tri_dist(tf, pf) <= df ? HS_KDR_BOUNDARY : HS_KDR_FALSE_HIT;
        return HS_OK;
    }
    int tie = in_ties(&x, fh->prim);
    if (!tie && x.nties > HS_EXACT_MAX_TIES) {
        hs_exact_rt rt;
        st = hs_exact_ray_tri(ray, tf, &rt, err);
        if (st != HS_OK) return st;
        if (rt.hit) {
            int c;
            st = hs_exact_ray_cmp(ray, tf, &h->tris[x.prim], &c, err);
            if (st != HS_OK) return st;
            tie = c == 0;
        }
    }
    if (tie) {
        j->t_err = fabs((double)fh->t - x.t);
        j->verdict = j->t_err <= tol ? HS_KDR_AGREE : HS_KDR_T_ERROR;
        return HS_OK;
    }
    hs_exact_rt rt;
    st = hs_exact_ray_tri(ray, tf, &rt, err);
    if (st != HS_OK) return st;
    if (rt.hit) {
        j->t_err = fabs((double)fh->t - x.t);
        if (fabs(rt.t - x.t) <= tol)
            j->verdict = HS_KDR_NEAR_TIE;
        else if (x.edge_dist <= dx)
            j->verdict = HS_KDR_BOUNDARY;
        else
            j->verdict = HS_KDR_WRONG_PRIM;
        return HS_OK;
    }
    /* The float test hit a triangle the exact ray misses. */
    int near_f = tri_dist(tf, pf) <= df;
    j->verdict = near_f && ((double)fh->t <= x.t + tol || x.edge_dist <= dx) ? HS_KDR_BOUNDARY
                                                                             : HS_KDR_WRONG_PRIM;
    return HS_OK;
}

/* ---- ray sampling ---- */

static hs_vec3 tri_point(const hs_tri *t, hs_rng *rng) {
    double r1 = hs_rng_unit(rng), r2 = hs_rng_unit(rng), s = sqrt(r1);
    double b0 = 1 - s, b1 = s * (1 - r2), b2 = s * r2;
    hs_vec3 p = {(float)(b0 * t->v[0].x + b1 * t->v[1].x + b2 * t->v[2].x),
                 (float)(b0 * t->v[0].y + b1 * t->v[1].y + b2 * t->v[2].y),
                 (float)(b0 * t->v[0].z + b1 * t->v[1].z + b2 * t->v[2].z)};
    return p;
}

typedef struct sampler {
    const hs_hier *h;
    hs_rng rng;
    hs_aabb grown;
} sampler;

static void sampler_init(sampler *s, const hs_hier *h, uint64_t seed) {
    s->h = h;
    hs_rng_seed(&s->rng, seed);
    hs_aabb b = h->bounds;
    double ext[3], diag = 0;
    for (int a = 0; a < 3; a++) {
        ext[a] = (double)vget(b.hi, a) - vget(b.lo, a);
        diag += ext[a] * ext[a];
    }
    diag = sqrt(diag);
    if (!(diag > 0)) diag = 1;
    for (int a = 0; a < 3; a++) {
        /* Clamped to the finite floats: a scene reaching 3e38 would grow
         * to +-inf, and every ray from there is unusable (the sampler
         * would retry forever). */
        double g = 0.2 * (ext[a] > 0 ? ext[a] : diag);
        vset(&s->grown.lo, a, (float)fmax((double)vget(b.lo, a) - g, -FLT_MAX));
        vset(&s->grown.hi, a, (float)fmin((double)vget(b.hi, a) + g, FLT_MAX));
    }
}

static hs_vec3 box_point(sampler *s) {
    hs_vec3 p;
    for (int a = 0; a < 3; a++)
        vset(&p, a, (float)hs_rng_range(&s->rng, vget(s->grown.lo, a), vget(s->grown.hi, a)));
    return p;
}

static hs_ray random_ray(sampler *s, uint64_t i) {
    hs_ray r;
    r.tmin = 0;
    r.tmax = FLT_MAX;
    for (int tries = 0;; tries++) {
        const hs_tri *t = &s->h->tris[hs_rng_below(&s->rng, s->h->ntris)];
        unsigned kind = tries > 8 ? 0 : (unsigned)(i % 4);
        hs_vec3 o = box_point(s);
        if (kind <= 1) {
            hs_vec3 q = tri_point(t, &s->rng);
            r.org = o;
            r.dir = (hs_vec3){q.x - o.x, q.y - o.y, q.z - o.z};
        } else if (kind == 2) {
            hs_vec3 q = tri_point(t, &s->rng);
            int a = (int)hs_rng_below(&s->rng, 3);
            r.org = q;
            vset(&r.org, a, vget(o, a));
            r.dir = (hs_vec3){0, 0, 0};
            vset(&r.dir, a, vget(q, a) >= vget(o, a) ? 1.0f : -1.0f);
        } else {
            hs_vec3 v = t->v[hs_rng_below(&s->rng, 3)];
            int a = (int)hs_rng_below(&s->rng, 3);
            vset(&o, a, vget(v, a));
            r.org = o;
            r.dir = (hs_vec3){v.x - o.x, v.y - o.y, v.z - o.z};
            vset(&r.dir, a, 0.0f);
        }
        if (hs_exact_ray_ok(&r)) return r;
    }
}

hs_status hs_proof_kd_rays(hs_accel *t, const hs_kd_rays_opts *opts, hs_kd_rays_report *r,
                           hs_err *err) {
    memset(r, 0, sizeof *r);
    if (!t || !t->hier) return hs_fail(err, HS_ERR_INPUT, "ray check: no tree");
    const hs_hier *h = t->hier;
    hs_kd_rays_opts o;
    memset(&o, 0, sizeof o);
    if (opts) o = *opts;
    if (!o.rays) o.rays = 1000;
    if (!(o.eps > 0)) o.eps = 0x1p-18;
    if (!o.width || !o.height) {
        o.width = 640;
        o.height = 480;
    }
    if (o.max_viol == 0 || o.max_viol > HS_KDX_MAX_VIOL) o.max_viol = HS_KDX_MAX_VIOL;
    if (!o.view && h->ntris == 0)
        return hs_fail(err, HS_ERR_INPUT, "ray check: random rays need triangles to aim at");
    r->from_view = o.view != NULL;
    r->seed = o.seed;
    r->eps = o.eps;
    hs_camera cam;
    if (o.view) {
        hs_status st = hs_camera_init(&cam, o.view, o.width, o.height, err);
        if (st != HS_OK) return st;
    }
    sampler smp;
    memset(&smp, 0, sizeof smp);
    if (h->ntris) sampler_init(&smp, h, o.seed);
    hs_rng_seed(&smp.rng, o.seed);
    hs_exact_oracle *orc = NULL;
    hs_status st = hs_exact_oracle_new(h, &orc, err);
    if (st != HS_OK) return st;
    double t0 = hs_now();
    for (uint64_t i = 0; i < o.rays; i++) {
        hs_ray ray;
        if (o.view) {
            uint32_t x = hs_rng_below(&smp.rng, o.width), y = hs_rng_below(&smp.rng, o.height);
            ray = hs_camera_ray(&cam, x, y);
        } else {
            ray = random_ray(&smp, i);
        }
        if (!hs_exact_ray_ok(&ray)) continue; /* a degenerate camera ray: nothing to judge */
        hs_hit fh;
        int fhit = hs_accel_intersect(t, &ray, &fh, NULL);
        hs_kdr_judgement j;
        st = hs_proof_ray_judge(orc, h, &ray, fhit, &fh, o.eps, &j, err);
        if (st != HS_OK) break;
        r->rays++;
        r->float_hits += fhit != 0;
        r->exact_hits += j.exact_hit != 0;
        r->count[j.verdict]++;
        r->candidates += j.candidates;
        r->exact_tests += j.exact_tests;
        if (j.verdict == HS_KDR_AGREE && j.exact_hit) {
            if (j.nties > 1) r->ties++;
            if (j.t_tol > 0 && j.t_err / j.t_tol > r->t_err_max) r->t_err_max = j.t_err / j.t_tol;
        }
        if (j.verdict >= HS_KDR_WRONG_PRIM) {
            r->failures++;
            if (r->nviol < o.max_viol) {
                hs_kdr_viol *v = &r->viol[r->nviol++];
                v->verdict = j.verdict;
                v->index = i;
                v->ray = ray;
                v->float_prim = fhit ? fh.prim : HS_NONE;
                v->float_t = fhit ? fh.t : 0;
                v->exact_prim = j.exact_prim;
                v->exact_t = j.exact_t;
                v->t_tol = j.t_tol;
                v->nties = j.nties;
            }
        }
    }
    r->seconds = hs_now() - t0;
    hs_exact_oracle_free(orc);
    r->holds = st == HS_OK && r->failures == 0;
    return st;
}

void hs_proof_kd_rays_print(const hs_kd_rays_report *r, FILE *f) {
    fprintf(f, "claim           first hits equal the exact oracle (CGAL) on sampled rays\n");
    fprintf(f,
            "  tolerance     positions within delta = %.3g L (L: max |v - o| of the triangle); "
            "|dt| |d| <= delta kappa / max(|cos|, 2^-10)\n",
            r->eps);
    fprintf(f, "rays            %llu %s rays (seed %llu): %llu float hits, %llu exact hits\n",
            (unsigned long long)r->rays, r->from_view ? "view" : "random",
            (unsigned long long)r->seed, (unsigned long long)r->float_hits,
            (unsigned long long)r->exact_hits);
    fprintf(f,
            "agree           %llu (%llu of them exact ties); largest t error %.3g of the "
            "tolerance\n",
            (unsigned long long)r->count[HS_KDR_AGREE], (unsigned long long)r->ties, r->t_err_max);
    fprintf(f, "excused         %llu near ties, %llu boundary hits\n",
            (unsigned long long)r->count[HS_KDR_NEAR_TIE],
            (unsigned long long)r->count[HS_KDR_BOUNDARY]);
    fprintf(
        f, "failures        %llu wrong primitive, %llu false hits, %llu missed, %llu t errors\n",
        (unsigned long long)r->count[HS_KDR_WRONG_PRIM],
        (unsigned long long)r->count[HS_KDR_FALSE_HIT], (unsigned long long)r->count[HS_KDR_MISSED],
        (unsigned long long)r->count[HS_KDR_T_ERROR]);
    fprintf(f, "oracle work     %.1f candidate boxes and %.2f exact tests per ray, %.3f s\n",
            r->rays ? (double)r->candidates / (double)r->rays : 0.0,
            r->rays ? (double)r->exact_tests / (double)r->rays : 0.0, r->seconds);
    for (unsigned i = 0; i < r->nviol; i++) {
        const hs_kdr_viol *v = &r->viol[i];
        fprintf(f, "  violation     [%s] ray %llu org (%.9g %.9g %.9g) dir (%.9g %.9g %.9g): ",
                hs_kdr_verdict_name(v->verdict), (unsigned long long)v->index, v->ray.org.x,
                v->ray.org.y, v->ray.org.z, v->ray.dir.x, v->ray.dir.y, v->ray.dir.z);
        if (v->float_prim == HS_NONE)
            fprintf(f, "float miss");
        else
            fprintf(f, "float prim %u t %.9g", v->float_prim, v->float_t);
        if (v->exact_prim == HS_NONE)
            fprintf(f, ", exact miss\n");
        else
            fprintf(f, ", exact prim %u t %.17g (%u tied, tolerance %.3g)\n", v->exact_prim,
                    v->exact_t, v->nties, v->t_tol);
    }
    if (r->failures > r->nviol)
        fprintf(f, "  ...           and %llu more\n", (unsigned long long)(r->failures - r->nviol));
    fprintf(f, "verdict         %s (%llu failures)\n", r->holds ? "holds" : "FAILS",
            (unsigned long long)r->failures);
}

void hs_proof_kd_rays_json(const hs_kd_rays_report *r, FILE *f) {
    fprintf(f,
            "{\"claim\":\"first hits equal the exact oracle\",\"holds\":%s,\"source\":\"%s\","
            "\"rays\":%llu,\"seed\":%llu,\"eps\":%.9g,\"float_hits\":%llu,\"exact_hits\":%llu,",
            r->holds ? "true" : "false", r->from_view ? "view" : "random",
            (unsigned long long)r->rays, (unsigned long long)r->seed, r->eps,
            (unsigned long long)r->float_hits, (unsigned long long)r->exact_hits);
    for (int v = 0; v < HS_KDR_NVERDICTS; v++)
        fprintf(f, "\"%s\":%llu,", hs_kdr_verdict_name(v), (unsigned long long)r->count[v]);
    fprintf(f,
            "\"ties\":%llu,\"failures\":%llu,\"t_err_max\":%.6g,\"candidates\":%llu,"
            "\"exact_tests\":%llu,\"seconds\":%.6f,\"first\":[",
            (unsigned long long)r->ties, (unsigned long long)r->failures, r->t_err_max,
            (unsigned long long)r->candidates, (unsigned long long)r->exact_tests, r->seconds);
    for (unsigned i = 0; i < r->nviol; i++) {
        const hs_kdr_viol *v = &r->viol[i];
        fprintf(f,
                "%s{\"verdict\":\"%s\",\"ray\":%llu,\"org\":[%.9g,%.9g,%.9g],\"dir\":[%.9g,%.9g,"
                "%.9g],\"float_prim\":%lld,\"float_t\":%.9g,\"exact_prim\":%lld,\"exact_t\":%.17g,"
                "\"nties\":%u,\"t_tol\":%.6g}",
                i ? "," : "", hs_kdr_verdict_name(v->verdict), (unsigned long long)v->index,
                v->ray.org.x, v->ray.org.y, v->ray.org.z, v->ray.dir.x, v->ray.dir.y, v->ray.dir.z,
                v->float_prim == HS_NONE ? -1LL : (long long)v->float_prim, v->float_t,
                v->exact_prim == HS_NONE ? -1LL : (long long)v->exact_prim, v->exact_t, v->nties,
                v->t_tol);
    }
    fprintf(f, "]}");
}
