/* scenes/gen.c: the generator's dispatch (family table, parameter checks,
 * the final count check), the shared mesh and node helpers of
 * gen_internal.h, scene bounds, view frusta, and the sealed occluder box
 * that --occluded adds to every family. */
#define _DEFAULT_SOURCE /* sysconf(_SC_PHYS_PAGES) */
#include "gen_internal.h"
#include "hier.h"

#include <math.h>
#include <unistd.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

hs_status hs__gen_fail(hs__gen *g, hs_status st, const char *fmt, ...) {
    if (g->st != HS_OK) return g->st;
    g->st = st;
    if (g->err) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(g->err->msg, sizeof g->err->msg, fmt, ap);
        va_end(ap);
    }
    return st;
}

/* ==== mesh builder ==================================================== */

void hs__mb_init(hs__mb *b) { memset(b, 0, sizeof *b); }

void hs__mb_free(hs__mb *b) {
    hs_free(b->pos);
    hs_free(b->idx);
    hs__mb_init(b);
}

/* Grows an array of esz-byte elements to hold need elements. */
static int mb_grow(void **arr, uint32_t *cap, uint64_t need, size_t esz) {
    if (need <= *cap) return 1;
    if (need > 0xFFFFFFF0u) return 0;
    uint64_t nc = *cap ? (uint64_t)*cap : 64;
    while (nc < need) nc += nc / 2 + 16;
    if (nc > 0xFFFFFFF0u) nc = 0xFFFFFFF0u;
    void *p = hs_tryrealloc(*arr, (size_t)nc * esz);
    if (!p) return 0;
    *arr = p;
    *cap = (uint32_t)nc;
    return 1;
}

void hs__mb_reserve(hs__mb *b, uint64_t nv, uint64_t nt) {
    if (b->oom) return;
    if (!mb_grow((void **)&b->pos, &b->capv, (uint64_t)b->nv + nv, 3 * sizeof(float)) ||
        !mb_grow((void **)&b->idx, &b->capt, (uint64_t)b->nt + nt, 3 * sizeof(uint32_t)))
        b->oom = 1;
}

void hs__mb_xf(hs__mb *b, const double m[16]) {
    b->has_xf = m != NULL;
    if (m) memcpy(b->xf, m, sizeof b->xf);
}

uint32_t hs__mb_v(hs__mb *b, double x, double y, double z) {
    if (b->oom) return 0;
    if (b->nv == b->capv &&
        !mb_grow((void **)&b->pos, &b->capv, (uint64_t)b->nv + 1, 3 * sizeof(float))) {
        b->oom = 1;
        return 0;
    }
    if (b->has_xf) {
        double p[3] = {x, y, z}, q[3];
        hs_mat_apply(b->xf, p, q);
        x = q[0];
        y = q[1];
        z = q[2];
    }
    float *o = &b->pos[3 * (size_t)b->nv];
    o[0] = (float)x;
    o[1] = (float)y;
    o[2] = (float)z;
    return b->nv++;
}

void hs__mb_t(hs__mb *b, uint32_t a, uint32_t c, uint32_t d) {
    if (b->oom) return;
    if (b->nt == b->capt &&
        !mb_grow((void **)&b->idx, &b->capt, (uint64_t)b->nt + 1, 3 * sizeof(uint32_t))) {
        b->oom = 1;
        return;
    }
    uint32_t *o = &b->idx[3 * (size_t)b->nt++];
    o[0] = a;
    o[1] = c;
    o[2] = d;
}

void hs__mb_quad(hs__mb *b, uint32_t a, uint32_t c, uint32_t d, uint32_t e) {
    hs__mb_t(b, a, c, d);
    hs__mb_t(b, a, d, e);
}

void hs__mb_box(hs__mb *b, double x0, double y0, double z0, double x1, double y1, double z1) {
    uint32_t v[8];
    for (int i = 0; i < 8; i++)
        v[i] = hs__mb_v(b, (i & 1) ? x1 : x0, (i & 2) ? y1 : y0, (i & 4) ? z1 : z0);
    /* Outward winding (counter-clockwise seen from outside). */
    hs__mb_quad(b, v[0], v[4], v[6], v[2]); /* -x */
    hs__mb_quad(b, v[1], v[3], v[7], v[5]); /* +x */
    hs__mb_quad(b, v[0], v[1], v[5], v[4]); /* -y */
    hs__mb_quad(b, v[2], v[6], v[7], v[3]); /* +y */
    hs__mb_quad(b, v[0], v[2], v[3], v[1]); /* -z */
    hs__mb_quad(b, v[4], v[5], v[7], v[6]); /* +z */
}

