/* Contact forces: linear spring-dashpot normal force, tangential spring with Coulomb cap.
 *
 * For a pair i, j with r_ij = r_i - r_j (Lees-Edwards minimum image), n = r_ij / r,
 * overlap delta = R_i + R_j - r > 0, relative velocity v_r = v_i - v_j (+ the image shift):
 *   normal      F_n = k_n delta - gamma_n m* (v_r . n)        (m* = 1, or m_i m_j/(m_i+m_j))
 *   slip vel.   v_t = v_r - (v_r . n) n + (a_i w_i + a_j w_j) (n_y, -n_x)
 *   spring      xi <- |xi| (xi - (xi.n) n)/|xi - (xi.n) n|   (rotated into the tangent
 *                                                              plane, length kept; with
 *               spring=project xi <- xi - (xi.n) n, as gran/hooke/history)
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
 * tangential machinery (and the integrator skips rotations).
 *
 * How the loop runs (docs/performance.md has the measurements behind it).  The pairs of the
 * Verlet list are walked in one flat loop (own[k] is the slot owning pair k), in chunks of
 * RH_CHUNK: a first pass takes each pair's minimum image and keeps those in contact
 * (about 40% of the list at phi = 0.79) in a small candidate buffer without a branch on
 * the outcome, which is unpredictable; the second pass evaluates the contact law on the
 * candidates only.  A pair out of contact with a spring left over (a contact that opened)
 * is handled in the first pass, rarely.  The contact law is written once for all
 * conventions (normal_contacts() without friction, frictional_contacts() with it, the
 * conventions a conv_t argument); the paper's default is instantiated with its switches
 * as constants so the compiler drops the dead alternatives, any other combination runs the
 * same code with the switches read at run time.
 * Threads (state.h, rh_nlist): the slots are cut into nl.nparts parts (rh_part_slot), part
 * q of the pairs is the pairs its slots own; a part writes the forces on its own slots
 * into fx/fy/tq directly (no other part writes there) and those on partners outside its
 * slots (across its borders: the next part's first row, and across the sheared boundary)
 * into its own buffer, only in the blocks of slots where they lie; rh_contact_sum() adds
 * the other parts' buffers onto a part's slots in part order, and the observables of the
 * parts are summed in part order: the result depends on the parts only, not on which
 * thread ran which, is the same bit for bit on every run and for 2 to 8 threads, and
 * differs from one thread's by round-off. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "contact.h"
#include "neighbor.h"
#include "simd.h"
#include "state.h"
#include "team.h"

typedef rh_cacc acc_t;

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

/* A pair found in contact by the first pass: the pair slot and its minimum image
 * separation r_i - r_j (dvs: the x-velocity shift of j's image).  RH_CHUNK pairs are tested,
 * then their contacts evaluated while the candidates are still in cache (on the stack). */
#define RH_CHUNK 256
typedef struct {
    long k[RH_CHUNK], i[RH_CHUNK], j[RH_CHUNK];
    double dx[RH_CHUNK], dy[RH_CHUNK], dvs[RH_CHUNK];
} cand_t;

/* What one thread's part of the loop reads and writes. */
typedef struct {
    const rh_sim *s;
    const double *x, *y, *rad, *m;
    const double *vx, *vy, *w;    /* velocities seen by the dashpots (vex, vey, wex) */
    const double *hvx, *hvy, *hw; /* lab velocities v(t+dt/2): the spring increment */
    const long *start;
    const int32_t *own, *nbr;
    double *hx, *hy;
    double *fx, *fy, *tq;    /* the forces on the slots lo..hi of this part: fx, fy, tq */
    double *ffx, *ffy, *ftq; /* on the other slots (partners across the part's borders):
                              * the part's own buffer (with one part: fx, fy, tq) */
    long lo, hi;
    double L, off, shift;
    double kn, gn, kt, gt, mu, kt_inv, dth, mid;
} kctx;

/* The conventions of the contact law (see the header comment); constants in the default
 * instantiation. */
