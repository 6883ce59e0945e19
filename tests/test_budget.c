/* The energy budget of the sheared sample closes (core/model/integrate.c, core/model/contact.c).
 *
 * In the frame of the flow, E = ekin + erot + eel obeys
 *     dE/dt = power - diss_drag - diss_dashpot - diss_fric   (+ P_arm, see below)
 * with power = -gdot (K_xy + W_yx).  Over a run, Delta E is compared with the integral of
 * the right-hand side: power, diss_drag and diss_dashpot are rates at the step's end and
 * are integrated by the trapezoid rule; diss_fric is the energy the Coulomb cap (and the
 * opening of contacts) removed during the step, divided by dt, so it is summed step by
 * step (a trapezoid would shift it by half a step and leave an O(dt) end term).  The
 * residual must shrink as dt^2 with veval=predict (dt when velocity-dependent forces see
 * LAMMPS's half-step velocities, veval=half).
 *
 * P_arm: with arm=granular (LAMMPS's pair granular) the torques use the arm R - delta/2
 * while the slip velocity uses the full radii R, so the contact does work on the spins that
 * no spring or dissipation term accounts for: P_arm = sum_contacts (delta/2)(w_i + w_j)
 * (n x F_t)_z.  The test computes it from the state and checks that it is what is missing;
 * the default arm=contact uses R - delta/2 for both and closes without it.
 *
 * N = 400, phi = 0.80, gdot = 1e-3, the paper's parameters (mu = 1, gamma_n = 0.1,
 * zeta = 0.1); each run is pre-sheared to strain 0.1 at dt = 0.02, then measured over
 * t = 20 at the dt under test (the same state for every dt). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim.h"
#include "state.h"
#include "test_sample.h"
#include "testutil.h"

typedef struct {
    double dE, power, drag, dash, fric, arm, gross, res;
    long nslide, ncontact, fric_nonzero;
} budget;

static double arm_power(const rh_sim *s)
{
    if (!s->nl.hx || s->p.arm != RH_ARM_GRANULAR) return 0.0;
    double P = 0;
    for (long i = 0; i < s->n; i++)
        for (long k = s->nl.start[i]; k < s->nl.start[i + 1]; k++) {
            long j = s->nl.nbr[k];
            double dx = s->x[i] - s->x[j], dy = s->y[i] - s->y[j];
            rh_le_image(s, &dx, &dy);
            double rs = s->rad[i] + s->rad[j], r2 = dx * dx + dy * dy;
            if (r2 >= rs * rs) continue;
            double r = sqrt(r2), nx = dx / r, ny = dy / r, delta = rs - r;
            double ftx = -s->p.kt * s->nl.hx[k], fty = -s->p.kt * s->nl.hy[k]; /* gamma_t = 0 */
            P += 0.5 * delta * (s->w[i] + s->w[j]) * (nx * fty - ny * ftx);
        }
    return P;
}

static void run(double mu, int arm, int veval, double dt, budget *b)
{
    rh_params p;
    rh_params_default(&p);
    p.n = 400;
    p.phi = 0.80;
    p.mu = mu;
    p.arm = arm;
    p.veval = veval;
    p.dt = 0.02;
    p.seed = 3;
    char why[256];
    rh_sim *s = ts_make_p(&p, why, sizeof why);
    if (!s || rh_sim_set_rate(s, 1e-3, why, sizeof why) < 0) {
        fprintf(stderr, "setup: %s\n", why);
        exit(2);
    }
    int rc = 0;
    for (int k = 0; k < 5000 && rc == 0; k++)
        rc = rh_sim_step(s);
    char v[64];
    snprintf(v, sizeof v, "%.17g", dt);
    if (rc < 0 || rh_sim_set_param(s, "dt", v, why, sizeof why) < 0 || rh_sim_step(s) < 0) {
        fprintf(stderr, "pre-shear: %s %s\n", why, rh_sim_trouble(s));
        exit(2);
    }
    const rh_obs *o = rh_sim_obs(s);
    memset(b, 0, sizeof *b);
    const double E0 = o->ekin + o->erot + o->eel;
    double pw0 = o->power, dg0 = o->diss_drag, ds0 = o->diss_dashpot, ar0 = arm_power(s);
    const long nst = lround(20.0 / dt);
    for (long k = 0; k < nst; k++) {
        if (rh_sim_step(s) < 0) {
            fprintf(stderr, "step: %s\n", rh_sim_trouble(s));
            exit(2);
        }
        double ar1 = arm_power(s);
        b->power += 0.5 * (pw0 + o->power) * dt;
        b->drag += 0.5 * (dg0 + o->diss_drag) * dt;
        b->dash += 0.5 * (ds0 + o->diss_dashpot) * dt;
        b->arm += 0.5 * (ar0 + ar1) * dt;
        b->fric += o->diss_fric * dt;
        b->fric_nonzero += o->diss_fric != 0.0;
        b->nslide += o->nslide;
        b->ncontact += o->ncontact;
        pw0 = o->power, dg0 = o->diss_drag, ds0 = o->diss_dashpot, ar0 = ar1;
    }
    b->dE = o->ekin + o->erot + o->eel - E0;
    b->gross = fabs(b->power) + b->drag + b->dash + b->fric;
    b->res = b->dE - (b->power - b->drag - b->dash - b->fric);
    rh_sim_free(s);
}

