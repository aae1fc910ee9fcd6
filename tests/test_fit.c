/* tests/test_fit.c: least-squares fits, the model choice on synthetic
 * series of known class (with and without noise), the bootstrap exponent,
 * doubling ratios, work per element, the two-variable lazy model, and the
 * gnuplot driver. Noise is multiplicative Gaussian, y = f(n) (1 + s z),
 * from a seeded generator: every case is deterministic. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <png.h>
#include <unistd.h>

#include "analysis/fit.h"
#include "analysis/plot.h"
#include "check.h"
#include "jsonv.h"

static void linear_exact(void) {
    double x[5] = {1, 2, 3, 4, 5}, y[5];
    for (int i = 0; i < 5; i++) y[i] = 3 + 2 * x[i];
    hs_fit f;
    CHECK(hs_fit_linear(x, y, 5, &f));
    CHECK(fabs(f.a - 3) < 1e-12 && fabs(f.b - 2) < 1e-12 && fabs(f.r2 - 1) < 1e-12);
    y[2] += 1; /* noise lowers r2 */
    CHECK(hs_fit_linear(x, y, 5, &f));
    CHECK(f.r2 < 1);
}

static void power_slope(void) {
    double x[6], y[6];
    for (int i = 0; i < 6; i++) {
        x[i] = pow(10, i + 2);
        y[i] = 7 * x[i] * log2(x[i]); /* n log n: exponent a little above 1 */
    }
    hs_fit f;
    CHECK(hs_fit_power(x, y, 6, &f));
    CHECK_MSG(f.b > 1.02 && f.b < 1.12, "exponent %g", f.b);
    for (int i = 0; i < 6; i++) y[i] = 5 * x[i];
    CHECK(hs_fit_power(x, y, 6, &f));
    CHECK(fabs(f.b - 1) < 1e-9 && fabs(f.a - 5) < 1e-6);
}

static void degenerate(void) {
    double x[3] = {2, 2, 2}, y[3] = {1, 2, 3};
    hs_fit f;
    CHECK(!hs_fit_linear(x, y, 3, &f));
    CHECK(!hs_fit_linear(x, y, 1, &f));
    double z[3] = {0, -1, 0};
    CHECK(!hs_fit_power(z, y, 3, &f));
}

/* ==== synthetic series ================================================ */

typedef double (*fn1)(double n);
static double f_const(double n) {
    (void)n;
    return 420;
}
static double f_log(double n) { return 12 + 30 * log2(n); }
static double f_n(double n) { return 5000 + 3 * n; }
static double f_nlogn(double n) { return 7 * n * log2(n); }
static double f_nlog2n(double n) { return 2 * n * log2(n) * log2(n); }
static double f_n2(double n) { return 100 + 0.5 * n * n; }
static double f_29n(double n) { return 29 * n - 88; }

static double gauss(hs_rng *r) {
    double u = hs_rng_unit(r), v = hs_rng_unit(r);
    return sqrt(-2 * log(1 - u)) * cos(6.283185307179586 * v);
}

/* m points n_i = lo (hi/lo)^(i/(m-1)), y = f (1 + noise z). */
static void series(fn1 f, double lo, double hi, size_t m, double noise, uint64_t seed, double *n,
                   double *y) {
    hs_rng r;
    hs_rng_seed(&r, seed);
    for (size_t i = 0; i < m; i++) {
        n[i] = round(lo * pow(hi / lo, (double)i / (double)(m - 1)));
        y[i] = f(n[i]) * (1 + noise * gauss(&r));
    }
}

static void show(const char *label, const hs_fit_choice *c) {
    printf("%-34s -> %s%s (runner-up %s, margin %.2f, flat bound %.3f)\n", label,
           c->decided ? "" : "cannot decide; best ",
           c->best < HS_FIT_NCLASSES ? hs_fit_class_name(c->best) : "none",
           c->runner_up < HS_FIT_NCLASSES ? hs_fit_class_name(c->runner_up) : "none", c->margin,
           c->flat_bound);
}

