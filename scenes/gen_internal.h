/* scenes/gen_internal.h: helpers shared by the scene generators (gen.c and
 * the families in gen_*.c). Not a public interface: only scenes/gen*.c
 * include it.
 *
 * A generator runs with one hs__gen context: the scene being built, the
 * family's random stream, the triangle budget and the first error. Helpers
 * never abort: on failure they record the status in the context (the first
 * one wins), return HS_NONE or 0, and later helpers do nothing, so a family
 * can check g->st once per phase instead of after every call.
 *
 * Meshes are built in an hs__mb (growable vertex and index arrays, an
 * optional affine transform applied to every vertex added) and committed to
 * the scene, which takes the arrays over. Primitives are closed where that
 * makes sense (boxes, capped cylinders) and share vertices.
 *
 * Conventions: metres; Y is up (the glTF convention) except in the city,
 * which is east-north-up (Z up) or Earth-centred. Counts of triangles each
 * primitive makes are given beside it: families count their budget with
 * them, and hs_gen checks the total against hs_scene_stats_get.
 * Ownership: the context borrows the scene; builders own their arrays until
 * committed. Thread-safety: one context per thread.
 * Complexity: each helper is linear in what it adds. */
#ifndef HS_GEN_INTERNAL_H
#define HS_GEN_INTERNAL_H

#include "gen.h"

typedef struct hs__gen {
    hs_scene *s;
    const hs_gen_params *p;
    uint64_t n;     /* triangles the family must make (resolved default) */
    uint32_t frame; /* animated families: the frame (hs_gen_frame) */
    hs_rng rng;     /* the family's stream (never used for --occluded) */
    hs_status st;   /* first failure, HS_OK while all is well */
    hs_err *err;
    uint32_t root; /* the single root node (made by hs__gen_root) */
    double up[3];  /* world up: where "below the ground" is */
} hs__gen;

