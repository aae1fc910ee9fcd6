/* scenes/hier.c: building the input hierarchy from a scene, its statistics
 * and its validator. */
#include "hier.h"

#include <math.h>
#include <string.h>

/* Construction in three passes, with no per-instance state:
 *  1. count: a post-order walk of the scene DAG gives each reachable scene
 *     node the primitives, node visits and hierarchy nodes of its subtree
 *     (the same for every path that reaches it), so the output arrays are
 *     allocated once at their exact sizes;
 *  2. structure: the nodes are laid out breadth-first with h->nodes itself
 *     as the queue (a node's kind and src say what its children are);
 *     primitive ranges follow from the subtree counts;
 *  3. geometry: a depth-first walk keeps one world matrix per depth (not one
 *     per instance), writes the world-space triangles in primitive order
 *     and each node's box of its direct triangles; boxes are then united
 *     bottom-up.
 * Transient memory besides the output: 12 bytes per scene node in pass 1
 * (8 of them freed before the output is allocated), the other 4 in pass 2,
 * and a frame and a matrix per depth in pass 3. Every page touched costs a
 * fault, so bytes are time here too. */

/* Saturating add in 32 bits: a count above HS_HIER_MAX_PRIMS is refused,
 * and a saturated one is above it. */
static uint32_t sat32(uint64_t a) { return a > UINT32_MAX ? UINT32_MAX : (uint32_t)a; }

/* GROUP nodes made for a mesh instance of cnt triangles (pass 2 makes
 * them: chunks of the largest power s of K with s * K >= cnt). */
static uint64_t group_nodes(uint64_t cnt, uint32_t K) {
    if (K == 0 || cnt <= K) return 0;
    uint64_t s = 1;
    while (s * K < cnt) s *= K;
    uint64_t q = cnt / s, r = cnt % s;
    return q * (1 + group_nodes(s, K)) + (r ? 1 + group_nodes(r, K) : 0);
}

/* Pass 1 over everything reachable from the roots: for each scene node, as
 * one path reaches it, the world-space triangles (prims), scene nodes once
 * per path (visits, >= 1 once counted: it also marks the node done) and
 * hierarchy nodes made (kept, 0 if empty) of its subtree, saturating at
 * UINT32_MAX. Unreachable entries stay zero. */
static hs_status count_dag(const hs_scene *s, uint32_t K, uint32_t *prims, uint32_t *visits,
                           uint32_t *kept, hs_err *err) {
    uint64_t *mg = K ? hs_trymalloc(sizeof(uint64_t) * (s->nmeshes ? s->nmeshes : 1)) : NULL;
    size_t cap = 64, sp = 0;
    uint32_t *stk = hs_trymalloc(2 * cap * sizeof(uint32_t));
    hs_status st = HS_OK;
    if (!stk || (K && !mg)) {
        st = hs_fail(err, HS_ERR_NOMEM, "out of memory");
        goto out;
    }
    for (uint32_t i = 0; K && i < s->nmeshes; i++) mg[i] = group_nodes(s->meshes[i].ntris, K);
    for (uint32_t r = 0; r < s->nroots; r++) {
        if (visits[s->roots[r]]) continue;
        sp = 0;
        stk[sp++] = s->roots[r];
        stk[sp++] = 0;
        while (sp) {
            uint32_t v = stk[sp - 2], ci = stk[sp - 1];
            const hs_node *n = &s->nodes[v];
            if (ci < n->nchildren) {
                stk[sp - 1] = ci + 1;
                uint32_t k = n->children[ci];
                if (visits[k]) continue;
                if (sp + 2 > 2 * cap) {
                    uint32_t *p = hs_tryrealloc(stk, 4 * cap * sizeof(uint32_t));
                    if (!p) {
                        st = hs_fail(err, HS_ERR_NOMEM, "out of memory");
                        goto out;
                    }
                    stk = p;
                    cap *= 2;
                }
                stk[sp++] = k;
                stk[sp++] = 0;
                continue;
            }
            /* All children counted (the graph is acyclic: validated). */
            uint32_t mt = n->mesh != HS_NONE ? s->meshes[n->mesh].ntris : 0;
            uint64_t p = mt, vi = 1, ke = 0;
            for (uint32_t j = 0; j < n->nchildren; j++) {
                uint32_t k = n->children[j];
                p += prims[k];
                vi += visits[k];
                ke += kept[k];
            }
            if (p) ke += 1 + (mt ? 1 + (K ? mg[n->mesh] : 0) : 0);
            prims[v] = sat32(p);
            visits[v] = sat32(vi);
            kept[v] = sat32(ke);
            sp -= 2;
        }
    }
out:
    hs_free(mg);
    hs_free(stk);
    return st;
}

