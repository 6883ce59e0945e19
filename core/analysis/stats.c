/* Blocking error analysis and the bounded sample series; the method is described in
 * stats.h. */
#include "stats.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_fit.h>

#include "error.h"

/* Levels with fewer blocks take no part in Jonsson's test: with 2 blocks the lag-1
 * correlation is -1/2 whatever the data, with 3 it is hardly better. */
#define RH_BLOCK_TEST_MIN 4
/* False-alarm rate of the test for uncorrelated block means. */
#define RH_BLOCK_ALPHA 0.05

void rh_block_init(rh_block *b)
{
    memset(b, 0, sizeof *b);
}

void rh_block_reset(rh_block *b)
{
    rh_block_init(b);
}

int rh_block_add(rh_block *b, double x)
{
    if (!isfinite(x)) return RH_EINVAL;
    if (b->count == 0) b->shift = x;
    b->count++;
    double v = x - b->shift;
    for (int k = 0; k < RH_BLOCK_LEVELS; k++) {
        rh_block_lvl *l = &b->lev[k];
        double prev = l->last;
        if (l->n == 0)
            l->first = v;
        else
            l->sumlag += prev * v;
        l->n++;
        l->sum += v;
        l->sumsq += v * v;
        l->last = v;
        /* An odd count leaves this block waiting for its partner. */
        if (l->n & 1) break;
        v = 0.5 * (prev + v);
    }
    return 0;
}

/* Mean, population variance and lag-1 autocorrelation of the block means of one level. */
static void level_moments(const rh_block_lvl *l, double *mean, double *var, double *rho)
{
    double n = (double)l->n;
    double m = l->sum / n;
    double v = l->sumsq / n - m * m;
    if (v < 0) v = 0;
    /* sum_{i<n-1} (b_i - m)(b_{i+1} - m), expanded in the stored sums */
    double g = l->sumlag - m * (2 * l->sum - l->first - l->last) + (n - 1) * m * m;
    *mean = m;
    *var = v;
    *rho = v > 0 ? (g / n) / v : 0;
}

/* Standard error of the mean from the blocks of one level (n >= 2). */
static double level_err(const rh_block_lvl *l)
{
    double m, v, rho;
    level_moments(l, &m, &v, &rho);
    double n = (double)l->n;
    return sqrt(v / (n - 1));
}

int rh_block_level_stats(const rh_block *b, int k, uint64_t *nblocks, double *err, double *err_err,
                         double *rho1)
{
    if (k < 0 || k >= RH_BLOCK_LEVELS || b->lev[k].n < 2) return RH_ERANGE;
    const rh_block_lvl *l = &b->lev[k];
    double m, v, rho;
    level_moments(l, &m, &v, &rho);
    double e = sqrt(v / ((double)l->n - 1));
    if (nblocks) *nblocks = l->n;
    if (err) *err = e;
    if (err_err) *err_err = e / sqrt(2.0 * ((double)l->n - 1));
    if (rho1) *rho1 = rho;
    return 0;
}

/* ---- the blocking curve of a short series ------------------------------------------
 *
 * With an exponential autocorrelation rho_j = r^j (r = exp(-1/tau)), the variance of the mean
 * of M consecutive samples is sigma^2 R(M)/M with
 *     R(M) = 1 + 2 sum_{j<M} (1 - j/M) r^j = (1+r)/(1-r) - 2r(1-r^M)/(M(1-r)^2),
 * and the sample variance of the n block means of size B at a level, about their own mean
 * (that of the N = nB samples they cover), has expectation
 *     E[s^2] = sigma^2 n/(n-1) (R(B)/B - R(N)/N).
 * Both ways a short series fools blocking are in this: block means still correlated (R(B)/B
 * short of its plateau) and the subtracted mean of few correlated blocks (the R(N)/N term).
 * tau and sigma^2 are fitted to ln s^2 of every level with RH_BLOCK_TEST_MIN blocks or more
 * (weights (n-1)/2, the inverse variance of ln s^2, which is also shifted by its bias
 * 1/(n-1)); sigma^2 is profiled out, tau found on a log grid.  The error of the mean is then
 * sigma sqrt(R(count)/count). */

