/* cli/cli.h: shared pieces of the `hiersah` verbs: argument parsing, scene
 * input (a glTF file or a generated family), exit codes, output helpers.
 *
 * Exit codes: 0 success; 1 a checked claim failed; 2 bad input or usage
 * (malformed file, unknown option); 3 out of memory or internal error.
 * Results go to stdout (tables, or JSON lines with --json); diagnostics and
 * progress to stderr. */
#ifndef HS_CLI_H
#define HS_CLI_H

#include <stdio.h>

#include "analysis/json_out.h"
#include "scenes/hier.h"
#include "scenes/scene.h"

enum { CLI_OK = 0, CLI_FAILED = 1, CLI_USAGE = 2, CLI_INTERNAL = 3 };

/* Argument cursor over a verb's argv (argv[0] is the verb). */
typedef struct cli_args {
    int argc, i;
    char **argv;
    const char *verb;
} cli_args;

/* If argv[i] is the option `name` ("--n"), consumes it and its value
 * ("--n 5" or "--n=5") into *val and returns 1; a missing value prints an
 * error and exits 2. */
int cli_opt(cli_args *a, const char *name, const char **val);
/* If argv[i] is the flag `name`, consumes it and returns 1. */
int cli_flag(cli_args *a, const char *name);
/* Parses a whole number in [lo, hi] (accepts 1e6, 10k, 2M) or exits 2. */
unsigned long long cli_uint(const char *opt, const char *s, unsigned long long lo,
                            unsigned long long hi);
double cli_double(const char *opt, const char *s, double lo, double hi);
/* Prints "hiersah VERB: message" to stderr and exits with code. */
void cli_die(const cli_args *a, int code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4), noreturn))
#endif
    ;
/* Exit code for an hs_status. */
int cli_code(int status);

/* Progress (scenes/progress.h): a verb's meter draws on stderr only when
 * stderr is a terminal. cli_quiet_opt consumes --quiet if argv[i] is it,
 * sets *quiet (may be NULL) and silences every meter of the process (the
 * modules' ones too); returns 1 if it did. cli_quiet_help is the line for
 * a verb's --help. */
int cli_quiet_opt(cli_args *a, int *quiet);
extern const char cli_quiet_help[];
/* The verb's step meter over `steps` phases ("what: 2/4 building, 3s
 * elapsed"). cli_scene_load counts as 1 step without a hierarchy, 2 with
 * one (loading or generating; hierarchy). cli_phase starts the next
 * phase (the name is copied); cli_steps_end clears the line. Both are
 * no-ops when no meter was begun. */
void cli_steps_begin(const char *what, unsigned steps);
void cli_phase(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;
void cli_steps_end(void);
/* Adds k steps to the meter's total (steps known only after loading). */
void cli_steps_more(unsigned k);
/* Clears the meter's line before results are printed mid-run. */
void cli_steps_clear(void);

/* Where a verb's scene comes from: a file, or --family with gen options. */
typedef struct cli_scene_src {
    const char *file;
    const char *family;
    unsigned long long n, seed, occluded;
    int ecef;
    unsigned frame; /* --frame (anim family) */
    unsigned mesh_group;
    int allow_uri_outside;                        /* --allow-uri-outside */
    unsigned long long max_memory, max_instances; /* 0: the loader's default */
} cli_scene_src;

/* Consumes a scene-source option if argv[i] is one (--family, --n, --seed,
 * --occluded, --ecef, --frame, --mesh-group, --allow-uri-outside, --max-memory,
 * --max-instances); returns 1 if it did. */
int cli_scene_opt(cli_args *a, cli_scene_src *src);
/* Loads or generates the scene (exits 2 with "FILE: problem" on bad
 * input), and builds its hierarchy if h is non-NULL. */
hs_scene *cli_scene_load(const cli_args *a, const cli_scene_src *src, hs_hier **h);
/* Help text for the scene-source options, for verbs' --help. */
extern const char cli_scene_help[];

/* Verbs. Each gets argv starting at the verb name. */
int cmd_gen(int argc, char **argv);
int cmd_info(int argc, char **argv);
int cmd_build(int argc, char **argv);
int cmd_trace(int argc, char **argv);
int cmd_render(int argc, char **argv);
int cmd_table1(int argc, char **argv);
int cmd_sweep(int argc, char **argv);
int cmd_check(int argc, char **argv);
int cmd_anim(int argc, char **argv);
int cmd_audit(int argc, char **argv);
int cmd_bench(int argc, char **argv); /* cli/cmd_bench.c */
int cmd_robust(int argc, char **argv);
/* `check linear`, `lazy`, `assumptions`, `quality`, `all` (cli/cmd_claims.c); argv[0] is "check",
 * argv[1] the claim. */
int cmd_check_claim(int argc, char **argv);
/* cli/cmd_check_hits.c: `check hits`. */
int cmd_check_hits(int argc, char **argv);

#endif