/* Pass 2: the nodes in breadth-first order. h->nodes holds nnodes zeroed
 * nodes; node 0 (the root) is filled in by the caller. Returns the number
 * of scene-graph nodes laid out (the common root of several roots is
 * none). */
static uint32_t lay_out(const hs_scene *s, uint32_t K, const uint32_t *prims, hs_hier *h) {
    hs_hnode *nd = h->nodes;
    uint32_t qt = 1, scene = h->nodes[0].src != HS_NONE;
    for (uint32_t oi = 0; oi < qt; oi++) {
        hs_hnode *o = &nd[oi];
        o->child_first = qt;
        uint32_t cursor = o->prim_first;
        uint32_t depth = o->depth < 65535 ? o->depth + 1u : 65535u;
#define HS_HIER_CHILD(KIND, SRC, NPRIMS)                          \
    do {                                                          \
        HS_CHECK(qt < h->nnodes); /* pass 1 counted every node */ \
        hs_hnode *c_ = &nd[qt++];                                 \
        c_->kind = (KIND);                                        \
        c_->src = (SRC);                                          \
        c_->nprims = (NPRIMS);                                    \
        c_->prim_first = cursor;                                  \
        c_->parent = oi;                                          \
        c_->depth = (uint16_t)depth;                              \
        cursor += c_->nprims;                                     \
        o->nchildren++;                                           \
    } while (0)
        if (o->kind == HS_HNODE_SCENE) {
            const uint32_t *ch;
            uint32_t nch;
            if (o->src == HS_NONE) { /* the common root of several roots */
                ch = s->roots;
                nch = s->nroots;
            } else {
                const hs_node *sn = &s->nodes[o->src];
                if (sn->mesh != HS_NONE && s->meshes[sn->mesh].ntris)
                    HS_HIER_CHILD(HS_HNODE_MESH, sn->mesh, s->meshes[sn->mesh].ntris);
                ch = sn->children;
                nch = sn->nchildren;
            }
            for (uint32_t j = 0; j < nch; j++)
                if (prims[ch[j]]) {
                    HS_HIER_CHILD(HS_HNODE_SCENE, ch[j], prims[ch[j]]);
                    scene++;
                }
        } else {
            /* A mesh instance or a group of cnt of its triangles: direct,
             * or split into groups of at most K children (pass 1 counted
             * them with group_nodes). */
            uint32_t cnt = o->nprims;
            if (K == 0 || cnt <= K) {
                o->ndirect = cnt;
                cursor += cnt;
            } else {
                uint64_t sz = 1;
                while (sz * K < cnt) sz *= K;
                for (uint64_t off = 0; off < cnt; off += sz)
                    HS_HIER_CHILD(HS_HNODE_GROUP, o->src,
                                  (uint32_t)(cnt - off < sz ? cnt - off : sz));
            }
        }
#undef HS_HIER_CHILD
        if (o->depth > h->depth_max) h->depth_max = o->depth;
        uint32_t f = o->nchildren + o->ndirect;
        if (f > h->fanout_max) h->fanout_max = f;
    }
    HS_CHECK(qt == h->nnodes);
    return scene;
}

/* Pass 3: world-space triangles and the boxes of direct triangles, depth
 * first with one world matrix per depth. */
typedef struct gframe {
    uint32_t node, next; /* node, its next child to visit */
    uint32_t mat;        /* depth whose matrix is this node's world matrix */
    uint32_t meshbase;   /* MESH/GROUP: prim_first of the instance node */
} gframe;

