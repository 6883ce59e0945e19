/* Blocking errors against AR(1) series with known integrated correlation time, and the
 * steady-state test of rh_series against series with and without drift. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "error.h"
#include "stats.h"
#include "testutil.h"

static gsl_rng *rng; /* one stream for all cases, seeded in main */

/* x_t = a x_{t-1} + g_t, g ~ N(0,1), started in the stationary state: var = 1/(1-a^2),
 * sum of the autocorrelation function 1 + 2 sum_t a^t = (1+a)/(1-a). */
static void ar1_fill(rh_block *b, gsl_rng *r, double a, long n, double offset)
{
    double x = gsl_ran_gaussian(r, 1 / sqrt(1 - a * a));
    for (long t = 0; t < n; t++) {
        rh_block_add(b, offset + x);
        x = a * x + gsl_ran_gaussian(r, 1);
    }
}

static void test_ar1(void)
{
    gsl_rng *r = rng;
    const double as[] = {0.9, 0.99};
    const long n = 1000000;
    for (int ia = 0; ia < 2; ia++) {
        double a = as[ia];
        double var = 1 / (1 - a * a), g = (1 + a) / (1 - a);
        double se = sqrt(var * g / n), se_naive = sqrt(var / n);
        for (int rep = 0; rep < 3; rep++) {
            rh_block b;
            rh_block_init(&b);
            ar1_fill(&b, r, a, n, 0);
            rh_block_res res;
            int rc = rh_block_result(&b, &res);
            printf("ar1 a=%.2f rep %d: err %.4g (analytic %.4g, ratio %.3f +- %.3f) block %llu "
                   "x %llu, naive %.4g (analytic %.4g), tau_int %.1f (analytic %.1f)\n",
                   a, rep, res.err, se, res.err / se, res.err_err / se,
                   (unsigned long long)res.block_size, (unsigned long long)res.nblocks,
                   res.err_naive, se_naive, res.tau_int, g / 2);
            CHECK(rc == 0, "rh_block_result rc %d", rc);
            CHECK(res.n == (uint64_t)n, "count %llu", (unsigned long long)res.n);
            CHECK(res.converged, "a=%.2f: long series not converged", a);
            CHECK(fabs(res.err / se - 1) < 0.15, "a=%.2f: blocking err %.4g vs analytic %.4g", a,
                  res.err, se);
            CHECK(fabs(res.err_naive / se_naive - 1) < 0.03, "a=%.2f: naive %.4g vs %.4g", a,
                  res.err_naive, se_naive);
            /* the naive error is short by sqrt((1+a)/(1-a)) */
            double factor = res.err / res.err_naive;
            CHECK(fabs(factor / sqrt(g) - 1) < 0.15, "a=%.2f: err/naive %.3f vs %.3f", a, factor,
                  sqrt(g));
            CHECK(fabs(res.tau_int / (g / 2) - 1) < 0.3, "a=%.2f: tau_int %.2f vs %.2f", a,
                  res.tau_int, g / 2);
            CHECK(fabs(res.mean) < 4 * se, "a=%.2f: mean %.4g beyond 4 analytic errors", a,
                  res.mean);
            CHECK(res.block_size * res.nblocks <= res.n && res.nblocks >= RH_BLOCK_MIN_BLOCKS,
                  "block bookkeeping %llu x %llu", (unsigned long long)res.block_size,
                  (unsigned long long)res.nblocks);
            CHECK(res.err_err > 0 && res.err_err < 0.2 * res.err, "err_err %.3g", res.err_err);
        }
    }
}

static void test_white(void)
{
    gsl_rng *r = rng;
    const long n = 1000000;
    rh_block b;
    rh_block_init(&b);
    for (long t = 0; t < n; t++)
        rh_block_add(&b, 5 + gsl_ran_gaussian(r, 2));
    rh_block_res res;
    rh_block_result(&b, &res);
    printf("white: err %.4g (analytic %.4g) block %llu tau_int %.3f\n", res.err, 2 / sqrt(n),
           (unsigned long long)res.block_size, res.tau_int);
    CHECK(res.converged, "white noise not converged");
    CHECK(res.block_size <= 4, "white noise block size %llu", (unsigned long long)res.block_size);
    CHECK(fabs(res.err / (2 / sqrt(n)) - 1) < 0.05, "white err %.4g", res.err);
    CHECK(fabs(res.mean - 5) < 4 * 2 / sqrt(n), "white mean %.6f", res.mean);
    CHECK(fabs(res.var / 4 - 1) < 0.01, "white var %.4f", res.var);
}

