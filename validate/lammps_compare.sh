#!/usr/bin/env bash
# rheod against LAMMPS on the same initial configuration (docs/validation.md).
#
#   validate/lammps_compare.sh [key=value ...]
#
# (a) trajectory: the stress of the first STEPS_A steps, side by side, from one data file
#     read by both codes.  rheod runs with LAMMPS's conventions (veval=half arm=granular,
#     and lees=lammps for fix deform's one-step lag of the box tilt); runs that differ in one
#     convention only (the deform lag, veval, arm) and rheod's defaults are shown for
#     information.  PASS when the run with LAMMPS's conventions (veval=half arm=granular
#     lees=lammps) agrees to TOL_A relative (the largest |difference| over the series divided
#     by the largest |value|).
# (b) steady state: <sigma_xy> and <p> after SKIP strain units, averaged over STRAIN more,
#     with block-average error bars (BLOCKS blocks), for LAMMPS, rheod with LAMMPS's
#     conventions and rheod's defaults (veval=predict, arm=contact, lees=now).  PASS when both rheod means lie within NSIG combined standard errors of
#     LAMMPS's.
#
# keys (defaults in brackets):
#   n [1000] phi [0.80] gdot [1e-3] seed [7]           the sample
#   steps_a [300] every_a [10] tol_a [1e-8]             part (a)
#   skip [2] strain [10] every_b [100] blocks [10] nsig [3]   part (b), strains in units of 1
#   parts [ab]  np [1] (LAMMPS MPI ranks)  work [a new temporary folder]  keep [0]
#   bin [build/bin/rheod-validate]
# Any other key=value is passed to rheod-validate as a model parameter (kn, gn, mu, zeta,
# dt, skin, ...) and written into the LAMMPS input with the same value.
# Exit status: 0 all PASS, 1 a FAIL, 2 could not run.
set -euo pipefail
# the whole script is one compound command: bash parses it before running it, so editing
# the file during a run cannot derail the run
{

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/.." && pwd)

n=1000 phi=0.80 gdot=1e-3 seed=7
steps_a=300 every_a=10 tol_a=1e-8
skip=2 strain=10 every_b=100 blocks=10 nsig=3
parts=ab np=1 work="" keep=0 bin=""
model=()
for kv in "$@"; do
    case "$kv" in
    -h | --help)
        sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'
        exit 0
        ;;
    *=*) ;;
    *)
        echo "lammps_compare: arguments are key=value (see --help)" >&2
        exit 2
        ;;
    esac
    k=${kv%%=*} v=${kv#*=}
    case "$k" in
    n | phi | gdot | seed | steps_a | every_a | tol_a | skip | strain | every_b | blocks | nsig | parts | np | work | keep | bin)
        printf -v "$k" '%s' "$v"
        ;;
    mass | dashpot | arm | coulomb | inertia | veval)
        echo "lammps_compare: $k is fixed by the LAMMPS styles used (pair granular, nve/sphere disc)" >&2
        exit 2
        ;;
    *) model+=("$kv") ;;
    esac
done

say() { printf '%s\n' "$*"; }
die() {
    printf 'lammps_compare: %s\n' "$*" >&2
    exit 2
}