/* Chooses on the series and checks the outcome: want = the class, or
 * HS_FIT_NCLASSES for "cannot decide". */
static int choose_is(const char *label, fn1 f, double lo, double hi, size_t m, double noise,
                     uint64_t seed, hs_fit_class want, hs_fit_choice *c) {
    double n[64], y[64];
    series(f, lo, hi, m, noise, seed, n, y);
    hs_err err;
    if (hs_fit_choose(n, y, m, NULL, c, &err) != HS_OK) {
        fprintf(stderr, "%s: %s\n", label, err.msg);
        return 0;
    }
    show(label, c);
    if (want == HS_FIT_NCLASSES) return !c->decided;
    return c->decided && c->best == want;
}

/* Noise-free series of every class over three decades are decided, each
 * by a wide margin. */
static void classes_exact(void) {
    fn1 f[6] = {f_const, f_log, f_n, f_nlogn, f_nlog2n, f_n2};
    const char *lab[6] = {"1 exact",       "log n exact",     "n exact",
                          "n log n exact", "n log^2 n exact", "n^2 exact"};
    for (int k = 0; k < 6; k++) {
        hs_fit_choice c;
        CHECK_MSG(choose_is(lab[k], f[k], 1e3, 1e6, 8, 0, 1, (hs_fit_class)k, &c), "%s", lab[k]);
        if (k > 0) CHECK(c.growth_evident && c.margin > 20);
        if (k == 0) CHECK(c.flat_bound < 1e-6);
    }
}

/* The same under 1% noise over three decades. */
static void classes_noisy(void) {
    fn1 f[6] = {f_const, f_log, f_n, f_nlogn, f_nlog2n, f_n2};
    const char *lab[6] = {"1 1%", "log n 1%", "n 1%", "n log n 1%", "n log^2 n 1%", "n^2 1%"};
    for (int k = 0; k < 6; k++) {
        hs_fit_choice c;
        CHECK_MSG(choose_is(lab[k], f[k], 1e3, 1e6, 10, 0.01, 11 + k, (hs_fit_class)k, &c), "%s",
                  lab[k]);
    }
}

/* n log n over one decade: a power law says n^1.07, r^2 ~ 1, and cannot
 * tell; the model choice can on exact counts, and work per element shows
 * the log. Under 1% noise it still decides on (nearly) every seed and
 * never picks a wrong class; under 10% noise one decade cannot tell n
 * from n log n, and the choice says so on every seed. */
static void nlogn_one_decade(void) {
    double n[8], y[8];
    series(f_nlogn, 1e4, 1e5, 8, 0, 1, n, y);
    hs_fit p;
    CHECK(hs_fit_power(n, y, 8, &p));
    CHECK_MSG(p.b > 1.03 && p.b < 1.1 && p.r2 > 0.999, "exponent %g r2 %g", p.b, p.r2);
    hs_fit_choice c;
    CHECK(choose_is("n log n, one decade, exact", f_nlogn, 1e4, 1e5, 8, 0, 1, HS_FIT_NLOGN, &c));
    CHECK(c.runner_up != HS_FIT_NCLASSES && c.margin > 20);
    hs_fit_per_n pn;
    hs_err err;
    CHECK_OK(hs_fit_per_n_log(n, y, 8, NULL, &pn, &err), &err);
    CHECK(pn.trend == 1 && fabs(pn.b - 7) < 1e-6);
    int right = 0, undecided = 0;
    for (uint64_t seed = 1; seed <= 20; seed++) {
        char lab[64];
        snprintf(lab, sizeof lab, "n log n, one decade, 1%%, seed %llu", (unsigned long long)seed);
        choose_is(lab, f_nlogn, 1e4, 1e5, 8, 0.01, seed, HS_FIT_NLOGN, &c);
        CHECK_MSG(!c.decided || c.best == HS_FIT_NLOGN, "%s: decided %s", lab,
                  hs_fit_class_name(c.best));
        right += c.decided;
        snprintf(lab, sizeof lab, "n log n, one decade, 10%%, seed %llu", (unsigned long long)seed);
        undecided += choose_is(lab, f_nlogn, 1e4, 1e5, 8, 0.10, seed, HS_FIT_NCLASSES, &c);
        CHECK(c.growth_evident || c.flat_bound > c.opts.flat_tol);
    }
    printf("n log n over one decade: decided on %d of 20 seeds at 1%% noise, undecided on %d of 20 "
           "at 10%%\n",
           right, undecided);
    CHECK(right >= 15);
    CHECK(undecided == 20);
}

