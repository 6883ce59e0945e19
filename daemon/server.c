/* Loop thread: connections, framing, per-client write queues, signals, shutdown.
 * Contract in server.h.  libuv rules kept here: a handle's memory is freed only in its
 * close callback; nread == 0 is not EOF; a line can arrive split across reads (the
 * reader takes care of that); write buffers live until their write callback. */
#include "server.h"

#include <arpa/inet.h>
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "error.h"
#include "line.h"
#include "listen.h"
#include "log.h"
#include "parse.h"
#include "streams.h"

#define READ_BUF  65536
#define BATCH     64          /* blobs per uv_write */
#define BATCH_MAX (64 * 1024) /* bytes per uv_write (a larger single blob goes alone) */

typedef struct rhd_client rhd_client;

struct rhd_server {
    uv_loop_t *loop;
    rhd_queues *q;
    uv_pipe_t unix_srv;
    uv_tcp_t tcp_srv;
    int have_unix, have_tcp;
    char *socket_path;
    struct stat socket_st;
    int socket_bound;
    uv_async_t wake;
    uv_signal_t sigs[RHD_MAX_SIGNALS]; /* the signals caught (rhd_server_init) */
    int nsigs;
    uv_timer_t linger;
    int handles_open; /* wake, signals and timer are initialised */
    int linger_closed;
    uv_thread_t *engine;
    char *token; /* what `auth` must give on TCP; NULL without --tcp */
    int stopping;
    rhd_client *clients;
    int nclients;
    uint64_t last_id;
    char readbuf[READ_BUF];
};

struct rhd_client {
    union {
        uv_handle_t h;
        uv_stream_t s;
        uv_pipe_t pipe;
        uv_tcp_t tcp;
    } u;
    uv_shutdown_t shutdown_req;
    rhd_server *srv;
    uint64_t id;
    proto_reader *rd;
    rhd_blob *q_head, *q_tail; /* not yet handed to libuv */
    size_t q_reply_bytes, q_rec_bytes;
    long q_records;
    long dropped; /* records dropped since the last `event dropped` */
    int dropping; /* the record queue filled up; dropping until it is half empty */
    int writes;   /* uv_write requests in flight */
    int inflight; /* commands handed to the engine and not yet answered */
    int counted;  /* counts as a client (not one turned away) */
    int tcp;      /* came over TCP: must authenticate before anything else */
    int authed;   /* gave the token (`auth`) */
    int reading, eof_seen, eof_posted, finishing, shut, closing;
    rhd_client *prev, *next;
};

typedef struct write_req {
    uv_write_t req;
    rhd_client *c;
    rhd_blob *blobs;
    uv_buf_t bufs[BATCH];
} write_req;

static void client_close(rhd_client *c);
static void client_flush(rhd_client *c);
static void client_pump(rhd_client *c);

/* ---- lookup ---- */

static rhd_client *client_find(rhd_server *s, uint64_t id)
{
    for (rhd_client *c = s->clients; c; c = c->next)
        if (c->id == id) return c;
    return NULL;
}

/* ---- closing ---- */

static void free_blobs(rhd_blob *b)
{
    while (b) {
        rhd_blob *next = b->next;
        free(b);
        b = next;
    }
}

static void post_msg(rhd_client *c, int kind, const char *line, size_t len)
{
    rhd_msg *m = rhd_msg_new(c->id, kind, line, len);
    if (!m) {
        rhd_log("out of memory: closing client %llu", (unsigned long long)c->id);
        if (kind != RHD_MSG_GONE) client_close(c);
        return;
    }
    rhd_inbox_post(c->srv->q, m);
}

static void on_client_closed(uv_handle_t *h)
{
    rhd_client *c = h->data;
    rhd_server *s = c->srv;
    if (c->prev)
        c->prev->next = c->next;
    else
        s->clients = c->next;
    if (c->next) c->next->prev = c->prev;
    s->nclients--;
    if (c->counted) {
        atomic_fetch_sub(&s->q->nclients, 1);
        post_msg(c, RHD_MSG_GONE, NULL, 0);
        rhd_log("client %llu disconnected", (unsigned long long)c->id);
    }
    free_blobs(c->q_head);
    proto_reader_free(c->rd);
    free(c);
    if (s->stopping && s->nclients == 0 && !s->linger_closed) {
        s->linger_closed = 1;
        uv_close((uv_handle_t *)&s->linger, NULL);
    }
}

