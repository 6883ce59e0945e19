#!/usr/bin/python3
"""h5md-flat: a rheod recording rewritten in the flat, 3-D form that MDAnalysis reads.

    h5md-flat.py [--no-units] [--lz LZ] RECORDING.h5 [OUT.h5md]

rheod records in H5MD 1.1 as it is (docs/files.md): 2-D, a sheared box as the edges
matrix, rheod's reduced units, observables in nested groups, fixed-length strings.
MDAnalysis's H5MD reader (Debian's python3-mdanalysis 2.4) takes only 3-D boxes, only the
units it has in its table, given as str (h5py gives fixed-length strings as bytes), finds
a file without a topology only in particles/trajectory, and reads every observables/<name>
as a group with a `value`.  This writes what it takes:

- particles/trajectory: position, image and velocity padded to 3-D (z = 0), the box as a
  3 x 3 edges matrix per frame, [[L, 0, 0], [offset, L, 0], [0, 0, LZ]] (LZ: --lz, default
  1 d, one monolayer of disks), boundary periodic in x, y and z; species, mass, radius and
  angular_velocity copied.  Frames are the recording's complete samples (the length of
  `step`: after a crash a `value` may be longer).
- units: MDAnalysis knows no reduced units, so lengths are labelled "Angstrom", times
  "ps", velocities "Angstrom ps-1": its own units, which it then leaves unconverted: the
  numbers stay in d and tau (each such dataset keeps rheod's unit as `rheod_unit`).
  --no-units writes no unit labels (then open it with convert_units=False).
- observables flattened: observables/energy/kinetic becomes observables/energy_kinetic.
- parameters and rheod's own group copied; every string attribute variable-length.

Needs h5py and numpy (Debian: python3-h5py, python3-numpy).  Reads the recording as an
SWMR reader, so a recording being written or left by a killed daemon converts too.
Exit status 0, 1 on a file it cannot read or write, 2 on bad arguments.
"""

import argparse
import os
import sys

try:
    import h5py
    import numpy as np
except ImportError as e:  # pragma: no cover
    sys.stderr.write("h5md-flat: needs h5py and numpy (Debian: apt-get install python3-h5py "
                     "python3-numpy): %s\n" % e)
    sys.exit(1)

CHUNK = 256  # frames converted at a time (bounded memory for long recordings)


def text(v):
    """An attribute's value as str (fixed-length strings come back as bytes)."""
    if isinstance(v, bytes):
        return v.decode("ascii", "replace")
    if isinstance(v, np.ndarray) and v.dtype.kind in "SO":
        return [text(x) for x in v.tolist()]
    return v


def copy_attrs(src, dst):
    """Every attribute of src onto dst, strings as variable-length str."""
    for k, v in src.attrs.items():
        dst.attrs[k] = text(v)


def open_recording(path):
    try:
        return h5py.File(path, "r", libver="latest", swmr=True)
    except (OSError, ValueError):
        return h5py.File(path, "r")  # a plain-mode (earliest format) recording


def series(out, name, shape, dtype, step, time):
    """An H5MD time-dependent element `name` with a [0][shape...] extensible value and
    step/time hard-linked to the shared ones."""
    g = out.require_group(name)
    v = g.create_dataset("value", shape=(0,) + shape, maxshape=(None,) + shape, dtype=dtype,
                         chunks=(1,) + shape if shape else (1024,))
    g["step"] = step
    g["time"] = time
    return v


