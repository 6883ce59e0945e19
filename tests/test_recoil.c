/* A motor that reverses, on the simulated sample (N = 100, the paper's defaults otherwise).
 *
 * 1. Creep and recovery of a jammed sample (phi = 0.85, far above jamming; 3 seeds): held
 *    at a stress well below its yield stress (checked afterwards) the strain stops growing;
 *    released (target 0, the running motor kept, as `set-stress 0` does) the motor reverses
 *    and the sample recoils: the strain decreases by more than 30% of the creep.
 * 2. The same on a dilute sample (phi = 0.4, zeta = 1: drag, hardly a contact): a viscous liquid
 *    does not recoil.  After the release the strain never decreases (beyond 1e-9), the
 *    motor stops, and the strain the motor's inertia adds is below its bound (rate tau).
 * 3. The mirror image on the dilute sample (4 seeds, each prepared twice and driven both
 *    ways, paired): rate control at -gdot gives the stress -sigma(gdot) and the same
 *    viscosity eta = sigma/gdot (positive) within errors, the Lees-Edwards offset running
 *    backwards over several box lengths; a negative target gives a negative rate of the same
 *    size, and both equal the rate-controlled gdot within errors.
 * 4. A checkpoint saved while the motor turns backwards (a recoil) and loaded goes on bit for
 *    bit as the uninterrupted run; one of format 3 (before the reversal) loads and goes on as
 *    one of the current format, and cannot hold a backward motor. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <unistd.h>

#include "checkpoint.h"
#include "error.h"
#include "measure.h"
#include "state.h"
#include "test_sample.h"
#include "testutil.h"

static char why[256];

/* Starts stress control at target; keep: the running motor goes on (a new target, as the
 * daemon's set-stress on a running motor), else a fresh motor with the stress now. */
static int stress(rh_sim *s, double target, int keep)
{
    rh_prog g;
    memset(&g, 0, sizeof g);
    g.kind = RH_PROG_STRESS;
    g.until = RH_UNTIL_EVER;
    if (keep && s->prog.kind == RH_PROG_STRESS) {
        g.ctrl = s->prog.ctrl;
    } else {
        rh_ctrl_defaults(&g.ctrl);
        g.ctrl.sigma_f = s->obs.sxy;
    }
    g.ctrl.target = target;
    int rc = rh_sim_prog_start(s, &g, why, sizeof why);
    if (rc < 0) printf("  start: %s\n", why);
    return rc;
}

static int rate(rh_sim *s, double gdot)
{
    rh_prog g;
    memset(&g, 0, sizeof g);
    g.kind = RH_PROG_RUN;
    g.until = RH_UNTIL_EVER;
    if (rh_sim_set_rate(s, gdot, why, sizeof why) < 0) return -1;
    return rh_sim_prog_start(s, &g, why, sizeof why);
}

typedef struct seen {
    double min_strain, max_strain, min_rate, max_rate;
    int bad;
} seen;

static void seen_init(seen *w)
{
    w->min_strain = w->min_rate = INFINITY;
    w->max_strain = w->max_rate = -INFINITY;
    w->bad = 0;
}

static void run_for(rh_sim *s, rh_meas *m, double time, seen *w)
{
    double end = s->time + time;
    while (s->time < end - 1e-9) {
        if (rh_sim_prog_step(s) < 0) {
            printf("  unstable: %s\n", rh_sim_trouble(s));
            w->bad = 1;
            return;
        }
        if (m) rh_meas_update(m, s);
        if (!isfinite(s->obs.sxy) || !(fabs(s->gdot) <= RH_CTRL_RATE_MAX)) w->bad = 1;
        w->min_strain = fmin(w->min_strain, s->strain);
        w->max_strain = fmax(w->max_strain, s->strain);
        w->min_rate = fmin(w->min_rate, s->gdot);
        w->max_rate = fmax(w->max_rate, s->gdot);
    }
}

