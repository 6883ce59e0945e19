/* Stress-controlled rheometry (set-stress, ramp-stress), oscillatory shear (oscillate,
 * get-moduli) and switching events (set-switch, get-switches), with the engine's hooks:
 * after each step the motor's state changes and the switches become events.  The motor and
 * the oscillation live in core/model/include/control.h, the switching detector in
 * core/analysis/switch.h. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "engine_hooks.h"
#include "error.h"

#define MAX_STRESS 1e6

static int is_stress(int kind)
{
    return kind == RH_PROG_STRESS || kind == RH_PROG_STRESS_RAMP;
}

/* The motor's settings: those of the motor running now (a new target keeps the motor
 * going), else the defaults; then tau=, gamma=, max= of the request.  The filtered stress
 * starts from the running motor's, else from the mean stress since the last reset, else
 * from the last step's stress. */
static int motor_setup(rhd_call *c, rh_ctrl *m)
{
    rhd_engine *e = c->e;
    const rh_prog *now = rh_sim_prog(e->sim);
    if (e->prog_active && is_stress(now->kind)) {
        *m = now->ctrl;
    } else {
        rh_ctrl_defaults(m);
        rh_stress_report r;
        rh_meas_stress(e->meas, e->sim, &r);
        if (r.samples > 0 && isfinite(r.sxy.mean))
            m->sigma_f = r.sxy.mean;
        else
            m->sigma_f = rhd_engine_obs_valid(e) ? rh_sim_obs(e->sim)->sxy : 0.0;
    }
    int rc = rhd_key_positive(c, "tau", 1e9, &m->tau, NULL);
    if (rc == 0) rc = rhd_key_double(c, "gamma", 0, 1e3, &m->gamma, NULL);
    if (rc == 0) rc = rhd_key_positive(c, "max", RH_CTRL_RATE_LIMIT, &m->rate_max, NULL);
    if (rc == 0 && !(m->rate_max > m->rate_min)) {
        snprintf(c->why, sizeof c->why, "max must exceed the motor's floor %g", m->rate_min);
        rc = RH_ERANGE;
    }
    return rc;
}

static void kv_motor(proto_out *o, const rh_ctrl *m)
{
    proto_kv_double(o, "tau", m->tau);
    proto_kv_double(o, "gamma", m->gamma);
    proto_kv_double(o, "max", m->rate_max);
}

static void kv_length(proto_out *o, const rh_prog *g)
{
    proto_kv_str(o, "until", rhd_until_name(g->until));
    proto_kv_double(o, "amount", g->until == RH_UNTIL_EVER ? 0.0 : g->amount);
}

/* Starts g, resets the statistics and writes the reply's common tail. */
static int start(rhd_call *c, rh_prog *g)
{
    rhd_engine *e = c->e;
    if (e->unstable) return rhd_refuse_unstable(c);
    int replaced = e->prog_active;
    int rc = rh_sim_prog_start(e->sim, g, c->why, sizeof c->why);
    if (rc < 0) return rc;
    rhd_engine_prog_started(e);
    rhd_engine_reset_stats(e);
    *g = *rh_sim_prog(e->sim);
    return replaced;
}

/* set-stress SIGMA [strain=S|steps=K|time=T] [tau=T] [gamma=G] [max=R] */
int rhd_cmd_set_stress(rhd_call *c)
{
    rh_prog g;
    memset(&g, 0, sizeof g);
    g.kind = RH_PROG_STRESS;
    double target;
    int rc = rhd_arg_double(c, 0, "sigma", -MAX_STRESS, MAX_STRESS, &target);
    if (rc == 0) rc = rhd_prog_length(c, &g, RHD_LEN_OPTIONAL, "");
    if (rc == 0) rc = motor_setup(c, &g.ctrl);
    if (rc < 0) return rc;
    g.ctrl.target = target;
    if ((rc = start(c, &g)) < 0) return rc;
    proto_out *o = c->out;
    proto_ok_begin(o);
    proto_kv_str(o, "prog", "stress");
    proto_kv_double(o, "target", target);
    kv_length(o, &g);
    kv_motor(o, &g.ctrl);
    proto_kv_double(o, "gdot", rh_ctrl_rate(&g.ctrl));
    proto_kv_str(o, "motor", rh_motor_name(g.ctrl.motor));
    proto_kv_long(o, "replaced", rc);
    proto_kv_long(o, "reset", 1);
    return rhd_ok_end(c);
}

