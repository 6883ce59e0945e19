/* rheod-validate: runs rheod's core on a LAMMPS data file, for the comparison with LAMMPS
 * (validate/lammps_compare.sh, docs/validation.md).
 *
 *   rheod-validate prepare out=FILE [gdot=G] [param=value ...]
 *       prepares a configuration from the seed (rh_sim_prepare) and writes it as a LAMMPS
 *       data file (rh_lammps_write); with gdot the velocities follow the affine flow
 *       v_x = G y (else they are zero).
 *
 *   rheod-validate run data=FILE [gdot=G] [steps=K] [every=M] [skip=S] [threads=T]
 *                      [write=FILE] [param=value ...]
 *       reads the data file into a sample (n taken from the file unless given), sets the
 *       rate, runs K steps and prints one row every M steps (step 0 included):
 *           step strain sxy p pxx pyy pxy pyx ekin erot eel ncontact nslide
 *       with %.17g.  After the run a comment line gives rheod's blocking estimate
 *       (core/analysis/stats.h) of <sxy> and <p> over the steps after S.  LAMMPS's conventions are
 *       parameters of the core: veval=half arm=granular lees=lammps.
 *
 * Every other key=value goes to rh_sim_set_param (docs: core/model/params.c), e.g. veval=half,
 * phi=0.8, mu=1.  Exit status 0, 1 on a usage error, 2 when the core refused or failed. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "error.h"
#include "lammps_data.h"
#include "sim.h"
#include "stats.h"

static void usage(void)
{
    fprintf(stderr, "usage: rheod-validate prepare out=FILE [gdot=G] [param=value ...]\n"
                    "       rheod-validate run data=FILE [gdot=G] [steps=K] [every=M] [skip=S]\n"
                    "                      [threads=T] [write=FILE]\n"
                    "                      [param=value ...]\n");
}

static int die(int rc, const char *what, const char *why)
{
    fprintf(stderr, "rheod-validate: %s: %s (%s)\n", what, why, rh_err_word(rc));
    return 2;
}

static int parse_long(const char *s, long *out)
{
    char *end;
    long v = strtol(s, &end, 10);
    if (!*s || *end || v < 0) return -1;
    *out = v;
    return 0;
}

/* Atom count from a data file's header, so that n need not be given. */
static long peek_natoms(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f) return -1;
    char line[512];
    long n = -1;
    int lineno = 0;
    while (fgets(line, sizeof line, f) && lineno++ < 64) {
        long v;
        char word[16];
        if (lineno > 1 && sscanf(line, "%ld %15s", &v, word) == 2 && strcmp(word, "atoms") == 0) {
            n = v;
            break;
        }
    }
    fclose(f);
    return n;
}

/* The stress of the present state when no step has been made yet (step 0): the contact
 * parts are what the force evaluation left in the observables, the kinetic part is
 * computed here (the integrator adds it after each step). */
static void state_stress(const rh_sim *s, double *pxx, double *pyy, double *pxy, double *pyx,
                         double *ekin)
{
    const rh_obs *o = rh_sim_obs(s);
    const rh_params *p = rh_sim_params(s);
    rh_view v;
    rh_sim_view(s, &v);
    double kxx = 0, kyy = 0, kxy = 0;
    for (long i = 0; i < v.n; i++) {
        double r = v.rad[i], area = M_PI * r * r;
        double m = p->density * (p->mass_model == RH_MASS_SPHERE ? 4.0 / 3.0 * r * area : area);
        double ux = v.vx[i] - v.gdot * v.y[i], uy = v.vy[i];
        kxx += m * ux * ux, kyy += m * uy * uy, kxy += m * ux * uy;
    }
    double ia = 1.0 / (v.L * v.L);
    *pxx = o->pxx + kxx * ia;
    *pyy = o->pyy + kyy * ia;
    *pxy = o->pxy + kxy * ia;
    *pyx = o->pyx + kxy * ia;
    *ekin = 0.5 * (kxx + kyy);
}

