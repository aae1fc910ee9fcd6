/* proofs_check/claim_cut.c: `check cut`: a replay of the build record
 * against the hierarchy (claim_cut.h). */
#include "claim_cut.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The cut a node's children may inherit from: its last cut's nodes. */
typedef struct cutset {
    uint32_t *nodes; /* sorted */
    uint32_t n;
    int allowance;  /* chosen from an allowance cut, or inherited from one */
    int net;        /* chosen from a safety-net cut, or below one */
    int straddle;   /* chosen from a straddle cut (BVH), or inherited from one */
    unsigned users; /* children that have not begun yet */
} cutset;

struct hs_cut_replay {
    const hs_hier *h;
    hs_claim_cut x;
    uint32_t *owner; /* primitive -> the node holding it directly */
    uint8_t *in_cut, *refined;
    uint32_t *touched; /* nodes whose flags are set this node */
    size_t ntouched, tcap;
    cutset **pend; /* by child key: the parent's cut (shared) */
    size_t npend;
    cutset *last;  /* this node's last cut (new, or NULL) */
    int open;      /* between begin and end */
    int dug;       /* this node's start is an unrefined allowance cut */
    int straddled; /* this node's start is an unrefined straddle cut (BVH) */
    int net;       /* this node lies below a safety-net split */
    uint32_t key;
    uint32_t start_x;
    int nomem;
};

