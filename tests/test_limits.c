/* Dilute and Newtonian limits of the sheared suspension.
 *
 * 0. One disk (the infinitely dilute limit) released off the flow relaxes onto it exactly
 *    as the drag -zeta (v - gdot y e_x) prescribes.
 * 1. Dilute (phi = 0.10, N = 500, the paper's frictional model): the disks follow the
 *    affine flow: <|u|^2> / (gdot L)^2 is tiny, and the shear stress is tiny compared with
 *    the dense sample's at the same rate.
 * 2. Newtonian (phi = 0.70, the frictional model, N = 1000): sigma_xy / gdot is the same at
 *    gdot = 1e-2, 3e-3 and 1e-3, within the combined errors, with the drag raised to
 *    zeta = 1 so that the Stokes number m gdot / zeta stays below 0.01 over the decade.
 *    What was measured first (N = 500, strain 1.5-3 per rate):
 *      paper's zeta = 0.1: eta = 0.031 (1e-4, 3e-4), 0.035-0.045 (1e-3), 0.048 (3e-3),
 *      0.10-0.13 (1e-2): over 1e-3 ... 1e-2 the sample is NOT Newtonian (frictional
 *      thickening from sigma ~ 1e-4, as in the paper, plus inertia: St ~ 0.1 at 1e-2); the
 *      plateau lies below 3e-4, too slow for a test.  Frictionless (mu = 0) it is not
 *      reliable either: the viscosity drifts down over several strain units (ordering).
 *      zeta = 1: eta/zeta = 0.22-0.26 at 1e-2 ... 1e-3, i.e. the drag sets the viscosity.
 *    The stress of a 1000-disk sample fluctuates on strains of 1 and more (a transient of
 *    ~3 strain units after preparation, then plateaus of 0.2 vs 0.27 lasting a strain or
 *    two): block errors within one run underestimate the error.  So four independent
 *    samples are run (each: strain 3 at 1e-2, then the three rates in turn, two samples going
 *    down in rate and two up, so that a slow drift with strain does not pose as a rate
 *    dependence), and the error of each rate is the spread of the samples (not less than the
 *    block errors).  Measured: eta = 0.235 +- 0.008, 0.229 +- 0.005, 0.242 +- 0.015 at 1e-2,
 *    3e-3, 1e-3; flow exponent n = 0.99 +- 0.03 (the zeta = 0.1 control: n = 1.40).  The
 *    flow exponent must lie within 0.1 of 1, and every pair of rates within 3 errors.  The stress
 *    viscosity also equals the dissipation's, <Gamma> / (gdot^2 L^2), to 2% (energy balance).
 *    As a control that the comparison can fail, the paper's sample (zeta = 0.1) must change
 *    its sigma/gdot between 1e-3 and 1e-2 by many error bars. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "error.h"
#include "state.h"
#include "test_sample.h"
#include "testutil.h"

static char why[256];

typedef struct {
    double sxy, err, eta, eta_err, dv2, dv2_rel, p, z;
    int ok;
} result_t;

#define NBLOCK 8

/* Prepare a fresh sample (its own seed), shear through a transient, then measure sigma_xy
 * in NBLOCK consecutive blocks; the error is the standard error of the block means. */
