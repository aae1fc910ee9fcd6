/* scenes/gen_arch.c: facades, windows, columns and roofs (gen_arch.h). */
#include "gen_arch.h"

static void fpoint(const hs__facade *f, double s, double y, double d, double out[3]) {
    out[0] = f->o[0];
    out[1] = f->o[1] + y;
    out[2] = f->o[2];
    out[f->ua] += f->us * s;
    out[f->na] += f->ns * d;
}

void hs__fbox(hs__mb *b, const hs__facade *f, double s0, double s1, double y0, double y1, double d0,
              double d1) {
    double p[3], q[3];
    fpoint(f, s0, y0, d0, p);
    fpoint(f, s1, y1, d1, q);
    hs__mb_box(b, p[0] < q[0] ? p[0] : q[0], p[1] < q[1] ? p[1] : q[1], p[2] < q[2] ? p[2] : q[2],
               p[0] > q[0] ? p[0] : q[0], p[1] > q[1] ? p[1] : q[1], p[2] > q[2] ? p[2] : q[2]);
}

void hs__fquad(hs__mb *b, const hs__facade *f, double s0, double s1, double y0, double y1,
               double d) {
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

void hs__window(hs__mb *b, const hs__facade *f, double s, double y, double w, double h,
                int mullion) {
    double s0 = s - 0.5 * w, s1 = s + 0.5 * w;
    hs__fquad(b, f, s0, s1, y, y + h, 0.04);                            /* pane */
    hs__fbox(b, f, s0 - 0.12, s1 + 0.12, y - 0.14, y, 0, 0.28);         /* sill */
    hs__fbox(b, f, s0 - 0.10, s1 + 0.10, y + h, y + h + 0.22, 0, 0.16); /* lintel */
    if (mullion) {
        hs__fbox(b, f, s - 0.05, s + 0.05, y, y + h, 0, 0.1);
        hs__fbox(b, f, s0, s1, y + 0.62 * h, y + 0.62 * h + 0.08, 0, 0.1);
    }
}

void hs__column(hs__mb *b, double x, double z, double y0, double y1, double r, uint32_t seg) {
    hs__mb_box(b, x - 1.5 * r, y0, z - 1.5 * r, x + 1.5 * r, y0 + 0.5 * r, z + 1.5 * r);
    hs__mb_cyl(b, x, z, y0 + 0.5 * r, y1 - 0.5 * r, r, seg, 0);
    hs__mb_box(b, x - 1.4 * r, y1 - 0.5 * r, z - 1.4 * r, x + 1.4 * r, y1, z + 1.4 * r);
}

void hs__gable(hs__mb *b, double x0, double x1, double z0, double z1, double y, double rise,
               uint32_t nu, uint32_t nv) {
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

void hs__wall(hs__mb *b, const hs__facade *f, double len, double height, const hs__wallspec *w) {
    uint32_t nb = w->bays, nf = w->floors;
    if (!nb || !nf) return;
    /* Grid lines: s breaks at every opening edge, y breaks per floor (the
     * door's bay is handled as one tall opening on the ground floor). */
    uint32_t ns = 2 * nb + 2, ny = 2 * nf + 2;
    double sb[2 * 64 + 2], yb[2 * 64 + 2];
    if (nb > 64 || nf > 64) return;
    sb[0] = 0;
    for (uint32_t i = 0; i < nb; i++) {
        double c = len * (i + 0.5) / nb;
        sb[1 + 2 * i] = c - 0.5 * w->win_w;
        sb[2 + 2 * i] = c + 0.5 * w->win_w;
    }
    sb[ns - 1] = len;
    yb[0] = 0;
    for (uint32_t j = 0; j < nf; j++) {
        double fl = w->base + j * w->floor_h;
        yb[1 + 2 * j] = fl + w->sill;
        yb[2 + 2 * j] = fl + w->sill + w->win_h;
    }
    yb[ny - 1] = height;
    /* The openings must fit the wall with room around them. */
    for (uint32_t k = 1; k < ns; k++)
        if (!(sb[k] > sb[k - 1])) return;
    for (uint32_t k = 1; k < ny; k++)
        if (!(yb[k] > yb[k - 1])) return;
    uint32_t db = w->door ? nb / 2 : UINT32_MAX;
    /* Grid vertices (the door's bay gets its own at y = 0 below). */
    uint32_t first = b->nv;
    for (uint32_t yj = 0; yj < ny; yj++)
        for (uint32_t si = 0; si < ns; si++) {
            double p[3];
            fpoint(f, sb[si], yb[yj], 0, p);
            hs__mb_v(b, p[0], p[1], p[2]);
        }
    int right = (f->ua == 0 ? (f->na == 2 ? 1 : -1) : (f->na == 0 ? -1 : 1)) * f->us * f->ns;
    for (uint32_t yj = 0; yj + 1 < ny; yj++)
        for (uint32_t si = 0; si + 1 < ns; si++) {
            int win = (si & 1) && (yj & 1);
            uint32_t bay = si / 2, fl = yj / 2;
            /* Below the door: part of the door opening, not wall. */
            if (bay == db && (si & 1) && yj == 0) continue;
            if (win && !(bay == db && fl == 0)) {
                double s0 = sb[si], s1 = sb[si + 1], y0 = yb[yj], y1 = yb[yj + 1];
                hs__fquad(b, f, s0, s1, y0, y1, -0.15);                     /* pane */
                hs__fbox(b, f, s0 - 0.1, s1 + 0.1, y0 - 0.22, y0, 0, 0.32); /* sill */
                /* Reveals: the four sides of the opening. */
                double q[8][3];
                fpoint(f, s0, y0, 0, q[0]);
                fpoint(f, s1, y0, 0, q[1]);
                fpoint(f, s1, y1, 0, q[2]);
                fpoint(f, s0, y1, 0, q[3]);
                fpoint(f, s0, y0, -0.15, q[4]);
                fpoint(f, s1, y0, -0.15, q[5]);
                fpoint(f, s1, y1, -0.15, q[6]);
                fpoint(f, s0, y1, -0.15, q[7]);
                uint32_t v[8];
                for (int k = 0; k < 8; k++) v[k] = hs__mb_v(b, q[k][0], q[k][1], q[k][2]);
                for (int k = 0; k < 4; k++)
                    hs__mb_quad(b, v[k], v[4 + k], v[4 + (k + 1) % 4], v[(k + 1) % 4]);
                if (w->mullion) {
                    double sm = 0.5 * (s0 + s1), yt = y0 + 0.62 * (y1 - y0);
                    hs__fbox(b, f, sm - 0.06, sm + 0.06, y0, y1, -0.15, -0.05);
                    hs__fbox(b, f, s0, s1, yt - 0.05, yt + 0.05, -0.15, -0.05);
                }
                continue;
            }
            if (bay == db && fl == 0 && win) continue; /* the door, below */
            uint32_t a = first + yj * ns + si;
            if (right > 0)
                hs__mb_quad(b, a, a + 1, a + ns + 1, a + ns);
            else
                hs__mb_quad(b, a, a + ns, a + ns + 1, a + 1);
        }
    if (db != UINT32_MAX) {
        /* The door: one opening from the ground to the first window head,
         * a recessed leaf, reveals, a step and a hood. */
        double s0 = sb[2 * db + 1], s1 = sb[2 * db + 2], y1 = yb[2];
        hs__fquad(b, f, s0, s1, 0, y1, -0.25);
        double q[6][3];
        fpoint(f, s0, 0, 0, q[0]);
        fpoint(f, s0, y1, 0, q[1]);
        fpoint(f, s1, y1, 0, q[2]);
        fpoint(f, s1, 0, 0, q[3]);
        fpoint(f, s0, 0, -0.25, q[4]);
        fpoint(f, s0, y1, -0.25, q[5]);
        uint32_t v[8];
        for (int k = 0; k < 4; k++) v[k] = hs__mb_v(b, q[k][0], q[k][1], q[k][2]);
        v[4] = hs__mb_v(b, q[4][0], q[4][1], q[4][2]);
        v[5] = hs__mb_v(b, q[5][0], q[5][1], q[5][2]);
        fpoint(f, s1, y1, -0.25, q[0]);
        fpoint(f, s1, 0, -0.25, q[1]);
        v[6] = hs__mb_v(b, q[0][0], q[0][1], q[0][2]);
        v[7] = hs__mb_v(b, q[1][0], q[1][1], q[1][2]);
        hs__mb_quad(b, v[0], v[4], v[5], v[1]);                         /* left reveal */
        hs__mb_quad(b, v[1], v[5], v[6], v[2]);                         /* head */
        hs__mb_quad(b, v[2], v[6], v[7], v[3]);                         /* right reveal */
        hs__fbox(b, f, s0 - 0.4, s1 + 0.4, 0, 0.15, 0, 0.6);            /* step */
        hs__fbox(b, f, s0 - 0.3, s1 + 0.3, y1 + 0.1, y1 + 0.3, 0, 0.8); /* hood */
    }
    for (uint32_t i = 0; w->pilasters && i <= nb; i++) {
        double s = len * i / nb;
        double s0 = s - 0.25 < 0 ? 0 : s - 0.25, s1 = s + 0.25 > len ? len : s + 0.25;
        hs__fbox(b, f, s0, s1, 0, height - 0.3, 0, 0.18);
    }
    for (uint32_t j = 1; w->strings && j < nf; j++) {
        double y = w->base + j * w->floor_h;
        hs__fbox(b, f, 0, len, y - 0.12, y + 0.08, 0, 0.22);
    }
    if (w->cornice) {
        hs__fbox(b, f, -0.1, len + 0.1, height - 0.45, height - 0.2, 0, 0.35);
        hs__fbox(b, f, -0.2, len + 0.2, height - 0.2, height, 0, 0.5);
    }
    for (uint32_t j = 1; w->balconies && j < nf; j++)
        for (uint32_t i = 0; i < nb; i++) {
            if ((i + j) & 1) continue;
            double c = len * (i + 0.5) / nb, hw = 0.5 * w->win_w + 0.35;
            double y = w->base + j * w->floor_h;
            hs__fbox(b, f, c - hw, c + hw, y - 0.15, y, 0, 1.0);          /* slab */
            hs__fbox(b, f, c - hw, c + hw, y + 0.95, y + 1.05, 0.9, 1.0); /* rail */
            for (int k = 0; k < 5; k++) {
                double sk = c - hw + 0.1 + (2 * hw - 0.2) * k / 4;
                hs__fbox(b, f, sk - 0.04, sk + 0.04, y, y + 0.95, 0.9, 0.98);
            }
        }
}

/* Top grid (sign +1) or bottom grid (sign -1) of a cushion/pad; returns
 * its first vertex. The bottom bulges down from y = 0 when it is a pad. */
static uint32_t pad_grid(hs__mb *b, double w, double d, double h, uint32_t nu, uint32_t nv, int top,
                         int bulge) {
    uint32_t first = b->nv;
    for (uint32_t j = 0; j <= nv; j++)
        for (uint32_t i = 0; i <= nu; i++) {
            double u = 2.0 * i / nu - 1, v = 2.0 * j / nv - 1;
            double dome = (1 - u * u) * (1 - v * v);
            double y = top ? h * (0.6 + 0.4 * dome) : (bulge ? -0.4 * h * dome : 0.0);
            hs__mb_v(b, 0.5 * w * u, y, 0.5 * d * v);
        }
    for (uint32_t j = 0; j < nv; j++)
        for (uint32_t i = 0; i < nu; i++) {
            uint32_t a = first + j * (nu + 1) + i;
            if (top)
                hs__mb_quad(b, a, a + nu + 1, a + nu + 2, a + 1);
            else
                hs__mb_quad(b, a, a + 1, a + nu + 2, a + nu + 1);
        }
    return first;
}

/* Boundary of an (nu+1) x (nv+1) grid starting at first, walked around:
 * corners at 0, nu, nu+nv, 2nu+nv. */
static uint32_t grid_ring(uint32_t first, uint32_t nu, uint32_t nv, uint32_t *edge) {
    uint32_t k = 0;
    for (uint32_t i = 0; i < nu; i++) edge[k++] = first + i;
    for (uint32_t j = 0; j < nv; j++) edge[k++] = first + j * (nu + 1) + nu;
    for (uint32_t i = nu; i > 0; i--) edge[k++] = first + nv * (nu + 1) + i;
    for (uint32_t j = nv; j > 0; j--) edge[k++] = first + j * (nu + 1);
    return k;
}

static void pad_any(hs__mb *b, double w, double d, double h, uint32_t nu, uint32_t nv,
                    int two_sided) {
    if (nu < 1) nu = 1;
    if (nv < 1) nv = 1;
    if (2 * (nu + nv) > 4 * 256) return;
    uint32_t top = pad_grid(b, w, d, h, nu, nv, 1, 0);
    uint32_t et[4 * 256], eb[4 * 256];
    uint32_t nb = grid_ring(top, nu, nv, et);
    if (two_sided) {
        uint32_t bot = pad_grid(b, w, d, h, nu, nv, 0, 1);
        grid_ring(bot, nu, nv, eb);
    } else {
        /* The top's boundary dropped to y = 0, and a flat bottom. */
        for (uint32_t e = 0; e < nb; e++) {
            uint32_t t = et[e] - top, i = t % (nu + 1), j = t / (nu + 1);
            eb[e] = hs__mb_v(b, 0.5 * w * (2.0 * i / nu - 1), 0, 0.5 * d * (2.0 * j / nv - 1));
        }
        hs__mb_quad(b, eb[0], eb[2 * nu + nv], eb[nu + nv], eb[nu]);
    }
    for (uint32_t e = 0; e < nb; e++) {
        uint32_t f = (e + 1) % nb;
        hs__mb_quad(b, et[e], et[f], eb[f], eb[e]);
    }
}

void hs__cushion(hs__mb *b, double w, double d, double h, uint32_t nu, uint32_t nv) {
    pad_any(b, w, d, h, nu, nv, 0);
}

void hs__pad(hs__mb *b, double w, double d, double h, uint32_t nu, uint32_t nv) {
    pad_any(b, w, d, h, nu, nv, 1);
}
