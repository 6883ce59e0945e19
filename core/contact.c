/* Contact forces: linear spring-dashpot normal force, tangential spring with Coulomb cap.
 *
 * For a pair i, j with r_ij = r_i - r_j (Lees-Edwards minimum image), n = r_ij / r,
 * overlap delta = R_i + R_j - r > 0, relative velocity v_r = v_i - v_j (+ the image shift):
 *   normal      F_n = k_n delta - gamma_n m* (v_r . n)        (m* = 1, or m_i m_j/(m_i+m_j))
 *   slip vel.   v_t = v_r - (v_r . n) n + (R_i w_i + R_j w_j) (n_y, -n_x)
 *   spring      xi <- |xi| (xi - (xi.n) n)/|xi - (xi.n) n|   (rotated into the tangent
 *                                                              plane, length kept)
 *               xi <- xi + v_t dt
 *               F_t = -k_t xi - gamma_t m* v_t
 *   Coulomb     if |F_t| > mu |F_n|:  F_t <- mu|F_n| F_t/|F_t| and xi is rescaled so that
 *               -k_t xi - gamma_t m* v_t equals the capped force (slip)
 *   force on i  F_n n + F_t, on j the opposite; torque on i -a_i (n x F_t), on j -a_j (n x F_t)
 *               with the arm a = R - delta/2 (contact point) or R.
 * This is LAMMPS's `pair granular hooke ... tangential linear_history ... damping velocity`
 * update order; the spring energy removed by the cap is the frictional dissipation.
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

static void frictional(rh_sim *s)
{
    const rh_params *p = &s->p;
    const rh_nlist *nl = &s->nl;
    const double kn = p->kn, gn = p->gn, kt = p->kt, gt = p->gt, mu = p->mu, dt = p->dt;
    const double L = s->L, half = 0.5 * L, off = s->offset, shift = s->gdot * L;
    const int reduced = p->dashpot == RH_DASHPOT_REDUCED;
    const int contact_arm = p->arm == RH_ARM_CONTACT;
    const int cap_total = p->coulomb == RH_COULOMB_TOTAL;
    const double *restrict x = s->x, *restrict y = s->y, *restrict rad = s->rad;
    const double *restrict vx = s->vex, *restrict vy = s->vey, *restrict w = s->wex;
    const double *restrict m = s->mass;
    double *restrict fx = s->fx, *restrict fy = s->fy, *restrict tq = s->tq;
    double *restrict hx = nl->hx, *restrict hy = nl->hy;
    const double kt_inv = kt > 0 ? 1.0 / kt : 0.0;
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
                hx[k] = 0.0, hy[k] = 0.0;
                continue;
            }
            const double r = sqrt(r2), rinv = 1.0 / r, nx = dx * rinv, ny = dy * rinv;
            const double delta = rs - r;
            const double vrx = vxi - vx[j] + dvs, vry = vyi - vy[j];
            const double vn = vrx * nx + vry * ny;
            const double meff = reduced ? m[i] * m[j] / (m[i] + m[j]) : 1.0;
            const double fn = kn * delta - gn * meff * vn;
            /* slip velocity at the contact point, full radii as in LAMMPS */
            const double ws = ri * wi + rj * w[j];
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
            sx += vtx * dt, sy += vty * dt;
            const double gtm = gt * meff;
            double ftx = -kt * sx - gtm * vtx, fty = -kt * sy - gtm * vty;
            const double fcrit = mu * (cap_total ? fabs(fn) : kn * delta);
            const double ft2 = ftx * ftx + fty * fty;
            double espring = 0.5 * kt * (sx * sx + sy * sy);
            if (ft2 > fcrit * fcrit) {
                const double ratio = fcrit / sqrt(ft2);
                ftx *= ratio, fty *= ratio;
                sx = -(ftx + gtm * vtx) * kt_inv, sy = -(fty + gtm * vty) * kt_inv;
                const double e_after = 0.5 * kt * (sx * sx + sy * sy);
                a.dfric += espring - e_after;
                espring = e_after;
                a.ns++;
            } else {
                a.ddash += gtm * (vtx * vtx + vty * vty);
            }
            hx[k] = sx, hy[k] = sy;
            const double Fx = fn * nx + ftx, Fy = fn * ny + fty;
            const double nxf = nx * fty - ny * ftx; /* (n x F_t)_z */
            const double ai = contact_arm ? ri - 0.5 * delta : ri;
            const double aj = contact_arm ? rj - 0.5 * delta : rj;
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

void rh_contact_forces(rh_sim *s)
{
    size_t bytes = (size_t)s->n * sizeof(double);
    memset(s->fx, 0, bytes);
    memset(s->fy, 0, bytes);
    memset(s->tq, 0, bytes);
    if (s->p.mu > 0.0)
        frictional(s);
    else
        frictionless(s);
}
