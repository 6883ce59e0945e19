/* Named parameter sets (core/model/params.c, docs/model.md "Presets").
 *
 *  1. A preset sets exactly its switches and nothing else; `literal` gives back the
 *     defaults; unknown names are refused; a changed switch makes the set `custom`.
 *  2. On a sample: mass and inertia are preparation parameters, so a preset leaves a
 *     prepared sample unprepared as `mass=` does; after `prepare` the particles carry
 *     the 2013 masses 4/3 pi R^3 rho and moments of inertia 0.4 m R^2.
 *  3. A checkpoint saved under a preset loads with the same parameters and the same preset,
 *     and runs on as the saved sample does.
 *  4. A head-on collision of a small and a large disk under each preset gives the analytic
 *     restitution and contact time of its convention: under lammps2013 the damped
 *     oscillator of the reduced (sphere) mass with the dashpot gamma_n m_eff, i.e. the
 *     damping rate gamma_n/2 whatever the masses; under literal that of the disc masses
 *     with gamma_n.  The two predictions differ by far more than the tolerance, so either
 *     convention wired wrongly fails. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "checkpoint.h"
#include "error.h"
#include "sim.h"
#include "state.h"
#include "test_sample.h"
#include "testutil.h"

static int same_params(const rh_params *a, const rh_params *b)
{
    for (const rh_param_desc *d = rh_params_table(); d->name; d++) {
        char va[64], vb[64];
        rh_params_get(a, d, va, sizeof va);
        rh_params_get(b, d, vb, sizeof vb);
        if (strcmp(va, vb) != 0) {
            printf("  %s: %s vs %s\n", d->name, va, vb);
            return 0;
        }
    }
    return 1;
}

/* ---- 1. the parameter sets ---- */

static void test_sets(void)
{
    char why[256];
    rh_params def, p;
    rh_params_default(&def);
    CHECK(strcmp(rh_params_preset_of(&def), "literal") == 0, "the defaults are preset literal");

    /* physical parameters away from their defaults: a preset must leave them alone */
    p = def;
    p.n = 900, p.phi = 0.8, p.dt = 0.2, p.mu = 0.5, p.zeta = 0.3, p.gn = 0.2, p.seed = 7;
    rh_params want = p;
    want.mass_model = RH_MASS_SPHERE, want.inertia = 0.4, want.dashpot = RH_DASHPOT_REDUCED;
    want.arm = RH_ARM_RADIUS, want.coulomb = RH_COULOMB_TOTAL, want.veval = RH_VEVAL_PREDICT;
    want.lees = RH_LEES_NOW, want.kt = 2.0 / 7.0, want.gt = 0.0;
    int rc = rh_params_set(&p, "preset", "lammps2013", why, sizeof why);
    CHECK(rc == 0, "preset=lammps2013 accepted");
    CHECK(same_params(&p, &want), "lammps2013 sets exactly its switches, the rest is kept");
    CHECK(strcmp(rh_params_preset_of(&p), "lammps2013") == 0, "and is recognised as lammps2013");
    CHECK(rh_params_check(&p, why, sizeof why) == 0, "and passes the cross checks");

    rh_params step = p;
    step.veval = RH_VEVAL_HALF, step.lees = RH_LEES_LAMMPS, step.spring = RH_SPRING_PROJECT;
    rc = rh_params_set(&p, "preset", "lammps2013-step", why, sizeof why);
    CHECK(rc == 0 && same_params(&p, &step) &&
              strcmp(rh_params_preset_of(&p), "lammps2013-step") == 0,
          "lammps2013-step: the same with veval=half lees=lammps spring=project");
    rc = rh_params_set(&p, "preset", "literal", why, sizeof why);
    rh_params back = def;
    back.n = 900, back.phi = 0.8, back.dt = 0.2, back.mu = 0.5, back.zeta = 0.3, back.gn = 0.2;
    back.seed = 7;
    CHECK(rc == 0 && same_params(&p, &back), "preset=literal gives the default switches back");

    /* every key a preset sets differs between the two or is listed for going back */
    int nkeys = 0;
    for (const char *const *k = rh_params_preset_keys(); *k; k++, nkeys++)
        CHECK(rh_params_find(*k) != NULL, "preset key %s is a parameter", *k);
    CHECK(nkeys == 10, "a preset sets 10 keys (%d)", nkeys);

    /* kt follows kn as LAMMPS's Kt NULL does */
    p = def;
    p.kn = 2.0;
    rh_params_set(&p, "preset", "lammps2013", why, sizeof why);
    CHECK(fabs(p.kt - 4.0 / 7.0) < 1e-15, "kt = 2/7 kn (kn = 2: %.17g)", p.kt);
    CHECK(strcmp(rh_params_preset_of(&p), "lammps2013") == 0, "still lammps2013 with kn = 2");

    /* one switch away from a set is custom */
    rh_params_set(&p, "gt", "0.05", why, sizeof why);
    CHECK(strcmp(rh_params_preset_of(&p), "custom") == 0, "gt=0.05 (gammat NULL) is custom");
    p = def;
    rh_params_set(&p, "inertia", "0.4", why, sizeof why);
    CHECK(strcmp(rh_params_preset_of(&p), "custom") == 0, "literal with inertia=0.4 is custom");

    p = def;
    rc = rh_params_set(&p, "preset", "lammps2021", why, sizeof why);
    CHECK(rc == RH_EINVAL && strstr(why, "literal|lammps2013|lammps2013-step") &&
              same_params(&p, &def),
          "an unknown preset is refused, names the presets, changes nothing (%s)", why);
}

