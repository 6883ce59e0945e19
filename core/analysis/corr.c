/* Velocity correlation along the flow direction and its fit; conventions in corr.h.
 *
 * Lees-Edwards minimum image of a pair, dy = yi - yj, dx = xi - xj: a partner more than
 * L/2 below is nearer through the upper image of the box, which sits at +L in y and +off in
 * x, so dy -= L and dx -= off (and the mirror case); then dx is wrapped into [-L/2, L/2].
 *
 * Pairing: particles are counting-sorted into nstrips horizontal strips of height
 * L/nstrips >= width, so a partner with |dy| < width lies in the same strip or a
 * neighbouring one.  Each unordered pair of strips (s, s+1 mod nstrips) is visited once,
 * which needs nstrips >= 3; below that every pair is visited. */
#include "corr.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_linalg.h>
#include <gsl/gsl_multifit_nlinear.h>

#include "error.h"
#include "lees_edwards.h"

int rh_corr_init(rh_corr *c, double L, int nbins, double width)
{
    memset(c, 0, sizeof *c);
    if (!(L > 0) || !isfinite(L) || nbins < 2 || nbins > RH_CORR_MAX_BINS || !(width > 0) ||
        !(width <= 0.5 * L))
        return RH_EINVAL;
    c->L = L;
    c->width = width;
    c->nbins = nbins;
    c->dx = 0.5 * L / (nbins - 1);
    return 0;
}

void rh_corr_reset(rh_corr *c)
{
    double L = c->L, width = c->width, dx = c->dx;
    int nbins = c->nbins;
    memset(c, 0, sizeof *c);
    c->L = L;
    c->width = width;
    c->dx = dx;
    c->nbins = nbins;
}

/* Per-sample pair sums, one entry per bin. */
typedef struct pair_acc {
    double s[RH_CORR_MAX_BINS];  /* sum of v_i v_j */
    double np[RH_CORR_MAX_BINS]; /* pairs */
    double sdx[RH_CORR_MAX_BINS];
} pair_acc;

static inline void add_pair(const rh_corr *c, pair_acc *acc, double xi, double yi, double vi,
                            double xj, double yj, double vj, double off)
{
    double L = c->L;
    double dy = yi - yj, dx = xi - xj;
    rh_le_min_image_any(L, off, 0.0, &dx, &dy); /* x unwrapped, any offset; no velocity */
    if (!(fabs(dy) < c->width)) return;
    dx = fabs(dx);
    int b = 1 + (int)(dx / c->dx);
    if (b > c->nbins - 1) b = c->nbins - 1;
    acc->s[b] += vi * vj;
    acc->np[b] += 1;
    acc->sdx[b] += dx;
}

static void welford(rh_corr_bin *bn, double a, double b)
{
    bn->ns++;
    double k = (double)bn->ns;
    double da = a - bn->ma, db = b - bn->mb;
    bn->ma += da / k;
    bn->mb += db / k;
    bn->caa += da * (a - bn->ma);
    bn->cbb += db * (b - bn->mb);
    bn->cab += da * (b - bn->mb);
}

