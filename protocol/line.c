/* Line framing. The buffer holds, in order: bytes already handed out (before rpos),
 * complete lines not yet taken, and the current partial line (the last `partial` bytes
 * before wpos). Overlong lines are cut at feed time, not at next time, so that a stream
 * without newlines never makes the buffer grow: once a partial line reaches max_line+2
 * bytes (one more than the longest legal line plus its CR) the reader ends it with an LF of
 * its own and drops input up to the real LF. Such a cut line is the only kind that can be
 * longer than max_line+1, and proto_reader_next recognises it by that length alone, which
 * keeps the ETOOLONG report in order with the lines around it. */
#include "line.h"

#include <stdlib.h>
#include <string.h>

#include "error.h"

struct proto_reader {
    char *buf;
    size_t cap;
    size_t rpos;    /* next byte not yet handed out */
    size_t wpos;    /* end of buffered data */
    size_t partial; /* bytes of the unterminated last line, all before wpos */
    size_t max_line;
    int discard; /* dropping the tail of an overlong line up to its LF */
};

/* Room for the longest partial line we store, its terminating LF, and one byte of slack. */
static size_t base_cap(size_t max_line)
{
    return max_line + 4;
}

/* Growth beyond the base size that is kept between feeds: about one socket read's worth, so
 * a client that pipelines steadily does not cost a realloc pair per read. */
#define KEEP_EXTRA 65536

proto_reader *proto_reader_new(size_t max_line)
{
    if (max_line == 0 || max_line > ((size_t)-1) / 4) return NULL;
    proto_reader *r = calloc(1, sizeof *r);
    if (!r) return NULL;
    r->cap = base_cap(max_line);
    r->buf = malloc(r->cap);
    if (!r->buf) {
        free(r);
        return NULL;
    }
    r->max_line = max_line;
    return r;
}

void proto_reader_free(proto_reader *r)
{
    if (!r) return;
    free(r->buf);
    free(r);
}

/* Drops what was handed out. Lines returned earlier point into that region, which is why
 * feed invalidates them. */
static void compact(proto_reader *r)
{
    if (r->rpos == 0) return;
    size_t keep = r->wpos - r->rpos;
    memmove(r->buf, r->buf + r->rpos, keep);
    r->rpos = 0;
    r->wpos = keep;
}

static int append(proto_reader *r, const char *p, size_t n)
{
    if (n > r->cap - r->wpos) {
        if (n > ((size_t)-1) / 2 - r->wpos) return RH_ENOMEM;
        size_t need = r->wpos + n;
        size_t cap = r->cap * 2 > need ? r->cap * 2 : need;
        char *nb = realloc(r->buf, cap);
        if (!nb) return RH_ENOMEM;
        r->buf = nb;
        r->cap = cap;
    }
    memcpy(r->buf + r->wpos, p, n);
    r->wpos += n;
    return 0;
}

int proto_reader_feed(proto_reader *r, const char *buf, size_t len)
{
    compact(r);
    /* A buffer that grew for a big burst of complete lines goes back to its base size once
     * they have been taken, so one large pipelined write does not pin memory forever. */
    if (r->cap > base_cap(r->max_line) + KEEP_EXTRA && r->wpos <= base_cap(r->max_line)) {
        char *nb = realloc(r->buf, base_cap(r->max_line));
        if (nb) {
            r->buf = nb;
            r->cap = base_cap(r->max_line);
        }
    }
    const size_t limit = r->max_line + 2;
    while (len > 0) {
        if (r->discard) {
            const char *lf = memchr(buf, '\n', len);
            if (!lf) return 0;
            len -= (size_t)(lf + 1 - buf);
            buf = lf + 1;
            r->discard = 0;
            continue;
        }
        size_t room = limit - r->partial; /* >= 1: a full partial line is cut at once */
        size_t scan = len < room ? len : room;
        const char *lf = memchr(buf, '\n', scan);
        size_t n = lf ? (size_t)(lf + 1 - buf) : scan;
        int rc = append(r, buf, n);
        if (rc < 0) return rc;
        buf += n;
        len -= n;
        if (lf) {
            r->partial = 0;
        } else if ((r->partial += n) == limit) {
            rc = append(r, "\n", 1);
            if (rc < 0) return rc;
            r->partial = 0;
            r->discard = 1;
        }
    }
    return 0;
}

int proto_reader_next(proto_reader *r, const char **line, size_t *len)
{
    *line = NULL;
    *len = 0;
    size_t avail = r->wpos - r->rpos - r->partial;
    if (avail == 0) return 0;
    char *start = r->buf + r->rpos;
    char *lf = memchr(start, '\n', avail);
    /* Everything before the partial line ends with an LF, so lf is never NULL here. */
    size_t n = (size_t)(lf - start);
    r->rpos += n + 1;
    if (r->rpos == r->wpos)
        r->rpos = r->wpos = 0; /* spares the next feed a memmove; data stays in place */
    *lf = '\0';
    if (n > 0 && start[n - 1] == '\r') start[--n] = '\0';
    if (n > r->max_line) return RH_ETOOLONG;
    *line = start;
    *len = n;
    return 1;
}

size_t proto_reader_pending(const proto_reader *r)
{
    return r->partial;
}

size_t proto_reader_capacity(const proto_reader *r)
{
    return r->cap;
}
