/* The switching detector (core/analysis/switch.h) on synthetic series with planted switches.
 *
 * 1. A two-state stress series (fluid ~ 1e-4, solid ~ 1e-2, lognormal noise of 30% that
 *    never reaches the other state's threshold) with 41 planted dwells of known lengths:
 *    exactly the 40 planted switches, alternating, at the planted steps; the dwell
 *    statistics of each state are the planted ones exactly (the first dwell, whose
 *    beginning is unseen, and the last, unfinished one not counted); the errors are the
 *    standard errors of the planted dwells; switches per unit strain and time, the time
 *    fractions, the dwell under way.
 * 2. Noise between the thresholds, and excursions that reach one threshold from inside its
 *    own state, never switch (hysteresis).
 * 3. The same series as rates (low = solid): the states come out mirrored.
 * 4. smooth=K: a one-step spike beyond the other threshold is not a switch; a lasting
 *    change is, K-ish samples late.
 * 5. Edges: thresholds must be finite and ordered; non-finite values are skipped; reset
 *    keeps the thresholds and forgets the rest; thresholds from a bimodal fit of the series
 *    lie at the two planted levels; a single-peaked series gives RH_ESTATE. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "error.h"
#include "switch.h"
#include "testutil.h"

#define NDWELL 41
#define DGAMMA 1e-4 /* strain per step */
#define DT     0.01

static const double LEVEL[2] = {1e-4, 1e-2}; /* fluid, solid */

/* Planted series: dwell k lasts len[k] steps in state (k % 2 == 0 ? fluid : solid). */
static long len[NDWELL];
static long total;
static gsl_rng *rng; /* one stream for all cases, seeded in main */

static void plant(gsl_rng *r)
{
    total = 0;
    for (int k = 0; k < NDWELL; k++) {
        len[k] = 200 + (long)gsl_rng_uniform_int(r, 3000);
        total += len[k];
    }
}

static double value_at(gsl_rng *r, int state)
{
    return LEVEL[state] * exp(0.3 * gsl_ran_gaussian(r, 1.0));
}

static void feed_series(rh_switch *w, gsl_rng *r, int as_rate, long *switch_steps, int *nsw,
                        int *order_ok)
{
    long step = 0;
    *nsw = 0;
    *order_ok = 1;
    int expect = RH_SW_SOLID;
    for (int k = 0; k < NDWELL; k++) {
        int state = k % 2 ? RH_SW_SOLID : RH_SW_FLUID;
        for (long i = 0; i < len[k]; i++) {
            step++;
            double v = value_at(r, state);
            if (as_rate) v = 1e-6 / v; /* solid: low rate */
            if (rh_switch_feed(w, step, step * DGAMMA, step * DT, v)) {
                if (*nsw < NDWELL) switch_steps[*nsw] = step;
                (*nsw)++;
                if (w->state != expect) *order_ok = 0;
                expect = 1 - expect;
            }
        }
    }
}

/* One sample at the next step of a running counter (strain and time follow the step). */
static long s;
static int feed(rh_switch *w, double v)
{
    s++;
    return rh_switch_feed(w, s, s * DGAMMA, s * DT, v);
}

