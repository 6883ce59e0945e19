/* Preparation of a configuration, and the relaxation used by it and by set-phi.
 *
 * Disks are placed uniformly at random from the seed (GSL's MT19937, so a seed means the
 * same configuration on every machine), then the overlaps are removed by FIRE minimisation
 * (Bitzek et al. 2006) of the frictionless elastic energy sum k_n delta^2 / 2 with unit
 * masses.  Below frictionless jamming (phi_J ~ 0.84 here) this reaches zero overlap; above
 * it the minimisation stops at a force tolerance and leaves a jammed packing. */
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "contact.h"
#include "error.h"
#include "integrate.h"
#include "neighbor.h"
#include "prepare.h"
#include "state.h"

/* Elastic normal forces only, into fx/fy; returns the largest |F| and the energy. */
static double elastic_forces(rh_sim *s, double *energy, double *maxov)
{
    const rh_nlist *nl = &s->nl;
    const double kn = s->p.kn;
    double e = 0.0, mo = 0.0;
    memset(s->fx, 0, (size_t)s->n * sizeof(double));
    memset(s->fy, 0, (size_t)s->n * sizeof(double));
    for (long i = 0; i < s->n; i++)
        for (long k = nl->start[i]; k < nl->start[i + 1]; k++) {
            long j = nl->nbr[k];
            double dx = s->x[i] - s->x[j], dy = s->y[i] - s->y[j];
            rh_le_image(s, &dx, &dy);
            double rs = s->rad[i] + s->rad[j], r2 = dx * dx + dy * dy;
            if (r2 >= rs * rs || r2 == 0.0) continue;
            double r = sqrt(r2), delta = rs - r, f = kn * delta / r;
            s->fx[i] += f * dx, s->fy[i] += f * dy;
            s->fx[j] -= f * dx, s->fy[j] -= f * dy;
            e += 0.5 * kn * delta * delta;
            double ov = delta / fmin(s->rad[i], s->rad[j]);
            if (ov > mo) mo = ov;
        }
    double fmax2 = 0.0;
    for (long i = 0; i < s->n; i++) {
        double f2 = s->fx[i] * s->fx[i] + s->fy[i] * s->fy[i];
        if (f2 > fmax2) fmax2 = f2;
    }
    *energy = e;
    *maxov = mo;
    return sqrt(fmax2);
}

/* lees_edwards.h's wrap, with the x taken back by a floor: a relaxation step is not bounded
 * as a step of the integrator is. */
static void wrap(rh_sim *s, long i)
{
    const double L = s->L;
    if (s->y[i] >= L) {
        s->y[i] -= L;
        s->x[i] = rh_le_cross_x(s->x[i], 1, s->offset);
        s->vx[i] -= s->gdot * L;
    } else if (s->y[i] < 0.0) {
        s->y[i] += L;
        s->x[i] = rh_le_cross_x(s->x[i], -1, s->offset);
        s->vx[i] += s->gdot * L;
        if (s->y[i] >= L) s->y[i] = nextafter(L, 0.0); /* -tiny + L rounded up to L */
    }
    s->x[i] -= L * floor(s->x[i] / L);
    if (s->x[i] >= L) s->x[i] = 0.0;
    if (s->y[i] >= L || s->y[i] < 0.0) s->y[i] = 0.0;
}

/* FIRE on positions only; velocities and springs of the sample are not touched (the
 * caller decides what they become).  Stops when max |F| < ftol, or when no overlap exceeds
 * ovtol of a radius (ovtol > 0), or after max_iter iterations. */
