/* analysis/plot.h: PNG/SVG line plots through gnuplot (Debian gnuplot-nox,
 * run as a program: it draws axes, labels and fits better than hand-written
 * raster code).
 *
 * A plot is one or more series of (x, y) points, each drawn as points, plus
 * optional fitted lines y = a + b x. The output format follows the file name
 * (.png via pngcairo, .svg). gnuplot works in a private folder made with
 * mkdtemp under $TMPDIR (else /tmp): data, script and its output, removed
 * after the call and on SIGINT/SIGTERM; the output is then copied into path
 * opened with scenes/outfile.h (a regular file by temporary file and
 * rename: no partial file on failure; a device, FIFO or "-" written
 * through).
 * Ownership: all inputs borrowed for the call. Thread-safety: reentrant
 * (temporary folders are unique per call). */
#ifndef HS_PLOT_H
#define HS_PLOT_H

#include <stddef.h>

#include "scenes/base.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_plot_series {
    const char *title;
    const double *x, *y;
    size_t m;
    int has_fit; /* draw y = fit_a + fit_b x over the series' x range */
    double fit_a, fit_b;
    int axis2; /* 1: plot against the right-hand y axis */
} hs_plot_series;

typedef struct hs_plot {
    const char *title, *xlabel, *ylabel, *y2label;
    int logx, logy;
    const hs_plot_series *series;
    size_t nseries;
} hs_plot;

/* 1 if a gnuplot program is on PATH. */
int hs_plot_available(void);
/* Writes the plot to path (.png or .svg). HS_ERR_IO with a message when
 * gnuplot is missing or fails. */
hs_status hs_plot_write(const hs_plot *p, const char *path, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
