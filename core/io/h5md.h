/* Recording a running sample into an H5MD 1.1 file (HDF5; layout in docs/files.md).
 *
 * Life cycle: rh_h5md_open creates the file and all its datasets, rh_h5md_append is called
 * after every step and keeps a sample when step % every == 0, rh_h5md_close writes what is
 * pending and closes.  Samples are kept in memory and written in batches: a batch goes to
 * the file once flush_every samples are pending or flush_seconds of wall time have passed
 * since the last write (whichever comes first), and on rh_h5md_flush / rh_h5md_close.
 * Between batches the file is not touched at all.
 *
 * Crash guarantee: between batches the file is not touched, so a daemon killed then leaves
 * a file holding every sample up to the last batch, intact (at most flush_seconds of data
 * is lost).  A kill in the middle of a batch (a few milliseconds per second) can damage
 * it, rarely: HDF5 1.10.8 updates its indexes in place.  The file is written in HDF5's SWMR mode,
 * which survived such kills best (docs/files.md has the measurements) and lets readers
 * follow a running recording.  A killed recording still has HDF5's "open for writing" flag
 * set: open it with H5F_ACC_SWMR_READ (h5py: swmr=True), or clear the flag with
 * `h5clear -s FILE` before reading it with tools that do not know SWMR.
 *
 * A recorder belongs to one thread at a time (the simulation thread). */
#ifndef RH_H5MD_H
#define RH_H5MD_H

#include <stddef.h>

#include "sim.h"

typedef struct rh_h5md rh_h5md;

/* What to record (bits of rh_h5md_opts.what).  The strain, the shear rate, the Lees-Edwards
 * image offset and the box (edges: a 2 x 2 matrix whose tilt is the offset) are recorded
 * always; radius, mass and species once. */
enum {
    RH_REC_STRESS = 1 << 0,     /* shear stress, pressure, N1, pressure tensor */
    RH_REC_ENERGY = 1 << 1,     /* kinetic, rotational, elastic, total; power, dissipation */
    RH_REC_POSITIONS = 1 << 2,  /* particles/all/position and image, by tag */
    RH_REC_VELOCITIES = 1 << 3, /* particles/all/velocity and angular_velocity, by tag */
    RH_REC_CONTACTS = 1 << 4,   /* contact count, coordination, sliding fraction */
    RH_REC_ALL = (1 << 5) - 1,
};

typedef struct rh_h5md_opts {
    unsigned what;        /* RH_REC_* bits; 0 means stress|energy */
    long every;           /* keep a sample every `every` steps (>= 1) */
    long flush_every;     /* write a batch after this many samples; 0: by time only */
    double flush_seconds; /* write a batch once this much wall time passed (> 0) */
    int deflate;          /* deflate level of the particle data, 0 (off) .. 9 */
    int overwrite;        /* 0: refuse an existing file; 1: replace it */
    int swmr;             /* 1 (default): SWMR writing, see above; 0: plain HDF5, earliest
                           * file format (opens without h5clear after a kill) */
    const char *author;   /* h5md/author name; NULL or "": $USER, else the login name
                           * of the process's user, else "unknown" */
} rh_h5md_opts;

/* every 100, flush_every 0, flush_seconds 1.0, deflate 2, swmr 1, what stress|energy. */
void rh_h5md_opts_default(rh_h5md_opts *o);

/* Parses "stress,energy,positions,velocities,contacts" (any subset, comma separated, or
 * "all") into RH_REC_* bits.  RH_EINVAL with a message for an unknown word. */
int rh_h5md_parse_what(const char *list, unsigned *what, char *why, size_t whylen);
/* The other way: the words of the bits set in what, comma separated, in buf (len bytes;
 * cut at len - 1), which it returns ("" for none). */
const char *rh_h5md_what_names(unsigned what, char *buf, size_t len);

/* Creates the recording at path for the (prepared) sample s: the whole H5MD tree, the
 * parameters (all of rh_params_table), the particles' radii and masses by tag.  Returns 0,
 * RH_ESTATE (no prepared sample), RH_EINVAL/RH_ERANGE (bad options), RH_EIO (the file
 * exists and overwrite is off, or cannot be created; why says which), RH_ENOMEM. */
int rh_h5md_open(rh_h5md **out, const char *path, const rh_sim *s, const rh_h5md_opts *opts,
                 char *why, size_t whylen);

/* Called after each step: keeps a sample when step % every == 0 (once per step), and
 * writes a batch when one is due.  Returns 0; RH_ESTATE when the sample no longer fits the
 * recording (its N changed, or its step went backwards: a new sample was prepared or
 * loaded; close the recording); RH_EIO when a write failed.  Errors are sticky: once one
 * was returned every later call returns it, and rh_h5md_error says what happened. */
int rh_h5md_append(rh_h5md *r, const rh_sim *s);

/* Writes all pending samples and log lines and flushes the file (H5Fflush).  A no-op when
 * nothing is pending.  Returns 0 or the sticky error. */
int rh_h5md_flush(rh_h5md *r);

/* Keeps one line of the session's command log (stored under rheod/command_log with the
 * step of the last append before it); written with the next batch. */
int rh_h5md_log(rh_h5md *r, const char *line);

/* Writes what is pending, closes the file and frees r (always, also on error).  Returns 0
 * or the first error of the recording; why gets its message. */
int rh_h5md_close(rh_h5md *r, char *why, size_t whylen);
/* rh_h5md_close that also says how many samples the file holds at the end (*in_file): all
 * those kept, unless a write failed (then those of the batches written before). */
int rh_h5md_close_counted(rh_h5md *r, long *in_file, char *why, size_t whylen);

long rh_h5md_samples(const rh_h5md *r); /* samples kept so far */
long rh_h5md_written(const rh_h5md *r); /* of those, already in the file */
const char *rh_h5md_path(const rh_h5md *r);
const char *rh_h5md_error(const rh_h5md *r); /* "" while there was no error */

#ifdef H5_VERS_MAJOR
/* ---- core-internal helpers shared with checkpoint.c (need <hdf5.h> first) ---- */

/* Turns HDF5's automatic error printing off for this thread (callers check every return). */
void rh_h5__quiet(void);
/* The errno of the system call that failed below HDF5, read from HDF5's error stack of the
 * last failed call (its file drivers record it there), or 0. */
int rh_h5__errno(void);
/* A file-access property list: strong close degree, file locking that is skipped where the
 * file system has none; libver bounds [low, LATEST]. */
hid_t rh_h5__fapl(H5F_libver_t low);
/* Writes a scalar string attribute. */
int rh_h5__attr_str(hid_t obj, const char *name, const char *value);
/* Writes one parameter as a scalar dataset `name` in g: double (H5T_IEEE_F64LE), long
 * (H5T_STD_I64LE) or an enum as its name (string), with attributes `unit` (where it has
 * one) and `help`; enums also get `values` ("a|b"). */
int rh_h5__param_write(hid_t g, const rh_param_desc *d, const rh_params *p);
#endif

#endif
