/* The samples of the core tests, made one way.
 *
 *   ts_make(n, phi, zeta, seed)   the paper's defaults with N, phi, zeta and the seed given,
 *                                 prepared; NULL (and the reason printed) when the core refuses
 *   ts_make_p(&p, why, len)       the parameters p as the test adjusted them, prepared
 *   ts_make_sheared(&p, gdot, prepare, why, len)
 *                                 the same with the shear rate gdot set first, so that the
 *                                 preparation (when prepare is nonzero) starts the sample in the
 *                                 flow; prepare 0 leaves it unprepared, for tests that place
 *                                 the particles themselves
 * The last two return NULL with the reason in why, and print nothing: the caller says what it
 * was making.  Each sample is the caller's, freed with rh_sim_free. */
#ifndef RH_TEST_SAMPLE_H
#define RH_TEST_SAMPLE_H

#include <stdio.h>

#include "sim.h"

static inline rh_sim *ts_make_sheared(const rh_params *p, double gdot, int prepare, char *why,
                                      size_t whylen)
{
    rh_sim *s = NULL;
    if (rh_sim_new(&s, p, why, whylen) < 0 || rh_sim_set_rate(s, gdot, why, whylen) < 0 ||
        (prepare && rh_sim_prepare(s, why, whylen) < 0)) {
        rh_sim_free(s);
        return NULL;
    }
    return s;
}

static inline rh_sim *ts_make_p(const rh_params *p, char *why, size_t whylen)
{
    rh_sim *s = NULL;
    if (rh_sim_new(&s, p, why, whylen) < 0 || rh_sim_prepare(s, why, whylen) < 0) {
        rh_sim_free(s);
        return NULL;
    }
    return s;
}

static inline rh_sim *ts_make(long n, double phi, double zeta, long seed)
{
    char why[256];
    rh_params p;
    rh_params_default(&p);
    p.n = n;
    p.phi = phi;
    p.zeta = zeta;
    p.seed = seed;
    rh_sim *s = ts_make_p(&p, why, sizeof why);
    if (!s) printf("  make: %s\n", why);
    return s;
}

#endif
