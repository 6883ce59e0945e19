/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Model parameters of rheod, their defaults (the paper's), valid ranges and units.
 *
 * Units (the paper's): length d, the diameter of a small disk (R_s = 0.5 d, R_l = 0.7 d);
 * mass rho d^2 with the 2D mass density rho = 1; stiffness k_n = 1, so force k_n d and
 * time sqrt(rho d^2 / k_n).  Stresses are forces per length (2D).  docs/model.md holds the
 * equations. */
#ifndef RH_PARAMS_H
#define RH_PARAMS_H

#include <stddef.h>

/* Conventions the paper leaves open.  The defaults give the paper's literal model; each
 * alternative reproduces one of LAMMPS's conventions so both codes run identical physics. */
enum rh_mass_model { RH_MASS_DISC = 0, RH_MASS_SPHERE = 1 };      /* pi R^2 rho | 4/3 pi R^3 rho */
enum rh_dashpot { RH_DASHPOT_PLAIN = 0, RH_DASHPOT_REDUCED = 1 }; /* gamma_n | gamma_n m_eff */
/* lever of torque and slip: R_i - delta/2 | R_i | torque R_i - delta/2, slip R_i */
enum rh_arm { RH_ARM_CONTACT = 0, RH_ARM_RADIUS = 1, RH_ARM_GRANULAR = 2 };
enum rh_coulomb {
    RH_COULOMB_TOTAL = 0,
    RH_COULOMB_ELASTIC = 1
};                                                         /* |F_n| incl. dashpot | k_n delta */
enum rh_veval { RH_VEVAL_PREDICT = 0, RH_VEVAL_HALF = 1 }; /* see integrate.c */
enum rh_lees { RH_LEES_NOW = 0, RH_LEES_LAMMPS = 1 }; /* offset of t+dt | of t (one step late) */
/* the tangential spring carried into the new tangent plane: rotated, its length kept
 * (LAMMPS pair granular) | projected, losing |xi| (1 - cos dtheta) (gran/hooke/history) */
enum rh_spring { RH_SPRING_ROTATE = 0, RH_SPRING_PROJECT = 1 };

typedef struct rh_params {
    long n;            /* number of disks */
    double phi;        /* area fraction sum(pi R_i^2) / L^2 */
    double r_small;    /* radius of the small disks */
    double r_large;    /* radius of the large disks */
    double frac_large; /* fraction of large disks (0.5: 50:50) */
    double density;    /* 2D mass density rho */
    double kn;         /* normal spring constant */
    double gn;         /* normal dashpot gamma_n */
    double kt;         /* tangential spring constant */
    double gt;         /* tangential dashpot (0 in the paper) */
    double mu;         /* Coulomb friction coefficient; 0 switches the tangential force off */
    double zeta;       /* drag coefficient towards the affine flow */
    double dt;         /* time step */
    double skin;       /* Verlet-list skin */
    double inertia;    /* moment of inertia I = inertia * m R^2 */
    long seed;         /* seed of the preparation */
    int mass_model;    /* enum rh_mass_model */
    int dashpot;       /* enum rh_dashpot */
    int arm;           /* enum rh_arm */
    int coulomb;       /* enum rh_coulomb */
    int veval;         /* enum rh_veval */
    int lees;          /* enum rh_lees */
    int spring;        /* enum rh_spring */
} rh_params;

/* Which parts of the state a parameter change invalidates. */
enum {
    RH_PARAM_LIVE = 0,    /* takes effect at the next step */
    RH_PARAM_PREPARE = 1, /* changes the particles: needs a new `prepare` */
};

typedef struct rh_param_desc {
    const char *name;
    int type; /* 'd' double, 'l' long, 'e' enum (int) */
    size_t offset;
    double min, max;          /* inclusive valid range (for enums: 0..count-1) */
    const char *const *names; /* enum value names, NULL-terminated */
    int scope;                /* RH_PARAM_LIVE or RH_PARAM_PREPARE */
    const char *unit;
    const char *help;
} rh_param_desc;

void rh_params_default(rh_params *p);
/* The parameter table, terminated by an entry with name == NULL. */
const rh_param_desc *rh_params_table(void);
const rh_param_desc *rh_params_find(const char *name);
/* Parse and set one parameter from text (or the key "preset": rh_params_preset).  Returns
 * 0, RH_EINVAL (unknown key, bad number), or RH_ERANGE; `why` gets a message naming the
 * valid range. */
int rh_params_set(rh_params *p, const char *key, const char *value, char *why, size_t whylen);
/* Named parameter sets: the conventions of one code, each the complete list of the
 * switches that differ between codes (docs/model.md, "Presets"); the physical parameters
 * (n, phi, radii, density, kn, gn, mu, zeta, dt, ...) are left as they are.
 *   literal          the paper's formulas read literally: rheod's defaults
 *   lammps2013       the model LAMMPS of 2012-2013 ran for the paper (pair_style
 *                    gran/hooke/history ... dampflag 0, set density, fix nve/sphere),
 *                    integrated to second order (veval=predict, lees=now)
 *   lammps2013-step  the same with LAMMPS's integration (veval=half, lees=lammps,
 *                    spring=project)
 * rh_params_set(p, "preset", NAME) applies one.  mass and inertia are among the keys, so a
 * preset changes the particles as setting those keys does (scope RH_PARAM_PREPARE). */
/* The keys every preset sets, in the order it sets them (NULL-terminated). */
const char *const *rh_params_preset_keys(void);
/* The preset names (NULL-terminated). */
const char *const *rh_params_preset_names(void);
/* Applies preset `name` to p; RH_EINVAL (why names the presets) for an unknown name. */
int rh_params_preset(rh_params *p, const char *name, char *why, size_t whylen);
/* The preset p's switches equal ("literal", "lammps2013", ...), or "custom". */
const char *rh_params_preset_of(const rh_params *p);
/* Format one parameter's value (full precision) into buf. */
void rh_params_get(const rh_params *p, const rh_param_desc *d, char *buf, size_t len);
/* Cross-parameter checks (r_small <= r_large, skin positive, ...). */
int rh_params_check(const rh_params *p, char *why, size_t whylen);
/* The largest time step advised for these parameters (docs/performance.md): a tenth of the
 * contact duration t_c = pi/omega of the lightest pair (two small disks; omega^2 = 2
 * max(k_n, k_t (1 + 1/inertia)) / m_small, the normal and the tangential-rotational mode),
 * and at most 0.2 over each damping rate (normal and tangential dashpot, drag).  Measured
 * with veval=predict at phi = 0.79 and 0.80: no dt up to 0.3 t_c moved <sigma_xy> or <p>
 * beyond the statistical resolution (1.5-6%), 0.35 t_c lowered them by 20-30%, and the
 * integrator fails (RH_EUNSTABLE) near 0.47 t_c; at t_c/10 the second-order bias is then
 * below ~0.3%.  veval=half is first order and gets a fifth. */
double rh_dt_advised(const rh_params *p);

#endif
