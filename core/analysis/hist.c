/* Histograms (gsl_histogram) and the bimodality analysis.
 *
 * The two-Gaussian fit is plain EM on standardised data z = (x - mean)/sd, so all sums are
 * O(1) and the variance update has no cancellation; the start is deterministic (means at the
 * 25% and 75% quantiles, widths sd/2, equal weights), so the same sample always gives the
 * same verdict.  A component variance floor of 1e-6 of the sample variance stops a component
 * from collapsing onto a repeated value and sending the likelihood to infinity. */
#include "hist.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_histogram.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>

#include "error.h"
#include "stats.h"

#define RH_HIST_MAX_BINS 1000000
#define EM_MAX_ITER      500
#define RH_EM_CELLS      16384
#define EM_TOL           1e-10
#define EM_VAR_FLOOR     1e-6
#define LOG_2PI          1.8378770664093454836

void rh_hist_free(rh_hist_res *h)
{
    free(h->edges);
    memset(h, 0, sizeof *h);
}

int rh_hist_compute(const double *x, size_t n, int nbins, double lo, double hi, int logbins,
                    rh_hist_res *out)
{
    memset(out, 0, sizeof *out);
    if ((n > 0 && !x) || nbins < 1 || nbins > RH_HIST_MAX_BINS || !isfinite(lo) || !isfinite(hi))
        return RH_EINVAL;
    int autorange = lo >= hi;
    if (!autorange && logbins && lo <= 0) return RH_EINVAL;

    if (autorange) {
        double mn = INFINITY, mx = -INFINITY;
        for (size_t i = 0; i < n; i++) {
            if (!isfinite(x[i]) || (logbins && x[i] <= 0)) continue;
            if (x[i] < mn) mn = x[i];
            if (x[i] > mx) mx = x[i];
        }
        if (mn > mx) return RH_ERANGE;
        if (logbins) {
            if (mx / mn < 1 + 1e-9) {
                lo = mn * exp(-1e-3);
                hi = mx * exp(1e-3);
            } else {
                lo = mn;
                hi = mx * exp(1e-9 * log(mx / mn));
            }
            if (!(hi > mx)) hi = nextafter(mx, INFINITY);
        } else {
            if (mx == mn) {
                double h = mn != 0 ? 1e-3 * fabs(mn) : 0.5;
                mn -= h;
                mx += h;
            }
            lo = mn;
            hi = mx + 1e-9 * (mx - mn);
            if (!(hi > mx)) hi = nextafter(mx, INFINITY);
        }
    }

    size_t nb = (size_t)nbins;
    double *mem = malloc((5 * nb + 1) * sizeof(double));
    gsl_histogram *h = gsl_histogram_alloc(nb);
    if (!mem || !h) {
        free(mem);
        if (h) gsl_histogram_free(h);
        return RH_ENOMEM;
    }
    out->edges = mem;
    out->centres = mem + nb + 1;
    out->count = out->centres + nb;
    out->density = out->count + nb;
    out->err = out->density + nb;
    out->nbins = nbins;
    out->logbins = logbins ? 1 : 0;
    out->lo = lo;
    out->hi = hi;
    out->n = n;

    /* Edges computed here, not by gsl_histogram_set_ranges_uniform, so that the last one is
     * exactly hi and the maximum the range was built from is always inside. */
    if (logbins) {
        double a = log(lo), b = log(hi);
        for (size_t i = 0; i <= nb; i++)
            out->edges[i] = exp(a + (b - a) * (double)i / (double)nb);
    } else {
        for (size_t i = 0; i <= nb; i++)
            out->edges[i] = lo + (hi - lo) * (double)i / (double)nb;
    }
    out->edges[0] = lo;
    out->edges[nb] = hi;
    for (size_t i = 1; i <= nb; i++) {
        if (!(out->edges[i] > out->edges[i - 1])) {
            gsl_histogram_free(h);
            rh_hist_free(out);
            return RH_ERANGE; /* range too narrow to resolve nbins bins in double */
        }
    }
    gsl_histogram_set_ranges(h, out->edges, nb + 1);

    for (size_t i = 0; i < n; i++) {
        double v = x[i];
        if (!isfinite(v)) continue;
        out->n_finite++;
        if (logbins && v <= 0)
            out->n_nonpos++;
        else if (v < lo)
            out->n_below++;
        else if (v >= hi)
            out->n_above++;
        else
            gsl_histogram_increment(h, v);
    }

    double norm = (double)out->n_finite;
    for (size_t i = 0; i < nb; i++) {
        double c = gsl_histogram_get(h, i);
        double w = out->edges[i + 1] - out->edges[i];
        out->count[i] = c;
        out->centres[i] = logbins ? sqrt(out->edges[i] * out->edges[i + 1])
                                  : 0.5 * (out->edges[i] + out->edges[i + 1]);
        out->density[i] = norm > 0 ? c / (norm * w) : 0;
        out->err[i] = norm > 0 ? sqrt(c) / (norm * w) : 0;
    }
    gsl_histogram_free(h);
    return 0;
}

