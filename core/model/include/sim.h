/* SPDX-License-Identifier: GPL-3.0-or-later */
/* rheod's simulator as the rest of the program sees it: one opaque sample.
 *
 * A sample is created empty from parameters, prepared (a configuration at the target
 * area fraction from the seed), then advanced one step at a time.  Between any two steps
 * a caller may change the driving (shear rate, a programme, the area fraction, the live
 * parameters) without restarting.  Every call returns 0 or a negative RH_E* code.
 *
 * Sign conventions (written once here and in docs/model.md): the flow is v_x = gdot * y,
 * y in [0, L) measured from the bottom of the box; the image of the box above is shifted by
 * +offset in x and moves with +gdot*L.  The pressure tensor is P_ab = (sum_i m_i u_ia u_ib
 * + sum_pairs r_ij,a F_ij,b) / L^2 with u the velocity relative to the affine flow, r_ij =
 * r_i - r_j and F_ij the force on i from j (LAMMPS's convention, not symmetrised).  The
 * shear stress is sigma_xy = -P_xy (positive when the sample resists positive shear), the
 * pressure p = (P_xx + P_yy)/2, and N1 = sigma_xx - sigma_yy = -(P_xx - P_yy). */
#ifndef RH_SIM_H
#define RH_SIM_H

#include "control.h"
#include "params.h"

typedef struct rh_sim rh_sim;

/* Cheap per-step observables of the last completed step. */
typedef struct rh_obs {
    long step;
    double time, strain, gdot, offset;
    double pxx, pyy, pxy, pyx; /* pressure tensor, see above */
    double sxy, p, n1;         /* shear stress, pressure, first normal stress difference */
    double ekin;               /* translational kinetic energy relative to the affine flow */
    double erot;               /* rotational kinetic energy */
    double eel;                /* elastic energy: normal springs + tangential springs */
    double etot;               /* ekin + erot + eel */
    double power;              /* work rate of the driving: -gdot (K_xy + W_yx), see docs */
    double diss_drag;          /* zeta sum u^2 */
    double diss_dashpot;       /* normal (and tangential) dashpot dissipation rate */
    double diss_fric;          /* Coulomb slip: spring energy removed by the cap, per time */
    long ncontact, nslide;     /* contacts, and of those the sliding ones */
    double z;                  /* coordination number 2 ncontact / N */
    double frac_slide;         /* nslide / ncontact (0 without contacts) */
    double dv2;                /* <|u|^2>: mean squared velocity relative to the flow */
    double max_overlap;        /* largest overlap / smaller radius of its pair */
} rh_obs;

/* Read-only view of the particles (lab-frame velocities), valid until the next call that
 * changes the sample.  Particles are re-sorted at neighbour-list rebuilds: use tag for
 * identity. */
typedef struct rh_view {
    long n;
    double L, offset, gdot;
    const double *x, *y, *vx, *vy, *w, *rad;
    const long *tag;
} rh_view;

enum rh_until { RH_UNTIL_STEPS = 0, RH_UNTIL_STRAIN = 1, RH_UNTIL_TIME = 2, RH_UNTIL_EVER = 3 };
/* RUN: the current rate; RAMP: the rate from `from` to `to`; STRESS: the rate is the
 * motor's (control.h) towards ctrl.target; STRESS_RAMP: the same with the target moving
 * from `from` to `to`; OSCILLATE: gamma(t) = gamma0 sin(omega t) (osc). */
enum rh_prog_kind {
    RH_PROG_IDLE = 0,
    RH_PROG_RUN = 1,
    RH_PROG_RAMP = 2,
    RH_PROG_STRESS = 3,
    RH_PROG_STRESS_RAMP = 4,
    RH_PROG_OSCILLATE = 5,
};

