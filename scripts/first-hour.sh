#!/usr/bin/env bash
# What a new user does in the first hour, as a check: every README command and code block on fresh
# datasets, and every experiment's check, summarize, plot and replay. Fails on a non-zero exit, a
# panic, a file name over 150 characters, or a figure that did not render.
#
#   bash scripts/first-hour.sh RPOD WORK PYTHON
#
# RPOD: the rpod binary; WORK: a folder of datasets named as their experiments (`name = ...`); an
# experiment without one there is run into it. PYTHON: a python with polars, pandas and pyarrow.
set -euo pipefail
rpod=$(realpath "$1")
work=$(realpath "$2")
python=$(command -v "$3" || realpath "$3")
cd "$(dirname "$0")/.."
top=$(pwd)
log=$(mktemp /tmp/rpod-first-hour.XXXXXX)
trap 'rm -f "$log"' EXIT

# Runs a command, its output to the terminal and the log; fails on a non-zero exit or a panic.
try() {
  echo "\$ $*"
  if ! "$@" >"$log" 2>&1; then
    cat "$log"
    echo "first-hour: FAILED (exit status): $*" >&2
    exit 1
  fi
  head -n 6 "$log"
  if grep -q "panicked" "$log"; then
    cat "$log"
    echo "first-hour: FAILED (panic): $*" >&2
    exit 1
  fi
}

# Every file under $1: a name of at most 150 characters, every PNG a PNG of some size.
files_ok() {
  local long
  long=$(find -L "$1" -print | awk -F/ 'length($NF) > 150 { print }')
  if [[ -n $long ]]; then
    echo "first-hour: FAILED (file name over 150 characters): $long" >&2
    exit 1
  fi
  while IFS= read -r -d '' png; do
    if [[ $(stat -c %s "$png") -lt 1000 || $(head -c 4 "$png" | od -An -c | tr -d ' ') != '211PNG' ]]; then
      echo "first-hour: FAILED (figure not rendered): $png" >&2
      exit 1
    fi
  done < <(find -L "$1" -name '*.png' -print0)
}

echo "=== every experiment: check, run (where WORK has no dataset of it), summarize, plot, replay"
for m in experiments/*.toml; do
  name=$(sed -n 's/^name = "\(.*\)"/\1/p' "$m" | head -n 1)
  d=$work/$name
  try "$rpod" check "$m"
  [[ -d $d ]] || try "$rpod" run "$m" --out "$d" --quiet
  try "$rpod" summarize "$d"
  try "$rpod" plot "$d"
  try "$rpod" replay "$d" 0
  files_ok "$d"
done

echo "=== the README: its python blocks and its rpod commands, from a user's folder"
user=$(mktemp -d /tmp/rpod-user.XXXXXX)
trap 'rm -f "$log"; rm -rf "$user"' EXIT
ln -s "$top/experiments" "$user/experiments"
mkdir -p "$user/data/runs"
for m in experiments/*.toml; do
  name=$(sed -n 's/^name = "\(.*\)"/\1/p' "$m" | head -n 1)
  ln -s "$work/$name" "$user/data/runs/$name"
done
awk '/^```python$/ { n++; f = sprintf("'"$user"'/block-%02d.py", n); next }
     /^```$/ { f = ""; next }
     f != "" { print > f }' README.md
for b in "$user"/block-*.py; do
  (cd "$user" && try "$python" "$b")
done
# The sh blocks' rpod lines, as a user types them (placeholders in capitals, the Slurm array and the
# baseline refresh left out; a run of an experiment already run is resumed, which completes or
# confirms it).
awk '/^```sh$/ { on = 1; next } /^```$/ { on = 0; next } on { print }' README.md |
  sed -e 's/#.*$//' -e 's/[[:space:]]*$//' |
  { grep -E '^(rpod|cargo run --release --) ' || true; } |
  { grep -vE '\b[A-Z]{2,}\b|data/baselines|--shard' || true; } |
  sed -e 's/^cargo run --release -- //' -e 's/^rpod //' > "$user/commands.txt"
while read -r -a args; do
  [[ ${args[0]} == run ]] && args+=(--resume)
  (cd "$user" && try "$rpod" "${args[@]}" </dev/null)
done < "$user/commands.txt"
[[ -s $user/commands.txt ]] || { echo "first-hour: FAILED: no rpod command found in the README" >&2; exit 1; }
files_ok "$user/data/runs/"
echo "first-hour: every command, block and figure passed"
