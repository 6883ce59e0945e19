#!/usr/bin/env bash
# rheod's benchmarks in one command (docs/performance.md has what they showed and why).
#
#   bench/run.sh [key=value ...]
#
#   speed   rheod against LAMMPS on the paper's scene (phi=0.79, gdot=1e-4, dt=0.01, mu=1):
#           the same initial configuration (a LAMMPS data file rheod-bench writes) in both
#           codes, 2000 warm-up steps, then 20000 timed ones, at N = 1000, 4900, 10000 and
#           100000 (fewer steps there); rheod with 1 and 2 threads and with mu = 0, LAMMPS with
#           1 process (and 2 MPI ranks at N=4900).  Each run `reps` times; the table shows the
#           best run (the machine is shared: the best is the least disturbed) and the spread.
#   machine what two threads can reach here: the single-threaded N=4900 scene pinned to each
#           core (taskset), alone and both at once, and so the ceiling (r0 + r1) / max(r0, r1)
#           of a two-thread speed-up over the faster core; the team's barrier and hand-over
#           costs (rheod-bench sync); `rounds` rounds of each core alone then 2 threads, and
#           the median ratio of 2 threads to the faster core; where a step's time goes on 1
#           and 2 threads (rheod-bench speed profile=1).
#   memory  bytes per particle, and a few steps at N = 1e6.
#   daemon  the standard scene through build/bin/rheod (import-lammps, run, one client
#           subscribed to every step's stress) against the bare core on the same file, in
#           `rounds` interleaved rounds; the median of the rounds' ratios to the bare core.
#   dt      speed against error: the standard scene and one near jamming (phi=0.80,
#           gdot=1e-3), dt from 0.005 up to instability; <sigma_xy>, <p> with blocking errors
#           relative to the smallest dt; the stability limit by bisection; a plot
#           (docs/dt_error.png, with gnuplot).
#
# keys [defaults]: parts [machine,speed,memory,daemon,dt]  reps [3]  rounds [7] (interleaved
#   rounds of the machine and daemon parts, reported as medians)  build [build]  work [a new
#   temporary folder]  keep [0]  long [0] (long=1: the dt study over 4x the strain)
#   plot [docs/dt_error.png]  lammps [1] (0: rheod only)
# Needs: a built tree (cmake --build build), python3; LAMMPS (`lmp`, Debian package lammps)
# and Open MPI's mpirun are installed with apt-get when missing; gnuplot for the plot.
# Takes about 17 minutes with the defaults on a 2-core machine.
set -euo pipefail
{ # parsed whole before it runs: editing the file during a run cannot derail the run

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/.." && pwd)
parts=machine,speed,memory,daemon,dt reps=3 rounds=7 build=build work="" keep=0 long=0 lammps=1
plot=$root/docs/dt_error.png
for kv in "$@"; do
    case "$kv" in
    -h | --help)
        sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'
        exit 0
        ;;
    parts=* | reps=* | rounds=* | build=* | work=* | keep=* | long=* | plot=* | lammps=*)
        printf -v "${kv%%=*}" '%s' "${kv#*=}"
        ;;
    *)
        echo "run.sh: unknown argument '$kv' (see --help)" >&2
        exit 2
        ;;
    esac
