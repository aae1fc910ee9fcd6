/* cli/cmd_check.c: `hiersah check kd FILE|--family F [--kd M] [--lazy]
 * [--rays M] [--seed S] [--json]`: exact (CGAL) checks of a k-d tree
 * (proofs_check/kd_exact.h): leaf contents against exact triangle/voxel
 * intersection, and first hits against the exact ray oracle.
 * `check linear`, `check lazy` (complexity claims), `check assumptions`,
 * `check quality` (Observation 1), `check cut` and `check all` are in
 * cli/cmd_claims.c. */
#include <string.h>

#include "kdopts.h"
#include "proofs_check/kd_exact.h"

int cmd_check(int argc, char **argv);

static void help(FILE *f) {
    fprintf(f,
            "usage: hiersah check kd FILE|--family F [--kd M] [options] [--lazy]\n"
            "                        [--rays M] [--seed S] [--view V] [--json] [--quiet]\n"
            "       hiersah check linear [options]  Observation 2: from-hierarchy build\n"
            "                                       work is O(n) (check linear --help)\n"
            "       hiersah check lazy [options]    Observation 3: lazy from-hierarchy\n"
            "                                       build work is O(v + log n)\n"
            "                                       (check lazy --help)\n"
            "       hiersah check assumptions [...] assumptions 1 and 2 of Observation 1\n"
            "       hiersah check quality [...]     Observation 1: q' <= Q (exit 3 when\n"
            "                                       the assumptions do not hold)\n"
            "       hiersah check cut [...]         the cut: x < a + F_I and no read\n"
            "                                       below it, from a build record\n"
            "       hiersah check hits [...]        per-pixel hit files (trace --hits-out,\n"
            "                                       other renderers) against the exact\n"
            "                                       oracle (check hits --help)\n"
            "       hiersah check all [...]         every check, one verdict table\n"
            "\ncheck kd:"
            "\nBuilds a k-d tree and checks two claims exactly (CGAL, exact rational\n"
            "arithmetic on the float input):\n"
            "  1. every leaf references exactly the primitives meeting its voxel:\n"
            "     each reference meets the leaf's closed voxel (the triangle for a\n"
            "     clipped sort-clip tree, its bounds for the others, which reference\n"
            "     by bounds; triangles that then miss are counted as loose), and\n"
            "     each triangle meeting a leaf voxel's interior is referenced there\n"
            "     (one dimension down for triangles lying in a split plane);\n"
            "  2. first hits equal the exact oracle: on M sampled rays the\n"
            "     traversal's hit is the exact nearest triangle (or one tied with\n"
            "     it) and its t is within the stated tolerance. Near ties and hits\n"
            "     within the tolerance of a triangle's edge are reported as\n"
            "     excused, not as failures.\n"
            "A --lazy tree first traces the near view (--res) so that there is a\n"
            "built part; the ray check expands it further, and claim 1 is checked\n"
            "on everything built.\n"
            "Exit status: 0 both claims hold, 1 a claim fails, 2 bad input, 3 error.\n\n%s\n%s"
            "check:\n"
            "  --rays M           rays for claim 2 (default 1000; 0 skips claim 2)\n"
            "  --seed S           generator seed, and the ray sample's seed (default 1)\n"
            "  --ray-seed S       the ray sample's seed only\n"
            "  --view V           rays through random pixels of view V instead of the\n"
            "                     random mix (scene-to-triangle, axis-parallel, in-plane)\n"
            "  --res WxH          lazy: image traced before the checks (default 320x240);\n"
            "                     --view: the image whose pixels are sampled (640x480)\n"
            "  --max-excused F    claim 2 fails when more than fraction F of the rays\n"
            "                     are excused (near ties, boundary hits): unjudged\n"
            "                     rays are not evidence (default 0.5; 1 = no limit)\n"
            "  --eps E            position tolerance relative to the ray's local scale\n"
            "                     (default 2^-18 = 3.8e-6; float rounding is ~2^-22)\n"
            "  --clipped          hold every tree to the clipped soundness rule\n"
            "  --strict           clipped trees: a triangle missing its voxel by the\n"
            "                     builder's outward rounding (<= 2 ulps) is a violation\n"
            "  --threads T        threads for claim 1 (default: one per processor)\n"
            "  --json             one JSON object on one line\n%s",
            cli_scene_help, cli_kd_help, cli_quiet_help);
}

/* Long (about 120 lines) on purpose: options, build, the two claims in
 * their required order (rays before leaves on a lazy tree) and the report,
 * which prints options and figures of every stage, as one flow. */
