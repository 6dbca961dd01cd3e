//! Issue 16: measured logs. A "measured" log is made here from the exact engine at values the
//! fit is not told, with units in its header, a start time other than 0 and deterministic
//! noise; `fours compare` and `fours fit` are then checked against what made it.

use super::common::{fours, text};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

/// A damped free decay on spring 1 of the exact engine: k1 and ζ1 are what the fits find.
fn decay_scene(k1: f64, zeta: f64, x0: f64, t_end: f64) -> String {
    format!(
        r#"description = "free decay on spring 1 (issue 16's synthetic truth)"

[plant]
kind = "ideal"
m1 = 1.0
k1 = {k1:?}
k2 = 4.0
damping_ratio1 = {zeta:?}

[initial]
x1 = {x0:?}

[sampling]
eta_s = 200

[law]
kind = "fixed"
state = "k1"

[run]
t_end = {t_end:?}

[record]
rate = 0
"#
    )
}

/// Runs `scene` and returns its CSV's (t, x1, v1) at every sample.
fn truth(dir: &Path, scene: &str) -> Vec<[f64; 3]> {
    let path = dir.join("truth.toml");
    std::fs::write(&path, scene).unwrap();
    let csv = dir.join("truth.csv");
    let o = fours(&[
        "run",
        path.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let mut r = csv::Reader::from_path(&csv).unwrap();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            let v = |i: usize| rec[i].parse::<f64>().unwrap();
            [v(0), v(1), v(2)]
        })
        .collect()
}

/// Gaussian-ish noise of standard deviation `sigma` from a fixed seed (sum of four uniforms
/// of an LCG, scaled): reproducible without a random crate's stream.
fn noise(seed: u64, sigma: f64) -> impl FnMut() -> f64 {
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    move || {
        let mut sum = 0.0;
        for _ in 0..4 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            sum += (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        }
        // The sum of 4 uniforms on [−½, ½] has variance 4/12.
        sum * sigma / (4.0f64 / 12.0).sqrt()
    }
}

/// Writes the log: time in ms from `start` s, x1 in mm with noise, every `every`-th sample.
fn write_log(path: &Path, rows: &[[f64; 3]], start: f64, sigma: f64, seed: u64, every: usize) {
    let mut n = noise(seed, sigma);
    let mut s = String::from("# synthetic: the exact engine's run with noise, for the tests\n");
    s += "time [ms],pos [mm],vel [mm/s]\n";
    for r in rows.iter().step_by(every) {
        s += &format!(
            "{:e},{:e},{:e}\n",
            (r[0] + start) * 1e3,
            (r[1] + n()) * 1e3,
            r[2] * 1e3
        );
    }
    std::fs::write(path, s).unwrap();
}

/// The scene with a `[measured]` log appended.
fn with_log(scene: &str, log: &str, signals: &str, start: f64) -> String {
    format!(
        "{scene}\n[measured]\nfile = \"{log}\"\ntime = \"time\"\nstart = {start:?}\nsignals = {{ {signals} }}\n"
    )
}

fn number_after(out: &str, line_start: &str, after: &str) -> f64 {
    let line = out
        .lines()
        .find(|l| l.trim_start().starts_with(line_start))
        .unwrap_or_else(|| panic!("no line {line_start:?} in\n{out}"));
    line.split(after)
        .nth(1)
        .unwrap_or_else(|| panic!("{line}"))
        .split_whitespace()
        .next()
        .unwrap()
        .trim_end_matches(',')
        .parse()
        .unwrap_or_else(|_| panic!("{line}"))
}

/// A column of `fours compare`'s table for `signal`: rms, max_error, nrmse, fit, lag.
fn compare_row(out: &str, signal: &str) -> Vec<f64> {
    let line = out
        .lines()
        .find(|l| l.split_whitespace().next() == Some(signal))
        .unwrap_or_else(|| panic!("no row {signal} in\n{out}"));
    line.split_whitespace()
        .filter_map(|w| w.parse::<f64>().ok())
        .collect()
}

