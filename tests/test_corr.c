/* Velocity correlation: strips against an O(N^2) image-enumerating reference, Lees-Edwards
 * invariances, imposed fields of known correlation, and the two-exponential fit and minimum
 * on synthetic curves. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "corr.h"
#include "error.h"
#include "testutil.h"

static gsl_rng *rng; /* one stream for all cases, seeded in main */

static const double PI = 3.14159265358979323846;

/* One configuration the slow way: every pair, every image of j (j + (kx L + ky off, ky L)),
 * the image with |dy| < width and the smallest |dx|.  Fills C (normalised) and pair counts
 * for the same binning as rh_corr. */
static void reference(const double *x, const double *y, const double *v, int n, double L,
                      double off, double width, int nbins, double *C, double *np)
{
    double dxb = 0.5 * L / (nbins - 1);
    double *s = calloc((size_t)nbins, sizeof(double));
    memset(np, 0, (size_t)nbins * sizeof(double));
    double v2 = 0;
    for (int i = 0; i < n; i++)
        v2 += v[i] * v[i];
    v2 /= n;
    for (int i = 0; i < n; i++) {
        for (int j = i + 1; j < n; j++) {
            for (int ky = -1; ky <= 1; ky++) {
                double dy = y[i] - (y[j] + ky * L);
                if (!(fabs(dy) < width)) continue;
                double best = INFINITY;
                for (int kx = -4; kx <= 4; kx++) {
                    double dx = fabs(x[i] - (x[j] + kx * L + ky * off));
                    best = dx < best ? dx : best;
                }
                int b = 1 + (int)(best / dxb);
                b = b > nbins - 1 ? nbins - 1 : b;
                s[b] += v[i] * v[j];
                np[b] += 1;
            }
        }
    }
    C[0] = 1;
    np[0] = n;
    for (int b = 1; b < nbins; b++)
        C[b] = np[b] > 0 ? s[b] / np[b] / v2 : 0;
    free(s);
}

static double max_diff(const double *a, const double *b, int n)
{
    double m = 0;
    for (int i = 0; i < n; i++)
        m = fabs(a[i] - b[i]) > m ? fabs(a[i] - b[i]) : m;
    return m;
}

/* C and npairs of one sampled configuration */
static int one_sample(const double *x, const double *y, const double *v, int n, double L,
                      double off, double width, int nbins, double *C, double *np)
{
    rh_corr *c = malloc(sizeof *c);
    double xb[RH_CORR_MAX_BINS], err[RH_CORR_MAX_BINS];
    int rc = rh_corr_init(c, L, nbins, width);
    if (rc == 0) rc = rh_corr_sample(c, x, y, v, n, off);
    if (rc == 0) rc = rh_corr_result(c, xb, C, err, np);
    free(c);
    return rc;
}

static void random_config(gsl_rng *r, int n, double L, double *x, double *y, double *v)
{
    for (int i = 0; i < n; i++) {
        x[i] = L * gsl_rng_uniform(r);
        y[i] = L * gsl_rng_uniform(r);
        v[i] = gsl_ran_gaussian(r, 1) + 0.3 * sin(x[i]); /* some structure in x */
    }
}

static void test_reference(void)
{
    gsl_rng *r = rng;
    enum { N = 600, NB = 50 };
    const double L = 20;
    double x[N], y[N], v[N], C1[NB], C2[NB], n1[NB], n2[NB];
    random_config(r, N, L, x, y, v);
    /* strips (20 of them), strips capped by N, and the all-pairs path (2 strips) */
    const double widths[] = {1.0, 0.013, 0.45 * L};
    const double offs[] = {7.3, 0, -13.1};
    for (int k = 0; k < 3; k++) {
        for (int o = 0; o < 3; o++) {
            int rc = one_sample(x, y, v, N, L, offs[o], widths[k], NB, C1, n1);
            reference(x, y, v, N, L, offs[o], widths[k], NB, C2, n2);
            double dc = max_diff(C1, C2, NB), dn = max_diff(n1, n2, NB);
            double tot = 0;
            for (int b = 1; b < NB; b++)
                tot += n1[b];
            if (o == 0)
                printf("strips vs reference: width %.3g: %.0f pairs, max |dC| %.2g, max "
                       "|dpairs| %.0f\n",
                       widths[k], tot, dc, dn);
            CHECK(rc == 0 && dc < 1e-12 && dn == 0 && tot > 0,
                  "width %g off %g: |dC| %.3g |dpairs| %.0f", widths[k], offs[o], dc, dn);
        }
    }
}

