/* A user's program against the installed librheod (tests/test_install.sh builds it once
 * with pkg-config and once with find_package(rheod)): prepare a dense sample, shear it at
 * a positive rate, and check what must hold.  Exit 0 when it does.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <math.h>
#include <stdio.h>

#include <rheod/error.h>
#include <rheod/sim.h>

#define CHECK(cond, ...)                                                                           \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            printf("FAIL: " __VA_ARGS__);                                                          \
            printf("\n");                                                                          \
            return 1;                                                                              \
        }                                                                                          \
    } while (0)

int main(void)
{
    char why[256] = "";
    rh_params p;
    rh_params_default(&p);
    CHECK(rh_params_set(&p, "n", "100", why, sizeof why) == 0, "set n: %s", why);
    CHECK(rh_params_set(&p, "phi", "0.86", why, sizeof why) == 0, "set phi: %s", why);
    CHECK(rh_params_set(&p, "phi", "2", why, sizeof why) == RH_ERANGE, "phi=2 is not refused");

    rh_sim *s = NULL;
    CHECK(rh_sim_new(&s, &p, why, sizeof why) == 0, "new: %s", why);
    CHECK(rh_sim_prepare(s, why, sizeof why) == 0, "prepare: %s", why);
    CHECK(rh_sim_prepared(s), "not prepared after prepare");
    const double gdot = 1e-2;
    CHECK(rh_sim_set_rate(s, gdot, why, sizeof why) == 0, "set rate: %s", why);

    /* a jammed sample sheared at a positive rate resists: sigma_xy = -P_xy > 0 on average
     * (sim.h's convention); the strain is the rate times the time */
    const int steps = 3000, skip = 1000;
    double sum = 0;
    for (int k = 0; k < steps; k++) {
        int rc = rh_sim_step(s);
        CHECK(rc == 0, "step %d: %d (%s)", k, rc, rh_sim_trouble(s));
        const rh_obs *o = rh_sim_obs(s);
        CHECK(isfinite(o->sxy) && isfinite(o->p) && isfinite(o->etot), "step %d: not finite", k);
        if (k >= skip) sum += o->sxy;
    }
    const rh_obs *o = rh_sim_obs(s);
    double mean = sum / (steps - skip);
    rh_view v;
    rh_sim_view(s, &v);
    for (long i = 0; i < v.n; i++)
        CHECK(isfinite(v.x[i]) && isfinite(v.y[i]) && v.x[i] >= 0 && v.x[i] < v.L && v.y[i] >= 0 &&
                  v.y[i] < v.L,
              "disk %ld outside the box", i);
    CHECK(o->step == steps, "step count %ld", o->step);
    CHECK(fabs(o->strain - gdot * o->time) < 1e-9 * (1 + o->strain), "strain %g, gdot t %g",
          o->strain, gdot * o->time);
    CHECK(mean > 0, "mean shear stress %g is not positive under positive shear", mean);
    CHECK(o->p > 0, "pressure %g is not positive in a jammed sample", o->p);
    printf("ok: N=%ld L=%.4f strain=%.4f <sigma_xy>=%.6g p=%.6g z=%.3f\n", v.n, v.L, o->strain,
           mean, o->p, o->z);
    rh_sim_free(s);
    return 0;
}