int rh_corr_sample(rh_corr *c, const double *x, const double *y, const double *vy, int n,
                   double off)
{
    if (c->nbins < 2 || n < 1 || !x || !y || !vy || !isfinite(off)) return RH_EINVAL;
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i]) || !isfinite(y[i]) || !isfinite(vy[i])) return RH_EINVAL;

    double L = c->L;
    int nstrips = (int)fmin(floor(L / c->width), (double)n);
    if (nstrips < 1) nstrips = 1;
    pair_acc *acc = calloc(1, sizeof *acc);
    int *mem = malloc(((size_t)2 * (size_t)n + 2 * (size_t)nstrips + 1) * sizeof(int));
    if (!acc || !mem) {
        free(acc);
        free(mem);
        return RH_ENOMEM;
    }
    int *strip = mem, *order = mem + n, *start = mem + 2 * n, *fill = start + nstrips + 1;

    double v2 = 0;
    for (int i = 0; i < n; i++)
        v2 += vy[i] * vy[i];
    v2 /= n;

    if (nstrips < 3) {
        for (int i = 0; i < n; i++)
            for (int j = i + 1; j < n; j++)
                add_pair(c, acc, x[i], y[i], vy[i], x[j], y[j], vy[j], off);
    } else {
        double h = L / nstrips;
        for (int s = 0; s <= nstrips; s++)
            start[s] = 0;
        for (int i = 0; i < n; i++) {
            double yw = y[i] - L * floor(y[i] / L);
            int s = (int)(yw / h);
            if (s >= nstrips) /* yw == L after rounding */
                s = nstrips - 1;
            if (s < 0) s = 0;
            strip[i] = s;
            start[s + 1]++;
        }
        for (int s = 0; s < nstrips; s++)
            start[s + 1] += start[s];
        memcpy(fill, start, (size_t)nstrips * sizeof(int));
        for (int i = 0; i < n; i++)
            order[fill[strip[i]]++] = i;

        for (int s = 0; s < nstrips; s++) {
            int t = s + 1 == nstrips ? 0 : s + 1;
            for (int p = start[s]; p < start[s + 1]; p++) {
                int i = order[p];
                for (int q = p + 1; q < start[s + 1]; q++) {
                    int j = order[q];
                    add_pair(c, acc, x[i], y[i], vy[i], x[j], y[j], vy[j], off);
                }
                for (int q = start[t]; q < start[t + 1]; q++) {
                    int j = order[q];
                    add_pair(c, acc, x[i], y[i], vy[i], x[j], y[j], vy[j], off);
                }
            }
        }
    }

    c->nsamples++;
    c->sum_v2 += v2;
    c->sum_v4 += v2 * v2;
    rh_corr_bin *b0 = &c->bin[0];
    welford(b0, v2, v2);
    b0->npairs += n;
    for (int b = 1; b < c->nbins; b++) {
        if (acc->np[b] == 0) continue;
        rh_corr_bin *bn = &c->bin[b];
        welford(bn, acc->s[b] / acc->np[b], v2);
        bn->npairs += acc->np[b];
        bn->sdx += acc->sdx[b];
    }
    free(acc);
    free(mem);
    return 0;
}

int rh_corr_result(const rh_corr *c, double *x, double *C, double *err, double *npairs)
{
    int nb = c->nbins;
    for (int b = 0; b < nb; b++) {
        x[b] = b == 0 ? 0 : (b - 0.5) * c->dx;
        C[b] = 0;
        err[b] = -1;
        if (npairs) npairs[b] = c->bin[b].npairs;
    }
    if (c->nsamples == 0 || !(c->sum_v2 > 0)) return RH_ESTATE;
    C[0] = 1;
    err[0] = 0;
    for (int b = 1; b < nb; b++) {
        const rh_corr_bin *bn = &c->bin[b];
        if (bn->ns == 0) continue;
        x[b] = bn->sdx / bn->npairs;
        if (!(bn->mb > 0)) continue;
        double R = bn->ma / bn->mb;
        C[b] = R;
        if (bn->ns < 2) continue;
        double k = (double)bn->ns;
        /* var(mean a - R mean b) / mean b^2, from the sample (co)variances */
        double v = (bn->caa - 2 * R * bn->cab + R * R * bn->cbb) / (k - 1);
        if (v < 0) v = 0;
        err[b] = sqrt(v / k) / bn->mb;
    }
    return 0;
}

/* ---- minimum ------------------------------------------------------------------------ */

int rh_corr_minimum(const double *x, const double *C, const double *err, int n, double xmin,
                    double *x_min, double *C_min)
{
    int imin = -1, ifirst = -1, ilast = -1;
    for (int i = 0; i < n; i++) {
        if (!(x[i] >= xmin) || !isfinite(C[i]) || (err && !(err[i] >= 0))) continue;
        if (ifirst < 0) ifirst = i;
        ilast = i;
        if (imin < 0 || C[i] < C[imin]) imin = i;
    }
    *x_min = 0;
    *C_min = 0;
    if (imin < 0) return RH_ERANGE;
    *x_min = x[imin];
    *C_min = C[imin];
    if (imin == ifirst || imin == ilast) return RH_ERANGE;
    /* nearest usable neighbours */
    int il = imin - 1, ir = imin + 1;
    while (!(x[il] >= xmin) || !isfinite(C[il]) || (err && !(err[il] >= 0)))
        il--;
    while (!(x[ir] >= xmin) || !isfinite(C[ir]) || (err && !(err[ir] >= 0)))
        ir++;
    double x0 = x[il], x1 = x[imin], x2 = x[ir], y0 = C[il], y1 = C[imin], y2 = C[ir];
    double p = (x1 - x0) * (y1 - y2), q = (x1 - x2) * (y1 - y0);
    double den = p - q;
    if (den != 0) {
        double xv = x1 - 0.5 * ((x1 - x0) * p - (x1 - x2) * q) / den;
        if (xv < x0) xv = x0;
        if (xv > x2) xv = x2;
        /* Lagrange form of the same parabola at xv */
        double yv = y0 * (xv - x1) * (xv - x2) / ((x0 - x1) * (x0 - x2)) +
                    y1 * (xv - x0) * (xv - x2) / ((x1 - x0) * (x1 - x2)) +
                    y2 * (xv - x0) * (xv - x1) / ((x2 - x0) * (x2 - x1));
        *x_min = xv;
        *C_min = yv;
    }
    return 0;
}

