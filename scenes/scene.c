/* scenes/scene.c: scene model storage, validation, transforms, statistics. */
#include "scene.h"

#include <math.h>
#include <string.h>

hs_scene *hs_scene_new(void) { return hs_trycalloc(1, sizeof(hs_scene)); }

void hs_scene_free(hs_scene *s) {
    if (!s) return;
    for (uint32_t i = 0; i < s->nmeshes; i++) {
        hs_free(s->meshes[i].name);
        hs_free(s->meshes[i].pos);
        hs_free(s->meshes[i].idx);
    }
    for (uint32_t i = 0; i < s->nnodes; i++) {
        hs_free(s->nodes[i].name);
        hs_free(s->nodes[i].children);
    }
    for (uint32_t i = 0; i < s->nviews; i++) hs_free(s->views[i].name);
    hs_free(s->meshes);
    hs_free(s->nodes);
    hs_free(s->roots);
    hs_free(s->views);
    hs_free(s->family);
    hs_free(s);
}

/* Grows *arr (elements of size esz) so that it holds at least need. */
static int grow(void **arr, uint32_t *cap, uint32_t need, size_t esz) {
    if (need <= *cap) return 1;
    uint64_t nc = *cap ? (uint64_t)*cap * 2 : 8;
    while (nc < need) nc *= 2;
    if (nc > UINT32_MAX - 1) nc = UINT32_MAX - 1;
    if (nc < need) return 0;
    void *p = hs_tryrealloc(*arr, (size_t)nc * esz);
    if (!p) return 0;
    *arr = p;
    *cap = (uint32_t)nc;
    return 1;
}

uint32_t hs_scene_add_mesh(hs_scene *s, const char *name, uint32_t nverts, float *pos,
                           uint32_t ntris, uint32_t *idx) {
    if (s->nmeshes == HS_NONE - 1 ||
        !grow((void **)&s->meshes, &s->cap_meshes, s->nmeshes + 1, sizeof(hs_mesh))) {
        hs_free(pos);
        hs_free(idx);
        return HS_NONE;
    }
    hs_mesh *m = &s->meshes[s->nmeshes];
    m->name = hs_strdup(name);
    m->nverts = nverts;
    m->ntris = ntris;
    m->pos = pos;
    m->idx = idx;
    return s->nmeshes++;
}

uint32_t hs_scene_add_node(hs_scene *s, const char *name, const double *mat, uint32_t mesh) {
    if (s->nnodes == HS_NONE - 1 ||
        !grow((void **)&s->nodes, &s->cap_nodes, s->nnodes + 1, sizeof(hs_node)))
        return HS_NONE;
    hs_node *n = &s->nodes[s->nnodes];
    memset(n, 0, sizeof *n);
    n->name = hs_strdup(name);
    if (mat)
        memcpy(n->m, mat, sizeof n->m);
    else
        hs_mat_identity(n->m);
    n->mesh = mesh;
    return s->nnodes++;
}

hs_status hs_scene_add_child(hs_scene *s, uint32_t parent, uint32_t child) {
    if (parent >= s->nnodes) return HS_ERR_INPUT;
    hs_node *p = &s->nodes[parent];
    if (!grow((void **)&p->children, &p->cap, p->nchildren + 1, sizeof(uint32_t)))
        return HS_ERR_NOMEM;
    p->children[p->nchildren++] = child;
    return HS_OK;
}

hs_status hs_scene_add_root(hs_scene *s, uint32_t node) {
    if (!grow((void **)&s->roots, &s->cap_roots, s->nroots + 1, sizeof(uint32_t)))
        return HS_ERR_NOMEM;
    s->roots[s->nroots++] = node;
    return HS_OK;
}

hs_status hs_scene_add_view(hs_scene *s, const hs_view *v) {
    if (!grow((void **)&s->views, &s->cap_views, s->nviews + 1, sizeof(hs_view)))
        return HS_ERR_NOMEM;
    hs_view *d = &s->views[s->nviews];
    *d = *v;
    d->name = hs_strdup(v->name ? v->name : "view");
    if (!d->name) return HS_ERR_NOMEM;
    s->nviews++;
    return HS_OK;
}

const hs_view *hs_scene_find_view(const hs_scene *s, const char *name) {
    for (uint32_t i = 0; i < s->nviews; i++)
        if (s->views[i].name && strcmp(s->views[i].name, name) == 0) return &s->views[i];
    return NULL;
}

/* ==== validation ====================================================== */

