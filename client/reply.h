/* A reply from rheod, split into its parts. No I/O.
 *
 *   ok key=value ...                      ok = 1, keys/vals
 *   err WORD message                      ok = 0, code = WORD, msg = the rest ("" if none)
 *   ok rows=K cols=a,b,c key=value ...    a table: as ok, plus cols and K row lines
 *   ok lines=K key=value ...              as ok, plus K lines of text (help)
 *
 * The split is tolerant where the daemon's request parser is strict: any number of words,
 * and a word without '=' after `ok` is kept as a positional word. Numbers are not parsed
 * here; rc_reply_double does that strictly (protocol/parse.h) when a caller needs one. */
#ifndef RC_REPLY_H
#define RC_REPLY_H

#include <stddef.h>

typedef struct rc_reply {
    char *line; /* the status line as received (owned, NUL-terminated) */
    size_t len;
    int ok;           /* 1: ok, 0: err */
    const char *code; /* err: the stable error word */
    const char *msg;  /* err: the human message, "" when absent */
    int nkv;          /* ok: key=value words of the status line, in order */
    char **keys, **vals;
    int nargs; /* ok: words without '=' */
    char **args;
    int is_table;   /* rows= and cols= */
    long nrows;     /* lines that follow the status line: rows=K of a table, or lines=K */
    long have_rows; /* of those, read so far (== nrows once complete) */
    int ncols;
    char **cols;
    char **rows;  /* the nrows lines as received, owned */
    char *words_; /* private: split copy of line */
    char *cols_;  /* private: split copy of cols= */
} rc_reply;

void rc_reply_init(rc_reply *r);
void rc_reply_free(rc_reply *r); /* frees and re-initialises: reusable */

/* Splits a status line into r (r is freed first). Returns 0; RC_EPROTO when the line is
 * neither ok nor err, or has a malformed rows=/cols= (why says which); RC_ENOMEM. */
int rc_reply_parse(rc_reply *r, const char *line, size_t len, char *why, size_t whylen);

/* Appends one table row line; RC_ENOMEM. */
int rc_reply_add_row(rc_reply *r, const char *line, size_t len);

/* Value of key in an ok reply, or NULL. */
const char *rc_reply_get(const rc_reply *r, const char *key);
/* Strict double (protocol grammar, plus the reply-only nan/inf/-inf). Returns 0, RC_EPROTO
 * for a value that is not a number; 1 when the key is absent (*out untouched). */
int rc_reply_double(const rc_reply *r, const char *key, double *out);
/* Index of column name, or -1. */
int rc_reply_col(const rc_reply *r, const char *name);

/* Splits s in place at blanks (space, tab) into at most max words; returns the count, or
 * -1 when there are more than max words. */
int rc_split_words(char *s, char **words, int max);

/* Strict number of a reply value: the request grammar plus nan, inf, -inf. 0 or -1. */
int rc_parse_double(const char *s, double *out);

#endif