static hs_status fill(const hs_scene *s, hs_hier *h, const uint32_t *mmap, hs_err *err) {
    size_t cap = 64, sp = 0;
    gframe *fr = hs_trymalloc(cap * sizeof *fr);
    double(*mats)[16] = hs_trymalloc(cap * sizeof *mats);
    hs_status st = HS_OK;
    if (!fr || !mats) {
        st = hs_fail(err, HS_ERR_NOMEM, "out of memory");
        goto out;
    }
    double id[16];
    hs_mat_identity(id);
    uint32_t enter = 0; /* node to enter, or HS_NONE */
    for (;;) {
        if (enter != HS_NONE) {
            if (sp == cap) {
                gframe *p = hs_tryrealloc(fr, 2 * cap * sizeof *fr);
                if (p) fr = p;
                double(*q)[16] = p ? hs_tryrealloc(mats, 2 * cap * sizeof *mats) : NULL;
                if (!q) {
                    st = hs_fail(err, HS_ERR_NOMEM, "out of memory");
                    goto out;
                }
                mats = q;
                cap *= 2;
            }
            hs_hnode *o = &h->nodes[enter];
            gframe *f = &fr[sp], *up = sp ? &fr[sp - 1] : NULL;
            f->node = enter;
            f->next = 0;
            if (o->kind == HS_HNODE_SCENE) {
                f->mat = (uint32_t)sp;
                if (o->src == HS_NONE)
                    memcpy(mats[sp], id, sizeof id);
                else
                    hs_mat_mul(up ? mats[up->mat] : id, s->nodes[o->src].m, mats[sp]);
                f->meshbase = 0;
            } else {
                f->mat = up->mat;
                f->meshbase = o->kind == HS_HNODE_MESH ? o->prim_first : up->meshbase;
                if (o->kind == HS_HNODE_MESH && mmap) { /* the instance table */
                    hs_hinst *in = &h->inst[h->ninst++];
                    memcpy(in->m, mats[f->mat], sizeof in->m);
                    in->mesh = mmap[o->src];
                    in->node = enter;
                }
            }
            hs_aabb box = hs_aabb_empty();
            if (o->ndirect) {
                const double *w4 = mats[f->mat];
                const hs_mesh *m = &s->meshes[o->src];
                uint32_t lo = o->prim_first - f->meshbase;
                for (uint32_t k = 0; k < o->ndirect; k++) {
                    hs_tri *tri = &h->tris[o->prim_first + k];
                    const uint32_t *ix = &m->idx[3 * ((size_t)lo + k)];
                    for (int v = 0; v < 3; v++) {
                        const float *p = &m->pos[3 * (size_t)ix[v]];
                        double pd[3] = {p[0], p[1], p[2]}, w[3];
                        hs_mat_apply(w4, pd, w);
                        hs_vec3 q = {(float)w[0], (float)w[1], (float)w[2]};
                        if (!isfinite(q.x) || !isfinite(q.y) || !isfinite(q.z)) {
                            st = hs_fail(err, HS_ERR_INPUT,
                                         "mesh %u triangle %u: world-space vertex "
                                         "(%g, %g, %g) is not representable as float",
                                         o->src, lo + k, w[0], w[1], w[2]);
                            goto out;
                        }
                        tri->v[v] = q;
                        box = hs_aabb_add(box, q);
                    }
                    if (hs_tri_degenerate(tri)) h->degenerate++;
                }
            }
            o->box = box;
            sp++;
        }
        if (!sp) break;
        gframe *f = &fr[sp - 1];
        const hs_hnode *o = &h->nodes[f->node];
        if (f->next < o->nchildren) {
            enter = o->child_first + f->next++;
        } else {
            enter = HS_NONE;
            sp--;
        }
    }
out:
    hs_free(fr);
    hs_free(mats);
    return st;
}

/* The instance table's storage (filled by fill): one instance per MESH
 * node, the distinct meshes reached in scene order with their local
 * triangles and bounds. *mmap (scene mesh -> distinct mesh, caller frees)
 * is left NULL when opts ask for no table. */
