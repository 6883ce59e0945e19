/* Lees-Edwards geometry of the core.
 *
 * 1. Forces across the sheared boundary equal those of explicitly built images: for every
 *    particle the contact force is summed by brute force over the images of every other
 *    particle, shifted by (k offset + m L, k L) with v_x shifted by k gdot L (m down to -2:
 *    x_j + offset reaches 2L), with a reference spring-dashpot law written here from
 *    contact.c's header comment, and compared with the core's kernel, and so is the contact
 *    part of the pressure tensor.  Frictionless (mu = 0), and through the frictional kernel
 *    (which once had its own copy of the image code) with k_t = 0 so that only the normal part
 *    acts; at the offset the sample reached, at 0, L/2, just below L, 0.8137 L, and at
 *    strain 1e4 + gamma (offset = fmod(strain L, L) set directly), then 300 steps on.
 * 2. With the full frictional law (whatever its details): the forces and torques are
 *    invariant under a translation of the whole sample in y (and x) that carries disks across
 *    the sheared boundary, with the lab velocities boosted by gdot dy so that the velocities
 *    relative to the flow stay, and the springs kept by particle pair.
 * 3. Precision at large strain: a single disk sheared to strain 1e4 (1e6 steps): the offset
 *    stays in [0, L) at every step and follows fmod(strain L, L); the strain and the time
 *    are the compensated sums (compared with step * gdot dt in long double; a naive double
 *    sum is shown to be off by much more).
 * 4. Boundary crossings: with no forces (zeta = 0, one disk) every crossing of the top
 *    boundary gives x -> x - offset, v_x -> v_x - gdot L exactly, every crossing of the bottom
 *    the reverse, and the velocity relative to the flow is continuous throughout; a contact
 *    through the boundary stays continuous while its disk crosses; a disk that ends a step a
 *    hair below y = 0 (y + L rounds to L) keeps a valid image.
 * 5. The forms of lees_edwards.h: the force loop's former fast path (old_fast_image) gives
 *    the reference image's (rh_le_min_image) dx, dy and velocity shift bit for bit on random
 *    pairs of positions in the box, with offsets near 0, near L and anywhere between and
 *    positions on and near the edges; the reference is a minimum image (|dx|, |dy| <= L/2,
 *    an image of the separation); rh_le_wrap puts points that left the box by less than L
 *    back as images of themselves, and rh_le_offset_advance keeps the offset in [0, L). */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "contact.h"
#include "error.h"
#include "neighbor.h"
#include "state.h"
#include "test_sample.h"
#include "testutil.h"

static char why[256];

static rh_sim *make(long n, double phi, double mu, double gdot, double zeta, long seed)
{
    rh_params p;
    rh_params_default(&p);
    p.n = n;
    p.phi = phi;
    p.mu = mu;
    p.zeta = zeta;
    p.seed = seed;
    rh_sim *s = ts_make_sheared(&p, gdot, 0, why, sizeof why);
    if (!s) printf("sample: %s\n", why);
    return s;
}

/* ---- reference: brute force over explicit images, the documented normal law ---- */

typedef struct {
    double *fx, *fy;
    double wxx, wxy, wyx, wyy, eel;
    long ncontact;  /* pairs in contact */
    long nacross_y; /* of those, through the sheared (top/bottom) boundary */
    long nacross_x; /* through the plain x boundary only */
    long nmulti;    /* pairs in contact through more than one image (must be 0) */
} ref_t;

static void reference(const rh_sim *s, int with_vshift, ref_t *R)
{
    const rh_params *p = &s->p;
    const long n = s->n;
    const double L = s->L, off = s->offset, g = s->gdot;
    const double *vx = s->vex, *vy = s->vey; /* the velocities the forces see */
    memset(R->fx, 0, (size_t)n * sizeof(double));
    memset(R->fy, 0, (size_t)n * sizeof(double));
    R->wxx = R->wxy = R->wyx = R->wyy = R->eel = 0;
    R->ncontact = R->nacross_y = R->nacross_x = R->nmulti = 0;
    for (long i = 0; i < n; i++)
        for (long j = 0; j < n; j++) {
            if (j == i) continue;
            int hits = 0;
            for (int k = -1; k <= 1; k++)
                for (int m = -2; m <= 2; m++) {
                    const double xj = s->x[j] + k * off + m * L, yj = s->y[j] + k * L;
                    const double vxj = vx[j] + (with_vshift ? k * g * L : 0.0), vyj = vy[j];
                    const double dx = s->x[i] - xj, dy = s->y[i] - yj;
                    const double rs = s->rad[i] + s->rad[j];
                    const double r2 = dx * dx + dy * dy;
                    if (!(r2 < rs * rs)) continue;
                    hits++;
                    const double r = sqrt(r2), nx = dx / r, ny = dy / r, delta = rs - r;
                    const double vn = (vx[i] - vxj) * nx + (vy[i] - vyj) * ny;
                    const double meff = p->dashpot == RH_DASHPOT_REDUCED
                                            ? s->mass[i] * s->mass[j] / (s->mass[i] + s->mass[j])
                                            : 1.0;
                    const double Fn = p->kn * delta - p->gn * meff * vn;
                    const double Fx = Fn * nx, Fy = Fn * ny;
                    R->fx[i] += Fx, R->fy[i] += Fy;
                    /* every pair is visited from both ends: half of each */
                    R->wxx += 0.5 * dx * Fx, R->wxy += 0.5 * dx * Fy;
                    R->wyx += 0.5 * dy * Fx, R->wyy += 0.5 * dy * Fy;
                    R->eel += 0.25 * p->kn * delta * delta;
                    if (i < j) {
                        R->ncontact++;
                        if (k != 0)
                            R->nacross_y++;
                        else if (m != 0)
                            R->nacross_x++;
                    }
                }
            if (hits > 1 && i < j) R->nmulti++;
        }
}

