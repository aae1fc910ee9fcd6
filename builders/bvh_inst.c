/* builders/bvh_inst.c: the `bvh-instanced` two-level BVH (see bvh_inst.h
 * for what it is and docs/builders.md "bvh-instanced" for the rounding
 * argument): set-up of the instances, the builds (bottom: bvh-binned per
 * distinct mesh; top: bvh-hier over the instances) and flattening; the
 * traversal, the walk and validation are in bvh_inst_walk.c. */
#include "bvh_inst.h"

#include <float.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "accel_registry.h"
#include "bvh.h"
#include "bvh_inst_int.h"

int hs__bvh_inst_no_inflate = 0;
int hs__bvh_inst_force_double = 0;

/* Instances of a mesh no other instance uses are inlined (built over their
 * world triangles: the same build work, no transform at trace time). */
#ifndef HS_BVH_INST_INLINE_ONCE
#define HS_BVH_INST_INLINE_ONCE 1
#endif

/* ==== storage =========================================================== */

static void itree_free(itree *t) {
    free(t->n);
    free(t->refs);
    memset(t, 0, sizeof *t);
}

void hs__bvh_inst_free(ibvh *x) {
    if (!x) return;
    itree_free(&x->top);
    for (uint32_t i = 0; i < x->ntrees; i++) itree_free(&x->trees[i]);
    free(x->trees);
    free(x->inst);
    free(x->wid);
    pthread_mutex_destroy(&x->lock);
    free(x);
}

/* Copies a built BVH into o (preorder, children pairs consecutive). */
static hs_status flatten(const hs_bvh *t, itree *o, hs_err *err) {
    size_t nn = t->nodes ? t->nodes : 1;
    o->n = hs_trymalloc(nn * sizeof *o->n);
    o->refs = hs_trymalloc((t->refs + 1) * sizeof *o->refs);
    typedef struct fr {
        const hs_bvh_node *s;
        uint32_t d, depth;
    } fr;
    fr *stk = hs_trymalloc((nn + 1) * sizeof *stk);
    if (!o->n || !o->refs || !stk) {
        free(stk);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (bvh-instanced: flattening)");
    }
    size_t sp = 0;
    uint32_t used = 1;
    stk[sp++] = (fr){&t->root, 0, 0};
    while (sp) {
        fr f = stk[--sp];
        inode *x = &o->n[f.d];
        uint32_t k = hs_bvh_kind(f.s);
        x->box = f.s->box;
        x->pad = 0;
        if (f.depth > o->depth) o->depth = f.depth;
        if (k < 3) {
            HS_CHECK(used + 2 <= nn);
            x->kind = k;
            x->count = 0;
            x->first = used;
            used += 2;
            stk[sp++] = (fr){&f.s->p.child[1], x->first + 1, f.depth + 1};
            stk[sp++] = (fr){&f.s->p.child[0], x->first, f.depth + 1};
        } else {
            HS_CHECK(k == HS_BVH_LEAF && o->nrefs + f.s->count <= t->refs);
            x->kind = HS_BVH_LEAF;
            x->count = f.s->count;
            x->first = o->nrefs;
            if (f.s->count) memcpy(o->refs + o->nrefs, f.s->p.refs, f.s->count * sizeof *o->refs);
            o->nrefs += f.s->count;
            o->leaves++;
        }
    }
    free(stk);
    o->nn = used;
    return HS_OK;
}

/* Builds with builder b over hierarchy fh and flattens the result. */
static hs_status sub_build(const hs_accel_builder *b, const hs_hier *fh, const hs_accel_params *p,
                           hs_counters *c, itree *o, hs_err *err) {
    hs_accel *a = NULL;
    hs_status st = hs_accel_build(b, fh, p, c, &a, err);
    if (st == HS_OK) st = flatten((const hs_bvh *)a->impl, o, err);
    hs_accel_free(a);
    return st;
}

/* ==== instances ========================================================= */