static void test_lees_edwards(void)
{
    gsl_rng *r = rng;
    enum { N = 1500, NB = 40 };
    const double L = 30, off = 11.7, width = 0.8;
    static double x[N], y[N], v[N], x2[N], y2[N];
    double C1[NB], C2[NB], n1[NB], n2[NB];
    random_config(r, N, L, x, y, v);
    one_sample(x, y, v, N, L, off, width, NB, C1, n1);

    /* the whole system moved up by 0.37 L: particles leaving through the top come back at
     * the bottom shifted by -off, as the Lees-Edwards images say */
    for (int i = 0; i < N; i++) {
        x2[i] = x[i];
        y2[i] = y[i] + 0.37 * L;
        if (y2[i] >= L) {
            y2[i] -= L;
            x2[i] -= off;
        }
    }
    one_sample(x2, y2, v, N, L, off, width, NB, C2, n2);
    CHECK(max_diff(C1, C2, NB) < 1e-12 && max_diff(n1, n2, NB) == 0,
          "shift in y with LE wrap changes C by %.3g", max_diff(C1, C2, NB));
    /* the same picture without applying the -off on re-entry is a different system */
    for (int i = 0; i < N; i++)
        x2[i] = x[i];
    one_sample(x2, y2, v, N, L, off, width, NB, C2, n2);
    CHECK(max_diff(n1, n2, NB) > 0, "ignoring the offset is noticed");

    /* a shift along x (positions left unwrapped) and an offset one box larger */
    for (int i = 0; i < N; i++)
        x2[i] = x[i] + 5.5 + (i % 3) * L;
    one_sample(x2, y, v, N, L, off + L, width, NB, C2, n2);
    CHECK(max_diff(C1, C2, NB) < 1e-12 && max_diff(n1, n2, NB) == 0,
          "x shift / off + L changes C by %.3g", max_diff(C1, C2, NB));

    /* two particles across the sheared boundary, |dx| = 3.3 through the image */
    double px[2] = {2.0 + off + 3.3, 2.0}, py[2] = {L - 0.2, 0.2}, pv[2] = {1, 2};
    one_sample(px, py, pv, 2, L, off, width, NB, C2, n2);
    int b = 1 + (int)(3.3 / (0.5 * L / (NB - 1)));
    CHECK(n2[b] == 1 && fabs(C2[b] - 2 / 2.5) < 1e-14, "boundary pair: bin %d pairs %g C %g", b,
          n2[b], C2[b]);
}

static void test_cosine(void)
{
    gsl_rng *r = rng;
    enum { N = 4000, NB = 41 };
    const double L = 40, k = 2 * PI / L;
    static double x[N], y[N], vc[N], vs[N];
    for (int i = 0; i < N; i++) {
        x[i] = L * gsl_rng_uniform(r);
        y[i] = L * gsl_rng_uniform(r);
        vc[i] = cos(k * x[i]);
        vs[i] = sin(k * x[i]);
    }
    /* cos and sin samples on the same points: their products add to cos(k dx) pair by pair,
     * so the result is the pair average of cos(k dx) in each bin */
    rh_corr c;
    rh_corr_init(&c, L, NB, 1.0);
    rh_corr_sample(&c, x, y, vc, N, 0);
    rh_corr_sample(&c, x, y, vs, N, 0);
    double xb[NB], C[NB], err[NB], np[NB];
    CHECK(rh_corr_result(&c, xb, C, err, np) == 0, "result");
    double dmax = 0;
    for (int b = 1; b < NB; b++)
        dmax = fmax(dmax, fabs(C[b] - cos(k * xb[b])));
    printf("cosine field: max |C - cos(2 pi x/L)| = %.2g over %d bins\n", dmax, NB - 1);
    CHECK(dmax < 1e-3, "cosine field: max deviation %.3g", dmax);
    CHECK(C[0] == 1 && err[0] == 0 && xb[0] == 0 && np[0] == 2 * N, "point 0");
    CHECK(fabs(xb[NB / 2] - (NB / 2 - 0.5) * 0.5 * L / (NB - 1)) < 0.02, "abscissa %g", xb[NB / 2]);
    CHECK(C[NB - 1] < -0.99, "C(L/2) = %g", C[NB - 1]);
}