/* 29 n - 88 from n = 8: a power law without an intercept sees n^1.1 and
 * the work per element grows (29 - 88/n); the class with an intercept is
 * n, fitted exactly. */
static void intercept_29n(void) {
    double n[8], y[8];
    series(f_29n, 8, 1024, 8, 0, 1, n, y);
    hs_fit p;
    CHECK(hs_fit_power(n, y, 8, &p));
    CHECK_MSG(p.b > 1.05, "exponent %g", p.b);
    hs_fit_choice c;
    CHECK(choose_is("29 n - 88", f_29n, 8, 1024, 8, 0, 1, HS_FIT_N, &c));
    CHECK(fabs(c.model[HS_FIT_N].a + 88) < 1e-6 && fabs(c.model[HS_FIT_N].b - 29) < 1e-9);
    CHECK(c.margin > 20);
}

/* O(1) under 5% noise, 10 points over three decades: never a growth
 * class (in particular not log n); "1" is decided on most seeds (the
 * others are flat only within about 0.3 > flat_tol and stay undecided). */
static void const_noise5(void) {
    int ones = 0;
    for (uint64_t seed = 1; seed <= 20; seed++) {
        hs_fit_choice c;
        char lab[64];
        snprintf(lab, sizeof lab, "1 under 5%%, seed %llu", (unsigned long long)seed);
        choose_is(lab, f_const, 1e3, 1e6, 10, 0.05, seed, HS_FIT_CONST, &c);
        CHECK_MSG(!(c.decided && c.best != HS_FIT_CONST), "seed %llu: decided %s",
                  (unsigned long long)seed, hs_fit_class_name(c.best));
        CHECK(!c.growth_evident);
        ones += c.decided && c.best == HS_FIT_CONST;
    }
    printf("1 under 5%% noise: decided 1 on %d of 20 seeds\n", ones);
    CHECK(ones >= 16);
    /* 30% noise over 6 points cannot show a flat series within 25%: the
     * choice stays undecided (and never picks a growth class). */
    int undecided = 0;
    for (uint64_t seed = 1; seed <= 20; seed++) {
        hs_fit_choice c;
        char lab[64];
        snprintf(lab, sizeof lab, "1 under 30%%, 6 points, seed %llu", (unsigned long long)seed);
        undecided += choose_is(lab, f_const, 1e3, 1e5, 6, 0.30, seed, HS_FIT_NCLASSES, &c);
        CHECK(!(c.decided && c.best != HS_FIT_CONST));
    }
    printf("1 under 30%% noise, 6 points: undecided on %d of 20 seeds\n", undecided);
    CHECK(undecided >= 16);
}

/* n against n log n over two decades under 1% noise: each decided on
 * every one of 10 seeds. */
static void n_vs_nlogn_two_decades(void) {
    for (uint64_t seed = 1; seed <= 10; seed++) {
        hs_fit_choice c;
        char lab[64];
        snprintf(lab, sizeof lab, "n, two decades, 1%%, seed %llu", (unsigned long long)seed);
        CHECK_MSG(choose_is(lab, f_n, 1e4, 1e6, 9, 0.01, seed, HS_FIT_N, &c), "%s", lab);
        snprintf(lab, sizeof lab, "n log n, two decades, 1%%, seed %llu", (unsigned long long)seed);
        CHECK_MSG(choose_is(lab, f_nlogn, 1e4, 1e6, 9, 0.01, 100 + seed, HS_FIT_NLOGN, &c), "%s",
                  lab);
    }
}

