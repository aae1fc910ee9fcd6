/* builders/sah.h: the one SAH cost definition used by every builder and
 * every metric (docs/definitions.md "SAH constants and C_SAM").
 *
 *   split cost  C = lambda * (C_I + K_I * (SA_L/SA * N_L + SA_R/SA * N_R))
 *   leaf cost   K_I * N
 * with lambda = 1 - empty_bonus when one side holds no primitive and the
 * node is not flat, else 1 (Wald & Havran 2006). N counts primitives
 * referenced (a straddling primitive counts on both sides); from-hierarchy
 * builders weight a cut node by the primitives in its subtree.
 * The cost of a tree (C_SAM) is the root's recursive cost: an inner node
 * costs C_I + sum_children (SA_child / SA) * cost(child), a leaf K_I * N.
 *
 * Named sets: "default" (C_I 1, K_I 1.5, empty bonus 0.2: Wald & Havran's
 * K_T = 1, K_I = 1.5, lambda = 0.8) and "pbrt" (C_I 1, K_I 80, bonus 0.5:
 * pbrt-v3's KdTreeAccel). Every report names the set it used. */
#ifndef HS_SAH_H
#define HS_SAH_H

#include <math.h>
#include <string.h>
#include "scenes/base.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_sah {
    const char *name;
    double c_i;         /* cost of traversing an inner node */
    double k_i;         /* cost of one primitive test in a leaf */
    double empty_bonus; /* fraction taken off when one child is empty */
} hs_sah;

static inline hs_sah hs_sah_default(void) {
    hs_sah s = {"default", 1.0, 1.5, 0.2};
    return s;
}
static inline hs_sah hs_sah_pbrt(void) {
    hs_sah s = {"pbrt", 1.0, 80.0, 0.5};
    return s;
}
/* Looks a set up by name; returns 0 if unknown. */
static inline int hs_sah_by_name(const char *name, hs_sah *out) {
    if (strcmp(name, "default") == 0) {
        *out = hs_sah_default();
        return 1;
    }
    if (strcmp(name, "pbrt") == 0) {
        *out = hs_sah_pbrt();
        return 1;
    }
    return 0;
}

static inline double hs_sah_leaf(const hs_sah *s, double n) { return s->k_i * n; }

/* Cost of splitting a voxel of area 'area' into children of areas al, ar
 * holding nl and nr primitives (weights). 'flat' = the voxel has zero
 * extent on some axis (no empty bonus for cutting off a flat sliver). */
static inline double hs_sah_split(const hs_sah *s, double area, double al, double ar, double nl,
                                  double nr, int flat) {
    double pl = area > 0 ? al / area : 0.5, pr = area > 0 ? ar / area : 0.5;
    double c = s->c_i + s->k_i * (pl * nl + pr * nr);
    if ((nl == 0 || nr == 0) && !flat) c *= 1.0 - s->empty_bonus;
    return c;
}

/* Areas of the two halves of box b cut at 'pos' on 'axis'. */
static inline void hs_sah_halves(hs_aabb b, int axis, float pos, double *al, double *ar) {
    hs_aabb l = b, r = b;
    if (axis == 0) {
        l.hi.x = pos;
        r.lo.x = pos;
    } else if (axis == 1) {
        l.hi.y = pos;
        r.lo.y = pos;
    } else {
        l.hi.z = pos;
        r.lo.z = pos;
    }
    *al = hs_aabb_area(l);
    *ar = hs_aabb_area(r);
}

static inline int hs_aabb_flat(hs_aabb b) {
    return b.lo.x == b.hi.x || b.lo.y == b.hi.y || b.lo.z == b.hi.z;
}

/* Default depth cap: 8 + 1.3 log2 n (pbrt), at least 1. */
static inline unsigned hs_depth_cap(uint64_t n) {
    return n > 1 ? (unsigned)(8.0 + 1.3 * log2((double)n) + 0.5) : 8u;
}

#ifdef __cplusplus
}
#endif
#endif