/* A random field with the spectrum c_m, m = 1..M, random phases and a random global scale:
 * v(x) = lambda sum_m sqrt(2 c_m) cos(k_m x + phi_m), so that E[v(x) v(x')] is proportional
 * to sum c_m cos(k_m (x-x')).  c_m = 1/(1 + (k_m l)^2) is the Fourier series of the periodic
 * exponential exp(-|x|/l).  lambda in [0.6, 1.4] makes <v^2> of a sample fluctuate, as the
 * velocity scale of a sheared packing does, so the error of the normalised C depends on the
 * covariance of pair and self terms. */
static void test_spectrum(void)
{
    gsl_rng *r = rng;
    /* RUNS independent accumulations of NS samples: the bins of one curve are strongly
     * correlated (each sample shifts the whole curve), so only the pool over runs tests
     * the error bars with some precision */
    enum { N = 1200, NB = 41, M = 40, NS = 40, RUNS = 30 };
    const double L = 40, ell = 4, width = 1.0;
    static double x[N], y[N], v[N];
    double cm[M + 1], amp[M + 1], phase[M + 1], norm = 0, target[NB];
    for (int m = 1; m <= M; m++) {
        double km = 2 * PI * m / L;
        cm[m] = 1 / (1 + km * km * ell * ell);
        amp[m] = sqrt(2 * cm[m]);
        norm += cm[m];
    }
    /* Expectation per bin: the pair density in |dx| is uniform for random points, so it is
     * the bin average of the target (at the bin's mean |dx| the top modes, of wavelength
     * twice the bin width, would bias the first bins by ~2 errors). */
    double dxb = 0.5 * L / (NB - 1);
    for (int b = 1; b < NB; b++) {
        double lo = (b - 1) * dxb, hi = b * dxb, t = 0;
        for (int m = 1; m <= M; m++) {
            double km = 2 * PI * m / L;
            t += cm[m] * (sin(km * hi) - sin(km * lo)) / (km * dxb);
        }
        target[b] = t / norm;
    }
    double z2 = 0, zmax = 0, errmean = 0, cl = 0;
    for (int run = 0; run < RUNS; run++) {
        rh_corr c;
        rh_corr_init(&c, L, NB, width);
        for (int s = 0; s < NS; s++) {
            double lam = 0.6 + 0.8 * gsl_rng_uniform(r);
            for (int m = 1; m <= M; m++)
                phase[m] = 2 * PI * gsl_rng_uniform(r);
            for (int i = 0; i < N; i++) {
                x[i] = L * gsl_rng_uniform(r);
                y[i] = L * gsl_rng_uniform(r);
                double f = 0;
                for (int m = 1; m <= M; m++)
                    f += amp[m] * cos(2 * PI * m * x[i] / L + phase[m]);
                v[i] = lam * f;
            }
            /* no offset: a field of x alone is not continuous across a sheared boundary */
            rh_corr_sample(&c, x, y, v, N, 0);
        }
        double xb[NB], C[NB], err[NB];
        rh_corr_result(&c, xb, C, err, NULL);
        for (int b = 1; b < NB; b++) {
            double z = (C[b] - target[b]) / err[b];
            z2 += z * z / ((NB - 1) * RUNS);
            zmax = fmax(zmax, fabs(z));
            errmean += err[b] / ((NB - 1) * RUNS);
        }
        cl += C[1 + (int)(ell / dxb)] / RUNS;
    }
    printf("random field, exponential spectrum l=%g: <z^2> %.2f over %d runs, max|z| %.2f, "
           "mean err %.3g (C(l) = %.3f)\n",
           ell, z2, RUNS, zmax, errmean, cl);
    /* E z^2 = (NS-1)/(NS-3) for a t-distributed z */
    CHECK(z2 > 0.75 && z2 < 1.45 && zmax < 5.5, "spectrum test: <z^2> %.2f max|z| %.2f", z2, zmax);
    /* err is the spread of NS samples, ~0.02/sqrt(NS) here */
    CHECK(errmean > 5e-4 && errmean < 0.05, "mean err %.3g", errmean);
}

