/* Hard cases: the core either does the right thing or says clearly that it cannot.
 *
 * 1. phi = 0.90, far above jamming: prepares and shears without NaN.
 * 2. gdot = 0.1 (a hundred times the paper's top rates) runs.
 * 3. The time step scanned up to and beyond the stability limit (the contact period is
 *    ~2 pi sqrt(m/k) ~ 5): at every step, either the step returns 0 and the stress, the
 *    energies and the state are finite with no overlap beyond a radius, or it returns
 *    RH_EUNSTABLE with rh_sim_trouble() saying why, the step done and the state left as the
 *    step made it; dt = 1 must be caught.  Stepping on after the report does not crash and
 *    never returns 0 with a non-finite state.  A NaN made on purpose (two coincident disks)
 *    is reported at the first step and at every step after it, never hidden.
 *    A head-on collision at 5 d sqrt(k/m), small steps: the overlap criterion reports it; a
 *    lone disk moving 0.4 off the flow in one step: the skin criterion reports it.
 * 4. Tiny samples: N = 1 and N = 2 at phi = 0.79 are refused by prepare with RH_ERANGE and a
 *    message (box too small for the minimum image); N = 2 at phi = 0.01 and the smallest N
 *    accepted at phi = 0.79 prepare and run.
 * 5. mu = 0 (no springs, no rotation) and mu = 10 run.
 * 6. set-phi on a live sheared frictional sample 0.79 -> 0.81 -> 0.79 (and 0.79 -> 0.90 ->
 *    0.79): the box scales as sqrt(phi_old/phi_new), the area fraction is the one asked for,
 *    no overlap beyond a tenth of a radius is left (a jammed 0.90: beyond half a radius), the
 *    sample shears on; the springs of the contacts that stay closed are kept (prepare.c says
 *    so; before the fix in neighbor.c's carry_gather every spring was lost). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "state.h"
#include "test_sample.h"
#include "testutil.h"

static char why[256];

static rh_sim *make(long n, double phi, double mu, double gdot, long seed)
{
    rh_params p;
    rh_params_default(&p);
    p.n = n;
    p.phi = phi;
    p.mu = mu;
    p.seed = seed;
    rh_sim *s = ts_make_sheared(&p, gdot, 0, why, sizeof why);
    if (!s) printf("  make: %s\n", why);
    return s;
}

static int state_finite(const rh_sim *s)
{
    for (long i = 0; i < s->n; i++)
        if (!isfinite(s->x[i]) || !isfinite(s->y[i]) || !isfinite(s->vx[i]) ||
            !isfinite(s->vy[i]) || !isfinite(s->w[i]) || !isfinite(s->fx[i]) || !isfinite(s->fy[i]))
            return 0;
    return 1;
}

static int obs_finite(const rh_obs *o)
{
    const double v[] = {o->pxx,  o->pyy,   o->pxy,       o->pyx,  o->sxy,
                        o->p,    o->n1,    o->ekin,      o->erot, o->eel,
                        o->etot, o->power, o->diss_drag, o->dv2,  o->max_overlap};
    for (size_t k = 0; k < sizeof v / sizeof *v; k++)
        if (!isfinite(v[k])) return 0;
    return 1;
}

/* The invariant of every step: 0 and sane, or RH_EUNSTABLE and a reason. */
static int step_ok(rh_sim *s, int *rc_out)
{
    int rc = rh_sim_step(s);
    *rc_out = rc;
    if (rc == 0)
        return obs_finite(rh_sim_obs(s)) && state_finite(s) && rh_sim_obs(s)->max_overlap <= 1.0;
    return rc == RH_EUNSTABLE && rh_sim_trouble(s)[0] != '\0';
}

/* Run up to nsteps; returns the step of the first RH_EUNSTABLE (0: none), -1 when the
 * invariant broke. */
static long run_checked(rh_sim *s, long nsteps)
{
    for (long k = 1; k <= nsteps; k++) {
        int rc;
        if (!step_ok(s, &rc)) {
            printf("  step %ld: rc %d, invariant broken (%s)\n", k, rc, rh_sim_trouble(s));
            return -1;
        }
        if (rc) return k;
    }
    return 0;
}

