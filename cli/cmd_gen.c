/* cli/cmd_gen.c: `hiersah gen FAMILY ... -o FILE` */
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "scenes/flatten.h"
#include "scenes/gen.h"
#include "scenes/gltf.h"
#include "scenes/outfile.h"

static int ends_with_ci(const char *s, const char *suf) {
    size_t n = strlen(s), m = strlen(suf);
    if (n < m) return 0;
    for (size_t i = 0; i < m; i++) {
        char c = s[n - m + i];
        if (c >= 'A' && c <= 'Z') c = (char)(c - 'A' + 'a');
        if (c != suf[i]) return 0;
    }
    return 1;
}
static int kind_is_stdout(const char *out) { return strcmp(out, "-") == 0; }

static void help(FILE *f) {
    fprintf(f, "usage: hiersah gen FAMILY [--n N] [--seed S] [--occluded M] [--ecef] [--frame T]\n"
               "                   [--flatten instances|triangles] -o FILE.glb|FILE.gltf|-\n"
               "                   [--json] [--quiet]\n"
               "\nGenerates a deterministic scene from (FAMILY, N, S, M) and writes it as\n"
               "glTF 2.0 (.glb binary or .gltf with an embedded buffer).\n\n"
               "  --n N          requested triangles (k, M suffixes; default per family)\n"
               "  --seed S       seed (default 1)\n"
               "  --occluded M   add M triangles sealed inside a closed box that no view\n"
               "                 sees: n grows, the visible set stays the same\n"
               "  --ecef         city: raw Earth-centred coordinates instead of local ENU\n"
               "  --frame T      anim: frame T of the animation (time T / 30 s)\n"
               "  --flatten M    write the scene graph flattened as exporters do:\n"
               "                 instances (every mesh instance directly under one root,\n"
               "                 world matrices baked in) or triangles (all world\n"
               "                 triangles in one mesh under one node); see docs/audit.md\n"
               "  -o FILE        output file (required): a name ending in .glb (binary\n"
               "                 glTF) or .gltf (JSON glTF), any case; '-' (standard\n"
               "                 output), a character device or a FIFO take any name and\n"
               "                 get .gltf unless the name ends in .glb. A regular file\n"
               "                 is replaced whole by rename; devices and FIFOs are\n"
               "                 written through (docs/threat-model.md)\n"
               "  --json         print the summary as one JSON line\n"
               "  --quiet        no progress on stderr (it is shown only when stderr is a\n"
               "                 terminal, never on stdout)\n"
               "\nfamilies:\n");
    for (const char *const *f2 = hs_gen_families(); *f2; f2++)
        fprintf(f, "  %-11s %s (default n %llu)\n", *f2, hs_gen_family_help(*f2),
                (unsigned long long)hs_gen_default_n(*f2));
}

