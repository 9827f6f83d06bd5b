#!/usr/bin/env bash
# The nightly regression: runs experiments/nightly.toml, regresses it against the committed baseline
# (data/baselines/nightly) and writes the report with the verdict at its top; exits as `rpod regress`
# does (0 nothing moved, 1 a regression, 2 bad input, 3 the system failed).
#
#   bash scripts/nightly.sh [RPOD] [OUT]     (RPOD: target/release/rpod; OUT: /tmp/rpod-nightly)
set -uo pipefail
here=$(pwd)
abs() { case $1 in /*) echo "$1" ;; *) echo "$here/$1" ;; esac; }
rpod=$(abs "${1:-target/release/rpod}")
out=$(abs "${2:-/tmp/rpod-nightly}")
cd "$(dirname "$0")/.."
# Never yesterday's page: the report is written afresh or not at all.
rm -f "$out/report.html"
"$rpod" run experiments/nightly.toml --out "$out" --force --quiet || exit $?
"$rpod" report "$out" --baseline data/baselines/nightly
status=$?
if [[ -f $out/report.html ]]; then
  echo "nightly: report at $out/report.html (exit status $status)"
else
  echo "nightly: no report written (exit status $status)"
fi
exit $status
