/* rheoview: a live view of rheod in a browser.
 *
 *   rheoview --socket PATH [--listen HOST:PORT] [--www DIR] [--control]
 *
 * A client of the protocol like rheoctl (it reuses rheoctl's connection code): it connects
 * to rheod, subscribes to the stress and control streams, polls `status`, `get-stress` and
 * `get-hist`, and serves what it learns to browsers on a loopback address (http.h). It never
 * touches the simulation otherwise; with --control the page can send pause, resume, stop,
 * set-rate and set-stress.
 *
 * The main thread is the reader: it alone talks to rheod, one command at a time, and writes
 * the shared state (state.h) under its lock. Records are asked for at a rate that keeps a
 * screen busy and the daemon idle: `every` is chosen from the measured step rate so that
 * about RV_RECORDS_PER_S records a second arrive (re-chosen when the rate changes by more
 * than a factor 2), and the series is decimated further in state.c. `get-hist` fits two
 * Gaussians to up to 262144 samples in the simulation thread (0.1-0.3 s at the full series),
 * so while the sample moves it is asked for at most every RV_HIST_PERIOD seconds and at most
 * RV_HIST_BUDGET of the time, measured by its round trip; once more when it stops. When rheod goes
 * away the reader says so in the state and tries again every RV_RETRY seconds. */
#define _GNU_SOURCE /* pipe2 */
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "conn.h"
#include "http.h"
#include "reply.h"
#include "state.h"

/* Where the page's files are installed, relative to the installed binary's directory (or
 * absolute): CMake's install directories, compiled in (CMakeLists.txt); the build tree keeps
 * them at ../share/rheod/www beside bin/. */
#ifndef RHEOVIEW_WWW_INSTALLED
#define RHEOVIEW_WWW_INSTALLED "../share/rheod/www"
#endif

#define RV_RECORDS_PER_S  50.0 /* records a second asked of rheod */
#define RV_EVERY_IDLE     100  /* every= while the step rate is not known */
#define RV_POLL_PERIOD    0.25 /* seconds between status/get-stress polls */
#define RV_HIST_PERIOD    1.0  /* seconds between get-hist polls, at least */
#define RV_HIST_MAX       60.0 /* and at most */
#define RV_HIST_BUDGET    0.01 /* share of the simulation thread's time get-hist may take */
#define RV_RETRY          0.5  /* seconds between connection attempts */
#define RV_REPLY_TIMEOUT  60.0 /* seconds for one reply (a large prepare holds the queue) */
#define RV_DEFAULT_LISTEN "127.0.0.1:7180"

typedef struct reader {
    rv_state *s;
    rc_conn *c;
    int wake_r;
    int dirty;                  /* something changed since the last broadcast */
    double rate_t0, rate_step0; /* for the step rate */
    long every;
    double step_now;  /* the step of the last status */
    int moving;       /* the last status said state=running */
    double hist_step; /* the step of the last get-hist */
} reader;

static void on_signal(int sig)
{
    (void)sig;
    rc_interrupted = 1;
}

static void usage(FILE *f)
{
    fputs("usage: rheoview --socket PATH [--listen HOST:PORT] [--www DIR] [--control]\n"
          "\n"
          "Serves a live view of the rheod at PATH to a browser, on a loopback address.\n"
          "  -s, --socket PATH    rheod's Unix socket (default: $RHEOD_SOCKET)\n"
          "  -l, --listen H:P     where to serve (default " RV_DEFAULT_LISTEN "; port 0: any\n"
          "                       free one; only 127.x.x.x, localhost or [::1])\n"
          "      --www DIR        the page's files (default: where they are installed,\n"
          "                       " RHEOVIEW_WWW_INSTALLED " beside the binary)\n"
          "      --control        let the page pause, resume, stop, set-rate, set-stress\n"
          "  -h, --help           this text\n"
          "      --version\n"
          "\n"
          "Prints the URL on stdout once it serves; stops on SIGINT/SIGTERM (exit 0).\n"
          "Exit status: 1 when it cannot serve (address in use, no page files), 2 for a bad\n"
          "command line (a non-loopback --listen among them).\n",
          f);
}