static double maxdiff(const double *a, const double *b, long n)
{
    double d = 0;
    for (long i = 0; i < n; i++) {
        double e = fabs(a[i] - b[i]);
        if (!(e <= d)) d = e; /* NaN propagates */
    }
    return d;
}

/* Move everything by (ddx, ddy) (0 <= ddy < L), boosting v_x by gdot ddy, with the
 * Lees-Edwards wrap of the disks that leave through the top. */
static void translate(rh_sim *s, double ddx, double ddy)
{
    const double L = s->L, g = s->gdot;
    double *vs[2] = {s->vx, s->vex};
    for (long i = 0; i < s->n; i++) {
        double y = s->y[i] + ddy, x = s->x[i] + ddx, bump = g * ddy;
        if (y >= L) {
            y -= L, x -= s->offset, bump -= g * L;
        }
        x -= L * floor(x / L);
        if (x >= L) x -= L;
        s->x[i] = x, s->y[i] = y;
        for (int a = 0; a < (s->vex == s->vx ? 1 : 2); a++)
            vs[a][i] += bump;
    }
}

/* Compare the core's kernel with the reference at the sample's current state and offset;
 * rebuild = 0 keeps the list (valid: the same pairs), whose slot order then no longer
 * follows y, so both branches of the kernel's image code are used. */
static void compare_at(rh_sim *s, const char *label, int rebuild)
{
    const long n = s->n;
    ref_t R = {calloc((size_t)n, sizeof(double)),
               calloc((size_t)n, sizeof(double)),
               0,
               0,
               0,
               0,
               0,
               0,
               0,
               0,
               0};
    ref_t R0 = {calloc((size_t)n, sizeof(double)),
                calloc((size_t)n, sizeof(double)),
                0,
                0,
                0,
                0,
                0,
                0,
                0,
                0,
                0};
    if (rebuild) rh_nlist_build(s); /* the list for this offset */
    reference(s, 1, &R);
    reference(s, 0, &R0); /* the same without the image's velocity shift */
    rh_contact_forces(s);
    const rh_obs *o = rh_sim_obs(s);
    double fscale = 0;
    for (long i = 0; i < n; i++)
        fscale = fmax(fscale, fmax(fabs(R.fx[i]), fabs(R.fy[i])));
    double dfx = maxdiff(s->fx, R.fx, n), dfy = maxdiff(s->fy, R.fy, n);
    double dshift = fmax(maxdiff(R0.fx, R.fx, n), maxdiff(R0.fy, R.fy, n));
    double tqmax = 0;
    for (long i = 0; i < n; i++)
        tqmax = fmax(tqmax, fabs(s->tq[i]));
    double A = s->L * s->L;
    double pscale = fmax(fabs(R.wxx), fabs(R.wyy)) / A;
    double dp = fmax(fmax(fabs(o->pxx - R.wxx / A), fabs(o->pyy - R.wyy / A)),
                     fmax(fabs(o->pxy - R.wxy / A), fabs(o->pyx - R.wyx / A)));
    printf("  [%s] offset/L=%.17g contacts=%ld (y-boundary %ld, x-boundary %ld) max|F|=%.3g "
           "dF=%.2e,%.2e dP=%.2e; without the image velocity shift dF would be %.2e\n",
           label, s->offset / s->L, R.ncontact, R.nacross_y, R.nacross_x, fscale, dfx, dfy, dp,
           dshift);
    CHECK(R.nmulti == 0, "%s: no pair touches through two images", label);
    CHECK(R.nacross_y >= 3 && R.nacross_x >= 3,
          "%s: the configuration has contacts through both boundaries (%ld, %ld)", label,
          R.nacross_y, R.nacross_x);
    CHECK(o->ncontact == R.ncontact, "%s: contact count %ld equals the images' %ld", label,
          o->ncontact, R.ncontact);
    CHECK(dfx <= 1e-12 && dfy <= 1e-12, "%s: forces equal the explicit images' (%.2e, %.2e)", label,
          dfx, dfy);
    CHECK(tqmax == 0, "%s: no torque without a tangential force (%.2e)", label, tqmax);
    CHECK(dp <= 1e-12 * fmax(pscale, 1e-3),
          "%s: contact pressure tensor equals the images' (%.2e, scale %.3g)", label, dp, pscale);
    CHECK(fabs(o->eel - R.eel) <= 1e-12 * fmax(R.eel, 1.0), "%s: elastic energy (%.2e)", label,
          fabs(o->eel - R.eel));
    if (s->gdot != 0)
        CHECK(dshift > 1e-6, "%s: the comparison is sensitive to the image velocity shift (%.2e)",
              label, dshift);
    free(R.fx), free(R.fy);
    free(R0.fx), free(R0.fy);
}

