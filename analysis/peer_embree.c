/* analysis/peer_embree.c: Embree 3 rows of the bench (peer_embree.h). */
#include "peer_embree.h"

#include <embree3/rtcore.h>
#include <float.h>
#include <stdlib.h>
#include <string.h>

/* ==== rows ============================================================== */

enum { KIND_FLAT = 0, KIND_INST = 1, KIND_BVH = 2 };

static const char *const row_names[HS_EMBREE_ROWS] = {
    "embree-low",      "embree-medium",      "embree-high",
    "embree-inst-low", "embree-inst-medium", "embree-inst-high",
    "embree-bvh-low",  "embree-bvh-medium",  "embree-bvh-high"};

static int row_kind(unsigned i) { return (int)(i / 3); }
static enum RTCBuildQuality row_quality(unsigned i) {
    static const enum RTCBuildQuality q[3] = {RTC_BUILD_QUALITY_LOW, RTC_BUILD_QUALITY_MEDIUM,
                                              RTC_BUILD_QUALITY_HIGH};
    return q[i % 3];
}

const char *hs_embree_row_name(unsigned i) { return i < HS_EMBREE_ROWS ? row_names[i] : NULL; }
int hs_embree_row_traced(unsigned i) { return i < HS_EMBREE_ROWS && row_kind(i) != KIND_BVH; }
int hs_embree_row_has_cost(unsigned i) { return i < HS_EMBREE_ROWS && row_kind(i) == KIND_BVH; }

const char *hs_embree_version(void) { return RTC_VERSION_STRING; }

/* ==== device ============================================================ */

struct hs_embree {
    RTCDevice dev;
    int failed;
    char msg[200]; /* Embree's first error since the last check */
};

static void on_error(void *user, enum RTCError code, const char *str) {
    hs_embree *e = user;
    if (e->failed) return;
    e->failed = 1;
    snprintf(e->msg, sizeof e->msg, "Embree error %d: %s", (int)code, str ? str : "");
}

/* HS_ERR_INTERNAL with Embree's message if an error was reported. */
static hs_status check(hs_embree *e, const char *what, hs_err *err) {
    if (!e->failed) return HS_OK;
    e->failed = 0;
    return hs_fail(err, HS_ERR_INTERNAL, "%s: %s", what, e->msg);
}

hs_status hs_embree_open(hs_embree **out, hs_err *err) {
    *out = NULL;
    hs_embree *e = hs_trycalloc(1, sizeof *e);
    if (!e) return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    e->dev = rtcNewDevice("threads=1");
    if (!e->dev) {
        free(e);
        return hs_fail(err, HS_ERR_INTERNAL, "rtcNewDevice(\"threads=1\") failed (error %d)",
                       (int)rtcGetDeviceError(NULL));
    }
    rtcSetDeviceErrorFunction(e->dev, on_error, e);
    *out = e;
    return HS_OK;
}

void hs_embree_close(hs_embree *e) {
    if (!e) return;
    rtcReleaseDevice(e->dev);
    free(e);
}

/* ==== structures ======================================================== */

/* Nodes of the rtcBuildBVH rows, made by our callbacks in Embree's
 * thread-local allocator (freed with the RTCBVH). Binary: the build asks
 * for maxBranchingFactor 2. */
typedef struct bvh_node {
    uint32_t leaf; /* 0 */
    uint32_t nchildren;
    hs_aabb box[2];
    const void *child[2];
} bvh_node;
typedef struct bvh_leaf {
    uint32_t leaf; /* 1 */
    uint32_t nprims;
    uint32_t prim[]; /* primitive ids into h->tris */
} bvh_leaf;

struct hs_embree_accel {
    hs_embree *e;
    unsigned row;
    const hs_hier *h;
    hs_sah sah;
    RTCScene scene; /* commit rows: what is traced */
    RTCScene *meshes;
    uint32_t nmeshes;
    RTCBVH bvh; /* rtcBuildBVH rows */
    const void *root;
    struct RTCBuildPrimitive *prims;
    float **bufs; /* shared vertex and index buffers, freed last */
    uint32_t nbufs;
};

