/* rheoview's shared state: what the protocol reader learnt from rheod, as the web server's
 * threads read it.
 *
 * Two kinds of thread touch it. The reader (main thread) owns the connection to rheod and
 * is the only writer of the series, the events and the latest replies; libmicrohttpd runs
 * one thread per HTTP connection, and those only read (an update for one browser is
 * composed under the lock) or queue a control command for the reader. Everything below is
 * guarded by mu; cv is broadcast on every change (version bumps), on a finished control
 * command and on quit.
 *
 * Memory is bounded whatever the browsers do: the series holds at most RV_MAX_POINTS points
 * (when full, every other point is dropped and the stride doubles: the whole history at a
 * resolution that halves), the event log the newest RV_MAX_EVENTS lines, and an update is
 * composed on demand for the browser that asks, from a cursor, never queued per browser. A
 * browser that stops reading costs its MHD thread, blocked in send(), and nothing more. */
#ifndef RV_STATE_H
#define RV_STATE_H

#include <pthread.h>
#include <stddef.h>

#define RV_MAX_POINTS 2048
#define RV_MAX_EVENTS 256
#define RV_EVENT_LEN  512
#define RV_CMD_LEN    160
#define RV_REPLY_LEN  1024

/* A growable string; err is set (and further appends ignored) when memory ran out. */
typedef struct rv_buf {
    char *p;
    size_t n, cap;
    int err;
} rv_buf;

void rv_buf_free(rv_buf *b);
void rv_buf_clear(rv_buf *b);
void rv_buf_add(rv_buf *b, const char *s, size_t n);
void rv_buf_puts(rv_buf *b, const char *s);
void rv_buf_printf(rv_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* A JSON string literal of s (quoted, escaped; bytes outside printable ASCII as \u00XX). */
void rv_buf_json_str(rv_buf *b, const char *s);
/* A JSON number (%.17g, exact round trip), or null for nan and inf. */
void rv_buf_json_num(rv_buf *b, double x);
/* A protocol value as JSON: a number when it is one (strictly), null for nan/inf, else a
 * string. */
void rv_buf_json_val(rv_buf *b, const char *v);

/* One point of the series: a `data stress` record, with the `data control` record of the same
 * step merged in (target: the target stress under stress control, else nan). */
typedef struct rv_point {
    long seq; /* increasing across the whole run of rheoview */
    double step, time, strain, gdot, sxy, p, target;
} rv_point;

typedef struct rv_event {
    long seq;
    long epoch;  /* of the series when it came */
    double wall; /* seconds since the epoch */
    char line[RV_EVENT_LEN];
} rv_event;

/* A control command from a browser, for the reader to send. Heap-allocated; whoever sees it
 * last frees it: the HTTP thread once done, or the reader when the HTTP thread gave up
 * waiting (abandoned). */
typedef struct rv_ctl {
    char cmd[RV_CMD_LEN];
    int done, abandoned;
    int status; /* HTTP status: 200 with a protocol reply, 503/504 without */
    char reply[RV_REPLY_LEN];
    struct rv_ctl *next;
} rv_ctl;

typedef struct rv_state {
    pthread_mutex_t mu;
    pthread_cond_t cv; /* CLOCK_MONOTONIC */
    unsigned long version;
    int quit;

    /* the connection to rheod */
    const char *socket_path;
    int control; /* --control given */
    int connected;
    long connects;      /* successful connections so far */
    long dropped;       /* records rheod dropped for us (event dropped n=) */
    long records;       /* data records read */
    double since;       /* wall clock of the last connect or disconnect */
    char conn_msg[256]; /* why it is not connected, or "" */
    long every;         /* the subscription's every= */
    int viewers;        /* event streams open */
    double hist_cost;   /* seconds the last get-hist took (round trip) */
    double hist_period; /* seconds between get-hist polls, from hist_cost */

    /* latest replies as JSON objects ("" when none yet) and their versions */
    rv_buf status, stress, hist;
    unsigned long status_ver, stress_ver, hist_ver;

    /* the series since the last reset (connect, or the step going back) */
    long epoch;
    rv_point pts[RV_MAX_POINTS];
    int npts;
    long stride, stride_count, next_seq;
    double last_step;

    /* the event log: a ring of the newest RV_MAX_EVENTS */
    rv_event ev[RV_MAX_EVENTS];
    long next_ev; /* seq of the next event; ev[seq % RV_MAX_EVENTS] */

    /* control commands waiting for the reader */
    rv_ctl *ctl_head, *ctl_tail;
    int wake_w; /* write end of the reader's wake-up pipe */
} rv_state;

/* Where one browser's stream has got to. */
typedef struct rv_cursor {
    long epoch, pt_seq, ev_seq;
    unsigned long status_ver, stress_ver, hist_ver, version;
    int fresh; /* nothing sent yet: the next update is a full one */
} rv_cursor;

int rv_state_init(rv_state *s);
void rv_state_destroy(rv_state *s);

/* The caller holds s->mu for all that follows. */
void rv_state_changed(rv_state *s); /* version++ and broadcast */
void rv_series_reset(rv_state *s);
void rv_series_add(rv_state *s, const rv_point *p);
/* Merges a control record's target into the newest point when it is of that step. */
void rv_series_control(rv_state *s, double step, double target);
void rv_event_add(rv_state *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Appends to out the JSON update that brings cursor c up to date (everything when c is fresh
 * or of another epoch) and moves c on. */
void rv_compose(rv_state *s, rv_cursor *c, rv_buf *out);

/* Seconds: wall clock and monotonic. */
double rv_wall(void);
double rv_mono(void);

#endif
