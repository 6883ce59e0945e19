/* The one test framework of the C tests (after libuv's test runner and greatest).
 *
 * A test program is a table of cases, each a void function, and a main that hands the table to
 * tu_main:
 *
 *   static void test_energy(void) { CHECK(drift < 1e-9, "energy drift %.3g", drift); }
 *   static const tu_case cases[] = {TU_CASE(test_energy), TU_CASE(test_momentum), {0}};
 *   int main(int argc, char **argv) { return tu_main(argc, argv, cases); }
 *
 *   test_x                 runs every case in table order
 *   test_x name1 name2     runs only the cases named (in table order); an unknown name is an error
 *   test_x --list          prints the case names, one a line
 *   test_x -v ...          prints every check, not only the failed ones
 *
 * Checks:
 *   CHECK(cond, fmt, ...)             counts one check; a failed one prints
 *                                     "FAIL <file>:<line>: <message>" at once
 *   CHECK_NEAR(got, want, tol, fmt, ...)  passes when |got - want| <= tol (NaN fails) and
 *                                     prints both values, their difference and tol
 * A check does not stop its case: the case goes on and the program reports every failure.
 * Each case ends with one line, "ok   name (N checks, T s)" or "FAIL name (M of N checks
 * failed, T s)", and the program with "test_x: P passed, F failed" (the counts of checks);
 * the exit status is 1 when a check failed, 2 on a bad command line, else 0.
 *
 * Random streams and samples shared by several cases live in the program (set up in main before
 * tu_main): a case run alone therefore sees the shared stream from its start, not where the full
 * run would have left it. */
#ifndef RH_TESTUTIL_H
#define RH_TESTUTIL_H

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

typedef struct {
    const char *name;
    void (*fn)(void);
} tu_case;

#define TU_CASE(fn)                                                                                \
    {                                                                                              \
#fn, fn                                                                                    \
    }

static int tu_passed, tu_failed, tu_verbose;

/* Counts one check; prints it when it failed or when -v was given. */
static inline void tu_report(int ok, const char *file, int line)
{
    if (ok)
        tu_passed++;
    else
        tu_failed++;
    if (!ok) printf("FAIL %s:%d: ", file, line);
}

#define CHECK(cond, ...)                                                                           \
    do {                                                                                           \
        int tu_ok_ = (cond) != 0;                                                                  \
        tu_report(tu_ok_, __FILE__, __LINE__);                                                     \
        if (!tu_ok_ || tu_verbose) {                                                               \
            if (tu_ok_) printf("ok   ");                                                           \
            printf(__VA_ARGS__);                                                                   \
            printf("\n");                                                                          \
            fflush(stdout);                                                                        \
        }                                                                                          \
    } while (0)

#define CHECK_NEAR(got, want, tol, ...)                                                            \
    do {                                                                                           \
        double tu_g_ = (got), tu_w_ = (want), tu_t_ = (tol);                                       \
        int tu_ok_ = fabs(tu_g_ - tu_w_) <= tu_t_;                                                 \
        tu_report(tu_ok_, __FILE__, __LINE__);                                                     \
        if (!tu_ok_ || tu_verbose) {                                                               \
            if (tu_ok_) printf("ok   ");                                                           \
            printf(__VA_ARGS__);                                                                   \
            printf(": %.17g vs %.17g, |diff| %.3g, tol %.3g\n", tu_g_, tu_w_, fabs(tu_g_ - tu_w_), \
                   tu_t_);                                                                         \
            fflush(stdout);                                                                        \
        }                                                                                          \
    } while (0)

static inline double tu_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static inline const char *tu_basename(const char *path)
{
    const char *slash = strrchr(path, '/');
    return slash ? slash + 1 : path;
}

/* Runs the cases the command line asks for (see the head of this file); returns the exit
 * status.  Checks made before tu_main (in a program's set-up) count in the summary too. */
static inline int tu_main(int argc, char **argv, const tu_case *cases)
{
    const char *prog = argc > 0 ? tu_basename(argv[0]) : "test";
    int named = 0;
    for (int a = 1; a < argc; a++) {
        if (strcmp(argv[a], "-v") == 0) {
            tu_verbose = 1;
            continue;
        }
        if (strcmp(argv[a], "--list") == 0) {
            for (const tu_case *c = cases; c->name; c++)
                printf("%s\n", c->name);
            return 0;
        }
        const tu_case *c = cases;
        while (c->name && strcmp(c->name, argv[a]) != 0)
            c++;
        if (!c->name) {
            fprintf(stderr, "%s: no case named '%s' (--list shows them)\n", prog, argv[a]);
            return 2;
        }
        named++;
    }
    for (const tu_case *c = cases; c->name; c++) {
        if (named) {
            int asked = 0;
            for (int a = 1; a < argc && !asked; a++)
                asked = strcmp(argv[a], c->name) == 0;
            if (!asked) continue;
        }
        int p0 = tu_passed, f0 = tu_failed;
        double t0 = tu_now();
        c->fn();
        int n = tu_passed - p0 + tu_failed - f0, f = tu_failed - f0;
        if (f)
            printf("FAIL %s (%d of %d checks failed, %.2f s)\n", c->name, f, n, tu_now() - t0);
        else
            printf("ok   %s (%d check%s, %.2f s)\n", c->name, n, n == 1 ? "" : "s", tu_now() - t0);
        fflush(stdout);
    }
    printf("%s: %d passed, %d failed\n", prog, tu_passed, tu_failed);
    return tu_failed ? 1 : 0;
}

#endif