/* ---- integral length ------------------------------------------------------------ */

int rh_corr_int_length(const double *x, const double *C, const double *err, int n, double xmin,
                       rh_xi_int *out)
{
    memset(out, 0, sizeof *out);
    if (n < 1 || !x || !C || !err) return RH_EINVAL;
    /* usable points, point 0 first */
    int *idx = malloc((size_t)n * sizeof *idx);
    double *dI = calloc((size_t)n, sizeof *dI); /* d xi_int / d C_i */
    if (!idx || !dI) {
        free(idx);
        free(dI);
        return RH_ENOMEM;
    }
    int m = 0;
    idx[m++] = 0;
    for (int i = 1; i < n; i++)
        if (x[i] >= xmin && isfinite(x[i]) && isfinite(C[i]) && err[i] > 0 && isfinite(err[i]) &&
            x[i] > x[idx[m - 1]])
            idx[m++] = i;
    out->npoints = m;
    if (m < 2) {
        free(idx);
        free(dI);
        out->npoints = 0;
        return RH_ERANGE;
    }
    double I = 0;
    int k;
    for (k = 1; k < m; k++) {
        int a = idx[k - 1], b = idx[k];
        double h = x[b] - x[a];
        if (!(C[b] > 0)) {
            /* the zero between a (C > 0) and b (C <= 0) */
            double Ca = C[a], Cb = C[b], d = Ca - Cb;
            double x0 = x[a] + Ca * h / d;
            I += 0.5 * Ca * (x0 - x[a]);
            dI[a] += 0.5 * h * Ca * (Ca - 2 * Cb) / (d * d);
            dI[b] += 0.5 * h * Ca * Ca / (d * d);
            double ea = a == 0 ? 0 : err[a], eb = err[b];
            out->has_zero = 1;
            out->x_zero = x0;
            /* dx0/dCa = -h Cb / d^2, dx0/dCb = h Ca / d^2 */
            out->x_zero_err = h / (d * d) * sqrt(Cb * Cb * ea * ea + Ca * Ca * eb * eb);
            break;
        }
        I += 0.5 * h * (C[a] + C[b]);
        dI[a] += 0.5 * h;
        dI[b] += 0.5 * h;
    }
    double v = 0;
    for (int j = 1; j < m; j++) {
        int i = idx[j];
        v += dI[i] * dI[i] * err[i] * err[i];
    }
    out->xi_int = I;
    out->xi_int_err = sqrt(v);
    free(idx);
    free(dI);
    return 0;
}

/* ---- two-exponential fit -------------------------------------------------------------- */

typedef struct fit_data {
    const double *x, *y, *e; /* usable points */
    size_t n;
} fit_data;

/* ln(length) is clamped so exp never overflows nor a length reaches 0. */
static double inv_len(double lnl)
{
    if (lnl > 300) lnl = 300;
    if (lnl < -300) lnl = -300;
    return exp(-lnl);
}

static int model_f(const gsl_vector *p, void *params, gsl_vector *f)
{
    const fit_data *d = params;
    double A = gsl_vector_get(p, 0), ia = inv_len(gsl_vector_get(p, 1));
    double B = gsl_vector_get(p, 2), ix = inv_len(gsl_vector_get(p, 3));
    for (size_t i = 0; i < d->n; i++) {
        double m = A * exp(-d->x[i] * ia) + B * exp(-d->x[i] * ix);
        gsl_vector_set(f, i, (m - d->y[i]) / d->e[i]);
    }
    return GSL_SUCCESS;
}

static int model_df(const gsl_vector *p, void *params, gsl_matrix *J)
{
    const fit_data *d = params;
    double A = gsl_vector_get(p, 0), ia = inv_len(gsl_vector_get(p, 1));
    double B = gsl_vector_get(p, 2), ix = inv_len(gsl_vector_get(p, 3));
    for (size_t i = 0; i < d->n; i++) {
        double u = exp(-d->x[i] * ia), v = exp(-d->x[i] * ix), w = 1 / d->e[i];
        gsl_matrix_set(J, i, 0, u * w);
        gsl_matrix_set(J, i, 1, A * u * d->x[i] * ia * w); /* d/d ln a of A e^{-x/a} */
        gsl_matrix_set(J, i, 2, v * w);
        gsl_matrix_set(J, i, 3, B * v * d->x[i] * ix * w);
    }
    return GSL_SUCCESS;
}

