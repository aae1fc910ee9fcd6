/* cli/cmd_info.c: `hiersah info FILE|--family F [--json]` */
#include <string.h>
#include <sys/resource.h>

#include "cli.h"

static void help(FILE *f) {
    fprintf(f,
            "usage: hiersah info FILE|--family F [options] [--json] [--quiet]\n"
            "\nPrints a scene's statistics and those of its input hierarchy\n"
            "(one node per scene-graph node and per mesh instance): triangles,\n"
            "meshes, nodes, instances, depth, F_I (largest fanout), bounds,\n"
            "degenerate triangles, fanout histogram, per-level fanout, views,\n"
            "load time and peak memory.\n\n%s  --json             one JSON object on one line\n%s",
            cli_scene_help, cli_quiet_help);
}

static double peak_mib(void) {
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_maxrss / 1024.0; /* KiB on Linux */
}

int cmd_info(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "info"};
    cli_scene_src src;
    memset(&src, 0, sizeof src);
    int json = 0;
    while (a.i < argc) {
        if (cli_flag(&a, "--help") || cli_flag(&a, "-h")) {
            help(stdout);
            return 0;
        }
        if (cli_flag(&a, "--json")) {
            json = 1;
            continue;
        }
        if (cli_quiet_opt(&a, NULL)) continue;
        if (cli_scene_opt(&a, &src)) continue;
        if (argv[a.i][0] == '-')
            cli_die(&a, CLI_USAGE, "unknown option '%s' (see --help)", argv[a.i]);
        if (src.file) cli_die(&a, CLI_USAGE, "more than one FILE given ('%s')", argv[a.i]);
        src.file = argv[a.i++];
    }
    double t0 = hs_now();
    cli_steps_begin("info", 3);
    hs_scene *s = cli_scene_load(&a, &src, NULL);
    cli_phase("hierarchy");
    double t1 = hs_now();
    hs_hier *h = NULL;
    hs_err err = {{0}};
    hs_hier_opts ho = {src.mesh_group};
    hs_status st = hs_hier_from_scene(s, &ho, &h, &err);
    double t2 = hs_now();
    const char *what = src.file ? src.file : src.family;
    if (st != HS_OK) {
        hs_scene_free(s);
        cli_die(&a, cli_code(st), "%s: %s", what, err.msg);
    }
    hs_scene_stats ss;
    hs_scene_stats_get(s, &ss);
    hs_hier_stats hs;
    cli_phase("statistics");
    st = hs_hier_stats_get(h, &hs, &err);
    if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
    double peak = peak_mib();
    cli_steps_end();
    hs_aabb b = h->bounds;
    if (json) {
        printf("{\"scene\":");
        hs_json_str(stdout, what);
        printf(",\"triangles\":%llu,\"mesh_triangles\":%llu,\"vertices\":%llu,\"meshes\":%u,"
               "\"nodes\":%u,\"instances\":%llu,\"views\":%u,\"scene_depth\":%u,",
               (unsigned long long)ss.triangles, (unsigned long long)ss.mesh_triangles,
               (unsigned long long)ss.vertices, ss.meshes, ss.nodes,
               (unsigned long long)ss.instances, ss.views, ss.depth);
        printf("\"hier_nodes\":%u,\"hier_depth\":%u,\"F_I\":%u,\"fanout_mean\":%.3f,"
               "\"degenerate\":%u,\"pruned_empty\":%u,\"mesh_group\":%u,",
               h->nnodes, h->depth_max, h->fanout_max, hs.fanout_mean, h->degenerate,
               h->pruned_empty, src.mesh_group);
        if (hs_aabb_is_empty(b))
            printf("\"bounds\":null,");
        else
            printf("\"bounds\":[[%.9g,%.9g,%.9g],[%.9g,%.9g,%.9g]],", b.lo.x, b.lo.y, b.lo.z,
                   b.hi.x, b.hi.y, b.hi.z);
        printf("\"fanout_hist\":[");
        int last = 0;
        for (int k = 0; k < HS_HIER_HIST; k++)
            if (hs.fanout_hist[k]) last = k;
        for (int k = 0; k <= last; k++)
            printf("%s%llu", k ? "," : "", (unsigned long long)hs.fanout_hist[k]);
        printf("],\"levels\":[");
        for (uint32_t d = 0; d < hs.levels; d++)
            printf("%s{\"nodes\":%u,\"fanout_max\":%u,\"fanout_mean\":%.3f}", d ? "," : "",
                   hs.level_nodes[d], hs.level_fanout_max[d], hs.level_fanout_mean[d]);
        printf("],\"views\":[");
        for (uint32_t v = 0; v < s->nviews; v++) {
            printf("%s", v ? "," : "");
            hs_json_str(stdout, s->views[v].name);
        }
        printf("],\"load_s\":%.3f,\"hier_s\":%.3f,\"peak_mib\":%.1f}\n", t1 - t0, t2 - t1, peak);
    } else {
        printf("scene           %s\n", what);
        printf("triangles       %llu world-space (%llu stored in meshes, %llu vertices)\n",
               (unsigned long long)ss.triangles, (unsigned long long)ss.mesh_triangles,
               (unsigned long long)ss.vertices);
        printf("meshes          %u\nnodes           %u (scene graph, depth %u)\n", ss.meshes,
               ss.nodes, ss.depth);
        printf("instances       %llu mesh instances\n", (unsigned long long)ss.instances);
        printf("hierarchy       %u nodes, depth %u, F_I %u, mean fanout %.2f%s\n", h->nnodes,
               h->depth_max, h->fanout_max, hs.fanout_mean,
               src.mesh_group ? " (with --mesh-group)" : "");
        if (h->pruned_empty) printf("pruned          %u empty scene nodes\n", h->pruned_empty);
        printf("degenerate      %u zero-area triangles (kept)\n", h->degenerate);
        if (hs_aabb_is_empty(b))
            printf("bounds          empty\n");
        else
            printf("bounds          [%.6g %.6g %.6g] .. [%.6g %.6g %.6g]\n", b.lo.x, b.lo.y, b.lo.z,
                   b.hi.x, b.hi.y, b.hi.z);
        printf("fanout          ");
        for (int k = 0; k < HS_HIER_HIST; k++)
            if (hs.fanout_hist[k]) {
                if (k == 0)
                    printf(" 1:%llu", (unsigned long long)hs.fanout_hist[k]);
                else
                    printf(" %u-%u:%llu", 1u << k, (2u << k) - 1,
                           (unsigned long long)hs.fanout_hist[k]);
            }
        printf("\nlevels          depth: nodes, max fanout, mean fanout\n");
        for (uint32_t d = 0; d < hs.levels; d++)
            printf("  %3u: %9u %9u %9.2f\n", d, hs.level_nodes[d], hs.level_fanout_max[d],
                   hs.level_fanout_mean[d]);
        printf("views          ");
        for (uint32_t v = 0; v < s->nviews; v++) printf(" %s", s->views[v].name);
        printf("%s\n", s->nviews ? "" : " none");
        printf("time            load %.3f s, hierarchy %.3f s\n", t1 - t0, t2 - t1);
        printf("peak memory     %.1f MiB (%.1f bytes per triangle)\n", peak,
               ss.triangles ? peak * 1048576.0 / (double)ss.triangles : 0.0);
    }
    hs_hier_stats_free(&hs);
    hs_hier_free(h);
    hs_scene_free(s);
    return 0;
}
