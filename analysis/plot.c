/* analysis/plot.c: gnuplot driver. */
#define _POSIX_C_SOURCE 200809L
#include "plot.h"
#include "scenes/outfile.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

int hs_plot_available(void) { return system("command -v gnuplot >/dev/null 2>&1") == 0; }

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

/* The plot's private working folder: data, script and gnuplot's output,
 * each registered for removal on SIGINT/SIGTERM (scenes/outfile.h). */
typedef struct plot_work {
    char dir[512], dat[600], script[600], out[600];
    int slot[4]; /* dir, dat, script, out */
} plot_work;

static void work_remove(plot_work *w) {
    const char *files[3] = {w->dat, w->script, w->out};
    for (int k = 0; k < 3; k++) {
        if (w->slot[k + 1] < 0) continue;
        unlink(files[k]);
        hs_tempreg_forget(w->slot[k + 1]);
        w->slot[k + 1] = -1;
    }
    if (w->slot[0] >= 0) {
        rmdir(w->dir);
        hs_tempreg_forget(w->slot[0]);
        w->slot[0] = -1;
    }
}

static hs_status work_make(plot_work *w, hs_err *err) {
    for (int k = 0; k < 4; k++) w->slot[k] = -1;
    const char *base = getenv("TMPDIR");
    if (!base || !*base || strchr(base, '\'') || strchr(base, '"') || strlen(base) > 400)
        base = "/tmp";
    snprintf(w->dir, sizeof w->dir, "%s/hiersah-plot.XXXXXX", base);
    if (!mkdtemp(w->dir))
        return hs_fail(err, HS_ERR_IO, "cannot make a temporary folder in %s for gnuplot: %s", base,
                       strerror(errno));
    snprintf(w->dat, sizeof w->dat, "%s/data", w->dir);
    snprintf(w->script, sizeof w->script, "%s/plot.gp", w->dir);
    snprintf(w->out, sizeof w->out, "%s/out", w->dir);
    const char *names[4] = {w->dir, w->dat, w->script, w->out};
    for (int k = 0; k < 4; k++) {
        hs_status st = hs_tempreg_add(names[k], k == 0, &w->slot[k], err);
        if (st != HS_OK) {
            work_remove(w);
            if (w->slot[0] < 0) rmdir(w->dir);
            return st;
        }
    }
    return HS_OK;
}

/* Copies gnuplot's output file into the real output. */
static hs_status copy_out(const char *from, const char *path, hs_err *err) {
    FILE *in = fopen(from, "rb");
    if (!in) return hs_fail(err, HS_ERR_IO, "gnuplot wrote no output for %s", path);
    hs_outfile o;
    hs_status st = hs_outfile_open(&o, path, err);
    if (st != HS_OK) {
        fclose(in);
        return st;
    }
    char buf[65536];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, in)) > 0)
        if (fwrite(buf, 1, n, o.fp) != n) break;
    int bad = ferror(in);
    fclose(in);
    if (bad) {
        hs_outfile_abort(&o);
        return hs_fail(err, HS_ERR_IO, "%s: cannot read gnuplot's output", path);
    }
    return hs_outfile_commit(&o, err);
}

hs_status hs_plot_write(const hs_plot *p, const char *path, hs_err *err) {
    int svg = ends_with(path, ".svg");
    if (!svg && !ends_with(path, ".png"))
        return hs_fail(err, HS_ERR_INPUT, "%s: plot file must end in .png or .svg", path);
    if (!hs_plot_available())
        return hs_fail(err, HS_ERR_IO,
                       "gnuplot not found (install the Debian package gnuplot-nox)");
    /* Refuse a directory or socket before running gnuplot. */
    hs_outfile_kind kind;
    hs_status st = hs_outfile_probe(path, &kind, err);
    if (st != HS_OK) return st;
    plot_work w;
    st = work_make(&w, err);
    if (st != HS_OK) return st;
    const char *dat = w.dat, *script = w.script;
    FILE *d = fopen(dat, "w");
    if (!d) {
        work_remove(&w);
        return hs_fail(err, HS_ERR_IO, "%s: cannot write plot data", dat);
    }
    for (size_t s = 0; s < p->nseries; s++) {
        for (size_t i = 0; i < p->series[s].m; i++)
            fprintf(d, "%.17g %.17g\n", p->series[s].x[i], p->series[s].y[i]);
        fprintf(d, "\n\n");
    }
    int dbad = ferror(d);
    if (fclose(d) != 0 || dbad) {
        work_remove(&w);
        return hs_fail(err, HS_ERR_IO, "%s: cannot write plot data", dat);
    }
    FILE *g = fopen(script, "w");
    if (!g) {
        work_remove(&w);
        return hs_fail(err, HS_ERR_IO, "%s: cannot write plot script", script);
    }
    if (svg)
        fprintf(g, "set terminal svg size 900,600 dynamic background rgb 'white'\n");
    else
        fprintf(g, "set terminal pngcairo size 1000,650 noenhanced\n");
    fprintf(g, "set output ");
    qstr(g, w.out);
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
    int gbad = ferror(g);
    if (fclose(g) != 0 || gbad) {
        work_remove(&w);
        return hs_fail(err, HS_ERR_IO, "%s: cannot write plot script", script);
    }
    char cmd[800];
    snprintf(cmd, sizeof cmd, "gnuplot '%s' 2>&1", script);
    FILE *pp = popen(cmd, "r");
    char msg[512] = "";
    if (pp) {
        size_t n = fread(msg, 1, sizeof msg - 1, pp);
        msg[n] = 0;
        while (fread(cmd, 1, sizeof cmd, pp) > 0) {
        }
    }
    int rc = pp ? pclose(pp) : -1;
    if (rc != 0) {
        work_remove(&w);
        char *nl = strchr(msg, '\n');
        if (nl) *nl = 0;
        return hs_fail(err, HS_ERR_IO, "gnuplot failed writing %s: %s", path, msg);
    }
    st = copy_out(w.out, path, err);
    work_remove(&w);
    return st;
}
