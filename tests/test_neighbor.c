/* Neighbour list of the core (cell list + half Verlet list with a skin, Lees-Edwards aware).
 *
 * 1. Rebuilding every step and rebuilding on the displacement criterion give the same
 *    trajectory to round-off: two copies of a frictional sheared sample, one with
 *    rh_sim_force_rebuild_every_step, compared by particle tag (positions, velocities,
 *    spin) and in the stress over a few thousand steps with hundreds of rebuilds (a small
 *    skin and a high rate make them frequent).  Springs that were not carried across a
 *    rebuild would show at once.
 * 2. No contact is ever missed: at every step of the criterion run every pair closer than
 *    its contact distance R_i + R_j (brute force over all pairs) is in the list, the
 *    guarantee the rebuild criterion gives for the list's cutoff R_i + R_j + skin per pair.
 * 3. Small boxes: lists built with 3 and 4 cells per side, with the all-pairs path (fewer
 *    than 3 cells) and in a larger box hold exactly the pairs within their cutoff
 *    R_i + R_j + skin found by an independent brute force over explicit images, for random
 * configurations at offsets 0, just below L and random; the all-pairs path and the cell path agree
 * on the same configuration; no pair twice, no self pair.
 * 4. A new skin on a live frictional sample (a forced rebuild with another cutoff) leaves the
 *    trajectory unchanged to round-off: the springs are carried across that rebuild too. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_rng.h>

#include "error.h"
#include "neighbor.h"
#include "state.h"
#include "test_sample.h"
#include "testutil.h"

static char why[256];

static rh_sim *make(long n, double phi, double mu, double gdot, double skin)
{
    rh_params p;
    rh_params_default(&p);
    p.n = n;
    p.phi = phi;
    p.mu = mu;
    p.skin = skin;
    rh_sim *s = ts_make_sheared(&p, gdot, 0, why, sizeof why);
    if (!s) printf("make: %s\n", why);
    return s;
}

/* ---- 1 + 2: trajectories and missed contacts ---- */

/* Every pair closer than its contact distance R_i + R_j is in the list (nclose counts the
 * pairs closer than 2 R_large, for scale).  mark is an n*n stamp matrix; returns the number
 * of missing pairs. */
static long missing_pairs(const rh_sim *s, uint32_t *mark, uint32_t stamp, long *noverlap,
                          long *nclose, double *closest_missing)
{
    const long n = s->n;
    const double rc = 2.0 * s->p.r_large;
    for (long i = 0; i < n; i++)
        for (long k = s->nl.start[i]; k < s->nl.start[i + 1]; k++) {
            long j = s->nl.nbr[k];
            mark[i * n + j] = mark[j * n + i] = stamp;
        }
    long miss = 0;
    for (long i = 0; i < n; i++)
        for (long j = i + 1; j < n; j++) {
            double dx = s->x[i] - s->x[j], dy = s->y[i] - s->y[j];
            rh_le_image(s, &dx, &dy);
            const double r2 = dx * dx + dy * dy, rs = s->rad[i] + s->rad[j];
            if (r2 < rc * rc) (*nclose)++;
            if (r2 < rs * rs) {
                (*noverlap)++;
                if (mark[i * n + j] != stamp) {
                    miss++;
                    if (sqrt(r2) < *closest_missing) *closest_missing = sqrt(r2);
                }
            }
        }
    return miss;
}

static double max_pos_diff(const rh_sim *a, const rh_sim *b, double *bx, double *by, double *dv)
{
    const long n = a->n;
    double *bvx = bx + n, *bvy = by + n, *bw = bx + 2 * n;
    for (long i = 0; i < n; i++) {
        bx[b->tag[i]] = b->x[i], by[b->tag[i]] = b->y[i];
        bvx[b->tag[i]] = b->vx[i], bvy[b->tag[i]] = b->vy[i], bw[b->tag[i]] = b->w[i];
    }
    double d = 0, v = 0;
    for (long i = 0; i < n; i++) {
        const long t = a->tag[i];
        double dx = a->x[i] - bx[t], dy = a->y[i] - by[t];
        rh_le_image(a, &dx, &dy);
        const double e = hypot(dx, dy);
        if (!(e <= d)) d = e;
        const double f = fabs(a->vx[i] - bvx[t]) + fabs(a->vy[i] - bvy[t]) + fabs(a->w[i] - bw[t]);
        if (!(f <= v)) v = f;
    }
    *dv = v;
    return d;
}