int cmd_gen(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "gen"};
    cli_scene_src src;
    memset(&src, 0, sizeof src);
    const char *out = NULL, *v, *flatten = NULL;
    int json = 0;
    hs_flatten_mode fmode = HS_FLATTEN_INSTANCES;
    while (a.i < argc) {
        if (cli_flag(&a, "--help") || cli_flag(&a, "-h")) {
            help(stdout);
            return 0;
        }
        if (cli_opt(&a, "-o", &v) || cli_opt(&a, "--output", &v)) {
            out = v;
            continue;
        }
        if (cli_flag(&a, "--json")) {
            json = 1;
            continue;
        }
        if (cli_quiet_opt(&a, NULL)) continue;
        if (cli_opt(&a, "--flatten", &flatten)) {
            if (!hs_flatten_parse(flatten, &fmode))
                cli_die(&a, CLI_USAGE, "--flatten: '%s' is not instances or triangles", flatten);
            continue;
        }
        if (cli_scene_opt(&a, &src)) continue;
        if (argv[a.i][0] == '-')
            cli_die(&a, CLI_USAGE, "unknown option '%s' (see --help)", argv[a.i]);
        if (src.family) cli_die(&a, CLI_USAGE, "more than one FAMILY given ('%s')", argv[a.i]);
        src.family = argv[a.i++];
    }
    if (!src.family) {
        help(stderr);
        return CLI_USAGE;
    }
    if (!hs_gen_family_help(src.family))
        cli_die(&a, CLI_USAGE, "unknown family '%s' (see hiersah gen --help)", src.family);
    if (!out) cli_die(&a, CLI_USAGE, "no output file: give -o FILE.glb");
    if (src.mesh_group)
        cli_die(&a, CLI_USAGE, "--mesh-group applies when reading a scene, not to gen");
    /* The output is checked before generating: a directory, a socket, a
     * dangling link or a name that is not .glb/.gltf is refused at once. */
    {
        hs_outfile_kind kind;
        hs_err perr;
        if (hs_outfile_probe(out, &kind, &perr) != HS_OK) cli_die(&a, CLI_USAGE, "%s", perr.msg);
        if (kind == HS_OUTFILE_REGULAR && !ends_with_ci(out, ".glb") && !ends_with_ci(out, ".gltf"))
            cli_die(&a, CLI_USAGE,
                    "%s: gen writes glTF only: name the file FILE.glb (binary) or FILE.gltf "
                    "(JSON), or give '-' for standard output",
                    out);
    }
    /* With -o - the scene goes to stdout, so the summary goes to stderr. */
    FILE *info = kind_is_stdout(out) ? stderr : stdout;
    double t0 = hs_now();
    cli_steps_begin("gen", flatten ? 3 : 2);
    hs_scene *s = cli_scene_load(&a, &src, NULL);
    if (flatten) {
        cli_phase("flattening (%s)", flatten);
        hs_scene *fl = NULL;
        hs_err ferr = {{0}};
        hs_status fst = hs_scene_flatten(s, fmode, &fl, &ferr);
        hs_scene_free(s);
        if (fst != HS_OK) cli_die(&a, cli_code(fst), "%s", ferr.msg);
        s = fl;
    }
    double t1 = hs_now();
    hs_scene_stats ss;
    hs_scene_stats_get(s, &ss);
    hs_err err = {{0}};
    cli_phase("writing %s", out);
    hs_status st = hs_gltf_save(s, out, &err);
    double t2 = hs_now();
    cli_steps_end();
    if (st != HS_OK) {
        hs_scene_free(s);
        /* Output errors already start with the path. */
        if (strncmp(err.msg, out, strlen(out)) == 0) cli_die(&a, cli_code(st), "%s", err.msg);
        cli_die(&a, cli_code(st), "%s: %s", out, err.msg);
    }
    unsigned long long req = s->requested_n;
    if (json) {
        fprintf(info, "{\"family\":");
        hs_json_str(info, src.family);
        fprintf(info,
                ",\"seed\":%llu,\"requested_n\":%llu,\"n\":%llu,\"occluded\":%llu,"
                "\"meshes\":%u,\"nodes\":%u,\"instances\":%llu,\"gen_s\":%.3f,\"write_s\":%.3f,"
                "\"file\":",
                (unsigned long long)s->seed, req, (unsigned long long)ss.triangles,
                (unsigned long long)s->occluded_tris, ss.meshes, ss.nodes,
                (unsigned long long)ss.instances, t1 - t0, t2 - t1);
        hs_json_str(info, out);
        fprintf(info, ",\"flatten\":");
        if (flatten)
            hs_json_str(info, flatten);
        else
            fprintf(info, "null");
        fprintf(info, "}\n");
    } else {
        fprintf(info, "family      %s (seed %llu)\n", src.family, (unsigned long long)s->seed);
        unsigned long long want = req + (unsigned long long)s->occluded_tris;
        fprintf(info, "triangles   %llu (requested %llu%s%s)\n", (unsigned long long)ss.triangles,
                req, s->occluded_tris ? " + occluded" : "",
                ss.triangles == want ? ", exact" : ", nearest the family makes");
        if (s->occluded_tris)
            fprintf(info, "occluded    %llu triangles sealed out of view\n",
                    (unsigned long long)s->occluded_tris);
        fprintf(info, "meshes      %u, nodes %u, instances %llu, views %u\n", ss.meshes, ss.nodes,
                (unsigned long long)ss.instances, ss.views);
        fprintf(info, "time        generate %.3f s, write %.3f s\n", t1 - t0, t2 - t1);
        if (flatten) fprintf(info, "flattened   %s\n", flatten);
        fprintf(info, "wrote       %s\n", out);
    }
    hs_scene_free(s);
    return 0;
}
