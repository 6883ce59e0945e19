/* Histograms against known densities (bin probabilities from the exact CDF, so there is no
 * bin-averaging error to excuse), and the bimodality verdicts on one Gaussian, separated and
 * overlapping Gaussian mixtures and a broad lognormal. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "error.h"
#include "hist.h"
#include "testutil.h"

static gsl_rng *rng; /* one stream for all cases, seeded in main */

typedef double (*cdf_fn)(double x, const double *p);

static double cdf_gauss(double x, const double *p)
{
    return gsl_cdf_gaussian_P(x - p[0], p[1]);
}

static double cdf_lognormal(double x, const double *p)
{
    return x > 0 ? gsl_cdf_lognormal_P(x, p[0], p[1]) : 0;
}

/* Compares each bin with the probability frac * (F(hi) - F(lo)) / width, in units of the
 * expected Poisson error; bins expecting fewer than 20 samples are left out.  Returns
 * chi^2/dof and the largest |z|. */
static double hist_chi2(const rh_hist_res *h, cdf_fn F, const double *p, double frac, double *zmax)
{
    double chi2 = 0, nf = (double)h->n_finite;
    int dof = 0;
    *zmax = 0;
    for (int i = 0; i < h->nbins; i++) {
        double w = h->edges[i + 1] - h->edges[i];
        double pr = frac * (F(h->edges[i + 1], p) - F(h->edges[i], p));
        double expect = pr * nf;
        if (expect < 20) continue;
        double z = (h->density[i] - pr / w) / (sqrt(expect) / (nf * w));
        chi2 += z * z;
        dof++;
        if (fabs(z) > *zmax) *zmax = fabs(z);
    }
    return dof > 0 ? chi2 / dof : INFINITY;
}

static double integral(const rh_hist_res *h)
{
    double s = 0;
    for (int i = 0; i < h->nbins; i++)
        s += h->density[i] * (h->edges[i + 1] - h->edges[i]);
    return s;
}

static void test_gaussian_hist(void)
{
    gsl_rng *r = rng;
    const size_t n = 100000;
    double *x = malloc((n + 3) * sizeof(double));
    for (size_t i = 0; i < n; i++)
        x[i] = 1.5 + gsl_ran_gaussian(r, 0.7);
    const double p[2] = {1.5, 0.7};
    rh_hist_res h;

    CHECK(rh_hist_compute(x, n, 60, 0, 0, 0, &h) == 0, "auto range");
    double zmax, c2 = hist_chi2(&h, cdf_gauss, p, 1, &zmax);
    double csum = 0;
    for (int i = 0; i < h.nbins; i++)
        csum += h.count[i];
    printf("gauss auto range [%.3f, %.3f): integral %.15f chi2/dof %.3f max|z| %.2f\n", h.lo, h.hi,
           integral(&h), c2, zmax);
    CHECK(fabs(integral(&h) - 1) < 1e-12, "integral %.15f", integral(&h));
    CHECK(csum == (double)n && h.n_below == 0 && h.n_above == 0 && h.n_finite == n,
          "counts: sum %g below %zu above %zu", csum, h.n_below, h.n_above);
    /* ~50 bins: chi2/dof has a spread of 0.2 */
    CHECK(c2 > 0.4 && c2 < 1.8 && zmax < 4.5, "density off: chi2/dof %.3f max|z| %.2f", c2, zmax);
    CHECK(fabs(h.centres[7] - 0.5 * (h.edges[7] + h.edges[8])) < 1e-15, "centre");
    CHECK(h.err[10] == sqrt(h.count[10]) / (n * (h.edges[11] - h.edges[10])), "poisson err");
    /* a density off by 5% must be caught: the check has the power it claims */
    for (int i = 0; i < h.nbins; i++)
        h.density[i] *= 1.05;
    double c2bad = hist_chi2(&h, cdf_gauss, p, 1, &zmax);
    CHECK(c2bad > 1.8, "5%% error in the density seen: chi2/dof %.3f", c2bad);
    rh_hist_free(&h);
    rh_hist_free(&h); /* harmless */

    /* fixed range: the integral is the fraction inside */
    CHECK(rh_hist_compute(x, n, 40, 0.1, 2.9, 0, &h) == 0, "fixed range");
    double inside = gsl_cdf_gaussian_P(1.4, 0.7) - gsl_cdf_gaussian_P(-1.4, 0.7);
    double got = integral(&h);
    csum = 0;
    for (int i = 0; i < h.nbins; i++)
        csum += h.count[i];
    CHECK(fabs(got - inside) < 4 * sqrt(inside * (1 - inside) / n), "fraction inside %.5f vs %.5f",
          got, inside);
    CHECK(csum + h.n_below + h.n_above == n && h.lo == 0.1 && h.hi == 2.9, "bookkeeping");
    c2 = hist_chi2(&h, cdf_gauss, p, 1, &zmax);
    CHECK(c2 > 0.4 && c2 < 1.8, "fixed range chi2/dof %.3f", c2);
    rh_hist_free(&h);

    /* non-finite samples are skipped, not binned nor normalised by */
    x[n] = NAN;
    x[n + 1] = INFINITY;
    x[n + 2] = -INFINITY;
    CHECK(rh_hist_compute(x, n + 3, 60, 0, 0, 0, &h) == 0 && h.n == n + 3 && h.n_finite == n &&
              fabs(integral(&h) - 1) < 1e-12,
          "non-finite samples");
    rh_hist_free(&h);
    free(x);
}

