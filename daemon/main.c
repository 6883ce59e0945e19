/* rheod: the virtual rheometer daemon.
 *
 *   rheod --socket PATH [--data-dir DIR] [--tcp 127.0.0.1:PORT] [--threads N]
 *         [--sim-cpus LIST] [--log FILE] [--token-file FILE] [--max-n N]
 *         [--max-data-bytes B] [--author NAME] [--config FILE]
 *
 * Two threads: this one runs the libuv loop (server.c: sockets, clients, framing, write
 * queues, signals); the simulation thread (engine.c) owns the sample and executes every
 * command between two steps.  They talk through queue.h.  docs/protocol.md is the wire
 * protocol.  Exit status: 0 after SIGINT/SIGTERM/`shutdown`, 1 when the environment is in
 * the way (socket in use, cannot bind), 2 for a bad command line. */
#define _GNU_SOURCE /* sched_setaffinity, cpu_set_t */
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <gsl/gsl_errno.h>
#include <limits.h>
#include <math.h>
#include <pwd.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>
#include <uv.h>

#include "affinity.h"
#include "engine.h"
#include "listen.h"
#include "log.h"
#include "queue.h"
#include "server.h"
#include "sweep.h"

#include "rheod_commit.h" /* RHEOD_COMMIT, written by the build (cmake/commit.cmake) */

#ifndef RHEOD_VERSION
#define RHEOD_VERSION "unknown"
#endif

static void usage(FILE *fp)
{
    fprintf(fp, "usage: rheod --socket PATH [--data-dir DIR] [--tcp HOST:PORT] [--threads N]\n"
                "             [--sim-cpus LIST] [--log FILE] [--token-file FILE] [--max-n N]\n"
                "             [--max-data-bytes B] [--author NAME] [--config FILE]\n"
                "  --socket PATH    Unix socket to listen on (created mode 0600)\n"
                "  --data-dir DIR   where files are read and written (default: .; created)\n"
                "  --tcp HOST:PORT  also listen on TCP; HOST must be a loopback address\n"
                "  --threads N      threads of the force loop (default 1)\n"
                "  --sim-cpus LIST  run the simulation on these processors only (e.g. 1 or\n"
                "                   0-1), the event loop on the others; default: no pinning\n"
                "  --log FILE       append the log to FILE (default: stderr)\n"
                "  --max-n N        no sample of more than N disks (default 1e6: ~300 MB)\n"
                "  --max-data-bytes B  the data directory may hold at most B bytes (800M, 2G;\n"
                "                   save, record and export-lammps refuse or stop; default none)\n"
                "  --token-file F   TCP clients must send `auth TOKEN` with the token in F\n"
                "                   (default: a new one, written to PATH.token, mode 0600)\n"
                "  --author NAME    author/name of H5MD recordings (default: $USER, else the\n"
                "                   login name, else unknown)\n"
                "  --config FILE    read settings from FILE first: `key = value` lines with the\n"
                "                   long options' names as keys (socket = /run/rheod.sock),\n"
                "                   `#` comments; options on the command line override them\n"
                "The protocol is in docs/protocol.md; try `echo help | nc -U PATH`.\n");
}

/* mkdir -p */
static int make_dirs(const char *path)
{
    char buf[PATH_MAX];
    if (snprintf(buf, sizeof buf, "%s", path) >= (int)sizeof buf) {
        errno = ENAMETOOLONG;
        return -1;
    }
    for (char *p = buf + 1; *p; p++) {
        if (*p != '/') continue;
        *p = '\0';
        if (mkdir(buf, 0777) < 0 && errno != EEXIST) return -1;
        *p = '/';
    }
    if (mkdir(buf, 0777) < 0 && errno != EEXIST) return -1;
    return 0;
}

/* "123", "800M", "2G" (K M G T: powers of 1024) into *out > 0.  0, or -1. */
static int parse_bytes(const char *s, long long *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || errno || !(v > 0)) return -1;
    const char *units = "KMGT";
    const char *u = *end ? strchr(units, *end) : NULL;
    if (*end && (!u || end[1])) return -1;
    for (const char *p = units; u && p <= u; p++)
        v *= 1024;
    if (v != floor(v) || v >= 9e18) return -1;
    *out = (long long)v;
    return 0;
}

/* ---- the TCP token ---- */

#define TOKEN_MAX 256

/* The token of --token-file: its first line, 16 to 256 printable bytes without blanks, in
 * a regular file that only its owner may read (a token others can read protects nothing).
 * Returns 0, or -1 with why set. */