void hs_embree_free(hs_embree_accel *a) {
    if (!a) return;
    if (a->scene) rtcReleaseScene(a->scene);
    for (uint32_t i = 0; i < a->nmeshes; i++)
        if (a->meshes[i]) rtcReleaseScene(a->meshes[i]);
    free(a->meshes);
    if (a->bvh) rtcReleaseBVH(a->bvh);
    free(a->prims);
    for (uint32_t i = 0; i < a->nbufs; i++) free(a->bufs[i]);
    free(a->bufs);
    free(a);
}

/* A triangle geometry over shared buffers (vertices padded by one float:
 * Embree reads 16 bytes at the last vertex). */
static RTCGeometry tri_geometry(hs_embree *e, enum RTCBuildQuality q, const float *pos,
                                uint32_t nverts, const uint32_t *idx, uint32_t ntris) {
    RTCGeometry g = rtcNewGeometry(e->dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    if (!g) return NULL;
    rtcSetGeometryBuildQuality(g, q);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, pos, 0,
                               3 * sizeof(float), nverts);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, idx, 0,
                               3 * sizeof(uint32_t), ntris);
    rtcCommitGeometry(g);
    return g;
}

/* ---- flat: one geometry of the world-space triangles ----------------- */

static hs_status build_flat(hs_embree_accel *a, double *build_s, hs_err *err) {
    const hs_hier *h = a->h;
    size_t nv = (size_t)h->ntris * 3;
    float *pos = hs_trymalloc((nv * 3 + 1) * sizeof(float));
    uint32_t *idx = hs_trymalloc((nv + 1) * sizeof(uint32_t));
    a->bufs = hs_trycalloc(2, sizeof(float *));
    if (!pos || !idx || !a->bufs) {
        free(pos);
        free(idx);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory copying %u triangles", h->ntris);
    }
    a->bufs[a->nbufs++] = pos;
    a->bufs[a->nbufs++] = (float *)idx;
    for (uint32_t i = 0; i < h->ntris; i++)
        for (int k = 0; k < 3; k++) {
            pos[9 * (size_t)i + 3 * k + 0] = h->tris[i].v[k].x;
            pos[9 * (size_t)i + 3 * k + 1] = h->tris[i].v[k].y;
            pos[9 * (size_t)i + 3 * k + 2] = h->tris[i].v[k].z;
        }
    pos[nv * 3] = 0;
    for (size_t i = 0; i < nv; i++) idx[i] = (uint32_t)i;
    enum RTCBuildQuality q = row_quality(a->row);
    double t0 = hs_now();
    a->scene = rtcNewScene(a->e->dev);
    if (a->scene) {
        rtcSetSceneBuildQuality(a->scene, q);
        RTCGeometry g = tri_geometry(a->e, q, pos, (uint32_t)nv, idx, h->ntris);
        if (g) {
            rtcAttachGeometry(a->scene, g);
            rtcReleaseGeometry(g);
        }
        rtcCommitScene(a->scene);
    }
    *build_s = hs_now() - t0;
    return check(a->e, row_names[a->row], err);
}

/* ---- two-level: one scene per distinct mesh, instances on top -------- */

typedef struct inst {
    uint32_t mesh;
    float m[16]; /* world matrix, column-major */
} inst;

/* The mesh instances reached from s's roots with their world matrices
 * (depth first with an explicit stack: chains may be deep). */
