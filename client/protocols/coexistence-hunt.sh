#!/usr/bin/env bash
# coexistence-hunt.sh: look for the shear rate where the stress switches between two states
# (jammed and flowing coexisting): there its distribution P(sigma) has two peaks.
#
# usage: coexistence-hunt.sh [--socket PATH | --tcp HOST:PORT] [--phi 0.79] [--n 1000]
#                            [--rates "1e-3 3e-4 1e-4 3e-5"] [--skip-strain 1]
#                            [--window-strain 5] [--dstrain X] [--bins 40] [--lin]
#                            [--refine 4] [--rounds 1] [--hist auto|daemon|awk]
#                            [--switch-strain S] [--switch-thresholds LOW,HIGH]
#                            [--no-switches]
#                            [--param KEY=VALUE]... [--no-prepare] [--out DIR]
#                            [--phis "0.7935 0.795"] [--replot]
#
# A new sample (unless --no-prepare), then for each rate of the scan, highest first:
#   set-rate GDOT; run strain=SKIP; wait; reset-stats       the transient
#   follow stress dstrain=X --then 'run strain=WINDOW'      the window's stress series
#   get-hist bins=K log                                     when rheod has it (see --hist)
# and the series' distribution is measured. Its bimodality is Sarle's coefficient
#   BC = (g^2 + 1) / (k + 3 (n-1)^2 / ((n-2)(n-3)))
# with g the sample skewness and k the excess kurtosis (GSL's definitions, as rheod's
# get-hist): 1/3 for a Gaussian, 5/9 for a uniform distribution, more suggests two peaks.
# The statistics are of ln(sigma) (samples <= 0 left out and counted) unless --lin: the
# two states differ by orders of magnitude in stress, and a skewed single peak in sigma
# must not look bimodal. Then --rounds times: --refine more rates around the most bimodal
# one, log-spaced between it and its scanned neighbours (half below, half above; a third of
# a decade past the end of the scan when it is at one), and the ranking again.
#
# Switching (unless --no-switches, and when rheod has set-switch): after each window
#   set-switch auto                 thresholds at the two peaks of the window's stress
#                                   distribution (refused when it is not bimodal)
#   run strain=S; get-switches      a second window (--switch-strain, default the window's)
#                                   with the detector armed: switches per unit strain and
#                                   time, the mean dwell strain and time of each state
# A rate whose window is not bimodal gets nan there.  --switch-thresholds LOW,HIGH (in sxy)
# arms the detector with those thresholds for the window itself instead, after its
# reset-stats (no second window, a row at every rate): where the stress switches between
# states decades apart (a jammed 5e-4 and a flowing 1e-5) a window is rarely called bimodal
# from a few tens of independent samples, while fixed thresholds between the states count
# its switches (client/campaign/switching.sh counts campaigns' series the same way).
#
# The most bimodal rate: of the windows get-hist calls bimodal (two maxima of its fitted
# mixture and a dip between them that is significant in independent samples) the one with
# the largest BC, else the largest BC.  With --switch-thresholds the windows with two
# switches or more come first, ranked by the balance of the two states (the smaller of the
# solid and fluid shares: 0.5 when the sample spends half its time in each): the window
# where the two states coexist longest, what the thresholds define.  With --phis (a list, blanks or commas) the hunt runs
# at each area fraction in turn, each on a new sample, into DIR/phiPHI/ (the files below),
# and ranks every (phi, rate) of them the same way: the coexistence window in phi and rate.
#
# --hist daemon takes the histogram and BC from rheod's get-hist (its samples: every step
# of the window, or the means of K steps, K the smallest that lets the daemon's series hold
# the whole window: set-series every=K before each window), --hist awk computes both here from the streamed series (one record per
# dstrain), auto (the default) uses get-hist when rheod has it. Both BCs are in scan.tsv
# whenever both exist.
#
# Output in DIR (default coexistence-phiPHI):
#   scan.tsv              gdot n dropped mean sd skew kurt bc bc_daemon bimodal dip_sig
#                         balance (mean, sd of ln sigma unless --lin; bc_daemon, get-hist's
#                         verdict bimodal and its dip_sig: nan without get-hist; balance:
#                         min(frac_solid, frac_fluid) with --switch-thresholds and two
#                         switches or more, else nan)
#   series-GDOT.tsv       the stress stream of each rate's window (step time strain gdot
#                         sxy p n1)
#   hist-GDOT.tsv         sigma lo hi count density density_ln err: density per unit
#                         sigma, density_ln per unit ln sigma, err = density/sqrt(count)
#   switches.tsv          gdot low high switches rate_strain rate_time n_solid
#                         dwell_strain_solid dwell_strain_solid_err dwell_time_solid
#                         dwell_time_solid_err frac_solid n_fluid dwell_strain_fluid
#                         dwell_strain_fluid_err dwell_time_fluid dwell_time_fluid_err
#                         frac_fluid (get-switches of the second window)
#   best.txt              the most bimodal rate and its statistics
#   coexistence.gp, coexistence.png   P(sigma) at the most bimodal rate (its scanned
#                         neighbours faint), its stress-strain series, and BC(gdot)
# and with --phis, in DIR (default coexistence-hunt):
#   phiPHI/               the files above, for each area fraction
#   hunt.tsv              phi, then scan.tsv's columns: every (phi, rate) measured
#   best.txt              the most bimodal (phi, rate) of all, and its statistics
#   hunt.gp, hunt.png     BC(gdot) at each phi, the windows called bimodal filled, and
#                         where switches were counted the solid share frac_solid(gdot)
#
# --replot: no daemon, no new window: best.txt, hunt.tsv and the figures again from the
# scan.tsv and switches.tsv files of a finished hunt in --out (give the hunt's options: the
# ranking follows --switch-thresholds; --hist auto takes the daemon's BC where scan.tsv has it).
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"

