#!/usr/bin/env bash
# rpod against its peers, in one run: micro-benchmarks, the same Kepler leg in scipy (DOP853), pykep
# (C++ Lagrange coefficients) and heyoka (Taylor), the same leg in the J2 field in heyoka and scipy,
# end-to-end sweep throughput on 1 and 2 threads and the default (one a core and one more) with
# dispersions and Parquet, under two-body truth and under J2 and J2+drag, and peak memory from 1e5 to
# 1.5e6 runs.
# Writes bench/results.md.
#
#   bash bench/run.sh            (builds --release first; installs the peers into target/bench-venv)
set -euo pipefail
cd "$(dirname "$0")/.."
top=$(pwd)
cargo build --release --quiet
rpod=${CARGO_TARGET_DIR:-$top/target}/release/rpod
work=$(mktemp -d /tmp/rpod-bench.XXXXXX)
trap 'rm -rf "$work"' EXIT
out=bench/results.md

echo "## Machine" > "$out"
{
  echo
  echo "$(nproc) cores, $(awk '/model name/ {$1=$2=$3=""; print; exit}' /proc/cpuinfo | sed 's/^ *//'), $(free -g | awk '/Mem:/ {print $2}') GiB; $(rustc --version)"
  echo
  echo "## Micro-benchmarks (rpod bench, one core)"
  echo
  echo '```'
  "$rpod" bench --seconds 0.5
  echo '```'
} >> "$out"

venv=${CARGO_TARGET_DIR:-$top/target}/bench-venv
if [[ ! -x $venv/bin/python ]]; then
  python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check numpy scipy pykep heyoka
# pykep 3.0.1's wheel lacks four JSON files it reads at import.
site=$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
tops=$site/pykep/trajopt/gym/tops
mkdir -p "$tops"
for f in _tops_cr3bp.json _tops_twobody.json _tops_ss.json _tops_mee.json; do
  [[ -s $tops/$f ]] || echo '{}' > "$tops/$f"
done

calc() { python3 -c "print($1)"; }
# A ratio to a tenth below 100 (a goal of 2x should not read as met at 1.9), whole above.
ratio() { python3 -c "r = $1; print(f'{r:.1f}' if r < 100 else f'{r:.0f}')"; }
rpod_ns=$("$rpod" bench --seconds 0.5 | awk '$1 == "kepler_propagate" {print $2}')
{
  echo
  echo "## The same leg, one core (700 km orbit, T/16)"
  echo
  echo "| implementation | legs/s | rpod is faster by |"
  echo "|---|---|---|"
  printf '| rpod kepler::propagate (Rust) | %.3g | 1 |\n' "$(calc "1e9 / $rpod_ns")"
} >> "$out"
for peer in pykep heyoka scipy; do
  # pykep and heyoka cannot share a process: each peer runs in its own.
  line=$("$venv/bin/python" bench/peers.py "$peer" 2>/dev/null | tail -n 1) || { echo "| $peer | failed | |" >> "$out"; continue; }
  rate=$("$venv/bin/python" -c "import json,sys; print(json.loads(sys.argv[1])['legs_per_s'])" "$line")
  what=$("$venv/bin/python" -c "import json,sys; print(json.loads(sys.argv[1])['what'])" "$line")
  printf '| %s | %.3g | %.0fx |\n' "$what" "$rate" "$(calc "1e9 / $rpod_ns / $rate")" >> "$out"
done

