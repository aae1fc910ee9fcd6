/* cli/cmd_audit.c: `hiersah audit FILE|--family F`: the input scene
 * graph's quality report and verdict (analysis/audit.h, docs/audit.md).
 * Exit 0 good, 1 bad, 2 bad input or usage, 3 internal error. */
#include <string.h>

#include "analysis/audit.h"
#include "cli.h"
#include "kdopts.h"

static void help(FILE *f) {
    fprintf(f,
            "usage: hiersah audit FILE|--family F [options] [--json] [--quiet]\n"
            "\nThe input hierarchy's quality report (docs/audit.md): its C_SAM and q\n"
            "as an F_I-ary tree (assumption 1) and as a binary tree, fanout\n"
            "histogram and the largest-fanout nodes, fanout-1 chains, depth,\n"
            "sibling overlap, degenerate and duplicate triangles, the worst\n"
            "subtrees by share of C_SAM, fanout and overlap (named and with their\n"
            "paths as the file names them), a measured build of the from-hierarchy\n"
            "builder against its soup counterpart, a verdict and what would fix it.\n"
            "Exit 0 when the verdict is good, 1 when it is bad (for CI), 2 on bad\n"
            "input.\n\n%s"
            "\naudit:\n"
            "  --kd M             from-hierarchy builder (default hier-scan); --a,\n"
            "                     --samples, --dig, --order, --max-depth, --sah as for build\n"
            "  --soup M           soup builder to compare with (default scan)\n"
            "  --build-n N        above N triangles, build over a sample of about N\n"
            "                     (default 250k): every k1-th triangle-holding node and\n"
            "                     every k2-th of its triangles, k1 k2 >= n / N; 0: no\n"
            "                     build, the verdict is the figures' prediction\n"
            "  --worst K          entries per worst list (1..%d, default 5)\n"
            "  --work-max R       largest work ratio hier/soup still good (default 0.95)\n"
            "  --dq-max D         largest q' - q_soup still good (default 0.01)\n"
            "  --quiet            no progress on stderr\n"
            "  --json             one JSON object on one line\n",
            cli_scene_help, HS_AUDIT_WORST);
}

int cmd_audit(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "audit"};
    cli_scene_src src;
    memset(&src, 0, sizeof src);
    cli_builder cb;
    cli_builder_defaults(&cb);
    hs_audit_opts o;
    hs_audit_opts_default(&o);
    int json = 0, quiet = 0;
    const char *v;
    while (a.i < argc) {
        if (cli_flag(&a, "--help") || cli_flag(&a, "-h")) {
            help(stdout);
            return 0;
        }
        if (cli_flag(&a, "--json")) {
            json = 1;
            continue;
        }
        if (cli_quiet_opt(&a, &quiet)) continue;
        if (cli_opt(&a, "--soup", &v)) {
            o.soup = hs_accel_builder_find("kd", v);
            if (!o.soup) cli_die(&a, CLI_USAGE, "--soup: unknown builder '%s'", v);
            continue;
        }
        if (cli_opt(&a, "--build-n", &v)) {
            o.build_n = cli_uint("--build-n", v, 0, HS_HIER_MAX_PRIMS);
            continue;
        }
        if (cli_opt(&a, "--worst", &v)) {
            o.worst = (unsigned)cli_uint("--worst", v, 1, HS_AUDIT_WORST);
            continue;
        }
        if (cli_opt(&a, "--work-max", &v)) {
            o.work_max = cli_double("--work-max", v, 0.01, 100);
            continue;
        }
        if (cli_opt(&a, "--dq-max", &v)) {
            o.dq_max = cli_double("--dq-max", v, 0, 1);
            continue;
        }
        if (cli_builder_opt(&a, &cb)) continue;
        if (cli_scene_opt(&a, &src)) continue;
        if (argv[a.i][0] == '-')
            cli_die(&a, CLI_USAGE, "unknown option '%s' (see --help)", argv[a.i]);
        if (src.file) cli_die(&a, CLI_USAGE, "more than one FILE given ('%s')", argv[a.i]);
        src.file = argv[a.i++];
    }
    if (!(cb.b->options & HS_AOPT_A))
        cli_die(&a, CLI_USAGE, "--kd: '%s' does not build from the hierarchy (hier, hier-scan)",
                cb.b->name);
    if (cb.p.lazy) cli_die(&a, CLI_USAGE, "--lazy: the audit's build is eager");
    o.hier = cb.b;
    o.params = cb.p;
    o.progress = !quiet;
    const char *what = src.file ? src.file : src.family;
    if (!what) cli_die(&a, CLI_USAGE, "give a FILE or --family F (see --help)");
    hs_hier *h = NULL;
    cli_steps_begin("audit", 2);
    hs_scene *s = cli_scene_load(&a, &src, &h);
    cli_steps_end();
    hs_audit *r = hs_trycalloc(1, sizeof *r);
    if (!r) cli_die(&a, CLI_INTERNAL, "out of memory");
    hs_err err = {{0}};
    hs_status st = hs_audit_run(&o, h, s, r, &err);
    if (st != HS_OK) {
        hs_hier_free(h);
        hs_scene_free(s);
        hs_free(r);
        cli_die(&a, cli_code(st), "%s: %s", what, err.msg);
    }
    if (json) {
        hs_audit_json(r, what, stdout);
        fputc('\n', stdout);
    } else {
        hs_audit_print(r, what, stdout);
    }
    int good = r->good;
    hs_free(r);
    hs_hier_free(h);
    hs_scene_free(s);
    return good ? CLI_OK : CLI_FAILED;
}
