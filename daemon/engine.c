/* The simulation thread's loop, its peers, and what happens at a step: statistics, data
 * records for the subscribers that are due, and the end of a programme or an instability.
 * See engine.h for the contract. */
#define _GNU_SOURCE /* memmem */
#include "engine.h"

#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h" /* the dispatcher: rhd_dispatch, rhd_reply_error, rhd_status_write */
#include "engine_hooks.h"
#include "error.h"
#include "log.h"
#include "streams.h"

/* Samples kept per series for the block-averaging errors of core/analysis/measure.h. */
/* entries of each statistics series (core/analysis/measure.h): 3 series x 16 bytes x 2^18 = 12 MiB
 */
#define RHD_SERIES_CAP (1L << 18)

int rhd_engine_init(rhd_engine *e, rhd_queues *q, const rhd_config *cfg, char *why, size_t whylen)
{
    memset(e, 0, sizeof *e);
    e->q = q;
    e->cfg = cfg;
    rh_params p;
    rh_params_default(&p);
    int rc = rh_sim_new(&e->sim, &p, why, whylen);
    if (rc < 0) return rc;
    e->threads = rh_sim_set_threads(e->sim, cfg->threads);
    if ((rc = rh_meas_new(&e->meas, RHD_SERIES_CAP)) < 0) {
        snprintf(why, whylen, "cannot allocate the statistics");
        rh_sim_free(e->sim);
        e->sim = NULL;
        return rc;
    }
    rh_meas_reset(e->meas, e->sim);
    proto_out_init(&e->out);
    return 0;
}

static void peer_free(rhd_peer *p)
{
    for (rhd_msg *m = p->held, *next; m; m = next) {
        next = m->next;
        free(m);
    }
    free(p->batch.buf);
    free(p);
}

/* ---- batches of data records (engine.h) ---- */

/* Hands p's batch to the loop thread as one RECORD blob. */
static void batch_send(rhd_engine *e, rhd_peer *p)
{
    rhd_batch *bt = &p->batch;
    if (!bt->nrec) return;
    rhd_blob *b = rhd_blob_new(p->id, RHD_OUT_RECORD, bt->buf, bt->len);
    if (b) {
        b->nrec = bt->nrec;
        b->raw = 1;
        b->dropped = bt->dropped;
        rhd_outbox_post(e->q, b);
    } else { /* told as dropped with the next batch */
        p->src_dropped += bt->dropped + bt->nrec;
    }
    e->batched -= bt->nrec;
    bt->len = 0, bt->nrec = 0, bt->dropped = 0;
}

static void batch_send_all(rhd_engine *e)
{
    if (e->batched)
        for (rhd_peer *p = e->peers; p; p = p->next)
            batch_send(e, p);
    e->batch_sent = uv_hrtime();
}

/* Adds one record (a struct rhd_rec) to p's batch; returns 0, or -1 when there is no
 * memory for it. */
static int batch_add(rhd_engine *e, rhd_peer *p, const char *text, size_t len)
{
    rhd_batch *bt = &p->batch;
    if (bt->len + len > bt->cap) {
        size_t cap = bt->cap ? bt->cap : 4096;
        while (cap < bt->len + len)
            cap *= 2;
        char *buf = realloc(bt->buf, cap);
        if (!buf) return -1;
        bt->buf = buf, bt->cap = cap;
    }
    if (!bt->nrec) bt->dropped = p->src_dropped, p->src_dropped = 0;
    memcpy(bt->buf + bt->len, text, len);
    bt->len += len;
    bt->nrec++;
    e->batched++;
    if (bt->len >= RHD_BATCH_BYTES) batch_send(e, p);
    return 0;
}

void rhd_engine_free(rhd_engine *e)
{
    for (rhd_peer *p = e->peers, *next; p; p = next) {
        next = p->next;
        peer_free(p);
    }
    e->peers = NULL;
    proto_out_free(&e->out);
    rh_meas_free(e->meas);
    rh_sim_free(e->sim);
    e->meas = NULL;
    e->sim = NULL;
}

