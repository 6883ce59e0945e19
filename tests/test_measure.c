/* The measurement layer on real runs: in steady state the work done by the driving equals
 * the sum of the dissipation channels within error bars; without friction the frictional
 * channel is exactly zero; the energy budget integrated step by step closes; the stress
 * report's viscosity is its stress over its rate; checkpoint blobs round-trip. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "measure.h"
#include "stats.h"
#include "test_sample.h"
#include "testutil.h"

static rh_sim *make(double phi, double mu, double gdot, long n)
{
    rh_params p;
    rh_params_default(&p);
    p.n = n;
    p.phi = phi;
    p.mu = mu;
    char why[256];
    rh_sim *s = ts_make_p(&p, why, sizeof why);
    if (!s || rh_sim_set_rate(s, gdot, why, sizeof why) < 0) {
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
    CHECK(st.samples == e.samples && fabs(st.strain - 2.0) < 1e-6,
          "window: %ld samples, strain %.6g", st.samples, st.strain);

    /* checkpoint blob: a copy continues exactly like the original */
    size_t len = rh_meas_blob_size(m);
    void *blob = malloc(len);
    rh_meas *m2;
    rh_meas_new(&m2, 1 << 16);
    CHECK(rh_meas_blob_save(m, blob, len) == 0 && rh_meas_blob_load(m2, blob, len) == 0,
          "blob round trip");
    CHECK(rh_meas_blob_load(m2, blob, len - 1) == RH_EIO, "truncated blob refused");

    /* A blob of version 3 (what checkpoints of the previous release hold: the same fixed
     * part without the two cross accumulators at its end) still loads; the means and their
     * own errors are the same, mu_eff's error falls back to the independent propagation
     * (larger, flagged unreliable) until the next reset. */
    {
        size_t series_bytes = 0;
        for (int i = 0; i < RH_SERIES_COUNT; i++)
            series_bytes += 16 + 16 * rh_meas_series_count(m, i);
        size_t fixed4 = len - 16 - series_bytes, fixed3 = fixed4 - 2 * sizeof(rh_block_cross);
        size_t len3 = 16 + fixed3 + series_bytes;
        unsigned char *b3 = malloc(len3);
        uint64_t hdr[2];
        memcpy(hdr, blob, sizeof hdr);
        CHECK(hdr[0] == 4, "blob version %llu", (unsigned long long)hdr[0]);
        hdr[0] = 3;
        memcpy(b3, hdr, sizeof hdr);
        memcpy(b3 + 16, (const char *)blob + 16, fixed3);
        memcpy(b3 + 16 + fixed3, (const char *)blob + 16 + fixed4, series_bytes);
        rh_meas *m3;
        rh_meas_new(&m3, 1 << 16);
        CHECK(rh_meas_blob_load(m3, b3, len3) == 0, "version 3 blob loads");
        rh_stress_report a3, b3r;
        rh_meas_stress(m, s, &a3);
        rh_meas_stress(m3, s, &b3r);
        double indep = fabs(a3.mu_eff.mean) *
                       sqrt(pow(a3.sxy.err / a3.sxy.mean, 2) + pow(a3.p.err / a3.p.mean, 2));
        printf("mu_eff %.5f: err %.3g from the joint series (block %ld, reliable %d), %.3g as "
               "if sxy and p were independent\n",
               a3.mu_eff.mean, a3.mu_eff.err, a3.mu_eff.block, a3.mu_eff.reliable, indep);
        CHECK(b3r.sxy.mean == a3.sxy.mean && b3r.sxy.err == a3.sxy.err && b3r.p.err == a3.p.err &&
                  b3r.mu_eff.mean == a3.mu_eff.mean,
              "version 3 blob: same means and errors");
        CHECK(fabs(b3r.mu_eff.err - indep) < 1e-12 * indep && !b3r.mu_eff.reliable,
              "version 3 blob: mu_eff err %.3g = independent propagation %.3g, unreliable",
              b3r.mu_eff.err, indep);
        CHECK(a3.mu_eff.err < indep, "joint mu_eff error %.3g below the independent %.3g",
              a3.mu_eff.err, indep);
        /* after a reset m3 accumulates exactly like a fresh accumulator */
        rh_meas *m4;
        rh_meas_new(&m4, 1 << 16);
        rh_meas_reset(m3, s);
        rh_meas_reset(m4, s);
        for (int k = 0; k < 300; k++) {
            run(s, NULL, 1);
            rh_meas_update(m3, s);
            rh_meas_update(m4, s);
        }
        rh_stress_report c4;
        rh_meas_stress(m3, s, &b3r);
        rh_meas_stress(m4, s, &c4);
        CHECK(b3r.mu_eff.err == c4.mu_eff.err && b3r.mu_eff.reliable == c4.mu_eff.reliable,
              "after a reset the joint error is back (%.3g = %.3g)", b3r.mu_eff.err, c4.mu_eff.err);
        rh_meas_free(m4);
        hdr[0] = 2;
        memcpy(b3, hdr, sizeof hdr);
        CHECK(rh_meas_blob_load(m3, b3, len3) == RH_EIO, "version 2 blob refused");
        free(b3);
        rh_meas_free(m3);
    }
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

static void budget_mu1(void)
{
    budget_case(1.0);
}

static void budget_mu0(void)
{
    budget_case(0.0);
}

static const tu_case cases[] = {TU_CASE(budget_mu1), TU_CASE(budget_mu0), {0}};

int main(int argc, char **argv)
{
    return tu_main(argc, argv, cases);
}