/* The error bar covers the true mean as often as a Gaussian one should, with n = 2^14
 * samples of a correlation time ~10: the bias of the chosen block size is small. */
static void test_coverage(void)
{
    gsl_rng *r = rng;
    const int reps = 200;
    const long n = 1 << 14;
    int covered = 0, conv = 0;
    for (int k = 0; k < reps; k++) {
        rh_block b;
        rh_block_init(&b);
        ar1_fill(&b, r, 0.9, n, 0);
        rh_block_res res;
        rh_block_result(&b, &res);
        covered += fabs(res.mean) < 1.96 * res.err;
        conv += res.converged;
    }
    double f = (double)covered / reps;
    printf("coverage a=0.9 n=%ld: %.3f of %d inside 1.96 err (Gaussian 0.95), %d converged\n", n, f,
           reps, conv);
    CHECK(f > 0.88 && f < 0.99, "coverage %.3f", f);
    /* the test's own 5% false alarms at the top levels leave a few without plateau */
    CHECK(conv >= reps - 10, "%d of %d converged", conv, reps);
}

static void test_short(void)
{
    gsl_rng *r = rng;
    rh_block b;
    rh_block_init(&b);
    rh_block_res res;
    CHECK(rh_block_result(&b, &res) == RH_ESTATE, "empty accumulator not refused");
    rh_block_add(&b, 1.5);
    CHECK(rh_block_result(&b, &res) == RH_ESTATE && res.mean == 1.5 && res.err == 0, "one sample");
    CHECK(rh_block_add(&b, NAN) == RH_EINVAL && b.count == 1, "NaN refused");
    CHECK(rh_block_add(&b, INFINITY) == RH_EINVAL && b.count == 1, "inf refused");

    /* an integrated correlation time of ~100 samples and 1000 or 8000 samples: flagged,
     * with the error taken at the largest level that still has 16 blocks */
    const double a = 0.99;
    const long lens[2] = {1000, 8000};
    for (int q = 0; q < 2; q++) {
        double se = sqrt(1 / (1 - a * a) * (1 + a) / (1 - a) / lens[q]);
        int flagged = 0;
        double ratio = 0;
        for (int k = 0; k < 20; k++) {
            rh_block_init(&b);
            ar1_fill(&b, r, a, lens[q], 0);
            rh_block_result(&b, &res);
            flagged += !res.converged;
            CHECK(res.converged || (res.nblocks >= RH_BLOCK_FALLBACK_BLOCKS &&
                                    res.nblocks < 2 * RH_BLOCK_FALLBACK_BLOCKS),
                  "flagged result taken at %llu blocks", (unsigned long long)res.nblocks);
            ratio += res.err / se / 20;
        }
        printf("short a=0.99 n=%ld: %d of 20 flagged, <err/analytic> %.2f\n", lens[q], flagged,
               ratio);
        /* a flagged error is not short (the fitted blocking curve; plain blocking at 16
         * blocks gave 0.6-0.8 here), and at 10 tau_int at most a factor 2 high */
        CHECK(ratio > 0.9 && ratio < 2.2, "flagged errors: <err/analytic> %.2f", ratio);
        CHECK(flagged == 20, "only %d of 20 short series flagged", flagged);
    }

    /* white noise needs no long series */
    rh_block_init(&b);
    for (int t = 0; t < 200; t++)
        rh_block_add(&b, gsl_ran_gaussian(r, 1));
    rh_block_result(&b, &res);
    CHECK(res.converged, "200 white samples flagged");

    /* constant series: zero error, accepted */
    rh_block_init(&b);
    for (int t = 0; t < 1000; t++)
        rh_block_add(&b, 0.25);
    CHECK(rh_block_result(&b, &res) == 0 && res.mean == 0.25 && res.err == 0 && res.converged,
          "constant series: mean %g err %g", res.mean, res.err);
}

