#!/usr/bin/env python3
"""Writes the two synthetic rig logs of scenes/measured from runs of rig-truth.toml.

    fours run scenes/measured/rig-truth.toml --no-record --csv /tmp/truth-a.csv
    fours run scenes/measured/rig-truth.toml --no-record --csv /tmp/truth-b.csv \
        --set 'disturbance.components=[{amplitude=0.025,eta_d=0.5},{amplitude=0.02,eta_d=1.7,phase=0.5},{amplitude=0.01,eta_d=3.7,phase=1.5}]'
    python3 scenes/measured/make-logs.py /tmp/truth-a.csv scenes/measured/rig-log-a.csv 1
    python3 scenes/measured/make-logs.py /tmp/truth-b.csv scenes/measured/rig-log-b.csv 2

What a rig's logger would add to the true plate angle: the plate encoder's quantisation
(16384 counts a turn, Sec. 4.1), white noise of 2 counts, and one sample of latency (the
value logged at t_n is the angle at t_(n-1)). Angles are written in degrees.
"""
import csv
import math
import random
import sys

src, dst, seed = sys.argv[1], sys.argv[2], int(sys.argv[3])
rows = [(float(r["t"]), float(r["x1"])) for r in csv.DictReader(open(src))]
count = 2 * math.pi / 16384
rng = random.Random(seed)
with open(dst, "w") as f:
    f.write("# SYNTHETIC, not measured: the multibody rig of scenes/measured/rig-truth.toml\n")
    f.write("# (J1 = 0.12947, k1 = 0.156, coulomb1 = 0.0068765, air gap 0.8 mm), its plate angle\n")
    f.write("# quantised to 16384 counts a turn with white noise of 2 counts and logged one\n")
    f.write(f"# sample late. Made by scenes/measured/make-logs.py {seed} (see its header).\n")
    f.write("time [s],theta1 [deg]\n")
    for n in range(1, len(rows)):
        t = rows[n][0]
        theta = rows[n - 1][1] + rng.gauss(0.0, 2 * count)
        q = round(theta / count) * count
        f.write(f"{t!r},{math.degrees(q)!r}\n")
