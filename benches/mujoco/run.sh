#!/usr/bin/env bash
# fours' rig against the MuJoCo peer (rig_peer.py) on Fig. 4.20 with ideal clutches, ideal motor,
# no encoders, no recording. Each engine runs at the scene's dt, and on one grid of steps √2
# apart (T_s/7 to T_s/448), each step against its own dt/4 run (u1, u2 at the end, θ1 RMS).
# "Equal accuracy" is each engine's coarsest grid step within 1 % whose next finer step is within
# too (the error is not monotone in the step: a lone coarse step can land within by chance);
# the wall times are compared there. Both engines are scanned alike from the coarsest, so the
# figure does not depend on the scene's step. Reference rows: fours' exact engine on the same
# lumped plant, and the peer variants that explain where the engines' end states part.
#   FOURS   the binary (default target/release/fours; build it first, this script never does)
#   SCENE   default scenes/rig/fig-4.20-harmonic.toml
#   VENV    default target/bench-venv (made here, with mujoco==$MUJOCO_VERSION from PyPI)
#   REPEAT  timed runs per engine and step (median), default 5
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
FOURS=${FOURS:-$root/target/release/fours}
SCENE=${SCENE:-$root/scenes/rig/fig-4.20-harmonic.toml}
VENV=${VENV:-$root/target/bench-venv}
REPEAT=${REPEAT:-5}
MUJOCO_VERSION=4.1.0  # the version measured in the report; pinned so reruns compare alike
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/python" -m pip install -q "mujoco==$MUJOCO_VERSION"
echo "machine: $(nproc) cores, $(uptime)"
exec "$VENV/bin/python" - "$FOURS" "$SCENE" "$REPEAT" "$here/rig_peer.py" <<'EOF'
import json, os, re, statistics, subprocess, sys, tempfile, time, tomllib

fours, scene, repeat, peer = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
IDEAL = ["--set", "rig.clutch=ideal", "--set", "rig.motor=ideal", "--set", "rig.encoders=false"]
GRID = (7, 10, 14, 20, 28, 40, 56, 80, 112, 160, 224, 320, 448)  # steps per sample, ×√2 apart


def fours_run(steps, n, path=scene, sets=IDEAL):
    """n runs of `fours run`; the median process wall time and the summary's metrics."""
    args = [fours, "run", path, *sets, "--no-record"]
    if steps:
        args += ["--set", f"rig.steps_per_sample={steps}"]
    walls = []
    for _ in range(n):
        t0 = time.perf_counter()
        out = subprocess.run(args, check=True, capture_output=True, text=True).stdout
        walls.append(time.perf_counter() - t0)
    m = dict(re.findall(r"(\w+) = ([-+.\deE]+)", out.split("metrics", 1)[1]))
    return {"wall_s": statistics.median(walls), "wall_all_s": walls, "u1": float(m["u1_end"]),
            "u2": float(m["u2_end"]), "x1_rms": float(m["x1_rms"]), "switches": int(float(m["switches"]))}


