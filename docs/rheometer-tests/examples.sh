#!/usr/bin/env bash
# The worked examples of docs/rheometer-tests.md: each test on a jammed (phi = 0.85) and a
# flowing (phi = 0.75) sample of the paper's suspension, N = 400, on the rheod at SOCKET;
# each example in OUT/NAME/ (results.tsv, the tables, the PNG).  About a minute.
# usage: docs/rheometer-tests/examples.sh SOCKET [OUT]
set -euo pipefail
P=$(cd "$(dirname "$0")/../../client/protocols" && pwd)
S=(--socket "${1:?usage: examples.sh SOCKET [OUT]}" --n 400 --param zeta=0.1)
E=${2:-rheometer-tests-examples}
mkdir -p "$E"
"$P/creep-recovery.sh" "${S[@]}" --phi 0.85 --stress 2e-3 --creep-time 800 --recovery-time 500 --out "$E/creep-jammed"
"$P/creep-recovery.sh" "${S[@]}" --phi 0.75 --stress 2e-4 --creep-time 1000 --recovery-time 300 --out "$E/creep-flowing"
"$P/step-strain.sh" "${S[@]}" --phi 0.85 --strain 0.01 --relax-time 500 --out "$E/step-jammed"
"$P/step-strain.sh" "${S[@]}" --phi 0.75 --strain 0.01 --relax-time 300 --out "$E/step-flowing"
"$P/start-up.sh" "${S[@]}" --phi 0.85 --rate 1e-3 --strain 2 --out "$E/startup-jammed"
"$P/start-up.sh" "${S[@]}" --phi 0.75 --rate 1e-3 --strain 2 --out "$E/startup-flowing"
"$P/yield-stress.sh" "${S[@]}" --phi 0.85 --time 2000 --out "$E/yield-jammed"
"$P/yield-stress.sh" "${S[@]}" --phi 0.75 --from 1e-5 --to 3e-3 --time 2000 --out "$E/yield-flowing"