/* Creep at sigma0 from rest for 900 time, then let go for 400; the strains. */
static void jammed(long seed)
{
    rh_sim *s = ts_make(100, 0.85, 0.1, seed);
    rh_meas *m = NULL;
    if (!s || rh_meas_new(&m, 1024) < 0) {
        CHECK(0, "jammed sample");
        rh_sim_free(s);
        return;
    }
    seen w;
    seen_init(&w);
    const double sigma0 = 2e-3, g0 = s->strain, s0 = s->obs.sxy;
    stress(s, sigma0, 0);
    run_for(s, NULL, 800, &w);
    double late = s->strain;
    run_for(s, NULL, 100, &w);
    late = s->strain - late;
    double crept = s->strain - g0;
    CHECK(!w.bad && crept > 0 && fabs(late) < 0.1 * (w.max_strain - g0),
          "seed %ld: phi 0.85 (shear stress %.2g at rest), creep at sigma0 = %.3g for 900: "
          "strain %.4g (peak %.4g), %.2g in the last 100 time: a solid",
          seed, s0, sigma0, crept, w.max_strain - g0, late);
    const double held = s->strain;
    stress(s, 0, 1);
    seen_init(&w);
    run_for(s, NULL, 400, &w);
    double recovered = held - s->strain;
    CHECK(!w.bad && w.min_rate < 0 && recovered > 0.3 * crept,
          "... released (target 0): the motor reverses (rate down to %.3g) and the sample "
          "recoils by %.4g of the %.4g crept (%.0f%%), the stress left %.2g",
          w.min_rate, recovered, crept, 100 * recovered / crept, s->obs.sxy);
    /* sigma0 was below the yield stress: the stress of steady flow at a low rate */
    rate(s, 1e-3);
    run_for(s, NULL, 300, &w);
    rh_meas_reset(m, s);
    run_for(s, m, 2000, &w);
    rh_stress_report r;
    rh_meas_stress(m, s, &r);
    CHECK(!w.bad && r.sxy.mean - 3 * r.sxy.err > sigma0,
          "... sigma0 is below the dynamic yield stress %.3g +- %.1g (flow at gdot 1e-3, 3 "
          "errors)",
          r.sxy.mean, r.sxy.err);
    rh_meas_free(m);
    rh_sim_free(s);
}

/* Mean and standard error of n values. */
static void mean_err(const double *v, int n, double *mean, double *err)
{
    double a = 0, q = 0;
    for (int i = 0; i < n; i++)
        a += v[i];
    a /= n;
    for (int i = 0; i < n; i++)
        q += (v[i] - a) * (v[i] - a);
    *mean = a;
    *err = sqrt(q / (n - 1) / n);
}

#define SEEDS 4

/* The dilute sample (Newtonian) on SEEDS seeds: each seed is prepared twice and driven
 * forwards and backwards from the same state; the comparisons are paired, their errors the
 * scatter over the seeds (an N = 100 sample's slow fluctuations exceed one run's error). */
