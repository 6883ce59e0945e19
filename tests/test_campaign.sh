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
check "each point has result.txt, done, hist, corr and series tables" \
    bash -c "for d in '$tmp/local'/points/*/; do for f in result.txt done hist-log.tsv corr.tsv series.tsv; do [ -s \$d/\$f ] || exit 1; done; done"
check "a line per finished point, with a count" test "$(grep -c '^done phi.* \[[12]/2\]$' "$tmp/log")" = 2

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

# ---- bad campaigns
printf 'phi=0.79 rate=1e-2 n=100 skip=0.01\n' > "$tmp/bad.txt"
runner "$tmp/bad.txt" --out "$tmp/bad"
check "a point without measure= is refused with FILE:LINE" bash -c "[ $st != 0 ] && grep -q 'bad.txt:1: measure= missing' '$tmp/log'"
printf 'phi=0.79 rate=1e-2 n=100 skip=0.01 measure=0.01 mu=-3\n' > "$tmp/bad.txt"
runner "$tmp/bad.txt" --out "$tmp/bad"
check "a parameter rheod refuses is reported before anything runs" \
    bash -c "[ $st != 0 ] && grep -q 'refuses' '$tmp/log' && [ ! -d '$tmp/bad/points' ]"
sed 's/measure=0.02/measure=0.03/' "$tmp/tiny.txt" > "$tmp/changed.txt"
runner "$tmp/changed.txt" --engine local --out "$tmp/local"
check "a campaign whose points changed is refused in the old directory" \
    bash -c "[ $st != 0 ] && grep -q 'changed since they were run' '$tmp/log'"

# ---- the figures
if command -v gnuplot > /dev/null 2>&1; then
    timeout 60 "$CAMP/figures.sh" "$tmp/local" --figdir "$tmp/figs" > "$tmp/log" 2>&1
    check "figures.sh makes the six PNGs (exit $?)" test "$(ls "$tmp"/figs/local-fig[1-6]-*.png 2> /dev/null | wc -l)" = 6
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
mkdir -p "$tmp/uncollected"
timeout 60 "$CAMP/compare.sh" "$tmp/local" "$tmp/uncollected" > "$tmp/log" 2>&1
st=$?
check "compare.sh: a directory without results.tsv is refused, pointing to collect.sh" \
    bash -c "[ $st != 0 ] && grep -q 'results.tsv is missing: run .*collect.sh' '$tmp/log'"
finish
