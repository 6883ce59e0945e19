/* Statistics of a running sample since the last reset: what `get-stress`, `get-energy`,
 * `get-hist` and `get-corr` report.  The daemon calls rh_meas_update() after every step;
 * what nobody asked for is not computed (the velocity correlation only while enabled). */
#ifndef RH_MEASURE_H
#define RH_MEASURE_H

#include <stddef.h>

#include "corr.h"
#include "hist.h"
#include "sim.h"

typedef struct rh_meas rh_meas;

/* A mean with its block-averaging error. */
typedef struct rh_estimate {
    double mean, err;
    long block;   /* block size in samples the error was taken at */
    int reliable; /* the blocking test converged (core/analysis/stats.h); 0: the window is short and
                   * err comes from the fitted blocking curve, right on average but itself
                   * uncertain (by ~30% below ~100 tau) */
    double tau;   /* integrated correlation time in samples, (err/err_naive)^2/2 */
} rh_estimate;

typedef struct rh_stress_report {
    rh_estimate sxy, p, n1, rate, mu_eff;
    double eta, eta_err;     /* sigma / <gdot> (NaN at zero rate) */
    long samples;            /* steps averaged */
    double strain;           /* strain window covered */
    double strain_start;     /* strain at the reset */
    int steady;              /* the block means show no significant drift */
    double drift, drift_err; /* slope of sxy per unit strain over the window */
} rh_stress_report;

typedef struct rh_energy_report {
    double ekin, erot, eel, etot;                          /* instantaneous */
    rh_estimate power, diss_drag, diss_dashpot, diss_fric; /* rates */
    rh_estimate z, frac_slide, dv2;
    double eta_diss; /* viscosity from the drag dissipation alone: Gamma/(L^2 gdot^2) */
    double budget;   /* (E_now - E_reset) - integral(power - dissipation) dt */
    long samples;
} rh_energy_report;

int rh_meas_new(rh_meas **out, size_t series_cap);
void rh_meas_free(rh_meas *m);
/* Forget everything (reset-stats, or a change of the driving). */
void rh_meas_reset(rh_meas *m, const rh_sim *s);
/* Account the step the sample just made. */
void rh_meas_update(rh_meas *m, const rh_sim *s);
void rh_meas_stress(const rh_meas *m, const rh_sim *s, rh_stress_report *out);
void rh_meas_energy(const rh_meas *m, const rh_sim *s, rh_energy_report *out);

/* Series kept for distributions and stress-strain plots: the last `series_cap` entries,
 * each the mean over `every` consecutive steps (1 by default). */
enum rh_series_id { RH_SERIES_SXY = 0, RH_SERIES_P = 1, RH_SERIES_RATE = 2, RH_SERIES_COUNT };
const char *rh_series_name(int id);
int rh_series_lookup(const char *name); /* -1 if unknown */
size_t rh_meas_series_count(const rh_meas *m, int id);
/* Entries average `every` steps from now on (the series are cleared). */
int rh_meas_series_every(rh_meas *m, long every);
long rh_meas_series_stride(const rh_meas *m);
size_t rh_meas_series_capacity(const rh_meas *m);
/* Copy the newest `n` samples (n <= count) of a series, oldest first. */
int rh_meas_series_copy(const rh_meas *m, int id, size_t n, double *strain, double *value);
/* Distribution of the newest `window` samples (0: all held since the reset) of a series. */
int rh_meas_hist(const rh_meas *m, int id, size_t window, int nbins, int logbins, rh_hist_res *hist,
                 rh_bimodal *bimodal);

/* The velocity correlation is sampled only while enabled, every `every` steps. */
int rh_meas_corr_enable(rh_meas *m, const rh_sim *s, long every, int nbins, double width);
void rh_meas_corr_disable(rh_meas *m);
int rh_meas_corr_enabled(const rh_meas *m);
const rh_corr *rh_meas_corr(const rh_meas *m);
long rh_meas_corr_every(const rh_meas *m);

/* Checkpoint support: all accumulators as one opaque, versioned, endian-naive blob (a
 * checkpoint is read back on the machine kind that wrote it).  load refuses a blob of
 * another version or size with RH_EIO and leaves m untouched. */
size_t rh_meas_blob_size(const rh_meas *m);
int rh_meas_blob_save(const rh_meas *m, void *buf, size_t len);
int rh_meas_blob_load(rh_meas *m, const void *buf, size_t len);

#endif