def peer_run(steps, n, *extra):
    out = subprocess.run([sys.executable, peer, scene, "--steps", str(steps), "--repeat", str(n), *extra],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def errors(a, fine):  # % off the engine's own 4x-finer run
    return {k: 100 * abs(a[k] - fine[k]) / abs(fine[k]) for k in ("u1", "u2", "x1_rms")}


subprocess.run([fours, "check", scene, *IDEAL], check=True, capture_output=True)
with open(scene, "rb") as f:  # both engines start at the scene's steps per sample
    base = tomllib.load(f).get("rig", {}).get("steps_per_sample", 56)
results = {}
ok = lambda r: max(r["err"].values()) <= 1.0
for engine in ("fours", "MuJoCo"):
    def trial(steps, n):
        if engine == "fours":
            at, fine = fours_run(steps, n), fours_run(4 * steps, 1)
        else:
            j = peer_run(steps, n)
            at, fine = j["dt"], j["dt/4"]
            results.setdefault("peer", j)
        return {"steps": steps, "at": at, "fine": fine, "err": errors(at, fine)}
    first = trial(base, repeat)
    tried = {}
    def within(steps):
        if steps not in tried:
            tried[steps] = trial(steps, 1)
            print(f"{engine}: T_s/{steps}: " + ", ".join(f"{k} {v:.2f} %" for k, v in
                  tried[steps]["err"].items()), file=sys.stderr)
        return ok(tried[steps])
    chosen = next((s for s, finer in zip(GRID, GRID[1:]) if within(s) and within(finer)), None)
    # Timed with the repeats; with no such step, the finest, marked "still > 1 %" below.
    r = trial(chosen or GRID[-1], repeat)
    results[engine] = (first, r)

# References for the disagreement: fours' exact engine on the same lumped plant (the scene
# without [rig]), and the peer reading the raw sign of a stuck plate's creep, as fours' rig did
# before it read a speed below its STICK_SPEED as rest (2026-12-22).
with open(scene) as f:
    text = f.read()
text = re.sub(r"\n\[rig\]\n.*?(?=\n\[|\Z)", "\n", text, flags=re.S).replace('kind = "rig"', 'kind = "ideal"')
with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
    f.write(text)
exact = fours_run(None, 1, f.name, [])
os.unlink(f.name)
raw = peer_run(results["MuJoCo"][1]["steps"], 1, "--stick-speed", "0")
soft = peer_run(base, 1, "--mujoco-defaults")

(f1, fe), (m1, me) = results["fours"], results["MuJoCo"]
ts = results["peer"]["ts"]
rows = [("what", "fours", "MuJoCo", "ratio (fours/MuJoCo)"), ("---",) * 4]
row = lambda what, a, b, ratio="": rows.append((what, a, b, ratio))
ms = lambda s: f"{s} ({1e3 * ts / s:.3f} ms)"
row("steps per sample (dt)", ms(f1["steps"]), ms(m1["steps"]))
wall = lambda r: f"{r['wall_s']:.3f} ({min(r['wall_all_s']):.2f}–{max(r['wall_all_s']):.2f})"
row(f"wall s, median (range) of {repeat}, same dt", wall(f1["at"]), wall(m1["at"]),
    f"{f1['at']['wall_s'] / m1['at']['wall_s']:.2f}")
for k, name in (("u1", "u1 end [rad]"), ("u2", "u2 end [rad]"), ("x1_rms", "θ1 RMS [rad]"),
                ("switches", "switches")):
    row(f"{name}, dt", f"{f1['at'][k]:.4g}", f"{m1['at'][k]:.4g}")
    row(f"{name}, dt/4", f"{f1['fine'][k]:.4g}", f"{m1['fine'][k]:.4g}")
for k, name in (("u1", "u1 end"), ("u2", "u2 end"), ("x1_rms", "θ1 RMS")):
    row(f"accuracy: {name} vs own dt/4 [%]", f"{f1['err'][k]:.2f}", f"{m1['err'][k]:.2f}")
row("coarsest steps per sample within 1 %", ms(fe["steps"]), ms(me["steps"]) +
    ("" if max(me["err"].values()) <= 1 else " (still > 1 %)"))
if me is not m1 or fe is not f1:
    for k, name in (("u1", "u1 end"), ("u2", "u2 end"), ("x1_rms", "θ1 RMS")):
        row(f"  accuracy there: {name} vs own 4x finer [%]", f"{fe['err'][k]:.2f}", f"{me['err'][k]:.2f}")
row(f"wall s at equal accuracy, median (range) of {repeat}", wall(fe["at"]), wall(me["at"]),
    f"{fe['at']['wall_s'] / me['at']['wall_s']:.2f}")
row("  u1, u2, θ1 RMS there", "{u1:.4f}, {u2:.4f}, {x1_rms:.4f}".format(**fe["at"]),
    "{u1:.4f}, {u2:.4f}, {x1_rms:.4f}".format(**me["at"]))
p = results["peer"]["dt"]
row("bare mj_step, same dt: Python loop / nstep in C [s]", "", f"{p['bare_mj_step_loop_s']:.3f} / "
    f"{p['bare_mj_step_nstep_s']:.3f}")
row("ref.: fours exact engine, same lumped plant: u1, u2, θ1 RMS",
    "{u1:.4f}, {u2:.4f}, {x1_rms:.4f}".format(**exact), "")
row(f"ref.: MuJoCo, raw sign of θ1' (no stick speed), {raw['dt']['steps_per_sample']} / "
    f"{raw['dt/4']['steps_per_sample']} steps: u1, u2, θ1 RMS", "",
    "{u1:.4f}, {u2:.4f}, {x1_rms:.4f}".format(**raw["dt"]) + " / " +
    "{u1:.4f}, {u2:.4f}, {x1_rms:.4f}".format(**raw["dt/4"]))
row(f"ref.: MuJoCo's default solref/solimp, {base} / {4 * base} steps: u1, u2, θ1 RMS", "",
    "{u1:.4f}, {u2:.4f}, {x1_rms:.4f}".format(**soft["dt"]) + " / " +
    "{u1:.4f}, {u2:.4f}, {x1_rms:.4f}".format(**soft["dt/4"]))
print(f"mujoco {results['peer']['mujoco']}, fours {fours}, scene {scene}, T_s = {ts:.6g} s")
print("wall: fours = the `fours run` process; MuJoCo = model build + run inside the peer's process "
      "(its interpreter start and `import mujoco` not counted)")
for r in rows:
    print("| " + " | ".join(r) + " |")
EOF