static int token_read(const char *path, char *tok, char *why, size_t whylen)
{
    int fd = open(path, O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    struct stat st;
    if (fd < 0 || fstat(fd, &st) < 0) {
        snprintf(why, whylen, "--token-file %.300s: %s", path, strerror(errno));
        if (fd >= 0) close(fd);
        return -1;
    }
    if (!S_ISREG(st.st_mode) || (st.st_mode & 077)) {
        snprintf(why, whylen, "--token-file %.300s: %s", path,
                 !S_ISREG(st.st_mode) ? "not a regular file"
                                      : "group or others may access it (chmod 600 it)");
        close(fd);
        return -1;
    }
    char buf[TOKEN_MAX + 2];
    ssize_t n = read(fd, buf, sizeof buf - 1);
    close(fd);
    if (n < 0) n = 0;
    buf[n] = '\0';
    size_t len = strcspn(buf, "\r\n");
    buf[len] = '\0';
    int ok = len >= 16 && len <= TOKEN_MAX;
    for (size_t i = 0; ok && i < len; i++)
        ok = buf[i] > 0x20 && buf[i] < 0x7f;
    if (!ok) {
        snprintf(why, whylen,
                 "--token-file %.300s: the first line must be 16 to %d printable characters "
                 "without blanks",
                 path, TOKEN_MAX);
        return -1;
    }
    memcpy(tok, buf, len + 1);
    return 0;
}

/* 32 random bytes as 64 hex digits. */
static int token_new(char *tok, char *why, size_t whylen)
{
    unsigned char raw[32];
    size_t got = 0;
    while (got < sizeof raw) {
        ssize_t n = getrandom(raw + got, sizeof raw - got, 0);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) {
            snprintf(why, whylen, "cannot make a token: getrandom: %s", strerror(errno));
            return -1;
        }
        got += (size_t)n;
    }
    for (size_t i = 0; i < sizeof raw; i++)
        snprintf(tok + 2 * i, 3, "%02x", raw[i]);
    return 0;
}

/* Writes tok to path (mode 0600, through a temporary name and a rename).  0, or -1. */
static int token_write(const char *path, const char *tok, char *why, size_t whylen)
{
    char tmp[PATH_MAX];
    if (snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid()) >= (int)sizeof tmp) {
        snprintf(why, whylen, "token file name too long");
        return -1;
    }
    unlink(tmp);
    int fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
    if (fd < 0) {
        snprintf(why, whylen, "cannot write the token to %.300s: %s", tmp, strerror(errno));
        return -1;
    }
    size_t len = strlen(tok);
    int bad = fchmod(fd, 0600) < 0 || write(fd, tok, len) != (ssize_t)len ||
              write(fd, "\n", 1) != 1 || fsync(fd) < 0;
    bad |= close(fd) < 0;
    if (bad || rename(tmp, path) < 0) {
        snprintf(why, whylen, "cannot write the token to %.300s: %s", path, strerror(errno));
        unlink(tmp);
        return -1;
    }
    return 0;
}

/* ---- the settings: command line and --config ---- */

static const struct option opts[] = {
    {"socket", required_argument, NULL, 's'},
    {"data-dir", required_argument, NULL, 'd'},
    {"tcp", required_argument, NULL, 't'},
    {"threads", required_argument, NULL, 'j'},
    {"log", required_argument, NULL, 'l'},
    {"help", no_argument, NULL, 'h'},
    {"version", no_argument, NULL, 'V'},
    {"sim-cpus", required_argument, NULL, 'c'},
    {"token-file", required_argument, NULL, 'k'},
    {"max-n", required_argument, NULL, 'n'},
    {"max-data-bytes", required_argument, NULL, 'q'},
    {"author", required_argument, NULL, 'a'},
    {"config", required_argument, NULL, 'f'},
    {NULL, 0, NULL, 0},
};

#define AUTHOR_MAX 255

typedef struct settings {
    const char *socket_path, *data_dir, *tcp, *log_path, *sim_cpus, *token_file, *author;
    long threads, max_n;
    long long max_data;
} settings;

/* "rheod: " + where (empty on the command line, "FILE:LINE: " for --config) + the message */
static void opt_error(const char *where, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
static void opt_error(const char *where, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "rheod: %s", where);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
}

/* Takes the value of one option (ch as in opts) into st.  arg stays owned by the caller and
 * must outlive st.  0, or the exit status (RHD_EXIT_USAGE) after saying why on stderr. */