/* ---- bimodality ------------------------------------------------------------------- */

typedef struct mix2 {
    double w, mu1, s1, mu2, s2; /* weight of component 1, means, standard deviations */
} mix2;

/* Per-sample log-densities of the two weighted components (without -ln(2 pi)/2). */
static inline void comp_logs(const mix2 *m, double z, double *l1, double *l2)
{
    double d1 = (z - m->mu1) / m->s1, d2 = (z - m->mu2) / m->s2;
    *l1 = log(m->w) - log(m->s1) - 0.5 * d1 * d1;
    *l2 = log1p(-m->w) - log(m->s2) - 0.5 * d2 * d2;
}

/* Fast variant for the EM loop: the logs of weights and widths hoisted out. */
typedef struct mix2c {
    double c1, c2, mu1, mu2, h1, h2; /* c = ln w - ln s, h = 1/(2 s^2) */
} mix2c;

static mix2c mix_consts(const mix2 *m)
{
    mix2c c = {log(m->w) - log(m->s1), log1p(-m->w) - log(m->s2), m->mu1, m->mu2,
               0.5 / (m->s1 * m->s1),  0.5 / (m->s2 * m->s2)};
    return c;
}

/* The points EM runs on: the standardised samples themselves, or for large samples the
 * means of the nonempty cells of a fine grid (RH_EM_CELLS over the sample's range, a few
 * thousandths of a standard deviation wide) with their counts as weights, so that an
 * iteration costs at most RH_EM_CELLS terms whatever n.  The cell width enters the fitted
 * variances as width^2/12, below 1e-5 of the variance for any sample without outliers
 * beyond ~40 standard deviations. */
typedef struct em_pts {
    const double *z;
    const double *c; /* weights, NULL for all 1 */
    size_t n;        /* points */
    double total;    /* sum of the weights: the number of samples */
} em_pts;

/* One E-step; returns the log-likelihood (standardised units) and the
 * responsibility-weighted sums for the M-step. */
static double em_estep(const em_pts *P, const mix2 *m, double *r1s, double *r1z, double *r1zz,
                       double *r2s, double *r2z, double *r2zz)
{
    mix2c c = mix_consts(m);
    double ll = 0, a = 0, b = 0, cc = 0, d = 0, e = 0, f = 0;
    for (size_t i = 0; i < P->n; i++) {
        double zi = P->z[i], wi = P->c ? P->c[i] : 1;
        double d1 = zi - c.mu1, d2 = zi - c.mu2;
        double l1 = c.c1 - c.h1 * d1 * d1, l2 = c.c2 - c.h2 * d2 * d2;
        double lmax = l1 > l2 ? l1 : l2;
        double t = exp(-fabs(l1 - l2));
        ll += wi * (lmax + log1p(t));
        /* responsibilities, weighted */
        double r1 = wi * (l1 >= l2 ? 1 / (1 + t) : t / (1 + t));
        double r2 = wi - r1;
        a += r1;
        b += r1 * zi;
        cc += r1 * zi * zi;
        d += r2;
        e += r2 * zi;
        f += r2 * zi * zi;
    }
    *r1s = a;
    *r1z = b;
    *r1zz = cc;
    *r2s = d;
    *r2z = e;
    *r2zz = f;
    return ll - 0.5 * LOG_2PI * P->total;
}

