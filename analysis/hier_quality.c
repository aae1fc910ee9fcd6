/* analysis/hier_quality.c: C_SAM and q of the input hierarchy as an
 * F_I-ary tree (see hier_quality.h). */
#include "hier_quality.h"

#include <math.h>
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
