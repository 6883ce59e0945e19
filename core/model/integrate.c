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
 * reproduces LAMMPS.
 *
 * The two particle loops are written once, inline, with the switches (rotation, predicted
 * velocities) as arguments that each caller fixes, so the compiler drops what a scene does
 * not need.  With threads (core/model/team.h) the whole step runs on the team, in fixed parts
 * (state.h: rh_part_slot) that the threads take in consecutive runs: the particle loops
 * over the parts' slots, the contact forces over the pairs the parts' slots own (each
 * part's forces on its own slots in place, on partners across its borders into a buffer
 * of its own, added by the partners' part before its kick), the bookkeeping between the
 * drift and the forces (a wrap, a rebuild) on thread 0 when one is due, and the parts'
 * partial sums (displacements, kinetic stress, energies) combined in part order: bitwise
 * reproducible, and the same for 2 to 8 threads. */
#include <math.h>
#include <stdio.h>
#include <time.h>

#include "contact.h"
#include "error.h"
#include "integrate.h"
#include "neighbor.h"
#include "simd.h"
#include "state.h"
#include "team.h"

static inline void kahan_add(double *sum, double *c, double v)
{
    double y = v - *c, t = *sum + y;
    *c = (t - *sum) - y;
    *sum = t;
}

/* The loops are branch-free so that the compiler vectorises them (RH_SIMD, simd.h:
 * OpenMP's simd, which also lets it split the sums and maxima into vector lanes; the lane
 * count is fixed when the program is built, so results stay bitwise reproducible;
 * core/CMakeLists.txt
 * compiles this file with -fno-trapping-math, without which the selects would be branches:
 * it changes no result).  Rare events (a particle out of the box after the wrap: a runaway
 * or NaN) are detected from the sums and dealt with in a separate pass. */

/* What the first loop finds: the largest squared non-affine displacement since the list
 * build, the largest squared displacement relative to the flow in this step (each
 * particle's is left in s->tmp, for the trouble report), their sum, which is not finite
 * when a particle became NaN, and how many particles left the box (to be wrapped). */
typedef struct {
    _Alignas(64) double dmax2; /* one cache line per part: threads write their own */
    double jump2, jsum, outside;
} drift_t;

/* Half kick with f(t), drift, displacement bookkeeping, predicted velocities; slots
 * i0..i1.  The Lees-Edwards wrap is left to wrap(): only a few particles per thousand
 * steps cross the box's edges. */
static inline __attribute__((always_inline)) void kick_drift(rh_sim *s, long i0, long i1, int rot,
                                                             int predict, drift_t *out)
{
    const double dt = s->p.dt, hdt = 0.5 * dt, L = s->L, gdot = s->gdot;
    double *restrict x = s->x, *restrict y = s->y, *restrict vx = s->vx, *restrict vy = s->vy;
    double *restrict w = s->w, *restrict ax = s->ax, *restrict ay = s->ay, *restrict j2o = s->tmp;
    const double *restrict fx = s->fx, *restrict fy = s->fy, *restrict tq = s->tq;
    const double *restrict minv = s->minv, *restrict iinv = s->iinv;
    double *restrict vex = s->vex, *restrict vey = s->vey, *restrict wex = s->wex;
    double dmax2 = out->dmax2, jump2 = 0.0, jsum = 0.0, outside = 0.0;
    RH_SIMD(reduction(max : dmax2, jump2) reduction(+ : jsum, outside))
    for (long i = i0; i < i1; i++) {
        const double c = hdt * minv[i], fxi = fx[i], fyi = fy[i];
        const double vxi = vx[i] + c * fxi, vyi = vy[i] + c * fyi;
        const double jx = (vxi - gdot * y[i]) * dt, jy = vyi * dt, j2 = jx * jx + jy * jy;
        const double xi = x[i] + vxi * dt, yi = y[i] + vyi * dt;
        j2o[i] = j2;
        jsum += j2;
        jump2 = j2 > jump2 ? j2 : jump2;
        const double axi = ax[i] + jx, ayi = ay[i] + jy, d2 = axi * axi + ayi * ayi;
        ax[i] = axi, ay[i] = ayi;
        dmax2 = d2 > dmax2 ? d2 : dmax2;
        outside += xi < 0.0 || xi >= L || yi < 0.0 || yi >= L ? 1.0 : 0.0;
        x[i] = xi, y[i] = yi, vx[i] = vxi, vy[i] = vyi;
        if (predict) vex[i] = vxi + c * fxi, vey[i] = vyi + c * fyi;
        if (rot) {
            const double ci = hdt * iinv[i], wi = w[i] + ci * tq[i];
            w[i] = wi;
            if (predict) wex[i] = wi + ci * tq[i];
        }
    }
    out->dmax2 = dmax2, out->jump2 = jump2, out->jsum = jsum, out->outside = outside;
}

/* The Lees-Edwards wrap of the particles that left the box in the drift: out through the
 * top, in at the bottom behind by the offset with v_x - gdot L, and vice versa.  A particle
 * that is still outside (it moved more than L in one step) or NaN is put back into the box
 * and flagged as trouble through an infinite jump; returns how many. */
static long wrap(rh_sim *s)
{
    long flagged = 0;
    const double L = s->L, off = s->offset, shift = s->gdot * s->L, hdt = 0.5 * s->p.dt;
    const int predict = s->p.veval == RH_VEVAL_PREDICT;
    for (long i = 0; i < s->n; i++) {
        double xi = s->x[i], yi = s->y[i];
        if (xi >= 0.0 && xi < L && yi >= 0.0 && yi < L) continue;
        if (!rh_le_wrap(L, off, shift, &xi, &yi, &s->vx[i])) {
            xi = fmod(fmod(xi, L) + L, L); /* runaway or NaN */
            yi = fmod(fmod(yi, L) + L, L);
            if (!(xi >= 0.0 && xi < L)) xi = 0.0;
            if (!(yi >= 0.0 && yi < L)) yi = 0.0;
            s->tmp[i] = INFINITY;
            flagged++;
        }
        s->x[i] = xi, s->y[i] = yi;
        if (predict) s->vex[i] = s->vx[i] + hdt * s->minv[i] * s->fx[i];
    }
    return flagged;
}

/* What the second loop sums: the kinetic stress and energies at t+dt. */
typedef struct {
    _Alignas(64) double kxx; /* one cache line per part */
    double kyy, kxy, er, u2, ddrag;
} kin_t;

/* Drag, second half kick, kinetic sums; slots i0..i1. */
static inline __attribute__((always_inline)) void drag_kick(rh_sim *s, long i0, long i1, int rot,
                                                            kin_t *out)
{
    const double hdt = 0.5 * s->p.dt, gdot = s->gdot, zeta = s->p.zeta;
    const double *restrict vex = s->vex, *restrict vey = s->vey, *restrict y = s->y;
    const double *restrict mass = s->mass, *restrict minv = s->minv, *restrict iinv = s->iinv;
    const double *restrict tq = s->tq;
    double *restrict fx = s->fx, *restrict fy = s->fy;
    double *restrict vx = s->vx, *restrict vy = s->vy, *restrict w = s->w;
    double kxx = 0, kyy = 0, kxy = 0, er = 0, u2 = 0, ddrag = 0;
    RH_SIMD(reduction(+ : kxx, kyy, kxy, er, u2, ddrag))
    for (long i = i0; i < i1; i++) {
        const double yi = y[i], uex = vex[i] - gdot * yi, uey = vey[i];
        const double fxi = fx[i] - zeta * uex, fyi = fy[i] - zeta * uey;
        fx[i] = fxi, fy[i] = fyi;
        ddrag += uex * uex + uey * uey;
        const double c = hdt * minv[i], vxi = vx[i] + c * fxi, vyi = vy[i] + c * fyi;
        vx[i] = vxi, vy[i] = vyi;
        if (rot) {
            const double wi = w[i] + hdt * iinv[i] * tq[i];
            w[i] = wi;
            er += wi * wi / iinv[i];
        }
        const double ux = vxi - gdot * yi, uy = vyi, mi = mass[i];
        kxx += mi * ux * ux;
        kyy += mi * uy * uy;
        kxy += mi * ux * uy;
        u2 += ux * ux + uy * uy;
    }
    *out = (kin_t){kxx, kyy, kxy, er, u2, ddrag};
}

RH_CLONES static void kick_drift_range(rh_sim *s, long i0, long i1, drift_t *out)
{
    const int rot = s->p.mu > 0.0, predict = s->p.veval == RH_VEVAL_PREDICT;
    if (rot && predict)
        kick_drift(s, i0, i1, 1, 1, out);
    else if (rot)
        kick_drift(s, i0, i1, 1, 0, out);
    else if (predict)
        kick_drift(s, i0, i1, 0, 1, out);
    else
        kick_drift(s, i0, i1, 0, 0, out);
}

RH_CLONES static void drag_kick_range(rh_sim *s, long i0, long i1, kin_t *out)
{
    if (s->p.mu > 0.0)
        drag_kick(s, i0, i1, 1, out);
    else
        drag_kick(s, i0, i1, 0, out);
}

/* The parts' displacement sums of the drift combined, in part order. */
static drift_t drift_total(const drift_t *dr, int np)
{
    drift_t d = dr[0];
    for (int q = 1; q < np; q++) {
        d.dmax2 = dr[q].dmax2 > d.dmax2 ? dr[q].dmax2 : d.dmax2;
        d.jump2 = dr[q].jump2 > d.jump2 ? dr[q].jump2 : d.jump2;
        d.jsum += dr[q].jsum, d.outside += dr[q].outside;
    }
    return d;
}

/* What decides whether a step needs bookkeeping between the drift and the forces, as it
 * was before the step: thread 0 changes the list in that bookkeeping while another thread
 * may still be deciding. */
typedef struct {
    rh_build_due build;
    int own_ok;
    double skin2;
} due_in;

static due_in due_before(const rh_sim *s)
{
    return (due_in){rh_nlist_due_now(s), s->nl.own_ok, s->p.skin * s->p.skin};
}

/* Whether the step needs that bookkeeping, on one thread: a wrap, a jump to report, a list
 * to build or to derive owners for (what between() does).  Most steps need none; each
 * thread decides it from the same sums and the same copy, so the team meets only when
 * one is due. */
static int between_due(const due_in *in, const drift_t *d)
{
    return d->outside > 0.0 || !isfinite(d->jsum) || d->jump2 > in->skin2 || !in->own_ok ||
           rh_nlist_due(&in->build, d->dmax2);
}

/* Between the drift and the forces, by one thread: the wrap, who jumped (before a rebuild
 * re-sorts the slots: s->tmp holds the jumps), the list.  Returns 0 or the rebuild's
 * error. */
static int between(rh_sim *s, const drift_t *d, double *jump2_out, long *jumper)
{
    const double skin2 = s->p.skin * s->p.skin;
    double jump2 = d->jump2;
    s->nl.dmax2 = d->dmax2;
    if ((d->outside > 0.0 || !isfinite(d->jsum)) && wrap(s) > 0) jump2 = INFINITY;
    *jumper = -1;
    if (jump2 > skin2)
        for (long i = 0, best = -1; i < s->n; i++)
            if (best < 0 || s->tmp[i] > s->tmp[best]) best = i, *jumper = s->tag[i];
    *jump2_out = jump2;
    if (rh_nlist_needs_build(s)) return rh_nlist_build(s);
    /* a list that came from a checkpoint */
    return !s->nl.own_ok && rh_nlist_owners(s) < 0 ? RH_ENOMEM : 0;
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* One step on the team: each thread runs its parts (nl.part_bnd) of every phase; what they
 * share. */
typedef struct {
    rh_sim *s;
    drift_t *dr;
    rh_cacc *acc;
    kin_t *kn;
    due_in due;
    double jump2;
    long jumper;
    int rc;
} step_job;

/* rh_sim_profile: the phase that just ended, timed from *c0 (which it moves on). */
static inline void mark(double *ph, int k, double *c0)
{
    if (!ph) return;
    const double c1 = now();
    ph[k] += c1 - *c0;
    *c0 = c1;
}

static void step_work(void *arg, int t, int nth)
{
    step_job *j = arg;
    rh_sim *s = j->s;
    rh_nlist *nl = &s->nl;
    rh_team *team = nl->team;
    const long n = s->n;
    const int np = nl->nparts, q0 = nl->part_bnd[t], q1 = nl->part_bnd[t + 1];
    double *ph = s->prof_on && t < RH_PROF_THREADS ? s->prof[t].t : NULL;
    double busy = 0, t0 = now(), c0 = t0;
    for (int q = q0; q < q1; q++)
        kick_drift_range(s, rh_part_slot(n, q, np), rh_part_slot(n, q + 1, np), &j->dr[q]);
    busy += now() - t0;
    mark(ph, RH_PH_DRIFT, &c0);
    rh_team_barrier(team);
    mark(ph, RH_PH_WAIT_DRIFT, &c0);
    const drift_t d = drift_total(j->dr, np);
    int rc = 0; /* j->rc is written only before a barrier all threads meet at */
    if (between_due(&j->due, &d)) {
        if (t == 0) j->rc = between(s, &d, &j->jump2, &j->jumper);
        rh_team_barrier(team);
        rc = j->rc;
    } else if (t == 0) { /* nothing to do: what between() would have left */
        s->nl.dmax2 = d.dmax2, j->jump2 = d.jump2, j->jumper = -1;
    }
    mark(ph, RH_PH_BETWEEN, &c0);
    if (rc < 0) return;
    t0 = now();
    for (int q = q0; q < q1; q++)
        rh_contact_part(s, q, np, s->p.dt, &j->acc[q]);
    busy += now() - t0;
    mark(ph, RH_PH_FORCE, &c0);
    rh_team_barrier(team);
    mark(ph, RH_PH_WAIT_FORCE, &c0);
    t0 = now();
    for (int q = q0; q < q1; q++) { /* the parts' buffers summed, then the kick */
        const long i0 = rh_part_slot(n, q, np), i1 = rh_part_slot(n, q + 1, np);
        rh_contact_sum(s, q, np);
        drag_kick_range(s, i0, i1, &j->kn[q]);
    }
    nl->busy[8 * t] += busy + now() - t0;
    mark(ph, RH_PH_KICK, &c0);
}

/* Every 32 steps: a part moves from the busier of two neighbouring threads to the other
 * when that evens their work by more than the noise of the clocks (3%: a part that moves
 * takes its particles' cache lines to the other core, and one that moves back and forth
 * with the noise costs more than it saves).  The results do not change: they depend on
 * the parts only. */
static void balance(rh_nlist *nl)
{
    if (++nl->busy_steps < 32) return;
    const int nth = nl->nscr;
    for (int t = 0; t + 1 < nth; t++) {
        const double a = nl->busy[8 * t], b = nl->busy[8 * (t + 1)];
        const int na = nl->part_bnd[t + 1] - nl->part_bnd[t];
        const int nb = nl->part_bnd[t + 2] - nl->part_bnd[t + 1];
        const double pa = na ? a / na : 0, pb = nb ? b / nb : 0; /* time per part */
        if (na > 1 && b + pb < 0.97 * a) /* t's last part to t + 1: faster for both */
            nl->part_bnd[t + 1]--;
        else if (nb > 1 && a + pa < 0.97 * b)
            nl->part_bnd[t + 1]++;
    }
    for (int t = 0; t < nth; t++)
        nl->busy[8 * t] = 0;
    nl->busy_steps = 0;
}

int rh_integrate_step(rh_sim *s)
{
    const rh_params *p = &s->p;
    const long n = s->n;
    const double dt = p->dt, L = s->L, gdot = s->gdot;

    /* the box at t+dt; lees=lammps keeps the offset of t for this step's wrap and forces
     * and advances it after them, as LAMMPS's fix deform does at end_of_step
     * (docs/validation.md, convention 1) */
    const double off = rh_le_offset_advance(L, s->offset, gdot * dt * L);
    const int lag = p->lees == RH_LEES_LAMMPS;
    if (!lag) s->offset = off;
    kahan_add(&s->strain, &s->strain_c, gdot * dt);
    kahan_add(&s->time, &s->time_c, dt);
    s->step++;
    s->nl.strain_since += fabs(gdot * dt);

    /* threads: the buffers and the team for a new thread count (once), else as many as
     * have them */
    if (s->nthreads > 1) rh_nlist_scratch(s, s->nthreads);
    const int nth = rh_contact_threads(s), np = nth > 1 ? s->nl.nparts : 1;
    drift_t dr[np];
    rh_cacc acc[np];
    kin_t kn[np];
    for (int q = 0; q < np; q++)
        dr[q] = (drift_t){s->nl.dmax2, 0.0, 0.0, 0.0};
    double jump2 = 0.0;
    long jumper = -1;
    int rc = 0;
    double *ph = s->prof_on ? s->prof[0].t : NULL, c0 = ph ? now() : 0.0;
    const double c_start = c0;
    if (nth == 1) {
        kick_drift_range(s, 0, n, &dr[0]);
        mark(ph, RH_PH_DRIFT, &c0);
        if ((rc = between(s, &dr[0], &jump2, &jumper)) < 0) return rc;
        mark(ph, RH_PH_BETWEEN, &c0);
        rh_contact_part(s, 0, 1, dt, &acc[0]);
        mark(ph, RH_PH_FORCE, &c0);
        drag_kick_range(s, 0, n, &kn[0]);
        mark(ph, RH_PH_KICK, &c0);
    } else {
        /* two barriers per step (three with a rebuild or a wrap), and the hand-over to the
         * team and back */
        step_job job = {s, dr, acc, kn, due_before(s), 0.0, -1, 0};
        rh_team_run(s->nl.team, step_work, &job);
        if (job.rc < 0) return job.rc;
        jump2 = job.jump2, jumper = job.jumper;
        balance(&s->nl);
    }
    rh_contact_finish(s, acc, np);
    if (lag) s->offset = off; /* nothing after the forces reads it */

    /* drag, second half kick, and the kinetic observables */
    kin_t k = kn[0];
    for (int t = 1; t < np; t++) {
        k.kxx += kn[t].kxx, k.kyy += kn[t].kyy, k.kxy += kn[t].kxy;
        k.er += kn[t].er, k.u2 += kn[t].u2, k.ddrag += kn[t].ddrag;
    }
    const double kxx = k.kxx, kyy = k.kyy, kxy = k.kxy, er = k.er, u2 = k.u2;
    const double ek = 0.5 * (kxx + kyy);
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
    o->diss_drag = p->zeta * k.ddrag;
    o->power = -gdot * (kxy + wyx);
    o->dv2 = n ? u2 / (double)n : 0.0;
    o->step = s->step;
    o->time = s->time;
    o->strain = s->strain;
    o->gdot = gdot;
    o->offset = s->offset;
    if (ph) {
        ph[RH_PH_STEP] += now() - c_start;
        s->prof_steps++;
        s->prof_threads = nth;
    }

    if (!isfinite(o->pxx + o->pyy + o->pxy + o->ekin + o->erot + o->eel)) {
        snprintf(s->trouble, sizeof s->trouble, "non-finite stress or energy at step %ld", s->step);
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
                 jumper, sqrt(jump2), p->skin, s->step);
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
