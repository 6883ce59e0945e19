/* Commands that analyse the recent history of the sample: the distribution of a series
 * with its bimodality, and the velocity correlation along the flow with its length. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "error.h"

/* get-hist [sxy|p|rate] [bins=K] [window=N] [lin|log] */
int rhd_cmd_get_hist(rhd_call *c)
{
    const proto_req *r = c->req;
    int series = RH_SERIES_SXY, logbins = 0;
    for (int i = 0; i < r->argc; i++) {
        const char *a = r->argv[i];
        if (strcmp(a, "log") == 0)
            logbins = 1;
        else if (strcmp(a, "lin") == 0)
            logbins = 0;
        else if (rh_series_lookup(a) >= 0)
            series = rh_series_lookup(a);
        else {
            snprintf(c->why, sizeof c->why, "'%.40s' is neither a series (sxy, p, rate) nor lin|log",
                     a);
            return RH_EINVAL;
        }
    }
    long bins = 40, window = 0;
    int found;
    int rc = rhd_key_count(c, "bins", 2, 10000, &bins, &found);
    if (rc < 0) return rc;
    rc = rhd_key_count(c, "window", 8, 1e12, &window, &found);
    if (rc < 0) return rc;
    size_t have = rh_meas_series_count(c->e->meas, series);
    if (have < 8) {
        snprintf(c->why, sizeof c->why,
                 "only %zu samples of %s since the last reset: run the sample first", have,
                 rh_series_name(series));
        return RH_ESTATE;
    }
    rh_hist_res h;
    rh_bimodal b;
    memset(&h, 0, sizeof h);
    memset(&b, 0, sizeof b);
    rc = rh_meas_hist(c->e->meas, series, (size_t)window, (int)bins, logbins, &h, &b);
    if (rc < 0) {
        snprintf(c->why, sizeof c->why, "no histogram of %s: %s", rh_series_name(series),
                 logbins ? "log bins need positive samples" : rh_err_msg(rc));
        rh_hist_free(&h);
        return rc == RH_ENOMEM ? RH_ENOMEM : RH_ESTATE;
    }
    proto_out *o = c->out;
    proto_table_begin(o, h.nbins, "lo,hi,centre,count,density,err");
    proto_kv_str(o, "series", rh_series_name(series));
    proto_kv_long(o, "every", rh_meas_series_stride(c->e->meas));
    proto_kv_long(o, "n", (long)h.n_finite);
    proto_kv_long(o, "log", logbins);
    proto_kv_long(o, "outside", (long)(h.n_below + h.n_above + h.n_nonpos));
    proto_kv_double(o, "mean", b.mean);
    proto_kv_double(o, "sd", b.sd);
    proto_kv_double(o, "skew", b.skew);
    proto_kv_double(o, "kurt", b.kurt);
    proto_kv_double(o, "bc", b.bc);
    proto_kv_long(o, "bimodal", b.bimodal);
    proto_kv_double(o, "ashman_d", b.ashman_d);
    proto_kv_double(o, "valley", b.valley);
    for (int k = 0; k < 2; k++) {
        char key[16];
        snprintf(key, sizeof key, "mu%d", k + 1);
        proto_kv_double(o, key, b.mu[k]);
        snprintf(key, sizeof key, "sigma%d", k + 1);
        proto_kv_double(o, key, b.sigma[k]);
        snprintf(key, sizeof key, "w%d", k + 1);
        proto_kv_double(o, key, b.w[k]);
    }
    rc = rhd_ok_end(c);
    for (int k = 0; k < h.nbins && rc == 0; k++) {
        double row[6] = {h.edges[k], h.edges[k + 1], h.centres[k],
                         h.count[k], h.density[k], h.err[k]};
        rc = proto_table_row(o, row, 6);
    }
    rh_hist_free(&h);
    return rc;
}

/* set-series every=K */
int rhd_cmd_set_series(rhd_call *c)
{
    long every = 1;
    int found;
    int rc = rhd_key_count(c, "every", 1, 1e12, &every, &found);
    if (rc < 0) return rc;
    if (!found) {
        snprintf(c->why, sizeof c->why, "set-series needs every=K");
        return RH_EINVAL;
    }
    rh_meas_series_every(c->e->meas, every);
    proto_ok_begin(c->out);
    proto_kv_long(c->out, "every", every);
    proto_kv_long(c->out, "capacity", (long)rh_meas_series_capacity(c->e->meas));
    return rhd_ok_end(c);
}

