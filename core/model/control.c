/* The rheometer's motor and the oscillation: see control.h for the equations and
 * docs/model.md for why they are these. */
#include "control.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "error.h"

/* The error is e = 1 - x of the stress ratio x = sigma_f / sigma_t near the set point
 * (x >= 1/2: linear, so that integral action holds the mean stress without bias), and
 * 1/(4x) below (continuous with its slope at x = 1/2), clamped to [-E_MAX, E_MAX]: a motor
 * starting from rest, or a sample far below the target, speeds up at E_MAX times the pace of
 * the set point (from rate_min to rate_max in ~ 2.3 tau), and a stress far above the target
 * (a jammed sample pushed too hard, a lowered target) brakes as fast. */
#define E_MAX 8.0
/* |e| averaged over tau (eslow) beyond which the clock is time-based only. */
#define E_FAST 0.5
/* The filter runs this much faster than the integrator: the loop (integrator, filter,
 * sample) is then critically damped for sigma ~ gdot^2 and overdamped for any flow curve
 * less steep, with room for the sample's own lag. */
#define FILTER_RATIO 8.0
/* The strain clock waits at most WAIT_MAX tau: below gdot ~ gamma / (WAIT_MAX tau) the clock is
 * on time again, so that a motor braking against a solid (a stress above the target that
 * does not fall with the rate) still stops exponentially, not as 1/t. */
#define WAIT_MAX 10.0
/* The clock's rate is u averaged over SLOW clock times. */
#define SLOW 10.0
/* Largest filter advance per step: keeps the explicit filter stable when dt ~ tau. */
#define DS_MAX 0.5
/* Hysteresis of the motor's states, in ln gdot. */
#define LEAVE_SATURATED 0.095310179804324935 /* ln 1.1: the rate falls to rate_max / 1.1 */
#define LEAVE_ARRESTED  2.3025850929940457   /* ln 10: the rate rises to 10 rate_min */

void rh_ctrl_defaults(rh_ctrl *c)
{
    memset(c, 0, sizeof *c);
    c->tau = RH_CTRL_TAU;
    c->gamma = RH_CTRL_GAMMA;
    c->rate_max = RH_CTRL_RATE_MAX;
    c->rate_min = RH_CTRL_RATE_MIN;
}

int rh_ctrl_check(const rh_ctrl *c, char *why, size_t whylen)
{
    if (!(c->tau > 0 && c->tau <= 1e9)) {
        snprintf(why, whylen, "tau=%.17g outside (0, 1e9]", c->tau);
        return RH_ERANGE;
    }
    if (!(c->gamma >= 0 && c->gamma <= 1e3)) {
        snprintf(why, whylen, "gamma=%.17g outside [0, 1000]", c->gamma);
        return RH_ERANGE;
    }
    if (!(c->rate_max > 0 && c->rate_max <= RH_CTRL_RATE_LIMIT)) {
        snprintf(why, whylen, "rate_max=%.17g outside (0, %g]", c->rate_max, RH_CTRL_RATE_LIMIT);
        return RH_ERANGE;
    }
    if (!(c->rate_min > 0 && c->rate_min < c->rate_max)) {
        snprintf(why, whylen, "rate_min=%.17g outside (0, rate_max=%g)", c->rate_min, c->rate_max);
        return RH_ERANGE;
    }
    return 0;
}

/* The error in the frame of the direction d (control.h, "Reversal"). */
static double error_of(const rh_ctrl *c)
{
    const double t = c->dir * c->target, s = c->dir * c->sigma_f;
    const double r = c->target != 0 ? fabs(c->target) : c->ref;
    if (!(r > 0)) return -E_MAX;           /* nothing to hold: let go */
    if (t <= 0 && !(s < t)) return -E_MAX; /* turning the wrong way: brake (also NaN) */
    double x = t > 0 ? s / t : 1.0 - 2.0 * (t - s) / r;
    double e = x >= 0.5 ? 1.0 - x : x > 0.25 / E_MAX ? 0.25 / x : E_MAX; /* also NaN */
    return e < -E_MAX ? -E_MAX : e;
}

