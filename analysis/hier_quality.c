/* analysis/hier_quality.c: C_SAM and q of the input hierarchy as an
 * F_I-ary tree (see hier_quality.h). */
#include "hier_quality.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "metrics.h"

hs_status hs_hier_cost_get(const hs_hier *h, const hs_sah *s, hs_hier_cost *out, hs_err *err) {
    memset(out, 0, sizeof *out);
    if (!h || !h->nnodes || !h->ntris) return hs_fail(err, HS_ERR_INPUT, "empty hierarchy");
    /* C_SAM is linear in the per-node terms: sum over nodes of
     * P(node) (C_I [if it has child nodes] + K_I ndirect), P the product of
     * the child/parent area ratios from the root. Parents precede their
     * children (hs_hier layout), so one forward pass fills P. */
    double *prob = hs_trymalloc((size_t)h->nnodes * sizeof *prob);
    if (!prob) return hs_fail(err, HS_ERR_NOMEM, "out of memory (hierarchy cost)");
    prob[0] = 1.0;
    double inner = 0, leaf = 0;
    for (uint32_t i = 0; i < h->nnodes; i++) {
        const hs_hnode *nd = &h->nodes[i];
        if (nd->nchildren &&
            ((uint64_t)nd->child_first + nd->nchildren > h->nnodes || nd->child_first <= i)) {
            hs_free(prob);
            return hs_fail(err, HS_ERR_INPUT, "hierarchy node %u: children [%u, +%u) out of order",
                           i, nd->child_first, nd->nchildren);
        }
        double p = prob[i];
        if (nd->nchildren) inner += p;
        leaf += p * nd->ndirect;
        double a = hs_aabb_area(nd->box);
        for (uint32_t c = 0; c < nd->nchildren; c++) {
            uint32_t k = nd->child_first + c;
            double r = a > 0 ? hs_aabb_area(h->nodes[k].box) / a : 1.0;
            prob[k] = p * (r < 1.0 ? r : 1.0);
        }
    }
    hs_free(prob);
    out->sah = *s;
    out->inner_part = s->c_i * inner;
    out->leaf_part = s->k_i * leaf;
    out->c_sam = out->inner_part + out->leaf_part;
    out->n = h->ntris;
    out->fanout = h->fanout_max >= 2 ? h->fanout_max : 2.0;
    out->q = hs_quality(out->c_sam, s->k_i, out->n, out->fanout);
    out->q_binary = hs_quality(out->c_sam, s->k_i, out->n, 2.0);
    return HS_OK;
}

hs_status hs_hier_cost_terms(const hs_hier *h, const hs_sah *s, double *prob, double *self,
                             double *sub, hs_err *err) {
    if (!h || !h->nnodes || !h->ntris) return hs_fail(err, HS_ERR_INPUT, "empty hierarchy");
    prob[0] = 1.0;
    for (uint32_t i = 0; i < h->nnodes; i++) {
        const hs_hnode *nd = &h->nodes[i];
        if (nd->nchildren &&
            ((uint64_t)nd->child_first + nd->nchildren > h->nnodes || nd->child_first <= i))
            return hs_fail(err, HS_ERR_INPUT, "hierarchy node %u: children [%u, +%u) out of order",
                           i, nd->child_first, nd->nchildren);
        double p = prob[i];
        self[i] = p * ((nd->nchildren ? s->c_i : 0.0) + s->k_i * nd->ndirect);
        double a = hs_aabb_area(nd->box);
        for (uint32_t c = 0; c < nd->nchildren; c++) {
            uint32_t k = nd->child_first + c;
            double r = a > 0 ? hs_aabb_area(h->nodes[k].box) / a : 1.0;
            prob[k] = p * (r < 1.0 ? r : 1.0);
        }
    }
    if (sub) {
        /* children follow their parent: one backward pass sums subtrees */
        memcpy(sub, self, (size_t)h->nnodes * sizeof *sub);
        for (uint32_t i = h->nnodes; i-- > 1;) sub[h->nodes[i].parent] += sub[i];
    }
    return HS_OK;
}

double hs_hier_q_one_leaf(double n) { return n >= 2 ? pow(2.0, -1.0 / log2(n)) : NAN; }

void hs_hier_node_name(const hs_hier *h, const hs_scene *s, uint32_t i, char *out, size_t cap) {
    if (!cap) return;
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

void hs_hier_node_path(const hs_hier *h, const hs_scene *s, uint32_t i, char *out, size_t cap) {
    if (!cap) return;
    /* the root and the deepest 62 ancestors; deeper chains show "/..." */
    uint32_t chain[63];
    unsigned m = 0;
    int cut = 0;
    for (uint32_t k = i; k != HS_NONE; k = h->nodes[k].parent) {
        if (m == 62 && h->nodes[k].parent != HS_NONE) {
            cut = 1;
            continue;
        }
        chain[m++] = k;
    }
    out[0] = 0;
    size_t len = 0;
    for (unsigned j = m; j-- > 0;) {
        char nm[96];
        hs_hier_node_name(h, s, chain[j], nm, sizeof nm);
        int wr = snprintf(out + len, cap - len, "%s/%s", cut && j == m - 2 ? "/..." : "", nm);
        if (wr < 0 || (size_t)wr >= cap - len) {
            if (cap > 4) memcpy(out + cap - 4, "...", 4);
            return;
        }
        len += (size_t)wr;
    }
}
