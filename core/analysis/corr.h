/* Velocity correlation along the flow, C_v(x) = <v_y(x) v_y(0)>, and its correlation
 * lengths.
 *
 * x is the flow direction, y the gradient direction, the box is L x L with Lees-Edwards
 * images: the image of the box above is displaced by +off in x.  A pair (i, j) counts at
 * separation |dx| when its minimum-image |dy| < width, i.e. the two particles are at the
 * same height within a horizontal slab, so that C_v(x) probes v_y along a streamline.
 * Point 0 of the result is x = 0 exactly and holds the self term <v_y^2>, by which the
 * curve is normalised; points 1..nbins-1 are pair bins of width L/(2(nbins-1)). */
#ifndef RH_CORR_H
#define RH_CORR_H

#include <stdint.h>

#define RH_CORR_MAX_BINS 512

/* Mean and co-moments of per-sample values, Welford style (stable whatever the mean). */
typedef struct rh_corr_bin {
    uint64_t ns;          /* samples in which this bin held at least one pair */
    double npairs;        /* pairs summed over all samples */
    double sdx;           /* sum of |dx| over those pairs: the bin's mean abscissa */
    double ma;            /* mean over samples of a = (sum of v_i v_j over the bin's pairs)/pairs */
    double mb;            /* mean over the same samples of b = <v_y^2> of the sample */
    double caa, cbb, cab; /* sums of products of deviations from ma, mb */
} rh_corr_bin;

/* Plain data, no pointers (~33 kB): a checkpoint writes the scalars and nbins bins. */
typedef struct rh_corr {
    double L;     /* box side */
    double width; /* slab half-thickness: pairs need |dy| < width */
    double dx;    /* pair bin width, L/(2(nbins-1)) */
    int nbins;    /* output points, including x = 0 */
    uint64_t nsamples;
    double sum_v2;                     /* sum over samples of <v_y^2> */
    double sum_v4;                     /* sum over samples of <v_y^2>^2 */
    rh_corr_bin bin[RH_CORR_MAX_BINS]; /* bin[0]: the self term, a = b */
} rh_corr;

/* nbins in 2..RH_CORR_MAX_BINS, 0 < width <= L/2.  RH_EINVAL otherwise. */
int rh_corr_init(rh_corr *c, double L, int nbins, double width);
/* Forget the samples, keep L, nbins, width. */
void rh_corr_reset(rh_corr *c);
/* Adds one configuration: positions x (any real, wrapped here), y in [0, L) (values a
 * little outside are tolerated: separations are taken modulo one box in y), velocities vy,
 * n particles, current Lees-Edwards offset off.  Only particles in the same or adjacent
 * horizontal strips of height >= width are paired, O(n^2 width/L).  RH_EINVAL for
 * non-finite input (nothing is added), RH_ENOMEM. */
int rh_corr_sample(rh_corr *c, const double *x, const double *y, const double *vy, int n,
                   double off);
/* The normalised curve.  Arrays of c->nbins entries: x the mean |dx| of the pairs in a
 * bin (the bin centre when empty; 0 for point 0), C = <v v>/<v^2> (ratio of the sample
 * means, C[0] = 1), err its standard error from the spread between samples by the delta
 * method (samples taken as independent: space them beyond the velocity correlation time, or
 * read err as a lower bound).  err[i] < 0 marks a bin without data (C[i] = 0) or with a
 * single sample (no spread); err[0] = 0.  npairs may be NULL.  RH_ESTATE before any sample
 * or when all velocities were zero. */
int rh_corr_result(const rh_corr *c, double *x, double *C, double *err, double *npairs);

/* C(x) = A exp(-x/a) + B exp(-x/xi), a <= xi, fitted to the points with x >= xmin and
 * err > 0, plus the position of the minimum of C. */
typedef struct rh_xi_fit {
    int status;     /* 0, or what rh_corr_fit_xi returned */
    int npoints;    /* points used */
    int iterations; /* of the trust-region solver */
    double A, a, B, xi;
    double A_err, a_err, B_err, xi_err; /* from the covariance (J^T J)^-1, as given by err */
    double xi_err_scaled; /* xi_err * max(1, sqrt(chi2_dof)): use when err is a lower bound */
    double chi2, chi2_dof;
    int dof;
    /* Olsson-Teitel length: the global minimum of C over the same points, refined by the
     * parabola through it and its neighbours.  has_min = 0 when the minimum is the first or
     * last point (no interior minimum: x_min, C_min are then that point). */
    int has_min;
    double x_min, C_min;
} rh_xi_fit;

/* Returns 0; RH_EINVAL for bad arguments; RH_ERANGE with fewer than 6 usable points;
 * RH_EUNSTABLE when the solver does not converge or the two lengths cannot be told apart
 * (singular Jacobian).  On failure A..chi2_dof are 0 (never NaN); the minimum is filled
 * whenever at least one point is usable.  The start is deterministic: a grid over
 * (a, xi) with A, B solved linearly at each node, the best node refined in log parameters
 * so both lengths stay positive. */
int rh_corr_fit_xi(const double *x, const double *C, const double *err, int n, double xmin,
                   rh_xi_fit *out);

/* The minimum alone, as in rh_xi_fit (points with x >= xmin and err >= 0; err may be NULL).
 * Returns 0 with an interior minimum, RH_ERANGE when it is at an end or no point is usable. */
int rh_corr_minimum(const double *x, const double *C, const double *err, int n, double xmin,
                    double *x_min, double *C_min);

/* A length that exists wherever C decays, fit or no fit: the integral of the curve from
 * x = 0 (C = 1) up to its first zero, and that zero.  Points used: point 0 and those with
 * x >= xmin and err > 0, in order.  The curve is integrated by the trapezoid rule; at the
 * first point with C <= 0 the zero is interpolated linearly from the point before, and
 * the last piece is the triangle up to it.  Errors by propagating err to first order
 * (exact derivatives of the trapezoid sum and the interpolation), the points taken as
 * independent: like err itself, a lower bound when the samples or bins are correlated. */
typedef struct rh_xi_int {
    int npoints;               /* points used, point 0 included */
    int has_zero;              /* 1: C crosses zero inside the range; 0: the integral runs to the
                                * last point, a lower bound of the length */
    double x_zero, x_zero_err; /* the first zero (0 without one) */
    double xi_int, xi_int_err; /* integral length */
} rh_xi_int;

/* 0, or RH_ERANGE when no pair point is usable (out zeroed); RH_EINVAL for bad
 * arguments.  x[0] must be 0 and C[0] = 1, as rh_corr_result gives. */
int rh_corr_int_length(const double *x, const double *C, const double *err, int n, double xmin,
                       rh_xi_int *out);

#endif
