//! Issue 16: a log drives a run (`[disturbance]` and `[base] kind = "table"`). The numbers:
//! a 1 kHz table of a sine driving the exact engine is the harmonic's run to linear
//! interpolation's error, (Ωh)²/12 of the response (the model's own test derives it);
//! the rig turns a current column into torque by the motor's K_t.

use super::common::{fours, text};
use std::path::Path;

/// The ideal 4S (m1 = 1 kg, k1 = 1 N/m, η_s = 500, the velocity law), its `[disturbance]`
/// or `[base]` given, rows at every sample.
fn scene(section: &str) -> String {
    scene_with("kind = \"velocity\"", section)
}

/// [`scene`] with the `[law]` keys given.
fn scene_with(law: &str, section: &str) -> String {
    format!(
        r#"description = "issue 16: a table drives the exact engine"

[plant]
kind = "ideal"
m1 = 1.0
k1 = 1.0

[sampling]
eta_s = 500

[law]
{law}

{section}

[record]
rate = 0
"#
    )
}

/// Writes `value(t)` at 1 kHz for 0 ≤ t ≤ 20 s, stamped in ms from `t0` s, under `header`.
fn write_table(path: &Path, header: &str, t0: f64, value: impl Fn(f64) -> f64) {
    let mut s = format!("# synthetic, for the tests\nt [ms],{header}\n");
    for k in 0..=20_000 {
        let t = k as f64 * 1e-3;
        s += &format!("{:?},{:?}\n", (t0 + t) * 1e3, value(t));
    }
    std::fs::write(path, s).unwrap();
}

/// x1 at every row of a run of the scene text, and the run's last time.
fn x1(dir: &Path, name: &str, text_: &str, extra: &[&str]) -> (Vec<f64>, f64) {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text_).unwrap();
    let csv = dir.join(format!("{name}.csv"));
    let mut args = vec![
        "run",
        path.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ];
    args.extend(extra);
    let o = fours(&args);
    assert!(o.status.success(), "{}", text(&o));
    let mut r = csv::Reader::from_path(&csv).unwrap();
    let rows: Vec<(f64, f64)> = r
        .records()
        .map(|rec| {
            let rec = rec.unwrap();
            (rec[0].parse().unwrap(), rec[1].parse().unwrap())
        })
        .collect();
    let end = rows.last().unwrap().0;
    (rows.into_iter().map(|r| r.1).collect(), end)
}