done
case "$build" in /*) ;; *) build=$root/$build ;; esac
bench=$build/bin/rheod-bench daemon=$build/bin/rheod
[[ -x $bench && -x $daemon ]] || {
    echo "run.sh: no $bench or $daemon: build first (cmake -S . -B build && cmake --build build)" >&2
    exit 2
}
if [ -z "$work" ]; then
    work=$(mktemp -d /tmp/rheod-bench.XXXXXX)
    [ "$keep" = 1 ] || trap 'rm -rf "$work"' EXIT
fi
mkdir -p "$work"
has() { [[ ",$parts," == *",$1,"* ]]; }
say() { printf '%s\n' "$*"; }

install_pkg() { # $1 command, $2 Debian package
    command -v "$1" >/dev/null 2>&1 && return 0
    say "installing $2 (apt-get) ..."
    local sudo=""
    [ "$(id -u)" = 0 ] || sudo="sudo -n"
    if ! { $sudo env DEBIAN_FRONTEND=noninteractive apt-get update -qq >/dev/null &&
        $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$2" >/dev/null; }; then
        say "could not install $2: LAMMPS runs skipped"
        return 1
    fi
}
if [ "$lammps" = 1 ] && has speed; then
    install_pkg lmp lammps && install_pkg mpirun openmpi-bin || lammps=0
fi

say "== rheod benchmarks $(date -u +%FT%TZ) on $(nproc) cores: $(sed -n 's/^model name[^:]*: //p' /proc/cpuinfo | head -1)"
say "   load average before: $(cut -d' ' -f1-3 /proc/loadavg); work folder $work"
[ "$lammps" = 1 ] && say "   LAMMPS: $(lmp -h 2>/dev/null | sed -n 's/^Large-scale Atomic\/Molecular Massively Parallel Simulator - //p' | head -1)"

# ---- configurations: one data file per N, read by both codes --------------------------------
data() { # N -> path (written once)
    local f=$work/n$1.data
    [ -s "$f" ] || "$bench" prepare out="$f" n="$1" phi=0.79 gdot=1e-4 seed=1 >/dev/null
    printf '%s' "$f"
}

# ---- LAMMPS ---------------------------------------------------------------------------------
# The paper's model with LAMMPS's conventions (shared/LAMMPS-NOTES.md): pair granular hooke
# with damping velocity (the literal F_n = k_n delta - gamma_n v_n), the tangential spring
# k_t = 2 k_n / 7 without damping, mu; disc masses and inertia; drag to the affine flow by
# fix addforce; Lees-Edwards by fix deform remap v.  Its thermo (the pressure) every 1000 steps.
lammps_in() { # data steps warm mu skin
    local tang="tangential linear_history 0.28571428571428571 0 $4"
    [ "$4" = 0 ] && tang="tangential linear_nohistory 0 0"
    cat <<EOF
units lj
dimension 2
atom_style sphere
boundary p p p
comm_modify vel yes
read_data $1
set group all density/disc 1
pair_style granular
pair_coeff * * hooke 1 0.1 $tang damping velocity
timestep 0.01
neighbor $5 bin
neigh_modify delay 0 every 1 check yes
fix integ all nve/sphere disc
variable dragx atom -0.1*(vx-0.0001*(y-ylo))
variable dragy atom -0.1*vy
fix drag all addforce v_dragx v_dragy 0.0
fix shear all deform 1 xy erate 0.0001 remap v flip yes
fix flat all enforce2d
compute tdef all temp/deform
compute P all pressure tdef
thermo_style custom step c_P[1] c_P[2] c_P[4]
thermo 1000
run $3
run $2
EOF
}
lammps_rate() { # N steps warm mu np skin -> particle-steps/s of the timed run
    local in=$work/lmp_$1_$4_$5.in log=$work/lmp_$1_$4_$5.log mpi=()
    [ "$5" = 1 ] || mpi=(mpirun --allow-run-as-root -np "$5")
    lammps_in "$(data "$1")" "$2" "$3" "$4" "$6" >"$in"
    "${mpi[@]}" lmp -in "$in" -log "$log" -screen none -nocite >/dev/null 2>&1 || {
        echo 0
        return
    }
    awk -v n="$1" '/^Loop time of/ { t = $4; s = $9 } END { if (t > 0) printf "%.4g\n", n * s / t; else print 0 }' "$log"
}

# best and spread of `reps` runs of a command printing a rate (last field rate=X or a number)
best_of() { # cmd... -> "best spread%"
    local r rates=()
    for ((q = 0; q < reps; q++)); do
        r=$("$@")
        rates+=("$r")
    done
    printf '%s\n' "${rates[@]}" | awk '{ v = $1 + 0; if (v > b) b = v; if (w == 0 || v < w) w = v }
        END { printf "%.4g %.0f\n", b, (b > 0 ? 100 * (b - w) / b : 0) }'
}
rheod_rate() { # N steps warm threads mu [more keys] -> rate
    local n=$1 st=$2 wa=$3 th=$4 mu=$5
    shift 5
    "$bench" speed data="$(data "$n")" steps="$st" warm="$wa" threads="$th" mu="$mu" "$@" |
        sed -n 's/.* rate=\([^ ]*\) .*/\1/p'
}

median() { # numbers... -> their median
    printf '%s\n' "$@" | sort -g | awk '{ v[NR] = $1 } END {
        if (NR) printf "%.3f", NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'
}
pin() { # CPU cmd...: cmd on processor CPU (as it is where there are not two, or no taskset)
    if [ "$(nproc)" -ge 2 ] && command -v taskset >/dev/null; then taskset -c "$1" "${@:2}"; else "${@:2}"; fi
}
range() { # numbers... -> "min..max"
    printf '%s\n' "$@" | sort -g | awk 'NR == 1 { a = $1 } { b = $1 } END { printf "%s..%s", a, b }'
}

