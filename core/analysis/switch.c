/* The switching detector: see switch.h. */
#include "switch.h"

#include <math.h>
#include <string.h>

#include "error.h"

int rh_switch_init(rh_switch *w, int var, double low, double high, double smooth)
{
    if (!(isfinite(low) && isfinite(high) && low < high)) return RH_ERANGE;
    if (!(smooth >= 1 && smooth <= 1e9) || (var != RH_SW_SXY && var != RH_SW_RATE))
        return RH_ERANGE;
    memset(w, 0, sizeof *w);
    w->on = 1;
    w->var = var;
    w->low = low;
    w->high = high;
    w->smooth = smooth;
    rh_switch_reset(w);
    return 0;
}

void rh_switch_reset(rh_switch *w)
{
    int on = w->on, var = w->var;
    double lo = w->low, hi = w->high, sm = w->smooth;
    memset(w, 0, sizeof *w);
    w->on = on, w->var = var, w->low = lo, w->high = hi, w->smooth = sm;
    w->state = RH_SW_UNKNOWN;
    w->left_strain = w->left_time = NAN;
}

/* The state a value reaches, or -1 between the thresholds. */
static int reached(const rh_switch *w, double v)
{
    const int high_is_solid = w->var == RH_SW_SXY;
    if (v >= w->high) return high_is_solid ? RH_SW_SOLID : RH_SW_FLUID;
    if (v <= w->low) return high_is_solid ? RH_SW_FLUID : RH_SW_SOLID;
    return RH_SW_UNKNOWN;
}

int rh_switch_feed(rh_switch *w, long step, double strain, double time, double value)
{
    if (!w->on || !isfinite(value) || !isfinite(strain) || !isfinite(time)) return 0;
    if (w->fed == 0) {
        w->ema = value;
        w->first_step = step, w->first_strain = strain, w->first_time = time;
    } else {
        w->ema += (value - w->ema) / w->smooth;
        if (w->state != RH_SW_UNKNOWN) w->dwell[w->state].occupied += time - w->last_time;
    }
    w->fed++;
    w->last_step = step, w->last_strain = strain, w->last_time = time;
    int to = reached(w, w->ema);
    if (to == RH_SW_UNKNOWN || to == w->state) return 0;
    int from = w->state;
    w->left_strain = w->left_time = NAN;
    if (from != RH_SW_UNKNOWN && w->counted) {
        rh_dwell *d = &w->dwell[from];
        double ds = fabs(strain - w->since_strain), dt = time - w->since_time;
        w->left_strain = ds, w->left_time = dt;
        d->count++;
        d->sum_strain += ds;
        d->sum_strain2 += ds * ds;
        d->sum_time += dt;
        d->sum_time2 += dt * dt;
    }
    w->state = to;
    w->since_step = step, w->since_strain = strain, w->since_time = time;
    if (from == RH_SW_UNKNOWN) return 0; /* the first state: not a switch */
    w->counted = 1;
    w->switches++;
    if (to == RH_SW_SOLID)
        w->to_solid++;
    else
        w->to_fluid++;
    return 1;
}

/* Mean and standard error of the mean from a count, a sum and a sum of squares. */
static void mean_err(long n, double sum, double sum2, double *mean, double *err)
{
    *mean = n > 0 ? sum / (double)n : NAN;
    *err = NAN;
    if (n >= 2) {
        double var = (sum2 - (double)n * *mean * *mean) / (double)(n - 1);
        *err = sqrt((var > 0 ? var : 0.0) / (double)n);
    }
}

static void dwell_result(const rh_dwell *d, double observed, rh_dwell_res *r)
{
    r->count = d->count;
    mean_err(d->count, d->sum_strain, d->sum_strain2, &r->strain, &r->strain_err);
    mean_err(d->count, d->sum_time, d->sum_time2, &r->time, &r->time_err);
    r->frac = observed > 0 ? d->occupied / observed : NAN;
}

void rh_switch_result(const rh_switch *w, rh_switch_res *r)
{
    memset(r, 0, sizeof *r);
    r->switches = w->switches;
    r->to_solid = w->to_solid;
    r->to_fluid = w->to_fluid;
    r->strain = w->fed ? fabs(w->last_strain - w->first_strain) : 0.0;
    r->time = w->fed ? w->last_time - w->first_time : 0.0;
    r->rate_strain = r->strain > 0 ? (double)w->switches / r->strain : NAN;
    r->rate_time = r->time > 0 ? (double)w->switches / r->time : NAN;
    dwell_result(&w->dwell[RH_SW_FLUID], r->time, &r->fluid);
    dwell_result(&w->dwell[RH_SW_SOLID], r->time, &r->solid);
    if (w->state != RH_SW_UNKNOWN) {
        r->current_strain = fabs(w->last_strain - w->since_strain);
        r->current_time = w->last_time - w->since_time;
    }
}

const char *rh_switch_state_name(int state)
{
    switch (state) {
    case RH_SW_FLUID:
        return "fluid";
    case RH_SW_SOLID:
        return "solid";
    }
    return "unknown";
}

const char *rh_switch_var_name(int var)
{
    return var == RH_SW_RATE ? "rate" : "sxy";
}

int rh_switch_from_bimodal(const rh_bimodal *b, double *low, double *high)
{
    if (!b->bimodal || !(b->mu[0] < b->mu[1])) return RH_ESTATE;
    *low = b->logspace ? exp(b->mu[0]) : b->mu[0];
    *high = b->logspace ? exp(b->mu[1]) : b->mu[1];
    return isfinite(*low) && isfinite(*high) && *low < *high ? 0 : RH_ESTATE;
}
