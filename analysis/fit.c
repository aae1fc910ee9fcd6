/* analysis/fit.c: weighted least squares, model choice by AICc, power-law
 * bootstrap, doubling ratios and the two-variable lazy model (fit.h). */
#include "fit.h"
#include "json_out.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAXP 4
#define RSS_FLOOR 1e-18 /* per point: relative residuals of 1e-9 */

/* ==== Student t ======================================================= */

/* Continued fraction of the incomplete beta function (Lentz's method). */
static double betacf(double a, double b, double x) {
    const double tiny = 1e-300;
    double qab = a + b, qap = a + 1, qam = a - 1, c = 1, d = 1 - qab * x / qap;
    if (fabs(d) < tiny) d = tiny;
    d = 1 / d;
    double h = d;
    for (int m = 1; m <= 300; m++) {
        double m2 = 2.0 * m, aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1 + aa * d;
        if (fabs(d) < tiny) d = tiny;
        c = 1 + aa / c;
        if (fabs(c) < tiny) c = tiny;
        d = 1 / d;
        h *= d * c;
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1 + aa * d;
        if (fabs(d) < tiny) d = tiny;
        c = 1 + aa / c;
        if (fabs(c) < tiny) c = tiny;
        d = 1 / d;
        double del = d * c;
        h *= del;
        if (fabs(del - 1) < 1e-15) break;
    }
    return h;
}

/* Regularized incomplete beta I_x(a, b). */
static double betai(double a, double b, double x) {
    if (x <= 0) return 0;
    if (x >= 1) return 1;
    double bt = exp(lgamma(a + b) - lgamma(a) - lgamma(b) + a * log(x) + b * log1p(-x));
    if (x < (a + 1) / (a + b + 2)) return bt * betacf(a, b, x) / a;
    return 1 - bt * betacf(b, a, 1 - x) / b;
}

/* P(T <= t), t >= 0. */
static double t_cdf_pos(double t, double df) {
    return 1 - 0.5 * betai(0.5 * df, 0.5, df / (df + t * t));
}

double hs_fit_t_quantile(double p, double df) {
    if (!(p > 0 && p < 1) || !(df > 0)) return NAN;
    if (p == 0.5) return 0;
    double q = p > 0.5 ? p : 1 - p, lo = 0, hi = 1;
    while (t_cdf_pos(hi, df) < q && hi < 1e12) hi *= 2;
    for (int i = 0; i < 200 && hi - lo > 1e-13 * hi; i++) {
        double mid = 0.5 * (lo + hi);
        if (t_cdf_pos(mid, df) < q)
            lo = mid;
        else
            hi = mid;
    }
    double t = 0.5 * (lo + hi);
    return p > 0.5 ? t : -t;
}

/* ==== weighted least squares core ===================================== */

/* Minimises sum_i w_i (y_i - sum_j X_ij beta_j)^2 for an m x p design
 * (row-major X, p <= MAXP) by Householder QR of the weighted design with
 * unit-norm columns. cov is (X^T W X)^-1 (multiply by sigma^2 for the
 * covariance). Returns 1, or 0 if the design is rank deficient. scratch
 * holds (p + 2) m doubles. */
typedef struct lsq {
    size_t p;
    double beta[MAXP];
    double cov[MAXP][MAXP];
    double rss;
} lsq;

static int lsq_solve(const double *X, const double *y, const double *w, size_t m, size_t p,
                     double *scratch, lsq *o) {
    memset(o, 0, sizeof *o);
    o->p = p;
    if (m < p || p == 0 || p > MAXP) return 0;
    double *A = scratch, *b = scratch + p * m, *v = scratch + (p + 1) * m; /* A column-major */
    double scale[MAXP];
    for (size_t j = 0; j < p; j++) {
        double s = 0;
        for (size_t i = 0; i < m; i++) {
            double a = sqrt(w[i]) * X[i * p + j];
            A[j * m + i] = a;
            s += a * a;
        }
        s = sqrt(s);
        if (!(s > 0) || !isfinite(s)) return 0;
        scale[j] = s;
        for (size_t i = 0; i < m; i++) A[j * m + i] /= s;
    }
    for (size_t i = 0; i < m; i++) b[i] = sqrt(w[i]) * y[i];
    for (size_t j = 0; j < p; j++) {
        double nrm = 0;
        for (size_t i = j; i < m; i++) nrm += A[j * m + i] * A[j * m + i];
        nrm = sqrt(nrm);
        if (nrm < 1e-10) return 0; /* columns have unit norm: rank deficient */
        double alpha = A[j * m + j] > 0 ? -nrm : nrm, vn = 0;
        for (size_t i = j; i < m; i++) v[i] = A[j * m + i];
        v[j] -= alpha;
        for (size_t i = j; i < m; i++) vn += v[i] * v[i];
        if (vn > 0) {
            for (size_t k = j + 1; k <= p; k++) {
                double *col = k < p ? A + k * m : b, s = 0;
                for (size_t i = j; i < m; i++) s += v[i] * col[i];
                s = 2 * s / vn;
                for (size_t i = j; i < m; i++) col[i] -= s * v[i];
            }
        }
        A[j * m + j] = alpha;
        for (size_t i = j + 1; i < m; i++) A[j * m + i] = 0;
    }
    /* R beta' = (Q^T b)[0..p); beta_j = beta'_j / scale_j. */
    double bp[MAXP], Ri[MAXP][MAXP];
    for (size_t jj = p; jj-- > 0;) {
        double s = b[jj];
        for (size_t k = jj + 1; k < p; k++) s -= A[k * m + jj] * bp[k];
        bp[jj] = s / A[jj * m + jj];
    }
    /* R^-1 (upper triangular). */
    memset(Ri, 0, sizeof Ri);
    for (size_t j = 0; j < p; j++) {
        Ri[j][j] = 1 / A[j * m + j];
        for (size_t i = j; i-- > 0;) {
            double s = 0;
            for (size_t k = i + 1; k <= j; k++) s += A[k * m + i] * Ri[k][j];
            Ri[i][j] = -s / A[i * m + i];
        }
    }
    for (size_t j = 0; j < p; j++) {
        o->beta[j] = bp[j] / scale[j];
        for (size_t k = 0; k < p; k++) {
            double s = 0;
            for (size_t l = 0; l < p; l++) s += Ri[j][l] * Ri[k][l];
            o->cov[j][k] = s / (scale[j] * scale[k]);
        }
    }
    double rss = 0;
    for (size_t i = 0; i < m; i++) {
        double f = 0;
        for (size_t j = 0; j < p; j++) f += X[i * p + j] * o->beta[j];
        rss += w[i] * (y[i] - f) * (y[i] - f);
    }
    o->rss = rss;
    return 1;
}

