# rheod's sheared states against Debian's LAMMPS (`lmp`, package lammps; installed with
# apt-get when missing and possible, else the test is skipped with exit 77):
#  1. export-lammps FILE input=FILE2 of a sheared sample with friction; lmp runs the input
#     for a few steps; the same file imported into rheod and run as long gives the same
#     shear stress and pressure at every step.
#  2. a file as LAMMPS's write_data writes it after `fix deform` (a square lattice of 100
#     disks sheared past LAMMPS's box flip): import-lammps takes N from it and sets the image
#     offset to the tilt modulo L.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_lammps_lmp "$1"
kv() { dl_kv "$DL_REPLY" "$1"; }

if ! command -v lmp >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "# installing lammps (apt-get) ..."
        DEBIAN_FRONTEND=noninteractive timeout 600 apt-get install -y -qq lammps >/dev/null 2>&1 ||
            { DEBIAN_FRONTEND=noninteractive timeout 300 apt-get update -qq >/dev/null 2>&1 &&
                DEBIAN_FRONTEND=noninteractive timeout 600 apt-get install -y -qq lammps >/dev/null 2>&1; }
    fi
    if ! command -v lmp >/dev/null 2>&1; then
        echo "# skipped: no lmp (Debian package lammps) and it could not be installed"
        exit 77
    fi
fi
STEPS=20
# lmp_series LOG: "step sxy p" of the thermo lines of the input export-lammps writes
lmp_series() {
    awk '$1 == "Step" && $2 == "v_sxy" { on = 1; next }
         on && $1 == "Loop" { on = 0 }
         on && $1 ~ /^[0-9]+$/ && NF == 6 { print $1, $2, $3 }' "$1"
}

dl_check "daemon starts" dl_start || dl_finish
dl_open a

# ---- 1. the input export-lammps writes, run by lmp ----
dl_cmd a "set-n 200"
dl_cmd a "set-param mu=0.5 veval=half arm=granular lees=lammps"
dl_cmd a "prepare"
dl_cmd a "set-rate 0.02"
dl_cmd a "run strain=0.3"
dl_cmd a "wait" 60
dl_cmd a "export-lammps sub/sh.data input=sh.in"
dl_note "$DL_REPLY"
dl_check "export-lammps into a missing folder: err io" dl_prefix "$DL_REPLY" "err io "
dl_check "and no input was written for the data file that is not there" test ! -e "$DL_TMP/data/sh.in"
mkdir -p "$DL_TMP/data/sub"
dl_cmd a "export-lammps sub/sh.data input=sh.in"
dl_note "$DL_REPLY"
dl_check "export-lammps FILE input=FILE2: ok, both named" dl_prefix "$DL_REPLY" "ok file=sub/sh.data input=sh.in "
dl_check "the reply says the springs were dropped (mu=0.5)" test "$(kv springs)" = dropped
dl_check "LAMMPS's conventions set: lammps_differs=none" test "$(kv lammps_differs)" = none
in=$DL_TMP/data/sh.in
dl_check "the input reads the data file by its name from the input's folder" \
    grep -qx "read_data sub/sh.data" "$in"
dl_check "the input says which rheod settings it matches" \
    grep -q "veval=half arm=granular lees=lammps" "$in"
dl_check "the input says the springs are dropped" grep -q "tangential springs: a data file cannot hold them" "$in"
dl_check "no temporary file left" test -z "$(find "$DL_TMP/data" -name '*.tmp.*')"
(cd "$DL_TMP/data" && timeout 120 lmp -in sh.in -var nsteps "$STEPS" -var every 1 -log lmp.log \
    -screen none -nocite >/dev/null 2>&1)
dl_check "lmp runs the input" test $? = 0
lmp_series "$DL_TMP/data/lmp.log" >"$DL_TMP/lmp.txt"
dl_check "lmp printed $((STEPS + 1)) rows" test "$(wc -l <"$DL_TMP/lmp.txt")" = $((STEPS + 1))
# rheod from the same file: import, then the same steps
dl_cmd a "import-lammps sub/sh.data"
dl_check "import-lammps of it" dl_prefix "$DL_REPLY" "ok file=sub/sh.data n=200 "
: >"$DL_TMP/rheod.txt"
for ((k = 1; k <= STEPS; k++)); do
    dl_cmd a "run steps=1"
    dl_cmd a "wait"
    dl_cmd a "get-stress"
    printf '%d %s %s\n' "$k" "$(kv sxy_now)" "$(kv p_now)" >>"$DL_TMP/rheod.txt"
