/* Statistics of a running sample since the last reset.
 *
 * Every scalar the reports need goes into a blocking accumulator (core/analysis/stats.h), so each
 * mean comes with an error that accounts for the correlation of successive steps, at O(1)
 * memory.  The shear stress, the pressure and the rate are also kept as bounded series for
 * distributions, the stress-strain plot and the steady-state test.  The energy budget is
 * integrated with the trapezoid rule over the per-step rates. */
#include "measure.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "stats.h"

enum { B_SXY, B_P, B_N1, B_RATE, B_POWER, B_DRAG, B_DASH, B_FRIC, B_Z, B_SLIDE, B_DV2, B_COUNT };

/* Fixed-size part: everything but the series buffers, saved as it is in checkpoints. */
typedef struct meas_fixed {
    rh_block b[B_COUNT];
    double strain0, time0, e0;
    double budget_int; /* integral of (power - dissipation) dt since the reset */
    double last_net;   /* net rate of the previous step, for the trapezoid */
    double last_time;
    long samples;
    long series_every;                      /* steps averaged into one series entry */
    long series_k;                          /* steps in the entry being built */
    double series_acc[RH_SERIES_COUNT + 1]; /* its sums (strain last) */
    int corr_on;
    long corr_every;
    rh_corr corr;
    /* Since blob version 4 (appended, so a version 3 blob is this struct's prefix): the
     * cross terms of sxy with p and with the rate, for the errors of mu_eff and eta. */
    rh_block_cross x_sxy_p, x_sxy_rate;
} meas_fixed;

/* Size of meas_fixed in blob version 3, before the cross terms. */
#define MEAS_FIXED_V3 offsetof(meas_fixed, x_sxy_p)

struct rh_meas {
    meas_fixed f;
    rh_series series[RH_SERIES_COUNT];
    size_t cap;
};

static const char *const series_names[RH_SERIES_COUNT] = {"sxy", "p", "rate"};

const char *rh_series_name(int id)
{
    return id >= 0 && id < RH_SERIES_COUNT ? series_names[id] : "?";
}

int rh_series_lookup(const char *name)
{
    for (int i = 0; i < RH_SERIES_COUNT; i++)
        if (strcmp(series_names[i], name) == 0) return i;
    return -1;
}

int rh_meas_new(rh_meas **out, size_t series_cap)
{
    rh_meas *m = calloc(1, sizeof *m);
    if (!m) return RH_ENOMEM;
    m->cap = series_cap ? series_cap : 1;
    for (int i = 0; i < RH_SERIES_COUNT; i++)
        if (rh_series_init(&m->series[i], m->cap) < 0) {
            rh_meas_free(m);
            return RH_ENOMEM;
        }
    for (int i = 0; i < B_COUNT; i++)
        rh_block_init(&m->f.b[i]);
    m->f.series_every = 1;
    *out = m;
    return 0;
}

void rh_meas_free(rh_meas *m)
{
    if (!m) return;
    for (int i = 0; i < RH_SERIES_COUNT; i++)
        rh_series_free(&m->series[i]);
    free(m);
}

void rh_meas_reset(rh_meas *m, const rh_sim *s)
{
    const rh_obs *o = rh_sim_obs(s);
    for (int i = 0; i < B_COUNT; i++)
        rh_block_reset(&m->f.b[i]);
    memset(&m->f.x_sxy_p, 0, sizeof m->f.x_sxy_p);
    memset(&m->f.x_sxy_rate, 0, sizeof m->f.x_sxy_rate);
    for (int i = 0; i < RH_SERIES_COUNT; i++)
        rh_series_clear(&m->series[i]);
    m->f.strain0 = o->strain;
    m->f.time0 = o->time;
    m->f.e0 = o->etot;
    m->f.budget_int = 0.0;
    m->f.last_net = o->power - o->diss_drag - o->diss_dashpot - o->diss_fric;
    m->f.last_time = o->time;
    m->f.samples = 0;
    m->f.series_k = 0;
    memset(m->f.series_acc, 0, sizeof m->f.series_acc);
    if (m->f.corr_on) rh_corr_reset(&m->f.corr);
}