/* Too few points: cannot decide, whatever the data. */
static void few_points(void) {
    hs_fit_choice c;
    CHECK(choose_is("n log n, 3 points", f_nlogn, 1e3, 1e6, 3, 0, 1, HS_FIT_NCLASSES, &c));
    CHECK(strstr(c.why, "fewer than 5"));
    CHECK(choose_is("n^2, 4 points", f_n2, 1e3, 1e6, 4, 0, 1, HS_FIT_NCLASSES, &c));
    double n[1] = {10}, y[1] = {5};
    hs_err err;
    CHECK_OK(hs_fit_choose(n, y, 1, NULL, &c, &err), &err);
    CHECK(!c.decided && c.best == HS_FIT_NCLASSES);
    CHECK_OK(hs_fit_choose(n, y, 0, NULL, &c, &err), &err);
    CHECK(!c.decided);
}

/* Bad points and options are errors that name the point. */
static void bad_input(void) {
    double n[6] = {1, 2, 4, 8, 16, 32}, y[6] = {1, 2, 3, 4, 5, 6};
    hs_fit_choice c;
    hs_err err;
    y[3] = 0;
    CHECK(hs_fit_choose(n, y, 6, NULL, &c, &err) == HS_ERR_INPUT && strstr(err.msg, "point 3"));
    y[3] = NAN;
    CHECK(hs_fit_choose(n, y, 6, NULL, &c, &err) == HS_ERR_INPUT && strstr(err.msg, "point 3"));
    y[3] = 4;
    n[5] = -1;
    CHECK(hs_fit_choose(n, y, 6, NULL, &c, &err) == HS_ERR_INPUT && strstr(err.msg, "point 5"));
    n[5] = 32;
    hs_fit_opts o;
    hs_fit_opts_default(&o);
    o.conf = 1;
    CHECK(hs_fit_choose(n, y, 6, &o, &c, &err) == HS_ERR_INPUT && strstr(err.msg, "confidence"));
    hs_fit_opts_default(&o);
    o.margin = 0;
    CHECK(hs_fit_choose(n, y, 6, &o, &c, &err) == HS_ERR_INPUT);
    hs_fit_exponent e;
    CHECK(hs_fit_exponent_get(n, y, 1, NULL, &e, &err) == HS_ERR_INPUT);
    double same[3] = {5, 5, 5};
    CHECK(hs_fit_exponent_get(same, y, 3, NULL, &e, &err) == HS_ERR_INPUT &&
          strstr(err.msg, "same n"));
    hs_fit_per_n pn;
    CHECK(hs_fit_per_n_log(n, y, 2, NULL, &pn, &err) == HS_ERR_INPUT);
    double v[6] = {1, 2, 3, 4, -5, 6};
    hs_fit_lazy lz;
    CHECK(hs_fit_lazy_choose(v, n, y, 6, NULL, &lz, &err) == HS_ERR_INPUT &&
          strstr(err.msg, "point 4"));
}

/* The exponent's bootstrap interval: contains the true exponent under
 * noise, is the same for the same seed and moves with the seed. */
