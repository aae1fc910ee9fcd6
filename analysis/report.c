/* analysis/report.c: the HTML and Markdown report of a results folder
 * (report.h). */
#define _POSIX_C_SOURCE 200809L
#include "report.h"

#include <dirent.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fit.h"
#include "jsonl_in.h"
#include "pareto.h"
#include "scenes/outfile.h"
#include "svgplot.h"

/* ==== reading records ================================================== */

/* The member at a dotted path ("run.work"), or NULL. */
static json_t *jget(json_t *o, const char *path) {
    char part[64];
    while (o && *path) {
        const char *dot = strchr(path, '.');
        size_t len = dot ? (size_t)(dot - path) : strlen(path);
        if (len >= sizeof part) return NULL;
        memcpy(part, path, len);
        part[len] = 0;
        o = json_is_object(o) ? json_object_get(o, part) : NULL;
        path += len + (dot ? 1 : 0);
    }
    return o;
}
static double jnum(json_t *o, const char *path) {
    json_t *v = jget(o, path);
    return json_is_number(v) ? json_number_value(v) : NAN;
}
static const char *jstr(json_t *o, const char *path) {
    json_t *v = jget(o, path);
    return json_is_string(v) ? json_string_value(v) : NULL;
}
static int jtrue(json_t *o, const char *path) { return json_is_true(jget(o, path)); }

typedef struct spoint { /* one sweep record */
    char *series;       /* grouping key */
    double x, work, time, c_sam;
    int lazy;
} spoint;

typedef struct prow { /* one pareto record */
    char *group, *label;
    double build_s, work, c_sam, cost, csam_err, ray_err;
    int front_time, front_work, is_default, is_ref, lean;
} prow;

typedef struct crow { /* one check record */
    char *claim, *input, *verdict, *reason;
    double seconds, q_prime, big_q;
} crow;

typedef struct rep {
    spoint *sp;
    size_t nsp, csp;
    prow *pr;
    size_t npr, cpr;
    crow *cr;
    size_t ncr, ccr;
    char **other; /* "file:line" of records of no known kind (first 20) */
    size_t nother;
    char **images; /* png paths */
    size_t nimages;
} rep;

#define GROW(arr, n, cap)                                      \
    do {                                                       \
        if ((n) == (cap)) {                                    \
            (cap) = (cap) ? 2 * (cap) : 64;                    \
            (arr) = hs_xrealloc((arr), (cap) * sizeof *(arr)); \
        }                                                      \
    } while (0)

static char *xdup(const char *s) {
    char *d = hs_strdup(s ? s : "");
    HS_CHECK(d);
    return d;
}

static char *fmt_series(json_t *o) {
    char buf[1024], av[32] = "-", sv[32] = "-";
    double a = jnum(o, "a"), s = jnum(o, "samples");
    if (isfinite(a)) snprintf(av, sizeof av, "%.0f", a);
    if (isfinite(s)) snprintf(sv, sizeof sv, "%.0f", s);
    const char *file = jstr(o, "file");
    if (file)
        snprintf(buf, sizeof buf, "%s view=%s %s%s a=%s samples=%s res=%s", file,
                 jstr(o, "view") ? jstr(o, "view") : "?", jstr(o, "builder"),
                 jnum(o, "lazy") == 1 ? " lazy" : "", av, sv, jstr(o, "res") ? jstr(o, "res") : "");
    else
        snprintf(buf, sizeof buf, "%s seed=%.0f view=%s %s%s a=%s samples=%s res=%s",
                 jstr(o, "family") ? jstr(o, "family") : "?", jnum(o, "seed"),
                 jstr(o, "view") ? jstr(o, "view") : "?", jstr(o, "builder"),
                 jnum(o, "lazy") == 1 ? " lazy" : "", av, sv, jstr(o, "res") ? jstr(o, "res") : "");
    return xdup(buf);
}

