/* Time step: velocity Verlet for translation and rotation, with drag to the affine flow.
 *
 *   before: x, v, w at t; f, tq the forces at t (contact + drag)
 *   v += f dt/2m, w += tq dt/2I                    (half kick)
 *   x += v dt; Lees-Edwards wrap (a particle leaving through the top re-enters at the
 *        bottom shifted by -offset in x with v_x - gdot L, and vice versa)
 *   forces at t+dt: contacts, then drag F = -zeta (v_e - gdot y e_x)
 *   v += f dt/2m, w += tq dt/2I                    (second half kick)
 *   after: x, v, w, f, tq at t+dt.
 *
 * Velocity-dependent forces (dashpots, drag) need the velocity at t+dt, which is not known
 * yet (the tangential spring's increment is a displacement: it takes the half-step
 * velocities the drift used, in both modes; see contact.c).  LAMMPS uses the half-step
 * velocity v_e = v(t+dt/2): the error in the force is O(dt), so the dissipative dynamics is
 * only first-order accurate.
 * veval=predict (the default) uses v_e = v(t) + dt f(t)/m, which differs from v(t+dt) by
 * O(dt^2) and makes the scheme second order for the dissipative forces too; veval=half
 * reproduces LAMMPS. */
#include <math.h>
#include <stdio.h>

#include "error.h"
#include "state.h"

static inline void kahan_add(double *sum, double *c, double v)
{
    double y = v - *c, t = *sum + y;
    *c = (t - *sum) - y;
    *sum = t;
}

int rh_integrate_step(rh_sim *s)
{
    const rh_params *p = &s->p;
    const long n = s->n;
    const double dt = p->dt, hdt = 0.5 * dt, L = s->L, gdot = s->gdot;
    const int rot = p->mu > 0.0, predict = p->veval == RH_VEVAL_PREDICT;
    double *restrict x = s->x, *restrict y = s->y, *restrict vx = s->vx, *restrict vy = s->vy;
    double *restrict w = s->w, *restrict fx = s->fx, *restrict fy = s->fy, *restrict tq = s->tq;
    const double *restrict minv = s->minv, *restrict iinv = s->iinv;
    double *restrict ax = s->ax, *restrict ay = s->ay;

    /* the box at t+dt; lees=lammps keeps the offset of t for this step's wrap and forces
     * and advances it after them, as LAMMPS's fix deform does at end_of_step */
    double off_next = s->offset + gdot * dt * L;
    if (off_next >= L) off_next -= L;
    if (off_next < 0.0) off_next += L;
    if (off_next >= L || off_next < 0.0) off_next = fmod(fmod(off_next, L) + L, L);
    const int lag = p->lees == RH_LEES_LAMMPS;
    if (!lag) s->offset = off_next;
    const double off = s->offset;
    kahan_add(&s->strain, &s->strain_c, gdot * dt);
    kahan_add(&s->time, &s->time_c, dt);
    s->step++;
    s->nl.strain_since += fabs(gdot * dt);

    double dmax2 = s->nl.dmax2, jump2 = 0.0;
    long jumper = -1;
    for (long i = 0; i < n; i++) {
        const double c = hdt * minv[i];
        vx[i] += c * fx[i];
        vy[i] += c * fy[i];
        if (rot) w[i] += hdt * iinv[i] * tq[i];
        const double ux = vx[i] - gdot * y[i], uy = vy[i];
        x[i] += vx[i] * dt;
        y[i] += vy[i] * dt;
        const double jx = ux * dt, jy = uy * dt, j2 = jx * jx + jy * jy;
        if (j2 > jump2) jump2 = j2, jumper = i;
        ax[i] += jx;
        ay[i] += jy;
        const double d2 = ax[i] * ax[i] + ay[i] * ay[i];
        if (d2 > dmax2) dmax2 = d2;
        if (y[i] >= L) {
            y[i] -= L;
            x[i] -= off;
            vx[i] -= gdot * L;
        } else if (y[i] < 0.0) {
            y[i] += L;
            x[i] += off;
            vx[i] += gdot * L;
            if (y[i] >= L) y[i] = nextafter(L, 0.0); /* -tiny + L rounded up to L */
        }
        /* after the shift |x| < 3L; a particle faster than L per step is caught below */
        x[i] += x[i] < 0.0 ? L : 0.0;
        x[i] += x[i] < 0.0 ? L : 0.0;
        x[i] -= x[i] >= L ? L : 0.0;
        x[i] -= x[i] >= L ? L : 0.0;
        if (!(x[i] >= 0.0 && x[i] < L && y[i] >= 0.0 && y[i] < L)) {
            x[i] = fmod(fmod(x[i], L) + L, L); /* runaway or NaN: flagged as trouble */
            y[i] = fmod(fmod(y[i], L) + L, L);
            if (!(x[i] >= 0.0 && x[i] < L)) x[i] = 0.0;
            if (!(y[i] >= 0.0 && y[i] < L)) y[i] = 0.0;
            jump2 = INFINITY, jumper = i;
        }
        if (predict) {
            s->vex[i] = vx[i] + c * fx[i];
            s->vey[i] = vy[i] + c * fy[i];
            if (rot) s->wex[i] = w[i] + hdt * iinv[i] * tq[i];
        }
    }
    s->nl.dmax2 = dmax2;

    if (rh_nlist_needs_build(s)) {
        int rc = rh_nlist_build(s);
        if (rc < 0) return rc;
    }
    rh_contact_forces(s);
    if (lag) s->offset = off_next;

    /* drag, second half kick, and the kinetic observables */
    const double zeta = p->zeta;
    const double *restrict vex = s->vex, *restrict vey = s->vey;
    const double *restrict mass = s->mass;
    double kxx = 0, kyy = 0, kxy = 0, ek = 0, er = 0, u2 = 0, ddrag = 0;
    for (long i = 0; i < n; i++) {
        const double uex = vex[i] - gdot * y[i], uey = vey[i];
        fx[i] -= zeta * uex;
        fy[i] -= zeta * uey;
        ddrag += uex * uex + uey * uey;
        const double c = hdt * minv[i];
        vx[i] += c * fx[i];
        vy[i] += c * fy[i];
        if (rot) {
            w[i] += hdt * iinv[i] * tq[i];
            er += w[i] * w[i] / iinv[i];
        }
        const double ux = vx[i] - gdot * y[i], uy = vy[i];
        kxx += mass[i] * ux * ux;
        kyy += mass[i] * uy * uy;
        kxy += mass[i] * ux * uy;
        u2 += ux * ux + uy * uy;
    }
    ek = 0.5 * (kxx + kyy);
    rh_obs *o = &s->obs;
    const double inv_a = 1.0 / (L * L);
    const double wyx = o->pyx * L * L; /* contact virial W_yx */
    o->pxx += kxx * inv_a;
    o->pyy += kyy * inv_a;
    o->pxy += kxy * inv_a;
    o->pyx += kxy * inv_a;
    o->sxy = -o->pxy;
    o->p = 0.5 * (o->pxx + o->pyy);
    o->n1 = -(o->pxx - o->pyy);
    o->ekin = ek;
    o->erot = 0.5 * er;
    o->etot = o->ekin + o->erot + o->eel;
    o->diss_drag = zeta * ddrag;
    o->power = -gdot * (kxy + wyx);
    o->dv2 = n ? u2 / (double)n : 0.0;
    o->step = s->step;
    o->time = s->time;
    o->strain = s->strain;
    o->gdot = gdot;
    o->offset = s->offset;

    if (!isfinite(o->pxx + o->pyy + o->pxy + o->ekin + o->erot + o->eel)) {
        snprintf(s->trouble, sizeof s->trouble, "non-finite stress or energy at step %ld",
                 s->step);
        return RH_EUNSTABLE;
    }
    if (o->max_overlap > 1.0) {
        snprintf(s->trouble, sizeof s->trouble,
                 "overlap of %.3g radii at step %ld: the springs are too soft or dt too large "
                 "for this rate",
                 o->max_overlap, s->step);
        return RH_EUNSTABLE;
    }
    if (jump2 > p->skin * p->skin) {
        snprintf(s->trouble, sizeof s->trouble,
                 "particle %ld moved %.3g relative to the flow in one step (skin %.3g) at step "
                 "%ld",
                 jumper >= 0 ? s->tag[jumper] : -1L, sqrt(jump2), p->skin, s->step);
        return RH_EUNSTABLE;
    }
    return 0;
}