/* AICc of a p-parameter fit on m points (K = p + 1 with the variance). */
static double aicc(double rss, size_t m, size_t p) {
    double K = (double)p + 1;
    if ((double)m <= K + 1) return NAN;
    double r = rss > RSS_FLOOR * m ? rss : RSS_FLOOR * m;
    return m * log(r / m) + 2 * K + 2 * K * (K + 1) / ((double)m - K - 1);
}

/* ==== the old fits ==================================================== */

int hs_fit_linear(const double *x, const double *y, size_t m, hs_fit *o) {
    if (m < 2) return 0;
    /* X (2 m), weights (m), QR scratch (4 m). */
    double *buf = malloc(7 * m * sizeof(double));
    if (!buf) return 0;
    double *X = buf, *w = buf + 2 * m, *scr = buf + 3 * m, my = 0;
    for (size_t i = 0; i < m; i++) {
        X[2 * i] = 1;
        X[2 * i + 1] = x[i];
        w[i] = 1;
        my += y[i];
    }
    my /= (double)m;
    lsq f;
    int ok = lsq_solve(X, y, w, m, 2, scr, &f);
    free(buf);
    if (!ok) return 0;
    double syy = 0;
    for (size_t i = 0; i < m; i++) syy += (y[i] - my) * (y[i] - my);
    o->a = f.beta[0];
    o->b = f.beta[1];
    o->r2 = syy > 0 ? 1 - f.rss / syy : 1.0;
    if (o->r2 < 0) o->r2 = 0;
    o->m = m;
    return 1;
}

int hs_fit_power(const double *x, const double *y, size_t m, hs_fit *o) {
    double *lx = malloc((m ? m : 1) * sizeof(double)), *ly = malloc((m ? m : 1) * sizeof(double));
    if (!lx || !ly) {
        free(lx);
        free(ly);
        return 0;
    }
    size_t k = 0;
    for (size_t i = 0; i < m; i++)
        if (x[i] > 0 && y[i] > 0) {
            lx[k] = log(x[i]);
            ly[k] = log(y[i]);
            k++;
        }
    hs_fit f;
    int ok = hs_fit_linear(lx, ly, k, &f);
    free(lx);
    free(ly);
    if (!ok) return 0;
    o->a = exp(f.a);
    o->b = f.b;
    o->r2 = f.r2;
    o->m = k;
    return 1;
}

/* ==== options and input checks ======================================== */

void hs_fit_opts_default(hs_fit_opts *o) {
    o->margin = 6.0;
    o->flat_tol = 0.25;
    o->conf = 0.95;
    o->boot = 2000;
    o->seed = 1;
}

static hs_status opts_get(const hs_fit_opts *in, hs_fit_opts *o, hs_err *err) {
    if (!in) {
        hs_fit_opts_default(o);
        return HS_OK;
    }
    *o = *in;
    if (!(o->margin > 0) || !isfinite(o->margin))
        return hs_fail(err, HS_ERR_INPUT, "fit: margin must be a positive number (got %g)",
                       o->margin);
    if (!(o->flat_tol > 0) || !isfinite(o->flat_tol))
        return hs_fail(err, HS_ERR_INPUT, "fit: flat tolerance must be a positive number (got %g)",
                       o->flat_tol);
    if (!(o->conf > 0 && o->conf < 1))
        return hs_fail(err, HS_ERR_INPUT, "fit: confidence level must lie in (0, 1) (got %g)",
                       o->conf);
    if (o->boot < 100)
        return hs_fail(err, HS_ERR_INPUT, "fit: at least 100 bootstrap resamples (got %u)",
                       o->boot);
    return HS_OK;
}