/* The driving programme in progress (part of the checkpointed state). */
typedef struct rh_prog {
    int kind;        /* enum rh_prog_kind */
    int until;       /* enum rh_until */
    double amount;   /* steps, strain or time the programme lasts */
    long start_step; /* where it began */
    double start_strain, start_time;
    double from, to; /* ramp end points (shear rates; stresses for STRESS_RAMP) */
    int logramp;     /* 1: geometric interpolation in the rate (the stress) */
    rh_ctrl ctrl;    /* STRESS, STRESS_RAMP: the motor */
    rh_osc osc;      /* OSCILLATE: the waveform and the moduli; kept after the programme
                      * ends, until the next one starts */
} rh_prog;

/* "idle", "run", "ramp", "stress", "stress-ramp", "oscillate" */
const char *rh_prog_name(int kind);

int rh_sim_new(rh_sim **out, const rh_params *p, char *why, size_t whylen);
void rh_sim_free(rh_sim *s);

/* Random configuration at p->phi from p->seed, relaxed (FIRE, frictionless springs) until
 * no overlap exceeds a small tolerance or the sample is jammed; velocities follow the
 * affine flow, time/strain/step restart at zero.  RH_ERANGE when the box is too small for
 * the minimum-image convention (tiny N at high phi). */
int rh_sim_prepare(rh_sim *s, char *why, size_t whylen);
int rh_sim_prepared(const rh_sim *s);
/* Take a configuration from outside (a LAMMPS data file, a test): n must equal the
 * sample's N; positions are wrapped into [0, L); masses and inertia follow the parameters;
 * velocities may be NULL (affine flow), w NULL (zero).  Time, strain, step and the image
 * offset restart at zero; springs start at zero.  The sample becomes prepared. */
int rh_sim_set_configuration(rh_sim *s, double L, const double *x, const double *y,
                             const double *rad, const double *vx, const double *vy, const double *w,
                             char *why, size_t whylen);
/* The same in a sheared box: the image of the box above is shifted by +offset in x (a
 * LAMMPS tilt xy; any finite value, reduced modulo L into [0, L), the range the integrator
 * keeps it in).  Positions outside [0, L) in y come in through the Lees-Edwards boundary
 * (x moved by the offset); velocities are taken as given (lab frame).  Time, strain and
 * step restart at zero, springs at zero; the forces are evaluated as at a setup.
 * RH_EINVAL for a non-finite offset. */
int rh_sim_set_configuration_le(rh_sim *s, double L, double offset, const double *x,
                                const double *y, const double *rad, const double *vx,
                                const double *vy, const double *w, char *why, size_t whylen);

/* Whether a configuration of n disks in a box of side L is one every command accepts, the
 * one check of every way a configuration enters (import, load, and what prepare and set-phi
 * make): L finite and above twice the neighbour cutoff (the minimum-image convention); the
 * radii in (0, r_large]; the area fraction they give in phi's range of the parameter table;
 * positions finite and, with wrapped, in [0, L) (a running sample's are), without, at most
 * one box length outside it (a file's may be unwrapped by an image); velocities (any may be
 * NULL) finite.  Returns 0, RH_EINVAL (a number that is not finite) or RH_ERANGE, with why
 * naming the disk (index from 0) and the value; *phi_out (may be NULL) gets the fraction. */
int rh_config_check(const rh_params *p, long n, double L, const double *x, const double *y,
                    const double *rad, const double *vx, const double *vy, const double *w,
                    int wrapped, double *phi_out, char *why, size_t whylen);

/* One time step at the current rate.  RH_EUNSTABLE when the step produced NaN, an overlap
 * beyond the smaller radius, or a displacement beyond the skin: the state after the step is
 * kept as it is for inspection and rh_sim_trouble() says what happened. */
int rh_sim_step(rh_sim *s);
const char *rh_sim_trouble(const rh_sim *s);

/* One step of the programme: sets the rate the programme prescribes, steps, and returns 1
 * when the programme finished with this step, 0 while it goes on (or there is none).
 * Under STRESS and STRESS_RAMP the motor then takes the step's stress (control.h).  At the
 * end of an oscillation the rate is set to 0 (the strain is back where it started); after
 * the other programmes it stays as it was. */
