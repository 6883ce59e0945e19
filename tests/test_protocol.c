/* Unit tests of protocol/: framing, parsing, strict numbers, reply formatting and the
 * listeners' addresses.
 * Cases and checks as tests/testutil.h runs them. */
#include <arpa/inet.h>
#include <float.h>
#include <math.h>
#include <netinet/in.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "addr.h"
#include "error.h"
#include "format.h"
#include "line.h"
#include "parse.h"
#include "testutil.h"

/* ---- framing ---------------------------------------------------------------------- */

/* Appends every complete line to out[], each followed by '|' (ETOOLONG shows as "<long>"). */
static int drain(proto_reader *r, char *out, size_t outsz)
{
    const char *line;
    size_t len;
    int rc, count = 0;
    while ((rc = proto_reader_next(r, &line, &len)) != 0) {
        size_t used = strlen(out);
        count++;
        if (rc == RH_ETOOLONG)
            snprintf(out + used, outsz - used, "<long>|");
        else
            snprintf(out + used, outsz - used, "%.*s|", (int)len, line);
    }
    return count;
}

static void test_split_byte_by_byte(void)
{
    proto_reader *r = proto_reader_new(64);
    const char *in = "set-phi 0.79\nramp-shear 1e-3 1e-5 strain=2 log\r\nstatus\n";
    char out[256] = "";
    int lines = 0, feed_ok = 1;
    for (const char *p = in; *p; p++) {
        feed_ok &= proto_reader_feed(r, p, 1) == 0;
        lines += drain(r, out, sizeof out);
    }
    CHECK(feed_ok, "byte-by-byte feeds all succeed");
    CHECK(lines == 3, "byte-by-byte feed yields 3 lines");
    CHECK(strcmp(out, "set-phi 0.79|ramp-shear 1e-3 1e-5 strain=2 log|status|") == 0,
          "byte-by-byte lines are whole, LF and CRLF both end a line");
    CHECK(proto_reader_pending(r) == 0, "nothing pending after last LF");
    proto_reader_free(r);
}

static void test_split_all_ways(void)
{
    /* Every split point of a three-line input into two feeds gives the same lines. */
    const char *in = "a b\r\nc=1 d\n\nlast\r\n";
    size_t n = strlen(in);
    int all_ok = 1;
    for (size_t cut = 0; cut <= n; cut++) {
        proto_reader *r = proto_reader_new(16);
        char out[128] = "";
        proto_reader_feed(r, in, cut);
        drain(r, out, sizeof out);
        proto_reader_feed(r, in + cut, n - cut);
        drain(r, out, sizeof out);
        if (strcmp(out, "a b|c=1 d||last|") != 0) all_ok = 0;
        proto_reader_free(r);
    }
    CHECK(all_ok, "every two-feed split gives the same lines (empty line kept)");
}

static void test_crlf(void)
{
    proto_reader *r = proto_reader_new(16);
    const char *line;
    size_t len;
    proto_reader_feed(r, "abc\r", 4);
    CHECK(proto_reader_next(r, &line, &len) == 0, "CR alone does not end a line");
    proto_reader_feed(r, "\nx\r\r\n", 5);
    CHECK(proto_reader_next(r, &line, &len) == 1 && len == 3 && memcmp(line, "abc", 3) == 0,
          "CR split from its LF is still dropped");
    CHECK(line[len] == '\0', "returned line is NUL-terminated");
    CHECK(proto_reader_next(r, &line, &len) == 1 && len == 2 && memcmp(line, "x\r", 2) == 0,
          "only one trailing CR is dropped");
    proto_reader_free(r);
}