static void test_trajectories(double gdot, double skin, long nsteps)
{
    printf("rebuild every step vs. on the criterion: N=400 phi=0.80 mu=1 gdot=%g skin=%g\n", gdot,
           skin);
    const long n = 400;
    rh_sim *a = make(n, 0.80, 1.0, gdot, skin), *b = make(n, 0.80, 1.0, gdot, skin);
    if (!a || !b) {
        CHECK(0, "samples created");
        rh_sim_free(a), rh_sim_free(b);
        return;
    }
    int ra = rh_sim_prepare(a, why, sizeof why), rb = rh_sim_prepare(b, why, sizeof why);
    CHECK(ra == 0 && rb == 0, "both prepared (%s)", ra || rb ? why : "");
    rh_sim_force_rebuild_every_step(b, 1);
    uint32_t *mark = calloc((size_t)(n * n), sizeof *mark);
    double *bx = malloc(3 * (size_t)n * sizeof *bx), *by = malloc(2 * (size_t)n * sizeof *by);
    double worst_pos = 0, worst_v = 0, worst_s = 0, scale_s = 0;
    long miss = 0, noverlap = 0, nclose = 0, nslide = 0, nsteps_done = 0, bad = 0;
    double closest = INFINITY;
    const long b0 = rh_sim_rebuilds(a);
    for (long k = 1; k <= nsteps; k++) {
        ra = rh_sim_step(a);
        rb = rh_sim_step(b);
        if (ra || rb) {
            bad = 1;
            printf("  step %ld: %s | %s\n", k, rh_sim_trouble(a), rh_sim_trouble(b));
            break;
        }
        nsteps_done = k;
        miss += missing_pairs(a, mark, (uint32_t)k, &noverlap, &nclose, &closest);
        nslide += a->obs.nslide;
        const rh_obs *oa = rh_sim_obs(a), *ob = rh_sim_obs(b);
        const double sc = fmax(fabs(oa->p), 1e-12);
        const double ds = fmax(fabs(oa->sxy - ob->sxy), fabs(oa->p - ob->p)) / sc;
        if (!(ds <= worst_s)) worst_s = ds;
        if (fabs(oa->sxy) > scale_s) scale_s = fabs(oa->sxy);
        if (k % 100 == 0 || k == nsteps) {
            double dv, dp = max_pos_diff(a, b, bx, by, &dv);
            if (!(dp <= worst_pos)) worst_pos = dp;
            if (!(dv <= worst_v)) worst_v = dv;
        }
        if (k % 1000 == 0)
            printf("  step %5ld strain %.3f sxy %.4e p %.4e rebuilds %ld/%ld: |dr| %.2e "
                   "|dv| %.2e |dstress|/p %.2e\n",
                   k, a->strain, oa->sxy, oa->p, rh_sim_rebuilds(a) - b0, rh_sim_rebuilds(b),
                   worst_pos, worst_v, worst_s);
    }
    const long nreb = rh_sim_rebuilds(a) - b0;
    CHECK(!bad && nsteps_done == nsteps, "%ld steps, both runs stable", nsteps_done);
    CHECK(nreb >= 50 && nreb < nsteps / 3,
          "the criterion run rebuilt %ld times (a real test of the carry-over, not every step)",
          nreb);
    CHECK(nslide > nsteps, "sliding contacts all along (%.1f per step): the springs matter",
          (double)nslide / (double)nsteps_done);
    CHECK(worst_pos <= 1e-9 * a->L && worst_v <= 1e-9,
          "same trajectory: positions to %.2e (L=%.3g), velocities/spins to %.2e", worst_pos, a->L,
          worst_v);
    CHECK(worst_s <= 1e-9, "same stress and pressure to %.2e of p", worst_s);
    printf("  brute force at every step: %.1f overlapping pairs, %.1f closer than 2 R_large "
           "per step; missing %ld\n",
           (double)noverlap / (double)nsteps_done, (double)nclose / (double)nsteps_done, miss);
    CHECK(noverlap > 100 * nsteps_done, "many contacts checked (%ld)", noverlap);
    CHECK(miss == 0,
          "no overlapping pair missing from the list at any step (%ld missing, closest %.4g)", miss,
          closest);
    free(mark), free(bx), free(by);
    rh_sim_free(a), rh_sim_free(b);
}

/* ---- 3: small boxes ---- */

typedef struct {
    long a, b; /* tags, a < b */
} pair_t;

static int cmp_pair(const void *p, const void *q)
{
    const pair_t *x = p, *y = q;
    if (x->a != y->a) return x->a < y->a ? -1 : 1;
    return (x->b > y->b) - (x->b < y->b);
}

/* The core's list as sorted tag pairs; counts duplicates and self pairs. */
static long list_pairs(const rh_sim *s, pair_t *out, long *dup, long *self)
{
    long np = 0;
    for (long i = 0; i < s->n; i++)
        for (long k = s->nl.start[i]; k < s->nl.start[i + 1]; k++) {
            long j = s->nl.nbr[k];
            if (j == i) (*self)++;
            long ti = s->tag[i], tj = s->tag[j];
            out[np].a = ti < tj ? ti : tj, out[np].b = ti < tj ? tj : ti;
            np++;
        }
    qsort(out, (size_t)np, sizeof *out, cmp_pair);
    for (long k = 1; k < np; k++)
        if (out[k].a == out[k - 1].a && out[k].b == out[k - 1].b) (*dup)++;
    return np;
}

