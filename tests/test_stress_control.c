/* Stress control (RH_PROG_STRESS, RH_PROG_STRESS_RAMP, the motor of core/model/include/control.h).
 *
 * Synthetic samples first (the motor alone, against a model of a sample: a steady flow
 * curve sigma_ss(gdot) that the stress follows with a lag, with or without noise):
 * 1. Newtonian samples whose viscosities span 8 decades (1e-3 .. 1e5) settle onto
 *    gdot = sigma_t / eta along the same curve in time (the motor acts on ln gdot: its loop
 *    gain does not depend on the viscosity), without overshoot beyond 5%.
 * 2. A noisy sample (30% lognormal noise, correlated over 10 time units): the mean stress
 *    equals the target to 1% (integral action, no bias).
 * 3. A Herschel-Bulkley sample (yield stress, sigma_ss = sigma_y + K sqrt(gdot), lag over a
 *    strain of 0.02): target 1.5 sigma_y settles onto the rate that carries it.
 * 4. Solids: the motor reverses.  A Kelvin-Voigt solid creeps onto the target (strained
 *    back after the overshoot) and recoils fully when released; a purely elastic one stays
 *    within [0.2, 6] x the target.  A negative target is the mirror image of a positive
 *    one, bit for bit.
 * 5. Saturation: a target the sample cannot carry below rate_max: saturated, the rate at
 *    rate_max and no wind-up (a reachable target afterwards is tracked again within 6 tau).
 * 6. Garbage in: NaN, inf, +-1e300 stresses and target 0 keep |rate| <= rate_max,
 *    finite; target 0 stops the motor.
 * Then the simulated sample (N = 400):
 * 7. Newtonian regime (phi = 0.7, zeta = 1): the steady rate under stress control at the
 *    stress sigma_0 of a rate-controlled run at gdot_0 = 0.01 equals gdot_0 = sigma_0/eta
 *    within the error bars (3 sigma of both runs combined).
 * 8. A step of the target (x2, Newtonian; x1.1, plastic phi = 0.84): after the settling time
 *    of docs/model.md (10 tau_eff) the mean stress over the next 20 tau_eff is within the
 *    documented tolerance (5%); the particles' velocities never lag the flow by more than
 *    SHIFT_TOL (1e-3) of the rate.
 * 9. Hard cases on a jammed sample (phi = 0.84, yield stress ~ 8.5e-3): from rest with a
 *    target 100 x the yield stress, the motor saturates at rate_max with finite stress and
 *    no instability; 1.5 x the yield stress: it comes off the ceiling and tracks; half the
 *    yield stress: the creep dies out; target 0: the sample recoils (the motor reverses),
 *    then comes to rest (|rate| < 1e-5, the strain still by less than 1e-3 of the
 *    recoil); 100 x again: saturated again; the rate is never NaN nor beyond the ceiling.
 * 10. A stress ramp up and down (ramp-stress): the target follows the ramp, the rate rises
 *    and falls with it, and the ramp ends on time.
 * 11. Checkpoints: a stress programme and an oscillation saved half-way and loaded go on
 *    bit for bit as the uninterrupted runs (the motor's and the oscillation's state are
 *    stored, core/io/checkpoint.c). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include <unistd.h>

#include "checkpoint.h"
#include "error.h"
#include "measure.h"
#include "state.h"
#include "test_sample.h"
#include "testutil.h"

static char why[256];
#define DT 0.01

/* ---- synthetic samples ---- */

typedef struct plant {
    int kind; /* 0 Newtonian, 1 Herschel-Bulkley, 2 elastic */
    double eta, sy, k, g;
    double lag_t, lag_g;     /* response: time lag_t + lag_g / gdot */
    double sigma;            /* stress now (before noise) */
    double noise, tcorr, ou; /* lognormal noise amplitude, correlation time, its OU state */
    double strain;
} plant;

static double steady(const plant *p, double gdot)
{
    if (p->kind == 0) return p->eta * gdot;
    return p->sy + p->k * sqrt(gdot);
}

