/* Commands about the sample itself: its size, area fraction, parameters, preparation and
 * status. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "error.h"

int rhd_check_max_n(rhd_call *c, long n)
{
    long max = c->e->cfg ? c->e->cfg->max_n : 0;
    if (max <= 0 || n <= max) return 0;
    snprintf(c->why, sizeof c->why,
             "n=%ld is above this daemon's limit of %ld disks (rheod --max-n; about 260 bytes "
             "of memory a disk)",
             n, max);
    return RH_ERANGE;
}

static int kv_state(rhd_call *c)
{
    return proto_kv_str(c->out, "state", rhd_state_name(rhd_engine_state(c->e)));
}

/* Replaces the sample by an unprepared one with parameters np (what a change of a
 * parameter of scope RH_PARAM_PREPARE means); the shear rate and threads carry over. */
static int renew_sample(rhd_call *c, const rh_params *np)
{
    rh_sim *fresh;
    int rc = rh_sim_new(&fresh, np, c->why, sizeof c->why);
    if (rc < 0) return rc;
    rh_view v;
    rh_sim_view(c->e->sim, &v);
    char why[128];
    rh_sim_set_rate(fresh, v.gdot, why, sizeof why);
    rhd_engine_replace_sim(c->e, fresh);
    return 0;
}

/* Validates every pair on a copy of the parameters first, so that either all take effect
 * or none does.  Parameters of scope RH_PARAM_PREPARE make a new empty sample; the others
 * are applied to the live one (phi through rh_sim_set_phi, the only one that can still fail
 * on a prepared sample, and so first). */
static int set_params(rhd_call *c, int n0, const char *const *keys0, const char *const *vals0,
                      const char *cause)
{
    rhd_engine *e = c->e;
    rh_params np = *rh_sim_params(e->sim);
    /* `preset=NAME` stands for its keys (core/model/include/params.h), each set with its own rules
     * and in its place: keys after it override the preset's, keys before it are overridden */
    enum { MAXK = PROTO_MAX_WORDS + 16 };
    const char *keys[MAXK], *vals[MAXK];
    char pvals[16][64];
    int n = 0, prep = 0, phi = -1, preset = -1;
    for (int i = 0; i < n0; i++) {
        int rc = rh_params_set(&np, keys0[i], vals0[i], c->why, sizeof c->why);
        if (rc < 0) return rc;
        if (strcmp(keys0[i], "preset") == 0) {
            int q = 0;
            preset = i;
            for (const char *const *k = rh_params_preset_keys(); *k && q < 16 && n < MAXK;
                 k++, q++) {
                rh_params_get(&np, rh_params_find(*k), pvals[q], sizeof pvals[q]);
                if (rh_params_find(*k)->scope == RH_PARAM_PREPARE) prep = 1;
                keys[n] = *k, vals[n++] = pvals[q];
            }
            continue;
        }
        const rh_param_desc *d = rh_params_find(keys0[i]);
        if (d->scope == RH_PARAM_PREPARE) prep = 1;
        if (strcmp(keys0[i], "phi") == 0) phi = n;
        if (n < MAXK) keys[n] = keys0[i], vals[n++] = vals0[i];
    }
    int rc = rh_params_check(&np, c->why, sizeof c->why);
    if (rc < 0) return rc;
    if ((rc = rhd_check_max_n(c, np.n)) < 0) return rc;
    if (prep) {
        if ((rc = renew_sample(c, &np)) < 0) return rc;
    } else {
        if (phi >= 0 && (rc = rh_sim_set_phi(e->sim, np.phi, c->why, sizeof c->why)) < 0) return rc;
        for (int i = 0; i < n; i++) {
            if (i == phi) continue;
            rc = rh_sim_set_param(e->sim, keys[i], vals[i], c->why, sizeof c->why);
            if (rc < 0) {
                size_t len = strlen(c->why);
                snprintf(c->why + len, sizeof c->why - len,
                         " (after validation: the keys before '%s' are set)", keys[i]);
                return rc;
            }
        }
    }
    int stopped = rhd_engine_changed(e, cause, 0);
    proto_ok_begin(c->out);
    const rh_params *now = rh_sim_params(e->sim);
    for (int i = 0; i < n0; i++) { /* the keys as given, a preset's in its place, once each */
        if (i == preset) {
            proto_kv_str(c->out, "preset", rh_params_preset_of(now));
            for (const char *const *k = rh_params_preset_keys(); *k; k++) {
                int named = 0; /* given by name too: printed in that place */
                for (int j = 0; j < n0; j++)
                    named |= strcmp(keys0[j], *k) == 0;
                if (named) continue;
                char val[64];
                rh_params_get(now, rh_params_find(*k), val, sizeof val);
                proto_kv_str(c->out, *k, val);
            }
            continue;
        }
        char val[64];
        rh_params_get(now, rh_params_find(keys0[i]), val, sizeof val);
        proto_kv_str(c->out, keys0[i], val);
    }
    kv_state(c);
    proto_kv_long(c->out, "reset", 1);
    proto_kv_long(c->out, "stopped", stopped);
    /* beyond the time step docs/performance.md advises, the means are biased (0.35 t_c) and
     * later unstable (0.47 t_c): said at every change while it lasts, never refused */
    const double adv = rh_dt_advised(rh_sim_params(e->sim));
    if (rh_sim_params(e->sim)->dt > adv) {
        proto_kv_str(c->out, "warning", "dt_above_advised");
        proto_kv_double(c->out, "dt_advised", adv);
    }
    return rhd_ok_end(c);
}

