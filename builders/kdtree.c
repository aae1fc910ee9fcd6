/* builders/kdtree.c: the k-d driver: the table of split methods, eager and
 * lazy application of a method, node storage, expansion, freeing.
 * No failure aborts: an eager build returns its status, and a lazy node
 * that cannot be built stays unbuilt (hs_kd_expand_node says why). */
#include "kd_build.h"

#include <pthread.h>
#include <string.h>

#include "arena.h"

typedef struct pending {
    void *state;
    hs_aabb vox;
    unsigned depth;
} pending;

struct hs_kd_impl {
    hs_arena *arena;
    const hs_kd_ops *ops;
    void *ctx;
    hs_kd_opts opts;
    pthread_mutex_t lock;
    pending *spare; /* expanded nodes' records, linked through .state */
    size_t nspare;
};

/* Pending records are reused (a lazy build makes and drops one per node):
 * callers hold the lock, or are the only thread (build, free). */
static void pending_drop(struct hs_kd_impl *im, pending *p) {
    p->state = im->spare;
    im->spare = p;
    im->nspare++;
}

/* Makes sure the spare list holds at least k records; 0 on OOM. */
static int pending_reserve(struct hs_kd_impl *im, size_t k) {
    while (im->nspare < k) {
        pending *p = hs_trymalloc(sizeof *p);
        if (!p) return 0;
        pending_drop(im, p);
    }
    return 1;
}

static pending *pending_new(struct hs_kd_impl *im) {
    if (!pending_reserve(im, 1)) return NULL;
    pending *p = im->spare;
    im->spare = p->state;
    im->nspare--;
    return p;
}

/* The split methods: the one table of names and ops, indexed by
 * hs_kd_method (adding a method: its enum value in kdtree.h and its line
 * here). */
static const struct {
    const char *name;
    const hs_kd_ops *ops;
} methods[HS_KD_NMETHODS] = {
    [HS_KD_SORT] = {"sort", &hs__kd_sort_ops},
    [HS_KD_SORT_CLIP] = {"sort-clip", &hs__kd_sort_clip_ops},
    [HS_KD_SCAN] = {"scan", &hs__kd_scan_ops},
    [HS_KD_HIER] = {"hier", &hs__kd_hier_ops},
    [HS_KD_HIER_SCAN] = {"hier-scan", &hs__kd_hier_scan_ops},
};

const char *hs_kd_method_name(hs_kd_method m) {
    return (unsigned)m < HS_KD_NMETHODS && methods[m].name ? methods[m].name : "?";
}

int hs_kd_method_parse(const char *s, hs_kd_method *out) {
    for (int i = 0; i < HS_KD_NMETHODS; i++)
        if (methods[i].name && strcmp(s, methods[i].name) == 0) {
            *out = (hs_kd_method)i;
            return 1;
        }
    return 0;
}

void hs__kd_opts_default(hs_kd_opts *o) {
    memset(o, 0, sizeof *o);
    o->thin = 1;
    o->faces = 1;
    o->net = 1;
}

const hs_kd_opts *hs__kd_opts(const hs_kd_tree *t) { return &t->impl->opts; }

void hs_kd_params_default(hs_kd_params *p, hs_kd_method m) {
    memset(p, 0, sizeof *p);
    p->method = m;
    p->sah = hs_sah_default();
    p->a = 50;
    p->order = HS_REFINE_FIFO;
    p->scan_samples = 32;
    p->dig = 4;
}

static const hs_kd_ops *ops_of(hs_kd_method m) {
    return (unsigned)m < HS_KD_NMETHODS ? methods[m].ops : NULL;
}

uint32_t *hs__kd_refs(hs_kd_tree *t, uint32_t n) {
    return hs_arena_alloc(t->impl->arena, (size_t)n * sizeof(uint32_t));
}