/* A huge mean does not eat the precision of the error, and a copy of the struct (what a
 * checkpoint stores) continues exactly like the original. */
static void test_shift_and_copy(void)
{
    gsl_rng *r1 = gsl_rng_alloc(gsl_rng_mt19937), *r2 = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r1, 77);
    gsl_rng_set(r2, 77);
    rh_block b1, b2;
    rh_block_init(&b1);
    rh_block_init(&b2);
    ar1_fill(&b1, r1, 0.9, 200000, 0);
    ar1_fill(&b2, r2, 0.9, 200000, 1e8);
    rh_block_res s1, s2;
    rh_block_result(&b1, &s1);
    rh_block_result(&b2, &s2);
    CHECK(s1.level == s2.level && fabs(s2.err / s1.err - 1) < 1e-5 &&
              fabs(s2.mean - 1e8 - s1.mean) < 1e-6,
          "offset 1e8 changes the result: err %.10g vs %.10g", s2.err, s1.err);

    rh_block c;
    rh_block_init(&c);
    rh_block saved;
    for (int t = 0; t < 100000; t++) {
        rh_block_add(&c, sin(0.01 * t) + 1e-3 * t);
        if (t == 54321) saved = c;
    }
    for (int t = 54322; t < 100000; t++)
        rh_block_add(&saved, sin(0.01 * t) + 1e-3 * t);
    rh_block_res rc, rs;
    rh_block_result(&c, &rc);
    rh_block_result(&saved, &rs);
    CHECK(memcmp(&rc, &rs, sizeof rc) == 0, "copied accumulator diverged");
    rh_block_reset(&c);
    CHECK(c.count == 0 && rh_block_result(&c, &rc) == RH_ESTATE, "reset");
    gsl_rng_free(r1);
    gsl_rng_free(r2);
}

static void test_ring(void)
{
    rh_series s;
    CHECK(rh_series_init(&s, 0) == RH_EINVAL, "capacity 0 refused");
    CHECK(rh_series_init(&s, 1000) == 0, "init");
    for (int i = 0; i < 2500; i++)
        rh_series_push(&s, 1e-3 * i, i);
    double g, v;
    CHECK(rh_series_count(&s) == 1000 && s.total == 2500, "count %zu total %llu",
          rh_series_count(&s), (unsigned long long)s.total);
    CHECK(rh_series_get(&s, 0, &g, &v) == 0 && v == 1500 && g == 1e-3 * 1500, "oldest %g", v);
    CHECK(rh_series_get(&s, 999, &g, &v) == 0 && v == 2499, "newest %g", v);
    CHECK(rh_series_get(&s, 1000, &g, &v) == RH_ERANGE, "get past the end");
    double buf[5], gb[5];
    CHECK(rh_series_copy(&s, 10, 5, gb, buf) == 0 && buf[0] == 1510 && buf[4] == 1514 &&
              gb[4] == 1e-3 * 1514,
          "copy");
    CHECK(rh_series_copy(&s, 998, 5, gb, buf) == RH_ERANGE, "copy past the end");
    CHECK(rh_series_push(&s, NAN, 1) == RH_EINVAL && s.total == 2500, "NaN strain refused");
    rh_series_clear(&s);
    CHECK(rh_series_count(&s) == 0 && rh_series_get(&s, 0, &g, &v) == RH_ERANGE, "clear");
    rh_series_free(&s);
    CHECK(s.value == NULL && s.cap == 0 && rh_series_push(&s, 0, 0) == RH_ESTATE,
          "push after free");
}

