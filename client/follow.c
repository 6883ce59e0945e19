/* follow: subscribe to a stream and print its records as TSV.
 *
 *   rheoctl follow [stress|energy|control] [every=K | dstrain=X] [--count N]
 *                  [--until-event E] [--then CMD]...
 *
 * Sends `subscribe STREAM ARGS...` (every=10 when ARGS has neither every= nor dstrain=;
 * the stream is stress unless named); each `data STREAM k=v ...` record then becomes one row.
 * The header is the keys of the first record, in its order; later records are printed in
 * that order whatever theirs (a key they lack prints as nan, a key the first lacked is left
 * out, with one warning). Events and other streams' records go to stderr (nothing with -q).
 * Ends at --count records, at `event E` (E may be a list: finished,stopped,unstable), on
 * SIGINT/SIGTERM (exit 0: the usual way to stop a follow), or with an error when the
 * daemon goes away (exit 2). --then commands are sent on the same connection after the
 * subscription, so not one record of the run they start is missed; their replies go to
 * stderr. */
#include <stdlib.h>
#include <string.h>

#include "rheoctl.h"

#define FOLLOW_MAX_KEYS 256
#define FOLLOW_STOP     1  /* callback result: stop, all is well */
#define FOLLOW_EVERY    10 /* steps between records when neither every= nor dstrain= given */

typedef struct follower {
    const rc_opts *o;
    const char *stream;
    int nkeys; /* header, 0 until the first record */
    char *keys[FOLLOW_MAX_KEYS];
    long records;
    int warned_extra;
} follower;

/* Is name one of the comma-separated words of list? */
static int in_list(const char *list, const char *name)
{
    size_t n = strlen(name);
    for (const char *p = list; *p;) {
        const char *end = strchr(p, ',');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        if (len == n && strncmp(p, name, n) == 0) return 1;
        if (!end) break;
        p = end + 1;
    }
    return 0;
}

static int on_line(void *ud, const char *line, size_t len)
{
    follower *f = ud;
    char *copy = malloc(len + 1);
    if (!copy) return RC_ENOMEM;
    memcpy(copy, line, len);
    copy[len] = '\0';
    char *w[FOLLOW_MAX_KEYS + 2];
    int n = rc_split_words(copy, w, FOLLOW_MAX_KEYS + 2);
    int rc = 0;
    if (n < 0) {
        fprintf(stderr, "rheoctl: line with more than %d fields skipped\n", FOLLOW_MAX_KEYS);
        goto out;
    }
    if (n >= 2 && strcmp(w[0], "event") == 0) {
        if (!f->o->quiet) fprintf(stderr, "%s\n", line);
        if (f->o->until_event && in_list(f->o->until_event, w[1])) rc = FOLLOW_STOP;
        goto out;
    }
    if (n < 2 || strcmp(w[0], "data") != 0 || strcmp(w[1], f->stream) != 0) {
        if (!f->o->quiet) fprintf(stderr, "%s\n", line);
        goto out;
    }
    /* Pairs of this record: keys[] and vals[] point into copy. */
    int nkv = 0;
    char *k[FOLLOW_MAX_KEYS], *v[FOLLOW_MAX_KEYS];
    for (int i = 2; i < n; i++) {
        char *eq = strchr(w[i], '=');
        if (!eq || eq == w[i]) continue;
        *eq = '\0';
        k[nkv] = w[i];
        v[nkv] = eq + 1;
        nkv++;
    }
    if (f->nkeys == 0) {
        if (nkv == 0) goto out;
        for (int i = 0; i < nkv; i++) {
            f->keys[i] = strdup(k[i]);
            if (!f->keys[i]) {
                rc = RC_ENOMEM;
                goto out;
            }
            printf("%s%s", i ? "\t" : "", k[i]);
        }
        f->nkeys = nkv;
        printf("\n");
    }
    int used = 0;
    for (int j = 0; j < f->nkeys; j++) {
        const char *val = "nan";
        /* Records keep their key order, so the match is usually at i == j. */
        if (j < nkv && strcmp(k[j], f->keys[j]) == 0) {
            val = v[j];
            used++;
        } else {
            for (int i = 0; i < nkv; i++)
                if (strcmp(k[i], f->keys[j]) == 0) {
                    val = v[i];
                    used++;
                    break;
                }
        }
        printf("%s%s", j ? "\t" : "", val);
    }
    printf("\n");
    if (used < nkv && !f->warned_extra) {
        fprintf(stderr, "rheoctl: records carry keys the first one lacked; they are left out\n");
        f->warned_extra = 1;
    }
    f->records++;
    if (f->o->count > 0 && f->records >= f->o->count) rc = FOLLOW_STOP;
out:
    free(copy);
    return rc;
}

static void flush_out(void *ud)
{
    (void)ud;
    fflush(stdout);
}

int rc_follow(const rc_opts *o, rc_conn *c, int argc, char **argv)
{
    follower f;
    memset(&f, 0, sizeof f);
    f.o = o;
    f.stream = "stress";
    int first = 0;
    if (argc > 0 && !strchr(argv[0], '=')) {
        f.stream = argv[0];
        first = 1;
    }
    char cmd[4200];
    int len = snprintf(cmd, sizeof cmd, "subscribe %s", f.stream);
    int sampling = 0;
    for (int i = first; i < argc && len < (int)sizeof cmd; i++) {
        len += snprintf(cmd + len, sizeof cmd - (size_t)len, " %s", argv[i]);
        sampling |= !strncmp(argv[i], "every=", 6) || !strncmp(argv[i], "dstrain=", 8);
    }
    if (!sampling && len < (int)sizeof cmd)
        len += snprintf(cmd + len, sizeof cmd - (size_t)len, " every=%d", FOLLOW_EVERY);
    if (len >= (int)sizeof cmd) {
        fprintf(stderr, "rheoctl: follow arguments too long\n");
        return RC_EXIT_CONN;
    }

    char why[RC_WHY_LEN] = "";
    rc_wait w = {.timeout = o->timeout, .async_cb = on_line, .async_ud = &f};
    rc_reply r;
    rc_reply_init(&r);
    int status = RC_EXIT_OK;
    int rc = rc_command(c, cmd, &r, &w, why, sizeof why);
    if (rc == 0 && !r.ok) status = rc_print_reply(o, &r, cmd);
    for (int i = 0; rc == 0 && status == RC_EXIT_OK && i < o->nthen; i++) {
        rc = rc_command(c, o->then[i], &r, &w, why, sizeof why);
        if (rc == 0 && !r.ok)
            status = rc_print_reply(o, &r, o->then[i]);
        else if (rc == 0 && !o->quiet)
            fprintf(stderr, "%s: %s\n", o->then[i], r.line);
    }
    rc_reply_free(&r);
    /* A record or event seen while a reply was awaited may already have ended it. */
    int done = rc == FOLLOW_STOP;
    if (rc == FOLLOW_STOP) rc = 0;
    if (rc == 0 && status == RC_EXIT_OK && !done) {
        rc = rc_pump(c, o->timeout, on_line, &f, flush_out, why, sizeof why);
        if (rc == 0) {
            snprintf(why, sizeof why, "no record from rheod for %g s", o->timeout);
            rc = RC_ETIMEOUT;
        }
        if (rc == FOLLOW_STOP) rc = 0;
    }
    fflush(stdout);
    if (rc == RC_EINTR) rc = 0; /* Ctrl-C is how a follow without --count ends */
    if (rc < 0) status = rc_fail(rc, why);
    for (int i = 0; i < f.nkeys; i++)
        free(f.keys[i]);
    return status;
}
