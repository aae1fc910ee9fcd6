/* scenes/hier.c: building the input hierarchy from a scene, its statistics
 * and its validator. */
#include "hier.h"

#include <math.h>
#include <string.h>

/* ==== temporary tree (scene DAG expanded from the roots) =============== */

typedef struct tnode {
    uint32_t parent, first_child, last_child, next;
    uint32_t src, inst;   /* inst: mesh instance, or HS_NONE */
    uint32_t tri_lo, tri_cnt; /* direct triangles: mesh triangle range */
    uint64_t nprims;      /* subtree primitives */
    uint32_t out;         /* output index, HS_NONE if pruned */
    uint8_t kind;
} tnode;

typedef struct inst {
    uint32_t mesh;
    double m[16];
} inst;

typedef struct builder {
    tnode *t;
    size_t nt, capt;
    inst *in;
    size_t nin, capin;
} builder;

static uint32_t tnew(builder *b, uint32_t parent, uint8_t kind, uint32_t src) {
    if (b->nt == b->capt) {
        size_t nc = b->capt ? b->capt * 2 : 1024;
        if (nc > HS_NONE - 1) return HS_NONE;
        tnode *p = hs_tryrealloc(b->t, nc * sizeof(tnode));
        if (!p) return HS_NONE;
        b->t = p;
        b->capt = nc;
    }
    uint32_t i = (uint32_t)b->nt++;
    tnode *n = &b->t[i];
    memset(n, 0, sizeof *n);
    n->parent = parent;
    n->first_child = n->last_child = n->next = HS_NONE;
    n->src = src;
    n->inst = HS_NONE;
    n->out = HS_NONE;
    n->kind = kind;
    if (parent != HS_NONE) {
        tnode *p = &b->t[parent];
        if (p->last_child == HS_NONE)
            p->first_child = i;
        else
            b->t[p->last_child].next = i;
        p->last_child = i;
    }
    return i;
}

/* Gives node 'node' the triangles [lo, lo+cnt) of its instance: directly when
 * cnt <= K (or K == 0), else as a tree of groups of at most K children. */
static int group(builder *b, uint32_t node, uint32_t lo, uint32_t cnt,
                 uint32_t K) {
    tnode *n = &b->t[node];
    uint32_t in = n->inst, src = n->src;
    if (K == 0 || cnt <= K) {
        n->tri_lo = lo;
        n->tri_cnt = cnt;
        return 1;
    }
    uint64_t s = 1;
    while (s * K < cnt) s *= K;
    for (uint64_t off = 0; off < cnt; off += s) {
        uint32_t c = tnew(b, node, HS_HNODE_GROUP, src);
        if (c == HS_NONE) return 0;
        b->t[c].inst = in;
        uint64_t m = cnt - off < s ? cnt - off : s;
        if (!group(b, c, lo + (uint32_t)off, (uint32_t)m, K)) return 0;
    }
    return 1;
}

typedef struct frame {
    uint32_t snode, tparent;
    size_t mat; /* parent's world matrix in mats[] (0: identity) */
} frame;

/* World matrices of expanded nodes that have children, shared by all their
 * children's frames (a frame holds an index, not a copy: a node of fanout
 * 10^7 must not cost 10^7 matrices). */
typedef struct mats {
    double (*m)[16];
    size_t n, cap;
} mats;

static size_t mat_push(mats *ms, const double m[16]) {
    if (ms->n == ms->cap) {
        size_t nc = ms->cap ? ms->cap * 2 : 64;
        double (*p)[16] = hs_tryrealloc(ms->m, nc * sizeof *p);
        if (!p) return SIZE_MAX;
        ms->m = p;
        ms->cap = nc;
    }
    memcpy(ms->m[ms->n], m, sizeof ms->m[0]);
    return ms->n++;
}