static void test_log_hist(void)
{
    gsl_rng *r = rng;
    const size_t npos = 100000, nneg = 1000, nzero = 500, n = npos + nneg + nzero;
    double *x = malloc(n * sizeof(double));
    for (size_t i = 0; i < npos; i++)
        x[i] = gsl_ran_lognormal(r, 0, 1.5);
    for (size_t i = 0; i < nneg; i++)
        x[npos + i] = -gsl_rng_uniform_pos(r);
    for (size_t i = 0; i < nzero; i++)
        x[npos + nneg + i] = 0;
    const double p[2] = {0, 1.5};
    rh_hist_res h;
    CHECK(rh_hist_compute(x, n, 50, 0, 0, 1, &h) == 0, "log auto");
    double ratio = (h.edges[1] / h.edges[0]), rend = h.edges[50] / h.edges[49];
    double frac = (double)npos / n, zmax, c2 = hist_chi2(&h, cdf_lognormal, p, frac, &zmax);
    printf("log bins [%.3g, %.3g): ratio %.4f, nonpos %zu, integral %.6f (expect %.6f), "
           "chi2/dof %.3f max|z| %.2f\n",
           h.lo, h.hi, ratio, h.n_nonpos, integral(&h), frac, c2, zmax);
    CHECK(h.logbins == 1 && h.n_nonpos == nneg + nzero && h.n_finite == n, "nonpos %zu",
          h.n_nonpos);
    CHECK(fabs(rend / ratio - 1) < 1e-9, "log edges not geometric");
    CHECK(fabs(h.centres[3] - sqrt(h.edges[3] * h.edges[4])) < 1e-12 * h.centres[3],
          "geometric centre");
    CHECK(fabs(integral(&h) - frac) < 1e-12, "integral %.12f", integral(&h));
    CHECK(c2 > 0.4 && c2 < 1.8 && zmax < 4.5, "log density: chi2/dof %.3f max|z| %.2f", c2, zmax);
    rh_hist_free(&h);

    CHECK(rh_hist_compute(x, n, 30, 0.1, 10, 1, &h) == 0, "log fixed");
    double csum = 0;
    for (int i = 0; i < h.nbins; i++)
        csum += h.count[i];
    CHECK(csum + h.n_below + h.n_above + h.n_nonpos == n, "log fixed bookkeeping");
    c2 = hist_chi2(&h, cdf_lognormal, p, frac, &zmax);
    CHECK(c2 > 0.3 && c2 < 2.0, "log fixed chi2/dof %.3f", c2);
    rh_hist_free(&h);

    CHECK(rh_hist_compute(x, n, 30, -1, 10, 1, &h) == RH_EINVAL && h.edges == NULL,
          "log bins with lo <= 0 refused");
    CHECK(rh_hist_compute(x, n, 0, 0, 0, 0, &h) == RH_EINVAL, "0 bins refused");
    CHECK(rh_hist_compute(x + npos, nneg + nzero, 10, 0, 0, 1, &h) == RH_ERANGE,
          "no positive sample for log bins");
    double c[5] = {2, 2, 2, 2, 2};
    CHECK(rh_hist_compute(c, 5, 9, 0, 0, 0, &h) == 0 && h.count[4] == 5 &&
              fabs(integral(&h) - 1) < 1e-12,
          "constant data");
    rh_hist_free(&h);
    CHECK(rh_hist_compute(c, 5, 9, 0, 0, 1, &h) == 0 && h.count[4] == 5, "constant log");
    rh_hist_free(&h);
    free(x);
}

