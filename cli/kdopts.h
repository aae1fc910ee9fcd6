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

#endif
