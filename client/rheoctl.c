/* rheoctl: command-line client of rheod.
 *
 *   rheoctl [options] COMMAND [ARGS...]     one command, its reply on stdout
 *   rheoctl [options] [-f FILE]             commands from a script or stdin, one per line
 *   rheoctl [options] follow [STREAM] [..]  a subscribed stream as TSV
 *
 * Options before the command may be short or long; after the command only long options
 * (--get, --timeout, ...) are taken, so that `set-rate -1e-3` passes its negative number
 * through (follow, rheoctl's own, takes short ones too). `--` ends the options. */
#include "rheoctl.h"

#include <errno.h>
#include <signal.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "parse.h"

static void usage(FILE *f)
{
    fputs("usage: rheoctl [options] COMMAND [ARGS...]   send one command, print its reply\n"
          "       rheoctl [options] [-f FILE]           send commands from FILE or stdin\n"
          "       rheoctl [options] follow [stress|energy|control] [every=K|dstrain=X]\n"
          "                                             print a stream as TSV\n"
          "\n"
          "connection:\n"
          "  -s, --socket PATH   Unix socket of rheod (default: $RHEOD_SOCKET)\n"
          "      --tcp HOST:PORT connect over TCP instead, and authenticate with the token\n"
          "      --token-file F  in F (default: $RHEOD_TOKEN_FILE, else the socket's\n"
          "                      PATH.token, which rheod --tcp writes)\n"
          "      --timeout S     give up (exit 2) when a reply takes longer than S seconds\n"
          "                      (follow: when no line comes for S seconds)\n"
          "output:\n"
          "      --get KEY       print only the value of KEY (repeat or KEY,KEY for several,\n"
          "                      printed on one line; a table column prints one per row)\n"
          "      --tsv           print the reply as TSV: a header line, then the values\n"
          "  -q, --quiet         drop asynchronous data/event lines (default: to stderr)\n"
          "      --progress, --no-progress\n"
          "                      show `wait` progress on stderr (default: if it is a terminal)\n"
          "scripts:\n"
          "  -f, --file FILE     read commands from FILE ('-': stdin); # starts a comment\n"
          "  -k, --keep-going    go on after an err reply (default: stop at the first)\n"
          "  -v, --verbose       echo each command to stderr\n"
          "follow:\n"
          "      --count N       stop after N records\n"
          "      --until-event E stop at the first `event E` (e.g. finished; or a list:\n"
          "                      finished,stopped,unstable)\n"
          "      --then CMD      send CMD once subscribed (repeatable), e.g.\n"
          "                      --then 'run strain=1' --until-event finished\n"
          "  -h, --help          this text\n"
          "      --version\n"
          "\n"
          "exit status: 0 ok, 1 err reply (message on stderr), 2 usage or connection problem\n",
          f);
}

static int usage_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static int usage_error(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "rheoctl: ");
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\n(rheoctl --help for usage)\n");
    va_end(ap);
    return RC_EXIT_CONN;
}

int rc_fail(int code, const char *why)
{
    if (code == RC_EINTR) {
        fprintf(stderr, "rheoctl: interrupted\n");
        return RC_EXIT_INTR;
    }
    fprintf(stderr, "rheoctl: %s\n", why && why[0] ? why : rc_strerror(code));
    return RC_EXIT_CONN;
}

/* `auth TOKEN` with the token of the file the options name: TCP connections must give it
 * before any other command. */
