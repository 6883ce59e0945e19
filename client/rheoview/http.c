/* rheoview's web server; see http.h. */
#include "http.h"

#include <arpa/inet.h>
#include <errno.h>
#include <microhttpd.h>
#include <netinet/in.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "addr.h"

#define RV_MAX_CONNECTIONS 64
#define RV_HEADER_MEMORY   (32 * 1024) /* per connection: a request's headers must fit */
#define RV_IDLE_TIMEOUT    30          /* seconds: a connection that moves nothing is closed */
#define RV_SSE_BLOCK       (16 * 1024)

typedef struct rv_file {
    const char *url, *path, *type;
    char *data;
    size_t len;
} rv_file;

static const rv_file rv_files_template[] = {
    {"/", "index.html", "text/html; charset=utf-8", NULL, 0},
    {"/rheoview.js", "rheoview.js", "text/javascript; charset=utf-8", NULL, 0},
    {"/rheoview.css", "rheoview.css", "text/css; charset=utf-8", NULL, 0},
    {"/vendor/uplot/uPlot.iife.min.js", "vendor/uplot/uPlot.iife.min.js",
     "text/javascript; charset=utf-8", NULL, 0},
    {"/vendor/uplot/uPlot.min.css", "vendor/uplot/uPlot.min.css", "text/css; charset=utf-8", NULL,
     0},
    {"/vendor/uplot/LICENSE", "vendor/uplot/LICENSE", "text/plain; charset=utf-8", NULL, 0},
};
#define RV_NFILES (sizeof rv_files_template / sizeof rv_files_template[0])

/* The protocol commands a POST may send, and whether they take a number. */
static const struct {
    const char *name;
    int arg;
} rv_controls[] = {
    {"pause", 0}, {"resume", 0}, {"stop", 0}, {"set-rate", 1}, {"set-stress", 1},
};

struct rv_http {
    struct MHD_Daemon *d;
    rv_state *s;
    int port;
    int v6;
    rv_file files[RV_NFILES];
};

/* One request's context: a POST's body as it arrives. */
typedef struct rv_req {
    char body[RV_MAX_BODY + 1];
    size_t n;
    int toobig;
} rv_req;

/* One event stream. */
typedef struct rv_sse {
    rv_state *s;
    rv_cursor cur;
    rv_buf out;
    size_t off;
    double last_sent;
    int started;
} rv_sse;

/* ---- the address ---- */

int rv_listen_parse(const char *spec, struct sockaddr_storage *ss, char *why, size_t wl)
{
    char host[64];
    switch (proto_addr_parse(spec, ss, host, sizeof host)) {
    case PROTO_ADDR_OK:
        return 0;
    case PROTO_ADDR_NOT_IP:
        snprintf(why, wl, "--listen %.80s: '%.63s' is not an IP address", spec, host);
        break;
    case PROTO_ADDR_NOT_LOOPBACK:
        snprintf(why, wl,
                 "--listen %.80s: refusing a non-loopback address (rheoview has no "
                 "authentication; use 127.0.0.1 or [::1])",
                 spec);
        break;
    case PROTO_ADDR_SYNTAX:
    default:
        snprintf(why, wl, "--listen %.80s: expected HOST:PORT, e.g. 127.0.0.1:7180", spec);
    }
    return -1;
}

/* ---- the static files ---- */

static int load_file(const char *dir, rv_file *f, char *why, size_t wl)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, f->path);
    FILE *fp = fopen(path, "rb");
    if (!fp) {
        snprintf(why, wl, "cannot open %s: %s (the page's files; --www DIR names them)", path,
                 strerror(errno));
        return -1;
    }
    rv_buf b = {0};
    char tmp[65536];
    size_t k;
    while ((k = fread(tmp, 1, sizeof tmp, fp)) > 0)
        rv_buf_add(&b, tmp, k);
    int bad = ferror(fp) || b.err;
    fclose(fp);
    if (bad) {
        rv_buf_free(&b);
        snprintf(why, wl, "cannot read %s", path);
        return -1;
    }
    f->data = b.p ? b.p : strdup("");
    f->len = b.n;
    return f->data ? 0 : -1;
}

/* ---- responses ---- */

