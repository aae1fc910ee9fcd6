/* scenes/flatten.c: flattened copies of a scene (flatten.h). */
#include "flatten.h"

#include <string.h>

#include "hier.h"

#define MAX_INSTANCES (1ull << 26)
#define MAX_TRIANGLES (1ull << 30)

int hs_flatten_parse(const char *name, hs_flatten_mode *mode) {
    if (!strcmp(name, "instances"))
        *mode = HS_FLATTEN_INSTANCES;
    else if (!strcmp(name, "triangles"))
        *mode = HS_FLATTEN_TRIANGLES;
    else
        return 0;
    return 1;
}

static hs_status copy_common(const hs_scene *s, hs_scene *d, hs_err *err) {
    for (uint32_t v = 0; v < s->nviews; v++)
        if (hs_scene_add_view(d, &s->views[v]) != HS_OK)
            return hs_fail(err, HS_ERR_NOMEM, "out of memory (flatten: views)");
    if (s->family && !(d->family = hs_strdup(s->family)))
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (flatten)");
    d->seed = s->seed;
    d->requested_n = s->requested_n;
    d->occluded_tris = s->occluded_tris;
    return HS_OK;
}

/* Depth-first over the DAG below node n (parent world matrix pm): one
 * node per mesh instance under root. */
static int instances_rec(const hs_scene *s, hs_scene *d, uint32_t root, uint32_t n,
                         const double *pm) {
    const hs_node *nd = &s->nodes[n];
    double w[16];
    hs_mat_mul(pm, nd->m, w);
    if (nd->mesh != HS_NONE) {
        uint32_t k = hs_scene_add_node(d, nd->name, w, nd->mesh);
        if (k == HS_NONE || hs_scene_add_child(d, root, k) != HS_OK) return 0;
    }
    for (uint32_t c = 0; c < nd->nchildren; c++)
        if (!instances_rec(s, d, root, nd->children[c], w)) return 0;
    return 1;
}

static hs_status flatten_instances(const hs_scene *s, hs_scene *d, hs_err *err) {
    hs_scene_stats st;
    hs_scene_stats_get(s, &st);
    if (st.instances > MAX_INSTANCES)
        return hs_fail(err, HS_ERR_LIMIT, "flatten: %llu mesh instances (at most %llu)",
                       (unsigned long long)st.instances, MAX_INSTANCES);
    for (uint32_t m = 0; m < s->nmeshes; m++) {
        const hs_mesh *me = &s->meshes[m];
        float *pos = hs_trymalloc((size_t)me->nverts * 3 * sizeof *pos);
        uint32_t *idx = hs_trymalloc((size_t)me->ntris * 3 * sizeof *idx);
        if (pos && idx) {
            memcpy(pos, me->pos, (size_t)me->nverts * 3 * sizeof *pos);
            memcpy(idx, me->idx, (size_t)me->ntris * 3 * sizeof *idx);
        }
        if (!pos || !idx) {
            hs_free(pos);
            hs_free(idx);
            return hs_fail(err, HS_ERR_NOMEM, "out of memory (flatten: meshes)");
        }
        if (hs_scene_add_mesh(d, me->name, me->nverts, pos, me->ntris, idx) == HS_NONE)
            return hs_fail(err, HS_ERR_NOMEM, "out of memory (flatten: meshes)");
    }
    uint32_t root = hs_scene_add_node(d, "flat-root", NULL, HS_NONE);
    if (root == HS_NONE || hs_scene_add_root(d, root) != HS_OK)
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (flatten)");
    double id[16];
    hs_mat_identity(id);
    for (uint32_t r = 0; r < s->nroots; r++)
        if (!instances_rec(s, d, root, s->roots[r], id))
            return hs_fail(err, HS_ERR_NOMEM, "out of memory (flatten: nodes)");
    return HS_OK;
}

static hs_status flatten_triangles(const hs_scene *s, hs_scene *d, hs_err *err) {
    hs_scene_stats st;
    hs_scene_stats_get(s, &st);
    if (st.triangles > MAX_TRIANGLES)
        return hs_fail(err, HS_ERR_LIMIT, "flatten: %llu triangles (at most %llu in one mesh)",
                       (unsigned long long)st.triangles, MAX_TRIANGLES);
    hs_hier *h = NULL;
    hs_status rc = hs_hier_from_scene(s, NULL, &h, err);
    if (rc != HS_OK) return rc;
    uint32_t n = h->ntris;
    if (!n) {
        hs_hier_free(h);
        return hs_fail(err, HS_ERR_INPUT, "flatten: the scene has no triangles");
    }
    float *pos = hs_trymalloc((size_t)n * 9 * sizeof *pos);
    uint32_t *idx = hs_trymalloc((size_t)n * 3 * sizeof *idx);
    if (!pos || !idx) {
        hs_free(pos);
        hs_free(idx);
        hs_hier_free(h);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (flatten: %u triangles)", n);
    }
    for (uint32_t t = 0; t < n; t++)
        for (uint32_t v = 0; v < 3; v++) {
            pos[9 * (size_t)t + 3 * v + 0] = h->tris[t].v[v].x;
            pos[9 * (size_t)t + 3 * v + 1] = h->tris[t].v[v].y;
            pos[9 * (size_t)t + 3 * v + 2] = h->tris[t].v[v].z;
            idx[3 * (size_t)t + v] = 3 * t + v;
        }
    hs_hier_free(h);
    uint32_t me = hs_scene_add_mesh(d, "flattened", 3 * n, pos, n, idx);
    uint32_t root = me == HS_NONE ? HS_NONE : hs_scene_add_node(d, "flat-root", NULL, me);
    if (root == HS_NONE || hs_scene_add_root(d, root) != HS_OK)
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (flatten)");
    return HS_OK;
}

hs_status hs_scene_flatten(const hs_scene *s, hs_flatten_mode mode, hs_scene **out, hs_err *err) {
    *out = NULL;
    hs_scene *d = hs_scene_new();
    if (!d) return hs_fail(err, HS_ERR_NOMEM, "out of memory (flatten)");
    hs_status st = mode == HS_FLATTEN_TRIANGLES ? flatten_triangles(s, d, err)
                                                : flatten_instances(s, d, err);
    if (st == HS_OK) st = copy_common(s, d, err);
    if (st != HS_OK) {
        hs_scene_free(d);
        return st;
    }
    *out = d;
    return HS_OK;
}
