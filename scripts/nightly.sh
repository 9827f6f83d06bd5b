#!/usr/bin/env bash
# The nightly regression: runs experiments/nightly.toml, regresses it against the committed baseline
# (data/baselines/nightly) and writes the report with the verdict at its top; exits as `rpod regress`
# does (0 nothing moved, 1 a regression, 2 bad input, 3 the system failed).
#
#   bash scripts/nightly.sh [RPOD] [OUT]     (RPOD: target/release/rpod; OUT: /tmp/rpod-nightly)
set -uo pipefail
cd "$(dirname "$0")/.."
rpod=${1:-target/release/rpod}
out=${2:-/tmp/rpod-nightly}
"$rpod" run experiments/nightly.toml --out "$out" --force --quiet || exit $?
"$rpod" report "$out" --baseline data/baselines/nightly
status=$?
echo "nightly: report at $out/report.html (exit status $status)"
exit $status