/* One step of the sample at the motor's rate; returns the measured stress. */
static double plant_step(plant *p, double gdot, gsl_rng *r)
{
    p->strain += gdot * DT;
    if (p->kind == 2) {
        p->sigma = p->g * p->strain;
    } else {
        double lag = p->lag_t + (gdot > 0 ? p->lag_g / gdot : 1e30);
        double a = DT / lag;
        p->sigma += (a < 1 ? a : 1) * (steady(p, gdot) - p->sigma);
    }
    if (p->noise > 0) {
        double c = exp(-DT / p->tcorr);
        p->ou = c * p->ou + sqrt(1 - c * c) * gsl_ran_gaussian(r, 1.0);
        return p->sigma * exp(p->noise * p->ou - 0.5 * p->noise * p->noise);
    }
    return p->sigma;
}

static void motor_start(rh_ctrl *c, double gamma, double target, double gdot, double sigma)
{
    rh_ctrl_defaults(c);
    c->gamma = gamma;
    rh_ctrl_start(c, target, gdot, sigma);
}

static void synthetic(gsl_rng *rng)
{
    /* 1. Newtonian over 8 decades of viscosity, time-clocked motor (gamma = 0) */
    const double target = 1e-3;
    double t_settle[5], worst_over = 0, worst_final = 0;
    const double etas[5] = {1e-3, 1e-1, 10, 1e3, 1e5};
    for (int k = 0; k < 5; k++) {
        plant p = {.kind = 0, .eta = etas[k], .lag_t = 5};
        double g0 = target / etas[k] / 10; /* a tenth of the rate that carries the target */
        p.sigma = steady(&p, g0);
        rh_ctrl c;
        rh_ctrl_defaults(&c);
        c.gamma = 0.0;
        c.rate_max = 10;
        c.rate_min = 1e-15;
        rh_ctrl_start(&c, target, g0, p.sigma);
        t_settle[k] = NAN;
        double over = 0;
        for (long i = 1; i <= 200000; i++) {
            double s = plant_step(&p, rh_ctrl_rate(&c), rng);
            rh_ctrl_update(&c, s, DT);
            double dev = s / target - 1;
            if (dev > over) over = dev;
            if (fabs(dev) > 0.05)
                t_settle[k] = NAN;
            else if (isnan(t_settle[k]))
                t_settle[k] = i * DT;
        }
        double fin = fabs(rh_ctrl_rate(&c) * etas[k] / target - 1);
        if (fin > worst_final) worst_final = fin;
        if (over > worst_over) worst_over = over;
    }
    double spread = 0;
    for (int k = 1; k < 5; k++)
        spread = fmax(spread, fabs(t_settle[k] / t_settle[0] - 1));
    CHECK(worst_final < 1e-6,
          "Newtonian, eta 1e-3..1e5: the rate settles on sigma_t/eta (worst %.2g)", worst_final);
    CHECK(spread < 1e-6 && t_settle[0] < 15 * RH_CTRL_TAU,
          "... along the same curve: settled to 5%% after %.1f time = %.2f tau for every eta "
          "(spread %.1g)",
          t_settle[0], t_settle[0] / RH_CTRL_TAU, spread);
    CHECK(worst_over < 0.05, "... overshoot %.3f < 5%%", worst_over);

    /* 2. noise: no bias of the mean stress */
    {
        plant p = {.kind = 0, .eta = 1, .lag_t = 5, .noise = 0.3, .tcorr = 10};
        p.sigma = target;
        rh_ctrl c;
        motor_start(&c, RH_CTRL_GAMMA, target, target, target);
        double sum = 0, sumr = 0;
        long n = 0;
        for (long i = 1; i <= 2000000; i++) {
            double s = plant_step(&p, rh_ctrl_rate(&c), rng);
            rh_ctrl_update(&c, s, DT);
            if (i > 100000) sum += s, sumr += log(rh_ctrl_rate(&c)), n++;
        }
        CHECK(fabs(sum / n / target - 1) < 0.01,
              "noisy Newtonian sample (30%%, correlated over 10): mean stress / target - 1 = %+.4f",
              sum / n / target - 1);
        CHECK(fabs(exp(sumr / n) / target - 1) < 0.05,
              "... geometric mean rate / (sigma_t/eta) - 1 = %+.3f", exp(sumr / n) / target - 1);
    }

    /* 3. Herschel-Bulkley */
    {
        plant p = {.kind = 1, .sy = 1e-2, .k = 0.1, .lag_t = 2, .lag_g = 0.02};
        double want = pow(0.5e-2 / 0.1, 2); /* 2.5e-3 */
        p.sigma = steady(&p, want / 10);
        rh_ctrl c;
        motor_start(&c, RH_CTRL_GAMMA, 1.5e-2, want / 10, p.sigma);
        double t5 = NAN;
        for (long i = 1; i <= 400000; i++) {
            double s = plant_step(&p, rh_ctrl_rate(&c), rng);
            rh_ctrl_update(&c, s, DT);
            if (fabs(s / 1.5e-2 - 1) > 0.01)
                t5 = NAN;
            else if (isnan(t5))
                t5 = i * DT;
        }
        CHECK(fabs(rh_ctrl_rate(&c) / want - 1) < 1e-3 && t5 < 3000,
              "Herschel-Bulkley, target 1.5 sigma_y from a tenth of the rate: gdot -> %.5g "
              "(want %.5g), stress within 1%% after %.0f time",
              rh_ctrl_rate(&c), want, t5);
    }

    /* 4. solids: the motor reverses.  A Kelvin-Voigt solid (sigma = G gamma + eta gdot, the
     * drag of a jammed sample) creeps onto the target and stands there; released (target 0)
     * it recoils all the way.  A purely elastic one (no damping at all) is strained back
     * after the overshoot and stays within a bound of the target. */
    for (int kv = 1; kv >= 0; kv--) {
        const double g = 0.2, eta = kv ? 1.0 : 0.0;
        double strain = 0, sig = 0, minrate = INFINITY, maxs = 0;
        rh_ctrl c;
        motor_start(&c, RH_CTRL_GAMMA, 1e-3, 0, 0);
        for (long i = 1; i <= 300000; i++) {
            double r = rh_ctrl_rate(&c);
            strain += r * DT;
            sig = g * strain + eta * r;
            rh_ctrl_update(&c, sig, DT);
            minrate = fmin(minrate, r);
            maxs = fmax(maxs, sig);
        }
        if (kv) {
            CHECK(minrate < 0 && fabs(sig / 1e-3 - 1) < 0.01 && c.motor == RH_MOTOR_ARRESTED,
                  "Kelvin-Voigt solid from rest, target 1e-3: overshoots to %.3g, is strained "
                  "back (rate down to %.2g) and stands at %.5g",
                  maxs, minrate, sig);
            double crept = strain;
            rh_ctrl_start(&c, 0, rh_ctrl_rate(&c), c.sigma_f);
            for (long i = 1; i <= 100000; i++) {
                double r = rh_ctrl_rate(&c);
                strain += r * DT;
                rh_ctrl_update(&c, g * strain + eta * r, DT);
            }
            CHECK(fabs(strain) < 0.01 * crept && c.motor == RH_MOTOR_ARRESTED,
                  "... released (target 0): recoils from strain %.4g to %.2g in 1000 time, "
                  "stands",
                  crept, strain);
        } else {
            CHECK(minrate < 0 && maxs < 6e-3 && sig > 0.2e-3 && sig < 6e-3 &&
                      fabs(rh_ctrl_rate(&c)) < 1e-4,
                  "purely elastic solid from rest: the motor reverses (rate down to %.2g), the "
                  "stress stays within [0.2, 6] x the target (max %.3g, now %.3g)",
                  minrate, maxs, sig);
        }
    }
    /* the mirror image: a negative target on a Newtonian sample drives the rates of the
     * positive one with the opposite sign, bit for bit */
    {
        rh_ctrl cp, cm;
        motor_start(&cp, RH_CTRL_GAMMA, 3e-3, 0, 0);
        motor_start(&cm, RH_CTRL_GAMMA, -3e-3, 0, 0);
        int mirror = cm.dir == -1;
        for (long i = 1; i <= 100000; i++) {
            double rp = rh_ctrl_rate(&cp), rm = rh_ctrl_rate(&cm);
            if (rm != -rp) mirror = 0;
            rh_ctrl_update(&cp, 0.3 * rp, DT);
            rh_ctrl_update(&cm, 0.3 * rm, DT);
        }
        CHECK(mirror && fabs(rh_ctrl_rate(&cm) / -1e-2 - 1) < 1e-6,
              "target -3e-3 on eta = 0.3: rate %.6g = -sigma_t/eta, the mirror image of +3e-3 "
              "at every step",
              rh_ctrl_rate(&cm));
    }

    /* 5. saturation without wind-up */
    {
        plant p = {.kind = 0, .eta = 1e-2, .lag_t = 5};
        rh_ctrl c;
        motor_start(&c, RH_CTRL_GAMMA, 1.0, 1e-3, 0);
        int events = 0;
        for (long i = 1; i <= 50000; i++) {
            rh_ctrl_update(&c, plant_step(&p, rh_ctrl_rate(&c), rng), DT);
            events += c.changed;
        }
        CHECK(c.motor == RH_MOTOR_SATURATED && rh_ctrl_rate(&c) == c.rate_max && events == 1,
              "target 1 on eta = 0.01 (needs gdot = 100): saturated at rate_max = %g (%d change)",
              rh_ctrl_rate(&c), events);
        c.target = 2e-4; /* carried at gdot = 0.02 */
        double t_back = NAN;
        for (long i = 1; i <= 50000; i++) {
            double s = plant_step(&p, rh_ctrl_rate(&c), rng);
            rh_ctrl_update(&c, s, DT);
            if (isnan(t_back) && fabs(s / c.target - 1) < 0.05) t_back = i * DT;
        }
        CHECK(t_back < 6 * RH_CTRL_TAU && c.motor == RH_MOTOR_TRACKING,
              "... a reachable target afterwards: within 5%% after %.1f time (no wind-up), "
              "tracking",
              t_back);
    }

    /* 6. garbage in */
    {
        rh_ctrl c;
        motor_start(&c, RH_CTRL_GAMMA, 1e-3, 1e-2, 1e-3);
        const double junk[] = {NAN, INFINITY, -INFINITY, 1e300, -1e300, 0, -1, 1e-300};
        int ok = 1;
        for (int rep = 0; rep < 20000; rep++) {
            rh_ctrl_update(&c, junk[rep % 8], DT);
            double g = rh_ctrl_rate(&c);
            if (!(fabs(g) <= c.rate_max) || !isfinite(c.lnrate) || !isfinite(c.sigma_f)) ok = 0;
        }
        CHECK(ok,
              "NaN, +-inf, +-1e300 stresses: the rate stays in [-rate_max, rate_max], the state "
              "finite");
        motor_start(&c, RH_CTRL_GAMMA, 1e-3, 1e-2, 1e-3);
        double g0 = rh_ctrl_rate(&c);
        rh_ctrl_update(&c, NAN, DT);
        CHECK(rh_ctrl_rate(&c) == g0, "a NaN stress leaves the rate as it was");
        motor_start(&c, RH_CTRL_GAMMA, 0.0, 1e-2, 1e-3);
        long i = 0;
        while (c.motor != RH_MOTOR_ARRESTED && i < 100000) {
            rh_ctrl_update(&c, 1e-3 * exp(-(double)i * DT / 50), DT);
            i++;
        }
        CHECK(c.motor == RH_MOTOR_ARRESTED && rh_ctrl_rate(&c) == 0.0 && i * DT < 3 * RH_CTRL_TAU,
              "target 0: the motor stops (rate exactly 0) after %.1f time", i * DT);
        rh_ctrl bad;
        rh_ctrl_defaults(&bad);
        bad.rate_max = 20;
        CHECK(rh_ctrl_check(&bad, why, sizeof why) == RH_ERANGE, "rate_max 20 refused: %s", why);
        rh_ctrl_defaults(&bad);
        bad.tau = 0;
        CHECK(rh_ctrl_check(&bad, why, sizeof why) == RH_ERANGE, "tau 0 refused: %s", why);
    }
}

