/* Conservation laws of the integrator with the contact law (core/model/integrate.c, contact.c).
 *
 *  1. Elastic, frictionless, undriven (gamma_n = zeta = mu = gdot = 0), a jammed sample
 *     (phi = 0.85) with random velocities: the total energy ekin + erot + eel stays bounded
 *     over 1e5 steps, and its error is O(dt^2) (velocity Verlet).
 *  2. Total momentum sum m v is conserved to round-off without drag, also with friction
 *     and dashpots; angular momentum sum (r x m v + I w) of an isolated cluster in a large
 *     box is conserved to round-off with arm=contact (torque arms R_i - delta/2 add up to
 *     the distance r), not with arm=radius (they add up to r + delta).
 *  3. Determinism: two runs from the same parameters and seed agree bit for bit.
 * Random velocities are given through rh_sim_set_configuration (the prepared positions,
 * new velocities: it evaluates the forces again). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim.h"
#include "state.h"
#include "testutil.h"

static rh_sim *new_sim(const rh_params *p)
{
    rh_sim *s;
    char why[256];
    if (rh_sim_new(&s, p, why, sizeof why) < 0) {
        fprintf(stderr, "rh_sim_new: %s\n", why);
        exit(2);
    }
    return s;
}

static void prepare(rh_sim *s)
{
    char why[256];
    if (rh_sim_prepare(s, why, sizeof why) < 0) {
        fprintf(stderr, "prepare: %s\n", why);
        exit(2);
    }
}

static void step(rh_sim *s)
{
    if (rh_sim_step(s) < 0) {
        fprintf(stderr, "step: %s\n", rh_sim_trouble(s));
        exit(2);
    }
}

/* xorshift64*: uniform in [-0.5, 0.5) */
static double urand(unsigned long long *st)
{
    *st ^= *st >> 12, *st ^= *st << 25, *st ^= *st >> 27;
    return (double)((*st * 2685821657736338717ULL) >> 11) * 0x1.0p-53 - 0.5;
}

/* the sample's positions with random velocities (amplitude v) and spins (amplitude w) */
static void randomise(rh_sim *s, double L, double v, double w, unsigned long long seed)
{
    long n = s->n;
    double *b = malloc((size_t)n * 6 * sizeof *b);
    double *x = b, *y = b + n, *r = b + 2 * n, *vx = b + 3 * n, *vy = b + 4 * n, *ww = b + 5 * n;
    unsigned long long st = seed;
    for (long i = 0; i < n; i++) {
        x[i] = s->x[i], y[i] = s->y[i], r[i] = s->rad[i];
        vx[i] = v * urand(&st), vy[i] = v * urand(&st), ww[i] = w * urand(&st);
    }
    char why[256];
    if (rh_sim_set_configuration(s, L, x, y, r, vx, vy, ww, why, sizeof why) < 0) {
        fprintf(stderr, "set_configuration: %s\n", why);
        exit(2);
    }
    free(b);
}

static double etot(const rh_sim *s)
{
    const rh_obs *o = rh_sim_obs(s);
    return o->ekin + o->erot + o->eel;
}

/* ---- 1. energy -------------------------------------------------------------------------- */

static rh_params elastic_params(double dt)
{
    rh_params p;
    rh_params_default(&p);
    p.n = 150;
    p.phi = 0.85;
    p.gn = 0.0;
    p.zeta = 0.0;
    p.mu = 0.0;
    p.dt = dt;
    p.seed = 11;
    return p;
}

/* max |E(t) - E(0)| / E(0) over nst steps (E(0): after the first step, when all of rh_obs
 * is filled in); also the energies for the drift fit */
static double energy_run(double dt, long nst, double *drift, double *eel_frac)
{
    rh_params p = elastic_params(dt);
    rh_sim *s = new_sim(&p);
    prepare(s);
    randomise(s, s->L, 0.05, 0.0, 12345);
    step(s);
    const double E0 = etot(s);
    *eel_frac = rh_sim_obs(s)->eel / E0;
    double worst = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (long k = 1; k <= nst; k++) {
        step(s);
        double d = (etot(s) - E0) / E0, t = (double)k;
        worst = fmax(worst, fabs(d));
        sx += t, sy += d, sxx += t * t, sxy += t * d;
    }
    double nn = (double)nst;
    *drift = (nn * sxy - sx * sy) / (nn * sxx - sx * sx) * nn; /* fitted trend over the run */
    rh_sim_free(s);
    return worst;
}