static void test_dense(void)
{
    printf("phi = 0.90 and gdot = 0.1\n");
    rh_sim *s = make(500, 0.90, 1.0, 1e-3, 3);
    int rc = s ? rh_sim_prepare(s, why, sizeof why) : -1;
    CHECK(rc == 0 && state_finite(s), "phi=0.90 prepared (%s), state finite", rc ? why : "ok");
    if (rc == 0) {
        printf("  prepared: L=%.4g z=%.2f max overlap %.3f radii\n", s->L, rh_sim_obs(s)->z,
               rh_sim_obs(s)->max_overlap);
        CHECK(rh_sim_obs(s)->z > 3.0, "phi=0.90 is jammed (z=%.2f)", rh_sim_obs(s)->z);
        long k = run_checked(s, 3000);
        CHECK(k == 0, "phi=0.90: 3000 steps sheared at 1e-3 without NaN or trouble (%s)",
              k ? rh_sim_trouble(s) : "ok");
        printf("  sigma %.4g p %.4g z %.2f max overlap %.3f\n", s->obs.sxy, s->obs.p, s->obs.z,
               s->obs.max_overlap);
        CHECK(s->obs.sxy > 0 && s->obs.p > 0, "phi=0.90 resists: sigma %.3g > 0, p %.3g > 0",
              s->obs.sxy, s->obs.p);
    }
    rh_sim_free(s);
    s = make(500, 0.79, 1.0, 0.1, 4);
    rc = s ? rh_sim_prepare(s, why, sizeof why) : -1;
    CHECK(rc == 0, "phi=0.79 at gdot=0.1 prepared (%s)", rc ? why : "ok");
    if (rc == 0) {
        double mo = 0;
        long k = 0;
        for (long q = 0; q < 10 && k == 0; q++) {
            k = run_checked(s, 200);
            if (s->obs.max_overlap > mo) mo = s->obs.max_overlap;
        }
        CHECK(k == 0, "gdot=0.1: 2000 steps (strain %.2f) without trouble (%s)", s->strain,
              k ? rh_sim_trouble(s) : "ok");
        printf("  gdot=0.1: sigma %.4g p %.4g z %.2f, max overlap seen %.3f radii\n", s->obs.sxy,
               s->obs.p, s->obs.z, mo);
    }
    rh_sim_free(s);
}