/* ---- the simulated sample ---- */

static rh_sim *make(double phi, double zeta, long seed)
{
    return ts_make(400, phi, zeta, seed);
}

static int start_stress(rh_sim *s, int kind, double target, double from, double to, double time,
                        double sigma_now)
{
    rh_prog g;
    memset(&g, 0, sizeof g);
    g.kind = kind;
    g.until = time > 0 ? RH_UNTIL_TIME : RH_UNTIL_EVER;
    g.amount = time;
    rh_ctrl_defaults(&g.ctrl);
    g.ctrl.target = target;
    g.ctrl.sigma_f = sigma_now;
    g.from = from;
    g.to = to;
    int rc = rh_sim_prog_start(s, &g, why, sizeof why);
    if (rc < 0) printf("  start: %s\n", why);
    return rc;
}

/* What stepping saw. */
typedef struct watch {
    double min_rate, max_rate, max_lag;
    int bad; /* a NaN rate or one beyond the ceiling, a non-finite stress, a failed step */
    int events;
    double t_saturated;
} watch;

static int run_for(rh_sim *s, rh_meas *m, double time, watch *w)
{
    double end = s->time + time;
    while (s->time < end - 1e-9) {
        int rc = rh_sim_prog_step(s);
        if (rc < 0) {
            printf("  unstable: %s\n", rh_sim_trouble(s));
            w->bad = 1;
            return rc;
        }
        if (m) rh_meas_update(m, s);
        double g = s->obs.gdot;
        if (!(fabs(g) <= 10.0) || !isfinite(s->obs.sxy)) w->bad = 1;
        w->min_rate = fmin(w->min_rate, g);
        w->max_rate = fmax(w->max_rate, g);
        const rh_prog *pg = rh_sim_prog(s);
        if (pg->kind == RH_PROG_STRESS || pg->kind == RH_PROG_STRESS_RAMP) {
            double lag =
                fabs(s->gdot - pg->ctrl.shifted) / fmax(fabs(s->gdot), fabs(pg->ctrl.shifted));
            if (s->gdot != 0) w->max_lag = fmax(w->max_lag, lag);
            w->events += pg->ctrl.changed;
            if (pg->ctrl.changed && pg->ctrl.motor == RH_MOTOR_SATURATED && isnan(w->t_saturated))
                w->t_saturated = s->time;
        }
        if (rc == 1) break;
    }
    return 0;
}

