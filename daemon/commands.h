/* rheod's commands: one static table (commands.c) and handlers that share one signature.
 *
 * The dispatcher parses the line (protocol/parse.h), looks the name up, checks the number
 * of positional arguments, the allowed keys and the flags, and only then calls the handler,
 * so a handler starts from a well-formed request.  A handler either writes one complete
 * `ok ...` reply into call->out and returns 0, or returns a negative RH_E* code with
 * call->why saying what was wrong (the dispatcher turns it into `err WORD why`).
 *
 * Adding a command: one entry in the table in commands.c, its handler in a cmd_*.c file
 * of its own idea, its prototype below, its section in docs/protocol.md. */
#ifndef RHD_COMMANDS_H
#define RHD_COMMANDS_H

#include <stddef.h>

#include "engine.h"

typedef struct rhd_call {
    rhd_engine *e;
    rhd_peer *peer;       /* who sent the command */
    const proto_req *req; /* the parsed request */
    proto_out *out;       /* the reply goes here */
    char why[512];        /* the message of an error return */
    int deferred;         /* the handler answers later (wait): no reply now */
    int close_after;      /* close the connection after the reply (quit) */
    int exit_after;       /* shut the daemon down after the reply (shutdown) */
} rhd_call;

typedef int (*rhd_handler)(rhd_call *c);

enum {
    RHD_CMD_SAMPLE = 1 << 0, /* refused with bad-state unless the sample is prepared */
};

typedef struct rhd_cmd {
    const char *name;
    int min_args, max_args;  /* positional words after the name */
    const char *const *keys; /* allowed key=value keys, NULL-terminated; NULL: none;
                                RHD_ANY_KEY: the handler checks them */
    int flags;
    rhd_handler fn;
    const char *usage; /* arguments as in docs/protocol.md, "" for none */
    const char *help;  /* one line */
} rhd_cmd;

extern const char *const RHD_ANY_KEY[];

/* The table, terminated by an entry with name == NULL. */
const rhd_cmd *rhd_commands(void);
const rhd_cmd *rhd_command_find(const char *name);

/* Executes one request line of peer: exactly one reply is queued for it (or, for a
 * deferred wait, later). */
void rhd_dispatch(rhd_engine *e, rhd_peer *peer, const char *line, size_t len);
/* The reply to a line the framing refused (RH_ETOOLONG). */
void rhd_reply_error(rhd_engine *e, rhd_peer *peer, int code, const char *msg);

/* ---- helpers for handlers ---- */

/* Ends an ok reply: appends " step=K" (the step at which the command was applied) and LF. */
int rhd_ok_end(rhd_call *c);
/* A measured value in a get-* reply: written when finite, left out otherwise, so that no
 * reply says nan; the count or flag keys beside it say why it is missing. */
int rhd_kv_meas(proto_out *o, const char *key, double v);
/* A positional number in [lo, hi]; errors name `what` and the range. */
int rhd_arg_double(rhd_call *c, int idx, const char *what, double lo, double hi, double *out);
/* An optional key=number in [lo, hi] (*found says whether it was there). */
int rhd_key_double(rhd_call *c, const char *key, double lo, double hi, double *out, int *found);
/* The same for counts: an integer-valued number (1e3 is fine, 2.5 is not) in [lo, hi]. */
int rhd_key_count(rhd_call *c, const char *key, double lo, double hi, long *out, int *found);
/* The same in (0, hi]. */
int rhd_key_positive(rhd_call *c, const char *key, double hi, double *out, int *found);
/* At most one of keys[] (NULL-terminated) may be given: *which is its index, or -1 for
 * none.  Returns 0 or RH_EINVAL. */
int rhd_one_key(rhd_call *c, const char *const *keys, int *which);
/* How a programme's length may be given: one of strain=, steps=, time= required; optional
 * (none: forever); or none at all (the caller saw the word `forever`). */
