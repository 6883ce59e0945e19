/* Data streams a client can subscribe to (`subscribe NAME every=K|dstrain=X`).
 *
 * One table: a name, what a record holds, and how it is written.  At a step where some
 * subscriber is due the simulation thread takes the record's numbers (once per stream,
 * however many subscribers want it) and batches them raw; the loop thread writes the
 * `data NAME key=value ...` lines when it delivers the batch.  Formatting seventeen digits
 * of a dozen numbers costs microseconds: on the loop thread that is off the step's path.
 * A new stream is one entry here and a paragraph in docs/protocol.md.
 *
 * This is the simulation thread's side (the table's take functions read the engine); the
 * loop thread sees only records.h. */
#ifndef RHD_STREAMS_H
#define RHD_STREAMS_H

#include "engine.h"
#include "records.h"

typedef struct rhd_stream {
    const char *name;
    void (*take)(const rhd_engine *e, double *v); /* simulation thread */
    int (*format)(const double *v, proto_out *o); /* loop thread; 0, or RH_ENOMEM */
} rhd_stream;

/* The table, terminated by an entry with name == NULL (at most RHD_MAX_STREAMS). */
const rhd_stream *rhd_streams(void);

#endif