static void exponent_bootstrap(void) {
    double n[10], y[10];
    hs_rng r;
    hs_rng_seed(&r, 5);
    for (int i = 0; i < 10; i++) {
        n[i] = 1000 * pow(2, i);
        y[i] = 3 * pow(n[i], 1.5) * (1 + 0.03 * gauss(&r));
    }
    hs_fit_exponent a, b, c;
    hs_fit_opts o;
    hs_fit_opts_default(&o);
    hs_err err;
    CHECK_OK(hs_fit_exponent_get(n, y, 10, &o, &a, &err), &err);
    CHECK_OK(hs_fit_exponent_get(n, y, 10, &o, &b, &err), &err);
    o.seed = 99;
    CHECK_OK(hs_fit_exponent_get(n, y, 10, &o, &c, &err), &err);
    printf("n^1.5 under 3%%: k %.4f [%.4f, %.4f] (seed 1), [%.4f, %.4f] (seed 99)\n", a.k, a.lo,
           a.hi, c.lo, c.hi);
    CHECK(a.lo < 1.5 && 1.5 < a.hi && a.lo < a.k && a.k < a.hi);
    CHECK(a.hi - a.lo < 0.05);
    CHECK(memcmp(&a, &b, sizeof a) == 0);
    CHECK(a.lo != c.lo || a.hi != c.hi);
    CHECK(fabs(a.lo - c.lo) < 0.01 && fabs(a.hi - c.hi) < 0.01);
    /* Exact power law: the interval collapses onto k. */
    for (int i = 0; i < 10; i++) y[i] = 3 * pow(n[i], 1.5);
    CHECK_OK(hs_fit_exponent_get(n, y, 10, NULL, &a, &err), &err);
    CHECK(fabs(a.k - 1.5) < 1e-12 && fabs(a.lo - 1.5) < 1e-9 && fabs(a.hi - 1.5) < 1e-9);
    CHECK(fabs(a.c - 3) < 1e-9);
    /* Two points: an exponent, no interval. */
    CHECK_OK(hs_fit_exponent_get(n, y, 2, NULL, &a, &err), &err);
    CHECK(fabs(a.k - 1.5) < 1e-12 && isnan(a.lo) && isnan(a.hi));
}

/* Doubling ratios on a doubling grid equal g(2n)/g(n) of each class. */
static void doubling(void) {
    fn1 f[4] = {f_const, f_nlogn, f_nlog2n, f_n2};
    hs_fit_class k[4] = {HS_FIT_CONST, HS_FIT_NLOGN, HS_FIT_NLOG2N, HS_FIT_N2};
    double n[8], y[8], r[7];
    for (int c = 0; c < 4; c++) {
        for (int i = 0; i < 8; i++) {
            n[i] = 1024 * pow(2, i);
            y[i] = f[c](n[i]) - (c == 3 ? 100 : 0); /* pure n^2 term */
        }
        CHECK(hs_fit_doubling(n, y, 8, r) == 7);
        for (int i = 0; i < 7; i++)
            CHECK_MSG(fabs(r[i] - hs_fit_class_doubling(k[c], n[i])) < 1e-12, "%s at %g: %g",
                      hs_fit_class_name(k[c]), n[i], r[i]);
    }
    CHECK(fabs(hs_fit_class_doubling(HS_FIT_N, 1000) - 2) < 1e-15);
    CHECK(fabs(hs_fit_class_doubling(HS_FIT_NLOGN, 1024) - 2 * 11.0 / 10.0) < 1e-15);
    CHECK(fabs(hs_fit_class_doubling(HS_FIT_N2, 7) - 4) < 1e-15);
    /* Not a doubling grid: the ratio is read per doubling. */
    double n2[3] = {100, 400, 1600}, y2[3] = {100, 400, 1600};
    CHECK(hs_fit_doubling(n2, y2, 3, r) == 2 && fabs(r[0] - 2) < 1e-12 && fabs(r[1] - 2) < 1e-12);
    n2[2] = 400;
    CHECK(hs_fit_doubling(n2, y2, 3, r) == 0);
    y2[0] = 0;
    n2[2] = 1600;
    CHECK(hs_fit_doubling(n2, y2, 3, r) == 0);
    CHECK(hs_fit_doubling(n2, y2, 1, r) == 0);
}

/* Work per element against log n: O(n) under 1% noise shows no trend;
 * n log n over one decade under 1% noise does. */