void rh_meas_update(rh_meas *m, const rh_sim *s)
{
    const rh_obs *o = rh_sim_obs(s);
    double v[B_COUNT] = {o->sxy,   o->p,          o->n1,           o->gdot,
                         o->power, o->diss_drag,  o->diss_dashpot, o->diss_fric,
                         o->z,     o->frac_slide, o->dv2};
    if (isfinite(v[B_SXY]) && isfinite(v[B_P]) && isfinite(v[B_RATE])) {
        rh_block_cross_add(&m->f.x_sxy_p, &m->f.b[B_SXY], &m->f.b[B_P], v[B_SXY], v[B_P]);
        rh_block_cross_add(&m->f.x_sxy_rate, &m->f.b[B_SXY], &m->f.b[B_RATE], v[B_SXY], v[B_RATE]);
    }
    for (int i = 0; i < B_COUNT; i++)
        rh_block_add(&m->f.b[i], v[i]);
    double *acc = m->f.series_acc;
    acc[RH_SERIES_SXY] += o->sxy;
    acc[RH_SERIES_P] += o->p;
    acc[RH_SERIES_RATE] += o->gdot;
    acc[RH_SERIES_COUNT] += o->strain;
    if (++m->f.series_k >= m->f.series_every) {
        double k = (double)m->f.series_k;
        for (int i = 0; i < RH_SERIES_COUNT; i++)
            rh_series_push(&m->series[i], acc[RH_SERIES_COUNT] / k, acc[i] / k);
        m->f.series_k = 0;
        memset(m->f.series_acc, 0, sizeof m->f.series_acc);
    }
    double net = o->power - o->diss_drag - o->diss_dashpot - o->diss_fric;
    m->f.budget_int += 0.5 * (net + m->f.last_net) * (o->time - m->f.last_time);
    m->f.last_net = net;
    m->f.last_time = o->time;
    m->f.samples++;
    if (m->f.corr_on && o->step % m->f.corr_every == 0) {
        rh_view w;
        rh_sim_view(s, &w);
        rh_corr_sample(&m->f.corr, w.x, w.y, w.vy, (int)w.n, w.offset);
    }
}

static rh_estimate estimate(const rh_block *b)
{
    rh_block_res r;
    rh_estimate e = {NAN, NAN, 0, 0, 0};
    int rc = rh_block_result(b, &r);
    if (r.n == 0) return e;
    e.mean = r.mean;
    e.err = rc < 0 ? NAN : r.err;
    e.block = (long)r.block_size;
    e.reliable = rc == 0 && r.converged;
    e.tau = rc == 0 ? r.tau_int : 0;
    return e;
}

/* Ratio of two means with the error from their joint series (rh_block_ratio: sxy and p
 * move together, and treating them as independent overstated mu_eff's error 7-30 times).
 * Where the cross terms are missing (accumulation resumed from a blob of version 3) the
 * error is propagated as if independent, an overestimate, flagged unreliable. */
static rh_estimate ratio(const rh_block *x, const rh_block *y, const rh_block_cross *c,
                         rh_estimate a, rh_estimate b)
{
    rh_estimate e = {a.mean / b.mean, NAN, a.block > b.block ? a.block : b.block, 0, 0};
    rh_block_res r;
    int rc = rh_block_ratio(x, y, c, &r);
    if (rc == 0) {
        e.err = r.err;
        e.block = (long)r.block_size;
        e.reliable = r.converged;
        e.tau = r.tau_int;
    } else {
        e.err = fabs(e.mean) * sqrt(pow(a.err / a.mean, 2) + pow(b.err / b.mean, 2));
    }
    return e;
}