static void client_close(rhd_client *c)
{
    if (c->closing) return;
    c->closing = 1;
    if (c->reading) uv_read_stop(&c->u.s);
    c->reading = 0;
    uv_close(&c->u.h, on_client_closed);
}

static void on_shutdown(uv_shutdown_t *req, int status)
{
    client_close(req->data);
}

/* After a graceful end was asked for: once everything queued is written, shut the write
 * side down (the peer sees EOF after the last reply) and close. */
static void maybe_shutdown(rhd_client *c)
{
    if (!c->finishing || c->shut || c->closing || c->q_head || c->writes) return;
    c->shut = 1;
    c->shutdown_req.data = c;
    if (uv_shutdown(&c->shutdown_req, &c->u.s, on_shutdown) < 0) client_close(c);
}

/* At shutdown: queued data records go (an `event dropped` in their place says how many),
 * so that the replies and events behind them reach a slow reader before the linger ends. */
static void purge_records(rhd_client *c)
{
    rhd_blob **pp = &c->q_head, **first = NULL, *tail = NULL;
    long n = 0;
    while (*pp) {
        rhd_blob *b = *pp;
        if (b->kind != RHD_OUT_RECORD) {
            tail = b;
            pp = &b->next;
            continue;
        }
        *pp = b->next;
        if (!first) first = pp;
        c->q_records -= b->nrec;
        c->q_rec_bytes -= b->len;
        n += b->nrec;
        free(b);
    }
    c->q_tail = tail;
    n += c->dropped;
    c->dropped = 0;
    if (!n) return;
    char line[64];
    int len = snprintf(line, sizeof line, "event dropped n=%ld\n", n);
    rhd_blob *ev = rhd_blob_new(c->id, RHD_OUT_EVENT, line, (size_t)len);
    if (!ev) return;
    if (!first) first = pp; /* only earlier drops: at the end */
    ev->next = *first;
    *first = ev;
    if (!ev->next) c->q_tail = ev;
    c->q_reply_bytes += ev->len;
}

static void client_finish(rhd_client *c)
{
    if (c->closing) return;
    c->finishing = 1;
    if (c->reading) uv_read_stop(&c->u.s);
    c->reading = 0;
    client_flush(c);
    maybe_shutdown(c);
}

/* ---- writing ---- */

static void on_write(uv_write_t *req, int status)
{
    write_req *w = (write_req *)req;
    rhd_client *c = w->c;
    free_blobs(w->blobs);
    free(w);
    c->writes--;
    if (c->closing) return;
    if (status < 0) {
        client_close(c);
        return;
    }
    client_flush(c);
    client_pump(c);
    maybe_shutdown(c);
}

static void queue_append(rhd_client *c, rhd_blob *b)
{
    b->next = NULL;
    if (c->q_tail)
        c->q_tail->next = b;
    else
        c->q_head = b;
    c->q_tail = b;
    if (b->kind == RHD_OUT_RECORD) {
        c->q_records += b->nrec;
        c->q_rec_bytes += b->len;
    } else {
        c->q_reply_bytes += b->len;
    }
}

static rhd_blob *queue_pop(rhd_client *c)
{
    rhd_blob *b = c->q_head;
    c->q_head = b->next;
    if (!c->q_head) c->q_tail = NULL;
    b->next = NULL;
    if (b->kind == RHD_OUT_RECORD) {
        c->q_records -= b->nrec;
        c->q_rec_bytes -= b->len;
    } else {
        c->q_reply_bytes -= b->len;
    }
    return b;
}

static void push_dropped(rhd_client *c)
{
    char line[64];
    int n = snprintf(line, sizeof line, "event dropped n=%ld\n", c->dropped);
    rhd_blob *b = rhd_blob_new(c->id, RHD_OUT_EVENT, line, (size_t)n);
    if (!b) return; /* told later */
    c->dropped = 0;
    queue_append(c, b);
}