static double ar_R(double r, double M)
{
    if (M <= 1) return 1;
    if (r < 1e-300) return 1;
    double q = 1 - r;
    /* r^M for large M, and the 1 - r^M difference, without cancellation */
    double rM = exp(M * log(r));
    return (1 + r) / q - 2 * r * (1 - rM) / (M * q * q);
}

/* Expected s^2 / sigma^2 at a level of n blocks of B samples. */
static double ar_level(double r, double n, double B)
{
    double N = n * B;
    double v = ar_R(r, B) / B - ar_R(r, N) / N;
    return n / (n - 1) * v;
}

/* Profiled chi^2 of ln s^2 against the model at tau = e^lt; *ls2 gets ln sigma^2.
 * INFINITY where the model is not positive at some level. */
static double fit_chi2(const double *ls, const double *w, const double *nb, const double *bs, int K,
                       double lt, double *ls2)
{
    double r = exp(-exp(-lt)), lf[RH_BLOCK_LEVELS], sw = 0, swd = 0;
    for (int k = 0; k < K; k++) {
        double f = ar_level(r, nb[k], bs[k]);
        if (!(f > 0)) return INFINITY;
        lf[k] = log(f);
        sw += w[k];
        swd += w[k] * (ls[k] - lf[k]);
    }
    double a = swd / sw, chi2 = 0;
    for (int k = 0; k < K; k++) {
        double d = ls[k] - a - lf[k];
        chi2 += w[k] * d * d;
    }
    *ls2 = a;
    return chi2;
}

/* Returns the fitted error of the mean (0 when there is nothing to fit) and tau. */
static double blocking_fit(const rh_block *b, double *tau_out)
{
    double ls[RH_BLOCK_LEVELS], w[RH_BLOCK_LEVELS], nb[RH_BLOCK_LEVELS], bs[RH_BLOCK_LEVELS];
    int K = 0;
    for (int k = 0; k < RH_BLOCK_LEVELS; k++) {
        const rh_block_lvl *l = &b->lev[k];
        if (l->n < RH_BLOCK_TEST_MIN) break;
        double m, v, rho;
        level_moments(l, &m, &v, &rho);
        double n = (double)l->n;
        double s2 = v * n / (n - 1);
        if (!(s2 > 0)) return 0;
        ls[K] = log(s2) + 1 / (n - 1);
        w[K] = 0.5 * (n - 1);
        nb[K] = n;
        bs[K] = ldexp(1.0, k);
        K++;
    }
    *tau_out = 0;
    if (K < 2) return 0;
    double count = (double)b->count;
    /* tau up to the length of the series: beyond it the series cannot tell tau from
     * infinity, and the fitted sigma^2 (and the error) would grow without bound */
    double lt0 = log(0.05), lt1 = log(count);
    if (!(lt1 > lt0)) return 0;
    /* a coarse log grid of 64 points, then golden-section search in the bracket around the
     * best node (the profiled chi^2 is smooth in ln tau) */
    enum { G = 64 };
    double best = INFINITY, best_lt = lt0, ls2;
    for (int g = 0; g < G; g++) {
        double lt = lt0 + (lt1 - lt0) * g / (G - 1);
        double c2 = fit_chi2(ls, w, nb, bs, K, lt, &ls2);
        if (c2 < best) best = c2, best_lt = lt;
    }
    if (!isfinite(best)) return 0;
    double h = (lt1 - lt0) / (G - 1), lo = best_lt - h, hi = best_lt + h;
    if (lo < lt0) lo = lt0;
    if (hi > lt1) hi = lt1;
    const double gr = 0.6180339887498949;
    double x1 = hi - gr * (hi - lo), x2 = lo + gr * (hi - lo);
    double f1 = fit_chi2(ls, w, nb, bs, K, x1, &ls2), f2 = fit_chi2(ls, w, nb, bs, K, x2, &ls2);
    for (int it = 0; it < 30; it++) {
        if (f1 < f2) {
            hi = x2, x2 = x1, f2 = f1;
            x1 = hi - gr * (hi - lo);
            f1 = fit_chi2(ls, w, nb, bs, K, x1, &ls2);
        } else {
            lo = x1, x1 = x2, f1 = f2;
            x2 = lo + gr * (hi - lo);
            f2 = fit_chi2(ls, w, nb, bs, K, x2, &ls2);
        }
    }
    double lt = f1 < f2 ? x1 : x2, c2 = f1 < f2 ? f1 : f2;
    if (!(c2 <= best)) lt = best_lt;
    fit_chi2(ls, w, nb, bs, K, lt, &ls2);
    double tau = exp(lt);
    *tau_out = tau;
    return sqrt(exp(ls2) * ar_R(exp(-1 / tau), count) / count);
}