typedef struct {
    int reduced;           /* dashpot=reduced: gamma times m_eff */
    int torque_at_contact; /* torque lever R - delta/2 (else R) */
    int slip_at_contact;   /* spin lever in the slip velocity R - delta/2 (else R) */
    int cap_total;         /* Coulomb cap against |F_n| (else k_n delta) */
    int tdash;             /* a tangential dashpot (gamma_t > 0; the paper has none) */
    int project;           /* spring=project: projected on the tangent, length not kept */
} conv_t;

/* Nonzero spring: a test on the bits (either component not +-0), cheaper than two floating
 * point comparisons and free of branches. */
static inline int has_spring(const double *hx, const double *hy, long k)
{
    uint64_t a, b;
    memcpy(&a, hx + k, sizeof a);
    memcpy(&b, hy + k, sizeof b);
    return ((a | b) << 1) != 0;
}

/* First pass over pairs k0..k1: keep those in contact in cand[] (returns how many), and with
 * friction the pairs out of contact that still hold a spring in opened[] (*nopen).  The
 * Lees-Edwards image is lees_edwards.h's rh_le_min_image, as everywhere (a fast path of its
 * own did not pay: lees_edwards.h). */
static inline __attribute__((always_inline)) int find_contacts(const kctx *c, int friction, long k0,
                                                               long k1, cand_t *restrict cand,
                                                               long *restrict opened, int *nopen)
{
    const double *restrict x = c->x, *restrict y = c->y, *restrict rad = c->rad;
    const double L = c->L, off = c->off, shift = c->shift;
    int nb = 0, no = 0;
    for (long k = k0; k < k1; k++) {
        const long i = c->own[k], j = c->nbr[k];
        double dx = x[i] - x[j], dy = y[i] - y[j];
        const double dvs = rh_le_min_image(L, off, shift, &dx, &dy);
        const double rs = rad[i] + rad[j], r2 = dx * dx + dy * dy;
        cand->k[nb] = k, cand->i[nb] = i, cand->j[nb] = j;
        cand->dx[nb] = dx, cand->dy[nb] = dy, cand->dvs[nb] = dvs;
        const int touch = r2 < rs * rs;
        nb += touch;
        if (friction) { /* out of contact with a spring: a contact that opened */
            opened[no] = k;
            no += (!touch) & has_spring(c->hx, c->hy, k);
        }
    }
    *nopen = no;
    return nb;
}

/* The contacts among the pairs opened[0..no) opened: the spring is forgotten; dissipated
 * are its energy and the work its last force -k_t xi did on this step's slip (the trapezoid
 * the integrator applies to it). */
static inline __attribute__((always_inline)) double open_springs(const kctx *c, conv_t cv,
                                                                 const long *opened, int no)
{
    const double *restrict x = c->x, *restrict y = c->y, *restrict rad = c->rad;
    double *restrict hx = c->hx, *restrict hy = c->hy;
    double dfric = 0.0;
    for (int q = 0; q < no; q++) {
        const long k = opened[q], i = c->own[k], j = c->nbr[k];
        double dx = x[i] - x[j], dy = y[i] - y[j];
        const double dvs = rh_le_image(c->s, &dx, &dy);
        const double ri = rad[i], rj = rad[j], rs = ri + rj, r2 = dx * dx + dy * dy;
        const double sx = hx[k], sy = hy[k];
        const double hrx = c->hvx[i] - c->hvx[j] + dvs, hry = c->hvy[i] - c->hvy[j];
        const double r = sqrt(r2), hd = cv.slip_at_contact ? 0.5 * (rs - r) : 0.0;
        const double hws = (ri - hd) * c->hw[i] + (rj - hd) * c->hw[j];
        const double slip = sx * hrx + sy * hry + hws * (sx * dy - sy * dx) / r;
        dfric += 0.5 * c->kt * (sx * sx + sy * sy + slip * c->dth);
        hx[k] = 0.0, hy[k] = 0.0;
    }
    return dfric;
}

/* What the contact law gives each candidate, before it is added to the particles: the
 * candidates are evaluated in a loop the compiler vectorises (RH_SIMD, simd.h: the
 * sums run in vector lanes, fixed when the program is built, so results stay bitwise
 * reproducible), then added to the particles in their order by a plain loop, since two
 * candidates may share a particle. */