static hs_status points_check(const char *what, const double *x, size_t m, int zero_ok,
                              hs_err *err) {
    for (size_t i = 0; i < m; i++)
        if (!isfinite(x[i]) || x[i] < 0 || (!zero_ok && x[i] == 0))
            return hs_fail(err, HS_ERR_INPUT, "fit: point %zu: %s = %g (must be finite and %s)", i,
                           what, x[i], zero_ok ? ">= 0" : "> 0");
    return HS_OK;
}

/* ==== one variable ==================================================== */

static const char *const class_names[HS_FIT_NCLASSES] = {"1",       "log n",     "n",
                                                         "n log n", "n log^2 n", "n^2"};
static const char *const class_keys[HS_FIT_NCLASSES] = {"const",   "log_n",    "n",
                                                        "n_log_n", "n_log2_n", "n2"};

const char *hs_fit_class_name(hs_fit_class c) {
    return (unsigned)c < HS_FIT_NCLASSES ? class_names[c] : "?";
}
const char *hs_fit_class_key(hs_fit_class c) {
    return (unsigned)c < HS_FIT_NCLASSES ? class_keys[c] : "none";
}

double hs_fit_class_term(hs_fit_class c, double n) {
    double l = log2(n);
    switch (c) {
    case HS_FIT_CONST: return 1;
    case HS_FIT_LOG: return l;
    case HS_FIT_N: return n;
    case HS_FIT_NLOGN: return n * l;
    case HS_FIT_NLOG2N: return n * l * l;
    case HS_FIT_N2: return n * n;
    default: return NAN;
    }
}

double hs_fit_class_doubling(hs_fit_class c, double n) {
    return hs_fit_class_term(c, 2 * n) / hs_fit_class_term(c, n);
}

/* Orders candidates by AICc: writes the best and second-best index of
 * aic[0..k) among those with ok[i] (k if none). */
static void best_two(const double *aic, const int *ok, size_t k, size_t *b1, size_t *b2) {
    *b1 = *b2 = k;
    for (size_t i = 0; i < k; i++) {
        if (!ok[i]) continue;
        if (*b1 == k || aic[i] < aic[*b1]) {
            *b2 = *b1;
            *b1 = i;
        } else if (*b2 == k || aic[i] < aic[*b2]) {
            *b2 = i;
        }
    }
}

/* Long (about 130 lines) on purpose: the fits, the growth interval, the
 * Akaike weights and the three decision rules read one scratch buffer and
 * one set of candidates, in the order the rules are documented (fit.h). */