static void test_overlong(void)
{
    enum { MAX = 32 };
    proto_reader *r = proto_reader_new(MAX);
    char exact[MAX + 2];
    memset(exact, 'e', MAX);
    exact[MAX] = '\r';
    exact[MAX + 1] = '\n';
    proto_reader_feed(r, exact, sizeof exact);
    const char *line;
    size_t len;
    CHECK(proto_reader_next(r, &line, &len) == 1 && len == MAX,
          "line of exactly max_line bytes plus CRLF is accepted");

    char over[MAX + 1];
    memset(over, 'o', sizeof over);
    proto_reader_feed(r, over, sizeof over);
    proto_reader_feed(r, "\nnext\n", 6);
    CHECK(proto_reader_next(r, &line, &len) == RH_ETOOLONG && line == NULL,
          "max_line+1 bytes then LF -> ETOOLONG");
    CHECK(proto_reader_next(r, &line, &len) == 1 && len == 4 && memcmp(line, "next", 4) == 0,
          "line after the overlong one comes out");

    /* Overlong line fed in pieces: reported once, as soon as it is known, then discarded. */
    char out[256] = "";
    proto_reader_feed(r, "before\n", 7);
    int rcs = 0, longs = 0;
    for (int i = 0; i < 100; i++) {
        proto_reader_feed(r, "xxxxxxxxxx", 10);
        const char *l2;
        size_t n2;
        int rc;
        while ((rc = proto_reader_next(r, &l2, &n2)) != 0) {
            rcs++;
            longs += rc == RH_ETOOLONG;
        }
        if (i == 3) CHECK(longs == 1, "ETOOLONG reported before the LF arrives");
    }
    CHECK(rcs == 2 && longs == 1, "overlong line answered exactly once");
    proto_reader_feed(r, "tail-of-long\r\nafter 1\n", 22);
    drain(r, out, sizeof out);
    CHECK(strcmp(out, "after 1|") == 0, "bytes up to the LF are discarded, next line works");
    proto_reader_free(r);
}

static void test_bounded_memory(void)
{
    enum { MAX = 4096 };
    proto_reader *r = proto_reader_new(MAX);
    size_t chunk = 65536, total = 10u << 20;
    char *junk = malloc(chunk);
    memset(junk, 'z', chunk);
    size_t maxcap = 0;
    int longs = 0, others = 0;
    for (size_t fed = 0; fed < total; fed += chunk) {
        proto_reader_feed(r, junk, chunk);
        const char *line;
        size_t len;
        int rc;
        while ((rc = proto_reader_next(r, &line, &len)) != 0)
            rc == RH_ETOOLONG ? longs++ : others++;
        if (proto_reader_capacity(r) > maxcap) maxcap = proto_reader_capacity(r);
    }
    CHECK(maxcap <= MAX + 64, "10 MB without LF in 64 KB feeds: buffer stays <= max_line+64");
    CHECK(longs == 1 && others == 0, "10 MB without LF: one ETOOLONG, no lines");
    CHECK(proto_reader_pending(r) == 0, "discarded bytes are not pending");
    proto_reader_free(r);

    r = proto_reader_new(MAX);
    char *big = malloc(total);
    memset(big, 'q', total);
    proto_reader_feed(r, big, total);
    CHECK(proto_reader_capacity(r) <= MAX + 64, "10 MB in one feed: buffer stays bounded");
    proto_reader_feed(r, "\nok\n", 4);
    char out[64] = "";
    drain(r, out, sizeof out);
    CHECK(strcmp(out, "<long>|ok|") == 0, "after 10 MB of junk the next line works");

    /* A burst of complete lines may grow the buffer, but it shrinks again once taken. */
    for (size_t i = 0; i < total; i += 8)
        memcpy(big + i, "status\r\n", 8);
    proto_reader_feed(r, big, total);
    int nlines = 0;
    const char *line;
    size_t len;
    while (proto_reader_next(r, &line, &len) == 1)
        nlines++;
    proto_reader_feed(r, "", 0);
    CHECK(nlines == (int)(total / 8) && proto_reader_capacity(r) <= MAX + 64,
          "1.3M pipelined lines all come out; buffer shrinks back afterwards");
    free(big);
    free(junk);
    proto_reader_free(r);
}

static void test_reader_new_limits(void)
{
    CHECK(proto_reader_new(0) == NULL, "proto_reader_new(0) is refused");
    proto_reader *r = proto_reader_new(1);
    const char *line;
    size_t len;
    proto_reader_feed(r, "a\nab\nb\n", 7);
    int a = proto_reader_next(r, &line, &len);
    int b = proto_reader_next(r, &line, &len);
    int c = proto_reader_next(r, &line, &len);
    CHECK(a == 1 && b == RH_ETOOLONG && c == 1 && len == 1 && line[0] == 'b',
          "max_line=1: 'a' ok, 'ab' too long, 'b' ok");
    proto_reader_free(r);
}

static void test_nul_in_line(void)
{
    proto_reader *r = proto_reader_new(16);
    proto_reader_feed(r, "a\0b\n", 4);
    const char *line;
    size_t len;
    CHECK(proto_reader_next(r, &line, &len) == 1 && len == 3,
          "reader passes NUL bytes through (length is authoritative)");
    proto_req req;
    CHECK(proto_parse(line, len, &req) == RH_ENOTASCII, "parser rejects the NUL byte");
    proto_reader_free(r);
}