static void dilute(void)
{
    const double g = 0.01;
    double deta[SEEDS], drate[SEEDS], dsc[SEEDS], eta[SEEDS];
    int bad = 0;
    double worst_after = 0, worst_min = 0, worst_bound = 1, lowest = INFINITY;
    for (int k = 0; k < SEEDS; k++) {
        rh_stress_report r[2], sc[2];
        rh_sim *s[2] = {ts_make(100, 0.4, 1.0, 5 + k), ts_make(100, 0.4, 1.0, 5 + k)};
        rh_meas *m = NULL;
        if (!s[0] || !s[1] || rh_meas_new(&m, 1024) < 0) {
            CHECK(0, "dilute sample");
            rh_sim_free(s[0]);
            rh_sim_free(s[1]);
            return;
        }
        seen w;
        seen_init(&w);
        for (int d = 0; d < 2; d++) {
            /* rate control at +-g, then stress control at +-(its stress) */
            rate(s[d], d ? -g : g);
            run_for(s[d], NULL, 100, &w);
            rh_meas_reset(m, s[d]);
            run_for(s[d], m, 450, &w);
            rh_meas_stress(m, s[d], &r[d]);
            stress(s[d], r[d].sxy.mean, 0);
            run_for(s[d], NULL, 200, &w);
            rh_meas_reset(m, s[d]);
            run_for(s[d], m, 500, &w);
            rh_meas_stress(m, s[d], &sc[d]);
            lowest = fmin(lowest, d ? -w.max_rate : w.min_rate);
        }
        eta[k] = r[0].eta;
        deta[k] = r[1].eta / r[0].eta - 1;
        drate[k] = -sc[1].rate.mean / sc[0].rate.mean - 1;
        dsc[k] = 0.5 * (sc[0].rate.mean - sc[1].rate.mean) / g - 1;
        if (!(r[1].sxy.mean < 0 && r[1].eta > 0 && sc[1].rate.mean < 0)) bad = 1;
        /* a liquid does not recoil: let go of the forward one */
        double flowing = s[0]->gdot;
        const double held = s[0]->strain;
        stress(s[0], 0, 1);
        seen_init(&w);
        run_for(s[0], NULL, 300, &w);
        double after = s[0]->strain - held;
        worst_min = fmin(worst_min, w.min_strain - held);
        worst_after = fmax(worst_after, after / (flowing * RH_CTRL_TAU));
        if (s[0]->gdot != 0) worst_bound = 0;
        bad |= w.bad;
        rh_meas_free(m);
        rh_sim_free(s[0]);
        rh_sim_free(s[1]);
    }
    double me, ee, mr, er, ms, es, m_eta, e_eta;
    mean_err(deta, SEEDS, &me, &ee);
    mean_err(drate, SEEDS, &mr, &er);
    mean_err(dsc, SEEDS, &ms, &es);
    mean_err(eta, SEEDS, &m_eta, &e_eta);
    CHECK(!bad && fabs(me) < 3 * ee + 1e-12,
          "phi 0.4 (eta %.4g +- %.1g over %d seeds), rate control at -%g: the mirror stress, "
          "eta(-gdot)/eta(gdot) - 1 = %+.3f +- %.3f, eta > 0",
          m_eta, e_eta, SEEDS, g, me, ee);
    CHECK(!bad && lowest < 0 && fabs(mr) < 3 * er + 1e-12,
          "stress control at -sigma(gdot): a negative rate, -rate(-sigma)/rate(sigma) - 1 = "
          "%+.3f +- %.3f",
          mr, er);
    CHECK(!bad && fabs(ms) < 3 * es + 1e-12,
          "... and the rate both ways is the rate-controlled one: |rate|/gdot - 1 = %+.3f +- "
          "%.3f",
          ms, es);
    CHECK(!bad && worst_min >= -1e-9 && worst_bound == 1 && worst_after <= 1,
          "creep at sigma(gdot), released: no recoil (lowest strain %+.2g from the release), "
          "the motor stops after at most %.2f x the bound rate tau on the strain",
          worst_min, worst_after);
}

/* A checkpoint in the middle of a recoil (the motor turning backwards) goes on bit for bit. */
static void restart(void)
{
    char dir[] = "/tmp/rheod-recoil.XXXXXX";
    if (!mkdtemp(dir)) {
        CHECK(0, "a temporary directory for the checkpoint");
        return;
    }
    const long K = 5000;
    rh_sim *a = ts_make(100, 0.85, 0.1, 1), *b = ts_make(100, 0.85, 0.1, 1), *c = NULL;
    seen w;
    seen_init(&w);
    if (!a || !b) {
        CHECK(0, "restart samples");
    } else {
        rh_sim *both[2] = {a, b};
        for (int k = 0; k < 2; k++) {
            stress(both[k], 2e-3, 0);
            run_for(both[k], NULL, 800, &w);
            stress(both[k], 0, 1);
        }
        for (long i = 0; i < 2 * K; i++)
            rh_sim_prog_step(a);
        for (long i = 0; i < K; i++)
            rh_sim_prog_step(b);
        int backwards = b->prog.ctrl.dir == -1 && b->gdot < 0;
        char path[600];
        snprintf(path, sizeof path, "%s/recoil.h5", dir);
        int rc = rh_checkpoint_save(b, NULL, path, NULL, why, sizeof why);
        if (rc == 0) rc = rh_checkpoint_load(&c, NULL, path, NULL, why, sizeof why);
        CHECK(rc == 0 && backwards,
              "checkpoint in the middle of the recoil (rate %.3g, direction %d): %s", b->gdot,
              b->prog.ctrl.dir, rc ? why : "saved and loaded");
        if (rc == 0) {
            for (long i = 0; i < K; i++)
                rh_sim_prog_step(c);
            int same = memcmp(&a->prog, &c->prog, sizeof a->prog) == 0 &&
                       memcmp(a->x, c->x, (size_t)a->n * sizeof *a->x) == 0 &&
                       memcmp(a->vx, c->vx, (size_t)a->n * sizeof *a->vx) == 0 &&
                       memcmp(&a->gdot, &c->gdot, sizeof a->gdot) == 0;
            CHECK(same, "... and goes on bit for bit (rate %.6g, strain %.6g)", c->gdot, c->strain);
        }
        unlink(path);
    }
    rmdir(dir);
    rh_sim_free(a);
    rh_sim_free(b);
    rh_sim_free(c);
}

