/* Progress of a `wait`, drawn on one stderr line.
 *
 * The connection that sent `wait` is blocked until the reply, so a second connection asks
 * `status` and `get-stress` at each tick (every 0.5 s) and the line is redrawn from their
 * keys: how far the programme is (strain done of strain asked, or steps, or time), the rate
 * of a ramp, steps per second measured between two ticks, and the current stress. Whatever key the
 * daemon does not report is left out of the line; when the second connection fails, the display
 * quietly stops and the wait goes on. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "rheoctl.h"

struct rc_progress {
    rc_conn *c;
    rc_opts o; /* copy, with a short timeout for status */
    int drawn;
    int dead;
    double last_t, last_step; /* previous tick's clock and step, for steps/s */
    double rate;              /* smoothed steps per second, < 0 unknown */
};

rc_progress *rc_progress_start(const rc_opts *o)
{
    rc_progress *p = calloc(1, sizeof *p);
    if (!p) return NULL;
    p->o = *o;
    char why[RC_WHY_LEN];
    int rc = o->tcp ? rc_connect_tcp(&p->c, o->tcp, 2.0, why, sizeof why)
                    : rc_connect_unix(&p->c, o->socket, why, sizeof why);
    if (rc < 0) {
        free(p);
        return NULL;
    }
    p->last_t = -1;
    p->rate = -1;
    return p;
}

/* Appends to line[size] at *n, like snprintf, never past the end. */
static void add(char *line, size_t size, int *n, const char *fmt, double a, double b, double c)
{
    if (*n >= (int)size) return;
    *n += snprintf(line + *n, size - (size_t)*n, fmt, a, b, c);
}

/* status (prog until amount done step strain gdot) and get-stress (sxy_now) as one line:
 *   wait: strain 0.52 of 2 (26%)  gdot 1e-3  1234 steps/s  sxy 1.2e-3 */
static void draw(rc_progress *p, const rc_reply *st, const rc_reply *gs)
{
    char line[256];
    int n = snprintf(line, sizeof line, "wait:");
    double step, strain, done, amount, gdot, sxy;
    const char *until = rc_reply_get(st, "until");
    const char *prog = rc_reply_get(st, "prog");
    int have_strain = rc_reply_double(st, "strain", &strain) == 0;
    if (until && strcmp(until, "none") != 0 && strcmp(until, "forever") != 0 &&
        rc_reply_double(st, "done", &done) == 0 && rc_reply_double(st, "amount", &amount) == 0) {
        n += snprintf(line + n, sizeof line - (size_t)n, " %s", until);
        add(line, sizeof line, &n, " %.4g of %.4g (%.0f%%)", done * amount, amount, 100 * done);
    }
    if (have_strain && !(until && strcmp(until, "strain") == 0))
        add(line, sizeof line, &n, "  strain %.4g", strain, 0, 0);
    if (prog && strcmp(prog, "ramp") == 0 && rc_reply_double(st, "gdot", &gdot) == 0)
        add(line, sizeof line, &n, "  gdot %.3g", gdot, 0, 0);
    if (rc_reply_double(st, "step", &step) == 0) {
        double t = rc_now();
        if (p->last_t >= 0 && t > p->last_t && step >= p->last_step) {
            double inst = (step - p->last_step) / (t - p->last_t);
            p->rate = p->rate < 0 ? inst : 0.7 * p->rate + 0.3 * inst;
        }
        p->last_t = t;
        p->last_step = step;
        if (p->rate >= 0) add(line, sizeof line, &n, "  %.0f steps/s", p->rate, 0, 0);
    }
    if (gs && rc_reply_double(gs, "sxy_now", &sxy) == 0 && sxy == sxy)
        add(line, sizeof line, &n, "  sxy %.4g", sxy, 0, 0);
    /* \r and clear-to-end-of-line: the line is redrawn in place. */
    fprintf(stderr, "\r%s\033[K", line);
    fflush(stderr);
    p->drawn = 1;
}

void rc_progress_tick(void *ud)
{
    rc_progress *p = ud;
    if (p->dead) return;
    char why[RC_WHY_LEN];
    rc_reply st, gs;
    rc_reply_init(&st);
    rc_reply_init(&gs);
    rc_wait w = {.timeout = 0.4}; /* async lines on this connection are not ours: dropped */
    int rc = rc_command(p->c, "status", &st, &w, why, sizeof why);
    /* get-stress refuses an unprepared sample: then the line just has no stress. */
    int rc2 = rc == 0 ? rc_command(p->c, "get-stress", &gs, &w, why, sizeof why) : rc;
    if (rc == 0 && rc2 == 0 && st.ok)
        draw(p, &st, gs.ok ? &gs : NULL);
    else
        p->dead = 1; /* a reply that may still come would confuse the next tick */
    rc_reply_free(&st);
    rc_reply_free(&gs);
}

void rc_progress_clear(rc_progress *p)
{
    if (p && p->drawn) {
        fprintf(stderr, "\r\033[K");
        fflush(stderr);
        p->drawn = 0;
    }
}

void rc_progress_stop(rc_progress *p)
{
    if (!p) return;
    rc_progress_clear(p);
    rc_close(p->c);
    free(p);
}