hs_status hs_fit_choose(const double *n, const double *y, size_t m, const hs_fit_opts *opts,
                        hs_fit_choice *out, hs_err *err) {
    memset(out, 0, sizeof *out);
    out->best = out->runner_up = HS_FIT_NCLASSES;
    out->margin = out->flat_bound = NAN;
    out->m = m;
    hs_status st = opts_get(opts, &out->opts, err);
    if (st != HS_OK) return st;
    if ((st = points_check("n", n, m, 0, err)) != HS_OK) return st;
    if ((st = points_check("y", y, m, 0, err)) != HS_OK) return st;
    for (int c = 0; c < HS_FIT_NCLASSES; c++) {
        out->model[c].aicc = out->model[c].growth_lo = out->model[c].growth_hi = NAN;
        out->model[c].a = out->model[c].b = NAN;
    }
    if (m < 2) {
        out->why = "fewer than 2 points";
        return HS_OK;
    }
    double *buf = hs_trymalloc(8 * m * sizeof(double));
    if (!buf) return hs_fail(err, HS_ERR_NOMEM, "out of memory (fit)");
    double *X = buf, *w = buf + 2 * m, *scr = buf + 3 * m; /* 2m + m + 4m */
    double nmin = n[0], nmax = n[0];
    for (size_t i = 0; i < m; i++) {
        w[i] = 1 / (y[i] * y[i]);
        if (n[i] < nmin) nmin = n[i];
        if (n[i] > nmax) nmax = n[i];
    }
    const hs_fit_opts *o = &out->opts;
    double a1 = NAN;
    for (int c = 0; c < HS_FIT_NCLASSES; c++) {
        hs_fit_model *md = &out->model[c];
        size_t p = c == HS_FIT_CONST ? 1 : 2;
        for (size_t i = 0; i < m; i++) {
            X[i * p] = 1;
            if (p == 2) X[i * p + 1] = hs_fit_class_term((hs_fit_class)c, n[i]);
        }
        lsq f;
        if (!lsq_solve(X, y, w, m, p, scr, &f)) continue;
        md->ok = 1;
        md->a = f.beta[0];
        md->b = p == 2 ? f.beta[1] : 0;
        md->rss = f.rss;
        md->rel_rms = sqrt(f.rss / m);
        double s2 = m > p ? f.rss / (double)(m - p) : NAN;
        md->se_a = sqrt(s2 * f.cov[0][0]);
        md->se_b = p == 2 ? sqrt(s2 * f.cov[1][1]) : 0;
        md->aicc = aicc(f.rss, m, p);
        if (c == HS_FIT_CONST) a1 = md->a;
        md->candidate = isfinite(md->aicc) && (c == HS_FIT_CONST || md->b > 0);
    }
    hs_free(buf);
    /* Relative growth over the range and its interval. */
    double flat = 0;
    int flat_known = out->model[HS_FIT_CONST].ok;
    for (int c = 1; c < HS_FIT_NCLASSES; c++) {
        hs_fit_model *md = &out->model[c];
        if (!md->ok || !(a1 > 0)) {
            flat_known = 0;
            continue;
        }
        double dg = hs_fit_class_term((hs_fit_class)c, nmax) -
                    hs_fit_class_term((hs_fit_class)c, nmin);
        double t = m > 2 ? hs_fit_t_quantile(0.5 + 0.5 * o->conf, (double)(m - 2)) : NAN;
        md->growth = md->b * dg / a1;
        md->growth_lo = (md->b - t * md->se_b) * dg / a1;
        md->growth_hi = (md->b + t * md->se_b) * dg / a1;
        if (!isfinite(md->growth_lo) || !isfinite(md->growth_hi)) {
            flat_known = 0;
            continue;
        }
        double e = fmax(fabs(md->growth_lo), fabs(md->growth_hi));
        if (e > flat) flat = e;
    }
    out->flat_bound = flat_known ? flat : NAN;
    /* Akaike weights among the candidates. */
    double aic[HS_FIT_NCLASSES];
    int cand[HS_FIT_NCLASSES];
    for (int c = 0; c < HS_FIT_NCLASSES; c++) {
        aic[c] = out->model[c].aicc;
        cand[c] = out->model[c].candidate;
    }
    size_t b1, b2;
    best_two(aic, cand, HS_FIT_NCLASSES, &b1, &b2);
    if (b1 < HS_FIT_NCLASSES) {
        double sw = 0;
        for (int c = 0; c < HS_FIT_NCLASSES; c++)
            if (cand[c]) sw += exp(-0.5 * (aic[c] - aic[b1]));
        for (int c = 0; c < HS_FIT_NCLASSES; c++)
            out->model[c].weight = cand[c] ? exp(-0.5 * (aic[c] - aic[b1])) / sw : 0;
    }
    if (m < 5) {
        /* Report the best that could be scored; nothing is decided. */
        out->best = (hs_fit_class)b1;
        out->why = "fewer than 5 points: AICc cannot compare the classes";
        return HS_OK;
    }
    out->best = (hs_fit_class)b1;
    out->runner_up = (hs_fit_class)b2;
    if (b1 < HS_FIT_NCLASSES && b2 < HS_FIT_NCLASSES) out->margin = aic[b2] - aic[b1];
    if (b1 == HS_FIT_NCLASSES) {
        out->why = "no class could be fitted";
        return HS_OK;
    }
    /* Rule 2: evident growth. */
    int evident = 0;
    if (cand[HS_FIT_CONST])
        for (int c = 1; c < HS_FIT_NCLASSES; c++)
            if (cand[c] && aic[HS_FIT_CONST] - aic[c] >= o->margin) evident = 1;
    out->growth_evident = evident;
    if (evident) {
        if (b2 == HS_FIT_NCLASSES || out->margin >= o->margin) {
            out->decided = 1;
            out->why = "the best class beats every other by the margin";
        } else {
            out->why = "growth is evident but the runner-up is within the margin";
        }
        return HS_OK;
    }
    /* Rule 3: flat. The runner-up is then the best growth class. */
    size_t g = HS_FIT_NCLASSES;
    for (int c = 1; c < HS_FIT_NCLASSES; c++)
        if (cand[c] && (g == HS_FIT_NCLASSES || aic[c] < aic[g])) g = (size_t)c;
    if (flat_known && flat <= o->flat_tol && cand[HS_FIT_CONST]) {
        out->decided = 1;
        out->best = HS_FIT_CONST;
        out->runner_up = (hs_fit_class)g;
        out->margin = g < HS_FIT_NCLASSES ? aic[g] - aic[HS_FIT_CONST] : NAN;
        out->why = "flat: no class grows by more than the tolerance over the range";
        return HS_OK;
    }
    out->why =
        "no growth class beats 1 by the margin, and the series is not flat within the tolerance";
    return HS_OK;
}

/* ==== power law ======================================================= */

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Percentile of sorted s[0..k) at fraction f (linear interpolation). */
static double percentile(const double *s, size_t k, double f) {
    double pos = f * (double)(k - 1);
    size_t i = (size_t)pos;
    if (i + 1 >= k) return s[k - 1];
    return s[i] + (pos - (double)i) * (s[i + 1] - s[i]);
}

