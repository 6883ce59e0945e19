/* rheod-seed-scatter: the errors rheod reports against the scatter of independent seeds
 * at one state (docs/observables.md, "Means and their errors").
 *
 * usage: rheod-seed-scatter N PHI GDOT DT SKIP_STRAIN MEASURE_STRAIN SEEDS
 *
 * Each seed prepares its own sample, shears it over SKIP_STRAIN, then accumulates sxy and
 * p over MEASURE_STRAIN as the daemon does (rh_block with the cross terms).  Printed per
 * seed: the means and errors, with the plain blocking value and, for mu_eff, the old
 * independent propagation; then for each quantity chi2/dof = (seed scatter)^2 / <err^2>,
 * which is 1 when the errors are right (its own error ~sqrt(2/(SEEDS-1))). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "measure.h"
#include "stats.h"

#define MAX_SEEDS 64

int main(int argc, char **argv)
{
    if (argc != 8) {
        fprintf(stderr, "usage: %s N PHI GDOT DT SKIP_STRAIN MEASURE_STRAIN SEEDS\n", argv[0]);
        return 2;
    }
    long n = atol(argv[1]);
    double phi = atof(argv[2]), gdot = atof(argv[3]), dt = atof(argv[4]);
    double skip = atof(argv[5]), meas = atof(argv[6]);
    int nseed = atoi(argv[7]);
    if (nseed < 2 || nseed > MAX_SEEDS || !(gdot > 0) || !(dt > 0) || !(meas > 0)) {
        fprintf(stderr, "need 2..%d seeds and positive GDOT, DT, MEASURE_STRAIN\n", MAX_SEEDS);
        return 2;
    }
    /* [quantity][seed]: mean, reported error, old error */
    static double mean[3][MAX_SEEDS], err[3][MAX_SEEDS], old[3][MAX_SEEDS];
    for (int k = 0; k < nseed; k++) {
        rh_params p;
        rh_params_default(&p);
        p.n = n;
        p.phi = phi;
        p.dt = dt;
        p.seed = 1 + k;
        char why[256];
        rh_sim *s;
        if (rh_sim_new(&s, &p, why, sizeof why) < 0 || rh_sim_prepare(s, why, sizeof why) < 0 ||
            rh_sim_set_rate(s, gdot, why, sizeof why) < 0) {
            fprintf(stderr, "seed %d: %s\n", k + 1, why);
            return 1;
        }
        long ns = lround(skip / (gdot * dt)), nm = lround(meas / (gdot * dt));
        rh_block bx, by;
        rh_block_cross c;
        rh_block_init(&bx);
        rh_block_init(&by);
        memset(&c, 0, sizeof c);
        for (long t = 0; t < ns + nm; t++) {
            if (rh_sim_step(s) < 0) {
                fprintf(stderr, "seed %d: unstable: %s\n", k + 1, rh_sim_trouble(s));
                return 1;
            }
            if (t < ns) continue;
            const rh_obs *o = rh_sim_obs(s);
            rh_block_cross_add(&c, &bx, &by, o->sxy, o->p);
            rh_block_add(&bx, o->sxy);
            rh_block_add(&by, o->p);
        }
        rh_block_res rx, ry, rr;
        rh_block_result(&bx, &rx);
        rh_block_result(&by, &ry);
        rh_block_ratio(&bx, &by, &c, &rr);
        mean[0][k] = rx.mean, err[0][k] = rx.err, old[0][k] = rx.err_blocking;
        mean[1][k] = ry.mean, err[1][k] = ry.err, old[1][k] = ry.err_blocking;
        mean[2][k] = rr.mean, err[2][k] = rr.err;
        old[2][k] = fabs(rr.mean) *
                    sqrt(pow(rx.err_blocking / rx.mean, 2) + pow(ry.err_blocking / ry.mean, 2));
        printf("seed %d: sxy %.5g +- %.3g (blocking %.3g; tau_int %.0f of %ld steps, converged "
               "%d)  p %.5g +- %.3g (%.3g)  mu_eff %.5f +- %.3g (independent %.3g)\n",
               k + 1, rx.mean, rx.err, rx.err_blocking, rx.tau_int, nm, rx.converged, ry.mean,
               ry.err, ry.err_blocking, rr.mean, rr.err, old[2][k]);
        fflush(stdout);
        rh_sim_free(s);
    }
    const char *name[3] = {"sxy", "p", "mu_eff"};
    for (int q = 0; q < 3; q++) {
        double a = 0, sp = 0, e2 = 0, o2 = 0;
        for (int k = 0; k < nseed; k++)
            a += mean[q][k] / nseed;
        for (int k = 0; k < nseed; k++) {
            sp += pow(mean[q][k] - a, 2) / (nseed - 1);
            e2 += err[q][k] * err[q][k] / nseed;
            o2 += old[q][k] * old[q][k] / nseed;
        }
        printf("%-6s seed scatter %.3g; rms error %.3g: chi2/dof %.2f; before (%s) %.3g: chi2/dof "
               "%.2f\n",
               name[q], sqrt(sp), sqrt(e2), sp / e2, q == 2 ? "independent" : "blocking", sqrt(o2),
               sp / o2);
    }
    return 0;
}