/* Applies one decision to node n: writes the leaf or the inner node and
 * returns the new children (or NULL for a leaf). A leaf's kind is stored
 * last, with release semantics, so lazy readers never see half a node. An
 * inner node's kind is left for the caller to publish (publish_inner) once
 * its children are valid nodes: a lazy reader that saw the axis before the
 * children were marked unbuilt would read zeroed children as x-splits with
 * no child array. */
static hs_kd_node *apply(hs_kd_tree *t, hs_kd_node *n, const hs_kd_decision *d, unsigned depth,
                         hs_counters *c) {
    HS_COUNT(c, nodes, 1);
    t->nodes++;
    if (depth > t->depth_max) t->depth_max = depth;
    HS_COUNT_MAX(c, depth_max, depth);
    if (d->leaf) {
        HS_COUNT(c, leaves, 1);
        HS_COUNT(c, leaf_refs, d->nrefs);
        t->leaves++;
        t->refs += d->nrefs;
        n->u.count = d->nrefs;
        n->p.refs = d->refs;
        __atomic_store_n(&n->kind, HS_KD_LEAF, __ATOMIC_RELEASE);
        return NULL;
    }
    hs_kd_node *ch = hs_arena_alloc(t->impl->arena, 2 * sizeof(hs_kd_node));
    if (!ch) return NULL;
    memset(ch, 0, 2 * sizeof(hs_kd_node));
    n->u.split = d->pos;
    n->p.child = ch;
    return ch;
}

static void publish_inner(hs_kd_node *n, int axis) {
    __atomic_store_n(&n->kind, (uint32_t)axis, __ATOMIC_RELEASE);
}

static hs_status check_decision(const hs_kd_decision *d, hs_aabb vox, hs_err *err) {
    if (d->leaf) return HS_OK;
    if (d->axis < 0 || d->axis > 2 || !(d->pos > hs_vget(vox.lo, d->axis)) ||
        !(d->pos < hs_vget(vox.hi, d->axis)))
        return hs_fail(err, HS_ERR_INTERNAL,
                       "split method chose plane %g on axis %d outside the "
                       "voxel [%g, %g]",
                       (double)d->pos, d->axis,
                       d->axis >= 0 && d->axis <= 2 ? (double)hs_vget(vox.lo, d->axis) : 0.0,
                       d->axis >= 0 && d->axis <= 2 ? (double)hs_vget(vox.hi, d->axis) : 0.0);
    return HS_OK;
}

static hs_status make_unbuilt(hs_kd_tree *t, hs_kd_node *n, void *state, hs_aabb vox,
                              unsigned depth) {
    pending *p = pending_new(t->impl);
    if (!p) return HS_ERR_NOMEM;
    p->state = state;
    p->vox = vox;
    p->depth = depth;
    n->p.pending = p;
    n->u.count = 0;
    __atomic_store_n(&n->kind, HS_KD_UNBUILT, __ATOMIC_RELEASE);
    t->unbuilt++;
    return HS_OK;
}

typedef struct work {
    hs_kd_node *node;
    void *state;
    hs_aabb vox;
    unsigned depth;
} work;

/* Depth-first walks (below child first) hold at most one pending above
 * sibling per level plus the two children just pushed: max_depth + 2
 * entries for nodes no deeper than max_depth. WALK_CAP leaves room; a
 * method that splits below the cap (a bug) is an error, not an overflow. */
#define WALK_CAP(max_depth) (2 * ((size_t)(max_depth) + 4))

