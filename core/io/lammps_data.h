/* LAMMPS data files (atom_style sphere, 2D), the interchange format with the reference code.
 *
 * core/ does no file I/O except the HDF5 module; this file is the documented exception, kept
 * self-contained, so that a configuration can go to LAMMPS and back (docs/validation.md).
 *
 * Layout written (and the subset read), as LAMMPS 29 Sep 2021 writes it with write_data:
 *
 *     <title line>
 *
 *     N atoms
 *     2 atom types
 *
 *     0 L xlo xhi
 *     0 L ylo yhi
 *     -0.5 0.5 zlo zhi
 *     xy 0 0 xy xz yz            xy = the Lees-Edwards offset mapped into [-L/2, L/2)
 *
 *     Atoms # sphere
 *
 *     id type diameter density x y z [ix iy iz]
 *
 *     Velocities
 *
 *     id vx vy vz wx wy wz
 *
 * Type 1 holds the small disks, type 2 the large ones.  The density column is per SPHERE
 * volume whatever the mass model, as LAMMPS stores it: mass / (4/3 pi R^3), so disc masses
 * pi R^2 rho show as 0.75 rho / R (1.5 and 1.0714... for R = 0.5, 0.7).  Velocities are
 * lab-frame (they include the affine flow); z, vz, wx, wy are zero.  Numbers are written
 * with %.17g, so a write/read round trip is bit for bit.
 *
 * Reading is strict: the header counts, a square box, ids 1..N each once, z = vz = wx = wy
 * = 0, xz = yz = 0, a density column that matches the sample's parameters (mass model and
 * density), and N equal to the sample's n (rh_lammps_atoms tells a caller N first, so that
 * it can make a sample of that size).  A tilted box is a sheared state: the tilt xy is the
 * Lees-Edwards image offset (LAMMPS's image across y is shifted by +xy in x, as rheod's by
 * +offset), reduced modulo Lx into rheod's [0, L) (rh_sim_set_configuration_le); a tilt
 * beyond 64 box lengths is refused.  Pair Coeffs / PairIJ Coeffs sections (what write_data
 * adds for a defined pair style) are skipped; anything else is refused.  Positions are
 * taken relative to (xlo, ylo); image flags are ignored.  Only a regular file is read
 * (opened non-blocking, checked with fstat: a FIFO never blocks the reader), a header
 * claiming more atoms than the file's size can hold is refused before any allocation, and
 * the configuration must pass rh_config_check (sim.h), the check load makes too: phi in
 * its range, positions at most a box length outside the box, radii up to r_large.
 *
 * Tangential springs have no place in a data file: a write drops them (rh_lammps_springs
 * counts what it drops), a read starts every spring at zero, as LAMMPS does. */
#ifndef RH_LAMMPS_DATA_H
#define RH_LAMMPS_DATA_H

#include <stddef.h>

#include "sim.h"

/* Writes the sample's current configuration to path (a temporary file in the same folder,
 * then rename, so readers never see half a file).  RH_ESTATE when the sample is not
 * prepared, RH_EIO when the file cannot be written. */
int rh_lammps_write(const rh_sim *s, const char *path, char *why, size_t whylen);

/* Reads a data file into the sample through rh_sim_set_configuration.  RH_EIO when the file
 * cannot be read or ends early, RH_EINVAL when it is malformed, foreign (another atom style,
 * topology, a tilted or non-square box, a 3D configuration) or disagrees with the sample
 * (atom count, masses), RH_ERANGE from rh_sim_set_configuration (radius beyond r_large,
 * box too small).  On error the sample is unchanged.  The image offset is the file's tilt;
 * time, strain and step restart at zero; the rate stays the sample's. */
int rh_lammps_read(rh_sim *s, const char *path, char *why, size_t whylen);

/* The atom count of a data file's header (the same open and header rules as a read):
 * 0 with *natoms in n's range of the parameter table, RH_EIO / RH_EINVAL as a read, RH_ERANGE
 * for a count outside n's range. */
int rh_lammps_atoms(const char *path, long *natoms, char *why, size_t whylen);

/* The number of non-zero tangential springs of the sample: what a data file drops. */
long rh_lammps_springs(const rh_sim *s);

/* Writes a LAMMPS input script (atomically, as rh_lammps_write) that reads the data file
 * `data` (the name read_data gets, relative to the folder LAMMPS runs in: no blanks, '#',
 * '$' or quotes, else RH_EINVAL) and runs the sample's model and driving: pair granular
 * (hooke kn gn, linear_history kt gt/gn mu, damping velocity), set density[/disc], fix
 * nve/sphere [disc], the drag to the affine flow by fix addforce, fix deform xy erate gdot
 * remap v flip yes, temp/deform pressure printed as sxy and p.  Those are rheod's
 * veval=half arm=granular lees=lammps dashpot=plain coulomb=total spring=rotate with
 * inertia 0.5 (0.4 for mass=sphere's nve/sphere without disc); the sample's settings that
 * differ from these are listed, comma-separated, in differs (empty when none), and named in
 * the script's comments.  RH_ESTATE when the sample is not prepared, RH_EIO when the file
 * cannot be written. */
int rh_lammps_write_input(const rh_sim *s, const char *path, const char *data, char *differs,
                          size_t dlen, char *why, size_t whylen);
/* Whether data may stand unquoted in an input (the check rh_lammps_write_input makes):
 * 0, or RH_EINVAL with why. */
int rh_lammps_input_name_ok(const char *data, char *why, size_t whylen);

#endif