/* Shortest distance between i and any image of j (shifted by (k off + m L, k L)). */
static double image_dist(const rh_sim *s, long i, long j)
{
    double best = INFINITY;
    for (int k = -1; k <= 1; k++)
        for (int m = -2; m <= 2; m++) {
            double dx = s->x[i] - (s->x[j] + k * s->offset + m * s->L);
            double dy = s->y[i] - (s->y[j] + k * s->L);
            double d = hypot(dx, dy);
            if (d < best) best = d;
        }
    return best;
}

/* Compare the list with the brute force; pairs within 1e-12 of the cutoff may go either way.
 * Pairs closer than R_a + R_b + skin are compared: with the list's own skin the list must
 * hold exactly those, with a smaller one at least those. */
static long compare_pairs(const rh_sim *s, const pair_t *lp, long nlp, double skin, long *nref)
{
    const long n = s->n;
    long bad = 0;
    *nref = 0;
    /* every listed pair within cut must be a true pair, every true pair must be listed */
    char *inlist = calloc((size_t)(n * n), 1);
    for (long k = 0; k < nlp; k++)
        inlist[lp[k].a * n + lp[k].b] = 1;
    long *slot = malloc((size_t)n * sizeof *slot);
    for (long i = 0; i < n; i++)
        slot[s->tag[i]] = i;
    for (long a = 0; a < n; a++)
        for (long b = a + 1; b < n; b++) {
            double d = image_dist(s, slot[a], slot[b]);
            const double cut = s->rad[slot[a]] + s->rad[slot[b]] + skin;
            if (fabs(d - cut) < 1e-12) continue;
            int truth = d < cut;
            *nref += truth;
            int listed = inlist[a * n + b];
            if (skin >= s->p.skin) {
                if (listed != truth) bad++;
            } else if (truth && !listed) {
                bad++;
            }
        }
    free(inlist);
    free(slot);
    return bad;
}

static void random_config(gsl_rng *rng, long n, double L, double *x, double *y, double *r)
{
    for (long i = 0; i < n; i++) {
        x[i] = gsl_rng_uniform(rng) * L;
        y[i] = gsl_rng_uniform(rng) * L;
        r[i] = i % 2 ? 0.7 : 0.5;
    }
    /* a few on the edges of the box and of the cells */
    if (n > 6) {
        x[0] = 0.0, y[0] = 0.0;
        x[1] = nextafter(L, 0.0), y[1] = nextafter(L, 0.0);
        x[2] = L / 3, y[2] = L / 2;
        x[3] = nextafter(L / 4, 0.0), y[3] = 0.5 * L / 4;
        y[4] = nextafter(L, 0.0);
        y[5] = 1e-300;
    }
}