static void example(hs_cut_replay *rp, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void example(hs_cut_replay *rp, const char *fmt, ...) {
    if (rp->x.nexamples >= HS_CLAIM_CUT_EXAMPLES) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(rp->x.example[rp->x.nexamples++], sizeof rp->x.example[0], fmt, ap);
    va_end(ap);
}

static void touch(hs_cut_replay *rp, uint32_t i) {
    if (rp->in_cut[i] | rp->refined[i]) return; /* already listed */
    if (rp->ntouched == rp->tcap) {
        size_t nc = rp->tcap ? 2 * rp->tcap : 256;
        uint32_t *t = realloc(rp->touched, nc * sizeof *t);
        if (!t) {
            rp->nomem = 1;
            return;
        }
        rp->touched = t;
        rp->tcap = nc;
    }
    rp->touched[rp->ntouched++] = i;
}

static void clear_node(hs_cut_replay *rp) {
    for (size_t i = 0; i < rp->ntouched; i++)
        rp->in_cut[rp->touched[i]] = rp->refined[rp->touched[i]] = 0;
    rp->ntouched = 0;
}

static void cutset_release(cutset *c) {
    if (c && --c->users == 0) {
        free(c->nodes);
        free(c);
    }
}

static int cmp_u32(const void *a, const void *b) {
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

static int in_sorted(const uint32_t *v, uint32_t n, uint32_t key) {
    return n && bsearch(&key, v, n, sizeof *v, cmp_u32) != NULL;
}

static void bad_seq(hs_cut_replay *rp, const char *what) {
    rp->x.bad_sequence++;
    example(rp, "record out of order: %s (output node %u)", what, rp->key);
}

static void rec_begin(void *ctx, uint32_t key, const uint32_t *nodes, uint32_t nnode, uint32_t x) {
    hs_cut_replay *rp = ctx;
    const hs_hier *h = rp->h;
    if (rp->open) bad_seq(rp, "begin inside a node");
    clear_node(rp);
    rp->open = 1;
    rp->key = key;
    rp->start_x = x;
    rp->last = NULL;
    rp->dug = rp->net = rp->straddled = 0;
    rp->x.nodes++;
    cutset *par = NULL;
    if (key == 0) {
        if (rp->x.nodes != 1) bad_seq(rp, "a second root");
        if (nnode != 1 || nodes[0] != 0) {
            rp->x.bad_inherit++;
            example(rp, "the root does not start from the cut {root}");
        }
    } else if (key >= rp->npend || !(par = rp->pend[key])) {
        bad_seq(rp, "begin of a node no split made");
    } else {
        rp->pend[key] = NULL;
        rp->dug = par->allowance;
        rp->straddled = par->straddle;
        rp->net = par->net;
    }
    for (uint32_t i = 0; i < nnode; i++) {
        uint32_t n = nodes[i];
        if (n >= h->nnodes || (key != 0 && par && !in_sorted(par->nodes, par->n, n))) {
            rp->x.bad_inherit++;
            example(rp, "output node %u starts with hierarchy node %u, not in its parent's cut",
                    key, n);
            continue;
        }
        if (key != 0 && !par) continue;
        touch(rp, n);
        rp->in_cut[n] = 1;
    }
    if (par) cutset_release(par);
}

static void rec_read_node(void *ctx, uint32_t i) {
    hs_cut_replay *rp = ctx;
    const hs_hier *h = rp->h;
    rp->x.node_reads++;
    if (!rp->open) {
        /* Set-up reads the root's record before the root is decided. */
        if (i == 0 && rp->x.nodes == 0) return;
        bad_seq(rp, "read outside a node");
        return;
    }
    if (i >= h->nnodes) {
        rp->x.reads_below++;
        example(rp, "output node %u reads hierarchy node %u, which does not exist", rp->key, i);
        return;
    }
    if (rp->in_cut[i]) return;
    uint32_t p = h->nodes[i].parent;
    if (i == 0 && rp->key == 0) return;
    if (p < h->nnodes && rp->refined[p]) {
        if (!rp->refined[i]) {
            touch(rp, i);
            rp->in_cut[i] = 1; /* a child of a refined node: it may be refined next */
        }
        return;
    }
    if (rp->refined[i]) return; /* refined here: its record was read already */
    rp->x.reads_below++;
    example(rp, "output node %u reads hierarchy node %u, below or outside its cut", rp->key, i);
}

static void rec_read_prim(void *ctx, uint32_t p) {
    hs_cut_replay *rp = ctx;
    rp->x.prim_reads++;
    if (!rp->open) {
        bad_seq(rp, "read outside a node");
        return;
    }
    if (p < rp->h->ntris && rp->owner[p] != UINT32_MAX && rp->refined[rp->owner[p]]) return;
    rp->x.prims_below++;
    example(rp, "output node %u reads primitive %u, whose node %d was not refined there", rp->key,
            p, p < rp->h->ntris && rp->owner[p] != UINT32_MAX ? (int)rp->owner[p] : -1);
}

static void rec_refine(void *ctx, uint32_t i) {
    hs_cut_replay *rp = ctx;
    rp->x.refinements++;
    if (!rp->open) {
        bad_seq(rp, "refinement outside a node");
        return;
    }
    if (i >= rp->h->nnodes || !rp->in_cut[i]) {
        rp->x.bad_refines++;
        example(rp, "output node %u refines hierarchy node %u, not in its cut", rp->key, i);
        return;
    }
    rp->in_cut[i] = 0;
    rp->refined[i] = 1;
}

static void rec_cut(void *ctx, int kind, uint32_t xs, const uint32_t *nodes, uint32_t nnode) {
    hs_cut_replay *rp = ctx;
    hs_claim_cut *x = &rp->x;
    if (!rp->open) {
        bad_seq(rp, "cut outside a node");
        return;
    }
    if (kind < 0 || kind >= HS_REC_CUT_KINDS) {
        bad_seq(rp, "unknown kind of cut");
        return;
    }
    /* Figures by kind: a plain cut below a safety-net split counts as a net
     * cut, one inherited unrefined from an allowance cut in x_max_dug. */
    int fig = kind == HS_REC_CUT_PLAIN && rp->net ? HS_REC_CUT_NET : kind;
    int dug_plain = kind == HS_REC_CUT_PLAIN && !rp->net && rp->dug && xs == rp->start_x;
    /* A plain cut at or over the bound that was inherited unrefined from a
     * straddle cut counts as one (no bound claimed: claim_cut.h). */
    int straddle_plain = kind == HS_REC_CUT_PLAIN && !rp->net && rp->straddled &&
                         xs == rp->start_x && xs >= x->bound_plain;
    if (straddle_plain) fig = HS_REC_CUT_STRADDLE;
    x->cuts[fig]++;
    if (dug_plain) {
        if (xs > x->x_max_dug) x->x_max_dug = xs;
    } else if (xs > x->x_max[fig]) {
        x->x_max[fig] = xs;
    }
    for (uint32_t i = 0; i < nnode; i++)
        if (nodes[i] >= rp->h->nnodes || !rp->in_cut[nodes[i]]) {
            rp->x.bad_refines++;
            example(rp, "output node %u's cut lists hierarchy node %u, which it cannot hold",
                    rp->key, nodes[i]);
            break;
        }
    int allowance = kind == HS_REC_CUT_ALLOWANCE;
    if (kind == HS_REC_CUT_PLAIN && rp->net) {
        /* Below a safety-net split: primitives only, no bound (claim_cut.h). */
        if (nnode) {
            x->net_with_nodes++;
            example(rp, "output node %u below a safety-net split lists %u hierarchy nodes", rp->key,
                    nnode);
        }
    } else if (kind == HS_REC_CUT_PLAIN) {
        /* Unrefined since an allowance cut above: the allowance bound. */
        if (dug_plain) {
            allowance = 1;
            if (xs >= x->bound_allowance) {
                x->over_allowance++;
                example(rp, "output node %u: inherited allowance cut x = %u >= %llu", rp->key, xs,
                        (unsigned long long)x->bound_allowance);
            }
        } else if (!straddle_plain && xs >= x->bound_plain) {
            x->over_plain++;
            example(rp, "output node %u: cut x = %u >= a + F_I = %llu", rp->key, xs,
                    (unsigned long long)x->bound_plain);
        }
    } else if (kind == HS_REC_CUT_ALLOWANCE) {
        if (xs >= x->bound_allowance) {
            x->over_allowance++;
            example(rp, "output node %u: allowance cut x = %u >= dig (a + F_I) + F_I = %llu",
                    rp->key, xs, (unsigned long long)x->bound_allowance);
        }
    } else if (kind == HS_REC_CUT_NET && nnode) {
        x->net_with_nodes++;
        example(rp, "output node %u: safety-net cut still lists %u hierarchy nodes", rp->key,
                nnode);
    }
    cutset *c = calloc(1, sizeof *c);
    uint32_t *v = nnode ? malloc(nnode * sizeof *v) : NULL;
    if (!c || (nnode && !v)) {
        free(c);
        free(v);
        rp->nomem = 1;
        return;
    }
    if (nnode) memcpy(v, nodes, nnode * sizeof *v);
    if (nnode > 1) qsort(v, nnode, sizeof *v, cmp_u32);
    c->nodes = v;
    c->n = nnode;
    c->allowance = allowance;
    c->net = rp->net || kind == HS_REC_CUT_NET;
    c->straddle = kind == HS_REC_CUT_STRADDLE || (rp->straddled && xs == rp->start_x);
    c->users = 1; /* this node's own hold, dropped at end */
    if (rp->last) cutset_release(rp->last);
    rp->last = c;
}

static void rec_child(void *ctx, uint32_t key) {
    hs_cut_replay *rp = ctx;
    if (!rp->open || !rp->last) {
        bad_seq(rp, "a child before any cut");
        return;
    }
    if (key == 0) {
        bad_seq(rp, "a child with the root's key");
        return;
    }
    if (key >= rp->npend) {
        size_t nc = rp->npend ? rp->npend : 1024;
        while (nc <= key) nc *= 2;
        cutset **p = realloc(rp->pend, nc * sizeof *p);
        if (!p) {
            rp->nomem = 1;
            return;
        }
        memset(p + rp->npend, 0, (nc - rp->npend) * sizeof *p);
        rp->pend = p;
        rp->npend = nc;
    }
    if (rp->pend[key]) {
        bad_seq(rp, "two children with one key");
        return;
    }
    rp->last->users++;
    rp->pend[key] = rp->last;
}

static void rec_end(void *ctx, int leaf) {
    hs_cut_replay *rp = ctx;
    if (!rp->open) {
        bad_seq(rp, "end outside a node");
        return;
    }
    if (leaf) rp->x.leaves++;
    if (rp->last) cutset_release(rp->last);
    rp->last = NULL;
    rp->open = 0;
    clear_node(rp);
}

hs_cut_replay *hs_claim_cut_recorder(const hs_hier *h, uint32_t a, uint32_t dig,
                                     hs_build_record *rec) {
    hs_cut_replay *rp = calloc(1, sizeof *rp);
    if (!rp) return NULL;
    rp->h = h;
    rp->owner = malloc((h->ntris ? h->ntris : 1) * sizeof *rp->owner);
    rp->in_cut = calloc(h->nnodes ? h->nnodes : 1, 1);
    rp->refined = calloc(h->nnodes ? h->nnodes : 1, 1);
    if (!rp->owner || !rp->in_cut || !rp->refined) {
        hs_claim_cut x;
        hs_claim_cut_finish(rp, &x);
        return NULL;
    }
    for (uint32_t p = 0; p < h->ntris; p++) rp->owner[p] = UINT32_MAX;
    for (uint32_t i = 0; i < h->nnodes; i++)
        for (uint32_t k = 0; k < h->nodes[i].ndirect; k++)
            if (h->nodes[i].prim_first + k < h->ntris) rp->owner[h->nodes[i].prim_first + k] = i;
    rp->x.a = a;
    rp->x.f_i = h->fanout_max;
    rp->x.dig = dig;
    rp->x.bound_plain = (uint64_t)a + h->fanout_max;
    rp->x.bound_allowance = (uint64_t)(dig ? dig : 1) * rp->x.bound_plain + h->fanout_max;
    memset(rec, 0, sizeof *rec);
    rec->ctx = rp;
    rec->begin = rec_begin;
    rec->read_node = rec_read_node;
    rec->read_prim = rec_read_prim;
    rec->refine = rec_refine;
    rec->cut = rec_cut;
    rec->child = rec_child;
    rec->end = rec_end;
    return rp;
}

int hs_claim_cut_finish(hs_cut_replay *rp, hs_claim_cut *x) {
    int ok = !rp->nomem;
    if (rp->open) bad_seq(rp, "the last node never ended");
    hs_claim_cut *r = &rp->x;
    r->violations = r->reads_below + r->prims_below + r->bad_refines + r->bad_inherit +
                    r->over_plain + r->over_allowance + r->net_with_nodes + r->bad_sequence;
    *x = *r;
    if (rp->last) cutset_release(rp->last);
    for (size_t i = 0; i < rp->npend; i++) cutset_release(rp->pend[i]);
    free(rp->pend);
    free(rp->touched);
    free(rp->owner);
    free(rp->in_cut);
    free(rp->refined);
    free(rp);
    return ok;
}

void hs_claim_cut_opts_default(hs_claim_cut_opts *o) {
    memset(o, 0, sizeof *o);
    o->builder = hs_accel_builder_find("kd", "hier-scan");
    hs_accel_params_default(o->builder, &o->accel);
}

hs_status hs_claim_cut_judge(const hs_claim_cut *x, const char *builder, const char *input,
                             hs_check_result *r, hs_err *err) {
    hs_status st = hs_check_init(r, "cut", HS_CLAIM_CUT_TITLE, HS_CLAIM_CUT_SECTION, err);
    if (st != HS_OK) return st;
#define TRY(e)                              \
    do {                                    \
        if ((st = (e)) != HS_OK) return st; \
    } while (0)
    TRY(hs_check_set_input(r, input, err));
    TRY(hs_check_add_str(r, "builder", builder, err));
    TRY(hs_check_add_int(r, "a", x->a, NULL, err));
    TRY(hs_check_add_int(r, "f_i", x->f_i, NULL, err));
    TRY(hs_check_add_int(r, "nodes_recorded", (int64_t)x->nodes, "output nodes", err));
    TRY(hs_check_add_int(r, "node_reads", (int64_t)x->node_reads, NULL, err));
    TRY(hs_check_add_int(r, "prim_reads", (int64_t)x->prim_reads, NULL, err));
    TRY(hs_check_add_int(r, "refinements", (int64_t)x->refinements, NULL, err));
    TRY(hs_check_add_int(r, "cuts_plain", (int64_t)x->cuts[HS_REC_CUT_PLAIN], NULL, err));
    TRY(hs_check_add_int(r, "cuts_allowance", (int64_t)x->cuts[HS_REC_CUT_ALLOWANCE], NULL, err));
    TRY(hs_check_add_int(r, "cuts_net", (int64_t)x->cuts[HS_REC_CUT_NET], NULL, err));
    TRY(hs_check_add_int(r, "x_max_plain", (int64_t)x->x_max[HS_REC_CUT_PLAIN], "elements", err));
    TRY(hs_check_add_int(r, "x_max_allowance", (int64_t)x->x_max[HS_REC_CUT_ALLOWANCE], "elements",
                         err));
    TRY(hs_check_add_int(r, "x_max_inherited_allowance", (int64_t)x->x_max_dug, "elements", err));
    TRY(hs_check_add_int(r, "x_max_net", (int64_t)x->x_max[HS_REC_CUT_NET], "elements", err));
    if (x->cuts[HS_REC_CUT_STRADDLE]) {
        TRY(hs_check_add_int(r, "cuts_straddle", (int64_t)x->cuts[HS_REC_CUT_STRADDLE], NULL, err));
        TRY(hs_check_add_int(r, "x_max_straddle", (int64_t)x->x_max[HS_REC_CUT_STRADDLE],
                             "elements", err));
    }
    TRY(hs_check_add_int(r, "reads_below_cut", (int64_t)(x->reads_below + x->prims_below), NULL,
                         err));
    TRY(hs_check_add_int(r, "bad_refinements", (int64_t)x->bad_refines, NULL, err));
    TRY(hs_check_add_int(r, "bad_inheritance", (int64_t)x->bad_inherit, NULL, err));
    TRY(hs_check_add_int(r, "cuts_over_bound", (int64_t)(x->over_plain + x->over_allowance), NULL,
                         err));
    TRY(hs_check_add_int(r, "net_cuts_with_nodes", (int64_t)x->net_with_nodes, NULL, err));
    TRY(hs_check_add_int(r, "record_errors", (int64_t)x->bad_sequence, NULL, err));
    TRY(hs_check_add_int(r, "builder_cut_over", (int64_t)x->build.cut_over, NULL, err));
    TRY(hs_check_set_bound(r, (double)x->bound_plain, err,
                           "x < a + F_I = %llu (allowance: x < dig (a + F_I) + F_I = %llu); no "
                           "read below the cut",
                           (unsigned long long)x->bound_plain,
                           (unsigned long long)x->bound_allowance));
    if (!x->nodes)
        TRY(hs_check_set_verdict(r, HS_VERDICT_BAD_INPUT, err,
                                 "%s recorded no node: it does not build from the hierarchy",
                                 builder));
    else if (x->violations)
        TRY(hs_check_set_verdict(r, HS_VERDICT_FAILS, err, "%llu violation(s); first: %s",
                                 (unsigned long long)x->violations,
                                 x->nexamples ? x->example[0] : "?"));
    else
        TRY(hs_check_set_verdict(r, HS_VERDICT_HOLDS, err,
                                 "%llu output nodes: largest plain cut %llu < %llu, every read "
                                 "inside the cut",
                                 (unsigned long long)x->nodes,
                                 (unsigned long long)x->x_max[HS_REC_CUT_PLAIN],
                                 (unsigned long long)x->bound_plain));
#undef TRY
    return HS_OK;
}

hs_status hs_claim_cut_run(const hs_claim_cut_opts *o, const hs_hier *h, const char *input,
                           hs_claim_cut *x, hs_check_result *r, hs_err *err) {
    memset(x, 0, sizeof *x);
    memset(r, 0, sizeof *r);
    if (!o->builder) return hs_fail(err, HS_ERR_INPUT, "no builder");
    if (!(o->builder->options & HS_AOPT_A))
        return hs_fail(err, HS_ERR_INPUT,
                       "%s builds from the polygon soup, not from the hierarchy (use a "
                       "builder that takes --a, e.g. hier or hier-scan)",
                       o->builder->name);
    hs_build_record rec;
    hs_cut_replay *rp = hs_claim_cut_recorder(h, o->accel.a, o->accel.dig, &rec);
    if (!rp) return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    rec.overshoot = o->overshoot;
    hs_accel_params p = o->accel;
    p.record = &rec;
    hs_counters c;
    memset(&c, 0, sizeof c);
    hs_accel *a = NULL;
    hs_status st = hs_accel_build(o->builder, h, &p, &c, &a, err);
    if (st == HS_OK && p.lazy) st = hs_accel_expand_all(a, &c, err);
    hs_accel_free(a);
    int ok = hs_claim_cut_finish(rp, x);
    if (st != HS_OK) return st;
    if (!ok) return hs_fail(err, HS_ERR_NOMEM, "out of memory replaying the record");
    x->build = c;
    char name[96];
    snprintf(name, sizeof name, "%s%s", o->builder->name, p.lazy ? " (lazy, expanded)" : "");
    return hs_claim_cut_judge(x, name, input, r, err);
}
