/* cli/cmd_trace.c: `hiersah trace ... [--view V | --camera C] [--res WxH]
 * [--hits-out FILE]` and `hiersah render ... -o image.png [--heatmap]`.
 * The per-pixel hits format is in docs/formats.md. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/experiment.h" /* hs_distinct_hits */
#include "analysis/hits.h"
#include "analysis/image.h"
#include "analysis/metrics.h"
#include "builders/view_trace.h"
#include "kdopts.h"

/* --camera ex,ey,ez,tx,ty,tz,ux,uy,uz,fov: eye, target, up (world units,
 * the scene's own axes) and the vertical field of view in degrees; the
 * aspect is the image's (glTF's perspective camera with aspectRatio left
 * to the viewport). Exits 2 naming the problem. */
static void parse_camera(const cli_args *a, const char *str, hs_view *out) {
    double v[10];
    const char *p = str;
    for (int i = 0; i < 10; i++) {
        char *end;
        errno = 0;
        v[i] = strtod(p, &end);
        if (end == p || errno == ERANGE || !isfinite(v[i]))
            cli_die(a, CLI_USAGE,
                    "--camera: value %d of '%s' is not a finite number (want "
                    "eye,target,up,fov: 10 numbers)",
                    i + 1, str);
        p = end;
        if (i < 9) {
            if (*p != ',')
                cli_die(a, CLI_USAGE, "--camera: '%s' has %d values, want 10 (eye,target,up,fov)",
                        str, i + 1);
            p++;
        }
    }
    if (*p) cli_die(a, CLI_USAGE, "--camera: '%s' has more than 10 values", str);
    memset(out, 0, sizeof *out);
    out->name = "camera";
    memcpy(out->eye, v, sizeof out->eye);
    memcpy(out->target, v + 3, sizeof out->target);
    memcpy(out->up, v + 6, sizeof out->up);
    out->fov_y = v[9];
    out->aspect = 0; /* the image's */
    hs_camera cam;
    hs_err err = {{0}};
    if (hs_camera_init(&cam, out, 1, 1, &err) != HS_OK)
        cli_die(a, CLI_USAGE, "--camera: %s", err.msg);
}

/* The per-pixel hits file (docs/formats.md "Per-pixel hits";
 * analysis/hits.h). */
static hs_status write_hits(const char *path, const hs_view *v, uint32_t w, uint32_t h,
                            const hs_hit *hits, const char *builder, hs_err *err) {
    hs_hits out;
    hs_status st = hs_hits_init(&out, w, h, builder, v, err);
    if (st != HS_OK) return st;
    for (size_t i = 0; i < (size_t)w * h; i++) {
        if (hits[i].prim == HS_NONE) continue;
        out.prim[i] = (int32_t)hits[i].prim;
        out.t[i] = hits[i].t;
    }
    st = hs_hits_write(path, &out, err);
    hs_hits_free(&out);
    return st;
}

static void help_trace(FILE *f) {
    fprintf(f,
            "usage: hiersah trace FILE|--family F [--kd M] [options] [--view V]...\n"
            "                     [--camera C] [--res WxH] [--hits-out FILE] [--threads T]\n"
            "                     [--json] [--quiet]\n"
            "\nBuilds a k-d tree or BVH and traces the primary rays of one or more views.\n"
            "Prints rays/s, hits, nodes and triangles per ray; for a --lazy tree\n"
            "also the nodes the rays built, n, v (distinct primitives referenced by\n"
            "built leaves) and the distinct primitives hit.\n\n%s\n%s"
            "  --view V           near (default) | far | a view name | all; repeatable\n"
            "  --camera C         eye,target,up,fov instead of a view: 10 numbers, the\n"
            "                     vertical field of view in degrees; rays through\n"
            "                     pixel centres, aspect from --res (glTF conventions)\n"
            "  --res WxH          image size (default 1024x768)\n"
            "  --hits-out FILE    write every pixel's hit (primitive, t) to FILE, one\n"
            "                     view (docs/formats.md \"Per-pixel hits\")\n"
            "  --threads T        tracing threads (default: one per processor)\n"
            "  --json             one JSON object per view, one per line\n%s",
            cli_scene_help, cli_kd_help, cli_quiet_help);
}