/* Samples that differ only by a global velocity scale, v_s = lambda_s v_0, have one and the
 * same normalised C: the scatter of the pair sums is entirely that of <v^2>, and the error
 * of the normalised curve must vanish (it would not without the covariance terms). */
static void test_scale(void)
{
    gsl_rng *r = rng;
    enum { N = 800, NB = 30 };
    const double L = 25;
    static double x[N], y[N], v0[N], v[N];
    double C0[NB], n0[NB];
    random_config(r, N, L, x, y, v0);
    one_sample(x, y, v0, N, L, 4.2, 1.0, NB, C0, n0);
    rh_corr c;
    rh_corr_init(&c, L, NB, 1.0);
    for (int s = 0; s < 20; s++) {
        double lam = 0.2 + 3 * gsl_rng_uniform(r);
        for (int i = 0; i < N; i++)
            v[i] = lam * v0[i];
        rh_corr_sample(&c, x, y, v, N, 4.2);
    }
    double xb[NB], C[NB], err[NB], emax = 0, dmax = 0;
    rh_corr_result(&c, xb, C, err, NULL);
    for (int b = 1; b < NB; b++) {
        emax = fmax(emax, err[b]);
        dmax = fmax(dmax, fabs(C[b] - C0[b]));
    }
    /* the error is a square root of a difference of O(var) terms: round-off ~ sqrt(eps) */
    CHECK(emax < 1e-7 && dmax < 1e-12, "scaled samples: max err %.3g, max |C - C0| %.3g", emax,
          dmax);
}

static void test_corr_args(void)
{
    rh_corr c;
    CHECK(rh_corr_init(&c, 10, 1, 1) == RH_EINVAL, "1 bin refused");
    CHECK(rh_corr_init(&c, 10, RH_CORR_MAX_BINS + 1, 1) == RH_EINVAL, "too many bins");
    CHECK(rh_corr_init(&c, 10, 10, 6) == RH_EINVAL, "width > L/2 refused");
    CHECK(rh_corr_init(&c, -1, 10, 1) == RH_EINVAL, "negative L refused");
    CHECK(rh_corr_init(&c, 100, 20, 1) == 0, "init");
    double xb[20], C[20], err[20];
    CHECK(rh_corr_result(&c, xb, C, err, NULL) == RH_ESTATE && err[3] < 0 && C[3] == 0,
          "result before samples");
    double x[3] = {1, 2, 3}, y[3] = {1, 1.5, 50}, v[3] = {1, NAN, 1};
    CHECK(rh_corr_sample(&c, x, y, v, 3, 0) == RH_EINVAL && c.nsamples == 0, "NaN refused");
    v[1] = -1;
    CHECK(rh_corr_sample(&c, x, y, v, 3, 0) == 0, "sample");
    rh_corr_result(&c, xb, C, err, NULL);
    /* one pair at |dx| = 1 in bin 1: single sample, so no error; empty bins marked */
    CHECK(fabs(C[1] + 1) < 1e-15 && err[1] < 0 && err[5] < 0 && C[5] == 0 && C[0] == 1,
          "sparse: C1 %g err1 %g", C[1], err[1]);
    rh_corr_reset(&c);
    CHECK(c.nsamples == 0 && c.nbins == 20 && c.L == 100 && c.bin[1].ns == 0, "reset");
    double z[3] = {0, 0, 0};
    rh_corr_sample(&c, x, y, z, 3, 0);
    CHECK(rh_corr_result(&c, xb, C, err, NULL) == RH_ESTATE, "all-zero velocities");
}

/* ---- fit ------------------------------------------------------------------------------ */

static void synth(gsl_rng *r, int n, const double *p, double *x, double *C, double *e)
{
    for (int i = 0; i < n; i++) {
        x[i] = 0.25 * (i + 1);
        double t = p[0] * exp(-x[i] / p[1]) + p[2] * exp(-x[i] / p[3]);
        e[i] = 0.002 + 0.01 * t;
        C[i] = t + gsl_ran_gaussian(r, e[i]);
    }
}

