/* analysis/audit.c: the input scene graph's quality report (audit.h,
 * docs/audit.md): figures of the hierarchy, the duplicate search, the
 * measured build, verdict and fixes. The build sample is audit_sample.c's,
 * the table and JSON audit_out.c's. */
#include "audit.h"

#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/metrics.h"
#include "scenes/progress.h"

void hs_audit_opts_default(hs_audit_opts *o) {
    memset(o, 0, sizeof *o);
    o->hier = hs_accel_builder_find("kd", "hier-scan");
    o->soup = hs_accel_builder_find("kd", "scan");
    if (o->hier) hs_accel_params_default(o->hier, &o->params);
    o->build_n = 250000;
    o->worst = 5;
    o->dq_max = 0.01;
    o->work_max = 0.95;
    o->q_margin = 0.02;
    o->flat_max = 0.5;
    o->border_work = 0.03;
    o->border_dq = 0.002;
    o->mesh_group = 64;
}

/* ==== worst lists ======================================================= */

/* Inserts node i with value v into list l (descending, at most k). */
static void rank(hs_audit_node *l, unsigned *len, unsigned k, uint32_t i, double v) {
    if (!(v > 0)) return;
    if (*len == k && !(v > l[k - 1].value)) return;
    unsigned p = *len < k ? (*len)++ : k - 1;
    while (p > 0 && l[p - 1].value < v) {
        l[p] = l[p - 1];
        p--;
    }
    memset(&l[p], 0, sizeof l[p]);
    l[p].node = i;
    l[p].value = v;
}

/* ==== duplicates ======================================================== */

typedef struct tkey {
    uint64_t h;
    uint32_t t;
} tkey;

static int vless(hs_vec3 a, hs_vec3 b) {
    if (a.x != b.x) return a.x < b.x;
    if (a.y != b.y) return a.y < b.y;
    return a.z < b.z;
}

/* The triangle's vertices in lexicographic order (so that a rotated or
 * mirrored copy of the same three points compares equal). */
static void canon(const hs_tri *t, hs_vec3 v[3]) {
    v[0] = t->v[0];
    v[1] = t->v[1];
    v[2] = t->v[2];
    hs_vec3 x;
    if (vless(v[1], v[0])) x = v[0], v[0] = v[1], v[1] = x;
    if (vless(v[2], v[1])) x = v[1], v[1] = v[2], v[2] = x;
    if (vless(v[1], v[0])) x = v[0], v[0] = v[1], v[1] = x;
}

static uint64_t mix(uint64_t h, float f) {
    uint32_t b;
    if (f == 0) f = 0; /* -0 and +0 are the same point */
    memcpy(&b, &f, sizeof b);
    h ^= b;
    h *= 0x100000001b3ull;
    return h ^ (h >> 29);
}

static int tkey_cmp(const void *a, const void *b) {
    const tkey *x = a, *y = b;
    if (x->h != y->h) return x->h < y->h ? -1 : 1;
    return x->t < y->t ? -1 : x->t > y->t;
}

static int same_tri(const hs_tri *a, const hs_tri *b) {
    hs_vec3 u[3], v[3];
    canon(a, u);
    canon(b, v);
    for (int k = 0; k < 3; k++)
        if (u[k].x != v[k].x || u[k].y != v[k].y || u[k].z != v[k].z) return 0;
    return 1;
}

/* Counts triangles equal to an earlier one into *dups and per owner node
 * into cnt[]. */
static hs_status find_duplicates(const hs_hier *h, const uint32_t *owner, uint32_t *cnt,
                                 uint64_t *dups, hs_err *err) {
    tkey *k = hs_trymalloc((size_t)h->ntris * sizeof *k);
    if (!k) return hs_fail(err, HS_ERR_NOMEM, "out of memory (duplicate search)");
    for (uint32_t t = 0; t < h->ntris; t++) {
        hs_vec3 v[3];
        canon(&h->tris[t], v);
        uint64_t x = 0xcbf29ce484222325ull;
        for (int j = 0; j < 3; j++) x = mix(mix(mix(x, v[j].x), v[j].y), v[j].z);
        k[t].h = x;
        k[t].t = t;
    }
    qsort(k, h->ntris, sizeof *k, tkey_cmp);
    *dups = 0;
    for (uint32_t i = 0, j; i < h->ntris; i = j) {
        for (j = i + 1; j < h->ntris && k[j].h == k[i].h; j++) {
            /* equal hashes of different triangles are counted only when the
             * triangles are equal: compare with the run's first */
            if (same_tri(&h->tris[k[i].t], &h->tris[k[j].t])) {
                (*dups)++;
                cnt[owner[k[j].t]]++;
            }
        }
    }
    hs_free(k);
    return HS_OK;
}