/* ---- replies into the state ---- */

/* An ok reply's keys as a JSON object (with "ok":true), or {"ok":false,"error":LINE}. With
 * rows, a table's rows as "rows":[[...],...] and its columns as "cols". */
static void reply_json(const rc_reply *r, rv_buf *b)
{
    rv_buf_clear(b);
    if (!r->ok) {
        rv_buf_puts(b, "{\"ok\":false,\"error\":");
        rv_buf_json_str(b, r->line);
        rv_buf_puts(b, "}");
        return;
    }
    rv_buf_puts(b, "{\"ok\":true");
    for (int i = 0; i < r->nkv; i++) {
        if (strcmp(r->keys[i], "rows") == 0 || strcmp(r->keys[i], "cols") == 0) continue;
        rv_buf_puts(b, ",");
        rv_buf_json_str(b, r->keys[i]);
        rv_buf_puts(b, ":");
        rv_buf_json_val(b, r->vals[i]);
    }
    if (r->is_table) {
        rv_buf_puts(b, ",\"cols\":[");
        for (int i = 0; i < r->ncols; i++) {
            if (i) rv_buf_puts(b, ",");
            rv_buf_json_str(b, r->cols[i]);
        }
        rv_buf_puts(b, "],\"rows\":[");
        for (long k = 0; k < r->have_rows; k++) {
            if (k) rv_buf_puts(b, ",");
            rv_buf_puts(b, "[");
            char *row = strdup(r->rows[k]);
            char *w[64];
            int n = row ? rc_split_words(row, w, 64) : 0;
            for (int i = 0; i < n; i++) {
                if (i) rv_buf_puts(b, ",");
                rv_buf_json_val(b, w[i]);
            }
            free(row);
            rv_buf_puts(b, "]");
        }
        rv_buf_puts(b, "]");
    }
    rv_buf_puts(b, "}");
}

/* ---- asynchronous lines ---- */

static const char *word_val(char **w, int n, const char *key)
{
    size_t k = strlen(key);
    for (int i = 2; i < n; i++)
        if (strncmp(w[i], key, k) == 0 && w[i][k] == '=') return w[i] + k + 1;
    return NULL;
}

static double word_num(char **w, int n, const char *key)
{
    const char *v = word_val(w, n, key);
    double x;
    if (!v || rc_parse_double(v, &x) < 0) return NAN;
    return x;
}

static int on_async(void *ud, const char *line, size_t len)
{
    reader *r = ud;
    rv_state *s = r->s;
    char copy[RV_EVENT_LEN];
    if (len >= sizeof copy) len = sizeof copy - 1; /* records and events are far shorter */
    memcpy(copy, line, len);
    copy[len] = '\0';
    char work[RV_EVENT_LEN];
    memcpy(work, copy, len + 1);
    char *w[40];
    int n = rc_split_words(work, w, 40);
    if (n < 2) return 0;
    pthread_mutex_lock(&s->mu);
    if (strcmp(w[0], "data") == 0) {
        s->records++;
        if (strcmp(w[1], "stress") == 0) {
            rv_point p = {.step = word_num(w, n, "step"),
                          .time = word_num(w, n, "time"),
                          .strain = word_num(w, n, "strain"),
                          .gdot = word_num(w, n, "gdot"),
                          .sxy = word_num(w, n, "sxy"),
                          .p = word_num(w, n, "p"),
                          .target = NAN};
            if (isfinite(p.step)) rv_series_add(s, &p);
        } else if (strcmp(w[1], "control") == 0) {
            rv_series_control(s, word_num(w, n, "step"), word_num(w, n, "target"));
        }
    } else if (strcmp(w[0], "event") == 0) {
        if (strcmp(w[1], "dropped") == 0) {
            double k = word_num(w, n, "n");
            if (isfinite(k)) s->dropped += (long)k;
        }
        rv_event_add(s, "%s", copy);
    }
    r->dirty = 1;
    pthread_mutex_unlock(&s->mu);
    return 0;
}