/* ---- parsing ---------------------------------------------------------------------- */

static int parse_str(const char *s, proto_req *req)
{
    return proto_parse(s, strlen(s), req);
}

static void test_parse_basic(void)
{
    static proto_req req;
    int rc = parse_str("  ramp-shear\t1e-3   1e-5 strain=2 log  ", &req);
    CHECK(rc == 0 && strcmp(req.name, "ramp-shear") == 0 && req.why[0] == '\0',
          "name is the first word, blanks and tabs ignored");
    CHECK(req.argc == 3 && strcmp(req.argv[0], "1e-3") == 0 && strcmp(req.argv[1], "1e-5") == 0 &&
              strcmp(req.argv[2], "log") == 0,
          "positional args keep their order around key=value");
    CHECK(req.nkv == 1 && strcmp(req.keys[0], "strain") == 0 && strcmp(req.vals[0], "2") == 0,
          "key=value pair split at '='");
    double d = 0;
    long l = 0;
    int found = -1;
    CHECK(proto_get_double(&req, "strain", &d, &found) == 0 && found == 1 && d == 2.0,
          "proto_get_double finds strain=2");
    CHECK(proto_get_long(&req, "strain", &l, &found) == 0 && found == 1 && l == 2,
          "proto_get_long finds strain=2");
    d = 7.5;
    CHECK(proto_get_double(&req, "missing", &d, &found) == 0 && found == 0 && d == 7.5,
          "absent key: found=0, default untouched");
    CHECK(proto_arg_double(&req, 0, &d) == 0 && d == 1e-3, "proto_arg_double(0) = 1e-3");
    CHECK(proto_arg_double(&req, 2, &d) == RH_EINVAL, "proto_arg_double on 'log' is EINVAL");
    CHECK(proto_arg_double(&req, 3, &d) == RH_EINVAL && proto_arg_long(&req, -1, &l) == RH_EINVAL,
          "out-of-range arg index is EINVAL");
    CHECK(proto_get(&req, "strain") != NULL && proto_get(&req, "log") == NULL,
          "proto_get returns the raw value or NULL");

    CHECK(parse_str("status", &req) == 0 && req.argc == 0 && req.nkv == 0, "bare command parses");
    CHECK(parse_str("", &req) == PROTO_EMPTY && parse_str(" \t \t", &req) == PROTO_EMPTY,
          "empty and blank lines give PROTO_EMPTY");
    CHECK(proto_parse(NULL, 0, &req) == PROTO_EMPTY, "NULL/0 line gives PROTO_EMPTY");
}

static void test_parse_kv_edges(void)
{
    static proto_req req;
    const char *bad[] = {"set =5",  "set a=",    "set a==b", "set a=b=c",
                         "set A=1", "set a.b=1", "set =",    "x=1 set"};
    int all = 1;
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        int rc = parse_str(bad[i], &req);
        if (rc != RH_EINVAL || req.why[0] == '\0') {
            printf("     unexpected rc=%d for '%s'\n", rc, bad[i]);
            all = 0;
        }
    }
    CHECK(all, "malformed pairs rejected with a reason: =5 a= a==b a=b=c A=1 a.b=1 = x=1-first");
    CHECK(parse_str("set k_9-x=-0.5", &req) == 0 && strcmp(req.keys[0], "k_9-x") == 0 &&
              strcmp(req.vals[0], "-0.5") == 0,
          "key grammar [a-z0-9_-]+ accepted");
    CHECK(parse_str("set a=1 b=2 a=3", &req) == RH_EINVAL && strstr(req.why, "duplicate") &&
              strstr(req.why, "'a'"),
          "duplicate key rejected, reason names it");
    CHECK(parse_str("set a=1 b=2 ab=3", &req) == 0 && req.nkv == 3,
          "keys that share a prefix are not duplicates");
    CHECK(parse_str("set-phi 0.79 phi=0.79", &req) == 0 && req.argc == 1 && req.nkv == 1,
          "the same text can be an arg and a value");
}

