/* rheod-bench: speed of the core, and speed against accuracy (docs/performance.md).
 *
 *   rheod-bench prepare out=FILE [gdot=G] [param=value ...]
 *       a configuration from the seed (rh_sim_prepare), written as a LAMMPS data file so
 *       that LAMMPS and rheod start from the same state (bench/run.sh).
 *
 *   rheod-bench speed [data=FILE] [gdot=1e-4] [steps=20000] [warm=2000] [threads=1]
 *                     [segments=10] [tile=K] [profile=0|1] [param=value ...]
 *       the sample from FILE (else prepared from the seed; tile=K prepares N/K^2 disks and
 *       repeats that periodic box K x K times, for very large N), warm-up steps, then
 *       `steps` timed steps in `segments` equal parts.  One line of key=value:
 *         rate       particle-steps per second of wall time over all timed steps
 *         best worst the fastest and slowest segment (the machine is shared: the best
 *                    segment is the least disturbed)
 *         ns         wall nanoseconds per particle-step (from rate)
 *         cpu        CPU seconds of the process over wall seconds (threads at work)
 *         rebuilds   neighbour-list builds during the timed steps
 *         bytes      rh_sim_bytes() per particle; rss: peak resident set per particle
 *         sxy p      means over the timed steps (a sanity check against LAMMPS)
 *       profile=1 adds a line per thread, "# phases thread=T drift=... (us per step)": the
 *       wall microseconds per step in each phase of the step (rh_sim_profile in sim.h), and
 *       for thread 0 what lies outside its phases (hand-over, observables) and outside the
 *       steps (this program's loop).
 *
 *   rheod-bench dt [data=FILE] [gdot=1e-4] dts=0.005,0.01,... [warm_strain=W] [strain=S]
 *                  [threads=1] [param=value ...]
 *       for each dt, from the same configuration: a warm-up over the strain W, then
 *       <sigma_xy> and <p> over the strain S with blocking errors (core/analysis/measure.h), the
 * wall time per unit strain, and the deviation from the first (smallest) dt with its combined
 * error.  A dt at which the core reports RH_EUNSTABLE is shown as such with the core's reason; the
 * sweep goes on with the next dt.  autoskin=1: the skin grows with the strain per step
 * (auto_skin()), as one would choose it at a large dt.
 *
 *   rheod-bench skin [data=FILE] [gdot=1e-4] skins=0.05,0.1,... [steps=20000] [warm=2000]
 *       for each skin: the rate and the rebuilds of a speed run, and the cost of one
 *       rebuild (steps with a rebuild at every step against plain steps), in units of one
 *       step: what the choice of the default skin rests on.
 *
 *   rheod-bench stability [data=FILE] [gdot=1e-4] lo=DT hi=DT [steps=20000] [tol=0.005]
 *       bisects the dt between a stable `lo` and an unstable `hi` (RH_EUNSTABLE within
 *       `steps` steps) down to a relative width tol.
 *
 *   rheod-bench sync [threads=2] [steps=100000]
 *       what the threads of a step pay to meet on this machine: the time of one
 *       rh_team_barrier (all threads spinning, nothing else to do) and of one rh_team_run
 *       of an empty job (the hand-over to the team and back), each the best of 5 rounds of
 *       `steps`.  A step on the team meets three times (four with a rebuild or a wrap:
 *       docs/performance.md).  line_ns: what one cache line costs that thread 0 writes
 *       and thread 1 then reads (128 lines, about as many as the border rows of a
 *       two-thread step at N=4900 hold, each written and read once in each of `steps`
 *       rounds, between two barriers; the best of 5, less those two barriers, which the
 *       same loop without the lines prices): the price of the lines that cross between
 *       the cores every step, which on a VM moves with where the hypervisor puts its
 *       processors.
 *
 * Every other key=value goes to rh_sim_set_param (n, phi, mu, skin, dt, ...).  Exit status
 * 0, 1 on a usage error, 2 when the core refused or failed. */
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "error.h"
#include "lammps_data.h"
#include "measure.h"
#include "sim.h"
#include "team.h"

