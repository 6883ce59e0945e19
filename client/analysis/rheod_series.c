/* rheod-series: analysis of a stress series after the fact (a campaign's series.tsv, or
 * `rheoctl follow stress` output), with the daemon's own detector and bimodal fit, so that
 * the thresholds can be chosen once the whole series is known.
 *
 *   rheod-series switches FILE [--column C] [--low X --high Y | --auto [--lin]]
 *                [--smooth K] [--events OUT]
 *
 * FILE is a tab-separated table with a header line naming its columns; it needs step, time,
 * strain and the value column C (default sxy).  The switching detector (core/analysis/switch.h) is
 * fed the rows in order, as the daemon's `set-switch` would be fed the steps: on sxy values
 * >= high are solid, <= low fluid; on a rate column (C = gdot) the reverse.  --auto puts the
 * thresholds at the two peaks of the bimodal fit (core/analysis/hist.h; of ln C unless --lin) of
 * the whole column, as `set-switch ... auto` does with the series it holds.  The result is one
 * table on stdout, a header line and a row:
 *   n low high bimodal switches to_solid to_fluid rate_strain n_solid dwell_strain_solid
 *   dwell_strain_solid_err frac_solid n_fluid dwell_strain_fluid dwell_strain_fluid_err
 *   frac_fluid strain
 * (nan where a quantity does not exist: no switch, fewer than two dwells; with --auto on a
 * distribution that is not bimodal the thresholds are nan and nothing is counted).
 * --events OUT writes each switch as a row "step time strain value to" (to: solid|fluid),
 * written to OUT.tmp and renamed.  Exit status 0; 2 for bad usage or an unreadable table.
 *
 * Ownership: the table's columns are read into arrays this program owns and frees. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hist.h"
#include "switch.h"

#define MAX_COLS 64
#define MAX_LINE 8192

typedef struct series {
    size_t n, cap;
    long *step;
    double *time, *strain, *value;
} series;

static void usage(FILE *f)
{
    fprintf(f,
            "usage: rheod-series switches FILE [--column C] [--low X --high Y | --auto [--lin]]\n"
            "                    [--smooth K] [--events OUT]\n");
}

/* A message on stderr; returns the exit status of bad usage or input. */
static int fail(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static int fail(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fputs("rheod-series: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    return 2;
}

static int num(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || errno == ERANGE || !isfinite(v)) return -1;
    *out = v;
    return 0;
}

static int grow(series *s)
{
    size_t cap = s->cap ? 2 * s->cap : 4096;
    long *st = realloc(s->step, cap * sizeof *st);
    if (st) s->step = st;
    double *t = realloc(s->time, cap * sizeof *t);
    if (t) s->time = t;
    double *g = realloc(s->strain, cap * sizeof *g);
    if (g) s->strain = g;
    double *v = realloc(s->value, cap * sizeof *v);
    if (v) s->value = v;
    if (!st || !t || !g || !v) return -1;
    s->cap = cap;
    return 0;
}

static void series_free(series *s)
{
    free(s->step);
    free(s->time);
    free(s->strain);
    free(s->value);
    memset(s, 0, sizeof *s);
}

/* Splits line at tabs in place; returns the number of fields (at most MAX_COLS). */
static int split(char *line, char **f)
{
    int n = 0;
    line[strcspn(line, "\r\n")] = '\0';
    for (char *p = line; n < MAX_COLS;) {
        f[n++] = p;
        char *t = strchr(p, '\t');
        if (!t) break;
        *t = '\0';
        p = t + 1;
    }
    return n;
}

static int read_table(const char *path, const char *column, series *s)
{
    FILE *f = fopen(path, "r");
    if (!f) return fail("cannot read %s: %s", path, strerror(errno));
    char line[MAX_LINE];
    char *fld[MAX_COLS];
    int c_step = -1, c_time = -1, c_strain = -1, c_val = -1, rc = 0;
    if (!fgets(line, sizeof line, f)) {
        fclose(f);
        return fail("%s is empty", path);
    }
    int nf = split(line, fld);
    for (int i = 0; i < nf; i++) {
        if (!strcmp(fld[i], "step")) c_step = i;
        if (!strcmp(fld[i], "time")) c_time = i;
        if (!strcmp(fld[i], "strain")) c_strain = i;
        if (!strcmp(fld[i], column)) c_val = i;
    }
    if (c_step < 0 || c_time < 0 || c_strain < 0 || c_val < 0) {
        fclose(f);
        return fail("%s: the header must name step, time, strain and %s", path, column);
    }
    long lineno = 1;
    while (fgets(line, sizeof line, f)) {
        lineno++;
        if (line[0] == '\n' || line[0] == '#') continue;
        nf = split(line, fld);
        double st, t, g, v;
        if (nf <= c_step || nf <= c_time || nf <= c_strain || nf <= c_val ||
            num(fld[c_step], &st) || num(fld[c_time], &t) || num(fld[c_strain], &g) ||
            num(fld[c_val], &v)) {
            rc = fail("%s:%ld: not a row of numbers", path, lineno);
            break;
        }
        if (s->n == s->cap && grow(s)) {
            rc = fail("%s: out of memory", path);
            break;
        }
        s->step[s->n] = (long)st;
        s->time[s->n] = t;
        s->strain[s->n] = g;
        s->value[s->n] = v;
        s->n++;
    }
    if (!rc && ferror(f)) rc = fail("cannot read %s: %s", path, strerror(errno));
    fclose(f);
    return rc;
}

static void put(double v, int last)
{
    printf("%.10g%c", v, last ? '\n' : '\t');
}

int main(int argc, char **argv)
{
    if (argc >= 2 && (!strcmp(argv[1], "-h") || !strcmp(argv[1], "--help"))) {
        usage(stdout);
        return 0;
    }
    if (argc < 3 || strcmp(argv[1], "switches") != 0) {
        usage(stderr);
        return 2;
    }
    const char *path = argv[2], *column = "sxy", *events = NULL;
    double low = NAN, high = NAN, smooth = 1;
    int autoth = 0, lin = 0;
    for (int i = 3; i < argc; i++) {
        const char *a = argv[i];
        int more = i + 1 < argc;
        if (!strcmp(a, "--auto")) {
            autoth = 1;
        } else if (!strcmp(a, "--lin")) {
            lin = 1;
        } else if (!strcmp(a, "--column") && more) {
            column = argv[++i];
        } else if (!strcmp(a, "--events") && more) {
            events = argv[++i];
        } else if ((!strcmp(a, "--low") || !strcmp(a, "--high") || !strcmp(a, "--smooth")) &&
                   more) {
            double v;
            if (num(argv[++i], &v)) return fail("%s: not a number: %s", a, argv[i]);
            *(!strcmp(a, "--low") ? &low : !strcmp(a, "--high") ? &high : &smooth) = v;
        } else {
            usage(stderr);
            return fail("unknown or incomplete option %s", a);
        }
    }
    if (autoth == !isnan(low) || isnan(low) != isnan(high))
        return fail("give --low X --high Y, or --auto");
    const int var = !strcmp(column, "gdot") ? RH_SW_RATE : RH_SW_SXY;

    series s = {0};
    int rc = read_table(path, column, &s);
    if (rc) {
        series_free(&s);
        return rc;
    }
    int bimodal = -1; /* not fitted */
    if (autoth) {
        rh_bimodal b;
        bimodal = 0;
        if (rh_bimodal_fit(s.value, s.n, lin ? 0 : RH_BIMODAL_LOG, &b) == 0 &&
            rh_switch_from_bimodal(&b, &low, &high) == 0)
            bimodal = 1;
        else
            low = high = NAN;
    }
    rh_switch w;
    memset(&w, 0, sizeof w);
    FILE *ev = NULL;
    char tmp[4096];
    if (events) {
        snprintf(tmp, sizeof tmp, "%s.tmp", events);
        ev = fopen(tmp, "w");
        if (!ev) {
            series_free(&s);
            return fail("cannot write %s: %s", tmp, strerror(errno));
        }
        fprintf(ev, "step\ttime\tstrain\t%s\tto\n", column);
    }
    if (!isnan(low)) {
        if (rh_switch_init(&w, var, low, high, smooth)) {
            if (ev) fclose(ev), remove(tmp);
            series_free(&s);
            return fail("thresholds must be finite with low < high, smooth in [1, 1e9]");
        }
        for (size_t i = 0; i < s.n; i++)
            if (rh_switch_feed(&w, s.step[i], s.strain[i], s.time[i], s.value[i]) && ev)
                fprintf(ev, "%ld\t%.10g\t%.10g\t%.10g\t%s\n", s.step[i], s.time[i], s.strain[i],
                        s.value[i], rh_switch_state_name(w.state));
    }
    if (ev && (fclose(ev) != 0 || rename(tmp, events) != 0)) {
        remove(tmp);
        series_free(&s);
        return fail("cannot write %s: %s", events, strerror(errno));
    }
    rh_switch_res r;
    memset(&r, 0, sizeof r);
    if (w.on) {
        rh_switch_result(&w, &r);
    } else {
        r.rate_strain = r.solid.strain = r.solid.strain_err = r.solid.frac = NAN;
        r.fluid.strain = r.fluid.strain_err = r.fluid.frac = NAN;
        r.strain = s.n ? s.strain[s.n - 1] - s.strain[0] : NAN;
    }
    printf("n\tlow\thigh\tbimodal\tswitches\tto_solid\tto_fluid\trate_strain\tn_solid\t"
           "dwell_strain_solid\tdwell_strain_solid_err\tfrac_solid\tn_fluid\tdwell_strain_"
           "fluid\tdwell_strain_fluid_err\tfrac_fluid\tstrain\n");
    printf("%zu\t", s.n);
    put(low, 0);
    put(high, 0);
    printf("%s\t%ld\t%ld\t%ld\t",
           bimodal < 0 ? "nan"
           : bimodal   ? "1"
                       : "0",
           r.switches, r.to_solid, r.to_fluid);
    put(r.rate_strain, 0);
    printf("%ld\t", r.solid.count);
    put(r.solid.strain, 0);
    put(r.solid.strain_err, 0);
    put(r.solid.frac, 0);
    printf("%ld\t", r.fluid.count);
    put(r.fluid.strain, 0);
    put(r.fluid.strain_err, 0);
    put(r.fluid.frac, 0);
    put(r.strain, 1);
    series_free(&s);
    return 0;
}