hs_status hs_fit_exponent_get(const double *n, const double *y, size_t m, const hs_fit_opts *opts,
                              hs_fit_exponent *out, hs_err *err) {
    memset(out, 0, sizeof *out);
    out->k = out->c = out->lo = out->hi = NAN;
    hs_fit_opts o;
    hs_status st = opts_get(opts, &o, err);
    if (st != HS_OK) return st;
    if (m < 2) return hs_fail(err, HS_ERR_INPUT, "fit: a power law needs 2 points (got %zu)", m);
    if ((st = points_check("n", n, m, 0, err)) != HS_OK) return st;
    if ((st = points_check("y", y, m, 0, err)) != HS_OK) return st;
    out->m = m;
    out->boot = o.boot;
    out->seed = o.seed;
    /* lx, ly, X (2m), w, scratch (4m), fitted, residuals, bootstrap y:
     * 12 m, plus the bootstrap exponents. */
    double *buf = hs_trymalloc((12 * m + o.boot) * sizeof(double));
    if (!buf) return hs_fail(err, HS_ERR_NOMEM, "out of memory (fit)");
    double *lx = buf, *ly = lx + m, *X = ly + m, *w = X + 2 * m, *scr = w + m, *fit = scr + 4 * m,
           *res = fit + m, *yb = res + m, *ks = yb + m;
    for (size_t i = 0; i < m; i++) {
        lx[i] = log(n[i]);
        ly[i] = log(y[i]);
        X[2 * i] = 1;
        X[2 * i + 1] = lx[i];
        w[i] = 1;
    }
    lsq f;
    if (!lsq_solve(X, ly, w, m, 2, scr, &f)) {
        hs_free(buf);
        return hs_fail(err, HS_ERR_INPUT, "fit: all %zu points have the same n", m);
    }
    out->k = f.beta[1];
    out->c = exp(f.beta[0]);
    if (m < 3) {
        hs_free(buf);
        return HS_OK;
    }
    /* Leverage-corrected, centred residuals (Davison & Hinkley 1997,
     * algorithm 6.3): r_i / sqrt(1 - h_ii). */
    double mean = 0;
    for (size_t i = 0; i < m; i++) {
        fit[i] = f.beta[0] + f.beta[1] * lx[i];
        double h = f.cov[0][0] + 2 * lx[i] * f.cov[0][1] + lx[i] * lx[i] * f.cov[1][1];
        double r = ly[i] - fit[i];
        res[i] = h < 1 - 1e-12 ? r / sqrt(1 - h) : 0;
        mean += res[i];
    }
    mean /= (double)m;
    for (size_t i = 0; i < m; i++) res[i] -= mean;
    hs_rng rng;
    hs_rng_seed(&rng, o.seed);
    for (unsigned b = 0; b < o.boot; b++) {
        for (size_t i = 0; i < m; i++) yb[i] = fit[i] + res[hs_rng_below(&rng, (uint32_t)m)];
        lsq g;
        ks[b] = lsq_solve(X, yb, w, m, 2, scr, &g) ? g.beta[1] : out->k;
    }
    qsort(ks, o.boot, sizeof *ks, cmp_double);
    out->lo = percentile(ks, o.boot, 0.5 - 0.5 * o.conf);
    out->hi = percentile(ks, o.boot, 0.5 + 0.5 * o.conf);
    hs_free(buf);
    return HS_OK;
}

/* ==== doubling ratios and work per element ============================ */

size_t hs_fit_doubling(const double *n, const double *y, size_t m, double *ratio) {
    if (m < 2) return 0;
    for (size_t i = 0; i < m; i++) {
        if (!(isfinite(n[i]) && n[i] > 0 && isfinite(y[i]) && y[i] > 0)) return 0;
        if (i && !(n[i] > n[i - 1])) return 0;
    }
    for (size_t i = 0; i + 1 < m; i++)
        ratio[i] = exp(log(y[i + 1] / y[i]) * log(2.0) / log(n[i + 1] / n[i]));
    return m - 1;
}

hs_status hs_fit_per_n_log(const double *n, const double *y, size_t m, const hs_fit_opts *opts,
                           hs_fit_per_n *out, hs_err *err) {
    memset(out, 0, sizeof *out);
    out->a = out->b = out->se_b = out->lo = out->hi = out->rel = out->rel_lo = out->rel_hi = NAN;
    hs_fit_opts o;
    hs_status st = opts_get(opts, &o, err);
    if (st != HS_OK) return st;
    if (m < 3)
        return hs_fail(err, HS_ERR_INPUT, "fit: work per element needs 3 points (got %zu)", m);
    if ((st = points_check("n", n, m, 0, err)) != HS_OK) return st;
    if ((st = points_check("y", y, m, 0, err)) != HS_OK) return st;
    out->m = m;
    double *buf = hs_trymalloc(8 * m * sizeof(double));
    if (!buf) return hs_fail(err, HS_ERR_NOMEM, "out of memory (fit)");
    double *X = buf, *w = X + 2 * m, *yn = w + m, *scr = yn + m;
    double lmid = 0;
    for (size_t i = 0; i < m; i++) {
        yn[i] = y[i] / n[i];
        X[2 * i] = 1;
        X[2 * i + 1] = log2(n[i]);
        w[i] = 1 / (yn[i] * yn[i]);
        lmid += X[2 * i + 1];
    }
    lmid /= (double)m;
    lsq f;
    int ok = lsq_solve(X, yn, w, m, 2, scr, &f);
    hs_free(buf);
    if (!ok) return hs_fail(err, HS_ERR_INPUT, "fit: all %zu points have the same n", m);
    double t = hs_fit_t_quantile(0.5 + 0.5 * o.conf, (double)(m - 2));
    out->a = f.beta[0];
    out->b = f.beta[1];
    out->se_b = sqrt(f.rss / (double)(m - 2) * f.cov[1][1]);
    out->lo = out->b - t * out->se_b;
    out->hi = out->b + t * out->se_b;
    double mid = out->a + out->b * lmid;
    if (mid > 0) {
        out->rel = out->b / mid;
        out->rel_lo = out->lo / mid;
        out->rel_hi = out->hi / mid;
    }
    /* Beyond rounding: exact O(n) data give b ~ 1e-17, not a trend. */
    out->trend = out->rel_lo > 1e-9 ? 1 : (out->rel_hi < -1e-9 ? -1 : 0);
    return HS_OK;
}