static hs_status collect_instances(const hs_scene *s, inst **out, size_t *nout, hs_err *err) {
    typedef struct frame {
        uint32_t node;
        double m[16];
    } frame;
    size_t cap = 64, top = 0, ni = 0, icap = 64;
    frame *st = hs_trymalloc(cap * sizeof *st);
    inst *in = hs_trymalloc(icap * sizeof *in);
    hs_status rc = HS_OK;
    if (!st || !in) rc = HS_ERR_NOMEM;
    for (uint32_t r = 0; r < s->nroots && rc == HS_OK; r++) {
        st[0].node = s->roots[r];
        memcpy(st[0].m, s->nodes[s->roots[r]].m, sizeof st[0].m);
        top = 1;
        while (top && rc == HS_OK) {
            frame f = st[--top];
            const hs_node *nd = &s->nodes[f.node];
            if (nd->mesh != HS_NONE && s->meshes[nd->mesh].ntris) {
                if (ni == icap) {
                    inst *g = hs_tryrealloc(in, (icap *= 2) * sizeof *in);
                    if (!g) {
                        rc = HS_ERR_NOMEM;
                        break;
                    }
                    in = g;
                }
                in[ni].mesh = nd->mesh;
                for (int k = 0; k < 16; k++) in[ni].m[k] = (float)f.m[k];
                ni++;
            }
            for (uint32_t c = 0; c < nd->nchildren; c++) {
                if (top == cap) {
                    frame *g = hs_tryrealloc(st, (cap *= 2) * sizeof *st);
                    if (!g) {
                        rc = HS_ERR_NOMEM;
                        break;
                    }
                    st = g;
                }
                st[top].node = nd->children[c];
                hs_mat_mul(f.m, s->nodes[nd->children[c]].m, st[top].m);
                top++;
            }
        }
    }
    free(st);
    if (rc != HS_OK) {
        free(in);
        return hs_fail(err, rc, "out of memory collecting mesh instances");
    }
    if (ni > UINT32_MAX) {
        free(in);
        return hs_fail(err, HS_ERR_INPUT, "%zu mesh instances: Embree takes at most 2^32", ni);
    }
    *out = in;
    *nout = ni;
    return HS_OK;
}

static hs_status build_inst(hs_embree_accel *a, const hs_scene *s, double *build_s, hs_err *err) {
    inst *in = NULL;
    size_t ni = 0;
    hs_status st = collect_instances(s, &in, &ni, err);
    if (st != HS_OK) return st;
    a->nmeshes = s->nmeshes;
    a->meshes = hs_trycalloc(s->nmeshes ? s->nmeshes : 1, sizeof *a->meshes);
    a->bufs = hs_trycalloc(2 * (size_t)s->nmeshes + 1, sizeof(float *));
    char *used = hs_trycalloc(s->nmeshes ? s->nmeshes : 1, 1);
    if (!a->meshes || !a->bufs || !used) st = hs_fail(err, HS_ERR_NOMEM, "out of memory");
    for (size_t i = 0; i < ni && st == HS_OK; i++) used[in[i].mesh] = 1;
    /* Padded copies of the distinct meshes, outside the timed part. */
    float **pos = hs_trycalloc(s->nmeshes ? s->nmeshes : 1, sizeof *pos);
    uint32_t **idx = hs_trycalloc(s->nmeshes ? s->nmeshes : 1, sizeof *idx);
    if (st == HS_OK && (!pos || !idx)) st = hs_fail(err, HS_ERR_NOMEM, "out of memory");
    for (uint32_t m = 0; m < s->nmeshes && st == HS_OK; m++) {
        if (!used[m]) continue;
        const hs_mesh *me = &s->meshes[m];
        pos[m] = hs_trymalloc(((size_t)me->nverts * 3 + 1) * sizeof(float));
        idx[m] = hs_trymalloc(((size_t)me->ntris * 3 + 1) * sizeof(uint32_t));
        if (pos[m]) a->bufs[a->nbufs++] = pos[m];
        if (idx[m]) a->bufs[a->nbufs++] = (float *)idx[m];
        if (!pos[m] || !idx[m]) {
            st = hs_fail(err, HS_ERR_NOMEM, "out of memory copying mesh %u", m);
            break;
        }
        memcpy(pos[m], me->pos, (size_t)me->nverts * 3 * sizeof(float));
        pos[m][(size_t)me->nverts * 3] = 0;
        memcpy(idx[m], me->idx, (size_t)me->ntris * 3 * sizeof(uint32_t));
    }
    enum RTCBuildQuality q = row_quality(a->row);
    double t0 = hs_now();
    for (uint32_t m = 0; m < s->nmeshes && st == HS_OK; m++) {
        if (!used[m]) continue;
        const hs_mesh *me = &s->meshes[m];
        a->meshes[m] = rtcNewScene(a->e->dev);
        if (!a->meshes[m]) break;
        rtcSetSceneBuildQuality(a->meshes[m], q);
        RTCGeometry g = tri_geometry(a->e, q, pos[m], me->nverts, idx[m], me->ntris);
        if (!g) break;
        rtcAttachGeometry(a->meshes[m], g);
        rtcReleaseGeometry(g);
        rtcCommitScene(a->meshes[m]);
    }
    if (st == HS_OK && !a->e->failed) {
        a->scene = rtcNewScene(a->e->dev);
        if (a->scene) {
            rtcSetSceneBuildQuality(a->scene, q);
            for (size_t i = 0; i < ni && !a->e->failed; i++) {
                RTCGeometry g = rtcNewGeometry(a->e->dev, RTC_GEOMETRY_TYPE_INSTANCE);
                if (!g) break;
                rtcSetGeometryInstancedScene(g, a->meshes[in[i].mesh]);
                rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, in[i].m);
                rtcCommitGeometry(g);
                rtcAttachGeometry(a->scene, g);
                rtcReleaseGeometry(g);
            }
            rtcCommitScene(a->scene);
        }
    }
    *build_s = hs_now() - t0;
    free(pos);
    free(idx);
    free(used);
    free(in);
    if (st != HS_OK) return st;
    return check(a->e, row_names[a->row], err);
}