static result_t run(double phi, double mu, double gdot, double dt, long seed, double transient,
                    double strain)
{
    result_t r = {0};
    rh_params p;
    rh_params_default(&p);
    p.n = 500;
    p.phi = phi;
    p.mu = mu;
    p.dt = dt;
    p.seed = seed;
    rh_sim *s = ts_make_sheared(&p, gdot, 1, why, sizeof why);
    if (!s) {
        printf("  setup: %s\n", why);
        return r;
    }
    clock_t c0 = clock();
    const long nt = lrint(transient / (gdot * dt)), nm = lrint(strain / (gdot * dt));
    const long per = nm / NBLOCK;
    for (long k = 0; k < nt; k++)
        if (rh_sim_step(s) < 0) {
            printf("  transient: %s\n", rh_sim_trouble(s));
            rh_sim_free(s);
            return r;
        }
    double blk[NBLOCK] = {0}, dv2 = 0, pr = 0, z = 0;
    for (long k = 0; k < per * NBLOCK; k++) {
        if (rh_sim_step(s) < 0) {
            printf("  measurement: %s\n", rh_sim_trouble(s));
            rh_sim_free(s);
            return r;
        }
        const rh_obs *o = rh_sim_obs(s);
        blk[k / per] += o->sxy;
        dv2 += o->dv2, pr += o->p, z += o->z;
    }
    double m = 0, v = 0;
    for (int b = 0; b < NBLOCK; b++)
        m += (blk[b] /= (double)per) / NBLOCK;
    for (int b = 0; b < NBLOCK; b++)
        v += (blk[b] - m) * (blk[b] - m) / (NBLOCK - 1);
    const double nsamp = (double)(per * NBLOCK);
    r.sxy = m;
    r.err = sqrt(v / NBLOCK);
    r.eta = m / gdot;
    r.eta_err = r.err / gdot;
    r.dv2 = dv2 / nsamp;
    r.dv2_rel = r.dv2 / (gdot * gdot * s->L * s->L);
    r.p = pr / nsamp;
    r.z = z / nsamp;
    r.ok = 1;
    printf("  phi=%.2f mu=%g gdot=%.0e dt=%g: sigma=%.4e +- %.2e  eta=%.5f +- %.5f  "
           "<u^2>/(gdot L)^2=%.2e  p=%.3e  z=%.2f  (%.1f s)\n",
           phi, mu, gdot, dt, r.sxy, r.err, r.eta, r.eta_err, r.dv2_rel, r.p, r.z,
           (double)(clock() - c0) / CLOCKS_PER_SEC);
    rh_sim_free(s);
    return r;
}

/* The infinitely dilute limit: one disk, no contacts.  Its velocity relative to the flow,
 * u = v - gdot y e_x, obeys m du/dt = -zeta u - m gdot u_y e_x (the flow it is dragged
 * towards changes as it moves in y), so with lambda = zeta/m
 *     u_y(t) = u_y0 e^{-lambda t},   u_x(t) = (u_x0 - gdot u_y0 t) e^{-lambda t}. */
static void test_single_disk(void)
{
    printf("one disk released off the flow\n");
    rh_params p;
    rh_params_default(&p);
    p.n = 1;
    p.phi = 0.01;
    rh_sim *s = NULL;
    const double gdot = 0.01, x0 = 4.0, y0 = 2.0, r0 = 0.5, ux0 = 0.1, uy0 = 0.05;
    const double vx0 = gdot * y0 + ux0;
    if (rh_sim_new(&s, &p, why, sizeof why) < 0 || rh_sim_set_rate(s, gdot, why, sizeof why) < 0 ||
        rh_sim_set_configuration(s, 8.0, &x0, &y0, &r0, &vx0, &uy0, NULL, why, sizeof why) < 0) {
        CHECK(0, "disk set up (%s)", why);
        rh_sim_free(s);
        return;
    }
    const double lam = p.zeta / s->mass[0];
    double worst = 0, yexp_err = 0;
    int bad = 0;
    for (long k = 1; k <= 4000 && !bad; k++) {
        bad = rh_sim_step(s) != 0;
        const double t = s->time, e = exp(-lam * t);
        const double ux = s->vx[0] - gdot * s->y[0], uy = s->vy[0];
        const double dux = ux - (ux0 - gdot * uy0 * t) * e, duy = uy - uy0 * e;
        worst = fmax(worst, hypot(dux, duy));
        /* and the position: y(t) = y0 + u_y0 (1 - e^{-lambda t}) / lambda */
        yexp_err = fmax(yexp_err, fabs(s->y[0] - (y0 + uy0 * (1 - e) / lam)));
    }
    printf("  lambda = zeta/m = %.4f; after t = %.0f: |u| = %.3g (from %.3g); worst |u - exact| "
           "%.2e, |y - exact| %.2e\n",
           lam, s->time, hypot(s->vx[0] - gdot * s->y[0], s->vy[0]), hypot(ux0, uy0), worst,
           yexp_err);
    CHECK(!bad, "4000 steps");
    CHECK(worst < 1e-5 * hypot(ux0, uy0) && yexp_err < 1e-5,
          "u(t) and y(t) follow the exact relaxation to the flow (%.2e, %.2e)", worst, yexp_err);
    rh_sim_free(s);
}