static void add_record(rep *r, json_t *o, const char *src, size_t lnum) {
    const char *schema = jstr(o, "schema");
    if (schema && !strcmp(schema, "hiersah-sweep/1") && jstr(o, "builder")) {
        GROW(r->sp, r->nsp, r->csp);
        spoint *p = &r->sp[r->nsp++];
        p->series = fmt_series(o);
        p->x = jnum(o, "x");
        p->work = jnum(o, "work");
        p->time = jnum(o, "lean_build_s");
        p->c_sam = jnum(o, "c_sam");
        p->lazy = jnum(o, "lazy") == 1;
        return;
    }
    const char *sw = jstr(o, "sweep");
    if (!schema && sw && (!strcmp(sw, "n") || !strcmp(sw, "v")) && jstr(o, "kd")) {
        char buf[512];
        snprintf(buf, sizeof buf, "sweep %s: %s %s%s", sw, jstr(o, "family"), jstr(o, "kd"),
                 jnum(o, "lazy") == 1 ? " lazy" : "");
        GROW(r->sp, r->nsp, r->csp);
        spoint *p = &r->sp[r->nsp++];
        p->series = xdup(buf);
        p->x = jnum(o, "x");
        p->work = jnum(o, "run.work");
        p->time = jnum(o, "lean_build_s");
        p->c_sam = jnum(o, "run.c_sam");
        p->lazy = !strcmp(sw, "v") || jnum(o, "lazy") == 1;
        return;
    }
    if (schema && !strcmp(schema, "hiersah-pareto/1") && jstr(o, "builder")) {
        char g[512], l[256];
        snprintf(g, sizeof g, "%s, n = %.0f, view %s at %s", jstr(o, "scene"), jnum(o, "n"),
                 jstr(o, "view") ? jstr(o, "view") : "?", jstr(o, "res") ? jstr(o, "res") : "?");
        size_t k = (size_t)snprintf(l, sizeof l, "%s", jstr(o, "builder"));
        if (isfinite(jnum(o, "a")) && k < sizeof l)
            k += (size_t)snprintf(l + k, sizeof l - k, " a=%.0f", jnum(o, "a"));
        if (isfinite(jnum(o, "samples")) && k < sizeof l)
            snprintf(l + k, sizeof l - k, " s=%.0f", jnum(o, "samples"));
        GROW(r->pr, r->npr, r->cpr);
        prow *p = &r->pr[r->npr++];
        p->group = xdup(g);
        p->label = xdup(l);
        p->build_s = jnum(o, "build_s");
        p->work = jnum(o, "work");
        p->c_sam = jnum(o, "c_sam");
        p->cost = jnum(o, "cost_per_ray");
        p->csam_err = jnum(o, "csam_err");
        p->ray_err = jnum(o, "ray_err");
        p->front_time = jtrue(o, "front_time");
        p->front_work = jtrue(o, "front_work");
        p->is_default = jtrue(o, "default");
        p->is_ref = jtrue(o, "reference");
        p->lean = jstr(o, "time_from") && !strcmp(jstr(o, "time_from"), "hiersah-lean");
        return;
    }
    if (schema && !strcmp(schema, "hiersah-check/1")) {
        GROW(r->cr, r->ncr, r->ccr);
        crow *c = &r->cr[r->ncr++];
        c->claim = xdup(jstr(o, "claim"));
        c->input = xdup(jstr(o, "input"));
        c->verdict = xdup(jstr(o, "verdict"));
        c->reason = xdup(jstr(o, "reason"));
        c->seconds = jnum(o, "seconds");
        c->q_prime = jnum(o, "measured.q_prime");
        c->big_q = jnum(o, "measured.big_q");
        return;
    }
    if (r->nother < 20) {
        char buf[600];
        snprintf(buf, sizeof buf, "%s:%zu", src, lnum);
        r->other = hs_xrealloc(r->other, (r->nother + 1) * sizeof *r->other);
        r->other[r->nother] = xdup(buf);
    }
    r->nother++;
}