/* A ring of seg vertices at height y, radius r around (cx, cz). */
static uint32_t ring(hs__mb *b, double cx, double cz, double y, double r, uint32_t seg) {
    uint32_t first = b->nv;
    for (uint32_t i = 0; i < seg; i++) {
        double a = 2.0 * M_PI * i / seg;
        hs__mb_v(b, cx + r * cos(a), y, cz - r * sin(a));
    }
    return first;
}

/* Closes a ring with seg-2 triangles (a fan from its first vertex). */
static void cap(hs__mb *b, uint32_t first, uint32_t seg, int flip) {
    for (uint32_t i = 1; i + 1 < seg; i++) {
        if (flip)
            hs__mb_t(b, first, first + i + 1, first + i);
        else
            hs__mb_t(b, first, first + i, first + i + 1);
    }
}

void hs__mb_cyl(hs__mb *b, double cx, double cz, double y0, double y1, double r, uint32_t seg,
                int caps) {
    if (seg < 3) seg = 3;
    uint32_t lo = ring(b, cx, cz, y0, r, seg), hi = ring(b, cx, cz, y1, r, seg);
    for (uint32_t i = 0; i < seg; i++) {
        uint32_t j = (i + 1) % seg;
        hs__mb_quad(b, lo + i, lo + j, hi + j, hi + i);
    }
    if (caps) {
        cap(b, lo, seg, 1);
        cap(b, hi, seg, 0);
    }
}

void hs__mb_cone(hs__mb *b, double cx, double cz, double y0, double y1, double r0, double rtop,
                 uint32_t seg, int caps) {
    if (seg < 3) seg = 3;
    uint32_t lo = ring(b, cx, cz, y0, r0, seg);
    if (rtop > 0) {
        uint32_t hi = ring(b, cx, cz, y1, rtop, seg);
        for (uint32_t i = 0; i < seg; i++) {
            uint32_t j = (i + 1) % seg;
            hs__mb_quad(b, lo + i, lo + j, hi + j, hi + i);
        }
        if (caps) cap(b, hi, seg, 0);
    } else {
        uint32_t apex = hs__mb_v(b, cx, y1, cz);
        for (uint32_t i = 0; i < seg; i++) hs__mb_t(b, lo + i, lo + (i + 1) % seg, apex);
    }
    if (caps) cap(b, lo, seg, 1);
}

void hs__mb_panel(hs__mb *b, const double o[3], const double u[3], const double v[3], uint32_t nu,
                  uint32_t nv) {
    if (!nu || !nv) return;
    hs__mb_reserve(b, (uint64_t)(nu + 1) * (nv + 1), 2ull * nu * nv);
    uint32_t first = b->nv;
    for (uint32_t j = 0; j <= nv; j++)
        for (uint32_t i = 0; i <= nu; i++) {
            double s = (double)i / nu, t = (double)j / nv;
            hs__mb_v(b, o[0] + s * u[0] + t * v[0], o[1] + s * u[1] + t * v[1],
                     o[2] + s * u[2] + t * v[2]);
        }
    for (uint32_t j = 0; j < nv; j++)
        for (uint32_t i = 0; i < nu; i++) {
            uint32_t a = first + j * (nu + 1) + i;
            hs__mb_quad(b, a, a + 1, a + nu + 2, a + nu + 1);
        }
}

void hs__mb_sphere(hs__mb *b, const double c[3], const double r[3], uint32_t nlat, uint32_t nlon) {
    if (nlat < 2) nlat = 2;
    if (nlon < 3) nlon = 3;
    uint32_t south = hs__mb_v(b, c[0], c[1] - r[1], c[2]);
    uint32_t first = b->nv;
    for (uint32_t j = 1; j < nlat; j++) {
        double phi = M_PI * j / nlat - M_PI / 2, cp = cos(phi), sp = sin(phi);
        for (uint32_t i = 0; i < nlon; i++) {
            double th = 2.0 * M_PI * i / nlon;
            hs__mb_v(b, c[0] + r[0] * cp * cos(th), c[1] + r[1] * sp, c[2] - r[2] * cp * sin(th));
        }
    }
    uint32_t north = hs__mb_v(b, c[0], c[1] + r[1], c[2]);
    for (uint32_t i = 0; i < nlon; i++) hs__mb_t(b, south, first + (i + 1) % nlon, first + i);
    for (uint32_t j = 0; j + 2 < nlat; j++) {
        uint32_t a = first + j * nlon, up = a + nlon;
        for (uint32_t i = 0; i < nlon; i++) {
            uint32_t k = (i + 1) % nlon;
            hs__mb_quad(b, a + i, a + k, up + k, up + i);
        }
    }
    uint32_t last = first + (nlat - 2) * nlon;
    for (uint32_t i = 0; i < nlon; i++) hs__mb_t(b, last + i, last + (i + 1) % nlon, north);
}

