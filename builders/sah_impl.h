/* builders/sah_impl.h: internals shared by the SAH engine's sources
 * (sah_sort.c, sah_sweep.c, sah_scan.c); nothing else includes it. The
 * scratch's layout, the voxel geometry a plane is costed with, the one
 * costing rule (cost_face / cost_plane / cost_face_cand) and the one exact
 * sweep of an axis (hs__sah_sweep_axis), which the scan's refinement
 * also ends in. */
#ifndef HS_SAH_IMPL_H
#define HS_SAH_IMPL_H

#include "sah_eval.h"

struct hs_sah_scratch {
    hs_sah_event *ev[3]; /* per-axis event lists (box API) */
    size_t evcap[3];
    hs_sah_event *tmp; /* radix sort buffer */
    size_t tmpcap;
    hs_sah_event *rev; /* scan refinement's events */
    size_t revcap;
    uint32_t *w; /* box API: weights */
    size_t wcap;
    float *samp;    /* 3 * S sample positions */
    uint64_t *bins; /* 3 * 3 * (S + 1) counters, then S sample keys */
    size_t sampcap; /* S the two above have room for */
};

/* The hot path's helpers below are inlined into the sweep whatever the
 * compiler's size heuristics say: out of line, each plane paid a call that
 * saved and restored a dozen registers, and the geometry lived in memory
 * (10% of a sort build's instructions). */
#if defined(__GNUC__)
#define HS_SAH_HOT static inline __attribute__((always_inline))
#else
#define HS_SAH_HOT static inline
#endif

/* Grows *buf to at least n events (geometrically); 0 on OOM. */
int hs__sah_grow(hs_sah_event **buf, size_t *cap, size_t n);

/* Voxel geometry for costing planes on one axis. Candidates are ranked by
 * cost * (area / 2), which needs no division per plane:
 *   rank = C_I * H + K_I * (h_l * N_L + h_r * N_R)   (times 1 - bonus)
 * with h the half areas of the children and H the voxel's; the chosen
 * plane's cost is then computed with hs_sah_split itself. A voxel of zero
 * area (flat on two axes) has hs_sah_split's p = 1/2 for both children. */
typedef struct axis_geom {
    const hs_sah *sah;
    double lo, hi, s12, p12; /* other axes' extents: sum and product */
    double area, cih, ki, keep;
    double dmax;     /* the voxel's largest extent */
    double ext[3];   /* the extents planes are costed with (sah_eval.h, the flat rule) */
    double scale[3]; /* ext / the real extent on axes the flat rule raised, else 1 */
    int raised;      /* the flat rule raised some extent */
    int flat, zero;
    int thin;          /* the thin-slab rules are on (hs_sah_rules.thin) */
    int slab;          /* the voxel is a slab across the axis (and thin) */
    int faces;         /* face candidates on this axis (rules and guard) */
    uint32_t klo, khi; /* keys of the voxel's faces on the axis */
    uint32_t kin, kdn; /* keys of the face candidates (0: none) */
    uint32_t wlo, whi; /* planes in there pass the rules (hs_sah_wide_window) */
} axis_geom;

/* The flat rule's raised extents (sah_eval.h) into g: the zero extents,
 * and with raise = 1 every thin one; sets g->raised and g->area when one
 * was raised. */
static inline void hs__sah_raise(axis_geom *g, hs_aabb vox, int raise) {
    double e[3], dm = 0;
    for (int k = 0; k < 3; k++) {
        e[k] = (double)hs_vget(vox.hi, k) - hs_vget(vox.lo, k);
        dm = e[k] > dm ? e[k] : dm;
    }
    for (int k = 0; k < 3; k++) {
        g->ext[k] = e[k];
        g->scale[k] = 1.0;
        if (raise ? !(e[k] >= HS_SAH_FLAT_REL * dm) : e[k] == 0) {
            g->ext[k] = HS_SAH_FLAT_EXT * dm;
            g->scale[k] = e[k] > 0 ? g->ext[k] / e[k] : 1.0;
            g->raised = 1;
        }
    }
    if (g->raised)
        g->area = 2.0 * (g->ext[0] * g->ext[1] + g->ext[1] * g->ext[2] + g->ext[2] * g->ext[0]);
}

