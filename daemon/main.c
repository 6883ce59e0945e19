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
#include <getopt.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <gsl/gsl_errno.h>
#include <uv.h>

#include "affinity.h"
#include "engine.h"
#include "listen.h"
#include "log.h"
#include "queue.h"
#include "server.h"

#ifndef RHEOD_VERSION
#define RHEOD_VERSION "unknown"
#endif

static void usage(FILE *fp)
{
    fprintf(fp, "usage: rheod --socket PATH [--data-dir DIR] [--tcp HOST:PORT] [--threads N]\n"
                "             [--sim-cpus LIST] [--log FILE]\n"
                "  --socket PATH    Unix socket to listen on (created mode 0600)\n"
                "  --data-dir DIR   where files are read and written (default: .; created)\n"
                "  --tcp HOST:PORT  also listen on TCP; HOST must be a loopback address\n"
                "  --threads N      threads of the force loop (default 1)\n"
                "  --sim-cpus LIST  run the simulation on these processors only (e.g. 1 or\n"
                "                   0-1), the event loop on the others; default: no pinning\n"
                "  --log FILE       append the log to FILE (default: stderr)\n"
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

int main(int argc, char **argv)
{
    static const struct option opts[] = {
        {"socket", required_argument, NULL, 's'}, {"data-dir", required_argument, NULL, 'd'},
        {"tcp", required_argument, NULL, 't'},    {"threads", required_argument, NULL, 'j'},
        {"log", required_argument, NULL, 'l'},    {"help", no_argument, NULL, 'h'},
        {"version", no_argument, NULL, 'V'},      {"sim-cpus", required_argument, NULL, 'c'},
        {NULL, 0, NULL, 0},
    };
    const char *socket_path = NULL, *data_dir = ".", *tcp = NULL, *log_path = NULL;
    const char *sim_cpus = NULL;
    long threads = 1;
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
        case 'h':
            usage(stdout);
            return 0;
        case 'V':
            printf("rheod %s\n", RHEOD_VERSION);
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

    rhd_config cfg = {.data_dir = data_abs, .threads = (int)threads};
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
                             tcp ? (const struct sockaddr *)&tcp_addr : NULL, why, sizeof why);
    if (status) {
        rhd_log("%s", why);
        if (log_path) fprintf(stderr, "rheod: %s\n", why);
        goto out_engine;
    }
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
    rhd_log("rheod %s ready (pid %ld, data dir %s, %d thread(s)%s%s)", RHEOD_VERSION,
            (long)getpid(), data_abs, cfg.threads, sim_cpus ? ", simulation on processors " : "",
            sim_cpus ? sim_cpus : "");
    uv_run(&loop, UV_RUN_DEFAULT);
    rhd_log("rheod exits");
    status = 0;

out_engine:
    rhd_server_free(srv);
    rhd_engine_free(&engine);
out_queues:
    rhd_queues_destroy(&q);
out_loop:
    if (uv_loop_close(&loop) != 0) rhd_log("warning: handles left open at exit");
    rhd_log_close();
    return status;
}