static double box_maxabs(hs_aabb b) {
    double lo[3] = {b.lo.x, b.lo.y, b.lo.z}, hi[3] = {b.hi.x, b.hi.y, b.hi.z};
    double a = hs__vmax3(lo), c = hs__vmax3(hi);
    return a > c ? a : c;
}

/* Infinity norm (largest row sum) of a row-major 3x3 matrix. */
static double norm_inf(const double *M) {
    double m = 0;
    for (int r = 0; r < 3; r++) {
        double s = fabs(M[3 * r]) + fabs(M[3 * r + 1]) + fabs(M[3 * r + 2]);
        if (s > m) m = s;
    }
    return m;
}

/* Sets up a transformed instance from its world matrix; 0 if it must be
 * inlined (singular, non-finite or ill-conditioned). */
static int inst_transform(iinst *in, const double m[16], hs_aabb lbox) {
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) in->A[3 * r + c] = m[4 * c + r];
        in->tr[r] = m[12 + r];
    }
    const double *A = in->A;
    double c00 = A[4] * A[8] - A[5] * A[7], c01 = A[5] * A[6] - A[3] * A[8],
           c02 = A[3] * A[7] - A[4] * A[6];
    double det = A[0] * c00 + A[1] * c01 + A[2] * c02;
    if (!(det != 0) || !isfinite(det)) return 0;
    double id = 1.0 / det, *I = in->inv;
    I[0] = c00 * id;
    I[1] = (A[2] * A[7] - A[1] * A[8]) * id;
    I[2] = (A[1] * A[5] - A[2] * A[4]) * id;
    I[3] = c01 * id;
    I[4] = (A[0] * A[8] - A[2] * A[6]) * id;
    I[5] = (A[2] * A[3] - A[0] * A[5]) * id;
    I[6] = c02 * id;
    I[7] = (A[1] * A[6] - A[0] * A[7]) * id;
    I[8] = (A[0] * A[4] - A[1] * A[3]) * id;
    double nA = norm_inf(A), nI = norm_inf(I), kappa = nA * nI;
    if (!isfinite(kappa) || !(kappa <= HS_BVH_INST_KAPPA_MAX)) return 0;
    in->mag_l = box_maxabs(lbox);
    in->mag_tr = hs__vmax3(in->tr);
    /* |world float vertex - exact image| <= E: float rounding of the world
     * coordinate (2^-24 of it; 2^-23 for slack), the double product's
     * rounding (a few 2^-53 of its terms) and a floor for subnormals. */
    double E = 0x1p-23 * box_maxabs(in->wbox) + 0x1p-47 * (nA * in->mag_l + in->mag_tr) + 0x1p-140;
    in->dgeom = nI * E * (1 + 0x1p-20);
    in->kap2 = kappa * kappa * 0x1p-44;
    in->korg = kappa * 0x1p-44 * nI;
    in->ewalk = 0x1p-45 * (nA * in->mag_l + in->mag_tr) + 0x1p-140;
    return isfinite(in->dgeom) && isfinite(in->korg);
}

/* ==== the top level's hierarchy ========================================= */