void hs__mb_strip(hs__mb *b, const double o[3], const double u[3], const double v[3],
                  uint64_t ntris) {
    if (!ntris) return;
    /* Rows of cols quads; the last row is partial, and an odd count ends
     * with one half quad. */
    uint64_t quads = (ntris + 1) / 2;
    uint64_t cols = (uint64_t)ceil(sqrt((double)quads));
    if (cols < 1) cols = 1;
    uint64_t rows = (quads + cols - 1) / cols;
    if ((cols + 1) * (rows + 1) > 0xFFFFFFF0u) {
        b->oom = 1;
        return;
    }
    hs__mb_reserve(b, (cols + 1) * (rows + 1), ntris);
    uint32_t first = b->nv;
    for (uint64_t j = 0; j <= rows; j++)
        for (uint64_t i = 0; i <= cols; i++) {
            double s = (double)i / cols, t = (double)j / rows;
            hs__mb_v(b, o[0] + s * u[0] + t * v[0], o[1] + s * u[1] + t * v[1],
                     o[2] + s * u[2] + t * v[2]);
        }
    uint64_t made = 0;
    for (uint64_t j = 0; j < rows && made < ntris; j++)
        for (uint64_t i = 0; i < cols && made < ntris; i++) {
            uint32_t a = first + (uint32_t)(j * (cols + 1) + i);
            uint32_t a1 = a + 1, c = a + (uint32_t)cols + 2, d = a + (uint32_t)cols + 1;
            hs__mb_t(b, a, a1, c);
            if (++made < ntris) {
                hs__mb_t(b, a, c, d);
                made++;
            }
        }
}

uint32_t hs__mb_commit(hs__gen *g, hs__mb *b, const char *name) {
    if (!HS__GEN_OK(g)) {
        hs__mb_free(b);
        return HS_NONE;
    }
    if (b->oom) {
        hs__mb_free(b);
        hs__gen_fail(g, HS_ERR_NOMEM, "out of memory building mesh %s", name ? name : "");
        return HS_NONE;
    }
    /* Trim to size: generated meshes live as long as the scene. */
    float *pos = b->pos;
    uint32_t *idx = b->idx;
    if (b->nv && b->nv < b->capv) {
        float *p = hs_tryrealloc(pos, (size_t)b->nv * 3 * sizeof(float));
        if (p) pos = p;
    }
    if (b->nt && b->nt < b->capt) {
        uint32_t *p = hs_tryrealloc(idx, (size_t)b->nt * 3 * sizeof(uint32_t));
        if (p) idx = p;
    }
    if (!pos) pos = hs_trymalloc(1);
    if (!idx) idx = hs_trymalloc(1);
    uint32_t nv = b->nv, nt = b->nt;
    b->pos = NULL;
    b->idx = NULL;
    hs__mb_init(b);
    if (!pos || !idx) {
        hs_free(pos);
        hs_free(idx);
        hs__gen_fail(g, HS_ERR_NOMEM, "out of memory");
        return HS_NONE;
    }
    uint32_t m = hs_scene_add_mesh(g->s, name, nv, pos, nt, idx);
    if (m == HS_NONE) hs__gen_fail(g, HS_ERR_NOMEM, "out of memory adding a mesh");
    return m;
}

/* ==== nodes and views ================================================= */

uint32_t hs__gen_node(hs__gen *g, uint32_t parent, const char *name, const double m[16],
                      uint32_t mesh) {
    if (!HS__GEN_OK(g)) return HS_NONE;
    uint32_t id = hs_scene_add_node(g->s, name, m, mesh);
    if (id == HS_NONE || (name && !g->s->nodes[id].name)) {
        hs__gen_fail(g, HS_ERR_NOMEM, "out of memory adding a node");
        return HS_NONE;
    }
    if (parent != HS_NONE) hs__gen_link(g, parent, id);
    return HS__GEN_OK(g) ? id : HS_NONE;
}

void hs__gen_reserve_nodes(hs__gen *g, uint64_t count) {
    hs_scene *s = g->s;
    if (!HS__GEN_OK(g) || (uint64_t)s->nnodes + count <= s->cap_nodes) return;
    uint64_t cap = (uint64_t)s->nnodes + count;
    if (cap > HS_NONE - 1) {
        hs__gen_fail(g, HS_ERR_LIMIT, "more than %u scene nodes", HS_NONE - 1);
        return;
    }
    hs_node *p = hs_tryrealloc(s->nodes, (size_t)cap * sizeof(hs_node));
    if (!p) {
        hs__gen_fail(g, HS_ERR_NOMEM, "out of memory (%llu scene nodes)", (unsigned long long)cap);
        return;
    }
    s->nodes = p;
    s->cap_nodes = (uint32_t)cap;
}

