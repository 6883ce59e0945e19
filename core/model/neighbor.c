/* Neighbour search: cell list + half Verlet list with a skin, Lees-Edwards aware.
 *
 * Build: particles are counting-sorted by cell (row-major), so the force loop walks memory
 * in order; for each particle the 3 rows of cells around it are scanned (the rows across
 * the sheared boundary shifted by the image offset; cells are at least rlist = 2 R_max +
 * skin wide), and partners closer than R_i + R_j + skin are kept, each pair once (by the
 * lower slot, across the sheared boundary by the upper one: see the build): the
 * cutoff of each pair is its own contact distance plus the skin, which leaves out about a
 * fifth of the pairs a common cutoff rlist would keep (small-small pairs need 2 R_s + skin
 * only).  A pair left out was at r >= R_i + R_j + skin at the build; after a strain dgamma
 * (the affine flow changes separations by at most dgamma |r|) and displacements of at most
 * d_max relative to the flow it is still out of contact while
 *     (R_i + R_j + 2 d_max) / (1 - dgamma) < R_i + R_j + skin,
 * which holds for every pair when it holds for the largest contact distance 2 R_max:
 *     (2 R_max + 2 d_max) / (1 - dgamma) < rlist,
 * the rebuild criterion.
 *
 * Tangential springs belong to contacts, not to list slots: before the build the springs
 * of open pairs are gathered by particle tag, after it they are handed to the same pairs
 * again, so a rebuild never changes the trajectory beyond round-off. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "neighbor.h"
#include "state.h"
#include "team.h"

int rh_nlist_alloc(rh_sim *s)
{
    rh_nlist *nl = &s->nl;
    nl->start = calloc((size_t)s->n + 1, sizeof *nl->start);
    nl->carry_start = calloc((size_t)s->n + 2, sizeof *nl->carry_start);
    if (!nl->start || !nl->carry_start) return RH_ENOMEM;
    return 0;
}

void rh_nlist_free(rh_nlist *nl)
{
    free(nl->start);
    free(nl->nbr);
    free(nl->hx);
    free(nl->hy);
    free(nl->cell_start);
    free(nl->carry_start);
    free(nl->carry_tag);
    free(nl->carry_hx);
    free(nl->carry_hy);
    free(nl->own);
    free(nl->tforce);
    free(nl->blk);
    free(nl->part_bnd);
    free(nl->busy);
    rh_team_free(nl->team);
    memset(nl, 0, sizeof *nl);
}

int rh_nlist_history_enable(rh_sim *s, int on)
{
    rh_nlist *nl = &s->nl;
    if (!on) {
        free(nl->hx);
        free(nl->hy);
        nl->hx = nl->hy = NULL;
        return 0;
    }
    if (nl->hx) return 0;
    size_t cap = nl->cap ? (size_t)nl->cap : 1;
    nl->hx = calloc(cap, sizeof(double));
    nl->hy = calloc(cap, sizeof(double));
    return nl->hx && nl->hy ? 0 : RH_ENOMEM;
}

int rh_nlist_needs_build(const rh_sim *s)
{
    const rh_build_due b = rh_nlist_due_now(s);
    return rh_nlist_due(&b, s->nl.dmax2);
}

rh_build_due rh_nlist_due_now(const rh_sim *s)
{
    const rh_nlist *nl = &s->nl;
    return (rh_build_due){s->rebuild_every, nl->nbuild, nl->strain_since, nl->rlist, s->p.r_large};
}

int rh_nlist_due(const rh_build_due *b, double dmax2)
{
    if (b->every || b->nbuild == 0) return 1;
    double rc = 2.0 * b->r_large;
    double g = b->strain_since;
    if (g >= 0.5) return 1;
    return (rc + 2.0 * sqrt(dmax2)) >= b->rlist * (1.0 - g);
}

static int grow_owners(rh_nlist *nl, long cap)
{
    if (cap <= nl->own_cap) return 0;
    int32_t *own = realloc(nl->own, (size_t)cap * sizeof *own);
    if (!own) return RH_ENOMEM;
    nl->own = own;
    nl->own_cap = cap;
    return 0;
}

static int grow_pairs(rh_nlist *nl, long need)
{
    if (need <= nl->cap) return 0;
    long cap = nl->cap ? nl->cap : 1024;
    while (cap < need)
        cap *= 2;
    int32_t *nbr = realloc(nl->nbr, (size_t)cap * sizeof *nbr);
    if (!nbr) return RH_ENOMEM;
    nl->nbr = nbr;
    if (grow_owners(nl, cap) < 0) return RH_ENOMEM;
    if (nl->hx) {
        double *hx = realloc(nl->hx, (size_t)cap * sizeof *hx);
        if (!hx) return RH_ENOMEM;
        nl->hx = hx;
        double *hy = realloc(nl->hy, (size_t)cap * sizeof *hy);
        if (!hy) return RH_ENOMEM;
        nl->hy = hy;
    }
    nl->cap = cap;
    return 0;
}

/* Gather the springs of open contacts keyed by the smaller tag, oriented from the smaller
 * to the larger tag. */