/* ==== two variables =================================================== */

static const char *const lazy_names[HS_FIT_LAZY_NCLASSES] = {"v", "v + log n", "v + n",
                                                             "v + n log n"};
static const char *const lazy_keys[HS_FIT_LAZY_NCLASSES] = {"v", "v_log_n", "v_n", "v_n_log_n"};

const char *hs_fit_lazy_name(hs_fit_lazy_class c) {
    return (unsigned)c < HS_FIT_LAZY_NCLASSES ? lazy_names[c] : "?";
}
const char *hs_fit_lazy_key(hs_fit_lazy_class c) {
    return (unsigned)c < HS_FIT_LAZY_NCLASSES ? lazy_keys[c] : "none";
}

static double lazy_term(hs_fit_lazy_class c, double n) {
    switch (c) {
    case HS_FIT_LAZY_V_LOGN: return log2(n);
    case HS_FIT_LAZY_V_N: return n;
    case HS_FIT_LAZY_V_NLOGN: return n * log2(n);
    default: return 0;
    }
}

hs_status hs_fit_lazy_choose(const double *v, const double *n, const double *y, size_t m,
                             const hs_fit_opts *opts, hs_fit_lazy *out, hs_err *err) {
    memset(out, 0, sizeof *out);
    out->best = out->runner_up = HS_FIT_LAZY_NCLASSES;
    out->margin = out->margin_vlogn = NAN;
    out->m = m;
    hs_status st = opts_get(opts, &out->opts, err);
    if (st != HS_OK) return st;
    if ((st = points_check("v", v, m, 1, err)) != HS_OK) return st;
    if ((st = points_check("n", n, m, 0, err)) != HS_OK) return st;
    if ((st = points_check("y", y, m, 0, err)) != HS_OK) return st;
    out->nterm_bound = NAN;
    for (int c = 0; c < HS_FIT_LAZY_NCLASSES; c++)
        out->model[c].aicc = out->model[c].growth_lo = out->model[c].growth_hi = NAN;
    if (m < 3) {
        out->why = "fewer than 3 points";
        return HS_OK;
    }
    double *buf = hs_trymalloc(9 * m * sizeof(double));
    if (!buf) return hs_fail(err, HS_ERR_NOMEM, "out of memory (fit)");
    double *X = buf, *w = X + 3 * m, *scr = w + m; /* 3m + m + 5m */
    double nmin = n[0], nmax = n[0], ymean = 0;
    for (size_t i = 0; i < m; i++) {
        w[i] = 1 / (y[i] * y[i]);
        nmin = n[i] < nmin ? n[i] : nmin;
        nmax = n[i] > nmax ? n[i] : nmax;
        ymean += y[i] / (double)m;
    }
    out->nterm_bound = 0;
    double aic[HS_FIT_LAZY_NCLASSES];
    int cand[HS_FIT_LAZY_NCLASSES];
    for (int c = 0; c < HS_FIT_LAZY_NCLASSES; c++) {
        hs_fit_lazy_model *md = &out->model[c];
        size_t p = c == HS_FIT_LAZY_V ? 2 : 3;
        for (size_t i = 0; i < m; i++) {
            X[i * p] = 1;
            X[i * p + 1] = v[i];
            if (p == 3) X[i * p + 2] = lazy_term((hs_fit_lazy_class)c, n[i]);
        }
        lsq f;
        aic[c] = NAN;
        cand[c] = 0;
        if (!lsq_solve(X, y, w, m, p, scr, &f)) continue;
        md->ok = 1;
        double s2 = m > p ? f.rss / (double)(m - p) : NAN;
        for (size_t j = 0; j < p; j++) {
            md->coef[j] = f.beta[j];
            md->se[j] = sqrt(s2 * f.cov[j][j]);
        }
        md->rss = f.rss;
        md->rel_rms = sqrt(f.rss / m);
        md->aicc = aic[c] = aicc(f.rss, m, p);
        md->candidate = cand[c] = isfinite(md->aicc) && (p == 2 || md->coef[2] > 0);
        if (p == 3 && m > 3) {
            double dh = lazy_term((hs_fit_lazy_class)c, nmax) -
                        lazy_term((hs_fit_lazy_class)c, nmin);
            double t = hs_fit_t_quantile(0.5 + 0.5 * out->opts.conf, (double)(m - 3));
            md->growth = md->coef[2] * dh / ymean;
            md->growth_lo = (md->coef[2] - t * md->se[2]) * dh / ymean;
            md->growth_hi = (md->coef[2] + t * md->se[2]) * dh / ymean;
            if (c >= HS_FIT_LAZY_V_N) {
                double e = fmax(fabs(md->growth_lo), fabs(md->growth_hi));
                out->nterm_bound = isfinite(e) && isfinite(out->nterm_bound)
                                       ? fmax(out->nterm_bound, e)
                                       : NAN;
            }
        }
    }
    hs_free(buf);
    if (!out->model[HS_FIT_LAZY_V_N].ok || !out->model[HS_FIT_LAZY_V_NLOGN].ok || m <= 3)
        out->nterm_bound = NAN;
    size_t b1, b2;
    best_two(aic, cand, HS_FIT_LAZY_NCLASSES, &b1, &b2);
    if (b1 < HS_FIT_LAZY_NCLASSES) {
        double sw = 0;
        for (int c = 0; c < HS_FIT_LAZY_NCLASSES; c++)
            if (cand[c]) sw += exp(-0.5 * (aic[c] - aic[b1]));
        for (int c = 0; c < HS_FIT_LAZY_NCLASSES; c++)
            out->model[c].weight = cand[c] ? exp(-0.5 * (aic[c] - aic[b1])) / sw : 0;
    }
    /* O(v + log n) against a term in n: the best of each group. */
    double good = NAN, bad = NAN;
    for (int c = 0; c < HS_FIT_LAZY_NCLASSES; c++) {
        if (!cand[c]) continue;
        double *g = c <= HS_FIT_LAZY_V_LOGN ? &good : &bad;
        if (isnan(*g) || aic[c] < *g) *g = aic[c];
    }
    /* A group with no candidate (its n-term came out <= 0) loses by
     * nothing: report the margin only when both groups scored. */
    out->margin_vlogn = bad - good;
    if (m < 6) {
        out->why = "fewer than 6 points: AICc cannot compare the models";
        out->margin_vlogn = NAN;
        return HS_OK;
    }
    out->best = (hs_fit_lazy_class)b1;
    out->runner_up = (hs_fit_lazy_class)b2;
    if (b1 == HS_FIT_LAZY_NCLASSES) {
        out->why = "no model could be fitted";
        return HS_OK;
    }
    if (b2 < HS_FIT_LAZY_NCLASSES) out->margin = aic[b2] - aic[b1];
    if (b2 == HS_FIT_LAZY_NCLASSES || out->margin >= out->opts.margin) {
        out->decided = 1;
        out->why = "the best model beats every other by the margin";
    } else {
        out->why = "the runner-up is within the margin";
    }
    return HS_OK;
}

