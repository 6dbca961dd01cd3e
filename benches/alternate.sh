#!/usr/bin/env bash
# Two or more builds of `fours` timed against each other on Fig. 3.7, alternating so that a
# shared host's drift falls on all of them alike: each round runs every binary recorded, then
# with --no-record. Prints one line a run (binary, mode, wall s, user s) and each pair's
# minimum.
#
#   N=4 bash benches/alternate.sh /tmp/before/fours target/release/fours
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${SCENE:-scenes/thesis/fig-3.7-extended.toml}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
log="$out/times"
for _ in $(seq 1 "${N:-4}"); do
  for b in "$@"; do
    for mode in recorded no-record; do
      args=(--out "$out/rec"); [ "$mode" = no-record ] && args=(--no-record)
      /usr/bin/time -f "$b $mode %e %U" "$b" run "$scene" "${args[@]}" 2>&1 >/dev/null | tail -1 | tee -a "$log"
    done
  done
done
echo "minimum wall time of ${N:-4} runs:"
sort -k1,2 -k3n "$log" | awk '!seen[$1" "$2]++ {print "  " $1, $2, $3 " s"}'
