/* scenes/progress.h: the one progress meter of every long-running verb and
 * module (generators, builds, sweeps, checks, the audit, reports): a line
 * on stderr, redrawn in place at most 5 times a second.
 *
 * Two kinds of meter share the struct:
 *  - items (hs_prog_init): "what: done/total, rate/s, elapsed, ETA" over
 *    a loop of like items (points, cells, frames, rows, views, files,
 *    triangles); the rate is items per second of wall clock since
 *    hs_prog_init, the ETA (total - done) / rate; total 0: unknown, no ETA.
 *  - steps (hs_prog_init_steps): "what: step/steps phase, elapsed" over a
 *    few unlike phases (loading, hierarchy, build, trace); no rate or ETA,
 *    because the phases do not take alike times. A drawing step meter is
 *    redrawn twice a second by a ticker thread (started by the first
 *    drawing step meter, ended by its hs_prog_end), so its elapsed time
 *    moves during a long phase; another meter drawing on the line pauses
 *    it for a second. Only when drawing: quiet or not a terminal, no
 *    thread is started.
 *
 * A meter draws only when stderr is a terminal, the caller did not ask
 * for quiet, and the process is not quiet (hs_prog_quiet_all: a verb's
 * --quiet, which also silences the meters of modules it calls that have
 * no quiet switch of their own, such as the generators). Otherwise every
 * call is a no-op: results on stdout and logs on redirected stderr never
 * carry it. hs_prog_end clears the line. Meters may nest (an inner one
 * redraws the same line; the outer one redraws at its next step).
 * Ownership: the caller owns the struct; `what` is borrowed until
 * hs_prog_end; phase names are copied.
 * Thread-safety: a meter is used by one thread (its owner; the ticker
 * draws a step meter under a lock shared with every draw); hs_prog_quiet_all
 * is process-wide and meant to be set once, while parsing options. A step
 * meter must be ended (hs_prog_end) before the struct goes away.
 * Complexity: O(1) per call. */
#ifndef HS_PROGRESS_H
#define HS_PROGRESS_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_prog {
    const char *what;
    char phase[128]; /* steps: the running step's name (a copy) */
    uint64_t total, done;
    double t0, last; /* start and last draw (hs_now seconds) */
    int on;          /* 1: drawing (stderr is a terminal, not quiet) */
    int shown;       /* 1: a line is on screen */
    int steps;       /* 1: a step meter */
    FILE *f;         /* stderr */
} hs_prog;

/* Process-wide quiet (1: no meter draws). */
void hs_prog_quiet_all(int quiet);
/* 1 if a meter started now with this quiet would draw. */
int hs_prog_would_draw(int quiet);

/* Starts an item meter over `total` items (0: unknown total, no ETA).
 * quiet = 1 switches it off. */
void hs_prog_init(hs_prog *p, const char *what, uint64_t total, int quiet);
/* Starts a step meter over `steps` phases. */
void hs_prog_init_steps(hs_prog *p, const char *what, unsigned steps, int quiet);
/* Sets done (clamped to total when total > 0) and redraws if due. */
void hs_prog_set(hs_prog *p, uint64_t done);
/* done + 1. */
void hs_prog_step(hs_prog *p);
/* Step meters: the next phase starts (done + 1, named `phase`); always
 * redrawn. */
void hs_prog_phase(hs_prog *p, const char *phase);
/* Clears the line but keeps the meter (the next call redraws it): before
 * printing results to a terminal in the middle of a run. */
void hs_prog_clear(hs_prog *p);
/* Clears the line; the meter draws no more. */
void hs_prog_end(hs_prog *p);
/* Formats the meter's text for done items after `seconds` into buf (what
 * the terminal shows; for tests). Returns buf. */
char *hs_prog_format(const hs_prog *p, uint64_t done, double seconds, char *buf, size_t cap);

#ifdef __cplusplus
}
#endif
#endif