/* ---- 2. on a sample ---- */

static rh_sim *make(const char *preset, long n, double phi)
{
    char why[256];
    rh_params p;
    rh_params_default(&p);
    p.n = n, p.phi = phi, p.seed = 3;
    if (preset && rh_params_set(&p, "preset", preset, why, sizeof why) < 0) return NULL;
    rh_sim *s = ts_make_p(&p, why, sizeof why);
    if (!s) printf("  make: %s\n", why);
    return s;
}

static void test_sample(void)
{
    char why[256];
    rh_sim *s = make(NULL, 100, 0.8);
    CHECK(s && rh_sim_prepared(s), "a prepared literal sample");
    if (!s) return;
    int rc = rh_sim_set_param(s, "preset", "lammps2013", why, sizeof why);
    CHECK(rc == 0 && !rh_sim_prepared(s),
          "preset=lammps2013 on it: accepted, the sample needs a new prepare (as mass=)");
    CHECK(strcmp(rh_params_preset_of(rh_sim_params(s)), "lammps2013") == 0,
          "its parameters are lammps2013");
    rc = rh_sim_prepare(s, why, sizeof why);
    CHECK(rc == 0, "prepare under lammps2013");
    double worst_m = 0, worst_i = 0;
    for (long i = 0; i < s->n; i++) {
        const double R = s->rad[i], m = 4.0 / 3.0 * M_PI * R * R * R;
        worst_m = fmax(worst_m, fabs(s->mass[i] / m - 1));
        worst_i = fmax(worst_i, fabs(1.0 / (s->iinv[i] * 0.4 * s->mass[i] * R * R) - 1));
    }
    CHECK(worst_m < 1e-14, "masses 4/3 pi R^3 rho (worst relative error %.1e)", worst_m);
    CHECK(worst_i < 1e-14, "moments of inertia 0.4 m R^2 (worst relative error %.1e)", worst_i);

    /* on a prepared lammps2013 sample, preset=lammps2013 still names mass and inertia,
     * which need a prepare: the same rule as mass=sphere, whatever the values */
    rc = rh_sim_set_param(s, "mass", "sphere", why, sizeof why);
    int by_key = rh_sim_prepared(s);
    rh_sim_prepare(s, why, sizeof why);
    rc |= rh_sim_set_param(s, "preset", "lammps2013", why, sizeof why);
    CHECK(rc == 0 && by_key == rh_sim_prepared(s),
          "preset and mass= follow the same rule (prepared=%d)", by_key);
    rc = rh_sim_set_param(s, "preset", "nope", why, sizeof why);
    CHECK(rc == RH_EINVAL, "unknown preset on a sample: refused (%s)", why);
    rh_sim_free(s);
}

/* ---- 3. checkpoint round trip ---- */