static int ends_with(const char *s, const char *suf) {
    size_t n = strlen(s), k = strlen(suf);
    return n >= k && !strcmp(s + n - k, suf);
}

static int cmp_str(const void *a, const void *b) {
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The .jsonl and .png files of dir, sorted. */
static hs_status list_dir(const char *dir, char ***jl, size_t *nj, char ***png, size_t *np,
                          hs_err *err) {
    *jl = *png = NULL;
    *nj = *np = 0;
    DIR *d = opendir(dir);
    if (!d) return hs_fail(err, HS_ERR_IO, "%s: cannot read the folder", dir);
    struct dirent *e;
    while ((e = readdir(d))) {
        int j = ends_with(e->d_name, ".jsonl"), p = ends_with(e->d_name, ".png");
        if (!j && !p) continue;
        char path[4200];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        char ***arr = j ? jl : png;
        size_t *n = j ? nj : np;
        *arr = hs_xrealloc(*arr, (*n + 1) * sizeof **arr);
        (*arr)[(*n)++] = xdup(path);
    }
    closedir(d);
    if (*nj) qsort(*jl, *nj, sizeof **jl, cmp_str);
    if (*np) qsort(*png, *np, sizeof **png, cmp_str);
    if (!*nj) return hs_fail(err, HS_ERR_IO, "%s: no .jsonl record file in the folder", dir);
    return HS_OK;
}

/* ==== writing ========================================================== */

typedef struct out {
    FILE *h, *m; /* HTML, Markdown */
    hs_report_stats *st;
} out;

static void h_text(out *o, const char *s) { hs_svg_text(o->h, s); }

/* Markdown table cell: '|' escaped. */
static void m_text(out *o, const char *s) {
    for (; s && *s; s++) {
        if (*s == '|') fputc('\\', o->m);
        fputc(*s == '\n' ? ' ' : *s, o->m);
    }
}

static void heading(out *o, int level, const char *s) {
    fprintf(o->h, "<h%d>", level);
    h_text(o, s);
    fprintf(o->h, "</h%d>\n", level);
    fprintf(o->m, "\n%.*s ", level, "######");
    m_text(o, s);
    fprintf(o->m, "\n\n");
}

static void para(out *o, const char *s) {
    fprintf(o->h, "<p>");
    h_text(o, s);
    fprintf(o->h, "</p>\n");
    m_text(o, s);
    fprintf(o->m, "\n\n");
}

/* Table rows: cells separated by '\t' in one string. */
static void table_row(out *o, const char *cells, int head) {
    fprintf(o->h, "<tr>");
    fprintf(o->m, "|");
    const char *p = cells;
    size_t n = 0;
    for (;;) {
        const char *t = strchr(p, '\t');
        size_t len = t ? (size_t)(t - p) : strlen(p);
        char cell[512];
        snprintf(cell, sizeof cell, "%.*s", (int)(len < 511 ? len : 511), p);
        fprintf(o->h, "<%s>", head ? "th" : "td");
        h_text(o, cell);
        fprintf(o->h, "</%s>", head ? "th" : "td");
        fprintf(o->m, " ");
        m_text(o, cell);
        fprintf(o->m, " |");
        n++;
        if (!t) break;
        p = t + 1;
    }
    fprintf(o->h, "</tr>\n");
    fprintf(o->m, "\n");
    if (head) {
        fprintf(o->m, "|");
        for (size_t i = 0; i < n; i++) fprintf(o->m, "---|");
        fprintf(o->m, "\n");
    }
}
static void table_open(out *o, const char *cls) { fprintf(o->h, "<table class=\"%s\">\n", cls); }
static void table_close(out *o) {
    fprintf(o->h, "</table>\n");
    fprintf(o->m, "\n");
}

static void plot(out *o, const hs_svg_plot *p) {
    fprintf(o->h, "<div class=\"plot\">");
    hs_svg_write(p, 0, o->h);
    fprintf(o->h, "</div>\n");
    o->st->plots++;
}

/* kind: 'i' whole, '2' and '4' decimals, 'p' signed percent. */
static void num(char *buf, size_t cap, double v, char kind) {
    if (!isfinite(v))
        snprintf(buf, cap, "-");
    else if (kind == 'i')
        snprintf(buf, cap, "%.0f", v);
    else if (kind == '2')
        snprintf(buf, cap, "%.2f", v);
    else if (kind == 'p')
        snprintf(buf, cap, "%+.2f%%", v);
    else
        snprintf(buf, cap, "%.4f", v);
}

/* ---- sweeps ----------------------------------------------------------- */

static int cmp_sp(const void *a, const void *b) {
    const spoint *x = a, *y = b;
    int c = strcmp(x->series, y->series);
    if (c) return c;
    return x->x < y->x ? -1 : x->x > y->x;
}

/* One series: sp[0..m) share the series key, sorted by x; repeats at the
 * same x are merged (work the first, time the fastest). */
static void sweep_series(out *o, spoint *sp, size_t m) {
    double *x = hs_xcalloc(m, sizeof *x), *w = hs_xcalloc(m, sizeof *w),
           *t = hs_xcalloc(m, sizeof *t), *wx = hs_xcalloc(m, sizeof *wx);
    size_t k = 0;
    for (size_t i = 0; i < m; i++) {
        if (k && sp[i].x == x[k - 1]) {
            if (sp[i].time < t[k - 1]) t[k - 1] = sp[i].time;
            continue;
        }
        x[k] = sp[i].x;
        w[k] = sp[i].work;
        t[k] = sp[i].time;
        wx[k] = x[k] > 0 ? w[k] / x[k] : NAN;
        k++;
    }
    const char *xn = sp[0].lazy ? "v" : "n";
    heading(o, 3, sp[0].series);
    table_open(o, "data");
    char row[1024];
    snprintf(row, sizeof row, "%s\twork\twork/%s\tbuild time (s)\tC_SAM", xn, xn);
    table_row(o, row, 1);
    for (size_t i = 0, j = 0; i < k; i++) {
        while (j < m && sp[j].x != x[i]) j++;
        char c1[32], c2[32], c3[32], c4[32];
        num(c1, sizeof c1, w[i], 'i');
        num(c2, sizeof c2, wx[i], '2');
        num(c3, sizeof c3, t[i], '4');
        num(c4, sizeof c4, j < m ? sp[j].c_sam : NAN, '4');
        snprintf(row, sizeof row, "%.0f\t%s\t%s\t%s\t%s", x[i], c1, c2, c3, c4);
        table_row(o, row, 0);
    }
    table_close(o);
    hs_fit fw, ft;
    int okw = hs_fit_linear(x, w, k, &fw), okt = hs_fit_linear(x, t, k, &ft);
    char line[512];
    if (okw) {
        snprintf(line, sizeof line, "fit work = %.4g + %.4g %s (r^2 %.4f)", fw.a, fw.b, xn, fw.r2);
        para(o, line);
    }
    if (okt) {
        snprintf(line, sizeof line, "fit build time = %.4g + %.4g %s s (r^2 %.4f)", ft.a, ft.b, xn,
                 ft.r2);
        para(o, line);
    }
    if (k >= 5) {
        hs_fit_choice ch;
        hs_err err = {{0}};
        if (hs_fit_choose(x, w, k, NULL, &ch, &err) == HS_OK) {
            if (ch.decided)
                snprintf(line, sizeof line, "complexity class of work (hs_fit_choose): %s (%s)",
                         hs_fit_class_name(ch.best), ch.why);
            else
                snprintf(line, sizeof line, "complexity class of work: cannot decide (%s)", ch.why);
            para(o, line);
        }
    }
    if (k < 2) {
        para(o, "one point: no fit and no plot");
    } else {
        double lo = x[0], hi = x[k - 1];
        double fxw[2] = {lo, hi}, fyw[2] = {fw.a + fw.b * lo, fw.a + fw.b * hi};
        double fyt[2] = {ft.a + ft.b * lo, ft.a + ft.b * hi};
        double *rw = hs_xcalloc(k, sizeof *rw), *rt = hs_xcalloc(k, sizeof *rt);
        for (size_t i = 0; i < k; i++) {
            double pw = fw.a + fw.b * x[i], pt = ft.a + ft.b * x[i];
            rw[i] = okw && pw != 0 ? 100 * (w[i] - pw) / pw : NAN;
            rt[i] = okt && pt != 0 ? 100 * (t[i] - pt) / pt : NAN;
        }
        char title[600];
        snprintf(title, sizeof title, "work against %s", xn);
        hs_svg_series sw[2] = {{"counted work", x, w, k, HS_SVG_POINTS, NULL, 3},
                               {"fit a + b x", fxw, fyw, okw ? 2 : 0, HS_SVG_DASHED, NULL, 0}};
        hs_svg_plot pw = {title, xn, "work", 0, 0, 480, 300, 0, 0, sw, 2};
        plot(o, &pw);
        snprintf(title, sizeof title, "build time against %s", xn);
        hs_svg_series stt[2] = {{"build time (s)", x, t, k, HS_SVG_POINTS, NULL, 3},
                                {"fit a + b x", fxw, fyt, okt ? 2 : 0, HS_SVG_DASHED, NULL, 0}};
        hs_svg_plot pt = {title, xn, "seconds", 0, 0, 480, 300, 0, 0, stt, 2};
        plot(o, &pt);
        hs_svg_series sr[2] = {{"work", x, rw, k, HS_SVG_POINTS | HS_SVG_LINE, NULL, 3},
                               {"build time", x, rt, k, HS_SVG_POINTS | HS_SVG_LINE, NULL, 3}};
        hs_svg_plot pr = {
            "residuals of the linear fits", xn, "(y - fit) / fit (%)", 0, 0, 480, 300, 0, 0, sr, 2};
        if (k >= 3) plot(o, &pr); /* two points fit exactly: nothing to show */
        fprintf(o->m,
                "(plots: work and build time against %s with the fits, residuals: in the "
                "HTML page)\n\n",
                xn);
        hs_free(rw);
        hs_free(rt);
    }
    o->st->series++;
    hs_free(x);
    hs_free(w);
    hs_free(t);
    hs_free(wx);
}

static void sweeps(out *o, rep *r) {
    if (!r->nsp) return;
    qsort(r->sp, r->nsp, sizeof *r->sp, cmp_sp);
    heading(o, 2, "Sweeps");
    char line[256];
    snprintf(line, sizeof line,
             "%zu records; x is n (triangles) for eager builds, v (distinct "
             "primitives referenced) for lazy ones; times from the lean "
             "program where it ran (fastest repeat)",
             r->nsp);
    para(o, line);
    for (size_t i = 0; i < r->nsp;) {
        size_t j = i;
        while (j < r->nsp && !strcmp(r->sp[j].series, r->sp[i].series)) j++;
        sweep_series(o, r->sp + i, j - i);
        i = j;
    }
}

/* ---- pareto ----------------------------------------------------------- */

static int cmp_pr(const void *a, const void *b) {
    const prow *x = a, *y = b;
    int c = strcmp(x->group, y->group);
    if (c) return c;
    return x->build_s < y->build_s ? -1 : x->build_s > y->build_s;
}

static void pareto_group(out *o, prow *p, size_t m) {
    heading(o, 3, p[0].group);
    table_open(o, "data");
    table_row(o,
              "configuration\tbuild time (s)\twork\tC_SAM\tC_SAM error\tcost/ray\tray-cost "
              "error\tfront\tnote",
              1);
    for (size_t i = 0; i < m; i++) {
        char row[1024], c[6][32];
        num(c[0], 32, p[i].build_s, '4');
        num(c[1], 32, p[i].work, 'i');
        num(c[2], 32, p[i].c_sam, '4');
        num(c[3], 32, 100 * p[i].csam_err, 'p');
        num(c[4], 32, p[i].cost, '2');
        num(c[5], 32, 100 * p[i].ray_err, 'p');
        snprintf(row, sizeof row, "%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s%s\t%s%s", p[i].label, c[0], c[1],
                 c[2], c[3], c[4], c[5], p[i].front_time ? "T" : "", p[i].front_work ? "W" : "",
                 p[i].is_default ? "default " : "", p[i].is_ref ? "reference" : "");
        table_row(o, row, 0);
    }
    table_close(o);
    para(o, "front: T = on the build time vs C_SAM error front, W = on the counted work vs "
            "C_SAM error front");
    for (size_t i = 0; i < m; i++)
        if (p[i].is_default) {
            char line[256];
            snprintf(line, sizeof line,
                     "default configuration %s: %s the time front, %s the "
                     "work front",
                     p[i].label, p[i].front_time ? "on" : "not on",
                     p[i].front_work ? "on" : "not on");
            para(o, line);
        }
    double *x = hs_xcalloc(m, sizeof *x), *w = hs_xcalloc(m, sizeof *w),
           *y = hs_xcalloc(m, sizeof *y);
    double *fx = hs_xcalloc(m, sizeof *fx), *fy = hs_xcalloc(m, sizeof *fy);
    for (int which = 0; which < 2; which++) {
        size_t nf = 0, nd = 0;
        double dx[1] = {0}, dy[1] = {0};
        for (size_t i = 0; i < m; i++) {
            x[i] = which ? p[i].work : p[i].build_s;
            y[i] = 100 * p[i].csam_err;
            if (p[i].is_default && !nd) dx[0] = x[i], dy[0] = y[i], nd = 1;
        }
        for (size_t i = 0; i < m; i++) { /* the front, sorted by x */
            if (!(which ? p[i].front_work : p[i].front_time)) continue;
            size_t j = nf++;
            while (j > 0 && fx[j - 1] > x[i]) {
                fx[j] = fx[j - 1];
                fy[j] = fy[j - 1];
                j--;
            }
            fx[j] = x[i];
            fy[j] = y[i];
        }
        hs_svg_series se[3] = {
            {"configurations", x, y, m, HS_SVG_POINTS, "#1f77b4", 3},
            {"Pareto front", fx, fy, nf, HS_SVG_POINTS | HS_SVG_LINE, "#d62728", 4},
            {"default configuration", dx, dy, nd, HS_SVG_POINTS, "#2ca02c", 6}};
        hs_svg_plot pl = {
            which ? "counted work against C_SAM error" : "build time against C_SAM error",
            which ? "counted work" : (p[0].lean ? "lean build time (s)" : "build time (s)"),
            "C_SAM error vs reference (%)",
            1,
            0,
            480,
            320,
            0,
            0,
            se,
            3};
        hs_pareto_plot_range(y, m, &pl.ylo, &pl.yhi);
        plot(o, &pl);
    }
    fprintf(o->m, "(plots: the two Pareto fronts, in the HTML page)\n\n");
    hs_free(x);
    hs_free(w);
    hs_free(y);
    hs_free(fx);
    hs_free(fy);
}

static void paretos(out *o, rep *r) {
    if (!r->npr) return;
    qsort(r->pr, r->npr, sizeof *r->pr, cmp_pr);
    heading(o, 2, "Speed against error (pareto)");
    for (size_t i = 0; i < r->npr;) {
        size_t j = i;
        while (j < r->npr && !strcmp(r->pr[j].group, r->pr[i].group)) j++;
        pareto_group(o, r->pr + i, j - i);
        i = j;
    }
}

/* ---- checks ----------------------------------------------------------- */

static void checks(out *o, rep *r) {
    if (!r->ncr) return;
    heading(o, 2, "Checks");
    table_open(o, "data");
    table_row(o, "claim\tinput\tverdict\treason\tseconds", 1);
    size_t nq = 0;
    for (size_t i = 0; i < r->ncr; i++) {
        crow *c = &r->cr[i];
        char row[2048], s[32];
        num(s, sizeof s, c->seconds, '2');
        snprintf(row, sizeof row, "%s\t%s\t%s\t%s\t%s", c->claim, c->input, c->verdict, c->reason,
                 s);
        table_row(o, row, 0);
        nq += isfinite(c->q_prime) && isfinite(c->big_q);
    }
    table_close(o);
    if (!nq) return;
    double *q = hs_xcalloc(nq, sizeof *q), *qp = hs_xcalloc(nq, sizeof *qp);
    size_t k = 0;
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < r->ncr; i++)
        if (isfinite(r->cr[i].q_prime) && isfinite(r->cr[i].big_q)) {
            q[k] = r->cr[i].big_q;
            qp[k++] = r->cr[i].q_prime;
            lo = fmin(lo, fmin(q[k - 1], qp[k - 1]));
            hi = fmax(hi, fmax(q[k - 1], qp[k - 1]));
        }
    double lx[2] = {lo, hi};
    hs_svg_series se[2] = {{"q' (from-hierarchy tree) at Q", q, qp, k, HS_SVG_POINTS, NULL, 4},
                           {"q' = Q (Observation 1's bound)", lx, lx, 2, HS_SVG_DASHED, NULL, 0}};
    hs_svg_plot pl = {"check quality: q' against Q", "Q", "q'", 0, 0, 480, 320, 0, 0, se, 2};
    plot(o, &pl);
    fprintf(o->m, "(plot: q' against Q, in the HTML page)\n\n");
    hs_free(q);
    hs_free(qp);
}