typedef struct {
    double fx[RH_CHUNK], fy[RH_CHUNK], ti[RH_CHUNK], tj[RH_CHUNK], sx[RH_CHUNK], sy[RH_CHUNK];
} cout_t;

/* The frictionless contact law on the candidates. */
static inline __attribute__((always_inline)) void normal_contacts(const kctx *c, conv_t cv,
                                                                  int parts,
                                                                  const cand_t *restrict cand,
                                                                  int nb, acc_t *restrict a)
{
    const double *restrict rad = c->rad, *restrict m = c->m;
    const double *restrict vx = c->vx, *restrict vy = c->vy;
    double *restrict fx = c->fx, *restrict fy = c->fy;
    const double kn = c->kn, gn = c->gn;
    double wxx = 0, wyy = 0, wxy = 0, wyx = 0, eel = 0, ddash = 0, maxov = a->maxov;
    cout_t out;
    RH_SIMD(reduction(+ : wxx, wyy, wxy, wyx, eel, ddash) reduction(max : maxov))
    for (int q = 0; q < nb; q++) {
        const long i = cand->i[q], j = cand->j[q];
        const double dx = cand->dx[q], dy = cand->dy[q], ri = rad[i], rj = rad[j];
        const double r = sqrt(dx * dx + dy * dy), rinv = 1.0 / r;
        const double delta = ri + rj - r;
        const double vn = ((vx[i] - vx[j] + cand->dvs[q]) * dx + (vy[i] - vy[j]) * dy) * rinv;
        const double meff = cv.reduced ? m[i] * m[j] / (m[i] + m[j]) : 1.0;
        const double fn = kn * delta - gn * meff * vn, fnr = fn * rinv;
        const double Fx = fnr * dx, Fy = fnr * dy;
        out.fx[q] = Fx, out.fy[q] = Fy;
        wxx += dx * Fx, wyy += dy * Fy, wxy += dx * Fy, wyx += dy * Fx;
        eel += 0.5 * kn * delta * delta;
        ddash += gn * meff * vn * vn;
        const double ov = delta / (ri < rj ? ri : rj);
        maxov = ov > maxov ? ov : maxov;
    }
    for (int q = 0; q < nb; q++) {
        const long i = cand->i[q], j = cand->j[q];
        fx[i] += out.fx[q], fy[i] += out.fy[q];
        const int in = !parts || (unsigned long)(j - c->lo) < (unsigned long)(c->hi - c->lo);
        double *bx = in ? fx : c->ffx, *by = in ? fy : c->ffy;
        bx[j] -= out.fx[q], by[j] -= out.fy[q];
    }
    a->wxx += wxx, a->wyy += wyy, a->wxy += wxy, a->wyx += wyx, a->eel += eel;
    a->ddash += ddash, a->maxov = maxov;
    a->nc += nb;
}

/* The frictional contact law on the candidates.  In 2D the tangent plane is the line along
 * t = (n_y, -n_x), so the tangential quantities are numbers along t: the slip velocity is
 * v_t = (v_r.t + a_i w_i + a_j w_j) t, the spring rotated into the tangent plane with its
 * length is xi <- sign(xi.t) |xi| t (what the projection and rescaling of the header comment
 * give; a spring normal to the tangent is forgotten, as there), and the spring, its
 * increment and the capped force are the scalars s, ds, f_t along t.  The stored spring is
 * the vector s t.  The torque -a (n x F_t)_z is +a f_t. */
