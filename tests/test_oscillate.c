/* Oscillatory shear (RH_PROG_OSCILLATE, core/model/include/control.h): the waveform, the Fourier
 * analysis, and the two limits a rheologist checks first.
 *
 * 1. Synthetic: the period is rounded to whole steps; the rate of each step makes the
 *    strain gamma0 sin(omega t) exactly (summed over 3 cycles); a stress gamma0 (G' sin +
 *    G'' cos) + mean + a third harmonic gives G', G'', the mean and I3/I1 to rounding;
 *    noise gives errors that cover the truth; leading `skip` cycles and an unfinished last
 *    cycle are left out; bad settings are refused.
 * 2. Viscous limit: a dilute, overdamped sample (phi = 0.7, zeta = 1: Newtonian for rates
 *    3e-3 .. 3e-2, eta ~ 0.25) at large amplitude (gamma0 = 4, omega = 0.005) has G'' = eta
 *    omega of the rate-controlled run within 35% and G' < G''/5.  G''/omega comes out ~20%
 *    below the steady viscosity: after each reversal the contact microstructure of a
 *    non-Brownian suspension takes a strain of order one to rebuild (the gap closes as
 *    gamma0 grows: 0.76 at gamma0 = 2, 0.74-0.81 at 4 depending on the seed).  The strain follows
 * gamma0 sin(omega t) to rounding at every step; afterwards it is back where it started and the
 * rate is 0.
 * 3. Elastic limit: a jammed sample (phi = 0.85) at small amplitude (gamma0 = 0.002) has
 *    G' > 20 G'' > 0 and a linear response (I3/I1 < 0.05). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "error.h"
#include "measure.h"
#include "state.h"
#include "test_sample.h"
#include "testutil.h"

#define TWO_PI 6.283185307179586477

static char why[256];

static void synthetic(void)
{
    rh_osc o;
    const double dt = 0.01, g0 = 0.05, gp = 0.3, gpp = 0.07, mean = 0.002, a3 = 0.004;
    CHECK(rh_osc_setup(&o, g0, 0.1, 5, 1, dt, why, sizeof why) == 0 && o.period == 6283 &&
              fabs(o.omega - TWO_PI / (6283 * dt)) < 1e-15,
          "freq 0.1 at dt 0.01: %ld steps per cycle, omega %.9g", o.period, o.omega);
    /* the waveform */
    double strain = 0, maxdev = 0;
    for (long k = 0; k < 3 * o.period; k++) {
        strain += rh_osc_rate(&o, dt) * dt;
        o.done++;
        double d = fabs(strain - g0 * sin(o.omega * dt * (double)o.done));
        if (d > maxdev) maxdev = d;
    }
    CHECK(maxdev < 1e-13 && fabs(rh_osc_strain(&o)) < 1e-15,
          "sum of rate*dt = gamma0 sin(omega t) at every step (max dev %.2g)", maxdev);
    /* the analysis: exact for a stress with harmonics 1 and 3 */
    rh_osc_setup(&o, g0, 0.1, 5, 1, dt, why, sizeof why);
    rh_osc_res r;
    CHECK(rh_osc_result(&o, &r) == RH_ESTATE && isnan(r.gp), "no cycle yet: RH_ESTATE, NaN");
    for (long k = 0; k < 5 * o.period; k++) {
        double th = TWO_PI * (double)((o.done + 1) % o.period) / (double)o.period;
        double s = mean + g0 * (gp * sin(th) + gpp * cos(th)) + a3 * sin(3 * th);
        if (k < o.period) s += 1.0; /* the skipped transient */
        rh_osc_update(&o, s);
    }
    rh_osc_result(&o, &r);
    CHECK(r.cycles == 4, "skip=1: 4 of 5 cycles analysed");
    CHECK(fabs(r.gp - gp) < 1e-12 && fabs(r.gpp - gpp) < 1e-12 && r.gp_err < 1e-12,
          "G' = %.15g, G'' = %.15g exactly (planted %g, %g)", r.gp, r.gpp, gp, gpp);
    CHECK(fabs(r.mean - mean) < 1e-14 && fabs(r.i3 - a3 / (g0 * hypot(gp, gpp))) < 1e-10 &&
              r.i5 < 1e-10,
          "mean %.6g, I3/I1 %.6g (planted %.6g), I5/I1 %.2g", r.mean, r.i3,
          a3 / (g0 * hypot(gp, gpp)), r.i5);
    CHECK(fabs(r.tan_delta - gpp / gp) < 1e-12 &&
              fabs(r.eta_star - hypot(gp, gpp) / o.omega) < 1e-9,
          "tan delta and |eta*|");
    /* noise: the errors cover the truth; an unfinished cycle is left out */
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 4);
    rh_osc_setup(&o, g0, 0.5, 40, 0, dt, why, sizeof why);
    for (long k = 0; k < 40 * o.period - o.period / 2; k++) {
        double th = TWO_PI * (double)((o.done + 1) % o.period) / (double)o.period;
        rh_osc_update(&o, g0 * (gp * sin(th) + gpp * cos(th)) + 0.02 * gsl_ran_gaussian(rng, 1));
    }
    rh_osc_result(&o, &r);
    CHECK(r.cycles == 39, "stopped half-way through cycle 40: 39 cycles analysed");
    CHECK(fabs(r.gp - gp) < 4 * r.gp_err && fabs(r.gpp - gpp) < 4 * r.gpp_err && r.gp_err > 0 &&
              r.gp_err < 0.05,
          "noisy stress: G' = %.4f +- %.4f, G'' = %.4f +- %.4f (planted %g, %g)", r.gp, r.gp_err,
          r.gpp, r.gpp_err, gp, gpp);
    gsl_rng_free(rng);
    CHECK(rh_osc_setup(&o, g0, 50, 5, 0, dt, why, sizeof why) == RH_ERANGE &&
              rh_osc_setup(&o, 0, 1, 5, 0, dt, why, sizeof why) == RH_ERANGE &&
              rh_osc_setup(&o, g0, 1, 5, 5, dt, why, sizeof why) == RH_ERANGE &&
              rh_osc_setup(&o, g0, 1, 0, 0, dt, why, sizeof why) == RH_ERANGE &&
              rh_osc_setup(&o, g0, NAN, 5, 0, dt, why, sizeof why) == RH_ERANGE,
          "refused: fewer than %d steps per cycle, amplitude 0, skip >= cycles, 0 cycles, NaN",
          RH_OSC_MIN_STEPS);
}

