/* rheoview's shared state and the JSON it sends; see state.h. */
#include "state.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "reply.h"

double rv_wall(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double rv_mono(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- rv_buf ---- */

void rv_buf_free(rv_buf *b)
{
    free(b->p);
    memset(b, 0, sizeof *b);
}

void rv_buf_clear(rv_buf *b)
{
    b->n = 0;
    b->err = 0;
    if (b->p) b->p[0] = '\0';
}

static int reserve(rv_buf *b, size_t more)
{
    if (b->err) return -1;
    if (b->n + more + 1 <= b->cap) return 0;
    size_t cap = b->cap ? b->cap : 256;
    while (cap < b->n + more + 1)
        cap *= 2;
    char *p = realloc(b->p, cap);
    if (!p) {
        b->err = 1;
        return -1;
    }
    b->p = p;
    b->cap = cap;
    return 0;
}

void rv_buf_add(rv_buf *b, const char *s, size_t n)
{
    if (reserve(b, n) < 0) return;
    memcpy(b->p + b->n, s, n);
    b->n += n;
    b->p[b->n] = '\0';
}

void rv_buf_puts(rv_buf *b, const char *s)
{
    rv_buf_add(b, s, strlen(s));
}

void rv_buf_printf(rv_buf *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    char tmp[256];
    int k = vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    if (k < 0) return;
    if ((size_t)k < sizeof tmp) {
        rv_buf_add(b, tmp, (size_t)k);
        return;
    }
    if (reserve(b, (size_t)k) < 0) return;
    va_start(ap, fmt);
    vsnprintf(b->p + b->n, (size_t)k + 1, fmt, ap);
    va_end(ap);
    b->n += (size_t)k;
}

void rv_buf_json_str(rv_buf *b, const char *s)
{
    rv_buf_add(b, "\"", 1);
    for (const unsigned char *q = (const unsigned char *)s; *q; q++) {
        if (*q == '"' || *q == '\\') {
            char e[2] = {'\\', (char)*q};
            rv_buf_add(b, e, 2);
        } else if (*q < 0x20 || *q > 0x7e) {
            rv_buf_printf(b, "\\u%04x", *q);
        } else {
            rv_buf_add(b, (const char *)q, 1);
        }
    }
    rv_buf_add(b, "\"", 1);
}

void rv_buf_json_num(rv_buf *b, double x)
{
    if (!isfinite(x))
        rv_buf_puts(b, "null");
    else
        rv_buf_printf(b, "%.17g", x);
}

void rv_buf_json_val(rv_buf *b, const char *v)
{
    double x;
    if (rc_parse_double(v, &x) == 0)
        rv_buf_json_num(b, x);
    else
        rv_buf_json_str(b, v);
}

/* ---- the state ---- */

int rv_state_init(rv_state *s)
{
    memset(s, 0, sizeof *s);
    pthread_condattr_t ca;
    if (pthread_condattr_init(&ca) != 0) return -1;
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    int rc = pthread_cond_init(&s->cv, &ca);
    pthread_condattr_destroy(&ca);
    if (rc != 0) return -1;
    if (pthread_mutex_init(&s->mu, NULL) != 0) {
        pthread_cond_destroy(&s->cv);
        return -1;
    }
    s->stride = 1;
    s->every = 0;
    s->wake_w = -1;
    s->since = rv_wall();
    return 0;
}

void rv_state_destroy(rv_state *s)
{
    rv_buf_free(&s->status);
    rv_buf_free(&s->stress);
    rv_buf_free(&s->hist);
    for (rv_ctl *c = s->ctl_head, *n; c; c = n) {
        n = c->next;
        free(c); /* only left at exit, after the HTTP threads have ended */
    }
    pthread_cond_destroy(&s->cv);
    pthread_mutex_destroy(&s->mu);
}

void rv_state_changed(rv_state *s)
{
    s->version++;
    pthread_cond_broadcast(&s->cv);
}

void rv_series_reset(rv_state *s)
{
    s->epoch++;
    s->npts = 0;
    s->stride = 1;
    s->stride_count = 0;
    s->last_step = -1;
}

void rv_series_add(rv_state *s, const rv_point *p)
{
    if (s->npts > 0 && p->step < s->last_step) rv_series_reset(s); /* prepare, load */
    s->last_step = p->step;
    if (s->stride_count++ % s->stride != 0) return;
    if (s->npts == RV_MAX_POINTS) {
        /* keep every other point: the history at half the resolution */
        int k = 0;
        for (int i = 0; i < s->npts; i += 2)
            s->pts[k++] = s->pts[i];
        s->npts = k;
        s->stride *= 2;
        s->stride_count = 1;
    }
    rv_point *q = &s->pts[s->npts++];
    *q = *p;
    q->seq = s->next_seq++;
}

void rv_series_control(rv_state *s, double step, double target)
{
    if (s->npts > 0 && s->pts[s->npts - 1].step == step) s->pts[s->npts - 1].target = target;
}

void rv_event_add(rv_state *s, const char *fmt, ...)
{
    rv_event *e = &s->ev[s->next_ev % RV_MAX_EVENTS];
    e->seq = s->next_ev++;
    e->epoch = s->epoch;
    e->wall = rv_wall();
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->line, sizeof e->line, fmt, ap);
    va_end(ap);
}

/* ---- updates ---- */

/* A point for the plots: 9 significant digits are more than a screen shows (the step and
 * the values shown as numbers go in full). */
static void add_point(rv_buf *b, const rv_point *p)
{
    rv_buf_printf(b, "[%.0f", p->step);
    const double v[] = {p->time, p->strain, p->gdot, p->sxy, p->p, p->target};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
        if (isfinite(v[i]))
            rv_buf_printf(b, ",%.9g", v[i]);
        else
            rv_buf_puts(b, ",null");
    }
    rv_buf_puts(b, "]");
}

