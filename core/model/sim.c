/* The sample's life cycle and the driving programme. */
#define _GNU_SOURCE /* sched_getaffinity, CPU_COUNT */
#include <math.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "contact.h"
#include "error.h"
#include "integrate.h"
#include "neighbor.h"
#include "prepare.h"
#include "state.h"

/* The per-particle arrays, in the order of their place in the slab. */
#define RH_NARRAYS 18
static void particle_arrays(rh_sim *s, double **d[RH_NARRAYS])
{
    double **a[RH_NARRAYS] = {&s->x,    &s->y,    &s->vx,  &s->vy,  &s->w,   &s->fx,
                              &s->fy,   &s->tq,   &s->ax,  &s->ay,  &s->rad, &s->mass,
                              &s->minv, &s->iinv, &s->vex, &s->vey, &s->wex, &s->tmp};
    memcpy(d, a, sizeof a);
}

static void free_arrays(rh_sim *s)
{
    double **d[RH_NARRAYS];
    particle_arrays(s, d);
    for (int i = 0; i < RH_NARRAYS; i++)
        *d[i] = NULL;
    free(s->slab);
    free(s->tag);
    free(s->perm);
    s->slab = NULL;
    s->tag = s->perm = NULL;
    rh_nlist_free(&s->nl);
}

/* The per-particle arrays live in one slab, each in pages of its own with a free page
 * after it, and each starting three cache lines further into its page than the one
 * before.  Why: with threads the first and the last slots of an array belong to different
 * threads, and a thread streaming to the end of one array drew the start of the next one
 * into its cache (the hardware prefetcher runs on within a page): the other thread's
 * first part then ran three times slower (docs/performance.md).  The stagger keeps slot i
 * of the 18 arrays out of one set of the L1 cache, where page-aligned arrays would all
 * fall. */
static size_t array_stride(long n)
{
    return ((size_t)n * sizeof(double) + 3 * 64 * RH_NARRAYS + 4095) / 4096 * 4096 + 4096;
}

static int alloc_arrays(rh_sim *s)
{
    size_t n = (size_t)s->n, stride = array_stride(s->n);
    void *slab = NULL;
    if (posix_memalign(&slab, 4096, stride * RH_NARRAYS) != 0) return RH_ENOMEM;
    memset(slab, 0, stride * RH_NARRAYS);
    s->slab = slab;
    double **d[RH_NARRAYS];
    particle_arrays(s, d);
    for (int i = 0; i < RH_NARRAYS; i++)
        *d[i] = (double *)((char *)slab + (size_t)i * stride + (size_t)i * 3 * 64);
    s->tag = calloc(n, sizeof *s->tag);
    s->perm = calloc(n, sizeof *s->perm);
    if (!s->tag || !s->perm) return RH_ENOMEM;
    if (rh_nlist_alloc(s) < 0) return RH_ENOMEM;
    return rh_nlist_history_enable(s, s->p.mu > 0);
}

int rh_sim_new(rh_sim **out, const rh_params *p, char *why, size_t whylen)
{
    int rc = rh_params_check(p, why, whylen);
    if (rc < 0) return rc;
    rh_sim *s = calloc(1, sizeof *s);
    if (!s) return RH_ENOMEM;
    s->p = *p;
    s->n = p->n;
    s->nthreads = 1;
    if ((rc = alloc_arrays(s)) < 0) {
        free_arrays(s);
        free(s);
        snprintf(why, whylen, "cannot allocate a sample of %ld disks", p->n);
        return rc;
    }
    /* the kernels read velocities through vex/vey/wex: the predicted arrays (owned by
     * pv[]), or the velocities themselves in LAMMPS's half-step mode */
    s->pv[0] = s->vex, s->pv[1] = s->vey, s->pv[2] = s->wex;
    if (p->veval == RH_VEVAL_HALF) s->vex = s->vx, s->vey = s->vy, s->wex = s->w;
    *out = s;
    return 0;
}

void rh_sim_free(rh_sim *s)
{
    if (!s) return;
    if (s->vex == s->vx) s->vex = s->pv[0], s->vey = s->pv[1], s->wex = s->pv[2];
    free_arrays(s);
    free(s);
}

int rh_sim_prepared(const rh_sim *s)
{
    return s->prepared;
}

const char *rh_sim_trouble(const rh_sim *s)
{
    return s->trouble;
}

int rh_sim_step(rh_sim *s)
{
    if (!s->prepared) return RH_ESTATE;
    return rh_integrate_step(s);
}