static void watch_init(watch *w)
{
    memset(w, 0, sizeof *w);
    w->min_rate = INFINITY;
    w->t_saturated = NAN;
}

static rh_stress_report measure(rh_sim *s, rh_meas *m, double time, watch *w)
{
    rh_meas_reset(m, s);
    run_for(s, m, time, w);
    rh_stress_report r;
    rh_meas_stress(m, s, &r);
    return r;
}

static void newtonian(void)
{
    rh_sim *s = make(0.7, 1.0, 11);
    rh_meas *m;
    if (!s || rh_meas_new(&m, 1024) < 0) {
        CHECK(0, "Newtonian sample");
        return;
    }
    watch w;
    watch_init(&w);
    const double g0 = 0.01;
    rh_sim_set_rate(s, g0, why, sizeof why);
    rh_prog run = {.kind = RH_PROG_RUN, .until = RH_UNTIL_EVER};
    rh_sim_prog_start(s, &run, why, sizeof why);
    run_for(s, NULL, 400, &w); /* strain 4: the structure of the preparation is gone */
    rh_stress_report rc = measure(s, m, 600, &w);
    printf("     rate-controlled gdot_0 = %g: sigma_0 = %.5g +- %.2g, eta = %.4g\n", g0,
           rc.sxy.mean, rc.sxy.err, rc.eta);
    start_stress(s, RH_PROG_STRESS, rc.sxy.mean, 0, 0, 0, rc.sxy.mean);
    double tau_eff = RH_CTRL_TAU + RH_CTRL_GAMMA / g0;
    run_for(s, NULL, 10 * tau_eff, &w);
    rh_stress_report sc = measure(s, m, 800, &w);
    /* Newtonian: d gdot / gdot = d sigma / sigma */
    double err = sqrt(pow(sc.rate.err, 2) + pow(g0 * rc.sxy.err / rc.sxy.mean, 2));
    CHECK(fabs(sc.rate.mean - g0) < 3 * err,
          "Newtonian (phi 0.7, zeta 1): stress-controlled rate %.5g +- %.2g = sigma_0/eta = %g "
          "within 3 sigma (%.1f)",
          sc.rate.mean, sc.rate.err, g0, fabs(sc.rate.mean - g0) / err);
    CHECK(fabs(sc.sxy.mean / rc.sxy.mean - 1) < 3 * sc.sxy.err / rc.sxy.mean + 0.01,
          "... its mean stress %.5g +- %.2g is the target %.5g", sc.sxy.mean, sc.sxy.err,
          rc.sxy.mean);

    /* 8. a step of the target, x2 */
    double sig1 = 2 * rc.sxy.mean;
    const rh_prog *pg = rh_sim_prog(s);
    ((rh_prog *)pg)->ctrl.target = sig1; /* as set-stress on a running motor does */
    double te = RH_CTRL_TAU + RH_CTRL_GAMMA / (2 * g0);
    run_for(s, NULL, 10 * te, &w);
    rh_stress_report st = measure(s, m, 20 * te, &w);
    CHECK(fabs(st.sxy.mean / sig1 - 1) < 0.05,
          "Newtonian step x2: over [10, 30] tau_eff (tau_eff = %.0f) the mean stress is %+.2f%% "
          "off the target (tolerance 5%%); rate %.4g (x%.2f)",
          te, 100 * (st.sxy.mean / sig1 - 1), st.rate.mean, st.rate.mean / sc.rate.mean);
    CHECK(!w.bad && w.min_rate > 0 && w.max_lag <= 1e-3 * (1 + 1e-9),
          "... the rate stayed positive and finite, the particles lagged the flow's rate by at "
          "most %.2g (SHIFT_TOL 1e-3)",
          w.max_lag);
    rh_meas_free(m);
    rh_sim_free(s);
}

