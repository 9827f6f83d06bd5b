#!/usr/bin/env bash
# The structure docs/design.md promises: layers import only downwards, no source file over 800 lines,
# and nothing in the repository cites files outside it. Prints what is wrong; exit 1 if anything is.
set -uo pipefail
cd "$(dirname "$0")/.."
bad=0
fail() { echo "structure: $*"; bad=1; }

up=$(grep -rln "crate::sweep" src/dataset.rs src/dataset 2>/dev/null)
[[ -z $up ]] || fail "the dataset imports the sweep: $up"
up=$(grep -rln "crate::analysis\|crate::pipeline" src/sweep src/dataset.rs src/dataset src/record.rs src/manifest 2>/dev/null)
[[ -z $up ]] || fail "a lower layer imports the analysis or the pipeline: $up"
up=$(grep -rln "crate::sweep\|crate::dataset\|crate::analysis\|crate::record" src/physics src/maneuver src/manifest 2>/dev/null)
[[ -z $up ]] || fail "physics, maneuver or manifest imports a layer above: $up"
long=$(find src -name '*.rs' -exec wc -l {} + | awk '$2 != "total" && $1 > 800 {print $2" ("$1" lines)"}')
[[ -z $long ]] || fail "source files over 800 lines: $long"
ext=$(git grep -l -e '\.\./shared' -- ':!scripts/check-structure.sh' 2>/dev/null)
[[ -z $ext ]] || fail "these cite ../shared, which a clone does not have: $ext"
[[ $bad == 0 ]] && echo "structure: ok"
exit $bad