/* The record queue's state with hysteresis: full at RHD_REC_MAX records or RHD_REC_BYTES,
 * drained again at half of both.  The engine is told of each change, so that it takes no
 * records for a client that is not reading (counted as dropped at the source: formatting,
 * handing over and then dropping them would cost the loop thread, and with it every other
 * client, the whole rate of the stream). */
static void set_dropping(rhd_client *c, int on)
{
    if (c->dropping == on) return;
    c->dropping = on;
    post_msg(c, on ? RHD_MSG_STALLED : RHD_MSG_DRAINED, NULL, 0);
}

static void update_dropping(rhd_client *c)
{
    if (!c->counted || c->closing) return;
    if (c->q_records >= RHD_REC_MAX || c->q_rec_bytes >= RHD_REC_BYTES)
        set_dropping(c, 1);
    else if (c->q_records <= RHD_REC_MAX / 2 && c->q_rec_bytes <= RHD_REC_BYTES / 2)
        set_dropping(c, 0);
}

static void client_flush(rhd_client *c)
{
    if (c->closing || c->shut) return;
    for (;;) {
        if (!c->q_head && c->dropped) push_dropped(c);
        if (!c->q_head || uv_stream_get_write_queue_size(&c->u.s) >= RHD_WRITE_HIGH) return;
        write_req *w = malloc(sizeof *w);
        if (!w) {
            client_close(c);
            return;
        }
        w->c = c;
        w->blobs = NULL;
        rhd_blob **tail = &w->blobs;
        unsigned n = 0;
        size_t bytes = 0;
        while (c->q_head && n < BATCH && (n == 0 || bytes + c->q_head->len <= BATCH_MAX)) {
            rhd_blob *b = queue_pop(c);
            *tail = b;
            tail = &b->next;
            w->bufs[n++] = uv_buf_init(b->text, (unsigned)b->len);
            bytes += b->len;
        }
        int rc = uv_write(&w->req, &c->u.s, w->bufs, n, on_write);
        if (rc < 0) {
            free_blobs(w->blobs);
            free(w);
            client_close(c);
            return;
        }
        c->writes++;
        if (c->dropping) update_dropping(c);
    }
}

/* Takes ownership of b (NULL: an allocation failed, nothing to send). */
static void client_push(rhd_client *c, rhd_blob *b)
{
    if (!b) return;
    if (c->closing || c->shut || b->len == 0) {
        free(b);
        return;
    }
    if (b->kind == RHD_OUT_RECORD) {
        c->dropped += b->dropped;
        update_dropping(c);
        if (c->dropping) {
            c->dropped += b->nrec;
            free(b);
            return;
        }
        if (c->dropped) push_dropped(c);
        queue_append(c, b);
    } else {
        if (c->dropped) push_dropped(c); /* the count comes before the next line */
        queue_append(c, b);
        if (c->q_reply_bytes > RHD_REPLY_HARD) {
            rhd_log("client %llu: over %d bytes of unread replies, disconnecting",
                    (unsigned long long)c->id, RHD_REPLY_HARD);
            client_close(c);
            return;
        }
    }
    client_flush(c);
}

/* ---- reading ---- */

static int throttled(const rhd_client *c)
{
    return c->inflight >= RHD_MAX_INFLIGHT || c->q_reply_bytes > RHD_READ_PAUSE_BYTES;
}

static int is_blank_line(const char *line, size_t len)
{
    for (size_t i = 0; i < len; i++)
        if (line[i] != ' ' && line[i] != '\t') return 0;
    return 1;
}

static void on_alloc(uv_handle_t *h, size_t suggested, uv_buf_t *buf)
{
    rhd_client *c = h->data;
    *buf = uv_buf_init(c->srv->readbuf, sizeof c->srv->readbuf);
}

static void on_read(uv_stream_t *st, ssize_t nread, const uv_buf_t *buf);

static void on_wake(uv_async_t *h);

/* ---- TCP: authentication, and no cross-protocol requests ---- */

/* Whether a line is one of an HTTP request: a request line ("GET /", "POST / HTTP/1.1") or
 * a header ("Host: ...": a first word ending in ':', which no command does).  A web page can
 * make a local browser POST to a loopback port; its header lines would be unknown commands,
 * and the body's lines real ones (redis closes such a connection at "POST" and "Host:"). */