/* ---- state ---- */

int rhd_engine_state(const rhd_engine *e)
{
    if (!rh_sim_prepared(e->sim)) return RHD_EMPTY;
    if (e->unstable) return RHD_UNSTABLE;
    if (!e->prog_active) return RHD_READY;
    return e->paused ? RHD_PAUSED : RHD_RUNNING;
}

const char *rhd_state_name(int state)
{
    static const char *const names[] = {"empty", "ready", "running", "paused", "unstable"};
    return state >= 0 && state <= RHD_UNSTABLE ? names[state] : "?";
}

/* rh_sim_obs() describes the last completed step; right after a preparation it still holds
 * the previous sample's values, so a fresh sample reports zeros (prepare starts at 0). */
int rhd_engine_obs_valid(const rhd_engine *e)
{
    return rh_sim_prepared(e->sim) && !e->fresh;
}

long rhd_engine_step(const rhd_engine *e)
{
    return rhd_engine_obs_valid(e) ? rh_sim_obs(e->sim)->step : 0;
}

double rhd_engine_time(const rhd_engine *e)
{
    return rhd_engine_obs_valid(e) ? rh_sim_obs(e->sim)->time : 0.0;
}

double rhd_engine_strain(const rhd_engine *e)
{
    return rhd_engine_obs_valid(e) ? rh_sim_obs(e->sim)->strain : 0.0;
}

int rhd_engine_subscribers(const rhd_engine *e)
{
    int n = 0;
    for (const rhd_peer *p = e->peers; p; p = p->next)
        n += p->nsubs > 0;
    return n;
}

/* ---- output ---- */

static rhd_peer *peer_find(rhd_engine *e, uint64_t id);

/* Records dropped at the source are told before the next line the peer gets (a record's
 * batch carries them, or this event), so that at every reply the records a connection
 * received plus the dropped ones it was told of are exactly those it was due. */
static void tell_src_dropped(rhd_engine *e, rhd_peer *p)
{
    char line[64];
    int n = snprintf(line, sizeof line, "event dropped n=%ld\n", p->src_dropped);
    rhd_blob *b = rhd_blob_new(p->id, RHD_OUT_EVENT, line, (size_t)n);
    if (!b) return; /* told later */
    p->src_dropped = 0;
    rhd_outbox_post(e->q, b);
}

/* Writes text[0..len) into dst with the data directory's absolute path taken out: "DIR/"
 * becomes "" (names are relative to it, docs/files.md) and "DIR" alone ".".  A message
 * that cut a long path short (the core quotes paths as %.200s) may hold only part of DIR:
 * a run of at least 64 of its first bytes becomes "...".  Returns the length written (dst holds
 * len + 1 bytes: the result is never longer). */
static size_t scrub_dir(char *dst, const char *text, size_t len, const char *dir)
{
    size_t dlen = strlen(dir), key = dlen < 64 ? dlen : 64, o = 0;
    for (size_t i = 0; i < len;) {
        if (dlen > 1 && len - i >= key && memcmp(text + i, dir, key) == 0) {
            size_t m = key;
            while (m < dlen && i + m < len && text[i + m] == dir[m])
                m++;
            char next = i + m < len ? text[i + m] : '\0';
            int namechar = (next >= 'a' && next <= 'z') || (next >= 'A' && next <= 'Z') ||
                           (next >= '0' && next <= '9') || next == '.' || next == '_' ||
                           next == '-';
            if (m == dlen && !namechar) { /* DIR itself, not a longer name beginning so */
                i += m;
                if (next == '/')
                    i++;
                else
                    dst[o++] = '.';
                continue;
            }
            if (m >= 64) {
                memcpy(dst + o, "...", 3);
                o += 3;
                i += m;
                continue;
            }
        }
        dst[o++] = text[i++];
    }
    dst[o] = '\0';
    return o;
}