void rh_meas_stress(const rh_meas *m, const rh_sim *s, rh_stress_report *r)
{
    memset(r, 0, sizeof *r);
    r->sxy = estimate(&m->f.b[B_SXY]);
    r->p = estimate(&m->f.b[B_P]);
    r->n1 = estimate(&m->f.b[B_N1]);
    r->rate = estimate(&m->f.b[B_RATE]);
    r->mu_eff = ratio(&m->f.b[B_SXY], &m->f.b[B_P], &m->f.x_sxy_p, r->sxy, r->p);
    if (r->rate.mean != 0 && isfinite(r->rate.mean)) {
        rh_estimate eta = ratio(&m->f.b[B_SXY], &m->f.b[B_RATE], &m->f.x_sxy_rate, r->sxy, r->rate);
        /* a constant rate has zero error: the ratio's error is then sigma's alone */
        if (!(r->rate.err > 0)) eta.err = r->sxy.err / fabs(r->rate.mean);
        r->eta = eta.mean;
        r->eta_err = eta.err;
    } else {
        r->eta = r->eta_err = NAN;
    }
    r->samples = m->f.samples;
    r->strain_start = m->f.strain0;
    r->strain = rh_sim_obs(s)->strain - m->f.strain0;
    const rh_series *ss = &m->series[RH_SERIES_SXY];
    size_t n = rh_series_count(ss);
    rh_drift d;
    r->drift = r->drift_err = NAN;
    if (n >= 16 && rh_series_drift(ss, 0, n, &d) == 0) {
        r->steady = d.steady;
        r->drift = d.slope;
        r->drift_err = d.slope_err;
    }
}

void rh_meas_energy(const rh_meas *m, const rh_sim *s, rh_energy_report *r)
{
    const rh_obs *o = rh_sim_obs(s);
    rh_view w;
    rh_sim_view(s, &w);
    memset(r, 0, sizeof *r);
    r->ekin = o->ekin, r->erot = o->erot, r->eel = o->eel, r->etot = o->etot;
    r->power = estimate(&m->f.b[B_POWER]);
    r->diss_drag = estimate(&m->f.b[B_DRAG]);
    r->diss_dashpot = estimate(&m->f.b[B_DASH]);
    r->diss_fric = estimate(&m->f.b[B_FRIC]);
    r->z = estimate(&m->f.b[B_Z]);
    r->frac_slide = estimate(&m->f.b[B_SLIDE]);
    r->dv2 = estimate(&m->f.b[B_DV2]);
    rh_estimate rate = estimate(&m->f.b[B_RATE]);
    double g2 = rate.mean * rate.mean;
    r->eta_diss = g2 > 0 ? r->diss_drag.mean / (w.L * w.L * g2) : NAN;
    r->budget = (o->etot - m->f.e0) - m->f.budget_int;
    r->samples = m->f.samples;
}

size_t rh_meas_series_count(const rh_meas *m, int id)
{
    return id >= 0 && id < RH_SERIES_COUNT ? rh_series_count(&m->series[id]) : 0;
}

int rh_meas_series_every(rh_meas *m, long every)
{
    if (every < 1) return RH_ERANGE;
    m->f.series_every = every;
    m->f.series_k = 0;
    memset(m->f.series_acc, 0, sizeof m->f.series_acc);
    for (int i = 0; i < RH_SERIES_COUNT; i++)
        rh_series_clear(&m->series[i]);
    return 0;
}

long rh_meas_series_stride(const rh_meas *m)
{
    return m->f.series_every;
}

size_t rh_meas_series_capacity(const rh_meas *m)
{
    return m->cap;
}

int rh_meas_series_copy(const rh_meas *m, int id, size_t n, double *strain, double *value)
{
    if (id < 0 || id >= RH_SERIES_COUNT) return RH_EINVAL;
    size_t have = rh_series_count(&m->series[id]);
    if (n > have) return RH_ERANGE;
    return rh_series_copy(&m->series[id], have - n, n, strain, value);
}

int rh_meas_hist(const rh_meas *m, int id, size_t window, int nbins, int logbins, rh_hist_res *hist,
                 rh_bimodal *bimodal)
{
    if (id < 0 || id >= RH_SERIES_COUNT) return RH_EINVAL;
    size_t have = rh_series_count(&m->series[id]);
    size_t n = window == 0 || window > have ? have : window;
    if (n < 8) return RH_ESTATE;
    double *v = malloc(n * sizeof *v);
    if (!v) return RH_ENOMEM;
    int rc = rh_series_copy(&m->series[id], have - n, n, NULL, v);
    if (rc == 0) rc = rh_hist_compute(v, n, nbins, 0.0, 0.0, logbins, hist);
    if (rc == 0 && bimodal) {
        int brc = rh_bimodal_fit(v, n, logbins ? RH_BIMODAL_LOG : 0, bimodal);
        if (brc < 0 && brc != RH_ERANGE) rc = brc;
    }
    free(v);
    return rc;
}