int rh_sim_set_rate(rh_sim *s, double gdot, char *why, size_t whylen)
{
    if (!isfinite(gdot) || fabs(gdot) > 10.0) {
        snprintf(why, whylen, "shear rate %.17g outside [-10, 10]", gdot);
        return RH_ERANGE;
    }
    /* the particles keep their velocities relative to the flow */
    if (s->prepared)
        for (long i = 0; i < s->n; i++)
            s->vx[i] += (gdot - s->gdot) * s->y[i];
    s->gdot = gdot;
    return 0;
}

int rh_sim_set_param(rh_sim *s, const char *key, const char *value, char *why, size_t whylen)
{
    if (strcmp(key, "preset") == 0) { /* its keys one by one, with the rules of each */
        rh_params np = s->p;
        int rc = rh_params_preset(&np, value, why, whylen);
        if (rc < 0 || (rc = rh_params_check(&np, why, whylen)) < 0) return rc;
        for (const char *const *k = rh_params_preset_keys(); *k; k++) {
            char val[64];
            rh_params_get(&np, rh_params_find(*k), val, sizeof val);
            if ((rc = rh_sim_set_param(s, *k, val, why, whylen)) < 0) return rc;
        }
        return 0;
    }
    if (strcmp(key, "phi") == 0) {
        double v;
        rh_params tmp = s->p;
        int rc = rh_params_set(&tmp, key, value, why, whylen);
        if (rc < 0) return rc;
        v = tmp.phi;
        return rh_sim_set_phi(s, v, why, whylen);
    }
    rh_params np = s->p;
    int rc = rh_params_set(&np, key, value, why, whylen);
    if (rc < 0) return rc;
    if ((rc = rh_params_check(&np, why, whylen)) < 0) return rc;
    const rh_param_desc *d = rh_params_find(key);
    if (d->scope == RH_PARAM_PREPARE) {
        if (np.n != s->n) {
            rh_sim *fresh;
            if ((rc = rh_sim_new(&fresh, &np, why, whylen)) < 0) return rc;
            fresh->gdot = s->gdot;
            fresh->nthreads = s->nthreads;
            /* swap the contents so the caller's handle stays valid */
            rh_sim t = *s;
            *s = *fresh;
            *fresh = t;
            rh_sim_free(fresh);
            return 0;
        }
        s->prepared = 0;
    }
    int had_history = s->p.mu > 0;
    int was_half = s->p.veval == RH_VEVAL_HALF;
    s->p = np;
    if ((np.mu > 0) != had_history && (rc = rh_nlist_history_enable(s, np.mu > 0)) < 0) return rc;
    if ((np.veval == RH_VEVAL_HALF) != was_half) {
        if (np.veval == RH_VEVAL_HALF) {
            s->vex = s->vx, s->vey = s->vy, s->wex = s->w;
        } else {
            s->vex = s->pv[0], s->vey = s->pv[1], s->wex = s->pv[2];
            memcpy(s->vex, s->vx, (size_t)s->n * sizeof(double));
            memcpy(s->vey, s->vy, (size_t)s->n * sizeof(double));
            memcpy(s->wex, s->w, (size_t)s->n * sizeof(double));
        }
    }
    if (strcmp(key, "skin") == 0) s->nl.nbuild = 0; /* force a rebuild with the new cutoff */
    return 0;
}

const rh_params *rh_sim_params(const rh_sim *s)
{
    return &s->p;
}

const rh_obs *rh_sim_obs(const rh_sim *s)
{
    return &s->obs;
}

void rh_sim_view(const rh_sim *s, rh_view *v)
{
    v->n = s->n;
    v->L = s->L;
    v->offset = s->offset;
    v->gdot = s->gdot;
    v->x = s->x, v->y = s->y, v->vx = s->vx, v->vy = s->vy, v->w = s->w, v->rad = s->rad;
    v->tag = s->tag;
}

size_t rh_sim_bytes(const rh_sim *s)
{
    size_t b = sizeof *s + array_stride(s->n) * RH_NARRAYS + (size_t)s->n * 2 * sizeof(long);
    b += (size_t)s->nl.cap * (sizeof(int32_t) + (s->nl.hx ? 2 * sizeof(double) : 0));
    b += ((size_t)s->n + 1) * 2 * sizeof(long);
    b += (size_t)s->nl.carry_cap * (sizeof(long) + 2 * sizeof(double));
    b += ((size_t)s->nl.ncx * s->nl.ncy + 1) * sizeof(long);
    return b;
}

long rh_sim_rebuilds(const rh_sim *s)
{
    return s->nl.nbuild;
}