void hs__gen_link(hs__gen *g, uint32_t parent, uint32_t child) {
    if (!HS__GEN_OK(g)) return;
    if (parent == HS_NONE || child == HS_NONE) {
        hs__gen_fail(g, HS_ERR_INTERNAL, "linking a missing node");
        return;
    }
    if (hs_scene_add_child(g->s, parent, child) != HS_OK)
        hs__gen_fail(g, HS_ERR_NOMEM, "out of memory linking nodes");
}

uint32_t hs__gen_root(hs__gen *g, const char *name) {
    g->root = hs__gen_node(g, HS_NONE, name, NULL, HS_NONE);
    if (g->root != HS_NONE && hs_scene_add_root(g->s, g->root) != HS_OK)
        hs__gen_fail(g, HS_ERR_NOMEM, "out of memory");
    return g->root;
}

void hs__gen_filler(hs__gen *g, uint32_t parent, const char *name, const double o[3],
                    const double u[3], const double v[3], uint64_t ntris) {
    if (!ntris || !HS__GEN_OK(g)) return;
    if (ntris > 0xFFFFFFF0u) {
        hs__gen_fail(g, HS_ERR_LIMIT, "filler of %llu triangles is too large",
                     (unsigned long long)ntris);
        return;
    }
    hs__mb b;
    hs__mb_init(&b);
    hs__mb_strip(&b, o, u, v, ntris);
    uint32_t m = hs__mb_commit(g, &b, name);
    hs__gen_node(g, parent, name, NULL, m);
}

void hs__gen_view(hs__gen *g, const char *name, const double eye[3], const double target[3],
                  const double up[3], double fov_y) {
    if (!HS__GEN_OK(g)) return;
    hs_view v;
    memset(&v, 0, sizeof v);
    v.name = (char *)name;
    memcpy(v.eye, eye, sizeof v.eye);
    memcpy(v.target, target, sizeof v.target);
    memcpy(v.up, up, sizeof v.up);
    v.fov_y = fov_y;
    v.aspect = 0;
    if (hs_scene_add_view(g->s, &v) != HS_OK)
        hs__gen_fail(g, HS_ERR_NOMEM, "out of memory adding a view");
}

void hs__mat_t(double m[16], double x, double y, double z) {
    hs_mat_identity(m);
    m[12] = x;
    m[13] = y;
    m[14] = z;
}

void hs__mat_try(double m[16], double x, double y, double z, double yaw, double s) {
    double c = cos(yaw), sn = sin(yaw);
    hs_mat_identity(m);
    /* Rotation about +Y (right-handed): x' = c x + s z, z' = -s x + c z. */
    m[0] = c * s;
    m[2] = -sn * s;
    m[5] = s;
    m[8] = sn * s;
    m[10] = c * s;
    m[12] = x;
    m[13] = y;
    m[14] = z;
}

void hs__mat_trz(double m[16], double x, double y, double z, double yaw, double s) {
    double c = cos(yaw), sn = sin(yaw);
    hs_mat_identity(m);
    m[0] = c * s;
    m[1] = sn * s;
    m[4] = -sn * s;
    m[5] = c * s;
    m[10] = s;
    m[12] = x;
    m[13] = y;
    m[14] = z;
}

const char *hs__name(char *buf, size_t cap, const char *prefix, uint64_t i) {
    snprintf(buf, cap, "%s%llu", prefix, (unsigned long long)i);
    return buf;
}

/* ==== bounds and frusta =============================================== */

typedef struct bframe {
    uint32_t node;
    double m[16];
} bframe;

