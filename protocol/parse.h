/* Parsing one request line into words. Pure: no I/O, no allocation; the request owns a copy
 * of the line, so it does not depend on the reader's buffer staying put.
 *
 *   line  := blank* word (blank+ word)* blank*       blank := ' ' | '\t'
 *   word  := key '=' value | arg                     (the first word is the command name)
 *   key   := [a-z0-9_-]+     value := [^ \t=]+       arg := [^ \t=]+
 *
 * Every byte must be printable ASCII (0x20..0x7e) or a tab. docs/protocol-syntax.md has the
 * full rules, numbers included. */
#ifndef PROTO_PARSE_H
#define PROTO_PARSE_H

#include <stddef.h>

#define PROTO_MAX_LINE  4096 /* bytes, not counting CR/LF */
#define PROTO_MAX_WORDS 32   /* command name included */
#define PROTO_WHY_LEN   128
#define PROTO_EMPTY     1 /* proto_parse result for a blank line: not an error, ignore it */

typedef struct proto_req {
    const char *name; /* the command, never NULL after a successful parse */
    int argc;         /* positional words after the name, in order */
    const char *argv[PROTO_MAX_WORDS];
    int nkv; /* key=value words, in order; keys are unique */
    const char *keys[PROTO_MAX_WORDS];
    const char *vals[PROTO_MAX_WORDS];
    char why[PROTO_WHY_LEN]; /* reason for the last failure, "" on success */
    char buf[PROTO_MAX_LINE + 1];
} proto_req;

/* Splits line[0..len) into req. Returns 0; PROTO_EMPTY for a line with no words;
 * RH_ETOOLONG when len > PROTO_MAX_LINE; RH_ENOTASCII for a byte outside 0x20..0x7e other
 * than tab (NUL included); RH_EINVAL for more than PROTO_MAX_WORDS words, a line that starts
 * with key=value, a malformed pair ("=5", "a=", "a==b", "A=1") or a repeated key.
 * On any non-zero result req->why says what was wrong (printable ASCII, safe to echo) and
 * the other fields are unspecified. */
int proto_parse(const char *line, size_t len, proto_req *req);

/* Strict numbers: the whole string must be the number, nothing else.
 *   double := [+-]? (digit+ ('.' digit*)? | '.' digit+) ([eE] [+-]? digit+)?
 *   long   := [+-]? digit+                      (decimal; leading zeros are not octal)
 * No blanks, no hex, no nan/inf. Return 0, RH_EINVAL for anything else, RH_ERANGE when the
 * value overflows (or, for doubles, when a non-zero literal underflows to zero; subnormal
 * results are accepted). *out is written only on success. Decimal point is '.': the
 * process must keep LC_NUMERIC at "C" (the default unless someone calls setlocale). */
int proto_strict_double(const char *s, double *out);
int proto_strict_long(const char *s, long *out);

/* Value of key, or NULL when the request does not have it. */
const char *proto_get(const proto_req *req, const char *key);

/* Optional typed keys. Absent: returns 0, *found = 0 and *out untouched (so set the default
 * first). Present: returns what proto_strict_* returns, *found = 1. found may be NULL.
 * On failure, name the value in the reply with proto_get(req, key). */
int proto_get_double(const proto_req *req, const char *key, double *out, int *found);
int proto_get_long(const proto_req *req, const char *key, long *out, int *found);

/* Positional argument idx (0 = first after the name). RH_EINVAL when idx is out of range. */
int proto_arg_double(const proto_req *req, int idx, double *out);
int proto_arg_long(const proto_req *req, int idx, long *out);

/* Checks every key of req against the NULL-terminated list allowed (NULL: no keys allowed).
 * Returns 0, or RH_EINVAL and writes "unknown key 'k'" to why (if why is not NULL). */
int proto_check_keys(const proto_req *req, const char *const *allowed, char *why, size_t whylen);

#endif