int rh_block_result(const rh_block *b, rh_block_res *out)
{
    memset(out, 0, sizeof *out);
    out->n = b->count;
    out->block_size = 1;
    if (b->count == 0) return RH_ESTATE;
    const rh_block_lvl *l0 = &b->lev[0];
    out->mean = b->shift + l0->sum / (double)l0->n;
    out->nblocks = l0->n;
    if (b->count < 2) return RH_ESTATE;

    double n = (double)l0->n;
    double m0, v0, r0;
    level_moments(l0, &m0, &v0, &r0);
    out->var = v0 * n / (n - 1);
    out->err_naive = sqrt(out->var / n);

    int top = -1;    /* highest level taking part in the test */
    int last_ok = 0; /* highest level with enough blocks for a fallback error */
    double term[RH_BLOCK_LEVELS];
    for (int k = 0; k < RH_BLOCK_LEVELS; k++) {
        const rh_block_lvl *l = &b->lev[k];
        if (l->n >= RH_BLOCK_FALLBACK_BLOCKS) last_ok = k;
        if (l->n < RH_BLOCK_TEST_MIN) break;
        double m, v, rho;
        level_moments(l, &m, &v, &rho);
        term[k] = (double)l->n * rho * rho;
        top = k;
    }

    int chosen = -1;
    if (top >= 0) {
        /* M_j for j = top..0, accumulated from the top; keep the smallest j that passes. */
        double M = 0;
        int pass[RH_BLOCK_LEVELS];
        for (int j = top; j >= 0; j--) {
            M += term[j];
            pass[j] = M < gsl_cdf_chisq_Pinv(1 - RH_BLOCK_ALPHA, (double)(top - j + 1));
        }
        for (int j = 0; j <= top; j++) {
            if (pass[j]) {
                chosen = j;
                break;
            }
        }
    }

    /* The test accepts the first level whose residual correlation is merely undetectable,
     * |rho| < ~2/sqrt(n), which can still bias the variance by ~4/sqrt(n); one doubling
     * more halves what is left, for a sqrt(2) larger error of the error. */
    int level;
    if (chosen >= 0 && chosen + 1 < RH_BLOCK_LEVELS &&
        b->lev[chosen + 1].n >= RH_BLOCK_MIN_BLOCKS) {
        level = chosen + 1;
        out->converged = 1;
    } else {
        level = last_ok;
        out->converged = 0;
    }
    const rh_block_lvl *l = &b->lev[level];
    out->level = level;
    out->block_size = (uint64_t)1 << level;
    out->nblocks = l->n;
    out->err = level_err(l);
    out->err_blocking = out->err;
    out->err_err = out->err / sqrt(2.0 * ((double)l->n - 1));
    {
        /* Even where the test passes, the level it picks still carries a small residual
         * correlation and its mean subtraction (~5% low in variance at n/tau_int ~ 200);
         * the fitted curve accounts for both.  The larger of the two is reported. */
        double tau = 0, e = blocking_fit(b, &tau);
        out->tau_fit = tau;
        if (e > out->err) {
            /* the relative error of the fitted error is at least that of the top levels it
             * rests on, which hold ~RH_BLOCK_FALLBACK_BLOCKS blocks */
            out->err_err *= e / out->err;
            out->err = e;
        }
    }
    out->tau_int =
        out->err_naive > 0 ? 0.5 * (out->err / out->err_naive) * (out->err / out->err_naive) : 0.5;
    return 0;
}

