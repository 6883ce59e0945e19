/* Session commands: help (generated from the command table), quit, shutdown. */
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "error.h"

static int help_line(proto_out *o, const rhd_cmd *cmd)
{
    char line[512];
    snprintf(line, sizeof line, "# %s%s%s -- %s", cmd->name, *cmd->usage ? " " : "", cmd->usage,
             cmd->help);
    return proto_text_line(o, line);
}

/* `ok lines=K` and K lines "# NAME USAGE -- HELP". */
int rhd_cmd_help(rhd_call *c)
{
    const rhd_cmd *one = NULL;
    if (c->req->argc == 1 && !(one = rhd_command_find(c->req->argv[0]))) {
        snprintf(c->why, sizeof c->why, "no command '%.40s'", c->req->argv[0]);
        return RH_EINVAL;
    }
    long n = 0;
    for (const rhd_cmd *cmd = rhd_commands(); cmd->name; cmd++)
        n += !one || cmd == one;
    proto_ok_begin(c->out);
    proto_kv_long(c->out, "lines", n);
    proto_end(c->out);
    for (const rhd_cmd *cmd = rhd_commands(); cmd->name; cmd++)
        if (!one || cmd == one) help_line(c->out, cmd);
    return 0;
}

int rhd_cmd_quit(rhd_call *c)
{
    proto_ok_begin(c->out);
    proto_kv_long(c->out, "bye", 1);
    c->close_after = 1;
    return rhd_ok_end(c);
}

/* The loop thread checks the token (server.c) and hands over only its verdict. */
int rhd_cmd_auth(rhd_call *c)
{
    switch (c->peer->auth) {
    case 'o':
        proto_ok_begin(c->out);
        proto_kv_long(c->out, "auth", 1);
        return rhd_ok_end(c);
    case 'n':
        snprintf(c->why, sizeof c->why,
                 "this daemon has no token: it listens on TCP only with --tcp, and its Unix "
                 "socket needs none");
        return RH_ESTATE;
    default:
        snprintf(c->why, sizeof c->why, "wrong token");
        return RH_EPERM;
    }
}

int rhd_cmd_shutdown(rhd_call *c)
{
    proto_ok_begin(c->out);
    proto_kv_long(c->out, "shutdown", 1);
    c->exit_after = 1;
    return rhd_ok_end(c);
}