static void flush_dirty(reader *r)
{
    if (!r->dirty) return;
    pthread_mutex_lock(&r->s->mu);
    rv_state_changed(r->s);
    pthread_mutex_unlock(&r->s->mu);
    r->dirty = 0;
}

/* ---- commands ---- */

static int command(reader *r, const char *cmd, rc_reply *rep, char *why, size_t wl)
{
    rc_wait w = {.timeout = RV_REPLY_TIMEOUT, .async_cb = on_async, .async_ud = r};
    return rc_command(r->c, cmd, rep, &w, why, wl);
}

static int subscribe(reader *r, long every, char *why, size_t wl)
{
    static const char *streams[] = {"stress", "control"};
    for (size_t i = 0; i < sizeof streams / sizeof streams[0]; i++) {
        char cmd[64];
        snprintf(cmd, sizeof cmd, "subscribe %s every=%ld", streams[i], every);
        rc_reply rep;
        rc_reply_init(&rep);
        int rc = command(r, cmd, &rep, why, wl);
        if (rc == 0 && !rep.ok) {
            snprintf(why, wl, "%s: %s", cmd, rep.line);
            rc = RC_EPROTO;
        }
        rc_reply_free(&rep);
        if (rc < 0) return rc;
    }
    r->every = every;
    pthread_mutex_lock(&r->s->mu);
    r->s->every = every;
    r->dirty = 1;
    pthread_mutex_unlock(&r->s->mu);
    return 0;
}

/* every= for a step rate (steps per second); a sample standing still says nothing about its
 * speed, so it gets RV_EVERY_IDLE (a fast run started later is met by 1000 records a second
 * at most, until the next measurement). */
static long every_for(double rate)
{
    if (!(rate > 0)) return RV_EVERY_IDLE;
    double e = rate / RV_RECORDS_PER_S;
    if (!(e >= 1)) return 1;
    if (e > 1e9) return 1000000000L;
    return (long)llround(e);
}

/* Sends cmd and stores its reply as JSON in *dst (version bumped). The reply is left in rep. */
static int poll_into(reader *r, const char *cmd, rv_buf *dst, unsigned long *ver, rc_reply *rep,
                     char *why, size_t wl)
{
    int rc = command(r, cmd, rep, why, wl);
    if (rc < 0) return rc;
    rv_buf tmp = {0};
    reply_json(rep, &tmp);
    pthread_mutex_lock(&r->s->mu);
    rv_buf t = *dst;
    *dst = tmp;
    (*ver)++;
    r->dirty = 1;
    pthread_mutex_unlock(&r->s->mu);
    rv_buf_free(&t);
    return 0;
}

/* status and get-stress; re-subscribes when the step rate has moved away from every. */
static int poll_fast(reader *r, char *why, size_t wl)
{
    rc_reply rep;
    rc_reply_init(&rep);
    int rc = poll_into(r, "status", &r->s->status, &r->s->status_ver, &rep, why, wl);
    if (rc == 0) {
        double step = NAN, now = rv_mono();
        rc_reply_double(&rep, "step", &step);
        /* stepping, by the state: a large sample may show one step in two replies */
        const char *state = rc_reply_get(&rep, "state");
        r->moving = !state || strcmp(state, "running") == 0;
        r->step_now = step;
        double dt = now - r->rate_t0;
        if (isfinite(step) && dt >= 1.0) {
            double rate = (step - r->rate_step0) / dt;
            r->rate_t0 = now;
            r->rate_step0 = step;
            long want = every_for(rate);
            /* only a moving sample says how fast it moves: a pause keeps every */
            if (rate > 0 && (want > 2 * r->every || 2 * want < r->every))
                rc = subscribe(r, want, why, wl);
        }
    }
    if (rc == 0) rc = poll_into(r, "get-stress", &r->s->stress, &r->s->stress_ver, &rep, why, wl);
    rc_reply_free(&rep);
    return rc;
}

static int poll_hist(reader *r, char *why, size_t wl)
{
    rc_reply rep;
    rc_reply_init(&rep);
    int rc = poll_into(r, "get-hist sxy bins=40", &r->s->hist, &r->s->hist_ver, &rep, why, wl);
    r->hist_step = r->step_now;
    if (rc == 0) rc_reply_double(&rep, "step", &r->hist_step);
    rc_reply_free(&rep);
    return rc;
}

