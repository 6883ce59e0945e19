/* Commands that report what the sample does: statistics since the last reset, the
 * instantaneous values, and the data streams. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "error.h"
#include "streams.h"

static void kv_est(proto_out *o, const char *key, const rh_estimate *est)
{
    char err_key[64];
    snprintf(err_key, sizeof err_key, "%s_err", key);
    rhd_kv_meas(o, key, est->mean);
    rhd_kv_meas(o, err_key, est->err);
}

int rhd_cmd_get_stress(rhd_call *c)
{
    rhd_engine *e = c->e;
    rh_stress_report r;
    rh_meas_stress(e->meas, e->sim, &r);
    const rh_obs *ob = rh_sim_obs(e->sim);
    int now = rhd_engine_obs_valid(e);
    proto_out *o = c->out;
    proto_ok_begin(o);
    kv_est(o, "sxy", &r.sxy);
    kv_est(o, "p", &r.p);
    rhd_kv_meas(o, "eta", r.eta);
    rhd_kv_meas(o, "eta_err", r.eta_err);
    kv_est(o, "mu_eff", &r.mu_eff);
    proto_kv_long(o, "samples", r.samples);
    /* the window is taken here: rh_meas's own reads a stale rh_sim_obs() after prepare */
    proto_kv_double(o, "strain", rhd_engine_strain(e) - e->stats_strain0);
    if (now) {
        rhd_kv_meas(o, "sxy_now", ob->sxy);
        rhd_kv_meas(o, "p_now", ob->p);
        rhd_kv_meas(o, "n1_now", ob->n1);
    }
    kv_est(o, "n1", &r.n1);
    kv_est(o, "rate", &r.rate);
    proto_kv_long(o, "block", r.sxy.block);
    proto_kv_long(o, "reliable", r.sxy.reliable);
    rhd_kv_meas(o, "sxy_tau", r.sxy.tau);
    proto_kv_long(o, "mu_eff_reliable", r.mu_eff.reliable);
    proto_kv_long(o, "steady", r.steady);
    rhd_kv_meas(o, "drift", r.drift);
    rhd_kv_meas(o, "drift_err", r.drift_err);
    proto_kv_long(o, "now", now);
    return rhd_ok_end(c);
}

int rhd_cmd_get_energy(rhd_call *c)
{
    rhd_engine *e = c->e;
    rh_energy_report r;
    rh_meas_energy(e->meas, e->sim, &r);
    int now = rhd_engine_obs_valid(e);
    proto_out *o = c->out;
    proto_ok_begin(o);
    if (now) {
        rhd_kv_meas(o, "ekin", r.ekin);
        rhd_kv_meas(o, "erot", r.erot);
        rhd_kv_meas(o, "eel", r.eel);
        rhd_kv_meas(o, "etot", r.etot);
    }
    kv_est(o, "power", &r.power);
    kv_est(o, "diss_drag", &r.diss_drag);
    kv_est(o, "diss_dashpot", &r.diss_dashpot);
    kv_est(o, "diss_fric", &r.diss_fric);
    proto_kv_long(o, "samples", r.samples);
    kv_est(o, "z", &r.z);
    kv_est(o, "frac_slide", &r.frac_slide);
    kv_est(o, "dv2", &r.dv2);
    rhd_kv_meas(o, "eta_diss", r.eta_diss);
    rhd_kv_meas(o, "budget", r.budget);
    proto_kv_long(o, "now", now);
    return rhd_ok_end(c);
}

int rhd_cmd_reset_stats(rhd_call *c)
{
    rhd_engine_reset_stats(c->e);
    proto_ok_begin(c->out);
    proto_kv_long(c->out, "reset", 1);
    return rhd_ok_end(c);
}

static int no_stream(rhd_call *c, const char *name)
{
    char list[128] = "";
    for (const rhd_stream *st = rhd_streams(); st->name; st++) {
        strncat(list, " ", sizeof list - strlen(list) - 1);
        strncat(list, st->name, sizeof list - strlen(list) - 1);
    }
    snprintf(c->why, sizeof c->why, "no stream '%.40s' (streams:%s)", name, list);
    return RH_EINVAL;
}

int rhd_cmd_subscribe(rhd_call *c)
{
    static const char *const k_sub[] = {"every", "dstrain", NULL};
    const char *name = c->req->argv[0];
    int k = rhd_stream_find(name);
    if (k < 0) return no_stream(c, name);
    int which;
    int rc = rhd_one_key(c, k_sub, &which);
    if (rc < 0) return rc;
    long every = 0;
    double dstrain = 0;
    if (which < 0) {
        snprintf(c->why, sizeof c->why, "usage: subscribe STREAM every=K|dstrain=X");
        return RH_EINVAL;
    }
    if (which == 0)
        rc = rhd_key_count(c, "every", 1, 1e9, &every, NULL);
    else
        rc = rhd_key_positive(c, "dstrain", 1e9, &dstrain, NULL);
    if (rc < 0) return rc;
    rhd_engine_subscribe(c->e, c->peer, k, every, dstrain);
    proto_ok_begin(c->out);
    proto_kv_str(c->out, "stream", rhd_streams()[k].name);
    if (every)
        proto_kv_long(c->out, "every", every);
    else
        proto_kv_double(c->out, "dstrain", dstrain);
    return rhd_ok_end(c);
}

int rhd_cmd_unsubscribe(rhd_call *c)
{
    int only = -1;
    if (c->req->argc == 1 && (only = rhd_stream_find(c->req->argv[0])) < 0)
        return no_stream(c, c->req->argv[0]);
    long n = rhd_engine_unsubscribe(c->e, c->peer, only);
    proto_ok_begin(c->out);
    proto_kv_long(c->out, "unsubscribed", n);
    return rhd_ok_end(c);
}
