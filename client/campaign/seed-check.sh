#!/usr/bin/env bash
# seed-check.sh: the errors rheod reports against the scatter of independent samples, and
# a parameter's effect measured with that scatter as its error.
#
# usage: seed-check.sh DIR [DIR ...] [--out OUTDIR] [--vary KEY] [--min-seeds K]
#
# Reads DIR/results.tsv of each campaign (collect.sh DIR writes them) and groups their
# points by everything but the seed: phi (by value), the nominal rate (the one in the id,
# as compare.sh), n and the model parameters (the params column, word order ignored).  A
# group of K >= --min-seeds (default 2) different seeds is a set of independent samples of
# one state; for Q = sigma, p, mu_eff (each with rheod's error e_i, one standard error of
# its window) and, where the tables have it, ln_sd (the width of P(ln sigma), with the
# error collect.sh gives it) it gives
#   k          the seeds with a value and an error > 0
#   mean sem   the seeds' mean and its error from their scatter, sd / sqrt(k)
#   ratio      sd / rms(e_i): the scatter of one sample against the error it reports
#              (1 when the reported errors are right; < 1 when they are too large)
#   chi2_dof   sum_i (Q_i - Qw)^2 / e_i^2 / (k - 1), Qw the mean weighted by 1/e_i^2:
#              about 1 +- sqrt(2/(k-1)) when the errors are right
# and, over all groups, the pooled chi2/dof of each Q (sum of chi2 over sum of dof) with
# its expected spread sqrt(2/dof).  A seed twice in one group (the same point in two of
# the campaigns) is an error.
#
# --vary KEY (default dt) compares groups that differ only in the model parameter KEY,
# where it takes exactly two values: for each Q the change of the mean (B - A, B the larger
# value of KEY), its relative size, and z = (B - A) / sqrt(sem_A^2 + sem_B^2), the change in
# units of its error from the scatter of the seeds (not from the windows' errors).
#
# Writes aligned tables on stdout and OUTDIR/seed-check.tsv (one row per group) and
# OUTDIR/seed-check-KEY.tsv (one row per compared pair), tab-separated with a header, nan
# where a value cannot be computed (OUTDIR: the last DIR).
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

DIRS=()
OUT=
VARY=dt
MINSEEDS=2
while [ $# -gt 0 ]; do
    case $1 in
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    --out | --vary | --min-seeds)
        [[ $# -ge 2 && $2 != --* ]] || die "$1 needs a value"
        case $1 in
        --out) OUT=$2 ;;
        --vary) VARY=$2 ;;
        --min-seeds) MINSEEDS=$2 ;;
        esac
        shift 2
        ;;
    -*) die "unknown option $1 (--help for usage)" ;;
    *) DIRS+=("$1"); shift ;;
    esac
