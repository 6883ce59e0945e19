# client/h5md-flat.py, end to end: a recording made through the daemon, converted, read
# with MDAnalysis (Debian's python3-mdanalysis) as `MDAnalysis.Universe(FILE)`: the number
# of disks and frames, positions, the sheared box and the observables equal the
# recording's; --no-units opens with convert_units=False.  Skipped (77) where
# python3-mdanalysis (or python3-h5py) cannot be had.
source "$(dirname "$0")/daemon_lib.sh"
source "$(dirname "$0")/h5md_lib.sh"
dl_init test_h5md_mdanalysis "$1"
FLAT=$(cd "$(dirname "$0")/.." && pwd)/client/h5md-flat.py

if ! h5_need h5py python3-h5py || ! h5_need MDAnalysis python3-mdanalysis; then
    echo "skip: $H5_WHY"
    exit 77
fi

dl_check "daemon starts" dl_start || dl_finish
h5_record sheared.h5
dl_stop

rec=$DL_TMP/data/sheared.h5
"$H5_PY" "$FLAT" "$rec" > "$DL_TMP/flat.txt" 2>&1
dl_check "h5md-flat.py converts the recording: $(cat "$DL_TMP/flat.txt")" \
    test -s "$DL_TMP/data/sheared.h5md"
"$H5_PY" "$FLAT" --no-units "$rec" "$DL_TMP/nounits.h5md" > /dev/null 2>&1
dl_check "h5md-flat.py --no-units" test -s "$DL_TMP/nounits.h5md"
"$H5_PY" "$FLAT" "$rec" "$rec" > "$DL_TMP/same.txt" 2>&1
dl_check "h5md-flat.py refuses to replace the recording (exit 2)" test $? = 2
"$H5_PY" "$FLAT" "$DL_TMP/none.h5" > "$DL_TMP/none.txt" 2>&1
dl_check "h5md-flat.py on a missing file: exit 1 with a message" \
    test $? = 1 -a -n "$(grep -l 'none.h5' "$DL_TMP/none.txt")"

out=$("$H5_PY" -W ignore - "$rec" "$DL_TMP/data/sheared.h5md" "$DL_TMP/nounits.h5md" << 'EOF' 2>&1
import sys
import h5py
import numpy as np
import MDAnalysis as mda

rec, flat, nounits = sys.argv[1:4]
ok = True


def check(cond, what):
    global ok
    print(("ok   " if cond else "FAIL ") + what)
    ok = ok and bool(cond)


f = h5py.File(rec, "r")
T = f["particles/all/position/step"].shape[0]
pos = f["particles/all/position/value"]
N = pos.shape[1]
try:
    mda.Universe.empty(N, trajectory=False).load_new(rec, format="H5MD")
    print("#    MDAnalysis %s reads the 2-D recording itself" % mda.__version__)
except Exception as e:
    print("#    MDAnalysis %s refuses the recording itself: %s: %s"
          % (mda.__version__, type(e).__name__, str(e).splitlines()[0]))

u = mda.Universe(flat)
check(u.atoms.n_atoms == N and u.trajectory.n_frames == T,
      "Universe(converted): %d atoms, %d frames (the recording: %d disks, %d samples)"
      % (u.atoms.n_atoms, u.trajectory.n_frames, N, T))
t, i = T - 3, 17
u.trajectory[t]
p = u.atoms.positions[i]
want = pos[t, i]
check(np.allclose(p[:2], want, rtol=0, atol=1e-5) and p[2] == 0,
      "frame %d, disk %d: position %s, the recording's %s, z = 0" % (t, i, p, want))
L = f["particles/all/box/edges/value"][t, 0, 0]
off = f["observables/lees_edwards_offset/value"][t]
dims = u.dimensions
gamma = np.degrees(np.arccos(off / np.hypot(off, L)))
check(np.allclose(dims[:2], [L, np.hypot(off, L)], rtol=1e-6) and abs(dims[5] - gamma) < 1e-3
      and abs(dims[3] - 90) < 1e-3 and abs(dims[4] - 90) < 1e-3,
      "box at frame %d: %s (L = %.4f, offset = %.4f: gamma %.4f deg)" % (t, dims, L, off, gamma))
check(u.trajectory.ts.time == f["particles/all/position/time"][t].astype(np.float32)
      or abs(u.trajectory.ts.time - f["particles/all/position/time"][t]) < 1e-9,
      "time %.4f tau, unconverted" % u.trajectory.ts.time)
sxy = u.trajectory.ts.data.get("shear_stress")
kin = u.trajectory.ts.data.get("energy_kinetic")
check(sxy == f["observables/shear_stress/value"][t] and
      kin == f["observables/energy/kinetic/value"][t],
      "observables flat in ts.data: shear_stress %s, energy_kinetic %s" % (sxy, kin))
v = u.atoms.velocities[i]
check(np.allclose(v[:2], f["particles/all/velocity/value"][t, i], rtol=0, atol=1e-5) and v[2] == 0,
      "velocity of disk %d: %s" % (i, v))
# MDAnalysis 2.4's minimal topology parser refuses convert_units=False: an empty universe
# of N atoms loads the trajectory instead
u2 = mda.Universe.empty(N, trajectory=False)
u2.load_new(nounits, format="H5MD", convert_units=False)
u2.trajectory[t]
check(u2.trajectory.n_frames == T and np.allclose(u2.atoms.positions[i][:2], want, atol=1e-5),
      "--no-units: Universe.empty(N).load_new(..., convert_units=False) reads the same")
sys.exit(0 if ok else 1)
EOF
)
rc=$?
echo "$out"
DL_PASS=$((DL_PASS + $(grep -c '^ok ' <<< "$out")))
DL_FAIL=$((DL_FAIL + $(grep -c '^FAIL ' <<< "$out")))
dl_check "the MDAnalysis reader ran to the end" test "$rc" = 0
dl_finish
