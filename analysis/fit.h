/* analysis/fit.h: fits that decide complexity classes from counted work.
 *
 * Model choice (hs_fit_choose): each class is fitted with an intercept,
 * y = a + b g(n), g one of 1 (then y = a), log2 n, n, n log2 n,
 * n log2^2 n, n^2, by weighted least squares on relative error (weights
 * 1 / y^2: every point counts by its relative miss, so the small n are
 * not drowned by the large ones). The classes are compared by AICc
 * (Akaike's criterion with the small-sample correction, on the relative
 * residuals; K = parameters + 1 for the variance):
 *   AICc = m ln(RSS / m) + 2K + 2K(K + 1) / (m - K - 1),
 * with RSS floored at m * 1e-18 (relative residuals of 1e-9: counted work
 * is exact, and two models that both fit to rounding are not told apart).
 * A growth class takes part only with b > 0. The rule, in order:
 *   1. fewer than 5 points: cannot decide (AICc of a 2-parameter model
 *      needs m >= 5);
 *   2. growth is evident when some growth class beats "1" by at least
 *      `margin`; then the best class is chosen if it beats the runner-up
 *      by at least `margin`, else: cannot decide (best and runner-up are
 *      reported);
 *   3. no evident growth: "1" is chosen when the series is flat, i.e. for
 *      every class the confidence interval of the relative growth over
 *      the measured range, b (g(n_max) - g(n_min)) / a_1 (a_1 the fitted
 *      constant), lies within +-flat_tol; else: cannot decide.
 * Rule 3 exists because "1" is nested in every other class: AICc can
 * never prefer it by more than the penalty of one parameter, so a margin
 * cannot decide O(1); the flatness bound can, and says how flat.
 * Power law (hs_fit_exponent): log y = log c + k log n by least squares,
 * with a percentile bootstrap interval for k (residual bootstrap with
 * leverage-corrected residuals; seeded, so the same data and seed give
 * the same interval on every machine).
 * Doubling ratios (hs_fit_doubling): the local ratio cost(2n) / cost(n)
 * between neighbouring points, (y_j / y_i)^(log 2 / log(n_j / n_i)):
 * 1 for O(1), -> 1 for log n, 2 for n, 2 (1 + 1/log2 n) for n log n, 4 for
 * n^2 (hs_fit_class_doubling gives the value of each class).
 * Work per element (hs_fit_per_n_log): y / n = a + b log2 n; b > 0 with
 * its interval above 0 separates n log n from n where exponents cannot
 * (over one decade both fit n^1.2).
 * Lazy data in two variables (hs_fit_lazy_choose): y = a + b v + c h(n)
 * with h one of none, log2 n, n, n log2 n, chosen by the same AICc margin
 * (c > 0 required for a class to take part).
 *
 * The old hs_fit_linear / hs_fit_power (unweighted, with r^2) are kept;
 * hs_fit_linear runs on the same least-squares core.
 * Ownership: none; inputs are borrowed for the call, results are plain
 * values. Thread-safe (no global state). Complexity: O(m) per class
 * fit (QR of an m x p matrix, p <= 4), O(boot * m) for the bootstrap,
 * O(m) scratch memory. */
#ifndef HS_FIT_H
#define HS_FIT_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "scenes/base.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ==== the old fits ==================================================== */

typedef struct hs_fit {
    double a, b; /* linear: y = a + b x; power: y = a x^b */
    double r2;   /* coefficient of determination of the fitted form */
    size_t m;    /* points used */
} hs_fit;

/* Returns 0 if fewer than 2 points or all x equal. */
int hs_fit_linear(const double *x, const double *y, size_t m, hs_fit *out);
/* Power law through log-log least squares; points with x or y <= 0 are
 * skipped. Returns 0 if fewer than 2 usable points. */
int hs_fit_power(const double *x, const double *y, size_t m, hs_fit *out);

/* ==== options ========================================================= */

typedef struct hs_fit_opts {
    double margin;   /* AICc difference that decides (6: Akaike weights
                        about 20 : 1); > 0 */
    double flat_tol; /* rule 3: largest relative growth over the range
                        still called flat (0.25); > 0 */
    double conf;     /* confidence level of every interval (0.95); in (0, 1) */
    unsigned boot;   /* bootstrap resamples (2000); >= 100 */
    uint64_t seed;   /* bootstrap seed (1) */
} hs_fit_opts;