static rh_sim *make(double phi, double zeta, long seed)
{
    return ts_make(400, phi, zeta, seed);
}

/* Runs an oscillation to its end; max deviation of the strain from the waveform. */
static int oscillate(rh_sim *s, double g0, double omega, long cycles, long skip, rh_osc_res *r,
                     double *maxdev, double *enddev)
{
    rh_prog g;
    memset(&g, 0, sizeof g);
    g.kind = RH_PROG_OSCILLATE;
    int rc = rh_osc_setup(&g.osc, g0, omega, cycles, skip, rh_sim_params(s)->dt, why, sizeof why);
    if (rc == 0) rc = rh_sim_prog_start(s, &g, why, sizeof why);
    if (rc < 0) {
        printf("  %s\n", why);
        return rc;
    }
    double s0 = s->strain;
    *maxdev = 0;
    for (;;) {
        rc = rh_sim_prog_step(s);
        if (rc < 0) {
            printf("  unstable: %s\n", rh_sim_trouble(s));
            return rc;
        }
        if (rc == 1) break;
        double d = fabs(s->strain - s0 - rh_osc_strain(&s->prog.osc));
        if (d > *maxdev) *maxdev = d;
    }
    *enddev = fabs(s->strain - s0);
    return rh_osc_result(&rh_sim_prog(s)->osc, r);
}

static void viscous(void)
{
    rh_sim *s = make(0.7, 1.0, 3);
    rh_meas *m;
    if (!s || rh_meas_new(&m, 1024) < 0) {
        CHECK(0, "viscous sample");
        return;
    }
    const double rate = 0.01;
    rh_sim_set_rate(s, rate, why, sizeof why);
    for (long i = 0; i < (long)(4.0 / rate / 0.01); i++)
        rh_sim_step(s);
    rh_meas_reset(m, s);
    for (long i = 0; i < (long)(4.0 / rate / 0.01); i++) {
        rh_sim_step(s);
        rh_meas_update(m, s);
    }
    rh_stress_report sr;
    rh_meas_stress(m, s, &sr);
    printf("     rate-controlled at %g: eta = %.4g +- %.2g\n", rate, sr.eta, sr.eta_err);
    rh_osc_res r;
    double maxdev, enddev;
    const double omega = 0.005;
    int rc = oscillate(s, 4.0, omega, 3, 1, &r, &maxdev, &enddev);
    CHECK(rc == 0 && r.cycles == 2, "viscous: gamma0=4 omega=0.005, 3 cycles run, 2 analysed");
    double want = sr.eta * omega;
    CHECK(fabs(r.gpp - want) < 0.35 * want,
          "viscous: G'' = %.4g +- %.2g = eta omega = %.4g within 35%% (ratio %.3f)", r.gpp,
          r.gpp_err, want, r.gpp / want);
    CHECK(fabs(r.gp) < 0.2 * r.gpp, "viscous: |G'| = %.3g < G''/5 (tan delta %.2f)", r.gp,
          r.tan_delta);
    CHECK(maxdev < 1e-12 && enddev < 1e-12 && rh_sim_obs(s)->gdot != 0 && s->gdot == 0.0,
          "the strain is gamma0 sin(omega t) at every step (max dev %.2g), back at the start "
          "(%.2g), rate 0 afterwards",
          maxdev, enddev);
    rh_meas_free(m);
    rh_sim_free(s);
}

static void elastic(void)
{
    rh_sim *s = make(0.85, 0.1, 5);
    if (!s) {
        CHECK(0, "elastic sample");
        return;
    }
    rh_osc_res r;
    double maxdev, enddev;
    int rc = oscillate(s, 0.002, 0.05, 5, 1, &r, &maxdev, &enddev);
    CHECK(rc == 0 && r.cycles == 4, "elastic: phi=0.85 gamma0=0.002 omega=0.05, 4 cycles analysed");
    CHECK(r.gp > 0 && r.gp > 20 * r.gpp && r.gpp > 0,
          "elastic: G' = %.4g +- %.2g >> G'' = %.4g +- %.2g (tan delta %.4f)", r.gp, r.gp_err,
          r.gpp, r.gpp_err, r.tan_delta);
    CHECK(r.i3 < 0.05, "elastic: linear response, I3/I1 = %.3g", r.i3);
    rh_sim_free(s);
}

static const tu_case cases[] = {TU_CASE(synthetic), TU_CASE(viscous), TU_CASE(elastic), {0}};

int main(int argc, char **argv)
{
    return tu_main(argc, argv, cases);
}