static int authenticate(const rc_opts *o, rc_conn *c, char *why, size_t wl)
{
    char path[4096];
    const char *file = o->token_file ? o->token_file : getenv("RHEOD_TOKEN_FILE");
    if (!file && o->socket && o->socket[0] &&
        snprintf(path, sizeof path, "%s.token", o->socket) < (int)sizeof path)
        file = path;
    if (!file) {
        snprintf(why, wl,
                 "TCP needs the daemon's token: give --token-file FILE, set "
                 "RHEOD_TOKEN_FILE, or --socket PATH (its PATH.token)");
        return RC_EUSAGE;
    }
    FILE *fp = fopen(file, "r");
    char cmd[300] = "auth ";
    if (!fp || !fgets(cmd + 5, (int)sizeof cmd - 5, fp)) {
        snprintf(why, wl, "cannot read the token from %.150s: %s", file,
                 fp ? "empty file" : strerror(errno));
        if (fp) fclose(fp);
        return RC_EUSAGE;
    }
    fclose(fp);
    cmd[strcspn(cmd, "\r\n")] = '\0';
    rc_reply r;
    rc_reply_init(&r);
    rc_wait w = {.timeout = o->timeout > 0 ? o->timeout : 10.0};
    int rc = rc_command(c, cmd, &r, &w, why, wl);
    memset(cmd, 0, sizeof cmd);
    if (rc == 0 && !r.ok) {
        snprintf(why, wl, "the daemon refused the token of %.150s: %.150s", file, r.line);
        rc = RC_ECONNECT;
    }
    rc_reply_free(&r);
    return rc;
}

int rc_open(const rc_opts *o, rc_conn **out)
{
    char why[RC_WHY_LEN] = "";
    int rc;
    if (o->tcp)
        rc = rc_connect_tcp(out, o->tcp, o->timeout, why, sizeof why);
    else
        rc = rc_connect_unix(out, o->socket, why, sizeof why);
    if (rc == 0 && o->tcp && (rc = authenticate(o, *out, why, sizeof why)) < 0) {
        rc_close(*out);
        *out = NULL;
    }
    if (rc < 0) return rc_fail(rc, why);
    return 0;
}

int rc_print_async(void *ud, const char *line, size_t len)
{
    const rc_opts *o = ud;
    if (!o->quiet) {
        fwrite(line, 1, len, stderr);
        fputc('\n', stderr);
    }
    return 0;
}

/* Looks every --get key up: idx[i] is -1 for a key of the status line, else the index of
 * the table column of that name; *ncol counts the columns. Returns an exit status. */
static int resolve_gets(const rc_opts *o, const rc_reply *r, int *idx, int *ncol)
{
    *ncol = 0;
    for (int i = 0; i < o->ngets; i++) {
        idx[i] = -1;
        if (rc_reply_get(r, o->gets[i])) continue;
        int c = r->is_table ? rc_reply_col(r, o->gets[i]) : -1;
        if (c < 0) {
            fprintf(stderr, "rheoctl: the reply has no key '%s': %s\n", o->gets[i], r->line);
            return RC_EXIT_ERR;
        }
        idx[i] = c;
        (*ncol)++;
    }
    if (*ncol > 0 && *ncol < o->ngets) {
        fprintf(stderr, "rheoctl: --get cannot mix header keys and table columns\n");
        return RC_EXIT_CONN;
    }
    return RC_EXIT_OK;
}

static int print_gets(const rc_opts *o, const rc_reply *r)
{
    int idx[RC_MAX_GETS], ncol;
    int st = resolve_gets(o, r, idx, &ncol);
    if (st != RC_EXIT_OK) return st;
    if (ncol == 0) {
        for (int i = 0; i < o->ngets; i++)
            printf("%s%s", i ? " " : "", rc_reply_get(r, o->gets[i]));
        printf("\n");
        return RC_EXIT_OK;
    }
    char **w = malloc(((size_t)r->ncols + 1) * sizeof *w);
    if (!w) return rc_fail(RC_ENOMEM, NULL);
    for (long k = 0; k < r->have_rows; k++) {
        char *row = strdup(r->rows[k]);
        int n = row ? rc_split_words(row, w, r->ncols) : -1;
        if (n != r->ncols) {
            fprintf(stderr, "rheoctl: table row %ld has %s columns than the %d announced\n", k + 1,
                    n < 0 ? "more" : "fewer", r->ncols);
            free(row);
            free(w);
            return RC_EXIT_CONN;
        }
        for (int i = 0; i < o->ngets; i++)
            printf("%s%s", i ? " " : "", w[idx[i]]);
        printf("\n");
        free(row);
    }
    free(w);
    return RC_EXIT_OK;
}

