/* The command table, the engine's hook table, the dispatcher and the small helpers every
 * handler uses. */
#include "commands.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine_hooks.h"
#include "error.h"
#include "log.h"

const char *const RHD_ANY_KEY[] = {"*", NULL};

static const char *const k_length[] = {"strain", "steps", "time", NULL};
static const char *const k_sub[] = {"every", "dstrain", NULL};
static const char *const k_hist[] = {"bins", "window", NULL};
static const char *const k_series[] = {"every", NULL};
static const char *const k_record[] = {"every", "what", NULL};
static const char *const k_corr[] = {"every", "bins", "width", NULL};
static const char *const k_getcorr[] = {"xmin", NULL};
static const char *const k_stress[] = {"strain", "steps", "time", "tau", "gamma", "max", NULL};
static const char *const k_osc[] = {"amplitude", "freq", "cycles", "skip", NULL};
static const char *const k_export[] = {"input", NULL};
static const char *const k_switch[] = {"low", "high", "on", "smooth", "window", NULL};

/* clang-format off */
static const rhd_cmd table[] = {
    /* session */
    {"help", 0, 1, NULL, 0, rhd_cmd_help, "[COMMAND]",
     "list the commands, or describe one"},
    {"quit", 0, 0, NULL, 0, rhd_cmd_quit, "",
     "close this connection (the daemon goes on)"},
    {"auth", 0, 1, NULL, 0, rhd_cmd_auth, "TOKEN",
     "authenticate a TCP connection with the daemon's token (before any other command)"},
    {"shutdown", 0, 0, NULL, 0, rhd_cmd_shutdown, "",
     "stop the daemon after this step, as on SIGTERM"},
    /* the sample */
    {"status", 0, 0, NULL, 0, rhd_cmd_status, "",
     "state of the sample, the programme and the connections"},
    {"set-n", 1, 1, NULL, 0, rhd_cmd_set_n, "N",
     "number of disks; the sample becomes empty until the next prepare"},
    {"set-phi", 1, 1, NULL, 0, rhd_cmd_set_phi, "PHI",
     "area fraction; a prepared sample is rescaled and relaxed in place"},
    {"set-param", 0, 0, RHD_ANY_KEY, 0, rhd_cmd_set_param, "KEY=VALUE ...",
     "set model parameters, all or none"},
    {"get-param", 0, PROTO_MAX_WORDS - 1, NULL, 0, rhd_cmd_get_param, "[KEY ...]",
     "model parameters (all, or the ones named)"},
    {"prepare", 0, 0, NULL, 0, rhd_cmd_prepare, "",
     "make a new random configuration from the seed at the current phi"},
    /* driving */
    {"set-rate", 1, 1, NULL, 0, rhd_cmd_set_rate, "GDOT",
     "shear rate of the driving (takes effect at the next step)"},
    {"ramp-shear", 2, 3, k_length, RHD_CMD_SAMPLE, rhd_cmd_ramp_shear,
     "FROM TO strain=S|steps=K|time=T [lin|log]",
     "start a programme that ramps the rate from FROM to TO"},
    {"run", 0, 1, k_length, RHD_CMD_SAMPLE, rhd_cmd_run, "strain=S|steps=K|time=T|forever",
     "start a programme at the current rate"},
    {"pause", 0, 0, NULL, 0, rhd_cmd_pause, "",
     "suspend the programme (it is kept)"},
    {"resume", 0, 0, NULL, 0, rhd_cmd_resume, "",
     "continue a paused programme"},
    {"stop", 0, 0, NULL, 0, rhd_cmd_stop, "",
     "end the programme"},
    {"wait", 0, 0, NULL, 0, rhd_cmd_wait, "",
     "reply when the programme has ended (this connection's later commands wait too)"},
    /* measurement */
    {"get-stress", 0, 0, NULL, RHD_CMD_SAMPLE, rhd_cmd_get_stress, "",
     "stress statistics since the last reset, and the current stress"},
    {"get-energy", 0, 0, NULL, RHD_CMD_SAMPLE, rhd_cmd_get_energy, "",
     "current energies, and power and dissipation rates since the last reset"},
    {"reset-stats", 0, 0, NULL, RHD_CMD_SAMPLE, rhd_cmd_reset_stats, "",
     "forget the statistics collected so far"},
    {"subscribe", 1, 1, k_sub, 0, rhd_cmd_subscribe, "STREAM every=K|dstrain=X",
     "stream data records (stress, energy, control) to this connection"},
    {"unsubscribe", 0, 1, NULL, 0, rhd_cmd_unsubscribe, "[STREAM]",
     "end one stream, or all of this connection's"},
    /* files (in the data directory) */
    {"record", 1, 2, k_record, 0, rhd_cmd_record,
     "start FILE [every=K] [what=stress,energy,positions,velocities,contacts|all] | stop",
     "record the run to an H5MD file, or stop recording"},
    {"save", 1, 1, NULL, RHD_CMD_SAMPLE, rhd_cmd_save, "FILE",
     "write a checkpoint of the sample, its programme, statistics and switch detector"},
    {"load", 1, 1, NULL, 0, rhd_cmd_load, "FILE",
     "replace the sample by a checkpoint's (the running one stays if that fails)"},
    {"export-lammps", 1, 1, k_export, RHD_CMD_SAMPLE, rhd_cmd_export_lammps,
     "FILE [input=FILE2]",
     "write the configuration as a LAMMPS data file (and a LAMMPS input for rheod's model)"},
    {"import-lammps", 1, 1, NULL, 0, rhd_cmd_import_lammps, "FILE",
     "take the configuration, N and the shear offset from a LAMMPS data file"},
    /* stress control, oscillation, switching (cmd_stress.c) */
    {"set-stress", 1, 1, k_stress, RHD_CMD_SAMPLE, rhd_cmd_set_stress,
     "SIGMA [strain=S|steps=K|time=T] [tau=T] [gamma=G] [max=R]",
     "start a programme under stress control: the rate follows the target SIGMA"},
    {"ramp-stress", 2, 3, k_stress, RHD_CMD_SAMPLE, rhd_cmd_ramp_stress,
     "FROM TO strain=S|steps=K|time=T [lin|log] [tau=T] [gamma=G] [max=R]",
     "start a programme under stress control with the target ramped from FROM to TO"},
    {"oscillate", 0, 0, k_osc, RHD_CMD_SAMPLE, rhd_cmd_oscillate,
     "amplitude=GAMMA0 freq=OMEGA cycles=K [skip=N]",
     "start an oscillatory shear gamma0 sin(omega t) for K cycles"},
    {"get-moduli", 0, 0, NULL, 0, rhd_cmd_get_moduli, "",
     "storage and loss moduli G', G'' of the last oscillation, and its harmonics"},
    {"set-switch", 0, 2, k_switch, 0, rhd_cmd_set_switch,
     "low=X high=Y|auto|off [on=sxy|rate] [smooth=K] [window=N] [lin]",
     "thresholds of the solid/fluid switching detector (events switch)"},
    {"get-switches", 0, 0, NULL, 0, rhd_cmd_get_switches, "",
     "switching counts and dwell statistics of both states since the last reset"},
    /* analysis */
    {"set-series", 0, 0, k_series, 0, rhd_cmd_set_series, "every=K",
     "series entries (for get-hist) average K steps from now on; the series restart"},
    {"get-hist", 0, 2, k_hist, RHD_CMD_SAMPLE, rhd_cmd_get_hist,
     "[sxy|p|rate] [bins=K] [window=N] [lin|log]",
     "distribution of a series since the last reset, with its bimodality (table)"},
    {"corr-start", 0, 0, k_corr, RHD_CMD_SAMPLE, rhd_cmd_corr_start,
     "[every=K] [bins=B] [width=W]",
     "sample the velocity correlation C_v(x) every K steps from now on"},
    {"corr-stop", 0, 0, NULL, 0, rhd_cmd_corr_stop, "",
     "stop sampling the velocity correlation"},
    {"get-corr", 0, 0, k_getcorr, RHD_CMD_SAMPLE, rhd_cmd_get_corr, "[xmin=X]",
     "C_v(x) since the last reset, with the fitted length xi (table)"},
    {NULL, 0, 0, NULL, 0, NULL, NULL, NULL},
};
/* clang-format on */