static hs_status expand(builder *b, const hs_scene *s, uint32_t K,
                        uint32_t troot, hs_err *err) {
    size_t cap = 64, sp = 0;
    frame *stk = hs_trymalloc(cap * sizeof(frame));
    mats ms = {NULL, 0, 0};
    double id[16];
    hs_mat_identity(id);
    if (!stk || mat_push(&ms, id) == SIZE_MAX) {
        hs_free(stk);
        hs_free(ms.m);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    }
    hs_status st = HS_OK;
    if (s->nroots > cap) {
        frame *p = hs_tryrealloc(stk, (cap = s->nroots) * sizeof(frame));
        if (!p) st = hs_fail(err, HS_ERR_NOMEM, "out of memory");
        else stk = p;
    }
    for (uint32_t r = s->nroots; r-- > 0 && st == HS_OK;) {
        stk[sp].snode = s->roots[r];
        stk[sp].tparent = troot;
        stk[sp].mat = 0;
        sp++;
    }
    while (sp && st == HS_OK) {
        frame f = stk[--sp];
        const hs_node *sn = &s->nodes[f.snode];
        double world[16];
        hs_mat_mul(ms.m[f.mat], sn->m, world);
        uint32_t me = tnew(b, f.tparent, HS_HNODE_SCENE, f.snode);
        if (me == HS_NONE) { st = hs_fail(err, HS_ERR_NOMEM, "out of memory"); break; }
        if (sn->mesh != HS_NONE && s->meshes[sn->mesh].ntris) {
            uint32_t mi = tnew(b, me, HS_HNODE_MESH, sn->mesh);
            if (mi == HS_NONE) { st = hs_fail(err, HS_ERR_NOMEM, "out of memory"); break; }
            if (b->nin == b->capin) {
                size_t nc = b->capin ? b->capin * 2 : 256;
                inst *p = hs_tryrealloc(b->in, nc * sizeof(inst));
                if (!p) { st = hs_fail(err, HS_ERR_NOMEM, "out of memory"); break; }
                b->in = p;
                b->capin = nc;
            }
            b->in[b->nin].mesh = sn->mesh;
            memcpy(b->in[b->nin].m, world, sizeof world);
            b->t[mi].inst = (uint32_t)b->nin++;
            if (!group(b, mi, 0, s->meshes[sn->mesh].ntris, K)) {
                st = hs_fail(err, HS_ERR_NOMEM, "out of memory");
                break;
            }
        }
        if (!sn->nchildren) continue;
        size_t wm = mat_push(&ms, world);
        if (wm == SIZE_MAX) { st = hs_fail(err, HS_ERR_NOMEM, "out of memory"); break; }
        /* Children pushed in reverse so that they come out in order. */
        if (sp + sn->nchildren > cap) {
            while (sp + sn->nchildren > cap) cap *= 2;
            frame *p = hs_tryrealloc(stk, cap * sizeof(frame));
            if (!p) { st = hs_fail(err, HS_ERR_NOMEM, "out of memory"); break; }
            stk = p;
        }
        for (uint32_t c = sn->nchildren; c-- > 0;) {
            stk[sp].snode = sn->children[c];
            stk[sp].tparent = me;
            stk[sp].mat = wm;
            sp++;
        }
    }
    hs_free(stk);
    hs_free(ms.m);
    return st;
}

/* ==== output ========================================================== */