static enum MHD_Result send_buf(struct MHD_Connection *conn, unsigned code, const char *type,
                                const void *data, size_t len, enum MHD_ResponseMemoryMode mode)
{
    struct MHD_Response *r = MHD_create_response_from_buffer(len, (void *)data, mode);
    if (!r) return MHD_NO;
    MHD_add_response_header(r, "Content-Type", type);
    MHD_add_response_header(r, "Cache-Control", "no-store");
    MHD_add_response_header(r, "X-Content-Type-Options", "nosniff");
    MHD_add_response_header(r, "Content-Security-Policy",
                            "default-src 'self'; img-src 'self' data:; frame-ancestors 'none'");
    enum MHD_Result rc = MHD_queue_response(conn, code, r);
    MHD_destroy_response(r);
    return rc;
}

static enum MHD_Result send_text(struct MHD_Connection *conn, unsigned code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static enum MHD_Result send_text(struct MHD_Connection *conn, unsigned code, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(msg, sizeof msg - 1, fmt, ap);
    va_end(ap);
    if (k < 0) k = 0;
    if ((size_t)k > sizeof msg - 2) k = (int)sizeof msg - 2;
    msg[k++] = '\n';
    msg[k] = '\0';
    return send_buf(conn, code, "text/plain; charset=utf-8", msg, (size_t)k, MHD_RESPMEM_MUST_COPY);
}

/* ---- who may ask ---- */

/* Whether a Host header names this server: a loopback literal or localhost, and our port. */
static int host_ok(const rv_http *h, const char *host)
{
    if (!host) return 0;
    const char *port;
    char name[64];
    if (host[0] == '[') {
        const char *close = strchr(host, ']');
        if (!close || (size_t)(close - host - 1) >= sizeof name) return 0;
        memcpy(name, host + 1, (size_t)(close - host - 1));
        name[close - host - 1] = '\0';
        port = close[1] == ':' ? close + 2 : NULL;
        if (close[1] && close[1] != ':') return 0;
    } else {
        const char *colon = strchr(host, ':');
        size_t n = colon ? (size_t)(colon - host) : strlen(host);
        if (n >= sizeof name) return 0;
        memcpy(name, host, n);
        name[n] = '\0';
        port = colon ? colon + 1 : NULL;
    }
    long p = 80;
    if (port) {
        char *end;
        p = strtol(port, &end, 10);
        if (!*port || *end) return 0;
    }
    if (p != h->port) return 0;
    return proto_addr_is_loopback(name);
}

/* ---- the event stream ---- */

static void wait_until(rv_state *s, double mono_deadline)
{
    struct timespec ts;
    double whole = (double)(long)mono_deadline;
    ts.tv_sec = (time_t)whole;
    ts.tv_nsec = (long)((mono_deadline - whole) * 1e9);
    if (ts.tv_nsec >= 1000000000L) ts.tv_nsec = 999999999L;
    pthread_cond_timedwait(&s->cv, &s->mu, &ts);
}

static ssize_t sse_read(void *cls, uint64_t pos, char *buf, size_t max)
{
    rv_sse *c = cls;
    rv_state *s = c->s;
    (void)pos;
    if (c->off >= c->out.n) {
        rv_buf_clear(&c->out);
        c->off = 0;
        if (!c->started) rv_buf_puts(&c->out, "retry: 1000\n\n");
        pthread_mutex_lock(&s->mu);
        for (;;) {
            if (s->quit) {
                pthread_mutex_unlock(&s->mu);
                return MHD_CONTENT_READER_END_OF_STREAM;
            }
            double now = rv_mono();
            if (c->cur.fresh || s->version != c->cur.version) {
                double due = c->last_sent + RV_SSE_PERIOD;
                if (now >= due) {
                    rv_buf_puts(&c->out, "event: update\ndata: ");
                    rv_compose(s, &c->cur, &c->out);
                    rv_buf_puts(&c->out, "\n\n");
                    break;
                }
                wait_until(s, due);
            } else if (now >= c->last_sent + RV_SSE_KEEPALIVE) {
                rv_buf_puts(&c->out, ": keep-alive\n\n");
                break;
            } else {
                wait_until(s, c->last_sent + RV_SSE_KEEPALIVE);
            }
        }
        pthread_mutex_unlock(&s->mu);
        c->started = 1;
        c->last_sent = rv_mono();
        if (c->out.err) return MHD_CONTENT_READER_END_WITH_ERROR;
    }
    size_t k = c->out.n - c->off;
    if (k > max) k = max;
    memcpy(buf, c->out.p + c->off, k);
    c->off += k;
    return (ssize_t)k;
}

static void sse_free(void *cls)
{
    rv_sse *c = cls;
    pthread_mutex_lock(&c->s->mu);
    c->s->viewers--;
    rv_state_changed(c->s);
    pthread_mutex_unlock(&c->s->mu);
    rv_buf_free(&c->out);
    free(c);
}

static enum MHD_Result serve_events(rv_http *h, struct MHD_Connection *conn)
{
    rv_sse *c = calloc(1, sizeof *c);
    if (!c) return send_text(conn, 500, "out of memory");
    c->s = h->s;
    c->cur.fresh = 1;
    c->last_sent = rv_mono() - RV_SSE_PERIOD;
    pthread_mutex_lock(&h->s->mu);
    h->s->viewers++;
    rv_state_changed(h->s);
    pthread_mutex_unlock(&h->s->mu);
    struct MHD_Response *r =
        MHD_create_response_from_callback(MHD_SIZE_UNKNOWN, RV_SSE_BLOCK, sse_read, c, sse_free);
    if (!r) {
        sse_free(c);
        return MHD_NO;
    }
    MHD_add_response_header(r, "Content-Type", "text/event-stream");
    MHD_add_response_header(r, "Cache-Control", "no-store");
    MHD_add_response_header(r, "X-Content-Type-Options", "nosniff");
    enum MHD_Result rc = MHD_queue_response(conn, 200, r);
    MHD_destroy_response(r);
    return rc;
}

static enum MHD_Result serve_state(rv_http *h, struct MHD_Connection *conn)
{
    rv_cursor cur = {.fresh = 1};
    rv_buf b = {0};
    pthread_mutex_lock(&h->s->mu);
    rv_compose(h->s, &cur, &b);
    pthread_mutex_unlock(&h->s->mu);
    if (b.err) {
        rv_buf_free(&b);
        return send_text(conn, 500, "out of memory");
    }
    /* MHD frees the buffer with free() */
    return send_buf(conn, 200, "application/json", b.p, b.n, MHD_RESPMEM_MUST_FREE);
}

/* ---- control ---- */

static int valid_number_text(const char *s)
{
    if (!*s || strlen(s) > 32) return 0;
    for (; *s; s++)
        if (!strchr("0123456789+-.eE", *s)) return 0;
    return 1;
}

static enum MHD_Result serve_control(rv_http *h, struct MHD_Connection *conn, const char *name,
                                     rv_req *q)
{
    rv_state *s = h->s;
    if (!s->control)
        return send_text(conn, 403,
                         "read-only: this rheoview was started without --control, it sends no "
                         "commands");
    const char *mark = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, "X-Rheoview");
    if (!mark || strcmp(mark, "1") != 0)
        return send_text(conn, 403, "a control request must carry the header X-Rheoview: 1");
    const char *origin = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, "Origin");
    const char *host = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, "Host");
    if (origin) {
        char want[128];
        snprintf(want, sizeof want, "http://%s", host ? host : "");
        if (strcmp(origin, want) != 0)
            return send_text(conn, 403, "cross-site request refused (Origin %.100s is not %s)",
                             origin, want);
    }
    int k = -1;
    for (size_t i = 0; i < sizeof rv_controls / sizeof rv_controls[0]; i++)
        if (strcmp(name, rv_controls[i].name) == 0) k = (int)i;
    if (k < 0)
        return send_text(conn, 404,
                         "no control '%.60s' (pause, resume, stop, set-rate, set-stress)", name);
    if (q->toobig) return send_text(conn, 413, "the body is longer than %d bytes", RV_MAX_BODY);
    /* the body, trimmed of blanks */
    char *b = q->body;
    while (*b == ' ' || *b == '\t' || *b == '\r' || *b == '\n')
        b++;
    size_t n = strlen(b);
    while (n && (b[n - 1] == ' ' || b[n - 1] == '\t' || b[n - 1] == '\r' || b[n - 1] == '\n'))
        b[--n] = '\0';
    rv_ctl *c = calloc(1, sizeof *c);
    if (!c) return send_text(conn, 500, "out of memory");
    if (rv_controls[k].arg) {
        if (!valid_number_text(b)) {
            free(c);
            return send_text(conn, 400, "%s wants a number as the body, e.g. 0.01", name);
        }
        snprintf(c->cmd, sizeof c->cmd, "%s %s", name, b);
    } else {
        if (n) {
            free(c);
            return send_text(conn, 400, "%s takes no argument", name);
        }
        snprintf(c->cmd, sizeof c->cmd, "%s", name);
    }

    pthread_mutex_lock(&s->mu);
    if (!s->connected) {
        pthread_mutex_unlock(&s->mu);
        free(c);
        return send_text(conn, 503, "not connected to rheod");
    }
    if (s->ctl_tail)
        s->ctl_tail->next = c;
    else
        s->ctl_head = c;
    s->ctl_tail = c;
    pthread_mutex_unlock(&s->mu);
    if (s->wake_w >= 0) {
        ssize_t w = write(s->wake_w, "c", 1); /* a full pipe is already a wake-up */
        (void)w;
    }
    pthread_mutex_lock(&s->mu);
    double deadline = rv_mono() + RV_CTL_TIMEOUT;
    while (!c->done && !s->quit && rv_mono() < deadline)
        wait_until(s, deadline);
    if (!c->done) {
        /* still queued: take it back; taken by the reader: it frees it when done */
        rv_ctl **pp = &s->ctl_head, *prev = NULL;
        while (*pp && *pp != c) {
            prev = *pp;
            pp = &(*pp)->next;
        }
        if (*pp) {
            *pp = c->next;
            if (s->ctl_tail == c) s->ctl_tail = prev;
            free(c);
        } else {
            c->abandoned = 1;
        }
        pthread_mutex_unlock(&s->mu);
        return send_text(conn, 504, "no reply from rheod within %g s", RV_CTL_TIMEOUT);
    }
    pthread_mutex_unlock(&s->mu);
    enum MHD_Result rc;
    if (c->status != 200) {
        rc = send_text(conn, (unsigned)c->status, "%s", c->reply);
    } else {
        rv_buf j = {0};
        rv_buf_puts(&j, "{\"command\":");
        rv_buf_json_str(&j, c->cmd);
        rv_buf_printf(&j,
                      ",\"ok\":%s,\"reply\":", strncmp(c->reply, "ok", 2) == 0 ? "true" : "false");
        rv_buf_json_str(&j, c->reply);
        rv_buf_puts(&j, "}");
        if (j.err) {
            rv_buf_free(&j);
            rc = send_text(conn, 500, "out of memory");
        } else {
            rc = send_buf(conn, 200, "application/json", j.p, j.n, MHD_RESPMEM_MUST_FREE);
        }
    }
    free(c);
    return rc;
}

