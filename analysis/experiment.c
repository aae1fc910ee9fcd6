/* analysis/experiment.c: measured runs of builder configurations. */
#include "experiment.h"

#include <string.h>

#include "metrics.h"

uint64_t hs_distinct_hits(const hs_hit *hits, size_t m, uint32_t n) {
    uint8_t *seen = hs_trycalloc(n ? n : 1, 1);
    if (!seen) return 0;
    uint64_t d = 0;
    for (size_t i = 0; i < m; i++)
        if (hits[i].prim != HS_NONE && hits[i].prim < n && !seen[hits[i].prim]) {
            seen[hits[i].prim] = 1;
            d++;
        }
    hs_free(seen);
    return d;
}

hs_status hs_run_config(const hs_hier *h, const hs_accel_builder *b, const hs_accel_params *p,
                        const hs_view *v, uint32_t w, uint32_t hh, unsigned threads, hs_run *r,
                        hs_err *err) {
    memset(r, 0, sizeof *r);
    r->n = h->ntris;
    if (!b) return hs_fail(err, HS_ERR_INPUT, "no builder");
    hs_hit *hits = hs_trymalloc((size_t)w * hh * sizeof(hs_hit));
    if (!hits) return hs_fail(err, HS_ERR_NOMEM, "out of memory (%ux%u hits)", w, hh);
    hs_accel *a = NULL;
    double t0 = hs_now();
    hs_status st = hs_accel_build(b, h, p, &r->build, &a, err);
    r->setup_s = hs_now() - t0;
    if (st != HS_OK) {
        hs_free(hits);
        return st;
    }
    hs_counters c1;
    memset(&c1, 0, sizeof c1);
    hs_trace_stats s1, s2;
    st = hs_view_trace(a, v, w, hh, threads, NULL, NULL, &c1, &s1, err);
    if (st == HS_OK) st = hs_view_trace(a, v, w, hh, threads, hits, NULL, &r->trace, &s2, err);
    if (st == HS_OK) {
        /* The first trace's build share: its work fields (traversal fields
         * are not part of work). */
        hs_counters bw = c1;
        bw.rays = bw.nodes_visited = bw.tris_tested = bw.hits = 0;
        hs_counters_add(&r->build, &bw);
        hs_accel_stats as;
        hs_accel_stats_get(a, &as);
        r->trace1_s = s1.seconds;
        r->trace2_s = s2.seconds;
        r->trace_s = s2.seconds;
        r->expand_s = as.expand_seconds;
        r->build_s = r->setup_s + r->expand_s;
        r->rays = s2.rays;
        r->hits = s2.hits;
        r->nodes_per_ray = s2.rays ? (double)s2.nodes_visited / s2.rays : 0;
        r->tris_per_ray = s2.rays ? (double)s2.tris_tested / s2.rays : 0;
        r->nodes_built = as.nodes;
        r->complete = as.unbuilt == 0;
        r->v = hs_accel_distinct_refs(a);
        r->distinct_hit = hs_distinct_hits(hits, (size_t)w * hh, h->ntris);
        hs_kd_cost cost;
        st = hs_metrics_cost(a, &a->params.sah, &cost, err);
        r->c_sam = cost.c_sam;
    }
    hs_accel_free(a);
    hs_free(hits);
    return st;
}

void hs_run_json(const hs_run *r, FILE *f) {
    fprintf(f,
            "{\"n\":%u,\"build_s\":%.6f,\"trace_s\":%.6f,\"setup_s\":%.6f,\"expand_s\":%.6f,"
            "\"trace1_s\":%.6f,"
            "\"trace2_s\":%.6f,\"nodes_built\":%llu,\"v\":%llu,\"distinct_hit\":%llu,"
            "\"rays\":%llu,\"hits\":%llu,\"nodes_per_ray\":%.4f,\"tris_per_ray\":%.4f,"
            "\"c_sam\":%.6f,\"complete\":%s,\"work\":%llu,\"build\":",
            r->n, r->build_s, r->trace_s, r->setup_s, r->expand_s, r->trace1_s, r->trace2_s,
            (unsigned long long)r->nodes_built, (unsigned long long)r->v,
            (unsigned long long)r->distinct_hit, (unsigned long long)r->rays,
            (unsigned long long)r->hits, r->nodes_per_ray, r->tris_per_ray, r->c_sam,
            r->complete ? "true" : "false", (unsigned long long)hs_counters_work(&r->build));
    hs_counters_json(&r->build, f);
    fputc('}', f);
}
