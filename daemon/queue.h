/* The two queues between rheod's threads.
 *
 *   loop thread --inbox-->  simulation thread     (lines a client sent, framing markers,
 *                                                  connection events, the shutdown request)
 *   loop thread <--outbox-- simulation thread     (whole replies, events, data records,
 *                                                  close and exit requests) + uv_async_send
 *
 * Both are mutex-protected FIFOs of heap nodes that change hands whole: whoever takes a
 * node owns it and frees it.  The simulation thread polls the inbox between steps through
 * an atomic counter (one load per step), and sleeps on a condition variable while idle.
 * Clients are named by id, never by pointer: a client that is gone by the time a blob
 * arrives costs the loop one failed lookup. */
#ifndef RHD_QUEUE_H
#define RHD_QUEUE_H

#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>
#include <uv.h>

#define RHD_ALL_CLIENTS 0 /* outbox address: every connected client */

enum rhd_msg_kind {
    RHD_MSG_LINE = 0, /* a complete request line (may hold any byte) */
    RHD_MSG_TOOLONG,  /* the client sent a line over the limit; its bytes are gone */
    RHD_MSG_EOF,      /* the client will send nothing more: close it after its replies */
    RHD_MSG_GONE,     /* the connection is closed: forget the client */
    RHD_MSG_SHUTDOWN, /* SIGINT/SIGTERM: finish the step, then exit */
    RHD_MSG_AUTH,     /* `auth TOKEN`, checked by the loop: line is "ok", "bad" or "none" */
    RHD_MSG_STALLED,  /* the client's record queue is full: take no records for it */
    RHD_MSG_DRAINED,  /* ... and has drained to half: records again */
};

typedef struct rhd_msg {
    struct rhd_msg *next;
    uint64_t client;
    int kind;        /* enum rhd_msg_kind */
    uint64_t posted; /* uv_hrtime() when the loop thread queued it */
    size_t len;
    char line[]; /* len bytes, NUL-terminated */
} rhd_msg;

enum rhd_blob_kind {
    RHD_OUT_REPLY = 0, /* the one reply to one command (one or more lines) */
    RHD_OUT_EVENT,     /* an `event` line: never dropped */
    RHD_OUT_RECORD,    /* a `data` line: dropped when the client does not keep up */
    RHD_OUT_CLOSE,     /* close the client once what was queued before is written */
    RHD_OUT_EXIT,      /* the simulation thread has ended: shut the daemon down */
};

typedef struct rhd_blob {
    struct rhd_blob *next;
    uint64_t client; /* or RHD_ALL_CLIENTS */
    int kind;        /* enum rhd_blob_kind */
    long nrec;       /* RECORD: the records in text (the engine batches them) */
    int raw;         /* RECORD: text holds nrec struct rhd_rec (records.h), not yet lines */
    long dropped;    /* RECORD: records dropped at the source before these */
    size_t len;
    char text[]; /* len bytes of complete lines */
} rhd_blob;

typedef struct rhd_queues {
    uv_mutex_t in_mu;
    uv_cond_t in_cv;
    rhd_msg *in_head, *in_tail;
    atomic_long in_count; /* messages in the inbox; read without the lock between steps */

    uv_mutex_t out_mu;
    rhd_blob *out_head, *out_tail;
    atomic_long out_records; /* data records in the outbox, for the source-side bound */
    uv_async_t *wake;        /* the loop's async handle; NULL until the loop sets it */

    atomic_int nclients; /* connected clients, kept by the loop, shown by `status` */

    /* While the simulation thread runs a command that may take long (set-n, prepare,
     * set-phi, ...), busy is 1 and snap holds the `status` reply of the moment before it
     * began (busy=NAME): the loop answers a client's `status` from it, if that client has
     * no command of its own in the engine (its order is kept). */
    atomic_int busy;
    uv_mutex_t snap_mu;
    char *snap;
    size_t snap_len;
} rhd_queues;

int rhd_queues_init(rhd_queues *q);
/* Frees whatever is still queued. No thread may use q afterwards. */
void rhd_queues_destroy(rhd_queues *q);

/* A new message carrying a copy of line[0..len) (line may be NULL when len is 0);
 * NULL when out of memory. */
rhd_msg *rhd_msg_new(uint64_t client, int kind, const char *line, size_t len);
void rhd_inbox_post(rhd_queues *q, rhd_msg *m);
/* Takes the whole inbox (oldest first), NULL when empty. */
rhd_msg *rhd_inbox_take(rhd_queues *q);
/* Blocks until the inbox holds a message. */
void rhd_inbox_wait(rhd_queues *q);

rhd_blob *rhd_blob_new(uint64_t client, int kind, const char *text, size_t len);
/* Appends b and wakes the loop. */
void rhd_outbox_post(rhd_queues *q, rhd_blob *b);
/* Takes the whole outbox (oldest first), NULL when empty. */
rhd_blob *rhd_outbox_take(rhd_queues *q);

#endif