static int looks_http(const char *line, size_t len)
{
    static const char *const methods[] = {"GET ",     "POST ",  "PUT ",     "HEAD ",  "DELETE ",
                                          "OPTIONS ", "PATCH ", "CONNECT ", "TRACE ", NULL};
    for (int i = 0; methods[i]; i++) {
        size_t n = strlen(methods[i]);
        if (len >= n && memcmp(line, methods[i], n) == 0) return 1;
    }
    size_t i = 0;
    while (i < len && (line[i] == '-' || (line[i] >= 'A' && line[i] <= 'Z') ||
                       (line[i] >= 'a' && line[i] <= 'z') || (line[i] >= '0' && line[i] <= '9')))
        i++;
    if (i > 0 && i < len && line[i] == ':') return 1;
    return len >= 9 && memcmp(line + len - 9, " HTTP/1.", 8) == 0;
}

/* The first word of line is `auth`: sets *tok, *toklen to the second (empty if none). */
static int is_auth(const char *line, size_t len, const char **tok, size_t *toklen)
{
    size_t i = 0;
    while (i < len && (line[i] == ' ' || line[i] == '\t'))
        i++;
    if (len - i < 4 || memcmp(line + i, "auth", 4) != 0) return 0;
    i += 4;
    if (i < len && line[i] != ' ' && line[i] != '\t') return 0;
    while (i < len && (line[i] == ' ' || line[i] == '\t'))
        i++;
    size_t j = i;
    while (j < len && line[j] != ' ' && line[j] != '\t')
        j++;
    size_t k = j;
    while (k < len && (line[k] == ' ' || line[k] == '\t'))
        k++;
    *tok = line + i;
    *toklen = k < len ? (size_t)-1 : j - i; /* more than one word: never the token */
    return 1;
}

/* Compares in time independent of where the first difference is. */
static int token_equal(const char *a, size_t alen, const char *b)
{
    size_t blen = strlen(b);
    unsigned char d = alen != blen;
    for (size_t i = 0; i < blen; i++)
        d |= (unsigned char)(b[i] ^ (i < alen ? a[i] : 0));
    return d == 0;
}

/* A reply the loop gives itself, to a client with no command in the engine (so it keeps
 * its place in the client's order). */
static void loop_reply(rhd_client *c, int code, const char *msg, const char *cmd, size_t cmdlen)
{
    char line[256];
    int n = snprintf(line, sizeof line, "err %s %s\n", rh_err_word(code), msg);
    rhd_log_err(c->id, line, (size_t)n, cmd, cmdlen, NULL);
    client_push(c, rhd_blob_new(c->id, RHD_OUT_REPLY, line, (size_t)n));
}

/* Handles a line that the engine must not see as it is.  Returns 1 when it was handled
 * here (nothing to post), -1 when the client was closed, 0 to post it as usual. */