static char why[512];

static double now(clockid_t clk)
{
    struct timespec t;
    clock_gettime(clk, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int fail(int rc, const char *what)
{
    fprintf(stderr, "rheod-bench: %s: %s (%s)\n", what, why, rh_err_word(rc));
    return 2;
}

static void usage(void)
{
    fprintf(stderr, "usage: rheod-bench prepare|speed|dt|skin|stability|sync [key=value ...] "
                    "(see bench/bench.c)\n");
}

/* Options common to the modes; model parameters go to the sample directly. */
typedef struct {
    const char *data, *out, *dts, *skins;
    double gdot, warm_strain, strain, lo, hi, tol;
    long steps, warm, threads, segments, tile, autoskin, profile;
} opts_t;

static int parse_opts(int argc, char **argv, opts_t *o, rh_params *p)
{
    *o = (opts_t){.gdot = 1e-4,
                  .steps = 20000,
                  .warm = 2000,
                  .threads = 1,
                  .segments = 10,
                  .tile = 1,
                  .warm_strain = 0.02,
                  .strain = 0.1,
                  .tol = 0.005,
                  .dts = "0.005,0.01,0.02,0.05,0.1,0.2",
                  .skins = "0.05,0.1,0.15,0.2,0.3"};
    rh_params_default(p);
    p->n = 4900;
    for (int k = 0; k < argc; k++) {
        char *eq = strchr(argv[k], '=');
        if (!eq) return -1;
        *eq = '\0';
        const char *key = argv[k], *val = eq + 1;
        char *end = NULL;
#define DBL(name, field)                                                                           \
    else if (strcmp(key, name) == 0)                                                               \
    {                                                                                              \
        o->field = strtod(val, &end);                                                              \
        if (!*val || *end || !isfinite(o->field)) return -1;                                       \
    }
#define LNG(name, field)                                                                           \
    else if (strcmp(key, name) == 0)                                                               \
    {                                                                                              \
        o->field = strtol(val, &end, 10);                                                          \
        if (!*val || *end || o->field < 0) return -1;                                              \
    }
        if (strcmp(key, "data") == 0)
            o->data = val;
        else if (strcmp(key, "out") == 0)
            o->out = val;
        else if (strcmp(key, "dts") == 0)
            o->dts = val;
        else if (strcmp(key, "skins") == 0)
            o->skins = val;
        // clang-format off: an else-if chain of macros, which clang-format 14 rewraps
        // differently on every run
        DBL("gdot", gdot)
        DBL("strain", strain)
        DBL("lo", lo)
        DBL("hi", hi)
        DBL("tol", tol)
        DBL("warm_strain", warm_strain)
        LNG("warm", warm)
        LNG("steps", steps)
        LNG("threads", threads)
        LNG("segments", segments)
        LNG("tile", tile)
        LNG("autoskin", autoskin)
        LNG("profile", profile)
        else if (rh_params_set(p, key, val, why, sizeof why) < 0)
        // clang-format on
        {
            fprintf(stderr, "rheod-bench: %s\n", why);
            return -1;
        }
#undef DBL
#undef LNG
    }
    if (o->segments < 1) o->segments = 1;
    if (o->tile < 1) o->tile = 1;
    return rh_params_check(p, why, sizeof why) < 0 ? -1 : 0;
}

/* Atom count of a data file, so that n need not be given with data=. */
static long peek_natoms(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f) return -1;
    char line[512];
    long n = -1;
    for (int lineno = 0; n < 0 && lineno < 64 && fgets(line, sizeof line, f); lineno++) {
        long v;
        char word[16];
        if (lineno > 0 && sscanf(line, "%ld %15s", &v, word) == 2 && strcmp(word, "atoms") == 0)
            n = v;
    }
    fclose(f);
    return n;
}

/* A prepared sample: from the data file, or from the seed (tiled K x K when asked). */
static int make_sample(const opts_t *o, rh_params p, rh_sim **out)
{
    int rc;
    rh_sim *s;
    if (o->data) {
        long n = peek_natoms(o->data);
        if (n <= 0) {
            snprintf(why, sizeof why, "%s: no atom count", o->data);
            return RH_EIO;
        }
        p.n = n;
    }
    const long K = o->tile, n0 = p.n / (K * K);
    if (!o->data && K > 1) {
        if (n0 * K * K != p.n) {
            snprintf(why, sizeof why, "tile=%ld needs n divisible by %ld", K, K * K);
            return RH_EINVAL;
        }
        rh_params q = p;
        q.n = n0;
        rh_sim *t;
        if ((rc = rh_sim_new(&t, &q, why, sizeof why)) < 0) return rc;
        if ((rc = rh_sim_prepare(t, why, sizeof why)) < 0) return rh_sim_free(t), rc;
        rh_view v;
        rh_sim_view(t, &v);
        double *b = malloc((size_t)p.n * 3 * sizeof *b);
        if (!b) return rh_sim_free(t), RH_ENOMEM;
        double *x = b, *y = b + p.n, *r = b + 2 * p.n;
        long m = 0;
        for (long a = 0; a < K; a++)
            for (long c = 0; c < K; c++)
                for (long i = 0; i < n0; i++, m++) {
                    x[m] = v.x[i] + (double)c * v.L;
                    y[m] = v.y[i] + (double)a * v.L;
                    r[m] = v.rad[i];
                }
        const double L = v.L * (double)K;
        rh_sim_free(t);
        if ((rc = rh_sim_new(&s, &p, why, sizeof why)) < 0) return free(b), rc;
        rh_sim_set_rate(s, o->gdot, why, sizeof why);
        rc = rh_sim_set_configuration(s, L, x, y, r, NULL, NULL, NULL, why, sizeof why);
        free(b);
        if (rc < 0) return rh_sim_free(s), rc;
        *out = s;
        return 0;
    }
    if ((rc = rh_sim_new(&s, &p, why, sizeof why)) < 0) return rc;
    if ((rc = rh_sim_set_rate(s, o->gdot, why, sizeof why)) < 0) return rh_sim_free(s), rc;
    rc = o->data ? rh_lammps_read(s, o->data, why, sizeof why) : rh_sim_prepare(s, why, sizeof why);
    if (rc < 0) return rh_sim_free(s), rc;
    *out = s;
    return 0;
}

static int cmd_prepare(const opts_t *o, rh_params p)
{
    rh_sim *s;
    int rc;
    if (!o->out) return usage(), 1;
    if ((rc = make_sample(o, p, &s)) < 0) return fail(rc, "prepare");
    if ((rc = rh_lammps_write(s, o->out, why, sizeof why)) < 0)
        return rh_sim_free(s), fail(rc, "write");
    rh_view v;
    rh_sim_view(s, &v);
    printf("wrote %s n=%ld L=%.17g phi=%.17g\n", o->out, v.n, v.L, rh_sim_params(s)->phi);
    rh_sim_free(s);
    return 0;
}

static int run_steps(rh_sim *s, long k)
{
    for (long i = 0; i < k; i++) {
        int rc = rh_sim_step(s);
        if (rc < 0) return rc;
    }
    return 0;
}

/* profile=1: microseconds per step in each phase, a line per thread (rh_sim_profile). */
static void print_profile(const rh_sim *s, double wall)
{
    static const char *name[RH_NPHASE] = {"drift",      "wait_drift", "between", "force",
                                          "wait_force", "kick",       "step"};
    rh_profile pf;
    rh_sim_profile_get(s, &pf);
    if (pf.steps <= 0) return;
    const double us = 1e6 / (double)pf.steps;
    for (int t = 0; t < pf.threads && t < RH_PROF_THREADS; t++) {
        printf("# phases thread=%d", t);
        for (int k = 0; k < RH_NPHASE; k++)
            if (k != RH_PH_STEP || t == 0) printf(" %s=%.2f", name[k], us * pf.t[t][k]);
        if (t == 0) {
            double in = 0;
            for (int k = 0; k < RH_PH_STEP; k++)
                in += pf.t[0][k];
            /* hand-over to the team and back, and the observables; then the caller's loop */
            printf(" outside_phases=%.2f caller=%.2f", us * (pf.t[0][RH_PH_STEP] - in),
                   us * (wall - pf.t[0][RH_PH_STEP]));
        }
        printf(" (us per step)\n");
    }
}

static int cmd_speed(const opts_t *o, rh_params p)
{
    rh_sim *s;
    int rc;
    if ((rc = make_sample(o, p, &s)) < 0) return fail(rc, "sample");
    const int threads = rh_sim_set_threads(s, (int)o->threads);
    const long n = rh_sim_params(s)->n;
    if ((rc = run_steps(s, o->warm)) < 0) {
        snprintf(why, sizeof why, "%s", rh_sim_trouble(s));
        return rh_sim_free(s), fail(rc, "warm-up");
    }
    const long seg = o->steps / o->segments > 0 ? o->steps / o->segments : 1;
    const long nseg = o->steps / seg;
    double best = 0, worst = INFINITY, sxy = 0, pr = 0;
    const long b0 = rh_sim_rebuilds(s);
    if (o->profile) rh_sim_profile(s, 1);
    const double w0 = now(CLOCK_MONOTONIC), c0 = now(CLOCK_PROCESS_CPUTIME_ID);
    for (long g = 0; g < nseg; g++) {
        const double t0 = now(CLOCK_MONOTONIC);
        for (long i = 0; i < seg; i++) {
            if ((rc = rh_sim_step(s)) < 0) {
                snprintf(why, sizeof why, "%s", rh_sim_trouble(s));
                return rh_sim_free(s), fail(rc, "step");
            }
            sxy += rh_sim_obs(s)->sxy, pr += rh_sim_obs(s)->p;
        }
        const double r = (double)n * (double)seg / (now(CLOCK_MONOTONIC) - t0);
        best = r > best ? r : best;
        worst = r < worst ? r : worst;
    }
    const double wall = now(CLOCK_MONOTONIC) - w0, cpu = now(CLOCK_PROCESS_CPUTIME_ID) - c0;
    const double done = (double)(nseg * seg), rate = (double)n * done / wall;
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    printf("n=%ld threads=%d mu=%g phi=%.4g gdot=%g dt=%g skin=%g steps=%.0f wall=%.3f "
           "rate=%.4g best=%.4g worst=%.4g ns=%.2f cpu=%.2f rebuilds=%ld bytes=%.1f rss=%.1f "
           "sxy=%.6g p=%.6g\n",
           n, threads, rh_sim_params(s)->mu, rh_sim_params(s)->phi, o->gdot, rh_sim_params(s)->dt,
           rh_sim_params(s)->skin, done, wall, rate, best, worst, 1e9 / rate, cpu / wall,
           rh_sim_rebuilds(s) - b0, (double)rh_sim_bytes(s) / (double)n,
           (double)ru.ru_maxrss * 1024.0 / (double)n, sxy / done, pr / done);
    if (o->profile) print_profile(s, wall);
    rh_sim_free(s);
    return 0;
}

/* One dt of the sweep: 0 with the estimates, or the core's error (trouble in why). */
typedef struct {
    double dt, sxy, sxy_err, p, p_err, wall_per_strain, strain_done;
    long steps;
    int reliable, rc;
} dtrun_t;

/* The skin for a strain per step eps = |gdot| dt when asked for (autoskin=1): the one that
 * minimises pair tests plus rebuilds in the cost model of docs/performance.md, sqrt(300 eps),
 * but at least the default. */
static double auto_skin(const opts_t *o, const rh_params *p, double dt)
{
    const double s = sqrt(300.0 * fabs(o->gdot) * dt);
    return o->autoskin ? (s > p->skin ? (s < 0.5 ? s : 0.5) : p->skin) : p->skin;
}

static int one_dt(const opts_t *o, rh_params p, double dt, dtrun_t *r)
{
    rh_sim *s;
    rh_meas *m;
    int rc;
    p.skin = auto_skin(o, &p, dt);
    p.dt = dt;
    memset(r, 0, sizeof *r);
    r->dt = dt;
    if ((rc = make_sample(o, p, &s)) < 0) return rc;
    rh_sim_set_threads(s, (int)o->threads);
    if ((rc = rh_meas_new(&m, 1024)) < 0) return rh_sim_free(s), rc;
    const double gd = fabs(o->gdot);
    const long nwarm = (long)ceil(o->warm_strain / (gd * dt));
    const long nrun = (long)ceil(o->strain / (gd * dt));
    rc = run_steps(s, nwarm);
    double t0 = now(CLOCK_MONOTONIC);
    if (rc == 0) {
        rh_meas_reset(m, s);
        for (long i = 0; i < nrun && rc == 0; i++) {
            rc = rh_sim_step(s);
            if (rc == 0) rh_meas_update(m, s);
            r->steps = i + 1;
        }
    }
    const double wall = now(CLOCK_MONOTONIC) - t0;
    if (rc == 0) {
        rh_stress_report rep;
        rh_meas_stress(m, s, &rep);
        r->sxy = rep.sxy.mean, r->sxy_err = rep.sxy.err;
        r->p = rep.p.mean, r->p_err = rep.p.err;
        r->reliable = rep.sxy.reliable && rep.p.reliable;
        r->strain_done = rep.strain;
        r->wall_per_strain = wall / rep.strain;
    } else {
        snprintf(why, sizeof why, "%s", rh_sim_trouble(s));
        r->strain_done = rh_sim_obs(s)->strain;
    }
    r->rc = rc;
    rh_meas_free(m);
    rh_sim_free(s);
    return rc;
}

static int cmd_dt(const opts_t *o, rh_params p)
{
    char list[512];
    snprintf(list, sizeof list, "%s", o->dts);
    dtrun_t ref = {0};
    int have_ref = 0;
    rh_sim *probe; /* the sample's own N and phi (a data file sets them) */
    int prc = make_sample(o, p, &probe);
    if (prc < 0) return fail(prc, "sample");
    printf("# n=%ld phi=%.4g gdot=%g mu=%g threads=%ld warm strain %g, measured over strain "
           "%g%s\n",
           rh_sim_params(probe)->n, rh_sim_params(probe)->phi, o->gdot, p.mu, o->threads,
           o->warm_strain, o->strain,
           o->autoskin ? ", skin sqrt(300 gdot dt), at least the default" : "");
    rh_sim_free(probe);
    printf("# %-8s %12s %11s %11s %11s %11s %9s %9s %6s %s\n", "dt", "wall/strain", "sxy", "err",
           "p", "err", "dsxy/sxy", "dp/p", "nsig", "reliable");
    for (char *tok = strtok(list, ","); tok; tok = strtok(NULL, ",")) {
        const double dt = strtod(tok, NULL);
        dtrun_t r;
        int rc = one_dt(o, p, dt, &r);
        if (rc == RH_EUNSTABLE) {
            printf("%-10g unstable at strain %.4g: %s\n", dt, r.strain_done, why);
            fflush(stdout);
            continue;
        }
        if (rc < 0) return fail(rc, "dt run");
        if (!have_ref) ref = r, have_ref = 1;
        const double ds = (r.sxy - ref.sxy) / ref.sxy, dp = (r.p - ref.p) / ref.p;
        const double es = hypot(r.sxy_err, ref.sxy_err), ep = hypot(r.p_err, ref.p_err);
        const double nsig =
            fmax(es > 0 ? fabs(r.sxy - ref.sxy) / es : 0, ep > 0 ? fabs(r.p - ref.p) / ep : 0);
        printf("%-10g %12.4g %11.5g %11.3g %11.5g %11.3g %9.2e %9.2e %6.2f %d"
               " dsxy_err=%.2e dp_err=%.2e\n",
               dt, r.wall_per_strain, r.sxy, r.sxy_err, r.p, r.p_err, ds, dp, nsig, r.reliable,
               es / fabs(ref.sxy), ep / fabs(ref.p));
        fflush(stdout);
    }
    return 0;
}

/* Wall seconds of k steps (best of `reps` runs of k, the machine being shared). */
static double time_steps(rh_sim *s, long k, int reps, int *rc)
{
    double best = INFINITY;
    for (int r = 0; r < reps && *rc == 0; r++) {
        const double t0 = now(CLOCK_MONOTONIC);
        *rc = run_steps(s, k);
        const double t = now(CLOCK_MONOTONIC) - t0;
        best = t < best ? t : best;
    }
    return best;
}

static int cmd_skin(const opts_t *o, rh_params p)
{
    char list[512];
    snprintf(list, sizeof list, "%s", o->skins);
    printf("# n=%ld phi=%g gdot=%g mu=%g dt=%g: %ld steps after %ld\n", p.n, p.phi, o->gdot, p.mu,
           p.dt, o->steps, o->warm);
    printf("# %-6s %10s %9s %14s %12s %12s\n", "skin", "rate", "rebuilds", "rebuild/steps",
           "steps/build", "bytes/disk");
    for (char *tok = strtok(list, ","); tok; tok = strtok(NULL, ",")) {
        rh_params q = p;
        q.skin = strtod(tok, NULL);
        rh_sim *s;
        int rc = make_sample(o, q, &s);
        if (rc < 0) return fail(rc, "sample");
        const long n = rh_sim_params(s)->n;
        rc = run_steps(s, o->warm);
        const long b0 = rh_sim_rebuilds(s);
        const double t = rc ? 0 : time_steps(s, o->steps, 1, &rc);
        const long nb = rh_sim_rebuilds(s) - b0;
        /* one rebuild in units of a step: 50 steps rebuilding at each, against 50 plain */
        const double plain = rc ? 0 : time_steps(s, 50, 3, &rc);
        rh_sim_force_rebuild_every_step(s, 1);
        const double every = rc ? 0 : time_steps(s, 50, 3, &rc);
        rh_sim_force_rebuild_every_step(s, 0);
        if (rc < 0) {
            snprintf(why, sizeof why, "%s", rh_sim_trouble(s));
            return rh_sim_free(s), fail(rc, "step");
        }
        printf("%-8g %10.4g %9ld %14.2f %12.0f %12.1f\n", q.skin, (double)n * (double)o->steps / t,
               nb, (every - plain) / plain, nb ? (double)o->steps / (double)nb : INFINITY,
               (double)rh_sim_bytes(s) / (double)n);
        fflush(stdout);
        rh_sim_free(s);
    }
    return 0;
}

static int cmd_stability(const opts_t *o, rh_params p)
{
    double lo = o->lo, hi = o->hi;
    if (!(lo > 0 && hi > lo)) return usage(), 1;
    while ((hi - lo) / hi > o->tol) {
        const double mid = 0.5 * (lo + hi);
        rh_sim *s;
        rh_params q = p;
        q.skin = auto_skin(o, &p, mid);
        q.dt = mid;
        int rc = make_sample(o, q, &s);
        if (rc < 0) return fail(rc, "sample");
        rh_sim_set_threads(s, (int)o->threads);
        long k = 0;
        for (; k < o->steps && rc == 0; k++)
            rc = rh_sim_step(s);
        printf("dt=%.6g: %s after %ld steps%s%s\n", mid, rc == 0 ? "stable" : "UNSTABLE", k,
               rc ? ": " : "", rc ? rh_sim_trouble(s) : "");
        fflush(stdout);
        rh_sim_free(s);
        if (rc == RH_EUNSTABLE)
            hi = mid;
        else if (rc == 0)
            lo = mid;
        else
            return fail(rc, "step");
    }
    printf("stability limit: stable at dt=%.6g, unstable at dt=%.6g within %ld steps\n", lo, hi,
           o->steps);
    return 0;
}

static void sync_nothing(void *arg, int tid, int nth)
{
    (void)arg, (void)tid, (void)nth;
}

/* Thread 0 writes `lines` cache lines, thread 1 reads them, n times (the lines of the
 * border rows in a step: written by their owner in its drift, read by the other in its
 * forces); with lines = 0 it prices two barriers. */
#define RH_XLINES 128
static void sync_lines(void *arg, int tid, int nth)
{
    (void)nth;
    void **a = arg;
    rh_team *t = a[0];
    const long n = *(const long *)a[1];
    const int lines = *(const int *)a[3];
    double *buf = a[2], sum = 0.0;
    for (long i = 0; i < n; i++) {
        if (tid == 0)
            for (int l = 0; l < lines; l++)
                buf[8 * l] += 1.0;
        rh_team_barrier(t);
        if (tid == 1)
            for (int l = 0; l < lines; l++)
                sum += buf[8 * l];
        rh_team_barrier(t);
    }
    if (tid == 1) buf[8 * RH_XLINES] = sum; /* a line of its own: the reads are kept */
}

static int cmd_sync(const opts_t *o)
{
    const int nth = o->threads > 1 ? (int)o->threads : 2;
    rh_team *t;
    int rc = rh_team_new(&t, nth);
    if (rc < 0) return snprintf(why, sizeof why, "no team of %d threads", nth), fail(rc, "sync");
    long n = o->steps;
    double best_b = INFINITY, best_r = INFINITY, best_l = INFINITY;
    double *buf = aligned_alloc(64, 8 * (RH_XLINES + 1) * sizeof *buf);
    if (!buf) return rh_team_free(t), fail(RH_ENOMEM, "sync");
    memset(buf, 0, 8 * (RH_XLINES + 1) * sizeof *buf);
    for (int round = 0; round < 5; round++) {
        double per[2]; /* a round of the loop without lines (two barriers), with them */
        for (int with = 0; with < 2; with++) {
            int lines = with ? RH_XLINES : 0;
            void *arg[4] = {t, &n, buf, &lines};
            const double t0 = now(CLOCK_MONOTONIC);
            rh_team_run(t, sync_lines, arg);
            per[with] = (now(CLOCK_MONOTONIC) - t0) / (double)n;
        }
        const double t0 = now(CLOCK_MONOTONIC);
        for (long i = 0; i < n; i++)
            rh_team_run(t, sync_nothing, NULL);
        const double tr = (now(CLOCK_MONOTONIC) - t0) / (double)n;
        best_b = per[0] / 2 < best_b ? per[0] / 2 : best_b;
        best_l = per[1] < best_l ? per[1] : best_l;
        best_r = tr < best_r ? tr : best_r;
    }
    rh_team_free(t);
    free(buf);
    printf("threads=%d barrier_us=%.3f run_us=%.3f line_ns=%.1f rounds=5 each=%ld\n", nth,
           1e6 * best_b, 1e6 * best_r, 1e9 * (best_l - 2 * best_b) / RH_XLINES, n);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 2) return usage(), 1;
    opts_t o;
    rh_params p;
    if (parse_opts(argc - 2, argv + 2, &o, &p) < 0) return usage(), 1;
    if (strcmp(argv[1], "prepare") == 0) return cmd_prepare(&o, p);
    if (strcmp(argv[1], "speed") == 0) return cmd_speed(&o, p);
    if (strcmp(argv[1], "dt") == 0) return cmd_dt(&o, p);
    if (strcmp(argv[1], "stability") == 0) return cmd_stability(&o, p);
    if (strcmp(argv[1], "skin") == 0) return cmd_skin(&o, p);
    if (strcmp(argv[1], "sync") == 0) return cmd_sync(&o);
    usage();
    return 1;
}
