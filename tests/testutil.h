/* Tiny shared helpers of the C tests: one line per check, a closing summary line.
 *   CHECK(cond, fmt, ...)  prints "ok   <message>" or "FAIL <message>  (file:line)"
 *   return tu_finish("test_x");  prints "test_x: N passed, M failed", returns the exit code */
#ifndef RH_TESTUTIL_H
#define RH_TESTUTIL_H

#include <stdio.h>

static int tu_passed, tu_failed;

#define CHECK(cond, ...)                                                                   \
    do {                                                                                   \
        int tu_ok_ = (cond) != 0;                                                          \
        if (tu_ok_)                                                                        \
            tu_passed++;                                                                   \
        else                                                                               \
            tu_failed++;                                                                   \
        printf("%s ", tu_ok_ ? "ok  " : "FAIL");                                           \
        printf(__VA_ARGS__);                                                               \
        if (!tu_ok_) printf("  (%s:%d)", __FILE__, __LINE__);                              \
        printf("\n");                                                                      \
        fflush(stdout);                                                                    \
    } while (0)

static inline int tu_finish(const char *name)
{
    printf("%s: %d passed, %d failed\n", name, tu_passed, tu_failed);
    return tu_failed ? 1 : 0;
}

#endif
