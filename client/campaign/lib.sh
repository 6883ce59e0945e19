# shellcheck shell=bash
# Shared helpers of the campaign scripts (client/campaign/*.sh): sourced, not run.
#
#   say MSG / die MSG         messages on stderr (die exits 1)
#   find_bins [DIR]           sets RHEOD and RHEOCTL: DIR/rheod, else $RHEOD/$RHEOCTL, else
#                             (installed) the installation's bin/, else PATH, else build/bin
#                             of this source tree
#   expand_campaign FILE      the campaign's points on stdout, one per line:
#                             ID<TAB>key=value ... (canonical order, see below); dies with
#                             FILE:LINE: on a malformed line
#   spec_get KEY SPEC         the value of KEY in a spec line ("a=1 b=2"), or nothing
#   point_cost SPEC           the estimated particle-steps of a point (for ordering jobs)
#   source_commit             the commit of this source tree, for a result's record
#
# The campaign format is described in docs/reproduction.md.

export LC_ALL=C

CAMPAIGN_LIB_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
CAMPAIGN_SRC_DIR=$(cd "$CAMPAIGN_LIB_DIR/../.." && pwd)
# Where the binaries are, where run-campaign.sh puts a campaign (OUT) and figures.sh and
# compare.sh their figures: in a source tree its build/bin, out/ and docs/reproduction.
# Installed (cmake --install, docs/install.md), installed.sh beside this file names the
# installation's bin/ (RHEOD_INSTALLED_BINDIR), and the results go under the current
# directory (out/, figures/): the installation is no place to write.
CAMPAIGN_BIN_DIR=$CAMPAIGN_SRC_DIR/build/bin
CAMPAIGN_OUT_DIR=$CAMPAIGN_SRC_DIR/out
CAMPAIGN_FIG_DIR=$CAMPAIGN_SRC_DIR/docs/reproduction
RHEOD_INSTALLED_BINDIR=
if [ -f "$CAMPAIGN_LIB_DIR/installed.sh" ]; then
    . "$CAMPAIGN_LIB_DIR/installed.sh"
    CAMPAIGN_BIN_DIR=$RHEOD_INSTALLED_BINDIR
    CAMPAIGN_OUT_DIR=$PWD/out
    CAMPAIGN_FIG_DIR=$PWD/figures
fi

