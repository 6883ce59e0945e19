/* Provisional: running means with naive errors; replaced by blocking (core/stats.h). */
#include "measure.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"

typedef struct {
    double n, s, s2;
} acc;

struct rh_meas {
    acc sxy, p, n1, rate, power, dd, dp, df, z, fs, dv2;
    double strain0;
    long samples;
};

static void acc_add(acc *a, double v)
{
    a->n += 1, a->s += v, a->s2 += v * v;
}

static rh_estimate acc_est(const acc *a)
{
    rh_estimate e = {NAN, NAN, 1, 0};
    if (a->n > 0) e.mean = a->s / a->n;
    if (a->n > 1) e.err = sqrt(fmax(a->s2 / a->n - e.mean * e.mean, 0) / (a->n - 1));
    return e;
}

int rh_meas_new(rh_meas **out, size_t series_cap)
{
    (void)series_cap;
    *out = calloc(1, sizeof **out);
    return *out ? 0 : RH_ENOMEM;
}

void rh_meas_free(rh_meas *m)
{
    free(m);
}

void rh_meas_reset(rh_meas *m, const rh_sim *s)
{
    memset(m, 0, sizeof *m);
    m->strain0 = rh_sim_obs(s)->strain;
}

void rh_meas_update(rh_meas *m, const rh_sim *s)
{
    const rh_obs *o = rh_sim_obs(s);
    acc_add(&m->sxy, o->sxy);
    acc_add(&m->p, o->p);
    acc_add(&m->n1, o->n1);
    acc_add(&m->rate, o->gdot);
    acc_add(&m->power, o->power);
    acc_add(&m->dd, o->diss_drag);
    acc_add(&m->dp, o->diss_dashpot);
    acc_add(&m->df, o->diss_fric);
    acc_add(&m->z, o->z);
    acc_add(&m->fs, o->frac_slide);
    acc_add(&m->dv2, o->dv2);
    m->samples++;
}

void rh_meas_stress(const rh_meas *m, const rh_sim *s, rh_stress_report *r)
{
    memset(r, 0, sizeof *r);
    r->sxy = acc_est(&m->sxy);
    r->p = acc_est(&m->p);
    r->n1 = acc_est(&m->n1);
    r->rate = acc_est(&m->rate);
    r->mu_eff.mean = r->sxy.mean / r->p.mean;
    r->eta = r->rate.mean != 0 ? r->sxy.mean / r->rate.mean : NAN;
    r->eta_err = r->rate.mean != 0 ? r->sxy.err / fabs(r->rate.mean) : NAN;
    r->samples = m->samples;
    r->strain_start = m->strain0;
    r->strain = rh_sim_obs(s)->strain - m->strain0;
}

void rh_meas_energy(const rh_meas *m, const rh_sim *s, rh_energy_report *r)
{
    const rh_obs *o = rh_sim_obs(s);
    memset(r, 0, sizeof *r);
    r->ekin = o->ekin, r->erot = o->erot, r->eel = o->eel, r->etot = o->etot;
    r->power = acc_est(&m->power);
    r->diss_drag = acc_est(&m->dd);
    r->diss_dashpot = acc_est(&m->dp);
    r->diss_fric = acc_est(&m->df);
    r->z = acc_est(&m->z);
    r->frac_slide = acc_est(&m->fs);
    r->dv2 = acc_est(&m->dv2);
    r->samples = m->samples;
}

size_t rh_meas_blob_size(const rh_meas *m)
{
    (void)m;
    return sizeof(uint32_t) + sizeof *m;
}

int rh_meas_blob_save(const rh_meas *m, void *buf, size_t len)
{
    if (len < rh_meas_blob_size(m)) return RH_EINVAL;
    uint32_t v = 1;
    memcpy(buf, &v, sizeof v);
    memcpy((char *)buf + sizeof v, m, sizeof *m);
    return 0;
}

int rh_meas_blob_load(rh_meas *m, const void *buf, size_t len)
{
    uint32_t v;
    if (len != rh_meas_blob_size(m)) return RH_EIO;
    memcpy(&v, buf, sizeof v);
    if (v != 1) return RH_EIO;
    memcpy(m, (const char *)buf + sizeof v, sizeof *m);
    return 0;
}