static void test_energy(void)
{
    double drift, frac;
    double worst = energy_run(0.01, 100000, &drift, &frac);
    CHECK(worst < 1e-4 && fabs(drift) < 5e-5,
          "elastic frictionless N=150 phi=0.85, 1e5 steps at dt=0.01: max |dE|/E = %.2e, "
          "trend over the run %.1e (eel/E = %.2f)",
          worst, drift, frac);
    const double dts[3] = {0.02, 0.01, 0.005};
    double err[3];
    for (int k = 0; k < 3; k++)
        err[k] = energy_run(dts[k], lround(50.0 / dts[k]), &drift, &frac);
    double o1 = log2(err[0] / err[1]), o2 = log2(err[1] / err[2]);
    CHECK(o1 > 1.8 && o1 < 2.3 && o2 > 1.8 && o2 < 2.3,
          "energy error over t=50: %.2e, %.2e, %.2e at dt=0.02/0.01/0.005: orders %.2f, %.2f "
          "(want 2)",
          err[0], err[1], err[2], o1, o2);
}

/* ---- 2. momentum and angular momentum ----------------------------------------------- */

static void momentum(const rh_sim *s, double *px, double *py, double *scale)
{
    *px = *py = *scale = 0;
    for (long i = 0; i < s->n; i++) {
        *px += s->mass[i] * s->vx[i], *py += s->mass[i] * s->vy[i];
        *scale += s->mass[i] * hypot(s->vx[i], s->vy[i]);
    }
}

static void test_momentum(void)
{
    for (int fr = 0; fr < 2; fr++) {
        rh_params p = elastic_params(0.01);
        if (fr) p.mu = 1.0, p.gn = 0.1;
        rh_sim *s = new_sim(&p);
        prepare(s);
        randomise(s, s->L, 0.1, 0.2, 777);
        double px0, py0, sc;
        momentum(s, &px0, &py0, &sc);
        double worst = 0;
        long nsl = 0;
        for (int k = 0; k < 20000; k++) {
            step(s);
            double px, py, d;
            momentum(s, &px, &py, &d);
            worst = fmax(worst, hypot(px - px0, py - py0) / sc);
            nsl += rh_sim_obs(s)->nslide;
        }
        CHECK(worst < 1e-12 && (!fr || nsl > 0),
              "momentum without drag (%s): |P(t) - P(0)| / sum m|v| <= %.1e over 2e4 steps",
              fr ? "mu=1, gamma_n=0.1, sliding contacts" : "elastic, frictionless", worst);
        rh_sim_free(s);
    }
}

/* An isolated jammed cluster in a box 60 wide: disks of a prepared sample within 3.2 of
 * its centre, random velocities and spins. */
static double angular_run(int arm, double *scale, long *ncontact)
{
    rh_params q = elastic_params(0.01);
    q.n = 64;
    rh_sim *src = new_sim(&q);
    prepare(src);
    const double c = 0.5 * src->L, L = 60.0, C = 0.5 * L;
    double x[64], y[64], r[64], vx[64], vy[64], w[64];
    long n = 0;
    unsigned long long st = 99;
    for (long i = 0; i < src->n; i++) {
        double dx = src->x[i] - c, dy = src->y[i] - c;
        if (hypot(dx, dy) > 3.2) continue;
        x[n] = C + dx, y[n] = C + dy, r[n] = src->rad[i];
        vx[n] = 0.1 * urand(&st), vy[n] = 0.1 * urand(&st), w[n] = 0.4 * urand(&st);
        n++;
    }
    rh_sim_free(src);
    rh_params p = q;
    p.n = n;
    p.mu = 1.0;
    p.gn = 0.1;
    p.arm = arm;
    rh_sim *s = new_sim(&p);
    char why[256];
    if (rh_sim_set_configuration(s, L, x, y, r, vx, vy, w, why, sizeof why) < 0) {
        fprintf(stderr, "set_configuration: %s\n", why);
        exit(2);
    }
    /* about the box centre; I = inertia m R^2 */
    double l0 = 0, worst = 0;
    *ncontact = 0;
    for (int k = 0; k <= 3000; k++) {
        if (k) step(s);
        double l = 0, sc = 0;
        for (long i = 0; i < s->n; i++) {
            double m = s->mass[i], I = p.inertia * m * s->rad[i] * s->rad[i];
            double a = m * ((s->x[i] - C) * s->vy[i] - (s->y[i] - C) * s->vx[i]);
            l += a + I * s->w[i];
            sc += fabs(a) + fabs(I * s->w[i]);
            if (fabs(s->x[i] - C) > 20 || fabs(s->y[i] - C) > 20) {
                fprintf(stderr, "cluster reached the box edge\n");
                exit(2);
            }
        }
        if (k == 0) l0 = l, *scale = sc;
        worst = fmax(worst, fabs(l - l0));
        if (k) *ncontact += rh_sim_obs(s)->ncontact;
    }
    rh_sim_free(s);
    return worst;
}

