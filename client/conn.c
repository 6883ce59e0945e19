/* Connection to rheod: sockets, line reading with deadlines, reply assembly. See conn.h. */
#include "conn.h"

#include <errno.h>
#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include "line.h"
#include "parse.h"

volatile sig_atomic_t rc_interrupted;

struct rc_conn {
    int fd;
    proto_reader *reader;
    char peer[256];
    int eof; /* the daemon closed its end: no more lines after the buffered ones */
};

const char *rc_strerror(int code)
{
    switch (code) {
#define RC_X(name, value, msg)                                                                     \
    case value:                                                                                    \
        return msg;
        RC_ERRNO_MAP(RC_X)
#undef RC_X
    }
    return "unknown error";
}

double rc_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int new_conn(rc_conn **out, int fd, const char *peer)
{
    rc_conn *c = calloc(1, sizeof *c);
    if (!c) return RC_ENOMEM;
    c->reader = proto_reader_new(RC_MAX_REPLY_LINE);
    if (!c->reader) {
        free(c);
        return RC_ENOMEM;
    }
    c->fd = fd;
    snprintf(c->peer, sizeof c->peer, "%s", peer);
    *out = c;
    return 0;
}

int rc_connect_unix(rc_conn **out, const char *path, char *why, size_t wl)
{
    struct sockaddr_un sa;
    memset(&sa, 0, sizeof sa);
    sa.sun_family = AF_UNIX;
    if (strlen(path) >= sizeof sa.sun_path) {
        snprintf(why, wl, "socket path is longer than %zu bytes: %s", sizeof sa.sun_path - 1, path);
        return RC_EUSAGE;
    }
    strcpy(sa.sun_path, path);
    int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        snprintf(why, wl, "socket: %s", strerror(errno));
        return RC_ECONNECT;
    }
    int rc;
    do
        rc = connect(fd, (struct sockaddr *)&sa, sizeof sa);
    while (rc < 0 && errno == EINTR && !rc_interrupted);
    if (rc < 0) {
        int e = errno;
        snprintf(why, wl, "cannot connect to %s: %s%s", path, strerror(e),
                 e == ENOENT || e == ECONNREFUSED ? " (is rheod running?)" : "");
        close(fd);
        return RC_ECONNECT;
    }
    rc = new_conn(out, fd, path);
    if (rc < 0) close(fd);
    return rc;
}

/* Waits for fd to become ready for events until deadline (< 0: none; a deadline already
 * passed polls once without blocking). 1 ready, 0 timed out, or RC_EINTR / RC_EIO. */
static int wait_fd(int fd, short events, double deadline, char *why, size_t wl)
{
    for (;;) {
        if (rc_interrupted) return RC_EINTR;
        int ms = -1;
        if (deadline >= 0) {
            double left = deadline - rc_now();
            ms = left <= 0 ? 0 : (int)(left * 1000.0) + 1;
        }
        struct pollfd p = {.fd = fd, .events = events};
        int n = poll(&p, 1, ms);
        if (n < 0) {
            if (errno == EINTR) continue; /* the loop head checks rc_interrupted */
            snprintf(why, wl, "poll: %s", strerror(errno));
            return RC_EIO;
        }
        if (n > 0) return 1;
        if (ms == 0) return 0;
    }
}

int rc_connect_tcp(rc_conn **out, const char *hostport, double timeout, char *why, size_t wl)
{
    char host[256];
    const char *port;
    const char *colon = strrchr(hostport, ':');
    if (!colon || colon == hostport || colon[1] == '\0' ||
        (size_t)(colon - hostport) >= sizeof host) {
        snprintf(why, wl, "--tcp wants HOST:PORT, not '%s'", hostport);
        return RC_EUSAGE;
    }
    size_t hl = (size_t)(colon - hostport);
    memcpy(host, hostport, hl);
    host[hl] = '\0';
    if (hl >= 2 && host[0] == '[' && host[hl - 1] == ']') {
        memmove(host, host + 1, hl - 2);
        host[hl - 2] = '\0';
    }
    port = colon + 1;

    struct addrinfo hints, *res = NULL;
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    int g = getaddrinfo(host, port, &hints, &res);
    if (g != 0) {
        snprintf(why, wl, "cannot resolve %s: %s", hostport, gai_strerror(g));
        return RC_ECONNECT;
    }
    double deadline = rc_now() + (timeout > 0 ? timeout : 5.0);
    int fd = -1, err = 0;
    for (struct addrinfo *ai = res; ai && fd < 0; ai = ai->ai_next) {
        fd = socket(ai->ai_family, ai->ai_socktype | SOCK_CLOEXEC | SOCK_NONBLOCK, ai->ai_protocol);
        if (fd < 0) {
            err = errno;
            continue;
        }
        if (connect(fd, ai->ai_addr, ai->ai_addrlen) < 0 && errno != EINPROGRESS) {
            err = errno;
            close(fd);
            fd = -1;
            continue;
        }
        int w = wait_fd(fd, POLLOUT, deadline, why, wl);
        socklen_t sl = sizeof err;
        err = 0;
        if (w == 0)
            err = ETIMEDOUT;
        else if (w < 0 || getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &sl) < 0)
            err = w == RC_EINTR ? EINTR : errno;
        if (err) {
            close(fd);
            fd = -1;
            if (w == RC_EINTR) break;
        }
    }
    freeaddrinfo(res);
    if (fd < 0) {
        snprintf(why, wl, "cannot connect to %s: %s%s", hostport, strerror(err),
                 err == ECONNREFUSED ? " (is rheod listening there?)" : "");
        return err == EINTR ? RC_EINTR : RC_ECONNECT;
    }
    int fl = fcntl(fd, F_GETFL);
    if (fl >= 0) fcntl(fd, F_SETFL, fl & ~O_NONBLOCK);
    int rc = new_conn(out, fd, hostport);
    if (rc < 0) close(fd);
    return rc;
}

