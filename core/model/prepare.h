/* The relaxation of prepare.c, private to core/model. */
#ifndef RH_PREPARE_H
#define RH_PREPARE_H

#include "state.h"

int rh_relax(rh_sim *s, int max_iter, double ftol);

#endif
