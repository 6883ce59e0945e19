/* rheoctl's pieces as its modes share them: options, connecting, printing replies, and the
 * three modes (one command, a script, a followed stream). Exit statuses: RC_EXIT_OK for an
 * ok reply, RC_EXIT_ERR for an err reply (or a reply that lacks a --get key), RC_EXIT_CONN
 * for anything that kept the exchange from happening: usage, connection, protocol. */
#ifndef RHEOCTL_H
#define RHEOCTL_H

#include <stdio.h>

#include "conn.h"
#include "reply.h"

enum { RC_EXIT_OK = 0, RC_EXIT_ERR = 1, RC_EXIT_CONN = 2, RC_EXIT_INTR = 130 };

#define RC_MAX_GETS 32
#define RC_MAX_THEN 32

typedef struct rc_opts {
    const char *socket;     /* Unix socket path */
    const char *tcp;        /* HOST:PORT, used instead of socket when set */
    const char *token_file; /* TCP: the daemon's token (default $RHEOD_TOKEN_FILE, SOCKET.token) */
    double timeout;         /* seconds per reply (and for follow: without a line); 0: none */
    int keep_going;         /* script: go on after an err reply */
    int quiet;              /* drop async lines instead of printing them to stderr */
    int verbose;            /* script: echo each command to stderr */
    int progress;           /* wait: -1 when stderr is a terminal, 0 never, 1 always */
    int tsv;                /* one command: print the reply as a TSV header and rows */
    const char *file;       /* script file, "-" for stdin; NULL: not given */
    const char *gets[RC_MAX_GETS];
    int ngets;
    long count;                    /* follow: stop after this many records (0: no limit) */
    const char *until_event;       /* follow: stop at this event */
    const char *then[RC_MAX_THEN]; /* follow: commands sent once subscribed */
    int nthen;
} rc_opts;

/* Opens the connection the options name; prints why to stderr on failure. */
int rc_open(const rc_opts *o, rc_conn **out);

/* Async-line callback that prints to stderr unless ud (an rc_opts) says quiet. */
int rc_print_async(void *ud, const char *line, size_t len);

/* Prints an ok reply to stdout as the options ask (raw, --tsv, --get); an err reply to
 * stderr, prefixed by ctx when not NULL. Returns the exit status it deserves. */
int rc_print_reply(const rc_opts *o, const rc_reply *r, const char *ctx);

/* Sends one command and prints its reply (an err one with ctx, e.g. "script.txt:3", in
 * front); `wait` gets a progress display when asked for. Returns an exit status. */
int rc_do_command(const rc_opts *o, rc_conn *c, const char *cmd, const char *ctx);

/* Reports a failed call (code from conn.h) on stderr and returns its exit status. */
int rc_fail(int code, const char *why);

/* The modes. */
int rc_script(const rc_opts *o, rc_conn *c);
int rc_follow(const rc_opts *o, rc_conn *c, int argc, char **argv);

/* Progress display for `wait`: started on a second connection to the same daemon; a tick
 * polls `status` and redraws one stderr line. NULL from start when not possible. */
typedef struct rc_progress rc_progress;
rc_progress *rc_progress_start(const rc_opts *o);
void rc_progress_tick(void *p);
/* Erases the line drawn (the next tick redraws it): call before printing to stderr. */
void rc_progress_clear(rc_progress *p);
void rc_progress_stop(rc_progress *p);

#endif
