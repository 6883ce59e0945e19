/* Checkpoints: the complete state of a sample (and its statistics) in one HDF5 file, so
 * that a loaded sample continues bit for bit as the saved one would have.  Layout in
 * docs/files.md.
 *
 * A checkpoint is written to "PATH.tmp.<pid>", fsync'ed and renamed over PATH: it is either
 * complete or absent.  A checkpoint is read back on the machine kind that wrote it (same
 * byte order and type sizes); a foreign, damaged (truncated, bytes changed: a 64-bit
 * FNV-1a checksum covers all of the content) or newer-format file is refused; files of an
 * older format load (format 1 has no switch detector: have_switch = 0).
 *
 * A save, and the first reading of a file to load, run in a child process (isolate.h):
 * HDF5's state after a failed write, or after a damaged file, stays there. */
#ifndef RH_CHECKPOINT_H
#define RH_CHECKPOINT_H

#include <stddef.h>

#include "measure.h"
#include "sim.h"
#include "switch.h"

/* Version 2 added /meta/switch.  The version changed because a format-1 reader does not
 * know the group: its checksum would not match and it would call a good file corrupted,
 * where now it says "written by a newer rheod".  Version 3 added the parameter `spring`;
 * files of versions 1-2 load with its default (rotate: what rheod did before).  Version 4
 * added the motor's direction and stress scale (programme/ctrl.dir, ctrl.ref: the motor that
 * reverses); files of versions 1-3 were written by a motor that only turned forward and
 * load with dir = +1 and the scale its programme start would have set. */
#define RH_CKPT_FORMAT  "rheod_checkpoint"
#define RH_CKPT_VERSION 4

/* What the daemon keeps beside the sample. */
typedef struct rh_ckpt_meta {
    char version[32]; /* load: RHEOD_VERSION of the writer (save always writes its own) */
    char state[256];  /* daemon state words, free text, e.g. "running rate=0.001" */
    char *log;        /* the session's command log, NUL-terminated text of any length;
                       * save: may be NULL; load: malloc'd, release with rh_ckpt_meta_free */
    long created;     /* load: seconds since the epoch of the save (save writes the time) */
    int have_switch;  /* sw is stored (save) / was stored (load: 0 for a file without one) */
    rh_switch sw;     /* the daemon's switching detector, as it is (off included) */
} rh_ckpt_meta;

/* Frees meta->log (and sets it NULL). */
void rh_ckpt_meta_free(rh_ckpt_meta *meta);

/* Saves the prepared sample s, statistics m (may be NULL) and meta (may be NULL) to path.
 * Returns 0, RH_ESTATE (s is not prepared), RH_EIO (why says what failed; no file is left
 * behind and an existing path is untouched), RH_ENOMEM. */
int rh_checkpoint_save(const rh_sim *s, const rh_meas *m, const char *path,
                       const rh_ckpt_meta *meta, char *why, size_t whylen);

/* Loads path into a NEW sample: *s is set only on success (the caller frees it with
 * rh_sim_free).  m (may be NULL) gets the saved statistics (reset when the checkpoint holds
 * none) and meta_out (may be NULL) the metadata, again only on success.  On any failure
 * nothing the caller passed is changed.  Returns 0, RH_EIO for a file that is not a
 * complete checkpoint of this format (missing, a directory, not HDF5, truncated, corrupted,
 * foreign, newer format, inconsistent; why says which), RH_ENOMEM. */
int rh_checkpoint_load(rh_sim **s, rh_meas *m, const char *path, rh_ckpt_meta *meta_out, char *why,
                       size_t whylen);

/* rh_checkpoint_load without the child process: the file is read by this process's HDF5
 * only (what the fuzzer drives; a damaged file may leak inside HDF5 or crash it). */
int rh_checkpoint__load_here(rh_sim **s, rh_meas *m, const char *path, rh_ckpt_meta *meta_out,
                             char *why, size_t whylen);

/* For tests: save in an older format_version (1 .. RH_CKPT_VERSION; 1 leaves out the
 * switch detector whatever meta says, 1-2 the parameter spring, refused with RH_EIO when it
 * is not rotate), exactly as an older rheod wrote it.  RH_ERANGE for
 * another version, otherwise as rh_checkpoint_save. */
int rh_checkpoint__save_format(const rh_sim *s, const rh_meas *m, const char *path,
                               const rh_ckpt_meta *meta, int format_version, char *why,
                               size_t whylen);

#endif
