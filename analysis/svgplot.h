/* analysis/svgplot.h: scatter and line plots written as plain SVG, for
 * reports (inlined in HTML) and the pareto verb (a .svg file).
 *
 * Why not gnuplot (analysis/plot.h) here: a report inlines many small
 * plots; writing them directly needs no external program per plot, gives
 * the same bytes on every machine, and an inline plot carries no
 * namespace URLs (HTML5 inline SVG needs none), so a report page holds no
 * http(s) reference at all. Standalone files get the SVG namespace.
 * A plot has axes with ticks (linear: 1-2-5 steps; log: decades), labels,
 * a title, a legend, and series drawn as points (circles), lines through
 * the points in the given order, or both. A log axis over less than 1.5
 * decades gets ticks at 1, 2, 5 times powers of ten (under 0.8 decades
 * at every digit). Points with a non-finite
 * coordinate, or <= 0 on a log axis, are skipped. Text is escaped.
 * Ownership: borrows everything for the call. Thread-safety: reentrant.
 * Complexity: O(points). */
#ifndef HS_SVGPLOT_H
#define HS_SVGPLOT_H

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

enum { HS_SVG_POINTS = 1, HS_SVG_LINE = 2, HS_SVG_DASHED = 4 };

typedef struct hs_svg_series {
    const char *label;
    const double *x, *y;
    size_t m;
    unsigned style;    /* HS_SVG_* bits; 0 means points */
    const char *color; /* CSS colour; NULL: from a palette by index */
    double radius;     /* points; 0: 3 */
} hs_svg_series;

typedef struct hs_svg_plot {
    const char *title, *xlabel, *ylabel;
    int logx, logy;
    int width, height; /* pixels; 0: 640 x 400 */
    double ylo, yhi;   /* fixed y range when ylo < yhi (data units): points
                          outside are drawn on the edge as open circles */
    const hs_svg_series *series;
    size_t nseries;
} hs_svg_plot;

/* Writes one <svg> element. standalone = 1 adds the SVG namespace (for a
 * .svg file); 0 for inline use in HTML. A plot with no drawable point
 * still gets its frame and the text "no data". */
void hs_svg_write(const hs_svg_plot *p, int standalone, FILE *f);
/* Writes s with & < > " escaped (for SVG and HTML text). */
void hs_svg_text(FILE *f, const char *s);

#ifdef __cplusplus
}
#endif
#endif