summary=()
if has machine && [ "$(nproc)" -ge 2 ] && command -v taskset >/dev/null; then
    say ""
    say "== the machine: N=4900 on one thread pinned to each core, both at once, and 2 threads"
    pinned() { pin "$1" "$bench" speed data="$(data 4900)" steps=10000 warm=1000 | sed -n 's/.* rate=\([^ ]*\) .*/\1/p'; }
    read -r c0 s0 <<<"$(best_of pinned 0)"
    read -r c1 s1 <<<"$(best_of pinned 1)"
    both=$( (pinned 0 >"$work/both0") & pinned 1; wait; cat "$work/both0")
    both=$(tr '\n' ' ' <<<"$both")
    ceil=$(awk -v a="$c0" -v b="$c1" 'BEGIN { m = a > b ? a : b; printf "%.2f", (a + b) / m }')
    sync=$("$bench" sync threads=2 steps=100000)
    say "core 0: $c0 (+-$s0%); core 1: $c1 (+-$s1%); both at once (core 1, core 0): $both"
    say "ceiling of a two-thread speed-up over the faster core: $ceil; team sync: $sync"
    # round by round: each core alone, then 2 threads, so that all three see the same minute;
    # and what a cache line crossing between the cores costs in that minute (line_ns): the
    # border rows of a two-thread step cross twice a step, and on a VM that price moves by
    # a factor of 3-10 as the hypervisor moves the processors (docs/performance.md)
    line_ns() { "$bench" sync threads=2 steps=20000 | sed -n 's/.* line_ns=\([^ ]*\) .*/\1/p'; }
    fast=() mean=() lines=()
    for ((q = 0; q < rounds; q++)); do
        a=$(pinned 0) b=$(pinned 1)
        l1=$(line_ns)
        c=$(rheod_rate 4900 10000 1000 2 1)
        l2=$(line_ns)
        fast+=("$(awk -v a="$a" -v b="$b" -v c="$c" 'BEGIN { printf "%.3f", c / (a > b ? a : b) }')")
        mean+=("$(awk -v a="$a" -v b="$b" -v c="$c" 'BEGIN { printf "%.3f", 2 * c / (a + b) }')")
        lines+=("$l1" "$l2")
        say "   round $q: core 0 $a, core 1 $b, 2 threads $c (2t/faster ${fast[-1]}); line_ns before/after the 2 threads: $l1 $l2"
    done
    mf=$(median "${fast[@]}") mm=$(median "${mean[@]}")
    ml=$(median "${lines[@]}")
    say "2 threads over the faster core, round by round: ${fast[*]} (median $mf); over the mean of the cores: median $mm; line_ns median $ml (range $(range "${lines[@]}"))"
    say "where the time goes (us per step; bench/bench.c, profile=1), 1 thread on core 0, then 2 threads:"
    pin 0 "$bench" speed data="$(data 4900)" steps=10000 warm=1000 profile=1 | sed -n 's/^# phases /   /p'
    "$bench" speed data="$(data 4900)" steps=10000 warm=1000 threads=2 profile=1 | sed -n 's/^# phases /   /p'
    summary+=("machine core0=$c0 core1=$c1 together=[$both] ceiling_2t=$ceil $sync")
    summary+=("threads n=4900 2t/faster_core median=$mf 2t/mean_core median=$mm rounds=$rounds line_ns_median=$ml")
fi

if has speed; then
    say ""
    say "== speed: phi=0.79 gdot=1e-4 dt=0.01, particle-steps per second (best of $reps, spread)"
    printf '%-8s %-4s %-22s %-22s %-22s %-10s %-10s %-8s\n' N mu "rheod 1 thread" "rheod 2 threads" \
        "LAMMPS 1 proc" "rheod/LMP" "2t/1t" "ns/p-s"
    for n in 1000 4900 10000 100000; do
        st=20000 wa=2000
        [ "$n" = 100000 ] && st=2000 wa=200
        for mu in 1 0; do
            [ "$mu" = 0 ] && [ "$n" != 4900 ] && continue
            read -r r1 s1 <<<"$(best_of rheod_rate "$n" "$st" "$wa" 1 "$mu")"
            read -r r2 s2 <<<"$(best_of rheod_rate "$n" "$st" "$wa" 2 "$mu")"
            rl=0 sl=0
            if [ "$lammps" = 1 ]; then
                lreps=$reps
                [ "$n" -ge 10000 ] && lreps=1 # long: once (its spread is small)
                read -r rl sl <<<"$(reps=$lreps best_of lammps_rate "$n" "$st" "$wa" "$mu" 1 0.3)"
            fi
            ratio=$(awk -v a="$r1" -v b="$rl" 'BEGIN { if (b > 0) printf "%.2f", a / b; else print "-" }')
            scale=$(awk -v a="$r2" -v b="$r1" 'BEGIN { printf "%.2f", a / b }')
            ns=$(awk -v a="$r1" 'BEGIN { printf "%.1f", 1e9 / a }')
            printf '%-8s %-4s %-22s %-22s %-22s %-10s %-10s %-8s\n' "$n" "$mu" "$r1 (+-$s1%)" \
                "$r2 (+-$s2%)" "$rl (+-$sl%)" "$ratio" "$scale" "$ns"
            summary+=("speed n=$n mu=$mu rheod1=$r1 rheod2=$r2 lammps1=$rl ratio=$ratio scaling=$scale ns=$ns")
        done
    done
    if [ "$lammps" = 1 ]; then
        read -r l2 sl2 <<<"$(best_of lammps_rate 4900 20000 2000 1 2 0.3)"
        read -r ls ss <<<"$(reps=1 best_of lammps_rate 4900 20000 2000 1 1 0.1)"
        say "LAMMPS N=4900 with 2 MPI ranks: $l2 (+-$sl2%); 1 process with rheod's skin 0.1: $ls"
        summary+=("lammps n=4900 np=2 rate=$l2 skin0.1_np1=$ls")
    fi
