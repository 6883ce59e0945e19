/* Time-series statistics: the error of a mean of correlated samples, and a bounded series
 * with a steady-state test.
 *
 * rh_block is Flyvbjerg-Petersen blocking in constant memory.  Level k holds the series of
 * block means over 2^k consecutive samples; a new sample enters level 0 and, every second
 * block of level k, the mean of the last two blocks enters level k+1, so one add touches two
 * levels on average.  Each level keeps what the automatic choice of the block size needs
 * (count, sum, sum of squares, lag-1 product sum), so the full series is never stored.
 *
 * The block size is chosen with Jonsson's test (Phys. Rev. E 98, 043304 (2018)): level j
 * passes when the lag-1 autocorrelations rho_k of the block means of all levels k >= j are
 * compatible with zero, i.e. M_j = sum_{k>=j} n_k rho_k^2 is below the 95% quantile of chi^2
 * with one degree of freedom per level; the error is then taken one level above the first
 * level that passes.  Blocking is right exactly when the block means are uncorrelated, and
 * this tests that property directly, with a known false-alarm rate, instead of eyeballing a
 * noisy plateau of error estimates.  A level passes as soon as its residual correlation is
 * undetectable with its n blocks, |rho| < ~2/sqrt(n), which can still bias the variance by
 * ~4/sqrt(n); the extra doubling halves that for a sqrt(2) larger error of the error.  The
 * result counts as converged only with RH_BLOCK_MIN_BLOCKS blocks at the level used.  On
 * AR(1) series this gives block size 2 for white noise (Lee's B^3 > 2N(...)^2 rule picks
 * ~(2N)^(1/3) there), errors ~5% low on average once converged, and "not converged" for
 * series shorter than a few hundred integrated correlation times (see docs).  The error
 * reported is the larger of that and a fit of the blocking curve of all levels (see
 * rh_block_res.err), which stays right for series of a few tens of correlation times. */
#ifndef RH_STATS_H
#define RH_STATS_H

#include <stddef.h>
#include <stdint.h>

#define RH_BLOCK_LEVELS 40
/* Blocks needed at the level used for the error to count as converged: the error of the
 * error is then below 13%, and the level below, where the test passed, had 64 blocks or
 * more, enough to see a residual correlation of ~0.25. */
#define RH_BLOCK_MIN_BLOCKS 32
/* Blocks at the level the error is taken from when not converged. */
#define RH_BLOCK_FALLBACK_BLOCKS 16

/* One blocking level.  Values are stored shifted by rh_block.shift (the first sample) so
 * that sums of squares do not cancel catastrophically when |mean| >> standard deviation. */
typedef struct rh_block_lvl {
    uint64_t n;    /* complete blocks of 2^k samples at this level */
    double sum;    /* sum of the (shifted) block means */
    double sumsq;  /* sum of their squares */
    double sumlag; /* sum of products of consecutive block means b_i b_{i+1} */
    double first;  /* first block mean (shifted) */
    double last;   /* latest block mean (shifted); while n is odd it is also the pending
                    * first half of the next block of level k+1 */
} rh_block_lvl;

/* Plain data, no pointers: a checkpoint writes count, shift and the RH_BLOCK_LEVELS levels'
 * six fields and reading them back resumes the accumulation exactly.  The top level does not
 * propagate further (2^39 samples is beyond any run). */
typedef struct rh_block {
    uint64_t count; /* samples added (== lev[0].n) */
    double shift;   /* first sample, subtracted from everything stored */
    rh_block_lvl lev[RH_BLOCK_LEVELS];
} rh_block;

typedef struct rh_block_res {
    uint64_t n;          /* samples */
    double mean;         /* mean of all samples */
    double var;          /* sample variance of single samples (n-1 normalisation) */
    double err_naive;    /* sqrt(var/n): right only for uncorrelated samples */
    double err;          /* standard error of the mean from blocking */
    double err_err;      /* statistical uncertainty of err: err/sqrt(2(nblocks-1)) */
    double tau_int;      /* integrated autocorrelation time in samples, (err/err_naive)^2/2;
                          * 1/2 for uncorrelated samples */
    int level;           /* blocking level used, block size 2^level */
    uint64_t block_size; /* samples per block */
    uint64_t nblocks;    /* blocks at that level */
    double err_blocking; /* the error at the level used, what err was before the fit */
    double tau_fit;      /* exponential correlation time (samples, at most n) fitted to
                          * the blocking curve; 0 when there were too few levels */
    int converged;       /* 1 when the level above the first one Jonsson's test accepts has
                          * at least RH_BLOCK_MIN_BLOCKS blocks.  0 means the series is too
                          * short for a trustworthy error: err is then taken at the largest
                          * level with at least RH_BLOCK_FALLBACK_BLOCKS blocks (level 0
                          * below 16 samples), which is short (blocks still correlated, and
                          * the mean subtracted from few of them eats variance).  In every
                          * case err is the larger of the blocking value (err_blocking) and
                          * a fit of the whole blocking curve with an exponential
                          * autocorrelation, which models both effects (see stats.c): on
                          * AR(1) series of 41..210 tau_int, chi2/dof 0.98..1.12 over 1000
                          * replicas, where blocking alone gave 1.2..1.9 (tests/test_stats.c). */
} rh_block_res;

/* The cross terms two blocking accumulators fed in lockstep need for the error of any linear
 * combination of their series (a ratio of means by the delta method): per level the sum of
 * products of the two block means and the two lag-1 cross products.  Plain data. */
