/* rheoctl's connection to rheod: connect, send one command line, read lines and replies.
 *
 * Framing is protocol/line.h's reader; nothing here knows what a command means. Every
 * command gets exactly one reply (an `ok`/`err` line, for a table that line and its rows);
 * `data` and `event` lines may arrive at any time between replies and are handed to the
 * caller's callback, never mistaken for a reply. All waits go through poll() with an
 * optional deadline, retry on EINTR unless rc_interrupted was set by a signal handler, and
 * treat a read of 0 bytes as the daemon closing the connection. */
#ifndef RC_CONN_H
#define RC_CONN_H

#include <signal.h>
#include <stddef.h>

#include "reply.h"

/* X(name, value, default message). Functions return 0 or one of these; the caller's why
 * buffer says more. */
#define RC_ERRNO_MAP(X)                                                                            \
    X(ECONNECT, -101, "cannot connect to rheod")                                                   \
    X(ECLOSED, -102, "rheod closed the connection")                                                \
    X(ETIMEOUT, -103, "timed out")                                                                 \
    X(EINTR, -104, "interrupted")                                                                  \
    X(EIO, -105, "input/output error")                                                             \
    X(EPROTO, -106, "rheod sent something that is not the protocol")                               \
    X(ENOMEM, -107, "out of memory")                                                               \
    X(EUSAGE, -108, "bad usage")

enum {
#define RC_X(name, value, msg) RC_##name = value,
    RC_ERRNO_MAP(RC_X)
#undef RC_X
};

const char *rc_strerror(int code);

#define RC_WHY_LEN 512
/* Longest line accepted from rheod. Requests are capped at PROTO_MAX_LINE by the daemon;
 * replies (a status line with many keys, a wide table row) are allowed more. */
#define RC_MAX_REPLY_LINE (1u << 20)

/* Set by the program's SIGINT/SIGTERM handler: every wait then returns RC_EINTR. */
extern volatile sig_atomic_t rc_interrupted;

typedef struct rc_conn rc_conn;

/* An asynchronous line (`data ...` or `event ...`), NUL-terminated, valid during the call.
 * Return 0 to go on; a value > 0 to stop, or an RC_E* code to fail: the function reading
 * then returns that value at once. */
typedef int (*rc_async_cb)(void *ud, const char *line, size_t len);

/* Called every tick seconds while a reply is awaited (progress displays). */
typedef void (*rc_tick_cb)(void *ud);

typedef struct rc_wait {
    double timeout;       /* seconds for the whole reply; <= 0: wait forever */
    rc_async_cb async_cb; /* NULL: async lines are dropped */
    void *async_ud;
    double tick; /* <= 0: no ticks */
    rc_tick_cb tick_cb;
    void *tick_ud;
} rc_wait;

/* Unix socket at path, or TCP "host:port" ("[v6addr]:port" for IPv6). timeout <= 0 picks a
 * default of a few seconds for the TCP handshake. */
int rc_connect_unix(rc_conn **out, const char *path, char *why, size_t whylen);
int rc_connect_tcp(rc_conn **out, const char *hostport, double timeout, char *why, size_t whylen);
void rc_close(rc_conn *c);
int rc_fd(const rc_conn *c);
/* Human-readable name of the peer ("/tmp/s", "127.0.0.1:7070") for messages. */
const char *rc_peer(const rc_conn *c);

/* Is line one a command may be sent as? Printable ASCII and tabs only (no CR/LF that would
 * smuggle in a second command), at most PROTO_MAX_LINE bytes, not blank. 0 or RC_EUSAGE. */
int rc_check_command(const char *cmd, char *why, size_t whylen);

/* Sends cmd and a LF (all of it, across short writes). cmd must pass rc_check_command. */
int rc_send(rc_conn *c, const char *cmd, char *why, size_t whylen);

/* Reads until one whole reply (status line and, for a table, its rows) has arrived; async
 * lines met on the way go to w->async_cb (a non-zero return ends the call with that value,
 * the reply unread). reply is reset first; on success (0) it owns the reply. */
int rc_read_reply(rc_conn *c, rc_reply *reply, const rc_wait *w, char *why, size_t whylen);

/* Sends cmd and reads its reply: rc_send then rc_read_reply. */
int rc_command(rc_conn *c, const char *cmd, rc_reply *reply, const rc_wait *w, char *why,
               size_t whylen);

/* For streams: hands async lines to cb until cb returns non-zero (returned), no line has
 * come for timeout seconds (0 returned; timeout <= 0: no limit), or an error. before_block,
 * when not NULL, runs each time the buffered lines are used up, before waiting for more (a
 * place to flush output). A line that is neither data nor event is RC_EPROTO: no command
 * is outstanding. */
int rc_pump(rc_conn *c, double timeout, rc_async_cb cb, void *ud, void (*before_block)(void *),
            char *why, size_t wl);

/* Hands the async lines that can be read now, without blocking, to cb (NULL: dropped).
 * 0, or RC_ECLOSED when the daemon has closed the connection, RC_EPROTO, RC_EIO. For
 * watching the connection while no command is outstanding. */
int rc_poll_async(rc_conn *c, rc_async_cb cb, void *ud, char *why, size_t wl);

/* 1 when line (of len bytes) is asynchronous: its first word is `data` or `event`. */
int rc_is_async(const char *line, size_t len);

/* Monotonic clock in seconds. */
double rc_now(void);

#endif