void rc_close(rc_conn *c)
{
    if (!c) return;
    if (c->fd >= 0) close(c->fd);
    proto_reader_free(c->reader);
    free(c);
}

int rc_fd(const rc_conn *c)
{
    return c->fd;
}

const char *rc_peer(const rc_conn *c)
{
    return c->peer;
}

int rc_check_command(const char *cmd, char *why, size_t wl)
{
    size_t len = strlen(cmd);
    int words = 0;
    for (size_t i = 0; i < len; i++) {
        unsigned char ch = (unsigned char)cmd[i];
        if ((ch < 0x20 || ch > 0x7e) && ch != '\t') {
            snprintf(why, wl,
                     "command holds byte 0x%02x at offset %zu: only printable ASCII "
                     "can be sent (one command per line)",
                     ch, i);
            return RC_EUSAGE;
        }
        if (ch != ' ' && ch != '\t') words = 1;
    }
    if (!words) {
        snprintf(why, wl, "empty command");
        return RC_EUSAGE;
    }
    if (len > PROTO_MAX_LINE) {
        snprintf(why, wl, "command is %zu bytes long, rheod takes at most %d", len, PROTO_MAX_LINE);
        return RC_EUSAGE;
    }
    return 0;
}

static int write_all(rc_conn *c, const char *p, size_t n, char *why, size_t wl)
{
    while (n > 0) {
        /* MSG_NOSIGNAL: a daemon that went away is an error to report, not a SIGPIPE. */
        ssize_t k = send(c->fd, p, n, MSG_NOSIGNAL);
        if (k < 0) {
            if (errno == EINTR) {
                if (rc_interrupted) return RC_EINTR;
                continue;
            }
            if (errno == EPIPE || errno == ECONNRESET) {
                snprintf(why, wl, "rheod at %s closed the connection", c->peer);
                return RC_ECLOSED;
            }
            snprintf(why, wl, "write to %s: %s", c->peer, strerror(errno));
            return RC_EIO;
        }
        p += k;
        n -= (size_t)k;
    }
    return 0;
}

int rc_send(rc_conn *c, const char *cmd, char *why, size_t wl)
{
    int rc = rc_check_command(cmd, why, wl);
    if (rc < 0) return rc;
    size_t len = strlen(cmd);
    char *buf = malloc(len + 1);
    if (!buf) return RC_ENOMEM;
    memcpy(buf, cmd, len);
    buf[len] = '\n';
    rc = write_all(c, buf, len + 1, why, wl); /* one write: the command arrives whole */
    free(buf);
    return rc;
}

/* The next complete line from the daemon. 1 with *line and *len set; 0 when deadline (< 0: none)
 * passed first; RC_ECLOSED at end of stream; RC_EPROTO for an overlong line; RC_EINTR,
 * RC_EIO. A line stays valid until the next call. */
static int next_line(rc_conn *c, const char **line, size_t *len, double deadline, char *why,
                     size_t wl)
{
    for (;;) {
        int rc = proto_reader_next(c->reader, line, len);
        if (rc == 1) return 1;
        if (rc < 0) {
            snprintf(why, wl, "rheod sent a line longer than %u bytes", RC_MAX_REPLY_LINE);
            return RC_EPROTO;
        }
        if (c->eof) {
            size_t pend = proto_reader_pending(c->reader);
            if (pend)
                snprintf(why, wl,
                         "rheod at %s closed the connection in the middle of a line "
                         "(%zu bytes without a newline)",
                         c->peer, pend);
            else
                snprintf(why, wl, "rheod at %s closed the connection", c->peer);
            return RC_ECLOSED;
        }
        int w = wait_fd(c->fd, POLLIN, deadline, why, wl);
        if (w <= 0) return w;
        char buf[65536];
        ssize_t k = read(c->fd, buf, sizeof buf);
        if (k < 0) {
            if (errno == EINTR || errno == EAGAIN) continue;
            if (errno == ECONNRESET) {
                c->eof = 1;
                continue;
            }
            snprintf(why, wl, "read from %s: %s", c->peer, strerror(errno));
            return RC_EIO;
        }
        if (k == 0) {
            c->eof = 1;
            continue;
        }
        if (proto_reader_feed(c->reader, buf, (size_t)k) < 0) return RC_ENOMEM;
    }
}