static void per_n(void) {
    double n[9], y[9];
    hs_fit_per_n a;
    hs_err err;
    series(f_n, 1e4, 1e6, 9, 0, 1, n, y);
    for (int i = 0; i < 9; i++) y[i] = 3 * n[i];
    CHECK_OK(hs_fit_per_n_log(n, y, 9, NULL, &a, &err), &err);
    CHECK(a.trend == 0 && fabs(a.a - 3) < 1e-9);
    int flat = 0, grows = 0;
    for (uint64_t seed = 1; seed <= 10; seed++) {
        series(f_nlogn, 1e4, 1e5, 9, 0.01, seed, n, y);
        CHECK_OK(hs_fit_per_n_log(n, y, 9, NULL, &a, &err), &err);
        grows += a.trend == 1;
        hs_rng rr;
        hs_rng_seed(&rr, seed);
        for (int i = 0; i < 9; i++) y[i] = 3 * n[i] * (1 + 0.01 * gauss(&rr));
        CHECK_OK(hs_fit_per_n_log(n, y, 9, NULL, &a, &err), &err);
        flat += a.trend == 0;
    }
    printf(
        "work per element, 1%% noise, one decade: n log n grows on %d of 10, n flat on %d of 10\n",
        grows, flat);
    CHECK(grows == 10);
    CHECK(flat >= 9);
}

/* The two-variable lazy model on a grid of v x n. */
static void lazy_two_variables(void) {
    double vs[4] = {1000, 2000, 4000, 8000}, ns[3] = {1e5, 1e6, 1e7};
    double v[12], n[12], y[12];
    hs_fit_lazy lz;
    hs_err err;
    for (int kind = 0; kind < 4; kind++) {
        hs_rng r;
        hs_rng_seed(&r, 3);
        for (int i = 0; i < 12; i++) {
            v[i] = vs[i % 4];
            n[i] = ns[i / 4];
            double base = 40 + 3 * v[i];
            double f = kind == 0 || kind == 1 ? base + 25 * log2(n[i])
                       : kind == 2            ? base + 0.002 * n[i]
                                              : base;
            y[i] = f * (kind == 1 ? 1 + 0.01 * gauss(&r) : 1);
        }
        CHECK_OK(hs_fit_lazy_choose(v, n, y, 12, NULL, &lz, &err), &err);
        printf("lazy kind %d: %s%s (runner-up %s, margin %.2f; v + log n ahead by %.2f; n term <= "
               "%.3g)\n",
               kind, lz.decided ? "" : "cannot decide; best ", hs_fit_lazy_name(lz.best),
               hs_fit_lazy_name(lz.runner_up), lz.margin, lz.margin_vlogn, lz.nterm_bound);
        if (kind == 0) {
            CHECK(lz.decided && lz.best == HS_FIT_LAZY_V_LOGN && lz.margin_vlogn > 20);
            const hs_fit_lazy_model *md = &lz.model[HS_FIT_LAZY_V_LOGN];
            CHECK(fabs(md->coef[0] - 40) < 1e-6 && fabs(md->coef[1] - 3) < 1e-9 &&
                  fabs(md->coef[2] - 25) < 1e-7);
        } else if (kind == 1) {
            CHECK(lz.best == HS_FIT_LAZY_V_LOGN && lz.margin_vlogn > 6);
        } else if (kind == 2) {
            CHECK(lz.decided && lz.best == HS_FIT_LAZY_V_N && lz.margin_vlogn < -20);
            CHECK(lz.nterm_bound > 1);
        } else {
            /* Flat in n: v + log n nests v, so no margin can separate them,
             * but the bound shows there is no term in n. */
            CHECK(!lz.decided || lz.best == HS_FIT_LAZY_V);
            CHECK(lz.nterm_bound < 1e-6);
        }
    }
    /* Five points: cannot decide. */
    CHECK_OK(hs_fit_lazy_choose(v, n, y, 5, NULL, &lz, &err), &err);
    CHECK(!lz.decided && strstr(lz.why, "fewer than 6"));
    /* v proportional to n leaves v + n without a full-rank design. */
    for (int i = 0; i < 12; i++) v[i] = n[i] / 10;
    CHECK_OK(hs_fit_lazy_choose(v, n, y, 12, NULL, &lz, &err), &err);
    CHECK(!lz.model[HS_FIT_LAZY_V_N].ok);
}

