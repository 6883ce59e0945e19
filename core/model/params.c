#include "params.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"

void rh_params_default(rh_params *p)
{
    memset(p, 0, sizeof *p);
    p->n = 2500;
    p->phi = 0.79;
    p->r_small = 0.5;
    p->r_large = 0.7;
    p->frac_large = 0.5;
    p->density = 1.0;
    p->kn = 1.0;
    p->gn = 0.1;
    p->kt = 2.0 / 7.0;
    p->gt = 0.0;
    p->mu = 1.0;
    p->zeta = 0.1;
    p->dt = 0.01;
    p->skin = 0.1; /* from the measured rebuild cost: docs/performance.md */
    p->inertia = 0.5;
    p->seed = 1;
    p->mass_model = RH_MASS_DISC;
    p->dashpot = RH_DASHPOT_PLAIN;
    p->arm = RH_ARM_CONTACT;
    p->coulomb = RH_COULOMB_TOTAL;
    p->veval = RH_VEVAL_PREDICT;
    p->lees = RH_LEES_NOW;
    p->spring = RH_SPRING_ROTATE;
}

static const char *const mass_names[] = {"disc", "sphere", NULL};
static const char *const dashpot_names[] = {"plain", "reduced", NULL};
static const char *const arm_names[] = {"contact", "radius", "granular", NULL};
static const char *const coulomb_names[] = {"total", "elastic", NULL};
static const char *const veval_names[] = {"predict", "half", NULL};
static const char *const lees_names[] = {"now", "lammps", NULL};
static const char *const spring_names[] = {"rotate", "project", NULL};

#define OFF(f) offsetof(rh_params, f)
/* The upper limits are what the code handles sanely, not what is physically sensible:
 * the hard-case tests run outside the paper's range on purpose. */
static const rh_param_desc table[] = {
    {"n", 'l', OFF(n), 1, 2e7, NULL, RH_PARAM_PREPARE, "1", "number of disks"},
    {"phi", 'd', OFF(phi), 1e-4, 0.95, NULL, RH_PARAM_LIVE, "1", "area fraction"},
    {"r_small", 'd', OFF(r_small), 0.05, 5, NULL, RH_PARAM_PREPARE, "d", "small radius"},
    {"r_large", 'd', OFF(r_large), 0.05, 5, NULL, RH_PARAM_PREPARE, "d", "large radius"},
    {"frac_large", 'd', OFF(frac_large), 0, 1, NULL, RH_PARAM_PREPARE, "1",
     "fraction of large disks"},
    {"density", 'd', OFF(density), 1e-3, 1e3, NULL, RH_PARAM_PREPARE, "rho", "mass density"},
    {"kn", 'd', OFF(kn), 1e-6, 1e6, NULL, RH_PARAM_LIVE, "k_n", "normal stiffness"},
    {"gn", 'd', OFF(gn), 0, 1e3, NULL, RH_PARAM_LIVE, "k_n tau", "normal dashpot gamma_n"},
    {"kt", 'd', OFF(kt), 0, 1e6, NULL, RH_PARAM_LIVE, "k_n", "tangential stiffness"},
    {"gt", 'd', OFF(gt), 0, 1e3, NULL, RH_PARAM_LIVE, "k_n tau", "tangential dashpot"},
    {"mu", 'd', OFF(mu), 0, 1e3, NULL, RH_PARAM_LIVE, "1", "Coulomb friction coefficient"},
    {"zeta", 'd', OFF(zeta), 0, 1e3, NULL, RH_PARAM_LIVE, "k_n tau", "drag coefficient"},
    {"dt", 'd', OFF(dt), 1e-6, 1, NULL, RH_PARAM_LIVE, "tau", "time step"},
    {"skin", 'd', OFF(skin), 0.01, 2, NULL, RH_PARAM_LIVE, "d", "Verlet-list skin"},
    {"inertia", 'd', OFF(inertia), 0.01, 1, NULL, RH_PARAM_PREPARE, "1",
     "moment of inertia factor (0.5 disc, 0.4 sphere)"},
    {"seed", 'l', OFF(seed), 0, 4294967295.0, NULL, RH_PARAM_PREPARE, "1",
     "seed of the preparation"},
    {"mass", 'e', OFF(mass_model), 0, 1, mass_names, RH_PARAM_PREPARE, "",
     "disc: m = pi R^2 rho; sphere: m = 4/3 pi R^3 rho (LAMMPS `set density`)"},
    {"dashpot", 'e', OFF(dashpot), 0, 1, dashpot_names, RH_PARAM_LIVE, "",
     "plain: -gamma_n v_n (paper, LAMMPS granular); reduced: times m_eff (gran/hooke/history)"},
    {"arm", 'e', OFF(arm), 0, 2, arm_names, RH_PARAM_LIVE, "",
     "lever of torque and slip: contact (R_i - delta/2, both), radius (R_i, both: "
     "gran/hooke/history), granular (torque at the contact point, slip with R_i: LAMMPS "
     "pair granular)"},
    {"coulomb", 'e', OFF(coulomb), 0, 1, coulomb_names, RH_PARAM_LIVE, "",
     "Coulomb cap against the total (damped) normal force or its elastic part"},
    {"veval", 'e', OFF(veval), 0, 1, veval_names, RH_PARAM_LIVE, "",
     "velocity seen by velocity-dependent forces: predict (2nd order) or half (LAMMPS)"},
    {"lees", 'e', OFF(lees), 0, 1, lees_names, RH_PARAM_LIVE, "",
     "Lees-Edwards offset seen by a step's forces: now (that of t+dt) or lammps (that of t: "
     "fix deform updates the tilt at the end of the step)"},
    {"spring", 'e', OFF(spring), 0, 1, spring_names, RH_PARAM_LIVE, "",
     "tangential spring carried into the new tangent plane: rotate (length kept: LAMMPS "
     "granular) or project (gran/hooke/history; loses |xi| (1 - cos dtheta) per step)"},
    {NULL, 0, 0, 0, 0, NULL, 0, NULL, NULL},
};
#undef OFF