static inline __attribute__((always_inline)) void frictional_contacts(const kctx *c, conv_t cv,
                                                                      int parts,
                                                                      const cand_t *restrict cand,
                                                                      int nb, acc_t *restrict a)
{
    const double *restrict rad = c->rad, *restrict m = c->m;
    const double *restrict vx = c->vx, *restrict vy = c->vy, *restrict w = c->w;
    const double *restrict hvx = c->hvx, *restrict hvy = c->hvy, *restrict hw = c->hw;
    double *restrict hx = c->hx, *restrict hy = c->hy;
    double *restrict fx = c->fx, *restrict fy = c->fy, *restrict tq = c->tq;
    const double kn = c->kn, gn = c->gn, kt = c->kt, gt = cv.tdash ? c->gt : 0.0, mu = c->mu;
    const double kt_inv = c->kt_inv, dth = c->dth, mid = c->mid;
    double wxx = 0, wyy = 0, wxy = 0, wyx = 0, eel = 0, ddash = 0, dfric = 0, nsd = 0;
    double maxov = a->maxov;
    cout_t out;
    RH_SIMD(reduction(+ : wxx, wyy, wxy, wyx, eel, ddash, dfric, nsd) reduction(max : maxov))
    for (int q = 0; q < nb; q++) {
        const long k = cand->k[q], i = cand->i[q], j = cand->j[q];
        const double dx = cand->dx[q], dy = cand->dy[q], dvs = cand->dvs[q];
        const double ri = rad[i], rj = rad[j];
        /* the projections on n and t are taken with r_ij and scaled by 1/r afterwards, so
         * that they are computed while the square root and the division run */
        const double r = sqrt(dx * dx + dy * dy), rinv = 1.0 / r;
        const double delta = ri + rj - r;
        const double vrx = vx[i] - vx[j] + dvs, vry = vy[i] - vy[j];
        const double vn = (vrx * dx + vry * dy) * rinv;
        const double meff = cv.reduced ? m[i] * m[j] / (m[i] + m[j]) : 1.0;
        const double fn = kn * delta - gn * meff * vn;
        /* slip velocity at the contact point, along t */
        const double li = cv.slip_at_contact ? ri - 0.5 * delta : ri;
        const double lj = cv.slip_at_contact ? rj - 0.5 * delta : rj;
        const double vt = (vrx * dy - vry * dx) * rinv + li * w[i] + lj * w[j];
        /* the spring in the current tangent plane, with its length: the sign of xi.t; or
         * (spring=project, LAMMPS gran/hooke/history) its projection xi.t, whose lost
         * energy k_t (|xi|^2 - (xi.t)^2)/2 is dissipated */
        const double sx0 = hx[k], sy0 = hy[k], st = sx0 * dy - sy0 * dx;
        const double s2 = sx0 * sx0 + sy0 * sy0;
        const double s0 = cv.project ? st * rinv : st != 0.0 ? copysign(sqrt(s2), st) : 0.0;
        if (cv.project) dfric += 0.5 * kt * (s2 - s0 * s0);
        /* the spring grows by the slip over the step, which the half-step velocities
         * give (the positions moved with them); v(t+dt) here would make the spring, and
         * with it the frictional dynamics and the energy budget, first order in dt */
        const double hrx = hvx[i] - hvx[j] + dvs, hry = hvy[i] - hvy[j];
        const double hn = (hrx * dx + hry * dy) * rinv, ht = (hrx * dy - hry * dx) * rinv;
        /* the levers at t+dt/2 too: delta(t+dt/2) = delta + hn dt/2 to first order */
        const double hd = cv.slip_at_contact ? 0.5 * mid * hn : 0.0;
        const double hws = (li - hd) * hw[i] + (lj - hd) * hw[j];
        /* predict: the slip measured along the tangent at t+dt/2, t + (v.t) dt/(2r) n to
         * first order, not at t+dt (the midpoint rule; LAMMPS uses t+dt) */
        const double hm = mid * ht * hn * rinv;
        const double ds = (ht + hws + hm) * dth;
        const double trial = s0 + ds;
        const double gtm = gt * meff;
        const double ftr = cv.tdash ? -kt * trial - gtm * vt : -kt * trial;
        const double fcrit = mu * (cv.cap_total ? fabs(fn) : kn * delta);
        /* sliding: the force capped, the spring set to give it; removed is espring -
         * e_after - k_t ds (trial - sp)/2, which with trial = s0 + ds is k_t (s0 + sp)(trial -
         * sp)/2, free of the cancellation */
        const int slide = fabs(ftr) > fcrit;
        const double ftc = copysign(fcrit, ftr);
        const double spc = cv.tdash ? -(ftc + gtm * vt) * kt_inv : -ftc * kt_inv;
        const double ft = slide ? ftc : ftr, sp = slide ? spc : trial;
        dfric += slide ? 0.5 * kt * (s0 + sp) * (trial - sp) : 0.0;
        nsd += slide ? 1.0 : 0.0;
        if (cv.tdash) ddash += slide ? 0.0 : gtm * vt * vt;
        /* the stored spring s t, and F = F_n n + f_t t */
        const double spr = sp * rinv;
        out.sx[q] = spr * dy, out.sy[q] = -spr * dx;
        const double fnr = fn * rinv, ftrr = ft * rinv;
        const double Fx = fnr * dx + ftrr * dy, Fy = fnr * dy - ftrr * dx;
        out.fx[q] = Fx, out.fy[q] = Fy;
        out.ti[q] = (cv.torque_at_contact ? ri - 0.5 * delta : ri) * ft;
        out.tj[q] = (cv.torque_at_contact ? rj - 0.5 * delta : rj) * ft;
        wxx += dx * Fx, wyy += dy * Fy, wxy += dx * Fy, wyx += dy * Fx;
        eel += 0.5 * kn * delta * delta + 0.5 * kt * sp * sp;
        ddash += gn * meff * vn * vn;
        const double ov = delta / (ri < rj ? ri : rj);
        maxov = ov > maxov ? ov : maxov;
    }
    /* onto the particles and the pairs, in the order of the candidates */
    for (int q = 0; q < nb; q++) {
        const long k = cand->k[q], i = cand->i[q], j = cand->j[q];
        hx[k] = out.sx[q], hy[k] = out.sy[q];
        fx[i] += out.fx[q], fy[i] += out.fy[q], tq[i] += out.ti[q];
        const int in = !parts || (unsigned long)(j - c->lo) < (unsigned long)(c->hi - c->lo);
        double *bx = in ? fx : c->ffx, *by = in ? fy : c->ffy, *bt = in ? tq : c->ftq;
        bx[j] -= out.fx[q], by[j] -= out.fy[q], bt[j] += out.tj[q];
    }
    a->wxx += wxx, a->wyy += wyy, a->wxy += wxy, a->wyx += wyx, a->eel += eel;
    a->ddash += ddash, a->dfric += dfric, a->maxov = maxov, a->ns += (long)nsd;
    a->nc += nb;
}

