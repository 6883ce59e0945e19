/* Commands that drive the sample: the shear rate, programmes (run, ramp-shear) and their
 * control (pause, resume, stop, wait). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "engine_hooks.h"
#include "error.h"

static void kv_prog(rhd_call *c, const rh_prog *g)
{
    proto_kv_str(c->out, "until", rhd_until_name(g->until));
    proto_kv_double(c->out, "amount", g->until == RH_UNTIL_EVER ? 0.0 : g->amount);
}

int rhd_cmd_set_rate(rhd_call *c)
{
    rhd_engine *e = c->e;
    double v;
    int rc = rhd_arg_double(c, 0, "gdot", -HUGE_VAL, HUGE_VAL, &v);
    if (rc < 0) return rc;
    if (e->prog_active && rh_sim_prog(e->sim)->kind != RH_PROG_RUN) {
        snprintf(c->why, sizeof c->why, "the programme (%s) sets the rate: stop it first",
                 rh_prog_name(rh_sim_prog(e->sim)->kind));
        return RH_EBUSY;
    }
    if ((rc = rh_sim_set_rate(e->sim, v, c->why, sizeof c->why)) < 0) return rc;
    rhd_engine_changed(e, "set-rate", 0);
    proto_ok_begin(c->out);
    proto_kv_double(c->out, "gdot", v);
    proto_kv_long(c->out, "reset", 1);
    return rhd_ok_end(c);
}

int rhd_cmd_ramp_shear(rhd_call *c)
{
    rhd_engine *e = c->e;
    const char *usage = "ramp-shear FROM TO strain=S|steps=K|time=T [lin|log]";
    rh_prog g;
    memset(&g, 0, sizeof g);
    g.kind = RH_PROG_RAMP;
    int rc = rhd_arg_double(c, 0, "from", -HUGE_VAL, HUGE_VAL, &g.from);
    if (rc == 0) rc = rhd_arg_double(c, 1, "to", -HUGE_VAL, HUGE_VAL, &g.to);
    if (rc < 0) return rc;
    if ((rc = rhd_arg_ramp_shape(c, 2, usage, &g.logramp)) < 0) return rc;
    if ((rc = rhd_prog_length(c, &g, RHD_LEN_REQUIRED, usage)) < 0) return rc;
    if (e->unstable) return rhd_refuse_unstable(c);
    int replaced = e->prog_active;
    if ((rc = rh_sim_prog_start(e->sim, &g, c->why, sizeof c->why)) < 0) return rc;
    rhd_engine_prog_started(e);
    rhd_engine_reset_stats(e);
    proto_ok_begin(c->out);
    proto_kv_str(c->out, "prog", "ramp");
    proto_kv_double(c->out, "from", g.from);
    proto_kv_double(c->out, "to", g.to);
    proto_kv_str(c->out, "mode", g.logramp ? "log" : "lin");
    kv_prog(c, &g);
    proto_kv_long(c->out, "replaced", replaced);
    proto_kv_long(c->out, "reset", 1);
    return rhd_ok_end(c);
}

int rhd_cmd_run(rhd_call *c)
{
    rhd_engine *e = c->e;
    const char *usage = "run strain=S|steps=K|time=T|forever";
    int forever = 0;
    if (c->req->argc == 1) {
        if (strcmp(c->req->argv[0], "forever") != 0) {
            snprintf(c->why, sizeof c->why, "'%.40s' is not forever (usage: %s)", c->req->argv[0],
                     usage);
            return RH_EINVAL;
        }
        forever = 1;
    }
    rh_prog g;
    memset(&g, 0, sizeof g);
    g.kind = RH_PROG_RUN;
    int rc = rhd_prog_length(c, &g, forever ? RHD_LEN_FOREVER : RHD_LEN_REQUIRED, usage);
    if (rc < 0) return rc;
    if (e->unstable) return rhd_refuse_unstable(c);
    rh_view v;
    rh_sim_view(e->sim, &v);
    if (g.until == RH_UNTIL_STRAIN && v.gdot == 0.0) {
        snprintf(c->why, sizeof c->why, "the shear rate is 0: a run of strain= would never end");
        return RH_ESTATE;
    }
    int replaced = e->prog_active;
    if ((rc = rh_sim_prog_start(e->sim, &g, c->why, sizeof c->why)) < 0) return rc;
    rhd_engine_prog_started(e);
    proto_ok_begin(c->out);
    proto_kv_str(c->out, "prog", "run");
    kv_prog(c, &g);
    proto_kv_double(c->out, "gdot", v.gdot);
    proto_kv_long(c->out, "replaced", replaced);
    proto_kv_long(c->out, "reset", 0);
    return rhd_ok_end(c);
}

int rhd_cmd_pause(rhd_call *c)
{
    if (!c->e->prog_active) {
        snprintf(c->why, sizeof c->why, "no programme to pause");
        return RH_ESTATE;
    }
    rhd_engine_pause(c->e);
    proto_ok_begin(c->out);
    proto_kv_str(c->out, "state", rhd_state_name(rhd_engine_state(c->e)));
    return rhd_ok_end(c);
}

int rhd_cmd_resume(rhd_call *c)
{
    if (!c->e->prog_active) {
        snprintf(c->why, sizeof c->why, "no programme to resume");
        return RH_ESTATE;
    }
    if (c->e->unstable) return rhd_refuse_unstable(c);
    rhd_engine_resume(c->e);
    proto_ok_begin(c->out);
    proto_kv_str(c->out, "state", rhd_state_name(rhd_engine_state(c->e)));
    return rhd_ok_end(c);
}

int rhd_cmd_stop(rhd_call *c)
{
    int stopped = rhd_engine_prog_end(c->e, "stop");
    proto_ok_begin(c->out);
    proto_kv_long(c->out, "stopped", stopped);
    proto_kv_str(c->out, "state", rhd_state_name(rhd_engine_state(c->e)));
    return rhd_ok_end(c);
}

static void wait_reply(const rhd_engine *e, proto_out *o, int finished)
{
    proto_ok_begin(o);
    proto_kv_long(o, "finished", finished);
    proto_kv_double(o, "time", rhd_engine_time(e));
    proto_kv_double(o, "strain", rhd_engine_strain(e));
    proto_kv_long(o, "step", rhd_engine_step(e));
    proto_end(o);
}

int rhd_cmd_wait(rhd_call *c)
{
    rhd_engine *e = c->e;
    if (!e->prog_active) {
        wait_reply(e, c->out, 1);
        return 0;
    }
    if (e->unstable) {
        snprintf(c->why, sizeof c->why, "the sample is unstable: %s", e->trouble);
        return RH_EUNSTABLE;
    }
    if (e->paused) {
        snprintf(c->why, sizeof c->why, "the programme is paused: resume it first");
        return RH_ESTATE;
    }
    rhd_engine_wait(e, c->peer);
    c->deferred = 1;
    return 0;
}

/* The engine's hook (engine_hooks.h): the answer to a wait when the programme ends. */
void rhd_drive_wait_reply(const rhd_engine *e, proto_out *o, int finished, int unstable)
{
    if (unstable)
        proto_err(o, rh_err_word(RH_EUNSTABLE), "the sample became unstable at step %ld: %s",
                  rhd_engine_step(e), e->trouble);
    else
        wait_reply(e, o, finished);
}