/* ramp-stress FROM TO strain=S|steps=K|time=T [lin|log] [tau=T] [gamma=G] [max=R] */
int rhd_cmd_ramp_stress(rhd_call *c)
{
    const char *usage = "ramp-stress FROM TO strain=S|steps=K|time=T [lin|log] [tau=T] "
                        "[gamma=G] [max=R]";
    rh_prog g;
    memset(&g, 0, sizeof g);
    g.kind = RH_PROG_STRESS_RAMP;
    int rc = rhd_arg_double(c, 0, "from", -MAX_STRESS, MAX_STRESS, &g.from);
    if (rc == 0) rc = rhd_arg_double(c, 1, "to", -MAX_STRESS, MAX_STRESS, &g.to);
    if (rc < 0) return rc;
    if ((rc = rhd_arg_ramp_shape(c, 2, usage, &g.logramp)) < 0) return rc;
    if (g.logramp && !(g.from * g.to > 0)) {
        snprintf(c->why, sizeof c->why, "a log ramp needs two stresses of one sign, neither zero");
        return RH_ERANGE;
    }
    if ((rc = rhd_prog_length(c, &g, RHD_LEN_REQUIRED, usage)) < 0) return rc;
    if ((rc = motor_setup(c, &g.ctrl)) < 0) return rc;
    if ((rc = start(c, &g)) < 0) return rc;
    proto_out *o = c->out;
    proto_ok_begin(o);
    proto_kv_str(o, "prog", "stress-ramp");
    proto_kv_double(o, "from", g.from);
    proto_kv_double(o, "to", g.to);
    proto_kv_str(o, "mode", g.logramp ? "log" : "lin");
    kv_length(o, &g);
    kv_motor(o, &g.ctrl);
    proto_kv_double(o, "gdot", rh_ctrl_rate(&g.ctrl));
    proto_kv_long(o, "replaced", rc);
    proto_kv_long(o, "reset", 1);
    return rhd_ok_end(c);
}

/* oscillate amplitude=G freq=W cycles=K [skip=N] */
int rhd_cmd_oscillate(rhd_call *c)
{
    double amp = 0, freq = 0;
    long cycles = 0, skip = -1;
    int found_amp, found_freq, found_cycles, found_skip;
    int rc = rhd_key_positive(c, "amplitude", 10, &amp, &found_amp);
    if (rc == 0) rc = rhd_key_positive(c, "freq", 1e6, &freq, &found_freq);
    if (rc == 0) rc = rhd_key_count(c, "cycles", 1, 1e9, &cycles, &found_cycles);
    if (rc == 0) rc = rhd_key_count(c, "skip", 0, 1e9, &skip, &found_skip);
    if (rc < 0) return rc;
    if (!found_amp || !found_freq || !found_cycles) {
        snprintf(c->why, sizeof c->why,
                 "usage: oscillate amplitude=GAMMA0 freq=OMEGA cycles=K [skip=N]");
        return RH_EINVAL;
    }
    if (!found_skip) skip = cycles >= 2 ? 1 : 0;
    if (amp * freq > 10) {
        snprintf(c->why, sizeof c->why,
                 "amplitude*freq=%g: the rate amplitude gamma0 omega must not exceed 10",
                 amp * freq);
        return RH_ERANGE;
    }
    rh_prog g;
    memset(&g, 0, sizeof g);
    g.kind = RH_PROG_OSCILLATE;
    rc = rh_osc_setup(&g.osc, amp, freq, cycles, skip, rh_sim_params(c->e->sim)->dt, c->why,
                      sizeof c->why);
    if (rc < 0) return rc;
    if ((rc = start(c, &g)) < 0) return rc;
    proto_out *o = c->out;
    proto_ok_begin(o);
    proto_kv_str(o, "prog", "oscillate");
    proto_kv_double(o, "amplitude", g.osc.gamma0);
    proto_kv_double(o, "freq", g.osc.omega);
    proto_kv_long(o, "period_steps", g.osc.period);
    proto_kv_long(o, "cycles", g.osc.cycles);
    proto_kv_long(o, "skip", g.osc.skip);
    kv_length(o, &g);
    proto_kv_long(o, "replaced", rc);
    proto_kv_long(o, "reset", 1);
    return rhd_ok_end(c);
}

