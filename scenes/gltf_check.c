/* scenes/gltf_check.c: byte ranges, the .glb container, uris and file
 * reading for glTF import (gltf_check.h). */
#define _GNU_SOURCE /* O_CLOEXEC, O_NOFOLLOW and realpath under -std=c11 */
#include "gltf_check.h"

#include <errno.h>
#include <stdio.h>
#include <fcntl.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int hs__gl_comp_size(int ct) {
    switch (ct) {
    case HS_GL_BYTE:
    case HS_GL_UNSIGNED_BYTE: return 1;
    case HS_GL_SHORT:
    case HS_GL_UNSIGNED_SHORT: return 2;
    case HS_GL_UNSIGNED_INT:
    case HS_GL_FLOAT: return 4;
    default: return 0; /* INT (5124) and DOUBLE are not glTF 2.0 accessor types */
    }
}

const char *hs__gl_comp_name(int ct) {
    switch (ct) {
    case HS_GL_BYTE: return "BYTE";
    case HS_GL_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
    case HS_GL_SHORT: return "SHORT";
    case HS_GL_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
    case HS_GL_INT: return "INT";
    case HS_GL_UNSIGNED_INT: return "UNSIGNED_INT";
    case HS_GL_FLOAT: return "FLOAT";
    case HS_GL_DOUBLE: return "DOUBLE";
    default: return "unknown";
    }
}

int hs__gl_type_comps(const char *t, int *cols) {
    static const struct {
        const char *n;
        int c, cols;
    } T[] = {{"SCALAR", 1, 1}, {"VEC2", 2, 1}, {"VEC3", 3, 1}, {"VEC4", 4, 1},
             {"MAT2", 4, 2},   {"MAT3", 9, 3}, {"MAT4", 16, 4}};
    for (size_t i = 0; i < sizeof T / sizeof T[0]; i++)
        if (strcmp(t, T[i].n) == 0) {
            *cols = T[i].cols;
            return T[i].c;
        }
    return 0;
}

uint64_t hs__gl_elem_size(int comps, int cols, int cs) {
    if (cols == 1) return (uint64_t)comps * (uint64_t)cs;
    uint64_t col = (uint64_t)(comps / cols) * (uint64_t)cs;
    col = (col + 3) & ~3ull;
    return col * (uint64_t)cols;
}

/* ==== checked arithmetic ============================================== */

int hs__add_u64(uint64_t a, uint64_t b, uint64_t *out) {
    *out = a + b;
    return *out >= a;
}

int hs__mul_u64(uint64_t a, uint64_t b, uint64_t *out) {
    if (a && b > UINT64_MAX / a) {
        *out = UINT64_MAX;
        return 0;
    }
    *out = a * b;
    return 1;
}

int hs__span_end(uint64_t off, uint64_t stride, uint64_t count, uint64_t es, uint64_t *end) {
    uint64_t m, e;
    if (count == 0) {
        *end = off;
        return 1;
    }
    if (!hs__mul_u64(stride, count - 1, &m) || !hs__add_u64(off, m, &e) ||
        !hs__add_u64(e, es, end)) {
        *end = UINT64_MAX;
        return 0;
    }
    return 1;
}

int hs__range_in(uint64_t off, uint64_t len, uint64_t size) {
    return off <= size && len <= size - off;
}

/* ==== .glb ============================================================ */