enum { RHD_LEN_REQUIRED = 0, RHD_LEN_OPTIONAL = 1, RHD_LEN_FOREVER = 2 };
/* Fills g->until and g->amount from the request; errors quote usage. */
int rhd_prog_length(rhd_call *c, rh_prog *g, int mode, const char *usage);
/* A ramp's optional shape word at position idx, `lin` (the default, also when absent) or
 * `log`: *logramp 0 or 1; anything else is RH_EINVAL quoting usage. */
int rhd_arg_ramp_shape(rhd_call *c, int idx, const char *usage, int *logramp);
/* The wire word of an enum rh_until value. */
const char *rhd_until_name(int until);
/* The refusal of a command that would step an unstable sample (bad-state). */
int rhd_refuse_unstable(rhd_call *c);

/* The `status` reply into o (busy: the command that is running, "none" for a reply of the
 * engine itself; queued_us: how long the request waited). */
int rhd_status_write(rhd_engine *e, proto_out *o, const char *busy, long queued_us);
/* RH_ERANGE with why set when a sample of n disks is above the daemon's --max-n. */
int rhd_check_max_n(rhd_call *c, long n);

/* ---- handlers, by file ---- */

/* cmd_sample.c */
int rhd_cmd_set_n(rhd_call *c);
int rhd_cmd_set_phi(rhd_call *c);
int rhd_cmd_set_param(rhd_call *c);
int rhd_cmd_get_param(rhd_call *c);
int rhd_cmd_prepare(rhd_call *c);
int rhd_cmd_status(rhd_call *c);
/* cmd_drive.c */
int rhd_cmd_set_rate(rhd_call *c);
int rhd_cmd_ramp_shear(rhd_call *c);
int rhd_cmd_run(rhd_call *c);
int rhd_cmd_pause(rhd_call *c);
int rhd_cmd_resume(rhd_call *c);
int rhd_cmd_stop(rhd_call *c);
int rhd_cmd_wait(rhd_call *c);
/* cmd_measure.c */
int rhd_cmd_get_stress(rhd_call *c);
int rhd_cmd_get_energy(rhd_call *c);
int rhd_cmd_reset_stats(rhd_call *c);
int rhd_cmd_subscribe(rhd_call *c);
int rhd_cmd_unsubscribe(rhd_call *c);
/* cmd_analysis.c */
int rhd_cmd_set_series(rhd_call *c);
int rhd_cmd_get_hist(rhd_call *c);
int rhd_cmd_corr_start(rhd_call *c);
int rhd_cmd_corr_stop(rhd_call *c);
int rhd_cmd_get_corr(rhd_call *c);
/* cmd_files.c: the commands; the session's command log (rhd_dispatch) and the status keys;
 * its hooks for the engine are in engine_hooks.h */
int rhd_cmd_record(rhd_call *c);
int rhd_cmd_save(rhd_call *c);
int rhd_cmd_load(rhd_call *c);
int rhd_cmd_export_lammps(rhd_call *c);
int rhd_cmd_import_lammps(rhd_call *c);
void rhd_files_command(rhd_engine *e, const char *line, size_t len);
int rhd_files_status(const rhd_engine *e, proto_out *o);
/* cmd_stress.c: stress control, oscillation, switching, and the status keys; its hooks for
 * the engine are in engine_hooks.h */
int rhd_cmd_set_stress(rhd_call *c);
int rhd_cmd_ramp_stress(rhd_call *c);
int rhd_cmd_oscillate(rhd_call *c);
int rhd_cmd_get_moduli(rhd_call *c);
int rhd_cmd_set_switch(rhd_call *c);
int rhd_cmd_get_switches(rhd_call *c);
int rhd_stress_status(const rhd_engine *e, proto_out *o);
/* cmd_session.c */
int rhd_cmd_help(rhd_call *c);
int rhd_cmd_quit(rhd_call *c);
int rhd_cmd_shutdown(rhd_call *c);
int rhd_cmd_auth(rhd_call *c);

#endif