static int carry_gather(rh_sim *s)
{
    rh_nlist *nl = &s->nl;
    long n = s->n, cnt = 0;
    memset(nl->carry_start, 0, ((size_t)n + 2) * sizeof(long));
    /* also when a rebuild is forced (nbuild = 0: set-phi, a new skin): the list is still the
     * last one built (start[] is all zeros before the first build), its springs are live */
    if (!nl->hx) return 0;
    for (long i = 0; i < n; i++)
        for (long k = nl->start[i]; k < nl->start[i + 1]; k++)
            if (nl->hx[k] != 0.0 || nl->hy[k] != 0.0) {
                long a = s->tag[i], b = s->tag[nl->nbr[k]];
                nl->carry_start[(a < b ? a : b) + 1]++;
                cnt++;
            }
    if (cnt > nl->carry_cap) {
        long cap = cnt * 2;
        long *t = realloc(nl->carry_tag, (size_t)cap * sizeof *t);
        if (!t) return RH_ENOMEM;
        nl->carry_tag = t;
        double *hx = realloc(nl->carry_hx, (size_t)cap * sizeof *hx);
        if (!hx) return RH_ENOMEM;
        nl->carry_hx = hx;
        double *hy = realloc(nl->carry_hy, (size_t)cap * sizeof *hy);
        if (!hy) return RH_ENOMEM;
        nl->carry_hy = hy;
        nl->carry_cap = cap;
    }
    for (long t = 0; t < n; t++)
        nl->carry_start[t + 1] += nl->carry_start[t];
    /* fill using carry_start[t] as a moving cursor, then shift back */
    for (long i = 0; i < n; i++)
        for (long k = nl->start[i]; k < nl->start[i + 1]; k++)
            if (nl->hx[k] != 0.0 || nl->hy[k] != 0.0) {
                long a = s->tag[i], b = s->tag[nl->nbr[k]];
                long lo = a < b ? a : b, hi = a < b ? b : a;
                double sg = a < b ? 1.0 : -1.0;
                long pos = nl->carry_start[lo]++;
                nl->carry_tag[pos] = hi;
                nl->carry_hx[pos] = sg * nl->hx[k];
                nl->carry_hy[pos] = sg * nl->hy[k];
            }
    for (long t = n; t > 0; t--)
        nl->carry_start[t] = nl->carry_start[t - 1];
    nl->carry_start[0] = 0;
    return 0;
}

static void carry_restore(rh_sim *s)
{
    rh_nlist *nl = &s->nl;
    if (!nl->hx) return;
    for (long i = 0; i < s->n; i++)
        for (long k = nl->start[i]; k < nl->start[i + 1]; k++) {
            long a = s->tag[i], b = s->tag[nl->nbr[k]];
            long lo = a < b ? a : b, hi = a < b ? b : a;
            double sg = a < b ? 1.0 : -1.0;
            nl->hx[k] = nl->hy[k] = 0.0;
            for (long c = nl->carry_start[lo]; c < nl->carry_start[lo + 1]; c++)
                if (nl->carry_tag[c] == hi) {
                    nl->hx[k] = sg * nl->carry_hx[c];
                    nl->hy[k] = sg * nl->carry_hy[c];
                    break;
                }
        }
}

static inline int cell_of(const rh_nlist *nl, double x, double y)
{
    int cx = (int)(x / nl->cw), cy = (int)(y / nl->cw);
    if (cx >= nl->ncx) cx = nl->ncx - 1;
    if (cy >= nl->ncy) cy = nl->ncy - 1;
    if (cx < 0) cx = 0;
    if (cy < 0) cy = 0;
    return cy * nl->ncx + cx;
}

static void permute_d(double *a, const long *perm, double *tmp, long n)
{
    if (!a) return;
    for (long i = 0; i < n; i++)
        tmp[i] = a[perm[i]];
    memcpy(a, tmp, (size_t)n * sizeof *a);
}