const rhd_cmd *rhd_commands(void)
{
    return table;
}

const rhd_cmd *rhd_command_find(const char *name)
{
    for (const rhd_cmd *c = table; c->name; c++)
        if (strcmp(c->name, name) == 0) return c;
    return NULL;
}

/* The engine's hooks (engine_hooks.h), in the order the engine calls them. */
static const rhd_hook hooks[] = {
    {.name = "stress", .after_step = rhd_stress_after_step, .stats_reset = rhd_stress_reset},
    {.name = "files",
     .after_step = rhd_files_after_step,
     .idle = rhd_files_idle,
     .shutdown = rhd_files_shutdown},
    {.name = "drive", .wait_reply = rhd_drive_wait_reply},
    {.name = NULL},
};

const rhd_hook *rhd_hooks(void)
{
    return hooks;
}

/* ---- dispatch ---- */

static void send_reply(rhd_engine *e, rhd_peer *peer, const proto_out *o)
{
    rhd_engine_send(e, peer->id, RHD_OUT_REPLY, o->buf, o->len);
}

void rhd_reply_error(rhd_engine *e, rhd_peer *peer, int code, const char *msg)
{
    proto_out *o = &e->out;
    proto_out_reset(o);
    proto_err(o, rh_err_word(code), "%s", msg && *msg ? msg : rh_err_msg(code));
    send_reply(e, peer, o);
}

