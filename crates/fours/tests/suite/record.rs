//! Recordings as their readers see them: the mcap crate and Rerun's own decoder read back
//! what a run wrote and agree with the CSV of the same run.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn fours() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_fours"));
    c.current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    c
}

fn run(args: &[&str]) -> Output {
    fours().args(args).output().expect("the binary runs")
}

/// (t, x1) of every CSV row.
fn csv_x1(path: &Path) -> Vec<(f64, f64)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            (c[0], c[1])
        })
        .collect()
}

fn recorded(dir: &Path, scene: &str, extra: &[&str]) -> (PathBuf, PathBuf, Vec<(f64, f64)>) {
    let csv = dir.join("run.csv");
    let mut args = vec![
        "run",
        scene,
        "--out",
        dir.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ];
    args.extend(extra);
    let o = run(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stem = Path::new(scene).file_stem().unwrap().to_str().unwrap();
    (
        dir.join(format!("{stem}.rrd")),
        dir.join(format!("{stem}.mcap")),
        csv_x1(&csv),
    )
}

const TABLE_2_3: &str = "scenes/thesis/table-2.3-closed-loop.toml";

#[test]
fn mcap_and_rrd_agree_with_the_csv() {
    let dir = tempfile::tempdir().unwrap();
    let (rrd, mcap, rows) = recorded(
        dir.path(),
        TABLE_2_3,
        &["--set", "run.t_end=10", "--set", "record.rate=50"],
    );
    assert!(rows.len() > 100);
    let (msgs, err) = fours_record::read::mcap_signals(&mcap);
    assert!(err.is_none(), "{err:?}");
    let msgs: Vec<_> = msgs
        .into_iter()
        .filter(|(g, _, _)| g == "displacement")
        .collect();
    assert_eq!(msgs.len(), rows.len());
    for ((_, log_time, m), (t, x1)) in msgs.iter().zip(&rows) {
        assert!((m["t"].as_f64().unwrap() - t).abs() <= 1e-9);
        assert!((m["x1"].as_f64().unwrap() - x1).abs() <= 1e-9 * x1.abs().max(1.0));
        assert_eq!(
            *log_time,
            (t * 1e9).round() as u64,
            "log time is simulation time"
        );
    }
    let (values, err) = fours_record::read::rrd_scalars(&rrd, "signals/displacement/x1");
    assert!(err.is_none(), "{err:?}");
    assert_eq!(values.len(), rows.len());
    let ts = std::f64::consts::TAU / 1000.0;
    for ((n, v), (t, x1)) in values.iter().zip(&rows) {
        assert_eq!(*n, (t / ts).round() as i64, "the sample timeline");
        assert!((v - x1).abs() <= 1e-9 * x1.abs().max(1.0));
    }
}

#[test]
fn mcap_has_every_channel_the_scene_and_its_origin() {
    let dir = tempfile::tempdir().unwrap();
    let (_, mcap, rows) = recorded(dir.path(), TABLE_2_3, &["--set", "run.t_end=5"]);
    let topics = fours_record::read::mcap_topics(&mcap).unwrap();
    for group in [
        "displacement",
        "velocity",
        "switch",
        "force",
        "energy",
        "power",
        "power_mean",
    ] {
        assert_eq!(
            topics.get(&format!("/signals/{group}")),
            Some(&rows.len()),
            "{group}: {topics:?}"
        );
    }
    assert_eq!(
        topics.get("/tf"),
        Some(&(3 * rows.len())),
        "connection point, payload and base each frame"
    );
    // The bodies once, then the two springs between them each frame.
    assert_eq!(topics.get("/scene"), Some(&(1 + rows.len())));
    assert!(
        topics.get("/events").is_some_and(|&n| n > 10),
        "switch events"
    );
    let bytes = std::fs::read(&mcap).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a finished file has a summary");
    assert_eq!(summary.attachment_indexes.len(), 1);
    assert_eq!(summary.metadata_indexes.len(), 1);
    let toml = mcap::read::attachment(&bytes, &summary.attachment_indexes[0]).unwrap();
    let text = String::from_utf8(toml.data.into_owned()).unwrap();
    assert!(
        text.contains("t_end = 5"),
        "the scene as run, with the override: {text}"
    );
}

#[test]
fn no_record_writes_no_recording_and_a_bad_out_fails_first() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&[
        "run",
        TABLE_2_3,
        "--set",
        "run.t_end=1",
        "--out",
        dir.path().to_str().unwrap(),
        "--no-record",
    ]);
    assert!(o.status.success());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    let csv = dir.path().join("x.csv");
    let o = run(&[
        "run",
        TABLE_2_3,
        "--out",
        "/proc/no-such-place",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("/proc/no-such-place"), "{err}");
}