/* ==== the measured build ================================================ */

static hs_status build_one(const hs_accel_builder *b, const hs_accel_params *p0, const hs_hier *h,
                           hs_audit_build *r, hs_err *err) {
    hs_accel_params p;
    hs_accel_params_default(b, &p);
    p.sah = p0->sah;
    if (b->options & HS_AOPT_A) p.a = p0->a;
    if (b->options & HS_AOPT_ORDER) p.order = p0->order;
    if (b->options & HS_AOPT_SAMPLES) p.samples = p0->samples;
    if (b->options & HS_AOPT_DIG) p.dig = p0->dig;
    p.max_depth = p0->max_depth;
    p.lazy = 0;
    hs_counters c;
    memset(&c, 0, sizeof c);
    hs_accel *t = NULL;
    double t0 = hs_now();
    hs_status st = hs_accel_build(b, h, &p, &c, &t, err);
    r->seconds = hs_now() - t0;
    if (st != HS_OK) return st;
    hs_kd_cost k;
    st = hs_metrics_cost(t, &p.sah, &k, err);
    hs_accel_free(t);
    if (st != HS_OK) return st;
    r->builder = b->name;
    r->c_sam = k.c_sam;
    r->q = k.q;
    r->work = hs_counters_work(&c);
    r->nodes = c.nodes;
    r->fallbacks = c.fallbacks;
    r->cut_max = c.cut_max;
    return HS_OK;
}

/* ==== figures =========================================================== */

/* C_SAM / P(node) of mesh node i with its direct triangles grouped by K in
 * index order, over its cost as it is (K_I ndirect): < 1 when the groups
 * are compact (--mesh-group helps), about 1 or more when the file's
 * triangle order is not spatial. */
static double group_gain(const hs_hier *h, const hs_sah *s, uint32_t i, unsigned K) {
    const hs_hnode *nd = &h->nodes[i];
    double a = hs_aabb_area(nd->box);
    if (!(a > 0) || nd->ndirect <= K) return NAN;
    double c = s->c_i;
    for (uint32_t g = 0; g < nd->ndirect; g += K) {
        uint32_t e = g + K < nd->ndirect ? g + K : nd->ndirect;
        hs_aabb b = hs_aabb_empty();
        for (uint32_t t = g; t < e; t++)
            b = hs_aabb_union(b, hs_tri_bounds(&h->tris[nd->prim_first + t]));
        double r = hs_aabb_area(b) / a;
        c += (r < 1 ? r : 1) * s->k_i * (e - g);
    }
    return c / (s->k_i * nd->ndirect);
}

static double overlap_of(const hs_hier *h, uint32_t i, uint32_t *big, double *big_r) {
    const hs_hnode *nd = &h->nodes[i];
    double a = hs_aabb_area(nd->box), sum = 0;
    *big = HS_NONE;
    *big_r = 0;
    if (nd->nchildren < 2 || !(a > 0)) return 0;
    for (uint32_t c = 0; c < nd->nchildren; c++) {
        double r = hs_aabb_area(h->nodes[nd->child_first + c].box) / a;
        sum += r;
        if (r > *big_r) *big_r = r, *big = nd->child_first + c;
    }
    return sum;
}

