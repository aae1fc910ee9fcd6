/* proofs_check/claim_assumptions.c: assumptions 1 and 2 of Observation 1
 * measured (claim_assumptions.h). */
#include "claim_assumptions.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/metrics.h"
#include "proofs_check/claim_fit.h"
#include "scenes/progress.h"

const char *hs_a1_reading_name(hs_a1_reading r) { return r == HS_A1_FANOUT ? "fanout" : "binary"; }

void hs_claim_assumptions_opts_default(hs_claim_assumptions_opts *o) {
    memset(o, 0, sizeof *o);
    o->builder = hs_accel_builder_find(NULL, "hier-scan");
    if (o->builder) hs_accel_params_default(o->builder, &o->accel);
    o->full = hs_accel_builder_find(NULL, "sort");
    o->sub = o->full;
    o->Q = HS_CLAIM_Q_DEFAULT;
    o->a2_tolerance = HS_CLAIM_A2_TOL_DEFAULT;
    o->reading = HS_A1_BINARY;
    o->samples = 1000;
}

/* b, when it is of structure st; else st's full SAH reference (k-d: sort,
 * BVH: bvh-sweep), so that q' and Q compare trees of one structure. */
static const hs_accel_builder *same_structure(const hs_accel_builder *b, const char *st) {
    if (b && !strcmp(b->structure, st)) return b;
    return hs_accel_builder_find(st, !strcmp(st, "bvh") ? "bvh-sweep" : "sort");
}

/* ==== the cut walk ====================================================== */

/* The builder's rule for an element in a region (builders/kd_cut.h
 * belongs()): on every axis it reaches into the region's interior, or it
 * is flat there and lies in the region's closed extent. */
static int reaches(const hs_aabb *b, const hs_aabb *v) {
    for (int k = 0; k < 3; k++) {
        float lo = hs_vget(b->lo, k), hi = hs_vget(b->hi, k);
        float vl = hs_vget(v->lo, k), vh = hs_vget(v->hi, k);
        if (lo == hi ? (lo < vl || lo > vh) : !(lo < vh && hi > vl)) return 0;
    }
    return 1;
}

static hs_aabb elem_box(const hs_hier *h, hs_href e) {
    if (hs_href_is_prim(e)) return hs_tri_bounds(&h->tris[hs_href_index(e)]);
    return h->nodes[e].box;
}

typedef struct ubuf {
    hs_href *p;
    size_t n, cap;
} ubuf;

static int ub_reserve(ubuf *b, size_t need) {
    if (need <= b->cap) return 1;
    size_t nc = b->cap ? b->cap : 1024;
    while (nc < need) nc *= 2;
    hs_href *np = hs_tryrealloc(b->p, nc * sizeof *np);
    if (!np) return 0;
    b->p = np;
    b->cap = nc;
    return 1;
}

typedef struct entry {
    hs_accel_node node;
    size_t off, len; /* the parent's cut in the buffer */
    char path[80];
} entry;

typedef struct walker {
    const hs_claim_assumptions_opts *o;
    const hs_hier *h;
    const hs_scene *s;
    const hs_accel *a;
    const hs_accel_builder *sub; /* the SAH builder over collections */
    size_t amin;
    /* pass 2 */
    int evaluate;
    uint64_t stride, seen;
    hs_claim_assumptions *x;
    double q2_sum, x_sum, cut_sum;
    hs_prog *pr; /* the meter (scenes/progress.h) */
} walker;

/* Refines the cut cut[0 .. *len) in place (room for growth is reserved by
 * the caller's buffer) for region v: FIFO, smallest node index first,
 * while fewer than amin elements. */