j2_bench=$("$rpod" bench --seconds 0.5)
rpod_j2_ns=$(awk '$1 == "pair_leg_j2" {print $2}' <<< "$j2_bench")
rpod_j2_lanes_ns=$(awk '$1 == "pair_leg_j2_lanes" {print $2}' <<< "$j2_bench")
{
  echo
  echo "## The same leg in the J2 field, one core (700 km orbit, T/16)"
  echo
  echo "rpod integrates target and chaser together (two bodies) at its truths' tolerance, 1e-7; the peers"
  echo "propagate one body at 1e-8. heyoka's batch mode flies one leg in each SIMD lane a call; its two-process"
  echo "row (legs/s summed over two processes at once) is set against rpod's one-core rate times two. rpod's"
  echo "sweeps fly dispersed J2 runs four side by side (the lanes row), as heyoka's batch mode flies its four."
  echo
  echo "| implementation | legs/s | rpod alone is faster by | rpod four side by side is faster by |"
  echo "|---|---|---|---|"
  printf '| rpod Pair::propagate_from, target and chaser (Rust) | %.3g | 1 | |\n' "$(calc "1e9 / $rpod_j2_ns")"
  printf '| rpod Pair::propagate_lanes, four pairs side by side, a leg each (Rust) | %.3g | | 1 |\n' "$(calc "1e9 / $rpod_j2_lanes_ns")"
} >> "$out"
for peer in heyoka-j2 heyoka-j2-batch "heyoka-j2-batch --procs 2" scipy-j2; do
  # $peer unquoted: it may carry options.
  line=$("$venv/bin/python" bench/peers.py $peer 2>/dev/null | tail -n 1) || { echo "| $peer | failed | |" >> "$out"; continue; }
  rate=$("$venv/bin/python" -c "import json,sys; print(json.loads(sys.argv[1])['legs_per_s'])" "$line")
  what=$("$venv/bin/python" -c "import json,sys; print(json.loads(sys.argv[1])['what'])" "$line")
  procs=$("$venv/bin/python" -c "import json,sys; print(json.loads(sys.argv[1]).get('procs', 1))" "$line")
  printf '| %s | %.3g | %sx | %sx |\n' "$what" "$rate" "$(ratio "1e9 * $procs / $rpod_j2_ns / $rate")" \
    "$(ratio "1e9 * $procs / $rpod_j2_lanes_ns / $rate")" >> "$out"
done

