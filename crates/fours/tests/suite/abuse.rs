//! The CLI under a hostile but fair user (issue 15): each case as the user meets it, with the
//! exact command, its exit code and what it leaves on disk.

use super::common::{ctrl_c, fours, spawn, text};
use std::path::Path;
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
/// does; before, `plant.k2=1e300` wrote NaN rows from the second on and exited 0. (Spring 2's
/// damping ratio is set to 0: its d2 = 2 D √(k2 J2) would be refused before the run, as too
/// stiff for the step.)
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
        "--set",
        "plant.damping_ratio2=0",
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

/// Bearing damping too stiff for the rig's explicit step is refused before the run, with the
/// longest step it allows and the steps per sample that reach it: with J2 = J1/10⁴ = 1.21e-5
/// kg·m² and the d2 the scene resolves from its damping ratio (printed), dt ≤ J2/d2.
#[test]
fn a_damping_too_stiff_for_the_rigs_step_is_refused_with_the_steps_it_needs() {
    let o = fours(&[
        "run",
        "scenes/rig/fig-4.20-harmonic.toml",
        "--no-record",
        "--set",
        "plant.damping_ratio2=5",
        "--set",
        "plant.m2=0",
        "--set",
        "rig.inertia_ratio=1e4",
        "--set",
        "rig.ring_body=false",
    ]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("scenes/rig/fig-4.20-harmonic.toml"), "{out}");
    let d2: f64 = out
        .split("d2 = ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .expect(&out);
    let longest = 1.21e-5 / d2;
    let ts = 5.643219252712202e-2;
    assert!(
        out.contains(&format!("needs dt <= {longest:.4e} s")),
        "{out}"
    );
    assert!(
        out.contains(&format!(
            "take steps_per_sample >= {}",
            (ts / longest).ceil()
        )),
        "{out}"
    );
}

/// Ctrl-C on `fours run`: the summary of what ran, exit 130, and no metric is inf (the late
/// peak of a run stopped before its last tenth is NaN; it printed `inf` and exited 0 before).
#[test]
fn ctrl_c_on_a_run_exits_130_with_finite_or_nan_metrics() {
    // Ten times Fig. 3.7's length, so that the run is still going at the signal (the scene
    // itself now ends in about 1.5 s).
    let child = spawn(&[
        "run",
        "scenes/thesis/fig-3.7-extended.toml",
        "--no-record",
        "--set",
        "run.t_end=1e7",
    ]);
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

/// Seeded mutations of the shipped scenes: lines deleted, duplicated, swapped for another
/// type, numbers made extreme, the text truncated, a byte made invalid UTF-8. The same cases
/// every run, written into a folder that also holds the measured scenes' logs.
struct Mutations {
    scenes: Vec<std::path::PathBuf>,
    dir: tempfile::TempDir,
    state: u64,
}

impl Mutations {
    fn new(seed: u64) -> Self {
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
        for log in [
            "rig-log-a.csv",
            "rig-log-b.csv",
            "reference-a.csv",
            "reference-b.csv",
        ] {
            std::fs::copy(
                format!("{root}/scenes/measured/{log}"),
                dir.path().join(log),
            )
            .unwrap();
        }
        Mutations {
            scenes,
            dir,
            state: seed,
        }
    }

    fn next(&mut self, n: usize) -> usize {
        self.state = self.state.wrapping_mul(6364136223846793005).wrapping_add(1);
        ((self.state >> 33) as usize) % n.max(1)
    }

    /// Case `case`: the scene mutated and the file it is written to.
    fn case(&mut self, case: usize) -> (std::path::PathBuf, std::path::PathBuf) {
        const EXTREMES: [&str; 10] = [
            "1e308", "-1e308", "0", "-0.0", "nan", "inf", "1e-320", "\"text\"", "[1, 2]", "true",
        ];
        let pick = self.next(self.scenes.len());
        let scene = self.scenes[pick].clone();
        let text = std::fs::read_to_string(&scene).unwrap();
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        let i = self.next(lines.len());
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
                    lines[i] = format!("{k}= {}", EXTREMES[self.next(EXTREMES.len())]);
                }
                lines.join("\n").into_bytes()
            }
            4 => text.as_bytes()[..self.next(text.len())].to_vec(),
            _ => {
                let mut b = text.into_bytes();
                let j = self.next(b.len());
                b[j] = 0xff;
                b
            }
        };
        bytes.push(b'\n');
        let path = self.dir.path().join(format!("mutated-{case}.toml"));
        std::fs::write(&path, &bytes).unwrap();
        (scene, path)
    }
}

