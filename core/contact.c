/* Contact forces: linear spring-dashpot normal force, tangential spring with Coulomb cap.
 *
 * For a pair i, j with r_ij = r_i - r_j (Lees-Edwards minimum image), n = r_ij / r,
 * overlap delta = R_i + R_j - r > 0, relative velocity v_r = v_i - v_j (+ the image shift):
 *   normal      F_n = k_n delta - gamma_n m* (v_r . n)        (m* = 1, or m_i m_j/(m_i+m_j))
 *   slip vel.   v_t = v_r - (v_r . n) n + (a_i w_i + a_j w_j) (n_y, -n_x)
 *   spring      xi <- |xi| (xi - (xi.n) n)/|xi - (xi.n) n|   (rotated into the tangent
 *                                                              plane, length kept)
 *               xi <- xi + v_t' dt   (v_t' the slip from the half-step velocities v(t+dt/2)
 *                                      that moved the positions, with predict along the
 *                                      tangent at t+dt/2: the midpoint rule; with half
 *                                      along n(t+dt), = v_t as in LAMMPS; none at setup)
 *               F_t = -k_t xi - gamma_t m* v_t
 *   Coulomb     if |F_t| > mu |F_n|:  F_t <- mu|F_n| F_t/|F_t| and xi is rescaled so that
 *               -k_t xi - gamma_t m* v_t equals the capped force (slip)
 *   force on i  F_n n + F_t, on j the opposite; torque on i -a_i (n x F_t), on j -a_j (n x F_t)
 *               with the arm a = R - delta/2 (contact point) or R; arm=granular takes
 *               the contact point for the torque but R for the slip, as LAMMPS granular.
 * This is LAMMPS's `pair granular hooke ... tangential linear_history ... damping velocity`
 * update order.  Frictional dissipation, per step: the spring energy the cap removes less
 * k_t dxi.(xi_trial - xi_capped)/2 (which makes it the work of the trapezoid force the
 * integrator applies, minus the spring's energy change: the budget closes at O(dt^2)), and
 * the energy and last work of the spring of a contact that opens.
 *
 * The springs are kept only while mu > 0: the frictionless kernel below skips the whole
 * tangential machinery (and the integrator skips rotations). */
#include <math.h>
#include <string.h>

#include "state.h"

typedef struct {
    double wxx, wyy, wxy, wyx, eel, ddash, dfric, maxov;
    long nc, ns;
} acc_t;

static void finish(rh_sim *s, const acc_t *a)
{
    double inv_a = 1.0 / (s->L * s->L);
    rh_obs *o = &s->obs;
    o->pxx = a->wxx * inv_a; /* kinetic part added by the integrator */
    o->pyy = a->wyy * inv_a;
    o->pxy = a->wxy * inv_a;
    o->pyx = a->wyx * inv_a;
    o->eel = a->eel;
    o->diss_dashpot = a->ddash;
    o->diss_fric = a->dfric / s->p.dt;
    o->ncontact = a->nc;
    o->nslide = a->ns;
    o->max_overlap = a->maxov;
    o->z = s->n ? 2.0 * (double)a->nc / (double)s->n : 0.0;
    o->frac_slide = a->nc ? (double)a->ns / (double)a->nc : 0.0;
}

static void frictionless(rh_sim *s)
{
    const rh_params *p = &s->p;
    const rh_nlist *nl = &s->nl;
    const double kn = p->kn, gn = p->gn, L = s->L, half = 0.5 * L, off = s->offset;
    const double shift = s->gdot * L;
    const int reduced = p->dashpot == RH_DASHPOT_REDUCED;
    const double *restrict x = s->x, *restrict y = s->y, *restrict rad = s->rad;
    const double *restrict vx = s->vex, *restrict vy = s->vey, *restrict m = s->mass;
    double *restrict fx = s->fx, *restrict fy = s->fy;
    acc_t a = {0};
    for (long i = 0; i < s->n; i++) {
        const double xi = x[i], yi = y[i], ri = rad[i], vxi = vx[i], vyi = vy[i];
        double fxi = 0, fyi = 0;
        for (long k = nl->start[i]; k < nl->start[i + 1]; k++) {
            const long j = nl->nbr[k];
            double dx = xi - x[j], dy = yi - y[j], dvs = 0;
            if (dy > half) {
                dy -= L, dx -= off, dvs = -shift;
            } else if (dy < -half) {
                dy += L, dx += off, dvs = shift;
            }
            /* |dx| < 2L here: two branch-free-friendly wraps instead of rint(dx/L) */
            dx -= dx > half ? L : 0.0;
            dx -= dx > half ? L : 0.0;
            dx += dx < -half ? L : 0.0;
            dx += dx < -half ? L : 0.0;
            const double rs = ri + rad[j], r2 = dx * dx + dy * dy;
            if (r2 >= rs * rs) continue;
            const double r = sqrt(r2), rinv = 1.0 / r, nx = dx * rinv, ny = dy * rinv;
            const double delta = rs - r;
            const double vn = (vxi - vx[j] + dvs) * nx + (vyi - vy[j]) * ny;
            const double meff = reduced ? m[i] * m[j] / (m[i] + m[j]) : 1.0;
            const double fn = kn * delta - gn * meff * vn;
            const double Fx = fn * nx, Fy = fn * ny;
            fxi += Fx, fyi += Fy;
            fx[j] -= Fx, fy[j] -= Fy;
            a.wxx += dx * Fx, a.wyy += dy * Fy, a.wxy += dx * Fy, a.wyx += dy * Fx;
            a.eel += 0.5 * kn * delta * delta;
            a.ddash += gn * meff * vn * vn;
            const double ov = delta / (ri < rad[j] ? ri : rad[j]);
            if (ov > a.maxov) a.maxov = ov;
            a.nc++;
        }
        fx[i] += fxi, fy[i] += fyi;
    }
    finish(s, &a);
}