/* First instance whose prim_first is >= p. */
static uint32_t inst_lower(const iinst *in, uint32_t n, uint32_t p) {
    uint32_t lo = 0, hi = n;
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        if (in[mid].prim_first < p)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

/* The hierarchy the top level is built from: the scene-graph (SCENE) nodes
 * of h in their order, each instance one primitive (a flat triangle whose
 * bounds are the instance's world box: lo, hi, lo), the MESH node's
 * instance the direct primitive of its SCENE parent. O(nodes + instances
 * log instances). */
static hs_status top_hier(const ibvh *x, hs_hier *fh, hs_err *err) {
    const hs_hier *h = x->h;
    memset(fh, 0, sizeof *fh);
    fh->tris = hs_trymalloc(((size_t)x->ninst + 1) * sizeof *fh->tris);
    if (!fh->tris) return hs_fail(err, HS_ERR_NOMEM, "out of memory (bvh-instanced: top level)");
    for (uint32_t i = 0; i < x->ninst; i++) {
        hs_aabb b = x->inst[i].wbox;
        fh->tris[i] = (hs_tri){{b.lo, b.hi, b.lo}};
    }
    fh->ntris = x->ninst;
    fh->bounds = h->bounds;
    if (!h->inst) { /* one inlined instance (or none) under a root */
        fh->nodes = hs_trycalloc(1, sizeof *fh->nodes);
        if (!fh->nodes) return hs_fail(err, HS_ERR_NOMEM, "out of memory (bvh-instanced)");
        fh->nnodes = 1;
        fh->nodes[0] = (hs_hnode){h->bounds, 0,       x->ninst, x->ninst,       0, 0,
                                  HS_NONE,   HS_NONE, 0,        HS_HNODE_SCENE, 0};
        fh->fanout_max = x->ninst;
        return HS_OK;
    }
    uint32_t *map = hs_trymalloc(((size_t)h->nnodes + 1) * sizeof *map);
    uint32_t ns = 0;
    if (!map) return hs_fail(err, HS_ERR_NOMEM, "out of memory (bvh-instanced: top level)");
    for (uint32_t i = 0; i < h->nnodes; i++)
        map[i] = h->nodes[i].kind == HS_HNODE_SCENE ? ns++ : HS_NONE;
    fh->nodes = hs_trycalloc(ns ? ns : 1, sizeof *fh->nodes);
    if (!fh->nodes) {
        free(map);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (bvh-instanced: top level)");
    }
    fh->nnodes = ns;
    for (uint32_t i = 0; i < h->nnodes; i++) {
        const hs_hnode *s = &h->nodes[i];
        if (map[i] == HS_NONE) continue;
        hs_hnode *o = &fh->nodes[map[i]];
        o->box = s->box;
        o->kind = HS_HNODE_SCENE;
        o->src = s->src;
        o->depth = s->depth;
        o->parent = s->parent == HS_NONE ? HS_NONE : map[s->parent];
        o->prim_first = inst_lower(x->inst, x->ninst, s->prim_first);
        o->nprims = inst_lower(x->inst, x->ninst, s->prim_first + s->nprims) - o->prim_first;
        uint32_t c0 = s->child_first, nc = s->nchildren;
        if (nc && h->nodes[c0].kind == HS_HNODE_MESH) {
            o->ndirect = 1;
            c0++;
            nc--;
        }
        o->child_first = nc ? map[c0] : 0;
        o->nchildren = nc;
        uint32_t f = o->nchildren + o->ndirect;
        if (f > fh->fanout_max) fh->fanout_max = f;
        if (o->depth > fh->depth_max) fh->depth_max = o->depth;
    }
    free(map);
    return HS_OK;
}

/* ==== the walked tree's figures ========================================= */

static void walk_figures(ibvh *x) {
    hs_accel_stats *s = &x->st;
    memset(s, 0, sizeof *s);
    size_t cap = (size_t)x->top.nn + 1, sp = 0;
    uint32_t *stk = hs_trymalloc(2 * cap * sizeof *stk);
    HS_CHECK(stk != NULL); /* a few bytes per top node, once */
    stk[sp++] = 0;
    stk[sp++] = 0;
    while (sp) {
        uint32_t d = stk[--sp], i = stk[--sp];
        const inode *n = &x->top.n[i];
        if (n->kind < 3) {
            s->nodes++;
            if (d > s->depth_max) s->depth_max = d;
            stk[sp++] = n->first;
            stk[sp++] = d + 1;
            stk[sp++] = n->first + 1;
            stk[sp++] = d + 1;
            continue;
        }
        if (n->count == 0) { /* the empty scene's one leaf */
            s->nodes++;
            s->leaves++;
            continue;
        }
        s->nodes += n->count - 1; /* the chain */
        for (uint32_t j = 0; j < n->count; j++) {
            const iinst *in = &x->inst[x->top.refs[n->first + j]];
            const itree *t = &x->trees[in->tree];
            uint32_t rd = n->count == 1 ? d : d + (j + 1 < n->count ? j + 1 : j);
            s->nodes += t->nn;
            s->leaves += t->leaves;
            s->refs += t->nrefs;
            if (rd + t->depth > s->depth_max) s->depth_max = rd + t->depth;
        }
    }
    free(stk);
}

/* ==== build ============================================================= */

static void inst_defaults(const hs_accel_builder *b, hs_accel_params *p) {
    (void)b;
    p->max_depth = 0;
    p->order = HS_ACCEL_ORDER_FIFO;
    p->samples = 32;
    p->a = 16;
}

static hs_status inst_build(const hs_accel_builder *b, const hs_hier *h, const hs_accel_params *pin,
                            hs_counters *c, hs_accel **out, hs_err *err) {
    hs_accel_params p = *pin;
    *out = NULL;
    hs_status st = hs__bvh_check_params(b, h, &p, err);
    if (st != HS_OK) return st;
    if (p.lazy) return hs_fail(err, HS_ERR_INPUT, "%s has no lazy variant", b->name);
    if (p.samples < 2 || p.samples > 256)
        return hs_fail(err, HS_ERR_INPUT, "%s: %u bins (--samples): 2..256", b->name, p.samples);
    if (p.a < 1) return hs_fail(err, HS_ERR_INPUT, "%s: a must be >= 1", b->name);
    double t0 = hs_now();
    ibvh *x = calloc(1, sizeof *x);
    if (!x) return hs_fail(err, HS_ERR_NOMEM, "out of memory (%s)", b->name);
    pthread_mutex_init(&x->lock, NULL);
    x->h = h;
    hs_counters cw, *cc = c ? &cw : NULL; /* the builds' work */
    memset(&cw, 0, sizeof cw);
    uint32_t *uses = NULL, *mtree = NULL;
    hs_hier fh;
    memset(&fh, 0, sizeof fh);
    x->ninst = h->inst ? h->ninst : h->ntris ? 1 : 0;
    x->inst = hs_trycalloc(x->ninst ? x->ninst : 1, sizeof *x->inst);
    if (h->inst) {
        uses = hs_trycalloc(h->nmeshes + 1, sizeof *uses);
        mtree = hs_trymalloc((h->nmeshes + 1) * sizeof *mtree);
    }
    x->trees = hs_trycalloc((size_t)x->ninst + h->nmeshes + 1, sizeof *x->trees);
    if (!x->inst || !x->trees || (h->inst && (!uses || !mtree))) {
        st = hs_fail(err, HS_ERR_NOMEM, "out of memory (%s)", b->name);
        goto fail;
    }
    /* The bottom builds: bvh-binned with our SAH, bins and depth cap. */
    hs_accel_params bp;
    hs_accel_params_default(&hs__bvh_binned_builder, &bp);
    bp.sah = p.sah;
    bp.samples = p.samples;
    bp.max_depth = p.max_depth;
    if (!h->inst) {
        if (x->ninst) {
            iinst *in = &x->inst[0];
            in->wbox = h->bounds;
            in->ntris = h->ntris;
            in->inl = 1;
        }
    } else {
        for (uint32_t i = 0; i < h->ninst; i++) uses[h->inst[i].mesh]++;
        for (uint32_t d = 0; d < h->nmeshes; d++) mtree[d] = HS_NONE;
        for (uint32_t i = 0; i < h->ninst; i++) {
            iinst *in = &x->inst[i];
            const hs_hnode *nd = &h->nodes[h->inst[i].node];
            uint32_t d = h->inst[i].mesh;
            in->wbox = nd->box;
            in->prim_first = nd->prim_first;
            in->ntris = nd->nprims;
            in->inl = (HS_BVH_INST_INLINE_ONCE && uses[d] == 1) ||
                      !inst_transform(in, h->inst[i].m, h->mesh_box[d]);
            if (in->inl) continue;
            if (mtree[d] == HS_NONE) { /* the mesh's one build */
                hs_hier mh;
                memset(&mh, 0, sizeof mh);
                mh.tris = h->ltris + h->mesh_first[d];
                mh.ntris = h->mesh_first[d + 1] - h->mesh_first[d];
                mh.bounds = h->mesh_box[d];
                mtree[d] = x->ntrees;
                st = sub_build(&hs__bvh_binned_builder, &mh, &bp, cc, &x->trees[x->ntrees++], err);
                if (st != HS_OK) goto fail;
            }
            in->tree = mtree[d];
        }
    }
    for (uint32_t i = 0; i < x->ninst; i++) {
        iinst *in = &x->inst[i];
        if (!in->inl) continue;
        hs_hier wh;
        memset(&wh, 0, sizeof wh);
        wh.tris = h->tris + in->prim_first;
        wh.ntris = in->ntris;
        wh.bounds = in->wbox;
        in->tree = x->ntrees;
        x->inlined++;
        st = sub_build(&hs__bvh_binned_builder, &wh, &bp, cc, &x->trees[x->ntrees++], err);
        if (st != HS_OK) goto fail;
    }
    /* The top level: bvh-hier over the instances. */
    st = top_hier(x, &fh, err);
    if (st != HS_OK) goto fail;
    hs_accel_params tp = p;
    tp.record = NULL;
    tp.prev = NULL;
    tp.order = HS_ACCEL_ORDER_FIFO;
    st = sub_build(&hs__bvh_hier_builder, &fh, &tp, cc, &x->top, err);
    if (st != HS_OK) goto fail;
    free(fh.tris);
    free(fh.nodes);
    fh.tris = NULL;
    fh.nodes = NULL;
    free(uses);
    free(mtree);
    uses = mtree = NULL;
    walk_figures(x);
    x->stored_nodes = x->top.nn;
    for (uint32_t i = 0; i < x->ntrees; i++) {
        x->stored_nodes += x->trees[i].nn;
        x->stored_refs += x->trees[i].nrefs;
    }
    x->st.build_seconds = hs_now() - t0;
    if (c) {
        /* Work as done; the tree's figures as walked (bvh_inst.h). */
        cw.nodes = x->st.nodes;
        cw.leaves = x->st.leaves;
        cw.leaf_refs = x->st.refs;
        cw.depth_max = x->st.depth_max;
        hs_counters_add(c, &cw);
    }
    hs_accel *a = calloc(1, sizeof *a);
    if (!a) {
        st = hs_fail(err, HS_ERR_NOMEM, "out of memory (%s)", b->name);
        goto fail;
    }
    a->ops = &hs__bvh_inst_ops;
    a->builder = b;
    a->hier = h;
    a->bounds = h->bounds;
    a->params = p;
    a->impl = x;
    a->owns_impl = 1;
    *out = a;
    return HS_OK;
fail:
    free(fh.tris);
    free(fh.nodes);
    free(uses);
    free(mtree);
    hs__bvh_inst_free(x);
    return st;
}

int hs_bvh_inst_figures_get(const hs_accel *a, hs_bvh_inst_figures *f) {
    if (!a || a->ops != &hs__bvh_inst_ops) return 0;
    const ibvh *x = hs__bvh_inst_impl(a);
    f->instances = x->ninst;
    f->inlined = x->inlined;
    f->trees = x->ntrees;
    f->stored_nodes = x->stored_nodes;
    f->stored_refs = x->stored_refs;
    f->top_nodes = x->top.nn;
    f->walked_nodes = x->st.nodes;
    return 1;
}

const hs_accel_builder hs__bvh_instanced_builder = {
    "bvh-instanced",
    "bvh",
    "two-level: bvh-binned once per distinct mesh, bvh-hier over the instances",
    HS__BVH_OPTS_COMMON | HS_AOPT_A | HS_AOPT_SAMPLES,
    0,
    inst_defaults,
    inst_build,
    NULL};