static void test_dt_scan(double phi)
{
    printf("dt scan at phi=%.2f (N=300, mu=1, gdot=1e-3)\n", phi);
    const double dts[] = {0.05, 0.2, 0.4, 0.6, 0.7, 0.8, 0.9, 1.0};
    const int ndt = (int)(sizeof dts / sizeof *dts);
    double first = 0;
    for (int q = 0; q < ndt; q++) {
        rh_sim *s = make(300, phi, 1.0, 1e-3, 5);
        if (!s || rh_sim_prepare(s, why, sizeof why) < 0) {
            CHECK(0, "dt scan sample prepared (%s)", why);
            rh_sim_free(s);
            return;
        }
        char val[32];
        snprintf(val, sizeof val, "%.17g", dts[q]);
        int rc = rh_sim_set_param(s, "dt", val, why, sizeof why);
        CHECK(rc == 0, "dt=%g accepted (%s)", dts[q], rc ? why : "ok");
        /* run, keeping a copy of the state before each step to see what the report leaves */
        const long n = s->n;
        double *x0 = malloc((size_t)n * sizeof *x0), *y0 = malloc((size_t)n * sizeof *y0);
        long *t0 = malloc((size_t)n * sizeof *t0);
        long det = 0, broken = 0;
        for (long k = 1; k <= 1500 && !det && !broken; k++) {
            memcpy(x0, s->x, (size_t)n * sizeof *x0);
            memcpy(y0, s->y, (size_t)n * sizeof *y0);
            memcpy(t0, s->tag, (size_t)n * sizeof *t0);
            const long step0 = s->step;
            int r;
            if (!step_ok(s, &r)) {
                broken = k;
                printf("  dt=%g step %ld: rc %d with a non-finite or overlapping state\n", dts[q],
                       k, r);
            } else if (r) {
                det = k;
                /* the step happened and its result is there, not the state before it */
                long moved = 0;
                double *xb = malloc((size_t)n * sizeof *xb);
                for (long i = 0; i < n; i++)
                    xb[t0[i]] = x0[i];
                for (long i = 0; i < n; i++)
                    moved += s->x[i] != xb[s->tag[i]];
                free(xb);
                printf("  dt=%g: reported at step %ld: \"%s\" (state finite %d, %ld disks moved)\n",
                       dts[q], k, rh_sim_trouble(s), state_finite(s), moved);
                CHECK(s->step == step0 + 1 && moved > 0,
                      "dt=%g: the reported step is done and its state kept (step %ld, %ld moved)",
                      dts[q], s->step, moved);
                /* going on does not crash and never pretends all is well with garbage */
                long bad = 0, zero = 0;
                for (int a = 0; a < 50; a++) {
                    int r2;
                    if (!step_ok(s, &r2)) bad++;
                    zero += r2 == 0;
                }
                CHECK(bad == 0,
                      "dt=%g: 50 more steps after the report: each sane or reported "
                      "(%ld returned 0)",
                      dts[q], zero);
            }
        }
        if (!det && !broken) printf("  dt=%g: 1500 steps, stable\n", dts[q]);
        CHECK(!broken, "dt=%g: every step sane or reported", dts[q]);
        if (det && first == 0) first = dts[q];
        if (dts[q] >= 1.0)
            CHECK(det > 0 && det < 200, "dt=%g: the instability is caught (at step %ld)", dts[q],
                  det);
        free(x0), free(y0), free(t0);
        rh_sim_free(s);
    }
    printf("  phi=%.2f: first dt reported unstable: %g\n", phi, first);
    CHECK(first > 0.05, "phi=%.2f: dt=0.05 is stable (first unstable %g)", phi, first);
}

static void test_nan(void)
{
    printf("a NaN made on purpose\n");
    for (int mu = 0; mu <= 1; mu++) {
        rh_sim *s = make(3, 0.1, mu, 0.01, 1);
        double x[3] = {1, 1, 3}, y[3] = {1, 1, 3}, r[3] = {0.5, 0.7, 0.5};
        int rc =
            s ? rh_sim_set_configuration(s, 6.0, x, y, r, NULL, NULL, NULL, why, sizeof why) : -1;
        if (rc) printf("  set_configuration refused coincident disks: %s\n", why);
        long reported = 0;
        for (int k = 0; k < 5 && rc == 0; k++) {
            int r2;
            int ok = step_ok(s, &r2);
            reported += ok && r2 == RH_EUNSTABLE;
            if (k == 0) printf("  mu=%d: \"%s\"\n", mu, rh_sim_trouble(s));
        }
        CHECK(rc != 0 || reported == 5,
              "mu=%d: coincident disks: refused, or the NaN is reported at every step (%ld of 5)",
              mu, reported);
        rh_sim_free(s);
    }
}

/* Two disks driven into each other at 5 (in units of d sqrt(k/m)): the overlap grows past a
 * radius within a few steps while no disk moves more than 0.05 per step, so only the
 * overlap criterion can see it. */
