/* The simulation thread: owner of the sample, the statistics and every command's effect.
 *
 * One loop: take what the inbox holds and execute it in order, then make one step if a
 * programme runs, else sleep until the inbox has something.  So a command is always applied
 * between two steps, the replies to one client leave in the order it sent its commands,
 * and a command waits at most one step (plus the commands queued before it).
 *
 * The engine knows the clients only as peers keyed by id: their subscriptions, a pending
 * `wait`, and the commands held behind that wait.  It never touches a socket; everything
 * it says goes through the outbox as whole blobs. */
#ifndef RHD_ENGINE_H
#define RHD_ENGINE_H

#include <stdint.h>

#include "format.h"
#include "measure.h"
#include "parse.h"
#include "queue.h"
#include "sim.h"
#include "switch.h"

#define RHD_MAX_STREAMS 8
/* RECORD blobs allowed in the outbox before the engine drops records at the source (only
 * reached when the loop thread falls behind the simulation). */
#define RHD_OUTBOX_MAX_RECORDS 16384
/* A batch of records goes to the loop thread when this much time has passed since the last
 * one went (nanoseconds), when it holds this many bytes, before anything else for the same
 * peer, and before the simulation thread sleeps. */
#define RHD_BATCH_NS    (10 * 1000 * 1000)
#define RHD_BATCH_BYTES (32 * 1024)

enum rhd_state { RHD_EMPTY = 0, RHD_READY, RHD_RUNNING, RHD_PAUSED, RHD_UNSTABLE };

typedef struct rhd_sub {
    int on;
    long every;         /* a record at every step divisible by every (0: use dstrain) */
    double dstrain;     /* a record whenever the strain moved this far since the last */
    double last_strain; /* strain at the last record (or the subscription) */
} rhd_sub;

/* A peer's data records not yet handed to the loop thread.  Handing one over costs a lock,
 * a wake-up and cache lines crossing cores (microseconds, against a step of tens of
 * microseconds), so the records of up to 10 ms go as one blob; anything else for
 * the peer (a reply, an event) sends the batch first, so the order is kept. */
typedef struct rhd_batch {
    char *buf;
    size_t len, cap;
    long nrec;    /* records in buf */
    long dropped; /* records dropped at the source before buf's */
} rhd_batch;

typedef struct rhd_peer {
    uint64_t id;
    rhd_sub sub[RHD_MAX_STREAMS];
    int nsubs;
    int waiting; /* a `wait` is pending: later commands are held */
    int closing; /* `quit` or end of input seen: later lines are ignored */
    int stalled; /* the connection's record queue is full (RHD_MSG_STALLED): no records */
    char auth;   /* the loop's verdict on the `auth` being run: 'o'k, 'b'ad, 'n'o token */
    rhd_batch batch;
    long src_dropped; /* records dropped at the source since the last batch began */
    rhd_msg *held, *held_tail;
    struct rhd_peer *next;
} rhd_peer;

/* --max-n's default: a prepared sample takes about 260 bytes a disk (docs/protocol.md,
 * "Resource bounds"), so 1e6 disks are some 300 MB resident and a 180 MB checkpoint. */
#define RHD_MAX_N_DEFAULT 1000000L

typedef struct rhd_config {
    const char *data_dir; /* absolute, exists */
    int threads;
    long max_n; /* no sample with more disks (set-n, set-param n=, load) */
    long long
        max_data_bytes; /* bytes the data directory may hold (save, record, export); 0: no limit */
    const char *author; /* author/name of H5MD recordings (--author, $USER, the login name) */
} rhd_config;

typedef struct rhd_engine {
    rh_sim *sim;
    rh_meas *meas;
    rhd_queues *q;
    const rhd_config *cfg;
    int threads;     /* force-loop threads in effect (rh_sim_set_threads) */
    int prog_active; /* a programme was started and has not ended */
    int paused;      /* stepping suspended (pause, or an instability) */
    int unstable;    /* the last step failed; cleared by a change of the sample */
    char trouble[256];
    int fresh;            /* prepared and not stepped since: rh_sim_obs() is stale */
    double stats_strain0; /* strain at the last statistics reset */
    rhd_peer *peers;
    int nsubs;           /* subscriptions over all peers */
    int exiting;         /* shutdown requested: stop after the current message */
    uint64_t msg_posted; /* when the message being executed was queued (uv_hrtime) */
    proto_req req;
    proto_out out;       /* the reply being built */
    rh_switch sw;        /* switching detector (set-switch, cmd_stress.c) */
    long batched;        /* records in the peers' batches */
    uint64_t batch_sent; /* uv_hrtime() when batches last went out */
} rhd_engine;

int rhd_engine_init(rhd_engine *e, rhd_queues *q, const rhd_config *cfg, char *why, size_t whylen);
void rhd_engine_free(rhd_engine *e);
/* The thread's body (uv_thread_create); returns after posting RHD_OUT_EXIT. */
void rhd_engine_main(void *arg);

/* ---- for command handlers (run on the simulation thread) ---- */

int rhd_engine_state(const rhd_engine *e);
const char *rhd_state_name(int state);
/* Whether rh_sim_obs() describes the sample as it is (not empty, stepped since prepare). */
int rhd_engine_obs_valid(const rhd_engine *e);
/* Step, time and strain of the sample as it is now (0 for an empty or fresh sample). */
long rhd_engine_step(const rhd_engine *e);
double rhd_engine_time(const rhd_engine *e);
double rhd_engine_strain(const rhd_engine *e);

/* Forget the statistics (rh_meas_reset) at the current state. */
void rhd_engine_reset_stats(rhd_engine *e);
/* A programme was just started with rh_sim_prog_start. */
void rhd_engine_prog_started(rhd_engine *e);
/* Ends the programme in progress (if any) without it finishing: rh_sim_prog_stop,
 * `event stopped ... cause=CAUSE` to everyone, pending waits answered finished=0.
 * Returns 1 if there was one. */
int rhd_engine_prog_end(rhd_engine *e, const char *cause);
/* The sample was changed by a command (a parameter, the rate, phi, a new preparation):
 * clears the instability, ends the programme if the sample is no longer prepared (returns
 * 1 then), resets the statistics.  fresh: the sample was just prepared (step 0). */
int rhd_engine_changed(rhd_engine *e, const char *cause, int fresh);

/* Sends the finished text of o (one or more lines) to every client as an event. */
void rhd_engine_broadcast(rhd_engine *e, const proto_out *o);
/* Queues text for one client. */
void rhd_engine_send(rhd_engine *e, uint64_t client, int kind, const char *text, size_t len);

/* msg made fit for one value of a reply: '_' for each blank, ':' for each '='. */
void rhd_as_value(char *dst, size_t size, const char *msg);

/* Peers with at least one subscription. */
int rhd_engine_subscribers(const rhd_engine *e);

#endif