/* ---- dispatch ---- */

static enum MHD_Result on_request(void *cls, struct MHD_Connection *conn, const char *url,
                                  const char *method, const char *version, const char *upload,
                                  size_t *upload_size, void **ctx)
{
    rv_http *h = cls;
    (void)version;
    rv_req *q = *ctx;
    if (!q) {
        /* the first call has the headers only; the body (if any) follows */
        q = calloc(1, sizeof *q);
        if (!q) return MHD_NO;
        *ctx = q;
        return MHD_YES;
    }
    if (*upload_size) {
        size_t k = *upload_size;
        if (q->n + k > RV_MAX_BODY) {
            q->toobig = 1;
        } else {
            memcpy(q->body + q->n, upload, k);
            q->n += k;
            q->body[q->n] = '\0';
        }
        *upload_size = 0;
        return MHD_YES;
    }
    const char *host = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, "Host");
    if (!host_ok(h, host))
        return send_text(conn, 403,
                         "Host '%.100s' is not this server (ask for http://127.0.0.1:%d/ or "
                         "http://localhost:%d/)",
                         host ? host : "", h->port, h->port);
    int get = strcmp(method, "GET") == 0 || strcmp(method, "HEAD") == 0;
    int post = strcmp(method, "POST") == 0;
    if (post && strncmp(url, "/api/", 5) == 0) return serve_control(h, conn, url + 5, q);
    if (!get) {
        struct MHD_Response *r =
            MHD_create_response_from_buffer(sizeof "method not allowed\n" - 1,
                                            (void *)"method not allowed\n", MHD_RESPMEM_PERSISTENT);
        if (!r) return MHD_NO;
        MHD_add_response_header(r, "Allow", post ? "GET, HEAD" : "GET, HEAD, POST");
        MHD_add_response_header(r, "Content-Type", "text/plain; charset=utf-8");
        enum MHD_Result rc = MHD_queue_response(conn, 405, r);
        MHD_destroy_response(r);
        return rc;
    }
    if (strcmp(url, "/events") == 0) return serve_events(h, conn);
    if (strcmp(url, "/api/state") == 0) return serve_state(h, conn);
    for (size_t i = 0; i < RV_NFILES; i++)
        if (strcmp(url, h->files[i].url) == 0 ||
            (strcmp(h->files[i].url, "/") == 0 && strcmp(url, "/index.html") == 0))
            return send_buf(conn, 200, h->files[i].type, h->files[i].data, h->files[i].len,
                            MHD_RESPMEM_PERSISTENT);
    return send_text(conn, 404, "not found: %.200s", url);
}