/* f(t) for the next half kick: contact (just evaluated) + drag */
static void add_drag(rh_sim *s)
{
    for (long i = 0; i < s->n; i++) {
        s->fx[i] -= s->p.zeta * (s->vex[i] - s->gdot * s->y[i]);
        s->fy[i] -= s->p.zeta * s->vey[i];
    }
}

static rh_sim *sheared_sample(double mu, double kt, long seed)
{
    rh_params p;
    rh_params_default(&p);
    p.n = 160;
    p.phi = 0.80;
    p.mu = mu;
    p.kt = kt;
    p.seed = seed;
    rh_sim *s = ts_make_sheared(&p, 0.02, 1, why, sizeof why);
    if (!s) {
        printf("  sample: %s\n", why);
        return NULL;
    }
    int bad = 0;
    for (int k = 0; k < 1500 && !bad; k++)
        bad = rh_sim_step(s) != 0;
    if (bad) {
        printf("  shearing: %s\n", rh_sim_trouble(s));
        rh_sim_free(s);
        return NULL;
    }
    return s;
}

static void test_images(double mu)
{
    printf("images vs. the core, mu=%g%s\n", mu, mu > 0 ? " (k_t = 0: the normal part)" : "");
    rh_sim *s = sheared_sample(mu, mu > 0 ? 0.0 : 2.0 / 7.0, 7);
    CHECK(s != NULL, "mu=%g: prepared and sheared 1500 steps at gdot=0.02", mu);
    if (!s) return;
    const double L = s->L, off0 = s->offset, strain0 = s->strain;
    char lab[64];
    snprintf(lab, sizeof lab, "mu=%g reached", mu);
    compare_at(s, lab, 1);
    /* the same state moved by half a box across the sheared boundary, on the same list */
    translate(s, 0.23 * L, 0.5 * L);
    snprintf(lab, sizeof lab, "mu=%g moved, same list", mu);
    compare_at(s, lab, 0);
    translate(s, 0.77 * L, 0.5 * L);
    snprintf(lab, sizeof lab, "mu=%g moved back, same list", mu);
    compare_at(s, lab, 0);
    /* the kernel alone at other offsets (the configuration does not fit them: overlaps
     * through the boundary change, the geometry is what is compared) */
    const double offs[] = {0.0, 0.5 * L, nextafter(L, 0.0), 0.8137 * L};
    const char *names[] = {"offset 0", "offset L/2", "offset below L", "offset 0.8137 L"};
    for (int q = 0; q < 4; q++) {
        s->offset = offs[q];
        snprintf(lab, sizeof lab, "mu=%g %s", mu, names[q]);
        compare_at(s, lab, 1);
    }
    /* strain ~1e4: the same configuration, the offset the state holds there
     * (fmod(strain L, L) in long double: consistent with the reached one to ~1e-11) */
    long double Lq = L;
    s->strain = 1e4 + strain0;
    s->strain_c = 0;
    s->offset = (double)fmodl((long double)s->strain * Lq, Lq);
    CHECK(s->offset >= 0 && s->offset < L && fabs(s->offset - off0) < 1e-9 * L,
          "mu=%g: offset at strain %.6f is %.17g L (reached: %.17g L)", mu, s->strain,
          s->offset / L, off0 / L);
    snprintf(lab, sizeof lab, "mu=%g strain 1e4", mu);
    compare_at(s, lab, 1);
    add_drag(s);
    int bad = 0;
    for (int k = 0; k < 300 && !bad; k++) {
        bad = rh_sim_step(s) != 0;
        if (!(s->offset >= 0 && s->offset < L)) bad = 2;
    }
    CHECK(!bad, "mu=%g: 300 steps on from strain 1e4, offset in [0, L): %s", mu,
          bad == 1 ? rh_sim_trouble(s)
          : bad    ? "offset out of range"
                   : "ok");
    snprintf(lab, sizeof lab, "mu=%g after strain 1e4", mu);
    compare_at(s, lab, 1);
    rh_sim_free(s);
}

/* ---- the full frictional law: invariance under a translation across the boundary ---- */

typedef struct {
    double *fx, *fy, *tq; /* by tag */
    double pxy, pyx, pxx, pyy;
    long nc, ncross;
} eval_t;