int cmd_trace(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "trace"};
    cli_scene_src src;
    memset(&src, 0, sizeof src);
    cli_builder cb;
    cli_builder_defaults(&cb);
    const hs_accel_params *p = &cb.p;
    const char *views[16], *v, *hits_out = NULL;
    int nviews = 0, json = 0, have_cam = 0;
    hs_view camv;
    uint32_t w = 1024, hh = 768;
    unsigned threads = 0;
    while (a.i < argc) {
        if (cli_flag(&a, "--help") || cli_flag(&a, "-h")) {
            help_trace(stdout);
            return 0;
        }
        if (cli_flag(&a, "--json")) {
            json = 1;
            continue;
        }
        if (cli_quiet_opt(&a, NULL)) continue;
        if (cli_opt(&a, "--view", &v)) {
            if (nviews == 16) cli_die(&a, CLI_USAGE, "at most 16 --view options");
            views[nviews++] = v;
            continue;
        }
        if (cli_opt(&a, "--camera", &v)) {
            parse_camera(&a, v, &camv);
            have_cam = 1;
            continue;
        }
        if (cli_opt(&a, "--hits-out", &hits_out)) continue;
        if (cli_opt(&a, "--res", &v)) {
            cli_res(&a, v, &w, &hh);
            continue;
        }
        if (cli_opt(&a, "--threads", &v)) {
            threads = (unsigned)cli_uint("--threads", v, 0, 256);
            continue;
        }
        if (cli_scene_opt(&a, &src) || cli_builder_opt(&a, &cb)) continue;
        if (argv[a.i][0] == '-')
            cli_die(&a, CLI_USAGE, "unknown option '%s' (see --help)", argv[a.i]);
        if (src.file) cli_die(&a, CLI_USAGE, "more than one FILE given ('%s')", argv[a.i]);
        src.file = argv[a.i++];
    }
    if (have_cam && nviews) cli_die(&a, CLI_USAGE, "--camera and --view exclude each other");
    if (!nviews) views[nviews++] = have_cam ? "camera" : "near";
    hs_hier *h = NULL;
    cli_steps_begin("trace", 2);
    hs_scene *s = cli_scene_load(&a, &src, &h);
    const char *what = src.file ? src.file : src.family;
    /* Expand "all" into the scene's views. */
    const char *list[64];
    int nl = 0;
    for (int i = 0; i < nviews; i++) {
        if (!strcmp(views[i], "all")) {
            for (uint32_t k = 0; k < s->nviews && nl < 64; k++) list[nl++] = s->views[k].name;
        } else if (nl < 64) {
            list[nl++] = views[i];
        }
    }
    if (!nl) cli_die(&a, CLI_USAGE, "%s has no views", what);
    if (hits_out && nl != 1) cli_die(&a, CLI_USAGE, "--hits-out writes one view: %d given", nl);
    hs_hit *hits = hs_xmalloc((size_t)w * hh * sizeof(hs_hit));
    cli_steps_more(2u * (unsigned)nl);
    for (int i = 0; i < nl; i++) {
        const hs_view *view = have_cam ? &camv : cli_view(&a, s, h, list[i]);
        cli_phase("building (%s, view %s)", cb.b->name, view->name);
        /* Each view gets a fresh tree so that lazy figures are per view. */
        hs_counters cbc, ct;
        memset(&cbc, 0, sizeof cbc);
        memset(&ct, 0, sizeof ct);
        double t0 = hs_now();
        hs_accel *t = cli_builder_build(&a, h, &cb, &cbc);
        double t1 = hs_now();
        hs_trace_stats ts;
        hs_err err = {{0}};
        cli_phase("tracing view %s (%ux%u rays)", view->name, w, hh);
        hs_status st = hs_view_trace(t, view, w, hh, threads, hits, NULL, &ct, &ts, &err);
        if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
        if (hits_out) {
            st = write_hits(hits_out, view, w, hh, hits, cb.b->name, &err);
            if (st != HS_OK) cli_die(&a, cli_code(st), "--hits-out %s: %s", hits_out, err.msg);
        }
        uint64_t dh = hs_distinct_hits(hits, (size_t)w * hh, h->ntris);
        uint64_t vv = hs_accel_distinct_refs(t);
        /* Both counts need a table of n flags: UINT64_MAX (v) or 0 distinct
         * hits for a non-zero hit count mean that it could not be made. */
        if (vv == UINT64_MAX || (dh == 0 && ts.hits > 0))
            cli_die(&a, CLI_INTERNAL, "%s: out of memory counting distinct primitives (n = %u)",
                    what, h->ntris);
        hs_accel_stats as;
        hs_accel_stats_get(t, &as);
        double nodes_ray = ts.rays ? (double)ts.nodes_visited / ts.rays : 0;
        double tris_ray = ts.rays ? (double)ts.tris_tested / ts.rays : 0;
        if (i + 1 == nl)
            cli_steps_end();
        else
            cli_steps_clear();
        if (json) {
            printf("{\"scene\":");
            hs_json_str(stdout, what);
            printf(",\"view\":");
            hs_json_str(stdout, view->name);
            printf(",\"n\":%u,\"kd\":\"%s\",\"lazy\":%d,\"width\":%u,\"height\":%u,\"threads\":%u,"
                   "\"build_s\":%.6f,\"trace_s\":%.6f,\"rays\":%llu,\"hits\":%llu,"
                   "\"rays_per_s\":%.1f,\"nodes_per_ray\":%.4f,\"tris_per_ray\":%.4f,"
                   "\"cost_max\":%u,\"built_nodes\":%llu,\"v\":%llu,\"distinct_hit\":%llu,"
                   "\"build_counters\":",
                   h->ntris, cb.b->name, p->lazy, w, hh, ts.threads, t1 - t0, ts.seconds,
                   (unsigned long long)ts.rays, (unsigned long long)ts.hits, ts.rays_per_s,
                   nodes_ray, tris_ray, ts.cost_max, (unsigned long long)as.nodes,
                   (unsigned long long)vv, (unsigned long long)dh);
            hs_counters_json(&cbc, stdout);
            printf(",\"trace_counters\":");
            hs_counters_json(&ct, stdout);
            printf("}\n");
        } else {
            printf("scene           %s (n = %u triangles), view %s, %ux%u, %u threads\n", what,
                   h->ntris, view->name, w, hh, ts.threads);
            printf("builder         %s%s: %.3f s\n", cb.b->name,
                   p->lazy ? " (lazy: root only; the rest is built while tracing)" : "", t1 - t0);
            printf("trace           %.3f s, %.2f M rays/s (%.2f M rays/s per thread)\n", ts.seconds,
                   ts.rays_per_s / 1e6, ts.threads ? ts.rays_per_s / 1e6 / ts.threads : 0.0);
            printf("rays            %llu, hits %llu (%.1f%%)\n", (unsigned long long)ts.rays,
                   (unsigned long long)ts.hits, ts.rays ? 100.0 * ts.hits / ts.rays : 0.0);
            printf("per ray         %.2f nodes, %.2f triangles (max cost %u)\n", nodes_ray,
                   tris_ray, ts.cost_max);
            printf("tree            %llu nodes built, v = %llu primitives referenced, %llu "
                   "distinct primitives hit\n",
                   (unsigned long long)as.nodes, (unsigned long long)vv, (unsigned long long)dh);
            if (p->lazy && HS_ENABLE_COUNTERS)
                printf("lazy work       %llu (build at set-up %llu, while tracing %llu; %llu "
                       "expansions)\n",
                       (unsigned long long)(hs_counters_work(&cbc) + hs_counters_work(&ct)),
                       (unsigned long long)hs_counters_work(&cbc),
                       (unsigned long long)hs_counters_work(&ct),
                       (unsigned long long)ct.expansions);
            if (i + 1 < nl) printf("\n");
        }
        hs_accel_free(t);
    }
    hs_free(hits);
    hs_hier_free(h);
    hs_scene_free(s);
    return 0;
}

