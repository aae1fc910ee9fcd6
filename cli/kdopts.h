/* cli/kdopts.h: the builder options shared by build, trace, render, check,
 * table1 and sweep. Builders come from the registry (builders/accel.h):
 * `--kd M` takes the name of any registered k-d builder, `--bvh M` that of
 * any registered BVH builder (with or without its "bvh-" prefix), and the
 * help text lists what is registered per structure. The last of --kd /
 * --bvh wins; the builder's own defaults apply to every option not given
 * on the command line. */
#ifndef HS_CLI_KDOPTS_H
#define HS_CLI_KDOPTS_H

#include "builders/accel.h"
#include "cli.h"
#include "scenes/hier.h"

/* A verb's builder choice: the registry entry and its parameter block. */
typedef struct cli_builder {
    const hs_accel_builder *b; /* --kd M or --bvh M; default hier-scan */
    hs_accel_params p;
    unsigned set; /* HS_AOPT_* given on the command line */
} cli_builder;

/* Defaults: hier-scan with its registry defaults. */
void cli_builder_defaults(cli_builder *c);
/* Consumes a builder option if argv[i] is one (--kd, --bvh, --a, --order,
 * --samples, --dig, --max-depth, --sah, --lazy); returns 1 if it did.
 * Exits 2 on a bad value or an unknown builder. */
int cli_builder_opt(cli_args *a, cli_builder *c);
/* Builds the structure (exits 2/3 with a message on failure). */
hs_accel *cli_builder_build(const cli_args *a, const hs_hier *h, const cli_builder *c,
                            hs_counters *ctr);
/* The options' help text, with the registered builders listed. */
const char *cli_builder_help(void);
#define cli_kd_help (cli_builder_help())

/* Parses "WxH" into w, h (exits 2 on a bad value). */
void cli_res(const cli_args *a, const char *s, uint32_t *w, uint32_t *h);
/* The named view of the scene. A scene without views named "near" or "far"
 * (a glTF file with no cameras) gets them made from the bounds of h
 * (hs_view_from_bounds, scenes/views.h). Any other missing name exits 2
 * listing the views there are. The returned view lives until the next
 * call. */
const hs_view *cli_view(const cli_args *a, const hs_scene *s, const hs_hier *h, const char *name);

#endif