/* Springs by tag pair (a relative to b), from the list. */
static void save_springs(const rh_sim *s, double *S)
{
    const long n = s->n;
    memset(S, 0, (size_t)(2 * n * n) * sizeof *S);
    for (long i = 0; i < n; i++)
        for (long k = s->nl.start[i]; k < s->nl.start[i + 1]; k++) {
            long a = s->tag[i], b = s->tag[s->nl.nbr[k]];
            S[2 * (a * n + b)] = s->nl.hx[k], S[2 * (a * n + b) + 1] = s->nl.hy[k];
            S[2 * (b * n + a)] = -s->nl.hx[k], S[2 * (b * n + a) + 1] = -s->nl.hy[k];
        }
}

static void evaluate(rh_sim *s, const double *S, eval_t *e, int rebuild)
{
    const long n = s->n;
    if (rebuild) rh_nlist_build(s);
    for (long i = 0; i < n; i++)
        for (long k = s->nl.start[i]; k < s->nl.start[i + 1]; k++) {
            long a = s->tag[i], b = s->tag[s->nl.nbr[k]];
            s->nl.hx[k] = S[2 * (a * n + b)], s->nl.hy[k] = S[2 * (a * n + b) + 1];
        }
    rh_contact_forces(s);
    for (long i = 0; i < n; i++) {
        e->fx[s->tag[i]] = s->fx[i], e->fy[s->tag[i]] = s->fy[i], e->tq[s->tag[i]] = s->tq[i];
    }
    const rh_obs *o = rh_sim_obs(s);
    e->pxx = o->pxx, e->pyy = o->pyy, e->pxy = o->pxy, e->pyx = o->pyx, e->nc = o->ncontact;
    e->ncross = 0;
    for (long i = 0; i < n; i++)
        for (long k = s->nl.start[i]; k < s->nl.start[i + 1]; k++) {
            long j = s->nl.nbr[k];
            double dx = s->x[i] - s->x[j], dy = s->y[i] - s->y[j];
            if (fabs(dy) <= 0.5 * s->L) continue;
            rh_le_image(s, &dx, &dy);
            double rs = s->rad[i] + s->rad[j];
            e->ncross += dx * dx + dy * dy < rs * rs;
        }
}

static void test_invariance(void)
{
    printf("full frictional law: translation across the sheared boundary\n");
    rh_sim *s = sheared_sample(1.0, 2.0 / 7.0, 9);
    CHECK(s != NULL, "frictional sample prepared and sheared");
    if (!s) return;
    const long n = s->n;
    double *S = malloc((size_t)(2 * n * n) * sizeof *S);
    eval_t e0 = {
        calloc((size_t)n, 8), calloc((size_t)n, 8), calloc((size_t)n, 8), 0, 0, 0, 0, 0, 0};
    eval_t e1 = {
        calloc((size_t)n, 8), calloc((size_t)n, 8), calloc((size_t)n, 8), 0, 0, 0, 0, 0, 0};
    save_springs(s, S);
    long nsp = 0;
    for (long k = 0; k < 2 * n * n; k++)
        nsp += S[k] != 0;
    CHECK(nsp > 40, "the sample carries springs (%ld components)", nsp / 2);
    const double L = s->L;
    const double shifts[][2] = {{0, 0.31 * L}, {0.17 * L, 0.5 * L}, {0.61 * L, 0.93 * L}};
    /* at the offset reached and at a strain near 1e4 */
    for (int pass = 0; pass < 2; pass++) {
        if (pass == 1) {
            long double Lq = L;
            s->strain += 1e4;
            s->offset = (double)fmodl((long double)s->strain * Lq, Lq);
        }
        evaluate(s, S, &e0, 1);
        double fsc = 0, tsc = 0;
        for (long i = 0; i < n; i++) {
            fsc = fmax(fsc, fmax(fabs(e0.fx[i]), fabs(e0.fy[i])));
            tsc = fmax(tsc, fabs(e0.tq[i]));
        }
        for (int q = 0; q < 6; q++) {
            /* shifts 0-2 on the list built before (its slot order no longer follows y, so
             * both branches of the kernel's image code are used), 3-5 rebuilt */
            const int rebuild = q >= 3;
            const double *sh = shifts[q % 3];
            translate(s, sh[0], sh[1]);
            evaluate(s, S, &e1, rebuild);
            double df = fmax(maxdiff(e0.fx, e1.fx, n), maxdiff(e0.fy, e1.fy, n));
            double dt = maxdiff(e0.tq, e1.tq, n);
            double dp = fmax(fmax(fabs(e0.pxy - e1.pxy), fabs(e0.pyx - e1.pyx)),
                             fmax(fabs(e0.pxx - e1.pxx), fabs(e0.pyy - e1.pyy)));
            printf("  strain %.4f shift (%.3f, %.3f) L, %s: contacts %ld/%ld, through the "
                   "sheared boundary %ld -> %ld; dF %.2e (of %.3g) dT %.2e (of %.3g) dP %.2e\n",
                   s->strain, sh[0] / L, sh[1] / L, rebuild ? "rebuilt" : "same list", e0.nc, e1.nc,
                   e0.ncross, e1.ncross, df, fsc, dt, tsc, dp);
            CHECK(e0.nc == e1.nc && e0.ncross != e1.ncross,
                  "strain %.1f shift %d: same contacts, others through the boundary", s->strain, q);
            CHECK(df <= 1e-12 && dt <= 1e-12 && dp <= 1e-14,
                  "strain %.1f shift %d: forces, torques and stress invariant (%.2e %.2e %.2e)",
                  s->strain, q, df, dt, dp);
            translate(s, L - sh[0], L - sh[1]); /* and back */
            if (!rebuild) rh_nlist_build(s);
        }
    }
    free(S);
    free(e0.fx), free(e0.fy), free(e0.tq), free(e1.fx), free(e1.fy), free(e1.tq);
    rh_sim_free(s);
}

