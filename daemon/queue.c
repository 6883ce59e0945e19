#include "queue.h"

#include <stdlib.h>
#include <string.h>

int rhd_queues_init(rhd_queues *q)
{
    memset(q, 0, sizeof *q);
    if (uv_mutex_init(&q->in_mu) < 0) return -1;
    if (uv_cond_init(&q->in_cv) < 0) {
        uv_mutex_destroy(&q->in_mu);
        return -1;
    }
    if (uv_mutex_init(&q->out_mu) < 0) {
        uv_cond_destroy(&q->in_cv);
        uv_mutex_destroy(&q->in_mu);
        return -1;
    }
    if (uv_mutex_init(&q->snap_mu) < 0) {
        uv_mutex_destroy(&q->out_mu);
        uv_cond_destroy(&q->in_cv);
        uv_mutex_destroy(&q->in_mu);
        return -1;
    }
    atomic_init(&q->busy, 0);
    atomic_init(&q->in_count, 0);
    atomic_init(&q->out_records, 0);
    atomic_init(&q->nclients, 0);
    return 0;
}

void rhd_queues_destroy(rhd_queues *q)
{
    for (rhd_msg *m = q->in_head, *next; m; m = next) {
        next = m->next;
        free(m);
    }
    for (rhd_blob *b = q->out_head, *next; b; b = next) {
        next = b->next;
        free(b);
    }
    q->in_head = q->in_tail = NULL;
    q->out_head = q->out_tail = NULL;
    free(q->snap);
    q->snap = NULL;
    uv_mutex_destroy(&q->snap_mu);
    uv_mutex_destroy(&q->out_mu);
    uv_cond_destroy(&q->in_cv);
    uv_mutex_destroy(&q->in_mu);
}

rhd_msg *rhd_msg_new(uint64_t client, int kind, const char *line, size_t len)
{
    rhd_msg *m = malloc(sizeof *m + len + 1);
    if (!m) return NULL;
    m->next = NULL;
    m->client = client;
    m->kind = kind;
    m->posted = uv_hrtime();
    m->len = len;
    if (len) memcpy(m->line, line, len);
    m->line[len] = '\0';
    return m;
}

void rhd_inbox_post(rhd_queues *q, rhd_msg *m)
{
    m->next = NULL;
    uv_mutex_lock(&q->in_mu);
    if (q->in_tail)
        q->in_tail->next = m;
    else
        q->in_head = m;
    q->in_tail = m;
    atomic_fetch_add_explicit(&q->in_count, 1, memory_order_release);
    uv_cond_signal(&q->in_cv);
    uv_mutex_unlock(&q->in_mu);
}

rhd_msg *rhd_inbox_take(rhd_queues *q)
{
    uv_mutex_lock(&q->in_mu);
    rhd_msg *m = q->in_head;
    q->in_head = q->in_tail = NULL;
    atomic_store_explicit(&q->in_count, 0, memory_order_relaxed);
    uv_mutex_unlock(&q->in_mu);
    return m;
}

void rhd_inbox_wait(rhd_queues *q)
{
    uv_mutex_lock(&q->in_mu);
    while (!q->in_head)
        uv_cond_wait(&q->in_cv, &q->in_mu);
    uv_mutex_unlock(&q->in_mu);
}

rhd_blob *rhd_blob_new(uint64_t client, int kind, const char *text, size_t len)
{
    rhd_blob *b = malloc(sizeof *b + len + 1);
    if (!b) return NULL;
    b->next = NULL;
    b->client = client;
    b->kind = kind;
    b->nrec = kind == RHD_OUT_RECORD;
    b->raw = 0;
    b->dropped = 0;
    b->len = len;
    if (len) memcpy(b->text, text, len);
    b->text[len] = '\0';
    return b;
}

void rhd_outbox_post(rhd_queues *q, rhd_blob *b)
{
    b->next = NULL;
    uv_mutex_lock(&q->out_mu);
    if (q->out_tail)
        q->out_tail->next = b;
    else
        q->out_head = b;
    q->out_tail = b;
    if (b->kind == RHD_OUT_RECORD)
        atomic_fetch_add_explicit(&q->out_records, b->nrec, memory_order_relaxed);
    uv_async_t *wake = q->wake;
    uv_mutex_unlock(&q->out_mu);
    if (wake) uv_async_send(wake);
}

rhd_blob *rhd_outbox_take(rhd_queues *q)
{
    uv_mutex_lock(&q->out_mu);
    rhd_blob *b = q->out_head;
    q->out_head = q->out_tail = NULL;
    long nrec = 0;
    for (rhd_blob *p = b; p; p = p->next)
        nrec += p->kind == RHD_OUT_RECORD ? p->nrec : 0;
    atomic_fetch_sub_explicit(&q->out_records, nrec, memory_order_relaxed);
    uv_mutex_unlock(&q->out_mu);
    return b;
}