void rh_sim_profile(rh_sim *s, int on)
{
    memset(s->prof, 0, sizeof s->prof);
    s->prof_steps = 0;
    s->prof_threads = 1;
    s->prof_on = on != 0;
}

void rh_sim_profile_get(const rh_sim *s, rh_profile *out)
{
    out->steps = s->prof_steps;
    out->threads = s->prof_threads;
    for (int t = 0; t < RH_PROF_THREADS; t++)
        for (int k = 0; k < RH_NPHASE; k++)
            out->t[t][k] = s->prof[t].t[k];
}

/* The processors this process may run on (its affinity mask; all online ones where the
 * mask cannot be read). */
static int processors(void)
{
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) return CPU_COUNT(&set);
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}

int rh_sim_set_threads(rh_sim *s, int nthreads)
{
    /* the team is core/model/team.c's (pthreads), with or without OpenMP */
    int np = processors();
    if (nthreads < 1) nthreads = 1;
    if (nthreads > np) nthreads = np;
    /* the force buffers of the extra threads; without memory fewer threads run */
    while (nthreads > 1 && rh_nlist_scratch(s, nthreads) < 0)
        nthreads--;
    s->nthreads = nthreads;
    return s->nthreads;
}

void rh_sim_force_rebuild_every_step(rh_sim *s, int on)
{
    s->rebuild_every = on;
}

/* ---- the driving programme ---- */

const char *rh_prog_name(int kind)
{
    static const char *const names[] = {"idle",   "run",         "ramp",
                                        "stress", "stress-ramp", "oscillate"};
    return kind >= RH_PROG_IDLE && kind <= RH_PROG_OSCILLATE ? names[kind] : "?";
}

static double prog_progress(const rh_sim *s)
{
    const rh_prog *g = &s->prog;
    double done;
    switch (g->until) {
    case RH_UNTIL_STEPS:
        done = (double)(s->step - g->start_step);
        break;
    case RH_UNTIL_STRAIN:
        done = fabs(s->strain - g->start_strain);
        break;
    case RH_UNTIL_TIME:
        done = s->time - g->start_time;
        break;
    default:
        return 0.0;
    }
    return g->amount > 0 ? done / g->amount : 1.0;
}

double rh_sim_prog_done(const rh_sim *s)
{
    if (s->prog.kind == RH_PROG_IDLE) return 1.0;
    double f = prog_progress(s);
    return f > 1.0 ? 1.0 : f;
}

const rh_prog *rh_sim_prog(const rh_sim *s)
{
    return &s->prog;
}

static int stress_ok(double v)
{
    return isfinite(v) && fabs(v) <= 1e6;
}

int rh_sim_prog_start(rh_sim *s, const rh_prog *prog, char *why, size_t whylen)
{
    if (!s->prepared) {
        snprintf(why, whylen, "no sample: run `prepare` first");
        return RH_ESTATE;
    }
    rh_prog g = *prog;
    if (g.kind == RH_PROG_OSCILLATE) {
        const rh_osc *o = &g.osc;
        if (!(o->period >= RH_OSC_MIN_STEPS && o->gamma0 > 0 && o->cycles >= 1 && o->skip >= 0 &&
              o->skip < o->cycles && o->gamma0 * o->omega <= 10.0)) {
            snprintf(why, whylen, "oscillation not set up, or its rate amplitude above 10");
            return RH_ERANGE;
        }
        g.until = RH_UNTIL_STEPS;
        g.amount = (double)o->cycles * (double)o->period;
        g.osc.done = 0;
    }
    if (g.kind < RH_PROG_IDLE || g.kind > RH_PROG_OSCILLATE || g.until < RH_UNTIL_STEPS ||
        g.until > RH_UNTIL_EVER ||
        (g.until != RH_UNTIL_EVER && !(g.amount > 0 && isfinite(g.amount)))) {
        snprintf(why, whylen, "the programme's length must be positive");
        return RH_ERANGE;
    }
    if (g.kind == RH_PROG_RAMP) {
        if (!isfinite(g.from) || !isfinite(g.to) || fabs(g.from) > 10 || fabs(g.to) > 10) {
            snprintf(why, whylen, "ramp rates must lie in [-10, 10]");
            return RH_ERANGE;
        }
        if (g.logramp && !(g.from > 0 && g.to > 0)) {
            snprintf(why, whylen, "a log ramp needs positive rates");
            return RH_ERANGE;
        }
    }
    if (g.kind == RH_PROG_STRESS || g.kind == RH_PROG_STRESS_RAMP) {
        int rc = rh_ctrl_check(&g.ctrl, why, whylen);
        if (rc < 0) return rc;
        double target = g.kind == RH_PROG_STRESS ? g.ctrl.target : g.from;
        if (!stress_ok(target) || (g.kind == RH_PROG_STRESS_RAMP && !stress_ok(g.to))) {
            snprintf(why, whylen, "target stresses must lie in [-1e6, 1e6]");
            return RH_ERANGE;
        }
        if (g.kind == RH_PROG_STRESS_RAMP && g.logramp && !(g.from * g.to > 0)) {
            snprintf(why, whylen, "a log ramp needs two stresses of one sign, neither zero");
            return RH_ERANGE;
        }
        rh_ctrl_start(&g.ctrl, target, s->gdot, g.ctrl.sigma_f);
    }
    if ((g.kind == RH_PROG_RAMP || g.kind == RH_PROG_STRESS_RAMP) && g.until == RH_UNTIL_EVER) {
        snprintf(why, whylen, "a ramp needs a length (strain=, time= or steps=)");
        return RH_EINVAL;
    }
    g.ctrl.shifted = s->gdot; /* the particles follow the flow at the current rate */
    g.start_step = s->step;
    g.start_strain = s->strain;
    g.start_time = s->time;
    s->prog = g;
    return 0;
}