int rhd_cmd_get_moduli(rhd_call *c)
{
    const rh_prog *g = rh_sim_prog(c->e->sim);
    const rh_osc *osc = &g->osc;
    if (osc->period < RH_OSC_MIN_STEPS) {
        snprintf(c->why, sizeof c->why, "no oscillation since the last programme: oscillate first");
        return RH_ESTATE;
    }
    rh_osc_res r;
    rh_osc_result(osc, &r);
    int running = c->e->prog_active && g->kind == RH_PROG_OSCILLATE;
    proto_out *o = c->out;
    proto_ok_begin(o);
    proto_kv_long(o, "running", running);
    proto_kv_double(o, "amplitude", osc->gamma0);
    proto_kv_double(o, "freq", osc->omega);
    proto_kv_long(o, "period_steps", osc->period);
    proto_kv_long(o, "cycles", osc->cycles);
    proto_kv_long(o, "skip", osc->skip);
    proto_kv_long(o, "done", osc->done / osc->period);
    proto_kv_long(o, "analysed", r.cycles);
    rhd_kv_meas(o, "gp", r.gp);
    rhd_kv_meas(o, "gp_err", r.gp_err);
    rhd_kv_meas(o, "gpp", r.gpp);
    rhd_kv_meas(o, "gpp_err", r.gpp_err);
    rhd_kv_meas(o, "tan_delta", r.tan_delta);
    rhd_kv_meas(o, "eta_star", r.eta_star);
    rhd_kv_meas(o, "i3", r.i3);
    rhd_kv_meas(o, "i5", r.i5);
    rhd_kv_meas(o, "sxy_mean", r.mean);
    return rhd_ok_end(c);
}

/* ---- switching ---- */