static hs_status check_cycles(const hs_scene *s, hs_err *err) {
    /* Iterative DFS with colours: 0 white, 1 on stack, 2 done. */
    uint8_t *col = hs_trycalloc(s->nnodes, 1);
    uint32_t *stk = hs_trymalloc(sizeof(uint32_t) * 2 * ((size_t)s->nnodes + 1));
    hs_status st = HS_OK;
    if (!col || !stk) {
        st = hs_fail(err, HS_ERR_NOMEM, "out of memory checking node graph");
        goto done;
    }
    for (uint32_t r = 0; r < s->nroots && st == HS_OK; r++) {
        uint32_t root = s->roots[r];
        if (col[root] == 2) continue;
        size_t sp = 0;
        stk[sp++] = root;
        stk[sp++] = 0;
        col[root] = 1;
        while (sp) {
            uint32_t node = stk[sp - 2], ci = stk[sp - 1];
            const hs_node *nd = &s->nodes[node];
            if (ci < nd->nchildren) {
                stk[sp - 1] = ci + 1;
                uint32_t c = nd->children[ci];
                if (col[c] == 1) {
                    st = hs_fail(err, HS_ERR_INPUT,
                                 "node graph has a cycle: node %u%s%s%s is "
                                 "its own ancestor (via node %u)",
                                 c, nd->name ? " (" : "", s->nodes[c].name ? s->nodes[c].name : "",
                                 nd->name ? ")" : "", node);
                    break;
                }
                if (col[c] == 0) {
                    col[c] = 1;
                    stk[sp++] = c;
                    stk[sp++] = 0;
                }
            } else {
                col[node] = 2;
                sp -= 2;
            }
        }
    }
done:
    hs_free(col);
    hs_free(stk);
    return st;
}

hs_status hs_scene_validate(const hs_scene *s, hs_err *err) {
    for (uint32_t i = 0; i < s->nmeshes; i++) {
        const hs_mesh *m = &s->meshes[i];
        if ((m->nverts && !m->pos) || (m->ntris && !m->idx))
            return hs_fail(err, HS_ERR_INPUT, "mesh %u has no data", i);
        for (uint64_t k = 0; k < 3ull * m->nverts; k++)
            if (!isfinite(m->pos[k]))
                return hs_fail(err, HS_ERR_INPUT,
                               "mesh %u%s%s%s: vertex %llu has a non-finite "
                               "coordinate (%g)",
                               i, m->name ? " (" : "", m->name ? m->name : "", m->name ? ")" : "",
                               (unsigned long long)(k / 3), (double)m->pos[k]);
        for (uint64_t k = 0; k < 3ull * m->ntris; k++)
            if (m->idx[k] >= m->nverts)
                return hs_fail(err, HS_ERR_INPUT,
                               "mesh %u%s%s%s: triangle %llu uses vertex %u "
                               "but the mesh has %u vertices",
                               i, m->name ? " (" : "", m->name ? m->name : "", m->name ? ")" : "",
                               (unsigned long long)(k / 3), m->idx[k], m->nverts);
    }
    for (uint32_t i = 0; i < s->nnodes; i++) {
        const hs_node *n = &s->nodes[i];
        if (n->mesh != HS_NONE && n->mesh >= s->nmeshes)
            return hs_fail(err, HS_ERR_INPUT, "node %u references mesh %u but there are %u", i,
                           n->mesh, s->nmeshes);
        for (int k = 0; k < 16; k++)
            if (!isfinite(n->m[k]))
                return hs_fail(err, HS_ERR_INPUT, "node %u has a non-finite transform", i);
        for (uint32_t c = 0; c < n->nchildren; c++)
            if (n->children[c] >= s->nnodes)
                return hs_fail(err, HS_ERR_INPUT, "node %u has child %u but there are %u nodes", i,
                               n->children[c], s->nnodes);
    }
    for (uint32_t r = 0; r < s->nroots; r++)
        if (s->roots[r] >= s->nnodes)
            return hs_fail(err, HS_ERR_INPUT, "scene root %u is node %u but there are %u nodes", r,
                           s->roots[r], s->nnodes);
    for (uint32_t v = 0; v < s->nviews; v++) {
        const hs_view *w = &s->views[v];
        for (int k = 0; k < 3; k++)
            if (!isfinite(w->eye[k]) || !isfinite(w->target[k]) || !isfinite(w->up[k]))
                return hs_fail(err, HS_ERR_INPUT, "view %u is not finite", v);
        if (!(w->fov_y > 0 && w->fov_y < 180))
            return hs_fail(err, HS_ERR_INPUT, "view %u has field of view %g (need 0 < fov < 180)",
                           v, w->fov_y);
    }
    return check_cycles(s, err);
}

/* ==== statistics ====================================================== */

/* The path-counted statistics when the graph reachable from the roots is a
 * forest (every reachable node on exactly one path: no shared node, no
 * repeated root), as most scenes without node instancing are: one
 * depth-first walk with a byte per node and a stack as deep as the graph,
 * where the general count below needs 21 bytes per node. Returns 0 (o's
 * path-counted fields partly filled) when a node is reached a second time,
 * or when out of memory. */
