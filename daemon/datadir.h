/* The data directory: where the daemon reads and writes files (recordings, checkpoints,
 * LAMMPS data files) on behalf of a client.
 *
 * A client names a file relative to the data directory; it may name subdirectories
 * ("runs/a.h5") but can never reach outside: absolute names, ".." components, empty names,
 * control characters and symbolic links are refused (docs/files.md, "Names").  The check
 * looks at what exists when it runs (lstat/realpath); a hostile local user who can change
 * the data directory concurrently is out of scope (no openat-based walk). */
#ifndef RH_DATADIR_H
#define RH_DATADIR_H

#include <stddef.h>

#define RH_DATADIR_NAME_MAX 1024 /* bytes of a client's file name */

/* Resolves the client name `name` inside `datadir` into out[outlen]: the real path of the
 * data directory, "/", and the name with "." and empty components removed.
 * Returns 0; RH_EPERM (with a message in why) when the name breaks the rules:
 *   - empty, longer than RH_DATADIR_NAME_MAX, a component longer than NAME_MAX;
 *   - absolute ("/..."), or ending in "/" (it must name a file);
 *   - a ".." component anywhere;
 *   - a byte below 0x20 or 0x7f (control characters);
 *   - an existing component that is a symbolic link leading out of the data directory,
 *     or an existing final component that is a symbolic link at all;
 *   - an existing intermediate component that is not a directory.
 * RH_ESTATE when datadir is NULL or empty (no data directory configured), RH_EIO when the
 * data directory cannot be resolved (does not exist, not a directory), RH_EINVAL when out
 * is too small for the result. */
int rh_datadir_resolve(const char *datadir, const char *name, char *out, size_t outlen, char *why,
                       size_t whylen);

#endif