/* EM from the deterministic start; returns 0, or 1 when a component lost all its weight
 * (the mixture degenerates to one Gaussian). */
static int em_fit(const em_pts *P, mix2 *m, double *loglik, int *iters, int *conv)
{
    double nn = P->total;
    double ll_old = -INFINITY;
    *conv = 0;
    int it;
    for (it = 1; it <= EM_MAX_ITER; it++) {
        double a, b, c, d, e, f;
        double ll = em_estep(P, m, &a, &b, &c, &d, &e, &f);
        *loglik = ll;
        if (a < 2 || d < 2) {
            *iters = it;
            return 1;
        }
        if (fabs(ll - ll_old) < EM_TOL * nn) {
            *conv = 1;
            break;
        }
        ll_old = ll;
        m->w = a / nn;
        m->mu1 = b / a;
        m->mu2 = e / d;
        double v1 = c / a - m->mu1 * m->mu1, v2 = f / d - m->mu2 * m->mu2;
        m->s1 = sqrt(v1 > EM_VAR_FLOOR ? v1 : EM_VAR_FLOOR);
        m->s2 = sqrt(v2 > EM_VAR_FLOOR ? v2 : EM_VAR_FLOOR);
    }
    if (!*conv) {
        /* the last M-step has not been scored yet */
        double a, b, c, d, e, f;
        *loglik = em_estep(P, m, &a, &b, &c, &d, &e, &f);
        it = EM_MAX_ITER;
    }
    *iters = it;
    return 0;
}

/* Errors of (w, mu1, s1, mu2, s2) from the outer product of per-sample scores, inverted by
 * SVD (a singular information matrix leaves the errors at 0 rather than failing). */
static void mix_errors(const em_pts *P, const mix2 *m, double err[5])
{
    double I[25] = {0};
    for (size_t i = 0; i < P->n; i++) {
        double zi = P->z[i], wi = P->c ? P->c[i] : 1;
        double l1, l2;
        comp_logs(m, zi, &l1, &l2);
        double lmax = l1 > l2 ? l1 : l2;
        double p1 = exp(l1 - lmax), p2 = exp(l2 - lmax), p = p1 + p2;
        double r1 = p1 / p, r2 = p2 / p;
        double d1 = (zi - m->mu1) / m->s1, d2 = (zi - m->mu2) / m->s2;
        double s[5];
        /* d ln p / d w = (phi1 - phi2)/p = r1/w - r2/(1-w) */
        s[0] = r1 / m->w - r2 / (1 - m->w);
        s[1] = r1 * d1 / m->s1;
        s[2] = r1 * (d1 * d1 - 1) / m->s1;
        s[3] = r2 * d2 / m->s2;
        s[4] = r2 * (d2 * d2 - 1) / m->s2;
        for (int a = 0; a < 5; a++)
            for (int b = 0; b < 5; b++)
                I[5 * a + b] += wi * s[a] * s[b];
    }
    for (int a = 0; a < 5; a++)
        err[a] = 0;
    gsl_matrix_view A = gsl_matrix_view_array(I, 5, 5);
    double vbuf[25], sbuf[5], wbuf[5];
    gsl_matrix_view V = gsl_matrix_view_array(vbuf, 5, 5);
    gsl_vector_view S = gsl_vector_view_array(sbuf, 5);
    gsl_vector_view W = gsl_vector_view_array(wbuf, 5);
    if (gsl_linalg_SV_decomp(&A.matrix, &V.matrix, &S.vector, &W.vector) != 0) return;
    if (!(sbuf[4] > 1e-12 * sbuf[0])) return;
    for (int a = 0; a < 5; a++) {
        double v = 0;
        for (int k = 0; k < 5; k++)
            v += vbuf[5 * a + k] * vbuf[5 * a + k] / sbuf[k];
        err[a] = sqrt(v);
    }
}

