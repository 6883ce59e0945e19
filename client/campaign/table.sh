#!/usr/bin/env bash
# table.sh: a campaign's finished points as the Markdown table the docs show.
#
# usage: table.sh DIR [--only REGEX]
#
# Reads DIR/results.tsv (collect.sh DIR writes it; nothing is written here) and prints one
# row per point whose id matches --only (an extended regular expression; default every
# point), ordered by N, model, phi and then the rate from the highest down:
#   | N | model | phi | rate | sigma | eta | mu_eff | bimodal | xi_int |
# model: "literal", or the preset the point ran under (id ending _presetNAME: NAME);
# sigma and eta "%.3g +- %.3g", mu_eff "%.3f +- %.3f", xi_int "%.2f" (errors one standard
# error, as collect.sh gives them); a value that is missing or not a number prints as "-".
# docs/reproduction.md's table of the deep campaign is this output, and
# tests/test_docs_in_step.sh checks that it still is.
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

DIR=
ONLY=
while [ $# -gt 0 ]; do
    case $1 in
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    --only)
        [[ $# -ge 2 && $2 != --* ]] || die "$1 needs a value"
        ONLY=$2
        shift 2
        ;;
    -*) die "unknown option $1 (--help for usage)" ;;
    *)
        [ -z "$DIR" ] || die "one campaign directory, not more ($1)"
        DIR=$1
        shift
        ;;
    esac
done
[ -n "$DIR" ] || die "usage: table.sh DIR [--only REGEX] (--help for more)"
[ -z "$ONLY" ] || require_ere --only "$ONLY"
[ -f "$DIR/results.tsv" ] || die "$DIR/results.tsv is missing: run $CAMPAIGN_LIB_DIR/collect.sh $DIR first"

# the regex through the environment: awk -v would take its backslashes as escapes
rows=$(RE=$ONLY awk -F'\t' "$CAMPAIGN_AWK"'
    BEGIN { re = ENVIRON["RE"] }
    function g3(v) { return isnum(v) ? sprintf("%.3g", v) : "-" }
    function f3(v) { return isnum(v) ? sprintf("%.3f", v) : "-" }
    function pm(a, e, fmt) { return (fmt == "g") ? g3(a) " +- " g3(e) : f3(a) " +- " f3(e) }
    NR == 1 {
        if (!header("id phi rate n sigma sigma_err eta eta_err mu_eff mu_eff_err bimodal xi_int", "table.sh")) { bad = 1; exit 1 }
        next
    }
    {
        id = $h["id"]
        if (re != "" && id !~ re) next
        model = "literal"
        if (match(id, /_preset[A-Za-z0-9.-]+$/)) model = substr(id, RSTART + 7)
        nom = nominal_rate(id, $h["rate"])
        # the sort keys (N, model, phi, minus the rate), then the row
        printf "%d\t%s\t%.6f\t%.6e\t| %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", $h["n"], model, $h["phi"], \
            -nom, $h["n"], model, $h["phi"], nom, pm($h["sigma"], $h["sigma_err"], "g"), \
            pm($h["eta"], $h["eta_err"], "g"), pm($h["mu_eff"], $h["mu_eff_err"], "f"), \
            (isnum($h["bimodal"]) ? $h["bimodal"] : "-"), (isnum($h["xi_int"]) ? sprintf("%.2f", $h["xi_int"]) : "-")
    }
    END { if (bad) exit 1 }' "$DIR/results.tsv")
[ -n "$rows" ] || die "no point of $DIR/results.tsv${ONLY:+ has an id matching $ONLY}"
echo "| N | model | phi | rate | sigma | eta | mu_eff | bimodal | xi_int |"
echo "|---|---|---|---|---|---|---|---|---|"
printf '%s\n' "$rows" | sort -t $'\t' -k1,1n -k2,2 -k3,3g -k4,4g | cut -f 5-