static void print_bimodal(const char *what, const rh_bimodal *b)
{
    printf("%s: n %zu bc %.3f | w %.3f %.3f mu %.4f+-%.4f %.4f+-%.4f sigma %.3f %.3f | D %.2f "
           "valley %.3f dBIC %.1f it %d -> %s\n",
           what, b->n, b->bc, b->w[0], b->w[1], b->mu[0], b->mu_err[0], b->mu[1], b->mu_err[1],
           b->sigma[0], b->sigma[1], b->ashman_d, b->valley, b->bic1 - b->bic2, b->iterations,
           b->bimodal ? "bimodal" : "unimodal");
}

static void test_bimodal(void)
{
    gsl_rng *r = rng;
    const size_t n = 20000;
    double *x = malloc(n * sizeof(double));
    rh_bimodal b;

    for (size_t i = 0; i < n; i++)
        x[i] = 2 + gsl_ran_gaussian(r, 3);
    CHECK(rh_bimodal_fit(x, n, 0, &b) == 0, "gauss fit");
    print_bimodal("one gaussian", &b);
    CHECK(!b.bimodal && b.bc < 5.0 / 9, "one Gaussian called bimodal (bc %.3f)", b.bc);
    CHECK(fabs(b.bc - 1.0 / 3) < 0.02, "bc of a Gaussian %.3f", b.bc);
    CHECK(fabs(b.mean - 2) < 4 * 3 / sqrt(n) && fabs(b.sd / 3 - 1) < 0.02, "mean/sd");
    CHECK(b.valley == 0, "valley %.3f in a Gaussian", b.valley);

    /* 50:50 N(0,1) + N(6,1) */
    for (size_t i = 0; i < n; i++)
        x[i] = (i & 1 ? 6 : 0) + gsl_ran_gaussian(r, 1);
    CHECK(rh_bimodal_fit(x, n, 0, &b) == 0, "mixture fit");
    print_bimodal("N(0,1)+N(6,1)", &b);
    CHECK(b.bimodal && b.bc > 5.0 / 9 && b.modes == 2 && b.dip_sig > 10,
          "separated mixture not bimodal (bc %.3f dip_sig %.1f)", b.bc, b.dip_sig);
    CHECK(fabs(b.mu[0]) < 3 * b.mu_err[0] && fabs(b.mu[1] - 6) < 3 * b.mu_err[1], "means %.4f %.4f",
          b.mu[0], b.mu[1]);
    CHECK(fabs(b.mu_err[0] / (1 / sqrt(n / 2.0)) - 1) < 0.1, "mu_err %.4g", b.mu_err[0]);
    CHECK(fabs(b.w[0] - 0.5) < 3 * b.w_err[0] && fabs(b.sigma[0] - 1) < 3 * b.sigma_err[0] &&
              fabs(b.sigma[1] - 1) < 3 * b.sigma_err[1],
          "weights/sigmas");
    CHECK(fabs(b.ashman_d - 6) < 0.3 && b.valley > 0.9 && b.em_converged, "D %.2f valley %.3f",
          b.ashman_d, b.valley);

    /* unequal weights and widths, 80:20 */
    for (size_t i = 0; i < n; i++)
        x[i] = i % 5 == 0 ? 5 + gsl_ran_gaussian(r, 0.7) : gsl_ran_gaussian(r, 1);
    rh_bimodal_fit(x, n, 0, &b);
    print_bimodal("0.8 N(0,1)+0.2 N(5,0.7)", &b);
    CHECK(b.bimodal, "80:20 mixture not bimodal");
    CHECK(fabs(b.w[1] - 0.2) < 3 * b.w_err[1] && fabs(b.mu[1] - 5) < 3 * b.mu_err[1] &&
              fabs(b.sigma[1] - 0.7) < 3 * b.sigma_err[1],
          "minor component w %.4f mu %.4f sigma %.4f", b.w[1], b.mu[1], b.sigma[1]);

    /* Unequal weights: Ashman's D > 2 with a single maximum.  0.75 N(0,1) + 0.25 N(2.3,1)
     * has D = 2.3 but one mode (two need a separation near 3 at these weights), and the old
     * verdict (D, weights, BIC) called its 2e5 samples bimodal. */
    {
        const size_t nb = 200000;
        double *y = malloc(nb * sizeof(double));
        for (size_t i = 0; i < nb; i++)
            y[i] = (i % 4 == 0 ? 2.3 : 0) + gsl_ran_gaussian(r, 1);
        rh_bimodal_fit(y, nb, 0, &b);
        print_bimodal("0.75 N(0,1)+0.25 N(2.3,1), 2e5", &b);
        CHECK(b.ashman_d > 2 && b.modes == 1 && b.valley == 0 && !b.bimodal,
              "single-peaked unequal mixture: D %.3f modes %d valley %.3f bimodal %d", b.ashman_d,
              b.modes, b.valley, b.bimodal);
        /* the same weights, truly two-peaked */
        for (size_t i = 0; i < nb; i++)
            y[i] = (i % 4 == 0 ? 4.0 : 0) + gsl_ran_gaussian(r, 1);
        rh_bimodal_fit(y, nb, 0, &b);
        print_bimodal("0.75 N(0,1)+0.25 N(4,1), 2e5", &b);
        /* the mixture's own minimum is at 2.368, its maxima at 0.000 and 3.996 */
        CHECK(b.bimodal && b.modes == 2 && b.dip_sig > 10 && fabs(b.x_dip - 2.368) < 0.1 &&
                  fabs(b.x_peak[0]) < 0.1 && fabs(b.x_peak[1] - 3.996) < 0.1,
              "unequal two-peaked mixture: modes %d dip_sig %.1f peaks %.2f %.2f dip %.2f", b.modes,
              b.dip_sig, b.x_peak[0], b.x_peak[1], b.x_dip);
        /* one Gaussian, as many samples */
        for (size_t i = 0; i < nb; i++)
            y[i] = gsl_ran_gaussian(r, 1);
        rh_bimodal_fit(y, nb, 0, &b);
        print_bimodal("N(0,1), 2e5", &b);
        CHECK(!b.bimodal && b.modes <= 1, "2e5 Gaussian samples: modes %d bimodal %d", b.modes,
              b.bimodal);
        free(y);
    }

    /* A correlated series of one Gaussian: AR(1) with tau_int ~ 1000 over 20000 steps (10
     * independent samples' worth, as a short window of a stress series).  Its histogram is
     * lumpy, and a dip counted on every correlated step looked significant (6 of these 40
     * windows were called bimodal): the counts are deflated by 2 tau_int.  (tau_int itself
     * comes out high at 20 tau_int, the blocking fit's cap; conservative here.) */
    {
        int called = 0, reps = 40;
        double dsum = 0;
        for (int rep = 0; rep < reps; rep++) {
            double a = 0.999, v = gsl_ran_gaussian(r, 1 / sqrt(1 - a * a));
            for (size_t i = 0; i < n; i++) {
                x[i] = v;
                v = a * v + gsl_ran_gaussian(r, 1);
            }
            rh_bimodal_fit(x, n, 0, &b);
            called += b.bimodal;
            dsum += b.tau_int / reps;
        }
        printf("AR(1) a=0.999, %zu steps: %d of %d windows called bimodal, <tau_int> %.0f "
               "(exact 999.5)\n",
               n, called, reps, dsum);
        CHECK(called <= 1, "correlated single Gaussian: %d of %d called bimodal", called, reps);
        CHECK(dsum > 500, "tau_int of the series %.0f", dsum);
    }

    /* overlapping: two components but one peak (separation < 2 sigma) */
    for (size_t i = 0; i < n; i++)
        x[i] = (i & 1 ? 1.5 : 0) + gsl_ran_gaussian(r, 1);
    rh_bimodal_fit(x, n, 0, &b);
    print_bimodal("N(0,1)+N(1.5,1)", &b);
    CHECK(!b.bimodal && b.ashman_d < 2, "overlapping mixture called bimodal");

    /* broad lognormal single peak, linear and log space */
    for (size_t i = 0; i < n; i++)
        x[i] = gsl_ran_lognormal(r, -3, 1);
    rh_bimodal_fit(x, n, 0, &b);
    print_bimodal("lognormal(-3,1) linear", &b);
    CHECK(!b.bimodal, "lognormal called bimodal in linear space");
    rh_bimodal_fit(x, n, RH_BIMODAL_LOG, &b);
    print_bimodal("lognormal(-3,1) log", &b);
    CHECK(!b.bimodal && b.logspace, "lognormal called bimodal in log space");
    CHECK(fabs(b.mean + 3) < 4 / sqrt(n) && fabs(b.sd - 1) < 0.02 && fabs(b.bc - 1.0 / 3) < 0.02,
          "log-space moments mean %.4f sd %.4f bc %.3f", b.mean, b.sd, b.bc);

    /* a double peak over two decades, with some non-positive samples */
    for (size_t i = 0; i < n; i++)
        x[i] = i % 100 == 0 ? -1.0 : exp((i & 1 ? -9.5 : -5) + gsl_ran_gaussian(r, 0.5));
    rh_bimodal_fit(x, n, RH_BIMODAL_LOG, &b);
    print_bimodal("log-space double peak", &b);
    CHECK(b.bimodal && b.n_dropped == n / 100 && b.n == n - n / 100, "log double peak");
    CHECK(fabs(b.mu[0] + 9.5) < 3 * b.mu_err[0] && fabs(b.mu[1] + 5) < 3 * b.mu_err[1],
          "log means %.4f %.4f", b.mu[0], b.mu[1]);

    /* error bars of the means are honest over replicas */
    const int reps = 100;
    const size_t m = 4000;
    double pull2 = 0;
    for (int k = 0; k < reps; k++) {
        for (size_t i = 0; i < m; i++)
            x[i] = (i % 3 == 0 ? 4 : 0) + gsl_ran_gaussian(r, 1);
        rh_bimodal_fit(x, m, 0, &b);
        double p0 = b.mu[0] / b.mu_err[0], p1 = (b.mu[1] - 4) / b.mu_err[1];
        pull2 += (p0 * p0 + p1 * p1) / (2 * reps);
    }
    printf("mixture replicas: <pull^2> of the means %.3f (1 expected)\n", pull2);
    CHECK(pull2 > 0.7 && pull2 < 1.4, "<pull^2> %.3f", pull2);

    /* refusals */
    CHECK(rh_bimodal_fit(x, 7, 0, &b) == RH_ERANGE, "7 samples refused");
    for (size_t i = 0; i < 100; i++)
        x[i] = 4;
    CHECK(rh_bimodal_fit(x, 100, 0, &b) == RH_ERANGE && !b.bimodal, "constant sample");
    CHECK(rh_bimodal_fit(x, 100, 8, &b) == RH_EINVAL, "bad flag refused");
    for (size_t i = 0; i < 100; i++)
        x[i] = -(double)i;
    CHECK(rh_bimodal_fit(x, 100, RH_BIMODAL_LOG, &b) == RH_ERANGE && b.n_dropped == 100,
          "log fit without positive samples");
    free(x);
}

static const tu_case cases[] = {
    TU_CASE(test_gaussian_hist), TU_CASE(test_log_hist), TU_CASE(test_bimodal), {0}};

int main(int argc, char **argv)
{
    rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 795);
    int rc = tu_main(argc, argv, cases);
    gsl_rng_free(rng);
    return rc;
}