/* ---- images ----------------------------------------------------------- */

static void base64(FILE *in, FILE *f) {
    static const char tb[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    unsigned char b[3];
    size_t n;
    while ((n = fread(b, 1, 3, in)) > 0) {
        unsigned v = (unsigned)b[0] << 16 | (n > 1 ? (unsigned)b[1] << 8 : 0) | (n > 2 ? b[2] : 0);
        fputc(tb[v >> 18 & 63], f);
        fputc(tb[v >> 12 & 63], f);
        fputc(n > 1 ? tb[v >> 6 & 63] : '=', f);
        fputc(n > 2 ? tb[v & 63] : '=', f);
    }
}

static void images(out *o, rep *r) {
    if (!r->nimages) return;
    heading(o, 2, "Images");
    for (size_t i = 0; i < r->nimages; i++) {
        FILE *in = fopen(r->images[i], "rb");
        if (!in) continue;
        const char *name = strrchr(r->images[i], '/');
        name = name ? name + 1 : r->images[i];
        fprintf(o->h, "<figure><img alt=\"");
        h_text(o, name);
        fprintf(o->h, "\" src=\"data:image/png;base64,");
        base64(in, o->h);
        fclose(in);
        fprintf(o->h, "\"><figcaption>");
        h_text(o, name);
        fprintf(o->h, "</figcaption></figure>\n");
        fprintf(o->m, "- image %s (embedded in the HTML page)\n", name);
        o->st->images++;
    }
    fprintf(o->m, "\n");
}

/* ==== the page ========================================================= */

static void free_rep(rep *r) {
    for (size_t i = 0; i < r->nsp; i++) hs_free(r->sp[i].series);
    for (size_t i = 0; i < r->npr; i++) {
        hs_free(r->pr[i].group);
        hs_free(r->pr[i].label);
    }
    for (size_t i = 0; i < r->ncr; i++) {
        hs_free(r->cr[i].claim);
        hs_free(r->cr[i].input);
        hs_free(r->cr[i].verdict);
        hs_free(r->cr[i].reason);
    }
    for (size_t i = 0; i < (r->nother < 20 ? r->nother : 20); i++) hs_free(r->other[i]);
    hs_free(r->sp);
    hs_free(r->pr);
    hs_free(r->cr);
    hs_free(r->other);
}

static const char css[] =
    "body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em;color:#222}"
    "table{border-collapse:collapse;margin:.5em 0;font-size:13px}"
    "td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}"
    "th{background:#eee}td:first-child{text-align:left}"
    ".plot{display:inline-block;margin:4px}img{max-width:100%}";

hs_status hs_report_dir(const char *dir, const char *html_path, const char *md_path,
                        hs_report_stats *stats, hs_err *err) {
    hs_report_stats st0;
    hs_report_stats *st = stats ? stats : &st0;
    memset(st, 0, sizeof *st);
    char **jl, **png;
    size_t nj, np;
    hs_status s = list_dir(dir, &jl, &nj, &png, &np, err);
    rep r;
    memset(&r, 0, sizeof r);
    r.images = png;
    r.nimages = np;
    hs_jrecs recs;
    memset(&recs, 0, sizeof recs);
    for (size_t i = 0; i < nj && s == HS_OK; i++) s = hs_jsonl_load(jl[i], 0, 0, &recs, NULL, err);
    for (size_t i = 0; i < recs.n && s == HS_OK; i++) {
        json_error_t je;
        json_t *o = json_loads(recs.r[i].line, 0, &je);
        if (!o) { /* hs_jsonl_load parsed it already */
            s = hs_fail(err, HS_ERR_INTERNAL, "%s:%zu: %s", recs.r[i].src, recs.r[i].lnum, je.text);
            break;
        }
        add_record(&r, o, recs.r[i].src, recs.r[i].lnum);
        json_decref(o);
    }
    st->files = nj;
    st->records = recs.n;
    hs_outfile oh, om;
    int have_h = 0, have_m = 0;
    if (s == HS_OK && (s = hs_outfile_open(&oh, html_path, err)) == HS_OK) have_h = 1;
    if (s == HS_OK && (s = hs_outfile_open(&om, md_path, err)) == HS_OK) have_m = 1;
    if (s == HS_OK) {
        st->sweep = r.nsp;
        st->pareto = r.npr;
        st->check = r.ncr;
        st->other = r.nother;
        out o = {oh.fp, om.fp, st};
        fprintf(o.h, "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
                     "<title>hiersah report: ");
        h_text(&o, dir);
        fprintf(o.h, "</title>\n<style>%s</style>\n</head>\n<body>\n", css);
        char line[1024];
        snprintf(line, sizeof line, "hiersah report: %s", dir);
        heading(&o, 1, line);
        snprintf(line, sizeof line,
                 "%zu record files, %zu records: %zu sweep, %zu pareto, %zu check, %zu of no "
                 "known kind; %zu images",
                 nj, recs.n, r.nsp, r.npr, r.ncr, r.nother, np);
        para(&o, line);
        table_open(&o, "files");
        table_row(&o, "record file", 1);
        for (size_t i = 0; i < nj; i++) table_row(&o, jl[i], 0);
        table_close(&o);
        sweeps(&o, &r);
        paretos(&o, &r);
        checks(&o, &r);
        images(&o, &r);
        if (r.nother) {
            heading(&o, 2, "Records of no known kind");
            for (size_t i = 0; i < (r.nother < 20 ? r.nother : 20); i++) para(&o, r.other[i]);
        }
        fprintf(o.h, "<p><small>written by hiersah report; self-contained (no network "
                     "references)</small></p>\n</body>\n</html>\n");
        s = hs_outfile_commit(&oh, err);
        have_h = 0;
        if (s == HS_OK) s = hs_outfile_commit(&om, err);
        have_m = 0;
    }
    if (have_h) hs_outfile_abort(&oh);
    if (have_m) hs_outfile_abort(&om);
    hs_jrecs_free(&recs);
    free_rep(&r);
    for (size_t i = 0; i < nj; i++) hs_free(jl[i]);
    for (size_t i = 0; i < np; i++) hs_free(png[i]);
    hs_free(jl);
    hs_free(png);
    return s;
}
