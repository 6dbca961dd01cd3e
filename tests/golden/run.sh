#!/usr/bin/env bash
# Golden outputs: runs every shipped scene (scenes/thesis, rig, examples and the plugins'
# scenes), every sweep file and every solve file with the release binaries, and keeps what a
# user sees that does not depend on the machine: each run's CSV and its summary (wall times
# removed), each sweep's and solve's table and printout. A refactor runs this before and after
# and compares with tests/golden/compare.sh.
#
#   tests/golden/run.sh OUT     (after `cargo build --release --workspace --bins --examples`)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:?usage: tests/golden/run.sh OUT}
bin=${GOLDEN_BIN:-target/release}
rm -rf "$out" && mkdir -p "$out"
jobs=${GOLDEN_JOBS:-2}

# Wall times, rates and "in N s" are the machine's, not the program's.
strip() {
  sed -E \
    -e 's/ in [0-9.e+-]+ s \([0-9.e+-]+ samples\/s\)//' \
    -e 's/ in [0-9.]+ (s|ms|min)\b.*$//' \
    -e 's/[0-9.]+ s wall//g' \
    -e '/^warning: .*estimated/d'
}

# The binary that knows a scene's plugins: a plugin's scenes run with its example binary.
binary_for() {
  case "$1" in
    plugins/air-drag/*) echo "$bin/examples/fours-air-drag" ;;
    plugins/deadband-law/*) echo "$bin/examples/fours-deadband" ;;
    plugins/hardening-springs/*) echo "$bin/examples/fours-hardening" ;;
    *) echo "$bin/fours" ;;
  esac
}

run_scene() {
  local scene=$1 rel name dir
  rel=${scene%.toml}
  dir="$out/runs/$(dirname "$rel")"
  name=$(basename "$rel")
  mkdir -p "$dir"
  set +e
  "$(binary_for "$scene")" run "$scene" --no-record --csv "$dir/$name.csv" > "$dir/$name.out" 2> "$dir/$name.err"
  echo "exit $?" >> "$dir/$name.out"
  set -e
  strip < "$dir/$name.out" > "$dir/$name.txt" && rm "$dir/$name.out"
}
export -f run_scene strip binary_for
export out bin

find scenes/thesis scenes/rig scenes/examples scenes/measured plugins/*/scenes -name '*.toml' | sort \
  | xargs -P "$jobs" -I{} bash -c 'run_scene {}'

for f in scenes/sweeps/*.toml; do
  name=$(basename "${f%.toml}")
  set +e
  "$bin/fours" sweep "$f" --out "$out/sweeps" --no-plot > "$out/sweeps-$name.out" 2>&1
  echo "exit $?" >> "$out/sweeps-$name.out"
  set -e
  strip < "$out/sweeps-$name.out" > "$out/sweeps-$name.txt" && rm "$out/sweeps-$name.out"
done

for f in scenes/solves/*.toml; do
  name=$(basename "${f%.toml}")
  set +e
  "$bin/fours" solve "$f" --out "$out/solves" > "$out/solves-$name.out" 2>&1
  echo "exit $?" >> "$out/solves-$name.out"
  set -e
  strip < "$out/solves-$name.out" > "$out/solves-$name.txt" && rm "$out/solves-$name.out"
done
# Paths in printouts name the output folder: make them relative to it.
grep -rlF "$out/" "$out" | xargs -r sed -i "s|$out/||g"
echo "golden outputs in $out: $(find "$out" -type f | wc -l) files"