static void check_stats(const rh_switch *w, const char *label)
{
    rh_switch_res res;
    rh_switch_result(w, &res);
    /* the planted complete dwells: 1 .. NDWELL-2 */
    double sum[2] = {0, 0}, sum2[2] = {0, 0};
    long cnt[2] = {0, 0};
    for (int k = 1; k < NDWELL - 1; k++) {
        int st = k % 2 ? RH_SW_SOLID : RH_SW_FLUID;
        sum[st] += (double)len[k];
        sum2[st] += (double)len[k] * (double)len[k];
        cnt[st]++;
    }
    const rh_dwell_res *d[2] = {&res.fluid, &res.solid};
    const char *nm[2] = {"fluid", "solid"};
    for (int st = 0; st < 2; st++) {
        double mean = sum[st] / cnt[st];
        double var = (sum2[st] - cnt[st] * mean * mean) / (cnt[st] - 1);
        double err = sqrt(var / cnt[st]);
        CHECK(d[st]->count == cnt[st], "[%s] %s: %ld complete dwells (planted %ld)", label, nm[st],
              d[st]->count, cnt[st]);
        CHECK(fabs(d[st]->time - mean * DT) < 1e-9 * mean * DT,
              "[%s] %s: mean dwell time %.6g = planted %.6g", label, nm[st], d[st]->time,
              mean * DT);
        CHECK(fabs(d[st]->strain - mean * DGAMMA) < 1e-9 * mean * DGAMMA,
              "[%s] %s: mean dwell strain %.6g = planted %.6g", label, nm[st], d[st]->strain,
              mean * DGAMMA);
        CHECK(fabs(d[st]->time_err - err * DT) < 1e-6 * err * DT &&
                  fabs(d[st]->strain_err - err * DGAMMA) < 1e-6 * err * DGAMMA,
              "[%s] %s: errors are the standard errors of the planted dwells (%.4g, %.4g)", label,
              nm[st], d[st]->time_err, err * DT);
    }
    double observed = (double)(total - 1) * DT;
    CHECK(fabs(res.time - observed) < 1e-9 * observed &&
              fabs(res.rate_time - (NDWELL - 1) / observed) < 1e-9 * res.rate_time &&
              fabs(res.rate_strain - (NDWELL - 1) / ((total - 1) * DGAMMA)) <
                  1e-9 * res.rate_strain,
          "[%s] %ld switches over time %.6g: %.6g per unit time, %.6g per unit strain", label,
          res.switches, res.time, res.rate_time, res.rate_strain);
    double occ[2] = {-1, 0}; /* intervals up to each sample, by the state before it */
    for (int k = 0; k < NDWELL; k++)
        occ[k % 2] += (double)len[k];
    CHECK(fabs(res.fluid.frac - occ[0] * DT / observed) < 1e-9 &&
              fabs(res.solid.frac - occ[1] * DT / observed) < 1e-9,
          "[%s] time fractions fluid %.4f, solid %.4f as planted", label, res.fluid.frac,
          res.solid.frac);
    CHECK(fabs(res.current_time - (len[NDWELL - 1] - 1) * DT) < 1e-9,
          "[%s] the dwell under way: %.6g (planted %.6g so far)", label, res.current_time,
          (len[NDWELL - 1] - 1) * DT);
}

/* 1. the stress series */
static void stress_series(void)
{
    gsl_rng *r = rng;
    rh_switch w;
    CHECK(rh_switch_init(&w, RH_SW_SXY, 1e-3, 3e-3, 1) == 0, "init on sxy, low 1e-3, high 3e-3");
    CHECK(w.state == RH_SW_UNKNOWN, "the state is unknown before the first sample");
    long at[NDWELL];
    int nsw, order_ok;
    gsl_rng_set(r, 777);
    feed_series(&w, r, 0, at, &nsw, &order_ok);
    CHECK(nsw == NDWELL - 1 && w.switches == NDWELL - 1 && w.to_solid == NDWELL / 2 &&
              w.to_fluid == (NDWELL - 1) / 2,
          "exactly the %d planted switches (got %d: %ld to solid, %ld to fluid)", NDWELL - 1, nsw,
          w.to_solid, w.to_fluid);
    CHECK(order_ok, "they alternate, starting fluid -> solid");
    long cum = 0, bad = 0;
    for (int k = 0; k < NDWELL - 1 && k < nsw; k++) {
        cum += len[k];
        bad += at[k] != cum + 1;
    }
    CHECK(bad == 0, "each at its planted step (the first sample of the new state)");
    check_stats(&w, "sxy");
    CHECK(w.state == RH_SW_FLUID, "the series ends fluid (%s)", rh_switch_state_name(w.state));
}

/* 2. hysteresis: values between the thresholds and excursions within a state */
static void hysteresis(void)
{
    rh_switch w;
    rh_switch_init(&w, RH_SW_SXY, 1e-3, 3e-3, 1);
    s = 0;
    int any = 0;
    for (int i = 0; i < 100; i++)
        any |= feed(&w, 1e-4);
    for (int i = 0; i < 1000; i++)
        any |= feed(&w, 1.05e-3 + 1.9e-3 * (i % 7) / 7.0);
    for (int i = 0; i < 50; i++)
        any |= feed(&w, 1e-3);
    CHECK(!any && w.state == RH_SW_FLUID && w.switches == 0,
          "values between the thresholds and at the fluid threshold never switch");
    CHECK(feed(&w, 3e-3) == 1 && w.state == RH_SW_SOLID, "reaching high (>=) switches to solid");
    any = 0;
    for (int i = 0; i < 500; i++)
        any |= feed(&w, 1.01e-3 + 5e-3 * (i % 3));
    CHECK(!any && w.state == RH_SW_SOLID, "excursions down to just above low do not switch back");
    CHECK(isnan(w.left_strain) && isnan(w.left_time),
          "the first switch left a dwell whose beginning was not seen (NaN)");
}

