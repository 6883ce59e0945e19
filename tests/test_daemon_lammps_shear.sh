# A sheared state through a LAMMPS data file and back (issue 18): export-lammps after some
# strain, import-lammps into a fresh daemon that was never told N (a set-n that disagrees
# is overridden), then the positions, the image offset and the next steps' stress compared
# with the original's.  mu=0: a data file holds no tangential springs (with friction the
# import restarts them at zero and the stress dips), which the export reply says
# (springs=dropped) and is checked at the end.  No LAMMPS needed (tests/test_lammps_lmp.sh
# runs the files with lmp).
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_lammps_shear "$1"
kv() { dl_kv "$DL_REPLY" "$1"; }
STEPS=20
CONV="veval=half arm=granular lees=lammps"

# stress_series CONN FILE: STEPS single steps, "sxy_now p_now" of each into FILE
stress_series() {
    : >"$2"
    local k
    for ((k = 0; k < STEPS; k++)); do
        dl_cmd "$1" "run steps=1"
        dl_cmd "$1" "wait"
        dl_cmd "$1" "get-stress"
        printf '%s %s\n' "$(kv sxy_now)" "$(kv p_now)" >>"$2"
    done
}

# ---- the original ----
dl_check "daemon A starts" dl_start || dl_finish
dl_open a
dl_cmd a "set-n 200"
dl_cmd a "set-param mu=0 $CONV"
dl_cmd a "prepare"
dl_cmd a "set-rate 0.02"
dl_cmd a "run strain=0.3"
dl_cmd a "wait" 60
dl_check "A: sheared to strain 0.3" dl_prefix "$DL_REPLY" "ok finished=1"
dl_cmd a "status"
L=$(kv L)
dl_cmd a "export-lammps sh.data"
dl_note "$DL_REPLY"
dl_check "export-lammps of a sheared state: ok, the offset, springs=none at mu=0" \
    dl_prefix "$DL_REPLY" "ok file=sh.data offset="
off_a=$(kv offset)
dl_check "the reply says no springs were dropped at mu=0" test "$(kv springs)" = none
tilt=$(awk '$4 == "xy" && $5 == "xz" { print $1 }' "$DL_TMP/data/sh.data")
dl_check "the file's tilt xy is the offset mapped into [-L/2, L/2) (xy $tilt, offset $off_a)" \
    awk -v t="$tilt" -v o="$off_a" -v L="$L" 'BEGIN { w = o >= L / 2 ? o - L : o; d = t - w
        exit !(t != 0 && (d < 0 ? -d : d) <= 1e-12 * L) }'
stress_series a "$DL_TMP/a.txt"
# friction: the springs cannot go into the file, and the reply says so
dl_cmd a "set-param mu=1"
dl_cmd a "run steps=200"
dl_cmd a "wait" 60
dl_cmd a "export-lammps fr.data"
dl_note "$DL_REPLY"
dl_check "export-lammps with friction: springs=dropped nsprings>0" \
    test "$(kv springs)" = dropped -a "$(kv nsprings)" -gt 0
dl_close a
dl_stop

# ---- a fresh daemon: N from the file, a disagreeing set-n overridden ----
dl_check "daemon B starts" dl_start || dl_finish
dl_open b
dl_cmd b "set-n 50"
dl_cmd b "set-param mu=0 $CONV"
dl_cmd b "set-rate 0.02"
dl_cmd b "import-lammps sh.data"
dl_note "$DL_REPLY"
dl_check "import-lammps of the sheared file: ok, N=200 from the file over set-n 50" \
    dl_prefix "$DL_REPLY" "ok file=sh.data n=200 "
dl_check "the reply names the n it replaced (n_before=50)" test "$(kv n_before)" = 50
off_b=$(kv offset)
dl_check "the offset comes back (A $off_a, B $off_b, to 1e-12 L)" \
    awk -v a="$off_a" -v b="$off_b" -v L="$L" 'BEGIN { d = a - b; exit !((d < 0 ? -d : d) <= 1e-12 * L) }'
