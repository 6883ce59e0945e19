/* Physics of the contact law (core/model/contact.c) against analytic results.
 *
 *  1. Head-on collision of two disks: coefficient of restitution and contact duration of
 *     the linear spring-dashpot, m_eff x'' = -k_n x - gamma x', omega0^2 = k_n/m_eff,
 *     beta = gamma/(2 m_eff), t_c = pi/sqrt(omega0^2 - beta^2), e = exp(-beta t_c), with
 *     gamma = gamma_n (dashpot=plain) or gamma_n m_eff (dashpot=reduced); convergence in dt
 *     for veval=predict (2nd order) and veval=half (1st order).
 *  2. A frictional pair held in contact (sticking spring, dashpot on): order of convergence
 *     of the trajectory, by Richardson differences.
 *  3. Imposed sliding: the tangential force follows k_t * displacement up to mu F_n, then
 *     stays at mu F_n; the frictional dissipation is mu F_n times the slip; torques are
 *     -a (n x F_t) with the arm a = R - delta/2 or R; slip driven by rotation.
 *  4. The spring stays in the tangent plane, with its length, when a pair rotates rigidly
 *     (spring=project: it is projected, |xi| cos(dtheta) per step, the loss dissipated).
 *  5. mu = 0 keeps no springs and has no tangential channel at all.
 * State is set through core/model/state.h where the public API has no way to do it. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "contact.h"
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

static void place(rh_sim *s, double L, const double *x, const double *y, const double *rad,
                  const double *vx, const double *vy, const double *w)
{
    char why[256];
    if (rh_sim_set_configuration(s, L, x, y, rad, vx, vy, w, why, sizeof why) < 0) {
        fprintf(stderr, "set_configuration: %s\n", why);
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

static long slot_of(const rh_sim *s, long tag)
{
    for (long i = 0; i < s->n; i++)
        if (s->tag[i] == tag) return i;
    fprintf(stderr, "tag %ld not found\n", tag);
    exit(2);
}

static rh_params pair_params(void)
{
    rh_params p;
    rh_params_default(&p);
    p.n = 2;
    p.zeta = 0.0;
    return p;
}

/* least-squares slope of log|e| against log dt */
static double order_fit(const double *dt, const double *err, int n)
{
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (int i = 0; i < n; i++) {
        double lx = log(dt[i]), ly = log(fabs(err[i]));
        sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
    }
    return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

/* ---- 1. head-on collision ------------------------------------------------------------ */

static const double R1 = 0.5, R2 = 0.7, V0 = 0.1, LBOX = 40.0;

/* Two disks approach along x with relative speed V0 and zero total momentum; contact
 * begins `phase` of a step after a step boundary.  The contact times are read off the
 * free flights before and after (exact lines: the force vanishes at both ends of those
 * steps), e from the outgoing relative velocity. */
static void collide(const rh_params *p0, double dt, double phase, double *e, double *tc,
                    double *maxspring)
{
    rh_params p = *p0;
    p.dt = dt;
    rh_sim *s = new_sim(&p);
    const double m1 = M_PI * R1 * R1, m2 = M_PI * R2 * R2; /* disc masses, rho = 1 */
    const double g0 = V0 * (10.0 + phase) * dt;            /* initial gap */
    double x[2] = {0.5 * LBOX - 0.5 * (R1 + R2 + g0), 0.5 * LBOX + 0.5 * (R1 + R2 + g0)};
    double y[2] = {0.5 * LBOX, 0.5 * LBOX}, rad[2] = {R1, R2};
    double vx[2] = {V0 * m2 / (m1 + m2), -V0 * m1 / (m1 + m2)}, vy[2] = {0, 0};
    place(s, LBOX, x, y, rad, vx, vy, NULL);
    double tprev = 0.0, dprev = -g0, ton = -1.0;
    int in = 0;
    *e = *tc = NAN;
    *maxspring = 0.0;
    for (long it = 0; it < 100000; it++) {
        step(s);
        long a = slot_of(s, 0), b = slot_of(s, 1);
        double d = R1 + R2 - (s->x[b] - s->x[a]), t = s->time;
        if (s->nl.hx)
            for (long k = 0; k < s->nl.npairs; k++) {
                double h = fabs(s->nl.hx[k]) + fabs(s->nl.hy[k]) + fabs(s->w[0]) + fabs(s->w[1]);
                if (h > *maxspring) *maxspring = h;
            }
        if (!in && d > 0) {
            in = 1;
            ton = tprev + dt * (-dprev) / (d - dprev);
        } else if (in && d <= 0) {
            double vsep = s->vx[b] - s->vx[a];
            *tc = t + d / vsep - ton;
            *e = vsep / V0;
            break;
        }
        tprev = t, dprev = d;
    }
    rh_sim_free(s);
}

static void test_head_on(void)
{
    const double m1 = M_PI * R1 * R1, m2 = M_PI * R2 * R2, meff = m1 * m2 / (m1 + m2);
    const double dts[] = {0.04, 0.02, 0.01, 0.005, 0.0025, 0.00125};
    const int ndt = 6, K = 8;
    static const char *dp_name[] = {"plain", "reduced"}, *ve_name[] = {"predict", "half"};
    for (int dp = 0; dp < 2; dp++)
        for (int ve = 0; ve < 2; ve++) {
            rh_params p = pair_params();
            p.mu = 0.0;
            p.gn = 0.1;
            p.dashpot = dp;
            p.veval = ve;
            const double gam = dp == RH_DASHPOT_REDUCED ? p.gn * meff : p.gn;
            const double w02 = p.kn / meff, beta = gam / (2 * meff);
            const double tc0 = M_PI / sqrt(w02 - beta * beta), e0 = exp(-beta * tc0);
            /* the dashpot force jumps at both ends of the contact (delta = 0, v_n != 0): a
             * fixed step samples each jump with an error up to half a step's impulse, so e
             * is only first order, with a phase-dependent sign; the bound below is that
             * sampling error, gamma (1 + e) dt / (2 m_eff), plus a second-order slack */
            double etc[6], ee[6], worst_ratio = 0;
            for (int k = 0; k < ndt; k++) {
                double em = 0, tm = 0;
                for (int q = 0; q < K; q++) {
                    double e, tc, ms;
                    collide(&p, dts[k], (q + 0.5) / K, &e, &tc, &ms);
                    em += e / K, tm += tc / K;
                    double bound = gam * (1 + e0) * dts[k] / (2 * meff) + 0.5 * dts[k] * dts[k];
                    double r = fabs(e - e0) / bound;
                    if (r > worst_ratio) worst_ratio = r;
                }
                etc[k] = tm - tc0, ee[k] = em - e0;
            }
            double ord_tc = order_fit(dts, etc, ndt), ord_e = order_fit(dts, ee, ndt);
            printf("     head-on %s/%s: e0=%.8f tc0=%.8f\n", dp_name[dp], ve_name[ve], e0, tc0);
            for (int k = 0; k < ndt; k++)
                printf("       dt=%-8g e-e0=% .3e  tc-tc0=% .3e\n", dts[k], ee[k], etc[k]);
            CHECK(worst_ratio <= 1.0,
                  "head-on %s/%s: |e - e0| within the dashpot-jump sampling bound at every dt "
                  "and phase (worst %.2f of it)",
                  dp_name[dp], ve_name[ve], worst_ratio);
            CHECK(fabs(ee[ndt - 1]) < 3e-5,
                  "head-on %s/%s: phase-averaged e = e0 to %.1e at dt=%g (order %.2f, noisy)",
                  dp_name[dp], ve_name[ve], ee[ndt - 1], dts[ndt - 1], ord_e);
            if (ve == RH_VEVAL_PREDICT)
                CHECK(ord_tc > 1.9 && ord_tc < 2.15 && fabs(etc[ndt - 1]) < 1e-6,
                      "head-on %s/predict: contact duration converges at order %.3f (want 2), "
                      "error %.2e at dt=%g",
                      dp_name[dp], ord_tc, etc[ndt - 1], dts[ndt - 1]);
            else
                CHECK(ord_tc > 0.9 && ord_tc < 1.15 && fabs(etc[ndt - 1]) < 3e-4,
                      "head-on %s/half: contact duration converges at order %.3f (LAMMPS's "
                      "half-step velocities: want 1), error %.2e at dt=%g",
                      dp_name[dp], ord_tc, etc[ndt - 1], dts[ndt - 1]);
        }

    /* elastic: no jump (the spring force is continuous at delta = 0): e = 1, t_c = pi/omega0
     * at second order in both modes */
    for (int ve = 0; ve < 2; ve++) {
        rh_params p = pair_params();
        p.mu = 0.0;
        p.gn = 0.0;
        p.veval = ve;
        const double tc0 = M_PI * sqrt(meff / p.kn);
        double et[6], emax = 0;
        for (int k = 0; k < ndt; k++) {
            double e, tc, ms;
            collide(&p, dts[k], 0.3, &e, &tc, &ms);
            et[k] = tc - tc0;
            if (dts[k] <= 0.01 && fabs(e - 1) > emax) emax = fabs(e - 1);
        }
        double ord = order_fit(dts, et, ndt);
        CHECK(emax < 2e-5 && ord > 1.9 && ord < 2.1,
              "elastic head-on (%s): |e - 1| <= %.1e for dt <= 0.01, t_c = pi sqrt(m_eff/k_n) "
              "at order %.3f",
              ve_name[ve], emax, ord);
    }

    /* mu = 1 without tangential motion: identical to mu = 0, springs and spins stay zero */
    {
        rh_params p = pair_params();
        p.mu = 0.0;
        p.gn = 0.1;
        double e0, tc0, e, tc, ms;
        collide(&p, 0.01, 0.3, &e0, &tc0, &ms);
        p.mu = 1.0;
        collide(&p, 0.01, 0.3, &e, &tc, &ms);
        /* n = dx/|dx| is +-1 only to an ulp: the slip, hence the spring, is round-off */
        CHECK(ms < 1e-15 && fabs(e - e0) < 1e-13 && fabs(tc - tc0) < 1e-12,
              "head-on with mu=1: spring and spin stay 0 to round-off (%.1e), e and t_c equal "
              "mu=0's (%.1e, %.1e)",
              ms, e - e0, tc - tc0);
    }
}

/* ---- 2. frictional pair held in contact --------------------------------------------- */

/* A pair starting at overlap 0.05 at rest in the normal direction stays in contact for
 * ~1.1 time units; with mu = 1000 it sticks.  variant 0: relative tangential velocity and
 * spins at t = 0, springs start at zero; variant 1: no slip at t = 0, a preset spring. */
static void pair_run(int veval, double dt, int variant, double out[6])
{
    rh_params p = pair_params();
    p.mu = 1000.0;
    p.gn = 0.1;
    p.veval = veval;
    p.dt = dt;
    rh_sim *s = new_sim(&p);
    const double L = 40, d0 = R1 + R2 - 0.05;
    double x[2] = {L / 2, L / 2 + d0 * 0.8}, y[2] = {L / 2, L / 2 + d0 * 0.6}, rad[2] = {R1, R2};
    double vx[2] = {0, 0}, vy[2] = {0, 0}, w[2] = {0, 0};
    if (variant == 0) vx[0] = -0.012, vy[0] = 0.016, vx[1] = 0.006, vy[1] = -0.008, w[0] = 0.05;
    place(s, L, x, y, rad, vx, vy, w);
    if (variant == 1) { /* spring along the tangent (n = (0.8, 0.6)), then the forces again */
        if (s->nl.npairs != 1) exit(2);
        double sg = s->tag[0] == 0 ? 1.0 : -1.0; /* hx: displacement of slot 0 rel. slot 1 */
        s->nl.hx[0] = sg * 0.03 * 0.6, s->nl.hy[0] = -sg * 0.03 * 0.8;
        rh_contact_forces(s); /* zero velocities: no increment */
    }
    long nst = lround(0.8 / dt);
    for (long i = 0; i < nst; i++)
        step(s);
    long a = slot_of(s, 0), b = slot_of(s, 1);
    out[0] = s->x[a], out[1] = s->y[a], out[2] = s->x[b], out[3] = s->y[b];
    out[4] = s->w[a], out[5] = s->w[b];
    rh_sim_free(s);
}

static void test_pair_order(void)
{
    static const char *ve_name[] = {"predict", "half"};
    for (int variant = 0; variant < 2; variant++)
        for (int ve = 0; ve < 2; ve++) {
            double prev[6] = {0}, dts[5], dif[5];
            int n = 0;
            for (int k = 0; k < 6; k++) {
                double dt = 0.02 / (1 << k), o[6];
                pair_run(ve, dt, variant, o);
                if (k > 0) {
                    double d = 0;
                    for (int q = 0; q < 6; q++)
                        d += fabs(o[q] - prev[q]);
                    dts[n] = dt, dif[n] = d, n++;
                }
                memcpy(prev, o, sizeof o);
            }
            double ord = order_fit(dts + 2, dif + 2, n - 2);
            printf("     sticking pair (%s, %s): |x_dt - x_dt/2| =", ve_name[ve],
                   variant ? "preset spring" : "initial slip");
            for (int k = 0; k < n; k++)
                printf(" %.2e", dif[k]);
            printf("\n");
            if (ve == RH_VEVAL_PREDICT)
                CHECK(ord > 1.9 && ord < 2.1,
                      "sticking pair with dashpot (predict, %s): trajectory converges at "
                      "order %.3f (want 2)",
                      variant ? "preset spring" : "slip at t=0", ord);
            else
                CHECK(ord > 0.9 && ord < 1.2,
                      "sticking pair with dashpot (half, %s): trajectory converges at order "
                      "%.3f (LAMMPS's half-step dashpot: want 1)",
                      variant ? "preset spring" : "slip at t=0", ord);
        }
}

/* ---- 3. imposed sliding -------------------------------------------------------------- */

/* Disk 0 (R1) to the right of disk 1 (R2) at overlap DEL, n = +x (from 1 to 0).  Each step
 * the test re-imposes the velocities (and spins), puts the disks where the drift will carry
 * them back to their places, and zeroes the stored forces so the kicks change nothing: the
 * contact sees a fixed geometry and a constant slip. */
typedef struct {
    double fx, fy, t0, t1, dfric, nslide;
} slide_rec;

static const double DEL = 0.05;

static void slide_run(int arm, int veval, double dt, double mu, const double v0[2],
                      const double v1[2], const double w01[2], long nst, slide_rec *rec)
{
    rh_params p = pair_params();
    p.mu = mu;
    p.gn = 0.1;
    p.arm = arm;
    p.veval = veval;
    p.dt = dt;
    rh_sim *s = new_sim(&p);
    const double L = 20;
    const double X[2] = {L / 2 + R1 + R2 - DEL, L / 2}, Y[2] = {L / 2, L / 2};
    double rad[2] = {R1, R2}, vx[2] = {v0[0], v1[0]}, vy[2] = {v0[1], v1[1]};
    double w[2] = {w01[0], w01[1]};
    place(s, L, X, Y, rad, vx, vy, w);
    for (long it = 0; it < nst; it++) {
        for (long i = 0; i < 2; i++) {
            long t = s->tag[i];
            s->vx[i] = t ? v1[0] : v0[0], s->vy[i] = t ? v1[1] : v0[1];
            s->w[i] = w01[t];
            s->x[i] = X[t] - s->vx[i] * dt, s->y[i] = Y[t] - s->vy[i] * dt;
            s->fx[i] = s->fy[i] = s->tq[i] = 0.0;
            s->ax[i] = s->ay[i] = 0.0;
        }
        step(s);
        long a = slot_of(s, 0), b = slot_of(s, 1);
        const rh_obs *o = rh_sim_obs(s);
        rec[it].fx = s->fx[a], rec[it].fy = s->fy[a];
        rec[it].t0 = s->tq[a], rec[it].t1 = s->tq[b];
        rec[it].dfric = o->diss_fric;
        rec[it].nslide = (double)o->nslide;
        if (fabs(s->fx[a] + s->fx[b]) > 1e-15 || fabs(s->fy[a] + s->fy[b]) > 1e-15) {
            fprintf(stderr, "forces not opposite\n");
            exit(2);
        }
    }
    rh_sim_free(s);
}

static void test_sliding(void)
{
    static const char *arm_name[] = {"contact", "radius"}, *ve_name[] = {"predict", "half"};
    const rh_params d = pair_params();
    const double kt = d.kt, kn = d.kn, mu = 0.45, u = 0.1, Fn = kn * DEL, Fc = mu * Fn;
    const double xi_c = Fc / kt; /* elastic displacement at which sliding begins */
    const double v0[2] = {0, 0.5 * u}, v1[2] = {0, -0.5 * u}, wz[2] = {0, 0};
    double err_rel[2];
    for (int arm = 0; arm < 2; arm++)
        for (int ve = 0; ve < 2; ve++)
            for (int h = 0; h < 2; h++) {
                const double dt = h ? 0.005 : 0.01;
                const long nst = lround(3.0 / dt);
                slide_rec *rec = calloc((size_t)nst, sizeof *rec);
                slide_run(arm, ve, dt, mu, v0, v1, wz, nst, rec);
                double worst_ft = 0, worst_fn = 0, worst_tq = 0, W = 0, D = 0, fprev = 0;
                long nstick = 0, nslide = 0, bad_flag = 0;
                const double a0 = arm == RH_ARM_CONTACT ? R1 - 0.5 * DEL : R1;
                const double a1 = arm == RH_ARM_CONTACT ? R2 - 0.5 * DEL : R2;
                for (long k = 0; k < nst; k++) {
                    /* after step k+1 the spring holds the slip of k+1 steps: u (k+1) dt */
                    double disp = u * (double)(k + 1) * dt;
                    double expect = -fmin(kt * disp, Fc); /* on disk 0, along +y */
                    int sliding = kt * disp > Fc;
                    worst_ft = fmax(worst_ft, fabs(rec[k].fy - expect));
                    worst_fn = fmax(worst_fn, fabs(rec[k].fx - Fn));
                    /* torque on 0: -a0 (n x F_t) with n = +x, F_t = fy e_y; on 1 the same
                     * sign (its contact point lies at +a1 x with force -F_t) */
                    worst_tq = fmax(worst_tq, fabs(rec[k].t0 + a0 * rec[k].fy));
                    worst_tq = fmax(worst_tq, fabs(rec[k].t1 + a1 * rec[k].fy));
                    bad_flag += (rec[k].nslide > 0) != sliding;
                    nstick += !sliding, nslide += sliding;
                    W += 0.5 * (fabs(fprev) + fabs(rec[k].fy)) * u * dt; /* trapezoid work */
                    fprev = rec[k].fy;
                    D += rec[k].dfric * dt; /* energy removed in each step */
                }
                const double slip = u * (double)nst * dt - xi_c;
                const double U_end = 0.5 * Fc * Fc / kt;
                const double rel = (D - Fc * slip) / (Fc * slip);
                if (ve == 0) err_rel[h] = rel;
                char tag[64];
                snprintf(tag, sizeof tag, "sliding (arm=%s, %s, dt=%g)", arm_name[arm], ve_name[ve],
                         dt);
                CHECK(worst_ft < 1e-14 && worst_fn < 1e-14 && nstick > 50 && nslide > 100 &&
                          bad_flag == 0,
                      "%s: F_t = -k_t u t while below mu F_n, then -mu F_n (max dev %.1e); F_n "
                      "= k_n delta (%.1e); %ld sticking, %ld sliding steps flagged right",
                      tag, worst_ft, worst_fn, nstick, nslide);
                CHECK(worst_tq < 1e-15, "%s: torques = -a (n x F_t) with a = %s (max dev %.1e)",
                      tag, arm == RH_ARM_CONTACT ? "R - delta/2" : "R", worst_tq);
                CHECK(fabs(D - (W - U_end)) < 1e-14 * W,
                      "%s: sum diss_fric dt = work against the tangential force - the spring's "
                      "final energy, exactly (%.1e of %.3e)",
                      tag, D - (W - U_end), W);
                CHECK(fabs(rel) < 2e-5 * (dt / 0.01) * (dt / 0.01),
                      "%s: frictional dissipation = mu F_n x slip distance to %.1e (relative)", tag,
                      rel);
                free(rec);
            }
    printf("     sliding: dissipation error %.2e (dt=0.01), %.2e (dt=0.005): order %.2f (the old "
           "`removed spring energy' was first order, +k_t u dt/(2 mu F_n) = %.1e at dt=0.01)\n",
           err_rel[0], err_rel[1], log2(fabs(err_rel[0] / err_rel[1])), kt * u * 0.01 / (2 * Fc));

    /* slip driven by spins only: the contact points move at w x r, so the slip of 0 relative
     * to 1 is -(w0 a0 + w1 a1) e_y with the levers a = R - delta/2 of arm=contact */
    {
        const double wv[2] = {0.07, -0.02}, zero[2] = {0, 0}, dt = 0.01;
        slide_rec rec[40];
        slide_run(RH_ARM_CONTACT, RH_VEVAL_PREDICT, dt, 1000.0, zero, zero, wv, 40, rec);
        double worst = 0;
        for (long k = 0; k < 40; k++) {
            double slip =
                -(wv[0] * (R1 - 0.5 * DEL) + wv[1] * (R2 - 0.5 * DEL)) * (double)(k + 1) * dt;
            worst = fmax(worst, fabs(rec[k].fy - (-kt * slip)));
        }
        CHECK(worst < 1e-15,
              "spin-driven slip: F_t = -k_t (w0 a0 + w1 a1) t (n x e_z) (max dev "
              "%.1e)",
              worst);
    }
}

/* ---- 4. the spring in the tangent plane --------------------------------------------- */

static void test_spring_rotation(void)
{
    rh_params p = pair_params();
    p.mu = 1.0;
    rh_sim *s = new_sim(&p);
    const double L = 20, c = L / 2, r0 = R1 + R2 - DEL, th0 = 0.4;
    double x[2] = {c + 0.5 * r0 * cos(th0), c - 0.5 * r0 * cos(th0)};
    double y[2] = {c + 0.5 * r0 * sin(th0), c - 0.5 * r0 * sin(th0)}, rad[2] = {R1, R2};
    place(s, L, x, y, rad, NULL, NULL, NULL); /* at rest: the evaluations add no slip */
    if (s->nl.npairs != 1) exit(2);
    long i = 0, j = s->nl.nbr[0];
    /* a spring along the tangent of slot i relative to slot j */
    double nx = s->x[i] - s->x[j], ny = s->y[i] - s->y[j], nr = hypot(nx, ny);
    nx /= nr, ny /= nr;
    const double len = 0.1;
    double hx0 = len * ny, hy0 = -len * nx;
    s->nl.hx[0] = hx0, s->nl.hy[0] = hy0;
    double worst_len = 0, worst_n = 0, worst_dir = 0, worst_f = 0;
    const double dth = 0.15;
    for (int m = 1; m <= 14; m++) { /* 14 x 0.15 rad: past a right angle in all */
        for (long q = 0; q < 2; q++) {
            double ux = s->x[q] - c, uy = s->y[q] - c;
            s->x[q] = c + ux * cos(dth) - uy * sin(dth);
            s->y[q] = c + ux * sin(dth) + uy * cos(dth);
        }
        rh_contact_forces(s);
        double hx = s->nl.hx[0], hy = s->nl.hy[0];
        nx = s->x[i] - s->x[j], ny = s->y[i] - s->y[j], nr = hypot(nx, ny);
        nx /= nr, ny /= nr;
        double a = m * dth, ex = hx0 * cos(a) - hy0 * sin(a), ey = hx0 * sin(a) + hy0 * cos(a);
        worst_len = fmax(worst_len, fabs(hypot(hx, hy) - len) / len);
        worst_n = fmax(worst_n, fabs(hx * nx + hy * ny) / len);
        worst_dir = fmax(worst_dir, hypot(hx - ex, hy - ey) / len);
        /* force on i: k_n delta n - k_t xi */
        double fn = p.kn * (R1 + R2 - nr);
        worst_f = fmax(worst_f,
                       hypot(s->fx[i] - (fn * nx - p.kt * hx), s->fy[i] - (fn * ny - p.kt * hy)));
    }
    CHECK(worst_len < 1e-14 && worst_n < 1e-14,
          "rigid rotation of a pair by 14 x 0.15 rad: |xi| kept (%.1e), xi.n = 0 (%.1e)", worst_len,
          worst_n);
    CHECK(worst_dir < 1e-13 && worst_f < 1e-15,
          "rigid rotation: xi turns with the pair (%.1e), F = k_n delta n - k_t xi (%.1e)",
          worst_dir, worst_f);
    rh_sim_free(s);
}

/* spring=project (LAMMPS gran/hooke/history): the same rigid rotation projects the spring
 * on each new tangent, |xi| = len cos(dth)^m, and the energy the projection removes is
 * counted as frictional dissipation */
static void test_spring_projection(void)
{
    rh_params p = pair_params();
    p.mu = 1.0;
    p.spring = RH_SPRING_PROJECT;
    rh_sim *s = new_sim(&p);
    const double L = 20, c = L / 2, r0 = R1 + R2 - DEL, th0 = 0.4;
    double x[2] = {c + 0.5 * r0 * cos(th0), c - 0.5 * r0 * cos(th0)};
    double y[2] = {c + 0.5 * r0 * sin(th0), c - 0.5 * r0 * sin(th0)}, rad[2] = {R1, R2};
    place(s, L, x, y, rad, NULL, NULL, NULL);
    if (s->nl.npairs != 1) exit(2);
    long i = 0, j = s->nl.nbr[0];
    double nx = s->x[i] - s->x[j], ny = s->y[i] - s->y[j], nr = hypot(nx, ny);
    nx /= nr, ny /= nr;
    const double len = 0.1, dth = 0.15;
    double hx0 = len * ny, hy0 = -len * nx;
    s->nl.hx[0] = hx0, s->nl.hy[0] = hy0;
    double worst_len = 0, worst_n = 0, worst_dir = 0, worst_diss = 0, prev = len;
    for (int m = 1; m <= 8; m++) {
        for (long q = 0; q < 2; q++) {
            double ux = s->x[q] - c, uy = s->y[q] - c;
            s->x[q] = c + ux * cos(dth) - uy * sin(dth);
            s->y[q] = c + ux * sin(dth) + uy * cos(dth);
        }
        rh_contact_forces(s);
        double hx = s->nl.hx[0], hy = s->nl.hy[0], want = len * pow(cos(dth), m);
        nx = s->x[i] - s->x[j], ny = s->y[i] - s->y[j], nr = hypot(nx, ny);
        nx /= nr, ny /= nr;
        double a = m * dth, ex = (hx0 * cos(a) - hy0 * sin(a)) * want / len;
        double ey = (hx0 * sin(a) + hy0 * cos(a)) * want / len;
        worst_len = fmax(worst_len, fabs(hypot(hx, hy) - want) / len);
        worst_n = fmax(worst_n, fabs(hx * nx + hy * ny) / len);
        worst_dir = fmax(worst_dir, hypot(hx - ex, hy - ey) / len);
        double lost = 0.5 * p.kt * (prev * prev - want * want);
        worst_diss = fmax(worst_diss, fabs(rh_sim_obs(s)->diss_fric * p.dt - lost) / lost);
        prev = want;
    }
    CHECK(
        worst_len < 1e-14 && worst_n < 1e-14 && worst_dir < 1e-13,
        "spring=project: |xi| = len cos(0.15)^m (%.1e), xi.n = 0 (%.1e), along the tangent (%.1e)",
        worst_len, worst_n, worst_dir);
    CHECK(worst_diss < 1e-9, "spring=project: the energy projected away is dissipation (%.1e)",
          worst_diss);
    rh_sim_free(s);
}

/* ---- 5. mu = 0 ------------------------------------------------------------------------ */

static void test_mu0(void)
{
    rh_params p = pair_params();
    p.mu = 0.0;
    p.gn = 0.1;
    rh_sim *s = new_sim(&p);
    CHECK(s->nl.hx == NULL && s->nl.hy == NULL, "mu=0: no spring arrays");
    /* oblique collision with spins given: nothing tangential may act */
    const double L = 30;
    double x[2] = {L / 2 - 1.0, L / 2 + 0.4}, y[2] = {L / 2, L / 2 + 0.5}, rad[2] = {R1, R2};
    double vx[2] = {0.1, -0.05}, vy[2] = {0.0, 0.0}, w[2] = {0.3, -0.2};
    place(s, L, x, y, rad, vx, vy, w);
    double worst_perp = 0, fric = 0, tqmax = 0;
    long ncont = 0, nslide = 0;
    for (int it = 0; it < 3000; it++) {
        step(s);
        const rh_obs *o = rh_sim_obs(s);
        fric += fabs(o->diss_fric);
        nslide += o->nslide;
        ncont += o->ncontact;
        for (long q = 0; q < 2; q++)
            tqmax = fmax(tqmax, fabs(s->tq[q]));
        double dx = s->x[0] - s->x[1], dy = s->y[0] - s->y[1];
        double f = hypot(s->fx[0], s->fy[0]);
        double cross = fabs(s->fx[0] * dy - s->fy[0] * dx);
        if (f > 0) worst_perp = fmax(worst_perp, cross / (f * hypot(dx, dy)));
    }
    long a = slot_of(s, 0), b = slot_of(s, 1);
    CHECK(ncont > 50 && fric == 0.0 && nslide == 0 && tqmax == 0.0,
          "mu=0 oblique collision (%ld contact steps): diss_fric, nslide, torques exactly 0",
          ncont);
    CHECK(worst_perp < 1e-14 && s->w[a] == 0.3 && s->w[b] == -0.2,
          "mu=0: contact force along n (%.1e), spins untouched", worst_perp);
    char why[128];
    rh_sim_set_param(s, "mu", "1", why, sizeof why);
    int on = s->nl.hx != NULL;
    rh_sim_set_param(s, "mu", "0", why, sizeof why);
    CHECK(on && s->nl.hx == NULL, "springs allocated when mu becomes > 0, freed at mu = 0");
    rh_sim_free(s);
}

static const tu_case cases[] = {TU_CASE(test_head_on),
                                TU_CASE(test_pair_order),
                                TU_CASE(test_sliding),
                                TU_CASE(test_spring_rotation),
                                TU_CASE(test_spring_projection),
                                TU_CASE(test_mu0),
                                {0}};

int main(int argc, char **argv)
{
    return tu_main(argc, argv, cases);
}