/* ---- one disk, no forces: strain accumulation and the crossings ---- */

static double wrapd(double d, double L)
{
    return d - L * rint(d / L);
}

static void test_long_run(void)
{
    printf("one disk to strain 1e4\n");
    const double gdot = 1.0, L = 8.0;
    rh_sim *s = make(1, 0.01, 0.0, gdot, 0.0, 1); /* zeta = 0: nothing changes u */
    if (!s) {
        CHECK(0, "sample created");
        return;
    }
    const double x0 = 2.0, y0 = 1.0, r0 = 0.5, ux0 = 0.013, uy0 = 0.047;
    const double vx0 = gdot * y0 + ux0;
    int rc = rh_sim_set_configuration(s, L, &x0, &y0, &r0, &vx0, &uy0, NULL, why, sizeof why);
    CHECK(rc == 0, "configuration set (%s)", rc ? why : "");
    const double dt = s->p.dt;
    const long nsteps = 1000000;
    long double inc = (long double)(gdot * dt); /* what the core adds each step */
    double naive = 0;
    for (long k = 0; k < nsteps; k++)
        naive += gdot * dt;
    long up = 0, down = 0, bad_off = 0, bad_cross = 0, bad_u = 0, bad_rc = 0;
    double worst_off = 0, worst_cross_x = 0, worst_cross_v = 0, worst_u = 0;
    double uy = uy0;
    for (long k = 1; k <= nsteps; k++) {
        if (k == nsteps / 2) uy = -uy0; /* second half: crossing downwards */
        /* hold the velocity relative to the flow fixed (without forces the lab velocity
         * would stay constant and u = v_x - gdot y drift away as y changes) */
        s->vx[0] = gdot * s->y[0] + ux0;
        s->vy[0] = uy;
        const double xo = s->x[0], yo = s->y[0], vxo = s->vx[0], vyo = s->vy[0];
        const double uo = vxo - gdot * yo;
        if (rh_sim_step(s) != 0) {
            bad_rc++;
            printf("  step %ld: %s\n", s->step, rh_sim_trouble(s));
            break;
        }
        const double off = s->offset;
        if (!(off >= 0.0 && off < L)) bad_off++;
        const long double exact = (long double)k * inc;
        const double doff = fabs(wrapd(off - (double)fmodl(exact * L, L), L));
        if (doff > worst_off) worst_off = doff;
        /* no forces: v_x changes only by the wrap, so u changes by -gdot v_y dt */
        const double u = s->vx[0] - gdot * s->y[0];
        const double du = fabs(u - (uo - gdot * vyo * dt)) + fabs(s->vy[0] - vyo);
        if (du > worst_u) worst_u = du;
        if (du > 1e-12) bad_u++;
        if (s->y[0] < yo - 0.5 * L || s->y[0] > yo + 0.5 * L) { /* crossed */
            int top = s->y[0] < yo;
            top ? up++ : down++;
            const double sg = top ? -1.0 : 1.0;
            const double ex = xo + vxo * dt + sg * off; /* x -= offset at the top */
            const double ev = vxo + sg * gdot * L;      /* v_x -= gdot L at the top */
            const double dx = fabs(wrapd(s->x[0] - ex, L)), dv = fabs(s->vx[0] - ev);
            const double dy = fabs(s->y[0] - (yo + vyo * dt + sg * L)); /* y -= L at the top */
            if (dx > worst_cross_x) worst_cross_x = dx;
            if (dv > worst_cross_v) worst_cross_v = dv;
            if (dx > 1e-12 || dv > 1e-12 || dy > 1e-12) {
                bad_cross++;
                printf("  crossing at step %ld: y %.17g -> %.17g, dx %.3g dv %.3g dy %.3g\n",
                       s->step, yo, s->y[0], dx, dv, dy);
            }
        }
        if (!(s->x[0] >= 0 && s->x[0] < L && s->y[0] >= 0 && s->y[0] < L)) {
            bad_cross++;
            printf("  step %ld: outside the box (%.17g, %.17g)\n", s->step, s->x[0], s->y[0]);
        }
    }
    const long double exact = (long double)s->step * inc;
    const double dstrain = (double)fabsl((long double)s->strain - exact);
    const double dtime = (double)fabsl((long double)s->time - (long double)s->step * dt);
    const double dnaive = (double)fabsl((long double)naive - exact);
    const double ulp = nextafter(1e4, 2e4) - 1e4;
    printf("  steps %ld strain %.17g (exact %.20Lg): error %.2e = %.2f ulp; naive sum error "
           "%.2e; time error %.2e\n",
           s->step, s->strain, exact, dstrain, dstrain / ulp, dnaive, dtime);
    printf("  offset vs fmod(strain L, L): worst %.2e; crossings up %ld down %ld, worst dx "
           "%.2e dvx %.2e; worst change of the velocity relative to the flow %.2e\n",
           worst_off, up, down, worst_cross_x, worst_cross_v, worst_u);
    CHECK(bad_rc == 0 && s->step == nsteps, "1e6 steps ran (%ld)", s->step);
    CHECK(bad_off == 0, "offset in [0, L) at every step (%ld outside)", bad_off);
    CHECK(dstrain <= 2 * ulp, "strain is the compensated sum: error %.2e <= 2 ulp", dstrain);
    CHECK(dnaive > 20 * ulp, "(the check is sharp: a naive sum is off by %.2e)", dnaive);
    CHECK(dtime <= 2 * ulp, "time is the compensated sum: error %.2e", dtime);
    CHECK(worst_off <= 1e-9 * L, "offset tracks fmod(strain L, L): worst %.2e", worst_off);
    CHECK(up >= 20 && down >= 20, "the disk crossed the top %ld and the bottom %ld times", up,
          down);
    CHECK(bad_cross == 0,
          "each crossing: x -/+ offset, v_x -/+ gdot L, y -/+ L (worst dx %.2e, dvx %.2e)",
          worst_cross_x, worst_cross_v);
    CHECK(bad_u == 0, "velocity relative to the flow continuous across all crossings (%.2e)",
          worst_u);
    rh_sim_free(s);
}

