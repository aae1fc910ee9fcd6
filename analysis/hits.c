/* analysis/hits.c: reading and writing per-pixel hit files (hits.h). */
#define _GNU_SOURCE /* O_CLOEXEC and fdopen under -std=c11 */
#include "hits.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "builders/view_trace.h"
#include "scenes/outfile.h"

#define MAGIC "# hiersah-hits 1 "

void hs_hits_free(hs_hits *hits) {
    if (!hits) return;
    free(hits->prim);
    free(hits->t);
    hits->prim = NULL;
    hits->t = NULL;
    hits->w = hits->h = 0;
}

static int name_ok(const char *s) {
    size_t n = strlen(s);
    if (n == 0 || n > 63) return 0;
    for (size_t i = 0; i < n; i++)
        if ((unsigned char)s[i] <= ' ' || (unsigned char)s[i] >= 0x7f) return 0;
    return 1;
}

hs_status hs_hits_init(hs_hits *out, uint32_t w, uint32_t h, const char *builder, const hs_view *v,
                       hs_err *err) {
    memset(out, 0, sizeof *out);
    if (w == 0 || h == 0) return hs_fail(err, HS_ERR_INPUT, "an image of %ux%u pixels", w, h);
    if (w > HS_TRACE_MAX_SIDE || h > HS_TRACE_MAX_SIDE || (uint64_t)w * h > HS_TRACE_MAX_PIXELS)
        return hs_fail(err, HS_ERR_LIMIT, "%ux%u pixels: the limit is %u per side and %u in all", w,
                       h, HS_TRACE_MAX_SIDE, HS_TRACE_MAX_PIXELS);
    if (!name_ok(builder))
        return hs_fail(err, HS_ERR_INPUT,
                       "builder name '%.64s' must be 1-63 printable characters without spaces",
                       builder);
    size_t n = (size_t)w * h;
    out->prim = malloc(n * sizeof *out->prim);
    out->t = malloc(n * sizeof *out->t);
    if (!out->prim || !out->t) {
        hs_hits_free(out);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory for %zu pixel records", n);
    }
    for (size_t i = 0; i < n; i++) {
        out->prim[i] = -1;
        out->t[i] = INFINITY;
    }
    out->w = w;
    out->h = h;
    snprintf(out->builder, sizeof out->builder, "%s", builder);
    out->view = *v;
    out->view.name = "camera";
    return HS_OK;
}

/* Opens path for reading if it is a regular file (a FIFO must not block,
 * a directory must not be read). */
static FILE *open_regular(const char *path, hs_err *err, hs_status *st) {
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) {
        *st = hs_fail(err, HS_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    struct stat sb;
    if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode)) {
        close(fd);
        *st = hs_fail(err, HS_ERR_IO, "%s: not a regular file", path);
        return NULL;
    }
    FILE *f = fdopen(fd, "r");
    if (!f) {
        close(fd);
        *st = hs_fail(err, HS_ERR_NOMEM, "%s: cannot open a stream", path);
    }
    return f;
}

/* Reads one line into buf (without its newline); 0 at the end of the
 * file, -1 for a line longer than the buffer or containing a NUL. */
static int get_line(FILE *f, char *buf, size_t cap) {
    if (!fgets(buf, (int)cap, f)) return 0;
    size_t n = strlen(buf);
    if (n == 0 || buf[n - 1] != '\n') {
        if (n + 1 >= cap || !feof(f)) return -1; /* too long, or an embedded NUL */
        return 1;                                /* last line without a newline */
    }
    buf[n - 1] = '\0';
    return 1;
}

static hs_status parse_header(const char *path, const char *line, hs_hits *out, hs_err *err) {
    unsigned w, h;
    char builder[65];
    int pos = -1;
    if (strncmp(line, MAGIC, strlen(MAGIC)) != 0 ||
        sscanf(line + strlen(MAGIC), "width %u height %u builder %64s camera %n", &w, &h, builder,
               &pos) != 3 ||
        pos < 0)
        return hs_fail(err, HS_ERR_INPUT,
                       "%s:1: not a hiersah-hits 1 header (\"" MAGIC
                       "width W height H builder NAME camera ...\")",
                       path);
    double c[10];
    const char *p = line + strlen(MAGIC) + pos;
    for (int k = 0; k < 10; k++) {
        char *end;
        errno = 0;
        c[k] = strtod(p, &end);
        if (end == p || errno == ERANGE || !isfinite(c[k]))
            return hs_fail(err, HS_ERR_INPUT, "%s:1: camera value %d is not a finite number", path,
                           k + 1);
        p = end;
        if (k < 9) {
            if (*p != ',')
                return hs_fail(err, HS_ERR_INPUT,
                               "%s:1: the camera needs 10 comma-separated values", path);
            p++;
        }
    }
    if (*p != '\0')
        return hs_fail(err, HS_ERR_INPUT, "%s:1: text after the camera's 10 values", path);
    hs_view v;
    memset(&v, 0, sizeof v);
    memcpy(v.eye, c, sizeof v.eye);
    memcpy(v.target, c + 3, sizeof v.target);
    memcpy(v.up, c + 6, sizeof v.up);
    v.fov_y = c[9];
    hs_status st = hs_hits_init(out, w, h, builder, &v, err);
    if (st != HS_OK) {
        char msg[sizeof err->msg];
        snprintf(msg, sizeof msg, "%s", err->msg);
        return hs_fail(err, st, "%s:1: %s", path, msg);
    }
    hs_camera cam;
    st = hs_camera_init(&cam, &out->view, w, h, err);
    if (st != HS_OK) {
        char msg[sizeof err->msg];
        snprintf(msg, sizeof msg, "%s", err->msg);
        hs_hits_free(out);
        return hs_fail(err, st, "%s:1: camera: %s", path, msg);
    }
    return HS_OK;
}

