/* cli/cmd_anim.c: `hiersah anim [FAMILY] --frames K --bvh M`: a structure
 * kept over the frames of an animated family three ways, rebuilt from
 * scratch, refitted, and rebuilt from the previous frame's structure
 * (temporal), side by side (analysis/anim.h); table, summary, JSON lines
 * and plots. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/anim.h"
#include "cli.h"
#include "kdopts.h"
#include "scenes/gen.h"

static void help(FILE *f) {
    fprintf(f, "usage: hiersah anim [FAMILY] [--n N] [--seed S] [--frames K] [--bvh M]\n"
               "                    [--refit M|none] [--temporal M|none] [--a A]\n"
               "                    [--view V] [--res WxH] [--plot FILE.svg] [--json] [--quiet]\n"
               "\nBuilds a structure for every frame of an animated family (default anim:\n"
               "`hiersah gen --help`) three ways and measures each frame: counted build\n"
               "work (exact), build time (this counting build), C_SAM and q, and the ray\n"
               "cost (nodes visited + triangles tested per ray) on a view:\n"
               "  scratch   --bvh M from the frame's own hierarchy (default bvh-binned)\n"
               "  refit     the previous frame's structure with its boxes refitted\n"
               "            (--refit M, default bvh-refit)\n"
               "  temporal  built with the previous frame's structure, refitted, as the\n"
               "            input hierarchy (--temporal M, default bvh-temporal; paper\n"
               "            section 9)\n"
               "Frame 0 of every mode is the scratch build. The summary gives, over frames\n"
               "1..K-1, scratch work / mode work and mode C_SAM / scratch C_SAM.\n\n"
               "  FAMILY             scene family (default anim)\n"
               "  --n N              triangles (default 100k)\n"
               "  --seed S           generator seed (default 1)\n"
               "  --frames K         frames (default 100)\n"
               "  --bvh M            the scratch builder (any registered builder)\n"
               "  --refit M|none     the refit builder, or none to leave the mode out\n"
               "  --temporal M|none  the temporal builder, or none\n"
               "  --a A              the temporal builder's cut size (default: its own)\n"
               "  --view V           view for the ray cost (default near)\n"
               "  --res WxH          its image size (default 256x192)\n"
               "  --plot FILE        write work and C_SAM per frame (FILE and FILE-csam,\n"
               "                     .svg or .png; needs gnuplot)\n"
               "  --json             one JSON object per frame and mode instead of the table\n"
               "  --quiet            no progress on stderr\n");
}

/* A builder by name, or NULL for "none"; exits 2 for an unknown one. */
static const hs_accel_builder *builder_arg(cli_args *a, const char *opt, const char *v, int prev) {
    if (!strcmp(v, "none")) return NULL;
    const hs_accel_builder *b = hs_accel_builder_find(NULL, v);
    if (!b) {
        char names[512];
        cli_die(a, CLI_USAGE, "%s: no builder '%s' (registered: %s)", opt, v,
                hs_accel_builder_names(NULL, ", ", names, sizeof names));
    }
    if (prev && !(b->options & HS_AOPT_PREV))
        cli_die(a, CLI_USAGE, "%s: %s does not build from the previous frame", opt, v);
    return b;
}

