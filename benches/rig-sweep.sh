#!/usr/bin/env bash
# The rig design map (scenes/sweeps/rig-design-map.toml: 90 full-rig runs of 120 s) timed for
# issue 19's two sweep targets, in one session so that the host's drift falls on all alike:
#  - the sweep on two threads (`fours sweep --jobs 2`) against the same 90 points run as single
#    `fours run --no-record` one after another (target: ≤ 0.6×);
#  - with BASE=an older `fours` binary and BASE_SWEEP=that tree's sweep file, the sweep against
#    that build's sweep, alternating, ROUNDS times (target: ≤ 0.5×).
#
#   BASE=/tmp/fours-daa1ac0 BASE_SWEEP=/tmp/daa1ac0/scenes/sweeps/rig-design-map.toml \
#     ROUNDS=2 bash benches/rig-sweep.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${BIN:-target/release/fours}
sweep=scenes/sweeps/rig-design-map.toml
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
wall() { /usr/bin/time -f %e "$@" 2>&1 >/dev/null | tail -1; }
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
for round in $(seq 1 "${ROUNDS:-1}"); do
  s=$(wall "$bin" sweep "$sweep" --jobs 2 --no-plot --out "$out/s$round")
  line="round $round: sweep $s s"
  if [ -n "${BASE:-}" ]; then
    b=$(wall "$BASE" sweep "$BASE_SWEEP" --jobs 2 --no-plot --out "$out/b$round")
    line="$line, baseline sweep $b s, ratio $(echo "$s / $b" | bc -l | cut -c1-5)"
  fi
  echo "$line"
done
# The sweep's grid (input/specs.rs: log and linear spacing, both ends exact), point by point.
points=$(python3 -c '
r = [2 * 25 ** (i / 9) if 0 < i < 9 else (2, 50)[i // 9] for i in range(10)]
g = [0.2e-3 + i / 8 * 1.3e-3 if 0 < i < 8 else (0.2e-3, 1.5e-3)[i // 8] for i in range(9)]
for a in r:
    for b in g:
        print(repr(float(a)), repr(float(b)))')
start=$(date +%s.%N)
while read -r ratio gap; do
  "$bin" run scenes/rig/fig-4.20-harmonic.toml --no-record --set plant.m2=0 \
    --set rig.steps_per_sample=auto --set "rig.inertia_ratio=$ratio" --set "rig.air_gap=$gap" >/dev/null
done <<< "$points"
single=$(echo "$(date +%s.%N) - $start" | bc -l)
echo "90 single runs one after another: $(printf %.1f "$single") s; sweep/single of the last round: $(echo "$s / $single" | bc -l | cut -c1-5)"
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
