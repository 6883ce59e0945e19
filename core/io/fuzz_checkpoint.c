/* libFuzzer target for the checkpoint loader (checkpoint.c): the input is the file, seeds
 * in tests/fuzz_corpus_ckpt/ (n = 12 checkpoints saved by rheod).  It loads through
 * rh_checkpoint_load, as the daemon does: the file is read first in a child process
 * (isolate.h), and only a file that loaded there is read by this process's HDF5.  So it
 * checks what the daemon relies on, whatever HDF5 does with a hostile file:
 *   - load returns (no crash, no hang: a crash or a loop inside HDF5 ends the child only),
 *     and no HDF5 object stays open (H5Fget_obj_count), no leak in this process;
 *   - a refusal says why and changes nothing the caller passed;
 *   - an accepted checkpoint is a state every command accepts (rh_config_check), and saved
 *     again and loaded back it is the same state.
 * With RHEOD_FUZZ_INPROCESS=1 in the environment it reads with rh_checkpoint__load_here
 * instead, HDF5 in this process: that explores HDF5 itself (coverage reaches it), and
 * finds HDF5's own faults on hostile files (docs/files.md, "Damaged and hostile files"). */
#include <hdf5.h>

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "checkpoint.h"
#include "error.h"
#include "fuzz_require.h"
#include "state.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static char in_path[64], out_path[64];
static int inprocess = -1;

static int load(rh_sim **s, const char *path, rh_ckpt_meta *md, char *why, size_t len)
{
    return inprocess ? rh_checkpoint__load_here(s, NULL, path, md, why, len)
                     : rh_checkpoint_load(s, NULL, path, md, why, len);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (inprocess < 0) {
        const char *e = getenv("RHEOD_FUZZ_INPROCESS");
        inprocess = e && strcmp(e, "1") == 0;
        snprintf(in_path, sizeof in_path, "/tmp/rheod-fuzz-ckpt.%ld.h5", (long)getpid());
        snprintf(out_path, sizeof out_path, "/tmp/rheod-fuzz-ckpt.%ld.out.h5", (long)getpid());
    }
    FILE *f = fopen(in_path, "wb");
    REQUIRE(f);
    REQUIRE(fwrite(data, 1, size, f) == size);
    REQUIRE(fclose(f) == 0);

    rh_sim *s = (rh_sim *)(uintptr_t)1; /* must stay as it is on a refusal */
    rh_ckpt_meta md;
    memset(&md, 0x5a, sizeof md);
    char why[512] = "";
    int rc = load(&s, in_path, &md, why, sizeof why);
    REQUIRE(H5Fget_obj_count((hid_t)H5F_OBJ_ALL, H5F_OBJ_ALL) == 0);
    if (rc < 0) {
        REQUIRE(why[0] != '\0');
        REQUIRE(s == (rh_sim *)(uintptr_t)1);
        return 0;
    }
    char w[256];
    REQUIRE(rh_config_check(&s->p, s->n, s->L, s->x, s->y, s->rad, s->vx, s->vy, s->w, 1, NULL, w,
                            sizeof w) == 0);
    /* saved again and loaded back: the same state */
    REQUIRE(rh_checkpoint_save(s, NULL, out_path, &md, why, sizeof why) == 0);
    rh_sim *t = NULL;
    rh_ckpt_meta md2;
    rc = load(&t, out_path, &md2, why, sizeof why);
    if (rc != 0) fprintf(stderr, "loading what was saved: %s\n", why);
    REQUIRE(rc == 0);
    REQUIRE(t->n == s->n && t->L == s->L && t->step == s->step);
    REQUIRE(memcmp(t->x, s->x, (size_t)s->n * sizeof *s->x) == 0);
    REQUIRE(memcmp(t->vx, s->vx, (size_t)s->n * sizeof *s->vx) == 0);
    REQUIRE(t->nl.npairs == s->nl.npairs);
    unlink(out_path);
    rh_sim_free(t);
    rh_ckpt_meta_free(&md2);
    rh_sim_free(s);
    rh_ckpt_meta_free(&md);
    REQUIRE(H5Fget_obj_count((hid_t)H5F_OBJ_ALL, H5F_OBJ_ALL) == 0);
    return 0;
}
