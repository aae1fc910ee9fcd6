/* cli/gridopts.h: option helpers of the verbs that run grids of
 * configurations (sweep, pareto) and handle their records (merge,
 * report): comma lists of counts and of builders, the running program's
 * path, shell quoting for emitted job lines; and those verbs' entry
 * points (cli/cmd_pareto.c, cmd_merge.c, cmd_report.c).
 * Every parser exits 2 naming the option and the bad item. Lists live
 * until the program ends (allocated once per option and kept reachable
 * through cli_keep, so leak checkers do not count them). */
#ifndef HS_CLI_GRIDOPTS_H
#define HS_CLI_GRIDOPTS_H

#include <stdio.h>

#include "builders/accel.h"
#include "cli.h"

/* Records p (returned) as living until the program ends. */
void *cli_keep(void *p);
/* "4,8,16" or "4..1000:7" (7 values, geometric, ends included, rounded and
 * deduplicated) of whole numbers in [lo, hi]; *n gets the count. */
unsigned long long *cli_ulist(const cli_args *a, const char *opt, const char *s,
                              unsigned long long lo, unsigned long long hi, size_t *n);
/* The same as unsigned. */
unsigned *cli_ulist32(const cli_args *a, const char *opt, const char *s, unsigned lo, unsigned hi,
                      size_t *n);
/* "sort,hier" by registered name (any structure), or "all", "kd", "bvh"
 * (every builder of that structure, registry order). */
const hs_accel_builder **cli_builder_list(const cli_args *a, const char *opt, const char *s,
                                          size_t *n);
/* "near,far". */
const char **cli_str_list(const cli_args *a, const char *opt, const char *s, size_t *n);
/* Absolute path of the running program (/proc/self/exe), or "hiersah". */
const char *cli_self_path(void);
/* Writes s for a POSIX shell: as is when it holds only safe characters,
 * else in single quotes. */
void cli_shell_quote(FILE *f, const char *s);

/* `sweep` with a grid (cli/cmd_sweep_grid.c); argv[0] is "sweep". */
int cmd_sweep_grid(int argc, char **argv);
int cmd_pareto(int argc, char **argv);
int cmd_merge(int argc, char **argv);
int cmd_report(int argc, char **argv);

#endif
