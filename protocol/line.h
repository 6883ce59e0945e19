/* Line framing for the rheod protocol: bytes in, complete lines out. No I/O.
 *
 * Shape of hiredis's reader: create, feed what the socket gave, take lines until there are
 * none, free. A line may arrive split across any number of feeds; LF ends a line and one CR
 * before it is dropped, so CRLF and LF clients both work. Memory is bounded by the longest
 * allowed line: bytes of an overlong line are never stored past max_line+2, so a peer that
 * sends megabytes without a newline costs nothing but CPU. */
#ifndef PROTO_LINE_H
#define PROTO_LINE_H

#include <stddef.h>

typedef struct proto_reader proto_reader;

/* A reader that accepts lines of up to max_line bytes (not counting CR/LF).
 * Returns NULL when out of memory or when max_line is 0 or absurdly large. */
proto_reader *proto_reader_new(size_t max_line);
void proto_reader_free(proto_reader *r);

/* Takes a copy of len bytes. Returns 0, or RH_ENOMEM when the buffer could not grow (then
 * only a prefix of buf was taken and the stream is broken: close the connection).
 * Feeding invalidates lines returned earlier. Complete lines are kept until taken with
 * proto_reader_next, so drain the reader after each feed: that keeps the buffer at one
 * feed's worth of complete lines plus at most max_line+2 bytes of a partial one. */
int proto_reader_feed(proto_reader *r, const char *buf, size_t len);

/* Returns 1 and the next complete line (*line, *len; no LF, no trailing CR), 0 when no
 * complete line is buffered, or RH_ETOOLONG (once per overlong line, *line = NULL,
 * *len = 0) as soon as a line has grown past max_line; the rest of that line, up to and
 * including its LF, is then dropped and reading resumes with the line after it.
 * The line is NUL-terminated at line[*len] but may hold NUL bytes of its own: use *len.
 * It stays valid until the next call to proto_reader_next or proto_reader_feed. */
int proto_reader_next(proto_reader *r, const char **line, size_t *len);

/* Bytes of a line whose LF has not arrived yet (non-zero at EOF: the peer closed mid-line). */
size_t proto_reader_pending(const proto_reader *r);

/* Bytes allocated for the buffer; for tests and memory accounting. */
size_t proto_reader_capacity(const proto_reader *r);

#endif