/* The parts of the geometry shared by the three axes (once per node):
 * the costing area under the flat rule (sah_eval.h): zero extents are
 * raised (ru->flat >= 1), and with raise = 1 (the second pass) every thin
 * one. */
HS_SAH_HOT void hs__sah_geom_node(axis_geom *g, hs_aabb vox, const hs_sah_rules *ru, int raise) {
    g->sah = ru->sah;
    g->area = hs_aabb_area(vox);
    g->flat = hs_aabb_flat(vox);
    g->raised = 0;
    if (ru->flat && (raise || g->flat) && g->area > 0) hs__sah_raise(g, vox, raise);
    g->zero = !(g->area > 0);
    g->cih = ru->sah->c_i * (g->zero ? 1.0 : g->area / 2);
    g->ki = ru->sah->k_i;
    g->keep = 1.0 - ru->sah->empty_bonus;
    g->thin = ru->thin;
}

/* The rest, for one axis (after hs__sah_geom_node on the same voxel). */
HS_SAH_HOT void hs__sah_geom_axis(axis_geom *g, hs_aabb vox, int axis, const hs_sah_rules *ru) {
    g->lo = hs_vget(vox.lo, axis);
    g->hi = hs_vget(vox.hi, axis);
    int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    double d1 = (double)hs_vget(vox.hi, a1) - hs_vget(vox.lo, a1);
    double d2 = (double)hs_vget(vox.hi, a2) - hs_vget(vox.lo, a2);
    g->dmax = hs_sah_max3(d1, d2, g->hi - g->lo);
    if (g->raised) { /* the flat rule: cost with the raised extents */
        d1 = g->ext[a1];
        d2 = g->ext[a2];
    }
    g->s12 = d1 + d2;
    g->p12 = d1 * d2;
    if (g->raised) g->s12 *= g->scale[axis];
    g->slab = g->thin && hs_sah_slab(g->hi - g->lo, g->dmax);
    g->klo = hs_sah_fkey((float)g->lo);
    g->khi = hs_sah_fkey((float)g->hi);
    g->wlo = UINT32_MAX;
    g->whi = 0;
    if (g->thin && !g->slab) hs_sah_wide_window(g->klo, g->khi, &g->wlo, &g->whi);
    /* Face candidates only where the face slab keeps a real area. */
    g->faces = ru->faces && hs_sah_face_guard(g->p12, g->area);
    g->kin = g->kdn = 0;
    if (g->faces) hs_sah_face_keys((float)g->lo, (float)g->hi, &g->kin, &g->kdn);
}

static inline axis_geom hs__sah_geom(hs_aabb vox, int axis, const hs_sah_rules *ru, int raise) {
    axis_geom g;
    hs__sah_geom_node(&g, vox, ru, raise);
    hs__sah_geom_axis(&g, vox, axis, ru);
    return g;
}

/* The flat rule's test (sah_eval.h, hs_sah_flat_again). */
static inline int hs__sah_flat_again(const hs_sah_rules *ru, hs_aabb vox, uint64_t wsum,
                                     const hs_split *b) {
    return hs_sah_flat_again(ru, vox, wsum, b);
}

static inline void hs__sah_take(const axis_geom *g, int axis, float p, int below, double nl,
                                double nr, double hl, double hr, double rank, hs_split *best) {
    best->found = 1;
    best->axis = axis;
    best->pos = p;
    best->planar_below = below;
    best->rank = rank;
    best->nl = nl;
    best->nr = nr;
    best->hl_ = hl;
    best->hr_ = hr;
    best->area_ = g->area;
    best->flat_ = g->flat;
    best->sah_ = g->sah;
    best->dirty_ = 1;
}

