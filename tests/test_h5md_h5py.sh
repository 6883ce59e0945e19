# A recording made through the daemon, read with h5py (Debian's python3-h5py) as a generic
# H5MD reader would: the box's tilt is the Lees-Edwards offset in every frame, the string
# attributes are what H5MD 1.1 prescribes, species matches the radii, and position +
# image . edges rebuilds continuous trajectories although the offset wraps and disks cross
# the sheared boundary.  Skipped (77) where python3-h5py cannot be had.
source "$(dirname "$0")/daemon_lib.sh"
source "$(dirname "$0")/h5md_lib.sh"
dl_init test_h5md_h5py "$1"

if ! h5_need h5py python3-h5py || ! h5_need numpy python3-numpy; then
    echo "skip: $H5_WHY"
    exit 77
fi

dl_check "daemon starts" dl_start || dl_finish
h5_record sheared.h5
dl_stop

out=$("$H5_PY" - "$DL_TMP/data/sheared.h5" << 'EOF' 2>&1
import sys
import h5py
import numpy as np

f = h5py.File(sys.argv[1], "r")
ok = True


def check(cond, what):
    global ok
    print(("ok   " if cond else "FAIL ") + what)
    ok = ok and bool(cond)


T = f["particles/all/position/step"].shape[0]
box = f["particles/all/box"]
edges = f["particles/all/box/edges/value"][:T]
off = f["observables/lees_edwards_offset/value"][:T]
L = edges[:, 0, 0]
check(box.attrs["dimension"] == 2 and list(box.attrs["boundary"]) == [b"periodic", b"periodic"],
      "box: dimension 2, boundary periodic periodic")
check(edges.shape == (T, 2, 2), "edges/value is [T][2][2] (T = %d): a matrix per frame" % T)
check(np.array_equal(edges[:, 1, 0], off) and np.all(edges[:, 0, 1] == 0)
      and np.array_equal(edges[:, 1, 1], L),
      "edges[t] = [[L, 0], [offset(t), L]]: the tilt equals the Lees-Edwards offset in every frame")
check(off.max() > 0.8 * L[0] and np.any(np.diff(off) < 0),
      "the offset went round the box during the recording (max %.3f of L = %.3f, and wrapped)"
      % (off.max(), L[0]))
same = all(f[g + "/step"].id == f["particles/all/position/step"].id or
           np.array_equal(f[g + "/step"][:], f["particles/all/position/step"][:])
           for g in ("particles/all/box/edges", "particles/all/image"))
check(same, "box/edges and image share position's step")

# string attributes: H5MD 1.1 and its units module prescribe scalar fixed-length strings
strs = []
f.visititems(lambda name, obj: strs.extend(
    (name, k, obj.attrs.get_id(k)) for k in obj.attrs
    if obj.attrs.get_id(k).dtype.kind in "SOU"))
units = [(n, k, a) for n, k, a in strs if k == "unit"]
fixed = [h5py.check_string_dtype(a.dtype) for n, k, a in strs]
check(len(units) >= 20 and all(s is not None and s.length is not None and s.encoding == "ascii"
                               for s in fixed),
      "all %d string attributes (%d units) are fixed-length ASCII strings"
      % (len(strs), len(units)))
u = {n: f[n].attrs["unit"].decode() for n in ("parameters/dt", "parameters/zeta", "parameters/gn",
                                              "observables/energy/kinetic/value",
                                              "particles/all/velocity/value")}
check(u == {"parameters/dt": "tau", "parameters/zeta": "k_n tau", "parameters/gn": "k_n tau",
            "observables/energy/kinetic/value": "k_n d+2",
            "particles/all/velocity/value": "d tau-1"}, "units: %s" % u)

# species: two values, matching the two radii
rad = f["particles/all/radius"][:]
sp = f["particles/all/species"][:]
check(sorted(set(sp.tolist())) == [0, 1] and np.all(rad[sp == 0] == rad.min())
      and np.all(rad[sp == 1] == rad.max()) and rad.min() < rad.max(),
      "species: 0 for the %d disks of radius %.2f, 1 for the %d of radius %.2f"
      % ((sp == 0).sum(), rad.min(), (sp == 1).sum(), rad.max()))

# unwrapped trajectories: u = r + ix a + iy b, with a, b the rows of edges
pos = f["particles/all/position/value"][:T]
img = f["particles/all/image/value"][:T]
check(np.issubdtype(img.dtype, np.integer) and img.shape == pos.shape,
      "image/value: integers, [T][N][2]")
unw = pos + np.einsum("tnk,tkd->tnd", img.astype(float), edges)
step_w = np.abs(np.diff(pos, axis=0)).max()
step_u = np.abs(np.diff(unw, axis=0)).max()
crossed_y = int((img[-1, :, 1] != 0).sum())
check(step_w > 0.5 * L[0] and crossed_y > 0,
      "the wrapped positions jump (by up to %.2f): %d disks ended in another image along y"
      % (step_w, crossed_y))
check(step_u < 0.5, "unwrapped positions move at most %.3f d between frames" % step_u)
# and they follow the flow: each frame's mean x displacement against gdot <y> dt
gdot = f["observables/shear_rate/value"][:T]
t = f["particles/all/position/time"][:T]
dx = np.diff(unw[:, :, 0], axis=0)
want = (gdot[1:] * np.diff(t))[:, None] * 0.5 * (unw[1:, :, 1] + unw[:-1, :, 1])
resid = np.abs(dx - want).mean()
check(resid < 0.05, "unwrapped x moves with the flow gdot y: mean deviation %.4f d a frame" % resid)
sys.exit(0 if ok else 1)
EOF
)
rc=$?
echo "$out"
DL_PASS=$((DL_PASS + $(grep -c '^ok ' <<< "$out")))
DL_FAIL=$((DL_FAIL + $(grep -c '^FAIL ' <<< "$out")))
dl_check "the h5py reader ran to the end" test "$rc" = 0
dl_finish