static void plastic(void)
{
    rh_sim *s = make(0.84, 0.1, 12);
    rh_meas *m;
    if (!s || rh_meas_new(&m, 1024) < 0) {
        CHECK(0, "plastic sample");
        return;
    }
    watch w;
    watch_init(&w);
    const double g0 = 3e-3;
    rh_sim_set_rate(s, g0, why, sizeof why);
    rh_prog run = {.kind = RH_PROG_RUN, .until = RH_UNTIL_EVER};
    rh_sim_prog_start(s, &run, why, sizeof why);
    run_for(s, NULL, 300, &w);
    rh_stress_report rc = measure(s, m, 300, &w);
    printf("     plastic phi 0.84 at gdot %g: sigma = %.5g +- %.2g\n", g0, rc.sxy.mean, rc.sxy.err);
    start_stress(s, RH_PROG_STRESS, 1.1 * rc.sxy.mean, 0, 0, 0, rc.sxy.mean);
    double sig1 = 1.1 * rc.sxy.mean;
    double te = RH_CTRL_TAU + RH_CTRL_GAMMA / g0;
    run_for(s, NULL, 10 * te, &w);
    rh_stress_report st = measure(s, m, 20 * te, &w);
    CHECK(
        fabs(st.sxy.mean / sig1 - 1) < 0.05,
        "plastic step x1.1: over [10, 30] tau_eff (tau_eff = %.0f) the mean stress is %+.2f%% off "
        "the target (tolerance 5%%); rate %.4g (from %g)",
        te, 100 * (st.sxy.mean / sig1 - 1), st.rate.mean, g0);
    CHECK(!w.bad && w.min_rate > 0 && w.max_lag <= 1e-3 * (1 + 1e-9), "... rate positive, lag %.2g",
          w.max_lag);

    /* 9. hard cases on the jammed sample */
    double sy = rc.sxy.mean;
    rh_sim_prog_stop(s);
    rh_sim_set_rate(s, 0, why, sizeof why);
    run_for(s, NULL, 0, &w);
    watch_init(&w);
    start_stress(s, RH_PROG_STRESS, 100 * sy, 0, 0, 0, 0);
    run_for(s, NULL, 150, &w);
    const rh_prog *pg = rh_sim_prog(s);
    CHECK(!w.bad && pg->ctrl.motor == RH_MOTOR_SATURATED && s->gdot == RH_CTRL_RATE_MAX &&
              w.max_rate <= RH_CTRL_RATE_MAX && w.t_saturated < s->time,
          "target 100 sigma_y from rest: saturated at rate_max = %g (after %.0f time), stress "
          "%.3g finite, no instability",
          s->gdot, w.t_saturated - (s->time - 150), s->obs.sxy);
    rh_ctrl *mc = &((rh_prog *)pg)->ctrl; /* a new target for the running motor */
    mc->target = 1.5 * sy;
    watch_init(&w);
    run_for(s, NULL, 300, &w);
    double flowing = s->gdot;
    CHECK(!w.bad && pg->ctrl.motor == RH_MOTOR_TRACKING && flowing > 0 &&
              flowing < RH_CTRL_RATE_MAX,
          "then 1.5 sigma_y: the motor comes off the ceiling and tracks at %.3g", flowing);
    mc->target = 0.5 * sy;
    watch_init(&w);
    double strain0 = s->strain;
    run_for(s, NULL, 200, &w);
    double first = s->strain - strain0;
    run_for(s, NULL, 1200, &w);
    double mid = s->strain;
    run_for(s, NULL, 200, &w);
    double late = s->strain - mid, crept = s->strain - strain0;
    CHECK(!w.bad && fabs(late) < 0.03 * first && fabs(s->gdot) < 1e-2 * flowing,
          "then half the yield stress: the creep dies out (strain %.3g in the first 200 time, "
          "%.2g in the last 200; %.3g in all; rate %.2g); the stress left is %.3g",
          first, late, crept, s->gdot, s->obs.sxy);
    mc->target = 0;
    double held = s->strain;
    watch_init(&w);
    run_for(s, NULL, 400, &w);
    double last = s->strain;
    run_for(s, NULL, 50, &w);
    CHECK(!w.bad && w.min_rate < 0 && last < held && fabs(s->gdot) < 1e-5 &&
              fabs(s->strain - last) < 1e-3 * (held - last),
          "target 0: the sample recoils (strain %.4g -> %.4g, rate down to %.2g), then the "
          "motor comes to rest (stress %.3g; motor %s, rate %.3g, strain %.3g in the last 50)",
          held, last, w.min_rate, s->obs.sxy, rh_motor_name(pg->ctrl.motor), s->gdot,
          s->strain - last);
    mc->target = 100 * sy;
    watch_init(&w);
    run_for(s, NULL, 150, &w);
    CHECK(!w.bad && pg->ctrl.motor == RH_MOTOR_SATURATED && w.max_rate <= RH_CTRL_RATE_MAX,
          "100 sigma_y again: from standing to saturated in %.0f time (motor %s, rate %.3g, "
          "sxy %.3g)",
          w.t_saturated - (s->time - 150), rh_motor_name(pg->ctrl.motor), s->gdot, s->obs.sxy);

    /* 10. a stress ramp up and down */
    rh_sim_prog_stop(s);
    rh_sim_set_rate(s, g0, why, sizeof why);
    start_stress(s, RH_PROG_STRESS_RAMP, 0, 0.9 * sy, 3 * sy, 200, sy);
    watch_init(&w);
    double r_mid = 0;
    run_for(s, NULL, 100, &w);
    double tmid = rh_sim_prog(s)->ctrl.target;
    r_mid = s->gdot;
    run_for(s, NULL, 200, &w);
    double r_top = s->gdot;
    int ended = rh_sim_prog(s)->kind == RH_PROG_IDLE;
    CHECK(ended && fabs(tmid / (0.9 * sy + 0.5 * 2.1 * sy) - 1) < 1e-3 && r_top > r_mid && !w.bad,
          "ramp-stress 0.9 -> 3 sigma_y over 200: target %.4g at the middle, rate %.3g there, "
          "%.3g at the top; ended on time",
          tmid, r_mid, r_top);
    start_stress(s, RH_PROG_STRESS_RAMP, 0, 3 * sy, 0.9 * sy, 200, s->obs.sxy);
    run_for(s, NULL, 250, &w);
    CHECK(s->gdot < r_top && !w.bad, "... and down again: rate %.3g at 0.9 sigma_y", s->gdot);
    rh_meas_free(m);
    rh_sim_free(s);
}