static void test_angular(void)
{
    double sc_c, sc_r;
    long nc_c, nc_r;
    double dl_c = angular_run(RH_ARM_CONTACT, &sc_c, &nc_c);
    double dl_r = angular_run(RH_ARM_RADIUS, &sc_r, &nc_r);
    CHECK(dl_c < 1e-12 * sc_c && nc_c > 3000,
          "isolated cluster, mu=1, arm=contact: angular momentum kept to %.1e of %.3e over "
          "3000 steps (%ld contact-steps)",
          dl_c, sc_c, nc_c);
    CHECK(dl_r > 1e4 * dl_c && dl_r > 1e-9 * sc_r,
          "arm=radius does not conserve it (torque arms add up to r + delta): |dL| = %.1e of "
          "%.3e",
          dl_r, sc_r);
}

/* ---- 3. determinism ------------------------------------------------------------------- */

typedef struct {
    rh_obs obs;
    double *buf; /* x, y, vx, vy, w of the slots, then the springs */
    long n, npairs;
    long *tag;
} snap;

static void run_snap(long seed, snap *out)
{
    rh_params p;
    rh_params_default(&p);
    p.n = 200;
    p.phi = 0.8;
    p.seed = seed;
    rh_sim *s = new_sim(&p);
    prepare(s);
    char why[128];
    rh_sim_set_rate(s, 0.01, why, sizeof why);
    for (int k = 0; k < 3000; k++)
        step(s);
    long n = s->n, np = s->nl.npairs;
    out->obs = *rh_sim_obs(s);
    out->n = n, out->npairs = np;
    out->buf = malloc((size_t)(5 * n + 2 * np) * sizeof(double));
    out->tag = malloc((size_t)n * sizeof(long));
    const double *arr[5] = {s->x, s->y, s->vx, s->vy, s->w};
    for (int a = 0; a < 5; a++)
        memcpy(out->buf + a * n, arr[a], (size_t)n * sizeof(double));
    memcpy(out->buf + 5 * n, s->nl.hx, (size_t)np * sizeof(double));
    memcpy(out->buf + 5 * n + np, s->nl.hy, (size_t)np * sizeof(double));
    memcpy(out->tag, s->tag, (size_t)n * sizeof(long));
    rh_sim_free(s);
}

static int snap_same(const snap *a, const snap *b)
{
    return a->n == b->n && a->npairs == b->npairs && memcmp(&a->obs, &b->obs, sizeof a->obs) == 0 &&
           memcmp(a->tag, b->tag, (size_t)a->n * sizeof(long)) == 0 &&
           memcmp(a->buf, b->buf, (size_t)(5 * a->n + 2 * a->npairs) * sizeof(double)) == 0;
}

static void test_determinism(void)
{
    snap a, b, c;
    run_snap(5, &a);
    run_snap(5, &b);
    run_snap(6, &c);
    CHECK(snap_same(&a, &b),
          "determinism: two sheared frictional runs (seed 5, 3000 steps) agree bit for bit in "
          "positions, velocities, spins, springs and every observable (sxy = %.6e)",
          a.obs.sxy);
    CHECK(!snap_same(&a, &c) && a.obs.sxy != c.obs.sxy,
          "determinism check can fail: seed 6 differs (sxy = %.6e)", c.obs.sxy);
    free(a.buf), free(b.buf), free(c.buf);
    free(a.tag), free(b.tag), free(c.tag);
}

static const tu_case cases[] = {TU_CASE(test_energy),
                                TU_CASE(test_momentum),
                                TU_CASE(test_angular),
                                TU_CASE(test_determinism),
                                {0}};

int main(int argc, char **argv)
{
    return tu_main(argc, argv, cases);
}