/// A file of the repository, by its path from the root.
fn repo_file(path: &str) -> String {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    std::fs::read_to_string(Path::new(root).join(path)).unwrap()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_log_drives_the_exact_engine_and_the_run_ends_with_it() {
    let dir = tempfile::tempdir().unwrap();
    // F = 0.5 sin(10 t) N in the log, stamped from 1000 ms: scale = 2 makes it sin(10 t), the
    // first stamp is the run's t = 0, and without run.t_end the run ends with the log.
    write_table(&dir.path().join("f.csv"), "F [N]", 1.0, |t| {
        0.5 * (10.0 * t).sin()
    });
    let table = |extra: &str| {
        scene(&format!(
            "[disturbance]\nkind = \"table\"\nfile = \"f.csv\"\ncolumn = \"F\"\nscale = 2.0\n{extra}"
        ))
    };
    let harmonic = |phase: f64| {
        scene(&format!(
            "[disturbance]\nkind = \"harmonic\"\namplitude = 1.0\nomega = 10.0\nphase = {phase:?}\n\n[run]\nt_end = 20.0"
        ))
    };
    let (a, end) = x1(dir.path(), "table", &table(""), &[]);
    let (b, _) = x1(dir.path(), "harmonic", &harmonic(0.0), &[]);
    let peak = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let bound = (10.0f64 * 1e-3).powi(2) / 12.0 * peak;
    let d = max_diff(&a, &b);
    println!("end {end} s, peak {peak:.4e}, table − harmonic {d:.3e}, bound {bound:.3e}");
    assert!(
        (end - 20.0).abs() < 2.0 * std::f64::consts::TAU / 500.0,
        "{end}"
    );
    assert!(d <= 1.05 * bound && d >= 0.5 * bound, "{d} vs {bound}");
    // delay = 0.05 s acts the log 0.05 s later: as if the run's t = 0 were at the log's
    // 0.95 s, 50 ms before its first stamp (the first value held until then).
    let (c, _) = x1(
        dir.path(),
        "delayed",
        &table("delay = 0.05\n\n[run]\nt_end = 19.9"),
        &[],
    );
    let (h, _) = x1(
        dir.path(),
        "early",
        &table("start = 0.95\n\n[run]\nt_end = 19.9"),
        &[],
    );
    let d = max_diff(&c, &h);
    println!("delay 0.05 s vs start 0.95 s: {d:.3e}");
    assert!(d <= 1e-12, "{d}");
}

#[test]
fn a_log_drives_the_base() {
    // x0 = 2 sin(3 t) mm, logged in mm, against the harmonic base of Eq. 6.5 (0.002 m) on
    // spring 1 alone: the interpolation error of the base's displacement, (Ωh)²/12 of the
    // response. (Under a switching law the sampled ẋ0, piecewise constant here, may move a
    // switch by a period, so the comparison holds the clutches.)
    let fixed = "kind = \"fixed\"\nstate = \"k1\"";
    let dir = tempfile::tempdir().unwrap();
    write_table(&dir.path().join("x0.csv"), "x0 [mm]", 0.0, |t| {
        2.0 * (3.0 * t).sin()
    });
    let table = "[base]\nkind = \"table\"\nfile = \"x0.csv\"\ncolumn = \"x0\"";
    let (a, _) = x1(dir.path(), "table", &scene_with(fixed, table), &[]);
    let harmonic =
        "[base]\nkind = \"harmonic\"\namplitude = 0.002\nomega = 3.0\n\n[run]\nt_end = 20.0";
    let (b, _) = x1(dir.path(), "harmonic", &scene_with(fixed, harmonic), &[]);
    let peak = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let d = max_diff(&a, &b);
    let bound = (3.0f64 * 1e-3).powi(2) / 12.0 * peak;
    println!("base table − harmonic {d:.3e}, peak {peak:.3e}, bound {bound:.3e}");
    assert!(peak > 1e-3);
    assert!(d <= 1.05 * bound && d >= 0.5 * bound, "{d} vs {bound}");
}

#[test]
fn the_rig_motor_follows_a_current_column_through_k_t() {
    // The calibration scene's current reference, and the same as a torque K_t i in N·m:
    // the rig runs the same.
    let dir = tempfile::tempdir().unwrap();
    let log = repo_file("scenes/measured/rig-log-a.csv");
    let mut torque = String::from("t [s],M [N·m]\n");
    for line in log.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        torque += &format!("{},{:?}\n", f[0], f[2].parse::<f64>().unwrap() * 0.0585);
    }
    let torque_path = dir.path().join("torque.csv");
    std::fs::write(&torque_path, torque).unwrap();
    let run = |name: &str, extra: &[String]| {
        let csv = dir.path().join(format!("{name}.csv"));
        let mut args: Vec<String> = [
            "run",
            "scenes/measured/rig-calibration.toml",
            "--set",
            "run.t_end=3",
            "--csv",
            csv.to_str().unwrap(),
        ]
        .map(String::from)
        .to_vec();
        args.extend_from_slice(extra);
        let o = fours(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(o.status.success(), "{}", text(&o));
        let mut r = csv::Reader::from_path(&csv).unwrap();
        r.records()
            .map(|rec| rec.unwrap()[1].parse::<f64>().unwrap())
            .collect::<Vec<_>>()
    };
    let current = run("current", &[]);
    let torque = run(
        "torque",
        &[
            "--set".into(),
            format!("disturbance.file={:?}", torque_path.to_str().unwrap()),
            "--set".into(),
            "disturbance.column=\"M\"".into(),
        ],
    );
    let peak = current.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let d = max_diff(&current, &torque);
    println!("rig: current column vs K_t-scaled torque column {d:.3e} rad (peak {peak:.3e} rad)");
    assert!(peak > 0.05, "the motor moves the plate: {peak}");
    assert!(d <= 1e-9, "{d}");
}

/// Runs `scene` with `set`, expecting exit 2 with every one of `expect` in its error and
/// nothing written.
fn refuses(dir: &Path, scene_text: &str, set: &[&str], expect: &[&str]) {
    let path = dir.join("bad.toml");
    std::fs::write(&path, scene_text).unwrap();
    let out = dir.join("out");
    let mut args = vec![
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    for s in set {
        args.extend(["--set", s]);
    }
    let o = fours(&args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    for e in expect {
        assert!(err.contains(e), "{e:?} not in\n{err}");
    }
    assert!(!out.exists(), "nothing is written on bad input");
}

#[test]
fn bad_tables_are_refused_with_file_line_and_key() {
    let dir = tempfile::tempdir().unwrap();
    write_table(&dir.path().join("f.csv"), "F [N]", 0.0, |t| t.sin());
    std::fs::write(dir.path().join("amps.csv"), "t,F [A]\n0,1\n1,2\n").unwrap();
    std::fs::write(dir.path().join("gap.csv"), "t,F\n0,1\n1,nan\n2,3\n").unwrap();
    let good = scene("[disturbance]\nkind = \"table\"\nfile = \"f.csv\"\ncolumn = \"F\"");
    refuses(
        dir.path(),
        &good,
        &["disturbance.column=\"G\""],
        &[
            "bad.toml:",
            "disturbance.column",
            "f.csv:2",
            "column `G`",
            "is not a column",
            "t, F",
        ],
    );
    refuses(
        dir.path(),
        &good,
        &["disturbance.file=\"amps.csv\""],
        &[
            "disturbance.column",
            "amps.csv:1",
            "unit `A` is not a force",
        ],
    );
    refuses(
        dir.path(),
        &good,
        &["disturbance.file=\"gap.csv\""],
        &["gap.csv:3", "column `F`", "`nan` is not a finite number"],
    );
    refuses(
        dir.path(),
        &good,
        &["disturbance.file=\"none.csv\""],
        &["disturbance.file", "none.csv", "cannot read"],
    );
    refuses(
        dir.path(),
        &good,
        &["run.t_end=30"],
        &["run.t_end", "longer than the table", "ends at t = 20 s"],
    );
    refuses(
        dir.path(),
        &good,
        &["disturbance.amplitude=1"],
        &[
            "disturbance.amplitude",
            "not a key of disturbance kind table",
            "file, column",
        ],
    );
    refuses(
        dir.path(),
        &good,
        &["disturbance.interpolation=\"cubic\""],
        &["disturbance.interpolation", "linear", "hold"],
    );
    refuses(
        dir.path(),
        &good,
        &["disturbance.scale=nan"],
        &["disturbance.scale", "finite"],
    );
    refuses(
        dir.path(),
        &scene("[disturbance]\nkind = \"table\"\ncolumn = \"F\"\n\n[run]\nt_end = 1.0"),
        &[],
        &[
            "disturbance.file",
            "is required for kind table",
            "[measured]",
        ],
    );
    refuses(
        dir.path(),
        &scene("[disturbance]\nkind = \"harmonic\"\namplitude = 1.0\nomega = 1.0\nfile = \"f.csv\"\n\n[run]\nt_end = 1.0"),
        &[],
        &["disturbance.file", "not a key of disturbance kind harmonic"],
    );
}

#[test]
fn a_fit_finds_the_delay_of_a_logged_forcing() {
    // The truth: spring 1 alone (ζ1 = 0.05) driven by a two-sine force logged at 100 Hz
    // and acting 37 ms late; the log: its x1 at every sample. A fit from delay = 0 finds the
    // 37 ms (a noiseless log: to the search's tolerance).
    let dir = tempfile::tempdir().unwrap();
    write_table(&dir.path().join("f.csv"), "F [N]", 0.0, |t| {
        (1.3 * t).sin() + 0.5 * (3.1 * t + 1.0).sin()
    });
    let fixed = "kind = \"fixed\"\nstate = \"k1\"";
    let with = |delay: f64, measured: &str| {
        scene_with(
            fixed,
            &format!(
                "[disturbance]\nkind = \"table\"\nfile = \"f.csv\"\ncolumn = \"F\"\ndelay = {delay:?}\n\n[run]\nt_end = 15.0\n{measured}"
            ),
        )
        .replace("k1 = 1.0", "k1 = 4.0\ndamping_ratio1 = 0.05")
    };
    let truth = dir.path().join("truth.toml");
    std::fs::write(&truth, with(0.037, "")).unwrap();
    let csv = dir.path().join("truth.csv");
    let o = fours(&[
        "run",
        truth.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let guess = dir.path().join("guess.toml");
    let measured = "\n[measured]\nfile = \"truth.csv\"\nsignals = { x1 = \"x1\" }";
    std::fs::write(&guess, with(0.0, measured)).unwrap();
    let o = fours(&[
        "fit",
        guess.to_str().unwrap(),
        "--free",
        "disturbance.delay=0:-0.2:0.2",
        "--out",
        dir.path().join("fits").to_str().unwrap(),
    ]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let line = out
        .lines()
        .find(|l| l.starts_with("estimate   disturbance.delay"))
        .unwrap_or_else(|| panic!("{out}"));
    let v: f64 = line
        .split("= ")
        .nth(1)
        .unwrap()
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((v - 0.037).abs() < 1e-5, "{line}\n{out}");
}

#[test]
fn a_log_drives_the_rigs_base() {
    // The versine base shock of scenes/rig/base-shock-versine.toml (x̂0 = 0.1 rad, η_d = 4),
    // clutches held, and the same x0(t) as a 1 kHz table in degrees. The table's own error,
    // x̂0/2 (Ωh)²/8 ≈ 1e-7 rad, is below what the rig's base drive adds: it sets the base's
    // speed to θ̇0 at each physics step's end, first order in dt, which puts the base up to
    // dt max|θ̇0| = 1.008e-3 · 0.22 = 2.2e-4 rad off x0(t) in either run, differently.
    let dir = tempfile::tempdir().unwrap();
    let text_ = repo_file("scenes/rig/base-shock-versine.toml");
    let law = text_.find("[law]").unwrap();
    let held = format!(
        "{}[law]\nkind = \"fixed\"\nstate = \"k1\"\n\n[run]\nt_end = 8.0\n\n[record]\nrate = 0\n",
        &text_[..law]
    );
    let versine = dir.path().join("versine.toml");
    std::fs::write(&versine, &held).unwrap();
    let omega0 = (0.15f64 / 0.121).sqrt();
    let tau = std::f64::consts::TAU / omega0 / 4.0;
    let omega = std::f64::consts::TAU / tau;
    let mut table = String::from("t [s],theta0 [deg]\n");
    for k in 0..=9000 {
        let t = k as f64 * 1e-3;
        let x0 = if t <= tau {
            0.05 * (1.0 - (omega * t).cos())
        } else {
            0.0
        };
        table += &format!("{t:?},{:?}\n", x0.to_degrees());
    }
    std::fs::write(dir.path().join("x0.csv"), table).unwrap();
    let b = held.find("[base]").unwrap();
    let e = held[b..].find("[sampling]").unwrap() + b;
    let tabled = format!(
        "{}[base]\nkind = \"table\"\nfile = \"x0.csv\"\ncolumn = \"theta0\"\n\n{}",
        &held[..b],
        &held[e..]
    );
    let table_scene = dir.path().join("table.toml");
    std::fs::write(&table_scene, tabled).unwrap();
    let x1_of = |scene: &Path, name: &str| {
        let csv = dir.path().join(format!("{name}.csv"));
        let o = fours(&[
            "run",
            scene.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o));
        let mut r = csv::Reader::from_path(&csv).unwrap();
        r.records()
            .map(|rec| rec.unwrap()[1].parse::<f64>().unwrap())
            .collect::<Vec<_>>()
    };
    let a = x1_of(&versine, "versine");
    let b = x1_of(&table_scene, "table");
    let peak = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let d = max_diff(&a, &b);
    println!("rig base: versine vs table {d:.3e} rad (peak {peak:.3e} rad)");
    assert!(peak > 0.02, "the base moves the plate: {peak}");
    assert!(d <= 2.2e-4, "{d}");
}

#[test]
fn the_motor_constant_turns_the_current_into_torque() {
    // With the ideal motor (M_d as demanded), K_t = 2 · 0.0585 on the log's current is the
    // current scaled by 2: the same run to the last bit.
    let run = |name: &str, set: &[&str]| {
        let dir = std::env::temp_dir().join(format!("fours-kt-{}-{name}", std::process::id()));
        let csv = dir.join("run.csv");
        let mut args = vec![
            "run",
            "scenes/measured/rig-calibration.toml",
            "--set",
            "run.t_end=3",
            "--set",
            "rig.motor=\"ideal\"",
            "--csv",
            csv.to_str().unwrap(),
        ];
        for s in set {
            args.extend(["--set", s]);
        }
        let o = fours(&args);
        assert!(o.status.success(), "{}", text(&o));
        let rows = std::fs::read_to_string(&csv).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        rows
    };
    let by_kt = run("kt", &["rig.motor_constant=0.117"]);
    let by_scale = run("scale", &["disturbance.scale=2"]);
    let plain = run("plain", &[]);
    assert_eq!(by_kt, by_scale);
    assert_ne!(by_kt, plain);
}

#[test]
fn a_fit_finds_an_encoder_offset() {
    // The log is the run's x1 in mm with 2 mm added (an encoder's zero); `measured.offsets`
    // takes it off, and a fit of it with k1 from 3.8 finds both (a noiseless log).
    let dir = tempfile::tempdir().unwrap();
    let decay = scene_with(
        "kind = \"fixed\"\nstate = \"k1\"",
        "[initial]\nx1 = 0.1\n\n[run]\nt_end = 5.0",
    )
    .replace("k1 = 1.0", "k1 = 4.0\ndamping_ratio1 = 0.05");
    let (x, _) = x1(dir.path(), "truth", &decay, &[]);
    let ts = std::f64::consts::TAU / 2.0 / 500.0;
    let mut log = String::from("t [s],pos [mm]\n");
    for (n, x) in x.iter().enumerate() {
        log += &format!("{:?},{:?}\n", n as f64 * ts, (x + 0.002) * 1e3);
    }
    std::fs::write(dir.path().join("log.csv"), log).unwrap();
    let guess = dir.path().join("guess.toml");
    std::fs::write(
        &guess,
        format!(
            "{}\n[measured]\nfile = \"log.csv\"\nsignals = {{ x1 = \"pos\" }}\n",
            decay.replace("k1 = 4.0", "k1 = 3.8")
        ),
    )
    .unwrap();
    let fits = dir.path().join("fits");
    let o = fours(&[
        "fit",
        guess.to_str().unwrap(),
        "--free",
        "measured.offsets.x1=0",
        "--free",
        "plant.k1=3.8",
        "--out",
        fits.to_str().unwrap(),
    ]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let estimate = |key: &str| -> f64 {
        let line = out
            .lines()
            .find(|l| l.starts_with(&format!("estimate   {key} ")))
            .unwrap_or_else(|| panic!("{key}: {out}"));
        line.split("= ")
            .nth(1)
            .unwrap()
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    assert!(
        (estimate("measured.offsets.x1") - 0.002).abs() < 1e-9,
        "{out}"
    );
    assert!((estimate("plant.k1") - 4.0).abs() < 1e-7, "{out}");
    let fitted = std::fs::read_to_string(fits.join("guess.fitted.toml")).unwrap();
    assert!(fitted.contains("offsets = { x1 = 0.00"), "{fitted}");
}

#[test]
fn a_log_drives_the_psss_base() {
    // The PSSS of chapter 6 (κ = 0.5, Δd = 0.1) on x0 = 2 sin(3 t) mm, as a 1 kHz table and
    // as the harmonic base, its switch held closed (S = [1, 0]) and held open ([0, 1]): the
    // runs differ by the interpolation's error, (Ωh)²/12 of the response.
    let dir = tempfile::tempdir().unwrap();
    write_table(&dir.path().join("x0.csv"), "x0 [mm]", 0.0, |t| {
        2.0 * (3.0 * t).sin()
    });
    let psss = |state: &str, base: &str| {
        format!(
            "description = \"psss on a base\"\n[plant]\nkind = \"psss\"\nm1 = 1.0\nk1 = 1.0\nkappa = 0.5\ndelta_d = 0.1\n[sampling]\neta_s = 500\n[law]\nkind = \"fixed\"\nstate = \"{state}\"\n{base}\n[record]\nrate = 0\n"
        )
    };
    let table = "[base]\nkind = \"table\"\nfile = \"x0.csv\"\ncolumn = \"x0\"";
    let harmonic =
        "[base]\nkind = \"harmonic\"\namplitude = 0.002\nomega = 3.0\n[run]\nt_end = 20.0";
    for state in ["k1", "k2"] {
        let (a, _) = x1(dir.path(), "table", &psss(state, table), &[]);
        let (b, _) = x1(dir.path(), "harmonic", &psss(state, harmonic), &[]);
        let peak = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let d = max_diff(&a, &b);
        let bound = (3.0f64 * 1e-3).powi(2) / 12.0 * peak;
        println!("psss {state}: table − harmonic {d:.3e}, peak {peak:.3e}, bound {bound:.3e}");
        assert!(peak > 5e-4, "{state}");
        assert!(d <= 1.05 * bound, "{state}: {d} vs {bound}");
    }
}