static hs_status emit(builder *b, const hs_scene *s, uint32_t troot,
                      hs_hier **out, hs_err *err) {
    /* Subtree counts: children always have larger temp indices (preorder). */
    for (size_t i = b->nt; i-- > 0;) {
        tnode *n = &b->t[i];
        n->nprims += n->tri_cnt;
        if (n->parent != HS_NONE) b->t[n->parent].nprims += n->nprims;
    }
    if (b->t[troot].nprims > HS_HIER_MAX_PRIMS)
        return hs_fail(err, HS_ERR_LIMIT,
                       "scene has %llu world-space triangles; the limit is %u",
                       (unsigned long long)b->t[troot].nprims, HS_HIER_MAX_PRIMS);
    hs_hier *h = hs_trycalloc(1, sizeof *h);
    if (!h) return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    uint32_t pruned = 0;
    size_t kept = 0;
    for (size_t i = 0; i < b->nt; i++) {
        if (b->t[i].nprims || i == troot)
            kept++;
        else if (b->t[i].kind == HS_HNODE_SCENE && b->t[i].src != HS_NONE)
            pruned++; /* src HS_NONE: the sentinel above a single root */
    }
    h->ntris = (uint32_t)b->t[troot].nprims;
    h->nodes = hs_trycalloc(kept, sizeof(hs_hnode));
    h->tris = hs_trymalloc((size_t)h->ntris * sizeof(hs_tri));
    uint32_t *order = hs_trymalloc(kept * sizeof(uint32_t)); /* out -> temp */
    if (!h->nodes || !h->tris || !order) {
        hs_free(order);
        hs_hier_free(h);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (%u triangles)", h->ntris);
    }
    h->pruned_empty = pruned;
    /* Breadth-first numbering: each node's kept children are consecutive. */
    size_t qh = 0, qt = 0;
    order[qt] = troot;
    b->t[troot].out = (uint32_t)qt++;
    while (qh < qt) {
        uint32_t ti = order[qh];
        uint32_t oi = (uint32_t)qh++;
        hs_hnode *o = &h->nodes[oi];
        const tnode *tn = &b->t[ti];
        o->child_first = (uint32_t)qt;
        o->ndirect = tn->tri_cnt;
        o->nprims = (uint32_t)tn->nprims;
        o->kind = tn->kind;
        o->src = tn->kind == HS_HNODE_SCENE ? tn->src
                                            : b->in[tn->inst].mesh;
        o->parent = tn->parent == HS_NONE ? HS_NONE : b->t[tn->parent].out;
        o->depth = oi == 0 ? 0
                           : (uint16_t)(h->nodes[o->parent].depth < 65535
                                            ? h->nodes[o->parent].depth + 1
                                            : 65535);
        if (o->depth > h->depth_max) h->depth_max = o->depth;
        for (uint32_t c = tn->first_child; c != HS_NONE; c = b->t[c].next) {
            if (!b->t[c].nprims) continue;
            b->t[c].out = (uint32_t)qt;
            order[qt++] = c;
            o->nchildren++;
        }
        uint32_t f = o->nchildren + o->ndirect;
        if (f > h->fanout_max) h->fanout_max = f;
    }
    h->nnodes = (uint32_t)qt;
    /* Depth-first primitive ranges: direct triangles first, then children. */
    {
        uint32_t *stk = hs_trymalloc(qt * sizeof(uint32_t));
        if (!stk) {
            hs_free(order);
            hs_hier_free(h);
            return hs_fail(err, HS_ERR_NOMEM, "out of memory");
        }
        size_t sp = 0;
        uint32_t cursor = 0;
        stk[sp++] = 0;
        while (sp) {
            hs_hnode *o = &h->nodes[stk[--sp]];
            o->prim_first = cursor;
            cursor += o->ndirect;
            for (uint32_t c = o->nchildren; c-- > 0;) stk[sp++] = o->child_first + c;
        }
        hs_free(stk);
        HS_CHECK(cursor == h->ntris);
    }
    /* Triangles in world space (double transform, then float). */
    hs_status st = HS_OK;
    for (uint32_t oi = 0; oi < h->nnodes && st == HS_OK; oi++) {
        hs_hnode *o = &h->nodes[oi];
        hs_aabb box = hs_aabb_empty();
        if (o->ndirect) {
            const tnode *tn = &b->t[order[oi]];
            const inst *in = &b->in[tn->inst];
            const hs_mesh *m = &s->meshes[in->mesh];
            for (uint32_t k = 0; k < o->ndirect; k++) {
                hs_tri *tri = &h->tris[o->prim_first + k];
                const uint32_t *ix = &m->idx[3 * ((size_t)tn->tri_lo + k)];
                for (int v = 0; v < 3; v++) {
                    const float *p = &m->pos[3 * (size_t)ix[v]];
                    double pd[3] = {p[0], p[1], p[2]}, w[3];
                    hs_mat_apply(in->m, pd, w);
                    hs_vec3 q = {(float)w[0], (float)w[1], (float)w[2]};
                    if (!isfinite(q.x) || !isfinite(q.y) || !isfinite(q.z)) {
                        st = hs_fail(err, HS_ERR_INPUT,
                                     "mesh %u triangle %u: world-space vertex "
                                     "(%g, %g, %g) is not representable as float",
                                     in->mesh, tn->tri_lo + k, w[0], w[1], w[2]);
                        break;
                    }
                    tri->v[v] = q;
                    box = hs_aabb_add(box, q);
                }
                if (st != HS_OK) break;
                if (hs_tri_degenerate(tri)) h->degenerate++;
            }
        }
        o->box = box;
    }
    hs_free(order);
    if (st != HS_OK) {
        hs_hier_free(h);
        return st;
    }
    for (uint32_t oi = h->nnodes; oi-- > 1;) {
        hs_hnode *p = &h->nodes[h->nodes[oi].parent];
        p->box = hs_aabb_union(p->box, h->nodes[oi].box);
    }
    h->bounds = h->nodes[0].box;
    *out = h;
    return HS_OK;
}

