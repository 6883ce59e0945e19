/* Stale temporary files in the data directory, removed at start (docs/files.md, "Names"). */
#ifndef RHD_SWEEP_H
#define RHD_SWEEP_H

/* Removes, below the data directory data_abs (its real path), every regular file named
 * NAME.tmp.PID (PID decimal: the name save and export-lammps write to before the rename)
 * whose process is not a running rheod, and logs each.  Symbolic links are not followed;
 * nothing else is touched.  Returns the number removed. */
int rhd_sweep_tmp(const char *data_abs);

#endif