/* Crossing with a contact through the boundary: the force on the crossing disk is
 * continuous (changes by O(dt)) and equals the explicit-image force right after. */
static void test_cross_contact(void)
{
    printf("a contact through the sheared boundary while one disk crosses it\n");
    const double gdot = 0.5, L = 6.0;
    rh_sim *s = make(2, 0.05, 0.0, gdot, 0.0, 1);
    if (!s) {
        CHECK(0, "sample created");
        return;
    }
    const double off = 1.7;
    /* disk 0 just below the top, moving up; disk 1 at the bottom, touching 0's image */
    double x[2] = {3.0, 3.0 - off - 1.0 + L}, y[2] = {L - 0.004, 0.2};
    double r[2] = {0.7, 0.5}, vx[2] = {gdot * y[0], gdot * y[1]}, vy[2] = {0.8, 0.0};
    int rc = rh_sim_set_configuration(s, L, x, y, r, vx, vy, NULL, why, sizeof why);
    CHECK(rc == 0, "configuration set (%s)", rc ? why : "");
    s->offset = off;
    rh_nlist_build(s);
    rh_contact_forces(s);
    long t0 = s->tag[0] == 0 ? 0 : 1;
    const double f0x = s->fx[t0], f0y = s->fy[t0];
    CHECK(s->obs.ncontact == 1 && hypot(f0x, f0y) > 0.05,
          "the two disks touch through the boundary (|F| = %.3g)", hypot(f0x, f0y));
    rc = rh_sim_step(s);
    CHECK(rc == 0, "step (%s)", rc ? rh_sim_trouble(s) : "ok");
    long i0 = s->tag[0] == 0 ? 0 : 1;
    CHECK(s->y[i0] < 0.1, "disk 0 crossed the top (y = %.4g)", s->y[i0]);
    /* contact force only (zeta = 0): continuous across the crossing */
    const double df = hypot(s->fx[i0] - f0x, s->fy[i0] - f0y);
    CHECK(df < 0.05 * hypot(f0x, f0y), "force on the crossing disk changed by %.3g (of %.3g)", df,
          hypot(f0x, f0y));
    rh_sim_free(s);
}

/* A step that leaves a disk a hair below y = 0: y + L rounds to L in double.  The state
 * after the step must still be a valid image of the true position (x + v_x dt, y + v_y dt):
 * (x - k offset, y - k L, v_x - k gdot L) for one k in {-1, 0, 1}, with y in [0, L), and the
 * step must not be reported as unstable. */
static double repr_error(double px, double py, double pvx, double xn, double yn, double vxn,
                         double off, double L, double gdot)
{
    double best = INFINITY;
    for (int k = -1; k <= 1; k++) {
        double e = fabs(wrapd(xn - (px - k * off), L)) + fabs(yn - (py - k * L)) +
                   fabs(vxn - (pvx - k * gdot * L));
        if (e < best) best = e;
    }
    return best;
}