const rh_param_desc *rh_params_table(void)
{
    return table;
}

const rh_param_desc *rh_params_find(const char *name)
{
    for (const rh_param_desc *d = table; d->name; d++)
        if (strcmp(d->name, name) == 0) return d;
    return NULL;
}

/* Strict: the whole string must be a finite number ("0.79x" is an error, not 0.79). */
static int parse_double(const char *s, double *out)
{
    char *end;
    if (!*s || *s == ' ' || *s == '\t') return RH_EINVAL;
    errno = 0;
    double v = strtod(s, &end);
    if (*end || errno == ERANGE || !isfinite(v)) return RH_EINVAL;
    for (const char *c = s; *c; c++)
        if (*c == 'x' || *c == 'X' || *c == 'n' || *c == 'N' || *c == 'p' || *c == 'P')
            return RH_EINVAL; /* hex floats, nan, inf */
    *out = v;
    return 0;
}

int rh_params_set(rh_params *p, const char *key, const char *value, char *why, size_t whylen)
{
    if (strcmp(key, "preset") == 0) return rh_params_preset(p, value, why, whylen);
    const rh_param_desc *d = rh_params_find(key);
    if (!d) {
        snprintf(why, whylen, "unknown parameter '%.64s'", key);
        return RH_EINVAL;
    }
    char *base = (char *)p + d->offset;
    if (d->type == 'e') {
        for (int i = 0; d->names[i]; i++) {
            if (strcmp(d->names[i], value) == 0) {
                *(int *)base = i;
                return 0;
            }
        }
        char list[128] = "";
        for (int i = 0; d->names[i]; i++) {
            strncat(list, i ? "|" : "", sizeof list - strlen(list) - 1);
            strncat(list, d->names[i], sizeof list - strlen(list) - 1);
        }
        snprintf(why, whylen, "%s must be one of %s", d->name, list);
        return RH_EINVAL;
    }
    double v;
    if (parse_double(value, &v) < 0) {
        snprintf(why, whylen, "%s: '%.64s' is not a number", d->name, value);
        return RH_EINVAL;
    }
    if (d->type == 'l' && v != floor(v)) {
        snprintf(why, whylen, "%s must be an integer", d->name);
        return RH_EINVAL;
    }
    if (!(v >= d->min && v <= d->max)) {
        snprintf(why, whylen, "%s=%.17g outside [%g, %g]", d->name, v, d->min, d->max);
        return RH_ERANGE;
    }
    if (d->type == 'l')
        *(long *)base = (long)v;
    else
        *(double *)base = v;
    return 0;
}

void rh_params_get(const rh_params *p, const rh_param_desc *d, char *buf, size_t len)
{
    const char *base = (const char *)p + d->offset;
    switch (d->type) {
    case 'e':
        snprintf(buf, len, "%s", d->names[*(const int *)base]);
        break;
    case 'l':
        snprintf(buf, len, "%ld", *(const long *)base);
        break;
    default:
        snprintf(buf, len, "%.17g", *(const double *)base);
    }
}

int rh_params_check(const rh_params *p, char *why, size_t whylen)
{
    for (const rh_param_desc *d = table; d->name; d++) {
        const char *base = (const char *)p + d->offset;
        double v = d->type == 'd'   ? *(const double *)base
                   : d->type == 'l' ? (double)*(const long *)base
                                    : (double)*(const int *)base;
        if (!(v >= d->min && v <= d->max)) {
            snprintf(why, whylen, "%s=%.17g outside [%g, %g]", d->name, v, d->min, d->max);
            return RH_ERANGE;
        }
    }
    if (p->r_small > p->r_large) {
        snprintf(why, whylen, "r_small (%g) must not exceed r_large (%g)", p->r_small, p->r_large);
        return RH_ERANGE;
    }
    return 0;
}

