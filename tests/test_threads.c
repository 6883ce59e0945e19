/* Threads of the force loop and the integrator (core/model/contact.c, core/model/integrate.c).
 *
 *  1. Reproducible: two runs with 2 threads from the same seed agree bit for bit (positions,
 *     velocities, spins, springs, every observable) after a sheared run with neighbour-list
 *     rebuilds and sliding contacts, for the paper's conventions, for LAMMPS's (the generic
 *     kernel) and for mu = 0.
 *  2. The same physics: 2 threads and 1 thread agree to round-off over a short run (the sums
 *     are split differently, so not bit for bit; the difference starts at 1e-16 and grows
 *     only slowly over a few hundred steps).
 *  3. The thread count can change between steps (1 -> 2 -> 1) without harm, and
 *     rh_sim_set_threads() reports what it set (at most the processors there are).
 *  4. The phase profile (rh_sim_profile) counts the steps it saw, its phases add up to no
 *     more than the steps' wall time, every thread spends time in the forces, and a
 *     profiled run is the same bit for bit as one that is not.
 * Runs with 1 thread only, and says so, where OpenMP or a second processor is missing. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "sim.h"
#include "state.h"
#include "testutil.h"

static char why[256];

static rh_sim *make(long n, double mu, const char *conv, double gdot)
{
    rh_params p;
    rh_params_default(&p);
    p.n = n;
    p.phi = 0.80;
    p.mu = mu;
    p.skin = 0.1;
    p.seed = 21;
    rh_sim *s = NULL;
    if (rh_sim_new(&s, &p, why, sizeof why) < 0) {
        printf("rh_sim_new: %s\n", why);
        exit(2);
    }
    if (conv) /* LAMMPS's conventions: the kernel with the switches read at run time */
        if (rh_sim_set_param(s, "veval", "half", why, sizeof why) < 0 ||
            rh_sim_set_param(s, "arm", "granular", why, sizeof why) < 0 ||
            rh_sim_set_param(s, "dashpot", "reduced", why, sizeof why) < 0 ||
            rh_sim_set_param(s, "gt", "0.05", why, sizeof why) < 0) {
            printf("set_param: %s\n", why);
            exit(2);
        }
    if (rh_sim_set_rate(s, gdot, why, sizeof why) < 0 || rh_sim_prepare(s, why, sizeof why) < 0) {
        printf("prepare: %s\n", why);
        exit(2);
    }
    return s;
}

static int run(rh_sim *s, long k, long *nslide)
{
    for (long i = 0; i < k; i++) {
        if (rh_sim_step(s) < 0) {
            printf("  step %ld: %s\n", s->step, rh_sim_trouble(s));
            return -1;
        }
        if (nslide) *nslide += s->obs.nslide;
    }
    return 0;
}

#define SAME(a, b, n) (memcmp((a), (b), (size_t)(n) * sizeof *(a)) == 0)

/* Bit for bit: the persistent state and the observables. */
static int identical(const rh_sim *a, const rh_sim *b)
{
    const long n = a->n;
    int same = SAME(a->x, b->x, n) && SAME(a->y, b->y, n) && SAME(a->vx, b->vx, n) &&
               SAME(a->vy, b->vy, n) && SAME(a->w, b->w, n) && SAME(a->tag, b->tag, n) &&
               SAME(a->fx, b->fx, n) && SAME(a->fy, b->fy, n) && SAME(a->tq, b->tq, n) &&
               a->nl.npairs == b->nl.npairs && SAME(a->nl.nbr, b->nl.nbr, a->nl.npairs) &&
               memcmp(&a->obs, &b->obs, sizeof a->obs) == 0;
    if (same && a->nl.hx)
        same = SAME(a->nl.hx, b->nl.hx, a->nl.npairs) && SAME(a->nl.hy, b->nl.hy, a->nl.npairs);
    return same;
}

/* Largest difference by particle tag: positions (minimum image) and velocities. */
static void difference(const rh_sim *a, const rh_sim *b, double *dr, double *dv)
{
    const long n = a->n;
    long *slot = malloc((size_t)n * sizeof *slot);
    for (long i = 0; i < n; i++)
        slot[b->tag[i]] = i;
    *dr = *dv = 0;
    for (long i = 0; i < n; i++) {
        const long j = slot[a->tag[i]];
        double dx = a->x[i] - b->x[j], dy = a->y[i] - b->y[j];
        rh_le_image(a, &dx, &dy);
        *dr = fmax(*dr, hypot(dx, dy));
        *dv = fmax(*dv,
                   fabs(a->vx[i] - b->vx[j]) + fabs(a->vy[i] - b->vy[j]) + fabs(a->w[i] - b->w[j]));
    }
    free(slot);
}

static void test_reproducible(int nt)
{
    static const struct {
        double mu;
        const char *conv, *name;
    } cases[] = {{1.0, NULL, "paper's conventions"},
                 {1.0, "lammps", "LAMMPS's conventions, gamma_t > 0"},
                 {0.0, NULL, "mu = 0"}};
    for (size_t c = 0; c < sizeof cases / sizeof *cases; c++) {
        rh_sim *a = make(2000, cases[c].mu, cases[c].conv, 0.01);
        rh_sim *b = make(2000, cases[c].mu, cases[c].conv, 0.01);
        const int ta = rh_sim_set_threads(a, nt), tb = rh_sim_set_threads(b, nt);
        const long r0 = rh_sim_rebuilds(a);
        long nslide = 0;
        int ok = ta == nt && tb == nt && run(a, 1500, &nslide) == 0 && run(b, 1500, NULL) == 0;
        CHECK(ok && identical(a, b),
              "%d threads, %s: two runs agree bit for bit after 1500 steps (%ld rebuilds, "
              "%.1f sliding contacts per step, sxy=%.17g)",
              nt, cases[c].name, rh_sim_rebuilds(a) - r0, (double)nslide / 1500.0, a->obs.sxy);
        rh_sim_free(a), rh_sim_free(b);
    }
}