/* Counting sort of the slots by cell; perm[new] = old. */
static int sort_by_cell(rh_sim *s)
{
    rh_nlist *nl = &s->nl;
    long n = s->n, nc = (long)nl->ncx * nl->ncy;
    long *cs = nl->cell_start;
    memset(cs, 0, ((size_t)nc + 1) * sizeof *cs);
    for (long i = 0; i < n; i++)
        cs[cell_of(nl, s->x[i], s->y[i]) + 1]++;
    for (long c = 0; c < nc; c++)
        cs[c + 1] += cs[c];
    /* stable placement with cs as the cursor, shifted back afterwards */
    for (long i = 0; i < n; i++)
        s->perm[cs[cell_of(nl, s->x[i], s->y[i])]++] = i;
    for (long c = nc; c > 0; c--)
        cs[c] = cs[c - 1];
    cs[0] = 0;
    double *tmp = s->tmp;
    double *arrays[] = {s->x,  s->y,  s->vx,  s->vy,   s->w,    s->fx,
                        s->fy, s->tq, s->rad, s->mass, s->minv, s->iinv};
    for (size_t a = 0; a < sizeof arrays / sizeof *arrays; a++)
        permute_d(arrays[a], s->perm, tmp, n);
    if (s->vex != s->vx) { /* predicted velocities are separate arrays, not aliases */
        permute_d(s->vex, s->perm, tmp, n);
        permute_d(s->vey, s->perm, tmp, n);
        permute_d(s->wex, s->perm, tmp, n);
    }
    long *lt = (long *)(void *)tmp; /* sizeof(long) == sizeof(double) on our targets */
    _Static_assert(sizeof(long) == sizeof(double), "tag permutation reuses tmp");
    for (long i = 0; i < n; i++)
        lt[i] = s->tag[s->perm[i]];
    memcpy(s->tag, lt, (size_t)n * sizeof *s->tag);
    return 0;
}

static int setup_cells(rh_sim *s)
{
    rh_nlist *nl = &s->nl;
    nl->rlist = 2.0 * s->p.r_large + s->p.skin;
    int nc = (int)floor(s->L / nl->rlist);
    if (nc < 1) nc = 1;
    nl->brute = nc < 3;
    if (nl->brute) nc = 1;
    if (nc != nl->ncx || !nl->cell_start) {
        free(nl->cell_start);
        nl->cell_start = calloc((size_t)nc * (size_t)nc + 1, sizeof *nl->cell_start);
        if (!nl->cell_start) return RH_ENOMEM;
    }
    nl->ncx = nl->ncy = nc;
    nl->cw = s->L / nc;
    return 0;
}

/* Whether the carried-over springs hold one for the pair of tags a, b. */
static int carried(const rh_nlist *nl, long a, long b)
{
    const long lo = a < b ? a : b, hi = a < b ? b : a;
    for (long c = nl->carry_start[lo]; c < nl->carry_start[lo + 1]; c++)
        if (nl->carry_tag[c] == hi) return 1;
    return 0;
}

/* A pair belongs in the list when closer than R_i + R_j + skin, or, holding a spring, closer
 * than rlist (rl2 = rlist^2).  In a run the second never adds a pair (a spring belongs to a
 * contact of the last step); it keeps the springs of contacts that a relaxation without the
 * contact law (prepare, set-phi) drew apart for a while, as a common cutoff rlist did. */
static inline int try_pair(rh_sim *s, long i, long j, double skin, double rl2)
{
    double dx = s->x[i] - s->x[j], dy = s->y[i] - s->y[j];
    rh_le_image(s, &dx, &dy);
    const double cut = s->rad[i] + s->rad[j] + skin, d2 = dx * dx + dy * dy;
    if (d2 < cut * cut) return 1;
    return d2 < rl2 && s->nl.hx && carried(&s->nl, s->tag[i], s->tag[j]);
}