static int fire(rh_sim *s, int max_iter, double ftol, double ovtol)
{
    const long n = s->n;
    /* the sample's own velocity arrays serve as the minimiser's: rebuilds permute them
     * with the particles, and the caller resets them afterwards */
    double *vx = s->vx, *vy = s->vy;
    for (long i = 0; i < n; i++)
        vx[i] = vy[i] = 0.0;
    double dt = 0.05, alpha = 0.1;
    const double dtmax = 0.5;
    int npos = 0, it;
    double e, mo;
    s->nl.nbuild = 0;
    if (rh_nlist_build(s) < 0) return RH_ENOMEM;
    double fmax = elastic_forces(s, &e, &mo);
    for (it = 0; it < max_iter; it++) {
        if (fmax < ftol || (ovtol > 0 && mo < ovtol)) break;
        double P = 0, vv = 0, ff = 0;
        for (long i = 0; i < n; i++) {
            P += vx[i] * s->fx[i] + vy[i] * s->fy[i];
            vv += vx[i] * vx[i] + vy[i] * vy[i];
            ff += s->fx[i] * s->fx[i] + s->fy[i] * s->fy[i];
        }
        double sv = sqrt(vv), sf = sqrt(ff);
        if (P > 0) {
            double mix = sf > 0 ? alpha * sv / sf : 0;
            for (long i = 0; i < n; i++) {
                vx[i] = (1 - alpha) * vx[i] + mix * s->fx[i];
                vy[i] = (1 - alpha) * vy[i] + mix * s->fy[i];
            }
            if (++npos > 5) {
                dt = fmin(dt * 1.1, dtmax);
                alpha *= 0.99;
            }
        } else {
            npos = 0;
            dt *= 0.5;
            alpha = 0.1;
            for (long i = 0; i < n; i++)
                vx[i] = vy[i] = 0.0;
        }
        /* semi-implicit Euler with unit masses */
        double d2max = 0;
        for (long i = 0; i < n; i++) {
            vx[i] += dt * s->fx[i];
            vy[i] += dt * s->fy[i];
            double ddx = dt * vx[i], ddy = dt * vy[i];
            s->x[i] += ddx;
            s->y[i] += ddy;
            double d2 = ddx * ddx + ddy * ddy;
            if (d2 > d2max) d2max = d2;
            wrap(s, i);
        }
        /* conservative: rebuild when the summed per-step maxima could exceed half a skin */
        s->nl.dmax2 += d2max + 2 * sqrt(s->nl.dmax2 * d2max);
        if (rh_nlist_needs_build(s) && rh_nlist_build(s) < 0) return RH_ENOMEM;
        fmax = elastic_forces(s, &e, &mo);
    }
    return it;
}

int rh_relax(rh_sim *s, int max_iter, double ftol)
{
    return fire(s, max_iter, ftol, 0.0);
}

/* Forces at the current state (contact + drag), so that the first half kick has f(t). */
static void initial_forces(rh_sim *s)
{
    s->nl.nbuild = 0;
    rh_nlist_build(s);
    if (s->vex != s->vx)
        for (long i = 0; i < s->n; i++)
            s->vex[i] = s->vx[i], s->vey[i] = s->vy[i], s->wex[i] = s->w[i];
    rh_contact_forces_setup(s);
    for (long i = 0; i < s->n; i++) {
        s->fx[i] -= s->p.zeta * (s->vx[i] - s->gdot * s->y[i]);
        s->fy[i] -= s->p.zeta * s->vy[i];
    }
    rh_obs_refresh(s);
}

static void set_masses(rh_sim *s, long i, double r)
{
    const rh_params *p = &s->p;
    double area = M_PI * r * r;
    s->rad[i] = r;
    s->mass[i] = p->density * (p->mass_model == RH_MASS_SPHERE ? 4.0 / 3.0 * r * area : area);
    s->minv[i] = 1.0 / s->mass[i];
    s->iinv[i] = 1.0 / (p->inertia * s->mass[i] * r * r);
}