hs_status hs__scene_bounds(const hs_scene *s, double lo[3], double hi[3], hs_err *err) {
    for (int k = 0; k < 3; k++) {
        lo[k] = DBL_MAX;
        hi[k] = -DBL_MAX;
    }
    double *mb = hs_trymalloc(sizeof(double) * 6 * ((size_t)s->nmeshes + 1));
    size_t cap = 256, sp = 0;
    bframe *stk = hs_trymalloc(cap * sizeof(bframe));
    if (!mb || !stk) {
        hs_free(mb);
        hs_free(stk);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    }
    for (uint32_t i = 0; i < s->nmeshes; i++) {
        const hs_mesh *me = &s->meshes[i];
        double *o = &mb[6 * (size_t)i];
        for (int k = 0; k < 3; k++) {
            o[k] = DBL_MAX;
            o[3 + k] = -DBL_MAX;
        }
        /* Only vertices that triangles use count. */
        for (uint64_t t = 0; t < 3ull * me->ntris; t++) {
            const float *p = &me->pos[3 * (size_t)me->idx[t]];
            for (int k = 0; k < 3; k++) {
                if (p[k] < o[k]) o[k] = p[k];
                if (p[k] > o[3 + k]) o[3 + k] = p[k];
            }
        }
    }
    for (uint32_t r = 0; r < s->nroots; r++) {
        stk[sp].node = s->roots[r];
        hs_mat_identity(stk[sp].m);
        sp++;
        while (sp) {
            bframe f = stk[--sp];
            const hs_node *nd = &s->nodes[f.node];
            double w[16];
            hs_mat_mul(f.m, nd->m, w);
            if (nd->mesh != HS_NONE && s->meshes[nd->mesh].ntris) {
                const double *b = &mb[6 * (size_t)nd->mesh];
                for (int c = 0; c < 8; c++) {
                    double p[3] = {b[(c & 1) ? 3 : 0], b[(c & 2) ? 4 : 1], b[(c & 4) ? 5 : 2]},
                           q[3];
                    hs_mat_apply(w, p, q);
                    for (int k = 0; k < 3; k++) {
                        if (q[k] < lo[k]) lo[k] = q[k];
                        if (q[k] > hi[k]) hi[k] = q[k];
                    }
                }
            }
            if (sp + nd->nchildren > cap) {
                while (sp + nd->nchildren > cap) cap *= 2;
                bframe *p = hs_tryrealloc(stk, cap * sizeof(bframe));
                if (!p) {
                    hs_free(mb);
                    hs_free(stk);
                    return hs_fail(err, HS_ERR_NOMEM, "out of memory");
                }
                stk = p;
            }
            for (uint32_t c = 0; c < nd->nchildren; c++) {
                stk[sp].node = nd->children[c];
                memcpy(stk[sp].m, w, sizeof w);
                sp++;
            }
        }
    }
    hs_free(mb);
    hs_free(stk);
    return HS_OK;
}