static void frictional(rh_sim *s, double dth)
{
    const rh_params *p = &s->p;
    const rh_nlist *nl = &s->nl;
    const double kn = p->kn, gn = p->gn, kt = p->kt, gt = p->gt, mu = p->mu;
    const double L = s->L, half = 0.5 * L, off = s->offset, shift = s->gdot * L;
    const int reduced = p->dashpot == RH_DASHPOT_REDUCED;
    /* lever of the torque, and lever of the spin in the slip velocity: the same one
     * (contact: R - delta/2, radius: R) makes the contact's work on the spins exactly the
     * spring's and dashpot's, so the energy budget closes; LAMMPS granular mixes them */
    const int torque_at_contact = p->arm != RH_ARM_RADIUS;
    const int slip_at_contact = p->arm == RH_ARM_CONTACT;
    const int cap_total = p->coulomb == RH_COULOMB_TOTAL;
    const double *restrict x = s->x, *restrict y = s->y, *restrict rad = s->rad;
    const double *restrict vx = s->vex, *restrict vy = s->vey, *restrict w = s->wex;
    /* the lab velocities: v(t+dt/2) inside a step (read only; may alias vx, vy, w) */
    const double *restrict hvx = s->vx, *restrict hvy = s->vy, *restrict hw = s->w;
    const double *restrict m = s->mass;
    double *restrict fx = s->fx, *restrict fy = s->fy, *restrict tq = s->tq;
    double *restrict hx = nl->hx, *restrict hy = nl->hy;
    const double kt_inv = kt > 0 ? 1.0 / kt : 0.0;
    const double mid = p->veval == RH_VEVAL_PREDICT ? 0.5 * dth : 0.0;
    acc_t a = {0};
    for (long i = 0; i < s->n; i++) {
        const double xi = x[i], yi = y[i], ri = rad[i], vxi = vx[i], vyi = vy[i], wi = w[i];
        double fxi = 0, fyi = 0, tqi = 0;
        for (long k = nl->start[i]; k < nl->start[i + 1]; k++) {
            const long j = nl->nbr[k];
            double dx = xi - x[j], dy = yi - y[j], dvs = 0;
            if (dy > half) {
                dy -= L, dx -= off, dvs = -shift;
            } else if (dy < -half) {
                dy += L, dx += off, dvs = shift;
            }
            /* |dx| < 2L here: two branch-free-friendly wraps instead of rint(dx/L) */
            dx -= dx > half ? L : 0.0;
            dx -= dx > half ? L : 0.0;
            dx += dx < -half ? L : 0.0;
            dx += dx < -half ? L : 0.0;
            const double rj = rad[j], rs = ri + rj, r2 = dx * dx + dy * dy;
            if (r2 >= rs * rs) { /* open: the contact's spring is forgotten */
                const double sx = hx[k], sy = hy[k];
                if (sx != 0.0 || sy != 0.0) {
                    /* dissipated: its energy, and the work its last force -k_t xi did on
                     * this step's slip (the trapezoid the integrator applies to it) */
                    const double hrx = hvx[i] - hvx[j] + dvs, hry = hvy[i] - hvy[j];
                    const double r = sqrt(r2), hd = slip_at_contact ? 0.5 * (rs - r) : 0.0;
                    const double hws = (ri - hd) * hw[i] + (rj - hd) * hw[j];
                    const double slip = sx * hrx + sy * hry + hws * (sx * dy - sy * dx) / r;
                    a.dfric += 0.5 * kt * (sx * sx + sy * sy + slip * dth);
                }
                hx[k] = 0.0, hy[k] = 0.0;
                continue;
            }
            const double r = sqrt(r2), rinv = 1.0 / r, nx = dx * rinv, ny = dy * rinv;
            const double delta = rs - r;
            const double vrx = vxi - vx[j] + dvs, vry = vyi - vy[j];
            const double vn = vrx * nx + vry * ny;
            const double meff = reduced ? m[i] * m[j] / (m[i] + m[j]) : 1.0;
            const double fn = kn * delta - gn * meff * vn;
            /* slip velocity at the contact point */
            const double li = slip_at_contact ? ri - 0.5 * delta : ri;
            const double lj = slip_at_contact ? rj - 0.5 * delta : rj;
            const double ws = li * wi + lj * w[j];
            const double vtx = vrx - vn * nx + ws * ny, vty = vry - vn * ny - ws * nx;
            /* keep the spring in the current tangent plane, with its length */
            double sx = hx[k], sy = hy[k];
            const double sn = sx * nx + sy * ny;
            if (sn != 0.0) {
                const double mag2 = sx * sx + sy * sy;
                sx -= sn * nx, sy -= sn * ny;
                const double p2 = sx * sx + sy * sy;
                const double sc = p2 > 0.0 ? sqrt(mag2 / p2) : 0.0;
                sx *= sc, sy *= sc;
            }
            /* the spring grows by the slip over the step, which the half-step velocities
             * give (the positions moved with them); v(t+dt) here would make the spring, and
             * with it the frictional dynamics and the energy budget, first order in dt */
            const double hrx = hvx[i] - hvx[j] + dvs, hry = hvy[i] - hvy[j];
            const double hn = hrx * nx + hry * ny;
            /* the levers at t+dt/2 too: delta(t+dt/2) = delta + hn dt/2 to first order */
            const double hd = slip_at_contact ? 0.5 * mid * hn : 0.0;
            const double hws = (li - hd) * hw[i] + (lj - hd) * hw[j];
            /* predict: the slip measured along the tangent at t+dt/2, t + (v.t) dt/(2r) n to
             * first order, not at t+dt (the midpoint rule; LAMMPS uses t+dt) */
            const double hm = mid * (hrx * ny - hry * nx) * hn * rinv;
            const double ix = (hrx - hn * nx + (hws + hm) * ny) * dth;
            const double iy = (hry - hn * ny - (hws + hm) * nx) * dth;
            sx += ix, sy += iy;
            const double gtm = gt * meff;
            double ftx = -kt * sx - gtm * vtx, fty = -kt * sy - gtm * vty;
            const double fcrit = mu * (cap_total ? fabs(fn) : kn * delta);
            const double ft2 = ftx * ftx + fty * fty;
            double espring = 0.5 * kt * (sx * sx + sy * sy);
            if (ft2 > fcrit * fcrit) {
                const double ratio = fcrit / sqrt(ft2), tx = sx, ty = sy;
                ftx *= ratio, fty *= ratio;
                sx = -(ftx + gtm * vtx) * kt_inv, sy = -(fty + gtm * vty) * kt_inv;
                const double e_after = 0.5 * kt * (sx * sx + sy * sy);
                a.dfric += espring - e_after - 0.5 * kt * (ix * (tx - sx) + iy * (ty - sy));
                espring = e_after;
                a.ns++;
            } else {
                a.ddash += gtm * (vtx * vtx + vty * vty);
            }
            hx[k] = sx, hy[k] = sy;
            const double Fx = fn * nx + ftx, Fy = fn * ny + fty;
            const double nxf = nx * fty - ny * ftx; /* (n x F_t)_z */
            const double ai = torque_at_contact ? ri - 0.5 * delta : ri;
            const double aj = torque_at_contact ? rj - 0.5 * delta : rj;
            fxi += Fx, fyi += Fy, tqi -= ai * nxf;
            fx[j] -= Fx, fy[j] -= Fy, tq[j] -= aj * nxf;
            a.wxx += dx * Fx, a.wyy += dy * Fy, a.wxy += dx * Fy, a.wyx += dy * Fx;
            a.eel += 0.5 * kn * delta * delta + espring;
            a.ddash += gn * meff * vn * vn;
            const double ov = delta / (ri < rj ? ri : rj);
            if (ov > a.maxov) a.maxov = ov;
            a.nc++;
        }
        fx[i] += fxi, fy[i] += fyi, tq[i] += tqi;
    }
    finish(s, &a);
}

static void contact_forces(rh_sim *s, double dth)
{
    size_t bytes = (size_t)s->n * sizeof(double);
    memset(s->fx, 0, bytes);
    memset(s->fy, 0, bytes);
    memset(s->tq, 0, bytes);
    if (s->p.mu > 0.0)
        frictional(s, dth);
    else
        frictionless(s);
}

void rh_contact_forces(rh_sim *s)
{
    contact_forces(s, s->p.dt);
}

/* The forces at a state set from outside (prepare, set-phi, a given configuration): the
 * springs are taken as they are, without a step's increment (LAMMPS: no history update
 * during setup). */
void rh_contact_forces_setup(rh_sim *s)
{
    contact_forces(s, 0.0);
}
