/* scenes/base.c: errors, allocation, rng, clock (the progress meter is scenes/progress.h). */
#define _POSIX_C_SOURCE 200809L
#include "base.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

hs_status hs_fail(hs_err *err, hs_status st, const char *fmt, ...) {
    if (err) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err->msg, sizeof err->msg, fmt, ap);
        va_end(ap);
    }
    return st;
}

void hs_err_prefix(hs_err *err, const char *prefix) {
    if (!err || !prefix) return;
    char tmp[sizeof err->msg];
    size_t n = strlen(prefix);
    if (n > sizeof tmp - 3) n = sizeof tmp - 3;
    memcpy(tmp, prefix, n);
    tmp[n] = ':';
    tmp[n + 1] = ' ';
    size_t rest = sizeof tmp - n - 3;
    size_t m = strnlen(err->msg, sizeof err->msg);
    if (m > rest) m = rest;
    memcpy(tmp + n + 2, err->msg, m);
    tmp[n + 2 + m] = '\0';
    memcpy(err->msg, tmp, sizeof tmp);
}

const char *hs_status_str(hs_status st) {
    switch (st) {
    case HS_OK: return "ok";
    case HS_ERR_INPUT: return "bad input";
    case HS_ERR_IO: return "i/o error";
    case HS_ERR_NOMEM: return "out of memory";
    case HS_ERR_LIMIT: return "limit exceeded";
    case HS_ERR_INTERNAL: return "internal error";
    }
    return "unknown status";
}

void hs__check_failed(const char *expr, const char *file, int line) {
    fprintf(stderr, "hiersah: internal check failed: %s (%s:%d)\n", expr, file, line);
    abort();
}

void *hs_trymalloc(size_t n) { return malloc(n ? n : 1); }
void *hs_trycalloc(size_t count, size_t size) {
    if (!count || !size) return calloc(1, 1);
    return calloc(count, size);
}
void *hs_tryrealloc(void *p, size_t n) { return realloc(p, n ? n : 1); }

static void oom(size_t n) {
    fprintf(stderr, "hiersah: out of memory allocating %zu bytes\n", n);
    exit(3);
}
void *hs_xmalloc(size_t n) {
    void *p = hs_trymalloc(n);
    if (!p) oom(n);
    return p;
}
void *hs_xcalloc(size_t count, size_t size) {
    void *p = hs_trycalloc(count, size);
    if (!p) oom(count * size);
    return p;
}
void *hs_xrealloc(void *p, size_t n) {
    void *q = hs_tryrealloc(p, n);
    if (!q) oom(n);
    return q;
}
char *hs_strdup(const char *s) {
    if (!s) return NULL;
    size_t n = strlen(s) + 1;
    char *d = hs_trymalloc(n);
    if (d) memcpy(d, s, n);
    return d;
}
void hs_free(void *p) { free(p); }

int hs_tri_degenerate(const hs_tri *t) {
    double e1[3] = {(double)t->v[1].x - t->v[0].x, (double)t->v[1].y - t->v[0].y,
                    (double)t->v[1].z - t->v[0].z};
    double e2[3] = {(double)t->v[2].x - t->v[0].x, (double)t->v[2].y - t->v[0].y,
                    (double)t->v[2].z - t->v[0].z};
    double cx = e1[1] * e2[2] - e1[2] * e2[1];
    double cy = e1[2] * e2[0] - e1[0] * e2[2];
    double cz = e1[0] * e2[1] - e1[1] * e2[0];
    return cx == 0.0 && cy == 0.0 && cz == 0.0;
}

double hs_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static uint64_t splitmix(uint64_t *x) {
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
void hs_rng_seed(hs_rng *r, uint64_t seed) {
    for (int i = 0; i < 4; i++) r->s[i] = splitmix(&seed);
}
static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
uint64_t hs_rng_next(hs_rng *r) {
    uint64_t *s = r->s;
    uint64_t res = rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return res;
}
double hs_rng_unit(hs_rng *r) {
    return (double)(hs_rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
}
double hs_rng_range(hs_rng *r, double lo, double hi) { return lo + (hi - lo) * hs_rng_unit(r); }
uint32_t hs_rng_below(hs_rng *r, uint32_t n) {
    return n ? (uint32_t)(((hs_rng_next(r) >> 32) * (uint64_t)n) >> 32) : 0;
}