static void on_completed(void *cls, struct MHD_Connection *conn, void **ctx,
                         enum MHD_RequestTerminationCode why)
{
    (void)cls;
    (void)conn;
    (void)why;
    free(*ctx);
    *ctx = NULL;
}

/* Defence in depth: the socket is bound to loopback, so only local peers reach it anyway. */
static enum MHD_Result on_accept(void *cls, const struct sockaddr *addr, socklen_t len)
{
    (void)cls;
    return proto_sockaddr_is_loopback(addr, len) ? MHD_YES : MHD_NO;
}

static void mhd_log(void *cls, const char *fmt, va_list ap)
{
    (void)cls;
    fprintf(stderr, "rheoview: http: ");
    vfprintf(stderr, fmt, ap);
}

int rv_http_start(rv_http **out, rv_state *s, const struct sockaddr_storage *ss, const char *www,
                  char *why, size_t wl)
{
    rv_http *h = calloc(1, sizeof *h);
    if (!h) {
        snprintf(why, wl, "out of memory");
        return -1;
    }
    h->s = s;
    memcpy(h->files, rv_files_template, sizeof h->files);
    for (size_t i = 0; i < RV_NFILES; i++)
        if (load_file(www, &h->files[i], why, wl) < 0) {
            rv_http_stop(h);
            return -1;
        }
    /* The socket is bound here, not by MHD, so that the port (0: any free one) is known
     * before the first request can ask for it, and a failure can say why. */
    h->v6 = ss->ss_family == AF_INET6;
    socklen_t sl = h->v6 ? sizeof(struct sockaddr_in6) : sizeof(struct sockaddr_in);
    int fd = socket(ss->ss_family, SOCK_STREAM | SOCK_CLOEXEC, 0);
    int one = 1;
    struct sockaddr_storage bound;
    socklen_t bl = sizeof bound;
    if (fd < 0 || setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) < 0 ||
        bind(fd, (const struct sockaddr *)ss, sl) < 0 || listen(fd, 64) < 0 ||
        getsockname(fd, (struct sockaddr *)&bound, &bl) < 0) {
        snprintf(why, wl, "cannot listen: %s", strerror(errno));
        if (fd >= 0) close(fd);
        rv_http_stop(h);
        return -1;
    }
    h->port = ntohs(h->v6 ? ((struct sockaddr_in6 *)&bound)->sin6_port
                          : ((struct sockaddr_in *)&bound)->sin_port);
    unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_THREAD_PER_CONNECTION |
                     MHD_USE_POLL | MHD_USE_ERROR_LOG | (h->v6 ? MHD_USE_IPv6 : 0);
    h->d = MHD_start_daemon(
        flags, 0, on_accept, NULL, on_request, h, MHD_OPTION_EXTERNAL_LOGGER, mhd_log, NULL,
        MHD_OPTION_LISTEN_SOCKET, fd, MHD_OPTION_CONNECTION_LIMIT, (unsigned)RV_MAX_CONNECTIONS,
        MHD_OPTION_CONNECTION_MEMORY_LIMIT, (size_t)RV_HEADER_MEMORY, MHD_OPTION_CONNECTION_TIMEOUT,
        (unsigned)RV_IDLE_TIMEOUT, MHD_OPTION_NOTIFY_COMPLETED, on_completed, NULL, MHD_OPTION_END);
    if (!h->d) {
        snprintf(why, wl, "libmicrohttpd did not start");
        close(fd);
        rv_http_stop(h);
        return -1;
    }
    *out = h;
    return 0;
}

int rv_http_port(const rv_http *h)
{
    return h->port;
}

void rv_http_stop(rv_http *h)
{
    if (!h) return;
    pthread_mutex_lock(&h->s->mu);
    h->s->quit = 1;
    pthread_cond_broadcast(&h->s->cv);
    pthread_mutex_unlock(&h->s->mu);
    if (h->d) MHD_stop_daemon(h->d);
    for (size_t i = 0; i < RV_NFILES; i++)
        free(h->files[i].data);
    free(h);
}
