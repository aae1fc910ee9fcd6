/* cli/cmd_build.c: `hiersah build FILE|--family F --kd M ...` */
#include <string.h>

#include "analysis/kd_dump.h"
#include "analysis/metrics.h"
#include "kdopts.h"

static void help(FILE *f) {
    fprintf(f,
            "usage: hiersah build FILE|--family F [--kd M|--bvh M] [options] [--json] [--quiet]\n"
            "                     [--validate] [--dump tree.json [--dump-triangles]]\n"
            "\nBuilds a k-d tree or a BVH and prints build time, the work counters,\n"
            "C_SAM and q (for the tree's SAH set and for the default and pbrt sets), depth,\n"
            "leaf sizes and references per primitive. A --lazy tree is left with\n"
            "its root unbuilt unless --expand-all is given.\n\n%s\n%s"
            "  --expand-all       lazy: expand every node after the build\n"
            "  --validate         check soundness and completeness of every leaf\n"
            "                     (exit 1 if the tree is wrong)\n"
            "  --dump FILE        write the tree as JSON (docs/formats.md)\n"
            "  --dump-triangles   include the world-space triangles in the dump\n"
            "  --json             one JSON object on one line\n%s"
            "\nhiersah-lean is the same program with the counters compiled out:\n"
            "use it for timings.\n",
            cli_scene_help, cli_kd_help, cli_quiet_help);
}

int cmd_build(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "build"};
    cli_scene_src src;
    memset(&src, 0, sizeof src);
    cli_builder cb;
    cli_builder_defaults(&cb);
    const hs_accel_params *p = &cb.p;
    const char *dump = NULL;
    int json = 0, validate = 0, dump_tris = 0, expand_all = 0;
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
        if (cli_flag(&a, "--validate")) {
            validate = 1;
            continue;
        }
        if (cli_flag(&a, "--dump-triangles")) {
            dump_tris = 1;
            continue;
        }
        if (cli_flag(&a, "--expand-all")) {
            expand_all = 1;
            continue;
        }
        if (cli_opt(&a, "--dump", &dump)) continue;
        if (cli_scene_opt(&a, &src) || cli_builder_opt(&a, &cb)) continue;
        if (argv[a.i][0] == '-')
            cli_die(&a, CLI_USAGE, "unknown option '%s' (see --help)", argv[a.i]);
        if (src.file) cli_die(&a, CLI_USAGE, "more than one FILE given ('%s')", argv[a.i]);
        src.file = argv[a.i++];
    }
    if (expand_all && !p->lazy) cli_die(&a, CLI_USAGE, "--expand-all needs --lazy");
    if (dump_tris && !dump) cli_die(&a, CLI_USAGE, "--dump-triangles needs --dump FILE");
    hs_hier *h = NULL;
    cli_steps_begin("build", 4u + (unsigned)expand_all + (unsigned)validate + (dump != NULL));
    hs_scene *s = cli_scene_load(&a, &src, &h);
    cli_phase("building (%s%s, %u triangles)", cb.b->name, p->lazy ? ", lazy" : "", h->ntris);
    const char *what = src.file ? src.file : src.family;
    hs_counters c;
    memset(&c, 0, sizeof c);
    double t0 = hs_now();
    hs_accel *t = cli_builder_build(&a, h, &cb, &c);
    double t1 = hs_now();
    hs_err err = {{0}};
    if (expand_all) {
        cli_phase("expanding every node");
        hs_status st = hs_accel_expand_all(t, &c, &err);
        if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
    }
    double t2 = hs_now();
    hs_kd_metrics m;
    cli_phase("metrics");
    hs_status st = hs_metrics_get(t, &m, &err);
    if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
    int valid = -1;
    char vmsg[sizeof err.msg] = "";
    if (validate) {
        cli_phase("validating");
        valid = hs_accel_validate(t, &err) == HS_OK;
        if (!valid) memcpy(vmsg, err.msg, sizeof vmsg);
    }
    if (dump) {
        cli_phase("writing %s", dump);
        st = hs_kd_dump_json(t, dump_tris, dump, &err);
        if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
    }
    cli_steps_end();
    if (json) {
        printf("{\"scene\":");
        hs_json_str(stdout, what);
        printf(",\"n\":%u,\"kd\":\"%s\",\"lazy\":%d,\"a\":%u,\"order\":\"%s\",\"samples\":%u,"
               "\"dig\":%u,\"max_depth\":%u,\"sah\":\"%s\",\"counters_compiled\":%d,"
               "\"build_s\":%.6f,\"expand_s\":%.6f,\"counters\":",
               h->ntris, cb.b->name, p->lazy, p->a,
               p->order == HS_ACCEL_ORDER_AREA ? "area" : "fifo", p->samples, p->dig,
               t->params.max_depth, p->sah.name, HS_ENABLE_COUNTERS, t1 - t0, t2 - t1);
        hs_counters_json(&c, stdout);
        printf(",\"metrics\":");
        hs_kd_metrics_json(&m, NULL, stdout);
        if (validate) printf(",\"valid\":%s", valid ? "true" : "false");
        printf("}\n");
    } else {
        printf("scene           %s (%u triangles, F_I %u)\n", what, h->ntris, h->fanout_max);
        printf("builder         %s%s", cb.b->name, p->lazy ? " (lazy)" : "");
        if (cb.b->options & HS_AOPT_A)
            printf(", a %u, order %s, dig %u", p->a,
                   p->order == HS_ACCEL_ORDER_AREA ? "area" : "fifo", p->dig);
        if (cb.b->options & HS_AOPT_SAMPLES) printf(", %u samples", p->samples);
        printf(", depth cap %u, SAH %s\n", t->params.max_depth, p->sah.name);
        printf("build time      %.3f s (%.2f M triangles/s)%s\n", t1 - t0,
               t1 > t0 ? h->ntris / (t1 - t0) / 1e6 : 0.0,
               HS_ENABLE_COUNTERS ? " with counters; use hiersah-lean for timings" : " (lean)");
        if (expand_all) printf("expand time     %.3f s\n", t2 - t1);
        if (HS_ENABLE_COUNTERS) {
            printf("counters\n");
            hs_counters_print(&c, stdout, 2);
        }
        printf("tree\n");
        hs_kd_metrics_print(&m, NULL, stdout, 2);
        if (validate) printf("validate        %s%s\n", valid ? "ok" : "FAILED: ", vmsg);
        if (dump) printf("dump            %s\n", dump);
    }
    hs_accel_free(t);
    hs_hier_free(h);
    hs_scene_free(s);
    return valid == 0 ? CLI_FAILED : CLI_OK;
}
