/* libFuzzer target for the request path: framing, parsing, accessors, and the formatter fed
 * with what came out. It only calls the API within its contract (drains the reader after
 * each feed, keeps lines no longer than the reader promises), so anything it finds is a
 * real bug. Besides memory errors it checks the properties the daemon relies on:
 *   - the reader's buffer stays bounded and lines obey the framing contract;
 *   - a parsed request, written back with single spaces, parses to the same request;
 *   - every number the strict parsers accept formats and parses back bit for bit;
 *   - formatted replies are exactly one line each, printable ASCII, whatever the input;
 *   - a line read as a listener's address is refused or is a loopback address.
 *
 * Input layout: byte 0 picks max_line (below 64: 1 + byte, to reach the overlong path often;
 * otherwise PROTO_MAX_LINE as in the daemon), byte 1 seeds the piece sizes, the rest is the
 * stream. Seeds in tests/fuzz_corpus/ start with two printable bytes such as "A7". */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "addr.h"
#include "error.h"
#include "format.h"
#include "fuzz_require.h"
#include "line.h"
#include "parse.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static proto_req req, req2;
static char rebuilt[2 * PROTO_MAX_LINE + 2];
static char fixed_store[200];

static void check_reply_lines(const proto_out *o)
{
    REQUIRE(o->len == 0 || o->buf[o->len] == '\0');
    for (size_t i = 0; i < o->len; i++) {
        unsigned char c = (unsigned char)o->buf[i];
        REQUIRE(c == '\n' || (c >= 0x20 && c <= 0x7e));
    }
}

static void check_double_roundtrip(double v)
{
    char num[32];
    double back = 0;
    proto_fmt_double(num, sizeof num, v);
    REQUIRE(proto_strict_double(num, &back) == 0);
    REQUIRE(memcmp(&back, &v, sizeof v) == 0);
}

/* A line as a listener's address: one of the four answers, and an accepted address is a
 * loopback one of a family a listener can bind. */
static void exercise_addr(const char *line)
{
    struct sockaddr_storage ss;
    char host[64];
    proto_addr_status st = proto_addr_parse(line, &ss, host, sizeof host);
    REQUIRE(st == PROTO_ADDR_OK || st == PROTO_ADDR_SYNTAX || st == PROTO_ADDR_NOT_IP ||
            st == PROTO_ADDR_NOT_LOOPBACK);
    REQUIRE(strlen(host) < sizeof host);
    if (st == PROTO_ADDR_OK) {
        REQUIRE(ss.ss_family == AF_INET || ss.ss_family == AF_INET6);
        REQUIRE(proto_sockaddr_is_loopback((const struct sockaddr *)&ss, sizeof ss));
    }
}