#[test]
fn a_120_s_rig_run_stays_under_20_mb_per_format() {
    let dir = tempfile::tempdir().unwrap();
    let (rrd, mcap, _) = recorded(dir.path(), "scenes/thesis/fig-4.20-reduced-rig.toml", &[]);
    for f in [rrd, mcap] {
        let size = std::fs::metadata(&f).unwrap().len();
        assert!(size < 20_000_000, "{}: {size} bytes", f.display());
    }
}

/// Starts the 10⁶ s run and waits until its MCAP has grown past a few flushes.
fn start_long_run(dir: &Path) -> (std::process::Child, PathBuf, PathBuf) {
    let child = fours()
        .args([
            "run",
            "scenes/thesis/fig-3.7-extended.toml",
            "--set",
            "record.rate=50",
            "--out",
            dir.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mcap = dir.join("fig-3.7-extended.mcap");
    let rrd = dir.join("fig-3.7-extended.rrd");
    let start = Instant::now();
    while std::fs::metadata(&mcap).map(|m| m.len()).unwrap_or(0) < 4_000_000 {
        assert!(start.elapsed() < Duration::from_secs(60), "the run writes");
        std::thread::sleep(Duration::from_millis(50));
    }
    (child, rrd, mcap)
}

#[test]
fn a_killed_run_leaves_readable_recordings() {
    let dir = tempfile::tempdir().unwrap();
    let (mut child, rrd, mcap) = start_long_run(dir.path());
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let (messages, _) = fours_record::read::mcap_readable_messages(&mcap).unwrap();
    assert!(messages > 10_000, "{messages} messages before the cut");
    let (values, _) = fours_record::read::rrd_scalars(&rrd, "signals/displacement/x1");
    assert!(
        values.len() > 1000,
        "{} values before the cut",
        values.len()
    );
    assert!(values.windows(2).all(|w| w[0].0 < w[1].0));
}

#[test]
fn ctrl_c_finishes_both_files() {
    let dir = tempfile::tempdir().unwrap();
    let (mut child, rrd, mcap) = start_long_run(dir.path());
    super::common::ctrl_c(&child);
    assert_eq!(
        child.wait().unwrap().code(),
        Some(130),
        "an interrupted run exits 130 (128 + SIGINT) once its outputs are closed"
    );
    let bytes = std::fs::read(&mcap).unwrap();
    assert!(
        mcap::Summary::read(&bytes).unwrap().is_some(),
        "the MCAP was closed with its summary"
    );
    let (values, err) = fours_record::read::rrd_scalars(&rrd, "signals/displacement/x1");
    assert!(err.is_none(), "{err:?}");
    assert!(!values.is_empty());
}

#[test]
fn the_rrd_carries_a_blueprint_with_the_figures_views() {
    let dir = tempfile::tempdir().unwrap();
    let (rrd, _, _) = recorded(dir.path(), TABLE_2_3, &["--set", "run.t_end=1"]);
    let views = fours_record::read::rrd_blueprint_views(&rrd).unwrap();
    // Six stacked time series (displacement, velocity, switch, forces, powers, energies)
    // beside the phase plane, the 3D view, the events and the scene.
    assert_eq!(views.len(), 10, "{views:?}");
    // The phase plane shows the whole trajectory, not only the current point.
    let entities = fours_record::read::rrd_entities(&rrd).unwrap();
    for e in [
        "/phase",
        "/phase/trajectory",
        "/rig/payload",
        "/rig/springs/spring1",
        "/scene",
    ] {
        assert!(entities.contains(e), "{e} in {entities:?}");
    }
}

/// The rig's 3D view opens on a camera that frames plate, shaft, ring and base (issue 17): the
/// blueprint holds one eye, on one of its views (the 3D view is the only one with bodies),
/// looking at the centre of the bodies' bounding
/// box, and every vertex of the four bodies at rest lies inside its vertical field of view
/// (Rerun's 55°) and inside the same angle across, so a square view shows them whole.
#[test]
fn the_rig_view_opens_on_a_camera_framing_its_bodies() {
    let dir = tempfile::tempdir().unwrap();
    let (rrd, _, _) = recorded(
        dir.path(),
        "scenes/rig/fig-4.20-harmonic.toml",
        &["--set", "run.t_end=0.2"],
    );
    let eyes = fours_record::read::rrd_blueprint_eyes(&rrd).unwrap();
    assert_eq!(eyes.len(), 1, "{eyes:?}");
    let (entity, eye) = &eyes[0];
    let views = fours_record::read::rrd_blueprint_views(&rrd).unwrap();
    assert!(
        views
            .iter()
            .any(|v| *entity == format!("{v}/EyeControls3D")),
        "{entity} on a view of {views:?}"
    );
    // The bodies as run/rig.rs draws them at rest, base, shaft, ring and plate up the y axis:
    // its heights written here again, so that the test checks them rather than reads them.
    let points: Vec<[f32; 3]> = fours_rig::body_meshes()
        .into_iter()
        .zip([0.0f32, 0.15, 0.2, 0.3])
        .flat_map(|((_, vertices, _), y)| vertices.into_iter().map(move |v| [v[0], v[1] + y, v[2]]))
        .collect();
    let (lo, hi) = points
        .iter()
        .fold(([f32::MAX; 3], [f32::MIN; 3]), |(lo, hi), p| {
            (
                std::array::from_fn(|k| lo[k].min(p[k])),
                std::array::from_fn(|k| hi[k].max(p[k])),
            )
        });
    for k in 0..3 {
        let centre = 0.5 * (lo[k] + hi[k]);
        assert!(
            (eye.look_target[k] - centre).abs() < 1e-6,
            "{eye:?} {lo:?} {hi:?}"
        );
    }
    let half_fov = 0.5 * 55f32.to_radians();
    let widest = eye.widest(&points);
    assert!(
        widest < half_fov,
        "a body's point {widest} rad off the axis"
    );
    // Framed, not lost in the distance: the bodies fill over half the view's half-angle.
    assert!(
        widest > 0.5 * half_fov,
        "{widest} rad: the bodies are small"
    );
    // Seen from above the plate's plane, y up.
    assert!(eye.position[1] > eye.look_target[1], "{eye:?}");
}

/// The summary's analyses end the recording's log, so a viewer shows them beside the run:
/// an identification run's last `/events` entry is its `identify` line, the same text the
/// summary prints.
#[test]
fn the_recording_ends_with_the_summarys_analyses() {
    let dir = tempfile::tempdir().unwrap();
    let scene = "scenes/thesis/sec-4.4.1-identification-subsystem-1.toml";
    let (_, mcap, _) = recorded(dir.path(), scene, &[]);
    let events = fours_record::read::mcap_events(&mcap).unwrap();
    let last = events.last().unwrap();
    assert!(
        last.starts_with("identify   lines of Eq. 4.31"),
        "{events:?}"
    );
    let o = run(&["run", scene, "--no-record"]);
    let printed = String::from_utf8_lossy(&o.stdout);
    assert!(printed.lines().any(|l| l == last), "{printed}");
}

/// A fixed LCG: the same "random" moments and offsets every run.
struct Lcg(u64);

impl Lcg {
    fn below(&mut self, n: u64) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 33) % n.max(1)
    }
}