static void test_parse_limits(void)
{
    static proto_req req;
    char line[PROTO_MAX_LINE + 2];
    size_t n = 0;
    n += (size_t)sprintf(line, "cmd");
    for (int i = 1; i < PROTO_MAX_WORDS; i++)
        n += (size_t)sprintf(line + n, " %d", i);
    CHECK(proto_parse(line, n, &req) == 0 && req.argc == PROTO_MAX_WORDS - 1,
          "PROTO_MAX_WORDS words accepted");
    n += (size_t)sprintf(line + n, " x");
    CHECK(proto_parse(line, n, &req) == RH_EINVAL && strstr(req.why, "too many"),
          "one word more is rejected");

    memset(line, 'a', sizeof line);
    CHECK(proto_parse(line, PROTO_MAX_LINE, &req) == 0 && strlen(req.name) == PROTO_MAX_LINE,
          "a PROTO_MAX_LINE-byte word fits");
    CHECK(proto_parse(line, PROTO_MAX_LINE + 1, &req) == RH_ETOOLONG,
          "PROTO_MAX_LINE+1 bytes -> ETOOLONG");
}

static void test_parse_ascii(void)
{
    static proto_req req;
    CHECK(proto_parse("set\0x", 5, &req) == RH_ENOTASCII && strstr(req.why, "0x00"),
          "NUL byte rejected, reason gives the byte");
    CHECK(parse_str("set phi=0.79\xc2\xb5", &req) == RH_ENOTASCII, "UTF-8 rejected");
    CHECK(parse_str("set\x7f", &req) == RH_ENOTASCII, "DEL rejected");
    CHECK(parse_str("set\r", &req) == RH_ENOTASCII, "stray CR rejected");
    CHECK(parse_str("set\x1b[2J", &req) == RH_ENOTASCII, "escape sequence rejected");
    CHECK(parse_str("set\ta=~!@#$%^&*()", &req) == 0, "tab and punctuation accepted");
}

static void test_check_keys(void)
{
    static proto_req req;
    static const char *const allowed[] = {"strain", "rate", NULL};
    char why[64];
    parse_str("ramp strain=1 rate=2", &req);
    CHECK(proto_check_keys(&req, allowed, why, sizeof why) == 0, "allowed keys pass");
    parse_str("ramp strain=1 bogus=2", &req);
    CHECK(proto_check_keys(&req, allowed, why, sizeof why) == RH_EINVAL &&
              strcmp(why, "unknown key 'bogus'") == 0,
          "unknown key is named");
    CHECK(proto_check_keys(&req, NULL, NULL, 0) == RH_EINVAL, "NULL list allows no keys");
    parse_str("status", &req);
    CHECK(proto_check_keys(&req, NULL, why, sizeof why) == 0, "no keys, NULL list: ok");
}

/* ---- strict numbers --------------------------------------------------------------- */

static void test_strict_double(void)
{
    static const struct {
        const char *s;
        double v;
    } good[] = {{"1e-7", 1e-7},        {"-0.5", -0.5},     {".5", 0.5},
                {"5.", 5.0},           {"+3", 3.0},        {"0", 0.0},
                {"1E+3", 1000.0},      {"2.5e-3", 2.5e-3}, {"0e999", 0.0},
                {"4.9e-324", 4.9e-324}};
    int all = 1;
    for (size_t i = 0; i < sizeof good / sizeof *good; i++) {
        double v = -1;
        if (proto_strict_double(good[i].s, &v) != 0 || v != good[i].v) {
            printf("     '%s' not accepted as %g\n", good[i].s, good[i].v);
            all = 0;
        }
    }
    CHECK(all, "strict double accepts 1e-7 -0.5 .5 5. +3 0 1E+3 2.5e-3 0e999 4.9e-324");

    static const char *bad[] = {"0.79x", "",         " 1",    "1 ",   "nan", "NaN", "inf",
                                "-inf",  "infinity", "0x1p3", "0x10", ".",   "-",   "e5",
                                "1e",    "1e+",      "1..2",  "1,5",  "--1", "+-1", "1e5.5"};
    all = 1;
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        double v = 42;
        if (proto_strict_double(bad[i], &v) != RH_EINVAL || v != 42) {
            printf("     '%s' not rejected\n", bad[i]);
            all = 0;
        }
    }
    CHECK(all, "strict double rejects 0.79x, empty, blanks, nan, inf, hex, lone signs...");
    double v = 42;
    CHECK(proto_strict_double("1e309", &v) == RH_ERANGE &&
              proto_strict_double("-1e999", &v) == RH_ERANGE && v == 42,
          "overflow to inf is ERANGE");
    CHECK(proto_strict_double("1e-400", &v) == RH_ERANGE, "non-zero underflowing to 0 is ERANGE");
    CHECK(proto_strict_double("-0", &v) == 0 && v == 0 && signbit(v), "-0 keeps its sign");
}

