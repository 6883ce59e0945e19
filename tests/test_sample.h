/* A prepared sample for the core tests: the paper's defaults with N, phi, zeta and the
 * seed given.  NULL (and the reason printed) when the core refuses. */
#ifndef RH_TEST_SAMPLE_H
#define RH_TEST_SAMPLE_H

#include <stdio.h>

#include "sim.h"

static inline rh_sim *ts_make(long n, double phi, double zeta, long seed)
{
    char why[256];
    rh_params p;
    rh_params_default(&p);
    p.n = n;
    p.phi = phi;
    p.zeta = zeta;
    p.seed = seed;
    rh_sim *s = NULL;
    if (rh_sim_new(&s, &p, why, sizeof why) < 0 || rh_sim_prepare(s, why, sizeof why) < 0) {
        printf("  make: %s\n", why);
        rh_sim_free(s);
        return NULL;
    }
    return s;
}

#endif