static int opt_apply(settings *st, int ch, const char *arg, const char *where)
{
    char *end;
    switch (ch) {
    case 's':
        st->socket_path = arg;
        break;
    case 'd':
        st->data_dir = arg;
        break;
    case 't':
        st->tcp = arg;
        break;
    case 'j':
        errno = 0;
        st->threads = strtol(arg, &end, 10);
        if (!*arg || *end || errno || st->threads < 1 || st->threads > 1024) {
            opt_error(where, "--threads wants a whole number in [1, 1024]");
            return RHD_EXIT_USAGE;
        }
        break;
    case 'l':
        st->log_path = arg;
        break;
    case 'c':
        st->sim_cpus = arg;
        break;
    case 'k':
        st->token_file = arg;
        break;
    case 'n': {
        errno = 0;
        double v = strtod(arg, &end);
        if (!*arg || *end || errno || !(v >= 1 && v <= 2e7) || v != (double)(long)v) {
            opt_error(where, "--max-n wants a whole number of disks in [1, 2e7]");
            return RHD_EXIT_USAGE;
        }
        st->max_n = (long)v;
        break;
    }
    case 'q':
        if (parse_bytes(arg, &st->max_data) < 0) {
            opt_error(where, "--max-data-bytes wants a size in bytes, e.g. 500000000, 800M or 2G "
                             "(K, M, G, T: powers of 1024)");
            return RHD_EXIT_USAGE;
        }
        break;
    case 'a': {
        size_t n = strlen(arg);
        int ok = n >= 1 && n <= AUTHOR_MAX;
        for (size_t i = 0; ok && i < n; i++)
            ok = (unsigned char)arg[i] >= 0x20 && arg[i] != 0x7f; /* UTF-8 welcome */
        if (!ok) {
            opt_error(where, "--author wants a name of 1 to %d bytes without control characters",
                      AUTHOR_MAX);
            return RHD_EXIT_USAGE;
        }
        st->author = arg;
        break;
    }
    default:
        return RHD_EXIT_USAGE;
    }
    return 0;
}

#define CONFIG_MAX (64 * 1024)

/* The text of the --config file, kept while the settings point into it. */
static char *config_text;

static char *trim(char *a, char *b)
{
    while (a < b && (*a == ' ' || *a == '\t'))
        a++;
    while (b > a && (b[-1] == ' ' || b[-1] == '\t' || b[-1] == '\r'))
        b--;
    *b = '\0';
    return a;
}

/* Reads the settings of path into st: lines `key = value` whose keys are the long options
 * taking a value (not help, version or config), blank lines, and comments from a `#` at
 * the start of a line or after a blank to its end.  0, or the exit status after saying
 * why, with the line: RHD_EXIT_FAIL when the file cannot be read, RHD_EXIT_USAGE for what
 * it says. */
static int config_read(settings *st, const char *path)
{
    FILE *fp = fopen(path, "r");
    if (!fp) {
        fprintf(stderr, "rheod: --config %s: %s\n", path, strerror(errno));
        return RHD_EXIT_FAIL;
    }
    free(config_text);
    config_text = malloc(CONFIG_MAX + 1);
    size_t len = config_text ? fread(config_text, 1, CONFIG_MAX + 1, fp) : 0;
    int err = ferror(fp);
    fclose(fp);
    if (!config_text || err) {
        fprintf(stderr, "rheod: --config %s: %s\n", path,
                config_text ? "cannot read it" : "out of memory");
        return RHD_EXIT_FAIL;
    }
    if (len > CONFIG_MAX) {
        fprintf(stderr, "rheod: --config %s: larger than %d bytes\n", path, CONFIG_MAX);
        return RHD_EXIT_USAGE;
    }
    config_text[len] = '\0';
    if (memchr(config_text, '\0', len)) {
        fprintf(stderr, "rheod: --config %s: holds a NUL byte: not a text file\n", path);
        return RHD_EXIT_USAGE;
    }
    char where[PATH_MAX + 32];
    char *line = config_text;
    for (int no = 1; *line; no++) {
        char *eol = strchr(line, '\n');
        char *next = eol ? eol + 1 : line + strlen(line);
        if (!eol) eol = next;
        snprintf(where, sizeof where, "%.*s:%d: ", PATH_MAX, path, no);
        for (char *p = line; p < eol; p++) /* a comment: '#' first or after a blank */
            if (*p == '#' && (p == line || p[-1] == ' ' || p[-1] == '\t')) {
                eol = p;
                break;
            }
        char *eq = memchr(line, '=', (size_t)(eol - line));
        char *key = trim(line, eq ? eq : eol);
        if (!eq) {
            if (*key) {
                opt_error(where, "expected `key = value`, got '%.80s'", key);
                return RHD_EXIT_USAGE;
            }
            line = next;
            continue;
        }
        char *val = trim(eq + 1, eol);
        const struct option *o = opts;
        while (o->name && strcmp(o->name, key) != 0)
            o++;
        if (!o->name || o->has_arg != required_argument || o->val == 'f') {
            opt_error(where,
                      "unknown key '%.80s' (the keys: socket, data-dir, tcp, threads, "
                      "sim-cpus, log, token-file, max-n, max-data-bytes, author)",
                      key);
            return RHD_EXIT_USAGE;
        }
        if (!*val) {
            opt_error(where, "%s wants a value", key);
            return RHD_EXIT_USAGE;
        }
        int rc = opt_apply(st, o->val, val, where);
        if (rc) return rc;
        line = next;
    }
    return 0;
}

