/* cli/kdopts.h: the k-d builder options shared by build, trace, render,
 * table1 and sweep. */
#ifndef HS_CLI_KDOPTS_H
#define HS_CLI_KDOPTS_H

#include "builders/kdtree.h"
#include "cli.h"

/* Defaults: hier-scan, hs_kd_params_default. */
void cli_kd_defaults(hs_kd_params *p);
/* Consumes a k-d option if argv[i] is one (--kd, --a, --order, --samples,
 * --dig, --max-depth, --sah, --lazy); returns 1 if it did. */
int cli_kd_opt(cli_args *a, hs_kd_params *p);
extern const char cli_kd_help[];

#include "scenes/hier.h"

/* Builds the tree (exits 2/3 with a message on failure). */
hs_kd_tree *cli_kd_build(const cli_args *a, const hs_hier *h, const hs_kd_params *p,
                         hs_counters *ctr);
/* Parses "WxH" into w, h (exits 2 on a bad value). */
void cli_res(const cli_args *a, const char *s, uint32_t *w, uint32_t *h);
/* The named view of the scene. A scene without views named "near" or "far"
 * (a glTF file with no cameras) gets them made from the bounds of h: "far"
 * sees the whole scene from outside, "near" from a quarter of the distance.
 * Any other missing name exits 2 listing the views there are. The returned
 * view lives until the next call. */
const hs_view *cli_view(const cli_args *a, const hs_scene *s, const hs_hier *h, const char *name);
#endif