static uint32_t rd32(const unsigned char *p) {
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

hs_status hs__glb_parse(const unsigned char *d, size_t n, hs__glb *c, hs_err *err) {
    memset(c, 0, sizeof *c);
    if (n >= 4 && memcmp(d, "glTF", 4) == 0) {
        c->glb = 1;
        if (n < 12)
            return hs_fail(err, HS_ERR_INPUT,
                           "truncated .glb: %zu bytes, the header alone needs 12", n);
        uint32_t version = rd32(d + 4), length = rd32(d + 8);
        if (version == 1)
            return hs_fail(err, HS_ERR_INPUT,
                           "binary glTF 1.0 (.glb version 1) is not supported; only glTF 2.0 is");
        if (version != 2)
            return hs_fail(err, HS_ERR_INPUT, "unsupported .glb version %u (only 2)", version);
        if (length > n)
            return hs_fail(err, HS_ERR_INPUT,
                           "truncated .glb: the header says %u bytes but the file has %zu", length,
                           n);
        if (length < n)
            return hs_fail(err, HS_ERR_INPUT, "the .glb header says %u bytes but the file has %zu",
                           length, n);
        if (length < 20)
            return hs_fail(err, HS_ERR_INPUT,
                           "truncated .glb: %u bytes, no room for the JSON chunk header", length);
        uint32_t jlen = rd32(d + 12), jtype = rd32(d + 16);
        if (jtype != HS_GLB_CHUNK_JSON)
            return hs_fail(err, HS_ERR_INPUT, "the first .glb chunk has type 0x%08x, not JSON",
                           jtype);
        if (jlen == 0) return hs_fail(err, HS_ERR_INPUT, "the .glb JSON chunk is empty");
        if (20ull + jlen > length)
            return hs_fail(
                err, HS_ERR_INPUT,
                "truncated .glb: the JSON chunk has %u bytes but only %u follow its header", jlen,
                length - 20);
        c->json = (const char *)d + 20;
        c->json_len = jlen;
        uint64_t at = 20ull + jlen;
        if (at < length) {
            if (at + 8 > length)
                return hs_fail(err, HS_ERR_INPUT,
                               "truncated .glb: the chunk after JSON has no complete header");
            uint32_t blen = rd32(d + at), btype = rd32(d + at + 4);
            if (btype != HS_GLB_CHUNK_BIN)
                return hs_fail(err, HS_ERR_INPUT, "the second .glb chunk has type 0x%08x, not BIN",
                               btype);
            if (at + 8 + blen > length)
                return hs_fail(
                    err, HS_ERR_INPUT,
                    "truncated .glb: the BIN chunk has %u bytes but only %llu follow its header",
                    blen, (unsigned long long)(length - at - 8));
            if (blen < 4 || blen % 4)
                return hs_fail(err, HS_ERR_INPUT,
                               "the .glb BIN chunk length %u is not a positive multiple of 4",
                               blen);
            c->bin = d + at + 8;
            c->bin_len = blen;
        }
        return HS_OK;
    }
    size_t i = 0;
    if (n >= 3 && d[0] == 0xEF && d[1] == 0xBB && d[2] == 0xBF) i = 3; /* BOM */
    while (i < n && (d[i] == ' ' || d[i] == '\t' || d[i] == '\r' || d[i] == '\n')) i++;
    if (i == n || d[i] != '{')
        return hs_fail(err, HS_ERR_INPUT,
                       "not a glTF file: neither a .glb header nor a JSON object");
    c->json = (const char *)d;
    c->json_len = n;
    return HS_OK;
}

/* ==== uris ============================================================ */

static int hexval(char c) {
    return c >= '0' && c <= '9'     ? c - '0'
           : (c >= 'a' && c <= 'f') ? c - 'a' + 10
           : (c >= 'A' && c <= 'F') ? c - 'A' + 10
                                    : 0;
}

char *hs__uri_decode(const char *s, size_t n, size_t *len) {
    char *r = hs_trymalloc(n + 1);
    if (!r) return NULL;
    size_t o = 0;
    for (size_t i = 0; i < n; i++) {
        if (s[i] == '+')
            r[o++] = ' ';
        else if (s[i] == '%' && i + 2 < n) { /* as tinygltf's dlib::urldecode */
            r[o++] = (char)(hexval(s[i + 1]) << 4 | hexval(s[i + 2]));
            i += 2;
        } else
            r[o++] = s[i];
    }
    r[o] = 0;
    *len = o;
    return r;
}

/* The folder of path ("." if it has none), malloc'd. */
static char *dir_of(const char *path) {
    const char *sl = strrchr(path, '/');
    if (!sl) return hs_strdup(".");
    if (sl == path) return hs_strdup("/");
    size_t n = (size_t)(sl - path);
    char *d = hs_trymalloc(n + 1);
    if (d) {
        memcpy(d, path, n);
        d[n] = 0;
    }
    return d;
}

/* 1 if the relative path p never climbs above its start ("a/../b" is
 * fine, "a/../../b" is not), looking at the components only. */
static int stays_below(const char *p) {
    long depth = 0;
    while (*p) {
        const char *e = strchr(p, '/');
        size_t n = e ? (size_t)(e - p) : strlen(p);
        if (n == 2 && p[0] == '.' && p[1] == '.') {
            if (--depth < 0) return 0;
        } else if (n && !(n == 1 && p[0] == '.')) {
            depth++;
        }
        p += n;
        while (*p == '/') p++;
    }
    return 1;
}

hs_status hs__uri_resolve(const char *scene_path, const char *dec, size_t n, int allow_outside,
                          char **out, hs_err *err) {
    *out = NULL;
    if (n == 0) return hs_fail(err, HS_ERR_INPUT, "empty uri");
    if (memchr(dec, 0, n)) return hs_fail(err, HS_ERR_INPUT, "the uri holds a NUL byte");
    if (dec[0] == '/' && !allow_outside)
        return hs_fail(err, HS_ERR_INPUT,
                       "absolute uri refused: only files inside the scene file's folder are read "
                       "(--allow-uri-outside allows any)");
    if (!allow_outside && !stays_below(dec))
        return hs_fail(
            err, HS_ERR_INPUT,
            "the uri leads outside the scene file's folder (--allow-uri-outside allows it)");
    char *dir = dir_of(scene_path);
    if (!dir) return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    size_t dl = strlen(dir);
    char *joined = hs_trymalloc(dl + n + 2);
    if (!joined) {
        hs_free(dir);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    }
    if (dec[0] == '/')
        memcpy(joined, dec, n + 1);
    else
        snprintf(joined, dl + n + 2, "%s/%s", dir, dec);
    hs_status st = HS_OK;
    if (!allow_outside) {
        char *rdir = realpath(dir, NULL);
        char *rfile = rdir ? realpath(joined, NULL) : NULL;
        if (!rdir)
            st = hs_fail(err, HS_ERR_IO, "cannot resolve the scene file's folder: %s",
                         strerror(errno));
        else if (!rfile)
            st = hs_fail(err, HS_ERR_IO, "cannot open: %s", strerror(errno));
        else {
            size_t rl = strlen(rdir);
            int inside = strncmp(rfile, rdir, rl) == 0 &&
                         (rfile[rl] == '/' || (rl == 1 && rdir[0] == '/'));
            if (!inside)
                st = hs_fail(
                    err, HS_ERR_INPUT,
                    "the uri leads outside the scene file's folder through a symbolic link "
                    "(--allow-uri-outside allows it)");
            else {
                hs_free(joined);
                joined = rfile;
                rfile = NULL;
            }
        }
        free(rdir);
        free(rfile);
    }
    hs_free(dir);
    if (st != HS_OK) {
        hs_free(joined);
        return st;
    }
    *out = joined;
    return HS_OK;
}

/* ==== reading ========================================================= */

hs_status hs__file_read(const char *path, const char *what, uint64_t max_size, hs__file *out,
                        hs_err *err) {
    out->data = NULL;
    out->size = 0;
    const char *sep = *what ? ": " : "";
    /* O_NONBLOCK: opening a FIFO without a writer must not wait. */
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) return hs_fail(err, HS_ERR_IO, "%s%scannot open: %s", what, sep, strerror(errno));
    struct stat st;
    if (fstat(fd, &st) != 0) {
        int e = errno;
        close(fd);
        return hs_fail(err, HS_ERR_IO, "%s%scannot stat: %s", what, sep, strerror(e));
    }
    if (!S_ISREG(st.st_mode)) {
        close(fd);
        return hs_fail(err, HS_ERR_IO, "%s%s%s", what, sep,
                       S_ISDIR(st.st_mode) ? "is a directory" : "is not a regular file");
    }
    if ((uint64_t)st.st_size > max_size) {
        close(fd);
        return hs_fail(err, HS_ERR_LIMIT, "%s%sthe file has %llu bytes, more than %llu", what, sep,
                       (unsigned long long)st.st_size, (unsigned long long)max_size);
    }
    size_t n = (size_t)st.st_size;
    unsigned char *d = hs_trymalloc(n ? n : 1);
    if (!d) {
        close(fd);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory reading %llu bytes",
                       (unsigned long long)n);
    }
    size_t got = 0;
    while (got < n) {
        ssize_t r = read(fd, d + got, n - got);
        if (r < 0 && errno == EINTR) continue;
        if (r < 0) {
            int e = errno;
            close(fd);
            hs_free(d);
            return hs_fail(err, HS_ERR_IO, "%s%sread error: %s", what, sep, strerror(e));
        }
        if (r == 0) break;
        got += (size_t)r;
    }
    close(fd);
    if (got != n) {
        hs_free(d);
        return hs_fail(err, HS_ERR_IO, "%s%sfile shrank while reading (%zu of %zu bytes)", what,
                       sep, got, n);
    }
    out->data = d;
    out->size = n;
    return HS_OK;
}