/* Observables of the present state outside a step (after prepare, set-phi, a given
 * configuration, a load): the contact parts are those rh_contact_forces_setup() left. */
void rh_obs_refresh(rh_sim *s)
{
    const double L = s->L, gdot = s->gdot, inv_a = 1.0 / (L * L);
    double kxx = 0, kyy = 0, kxy = 0, er = 0, u2 = 0, ddrag = 0;
    for (long i = 0; i < s->n; i++) {
        const double ux = s->vx[i] - gdot * s->y[i], uy = s->vy[i];
        kxx += s->mass[i] * ux * ux;
        kyy += s->mass[i] * uy * uy;
        kxy += s->mass[i] * ux * uy;
        u2 += ux * ux + uy * uy;
        if (s->p.mu > 0.0) er += s->w[i] * s->w[i] / s->iinv[i];
    }
    ddrag = s->p.zeta * u2;
    rh_obs *o = &s->obs;
    const double wyx = o->pyx * L * L;
    o->pxx += kxx * inv_a;
    o->pyy += kyy * inv_a;
    o->pxy += kxy * inv_a;
    o->pyx += kxy * inv_a;
    o->sxy = -o->pxy;
    o->p = 0.5 * (o->pxx + o->pyy);
    o->n1 = -(o->pxx - o->pyy);
    o->ekin = 0.5 * (kxx + kyy);
    o->erot = 0.5 * er;
    o->etot = o->ekin + o->erot + o->eel;
    o->diss_drag = ddrag;
    o->diss_fric = 0.0; /* no step was made */
    o->power = -gdot * (kxy + wyx);
    o->dv2 = s->n ? u2 / (double)s->n : 0.0;
    o->step = s->step;
    o->time = s->time;
    o->strain = s->strain;
    o->gdot = gdot;
    o->offset = s->offset;
}
