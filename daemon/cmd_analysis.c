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
            snprintf(c->why, sizeof c->why,
                     "'%.40s' is neither a series (sxy, p, rate) nor lin|log", a);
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
    rhd_kv_meas(o, "mean", b.mean);
    rhd_kv_meas(o, "sd", b.sd);
    rhd_kv_meas(o, "skew", b.skew);
    rhd_kv_meas(o, "kurt", b.kurt);
    rhd_kv_meas(o, "bc", b.bc);
    proto_kv_long(o, "bimodal", b.bimodal);
    rhd_kv_meas(o, "ashman_d", b.ashman_d);
    rhd_kv_meas(o, "valley", b.valley);
    proto_kv_long(o, "modes", b.modes);
    rhd_kv_meas(o, "dip_sig", b.dip_sig);
    rhd_kv_meas(o, "n_eff", b.n_eff);
    if (b.modes == 2) {
        proto_kv_double(o, "x_peak1", b.x_peak[0]);
        proto_kv_double(o, "x_dip", b.x_dip);
        proto_kv_double(o, "x_peak2", b.x_peak[1]);
    }
    for (int k = 0; k < 2; k++) {
        char key[16];
        snprintf(key, sizeof key, "mu%d", k + 1);
        rhd_kv_meas(o, key, b.mu[k]);
        snprintf(key, sizeof key, "sigma%d", k + 1);
        rhd_kv_meas(o, key, b.sigma[k]);
        snprintf(key, sizeof key, "w%d", k + 1);
        rhd_kv_meas(o, key, b.w[k]);
    }
    rc = rhd_ok_end(c);
    for (int k = 0; k < h.nbins && rc == 0; k++) {
        double row[6] = {h.edges[k], h.edges[k + 1], h.centres[k],
                         h.count[k], h.density[k],   h.err[k]};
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
    rh_xi_int q;
    int irc = rh_corr_int_length(x, C, err, nb, xmin, &q);
    proto_out *o = c->out;
    proto_table_begin(o, nb, "x,C,err,npairs");
    proto_kv_long(o, "samples", (long)cr->nsamples);
    proto_kv_double(o, "width", cr->width);
    /* What cannot be computed is left out and its flag says why; never nan. */
    proto_kv_long(o, "fit", frc == 0);
    if (frc == 0) {
        proto_kv_double(o, "xi", f.xi);
        proto_kv_double(o, "xi_err", f.xi_err_scaled);
        proto_kv_double(o, "a", f.a);
        proto_kv_double(o, "A", f.A);
        proto_kv_double(o, "B", f.B);
        proto_kv_double(o, "chi2_dof", f.chi2_dof);
    } else {
        proto_kv_str(o, "fit_why",
                     frc == RH_ERANGE      ? "too_few_points"
                     : frc == RH_EUNSTABLE ? "no_convergence"
                                           : "error");
    }
    proto_kv_long(o, "min", f.has_min);
    if (f.has_min) {
        proto_kv_double(o, "x_min", f.x_min);
        proto_kv_double(o, "C_min", f.C_min);
    }
    proto_kv_long(o, "zero", irc == 0 && q.has_zero);
    if (irc == 0 && q.has_zero) {
        proto_kv_double(o, "x_zero", q.x_zero);
        proto_kv_double(o, "x_zero_err", q.x_zero_err);
    }
    if (irc == 0) {
        proto_kv_double(o, "xi_int", q.xi_int);
        proto_kv_double(o, "xi_int_err", q.xi_int_err);
    }
    rc = rhd_ok_end(c);
    for (int k = 0; k < nb && rc == 0; k++) {
        double row[4] = {x[k], C[k], err[k], np[k]};
        rc = proto_table_row(o, row, 4);
    }
    free(x);
    return rc;
}