/* 3. the same series as rates: low values are solid */
static void rate_series(void)
{
    gsl_rng *r = rng;
    rh_switch w;
    long at[NDWELL];
    int nsw, order_ok;
    CHECK(rh_switch_init(&w, RH_SW_RATE, 1e-6 / 3e-3, 1e-6 / 1e-3, 1) == 0, "init on rate");
    gsl_rng_set(r, 777);
    feed_series(&w, r, 1, at, &nsw, &order_ok);
    CHECK(nsw == NDWELL - 1 && order_ok,
          "rates: the %d planted switches, fluid -> solid first (low rate = solid)", nsw);
    check_stats(&w, "rate");
}

/* 4. smoothing */
static void smoothing(void)
{
    rh_switch w;
    int any;
    rh_switch_init(&w, RH_SW_SXY, 1e-3, 3e-3, 20);
    s = 0;
    for (int i = 0; i < 200; i++)
        feed(&w, 1e-4);
    any = feed(&w, 2e-2);
    for (int i = 0; i < 200; i++)
        any |= feed(&w, 1e-4);
    CHECK(!any && w.state == RH_SW_FLUID, "smooth=20: a one-sample spike to 2e-2 is no switch");
    long lag = -1;
    for (int i = 0; i < 200 && lag < 0; i++)
        if (feed(&w, 1e-2)) lag = i;
    CHECK(lag >= 3 && lag <= 20, "a lasting jump to 1e-2 switches %ld samples late", lag);
}

/* 5. edges */
static void edges(void)
{
    rh_switch w;
    CHECK(rh_switch_init(&w, RH_SW_SXY, 2, 1, 1) == RH_ERANGE &&
              rh_switch_init(&w, RH_SW_SXY, NAN, 1, 1) == RH_ERANGE &&
              rh_switch_init(&w, RH_SW_SXY, 0, INFINITY, 1) == RH_ERANGE &&
              rh_switch_init(&w, RH_SW_SXY, 0, 1, 0.5) == RH_ERANGE &&
              rh_switch_init(&w, 7, 0, 1, 1) == RH_ERANGE,
          "bad thresholds, smoothing or variable: RH_ERANGE");
    rh_switch_init(&w, RH_SW_SXY, 1e-3, 3e-3, 1);
    s = 0;
    feed(&w, 1e-4);
    CHECK(feed(&w, NAN) == 0 && feed(&w, INFINITY) == 0 && w.fed == 1 && w.state == RH_SW_FLUID,
          "non-finite values are skipped");
    feed(&w, 1e-2);
    rh_switch_reset(&w);
    CHECK(w.on && w.low == 1e-3 && w.high == 3e-3 && w.switches == 0 && w.fed == 0 &&
              w.state == RH_SW_UNKNOWN,
          "reset keeps the thresholds, forgets the state and the counts");
    rh_switch_result(&w, &(rh_switch_res){0});
}

/* thresholds from a bimodal fit */
static void bimodal_thresholds(void)
{
    gsl_rng *r = rng;
    size_t n = (size_t)total;
    double *x = malloc(n * sizeof *x);
    gsl_rng_set(r, 99);
    size_t i = 0;
    for (int k = 0; k < NDWELL; k++)
        for (long j = 0; j < len[k]; j++)
            x[i++] = value_at(r, k % 2);
    rh_bimodal b;
    double lo = 0, hi = 0;
    int rc = rh_bimodal_fit(x, n, RH_BIMODAL_LOG, &b);
    CHECK(rc == 0 && rh_switch_from_bimodal(&b, &lo, &hi) == 0 && fabs(log(lo / LEVEL[0])) < 0.05 &&
              fabs(log(hi / LEVEL[1])) < 0.05,
          "thresholds at the peaks of a log bimodal fit: %.4g %.4g (planted %g %g)", lo, hi,
          LEVEL[0], LEVEL[1]);
    for (i = 0; i < n; i++)
        x[i] = value_at(r, 0);
    rc = rh_bimodal_fit(x, n, RH_BIMODAL_LOG, &b);
    CHECK(rc == 0 && rh_switch_from_bimodal(&b, &lo, &hi) == RH_ESTATE,
          "a single peak: no thresholds (RH_ESTATE)");
    free(x);
}

static const tu_case cases[] = {TU_CASE(stress_series),
                                TU_CASE(hysteresis),
                                TU_CASE(rate_series),
                                TU_CASE(smoothing),
                                TU_CASE(edges),
                                TU_CASE(bimodal_thresholds),
                                {0}};

int main(int argc, char **argv)
{
    rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 12345);
    plant(rng);
    int rc = tu_main(argc, argv, cases);
    gsl_rng_free(rng);
    return rc;
}