/* The author of recordings without --author: $USER, else the login name, else "unknown". */
static const char *author_default(void)
{
    const char *u = getenv("USER");
    if (u && *u) return u;
    struct passwd *pw = getpwuid(getuid());
    if (pw && pw->pw_name && *pw->pw_name) return pw->pw_name;
    return "unknown";
}

int main(int argc, char **argv)
{
    settings st = {.data_dir = ".", .threads = 1, .max_n = RHD_MAX_N_DEFAULT};
    int ch;
    /* GSL aborts on an internal error by default; rheod checks every return instead */
    gsl_set_error_handler_off();
    /* --config first, wherever it stands, so that the command line overrides the file */
    const char *config = NULL;
    opterr = 0;
    int help = 0;
    while ((ch = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        if (ch == 'f') config = optarg;
        if (ch == 'h' || ch == 'V') help = 1; /* answered whatever the file holds */
    }
    opterr = 1;
    optind = 0; /* glibc: 0 starts the scan afresh */
    if (config && !help) {
        int rc = config_read(&st, config);
        if (rc) return rc;
    }
    while ((ch = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (ch) {
        case 'f':
            break;
        case 'h':
            usage(stdout);
            return 0;
        case 'V':
            printf("rheod %s (commit %s)\n", RHEOD_VERSION, RHEOD_COMMIT);
            return 0;
        case '?':
        case ':':
            usage(stderr);
            return RHD_EXIT_USAGE;
        default: {
            int rc = opt_apply(&st, ch, optarg, "");
            if (rc) return rc;
        }
        }
    }
    const char *socket_path = st.socket_path, *data_dir = st.data_dir, *tcp = st.tcp;
    const char *log_path = st.log_path, *sim_cpus = st.sim_cpus, *token_file = st.token_file;
    long threads = st.threads, max_n = st.max_n;
    long long max_data = st.max_data;
    if (optind < argc || !socket_path) {
        if (!socket_path) fprintf(stderr, "rheod: --socket PATH is required\n");
        usage(stderr);
        return RHD_EXIT_USAGE;
    }

    char why[512];
    struct sockaddr_storage tcp_addr;
    if (tcp && rhd_tcp_parse(tcp, &tcp_addr, why, sizeof why)) {
        fprintf(stderr, "rheod: %s\n", why);
        return RHD_EXIT_USAGE;
    }
    /* TCP connections authenticate: with the token of --token-file, or a new one that goes
     * beside the socket once the socket is ours */
    char token[TOKEN_MAX + 1] = "", token_path[PATH_MAX] = "";
    int token_written = 0; /* token_path is ours to remove at exit */
    if (tcp && token_file && token_read(token_file, token, why, sizeof why) < 0) {
        fprintf(stderr, "rheod: %s\n", why);
        return RHD_EXIT_FAIL;
    }
    if (tcp && !token_file) {
        if (snprintf(token_path, sizeof token_path, "%s.token", socket_path) >=
                (int)sizeof token_path ||
            token_new(token, why, sizeof why) < 0) {
            fprintf(stderr, "rheod: %s\n", token[0] ? why : "cannot make a token");
            return RHD_EXIT_FAIL;
        }
    }
    cpu_set_t loop_cpus, sim_set;
    if (sched_getaffinity(0, sizeof loop_cpus, &loop_cpus) < 0) CPU_ZERO(&loop_cpus);
    if (sim_cpus && rhd_cpus_parse(sim_cpus, &loop_cpus, &sim_set, why, sizeof why) < 0) {
        fprintf(stderr, "rheod: %s\n", why);
        return RHD_EXIT_USAGE;
    }
    if (rhd_log_open(log_path) < 0) {
        fprintf(stderr, "rheod: cannot open the log %s: %s\n", log_path, strerror(errno));
        return RHD_EXIT_FAIL;
    }
    char data_abs[PATH_MAX];
    if (make_dirs(data_dir) < 0 || !realpath(data_dir, data_abs)) {
        rhd_log("cannot use the data directory %s: %s", data_dir, strerror(errno));
        if (log_path) fprintf(stderr, "rheod: cannot use the data directory %s\n", data_dir);
        rhd_log_close();
        return RHD_EXIT_FAIL;
    }
    signal(SIGPIPE, SIG_IGN); /* a peer that went away is an error return, not a signal */
    signal(SIGXFSZ, SIG_IGN); /* a file past RLIMIT_FSIZE: the write fails (EFBIG), err io */
    signal(SIGUSR1, SIG_IGN); /* no meaning (yet): ignored rather than fatal */
    signal(SIGUSR2, SIG_IGN);

    rhd_config cfg = {.data_dir = data_abs,
                      .threads = (int)threads,
                      .max_n = max_n,
                      .max_data_bytes = max_data,
                      .author = st.author ? st.author : author_default()};
    uv_loop_t loop;
    rhd_queues q;
    rhd_engine engine;
    rhd_server *srv = NULL;
    int status = RHD_EXIT_FAIL;
    if (uv_loop_init(&loop) < 0) {
        rhd_log("cannot create the event loop");
        rhd_log_close();
        return RHD_EXIT_FAIL;
    }
    if (rhd_queues_init(&q) < 0) {
        rhd_log("cannot create the queues");
        goto out_loop;
    }
    /* the simulation's threads (the team, made in engine_init, and the simulation thread)
     * inherit this thread's processors: set them for the while, then give the loop back
     * its own */
    if (sim_cpus && sched_setaffinity(0, sizeof sim_set, &sim_set) < 0) {
        rhd_log("cannot keep the simulation on processors %s: %s", sim_cpus, strerror(errno));
        goto out_queues;
    }
    if (rhd_engine_init(&engine, &q, &cfg, why, sizeof why) < 0) {
        rhd_log("cannot create the sample: %s", why);
        goto out_queues;
    }
    status = rhd_server_init(&srv, &loop, &q, socket_path,
                             tcp ? (const struct sockaddr *)&tcp_addr : NULL, tcp ? token : NULL,
                             why, sizeof why);
    if (status == 0 && token_path[0]) {
        if (token_write(token_path, token, why, sizeof why) < 0) {
            rhd_server_abort(srv);
            uv_run(&loop, UV_RUN_DEFAULT);
            status = RHD_EXIT_FAIL;
        } else {
            token_written = 1;
        }
    }
    memset(token, 0, sizeof token);
    if (status) {
        rhd_log("%s", why);
        if (log_path) fprintf(stderr, "rheod: %s\n", why);
        goto out_engine;
    }
    if (tcp)
        rhd_log("TCP clients authenticate with the token in %s",
                token_path[0] ? token_path : token_file);
    rhd_sweep_tmp(data_abs); /* the socket is ours: no other daemon starts on it now */
    uv_thread_t thread;
    if (uv_thread_create(&thread, rhd_engine_main, &engine) < 0) {
        rhd_log("cannot start the simulation thread");
        rhd_server_abort(srv);
        uv_run(&loop, UV_RUN_DEFAULT);
        status = RHD_EXIT_FAIL;
        goto out_engine;
    }
    rhd_server_engine_started(srv, &thread);
    if (sim_cpus && CPU_COUNT(&loop_cpus) > 0) {
        /* the loop on the processors the simulation does not have, if there are any: woken
         * by the simulation, it would otherwise often run on the simulation's processor and
         * take its time there (formatting a subscriber's records) */
        cpu_set_t rest;
        CPU_XOR(&rest, &loop_cpus, &sim_set);
        CPU_AND(&rest, &rest, &loop_cpus);
        sched_setaffinity(0, sizeof loop_cpus, CPU_COUNT(&rest) > 0 ? &rest : &loop_cpus);
    }
    rhd_log("rheod %s (commit %s) ready (pid %ld, data dir %s, %d thread(s)%s%s%s%.300s)",
            RHEOD_VERSION, RHEOD_COMMIT, (long)getpid(), data_abs, cfg.threads,
            sim_cpus ? ", simulation on processors " : "", sim_cpus ? sim_cpus : "",
            config ? ", settings from " : "", config ? config : "");
    uv_run(&loop, UV_RUN_DEFAULT);
    rhd_log("rheod exits");
    status = 0;

out_engine:
    if (token_written) unlink(token_path); /* a token of this run only */
    rhd_server_free(srv);
    rhd_engine_free(&engine);
out_queues:
    rhd_queues_destroy(&q);
out_loop:
    if (uv_loop_close(&loop) != 0) rhd_log("warning: handles left open at exit");
    rhd_log_close();
    free(config_text);
    return status;
}