static void print_tsv(const rc_reply *r)
{
    if (r->is_table) {
        for (int i = 0; i < r->ncols; i++)
            printf("%s%s", i ? "\t" : "", r->cols[i]);
        printf("\n");
        for (long k = 0; k < r->have_rows; k++) {
            char *row = strdup(r->rows[k]);
            if (!row) return;
            char **w = malloc(((size_t)r->ncols + 1) * sizeof *w);
            int n = w ? rc_split_words(row, w, r->ncols) : 0;
            for (int i = 0; i < n; i++)
                printf("%s%s", i ? "\t" : "", w[i]);
            printf("\n");
            free(w);
            free(row);
        }
        return;
    }
    for (int i = 0; i < r->nkv; i++)
        printf("%s%s", i ? "\t" : "", r->keys[i]);
    printf("\n");
    for (int i = 0; i < r->nkv; i++)
        printf("%s%s", i ? "\t" : "", r->vals[i]);
    printf("\n");
}

int rc_print_reply(const rc_opts *o, const rc_reply *r, const char *ctx)
{
    if (!r->ok) {
        if (ctx)
            fprintf(stderr, "rheoctl: %s: %s\n", ctx, r->line);
        else
            fprintf(stderr, "%s\n", r->line);
        return RC_EXIT_ERR;
    }
    if (o->ngets > 0) return print_gets(o, r);
    if (o->tsv) {
        print_tsv(r);
        return RC_EXIT_OK;
    }
    printf("%s\n", r->line);
    for (long k = 0; k < r->have_rows; k++)
        printf("%s\n", r->rows[k]);
    return RC_EXIT_OK;
}

typedef struct async_ctx {
    const rc_opts *o;
    rc_progress *prog;
} async_ctx;

/* Async lines while a progress line may be drawn: erase it first. */
static int print_async_over_progress(void *ud, const char *line, size_t len)
{
    async_ctx *a = ud;
    if (!a->o->quiet) rc_progress_clear(a->prog);
    return rc_print_async((void *)a->o, line, len);
}

static int is_wait(const char *cmd)
{
    while (*cmd == ' ' || *cmd == '\t')
        cmd++;
    return strncmp(cmd, "wait", 4) == 0 && (cmd[4] == '\0' || cmd[4] == ' ' || cmd[4] == '\t');
}

int rc_do_command(const rc_opts *o, rc_conn *c, const char *cmd, const char *ctx)
{
    char why[RC_WHY_LEN] = "";
    rc_wait w = {.timeout = o->timeout, .async_cb = rc_print_async, .async_ud = (void *)o};
    rc_progress *prog = NULL;
    if (is_wait(cmd)) {
        int want = o->progress < 0 ? isatty(STDERR_FILENO) : o->progress;
        if (want && (prog = rc_progress_start(o)) != NULL) {
            w.tick = 0.5;
            w.tick_cb = rc_progress_tick;
            w.tick_ud = prog;
        }
    }
    async_ctx actx = {.o = o, .prog = prog};
    if (prog) {
        w.async_cb = print_async_over_progress;
        w.async_ud = &actx;
    }
    rc_reply r;
    rc_reply_init(&r);
    int rc = rc_command(c, cmd, &r, &w, why, sizeof why);
    rc_progress_stop(prog);
    int st;
    if (rc < 0) {
        char full[2 * RC_WHY_LEN];
        snprintf(full, sizeof full, "%s%s%s%s%.200s%s", ctx ? ctx : "", ctx ? ": " : "",
                 why[0] ? why : rc_strerror(rc), rc == RC_ECLOSED ? " before replying to '" : "",
                 rc == RC_ECLOSED ? cmd : "", rc == RC_ECLOSED ? "'" : "");
        st = rc_fail(rc, full);
    } else {
        st = rc_print_reply(o, &r, ctx);
    }
    rc_reply_free(&r);
    fflush(stdout);
    return st;
}

