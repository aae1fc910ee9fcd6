/* cli/kdopts.c: k-d builder options. */
#include "kdopts.h"

#include <math.h>
#include <stdio.h>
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

hs_kd_tree *cli_kd_build(const cli_args *a, const hs_hier *h, const hs_kd_params *p,
                         hs_counters *ctr) {
    hs_kd_tree *t = NULL;
    hs_err err = {{0}};
    hs_status st = hs_kd_build(h, p, ctr, &t, &err);
    if (st != HS_OK) cli_die(a, cli_code(st), "k-d build (%s): %s", hs_kd_method_name(p->method), err.msg);
    return t;
}

void cli_res(const cli_args *a, const char *s, uint32_t *w, uint32_t *h) {
    unsigned long ww, hh;
    char x, extra;
    if (sscanf(s, "%lu%c%lu%c", &ww, &x, &hh, &extra) != 3 || (x != 'x' && x != 'X') || ww < 1 ||
        hh < 1 || ww > 32768 || hh > 32768)
        cli_die(a, CLI_USAGE, "--res: '%s' is not WxH with 1 <= W, H <= 32768", s);
    *w = (uint32_t)ww;
    *h = (uint32_t)hh;
}

const hs_view *cli_view(const cli_args *a, const hs_scene *s, const hs_hier *h, const char *name) {
    const hs_view *v = hs_scene_find_view(s, name);
    if (v) return v;
    int far = !strcmp(name, "far");
    if ((far || !strcmp(name, "near")) && !hs_aabb_is_empty(h->bounds)) {
        static hs_view made;
        hs_aabb b = h->bounds;
        double c[3] = {0.5 * ((double)b.lo.x + b.hi.x), 0.5 * ((double)b.lo.y + b.hi.y),
                       0.5 * ((double)b.lo.z + b.hi.z)};
        double d[3] = {(double)b.hi.x - b.lo.x, (double)b.hi.y - b.lo.y, (double)b.hi.z - b.lo.z};
        double diag = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (diag == 0) diag = 1;
        /* From the +x +y +z octant, slightly raised; far sees it all. */
        double dir[3] = {0.6, 0.5, 0.62}, dist = far ? 1.6 * diag : 0.4 * diag;
        memset(&made, 0, sizeof made);
        made.name = (char *)(far ? "far" : "near");
        for (int k = 0; k < 3; k++) {
            made.eye[k] = c[k] + dir[k] * dist;
            made.target[k] = c[k];
        }
        made.up[1] = 1;
        made.fov_y = 45;
        fprintf(stderr, "hiersah %s: no view '%s' in the scene; using one made from its bounds\n",
                a->verb, name);
        return &made;
    }
    char list[512] = "";
    size_t n = 0;
    for (uint32_t i = 0; i < s->nviews && n < sizeof list - 64; i++)
        n += (size_t)snprintf(list + n, sizeof list - n, "%s%s", i ? ", " : "", s->views[i].name);
    cli_die(a, CLI_USAGE, "no view named '%s' (views: %s)", name, s->nviews ? list : "none");
}
