/* Splitting replies into words. See reply.h for the shapes. */
#include "reply.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "conn.h"
#include "error.h"
#include "parse.h"

/* A table bigger than this is refused rather than allocated: a corrupt rows= must not make
 * the client eat the machine. */
#define RC_MAX_ROWS 100000000L

static int is_blank(char c)
{
    return c == ' ' || c == '\t';
}

void rc_reply_init(rc_reply *r)
{
    memset(r, 0, sizeof *r);
    r->msg = "";
}

void rc_reply_free(rc_reply *r)
{
    for (long i = 0; i < r->have_rows; i++)
        free(r->rows[i]);
    free(r->rows);
    free(r->line);
    free(r->keys);
    free(r->vals);
    free(r->args);
    free(r->cols);
    free(r->words_);
    free(r->cols_);
    rc_reply_init(r);
}

int rc_split_words(char *s, char **words, int max)
{
    int n = 0;
    char *p = s;
    for (;;) {
        while (is_blank(*p))
            p++;
        if (*p == '\0') break;
        if (n == max) return -1;
        words[n++] = p;
        while (*p && !is_blank(*p))
            p++;
        if (*p) *p++ = '\0';
    }
    return n;
}

int rc_parse_double(const char *s, double *out)
{
    if (strcmp(s, "nan") == 0 || strcmp(s, "-nan") == 0) {
        *out = NAN;
        return 0;
    }
    if (strcmp(s, "inf") == 0 || strcmp(s, "+inf") == 0) {
        *out = INFINITY;
        return 0;
    }
    if (strcmp(s, "-inf") == 0) {
        *out = -INFINITY;
        return 0;
    }
    /* Out of range is still a number the daemon wrote (an underflow to zero, say): take
     * strtod's reading of it rather than refusing it. */
    int rc = proto_strict_double(s, out);
    if (rc == 0) return 0;
    if (rc == RH_ERANGE) {
        *out = strtod(s, NULL);
        return 0;
    }
    return -1;
}

static int count_words(const char *s)
{
    int n = 0, in = 0;
    for (; *s; s++) {
        if (is_blank(*s))
            in = 0;
        else if (!in)
            in = 1, n++;
    }
    return n;
}

static int parse_table(rc_reply *r, const char *rows, const char *cols, char *why, size_t wl)
{
    long nrows;
    if (proto_strict_long(rows, &nrows) != 0 || nrows < 0 || nrows > RC_MAX_ROWS) {
        snprintf(why, wl, "bad table size rows=%.40s", rows);
        return RC_EPROTO;
    }
    r->cols_ = strdup(cols);
    if (!r->cols_) return RC_ENOMEM;
    int n = 1;
    for (const char *p = cols; *p; p++)
        n += *p == ',';
    r->cols = calloc((size_t)n, sizeof *r->cols);
    if (!r->cols) return RC_ENOMEM;
    char *p = r->cols_;
    for (int i = 0; i < n; i++) {
        r->cols[i] = p;
        char *comma = strchr(p, ',');
        if (comma) *comma = '\0', p = comma + 1;
        if (r->cols[i][0] == '\0') {
            snprintf(why, wl, "empty column name in cols=%.80s", cols);
            return RC_EPROTO;
        }
    }
    r->ncols = n;
    r->nrows = nrows;
    r->is_table = 1;
    if (nrows > 0) {
        r->rows = calloc((size_t)nrows, sizeof *r->rows);
        if (!r->rows) return RC_ENOMEM;
    }
    return 0;
}

/* `ok lines=K ...`: K lines of text follow (help). */
static int parse_text(rc_reply *r, const char *lines, char *why, size_t wl)
{
    long n;
    if (proto_strict_long(lines, &n) != 0 || n < 0 || n > RC_MAX_ROWS) {
        snprintf(why, wl, "bad text size lines=%.40s", lines);
        return RC_EPROTO;
    }
    r->nrows = n;
    if (n > 0) {
        r->rows = calloc((size_t)n, sizeof *r->rows);
        if (!r->rows) return RC_ENOMEM;
    }
    return 0;
}

int rc_reply_parse(rc_reply *r, const char *line, size_t len, char *why, size_t wl)
{
    rc_reply_free(r);
    why[0] = '\0';
    r->line = malloc(len + 1);
    r->words_ = malloc(len + 1);
    if (!r->line || !r->words_) return RC_ENOMEM;
    memcpy(r->line, line, len);
    r->line[len] = '\0';
    r->len = len;
    memcpy(r->words_, line, len);
    r->words_[len] = '\0';
    if (strlen(r->line) != len) {
        snprintf(why, wl, "reply holds a NUL byte");
        return RC_EPROTO;
    }

    int max = count_words(r->words_);
    char **w = calloc((size_t)max + 1, sizeof *w);
    if (!w) return RC_ENOMEM;
    int n = rc_split_words(r->words_, w, max);
    int rc = 0;
    if (n >= 1 && strcmp(w[0], "err") == 0) {
        r->ok = 0;
        r->code = n >= 2 ? w[1] : "internal";
        /* The message is the rest of the original line, blanks kept as sent. */
        const char *p = r->line;
        for (int k = 0; k < 2 && *p; k++) {
            while (is_blank(*p))
                p++;
            while (*p && !is_blank(*p))
                p++;
        }
        while (is_blank(*p))
            p++;
        r->msg = p;
    } else if (n >= 1 && strcmp(w[0], "ok") == 0) {
        r->ok = 1;
        r->keys = calloc((size_t)n, sizeof *r->keys);
        r->vals = calloc((size_t)n, sizeof *r->vals);
        r->args = calloc((size_t)n, sizeof *r->args);
        if (!r->keys || !r->vals || !r->args) {
            rc = RC_ENOMEM;
            goto out;
        }
        for (int i = 1; i < n; i++) {
            char *eq = strchr(w[i], '=');
            if (eq && eq != w[i]) {
                *eq = '\0';
                r->keys[r->nkv] = w[i];
                r->vals[r->nkv] = eq + 1;
                r->nkv++;
            } else {
                r->args[r->nargs++] = w[i];
            }
        }
        const char *rows = rc_reply_get(r, "rows"), *cols = rc_reply_get(r, "cols");
        const char *lines = rc_reply_get(r, "lines");
        if (rows && cols)
            rc = parse_table(r, rows, cols, why, wl);
        else if (lines)
            rc = parse_text(r, lines, why, wl);
    } else {
        snprintf(why, wl, "expected a reply (ok/err), got '%.80s'", r->line);
        rc = RC_EPROTO;
    }
out:
    free(w);
    return rc;
}

int rc_reply_add_row(rc_reply *r, const char *line, size_t len)
{
    if (r->have_rows >= r->nrows) return RC_EPROTO;
    char *s = malloc(len + 1);
    if (!s) return RC_ENOMEM;
    memcpy(s, line, len);
    s[len] = '\0';
    r->rows[r->have_rows++] = s;
    return 0;
}

const char *rc_reply_get(const rc_reply *r, const char *key)
{
    for (int i = 0; i < r->nkv; i++)
        if (strcmp(r->keys[i], key) == 0) return r->vals[i];
    return NULL;
}

int rc_reply_double(const rc_reply *r, const char *key, double *out)
{
    const char *v = rc_reply_get(r, key);
    if (!v) return 1;
    return rc_parse_double(v, out) == 0 ? 0 : RC_EPROTO;
}

int rc_reply_col(const rc_reply *r, const char *name)
{
    for (int i = 0; i < r->ncols; i++)
        if (strcmp(r->cols[i], name) == 0) return i;
    return -1;
}
