/* tests/kd_opts.h: build options for the k-d suites that switch the
 * engine's rules off and on for before/after cases (builders/kd_build.h).
 * Each including file gets its own t_opts: the defaults, with the switches
 * a case last set (cases run one at a time, and set them back). Test use
 * only; single-threaded. */
#ifndef HS_TEST_KD_OPTS_H
#define HS_TEST_KD_OPTS_H

#include "builders/kd_build.h"

static hs_kd_opts t_opts = {.thin = 1, .faces = 1, .net = 1};

/* Sets *f to on (0 or 1); returns its old value. */
static inline int set_opt(int *f, int on) {
    int was = *f;
    *f = on != 0;
    return was;
}

/* hs_kd_build with t_opts. */
static inline hs_status tbuild(const hs_hier *h, const hs_kd_params *p, hs_counters *c,
                               hs_kd_tree **t, hs_err *err) {
    return hs__kd_build_opts(h, p, &t_opts, NULL, c, t, err);
}

#endif
