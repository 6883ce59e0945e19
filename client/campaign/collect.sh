#!/usr/bin/env bash
# collect.sh: the results of a campaign directory as one table.
#
# usage: collect.sh DIR
#
# Reads DIR/points/*/result.txt (the replies a finished point saved: status, get-stress,
# get-energy, and get-hist / get-corr when observed) and writes
#   DIR/results.tsv        one row per finished point, sorted by phi, rate, n, id
#   DIR/points/ID/hist-log.tsv, hist-lin.tsv, corr.tsv   the tables of those replies
#                          (header line of the reply's column names, then its rows)
# Columns of results.tsv (tab-separated, header line; nan where a point did not observe it):
#   id phi rate n seed skip measure L             the point (rate: the mean measured rate)
#   sigma sigma_err p p_err eta eta_err mu_eff mu_eff_err n1 n1_err
#   samples window steady reliable drift drift_err                    get-stress
#   power power_err diss_drag diss_drag_err diss_dashpot diss_dashpot_err diss_fric
#   diss_fric_err z z_err frac_slide frac_slide_err dv2 dv2_err budget     get-energy
#   eta_diss eta_diss_err         viscosity from the drag dissipation Gamma/(L^2 gdot^2)
#   gamma_n gamma_n_err           the paper's Gamma/(N gdot^2) = diss_drag/(N gdot^2)
#   fric_share                    diss_fric / power: the share of the work that friction takes
#   xi xi_err xi_fit a_short A B chi2_dof x_min C_min corr_samples           get-corr
#   x_zero                        where C_v(x) first crosses zero: get-corr's x_zero
#                                 (rheod >= the stats fixes), else from corr.tsv (x > 0.5,
#                                 linear interpolation between the bins around it)
#   bc bimodal ashman_d mu1 sigma1 w1 mu2 sigma2 w2 hist_n hist_outside     get-hist log
#                                 (the statistics of ln sigma)
#   bc_lin bimodal_lin            get-hist (linear)
#   params resumed sessions wall_s cpu_s steps psteps_per_s
#   x_zero_err xi_int xi_int_err  get-corr: the error of x_zero, and the integral length
#                                 xi_int = int_0^{x_zero} C_v dx with its error, which
#                                 exists wherever C_v decays (docs/observables.md; a
#                                 lower bound where C_v has no zero); Figs. 5 and 6 use it
#   modes dip_sig                 get-hist log: maxima of the fitted mixture and the
#                                 significance of the data's dip (the verdict needs both)
#   sw_low sw_high sw_bimodal switches switch_rate dwell_solid dwell_solid_err dwell_fluid
#   dwell_fluid_err frac_solid    the switching in the streamed series (series.tsv), by
#                                 rheod-series switches --auto: thresholds at the two peaks
#                                 of the series' own bimodal fit (nan and 0 switches when it
#                                 is not bimodal), switches per unit strain, mean dwell
#                                 strains with errors, the solid share of the time; nan
#                                 without a series or without rheod-series (looked for
#                                 beside $RHEOD, on PATH, in build/bin)
# Errors: eta_diss_err and gamma_n_err are diss_drag_err scaled (the rate is exact);
# the rest are rheod's.  Unfinished points are counted on stderr, not in the table.
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
case ${1:-} in -h | --help | '') sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;; esac
DIR=$1
[ -d "$DIR/points" ] || die "$DIR is not a campaign directory (no points/)"

COLS="id phi rate n seed skip measure L sigma sigma_err p p_err eta eta_err mu_eff mu_eff_err n1 n1_err samples window steady reliable drift drift_err power power_err diss_drag diss_drag_err diss_dashpot diss_dashpot_err diss_fric diss_fric_err z z_err frac_slide frac_slide_err dv2 dv2_err budget eta_diss eta_diss_err gamma_n gamma_n_err fric_share xi xi_err xi_fit a_short A B chi2_dof x_min C_min corr_samples x_zero bc bimodal ashman_d mu1 sigma1 w1 mu2 sigma2 w2 hist_n hist_outside bc_lin bimodal_lin params resumed sessions wall_s cpu_s steps psteps_per_s x_zero_err xi_int xi_int_err modes dip_sig sw_low sw_high sw_bimodal switches switch_rate dwell_solid dwell_solid_err dwell_fluid dwell_fluid_err frac_solid ln_sd ln_sd_err n_eff"