static void on_signal(int sig)
{
    (void)sig;
    rc_interrupted = 1;
}

static void install_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0; /* no SA_RESTART: a blocked poll returns EINTR and sees the flag */
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

/* Appends "a,b" or "a" to the --get list. */
static int add_gets(rc_opts *o, const char *arg)
{
    static char store[4096];
    static size_t used;
    size_t n = strlen(arg) + 1;
    if (n > sizeof store - used) return -1;
    char *s = memcpy(store + used, arg, n);
    used += n;
    for (char *tok = strtok(s, ","); tok; tok = strtok(NULL, ",")) {
        if (o->ngets == RC_MAX_GETS) return -1;
        o->gets[o->ngets++] = tok;
    }
    return 0;
}

/* Parses option argv[*i] (long anywhere, short only when short_ok). Returns 1 when it was
 * an option (and *i moved past its argument), 0 when it is not one, or -1 after printing a
 * usage error. */
static int take_option(rc_opts *o, int argc, char **argv, int *i, int short_ok, int *exit_now)
{
    const char *a = argv[*i];
    const char *val = NULL;
    char name[64];
    if (strncmp(a, "--", 2) == 0 && a[2]) {
        const char *eq = strchr(a, '=');
        size_t n = eq ? (size_t)(eq - a) : strlen(a);
        if (n >= sizeof name) n = sizeof name - 1;
        memcpy(name, a, n);
        name[n] = '\0';
        if (eq) val = eq + 1;
    } else if (short_ok && a[0] == '-' && a[1] && !a[2]) {
        snprintf(name, sizeof name, "%s", a);
    } else {
        return 0;
    }
#define IS(s, l) (strcmp(name, s) == 0 || strcmp(name, l) == 0)
#define NEED_VAL()                                                                                 \
    do {                                                                                           \
        if (!val) {                                                                                \
            if (*i + 1 >= argc) return usage_error("option %s needs a value", name), -1;           \
            val = argv[++*i];                                                                      \
        }                                                                                          \
    } while (0)
    if (IS("-h", "--help")) {
        usage(stdout);
        *exit_now = 1;
    } else if (IS("--version", "--version")) {
        printf("rheoctl %s\n", RHEOD_VERSION);
        *exit_now = 1;
    } else if (IS("-s", "--socket")) {
        NEED_VAL();
        o->socket = val;
        o->tcp = NULL;
    } else if (IS("--tcp", "--tcp")) {
        NEED_VAL();
        o->tcp = val;
    } else if (IS("--token-file", "--token-file")) {
        NEED_VAL();
        o->token_file = val;
    } else if (IS("--timeout", "--timeout")) {
        NEED_VAL();
        if (proto_strict_double(val, &o->timeout) != 0 || o->timeout < 0)
            return usage_error("--timeout wants seconds, not '%s'", val), -1;
    } else if (IS("--get", "--get")) {
        NEED_VAL();
        if (add_gets(o, val) != 0) return usage_error("too many --get keys at '%s'", val), -1;
    } else if (IS("--tsv", "--tsv")) {
        o->tsv = 1;
    } else if (IS("-q", "--quiet")) {
        o->quiet = 1;
    } else if (IS("-v", "--verbose")) {
        o->verbose = 1;
    } else if (IS("-k", "--keep-going")) {
        o->keep_going = 1;
    } else if (IS("-f", "--file")) {
        NEED_VAL();
        o->file = val;
    } else if (IS("--progress", "--progress")) {
        o->progress = 1;
    } else if (IS("--no-progress", "--no-progress")) {
        o->progress = 0;
    } else if (IS("--count", "--count")) {
        NEED_VAL();
        if (proto_strict_long(val, &o->count) != 0 || o->count <= 0)
            return usage_error("--count wants a positive integer, not '%s'", val), -1;
    } else if (IS("--until-event", "--until-event")) {
        NEED_VAL();
        o->until_event = val;
    } else if (IS("--then", "--then")) {
        NEED_VAL();
        if (o->nthen == RC_MAX_THEN) return usage_error("too many --then at '%s'", val), -1;
        o->then[o->nthen++] = val;
    } else {
        return usage_error("unknown option %s", a), -1;
    }
    return 1;
#undef IS
#undef NEED_VAL
}