static hs_status inst_new(const hs_scene *s, hs_hier *h, uint32_t **mmap, hs_err *err) {
    uint32_t ninst = 0;
    *mmap = hs_trymalloc(sizeof(uint32_t) * (s->nmeshes ? s->nmeshes : 1));
    if (!*mmap) return hs_fail(err, HS_ERR_NOMEM, "out of memory (instance table)");
    for (uint32_t i = 0; i < s->nmeshes; i++) (*mmap)[i] = HS_NONE;
    for (uint32_t i = 0; i < h->nnodes; i++)
        if (h->nodes[i].kind == HS_HNODE_MESH) {
            ninst++;
            (*mmap)[h->nodes[i].src] = 0;
        }
    uint32_t nm = 0;
    uint64_t nt = 0;
    for (uint32_t i = 0; i < s->nmeshes; i++)
        if ((*mmap)[i] != HS_NONE) {
            (*mmap)[i] = nm++;
            nt += s->meshes[i].ntris;
        }
    if (nt > HS_HIER_MAX_PRIMS)
        return hs_fail(err, HS_ERR_LIMIT, "%llu distinct mesh triangles; the limit is %u",
                       (unsigned long long)nt, HS_HIER_MAX_PRIMS);
    h->inst = hs_trymalloc(sizeof *h->inst * (ninst ? ninst : 1));
    h->mesh_first = hs_trymalloc(sizeof *h->mesh_first * (nm + 1));
    h->mesh_src = hs_trymalloc(sizeof *h->mesh_src * (nm ? nm : 1));
    h->mesh_box = hs_trymalloc(sizeof *h->mesh_box * (nm ? nm : 1));
    h->ltris = hs_trymalloc(sizeof *h->ltris * (nt ? nt : 1));
    if (!h->inst || !h->mesh_first || !h->mesh_src || !h->mesh_box || !h->ltris)
        return hs_fail(err, HS_ERR_NOMEM,
                       "out of memory (instance table: %u instances, %llu "
                       "distinct triangles)",
                       ninst, (unsigned long long)nt);
    h->nmeshes = nm;
    uint32_t off = 0;
    for (uint32_t i = 0; i < s->nmeshes; i++) {
        uint32_t d = (*mmap)[i];
        if (d == HS_NONE) continue;
        const hs_mesh *m = &s->meshes[i];
        h->mesh_first[d] = off;
        h->mesh_src[d] = i;
        hs_aabb box = hs_aabb_empty();
        for (uint32_t k = 0; k < m->ntris; k++) {
            hs_tri *t = &h->ltris[off + k];
            for (int v = 0; v < 3; v++) {
                const float *p = &m->pos[3 * (size_t)m->idx[3 * (size_t)k + v]];
                t->v[v] = (hs_vec3){p[0], p[1], p[2]};
                box = hs_aabb_add(box, t->v[v]);
            }
        }
        h->mesh_box[d] = box;
        off += m->ntris;
    }
    h->mesh_first[nm] = off;
    return HS_OK;
}

/* Validates the mesh grouping K and counts the DAG (count_dag) into three
 * new arrays of one entry per scene node (the caller frees them, also on
 * failure; they are NULL or zeroed when the count did not run). */
static hs_status counts_new(const hs_scene *s, uint32_t K, uint32_t **prims, uint32_t **visits,
                            uint32_t **kept, hs_err *err) {
    *prims = *visits = *kept = NULL;
    if (K == 1) return hs_fail(err, HS_ERR_INPUT, "--mesh-group must be 0 (off) or at least 2");
    size_t nn = s->nnodes ? s->nnodes : 1;
    *prims = hs_trycalloc(nn, sizeof(uint32_t));
    *visits = hs_trycalloc(nn, sizeof(uint32_t));
    *kept = hs_trycalloc(nn, sizeof(uint32_t));
    if (!*prims || !*visits || !*kept)
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (%u scene nodes)", s->nnodes);
    return count_dag(s, K, *prims, *visits, *kept, err);
}

hs_status hs_hier_size_get(const hs_scene *s, const hs_hier_opts *opts, hs_hier_size *out,
                           hs_err *err) {
    memset(out, 0, sizeof *out);
    uint32_t K = opts ? opts->mesh_group : 0;
    uint32_t *prims, *visits, *kept;
    hs_status st = counts_new(s, K, &prims, &visits, &kept, err);
    uint64_t tris = 0, nkept = 1;
    for (uint32_t r = 0; st == HS_OK && r < s->nroots; r++) {
        tris += prims[s->roots[r]];
        nkept += kept[s->roots[r]];
    }
    if (st == HS_OK && s->nroots == 1) nkept = prims[s->roots[0]] ? kept[s->roots[0]] : 1;
    if (st == HS_OK) {
        out->tris = tris;
        out->nodes = nkept;
        out->bytes = tris * sizeof(hs_tri) + nkept * sizeof(hs_hnode);
    }
    hs_free(prims);
    hs_free(visits);
    hs_free(kept);
    return st;
}