void rhd_engine_send(rhd_engine *e, uint64_t client, int kind, const char *text, size_t len)
{
    /* what the peer was sent before this goes before it */
    if (client == RHD_ALL_CLIENTS) {
        if (e->batched) batch_send_all(e);
        for (rhd_peer *p = e->peers; p; p = p->next)
            if (p->src_dropped) tell_src_dropped(e, p);
    } else {
        rhd_peer *p = peer_find(e, client);
        if (p) {
            batch_send(e, p);
            if (p->src_dropped) tell_src_dropped(e, p);
        }
    }
    rhd_blob *b = rhd_blob_new(client, kind, text, len);
    if (!b) {
        rhd_log("out of memory: a message for client %llu is lost", (unsigned long long)client);
        return;
    }
    /* no reply or event names where the data directory is: a client knows its files by
     * their names in it (the core's messages quote the paths they were given) */
    const char *dir = e->cfg ? e->cfg->data_dir : NULL;
    size_t key = dir ? strlen(dir) : 0;
    if (key > 1 && len && (kind == RHD_OUT_REPLY || kind == RHD_OUT_EVENT) &&
        memmem(text, len, dir, key < 64 ? key : 64))
        b->len = scrub_dir(b->text, text, len, dir);
    rhd_outbox_post(e->q, b);
}

void rhd_engine_broadcast(rhd_engine *e, const proto_out *o)
{
    if (o->overflow || o->len == 0) return;
    rhd_engine_send(e, RHD_ALL_CLIENTS, RHD_OUT_EVENT, o->buf, o->len);
}

/* ---- statistics and programmes ---- */

void rhd_engine_reset_stats(rhd_engine *e)
{
    rh_meas_reset(e->meas, e->sim);
    e->stats_strain0 = rhd_engine_strain(e);
    for (const rhd_hook *h = rhd_hooks(); h->name; h++)
        if (h->stats_reset) h->stats_reset(e);
}

void rhd_engine_prog_started(rhd_engine *e)
{
    e->prog_active = 1;
    e->paused = 0;
}

void rhd_engine_pause(rhd_engine *e)
{
    if (e->prog_active) e->paused = 1;
}

void rhd_engine_resume(rhd_engine *e)
{
    if (e->prog_active && !e->unstable) e->paused = 0;
}

/* Answers every pending wait (with the hook wait_reply: `ok finished=F ...`, or `err
 * unstable ...` when unstable); their held commands run after the current message. */
static void answer_waits(rhd_engine *e, int finished, int unstable)
{
    const rhd_hook *h = rhd_hooks();
    while (h->name && !h->wait_reply)
        h++;
    for (rhd_peer *p = e->peers; p; p = p->next) {
        if (!p->waiting) continue;
        char buf[1024];
        proto_out o;
        proto_out_init_fixed(&o, buf, sizeof buf);
        if (h->wait_reply) h->wait_reply(e, &o, finished, unstable);
        rhd_engine_send(e, p->id, RHD_OUT_REPLY, o.buf, o.len);
        rhd_log_err(p->id, o.buf, o.len, "wait", 4, NULL);
        p->waiting = 0;
    }
}

/* " step=K time=T strain=S" of the sample now. */
static void kv_where(const rhd_engine *e, proto_out *o)
{
    proto_kv_long(o, "step", rhd_engine_step(e));
    proto_kv_double(o, "time", rhd_engine_time(e));
    proto_kv_double(o, "strain", rhd_engine_strain(e));
}