static int arity_error(rhd_call *c, const rhd_cmd *cmd)
{
    snprintf(c->why, sizeof c->why, "usage: %s%s%s", cmd->name, *cmd->usage ? " " : "", cmd->usage);
    return RH_EINVAL;
}

static int check_request(rhd_call *c, const rhd_cmd *cmd)
{
    const proto_req *r = c->req;
    if (r->argc < cmd->min_args || r->argc > cmd->max_args) return arity_error(c, cmd);
    if (cmd->keys != RHD_ANY_KEY && proto_check_keys(r, cmd->keys, c->why, sizeof c->why) < 0) {
        size_t n = strlen(c->why);
        snprintf(c->why + n, sizeof c->why - n, " (usage: %s%s%s)", cmd->name,
                 *cmd->usage ? " " : "", cmd->usage);
        return RH_EINVAL;
    }
    if ((cmd->flags & RHD_CMD_SAMPLE) && !rh_sim_prepared(c->e->sim)) {
        snprintf(c->why, sizeof c->why, "no sample: run `prepare` first");
        return RH_ESTATE;
    }
    return 0;
}

void rhd_dispatch(rhd_engine *e, rhd_peer *peer, const char *line, size_t len)
{
    proto_req *req = &e->req;
    proto_out *o = &e->out;
    proto_out_reset(o);
    rhd_files_command(e, line, len); /* the session's log, before `record start` runs */
    int rc = proto_parse(line, len, req);
    if (rc == PROTO_EMPTY) rc = RH_EINVAL; /* the loop drops blank lines; be safe anyway */
    if (rc < 0) {
        rhd_reply_error(e, peer, rc, req->why);
        rhd_log_err(peer->id, o->buf, o->len, line, len, NULL);
        return;
    }
    const rhd_cmd *cmd = rhd_command_find(req->name);
    if (!cmd) {
        proto_err(o, rh_err_word(RH_EUNKNOWN), "unknown command '%.40s' (try help)", req->name);
        send_reply(e, peer, o);
        rhd_log_err(peer->id, o->buf, o->len, line, len, NULL);
        return;
    }
    rhd_call c = {.e = e, .peer = peer, .req = req, .out = o};
    rc = check_request(&c, cmd);
    if (rc == 0) rc = cmd->fn(&c);
    if (c.deferred) return;
    if (rc == 0 && o->overflow) {
        rc = RH_ENOMEM;
        snprintf(c.why, sizeof c.why, "reply too large");
    }
    if (rc < 0) {
        proto_out_reset(o);
        proto_err(o, rh_err_word(rc), "%s", c.why[0] ? c.why : rh_err_msg(rc));
        rhd_log_err(peer->id, o->buf, o->len, line, len, NULL);
    }
    send_reply(e, peer, o);
    if (c.close_after) rhd_engine_close_peer(e, peer);
    if (c.exit_after) rhd_engine_request_exit(e);
}

/* ---- helpers ---- */

int rhd_kv_meas(proto_out *o, const char *key, double v)
{
    return isfinite(v) ? proto_kv_double(o, key, v) : 0;
}

int rhd_ok_end(rhd_call *c)
{
    proto_kv_long(c->out, "step", rhd_engine_step(c->e));
    return proto_end(c->out);
}

static int number_error(rhd_call *c, int rc, const char *what, const char *text)
{
    /* out of a double's range either way: too large (overflow) or, a non-zero literal, too
     * close to zero to be anything but zero (underflow) */
    if (rc == RH_ERANGE && fabs(strtod(text, NULL)) < 1.0)
        snprintf(c->why, sizeof c->why, "%s: '%.40s' underflows a double (it rounds to 0)", what,
                 text);
    else if (rc == RH_ERANGE)
        snprintf(c->why, sizeof c->why, "%s: '%.40s' overflows a double", what, text);
    else
        snprintf(c->why, sizeof c->why, "%s: '%.40s' is not a number", what, text);
    return rc;
}

/* Quotes the number as the client wrote it, the range as %g. */
static int range_error(rhd_call *c, const char *what, const char *text, double lo, double hi,
                       int lo_open)
{
    snprintf(c->why, sizeof c->why, "%s=%.40s outside %c%g, %g]", what, text, lo_open ? '(' : '[',
             lo, hi);
    return RH_ERANGE;
}