fi

if has memory; then
    say ""
    say "== memory and N = 1e6 (a 1e4-disk sample repeated 10 x 10, 2 warm-up and 10 steps)"
    for n in 1000 4900 10000 100000; do
        "$bench" speed data="$(data "$n")" steps=10 warm=2 segments=1 |
            sed -n 's/.*n=\([0-9]*\) .* bytes=\([^ ]*\) rss=\([^ ]*\) .*/N=\1: \2 bytes per particle (rh_sim_bytes), peak RSS \3 per particle/p'
    done
    out=$("$bench" speed n=1000000 tile=10 steps=10 warm=2 segments=1)
    say "$(sed -n 's/.*n=\([0-9]*\) .* rate=\([^ ]*\) .* bytes=\([^ ]*\) rss=\([^ ]*\) .*/N=\1: \3 bytes per particle, peak RSS \4 per particle, \2 particle-steps\/s/p' <<<"$out")"
    summary+=("memory $(sed -n 's/.*\(n=[0-9]*\) .*\(rate=[^ ]*\) .*\(bytes=[^ ]*\) \(rss=[^ ]*\) .*/\1 \2 \3 \4/p' <<<"$out")")
fi

if has daemon; then
    say ""
    say "== the daemon path: N=4900 through rheod, one client subscribed to every step's stress"
    f=$(data 4900)
    sock=$work/rheod.sock
    # Each round on one processor C (alternating when there are two): the bare core pinned
    # to C, the daemon's simulation kept on C (--sim-cpus; its loop thread then runs on
    # the other processor), the client on the other one too.  The two processors of a
    # VM differ in speed by up to 40% from one minute to the next, so a run that lands on
    # the other one says nothing about the daemon.
    ncpu=$(nproc)
    declare -A best=([core]=0 [0]=0 [1]=0 [100]=0) ratios=([0]="" [1]="" [100]="")
    for ((q = 0; q < rounds; q++)); do # interleaved, so that all see the same machine
        c=0 o=0
        [ "$ncpu" -ge 2 ] && c=$((q % 2)) o=$((1 - q % 2))
        simcpu=()
        [ "$ncpu" -ge 2 ] && simcpu=(--sim-cpus "$c")
        "$daemon" --socket "$sock" --data-dir "$work" --log "$work/rheod.log" "${simcpu[@]}" &
        dpid=$!
        for w in $(seq 50); do
            [ -S "$sock" ] && break
            sleep 0.1
        done
        # the four runs forwards in even rounds, backwards in odd ones: a processor that
        # slows down (or speeds up) during a round then biases no kind of run
        order=(bare 0 1 100)
        [ $((q % 2)) = 1 ] && order=(100 1 0 bare)
        declare -A rate=()
        for what in "${order[@]}"; do
            if [ "$what" = bare ]; then
                r=$(pin "$c" "$bench" speed data="$f" steps=20000 warm=2000 | sed -n 's/.* rate=\([^ ]*\) .*/\1/p')
                say "   round $q, processor $c: bare core: rate=$r"
                best[core]=$(awk -v a="$r" -v b="${best[core]}" 'BEGIN { print (a > b ? a : b) }')
            else # 0: nobody subscribed
                d=$(pin "$o" python3 "$here/daemon_run.py" "$sock" "$f" warm=2000 steps=20000 every="$what")
                say "   round $q: daemon, stress every=$what: $d"
                r=$(sed -n 's/.* rate=\([^ ]*\) .*/\1/p' <<<"$d")
                best[$what]=$(awk -v a="$r" -v b="${best[$what]}" 'BEGIN { print (a > b ? a : b) }')
            fi
            rate[$what]=$r
        done
        for every in 0 1 100; do
            ratios[$every]+="$(awk -v a="${rate[$every]}" -v b="${rate[bare]}" 'BEGIN { printf "%.3f", a / b }') "
        done
        kill "$dpid" 2>/dev/null || true
        wait "$dpid" 2>/dev/null || true
    done
    line="" # the median of the rounds' ratios: each round's runs saw the same minute
    for every in 0 1 100; do
        # shellcheck disable=SC2086 # the ratios are words
        med=$(median ${ratios[$every]}) rg=$(range ${ratios[$every]})
        say "daemon with stress every=$every over the bare core, round by round: ${ratios[$every]}(median $med, range $rg)"
        line+="every=$every: median $med of the bare core (rounds $rg); "
    done
    say "daemon over the bare core ($rounds rounds): $line"
    summary+=("daemon $line best bare core ${best[core]}, best every=1 ${best[1]}")