def convert(src, dst, units, lz):
    f = open_recording(src)
    pa = f["particles/all"]
    have = [k for k in ("position", "velocity") if k in pa]
    if not have:
        raise ValueError("it holds no positions or velocities (recorded without "
                         "what=positions or velocities): MDAnalysis needs one of them")
    first = pa[have[0]]
    T = first["step"].shape[0]
    N = first["value"].shape[1]
    tmp = dst + ".tmp.%d" % os.getpid()
    out = h5py.File(tmp, "w")
    try:
        h = out.create_group("h5md")
        h.attrs["version"] = np.array([1, 1], dtype=np.int32)
        a = h.create_group("author")
        a.attrs["name"] = text(f["h5md/author"].attrs.get("name", b"unknown"))
        c = h.create_group("creator")
        c.attrs["name"] = "rheod h5md-flat"
        c.attrs["version"] = text(f["h5md/creator"].attrs.get("version", b""))
        tr = out.create_group("particles/trajectory")
        # the shared step and time (H5MD: box and image must share position's)
        pg = tr.create_group(have[0])
        step = pg.create_dataset("step", data=first["step"][:T], maxshape=(None,))
        time = pg.create_dataset("time", data=first["time"][:T], maxshape=(None,))
        if units:
            time.attrs["unit"] = "ps"
            time.attrs["rheod_unit"] = "tau"

        box = tr.create_group("box")
        box.attrs["dimension"] = np.int32(3)
        box.attrs["boundary"] = ["periodic", "periodic", "periodic"]
        box.attrs["description"] = (
            "rheod's 2-D sheared box padded to 3-D: rows (L, 0, 0), (offset, L, 0), "
            "(0, 0, %g); z is not a dimension of the model" % lz)
        edges = series(out, "particles/trajectory/box/edges", (3, 3), "f8", step, time)
        el = {}
        for name in ("position", "image", "velocity"):
            if name not in pa:
                continue
            dtype = "i4" if name == "image" else "f8"
            if name == have[0]:
                v = pg.create_dataset("value", shape=(0, N, 3), maxshape=(None, N, 3),
                                      dtype=dtype, chunks=(1, N, 3))
            else:
                v = series(out, "particles/trajectory/" + name, (N, 3), dtype, step, time)
            u = text(pa[name + "/value"].attrs.get("unit", b""))
            if u:
                v.attrs["rheod_unit"] = u
                if units:
                    v.attrs["unit"] = {"d": "Angstrom", "d tau-1": "Angstrom ps-1"}[u]
            el[name] = v
        if units:
            edges.attrs["unit"] = "Angstrom"
        edges.attrs["rheod_unit"] = "d"
        for name in ("species", "mass", "radius"):
            if name in pa:
                d = tr.create_dataset(name, data=pa[name][:])
                copy_attrs(pa[name], d)
        if "angular_velocity" in pa:
            w = series(out, "particles/trajectory/angular_velocity", (N,), "f8", step, time)
            copy_attrs(pa["angular_velocity/value"], w)
        else:
            w = None

        # observables, flattened: every group with a `value` below observables/
        obs = []

        def find(name, o):
            if isinstance(o, h5py.Group) and "value" in o:
                obs.append(name)
        f["observables"].visititems(find)
        ov = {}
        for name in obs:
            s = f["observables/" + name + "/value"]
            flat = name.replace("/", "_")
            v = series(out, "observables/" + flat, s.shape[1:], s.dtype, step, time)
            copy_attrs(s, v)
            desc = f["observables/" + name].attrs.get("description")
            if desc is not None:
                out["observables/" + flat].attrs["description"] = text(desc)
            ov[name] = v

        for t0 in range(0, T, CHUNK):
            t1 = min(T, t0 + CHUNK)
            k = t1 - t0
            e2 = pa["box/edges/value"][t0:t1]
            e3 = np.zeros((k, 3, 3))
            e3[:, :2, :2] = e2
            e3[:, 2, 2] = lz
            edges.resize(t1, axis=0)
            edges[t0:t1] = e3
            for name, v in el.items():
                x = pa[name + "/value"][t0:t1]
                x3 = np.zeros((k, N, 3), dtype=v.dtype)
                x3[:, :, :2] = x
                v.resize(t1, axis=0)
                v[t0:t1] = x3
            if w is not None:
                w.resize(t1, axis=0)
                w[t0:t1] = pa["angular_velocity/value"][t0:t1]
            for name, v in ov.items():
                v.resize(t1, axis=0)
                v[t0:t1] = f["observables/" + name + "/value"][t0:t1]

        for name in ("parameters", "rheod"):
            if name in f:
                g = out.create_group(name)
                copy_attrs(f[name], g)

                def copy(n, o, g=g):
                    if isinstance(o, h5py.Dataset):
                        d = g.create_dataset(n, data=o[()])
                        copy_attrs(o, d)
                f[name].visititems(copy)
        out["rheod"].attrs["converted_from"] = os.path.basename(src)
        out.close()
        os.replace(tmp, dst)
    except BaseException:
        out.close()
        os.unlink(tmp)
        raise
    finally:
        f.close()
    return T, N


def main(argv):
    p = argparse.ArgumentParser(prog="h5md-flat.py",
                                description="rewrite a rheod recording in the flat 3-D H5MD "
                                            "form MDAnalysis reads")
    p.add_argument("recording")
    p.add_argument("out", nargs="?", help="default: the recording's name with .h5md")
    p.add_argument("--no-units", action="store_true",
                   help="no unit labels (open with MDAnalysis's convert_units=False)")
    p.add_argument("--lz", type=float, default=1.0,
                   help="the box's height in z, in d (default 1)")
    a = p.parse_args(argv)
    if not a.lz > 0:
        p.error("--lz must be positive")
    out = a.out or os.path.splitext(a.recording)[0] + ".h5md"
    if os.path.abspath(out) == os.path.abspath(a.recording):
        p.error("the output would replace the recording")
    try:
        T, N = convert(a.recording, out, not a.no_units, a.lz)
    except (OSError, KeyError, ValueError) as e:
        sys.stderr.write("h5md-flat: %s: %s\n" % (a.recording, e))
        return 1
    print("%s: %d frames of %d disks" % (out, T, N))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