/* ---- pairs of series ------------------------------------------------------------- */

int rh_block_cross_add(rh_block_cross *c, const rh_block *x, const rh_block *y, double xv,
                       double yv)
{
    if (!isfinite(xv) || !isfinite(yv)) return RH_EINVAL;
    double vx = xv - (x->count ? x->shift : xv), vy = yv - (y->count ? y->shift : yv);
    c->count++;
    for (int k = 0; k < RH_BLOCK_LEVELS; k++) {
        const rh_block_lvl *lx = &x->lev[k], *ly = &y->lev[k];
        rh_block_xlvl *l = &c->lev[k];
        double px = lx->last, py = ly->last;
        if (lx->n > 0) {
            l->lagxy += px * vy;
            l->lagyx += py * vx;
        }
        l->sumxy += vx * vy;
        /* as in rh_block_add: the level's count becomes n+1; odd leaves the block pending */
        if ((lx->n + 1) & 1) break;
        vx = 0.5 * (px + vx);
        vy = 0.5 * (py + vy);
    }
    return 0;
}

int rh_block_combine(const rh_block *x, const rh_block *y, const rh_block_cross *c, double a,
                     double b, rh_block *out)
{
    rh_block_init(out);
    if (x->count != y->count || c->count != x->count) return RH_ESTATE;
    out->count = x->count;
    out->shift = a * x->shift + b * y->shift;
    for (int k = 0; k < RH_BLOCK_LEVELS; k++) {
        const rh_block_lvl *lx = &x->lev[k], *ly = &y->lev[k];
        const rh_block_xlvl *lc = &c->lev[k];
        rh_block_lvl *l = &out->lev[k];
        if (lx->n != ly->n) return RH_ESTATE;
        l->n = lx->n;
        l->sum = a * lx->sum + b * ly->sum;
        l->sumsq = a * a * lx->sumsq + 2 * a * b * lc->sumxy + b * b * ly->sumsq;
        l->sumlag = a * a * lx->sumlag + a * b * (lc->lagxy + lc->lagyx) + b * b * ly->sumlag;
        l->first = a * lx->first + b * ly->first;
        l->last = a * lx->last + b * ly->last;
    }
    return 0;
}

int rh_block_ratio(const rh_block *x, const rh_block *y, const rh_block_cross *c, rh_block_res *out)
{
    memset(out, 0, sizeof *out);
    out->n = x->count;
    if (x->count == 0 || y->count == 0) return RH_ESTATE;
    double mx = x->shift + x->lev[0].sum / (double)x->lev[0].n;
    double my = y->shift + y->lev[0].sum / (double)y->lev[0].n;
    if (!(my != 0)) return RH_ESTATE;
    double R = mx / my;
    rh_block u;
    int rc = rh_block_combine(x, y, c, 1 / my, -R / my, &u);
    if (rc == 0) rc = rh_block_result(&u, out);
    out->mean = R;
    return rc;
}

/* ---- bounded series ---------------------------------------------------------------- */

int rh_series_init(rh_series *s, size_t capacity)
{
    memset(s, 0, sizeof *s);
    if (capacity == 0 || capacity > SIZE_MAX / sizeof(double)) return RH_EINVAL;
    s->strain = malloc(capacity * sizeof(double));
    s->value = malloc(capacity * sizeof(double));
    if (!s->strain || !s->value) {
        rh_series_free(s);
        return RH_ENOMEM;
    }
    s->cap = capacity;
    return 0;
}

