#!/usr/bin/env bash
# Faults on purpose (docs/durability.md): over many trials, each with the seed it prints, a sweep is
# killed (SIGKILL) at a random instant, parts are truncated or have bytes flipped, the disk fills (a
# size-limited filesystem where this machine may mount one, else a file-size limit), and two writers
# run one shard at once; each time the dataset is verified, resumed, verified again and compared
# byte for byte with the undamaged one.
#
#   bash scripts/faults.sh RPOD [RUNS] [TRIALS] [SEED]
#
# RUNS (default 1 500 000) runs of cheap two-body NMCs; TRIALS (default 50) kills and as many
# damages; SEED (default: the clock) seeds the trials: a failing trial is replayed with the SEED it
# printed and TRIALS=1. Exits 1 at the first trial whose healed dataset differs.
set -euo pipefail
rpod=$(realpath "$1")
runs=${2:-1500000}
trials=${3:-50}
seed=${4:-$(date +%s)}
work=$(mktemp -d /tmp/rpod-faults.XXXXXX)
trap 'mountpoint -q "$work/small" 2>/dev/null && umount "$work/small"; rm -rf "$work"' EXIT
RANDOM=$seed
echo "faults: $runs runs, $trials trials, seed $seed (replay: bash scripts/faults.sh RPOD $runs 1 <trial seed>)"

cat > "$work/m.toml" <<EOF
name = "faults"
seed = 7
samples = $(( runs / 4 ))
[[scenario]]
maneuver = "nmc"
size_km = [1.0, 10.0, 100.0, 1000.0]
impulses = 4
altitude_km = 2000
[scenario.dispersion]
initial_position_m = 10.0
EOF

# The dataset's own files, byte for byte (damaged/ holds what a resume moved aside; a temporary of a
# writer that may still run is left where it is, and read by nothing).
digest() {
  (cd "$1" && find runs index summary.parquet trends.parquet COMPLETE -type f ! -name '.tmp-*' | sort | xargs md5sum)
}
same() {
  digest "$work/whole" > "$work/want.md5"
  digest "$1" > "$work/got.md5"
  if ! cmp -s "$work/want.md5" "$work/got.md5"; then
    echo "faults: trial $2 (seed $3): the healed dataset differs from the undamaged one" >&2
    diff "$work/want.md5" "$work/got.md5" >&2 || true
    exit 1
  fi
}
healed() { # dir trial seed: verify (may fail), resume, verify, compare
  "$rpod" run --resume --out "$1" --quiet 2> "$work/resume.log" || { cat "$work/resume.log" >&2; exit 1; }
  "$rpod" verify "$1" > /dev/null || { "$rpod" verify "$1" >&2; exit 1; }
  same "$1" "$2" "$3"
}

t0=$(date +%s.%N)
"$rpod" run "$work/m.toml" --out "$work/whole" --quiet
t1=$(date +%s.%N)
span=$(echo "$t1 - $t0" | bc)
echo "faults: the undamaged sweep took $span s"

for ((k = 1; k <= trials; k++)); do
  # One trial replays the seed it is given; many draw theirs from it.
  if ((trials == 1)); then s=$seed; else s=$RANDOM$RANDOM; fi
  RANDOM=$s
  # Killed at a random instant of the sweep's span (its start included: the manifest, the first part).
  delay=$(echo "scale=3; $span * $((RANDOM % 1000)) / 1000" | bc)
  rm -rf "$work/k"
  "$rpod" run "$work/m.toml" --out "$work/k" --quiet 2> /dev/null &
  pid=$!
  sleep "$delay"
  kill -KILL "$pid" 2> /dev/null || true
  wait "$pid" 2> /dev/null || true
  if [[ -f "$work/k/manifest.toml" ]]; then
    healed "$work/k" "kill $k" "$s"
  fi

  # Damage: one to three parts truncated at a random length or a random byte flipped.
  rm -rf "$work/d" && cp -r "$work/whole" "$work/d"
  mapfile -t parts < <(ls "$work/d/runs"/part-*.parquet)
  for ((j = 0; j < 1 + RANDOM % 3; j++)); do
    p=${parts[$((RANDOM % ${#parts[@]}))]}
    size=$(stat -c %s "$p")
    if ((RANDOM % 2)); then
      truncate -s $((RANDOM * 32768 % size)) "$p"
    else
      at=$(( (RANDOM * 32768 + RANDOM) % size ))
      printf "\\x$(printf %02x $((RANDOM % 255 + 1)))" | dd of="$p" bs=1 seek="$at" conv=notrunc status=none
    fi
  done
  digest "$work/d" > "$work/got.md5"
  digest "$work/whole" > "$work/want.md5"
  if cmp -s "$work/want.md5" "$work/got.md5"; then continue; fi # a flip that changed nothing
  if "$rpod" verify "$work/d" > /dev/null; then
    echo "faults: damage trial $k (seed $s): verify found nothing" >&2
    exit 1
  fi
  healed "$work/d" "damage $k" "$s"
  echo "faults: trial $k of $trials (seed $s): killed after $delay s, damaged $j parts: healed to the same bytes"
done

# The disk fills: a small filesystem where one can be mounted here, else a file-size limit.
rm -rf "$work/full"
mkdir -p "$work/small"
if mount -t tmpfs -o size=$(( $(du -sk "$work/whole/runs" | cut -f1) / 2 ))k tmpfs "$work/small" 2> /dev/null; then
  what="a filesystem half the dataset's size"
  out="$work/small/full"
  if "$rpod" run "$work/m.toml" --out "$out" --quiet 2> "$work/full.log"; then
    echo "faults: the sweep fit a filesystem too small for it" >&2
    exit 1
  fi
  cp -r "$out" "$work/full"
  umount "$work/small"
else
  what="a file-size limit below a part's size"
  if (ulimit -f 200; exec "$rpod" run "$work/m.toml" --out "$work/full" --quiet 2> "$work/full.log"); then
    echo "faults: the sweep wrote past a file-size limit" >&2
    exit 1
  fi
fi
grep -q "could not write part" "$work/full.log" || { cat "$work/full.log" >&2; exit 1; }
echo "faults: $what: $(sed 's/^rpod: //' "$work/full.log")"
healed "$work/full" "disk full" "$seed"

# Two writers of one shard at once (a requeued task beside the first), then the other shard.
rm -rf "$work/two"
"$rpod" run "$work/m.toml" --out "$work/two" --shard 1/2 --quiet 2> /dev/null || true
"$rpod" run "$work/m.toml" --out "$work/two" --shard 2/2 --resume --quiet 2> "$work/a.log" &
a=$!
"$rpod" run "$work/m.toml" --out "$work/two" --shard 2/2 --resume --quiet 2> "$work/b.log" &
b=$!
wait "$a" || echo "faults: one of two writers of shard 2/2 stopped: $(tail -n 1 "$work/a.log")"
wait "$b" || echo "faults: one of two writers of shard 2/2 stopped: $(tail -n 1 "$work/b.log")"
healed "$work/two" "two writers" "$seed"
echo "faults: every trial healed to the undamaged bytes"