/* Sends the control commands the browsers queued, one at a time. */
static int run_controls(reader *r, char *why, size_t wl)
{
    rv_state *s = r->s;
    for (;;) {
        pthread_mutex_lock(&s->mu);
        rv_ctl *c = s->ctl_head;
        if (c) {
            s->ctl_head = c->next;
            if (!s->ctl_head) s->ctl_tail = NULL;
            c->next = NULL;
        }
        pthread_mutex_unlock(&s->mu);
        if (!c) return 0;
        rc_reply rep;
        rc_reply_init(&rep);
        int rc = command(r, c->cmd, &rep, why, wl);
        pthread_mutex_lock(&s->mu);
        if (rc == 0) {
            c->status = 200;
            snprintf(c->reply, sizeof c->reply, "%s", rep.line);
            rv_event_add(s, "rheoview control: %s -> %s", c->cmd, rep.line);
        } else {
            c->status = 503;
            snprintf(c->reply, sizeof c->reply, "rheod did not answer: %s", why);
        }
        r->dirty = 1;
        if (c->abandoned) {
            free(c);
        } else {
            c->done = 1;
            pthread_cond_broadcast(&s->cv);
        }
        pthread_mutex_unlock(&s->mu);
        rc_reply_free(&rep);
        if (rc < 0) return rc;
    }
}

/* Answers every queued control command with 503 (rheod is not there). */
static void fail_controls(rv_state *s, const char *msg)
{
    pthread_mutex_lock(&s->mu);
    for (rv_ctl *c = s->ctl_head, *n; c; c = n) {
        n = c->next;
        c->next = NULL;
        c->status = 503;
        snprintf(c->reply, sizeof c->reply, "not connected to rheod: %s", msg);
        c->done = 1;
    }
    s->ctl_head = s->ctl_tail = NULL;
    pthread_cond_broadcast(&s->cv);
    pthread_mutex_unlock(&s->mu);
}

static void drain_wake(int fd)
{
    char buf[64];
    while (read(fd, buf, sizeof buf) > 0) {
    }
}

/* Waits up to seconds for rheod's socket (fd >= 0) or the wake-up pipe. */
static void wait_input(reader *r, int fd, double seconds)
{
    struct pollfd p[2] = {{.fd = r->wake_r, .events = POLLIN}, {.fd = fd, .events = POLLIN}};
    int ms = seconds <= 0 ? 0 : (int)(seconds * 1000.0) + 1;
    if (poll(p, fd >= 0 ? 2 : 1, ms) > 0 && (p[0].revents & POLLIN)) drain_wake(r->wake_r);
}