int rhd_engine_prog_end(rhd_engine *e, const char *cause)
{
    if (!e->prog_active) return 0;
    rh_sim_prog_stop(e->sim);
    e->prog_active = 0;
    e->paused = 0;
    char buf[512];
    proto_out o;
    proto_out_init_fixed(&o, buf, sizeof buf);
    proto_event_begin(&o, "stopped");
    kv_where(e, &o);
    proto_kv_str(&o, "cause", cause);
    proto_end(&o);
    rhd_engine_broadcast(e, &o);
    rhd_log("programme stopped at step %ld (%s)", rhd_engine_step(e), cause);
    answer_waits(e, 0, 0);
    return 1;
}

int rhd_engine_changed(rhd_engine *e, const char *cause, int fresh)
{
    int stopped = 0;
    e->unstable = 0;
    e->trouble[0] = '\0';
    if (fresh || !rh_sim_prepared(e->sim)) stopped = rhd_engine_prog_end(e, cause);
    if (fresh) {
        e->fresh = 1;
        for (rhd_peer *p = e->peers; p; p = p->next) /* the strain restarts at 0 */
            for (int k = 0; k < RHD_MAX_STREAMS; k++)
                p->sub[k].last_strain = 0.0;
    }
    rhd_engine_reset_stats(e);
    return stopped;
}

void rhd_engine_replace_sim(rhd_engine *e, rh_sim *sim)
{
    e->threads = rh_sim_set_threads(sim, e->cfg->threads);
    rh_sim_free(e->sim);
    e->sim = sim;
}

void rhd_engine_loaded(rhd_engine *e, rh_sim *sim, int fresh, const rh_switch *sw)
{
    rhd_engine_replace_sim(e, sim);
    e->unstable = 0;
    e->trouble[0] = '\0';
    e->fresh = fresh;
    /* a checkpoint without a detector (format 1) turns it off: thresholds and dwells of the
     * sample that was running here say nothing about the loaded one */
    if (sw)
        e->sw = *sw;
    else
        memset(&e->sw, 0, sizeof e->sw);
    rh_stress_report sr;
    rh_meas_stress(e->meas, e->sim, &sr);
    e->stats_strain0 = sr.strain_start;
    e->prog_active = rh_sim_prog(e->sim)->kind != RH_PROG_IDLE;
    e->paused = e->prog_active;
}

/* ---- peers ---- */

static rhd_peer *peer_find(rhd_engine *e, uint64_t id)
{
    for (rhd_peer *p = e->peers; p; p = p->next)
        if (p->id == id) return p;
    return NULL;
}

static rhd_peer *peer_get(rhd_engine *e, uint64_t id)
{
    rhd_peer *p = peer_find(e, id);
    if (p) return p;
    if (!(p = calloc(1, sizeof *p))) return NULL;
    p->id = id;
    p->next = e->peers;
    e->peers = p;
    return p;
}

void rhd_engine_subscribe(rhd_engine *e, rhd_peer *p, int k, long every, double dstrain)
{
    rhd_sub *s = &p->sub[k];
    if (!s->on) {
        p->nsubs++;
        e->nsubs++;
    }
    s->on = 1;
    s->every = every;
    s->dstrain = dstrain;
    s->last_strain = rhd_engine_strain(e);
}

long rhd_engine_unsubscribe(rhd_engine *e, rhd_peer *p, int only)
{
    long n = 0;
    for (int k = 0; k < RHD_MAX_STREAMS; k++) {
        if ((only >= 0 && k != only) || !p->sub[k].on) continue;
        p->sub[k].on = 0;
        p->nsubs--;
        e->nsubs--;
        n++;
    }
    return n;
}

void rhd_engine_wait(rhd_engine *e, rhd_peer *p)
{
    (void)e;
    p->waiting = 1;
}

void rhd_engine_close_peer(rhd_engine *e, rhd_peer *p)
{
    p->closing = 1;
    rhd_engine_send(e, p->id, RHD_OUT_CLOSE, NULL, 0);
}

void rhd_engine_request_exit(rhd_engine *e)
{
    e->exiting = 1;
}

