/* rheod: the virtual rheometer daemon.
 *
 *   rheod --socket PATH [--data-dir DIR] [--tcp 127.0.0.1:PORT] [--threads N]
 *         [--sim-cpus LIST] [--log FILE]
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
#include <signal.h>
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
                "             [--max-data-bytes B]\n"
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

int main(int argc, char **argv)
{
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
        {NULL, 0, NULL, 0},
    };
    const char *socket_path = NULL, *data_dir = ".", *tcp = NULL, *log_path = NULL;
    const char *sim_cpus = NULL, *token_file = NULL;
    long threads = 1, max_n = RHD_MAX_N_DEFAULT;
    long long max_data = 0;
    int ch;
    /* GSL aborts on an internal error by default; rheod checks every return instead */
    gsl_set_error_handler_off();
    while ((ch = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (ch) {
        case 's':
            socket_path = optarg;
            break;
        case 'd':
            data_dir = optarg;
            break;
        case 't':
            tcp = optarg;
            break;
        case 'j': {
            char *end;
            errno = 0;
            threads = strtol(optarg, &end, 10);
            if (!*optarg || *end || errno || threads < 1 || threads > 1024) {
                fprintf(stderr, "rheod: --threads wants a whole number in [1, 1024]\n");
                return RHD_EXIT_USAGE;
            }
            break;
        }
        case 'l':
            log_path = optarg;
            break;
        case 'c':
            sim_cpus = optarg;
            break;
        case 'k':
            token_file = optarg;
            break;
        case 'n': {
            char *end;
            errno = 0;
            double v = strtod(optarg, &end);
            if (!*optarg || *end || errno || !(v >= 1 && v <= 2e7) || v != (double)(long)v) {
                fprintf(stderr, "rheod: --max-n wants a whole number of disks in [1, 2e7]\n");
                return RHD_EXIT_USAGE;
            }
            max_n = (long)v;
            break;
        }
        case 'q':
            if (parse_bytes(optarg, &max_data) < 0) {
                fprintf(stderr, "rheod: --max-data-bytes wants a size in bytes, e.g. 500000000, "
                                "800M or 2G (K, M, G, T: powers of 1024)\n");
                return RHD_EXIT_USAGE;
            }
            break;
        case 'h':
            usage(stdout);
            return 0;
        case 'V':
            printf("rheod %s (commit %s)\n", RHEOD_VERSION, RHEOD_COMMIT);
            return 0;
        default:
            usage(stderr);
            return RHD_EXIT_USAGE;
        }
    }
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

    rhd_config cfg = {
        .data_dir = data_abs, .threads = (int)threads, .max_n = max_n, .max_data_bytes = max_data};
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
    rhd_log("rheod %s (commit %s) ready (pid %ld, data dir %s, %d thread(s)%s%s)", RHEOD_VERSION,
            RHEOD_COMMIT,
            (long)getpid(), data_abs, cfg.threads, sim_cpus ? ", simulation on processors " : "",
            sim_cpus ? sim_cpus : "");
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
    return status;
}