/* ==== base64 ========================================================== */

int64_t hs__base64_len(size_t n, size_t pad) {
    if (n % 4) return -1;
    return (int64_t)(n / 4 * 3) - (int64_t)pad;
}

int hs__base64_decode(const char *s, size_t n, unsigned char *out, size_t *len) {
    static const char *a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    int8_t T[256];
    memset(T, -1, sizeof T);
    for (int i = 0; i < 64; i++) T[(unsigned char)a[i]] = (int8_t)i;
    *len = 0;
    if (n % 4) return 0;
    size_t pad = 0;
    while (pad < 2 && n > pad && s[n - 1 - pad] == '=') pad++;
    size_t total = n / 4 * 3 - pad, o = 0;
    for (size_t i = 0; i < n; i += 4) {
        int v[4];
        for (int k = 0; k < 4; k++) {
            unsigned char c = (unsigned char)s[i + k];
            v[k] = (c == '=' && i + k >= n - pad) ? 0 : T[c];
            if (v[k] < 0) return 0;
        }
        uint32_t w = (uint32_t)v[0] << 18 | (uint32_t)v[1] << 12 | (uint32_t)v[2] << 6 |
                     (uint32_t)v[3];
        if (o < total) out[o++] = (unsigned char)(w >> 16);
        if (o < total) out[o++] = (unsigned char)(w >> 8);
        if (o < total) out[o++] = (unsigned char)w;
    }
    *len = total;
    return 1;
}
