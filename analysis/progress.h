/* analysis/progress.h: a progress meter for long verbs (pareto, sweep,
 * merge, report): "what: done/total, rate/s, ETA" on stderr, redrawn in
 * place at most 5 times a second.
 *
 * It draws only when stderr is a terminal and the caller did not ask for
 * quiet (--quiet); otherwise every call is a no-op, so results on stdout
 * and logs on redirected stderr never carry it. hs_prog_end clears the
 * line. The rate is items per second of wall clock since hs_prog_init;
 * the ETA is (total - done) / rate.
 * Ownership: the caller owns the struct; `what` is borrowed until
 * hs_prog_end. Thread-safety: one meter per thread (no shared state).
 * Complexity: O(1) per call. */
#ifndef HS_PROGRESS_H
#define HS_PROGRESS_H

#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_prog {
    const char *what;
    uint64_t total, done;
    double t0, last; /* start and last draw (hs_now seconds) */
    int on;          /* 1: drawing (stderr is a terminal, not quiet) */
    int shown;       /* 1: a line is on screen */
    FILE *f;         /* stderr */
} hs_prog;

/* Starts a meter over `total` items (0: unknown total, no ETA). quiet = 1
 * switches it off. */
void hs_prog_init(hs_prog *p, const char *what, uint64_t total, int quiet);
/* Sets done (clamped to total when total > 0) and redraws if due. */
void hs_prog_set(hs_prog *p, uint64_t done);
/* done + 1. */
void hs_prog_step(hs_prog *p);
/* Clears the line. */
void hs_prog_end(hs_prog *p);
/* Formats the meter's text for done items after `seconds` into buf (what
 * the terminal shows; for tests). Returns buf. */
char *hs_prog_format(const hs_prog *p, uint64_t done, double seconds, char *buf, size_t cap);

#ifdef __cplusplus
}
#endif
#endif
