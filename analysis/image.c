/* analysis/image.c: shaded renders and cost heatmaps as PNG (libpng's
 * simplified write API), legend text with stb_easy_font. */
#define _POSIX_C_SOURCE 200809L
#include "image.h"
#include "scenes/outfile.h"

#include <errno.h>
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#endif
#include <stb/stb_easy_font.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

static const uint8_t BG[3] = {18, 20, 28};
static const uint8_t FG[3] = {232, 232, 232};

/* ==== PNG output ====================================================== */

hs_status hs_png_write(const char *path, uint32_t w, uint32_t h, int channels,
                       const uint8_t *pixels, hs_err *err) {
    if (channels != 1 && channels != 3)
        return hs_fail(err, HS_ERR_INPUT, "%s: PNG with %d channels (1 or 3 supported)", path,
                       channels);
    if (w == 0 || h == 0 || w > 0x7fffffffu / (uint32_t)channels)
        return hs_fail(err, HS_ERR_INPUT, "%s: bad image size %ux%u", path, w, h);
    hs_outfile out;
    hs_status st = hs_outfile_open(&out, path, err);
    if (st != HS_OK) return st;
    png_image img;
    memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    img.width = w;
    img.height = h;
    img.format = channels == 3 ? PNG_FORMAT_RGB : PNG_FORMAT_GRAY;
    int ok = png_image_write_to_stdio(&img, out.fp, 0, pixels, (png_int_32)(w * (uint32_t)channels),
                                      NULL);
    char msg[128];
    snprintf(msg, sizeof msg, "%s", img.message);
    png_image_free(&img);
    if (!ok) {
        hs_outfile_abort(&out);
        return hs_fail(err, HS_ERR_IO, "%s: cannot write PNG: %s", path, msg);
    }
    return hs_outfile_commit(&out, err);
}

/* ==== colour map and text ============================================= */

void hs_viridis(double x, uint8_t rgb[3]) {
    /* Degree-6 polynomial fit of matplotlib's viridis (Matt Zucker,
     * shadertoy WlfXRN), per channel c0 + x (c1 + x (c2 + ...)). */
    static const double c[7][3] = {{0.2777273272234177, 0.005407344544966578, 0.3340998053353061},
                                   {0.1050930431085774, 1.404613529898575, 1.384590162594685},
                                   {-0.3308618287255563, 0.214847559468213, 0.09509516302823659},
                                   {-4.634230498983486, -5.799100973351585, -19.33244095627987},
                                   {6.228269936347081, 14.17993336680509, 56.69055260068105},
                                   {4.776384997670288, -13.74514537774601, -65.35303263337234},
                                   {-5.435455855934631, 4.645852612178535, 26.3124352495832}};
    if (!(x >= 0.0)) x = 0.0; /* NaN too */
    if (x > 1.0) x = 1.0;
    for (int k = 0; k < 3; k++) {
        double v = c[6][k];
        for (int i = 5; i >= 0; i--) v = v * x + c[i][k];
        v = v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v);
        rgb[k] = (uint8_t)lround(255.0 * v);
    }
}

typedef struct canvas {
    uint8_t *rgb;
    uint32_t w, h;
} canvas;

static void fill_rect(canvas *c, long x0, long y0, long x1, long y1, const uint8_t col[3]) {
    if (x0 < 0) x0 = 0;
    if (y0 < 0) y0 = 0;
    if (x1 > (long)c->w) x1 = (long)c->w;
    if (y1 > (long)c->h) y1 = (long)c->h;
    for (long y = y0; y < y1; y++)
        for (long x = x0; x < x1; x++) memcpy(c->rgb + 3 * ((size_t)y * c->w + (size_t)x), col, 3);
}

/* Text width in pixels at scale s. */
static long text_width(const char *s, int scale) {
    char buf[128];
    snprintf(buf, sizeof buf, "%s", s);
    return (long)stb_easy_font_width(buf) * scale;
}