int rhd_cmd_set_n(rhd_call *c)
{
    const rh_param_desc *d = rh_params_find("n");
    double v;
    int rc = rhd_arg_double(c, 0, "n", d->min, d->max, &v);
    if (rc < 0) return rc;
    if (v != floor(v)) {
        snprintf(c->why, sizeof c->why, "n=%.17g is not a whole number", v);
        return RH_EINVAL;
    }
    char val[32];
    snprintf(val, sizeof val, "%ld", (long)v);
    const char *keys[] = {"n"}, *vals[] = {val};
    return set_params(c, 1, keys, vals, "set-n");
}

int rhd_cmd_set_phi(rhd_call *c)
{
    const rh_param_desc *d = rh_params_find("phi");
    double v;
    int rc = rhd_arg_double(c, 0, "phi", d->min, d->max, &v);
    if (rc < 0) return rc;
    if ((rc = rh_sim_set_phi(c->e->sim, v, c->why, sizeof c->why)) < 0) return rc;
    int stopped = rhd_engine_changed(c->e, "set-phi", 0);
    rh_view view;
    rh_sim_view(c->e->sim, &view);
    proto_ok_begin(c->out);
    proto_kv_double(c->out, "phi", rh_sim_params(c->e->sim)->phi);
    proto_kv_double(c->out, "L", rh_sim_prepared(c->e->sim) ? view.L : 0.0);
    kv_state(c);
    proto_kv_long(c->out, "reset", 1);
    proto_kv_long(c->out, "stopped", stopped);
    return rhd_ok_end(c);
}

int rhd_cmd_set_param(rhd_call *c)
{
    const proto_req *r = c->req;
    if (r->nkv == 0) {
        snprintf(c->why, sizeof c->why, "usage: set-param KEY=VALUE ... (see get-param)");
        return RH_EINVAL;
    }
    return set_params(c, r->nkv, r->keys, r->vals, "set-param");
}

int rhd_cmd_get_param(rhd_call *c)
{
    const proto_req *r = c->req;
    const rh_params *p = rh_sim_params(c->e->sim);
    char val[64];
    for (int i = 0; i < r->argc; i++) {
        if (!rh_params_find(r->argv[i]) && strcmp(r->argv[i], "preset") != 0) {
            snprintf(c->why, sizeof c->why, "unknown parameter '%.40s'", r->argv[i]);
            return RH_EINVAL;
        }
        /* a reply has each key once, as a request must (the parser refuses duplicate keys) */
        for (int k = 0; k < i; k++)
            if (strcmp(r->argv[k], r->argv[i]) == 0) {
                snprintf(c->why, sizeof c->why, "parameter '%.40s' named twice", r->argv[i]);
                return RH_EINVAL;
            }
    }
    proto_ok_begin(c->out);
    if (r->argc == 0) {
        for (const rh_param_desc *d = rh_params_table(); d->name; d++) {
            rh_params_get(p, d, val, sizeof val);
            proto_kv_str(c->out, d->name, val);
        }
        proto_kv_str(c->out, "preset", rh_params_preset_of(p));
    }
    for (int i = 0; i < r->argc; i++) {
        if (strcmp(r->argv[i], "preset") == 0) {
            proto_kv_str(c->out, "preset", rh_params_preset_of(p));
            continue;
        }
        rh_params_get(p, rh_params_find(r->argv[i]), val, sizeof val);
        proto_kv_str(c->out, r->argv[i], val);
    }
    return rhd_ok_end(c);
}

