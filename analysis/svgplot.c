/* analysis/svgplot.c: plain SVG plots (svgplot.h). */
#include "svgplot.h"

#include <math.h>
#include <string.h>

static const char *palette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                "#9467bd", "#8c564b", "#e377c2", "#17becf"};

void hs_svg_text(FILE *f, const char *s) {
    for (; s && *s; s++) {
        switch (*s) {
        case '&': fputs("&amp;", f); break;
        case '<': fputs("&lt;", f); break;
        case '>': fputs("&gt;", f); break;
        case '"': fputs("&quot;", f); break;
        default: fputc(*s, f);
        }
    }
}

static int usable(double x, int logx) { return isfinite(x) && (!logx || x > 0); }

typedef struct axis {
    double lo, hi; /* data range (log10 units on a log axis) */
    int log;
} axis;

static double tr(const axis *ax, double v) { return ax->log ? log10(v) : v; }

/* Widens a degenerate range and pads it by 4%. */
static void pad(axis *ax) {
    if (!(ax->hi > ax->lo)) {
        double d = ax->log ? 0.5 : (fabs(ax->lo) > 0 ? fabs(ax->lo) * 0.1 : 1);
        ax->lo -= d;
        ax->hi += d;
    }
    double d = (ax->hi - ax->lo) * 0.04;
    ax->lo -= d;
    ax->hi += d;
}

static double nice_step(double span) {
    double raw = span / 6, p = pow(10, floor(log10(raw))), r = raw / p;
    return (r < 1.5 ? 1 : r < 3 ? 2 : r < 7 ? 5 : 10) * p;
}

static void fmt_tick(double v, int log, char *buf, size_t cap) {
    if (log) v = pow(10, v);
    double a = fabs(v);
    if (a != 0 && (a >= 1e5 || a < 1e-3))
        snprintf(buf, cap, "%.3g", v);
    else
        snprintf(buf, cap, "%.6g", fabs(v) < 1e-12 ? 0.0 : v);
}