static void test_strict_long(void)
{
    long v = 0;
    CHECK(proto_strict_long("42", &v) == 0 && v == 42, "strict long 42");
    CHECK(proto_strict_long("-17", &v) == 0 && v == -17, "strict long -17");
    CHECK(proto_strict_long("007", &v) == 0 && v == 7, "leading zeros are decimal, not octal");
    CHECK(proto_strict_long("9223372036854775807", &v) == 0 && v == 9223372036854775807L,
          "LONG_MAX accepted");
    v = 5;
    static const char *bad[] = {"", "1x", " 1", "1 ", "1.0", "1e3", "0x10", "-", "+", "--1"};
    int all = 1;
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++)
        if (proto_strict_long(bad[i], &v) != RH_EINVAL || v != 5)
            all = 0, printf("     '%s' not rejected\n", bad[i]);
    CHECK(all, "strict long rejects trailing junk, blanks, decimals, hex, lone signs");
    CHECK(proto_strict_long("9223372036854775808", &v) == RH_ERANGE &&
              proto_strict_long("-99999999999999999999", &v) == RH_ERANGE && v == 5,
          "long overflow is ERANGE");
}

/* ---- formatting ------------------------------------------------------------------- */

static uint64_t bits(double d)
{
    uint64_t u;
    memcpy(&u, &d, sizeof u);
    return u;
}

static void test_roundtrip(void)
{
    const double vals[] = {0.1,      1.0 / 3.0, 2e-7,      DBL_MIN, -0.0,       DBL_MAX,
                           4.9e-324, 0.79,      -1.0 / 7., 1e300,   123456789.0};
    int all = 1;
    for (size_t i = 0; i < sizeof vals / sizeof *vals; i++) {
        proto_out o;
        proto_out_init(&o);
        proto_ok_begin(&o);
        proto_kv_double(&o, "v", vals[i]);
        proto_end(&o);
        /* "ok v=<num>\n" */
        char *end;
        double back = strtod(o.buf + 5, &end);
        double strict = 1;
        int rc;
        *strchr(o.buf, '\n') = '\0';
        rc = proto_strict_double(o.buf + 5, &strict);
        if (*end != '\0' || bits(back) != bits(vals[i]) || rc != 0 ||
            bits(strict) != bits(vals[i])) {
            printf("     %.17g came back as %.17g via '%s'\n", vals[i], back, o.buf);
            all = 0;
        }
        proto_out_free(&o);
    }
    CHECK(all, "%%.17g round-trips bit for bit: 0.1 1/3 2e-7 DBL_MIN -0.0 DBL_MAX denormal ...");

    proto_out o;
    proto_out_init(&o);
    proto_ok_begin(&o);
    proto_kv_double(&o, "a", NAN);
    proto_kv_double(&o, "b", -NAN);
    proto_kv_double(&o, "c", INFINITY);
    proto_kv_double(&o, "d", -INFINITY);
    proto_kv_double(&o, "z", -0.0);
    proto_end(&o);
    CHECK(strcmp(o.buf, "ok a=nan b=nan c=inf d=-inf z=-0\n") == 0, "nan/inf spelled one way");
    proto_out_free(&o);
}

static void test_format_replies(void)
{
    proto_out o;
    proto_out_init(&o);
    proto_ok_begin(&o);
    proto_kv_double(&o, "phi", 0.5);
    proto_kv_long(&o, "n", -12);
    proto_kv_str(&o, "state", "running");
    proto_end(&o);
    CHECK(strcmp(o.buf, "ok phi=0.5 n=-12 state=running\n") == 0, "ok line with kv pairs");

    proto_out_reset(&o);
    proto_kv_str(&o, "s", "two words\r\nerr x=y");
    proto_kv_str(&o, "e", "");
    proto_kv_str(&o, "k ey", "v");
    CHECK(strcmp(o.buf, " s=two?words?\?err?x?y e=? k?ey=v") == 0,
          "kv_str sanitises value and key into single words, empty becomes '?'");

    proto_out_reset(&o);
    proto_data_begin(&o, "stress");
    proto_kv_double(&o, "t", 1.5);
    proto_end(&o);
    proto_event_begin(&o, "finished");
    proto_end(&o);
    CHECK(strcmp(o.buf, "data stress t=1.5\nevent finished\n") == 0, "data and event lines");

    proto_out_reset(&o);
    const double row1[] = {0.1, 2.0, -3e-9};
    const double row2[] = {NAN, 0.0, 1e22};
    proto_table_begin(&o, 2, "x,c,err");
    proto_kv_long(&o, "bins", 40);
    proto_end(&o);
    proto_table_row(&o, row1, 3);
    proto_table_row(&o, row2, 3);
    CHECK(strcmp(o.buf, "ok rows=2 cols=x,c,err bins=40\n"
                        "0.10000000000000001 2 -3e-09\n"
                        "nan 0 1e+22\n") == 0,
          "table header with extra kv, rows of %%.17g");
    proto_out_reset(&o);
    proto_table_begin(&o, 0, "a");
    proto_end(&o);
    proto_table_row(&o, row1, 0);
    CHECK(strcmp(o.buf, "ok rows=0 cols=a\n\n") == 0, "empty table and empty row");
    proto_out_free(&o);
}