void rh_series_free(rh_series *s)
{
    free(s->strain);
    free(s->value);
    memset(s, 0, sizeof *s);
}

void rh_series_clear(rh_series *s)
{
    s->head = 0;
    s->n = 0;
    s->total = 0;
}

int rh_series_push(rh_series *s, double strain, double value)
{
    if (s->cap == 0) return RH_ESTATE;
    if (!isfinite(strain) || !isfinite(value)) return RH_EINVAL;
    size_t slot;
    if (s->n < s->cap) {
        slot = s->head + s->n;
        if (slot >= s->cap) slot -= s->cap;
        s->n++;
    } else {
        slot = s->head;
        s->head = s->head + 1 == s->cap ? 0 : s->head + 1;
    }
    s->strain[slot] = strain;
    s->value[slot] = value;
    s->total++;
    return 0;
}

size_t rh_series_count(const rh_series *s)
{
    return s->n;
}

static size_t series_slot(const rh_series *s, size_t i)
{
    size_t slot = s->head + i;
    return slot >= s->cap ? slot - s->cap : slot;
}

int rh_series_get(const rh_series *s, size_t i, double *strain, double *value)
{
    if (i >= s->n) return RH_ERANGE;
    size_t slot = series_slot(s, i);
    if (strain) *strain = s->strain[slot];
    if (value) *value = s->value[slot];
    return 0;
}

int rh_series_copy(const rh_series *s, size_t first, size_t n, double *strain, double *value)
{
    if (first > s->n || n > s->n - first) return RH_ERANGE;
    for (size_t i = 0; i < n; i++) {
        size_t slot = series_slot(s, first + i);
        if (strain) strain[i] = s->strain[slot];
        if (value) value[i] = s->value[slot];
    }
    return 0;
}

int rh_series_drift(const rh_series *s, size_t first, size_t n, rh_drift *out)
{
    memset(out, 0, sizeof *out);
    if (first > s->n || n > s->n - first) return RH_ERANGE;
    int nb;
    if (n >= 64)
        nb = 8;
    else if (n >= 16)
        nb = 4;
    else
        return RH_ERANGE;

    double xb[8], yb[8];
    double prev = -INFINITY, sum = 0;
    for (int b = 0; b < nb; b++) {
        size_t lo = (size_t)b * n / (size_t)nb, hi = (size_t)(b + 1) * n / (size_t)nb;
        double sx = 0, sy = 0;
        for (size_t i = lo; i < hi; i++) {
            size_t slot = series_slot(s, first + i);
            double g = s->strain[slot];
            if (g < prev) return RH_EINVAL;
            prev = g;
            sx += g;
            sy += s->value[slot];
        }
        sum += sy;
        xb[b] = sx / (double)(hi - lo);
        yb[b] = sy / (double)(hi - lo);
    }
    double g0 = s->strain[series_slot(s, first)];
    double g1 = s->strain[series_slot(s, first + n - 1)];
    if (!(g1 > g0) || !(xb[nb - 1] > xb[0])) return RH_EINVAL;

    double c0, c1, cov00, cov01, cov11, sumsq;
    gsl_fit_linear(xb, 1, yb, 1, (size_t)nb, &c0, &c1, &cov00, &cov01, &cov11, &sumsq);
    out->nblocks = nb;
    out->nsamples = n;
    out->window = g1 - g0;
    out->mean = sum / (double)n;
    out->err_mean = sqrt(sumsq / (nb - 2) / nb);
    out->slope = c1;
    out->slope_err = sqrt(cov11);
    out->drift = c1 * out->window;
    out->drift_err = out->slope_err * out->window;
    out->k = gsl_cdf_tdist_Pinv(0.975, (double)(nb - 2));
    out->steady = fabs(c1) <= out->k * out->slope_err;
    return 0;
}