static void test_head_on(void)
{
    printf("a head-on collision too fast for the springs\n");
    rh_sim *s = make(2, 0.05, 0.0, 0.0, 1);
    double x[2] = {2.0, 3.3}, y[2] = {3.0, 3.0}, r[2] = {0.5, 0.5}, vx[2] = {2.5, -2.5};
    double vy[2] = {0, 0};
    int rc = s ? rh_sim_set_configuration(s, 8.0, x, y, r, vx, vy, NULL, why, sizeof why) : -1;
    CHECK(rc == 0, "two disks set (%s)", rc ? why : "ok");
    long k = 0;
    int r2 = 0;
    double jump = 0;
    for (k = 1; k <= 200 && rc == 0; k++) {
        if (!step_ok(s, &r2)) {
            r2 = 99;
            break;
        }
        jump = fmax(jump, fabs(s->vx[0]) * s->p.dt);
        if (r2) break;
    }
    printf("  step %ld: rc %d \"%s\" (largest step %.3f)\n", k, r2, rh_sim_trouble(s), jump);
    CHECK(r2 == RH_EUNSTABLE && strstr(rh_sim_trouble(s), "overlap"),
          "the overlap beyond a radius is reported (rc %d)", r2);
    rh_sim_free(s);
    /* a lone disk 0.4 off the flow in one step (skin 0.3): the list could miss contacts */
    s = make(2, 0.05, 0.0, 0.0, 1);
    double x2[2] = {2.0, 6.0}, vx2[2] = {40.0, 0.0};
    rc = s ? rh_sim_set_configuration(s, 8.0, x2, y, r, vx2, vy, NULL, why, sizeof why) : -1;
    int r3 = s ? rh_sim_step(s) : 0;
    printf("  fast disk: rc %d \"%s\"\n", r3, s ? rh_sim_trouble(s) : "");
    CHECK(rc == 0 && r3 == RH_EUNSTABLE && strstr(rh_sim_trouble(s), "skin"),
          "a step beyond the skin is reported (rc %d)", r3);
    rh_sim_free(s);
}

static void test_tiny(void)
{
    printf("tiny samples\n");
    const long ns[] = {1, 2};
    for (int q = 0; q < 2; q++) {
        rh_sim *s = make(ns[q], 0.79, 1.0, 0.01, 1);
        why[0] = '\0';
        int rc = s ? rh_sim_prepare(s, why, sizeof why) : 0;
        printf("  N=%ld phi=0.79: rc %d \"%s\"\n", ns[q], rc, why);
        CHECK(rc == RH_ERANGE && strlen(why) > 10 && strstr(why, "small") && !rh_sim_prepared(s),
              "N=%ld at phi=0.79 refused with RH_ERANGE and a message", ns[q]);
        CHECK(s && rh_sim_step(s) == RH_ESTATE, "N=%ld: stepping the refused sample: RH_ESTATE",
              ns[q]);
        rh_sim_free(s);
    }
    rh_sim *s = make(2, 0.01, 1.0, 0.01, 1);
    int rc = s ? rh_sim_prepare(s, why, sizeof why) : -1;
    CHECK(rc == 0, "N=2 at phi=0.01 prepared (%s), L=%.4g", rc ? why : "ok", s ? s->L : 0);
    if (rc == 0) {
        long k = run_checked(s, 2000);
        CHECK(k == 0 && fabs(s->p.phi - 0.01) < 1e-12, "N=2 at phi=0.01: 2000 steps (%s)",
              k ? rh_sim_trouble(s) : "ok");
    }
    rh_sim_free(s);
    /* the smallest N the box condition L > 2 (2 R_l + skin) admits at phi=0.79 */
    long nmin = 0;
    for (long n = 3; n < 40 && !nmin; n++) {
        s = make(n, 0.79, 1.0, 0.01, 1);
        if (s && rh_sim_prepare(s, why, sizeof why) == 0) {
            nmin = n;
            printf("  smallest N accepted at phi=0.79: %ld (L=%.4g, all-pairs list %d)\n", n, s->L,
                   s->nl.brute);
            CHECK(s->L > 2 * (2 * s->p.r_large + s->p.skin), "N=%ld: L=%.4g > 2 r_list", n, s->L);
            long k = run_checked(s, 5000);
            CHECK(k == 0, "N=%ld at phi=0.79: 5000 steps sheared at 0.01 (%s)", n,
                  k ? rh_sim_trouble(s) : "ok");
        }
        rh_sim_free(s);
    }
    CHECK(nmin > 2, "some small N is accepted at phi=0.79 (%ld)", nmin);
}