static void test_format_err(void)
{
    proto_out o;
    proto_out_init(&o);
    proto_err(&o, rh_err_word(RH_ERANGE), "phi=%s must be in (0, 0.74]", "0.9");
    CHECK(strcmp(o.buf, "err out-of-range phi=0.9 must be in (0, 0.74]\n") == 0,
          "err WORD message");
    proto_out_reset(&o);
    proto_err(&o, "bad-argument", "got '%s'", "x\r\nok injected\n\x01\xff");
    CHECK(strcmp(o.buf, "err bad-argument got 'x?\?ok injected?\?\?'\n") == 0,
          "CR, LF and non-printable bytes in the message become '?'");
    proto_out_reset(&o);
    proto_err(&o, "bad argument\n", "%c%c", 'a', 0);
    CHECK(strcmp(o.buf, "err bad?argument? a?\n") == 0, "word sanitised; NUL in message mapped");

    proto_out_reset(&o);
    char big[2000];
    memset(big, 'A', sizeof big - 1);
    big[sizeof big - 1] = '\0';
    proto_err(&o, "bad-argument", "%s", big);
    CHECK(o.len == strlen("err bad-argument ") + PROTO_ERR_MSG_MAX + 1 &&
              o.buf[o.len - 1] == '\n' && strchr(o.buf, '\n') == o.buf + o.len - 1,
          "message capped at PROTO_ERR_MSG_MAX, still one line");
    proto_out_reset(&o);
    proto_err(&o, "busy", NULL);
    CHECK(strcmp(o.buf, "err busy\n") == 0, "err without message");
    proto_out_free(&o);
}

static void test_format_overflow(void)
{
    char store[16];
    proto_out o;
    proto_out_init_fixed(&o, store, sizeof store);
    CHECK(proto_ok_begin(&o) == 0 && proto_kv_long(&o, "n", 12345) == 0 &&
              strcmp(store, "ok n=12345") == 0,
          "fixed buffer holds what fits");
    CHECK(proto_kv_double(&o, "x", 0.1) == RH_ENOMEM && o.overflow &&
              strcmp(store, "ok n=12345") == 0,
          "a write that does not fit is dropped whole and sets overflow");
    CHECK(proto_end(&o) == RH_ENOMEM && o.len == 10, "overflow is sticky");
    proto_out_reset(&o);
    CHECK(proto_ok_begin(&o) == 0 && proto_end(&o) == 0 && strcmp(store, "ok\n") == 0,
          "reset clears overflow");
    proto_out_free(&o); /* must not free caller storage */

    proto_out g;
    proto_out_init(&g);
    proto_ok_begin(&g);
    for (int i = 0; i < 10000; i++)
        proto_kv_long(&g, "k", i);
    proto_end(&g);
    CHECK(!g.overflow && g.len > 60000 && g.buf[g.len - 1] == '\n' && g.buf[g.len] == '\0',
          "growable buffer grows");
    proto_out_free(&g);
}

