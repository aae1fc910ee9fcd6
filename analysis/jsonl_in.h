/* analysis/jsonl_in.h: reading JSON-lines record files (the outputs of
 * `hiersah sweep`, `pareto`, `check --json`) for resuming, merging and
 * reports.
 *
 * Parsing is jansson's (Debian libjansson-dev): a well-kept, fuzzed JSON
 * parser with exact error positions, instead of hand-written parsing. Only
 * this module and analysis/report.c see it.
 * A record file holds one JSON object per line. Records that carry a
 * string member "key" (sweep and pareto records: the configuration that
 * made them) can be deduplicated by it. A malformed line is an error that
 * names the file, the line, the column and what is wrong, e.g.
 * "out/a.jsonl:3:17: not a JSON object: '[' ...". An empty line is
 * malformed. When `tail_ok` is set, a last line that has no newline and
 * does not parse (a record cut short by an interrupted writer) is left
 * out and *valid_bytes ends before it, so that an appender can truncate
 * there and resume.
 * Ownership: an hs_jrecs owns copies of every line and key; free it with
 * hs_jrecs_free. Thread-safety: reentrant. Complexity: O(file size) to
 * read, O(m log m) to sort. */
#ifndef HS_JSONL_IN_H
#define HS_JSONL_IN_H

#include <stddef.h>

#include "scenes/base.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_jrec {
    char *line;  /* the record as read, without its newline */
    char *key;   /* its "key" member, NULL when it has none */
    char *src;   /* file it came from (borrowed from hs_jrecs.files) */
    size_t lnum; /* 1-based line number there */
} hs_jrec;

typedef struct hs_jrecs {
    hs_jrec *r;
    size_t n, cap;
    char **files; /* copies of the paths read */
    size_t nfiles;
} hs_jrecs;

/* Appends the records of path to out. need_key = 1: a record without a
 * string "key" is an error. HS_ERR_IO when the file cannot be read,
 * HS_ERR_INPUT for a malformed line (out keeps what was read before),
 * HS_ERR_NOMEM. valid_bytes may be NULL. */
hs_status hs_jsonl_load(const char *path, int need_key, int tail_ok, hs_jrecs *out,
                        long long *valid_bytes, hs_err *err);

/* Sorts by key (records without a key last, in input order) and drops
 * every record whose key was seen before it in input order (the first
 * one is kept). *dups (may be NULL) gets how many were dropped. */
void hs_jrecs_dedupe(hs_jrecs *rs, size_t *dups);

/* 1 if some record of the key-sorted rs (after hs_jrecs_dedupe) has this
 * key. O(log m). */
int hs_jrecs_has(const hs_jrecs *rs, const char *key);

void hs_jrecs_free(hs_jrecs *rs);

#ifdef __cplusplus
}
#endif
#endif