/* Cell means and counts of z[0..m-1] on RH_EM_CELLS equal cells spanning [lo, hi], compacted
 * to the nonempty cells in order; returns their number.  sum and cnt are scratch and
 * output: the first k entries of sum become the cell means. */
static size_t em_cells(const double *z, size_t m, double lo, double hi, double *sum, double *cnt)
{
    double scale = RH_EM_CELLS / (hi - lo);
    for (size_t c = 0; c < RH_EM_CELLS; c++)
        sum[c] = cnt[c] = 0;
    for (size_t i = 0; i < m; i++) {
        size_t c = (size_t)((z[i] - lo) * scale);
        if (c >= RH_EM_CELLS) c = RH_EM_CELLS - 1;
        sum[c] += z[i];
        cnt[c] += 1;
    }
    size_t k = 0;
    for (size_t c = 0; c < RH_EM_CELLS; c++) {
        if (cnt[c] == 0) continue;
        sum[k] = sum[c] / cnt[c];
        cnt[k] = cnt[c];
        k++;
    }
    return k;
}

/* Quantile q of the cell representation: the mean of the cell holding it. */
static double cells_quantile(const double *zc, const double *cc, size_t k, double total, double q)
{
    double target = q * total, run = 0;
    for (size_t i = 0; i < k; i++) {
        run += cc[i];
        if (run >= target) return zc[i];
    }
    return zc[k - 1];
}

static double mix_density(const mix2 *m, double z)
{
    double d1 = (z - m->mu1) / m->s1, d2 = (z - m->mu2) / m->s2;
    return m->w / m->s1 * exp(-0.5 * d1 * d1) + (1 - m->w) / m->s2 * exp(-0.5 * d2 * d2);
}

/* Relative depth of the dip of the mixture density between its two means; the modes of a
 * two-Gaussian mixture lie between the means, so a grid there finds them.  A dip strictly
 * inside, lower than a maximum on each side, means the density has two local maxima; their
 * positions and the dip's are returned (z units) for the check against the data. */
static double mix_valley(const mix2 *m, double *zpeak1, double *zdip, double *zpeak2)
{
    enum { G = 1024 };
    double a = m->mu1 < m->mu2 ? m->mu1 : m->mu2, b = m->mu1 < m->mu2 ? m->mu2 : m->mu1;
    *zpeak1 = *zdip = *zpeak2 = a;
    if (!(b > a)) return 0;
    double p[G];
    for (int i = 0; i < G; i++)
        p[i] = mix_density(m, a + (b - a) * i / (G - 1));
    int imin = 0;
    for (int i = 1; i < G; i++)
        if (p[i] < p[imin]) imin = i;
    if (imin == 0 || imin == G - 1) return 0;
    int il = 0, ir = imin + 1;
    for (int i = 0; i < imin; i++)
        if (p[i] > p[il]) il = i;
    for (int i = imin + 1; i < G; i++)
        if (p[i] > p[ir]) ir = i;
    double lower = p[il] < p[ir] ? p[il] : p[ir];
    if (!(lower > p[imin])) return 0;
    *zpeak1 = a + (b - a) * il / (G - 1);
    *zdip = a + (b - a) * imin / (G - 1);
    *zpeak2 = a + (b - a) * ir / (G - 1);
    return 1 - p[imin] / lower;
}

/* The dip seen in the data themselves: samples within +-h of the dip against those within
 * +-h of each fitted peak, h a quarter of the narrower width (at most a sixth of the peak
 * separation, so the windows never overlap).  Returns the significance in standard
 * deviations (Poisson) by which the dip window holds fewer samples than the emptier peak
 * window; negative when it holds more. */
