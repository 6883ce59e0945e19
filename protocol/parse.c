/* Request parsing, in the manner of memcached's proto_parser: one pass over a private copy
 * of the line that checks the bytes, cuts words in place with NULs and records pointers.
 * Nothing is allocated and nothing outside *req is written, so the function can be called
 * on hostile input as often as the peer likes.
 *
 * Numbers are checked against an explicit grammar before strtod/strtol see them: those
 * functions accept leading blanks, hex, "nan", "infinity" and stop at the first bad byte,
 * which is how "0.79x" turns into 0.79. The grammar rejects all of that up front and the
 * library call only does the conversion. */
#include "parse.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"

/* Longest slice of user text quoted in a reason, so the quote cannot crowd out the rest. */
#define QUOTE_MAX 40

static int fail(proto_req *req, int code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

static int fail(proto_req *req, int code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(req->why, sizeof req->why, fmt, ap);
    va_end(ap);
    return code;
}

static int is_blank(char c)
{
    return c == ' ' || c == '\t';
}

static int is_key_char(char c)
{
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
}

static int is_digit(char c)
{
    return c >= '0' && c <= '9';
}

/* Stores one word (NUL-terminated, inside req->buf). The first word is the name. */
static int add_word(proto_req *req, char *w, size_t wlen, int nwords)
{
    if (nwords >= PROTO_MAX_WORDS)
        return fail(req, RH_EINVAL, "too many words (at most %d)", PROTO_MAX_WORDS);
    char *eq = memchr(w, '=', wlen);
    if (nwords == 0) {
        if (eq)
            return fail(req, RH_EINVAL, "line must start with a command name, not '%.*s'",
                        QUOTE_MAX, w);
        req->name = w;
        return 0;
    }
    if (!eq) {
        req->argv[req->argc++] = w;
        return 0;
    }
    size_t klen = (size_t)(eq - w);
    const char *val = eq + 1;
    if (klen == 0) return fail(req, RH_EINVAL, "empty key in '%.*s'", QUOTE_MAX, w);
    if (*val == '\0') return fail(req, RH_EINVAL, "empty value in '%.*s'", QUOTE_MAX, w);
    if (strchr(val, '=')) return fail(req, RH_EINVAL, "more than one '=' in '%.*s'", QUOTE_MAX, w);
    for (size_t i = 0; i < klen; i++)
        if (!is_key_char(w[i]))
            return fail(req, RH_EINVAL, "bad key '%.*s' (keys are [a-z0-9_-]+)",
                        (int)(klen < QUOTE_MAX ? klen : QUOTE_MAX), w);
    *eq = '\0';
    for (int i = 0; i < req->nkv; i++)
        if (strcmp(req->keys[i], w) == 0)
            return fail(req, RH_EINVAL, "duplicate key '%.*s'", QUOTE_MAX, w);
    req->keys[req->nkv] = w;
    req->vals[req->nkv] = val;
    req->nkv++;
    return 0;
}

int proto_parse(const char *line, size_t len, proto_req *req)
{
    req->name = NULL;
    req->argc = 0;
    req->nkv = 0;
    req->why[0] = '\0';
    if (len > PROTO_MAX_LINE)
        return fail(req, RH_ETOOLONG, "line longer than %d bytes", PROTO_MAX_LINE);
    for (size_t i = 0; i < len; i++) {
        unsigned char c = (unsigned char)line[i];
        if ((c < 0x20 || c > 0x7e) && c != '\t')
            return fail(req, RH_ENOTASCII, "byte 0x%02x at offset %zu is not printable ASCII", c,
                        i);
    }
    if (len > 0) memcpy(req->buf, line, len);
    req->buf[len] = '\0';

    int nwords = 0;
    char *p = req->buf, *end = req->buf + len;
    for (;;) {
        while (p < end && is_blank(*p))
            p++;
        if (p == end) break;
        char *w = p;
        while (p < end && !is_blank(*p))
            p++;
        size_t wlen = (size_t)(p - w);
        if (p < end) *p++ = '\0'; /* the blank after the word becomes its terminator */
        int rc = add_word(req, w, wlen, nwords++);
        if (rc < 0) return rc;
    }
    if (nwords == 0) return fail(req, PROTO_EMPTY, "empty line");
    return 0;
}

/* Length of the longest prefix of s that matches the double grammar, or 0. */
static size_t scan_double(const char *s)
{
    size_t i = 0, digits = 0;
    if (s[i] == '+' || s[i] == '-') i++;
    while (is_digit(s[i]))
        i++, digits++;
    if (s[i] == '.') {
        i++;
        while (is_digit(s[i]))
            i++, digits++;
    }
    if (digits == 0) return 0;
    if (s[i] == 'e' || s[i] == 'E') {
        size_t j = i + 1;
        if (s[j] == '+' || s[j] == '-') j++;
        if (!is_digit(s[j])) return 0;
        while (is_digit(s[j]))
            j++;
        i = j;
    }
    return i;
}

/* Whether the mantissa of a grammar-checked literal has a non-zero digit. */
static int mantissa_nonzero(const char *s)
{
    for (; *s && *s != 'e' && *s != 'E'; s++)
        if (*s >= '1' && *s <= '9') return 1;
    return 0;
}

int proto_strict_double(const char *s, double *out)
{
    size_t n = scan_double(s);
    if (n == 0 || s[n] != '\0') return RH_EINVAL;
    errno = 0;
    char *end;
    double v = strtod(s, &end);
    if (end != s + n)
        return RH_EINVAL; /* cannot happen for grammar-checked input and LC_NUMERIC "C" */
    if (isinf(v)) return RH_ERANGE;
    if (v == 0 && errno == ERANGE && mantissa_nonzero(s)) return RH_ERANGE;
    *out = v;
    return 0;
}

int proto_strict_long(const char *s, long *out)
{
    size_t i = 0;
    if (s[i] == '+' || s[i] == '-') i++;
    if (!is_digit(s[i])) return RH_EINVAL;
    while (is_digit(s[i]))
        i++;
    if (s[i] != '\0') return RH_EINVAL;
    errno = 0;
    char *end;
    long v = strtol(s, &end, 10);
    if (errno == ERANGE) return RH_ERANGE;
    if (end != s + i) return RH_EINVAL;
    *out = v;
    return 0;
}

const char *proto_get(const proto_req *req, const char *key)
{
    for (int i = 0; i < req->nkv; i++)
        if (strcmp(req->keys[i], key) == 0) return req->vals[i];
    return NULL;
}

int proto_get_double(const proto_req *req, const char *key, double *out, int *found)
{
    const char *v = proto_get(req, key);
    if (found) *found = v != NULL;
    return v ? proto_strict_double(v, out) : 0;
}

int proto_get_long(const proto_req *req, const char *key, long *out, int *found)
{
    const char *v = proto_get(req, key);
    if (found) *found = v != NULL;
    return v ? proto_strict_long(v, out) : 0;
}

int proto_arg_double(const proto_req *req, int idx, double *out)
{
    if (idx < 0 || idx >= req->argc) return RH_EINVAL;
    return proto_strict_double(req->argv[idx], out);
}

int proto_arg_long(const proto_req *req, int idx, long *out)
{
    if (idx < 0 || idx >= req->argc) return RH_EINVAL;
    return proto_strict_long(req->argv[idx], out);
}

int proto_check_keys(const proto_req *req, const char *const *allowed, char *why, size_t whylen)
{
    for (int i = 0; i < req->nkv; i++) {
        int ok = 0;
        for (const char *const *a = allowed; a && *a; a++)
            if (strcmp(*a, req->keys[i]) == 0) {
                ok = 1;
                break;
            }
        if (!ok) {
            if (why && whylen > 0)
                snprintf(why, whylen, "unknown key '%.*s'", QUOTE_MAX, req->keys[i]);
            return RH_EINVAL;
        }
    }
    return 0;
}