static int refine(walker *w, ubuf *b, size_t off, size_t *len, const hs_aabb *v) {
    const hs_hier *h = w->h;
    while (*len < w->amin) {
        size_t best = SIZE_MAX;
        for (size_t i = 0; i < *len; i++) {
            hs_href e = b->p[off + i];
            if (!hs_href_is_prim(e) && (best == SIZE_MAX || e < b->p[off + best])) best = i;
        }
        if (best == SIZE_MAX) break;
        const hs_hnode *nd = &h->nodes[b->p[off + best]];
        b->p[off + best] = b->p[off + *len - 1];
        (*len)--;
        if (!ub_reserve(b, off + *len + nd->nchildren + nd->ndirect)) return 0;
        for (uint32_t c = 0; c < nd->nchildren; c++) {
            hs_href e = nd->child_first + c;
            hs_aabb bb = h->nodes[e].box;
            if (reaches(&bb, v)) b->p[off + (*len)++] = e;
        }
        for (uint32_t j = 0; j < nd->ndirect; j++) {
            hs_href e = hs_href_prim(nd->prim_first + j);
            hs_aabb bb = elem_box(h, e);
            if (reaches(&bb, v)) b->p[off + (*len)++] = e;
        }
    }
    return 1;
}

/* Name of hierarchy node i: its scene node's or mesh's name, else "#i". */
static void node_name(const hs_hier *h, const hs_scene *s, uint32_t i, char *out, size_t cap) {
    const hs_hnode *nd = &h->nodes[i];
    const char *nm = NULL;
    if (s) {
        if (nd->kind == HS_HNODE_SCENE && nd->src < s->nnodes)
            nm = s->nodes[nd->src].name;
        else if (nd->kind != HS_HNODE_SCENE && nd->src < s->nmeshes)
            nm = s->meshes[nd->src].name;
    }
    if (nm && *nm)
        snprintf(out, cap, "%s%s", nm, nd->kind == HS_HNODE_GROUP ? "(group)" : "");
    else
        snprintf(out, cap, "#%u", i);
}

/* "/a/b/c" from the root to node i (the root's own name left out when the
 * path is long), truncated at the front. */
static void node_path(const hs_hier *h, const hs_scene *s, uint32_t i, char *out, size_t cap) {
    uint32_t chain[64];
    unsigned m = 0;
    for (uint32_t k = i; k != HS_NONE && m < 64; k = h->nodes[k].parent) chain[m++] = k;
    out[0] = 0;
    size_t len = 0;
    for (unsigned j = m; j-- > 0;) {
        char nm[64];
        node_name(h, s, chain[j], nm, sizeof nm);
        int wr = snprintf(out + len, cap - len, "/%s", nm);
        if (wr < 0 || (size_t)wr >= cap - len) break;
        len += (size_t)wr;
    }
    if (!len) snprintf(out, cap, "/");
}

/* The deepest hierarchy node above (or equal to) every node of the cut. */
static uint32_t common_ancestor(const hs_hier *h, const hs_href *cut, size_t len) {
    uint32_t anc = HS_NONE;
    for (size_t i = 0; i < len; i++) {
        uint32_t k;
        if (hs_href_is_prim(cut[i])) {
            /* a direct primitive's node: the deepest node whose range holds it
             * and which holds it directly is found from the root down */
            uint32_t p = hs_href_index(cut[i]), nd = 0;
            for (;;) {
                const hs_hnode *hn = &h->nodes[nd];
                if (p < hn->prim_first + hn->ndirect) break;
                uint32_t next = HS_NONE;
                for (uint32_t c = 0; c < hn->nchildren; c++) {
                    const hs_hnode *cn = &h->nodes[hn->child_first + c];
                    if (p >= cn->prim_first && p < cn->prim_first + cn->nprims) {
                        next = hn->child_first + c;
                        break;
                    }
                }
                if (next == HS_NONE) break;
                nd = next;
            }
            k = nd;
        } else {
            k = cut[i];
        }
        if (anc == HS_NONE) {
            anc = k;
            continue;
        }
        /* lift both to the same depth, then together */
        uint32_t u = anc, v = k;
        while (h->nodes[u].depth > h->nodes[v].depth) u = h->nodes[u].parent;
        while (h->nodes[v].depth > h->nodes[u].depth) v = h->nodes[v].parent;
        while (u != v) {
            u = h->nodes[u].parent;
            v = h->nodes[v].parent;
        }
        anc = u;
    }
    return anc == HS_NONE ? 0 : anc;
}