int rh_sim_prog_step(rh_sim *s);
/* Starts prog (its start_* fields are filled in here).  STRESS, STRESS_RAMP: the caller
 * fills ctrl's settings (rh_ctrl_defaults), ctrl.target (STRESS) or from/to (>= 0), and
 * ctrl.sigma_f with its best estimate of the stress now (NaN: 0); the motor starts at the
 * current rate.  OSCILLATE: the caller fills osc with rh_osc_setup at the sample's dt;
 * until and amount are set here to the cycles' steps. */
int rh_sim_prog_start(rh_sim *s, const rh_prog *prog, char *why, size_t whylen);
void rh_sim_prog_stop(rh_sim *s);
const rh_prog *rh_sim_prog(const rh_sim *s);
double rh_sim_prog_done(const rh_sim *s); /* fraction of the programme done, 0..1 */

int rh_sim_set_rate(rh_sim *s, double gdot, char *why, size_t whylen);
/* Affine rescale of the live sample to a new area fraction, then relaxation of the overlaps
 * the compression created (see docs/model.md). */
int rh_sim_set_phi(rh_sim *s, double phi, char *why, size_t whylen);
/* Set one parameter by name.  Parameters of scope RH_PARAM_PREPARE change the particles and
 * leave the sample unprepared.  "preset" sets the preset's keys one by one (params.h):
 * its mass and inertia leave the sample unprepared as those keys do. */
int rh_sim_set_param(rh_sim *s, const char *key, const char *value, char *why, size_t whylen);
const rh_params *rh_sim_params(const rh_sim *s);

const rh_obs *rh_sim_obs(const rh_sim *s);
void rh_sim_view(const rh_sim *s, rh_view *v);
/* Bytes of memory the sample holds. */
size_t rh_sim_bytes(const rh_sim *s);
/* Neighbour-list rebuilds so far (for benchmarks and the skin choice). */
long rh_sim_rebuilds(const rh_sim *s);
/* Threads of a step (a team of pthreads, core/model/team.c), at most as many as the
 * processors this process may run on; returns the count that runs. */
int rh_sim_set_threads(rh_sim *s, int nthreads);
/* Where the time of the steps goes (benchmarks, docs/performance.md): wall seconds per
 * thread in each phase of a step, summed over the steps since rh_sim_profile(s, 1), which
 * zeroes them (0 stops; off, a step reads no clock for it).  DRIFT: first half kick and
 * drift; WAIT_DRIFT: the wait for the others' drift; BETWEEN: wrap, rebuild and the wait
 * for them (steps that need none skip it); FORCE: contact forces; WAIT_FORCE: the wait for
 * the others' forces; KICK: drag, second half kick (with threads: and the sum of the
 * force buffers).  STEP, thread 0 only: all of rh_sim_step (what is not in thread 0's
 * phases is the hand-over to the team and back, and the step's observables). */
enum {
    RH_PH_DRIFT,
    RH_PH_WAIT_DRIFT,
    RH_PH_BETWEEN,
    RH_PH_FORCE,
    RH_PH_WAIT_FORCE,
    RH_PH_KICK,
    RH_PH_STEP,
    RH_NPHASE
};
#define RH_PROF_THREADS 8 /* threads beyond are not timed */
typedef struct {
    long steps;
    int threads;                          /* of the last step */
    double t[RH_PROF_THREADS][RH_NPHASE]; /* seconds */
} rh_profile;
void rh_sim_profile(rh_sim *s, int on);
void rh_sim_profile_get(const rh_sim *s, rh_profile *out);
/* Test hook: rebuild the neighbour list on every step (1) or on the displacement
 * criterion (0, the default). */
void rh_sim_force_rebuild_every_step(rh_sim *s, int on);

#endif
