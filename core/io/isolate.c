/* A child process for file work: see isolate.h. */
#include "isolate.h"

#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "error.h"

typedef struct {
    int rc;
    char why[1000];
} result;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Writes all of n bytes; 0 or -1. */
static int write_all(int fd, const void *p, size_t n)
{
    const char *b = p;
    while (n > 0) {
        ssize_t w = write(fd, b, n);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return -1;
        b += w, n -= (size_t)w;
    }
    return 0;
}

int rh_isolated(int (*fn)(void *arg, char *why, size_t whylen), void *arg, double timeout_s,
                const char *what, char *why, size_t whylen)
{
    int fds[2];
    if (pipe(fds) != 0) return fn(arg, why, whylen);
    fflush(NULL); /* nothing buffered is written twice */
    pid_t pid = fork();
    if (pid < 0) {
        close(fds[0]);
        close(fds[1]);
        return fn(arg, why, whylen);
    }
    if (pid == 0) {
        close(fds[0]);
        signal(SIGXFSZ, SIG_IGN); /* past the file size limit: EFBIG, said as such */
        /* a signal to the process group (Ctrl-C) ends the child, not the parent's handlers */
        signal(SIGINT, SIG_DFL);
        signal(SIGTERM, SIG_DFL);
        signal(SIGHUP, SIG_DFL);
        result r;
        memset(&r, 0, sizeof r);
        r.rc = fn(arg, r.why, sizeof r.why);
        int bad = write_all(fds[1], &r, sizeof r) != 0;
        _exit(bad ? 3 : 0); /* no atexit handlers: HDF5's state ends here, unflushed */
    }
    close(fds[1]);
    result r;
    size_t got = 0;
    int timed_out = 0;
    const double deadline = now_s() + timeout_s;
    while (got < sizeof r) {
        int ms = -1;
        if (timeout_s > 0) {
            double left = deadline - now_s();
            if (left <= 0) {
                timed_out = 1;
                break;
            }
            ms = left > 3600 ? 3600000 : (int)(left * 1000) + 1;
        }
        struct pollfd p = {fds[0], POLLIN, 0};
        int n = poll(&p, 1, ms);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) break;
        if (n == 0) continue; /* the deadline is checked above */
        ssize_t k = read(fds[0], (char *)&r + got, sizeof r - got);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) break; /* the child ended without a result */
        got += (size_t)k;
    }
    close(fds[0]);
    if (timed_out) kill(pid, SIGKILL);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (got == sizeof r) {
        r.why[sizeof r.why - 1] = '\0';
        snprintf(why, whylen, "%s", r.why);
        return r.rc;
    }
    if (timed_out)
        snprintf(why, whylen, "%s: no result after %.0f s (HDF5 does not finish with it): gave up",
                 what, timeout_s);
    else if (WIFSIGNALED(status) && (WTERMSIG(status) == SIGINT || WTERMSIG(status) == SIGTERM ||
                                     WTERMSIG(status) == SIGHUP || WTERMSIG(status) == SIGKILL))
        snprintf(why, whylen, "%s: the child process doing the work was killed (signal %d)", what,
                 WTERMSIG(status));
    else if (WIFSIGNALED(status))
        snprintf(why, whylen,
                 "%s: the HDF5 library crashed on it (signal %d, in a child process: the daemon "
                 "is unharmed)",
                 what, WTERMSIG(status));
    else
        snprintf(why, whylen, "%s: the child process doing the work ended without a result", what);
    return RH_EIO;
}
