/* tests/test_fit.c: least-squares fits and the gnuplot driver. */
#include <math.h>
#include <png.h>
#include <unistd.h>

#include "analysis/fit.h"
#include "analysis/plot.h"
#include "check.h"

static void linear_exact(void) {
    double x[5] = {1, 2, 3, 4, 5}, y[5];
    for (int i = 0; i < 5; i++) y[i] = 3 + 2 * x[i];
    hs_fit f;
    CHECK(hs_fit_linear(x, y, 5, &f));
    CHECK(fabs(f.a - 3) < 1e-12 && fabs(f.b - 2) < 1e-12 && fabs(f.r2 - 1) < 1e-12);
    y[2] += 1; /* noise lowers r2 */
    CHECK(hs_fit_linear(x, y, 5, &f));
    CHECK(f.r2 < 1);
}

static void power_slope(void) {
    double x[6], y[6];
    for (int i = 0; i < 6; i++) {
        x[i] = pow(10, i + 2);
        y[i] = 7 * x[i] * log2(x[i]); /* n log n: exponent a little above 1 */
    }
    hs_fit f;
    CHECK(hs_fit_power(x, y, 6, &f));
    CHECK_MSG(f.b > 1.02 && f.b < 1.12, "exponent %g", f.b);
    for (int i = 0; i < 6; i++) y[i] = 5 * x[i];
    CHECK(hs_fit_power(x, y, 6, &f));
    CHECK(fabs(f.b - 1) < 1e-9 && fabs(f.a - 5) < 1e-6);
}

static void degenerate(void) {
    double x[3] = {2, 2, 2}, y[3] = {1, 2, 3};
    hs_fit f;
    CHECK(!hs_fit_linear(x, y, 3, &f));
    CHECK(!hs_fit_linear(x, y, 1, &f));
    double z[3] = {0, -1, 0};
    CHECK(!hs_fit_power(z, y, 3, &f));
}

static void plot_png(void) {
    if (!hs_plot_available()) {
        printf("skipped: gnuplot is not installed (Debian package gnuplot-nox)\n");
        exit(77);
    }
    double x[4] = {1, 2, 3, 4}, y[4] = {2, 4, 6, 8.5};
    hs_plot_series s = {"work", x, y, 4, 1, 0, 2, 0};
    hs_plot p = {"test", "n", "work", NULL, 0, 0, &s, 1};
    char path[64];
    snprintf(path, sizeof path, "/tmp/hs_test_plot_%ld.png", (long)getpid());
    hs_err err;
    CHECK_OK(hs_plot_write(&p, path, &err), &err);
    FILE *f = fopen(path, "rb");
    CHECK(f != NULL);
    unsigned char sig[8];
    CHECK(fread(sig, 1, 8, f) == 8 && png_sig_cmp(sig, 0, 8) == 0);
    fclose(f);
    remove(path);
    CHECK(hs_plot_write(&p, "/tmp/x.jpg", &err) == HS_ERR_INPUT);
    CHECK(hs_plot_write(&p, "/nonexistent-dir/x.png", &err) == HS_ERR_IO);
}

HS_TEST_MAIN(HS_CASE(linear_exact), HS_CASE(power_slope), HS_CASE(degenerate), HS_CASE(plot_png))