void rh_sim_prog_stop(rh_sim *s)
{
    rh_osc keep = s->prog.osc; /* the last oscillation's moduli stay readable */
    memset(&s->prog, 0, sizeof s->prog);
    s->prog.osc = keep;
}

/* Relative change of the motor's rate the particles may lag behind before their velocities
 * are shifted onto the new flow (see docs/model.md): the velocity kink this leaves at the
 * Lees-Edwards boundary is below SHIFT_TOL gdot L. */
#define SHIFT_TOL 1e-3

/* Sets the rate of the next step.  The particles keep their velocities relative to the
 * flow (as on set-rate) when exact is set or the rate moved by more than SHIFT_TOL since
 * the last shift; below that the O(N) shift waits and the drag takes up the difference. */
static void drive_rate(rh_sim *s, double rate, int exact)
{
    rh_ctrl *c = &s->prog.ctrl;
    double d = rate - c->shifted;
    if (d != 0.0 && (exact || fabs(d) > SHIFT_TOL * fmax(fabs(rate), fabs(c->shifted)))) {
        double *restrict vx = s->vx;
        const double *restrict y = s->y;
        for (long i = 0; i < s->n; i++)
            vx[i] += d * y[i];
        c->shifted = rate;
    }
    s->gdot = rate;
}

static double ramp_value(const rh_prog *g, double f)
{
    if (f > 1.0) f = 1.0;
    return g->logramp ? g->from * pow(g->to / g->from, f) : g->from + (g->to - g->from) * f;
}

int rh_sim_prog_step(rh_sim *s)
{
    rh_prog *g = &s->prog;
    if (g->kind == RH_PROG_RAMP) {
        /* the particles keep their velocities relative to the flow, as on set-rate: a
         * fast ramp would otherwise leave them off the flow by up to dgdot L */
        double rate = ramp_value(g, prog_progress(s));
        char why[64];
        if (rate != s->gdot) rh_sim_set_rate(s, rate, why, sizeof why);
    } else if (g->kind == RH_PROG_STRESS || g->kind == RH_PROG_STRESS_RAMP) {
        if (g->kind == RH_PROG_STRESS_RAMP) g->ctrl.target = ramp_value(g, prog_progress(s));
        drive_rate(s, rh_ctrl_rate(&g->ctrl), 0);
    } else if (g->kind == RH_PROG_OSCILLATE) {
        drive_rate(s, rh_osc_rate(&g->osc, s->p.dt), 1);
    }
    int rc = rh_sim_step(s);
    if (rc < 0) return rc;
    if (g->kind == RH_PROG_STRESS || g->kind == RH_PROG_STRESS_RAMP)
        rh_ctrl_update(&g->ctrl, s->obs.sxy, s->p.dt);
    else if (g->kind == RH_PROG_OSCILLATE)
        rh_osc_update(&g->osc, s->obs.sxy);
    if (g->kind != RH_PROG_IDLE && g->until != RH_UNTIL_EVER) {
        /* steps are counted exactly; strain and time end on the first step reaching them */
        double f = prog_progress(s);
        if (f >= 1.0 - 1e-12) {
            char why[64];
            if (g->kind == RH_PROG_RAMP && s->gdot != g->to)
                rh_sim_set_rate(s, g->to, why, sizeof why);
            if (g->kind == RH_PROG_OSCILLATE) drive_rate(s, 0.0, 1);
            rh_sim_prog_stop(s);
            return 1;
        }
    }
    return 0;
}