static int fit_finite(const rh_xi_fit *f)
{
    return isfinite(f->A) && isfinite(f->a) && isfinite(f->B) && isfinite(f->xi) &&
           isfinite(f->A_err) && isfinite(f->a_err) && isfinite(f->B_err) && isfinite(f->xi_err) &&
           isfinite(f->chi2) && isfinite(f->chi2_dof) && isfinite(f->x_min) && isfinite(f->C_min) &&
           isfinite(f->xi_err_scaled);
}

static void test_fit(void)
{
    gsl_rng *r = rng;
    enum { N = 100 };
    const double p[4] = {0.6, 0.8, 0.35, 6.0};
    double x[N], C[N], e[N];
    rh_xi_fit f;

    synth(r, N, p, x, C, e);
    int rc = rh_corr_fit_xi(x, C, e, N, 0, &f);
    printf("fit: A %.4f+-%.4f a %.4f+-%.4f B %.4f+-%.4f xi %.4f+-%.4f chi2/dof %.2f it %d\n", f.A,
           f.A_err, f.a, f.a_err, f.B, f.B_err, f.xi, f.xi_err, f.chi2_dof, f.iterations);
    CHECK(rc == 0 && f.status == 0 && f.npoints == N && f.dof == N - 4, "fit rc %d", rc);
    CHECK(fabs(f.A - p[0]) < 3 * f.A_err && fabs(f.a - p[1]) < 3 * f.a_err &&
              fabs(f.B - p[2]) < 3 * f.B_err && fabs(f.xi - p[3]) < 3 * f.xi_err,
          "parameters beyond 3 errors");
    CHECK(f.chi2_dof > 0.6 && f.chi2_dof < 1.5, "chi2/dof %.2f", f.chi2_dof);
    CHECK(f.xi_err > 0 && f.xi_err < 0.2 * f.xi, "xi_err %.3g", f.xi_err);

    /* over replicas the reported errors are the actual scatter */
    const int reps = 200;
    double pull2[4] = {0}, in2 = 0;
    int fails = 0;
    for (int k = 0; k < reps; k++) {
        synth(r, N, p, x, C, e);
        if (rh_corr_fit_xi(x, C, e, N, 0, &f) != 0) {
            fails++;
            continue;
        }
        double got[4] = {f.A, f.a, f.B, f.xi}, er[4] = {f.A_err, f.a_err, f.B_err, f.xi_err};
        for (int j = 0; j < 4; j++) {
            double z = (got[j] - p[j]) / er[j];
            pull2[j] += z * z / reps;
        }
        in2 += fabs(f.xi - p[3]) < 2 * f.xi_err;
    }
    printf("fit replicas: %d failed, <pull^2> A %.2f a %.2f B %.2f xi %.2f, xi within 2 err "
           "in %.0f of %d\n",
           fails, pull2[0], pull2[1], pull2[2], pull2[3], in2, reps);
    CHECK(fails == 0, "%d fits failed", fails);
    for (int j = 0; j < 4; j++)
        CHECK(pull2[j] > 0.7 && pull2[j] < 1.45, "parameter %d: <pull^2> %.2f", j, pull2[j]);
    CHECK(in2 >= 0.89 * reps && in2 <= 0.99 * reps, "xi within 2 errors in %.0f", in2);

    /* xmin drops the short decay's region: points used and the fit still holds */
    synth(r, N, p, x, C, e);
    rc = rh_corr_fit_xi(x, C, e, N, 1.0, &f);
    CHECK(rc == 0 && f.npoints == N - 3 && fabs(f.xi - p[3]) < 3 * f.xi_err,
          "xmin: rc %d npoints %d xi %.3f", rc, f.npoints, f.xi);

    /* points with err <= 0 or NaN are skipped */
    synth(r, N, p, x, C, e);
    e[10] = -1;
    C[20] = NAN;
    e[30] = 0;
    rc = rh_corr_fit_xi(x, C, e, N, 0, &f);
    CHECK(rc == 0 && f.npoints == N - 3, "skipping: npoints %d", f.npoints);

    /* failures: no NaN, documented codes */
    rc = rh_corr_fit_xi(x, C, e, 5, 0, &f);
    CHECK(rc == RH_ERANGE && f.status == RH_ERANGE && f.xi == 0 && fit_finite(&f),
          "too few points: rc %d", rc);
    for (int i = 0; i < N; i++) {
        C[i] = gsl_ran_gaussian(r, 0.01);
        e[i] = 0.01;
    }
    rc = rh_corr_fit_xi(x, C, e, N, 0, &f);
    printf("fit of pure noise: rc %d xi %.3g +- %.3g\n", rc, f.xi, f.xi_err);
    CHECK((rc == 0 || rc == RH_EUNSTABLE) && fit_finite(&f), "noise fit: rc %d", rc);
    for (int i = 0; i < N; i++) {
        C[i] = 0.5 * exp(-x[i] / 3);
        e[i] = 1e-3;
    }
    rc = rh_corr_fit_xi(x, C, e, N, 0, &f);
    printf("fit of one exponential: rc %d a %.3g xi %.3g +- %.3g B %.3g\n", rc, f.a, f.xi, f.xi_err,
           f.B);
    CHECK((rc == 0 || rc == RH_EUNSTABLE) && fit_finite(&f), "single exponential: rc %d", rc);
    CHECK(rh_corr_fit_xi(NULL, C, e, N, 0, &f) == RH_EINVAL, "NULL refused");
}