/* The chosen plane's cost, by the one definition (sah.h). */
static inline void hs__sah_finish(hs_split *best) {
    if (!best->dirty_) return;
    best->cost = hs_sah_split(best->sah_, best->area_, 2 * best->hl_, 2 * best->hr_, best->nl,
                              best->nr, best->flat_);
    best->dirty_ = 0;
}

/* Costs the plane at p with counts below nl (lo < p), above nr (hi > p)
 * and np flat boxes on it (tried on either side, below first: below wins
 * ties); updates best on a strictly better rank. No width rule: the face
 * candidates' entry. Counts go to double through int64_t (exact and the
 * same value: weights sum far below 2^63; a uint64_t conversion is a
 * branch and a fix-up on x86-64). */
HS_SAH_HOT void cost_face(const axis_geom *g, int axis, float p, uint64_t nl, uint64_t nr,
                          uint64_t np, hs_split *best) {
    double hl = 0.5, hr = 0.5;
    if (!g->zero) {
        hl = ((double)p - g->lo) * g->s12 + g->p12;
        hr = (g->hi - (double)p) * g->s12 + g->p12;
    }
    double a = (double)(int64_t)(nl + np), b = (double)(int64_t)nr;
    double r = g->cih + g->ki * (hl * a + hr * b);
    if ((nl + np == 0 || nr == 0) && !g->flat) r *= g->keep;
    if (r < best->rank) hs__sah_take(g, axis, p, 1, a, b, hl, hr, r, best);
    if (np) {
        a = (double)(int64_t)nl;
        b = (double)(int64_t)(nr + np);
        r = g->cih + g->ki * (hl * a + hr * b);
        if ((nl == 0 || nr + np == 0) && !g->flat) r *= g->keep;
        if (r < best->rank) hs__sah_take(g, axis, p, 0, a, b, hl, hr, r, best);
    }
}

/* The same for a plane at an element bound or a sample (p, its key kp),
 * under the thin-slab and slab rules (sah_eval.h); returns 1 if the plane
 * was costed. */
HS_SAH_HOT int cost_plane_key(const axis_geom *g, int axis, float p, uint32_t kp, uint64_t nl,
                              uint64_t nr, uint64_t np, hs_split *best) {
    if (!(kp >= g->wlo && kp <= g->whi) && g->thin &&
        (!hs_sah_slab_ok(g->slab, nl, nr) || !hs_sah_width_ok(g->klo, g->khi, kp, nl, nr, g->dmax)))
        return 0;
    cost_face(g, axis, p, nl, nr, np, best);
    return 1;
}

static inline int cost_plane(const axis_geom *g, int axis, float p, uint64_t nl, uint64_t nr,
                             uint64_t np, hs_split *best) {
    return cost_plane_key(g, axis, p, hs_sah_fkey(p), nl, nr, np, best);
}

/* A face candidate: the slab rule only; returns 1 if costed. */
static inline int cost_face_cand(const axis_geom *g, int axis, float p, uint64_t nl, uint64_t nr,
                                 hs_split *best) {
    if (!hs_sah_slab_ok(g->slab, nl, nr)) return 0;
    cost_face(g, axis, p, nl, nr, 0, best);
    return 1;
}

/* The exact sweep of one axis (sah_sweep.c): events sorted by position and
 * ended by HS_SAH_SENTINEL, from the state nl (weight starting at or below
 * the first event), nr (ending above it). stop: read only up to the high
 * face (hs_sah_rules.stop_at_face). Returns the candidates costed and adds
 * the events read to *evs. */
uint64_t hs__sah_sweep_axis(const hs_sah_event *e, hs_sah_weights wt, uint64_t nl, uint64_t nr,
                            const axis_geom *g, int k, int stop, hs_split *best, uint64_t *evs);

/* Events of b[0..m) per axis (id = index) and their weights, in the
 * scratch (the box API of sah_sweep.c and sah_scan.c). */
hs_status hs__sah_box_events(const hs_wbox *b, size_t m, hs_sah_scratch *s, size_t nev[3],
                             hs_sah_weights *wt, uint64_t *wsum, hs_err *err);

#endif