static int gate_line(rhd_client *c, const char *line, size_t len)
{
    rhd_server *s = c->srv;
    if (c->tcp && looks_http(line, len)) {
        char clean[128];
        rhd_log_clean(clean, sizeof clean, line, len, 80);
        rhd_log("client %llu (tcp): '%s' looks like HTTP: likely a cross-protocol attack "
                "(a web page making a browser talk to this port); connection closed",
                (unsigned long long)c->id, clean);
        client_close(c);
        return -1;
    }
    const char *tok;
    size_t toklen;
    if (is_auth(line, len, &tok, &toklen)) {
        int good = s->token && toklen != (size_t)-1 && token_equal(tok, toklen, s->token);
        rhd_log("client %llu > auth ...: %s", (unsigned long long)c->id,
                good       ? "accepted"
                : s->token ? "wrong token"
                           : "no token configured");
        if (c->tcp && !c->authed && !good) {
            /* the line holds the token: the log names the command only */
            loop_reply(c, RH_EPERM, "wrong token: closing the connection", "auth ...", 8);
            client_finish(c);
            return -1;
        }
        if (good) c->authed = 1;
        post_msg(c, RHD_MSG_AUTH, good ? "ok" : s->token ? "bad" : "none", good ? 2 : 4);
        if (c->closing) return -1;
        c->inflight++;
        return 1;
    }
    if (!(c->tcp && !c->authed) && c->inflight == 0 && atomic_load(&s->q->busy)) {
        /* `status` while a long command runs: from the snapshot the engine left */
        size_t i = 0, n = len;
        while (i < n && (line[i] == ' ' || line[i] == '\t'))
            i++;
        while (n > i && (line[n - 1] == ' ' || line[n - 1] == '\t'))
            n--;
        if (n - i == 6 && memcmp(line + i, "status", 6) == 0) {
            rhd_blob *b = NULL;
            uv_mutex_lock(&s->q->snap_mu);
            if (s->q->snap && atomic_load(&s->q->busy))
                b = rhd_blob_new(c->id, RHD_OUT_REPLY, s->q->snap, s->q->snap_len);
            uv_mutex_unlock(&s->q->snap_mu);
            if (b) {
                rhd_log("client %llu > status (answered by the loop: a long command runs)",
                        (unsigned long long)c->id);
                on_wake(&s->wake); /* records of the steps before it come first */
                if (c->closing) {
                    free(b);
                    return -1;
                }
                client_push(c, b);
                return c->finishing ? -1 : 1; /* the daemon may have begun to stop */
            }
        }
    }
    if (c->tcp && !c->authed) {
        loop_reply(c, RH_EAUTH,
                   "authenticate first: auth TOKEN (the token is in the file the daemon "
                   "names in its log, or the one given with --token-file)",
                   line, len);
        return 1;
    }
    return 0;
}

/* Hands the complete lines of the reader to the engine while the client is not throttled,
 * then starts or stops reading to match. */
static void client_pump(rhd_client *c)
{
    if (c->closing || c->finishing) return;
    int empty = 0;
    while (!throttled(c)) {
        const char *line;
        size_t len;
        int rc = proto_reader_next(c->rd, &line, &len);
        if (rc == 0) {
            empty = 1;
            break;
        }
        if (rc == RH_ETOOLONG) {
            rhd_log("client %llu: line longer than %d bytes", (unsigned long long)c->id,
                    PROTO_MAX_LINE);
            post_msg(c, RHD_MSG_TOOLONG, NULL, 0);
        } else {
            if (is_blank_line(line, len)) continue;
            int g = gate_line(c, line, len);
            if (g < 0) return;
            if (g > 0) continue;
            char clean[256];
            rhd_log_clean(clean, sizeof clean, line, len, 200);
            rhd_log("client %llu > %s", (unsigned long long)c->id, clean);
            post_msg(c, RHD_MSG_LINE, line, len);
        }
        if (c->closing) return;
        c->inflight++;
    }
    if (c->eof_seen) {
        if (empty && !c->eof_posted) {
            c->eof_posted = 1;
            post_msg(c, RHD_MSG_EOF, NULL, 0);
        }
        return;
    }
    int want = !throttled(c);
    if (want && !c->reading) {
        if (uv_read_start(&c->u.s, on_alloc, on_read) < 0) {
            client_close(c);
            return;
        }
        c->reading = 1;
    } else if (!want && c->reading) {
        uv_read_stop(&c->u.s);
        c->reading = 0;
    }
}

static void on_read(uv_stream_t *st, ssize_t nread, const uv_buf_t *buf)
{
    rhd_client *c = st->data;
    if (nread == 0) return; /* EAGAIN: nothing this time, not EOF */
    if (nread == UV_EOF) {
        uv_read_stop(st);
        c->reading = 0;
        c->eof_seen = 1;
        /* bytes after the last LF are not a line (docs/protocol-syntax.md) */
        if (proto_reader_pending(c->rd))
            rhd_log("client %llu: %zu bytes after the last LF ignored", (unsigned long long)c->id,
                    proto_reader_pending(c->rd));
        client_pump(c);
        return;
    }
    if (nread < 0) {
        client_close(c);
        return;
    }
    if (proto_reader_feed(c->rd, buf->base, (size_t)nread) < 0) {
        rhd_log("client %llu: out of memory in the line reader", (unsigned long long)c->id);
        client_close(c);
        return;
    }
    client_pump(c);
}

