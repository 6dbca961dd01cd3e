#!/usr/bin/env python3
"""MuJoCo peer of `fours run` on a rig scene (Fig. 4.20) with ideal clutches, ideal motor, exact sensors.

The same 2-DoF chain fours-rig builds (crates/fours-rig/src/physics.rs): base -> shaft on a
hinge (q0 = theta2 = u2, J2) -> plate on a hinge relative to the shaft (q1 = theta1 - theta2 =
u1, J1). Each element acts on one DoF: spring 1, bearing 1 and clutch 1 (shaft-plate) on the
plate's; spring 2, bearing 2 and clutch 2 (shaft-base) on the shaft's. Springs = joint
stiffness, viscous bearings = joint damping, Coulomb bearings = joint frictionloss, the engaged
clutch = a joint equality holding its DoF where it engaged (fours' ideal clutch is a 1.85 N·m
clamp; the springs stay below 0.1 N·m here, so a rigid hold is the same system).

MuJoCo's constraints are soft. With its default solref/solimp (20 ms, impedance 0.9-0.95) the
plate hardly ever sticks on its bearing (3 stuck samples in 120 s, fours: 128), which is another
friction law; so the equality and the friction rows get the stiffest setting MuJoCo allows at
the step (time constant 2 dt, impedance 0.9999). `--mujoco-defaults` keeps MuJoCo's own.

The law (fours_model::VelocityZeroCrossing; `powered` in crates/fours-rig/src/app.rs): at each
sample t_n, S = [1, 0] if the plate's absolute speed theta1' >= 0: clutch 2 clamps the shaft to
the base (spring 1 works); else S = [0, 1]: clutch 1 clamps the plate to the shaft (spring 2
works). S = [1, 0] before the first decision. A plate stuck on its bearing has theta1' = 0, so
S = [1, 0]; a solver leaves it creeping at ~1e-6 rad/s of either sign, so a speed below
--stick-speed (default fours' STICK_SPEED, 1e-6 rad/s) counts as 0, as fours' rig reads it.
With 0 the law takes the creep's sign, as fours' rig did until 2026-12-22 (its creep is ~1e-8
rad/s, mostly < 0).

Motor (fours' MotorModel::Ideal): M_d at the middle of each step, set as ctrl before every
mj_step. It turns the plate against the base, so it drives a fixed tendon theta1 = q0 + q1:
generalized force M_d on both DoFs, as fours' BodyLoads::generalized.

Prints JSON: for dt = T_s/steps and dt/4, the median wall time of its runs (--repeat,
--repeat-fine; model build and run, in this process: no interpreter start, no import), u1
and u2 at the end, theta1 RMS over the samples 0..N and the switches; at dt also the cost of
as many bare mj_step calls (no law, no ctrl) from a Python loop and inside C (nstep).
"""
import argparse
import json
import math
import statistics
import sys
import time
import tomllib

import mujoco

# `[plant] friction` sets (SubsystemFriction in crates/fours-model/src/plant.rs): damping
# ratios D1, D2 [-] and Coulomb torques M_fc1, M_fc2 [N·m].
FRICTION_SETS = {
    "table_4_2": ((0.023, 0.02), (0.0087, 0.0092)),
    "sec_4_4_1_inverted": ((0.0303, 0.0267), (0.00809, 0.00862)),
}


def scene_values(path):
    """The scene's values as fours reads them (crates/fours/src/setup/lumped.rs)."""
    with open(path, "rb") as f:
        s = tomllib.load(f)
    p, d = s["plant"], s.get("disturbance", {})
    if p.get("kind") != "rig" or s.get("law", {}).get("kind") != "velocity":
        sys.exit("rig_peer.py models a rig scene under the velocity law only")
    if d.get("kind") != "harmonic" or "base" in s or "initial" in s or "plate" in s.get("rig", {}):
        sys.exit("rig_peer.py models a harmonic M_d from rest, fixed base, plant.m1/m2 only")
    j1, j2, k1 = p["m1"], p.get("m2", 0.0), p["k1"]
    k2 = p.get("k2", k1)
    zeta, coulomb = FRICTION_SETS.get(p.get("friction"), ((0.0, 0.0), (0.0, 0.0)))
    zeta1, zeta2 = p.get("damping_ratio1", zeta[0]), p.get("damping_ratio2", zeta[1])
    omega0 = math.sqrt(k1 / j1)  # ω01: η_s and η_d are relative to it (Eq. 4.33)
    ts = 2 * math.pi / (s["sampling"]["eta_s"] * omega0)
    return {
        "j1": j1, "j2": j2, "k1": k1, "k2": k2,
        # Plant::with_damping_ratios: d1 = 2 D1 sqrt(k1 J1), d2 = 2 D2 sqrt(k2 (J1 + J2)).
        "d1": 2 * zeta1 * math.sqrt(k1 * j1), "d2": 2 * zeta2 * math.sqrt(k2 * (j1 + j2)),
        "fc1": p.get("coulomb1", coulomb[0]), "fc2": p.get("coulomb2", coulomb[1]),
        "amplitude": d.get("amplitude", 0.0), "omega": d.get("omega", d.get("eta_d", 0.0) * omega0),
        "ts": ts,
        # Sampler::periods_in: the run ends at the last whole period in [0, t_end].
        "samples": math.floor(s["run"]["t_end"] / ts * (1 + 1e-12)),
        "steps": s.get("rig", {}).get("steps_per_sample", 56),
    }