typedef struct rh_block_xlvl {
    double sumxy; /* sum of x_i y_i over the block means of the level */
    double lagxy; /* sum of x_i y_{i+1} */
    double lagyx; /* sum of y_i x_{i+1} */
} rh_block_xlvl;

typedef struct rh_block_cross {
    uint64_t count; /* pairs added; the cross terms are usable only while this equals the
                     * count of both accumulators */
    rh_block_xlvl lev[RH_BLOCK_LEVELS];
} rh_block_cross;

void rh_block_init(rh_block *b);
void rh_block_reset(rh_block *b);
/* O(1) amortised.  Non-finite x is refused with RH_EINVAL and nothing is changed. */
int rh_block_add(rh_block *b, double x);
/* Mean and errors.  RH_ESTATE with fewer than 2 samples (out then holds the count, the mean
 * of what there is, zero errors, converged = 0). */
int rh_block_result(const rh_block *b, rh_block_res *out);
/* Adds the pair (xv, yv): call it just before rh_block_add(x, xv) and rh_block_add(y, yv),
 * with x and y always fed together.  Non-finite input: RH_EINVAL, nothing changed. */
int rh_block_cross_add(rh_block_cross *c, const rh_block *x, const rh_block *y, double xv,
                       double yv);
/* The accumulator of the series u_i = a x_i + b y_i, built exactly from x, y and their cross
 * terms, so that rh_block_result(out) gives u's mean and error with the correlations between
 * x and y (and in time) accounted for.  RH_ESTATE when the counts do not match (cross terms
 * started late, e.g. after loading an older checkpoint). */
int rh_block_combine(const rh_block *x, const rh_block *y, const rh_block_cross *c, double a,
                     double b, rh_block *out);
/* Ratio of the means of x and y with its error by the delta method on the joint series:
 * the error of the mean of (x_i - R y_i)/<y>.  RH_ESTATE as rh_block_combine, or with
 * fewer than 2 samples or <y> == 0; out->mean is then still the ratio where defined. */
int rh_block_ratio(const rh_block *x, const rh_block *y, const rh_block_cross *c,
                   rh_block_res *out);

/* Diagnostics of one level: standard error of the mean from its blocks, the error of that,
 * the lag-1 autocorrelation of its block means (0 when undefined).  Any out pointer may be
 * NULL.  RH_ERANGE when the level has fewer than 2 blocks or k is out of range. */
int rh_block_level_stats(const rh_block *b, int k, uint64_t *nblocks, double *err, double *err_err,
                         double *rho1);

/* The most recent samples of a scalar together with the strain at which each was taken:
 * what stress histograms and stress-strain plots are made of.  Owns its memory. */
typedef struct rh_series {
    double *strain;
    double *value;
    size_t cap;     /* capacity fixed at init */
    size_t head;    /* slot of the oldest sample held */
    size_t n;       /* samples held, <= cap */
    uint64_t total; /* samples ever pushed; total - n were overwritten */
} rh_series;

/* Steady-state test on a window of a series; see rh_series_drift. */
typedef struct rh_drift {
    int nblocks;      /* blocks the window was cut into (8, or 4 for short windows) */
    size_t nsamples;  /* samples in the window */
    double window;    /* strain covered: strain of last sample - strain of first */
    double mean;      /* mean of all samples in the window */
    double err_mean;  /* error of that mean from the scatter of the block means about the
                       * fitted line (independent blocks assumed) */
    double slope;     /* d value / d strain, least-squares line through the block means */
    double slope_err; /* its standard error from the residual scatter */
    double drift;     /* slope * window: change of the mean across the window */
    double drift_err; /* slope_err * window */
    double k;         /* threshold: Student t 97.5% quantile for nblocks-2 dof (2.447 for 8) */
    int steady;       /* |slope| <= k * slope_err */
} rh_drift;

int rh_series_init(rh_series *s, size_t capacity);
void rh_series_free(rh_series *s);
void rh_series_clear(rh_series *s);
/* Appends a sample, overwriting the oldest when full.  Non-finite input: RH_EINVAL. */
int rh_series_push(rh_series *s, double strain, double value);
size_t rh_series_count(const rh_series *s);
/* Sample i, 0 = oldest held, count-1 = newest.  Either out pointer may be NULL. */
int rh_series_get(const rh_series *s, size_t i, double *strain, double *value);
/* Copies samples first .. first+n-1 into contiguous arrays (either may be NULL). */
int rh_series_copy(const rh_series *s, size_t first, size_t n, double *strain, double *value);
/* Drift of samples first .. first+n-1: the window is cut into nblocks equal blocks (8 when
 * n >= 64, 4 when n >= 16, otherwise RH_ERANGE), a line is fitted to the block means against
 * their mean strain, and the window is steady when the slope is not significant at the 5%
 * level.  For equal blocks drift_err = err_mean * nblocks*sqrt(12/(nblocks^2-1)) ~ 3.5
 * err_mean, so the rule reads |drift| < 8.5 err_mean for 8 blocks: the fitted drift of a
 * stationary series scatters by 3.5 err_mean, and a tighter threshold would keep flagging
 * steady runs.  Blocks must be longer than the correlation time; if they are not, slow
 * fluctuations pass for drift and the test errs towards "not steady".  The strain must not
 * decrease along the window and must advance across it (else RH_EINVAL). */
int rh_series_drift(const rh_series *s, size_t first, size_t n, rh_drift *out);

#endif
