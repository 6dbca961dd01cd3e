//! The CLI under a hostile but fair user (issue 15): each case as the user meets it, with the
//! exact command, its exit code and what it leaves on disk.

use super::common::{ctrl_c, fours, text};
use std::process::{Command, Stdio};

/// `fours list | head -1`: the reader closes the pipe before the list is written. Before, the
/// CLI panicked in println! ("failed printing to stdout: Broken pipe", exit 101); now the
/// closed pipe ends it by SIGPIPE (or, if it wrote everything first, with success), as it
/// ends `ls` or `cat`.
#[test]
fn a_closed_pipe_ends_the_listing_quietly() {
    use std::os::unix::process::ExitStatusExt;
    for command in ["list", "laws", "plugins"] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_fours"))
            .arg(command)
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "{command}: {err}");
        assert!(
            o.status.success() || o.status.signal() == Some(13),
            "{command}: {:?} {err}",
            o.status
        );
    }
}

/// `--name` names a file in `--out`: `../../escape` and `/abs/x` are refused (exit 2) and
/// nothing is written outside the folder.
#[test]
fn a_sweep_or_solve_name_is_a_file_name_not_a_path() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a/b");
    for name in ["../../escape", "/tmp/fours-abs-name", ".", "x/y"] {
        let o = fours(&[
            "sweep",
            "scenes/thesis/table-2.3-closed-loop.toml",
            "--vary",
            "initial.x1=0:1:2",
            "--set",
            "run.t_end=1",
            "--out",
            out.to_str().unwrap(),
            "--name",
            name,
            "--no-plot",
        ]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", text(&o));
        assert!(
            text(&o).contains("--name") && text(&o).contains("a file name"),
            "{}",
            text(&o)
        );
        let o = fours(&[
            "solve",
            "scenes/solves/table-4.2-regression-subsystem-1.toml",
            "--out",
            out.to_str().unwrap(),
            "--name",
            name,
        ]);
        assert_eq!(o.status.code(), Some(2), "solve {name}: {}", text(&o));
    }
    assert!(!dir.path().join("escape.csv").exists());
    assert!(!std::path::Path::new("/tmp/fours-abs-name.csv").exists());
    assert!(!out.exists(), "nothing written");
}

/// `fours run … --no-record --plot --out DIR` writes the CSV and the figures into DIR (they
/// went to ./recordings before); `--viewer` with `--no-record` is refused, not ignored.
#[test]
fn plot_without_recordings_writes_into_the_out_folder() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let scene = "scenes/thesis/table-2.3-closed-loop.toml";
    let o = fours(&[
        "run",
        scene,
        "--set",
        "run.t_end=5",
        "--no-record",
        "--plot",
        "--out",
        d,
    ]);
    assert!(o.status.success(), "{}", text(&o));
    for f in [
        "table-2.3-closed-loop.csv",
        "table-2.3-closed-loop-signals.png",
    ] {
        assert!(dir.path().join(f).is_file(), "{f} in {d}: {}", text(&o));
    }
    assert!(
        !dir.path().join("table-2.3-closed-loop.rrd").exists(),
        "no recording"
    );
    let o = fours(&["run", scene, "--no-record", "--viewer", "--out", d]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("--viewer") && text(&o).contains("--no-record"),
        "{}",
        text(&o)
    );
}