static double data_dip(const double *z, size_t m, const mix2 *mx, double zp1, double zd, double zp2)
{
    double smin = mx->s1 < mx->s2 ? mx->s1 : mx->s2;
    double h = 0.25 * smin, hs = (zp2 - zp1) / 6;
    if (hs < h) h = hs;
    if (!(h > 0)) return 0;
    double n1 = 0, nd = 0, n2 = 0;
    for (size_t i = 0; i < m; i++) {
        if (fabs(z[i] - zp1) < h) n1++;
        if (fabs(z[i] - zd) < h) nd++;
        if (fabs(z[i] - zp2) < h) n2++;
    }
    double np = n1 < n2 ? n1 : n2;
    return np + nd > 0 ? (np - nd) / sqrt(np + nd) : 0;
}

/* Integrated correlation time, in the order given (a time series), of the samples' offsets
 * from the mean of the component each most likely belongs to: the correlation within a
 * state, which makes a short window's histogram lumpy, without the switching between the
 * states, which is the bimodality itself.  At least 1/2. */
static double within_tau(const double *x, size_t n, int logspace, double mean, double sd,
                         const mix2 *m)
{
    rh_block blk;
    rh_block_res br;
    rh_block_init(&blk);
    for (size_t i = 0; i < n; i++) {
        double v = x[i];
        if (!isfinite(v) || (logspace && v <= 0)) continue;
        double z = ((logspace ? log(v) : v) - mean) / sd, l1, l2;
        comp_logs(m, z, &l1, &l2);
        rh_block_add(&blk, z - (l1 >= l2 ? m->mu1 : m->mu2));
    }
    return rh_block_result(&blk, &br) == 0 && br.tau_int > 0.5 ? br.tau_int : 0.5;
}