static void row(long step, double strain, double pxx, double pyy, double pxy, double pyx,
                double ekin, double erot, double eel, long nc, long ns)
{
    printf("%ld %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %ld %ld\n", step,
           strain, -pxy, 0.5 * (pxx + pyy), pxx, pyy, pxy, pyx, ekin, erot, eel, nc, ns);
}

static int cmd_prepare(int argc, char **argv)
{
    const char *out = NULL;
    char why[512] = "";
    rh_params p;
    rh_params_default(&p);
    rh_sim *s;
    int rc = rh_sim_new(&s, &p, why, sizeof why);
    if (rc < 0) return die(rc, "new sample", why);
    for (int k = 0; k < argc; k++) {
        char *eq = strchr(argv[k], '=');
        if (!eq) {
            usage();
            rh_sim_free(s);
            return 1;
        }
        *eq = '\0';
        const char *key = argv[k], *val = eq + 1;
        if (strcmp(key, "out") == 0) {
            out = val;
        } else if (strcmp(key, "gdot") == 0) {
            char *end;
            double g = strtod(val, &end);
            if (!*val || *end || (rc = rh_sim_set_rate(s, g, why, sizeof why)) < 0) {
                rh_sim_free(s);
                return die(rc < 0 ? rc : RH_EINVAL, "gdot", why);
            }
        } else if ((rc = rh_sim_set_param(s, key, val, why, sizeof why)) < 0) {
            rh_sim_free(s);
            return die(rc, key, why);
        }
    }
    if (!out) {
        usage();
        rh_sim_free(s);
        return 1;
    }
    if ((rc = rh_sim_prepare(s, why, sizeof why)) < 0) {
        rh_sim_free(s);
        return die(rc, "prepare", why);
    }
    if ((rc = rh_lammps_write(s, out, why, sizeof why)) < 0) {
        rh_sim_free(s);
        return die(rc, "write", why);
    }
    rh_view v;
    rh_sim_view(s, &v);
    fprintf(stderr, "rheod-validate: wrote %s: N=%ld L=%.17g phi=%.17g\n", out, v.n, v.L,
            rh_sim_params(s)->phi);
    rh_sim_free(s);
    return 0;
}

