#!/usr/bin/env bash
# A/B speed of two builds of the CLI on the engine, the rig and a sweep, interleaved run by
# run so that the machine's load falls on both alike; prints each case's median wall time.
#
#   tests/golden/speed.sh BEFORE_DIR AFTER_DIR [REPEATS]   (each DIR holds a `fours` binary)
set -euo pipefail
cd "$(dirname "$0")/../.."
a=${1:?usage: tests/golden/speed.sh BEFORE_DIR AFTER_DIR [REPEATS]}
b=${2:?usage: tests/golden/speed.sh BEFORE_DIR AFTER_DIR [REPEATS]}
n=${3:-5}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cases=(
  "engine|run scenes/thesis/fig-3.7-extended.toml --no-record"
  "engine+recordings|run scenes/thesis/fig-3.7-extended.toml --out $out/rec"
  "rig|run scenes/rig/fig-4.20-harmonic.toml --no-record"
  "sweep|sweep scenes/sweeps/fig-6.6-shock-response-spectra.toml --out $out/sw --no-plot --jobs 1"
  "sweep-machinery|sweep scenes/thesis/table-2.3-closed-loop.toml --set run.t_end=0.0063 --vary initial.x1=0:1:20000 --out $out/sm --no-plot --jobs 1"
)
median() { sort -g | awk '{v[NR]=$1} END {print (NR%2 ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2)}'; }
printf '%-20s %10s %10s %8s\n' case before_s after_s ratio
for c in "${cases[@]}"; do
  name=${c%%|*}; args=${c#*|}
  : > "$out/a"; : > "$out/b"
  for _ in $(seq "$n"); do
    for side in a b; do
      dir=$a; [ $side = b ] && dir=$b
      s=$(date +%s.%N)
      # shellcheck disable=SC2086
      "$dir/fours" $args > /dev/null
      e=$(date +%s.%N)
      echo "$e - $s" | bc >> "$out/$side"
    done
  done
  ma=$(median < "$out/a"); mb=$(median < "$out/b")
  printf '%-20s %10.3f %10.3f %8.3f\n' "$name" "$ma" "$mb" "$(echo "$mb / $ma" | bc -l)"
done