hs_status hs_hier_from_scene(const hs_scene *s, const hs_hier_opts *opts, hs_hier **out,
                             hs_err *err) {
    *out = NULL;
    uint32_t K = opts ? opts->mesh_group : 0;
    uint32_t *prims, *visits, *kept;
    hs_status st = counts_new(s, K, &prims, &visits, &kept, err);
    /* Totals over the roots: one root is the hierarchy's root (kept even if
     * empty), several get a common one (src HS_NONE). */
    uint64_t tris = 0, nvisits = 0, nkept = 1;
    for (uint32_t r = 0; st == HS_OK && r < s->nroots; r++) {
        tris += prims[s->roots[r]];
        nvisits += visits[s->roots[r]];
        nkept += kept[s->roots[r]];
    }
    if (st == HS_OK && s->nroots == 1) nkept = prims[s->roots[0]] ? kept[s->roots[0]] : 1;
    hs_free(visits);
    hs_free(kept);
    if (st == HS_OK && (tris > HS_HIER_MAX_PRIMS || nvisits > HS_HIER_MAX_PRIMS)) {
        /* The exact (64-bit) counts for the message. */
        hs_scene_stats ss;
        hs_scene_stats_get(s, &ss);
        if (ss.triangles > HS_HIER_MAX_PRIMS)
            st = hs_fail(err, HS_ERR_LIMIT,
                         "scene expands to %llu world-space triangles; the limit is %u",
                         (unsigned long long)ss.triangles, HS_HIER_MAX_PRIMS);
        else
            st = hs_fail(err, HS_ERR_LIMIT, "scene expands to %llu node instances; the limit is %u",
                         (unsigned long long)ss.node_visits, HS_HIER_MAX_PRIMS);
    } else if (st == HS_OK && nkept > HS_HIER_MAX_PRIMS) {
        st = hs_fail(err, HS_ERR_LIMIT, "scene expands to more than %u hierarchy nodes",
                     HS_HIER_MAX_PRIMS);
    }
    hs_hier *h = NULL;
    if (st == HS_OK) {
        h = hs_trycalloc(1, sizeof *h);
        if (h) {
            h->ntris = (uint32_t)tris;
            h->nnodes = (uint32_t)nkept;
            h->nodes = hs_trycalloc(h->nnodes, sizeof(hs_hnode));
            h->tris = hs_trymalloc((size_t)h->ntris * sizeof(hs_tri));
        }
        if (!h || !h->nodes || !h->tris)
            st = hs_fail(err, HS_ERR_NOMEM, "out of memory (%llu triangles, %llu nodes)",
                         (unsigned long long)tris, (unsigned long long)nkept);
    }
    if (st == HS_OK) {
        hs_hnode *root = &h->nodes[0];
        root->kind = HS_HNODE_SCENE;
        root->src = s->nroots == 1 ? s->roots[0] : HS_NONE;
        root->nprims = h->ntris;
        root->parent = HS_NONE;
        /* Every scene node reached along a path is kept or pruned. */
        h->pruned_empty = (uint32_t)(nvisits - lay_out(s, K, prims, h));
    }
    hs_free(prims);
    uint32_t *mmap = NULL;
    if (st == HS_OK) st = inst_new(s, h, &mmap, err);
    if (st == HS_OK) st = fill(s, h, mmap, err);
    hs_free(mmap);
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

void hs_hier_free(hs_hier *h) {
    if (!h) return;
    hs_free(h->tris);
    hs_free(h->nodes);
    hs_free(h->inst);
    hs_free(h->mesh_first);
    hs_free(h->mesh_src);
    hs_free(h->mesh_box);
    hs_free(h->ltris);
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
    return outer.lo.x <= inner.lo.x && outer.lo.y <= inner.lo.y && outer.lo.z <= inner.lo.z &&
           outer.hi.x >= inner.hi.x && outer.hi.y >= inner.hi.y && outer.hi.z >= inner.hi.z;
}

static int same_vec(hs_vec3 a, hs_vec3 b) {
    return memcmp(&a.x, &b.x, sizeof(float)) == 0 && memcmp(&a.y, &b.y, sizeof(float)) == 0 &&
           memcmp(&a.z, &b.z, sizeof(float)) == 0;
}

/* The instance table (hier.h): called when h->inst is set. */
static hs_status validate_inst(const hs_hier *h, hs_err *err) {
    if (!h->mesh_first || !h->mesh_box || !h->mesh_src || (h->mesh_first[h->nmeshes] && !h->ltris))
        return hs_fail(err, HS_ERR_INTERNAL, "instance table without its meshes");
    if (h->mesh_first[0] != 0)
        return hs_fail(err, HS_ERR_INTERNAL, "instance table: mesh 0 starts at %u",
                       h->mesh_first[0]);
    for (uint32_t d = 0; d < h->nmeshes; d++) {
        if (h->mesh_first[d + 1] < h->mesh_first[d])
            return hs_fail(err, HS_ERR_INTERNAL, "instance table: mesh %u offsets decrease", d);
        hs_aabb b = hs_aabb_empty();
        for (uint32_t k = h->mesh_first[d]; k < h->mesh_first[d + 1]; k++)
            b = hs_aabb_union(b, hs_tri_bounds(&h->ltris[k]));
        const hs_aabb *m = &h->mesh_box[d];
        if (b.lo.x != m->lo.x || b.lo.y != m->lo.y || b.lo.z != m->lo.z || b.hi.x != m->hi.x ||
            b.hi.y != m->hi.y || b.hi.z != m->hi.z)
            return hs_fail(err, HS_ERR_INTERNAL, "instance table: mesh %u local bounds wrong", d);
    }
    uint32_t nmesh = 0;
    for (uint32_t i = 0; i < h->nnodes; i++) nmesh += h->nodes[i].kind == HS_HNODE_MESH;
    if (nmesh != h->ninst)
        return hs_fail(err, HS_ERR_INTERNAL, "instance table: %u instances for %u MESH nodes",
                       h->ninst, nmesh);
    uint32_t next = 0;
    for (uint32_t i = 0; i < h->ninst; i++) {
        const hs_hinst *in = &h->inst[i];
        if (in->node >= h->nnodes || h->nodes[in->node].kind != HS_HNODE_MESH)
            return hs_fail(err, HS_ERR_INTERNAL, "instance %u: node %u is not a MESH node", i,
                           in->node);
        const hs_hnode *nd = &h->nodes[in->node];
        if (in->mesh >= h->nmeshes)
            return hs_fail(err, HS_ERR_INTERNAL, "instance %u: mesh %u out of range", i, in->mesh);
        uint32_t lo = h->mesh_first[in->mesh], cnt = h->mesh_first[in->mesh + 1] - lo;
        if (cnt != nd->nprims)
            return hs_fail(err, HS_ERR_INTERNAL, "instance %u: %u triangles, its mesh has %u", i,
                           nd->nprims, cnt);
        if (nd->prim_first < next || (i && nd->prim_first == next && !cnt))
            return hs_fail(err, HS_ERR_INTERNAL, "instance %u is out of primitive order", i);
        next = nd->prim_first + nd->nprims;
        for (uint32_t t = 0; t < cnt; t++)
            for (int v = 0; v < 3; v++) {
                const hs_vec3 l = h->ltris[lo + t].v[v];
                double p[3] = {l.x, l.y, l.z}, w[3];
                hs_mat_apply(in->m, p, w);
                hs_vec3 q = {(float)w[0], (float)w[1], (float)w[2]};
                if (!same_vec(q, h->tris[nd->prim_first + t].v[v]))
                    return hs_fail(err, HS_ERR_INTERNAL,
                                   "instance %u: world triangle %u is not its local triangle %u "
                                   "transformed",
                                   i, nd->prim_first + t, t);
            }
    }
    return HS_OK;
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
        if (n->nchildren &&
            ((uint64_t)n->child_first + n->nchildren > h->nnodes || n->child_first <= i))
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
            return hs_fail(err, HS_ERR_INTERNAL,
                           "node %u counts %u primitives, children sum to %llu", i, n->nprims,
                           (unsigned long long)sum);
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
    if (h->inst) return validate_inst(h, err);
    if (h->ninst || h->nmeshes)
        return hs_fail(err, HS_ERR_INTERNAL, "instance counts without an instance table");
    return HS_OK;
}