static int state_of(const rh_ctrl *c, int prev)
{
    const double lo = log(c->rate_min), hi = log(c->rate_max);
    if (c->lnrate <= lo) return RH_MOTOR_ARRESTED;
    if (c->lnrate >= hi && c->e > 0) return RH_MOTOR_SATURATED;
    if (prev == RH_MOTOR_ARRESTED && c->lnrate < lo + LEAVE_ARRESTED) return prev;
    if (prev == RH_MOTOR_SATURATED && c->lnrate > hi - LEAVE_SATURATED) return prev;
    return RH_MOTOR_TRACKING;
}

void rh_ctrl_start(rh_ctrl *c, double target, double gdot, double sigma)
{
    const double lo = log(c->rate_min), hi = log(c->rate_max);
    c->target = isfinite(target) ? target : 0.0;
    c->dir = gdot < 0 || (gdot == 0 && c->target < 0) ? -1 : 1;
    c->lnrate = fabs(gdot) > c->rate_min ? log(fabs(gdot)) : lo;
    if (!(c->lnrate <= hi)) c->lnrate = hi;
    c->lnslow = c->lnrate;
    c->sigma_f = isfinite(sigma) ? sigma : 0.0;
    if (c->target != 0)
        c->ref = fabs(c->target);
    else if (!(c->ref > 0 && isfinite(c->ref)))
        c->ref = fabs(c->sigma_f);
    c->e = c->eslow = error_of(c);
    c->motor = state_of(c, RH_MOTOR_TRACKING);
    c->changed = 0;
}

double rh_ctrl_rate(const rh_ctrl *c)
{
    /* standing: also while it leaves the floor (the state's hysteresis), and while a motor
     * at the floor hunts for the direction of a stress at the target */
    if (c->motor == RH_MOTOR_ARRESTED || !(c->lnrate > log(c->rate_min))) return 0.0;
    if (c->lnrate >= log(c->rate_max)) return c->dir * c->rate_max;
    double r = exp(c->lnrate);
    return c->dir * (r < c->rate_max ? r : c->rate_max);
}