/* Same data, same seed: the same bytes; JSON parses and uses snake_case
 * keys and true/false. */
static void determinism_json(void) {
    double n[9], y[9];
    series(f_nlogn, 1e4, 1e6, 9, 0.01, 7, n, y);
    hs_fit_choice a, b;
    hs_err err;
    CHECK_OK(hs_fit_choose(n, y, 9, NULL, &a, &err), &err);
    CHECK_OK(hs_fit_choose(n, y, 9, NULL, &b, &err), &err);
    CHECK(memcmp(&a, &b, sizeof a) == 0);
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    hs_fit_choice_json(&a, f);
    fclose(f);
    CHECK_MSG(json_valid(buf), "%s", buf);
    CHECK(strstr(buf, "\"decided\":true") && strstr(buf, "\"class\":\"n_log_n\""));
    CHECK(strstr(buf, "\"runner_up\":") && strstr(buf, "\"n_log2_n\":{"));
    CHECK(!strstr(buf, "nan") && !strstr(buf, "inf"));
    free(buf);
    /* Undecided: class null. */
    CHECK_OK(hs_fit_choose(n, y, 3, NULL, &a, &err), &err);
    f = open_memstream(&buf, &len);
    hs_fit_choice_json(&a, f);
    fclose(f);
    CHECK_MSG(json_valid(buf), "%s", buf);
    CHECK(strstr(buf, "\"decided\":false") && strstr(buf, "\"class\":null"));
    free(buf);
    f = open_memstream(&buf, &len);
    hs_fit_choice_print(&b, f, 2);
    fclose(f);
    CHECK(strstr(buf, "class n log n (decided") && strstr(buf, "runner-up"));
    free(buf);
    double v[12], nn[12], yy[12];
    for (int i = 0; i < 12; i++) {
        v[i] = 100 * (1 + i % 4);
        nn[i] = pow(10, 4 + i / 4);
        yy[i] = 10 + v[i] + 5 * log2(nn[i]);
    }
    hs_fit_lazy lz;
    CHECK_OK(hs_fit_lazy_choose(v, nn, yy, 12, NULL, &lz, &err), &err);
    f = open_memstream(&buf, &len);
    hs_fit_lazy_json(&lz, f);
    fclose(f);
    CHECK_MSG(json_valid(buf), "%s", buf);
    CHECK(strstr(buf, "\"model\":\"v_log_n\"") && strstr(buf, "\"n_term_bound\":"));
    free(buf);
    f = open_memstream(&buf, &len);
    hs_fit_lazy_print(&lz, f, 0);
    fclose(f);
    CHECK(strstr(buf, "model v + log n (decided"));
    free(buf);
}

/* Counted build work of real builds (courtyard, occluded growth), from
 *   hiersah sweep n --family courtyard --base 10k --max 1M --points 7 --kd K
 * (the "work" column; n = 10000 .. 1000000): the power law gives sort
 * n^1.13 and hier n^1.07, which says nothing; the choice calls sort
 * n log n and both hierarchy builders n. Work per element grows for all
 * three (the depth cap grows with log n), so it cannot tell them apart
 * here either. */