void hs_fit_opts_default(hs_fit_opts *o);

/* ==== one variable: complexity classes ================================ */

typedef enum hs_fit_class {
    HS_FIT_CONST = 0, /* 1 */
    HS_FIT_LOG,       /* log n */
    HS_FIT_N,         /* n */
    HS_FIT_NLOGN,     /* n log n */
    HS_FIT_NLOG2N,    /* n log^2 n */
    HS_FIT_N2,        /* n^2 */
    HS_FIT_NCLASSES
} hs_fit_class;

/* "1", "log n", "n", "n log n", "n log^2 n", "n^2"; "?" if out of range. */
const char *hs_fit_class_name(hs_fit_class c);
/* snake_case keys for JSON: "const", "log_n", "n", "n_log_n",
 * "n_log2_n", "n2". */
const char *hs_fit_class_key(hs_fit_class c);
/* g(n) of the class (1 for HS_FIT_CONST); logs base 2. */
double hs_fit_class_term(hs_fit_class c, double n);
/* g(2n) / g(n): the doubling ratio the pure term predicts at n. */
double hs_fit_class_doubling(hs_fit_class c, double n);

typedef struct hs_fit_model {
    int ok;                      /* fitted (enough points, design of full rank) */
    int candidate;               /* takes part in the choice (ok, finite AICc, and
                          b > 0 for a growth class) */
    double a, b;                 /* y = a + b g(n) (b = 0 for the constant) */
    double se_a, se_b;           /* standard errors */
    double rss;                  /* sum of squared relative residuals (unfloored) */
    double rel_rms;              /* sqrt(rss / m): typical relative miss */
    double aicc;                 /* NaN when m is too small for the class */
    double weight;               /* Akaike weight among the candidates */
    double growth;               /* b (g(n_max) - g(n_min)) / a_1; 0 for the constant */
    double growth_lo, growth_hi; /* its interval at conf */
} hs_fit_model;

typedef struct hs_fit_choice {
    size_t m;               /* points */
    int decided;            /* 1: `best` is the answer */
    int growth_evident;     /* rule 2 applied */
    hs_fit_class best;      /* the chosen (or, undecided, the best-scoring)
                              class; HS_FIT_NCLASSES when none could be
                              fitted */
    hs_fit_class runner_up; /* HS_FIT_NCLASSES when there is none */
    double margin;          /* AICc(runner_up) - AICc(best); NaN if none.
                              When "1" is chosen by rule 3 the runner-up is
                              the best growth class and the margin may be
                              negative (below the decision margin). */
    double flat_bound;      /* largest |growth interval end| over the classes */
    const char *why;        /* static one-line reason */
    hs_fit_opts opts;       /* as used */
    hs_fit_model model[HS_FIT_NCLASSES];
} hs_fit_choice;

/* Fits every class to the points (n[i], y[i]) and chooses (rule above).
 * opts may be NULL (defaults). HS_ERR_INPUT names the first point with
 * n or y not finite or <= 0, or bad options; HS_ERR_NOMEM on OOM. Too
 * few points is not an error: decided = 0 and `why` says so. */
hs_status hs_fit_choose(const double *n, const double *y, size_t m, const hs_fit_opts *opts,
                        hs_fit_choice *out, hs_err *err);

/* ==== power law, doubling ratios, work per element ==================== */

typedef struct hs_fit_exponent {
    double k, c;   /* y ~ c n^k */
    double lo, hi; /* bootstrap percentile interval of k at conf; NaN
                        for 2 points */
    size_t m;
    unsigned boot;
    uint64_t seed;
} hs_fit_exponent;

/* HS_ERR_INPUT for fewer than 2 points, a point with n or y not finite or
 * <= 0, all n equal, or bad options; HS_ERR_NOMEM on OOM. */
hs_status hs_fit_exponent_get(const double *n, const double *y, size_t m, const hs_fit_opts *opts,
                              hs_fit_exponent *out, hs_err *err);

/* Local doubling ratios between neighbouring points (n must increase
 * strictly): ratio[i] for the pair (i, i + 1), i < m - 1. Returns m - 1,
 * or 0 (nothing written) if m < 2 or a point is not finite and positive
 * or n does not increase. */
size_t hs_fit_doubling(const double *n, const double *y, size_t m, double *ratio);