static void test_minimum(void)
{
    enum { N = 60 };
    double x[N], C[N], e[N];
    const double lam = 3, k = 2 * PI / 20;
    for (int i = 0; i < N; i++) {
        x[i] = 0.5 * i;
        C[i] = exp(-x[i] / lam) * cos(k * x[i]);
        e[i] = 0.01;
    }
    /* d/dx e^{-x/lam} cos(kx) = 0 at tan(kx) = -1/(k lam) */
    double xs = (PI - atan(1 / (k * lam))) / k, cs = exp(-xs / lam) * cos(k * xs);
    double xm, cmin;
    int rc = rh_corr_minimum(x, C, e, N, 0, &xm, &cmin);
    printf("minimum: %.4f (exact %.4f, grid 0.5), C %.5f (exact %.5f)\n", xm, xs, cmin, cs);
    /* the grid alone is 0.094 off; the parabola leaves the third-order term */
    CHECK(rc == 0 && fabs(xm - xs) < 0.04 && fabs(cmin - cs) < 1e-3, "minimum %.4f vs %.4f", xm,
          xs);
    rh_xi_fit f;
    rh_corr_fit_xi(x, C, e, N, 0, &f);
    CHECK(f.has_min && f.x_min == xm && f.C_min == cmin, "minimum in the fit result");
    /* beyond the dip the next minimum is deeper than nothing: restricted range */
    rc = rh_corr_minimum(x, C, e, 14, 0, &xm, &cmin);
    CHECK(rc == RH_ERANGE && xm == x[13], "monotone part: rc %d at %.3f", rc, xm);
    e[15] = -1; /* a missing point next to the minimum is stepped over */
    rc = rh_corr_minimum(x, C, e, N, 0, &xm, &cmin);
    CHECK(rc == 0 && fabs(xm - xs) < 0.1, "gap: %.4f", xm);
    CHECK(rh_corr_minimum(x, C, e, N, 100, &xm, &cmin) == RH_ERANGE, "no usable point");
}

/* The integral length on curves with a known answer: C = e^{-x/lam} cos(kx) crosses zero at
 * pi/(2k), and its integral up to there is exact; noise of known err gives pulls whose
 * spread checks the propagated errors; a curve that stays positive gives the integral over
 * the range flagged has_zero = 0. */