/* ---- rtcBuildBVH with our nodes --------------------------------------- */

static void *create_node(RTCThreadLocalAllocator al, unsigned int n, void *user) {
    (void)user;
    (void)n; /* <= maxBranchingFactor = 2 */
    bvh_node *b = rtcThreadLocalAlloc(al, sizeof *b, 16);
    if (b) memset(b, 0, sizeof *b);
    return b;
}
static void set_children(void *node, void **children, unsigned int n, void *user) {
    (void)user;
    bvh_node *b = node;
    b->nchildren = n < 2 ? n : 2;
    for (unsigned i = 0; i < b->nchildren; i++) b->child[i] = children[i];
}
static void set_bounds(void *node, const struct RTCBounds **bounds, unsigned int n, void *user) {
    (void)user;
    bvh_node *b = node;
    for (unsigned i = 0; i < n && i < 2; i++) {
        b->box[i].lo = (hs_vec3){bounds[i]->lower_x, bounds[i]->lower_y, bounds[i]->lower_z};
        b->box[i].hi = (hs_vec3){bounds[i]->upper_x, bounds[i]->upper_y, bounds[i]->upper_z};
    }
}
static void *create_leaf(RTCThreadLocalAllocator al, const struct RTCBuildPrimitive *p, size_t n,
                         void *user) {
    (void)user;
    bvh_leaf *l = rtcThreadLocalAlloc(al, sizeof *l + n * sizeof(uint32_t), 16);
    if (!l) return NULL;
    l->leaf = 1;
    l->nprims = (uint32_t)n;
    for (size_t i = 0; i < n; i++) l->prim[i] = p[i].primID;
    return l;
}

static void vset(hs_vec3 *v, unsigned d, float f) {
    if (d == 0)
        v->x = f;
    else if (d == 1)
        v->y = f;
    else
        v->z = f;
}

static float vget(hs_vec3 v, unsigned d) { return d == 0 ? v.x : d == 1 ? v.y : v.z; }

/* Spatial split of a reference (high quality), as Embree's own triangle
 * splitter does: the bounds of the triangle's vertices and edge crossings
 * on each side of the plane, intersected with the reference's current
 * bounds (so a reference only shrinks). A side the triangle misses
 * becomes the flat face of the current bounds at the plane. O(1). */