done
[ ${#DIRS[@]} -ge 1 ] || die "usage: seed-check.sh DIR [DIR ...] [--out OUTDIR] [--vary KEY] [--min-seeds K] (--help for more)"
[[ $VARY =~ ^[A-Za-z_][A-Za-z0-9_]*$ ]] || die "--vary: a parameter name (dt, mu, ...), not '$VARY'"
{ [[ $MINSEEDS =~ ^[0-9]+$ ]] && [ "$MINSEEDS" -ge 2 ]; } || die "--min-seeds: a whole number >= 2, not '$MINSEEDS'"
for d in "${DIRS[@]}"; do
    [ -d "$d" ] || die "no directory $d"
    [ -f "$d/results.tsv" ] || die "$d/results.tsv is missing: run $CAMPAIGN_LIB_DIR/collect.sh $d first"
done
[ -n "$OUT" ] || OUT=${DIRS[${#DIRS[@]} - 1]}
[ -d "$OUT" ] || die "--out: no directory $OUT"
trap 'rm -f "$OUT/seed-check.tsv.tmp" "$OUT/seed-check-$VARY.tsv.tmp"' EXIT
files=()
for d in "${DIRS[@]}"; do files+=("$d/results.tsv"); done

awk -F'\t' -v OFS='\t' -v vary="$VARY" -v minseeds="$MINSEEDS" \
    -v gtsv="$OUT/seed-check.tsv.tmp" -v vtsv="$OUT/seed-check-$VARY.tsv.tmp" "$CAMPAIGN_AWK"'
function g(v) { return (v == "nan") ? "nan" : sprintf("%.6g", v) }
# the params column (words separated by commas, as collect.sh writes it, or blanks) with its
# words sorted and joined by commas, without KEY=...; the value of KEY in vval
function norm(s, without,    w, nw, i, j, t, out) {
    nw = split(s, w, /[ ,]/)
    for (i = 2; i <= nw; i++) for (j = i; j > 1 && w[j - 1] > w[j]; j--) { t = w[j]; w[j] = w[j - 1]; w[j - 1] = t }
    out = ""; vval = ""
    for (i = 1; i <= nw; i++) {
        if (without != "" && index(w[i], without "=") == 1) { vval = substr(w[i], length(without) + 2); continue }
        out = out (out == "" ? "" : ",") w[i]
    }
    return out == "" ? "-" : out
}
FNR == 1 {
    if (!header("id phi rate n seed params sigma sigma_err p p_err mu_eff mu_eff_err", "seed-check.sh")) { bad = 1; exit 1 }
    next
}
{
    id = $h["id"]; phi = $h["phi"]; rate = $h["rate"]
    if (!isnum(phi)) next
    nom = nominal_rate(id, rate)
    par = norm($h["params"], "")
    gk = key(phi) SUBSEP key(nom) SUBSEP $h["n"] SUBSEP par
    seed = $h["seed"]
    if ((gk, seed) in seen) {
        printf "seed-check.sh: seed %s twice at phi = %s, rate = %s, n = %s, %s (%s and %s)\n", \
            seed, phi, nom, $h["n"], par, seen[gk, seed], FILENAME ": " id > "/dev/stderr"
        bad = 1; exit 1
    }
    seen[gk, seed] = FILENAME ": " id
    if (!(gk in ng)) {
        order[++ngroups] = gk; gphi[gk] = key(phi); grate[gk] = key(nom); gn[gk] = $h["n"]; gpar[gk] = par
        # the group of the same point without KEY, and the value of KEY
        rest = norm($h["params"], vary)
        vk[gk] = gphi[gk] SUBSEP grate[gk] SUBSEP gn[gk] SUBSEP rest; vv[gk] = vval; vrest[gk] = rest
    }
    m = ++ng[gk]
    for (q = 1; q <= nq; q++) {
        if (!(Q[q] in h) || !((Q[q] "_err") in h)) continue
        v = $h[Q[q]]; e = $h[Q[q] "_err"]
        if (isnum(v) && isnum(e) && e + 0 > 0) { c = ++cnt[gk, q]; X[gk, q, c] = v + 0; E[gk, q, c] = e + 0 }
    }
}
BEGIN { nq = split("sigma p mu_eff ln_sd", Q, " ") }
END {
    if (bad) exit 1
    hdr = "phi\trate\tn\tparams\tseeds"
    for (q = 1; q <= nq; q++) hdr = hdr "\t" Q[q] "_k\t" Q[q] "\t" Q[q] "_sem\t" Q[q] "_ratio\t" Q[q] "_chi2_dof"
    print hdr > gtsv
    printf "%-7s %-8s %-5s %-22s %-5s", "phi", "rate", "n", "params", "seeds"
    for (q = 1; q <= nq; q++) printf " | %-6s %-11s %-10s %-6s %-8s", Q[q] " k", "mean", "sem", "ratio", "chi2/dof"
    printf "\n"
    shown = 0
    for (i = 1; i <= ngroups; i++) {
        gk = order[i]
        if (ng[gk] < minseeds) continue
        shown++
        line = gphi[gk] OFS grate[gk] OFS gn[gk] OFS gpar[gk] OFS ng[gk]
        printf "%-7s %-8s %-5s %-22s %-5s", gphi[gk], grate[gk], gn[gk], gpar[gk], ng[gk]
        for (q = 1; q <= nq; q++) {
            k = cnt[gk, q] + 0; mean = sem = ratio = chi = "nan"
            if (k >= 2) {
                s = 0; se2 = 0; w = 0; sw = 0
                for (c = 1; c <= k; c++) { s += X[gk, q, c]; se2 += E[gk, q, c]^2; w += 1 / E[gk, q, c]^2; sw += X[gk, q, c] / E[gk, q, c]^2 }
                mean = s / k; qw = sw / w
                ss = 0; c2 = 0
                for (c = 1; c <= k; c++) { ss += (X[gk, q, c] - mean)^2; c2 += (X[gk, q, c] - qw)^2 / E[gk, q, c]^2 }
                sd = sqrt(ss / (k - 1)); sem = sd / sqrt(k); ratio = sd / sqrt(se2 / k); chi = c2 / (k - 1)
                pchi[q] += c2; pdof[q] += k - 1
                gmean[gk, q] = mean; gsem[gk, q] = sem; gk_n[gk, q] = k
            }
            line = line OFS k OFS g(mean) OFS g(sem) OFS g(ratio) OFS g(chi)
            printf " | %-6s %-11s %-10s %-6s %-8s", k, g(mean), g(sem), (ratio == "nan" ? "nan" : sprintf("%.3g", ratio)), (chi == "nan" ? "nan" : sprintf("%.3g", chi))
        }
        printf "\n"
        print line > gtsv
    }
    close(gtsv)
    if (!shown) { printf "seed-check.sh: no point has %d seeds or more\n", minseeds > "/dev/stderr"; exit 3 }
    printf "\npooled over the groups:"
    for (q = 1; q <= nq; q++)
        if (pdof[q] > 0) printf "  %s chi2/dof = %.3g (dof %d, expected 1 +- %.2g)", Q[q], pchi[q] / pdof[q], pdof[q], sqrt(2 / pdof[q])
    printf "\n"

    # ---- groups that differ only in KEY, where it takes exactly two values
    hdr = "phi\trate\tn\tparams\t" vary "_A\t" vary "_B\tk_A\tk_B"
    for (q = 1; q <= nq; q++) hdr = hdr "\t" Q[q] "_A\t" Q[q] "_A_sem\t" Q[q] "_B\t" Q[q] "_B_sem\t" Q[q] "_rel\t" Q[q] "_z"
    print hdr > vtsv
    npairs = 0
    for (i = 1; i <= ngroups; i++) {
        gk = order[i]
        if (ng[gk] < minseeds || vv[gk] == "") continue
        r = vk[gk]
        if (!(r in nv)) vorder[++nvk] = r
        nv[r]++; vg[r, nv[r]] = gk
    }
    for (i = 1; i <= nvk; i++) {
        r = vorder[i]
        if (nv[r] != 2) continue
        a = vg[r, 1]; b = vg[r, 2]
        if (vv[a] + 0 > vv[b] + 0) { t = a; a = b; b = t }
        if (!npairs++) {
            printf "\n%s: groups that differ only in %s (B - A; z from the scatter of the seeds)\n", vary, vary
            printf "%-7s %-8s %-5s %-8s %-8s %-7s", "phi", "rate", "n", vary "_A", vary "_B", "seeds"
            for (q = 1; q <= nq; q++) printf " | %-10s %-7s", Q[q] " rel", "z"
            printf "\n"
        }
        line = gphi[a] OFS grate[a] OFS gn[a] OFS vrest[a] OFS vv[a] OFS vv[b] OFS ng[a] OFS ng[b]
        printf "%-7s %-8s %-5s %-8s %-8s %-7s", gphi[a], grate[a], gn[a], vv[a], vv[b], ng[a] "," ng[b]
        for (q = 1; q <= nq; q++) {
            ma = mb = sa = sb = rel = z = "nan"
            if (((a, q) in gmean) && ((b, q) in gmean)) {
                ma = gmean[a, q]; mb = gmean[b, q]; sa = gsem[a, q]; sb = gsem[b, q]
                if (ma != 0) rel = (mb - ma) / ma
                if (sa * sa + sb * sb > 0) z = (mb - ma) / sqrt(sa * sa + sb * sb)
            }
            line = line OFS g(ma) OFS g(sa) OFS g(mb) OFS g(sb) OFS g(rel) OFS g(z)
            printf " | %-10s %-7s", (rel == "nan" ? "nan" : sprintf("%+.3g", rel)), (z == "nan" ? "nan" : sprintf("%+.2f", z))
        }
        printf "\n"
        print line > vtsv
    }
    close(vtsv)
    if (!npairs) printf "\n%s: no two groups differ only in it\n", vary
}' "${files[@]}"
mv -f "$OUT/seed-check.tsv.tmp" "$OUT/seed-check.tsv"
mv -f "$OUT/seed-check-$VARY.tsv.tmp" "$OUT/seed-check-$VARY.tsv"
say "wrote $OUT/seed-check.tsv and $OUT/seed-check-$VARY.tsv"