hs_status hs_hier_from_scene(const hs_scene *s, const hs_hier_opts *opts,
                             hs_hier **out, hs_err *err) {
    *out = NULL;
    uint32_t K = opts ? opts->mesh_group : 0;
    if (K == 1) return hs_fail(err, HS_ERR_INPUT, "--mesh-group must be 0 (off) or at least 2");
    hs_scene_stats ss;
    hs_scene_stats_get(s, &ss);
    if (ss.triangles > HS_HIER_MAX_PRIMS)
        return hs_fail(err, HS_ERR_LIMIT,
                       "scene expands to %llu world-space triangles; the limit is %u",
                       (unsigned long long)ss.triangles, HS_HIER_MAX_PRIMS);
    if (ss.node_visits > HS_HIER_MAX_PRIMS)
        return hs_fail(err, HS_ERR_LIMIT,
                       "scene expands to %llu node instances; the limit is %u",
                       (unsigned long long)ss.node_visits, HS_HIER_MAX_PRIMS);
    builder b;
    memset(&b, 0, sizeof b);
    /* One scene root becomes the hierarchy root; several get a common one. */
    uint32_t troot;
    hs_status st;
    if (s->nroots == 1) {
        /* Expand with a sentinel parent, then drop it: the root's node. */
        troot = tnew(&b, HS_NONE, HS_HNODE_SCENE, HS_NONE);
        st = troot == HS_NONE ? hs_fail(err, HS_ERR_NOMEM, "out of memory")
                              : expand(&b, s, K, troot, err);
        if (st == HS_OK && b.nt > 1) {
            /* Node 1 is the single root's node: make it the root. */
            troot = 1;
            b.t[1].parent = HS_NONE;
        }
    } else {
        troot = tnew(&b, HS_NONE, HS_HNODE_SCENE, HS_NONE);
        st = troot == HS_NONE ? hs_fail(err, HS_ERR_NOMEM, "out of memory")
                              : expand(&b, s, K, troot, err);
    }
    if (st == HS_OK) st = emit(&b, s, troot, out, err);
    hs_free(b.t);
    hs_free(b.in);
    return st;
}

void hs_hier_free(hs_hier *h) {
    if (!h) return;
    hs_free(h->tris);
    hs_free(h->nodes);
    hs_free(h);
}

/* ==== statistics and validation ======================================= */

hs_status hs_hier_stats_get(const hs_hier *h, hs_hier_stats *o, hs_err *err) {
    memset(o, 0, sizeof *o);
    o->nodes = h->nnodes;
    o->depth = h->depth_max;
    o->fanout_max = h->fanout_max;
    o->levels = h->depth_max + 1;
    o->level_nodes = hs_trycalloc(o->levels, sizeof(uint32_t));
    o->level_fanout_max = hs_trycalloc(o->levels, sizeof(uint32_t));
    o->level_fanout_mean = hs_trycalloc(o->levels, sizeof(double));
    if (!o->level_nodes || !o->level_fanout_max || !o->level_fanout_mean) {
        hs_hier_stats_free(o);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    }
    double sum = 0;
    for (uint32_t i = 0; i < h->nnodes; i++) {
        const hs_hnode *n = &h->nodes[i];
        uint32_t f = n->nchildren + n->ndirect, d = n->depth;
        if (n->ndirect) o->inner_with_prims++;
        sum += f;
        int k = 0;
        while (k + 1 < HS_HIER_HIST && (1u << (k + 1)) <= f) k++;
        o->fanout_hist[k]++;
        o->level_nodes[d]++;
        o->level_fanout_mean[d] += f;
        if (f > o->level_fanout_max[d]) o->level_fanout_max[d] = f;
    }
    o->fanout_mean = h->nnodes ? sum / h->nnodes : 0;
    for (uint32_t d = 0; d < o->levels; d++)
        if (o->level_nodes[d]) o->level_fanout_mean[d] /= o->level_nodes[d];
    return HS_OK;
}