#[test]
fn a_run_against_its_own_log_fits_exactly() {
    // The log is the run itself in ms and mm from t = 2.5 s: at the stamps, which are the
    // run's samples, the interpolated run is the run, so only the unit conversions' rounding
    // (1e-16 relative) remains.
    let dir = tempfile::tempdir().unwrap();
    let scene = decay_scene(4.0, 0.05, 0.1, 10.0);
    let rows = truth(dir.path(), &scene);
    write_log(&dir.path().join("log.csv"), &rows, 2.5, 0.0, 1, 1);
    let path = dir.path().join("scene.toml");
    std::fs::write(
        &path,
        with_log(&scene, "log.csv", "x1 = \"pos\", v1 = \"vel\"", 2.5),
    )
    .unwrap();
    let out_dir = dir.path().join("out");
    let o = fours(&[
        "compare",
        path.to_str().unwrap(),
        "--no-record",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let x1 = compare_row(&out, "x1");
    // rms, max error [m], nrmse, fit [%], lag [s]
    assert!(x1[0] < 1e-15 && x1[1] < 1e-15, "{out}");
    assert!(x1[3] > 100.0 - 1e-10 && x1[4] == 0.0, "{out}");
    // The metrics say the same.
    assert!(
        number_after(&out, "metrics", "fit_x1 = ") > 99.999_999,
        "{out}"
    );
    assert!(out_dir.join("scene-compare.png").is_file());
    assert!(out_dir.join("scene-compare.svg").is_file());
}

#[test]
fn compare_finds_a_logs_delay_and_reports_its_errors() {
    // The log's stamps run 0.4 s late (a logger's latency): the measured signal lags the
    // simulation, so the simulation leads by 0.4 s: lag −0.4 s, to one stamp (T_s = 15.7 ms)
    // plus the bias of a cross-correlation peak under a decaying envelope e^(−α t),
    // α/ω² = 0.1/4 = 0.025 s.
    // Its error is then that of a 0.4 s shift of x1 = 0.1 cos(2t) e^(−0.1 t): max near
    // 0.1 · 2 sin(0.4) = 7.8e-2 m, fit far from 100 %.
    let dir = tempfile::tempdir().unwrap();
    let scene = decay_scene(4.0, 0.05, 0.1, 12.0);
    let rows = truth(dir.path(), &scene);
    write_log(&dir.path().join("log.csv"), &rows, 0.4, 0.0, 1, 1);
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, with_log(&scene, "log.csv", "x1 = \"pos\"", 0.0)).unwrap();
    let o = fours(&[
        "compare",
        path.to_str().unwrap(),
        "--no-record",
        "--no-plot",
        "--set",
        "run.t_end=11",
    ]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let x1 = compare_row(&out, "x1");
    let ts = std::f64::consts::TAU / (200.0 * 2.0);
    assert!(
        (x1[4] + 0.4).abs() <= ts + 0.025,
        "lag {} vs −0.4 s\n{out}",
        x1[4]
    );
    assert!(x1[1] > 0.05 && x1[1] < 0.08, "{out}");
    assert!(x1[3] < 60.0, "{out}");
}

#[test]
fn a_fit_recovers_the_values_that_made_the_log_and_names_what_it_cannot() {
    // Truth k1 = 4.3 N/m (+7.5 %), ζ1 = 0.042 (−16 %), noise σ = 0.5 mm on x1. From the
    // guesses k1 = 4, ζ1 = 0.05, and k2 = 5 (spring 2 never acts under S = [1, 0]: no signal
    // determines it).
    let dir = tempfile::tempdir().unwrap();
    let truth_scene = decay_scene(4.3, 0.042, 0.1, 20.0);
    let rows = truth(dir.path(), &truth_scene);
    write_log(&dir.path().join("log.csv"), &rows, 1.0, 5e-4, 7, 1);
    let guess_scene = decay_scene(4.0, 0.05, 0.1, 20.0);
    let path = dir.path().join("rig.toml");
    std::fs::write(
        &path,
        with_log(&guess_scene, "log.csv", "x1 = \"pos\"", 1.0),
    )
    .unwrap();
    let out_dir = dir.path().join("fits");
    let o = fours(&[
        "fit",
        path.to_str().unwrap(),
        "--free",
        "plant.k1=4:3:6",
        "--free",
        "plant.damping_ratio1=0.05",
        "--free",
        "plant.k2=5",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let estimate = |key: &str| {
        let v = number_after(&out, &format!("estimate   {key}"), "= ");
        let se = number_after(&out, &format!("estimate   {key}"), "± ");
        (v, se)
    };
    for (key, truth) in [("plant.k1", 4.3), ("plant.damping_ratio1", 0.042)] {
        let (v, se) = estimate(key);
        assert!(
            (v - truth).abs() < 0.02 * truth && (v - truth).abs() < 3.0 * se,
            "{key} = {v} ± {se}, truth {truth}\n{out}"
        );
    }
    assert!(
        out.contains("warning    plant.k2 is not determined"),
        "{out}"
    );
    assert!(!out.contains("warning    plant.k1"), "{out}");
    // The fitted scene reproduces a second log it was not fitted to: from x1 = 0.15, other
    // noise.
    let fitted = out_dir.join("rig.fitted.toml");
    let text_fitted = std::fs::read_to_string(&fitted).unwrap();
    assert!(
        text_fitted.starts_with("# Fitted by `fours fit` on "),
        "{text_fitted}"
    );
    let second = truth(dir.path(), &decay_scene(4.3, 0.042, 0.15, 20.0));
    let log2 = dir.path().join("log2.csv");
    write_log(&log2, &second, 1.0, 5e-4, 99, 1);
    let o = fours(&[
        "compare",
        fitted.to_str().unwrap(),
        "--measured",
        log2.to_str().unwrap(),
        "--set",
        "initial.x1=0.15",
        "--no-record",
        "--no-plot",
    ]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    assert!(compare_row(&out, "x1")[3] > 95.0, "{out}");
}

proptest! {
    // The same six draws every run: a 3-standard-error bound on 12 estimates fails about 3 %
    // of random draws of a calibrated fit (the next test checks the calibration itself).
    #![proptest_config(ProptestConfig {
        cases: 6,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x4f17),
        ..ProptestConfig::default()
    })]
    /// Any true k1 and ζ1 within ±20 % of the guesses is recovered within 2 % and 3 standard
    /// errors from a log with 0.2 mm of noise.
    #[test]
    fn fits_recover_random_truths(dk in -0.2f64..0.2, dz in -0.2f64..0.2, seed in 0u64..1000) {
        let (k1, zeta) = (4.0 * (1.0 + dk), 0.05 * (1.0 + dz));
        let dir = tempfile::tempdir().unwrap();
        let rows = truth(dir.path(), &decay_scene(k1, zeta, 0.1, 15.0));
        write_log(&dir.path().join("log.csv"), &rows, 0.0, 2e-4, seed, 2);
        let path = dir.path().join("s.toml");
        std::fs::write(
            &path,
            // Every other sample: the log ends up to two truth periods before 15 s.
            with_log(&decay_scene(4.0, 0.05, 0.1, 14.9), "log.csv", "x1 = \"pos\"", 0.0),
        )
        .unwrap();
        let out_dir: PathBuf = dir.path().join("o");
        let o = fours(&[
            "fit", path.to_str().unwrap(),
            "--free", "plant.k1=4", "--free", "plant.damping_ratio1=0.05",
            "--out", out_dir.to_str().unwrap(),
        ]);
        let out = text(&o);
        prop_assert!(o.status.success(), "{}", out);
        for (key, truth) in [("plant.k1", k1), ("plant.damping_ratio1", zeta)] {
            let v = number_after(&out, &format!("estimate   {key}"), "= ");
            let se = number_after(&out, &format!("estimate   {key}"), "± ");
            prop_assert!(
                (v - truth).abs() < 0.02 * truth && (v - truth).abs() < 3.0 * se.max(1e-12),
                "{} = {} ± {}, truth {}\n{}", key, v, se, truth, out
            );
        }
    }
}

/// Runs `args` on a scene with the log `log_text` and expects exit 2 with each of `expect`
/// in the error, and nothing written in the output folder.
fn refuses(command: &str, log_text: &str, signals: &str, extra: &[&str], expect: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("log.csv"), log_text).unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(
        &path,
        with_log(&decay_scene(4.0, 0.05, 0.1, 1.0), "log.csv", signals, 0.0),
    )
    .unwrap();
    let out_dir = dir.path().join("out");
    let mut args = vec![
        command,
        path.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ];
    if command == "compare" {
        args.push("--no-record");
    }
    args.extend(extra);
    let o = fours(&args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    for e in expect {
        assert!(err.contains(e), "{e:?} not in\n{err}");
    }
    assert!(!out_dir.exists(), "nothing is written on bad input");
}

const GOOD_LOG: &str = "time [s],pos [mm]\n0,100\n0.5,-50\n1.0,20\n1.5,1\n";

#[test]
fn bad_logs_are_refused_with_file_line_and_column() {
    let pos = "x1 = \"pos\"";
    refuses(
        "compare",
        "time [s],pos [mm]\n0,1\n0.5,2\n0.5,3\n1.2,4\n",
        pos,
        &[],
        &["log.csv:4", "column `time`", "must increase"],
    );
    refuses(
        "compare",
        "time [s],pos [mm]\n0,1\n0.5,nan\n1.2,4\n",
        pos,
        &[],
        &["log.csv:3", "column `pos`", "not a finite number"],
    );
    refuses(
        "compare",
        "time [s],pos [furlong]\n0,1\n1.2,4\n",
        pos,
        &[],
        &["column `pos`", "unknown unit `furlong`", "mm"],
    );
    refuses(
        "compare",
        "time [s],pos [deg]\n0,1\n1.2,4\n",
        pos,
        &[],
        &["column `pos`", "unit `deg` is not a length"],
    );
    refuses(
        "compare",
        GOOD_LOG,
        "x1 = \"theta\"",
        &[],
        &["column `theta`", "is not a column of the log", "time, pos"],
    );
    refuses(
        "compare",
        "time [s],pos [mm]\n0,1\n0.5,4\n",
        pos,
        &[],
        &["run.t_end", "longer than the log", "ends at t = 0.5 s"],
    );
    refuses(
        "compare",
        GOOD_LOG,
        "x9 = \"pos\"",
        &[],
        &["measured.signals.x9", "x1, v1, x2, u1, u2"],
    );
    refuses(
        "fit",
        GOOD_LOG,
        pos,
        &["--free", "plant.k1=4:5:6"],
        &["--free", "outside its bounds [5, 6]"],
    );
    refuses(
        "fit",
        GOOD_LOG,
        pos,
        &["--free", "plant.k1=-4"],
        &["--free", "the scene rejects the guess", "plant.k1"],
    );
    refuses(
        "fit",
        GOOD_LOG,
        pos,
        &["--free", "plant.k1=4", "--signal", "v1"],
        &["--signal", "maps no column to it", "x1"],
    );
}

#[test]
fn the_rig_is_calibrated_to_its_synthetic_log() {
    // scenes/measured: rig-log-a.csv and rig-log-b.csv are the multibody rig at J1 +7 %,
    // kθ1 +4 %, M_fc1 −15 % and a 0.8 mm air gap driven by a held multi-sine current
    // reference, θ1 quantised to 16384 counts a turn with 2 counts of noise, every row one
    // sample late (make-logs.py). The calibration scene's motor follows the log's current.
    // From the thesis's values the fit finds J1, kθ1 and M_fc1 within 2 % and 3 standard
    // errors; the air gap, with clutch 2 holding the shaft the whole run, moves nothing and
    // is reported. Measured: J1 0.1294463 ± 1.8e-5 (1.4 σ), kθ1 0.1559851 ± 1.7e-5 (0.9 σ),
    // M_fc1 0.0068711 ± 2.6e-6 (2.1 σ), 71 runs in 33 s.
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("fits");
    let o = fours(&[
        "fit",
        "scenes/measured/rig-calibration.toml",
        "--free",
        "plant.m1=0.121",
        "--free",
        "plant.k1=0.15",
        "--free",
        "plant.coulomb1=0.00809",
        "--free",
        "rig.air_gap=0.6e-3",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    for (key, truth) in [
        ("plant.m1", 0.12947),
        ("plant.k1", 0.156),
        ("plant.coulomb1", 0.0068765),
    ] {
        let v = number_after(&out, &format!("estimate   {key}"), "= ");
        let se = number_after(&out, &format!("estimate   {key}"), "± ");
        assert!(
            (v - truth).abs() < 0.02 * truth && (v - truth).abs() < 3.0 * se,
            "{key} = {v} ± {se}, truth {truth}\n{out}"
        );
    }
    assert!(
        out.contains("warning    rig.air_gap is not determined"),
        "{out}"
    );
    // The fitted scene against the second log, whose multi-sine it was not fitted to: the
    // log drives the motor, so naming it is all it takes.
    let fitted = out_dir.join("rig-calibration.fitted.toml");
    let o = fours(&[
        "compare",
        fitted.to_str().unwrap(),
        "--measured",
        "scenes/measured/rig-log-b.csv",
        "--no-record",
        "--no-plot",
    ]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    assert!(compare_row(&out, "x1")[3] > 95.0, "{out}");
}

#[test]
fn the_recordings_carry_the_log_beside_the_run() {
    // The measured x1 goes under the run's displacement group, so the Rerun view of that
    // group (and a Foxglove plot of /measured/…) overlays it on the simulated x1, one point
    // per compared stamp.
    let dir = tempfile::tempdir().unwrap();
    let scene = decay_scene(4.0, 0.05, 0.1, 5.0);
    let rows = truth(dir.path(), &scene);
    write_log(&dir.path().join("log.csv"), &rows, 0.0, 1e-4, 3, 1);
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, with_log(&scene, "log.csv", "x1 = \"pos\"", 0.0)).unwrap();
    let out_dir = dir.path().join("rec");
    let o = fours(&[
        "compare",
        path.to_str().unwrap(),
        "--no-plot",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let entities = fours_record::read::rrd_entities(&out_dir.join("scene.rrd")).unwrap();
    assert!(
        entities.contains("/signals/displacement/measured/x1")
            && entities.contains("/signals/displacement/x1"),
        "{entities:?}"
    );
    // Every stamp but perhaps the last, which the ms conversion may put a hair past the
    // run's last sample.
    let topics = fours_record::read::mcap_topics(&out_dir.join("scene.mcap")).unwrap();
    let n = topics
        .get("/measured/displacement/x1")
        .copied()
        .unwrap_or(0);
    assert!(
        n + 1 >= rows.len() && n <= rows.len(),
        "{n} of {}: {topics:?}",
        rows.len()
    );
}

#[test]
fn logs_may_be_parquet_or_mcap() {
    // The same run as a Parquet file (time in s, position in mm) and as the run's own MCAP
    // recording (JSON channels, the log time in ns): each compares as the CSV does.
    use arrow_array::{ArrayRef, Float64Array, RecordBatch};
    use std::sync::Arc;
    let dir = tempfile::tempdir().unwrap();
    let scene = decay_scene(4.0, 0.05, 0.1, 5.0);
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, &scene).unwrap();
    let rec = dir.path().join("rec");
    let o = fours(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        rec.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let rows = truth(dir.path(), &scene);
    let parquet_path = dir.path().join("log.parquet");
    let t: ArrayRef = Arc::new(Float64Array::from_iter_values(rows.iter().map(|r| r[0])));
    let x: ArrayRef = Arc::new(Float64Array::from_iter_values(
        rows.iter().map(|r| r[1] * 1e3),
    ));
    let batch = RecordBatch::try_from_iter([("time [s]", t), ("pos [mm]", x)]).unwrap();
    let mut w = parquet::arrow::ArrowWriter::try_new(
        std::fs::File::create(&parquet_path).unwrap(),
        batch.schema(),
        None,
    )
    .unwrap();
    w.write(&batch).unwrap();
    w.close().unwrap();
    let with_parquet = with_log(&scene, "log.parquet", "x1 = \"pos\"", 0.0);
    std::fs::write(&path, with_parquet).unwrap();
    let o = fours(&[
        "compare",
        path.to_str().unwrap(),
        "--no-record",
        "--no-plot",
    ]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let x1 = compare_row(&out, "x1");
    assert!(x1[1] < 1e-15 && x1[3] > 100.0 - 1e-10, "{out}");
    // The recording: `x1` is the one topic's field of that name, `t` the log time [ns].
    let mcap = rec.join("scene.mcap");
    let o = fours(&[
        "compare",
        path.to_str().unwrap(),
        "--measured",
        mcap.to_str().unwrap(),
        "--set",
        "measured.time=\"t\"",
        "--set",
        "measured.signals={x1=\"x1\"}",
        "--no-record",
        "--no-plot",
    ]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let x1 = compare_row(&out, "x1");
    // The ns log times move the stamps by < 0.5 ns: |ẋ1| ≤ 0.2 m/s gives < 1e-10 m.
    assert!(x1[1] < 1e-10 && x1[3] > 100.0 - 1e-6, "{out}");
    let o = fours(&[
        "compare",
        path.to_str().unwrap(),
        "--measured",
        mcap.to_str().unwrap(),
        "--set",
        "measured.time=\"t\"",
        "--set",
        "measured.signals={x1=\"theta\"}",
        "--no-record",
    ]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        err.contains("column `theta`") && err.contains("/signals/displacement/x1"),
        "{err}"
    );
}

#[test]
fn compare_against_another_run() {
    // --against a run's CSV, its recording, or a scene run first: every common signal.
    let dir = tempfile::tempdir().unwrap();
    let scene = decay_scene(4.0, 0.05, 0.1, 5.0);
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, &scene).unwrap();
    let csv = dir.path().join("run.csv");
    let o = fours(&[
        "run",
        path.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let out_dir = dir.path().join("out");
    let compare = |against: &Path| {
        let o = fours(&[
            "compare",
            path.to_str().unwrap(),
            "--against",
            against.to_str().unwrap(),
            "--no-record",
            "--no-plot",
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        let out = text(&o);
        assert!(o.status.success(), "{out}");
        out
    };
    let out = compare(&csv);
    for signal in ["x1", "v1", "u1"] {
        let row = compare_row(&out, signal);
        assert!(row[1] == 0.0 && row[3] == 100.0, "{signal}: {out}");
    }
    // x2 = u2 = 0 the whole run: no variance to fit (NaN), and no lag.
    assert_eq!(compare_row(&out, "x2").last().copied(), Some(0.0), "{out}");
    // Another scene: k1 4 % stiffer. Its x1 at the run's stamps differs by the phase it
    // gains, 2 % of ω0 t: ~2 % · 2 · 5 s · 0.1 m ≈ 0.02 m at the end, well off 100 %.
    let stiffer = dir.path().join("stiffer.toml");
    std::fs::write(&stiffer, decay_scene(4.16, 0.05, 0.1, 5.0)).unwrap();
    let out = compare(&stiffer);
    let x1 = compare_row(&out, "x1");
    assert!(out_dir.join("stiffer.against.csv").is_file(), "{out}");
    assert!(x1[3] > 50.0 && x1[3] < 99.0 && x1[1] > 0.005, "{out}");
    let o = fours(&[
        "compare",
        path.to_str().unwrap(),
        "--against",
        "nope.csv",
        "--measured",
        "log.csv",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

/// The numbers of a `identify   lines of Eq. 4.31 …` line: the two lines' slopes and
/// intercepts, kθ, M_fc, then the dynamic fit's kθ, J, d, M_fc.
fn identify_numbers(out: &str) -> Vec<f64> {
    let line = out
        .lines()
        .find(|l| l.starts_with("identify"))
        .unwrap_or_else(|| panic!("no identify line in\n{out}"));
    line.split(|c: char| c.is_whitespace() || c == ',' || c == ';' || c == ':')
        .filter_map(|w| w.parse::<f64>().ok())
        .filter(|v| *v != 4.31)
        .collect()
}

#[test]
fn sec_4_4_1_identifies_from_a_log() {
    // The quasi-static sweep of Sec. 4.4.1 on the exact engine (Table 4.2's subsystem 1),
    // every sample recorded: its recording, read back as a log, identifies exactly what the
    // run did. The same sweep logged as a rig would (θ1 quantised to 16384 counts a turn, in
    // degrees, no velocity column, the motor current in A) keeps the lines within 0.1 % (kθ)
    // and 0.5 % (M_fc): a count (3.8e-4 rad) is 1e-3 of the sweep's 0.5 rad and the velocity's
    // sign, all the lines need, survives the central differences. The dynamic fit's θ̈1,
    // differenced twice from counts, is noise (J comes out near half), which is why the rig
    // logs the velocity.
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec");
    let csv = dir.path().join("run.csv");
    let scene = "scenes/thesis/sec-4.4.1-identification-subsystem-1.toml";
    let o = fours(&[
        "run",
        scene,
        "--set",
        "record.rate=0",
        "--out",
        rec.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let run_out = text(&o);
    assert!(o.status.success(), "{run_out}");
    let from_run = identify_numbers(&run_out);
    let mcap = rec.join("sec-4.4.1-identification-subsystem-1.mcap");
    let o = fours(&[
        "identify",
        mcap.to_str().unwrap(),
        "--angle",
        "x1",
        "--velocity",
        "v1",
        "--torque",
        "disturbance",
    ]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    assert_eq!(identify_numbers(&out), from_run, "{out}\n{run_out}");
    // As the rig logs it.
    let count = std::f64::consts::TAU / 16384.0;
    let mut log = String::from("t [s],theta1 [deg],i_m [A]\n");
    let mut r = csv::Reader::from_path(&csv).unwrap();
    for rec in r.records() {
        let rec = rec.unwrap();
        let (t, x1): (f64, f64) = (rec[0].parse().unwrap(), rec[1].parse().unwrap());
        let theta = (x1 / count).round() * count;
        let current = 0.08775 * (0.11 * t).sin() / 0.0585;
        log += &format!("{t:?},{:?},{current:?}\n", theta.to_degrees());
    }
    let log_path = dir.path().join("log.csv");
    std::fs::write(&log_path, log).unwrap();
    let o = fours(&[
        "identify",
        log_path.to_str().unwrap(),
        "--angle",
        "theta1",
        "--torque",
        "i_m",
    ]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let from_log = identify_numbers(&out);
    let (k, fc) = (from_run[4], from_run[5]);
    println!(
        "run: kθ {k}, M_fc {fc}; log: kθ {}, M_fc {}",
        from_log[4], from_log[5]
    );
    assert!((from_log[4] / k - 1.0).abs() < 1e-3, "{out}\n{run_out}");
    assert!((from_log[5] / fc - 1.0).abs() < 5e-3, "{out}\n{run_out}");
    // A log that only moves one way identifies nothing.
    std::fs::write(&log_path, "t,theta1,M\n0,0,0\n1,0.1,0.01\n2,0.2,0.02\n").unwrap();
    let o = fours(&[
        "identify",
        log_path.to_str().unwrap(),
        "--angle",
        "theta1",
        "--torque",
        "M",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = fours(&[
        "identify",
        log_path.to_str().unwrap(),
        "--angle",
        "phi",
        "--torque",
        "M",
    ]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(
        o.status.code() == Some(2) && err.contains("column `phi`"),
        "{err}"
    );
}

/// The fit's standard errors are what they say: over 120 logs of 0.2 mm noise (seeds 0…119)
/// the z-scores (estimate − truth) / standard error of k1 and ζ1 have a mean within 0.3 of 0
/// (its own standard error is 0.09) and a standard deviation within 0.85…1.15 (that of a
/// sample of 120 is 0.065). Measured: means 0.089 and 0.105, deviations 1.010 and 1.009.
#[test]
fn fit_standard_errors_are_calibrated() {
    let (k1, zeta) = (4.0, 0.05);
    let mut z = [vec![], vec![]];
    let dir = tempfile::tempdir().unwrap();
    let rows = truth(dir.path(), &decay_scene(k1, zeta, 0.1, 15.0));
    let path = dir.path().join("s.toml");
    std::fs::write(
        &path,
        with_log(
            &decay_scene(4.0, 0.05, 0.1, 14.9),
            "log.csv",
            "x1 = \"pos\"",
            0.0,
        ),
    )
    .unwrap();
    for seed in 0..120u64 {
        write_log(&dir.path().join("log.csv"), &rows, 0.0, 2e-4, seed, 2);
        let out_dir = dir.path().join("o");
        let o = fours(&[
            "fit",
            path.to_str().unwrap(),
            "--free",
            "plant.k1=4",
            "--free",
            "plant.damping_ratio1=0.05",
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        let out = text(&o);
        assert!(o.status.success(), "{out}");
        for (k, (key, truth)) in [("plant.k1", k1), ("plant.damping_ratio1", zeta)]
            .into_iter()
            .enumerate()
        {
            let v = number_after(&out, &format!("estimate   {key}"), "= ");
            let se = number_after(&out, &format!("estimate   {key}"), "± ");
            z[k].push((v - truth) / se);
        }
    }
    for (key, z) in ["k1", "zeta1"].iter().zip(&z) {
        let n = z.len() as f64;
        let mean = z.iter().sum::<f64>() / n;
        let sd = (z.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        eprintln!("{key}: z-scores mean {mean:.3}, standard deviation {sd:.3}");
        assert!(
            mean.abs() < 0.3 && (0.85..1.15).contains(&sd),
            "{key}: mean {mean}, sd {sd}"
        );
    }
}