/* proto_text_line: free text made printable, one line; fixed storage never grows. */
static void test_format_text_line(void)
{
    proto_out g;
    proto_out_init(&g);
    CHECK(proto_text_line(&g, "# help\t\x01x") == 0 && strcmp(g.buf, "# help??x\n") == 0,
          "text line: bytes outside 0x20..0x7e become '?', one newline");
    char big[3000];
    memset(big, 'a', sizeof big - 1);
    big[sizeof big - 1] = '\0';
    CHECK(proto_text_line(&g, big) == 0 && g.len == 10 + 3000 && g.buf[g.len - 1] == '\n' &&
              g.buf[g.len] == '\0',
          "text line: growable storage grows");
    proto_out_free(&g);
    char store[8];
    proto_out o;
    proto_out_init_fixed(&o, store, sizeof store);
    CHECK(proto_text_line(&o, "# 1234") == 0 && strcmp(store, "# 1234\n") == 0,
          "text line: fills fixed storage exactly");
    CHECK(proto_text_line(&o, "x") == RH_ENOMEM && o.overflow && o.len == 7,
          "text line: fixed storage does not grow, overflow is sticky");
}

/* The reader and parser together: a formatted reply line parses back to the same pairs. */
static void test_format_parse_agree(void)
{
    proto_out o;
    proto_out_init(&o);
    proto_ok_begin(&o);
    proto_kv_double(&o, "phi", 1.0 / 3.0);
    proto_kv_str(&o, "mode", "strain=rate");
    proto_end(&o);
    proto_reader *r = proto_reader_new(PROTO_MAX_LINE);
    proto_reader_feed(r, o.buf, o.len);
    const char *line;
    size_t len;
    static proto_req req;
    double phi = 0;
    int ok = proto_reader_next(r, &line, &len) == 1 && proto_parse(line, len, &req) == 0 &&
             proto_get_double(&req, "phi", &phi, NULL) == 0 && phi == 1.0 / 3.0 &&
             strcmp(proto_get(&req, "mode"), "strain?rate") == 0;
    CHECK(ok, "formatted reply reads back through reader and parser");
    proto_reader_free(r);
    proto_out_free(&o);
}

/* ---- the listeners' address --------------------------------------------------------- */

static void test_addr_accepts_loopback(void)
{
    struct sockaddr_storage ss;
    char host[64];
    const struct sockaddr_in *a4 = (const struct sockaddr_in *)&ss;
    const struct sockaddr_in6 *a6 = (const struct sockaddr_in6 *)&ss;
    CHECK(proto_addr_parse("127.0.0.1:7100", &ss, host, sizeof host) == PROTO_ADDR_OK &&
              a4->sin_family == AF_INET && ntohs(a4->sin_port) == 7100 &&
              ntohl(a4->sin_addr.s_addr) == 0x7f000001u && strcmp(host, "127.0.0.1") == 0,
          "127.0.0.1:7100: AF_INET, port 7100 in network order");
    CHECK(proto_addr_parse("127.8.9.10:0", &ss, host, sizeof host) == PROTO_ADDR_OK &&
              ntohs(a4->sin_port) == 0 && ntohl(a4->sin_addr.s_addr) == 0x7f08090au,
          "all of 127.0.0.0/8, port 0 (any free one)");
    CHECK(proto_addr_parse("localhost:65535", &ss, host, sizeof host) == PROTO_ADDR_OK &&
              a4->sin_family == AF_INET && ntohl(a4->sin_addr.s_addr) == 0x7f000001u &&
              ntohs(a4->sin_port) == 65535 && strcmp(host, "localhost") == 0,
          "localhost is 127.0.0.1; port 65535");
    CHECK(proto_addr_parse("[::1]:7180", &ss, host, sizeof host) == PROTO_ADDR_OK &&
              a6->sin6_family == AF_INET6 && ntohs(a6->sin6_port) == 7180 &&
              IN6_IS_ADDR_LOOPBACK(&a6->sin6_addr) && strcmp(host, "::1") == 0,
          "[::1]:7180: AF_INET6, host without brackets");
    CHECK(proto_addr_parse("127.0.0.1:007", &ss, NULL, 0) == PROTO_ADDR_OK &&
              ntohs(a4->sin_port) == 7,
          "a port with leading zeros is decimal; host may be NULL");
}