/* One thread's part: pairs k0..k1 in chunks. */
static inline __attribute__((always_inline)) void pair_range(const kctx *c, conv_t cv, int friction,
                                                             int parts, long k0, long k1, acc_t *a)
{
    /* The chunk's buffers at a fixed place in a page, whatever the caller's stack depth:
     * the same loop ran 5-8% faster or slower in the daemon's simulation thread than in
     * rheod-bench, and with the daemon's stack moved by a few hundred bytes, as the
     * buffers' page offsets met the particle and pair arrays' (a load that follows a
     * store to the same offset in another page waits for it: 4K aliasing).  Aligned, the
     * daemon runs as fast as the bare core (docs/performance.md). */
    struct {
        _Alignas(4096) char pad[1024];
        cand_t cand;
        long opened[RH_CHUNK];
    } scr;
    cand_t *cand = &scr.cand;
    long *opened = scr.opened;
    for (long c0 = k0; c0 < k1; c0 += RH_CHUNK) {
        const long c1 = c0 + RH_CHUNK < k1 ? c0 + RH_CHUNK : k1;
        int no;
        const int nb = find_contacts(c, friction, c0, c1, cand, opened, &no);
        if (friction) {
            if (no) a->dfric += open_springs(c, cv, opened, no);
            frictional_contacts(c, cv, parts, cand, nb, a);
        } else {
            normal_contacts(c, cv, parts, cand, nb, a);
        }
    }
}

static const conv_t paper = {.reduced = 0,
                             .torque_at_contact = 1,
                             .slip_at_contact = 1,
                             .cap_total = 1,
                             .tdash = 0,
                             .project = 0};