static void test_small_boxes(void)
{
    printf("lists in small boxes vs. brute force over explicit images\n");
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 12345);
    /* L, expected cells per side (0: the all-pairs path) with skin 0.3 (rlist 1.7) */
    const double Ls[] = {3.45, 4.9, 5.1, 6.5, 6.8, 8.4, 13.0};
    const int ncells[] = {0, 0, 3, 3, 4, 4, 7};
    for (int b = 0; b < 7; b++) {
        const double L = Ls[b];
        /* dense, overlaps allowed, phi up to about 0.85: a configuration phi's range allows
         * (rh_config_check refuses more than 0.95, as set-phi does) */
        const long n = (long)(0.85 * L * L / 1.16) + 1;
        rh_sim *s = make(n, 0.5, 1.0, 0.1, 0.3);
        if (!s) {
            CHECK(0, "sample created");
            continue;
        }
        double *x = malloc((size_t)n * sizeof *x), *y = malloc((size_t)n * sizeof *y);
        double *r = malloc((size_t)n * sizeof *r);
        pair_t *lp = malloc((size_t)(n * n) * sizeof *lp),
               *lp2 = malloc((size_t)(n * n) * sizeof *lp2);
        long bad = 0, bad_path = 0, npath = 0, dup = 0, self = 0, nref_tot = 0, cells_ok = 1,
             trials = 60;
        for (int t = 0; t < trials; t++) {
            random_config(rng, n, L, x, y, r);
            if (rh_sim_set_configuration(s, L, x, y, r, NULL, NULL, NULL, why, sizeof why) < 0) {
                printf("  set_configuration: %s\n", why);
                bad++;
                break;
            }
            double off = t == 0   ? 0.0
                         : t == 1 ? nextafter(L, 0.0)
                         : t == 2 ? 1e-13
                                  : gsl_rng_uniform(rng) * L;
            s->offset = off;
            s->p.skin = 0.3;
            rh_nlist_build(s);
            int nc = s->nl.brute ? 0 : s->nl.ncx;
            if (nc != ncells[b] || (!s->nl.brute && s->nl.ncy != nc)) cells_ok = 0;
            long nref;
            long np = list_pairs(s, lp, &dup, &self);
            bad += compare_pairs(s, lp, np, s->p.skin, &nref);
            nref_tot += nref;
            /* the same configuration through the all-pairs path: a cutoff so large that
             * fewer than 3 cells fit, then restricted to the original cutoff */
            if (!s->nl.brute) {
                s->p.skin = fmin(2.0, L / 2.0 - 2 * s->p.r_large - 1e-3);
                rh_nlist_build(s);
                if (s->nl.brute) {
                    long np2 = list_pairs(s, lp2, &dup, &self), nref2;
                    /* the big list holds every pair within the original cutoff ... */
                    bad_path += compare_pairs(s, lp2, np2, 0.3, &nref2);
                    if (nref2 != nref) bad_path++;
                    /* ... and the cell list is a part of it */
                    for (long k = 0; k < np; k++)
                        if (!bsearch(&lp[k], lp2, (size_t)np2, sizeof *lp2, cmp_pair)) bad_path++;
                    npath++;
                }
                s->p.skin = 0.3;
            }
        }
        printf("  L=%.3g N=%ld: %s, %.1f pairs within R_i + R_j + skin per configuration\n", L, n,
               ncells[b] ? "cells" : "all pairs", (double)nref_tot / (double)trials);
        CHECK(cells_ok, "L=%.3g: %d cells per side as expected", L, ncells[b]);
        CHECK(bad == 0, "L=%.3g: the list holds exactly the pairs within the cutoff (%ld wrong)", L,
              bad);
        CHECK(dup == 0 && self == 0, "L=%.3g: no pair twice (%ld), no self pair (%ld)", L, dup,
              self);
        if (ncells[b] && ncells[b] < 7)
            CHECK(npath == trials && bad_path == 0,
                  "L=%.3g: the all-pairs path finds the same pairs (%ld wrong in %ld)", L, bad_path,
                  npath);
        free(x), free(y), free(r), free(lp), free(lp2);
        rh_sim_free(s);
    }
    gsl_rng_free(rng);
}

/* A new skin forces a rebuild with another cutoff: the physics must not notice. */
static void test_skin_change(void)
{
    printf("changing the skin of a live frictional sample\n");
    const long n = 400;
    rh_sim *a = make(n, 0.80, 1.0, 0.02, 0.3), *b = make(n, 0.80, 1.0, 0.02, 0.3);
    if (!a || !b || rh_sim_prepare(a, why, sizeof why) < 0 ||
        rh_sim_prepare(b, why, sizeof why) < 0) {
        CHECK(0, "samples prepared (%s)", why);
        rh_sim_free(a), rh_sim_free(b);
        return;
    }
    double *bx = malloc(3 * (size_t)n * sizeof *bx), *by = malloc(2 * (size_t)n * sizeof *by);
    int bad = 0;
    double worst = 0, worst_v = 0, worst_s = 0;
    for (long k = 1; k <= 2500 && !bad; k++) {
        if (k == 1000) {
            int rc = rh_sim_set_param(b, "skin", "0.15", why, sizeof why);
            CHECK(rc == 0, "skin 0.3 -> 0.15 at step 1000 (%s)", rc ? why : "ok");
        }
        if (k == 1700) rh_sim_set_param(b, "skin", "0.6", why, sizeof why);
        bad = rh_sim_step(a) != 0 || rh_sim_step(b) != 0;
        if (k >= 1000) {
            double dv, dp = max_pos_diff(a, b, bx, by, &dv);
            worst = fmax(worst, dp), worst_v = fmax(worst_v, dv);
            worst_s = fmax(worst_s, fabs(a->obs.sxy - b->obs.sxy) / fabs(a->obs.p));
        }
    }
    CHECK(!bad, "2500 steps");
    CHECK(worst <= 1e-9 * a->L && worst_v <= 1e-9 && worst_s <= 1e-9,
          "after skin changes (0.15 at step 1000, 0.6 at 1700) the trajectory is the same: "
          "positions %.2e, velocities %.2e, stress %.2e",
          worst, worst_v, worst_s);
    free(bx), free(by);
    rh_sim_free(a), rh_sim_free(b);
}

static void test_trajectories_sheared(void)
{
    test_trajectories(0.05, 0.1, 4000);
}

static const tu_case cases[] = {
    TU_CASE(test_small_boxes), TU_CASE(test_trajectories_sheared), TU_CASE(test_skin_change), {0}};

int main(int argc, char **argv)
{
    return tu_main(argc, argv, cases);
}
