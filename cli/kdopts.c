/* cli/kdopts.c: builder options over the registry (see kdopts.h). */
#include "kdopts.h"

#include <stdio.h>
#include <string.h>

#include "scenes/views.h"

#define DEFAULT_BUILDER "hier-scan"

void cli_builder_defaults(cli_builder *c) {
    c->b = hs_accel_builder_find("kd", DEFAULT_BUILDER);
    hs_accel_params_default(c->b, &c->p);
    c->set = 0;
}

/* Appends "  --OPT M ... " and one line per registered builder of st. */
static size_t help_structure(char *text, size_t n, size_t cap, const char *st, const char *title,
                             const char *opt, const char *dflt) {
    char names[512];
    hs_accel_builder_names(st, " | ", names, sizeof names);
    if (n < cap)
        n += (size_t)snprintf(text + n, cap - n, "%s:\n  %-18s %s\n%s", title, opt, names, dflt);
    for (size_t i = 0; i < hs_accel_builder_count() && n < cap; i++) {
        const hs_accel_builder *b = hs_accel_builder_at(i);
        if (strcmp(b->structure, st)) continue;
        n += (size_t)snprintf(text + n, cap - n, "    %-16s %s\n", b->name, b->help);
    }
    return n;
}

const char *cli_builder_help(void) {
    static char text[6144];
    if (text[0]) return text;
    size_t n = help_structure(text, 0, sizeof text, "kd", "k-d builder", "--kd M",
                              "                     (default " DEFAULT_BUILDER "):\n");
    n = help_structure(text, n, sizeof text, "bvh", "\nBVH builder (instead of --kd)", "--bvh M",
                       "                     (the bvh- prefix may be left out):\n");
    if (n < sizeof text)
        snprintf(text + n, sizeof text - n, "%s",
                 "  --a N              hier*: refine the cut to at least N nodes (default 50;\n"
                 "                     bvh-hier 16)\n"
                 "  --order O          hier*: fifo (default, as in the paper) | area (best first;\n"
                 "                     k-d only)\n"
                 "  --samples S        scan, hier-scan: samples per axis (default 32);\n"
                 "                     bvh-binned, bvh-hier: bins per axis (default 32, <= 256)\n"
                 "  --dig D            hier*: when no split is found, dig on to D*(a+F_I) cut\n"
                 "                     nodes before making a leaf (default 4; 0 = off)\n"
                 "  --max-depth D      depth cap (default k-d 8 + 1.3 log2 n, BVH 64)\n"
                 "  --sah SET          SAH constants: default (C_I 1, K_I 1.5, bonus 0.2) | pbrt\n"
                 "  --lazy             lazy build: nodes are built when a ray enters them\n"
                 "                     (every k-d builder; bvh-binned, bvh-hier)\n");
    return text;
}

/* Every option but --kd. */
static int param_opt(cli_args *a, cli_builder *c) {
    hs_accel_params *p = &c->p;
    const char *v;
    if (cli_opt(a, "--a", &v)) {
        c->set |= HS_AOPT_A;
        p->a = (unsigned)cli_uint("--a", v, 2, 1u << 24);
        return 1;
    }
    if (cli_opt(a, "--order", &v)) {
        c->set |= HS_AOPT_ORDER;
        if (!strcmp(v, "fifo"))
            p->order = HS_ACCEL_ORDER_FIFO;
        else if (!strcmp(v, "area"))
            p->order = HS_ACCEL_ORDER_AREA;
        else
            cli_die(a, CLI_USAGE, "--order: '%s' is not fifo or area", v);
        return 1;
    }
    if (cli_opt(a, "--samples", &v)) {
        c->set |= HS_AOPT_SAMPLES;
        p->samples = (unsigned)cli_uint("--samples", v, 2, 4096);
        return 1;
    }
    if (cli_opt(a, "--dig", &v)) {
        c->set |= HS_AOPT_DIG;
        p->dig = (unsigned)cli_uint("--dig", v, 0, 1000);
        return 1;
    }
    if (cli_opt(a, "--max-depth", &v)) {
        c->set |= HS_AOPT_MAX_DEPTH;
        p->max_depth = (unsigned)cli_uint("--max-depth", v, 1, 200);
        return 1;
    }
    if (cli_opt(a, "--sah", &v)) {
        c->set |= HS_AOPT_SAH;
        if (!hs_sah_by_name(v, &p->sah))
            cli_die(a, CLI_USAGE, "--sah: unknown set '%s' (default, pbrt)", v);
        return 1;
    }
    if (cli_flag(a, "--lazy")) {
        c->set |= HS_AOPT_LAZY;
        p->lazy = 1;
        return 1;
    }
    return 0;
}

static const hs_accel_builder *builder_arg(cli_args *a, const char *st, const char *opt,
                                           const char *v) {
    const hs_accel_builder *b = hs_accel_builder_find(st, v);
    if (!b && !strcmp(st, "bvh") && strncmp(v, "bvh-", 4)) {
        char full[128];
        snprintf(full, sizeof full, "bvh-%s", v);
        b = hs_accel_builder_find(st, full);
    }
    if (!b) {
        char names[512];
        cli_die(a, CLI_USAGE, "%s: unknown builder '%s' (%s)", opt, v,
                hs_accel_builder_names(st, ", ", names, sizeof names));
    }
    return b;
}

/* A builder chosen by --kd or --bvh: its own defaults, with the options
 * given before it kept (c->set). */
static void set_builder(cli_builder *c, const hs_accel_builder *b) {
    hs_accel_params was = c->p;
    c->b = b;
    hs_accel_params_default(b, &c->p);
    if (c->set & HS_AOPT_SAH) c->p.sah = was.sah;
    if (c->set & HS_AOPT_MAX_DEPTH) c->p.max_depth = was.max_depth;
    if (c->set & HS_AOPT_A) c->p.a = was.a;
    if (c->set & HS_AOPT_ORDER) c->p.order = was.order;
    if (c->set & HS_AOPT_SAMPLES) c->p.samples = was.samples;
    if (c->set & HS_AOPT_DIG) c->p.dig = was.dig;
    if (c->set & HS_AOPT_LAZY) c->p.lazy = was.lazy;
}

int cli_builder_opt(cli_args *a, cli_builder *c) {
    const char *v;
    if (cli_opt(a, "--kd", &v)) {
        set_builder(c, builder_arg(a, "kd", "--kd", v));
        return 1;
    }
    if (cli_opt(a, "--bvh", &v)) {
        set_builder(c, builder_arg(a, "bvh", "--bvh", v));
        return 1;
    }
    return param_opt(a, c);
}

hs_accel *cli_builder_build(const cli_args *a, const hs_hier *h, const cli_builder *c,
                            hs_counters *ctr) {
    hs_accel *t = NULL;
    hs_err err = {{0}};
    hs_status st = hs_accel_build(c->b, h, &c->p, ctr, &t, &err);
    if (st != HS_OK)
        cli_die(a, cli_code(st), "%s build (%s): %s", c->b->structure, c->b->name, err.msg);
    return t;
}

/* ==== views ============================================================= */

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
    static hs_view made;
    if ((far || !strcmp(name, "near")) && hs_view_from_bounds(h->bounds, far, &made)) {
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