/// What a killed run's files hold before `fours repair`: the `.rrd`'s x1 values, the MCAP's
/// readable messages, the CSV's whole lines (bytes).
struct Killed {
    rrd: Vec<(i64, f64)>,
    mcap: u64,
    csv: Vec<u8>,
}

impl Killed {
    fn read(rrd: &Path, mcap: &Path, csv: &Path) -> Self {
        let (values, _) = fours_record::read::rrd_scalars(rrd, "signals/displacement/x1");
        let (messages, _) = fours_record::read::mcap_readable_messages(mcap).unwrap();
        let mut bytes = std::fs::read(csv).unwrap();
        bytes.truncate(bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1));
        Killed {
            rrd: values,
            mcap: messages,
            csv: bytes,
        }
    }
}

/// Repairs the three files and checks that each is finished and holds every whole record
/// the killed file had; the CSV's `.partial` takes its own name.
fn assert_repaired(rrd: &Path, mcap: &Path, csv_partial: &Path) {
    let before = Killed::read(rrd, mcap, csv_partial);
    let o = run(&[
        "repair",
        rrd.to_str().unwrap(),
        mcap.to_str().unwrap(),
        csv_partial.to_str().unwrap(),
    ]);
    let text = super::common::text(&o);
    assert!(o.status.success(), "{text}");
    assert_eq!(text.matches("repaired   ").count(), 3, "{text}");
    assert!(fours_record::read::rrd_is_finished(rrd).unwrap(), "{text}");
    let (after, err) = fours_record::read::rrd_scalars(rrd, "signals/displacement/x1");
    assert!(err.is_none(), "{err:?}");
    assert_eq!(after, before.rrd, "the .rrd keeps every x1 value it had");
    assert_eq!(
        fours_record::read::mcap_summary_messages(mcap).unwrap(),
        Some(before.mcap),
        "the MCAP's summary counts every message the killed file had"
    );
    let whole = csv_partial.with_extension("");
    assert!(!csv_partial.exists(), "{text}");
    assert_eq!(std::fs::read(&whole).unwrap(), before.csv, "{text}");
}

