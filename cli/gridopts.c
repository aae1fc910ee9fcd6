/* cli/gridopts.c: list options, program path, shell quoting (gridopts.h). */
#define _POSIX_C_SOURCE 200809L
#include "gridopts.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static void **kept;
static size_t nkept, capkept;

void *cli_keep(void *p) {
    if (nkept == capkept) kept = hs_xrealloc(kept, (capkept = capkept * 2 + 16) * sizeof *kept);
    kept[nkept++] = p;
    return p;
}

/* Splits s at commas into fresh strings; empty items are refused. */
static char **split(const cli_args *a, const char *opt, const char *s, size_t *n) {
    size_t m = 1;
    for (const char *p = s; *p; p++) m += *p == ',';
    char **out = hs_xcalloc(m, sizeof *out);
    const char *p = s;
    for (size_t i = 0; i < m; i++) {
        const char *e = strchr(p, ',');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        if (!len) cli_die(a, CLI_USAGE, "%s: empty item in '%s'", opt, s);
        out[i] = hs_xcalloc(len + 1, 1);
        memcpy(out[i], p, len);
        p = e ? e + 1 : p + len;
    }
    *n = m;
    return out;
}

static int cmp_ull(const void *x, const void *y) {
    unsigned long long a = *(const unsigned long long *)x, b = *(const unsigned long long *)y;
    return a < b ? -1 : a > b;
}

/* cli_ulist without keeping: the caller frees. */
static unsigned long long *ulist(const cli_args *a, const char *opt, const char *s,
                                 unsigned long long lo, unsigned long long hi, size_t *n) {
    size_t m;
    char **it = split(a, opt, s, &m);
    size_t cap = 0, k = 0;
    unsigned long long *v = NULL;
    for (size_t i = 0; i < m; i++) {
        char *dots = strstr(it[i], "..");
        if (!dots) {
            if (k == cap) v = hs_xrealloc(v, (cap = cap * 2 + 8) * sizeof *v);
            v[k++] = cli_uint(opt, it[i], lo, hi);
            continue;
        }
        char *colon = strchr(dots, ':');
        if (!colon)
            cli_die(a, CLI_USAGE, "%s: range '%s' needs a count: A..B:K (K values)", opt, it[i]);
        *dots = 0;
        *colon = 0;
        unsigned long long x0 = cli_uint(opt, it[i], lo, hi), x1 = cli_uint(opt, dots + 2, lo, hi);
        unsigned long long cnt = cli_uint(opt, colon + 1, 2, 1000);
        if (x1 <= x0) cli_die(a, CLI_USAGE, "%s: range %llu..%llu must grow", opt, x0, x1);
        for (unsigned long long j = 0; j < cnt; j++) {
            double f = (double)j / (double)(cnt - 1);
            if (k == cap) v = hs_xrealloc(v, (cap = cap * 2 + 8) * sizeof *v);
            v[k++] = (unsigned long long)llround((double)x0 * pow((double)x1 / (double)x0, f));
        }
    }
    for (size_t i = 0; i < m; i++) hs_free(it[i]);
    hs_free(it);
    /* Sorted and without repeats: a grid axis. */
    qsort(v, k, sizeof *v, cmp_ull);
    size_t u = 0;
    for (size_t i = 0; i < k; i++)
        if (!u || v[i] != v[u - 1]) v[u++] = v[i];
    *n = u;
    return v;
}

unsigned long long *cli_ulist(const cli_args *a, const char *opt, const char *s,
                              unsigned long long lo, unsigned long long hi, size_t *n) {
    return cli_keep(ulist(a, opt, s, lo, hi, n));
}

unsigned *cli_ulist32(const cli_args *a, const char *opt, const char *s, unsigned lo, unsigned hi,
                      size_t *n) {
    unsigned long long *v = ulist(a, opt, s, lo, hi, n);
    unsigned *o = cli_keep(hs_xcalloc(*n ? *n : 1, sizeof *o));
    for (size_t i = 0; i < *n; i++) o[i] = (unsigned)v[i];
    hs_free(v);
    return o;
}

const hs_accel_builder **cli_builder_list(const cli_args *a, const char *opt, const char *s,
                                          size_t *n) {
    size_t m;
    char **it = split(a, opt, s, &m);
    const hs_accel_builder **out = cli_keep(
        hs_xcalloc(hs_accel_builder_count() * m + 1, sizeof *out));
    size_t k = 0;
    for (size_t i = 0; i < m; i++) {
        const char *st = NULL;
        int group = 0;
        if (!strcmp(it[i], "all"))
            group = 1;
        else if (!strcmp(it[i], "kd") || !strcmp(it[i], "bvh"))
            group = 1, st = it[i];
        const hs_accel_builder *found[64];
        size_t nf = 0;
        if (group) {
            for (size_t j = 0; j < hs_accel_builder_count() && nf < 64; j++) {
                const hs_accel_builder *b = hs_accel_builder_at(j);
                /* Groups leave out the builders that need a previous frame
                 * (HS_AOPT_PREV: hiersah anim measures them): alone they
                 * would repeat a scratch build under another name. */
                if ((!st || !strcmp(b->structure, st)) && hs_accel_builder_standalone(b))
                    found[nf++] = b;
            }
            if (!nf) cli_die(a, CLI_USAGE, "%s: no %s builder is registered", opt, it[i]);
        } else {
            const hs_accel_builder *b = hs_accel_builder_find(NULL, it[i]);
            if (!b) {
                char names[512];
                cli_die(a, CLI_USAGE, "%s: unknown builder '%s' (%s, or all, kd, bvh)", opt, it[i],
                        hs_accel_builder_names(NULL, ", ", names, sizeof names));
            }
            found[nf++] = b;
        }
        for (size_t j = 0; j < nf; j++) {
            size_t q = 0;
            while (q < k && out[q] != found[j]) q++;
            if (q == k) out[k++] = found[j];
        }
        hs_free(it[i]);
    }
    hs_free(it);
    *n = k;
    return out;
}

const char **cli_str_list(const cli_args *a, const char *opt, const char *s, size_t *n) {
    char **v = split(a, opt, s, n);
    for (size_t i = 0; i < *n; i++) cli_keep(v[i]);
    return (const char **)cli_keep(v);
}

const char *cli_self_path(void) {
    static char path[4096];
    ssize_t n = readlink("/proc/self/exe", path, sizeof path - 1);
    if (n <= 0) return "hiersah";
    path[n] = 0;
    return path;
}

void cli_shell_quote(FILE *f, const char *s) {
    int safe = *s != 0;
    for (const char *p = s; *p && safe; p++)
        safe = (*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') ||
               strchr("_./=:,+-%@", *p);
    if (safe) {
        fputs(s, f);
        return;
    }
    fputc('\'', f);
    for (const char *p = s; *p; p++) {
        if (*p == '\'')
            fputs("'\\''", f);
        else
            fputc(*p, f);
    }
    fputc('\'', f);
}