static void test_mu(void)
{
    printf("mu = 0 and mu = 10\n");
    const double mus[] = {0.0, 10.0};
    for (int q = 0; q < 2; q++) {
        rh_sim *s = make(300, 0.80, mus[q], 0.01, 6);
        int rc = s ? rh_sim_prepare(s, why, sizeof why) : -1;
        CHECK(rc == 0, "mu=%g prepared (%s)", mus[q], rc ? why : "ok");
        if (rc) {
            rh_sim_free(s);
            continue;
        }
        long k = 0, slides = 0, contacts = 0;
        double wmax = 0, erot = 0;
        for (long a = 0; a < 3000 && k == 0; a++) {
            int r;
            if (!step_ok(s, &r) || r) k = a + 1;
            slides += s->obs.nslide, contacts += s->obs.ncontact;
            erot += s->obs.erot;
            for (long i = 0; i < s->n; i++)
                wmax = fmax(wmax, fabs(s->w[i]));
        }
        CHECK(k == 0, "mu=%g: 3000 steps at gdot=0.01 (%s)", mus[q], k ? rh_sim_trouble(s) : "ok");
        printf("  mu=%g: sigma %.4g, sliding fraction %.4f, max |w| %.3g\n", mus[q], s->obs.sxy,
               contacts ? (double)slides / (double)contacts : 0.0, wmax);
        if (mus[q] == 0)
            CHECK(s->nl.hx == NULL && wmax == 0 && erot == 0 && slides == 0,
                  "mu=0: no springs, no rotation, no sliding");
        else
            CHECK(wmax > 0 && contacts > 0 && (double)slides < 0.02 * (double)contacts,
                  "mu=10: rotation, and hardly any contact slides (%.4f)",
                  contacts ? (double)slides / (double)contacts : 0.0);
        rh_sim_free(s);
    }
}

/* springs of closed contacts by tag pair: returns the count; fills a dense n*n matrix */
static long closed_springs(const rh_sim *s, double *sh)
{
    const long n = s->n;
    long cnt = 0;
    memset(sh, 0, (size_t)(2 * n * n) * sizeof *sh);
    for (long i = 0; i < n; i++)
        for (long k = s->nl.start[i]; k < s->nl.start[i + 1]; k++) {
            long j = s->nl.nbr[k];
            double dx = s->x[i] - s->x[j], dy = s->y[i] - s->y[j];
            rh_le_image(s, &dx, &dy);
            double rs = s->rad[i] + s->rad[j];
            if (dx * dx + dy * dy >= rs * rs) continue;
            if (s->nl.hx[k] == 0 && s->nl.hy[k] == 0) continue;
            long a = s->tag[i], b = s->tag[j];
            double sg = a < b ? 1.0 : -1.0;
            long lo = a < b ? a : b, hi = a < b ? b : a;
            sh[2 * (lo * n + hi)] = sg * s->nl.hx[k];
            sh[2 * (lo * n + hi) + 1] = sg * s->nl.hy[k];
            cnt++;
        }
    return cnt;
}