static void test_int_length(void)
{
    gsl_rng *r = rng;
    enum { N = 101 };
    double x[N], C0[N], C[N], e[N];
    const double lam = 3, k = 2 * PI / 20, dx = 0.17;
    const double xz = PI / (2 * k); /* 5 */
    /* int_0^xz e^{-x/lam} cos(kx) dx = Re[(1 - e^{-(1/lam - ik) xz}) / (1/lam - ik)] */
    double al = 1 / lam, E = exp(-al * xz);
    double exact = (al * (1 - E * cos(k * xz)) + k * E * sin(k * xz)) / (al * al + k * k);
    for (int i = 0; i < N; i++) {
        x[i] = dx * i;
        C0[i] = exp(-x[i] / lam) * cos(k * x[i]);
        e[i] = i ? 0.01 : 0;
    }
    rh_xi_int q;
    int rc = rh_corr_int_length(x, C0, e, N, 0, &q);
    printf("integral length: %.5f (exact %.5f), zero %.5f (exact %.5f), errors %.4f %.4f\n",
           q.xi_int, exact, q.x_zero, xz, q.xi_int_err, q.x_zero_err);
    /* linear interpolation of the zero is off by the curvature, ~h^2 C''/(8 C') */
    CHECK(rc == 0 && q.has_zero && fabs(q.x_zero - xz) < 5e-3 && fabs(q.xi_int - exact) < 2e-3,
          "noiseless: xi_int %.5f vs %.5f, zero %.5f vs %.5f", q.xi_int, exact, q.x_zero, xz);
    /* pulls over replicas.  The zero's first-order error needs err well below the slope
     * times the spacing (e^{-5/3} k * 0.17 ~ 0.01): at 0.01 noise makes earlier crossings
     * and the first one is biased early; the integral, to which the points near the zero
     * add little, stays right. */
    /* pulls about the noiseless values on the same grid (the trapezoid's own error, 7e-4,
     * is part of the definition, not noise) */
    const double ref_int = q.xi_int, ref_zero = q.x_zero;
    const double noise[2] = {0.001, 0.01};
    for (int s = 0; s < 2; s++) {
        const int reps = 2000;
        double pi2 = 0, pz2 = 0;
        for (int i = 1; i < N; i++)
            e[i] = noise[s];
        for (int t = 0; t < reps; t++) {
            for (int i = 0; i < N; i++)
                C[i] = C0[i] + (i ? gsl_ran_gaussian(r, e[i]) : 0);
            rh_corr_int_length(x, C, e, N, 0, &q);
            pi2 += pow((q.xi_int - ref_int) / q.xi_int_err, 2) / reps;
            pz2 += pow((q.x_zero - ref_zero) / q.x_zero_err, 2) / reps;
        }
        printf("integral length pulls, err %.3f: <pull^2> %.3f (xi_int), %.3f (x_zero)\n", noise[s],
               pi2, pz2);
        CHECK(fabs(pi2 - 1) < 0.15, "err %.3f: xi_int pull^2 %.3f", noise[s], pi2);
        if (s == 0) CHECK(fabs(pz2 - 1) < 0.2, "err %.3f: x_zero pull^2 %.3f", noise[s], pz2);
    }
    for (int i = 1; i < N; i++)
        e[i] = 0.01;

    /* stays positive: the integral over the range, flagged */
    for (int i = 0; i < N; i++)
        C[i] = exp(-x[i] / lam);
    rc = rh_corr_int_length(x, C, e, N, 0, &q);
    double whole = lam * (1 - exp(-x[N - 1] / lam));
    CHECK(rc == 0 && !q.has_zero && q.x_zero == 0 && fabs(q.xi_int - whole) < 2e-3,
          "no zero: xi_int %.4f vs %.4f, has_zero %d", q.xi_int, whole, q.has_zero);
    /* points below xmin and points without data are stepped over */
    for (int i = 0; i < N; i++)
        C[i] = C0[i];
    e[3] = -1;
    C[3] = 0; /* a bin without data reads C = 0: not a zero */
    rc = rh_corr_int_length(x, C, e, N, 1.0, &q);
    CHECK(rc == 0 && fabs(q.x_zero - xz) < 5e-3 && fabs(q.xi_int - exact) < 0.02,
          "xmin 1 and a hole: zero %.4f, xi_int %.4f", q.x_zero, q.xi_int);
    CHECK(rh_corr_int_length(x, C, e, N, 1e3, &q) == RH_ERANGE && q.xi_int == 0, "no usable point");
    CHECK(rh_corr_int_length(NULL, C, e, N, 0, &q) == RH_EINVAL, "NULL refused");
}

static const tu_case cases[] = {TU_CASE(test_reference),  TU_CASE(test_lees_edwards),
                                TU_CASE(test_cosine),     TU_CASE(test_spectrum),
                                TU_CASE(test_scale),      TU_CASE(test_corr_args),
                                TU_CASE(test_fit),        TU_CASE(test_minimum),
                                TU_CASE(test_int_length), {0}};

int main(int argc, char **argv)
{
    rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 2013);
    int rc = tu_main(argc, argv, cases);
    gsl_rng_free(rng);
    return rc;
}