void rv_compose(rv_state *s, rv_cursor *c, rv_buf *out)
{
    int full = c->fresh || c->epoch != s->epoch;
    rv_buf_puts(out, "{\"reset\":");
    rv_buf_puts(out, full ? "true" : "false");
    rv_buf_printf(out, ",\"epoch\":%ld", s->epoch);
    rv_buf_printf(out,
                  ",\"conn\":{\"connected\":%s,\"connects\":%ld,\"dropped\":%ld,\"records\":%ld,"
                  "\"every\":%ld,\"stride\":%ld,\"viewers\":%d,\"control\":%s,\"since\":",
                  s->connected ? "true" : "false", s->connects, s->dropped, s->records, s->every,
                  s->stride, s->viewers, s->control ? "true" : "false");
    rv_buf_json_num(out, s->since);
    rv_buf_puts(out, ",\"hist_cost\":");
    rv_buf_json_num(out, s->hist_cost);
    rv_buf_puts(out, ",\"hist_period\":");
    rv_buf_json_num(out, s->hist_period);
    rv_buf_puts(out, ",\"socket\":");
    rv_buf_json_str(out, s->socket_path ? s->socket_path : "");
    rv_buf_puts(out, ",\"msg\":");
    rv_buf_json_str(out, s->conn_msg);
    rv_buf_puts(out, "}");
    if ((full || c->status_ver != s->status_ver) && s->status.n) {
        rv_buf_puts(out, ",\"status\":");
        rv_buf_add(out, s->status.p, s->status.n);
    }
    if ((full || c->stress_ver != s->stress_ver) && s->stress.n) {
        rv_buf_puts(out, ",\"stress\":");
        rv_buf_add(out, s->stress.p, s->stress.n);
    }
    if ((full || c->hist_ver != s->hist_ver) && s->hist.n) {
        rv_buf_puts(out, ",\"hist\":");
        rv_buf_add(out, s->hist.p, s->hist.n);
    }
    rv_buf_puts(out, ",\"points\":[");
    int first = 1;
    for (int i = 0; i < s->npts; i++) {
        if (!full && s->pts[i].seq < c->pt_seq) continue;
        if (!first) rv_buf_puts(out, ",");
        first = 0;
        add_point(out, &s->pts[i]);
    }
    rv_buf_puts(out, "],\"events\":[");
    long from = s->next_ev - RV_MAX_EVENTS;
    if (from < 0) from = 0;
    if (!c->fresh && c->ev_seq > from) from = c->ev_seq;
    for (long k = from; k < s->next_ev; k++) {
        const rv_event *e = &s->ev[k % RV_MAX_EVENTS];
        if (k > from) rv_buf_puts(out, ",");
        rv_buf_puts(out, "{\"t\":");
        rv_buf_json_num(out, e->wall);
        rv_buf_printf(out, ",\"epoch\":%ld,\"line\":", e->epoch);
        rv_buf_json_str(out, e->line);
        rv_buf_puts(out, "}");
    }
    rv_buf_puts(out, "]}");
    c->fresh = 0;
    c->epoch = s->epoch;
    c->pt_seq = s->next_seq;
    c->ev_seq = s->next_ev;
    c->status_ver = s->status_ver;
    c->stress_ver = s->stress_ver;
    c->hist_ver = s->hist_ver;
    c->version = s->version;
}