typedef struct hs_fit_per_n {
    double a, b; /* y / n = a + b log2 n (least squares, relative) */
    double se_b;
    double lo, hi; /* interval of b at conf (Student t) */
    double rel;    /* b / (y/n at the geometric mid n): relative growth
                         of work per element per doubling of n */
    double rel_lo, rel_hi;
    int trend; /* +1: interval above 0 (grows like log n per
                         element or faster), 0: contains 0 (consistent
                         with O(n)), -1: below 0 */
    size_t m;
} hs_fit_per_n;

/* HS_ERR_INPUT for fewer than 3 points, bad points (as above), all n
 * equal, or bad options. */
hs_status hs_fit_per_n_log(const double *n, const double *y, size_t m, const hs_fit_opts *opts,
                           hs_fit_per_n *out, hs_err *err);

/* ==== two variables: lazy builds, y = a + b v + c h(n) ================= */

typedef enum hs_fit_lazy_class {
    HS_FIT_LAZY_V = 0,   /* a + b v */
    HS_FIT_LAZY_V_LOGN,  /* a + b v + c log n */
    HS_FIT_LAZY_V_N,     /* a + b v + c n */
    HS_FIT_LAZY_V_NLOGN, /* a + b v + c n log n */
    HS_FIT_LAZY_NCLASSES
} hs_fit_lazy_class;

/* "v", "v + log n", "v + n", "v + n log n"; keys "v", "v_log_n", "v_n",
 * "v_n_log_n". */
const char *hs_fit_lazy_name(hs_fit_lazy_class c);
const char *hs_fit_lazy_key(hs_fit_lazy_class c);

typedef struct hs_fit_lazy_model {
    int ok, candidate; /* candidate: ok, finite AICc, c > 0 (or no c) */
    double coef[3];    /* a, b, c (c = 0 for HS_FIT_LAZY_V) */
    double se[3];
    double rss, rel_rms, aicc, weight;
    /* c (h(n_max) - h(n_min)) / mean y: what the term in n adds over the
     * measured range, relative to the mean; with its interval at conf
     * (0 for HS_FIT_LAZY_V). */
    double growth, growth_lo, growth_hi;
} hs_fit_lazy_model;

typedef struct hs_fit_lazy {
    size_t m;
    int decided;
    hs_fit_lazy_class best, runner_up; /* HS_FIT_LAZY_NCLASSES: none */
    double margin;                     /* AICc(runner_up) - AICc(best) */
    /* How much better the best of {v, v + log n} scores than the best of
     * {v + n, v + n log n} (AICc difference; large and positive: no term
     * in n is needed, O(v + log n) is supported; negative: it is not). */
    double margin_vlogn;
    /* Largest |interval end| of the relative growth of the v + n and
     * v + n log n models: a term in n adds at most this much over the
     * range (NaN when they could not be fitted). Unlike margin_vlogn it
     * can show that a term in n is absent, not only that it is needed. */
    double nterm_bound;
    const char *why;
    hs_fit_opts opts;
    hs_fit_lazy_model model[HS_FIT_LAZY_NCLASSES];
} hs_fit_lazy;

/* Fits the four models to (v[i], n[i], y[i]) and chooses by the AICc
 * margin (6 points at least, else decided = 0). Errors as hs_fit_choose
 * (v must be finite and >= 0). */
hs_status hs_fit_lazy_choose(const double *v, const double *n, const double *y, size_t m,
                             const hs_fit_opts *opts, hs_fit_lazy *out, hs_err *err);

/* ==== output ========================================================== */

/* Human summary: the chosen class (or "cannot decide"), margin, runner-up
 * and each class's fit, one line each, indented. */
void hs_fit_choice_print(const hs_fit_choice *c, FILE *f, int indent);
/* One JSON object (snake_case keys, booleans true/false, non-finite
 * numbers null), no trailing newline. */
void hs_fit_choice_json(const hs_fit_choice *c, FILE *f);
void hs_fit_lazy_print(const hs_fit_lazy *c, FILE *f, int indent);
void hs_fit_lazy_json(const hs_fit_lazy *c, FILE *f);

/* Student t quantile: the t with P(T <= t) = p, p in (0, 1), df > 0
 * degrees of freedom (bisection on the CDF, the regularized incomplete
 * beta function by its continued fraction; to about 1e-12). */
double hs_fit_t_quantile(double p, double df);

#ifdef __cplusplus
}
#endif
#endif
