/* analysis/jsonl_in.c: JSON-lines record files through jansson. */
#include "jsonl_in.h"

#include <errno.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static hs_status push(hs_jrecs *o, const char *line, const char *key, const char *src, size_t lnum,
                      hs_err *err) {
    if (o->n == o->cap) {
        size_t nc = o->cap ? 2 * o->cap : 64;
        hs_jrec *nr = hs_tryrealloc(o->r, nc * sizeof *nr);
        if (!nr) return hs_fail(err, HS_ERR_NOMEM, "out of memory (%zu records)", o->n);
        o->r = nr;
        o->cap = nc;
    }
    hs_jrec *r = &o->r[o->n];
    r->line = hs_strdup(line);
    r->key = key ? hs_strdup(key) : NULL;
    r->src = (char *)src;
    r->lnum = lnum;
    if (!r->line || (key && !r->key)) {
        hs_free(r->line);
        hs_free(r->key);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (%zu records)", o->n);
    }
    o->n++;
    return HS_OK;
}

/* Reads one line of any length into *buf; returns its length (-1 at end
 * of file); *nl = 1 if it ended with a newline. */
static long long get_line(FILE *f, char **buf, size_t *cap, int *nl) {
    size_t len = 0;
    int c;
    *nl = 0;
    while ((c = getc(f)) != EOF) {
        if (len + 2 > *cap) {
            size_t nc = *cap ? 2 * *cap : 4096;
            char *nb = hs_tryrealloc(*buf, nc);
            if (!nb) return -2;
            *buf = nb;
            *cap = nc;
        }
        if (c == '\n') {
            *nl = 1;
            break;
        }
        (*buf)[len++] = (char)c;
    }
    if (c == EOF && len == 0) return -1;
    (*buf)[len] = 0;
    return (long long)len;
}

/* The start of a line for a message: at most 40 bytes, control bytes as '?'. */
static void excerpt(const char *s, char *out, size_t cap) {
    size_t k = 0;
    for (; s[k] && k + 4 < cap && k < 40; k++) out[k] = (unsigned char)s[k] < 0x20 ? '?' : s[k];
    out[k] = 0;
    if (s[k]) snprintf(out + k, cap - k, "...");
}

hs_status hs_jsonl_load(const char *path, int need_key, int tail_ok, hs_jrecs *out,
                        long long *valid_bytes, hs_err *err) {
    if (valid_bytes) *valid_bytes = 0;
    FILE *f = fopen(path, "rb");
    if (!f) return hs_fail(err, HS_ERR_IO, "%s: cannot read: %s", path, strerror(errno));
    char **nf = hs_tryrealloc(out->files, (out->nfiles + 1) * sizeof *nf);
    char *src = hs_strdup(path);
    if (!nf || !src) {
        if (nf) out->files = nf;
        hs_free(src);
        fclose(f);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    }
    out->files = nf;
    out->files[out->nfiles++] = src;
    char *buf = NULL;
    size_t cap = 0, lnum = 0;
    long long off = 0, len;
    int nl;
    hs_status st = HS_OK;
    while (st == HS_OK && (len = get_line(f, &buf, &cap, &nl)) >= 0) {
        lnum++;
        char ex[64];
        excerpt(buf, ex, sizeof ex);
        json_error_t je;
        json_t *j = len ? json_loadb(buf, (size_t)len, JSON_REJECT_DUPLICATES, &je) : NULL;
        if (!j || !json_is_object(j)) {
            if (tail_ok && !nl) { /* a record cut short: resume before it */
                json_decref(j);
                break;
            }
            if (!len)
                st = hs_fail(err, HS_ERR_INPUT, "%s:%zu: empty line (one JSON object per line)",
                             path, lnum);
            else if (!j)
                st = hs_fail(err, HS_ERR_INPUT, "%s:%zu:%d: not JSON: %s ('%s')", path, lnum,
                             je.column, je.text, ex);
            else
                st = hs_fail(err, HS_ERR_INPUT, "%s:%zu: not a JSON object: '%s'", path, lnum, ex);
            json_decref(j);
            break;
        }
        json_t *k = json_object_get(j, "key");
        if (need_key && !json_is_string(k))
            st = hs_fail(err, HS_ERR_INPUT, "%s:%zu: record has no string \"key\" member: '%s'",
                         path, lnum, ex);
        if (st == HS_OK)
            st = push(out, buf, json_is_string(k) ? json_string_value(k) : NULL, src, lnum, err);
        json_decref(j);
        off += len + nl;
        if (valid_bytes) *valid_bytes = off;
    }
    if (len == -2 && st == HS_OK) st = hs_fail(err, HS_ERR_NOMEM, "%s: out of memory", path);
    if (st == HS_OK && ferror(f)) st = hs_fail(err, HS_ERR_IO, "%s: read error", path);
    hs_free(buf);
    fclose(f);
    return st;
}

/* Orders by key, then by input position (records carry it in lnum and
 * their index: stable through the tie-break on the original index). */
typedef struct ord {
    hs_jrec r;
    size_t i;
} ord;

static int cmp_ord(const void *pa, const void *pb) {
    const ord *a = pa, *b = pb;
    if (a->r.key && b->r.key) {
        int c = strcmp(a->r.key, b->r.key);
        if (c) return c;
    } else if (a->r.key || b->r.key)
        return a->r.key ? -1 : 1;
    return a->i < b->i ? -1 : a->i > b->i;
}

void hs_jrecs_dedupe(hs_jrecs *rs, size_t *dups) {
    size_t d = 0;
    if (rs->n > 1) {
        ord *o = hs_xcalloc(rs->n, sizeof *o);
        for (size_t i = 0; i < rs->n; i++) o[i] = (ord){rs->r[i], i};
        qsort(o, rs->n, sizeof *o, cmp_ord);
        size_t m = 0;
        for (size_t i = 0; i < rs->n; i++) {
            if (m && o[i].r.key && rs->r[m - 1].key && !strcmp(o[i].r.key, rs->r[m - 1].key)) {
                hs_free(o[i].r.line);
                hs_free(o[i].r.key);
                d++;
                continue;
            }
            rs->r[m++] = o[i].r;
        }
        rs->n = m;
        hs_free(o);
    }
    if (dups) *dups = d;
}

int hs_jrecs_has(const hs_jrecs *rs, const char *key) {
    size_t lo = 0, hi = rs->n;
    while (lo < hi) { /* keyed records come first, sorted */
        size_t mid = lo + (hi - lo) / 2;
        int c = rs->r[mid].key ? strcmp(rs->r[mid].key, key) : 1;
        if (!c) return 1;
        if (c < 0)
            lo = mid + 1;
        else
            hi = mid;
    }
    return 0;
}

void hs_jrecs_free(hs_jrecs *rs) {
    for (size_t i = 0; i < rs->n; i++) {
        hs_free(rs->r[i].line);
        hs_free(rs->r[i].key);
    }
    for (size_t i = 0; i < rs->nfiles; i++) hs_free(rs->files[i]);
    hs_free(rs->r);
    hs_free(rs->files);
    memset(rs, 0, sizeof *rs);
}
