/* The Verlet list (neighbor.c), private to core/model: its build, when it is due, the
 * springs it carries, the buffers of the threads.  The list itself is rh_nlist (state.h). */
#ifndef RH_NEIGHBOR_H
#define RH_NEIGHBOR_H

#include "state.h"

int rh_nlist_alloc(rh_sim *s);
void rh_nlist_free(rh_nlist *nl);
int rh_nlist_build(rh_sim *s); /* sorts particles by cell, rebuilds, carries history */
int rh_nlist_needs_build(const rh_sim *s);
/* the same from a copy of what it reads (rh_nlist_due_now) and the largest displacement:
 * the threads of a step decide it each on its own from a copy made before the step, which
 * the rebuild then changes at will */
typedef struct {
    int every;
    long nbuild;
    double strain_since, rlist, r_large;
} rh_build_due;
rh_build_due rh_nlist_due_now(const rh_sim *s);
int rh_nlist_due(const rh_build_due *b, double dmax2);
int rh_nlist_history_enable(rh_sim *s, int on);
int rh_nlist_owners(rh_sim *s);                /* derives own[] when !own_ok */
int rh_nlist_scratch(rh_sim *s, int nthreads); /* buffers and team for nthreads threads */

#endif