int cmd_anim(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "anim"};
    hs_anim_params p;
    memset(&p, 0, sizeof p);
    p.family = "anim";
    p.n = 100000;
    p.frames = 100;
    p.view = "near";
    p.w = 256;
    p.h = 192;
    const char *defaults[HS_ANIM_MODES] = {"bvh-binned", "bvh-refit", "bvh-temporal"};
    const char *given[HS_ANIM_MODES] = {NULL, NULL, NULL};
    const char *plot = NULL, *v, *family = NULL;
    int json = 0, quiet = 0;
    unsigned a_cut = 0;
    while (a.i < argc) {
        if (cli_flag(&a, "--help") || cli_flag(&a, "-h")) {
            help(stdout);
            return CLI_OK;
        }
        if (cli_flag(&a, "--json")) {
            json = 1;
            continue;
        }
        if (cli_quiet_opt(&a, &quiet)) continue;
        if (cli_opt(&a, "--n", &v)) {
            p.n = cli_uint("--n", v, 1, HS_GEN_MAX_N);
            continue;
        }
        if (cli_opt(&a, "--seed", &v)) {
            p.seed = cli_uint("--seed", v, 0, UINT64_MAX);
            continue;
        }
        if (cli_opt(&a, "--frames", &v)) {
            p.frames = (uint32_t)cli_uint("--frames", v, 1, 1u << 20);
            continue;
        }
        if (cli_opt(&a, "--bvh", &given[HS_ANIM_SCRATCH])) continue;
        if (cli_opt(&a, "--refit", &given[HS_ANIM_REFIT])) continue;
        if (cli_opt(&a, "--temporal", &given[HS_ANIM_TEMPORAL])) continue;
        if (cli_opt(&a, "--a", &v)) {
            a_cut = (unsigned)cli_uint("--a", v, 2, 1u << 20);
            continue;
        }
        if (cli_opt(&a, "--view", &p.view)) continue;
        if (cli_opt(&a, "--res", &v)) {
            cli_res(&a, v, &p.w, &p.h);
            continue;
        }
        if (cli_opt(&a, "--plot", &plot)) continue;
        if (argv[a.i][0] == '-')
            cli_die(&a, CLI_USAGE, "unknown option '%s' (see anim --help)", argv[a.i]);
        if (family) cli_die(&a, CLI_USAGE, "more than one FAMILY given ('%s')", argv[a.i]);
        family = argv[a.i++];
    }
    if (family) p.family = family;
    if (!hs_gen_family_help(p.family))
        cli_die(&a, CLI_USAGE, "unknown family '%s' (see hiersah gen --help)", p.family);
    for (int m = 0; m < HS_ANIM_MODES; m++) {
        const char *name = given[m] ? given[m] : defaults[m];
        if (!given[m] && !hs_accel_builder_find(NULL, name)) {
            if (m == HS_ANIM_SCRATCH)
                cli_die(&a, CLI_USAGE, "--bvh: the default %s is not registered; give --bvh M",
                        name);
            fprintf(stderr, "hiersah anim: %s is not registered: mode %s left out\n", name,
                    hs_anim_mode_names[m]);
            continue;
        }
        p.b[m] = builder_arg(&a,
                             m == HS_ANIM_SCRATCH ? "--bvh" : (m == 1 ? "--refit" : "--temporal"),
                             name, m != HS_ANIM_SCRATCH);
        if (p.b[m]) hs_accel_params_default(p.b[m], &p.p[m]);
    }
    if (a_cut) {
        if (!p.b[HS_ANIM_TEMPORAL]) cli_die(&a, CLI_USAGE, "--a: no temporal mode to give it to");
        p.p[HS_ANIM_TEMPORAL].a = a_cut;
    }
    if (!p.b[0] && !p.b[1] && !p.b[2]) cli_die(&a, CLI_USAGE, "no mode left to run");
    uint64_t mn = hs_gen_min_n(p.family);
    if (p.n < mn)
        cli_die(&a, CLI_USAGE, "--n %llu: %s needs at least %llu triangles",
                (unsigned long long)p.n, p.family, (unsigned long long)mn);
    p.progress = !quiet;
    hs_anim r;
    hs_err err = {{0}};
    hs_status st = hs_anim_run(&p, &r, &err);
    if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
    if (json) {
        hs_anim_json(&r, &p, stdout);
    } else {
        printf("anim: %s, %u triangles, %u frames, ray cost on view %s at %ux%u\n", p.family,
               r.ntris, r.frames, p.view, p.w, p.h);
        printf("%6s  %-9s %-13s %12s %9s %10s %8s %9s\n", "frame", "mode", "builder", "work",
               "build s", "C_SAM", "q", "cost/ray");
        for (size_t i = 0; i < r.nrows; i++) {
            const hs_anim_row *x = &r.rows[i];
            printf("%6u  %-9s %-13s %12llu %9.4f %10.4f %8.4f %9.2f\n", x->frame,
                   hs_anim_mode_names[x->mode], x->builder, (unsigned long long)x->work, x->build_s,
                   x->c_sam, x->q, x->cost_per_ray);
        }
        if (p.b[HS_ANIM_SCRATCH] && r.frames > 1) {
            printf("\nover frames 1..%u, against scratch (%s):\n", r.frames - 1,
                   p.b[HS_ANIM_SCRATCH]->name);
            for (int m = HS_ANIM_REFIT; m < HS_ANIM_MODES; m++) {
                if (!p.b[m]) continue;
                hs_anim_summary s;
                hs_anim_summarise(&r, m, &s);
                printf("  %-9s %-13s work %.2fx less (least %.2fx); C_SAM %.4f of scratch "
                       "(worst %.4f); ray cost %.4f (worst %.4f)\n",
                       hs_anim_mode_names[m], p.b[m]->name, s.work_ratio_mean, s.work_ratio_min,
                       s.csam_ratio_mean, s.csam_ratio_max, s.cost_ratio_mean, s.cost_ratio_max);
            }
        }
    }
    fflush(stdout);
    if (plot) {
        st = hs_anim_plot(&r, plot, &err);
        if (st != HS_OK) {
            hs_anim_free(&r);
            cli_die(&a, cli_code(st), "%s", err.msg);
        }
        if (!json) printf("wrote %s (work) and its -csam companion (C_SAM)\n", plot);
    }
    hs_anim_free(&r);
    return CLI_OK;
}