static int cmd_run(int argc, char **argv)
{
    const char *data = NULL, *write = NULL;
    double gdot = 0.0;
    long steps = 1000, every = 1, skip = 0, threads = 1;
    int have_n = 0;
    char why[512] = "";
    for (int k = 0; k < argc; k++)
        if (strncmp(argv[k], "n=", 2) == 0) have_n = 1;

    rh_params p;
    rh_params_default(&p);
    rh_sim *s;
    int rc = rh_sim_new(&s, &p, why, sizeof why);
    if (rc < 0) return die(rc, "new sample", why);
    for (int k = 0; k < argc; k++) {
        char *eq = strchr(argv[k], '=');
        if (!eq) goto usage_err;
        *eq = '\0';
        const char *key = argv[k], *val = eq + 1;
        if (strcmp(key, "data") == 0) {
            data = val;
        } else if (strcmp(key, "write") == 0) {
            write = val;
        } else if (strcmp(key, "gdot") == 0) {
            char *end;
            gdot = strtod(val, &end);
            if (!*val || *end || !isfinite(gdot)) goto usage_err;
        } else if (strcmp(key, "steps") == 0) {
            if (parse_long(val, &steps) < 0) goto usage_err;
        } else if (strcmp(key, "every") == 0) {
            if (parse_long(val, &every) < 0 || every < 1) goto usage_err;
        } else if (strcmp(key, "skip") == 0) {
            if (parse_long(val, &skip) < 0) goto usage_err;
        } else if (strcmp(key, "threads") == 0) {
            if (parse_long(val, &threads) < 0 || threads < 1) goto usage_err;
        } else if ((rc = rh_sim_set_param(s, key, val, why, sizeof why)) < 0) {
            rh_sim_free(s);
            return die(rc, key, why);
        }
    }
    if (!data) goto usage_err;
    if (!have_n) {
        long n = peek_natoms(data);
        if (n > 0) {
            char buf[32];
            snprintf(buf, sizeof buf, "%ld", n);
            if ((rc = rh_sim_set_param(s, "n", buf, why, sizeof why)) < 0) {
                rh_sim_free(s);
                return die(rc, "n", why);
            }
        }
    }
    rh_sim_set_threads(s, (int)threads);
    if ((rc = rh_sim_set_rate(s, gdot, why, sizeof why)) < 0) {
        rh_sim_free(s);
        return die(rc, "gdot", why);
    }
    if ((rc = rh_lammps_read(s, data, why, sizeof why)) < 0) {
        rh_sim_free(s);
        return die(rc, "read", why);
    }
    printf("# rheod-validate run data=%s gdot=%.17g steps=%ld every=%ld", data, gdot, steps, every);
    for (const rh_param_desc *d = rh_params_table(); d->name; d++) {
        char buf[64];
        rh_params_get(rh_sim_params(s), d, buf, sizeof buf);
        printf(" %s=%s", d->name, buf);
    }
    printf("\n# step strain sxy p pxx pyy pxy pyx ekin erot eel ncontact nslide\n");
    {
        double pxx, pyy, pxy, pyx, ek;
        state_stress(s, &pxx, &pyy, &pxy, &pyx, &ek);
        const rh_obs *o = rh_sim_obs(s);
        row(0, 0.0, pxx, pyy, pxy, pyx, ek, 0.0, o->eel, o->ncontact, o->nslide);
    }
    rh_block bs, bp;
    rh_block_init(&bs);
    rh_block_init(&bp);
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long k = 1; k <= steps; k++) {
        if ((rc = rh_sim_step(s)) < 0) {
            fprintf(stderr, "rheod-validate: step %ld: %s\n", k, rh_sim_trouble(s));
            rh_sim_free(s);
            return 2;
        }
        const rh_obs *o = rh_sim_obs(s);
        if (k > skip) {
            rh_block_add(&bs, o->sxy);
            rh_block_add(&bp, o->p);
        }
        if (k % every == 0)
            row(o->step, o->strain, o->pxx, o->pyy, o->pxy, o->pyx, o->ekin, o->erot, o->eel,
                o->ncontact, o->nslide);
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double wall = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    rh_block_res rs, rp;
    if (rh_block_result(&bs, &rs) == 0 && rh_block_result(&bp, &rp) == 0)
        printf("# blocking over steps %ld..%ld: sxy %.10g +- %.3g (tau_int %.3g steps%s)  "
               "p %.10g +- %.3g (tau_int %.3g steps%s)\n",
               skip + 1, steps, rs.mean, rs.err, rs.tau_int, rs.converged ? "" : ", unconverged",
               rp.mean, rp.err, rp.tau_int, rp.converged ? "" : ", unconverged");
    printf("# wall %.3f s, %.4g particle-steps/s, %ld neighbour-list builds\n", wall,
           wall > 0 ? (double)steps * (double)rh_sim_params(s)->n / wall : 0.0, rh_sim_rebuilds(s));
    if (write && (rc = rh_lammps_write(s, write, why, sizeof why)) < 0) {
        rh_sim_free(s);
        return die(rc, "write", why);
    }
    rh_sim_free(s);
    return 0;

usage_err:
    usage();
    rh_sim_free(s);
    return 1;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage();
        return 1;
    }
    if (strcmp(argv[1], "prepare") == 0) return cmd_prepare(argc - 2, argv + 2);
    if (strcmp(argv[1], "run") == 0) return cmd_run(argc - 2, argv + 2);
    usage();
    return 1;
}