/* ==== output ========================================================== */

static void jkey(FILE *f, const char *k, int first) {
    if (!first) fputc(',', f);
    hs_json_str_or_null(f, k);
    fputc(':', f);
}

void hs_fit_choice_print(const hs_fit_choice *c, FILE *f, int indent) {
    if (c->decided)
        fprintf(f, "%*sclass %s (decided: %s", indent, "", hs_fit_class_name(c->best), c->why);
    else
        fprintf(f, "%*sclass cannot decide (best %s: %s", indent, "",
                c->best < HS_FIT_NCLASSES ? hs_fit_class_name(c->best) : "none", c->why);
    if (c->runner_up < HS_FIT_NCLASSES)
        fprintf(f, "; runner-up %s, AICc margin %.3g of %.3g", hs_fit_class_name(c->runner_up),
                c->margin, c->opts.margin);
    fprintf(f, "; flat bound %.3g of %.3g; %zu points)\n", c->flat_bound, c->opts.flat_tol, c->m);
    for (int k = 0; k < HS_FIT_NCLASSES; k++) {
        const hs_fit_model *md = &c->model[k];
        if (!md->ok) {
            fprintf(f, "%*s  %-10s not fitted\n", indent, "", hs_fit_class_name((hs_fit_class)k));
            continue;
        }
        fprintf(f,
                "%*s  %-10s y = %.6g + %.6g g   rel. rms %.3g  AICc %.4g  weight %.3f  growth %.3g "
                "[%.3g, %.3g]%s\n",
                indent, "", hs_fit_class_name((hs_fit_class)k), md->a, md->b, md->rel_rms, md->aicc,
                md->weight, md->growth, md->growth_lo, md->growth_hi,
                md->candidate ? "" : "  (not a candidate)");
    }
}

void hs_fit_choice_json(const hs_fit_choice *c, FILE *f) {
    fputc('{', f);
    jkey(f, "points", 1);
    fprintf(f, "%zu", c->m);
    jkey(f, "decided", 0);
    fputs(c->decided ? "true" : "false", f);
    jkey(f, "class", 0);
    hs_json_str_or_null(f, (c->decided) ? hs_fit_class_key(c->best) : NULL);
    jkey(f, "best", 0);
    hs_json_str_or_null(f, (c->best < HS_FIT_NCLASSES) ? hs_fit_class_key(c->best) : NULL);
    jkey(f, "runner_up", 0);
    hs_json_str_or_null(f,
                        (c->runner_up < HS_FIT_NCLASSES) ? hs_fit_class_key(c->runner_up) : NULL);
    jkey(f, "margin", 0);
    hs_json_num(f, c->margin);
    jkey(f, "margin_needed", 0);
    hs_json_num(f, c->opts.margin);
    jkey(f, "growth_evident", 0);
    fputs(c->growth_evident ? "true" : "false", f);
    jkey(f, "flat_bound", 0);
    hs_json_num(f, c->flat_bound);
    jkey(f, "flat_tol", 0);
    hs_json_num(f, c->opts.flat_tol);
    jkey(f, "why", 0);
    hs_json_str_or_null(f, c->why ? c->why : "");
    jkey(f, "models", 0);
    fputc('{', f);
    for (int k = 0; k < HS_FIT_NCLASSES; k++) {
        const hs_fit_model *md = &c->model[k];
        jkey(f, hs_fit_class_key((hs_fit_class)k), k == 0);
        fputc('{', f);
        jkey(f, "fitted", 1);
        fputs(md->ok ? "true" : "false", f);
        jkey(f, "candidate", 0);
        fputs(md->candidate ? "true" : "false", f);
        jkey(f, "a", 0);
        hs_json_num(f, md->ok ? md->a : NAN);
        jkey(f, "b", 0);
        hs_json_num(f, md->ok ? md->b : NAN);
        jkey(f, "rel_rms", 0);
        hs_json_num(f, md->ok ? md->rel_rms : NAN);
        jkey(f, "aicc", 0);
        hs_json_num(f, md->aicc);
        jkey(f, "weight", 0);
        hs_json_num(f, md->weight);
        fputc('}', f);
    }
    fputs("}}", f);
}