static void help_render(FILE *f) {
    fprintf(f,
            "usage: hiersah render FILE|--family F [--kd M] [options] -o IMAGE.png\n"
            "                      [--heatmap] [--view V | --camera C] [--res WxH]\n"
            "                      [--json] [--quiet]\n"
            "\nBuilds a k-d tree and writes a shaded image of a view, or with\n"
            "--heatmap the per-pixel traversal cost (nodes visited + triangles\n"
            "tested) with a colour scale.\n\n%s\n%s"
            "  --view V           near (default) | far | a view name\n"
            "  --camera C         eye,target,up,fov instead of a view (see trace --help)\n"
            "  --res WxH          image size (default 800x600)\n"
            "  --heatmap          traversal-cost image instead of shading\n"
            "  -o FILE            output PNG (required)\n"
            "  --json             one JSON object on one line: the file written, view,\n"
            "                     size, builder, build and trace time, rays, hits, per-ray\n"
            "                     cost, build and trace work counters\n%s",
            cli_scene_help, cli_kd_help, cli_quiet_help);
}

int cmd_render(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "render"};
    cli_scene_src src;
    memset(&src, 0, sizeof src);
    cli_builder cb;
    cli_builder_defaults(&cb);
    const char *view = "near", *out = NULL, *v;
    int heat = 0, have_cam = 0, have_view = 0, json = 0;
    hs_view camv;
    uint32_t w = 800, hh = 600;
    while (a.i < argc) {
        if (cli_flag(&a, "--help") || cli_flag(&a, "-h")) {
            help_render(stdout);
            return 0;
        }
        if (cli_flag(&a, "--heatmap")) {
            heat = 1;
            continue;
        }
        if (cli_flag(&a, "--json")) {
            json = 1;
            continue;
        }
        if (cli_quiet_opt(&a, NULL)) continue;
        if (cli_opt(&a, "--view", &view)) {
            have_view = 1;
            continue;
        }
        if (cli_opt(&a, "--camera", &v)) {
            parse_camera(&a, v, &camv);
            have_cam = 1;
            continue;
        }
        if (cli_opt(&a, "-o", &out) || cli_opt(&a, "--output", &out)) continue;
        if (cli_opt(&a, "--res", &v)) {
            cli_res(&a, v, &w, &hh);
            continue;
        }
        if (cli_scene_opt(&a, &src) || cli_builder_opt(&a, &cb)) continue;
        if (argv[a.i][0] == '-')
            cli_die(&a, CLI_USAGE, "unknown option '%s' (see --help)", argv[a.i]);
        if (src.file) cli_die(&a, CLI_USAGE, "more than one FILE given ('%s')", argv[a.i]);
        src.file = argv[a.i++];
    }
    if (!out) cli_die(&a, CLI_USAGE, "no output file: give -o IMAGE.png");
    if (have_cam && have_view) cli_die(&a, CLI_USAGE, "--camera and --view exclude each other");
    hs_hier *h = NULL;
    cli_steps_begin("render", 4);
    hs_scene *s = cli_scene_load(&a, &src, &h);
    const char *what = src.file ? src.file : src.family;
    const hs_view *vw = have_cam ? &camv : cli_view(&a, s, h, view);
    hs_counters cbc, ct;
    memset(&cbc, 0, sizeof cbc);
    memset(&ct, 0, sizeof ct);
    cli_phase("building (%s)", cb.b->name);
    double t0 = hs_now();
    hs_accel *t = cli_builder_build(&a, h, &cb, &cbc);
    double t1 = hs_now();
    hs_err err = {{0}};
    hs_trace_stats ts;
    memset(&ts, 0, sizeof ts);
    cli_phase("tracing and writing %s (%ux%u)", out, w, hh);
    hs_status st = hs_image_png(t, vw, w, hh, heat, out, &ct, &ts, &err);
    if (st != HS_OK) cli_die(&a, cli_code(st), "%s: %s", out, err.msg);
    double t2 = hs_now();
    cli_steps_end();
    uint32_t fh = heat ? hh + hs_heatmap_legend_height(w) : hh;
    if (json) {
        printf("{\"scene\":");
        hs_json_str(stdout, what);
        printf(",\"file\":");
        hs_json_str(stdout, out);
        printf(",\"image\":\"%s\",\"view\":", heat ? "heatmap" : "shaded");
        hs_json_str(stdout, vw->name);
        printf(",\"n\":%u,\"kd\":\"%s\",\"lazy\":%d,\"width\":%u,\"height\":%u,"
               "\"file_height\":%u,\"threads\":%u,\"build_s\":%.6f,\"trace_s\":%.6f,"
               "\"total_s\":%.6f,\"rays\":%llu,\"hits\":%llu,\"rays_per_s\":%.1f,"
               "\"nodes_per_ray\":%.4f,\"tris_per_ray\":%.4f,\"cost_max\":%u,"
               "\"build_counters\":",
               h->ntris, cb.b->name, cb.p.lazy, w, hh, fh, ts.threads, t1 - t0, ts.seconds, t2 - t0,
               (unsigned long long)ts.rays, (unsigned long long)ts.hits, ts.rays_per_s,
               ts.rays ? (double)ts.nodes_visited / ts.rays : 0.0,
               ts.rays ? (double)ts.tris_tested / ts.rays : 0.0, ts.cost_max);
        hs_counters_json(&cbc, stdout);
        printf(",\"trace_counters\":");
        hs_counters_json(&ct, stdout);
        printf("}\n");
    } else {
        printf("wrote %s (%s of view %s, %ux%u, %s)\n", out,
               heat ? "traversal-cost heatmap" : "shaded image", vw->name, w, hh, cb.b->name);
    }
    hs_accel_free(t);
    hs_hier_free(h);
    hs_scene_free(s);
    return 0;
}
