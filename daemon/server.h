/* The loop thread's side of rheod: listening sockets, clients, framing, write queues,
 * signals, and the orderly end.
 *
 * A client's bytes go through a protocol/line.h reader; each complete line goes to the
 * engine's inbox as is (the engine parses it), an overlong one as a marker.  What the
 * engine sends back arrives as whole blobs; each client has one FIFO of them, handed to
 * libuv only while the client's libuv write queue is below RHD_WRITE_HIGH, so a client
 * that does not read builds up our FIFO, not libuv's.  In that FIFO data records are
 * bounded (and then dropped and counted); replies and events are never dropped, and a
 * client whose unread replies exceed RHD_REPLY_HARD is disconnected.  A client that keeps
 * sending commands faster than it reads the replies is simply not read for a while
 * (RHD_MAX_INFLIGHT, RHD_READ_PAUSE_BYTES). */
#ifndef RHD_SERVER_H
#define RHD_SERVER_H

#include <sys/socket.h>
#include <uv.h>

#include "queue.h"

#define RHD_MAX_CLIENTS      256
#define RHD_MAX_INFLIGHT     64                /* commands of one client in the engine */
#define RHD_WRITE_HIGH       (256 * 1024)      /* libuv write queue above which we hold */
#define RHD_REC_MAX          4096              /* data records queued per client */
#define RHD_REC_BYTES        (1024 * 1024)     /* ... and their bytes */
#define RHD_READ_PAUSE_BYTES (1024 * 1024)     /* unwritten replies that pause reading */
#define RHD_REPLY_HARD       (8 * 1024 * 1024) /* unwritten replies that disconnect */
#define RHD_LINGER_MS        2000              /* time clients get to drain at shutdown */
#define RHD_MAX_SIGNALS      48                /* signals caught (server.c, on_signal) */

typedef struct rhd_server rhd_server;

/* Binds the Unix socket (and TCP when tcp is not NULL: its connections must give `auth
 * token` before anything else) and starts listening and handling signals.  Returns 0, or an exit
 * status (listen.h) with why set; on failure everything it made is closed again and only
 * rhd_server_free remains to be called. */
int rhd_server_init(rhd_server **out, uv_loop_t *loop, rhd_queues *q, const char *socket_path,
                    const struct sockaddr *tcp, const char *token, char *why, size_t whylen);
/* The engine thread is running: the server joins it when the engine says RHD_OUT_EXIT. */
void rhd_server_engine_started(rhd_server *s, uv_thread_t *engine);
/* Closes everything without an engine (its start failed); then run the loop to the end. */
void rhd_server_abort(rhd_server *s);
/* After uv_run has returned. */
void rhd_server_free(rhd_server *s);

#endif
