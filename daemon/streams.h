/* Data streams a client can subscribe to (`subscribe NAME every=K|dstrain=X`).
 *
 * One table: a name and a formatter that writes one `data NAME key=value ...` line from
 * the step just made.  The engine calls a formatter only at a step where some subscriber
 * is due, once per stream however many subscribers want it.  A new stream is one entry
 * here and a paragraph in docs/protocol.md. */
#ifndef RHD_STREAMS_H
#define RHD_STREAMS_H

#include "engine.h"

typedef struct rhd_stream {
    const char *name;
    int (*format)(const rhd_engine *e, proto_out *o); /* 0, or RH_ENOMEM */
} rhd_stream;

/* The table, terminated by an entry with name == NULL (at most RHD_MAX_STREAMS). */
const rhd_stream *rhd_streams(void);
/* Index of the stream called name, or -1. */
int rhd_stream_find(const char *name);

#endif