/* ---- accepting ---- */

static void on_connection(uv_stream_t *server, int status)
{
    rhd_server *s = server->data;
    if (status < 0) {
        rhd_log("accept: %s", uv_strerror(status));
        return;
    }
    rhd_client *c = calloc(1, sizeof *c);
    if (!c) return;
    c->srv = s;
    int tcp = server == (uv_stream_t *)&s->tcp_srv;
    int rc = tcp ? uv_tcp_init(s->loop, &c->u.tcp) : uv_pipe_init(s->loop, &c->u.pipe, 0);
    if (rc < 0) {
        free(c);
        return;
    }
    c->u.h.data = c;
    c->id = ++s->last_id;
    c->next = s->clients;
    if (s->clients) s->clients->prev = c;
    s->clients = c;
    s->nclients++;
    if (uv_accept(server, &c->u.s) < 0) {
        client_close(c);
        return;
    }
    if (tcp) uv_tcp_nodelay(&c->u.tcp, 1);
    if (s->stopping) {
        client_close(c);
        return;
    }
    if (atomic_load(&s->q->nclients) >= RHD_MAX_CLIENTS) {
        static const char msg[] = "err busy too many clients\n";
        rhd_log("refused a connection: %d clients already", RHD_MAX_CLIENTS);
        client_push(c, rhd_blob_new(c->id, RHD_OUT_EVENT, msg, sizeof msg - 1));
        client_finish(c);
        return;
    }
    if (!(c->rd = proto_reader_new(PROTO_MAX_LINE))) {
        client_close(c);
        return;
    }
    c->counted = 1;
    c->tcp = tcp;
    atomic_fetch_add(&s->q->nclients, 1);
    rhd_log("client %llu connected (%s)", (unsigned long long)c->id, tcp ? "tcp" : "unix");
    client_pump(c);
}

/* ---- the engine's output ---- */

static void stop_server(rhd_server *s);

static void deliver(rhd_server *s, rhd_blob *b)
{
    if (b->kind == RHD_OUT_EXIT) {
        free(b);
        stop_server(s);
        return;
    }
    if (b->client == RHD_ALL_CLIENTS) {
        for (rhd_client *c = s->clients; c; c = c->next) {
            if (!c->counted || c->closing) continue;
            rhd_blob *copy = rhd_blob_new(c->id, b->kind, b->text, b->len);
            if (copy) client_push(c, copy);
        }
        free(b);
        return;
    }
    rhd_client *c = client_find(s, b->client);
    if (!c) {
        free(b);
        return;
    }
    switch (b->kind) {
    case RHD_OUT_CLOSE:
        free(b);
        client_finish(c);
        break;
    case RHD_OUT_REPLY:
        c->inflight--;
        client_push(c, b);
        client_pump(c);
        break;
    default:
        client_push(c, b);
    }
}

static void on_wake(uv_async_t *h)
{
    rhd_server *s = h->data;
    rhd_blob *b = rhd_outbox_take(s->q);
    while (b) {
        rhd_blob *next = b->next;
        if (b->kind == RHD_OUT_RECORD && b->raw) {
            /* records for a client that is gone or not reading are not formatted: those
             * already under way when it filled up are counted as dropped here */
            rhd_client *c = client_find(s, b->client);
            if (!c || c->closing || c->shut || c->dropping) {
                if (c) c->dropped += b->dropped + b->nrec;
                free(b);
                b = NULL;
            } else {
                b = rhd_streams_render(b);
            }
        }
        if (b) deliver(s, b);
        b = next;
    }
}

/* ---- signals and the end ---- */

static const char *signal_name(int signum, char *buf, size_t len)
{
    switch (signum) {
    case SIGINT:
        return "SIGINT";
    case SIGTERM:
        return "SIGTERM";
    case SIGQUIT:
        return "SIGQUIT";
    case SIGHUP:
        return "SIGHUP";
    case SIGALRM:
        return "SIGALRM";
    case SIGVTALRM:
        return "SIGVTALRM";
    case SIGPROF:
        return "SIGPROF";
    case SIGXCPU:
        return "SIGXCPU";
    case SIGPWR:
        return "SIGPWR";
    case SIGIO:
        return "SIGIO";
    case SIGSTKFLT:
        return "SIGSTKFLT";
    }
    if (signum >= SIGRTMIN && signum <= SIGRTMAX) {
        snprintf(buf, len, "SIGRTMIN+%d", signum - SIGRTMIN);
        return buf;
    }
    snprintf(buf, len, "signal %d", signum);
    return buf;
}

