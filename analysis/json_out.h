/* analysis/json_out.h: the JSON value writers every JSON-writing module
 * uses (metrics, fits, runs, verdicts, the CLI), so that numbers and
 * strings are written one way.
 *
 * Numbers: the shorter of %.15g and %.17g that reads back as the same
 * double; null for NaN and infinities (JSON has neither). Strings: in
 * quotes, with '"' and '\\' escaped, \n and \t as such, other control
 * characters as \u00XX; bytes >= 0x80 are copied (UTF-8 passes through).
 * Ownership: borrows its arguments. Thread-safety: reentrant (stdio's own
 * locking per call). Complexity: O(length). */
#ifndef HS_JSON_OUT_H
#define HS_JSON_OUT_H

#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

void hs_json_num(FILE *f, double x);
/* s as a JSON string; NULL writes "" (an empty string). */
void hs_json_str(FILE *f, const char *s);
/* s as a JSON string; NULL writes null. */
void hs_json_str_or_null(FILE *f, const char *s);

#ifdef __cplusplus
}
#endif
#endif