/* One connection to rheod, from connect to loss. Returns the error that ended it. */
static int session(reader *r, char *why, size_t wl)
{
    rv_state *s = r->s;
    int rc = rc_connect_unix(&r->c, s->socket_path, why, wl);
    if (rc < 0) return rc;
    r->step_now = r->hist_step = NAN;
    r->moving = 1;
    rc_reply rep;
    rc_reply_init(&rep);
    /* the step rate before subscribing, so the first records come at a sensible every= */
    double step0 = NAN, step1 = NAN, t0 = rv_mono();
    rc = poll_into(r, "status", &s->status, &s->status_ver, &rep, why, wl);
    if (rc == 0 && !rep.ok) { /* err busy: too many clients */
        snprintf(why, wl, "rheod refused: %s", rep.line);
        rc = RC_EPROTO;
    }
    if (rc == 0) rc_reply_double(&rep, "step", &step0);
    if (rc == 0) {
        wait_input(r, -1, 0.2);
        rc = command(r, "status", &rep, why, wl);
        if (rc == 0) rc_reply_double(&rep, "step", &step1);
    }
    double t1 = rv_mono();
    rc_reply_free(&rep);
    if (rc == 0) {
        pthread_mutex_lock(&s->mu);
        s->connected = 1;
        s->connects++;
        s->since = rv_wall();
        s->conn_msg[0] = '\0';
        rv_series_reset(s);
        rv_event_add(s, "rheoview connected to rheod at %s (step %.0f)", s->socket_path,
                     isfinite(step1) ? step1 : 0.0);
        r->dirty = 1;
        pthread_mutex_unlock(&s->mu);
        double rate = isfinite(step0) && isfinite(step1) ? (step1 - step0) / (t1 - t0) : 0;
        r->rate_t0 = t1;
        r->rate_step0 = isfinite(step1) ? step1 : 0;
        rc = subscribe(r, every_for(rate), why, wl);
    }
    double next_fast = 0, next_hist = 0;
    while (rc == 0) {
        rc = rc_poll_async(r->c, on_async, r, why, wl);
        if (rc < 0) break;
        double now = rv_mono();
        if (now >= next_fast) {
            rc = poll_fast(r, why, wl);
            next_fast = now + RV_POLL_PERIOD;
        }
        /* a sample that stands still has its final distribution, and asking costs no run
         * time: once, at once */
        int still = !r->moving && r->hist_step != r->step_now;
        if (rc == 0 && (now >= next_hist || still)) {
            double t0h = rv_mono();
            rc = poll_hist(r, why, wl);
            double cost = rv_mono() - t0h, period = cost / RV_HIST_BUDGET;
            if (period < RV_HIST_PERIOD) period = RV_HIST_PERIOD;
            if (period > RV_HIST_MAX) period = RV_HIST_MAX;
            next_hist = rv_mono() + period;
            pthread_mutex_lock(&s->mu);
            s->hist_cost = cost;
            s->hist_period = period;
            pthread_mutex_unlock(&s->mu);
        }
        if (rc == 0) rc = run_controls(r, why, wl);
        flush_dirty(r);
        if (rc < 0) break;
        /* async lines read along with a reply wait in the reader's buffer: take them first */
        rc = rc_poll_async(r->c, on_async, r, why, wl);
        if (rc < 0) break;
        flush_dirty(r);
        double left = (next_fast < next_hist ? next_fast : next_hist) - rv_mono();
        wait_input(r, rc_fd(r->c), left);
        if (rc_interrupted) rc = RC_EINTR;
    }
    rc_close(r->c);
    r->c = NULL;
    return rc;
}

static void run_reader(reader *r)
{
    rv_state *s = r->s;
    int said = 0; /* the first failure to connect has been logged */
    while (!rc_interrupted) {
        char why[RC_WHY_LEN] = "";
        int rc = session(r, why, sizeof why);
        if (rc == RC_EINTR || rc_interrupted) break;
        pthread_mutex_lock(&s->mu);
        int lost = s->connected;
        if (lost || !said || strcmp(s->conn_msg, why) != 0) {
            snprintf(s->conn_msg, sizeof s->conn_msg, "%s", why[0] ? why : rc_strerror(rc));
            if (lost) {
                s->since = rv_wall();
                rv_event_add(s, "rheoview lost rheod: %s; reconnecting", s->conn_msg);
            } else if (!said) {
                rv_event_add(s, "rheoview cannot reach rheod: %s; trying every %g s", s->conn_msg,
                             RV_RETRY);
            }
            said = 1;
            s->connected = 0;
            rv_state_changed(s);
        }
        pthread_mutex_unlock(&s->mu);
        fail_controls(s, why);
        double until = rv_mono() + RV_RETRY;
        while (!rc_interrupted && rv_mono() < until) {
            wait_input(r, -1, until - rv_mono());
            fail_controls(s, "reconnecting");
        }
    }
}

/* The page's files: --www, else the installed place beside the binary (a relocated prefix
 * keeps working), else the build tree's ../share/rheod/www; the first that has index.html. */
