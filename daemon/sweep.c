/* Stale temporary files (see sweep.h).  A save or an export killed with the daemon
 * (SIGKILL, a power cut) leaves its NAME.tmp.PID behind; nothing else would ever remove
 * it.  The PID in the name is the process that wrote it: while that process runs and is a
 * rheod (another daemon on the same directory, the child of a save), the file is in use.
 * This daemon has written nothing yet, so a name with its own pid is stale too. */
#define _XOPEN_SOURCE 700 /* nftw */
#include "sweep.h"

#include <errno.h>
#include <ftw.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "log.h"

static const char *base_dir;
static int removed;

/* The pid of NAME.tmp.PID, or -1 for any other name. */
static long tmp_pid(const char *base)
{
    const char *t = strstr(base, ".tmp.");
    if (!t || t == base) return -1;
    const char *d = t + 5;
    while (strstr(d, ".tmp.")) { /* the last one */
        t = strstr(d, ".tmp.");
        d = t + 5;
    }
    size_t n = strlen(d);
    if (n == 0 || n > 10 || strspn(d, "0123456789") != n) return -1;
    long pid = strtol(d, NULL, 10);
    return pid > 0 ? pid : -1;
}

static int live_rheod(long pid)
{
    if (pid == (long)getpid()) return 0;
    if (kill((pid_t)pid, 0) != 0 && errno == ESRCH) return 0;
    char path[64], comm[64] = "";
    snprintf(path, sizeof path, "/proc/%ld/comm", pid);
    FILE *f = fopen(path, "r");
    if (!f) return errno == ENOENT ? 0 : 1; /* gone, or cannot tell: leave it */
    int ok = fgets(comm, sizeof comm, f) != NULL;
    fclose(f);
    if (!ok) return 1;
    comm[strcspn(comm, "\n")] = '\0';
    return strcmp(comm, "rheod") == 0;
}

static int visit(const char *path, const struct stat *st, int type, struct FTW *ftw)
{
    (void)ftw;
    if (type != FTW_F || !S_ISREG(st->st_mode)) return 0;
    long pid = tmp_pid(path + ftw->base);
    if (pid < 0 || live_rheod(pid)) return 0;
    const char *rel = path + strlen(base_dir);
    while (*rel == '/')
        rel++;
    if (unlink(path) == 0) {
        removed++;
        rhd_log("removed the stale temporary file %s (its writer, process %ld, is not a running "
                "rheod)",
                rel, pid);
    } else {
        rhd_log("cannot remove the stale temporary file %s: %s", rel, strerror(errno));
    }
    return 0;
}

int rhd_sweep_tmp(const char *data_abs)
{
    base_dir = data_abs;
    removed = 0;
    if (nftw(data_abs, visit, 16, FTW_PHYS) != 0)
        rhd_log("looking for stale temporary files in the data directory: %s", strerror(errno));
    return removed;
}