int rh_nlist_build(rh_sim *s)
{
    rh_nlist *nl = &s->nl;
    long n = s->n;
    int rc;
    if ((rc = setup_cells(s)) < 0) return rc;
    if ((rc = carry_gather(s)) < 0) return rc;
    if ((rc = sort_by_cell(s)) < 0) return rc;

    double cw = nl->cw, L = s->L, skin = s->p.skin, rl = nl->rlist, rl2 = rl * rl;
    int ncx = nl->ncx, ncy = nl->ncy;
    long np = 0;
    for (long i = 0; i < n; i++) {
        nl->start[i] = np;
        if (nl->brute) {
            for (long j = i + 1; j < n; j++)
                if (try_pair(s, i, j, skin, rl2)) {
                    if (np >= nl->cap && (rc = grow_pairs(nl, np + 1)) < 0) return rc;
                    nl->nbr[np++] = (int32_t)j;
                }
            continue;
        }
        int cy = (int)(s->y[i] / cw);
        if (cy >= ncy) cy = ncy - 1;
        for (int dyc = -1; dyc <= 1; dyc++) {
            int row = cy + dyc, across = 1;
            double xs = s->x[i];
            if (row >= ncy) { /* image above: x_j + offset near x_i */
                row -= ncy;
                xs = rh_le_cross_x(xs, 1, s->offset);
            } else if (row < 0) {
                row += ncy;
                xs = rh_le_cross_x(xs, -1, s->offset);
            } else {
                across = 0;
            }
            /* cw >= rl, so at most 3 columns (4 if rounding bites); never visit one twice */
            int c0 = (int)floor((xs - rl) / cw), c1 = (int)floor((xs + rl) / cw);
            int seen[4], nseen = 0;
            for (int c = c0; c <= c1 && c <= c0 + 3; c++) {
                int col = ((c % ncx) + ncx) % ncx, dup = 0;
                for (int q = 0; q < nseen; q++)
                    dup |= seen[q] == col;
                if (dup) continue;
                seen[nseen++] = col;
                long cell = (long)row * ncx + col;
                for (long j = nl->cell_start[cell]; j < nl->cell_start[cell + 1]; j++) {
                    /* each pair once: the lower slot owns it, except across the sheared
                     * boundary, where the upper one (in the top row) does: then the threads
                     * that take the bottom and the top of the slots each read the other's
                     * border row once, instead of the top one reading both borders */
                    if (across ? j >= i : j <= i) continue;
                    if (try_pair(s, i, j, skin, rl2)) {
                        if (np >= nl->cap && (rc = grow_pairs(nl, np + 1)) < 0) return rc;
                        nl->nbr[np++] = (int32_t)j;
                    }
                }
            }
        }
    }
    nl->start[n] = np;
    nl->npairs = np;
    (void)L;
    nl->own_ok = 0;
    nl->blk_build = -1;
    if ((rc = rh_nlist_owners(s)) < 0) return rc;
    if ((rc = rh_nlist_scratch(s, s->nthreads)) < 0) return rc;
    carry_restore(s);
    memset(s->ax, 0, (size_t)n * sizeof *s->ax);
    memset(s->ay, 0, (size_t)n * sizeof *s->ay);
    nl->dmax2 = 0.0;
    nl->strain_since = 0.0;
    nl->nbuild++;
    return 0;
}

int rh_nlist_owners(rh_sim *s)
{
    rh_nlist *nl = &s->nl;
    if (nl->own_ok) return 0;
    if (grow_owners(nl, nl->npairs > 0 ? nl->npairs : 1) < 0) return RH_ENOMEM;
    for (long i = 0; i < s->n; i++)
        for (long k = nl->start[i]; k < nl->start[i + 1]; k++)
            nl->own[k] = (int32_t)i;
    nl->own_ok = 1;
    nl->blk_build = -1;
    return 0;
}

/* Parts of a step with nthreads > 1 threads: enough to balance two cores of different
 * speed to an eighth (and fixed, so that 2 to 8 threads give the same results). */
static int parts_for(int nthreads)
{
    return nthreads > 8 ? nthreads : 8;
}

int rh_nlist_scratch(rh_sim *s, int nthreads)
{
    rh_nlist *nl = &s->nl;
    if (nthreads < 1) nthreads = 1;
    if (nl->nscr_n != s->n) { /* a new sample size: start again */
        free(nl->tforce);
        nl->tforce = NULL;
        nl->nscr = 1;
        nl->nscr_n = s->n;
    }
    if (nthreads == 1 || nthreads == nl->nscr) return 0;
    /* a team of another size: buffers for its parts, new threads */
    rh_team_free(nl->team);
    nl->team = NULL;
    nl->nscr = 1;
    const int np = parts_for(nthreads);
    double *t = realloc(nl->tforce, (size_t)np * 3 * (size_t)s->n * sizeof *t);
    if (!t) return RH_ENOMEM;
    nl->tforce = t;
    nl->nblk = (s->n + RH_BLOCK - 1) / RH_BLOCK;
    unsigned char *b = realloc(nl->blk, (size_t)np * (size_t)nl->nblk);
    if (!b) return RH_ENOMEM;
    nl->blk = b;
    nl->blk_build = -1;
    int *bnd = realloc(nl->part_bnd, (size_t)(nthreads + 1) * sizeof *bnd);
    if (!bnd) return RH_ENOMEM;
    nl->part_bnd = bnd;
    for (int k = 0; k <= nthreads; k++)
        bnd[k] = np * k / nthreads;
    double *busy = realloc(nl->busy, (size_t)nthreads * 8 * sizeof *busy);
    if (!busy) return RH_ENOMEM;
    nl->busy = busy;
    memset(busy, 0, (size_t)nthreads * 8 * sizeof *busy);
    nl->busy_steps = 0;
    if (rh_team_new(&nl->team, nthreads) < 0) return RH_ENOMEM;
    nl->nparts = np;
    nl->nscr = nthreads;
    return 0;
}
