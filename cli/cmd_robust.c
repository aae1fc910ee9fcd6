/* cli/cmd_robust.c: `hiersah robust`, the hard-case suite
 * (proofs_check/robust.h). */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "proofs_check/robust.h"

static void help(FILE *f) {
    fprintf(f, "usage: hiersah robust [--builders a,b] [--cases c,d] [--rays N] [--scale S]\n"
               "                      [--seed S] [--json] [--quiet]\n"
               "\n"
               "Traces numerically and structurally hard scenes with every registered\n"
               "builder and judges each ray against the exact (CGAL) oracle. Cases:\n"
               "  sliver, zero-area           slivers 1e-5 x 50; collinear, coincident and\n"
               "                              near-collinear triangles (zero area: never hit)\n"
               "  offset-1e7                  closed 1 cm - 10 m boxes at 1e3 - 1e7 m\n"
               "  far-1e13, far-1e20, far-1e30  closed boxes of 1e-3 of the offset\n"
               "  span-3e38                   boxes near x = -3.3e38 and +3e38\n"
               "  city-enu, city-ecef         the city in east-north-up and Earth-centred m\n"
               "  city-ecef~enu               the same rays in both: exact first primitives\n"
               "                              that differ (float snapping at 5.5e6 m)\n"
               "  planar                      500 overlapping triangles in z = 0\n"
               "  duplicates                  10^4 coincident copies of one triangle\n"
               "  huge                        one huge triangle over 10^6 small ones\n"
               "  chain                       the chain family\n"
               "  closed                      a closed cube: rays at its vertices and edges,\n"
               "                              axis rays with +-0.0 components (must hit)\n"
               "Every case also gets random rays (--rays per builder) and, for k-d trees,\n"
               "rays from origins exactly on split planes (half lying in the plane).\n"
               "\n"
               "  --builders a,b  builders to run (default: every registered one)\n"
               "  --cases c,d     cases to run (default: all)\n"
               "  --rays N        random rays per case and builder (default 500)\n"
               "  --scale S       multiply every case's n by S in (0, 1] (default 1)\n"
               "  --seed S        ray and scene seed (default 1)\n"
               "  --json          one JSON object per row\n"
               "  --quiet         no progress on stderr (shown only when stderr is a terminal)\n"
               "\n"
               "Columns: miss = false misses (float misses, the exact ray hits), fhit =\n"
               "false hits (float primitive not hit, or not the first exact hit), terr =\n"
               "hit distances outside the tolerance, excused = near ties and boundary hits\n"
               "(check kd), dt/tol and dt/t = the largest hit-distance error against the\n"
               "exact t, depth = deepest node / depth cap (* reached), maxleaf = largest\n"
               "leaf, nod/n and ref/n = nodes and references per primitive.\n"
               "Exit status: 0 no false miss, false hit or t error; 1 some; 2 bad input;\n"
               "3 internal error.\n");
}

int cmd_robust(int argc, char **argv) {
    cli_args a = {argc, 1, argv, "robust"};
    hs_robust_opts o;
    memset(&o, 0, sizeof o);
    o.seed = 1;
    o.rays = 500;
    o.scale = 1;
    const char *v;
    while (a.i < argc) {
        if (cli_flag(&a, "--help") || cli_flag(&a, "-h")) {
            help(stdout);
            return CLI_OK;
        }
        if (cli_flag(&a, "--json")) {
            o.json = 1;
        } else if (cli_quiet_opt(&a, NULL)) {
        } else if (cli_opt(&a, "--builders", &v)) {
            o.builders = v;
        } else if (cli_opt(&a, "--cases", &v)) {
            o.cases = v;
        } else if (cli_opt(&a, "--rays", &v)) {
            o.rays = cli_uint("--rays", v, 1, 10000000);
        } else if (cli_opt(&a, "--scale", &v)) {
            o.scale = cli_double("--scale", v, 1e-6, 1);
        } else if (cli_opt(&a, "--seed", &v)) {
            o.seed = cli_uint("--seed", v, 0, ~0ull);
        } else {
            cli_die(&a, CLI_USAGE, "unknown argument '%s' (see --help)", argv[a.i]);
        }
    }
    hs_robust_summary sum;
    hs_err err = {{0}};
    hs_status st = hs_robust_run(&o, stdout, &sum, &err);
    if (st != HS_OK) cli_die(&a, cli_code(st), "%s", err.msg);
    if (!o.json)
        printf("result          %llu rows, %llu failing: %llu false misses, %llu false hits, "
               "%llu t errors\n",
               (unsigned long long)sum.rows, (unsigned long long)sum.failed_rows,
               (unsigned long long)sum.false_miss, (unsigned long long)sum.false_hit,
               (unsigned long long)sum.t_errors);
    return sum.failed_rows ? CLI_FAILED : CLI_OK;
}