int rhd_arg_ramp_shape(rhd_call *c, int idx, const char *usage, int *logramp)
{
    *logramp = 0;
    if (idx >= c->req->argc) return 0;
    const char *mode = c->req->argv[idx];
    if (strcmp(mode, "log") != 0 && strcmp(mode, "lin") != 0) {
        snprintf(c->why, sizeof c->why, "'%.40s' is neither lin nor log (usage: %s)", mode, usage);
        return RH_EINVAL;
    }
    *logramp = strcmp(mode, "log") == 0;
    return 0;
}

int rhd_arg_double(rhd_call *c, int idx, const char *what, double lo, double hi, double *out)
{
    if (idx >= c->req->argc) {
        snprintf(c->why, sizeof c->why, "%s missing", what);
        return RH_EINVAL;
    }
    int rc = proto_arg_double(c->req, idx, out);
    if (rc < 0) return number_error(c, rc, what, c->req->argv[idx]);
    if (!(*out >= lo && *out <= hi)) return range_error(c, what, c->req->argv[idx], lo, hi, 0);
    return 0;
}

static int key_number(rhd_call *c, const char *key, double lo, double hi, int lo_open, double *out,
                      int *found)
{
    double v;
    int got;
    int rc = proto_get_double(c->req, key, &v, &got);
    if (found) *found = got;
    if (!got) return 0;
    if (rc < 0) return number_error(c, rc, key, proto_get(c->req, key));
    if (!(lo_open ? v > lo : v >= lo) || !(v <= hi))
        return range_error(c, key, proto_get(c->req, key), lo, hi, lo_open);
    *out = v;
    return 0;
}

int rhd_key_double(rhd_call *c, const char *key, double lo, double hi, double *out, int *found)
{
    return key_number(c, key, lo, hi, 0, out, found);
}

int rhd_key_positive(rhd_call *c, const char *key, double hi, double *out, int *found)
{
    return key_number(c, key, 0.0, hi, 1, out, found);
}

int rhd_key_count(rhd_call *c, const char *key, double lo, double hi, long *out, int *found)
{
    double v = 0;
    int got;
    int rc = key_number(c, key, lo, hi, 0, &v, &got);
    if (found) *found = got;
    if (rc < 0 || !got) return rc;
    if (v != floor(v)) {
        snprintf(c->why, sizeof c->why, "%s=%.40s is not a whole number", key,
                 proto_get(c->req, key));
        return RH_EINVAL;
    }
    *out = (long)v;
    return 0;
}

int rhd_one_key(rhd_call *c, const char *const *keys, int *which)
{
    *which = -1;
    for (int i = 0; keys[i]; i++) {
        if (!proto_get(c->req, keys[i])) continue;
        if (*which >= 0) {
            snprintf(c->why, sizeof c->why, "give only one of %s= and %s=", keys[*which], keys[i]);
            return RH_EINVAL;
        }
        *which = i;
    }
    return 0;
}

/* ---- programmes ---- */

/* Limits of a programme's length (the core only asks for a positive finite one). */
#define MAX_STEPS  1e15
#define MAX_STRAIN 1e9
#define MAX_TIME   1e12

int rhd_prog_length(rhd_call *c, rh_prog *g, int mode, const char *usage)
{
    int which;
    int rc = rhd_one_key(c, k_length, &which);
    if (rc < 0) return rc;
    if (which < 0 ? mode == RHD_LEN_REQUIRED : mode == RHD_LEN_FOREVER) {
        snprintf(c->why, sizeof c->why, "usage: %s", usage);
        return RH_EINVAL;
    }
    if (which < 0) {
        g->until = RH_UNTIL_EVER;
        return 0;
    }
    double v = 0;
    long n = 0;
    switch (which) {
    case 0:
        g->until = RH_UNTIL_STRAIN;
        rc = rhd_key_positive(c, "strain", MAX_STRAIN, &v, NULL);
        break;
    case 1:
        g->until = RH_UNTIL_STEPS;
        rc = rhd_key_count(c, "steps", 1, MAX_STEPS, &n, NULL);
        v = (double)n;
        break;
    default:
        g->until = RH_UNTIL_TIME;
        rc = rhd_key_positive(c, "time", MAX_TIME, &v, NULL);
    }
    g->amount = v;
    return rc;
}

const char *rhd_until_name(int until)
{
    static const char *const names[] = {"steps", "strain", "time", "forever"};
    return until >= 0 && until <= RH_UNTIL_EVER ? names[until] : "?";
}

int rhd_refuse_unstable(rhd_call *c)
{
    snprintf(c->why, sizeof c->why,
             "the sample is unstable (%s): change something first (set-param dt=..., "
             "set-rate, prepare)",
             c->e->trouble);
    return RH_ESTATE;
}
