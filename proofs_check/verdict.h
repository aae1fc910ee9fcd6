/* proofs_check/verdict.h: the result record every claim check fills, and
 * its three outputs: a human summary, one JSON object per check, and a
 * JUnit XML report over several checks (for CI systems).
 *
 * A check result names the claim (a snake_case key such as "linear"), a
 * one-line statement of it, where the paper states it ("section 5.2,
 * Observation 2"), what it was run on, the measured figures as named
 * values, the bound, and the verdict with a one-line reason:
 *   holds                0  the claim was tested and holds
 *   fails                1  the claim was tested and does not hold
 *   bad_input            2  the input could not be read or is invalid
 *   assumptions_not_met  3  the claim's assumptions do not hold, so the
 *                           claim was NOT tested (the output says so)
 * (the exit code of a command that ran the check). For several checks,
 * hs_verdict_worst ranks bad_input > fails > assumptions_not_met > holds:
 * an input error hides everything else, a failed claim outranks an
 * untested one.
 *
 * JSON (schema "hiersah-check/1"): one object per check, snake_case keys,
 * booleans true/false, non-finite numbers null:
 *   {"schema":"hiersah-check/1","claim":..,"title":..,"section":..,
 *    "input":..,"verdict":"holds"|"fails"|"bad_input"|
 *    "assumptions_not_met","holds":bool,"tested":bool,"exit_code":int,
 *    "reason":..,"bound":..,"bound_value":num|null,
 *    "measured":{name:value,...},"units":{name:unit,...},
 *    "seconds":num|null}
 * JUnit XML: one <testsuite> with one <testcase> per check (classname
 * "hiersah.check", name = claim); <failure> for fails, <error> for
 * bad_input, <skipped> for assumptions_not_met; the figures go to
 * <system-out>. Text is escaped (& < > " ' and control characters, which
 * XML 1.0 cannot carry, become '?').
 *
 * Ownership: a result owns copies of every string it is given; free it
 * with hs_check_free. Writers borrow results for the call.
 * Thread-safety: a result is built from one thread; distinct results are
 * independent. Complexity: O(values) per call. */
#ifndef HS_VERDICT_H
#define HS_VERDICT_H

#include <stdint.h>
#include <stdio.h>

#include "scenes/base.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HS_CHECK_SCHEMA "hiersah-check/1"

typedef enum hs_verdict {
    HS_VERDICT_HOLDS = 0,
    HS_VERDICT_FAILS = 1,
    HS_VERDICT_BAD_INPUT = 2,
    HS_VERDICT_ASSUMPTIONS_NOT_MET = 3
} hs_verdict;

/* "holds", "fails", "bad_input", "assumptions_not_met" ("unknown" if out
 * of range). */
const char *hs_verdict_key(hs_verdict v);
/* The process exit code of a verdict: 0, 1, 2, 3. */
int hs_verdict_exit(hs_verdict v);
/* The verdict of several checks: bad_input > fails > assumptions_not_met
 * > holds; holds for n = 0. */
hs_verdict hs_verdict_worst(const hs_verdict *v, size_t n);

typedef enum hs_value_kind {
    HS_VALUE_NUM = 0,
    HS_VALUE_INT,
    HS_VALUE_BOOL,
    HS_VALUE_STR
} hs_value_kind;

typedef struct hs_check_value {
    char *name; /* snake_case key */
    char *unit; /* NULL or e.g. "primitive tests" */
    hs_value_kind kind;
    double num;
    int64_t i;
    int b;
    char *str;
} hs_check_value;

typedef struct hs_check_result {
    char *claim;        /* snake_case key, e.g. "linear" */
    char *title;        /* the claim in words */
    char *section;      /* where the paper states it */
    char *input;        /* what was checked (family and n, file); may be NULL */
    char *bound;        /* the bound in words, e.g. "q' <= Q = 0.8"; may be NULL */
    double bound_value; /* NaN if none */
    hs_verdict verdict;
    char *reason;   /* one line: why this verdict */
    double seconds; /* wall clock of the check (NaN: not reported) */
    hs_check_value *values;
    size_t nvalues, cap;
    int verdict_set;
} hs_check_result;

/* Starts a result. claim must be snake_case ([a-z][a-z0-9_]*); title and
 * section non-empty. HS_ERR_INPUT otherwise, HS_ERR_NOMEM on OOM (r is
 * then empty and hs_check_free may still be called). */
hs_status hs_check_init(hs_check_result *r, const char *claim, const char *title,
                        const char *section, hs_err *err);
void hs_check_free(hs_check_result *r);

hs_status hs_check_set_input(hs_check_result *r, const char *input, hs_err *err);
/* The bound in words and (NaN if none) as a number. */
hs_status hs_check_set_bound(hs_check_result *r, double value, hs_err *err, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
/* Sets the verdict and its reason (printf format). */
hs_status hs_check_set_verdict(hs_check_result *r, hs_verdict v, hs_err *err, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* Named figures, in the order added. name must be snake_case and not
 * used before (HS_ERR_INPUT otherwise); unit may be NULL. */
hs_status hs_check_add_num(hs_check_result *r, const char *name, double v, const char *unit,
                           hs_err *err);
hs_status hs_check_add_int(hs_check_result *r, const char *name, int64_t v, const char *unit,
                           hs_err *err);
hs_status hs_check_add_bool(hs_check_result *r, const char *name, int v, hs_err *err);
hs_status hs_check_add_str(hs_check_result *r, const char *name, const char *v, hs_err *err);
/* The value named `name`, or NULL. */
const hs_check_value *hs_check_find(const hs_check_result *r, const char *name);

/* 1 if s is snake_case: [a-z][a-z0-9_]*. */
int hs_snake_case(const char *s);

/* Human summary: the claim, its section, the input, every figure, the
 * bound and the verdict, e.g.
 *   claim    linear: from-hierarchy build work is O(n)
 *   section  5.2, Observation 2
 *   ...
 *   verdict  HOLDS (exit 0): ...
 * An untested claim says "ASSUMPTIONS NOT MET (claim not tested)". */
void hs_check_print(const hs_check_result *r, FILE *f);
/* One JSON object (schema above) and a newline (JSON Lines). A result
 * whose verdict was never set is written as bad_input. */
void hs_check_json(const hs_check_result *r, FILE *f);
/* JUnit XML over n results, suite named `suite`. */
void hs_check_junit(const hs_check_result *const *r, size_t n, const char *suite, FILE *f);
/* The same into the file at path (HS_ERR_IO naming the path if it cannot
 * be written). */
hs_status hs_check_junit_write(const hs_check_result *const *r, size_t n, const char *suite,
                               const char *path, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
