/* Switching between a jammed (solid) and a flowing (fluid) state, the coexistence the
 * paper finds near phi = 0.795: a hysteresis state machine fed one value per step (the
 * shear stress under rate control, the rate under stress control), and the statistics of
 * the dwell in each state.
 *
 * Two thresholds low < high.  With the stress, a value >= high is solid and a value <= low
 * fluid; with the rate the reverse (a jammed sample barely moves).  Between the thresholds
 * the state stays what it was, so noise around one threshold does not count as switching.
 * The state is unknown until the first threshold is reached; that first state is not a
 * switch and its dwell, whose beginning was not seen, is not counted.  A dwell is complete
 * when the state it began with a switch ends with the next one.  Values may be smoothed
 * first by an exponential moving average over `smooth` samples (1: none).
 *
 * Plain data, no pointers: a checkpoint can store the struct as it is. */
#ifndef RH_SWITCH_H
#define RH_SWITCH_H

#include "hist.h"

enum rh_sw_state { RH_SW_UNKNOWN = -1, RH_SW_FLUID = 0, RH_SW_SOLID = 1 };
/* What the values are: on the stress high values are solid, on the rate low values. */
enum rh_sw_var { RH_SW_SXY = 0, RH_SW_RATE = 1 };

typedef struct rh_dwell {
    long count;                     /* complete dwells */
    double sum_strain, sum_strain2; /* their strains |d strain| and squares */
    double sum_time, sum_time2;     /* their durations and squares */
    double occupied;                /* time spent in the state, complete or not */
} rh_dwell;

typedef struct rh_switch {
    int on;  /* thresholds are set */
    int var; /* enum rh_sw_var */
    double low, high;
    double smooth;   /* samples of the moving average (1: the values as they come) */
    double ema;      /* the smoothed value */
    long fed;        /* samples since the reset */
    int state;       /* enum rh_sw_state */
    int counted;     /* the current state began with a switch (its dwell will count) */
    long since_step; /* where the current state began */
    double since_strain, since_time;
    long last_step; /* the last sample */
    double last_strain, last_time;
    long first_step; /* the first sample since the reset */
    double first_strain, first_time;
    long switches, to_solid, to_fluid;
    double left_strain, left_time; /* dwell of the state the last switch left (NaN: its
                                    * beginning was not seen) */
    rh_dwell dwell[2];             /* by state: [RH_SW_FLUID], [RH_SW_SOLID] */
} rh_switch;

/* Arms the detector on var (enum rh_sw_var) with thresholds low < high (finite; RH_ERANGE
 * otherwise) and smooth in [1, 1e9]; the statistics start empty. */
int rh_switch_init(rh_switch *w, int var, double low, double high, double smooth);
/* Forgets the state and the statistics, keeps the thresholds. */
void rh_switch_reset(rh_switch *w);
/* One sample.  Returns 1 when the state switched with it (w->state is the new one), else
 * 0 (also for the first state, and for a non-finite value, which is skipped). */
int rh_switch_feed(rh_switch *w, long step, double strain, double time, double value);

typedef struct rh_dwell_res {
    long count;
    double strain, strain_err; /* mean dwell strain and its error (NaN below 2 dwells) */
    double time, time_err;
    double frac; /* fraction of the observed time spent in the state */
} rh_dwell_res;

typedef struct rh_switch_res {
    long switches, to_solid, to_fluid;
    double strain, time;           /* observed since the reset: last - first sample */
    double rate_strain, rate_time; /* switches per unit strain, per unit time (NaN: none) */
    rh_dwell_res fluid, solid;
    double current_strain, current_time; /* the dwell under way (state unknown: 0) */
} rh_switch_res;

void rh_switch_result(const rh_switch *w, rh_switch_res *out);
const char *rh_switch_state_name(int state); /* "unknown", "fluid", "solid" */
const char *rh_switch_var_name(int var);     /* "sxy", "rate" */

/* Thresholds at the two peaks of a bimodal fit: exp(mu) in log mode.  RH_ESTATE when the
 * fit does not find two peaks (b->bimodal == 0). */
int rh_switch_from_bimodal(const rh_bimodal *b, double *low, double *high);

#endif