/* Dispatch: the paper's conventions with constant switches, anything else generic. */
RH_CLONES static void run_range(const kctx *c, conv_t cv, int friction, long k0, long k1, acc_t *a)
{
    const int is_paper =
        cv.reduced == paper.reduced && cv.torque_at_contact == paper.torque_at_contact &&
        cv.slip_at_contact == paper.slip_at_contact && cv.cap_total == paper.cap_total &&
        cv.tdash == paper.tdash && cv.project == paper.project;
    const int parts = c->ffx != c->fx;
#define RH_PR(conv, fr)                                                                            \
    (parts ? pair_range(c, conv, fr, 1, k0, k1, a) : pair_range(c, conv, fr, 0, k0, k1, a))
    if (friction) {
        if (is_paper)
            RH_PR(paper, 1);
        else
            RH_PR(cv, 1);
    } else {
        if (!cv.reduced)
            RH_PR(paper, 0);
        else
            RH_PR(cv, 0);
    }
#undef RH_PR
}

/* Threads the force loop uses: as many as asked for and have buffers. */
int rh_contact_threads(const rh_sim *s)
{
    return s->nthreads > 1 && s->nl.nscr == s->nthreads ? s->nthreads : 1;
}

void rh_contact_part(rh_sim *s, int t, int nth, double dth, rh_cacc *acc)
{ /* t: the part, nth: the parts */
    const rh_params *p = &s->p;
    rh_nlist *nl = &s->nl;
    const long n = s->n;
    const conv_t cv = {.reduced = p->dashpot == RH_DASHPOT_REDUCED,
                       /* lever of the torque, and lever of the spin in the slip velocity:
                        * the same one (contact: R - delta/2, radius: R) makes the contact's
                        * work on the spins exactly the spring's and dashpot's, so the energy
                        * budget closes; LAMMPS granular mixes them */
                       .torque_at_contact = p->arm != RH_ARM_RADIUS,
                       .slip_at_contact = p->arm == RH_ARM_CONTACT,
                       .cap_total = p->coulomb == RH_COULOMB_TOTAL,
                       .tdash = p->gt > 0.0,
                       .project = p->spring == RH_SPRING_PROJECT};
    kctx c = {
        .s = s,
        .x = s->x,
        .y = s->y,
        .rad = s->rad,
        .m = s->mass,
        .vx = s->vex,
        .vy = s->vey,
        .w = s->wex,
        .hvx = s->vx,
        .hvy = s->vy,
        .hw = s->w, /* may alias vx, vy, w: read only */
        .start = nl->start,
        .own = nl->own,
        .nbr = nl->nbr,
        .hx = nl->hx,
        .hy = nl->hy,
        .L = s->L,
        .off = s->offset,
        .shift = s->gdot * s->L,
        .kn = p->kn,
        .gn = p->gn,
        .kt = p->kt,
        .gt = p->gt,
        .mu = p->mu,
        .kt_inv = p->kt > 0 ? 1.0 / p->kt : 0.0,
        .dth = dth,
        .mid = p->veval == RH_VEVAL_PREDICT ? 0.5 * dth : 0.0,
    };
    const long lo = rh_part_slot(n, t, nth), hi = rh_part_slot(n, t + 1, nth);
    const long k0 = nl->start[lo], k1 = nl->start[hi];
    /* the sums on this thread's stack: the acc[] of the threads share cache lines */
    acc_t mine = {0};
    c.fx = s->fx, c.fy = s->fy, c.tq = s->tq, c.lo = lo, c.hi = hi;
    memset(c.fx + lo, 0, (size_t)(hi - lo) * sizeof(double));
    memset(c.fy + lo, 0, (size_t)(hi - lo) * sizeof(double));
    memset(c.tq + lo, 0, (size_t)(hi - lo) * sizeof(double));
    if (nth == 1) {
        c.ffx = c.fx, c.ffy = c.fy, c.ftq = c.tq;
    } else {
        c.ffx = nl->tforce + (size_t)t * 3 * (size_t)n;
        c.ffy = c.ffx + n, c.ftq = c.ffy + n;
        /* the blocks where this part's partners lie outside its slots (the same for every
         * step of a list: found once), zeroed there; the rest of the buffer is never
         * touched */
        unsigned char *blk = nl->blk + (size_t)t * (size_t)nl->nblk;
        if (nl->blk_build != nl->nbuild) {
            memset(blk, 0, (size_t)nl->nblk);
            for (long k = k0; k < k1; k++)
                if (nl->nbr[k] < lo || nl->nbr[k] >= hi) blk[nl->nbr[k] / RH_BLOCK] = 1;
        }
        for (long b = 0; b < nl->nblk; b++) {
            if (!blk[b]) continue;
            const long i0 = b * RH_BLOCK, len = (i0 + RH_BLOCK < n ? RH_BLOCK : n - i0);
            memset(c.ffx + i0, 0, (size_t)len * sizeof(double));
            memset(c.ffy + i0, 0, (size_t)len * sizeof(double));
            memset(c.ftq + i0, 0, (size_t)len * sizeof(double));
        }
    }
    run_range(&c, cv, p->mu > 0.0, k0, k1, &mine);
    *acc = mine;
}

