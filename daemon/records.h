/* Data records as they cross from the simulation thread to the loop thread: the loop's whole
 * view of the streams (streams.h is the simulation thread's).
 *
 * The simulation thread takes a record's numbers raw (struct rhd_rec) and batches them in
 * a RECORD blob (queue.h, raw=1); the loop thread turns a batch into `data NAME key=value
 * ...` lines with rhd_streams_render when it delivers it.  This header includes no core/
 * header and nothing of the engine, so that server.c (libuv, sockets) compiles without the
 * simulation's headers: tests/test_layering.sh checks that. */
#ifndef RHD_RECORDS_H
#define RHD_RECORDS_H

#include "queue.h"

#define RHD_MAX_STREAMS 8 /* entries of the stream table (streams.c) at most */
#define RHD_REC_VALS    12

/* One record as the simulation thread took it. */
typedef struct rhd_rec {
    int stream; /* index into the table */
    double v[RHD_REC_VALS];
} rhd_rec;

/* Index of the stream called name, or -1. */
int rhd_stream_find(const char *name);
/* A RECORD blob whose text holds b->nrec rhd_rec (b->raw) as one of their lines; b is freed.
 * NULL when there is no memory for it (the records are lost, and logged).  Loop thread. */
rhd_blob *rhd_streams_render(rhd_blob *b);

#endif