/* Every signal whose default is to end the process and that can be caught ends it the way
 * SIGTERM does (the step finishes, waits are answered, `event shutdown`, recordings closed,
 * the socket removed), except SIGHUP, which reopens the log (logrotate's convention; the
 * run and a recording go on).  SIGPIPE, SIGXFSZ (a write past RLIMIT_FSIZE fails with EFBIG
 * instead), SIGUSR1 and SIGUSR2 are ignored (main.c).  The faults (SIGSEGV, SIGBUS, SIGFPE,
 * SIGILL, SIGABRT, SIGSYS, SIGTRAP) keep their default: after one there is nothing to trust. */
static void on_signal(uv_signal_t *h, int signum)
{
    rhd_server *s = h->data;
    char buf[32];
    const char *name = signal_name(signum, buf, sizeof buf);
    if (signum == SIGHUP) {
        int rc = rhd_log_reopen();
        if (rc < 0)
            rhd_log("SIGHUP received: cannot reopen the log (%s): still writing the old one",
                    strerror(errno));
        else
            rhd_log("SIGHUP received: %s",
                    rc ? "logging to stderr, nothing to reopen" : "log reopened");
        return;
    }
    rhd_log("%s received: stopping after the current step", name);
    rhd_msg *m = rhd_msg_new(RHD_ALL_CLIENTS, RHD_MSG_SHUTDOWN, NULL, 0);
    if (m) rhd_inbox_post(s->q, m);
}

static void on_linger(uv_timer_t *t)
{
    rhd_server *s = t->data;
    for (rhd_client *c = s->clients; c; c = c->next)
        client_close(c);
}

static void close_handles(rhd_server *s)
{
    if (s->have_unix) uv_close((uv_handle_t *)&s->unix_srv, NULL);
    if (s->have_tcp) uv_close((uv_handle_t *)&s->tcp_srv, NULL);
    s->have_unix = s->have_tcp = 0;
    if (s->socket_bound) rhd_unix_remove(s->socket_path, &s->socket_st);
    s->socket_bound = 0;
    if (s->handles_open) {
        uv_mutex_lock(&s->q->out_mu);
        s->q->wake = NULL;
        uv_mutex_unlock(&s->q->out_mu);
        uv_close((uv_handle_t *)&s->wake, NULL);
        for (int i = 0; i < s->nsigs; i++)
            uv_close((uv_handle_t *)&s->sigs[i], NULL);
        s->nsigs = 0;
        s->handles_open = 0;
    }
}

static void stop_server(rhd_server *s)
{
    if (s->stopping) return;
    s->stopping = 1;
    if (s->engine) uv_thread_join(s->engine); /* it has posted its last blob */
    s->engine = NULL;
    on_wake(&s->wake); /* nothing should be left, but deliver it if it is */
    close_handles(s);
    for (rhd_client *c = s->clients; c; c = c->next) {
        purge_records(c);
        client_finish(c);
    }
    if (s->nclients == 0) {
        s->linger_closed = 1;
        uv_close((uv_handle_t *)&s->linger, NULL);
    } else {
        uv_timer_start(&s->linger, on_linger, RHD_LINGER_MS, 0);
    }
    rhd_log("stopped listening; closing %d connection(s)", s->nclients);
}

/* ---- set-up ---- */

static int fail(rhd_server *s, int status)
{
    close_handles(s);
    s->stopping = 1;
    s->linger_closed = 1;
    uv_close((uv_handle_t *)&s->linger, NULL);
    uv_run(s->loop, UV_RUN_DEFAULT);
    return status;
}