static int stats_forest(const hs_scene *s, hs_scene_stats *o) {
    uint8_t *seen = hs_trycalloc(s->nnodes ? s->nnodes : 1, 1);
    size_t cap = 64, sp = 0;
    uint32_t *stk = hs_trymalloc(2 * cap * sizeof(uint32_t));
    int forest = seen && stk;
    for (uint32_t r = 0; forest && r < s->nroots; r++) {
        uint32_t v = s->roots[r];
        for (;;) {
            /* Enter v: on one path only, at depth sp / 2 + 1. */
            if (seen[v]) {
                forest = 0;
                break;
            }
            seen[v] = 1;
            o->node_visits++;
            if (s->nodes[v].mesh != HS_NONE) {
                o->instances++;
                o->triangles += s->meshes[s->nodes[v].mesh].ntris;
            }
            if (sp + 2 > 2 * cap) {
                uint32_t *p = hs_tryrealloc(stk, 4 * cap * sizeof(uint32_t));
                if (!p) {
                    forest = 0;
                    break;
                }
                stk = p;
                cap *= 2;
            }
            stk[sp++] = v;
            stk[sp++] = 0;
            if (sp / 2 > o->depth) o->depth = (uint32_t)(sp / 2);
            /* Next node to enter: the next child of the deepest node that
             * has one left. */
            v = HS_NONE;
            while (sp) {
                const hs_node *n = &s->nodes[stk[sp - 2]];
                if (stk[sp - 1] < n->nchildren) {
                    v = n->children[stk[sp - 1]++];
                    break;
                }
                sp -= 2;
            }
            if (v == HS_NONE) break;
        }
    }
    hs_free(seen);
    hs_free(stk);
    return forest;
}

void hs_scene_stats_get(const hs_scene *s, hs_scene_stats *o) {
    memset(o, 0, sizeof *o);
    o->meshes = s->nmeshes;
    o->nodes = s->nnodes;
    o->views = s->nviews;
    for (uint32_t i = 0; i < s->nmeshes; i++) {
        o->mesh_triangles += s->meshes[i].ntris;
        o->vertices += s->meshes[i].nverts;
    }
    if (stats_forest(s, o)) return;
    o->triangles = o->instances = o->node_visits = 0;
    o->depth = 0;
    /* Paths to each node (DAG), in topological order from the roots. Counts
     * saturate at UINT64_MAX rather than wrap. */
    uint64_t *paths = hs_xcalloc(s->nnodes ? s->nnodes : 1, sizeof(uint64_t));
    uint32_t *indeg = hs_xcalloc(s->nnodes ? s->nnodes : 1, sizeof(uint32_t));
    uint32_t *depth = hs_xcalloc(s->nnodes ? s->nnodes : 1, sizeof(uint32_t));
    uint32_t *queue = hs_xmalloc(sizeof(uint32_t) * (s->nnodes ? s->nnodes : 1));
    uint8_t *reach = hs_xcalloc(s->nnodes ? s->nnodes : 1, 1);
    /* Mark reachable nodes, then in-degrees among reachable ones. */
    uint32_t qh = 0, qt = 0;
    for (uint32_t r = 0; r < s->nroots; r++)
        if (!reach[s->roots[r]]) {
            reach[s->roots[r]] = 1;
            queue[qt++] = s->roots[r];
        }
    while (qh < qt) {
        const hs_node *n = &s->nodes[queue[qh++]];
        for (uint32_t c = 0; c < n->nchildren; c++)
            if (!reach[n->children[c]]) {
                reach[n->children[c]] = 1;
                queue[qt++] = n->children[c];
            }
    }
    for (uint32_t i = 0; i < s->nnodes; i++)
        if (reach[i])
            for (uint32_t c = 0; c < s->nodes[i].nchildren; c++) indeg[s->nodes[i].children[c]]++;
    for (uint32_t r = 0; r < s->nroots; r++) {
        uint64_t p = paths[s->roots[r]] + 1;
        paths[s->roots[r]] = p ? p : UINT64_MAX;
        depth[s->roots[r]] = 1;
    }
    qh = qt = 0;
    for (uint32_t i = 0; i < s->nnodes; i++)
        if (reach[i] && indeg[i] == 0) queue[qt++] = i;
    while (qh < qt) {
        uint32_t i = queue[qh++];
        const hs_node *n = &s->nodes[i];
        uint64_t p = paths[i];
        o->node_visits = (o->node_visits + p < o->node_visits) ? UINT64_MAX : o->node_visits + p;
        if (depth[i] > o->depth) o->depth = depth[i];
        if (n->mesh != HS_NONE) {
            uint64_t t = s->meshes[n->mesh].ntris;
            o->instances = (o->instances + p < o->instances) ? UINT64_MAX : o->instances + p;
            if (t && p > (UINT64_MAX - o->triangles) / t)
                o->triangles = UINT64_MAX;
            else
                o->triangles += p * t;
        }
        for (uint32_t c = 0; c < n->nchildren; c++) {
            uint32_t k = n->children[c];
            uint64_t q = paths[k] + p;
            paths[k] = q < p ? UINT64_MAX : q;
            if (depth[i] + 1 > depth[k]) depth[k] = depth[i] + 1;
            if (--indeg[k] == 0) queue[qt++] = k;
        }
    }
    hs_free(paths);
    hs_free(indeg);
    hs_free(depth);
    hs_free(queue);
    hs_free(reach);
}