void hs_svg_write(const hs_svg_plot *p, int standalone, FILE *f) {
    int W = p->width ? p->width : 640, H = p->height ? p->height : 400;
    double L = 78, R = 20, T = 34, B = 50;
    axis ax = {INFINITY, -INFINITY, p->logx}, ay = {INFINITY, -INFINITY, p->logy};
    size_t drawn = 0;
    for (size_t s = 0; s < p->nseries; s++)
        for (size_t i = 0; i < p->series[s].m; i++) {
            double x = p->series[s].x[i], y = p->series[s].y[i];
            if (!usable(x, p->logx) || !usable(y, p->logy)) continue;
            x = tr(&ax, x);
            y = tr(&ay, y);
            ax.lo = fmin(ax.lo, x), ax.hi = fmax(ax.hi, x);
            ay.lo = fmin(ay.lo, y), ay.hi = fmax(ay.hi, y);
            drawn++;
        }
    int fixed = p->ylo < p->yhi && usable(p->ylo, p->logy) && usable(p->yhi, p->logy);
    double ylo = 0, yhi = 0;
    if (fixed) {
        ylo = tr(&ay, p->ylo);
        yhi = tr(&ay, p->yhi);
    }
    fprintf(f,
            "<svg %swidth=\"%d\" height=\"%d\" viewBox=\"0 0 %d %d\" font-family=\"sans-serif\" "
            "font-size=\"11\">\n",
            standalone ? "xmlns=\"http://www.w3.org/2000/svg\" " : "", W, H, W, H);
    fprintf(f, "<rect x=\"0\" y=\"0\" width=\"%d\" height=\"%d\" fill=\"white\"/>\n", W, H);
    fprintf(f, "<text x=\"%d\" y=\"18\" text-anchor=\"middle\" font-size=\"13\">", W / 2);
    hs_svg_text(f, p->title);
    fprintf(f, "</text>\n");
    double pw = W - L - R, ph = H - T - B;
    fprintf(f,
            "<rect x=\"%.0f\" y=\"%.0f\" width=\"%.0f\" height=\"%.0f\" fill=\"none\" "
            "stroke=\"#444\"/>\n",
            L, T, pw, ph);
    if (!drawn) {
        fprintf(f, "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\">no data</text>\n</svg>\n",
                L + pw / 2, T + ph / 2);
        return;
    }
    pad(&ax);
    if (fixed) ay.lo = ylo, ay.hi = yhi;
    pad(&ay);
#define PX(v) (L + ((v)-ax.lo) / (ax.hi - ax.lo) * pw)
#define PY(v) (T + ph - ((v)-ay.lo) / (ay.hi - ay.lo) * ph)
    for (int k = 0; k < 2; k++) { /* ticks and grid */
        const axis *a = k ? &ay : &ax;
        double tick[64];
        size_t nt = 0;
        if (a->log && a->hi - a->lo < 1.5) {
            static const double m125[] = {1, 2, 5}, m19[] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
            int few = a->hi - a->lo < 0.8; /* under a factor 6: every digit */
            const double *mant = few ? m19 : m125;
            for (double d = floor(a->lo); d <= ceil(a->hi) && nt < 60; d++)
                for (int q = 0; q < (few ? 9 : 3) && nt < 60; q++) {
                    double v = d + log10(mant[q]);
                    if (v >= a->lo && v <= a->hi) tick[nt++] = v;
                }
        } else {
            double step = a->log ? fmax(1, floor((a->hi - a->lo) / 6)) : nice_step(a->hi - a->lo);
            for (double v = ceil(a->lo / step) * step; v <= a->hi + 1e-9 * step && nt < 60;
                 v += step)
                tick[nt++] = v;
        }
        double last = -1e9; /* pixel position of the last label */
        for (size_t ti = 0; ti < nt; ti++) {
            double v = tick[ti], at = k ? -PY(v) : PX(v);
            char lab[32] = "";
            /* labels closer than their width (x) or height (y) are left out */
            if (at - last >= (k ? 14 : 52)) {
                fmt_tick(v, a->log, lab, sizeof lab);
                last = at;
            }
            if (!k)
                fprintf(f,
                        "<line x1=\"%.1f\" y1=\"%.0f\" x2=\"%.1f\" y2=\"%.0f\" stroke=\"#ddd\"/>"
                        "<text x=\"%.1f\" y=\"%.0f\" text-anchor=\"middle\">%s</text>\n",
                        PX(v), T, PX(v), T + ph, PX(v), T + ph + 14, lab);
            else
                fprintf(f,
                        "<line x1=\"%.0f\" y1=\"%.1f\" x2=\"%.0f\" y2=\"%.1f\" stroke=\"#ddd\"/>"
                        "<text x=\"%.0f\" y=\"%.1f\" text-anchor=\"end\">%s</text>\n",
                        L, PY(v), L + pw, PY(v), L - 4, PY(v) + 4, lab);
        }
    }
    fprintf(f, "<text x=\"%.0f\" y=\"%d\" text-anchor=\"middle\">", L + pw / 2, H - 12);
    hs_svg_text(f, p->xlabel);
    fprintf(f, "%s</text>\n", p->logx ? " (log)" : "");
    fprintf(f, "<text transform=\"translate(14,%.0f) rotate(-90)\" text-anchor=\"middle\">",
            T + ph / 2);
    hs_svg_text(f, p->ylabel);
    fprintf(f, "%s</text>\n", p->logy ? " (log)" : "");
    for (size_t s = 0; s < p->nseries; s++) {
        const hs_svg_series *se = &p->series[s];
        const char *col = se->color ? se->color : palette[s % 8];
        unsigned st = se->style ? se->style : HS_SVG_POINTS;
        if (st & (HS_SVG_LINE | HS_SVG_DASHED)) {
            fprintf(f, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.5\"%s points=\"",
                    col, st & HS_SVG_DASHED ? " stroke-dasharray=\"5,3\"" : "");
            for (size_t i = 0; i < se->m; i++)
                if (usable(se->x[i], p->logx) && usable(se->y[i], p->logy))
                    fprintf(f, "%.1f,%.1f ", PX(tr(&ax, se->x[i])),
                            PY(fmin(fmax(tr(&ay, se->y[i]), ay.lo), ay.hi)));
            fprintf(f, "\"/>\n");
        }
        if (st & HS_SVG_POINTS)
            for (size_t i = 0; i < se->m; i++) {
                if (!usable(se->x[i], p->logx) || !usable(se->y[i], p->logy)) continue;
                double y = tr(&ay, se->y[i]), yc = fmin(fmax(y, ay.lo), ay.hi);
                double r = se->radius > 0 ? se->radius : 3;
                if (yc != y) /* outside the fixed range: on the edge, open */
                    fprintf(f,
                            "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.1f\" fill=\"none\" "
                            "stroke=\"%s\"/>\n",
                            PX(tr(&ax, se->x[i])), PY(yc), r, col);
                else
                    fprintf(f, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.1f\" fill=\"%s\"/>\n",
                            PX(tr(&ax, se->x[i])), PY(y), r, col);
            }
        double ly = T + 14 + 14 * (double)s;
        fprintf(f,
                "<rect x=\"%.0f\" y=\"%.0f\" width=\"10\" height=\"10\" fill=\"%s\"/>"
                "<text x=\"%.0f\" y=\"%.0f\">",
                L + 8, ly - 9, col, L + 22, ly);
        hs_svg_text(f, se->label);
        fprintf(f, "</text>\n");
    }
#undef PX
#undef PY
    fprintf(f, "</svg>\n");
}