/* Eager: decides depth first, below child first. */
static hs_status build_eager(hs_kd_tree *t, void *root, hs_counters *c, hs_err *err) {
    struct hs_kd_impl *im = t->impl;
    size_t cap = WALK_CAP(t->params.max_depth), sp = 0;
    work *stk = hs_trymalloc(cap * sizeof(work));
    if (!stk) {
        im->ops->free_state(im->ctx, root);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (build stack)");
    }
    stk[sp++] = (work){t->root, root, t->bounds, 0};
    hs_status st = HS_OK;
    while (sp) {
        work w = stk[--sp];
        hs_kd_decision d;
        memset(&d, 0, sizeof d);
        st = im->ops->decide(im->ctx, w.state, w.vox, w.depth, c, &d, err);
        if (st != HS_OK) {
            im->ops->free_state(im->ctx, w.state); /* not consumed on failure */
            break;
        }
        st = check_decision(&d, w.vox, err);
        if (st != HS_OK) {
            if (!d.leaf) {
                im->ops->free_state(im->ctx, d.below);
                im->ops->free_state(im->ctx, d.above);
            }
            break;
        }
        hs_kd_node *ch = apply(t, w.node, &d, w.depth, c);
        if (d.leaf) continue;
        if (!ch) {
            im->ops->free_state(im->ctx, d.below);
            im->ops->free_state(im->ctx, d.above);
            st = hs_fail(err, HS_ERR_NOMEM, "out of memory (tree nodes)");
            break;
        }
        publish_inner(w.node, d.axis);
        hs_aabb lo, hi;
        hs_aabb_split(w.vox, d.axis, d.pos, &lo, &hi);
        if (sp + 2 > cap) { /* a split at the depth cap */
            im->ops->free_state(im->ctx, d.below);
            im->ops->free_state(im->ctx, d.above);
            st = hs_fail(err, HS_ERR_INTERNAL, "split method split at the depth cap");
            break;
        }
        stk[sp++] = (work){&ch[1], d.above, hi, w.depth + 1};
        stk[sp++] = (work){&ch[0], d.below, lo, w.depth + 1};
    }
    while (sp) {
        sp--;
        im->ops->free_state(im->ctx, stk[sp].state);
    }
    hs_free(stk);
    return st;
}

hs_status hs_kd_build(const hs_hier *h, const hs_kd_params *params, hs_counters *c,
                      hs_kd_tree **out, hs_err *err) {
    return hs__kd_build_opts(h, params, NULL, NULL, c, out, err);
}

hs_status hs__kd_build_opts(const hs_hier *h, const hs_kd_params *params, const hs_kd_opts *opts,
                            const hs_kd_ops *method, hs_counters *c, hs_kd_tree **out,
                            hs_err *err) {
    *out = NULL;
    hs_kd_params p;
    if (params)
        p = *params;
    else
        hs_kd_params_default(&p, HS_KD_SORT);
    const hs_kd_ops *ops = method ? method : ops_of(p.method);
    if (!ops) return hs_fail(err, HS_ERR_INPUT, "unknown k-d builder %d", (int)p.method);
    if (p.a < 2) return hs_fail(err, HS_ERR_INPUT, "--a must be at least 2 (got %u)", p.a);
    if (p.scan_samples < 2 || p.scan_samples > 4096)
        return hs_fail(err, HS_ERR_INPUT, "scan samples must be in 2..4096 (got %u)",
                       p.scan_samples);
    if (!(p.sah.c_i > 0) || !(p.sah.k_i > 0) || !(p.sah.empty_bonus >= 0) ||
        !(p.sah.empty_bonus < 1))
        return hs_fail(err, HS_ERR_INPUT, "bad SAH constants");
    if (p.max_depth == 0) p.max_depth = hs_depth_cap(h->ntris);
    if (p.max_depth > HS_KD_MAX_DEPTH)
        return hs_fail(err, HS_ERR_INPUT, "depth cap %u is above %u", p.max_depth, HS_KD_MAX_DEPTH);

    double t0 = hs_now();
    hs_kd_tree *t = hs_trycalloc(1, sizeof *t);
    struct hs_kd_impl *im = hs_trycalloc(1, sizeof *im);
    if (!t || !im) {
        hs_free(t);
        hs_free(im);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    }
    t->impl = im;
    t->hier = h;
    t->params = p;
    t->bounds = h->bounds;
    im->ops = ops;
    if (opts)
        im->opts = *opts;
    else
        hs__kd_opts_default(&im->opts);
    pthread_mutex_init(&im->lock, NULL);
    im->arena = hs_arena_new(0);
    if (!im->arena || !(t->root = hs_arena_alloc(im->arena, sizeof(hs_kd_node)))) {
        hs_kd_free(t);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    }
    memset(t->root, 0, sizeof *t->root);
    void *root = NULL;
    hs_status st = ops->init(t, c, &im->ctx, &root, err);
    if (st != HS_OK) {
        hs_kd_free(t);
        return st;
    }
    if (p.lazy) {
        if (make_unbuilt(t, t->root, root, t->bounds, 0) != HS_OK) {
            ops->free_state(im->ctx, root);
            hs_kd_free(t);
            return hs_fail(err, HS_ERR_NOMEM, "out of memory");
        }
    } else {
        st = build_eager(t, root, c, err);
        if (st != HS_OK) {
            hs_kd_free(t);
            return st;
        }
    }
    t->build_seconds = hs_now() - t0;
    *out = t;
    return HS_OK;
}