# ---- tools -------------------------------------------------------------------------------
install_pkg() { # $1 = command, $2 = Debian package
    command -v "$1" >/dev/null 2>&1 && return 0
    say "installing $2 (apt-get, non-interactive) ..."
    local sudo=""
    [ "$(id -u)" = 0 ] || sudo="sudo -n"
    { $sudo env DEBIAN_FRONTEND=noninteractive apt-get update -qq >/dev/null &&
        $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$2" >/dev/null; } ||
        die "could not install $2; install it and rerun"
    command -v "$1" >/dev/null 2>&1 || die "$2 installed but no $1 on PATH"
}
install_pkg lmp lammps
mpi=()
if [ "$np" != 1 ]; then
    install_pkg mpirun openmpi-bin
    mpi=(mpirun --allow-run-as-root -np "$np")
fi
[ -n "$bin" ] || bin=$root/build/bin/rheod-validate
[ -x "$bin" ] || die "no rheod-validate: build it (cmake --build build) or give bin=PATH"
if [ -z "$work" ]; then
    work=$(mktemp -d /tmp/rheod-lammps.XXXXXX)
    [ "$keep" = 1 ] || trap 'rm -rf "$work"' EXIT
fi
mkdir -p "$work"
lmpver=$(lmp -h 2>/dev/null | sed -n 's/^Large-scale Atomic\/Molecular Massively Parallel Simulator - //p' | head -1)
say "rheod vs LAMMPS ($lmpver): N=$n phi=$phi gdot=$gdot seed=$seed ${model[*]:-}"
say "work folder: $work"

# ---- the shared initial configuration and the parameters -----------------------------------
"$bin" prepare out="$work/init.data" n="$n" phi="$phi" seed="$seed" gdot="$gdot" "${model[@]}" 2>"$work/prepare.err" ||
    die "rheod-validate prepare failed: $(cat "$work/prepare.err")"
# LAMMPS's pair granular takes the contact point R - delta/2 as the torque arm but the full
# radii in the slip velocity: rheod's arm=granular; a core without that value (before
# 7d21070) had exactly this mix as arm=contact, its default.
lconv=(veval=half arm=granular)
"$bin" run data="$work/init.data" gdot="$gdot" steps=0 "${lconv[@]}" "${model[@]}" >"$work/params.txt" 2>/dev/null || {
    lconv=(veval=half)
    "$bin" run data="$work/init.data" gdot="$gdot" steps=0 "${lconv[@]}" "${model[@]}" >"$work/params.txt" ||
        die "rheod-validate could not read its own data file"
}
param() { sed -n '1s/.* '"$1"'=\([^ ]*\).*/\1/p' "$work/params.txt"; }
defarm=$("$bin" run data="$work/init.data" steps=0 "${model[@]}" | sed -n '1s/.* arm=\([^ ]*\).*/\1/p')
kn=$(param kn) gn=$(param gn) kt=$(param kt) gt=$(param gt) mu=$(param mu) zeta=$(param zeta)
dt=$(param dt) skin=$(param skin) density=$(param density)
for c in "mass disc" "dashpot plain" "coulomb total" "inertia 0.5"; do
    read -r -a kvpair <<<"$c"
    set -- "${kvpair[@]}"
    [ "$(param "$1")" = "$2" ] || die "$1=$(param "$1"): LAMMPS's pair granular + nve/sphere disc need $1=$2"
done
# pair granular's tangential damping is xgammat times the normal one (gamma_n, velocity model)
xgt=$(awk -v gt="$gt" -v gn="$gn" 'BEGIN { if (gt == 0) print 0; else if (gn > 0) printf "%.17g\n", gt / gn; else print "x" }')
[ "$xgt" != x ] || die "gt > 0 with gn = 0 has no pair granular equivalent"

lammps_input() { # $1 data file, $2 steps, $3 thermo interval
    cat <<EOF
# written by validate/lammps_compare.sh: the rheod model in LAMMPS (docs/validation.md)
units lj
dimension 2
atom_style sphere
boundary p p p
comm_modify vel yes
atom_modify sort 0 0
read_data $1
# disc masses pi R^2 rho exactly (the data file holds them per sphere volume)
set group all density/disc $density
pair_style granular
pair_coeff * * hooke $kn $gn tangential linear_history $kt $xgt $mu damping velocity
timestep $dt
neighbor $skin bin
neigh_modify delay 0 every 1 check yes
fix integ all nve/sphere disc
# drag to the affine flow v_x = gdot (y - ylo)
variable dragx atom -$zeta*(vx-$gdot*(y-ylo))
variable dragy atom -$zeta*vy
fix drag all addforce v_dragx v_dragy 0.0
fix shear all deform 1 xy erate $gdot remap v flip yes
fix flat all enforce2d
compute tdef all temp/deform
compute P all pressure tdef
thermo_style custom step c_P[1] c_P[2] c_P[4]
thermo_modify format float %.17g norm no
thermo $3
run $2
EOF
}
# LAMMPS log -> "step sxy p" (sigma_xy = -P_xy, p = (P_xx + P_yy)/2)
lmp_series() {
    awk '$1 == "Step" { on = 1; next }
         on && $1 == "Loop" { on = 0 }
         on && $1 ~ /^[0-9]+$/ && NF == 4 { printf "%s %.17g %.17g\n", $1, -$4, 0.5 * ($2 + $3) }' "$1"
}
rv_series() { awk '!/^#/ && NF >= 4 { print $1, $3, $4 }' "$1"; }
run_lammps() { # $1 input, $2 log
    "${mpi[@]}" lmp -in "$1" -log "$2" -screen none -nocite >/dev/null 2>&1 ||
        die "LAMMPS failed, see $2: $(grep -m1 ERROR "$2" 2>/dev/null || true)"
}

fails=0
summary=()

# ---- (a) trajectory -----------------------------------------------------------------------
if [[ $parts == *a* ]]; then
    say ""
    say "== (a) stress of the first $steps_a steps (dt=$dt), same initial configuration"
    lammps_input "$work/init.data" "$steps_a" "$every_a" >"$work/a.in"
    run_lammps "$work/a.in" "$work/a.log"
    lmp_series "$work/a.log" >"$work/a_lammps.txt"
    ra() { "$bin" run data="$work/init.data" gdot="$gdot" steps="$steps_a" every="$every_a" "$@" "${model[@]}"; }
    ra "${lconv[@]}" lees=lammps >"$work/a_emul.txt"
    ra "${lconv[@]}" >"$work/a_half.txt"
    ra "${lconv[@]}" veval=predict lees=lammps >"$work/a_pemul.txt"
    ra veval=half lees=lammps >"$work/a_aemul.txt"
    ra >"$work/a_predict.txt"
    for v in emul half predict pemul aemul; do rv_series "$work/a_$v.txt" >"$work/a_$v.series"; done
    [ -s "$work/a_lammps.txt" ] || die "no thermo output in $work/a.log"
    # side by side: LAMMPS and rheod with LAMMPS's conventions
    awk 'FNR == NR { s[$1] = $2; p[$1] = $3; next }
         ($1 in s) { n++; st[n] = $1; a[n] = s[$1]; b[n] = $2; c[n] = p[$1]; d[n] = $3
                     if ((a[n] < 0 ? -a[n] : a[n]) > ms) ms = (a[n] < 0 ? -a[n] : a[n])
                     if ((c[n] < 0 ? -c[n] : c[n]) > mp) mp = (c[n] < 0 ? -c[n] : c[n]) }
         END { printf "%6s %24s %24s %9s %24s %24s %9s\n", "step", "sxy LAMMPS", "sxy rheod", "rel", "p LAMMPS", "p rheod", "rel"
               for (i = 1; i <= n; i++) {
                   ds = a[i] - b[i]; dp = c[i] - d[i]
                   printf "%6d %24.17g %24.17g %9.2e %24.17g %24.17g %9.2e\n", st[i], a[i], b[i], (ds < 0 ? -ds : ds) / ms, c[i], d[i], (dp < 0 ? -dp : dp) / mp } }' \
        "$work/a_lammps.txt" "$work/a_emul.series"
    maxrel() { # $1 rheod series -> "max_rel_sxy max_rel_p rows"
        awk 'FNR == NR { s[$1] = $2; p[$1] = $3; next }
             ($1 in s) { n++; x = s[$1] - $2; y = p[$1] - $3; x = x < 0 ? -x : x; y = y < 0 ? -y : y
                         if (x > dx) dx = x; if (y > dy) dy = y
                         u = s[$1] < 0 ? -s[$1] : s[$1]; w = p[$1] < 0 ? -p[$1] : p[$1]
                         if (u > ms) ms = u; if (w > mp) mp = w }
             END { printf "%.3e %.3e %d\n", (ms > 0 ? dx / ms : 0), (mp > 0 ? dy / mp : 0), n }' "$work/a_lammps.txt" "$1"
    }
    read -r es ep er <<<"$(maxrel "$work/a_emul.series")"
    read -r hs hp _ <<<"$(maxrel "$work/a_half.series")"
    read -r ps pp _ <<<"$(maxrel "$work/a_predict.series")"
    read -r qs qp _ <<<"$(maxrel "$work/a_pemul.series")"
    read -r as ap _ <<<"$(maxrel "$work/a_aemul.series")"
    say ""
    say "max |difference| / max |LAMMPS value| over $er rows (steps 0..$steps_a):"
    say "  rheod ${lconv[*]} lees=lammps (identical conventions):  sxy $es  p $ep"
    say "  rheod ${lconv[*]}, lees=now (only the deform lag differs): sxy $hs  p $hp"
    say "  rheod veval=predict, lees=lammps (only veval differs):      sxy $qs  p $qp"
    [ "${lconv[*]}" = "veval=half" ] ||
        say "  rheod veval=half arm=$defarm lees=lammps (only arm differs):  sxy $as  p $ap"
    say "  rheod defaults (veval=predict arm=$defarm), lees=now:       sxy $ps  p $pp"
    ok=$(awk -v a="$es" -v b="$ep" -v t="$tol_a" -v r="$er" 'BEGIN { print (r > 1 && a <= t && b <= t) ? 1 : 0 }')
    if [ "$ok" = 1 ]; then
        summary+=("PASS (a) trajectory: max rel. difference sxy $es, p $ep <= $tol_a (identical conventions)")
    else
        summary+=("FAIL (a) trajectory: max rel. difference sxy $es, p $ep > $tol_a (identical conventions)")
        fails=$((fails + 1))
    fi
fi

# ---- (b) steady state ---------------------------------------------------------------------
if [[ $parts == *b* ]]; then
    read -r steps_b skip_b <<<"$(awk -v s="$skip" -v m="$strain" -v g="$gdot" -v dt="$dt" \
        'BEGIN { printf "%d %d\n", (s + m) / (g * dt) + 0.5, s / (g * dt) + 0.5 }')"
    say ""
    say "== (b) steady state: strain $skip skipped, $strain averaged ($steps_b steps), $blocks blocks"
    lammps_input "$work/init.data" "$steps_b" "$every_b" >"$work/b.in"
    t0=$(date +%s)
    run_lammps "$work/b.in" "$work/b.log" &
    lpid=$!
    "$bin" run data="$work/init.data" gdot="$gdot" steps="$steps_b" every="$every_b" skip="$skip_b" "${lconv[@]}" "${model[@]}" >"$work/b_half.txt"
    "$bin" run data="$work/init.data" gdot="$gdot" steps="$steps_b" every="$every_b" skip="$skip_b" "${model[@]}" >"$work/b_predict.txt"
    wait "$lpid" || die "LAMMPS failed (part b)"
    t1=$(date +%s)
    lmp_series "$work/b.log" >"$work/b_lammps.series"
    for v in half predict; do rv_series "$work/b_$v.txt" >"$work/b_$v.series"; done
    # block averages of column $2 (sxy) and $3 (p) over rows with step > skip: "m_s e_s m_p e_p rows"
    blockavg() {
        awk -v skip="$skip_b" -v nb="$blocks" '$1 > skip { n++; s[n] = $2; p[n] = $3 }
            END { bs = int(n / nb); if (bs < 1) { print "nan nan nan nan", n; exit }
                  for (k = 0; k < nb; k++) { a = 0; b = 0
                      for (i = k * bs + 1; i <= (k + 1) * bs; i++) { a += s[i]; b += p[i] }
                      ms[k] = a / bs; mp[k] = b / bs; ts += ms[k]; tp += mp[k] }
                  ts /= nb; tp /= nb
                  for (k = 0; k < nb; k++) { vs += (ms[k] - ts) ^ 2; vp += (mp[k] - tp) ^ 2 }
                  printf "%.8e %.3e %.8e %.3e %d\n", ts, sqrt(vs / (nb * (nb - 1))), tp, sqrt(vp / (nb * (nb - 1))), nb * bs }' "$1"
    }
    read -r lms les lmp_ lep lrows <<<"$(blockavg "$work/b_lammps.series")"
    say "$(printf '%-28s %16s %10s   %16s %10s  %s' code '<sxy>' err '<p>' err 'z(sxy) z(p) vs LAMMPS')"
    say "$(printf '%-28s %16s %10s   %16s %10s' LAMMPS "$lms" "$les" "$lmp_" "$lep")"
    label_half="rheod ${lconv[*]}" label_predict="rheod defaults"
    for v in half predict; do
        lab=label_$v
        read -r ms es mp ep rows <<<"$(blockavg "$work/b_$v.series")"
        read -r zs zp <<<"$(awk -v a="$ms" -v ea="$es" -v b="$lms" -v eb="$les" -v c="$mp" -v ec="$ep" -v d="$lmp_" -v ed="$lep" \
            'BEGIN { x = a - b; y = c - d; printf "%.2f %.2f\n", (x < 0 ? -x : x) / sqrt(ea ^ 2 + eb ^ 2), (y < 0 ? -y : y) / sqrt(ec ^ 2 + ed ^ 2) }')"
        say "$(printf '%-28s %16s %10s   %16s %10s  %s %s' "${!lab}" "$ms" "$es" "$mp" "$ep" "$zs" "$zp")"
        ok=$(awk -v a="$zs" -v b="$zp" -v k="$nsig" -v r="$rows" -v lr="$lrows" 'BEGIN { print (r == lr && r > 0 && a <= k && b <= k) ? 1 : 0 }')
        if [ "$ok" = 1 ]; then
            summary+=("PASS (b) steady state, ${!lab}: |d<sxy>| = $zs sigma, |d<p>| = $zp sigma (<= $nsig)")
        else
            summary+=("FAIL (b) steady state, ${!lab}: |d<sxy>| = $zs sigma, |d<p>| = $zp sigma (> $nsig or rows differ)")
            fails=$((fails + 1))
        fi
    done
    say "(rheod's own blocking estimate, core/analysis/stats.h, every step:)"
    for v in half predict; do lab=label_$v; say "  ${!lab}: $(grep '^# blocking' "$work/b_$v.txt" | sed 's/^# //')"; done
    say "wall: $((t1 - t0)) s for part (b); $(grep -h '^# wall' "$work/b_half.txt" | sed 's/^# //') (${label_half})"
    say "LAMMPS: $(grep -m1 '^Loop time' "$work/b.log")"
fi

say ""
say "== summary"
for l in "${summary[@]}"; do say "$l"; done
if [ "$fails" = 0 ]; then
    say "lammps_compare: PASS"
    exit 0
fi
say "lammps_compare: FAIL ($fails)"
exit 1
}