/* corr-start [every=K] [bins=B] [width=W] */
int rhd_cmd_corr_start(rhd_call *c)
{
    long every = 100, bins = 100;
    double width = 1.0;
    int found;
    int rc = rhd_key_count(c, "every", 1, 1e9, &every, &found);
    if (rc == 0) rc = rhd_key_count(c, "bins", 8, RH_CORR_MAX_BINS, &bins, &found);
    if (rc == 0) rc = rhd_key_positive(c, "width", 1e6, &width, &found);
    if (rc < 0) return rc;
    rh_view v;
    rh_sim_view(c->e->sim, &v);
    if (width > 0.5 * v.L) {
        snprintf(c->why, sizeof c->why, "width=%g exceeds half the box (%g)", width, 0.5 * v.L);
        return RH_ERANGE;
    }
    rc = rh_meas_corr_enable(c->e->meas, c->e->sim, every, (int)bins, width);
    if (rc < 0) {
        snprintf(c->why, sizeof c->why, "cannot sample the correlation: %s", rh_err_msg(rc));
        return rc;
    }
    proto_ok_begin(c->out);
    proto_kv_long(c->out, "every", every);
    proto_kv_long(c->out, "bins", bins);
    proto_kv_double(c->out, "width", width);
    return rhd_ok_end(c);
}

int rhd_cmd_corr_stop(rhd_call *c)
{
    int was = rh_meas_corr_enabled(c->e->meas);
    rh_meas_corr_disable(c->e->meas);
    proto_ok_begin(c->out);
    proto_kv_long(c->out, "was", was);
    return rhd_ok_end(c);
}

/* get-corr [xmin=X] */
int rhd_cmd_get_corr(rhd_call *c)
{
    rhd_engine *e = c->e;
    if (!rh_meas_corr_enabled(e->meas)) {
        snprintf(c->why, sizeof c->why, "the correlation is not sampled: `corr-start` first");
        return RH_ESTATE;
    }
    double xmin = 1.0;
    int found;
    int rc = rhd_key_double(c, "xmin", 0, 1e9, &xmin, &found);
    if (rc < 0) return rc;
    const rh_corr *cr = rh_meas_corr(e->meas);
    int nb = cr->nbins;
    double *x = calloc((size_t)nb * 4, sizeof *x);
    if (!x) return RH_ENOMEM;
    double *C = x + nb, *err = C + nb, *np = err + nb;
    rc = rh_corr_result(cr, x, C, err, np);
    if (rc < 0) {
        free(x);
        snprintf(c->why, sizeof c->why, "no correlation samples yet (one every %ld steps)",
                 rh_meas_corr_every(e->meas));
        return RH_ESTATE;
    }
    rh_xi_fit f;
    int frc = rh_corr_fit_xi(x, C, err, nb, xmin, &f);
    proto_out *o = c->out;
    proto_table_begin(o, nb, "x,C,err,npairs");
    proto_kv_long(o, "samples", (long)cr->nsamples);
    proto_kv_double(o, "width", cr->width);
    proto_kv_long(o, "fit", frc == 0);
    proto_kv_double(o, "xi", frc == 0 ? f.xi : NAN);
    proto_kv_double(o, "xi_err", frc == 0 ? f.xi_err_scaled : NAN);
    proto_kv_double(o, "a", frc == 0 ? f.a : NAN);
    proto_kv_double(o, "A", frc == 0 ? f.A : NAN);
    proto_kv_double(o, "B", frc == 0 ? f.B : NAN);
    proto_kv_double(o, "chi2_dof", frc == 0 ? f.chi2_dof : NAN);
    proto_kv_double(o, "x_min", f.has_min ? f.x_min : NAN);
    proto_kv_double(o, "C_min", f.has_min ? f.C_min : NAN);
    rc = rhd_ok_end(c);
    for (int k = 0; k < nb && rc == 0; k++) {
        double row[4] = {x[k], C[k], err[k], np[k]};
        rc = proto_table_row(o, row, 4);
    }
    free(x);
    return rc;
}
