/* The contact forces (contact.c), private to core/model. */
#ifndef RH_CONTACT_H
#define RH_CONTACT_H

#include "state.h"

/* contact.c: evaluates contact forces and torques into fx/fy/tq (which it zeroes first)
 * and fills the contact parts of s->obs. */
void rh_contact_forces(rh_sim *s);
/* The same in parts, for a caller that runs its own team's work (core/model/team.h): part q of
 * np = nl.nparts (the pairs the slots rh_part_slot(q) .. rh_part_slot(q + 1) own) into
 * fx/fy/tq on its own slots and into its buffer nl.tforce + 3 n q on the others, which it
 * zeroes first (with np = 1 all are its own), and its sums into acc[q]; the caller adds
 * the buffers onto each part's slots with rh_contact_sum() once all parts are done, and
 * rh_contact_finish() makes the observables of acc[0 .. np), in part order.  nl.own must
 * be valid (own_ok). */
typedef struct rh_cacc {
    _Alignas(64) double wxx; /* whole cache lines: each part's written by its thread */
    double wyy, wxy, wyx, eel, ddash, dfric, maxov;
    long nc, ns;
} rh_cacc;
int rh_contact_threads(const rh_sim *s); /* threads of the step now: 1 or nl.nscr */
void rh_contact_part(rh_sim *s, int q, int np, double dth, rh_cacc *acc);
void rh_contact_finish(rh_sim *s, const rh_cacc *acc, int np);
/* fx/fy/tq on the slots of part q of np > 1: the other parts' buffers added, in part order. */
void rh_contact_sum(rh_sim *s, int q, int np);
/* The same at a state set from outside (prepare, set-phi, a given configuration): the
 * springs are taken as they are, without a step's increment (as LAMMPS's setup). */
void rh_contact_forces_setup(rh_sim *s);

#endif
