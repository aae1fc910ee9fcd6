/* analysis/plot.c: gnuplot driver. */
#define _POSIX_C_SOURCE 200809L
#include "plot.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

int hs_plot_available(void) {
    return system("command -v gnuplot >/dev/null 2>&1") == 0;
}

static void qstr(FILE *f, const char *s) {
    fputc('"', f);
    for (; s && *s; s++) {
        if (*s == '"' || *s == '\\') fputc('\\', f);
        fputc(*s, f);
    }
    fputc('"', f);
}

static int ends_with(const char *s, const char *suf) {
    size_t n = strlen(s), m = strlen(suf);
    return n >= m && strcmp(s + n - m, suf) == 0;
}

hs_status hs_plot_write(const hs_plot *p, const char *path, hs_err *err) {
    int svg = ends_with(path, ".svg");
    if (!svg && !ends_with(path, ".png"))
        return hs_fail(err, HS_ERR_INPUT, "%s: plot file must end in .png or .svg", path);
    if (!hs_plot_available())
        return hs_fail(err, HS_ERR_IO, "gnuplot not found (install the Debian package gnuplot-nox)");
    if (strchr(path, '\'') || strlen(path) > 3000)
        return hs_fail(err, HS_ERR_INPUT, "%s: plot path must not contain a quote or be that long", path);
    char tmp[4096], dat[4096], script[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid());
    snprintf(dat, sizeof dat, "%s.dat.%ld", path, (long)getpid());
    snprintf(script, sizeof script, "%s.gp.%ld", path, (long)getpid());
    FILE *d = fopen(dat, "w");
    if (!d) return hs_fail(err, HS_ERR_IO, "%s: cannot write plot data", dat);
    for (size_t s = 0; s < p->nseries; s++) {
        for (size_t i = 0; i < p->series[s].m; i++)
            fprintf(d, "%.17g %.17g\n", p->series[s].x[i], p->series[s].y[i]);
        fprintf(d, "\n\n");
    }
    fclose(d);
    FILE *g = fopen(script, "w");
    if (!g) {
        remove(dat);
        return hs_fail(err, HS_ERR_IO, "%s: cannot write plot script", script);
    }
    if (svg)
        fprintf(g, "set terminal svg size 900,600 dynamic background rgb 'white'\n");
    else
        fprintf(g, "set terminal pngcairo size 1000,650 noenhanced\n");
    fprintf(g, "set output ");
    qstr(g, tmp);
    fprintf(g, "\nset title ");
    qstr(g, p->title ? p->title : "");
    fprintf(g, "\nset xlabel ");
    qstr(g, p->xlabel ? p->xlabel : "");
    fprintf(g, "\nset ylabel ");
    qstr(g, p->ylabel ? p->ylabel : "");
    fprintf(g, "\nset grid\nset key left top\n");
    if (p->y2label) {
        fprintf(g, "set y2label ");
        qstr(g, p->y2label);
        fprintf(g, "\nset y2tics\nset ytics nomirror\n");
    }
    if (p->logx) fprintf(g, "set logscale x\n");
    if (p->logy) fprintf(g, "set logscale y\n");
    fprintf(g, "plot ");
    int first = 1;
    for (size_t s = 0; s < p->nseries; s++) {
        const hs_plot_series *se = &p->series[s];
        fprintf(g, "%s", first ? "" : ", ");
        first = 0;
        qstr(g, dat);
        fprintf(g, " index %zu using 1:2 with linespoints pt 7 axes x1y%d title ", s,
                se->axis2 ? 2 : 1);
        qstr(g, se->title ? se->title : "");
        if (se->has_fit && se->m) {
            double lo = se->x[0], hi = se->x[0];
            for (size_t i = 1; i < se->m; i++) {
                if (se->x[i] < lo) lo = se->x[i];
                if (se->x[i] > hi) hi = se->x[i];
            }
            char ft[256];
            snprintf(ft, sizeof ft, "fit: %.4g + %.4g x", se->fit_a, se->fit_b);
            fprintf(g, ", [%.17g:%.17g] %.17g + %.17g*x with lines dt 2 axes x1y%d title ", lo, hi,
                    se->fit_a, se->fit_b, se->axis2 ? 2 : 1);
            qstr(g, ft);
        }
    }
    fprintf(g, "\nunset output\n");
    fclose(g);
    char cmd[8400];
    snprintf(cmd, sizeof cmd, "gnuplot '%s' 2>&1", script);
    FILE *pp = popen(cmd, "r");
    char msg[512] = "";
    if (pp) {
        size_t n = fread(msg, 1, sizeof msg - 1, pp);
        msg[n] = 0;
    }
    int rc = pp ? pclose(pp) : -1;
    remove(dat);
    remove(script);
    if (rc != 0) {
        remove(tmp);
        char *nl = strchr(msg, '\n');
        if (nl) *nl = 0;
        return hs_fail(err, HS_ERR_IO, "gnuplot failed writing %s: %s", path, msg);
    }
    if (rename(tmp, path) != 0) {
        remove(tmp);
        return hs_fail(err, HS_ERR_IO, "%s: cannot write plot", path);
    }
    return HS_OK;
}