/* Draws text with its top-left corner at (x, y), glyphs scaled by s. */
static void draw_text(canvas *c, long x, long y, const char *s, int scale, const uint8_t col[3]) {
    char buf[128];
    snprintf(buf, sizeof buf, "%s", s);
    float v[128 * 280 / sizeof(float)]; /* stb: ~270 bytes per character */
    int quads = stb_easy_font_print(0, 0, buf, NULL, v, (int)sizeof v);
    for (int q = 0; q < quads; q++) {
        const float *p = v + q * 16; /* 4 vertices of 16 bytes: x y z rgba */
        float qx0 = p[0], qy0 = p[1], qx1 = p[0], qy1 = p[1];
        for (int k = 1; k < 4; k++) {
            float vx = p[4 * k], vy = p[4 * k + 1];
            if (vx < qx0) qx0 = vx;
            if (vx > qx1) qx1 = vx;
            if (vy < qy0) qy0 = vy;
            if (vy > qy1) qy1 = vy;
        }
        fill_rect(c, x + (long)floorf(qx0 * scale), y + (long)floorf(qy0 * scale),
                  x + (long)ceilf(qx1 * scale), y + (long)ceilf(qy1 * scale), col);
    }
}

static int legend_scale(uint32_t w) { return w >= 480 ? 2 : 1; }

uint32_t hs_heatmap_legend_height(uint32_t w) { return 30u * (uint32_t)legend_scale(w); }

hs_status hs_heatmap_write(const char *path, const uint32_t *cost, uint32_t w, uint32_t h,
                           const char *what, hs_err *err) {
    if (w == 0 || h == 0) return hs_fail(err, HS_ERR_INPUT, "%s: empty heatmap", path);
    const int s = legend_scale(w);
    const uint32_t L = hs_heatmap_legend_height(w), H = h + L;
    if (w > HS_TRACE_MAX_SIDE || h > HS_TRACE_MAX_SIDE || (uint64_t)w * h > HS_TRACE_MAX_PIXELS)
        return hs_fail(err, HS_ERR_LIMIT, "%s: heatmap %ux%u is too large", path, w, h);
    canvas c = {hs_trymalloc((size_t)w * H * 3), w, H};
    if (!c.rgb) return hs_fail(err, HS_ERR_NOMEM, "out of memory (heatmap %ux%u)", w, h);
    uint32_t lo = UINT32_MAX, hi = 0;
    for (size_t i = 0; i < (size_t)w * h; i++) {
        if (cost[i] < lo) lo = cost[i];
        if (cost[i] > hi) hi = cost[i];
    }
    const double span = hi > lo ? (double)(hi - lo) : 1.0;
    for (size_t i = 0; i < (size_t)w * h; i++) hs_viridis((cost[i] - lo) / span, c.rgb + 3 * i);
    /* Legend: bar, then "min" under its left end and "max" under its right. */
    fill_rect(&c, 0, h, w, H, BG);
    const long pad = 4 * s, bx0 = pad, bx1 = (long)w - pad, by0 = (long)h + pad, by1 = by0 + 10 * s,
               ty = by1 + pad;
    for (long x = bx0; x < bx1; x++) {
        uint8_t col[3];
        hs_viridis(bx1 - bx0 > 1 ? (double)(x - bx0) / (double)(bx1 - bx0 - 1) : 0.0, col);
        fill_rect(&c, x, by0, x + 1, by1, col);
    }
    char smin[64], smax[64];
    snprintf(smin, sizeof smin, "%u", lo);
    snprintf(smax, sizeof smax, "%u", hi);
    long wmin = text_width(smin, s), wmax = text_width(smax, s);
    draw_text(&c, bx0, ty, smin, s, FG);
    draw_text(&c, bx1 - wmax, ty, smax, s, FG);
    if (what) {
        long ww = text_width(what, s), cx = ((long)w - ww) / 2;
        if (cx > bx0 + wmin + 2 * pad && cx + ww < bx1 - wmax - 2 * pad)
            draw_text(&c, cx, ty, what, s, FG);
    }
    hs_status st = hs_png_write(path, w, H, 3, c.rgb, err);
    hs_free(c.rgb);
    return st;
}