# rheod-series beside the rheod in use ($RHEOD), else on PATH, else this tree's build
SERIES_TOOL=
for c in "${RHEOD:+$(dirname "$RHEOD")/rheod-series}" "$(command -v rheod-series 2> /dev/null || true)" \
    "$CAMPAIGN_BIN_DIR/rheod-series"; do
    if [ -n "$c" ] && [ -x "$c" ]; then SERIES_TOOL=$c; break; fi
done
ndone=0
nopen=0
rows=$(mktemp)
trap 'rm -f "$rows"' EXIT
for pd in "$DIR"/points/*/; do
    pd=${pd%/}
    [ -f "$pd/point.txt" ] || continue
    if [ ! -f "$pd/done" ] || [ ! -f "$pd/result.txt" ]; then
        nopen=$((nopen + 1))
        continue
    fi
    ndone=$((ndone + 1))
    # the tables of the replies, each with a header of its column names
    awk -v dir="$pd" '
        /^> / { cmd = $0; file = ""
                if (cmd ~ /^> get-hist .* log$/) file = "hist-log.tsv"
                else if (cmd ~ /^> get-hist/) file = "hist-lin.tsv"
                else if (cmd ~ /^> get-corr/) file = "corr.tsv"
                rows = 0; next }
        file != "" && /^ok rows=/ {
            for (i = 2; i <= NF; i++) if ($i ~ /^cols=/) { c = substr($i, 6); gsub(",", "\t", c) }
            out = dir "/" file; print c > out; rows = 1; next }
        file != "" && rows { gsub(" ", "\t"); print > out }
    ' "$pd/result.txt"
    {
        echo "id=${pd##*/}"
        if [ -f "$pd/corr.tsv" ]; then
            awk -F'\t' 'NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next }
                $h["err"] < 0 { next }
                { x = $h["x"]; c = $h["C"] }
                x > 0.5 && c < 0 && px != "" { printf "corr.x_zero=%.6g\n", px + pc * (x - px) / (pc - c); found = 1; exit }
                { px = x; pc = c }
                END { if (!found) print "corr.x_zero=nan" }' "$pd/corr.tsv"
        fi
        # the switching in the streamed series, thresholds at the two peaks of its own
        # bimodal fit (rheod-series switches --auto); nothing without a series or the tool
        if [ -s "$pd/series.tsv" ] && [ -n "$SERIES_TOOL" ]; then
            "$SERIES_TOOL" switches "$pd/series.tsv" --auto 2> /dev/null |
                awk -F'\t' 'NR == 1 { for (i = 1; i <= NF; i++) h[i] = $i; next } NR == 2 { for (i = 1; i <= NF; i++) print "sw." h[i] "=" $i }'
        fi
        grep -v '^#' "$pd/point.txt" | head -n 1 | tr ' ' '\n' | sed 's/^/point./'
        cat "$pd/timing.txt" 2> /dev/null | awk '
            { for (i = 2; i <= NF; i++) { e = index($i, "="); v[substr($i, 1, e - 1)] = substr($i, e + 1) }
              s++; w += v["wall_s"]; if (v["cpu_s"] == "nan") bad = 1; else c += v["cpu_s"]; st += v["steps"] }
            END { printf "time.sessions=%d\ntime.wall_s=%.2f\ntime.cpu_s=%s\ntime.steps=%d\n", s, w, bad ? "nan" : sprintf("%.2f", c), st }'
        awk '
            /^# resumed=/ { sub(/^# /, ""); print "meta." $1; next }
            /^> / { cmd = $2; if (cmd == "get-hist") cmd = ($NF == "log") ? "hlog" : "hlin"
                    getline; for (i = 2; i <= NF; i++) print cmd "." $i }
        ' "$pd/result.txt"
    } | awk -v cols="$COLS" -v rkeys="$CAMPAIGN_KEYS" '
        { e = index($0, "="); v[substr($0, 1, e - 1)] = substr($0, e + 1) }
        function g(k) { return (k in v) ? v[k] : "nan" }
        function num(x) { return x != "nan" && x != "" }
        END {
            n = g("point.n"); rate = g("get-stress.rate"); if (!num(rate)) rate = g("point.rate")
            r["id"] = g("id"); r["phi"] = g("point.phi"); r["rate"] = rate; r["n"] = n
            r["seed"] = g("point.seed"); r["skip"] = g("point.skip"); r["measure"] = g("point.measure")
            r["L"] = g("status.L")
            split("sxy:sigma sxy_err:sigma_err p p_err eta eta_err mu_eff mu_eff_err n1 n1_err samples strain:window steady reliable drift drift_err", S, " ")
            for (i in S) { m = split(S[i], kk, ":"); r[(m == 2) ? kk[2] : kk[1]] = g("get-stress." kk[1]) }
            split("power power_err diss_drag diss_drag_err diss_dashpot diss_dashpot_err diss_fric diss_fric_err z z_err frac_slide frac_slide_err dv2 dv2_err budget eta_diss", E, " ")
            for (i in E) r[E[i]] = g("get-energy." E[i])
            dd = r["diss_drag"]; de = r["diss_drag_err"]
            r["eta_diss_err"] = (num(dd) && dd != 0 && num(r["eta_diss"])) ? sprintf("%.10g", r["eta_diss"] * de / dd) : "nan"
            if (num(dd) && num(rate) && rate != 0) {
                r["gamma_n"] = sprintf("%.10g", dd / (n * rate * rate))
                r["gamma_n_err"] = sprintf("%.10g", de / (n * rate * rate))
            } else r["gamma_n"] = r["gamma_n_err"] = "nan"
            pw = r["power"]
            r["fric_share"] = (num(pw) && pw != 0 && num(r["diss_fric"])) ? sprintf("%.6g", r["diss_fric"] / pw) : "nan"
            split("xi xi_err fit:xi_fit a:a_short A B chi2_dof x_min C_min samples:corr_samples", C, " ")
            for (i in C) { m = split(C[i], kk, ":"); r[(m == 2) ? kk[2] : kk[1]] = g("get-corr." kk[1]) }
            split("bc bimodal ashman_d mu1 sigma1 w1 mu2 sigma2 w2 n:hist_n outside:hist_outside", H, " ")
            for (i in H) { m = split(H[i], kk, ":"); r[(m == 2) ? kk[2] : kk[1]] = g("hlog." kk[1]) }
            # the daemon reports the zero (and says zero=0 without one) since the stats
            # fixes; older result files have only the table
            r["x_zero"] = ("get-corr.zero" in v) ? g("get-corr.x_zero") : g("corr.x_zero")
            r["x_zero_err"] = g("get-corr.x_zero_err")
            r["xi_int"] = g("get-corr.xi_int"); r["xi_int_err"] = g("get-corr.xi_int_err")
            r["modes"] = g("hlog.modes"); r["dip_sig"] = g("hlog.dip_sig")
            r["bc_lin"] = g("hlin.bc"); r["bimodal_lin"] = g("hlin.bimodal")
            # the width of P(ln sigma): its standard deviation, with the error of an sd of
            # n_eff independent samples, sd / sqrt(2 n_eff) (n_eff: the samples of get-hist over
            # twice their correlation time)
            r["ln_sd"] = g("hlog.sd"); r["n_eff"] = g("hlog.n_eff")
            r["ln_sd_err"] = (num(r["ln_sd"]) && num(r["n_eff"]) && r["n_eff"] > 0) ? sprintf("%.6g", r["ln_sd"] / sqrt(2 * r["n_eff"])) : "nan"
            split("low:sw_low high:sw_high bimodal:sw_bimodal switches rate_strain:switch_rate dwell_strain_solid:dwell_solid dwell_strain_solid_err:dwell_solid_err dwell_strain_fluid:dwell_fluid dwell_strain_fluid_err:dwell_fluid_err frac_solid", W, " ")
            for (i in W) { m = split(W[i], kk, ":"); r[(m == 2) ? kk[2] : kk[1]] = g("sw." kk[1]) }
            p = ""
            split(rkeys, RK, " ")
            for (i in RK) runner["point." RK[i]] = 1
            for (k in v) if (k ~ /^point\./ && !(k in runner)) p = p (p == "" ? "" : ",") substr(k, 7) "=" v[k]
            r["params"] = (p == "") ? "-" : p
            r["resumed"] = g("meta.resumed"); r["sessions"] = g("time.sessions")
            r["wall_s"] = g("time.wall_s"); r["cpu_s"] = g("time.cpu_s"); r["steps"] = g("time.steps")
            r["psteps_per_s"] = (num(r["cpu_s"]) && r["cpu_s"] > 0) ? sprintf("%.4g", n * r["steps"] / r["cpu_s"]) : "nan"
            nc = split(cols, CO, " ")
            for (i = 1; i <= nc; i++) printf "%s%s", (CO[i] in r) ? r[CO[i]] : "nan", (i < nc) ? "\t" : "\n"
        }'
done > "$rows"
{
    printf '%s\n' "$COLS" | tr ' ' '\t'
    sort -t $'\t' -k2,2g -k3,3g -k4,4g -k1,1 "$rows"
} > "$DIR/results.tsv"
say "$DIR/results.tsv: $ndone point(s)$([ "$nopen" = 0 ] || echo ", $nopen not finished (left out)")"