/* Best amplitudes for fixed lengths (weighted 2x2 normal equations); returns chi^2, or
 * INFINITY when the two exponentials are indistinguishable on these points. */
static double linear_amplitudes(const fit_data *d, double a, double xi, double *A, double *B)
{
    double suu = 0, suv = 0, svv = 0, suy = 0, svy = 0, syy = 0;
    for (size_t i = 0; i < d->n; i++) {
        double w = 1 / (d->e[i] * d->e[i]);
        double u = exp(-d->x[i] / a), v = exp(-d->x[i] / xi), y = d->y[i];
        suu += w * u * u;
        suv += w * u * v;
        svv += w * v * v;
        suy += w * u * y;
        svy += w * v * y;
        syy += w * y * y;
    }
    double det = suu * svv - suv * suv;
    if (!(det > 1e-12 * suu * svv)) return INFINITY;
    *A = (svv * suy - suv * svy) / det;
    *B = (suu * svy - suv * suy) / det;
    /* chi^2 = syy - 2 (A suy + B svy) + (A^2 suu + 2AB suv + B^2 svv) */
    double chi2 = syy - (*A) * suy - (*B) * svy;
    return chi2 > 0 ? chi2 : 0;
}

static void fit_clear(rh_xi_fit *out)
{
    out->A = out->a = out->B = out->xi = 0;
    out->A_err = out->a_err = out->B_err = out->xi_err = out->xi_err_scaled = 0;
    out->chi2 = out->chi2_dof = 0;
    out->dof = 0;
    out->iterations = 0;
}

