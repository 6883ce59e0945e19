#!/usr/bin/env bash
# The campaign runner (client/campaign/): a tiny campaign through the local engine and,
# when GNU parallel is installed, the parallel one; results.tsv; a rerun that skips the
# finished points; a point whose rheod is killed in the middle of its measurement, which
# continues from its checkpoint and ends with exactly the numbers of an uninterrupted run;
# malformed and changed campaigns; the figures when gnuplot is there; compare.sh on the
# campaign and a copy of its results with sigma scaled and N changed.
#
# usage: test_campaign.sh BINDIR      (ctest passes the build's bin/ directory)
# One line per check ("ok   ..." or "FAIL ..."), then "test_campaign: N passed, M failed";
# exits non-zero when a check failed.  About 15 s with a Release build.
set -u

BIN=${1:?usage: test_campaign.sh BINDIR}
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
CAMP=$SRC/client/campaign
tmp=$(mktemp -d /tmp/campaign-test.XXXXXX)
export LC_ALL=C
passed=0
failed=0
bg=

cleanup() {
    [ -z "$bg" ] || kill "$bg" 2> /dev/null
    [ -z "$bg" ] || wait "$bg" 2> /dev/null
    # a rheod of a killed job may still be about (only ours: their pid files are here)
    for f in "$tmp"/*/points/*/rheod.pid; do
        [ -f "$f" ] && kill "$(cat "$f")" 2> /dev/null
    done
    rm -rf "$tmp"
}
trap cleanup EXIT

check() { # check DESCRIPTION COMMAND...: passes when COMMAND succeeds
    local what=$1
    shift
    if "$@"; then
        passed=$((passed + 1))
        echo "ok   $what"
    else
        failed=$((failed + 1))
        echo "FAIL $what"
        [ ! -s "$tmp/log" ] || sed 's/^/     log: /' "$tmp/log" | tail -n 8
    fi
}
finish() {
    echo "test_campaign: $passed passed, $failed failed"
    [ "$failed" = 0 ]
    exit $?
}

if [ ! -x "$BIN/rheod" ] || [ ! -x "$BIN/rheoctl" ]; then
    echo "FAIL rheod and rheoctl must both be built in $BIN"
    failed=1
    finish
fi

# runner ARGS...: run-campaign.sh with the build's binaries, output in $tmp/log, status $st
runner() {
    timeout 120 "$CAMP/run-campaign.sh" --bin "$BIN" "$@" > "$tmp/log" 2>&1 < /dev/null
    st=$?
}
rows() { tail -n +2 "$1" | grep -c .; }
# col FILE NAME: the named column of a results table, one value per row
col() { awk -F'\t' -v c="$2" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == c) k = i; next } { print $k }' "$1"; }
all_finite() { ! grep -qvE '^-?[0-9][0-9.e+-]*$' <<< "$1" && [ -n "$1" ]; }

# ---- a tiny campaign: two points
cat > "$tmp/tiny.txt" << 'EOF'
# two points of 100 disks, very short strains
defaults n=100 skip=0.01 measure=0.02 ckpt=0.01 observe=stress,energy,hist,corr,series
phi=0.79 rates=1e-2,2e-2   # two points from one line
EOF
runner "$tmp/tiny.txt" --dry-run
check "dry run lists the 2 points" test "$st" = 0 -a "$(grep -c '^phi0.79_rate' "$tmp/log")" = 2

runner "$tmp/tiny.txt" --engine local --out "$tmp/local"
check "local engine: the campaign runs (exit $st)" test "$st" = 0
R=$tmp/local/results.tsv
check "local engine: results.tsv has 2 rows" test -f "$R" -a "$(rows "$R" 2> /dev/null)" = 2
check "local engine: sigma and its error are finite" all_finite "$(col "$R" sigma; col "$R" sigma_err)"
check "results.tsv has the columns of the figures" bash -c "head -n 1 '$R' | tr '\t' '\n' > '$tmp/cols'; for c in phi rate n sigma sigma_err p p_err eta eta_err mu_eff xi xi_err diss_drag eta_diss gamma_n bc bimodal cpu_s; do grep -qx \$c '$tmp/cols' || exit 1; done"
check "results.tsv: the integral length xi_int and its error at every point (Figs. 5, 6)" \
    bash -c "$(declare -f col all_finite); all_finite \"\$(col '$R' xi_int)\" && all_finite \"\$(col '$R' xi_int_err)\""