void rh_contact_finish(rh_sim *s, const rh_cacc *part, int nth)
{
    if (nth > 1) s->nl.blk_build = s->nl.nbuild; /* every thread has found its blocks */
    acc_t a = part[0];
    for (int t = 1; t < nth; t++) {
        a.wxx += part[t].wxx, a.wyy += part[t].wyy, a.wxy += part[t].wxy, a.wyx += part[t].wyx;
        a.eel += part[t].eel, a.ddash += part[t].ddash, a.dfric += part[t].dfric;
        a.maxov = part[t].maxov > a.maxov ? part[t].maxov : a.maxov;
        a.nc += part[t].nc, a.ns += part[t].ns;
    }
    finish(s, &a);
}

void rh_contact_sum(rh_sim *s, int q, int np)
{
    const rh_nlist *nl = &s->nl;
    const long n = s->n, lo = rh_part_slot(n, q, np), hi = rh_part_slot(n, q + 1, np);
    double *restrict fx = s->fx, *restrict fy = s->fy, *restrict tq = s->tq;
    for (int u = 0; u < np; u++) { /* the others' partners on q's slots, in part order */
        if (u == q) continue;
        const unsigned char *blk = nl->blk + (size_t)u * (size_t)nl->nblk;
        const double *restrict c = nl->tforce + (size_t)u * 3 * (size_t)n;
        for (long b = lo / RH_BLOCK; b * RH_BLOCK < hi; b++) {
            if (!blk[b]) continue;
            const long e0 = b * RH_BLOCK > lo ? b * RH_BLOCK : lo;
            const long e1 = (b + 1) * RH_BLOCK < hi ? (b + 1) * RH_BLOCK : hi;
            for (long i = e0; i < e1; i++)
                fx[i] += c[i], fy[i] += c[n + i], tq[i] += c[2 * n + i];
        }
    }
}

/* The forces alone on the team: each thread its run of parts of the pairs, then the sum
 * over its run of parts of the slots. */
typedef struct {
    rh_sim *s;
    double dth;
    acc_t *part;
} forces_job;

static void forces_work(void *arg, int t, int nth)
{
    forces_job *j = arg;
    const rh_nlist *nl = &j->s->nl;
    const int np = nl->nparts, q0 = nl->part_bnd[t], q1 = nl->part_bnd[t + 1];
    for (int q = q0; q < q1; q++)
        rh_contact_part(j->s, q, np, j->dth, &j->part[q]);
    rh_team_barrier(nl->team);
    for (int q = q0; q < q1; q++)
        rh_contact_sum(j->s, q, np);
}

static void contact_forces(rh_sim *s, double dth)
{
    const long n = s->n;
    if (!s->nl.own_ok && rh_nlist_owners(s) < 0) {
        /* no memory for the owners of a list that came from outside: no forces, and an
         * overlap the integrator reports as trouble */
        memset(s->fx, 0, (size_t)n * sizeof(double));
        memset(s->fy, 0, (size_t)n * sizeof(double));
        memset(s->tq, 0, (size_t)n * sizeof(double));
        acc_t a = {.maxov = INFINITY};
        finish(s, &a);
        return;
    }
    const int np = rh_contact_threads(s) > 1 ? s->nl.nparts : 1;
    acc_t part[np];
    if (np == 1) {
        rh_contact_part(s, 0, 1, dth, &part[0]);
    } else {
        forces_job job = {s, dth, part};
        rh_team_run(s->nl.team, forces_work, &job);
    }
    rh_contact_finish(s, part, np);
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