static void fill(hs_audit_node *e, const hs_hier *h, const hs_scene *s, const double *self,
                 const double *sub, double csam) {
    const hs_hnode *nd = &h->nodes[e->node];
    e->fanout = nd->nchildren + nd->ndirect;
    e->nchildren = nd->nchildren;
    e->ndirect = nd->ndirect;
    e->nprims = nd->nprims;
    e->depth = nd->depth;
    e->kind = nd->kind;
    e->self_share = self[e->node] / csam;
    e->sub_share = sub[e->node] / csam;
    uint32_t big;
    double br;
    e->overlap = overlap_of(h, e->node, &big, &br);
    hs_hier_node_name(h, s, e->node, e->name, sizeof e->name);
    hs_hier_node_path(h, s, e->node, e->path, sizeof e->path);
    if (big != HS_NONE && e->overlap > 1) {
        char nm[96];
        hs_hier_node_name(h, s, big, nm, sizeof nm);
        snprintf(e->note, sizeof e->note, "largest child %s spans %.0f%% of its area", nm,
                 100 * br);
    }
}

static const char *kind_name(unsigned k) {
    return k == HS_HNODE_MESH ? "mesh" : k == HS_HNODE_GROUP ? "group" : "node";
}

static void add_fix(hs_audit *a, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void add_fix(hs_audit *a, const char *fmt, ...) {
    if (a->nfix >= HS_AUDIT_FIXES) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(a->fix[a->nfix++], sizeof a->fix[0], fmt, ap);
    va_end(ap);
}

#define TRY(e)                              \
    do {                                    \
        if ((st = (e)) != HS_OK) goto done; \
    } while (0)

hs_status hs_audit_run(const hs_audit_opts *o, const hs_hier *h, const hs_scene *s, hs_audit *a,
                       hs_err *err) {
    memset(a, 0, sizeof *a);
    if (!o->hier || !o->soup) return hs_fail(err, HS_ERR_INPUT, "no builder given");
    if (!(o->hier->options & HS_AOPT_A))
        return hs_fail(err, HS_ERR_INPUT, "builder '%s' does not build from the hierarchy",
                       o->hier->name);
    if (!o->worst || o->worst > HS_AUDIT_WORST)
        return hs_fail(err, HS_ERR_INPUT, "--worst must lie in [1, %d]", HS_AUDIT_WORST);
    if (!h || h->ntris < 2 || !h->nnodes)
        return hs_fail(err, HS_ERR_INPUT, "the hierarchy needs 2 triangles at least");
    a->opts = *o;
    double t0 = hs_now();
    hs_status st = HS_OK;
    const hs_sah *sah = &o->params.sah;
    hs_prog meter;
    hs_prog_init_steps(&meter, "audit", o->build_n ? 5 : 3, !o->progress);
    size_t nn = h->nnodes;
    double *prob = hs_trymalloc(nn * sizeof *prob), *self = hs_trymalloc(nn * sizeof *self),
           *sub = hs_trymalloc(nn * sizeof *sub);
    uint32_t *run = hs_trymalloc(nn * sizeof *run), *cnt = hs_trycalloc(nn, sizeof *cnt),
             *owner = hs_trymalloc((size_t)h->ntris * sizeof *owner);
    hs_hier *sample = NULL;
    if (!prob || !self || !sub || !run || !cnt || !owner) {
        st = hs_fail(err, HS_ERR_NOMEM, "out of memory (audit)");
        goto done;
    }
    hs_prog_phase(&meter, "hierarchy cost");
    TRY(hs_hier_cost_get(h, sah, &a->cost, err));
    TRY(hs_hier_cost_terms(h, sah, prob, self, sub, err));
    a->n = h->ntris;
    a->nodes = h->nnodes;
    a->depth_max = h->depth_max;
    a->fanout_max = h->fanout_max;
    a->q_one_leaf = hs_hier_q_one_leaf(a->n);
    a->nworst = o->worst;
    unsigned lc = 0, lf = 0, lo = 0;
    double fsum = 0, osum = 0, owsum = 0, owp = 0;
    a->chain_node = a->dup_node = a->degen_node = HS_NONE;
    for (uint32_t i = 0; i < h->nnodes; i++) {
        const hs_hnode *nd = &h->nodes[i];
        uint32_t f = nd->nchildren + nd->ndirect;
        for (uint32_t t = 0; t < nd->ndirect; t++) owner[nd->prim_first + t] = i;
        if (f) {
            a->inner++;
            fsum += f;
            int k = 0;
            while (k + 1 < HS_HIER_HIST && (f >> (k + 1))) k++;
            a->fanout_hist[k]++;
        }
        double share = (double)f / h->ntris;
        if (share > a->flat_share) a->flat_share = share, a->flat_node = i;
        int one = nd->nchildren == 1 && nd->ndirect == 0;
        run[i] = one ? (nd->parent != HS_NONE ? run[nd->parent] : 0) + 1 : 0;
        a->chain_nodes += (uint32_t)one;
        if (run[i] > a->chain_max) a->chain_max = run[i], a->chain_node = i;
        uint32_t big;
        double br, ov = overlap_of(h, i, &big, &br);
        if (nd->nchildren >= 2) {
            a->overlap_nodes++;
            osum += ov;
            owsum += prob[i] * ov;
            owp += prob[i];
            if (ov > a->overlap_max) a->overlap_max = ov;
        }
        rank(a->by_cost, &lc, o->worst, i, self[i]);
        rank(a->by_fanout, &lf, o->worst, i, f);
        rank(a->by_overlap, &lo, o->worst, i, ov);
    }
    a->fanout_mean = a->inner ? fsum / a->inner : 0;
    a->overlap_mean = a->overlap_nodes ? osum / a->overlap_nodes : 0;
    a->overlap_weighted = owp > 0 ? owsum / owp : 0;
    double csam = a->cost.c_sam > 0 ? a->cost.c_sam : 1;
    for (unsigned j = 0; j < lc; j++) {
        fill(&a->by_cost[j], h, s, self, sub, csam);
        a->by_cost[j].value = a->by_cost[j].self_share;
    }
    for (unsigned j = 0; j < lf; j++) fill(&a->by_fanout[j], h, s, self, sub, csam);
    for (unsigned j = 0; j < lo; j++) fill(&a->by_overlap[j], h, s, self, sub, csam);
    for (unsigned j = 0; j < lc; j++) {
        hs_audit_node *e = &a->by_cost[j];
        double g = group_gain(h, sah, e->node, o->mesh_group);
        if (g == g)
            snprintf(e->note, sizeof e->note,
                     "its %u direct triangles in groups of %u (index order) would cost %.0f%% of "
                     "what they do",
                     e->ndirect, o->mesh_group, 100 * g);
    }
    /* triangles: degenerate, non-finite, duplicates */
    hs_prog_phase(&meter, "triangles");
    for (uint32_t t = 0; t < h->ntris; t++) {
        const hs_tri *tr = &h->tris[t];
        int fin = 1;
        for (int v = 0; v < 3; v++)
            fin &= isfinite(tr->v[v].x) && isfinite(tr->v[v].y) && isfinite(tr->v[v].z);
        a->non_finite += (uint32_t)!fin;
        if (hs_tri_degenerate(tr)) {
            a->degenerate++;
            cnt[owner[t]]++;
        }
    }
    for (uint32_t i = 0; i < h->nnodes; i++)
        if (cnt[i] > a->degen_node_count) a->degen_node_count = cnt[i], a->degen_node = i;
    memset(cnt, 0, nn * sizeof *cnt);
    hs_prog_phase(&meter, "duplicates");
    TRY(find_duplicates(h, owner, cnt, &a->duplicates, err));
    for (uint32_t i = 0; i < h->nnodes; i++)
        if (cnt[i] > a->dup_node_count) a->dup_node_count = cnt[i], a->dup_node = i;
    /* the measured build */
    if (o->build_n) {
        /* thin by k = n / build_n: every k1-th node holding triangles and
         * every k2-th of its triangles, k1 k2 >= k, k1 about sqrt(k) (see
         * docs/audit.md: thinning only the triangles shrinks the mesh leaves
         * against n and flatters the hierarchy; thinning only the nodes
         * does the opposite) */
        uint64_t k = (h->ntris + o->build_n - 1) / o->build_n;
        uint32_t owners = 0;
        for (uint32_t i = 0; i < h->nnodes; i++) owners += h->nodes[i].ndirect > 0;
        uint32_t k1 = 1, k2 = 1;
        if (k > 1) {
            k1 = (uint32_t)floor(sqrt((double)k));
            if (k1 > owners / 2) k1 = owners / 2 ? owners / 2 : 1;
            k2 = (uint32_t)((k + k1 - 1) / k1);
        }
        a->build_node_stride = k1;
        a->build_stride = k2;
        const hs_hier *bh = h;
        if (k > 1) {
            TRY(hs_audit_sample(h, k1, k2, &sample, err));
            bh = sample;
        }
        a->build_tris = bh->ntris;
        double tb = hs_now();
        hs_prog_phase(&meter, "from-hierarchy build");
        TRY(build_one(o->hier, &o->params, bh, &a->hier, err));
        hs_prog_phase(&meter, "soup build");
        TRY(build_one(o->soup, &o->params, bh, &a->soup, err));
        a->seconds_build = hs_now() - tb;
        a->built = 1;
        a->work_ratio = a->soup.work ? (double)a->hier.work / (double)a->soup.work : NAN;
        a->c_sam_ratio = a->soup.c_sam > 0 ? a->hier.c_sam / a->soup.c_sam : NAN;
        a->dq = a->hier.q - a->soup.q;
    }
    /* verdict */
    int q_ok = a->cost.q_binary <= a->q_one_leaf - o->q_margin;
    int flat_ok = a->flat_share <= o->flat_max;
    a->predicted_good = q_ok && flat_ok;
    if (a->built)
        a->measured_good = a->hier.fallbacks == 0 && a->dq <= o->dq_max &&
                           a->work_ratio <= o->work_max;
    a->good = a->built ? a->measured_good : a->predicted_good;
    /* near a limit the figures cannot tell (docs/audit.md: city sits at
     * work 0.91-0.95); the measurement decides there */
    a->borderline = a->built && a->hier.fallbacks == 0 &&
                    (fabs(a->work_ratio - o->work_max) <= o->border_work ||
                     fabs(a->dq - o->dq_max) <= o->border_dq);
    a->agree = !a->built || a->borderline || a->predicted_good == a->measured_good;
    {
        char pr[200], ms[240];
        if (a->predicted_good)
            snprintf(pr, sizeof pr,
                     "the figures predict a good build (q_binary %.4f < %.4f, "
                     "flattest node %.0f%% of n)",
                     a->cost.q_binary, a->q_one_leaf - o->q_margin, 100 * a->flat_share);
        else
            snprintf(pr, sizeof pr, "the figures predict a poor build (%s)",
                     !q_ok ? "q_binary at the one-leaf value: the grouping spares a ray nothing"
                           : "one node holds most of the triangles below one fanout");
        if (a->built)
            snprintf(ms, sizeof ms,
                     "measured on %u triangles: %s q' %.4f vs %s %.4f, work %.2fx, safety net %llu",
                     a->build_tris, a->hier.builder, a->hier.q, a->soup.builder, a->soup.q,
                     a->work_ratio, (unsigned long long)a->hier.fallbacks);
        else
            snprintf(ms, sizeof ms, "not measured (--build-n 0)");
        snprintf(a->reason, sizeof a->reason, "%s; %s%s", pr, ms,
                 !a->agree ? "; the prediction and the measurement DISAGREE"
                 : a->borderline && a->predicted_good != a->measured_good
                     ? "; borderline: the measurement, near a limit, decides"
                 : a->borderline ? "; borderline (near a limit)"
                                 : "");
    }
    /* fixes */
    char nm[96], path[320];
    if (!flat_ok) {
        hs_hier_node_path(h, s, a->flat_node, path, sizeof path);
        const hs_hnode *nd = &h->nodes[a->flat_node];
        if (nd->ndirect >= nd->nchildren)
            add_fix(a,
                    "%s holds %u of the %u triangles directly in one %s: split it spatially or "
                    "use --mesh-group %u",
                    path, nd->ndirect, a->n, kind_name(nd->kind), o->mesh_group);
        else
            add_fix(a, "%s has %u child nodes (%.0f%% of n): group them spatially", path,
                    nd->nchildren, 100 * a->flat_share);
    }
    for (unsigned j = 0; j < lc && j < 3; j++) {
        const hs_audit_node *e = &a->by_cost[j];
        if (e->self_share < 0.1) break;
        if (e->ndirect > 4 * o->params.a) {
            double g = group_gain(h, sah, e->node, o->mesh_group);
            if (g < 0.5)
                add_fix(a,
                        "%s holds %u triangles directly in one %s (%.0f%% of the hierarchy's "
                        "C_SAM): split it or use --mesh-group %u (its cost would drop to "
                        "%.0f%%)",
                        e->path, e->ndirect, kind_name(e->kind), 100 * e->self_share, o->mesh_group,
                        100 * g);
            else
                add_fix(a,
                        "%s holds %u triangles directly in one %s (%.0f%% of the hierarchy's "
                        "C_SAM) and their file order is not spatial (--mesh-group %u would "
                        "keep %.0f%%): split it spatially",
                        e->path, e->ndirect, kind_name(e->kind), 100 * e->self_share, o->mesh_group,
                        100 * g);
        } else if (e->nchildren) {
            add_fix(a,
                    "%s costs %.0f%% of the hierarchy's C_SAM by itself: its children "
                    "overlap (sum of areas %.1fx its own)",
                    e->path, 100 * e->self_share, e->overlap);
        }
    }
    if (flat_ok && lf && a->by_fanout[0].nchildren > 4 * o->params.a) {
        const hs_audit_node *e = &a->by_fanout[0];
        add_fix(a,
                "%s has %u child nodes: group them spatially (a from-hierarchy build's cut "
                "at the top is then about a = %u elements, not %u)",
                e->path, e->nchildren, o->params.a, e->nchildren);
    }
    if (!q_ok && !flat_ok) /* one node holds the scene: nothing is grouped to blame */
        add_fix(a,
                "the hierarchy is no better than one leaf over its %u triangles (q_binary "
                "%.4f, one leaf %.4f): it has no structure below the flat node above, so "
                "the fix above is the one",
                a->n, a->cost.q_binary, a->q_one_leaf);
    else if (!q_ok)
        add_fix(a,
                "the hierarchy is no better than one leaf over its %u triangles (q_binary "
                "%.4f, one leaf %.4f; sibling overlap %.1f weighted): its nodes group "
                "triangles that lie far apart: regroup them spatially (e.g. one node per "
                "object, or a BVH over the meshes)",
                a->n, a->cost.q_binary, a->q_one_leaf, a->overlap_weighted);
    if (a->by_overlap[0].value > 2 * cbrt((double)a->by_overlap[0].nchildren) + 1 && lo) {
        const hs_audit_node *e = &a->by_overlap[0];
        add_fix(a,
                "the children of %s overlap: their areas sum to %.1fx its own (%s): regroup "
                "them spatially",
                e->path, e->overlap, e->note[0] ? e->note : "");
    }
    if (a->chain_max >= 8) {
        hs_hier_node_path(h, s, a->chain_node, path, sizeof path);
        add_fix(a, "%u nodes of fanout 1 (longest chain %u, ending at %s): collapse them",
                a->chain_nodes, a->chain_max, path);
    }
    if (a->duplicates) {
        hs_hier_node_path(h, s, a->dup_node, path, sizeof path);
        add_fix(a, "%llu triangles duplicate others (%llu of them under %s): remove the copies",
                (unsigned long long)a->duplicates, (unsigned long long)a->dup_node_count, path);
    }
    if (a->degenerate) {
        hs_hier_node_path(h, s, a->degen_node, path, sizeof path);
        add_fix(a, "%u zero-area triangles (%llu of them under %s): remove them", a->degenerate,
                (unsigned long long)a->degen_node_count, path);
    }
    (void)nm;
    a->seconds = hs_now() - t0;
done:
    hs_prog_end(&meter);
    hs_hier_free(sample);
    hs_free(prob);
    hs_free(self);
    hs_free(sub);
    hs_free(run);
    hs_free(cnt);
    hs_free(owner);
    return st;
}