void hs_fit_lazy_print(const hs_fit_lazy *c, FILE *f, int indent) {
    if (c->decided)
        fprintf(f, "%*smodel %s (decided: %s", indent, "", hs_fit_lazy_name(c->best), c->why);
    else
        fprintf(f, "%*smodel cannot decide (best %s: %s", indent, "",
                c->best < HS_FIT_LAZY_NCLASSES ? hs_fit_lazy_name(c->best) : "none", c->why);
    if (c->runner_up < HS_FIT_LAZY_NCLASSES)
        fprintf(f, "; runner-up %s, AICc margin %.3g of %.3g", hs_fit_lazy_name(c->runner_up),
                c->margin, c->opts.margin);
    fprintf(f,
            "; O(v + log n) ahead of a term in n by %.3g; a term in n moves y by at most %.3g "
            "over the range; %zu points)\n",
            c->margin_vlogn, c->nterm_bound, c->m);
    for (int k = 0; k < HS_FIT_LAZY_NCLASSES; k++) {
        const hs_fit_lazy_model *md = &c->model[k];
        if (!md->ok) {
            fprintf(f, "%*s  %-12s not fitted\n", indent, "",
                    hs_fit_lazy_name((hs_fit_lazy_class)k));
            continue;
        }
        fprintf(
            f,
            "%*s  %-12s y = %.6g + %.6g v + %.6g h(n)   rel. rms %.3g  AICc %.4g  weight %.3f%s\n",
            indent, "", hs_fit_lazy_name((hs_fit_lazy_class)k), md->coef[0], md->coef[1],
            md->coef[2], md->rel_rms, md->aicc, md->weight,
            md->candidate ? "" : "  (not a candidate)");
    }
}

void hs_fit_lazy_json(const hs_fit_lazy *c, FILE *f) {
    fputc('{', f);
    jkey(f, "points", 1);
    fprintf(f, "%zu", c->m);
    jkey(f, "decided", 0);
    fputs(c->decided ? "true" : "false", f);
    jkey(f, "model", 0);
    hs_json_str_or_null(f, (c->decided) ? hs_fit_lazy_key(c->best) : NULL);
    jkey(f, "best", 0);
    hs_json_str_or_null(f, (c->best < HS_FIT_LAZY_NCLASSES) ? hs_fit_lazy_key(c->best) : NULL);
    jkey(f, "runner_up", 0);
    hs_json_str_or_null(f, (c->runner_up < HS_FIT_LAZY_NCLASSES) ? hs_fit_lazy_key(c->runner_up)
                                                                 : NULL);
    jkey(f, "margin", 0);
    hs_json_num(f, c->margin);
    jkey(f, "margin_needed", 0);
    hs_json_num(f, c->opts.margin);
    jkey(f, "margin_v_log_n", 0);
    hs_json_num(f, c->margin_vlogn);
    jkey(f, "n_term_bound", 0);
    hs_json_num(f, c->nterm_bound);
    jkey(f, "why", 0);
    hs_json_str_or_null(f, c->why ? c->why : "");
    jkey(f, "models", 0);
    fputc('{', f);
    for (int k = 0; k < HS_FIT_LAZY_NCLASSES; k++) {
        const hs_fit_lazy_model *md = &c->model[k];
        jkey(f, hs_fit_lazy_key((hs_fit_lazy_class)k), k == 0);
        fputc('{', f);
        jkey(f, "fitted", 1);
        fputs(md->ok ? "true" : "false", f);
        jkey(f, "candidate", 0);
        fputs(md->candidate ? "true" : "false", f);
        const char *names[3] = {"a", "b_v", "c_n"};
        for (int j = 0; j < 3; j++) {
            jkey(f, names[j], 0);
            hs_json_num(f, md->ok ? md->coef[j] : NAN);
        }
        jkey(f, "rel_rms", 0);
        hs_json_num(f, md->ok ? md->rel_rms : NAN);
        jkey(f, "aicc", 0);
        hs_json_num(f, md->aicc);
        jkey(f, "weight", 0);
        hs_json_num(f, md->weight);
        fputc('}', f);
    }
    fputs("}}", f);
}