/// SIGKILL at seeded moments of a long lumped run and of a rig run: `fours plot` draws the
/// killed CSV and MCAP with a warning, and `fours repair` finishes all three files.
#[test]
fn repair_finishes_what_a_kill_left_at_any_moment() {
    let mut lcg = Lcg(0x5eed_4f5);
    let lumped = [
        "run",
        "scenes/thesis/fig-3.7-extended.toml",
        "--set",
        "record.rate=50",
    ];
    let rig = [
        "run",
        "scenes/rig/fig-4.20-harmonic.toml",
        "--set",
        "run.t_end=2000",
    ];
    for (k, (args, name)) in [
        (&lumped, "fig-3.7-extended"),
        (&lumped, "fig-3.7-extended"),
        (&lumped, "fig-3.7-extended"),
        (&rig, "fig-4.20-harmonic"),
        (&rig, "fig-4.20-harmonic"),
    ]
    .into_iter()
    .enumerate()
    {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().to_str().unwrap();
        let csv = dir.path().join("run.csv");
        let mut child = fours()
            .args(args)
            .args(["--out", d, "--csv", csv.to_str().unwrap(), "--force"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let mcap = dir.path().join(format!("{name}.mcap"));
        let rrd = dir.path().join(format!("{name}.rrd"));
        let start = Instant::now();
        while std::fs::metadata(&mcap).map(|m| m.len()).unwrap_or(0) < 100_000 {
            assert!(start.elapsed() < Duration::from_secs(60), "the run writes");
            std::thread::sleep(Duration::from_millis(20));
        }
        let wait = 100 + lcg.below(2400);
        std::thread::sleep(Duration::from_millis(wait));
        child.kill().unwrap(); // SIGKILL
        assert!(child.wait().unwrap().code().is_none(), "killed");
        let partial = dir.path().join("run.csv.partial");
        assert!(
            partial.exists() && !csv.exists(),
            "a killed run's CSV is .partial"
        );
        assert!(!fours_record::read::rrd_is_finished(&rrd).unwrap());
        if k == 0 {
            // What the kill cut off, which the plot must warn of: a CSV's partial last row
            // (the kill may also land just after a whole row), an MCAP's unfinished record.
            let csv_cut = !std::fs::read(&partial).unwrap().ends_with(b"\n");
            let (_, mcap_cut) = fours_record::read::mcap_readable_messages(&mcap).unwrap();
            for (file, cut) in [(&partial, csv_cut), (&mcap, mcap_cut)] {
                let figs = dir.path().join("figs");
                let o = run(&[
                    "plot",
                    file.to_str().unwrap(),
                    "--out",
                    figs.to_str().unwrap(),
                ]);
                let text = super::common::text(&o);
                assert!(o.status.success(), "{text}");
                assert_eq!(
                    text.contains("drawn up to its last whole record"),
                    cut,
                    "a warning exactly when the file ends in a cut: {text}"
                );
                let stem = if file == &partial { "run" } else { name };
                assert!(figs.join(format!("{stem}-signals.png")).exists(), "{text}");
            }
        }
        eprintln!("kill {k}: {name} after {wait} ms");
        assert_repaired(&rrd, &mcap, &partial);
    }
}

/// A finished run's files cut at seeded byte offsets, as a kill at any moment of the write
/// would leave them: each repair keeps every whole record before the cut.
#[test]
fn repair_keeps_every_whole_record_before_any_cut() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let csv = dir.path().join("run.csv");
    let o = run(&[
        "run",
        TABLE_2_3,
        "--set",
        "run.t_end=20",
        "--set",
        "record.rate=200",
        "--out",
        d,
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", super::common::text(&o));
    let name = Path::new(TABLE_2_3).file_stem().unwrap().to_str().unwrap();
    let files =
        ["rrd", "mcap"].map(|e| std::fs::read(dir.path().join(format!("{name}.{e}"))).unwrap());
    let table = std::fs::read(&csv).unwrap();
    let mut lcg = Lcg(0xc0ffee);
    for case in 0..12 {
        let cut = dir.path().join(format!("cut{case}"));
        std::fs::create_dir(&cut).unwrap();
        let [rrd, mcap] = ["rrd", "mcap"].map(|e| cut.join(format!("{name}.{e}")));
        let partial = cut.join("run.csv.partial");
        for (path, bytes) in [(&rrd, &files[0]), (&mcap, &files[1]), (&partial, &table)] {
            // Past the file's own header, so that there is something to keep.
            let at = 1024 + lcg.below(bytes.len() as u64 - 1024) as usize;
            std::fs::write(path, &bytes[..at]).unwrap();
        }
        assert_repaired(&rrd, &mcap, &partial);
    }
}

/// The recording logs the first 10 000 switches one by one, each the change of S between two
/// samples that the same run's CSV of every sample shows, then one warning and no more
/// switches, though the run switches 3 times as often.
#[test]
fn the_first_ten_thousand_switches_are_logged_then_one_warning() {
    let dir = tempfile::tempdir().unwrap();
    let scene = "scenes/thesis/fig-3.7-extended.toml";
    let short = "run.t_end=500";
    let o = run(&[
        "run",
        scene,
        "--set",
        short,
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let events =
        fours_record::read::mcap_events(&dir.path().join("fig-3.7-extended.mcap")).unwrap();

    let csv = dir.path().join("every-sample.csv");
    let args = [
        "run",
        scene,
        "--set",
        short,
        "--set",
        "record.rate=0",
        "--no-record",
    ];
    let o = run(&[&args[..], &["--csv", csv.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let states: Vec<(String, String)> = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (c[6].to_string(), c[7].to_string())
        })
        .collect();
    let changes: Vec<String> = states
        .windows(2)
        .filter(|w| w[0] != w[1])
        .map(|w| format!("switch to S = [{}, {}]", w[1].0, w[1].1))
        .collect();
    assert!(changes.len() > 30_000, "{} switches", changes.len());

    let logged: Vec<&String> = events
        .iter()
        .filter(|e| e.starts_with("switch to"))
        .collect();
    assert_eq!(logged.len(), 10_000);
    assert!(logged.iter().zip(&changes).all(|(e, c)| *e == c));
    let last = events
        .iter()
        .rposition(|e| e.starts_with("switch to"))
        .unwrap();
    assert_eq!(
        events[last + 1],
        "more than 10000 switches: the rest are not logged one by one"
    );
}