int rc_is_async(const char *line, size_t len)
{
    if (len >= 4 && memcmp(line, "data", 4) == 0 && (len == 4 || line[4] == ' ')) return 1;
    if (len >= 5 && memcmp(line, "event", 5) == 0 && (len == 5 || line[5] == ' ')) return 1;
    return 0;
}

#define GOT_LINE 1 /* next_reply_line: a reply line is in *line */
#define STOPPED  2 /* next_reply_line: the async callback asked to stop, value in *stop */

/* Next line that is not asynchronous; async ones go to the callback. Ticks fire while
 * waiting. Returns GOT_LINE, STOPPED, 0 when the deadline passed, or an error. */
static int next_reply_line(rc_conn *c, const char **line, size_t *len, const rc_wait *w,
                           double deadline, double *next_tick, int *stop, char *why, size_t wl)
{
    for (;;) {
        double until = deadline;
        int ticking = w && w->tick > 0 && w->tick_cb;
        if (ticking && (until < 0 || *next_tick < until)) until = *next_tick;
        int rc = next_line(c, line, len, until, why, wl);
        if (rc == 0) {
            if (ticking && (deadline < 0 || *next_tick < deadline) && rc_now() >= *next_tick) {
                w->tick_cb(w->tick_ud);
                *next_tick = rc_now() + w->tick;
                continue;
            }
            return 0;
        }
        if (rc < 0) return rc;
        if (!rc_is_async(*line, *len)) return GOT_LINE;
        if (w && w->async_cb && (*stop = w->async_cb(w->async_ud, *line, *len)) != 0)
            return STOPPED;
    }
}

int rc_read_reply(rc_conn *c, rc_reply *reply, const rc_wait *w, char *why, size_t wl)
{
    rc_reply_free(reply);
    why[0] = '\0';
    double deadline = w && w->timeout > 0 ? rc_now() + w->timeout : -1;
    double next_tick = rc_now() + (w && w->tick > 0 ? w->tick : 0);
    const char *line;
    size_t len;
    int stop = 0;
    int rc = next_reply_line(c, &line, &len, w, deadline, &next_tick, &stop, why, wl);
    if (rc == 0) goto timeout;
    if (rc == STOPPED) return stop;
    if (rc < 0) return rc;
    rc = rc_reply_parse(reply, line, len, why, wl);
    if (rc < 0) return rc;
    while (reply->have_rows < reply->nrows) {
        rc = next_reply_line(c, &line, &len, w, deadline, &next_tick, &stop, why, wl);
        if (rc == 0) goto timeout;
        if (rc == STOPPED) return stop;
        if (rc == RC_ECLOSED) {
            snprintf(why, wl, "rheod at %s closed the connection after %ld of %ld table rows",
                     c->peer, reply->have_rows, reply->nrows);
            return rc;
        }
        if (rc < 0) return rc;
        rc = rc_reply_add_row(reply, line, len);
        if (rc < 0) return rc;
    }
    return 0;
timeout:
    snprintf(why, wl, "no reply from rheod at %s within %g s", c->peer, w->timeout);
    return RC_ETIMEOUT;
}

int rc_command(rc_conn *c, const char *cmd, rc_reply *reply, const rc_wait *w, char *why, size_t wl)
{
    int rc = rc_send(c, cmd, why, wl);
    if (rc < 0) return rc;
    return rc_read_reply(c, reply, w, why, wl);
}

static int unexpected(const char *line, char *why, size_t wl)
{
    snprintf(why, wl, "unexpected line from rheod (no command outstanding): '%.80s'", line);
    return RC_EPROTO;
}

int rc_pump(rc_conn *c, double timeout, rc_async_cb cb, void *ud, void (*before_block)(void *),
            char *why, size_t wl)
{
    for (;;) {
        const char *line;
        size_t len;
        /* Take what can be had without blocking, then let the caller flush before waiting. */
        int rc = next_line(c, &line, &len, 0, why, wl);
        if (rc == 0) {
            if (before_block) before_block(ud);
            rc = next_line(c, &line, &len, timeout > 0 ? rc_now() + timeout : -1, why, wl);
            if (rc == 0) return 0;
        }
        if (rc < 0) return rc;
        if (!rc_is_async(line, len)) return unexpected(line, why, wl);
        rc = cb(ud, line, len);
        if (rc) return rc;
    }
}

int rc_poll_async(rc_conn *c, rc_async_cb cb, void *ud, char *why, size_t wl)
{
    for (;;) {
        const char *line;
        size_t len;
        int rc = next_line(c, &line, &len, 0, why, wl);
        if (rc <= 0) return rc;
        if (!rc_is_async(line, len)) return unexpected(line, why, wl);
        if (cb) cb(ud, line, len);
    }
}