void rh_ctrl_update(rh_ctrl *c, double sxy, double dt)
{
    const double lo = log(c->rate_min), hi = log(c->rate_max);
    if (!isfinite(sxy)) sxy = c->sigma_f;
    if (c->dir != -1) c->dir = 1;
    if (c->target != 0) c->ref = fabs(c->target); /* a ramp moves it */
    /* The clock.  Near the set point (the error averaged over tau below E_FAST) it runs on
     * strain at low rates, with the rate averaged over SLOW clock times (or the rate now,
     * when that is higher: the clock is never slower than the present rate implies); far
     * from it, and while the motor stands, on time.  Its inputs are averages, not e and u
     * themselves, which move with the noise: a clock that ran faster when the stress is high
     * would hold a weighted mean of the stress instead of its time average. */
    double h = 1.0 - (c->eslow / E_FAST) * (c->eslow / E_FAST);
    if (c->motor == RH_MOTOR_ARRESTED) h = 0.0; /* a motor that stands has nothing to average */
    double u_clock = c->lnslow > c->lnrate ? c->lnslow : c->lnrate;
    double rate = exp(u_clock > lo ? u_clock : lo);
    double tau_eff = c->tau + (h > 0 ? h * c->gamma / rate : 0.0);
    if (tau_eff > WAIT_MAX * c->tau) tau_eff = WAIT_MAX * c->tau;
    double ds = dt / tau_eff;
    if (!(ds <= DS_MAX / FILTER_RATIO)) ds = DS_MAX / FILTER_RATIO;
    /* inertia: the motor feels the stress through a first-order filter */
    const double dsig = FILTER_RATIO * ds * (sxy - c->sigma_f);
    c->sigma_f += dsig;
    c->e = error_of(c);
    /* Braking in time.  A solid's stress follows the strain, and a motor that brakes only
     * at the set point (e-folds of the rate at E_MAX per tau_eff) overshoots it by about as
     * much as it came.  Braking takes the stress on by ~ its pace times tau_eff / E_MAX, the
     * filter's lag as much again, the sample's own lag about as much (measured on jammed
     * samples: a factor 2 left recoils 40% past zero stress, 3 lands on it): brake when the
     * distance left is less than 3 times that.  Only where no steady flow is being tracked:
     * turning against the target's sign or towards a zero target (a recoil), and far from
     * the set point (the averaged error beyond E_FAST: a step, a start from rest); near the
     * set point the pace is the stress noise and would bias the mean. */
    if ((c->dir * c->target <= 0 || c->eslow > E_FAST) && c->e > 0 &&
        c->dir * (c->target - c->sigma_f) < 3.0 * c->dir * dsig / ds * (1.0 / E_MAX))
        c->e = -E_MAX;
    /* past the target and still moving away from it, far from the set point: a solid
     * overshot (a liquid's stress falls as the rate does) - brake as fast as possible */
    if (c->eslow < -E_FAST && c->e < 0 && c->dir * dsig > 0) c->e = -E_MAX;
    /* the rate follows the filtered error, in ln gdot; clamped (no wind-up) */
    c->lnrate += ds * c->e;
    if (c->lnrate < lo) c->lnrate = lo;
    if (c->lnrate > hi) c->lnrate = hi;
    /* reversal: standing, with the stress still beyond the target in the direction of
     * turning (s > t), the motor turns the other way (a recoil; a negative target) */
    if (c->lnrate <= lo && c->dir * c->sigma_f > c->dir * c->target && c->ref > 0) {
        c->dir = -c->dir;
        c->e = error_of(c);
    }
    double a = dt / c->tau; /* on time: an average that cannot freeze with a slow clock */
    c->eslow += (a < 1 ? a : 1) * (c->e - c->eslow);
    if (h > 0)
        c->lnslow += ds / SLOW * (c->lnrate - c->lnslow);
    else
        c->lnslow = c->lnrate; /* far from the set point nothing is averaged */
    int prev = c->motor;
    c->motor = state_of(c, prev);
    c->changed = c->motor != prev;
}

const char *rh_motor_name(int motor)
{
    switch (motor) {
    case RH_MOTOR_TRACKING:
        return "tracking";
    case RH_MOTOR_SATURATED:
        return "saturated";
    case RH_MOTOR_ARRESTED:
        return "arrested";
    }
    return "?";
}

/* ---- oscillation ---- */

#define TWO_PI 6.283185307179586477

int rh_osc_setup(rh_osc *o, double gamma0, double omega, long cycles, long skip, double dt,
                 char *why, size_t whylen)
{
    memset(o, 0, sizeof *o);
    if (!(gamma0 > 0 && isfinite(gamma0))) {
        snprintf(why, whylen, "amplitude must be positive");
        return RH_ERANGE;
    }
    if (!(omega > 0 && isfinite(omega) && dt > 0)) {
        snprintf(why, whylen, "freq must be positive");
        return RH_ERANGE;
    }
    double m = TWO_PI / (omega * dt);
    if (!(m >= RH_OSC_MIN_STEPS - 0.5)) {
        snprintf(why, whylen,
                 "freq=%g is too high for dt=%g: a cycle needs at least %d steps (freq <= %g)",
                 omega, dt, RH_OSC_MIN_STEPS, TWO_PI / (RH_OSC_MIN_STEPS * dt));
        return RH_ERANGE;
    }
    if (m > 1e12) {
        snprintf(why, whylen, "freq=%g is too low: a cycle would take more than 1e12 steps", omega);
        return RH_ERANGE;
    }
    if (cycles < 1 || (double)cycles * m > 1e15) {
        snprintf(why, whylen, "cycles=%ld outside [1, %g]", cycles, floor(1e15 / m));
        return RH_ERANGE;
    }
    if (skip < 0 || skip >= cycles) {
        snprintf(why, whylen, "skip=%ld outside [0, cycles-1=%ld]", skip, cycles - 1);
        return RH_ERANGE;
    }
    o->gamma0 = gamma0;
    o->period = (long)floor(m + 0.5);
    if (o->period < RH_OSC_MIN_STEPS) o->period = RH_OSC_MIN_STEPS;
    o->omega = TWO_PI / ((double)o->period * dt);
    o->cycles = cycles;
    o->skip = skip;
    return 0;
}