static void peer_remove(rhd_engine *e, uint64_t id)
{
    for (rhd_peer **pp = &e->peers; *pp; pp = &(*pp)->next) {
        if ((*pp)->id == id) {
            rhd_peer *p = *pp;
            *pp = p->next;
            (void)rhd_engine_unsubscribe(e, p, -1); /* all of its streams */
            e->batched -= p->batch.nrec;            /* the client is gone */
            peer_free(p);
            return;
        }
    }
}

/* ---- messages ---- */

/* The commands that can take long (a large sample's allocation, preparation, relaxation,
 * files, analyses of long series): while one runs, the loop answers `status` itself. */
static const char *slow_command(const char *line, size_t len)
{
    static const char *const slow[] = {"set-n",  "set-phi",  "set-param",     "prepare",
                                       "load",   "save",     "import-lammps", "export-lammps",
                                       "record", "get-hist", "get-corr",      NULL};
    size_t i = 0;
    while (i < len && (line[i] == ' ' || line[i] == '\t'))
        i++;
    size_t j = i;
    while (j < len && line[j] != ' ' && line[j] != '\t')
        j++;
    for (int k = 0; slow[k]; k++)
        if (strlen(slow[k]) == j - i && memcmp(line + i, slow[k], j - i) == 0) return slow[k];
    return NULL;
}

/* The status of now, for the loop to answer with while `busy` runs (queue.h). */
static void publish_snapshot(rhd_engine *e, const char *busy)
{
    /* the records of the steps it reports go first (a status saying step=K follows the
     * record of step K): the loop delivers what the outbox holds before answering */
    batch_send_all(e);
    proto_out o;
    proto_out_init(&o);
    rhd_status_write(e, &o, busy, 0);
    char *text = o.overflow ? NULL : malloc(o.len + 1);
    if (text) memcpy(text, o.buf, o.len + 1);
    uv_mutex_lock(&e->q->snap_mu);
    free(e->q->snap);
    e->q->snap = text;
    e->q->snap_len = text ? o.len : 0;
    uv_mutex_unlock(&e->q->snap_mu);
    proto_out_free(&o);
    if (text) atomic_store(&e->q->busy, 1);
}

/* Executes m for p (which is not held up by a wait). */
static void run_message(rhd_engine *e, rhd_peer *p, const rhd_msg *m)
{
    if (p->closing) return;
    e->msg_posted = m->posted;
    switch (m->kind) {
    case RHD_MSG_LINE: {
        const char *slow = slow_command(m->line, m->len);
        if (slow) publish_snapshot(e, slow);
        rhd_dispatch(e, p, m->line, m->len);
        if (slow) atomic_store(&e->q->busy, 0);
        break;
    }
    case RHD_MSG_AUTH: /* the token is not passed on: the session's log never holds it */
        p->auth = m->line[0];
        rhd_dispatch(e, p, "auth", 4);
        p->auth = 0;
        break;
    case RHD_MSG_TOOLONG: {
        char msg[128];
        snprintf(msg, sizeof msg, "line longer than %d bytes: ignored up to its end",
                 PROTO_MAX_LINE);
        rhd_reply_error(e, p, RH_ETOOLONG, msg);
        rhd_log_err(p->id, e->out.buf, e->out.len, NULL, 0, "a line over the length limit");
        break;
    }
    case RHD_MSG_EOF:
        p->closing = 1;
        (void)rhd_engine_unsubscribe(e, p, -1);
        rhd_engine_send(e, p->id, RHD_OUT_CLOSE, NULL, 0);
        break;
    }
}

/* The loop says p's record queue filled up (on) or drained to half (off).  While it is full
 * no records are taken for p: they are counted as dropped at the source, and the batch
 * not yet handed over goes the same way. */
static void peer_stalled(rhd_engine *e, uint64_t id, int on)
{
    rhd_peer *p = peer_find(e, id);
    if (!p) return;
    p->stalled = on;
    if (on && p->batch.nrec) {
        p->src_dropped += p->batch.dropped + p->batch.nrec;
        e->batched -= p->batch.nrec;
        p->batch.len = 0, p->batch.nrec = 0, p->batch.dropped = 0;
    }
}

