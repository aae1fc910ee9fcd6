/* scenes/gen_arch.h: architectural pieces shared by the courtyard and
 * conference generators (private to scenes/gen*.c): facades with windows,
 * gabled roofs, columns, trees. Y is up; facades are axis-aligned.
 * Each helper says how many triangles it adds. */
#ifndef HS_GEN_ARCH_H
#define HS_GEN_ARCH_H

#include "gen_internal.h"

/* An axis-aligned facade: points are o + s * U + y * Y + d * N where U is
 * the horizontal axis `ua` (0 = x, 2 = z) with sign us, and N the outward
 * normal axis `na` with sign ns. */
typedef struct hs__facade {
    double o[3];
    int ua, us, na, ns;
} hs__facade;

/* The box spanning [s0,s1] x [y0,y1] x [d0,d1] in facade coordinates
 * (12 triangles). */
void hs__fbox(hs__mb *b, const hs__facade *f, double s0, double s1, double y0, double y1, double d0,
              double d1);
/* A quad in the facade plane offset d (2 triangles). */
void hs__fquad(hs__mb *b, const hs__facade *f, double s0, double s1, double y0, double y1,
               double d);
/* A window of width w and height h with its sill at (s, y): a pane, a sill
 * and a lintel (26 triangles); with mullion, also a central mullion and a
 * transom (50 triangles). */
#define HS__WINDOW_TRIS 26u
#define HS__WINDOW_MULLION_TRIS 50u
void hs__window(hs__mb *b, const hs__facade *f, double s, double y, double w, double h,
                int mullion);
/* A wall with a grid of window openings, tessellated around them: wall
 * quads share a grid of vertices, each opening has a pane recessed by
 * 0.15 m and four reveal quads, and a sill box below it. Options add a
 * mullion cross in each opening, balconies (slab, rail, balusters) on the
 * upper floors, pilasters between bays, a string course at every floor, a
 * door instead of the middle ground-floor window, and a cornice. The wall
 * spans s in [0, len] and y in [0, height] of facade f. */
typedef struct hs__wallspec {
    uint32_t bays, floors;
    double base;    /* height of the first floor above the ground */
    double floor_h; /* floor to floor */
    double sill;    /* sill above the floor */
    double win_w, win_h;
    int mullion, balconies, pilasters, strings, door, cornice;
} hs__wallspec;
void hs__wall(hs__mb *b, const hs__facade *f, double len, double height, const hs__wallspec *w);

/* A cushion on [-w/2, w/2] x [-d/2, d/2], bottom at y = 0: a top surface
 * split nu x nv and bulging to height h in the middle (edges at 0.6 h), four
 * sides of one strip each, a flat bottom; closed, 2*nu*nv + 4*(nu+nv) + 2
 * triangles. Seen from above, most of it faces the viewer. */
void hs__cushion(hs__mb *b, double w, double d, double h, uint32_t nu, uint32_t nv);
/* The same with the bottom tessellated and bulging like the top (a
 * two-sided pad, e.g. a chair back): 4*nu*nv + 4*(nu+nv) triangles. */
void hs__pad(hs__mb *b, double w, double d, double h, uint32_t nu, uint32_t nv);
static inline uint32_t hs__cushion_tris(uint32_t nu, uint32_t nv) {
    return 2 * nu * nv + 4 * (nu + nv) + 2;
}

/* A column of radius r from y0 to y1 at (x, z) with a square base and
 * capital: 2*seg + 24 triangles (open shaft, closed boxes). */
void hs__column(hs__mb *b, double x, double z, double y0, double y1, double r, uint32_t seg);
static inline uint32_t hs__column_tris(uint32_t seg) { return 2 * seg + 24; }
/* A gabled roof over [x0,x1] x [z0,z1] from eave height y to ridge height
 * y + rise, ridge along x: two slopes split nu x nv each, two gable ends,
 * and closed underside: 4*nu*nv + 4 triangles. */
void hs__gable(hs__mb *b, double x0, double x1, double z0, double z1, double y, double rise,
               uint32_t nu, uint32_t nv);

#endif