done
# The same state, the same conventions (pair granular = veval=half arm=granular; fix deform
# = lees=lammps; springs from zero and no history update at setup in both): docs/validation.md
# measured 2e-13 of the stress over 300 steps from a zero tilt.  The floor is LAMMPS's 16
# digits and its lamda mapping of the positions (1e-13 L), amplified by the few steps:
# 1e-9 of the stress scale is far above that and far below the convention differences
# this guards (3e-5 per step for veval, 1e-2 for a lost offset or the tilt lag).
cmp=$(awk 'FNR == NR { s[$1] = $2; p[$1] = $3; next }
    ($1 in s) { for (k = 2; k <= 3; k++) { a = (k == 2 ? s[$1] : p[$1]); d = a - $k; d = d < 0 ? -d : d
                    a = a < 0 ? -a : a; if (a > sc) sc = a; if (d > m) m = d }; n++ }
    END { if (n == 0 || sc == 0) print "none"; else printf "%.3g %.3g %d\n", m, sc, n }' \
    "$DL_TMP/lmp.txt" "$DL_TMP/rheod.txt")
dl_note "rheod vs lmp over $STEPS steps: max |d sxy|, |d p|, the stress scale, rows: $cmp"
dl_check "rheod's stress is LAMMPS's at every step (to 1e-9 of its scale: $cmp)" \
    awk -v c="$cmp" -v n="$STEPS" 'BEGIN { split(c, v, " "); exit !(c != "none" && v[3] == n && v[1] <= 1e-9 * v[2]) }'
# other conventions: the input still runs LAMMPS's and says which of the sample's differ
dl_cmd a "set-param veval=predict lees=now"
dl_cmd a "export-lammps d.data input=d.in"
dl_check "with rheod's defaults: lammps_differs=veval,lees" test "$(kv lammps_differs)" = "veval,lees"
dl_check "and the input names them" grep -q "NOT reproduced: the sample has other values of veval,lees" "$DL_TMP/data/d.in"

# ---- 2. LAMMPS's write_data after fix deform ----
cat >"$DL_TMP/data/deform.in" <<'EOF'
units lj
dimension 2
atom_style sphere
boundary p p p
comm_modify vel yes
region box prism 0 12 0 12 -0.5 0.5 0 0 0 units box
create_box 2 box
lattice sq 0.69444444444444442
create_atoms 1 box
set group all diameter 1.0
set group all density/disc 1.0
pair_style granular
pair_coeff * * hooke 1 0.1 tangential linear_history 0.2857142857142857 0 0.5 damping velocity
timestep 0.01
neighbor 0.1 bin
fix integ all nve/sphere disc
fix shear all deform 1 xy erate 0.3 remap v flip yes
fix flat all enforce2d
thermo 100
run 200
write_data deformed.data
EOF
(cd "$DL_TMP/data" && timeout 120 lmp -in deform.in -log deform.log -screen none -nocite >/dev/null 2>&1)
dl_check "lmp shears a lattice with fix deform and writes the data file" test -s "$DL_TMP/data/deformed.data"
tilt=$(awk '$4 == "xy" && $5 == "xz" { print $1 }' "$DL_TMP/data/deformed.data")
dl_note "LAMMPS's tilt after strain 0.6 (flipped at L/2): $tilt"
dl_close a
dl_stop
dl_check "a fresh daemon starts" dl_start || dl_finish
dl_open b
dl_cmd b "import-lammps deformed.data"
dl_note "$DL_REPLY"
dl_check "import-lammps of LAMMPS's file, no set-n before: ok n=100" dl_prefix "$DL_REPLY" "ok file=deformed.data n=100 "
off=$(kv offset)
L=$(kv L)
dl_check "the offset is the tilt modulo L (tilt $tilt, L $L, offset $off)" \
    awk -v t="$tilt" -v o="$off" -v L="$L" 'BEGIN { w = t - L * int(t / L); if (w < 0) w += L; d = w - o
        exit !(t + 0 < 0 && L == 12 && (d < 0 ? -d : d) <= 1e-12 * L && o >= 0 && o < L) }'
dl_cmd b "run steps=10"
dl_cmd b "wait"
dl_check "and it runs on" dl_prefix "$DL_REPLY" "ok finished=1"
dl_close b
dl_stop
dl_finish
