/* Building reply lines. Pure: writes into a proto_out, never to a socket.
 *
 *   ok key=value ...\n                      proto_ok_begin, proto_kv_*, proto_end
 *   err WORD message\n                      proto_err
 *   ok rows=K cols=a,b ...\n + K rows       proto_table_begin, proto_kv_*, proto_end,
 *                                           then K x proto_table_row
 *   data NAME key=value ...\n               proto_data_begin, proto_kv_*, proto_end
 *   event NAME key=value ...\n              proto_event_begin, proto_kv_*, proto_end
 *
 * Whatever the arguments hold, a reply cannot break framing: words and values are cut down
 * to printable non-blank bytes, error messages to printable bytes. Doubles are written with
 * %.17g, which strtod reads back bit for bit; NaN is always "nan", infinities "inf"/"-inf".
 *
 * Errors are sticky (like hiredis's reader): once a write does not fit, o->overflow is set,
 * that write and all later ones are dropped, and every call returns RH_ENOMEM until
 * proto_out_reset. The buffer then holds an unfinished reply: reset it and send an error. */
#ifndef PROTO_FORMAT_H
#define PROTO_FORMAT_H

#include <stddef.h>

#define PROTO_ERR_MSG_MAX 512 /* bytes of an error message kept; the rest is cut */

typedef struct proto_out {
    char *buf;    /* NUL-terminated at buf[len] whenever cap > 0 */
    size_t len;   /* bytes of output so far */
    size_t cap;   /* bytes of storage, terminator included */
    int overflow; /* a write was dropped; sticky until reset */
    int fixed;    /* storage belongs to the caller and never grows */
} proto_out;

/* Growable output, empty; allocates on first write. */
void proto_out_init(proto_out *o);
/* Output into the caller's buf[cap]; replies longer than cap-1 bytes set overflow. */
void proto_out_init_fixed(proto_out *o, char *buf, size_t cap);
/* Frees growable storage (not fixed storage) and leaves o empty and reusable. */
void proto_out_free(proto_out *o);
/* Empties o and clears overflow; keeps the storage. */
void proto_out_reset(proto_out *o);

/* Each returns 0, or RH_ENOMEM once o has overflowed. */
int proto_ok_begin(proto_out *o);                                   /* "ok" */
int proto_data_begin(proto_out *o, const char *name);               /* "data NAME" */
int proto_event_begin(proto_out *o, const char *name);              /* "event NAME" */
int proto_table_begin(proto_out *o, long rows, const char *cols);   /* "ok rows=K cols=C" */
int proto_kv_double(proto_out *o, const char *key, double v);       /* " key=%.17g" */
int proto_kv_long(proto_out *o, const char *key, long v);           /* " key=%ld" */
int proto_kv_str(proto_out *o, const char *key, const char *value); /* " key=word" */
int proto_end(proto_out *o);                                        /* "\n" */
/* n values separated by single spaces, then "\n". */
int proto_table_row(proto_out *o, const double *vals, int n);

/* A whole "err WORD message\n" line. fmt may be NULL (then "err WORD\n"). The message is
 * cut to PROTO_ERR_MSG_MAX bytes and every byte outside 0x20..0x7e becomes '?', so user
 * input can be quoted in it safely. */
int proto_err(proto_out *o, const char *word, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* One line of free text (help's "# ..." lines) and its "\n": every byte outside 0x20..0x7e
 * becomes '?', so the line cannot break framing. */
int proto_text_line(proto_out *o, const char *text);

/* Writes v as the reply grammar does ("%.17g", "nan", "inf", "-inf") into buf[size], like
 * snprintf: returns the length the text needs, always < 32, so buf[32] never truncates. */
size_t proto_fmt_double(char *buf, size_t size, double v);

#endif