static double order_fit(const double *dt, const double *err, int n)
{
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (int i = 0; i < n; i++) {
        double lx = log(dt[i]), ly = log(fabs(err[i]));
        sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
    }
    return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

static const double DTS[3] = {0.02, 0.01, 0.005};

/* runs the three dt; returns the order of (residual - the arm channel if with_arm) */
static double series(const char *label, double mu, int arm, int veval, int with_arm, budget out[3],
                     double err[3])
{
    for (int k = 0; k < 3; k++) {
        run(mu, arm, veval, DTS[k], &out[k]);
        err[k] = out[k].res - (with_arm ? out[k].arm : 0.0);
        const budget *b = &out[k];
        printf("     %s dt=%-6g dE=% .6e power=%.6e drag=%.6e dashpot=%.6e fric=%.6e "
               "arm=% .3e | residual=% .3e%s\n",
               label, DTS[k], b->dE, b->power, b->drag, b->dash, b->fric, b->arm, err[k],
               with_arm ? " (arm channel included)" : "");
    }
    return order_fit(DTS, err, 3);
}

static void radius_predict(void)
{
    budget b[3];
    double err[3];
    double ord = series("mu=1 arm=radius predict", 1.0, RH_ARM_RADIUS, RH_VEVAL_PREDICT, 0, b, err);
    CHECK(fabs(err[1]) < 2e-5 * b[1].gross && ord > 1.8 && ord < 2.3 && b[1].nslide > 1000,
          "budget, mu=1, arm=radius, predict: residual %.2e of %.3e at dt=0.01, order %.2f "
          "(want 2; %.1f%% of contacts sliding)",
          err[1], b[1].gross, ord, 100.0 * (double)b[1].nslide / (double)b[1].ncontact);
}

static void radius_half(void)
{
    budget b[3];
    double err[3];
    double ord = series("mu=1 arm=radius half   ", 1.0, RH_ARM_RADIUS, RH_VEVAL_HALF, 0, b, err);
    CHECK(fabs(err[1]) < 1e-4 * b[1].gross && ord > 0.8 && ord < 1.3,
          "budget, mu=1, arm=radius, half: residual %.2e at dt=0.01, order %.2f (LAMMPS's "
          "half-step velocities in the dashpots and drag: want 1)",
          err[1], ord);
}

static void contact_predict(void)
{
    budget b[3];
    double err[3];
    double ord =
        series("mu=1 arm=contact predict", 1.0, RH_ARM_CONTACT, RH_VEVAL_PREDICT, 0, b, err);
    CHECK(fabs(err[1]) < 2e-5 * b[1].gross && ord > 1.8 && ord < 2.3,
          "budget, mu=1, arm=contact (default), predict: residual %.2e of %.3e at dt=0.01, "
          "order %.2f (want 2)",
          err[1], b[1].gross, ord);
}

static void granular_predict(void)
{
    budget b[3];
    double err[3];
    double ord =
        series("mu=1 arm=granular pred.", 1.0, RH_ARM_GRANULAR, RH_VEVAL_PREDICT, 1, b, err);
    CHECK(fabs(err[1]) < 2e-5 * b[1].gross && ord > 1.8 && ord < 2.3,
          "budget, mu=1, arm=granular, predict: closes once the arm channel is counted: "
          "residual %.2e at dt=0.01, order %.2f",
          err[1], ord);
    CHECK(fabs(b[2].arm) > 100 * fabs(err[2]),
          "arm=granular: the torque-arm/slip mismatch does work %.3e over t=20 (%.2e of the "
          "gross flow; without it the budget misses by %.3e at every dt)",
          b[2].arm, b[2].arm / b[2].gross, b[2].res);
}

static void frictionless(void)
{
    budget b[3];
    double err[3];
    double ord =
        series("mu=0 predict           ", 0.0, RH_ARM_CONTACT, RH_VEVAL_PREDICT, 0, b, err);
    long nz = b[0].fric_nonzero + b[1].fric_nonzero + b[2].fric_nonzero;
    long ns = b[0].nslide + b[1].nslide + b[2].nslide;
    CHECK(nz == 0 && ns == 0 && b[0].fric == 0.0, "mu=0: diss_fric and nslide exactly 0 at "
                                                  "every step");
    CHECK(fabs(err[1]) < 2e-5 * b[1].gross && ord > 1.8 && ord < 2.3,
          "budget, mu=0, predict: residual %.2e of %.3e at dt=0.01, order %.2f (want 2)", err[1],
          b[1].gross, ord);
}

static const tu_case cases[] = {TU_CASE(radius_predict),  TU_CASE(radius_half),
                                TU_CASE(contact_predict), TU_CASE(granular_predict),
                                TU_CASE(frictionless),    {0}};

int main(int argc, char **argv)
{
    return tu_main(argc, argv, cases);
}
