//! `fours solve`: closed-form answers, the inversion of Sec. 4.4.1's regression checked on
//! the other engine, the table of runs, and bad arguments.

use super::common::{fours, text};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The value printed on the line `solved     KEY = …` or `target     METRIC = …`.
fn printed(out: &str, head: &str, name: &str) -> f64 {
    let line = out
        .lines()
        .find(|l| l.starts_with(head) && l[head.len()..].trim_start().starts_with(name))
        .unwrap_or_else(|| panic!("no {head} {name} in\n{out}"));
    let v = line.split(" = ").nth(1).unwrap();
    v.split_whitespace().next().unwrap().parse().unwrap()
}

/// A mass on spring 1 under a step force, damped to rest: u1 → F/k1, spring energy
/// F²/(2 k1).
fn step_scene(dir: &Path) -> String {
    let path = dir.join("static-step.toml");
    std::fs::write(
        &path,
        r#"description = "a step force on spring 1, damped to its static deflection"
[plant]
kind = "ideal"
m1 = 1.0
m2 = 0.0
k1 = 1.0
k2 = 1.0
damping_ratio1 = 0.7
damping_ratio2 = 0.7
[sampling]
eta_s = 100
[law]
kind = "fixed"
state = "k1"
[disturbance]
kind = "step"
amplitude = 1.0
[run]
t_end = 200.0
"#,
    )
    .unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn solve_finds_the_static_deflections_closed_form() {
    let dir = tempfile::tempdir().unwrap();
    let scene = step_scene(dir.path());
    let out_dir = dir.path().to_str().unwrap();
    // u1 = F/k1 = 0.25 and F²/(2 k1) = 0.5 hold at F = 4 N, k1 = 16 N/m only.
    let o = fours(&[
        "solve",
        &scene,
        "--free",
        "disturbance.amplitude=1",
        "--free",
        "plant.k1=1",
        "--target",
        "u1_end=0.25",
        "--target",
        "stored_energy=0.5",
        "--tol",
        "1e-9",
        "--out",
        out_dir,
    ]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let f = printed(&out, "solved", "disturbance.amplitude");
    let k = printed(&out, "solved", "plant.k1");
    assert!((f - 4.0).abs() < 1e-6 * 4.0, "F = {f}\n{out}");
    assert!((k - 16.0).abs() < 1e-6 * 16.0, "k1 = {k}\n{out}");
    assert!(out.contains("every target met"), "{out}");
    // Every run is a row: the start first, then steps and Jacobian runs.
    let table = std::fs::read_to_string(dir.path().join("static-step.csv")).unwrap();
    let mut lines = table.lines();
    assert_eq!(
        lines.next().unwrap(),
        "run,kind,disturbance.amplitude,plant.k1,u1_end,stored_energy,max_error,status"
    );
    // Cells print as the sweep's do: whole numbers without a point.
    assert!(lines.next().unwrap().starts_with("0,start,1,1,"));
    let runs: usize = out
        .lines()
        .find(|l| l.starts_with("solve"))
        .and_then(|l| l.split(" after ").nth(1))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap();
    assert_eq!(table.lines().count(), runs + 1, "{table}");
}

#[test]
fn the_regression_inverted_on_the_exact_engine_gives_table_4_2_on_the_rig() {
    // Which bearing friction and spring stiffness does the thesis's regression (Eq. 4.31)
    // of the Sec. 4.4.1 sweep map onto Table 4.2's kθ1 = 0.15, M_fc1 = 0.0087? Solved on the
    // exact engine, checked on the multibody rig, which shares none of its dynamics code.
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().to_str().unwrap();
    let o = fours(&[
        "solve",
        "scenes/thesis/sec-4.4.1-identification-subsystem-1.toml",
        "--free",
        "plant.coulomb1=0.0087",
        "--free",
        "plant.k1=0.15",
        "--target",
        "coulomb_lines=0.0087",
        "--target",
        "k_lines=0.15",
        "--out",
        out_dir,
    ]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let coulomb = printed(&out, "solved", "plant.coulomb1");
    let k = printed(&out, "solved", "plant.k1");
    println!("exact engine: M_fc1 = {coulomb:.6e} N·m, kθ1 = {k:.6e} N·m/rad");
    // The regression overstates M_fc and understates kθ (its bias at Ω = 0.11 rad/s), so
    // the physical values lie below and above Table 4.2's.
    assert!(coulomb < 0.0087 && k > 0.15, "{out}");
    // An independent figure agrees: Table 4.1 gives the bearing's frictional torque as
    // M_b = 0.008 N·m, and in subsystem 1 only the plate's bearing turns. The solved M_fc1
    // is within 5 % of it (the data sheet's 0.008 is given to one digit), Table 4.2's 0.0087
    // is 8.75 % above it.
    assert!((coulomb / 0.008 - 1.0).abs() < 0.05, "{out}");
    let o = fours(&[
        "run",
        "scenes/rig/sec-4.4.1-identification-spring1.toml",
        "--no-record",
        "--set",
        &format!("plant.coulomb1={coulomb}"),
        "--set",
        &format!("plant.k1={k}"),
        "--set",
        "plant.damping_ratio1=0.023", // the exact engine's: Table 4.2's
    ]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let (rig_coulomb, rig_k) = (
        run_metric(&out, "coulomb_lines"),
        run_metric(&out, "k_lines"),
    );
    println!(
        "rig: lines give M_fc1 = {rig_coulomb:.6e} ({:+.3} %), kθ1 = {rig_k:.6e} ({:+.3} %)",
        100.0 * (rig_coulomb / 0.0087 - 1.0),
        100.0 * (rig_k / 0.15 - 1.0)
    );
    // The two engines' regressions agree to within their own difference at Table 4.2's
    // values (rig −2.28 % / +6.15 %, exact −2.24 % / +5.91 %): 1 %.
    assert!((rig_coulomb / 0.0087 - 1.0).abs() < 0.01, "{out}");
    assert!((rig_k / 0.15 - 1.0).abs() < 0.01, "{out}");
}

#[test]
fn a_target_out_of_reach_is_not_met_and_the_table_keeps_every_run() {
    // u1 = F/k1 < 0 needs k1 < 0, which the scene rejects: the search stops, says so and
    // exits 1, and the table holds each run with its status.
    let dir = tempfile::tempdir().unwrap();
    let scene = step_scene(dir.path());
    let o = fours(&[
        "solve",
        &scene,
        "--free",
        "plant.k1=1",
        "--target",
        "u1_end=-1",
        "--max-runs",
        "40",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("not met"), "{out}");
    let table = std::fs::read_to_string(dir.path().join("static-step.csv")).unwrap();
    assert!(table.lines().count() > 2, "{table}");
    assert!(
        table
            .lines()
            .skip(1)
            .all(|l| l.ends_with(",ok") || l.contains("invalid: ")),
        "{table}"
    );
}

#[test]
fn a_metric_that_moves_in_steps_asks_for_a_larger_step() {
    // The rig's lock delay moves in physics steps (≈ 1 ms): a 1e-4 change of the gap
    // moves no lock.
    let o = fours(&[
        "solve",
        "scenes/rig/fig-4.20-harmonic.toml",
        "--set",
        "run.t_end=3",
        "--free",
        "rig.air_gap=0.6e-3",
        "--target",
        "lock_delay=0.024",
        "--out",
        tempfile::tempdir().unwrap().path().to_str().unwrap(),
    ]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("no target moves with rig.air_gap") && out.contains("larger --step"),
        "{out}"
    );
}

#[test]
fn bad_arguments_name_the_argument_and_the_rule() {
    let id = "scenes/thesis/sec-4.4.1-identification-subsystem-1.toml";
    let decay = "scenes/thesis/table-4.2-free-decay-subsystem-1.toml";
    let cases: &[(&[&str], &str)] = &[
        (
            &[id, "--free", "plant.k1", "--target", "k_lines=0.15"],
            "--free plant.k1: write key=guess",
        ),
        (
            &[id, "--free", "plant.k1=0.15", "--target", "k_line=0.15"],
            "--target k_line=0.15: no metric k_line; the metrics are: x1_max",
        ),
        (
            &[id, "--free", "plant.k1=-1", "--target", "k_lines=0.15"],
            "--free plant.k1=-1: the scene rejects the guess",
        ),
        (
            &[id, "--free", "plant.kk=1", "--target", "k_lines=0.15"],
            "--free plant.kk=1: the scene rejects the guess",
        ),
        (
            &[
                id,
                "--free",
                "plant.k1=0.15",
                "--free",
                "plant.coulomb1=0.0087",
                "--target",
                "k_lines=0.15",
            ],
            "2 free keys need at least as many targets, not 1",
        ),
        (
            &[id, decay, "--free", "plant.k1=0.15", "--target", "k_lines=0.15"],
            "--target k_lines=0.15: name its scene, one of: sec-4.4.1-identification-subsystem-1, table-4.2-free-decay-subsystem-1",
        ),
        (
            &[
                id,
                decay,
                "--free",
                "plant.k1=0.15",
                "--target",
                "table-4.2-free-decay-subsystem-1:k_lines=0.15",
            ],
            "table-4.2-free-decay-subsystem-1 does not report it",
        ),
        (
            &[
                id,
                decay,
                "--free",
                "plant.k1=0.15",
                "--target",
                "sec-4.4.1-identification-subsystem-1:k_lines=0.15",
            ],
            "scene table-4.2-free-decay-subsystem-1 has no target",
        ),
        (
            &[id, "--free", "plant.k1=0.15", "--target", "k_lines=0.15", "--step", "2"],
            "allowed tol > 0, 0 < step < 1",
        ),
        (
            &[
                "scenes/solves/table-4.2-regression-subsystem-1.toml",
                "--free",
                "plant.k1=0.16",
            ],
            "--free plant.k1: is free twice",
        ),
        (
            &[id, id, "--free", "plant.k1=0.15", "--target", "k_lines=0.15"],
            "have the same file stem sec-4.4.1-identification-subsystem-1",
        ),
    ];
    for (args, expected) in cases {
        let o = fours(&[&["solve"], *args].concat());
        let out = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {out}");
        assert!(
            out.contains(expected),
            "{args:?}: expected {expected:?} in\n{out}"
        );
    }
}

#[test]
fn a_solve_file_is_one_command_and_the_options_extend_it() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().to_str().unwrap();
    let file = "scenes/solves/table-4.2-regression-subsystem-2.toml";
    let o = fours(&["solve", file, "--out", out_dir]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let coulomb = printed(&out, "solved", "plant.coulomb2");
    let k = printed(&out, "solved", "plant.k2");
    println!("exact engine, subsystem 2: M_fc2 = {coulomb:.6e} N·m, kθ2 = {k:.6e} N·m/rad");
    // The same problem on the command line gives the same keys to the tolerance (1e-6 of
    // the targets); the table takes the file's name.
    let o = fours(&[
        "solve",
        "scenes/thesis/sec-4.4.1-identification-subsystem-2.toml",
        "--free",
        "plant.coulomb2=0.0092",
        "--free",
        "plant.k2=0.156",
        "--target",
        "coulomb_lines=0.0092",
        "--target",
        "k_lines=0.156",
        "--out",
        out_dir,
    ]);
    let cli = text(&o);
    assert!(o.status.success(), "{cli}");
    assert!((printed(&cli, "solved", "plant.coulomb2") / coulomb - 1.0).abs() < 1e-5);
    assert!((printed(&cli, "solved", "plant.k2") / k - 1.0).abs() < 1e-5);
    assert!(dir
        .path()
        .join("table-4.2-regression-subsystem-2.csv")
        .is_file());
    // The command line adds to the file: a third target the two keys cannot also meet
    // turns it into a least-squares fit, which is not met.
    let o = fours(&[
        "solve",
        file,
        "--target",
        "coulomb_dynamic=0.0092",
        "--out",
        out_dir,
    ]);
    let more = text(&o);
    assert_eq!(o.status.code(), Some(1), "{more}");
    assert!(
        more.contains("3 targets") && more.contains("not met"),
        "{more}"
    );
}

#[test]
fn a_bad_solve_file_names_the_file_and_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/thesis/sec-4.4.1-identification-subsystem-1.toml"
    );
    for (body, expected) in [
        (
            format!("description = \"x\"\n[solve]\nscenes = [\"{scene}\"]\nfree = [\"plant.k1\"]\ntargets = [\"k_lines=0.15\"]\n"),
            "bad.toml: solve.free: --free plant.k1: write key=guess",
        ),
        (
            format!("description = \"x\"\n[solve]\nscenes = [\"{scene}\"]\nfree = [\"plant.k1=0.15\"]\ntargets = [\"k_lines=0.15\"]\nstep = \"big\"\n"),
            "bad.toml:6: invalid type",
        ),
        (
            "description = \"x\"\n[solve]\nscenes = [\"nowhere.toml\"]\nfree = []\ntargets = []\n".to_string(),
            "bad.toml: solve.scenes: ",
        ),
        (
            format!("description = \"x\"\n[solve]\nscenes = [\"{scene}\"]\nfree = [\"plant.k1=0.15\"]\ntargets = [\"k_lines=0.15\"]\nmax_runs = 0\n"),
            "bad.toml: solve.max_runs: 0: allowed >= 1",
        ),
        (
            format!("description = \"x\"\n[solve]\nscenes = [\"{scene}\"]\nfree = [\"plant.k1=0.15\"]\ntargets = [\"k_lines=0.15\"]\ntol = -1\n"),
            "bad.toml: solve.tol: -1: allowed > 0",
        ),
        (
            format!("description = \"x\"\n[solve]\nscenes = [\"{scene}\"]\nfree = []\ntargets = [\"k_lines=0.15\"]\n"),
            "bad.toml: solve.free and solve.targets (with --free and --target) give no free key",
        ),
    ] {
        std::fs::write(&path, body).unwrap();
        let o = fours(&["solve", path.to_str().unwrap()]);
        let out = text(&o);
        assert_eq!(o.status.code(), Some(2), "{out}");
        assert!(out.contains(expected), "expected {expected:?} in\n{out}");
    }
}

#[test]
fn ctrl_c_stops_the_search_and_keeps_the_table() {
    // Runs of 10⁶ s (about 3 s each): interrupted once the first has its row, the run in
    // flight stops, its row says so, and the best finished run is printed.
    let dir = tempfile::tempdir().unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_fours"))
        .args([
            "solve",
            "scenes/thesis/fig-3.7-extended.toml",
            "--free",
            "plant.k1=1",
            "--target",
            "x1_rms=0.01",
            "--out",
            dir.path().to_str().unwrap(),
        ])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Rows go to `<table>.partial` as runs end; the table gets its name when the solve ends.
    let table = dir.path().join("fig-3.7-extended.csv");
    let partial = dir.path().join("fig-3.7-extended.csv.partial");
    let start = Instant::now();
    while std::fs::read_to_string(&partial).map_or(0, |t| t.lines().count()) < 2 {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "the first run ends"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(300));
    super::common::ctrl_c(&child);
    let o = child.wait_with_output().unwrap();
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("interrupted; the table holds every finished run"),
        "{out}"
    );
    assert!(out.contains("best       plant.k1 = 1.000000e0"), "{out}");
    let rows = std::fs::read_to_string(&table).unwrap();
    assert!(
        !partial.exists(),
        "renamed once the interrupted solve closed it"
    );
    let mut lines = rows.lines().skip(1);
    assert!(lines.next().unwrap().ends_with(",ok"), "{rows}");
    assert!(
        lines.all(|l| l.contains(",fig-3.7-extended: interrupted: at t = ")),
        "{rows}"
    );
}

#[test]
fn a_missing_metric_is_never_met_and_max_runs_bounds_the_runs() {
    // The first 10 s of Sec. 4.4.1's sweep (171 s, three cycles) move the plate one way
    // only, so it has no regression lines of Eq. 4.31: coulomb_lines is missing in every run,
    // which must not pass for met. (This was a 1 ms rig run with no lock yet; a run shorter
    // than one sampling period is refused now.)
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().to_str().unwrap();
    let o = fours(&[
        "solve",
        "scenes/thesis/sec-4.4.1-identification-subsystem-1.toml",
        "--set",
        "run.t_end=10",
        "--free",
        "plant.coulomb1=0.0087",
        "--target",
        "coulomb_lines=0.0087",
        "--out",
        out_dir,
    ]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("before any run ended ok with every target's metric"),
        "{out}"
    );
    // One run allowed: the start, then the search stops and says why.
    let o = fours(&[
        "solve",
        "scenes/solves/table-4.2-regression-subsystem-1.toml",
        "--max-runs",
        "1",
        "--out",
        out_dir,
    ]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("stopped at --max-runs 1 after 1 run"), "{out}");
    let table =
        std::fs::read_to_string(dir.path().join("table-4.2-regression-subsystem-1.csv")).unwrap();
    assert_eq!(table.lines().count(), 2, "{table}");
}

/// A metric from the `metrics` line of `fours run`.
fn run_metric(out: &str, name: &str) -> f64 {
    let m = out.lines().find(|l| l.starts_with("metrics")).unwrap();
    let at = m.find(&format!(" {name} = ")).unwrap() + name.len() + 4;
    m[at..].split(',').next().unwrap().trim().parse().unwrap()
}

/// Sec. 4.4.1's two identifications of subsystem `i` (1 or 2) inverted on the exact engine by
/// its solve file, then checked on the rig: the shipped bearings are the solution, and the
/// rig's lines and one-period free decay give Table 4.2's M_fc and the thesis's model's
/// amplitude back. Returns the solved (M_fc, D).
fn inversion_holds_on_the_rig(i: usize, fc: f64, rig_decay: &str, t_end: &str) -> (f64, f64) {
    // The solve file's free-decay target is the thesis's own model after one period.
    let one_period = format!("scenes/thesis/table-4.2-free-decay-subsystem-{i}-one-period.toml");
    let o = fours(&["run", &one_period]);
    let target = run_metric(&text(&o), "x1_late_peak");
    let o = fours(&[
        "solve",
        &format!("scenes/solves/sec-4.4.1-inverted-subsystem-{i}.toml"),
        "--out",
        tempfile::tempdir().unwrap().path().to_str().unwrap(),
    ]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let (ck, dk) = (
        format!("plant.coulomb{i}"),
        format!("plant.damping_ratio{i}"),
    );
    let coulomb = printed(&out, "solved", &ck);
    let damping = printed(&out, "solved", &dk);
    println!("exact engine, subsystem {i}: M_fc = {coulomb:.6e} N·m, D = {damping:.6e}");
    // The rig's shipped bearings are these, to the three digits they are given in (half a
    // unit in the third digit: ≤ 0.07 % of M_fc, ≤ 0.19 % of D).
    let shipped = fours_model::SubsystemFriction::SEC_4_4_1_INVERTED;
    assert!(
        (shipped.coulomb[i - 1] / coulomb - 1.0).abs() < 7e-4,
        "{out}"
    );
    assert!(
        (shipped.damping_ratio[i - 1] / damping - 1.0).abs() < 1.9e-3,
        "{out}"
    );
    // On the rig, both identifications give Table 4.2 back to 1 %.
    let set = [
        "--set".to_string(),
        format!("{ck}={coulomb}"),
        "--set".to_string(),
        format!("{dk}={damping}"),
    ];
    let set: Vec<&str> = set.iter().map(String::as_str).collect();
    let rig = |scene: &str, extra: &[&str]| {
        let o = fours(&[&["run", scene], &set[..], extra].concat());
        let out = text(&o);
        assert!(o.status.success(), "{out}");
        out
    };
    let lines = run_metric(
        &rig(
            &format!("scenes/rig/sec-4.4.1-identification-spring{i}.toml"),
            &[],
        ),
        "coulomb_lines",
    );
    let peak = run_metric(
        &rig(rig_decay, &["--set", &format!("run.t_end={t_end}")]),
        "x1_late_peak",
    );
    println!(
        "rig, subsystem {i}: lines M_fc = {lines:.6e} ({:+.3} %), amplitude after one period {peak:.6e} ({:+.4} %)",
        100.0 * (lines / fc - 1.0),
        100.0 * (peak / target - 1.0)
    );
    assert!((lines / fc - 1.0).abs() < 0.01);
    assert!((peak / target - 1.0).abs() < 0.01);
    (coulomb, damping)
}

#[test]
fn both_identifications_inverted_hold_on_the_rig_and_give_table_4_1s_bearing() {
    let target = run_metric(
        &text(&fours(&[
            "run",
            "scenes/thesis/table-4.2-free-decay-subsystem-1-one-period.toml",
        ])),
        "x1_late_peak",
    );
    assert!((target / 0.21659917 - 1.0).abs() < 1e-6, "{target}"); // the solve file's, to 7 digits
    let (coulomb, damping) = inversion_holds_on_the_rig(
        1,
        0.0087,
        "scenes/rig/table-4.2-free-decay-spring1.toml",
        "6.2",
    );
    // The bearing friction of Table 4.1 (M_b = 0.008 N·m, one digit) within 5 %: in subsystem
    // 1 only the plate's bearing turns. More damping than Table 4.2's D1 = 0.023: less Coulomb
    // loss per cycle to make up for.
    assert!((coulomb / 0.008 - 1.0).abs() < 0.05, "{coulomb}");
    assert!(damping > 0.023, "{damping}");
}

/// Subsystem 2 as the thesis modelled its free decay, J2 neglected (the rig's J1/500 scene).
#[test]
fn both_identifications_of_subsystem_2_inverted_hold_on_the_rig() {
    let (_, damping) = inversion_holds_on_the_rig(
        2,
        0.0092,
        "scenes/rig/table-4.2-free-decay-spring2-j2-neglected.toml",
        "6.1",
    );
    assert!(damping > 0.02, "{damping}");
}
