/* The simulator's state, visible inside core/ only (the daemon sees the opaque rh_sim).
 *
 * Structure of arrays, indexed by the particle's current slot; slots are re-sorted by cell
 * at each neighbour-list rebuild, tag[] is the permanent identity.  Everything a restart
 * needs to continue bit for bit is listed under "persistent"; the rest is scratch that the
 * next step recomputes. */
#ifndef RH_STATE_H
#define RH_STATE_H

#include <stdint.h>

#include "lees_edwards.h"
#include "sim.h"

/* Half Verlet list in CSR form: the partners j of slot i are nbr[start[i] .. start[i+1]),
 * each pair once.  The tangential spring of a pair lives beside it in hx/hy (oriented as
 * the displacement of i relative to j); rebuilds carry it over by tag. */
typedef struct rh_nlist {
    long *start;     /* n + 1 offsets */
    int32_t *nbr;    /* partner slots */
    double *hx, *hy; /* tangential springs, NULL while mu == 0 */
    long npairs, cap;
    double rlist;        /* cutoff of the list: 2 R_max + skin */
    double strain_since; /* sum |dgamma| since the last build */
    double dmax2;        /* largest squared non-affine displacement since the build */
    long nbuild;
    /* cells (scratch) */
    int ncx, ncy;
    double cw;
    long *cell_start; /* ncx*ncy + 1 */
    int brute;        /* box too small for a 3x3 stencil: all pairs */
    /* history carry-over (scratch) */
    long *carry_start; /* n + 1 */
    long *carry_tag;
    double *carry_hx, *carry_hy;
    long carry_cap;
    /* derived at each build (scratch): the slot i that owns pair k, so that the force loop
     * runs over pairs in one flat loop; own_ok is 0 in a fresh sample and after a list came
     * from outside (a checkpoint), rh_nlist_owners() then derives it from start[] */
    int32_t *own;
    long own_cap;
    int own_ok;
    /* With several threads the step is cut into nparts fixed parts (slot ranges and the
     * pairs they own: rh_part_slot), the threads take consecutive runs of parts
     * (part_bnd[t] .. part_bnd[t+1]), and every part has a force buffer of its own (3 n
     * doubles: fx, fy, tq) for its partners outside its slots, added in part order: the
     * results depend on the parts only, never on which thread ran which,
     * so the runs can move between threads to balance them (cores of a VM differ in speed
     * from minute to minute).  nscr threads (1: none of this), for n = nscr_n. */
    int nscr, nparts;
    long nscr_n;
    double *tforce;
    struct rh_team *team; /* the threads (core/model/team.h) */
    int *part_bnd;        /* nscr + 1 */
    double *busy;         /* per thread, 8 doubles apart: seconds at work since the last look */
    long busy_steps;
    /* in which blocks of RH_BLOCK slots each part of the pairs has partners outside its
     * own slots (nparts rows of nblk flags), so that its buffer is zeroed and summed only
     * there; valid for the list of build blk_build (-1: to be found again) */
    unsigned char *blk;
    long nblk, blk_build;
} rh_nlist;
#define RH_BLOCK 64

/* First slot of part q of np (q = np: n): equal ranges, cut at whole cache lines (8
 * doubles) so that no line of a particle array is written by two threads.  Part q of the
 * pairs is the pairs its slots own, start[rh_part_slot(q)] .. start[rh_part_slot(q + 1)]:
 * a thread's forces then land on its own slots but for the partners across its borders. */
static inline long rh_part_slot(long n, int q, int np)
{
    return q >= np ? n : (n * q / np) & ~7L;
}

struct rh_sim {
    rh_params p;
    long n;
    int prepared;
    /* persistent */
    double L;
    double offset; /* Lees-Edwards image offset, kept in [0, L) */
    double gdot;
    long step;
    double time, time_c; /* Kahan-compensated sums */
    double strain, strain_c;
    double *x, *y, *vx, *vy, *w; /* positions, lab velocities, angular velocities */
    double *fx, *fy, *tq;        /* forces/torques of the last evaluation (needed by the kick) */
    double *ax, *ay;             /* non-affine displacement since the last list build */
    double *rad, *mass, *minv, *iinv;
    long *tag;
    rh_nlist nl;
    rh_prog prog;
    /* scratch */
    double *vex, *vey, *wex; /* velocities seen by velocity-dependent forces */
    double *pv[3];           /* owners of the predicted-velocity arrays */
    double *tmp;             /* permutation buffer */
    long *perm;
    rh_obs obs;
    char trouble[192];
    int rebuild_every;
    int nthreads;
    void *slab; /* holds x .. tmp (core/model/sim.c) */
    /* rh_sim_profile: each thread's phases on cache lines of its own */
    int prof_on;
    long prof_steps;
    int prof_threads;
    struct {
        _Alignas(64) double t[8];
    } prof[RH_PROF_THREADS];
};
_Static_assert(RH_NPHASE <= 8, "a thread's phases fill one cache line");

/* Lees-Edwards minimum image of r_i - r_j in the sample's box (lees_edwards.h); returns
 * the x-velocity shift of j's image relative to j itself (0 or -+gdot*L, to be added to
 * v_i - v_j). */
static inline double rh_le_image(const rh_sim *s, double *dx, double *dy)
{
    return rh_le_min_image(s->L, s->offset, s->gdot * s->L, dx, dy);
}

/* The internals of each part of the step are in its own header (contact.h, integrate.h,
 * neighbor.h, prepare.h): this one is the state they share. */

#endif
