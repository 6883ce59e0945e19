/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Stress control (a rheometer's motor) and oscillatory shear: the pure parts of the driving
 * programmes RH_PROG_STRESS, RH_PROG_STRESS_RAMP and RH_PROG_OSCILLATE (core/model/sim.c calls
 * them once per step).  Plain data, no pointers: rh_prog embeds both structs and
 * checkpoints store them field by field.  docs/model.md ("Stress control and oscillation")
 * has the equations and the measured tolerances.
 *
 * The motor.  The shear rate is a dynamical variable, u = ln gdot, driven by the filtered
 * stress sigma_f (the motor's inertia):
 *
 *   ds       = dt / tau_eff,  tau_eff = min(tau + h gamma / gdot_c, 10 tau)  (the clock)
 *   sigma_f += 8 ds (sigma_xy - sigma_f)                      (inertia: a first-order filter)
 *   u       += ds e,          e = 1 - x (x >= 1/2), 1/(4x) (x < 1/2), in [-8, 8]
 *   x        = sigma_f / sigma_t,   h = max(0, 1 - (e_s / 0.5)^2), 0 while arrested
 *
 * with e_s the error averaged over tau and gdot_c the rate averaged over 10 clock times (or
 * the rate now, when higher).  Acting on ln gdot makes the loop gain independent of the
 * sample's viscosity (a motor of inertia Q = L^2 eta tau_eff: light for a thin fluid, heavy
 * for a thick one), so one setting works from the Newtonian regime to plastic flow.  The
 * clock runs on time (tau) at high rates and on strain (gamma) at low rates near the set
 * point, where the stress decorrelates and responds on a strain scale and a time-based
 * motor would chase the noise; far from the set point (|e_s| >= 0.5) and while the motor
 * stands it is time-based again.  The clock's inputs are averages so that it does not
 * correlate with the noise (which would hold a weighted mean of the stress, not its time
 * average).  The filter, 8 times faster than the integrator, makes the loop critically
 * damped for sigma ~ gdot^2 and overdamped for flatter flow curves.  The rate lives in
 * [rate_min, rate_max]: at the floor the motor stands (the step uses gdot = 0: arrested),
 * at the ceiling it is saturated (the sample cannot carry the target in steady flow below
 * rate_max); u is clamped there (no wind-up).
 *
 * Reversal.  The motor turns either way: gdot = d exp(u), d = +-1, and the law above is
 * written in the frame of d (s = d sigma_f, t = d sigma_t).  For t > 0 it is the law above.
 * For t <= 0 (a zero target, or one against the direction of turning) a stress s > t
 * brakes at the fastest pace (e = -8); s < t drives the motor on with e(x),
 * x = 1 - 2 (t - s) / r, r = |sigma_t| or for sigma_t = 0 the last non-zero |sigma_t| (else
 * the stress when the programme began): a sample recoiling towards its target.  A motor at
 * the floor whose stress is still beyond the target (s > t) reverses: d = -d.  So an elastic
 * sample released (sigma_t = 0) after creep recoils, a solid pushed past a small target is
 * strained back, and a negative target shears the other way, the mirror image of a
 * positive one.  With no scale at all (target 0 on a sample without stress) the motor lets
 * go and stands.  Where no steady flow is tracked (t <= 0, or the averaged error beyond 1/2
 * in size) the motor brakes in time: at e = -8 once the distance t - s is below 3 x the
 * stress's pace times tau_eff / 8, and at e = -8 while the stress is past the target and
 * still moving away (a solid overshot): a solid's stress follows the strain, and braking at
 * the set point would overshoot it by as much as it came.
 *
 * Oscillation.  Strain-controlled: gamma(t) = gamma0 sin(omega t) exactly at the end of
 * every step (a cycle is a whole number M of steps, omega = 2 pi / (M dt), so the stress
 * samples of a cycle lie on an exact DFT grid); the moduli are the first Fourier
 * coefficients of the stress, sigma = gamma0 (G' sin + G'' cos), per cycle, and the weight
 * of the odd harmonics 3 and 5 over the analysed cycles. */
#ifndef RH_CONTROL_H
#define RH_CONTROL_H

#include <stddef.h>

enum rh_motor { RH_MOTOR_TRACKING = 0, RH_MOTOR_SATURATED = 1, RH_MOTOR_ARRESTED = 2 };

/* Defaults of the motor (measured: docs/model.md). */
#define RH_CTRL_TAU      20.0 /* time */
#define RH_CTRL_GAMMA    0.04 /* strain */
#define RH_CTRL_RATE_MAX 0.03
#define RH_CTRL_RATE_MIN 1e-9
/* Largest setting of rate_max (the simulator's own limit on the rate). */
#define RH_CTRL_RATE_LIMIT 10.0

typedef struct rh_ctrl {
    /* settings */
    double tau;      /* response time of the motor at high rates */
    double gamma;    /* response strain of the motor at low rates (0: time only) */
    double rate_max; /* ceiling of the rate */
    double rate_min; /* floor: at it the motor stands (gdot = 0) */
    /* state */
    double target;  /* target stress of this step (a ramp moves it) */
    double lnrate;  /* u = ln gdot in [ln rate_min, ln rate_max] */
    double lnslow;  /* u averaged over 10 clock times: the rate that sets the clock */
    double eslow;   /* e averaged over tau: how far from the set point */
    double sigma_f; /* filtered stress */
    double e;       /* relative error of the last update */
    double shifted; /* rate the particles' velocities were last shifted to (sim.c) */
    double ref;     /* r: the stress scale of the relative error (the last |target| > 0) */
    int dir;        /* d = +1 or -1: the direction the motor turns */
    int motor;      /* enum rh_motor */
    int changed;    /* 1: the motor's state changed at the last update */
} rh_ctrl;

void rh_ctrl_defaults(rh_ctrl *c);
/* The settings in range: tau in (0, 1e9], gamma in [0, 1e3], 0 < rate_min < rate_max <=
 * RH_CTRL_RATE_LIMIT.  RH_ERANGE with a message otherwise. */
int rh_ctrl_check(const rh_ctrl *c, char *why, size_t whylen);
/* Starts the motor at the rate gdot (its sign gives the direction; 0: that of the target,
 * + for a zero target) with the filtered stress sigma (the best estimate of the stress now),
 * towards target (either sign); keeps the settings, and the stress scale c->ref for a zero
 * target when it is positive (a motor that keeps running). */
void rh_ctrl_start(rh_ctrl *c, double target, double gdot, double sigma);
/* The rate the motor drives now: d exp(u), or 0 when arrested (at the floor, and until u
 * leaves it by the state's hysteresis).  |rate| never above rate_max,
 * never NaN. */
double rh_ctrl_rate(const rh_ctrl *c);
/* One step of the motor after a step of length dt that measured the stress sxy (a
 * non-finite sxy is ignored).  Sets c->changed. */
void rh_ctrl_update(rh_ctrl *c, double sxy, double dt);
const char *rh_motor_name(int motor);

/* Fewest steps in a cycle (the waveform and the Fourier grid need resolution). */
#define RH_OSC_MIN_STEPS 16

typedef struct rh_osc {
    /* settings */
    double gamma0; /* strain amplitude */
    double omega;  /* angular frequency, 2 pi / (period * dt) */
    long period;   /* M: steps per cycle */
    long cycles;   /* cycles in the programme */
    long skip;     /* leading cycles left out of the analysis (transient) */
    /* the cycle being summed */
    long done;                 /* steps made since the start */
    double cs1, cc1;           /* sum sxy sin(theta), sum sxy cos(theta) */
    double cs3, cc3, cs5, cc5; /* the same for 3 theta and 5 theta */
    double csum;               /* sum sxy */
    /* the analysed cycles */
    long ncycles;
    double sum_gp, sum_gp2, sum_gpp, sum_gpp2; /* per-cycle G', G'' and their squares */
    double s1, c1, s3, c3, s5, c5;             /* the cycles' sums added up */
    double ssum;
} rh_osc;

typedef struct rh_osc_res {
    long cycles;         /* analysed cycles */
    double gp, gp_err;   /* storage modulus G' and its error (scatter of the cycles) */
    double gpp, gpp_err; /* loss modulus G'' */
    double tan_delta;    /* G'' / G' */
    double eta_star;     /* |G*| / omega */
    double i3, i5;       /* |sigma_3| / |sigma_1|, |sigma_5| / |sigma_1| over the analysed cycles */
    double mean;         /* mean stress over the analysed cycles */
} rh_osc_res;

/* Sets up o from gamma0 > 0, omega > 0, cycles >= 1, skip in [0, cycles) at time step dt:
 * the period is rounded to a whole number of steps (at least RH_OSC_MIN_STEPS), o->omega is
 * the frequency that gives.  RH_ERANGE with a message when that cannot be done. */
int rh_osc_setup(rh_osc *o, double gamma0, double omega, long cycles, long skip, double dt,
                 char *why, size_t whylen);
/* The rate of the next step (steps done so far: o->done) such that the strain at its end is
 * start + gamma0 sin(omega t) exactly: gamma0 (sin theta_{k+1} - sin theta_k) / dt. */
double rh_osc_rate(const rh_osc *o, double dt);
/* Offset of the strain from the programme's start at the end of the step just made. */
double rh_osc_strain(const rh_osc *o);
/* Accounts the step just made (its stress sxy); advances o->done. */
void rh_osc_update(rh_osc *o, double sxy);
/* The moduli so far.  RH_ESTATE (out zeroed, NaN moduli) before the first analysed cycle;
 * errors are NaN with fewer than two cycles. */
int rh_osc_result(const rh_osc *o, rh_osc_res *out);

#endif
