//! The CLI as a user meets it: the README's commands, the CSV, and errors on bad input.

use super::common::fours;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A small valid scene (Table 2.3's plant for 2 s), shared with the library's validation tests.
const GOOD: &str = include_str!("small-scene.toml");

fn scene_file(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs a bad scene with --csv and checks the error names file, line and key, the exit
/// code is 2 and no output file was left behind.
fn rejects(text: &str, set: &[&str], expect: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let path = scene_file(dir.path(), text);
    let csv = dir.path().join("out.csv");
    let mut args = vec![
        "run",
        path.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ];
    for s in set {
        args.extend(["--set", s]);
    }
    let o = fours(&args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(path.to_str().unwrap()),
        "names the file: {err}"
    );
    for e in expect {
        assert!(err.contains(e), "expected {e:?} in {err}");
    }
    assert!(!csv.exists(), "no output for bad input");
}

#[test]
fn default_command_runs_fig_4_20_on_the_rig() {
    let o = fours(&[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("Fig. 4.20 on the multibody rig"), "{out}");
    // 120 s at T_s = 2π/(100 ω01) = 56.432 ms, ω01 = √(0.15/0.121) rad/s: 2126 whole periods.
    assert!(out.contains("2126 samples"), "{out}");
    assert!(out.contains("clutch locks"), "{out}");
}

#[test]
fn every_shipped_scene_is_valid() {
    let o = fours(&["list"]);
    assert!(o.status.success(), "{}", stdout(&o));
    let out = stdout(&o);
    for name in [
        "table-2.2-open-loop-d0.3",
        "table-2.3-closed-loop",
        "fig-3.5-x2-minus-96.951",
        "fig-3.6-x2-minus-32.1524",
        "fig-3.7-extended",
        "table-5.1-velocity-law",
        "table-5.1-surface-law",
        "pid-table-5.1",
        "table-4.2-free-decay-subsystem-1",
        "table-4.2-free-decay-subsystem-2",
        "table-4.2-free-decay-spring1",
        "table-4.2-free-decay-spring2",
        "table-4.2-free-decay-spring2-j2-neglected",
        "sec-4.4.1-identification-subsystem-1",
        "sec-4.4.1-identification-subsystem-2",
        "fig-4.20-reduced-rig",
        "sec-4.4.1-identification-spring1",
        "sec-4.4.1-identification-spring2",
        "fig-4.21-eta-d-8",
        "fig-4.23-amplitude-0p1",
        "fig-4.25-eta-s-120",
        "fig-5.11-surface-law-long",
        "fig-5.12-surface-law-harmonic",
        "base-shock-versine",
        "[solve] ",
        "table-4.2-regression-subsystem-1",
        "sec-4.4.1-inverted-subsystem-1",
        "table-4.2-free-decay-subsystem-1-one-period",
    ] {
        assert!(out.contains(name), "{name} missing from:\n{out}");
    }
    assert!(!out.contains("INVALID"), "{out}");
}

#[test]
fn csv_has_one_row_per_sample_in_si_units() {
    let dir = tempfile::tempdir().unwrap();
    let path = scene_file(dir.path(), GOOD);
    let csv = dir.path().join("run.csv");
    let o = fours(&[
        "run",
        path.to_str().unwrap(),
        "--set",
        "record.rate=0",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,x1,v1,x2,u1,u2,s1,s2"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    // 2 s at T_s = 2π/1000 s: 318 whole periods, 319 instants.
    assert_eq!(rows.len(), 319);
    let ts = std::f64::consts::TAU / 1000.0;
    for (n, r) in rows.iter().enumerate() {
        assert!((r[0] - n as f64 * ts).abs() < 1e-12);
        assert!((r[1] - (r[4] + r[5])).abs() < 1e-12, "x1 = u1 + u2");
        assert_eq!(r[3], r[5], "x2 = u2");
        assert_eq!(r[6] + r[7], 1.0, "one spring active under the velocity law");
        assert_eq!(r[6] == 1.0, r[2] >= 0.0, "S = [1,0] iff v1 >= 0 (Eq. 2.38)");
    }
}

#[test]
fn decimated_csv_keeps_the_envelope() {
    let dir = tempfile::tempdir().unwrap();
    let path = scene_file(dir.path(), GOOD);
    let (full, dec) = (dir.path().join("full.csv"), dir.path().join("dec.csv"));
    let p = path.to_str().unwrap();
    assert!(fours(&[
        "run",
        p,
        "--set",
        "record.rate=0",
        "--csv",
        full.to_str().unwrap()
    ])
    .status
    .success());
    assert!(fours(&[
        "run",
        p,
        "--set",
        "record.rate=20",
        "--csv",
        dec.to_str().unwrap()
    ])
    .status
    .success());
    let read = |f: &Path| -> Vec<f64> {
        std::fs::read_to_string(f)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
            .collect()
    };
    let (a, b) = (read(&full), read(&dec));
    assert!(b.len() < a.len() / 5);
    let max = |v: &[f64]| v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let min = |v: &[f64]| v.iter().cloned().fold(f64::INFINITY, f64::min);
    assert_eq!(max(&a), max(&b));
    assert_eq!(min(&a), min(&b));
}

#[test]
fn check_accepts_and_set_overrides() {
    let dir = tempfile::tempdir().unwrap();
    let path = scene_file(dir.path(), GOOD);
    let o = fours(&[
        "check",
        path.to_str().unwrap(),
        "--set",
        "sampling.eta_s=500",
        "--set",
        "law.kind=\"surface\"",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn unknown_field_names_line_and_field() {
    rejects(
        &GOOD.replace("k1 = 1.0", "k1 = 1.0\nmass = 3"),
        &[],
        &[":7:", "unknown field `mass`"],
    );
}

#[test]
fn wrong_type_names_line() {
    rejects(
        &GOOD.replace("m1 = 1.0", "m1 = \"heavy\""),
        &[],
        &[":5:", "invalid type"],
    );
}

#[test]
fn non_positive_mass_and_stiffness_name_the_range() {
    rejects(
        &GOOD.replace("m1 = 1.0", "m1 = -1.0"),
        &[],
        &[":5:", "plant.m1", "> 0"],
    );
    rejects(
        &GOOD.replace("k1 = 1.0", "k1 = 0.0"),
        &[],
        &[":6:", "plant.k1", "> 0"],
    );
}

#[test]
fn eta_s_below_two_is_rejected() {
    rejects(
        GOOD,
        &["sampling.eta_s=1.5"],
        &[":9:", "sampling.eta_s", "2 <= eta_s", "--set"],
    );
}

#[test]
fn t_end_must_be_positive() {
    rejects(
        &GOOD.replace("t_end = 2.0", "t_end = 0.0"),
        &[],
        &[":20:", "run.t_end"],
    );
}

#[test]
fn nan_and_infinity_are_rejected() {
    rejects(
        &GOOD.replace("amplitude = 1.0", "amplitude = nan"),
        &[],
        &[":16:", "disturbance.amplitude", "finite"],
    );
    rejects(
        &GOOD.replace("m1 = 1.0", "m1 = inf"),
        &[],
        &["plant.m1", "finite"],
    );
}

#[test]
fn unknown_law_lists_the_laws() {
    rejects(
        &GOOD.replace("kind = \"velocity\"", "kind = \"bangbang\""),
        &[],
        &["velocity", "surface", "pid", "duty_cycle", "fixed"],
    );
}

#[test]
fn laws_lists_every_law_with_its_keys() {
    let o = fours(&["laws"]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    for want in [
        "velocity ",
        "surface ",
        "lambda ",
        "pid ",
        "x_ref ",
        "duty_cycle ",
        "eta_sw     required",
        "d_k1       required",
        "fixed ",
        "state      required",
        "psss_open ",
        "t_close ",
        "psss_closed ",
    ] {
        assert!(out.contains(want), "{want:?} not in\n{out}");
    }
}

#[test]
fn plugins_lists_the_built_in_ones_of_the_plain_binary() {
    let o = fours(&["plugins"]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("engines      exact (built in)"), "{out}");
    assert!(
        out.contains("elements     none beyond the rig's own"),
        "{out}"
    );
    assert!(out.contains("recordings   rrd, mcap"), "{out}");
    rejects(
        GOOD,
        &["elements.fan.c=1"],
        &["elements.fan", "elements are for plant kind rig"],
    );
    rejects(
        GOOD,
        &["engine.kind=\"rk4\""],
        &[
            "engine.kind",
            "unknown engine `rk4`: the engines are none besides the exact one",
        ],
    );
}

#[test]
fn a_key_of_another_law_names_the_laws_keys() {
    rejects(
        &GOOD.replace("kind = \"velocity\"", "kind = \"surface\"\nkp = 1"),
        &[],
        &["law.kp", "is not a key of law surface (its keys: lambda)"],
    );
}

#[test]
fn missing_scene_file_is_an_input_error() {
    let o = fours(&["run", "scenes/no-such-scene.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no-such-scene.toml"));
}

#[test]
fn duty_cycle_off_the_sampling_grid_is_rejected() {
    let text = GOOD.replace(
        "kind = \"velocity\"",
        "kind = \"duty_cycle\"\neta_sw = 300\nd_k1 = 0.5",
    );
    rejects(&text, &[], &["law.eta_sw", "whole number"]);
}

#[test]
fn divergence_names_time_and_state_and_keeps_the_output() {
    let dir = tempfile::tempdir().unwrap();
    let text = GOOD
        .replace("k1 = 1.0", "k1 = 1e30")
        .replace("t_end = 2.0", "t_end = 1e-12")
        + "\n[initial]\nx1 = 1e300\n";
    let path = scene_file(dir.path(), &text);
    let csv = dir.path().join("out.csv");
    let o = fours(&[
        "run",
        path.to_str().unwrap(),
        "--set",
        "record.rate=0",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("diverged at t =") && err.contains("x1 ="),
        "{err}"
    );
    // Its spring force 1e30 · 1e300 is inf from the start: the run stops at its first
    // sample, before recording it, and the CSV keeps its header (the samples before a later
    // divergence stay: abuse::an_overflowing_lumped_run_stops_and_says_what_overflowed).
    assert!(
        err.contains("at t = 0 s") && err.contains("is not finite"),
        "{err}"
    );
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
    assert_eq!(rows, 1, "the header stays");
}

/// Runs the binary in `dir`, so default output folders (recordings/) land there.
fn fours_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fours"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

/// Width and height from a PNG's IHDR chunk, after checking the signature.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{} is a PNG", path.display());
    assert_eq!(&b[12..16], b"IHDR");
    let be = |i: usize| u32::from_be_bytes(b[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

fn svg_text(path: &Path) -> String {
    let s = std::fs::read_to_string(path).unwrap();
    assert!(s.trim_start().starts_with("<svg"), "{}", path.display());
    assert!(s.trim_end().ends_with("</svg>"), "{}", path.display());
    s
}

#[test]
fn run_with_plot_writes_the_csv_and_figures_into_recordings() {
    let dir = tempfile::tempdir().unwrap();
    let path = scene_file(dir.path(), GOOD);
    let o = fours_in(dir.path(), &["run", path.to_str().unwrap(), "--plot"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rec = dir.path().join("recordings");
    assert!(rec.join("scene.csv").is_file());
    for f in ["scene-signals.png", "scene-phase.png"] {
        let (w, h) = png_size(&rec.join(f));
        assert!(w >= 800 && h >= 600, "{f}: {w}x{h}");
    }
    let signals = svg_text(&rec.join("scene-signals.svg"));
    for label in ["x₁, u₁, u₂ [m]", "v₁ [m/s]", "s₁", "t [s]", "a small scene"] {
        assert!(signals.contains(label), "{label:?} in the signals figure");
    }
    let phase = svg_text(&rec.join("scene-phase.svg"));
    for label in ["x₁ [m]", "v₁ [m/s]"] {
        assert!(phase.contains(label), "{label:?} in the phase plane");
    }
    assert!(stdout(&o).contains("scene-phase.svg"), "lists the figures");
}

#[test]
fn plot_draws_a_csv_into_the_out_folder() {
    let dir = tempfile::tempdir().unwrap();
    let text = GOOD.replace("k1 = 1.0", "k1 = 1.0\nrotational = true");
    let path = scene_file(dir.path(), &text);
    let csv = dir.path().join("run.csv");
    let o = fours_in(
        dir.path(),
        &[
            "run",
            path.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("figs");
    let o = fours_in(
        dir.path(),
        &[
            "plot",
            csv.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--rotational",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(png_size(&out.join("run-signals.png")), (1200, 1000));
    assert_eq!(png_size(&out.join("run-phase.png")), (900, 800));
    let signals = svg_text(&out.join("run-signals.svg"));
    assert!(signals.contains("θ₁, u₁, u₂ [rad]") && signals.contains("[rad/s]"));
    assert!(
        signals.contains("run.csv"),
        "the default title is the file name"
    );
    assert!(svg_text(&out.join("run-phase.svg")).contains("θ₁ [rad]"));
}

#[test]
fn plot_rejects_a_missing_file_and_a_foreign_csv() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("none.csv");
    let o = fours_in(dir.path(), &["plot", missing.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(missing.to_str().unwrap()),
        "{}",
        stderr(&o)
    );

    let foreign = dir.path().join("other.csv");
    std::fs::write(&foreign, "a,b\n1,2\n").unwrap();
    let o = fours_in(dir.path(), &["plot", foreign.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(foreign.to_str().unwrap()) && err.contains("missing column"),
        "{err}"
    );

    let garbled = dir.path().join("garbled.csv");
    std::fs::write(
        &garbled,
        "t,x1,v1,x2,u1,u2,s1,s2\n0,0,0,0,0,0,1,0\n1,oops,0,0,0,0,1,0\n",
    )
    .unwrap();
    let o = fours_in(dir.path(), &["plot", garbled.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("garbled.csv:3") && err.contains("oops"),
        "{err}"
    );
    assert!(
        !dir.path().join("garbled-signals.png").exists(),
        "no figure for bad input"
    );
}

const RIG: &str = "scenes/rig/fig-4.20-harmonic.toml";

#[test]
fn rig_scenes_run_through_the_same_cli() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("rig.csv");
    let o = fours(&[
        "run",
        RIG,
        "--set",
        "run.t_end=3",
        "--csv",
        csv.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    let out = stdout(&o);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.contains("clutch locks"), "{out}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("t,x1,v1,x2,u1,u2,s1,s2\n"));
    // 3 s at T_s = 2π/(100 ω01) ≈ 56.4 ms: 53 whole periods, 54 instants.
    assert_eq!(text.lines().count() - 1, 54);
    let topics =
        fours_record::read::mcap_topics(&dir.path().join("fig-4.20-harmonic.mcap")).unwrap();
    for t in [
        "/signals/clutch",
        "/signals/torque",
        "/signals/energy",
        "/tf",
        "/events",
    ] {
        assert!(topics.contains_key(t), "{t} in {topics:?}");
    }
    // The rig's bodies are drawn as meshes from their parry3d shapes.
    let bodies =
        fours_record::read::mcap_scene_bodies(&dir.path().join("fig-4.20-harmonic.mcap")).unwrap();
    let names: Vec<&str> = bodies.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["base", "shaft", "ring", "plate"]);
    assert!(
        bodies.iter().all(|(_, triangles)| *triangles >= 12),
        "{bodies:?}"
    );
}

/// Fig. 4.20 on the rig with ideal clutches, motor and sensors against the exact engine on the
/// same lumped plant (the scene without its `[rig]`): the end deformations, θ1's RMS and the
/// switch count within 1 % (measured −0.12, −0.12, +0.09 % and 1085 against 1086 switches; the
/// rig at T_s/56 is within 0.02 % of its dt/4 run; the scene's T_s/20 is converged for its
/// electromagnetic clutches, not for these ideal ones). Where the plate sticks on its bearing the
/// solver leaves it creeping at ~1e-8 rad/s; read as a velocity, that sign picked S = [0, 1]
/// where θ̇1 = 0 picks [1, 0], and the rig ended 1.35 % off on u1 and 5.5 % on u2.
#[test]
fn ideal_rig_agrees_with_the_exact_engine_through_a_stuck_plate() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(RIG),
    )
    .unwrap();
    let start = text.find("\n[rig]\n").unwrap();
    let end = text[start + 1..].find("\n[").unwrap() + start + 1;
    let lumped =
        format!("{}{}", &text[..start], &text[end..]).replace("kind = \"rig\"", "kind = \"ideal\"");
    let dir = tempfile::tempdir().unwrap();
    let lumped = scene_file(dir.path(), &lumped);
    let exact = run_metrics(lumped.to_str().unwrap(), &[]);
    let ideal = [
        "rig.clutch=ideal",
        "rig.motor=ideal",
        "rig.encoders=false",
        "rig.steps_per_sample=56",
    ]
    .map(String::from);
    let rig = run_metrics(RIG, &ideal);
    for name in ["u1_end", "u2_end", "x1_rms", "switches"] {
        let (r, e) = (metric(&rig, name), metric(&exact, name));
        let off = 100.0 * (r - e) / e.abs();
        eprintln!("{name}: rig {r:.6e}, exact {e:.6e} ({off:+.3} %)");
        assert!(off.abs() < 1.0, "{name}: rig {r}, exact engine {e}");
    }
}

/// Bad rig input end to end: exit 2, the file, the key and the range named, no output left.
/// Every rule is in `setup/tests.rs`.
#[test]
fn rig_keys_are_validated() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../",
        "scenes/rig/fig-4.20-harmonic.toml"
    ))
    .unwrap();
    rejects(&text, &["rig.air_gap=0"], &["rig.air_gap", "0 < air_gap"]);
    rejects(
        &text,
        &["rig.clutch=\"magic\""],
        &["electromagnetic", "ideal"],
    );
}

/// Issue 3's bad input on a rig scene: each names the file, the key and the allowed range or
/// the names that exist.
#[test]
fn rig_inertias_can_come_from_geometry() {
    // A steel disc of 0.2 m radius and 12.2 mm: J1 = ½ ρ π h r⁴ = 0.2407 kg·m², plus
    // 0.01 kg·m² of rotor; the run's ω0 = √(kθ1/J1) shows J1 reached the rig. J2 from a ring.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/rig/fig-4.20-harmonic.toml"
    ))
    .unwrap()
    .replace("m1 = 0.121", "")
    .replace("m2 = 0.008", "")
    .replace(
        "[rig]",
        "[rig]\nplate = { density = 7850.0, outer_radius = 0.2, thickness = 0.0122, extra_inertia = 0.01 }\nshaft = { density = 7850.0, outer_radius = 0.06, inner_radius = 0.03, thickness = 0.01, extra_inertia = 0.0065 }",
    );
    let dir = tempfile::tempdir().unwrap();
    let path = scene_file(dir.path(), &text);
    let o = fours(&["run", path.to_str().unwrap(), "--set", "run.t_end=2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j1 = 0.5 * 7850.0 * std::f64::consts::PI * 0.0122 * 0.2f64.powi(4) + 0.01;
    let want = format!("ω0 = {:.6} rad/s", (0.15 / j1).sqrt());
    assert!(stdout(&o).contains(&want), "{want} in {}", stdout(&o));
    rejects(
        &text,
        &["plant.m1=0.121"],
        &["rig.plate", "either plant.m1 (J1) or rig.plate"],
    );
    rejects(
        &text,
        &["rig.plate.inner_radius=0.3"],
        &["rig.plate.inner_radius", "0 <= inner_radius < outer_radius"],
    );
    rejects(
        &text,
        &["rig.inertia_ratio=10"],
        &[
            "rig.shaft",
            "one of plant.m2, rig.inertia_ratio and rig.shaft",
        ],
    );
}

#[test]
fn a_weak_clamping_torque_is_warned_about_with_both_numbers() {
    let o = fours(&["check", RIG, "--set", "rig.clamping_torque=1.0"]);
    assert!(o.status.success());
    let o = fours(&[
        "run",
        RIG,
        "--set",
        "rig.clamping_torque=1.0",
        "--set",
        "run.t_end=0.2",
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("warning") && err.contains("1 N·m") && err.contains("1.354"),
        "{err}"
    );
}

/// A shaft lighter than the rig's step is verified for (J1/J2 > 500) is warned about with the
/// measured error.
#[test]
fn a_very_light_shaft_is_warned_about() {
    let o = fours(&[
        "check",
        RIG,
        "--set",
        "plant.m2=1e-4",
        "--set",
        "rig.ring_body=false",
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("warning") && err.contains("J1/J2 = 1210") && err.contains("above 500"),
        "{err}"
    );
    let o = fours(&["check", RIG, "--set", "plant.m2=1e-4"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("rig.ring_body = false"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn shock_scenes_report_the_criteria_of_chapter_6() {
    // Sec. 6.3.3 with γ = −0.5 at η_d = 4: the model crate's shock tests give 0.0507.
    let o = fours(&["run", "scenes/thesis/fig-6.5-eta4-4s-sis.toml"]);
    let out = stdout(&o);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.contains("x_S,max/x̂0 = 0.0507"), "{out}");
}

/// Issue 5: a versine base on the rig reports the shock criteria of Eq. 6.9, 6.10; with the
/// PID law and γ = −0.5 the 4S-SIS isolates (x_S,max/x̂0 < 1, Sec. 6.4, Fig. 6.6).
#[test]
fn rig_base_shock_reports_the_criteria_and_isolates() {
    let o = fours(&["run", "scenes/rig/base-shock-versine.toml"]);
    let out = stdout(&o);
    assert!(o.status.success(), "{}", stderr(&o));
    let ratio: f64 = out
        .split("x_S,max/x̂0 = ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|r| r.parse().ok())
        .unwrap_or_else(|| panic!("no shock line in {out}"));
    assert!(ratio < 1.0, "{out}");
    assert!(out.contains("x_R,max/x̂0 = "), "{out}");
    assert!(!out.contains("before the residual window ends"), "{out}");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/rig/base-shock-versine.toml"
    ))
    .unwrap();
    rejects(&text, &["base.amplitude=0"], &["base.amplitude", "> 0"]);
}

#[test]
fn base_keys_are_validated() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/thesis/fig-6.5-eta4-4s-sis.toml"
    ))
    .unwrap();
    rejects(&text, &["base.amplitude=0"], &["base.amplitude", "> 0"]);
    rejects(
        &text,
        &["base.omega=3"],
        &["base.omega", "not a key of base kind Versine"],
    );
    rejects(
        &text,
        &["plant.m2=0.1"],
        &["plant.m2", "massless connection point"],
    );
    // With both τ and η_d the stiffness follows from them (Eq. 6.7), so k1 must go.
    rejects(
        &text,
        &["base.eta_d=4"],
        &["plant.k1", "derived from base.tau and base.eta_d"],
    );
    rejects(
        &text,
        &["initial.gamma=-0.5"],
        &["initial.gamma", "either initial.x2 or initial.gamma"],
    );
    // Only a versine ends by itself.
    let harmonic = text
        .replace("\"versine\"", "\"harmonic\"")
        .replace("tau = 1.0", "eta_d = 10")
        .replace("t_end = 42.0", "");
    rejects(&harmonic, &[], &["run.t_end", "is required"]);
}

#[test]
fn a_spectrum_scene_derives_k1_from_eta_d_and_tau() {
    // Fig. 6.6 at η_d = 4, τ = 1 s: T0 = 4 s, so k1 = (2π/4)² and the criteria are those of
    // the fig-6.5 η_d = 4 scene, whose k1 is written out.
    let a = fours(&[
        "run",
        "scenes/thesis/fig-6.6-4s-sis-gamma-0.5.toml",
        "--set",
        "base.eta_d=4",
    ]);
    let b = fours(&["run", "scenes/thesis/fig-6.5-eta4-4s-sis.toml"]);
    let shock = |o: &Output| {
        assert!(o.status.success(), "{}", stderr(o));
        stdout(o)
            .lines()
            .find(|l| l.starts_with("shock"))
            .map(|l| l.split(" over").next().unwrap().to_string())
            .unwrap()
    };
    assert_eq!(shock(&a), shock(&b));
    assert!(shock(&a).contains("0.0507"), "{}", shock(&a));
}

#[test]
fn plot_draws_a_recording_too() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let o = fours(&[
        "run",
        "scenes/thesis/table-5.1-surface-law.toml",
        "--out",
        d,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mcap = dir.path().join("table-5.1-surface-law.mcap");
    let o = fours(&["plot", mcap.to_str().unwrap(), "--out", d]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg =
        std::fs::read_to_string(dir.path().join("table-5.1-surface-law-signals.svg")).unwrap();
    assert!(
        svg.contains("rad"),
        "a rotational scene is labelled in rad, from the scene the recording carries"
    );
    assert!(dir.path().join("table-5.1-surface-law-phase.png").exists());
    // The .rrd of the same run draws the same figure.
    let rrd_dir = dir.path().join("from-rrd");
    let rrd = dir.path().join("table-5.1-surface-law.rrd");
    let o = fours(&[
        "plot",
        rrd.to_str().unwrap(),
        "--out",
        rrd_dir.to_str().unwrap(),
        "--rotational",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let from_rrd =
        std::fs::read_to_string(rrd_dir.join("table-5.1-surface-law-signals.svg")).unwrap();
    // The same data (times rounded to the nanosecond in the .rrd) draws nearly the same file.
    assert!(from_rrd.contains("rad"));
    assert!((from_rrd.len() as f64 - svg.len() as f64).abs() < 0.01 * svg.len() as f64);
}

#[test]
fn rig_events_report_locks_slips_and_motor_saturation() {
    let dir = tempfile::tempdir().unwrap();
    // M̂_d = 0.12 N·m asks for more than the motor's M_dmax = 0.1 N·m (Table 4.1).
    let o = fours(&[
        "run",
        RIG,
        "--set",
        "disturbance.amplitude=0.12",
        "--set",
        "run.t_end=5",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let events =
        fours_record::read::mcap_events(&dir.path().join("fig-4.20-harmonic.mcap")).unwrap();
    assert!(
        events.iter().any(|e| e.starts_with("switch to S =")),
        "{events:?}"
    );
    assert!(
        events
            .iter()
            .any(|e| e.contains("locked") && e.contains("ms after its command")),
        "{events:?}"
    );
    assert!(
        events
            .iter()
            .any(|e| e.contains("saturates at M_dmax = 0.1")),
        "{events:?}"
    );
}

#[test]
fn scene_warnings_are_logged_in_the_recording() {
    let dir = tempfile::tempdir().unwrap();
    let o = fours(&[
        "run",
        RIG,
        "--set",
        "rig.clamping_torque=1.0",
        "--set",
        "run.t_end=0.2",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let events =
        fours_record::read::mcap_events(&dir.path().join("fig-4.20-harmonic.mcap")).unwrap();
    assert!(
        events[0].contains("clamping_torque = 1 N·m") && events[0].contains("1.354"),
        "{events:?}"
    );
}

#[test]
fn psss_scene_reports_the_model_crates_shock_criteria() {
    // Fig. 6.4 at η_d = 4, open-loop PSSS of Table 6.2 (model crate: x_S,max/x̂0 = 0.5006,
    // x_R,max/x̂0 = 0.3571), recomputed here on the model crate's engine with the scene's
    // parameters; the CLI prints 4 and 5 significant digits.
    use fours_model::analysis::shock::{ShockCriteria, RESIDUAL_PERIOD};
    use fours_model::{simulate, BaseMotion, Psss, PsssEngine, PsssOpenLoop, PsssState};
    let o = fours(&["run", "scenes/thesis/fig-6.4-eta4-psss-open.toml"]);
    let out = stdout(&o);
    assert!(o.status.success(), "{}", stderr(&o));
    let k = 2.4674011002723395;
    let psss = Psss::table_6_2(1.0, k);
    let ts = std::f64::consts::TAU / (1000.0 * psss.omega0());
    let mut c = ShockCriteria::new(1.0, 1.0, 4.0, RESIDUAL_PERIOD);
    let mut e = PsssEngine::new(
        psss,
        BaseMotion::versine(1.0, 1.0),
        ts,
        PsssState::default(),
        false,
    )
    .unwrap();
    let mut law = PsssOpenLoop { t_close: 1.0 };
    simulate(
        &mut e,
        &mut law,
        (c.end() / ts).ceil() as u64 + 1,
        |s, _| {
            c.push(s.t, s.state.x1);
            true
        },
    )
    .unwrap();
    let shock = format!("x_S,max/x̂0 = {:.4}", c.shock_ratio());
    let residual = format!("x_R,max/x̂0 = {:.4e}", c.residual_ratio());
    assert!(shock.contains("0.5006"), "{shock}");
    assert!(
        out.contains(&shock) && out.contains(&residual),
        "{out}\n{shock} {residual}"
    );
    assert!(out.contains("1 switches"), "s closes once, at τ: {out}");
}

#[test]
fn psss_csv_puts_y_in_the_x2_column() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("psss.csv");
    let o = fours(&[
        "run",
        "scenes/thesis/fig-6.4-eta1-psss-closed.toml",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,x1,v1,x2,u1,u2,s1,s2"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // x2 = u2 = y; s2 = 0; s1 = s switches; y moves with the payload once s is closed.
    assert!(rows.iter().all(|r| r[3] == r[5] && r[7] == 0.0));
    assert!(rows.iter().any(|r| r[6] == 1.0) && rows.iter().any(|r| r[6] == 0.0));
    assert!(rows.iter().any(|r| r[3].abs() > 0.01), "y is recorded");
}

#[test]
fn psss_keys_are_validated() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/thesis/fig-6.4-eta4-psss-closed.toml"
    ))
    .unwrap();
    rejects(&text, &["plant.kappa=1"], &["plant.kappa", "0 < kappa < 1"]);
    rejects(
        &text,
        &["analysis.identification=true"],
        &[
            "analysis.identification",
            "only for plant kinds ideal and rig",
        ],
    );
    rejects(&text, &["plant.delta_d=-1"], &["plant.delta_d", ">= 0"]);
    rejects(
        &text,
        &["law.kind=\"psss\""],
        &["psss_open", "psss_closed", "velocity"],
    );
    rejects(
        &text,
        &["plant.damping_ratio1=0.1"],
        &["plant.damping_ratio1", "0 for plant kind psss"],
    );
    rejects(
        &text,
        &["law.t_close=2"],
        &[
            "law.t_close",
            "not a key of law psss_closed (its keys: none)",
        ],
    );
    rejects(
        GOOD,
        &["plant.kappa=0.5"],
        &["plant.kappa", "only for plant kind psss"],
    );
    rejects(
        GOOD,
        &["law.kind=\"psss_open\""],
        &["law.t_close", "required without a versine [base]"],
    );
    rejects(
        GOOD,
        &["law.kind=\"psss_open\"", "law.t_close=-1"],
        &["law.t_close", "-1 is out of range: allowed >= 0"],
    );
}

#[test]
fn the_psss_runs_any_law_and_the_4s_the_psss_laws() {
    // The PSSS is an engine like the 4S's: law fixed with s closed for good (S = [1, 0]) from
    // y = 0 is the passive spring k, whose x_S,max/x̂0 at η_d = 4 is the undamped PDS's 0.7542
    // (fours-model's Sec. 6.3.2 table).
    let scene = "scenes/thesis/fig-6.4-eta4-psss-closed.toml";
    let o = fours(&[
        "run",
        scene,
        "--no-record",
        "--set",
        "law.kind=\"fixed\"",
        "--set",
        "law.state=\"k1\"",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("x_S,max/x̂0 = 0.7542"), "{out}");
    // The open loop's switch inside a sampling period on the 4S's exact engine: once.
    let dir = tempfile::tempdir().unwrap();
    let good = scene_file(dir.path(), GOOD);
    let o = fours(&[
        "run",
        "--no-record",
        good.to_str().unwrap(),
        "--set",
        "law.kind=\"psss_open\"",
        "--set",
        "law.t_close=1.2345",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("1 switches"), "{}", stdout(&o));
}

/// The columns `names` of a scene file's run, from its `--csv` output.
fn scene_columns(scene: &str, names: &[&str]) -> Vec<Vec<f64>> {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let o = fours(&["run", scene, "--csv", csv.to_str().unwrap()]);
    assert!(o.status.success(), "{scene}: {}", stderr(&o));
    let mut r = csv::Reader::from_path(&csv).unwrap();
    let headers = r.headers().unwrap().clone();
    let cols: Vec<usize> = names
        .iter()
        .map(|n| headers.iter().position(|h| h == *n).unwrap())
        .collect();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    cols.iter()
        .map(|&c| rows.iter().map(|x| x[c].parse::<f64>().unwrap()).collect())
        .collect()
}

/// The two step scenes of Fig. 4.18/4.19, from their files: with ideal switches and the exact
/// θ̇1 (as the thesis simulated Fig. 4.19) u1 peaks between 25 and 45 s (fours-rig's
/// acceptance test: 29.18 s); with every element of the rig on, at the first θ1 peak
/// (2.82 s, T_d/2), the criterion the rig does not meet (see that test's doc).
#[test]
fn the_step_scenes_put_the_u1_peak_where_their_models_do() {
    let u1_peak_time = |scene: &str| {
        let c = scene_columns(scene, &["t", "u1"]);
        c[0].iter()
            .zip(&c[1])
            .fold(
                (0.0, f64::NEG_INFINITY),
                |m, (&t, &u)| if u > m.1 { (t, u) } else { m },
            )
            .0
    };
    let ideal = u1_peak_time("scenes/rig/fig-4.19-step-ideal-switches.toml");
    let full = u1_peak_time("scenes/rig/fig-4.18-step.toml");
    eprintln!("u1 peaks at {ideal:.2} s (ideal switches), {full:.2} s (full rig)");
    assert!((25.0..=45.0).contains(&ideal), "{ideal}");
    assert!(full < 5.0, "{full}");
}

/// Table 4.2's free decays from their scene files, released from 0.5 rad: the damped period
/// between the first two minima of θ1 (θ̇1 crossing zero upward; a crossing that ends at
/// rest is a stick, not a minimum). Measured: spring 1 on the rig 5.655 s (simulated 5.7 s
/// −0.79 %, measured 5.624 s +0.55 %); spring 2 on the rig, J2 = 0.008, 5.728 s (measured
/// 5.699 s +0.51 %; simulated 5.57 s +2.84 %); spring 2 with J2 neglected as the thesis
/// modelled it, 5.559 s on the rig and 5.549 s on the exact engine (simulated 5.57 s −0.20 %
/// and −0.38 %); the exact engine's subsystem 1, 5.651 s (−0.85 %). 2 %: issue 3's bound.
#[test]
fn the_free_decay_scenes_have_table_4_2s_periods() {
    let period = |scene: &str| {
        let c = scene_columns(scene, &["t", "v1"]);
        let (t, v) = (&c[0], &c[1]);
        let minima: Vec<f64> = (1..t.len())
            .filter(|&i| v[i - 1] < 0.0 && v[i] > 0.0)
            .map(|i| t[i - 1] + (t[i] - t[i - 1]) * v[i - 1] / (v[i - 1] - v[i]))
            .collect();
        assert!(minima.len() >= 2, "{scene}: minima at {minima:?}");
        minima[1] - minima[0]
    };
    let pct = |t: f64, r: f64| 100.0 * (t / r - 1.0);
    for (scene, against) in [
        (
            "scenes/rig/table-4.2-free-decay-spring1.toml",
            &[5.7, 5.624][..],
        ),
        ("scenes/rig/table-4.2-free-decay-spring2.toml", &[5.699]),
        (
            "scenes/rig/table-4.2-free-decay-spring2-j2-neglected.toml",
            &[5.57],
        ),
        (
            "scenes/thesis/table-4.2-free-decay-subsystem-1.toml",
            &[5.7],
        ),
        (
            "scenes/thesis/table-4.2-free-decay-subsystem-2.toml",
            &[5.57],
        ),
    ] {
        let t = period(scene);
        let off: Vec<String> = [5.7, 5.57, 5.624, 5.699]
            .iter()
            .map(|&r| format!("{r} s {:+.2} %", pct(t, r)))
            .collect();
        eprintln!("{scene}: T_d = {t:.4} s ({})", off.join(", "));
        for &r in against {
            assert!(pct(t, r).abs() < 2.0, "{scene}: {t} s against {r} s");
        }
    }
}

/// The `metrics` line of `fours run scene --set …`, by name.
fn run_metrics(scene: &str, set: &[String]) -> Vec<(String, f64)> {
    let mut args = vec!["run", scene];
    for s in set {
        args.extend(["--set", s]);
    }
    let o = fours(&args);
    assert!(o.status.success(), "{scene}: {}", stderr(&o));
    let out = stdout(&o);
    let line = out.lines().find(|l| l.starts_with("metrics")).unwrap();
    line["metrics".len()..]
        .split(',')
        .map(|kv| {
            let (k, v) = kv.split_once('=').unwrap();
            (k.trim().to_string(), v.trim().parse().unwrap())
        })
        .collect()
}

fn metric(m: &[(String, f64)], name: &str) -> f64 {
    m.iter().find(|(k, _)| k == name).unwrap().1
}

/// The rig's identification scenes identify themselves (`[analysis] identification`): on
/// the rig's bearings the lines of Eq. 4.31 give Table 4.2's kθ and M_fc within issue 3's 3 %
/// (measured kθ −2.22 / −2.28 %, M_fc +0.21 / +0.22 %); the dynamic fit gives the bearings' own
/// M_fc (0.00809 / 0.00862 N·m) and Table 4.2's kθ to 0.01 % (0.1 % asserted: θ̈1 from
/// differences of the sampled velocity).
#[test]
fn identification_scenes_report_the_lines_and_the_dynamic_fit() {
    for (scene, k, fc, bearing) in [
        (
            "scenes/rig/sec-4.4.1-identification-spring1.toml",
            0.15,
            0.0087,
            0.00809,
        ),
        (
            "scenes/rig/sec-4.4.1-identification-spring2.toml",
            0.156,
            0.0092,
            0.00862,
        ),
    ] {
        let m = run_metrics(scene, &[]);
        let pct = |name: &str, want: f64| 100.0 * (metric(&m, name) / want - 1.0);
        eprintln!(
            "{scene}: lines kθ {:+.2} %, M_fc {:+.2} % (of the bearing {:+.2} %); dynamic kθ {:+.3} %, M_fc {:+.3} % of the bearing",
            pct("k_lines", k),
            pct("coulomb_lines", fc),
            pct("coulomb_lines", bearing),
            pct("k_dynamic", k),
            pct("coulomb_dynamic", bearing)
        );
        assert!(pct("k_lines", k).abs() < 3.0, "{m:?}");
        assert!(pct("coulomb_lines", fc).abs() < 3.0, "{m:?}");
        assert!(pct("k_dynamic", k).abs() < 0.1, "{m:?}");
        assert!(pct("coulomb_dynamic", bearing).abs() < 0.1, "{m:?}");
    }
}

/// A sweep or solve file where a scene belongs says which command runs it.
#[test]
fn a_sweep_or_solve_file_given_as_a_scene_names_its_command() {
    for (cmd, file, kind) in [
        ("run", "scenes/sweeps/pid-gains-ki.toml", "sweep"),
        (
            "check",
            "scenes/solves/sec-4.4.1-inverted-subsystem-1.toml",
            "solve",
        ),
    ] {
        let o = fours(&[cmd, file]);
        assert_eq!(o.status.code(), Some(2));
        let err = stderr(&o);
        assert!(
            err.contains(&format!("{file}:"))
                && err.contains(&format!(
                    "a {kind} file, not a scene (run it with `fours {kind} {file}`)"
                )),
            "{err}"
        );
    }
}

/// `plant.friction` names a friction set that fills the four friction keys a scene leaves
/// out; a key the scene (or `--set`) gives wins. The shipped rig scenes name
/// `sec_4_4_1_inverted`, the thesis's `table_4_2`: the same runs as with the numbers written
/// out, to the last printed digit.
#[test]
fn friction_sets_fill_the_keys_a_scene_leaves_out() {
    let scene = "scenes/thesis/sec-4.4.1-identification-subsystem-1.toml";
    let named = run_metrics(scene, &["plant.friction=\"sec_4_4_1_inverted\"".into()]);
    let written = run_metrics(
        scene,
        &[
            "plant.coulomb1=0.00809".into(),
            "plant.damping_ratio1=0.0303".into(),
        ],
    );
    assert_eq!(named, written);
    // The set on, one key given: the key wins (Table 4.2's M_fc1 on the inverted D1).
    let mixed = run_metrics(
        scene,
        &[
            "plant.friction=\"sec_4_4_1_inverted\"".into(),
            "plant.coulomb1=0.0087".into(),
        ],
    );
    let both = run_metrics(
        scene,
        &[
            "plant.coulomb1=0.0087".into(),
            "plant.damping_ratio1=0.0303".into(),
        ],
    );
    assert_eq!(mixed, both);
    assert_ne!(mixed, named);
    rejects(
        GOOD,
        &["plant.friction=\"table_4_2\""],
        &["plant.friction", "rotational plants only"],
    );
    rejects(
        GOOD,
        &["plant.rotational=true", "plant.friction=\"dry\""],
        &["unknown variant `dry`", "table_4_2", "sec_4_4_1_inverted"],
    );
}

/// The bias of the thesis's regression is the sweep's speed: slower sweeps of the same three
/// cycles bring the lines' M_fc1 down to Table 4.2's as Ω → 0 (measured on the exact engine:
/// +5.91 / +2.41 / +1.06 / +0.38 % at Ω = 0.11 / 0.055 / 0.0275 / 0.011 rad/s; kθ1 −2.24 /
/// −0.55 / −0.15 / −0.03 %). At 0.011 rad/s the viscous torque's mean, d1 (2/π) θ̂ Ω ≈ 2.3e-5
/// N·m, is 0.26 % of M_fc1: within 1 % is the quasi-static limit.
#[test]
fn slower_identification_sweeps_converge_to_the_quasi_static_lines() {
    let mut last = f64::INFINITY;
    for omega in [0.11, 0.055, 0.0275, 0.011] {
        let t_end = 3.0 * std::f64::consts::TAU / omega;
        let m = run_metrics(
            "scenes/thesis/sec-4.4.1-identification-subsystem-1.toml",
            &[
                format!("disturbance.omega={omega}"),
                format!("run.t_end={t_end}"),
            ],
        );
        let (k, fc) = (
            metric(&m, "k_lines") / 0.15 - 1.0,
            metric(&m, "coulomb_lines") / 0.0087 - 1.0,
        );
        eprintln!(
            "Ω = {omega}: kθ1 {:+.2} %, M_fc1 {:+.2} %",
            100.0 * k,
            100.0 * fc
        );
        assert!(fc > 0.0 && fc < last, "Ω = {omega}: {fc} after {last}");
        last = fc;
    }
    assert!(last < 0.01, "{last}");
}

/// A free decay's energy comes from its initial state, so its books' residual is taken
/// relative to that (measured 1.5e-5 on spring 1; against the motor's ≈ 1e-9 J of work it was
/// 169). 1e-3: issue 3's 1 % with a margin of ten.
#[test]
fn a_free_decays_energy_residual_is_relative_to_its_initial_energy() {
    let m = run_metrics("scenes/rig/table-4.2-free-decay-spring1.toml", &[]);
    let r = metric(&m, "energy_residual");
    eprintln!("free decay, spring 1: energy_residual {r:.3e}");
    assert!(r.abs() < 1e-3, "{m:?}");
}

/// The rig's stored energy counts the housing contact (issue 14's defect: it was ½ kθ u²):
/// at the end of Fig. 4.23's largest amplitude both springs are past the housing angle, and
/// stored_energy is ½ kθ1 u1² + ½ kθ2 u2² + ½ k_c Σ (|u| − u_c)² of the printed u1_end and
/// u2_end (Eq. 4.3 with the contact). Measured: 5.175925e-2 J against 5.175925e-2 J from the
/// deformations (the spring terms alone give 5.085208e-2 J); 1e-6 is the printed digits.
#[test]
fn the_rigs_stored_energy_includes_the_housing_contact() {
    let m = run_metrics("scenes/rig/fig-4.23-amplitude-0p1.toml", &[]);
    let (u1, u2) = (metric(&m, "u1_end"), metric(&m, "u2_end"));
    let (k1, k2, u_c, k_c) = (0.15, 0.156, 0.5, 0.15);
    assert!(
        u1.abs() > u_c && u2.abs() > u_c,
        "both in contact: {u1}, {u2}"
    );
    let contact = |u: f64| 0.5 * k_c * (u.abs() - u_c).max(0.0).powi(2);
    let want = 0.5 * k1 * u1 * u1 + 0.5 * k2 * u2 * u2 + contact(u1) + contact(u2);
    let got = metric(&m, "stored_energy");
    assert!(
        (got / want - 1.0).abs() < 1e-6,
        "stored {got} J, from u {want} J"
    );
}
