/* REQUIRE(c), the property check of the libFuzzer targets (protocol/fuzz_parse.c,
 * core/io/fuzz_lammps.c, core/io/fuzz_checkpoint.c): a property that fails prints where
 * and aborts, which libFuzzer reports as a crash with the input that made it. */
#ifndef RH_FUZZ_REQUIRE_H
#define RH_FUZZ_REQUIRE_H

#include <stdio.h>
#include <stdlib.h>

#define REQUIRE(c)                                                                                 \
    do {                                                                                           \
        if (!(c)) {                                                                                \
            fprintf(stderr, "%s:%d: property failed: %s\n", __FILE__, __LINE__, #c);               \
            abort();                                                                               \
        }                                                                                          \
    } while (0)

#endif