/* set-switch low=X high=Y|auto|off [on=sxy|rate] [smooth=K] [window=N] [lin] */
int rhd_cmd_set_switch(rhd_call *c)
{
    rhd_engine *e = c->e;
    const proto_req *r = c->req;
    int autom = 0, off = 0, lin = 0;
    for (int i = 0; i < r->argc; i++) {
        const char *a = r->argv[i];
        if (strcmp(a, "auto") == 0)
            autom = 1;
        else if (strcmp(a, "off") == 0)
            off = 1;
        else if (strcmp(a, "lin") == 0)
            lin = 1;
        else {
            snprintf(c->why, sizeof c->why, "'%.40s' is none of auto, off, lin", a);
            return RH_EINVAL;
        }
    }
    int have_low = proto_get(r, "low") != NULL, have_high = proto_get(r, "high") != NULL;
    if (off) {
        if (autom || lin || r->nkv > 0) {
            snprintf(c->why, sizeof c->why, "set-switch off takes nothing else");
            return RH_EINVAL;
        }
        int was = e->sw.on;
        memset(&e->sw, 0, sizeof e->sw);
        proto_ok_begin(c->out);
        proto_kv_long(c->out, "off", was);
        return rhd_ok_end(c);
    }
    if (autom == (have_low || have_high) || (!autom && !(have_low && have_high)) ||
        (lin && !autom)) {
        snprintf(c->why, sizeof c->why,
                 "usage: set-switch low=X high=Y|auto|off [on=sxy|rate] [smooth=K] [window=N] "
                 "[lin]");
        return RH_EINVAL;
    }
    int var = e->prog_active && is_stress(rh_sim_prog(e->sim)->kind) ? RH_SW_RATE : RH_SW_SXY;
    const char *on = proto_get(r, "on");
    if (on) {
        if (strcmp(on, "sxy") == 0)
            var = RH_SW_SXY;
        else if (strcmp(on, "rate") == 0)
            var = RH_SW_RATE;
        else {
            snprintf(c->why, sizeof c->why, "on=%.40s is neither sxy nor rate", on);
            return RH_EINVAL;
        }
    }
    double smooth = 1, low = 0, high = 0;
    long window = 0;
    int rc = rhd_key_double(c, "smooth", 1, 1e9, &smooth, NULL);
    if (rc == 0) rc = rhd_key_count(c, "window", 8, 1e12, &window, NULL);
    if (rc == 0 && !autom) rc = rhd_key_double(c, "low", -HUGE_VAL, HUGE_VAL, &low, NULL);
    if (rc == 0 && !autom) rc = rhd_key_double(c, "high", -HUGE_VAL, HUGE_VAL, &high, NULL);
    if (rc < 0) return rc;
    rh_bimodal b;
    memset(&b, 0, sizeof b);
    if (autom) {
        if (!rh_sim_prepared(e->sim)) {
            snprintf(c->why, sizeof c->why, "no sample: run `prepare` first");
            return RH_ESTATE;
        }
        int id = var == RH_SW_RATE ? RH_SERIES_RATE : RH_SERIES_SXY;
        rh_hist_res h;
        memset(&h, 0, sizeof h);
        rc = rh_meas_hist(e->meas, id, (size_t)window, 50, !lin, &h, &b);
        rh_hist_free(&h);
        if (rc == RH_ENOMEM) return rc;
        if (rc < 0 || b.n < 8) {
            snprintf(c->why, sizeof c->why,
                     "no distribution of %s since the last reset%s: run the sample first",
                     rh_series_name(id), lin ? "" : " (log: positive samples)");
            return RH_ESTATE;
        }
        if (rh_switch_from_bimodal(&b, &low, &high) < 0) {
            snprintf(c->why, sizeof c->why,
                     "the distribution of %s is not bimodal (ashman_d=%.3g bc=%.3g bic2-bic1=%.3g "
                     "over %zu samples): give low= and high=",
                     rh_series_name(id), b.ashman_d, b.bc, b.bic2 - b.bic1, b.n);
            return RH_ESTATE;
        }
    }
    if (!(low < high)) {
        snprintf(c->why, sizeof c->why, "low=%g must be below high=%g", low, high);
        return RH_ERANGE;
    }
    if ((rc = rh_switch_init(&e->sw, var, low, high, smooth)) < 0) {
        snprintf(c->why, sizeof c->why, "thresholds must be finite");
        return rc;
    }
    proto_out *o = c->out;
    proto_ok_begin(o);
    proto_kv_str(o, "on", rh_switch_var_name(var));
    proto_kv_double(o, "low", low);
    proto_kv_double(o, "high", high);
    proto_kv_double(o, "smooth", smooth);
    proto_kv_str(o, "solid", var == RH_SW_SXY ? "high" : "low");
    if (autom) {
        proto_kv_double(o, "w_low", b.w[0]);
        proto_kv_double(o, "w_high", b.w[1]);
        proto_kv_double(o, "ashman_d", b.ashman_d);
        proto_kv_long(o, "n", (long)b.n);
    }
    return rhd_ok_end(c);
}

static void kv_dwell(proto_out *o, const char *name, const rh_dwell_res *d)
{
    char k[64];
    snprintf(k, sizeof k, "n_%s", name);
    proto_kv_long(o, k, d->count);
    snprintf(k, sizeof k, "dwell_strain_%s", name);
    rhd_kv_meas(o, k, d->strain);
    snprintf(k, sizeof k, "dwell_strain_%s_err", name);
    rhd_kv_meas(o, k, d->strain_err);
    snprintf(k, sizeof k, "dwell_time_%s", name);
    rhd_kv_meas(o, k, d->time);
    snprintf(k, sizeof k, "dwell_time_%s_err", name);
    rhd_kv_meas(o, k, d->time_err);
    snprintf(k, sizeof k, "frac_%s", name);
    rhd_kv_meas(o, k, d->frac);
}