/* Words joined by single spaces (malloc'ed), or NULL when out of memory. */
static char *join_words(char **words, int n)
{
    size_t len = 1;
    for (int i = 0; i < n; i++)
        len += strlen(words[i]) + 1;
    char *cmd = malloc(len);
    if (!cmd) return NULL;
    cmd[0] = '\0';
    for (int i = 0; i < n; i++) {
        if (i) strcat(cmd, " ");
        strcat(cmd, words[i]);
    }
    return cmd;
}

/* Everything after the options: checks, connection, the mode. Returns the exit status. */
static int run_mode(const rc_opts *o, char **words, int nwords)
{
    if (!o->tcp && (!o->socket || !o->socket[0]))
        return usage_error("%s", "no daemon to talk to: give --socket PATH, --tcp HOST:PORT "
                                 "or set RHEOD_SOCKET");
    if (nwords > 0 && o->file)
        return usage_error("-f %s and a command on the command line: pick one", o->file);
    int follow = nwords > 0 && strcmp(words[0], "follow") == 0;
    if ((o->ngets || o->tsv) && (nwords == 0 || follow))
        return usage_error("%s", "--get and --tsv go with one command, not a script or follow");
    if ((o->count || o->until_event || o->nthen) && !follow)
        return usage_error("%s", "--count, --until-event and --then go with follow");

    /* The command line is checked before connecting. */
    char *cmd = NULL;
    if (nwords > 0 && !follow) {
        if (!(cmd = join_words(words, nwords))) return rc_fail(RC_ENOMEM, NULL);
        char why[RC_WHY_LEN];
        if (rc_check_command(cmd, why, sizeof why) < 0) {
            free(cmd);
            return usage_error("%s", why);
        }
    }

    install_signals();
    rc_conn *c = NULL;
    int st = rc_open(o, &c);
    if (st == 0) {
        if (follow)
            st = rc_follow(o, c, nwords - 1, words + 1);
        else if (cmd)
            st = rc_do_command(o, c, cmd, NULL);
        else
            st = rc_script(o, c);
        rc_close(c);
    }
    free(cmd);
    return st;
}

int main(int argc, char **argv)
{
    rc_opts o;
    memset(&o, 0, sizeof o);
    o.progress = -1;
    o.socket = getenv("RHEOD_SOCKET");

    /* Options and the command's words, in order; long options may follow the command. */
    char **words = calloc((size_t)argc + 1, sizeof *words);
    if (!words) return rc_fail(RC_ENOMEM, NULL);
    int nwords = 0, exit_now = 0, opts_done = 0, st = -1;
    for (int i = 1; i < argc && st < 0; i++) {
        if (!opts_done && strcmp(argv[i], "--") == 0) {
            opts_done = 1;
            continue;
        }
        if (!opts_done) {
            /* follow is rheoctl's own: its words are never negative numbers. */
            int short_ok = nwords == 0 || strcmp(words[0], "follow") == 0;
            int t = take_option(&o, argc, argv, &i, short_ok, &exit_now);
            if (t < 0) st = RC_EXIT_CONN;
            if (t > 0 && exit_now) st = RC_EXIT_OK;
            if (t != 0) continue;
        }
        words[nwords++] = argv[i];
    }
    if (st < 0) st = run_mode(&o, words, nwords);
    free(words);
    if (fflush(stdout) != 0 || ferror(stdout)) {
        fprintf(stderr, "rheoctl: writing stdout: %s\n", strerror(errno));
        if (st == RC_EXIT_OK) st = RC_EXIT_CONN;
    }
    return st;
}