/* q of an SAH tree over the collection's boxes clipped to v. */
static hs_status collection_q(walker *w, const hs_href *cut, size_t len, const hs_aabb *v,
                              double *q, int *leaf, hs_err *err) {
    const hs_hier *h = w->h;
    hs_hier *sub = hs_trycalloc(1, sizeof *sub);
    if (!sub) return hs_fail(err, HS_ERR_NOMEM, "out of memory (collection)");
    sub->tris = hs_trymalloc(len * sizeof *sub->tris);
    sub->nodes = hs_trycalloc(1, sizeof *sub->nodes);
    if (!sub->tris || !sub->nodes) {
        hs_hier_free(sub);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (collection)");
    }
    hs_aabb all = {{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
    for (size_t i = 0; i < len; i++) {
        hs_aabb b = elem_box(h, cut[i]);
        b.lo = hs_vmax(b.lo, v->lo);
        b.hi = hs_vmin(b.hi, v->hi);
        b.hi = hs_vmax(b.hi, b.lo); /* a flat element on a face stays flat */
        hs_tri *t = &sub->tris[i];
        t->v[0] = b.lo;
        t->v[1] = b.hi;
        t->v[2] = (hs_vec3){b.hi.x, b.lo.y, b.lo.z};
        all.lo = hs_vmin(all.lo, b.lo);
        all.hi = hs_vmax(all.hi, b.hi);
    }
    sub->ntris = (uint32_t)len;
    sub->nnodes = 1;
    sub->fanout_max = (uint32_t)len;
    sub->bounds = all;
    hs_hnode *root = &sub->nodes[0];
    root->box = all;
    root->nprims = (uint32_t)len;
    root->ndirect = (uint32_t)len;
    root->parent = HS_NONE;
    hs_accel_params p;
    hs_accel_params_default(w->sub, &p);
    p.sah = w->o->accel.sah;
    p.lazy = 0;
    hs_accel *t = NULL;
    hs_status st = hs_accel_build(w->sub, sub, &p, NULL, &t, err);
    if (st == HS_OK) {
        hs_kd_cost c;
        st = hs_metrics_cost(t, &p.sah, &c, err);
        if (st == HS_OK) {
            *q = hs_quality(c.c_sam, p.sah.k_i, (double)len, 2.0);
            /* no better than one leaf over the x elements */
            *leaf = c.c_sam / p.sah.k_i >= (double)len * (1 - 1e-9);
        }
    }
    hs_accel_free(t);
    hs_hier_free(sub);
    return st;
}

static void note_worst(walker *w, double q, const hs_href *cut, size_t len, uint32_t nnode,
                       const entry *e) {
    hs_claim_assumptions *x = w->x;
    unsigned pos = x->nworst;
    while (pos > 0 && x->worst[pos - 1].q < q) pos--;
    if (pos >= HS_CLAIM_WORST) return;
    unsigned last = x->nworst < HS_CLAIM_WORST ? x->nworst : HS_CLAIM_WORST - 1;
    for (unsigned k = last; k > pos; k--) x->worst[k] = x->worst[k - 1];
    if (x->nworst < HS_CLAIM_WORST) x->nworst++;
    hs_claim_offender *of = &x->worst[pos];
    memset(of, 0, sizeof *of);
    of->q = q;
    of->x = (uint32_t)len;
    of->nnode = nnode;
    of->depth = e->node.depth;
    snprintf(of->kd_path, sizeof of->kd_path, "%s", e->path);
    node_path(w->h, w->s, common_ancestor(w->h, cut, len), of->hier_path, sizeof of->hier_path);
}

/* One walk over the structure; pass 1 counts, pass 2 evaluates. */
static hs_status walk(walker *w, hs_err *err) {
    ubuf b = {0};
    size_t cap = 256, top = 0;
    entry *stack = hs_trymalloc(cap * sizeof *stack);
    hs_status st = HS_OK;
    if (!stack || !ub_reserve(&b, 1)) {
        hs_free(stack);
        hs_free(b.p);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (cut walk)");
    }
    b.p[0] = 0; /* the hierarchy root */
    b.n = 1;
    stack[0].node = hs_accel_root(w->a);
    stack[0].off = 0;
    stack[0].len = 1;
    snprintf(stack[0].path, sizeof stack[0].path, "root");
    top = 1;
    while (top && st == HS_OK) {
        entry e = stack[--top];
        b.n = e.off + e.len; /* everything above belongs to finished subtrees */
        hs_accel_node_info info;
        st = hs_accel_node_get(w->a, &e.node, &info, err);
        if (st != HS_OK) break;
        if (info.kind == HS_ACCEL_UNBUILT) continue;
        size_t off = b.n, len = 0;
        if (!ub_reserve(&b, off + e.len)) {
            st = hs_fail(err, HS_ERR_NOMEM, "out of memory (cut walk)");
            break;
        }
        for (size_t i = 0; i < e.len; i++) {
            hs_href el = b.p[e.off + i];
            hs_aabb bb = elem_box(w->h, el);
            if (reaches(&bb, &e.node.bounds)) b.p[off + len++] = el;
        }
        if (!refine(w, &b, off, &len, &e.node.bounds)) {
            st = hs_fail(err, HS_ERR_NOMEM, "out of memory (cut walk)");
            break;
        }
        b.n = off + len;
        uint32_t nnode = 0;
        for (size_t i = 0; i < len; i++) nnode += !hs_href_is_prim(b.p[off + i]);
        if (w->evaluate) {
            w->x->out_nodes++;
            w->cut_sum += (double)len;
            if (len > w->x->cut_max) w->x->cut_max = (uint32_t)len;
        }
        if (nnode && len >= 2) {
            if (!w->evaluate) {
                w->x->collections++;
            } else if (w->seen++ % w->stride == 0) {
                double q = NAN;
                int leaf = 0;
                st = collection_q(w, b.p + off, len, &e.node.bounds, &q, &leaf, err);
                if (st != HS_OK) break;
                hs_claim_assumptions *x = w->x;
                x->evaluated++;
                x->one_leaf += (uint64_t)leaf;
                if (!(q <= x->Q)) x->over++;
                if (q > x->q2_max || x->evaluated == 1) x->q2_max = q;
                if (q < x->q2_min || x->evaluated == 1) x->q2_min = q;
                w->q2_sum += q;
                w->x_sum += (double)len;
                if (len > x->x_max) x->x_max = (uint32_t)len;
                note_worst(w, q, b.p + off, len, nnode, &e);
                if (x->evaluated % 64 == 0) hs_prog_set(w->pr, x->evaluated);
            }
        }
        if (info.kind != HS_ACCEL_INNER) continue;
        if (top + info.nchildren > cap) {
            size_t nc = 2 * cap + info.nchildren;
            entry *ns = hs_tryrealloc(stack, nc * sizeof *stack);
            if (!ns) {
                st = hs_fail(err, HS_ERR_NOMEM, "out of memory (cut walk)");
                break;
            }
            stack = ns;
            cap = nc;
        }
        for (uint32_t c = info.nchildren; c-- > 0;) {
            entry *ce = &stack[top++];
            ce->node = info.child[c];
            ce->off = off;
            ce->len = len;
            size_t pl = strlen(e.path);
            if (pl + 2 < sizeof ce->path) {
                memcpy(ce->path, e.path, pl);
                if (e.node.depth == 0) ce->path[pl++] = '.';
                ce->path[pl] = (char)('0' + (c < 10 ? c : 9));
                ce->path[pl + 1] = 0;
            } else {
                snprintf(ce->path, sizeof ce->path, "%s", e.path);
            }
        }
    }
    hs_free(stack);
    hs_free(b.p);
    return st;
}

/* ==== the check ========================================================= */

#define TRY(e)                              \
    do {                                    \
        if ((st = (e)) != HS_OK) return st; \
    } while (0)

hs_status hs_claim_assumptions_figures(const hs_claim_assumptions *x, hs_check_result *r,
                                       hs_err *err) {
    hs_status st = HS_OK;
    TRY(hs_check_add_str(r, "builder", x->builder, err));
    TRY(hs_check_add_str(r, "full_builder", x->full_builder, err));
    TRY(hs_check_add_str(r, "sub_builder", x->sub_builder, err));
    TRY(hs_check_add_int(r, "n", (int64_t)x->hier.n, "triangles", err));
    TRY(hs_check_add_int(r, "f_i", (int64_t)x->fi, NULL, err));
    TRY(hs_check_add_int(r, "a", (int64_t)x->a, NULL, err));
    TRY(hs_check_add_num(r, "q_full", x->q_full, NULL, err));
    TRY(hs_check_add_num(r, "big_q", x->Q, NULL, err));
    TRY(hs_check_add_bool(r, "big_q_given", x->Q_given, err));
    TRY(hs_check_add_num(r, "q_prime", x->q_prime, NULL, err));
    TRY(hs_check_add_str(r, "a1_reading", hs_a1_reading_name(x->reading), err));
    TRY(hs_check_add_num(r, "hier_c_sam", x->hier.c_sam / x->hier.sah.k_i, "primitive tests", err));
    TRY(hs_check_add_num(r, "q_i", x->q_i, NULL, err));
    TRY(hs_check_add_num(r, "q_i_binary", x->hier.q_binary, NULL, err));
    TRY(hs_check_add_num(r, "q_i_fanout", x->hier.q, NULL, err));
    TRY(hs_check_add_bool(r, "a1_holds", x->a1_holds, err));
    TRY(hs_check_add_int(r, "out_nodes", (int64_t)x->out_nodes, "nodes", err));
    TRY(hs_check_add_num(r, "cut_mean", x->cut_mean, "elements", err));
    TRY(hs_check_add_int(r, "cut_max", (int64_t)x->cut_max, "elements", err));
    TRY(hs_check_add_num(r, "builder_cut_mean", x->builder_cut_mean, "elements", err));
    TRY(hs_check_add_int(r, "builder_cut_max", (int64_t)x->builder_cut_max, "elements", err));
    TRY(hs_check_add_int(r, "builder_fallbacks", (int64_t)x->builder_fallbacks, "nodes", err));
    TRY(hs_check_add_int(r, "builder_allowance", (int64_t)x->builder_allowance, "nodes", err));
    TRY(hs_check_add_int(r, "collections", (int64_t)x->collections, NULL, err));
    TRY(hs_check_add_int(r, "evaluated", (int64_t)x->evaluated, NULL, err));
    TRY(hs_check_add_int(r, "over_q", (int64_t)x->over, NULL, err));
    TRY(hs_check_add_num(r, "a2_tolerance", x->a2_tolerance, NULL, err));
    TRY(hs_check_add_int(r, "over_q_allowed", (int64_t)x->over_allowed, NULL, err));
    TRY(hs_check_add_int(r, "a2_one_leaf", (int64_t)x->one_leaf, NULL, err));
    TRY(hs_check_add_num(r, "a2_q_max", x->q2_max, NULL, err));
    TRY(hs_check_add_num(r, "a2_q_mean", x->q2_mean, NULL, err));
    TRY(hs_check_add_num(r, "a2_q_min", x->q2_min, NULL, err));
    TRY(hs_check_add_num(r, "a2_x_mean", x->x_mean, "elements", err));
    TRY(hs_check_add_int(r, "a2_x_max", (int64_t)x->x_max, "elements", err));
    TRY(hs_check_add_bool(r, "a2_holds", x->a2_holds, err));
    for (unsigned i = 0; i < x->nworst; i++) {
        char k[32], v[400];
        const hs_claim_offender *of = &x->worst[i];
        snprintf(k, sizeof k, "worst_%u", i);
        snprintf(v, sizeof v, "q %.4f x %u (%u nodes) at %s under %s", of->q, of->x, of->nnode,
                 of->kd_path, of->hier_path);
        TRY(hs_check_add_str(r, k, v, err));
    }
    TRY(hs_check_add_num(r, "seconds_full", x->seconds_full, "s", err));
    TRY(hs_check_add_num(r, "seconds_hier", x->seconds_hier, "s", err));
    return st;
}

/* Builds b over h eagerly and returns its q (and the structure in *keep
 * when keep is non-NULL). */
static hs_status build_q(const hs_accel_builder *b, const hs_accel_params *p, const hs_hier *h,
                         double *q, double *sec, hs_accel **keep, hs_counters *ctr, hs_err *err) {
    hs_accel_params pp = *p;
    pp.lazy = 0;
    hs_accel *t = NULL;
    double t0 = hs_now();
    hs_status st = hs_accel_build(b, h, &pp, ctr, &t, err);
    *sec = hs_now() - t0;
    if (st != HS_OK) return st;
    hs_kd_cost c;
    st = hs_metrics_cost(t, &pp.sah, &c, err);
    *q = st == HS_OK ? c.q : NAN;
    if (keep && st == HS_OK)
        *keep = t;
    else
        hs_accel_free(t);
    return st;
}

hs_status hs_claim_assumptions_run(const hs_claim_assumptions_opts *o, const hs_hier *h,
                                   const hs_scene *s, const char *input, hs_claim_assumptions *x,
                                   hs_check_result *r, hs_err *err) {
    memset(x, 0, sizeof *x);
    memset(r, 0, sizeof *r);
    hs_status st = hs_check_init(r, "assumptions", HS_CLAIM_ASSUMPTIONS_TITLE,
                                 HS_CLAIM_ASSUMPTIONS_SECTION, err);
    if (st != HS_OK) return st;
    if (input) TRY(hs_check_set_input(r, input, err));
    if (!o->builder) return hs_fail(err, HS_ERR_INPUT, "no builder given");
    const hs_accel_builder *full = same_structure(o->full, o->builder->structure);
    const hs_accel_builder *sub = same_structure(o->sub, o->builder->structure);
    if (!full || !sub)
        return hs_fail(err, HS_ERR_INPUT, "no full SAH builder of structure %s is registered",
                       o->builder->structure);
    if (!hs_claim_from_hierarchy(o->builder))
        return hs_fail(err, HS_ERR_INPUT,
                       "builder '%s' does not build from the hierarchy: assumption 2 is about "
                       "the cuts of a from-hierarchy build (use hier or hier-scan)",
                       o->builder->name);
    if (o->accel.order != HS_ACCEL_ORDER_FIFO)
        return hs_fail(err, HS_ERR_INPUT,
                       "check assumptions reproduces FIFO cuts only (--order fifo)");
    if (!o->samples) return hs_fail(err, HS_ERR_INPUT, "--samples must be at least 1");
    if (!(isnan(o->Q) || (o->Q > 0 && o->Q <= 1)))
        return hs_fail(err, HS_ERR_INPUT, "--Q must lie in (0, 1], not %g", o->Q);
    if (!(o->a2_tolerance >= 0 && o->a2_tolerance <= 0.5))
        return hs_fail(err, HS_ERR_INPUT, "--a2-tolerance must lie in [0, 0.5], not %g",
                       o->a2_tolerance);
    if (!h || h->ntris < 2)
        return hs_fail(err, HS_ERR_INPUT, "the hierarchy needs 2 triangles at least");
    double t0 = hs_now();
    x->builder = o->builder->name;
    x->full_builder = full->name;
    x->sub_builder = sub->name;
    x->reading = o->reading;
    x->a = o->accel.a;
    x->fi = h->fanout_max;
    x->q_full = NAN;
    TRY(hs_hier_cost_get(h, &o->accel.sah, &x->hier, err));
    x->q_i = o->reading == HS_A1_FANOUT ? x->hier.q : x->hier.q_binary;
    hs_prog pr;
    hs_prog_init_steps(&pr, "check assumptions", 2, !o->progress);
    hs_prog_phase(&pr, "full SAH tree");
    hs_accel_params fp;
    hs_accel_params_default(full, &fp);
    fp.sah = o->accel.sah;
    st = build_q(full, &fp, h, &x->q_full, &x->seconds_full, NULL, NULL, err);
    if (st != HS_OK) {
        hs_prog_end(&pr);
        return st;
    }
    x->Q_given = !isnan(o->Q);
    x->Q = x->Q_given ? o->Q : x->q_full;
    hs_prog_phase(&pr, "from-hierarchy tree");
    hs_accel *t = NULL;
    hs_counters bc;
    memset(&bc, 0, sizeof bc);
    st = build_q(o->builder, &o->accel, h, &x->q_prime, &x->seconds_hier, &t, &bc, err);
    if (st != HS_OK) {
        hs_prog_end(&pr);
        return st;
    }
    x->builder_cut_mean = bc.cut_nodes ? (double)bc.cut_sum / (double)bc.cut_nodes : NAN;
    x->builder_cut_max = bc.cut_max;
    x->builder_fallbacks = bc.fallbacks;
    x->builder_allowance = bc.allowance;
    walker w;
    memset(&w, 0, sizeof w);
    w.o = o;
    w.h = h;
    w.s = s;
    w.a = t;
    w.amin = o->accel.a ? o->accel.a : 1;
    w.x = x;
    w.sub = sub;
    st = walk(&w, err); /* pass 1: count */
    if (st == HS_OK) {
        w.evaluate = 1;
        w.stride = (x->collections + o->samples - 1) / o->samples;
        if (!w.stride) w.stride = 1;
        hs_prog_end(&pr);
        hs_prog cp;
        hs_prog_init(&cp, "check assumptions (collections)", x->collections / w.stride + 1,
                     !o->progress);
        w.pr = &cp;
        st = walk(&w, err);
        hs_prog_end(&cp);
    }
    hs_accel_free(t);
    hs_prog_end(&pr);
    if (st != HS_OK) return st;
    x->cut_mean = x->out_nodes ? w.cut_sum / (double)x->out_nodes : NAN;
    x->q2_mean = x->evaluated ? w.q2_sum / (double)x->evaluated : NAN;
    x->x_mean = x->evaluated ? w.x_sum / (double)x->evaluated : NAN;
    if (!x->evaluated) x->q2_max = x->q2_min = NAN;
    x->a1_holds = x->q_i <= x->Q;
    x->a2_tolerance = o->a2_tolerance;
    x->over_allowed = (uint64_t)floor(o->a2_tolerance * (double)x->evaluated);
    x->a2_holds = x->over <= x->over_allowed;
    r->seconds = hs_now() - t0;
    TRY(hs_claim_assumptions_figures(x, r, err));
    TRY(hs_check_set_bound(r, x->Q, err,
                           "q_I <= Q and at most %llu (%.2g%%) of the sampled collections q > Q, "
                           "Q = %.4f (%s)",
                           (unsigned long long)x->over_allowed, 100 * x->a2_tolerance, x->Q,
                           x->Q_given ? "given" : "q of the full SAH tree"));
    if (!(x->q_i == x->q_i))
        return hs_check_set_verdict(r, HS_VERDICT_BAD_INPUT, err,
                                    "the hierarchy's quality is undefined (n %.0f)", x->hier.n);
    char a1[200], a2[480];
    snprintf(a1, sizeof a1, "assumption 1 %s: q_I (%s reading) %.4f %s Q %.4f",
             x->a1_holds ? "holds" : "FAILS", hs_a1_reading_name(x->reading), x->q_i,
             x->a1_holds ? "<=" : ">", x->Q);
    if (x->nworst)
        snprintf(a2, sizeof a2,
                 "assumption 2 %s: %llu of %llu sampled collections (of %llu) have q > Q "
                 "(%llu allowed); worst %.4f at %s under %s",
                 x->a2_holds ? "holds" : "FAILS", (unsigned long long)x->over,
                 (unsigned long long)x->evaluated, (unsigned long long)x->collections,
                 (unsigned long long)x->over_allowed, x->worst[0].q, x->worst[0].kd_path,
                 x->worst[0].hier_path);
    else
        snprintf(a2, sizeof a2, "assumption 2 holds vacuously: no cut held a hierarchy node");
    if (x->builder_fallbacks) {
        size_t l = strlen(a2);
        snprintf(a2 + l, sizeof a2 - l, " (the builder's safety net fired at %llu nodes)",
                 (unsigned long long)x->builder_fallbacks);
    }
    return hs_check_set_verdict(r, x->a1_holds && x->a2_holds ? HS_VERDICT_HOLDS : HS_VERDICT_FAILS,
                                err, "%s; %s", a1, a2);
}

void hs_claim_assumptions_print(const hs_claim_assumptions *x, FILE *f) {
    fprintf(f, "n %.0f, F_I %u, a %u; Q = %.4f (%s; full SAH tree %s q %.4f, built in %.2f s)\n",
            x->hier.n, x->fi, x->a, x->Q, x->Q_given ? "given" : "q of the full SAH tree",
            x->full_builder, x->q_full, x->seconds_full);
    fprintf(f,
            "assumption 1: hierarchy C_SAM %.1f primitive tests; q_I binary (F = 2) %.4f, "
            "fanout (F = F_I = %u) %.4f; reading used: %s\n",
            x->hier.c_sam / x->hier.sah.k_i, x->hier.q_binary, x->fi, x->hier.q,
            hs_a1_reading_name(x->reading));
    fprintf(f, "  (the fanout reading divides by log_F_I n with F_I the largest fanout and gives\n"
               "   q_I near 0 on every family: it cannot fail; the binary reading is the output\n"
               "   tree's own measure)\n");
    fprintf(f,
            "assumption 2: %s tree (%.2f s, q' %.4f), %llu nodes walked, %llu collections with a\n"
            "  hierarchy node, %llu evaluated (SAH tree by %s over the clipped boxes, q with\n"
            "  n = x): q min %.4f mean %.4f max %.4f, x mean %.1f max %u, %llu over Q, %llu no\n"
            "  better than one leaf over their x elements\n",
            x->builder, x->seconds_hier, x->q_prime, (unsigned long long)x->out_nodes,
            (unsigned long long)x->collections, (unsigned long long)x->evaluated, x->sub_builder,
            x->q2_min, x->q2_mean, x->q2_max, x->x_mean, x->x_max, (unsigned long long)x->over,
            (unsigned long long)x->one_leaf);
    fprintf(f,
            "  cuts reproduced: mean x %.2f, max %u over every node; the builder's own counters:\n"
            "  mean x %.2f, max %llu (safety net %llu nodes, allowance %llu)\n",
            x->cut_mean, x->cut_max, x->builder_cut_mean, (unsigned long long)x->builder_cut_max,
            (unsigned long long)x->builder_fallbacks, (unsigned long long)x->builder_allowance);
    for (unsigned i = 0; i < x->nworst; i++)
        fprintf(f,
                "  worst %u: q %.4f, x %u (%u hierarchy nodes), output node %s (depth %u), "
                "under %s\n",
                i + 1, x->worst[i].q, x->worst[i].x, x->worst[i].nnode, x->worst[i].kd_path,
                x->worst[i].depth, x->worst[i].hier_path);
}