int rh_config_check(const rh_params *p, long n, double L, const double *x, const double *y,
                    const double *rad, const double *vx, const double *vy, const double *w,
                    int wrapped, double *phi_out, char *why, size_t whylen)
{
    if (!isfinite(L)) {
        snprintf(why, whylen, "box side %g is not finite", L);
        return RH_EINVAL;
    }
    if (!(L > 2.0 * (2.0 * p->r_large + p->skin))) {
        snprintf(why, whylen, "box side %.6g too small for the minimum-image convention", L);
        return RH_ERANGE;
    }
    const double lo = wrapped ? 0.0 : -L, hi = wrapped ? L : 2.0 * L;
    double area = 0.0;
    for (long i = 0; i < n; i++) {
        if (!(isfinite(rad[i]) && isfinite(x[i]) && isfinite(y[i]))) {
            snprintf(why, whylen, "disk %ld: radius or position not finite", i);
            return RH_EINVAL;
        }
        if (!(rad[i] > 0 && rad[i] <= p->r_large * (1 + 1e-12))) {
            snprintf(why, whylen, "disk %ld: radius %.6g outside (0, r_large=%.6g]", i, rad[i],
                     p->r_large);
            return RH_ERANGE;
        }
        if (!(x[i] >= lo && x[i] < hi && y[i] >= lo && y[i] < hi)) {
            snprintf(why, whylen, "disk %ld: position (%.6g, %.6g) outside %s [%.6g, %.6g)", i,
                     x[i], y[i], wrapped ? "the box" : "the box and its neighbouring images", lo,
                     hi);
            return RH_ERANGE;
        }
        if ((vx && !isfinite(vx[i])) || (vy && !isfinite(vy[i])) || (w && !isfinite(w[i]))) {
            snprintf(why, whylen, "disk %ld: velocity not finite", i);
            return RH_EINVAL;
        }
        area += M_PI * rad[i] * rad[i];
    }
    const rh_param_desc *d = rh_params_find("phi");
    const double phi = area / (L * L);
    if (!(phi >= d->min && phi <= d->max)) {
        snprintf(why, whylen,
                 "%ld disks in a box of side %.6g: area fraction phi=%.6g outside [%g, %g]", n, L,
                 phi, d->min, d->max);
        return RH_ERANGE;
    }
    if (phi_out) *phi_out = phi;
    return 0;
}

int rh_sim_set_configuration(rh_sim *s, double L, const double *x, const double *y,
                             const double *rad, const double *vx, const double *vy, const double *w,
                             char *why, size_t whylen)
{
    return rh_sim_set_configuration_le(s, L, 0.0, x, y, rad, vx, vy, w, why, whylen);
}

int rh_sim_set_configuration_le(rh_sim *s, double L, double offset, const double *x,
                                const double *y, const double *rad, const double *vx,
                                const double *vy, const double *w, char *why, size_t whylen)
{
    int rc = rh_config_check(&s->p, s->n, L, x, y, rad, vx, vy, w, 0, NULL, why, whylen);
    if (rc < 0) return rc;
    if (!isfinite(offset)) {
        snprintf(why, whylen, "image offset %g is not finite", offset);
        return RH_EINVAL;
    }
    offset = rh_le_offset_reduce(L, offset);
    s->L = L;
    s->offset = offset;
    s->step = 0;
    s->time = s->time_c = s->strain = s->strain_c = 0.0;
    double area = 0;
    for (long i = 0; i < s->n; i++) {
        s->tag[i] = i;
        set_masses(s, i, rad[i]);
        area += M_PI * rad[i] * rad[i];
        s->x[i] = x[i], s->y[i] = y[i];
        s->vx[i] = vx ? vx[i] : s->gdot * y[i];
        s->vy[i] = vy ? vy[i] : 0.0;
        s->w[i] = w ? w[i] : 0.0;
        double g = s->gdot;
        /* the given positions wrapped through the images at the given offset (x by the
         * offset across y); the velocities are taken as given */
        s->gdot = 0.0;
        wrap(s, i);
        s->gdot = g;
    }
    s->p.phi = area / (L * L);
    if (s->nl.hx)
        for (long k = 0; k < s->nl.cap; k++)
            s->nl.hx[k] = s->nl.hy[k] = 0.0;
    initial_forces(s);
    s->prepared = 1;
    return 0;
}

double rh_box_side(const rh_params *p, long nlarge);
double rh_box_side(const rh_params *p, long nlarge)
{
    double area = M_PI * ((double)nlarge * p->r_large * p->r_large +
                          (double)(p->n - nlarge) * p->r_small * p->r_small);
    return sqrt(area / p->phi);
}