static void test_edge_crossing(void)
{
    printf("a disk ending a step just below y = 0 (y + L rounds to L)\n");
    const double gdot = 0.3, L = 8.0;
    const double ys[] = {1e-16, 3e-16, 0.0, 1e-300};
    const double dys[] = {-2e-16, -5e-16, -1e-17, -4e-16};
    for (int q = 0; q < 4; q++) {
        rh_sim *s = make(1, 0.01, 0.0, gdot, 0.0, 1);
        if (!s) {
            CHECK(0, "sample created");
            return;
        }
        const double x0 = 3.0, r0 = 0.5, ux = 0.002;
        const double y0 = ys[q], vy = dys[q] / s->p.dt, vx = gdot * y0 + ux;
        rh_sim_set_configuration(s, L, &x0, &y0, &r0, &vx, &vy, NULL, why, sizeof why);
        s->offset = 2.5;
        const double px = x0 + vx * s->p.dt, py = y0 + vy * s->p.dt;
        int rc = rh_sim_step(s);
        const double err = repr_error(px, py, vx, s->x[0], s->y[0], s->vx[0], s->offset, L, gdot);
        printf("  y %.3g -> %.17g (true %.3g): x %.17g vx %.17g, rc %d %s\n", y0, s->y[0], py,
               s->x[0], s->vx[0], rc, rc ? rh_sim_trouble(s) : "");
        CHECK(rc == 0, "y0=%.3g dy=%.3g: a healthy step is not reported unstable (%s)", y0, dys[q],
              rc ? rh_sim_trouble(s) : "ok");
        CHECK(s->y[0] >= 0 && s->y[0] < L && err < 1e-12,
              "y0=%.3g dy=%.3g: the state is an image of the true position (error %.3g)", y0,
              dys[q], err);
        rh_sim_free(s);
    }
}

/* The force loop's own image until lees_edwards.h (the x wrap inside the rare sheared
 * branch, one x wrap), for positions in the box: dropped because it did not pay
 * (lees_edwards.h); kept here to show that the reference gives its bits. */
static double old_fast_image(double L, double half, double off, double shift, double *dx_,
                             double *dy_)
{
    double dx = *dx_, dy = *dy_, dvs = 0.0;
    if (fabs(dy) > half) { /* rare, and clustered in the first and last rows */
        if (dy > half) {
            dy -= L, dx -= off, dvs = -shift;
            if (dx < -half) dx += L;
        } else {
            dy += L, dx += off, dvs = shift;
            if (dx > half) dx -= L;
        }
    }
    if (fabs(dx) > half) dx -= dx > half ? L : -L; /* across the x boundary: rare too */
    *dx_ = dx, *dy_ = dy;
    return dvs;
}

/* xorshift64*: the same inputs on every run */
static uint64_t rng_state = 0x9e3779b97f4a7c15ULL;
static double urand(void)
{
    rng_state ^= rng_state >> 12, rng_state ^= rng_state << 25, rng_state ^= rng_state >> 27;
    return (double)((rng_state * 2685821657736338717ULL) >> 11) * 0x1.0p-53;
}

/* a coordinate in [0, L): anywhere, or on or a few ulps from an edge */
static double coord(double L)
{
    const double u = urand();
    if (u < 0.6) return urand() * L;
    const double edges[] = {0.0,
                            0x1p-1074,
                            1e-300,
                            1e-16,
                            0.5 * L,
                            nextafter(0.5 * L, 0.0),
                            nextafter(L, 0.0),
                            nextafter(nextafter(L, 0.0), 0.0),
                            L - 1e-12};
    return edges[(int)(urand() * 9) % 9];
}

static int same(double a, double b)
{
    return memcmp(&a, &b, sizeof a) == 0;
}