PHI=0.79
N=1000
RATES="1e-3 3e-4 1e-4 3e-5"
SKIP=1
WINDOW=5
DSTRAIN=
BINS=40
MODE=log
REFINE=4
ROUNDS=1
HIST=auto
SWITCHES=1
SWITCH_STRAIN=
SWITCH_TH=
PREPARE=1
PHIS=
PARAMS=()
OUT=
REPLOT=0

# the options (parse_options in common.sh); defaults above, checks below
OPTIONS=(
    "--phi           PHI"
    "--phis          PHIS"
    "--n             N"
    "--rates         RATES"
    "--skip-strain   SKIP"
    "--window-strain WINDOW"
    "--dstrain       DSTRAIN"
    "--bins          BINS"
    "--refine        REFINE"
    "--rounds        ROUNDS"
    "--hist          HIST"
    "--switch-strain SWITCH_STRAIN"
    "--switch-thresholds SWITCH_TH"
    "--param         PARAMS+"
    "--out           OUT"
    "--no-prepare    PREPARE=0"
    "--lin           MODE=lin"
    "--no-switches   SWITCHES=0"
    "--replot        REPLOT=1"
)
parse_options "$@"
case $HIST in auto | daemon | awk) ;; *) die "--hist is auto, daemon or awk, not $HIST" ;; esac
if [ -n "$PHIS" ]; then
    PHIS=${PHIS//,/ }
    [ "$PREPARE" = 1 ] || die "--phis needs a new sample at each area fraction: not with --no-prepare"
    for p in $(words "$PHIS"); do is_number "$p" || die "--phis: area fractions (0.7935 0.795 or 0.7935,0.795), not '$p'"; done
    OUT=${OUT:-coexistence-hunt}
else
    OUT=${OUT:-coexistence-phi$PHI}
fi
SW_LOW=
SW_HIGH=
# what ranks first, in the messages and the figure's title
RANKED="most bimodal"
if [ -n "$SWITCH_TH" ]; then
    RANKED="most even between the states"
    IFS=, read -r SW_LOW SW_HIGH <<< "$SWITCH_TH"
    { is_number "$SW_LOW" && is_number "$SW_HIGH" && awk -v a="$SW_LOW" -v b="$SW_HIGH" 'BEGIN { exit !(a < b) }'; } ||
        die "--switch-thresholds: LOW,HIGH with LOW < HIGH (3e-5,1e-4), not '$SWITCH_TH'"
fi
DSTRAIN=${DSTRAIN:-$(awk -v w="$WINDOW" 'BEGIN { printf "%.6g", w / 2000 }')}
SWITCH_STRAIN=${SWITCH_STRAIN:-$WINDOW}
if [ "$REPLOT" = 1 ]; then
    # what the hunt measured, from its files: the daemon's BC where scan.tsv has one, the
    # switching columns where switches.tsv exists
    for d in $(if [ -n "$PHIS" ]; then for p in $(words "$PHIS"); do echo "$OUT/phi$p"; done; else echo "$OUT"; fi); do
        [ -f "$d/scan.tsv" ] || die "--replot: no $d/scan.tsv (a finished hunt's --out, with its --phis)"
        [ -f "$d/switches.tsv" ] || SWITCHES=0
    done
    if [ "$HIST" = auto ]; then
        HIST="awk"
        awk -F'\t' 'NR > 1 && $9 != "nan" { found = 1 } END { exit !found }' \
            "$([ -n "$PHIS" ] && echo "$OUT/phi$(words "$PHIS" | head -n 1)" || echo "$OUT")/scan.tsv" && HIST=daemon
    fi
fi
mkdir -p "$OUT"

# what the daemon can do (a replot asks no daemon: its files said it, above)
if [ "$REPLOT" = 0 ]; then
    connect
    if [ "$HIST" != awk ]; then
        if ctl_try help get-hist > /dev/null 2>&1; then
            HIST=daemon
        elif [ "$HIST" = daemon ]; then
            die "rheod has no get-hist (use --hist awk)"
        else
            HIST="awk"
            say "rheod has no get-hist: histograms and BC computed here"
        fi
    fi
    if [ "$SWITCHES" = 1 ] && ! ctl_try help set-switch > /dev/null 2>&1; then
        SWITCHES=0
        say "rheod has no set-switch: no switching statistics"
    fi
fi

# Moments, Sarle's BC and the histogram of the sxy column of a series file, given twice
# (pass 1: count, mean, range; pass 2: central moments, bin counts). Prints "n=..
# dropped=.. mean=.. sd=.. skew=.. kurt=.. bc=.." and writes the histogram to file hist.
ANALYSE='
    function end_pass1() {
        mean = n ? sum / n : 0
        if (hi == lo) hi = lo + 1e-12
        w = (hi - lo) / bins
    }
    FNR == 1 {
        if (NR == 1) for (i = 1; i <= NF; i++) col[$i] = i
        else end_pass1()
        pass++
        next
    }
    {
        s = $col["sxy"] + 0
        if (mode == "log") {
            if (!(s > 0)) { dropped += (pass == 1); next }
            x = log(s)
        } else x = s
        if (x != x) { dropped += (pass == 1); next }    # nan
    }
    pass == 1 {
        n++; sum += x
        if (n == 1 || x < lo) lo = x
        if (n == 1 || x > hi) hi = x
        next
    }
    {
        d = x - mean; m2 += d * d; m3 += d * d * d; m4 += d * d * d * d
        b = int((x - lo) / w); if (b >= bins) b = bins - 1
        count[b]++
    }
    END {
        if (n < 4) {
            printf "n=%d dropped=%d mean=nan sd=nan skew=nan kurt=nan bc=nan\n", n, dropped
            exit
        }
        sd = sqrt(m2 / (n - 1))
        skew = (m3 / n) / (sd * sd * sd)
        kurt = (m4 / n) / (sd * sd * sd * sd) - 3
        bc = (skew * skew + 1) / (kurt + 3 * (n - 1) * (n - 1) / ((n - 2) * (n - 3)))
        printf "n=%d dropped=%d mean=%.8g sd=%.8g skew=%.6g kurt=%.6g bc=%.6g\n",
            n, dropped, mean, sd, skew, kurt, bc
        print "sigma\tlo\thi\tcount\tdensity\tdensity_ln\terr" > hist
        for (b = 0; b < bins; b++) {
            a = lo + b * w; z = a + w; c = count[b] + 0
            if (mode == "log") { sa = exp(a); sz = exp(z); mid = exp((a + z) / 2) }
            else { sa = a; sz = z; mid = (a + z) / 2 }
            dens = c / (n * (sz - sa))
            dln = (mode == "log") ? c / (n * w) : ((mid > 0) ? dens * mid : 0)
            printf "%.8g\t%.8g\t%.8g\t%d\t%.8g\t%.8g\t%.8g\n",
                mid, sa, sz, c, dens, dln, (c > 0 ? dens / sqrt(c) : 0) > hist
        }
    }'

# daemon_hist GDOT: get-hist's table as hist-GDOT.tsv (same columns); its BC, its verdict
# (bimodal: two maxima of the fitted mixture and a significant dip between them) and the
# dip's significance on stdout, "nan" for what it does not give.
daemon_hist() {
    local reply
    local log=()
    [ "$MODE" != log ] || log=(log)
    reply=$(ctl get-hist bins="$BINS" "${log[@]}")
    printf '%s\n' "$reply" | awk -v out="$OUT/hist-$1.tsv" -v mode="$MODE" '
        NR == 1 {
            for (i = 2; i <= NF; i++) {
                e = index($i, "="); if (e > 1) v[substr($i, 1, e - 1)] = substr($i, e + 1)
            }
            nc = split(v["cols"], cn, ",")
            for (i = 1; i <= nc; i++) c[cn[i]] = i
            xc = ("centre" in c) ? c["centre"] : ("center" in c) ? c["center"] : 1
            dc = ("density" in c) ? c["density"] : 2
            print "sigma\tlo\thi\tcount\tdensity\tdensity_ln\terr" > out
            print (("bc" in v) ? v["bc"] : "nan"), (("bimodal" in v) ? v["bimodal"] : "nan"), \
                (("dip_sig" in v) ? v["dip_sig"] : "nan")
            next
        }
        {
            x = $xc; d = $dc
            lo = ("lo" in c) ? $c["lo"] : "nan"; hi = ("hi" in c) ? $c["hi"] : "nan"
            cnt = ("count" in c) ? $c["count"] : "nan"; err = ("err" in c) ? $c["err"] : "nan"
            printf "%s\t%s\t%s\t%s\t%s\t%.8g\t%s\n", x, lo, hi, cnt, d, d * x, err > out
        }'
}

SWITCH_KEYS="low high switches rate_strain rate_time n_solid dwell_strain_solid dwell_strain_solid_err dwell_time_solid dwell_time_solid_err frac_solid n_fluid dwell_strain_fluid dwell_strain_fluid_err dwell_time_fluid dwell_time_fluid_err frac_fluid"

# switching GDOT: with --switch-thresholds the window's own statistics (the detector was
# armed before it), else thresholds from the window just measured and a second window with
# the detector armed; a row of switches.tsv (nan when the window is not bimodal).
switching() {
    local g=$1 reply row
    if [ -n "$SW_LOW" ] || reply=$(ctl_try set-switch auto on=sxy 2> /dev/null); then
        [ -n "$SW_LOW" ] || run_wait strain="$SWITCH_STRAIN"
        reply=$(ctl get-switches)
        row=$(printf '%s\n' "$reply" | awk -v keys="$SWITCH_KEYS" -v g="$g" -v OFS='\t' '{
            for (i = 2; i <= NF; i++) { e = index($i, "="); if (e > 1) v[substr($i, 1, e - 1)] = substr($i, e + 1) }
            n = split(keys, k, " "); line = g
            for (i = 1; i <= n; i++) line = line OFS ((k[i] in v) ? v[k[i]] : "nan")
            print line }')
        # the balance of the two states, with fixed thresholds and two switches or more
        [ -z "$SW_LOW" ] || BALANCE=$(printf '%s\n' "$reply" | awk '{
            for (i = 2; i <= NF; i++) { e = index($i, "="); if (e > 1) v[substr($i, 1, e - 1)] = substr($i, e + 1) }
            s = v["frac_solid"] + 0; f = v["frac_fluid"] + 0
            if (v["switches"] + 0 >= 2) printf "%.4g\n", s < f ? s : f; else print "nan" }')
        say "gdot=$g: $(kv switches "$reply") switches ($(kv rate_strain "$reply") per strain);" \
            "dwell strain solid $(kv dwell_strain_solid "$reply") +- $(kv dwell_strain_solid_err "$reply")," \
            "fluid $(kv dwell_strain_fluid "$reply") +- $(kv dwell_strain_fluid_err "$reply")"
    else
        row=$(awk -v keys="$SWITCH_KEYS" -v g="$g" 'BEGIN { n = split(keys, k, " "); line = g
            for (i = 1; i <= n; i++) line = line "\tnan"; print line }')
        say "gdot=$g: not bimodal, no switching statistics"
    fi
    printf '%s\n' "$row" >> "$OUT/switches.tsv"
}
# measure GDOT: one rate of the scan, a row of scan.tsv.
measure() {
    local g=$1 series=$OUT/series-$1.tsv stats bcd=nan bim=nan dip=nan
    ctl set-rate "$g" > /dev/null
    run_wait strain="$SKIP"
    ctl reset-stats > /dev/null
    # get-hist bins the daemon's series, which keeps its newest CAPACITY entries: each entry
    # the mean of as many steps as the whole window needs to fit (a window of 4.6e6 steps at
    # 1.7e-6 would otherwise leave the histogram its last 6%)
    if [ "$HIST" = daemon ]; then
        local cap every
        cap=$(ctl set-series every=1 --get capacity)
        every=$(awk -v w="$WINDOW" -v g="$g" -v dt="$(ctl get-param --get dt)" -v c="$cap" 'BEGIN {
            k = w / (g * dt) / c; k = (k == int(k)) ? k : int(k) + 1; print (k < 1 ? 1 : k) }')
        ctl set-series every="$every" > /dev/null
    fi
    [ "$SWITCHES" = 0 ] || [ -z "$SW_LOW" ] || ctl set-switch low="$SW_LOW" high="$SW_HIGH" on=sxy > /dev/null
    "$RHEOCTL" "${CONN[@]}" follow stress dstrain="$DSTRAIN" --then "run strain=$WINDOW" \
        --until-event finished,stopped,unstable > "$series" 2> "$OUT/events.log" ||
        die "gdot=$g: recording failed: $(tail -n 3 "$OUT/events.log")"
    grep -q '^event finished' "$OUT/events.log" ||
        die "gdot=$g: window did not finish: $(grep '^event' "$OUT/events.log" | tail -n 1)"
    stats=$(awk -v mode="$MODE" -v bins="$BINS" -v hist="$OUT/hist-$g.tsv" "$ANALYSE" \
        "$series" "$series")
    [ "$HIST" != daemon ] || read -r bcd bim dip <<< "$(daemon_hist "$g")"
    say "gdot=$g: $stats$([ "$bcd" = nan ] || echo " bc_daemon=$bcd bimodal=$bim dip_sig=$dip")"
    BALANCE=nan
    [ "$SWITCHES" = 0 ] || switching "$g"
    printf '%s\n' "$g $stats bc_daemon=$bcd bimodal=$bim dip_sig=$dip balance=$BALANCE" | awk -v OFS='\t' '{
        for (i = 2; i <= NF; i++) { e = index($i, "="); v[substr($i, 1, e - 1)] = substr($i, e + 1) }
        print $1, v["n"], v["dropped"], v["mean"], v["sd"], v["skew"], v["kurt"], v["bc"], v["bc_daemon"], \
            v["bimodal"], v["dip_sig"], v["balance"]
    }' >> "$OUT/scan.tsv"
}

