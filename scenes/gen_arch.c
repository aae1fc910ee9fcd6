/* scenes/gen_arch.c: facades, windows, columns and roofs (gen_arch.h). */
#include "gen_arch.h"

static void fpoint(const hs__facade *f, double s, double y, double d,
                   double out[3]) {
    out[0] = f->o[0];
    out[1] = f->o[1] + y;
    out[2] = f->o[2];
    out[f->ua] += f->us * s;
    out[f->na] += f->ns * d;
}

void hs__fbox(hs__mb *b, const hs__facade *f, double s0, double s1, double y0,
              double y1, double d0, double d1) {
    double p[3], q[3];
    fpoint(f, s0, y0, d0, p);
    fpoint(f, s1, y1, d1, q);
    hs__mb_box(b, p[0] < q[0] ? p[0] : q[0], p[1] < q[1] ? p[1] : q[1],
               p[2] < q[2] ? p[2] : q[2], p[0] > q[0] ? p[0] : q[0],
               p[1] > q[1] ? p[1] : q[1], p[2] > q[2] ? p[2] : q[2]);
}

void hs__fquad(hs__mb *b, const hs__facade *f, double s0, double s1,
               double y0, double y1, double d) {
    double p[4][3];
    fpoint(f, s0, y0, d, p[0]);
    fpoint(f, s1, y0, d, p[1]);
    fpoint(f, s1, y1, d, p[2]);
    fpoint(f, s0, y1, d, p[3]);
    uint32_t v[4];
    for (int k = 0; k < 4; k++) v[k] = hs__mb_v(b, p[k][0], p[k][1], p[k][2]);
    /* Facing outwards: (U x Y) . N decides the winding. */
    int right = (f->ua == 0 ? (f->na == 2 ? 1 : -1) : (f->na == 0 ? -1 : 1)) * f->us * f->ns;
    if (right > 0)
        hs__mb_quad(b, v[0], v[1], v[2], v[3]);
    else
        hs__mb_quad(b, v[0], v[3], v[2], v[1]);
}

void hs__window(hs__mb *b, const hs__facade *f, double s, double y, double w,
                double h, int mullion) {
    double s0 = s - 0.5 * w, s1 = s + 0.5 * w;
    hs__fquad(b, f, s0, s1, y, y + h, 0.04);                     /* pane */
    hs__fbox(b, f, s0 - 0.12, s1 + 0.12, y - 0.14, y, 0, 0.28);      /* sill */
    hs__fbox(b, f, s0 - 0.10, s1 + 0.10, y + h, y + h + 0.22, 0, 0.16); /* lintel */
    if (mullion) {
        hs__fbox(b, f, s - 0.05, s + 0.05, y, y + h, 0, 0.1);
        hs__fbox(b, f, s0, s1, y + 0.62 * h, y + 0.62 * h + 0.08, 0, 0.1);
    }
}

void hs__column(hs__mb *b, double x, double z, double y0, double y1, double r,
                uint32_t seg) {
    hs__mb_box(b, x - 1.5 * r, y0, z - 1.5 * r, x + 1.5 * r, y0 + 0.5 * r, z + 1.5 * r);
    hs__mb_cyl(b, x, z, y0 + 0.5 * r, y1 - 0.5 * r, r, seg, 0);
    hs__mb_box(b, x - 1.4 * r, y1 - 0.5 * r, z - 1.4 * r, x + 1.4 * r, y1, z + 1.4 * r);
}

void hs__gable(hs__mb *b, double x0, double x1, double z0, double z1, double y,
               double rise, uint32_t nu, uint32_t nv) {
    double zm = 0.5 * (z0 + z1);
    /* South slope (z0 up to the ridge) and north slope (z1 up to it). */
    double o1[3] = {x0, y, z0}, u1[3] = {x1 - x0, 0, 0}, v1[3] = {0, rise, zm - z0};
    hs__mb_panel(b, o1, u1, v1, nu, nv);
    double o2[3] = {x1, y, z1}, u2[3] = {x0 - x1, 0, 0}, v2[3] = {0, rise, zm - z1};
    hs__mb_panel(b, o2, u2, v2, nu, nv);
    uint32_t a = hs__mb_v(b, x0, y, z0), c = hs__mb_v(b, x0, y, z1),
             r0 = hs__mb_v(b, x0, y + rise, zm);
    uint32_t d = hs__mb_v(b, x1, y, z0), e = hs__mb_v(b, x1, y, z1),
             r1 = hs__mb_v(b, x1, y + rise, zm);
    hs__mb_t(b, a, c, r0); /* gable ends */
    hs__mb_t(b, d, r1, e);
    hs__mb_quad(b, a, d, e, c); /* underside */
}