static void test_drift(void)
{
    gsl_rng *r = rng;
    const size_t n = 8000;
    const double dg = 1e-4; /* strain per sample */
    rh_series s;
    rh_series_init(&s, 1 << 16);
    rh_drift d;

    /* stationary white noise: steady at the nominal 95% */
    int steady = 0;
    double ratio = 0;
    for (int k = 0; k < 100; k++) {
        rh_series_clear(&s);
        for (size_t i = 0; i < n; i++)
            rh_series_push(&s, dg * i, 3 + gsl_ran_gaussian(r, 1));
        int rc = rh_series_drift(&s, 0, n, &d);
        CHECK(rc == 0 && d.nblocks == 8 && d.nsamples == n, "drift rc %d", rc);
        steady += d.steady;
        ratio += d.err_mean / (1 / sqrt((double)n)) / 100;
    }
    printf("drift: white noise steady in %d of 100 (nominal 95), <err_mean/analytic> %.3f, "
           "k %.3f\n",
           steady, ratio, d.k);
    CHECK(steady >= 85, "stationary series steady in only %d of 100", steady);
    CHECK(ratio > 0.85 && ratio < 1.1, "err_mean off by %.3f", ratio);
    CHECK(fabs(d.k - 2.4469) < 1e-3, "k %.4f", d.k);

    /* stationary but correlated (tau ~ 10 samples, blocks of 8192): still steady */
    steady = 0;
    for (int k = 0; k < 50; k++) {
        rh_series_clear(&s);
        double x = 0;
        for (size_t i = 0; i < 65536; i++) {
            x = 0.9 * x + gsl_ran_gaussian(r, 1);
            rh_series_push(&s, dg * i, x);
        }
        rh_series_drift(&s, 0, 65536, &d);
        steady += d.steady;
    }
    printf("drift: AR(1) a=0.9 steady in %d of 50\n", steady);
    CHECK(steady >= 42, "correlated stationary series steady in only %d of 50", steady);

    /* a drift of 20 errors of the mean over the window: never steady, slope recovered */
    double slope = 20 / sqrt((double)n) / (dg * (n - 1));
    int nsteady = 0, within = 0;
    double pull2 = 0;
    for (int k = 0; k < 100; k++) {
        rh_series_clear(&s);
        for (size_t i = 0; i < n; i++)
            rh_series_push(&s, dg * i, 3 + slope * dg * i + gsl_ran_gaussian(r, 1));
        rh_series_drift(&s, 0, n, &d);
        nsteady += d.steady;
        double pull = (d.slope - slope) / d.slope_err;
        within += fabs(pull) < 3;
        pull2 += pull * pull / 100;
        CHECK(fabs(d.mean - 3 - slope * dg * (n - 1) / 2) < 5 / sqrt((double)n), "mean %g", d.mean);
    }
    printf("drift: slope %.4g: steady in %d of 100, |pull| < 3 in %d, <pull^2> %.2f (t_6: "
           "1.5)\n",
           slope, nsteady, within, pull2);
    CHECK(nsteady <= 2, "drifting series steady in %d of 100", nsteady);
    CHECK(within >= 90, "slope within 3 errors in only %d of 100", within);
    CHECK(pull2 > 0.7 && pull2 < 2.5, "<pull^2> %.2f", pull2);

    /* a window across the wrap of the ring gives what the same samples give unwrapped */
    rh_series t;
    rh_series_init(&t, 5000);
    rh_series_clear(&s);
    for (int i = 0; i < 7000; i++) {
        double v = gsl_ran_gaussian(r, 1) + 1e-4 * i;
        rh_series_push(&t, dg * i, v);
        if (i >= 2000) rh_series_push(&s, dg * i, v);
    }
    rh_drift d1, d2;
    CHECK(rh_series_drift(&t, 100, 4000, &d1) == 0 && rh_series_drift(&s, 100, 4000, &d2) == 0 &&
              memcmp(&d1, &d2, sizeof d1) == 0,
          "wrapped window differs");

    /* refused input */
    CHECK(rh_series_drift(&s, 0, 15, &d) == RH_ERANGE, "15 samples refused");
    CHECK(rh_series_drift(&s, 4990, 20, &d) == RH_ERANGE, "window past the end refused");
    CHECK(rh_series_drift(&s, 0, 20, &d) == 0 && d.nblocks == 4, "20 samples: %d blocks",
          d.nblocks);
    rh_series_clear(&s);
    for (int i = 0; i < 100; i++)
        rh_series_push(&s, i == 50 ? 0 : dg * i, 1);
    CHECK(rh_series_drift(&s, 0, 100, &d) == RH_EINVAL, "decreasing strain refused");
    rh_series_clear(&s);
    for (int i = 0; i < 100; i++)
        rh_series_push(&s, 0.5, i);
    CHECK(rh_series_drift(&s, 0, 100, &d) == RH_EINVAL, "constant strain refused");
    rh_series_clear(&s);
    for (int i = 0; i < 100; i++)
        rh_series_push(&s, dg * i, 2);
    CHECK(rh_series_drift(&s, 0, 100, &d) == 0 && d.steady && d.slope == 0,
          "constant series: slope %g steady %d", d.slope, d.steady);
    rh_series_free(&t);
    rh_series_free(&s);
}