static void handle_message(rhd_engine *e, rhd_msg *m)
{
    switch (m->kind) {
    case RHD_MSG_STALLED:
    case RHD_MSG_DRAINED:
        peer_stalled(e, m->client, m->kind == RHD_MSG_STALLED);
        break;
    case RHD_MSG_SHUTDOWN:
        rhd_log("shutdown requested by signal");
        e->exiting = 1;
        break;
    case RHD_MSG_GONE:
        peer_remove(e, m->client);
        break;
    default: {
        rhd_peer *p = peer_get(e, m->client);
        if (!p) {
            rhd_log("out of memory: a command of client %llu is dropped",
                    (unsigned long long)m->client);
            break;
        }
        if (p->waiting || p->held) { /* keeps the client's order behind its wait */
            m->next = NULL;
            if (p->held_tail)
                p->held_tail->next = m;
            else
                p->held = m;
            p->held_tail = m;
            return;
        }
        run_message(e, p, m);
    }
    }
    free(m);
}

/* Runs the commands that were held behind waits that have been answered since. */
static void release_held(rhd_engine *e)
{
    int progress = 1;
    while (progress && !e->exiting) {
        progress = 0;
        for (rhd_peer *p = e->peers; p && !e->exiting; p = p->next) {
            while (!p->waiting && p->held && !e->exiting) {
                rhd_msg *m = p->held;
                p->held = m->next;
                if (!p->held) p->held_tail = NULL;
                run_message(e, p, m);
                free(m);
                progress = 1;
            }
        }
    }
}

static void drain_inbox(rhd_engine *e)
{
    rhd_msg *m = rhd_inbox_take(e->q);
    while (m) {
        rhd_msg *next = m->next;
        if (e->exiting)
            free(m);
        else
            handle_message(e, m);
        release_held(e);
        m = next;
    }
}

/* ---- stepping ---- */

static void post_records(rhd_engine *e)
{
    const rh_obs *ob = rh_sim_obs(e->sim);
    const rhd_stream *st = rhd_streams();
    int done[RHD_MAX_STREAMS] = {0}; /* taken into rec[k] */
    rhd_rec rec[RHD_MAX_STREAMS];
    long queued = atomic_load_explicit(&e->q->out_records, memory_order_relaxed) + e->batched;
    for (rhd_peer *p = e->peers; p; p = p->next) {
        if (!p->nsubs) continue;
        for (int k = 0; st[k].name; k++) {
            rhd_sub *s = &p->sub[k];
            if (!s->on) continue;
            if (s->every ? ob->step % s->every != 0
                         : !(fabs(ob->strain - s->last_strain) >= s->dstrain))
                continue;
            s->last_strain = ob->strain;
            if (p->stalled) { /* nobody reads them: not even taken */
                p->src_dropped++;
                continue;
            }
            if (!done[k]) {
                memset(&rec[k], 0, sizeof rec[k]);
                rec[k].stream = k;
                st[k].take(e, rec[k].v);
                done[k] = 1;
            }
            if (queued >= RHD_OUTBOX_MAX_RECORDS ||
                batch_add(e, p, (const char *)&rec[k], sizeof rec[k]) < 0) {
                /* counted after the records already batched */
                batch_send(e, p);
                p->src_dropped++;
                continue;
            }
            queued++;
        }
    }
    if (e->batched && uv_hrtime() - e->batch_sent >= RHD_BATCH_NS) batch_send_all(e);
}

void rhd_as_value(char *dst, size_t size, const char *msg)
{
    size_t i = 0;
    for (; msg[i] && i + 1 < size; i++) {
        char ch = msg[i];
        dst[i] = (ch == ' ' || ch == '\t') ? '_' : ch == '=' ? ':' : ch;
    }
    dst[i] = '\0';
}