static int find_www(const char *given, char *out, size_t n)
{
    if (given) {
        snprintf(out, n, "%s", given);
        return 0;
    }
    char exe[PATH_MAX];
    ssize_t k = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (k <= 0) return -1;
    exe[k] = '\0';
    char *slash = strrchr(exe, '/');
    if (!slash) return -1;
    *slash = '\0';
    const char *cand[] = {RHEOVIEW_WWW_INSTALLED, "../share/rheod/www"};
    for (size_t i = 0; i < sizeof cand / sizeof cand[0]; i++) {
        char index[PATH_MAX + 64];
        if (cand[i][0] == '/')
            snprintf(out, n, "%s", cand[i]);
        else
            snprintf(out, n, "%s/%s", exe, cand[i]);
        snprintf(index, sizeof index, "%s/index.html", out);
        if (access(index, R_OK) == 0) return 0;
    }
    return -1;
}

int main(int argc, char **argv)
{
    const char *sock = getenv("RHEOD_SOCKET");
    const char *listen_spec = RV_DEFAULT_LISTEN;
    const char *www_opt = NULL;
    int control = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int more = i + 1 < argc;
        if ((strcmp(a, "-s") == 0 || strcmp(a, "--socket") == 0) && more) {
            sock = argv[++i];
        } else if ((strcmp(a, "-l") == 0 || strcmp(a, "--listen") == 0) && more) {
            listen_spec = argv[++i];
        } else if (strcmp(a, "--www") == 0 && more) {
            www_opt = argv[++i];
        } else if (strcmp(a, "--control") == 0) {
            control = 1;
        } else if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(a, "--version") == 0) {
            printf("rheoview %s\n", RHEOD_VERSION);
            return 0;
        } else {
            fprintf(stderr, "rheoview: %s '%s'\n(rheoview --help for usage)\n",
                    more || a[0] != '-' ? "unknown argument" : "missing value after", a);
            return 2;
        }
    }
    if (!sock || !*sock) {
        fprintf(stderr, "rheoview: no socket: give --socket PATH (or set RHEOD_SOCKET)\n");
        return 2;
    }
    char why[512];
    struct sockaddr_storage ss;
    if (rv_listen_parse(listen_spec, &ss, why, sizeof why) < 0) {
        fprintf(stderr, "rheoview: %s\n", why);
        return 2;
    }
    char www[PATH_MAX + 32];
    if (find_www(www_opt, www, sizeof www) < 0) {
        fprintf(stderr, "rheoview: cannot find the page's files: give --www DIR\n");
        return 1;
    }

    rv_state st;
    if (rv_state_init(&st) < 0) {
        fprintf(stderr, "rheoview: cannot set up threads\n");
        return 1;
    }
    st.socket_path = sock;
    st.control = control;
    int pfd[2];
    if (pipe2(pfd, O_NONBLOCK | O_CLOEXEC) < 0) {
        fprintf(stderr, "rheoview: pipe: %s\n", strerror(errno));
        return 1;
    }
    st.wake_w = pfd[1];
    reader r = {.s = &st, .wake_r = pfd[0]};

    /* The server's threads inherit a mask without SIGINT/SIGTERM: the signal comes to the
     * reader, whose poll() it interrupts. */
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    sigset_t block, old;
    sigemptyset(&block);
    sigaddset(&block, SIGINT);
    sigaddset(&block, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &block, &old);
    rv_http *h = NULL;
    int rc = rv_http_start(&h, &st, &ss, www, why, sizeof why);
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    if (rc < 0) {
        fprintf(stderr, "rheoview: %s: %s\n", listen_spec, why);
        close(pfd[0]);
        close(pfd[1]);
        rv_state_destroy(&st);
        return 1;
    }
    int v6 = ss.ss_family == AF_INET6;
    char host[64];
    if (v6)
        inet_ntop(AF_INET6, &((struct sockaddr_in6 *)&ss)->sin6_addr, host, sizeof host);
    else
        inet_ntop(AF_INET, &((struct sockaddr_in *)&ss)->sin_addr, host, sizeof host);
    printf("rheoview: http://%s%s%s:%d/ (rheod at %s%s)\n", v6 ? "[" : "", host, v6 ? "]" : "",
           rv_http_port(h), sock, control ? "; --control: the page can drive it" : "; read-only");
    fflush(stdout);

    run_reader(&r);

    rv_http_stop(h);
    close(pfd[0]);
    close(pfd[1]);
    rv_state_destroy(&st);
    return 0;
}