def mjcf(v, dt, mujoco_defaults=False):
    """The rig as MJCF. No geoms (nothing collides), no gravity (the rig axis is vertical)."""
    g = lambda x: f"{x:.17g}"
    hard = "" if mujoco_defaults else f'solref="{g(2 * dt)} 1" solimp="0.9999 0.9999 0.001"'
    fric = hard.replace("solref", "solreffriction").replace("solimp", "solimpfriction")
    joint = lambda name, k, d, fc: (f'<joint name="{name}" type="hinge" axis="0 1 0" stiffness="{g(k)}" '
                                    f'damping="{g(d)}" frictionloss="{g(fc)}" {fric}/>')
    inertia = lambda j: f'<inertial pos="0 0 0" mass="1" diaginertia="{g(j)} {g(j)} {g(j)}"/>'
    return f"""<mujoco model="fours-rig">
  <option timestep="{g(dt)}" gravity="0 0 0" integrator="Euler"/>
  <worldbody><body name="shaft">{joint("shaft", v["k2"], v["d2"], v["fc2"])}{inertia(v["j2"])}
    <body name="plate">{joint("plate", v["k1"], v["d1"], v["fc1"])}{inertia(v["j1"])}</body>
  </body></worldbody>
  <tendon><fixed name="theta1"><joint joint="shaft" coef="1"/><joint joint="plate" coef="1"/></fixed></tendon>
  <actuator><motor name="motor" tendon="theta1"/></actuator>
  <!-- in qpos order: clutch 2 holds the shaft DoF q0, clutch 1 the plate DoF q1 -->
  <equality>
    <joint name="clutch2" joint1="shaft" polycoef="0 0 0 0 0" active="true" {hard}/>
    <joint name="clutch1" joint1="plate" polycoef="0 0 0 0 0" active="false" {hard}/>
  </equality>
</mujoco>"""


def run(v, steps, stick_speed, mujoco_defaults):
    """One run from rest; returns (wall s, u1, u2, theta1 RMS, switches)."""
    t0 = time.perf_counter()
    dt = v["ts"] / steps
    model = mujoco.MjModel.from_xml_string(mjcf(v, dt, mujoco_defaults))
    data = mujoco.MjData(model)
    a, w = v["amplitude"], v["omega"]
    torque = [a * math.sin(w * (k + 0.5) * dt) for k in range(v["samples"] * steps)]
    qpos, qvel, ctrl, eq_active, eq_data = data.qpos, data.qvel, data.ctrl, data.eq_active, model.eq_data
    step = mujoco.mj_step
    held, switches, sq, k = 0, 0, 0.0, 0  # held: the DoF (= equality) clamped; 0 is S = [1, 0]
    for _ in range(v["samples"]):
        w1 = qvel[0] + qvel[1]
        want = 0 if w1 >= 0.0 or -w1 < stick_speed else 1
        if want != held:
            switches += 1
            held = want
            eq_data[held, 0] = qpos[held]  # the clutch holds its DoF where it engages
            eq_active[held], eq_active[1 - held] = 1, 0
        for tau in torque[k:k + steps]:
            ctrl[0] = tau
            step(model, data)
        k += steps
        th1 = qpos[0] + qpos[1]
        sq += th1 * th1
    wall = time.perf_counter() - t0
    return wall, float(qpos[1]), float(qpos[0]), math.sqrt(sq / (v["samples"] + 1)), switches


def bare(v, steps):
    """As many mj_step calls on the same model without the law and ctrl: MuJoCo's floor."""
    model = mujoco.MjModel.from_xml_string(mjcf(v, v["ts"] / steps))
    data = mujoco.MjData(model)
    data.qvel[1] = 0.1  # moving, so the friction rows are live
    step, n = mujoco.mj_step, v["samples"] * steps
    t0 = time.perf_counter()
    for _ in range(n):
        step(model, data)
    t1 = time.perf_counter()
    step(model, data, nstep=n)
    return t1 - t0, time.perf_counter() - t1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--steps", type=int, help="physics steps per sample (default: the scene's)")
    ap.add_argument("--repeat", type=int, default=5, help="runs at dt (median wall)")
    ap.add_argument("--repeat-fine", type=int, default=1, help="runs at dt/4 (accuracy only)")
    ap.add_argument("--stick-speed", type=float, default=1e-6, help="|theta1'| [rad/s] read as 0")
    ap.add_argument("--mujoco-defaults", action="store_true", help="MuJoCo's soft solref/solimp")
    args = ap.parse_args()
    v = scene_values(args.scene)
    steps = args.steps or v["steps"]
    out = {"mujoco": mujoco.__version__, "scene": args.scene, "samples": v["samples"], "ts": v["ts"],
           "stick_speed": args.stick_speed, "mujoco_defaults": args.mujoco_defaults}
    for name, n, repeat in (("dt", steps, args.repeat), ("dt/4", 4 * steps, args.repeat_fine)):
        runs = [run(v, n, args.stick_speed, args.mujoco_defaults) for _ in range(max(1, repeat))]
        walls = [r[0] for r in runs]
        _, u1, u2, rms, switches = runs[-1]  # every repeat ends alike (checked below)
        assert all(r[1:] == runs[0][1:] for r in runs), "repeats differ"
        out[name] = {"steps_per_sample": n, "dt": v["ts"] / n, "wall_s": statistics.median(walls),
                     "wall_all_s": walls, "u1": u1, "u2": u2, "x1_rms": rms, "switches": switches}
    out["dt"]["bare_mj_step_loop_s"], out["dt"]["bare_mj_step_nstep_s"] = bare(v, steps)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
