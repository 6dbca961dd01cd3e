#!/usr/bin/env python3
"""Writes the two synthetic rig logs of scenes/measured from runs of rig-truth.toml.

    python3 scenes/measured/make-logs.py reference a scenes/measured/reference-a.csv
    python3 scenes/measured/make-logs.py reference b scenes/measured/reference-b.csv
    fours run scenes/measured/rig-truth.toml --no-record --csv /tmp/truth-a.csv
    fours run scenes/measured/rig-truth.toml --no-record --csv /tmp/truth-b.csv \
        --set 'disturbance.file="reference-b.csv"'
    python3 scenes/measured/make-logs.py log /tmp/truth-a.csv scenes/measured/reference-a.csv scenes/measured/rig-log-a.csv 1
    python3 scenes/measured/make-logs.py log /tmp/truth-b.csv scenes/measured/reference-b.csv scenes/measured/rig-log-b.csv 2

`reference` writes the motor current reference a digital controller commands: the
multi-sine torque M_d,ref(t) = sum of a sin(eta_d w0 t + phase) (MULTISINES below, w0 of
rig-truth.toml's plant) turned into current by
K_t = 0.0585 N·m/A (the DCX32L of Eq. 4.24), quantised to 0.5 mA and updated once a
sampling period T_s (held between: rig-truth.toml drives its motor with it,
interpolation = "hold").

`log` adds to the true plate angle what a rig's logger would: the plate encoder's
quantisation (16384 counts a turn, Sec. 4.1), white noise of 2 counts, and one sample of
latency (the row logged at t_n holds the values of t_(n-1)). Angles are written in degrees;
beside them the commanded current, so the calibration scene drives its motor from the log.
"""
import csv
import math
import os
import random
import sys
import tomllib

KT = 0.0585
# (amplitude [N·m], eta_d, phase [rad]) of each log's multi-sine.
MULTISINES = {
    "a": [(0.03, 0.7, 0.0), (0.02, 1.3, 1.0), (0.015, 2.9, 2.0)],
    "b": [(0.025, 0.5, 0.0), (0.02, 1.7, 0.5), (0.01, 3.7, 1.5)],
}
truth = tomllib.load(open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "rig-truth.toml"), "rb"))


def reference(dst, components):
    omega0 = math.sqrt(truth["plant"]["k1"] / truth["plant"]["m1"])
    ts = truth["sampling"]["ts"]
    n = int(truth["run"]["t_end"] / ts) + 2
    with open(dst, "w") as f:
        f.write("# SYNTHETIC: the motor current reference of scenes/measured/rig-truth.toml, made by\n")
        f.write("# scenes/measured/make-logs.py reference (see its header); held for a sampling period.\n")
        f.write("t [s],i_ref [A]\n")
        for k in range(n):
            t = k * ts
            torque = sum(a * math.sin(eta * omega0 * t + phase) for a, eta, phase in components)
            f.write(f"{t!r},{round(torque / KT / 5e-4) * 5e-4!r}\n")


def log(src, ref, dst, seed):
    rows = [(float(r["t"]), float(r["x1"])) for r in csv.DictReader(open(src))]
    current = [float(r["i_ref [A]"]) for r in csv.DictReader(line for line in open(ref) if not line.startswith("#"))]
    count = 2 * math.pi / 16384
    rng = random.Random(seed)
    with open(dst, "w") as f:
        f.write("# SYNTHETIC, not measured: the multibody rig of scenes/measured/rig-truth.toml\n")
        f.write("# (J1 = 0.12947, k1 = 0.156, coulomb1 = 0.0068765, air gap 0.8 mm): its plate angle\n")
        f.write("# quantised to 16384 counts a turn with white noise of 2 counts, beside the motor\n")
        f.write(f"# current reference of {os.path.basename(ref)}, every row logged one sample late.\n")
        f.write(f"# Made by scenes/measured/make-logs.py log ... {seed} (see its header).\n")
        f.write("time [s],theta1 [deg],i_ref [A]\n")
        for n in range(1, len(rows)):
            theta = rows[n - 1][1] + rng.gauss(0.0, 2 * count)
            q = round(theta / count) * count
            f.write(f"{rows[n][0]!r},{math.degrees(q)!r},{current[n - 1]!r}\n")


if sys.argv[1] == "reference":
    reference(sys.argv[3], MULTISINES[sys.argv[2]])
else:
    log(sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5]))