/* A checkpoint of format 3 (before the motor could reverse; what a campaign's checkpoints of
 * that version are) loads with direction +1 and the stress scale of its target, and goes on
 * bit for bit as one of the current format; a motor turning backwards cannot be written in
 * format 3. */
static void old_format(void)
{
    char dir[] = "/tmp/rheod-recoil3.XXXXXX";
    if (!mkdtemp(dir)) {
        CHECK(0, "a temporary directory for the checkpoint");
        return;
    }
    char p3[600], p4[600];
    snprintf(p3, sizeof p3, "%s/f3.h5", dir);
    snprintf(p4, sizeof p4, "%s/f4.h5", dir);
    rh_sim *a = ts_make(100, 0.85, 0.1, 2), *c3 = NULL, *c4 = NULL;
    if (!a) {
        CHECK(0, "format-3 sample");
    } else {
        stress(a, 1e-3, 0);
        for (long i = 0; i < 3000; i++)
            rh_sim_prog_step(a);
        int rc = rh_checkpoint__save_format(a, NULL, p3, NULL, 3, why, sizeof why);
        if (rc == 0) rc = rh_checkpoint_save(a, NULL, p4, NULL, why, sizeof why);
        if (rc == 0) rc = rh_checkpoint_load(&c3, NULL, p3, NULL, why, sizeof why);
        if (rc == 0) rc = rh_checkpoint_load(&c4, NULL, p4, NULL, why, sizeof why);
        CHECK(rc == 0 && c3->prog.ctrl.dir == 1 && c3->prog.ctrl.ref == 1e-3,
              "a format-3 file loads with dir=+1 and ref=|target| (%s)", rc ? why : "loaded");
        if (rc == 0) {
            for (long i = 0; i < 3000; i++) {
                rh_sim_prog_step(c3);
                rh_sim_prog_step(c4);
            }
            int same = memcmp(&c3->prog, &c4->prog, sizeof c3->prog) == 0 &&
                       memcmp(c3->x, c4->x, (size_t)c3->n * sizeof *c3->x) == 0 &&
                       memcmp(&c3->gdot, &c4->gdot, sizeof c3->gdot) == 0;
            CHECK(same, "... and goes on bit for bit as the format-%d file", RH_CKPT_VERSION);
        }
        stress(a, -1e-3, 1);
        for (long i = 0; i < 3000 && a->prog.ctrl.dir == 1; i++)
            rh_sim_prog_step(a);
        rc = rh_checkpoint__save_format(a, NULL, p3, NULL, 3, why, sizeof why);
        CHECK(a->prog.ctrl.dir == -1 && rc == RH_EIO && strstr(why, "backwards"),
              "format 3 refuses a motor turning backwards (dir %d: %s)", a->prog.ctrl.dir,
              rc ? why : "written");
        unlink(p3);
        unlink(p4);
    }
    rmdir(dir);
    rh_sim_free(a);
    rh_sim_free(c3);
    rh_sim_free(c4);
}

/* the jammed sample, three seeds */
static void jammed_1(void)
{
    jammed(1);
}

static void jammed_2(void)
{
    jammed(2);
}

static void jammed_3(void)
{
    jammed(3);
}

static const tu_case cases[] = {TU_CASE(jammed_1),
                                TU_CASE(jammed_2),
                                TU_CASE(jammed_3),
                                TU_CASE(dilute),
                                TU_CASE(restart),
                                TU_CASE(old_format),
                                {0}};

int main(int argc, char **argv)
{
    return tu_main(argc, argv, cases);
}
