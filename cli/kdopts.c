/* cli/kdopts.c: k-d builder options. */
#include "kdopts.h"

#include <string.h>

void cli_kd_defaults(hs_kd_params *p) { hs_kd_params_default(p, HS_KD_HIER_SCAN); }

const char cli_kd_help[] =
    "k-d builder:\n"
    "  --kd M             sort | sort-clip | scan | hier | hier-scan (default hier-scan)\n"
    "  --a N              hier*: refine the cut to at least N nodes (default 50)\n"
    "  --order O          hier*: fifo (default, as in the paper) | area (best first)\n"
    "  --samples S        scan, hier-scan: samples per axis (default 32)\n"
    "  --dig D            hier*: when no split is found, dig on to D*(a+F_I) cut\n"
    "                     nodes before making a leaf (default 4; 0 = off)\n"
    "  --max-depth D      depth cap (default 8 + 1.3 log2 n)\n"
    "  --sah SET          SAH constants: default (C_I 1, K_I 1.5, bonus 0.2) | pbrt\n"
    "  --lazy             lazy build: nodes are built when a ray enters them\n";

int cli_kd_opt(cli_args *a, hs_kd_params *p) {
    const char *v;
    if (cli_opt(a, "--kd", &v)) {
        hs_kd_method m;
        if (!hs_kd_method_parse(v, &m))
            cli_die(a, CLI_USAGE, "--kd: unknown builder '%s' (sort, sort-clip, scan, hier, hier-scan)", v);
        p->method = m;
        return 1;
    }
    if (cli_opt(a, "--a", &v)) { p->a = (unsigned)cli_uint("--a", v, 2, 1u << 24); return 1; }
    if (cli_opt(a, "--order", &v)) {
        if (!strcmp(v, "fifo")) p->order = HS_REFINE_FIFO;
        else if (!strcmp(v, "area")) p->order = HS_REFINE_AREA;
        else cli_die(a, CLI_USAGE, "--order: '%s' is not fifo or area", v);
        return 1;
    }
    if (cli_opt(a, "--samples", &v)) { p->scan_samples = (unsigned)cli_uint("--samples", v, 2, 4096); return 1; }
    if (cli_opt(a, "--dig", &v)) { p->dig = (unsigned)cli_uint("--dig", v, 0, 1000); return 1; }
    if (cli_opt(a, "--max-depth", &v)) { p->max_depth = (unsigned)cli_uint("--max-depth", v, 1, 200); return 1; }
    if (cli_opt(a, "--sah", &v)) {
        if (!hs_sah_by_name(v, &p->sah)) cli_die(a, CLI_USAGE, "--sah: unknown set '%s' (default, pbrt)", v);
        return 1;
    }
    if (cli_flag(a, "--lazy")) { p->lazy = 1; return 1; }
    return 0;
}
