/* The phase of the oscillation's analysis at coarse resolution (docs/rheometer-tests-
 * oscillation.md): rh_osc pairs the stress at the end of step k with the strain there,
 * theta_k = 2 pi k/M, while a viscous stress answers to the rate of step k, centred half a
 * step earlier.  For sigma_k = eta * rate_k (the rates rh_osc_rate drives) the analysis
 * must give exactly
 *   G'/G'' = tan(pi/M),   G''/(eta omega) = sin(2 pi/M)/(2 pi/M),
 * and an elastic stress sigma_k = G gamma_k gives G' = G, G'' = 0 at any M.  So the
 * apparent elasticity of a liquid is 0.2 G'' at the coarsest cycle (M = 16) and falls as
 * 1/M; the scripts' documentation quotes these numbers. */
#include <math.h>

#include "control.h"
#include "testutil.h"

#define PI 3.14159265358979323846

static void phases(void)
{
    static const long ms[] = {16, 17, 64, 1257};
    const double dt = 0.01, g0 = 0.01, eta = 0.3, gmod = 0.25;
    char why[200];
    for (size_t i = 0; i < sizeof ms / sizeof ms[0]; i++) {
        long m = ms[i];
        rh_osc v, e;
        double omega = 2 * PI / ((double)m * dt);
        CHECK(rh_osc_setup(&v, g0, omega, 3, 1, dt, why, sizeof why) == 0 && v.period == m,
              "M = %ld steps per cycle", m);
        rh_osc_setup(&e, g0, omega, 3, 1, dt, why, sizeof why);
        for (long k = 0; k < 3 * m; k++) {
            rh_osc_update(&v, eta * rh_osc_rate(&v, dt));
            /* the elastic stress at the end of the step about to be accounted:
             * rh_osc_strain gives the strain after o->done steps */
            e.done++;
            double s = gmod * rh_osc_strain(&e);
            e.done--;
            rh_osc_update(&e, s);
        }
        rh_osc_res rv, re;
        rh_osc_result(&v, &rv);
        rh_osc_result(&e, &re);
        double x = 2 * PI / (double)m;
        CHECK(fabs(rv.gp / rv.gpp - tan(PI / (double)m)) < 1e-12 &&
                  fabs(rv.gpp / (eta * v.omega) - sin(x) / x) < 1e-12,
              "viscous, M = %ld: G'/G'' = %.6f = tan(pi/M), G''/(eta omega) = %.6f = sinc", m,
              rv.gp / rv.gpp, rv.gpp / (eta * v.omega));
        CHECK(fabs(re.gp - gmod) < 1e-12 && fabs(re.gpp) < 1e-12 && re.i3 < 1e-10,
              "elastic, M = %ld: G' = %.15g, G'' = %.2g, I3/I1 = %.2g", m, re.gp, re.gpp, re.i3);
    }
}

static const tu_case cases[] = {TU_CASE(phases), {0}};

int main(int argc, char **argv)
{
    return tu_main(argc, argv, cases);
}