/* Decides unbuilt node n (lock held). Everything applying a split needs
 * is reserved first (two pending records, the children's storage), so
 * that nothing can fail once decide() has consumed the node's state: a
 * failure before or in decide() leaves the node unbuilt with its state.
 * Only a method's bad decision (a bug) loses the state: the node is then
 * poisoned (state NULL) and keeps failing with HS_ERR_INTERNAL. */
static hs_status expand_locked(hs_kd_tree *t, hs_kd_node *n, hs_counters *c, hs_err *err) {
    struct hs_kd_impl *im = t->impl;
    pending *p = n->p.pending;
    if (!p->state)
        return hs_fail(err, HS_ERR_INTERNAL, "node failed to build before (a method's bug)");
    if (!pending_reserve(im, 2) || !hs_arena_reserve(im->arena, 2 * sizeof(hs_kd_node)))
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (expanding a node)");
    hs_kd_decision d;
    memset(&d, 0, sizeof d);
    hs_status st = im->ops->decide(im->ctx, p->state, p->vox, p->depth, c, &d, err);
    if (st != HS_OK) return st; /* the state was not consumed */
    st = check_decision(&d, p->vox, err);
    hs_kd_node *ch = NULL;
    if (st == HS_OK) {
        ch = apply(t, n, &d, p->depth, c);
        if (!d.leaf && !ch) /* the reservation makes this impossible */
            st = hs_fail(err, HS_ERR_INTERNAL, "reserved node storage was not there");
    }
    if (st != HS_OK) {
        if (!d.leaf) {
            im->ops->free_state(im->ctx, d.below);
            im->ops->free_state(im->ctx, d.above);
        }
        p->state = NULL;
        return st;
    }
    HS_COUNT(c, expansions, 1);
    t->unbuilt--;
    if (!d.leaf) {
        hs_aabb lo, hi;
        hs_aabb_split(p->vox, d.axis, d.pos, &lo, &hi);
        (void)make_unbuilt(t, &ch[0], d.below, lo, p->depth + 1); /* records reserved */
        (void)make_unbuilt(t, &ch[1], d.above, hi, p->depth + 1);
        publish_inner(n, d.axis);
    }
    pending_drop(im, p);
    return HS_OK;
}

hs_status hs_kd_expand_node(hs_kd_tree *t, hs_kd_node *n, hs_counters *c, uint32_t *kind,
                            hs_err *err) {
    uint32_t k = hs_kd_kind(n);
    if (k != HS_KD_UNBUILT) {
        *kind = k;
        return HS_OK;
    }
    struct hs_kd_impl *im = t->impl;
    hs_status st = HS_OK;
    pthread_mutex_lock(&im->lock);
    if (n->kind == HS_KD_UNBUILT) {
        double t0 = hs_now();
        st = expand_locked(t, n, c, err);
        t->expand_seconds += hs_now() - t0;
    }
    k = n->kind;
    pthread_mutex_unlock(&im->lock);
    *kind = k;
    return st;
}