static void test_checkpoint(void)
{
    char why[256], dir[] = "/tmp/test_preset_XXXXXX";
    if (!mkdtemp(dir)) {
        CHECK(0, "mkdtemp");
        return;
    }
    char path[300];
    snprintf(path, sizeof path, "%s/c.h5", dir);
    rh_sim *s = make("lammps2013-step", 100, 0.8);
    CHECK(s != NULL, "a prepared lammps2013-step sample");
    if (!s) return;
    rh_sim_set_param(s, "dt", "0.05", why, sizeof why);
    for (int k = 0; k < 20; k++)
        rh_sim_step(s);
    int rc = rh_checkpoint_save(s, NULL, path, NULL, why, sizeof why);
    CHECK(rc == 0, "saved (%s)", rc ? why : "ok");
    rh_sim *c = NULL;
    rc = rh_checkpoint_load(&c, NULL, path, NULL, why, sizeof why);
    CHECK(rc == 0 && c, "loaded (%s)", rc ? why : "ok");
    if (c) {
        CHECK(same_params(rh_sim_params(s), rh_sim_params(c)), "every parameter comes back");
        CHECK(strcmp(rh_params_preset_of(rh_sim_params(c)), "lammps2013-step") == 0,
              "the loaded sample is lammps2013-step");
        double dm = 0;
        for (long i = 0; i < s->n; i++)
            dm = fmax(dm, fabs(s->mass[i] - c->mass[i]));
        CHECK(dm == 0.0, "the masses come back bit for bit");
        rh_sim_set_rate(s, 1e-3, why, sizeof why);
        rh_sim_set_rate(c, 1e-3, why, sizeof why);
        for (int k = 0; k < 50; k++)
            rh_sim_step(s), rh_sim_step(c);
        double dx = 0;
        for (long i = 0; i < s->n; i++)
            dx = fmax(dx, fabs(s->x[i] - c->x[i]) + fabs(s->vx[i] - c->vx[i]) +
                              fabs(s->w[i] - c->w[i]));
        CHECK(dx == 0.0, "50 sheared steps on: the same trajectory bit for bit (%.1e)", dx);
        rh_sim_free(c);
    }
    /* a file of format 2, written before `spring` existed, loads with spring=rotate; a
     * sample with spring=project cannot be written in it */
    rc = rh_checkpoint__save_format(s, NULL, path, NULL, 2, why, sizeof why);
    CHECK(rc == RH_EIO && strstr(why, "spring"), "format 2 refuses spring=project (%s)", why);
    rh_sim_set_param(s, "spring", "rotate", why, sizeof why);
    rc = rh_checkpoint__save_format(s, NULL, path, NULL, 2, why, sizeof why);
    c = NULL;
    if (rc == 0) rc = rh_checkpoint_load(&c, NULL, path, NULL, why, sizeof why);
    CHECK(rc == 0 && c && same_params(rh_sim_params(s), rh_sim_params(c)),
          "a format-2 file (no spring) loads with spring=rotate (%s)", rc ? why : "ok");
    rh_sim_free(c);
    rh_sim_free(s);
    unlink(path);
    rmdir(dir);
}

/* ---- 4. head-on collision of a small and a large disk ---- */

static const double R1 = 0.5, R2 = 0.7, V0 = 0.1, LBOX = 40.0;

/* Zero total momentum, relative speed V0, contact begins `phase` of a step after a step
 * boundary; the contact times from the free flights before and after (exact lines). */
static int collide(const char *preset, double dt, double phase, double *e, double *tc)
{
    char why[256];
    rh_params p;
    rh_params_default(&p);
    p.n = 2, p.zeta = 0.0, p.dt = dt;
    rh_params_set(&p, "preset", preset, why, sizeof why);
    rh_sim *s = NULL;
    if (rh_sim_new(&s, &p, why, sizeof why) < 0) return -1;
    const int sphere = p.mass_model == RH_MASS_SPHERE;
    const double m1 = sphere ? 4.0 / 3.0 * M_PI * R1 * R1 * R1 : M_PI * R1 * R1;
    const double m2 = sphere ? 4.0 / 3.0 * M_PI * R2 * R2 * R2 : M_PI * R2 * R2;
    const double g0 = V0 * (10.0 + phase) * dt;
    double x[2] = {0.5 * LBOX - 0.5 * (R1 + R2 + g0), 0.5 * LBOX + 0.5 * (R1 + R2 + g0)};
    double y[2] = {0.5 * LBOX, 0.5 * LBOX}, rad[2] = {R1, R2};
    double vx[2] = {V0 * m2 / (m1 + m2), -V0 * m1 / (m1 + m2)}, vy[2] = {0, 0};
    if (rh_sim_set_configuration(s, LBOX, x, y, rad, vx, vy, NULL, why, sizeof why) < 0) {
        rh_sim_free(s);
        return -1;
    }
    long a = s->tag[0] == 0 ? 0 : 1, b = 1 - a;
    double tprev = 0.0, dprev = -g0, ton = -1.0;
    int in = 0, rc = -1;
    for (long it = 0; it < 1000000 && rh_sim_step(s) == 0; it++) {
        a = s->tag[0] == 0 ? 0 : 1, b = 1 - a;
        double d = R1 + R2 - (s->x[b] - s->x[a]), t = s->time;
        if (!in && d > 0) {
            in = 1;
            ton = tprev + dt * (-dprev) / (d - dprev);
        } else if (in && d <= 0) {
            double vsep = s->vx[b] - s->vx[a];
            *tc = t + d / vsep - ton;
            *e = vsep / V0;
            rc = 0;
            break;
        }
        tprev = t, dprev = d;
    }
    rh_sim_free(s);
    return rc;
}

