/* A small team of threads for the time step (core/model/integrate.c, core/model/contact.c).
 *
 * Why not OpenMP's parallel regions: a step at N=4900 takes about 40 us with two threads,
 * and on the machines rheod runs on (2-core VMs) libgomp needs 6-14 us to start and join a
 * region and 2-6 us per barrier, against 0.2-0.3 us for a barrier that spins on one shared
 * counter (docs/performance.md).  The team's threads live as long as the sample, spin for
 * the next piece of work for a while (about a millisecond, so a running sample hands its
 * steps over at the cost of one cache line) and then sleep on a condition variable, so an
 * idle daemon burns no processor.
 *
 * Work is given as fn(arg, tid, nth), run by all nth threads (the caller is thread 0) and
 * returning when all are done; inside it rh_team_barrier() makes the threads wait for each
 * other.  Which thread does what is fixed by tid, so the results do not depend on timing. */
#ifndef RH_TEAM_H
#define RH_TEAM_H

typedef struct rh_team rh_team;

/* nthreads >= 2 (the caller and nthreads - 1 workers).  0 or RH_ENOMEM. */
int rh_team_new(rh_team **out, int nthreads);
void rh_team_free(rh_team *t);
int rh_team_size(const rh_team *t);
void rh_team_run(rh_team *t, void (*fn)(void *arg, int tid, int nth), void *arg);
void rh_team_barrier(rh_team *t);

#endif