/* Series whose integrated correlation time is a large part of the window, as the
 * campaign's windows at low rates are: 4096 samples with tau_int = 19.5, 49.5 and 99.5
 * (the series covers 210, 83 and 41 tau_int), too short for Jonsson's test to converge
 * except (mostly) at the first.
 * Over many replicas the reported error must match the true standard error of the mean:
 * chi2/dof = <mean^2/err^2> (true mean 0) near 1 and <err^2>/se^2 near 1.  The plain
 * blocking value at 16 blocks gave chi2/dof of 1.5 to 3 here. */
static void test_long_tau(void)
{
    gsl_rng *r = rng;
    const double as[] = {0.95, 0.98, 0.99};
    const long n = 4096;
    const int reps = 1000;
    for (int ia = 0; ia < 3; ia++) {
        double a = as[ia];
        double se = sqrt(1 / (1 - a * a) * (1 + a) / (1 - a) / n);
        double chi2 = 0, chi2_blk = 0, e2 = 0;
        int conv = 0;
        for (int k = 0; k < reps; k++) {
            rh_block b;
            rh_block_init(&b);
            ar1_fill(&b, r, a, n, 0);
            rh_block_res res;
            rh_block_result(&b, &res);
            chi2 += res.mean * res.mean / (res.err * res.err) / reps;
            chi2_blk += res.mean * res.mean / (res.err_blocking * res.err_blocking) / reps;
            e2 += res.err * res.err / (se * se) / reps;
            conv += res.converged;
        }
        printf("long tau a=%.2f n=%ld (n/tau_int %.0f): chi2/dof %.3f (blocking alone %.3f), "
               "<err^2>/se^2 %.3f, %d of %d converged\n",
               a, n, n / ((1 + a) / (1 - a) / 2), chi2, chi2_blk, e2, conv, reps);
        /* chi2/dof of 1000 replicas scatters by ~0.05-0.1 (heavier tails from noisy errors) */
        CHECK(chi2 > 0.8 && chi2 < 1.25, "a=%.2f: chi2/dof %.3f", a, chi2);
        CHECK(e2 > 0.75 && e2 < 1.35, "a=%.2f: <err^2>/se^2 %.3f", a, e2);
    }
}

/* The ratio of two means that move together, as sxy and p do: y = 1 + 0.1 e, x = 0.3 y +
 * 0.002 f with e, f independent AR(1) (a = 0.9).  The ratio's true value is 0.3, and by the
 * delta method its error is that of the mean of (x - 0.3 y)/<y> = 0.002 f: exactly
 * 0.002 sd_f sqrt((1+a)/(1-a)/n).  Treating x and y as independent gives ~20 times that. */