/* One sample for the Newtonian check: strain 3 at rates[0] after the preparation, then
 * each rate in turn, down the list or (up) up it (a transient tr[r], then st[r] of strain
 * in blocks of 0.5). */
static int newtonian_sample(long seed, int up, const double *rates, const double *tr,
                            const double *st, double *eta, double *berr)
{
    rh_params p;
    rh_params_default(&p);
    p.n = 1000;
    p.phi = 0.70;
    p.mu = 1.0;
    p.zeta = 1.0;
    p.dt = 0.05;
    p.seed = seed;
    rh_sim *s = ts_make_sheared(&p, rates[0], 1, why, sizeof why);
    if (!s) {
        printf("  setup: %s\n", why);
        return 0;
    }
    clock_t c0 = clock();
    int ok = 1;
    for (long k = 0; k < lrint(3.0 / (rates[0] * p.dt)) && ok; k++)
        ok = rh_sim_step(s) == 0;
    for (int q = 0; q < 3 && ok; q++) {
        const int r = up ? 2 - q : q; /* the order of the rates: down, or up */
        const double g = rates[r];
        rh_sim_set_rate(s, g, why, sizeof why);
        for (long k = 0; k < lrint(tr[r] / (g * p.dt)) && ok; k++)
            ok = rh_sim_step(s) == 0;
        const int nb = (int)lrint(st[r] / 0.5);
        const long per = lrint(0.5 / (g * p.dt));
        double b[16] = {0}, m = 0, v = 0, mg = 0;
        for (int i = 0; i < nb && ok; i++)
            for (long k = 0; k < per && ok; k++) {
                ok = rh_sim_step(s) == 0;
                const rh_obs *o = rh_sim_obs(s);
                b[i] += o->sxy / g / (double)per;
                mg += (o->diss_drag + o->diss_dashpot + o->diss_fric) / (g * g * s->L * s->L) /
                      (double)(per * nb);
            }
        for (int i = 0; i < nb; i++)
            m += b[i] / nb;
        for (int i = 0; i < nb; i++)
            v += (b[i] - m) * (b[i] - m) / (nb - 1);
        eta[r] = m;
        berr[r] = sqrt(v / nb);
        printf("  seed %ld gdot=%.0e: eta %.4f +- %.4f (blocks of strain 0.5); from the "
               "dissipation %.4f\n",
               seed, g, m, berr[r], mg);
        CHECK(ok && fabs(mg - m) < 0.02 * m,
              "seed %ld gdot=%.0e: stress and dissipation give the same viscosity (%.2e)", seed, g,
              (mg - m) / m);
    }
    if (!ok) printf("  seed %ld: %s\n", seed, rh_sim_trouble(s));
    printf("  seed %ld: %.1f s\n", seed, (double)(clock() - c0) / CLOCKS_PER_SEC);
    rh_sim_free(s);
    return ok;
}

/* The frictional control at phi=0.70, run once and shared by the cases that compare with it:
 * c3 at gdot 1e-3, c2 at 1e-2. */
static result_t c3, c2;

static void control(void)
{
    static int done;
    if (done) return;
    done = 1;
    printf("frictional control at phi=0.70 (dense reference, and a comparison that must fail)\n");
    c3 = run(0.70, 1.0, 1e-3, 0.02, 11, 0.5, 1.5);
    c2 = run(0.70, 1.0, 1e-2, 0.02, 12, 0.5, 1.5);
}

static void frictional_control(void)
{
    control();
    CHECK(c3.ok && c2.ok, "frictional runs completed");
    const double cs = sqrt(c3.eta_err * c3.eta_err + c2.eta_err * c2.eta_err);
    CHECK(c2.eta - c3.eta > 5 * cs,
          "frictional, phi=0.70: sigma/gdot rises from %.4f (1e-3) to %.4f (1e-2), %.1f combined "
          "errors: not Newtonian there (thickening), so the criterion below can fail",
          c3.eta, c2.eta, (c2.eta - c3.eta) / cs);
}