static void set_phi_round(rh_sim *s, double phi1, double ovmax, double lost_frac)
{
    const double phi0 = s->p.phi, L0 = s->L;
    const long n = s->n;
    double *before = malloc((size_t)(2 * n * n) * sizeof *before);
    double *after = malloc((size_t)(2 * n * n) * sizeof *after);
    const long nb = closed_springs(s, before);
    int rc = rh_sim_set_phi(s, phi1, why, sizeof why);
    CHECK(rc == 0, "set-phi %.2f -> %.2f (%s)", phi0, phi1, rc ? why : "ok");
    double area = 0;
    for (long i = 0; i < n; i++)
        area += M_PI * s->rad[i] * s->rad[i];
    CHECK(fabs(s->L - L0 * sqrt(phi0 / phi1)) < 1e-12 * L0 &&
              fabs(area / (s->L * s->L) - phi1) < 1e-12 && s->p.phi == phi1,
          "  box %.6g -> %.6g = sqrt(%.2f/%.2f); area fraction %.15g", L0, s->L, phi0, phi1,
          area / (s->L * s->L));
    CHECK(s->obs.max_overlap <= ovmax && state_finite(s),
          "  largest overlap after set-phi %.3f radii (<= %.2f)", s->obs.max_overlap, ovmax);
    /* springs of the contacts that stayed closed */
    const long na = closed_springs(s, after);
    long kept = 0, lost = 0, both = 0;
    for (long a = 0; a < n; a++)
        for (long b = a + 1; b < n; b++) {
            const double *p = before + 2 * (a * n + b), *q = after + 2 * (a * n + b);
            if (p[0] == 0 && p[1] == 0) continue;
            /* still closed after? (a spring of zero after means lost or opened) */
            long ia = -1, ib = -1;
            for (long i = 0; i < n; i++) {
                if (s->tag[i] == a) ia = i;
                if (s->tag[i] == b) ib = i;
            }
            double dx = s->x[ia] - s->x[ib], dy = s->y[ia] - s->y[ib];
            rh_le_image(s, &dx, &dy);
            double rs = s->rad[ia] + s->rad[ib];
            if (dx * dx + dy * dy >= rs * rs) continue;
            both++;
            if (q[0] == 0 && q[1] == 0)
                lost++;
            else
                kept++;
        }
    printf("  springs: %ld before, %ld after; of %ld contacts closed throughout %ld kept, %ld "
           "lost\n",
           nb, na, both, kept, lost);
    /* a long relaxation (into a jammed state) may open and close a few contacts on the way:
     * those start again from zero */
    CHECK(both > 0 && (double)lost <= lost_frac * (double)both,
          "  set-phi %.2f -> %.2f keeps the springs of the contacts that stay closed (%ld of %ld "
          "lost, %g allowed)",
          phi0, phi1, lost, both, lost_frac);
    free(before), free(after);
    double mo = 0;
    long k = 0;
    for (int q = 0; q < 5 && !k; q++) {
        k = run_checked(s, 100);
        mo = fmax(mo, s->obs.max_overlap);
    }
    CHECK(k == 0 && mo < 0.6, "  500 steps on at phi=%.2f (%s), largest overlap %.3f", phi1,
          k ? rh_sim_trouble(s) : "ok", mo);
}

static void test_set_phi(void)
{
    printf("set-phi on a live sample\n");
    rh_sim *s = make(400, 0.79, 1.0, 1e-2, 8);
    int rc = s ? rh_sim_prepare(s, why, sizeof why) : -1;
    CHECK(rc == 0, "phi=0.79 prepared (%s)", rc ? why : "ok");
    if (rc) {
        rh_sim_free(s);
        return;
    }
    long k = run_checked(s, 2000);
    CHECK(k == 0, "sheared to strain %.2f", s->strain);
    const double L0 = s->L;
    set_phi_round(s, 0.81, 0.1, 0.0);
    set_phi_round(s, 0.79, 0.1, 0.0);
    CHECK(fabs(s->L - L0) < 1e-12 * L0, "back at phi=0.79 the box is the original (%.3g)",
          fabs(s->L - L0) / L0);
    set_phi_round(s, 0.90, 0.5, 0.05); /* jammed: FIRE cannot remove every overlap */
    set_phi_round(s, 0.79, 0.1, 0.05);
    rh_sim_free(s);
}

/* the time-step scan at two packing fractions */
static void test_dt_scan_079(void)
{
    test_dt_scan(0.79);
}

static void test_dt_scan_090(void)
{
    test_dt_scan(0.90);
}

static const tu_case cases[] = {
    TU_CASE(test_tiny),        TU_CASE(test_nan),     TU_CASE(test_head_on),
    TU_CASE(test_mu),          TU_CASE(test_dense),   TU_CASE(test_dt_scan_079),
    TU_CASE(test_dt_scan_090), TU_CASE(test_set_phi), {0}};

int main(int argc, char **argv)
{
    return tu_main(argc, argv, cases);
}