/* Phase after k steps on the grid of the cycle, exactly periodic. */
static double phase(const rh_osc *o, long k)
{
    return TWO_PI * (double)(k % o->period) / (double)o->period;
}

double rh_osc_rate(const rh_osc *o, double dt)
{
    return o->gamma0 * (sin(phase(o, o->done + 1)) - sin(phase(o, o->done))) / dt;
}

double rh_osc_strain(const rh_osc *o)
{
    return o->gamma0 * sin(phase(o, o->done));
}

void rh_osc_update(rh_osc *o, double sxy)
{
    long m = ++o->done;
    long cycle = (m - 1) / o->period;
    int last = m % o->period == 0;
    if (cycle >= o->skip) {
        double th = phase(o, m);
        if (!isfinite(sxy)) sxy = 0.0; /* cannot happen on a step that succeeded */
        o->cs1 += sxy * sin(th);
        o->cc1 += sxy * cos(th);
        o->cs3 += sxy * sin(3 * th);
        o->cc3 += sxy * cos(3 * th);
        o->cs5 += sxy * sin(5 * th);
        o->cc5 += sxy * cos(5 * th);
        o->csum += sxy;
    }
    if (!last) return;
    if (cycle >= o->skip) {
        double scale = 2.0 / (o->gamma0 * (double)o->period);
        double gp = o->cs1 * scale, gpp = o->cc1 * scale;
        o->ncycles++;
        o->sum_gp += gp;
        o->sum_gp2 += gp * gp;
        o->sum_gpp += gpp;
        o->sum_gpp2 += gpp * gpp;
        o->s1 += o->cs1, o->c1 += o->cc1;
        o->s3 += o->cs3, o->c3 += o->cc3;
        o->s5 += o->cs5, o->c5 += o->cc5;
        o->ssum += o->csum;
    }
    o->cs1 = o->cc1 = o->cs3 = o->cc3 = o->cs5 = o->cc5 = o->csum = 0.0;
}

int rh_osc_result(const rh_osc *o, rh_osc_res *r)
{
    memset(r, 0, sizeof *r);
    r->gp = r->gpp = r->gp_err = r->gpp_err = NAN;
    r->tan_delta = r->eta_star = r->i3 = r->i5 = r->mean = NAN;
    long n = o->ncycles;
    r->cycles = n;
    if (n < 1) return RH_ESTATE;
    r->gp = o->sum_gp / (double)n;
    r->gpp = o->sum_gpp / (double)n;
    if (n >= 2) {
        double vp = (o->sum_gp2 - (double)n * r->gp * r->gp) / (double)(n - 1);
        double vpp = (o->sum_gpp2 - (double)n * r->gpp * r->gpp) / (double)(n - 1);
        r->gp_err = sqrt((vp > 0 ? vp : 0.0) / (double)n);
        r->gpp_err = sqrt((vpp > 0 ? vpp : 0.0) / (double)n);
    }
    r->tan_delta = r->gpp / r->gp;
    r->eta_star = hypot(r->gp, r->gpp) / o->omega;
    double i1 = hypot(o->s1, o->c1);
    r->i3 = i1 > 0 ? hypot(o->s3, o->c3) / i1 : NAN;
    r->i5 = i1 > 0 ? hypot(o->s5, o->c5) / i1 : NAN;
    r->mean = o->ssum / ((double)n * (double)o->period);
    return 0;
}