/// A broken or missing sweep file names itself (and the line) instead of asking for --vary.
#[test]
fn a_broken_sweep_file_is_diagnosed() {
    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("s.toml");
    std::fs::write(&broken, "[sweep]\nvary = [").unwrap();
    let o = fours(&["sweep", broken.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = text(&o);
    assert!(
        err.contains(&format!("{}:2", broken.display())),
        "file and line: {err}"
    );
    assert!(!err.contains("give at least one --vary"), "{err}");
    let o = fours(&["sweep", "/nonexistent.toml"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("/nonexistent.toml") && text(&o).contains("cannot read"),
        "{}",
        text(&o)
    );
}

/// A scene that would run no sampling period is refused, not run as "0 samples to t = 0"
/// (exit 0 before): `--set plant.k1=1e-300` makes T_s = 2π/(η_s ω0) ≈ 6e147 s.
#[test]
fn a_run_shorter_than_one_sampling_period_is_refused() {
    let o = fours(&[
        "run",
        "scenes/thesis/table-2.3-closed-loop.toml",
        "--set",
        "plant.k1=1e-300",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    for want in [
        "run.t_end",
        "shorter than one sampling period",
        "ω0 = √(k1/m1) = 1e-150",
    ] {
        assert!(text(&o).contains(want), "{want} in {}", text(&o));
    }
}

/// The rig stops at its first non-finite sample and says so (exit 1), as the exact engine
/// does; before, `plant.k2=1e300` wrote NaN rows from the second on and exited 0.
#[test]
fn a_diverging_rig_run_stops_and_says_where() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("x.csv");
    let o = fours(&[
        "run",
        "scenes/rig/fig-4.20-harmonic.toml",
        "--set",
        "run.t_end=10",
        "--set",
        "plant.k2=1e300",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("diverged at t = "), "{}", text(&o));
    let rows = std::fs::read_to_string(&csv).unwrap();
    let finite = rows
        .lines()
        .skip(1)
        .all(|l| !l.contains("NaN") && !l.contains("inf"));
    assert!(finite, "the CSV holds the finite samples only:\n{rows}");
}

/// Ctrl-C on `fours run`: the summary of what ran, exit 130, and no metric is inf (the late
/// peak of a run stopped before its last tenth is NaN; it printed `inf` and exited 0 before).
#[test]
fn ctrl_c_on_a_run_exits_130_with_finite_or_nan_metrics() {
    let child = Command::new(env!("CARGO_BIN_EXE_fours"))
        .args(["run", "scenes/thesis/fig-3.7-extended.toml", "--no-record"])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    ctrl_c(&child);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("interrupted at t = "), "{out}");
    let metrics = out.lines().find(|l| l.starts_with("metrics")).unwrap();
    assert!(!metrics.contains("inf"), "{metrics}");
    assert!(metrics.contains("x1_late_peak = NaN"), "{metrics}");
}

/// A sweep whose grid holds invalid points runs the rest and exits 3 with their count (it
/// exited 0): D_k1 = 0.025 and 0.075 put Table 2.2's switching instants off the sampling grid.
#[test]
fn a_sweep_with_invalid_points_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let o = fours(&[
        "sweep",
        "scenes/thesis/table-2.2-open-loop-d0.1.toml",
        "--vary",
        "law.d_k1=0:0.1:5",
        "--set",
        "run.t_end=1",
        "--metric",
        "x1_rms",
        "--no-plot",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    assert!(text(&o).contains("2 runs did not end ok"), "{}", text(&o));
    let table = std::fs::read_to_string(dir.path().join("table-2.2-open-loop-d0.1.csv")).unwrap();
    assert_eq!(table.lines().count(), 6, "every point is a row: {table}");
    assert_eq!(table.matches(",invalid: ").count(), 2, "{table}");
}

/// Defect 16: each message names the file, the line or the `--set` that wrote the value, the
/// key, and the number as written (`-1e300`, not 301 digits).
#[test]
fn messages_name_the_override_the_line_and_the_number() {
    let scene = "scenes/thesis/table-2.3-closed-loop.toml";
    let cases: &[(&[&str], &[&str])] = &[
        // An empty value: the key and the override, not a line of the overridden text.
        (
            &["--set", "plant.m1="],
            &["plant.m1:", "(set by --set plant.m1=)"],
        ),
        // A table the file does not have: the override, not line 31 of a 29-line file.
        (
            &["--set", "a.b.c.d=1"],
            &["a.b.c.d:", "unknown field `a`", "(set by --set a.b.c.d=1)"],
        ),
        (
            &["--set", "plant.m1=-1e300"],
            &[":5: plant.m1: -1e300 is out of range", "(set by --set)"],
        ),
        // What makes a run too long: the sampling period and the ω0 it comes from.
        (
            &["--set", "plant.k1=1e300"],
            &[
                "run.t_end",
                "ω0 = √(k1/m1) = 1e150 rad/s",
                "allowed at most 1e11",
            ],
        ),
    ];
    for (set, expect) in cases {
        let mut args = vec!["check", scene];
        args.extend(*set);
        let o = fours(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{set:?}: {}", text(&o));
        assert!(err.contains(scene), "{set:?}: {err}");
        for e in *expect {
            assert!(err.contains(e), "{set:?}: {e:?} not in {err}");
        }
        assert!(!err.contains("000000000000"), "{set:?}: {err}");
    }
    // Invalid UTF-8: the line of the bad byte.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        b"description = \"x\"\n\n[plant]\nkind = \"ideal\xff\"\n",
    )
    .unwrap();
    let o = fours(&["check", bad.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("bad.toml:4: is not UTF-8"), "{err}");
    // A rig scene without J2: required, not "0 is out of range".
    let rig = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/rig/fig-4.18-step.toml"
    ))
    .unwrap();
    let no_m2: String = rig
        .lines()
        .filter(|l| !l.starts_with("m2"))
        .map(|l| format!("{l}\n"))
        .collect();
    let path = dir.path().join("no-m2.toml");
    std::fs::write(&path, no_m2).unwrap();
    let o = fours(&["check", path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("plant.m2: is required for plant kind rig"),
        "{err}"
    );
}

/// Defect 17: `fours check /dev/zero` read about 1 GB before running out of memory; every
/// file the CLI reads as a scene, sweep or solve file is refused past 10 MB, at once.
#[test]
fn an_endless_file_is_refused_before_it_fills_memory() {
    for command in [
        &["check", "/dev/zero"][..],
        &["run", "/dev/zero"],
        &["sweep", "/dev/zero"],
        &[
            "solve",
            "/dev/zero",
            "--free",
            "plant.k1=1",
            "--target",
            "x1_max=1",
        ],
    ] {
        let start = std::time::Instant::now();
        let o = fours(command);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{command:?}: {}", text(&o));
        assert!(
            err.contains("/dev/zero") && err.contains("larger than 10 MB"),
            "{command:?}: {err}"
        );
        assert!(
            start.elapsed().as_secs() < 10,
            "{command:?} took {:?}",
            start.elapsed()
        );
    }
}

/// A seeded mutation test over every shipped scene (600 cases, about 2 s): lines deleted, duplicated, swapped for
/// another type, numbers made extreme, the text truncated, a byte made invalid UTF-8. `fours
/// check` must exit 0 or 2, never panic or hang, and an exit 2 must name the file.
#[test]
fn mutated_scenes_are_accepted_or_refused_by_name() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let mut scenes = vec![];
    for dir in [
        "scenes/thesis",
        "scenes/rig",
        "scenes/examples",
        "scenes/measured",
    ] {
        for e in std::fs::read_dir(format!("{root}/{dir}")).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                scenes.push(p);
            }
        }
    }
    scenes.sort();
    let dir = tempfile::tempdir().unwrap();
    // The measured scenes' logs, beside the mutated copies as beside the scenes.
    for log in ["rig-log-a.csv", "rig-log-b.csv"] {
        std::fs::copy(
            format!("{root}/scenes/measured/{log}"),
            dir.path().join(log),
        )
        .unwrap();
    }
    // A fixed LCG: the same cases every run.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = |n: usize| {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
        ((state >> 33) as usize) % n.max(1)
    };
    let extremes = [
        "1e308", "-1e308", "0", "-0.0", "nan", "inf", "1e-320", "\"text\"", "[1, 2]", "true",
    ];
    let (mut accepted, mut refused) = (0, 0);
    for case in 0..600 {
        let scene = &scenes[next(scenes.len())];
        let text = std::fs::read_to_string(scene).unwrap();
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        let i = next(lines.len());
        let mut bytes = match case % 6 {
            0 => {
                lines.remove(i);
                lines.join("\n").into_bytes()
            }
            1 => {
                let l = lines[i].clone();
                lines.insert(i, l);
                lines.join("\n").into_bytes()
            }
            2 | 3 => {
                // A value swapped for an extreme or another type.
                if let Some((k, _)) = lines[i].split_once('=') {
                    lines[i] = format!("{k}= {}", extremes[next(extremes.len())]);
                }
                lines.join("\n").into_bytes()
            }
            4 => text.as_bytes()[..next(text.len())].to_vec(),
            _ => {
                let mut b = text.into_bytes();
                let j = next(b.len());
                b[j] = 0xff;
                b
            }
        };
        bytes.push(b'\n');
        let path = dir.path().join(format!("mutated-{case}.toml"));
        std::fs::write(&path, &bytes).unwrap();
        let o = fours(&["check", path.to_str().unwrap()]);
        let _ = std::fs::remove_file(&path);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !err.contains("panicked"),
            "case {case} ({}): {err}",
            scene.display()
        );
        match o.status.code() {
            Some(0) => accepted += 1,
            Some(2) => {
                assert!(
                    err.contains(&format!("mutated-{case}.toml")),
                    "case {case}: the error names the file: {err}"
                );
                refused += 1;
            }
            c => panic!("case {case} ({}): exit {c:?}: {err}", scene.display()),
        }
    }
    eprintln!("mutations: {accepted} accepted, {refused} refused");
    assert!(
        refused > 100 && accepted > 10,
        "{accepted} accepted, {refused} refused"
    );
}