static void real_sweeps(void) {
    double n[7] = {10000, 21544, 46416, 100000, 215443, 464159, 1000000};
    double w[3][7] = {
        {2143016, 5930846, 14918091, 35516257, 80986911, 182977897, 407367897},  /* sort */
        {2103731, 5439781, 12859457, 28482308, 63002463, 137522019, 304819222},  /* hier */
        {2542024, 6734126, 16049869, 36494387, 79581429, 172637393, 378733548}}; /* hier-scan */
    const char *lab[3] = {"courtyard sort", "courtyard hier", "courtyard hier-scan"};
    hs_fit_class want[3] = {HS_FIT_NLOGN, HS_FIT_N, HS_FIT_N};
    hs_err err;
    for (int k = 0; k < 3; k++) {
        hs_fit_choice c;
        hs_fit_exponent e;
        hs_fit_per_n pn;
        CHECK_OK(hs_fit_choose(n, w[k], 7, NULL, &c, &err), &err);
        CHECK_OK(hs_fit_exponent_get(n, w[k], 7, NULL, &e, &err), &err);
        CHECK_OK(hs_fit_per_n_log(n, w[k], 7, NULL, &pn, &err), &err);
        show(lab[k], &c);
        printf("  exponent %.3f [%.3f, %.3f], work/n trend %+d\n", e.k, e.lo, e.hi, pn.trend);
        CHECK_MSG(c.decided && c.best == want[k], "%s: %s", lab[k], hs_fit_class_name(c.best));
        CHECK(c.margin > 10);
        CHECK(e.k > 1.03 && e.k < 1.2 && pn.trend == 1);
    }
}

/* Student t quantiles against the table (two-sided 95% and 99%). */
static void t_quantiles(void) {
    struct {
        double p, df, t;
    } tab[] = {{0.975, 1, 12.7062}, {0.975, 2, 4.3027},  {0.975, 3, 3.1824},
               {0.975, 5, 2.5706},  {0.975, 10, 2.2281}, {0.975, 30, 2.0423},
               {0.995, 4, 4.6041},  {0.995, 20, 2.8453}, {0.975, 1e6, 1.95997}};
    for (size_t i = 0; i < sizeof tab / sizeof tab[0]; i++) {
        double t = hs_fit_t_quantile(tab[i].p, tab[i].df);
        CHECK_MSG(fabs(t - tab[i].t) < 1e-4, "t(%g, %g) = %.6f want %.4f", tab[i].p, tab[i].df, t,
                  tab[i].t);
        CHECK(fabs(hs_fit_t_quantile(1 - tab[i].p, tab[i].df) + t) < 1e-9);
    }
    CHECK(hs_fit_t_quantile(0.5, 3) == 0);
    CHECK(isnan(hs_fit_t_quantile(1, 3)) && isnan(hs_fit_t_quantile(0.9, 0)));
}

static void plot_png(void) {
    if (!hs_plot_available()) {
        printf("skipped: gnuplot is not installed (Debian package gnuplot-nox)\n");
        exit(77);
    }
    double x[4] = {1, 2, 3, 4}, y[4] = {2, 4, 6, 8.5};
    hs_plot_series s = {"work", x, y, 4, 1, 0, 2, 0};
    hs_plot p = {"test", "n", "work", NULL, 0, 0, &s, 1};
    char path[64];
    snprintf(path, sizeof path, "/tmp/hs_test_plot_%ld.png", (long)getpid());
    hs_err err;
    CHECK_OK(hs_plot_write(&p, path, &err), &err);
    FILE *f = fopen(path, "rb");
    CHECK(f != NULL);
    unsigned char sig[8];
    CHECK(fread(sig, 1, 8, f) == 8 && png_sig_cmp(sig, 0, 8) == 0);
    fclose(f);
    remove(path);
    CHECK(hs_plot_write(&p, "/tmp/x.jpg", &err) == HS_ERR_INPUT);
    CHECK(hs_plot_write(&p, "/nonexistent-dir/x.png", &err) == HS_ERR_IO);
}

HS_TEST_MAIN(HS_CASE(linear_exact), HS_CASE(power_slope), HS_CASE(degenerate),
             HS_CASE(classes_exact), HS_CASE(classes_noisy), HS_CASE(nlogn_one_decade),
             HS_CASE(intercept_29n), HS_CASE(const_noise5), HS_CASE(n_vs_nlogn_two_decades),
             HS_CASE(few_points), HS_CASE(bad_input), HS_CASE(exponent_bootstrap),
             HS_CASE(doubling), HS_CASE(per_n), HS_CASE(lazy_two_variables),
             HS_CASE(determinism_json), HS_CASE(real_sweeps), HS_CASE(t_quantiles),
             HS_CASE(plot_png))