int rhd_server_init(rhd_server **out, uv_loop_t *loop, rhd_queues *q, const char *socket_path,
                    const struct sockaddr *tcp, const char *token, char *why, size_t whylen)
{
    rhd_server *s = calloc(1, sizeof *s);
    *out = s;
    if (!s || !(s->socket_path = strdup(socket_path)) || (token && !(s->token = strdup(token)))) {
        snprintf(why, whylen, "out of memory");
        return RHD_EXIT_FAIL;
    }
    s->loop = loop;
    s->q = q;
    uv_timer_init(loop, &s->linger);
    s->linger.data = s;
    uv_async_init(loop, &s->wake, on_wake);
    s->wake.data = s;
    s->handles_open = 1;

    uv_pipe_init(loop, &s->unix_srv, 0);
    s->unix_srv.data = s;
    s->have_unix = 1;
    int rc = rhd_unix_bind(&s->unix_srv, socket_path, &s->socket_st, why, whylen);
    if (rc) return fail(s, rc);
    s->socket_bound = 1;
    if ((rc = uv_listen((uv_stream_t *)&s->unix_srv, 128, on_connection)) < 0) {
        snprintf(why, whylen, "cannot listen on %s: %s", socket_path, uv_strerror(rc));
        return fail(s, RHD_EXIT_FAIL);
    }
    rhd_log("listening on unix:%s", socket_path);

    if (tcp) {
        uv_tcp_init(loop, &s->tcp_srv);
        s->tcp_srv.data = s;
        s->have_tcp = 1;
        rc = uv_tcp_bind(&s->tcp_srv, tcp, 0);
        if (rc == 0) rc = uv_listen((uv_stream_t *)&s->tcp_srv, 128, on_connection);
        char name[INET6_ADDRSTRLEN] = "?";
        struct sockaddr_storage bound;
        int blen = sizeof bound;
        int port = 0;
        if (rc == 0 &&
            (rc = uv_tcp_getsockname(&s->tcp_srv, (struct sockaddr *)&bound, &blen)) == 0) {
            if (bound.ss_family == AF_INET6) {
                uv_ip6_name((struct sockaddr_in6 *)&bound, name, sizeof name);
                port = ntohs(((struct sockaddr_in6 *)&bound)->sin6_port);
            } else {
                uv_ip4_name((struct sockaddr_in *)&bound, name, sizeof name);
                port = ntohs(((struct sockaddr_in *)&bound)->sin_port);
            }
        }
        if (rc < 0) {
            snprintf(why, whylen, "cannot listen on TCP: %s", uv_strerror(rc));
            return fail(s, RHD_EXIT_FAIL);
        }
        rhd_log("listening on tcp:%s:%d", name, port);
    }

    int sigs[RHD_MAX_SIGNALS], nsigs = 0;
    const int fixed[] = {SIGINT,  SIGTERM, SIGQUIT, SIGHUP, SIGALRM,  SIGVTALRM,
                         SIGPROF, SIGXCPU, SIGPWR,  SIGIO,  SIGSTKFLT};
    for (size_t i = 0; i < sizeof fixed / sizeof *fixed; i++)
        sigs[nsigs++] = fixed[i];
    for (int sig = SIGRTMIN; sig <= SIGRTMAX && nsigs < RHD_MAX_SIGNALS; sig++)
        sigs[nsigs++] = sig;
    for (int i = 0; i < nsigs; i++) {
        uv_signal_t *h = &s->sigs[s->nsigs];
        if (uv_signal_init(loop, h) < 0) continue;
        h->data = s;
        s->nsigs++;
        if ((rc = uv_signal_start(h, on_signal, sigs[i])) < 0)
            rhd_log("cannot catch signal %d: %s", sigs[i], uv_strerror(rc));
    }
    uv_mutex_lock(&q->out_mu);
    q->wake = &s->wake;
    uv_mutex_unlock(&q->out_mu);
    return 0;
}

void rhd_server_engine_started(rhd_server *s, uv_thread_t *engine)
{
    s->engine = engine;
}

void rhd_server_abort(rhd_server *s)
{
    s->engine = NULL;
    stop_server(s);
}

void rhd_server_free(rhd_server *s)
{
    if (!s) return;
    free(s->socket_path);
    if (s->token) memset(s->token, 0, strlen(s->token));
    free(s->token);
    free(s);
}