static void test_addr_refuses(void)
{
    struct sockaddr_storage ss;
    char host[64];
    static const struct {
        const char *spec;
        proto_addr_status want;
    } cases[] = {
        {"0.0.0.0:7100", PROTO_ADDR_NOT_LOOPBACK},
        {"8.8.8.8:53", PROTO_ADDR_NOT_LOOPBACK},
        {"128.0.0.1:1", PROTO_ADDR_NOT_LOOPBACK},
        {"[::]:0", PROTO_ADDR_NOT_LOOPBACK},
        {"[2001:db8::1]:1", PROTO_ADDR_NOT_LOOPBACK},
        {"[::ffff:8.8.8.8]:1", PROTO_ADDR_NOT_LOOPBACK},
        {"example.org:80", PROTO_ADDR_NOT_IP},
        {":80", PROTO_ADDR_NOT_IP},
        {"[127.0.0.1]:80", PROTO_ADDR_NOT_IP},
        {"::1:80", PROTO_ADDR_NOT_IP},
        {"127.0.0.1", PROTO_ADDR_SYNTAX},
        {"127.0.0.1:", PROTO_ADDR_SYNTAX},
        {"127.0.0.1:65536", PROTO_ADDR_SYNTAX},
        {"127.0.0.1:-1", PROTO_ADDR_SYNTAX},
        {"127.0.0.1:+1", PROTO_ADDR_SYNTAX},
        {"127.0.0.1: 1", PROTO_ADDR_SYNTAX},
        {"127.0.0.1:1 ", PROTO_ADDR_SYNTAX},
        {"127.0.0.1:0x10", PROTO_ADDR_SYNTAX},
        {"127.0.0.1:99999999999999999999", PROTO_ADDR_SYNTAX},
        {"[::1]7100", PROTO_ADDR_SYNTAX},
        {"[::1:7100", PROTO_ADDR_SYNTAX},
        {"", PROTO_ADDR_SYNTAX},
        {"1111111111111111111111111111111111111111111111111111111111111111111.1:1",
         PROTO_ADDR_SYNTAX},
    };
    int all = 1;
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        proto_addr_status got = proto_addr_parse(cases[i].spec, &ss, host, sizeof host);
        if (got != cases[i].want)
            all = 0, printf("     '%s': %d, want %d\n", cases[i].spec, got, cases[i].want);
    }
    CHECK(all, "non-loopback, non-IP and malformed addresses each refused with their reason");
    proto_addr_parse("example.org:80", &ss, host, 8);
    CHECK(strcmp(host, "example") == 0, "the host for the message is cut to its buffer");
}

static void test_addr_is_loopback(void)
{
    CHECK(proto_addr_is_loopback("localhost") && proto_addr_is_loopback("127.0.0.1") &&
              proto_addr_is_loopback("127.255.255.255") && proto_addr_is_loopback("::1"),
          "localhost, 127/8 and ::1 are loopback");
    CHECK(!proto_addr_is_loopback("0.0.0.0") && !proto_addr_is_loopback("128.0.0.1") &&
              !proto_addr_is_loopback("::") && !proto_addr_is_loopback("[::1]") &&
              !proto_addr_is_loopback("localhost.evil.example") && !proto_addr_is_loopback(""),
          "others (a rebinding name among them) are not");
    struct sockaddr_in a4 = {.sin_family = AF_INET};
    a4.sin_addr.s_addr = htonl(0x7f000001u);
    CHECK(proto_sockaddr_is_loopback((const struct sockaddr *)&a4, sizeof a4) &&
              !proto_sockaddr_is_loopback((const struct sockaddr *)&a4, sizeof a4 - 1),
          "a peer at 127.0.0.1 is loopback, a truncated address is not");
    a4.sin_addr.s_addr = htonl(0x0a000001u);
    CHECK(!proto_sockaddr_is_loopback((const struct sockaddr *)&a4, sizeof a4),
          "a peer at 10.0.0.1 is not");
}

static const tu_case cases[] = {TU_CASE(test_split_byte_by_byte),
                                TU_CASE(test_split_all_ways),
                                TU_CASE(test_crlf),
                                TU_CASE(test_overlong),
                                TU_CASE(test_bounded_memory),
                                TU_CASE(test_reader_new_limits),
                                TU_CASE(test_nul_in_line),
                                TU_CASE(test_parse_basic),
                                TU_CASE(test_parse_kv_edges),
                                TU_CASE(test_parse_limits),
                                TU_CASE(test_parse_ascii),
                                TU_CASE(test_check_keys),
                                TU_CASE(test_strict_double),
                                TU_CASE(test_strict_long),
                                TU_CASE(test_roundtrip),
                                TU_CASE(test_format_replies),
                                TU_CASE(test_format_err),
                                TU_CASE(test_format_overflow),
                                TU_CASE(test_format_text_line),
                                TU_CASE(test_format_parse_agree),
                                TU_CASE(test_addr_accepts_loopback),
                                TU_CASE(test_addr_refuses),
                                TU_CASE(test_addr_is_loopback),
                                {0}};

int main(int argc, char **argv)
{
    return tu_main(argc, argv, cases);
}