int rhd_cmd_get_switches(rhd_call *c)
{
    const rh_switch *w = &c->e->sw;
    if (!w->on) {
        snprintf(c->why, sizeof c->why, "no thresholds: set-switch first");
        return RH_ESTATE;
    }
    rh_switch_res r;
    rh_switch_result(w, &r);
    proto_out *o = c->out;
    proto_ok_begin(o);
    proto_kv_str(o, "on", rh_switch_var_name(w->var));
    proto_kv_double(o, "low", w->low);
    proto_kv_double(o, "high", w->high);
    proto_kv_str(o, "state", rh_switch_state_name(w->state));
    proto_kv_long(o, "switches", r.switches);
    proto_kv_long(o, "to_solid", r.to_solid);
    proto_kv_long(o, "to_fluid", r.to_fluid);
    rhd_kv_meas(o, "rate_strain", r.rate_strain);
    rhd_kv_meas(o, "rate_time", r.rate_time);
    kv_dwell(o, "solid", &r.solid);
    kv_dwell(o, "fluid", &r.fluid);
    rhd_kv_meas(o, "current_strain", r.current_strain);
    rhd_kv_meas(o, "current_time", r.current_time);
    proto_kv_double(o, "strain", r.strain);
    proto_kv_double(o, "time", r.time);
    return rhd_ok_end(c);
}

/* ---- hooks ---- */

static void kv_where(const rh_obs *ob, proto_out *o)
{
    proto_kv_long(o, "step", ob->step);
    proto_kv_double(o, "time", ob->time);
    proto_kv_double(o, "strain", ob->strain);
}

void rhd_stress_after_step(rhd_engine *e)
{
    const rh_prog *g = rh_sim_prog(e->sim);
    const rh_obs *ob = rh_sim_obs(e->sim);
    char buf[512];
    proto_out o;
    if (is_stress(g->kind) && g->ctrl.changed) {
        proto_out_init_fixed(&o, buf, sizeof buf);
        proto_event_begin(&o, "motor");
        proto_kv_str(&o, "state", rh_motor_name(g->ctrl.motor));
        kv_where(ob, &o);
        proto_kv_double(&o, "gdot", rh_ctrl_rate(&g->ctrl));
        proto_kv_double(&o, "target", g->ctrl.target);
        proto_kv_double(&o, "sxy_f", g->ctrl.sigma_f);
        proto_end(&o);
        rhd_engine_broadcast(e, &o);
    }
    rh_switch *w = &e->sw;
    if (w->on) {
        double v = w->var == RH_SW_RATE ? ob->gdot : ob->sxy;
        if (rh_switch_feed(w, ob->step, ob->strain, ob->time, v)) {
            proto_out_init_fixed(&o, buf, sizeof buf);
            proto_event_begin(&o, "switch");
            proto_kv_str(&o, "to", rh_switch_state_name(w->state));
            kv_where(ob, &o);
            proto_kv_str(&o, "on", rh_switch_var_name(w->var));
            proto_kv_double(&o, "value", w->ema);
            proto_kv_double(&o, "dwell_strain", w->left_strain);
            proto_kv_double(&o, "dwell_time", w->left_time);
            proto_end(&o);
            rhd_engine_broadcast(e, &o);
        }
    }
}

void rhd_stress_reset(rhd_engine *e)
{
    rh_switch_reset(&e->sw);
}

int rhd_stress_status(const rhd_engine *e, proto_out *o)
{
    const rh_prog *g = rh_sim_prog(e->sim);
    if (!e->prog_active || !is_stress(g->kind)) return 0;
    proto_kv_double(o, "target", g->ctrl.target);
    proto_kv_str(o, "motor", rh_motor_name(g->ctrl.motor));
    return proto_kv_double(o, "sxy_f", g->ctrl.sigma_f);
}