# The most bimodal rate and its neighbours in the scan: "best lower upper" (lower/upper "-"
# at the ends of the scan).  Most bimodal: of the windows the daemon calls bimodal (two
# maxima and a significant dip; get-hist's verdict) the one with the largest BC, else the
# largest BC (the daemon's when there is one): BC alone is large for a skewed single peak too.
best_rate() {
    tail -n +2 "$OUT/scan.tsv" | sort -g -k1,1 | awk -v use="$HIST" '
        function isnum(v) { return v ~ /^[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?$/ }
        {
            g[NR] = $1; b[NR] = (use == "daemon" && isnum($9)) ? $9 : $8
            ok[NR] = isnum(b[NR]); if (ok[NR]) s[NR] = b[NR] + ($10 == "1" ? 10 : 0)
            if (isnum($12)) { ok[NR] = 1; s[NR] = 100 + $12 }
        }
        END {
            k = 0
            for (i = 1; i <= NR; i++) if (ok[i] && (k == 0 || s[i] > s[k])) k = i
            if (k == 0) exit 1
            print g[k], (k > 1 ? g[k - 1] : "-"), (k < NR ? g[k + 1] : "-")
        }'
}

# hunt_one: the scan of one area fraction (PHI) into OUT: a new sample (unless --no-prepare),
# the rates and the refinement; report_one then writes best.txt and the figure.
hunt_one() {
    local best lower upper new g round
    mkdir -p "$OUT"
    setup_sample
    say "phi=$PHI n=$N: window $WINDOW strain, a record every $DSTRAIN, $BINS $MODE bins ($HIST)"
    printf 'gdot\tn\tdropped\tmean\tsd\tskew\tkurt\tbc\tbc_daemon\tbimodal\tdip_sig\tbalance\n' > "$OUT/scan.tsv"
    [ "$SWITCHES" = 0 ] || printf 'gdot\t%s\n' "$(words "$SWITCH_KEYS" | paste -s -)" > "$OUT/switches.tsv"
    for g in $(rates_down "$RATES"); do measure "$g"; done
    for ((round = 1; round <= ROUNDS && REFINE > 0; round++)); do
        read -r best lower upper <<< "$(best_rate)" || die "no rate with a usable distribution"
        [ "$lower" != - ] || lower=$(awk -v g="$best" 'BEGIN { print g / 2.15443469 }')
        [ "$upper" != - ] || upper=$(awk -v g="$best" 'BEGIN { print g * 2.15443469 }')
        # Half the new rates below the best, half above, log-spaced, endpoints left out.
        new=$(awk -v a="$lower" -v m="$best" -v b="$upper" -v k="$REFINE" 'BEGIN {
            k1 = int(k / 2); k2 = k - k1
            for (j = 1; j <= k1; j++) printf "%.4g ", a * exp(log(m / a) * j / (k1 + 1))
            for (j = 1; j <= k2; j++) printf "%.4g ", m * exp(log(b / m) * j / (k2 + 1)) }')
        say "round $round: $RANKED so far gdot=$best; refining between $lower and $upper: $new"
        for g in $(rates_down "$new"); do
            grep -q "^$g	" "$OUT/scan.tsv" || measure "$g"
        done
    done
}

# report_one: best.txt and coexistence.png of the scan in OUT (after hunt_one, or --replot).
report_one() {
    local best lower upper
    read -r best lower upper <<< "$(best_rate)" || die "no rate with a usable distribution"
    awk -v g="$best" -F'\t' 'NR == 1 { for (i = 1; i <= NF; i++) h[i] = $i; next }
        $1 == g { for (i = 1; i <= NF; i++) printf "%s=%s%s", h[i], $i, (i < NF ? " " : "\n") }' \
        "$OUT/scan.tsv" > "$OUT/best.txt"
    say "$RANKED: $(cat "$OUT/best.txt")"

    GP=$OUT/coexistence.gp
    colnum() { head -n 1 "$1" | tr '\t' '\n' | grep -nx "$2" | cut -d: -f1; }
    SER=$OUT/series-$best.tsv
    XCOL=$(colnum "$SER" strain)
    YCOL=$(colnum "$SER" sxy)
    BCCOL=$([ "$HIST" = daemon ] && echo 9 || echo 8)
    {
        echo "# Stress distributions near coexistence (phi=$PHI, N=$N): gnuplot $GP"
        png_terminal 1500 480
        echo "set output '$OUT/coexistence.png'"
        echo "set datafile separator tab"
        echo "set multiplot layout 1,3 title 'rheod, {/Symbol f} = $PHI, N = $N: $RANKED at {/Symbol g}dot = $best'"
        echo "set xlabel 'shear stress {/Symbol s}'"
        [ "$MODE" = log ] && echo "set logscale x; set format x '10^{%T}'; set ylabel 'P(ln {/Symbol s})'" ||
            echo "set ylabel 'P({/Symbol s})'"
        ycol=$([ "$MODE" = log ] && echo 6 || echo 5)
        printf "plot '%s' skip 1 using 1:%s with histeps lw 2 lc rgb '#d62728' title '{/Symbol g}dot = %s'" \
            "$OUT/hist-$best.tsv" "$ycol" "$best"
        for nb in $lower $upper; do
            [ "$nb" != - ] || continue
            printf ", \\\\\n     '%s' skip 1 using 1:%s with histeps lc rgb '#aaaaaa' title '%s'" \
                "$OUT/hist-$nb.tsv" "$ycol" "$nb"
        done
        echo
        echo "unset logscale; set format x '%g'"
        echo "set xlabel 'strain {/Symbol g}'; set ylabel 'shear stress {/Symbol s}'"
        [ "$MODE" = log ] && echo "set logscale y; set format y '10^{%T}'"
        echo "plot '$SER' skip 1 using $XCOL:$YCOL with lines lc rgb '#1f77b4' notitle"
        echo "unset logscale; set format y '%g'; set logscale x; set format x '10^{%T}'"
        echo "set xlabel 'shear rate {/Symbol g}dot'; set ylabel 'bimodality coefficient BC'"
        echo "set arrow from graph 0, first 5./9 to graph 1, first 5./9 nohead dt 2 lc rgb '#888888'"
        echo "plot '< tail -n +2 $OUT/scan.tsv | sort -g' using 1:$BCCOL with linespoints pt 7 lc rgb '#2ca02c' title 'BC (5/9 dashed)'"
        echo "unset multiplot"
    } > "$GP"
    plot "$GP"
    say "wrote $OUT/scan.tsv$([ "$SWITCHES" = 0 ] || echo ", $OUT/switches.tsv")$([ -f "$OUT/coexistence.png" ] && echo " and $OUT/coexistence.png")"
}

if [ -z "$PHIS" ]; then
    [ "$REPLOT" = 1 ] || hunt_one
    report_one
    exit 0
fi

# ---- several area fractions: a hunt each (its own sample, into DIR/phiPHI/), then the most
# bimodal (phi, rate) of all, by the same ranking as the rates of one.
TOP=$OUT
first=1
for PHI in $(words "$PHIS"); do
    OUT=$TOP/phi$PHI
    [ "$REPLOT" = 1 ] || hunt_one
    report_one
    if [ $first = 1 ]; then
        printf 'phi\t%s\n' "$(head -n 1 "$OUT/scan.tsv")" > "$TOP/hunt.tsv.tmp"
        first=0
    fi
    tail -n +2 "$OUT/scan.tsv" | awk -v phi="$PHI" '{ print phi "\t" $0 }' >> "$TOP/hunt.tsv.tmp"
done
mv -f "$TOP/hunt.tsv.tmp" "$TOP/hunt.tsv"
OUT=$TOP
awk -F'\t' -v use="$HIST" '
    function isnum(v) { return v ~ /^[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?$/ }
    NR == 1 { for (i = 1; i <= NF; i++) h[i] = $i; next }
    {
        b = (use == "daemon" && isnum($10)) ? $10 : $9
        if (isnum($13)) sc = 100 + $13
        else if (isnum(b)) sc = b + ($11 == "1" ? 10 : 0)
        else next
        if (!found || sc > best) { best = sc; line = $0; found = 1 }
    }
    END {
        if (!found) exit 1
        n = split(line, f, "\t")
        for (i = 1; i <= n; i++) printf "%s=%s%s", h[i], f[i], (i < n ? " " : "\n")
    }' "$TOP/hunt.tsv" > "$TOP/best.txt" || die "no area fraction gave a usable distribution"
say "$RANKED of phi = $PHIS: $(cat "$TOP/best.txt")"

# BC(gdot) at each phi (from its scan.tsv), the windows the daemon calls bimodal filled; and
# where switches were counted, the share of each window spent solid (switches.tsv's
# frac_solid, column 12; nan, not drawn, where the window gave no statistics)
GP=$TOP/hunt.gp
BCCOL=$([ "$HIST" = daemon ] && echo 9 || echo 8)
{
    echo "# The coexistence hunt over phi = $PHIS (N=$N): gnuplot $GP"
    if [ "$SWITCHES" = 1 ]; then png_terminal 1400 560; else png_terminal 900 560; fi
    echo "set output '$TOP/hunt.png'"
    echo "set datafile separator tab"
    [ "$SWITCHES" = 0 ] || echo "set multiplot layout 1,2 title 'rheod, N = $N: the coexistence hunt'"
    echo "set title 'bimodality against rate (filled: bimodal by get-hist)'"
    echo "set logscale x; set format x '10^{%T}'"
    echo "set xlabel 'shear rate {/Symbol g}dot'; set ylabel 'bimodality coefficient BC'"
    echo "set arrow 1 from graph 0, first 5./9 to graph 1, first 5./9 nohead dt 2 lc rgb '#888888'"
    echo "set key top left"
    sep="plot "
    i=0
    for p in $(words "$PHIS"); do
        i=$((i + 1))
        f="< tail -n +2 $TOP/phi$p/scan.tsv | sort -g"
        printf "%s'%s' using 1:%s with linespoints lc %d pt 6 title '{/Symbol f} = %s', \\\\\n" "$sep" "$f" "$BCCOL" "$i" "$p"
        printf "     '%s' using 1:(\$10 == 1 ? \$%s : 1/0) with points lc %d pt 7 ps 1.5 notitle" "$f" "$BCCOL" "$i"
        sep=$', \\\n     '
    done
    echo
    if [ "$SWITCHES" = 1 ]; then
        echo "set title 'share of the window spent solid (the switching detector)'"
        echo "set ylabel 'solid share'; set yrange [0:1]"
        echo "set arrow 1 from graph 0, first 0.5 to graph 1, first 0.5 nohead dt 2 lc rgb '#888888'"
        sep="plot "
        i=0
        for p in $(words "$PHIS"); do
            i=$((i + 1))
            printf "%s'< tail -n +2 %s | sort -g' using 1:12 with linespoints lc %d pt 7 title '{/Symbol f} = %s'" \
                "$sep" "$TOP/phi$p/switches.tsv" "$i" "$p"
            sep=$', \\\n     '
        done
        echo
        echo "unset multiplot"
    fi
} > "$GP"
plot "$GP"
say "wrote $TOP/hunt.tsv, $TOP/best.txt$([ -f "$TOP/hunt.png" ] && echo " and $TOP/hunt.png"); each phi's scan in $TOP/phiPHI/"