int rh_bimodal_fit(const double *x, size_t n, int flags, rh_bimodal *out)
{
    memset(out, 0, sizeof *out);
    if ((n > 0 && !x) || (flags & ~RH_BIMODAL_LOG)) return RH_EINVAL;
    int logspace = (flags & RH_BIMODAL_LOG) != 0;
    out->logspace = logspace;

    double *z = malloc((n > 0 ? n : 1) * sizeof(double));
    if (!z) return RH_ENOMEM;
    size_t m = 0;
    for (size_t i = 0; i < n; i++) {
        double v = x[i];
        if (!isfinite(v) || (logspace && v <= 0)) continue;
        z[m++] = logspace ? log(v) : v;
    }
    out->n = m;
    out->n_dropped = n - m;
    if (m < 8) {
        free(z);
        return RH_ERANGE;
    }

    double mean = gsl_stats_mean(z, 1, m);
    double sd = gsl_stats_sd_m(z, 1, m, mean);
    out->mean = mean;
    out->sd = sd;
    if (!(sd > 0) || !(sd > 1e-14 * fabs(mean))) {
        free(z);
        return RH_ERANGE;
    }
    out->skew = gsl_stats_skew_m_sd(z, 1, m, mean, sd);
    out->kurt = gsl_stats_kurtosis_m_sd(z, 1, m, mean, sd);
    double nn = (double)m;
    out->bc =
        (out->skew * out->skew + 1) / (out->kurt + 3 * (nn - 1) * (nn - 1) / ((nn - 2) * (nn - 3)));
    /* Everything below runs on z = (x - mean)/sd. */
    double zlo = INFINITY, zhi = -INFINITY;
    for (size_t i = 0; i < m; i++) {
        z[i] = (z[i] - mean) / sd;
        zlo = z[i] < zlo ? z[i] : zlo;
        zhi = z[i] > zhi ? z[i] : zhi;
    }
    em_pts P = {z, NULL, m, nn};
    double *cells = NULL, q25, q75;
    if (m > RH_EM_CELLS) {
        cells = malloc(2 * RH_EM_CELLS * sizeof(double));
        if (!cells) {
            free(z);
            return RH_ENOMEM;
        }
        P.n = em_cells(z, m, zlo, zhi, cells, cells + RH_EM_CELLS);
        P.z = cells;
        P.c = cells + RH_EM_CELLS;
        q25 = cells_quantile(P.z, P.c, P.n, nn, 0.25);
        q75 = cells_quantile(P.z, P.c, P.n, nn, 0.75);
    } else {
        gsl_sort(z, 1, m);
        q25 = gsl_stats_quantile_from_sorted_data(z, 1, m, 0.25);
        q75 = gsl_stats_quantile_from_sorted_data(z, 1, m, 0.75);
    }

    /* One Gaussian, maximum likelihood (variance with 1/n). */
    double var_ml = (nn - 1) / nn;
    double ll1 = -0.5 * nn * (LOG_2PI + log(var_ml) + 1);

    mix2 mx = {0.5, q25, 0.5, q75, 0.5};
    if (!(q75 > q25)) {
        mx.mu1 = -0.5;
        mx.mu2 = 0.5;
    }
    double ll2 = ll1;
    int degenerate = em_fit(&P, &mx, &ll2, &out->iterations, &out->em_converged);
    if (degenerate || ll2 < ll1)
        ll2 = ll1; /* the mixture contains the single Gaussian: never worse */

    double err[5] = {0};
    if (!degenerate) mix_errors(&P, &mx, err);
    free(cells);

    /* Order by mean and return to the original units. */
    int swap = mx.mu1 > mx.mu2;
    double w[2] = {mx.w, 1 - mx.w}, mu[2] = {mx.mu1, mx.mu2}, s[2] = {mx.s1, mx.s2};
    double we[2] = {err[0], err[0]}, mue[2] = {err[1], err[3]}, se[2] = {err[2], err[4]};
    for (int k = 0; k < 2; k++) {
        int j = swap ? 1 - k : k;
        out->w[k] = w[j];
        out->w_err[k] = we[j];
        out->mu[k] = mean + sd * mu[j];
        out->mu_err[k] = sd * mue[j];
        out->sigma[k] = sd * s[j];
        out->sigma_err[k] = sd * se[j];
    }
    double lsd = log(sd);
    out->loglik1 = ll1 - nn * lsd;
    out->loglik2 = ll2 - nn * lsd;
    out->bic1 = -2 * out->loglik1 + 2 * log(nn);
    out->bic2 = -2 * out->loglik2 + 5 * log(nn);
    if (degenerate) {
        out->ashman_d = 0;
        out->valley = 0;
        out->bimodal = 0;
    } else {
        out->ashman_d = fabs(mx.mu1 - mx.mu2) * sqrt(2.0) / sqrt(mx.s1 * mx.s1 + mx.s2 * mx.s2);
        double zp1, zd, zp2;
        out->tau_int = within_tau(x, n, logspace, mean, sd, &mx);
        out->n_eff = nn / (2 * out->tau_int);
        out->valley = mix_valley(&mx, &zp1, &zd, &zp2);
        out->modes = out->valley > 0 ? 2 : 1;
        out->dip_sig =
            out->modes == 2 ? data_dip(z, m, &mx, zp1, zd, zp2) / sqrt(2 * out->tau_int) : 0;
        if (out->modes == 2) {
            out->x_dip = logspace ? exp(mean + sd * zd) : mean + sd * zd;
            out->x_peak[0] = logspace ? exp(mean + sd * zp1) : mean + sd * zp1;
            out->x_peak[1] = logspace ? exp(mean + sd * zp2) : mean + sd * zp2;
        }
        double wmin = mx.w < 1 - mx.w ? mx.w : 1 - mx.w;
        /* Ashman's D > 2 alone does not make two modes when the weights differ (0.75 N(0,1)
         * + 0.25 N(2.3,1) has D = 2.3 and one maximum): the fitted density must have two
         * maxima, and the data a dip between them. */
        out->bimodal = out->ashman_d > 2 && wmin > 0.05 && out->bic2 < out->bic1 &&
                       out->modes == 2 && out->dip_sig > RH_BIMODAL_DIP_SIG;
    }
    free(z);
    return 0;
}
