/* Which processors the simulation thread may run on (rheod --sim-cpus). */
#ifndef RHD_AFFINITY_H
#define RHD_AFFINITY_H

#include <sched.h> /* cpu_set_t: the file that includes this defines _GNU_SOURCE first */
#include <stddef.h>

/* A list like "1" or "0,2-3" into *set; each processor must be in *allowed (the ones this
 * process may run on: sched_getaffinity).  0, or -1 with the reason in why. */
int rhd_cpus_parse(const char *list, const cpu_set_t *allowed, cpu_set_t *set, char *why,
                   size_t whylen);

#endif