int cmd_check(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "check"};
    if (argc >= 2 && (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h"))) {
        help(stdout);
        return CLI_OK;
    }
    if (argc < 2 || argv[1][0] == '-')
        cli_die(
            &a, CLI_USAGE,
            "which check? (kd, hits, linear, lazy, assumptions, quality, cut, all; see --help)");
    if (!strcmp(argv[1], "linear") || !strcmp(argv[1], "lazy") || !strcmp(argv[1], "assumptions") ||
        !strcmp(argv[1], "quality") || !strcmp(argv[1], "cut") || !strcmp(argv[1], "all"))
        return cmd_check_claim(argc, argv);
    if (!strcmp(argv[1], "hits")) return cmd_check_hits(argc, argv);
    if (strcmp(argv[1], "kd") != 0)
        cli_die(&a, CLI_USAGE,
                "unknown check '%s' (kd, hits, linear, lazy, assumptions, quality, cut, all; see "
                "--help)",
                argv[1]);
    a.i = 2;
    cli_scene_src src;
    memset(&src, 0, sizeof src);
    cli_builder cb;
    cli_builder_defaults(&cb);
    const hs_accel_params *p = &cb.p;
    const char *view_name = NULL, *v;
    unsigned long long rays = 1000, ray_seed = 0;
    int have_ray_seed = 0, json = 0, force_clipped = 0, have_res = 0, strict = 0;
    unsigned threads = 0;
    double eps = 0x1p-18, max_excused = HS_KD_MAX_EXCUSED_DEFAULT;
    uint32_t w = 0, hh = 0;
    while (a.i < argc) {
        if (cli_flag(&a, "--help") || cli_flag(&a, "-h")) {
            help(stdout);
            return CLI_OK;
        }
        if (cli_flag(&a, "--json")) {
            json = 1;
            continue;
        }
        if (cli_quiet_opt(&a, NULL)) continue;
        if (cli_flag(&a, "--clipped")) {
            force_clipped = 1;
            continue;
        }
        if (cli_flag(&a, "--strict")) {
            strict = 1;
            continue;
        }
        if (cli_opt(&a, "--rays", &v)) {
            rays = cli_uint("--rays", v, 0, 1ull << 32);
            continue;
        }
        if (cli_opt(&a, "--ray-seed", &v)) {
            ray_seed = cli_uint("--ray-seed", v, 0, UINT64_MAX);
            have_ray_seed = 1;
            continue;
        }
        if (cli_opt(&a, "--view", &view_name)) continue;
        if (cli_opt(&a, "--res", &v)) {
            cli_res(&a, v, &w, &hh);
            have_res = 1;
            continue;
        }
        if (cli_opt(&a, "--max-excused", &v)) {
            max_excused = cli_double("--max-excused", v, 0, 1);
            continue;
        }
        if (cli_opt(&a, "--eps", &v)) {
            eps = cli_double("--eps", v, 1e-15, 0.5);
            continue;
        }
        if (cli_opt(&a, "--threads", &v)) {
            threads = (unsigned)cli_uint("--threads", v, 0, 64);
            continue;
        }
        if (cli_scene_opt(&a, &src) || cli_builder_opt(&a, &cb)) continue;
        if (argv[a.i][0] == '-')
            cli_die(&a, CLI_USAGE, "unknown option '%s' (see --help)", argv[a.i]);
        if (src.file) cli_die(&a, CLI_USAGE, "more than one FILE given ('%s')", argv[a.i]);
        src.file = argv[a.i++];
    }
    if (!have_ray_seed) ray_seed = src.seed ? src.seed : 1;
    hs_hier *h = NULL;
    cli_steps_begin("check kd", 4u + (p->lazy != 0) + (rays != 0));
    hs_scene *s = cli_scene_load(&a, &src, &h);
    const char *what = src.file ? src.file : src.family;
    const hs_view *view = view_name ? cli_view(&a, s, h, view_name) : NULL;
    hs_view view_copy;
    if (view) view_copy = *view; /* cli_view's made views live until its next call */
    hs_err err = {{0}};
    double t0 = hs_now();
    cli_phase("building (%s%s)", cb.b->name, p->lazy ? ", lazy" : "");
    hs_accel *t = cli_builder_build(&a, h, &cb, NULL);
    double t_build = hs_now() - t0;
    uint64_t pre_nodes = 0;
    uint32_t lw = have_res ? w : 320, lh = have_res ? hh : 240;
    if (p->lazy) {
        const hs_view *nv = cli_view(&a, s, h, "near");
        hs_trace_stats ts;
        cli_phase("tracing the near view (%ux%u)", lw, lh);
        hs_status st = hs_view_trace(t, nv, lw, lh, 0, NULL, NULL, NULL, &ts, &err);
        if (st != HS_OK) cli_die(&a, cli_code(st), "tracing the near view: %s", err.msg);
        hs_accel_stats as;
        hs_accel_stats_get(t, &as);
        pre_nodes = as.nodes;
    }
    /* Claim 2 first: on a lazy tree it builds more, and claim 1 then checks
     * all of it. */
    hs_kd_rays_report rr;
    memset(&rr, 0, sizeof rr);
    if (rays) {
        hs_kd_rays_opts ro;
        memset(&ro, 0, sizeof ro);
        ro.view = view ? &view_copy : NULL;
        ro.width = have_res ? w : 0;
        ro.height = have_res ? hh : 0;
        ro.rays = rays;
        ro.seed = ray_seed;
        ro.eps = eps;
        cli_phase("%llu rays against the exact oracle", (unsigned long long)rays);
        hs_status st = hs_proof_kd_rays(t, &ro, &rr, &err);
        if (st != HS_OK) cli_die(&a, cli_code(st), "ray check: %s", err.msg);
    }
    hs_kd_exact_opts xo = {force_clipped ? 1 : -1, threads, 0, strict};
    hs_kd_exact_report xr;
    cli_phase("exact leaf contents");
    hs_status st = hs_proof_kd_exact(t, &xo, &xr, &err);
    if (st != HS_OK) cli_die(&a, cli_code(st), "exact leaf check: %s", err.msg);
    cli_steps_end();
    /* Excused rays (near ties, boundary hits) are not judged: above the
     * limit the ray claim is not shown. */
    uint64_t excused = rays ? rr.count[HS_KDR_NEAR_TIE] + rr.count[HS_KDR_BOUNDARY] : 0;
    double excused_frac = rays && rr.rays ? (double)excused / (double)rr.rays : 0.0;
    int excused_ok = excused_frac <= max_excused;
    int holds = xr.holds && (!rays || (rr.holds && excused_ok));
    hs_accel_stats fin;
    hs_accel_stats_get(t, &fin);
    if (json) {
        printf("{\"check\":\"kd\",\"scene\":");
        hs_json_str(stdout, what);
        printf(",\"n\":%u,\"kd\":\"%s\",\"lazy\":%d,\"a\":%u,\"samples\":%u,\"max_depth\":%u,"
               "\"sah\":\"%s\",\"build_s\":%.6f,\"nodes_before_rays\":%llu,\"nodes\":%llu,"
               "\"excused\":%llu,\"excused_fraction\":%.6f,\"max_excused\":%.6f,"
               "\"holds\":%s,\"leaves\":",
               h->ntris, cb.b->name, p->lazy, p->a, p->samples, t->params.max_depth, p->sah.name,
               t_build, (unsigned long long)pre_nodes, (unsigned long long)fin.nodes,
               (unsigned long long)excused, excused_frac, max_excused, holds ? "true" : "false");
        hs_proof_kd_exact_json(&xr, stdout);
        printf(",\"rays\":");
        if (rays)
            hs_proof_kd_rays_json(&rr, stdout);
        else
            printf("null");
        printf("}\n");
    } else {
        printf("scene           %s (%u triangles, F_I %u)\n", what, h->ntris, h->fanout_max);
        printf("builder         %s%s, depth cap %u, SAH %s; built in %.3f s\n", cb.b->name,
               p->lazy ? " (lazy)" : "", t->params.max_depth, p->sah.name, t_build);
        if (p->lazy)
            printf("lazy            near view traced at %ux%u: %llu nodes built; %llu after the "
                   "ray check\n",
                   lw, lh, (unsigned long long)pre_nodes, (unsigned long long)fin.nodes);
        printf("\n");
        hs_proof_kd_exact_print(&xr, stdout);
        printf("\n");
        if (rays) {
            hs_proof_kd_rays_print(&rr, stdout);
            printf("excused         %llu of %llu rays (%.1f%%; limit %.1f%%, --max-excused): %s\n",
                   (unsigned long long)excused, (unsigned long long)rr.rays, 100 * excused_frac,
                   100 * max_excused, excused_ok ? "within" : "OVER: the ray claim is not shown");
        } else
            printf("claim           first hits equal the exact oracle: skipped (--rays 0)\n");
        printf("\nresult          %s\n", holds ? "both claims hold" : "a claim FAILS");
    }
    hs_accel_free(t);
    hs_hier_free(h);
    hs_scene_free(s);
    return holds ? CLI_OK : CLI_FAILED;
}
