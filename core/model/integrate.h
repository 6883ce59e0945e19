/* The step (integrate.c), private to core/model. */
#ifndef RH_INTEGRATE_H
#define RH_INTEGRATE_H

#include "state.h"

/* Observables of the present state outside a step (after prepare, set-phi, a given
 * configuration, a load): the contact parts are those rh_contact_forces_setup() left. */
void rh_obs_refresh(rh_sim *s);
/* One step of the sample (rh_sim_step's, sim.c): the integrator's header comment. */
int rh_integrate_step(rh_sim *s);

#endif