static void v3sub(const double a[3], const double b[3], double o[3]) {
    o[0] = a[0] - b[0];
    o[1] = a[1] - b[1];
    o[2] = a[2] - b[2];
}
static void v3cross(const double a[3], const double b[3], double o[3]) {
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}
static double v3dot(const double a[3], const double b[3]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static int v3norm(double a[3]) {
    double l = sqrt(v3dot(a, a));
    if (!(l > 0)) return 0;
    a[0] /= l;
    a[1] /= l;
    a[2] /= l;
    return 1;
}

int hs__box_outside_view(const hs_view *v, const double lo[3], const double hi[3]) {
    double f[3], r[3], u[3];
    v3sub(v->target, v->eye, f);
    if (!v3norm(f)) return 0;
    v3cross(f, v->up, r);
    if (!v3norm(r)) return 0;
    v3cross(r, f, u);
    double a = 0.5 * v->fov_y * M_PI / 180.0;
    double asp = v->aspect > 0 ? v->aspect : HS__GEN_MAX_ASPECT;
    double b = atan(asp * tan(a));
    /* Outward normals of the four side planes (through the eye) and of the
     * eye plane: a point is outside a plane when n . (p - eye) > 0. */
    double pl[5][3];
    for (int k = 0; k < 3; k++) {
        pl[0][k] = u[k] * cos(a) - f[k] * sin(a);
        pl[1][k] = -u[k] * cos(a) - f[k] * sin(a);
        pl[2][k] = r[k] * cos(b) - f[k] * sin(b);
        pl[3][k] = -r[k] * cos(b) - f[k] * sin(b);
        pl[4][k] = -f[k];
    }
    for (int p = 0; p < 5; p++) {
        int out = 1;
        for (int c = 0; c < 8 && out; c++) {
            double q[3] = {(c & 1) ? hi[0] : lo[0], (c & 2) ? hi[1] : lo[1],
                           (c & 4) ? hi[2] : lo[2]},
                   d[3];
            v3sub(q, v->eye, d);
            if (!(v3dot(pl[p], d) > 0)) out = 0;
        }
        if (out) return 1;
    }
    return 0;
}

/* ==== the sealed occluder ============================================= */

/* The dense mesh instanced inside the box: a UV sphere of 4096 triangles. */
#define OCC_LAT 33u
#define OCC_LON 64u
#define OCC_DENSE (2u * OCC_LON * (OCC_LAT - 1))

/* Adds M triangles under the root: a closed 12-triangle box with
 * (M - 12) / OCC_DENSE sphere instances and a filler of the remainder
 * inside, placed where no view of the scene looks. Uses its own random
 * stream so that the rest of the scene does not depend on M. */
static hs_status add_occluded(hs__gen *g, uint64_t M) {
    hs_scene *s = g->s;
    double lo[3], hi[3];
    hs_status st = hs__scene_bounds(s, lo, hi, g->err);
    if (st != HS_OK) return g->st = st; /* message already in g->err */
    if (lo[0] > hi[0])
        for (int k = 0; k < 3; k++) lo[k] = hi[k] = 0;
    double c[3], R = 0;
    for (int k = 0; k < 3; k++) {
        c[k] = 0.5 * (lo[k] + hi[k]);
        R += (hi[k] - lo[k]) * (hi[k] - lo[k]);
    }
    R = 0.5 * sqrt(R);
    if (R < 1) R = 1;

    uint64_t inside = M - HS__BOX_TRIS;
    uint64_t k = inside / OCC_DENSE, rem = inside % OCC_DENSE;
    uint64_t slots = k + (rem ? 1 : 0);
    uint64_t side = 1;
    while (side * side * side < slots) side++;
    double sp = R / 16;                             /* instance spacing */
    double H = 0.5 * sp * (double)side + 0.25 * sp; /* box half size */

    /* Candidate centres: below the scene first, then to the sides, then
     * above, further and further away, until outside every view. */
    static const double dirs[8][3] = {{0, 0, 0},  {1, 0, 0}, {-1, 0, 0}, {0, 0, 1},
                                      {0, 0, -1}, {0, 1, 0}, {0, -1, 0}, {0, 0, 0}};
    double cand[8][3];
    for (int d = 0; d < 8; d++) memcpy(cand[d], dirs[d], sizeof cand[d]);
    for (int q = 0; q < 3; q++) {
        cand[0][q] = -g->up[q];
        cand[7][q] = g->up[q];
    }
    double centre[3];
    int found = 0;
    for (int mult = 0; mult < 8 && !found; mult++) {
        double dist = R * (1.5 * (double)(1u << mult)) + H * 1.7320508075688772;
        for (int d = 0; d < 8 && !found; d++) {
            double blo[3], bhi[3];
            for (int q = 0; q < 3; q++) {
                centre[q] = c[q] + cand[d][q] * dist;
                blo[q] = centre[q] - H;
                bhi[q] = centre[q] + H;
            }
            int ok = 1;
            for (uint32_t v = 0; v < s->nviews && ok; v++)
                ok = hs__box_outside_view(&s->views[v], blo, bhi);
            found = ok;
        }
    }
    if (!found)
        return hs__gen_fail(g, HS_ERR_INTERNAL, "no place outside every view for the occluded box");

    hs_rng rng;
    hs_rng_seed(&rng, g->p->seed ^ 0x6f63636c75646564ull); /* "occluded" */
    double m[16];
    hs__mat_t(m, centre[0], centre[1], centre[2]);
    uint32_t grp = hs__gen_node(g, g->root, "occluded", m, HS_NONE);

    hs__mb b;
    hs__mb_init(&b);
    hs__mb_box(&b, -H, -H, -H, H, H, H);
    uint32_t box = hs__mb_commit(g, &b, "occluded/box");
    hs__gen_node(g, grp, "occluded/box", NULL, box);
    uint32_t dense = HS_NONE;
    if (k) {
        double cc[3] = {0, 0, 0}, rr[3] = {0.4 * sp, 0.4 * sp, 0.4 * sp};
        hs__mb_sphere(&b, cc, rr, OCC_LAT, OCC_LON);
        dense = hs__mb_commit(g, &b, "occluded/dense");
    }
    uint32_t content = hs__gen_node(g, grp, "occluded/content", NULL, HS_NONE);
    for (uint64_t i = 0; i < slots && HS__GEN_OK(g); i++) {
        uint64_t ix = i % side, iy = (i / side) % side, iz = i / (side * side);
        double p[3] = {-H + 0.25 * sp + sp * (ix + 0.5), -H + 0.25 * sp + sp * (iy + 0.5),
                       -H + 0.25 * sp + sp * (iz + 0.5)};
        if (i < k) {
            /* Random orientation and a little scale: not all identical. */
            /* One draw per statement (argument order is unspecified). */
            double sc = hs_rng_range(&rng, 0.8, 1.0);
            double yaw = hs_rng_range(&rng, 0, 2 * M_PI);
            hs__mat_try(m, p[0], p[1], p[2], yaw, sc);
            hs__gen_node(g, content, NULL, m, dense);
        } else {
            double o[3] = {p[0] - 0.4 * sp, p[1], p[2] - 0.4 * sp};
            double u[3] = {0.8 * sp, 0, 0}, w[3] = {0, 0.1 * sp, 0.8 * sp};
            hs__gen_filler(g, content, "occluded/rest", o, u, w, rem);
        }
    }
    s->occluded_tris = M;
    return g->st;
}

/* ==== dispatch ======================================================== */

typedef struct family {
    const char *name;
    const char *help;
    uint64_t def_n, min_n;
    hs_status (*fn)(hs__gen *g);
    double bytes_per_tri; /* scene storage, about (for the memory check) */
} family;

static const family families[] = {
    {"courtyard",
     "buildings (walls, windows, roofs, columns) instanced around courts, "
     "with ground, fences and trees; mesh leaves of 500-3000 triangles "
     "(the paper's Courtyard 64)",
     500000, 5000, hs__gen_courtyard, 1},
    {"conference",
     "one room (walls, floor, ceiling) with instanced clusters of furniture: "
     "tables with chairs, shelves, lamps (the paper's Conference room)",
     500000, 10000, hs__gen_conference, 1},
    {"city",
     "buildings placed by latitude/longitude around Austin, Texas "
     "(GeographicLib): local east-north-up metres, or raw Earth-centred "
     "metres with --ecef",
     200000, 5000, hs__gen_city, 1},
    {"forest", "thousands of instances of a few tree meshes on a terrain", 100000, 2000,
     hs__gen_forest, 4},
    {"soup",
     "no hierarchy: one root node with one mesh of small random triangles "
     "in a box",
     100000, 1, hs__gen_soup, 48},
    {"random",
     "adversarial: meshes of spatially scattered triangles under a random "
     "tree (the hierarchy is a bad sort)",
     100000, 64, hs__gen_random, 56},
    {"chain", "adversarial: every mesh under a chain of 20-100 fanout-1 nodes", 100000, 500,
     hs__gen_chain, 40},
    {"wide", "adversarial: one node with n children of one triangle each (F_I = n)", 100000, 2,
     hs__gen_wide, 190},
    {"overlap",
     "adversarial: sibling meshes of long thin interleaved rods, each "
     "spanning the scene (boxes overlap heavily)",
     100000, 256, hs__gen_overlap, 24},
    {"hard",
     "adversarial numerics: offsets of 1e6-1e7, slivers, zero-area, "
     "coplanar axis-aligned and duplicate triangles, fans",
     100000, 1000, hs__gen_hard, 40},
    {"anim",
     "frames of an animated scene (--frame T, time T/30 s): carousels of movers "
     "(rigid motion through node transforms) and a waving flag (a deforming mesh)",
     100000, 2000, hs__gen_anim, 2},
};
#define NFAM (sizeof families / sizeof families[0])

static const family *find_family(const char *name) {
    if (!name) return NULL;
    for (size_t i = 0; i < NFAM; i++)
        if (strcmp(families[i].name, name) == 0) return &families[i];
    return NULL;
}

/* The same order as families[] (tests/test_gen.c checks both). */
static const char *const family_names[] = {"courtyard", "conference", "city",  "forest",
                                           "soup",      "random",     "chain", "wide",
                                           "overlap",   "hard",       "anim",  NULL};

const char *const *hs_gen_families(void) { return family_names; }

const char *hs_gen_family_help(const char *name) {
    const family *f = find_family(name);
    return f ? f->help : NULL;
}

uint64_t hs_gen_default_n(const char *name) {
    const family *f = find_family(name);
    return f ? f->def_n : 0;
}

uint64_t hs_gen_min_n(const char *name) {
    const family *f = find_family(name);
    return f ? f->min_n : 0;
}

/* FNV-1a of the family name: each family gets its own stream per seed. */
static uint64_t name_hash(const char *s) {
    uint64_t h = 1469598103934665603ull;
    for (; *s; s++) h = (h ^ (unsigned char)*s) * 1099511628211ull;
    return h;
}

hs_status hs_gen(const hs_gen_params *p, hs_scene **out, hs_err *err) {
    return hs_gen_frame(p, 0, out, err);
}

hs_status hs_gen_frame(const hs_gen_params *p, uint32_t frame, hs_scene **out, hs_err *err) {
    if (out) *out = NULL;
    if (!p || !out) return hs_fail(err, HS_ERR_INPUT, "hs_gen: no parameters");
    const family *f = find_family(p->family);
    if (!f) {
        char list[256];
        size_t len = 0;
        list[0] = '\0';
        for (size_t i = 0; i < NFAM; i++)
            len += (size_t)snprintf(list + len, sizeof list - len, "%s%s", i ? ", " : "",
                                    families[i].name);
        return hs_fail(err, HS_ERR_INPUT, "unknown scene family '%s' (known: %s)",
                       p->family ? p->family : "(none)", list);
    }
    uint64_t n = p->n ? p->n : f->def_n;
    if (n < f->min_n || n > HS_GEN_MAX_N)
        return hs_fail(err, HS_ERR_INPUT,
                       "%s: n = %llu triangles is out of range (valid: %llu to %llu)", f->name,
                       (unsigned long long)n, (unsigned long long)f->min_n,
                       (unsigned long long)HS_GEN_MAX_N);
    if (p->occluded && (p->occluded < HS_GEN_OCCLUDED_MIN || p->occluded > HS_GEN_MAX_N))
        return hs_fail(err, HS_ERR_INPUT,
                       "%s: occluded = %llu triangles is out of range (0, or %u to "
                       "%llu: the sealing box alone has %u)",
                       f->name, (unsigned long long)p->occluded, HS_GEN_OCCLUDED_MIN,
                       (unsigned long long)HS_GEN_MAX_N, HS__BOX_TRIS);
    if (n + p->occluded > (uint64_t)HS_HIER_MAX_PRIMS)
        return hs_fail(err, HS_ERR_INPUT,
                       "%s: n + occluded = %llu triangles exceeds the limit of %llu", f->name,
                       (unsigned long long)(n + p->occluded),
                       (unsigned long long)(uint64_t)HS_HIER_MAX_PRIMS);
#ifdef _SC_PHYS_PAGES
    {
        /* Refuse what cannot fit rather than be killed half-way. */
        long pages = sysconf(_SC_PHYS_PAGES), psz = sysconf(_SC_PAGESIZE);
        double need = f->bytes_per_tri * (double)n + 100.0 * (double)p->occluded / 4096;
        if (pages > 0 && psz > 0 && need > 0.8 * (double)pages * (double)psz)
            return hs_fail(err, HS_ERR_LIMIT,
                           "%s: n = %llu needs about %.1f GiB for the scene alone; this "
                           "machine has %.1f GiB",
                           f->name, (unsigned long long)n, need / 1073741824.0,
                           (double)pages * (double)psz / 1073741824.0);
    }
#endif
    if (p->ecef && strcmp(f->name, "city") != 0)
        return hs_fail(err, HS_ERR_INPUT, "%s: the ecef option applies to the city family only",
                       f->name);
    if (frame && strcmp(f->name, "anim") != 0)
        return hs_fail(err, HS_ERR_INPUT, "%s: the frame option applies to the anim family only",
                       f->name);

    hs__gen g;
    memset(&g, 0, sizeof g);
    g.s = hs_scene_new();
    g.p = p;
    g.n = n;
    g.frame = frame;
    g.err = err;
    g.root = HS_NONE;
    g.up[1] = 1;
    if (!g.s) return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    hs_rng_seed(&g.rng, p->seed ^ name_hash(f->name));
    g.s->family = hs_strdup(f->name);
    g.s->seed = p->seed;
    g.s->requested_n = n;
    if (!g.s->family) hs__gen_fail(&g, HS_ERR_NOMEM, "out of memory");

    if (HS__GEN_OK(&g)) f->fn(&g);
    if (HS__GEN_OK(&g) && g.root == HS_NONE)
        hs__gen_fail(&g, HS_ERR_INTERNAL, "%s: the family made no root", f->name);
    if (HS__GEN_OK(&g) && (!hs_scene_find_view(g.s, "near") || !hs_scene_find_view(g.s, "far")))
        hs__gen_fail(&g, HS_ERR_INTERNAL, "%s: the family made no near/far views", f->name);
    if (HS__GEN_OK(&g) && p->occluded) add_occluded(&g, p->occluded);
    if (HS__GEN_OK(&g)) {
        hs_err verr;
        if (hs_scene_validate(g.s, &verr) != HS_OK)
            hs__gen_fail(&g, HS_ERR_INTERNAL, "%s: generated scene is invalid: %s", f->name,
                         verr.msg);
    }
    if (HS__GEN_OK(&g)) {
        hs_scene_stats ss;
        hs_scene_stats_get(g.s, &ss);
        if (ss.triangles != n + p->occluded)
            hs__gen_fail(&g, HS_ERR_INTERNAL, "%s: made %llu triangles instead of %llu", f->name,
                         (unsigned long long)ss.triangles, (unsigned long long)(n + p->occluded));
    }
    if (!HS__GEN_OK(&g)) {
        hs_scene_free(g.s);
        return g.st;
    }
    *out = g.s;
    return HS_OK;
}