static void test_ratio(void)
{
    gsl_rng *r = rng;
    const long n = 1 << 16;
    const int reps = 200;
    const double a = 0.9, sd = 1 / sqrt(1 - a * a), g = (1 + a) / (1 - a);
    const double exact = 0.002 * sd * sqrt(g / n);
    double chi2 = 0, ratio = 0, ratio_indep = 0;
    int conv = 0, ok = 1;
    for (int k = 0; k < reps; k++) {
        rh_block bx, by;
        rh_block_cross c;
        rh_block_init(&bx);
        rh_block_init(&by);
        memset(&c, 0, sizeof c);
        double e = gsl_ran_gaussian(r, sd), f = gsl_ran_gaussian(r, sd);
        for (long t = 0; t < n; t++) {
            double y = 1 + 0.1 * e, x = 0.3 * y + 0.002 * f;
            ok &= rh_block_cross_add(&c, &bx, &by, x, y) == 0;
            rh_block_add(&bx, x);
            rh_block_add(&by, y);
            e = a * e + gsl_ran_gaussian(r, 1);
            f = a * f + gsl_ran_gaussian(r, 1);
        }
        rh_block_res q, rx, ry;
        ok &= rh_block_ratio(&bx, &by, &c, &q) == 0;
        rh_block_result(&bx, &rx);
        rh_block_result(&by, &ry);
        double d = q.mean - 0.3;
        chi2 += d * d / (q.err * q.err) / reps;
        ratio += q.err / exact / reps;
        ratio_indep +=
            fabs(q.mean) * sqrt(pow(rx.err / rx.mean, 2) + pow(ry.err / ry.mean, 2)) / exact / reps;
        conv += q.converged;
    }
    printf("ratio of correlated means: <err/exact> %.3f, chi2/dof %.3f, independent-error "
           "formula %.1f x exact, %d of %d converged\n",
           ratio, chi2, ratio_indep, conv, reps);
    CHECK(ok, "cross accumulator refused a pair");
    CHECK(fabs(ratio - 1) < 0.1, "ratio error %.3f x exact", ratio);
    CHECK(chi2 > 0.75 && chi2 < 1.3, "ratio chi2/dof %.3f", chi2);
    CHECK(ratio_indep > 10, "the independent formula is not far off here (%.1f)", ratio_indep);
    CHECK(conv >= reps - 10, "%d of %d converged", conv, reps);

    /* combine(x, y, 1, 0) is x itself, and counts that disagree are refused */
    rh_block bx, by, u;
    rh_block_cross c;
    rh_block_init(&bx);
    rh_block_init(&by);
    memset(&c, 0, sizeof c);
    for (int t = 0; t < 1000; t++) {
        double x = gsl_ran_gaussian(r, 1), y = 5 + gsl_ran_gaussian(r, 1);
        rh_block_cross_add(&c, &bx, &by, x, y);
        rh_block_add(&bx, x);
        rh_block_add(&by, y);
    }
    rh_block_res r1, r2;
    CHECK(rh_block_combine(&bx, &by, &c, 1, 0, &u) == 0, "combine");
    rh_block_result(&bx, &r1);
    rh_block_result(&u, &r2);
    CHECK(fabs(r1.mean - r2.mean) < 1e-12 && fabs(r1.err - r2.err) < 1e-12 * r1.err,
          "combine(1, 0): mean %.15g/%.15g err %.15g/%.15g", r1.mean, r2.mean, r1.err, r2.err);
    /* x - y has variance 2: its naive error is sqrt(2/n) */
    CHECK(rh_block_combine(&bx, &by, &c, 1, -1, &u) == 0, "combine(1,-1)");
    rh_block_result(&u, &r2);
    CHECK(fabs(r2.err_naive / sqrt(2.0 / 1000) - 1) < 0.1 && fabs(r2.mean + 5) < 0.2,
          "x-y: mean %.3f naive err %.4f", r2.mean, r2.err_naive);
    rh_block_add(&bx, 1.0);
    rh_block_add(&by, 1.0);
    CHECK(rh_block_ratio(&bx, &by, &c, &r2) == RH_ESTATE, "cross terms behind: not refused");
}

static const tu_case cases[] = {TU_CASE(test_ar1),
                                TU_CASE(test_white),
                                TU_CASE(test_coverage),
                                TU_CASE(test_short),
                                TU_CASE(test_shift_and_copy),
                                TU_CASE(test_ring),
                                TU_CASE(test_drift),
                                TU_CASE(test_long_tau),
                                TU_CASE(test_ratio),
                                {0}};

int main(int argc, char **argv)
{
    rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 20130101);
    int rc = tu_main(argc, argv, cases);
    gsl_rng_free(rng);
    return rc;
}