static void exercise(const char *line, size_t len)
{
    exercise_addr(line);
    int rc = proto_parse(line, len, &req);
    REQUIRE(rc == 0 || rc == PROTO_EMPTY || rc == RH_EINVAL || rc == RH_ENOTASCII ||
            rc == RH_ETOOLONG);
    REQUIRE(strlen(req.why) < sizeof req.why);

    proto_out o;
    proto_out_init(&o);
    /* The daemon quotes the reason and the raw line in its error replies. */
    proto_err(&o, "bad-argument", "%s: %.*s", req.why, (int)len, line);
    check_reply_lines(&o);
    REQUIRE(o.buf[o.len - 1] == '\n' && memchr(o.buf, '\n', o.len) == o.buf + o.len - 1);
    if (rc != 0) {
        REQUIRE(req.why[0] != '\0');
        /* Raw bytes (up to a NUL) as a value: the sanitiser must keep it one word. */
        proto_out_reset(&o);
        proto_ok_begin(&o);
        proto_kv_str(&o, "line", line);
        proto_end(&o);
        check_reply_lines(&o);
        REQUIRE(memchr(o.buf, '\n', o.len) == o.buf + o.len - 1);
        REQUIRE(memchr(o.buf, '\t', o.len) == NULL && strchr(o.buf + 8, ' ') == NULL);
        proto_out_free(&o);
        return;
    }
    REQUIRE(req.name && req.name[0] && !strchr(req.name, '='));
    REQUIRE(req.argc + req.nkv + 1 <= PROTO_MAX_WORDS);

    /* Re-serialise and parse again: the grammar must be a fixed point. */
    size_t n = (size_t)snprintf(rebuilt, sizeof rebuilt, "%s", req.name);
    for (int i = 0; i < req.argc; i++)
        n += (size_t)snprintf(rebuilt + n, sizeof rebuilt - n, " %s", req.argv[i]);
    for (int i = 0; i < req.nkv; i++)
        n += (size_t)snprintf(rebuilt + n, sizeof rebuilt - n, " %s=%s", req.keys[i], req.vals[i]);
    REQUIRE(n <= len);
    REQUIRE(proto_parse(rebuilt, n, &req2) == 0);
    REQUIRE(strcmp(req.name, req2.name) == 0 && req.argc == req2.argc && req.nkv == req2.nkv);
    for (int i = 0; i < req.argc; i++)
        REQUIRE(strcmp(req.argv[i], req2.argv[i]) == 0);
    for (int i = 0; i < req.nkv; i++) {
        REQUIRE(strcmp(req.keys[i], req2.keys[i]) == 0);
        REQUIRE(strcmp(req.vals[i], req2.vals[i]) == 0);
        REQUIRE(proto_get(&req, req.keys[i]) == req.vals[i]);
    }

    /* Accessors on every word, and the reply a handler would build from them. */
    proto_out_reset(&o);
    proto_ok_begin(&o);
    proto_kv_str(&o, "cmd", req.name);
    for (int i = -1; i <= req.argc; i++) {
        double d;
        long l;
        if (proto_arg_double(&req, i, &d) == 0) {
            check_double_roundtrip(d);
            proto_kv_double(&o, "d", d);
        }
        if (proto_arg_long(&req, i, &l) == 0) proto_kv_long(&o, "l", l);
        if (i >= 0 && i < req.argc) proto_kv_str(&o, "arg", req.argv[i]);
    }
    for (int i = 0; i < req.nkv; i++) {
        double d = 0;
        long l = 0;
        int found = 0;
        if (proto_get_double(&req, req.keys[i], &d, &found) == 0) check_double_roundtrip(d);
        REQUIRE(found == 1);
        proto_get_long(&req, req.keys[i], &l, &found);
        REQUIRE(found == 1);
        proto_kv_str(&o, req.keys[i], req.vals[i]);
    }
    static const char *const allowed[] = {"strain", "rate", "phi", NULL};
    char why[64];
    if (proto_check_keys(&req, allowed, why, sizeof why) != 0)
        REQUIRE(strncmp(why, "unknown key '", 13) == 0);
    proto_end(&o);
    check_reply_lines(&o);
    REQUIRE(memchr(o.buf, '\n', o.len) == o.buf + o.len - 1);
    proto_out_free(&o);

    /* A small fixed buffer must overflow cleanly, never past its end. */
    proto_out f;
    proto_out_init_fixed(&f, fixed_store, sizeof fixed_store);
    proto_table_begin(&f, req.argc, req.name);
    proto_end(&f);
    for (int i = 0; i < req.argc; i++) {
        double d;
        if (proto_arg_double(&req, i, &d) == 0) proto_table_row(&f, &d, 1);
    }
    REQUIRE(f.len < sizeof fixed_store && f.buf[f.len] == '\0');
    check_reply_lines(&f);
    proto_out_free(&f);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 2) return 0;
    size_t max_line = data[0] < 64 ? 1u + data[0] : PROTO_MAX_LINE;
    uint32_t seed = data[1] * 2654435761u + 1;
    data += 2;
    size -= 2;

    proto_reader *r = proto_reader_new(max_line);
    if (!r) return 0;
    size_t off = 0, biggest_piece = 0;
    while (off < size) {
        seed = seed * 1103515245u + 12345u;
        size_t piece = 1 + (seed >> 16) % 97;
        if (piece > size - off) piece = size - off;
        if (piece > biggest_piece) biggest_piece = piece;
        REQUIRE(proto_reader_feed(r, (const char *)data + off, piece) == 0);
        off += piece;
        /* Drained after every feed, the buffer holds one piece plus one partial line. */
        REQUIRE(proto_reader_capacity(r) <= 2 * (max_line + 4 + biggest_piece));
        const char *line;
        size_t len;
        int rc;
        while ((rc = proto_reader_next(r, &line, &len)) != 0) {
            if (rc == RH_ETOOLONG) {
                REQUIRE(line == NULL && len == 0);
                continue;
            }
            REQUIRE(rc == 1 && len <= max_line && line[len] == '\0');
            REQUIRE(memchr(line, '\n', len) == NULL);
            exercise(line, len);
        }
        REQUIRE(proto_reader_pending(r) <= max_line + 1);
    }
    proto_reader_free(r);
    return 0;
}
