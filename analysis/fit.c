/* analysis/fit.c: least-squares fits. */
#include "fit.h"

#include <math.h>
#include <stdlib.h>

int hs_fit_linear(const double *x, const double *y, size_t m, hs_fit *o) {
    if (m < 2) return 0;
    double sx = 0, sy = 0;
    for (size_t i = 0; i < m; i++) { sx += x[i]; sy += y[i]; }
    double mx = sx / m, my = sy / m, sxx = 0, sxy = 0, syy = 0;
    for (size_t i = 0; i < m; i++) {
        double dx = x[i] - mx, dy = y[i] - my;
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    if (sxx == 0) return 0;
    o->b = sxy / sxx;
    o->a = my - o->b * mx;
    o->r2 = syy > 0 ? (sxy * sxy) / (sxx * syy) : 1.0;
    o->m = m;
    return 1;
}

int hs_fit_power(const double *x, const double *y, size_t m, hs_fit *o) {
    double *lx = malloc((m ? m : 1) * sizeof(double)), *ly = malloc((m ? m : 1) * sizeof(double));
    if (!lx || !ly) { free(lx); free(ly); return 0; }
    size_t k = 0;
    for (size_t i = 0; i < m; i++)
        if (x[i] > 0 && y[i] > 0) {
            lx[k] = log(x[i]);
            ly[k] = log(y[i]);
            k++;
        }
    hs_fit f;
    int ok = hs_fit_linear(lx, ly, k, &f);
    free(lx);
    free(ly);
    if (!ok) return 0;
    o->a = exp(f.a);
    o->b = f.b;
    o->r2 = f.r2;
    o->m = k;
    return 1;
}