static void split_prim(const struct RTCBuildPrimitive *p, unsigned int dim, float pos,
                       struct RTCBounds *lb, struct RTCBounds *rb, void *user) {
    const hs_hier *h = user;
    const hs_tri *t = &h->tris[p->primID];
    hs_aabb b = {{p->lower_x, p->lower_y, p->lower_z}, {p->upper_x, p->upper_y, p->upper_z}};
    hs_aabb l = hs_aabb_empty(), r = hs_aabb_empty();
    for (int k = 0; k < 3; k++) {
        hs_vec3 v0 = t->v[k], v1 = t->v[(k + 1) % 3];
        float a0 = vget(v0, dim), a1 = vget(v1, dim);
        if (a0 <= pos) l = hs_aabb_add(l, v0);
        if (a0 >= pos) r = hs_aabb_add(r, v0);
        if ((a0 < pos && a1 > pos) || (a0 > pos && a1 < pos)) {
            float f = (pos - a0) / (a1 - a0);
            hs_vec3 c = {v0.x + f * (v1.x - v0.x), v0.y + f * (v1.y - v0.y),
                         v0.z + f * (v1.z - v0.z)};
            vset(&c, dim, pos);
            l = hs_aabb_add(l, c);
            r = hs_aabb_add(r, c);
        }
    }
    hs_aabb lh = b, rh = b;
    vset(&lh.hi, dim, pos);
    vset(&rh.lo, dim, pos);
    l = hs_aabb_intersect(l, lh);
    r = hs_aabb_intersect(r, rh);
    if (hs_aabb_is_empty(l)) {
        l = lh;
        vset(&l.lo, dim, pos);
    }
    if (hs_aabb_is_empty(r)) {
        r = rh;
        vset(&r.hi, dim, pos);
    }
    *lb = (struct RTCBounds){l.lo.x, l.lo.y, l.lo.z, 0, l.hi.x, l.hi.y, l.hi.z, 0};
    *rb = (struct RTCBounds){r.lo.x, r.lo.y, r.lo.z, 0, r.hi.x, r.hi.y, r.hi.z, 0};
}

static hs_status build_bvh(hs_embree_accel *a, double *build_s, hs_err *err) {
    const hs_hier *h = a->h;
    enum RTCBuildQuality q = row_quality(a->row);
    /* High: room for the references that spatial splits add (Embree uses
     * the spare capacity as its split budget). */
    size_t cap = q == RTC_BUILD_QUALITY_HIGH ? 2 * (size_t)h->ntris : h->ntris;
    double t0 = hs_now();
    a->prims = aligned_alloc(32, (cap ? cap : 1) * sizeof *a->prims);
    if (!a->prims) return hs_fail(err, HS_ERR_NOMEM, "out of memory for %zu build primitives", cap);
    for (uint32_t i = 0; i < h->ntris; i++) {
        hs_aabb b = hs_tri_bounds(&h->tris[i]);
        struct RTCBuildPrimitive *p = &a->prims[i];
        p->lower_x = b.lo.x;
        p->lower_y = b.lo.y;
        p->lower_z = b.lo.z;
        p->geomID = 0;
        p->upper_x = b.hi.x;
        p->upper_y = b.hi.y;
        p->upper_z = b.hi.z;
        p->primID = i;
    }
    a->bvh = rtcNewBVH(a->e->dev);
    if (a->bvh) {
        struct RTCBuildArguments ar = rtcDefaultBuildArguments();
        ar.buildQuality = q;
        ar.maxBranchingFactor = 2;
        ar.maxDepth = 64;
        ar.sahBlockSize = 1;
        ar.minLeafSize = 1;
        ar.maxLeafSize = RTC_BUILD_MAX_PRIMITIVES_PER_LEAF;
        ar.traversalCost = (float)a->sah.c_i;
        ar.intersectionCost = (float)a->sah.k_i;
        ar.bvh = a->bvh;
        ar.primitives = a->prims;
        ar.primitiveCount = h->ntris;
        ar.primitiveArrayCapacity = cap;
        ar.createNode = create_node;
        ar.setNodeChildren = set_children;
        ar.setNodeBounds = set_bounds;
        ar.createLeaf = create_leaf;
        ar.splitPrimitive = q == RTC_BUILD_QUALITY_HIGH ? split_prim : NULL;
        ar.userPtr = (void *)h;
        a->root = rtcBuildBVH(&ar);
    }
    *build_s = hs_now() - t0;
    hs_status st = check(a->e, row_names[a->row], err);
    if (st == HS_OK && !a->root)
        st = hs_fail(err, HS_ERR_INTERNAL, "%s: rtcBuildBVH returned no root", row_names[a->row]);
    return st;
}