dl_cmd b "status"
dl_check "status: n=200 state=ready" dl_prefix "$DL_REPLY" "ok state=ready n=200 "
# positions: B's configuration written again is A's (up to an image in x and round-off)
dl_cmd b "export-lammps back.data"
dl_check "B: export again" dl_prefix "$DL_REPLY" "ok file=back.data"
atoms() { awk '/^Atoms/ { on = 1; next } /^Velocities/ { on = 0 } on && NF >= 7 { print $1, $5, $6, $3 }' "$1" | sort -n; }
atoms "$DL_TMP/data/sh.data" >"$DL_TMP/pa.txt"
atoms "$DL_TMP/data/back.data" >"$DL_TMP/pb.txt"
dpos=$(paste "$DL_TMP/pa.txt" "$DL_TMP/pb.txt" | awk -v L="$L" -v t="$tilt" '
    { if ($1 != $5 || $4 != $8) { bad = 1 }
      dx = $2 - $6; dx -= L * int(dx / L + (dx < 0 ? -0.5 : 0.5)); dy = $3 - $7
      dx = dx < 0 ? -dx : dx; dy = dy < 0 ? -dy : dy
      if (dx > m) m = dx; if (dy > m) m = dy; n++ }
    END { if (bad || n != 200) print "mismatch"; else printf "%.3g\n", m }')
dl_check "positions: the same 200 disks, same radii, to 1e-12 L (max |dr| $dpos)" \
    awk -v d="$dpos" -v L="$L" 'BEGIN { exit !(d != "mismatch" && d + 0 <= 1e-12 * L) }'
stress_series b "$DL_TMP/b.txt"
# the original goes on from the forces of its last step, whose dashpots and drag saw the
# half-step velocity v(t - dt/2) (veval=half); a data file holds v(t) and no forces, so the
# import (as LAMMPS's setup) evaluates them at v(t): the first kick differs by
# O(gamma dt |a| / 2), measured 1e-5 of the stress growing to 2e-5 over 20 steps (with
# rheod's default veval=predict, whose forces saw the predicted v(t), 2e-9:
# tests/test_lammps_data.c).  1e-4 leaves room and still catches a lost offset (1e-2 and
# more) or a wrong velocity frame.
cmp=$(paste "$DL_TMP/a.txt" "$DL_TMP/b.txt" | awk '
    { for (k = 1; k <= 2; k++) { a = $k; b = $(k + 2); d = a - b; d = d < 0 ? -d : d
          s = a < 0 ? -a : a; if (s > sc) sc = s; if (d > m) m = d }
      if ($1 == "" || $3 == "") bad = 1; n++ }
    END { if (bad || n == 0 || sc == 0) print "none"; else printf "%.3g %.3g\n", m, sc }')
dl_note "next $STEPS steps: max |d sxy|, |d p| and the stress scale: $cmp"
dl_check "the next $STEPS steps' stress as the original's (to 1e-4 of its scale: $cmp)" \
    awk -v c="$cmp" 'BEGIN { split(c, v, " "); exit !(c != "none" && v[1] <= 1e-4 * v[2]) }'
# a data file name an input cannot hold unquoted: refused before anything is written
dl_cmd b 'export-lammps a$b.data input=x.in'
dl_check "export-lammps with input= and a '\$' in the data file's name: err bad-argument" \
    dl_prefix "$DL_REPLY" "err bad-argument "
dl_check "and neither file written" test ! -e "$DL_TMP/data/a\$b.data" -a ! -e "$DL_TMP/data/x.in"
dl_cmd b "export-lammps same.data input=same.data"
dl_check "input= naming the data file itself: err bad-argument" dl_prefix "$DL_REPLY" "err bad-argument "
dl_close b
dl_stop

# ---- --max-n bounds the N a file brings ----
dl_check "daemon C starts with --max-n 100" dl_start --max-n 100 || dl_finish
dl_open c
dl_cmd c "status"
n_c=$(kv n)
dl_cmd c "import-lammps sh.data"
dl_check "import-lammps of 200 disks under --max-n 100: err out-of-range" \
    dl_prefix "$DL_REPLY" "err out-of-range "
dl_cmd c "status"
dl_check "and the sample is as it was (n=$n_c, empty)" dl_prefix "$DL_REPLY" "ok state=empty n=$n_c "
dl_close c
dl_stop
dl_finish