static void test_round_off(int nt)
{
    for (int mu = 1; mu >= 0; mu--) {
        rh_sim *a = make(2000, mu, NULL, 0.01), *b = make(2000, mu, NULL, 0.01);
        rh_sim_set_threads(b, nt);
        double worst_s = 0, dr = 0, dv = 0;
        int ok = 1;
        for (int k = 0; k < 300 && ok; k++) {
            ok = run(a, 1, NULL) == 0 && run(b, 1, NULL) == 0;
            worst_s = fmax(worst_s, fmax(fabs(a->obs.sxy - b->obs.sxy), fabs(a->obs.p - b->obs.p)) /
                                        fabs(a->obs.p));
        }
        difference(a, b, &dr, &dv);
        CHECK(ok && !identical(a, b) == (nt > 1) && dr < 1e-10 && dv < 1e-10 && worst_s < 1e-10,
              "mu=%d: %d threads against 1 over 300 steps: positions %.1e, velocities %.1e, "
              "stress %.1e of p (round-off)",
              mu, nt, dr, dv, worst_s);
        rh_sim_free(a), rh_sim_free(b);
    }
}

static void test_switch(int nt)
{
    rh_sim *a = make(1000, 1.0, NULL, 0.01), *b = make(1000, 1.0, NULL, 0.01);
    int ok = run(a, 200, NULL) == 0 && run(b, 100, NULL) == 0;
    ok = ok && rh_sim_set_threads(b, nt) == nt && run(b, 50, NULL) == 0;
    ok = ok && rh_sim_set_threads(b, 1) == 1 && run(b, 50, NULL) == 0;
    double dr, dv;
    difference(a, b, &dr, &dv);
    CHECK(ok && dr < 1e-10 && dv < 1e-10,
          "threads 1 -> %d -> 1 between steps: the run goes on as with 1 thread, to round-off "
          "(%.1e, %.1e)",
          nt, dr, dv);
    CHECK(rh_sim_set_threads(b, 0) == 1 && rh_sim_set_threads(b, 1 << 20) >= 1,
          "rh_sim_set_threads: 0 gives 1, a huge count is capped");
    rh_sim_free(a), rh_sim_free(b);
}

static double wall(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void test_profile(int nt)
{
    rh_sim *a = make(1000, 1.0, NULL, 0.01), *b = make(1000, 1.0, NULL, 0.01);
    rh_sim_set_threads(a, nt), rh_sim_set_threads(b, nt);
    int ok = run(a, 20, NULL) == 0 && run(b, 20, NULL) == 0;
    rh_sim_profile(a, 1);
    const double t0 = wall();
    ok = ok && run(a, 300, NULL) == 0;
    const double elapsed = wall() - t0;
    ok = ok && run(b, 300, NULL) == 0;
    rh_profile pf;
    rh_sim_profile_get(a, &pf);
    double in0 = 0, neg = 0, force_min = INFINITY;
    for (int t = 0; t < pf.threads && t < RH_PROF_THREADS; t++) {
        double in = 0;
        for (int k = 0; k < RH_PH_STEP; k++) {
            in += pf.t[t][k];
            neg = fmin(neg, pf.t[t][k]);
        }
        if (t == 0) in0 = in;
        ok = ok && in <= pf.t[0][RH_PH_STEP] * (1 + 1e-9); /* inside the steps */
        force_min = fmin(force_min, pf.t[t][RH_PH_FORCE]);
    }
    CHECK(ok && pf.steps == 300 && pf.threads == nt && neg == 0.0 && force_min > 0 &&
              pf.t[0][RH_PH_STEP] <= elapsed && in0 > 0,
          "profile, %d thread(s): 300 steps counted (%ld), each thread's phases within the "
          "steps' %.3f s of %.3f s wall (thread 0's: %.3f s), forces > 0 on every thread",
          nt, pf.steps, pf.t[0][RH_PH_STEP], elapsed, in0);
    CHECK(identical(a, b),
          "a profiled run (%d thread(s)) is the same bit for bit as one that "
          "is not",
          nt);
    rh_sim_profile(a, 0);
    ok = run(a, 10, NULL) == 0;
    rh_sim_profile_get(a, &pf);
    CHECK(ok && pf.steps == 0 && pf.t[0][RH_PH_STEP] == 0.0,
          "profile off: zeroed, and no step is counted");
    rh_sim_free(a), rh_sim_free(b);
}

static int nt; /* the threads this machine gives (1 or 2), found in main */

static void reproducible(void)
{
    test_reproducible(nt);
}

static void round_off(void)
{
    if (nt > 1) test_round_off(nt);
}

static void thread_switch(void)
{
    test_switch(nt);
}

static void profile_1(void)
{
    test_profile(1);
}

static void profile_nt(void)
{
    if (nt > 1) test_profile(nt);
}

static const tu_case cases[] = {TU_CASE(reproducible), TU_CASE(round_off),  TU_CASE(thread_switch),
                                TU_CASE(profile_1),    TU_CASE(profile_nt), {0}};

int main(int argc, char **argv)
{
    rh_sim *probe = make(100, 1.0, NULL, 0.0);
    nt = rh_sim_set_threads(probe, 2);
    rh_sim_free(probe);
    if (nt < 2) printf("only 1 thread here (no OpenMP or one processor): 1-thread checks only\n");
    return tu_main(argc, argv, cases);
}