fi

if has dt; then
    say ""
    say "== speed against error (N=4900, mu=1; errors relative to dt=0.005, blocking error bars)"
    f=4
    [ "$long" = 1 ] && f=16
    dts=0.005,0.01,0.02,0.05,0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8
    for scene in "std 0.79 1e-4 0.01 $(awk -v f=$f 'BEGIN { print 0.0125 * f }')" \
        "jam 0.80 1e-3 0.5 $(awk -v f=$f 'BEGIN { print 0.5 * f }')"; do
        read -r tag phi gd ws sm <<<"$scene"
        say "-- $tag: phi=$phi gdot=$gd, warm-up strain $ws, measured over strain $sm"
        g=$work/n4900_$tag.data
        "$bench" prepare out="$g" n=4900 phi="$phi" gdot="$gd" seed=1 >/dev/null
        "$bench" dt data="$g" gdot="$gd" warm_strain="$ws" strain="$sm" dts=$dts autoskin=1 | tee "$work/dt_$tag.txt"
        lo=$(awk '!/^#/ && !/unstable/ { d = $1 } END { print d }' "$work/dt_$tag.txt")
        hi=$(awk '/unstable/ { print $1; exit }' "$work/dt_$tag.txt")
        [ -n "$hi" ] || hi=1.0
        "$bench" stability data="$g" gdot="$gd" lo="$lo" hi="$hi" steps=20000 tol=0.01 autoskin=1 |
            tail -1 | tee "$work/stab_$tag.txt"
        summary+=("dt $tag $(cat "$work/stab_$tag.txt")")
    done
    if command -v gnuplot >/dev/null 2>&1; then
        for tag in std jam; do # dt wall/strain dsxy err_sxy dp err_p, relative in percent
            awk '!/^#/ && !/unstable/ { es = $(NF-1); ep = $NF; sub(/.*=/, "", es); sub(/.*=/, "", ep)
                 printf "%s %s %.6g %.6g %.6g %.6g\n", $1, $2, 100 * $7, 100 * es, 100 * $8, 100 * ep }' \
                "$work/dt_$tag.txt" >"$work/dt_$tag.dat"
        done
        gnuplot <<EOF
set terminal pngcairo size 1100,480 font ",10"
set output "$plot"
set multiplot layout 1,2 title "rheod, N=4900, mu=1: wall time per unit strain against the error of the mean (relative to dt=0.005; labels: dt)"
set logscale x
set xlabel "wall seconds per unit strain (1 thread)"
set ylabel "deviation of the mean from dt=0.005 (%)"
set grid
set key bottom right noenhanced
set title "standard scene: phi=0.79, gdot=1e-4"
plot "$work/dt_std.dat" u 2:3:4 w yerrorbars pt 7 t "<sigma_xy>", \
     "" u 2:5:6 w yerrorbars pt 5 t "<p>", \
     "" u 2:3:1 w labels offset 0,1.2 font ",8" notitle, 0 lc rgb "gray" notitle
set title "near jamming: phi=0.80, gdot=1e-3"
plot "$work/dt_jam.dat" u 2:3:4 w yerrorbars pt 7 t "<sigma_xy>", \
     "" u 2:5:6 w yerrorbars pt 5 t "<p>", \
     "" u 2:3:1 w labels offset 0,1.2 font ",8" notitle, 0 lc rgb "gray" notitle
unset multiplot
EOF
        say "plot: $plot"
    fi
fi

say ""
say "== summary"
printf '%s\n' "${summary[@]}" | tee "$work/summary.txt"
say "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
}