e2e() { # manifest threads|default [pin] -> "runs/s legs/s MiB"; pin: run on core 0 alone (writer included)
  local pin=() threads=(--threads "$2")
  [[ ${3:-} == pin ]] && pin=(taskset -c 0)
  [[ $2 == default ]] && threads=()
  "${pin[@]}" "$rpod" run "$1" --out "$work/e2e" --force "${threads[@]}" 2>&1 | awk '
    /runs \(/ { for (i = 1; i <= NF; i++) { if ($i ~ /^\(/ && $(i+1) == "runs/s,") r = substr($i, 2); if ($(i+1) == "M" && $(i+2) ~ /^legs/) l = $i } }
    /peak memory/ { m = $(NF-1) }
    END { print r, l, m }'
}
{
  echo
  echo "## End to end: experiments/monte-carlo.toml (163 600 dispersed runs, Parquet written)"
  echo
  echo "| threads | runs/s | M legs/s | peak MiB |"
  echo "|---|---|---|---|"
  read -r r l m < <(e2e experiments/monte-carlo.toml 1 pin)
  echo "| 1, pinned to one core with the writer | $r | $l | $m |"
  for t in 1 2; do
    read -r r l m < <(e2e experiments/monte-carlo.toml "$t")
    echo "| $t | $r | $l | $m |"
  done
  read -r r l m < <(e2e experiments/monte-carlo.toml default)
  echo "| the default: one a core and one more ($(( $(nproc) > 1 ? $(nproc) + 1 : 1 )) on $(nproc) cores) | $r | $l | $m |"
  echo
  echo "## End to end under J2 and drag: bench/j2.toml (60 000 dispersed NMC runs, drawn altitude and inclination)"
  echo
  echo "| truth | runs/s | M legs/s | peak MiB |"
  echo "|---|---|---|---|"
  read -r r l m < <(e2e bench/j2.toml default)
  echo "| j2 | $r | $l | $m |"
  sed 's/truth = "j2"/truth = "j2+drag"/' bench/j2.toml > "$work/j2drag.toml"
  read -r r l m < <(e2e "$work/j2drag.toml" default)
  echo "| j2+drag | $r | $l | $m |"
  sed 's/truth = "j2"/truth = "zonal+drag+sun+moon+srp"/' bench/j2.toml > "$work/far.toml"
  read -r r l m < <(e2e "$work/far.toml" default)
  echo "| zonal+drag+sun+moon+srp (the far world's every term) | $r | $l | $m |"
  sed 's/truth = "j2"/truth = "zonal+drag+sun+moon"/' bench/j2.toml > "$work/far-nosrp.toml"
  read -r r l m < <(e2e "$work/far-nosrp.toml" default)
  echo "| zonal+drag+sun+moon (every term but radiation pressure) | $r | $l | $m |"
  read -r r l m < <(e2e bench/j2-fixed.toml default)
  echo "| j2, one target shared by the runs (bench/j2-fixed.toml) | $r | $l | $m |"
  echo
  echo "## Safety's cost: bench/safety-{off,watch,abort}.toml (40 000 dispersed 16-burn circles, two-body)"
  echo
  echo "| safety | runs/s, 1 thread | runs/s, 2 threads | peak MiB |"
  echo "|---|---|---|---|"
  for f in off watch abort; do
    read -r r1 _ _ < <(e2e "bench/safety-$f.toml" 1)
    read -r r2 _ m < <(e2e "bench/safety-$f.toml" 2)
    echo "| $f | $r1 | $r2 | $m |"
  done
  # The same watched runs with their abort drifts under J2 (a tenth of the runs): numerical coasts
  # and drifts, four side by side, each watched along its dense path.
  sed -e 's/^samples = 5000/samples = 500/' -e 's/^altitude_km = .*/&\ntruth = "j2"/' bench/safety-abort.toml > "$work/abort-j2.toml"
  read -r r1 _ _ < <(e2e "$work/abort-j2.toml" 1)
  read -r r2 _ m < <(e2e "$work/abort-j2.toml" 2)
  echo "| abort, under J2 (4 000 runs) | $r1 | $r2 | $m |"
  echo
  echo "## Navigation's cost: bench/navigation.toml (20 000 dispersed 16-burn NMCs, a filter with 762 updates a run)"
  echo
  echo "| threads | runs/s | M updates/s | peak MiB |"
  echo "|---|---|---|---|"
  for t in 1 2; do
    read -r r _ m < <(e2e bench/navigation.toml "$t")
    echo "| $t | $r | $(calc "round($r * 762 / 1e6, 2)") | $m |"
  done
  echo
  echo "## Guidance models end to end: bench/guidance.toml (150 003 dispersed NMC runs, 2.55 M legs)"
  echo
  echo "The same runs guided by each model about inclined targets at 400, 800 and 1200 km (the Kepler truth"
  echo "for every model). Under J2 the runs are a tenth as many (samples = 1667)."
  echo
  echo "| truth | guidance | runs/s | M legs/s | against CW | peak MiB |"
  echo "|---|---|---|---|---|---|"
  for truth in two-body j2; do
    base=""
    for g in cw ss ya exact; do
      sed "s/guidance = \"cw\"/guidance = \"$g\"/; s/truth = \"two-body\"/truth = \"$truth\"/" bench/guidance.toml > "$work/guidance.toml"
      [[ $truth == j2 ]] && sed -i 's/samples = 16667/samples = 1667/' "$work/guidance.toml"
      read -r r l m < <(e2e "$work/guidance.toml" default)
      [[ -z $base ]] && base=$l
      echo "| $truth | $g | $r | $l | $(calc "round($base / $l, 2)")x slower | $m |"
    done
  done
  # The seed study's world: a circular equatorial target, where CW flies in closed form.
  base=""
  for g in cw exact; do
    sed "s/guidance = \"cw\"/guidance = \"$g\"/; s/inclination_deg = 51.6/inclination_deg = 0.0/" bench/guidance.toml > "$work/guidance.toml"
    read -r r l m < <(e2e "$work/guidance.toml" default)
    [[ -z $base ]] && base=$l
    echo "| two-body, circular equatorial target | $g | $r | $l | $(calc "round($base / $l, 2)")x slower | $m |"
  done
  echo
  echo "## Memory against sweep size (bench/scale.toml, the default threads)"
  echo
  echo "| runs | runs/s | M legs/s | peak MiB |"
  echo "|---|---|---|---|"
  for s in 10000 100000 150000; do
    sed "s/SAMPLES/$s/" bench/scale.toml > "$work/scale.toml"
    read -r r l m < <(e2e "$work/scale.toml" default)
    echo "| $((s * 10)) | $r | $l | $m |"
  done
  echo
  echo "## Memory against sweep size, 3 cells (bench/cells3.toml: the run, then \`rpod summarize\` alone)"
  echo
  echo "| runs | runs/s | M legs/s | run's peak MiB | summarize s | summarize's peak MiB |"
  echo "|---|---|---|---|---|---|"
  for s in 50000 500000 5000000; do
    sed "s/SAMPLES/$s/" bench/cells3.toml > "$work/cells3.toml"
    read -r r l m < <(e2e "$work/cells3.toml" default)
    read -r secs kb < <(/usr/bin/time -f "%e %M" "$rpod" summarize "$work/e2e" 2>&1 >/dev/null | tail -n 1)
    echo "| $((s * 3)) | $r | $l | $m | $secs | $(calc "round($kb / 1024)") |"
  done
} >> "$out"

# The Python package, release profile (it reuses the build above), beside the command line.
"$venv/bin/pip" install --quiet --disable-pip-version-check polars ./python
{
  echo
  echo "## Python against the command line (bench/python.py: wall time, best of five)"
  echo
  "$venv/bin/python" bench/python.py "$rpod" experiments/monte-carlo.toml bench/j2.toml experiments/paper.toml
} >> "$out"
cat "$out"