# awk functions the campaign scripts share, prepended to a program: awk "$CAMPAIGN_AWK"'...'
#   isnum(v)               v is a decimal number as rheod writes them
#   key(v)                 v as a join key, %.6g (0.80 and 0.8 are one area fraction)
#   nominal_rate(id, r)    the rate in a point's id (phi0.80_rate1e-3_n1000_seed1), or the
#                          measured mean rate r to 3 digits where the id has none or the two
#                          differ by more than a factor 2; "nan" without either
#   header(cols, who)      on a results.tsv header line: h[name] = its column; 0 (and
#                          "WHO: FILE has no column C" on stderr) when one of cols is missing
CAMPAIGN_AWK='
function isnum(v) { return v ~ /^[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?$/ }
function key(v) { return sprintf("%.6g", v + 0) }
function nominal_rate(id, rate,    nom) {
    nom = ""
    if (match(id, /_rate[^_]+_/)) nom = substr(id, RSTART + 5, RLENGTH - 6)
    if (!isnum(nom) || nom + 0 <= 0 || (isnum(rate) && (rate / nom > 2 || rate / nom < 0.5)))
        nom = isnum(rate) ? sprintf("%.3g", rate) : "nan"
    return nom
}
function header(cols, who,    i, nc, C) {
    split("", h)
    for (i = 1; i <= NF; i++) h[$i] = i
    nc = split(cols, C, " ")
    for (i = 1; i <= nc; i++) if (!(C[i] in h)) {
        printf "%s: %s has no column %s (rerun collect.sh on it)\n", who, FILENAME, C[i] > "/dev/stderr"
        return 0
    }
    return 1
}
'

say() { printf '%s: %s\n' "${0##*/}" "$*" >&2; }
die() {
    say "$*"
    exit 1
}
# require_ere OPTION REGEX: dies unless REGEX is an extended regular expression bash can
# compile (=~ says 2 for one it cannot); OPTION names it in the message
require_ere() {
    local st=0
    # shellcheck disable=SC2319 # the status of =~ itself is the point
    [[ x =~ $2 ]] || st=$?
    [ "$st" != 2 ] || die "$1: not an extended regular expression: $2"
}

# find_bins [DIR]: RHEOD and RHEOCTL, both executable, as absolute paths.
find_bins() {
    local dir=${1:-} cand
    if [ -n "$dir" ]; then
        RHEOD=$dir/rheod
        RHEOCTL=$dir/rheoctl
    else
        if [ -n "$RHEOD_INSTALLED_BINDIR" ]; then
            [ -n "${RHEOD:-}" ] || { [ -x "$CAMPAIGN_BIN_DIR/rheod" ] && RHEOD=$CAMPAIGN_BIN_DIR/rheod; }
            [ -n "${RHEOCTL:-}" ] || { [ -x "$CAMPAIGN_BIN_DIR/rheoctl" ] && RHEOCTL=$CAMPAIGN_BIN_DIR/rheoctl; }
        fi
        RHEOD=${RHEOD:-$(command -v rheod 2> /dev/null || true)}
        RHEOCTL=${RHEOCTL:-$(command -v rheoctl 2> /dev/null || true)}
        cand=$CAMPAIGN_BIN_DIR
        [ -n "$RHEOD" ] || { [ -x "$cand/rheod" ] && RHEOD=$cand/rheod; }
        [ -n "$RHEOCTL" ] || { [ -x "$cand/rheoctl" ] && RHEOCTL=$cand/rheoctl; }
    fi
    [[ -n $RHEOD && -x $RHEOD ]] || die "no rheod (give --bin BUILD/bin or set RHEOD)"
    [[ -n $RHEOCTL && -x $RHEOCTL ]] || die "no rheoctl (give --bin BUILD/bin or set RHEOCTL)"
    RHEOD=$(cd "$(dirname "$RHEOD")" && pwd)/$(basename "$RHEOD")
    RHEOCTL=$(cd "$(dirname "$RHEOCTL")" && pwd)/$(basename "$RHEOCTL")
    export RHEOD RHEOCTL
}

# The runner's own keys (everything else on a point line is a model parameter for
# set-param).  Order = the canonical order of a spec line.
CAMPAIGN_KEYS="phi rate n seed skip measure observe ckpt series_every stream_every corr_every corr_bins corr_width corr_xmin hist_bins threads series_entries ladder target_err measure_min from"

expand_campaign() {
    awk -v keys="$CAMPAIGN_KEYS" -v file="$1" "$CAMPAIGN_AWK"'
    function fail(msg) { printf "%s:%d: %s\n", file, NR, msg > "/dev/stderr"; bad = 1; exit 1 }
    function isint(v) { return v ~ /^[0-9]+$/ }
    # words of this line into L (key -> value); dies on a malformed word or a repeated key
    function words(first,    i, e, k) {
        for (k in L) delete L[k]
        for (i = first; i <= NF; i++) {
            e = index($i, "=")
            if (e < 2) fail("\"" $i "\" is not key=value")
            k = substr($i, 1, e - 1)
            if (k !~ /^[a-z][a-z0-9_]*$/) fail("bad key \"" k "\"")
            if (k in L) fail("key " k " given twice")
            if (substr($i, e + 1) == "") fail("key " k " has no value")
            L[k] = substr($i, e + 1)
        }
    }
    BEGIN {
        nk = split(keys, K, " ")
        for (i = 1; i <= nk; i++) known[K[i]] = 1
        known["phis"] = 1; known["rates"] = 1
        alt["phi"] = "phis"; alt["phis"] = "phi"; alt["rate"] = "rates"; alt["rates"] = "rate"
        D["seed"] = 1; D["observe"] = "stress,energy"
        obs_ok["stress"] = obs_ok["energy"] = obs_ok["hist"] = obs_ok["corr"] = obs_ok["series"] = 1
    }
    {
        sub(/#.*/, "")
        if (NF == 0) next
        if ($1 == "defaults") {
            words(2)
            for (k in L) D[k] = L[k]
            next
        }
        words(1)
        # a default fills what the line does not give; the phi= or phis= (rate=,
        # rates=) of the line hides the other spelling of a default
        for (k in D) if (!(k in L) && !(alt[k] in L)) L[k] = D[k]
        if (("phi" in L) + ("phis" in L) != 1) fail("give phi= or phis= (exactly one)")
        if (("rate" in L) + ("rates" in L) != 1) fail("give rate= or rates= (exactly one)")
        if (!("n" in L)) fail("n= missing")
        if (!isint(L["n"]) || L["n"] + 0 < 1) fail("n=" L["n"] " is not a positive whole number")
        if (!isint(L["seed"])) fail("seed=" L["seed"] " is not a whole number")
        if (!("skip" in L)) fail("skip= missing (strain run before measuring; 0 for none)")
        if (!("measure" in L)) fail("measure= missing (strain measured)")
        if (!isnum(L["skip"]) || L["skip"] + 0 < 0) fail("skip=" L["skip"] " is not a strain >= 0")
        if (!isnum(L["measure"]) || L["measure"] + 0 <= 0) fail("measure=" L["measure"] " is not a strain > 0")
        no = split(L["observe"], O, ",")
        for (i = 1; i <= no; i++) if (!(O[i] in obs_ok))
            fail("observe: unknown \"" O[i] "\" (stress, energy, hist, corr, series)")
        if ("from" in L) fail("from= is set by the runner (for a ladder): give ladder=NAME")
        if (("ladder" in L) && L["ladder"] !~ /^[a-z][a-z0-9_-]*$/)
            fail("ladder=" L["ladder"] " is not a name (a-z, 0-9, _ and -)")
        for (k in L) if ((k in known) && k !~ /^(phis|rates|observe|phi|rate|n|seed|skip|measure|ckpt|ladder)$/ && !isnum(L[k]))
            fail(k "=" L[k] " is not a number")
        if (("target_err" in L) && (L["target_err"] + 0 <= 0 || L["target_err"] + 0 >= 1))
            fail("target_err=" L["target_err"] " is not a relative error in (0, 1)")
        if (("measure_min" in L) && !("target_err" in L))
            fail("measure_min= needs target_err= (the window stops early only at an error target)")
        if (("measure_min" in L) && (L["measure_min"] + 0 <= 0 || L["measure_min"] + 0 > L["measure"] + 0))
            fail("measure_min=" L["measure_min"] " is not a strain in (0, measure]")
        if (("ckpt" in L) && L["ckpt"] != "auto" && (!isnum(L["ckpt"]) || L["ckpt"] + 0 <= 0))
            fail("ckpt=" L["ckpt"] " is not a strain > 0 (or auto)")
        np = split(("phis" in L) ? L["phis"] : L["phi"], PH, ",")
        nr = split(("rates" in L) ? L["rates"] : L["rate"], RA, ",")
        # model parameters in alphabetical order (insertion sort: mawk has no asort)
        m = 0
        for (k in L) if (!(k in known) && k !~ /^(n|phi|seed)$/) {
            j = ++m
            while (j > 1 && PK[j - 1] > k) { PK[j] = PK[j - 1]; j-- }
            PK[j] = k
        }
        for (a = 1; a <= np; a++) for (b = 1; b <= nr; b++) {
            phi = PH[a]; rate = RA[b]
            if (!isnum(phi) || phi + 0 <= 0 || phi + 0 >= 1) fail("phi=" phi " is not an area fraction in (0, 1)")
            if (!isnum(rate) || rate + 0 <= 0) fail("rate=" rate " is not a shear rate > 0")
            id = "phi" phi "_rate" rate "_n" L["n"] "_seed" L["seed"]
            spec = "phi=" phi " rate=" rate
            # a ladder: the points of one sample (phi, n, seed, model parameters, ladder
            # name) in the order of the file, each continued from the one before
            chain = ""
            delete L["from"]
            if ("ladder" in L) {
                chain = L["ladder"] SUBSEP phi SUBSEP L["n"] SUBSEP L["seed"]
                for (i = 1; i <= m; i++) chain = chain SUBSEP PK[i] "=" L[PK[i]]
                if (chain in last) L["from"] = last[chain]
            }
            for (i = 3; i <= nk; i++) if (K[i] in L) spec = spec " " K[i] "=" L[K[i]]
            for (i = 1; i <= m; i++) {
                spec = spec " " PK[i] "=" L[PK[i]]
                id = id "_" PK[i] L[PK[i]]
            }
            gsub(/\+/, "p", id) # 1e+2 must not read as 1e-2
            gsub(/[^A-Za-z0-9._-]/, "-", id)
            if (id in seen) fail("point " id " is also on line " seen[id])
            seen[id] = NR
            if (chain != "") last[chain] = id
            print id "\t" spec
        }
        for (i = 1; i <= m; i++) delete PK[i]
    }
    END { if (bad) exit 1 }
    ' "$1"
}

# source_commit: the commit of this source tree, with -dirty when its code (anything but
# docs/ and campaigns/, where campaigns keep their state) differs from it; for the record of
# what made a result; "unknown" outside a git checkout; installed: the version installed
source_commit() {
    local c
    [ -z "$RHEOD_INSTALLED_BINDIR" ] || { echo "installed-$RHEOD_INSTALLED_VERSION"; return; }
    c=$(git -C "$CAMPAIGN_SRC_DIR" rev-parse --short=12 HEAD 2> /dev/null) || { echo unknown; return; }
    git -C "$CAMPAIGN_SRC_DIR" diff --quiet HEAD -- . ':!docs' ':!campaigns' 2> /dev/null || c=$c-dirty
    echo "$c"
}

spec_get() {
    printf '%s\n' "$2" | awk -v k="$1" '{
        for (i = 1; i <= NF; i++) {
            e = index($i, "=")
            if (e > 1 && substr($i, 1, e - 1) == k) { print substr($i, e + 1); exit }
        }
    }'
}

# Particle-steps of a point at the default time step (dt=0.01 unless the spec sets dt).
point_cost() {
    printf '%s\n' "$1" | awk '{
        for (i = 1; i <= NF; i++) { e = index($i, "="); v[substr($i, 1, e - 1)] = substr($i, e + 1) }
        dt = ("dt" in v) ? v["dt"] : 0.01
        printf "%.6g\n", v["n"] * (v["skip"] + v["measure"]) / (v["rate"] * dt)
    }'
}