hs_status hs_embree_build(hs_embree *e, unsigned row, const hs_scene *s, const hs_hier *h,
                          const hs_sah *sah, hs_embree_accel **out, double *build_s, hs_err *err) {
    *out = NULL;
    *build_s = 0;
    if (row >= HS_EMBREE_ROWS) return hs_fail(err, HS_ERR_INPUT, "no Embree row %u", row);
    hs_embree_accel *a = hs_trycalloc(1, sizeof *a);
    if (!a) return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    a->e = e;
    a->row = row;
    a->h = h;
    a->sah = *sah;
    e->failed = 0;
    hs_status st;
    switch (row_kind(row)) {
    case KIND_FLAT: st = build_flat(a, build_s, err); break;
    case KIND_INST: st = build_inst(a, s, build_s, err); break;
    default: st = build_bvh(a, build_s, err); break;
    }
    if (st != HS_OK) {
        hs_embree_free(a);
        return st;
    }
    *out = a;
    return HS_OK;
}

/* ==== tracing =========================================================== */

hs_status hs_embree_trace(hs_embree_accel *a, const hs_camera *cam, double *seconds, uint64_t *hits,
                          hs_err *err) {
    *seconds = 0;
    *hits = 0;
    if (!a->scene) return hs_fail(err, HS_ERR_INPUT, "%s is not traced", row_names[a->row]);
    struct RTCIntersectContext ctx;
    uint64_t nh = 0;
    double t0 = hs_now();
    for (uint32_t y = 0; y < cam->h; y++)
        for (uint32_t x = 0; x < cam->w; x++) {
            hs_ray r = hs_camera_ray(cam, x, y);
            struct RTCRayHit rh;
            rh.ray.org_x = r.org.x;
            rh.ray.org_y = r.org.y;
            rh.ray.org_z = r.org.z;
            rh.ray.tnear = r.tmin;
            rh.ray.dir_x = r.dir.x;
            rh.ray.dir_y = r.dir.y;
            rh.ray.dir_z = r.dir.z;
            rh.ray.time = 0;
            rh.ray.tfar = r.tmax;
            rh.ray.mask = UINT32_MAX;
            rh.ray.id = 0;
            rh.ray.flags = 0;
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
            rtcInitIntersectContext(&ctx);
            rtcIntersect1(a->scene, &ctx, &rh);
            nh += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        }
    *seconds = hs_now() - t0;
    *hits = nh;
    return check(a->e, row_names[a->row], err);
}

/* ==== C_SAM of our nodes =============================================== */

/* The metric of analysis/metrics.h on one subtree whose region is box. */
static double cost_of(const void *n, hs_aabb box, uint32_t depth, const hs_sah *s,
                      hs_embree_cost *c) {
    if (depth > c->depth_max) c->depth_max = depth;
    if (((const bvh_leaf *)n)->leaf) {
        const bvh_leaf *l = n;
        c->nodes++;
        c->leaves++;
        c->refs += l->nprims;
        return hs_sah_leaf(s, l->nprims);
    }
    const bvh_node *b = n;
    c->nodes++;
    double a = hs_aabb_area(box), cost = s->c_i;
    for (uint32_t k = 0; k < b->nchildren; k++) {
        double pk = a > 0 ? hs_aabb_area(b->box[k]) / a : 1.0 / b->nchildren;
        cost += pk * cost_of(b->child[k], b->box[k], depth + 1, s, c);
    }
    return cost;
}

hs_status hs_embree_cost_get(const hs_embree_accel *a, hs_embree_cost *out, hs_err *err) {
    memset(out, 0, sizeof *out);
    if (!a->root) return hs_fail(err, HS_ERR_INPUT, "%s has no tree of ours", row_names[a->row]);
    hs_aabb box = a->h->bounds;
    const bvh_node *r = a->root;
    if (!r->leaf && r->nchildren) {
        box = r->box[0];
        for (uint32_t k = 1; k < r->nchildren; k++) box = hs_aabb_union(box, r->box[k]);
    }
    out->c_sam = cost_of(a->root, box, 0, &a->sah, out);
    return HS_OK;
}
