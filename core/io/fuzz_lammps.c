/* libFuzzer target for the LAMMPS data reader (lammps_data.c): the input is the file.  The
 * sample has n = 12 and the default parameters (disc masses), as the seeds in
 * tests/fuzz_corpus_lammps/ (written by rheod's export-lammps) do.  Besides memory errors
 * and undefined behaviour it checks what the daemon relies on:
 *   - a refusal always says why, and leaves the sample unprepared (as it was);
 *   - an accepted configuration is one every command accepts (rh_config_check on the
 *     wrapped state: finite, in the box, phi in its range, the offset in [0, L)), and
 *     writing it out and reading it back gives the same configuration: velocities and radii
 *     bit for bit, the offset and the positions to a few ulp of L (a sheared box's tilt is
 *     written in [-L/2, L/2) and its atoms inside the parallelogram, an image away in x);
 *   - rh_lammps_atoms agrees with an accepted file's N and never fails where the read
 *     succeeds. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "error.h"
#include "fuzz_require.h"
#include "lammps_data.h"
#include "state.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static char in_path[64], out_path[64];

static rh_sim *fresh(void)
{
    rh_params p;
    rh_params_default(&p);
    p.n = 12;
    rh_sim *s = NULL;
    char why[256];
    REQUIRE(rh_sim_new(&s, &p, why, sizeof why) == 0);
    return s;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!in_path[0]) {
        snprintf(in_path, sizeof in_path, "/tmp/rheod-fuzz-lammps.%ld.data", (long)getpid());
        snprintf(out_path, sizeof out_path, "/tmp/rheod-fuzz-lammps.%ld.out", (long)getpid());
    }
    FILE *f = fopen(in_path, "wb");
    REQUIRE(f);
    REQUIRE(fwrite(data, 1, size, f) == size);
    REQUIRE(fclose(f) == 0);

    rh_sim *s = fresh();
    char why[512] = "";
    int rc = rh_lammps_read(s, in_path, why, sizeof why);
    if (rc < 0) {
        REQUIRE(why[0] != '\0');
        REQUIRE(!rh_sim_prepared(s));
        rh_sim_free(s);
        return 0;
    }
    REQUIRE(rh_sim_prepared(s));
    long natoms = -1;
    REQUIRE(rh_lammps_atoms(in_path, &natoms, why, sizeof why) == 0 && natoms == s->n);
    REQUIRE(s->offset >= 0.0 && s->offset < s->L);
    char w[256];
    REQUIRE(rh_config_check(&s->p, s->n, s->L, s->x, s->y, s->rad, s->vx, s->vy, s->w, 1, NULL, w,
                            sizeof w) == 0);
    /* out and back in: the same configuration */
    rh_sim *t = fresh();
    REQUIRE(rh_lammps_write(s, out_path, why, sizeof why) == 0);
    rc = rh_lammps_read(t, out_path, why, sizeof why);
    if (rc != 0) fprintf(stderr, "re-reading what was written: %s\n", why);
    REQUIRE(rc == 0);
    REQUIRE(t->L == s->L);
    const double ulp = nextafter(s->L, INFINITY) - s->L;
    double doff = fabs(t->offset - s->offset);
    if (doff > 0.5 * s->L) doff = s->L - doff; /* 0 and just below L are one offset */
    REQUIRE(doff <= 4.0 * ulp);
    long slot_of[12]; /* the disks by tag: a neighbour-list build reorders the slots */
    for (long k = 0; k < t->n; k++)
        slot_of[t->tag[k]] = k;
    for (long i = 0; i < s->n; i++) {
        long j = slot_of[s->tag[i]];
        double dx = fabs(t->x[j] - s->x[i]);
        if (dx > 0.5 * s->L) dx = s->L - dx; /* the same point an image apart */
        REQUIRE(dx <= 4.0 * ulp && t->y[j] == s->y[i] && t->rad[j] == s->rad[i]);
        REQUIRE(t->vx[j] == s->vx[i] && t->vy[j] == s->vy[i] && t->w[j] == s->w[i]);
    }
    unlink(out_path);
    rh_sim_free(t);
    rh_sim_free(s);
    return 0;
}