int rh_sim_prepare(rh_sim *s, char *why, size_t whylen)
{
    const rh_params *p = &s->p;
    const long n = s->n;
    long nlarge = (long)floor(p->frac_large * (double)n);
    double L = rh_box_side(p, nlarge);
    double rlist = 2.0 * p->r_large + p->skin;
    if (L <= 2.0 * rlist) {
        snprintf(why, whylen,
                 "box side %.4g is below twice the neighbour cutoff %.4g: N=%ld is too small "
                 "at phi=%.4g for the minimum-image convention",
                 L, 2.0 * rlist, n, p->phi);
        return RH_ERANGE;
    }
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    if (!rng) return RH_ENOMEM;
    gsl_rng_set(rng, (unsigned long)p->seed);
    s->L = L;
    s->offset = 0.0;
    s->step = 0;
    s->time = s->time_c = s->strain = s->strain_c = 0.0;
    for (long i = 0; i < n; i++) {
        /* large disks spread evenly over the tags (Bresenham), so any prefix keeps the
         * mixture's ratio; nlarge = floor(n f) in all */
        int large =
            (long)floor((double)(i + 1) * p->frac_large) > (long)floor((double)i * p->frac_large);
        s->tag[i] = i;
        set_masses(s, i, large ? p->r_large : p->r_small);
        s->x[i] = gsl_rng_uniform(rng) * L;
        s->y[i] = gsl_rng_uniform(rng) * L;
        s->w[i] = 0.0;
    }
    gsl_rng_free(rng);
    if (s->nl.hx) {
        rh_nlist_history_enable(s, 0);
        rh_nlist_history_enable(s, s->p.mu > 0);
    }
    s->nl.npairs = 0;
    double g = s->gdot;
    s->gdot = 0.0;
    fire(s, 200000, 1e-8 * p->kn, 0.0);
    s->gdot = g;
    for (long i = 0; i < n; i++) {
        s->vx[i] = g * s->y[i];
        s->vy[i] = 0.0;
        s->w[i] = 0.0;
    }
    if (s->nl.hx)
        for (long k = 0; k < s->nl.cap; k++)
            s->nl.hx[k] = s->nl.hy[k] = 0.0;
    initial_forces(s);
    s->prepared = 1;
    return 0;
}

int rh_sim_set_phi(rh_sim *s, double phi, char *why, size_t whylen)
{
    const rh_param_desc *d = rh_params_find("phi");
    if (!(phi >= d->min && phi <= d->max)) {
        snprintf(why, whylen, "phi=%.17g outside [%g, %g]", phi, d->min, d->max);
        return RH_ERANGE;
    }
    if (!s->prepared) {
        s->p.phi = phi;
        return 0;
    }
    double f = sqrt(s->p.phi / phi);
    double rlist = 2.0 * s->p.r_large + s->p.skin;
    if (s->L * f <= 2.0 * rlist) {
        snprintf(why, whylen, "phi=%.6g makes the box (%.4g) too small for N=%ld", phi, s->L * f,
                 s->n);
        return RH_ERANGE;
    }
    for (long i = 0; i < s->n; i++) {
        double ux = s->vx[i] - s->gdot * s->y[i];
        s->x[i] *= f;
        s->y[i] *= f;
        s->vx[i] = ux + s->gdot * s->y[i];
    }
    s->L *= f;
    s->offset = rh_le_offset_reduce(s->L, s->offset * f);
    s->p.phi = phi;
    /* x < L does not make x f < L f in floating point (x f may round up to it): back into
     * [0, L), where rh_config_check wants a running sample's disks */
    {
        double g0 = s->gdot;
        s->gdot = 0.0;
        for (long i = 0; i < s->n; i++)
            if (!(s->x[i] < s->L && s->y[i] < s->L)) wrap(s, i);
        s->gdot = g0;
    }
    /* remove the overlaps the compression created beyond a tenth of a radius; the
     * structure and the springs of the contacts that stay closed are kept */
    double g = s->gdot;
    s->gdot = 0.0; /* the minimiser's velocities carry no affine part */
    fire(s, 20000, 1e-8 * s->p.kn, 0.1);
    s->gdot = g;
    for (long i = 0; i < s->n; i++) {
        s->vx[i] = g * s->y[i];
        s->vy[i] = 0.0;
    }
    initial_forces(s);
    return 0;
}
