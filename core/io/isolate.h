/* A piece of file work run in a child process, so that what goes wrong inside a library
 * stays there.
 *
 * HDF5 1.10 does not recover from a failed write: after a write error (a full disk, the
 * file size limit) the dataset and the file can no longer be closed, a second H5Fclose
 * crashes, and the library crashes at exit.  And it leaks an object header on every damaged
 * one it meets (a checksum that fails).  Neither can be repaired from outside, so a save,
 * and the first reading of a checkpoint, run in a forked child: the child writes (or reads)
 * with the sample's memory shared copy-on-write, sends back its result code and message
 * through a pipe and ends with _exit; whatever state HDF5 is left in ends with it.  The
 * redis way of saving (BGSAVE), here waited for. */
#ifndef RH_ISOLATE_H
#define RH_ISOLATE_H

#include <stddef.h>

/* Runs fn(arg, why, whylen) in a child process and returns its result, with its message in
 * why.  A child that dies (a signal: a crash inside a library) or runs longer than
 * timeout_s seconds (killed; 0 = no limit) gives RH_EIO with why saying so, prefixed by
 * `what` (e.g. "'a.h5' is not a usable checkpoint").  When no child can be made (fork
 * fails), fn runs here.  Call from the one thread that uses HDF5. */
int rh_isolated(int (*fn)(void *arg, char *why, size_t whylen), void *arg, double timeout_s,
                const char *what, char *why, size_t whylen);

#endif