uint32_t hs_kd_expand(hs_kd_tree *t, hs_kd_node *n, hs_counters *c) {
    uint32_t k;
    hs_err err;
    (void)hs_kd_expand_node(t, n, c, &k, &err);
    return k;
}

hs_status hs_kd_expand_all(hs_kd_tree *t, hs_counters *c, hs_err *err) {
    /* Same order as the eager driver: depth first, below child first. */
    hs_kd_node *stk[WALK_CAP(HS_KD_MAX_DEPTH)];
    size_t sp = 0;
    stk[sp++] = t->root;
    while (sp) {
        hs_kd_node *n = stk[--sp];
        uint32_t k;
        hs_status st = hs_kd_expand_node(t, n, c, &k, err);
        if (st != HS_OK) return st;
        if (hs_kd_is_inner(k)) {
            if (sp + 2 > WALK_CAP(t->params.max_depth))
                return hs_fail(err, HS_ERR_INTERNAL, "tree deeper than its depth cap");
            stk[sp++] = &n->p.child[1];
            stk[sp++] = &n->p.child[0];
        }
    }
    return HS_OK;
}

static void free_pending(hs_kd_tree *t, hs_kd_node *n) {
    for (;;) {
        if (n->kind == HS_KD_UNBUILT) {
            pending *p = n->p.pending;
            t->impl->ops->free_state(t->impl->ctx, p->state);
            pending_drop(t->impl, p);
            n->kind = HS_KD_LEAF;
            n->u.count = 0;
            return;
        }
        if (n->kind == HS_KD_LEAF) return;
        free_pending(t, &n->p.child[0]);
        n = &n->p.child[1];
    }
}

void hs_kd_free(hs_kd_tree *t) {
    if (!t) return;
    struct hs_kd_impl *im = t->impl;
    if (im) {
        if (t->root && t->unbuilt) free_pending(t, t->root);
        if (im->ops && im->ctx) im->ops->fini(im->ctx);
        while (im->spare) {
            pending *p = im->spare;
            im->spare = p->state;
            hs_free(p);
        }
        hs_arena_free(im->arena);
        pthread_mutex_destroy(&im->lock);
        hs_free(im);
    }
    hs_free(t);
}

hs_status hs_kd_count_distinct(const hs_kd_tree *t, uint64_t *out, hs_err *err) {
    uint32_t n = t->hier->ntris;
    uint8_t *seen = hs_trycalloc(n ? n : 1, 1);
    if (!seen) return hs_fail(err, HS_ERR_NOMEM, "out of memory (%u primitives)", n);
    uint64_t distinct = 0;
    const hs_kd_node *stk[WALK_CAP(HS_KD_MAX_DEPTH)];
    size_t sp = 0;
    stk[sp++] = t->root;
    while (sp) {
        const hs_kd_node *nd = stk[--sp];
        uint32_t k = hs_kd_kind(nd);
        if (k == HS_KD_LEAF) {
            for (uint32_t i = 0; i < nd->u.count; i++)
                if (!seen[nd->p.refs[i]]) {
                    seen[nd->p.refs[i]] = 1;
                    distinct++;
                }
        } else if (hs_kd_is_inner(k) && sp + 2 <= WALK_CAP(HS_KD_MAX_DEPTH)) {
            stk[sp++] = &nd->p.child[1];
            stk[sp++] = &nd->p.child[0];
        }
    }
    hs_free(seen);
    *out = distinct;
    return HS_OK;
}

uint64_t hs_kd_distinct_refs(const hs_kd_tree *t) {
    uint64_t v;
    hs_err err;
    return hs_kd_count_distinct(t, &v, &err) == HS_OK ? v : UINT64_MAX;
}
