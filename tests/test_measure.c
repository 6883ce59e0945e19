/* The measurement layer on real runs: in steady state the work done by the driving equals
 * the sum of the dissipation channels within error bars; without friction the frictional
 * channel is exactly zero; the energy budget integrated step by step closes; the stress
 * report's viscosity is its stress over its rate; checkpoint blobs round-trip. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "measure.h"
#include "testutil.h"

static rh_sim *make(double phi, double mu, double gdot, long n)
{
    rh_params p;
    rh_params_default(&p);
    p.n = n;
    p.phi = phi;
    p.mu = mu;
    char why[256];
    rh_sim *s;
    if (rh_sim_new(&s, &p, why, sizeof why) < 0 || rh_sim_prepare(s, why, sizeof why) < 0 ||
        rh_sim_set_rate(s, gdot, why, sizeof why) < 0) {
        printf("setup failed: %s\n", why);
        exit(2);
    }
    return s;
}

static void run(rh_sim *s, rh_meas *m, long steps)
{
    for (long k = 0; k < steps; k++) {
        if (rh_sim_step(s) < 0) {
            printf("unstable: %s\n", rh_sim_trouble(s));
            exit(2);
        }
        if (m) rh_meas_update(m, s);
    }
}

static void budget_case(double mu)
{
    const double gdot = 2e-3;
    rh_sim *s = make(0.80, mu, gdot, 300);
    rh_meas *m;
    CHECK(rh_meas_new(&m, 1 << 16) == 0, "meas allocated");
    run(s, NULL, lround(0.5 / (gdot * 0.01))); /* skip strain 0.5 */
    rh_meas_reset(m, s);
    run(s, m, lround(2.0 / (gdot * 0.01)));
    rh_energy_report e;
    rh_stress_report st;
    rh_meas_energy(m, s, &e);
    rh_meas_stress(m, s, &st);
    double diss = e.diss_drag.mean + e.diss_dashpot.mean + e.diss_fric.mean;
    double err = sqrt(pow(e.power.err, 2) + pow(e.diss_drag.err, 2) + pow(e.diss_dashpot.err, 2) +
                      pow(e.diss_fric.err, 2));
    CHECK(fabs(e.power.mean - diss) < 3 * err + 1e-3 * e.power.mean,
          "mu=%g: power %.5g = dissipation %.5g within 3 x %.3g", mu, e.power.mean, diss, err);
    /* the power's mean is gdot L^2 sigma_yx; sigma_xy differs by the mean torque only */
    rh_view w;
    rh_sim_view(s, &w);
    double w_stress = gdot * w.L * w.L * st.sxy.mean;
    CHECK(fabs(e.power.mean - w_stress) < 3 * (e.power.err + gdot * w.L * w.L * st.sxy.err),
          "mu=%g: power %.5g = gdot L^2 sigma %.5g", mu, e.power.mean, w_stress);
    double work = e.power.mean * (double)e.samples * 0.01;
    CHECK(fabs(e.budget) < 1e-3 * work, "mu=%g: budget closes to %.3g of the work %.4g", mu,
          e.budget / work, work);
    if (mu == 0)
        CHECK(e.diss_fric.mean == 0.0 && e.diss_fric.err == 0.0,
              "mu=0: frictional channel exactly zero");
    else
        CHECK(e.diss_fric.mean > 0.0, "mu=%g: friction dissipates (%.3g)", mu, e.diss_fric.mean);
    CHECK(fabs(st.eta - st.sxy.mean / gdot) < 1e-12 * fabs(st.eta), "eta = sigma/gdot (%.5g)",
          st.eta);
    CHECK(fabs(st.mu_eff.mean - st.sxy.mean / st.p.mean) < 1e-12, "mu_eff = sigma/p (%.4g)",
          st.mu_eff.mean);
    CHECK(st.samples == e.samples && fabs(st.strain - 2.0) < 1e-6, "window: %ld samples, strain %.6g",
          st.samples, st.strain);

    /* checkpoint blob: a copy continues exactly like the original */
    size_t len = rh_meas_blob_size(m);
    void *blob = malloc(len);
    rh_meas *m2;
    rh_meas_new(&m2, 1 << 16);
    CHECK(rh_meas_blob_save(m, blob, len) == 0 && rh_meas_blob_load(m2, blob, len) == 0,
          "blob round trip");
    CHECK(rh_meas_blob_load(m2, blob, len - 1) == RH_EIO, "truncated blob refused");
    run(s, NULL, 0);
    for (int k = 0; k < 100; k++) {
        run(s, NULL, 1);
        rh_meas_update(m, s);
        rh_meas_update(m2, s);
    }
    rh_stress_report a, b;
    rh_meas_stress(m, s, &a);
    rh_meas_stress(m2, s, &b);
    CHECK(memcmp(&a, &b, sizeof a) == 0, "restored accumulators continue bit for bit");
    free(blob);
    rh_meas_free(m2);
    rh_meas_free(m);
    rh_sim_free(s);
}

int main(void)
{
    budget_case(1.0);
    budget_case(0.0);
    return tu_finish("test_measure");
}