/* restitution and contact time of m_eff x'' = -k_n x - gam x' */
static void analytic(double meff, double gam, double *e, double *tc)
{
    const double beta = gam / (2 * meff), w = sqrt(1.0 / meff - beta * beta);
    *tc = M_PI / w;
    *e = exp(-beta * *tc);
}

static void test_collision(void)
{
    const double gn = 0.1; /* the paper's gamma_n, the default */
    const double ms1 = 4.0 / 3.0 * M_PI * R1 * R1 * R1, ms2 = 4.0 / 3.0 * M_PI * R2 * R2 * R2;
    const double md1 = M_PI * R1 * R1, md2 = M_PI * R2 * R2;
    const double mes = ms1 * ms2 / (ms1 + ms2), med = md1 * md2 / (md1 + md2);
    double e13, t13, elit, tlit;
    analytic(mes, gn * mes, &e13, &t13); /* 2013: gamma_n m_eff, sphere masses */
    analytic(med, gn, &elit, &tlit);     /* literal: gamma_n, disc masses */
    printf("  analytic: lammps2013 e=%.5f t_c=%.5f   literal e=%.5f t_c=%.5f\n", e13, t13, elit,
           tlit);
    /* veval=half is first order in the dashpot, and a fixed step samples the jump of the
     * dashpot force at both ends of the contact: averaged over K phases of the contact's
     * start within a step the error is below gam (1 + e) dt / (2 m_eff) + dt^2 */
    const double dt = 0.002;
    const int K = 8;
    const char *names[3] = {"lammps2013", "lammps2013-step", "literal"};
    const double ew[3] = {e13, e13, elit}, tw[3] = {t13, t13, tlit}, eo[3] = {elit, elit, e13};
    const double gam[3] = {gn * mes, gn * mes, gn}, meff[3] = {mes, mes, med};
    for (int c = 0; c < 3; c++) {
        double em = 0, tm = 0;
        int ok = 1;
        for (int q = 0; q < K; q++) {
            double e = NAN, tc = NAN;
            ok &= collide(names[c], dt, (q + 0.5) / K, &e, &tc) == 0;
            em += e / K, tm += tc / K;
        }
        const double tol = gam[c] * (1 + ew[c]) * dt / (2 * meff[c]) + dt * dt;
        printf("  %s: e=%.5f t_c=%.5f (tolerance %.1e)\n", names[c], em, tm, tol);
        CHECK(ok, "%s: the collision completes", names[c]);
        CHECK(fabs(em - ew[c]) < tol, "%s: e = %.5f, analytic %.5f", names[c], em, ew[c]);
        CHECK(fabs(tm - tw[c]) < 2 * dt, "%s: t_c = %.4f, analytic %.4f", names[c], tm, tw[c]);
        CHECK(fabs(em - eo[c]) > 50 * tol, "%s: far from the other convention's e = %.5f", names[c],
              eo[c]);
    }
}

static const tu_case cases[] = {TU_CASE(test_sets),
                                TU_CASE(test_sample),
                                TU_CASE(test_checkpoint),
                                TU_CASE(test_collision),
                                {0}};

int main(int argc, char **argv)
{
    return tu_main(argc, argv, cases);
}