static void test_image_forms(void)
{
    printf(
        "lees_edwards.h: the former fast path against the reference image, the wrap, the offset\n");
    const double Ls[] = {8.0, 37.5, 1.0e3 / 3.0};
    long pairs = 0, across = 0, differ = 0, notmin = 0, notimage = 0;
    for (int q = 0; q < 3; q++) {
        const double L = Ls[q], half = 0.5 * L, shift = 0.37 * L;
        for (int t = 0; t < 200000; t++) {
            double off;
            const double u = urand();
            if (u < 0.25)
                off = urand() * 1e-9 * L; /* near 0 */
            else if (u < 0.5)
                off = nextafter(L, 0.0) - urand() * 1e-9 * L; /* near L */
            else if (u < 0.55)
                off = (t & 1) ? 0.0 : nextafter(L, 0.0);
            else
                off = urand() * L;
            if (!(off < L)) off = nextafter(L, 0.0);
            const double xi = coord(L), yi = coord(L), xj = coord(L), yj = coord(L);
            double rdx = xi - xj, rdy = yi - yj, fdx = rdx, fdy = rdy;
            const double rv = rh_le_min_image(L, off, shift, &rdx, &rdy);
            const double fv = old_fast_image(L, half, off, shift, &fdx, &fdy);
            pairs++;
            across += rv != 0.0;
            differ += !(same(rv, fv) && same(rdx, fdx) && same(rdy, fdy));
            notmin += !(fabs(rdx) <= half && fabs(rdy) <= half);
            /* an image: dy = yi - yj + k L, dx = xi - xj + k off (mod L), dvx = -k shift */
            const int k = rv < 0.0 ? 1 : rv > 0.0 ? -1 : 0;
            const double ey = rdy - (yi - yj) - (k == 1 ? -L : k == -1 ? L : 0.0);
            double ex = rdx - (xi - xj) + k * off;
            ex -= L * nearbyint(ex / L);
            notimage += !(fabs(ey) <= 1e-12 * L && fabs(ex) <= 1e-12 * L);
        }
    }
    printf("  %ld pairs, %ld across the sheared boundary\n", pairs, across);
    CHECK(across > 1000, "the inputs cross the sheared boundary often (%ld)", across);
    CHECK(differ == 0,
          "the force loop's former fast path equals the reference bit for bit (%ld differ)",
          differ);
    CHECK(notmin == 0, "the reference is a minimum image, |dx|, |dy| <= L/2 (%ld not)", notmin);
    CHECK(notimage == 0, "the reference is an image of the separation (%ld not)", notimage);

    /* the wrap: points up to L outside the box come back as their images */
    long bad = 0, outside = 0;
    const double L = 8.0, shift = 0.3 * L;
    for (int t = 0; t < 200000; t++) {
        const double off = (t % 4 == 0) ? nextafter(L, 0.0) : (t % 4 == 1) ? 0.0 : urand() * L;
        double x = coord(L) + (urand() - 0.5) * 1.9 * L, y = coord(L) + (urand() - 0.5) * 1.9 * L;
        if (t % 7 == 0) y = -0x1p-60 * (1.0 + urand()); /* y + L rounds to L */
        const double x0 = x, y0 = y, vx0 = 0.25;
        double vx = vx0;
        const int in = rh_le_wrap(L, off, shift, &x, &y, &vx);
        outside += !in;
        const int k = y0 >= L ? 1 : y0 < 0.0 ? -1 : 0;
        double ex = x - rh_le_cross_x(x0, k, off);
        if (k == 0) ex = x - x0;
        ex -= L * nearbyint(ex / L);
        const double ey = y - (y0 - k * L);
        bad += !(in && fabs(ex) <= 1e-12 * L && fabs(ey) <= 1e-12 * L && vx == vx0 - k * shift &&
                 x >= 0.0 && x < L && y >= 0.0 && y < L);
    }
    CHECK(outside == 0 && bad == 0,
          "rh_le_wrap: every point that left by less than L is back in the box as its image (%ld "
          "outside, %ld wrong)",
          outside, bad);
    double xr = 30.0, yr = 1.0, vr = 0.0;
    CHECK(!rh_le_wrap(L, 1.0, shift, &xr, &yr, &vr), "rh_le_wrap: a runaway is reported");

    /* the offset */
    long outofrange = 0;
    for (int t = 0; t < 100000; t++) {
        double off = urand() * L;
        if (t % 3 == 0) off = nextafter(L, 0.0);
        if (t % 3 == 1) off = 0.0;
        const double d = (urand() - 0.5) * ((t % 5 == 0) ? 1e3 * L : 1e-3 * L);
        const double o = rh_le_offset_advance(L, off, d);
        outofrange += !(o >= 0.0 && o < L);
    }
    CHECK(outofrange == 0, "rh_le_offset_advance keeps the offset in [0, L) (%ld not)", outofrange);
    /* set or rescaled offsets of any size and sign: in [0, L) and the same tilt mod L */
    long reduce_bad = 0;
    for (int t = 0; t < 100000; t++) {
        const double off = urand() * L;
        const double k = (double)((t % 13) - 6) * ((t % 7 == 0) ? 1e6 : 1.0);
        const double o = rh_le_offset_reduce(L, off + k * L);
        double e = o - off;
        e -= L * nearbyint(e / L);
        reduce_bad +=
            !(o >= 0.0 && o < L && fabs(e) <= 4.0 * DBL_EPSILON * fabs(k * L) + 1e-15 * L);
    }
    CHECK(reduce_bad == 0, "rh_le_offset_reduce: in [0, L), the same offset mod L (%ld not)",
          reduce_bad);
    CHECK(rh_le_offset_reduce(L, -0.0) == 0.0 && rh_le_offset_reduce(L, L) == 0.0 &&
              rh_le_offset_reduce(L, -DBL_MIN) < L && rh_le_offset_reduce(8.0, 20.0) == 4.0 &&
              rh_le_offset_reduce(8.0, -20.0) == 4.0,
          "rh_le_offset_reduce at the edges: -0, L, just below 0, +-2.5 L");
}

/* the image test frictionless and at mu = 1 */
static void test_images_mu0(void)
{
    test_images(0.0);
}

static void test_images_mu1(void)
{
    test_images(1.0);
}

static const tu_case cases[] = {TU_CASE(test_image_forms),   TU_CASE(test_images_mu0),
                                TU_CASE(test_images_mu1),    TU_CASE(test_invariance),
                                TU_CASE(test_long_run),      TU_CASE(test_cross_contact),
                                TU_CASE(test_edge_crossing), {0}};

int main(int argc, char **argv)
{
    return tu_main(argc, argv, cases);
}