void hs_hier_stats_free(hs_hier_stats *st) {
    hs_free(st->level_nodes);
    hs_free(st->level_fanout_max);
    hs_free(st->level_fanout_mean);
    st->level_nodes = st->level_fanout_max = NULL;
    st->level_fanout_mean = NULL;
}

static int box_contains(hs_aabb outer, hs_aabb inner) {
    return outer.lo.x <= inner.lo.x && outer.lo.y <= inner.lo.y &&
           outer.lo.z <= inner.lo.z && outer.hi.x >= inner.hi.x &&
           outer.hi.y >= inner.hi.y && outer.hi.z >= inner.hi.z;
}

hs_status hs_hier_validate(const hs_hier *h, hs_err *err) {
    if (!h->nnodes) return hs_fail(err, HS_ERR_INTERNAL, "hierarchy has no root");
    if (h->nodes[0].parent != HS_NONE || h->nodes[0].prim_first != 0 ||
        h->nodes[0].nprims != h->ntris)
        return hs_fail(err, HS_ERR_INTERNAL, "root does not cover all primitives");
    uint32_t fmax = 0;
    for (uint32_t i = 0; i < h->nnodes; i++) {
        const hs_hnode *n = &h->nodes[i];
        uint64_t sum = n->ndirect;
        if ((uint64_t)n->prim_first + n->nprims > h->ntris || n->ndirect > n->nprims)
            return hs_fail(err, HS_ERR_INTERNAL, "node %u primitive range out of bounds", i);
        if (n->nchildren && ((uint64_t)n->child_first + n->nchildren > h->nnodes ||
                             n->child_first <= i))
            return hs_fail(err, HS_ERR_INTERNAL, "node %u children out of range", i);
        uint32_t cursor = n->prim_first + n->ndirect;
        for (uint32_t c = 0; c < n->nchildren; c++) {
            const hs_hnode *k = &h->nodes[n->child_first + c];
            if (k->parent != i)
                return hs_fail(err, HS_ERR_INTERNAL, "node %u: child %u has parent %u", i,
                               n->child_first + c, k->parent);
            if (k->prim_first != cursor)
                return hs_fail(err, HS_ERR_INTERNAL, "node %u: child %u range not contiguous", i,
                               n->child_first + c);
            if (k->depth != (n->depth < 65535 ? n->depth + 1 : 65535))
                return hs_fail(err, HS_ERR_INTERNAL, "node %u: child depth wrong", i);
            if (!box_contains(n->box, k->box))
                return hs_fail(err, HS_ERR_INTERNAL, "node %u box misses child %u", i,
                               n->child_first + c);
            if (!k->nprims)
                return hs_fail(err, HS_ERR_INTERNAL, "node %u is empty", n->child_first + c);
            cursor += k->nprims;
            sum += k->nprims;
        }
        if (sum != n->nprims)
            return hs_fail(err, HS_ERR_INTERNAL, "node %u counts %u primitives, children sum to %llu",
                           i, n->nprims, (unsigned long long)sum);
        for (uint32_t p = 0; p < n->ndirect; p++) {
            hs_aabb tb = hs_tri_bounds(&h->tris[n->prim_first + p]);
            if (!box_contains(n->box, tb))
                return hs_fail(err, HS_ERR_INTERNAL, "node %u box misses triangle %u", i,
                               n->prim_first + p);
        }
        uint32_t f = n->nchildren + n->ndirect;
        if (f > fmax) fmax = f;
    }
    if (fmax != h->fanout_max)
        return hs_fail(err, HS_ERR_INTERNAL, "F_I is %u but the largest fanout is %u",
                       h->fanout_max, fmax);
    return HS_OK;
}