static hs_status parse_pixel(const char *path, uint64_t lnum, const char *line, uint64_t want,
                             hs_hits *out, hs_err *err) {
    const char *p = line;
    char *end;
    if (*p < '0' || *p > '9') goto bad;
    errno = 0;
    unsigned long long pix = strtoull(p, &end, 10);
    if (errno || *end != ' ') goto bad;
    if (pix != want)
        return hs_fail(err, HS_ERR_INPUT, "%s:%llu: pixel %llu where pixel %llu was due", path,
                       (unsigned long long)lnum, pix, (unsigned long long)want);
    p = end + 1;
    if (*p != '-' && (*p < '0' || *p > '9')) goto bad;
    errno = 0;
    long long prim = strtoll(p, &end, 10);
    if (end == p || errno || *end != ' ' || prim < -1 || prim > INT32_MAX) goto bad;
    p = end + 1;
    float t;
    if (!strcmp(p, "inf")) {
        t = INFINITY;
    } else {
        if (*p < '0' || *p > '9') goto bad;
        errno = 0;
        t = strtof(p, &end);
        if (end == p || *end != '\0' || errno == ERANGE || !isfinite(t) || t < 0.0f) goto bad;
    }
    if ((prim < 0) != isinf(t))
        return hs_fail(err, HS_ERR_INPUT,
                       "%s:%llu: a miss (-1) must have t inf and a hit a finite t", path,
                       (unsigned long long)lnum);
    out->prim[want] = (int32_t)prim;
    out->t[want] = t;
    return HS_OK;
bad:
    return hs_fail(err, HS_ERR_INPUT,
                   "%s:%llu: not a pixel record \"PIXEL PRIM T\" (PRIM -1 or 0..2^31-1, T a "
                   "non-negative float or inf)",
                   path, (unsigned long long)lnum);
}

hs_status hs_hits_read(const char *path, hs_hits *out, hs_err *err) {
    memset(out, 0, sizeof *out);
    hs_status st = HS_OK;
    FILE *f = open_regular(path, err, &st);
    if (!f) return st;
    char line[512];
    int g = get_line(f, line, sizeof line);
    if (g <= 0) {
        fclose(f);
        return hs_fail(err, HS_ERR_INPUT, "%s:1: %s", path,
                       g == 0 ? "empty file" : "header line too long");
    }
    st = parse_header(path, line, out, err);
    if (st != HS_OK) {
        fclose(f);
        return st;
    }
    uint64_t n = (uint64_t)out->w * out->h;
    for (uint64_t i = 0; i < n && st == HS_OK; i++) {
        uint64_t lnum = i + 2;
        g = get_line(f, line, sizeof line);
        if (g == 0)
            st = hs_fail(err, HS_ERR_INPUT, "%s:%llu: the file ends after %llu of %llu pixels",
                         path, (unsigned long long)lnum, (unsigned long long)i,
                         (unsigned long long)n);
        else if (g < 0)
            st = hs_fail(err, HS_ERR_INPUT, "%s:%llu: line too long", path,
                         (unsigned long long)lnum);
        else
            st = parse_pixel(path, lnum, line, i, out, err);
    }
    if (st == HS_OK && get_line(f, line, sizeof line) != 0)
        st = hs_fail(err, HS_ERR_INPUT, "%s:%llu: text after the last of %llu pixels", path,
                     (unsigned long long)n + 2, (unsigned long long)n);
    if (st == HS_OK && ferror(f)) st = hs_fail(err, HS_ERR_IO, "%s: read error", path);
    fclose(f);
    if (st != HS_OK) hs_hits_free(out);
    return st;
}

hs_status hs_hits_write(const char *path, const hs_hits *hits, hs_err *err) {
    hs_outfile o;
    hs_status st = hs_outfile_open(&o, path, err);
    if (st != HS_OK) return st;
    const hs_view *v = &hits->view;
    fprintf(o.fp,
            "# hiersah-hits 1 width %u height %u builder %s camera %.17g,%.17g,%.17g,%.17g,"
            "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
            hits->w, hits->h, hits->builder, v->eye[0], v->eye[1], v->eye[2], v->target[0],
            v->target[1], v->target[2], v->up[0], v->up[1], v->up[2], v->fov_y);
    for (uint64_t i = 0; i < (uint64_t)hits->w * hits->h; i++) {
        if (hits->prim[i] < 0)
            fprintf(o.fp, "%llu -1 inf\n", (unsigned long long)i);
        else
            fprintf(o.fp, "%llu %d %.9g\n", (unsigned long long)i, (int)hits->prim[i],
                    (double)hits->t[i]);
    }
    if (ferror(o.fp)) {
        hs_outfile_abort(&o);
        return hs_fail(err, HS_ERR_IO, "%s: write error", path);
    }
    return hs_outfile_commit(&o, err);
}