/* Records a failure (first one wins) and returns g->st. */
hs_status hs__gen_fail(hs__gen *g, hs_status st, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
#define HS__GEN_OK(g) ((g)->st == HS_OK)

/* ==== mesh builder ==================================================== */

typedef struct hs__mb {
    float *pos;
    uint32_t nv, capv;
    uint32_t *idx;
    uint32_t nt, capt;
    int oom; /* an allocation failed or a count overflowed */
    int has_xf;
    double xf[16]; /* applied to every vertex added (column-major) */
} hs__mb;

void hs__mb_init(hs__mb *b);
void hs__mb_free(hs__mb *b);
/* Reserves room for nv more vertices and nt more triangles (optional). */
void hs__mb_reserve(hs__mb *b, uint64_t nv, uint64_t nt);
/* Sets the transform applied to vertices added from now on (NULL: none). */
void hs__mb_xf(hs__mb *b, const double m[16]);
uint32_t hs__mb_v(hs__mb *b, double x, double y, double z);
void hs__mb_t(hs__mb *b, uint32_t a, uint32_t c, uint32_t d);
/* Two triangles a b c, a c d. */
void hs__mb_quad(hs__mb *b, uint32_t a, uint32_t c, uint32_t d, uint32_t e);
/* Closed axis-aligned box, 8 shared vertices, 12 triangles. */
void hs__mb_box(hs__mb *b, double x0, double y0, double z0, double x1, double y1, double z1);
#define HS__BOX_TRIS 12u
/* Cylinder along +Y from y0 to y1 around (cx, cz): 2*seg side triangles,
 * plus seg-2 per cap when caps (closed): 4*seg - 4 with caps. */
void hs__mb_cyl(hs__mb *b, double cx, double cz, double y0, double y1, double r, uint32_t seg,
                int caps);
static inline uint32_t hs__cyl_tris(uint32_t seg, int caps) {
    return 2 * seg + (caps ? 2 * (seg - 2) : 0);
}
/* Cone (frustum when rtop > 0) along +Y: seg sides (2*seg for a frustum)
 * plus seg-2 for the base when base (and seg-2 for the top of a frustum). */
void hs__mb_cone(hs__mb *b, double cx, double cz, double y0, double y1, double r0, double rtop,
                 uint32_t seg, int caps);
static inline uint32_t hs__cone_tris(uint32_t seg, double rtop, int caps) {
    return (rtop > 0 ? 2 * seg : seg) + (caps ? (rtop > 0 ? 2 : 1) * (seg - 2) : 0);
}
/* Parallelogram o + s u + t v, s, t in [0,1], split nu x nv: 2*nu*nv. */
void hs__mb_panel(hs__mb *b, const double o[3], const double u[3], const double v[3], uint32_t nu,
                  uint32_t nv);
/* UV sphere (ellipsoid with radii r[3]) with nlat >= 2 bands and nlon >= 3
 * sectors: 2*nlon*(nlat-1) triangles, closed. */
void hs__mb_sphere(hs__mb *b, const double c[3], const double r[3], uint32_t nlat, uint32_t nlon);
static inline uint32_t hs__sphere_tris(uint32_t nlat, uint32_t nlon) {
    return 2 * nlon * (nlat - 1);
}
/* Exactly ntris triangles tiling the parallelogram o + s u + t v in rows
 * (the filler that makes a family's count exact). */
void hs__mb_strip(hs__mb *b, const double o[3], const double u[3], const double v[3],
                  uint64_t ntris);

/* Hands the arrays to the scene as a new mesh and resets the builder.
 * Returns the mesh index, or HS_NONE (and records the failure). */
uint32_t hs__mb_commit(hs__gen *g, hs__mb *b, const char *name);

/* ==== nodes and views ================================================= */

/* Makes the single root node (name = family). */
uint32_t hs__gen_root(hs__gen *g, const char *name);
/* Adds a node under parent (HS_NONE: no parent link) with local matrix m
 * (NULL: identity) and mesh (HS_NONE: none). Returns it or HS_NONE. */
uint32_t hs__gen_node(hs__gen *g, uint32_t parent, const char *name, const double m[16],
                      uint32_t mesh);
/* Makes room for count more nodes (saves the array's regrowth copies in
 * the families that make millions of nodes). */
void hs__gen_reserve_nodes(hs__gen *g, uint64_t count);
/* Links an existing node (instancing a subtree) under parent. */
void hs__gen_link(hs__gen *g, uint32_t parent, uint32_t child);
/* A node holding a strip mesh of exactly ntris triangles on the
 * parallelogram (o, u, v) in parent space; nothing when ntris is 0. */
void hs__gen_filler(hs__gen *g, uint32_t parent, const char *name, const double o[3],
                    const double u[3], const double v[3], uint64_t ntris);
/* Adds a view (aspect 0: from the image). */
void hs__gen_view(hs__gen *g, const char *name, const double eye[3], const double target[3],
                  const double up[3], double fov_y);

/* Matrices (column-major). T: translation; TRY: rotation by yaw radians
 * about +Y, uniform scale s, then translation; TRZ: the same about +Z. */
void hs__mat_t(double m[16], double x, double y, double z);
void hs__mat_try(double m[16], double x, double y, double z, double yaw, double s);
void hs__mat_trz(double m[16], double x, double y, double z, double yaw, double s);

/* "prefix%u" into buf (names of group nodes). */
const char *hs__name(char *buf, size_t cap, const char *prefix, uint64_t i);

/* ==== scene-wide helpers (gen.c) ======================================= */

/* World-space bounds of everything reachable from the roots, from the
 * meshes' local bounds through the node matrices (double precision):
 * conservative for rotated instances. lo/hi get +-DBL_MAX when empty. */
hs_status hs__scene_bounds(const hs_scene *s, double lo[3], double hi[3], hs_err *err);
/* 1 if the closed box [lo, hi] lies entirely outside view v's frustum
 * (side planes and the eye plane; aspect 0 is taken as up to
 * HS__GEN_MAX_ASPECT). */
#define HS__GEN_MAX_ASPECT 4.0
int hs__box_outside_view(const hs_view *v, const double lo[3], const double hi[3]);

/* ==== families ======================================================== */

hs_status hs__gen_courtyard(hs__gen *g);
hs_status hs__gen_conference(hs__gen *g);
hs_status hs__gen_city(hs__gen *g);
hs_status hs__gen_forest(hs__gen *g);
hs_status hs__gen_soup(hs__gen *g);
hs_status hs__gen_random(hs__gen *g);
hs_status hs__gen_chain(hs__gen *g);
hs_status hs__gen_wide(hs__gen *g);
hs_status hs__gen_overlap(hs__gen *g);
hs_status hs__gen_hard(hs__gen *g);
hs_status hs__gen_anim(hs__gen *g);

#endif