check "results.tsv: the columns before the new ones keep their place (psteps_per_s, then x_zero_err)" \
    bash -c "head -n 1 '$R' | tr '\t' '\n' | grep -n . | grep -q '^75:psteps_per_s\$' && head -n 1 '$R' | tr '\t' '\n' | sed -n 76p | grep -qx x_zero_err"
check "results.tsv: the switching in each point's series, by rheod-series (switches a whole number)" \
    bash -c "[ -x '$BIN/rheod-series' ] && [ \"\$(awk -F'\t' 'NR == 1 { for (i = 1; i <= NF; i++) if (\$i == \"switches\") k = i; next } \$k ~ /^[0-9]+\$/ { n++ } END { print n + 0 }' '$R')\" = 2 ]"
check "each point has result.txt, done, hist, corr and series tables" \
    bash -c "for d in '$tmp/local'/points/*/; do for f in result.txt done hist-log.tsv corr.tsv series.tsv; do [ -s \$d/\$f ] || exit 1; done; done"
check "a line per finished point, with a count" test "$(grep -c '^done phi.* \[[12]/2\]$' "$tmp/log")" = 2

# ---- table.sh: the docs' Markdown table of results.tsv
timeout 60 "$CAMP/table.sh" "$tmp/local" > "$tmp/table.md" 2> "$tmp/log"
st=$?
check "table.sh: a header, a rule and a row per point, highest rate first (exit $st)" bash -c "
    [ $st = 0 ] && [ \$(wc -l < '$tmp/table.md') = 4 ] && head -n 1 '$tmp/table.md' | grep -q '^| N | model | phi | rate | sigma |' &&
    [ \"\$(sed -n '3p;4p' '$tmp/table.md' | cut -d '|' -f 2-5 | tr -d ' ' | tr '\n' ' ')\" = '100|literal|0.79|2e-2 100|literal|0.79|1e-2 ' ]"
check "table.sh: each row's sigma +- err is results.tsv's to 3 digits" bash -c "
    awk -F'\t' 'NR == 1 { for (i = 1; i <= NF; i++) h[\$i] = i; next }
        { print sprintf(\"%.3g +- %.3g\", \$h[\"sigma\"], \$h[\"sigma_err\"]) }' '$R' | sort > '$tmp/want'
    sed -n '3,\$p' '$tmp/table.md' | awk -F' [|] ' '{ print \$5 }' | sort | cmp -s - '$tmp/want'"
timeout 60 "$CAMP/table.sh" "$tmp/local" --only '_rate1e-2_' > "$tmp/table1.md" 2> "$tmp/log"
check "table.sh --only _rate1e-2_: that point's row alone" bash -c "
    [ \$(wc -l < '$tmp/table1.md') = 3 ] && grep -q '^| 100 | literal | 0.79 | 1e-2 |' '$tmp/table1.md'"
timeout 60 "$CAMP/table.sh" "$tmp/local" --only 'presetx' > /dev/null 2> "$tmp/log"
st=$?
check "table.sh --only matching nothing: an error (exit $st)" bash -c "[ $st != 0 ] && grep -q 'no point of' '$tmp/log'"

# ---- rerunning skips the finished points
before=$(stat -c %Y "$tmp"/local/points/*/done | tr '\n' ' ')
runner "$tmp/tiny.txt" --engine local --out "$tmp/local"
check "rerun: exit 0 and nothing to run" bash -c "[ $st = 0 ] && grep -q '2 done, 0 to run' '$tmp/log'"
check "rerun: the done markers are untouched" test "$before" = "$(stat -c %Y "$tmp"/local/points/*/done | tr '\n' ' ')"
check "rerun: results.tsv still has 2 rows" test "$(rows "$R")" = 2

# ---- the parallel engine gives the same numbers
if command -v parallel > /dev/null 2>&1; then
    runner "$tmp/tiny.txt" --engine parallel --jobs 2 --out "$tmp/par"
    check "parallel engine: the campaign runs (exit $st)" test "$st" = 0
    check "parallel engine: results.tsv has 2 rows" test "$(rows "$tmp/par/results.tsv" 2> /dev/null)" = 2
    check "parallel engine: the same sigma as the local engine, bit for bit" \
        test "$(col "$tmp/par/results.tsv" sigma)" = "$(col "$R" sigma)"
else
    echo "skip GNU parallel is not installed: the parallel engine is not tested"
fi

# ---- an interrupted point continues from its checkpoint
cat > "$tmp/long.txt" << 'EOF'
phi=0.79 rate=1e-3 n=100 skip=0.05 measure=2 ckpt=0.4 observe=stress,energy,hist,corr,series
EOF
runner "$tmp/long.txt" --engine local --out "$tmp/ref"
check "uninterrupted reference point runs (exit $st)" test "$st" = 0
P=$tmp/cut/points/phi0.79_rate1e-3_n100_seed1
timeout 120 "$CAMP/run-campaign.sh" --bin "$BIN" "$tmp/long.txt" --engine local --out "$tmp/cut" \
    > "$tmp/cut.log" 2>&1 < /dev/null &
bg=$!
killed=0
for _ in $(seq 2400); do # up to 120 s: a checkpoint in the measurement, then kill its rheod
    if grep -qs 'phase=measure done=0\.[4-9]' "$P/ckpt.state" && [ -s "$P/rheod.pid" ]; then
        kill -KILL "$(cat "$P/rheod.pid")" 2> /dev/null && killed=1
        break
    fi
    sleep 0.05
done
wait "$bg"
st=$?
bg=
cp "$tmp/cut.log" "$tmp/log"
check "interrupted: rheod killed after a checkpoint of the measurement" test "$killed" = 1
check "interrupted: the run fails (exit $st) and leaves no done marker" test "$st" != 0 -a ! -f "$P/done"
check "interrupted: the checkpoint and its state file remain" bash -c "ls '$P'/ck-measure-*.h5 > /dev/null && [ -s '$P/ckpt.state' ]"
runner "$tmp/long.txt" --engine local --out "$tmp/cut"
check "resumed: the rerun finishes the point (exit $st)" test "$st" = 0 -a -f "$P/done"
check "resumed: from the checkpoint (load), not from a new sample" \
    bash -c "grep -q 'resumed from ck-measure-' '$P/job.log' && grep -q '> load ck-measure-' '$P/rheod.log' &&
        [ \$(grep -c 'new sample' '$P/job.log') = 1 ]"
check "resumed: two sessions timed" test "$(grep -c '^session' "$P/timing.txt")" = 2
check "resumed: sigma, p, dissipation, xi, histogram as the uninterrupted run, bit for bit" \
    test "$(for c in sigma sigma_err p diss_drag samples bc C_min; do col "$tmp/cut/results.tsv" $c; done)" = \
    "$(for c in sigma sigma_err p diss_drag samples bc C_min; do col "$tmp/ref/results.tsv" $c; done)"
check "resumed: the streamed stress series is the uninterrupted one" \
    cmp -s "$P/series.tsv" "$tmp/ref/points/phi0.79_rate1e-3_n100_seed1/series.tsv"
check "resumed: no checkpoint left behind" bash -c "! ls '$P'/ck-*.h5 > /dev/null 2>&1"

# ---- a ladder: one sample down three rates, each rung continued from the one before
cat > "$tmp/ladder.txt" << 'EOF'
defaults n=100 ckpt=0.02 observe=stress,energy,hist ladder=down
phi=0.79 rate=2e-2 skip=0.02 measure=0.04
phi=0.79 rates=1e-2,5e-3 skip=0.01 measure=0.04
phi=0.80 rate=2e-2 skip=0.02 measure=0.04
EOF
runner "$tmp/ladder.txt" --dry-run
check "ladder: the second and third rungs name the rung before them (from=)" \
    bash -c "grep -q '^phi0.79_rate1e-2_n100_seed1.*from=phi0.79_rate2e-2_n100_seed1' '$tmp/log' &&
        grep -q '^phi0.79_rate5e-3_n100_seed1.*from=phi0.79_rate1e-2_n100_seed1' '$tmp/log' &&
        ! grep -q '^phi0.80.*from=' '$tmp/log'"
runner "$tmp/ladder.txt" --engine local --out "$tmp/lad"
L1=$tmp/lad/points/phi0.79_rate2e-2_n100_seed1
L2=$tmp/lad/points/phi0.79_rate1e-2_n100_seed1
L3=$tmp/lad/points/phi0.79_rate5e-3_n100_seed1
check "ladder: runs (exit $st), 4 points in 2 jobs" bash -c "[ $st = 0 ] && grep -q '4 to run in 2 job(s)' '$tmp/log' &&
    [ \$(grep -c run-chain.sh '$tmp/lad/jobs.txt') = 1 ]"
# res_step RESULT CMD: step= of the reply to CMD in a result.txt
res_step() { awk -v c="> $2" '$0 == c { getline; for (i = 2; i <= NF; i++) if ($i ~ /^step=/) print substr($i, 6); exit }' "$1"; }
check "ladder: rung 2 starts where rung 1 ended (its final state loaded, the same step)" \
    bash -c "grep -q '> load start.h5' '$L2/rheod.log' &&
        grep -q 'continued from phi0.79_rate2e-2_n100_seed1: ok .* step=$(res_step "$L1/result.txt" status)\$' '$L2/job.log'"
check "ladder: rung 2 runs at its own rate" \
    test "$(awk '/^> get-stress/ { getline; for (i = 2; i <= NF; i++) if ($i ~ /^rate=/) print substr($i, 6); exit }' "$L2/result.txt")" = 0.01
check "ladder: only the last rung of each sample keeps its final state" \
    bash -c "[ ! -f '$L1/final.h5' ] && [ ! -f '$L2/final.h5' ] && [ -f '$L3/final.h5' ]"
check "ladder: each result records the commit and the window" \
    bash -c "grep -q '^# made by rheod .* (commit [0-9a-f]*.*), scripts of commit ' '$L2/result.txt' && grep -q '^# window strain=.* from=phi0.79_rate2e-2' '$L2/result.txt'"

# --only: a selected rung runs with the rungs above it and nothing else; the rest later
# from where it stopped, with the numbers of the ladder run whole
runner "$tmp/ladder.txt" --engine local --out "$tmp/ladonly" --only 'rate1e-2'
O=$tmp/ladonly/points
check "--only: the selected rung and the rung above it, 2 points in 1 job (exit $st: not all done)" \
    bash -c "[ $st = 1 ] && grep -q '4 points, 0 done, 2 to run in 1 job(s)' '$tmp/log' &&
        [ -f '$O/phi0.79_rate2e-2_n100_seed1/done' ] && [ -f '$O/phi0.79_rate1e-2_n100_seed1/done' ] &&
        [ ! -f '$O/phi0.79_rate5e-3_n100_seed1/done' ] && [ ! -f '$O/phi0.80_rate2e-2_n100_seed1/done' ]"
runner "$tmp/ladder.txt" --engine local --out "$tmp/ladonly"
check "--only: the rest follows (exit $st), the ladder from its second rung's final state" \
    bash -c "[ $st = 0 ] && grep -q '4 points, 2 done, 2 to run in 2 job(s)' '$tmp/log' &&
        grep -q 'continued from phi0.79_rate1e-2_n100_seed1' '$O/phi0.79_rate5e-3_n100_seed1/job.log'"
check "--only: every rung's sigma, p and histogram as the ladder run whole, bit for bit" \
    test "$(for c in sigma sigma_err p samples bc; do col "$tmp/ladonly/results.tsv" $c; done)" = \
    "$(for c in sigma sigma_err p samples bc; do col "$tmp/lad/results.tsv" $c; done)"
runner "$tmp/ladder.txt" --engine local --out "$tmp/ladonly" --only 'rate9e-9'
check "--only that matches no point is refused" bash -c "[ $st != 0 ] && grep -q 'no point of ladder matches' '$tmp/log'"
runner "$tmp/ladder.txt" --dry-run --only '(rate'
check "--only that is not a regular expression is refused" bash -c "[ $st != 0 ] && grep -q 'not an extended regular expression' '$tmp/log'"

# an interrupted ladder goes on from the rung it was in, from that rung's checkpoint, and
# ends with the numbers of the uninterrupted one
timeout 120 "$CAMP/run-campaign.sh" --bin "$BIN" "$tmp/ladder.txt" --engine local --out "$tmp/ladcut" \
    > "$tmp/ladcut.log" 2>&1 < /dev/null &
bg=$!
killed=0
C2=$tmp/ladcut/points/phi0.79_rate1e-2_n100_seed1
for _ in $(seq 2400); do
    if grep -qs 'phase=measure done=0\.0[2-9]' "$C2/ckpt.state" && [ -s "$C2/rheod.pid" ]; then
        kill -KILL "$(cat "$C2/rheod.pid")" 2> /dev/null && killed=1
        break
    fi
    sleep 0.02
done
wait "$bg"
bg=
check "ladder interrupted: rung 2's rheod killed in its measurement" test "$killed" = 1
runner "$tmp/ladder.txt" --engine local --out "$tmp/ladcut"
check "ladder resumed: finishes (exit $st) from rung 2's checkpoint, rung 1 not rerun" \
    bash -c "[ $st = 0 ] && grep -q 'resumed from ck-measure-' '$C2/job.log' &&
        [ \$(grep -c 'new sample' '$tmp/ladcut/points/phi0.79_rate2e-2_n100_seed1/job.log') = 1 ]"
check "ladder resumed: every rung's sigma, p and histogram as the uninterrupted ladder, bit for bit" \
    test "$(for c in sigma sigma_err p samples bc; do col "$tmp/ladcut/results.tsv" $c; done)" = \
    "$(for c in sigma sigma_err p samples bc; do col "$tmp/lad/results.tsv" $c; done)"

# an error target ends the window early; one that cannot be met never does (this dilute
# sample's sxy has a correlation time of ~0.16 strain: the error is trusted after ~8)
cat > "$tmp/target.txt" << 'EOF'
defaults n=100 phi=0.70 rate=1e-2 skip=0.05 measure=12 ckpt=6 observe=stress
seed=1 target_err=0.2 measure_min=1
seed=2 target_err=1e-9
EOF
runner "$tmp/target.txt" --engine local --out "$tmp/target"
T1=$tmp/target/points/phi0.70_rate1e-2_n100_seed1
T2=$tmp/target/points/phi0.70_rate1e-2_n100_seed2
# win KEY RESULT: a key of the result's "# window" line
win() { awk -v k="$1" '/^# window / { for (i = 3; i <= NF; i++) if (index($i, k "=") == 1) print substr($i, length(k) + 2) }' "$2"; }
# stress_ok RESULT E: the result's get-stress has sxy_err <= E |sxy| with a trusted error
# (reliable=1 or samples >= 50 sxy_tau)
stress_ok() {
    awk -v t="$2" '/^> get-stress/ { getline
        for (i = 2; i <= NF; i++) { e = index($i, "="); v[substr($i, 1, e - 1)] = substr($i, e + 1) }
        s = v["sxy"] < 0 ? -v["sxy"] : v["sxy"]
        ok = (v["reliable"] + 0 == 1 || v["samples"] + 0 >= 50 * v["sxy_tau"]) && v["sxy_err"] + 0 <= t * s; exit }
        END { exit !ok }' "$1"
}
check "error target: runs (exit $st)" test "$st" = 0
early_ok() {
    [ "$(win reached "$T1/result.txt")" = 1 ] && stress_ok "$T1/result.txt" 0.2 &&
        awk -v w="$(win strain "$T1/result.txt")" 'BEGIN { exit !(w >= 1 - 1e-9 && w < 12 - 1e-9) }'
}
check "error target 0.2: reached past measure_min, before the maximum, with a trusted sxy_err <= 0.2 |sxy|" early_ok
check "error target 1e-9: not reached, the window runs to its maximum" \
    bash -c "[ '$(win reached "$T2/result.txt")' = 0 ] && awk -v w='$(win strain "$T2/result.txt")' 'BEGIN { exit !(w > 12 - 1e-9) }'"

# ---- bad campaigns
printf 'phi=0.79 rate=1e-2 n=100 skip=0.01\n' > "$tmp/bad.txt"
runner "$tmp/bad.txt" --out "$tmp/bad"
check "a point without measure= is refused with FILE:LINE" bash -c "[ $st != 0 ] && grep -q 'bad.txt:1: measure= missing' '$tmp/log'"
printf 'phi=0.79 rate=1e-2 n=100 skip=0.01 measure=0.01 mu=-3\n' > "$tmp/bad.txt"
runner "$tmp/bad.txt" --out "$tmp/bad"
check "a parameter rheod refuses is reported before anything runs" \
    bash -c "[ $st != 0 ] && grep -q 'refuses' '$tmp/log' && [ ! -d '$tmp/bad/points' ]"
printf 'phi=0.79 rate=1e-2 n=100 skip=0.01 measure=0.01 seeds=2,3\n' > "$tmp/bad.txt"
runner "$tmp/bad.txt" --out "$tmp/bad" --dry-run
check "the dry run checks the parameters too: a misspelt key (seeds=) is refused, naming it" \
    bash -c "[ $st != 0 ] && grep -q \"refuses 'set-param seed=1 seeds=2,3'\" '$tmp/log' && ! grep -q 'core-hours' '$tmp/log'"
printf 'phi=0.79 rate=1e-2 n=100 skip=0.01 measure=0.01 ladder=Down\n' > "$tmp/bad.txt"
runner "$tmp/bad.txt" --out "$tmp/bad"
check "a ladder name that is not a name is refused" bash -c "[ $st != 0 ] && grep -q 'bad.txt:1: ladder=Down is not a name' '$tmp/log'"
printf 'phi=0.79 rate=1e-2 n=100 skip=0.01 measure=0.01 from=x\n' > "$tmp/bad.txt"
runner "$tmp/bad.txt" --out "$tmp/bad"
check "from= given by hand is refused" bash -c "[ $st != 0 ] && grep -q 'bad.txt:1: from= is set by the runner' '$tmp/log'"
printf 'phi=0.79 rate=1e-2 n=100 skip=0.01 measure=0.1 measure_min=0.05\n' > "$tmp/bad.txt"
runner "$tmp/bad.txt" --out "$tmp/bad"
check "measure_min= without target_err= is refused" bash -c "[ $st != 0 ] && grep -q 'bad.txt:1: measure_min= needs target_err=' '$tmp/log'"
sed 's/measure=0.02/measure=0.03/' "$tmp/tiny.txt" > "$tmp/changed.txt"
runner "$tmp/changed.txt" --engine local --out "$tmp/local"
check "a campaign whose points changed is refused in the old directory" \
    bash -c "[ $st != 0 ] && grep -q 'changed since they were run' '$tmp/log'"

# ---- the figures
if command -v gnuplot > /dev/null 2>&1; then
    timeout 60 "$CAMP/figures.sh" "$tmp/local" --figdir "$tmp/figs" > "$tmp/log" 2>&1
    check "figures.sh makes the six PNGs (exit $?)" test "$(find "$tmp/figs" -maxdepth 1 -name 'local-fig[1-6]-*.png' 2> /dev/null | wc -l)" = 6
    check "figures.sh: the flow curve holds both points" test "$(tail -n +2 "$tmp/local/figdata/flow-phi0.79-n100.tsv" | wc -l)" = 2
    timeout 60 "$CAMP/figures.sh" "$tmp/local" --figdir "$tmp/figs" --prefix one --only '_rate2e-2_' > "$tmp/log" 2>&1
    st=$?
    check "figures.sh --only _rate2e-2_: the six PNGs, the flow curve the one matching point (exit $st)" bash -c "
        [ $st = 0 ] && [ \$(find '$tmp/figs' -maxdepth 1 -name 'one-fig[1-6]-*.png' | wc -l) = 6 ] &&
        [ \$(tail -n +2 '$tmp/local/figdata/flow-phi0.79-n100.tsv' | wc -l) = 1 ] &&
        awk -F'\t' 'NR == 2 { exit !(\$1 > 1.5e-2) }' '$tmp/local/figdata/flow-phi0.79-n100.tsv'"
    timeout 60 "$CAMP/figures.sh" "$tmp/local" --figdir "$tmp/figs" --prefix none --only 'presetlammps2013' > "$tmp/log" 2>&1
    st=$?
    check "figures.sh --only matching no point: refused, no figure (exit $st)" bash -c "
        [ $st != 0 ] && grep -q 'no finished point' '$tmp/log' && [ -z \"\$(find '$tmp/figs' -name 'none-*')\" ]"
else
    echo "skip gnuplot is not installed: no figures"
fi

# ---- compare.sh: the campaign against a copy of its results.tsv with sigma scaled by 1.25
# and N = 400, as a finite-size campaign would be
FACTOR=1.25
mkdir -p "$tmp/big"
awk -F'\t' -v OFS='\t' -v f=$FACTOR 'NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; print; next }
    { $h["sigma"] = sprintf("%.17g", $h["sigma"] * f); $h["n"] = 400; sub(/_n100_/, "_n400_", $h["id"]); print }' \
    "$R" > "$tmp/big/results.tsv"
# rel_ok FILE COLUMN VALUE ROWS: the table has ROWS rows, each with VALUE (to 1e-9) in COLUMN
rel_ok() {
    awk -F'\t' -v c="$2" -v v="$3" -v rows="$4" '
        NR == 1 { for (i = 1; i <= NF; i++) if ($i == c) k = i; if (!k) exit 1; next }
        { d = $k - v; if ($k !~ /^[-+]?[0-9]/ || d > 1e-9 || d < -1e-9) bad = 1; n++ }
        END { exit !(k && !bad && n == rows) }' "$1"
}
timeout 60 "$CAMP/compare.sh" "$tmp/local" "$tmp/big" --figdir "$tmp/figs" --name fs > "$tmp/log" 2>&1
st=$?
check "compare.sh: runs (exit $st) and matches both points" bash -c "[ $st = 0 ] && grep -q '^2 points at the same phi and rate' '$tmp/log'"
check "compare.sh: sigma_rel = $FACTOR - 1 in every row, p_rel = 0, N_B = 400" bash -c "$(declare -f rel_ok)
    rel_ok '$tmp/big/compare-fs.tsv' sigma_rel $(awk -v f=$FACTOR 'BEGIN { print f - 1 }') 2 &&
    rel_ok '$tmp/big/compare-fs.tsv' p_rel 0 2 && rel_ok '$tmp/big/compare-fs.tsv' N_B 400 2"
if command -v gnuplot > /dev/null 2>&1; then
    check "compare.sh: draws fs.png (a PNG)" \
        test "$(head -c 8 "$tmp/figs/fs.png" 2> /dev/null | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a
else
    echo "skip gnuplot is not installed: no comparison figure"
fi
timeout 60 "$CAMP/compare.sh" "$tmp/local" "$tmp/big" --n 100 --figdir "$tmp/figs" --name fsn > "$tmp/log" 2>&1
st=$?
check "compare.sh --n 100: no point of B has N = 100, so nothing matches (exit $st)" bash -c "[ $st != 0 ]"
mkdir -p "$tmp/same"
cp "$R" "$tmp/same/results.tsv"
timeout 60 "$CAMP/compare.sh" "$tmp/local" "$tmp/same" --n 100 --figdir "$tmp/figs" --name same > "$tmp/log" 2>&1
st=$?
check "compare.sh --n 100 of a campaign with itself: both points, sigma_rel = 0" bash -c "$(declare -f rel_ok)
    [ $st = 0 ] && grep -q '^2 points at the same phi and rate' '$tmp/log' && rel_ok '$tmp/same/compare-same.tsv' sigma_rel 0 2"
# two parts of one campaign: both sizes in one results.tsv, told apart by their ids
mkdir -p "$tmp/both"
{ cat "$R"; tail -n +2 "$tmp/big/results.tsv"; } > "$tmp/both/results.tsv"
timeout 60 "$CAMP/compare.sh" "$tmp/both" "$tmp/both" --figdir "$tmp/figs" --name both > "$tmp/log" 2>&1
st=$?
check "compare.sh: a campaign with two points per phi and rate is refused without --only-a/-b (exit $st)" \
    bash -c "[ $st != 0 ] && grep -q 'has two points at phi' '$tmp/log'"
timeout 60 "$CAMP/compare.sh" "$tmp/both" "$tmp/both" --only-a '_n100_' --only-b '_n400_' --figdir "$tmp/figs" --name both > "$tmp/log" 2>&1
st=$?
check "compare.sh --only-a _n100_ --only-b _n400_: the two parts matched, sigma_rel = $FACTOR - 1, N_B = 400" bash -c "$(declare -f rel_ok)
    [ $st = 0 ] && grep -q '^2 points at the same phi and rate' '$tmp/log' &&
    rel_ok '$tmp/both/compare-both.tsv' sigma_rel $(awk -v f=$FACTOR 'BEGIN { print f - 1 }') 2 && rel_ok '$tmp/both/compare-both.tsv' N_B 400 2"
check "compare.sh: the figure's title names the parts (default labels) and says finite size (N 100 and 400)" \
    grep -qF 'title "finite size: both (part A) (N = 100, filled) against both (part B) (N = 400, open)"' "$tmp/both/figdata/compare-both.gp"
timeout 60 "$CAMP/compare.sh" "$tmp/local" "$tmp/same" --label-a 'dt 0.19' --label-b 'dt/4 & more' --figdir "$tmp/figs" --name same > "$tmp/log" 2>&1
st=$?
check "compare.sh --label-a/-b: the title has the labels, and no 'finite size' at one N (exit $st)" \
    bash -c "[ $st = 0 ] && grep -qF 'title \"dt 0.19 (N = 100, filled) against dt/4 & more (N = 100, open)\" noenhanced' '$tmp/same/figdata/compare-same.gp'"
timeout 60 "$CAMP/compare.sh" "$tmp/local" "$tmp/same" --label-a 'x`touch '"$tmp"'/pwned`' --figdir "$tmp/figs" --name evil > "$tmp/log" 2>&1
st=$?
check "compare.sh --label-a with a backquote: refused before any file is written (exit $st)" \
    bash -c "[ $st != 0 ] && grep -q 'printable text without' '$tmp/log' && [ ! -e '$tmp/same/compare-evil.tsv' ] && [ ! -e '$tmp/pwned' ]"
timeout 60 "$CAMP/compare.sh" "$tmp/both" "$tmp/both" --only-a '(' --only-b '_n400_' > "$tmp/log" 2>&1
st=$?
check "compare.sh --only-a that is not a regular expression is refused" \
    bash -c "[ $st != 0 ] && grep -q 'not an extended regular expression' '$tmp/log'"
mkdir -p "$tmp/uncollected"
timeout 60 "$CAMP/compare.sh" "$tmp/local" "$tmp/uncollected" > "$tmp/log" 2>&1
st=$?
check "compare.sh: a directory without results.tsv is refused, pointing to collect.sh" \
    bash -c "[ $st != 0 ] && grep -q 'results.tsv is missing: run .*collect.sh' '$tmp/log'"
finish
