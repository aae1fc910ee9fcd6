/* cli/kdopts.c: builder options over the registry (see kdopts.h). */
#include "kdopts.h"

#include <stdio.h>
#include <string.h>

#include "scenes/views.h"

#define DEFAULT_BUILDER "hier-scan"

void cli_builder_defaults(cli_builder *c) {
    c->b = hs_accel_builder_find("kd", DEFAULT_BUILDER);
    hs_accel_params_default(c->b, &c->p);
}

const char *cli_builder_help(void) {
    static char text[4096];
    if (text[0]) return text;
    char names[512];
    hs_accel_builder_names("kd", " | ", names, sizeof names);
    size_t n = (size_t)snprintf(text, sizeof text,
                                "k-d builder:\n"
                                "  --kd M             %s\n"
                                "                     (default " DEFAULT_BUILDER "):\n",
                                names);
    for (size_t i = 0; i < hs_accel_builder_count() && n < sizeof text; i++) {
        const hs_accel_builder *b = hs_accel_builder_at(i);
        if (strcmp(b->structure, "kd")) continue;
        n += (size_t)snprintf(text + n, sizeof text - n, "    %-16s %s\n", b->name, b->help);
    }
    if (n < sizeof text)
        snprintf(text + n, sizeof text - n, "%s",
                 "  --a N              hier*: refine the cut to at least N nodes (default 50)\n"
                 "  --order O          hier*: fifo (default, as in the paper) | area (best first)\n"
                 "  --samples S        scan, hier-scan: samples per axis (default 32)\n"
                 "  --dig D            hier*: when no split is found, dig on to D*(a+F_I) cut\n"
                 "                     nodes before making a leaf (default 4; 0 = off)\n"
                 "  --max-depth D      depth cap (default 8 + 1.3 log2 n)\n"
                 "  --sah SET          SAH constants: default (C_I 1, K_I 1.5, bonus 0.2) | pbrt\n"
                 "  --lazy             lazy build: nodes are built when a ray enters them\n");
    return text;
}

/* Every option but --kd. */
static int param_opt(cli_args *a, hs_accel_params *p) {
    const char *v;
    if (cli_opt(a, "--a", &v)) {
        p->a = (unsigned)cli_uint("--a", v, 2, 1u << 24);
        return 1;
    }
    if (cli_opt(a, "--order", &v)) {
        if (!strcmp(v, "fifo"))
            p->order = HS_ACCEL_ORDER_FIFO;
        else if (!strcmp(v, "area"))
            p->order = HS_ACCEL_ORDER_AREA;
        else
            cli_die(a, CLI_USAGE, "--order: '%s' is not fifo or area", v);
        return 1;
    }
    if (cli_opt(a, "--samples", &v)) {
        p->samples = (unsigned)cli_uint("--samples", v, 2, 4096);
        return 1;
    }
    if (cli_opt(a, "--dig", &v)) {
        p->dig = (unsigned)cli_uint("--dig", v, 0, 1000);
        return 1;
    }
    if (cli_opt(a, "--max-depth", &v)) {
        p->max_depth = (unsigned)cli_uint("--max-depth", v, 1, 200);
        return 1;
    }
    if (cli_opt(a, "--sah", &v)) {
        if (!hs_sah_by_name(v, &p->sah))
            cli_die(a, CLI_USAGE, "--sah: unknown set '%s' (default, pbrt)", v);
        return 1;
    }
    if (cli_flag(a, "--lazy")) {
        p->lazy = 1;
        return 1;
    }
    return 0;
}

static const hs_accel_builder *builder_arg(cli_args *a, const char *v) {
    const hs_accel_builder *b = hs_accel_builder_find("kd", v);
    if (!b) {
        char names[512];
        cli_die(a, CLI_USAGE, "--kd: unknown builder '%s' (%s)", v,
                hs_accel_builder_names("kd", ", ", names, sizeof names));
    }
    return b;
}

int cli_builder_opt(cli_args *a, cli_builder *c) {
    const char *v;
    if (cli_opt(a, "--kd", &v)) {
        c->b = builder_arg(a, v);
        return 1;
    }
    return param_opt(a, &c->p);
}

hs_accel *cli_builder_build(const cli_args *a, const hs_hier *h, const cli_builder *c,
                            hs_counters *ctr) {
    hs_accel *t = NULL;
    hs_err err = {{0}};
    hs_status st = hs_accel_build(c->b, h, &c->p, ctr, &t, &err);
    if (st != HS_OK) cli_die(a, cli_code(st), "k-d build (%s): %s", c->b->name, err.msg);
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
