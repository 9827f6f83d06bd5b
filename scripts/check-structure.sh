#!/usr/bin/env bash
# What the compiler cannot keep (docs/design.md): the crate graph physics <- engine <- analysis <- the
# rpod binary is Cargo's, so this checks only that rpod-physics stays free of polars and plotters, that
# no source file is over 800 lines (clippy keeps functions within 120), and that nothing in the
# repository cites files outside it. Prints what is wrong; exit 1 if anything is.
set -uo pipefail
cd "$(dirname "$0")/.."
bad=0
fail() { echo "structure: $*"; bad=1; }

if command -v cargo >/dev/null; then
  heavy=$(cargo tree -p rpod-physics -e normal --prefix none 2>/dev/null | grep -E '^(polars|plotters|arrow|parquet)' | sort -u)
  [[ -z $heavy ]] || fail "rpod-physics depends on $(echo $heavy | tr '\n' ' ')"
  for pair in "rpod-physics:rpod-engine" "rpod-physics:rpod-analysis" "rpod-engine:rpod-analysis"; do
    low=${pair%%:*}; high=${pair##*:}
    cargo tree -p "$low" -e normal --prefix none 2>/dev/null | grep -q "^$high " &&
      fail "$low depends on $high (the crates stack physics <- engine <- analysis)"
  done
fi
long=$(find src crates tests benches -name '*.rs' -exec wc -l {} + | awk '$2 != "total" && $1 > 800 {print $2" ("$1" lines)"}')
[[ -z $long ]] || fail "source files over 800 lines: $long"
ext=$(git grep -l -e '\.\./shared' -- ':!scripts/check-structure.sh' 2>/dev/null)
[[ -z $ext ]] || fail "these cite ../shared, which a clone does not have: $ext"
[[ $bad == 0 ]] && echo "structure: ok"
exit $bad
