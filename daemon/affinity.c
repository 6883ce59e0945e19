/* rheod --sim-cpus: the simulation thread (and the team of its time step, which it or the
 * main thread creates: core/model/team.c) kept on chosen processors, the event loop on the
 * others (main.c).  Why: on a machine where the daemon's simulation shares the processors with
 * its clients and the loop, the scheduler moves it between processors that differ in
 * speed and in what their caches hold (bench/run.sh measures the daemon path this way, the
 * bare core pinned to the same processor). */
#define _GNU_SOURCE
#include "affinity.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>

int rhd_cpus_parse(const char *list, const cpu_set_t *allowed, cpu_set_t *set, char *why,
                   size_t whylen)
{
    CPU_ZERO(set);
    const char *p = list;
    for (;;) {
        char *end;
        errno = 0;
        long a = strtol(p, &end, 10), b = a;
        if (end == p || errno || a < 0 || a >= CPU_SETSIZE) goto bad;
        if (*end == '-') {
            p = end + 1;
            b = strtol(p, &end, 10);
            if (end == p || errno || b < a || b >= CPU_SETSIZE) goto bad;
        }
        for (long c = a; c <= b; c++) {
            if (!CPU_ISSET((int)c, allowed)) {
                snprintf(why, whylen, "--sim-cpus: processor %ld is not one this process may use",
                         c);
                return -1;
            }
            CPU_SET((int)c, set);
        }
        if (*end == '\0') return 0;
        if (*end != ',') goto bad;
        p = end + 1;
    }
bad:
    snprintf(why, whylen, "--sim-cpus wants processor numbers like 1 or 0,2-3, not '%s'", list);
    return -1;
}