int rhd_cmd_prepare(rhd_call *c)
{
    rhd_engine *e = c->e;
    int rc = rh_sim_prepare(e->sim, c->why, sizeof c->why);
    if (rc < 0) return rc;
    int stopped = rhd_engine_changed(e, "prepare", 1);
    rh_view v;
    rh_sim_view(e->sim, &v);
    proto_ok_begin(c->out);
    proto_kv_long(c->out, "n", v.n);
    proto_kv_double(c->out, "phi", rh_sim_params(e->sim)->phi);
    proto_kv_double(c->out, "L", v.L);
    kv_state(c);
    proto_kv_long(c->out, "reset", 1);
    proto_kv_long(c->out, "stopped", stopped);
    return rhd_ok_end(c);
}

static const char *until_name(const rh_prog *g)
{
    static const char *const names[] = {"steps", "strain", "time", "forever"};
    if (g->kind == RH_PROG_IDLE) return "none";
    return g->until >= 0 && g->until <= RH_UNTIL_EVER ? names[g->until] : "?";
}

int rhd_cmd_status(rhd_call *c)
{
    return rhd_status_write(c->e, c->out, "none", (long)((uv_hrtime() - c->e->msg_posted) / 1000));
}

int rhd_status_write(rhd_engine *e, proto_out *o, const char *busy, long queued_us)
{
    int state = rhd_engine_state(e);
    const rh_prog *g = rh_sim_prog(e->sim);
    rh_view v;
    rh_sim_view(e->sim, &v);
    proto_ok_begin(o);
    proto_kv_str(o, "state", rhd_state_name(state));
    proto_kv_long(o, "n", rh_sim_params(e->sim)->n);
    proto_kv_double(o, "phi", rh_sim_params(e->sim)->phi);
    proto_kv_double(o, "L", state == RHD_EMPTY ? 0.0 : v.L);
    proto_kv_double(o, "time", rhd_engine_time(e));
    proto_kv_double(o, "strain", rhd_engine_strain(e));
    proto_kv_double(o, "gdot", v.gdot);
    proto_kv_str(o, "prog", !e->prog_active ? "idle" : rh_prog_name(g->kind));
    proto_kv_str(o, "until", e->prog_active ? until_name(g) : "none");
    proto_kv_double(o, "amount", e->prog_active && g->until != RH_UNTIL_EVER ? g->amount : 0.0);
    proto_kv_double(o, "done", e->prog_active ? rh_sim_prog_done(e->sim) : 0.0);
    proto_kv_long(o, "clients", atomic_load(&e->q->nclients));
    proto_kv_long(o, "subscribers", rhd_engine_subscribers(e));
    long waiters = 0, stalled = 0;
    for (const rhd_peer *p = e->peers; p; p = p->next)
        waiters += p->waiting, stalled += p->stalled;
    proto_kv_long(o, "stalled", stalled);
    proto_kv_long(o, "waiters", waiters);
    proto_kv_long(o, "threads", e->threads);
    rhd_files_status(e, o);  /* record= record_samples= */
    rhd_stress_status(e, o); /* target motor sxy_f, under stress control only */
    proto_kv_str(o, "busy", busy);
    /* how long this command waited for the simulation thread (held behind a wait: longer) */
    proto_kv_long(o, "queued_us", queued_us);
    if (state == RHD_UNSTABLE) {
        char reason[300];
        rhd_as_value(reason, sizeof reason, e->trouble);
        proto_kv_str(o, "reason", reason);
    }
    proto_kv_long(o, "step", rhd_engine_step(e));
    return proto_end(o);
}