static void dilute(void)
{
    control();
    printf("dilute: phi=0.10\n");
    result_t d = run(0.10, 1.0, 1e-2, 0.02, 13, 0.3, 1.0);
    CHECK(d.ok, "dilute run completed");
    CHECK(d.dv2_rel < 1e-4, "phi=0.10: <|u|^2>/(gdot L)^2 = %.2e: the disks follow the flow",
          d.dv2_rel);
    CHECK(d.dv2_rel < 0.05 * c2.dv2_rel, "  (dense at the same rate: %.2e)", c2.dv2_rel);
    CHECK(fabs(d.sxy) < 0.01 * c2.sxy, "phi=0.10: sigma = %.2e, below 1%% of the dense %.2e", d.sxy,
          c2.sxy);
}

static void newtonian(void)
{
    control();
    printf("Newtonian: phi=0.70, mu=1, zeta=1, N=1000, four samples\n");
    const double rates[3] = {1e-2, 3e-3, 1e-3}, tr[3] = {0.5, 0.5, 0.5}, st[3] = {3.0, 2.5, 2.0};
    enum { NS = 4 };
    const long seeds[NS] = {2, 5, 21, 8};
    double eta[NS][3], berr[NS][3];
    int all = 1;
    /* half the samples go down in rate, half up: a slow drift of the structure with strain
     * (seen: ~10% over the sequence) then does not pose as a rate dependence */
    for (int q = 0; q < NS; q++)
        all &= newtonian_sample(seeds[q], q % 2, rates, tr, st, eta[q], berr[q]);
    CHECK(all, "Newtonian runs completed");
    double mean[3], err[3];
    for (int r = 0; r < 3; r++) {
        double m = 0, v = 0, b = 0;
        for (int q = 0; q < NS; q++)
            m += eta[q][r] / NS, b += berr[q][r] / NS;
        for (int q = 0; q < NS; q++)
            v += (eta[q][r] - m) * (eta[q][r] - m) / (NS - 1);
        mean[r] = m;
        err[r] = fmax(sqrt(v / NS), b / sqrt((double)NS));
        printf("  gdot=%.0e: eta = %.4f +- %.4f (samples", rates[r], m, err[r]);
        for (int q = 0; q < NS; q++)
            printf(" %.4f", eta[q][r]);
        printf("; spread %.4f, blocks %.4f)\n", sqrt(v / NS), b / sqrt((double)NS));
    }
    /* flow exponent over the decade: sigma ~ gdot^n */
    const double n_exp = 1.0 + log(mean[0] / mean[2]) / log(rates[0] / rates[2]);
    const double n_err = hypot(err[0] / mean[0], err[2] / mean[2]) / log(rates[0] / rates[2]);
    const double n_ctrl = 1.0 + log(c2.eta / c3.eta) / log(1e-2 / 1e-3);
    printf("  flow exponent n = %.3f +- %.3f (the zeta=0.1 control: %.3f)\n", n_exp, n_err, n_ctrl);
    CHECK(fabs(n_exp - 1.0) < 0.1 && fabs(n_ctrl - 1.0) > 0.2,
          "sigma ~ gdot^n with n = %.3f within 0.1 of 1 (the control's %.2f is not)", n_exp,
          n_ctrl);
    for (int a = 0; a < 3; a++)
        for (int b = a + 1; b < 3; b++) {
            double e = hypot(err[a], err[b]), dev = fabs(mean[a] - mean[b]) / e;
            CHECK(dev < 3.0, "eta(%.0e) = %.4f vs eta(%.0e) = %.4f: %.2f combined errors", rates[a],
                  mean[a], rates[b], mean[b], dev);
        }
    for (int r = 0; r < 3; r++)
        CHECK(mean[r] > 10 * err[r], "gdot=%.0e: sigma/gdot = %.4f positive, resolved to %.1f%%",
              rates[r], mean[r], 100 * err[r] / mean[r]);
}

static const tu_case cases[] = {TU_CASE(test_single_disk),
                                TU_CASE(frictional_control),
                                TU_CASE(dilute),
                                TU_CASE(newtonian),
                                {0}};

int main(int argc, char **argv)
{
    return tu_main(argc, argv, cases);
}