/// The mutation test of `fours check` (600 cases, about 2 s): every case exits 0 or 2, never
/// panics or hangs, and an exit 2 names the file.
#[test]
fn mutated_scenes_are_accepted_or_refused_by_name() {
    let mut mutations = Mutations::new(0x2545_f491_4f6c_dd1d);
    let (mut accepted, mut refused) = (0, 0);
    for case in 0..600 {
        let (scene, path) = mutations.case(case);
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

/// The mutation test of `fours run` (160 cases, each run for at most 0.3 s of scene time,
/// about 15 s): every case exits 0, 1 (a divergence or a failure it reports) or 2, never
/// panics, never runs past 30 s, and an exit 1 or 2 names the file.
#[test]
fn mutated_scenes_run_or_are_refused_by_name() {
    let mut mutations = Mutations::new(0x9e37_79b9_7f4a_7c15);
    let mut codes = std::collections::BTreeMap::new();
    for case in 0..160 {
        let (scene, path) = mutations.case(case);
        let start = std::time::Instant::now();
        let mut child = Command::new(env!("CARGO_BIN_EXE_fours"))
            .args(["run", path.to_str().unwrap(), "--no-record"])
            .args(["--set", "run.t_end=0.3"])
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if start.elapsed().as_secs() > 30 {
                let _ = child.kill();
                panic!("case {case} ({}) hangs", scene.display());
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        };
        let mut err = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
        let _ = std::fs::remove_file(&path);
        assert!(
            !err.contains("panicked"),
            "case {case} ({}): {err}",
            scene.display()
        );
        match status.code() {
            Some(0) => {}
            Some(1 | 2) => assert!(
                err.contains(&format!("mutated-{case}.toml")),
                "case {case} ({}): the error names the file: {err}",
                scene.display()
            ),
            c => panic!("case {case} ({}): exit {c:?}: {err}", scene.display()),
        }
        *codes.entry(status.code()).or_insert(0) += 1;
    }
    eprintln!("mutated runs by exit code: {codes:?}");
    assert!(codes.get(&Some(0)).is_some_and(|&n| n > 20), "{codes:?}");
    assert!(codes.get(&Some(2)).is_some_and(|&n| n > 20), "{codes:?}");
}

/// Defects 2–4: `fours merge` takes exactly one sweep's complete set of finished shards (each
/// carries its record, `<shard>.json`: the sweep's identity, its index, its runs, whether it
/// finished), checks every cell a number belongs in, and leaves no table, partial or whole,
/// after an error.
#[test]
fn merge_takes_one_sweeps_complete_set_of_finished_shards_or_nothing() {
    use super::sweep::grid;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let shard = |name: &str, i: u64, n: u64, extra: &[&str]| {
        let s = format!("{i}/{n}");
        let mut args = vec!["--shard", s.as_str()];
        args.extend(extra);
        grid(d, name, &args);
        d.join(format!("{name}.shard-{i}-of-{n}.csv"))
    };
    let s: Vec<_> = (0..3).map(|i| shard("g", i, 3, &[])).collect();
    let out = d.join("merged.csv");
    let merge = |files: &[&std::path::Path]| {
        let mut args = vec!["merge".to_string()];
        args.extend(files.iter().map(|f| f.to_str().unwrap().to_string()));
        args.extend([
            "--table".into(),
            out.to_str().unwrap().into(),
            "--no-plot".into(),
        ]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        fours(&args)
    };
    let refused = |files: &[&std::path::Path], expect: &[&str]| {
        let o = merge(files);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{files:?}: {}", text(&o));
        for e in expect {
            assert!(err.contains(e), "{e:?} not in {err}");
        }
        assert!(!out.exists(), "no table after an error: {err}");
        assert!(
            !d.join("merged.csv.partial").exists(),
            "no partial table: {err}"
        );
    };
    // An incomplete set: the last shard missing, or one shard alone.
    refused(
        &[&s[0], &s[1]],
        &["the sweep has 3 shards: shard 2 is missing"],
    );
    refused(&[&s[1]], &["shard 0, 2 are missing"]);
    // A shard twice.
    refused(&[&s[0], &s[1], &s[1], &s[2]], &["is shard 1 again"]);
    // A shard of another sweep (another --set): its identity differs.
    let foreign = shard("h", 1, 3, &["--set", "sampling.eta_s=900"]);
    refused(
        &[&s[0], &foreign, &s[2]],
        &["h.shard-1-of-3.csv", "not shards of one sweep"],
    );
    // An interrupted shard: its record says so.
    let json = |p: &std::path::Path| p.with_extension("json");
    let unfinished = d.join("u.shard-2-of-3.csv");
    std::fs::copy(&s[2], &unfinished).unwrap();
    let record = std::fs::read_to_string(json(&s[2])).unwrap();
    std::fs::write(
        json(&unfinished),
        record.replace("\"finished\": true", "\"finished\": false"),
    )
    .unwrap();
    refused(
        &[&s[0], &s[1], &unfinished],
        &["u.shard-2-of-3.csv", "did not finish"],
    );
    // Damaged tables: truncated, header only, an extra cell, a bad run number, a word.
    let table = std::fs::read_to_string(&s[1]).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    let damaged = |name: &str, text: String| {
        let p = d.join(format!("{name}.shard-1-of-3.csv"));
        std::fs::write(&p, text).unwrap();
        std::fs::copy(json(&s[1]), json(&p)).unwrap();
        p
    };
    let cut = damaged("cut", lines[..lines.len() - 1].join("\n") + "\n");
    refused(
        &[&s[0], &cut, &s[2]],
        &["cut.shard-1-of-3.csv", "truncated"],
    );
    let head = damaged("head", format!("{}\n", lines[0]));
    refused(
        &[&s[0], &head, &s[2]],
        &["head.shard-1-of-3.csv", "truncated"],
    );
    let extra = damaged(
        "extra",
        table.replacen(&format!("{}\n", lines[1]), &format!("{},1\n", lines[1]), 1),
    );
    refused(&[&s[0], &extra, &s[2]], &["extra.shard-1-of-3.csv"]);
    let mut renumbered: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    renumbered[2] = renumbered[2].replacen(|c: char| c.is_ascii_digit(), "9", 1);
    let bad_run = damaged("run", renumbered.join("\n") + "\n");
    refused(
        &[&s[0], &bad_run, &s[2]],
        &["run.shard-1-of-3.csv", "line 3"],
    );
    let cells: Vec<&str> = lines[1].split(',').collect();
    let word_row = format!("{},abc,{}", cells[..2].join(","), cells[3..].join(","));
    let word = damaged("word", table.replacen(lines[1], &word_row, 1));
    refused(
        &[&s[0], &word, &s[2]],
        &["word.shard-1-of-3.csv", "line 2", "`abc` is not a number"],
    );
    // A table without a record is not a shard.
    let bare = d.join("bare.shard-1-of-3.csv");
    std::fs::copy(&s[1], &bare).unwrap();
    refused(
        &[&s[0], &bare, &s[2]],
        &["has no shard record", "bare.shard-1-of-3.json"],
    );
    // And the complete set merges.
    let o = merge(&[&s[2], &s[0], &s[1]]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(out.exists() && !d.join("merged.csv.partial").exists());
}

/// Defect 7's other half: SIGTERM (a cluster's scheduler, `kill`) and SIGHUP (a closed
/// terminal) stop a run as Ctrl-C does: exit 130, the summary of what ran, and a CSV of whole
/// rows (before, SIGTERM killed it mid-row).
#[test]
fn sigterm_stops_a_run_like_ctrl_c() {
    for signal in ["-TERM", "-HUP"] {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("run.csv");
        let child = spawn(&[
            "run",
            "scenes/thesis/fig-3.7-extended.toml",
            "--no-record",
            "--set",
            "record.rate=200",
            "--csv",
            csv.to_str().unwrap(),
        ]);
        std::thread::sleep(std::time::Duration::from_millis(1500));
        assert!(Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap()
            .success());
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(130), "{signal}: {}", text(&o));
        assert!(String::from_utf8_lossy(&o.stdout).contains("interrupted at t = "));
        let rows = std::fs::read_to_string(&csv).unwrap();
        assert!(
            rows.ends_with('\n') && rows.lines().count() > 10,
            "{signal}"
        );
        assert!(
            rows.lines().skip(1).all(|l| l.split(',').count() == 8),
            "{signal}: whole rows"
        );
    }
}

/// Defect 15: work that would take hours or fill the disk is refused before it starts, with
/// the estimate and the flag that lifts the refusal; a grid's size comes from its counts,
/// before any value is made (the billion-value key reached 7.2 GB before).
#[test]
fn runaway_work_is_estimated_and_refused_before_it_starts() {
    // Absolute paths: the commands run in an empty folder, which must stay empty.
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/thesis/table-2.3-closed-loop.toml"
    );
    let rig = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/rig/fig-4.20-harmonic.toml"
    );
    let cases: &[(&[&str], &[&str])] = &[
        // 9.5·10¹⁰ samples of the exact engine.
        (
            &[
                "run",
                scene,
                "--no-record",
                "--set",
                "sampling.eta_s=1e5",
                "--set",
                "run.t_end=6e6",
            ],
            &["would take about 80 min", "95492965855 samples", "--force"],
        ),
        // A rig run of 1e9 s: 1.77e10 samples at 20 steps each, 8e4 steps/s.
        (
            &["run", rig, "--no-record", "--set", "run.t_end=1e9"],
            &["would take about 51 days", "--force"],
        ),
        // Every sample of 1.6·10⁸ into the CSV: 17.5 GB.
        (
            &[
                "run",
                scene,
                "--no-record",
                "--csv",
                "x.csv",
                "--set",
                "record.rate=0",
                "--set",
                "record.max_rows=0",
                "--set",
                "run.t_end=1e6",
            ],
            &["write about 17.5 GB", "159154944 rows", "--force"],
        ),
        (
            &["sweep", scene, "--vary", "law.kp=0:1:1000000000"],
            &["law.kp: count 1000000000 is above 10000000 values a key"],
        ),
        (
            &[
                "sweep",
                scene,
                "--vary",
                "plant.k1=1:2:5000",
                "--vary",
                "plant.m1=1:2:5000",
            ],
            &["the grid has 25000000 runs, above 10000000: give --force"],
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (args, expect) in cases {
        let start = std::time::Instant::now();
        let o = Command::new(env!("CARGO_BIN_EXE_fours"))
            .args(*args)
            .current_dir(dir.path())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        for e in *expect {
            assert!(err.contains(e), "{args:?}: {e:?} not in {err}");
        }
        assert!(start.elapsed().as_secs() < 10, "refused at once: {args:?}");
        assert!(
            std::fs::read_dir(dir.path()).unwrap().next().is_none(),
            "nothing written: {args:?}"
        );
    }
    // --force lifts the refusal: the run starts (and stops at Ctrl-C).
    let child = spawn(&[
        "run",
        scene,
        "--no-record",
        "--force",
        "--set",
        "sampling.eta_s=1e5",
        "--set",
        "run.t_end=6e6",
    ]);
    std::thread::sleep(std::time::Duration::from_millis(1500));
    ctrl_c(&child);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("estimate   95492965855 samples: about 80 min")
    );
}

/// Defect 11: two writers of the same outputs. Before, two runs into one `--out` both exited
/// 0 and the MCAP was corrupt; now a run or study locks the outputs of its name in their
/// folder (`<out>/.<name>.lock`, an advisory lock the OS drops with the process), and a
/// second writer of that name, run or sweep, exits 2 naming the holder's pid and command,
/// having written nothing. Outputs of other names share the folder (scenes run side by side,
/// a job array's shards).
#[test]
fn a_second_writer_of_the_same_outputs_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rec");
    let mut first = spawn(&[
        "run",
        "scenes/thesis/fig-3.7-extended.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    // Until the first run holds the lock (its recordings exist once it does).
    let t0 = std::time::Instant::now();
    while !out.join("fig-3.7-extended.mcap").exists() {
        assert!(t0.elapsed().as_secs() < 30, "the first run never started");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let same = fours(&[
        "run",
        "scenes/thesis/fig-3.7-extended.toml",
        "--set",
        "run.t_end=10",
        "--out",
        out.to_str().unwrap(),
    ]);
    let sweep = fours(&[
        "sweep",
        "scenes/sweeps/fig-6.6-shock-response-spectra.toml",
        "--out",
        out.to_str().unwrap(),
        "--name",
        "fig-3.7-extended",
        "--no-plot",
    ]);
    let other = fours(&[
        "run",
        "scenes/thesis/table-2.3-closed-loop.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    let holder = format!("pid {}", first.id());
    let still_running = first.try_wait().unwrap().is_none();
    ctrl_c(&first);
    let _ = first.wait();
    assert!(still_running, "the first run was still writing");
    for o in [&same, &sweep] {
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{}", text(o));
        assert!(
            err.contains("another fours is writing fig-3.7-extended.*") && err.contains(&holder),
            "{err}"
        );
    }
    assert!(!out.join("fig-3.7-extended.csv").exists());
    assert!(!out.join("fig-3.7-extended.csv.partial").exists());
    assert!(other.status.success(), "{}", text(&other));
    assert!(out.join("table-2.3-closed-loop.mcap").exists());
    // The first has gone: its outputs are free again.
    let o = fours(&[
        "run",
        "scenes/thesis/fig-3.7-extended.toml",
        "--set",
        "run.t_end=10",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
}

/// Defect 13 on the exact engine: a force of 1e308 N or an initial state of ±1e308 keeps the
/// state finite while its energies overflow (1e308² = inf). Before, such runs exited 0 with
/// inf and NaN energies; now any non-finite signal or energy stops the run at that sample
/// (exit 1), naming the time, the quantity and the state; the CSV holds the finite samples
/// before it, and no metric is inf.
#[test]
fn an_overflowing_lumped_run_stops_and_says_what_overflowed() {
    for (set, what) in [
        ("disturbance.amplitude=1e308", "kinetic energy"),
        ("initial.x1=1e308", "energy of spring 1"),
        ("initial.v1=-1e308", "kinetic energy"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("run.csv");
        let o = fours(&[
            "run",
            "scenes/thesis/table-2.3-closed-loop.toml",
            "--set",
            set,
            "--csv",
            csv.to_str().unwrap(),
        ]);
        let out = text(&o);
        assert_eq!(o.status.code(), Some(1), "{set}: {out}");
        assert!(
            out.contains("the run diverged at t = ")
                && out.contains(&format!("its {what} is not finite")),
            "{set}: {out}"
        );
        let metrics = out.lines().find(|l| l.starts_with("metrics")).unwrap();
        assert!(!metrics.contains("inf"), "{set}: {metrics}");
        let rows = std::fs::read_to_string(&csv).unwrap();
        // A force of 1e308 N overflows after the first period: its first sample stays.
        let kept = if set.starts_with("disturbance") { 2 } else { 1 };
        assert_eq!(rows.lines().count(), kept, "{set}: {rows}");
        assert!(
            rows.lines()
                .skip(1)
                .flat_map(|l| l.split(','))
                .all(|c| c.parse::<f64>().is_ok_and(f64::is_finite)),
            "{set}: {rows}"
        );
    }
}

/// Defect 9: a run whose outputs cannot all be opened leaves none of them. Before, a `.mcap`
/// path that is a folder left the `.rrd` (119 kB of blueprint and scene), and a viewer URL
/// that is not one left a 0-byte `.rrd`; now whatever the failed open made, files, the
/// folder's lock and folders it created, is removed, and what was there before stays.
#[test]
fn a_run_that_cannot_open_its_outputs_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rec");
    std::fs::create_dir_all(out.join("table-2.3-closed-loop.mcap")).unwrap();
    std::fs::write(out.join("keep.txt"), "the user's").unwrap();
    let csv = dir.path().join("run.csv");
    let o = fours(&[
        "run",
        "scenes/thesis/table-2.3-closed-loop.toml",
        "--out",
        out.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("Is a directory"), "{}", text(&o));
    let mut left: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["keep.txt", "table-2.3-closed-loop.mcap"]);
    assert!(!csv.exists() && !dir.path().join("run.csv.partial").exists());
    let fresh = dir.path().join("fresh");
    let o = fours(&[
        "run",
        "scenes/thesis/table-2.3-closed-loop.toml",
        "--out",
        fresh.to_str().unwrap(),
        "--viewer",
        "not a url",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(!fresh.exists(), "the folder it made is gone");
}

/// A small disk of its own (a tmpfs, unmounted on drop), where the machine allows mounting
/// one (as root, as in CI); `None` elsewhere.
struct SmallDisk(tempfile::TempDir);

impl SmallDisk {
    fn mount(size: &str) -> Option<Self> {
        let dir = tempfile::tempdir().ok()?;
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir.path())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        ok.then_some(SmallDisk(dir))
    }

    fn path(&self, name: &str) -> String {
        self.0.path().join(name).to_string_lossy().into_owned()
    }

    /// Fills what is left with a file, until the disk says it is full.
    fn fill(&self) {
        use std::io::Write;
        let mut f = std::fs::File::create(self.0.path().join("filler")).unwrap();
        let block = vec![0u8; 1 << 16];
        while f.write_all(&block).is_ok() {}
        let _ = f.write_all(&[0]);
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg("-l").arg(self.0.path()).status();
    }
}

/// Defect 10: a full disk stops a run with "No space left on device" and the file, exit 1,
/// and the recordings are still closed (the run held back space for that); a run that would
/// not fit is refused before it starts; a CSV that could not be written whole stays
/// `.partial`; a sweep whose table cannot be started leaves nothing.
#[test]
fn a_full_disk_stops_the_run_names_the_cause_and_closes_the_recordings() {
    let Some(disk) = SmallDisk::mount("12m") else {
        eprintln!("skipped: this machine does not let the test mount a small tmpfs (not root)");
        return;
    };
    let out = disk.path("rec");
    let fig = "scenes/thesis/fig-3.7-extended.toml";
    let o = fours(&["run", fig, "--out", &out]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("free: give --force"), "{}", text(&o));
    assert!(!Path::new(&out).join("fig-3.7-extended.rrd").exists());

    let o = fours(&["run", fig, "--out", &out, "--force"]);
    let err = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("No space left on device"), "{err}");
    assert!(
        err.contains("fig-3.7-extended."),
        "the file is named: {err}"
    );
    assert!(err.contains("closed its outputs"), "{err}");
    let rrd = Path::new(&out).join("fig-3.7-extended.rrd");
    let mcap = Path::new(&out).join("fig-3.7-extended.mcap");
    assert!(fours_record::read::rrd_is_finished(&rrd).unwrap(), "{err}");
    let (readable, cut) = fours_record::read::mcap_readable_messages(&mcap).unwrap();
    assert!(!cut && readable > 1000, "{readable} messages, cut: {cut}");
    assert_eq!(
        fours_record::read::mcap_summary_messages(&mcap).unwrap(),
        Some(readable)
    );

    let csv = disk.path("x.csv");
    let o = fours(&[
        "run",
        fig,
        "--no-record",
        "--csv",
        &csv,
        "--set",
        "record.rate=0",
        "--force",
    ]);
    let err = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("x.csv.partial: No space left on device"),
        "{err}"
    );
    assert!(
        !Path::new(&csv).exists(),
        "a CSV not written whole keeps no whole name"
    );

    disk.fill();
    let o = fours(&[
        "sweep",
        "scenes/sweeps/fig-6.6-shock-response-spectra.toml",
        "--out",
        &disk.path("sweep"),
        "--no-plot",
    ]);
    let err = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("No space left on device"), "{err}");
    let left: Vec<_> = std::fs::read_dir(disk.path("sweep"))
        .map(|r| r.map(|e| e.unwrap().file_name()).collect())
        .unwrap_or_default();
    assert!(
        left.iter().all(|f| f.to_string_lossy().ends_with(".lock")),
        "{left:?}"
    );
}
