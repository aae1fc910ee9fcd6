/* analysis/fit.h: least-squares fits for complexity checks.
 *
 * Fits y = a + b x (linear) and log y = log c + k log x (power law: k is the
 * empirical exponent; O(n) work shows k close to 1, O(n log n) a little
 * above, flat work per element k close to 0 when y is work/n).
 * Ownership: none; inputs are borrowed for the call. Thread-safe.
 * Complexity: O(m) for m points. */
#ifndef HS_FIT_H
#define HS_FIT_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_fit {
    double a, b;  /* linear: y = a + b x; power: y = a x^b */
    double r2;    /* coefficient of determination of the fitted form */
    size_t m;     /* points used */
} hs_fit;

/* Returns 0 if fewer than 2 points or all x equal. */
int hs_fit_linear(const double *x, const double *y, size_t m, hs_fit *out);
/* Power law through log-log least squares; points with x or y <= 0 are
 * skipped. Returns 0 if fewer than 2 usable points. */
int hs_fit_power(const double *x, const double *y, size_t m, hs_fit *out);

#ifdef __cplusplus
}
#endif
#endif
