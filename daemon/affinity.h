/* Which processors the simulation thread may run on (rheod --sim-cpus). */
#ifndef RHD_AFFINITY_H
#define RHD_AFFINITY_H

#include <sched.h> /* cpu_set_t: the file that includes this defines _GNU_SOURCE first */
#include <stddef.h>

/* A list like "1" or "0,2-3" into *set; each processor must be one this process may run
 * on now.  0, or -1 with the reason in why. */
int rhd_cpus_parse(const char *list, cpu_set_t *set, char *why, size_t whylen);

#endif