int rh_meas_corr_enable(rh_meas *m, const rh_sim *s, long every, int nbins, double width)
{
    rh_view w;
    rh_sim_view(s, &w);
    if (every < 1) return RH_ERANGE;
    int rc = rh_corr_init(&m->f.corr, w.L, nbins, width);
    if (rc < 0) return rc;
    m->f.corr_on = 1;
    m->f.corr_every = every;
    return 0;
}

void rh_meas_corr_disable(rh_meas *m)
{
    m->f.corr_on = 0;
}

int rh_meas_corr_enabled(const rh_meas *m)
{
    return m->f.corr_on;
}

const rh_corr *rh_meas_corr(const rh_meas *m)
{
    return &m->f.corr;
}

long rh_meas_corr_every(const rh_meas *m)
{
    return m->f.corr_every;
}

/* ---- checkpoint blob: version, capacity, the fixed part, then each series oldest first */

/* 4: meas_fixed gained the cross terms at its end; version 3 blobs still load (the cross
 * terms then stay missing until the next reset, see ratio()). */
#define BLOB_VERSION 4u

size_t rh_meas_blob_size(const rh_meas *m)
{
    size_t b = 2 * sizeof(uint64_t) + sizeof m->f;
    for (int i = 0; i < RH_SERIES_COUNT; i++)
        b += sizeof(uint64_t) * 2 + 2 * sizeof(double) * rh_series_count(&m->series[i]);
    return b;
}

int rh_meas_blob_save(const rh_meas *m, void *buf, size_t len)
{
    if (len < rh_meas_blob_size(m)) return RH_EINVAL;
    char *p = buf;
    uint64_t hdr[2] = {BLOB_VERSION, m->cap};
    memcpy(p, hdr, sizeof hdr), p += sizeof hdr;
    memcpy(p, &m->f, sizeof m->f), p += sizeof m->f;
    for (int i = 0; i < RH_SERIES_COUNT; i++) {
        const rh_series *s = &m->series[i];
        uint64_t cnt[2] = {rh_series_count(s), s->total};
        memcpy(p, cnt, sizeof cnt), p += sizeof cnt;
        for (size_t k = 0; k < cnt[0]; k++) {
            double st, v;
            rh_series_get(s, k, &st, &v);
            memcpy(p, &st, sizeof st), p += sizeof st;
            memcpy(p, &v, sizeof v), p += sizeof v;
        }
    }
    return 0;
}

int rh_meas_blob_load(rh_meas *m, const void *buf, size_t len)
{
    const char *p = buf, *end = p + len;
    uint64_t hdr[2];
    if (len < sizeof hdr) return RH_EIO;
    memcpy(hdr, p, sizeof hdr), p += sizeof hdr;
    if ((hdr[0] != BLOB_VERSION && hdr[0] != 3u) || hdr[1] != m->cap) return RH_EIO;
    size_t fixed = hdr[0] == 3u ? MEAS_FIXED_V3 : sizeof m->f;
    if (len < sizeof hdr + fixed) return RH_EIO;
    const char *series_at = p + fixed;
    /* validate the whole blob before touching m */
    const char *q = series_at;
    for (int i = 0; i < RH_SERIES_COUNT; i++) {
        uint64_t cnt[2];
        if ((size_t)(end - q) < sizeof cnt) return RH_EIO;
        memcpy(cnt, q, sizeof cnt), q += sizeof cnt;
        if (cnt[0] > m->cap || cnt[0] > cnt[1] || (size_t)(end - q) < cnt[0] * 16) return RH_EIO;
        q += cnt[0] * 16;
    }
    if (q != end) return RH_EIO;
    memset(&m->f, 0, sizeof m->f);
    memcpy(&m->f, p, fixed);
    q = series_at;
    for (int i = 0; i < RH_SERIES_COUNT; i++) {
        rh_series *s = &m->series[i];
        uint64_t cnt[2];
        memcpy(cnt, q, sizeof cnt), q += sizeof cnt;
        rh_series_clear(s);
        for (uint64_t k = 0; k < cnt[0]; k++) {
            double st, v;
            memcpy(&st, q, sizeof st), q += sizeof st;
            memcpy(&v, q, sizeof v), q += sizeof v;
            rh_series_push(s, st, v);
        }
        s->total = cnt[1];
    }
    return 0;
}