double rh_dt_advised(const rh_params *p)
{
    const double rs = p->r_small, area = M_PI * rs * rs;
    const double ms = p->density * (p->mass_model == RH_MASS_SPHERE ? 4.0 / 3.0 * rs * area : area);
    const double meff = 0.5 * ms; /* the lightest pair: two small disks */
    const double kmax = p->mu > 0.0 && p->kt * (1.0 + 1.0 / p->inertia) > p->kn
                            ? p->kt * (1.0 + 1.0 / p->inertia)
                            : p->kn;
    double dt = 0.1 * M_PI / sqrt(kmax / meff);
    /* damping rates of the relative motion of the pair, and of a disk against the drag */
    const double gmass = p->dashpot == RH_DASHPOT_REDUCED ? meff : 1.0;
    const double rates[3] = {p->gn * gmass / meff, p->mu > 0.0 ? p->gt * gmass / meff : 0.0,
                             p->zeta / ms};
    for (int k = 0; k < 3; k++)
        if (rates[k] > 0.0 && 0.2 / rates[k] < dt) dt = 0.2 / rates[k];
    return p->veval == RH_VEVAL_HALF ? 0.2 * dt : dt;
}

/* ---- presets (docs/model.md, "Presets", has the evidence for each switch) ---- */

typedef struct preset {
    const char *name;
    int mass_model, dashpot, arm, coulomb, veval, lees, spring;
    double inertia;
    double kt_per_kn; /* kt = kt_per_kn * kn */
    double gt;
} preset;

static const preset presets[] = {
    /* the paper's formulas as written: rheod's defaults (rh_params_default) */
    {"literal", RH_MASS_DISC, RH_DASHPOT_PLAIN, RH_ARM_CONTACT, RH_COULOMB_TOTAL, RH_VEVAL_PREDICT,
     RH_LEES_NOW, RH_SPRING_ROTATE, 0.5, 2.0 / 7.0, 0.0},
    /* the model of LAMMPS 6 Dec 2012 .. 1 Jul 2013: set density and read_data give
     * 4/3 pi R^3 rho, fix nve/sphere 0.4 m R^2 (no disc keyword before Mar 2017),
     * gran/hooke/history multiplies gamma_n by m_eff, levers R_i, caps against the damped
     * normal force, Kt NULL = 2/7 Kn, dampflag 0 (gamma_t = 0, the paper's F_t = k_t
     * delta_t); integrated by rheod's second-order scheme */
    {"lammps2013", RH_MASS_SPHERE, RH_DASHPOT_REDUCED, RH_ARM_RADIUS, RH_COULOMB_TOTAL,
     RH_VEVAL_PREDICT, RH_LEES_NOW, RH_SPRING_ROTATE, 0.4, 2.0 / 7.0, 0.0},
    /* and LAMMPS's integration too: velocity Verlet with the half-step velocities in the
     * dissipative forces (first order), fix deform's tilt of the step's start, the spring
     * projected on the new tangent ("rotate shear displacements", first order too) */
    {"lammps2013-step", RH_MASS_SPHERE, RH_DASHPOT_REDUCED, RH_ARM_RADIUS, RH_COULOMB_TOTAL,
     RH_VEVAL_HALF, RH_LEES_LAMMPS, RH_SPRING_PROJECT, 0.4, 2.0 / 7.0, 0.0},
};
#define NPRESETS ((int)(sizeof presets / sizeof presets[0]))

static const char *const preset_keys[] = {"mass", "inertia", "dashpot", "arm", "coulomb", "veval",
                                          "lees", "spring",  "kt",      "gt",  NULL};
static const char *const preset_names[] = {"literal", "lammps2013", "lammps2013-step", NULL};

const char *const *rh_params_preset_keys(void)
{
    return preset_keys;
}

const char *const *rh_params_preset_names(void)
{
    return preset_names;
}

int rh_params_preset(rh_params *p, const char *name, char *why, size_t whylen)
{
    for (int k = 0; k < NPRESETS; k++) {
        const preset *q = &presets[k];
        if (strcmp(q->name, name) != 0) continue;
        const double kt = q->kt_per_kn * p->kn;
        const rh_param_desc *d = rh_params_find("kt");
        if (!(kt >= d->min && kt <= d->max)) {
            snprintf(why, whylen, "preset %s: kt=2/7 kn=%.17g outside [%g, %g]", name, kt, d->min,
                     d->max);
            return RH_ERANGE;
        }
        p->mass_model = q->mass_model, p->dashpot = q->dashpot, p->arm = q->arm;
        p->coulomb = q->coulomb, p->veval = q->veval, p->lees = q->lees, p->spring = q->spring;
        p->inertia = q->inertia, p->kt = kt, p->gt = q->gt;
        return 0;
    }
    snprintf(why, whylen, "preset must be one of literal|lammps2013|lammps2013-step (not '%.64s')",
             name);
    return RH_EINVAL;
}

const char *rh_params_preset_of(const rh_params *p)
{
    for (int k = 0; k < NPRESETS; k++) {
        const preset *q = &presets[k];
        const double kt = q->kt_per_kn * p->kn;
        if (p->mass_model == q->mass_model && p->dashpot == q->dashpot && p->arm == q->arm &&
            p->coulomb == q->coulomb && p->veval == q->veval && p->lees == q->lees &&
            p->spring == q->spring && p->inertia == q->inertia && fabs(p->kt - kt) <= 1e-12 * kt &&
            p->gt == q->gt)
            return q->name;
    }
    return "custom";
}