/* ==== from a tree ===================================================== */

hs_status hs_heatmap_png(hs_accel *t, const hs_view *v, uint32_t w, uint32_t h, const char *path,
                         hs_err *err) {
    return hs_image_png(t, v, w, h, 1, path, NULL, NULL, err);
}

hs_status hs_render_png(hs_accel *t, const hs_view *v, uint32_t w, uint32_t h, const char *path,
                        hs_err *err) {
    return hs_image_png(t, v, w, h, 0, path, NULL, NULL, err);
}

static hs_status heatmap_png(hs_accel *t, const hs_view *v, uint32_t w, uint32_t h,
                             const char *path, hs_counters *ctr, hs_trace_stats *stats,
                             hs_err *err) {
    hs_camera cam;
    hs_status st = hs_camera_init(&cam, v, w, h, err);
    if (st != HS_OK) return st;
    uint32_t *cost = hs_trymalloc((size_t)w * h * sizeof *cost);
    if (!cost) return hs_fail(err, HS_ERR_NOMEM, "out of memory (%ux%u cost image)", w, h);
    st = hs_view_trace(t, v, w, h, 0, NULL, cost, ctr, stats, err);
    if (st == HS_OK) st = hs_heatmap_write(path, cost, w, h, "nodes + tris per ray", err);
    hs_free(cost);
    return st;
}

static hs_status render_png(hs_accel *t, const hs_view *v, uint32_t w, uint32_t h, const char *path,
                            hs_counters *ctr, hs_trace_stats *stats, hs_err *err) {
    hs_camera cam;
    hs_status st = hs_camera_init(&cam, v, w, h, err);
    if (st != HS_OK) return st;
    hs_hit *hits = hs_trymalloc((size_t)w * h * sizeof *hits);
    uint8_t *rgb = hs_trymalloc((size_t)w * h * 3);
    if (!hits || !rgb) {
        hs_free(hits);
        hs_free(rgb);
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (%ux%u render)", w, h);
    }
    st = hs_view_trace(t, v, w, h, 0, hits, NULL, ctr, stats, err);
    if (st == HS_OK) {
        const hs_tri *tris = t->hier->tris;
        for (uint32_t y = 0; y < h; y++)
            for (uint32_t x = 0; x < w; x++) {
                size_t i = (size_t)y * w + x;
                uint8_t *px = rgb + 3 * i;
                if (hits[i].prim == HS_NONE) {
                    memcpy(px, BG, 3);
                    continue;
                }
                const hs_tri *tr = &tris[hits[i].prim];
                double e1[3] = {(double)tr->v[1].x - tr->v[0].x, (double)tr->v[1].y - tr->v[0].y,
                                (double)tr->v[1].z - tr->v[0].z};
                double e2[3] = {(double)tr->v[2].x - tr->v[0].x, (double)tr->v[2].y - tr->v[0].y,
                                (double)tr->v[2].z - tr->v[0].z};
                double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                               e1[0] * e2[1] - e1[1] * e2[0]};
                double nl = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
                hs_ray r = hs_camera_ray(&cam, x, y);
                double c = nl > 0 ? fabs((n[0] * r.dir.x + n[1] * r.dir.y + n[2] * r.dir.z) / nl)
                                  : 0.0;
                uint8_t g = (uint8_t)lround(40.0 + 215.0 * (c > 1.0 ? 1.0 : c));
                px[0] = px[1] = px[2] = g;
            }
        st = hs_png_write(path, w, h, 3, rgb, err);
    }
    hs_free(hits);
    hs_free(rgb);
    return st;
}

hs_status hs_image_png(hs_accel *t, const hs_view *v, uint32_t w, uint32_t h, int heatmap,
                       const char *path, hs_counters *ctr, hs_trace_stats *stats, hs_err *err) {
    return heatmap ? heatmap_png(t, v, w, h, path, ctr, stats, err)
                   : render_png(t, v, w, h, path, ctr, stats, err);
}