static void halt(rhd_engine *e, int rc)
{
    const char *why = rh_sim_trouble(e->sim);
    snprintf(e->trouble, sizeof e->trouble, "%s", why && *why ? why : rh_err_msg(rc));
    e->unstable = 1;
    e->paused = 1;
    char buf[1024], reason[300];
    proto_out o;
    proto_out_init_fixed(&o, buf, sizeof buf);
    rhd_as_value(reason, sizeof reason, e->trouble);
    proto_event_begin(&o, "unstable");
    kv_where(e, &o);
    proto_kv_str(&o, "reason", reason);
    proto_end(&o);
    rhd_engine_broadcast(e, &o);
    rhd_log("unstable at step %ld: %s", rhd_engine_step(e), e->trouble);
    answer_waits(e, 0, 1);
}

static void finished(rhd_engine *e, int kind)
{
    e->prog_active = 0;
    e->paused = 0;
    char buf[512];
    proto_out o;
    proto_out_init_fixed(&o, buf, sizeof buf);
    proto_event_begin(&o, "finished");
    kv_where(e, &o);
    rh_view v;
    rh_sim_view(e->sim, &v);
    proto_kv_double(&o, "gdot", v.gdot); /* the rate from now on: a ramp's final rate */
    proto_kv_str(&o, "prog", rh_prog_name(kind));
    proto_end(&o);
    rhd_engine_broadcast(e, &o);
    rhd_log("programme finished at step %ld", rhd_engine_step(e));
    answer_waits(e, 1, 0);
}

static void step(rhd_engine *e)
{
    int kind = rh_sim_prog(e->sim)->kind;
    int rc = rh_sim_prog_step(e->sim);
    e->fresh = 0;
    if (rc < 0) {
        halt(e, rc);
        return;
    }
    rh_meas_update(e->meas, e->sim);
    for (const rhd_hook *h = rhd_hooks(); h->name; h++)
        if (h->after_step) h->after_step(e);
    if (e->nsubs) post_records(e);
    if (rc == 1) finished(e, kind);
}

static void engine_exit(rhd_engine *e)
{
    batch_send_all(e);
    for (const rhd_hook *h = rhd_hooks(); h->name; h++)
        if (h->shutdown) h->shutdown(e);
    answer_waits(e, 0, 0);
    char buf[256];
    proto_out o;
    proto_out_init_fixed(&o, buf, sizeof buf);
    proto_event_begin(&o, "shutdown");
    proto_kv_long(&o, "step", rhd_engine_step(e));
    proto_end(&o);
    rhd_engine_broadcast(e, &o);
    rhd_log("simulation thread done at step %ld", rhd_engine_step(e));
    rhd_engine_send(e, RHD_ALL_CLIENTS, RHD_OUT_EXIT, NULL, 0);
}

void rhd_engine_main(void *arg)
{
    rhd_engine *e = arg;
    sigset_t all;
    sigfillset(&all);
    pthread_sigmask(SIG_BLOCK, &all, NULL); /* signals belong to the loop thread */
    /* one drain of the inbox and at most one step per turn: a stream of commands cannot
     * starve the simulation, and a command waits at most one step */
    for (;;) {
        if (atomic_load_explicit(&e->q->in_count, memory_order_acquire) > 0) drain_inbox(e);
        if (e->exiting) break;
        if (rhd_engine_state(e) == RHD_RUNNING) {
            step(e);
            release_held(e);
        } else if (atomic_load_explicit(&e->q->in_count, memory_order_acquire) == 0) {
            batch_send_all(e);
            /* pending recorded samples reach the file before we sleep */
            for (const rhd_hook *h = rhd_hooks(); h->name; h++)
                if (h->idle) h->idle(e);
            rhd_inbox_wait(e->q);
        }
    }
    engine_exit(e);
}