/* Runs a programme of kind for 2K steps straight, and for K steps, a checkpoint, a load and
 * K more; the two end states must be identical. */
static void restart(int kind, const char *dir)
{
    const long K = 1500;
    rh_sim *a = make(0.8, 0.1, 21), *b = make(0.8, 0.1, 21), *c = NULL;
    if (!a || !b) {
        CHECK(0, "restart samples");
        return;
    }
    rh_sim_set_rate(a, 3e-3, why, sizeof why);
    rh_sim_set_rate(b, 3e-3, why, sizeof why);
    for (long i = 0; i < 2000; i++)
        rh_sim_step(a), rh_sim_step(b);
    rh_prog g;
    memset(&g, 0, sizeof g);
    g.kind = kind;
    g.until = RH_UNTIL_EVER;
    if (kind == RH_PROG_OSCILLATE) {
        rh_osc_setup(&g.osc, 0.01, 0.2, 10, 1, 0.01, why, sizeof why);
    } else {
        rh_ctrl_defaults(&g.ctrl);
        g.ctrl.target = 2 * a->obs.sxy;
        g.ctrl.sigma_f = a->obs.sxy;
    }
    rh_sim_prog_start(a, &g, why, sizeof why);
    rh_sim_prog_start(b, &g, why, sizeof why);
    for (long i = 0; i < 2 * K; i++)
        rh_sim_prog_step(a);
    for (long i = 0; i < K; i++)
        rh_sim_prog_step(b);
    char path[600];
    snprintf(path, sizeof path, "%s/%s.h5", dir, rh_prog_name(kind));
    int rc = rh_checkpoint_save(b, NULL, path, NULL, why, sizeof why);
    if (rc == 0) rc = rh_checkpoint_load(&c, NULL, path, NULL, why, sizeof why);
    CHECK(rc == 0, "[%s] checkpoint saved half-way and loaded: %s", rh_prog_name(kind),
          rc ? why : "ok");
    if (rc == 0) {
        for (long i = 0; i < K; i++)
            rh_sim_prog_step(c);
        int same = memcmp(&a->prog, &c->prog, sizeof a->prog) == 0 &&
                   memcmp(a->x, c->x, (size_t)a->n * sizeof *a->x) == 0 &&
                   memcmp(a->vx, c->vx, (size_t)a->n * sizeof *a->vx) == 0 &&
                   memcmp(&a->gdot, &c->gdot, sizeof a->gdot) == 0;
        CHECK(same, "[%s] ... and goes on bit for bit (rate %.6g, programme state identical)",
              rh_prog_name(kind), c->gdot);
    }
    unlink(path);
    rh_sim_free(a);
    rh_sim_free(b);
    rh_sim_free(c);
}

static void synthetic_plant(void)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 2013);
    synthetic(rng);
    gsl_rng_free(rng);
}

/* a checkpoint under each stress-driven programme, restarted */
static void restarts(void)
{
    char dir[] = "/tmp/rheod-stress-XXXXXX";
    if (mkdtemp(dir)) {
        restart(RH_PROG_STRESS, dir);
        restart(RH_PROG_OSCILLATE, dir);
        rmdir(dir);
    } else {
        CHECK(0, "a temporary directory for the checkpoints");
    }
}

static const tu_case cases[] = {
    TU_CASE(synthetic_plant), TU_CASE(newtonian), TU_CASE(plastic), TU_CASE(restarts), {0}};

int main(int argc, char **argv)
{
    return tu_main(argc, argv, cases);
}
