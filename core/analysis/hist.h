/* Distributions of sampled values (stress, pressure, ...): normalised histograms, and the
 * question the paper asks of them, whether the distribution has one peak or two (coexisting
 * jammed and flowing states show as a double peak of the stress distribution). */
#ifndef RH_HIST_H
#define RH_HIST_H

#include <stddef.h>

/* A histogram as estimated density.  The arrays are owned: release with rh_hist_free. */
typedef struct rh_hist_res {
    int nbins;
    int logbins;     /* 1: edges equally spaced in log x */
    double lo, hi;   /* range binned, [lo, hi) */
    double *edges;   /* nbins+1 bin edges */
    double *centres; /* nbins: midpoints, geometric midpoints for log bins */
    double *count;   /* nbins: samples per bin */
    double *density; /* nbins: P(x) = count / (n_finite * width), per unit x even with log
                      * bins, so sum(density * width) is the fraction of finite samples
                      * inside [lo, hi) (1 with an automatic range) */
    double *err;     /* nbins: Poisson error of density, sqrt(count)/(n_finite * width); 0 for
                      * empty bins */
    size_t n;        /* samples given */
    size_t n_finite; /* finite samples: the normalisation */
    size_t n_below;  /* finite samples below lo (log bins: positive ones only) */
    size_t n_above;  /* finite samples at or above hi */
    size_t n_nonpos; /* log bins: finite samples <= 0, which cannot be binned */
} rh_hist_res;

/* Histogram of x[0..n-1] into nbins (1..1000000) bins on [lo, hi); lo >= hi takes the range
 * from the data (the smallest and largest finite value, or the smallest positive one for
 * log bins, the top edge nudged up so the maximum is counted).  Non-finite samples are
 * skipped.  Fills *out from scratch, whatever it held; on error it is left empty (arrays
 * NULL).  RH_EINVAL for bad arguments (log bins with lo <= 0 given explicitly), RH_ERANGE
 * when an automatic range finds no usable sample, RH_ENOMEM. */
int rh_hist_compute(const double *x, size_t n, int nbins, double lo, double hi, int logbins,
                    rh_hist_res *out);
void rh_hist_free(rh_hist_res *h);

/* Fit in ln x: stress distributions are broad and skewed, and a lognormal-like single peak
 * must not read as two Gaussians.  Samples <= 0 are then left out (counted in n_dropped). */
#define RH_BIMODAL_LOG 1

/* One peak or two.  In log mode every location/width below refers to ln x. */
typedef struct rh_bimodal {
    size_t n;         /* samples used */
    size_t n_dropped; /* non-finite samples, and samples <= 0 in log mode */
    int logspace;
    double mean, sd; /* single Gaussian (sd with n-1 normalisation) */
    double skew;     /* sample skewness g (gsl_stats_skew) */
    double kurt;     /* sample excess kurtosis k (gsl_stats_kurtosis) */
    double bc;       /* Sarle's coefficient (g^2+1)/(k + 3(n-1)^2/((n-2)(n-3))); 1/3 for
                      * a Gaussian, 5/9 for a uniform distribution, larger suggests two
                      * peaks, but a strongly skewed single peak can exceed 5/9 too */
    /* Two-Gaussian mixture by EM, components ordered so that mu[0] <= mu[1].  Errors from
     * the inverse of the empirical Fisher information (outer product of the scores). */
    double w[2], mu[2], sigma[2];
    double w_err[2], mu_err[2], sigma_err[2];
    int iterations;          /* EM iterations */
    int em_converged;        /* 1: the log-likelihood changed by < 1e-10 per sample */
    double loglik1, loglik2; /* maximised log-likelihoods of one and two Gaussians */
    double bic1, bic2;       /* -2 loglik + (2 or 5) ln n: the lower is preferred */
    double ashman_d;         /* |mu0-mu1| sqrt(2)/sqrt(sigma0^2+sigma1^2); > 2 separates cleanly */
    double valley;           /* 1 - p(dip)/p(lower peak) of the fitted mixture density, 0 when it
                              * has a single maximum */
    int modes;               /* local maxima of the fitted mixture density: 1 or 2 (0 when
                              * the mixture degenerated to one Gaussian) */
    double x_peak[2], x_dip; /* with modes == 2: the two maxima and the minimum between them,
                              * in the units of x (log mode: back from ln x); else 0 */
    double tau_int;          /* integrated correlation time, in the order given (a time
                              * series), of each sample's offset from the mean of its more
                              * likely component: the correlation within a state (blocking,
                              * core/analysis/stats.h; 0.5 for independent samples; 0 when the mixture
                              * degenerated) */
    double n_eff;            /* n / (2 tau_int): the independent samples they are worth (0
                              * when the mixture degenerated) */
    double dip_sig;          /* with modes == 2: how many Poisson standard deviations fewer
                              * samples lie within a quarter width of the dip than within the
                              * same distance of the emptier peak, the counts deflated by
                              * 2 tau_int (a short window of a correlated series is lumpy,
                              * while switching between the states is no reason to doubt a
                              * dip); else 0 */
    int bimodal;             /* ashman_d > 2, both weights > 0.05, bic2 < bic1, modes == 2
                              * and dip_sig > RH_BIMODAL_DIP_SIG */
} rh_bimodal;

/* Significance the data's dip must reach for a bimodal verdict. */
#define RH_BIMODAL_DIP_SIG 3.0

/* flags: 0 or RH_BIMODAL_LOG.  RH_ERANGE with fewer than 8 usable samples or zero variance
 * (out then holds the counts and zeros), RH_ENOMEM.  Costs O(n) plus O(min(n, 16384)) per
 * EM iteration (at most 500): above 16384 samples EM runs on the counts of a 16384-cell grid
 * over the sample's range, which changes the fitted variances by width^2/12 only.  Moments,
 * BC and the one-Gaussian likelihood always use the samples themselves. */
int rh_bimodal_fit(const double *x, size_t n, int flags, rh_bimodal *out);

#endif
