/* Reply formatting. Every public call reserves the exact number of bytes it will write and
 * then fills them, so a call either lands whole or not at all: an overflowed buffer never
 * ends in half a number. Sanitising happens while copying, byte for byte, which keeps the
 * guarantee that no argument can inject a CR/LF or split a word. */
#include "format.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"

#define NUM_MAX 32 /* "%.17g" of a double needs at most 24 bytes plus the terminator */

void proto_out_init(proto_out *o)
{
    memset(o, 0, sizeof *o);
}

void proto_out_init_fixed(proto_out *o, char *buf, size_t cap)
{
    memset(o, 0, sizeof *o);
    o->buf = buf;
    o->cap = cap;
    o->fixed = 1;
    if (cap > 0) buf[0] = '\0';
}

void proto_out_free(proto_out *o)
{
    if (!o->fixed) free(o->buf);
    memset(o, 0, sizeof *o);
}

void proto_out_reset(proto_out *o)
{
    o->len = 0;
    o->overflow = 0;
    if (o->cap > 0) o->buf[0] = '\0';
}

/* Room for n more bytes (plus the terminator), or NULL after marking overflow. */
static char *reserve(proto_out *o, size_t n)
{
    if (o->overflow) return NULL;
    if (o->cap == 0 || n > o->cap - 1 - o->len) {
        if (o->fixed || n > ((size_t)-1) / 4 - o->len) {
            o->overflow = 1;
            return NULL;
        }
        size_t need = o->len + n + 1;
        size_t cap = o->cap ? o->cap : 256;
        while (cap < need)
            cap *= 2;
        char *nb = realloc(o->buf, cap);
        if (!nb) {
            o->overflow = 1;
            return NULL;
        }
        o->buf = nb;
        o->cap = cap;
    }
    return o->buf + o->len;
}

static void commit(proto_out *o, size_t n)
{
    o->len += n;
    o->buf[o->len] = '\0';
}

static int is_word_byte(unsigned char c)
{
    return c > 0x20 && c < 0x7f && c != '=';
}

/* A word never comes out empty: that would be a "key=" the parser refuses. */
static size_t word_len(const char *s)
{
    size_t n = s ? strlen(s) : 0;
    return n ? n : 1;
}

static void copy_word(char *dst, const char *s)
{
    if (!s || !*s) {
        *dst = '?';
        return;
    }
    for (; *s; s++)
        *dst++ = is_word_byte((unsigned char)*s) ? *s : '?';
}

/* " key=value", both sanitised to words. */
static int put_kv(proto_out *o, const char *key, const char *value)
{
    size_t lk = word_len(key), lv = word_len(value);
    size_t n = 1 + lk + 1 + lv;
    char *p = reserve(o, n);
    if (!p) return RH_ENOMEM;
    p[0] = ' ';
    copy_word(p + 1, key);
    p[1 + lk] = '=';
    copy_word(p + 2 + lk, value);
    commit(o, n);
    return 0;
}

static int put_raw(proto_out *o, const char *s, size_t n)
{
    char *p = reserve(o, n);
    if (!p) return RH_ENOMEM;
    memcpy(p, s, n);
    commit(o, n);
    return 0;
}

size_t proto_fmt_double(char *buf, size_t size, double v)
{
    int n;
    if (isnan(v))
        n = snprintf(buf, size, "nan"); /* printf would say "-nan" for some payloads */
    else if (isinf(v))
        n = snprintf(buf, size, v < 0 ? "-inf" : "inf");
    else
        n = snprintf(buf, size, "%.17g", v);
    return n < 0 ? 0 : (size_t)n;
}

int proto_ok_begin(proto_out *o)
{
    return put_raw(o, "ok", 2);
}

static int begin_named(proto_out *o, const char *kind, const char *name)
{
    size_t lk = strlen(kind);
    size_t n = lk + 1 + word_len(name);
    char *p = reserve(o, n);
    if (!p) return RH_ENOMEM;
    memcpy(p, kind, lk);
    p[lk] = ' ';
    copy_word(p + lk + 1, name);
    commit(o, n);
    return 0;
}

int proto_data_begin(proto_out *o, const char *name)
{
    return begin_named(o, "data", name);
}

int proto_event_begin(proto_out *o, const char *name)
{
    return begin_named(o, "event", name);
}

int proto_table_begin(proto_out *o, long rows, const char *cols)
{
    proto_ok_begin(o);
    proto_kv_long(o, "rows", rows);
    return proto_kv_str(o, "cols", cols);
}

int proto_kv_str(proto_out *o, const char *key, const char *value)
{
    return put_kv(o, key, value);
}

int proto_kv_double(proto_out *o, const char *key, double v)
{
    char num[NUM_MAX];
    proto_fmt_double(num, sizeof num, v);
    return put_kv(o, key, num);
}

int proto_kv_long(proto_out *o, const char *key, long v)
{
    char num[NUM_MAX];
    snprintf(num, sizeof num, "%ld", v);
    return put_kv(o, key, num);
}

int proto_end(proto_out *o)
{
    return put_raw(o, "\n", 1);
}

int proto_table_row(proto_out *o, const double *vals, int n)
{
    /* Two passes (measure, then write) so the row is reserved in one piece. */
    size_t total = 1; /* the LF */
    for (int i = 0; i < n; i++) {
        char num[NUM_MAX];
        total += proto_fmt_double(num, sizeof num, vals[i]) + (i > 0);
    }
    char *p = reserve(o, total);
    if (!p) return RH_ENOMEM;
    char *start = p;
    for (int i = 0; i < n; i++) {
        if (i > 0) *p++ = ' ';
        char num[NUM_MAX];
        size_t k = proto_fmt_double(num, sizeof num, vals[i]);
        memcpy(p, num, k);
        p += k;
    }
    *p++ = '\n';
    commit(o, (size_t)(p - start));
    return 0;
}

int proto_err(proto_out *o, const char *word, const char *fmt, ...)
{
    char msg[PROTO_ERR_MSG_MAX + 1];
    size_t ml = 0;
    if (fmt) {
        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(msg, sizeof msg, fmt, ap);
        va_end(ap);
        if (n > 0) ml = (size_t)n < sizeof msg ? (size_t)n : sizeof msg - 1;
    }
    size_t n = 3 + 1 + word_len(word) + (ml ? 1 + ml : 0) + 1;
    char *p = reserve(o, n);
    if (!p) return RH_ENOMEM;
    memcpy(p, "err ", 4);
    copy_word(p + 4, word);
    p += 4 + word_len(word);
    if (ml) {
        *p++ = ' ';
        /* msg[0..ml) may hold any byte, NUL included (a %c of 0): all are mapped. */
        for (size_t i = 0; i < ml; i++) {
            unsigned char c = (unsigned char)msg[i];
            *p++ = (c >= 0x20 && c <= 0x7e) ? (char)c : '?';
        }
    }
    *p = '\n';
    commit(o, n);
    return 0;
}

int proto_text_line(proto_out *o, const char *text)
{
    size_t n = strlen(text);
    char *p = reserve(o, n + 1);
    if (!p) return RH_ENOMEM;
    for (size_t i = 0; i < n; i++) {
        unsigned char ch = (unsigned char)text[i];
        p[i] = (ch >= 0x20 && ch <= 0x7e) ? (char)ch : '?';
    }
    p[n] = '\n';
    commit(o, n + 1);
    return 0;
}