int rh_corr_fit_xi(const double *x, const double *C, const double *err, int n, double xmin,
                   rh_xi_fit *out)
{
    memset(out, 0, sizeof *out);
    if (n < 0 || (n > 0 && (!x || !C || !err))) {
        out->status = RH_EINVAL;
        return out->status;
    }
    out->has_min = rh_corr_minimum(x, C, err, n, xmin, &out->x_min, &out->C_min) == 0;

    double *buf = malloc(3 * (size_t)(n > 0 ? n : 1) * sizeof(double));
    if (!buf) {
        out->status = RH_ENOMEM;
        return out->status;
    }
    double *xs = buf, *ys = buf + n, *es = buf + 2 * n;
    size_t m = 0;
    for (int i = 0; i < n; i++) {
        if (!(x[i] >= xmin) || !isfinite(x[i]) || !isfinite(C[i]) || !(err[i] > 0) ||
            !isfinite(err[i]))
            continue;
        xs[m] = x[i];
        ys[m] = C[i];
        es[m] = err[i];
        m++;
    }
    out->npoints = (int)m;
    if (m < 6) {
        free(buf);
        out->status = RH_ERANGE;
        return out->status;
    }
    fit_data d = {xs, ys, es, m};

    /* Deterministic start: best node of a log grid of lengths spanning half the typical
     * spacing to ten times the largest x. */
    double xlo = xs[0], xhi = xs[0];
    for (size_t i = 1; i < m; i++) {
        xlo = xs[i] < xlo ? xs[i] : xlo;
        xhi = xs[i] > xhi ? xs[i] : xhi;
    }
    double glo = 0.5 * (xhi - xlo) / (double)(m - 1), ghi = 10 * xhi;
    if (!(glo > 0) || !(ghi > glo)) {
        free(buf);
        out->status = RH_ERANGE;
        return out->status;
    }
    enum { G = 40 };
    double best = INFINITY, p0[4] = {0};
    for (int i = 0; i < G; i++) {
        double a = glo * pow(ghi / glo, (double)i / (G - 1));
        for (int j = i + 1; j < G; j++) {
            double xi = glo * pow(ghi / glo, (double)j / (G - 1));
            double A = 0, B = 0;
            double chi2 = linear_amplitudes(&d, a, xi, &A, &B);
            if (chi2 < best) {
                best = chi2;
                p0[0] = A;
                p0[1] = log(a);
                p0[2] = B;
                p0[3] = log(xi);
            }
        }
    }
    if (!isfinite(best)) {
        free(buf);
        out->status = RH_EUNSTABLE;
        return out->status;
    }

    gsl_multifit_nlinear_parameters prm = gsl_multifit_nlinear_default_parameters();
    gsl_multifit_nlinear_workspace *w =
        gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &prm, m, 4);
    if (!w) {
        free(buf);
        out->status = RH_ENOMEM;
        return out->status;
    }
    gsl_multifit_nlinear_fdf fdf;
    fdf.f = model_f;
    fdf.df = model_df;
    fdf.fvv = NULL;
    fdf.n = m;
    fdf.p = 4;
    fdf.params = &d;
    gsl_vector_view pv = gsl_vector_view_array(p0, 4);
    int info = 0, status = gsl_multifit_nlinear_init(&pv.vector, &fdf, w);
    if (status == GSL_SUCCESS)
        status = gsl_multifit_nlinear_driver(500, 1e-10, 1e-10, 0.0, NULL, NULL, &info, w);
    out->iterations = (int)gsl_multifit_nlinear_niter(w);

    int rc = 0;
    double p[4], perr[4] = {0}, chi2 = 0;
    if (status != GSL_SUCCESS) {
        rc = RH_EUNSTABLE;
    } else {
        const gsl_vector *ps = gsl_multifit_nlinear_position(w);
        const gsl_vector *fr = gsl_multifit_nlinear_residual(w);
        for (int k = 0; k < 4; k++)
            p[k] = gsl_vector_get(ps, k);
        for (size_t i = 0; i < m; i++)
            chi2 += gsl_vector_get(fr, i) * gsl_vector_get(fr, i);

        /* Covariance (J^T J)^-1 = V S^-2 V^T; a vanishing singular value means some
         * combination of parameters is not determined (B ~ 0, or a ~ xi). */
        const gsl_matrix *J = gsl_multifit_nlinear_jac(w);
        gsl_matrix *U = gsl_matrix_alloc(m, 4);
        gsl_matrix *V = gsl_matrix_alloc(4, 4);
        gsl_vector *S = gsl_vector_alloc(4), *tmp = gsl_vector_alloc(4);
        if (!U || !V || !S || !tmp) {
            rc = RH_ENOMEM;
        } else {
            gsl_matrix_memcpy(U, J);
            if (gsl_linalg_SV_decomp(U, V, S, tmp) != GSL_SUCCESS ||
                !(gsl_vector_get(S, 3) > 1e-12 * gsl_vector_get(S, 0))) {
                rc = RH_EUNSTABLE;
            } else {
                for (int k = 0; k < 4; k++) {
                    double v = 0;
                    for (int l = 0; l < 4; l++) {
                        double vk = gsl_matrix_get(V, (size_t)k, (size_t)l);
                        double sl = gsl_vector_get(S, (size_t)l);
                        v += vk * vk / (sl * sl);
                    }
                    perr[k] = sqrt(v);
                }
            }
        }
        if (U) gsl_matrix_free(U);
        if (V) gsl_matrix_free(V);
        if (S) gsl_vector_free(S);
        if (tmp) gsl_vector_free(tmp);
    }
    gsl_multifit_nlinear_free(w);
    free(buf);

    if (rc == 0) {
        double a = 1 / inv_len(p[1]), xi = 1 / inv_len(p[3]);
        /* errors of the lengths from those of their logarithms, to first order */
        double A = p[0], Ae = perr[0], ae = a * perr[1], B = p[2], Be = perr[2], xe = xi * perr[3];
        if (a > xi) {
            double t;
            t = A, A = B, B = t;
            t = Ae, Ae = Be, Be = t;
            t = a, a = xi, xi = t;
            t = ae, ae = xe, xe = t;
        }
        out->A = A;
        out->A_err = Ae;
        out->a = a;
        out->a_err = ae;
        out->B = B;
        out->B_err = Be;
        out->xi = xi;
        out->xi_err = xe;
        out->dof = (int)m - 4;
        out->chi2 = chi2;
        out->chi2_dof = chi2 / out->dof;
        out->xi_err_scaled = xe * (out->chi2_dof > 1 ? sqrt(out->chi2_dof) : 1);
        int finite = isfinite(A) && isfinite(Ae) && isfinite(a) && isfinite(ae) && isfinite(B) &&
                     isfinite(Be) && isfinite(xi) && isfinite(xe) && isfinite(chi2);
        if (!finite) rc = RH_EUNSTABLE;
    }
    if (rc != 0) {
        int it = out->iterations;
        fit_clear(out);
        out->iterations = it;
    }
    out->status = rc;
    return rc;
}
