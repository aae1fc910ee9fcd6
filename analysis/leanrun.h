/* analysis/leanrun.h: timings from the lean sibling program.
 *
 * The counting program (hiersah) counts work exactly but runs slower than
 * the lean one (hiersah-lean, counters compiled out, built from the same
 * sources). An experiment that reports both runs itself for the counts and
 * runs the lean program as a child process, with the same arguments plus
 * --timing-lines, for the times.
 *
 * Protocol (the child's stdout; diagnostics and progress go to stderr):
 *   one line per cell of the experiment, in any order,
 *     T <i> <build_s> <trace_s>\n
 *   <i>        the cell index, a decimal in [0, m): each index exactly once;
 *   <build_s>  build time in seconds, <trace_s> trace time in seconds:
 *              finite, >= 0, written with %.9f by hs_lean_emit.
 *   Nothing else: an empty line, any other line, a missing, repeated or
 *   out-of-range index, or a bad number makes the output malformed. The
 *   child exits 0; any other exit status is a failed run.
 * Cell indices are the experiment's own: Table 1 numbers its cells
 * configuration * 2 + view (analysis/table1.h), a sweep its points.
 *
 * Ownership: hs_lean_run returns a malloc'd string the caller frees with
 * free(). Thread-safety: hs_lean_path returns static storage (call it from
 * one thread); the others are reentrant. */
#ifndef HS_LEANRUN_H
#define HS_LEANRUN_H

#include <stdio.h>

#include "scenes/base.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Path of hiersah-lean in the directory of the running executable, or NULL
 * if there is none or the running executable is hiersah-lean itself. */
const char *hs_lean_path(void);

/* Runs `exe args...` (args NULL-terminated, args[0] = the verb, not the
 * program name) and returns its whole stdout in *out (NUL-terminated).
 * HS_ERR_INTERNAL if it cannot be started or exits other than with 0
 * (*out NULL); HS_ERR_NOMEM. */
hs_status hs_lean_run(const char *exe, char *const args[], char **out, hs_err *err);

/* Writes the protocol line of cell i. */
void hs_lean_emit(FILE *f, unsigned i, double build_s, double trace_s);

/* Parses a child's stdout with m cells into build_s[m], trace_s[m].
 * HS_ERR_INPUT naming the line and the problem if it is malformed (the
 * arrays are then unspecified). O(length + m). */
hs_status hs_lean_parse(const char *out, unsigned m, double *build_s, double *trace_s, hs_err *err);

/* hs_lean_run then hs_lean_parse; a malformed output is HS_ERR_INTERNAL
 * (the two programs disagree: a bug). */
hs_status hs_lean_times(const char *exe, char *const args[], unsigned m, double *build_s,
                        double *trace_s, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
