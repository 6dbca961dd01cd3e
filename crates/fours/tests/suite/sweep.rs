//! `fours sweep` and `fours merge`: determinism across threads and shards, bad `--vary`,
//! the tables (CSV, Parquet) and figures, and the chapter 6 spectrum through the sweep.

use super::common::fours;
use fours_model::analysis::shock::{ShockCriteria, RESIDUAL_PERIOD};
use fours_model::{simulate, BaseMotion, Disturbance, ExactEngine, Pid, Plant, State};
use std::path::{Path, PathBuf};
use std::process::Output;

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

const SIS: &str = "scenes/thesis/fig-6.6-4s-sis-gamma-0.5.toml";
const PDS1: &str = "scenes/thesis/fig-6.6-pds-d1.toml";

/// A 4 × 3 grid over two keys of the 4S-SIS: the scene and the sweep's options.
pub(super) const GRID: [&str; 7] = [
    SIS,
    "--vary",
    "base.eta_d=0.5:4:4:log",
    "--vary",
    "initial.gamma=-0.5:0:3",
    "--metric",
    "x_s_max,x_r_max,switches",
];

/// [`GRID`] into `dir` as `name`.
pub(super) fn grid(dir: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let d = dir.to_str().unwrap();
    let mut args = vec!["sweep"];
    args.extend(GRID);
    args.extend(["--out", d, "--name", name]);
    args.extend_from_slice(extra);
    ok(&fours(&args));
    dir.join(format!("{name}.csv"))
}

#[test]
fn the_table_does_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let one = grid(dir.path(), "one", &["--jobs", "1", "--no-plot"]);
    let two = grid(dir.path(), "two", &["--jobs", "2", "--no-plot"]);
    let a = std::fs::read(&one).unwrap();
    assert_eq!(a, std::fs::read(&two).unwrap());
    let text = String::from_utf8(a).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "run,base.eta_d,initial.gamma,x_s_max,x_r_max,switches,status"
    );
    assert_eq!(lines.len(), 1 + 12);
    // The last key varies fastest; ends of a range are exact.
    assert!(lines[1].starts_with("0,0.5,-0.5,"), "{}", lines[1]);
    assert!(lines[3].starts_with("2,0.5,0,"), "{}", lines[3]);
    assert!(lines[12].starts_with("11,4,0,"), "{}", lines[12]);
    assert!(lines[1..].iter().all(|l| l.ends_with(",ok")));
}

#[test]
fn merged_shards_equal_the_whole_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let whole = grid(dir.path(), "g", &["--no-plot"]);
    let mut shards = vec![];
    for i in 0..3 {
        let s = format!("{i}/3");
        grid(dir.path(), "g", &["--shard", &s]);
        shards.push(dir.path().join(format!("g.shard-{i}-of-3.csv")));
    }
    let merged = dir.path().join("merged.csv");
    // In any order.
    ok(&fours(&[
        "merge",
        shards[2].to_str().unwrap(),
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        "--table",
        merged.to_str().unwrap(),
        "--no-plot",
    ]));
    assert_eq!(
        std::fs::read(&whole).unwrap(),
        std::fs::read(&merged).unwrap()
    );
    // A missing shard is named.
    let o = fours(&[
        "merge",
        shards[0].to_str().unwrap(),
        shards[2].to_str().unwrap(),
        "--table",
        dir.path().join("bad.csv").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("shard 1 is missing"), "{e}");
}

#[test]
fn bad_vary_names_the_key_and_the_rule() {
    for (vary, expect) in [
        (
            "plant.nope=1:2:3",
            &["plant.nope", "unknown field `nope`"][..],
        ),
        (
            "base.eta_d=4:1:3",
            &["base.eta_d", "start 4 is after stop 1 (start <= stop)"],
        ),
        ("base.eta_d=1:4:0", &["base.eta_d", "count 0 is below 1"]),
        (
            "base.eta_d=0:4:3:log",
            &["base.eta_d", "a log range needs start and stop of one sign"],
        ),
        (
            "base.eta_d=-2:4:3:log",
            &["base.eta_d", "a log range needs start and stop of one sign"],
        ),
        // In range for the parser, out of range for the scene: its validation names it.
        (
            "base.eta_d=-1:4:3",
            &["base.eta_d", "allowed a finite number > 0"],
        ),
    ] {
        let o = fours(&["sweep", SIS, "--vary", vary, "--no-plot"]);
        assert_eq!(o.status.code(), Some(2), "{vary}");
        let e = String::from_utf8_lossy(&o.stderr);
        for x in expect {
            assert!(e.contains(x), "{vary}: {e}");
        }
    }
    let o = fours(&[
        "sweep",
        SIS,
        "--vary",
        "base.eta_d=1:2:2",
        "--metric",
        "nope",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("x_s_max"));
}

/// x_S,max/x̂0 and x_R,max/x̂0 of the 4S-SIS of Table 6.2 at η_d with γ, straight from the
/// model crate (the sweep's independent check).
fn direct(eta_d: f64, gamma: f64) -> (f64, f64) {
    let (tau, t0) = (1.0, eta_d);
    let w0 = std::f64::consts::TAU / t0;
    let ts = std::f64::consts::TAU / (1000.0 * w0);
    let mut c = ShockCriteria::new(1.0, tau, t0, RESIDUAL_PERIOD);
    let mut e = ExactEngine::with_base(
        Plant::ideal(1.0, w0 * w0),
        Disturbance::none(),
        Some(BaseMotion::versine(1.0, tau)),
        ts,
        State {
            x1: 0.0,
            v1: 0.0,
            x2: gamma,
        },
        false,
    )
    .unwrap();
    let mut law = Pid::new(1.0, 0.05, 1.0, 0.0, ts);
    let n = (c.end() / ts).ceil() as u64 + 1;
    simulate(&mut e, &mut law, n, |s, _| {
        c.push(s.t, s.state.x1);
        true
    })
    .unwrap();
    (c.shock_ratio(), c.residual_ratio())
}

fn rows(csv: &Path) -> Vec<csv::StringRecord> {
    csv::Reader::from_path(csv)
        .unwrap()
        .records()
        .map(|r| r.unwrap())
        .collect()
}

#[test]
fn the_fig_6_6_spectrum_through_the_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let out = ok(&fours(&[
        "sweep",
        SIS,
        PDS1,
        "--vary",
        "base.eta_d=0.05:20:100:log",
        "--metric",
        "x_s_max",
        "--out",
        d,
        "--name",
        "spectrum",
        "--parquet",
    ]));
    let table = dir.path().join("spectrum.csv");
    let rows = rows(&table);
    assert_eq!(rows.len(), 200);
    let (sis, pds): (Vec<_>, Vec<_>) = rows
        .iter()
        .partition(|r| &r[1] == "fig-6.6-4s-sis-gamma-0.5");
    // Sec. 6.3.3: the pre-stored 4S isolates over the whole spectrum ...
    let worst = sis
        .iter()
        .map(|r| r[3].parse::<f64>().unwrap())
        .fold(0.0, f64::max);
    assert!(worst < 1.0, "{worst}");
    // ... the critically damped PDS amplifies somewhere below η_d = 1.
    assert!(pds
        .iter()
        .any(|r| r[2].parse::<f64>().unwrap() < 1.0 && r[3].parse::<f64>().unwrap() > 1.0));
    // Rows agree with the model crate run directly (same engine, same samples: rounding).
    for r in sis.iter().step_by(33) {
        let eta_d: f64 = r[2].parse().unwrap();
        let (xs, _) = direct(eta_d, -0.5);
        let got: f64 = r[3].parse().unwrap();
        assert!((got - xs).abs() < 1e-12, "η_d = {eta_d}: {got} vs {xs}");
    }
    // One line plot per metric, PNG and SVG, and the Parquet twin with the same rows.
    for f in ["spectrum-x_s_max.png", "spectrum-x_s_max.svg"] {
        assert!(out.contains(f), "{out}");
        assert!(std::fs::metadata(dir.path().join(f)).unwrap().len() > 10_000);
    }
    let file = std::fs::File::open(dir.path().join("spectrum.parquet")).unwrap();
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
        .unwrap()
        .build()
        .unwrap();
    let mut got = vec![];
    for batch in reader {
        let b = batch.unwrap();
        let x = b
            .column_by_name("x_s_max")
            .unwrap()
            .as_any()
            .downcast_ref::<arrow_array::Float64Array>()
            .unwrap()
            .clone();
        got.extend(x.values().iter().copied());
    }
    let want: Vec<f64> = rows.iter().map(|r| r[3].parse().unwrap()).collect();
    assert_eq!(got, want);
}

#[test]
fn fig_6_7_sampling_frequency_through_the_sweep() {
    // η_d = 2π, γ = −0.5 (Fig. 6.7): x_S,max lowest near η_s = 50, x_R,max falls with η_s.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    ok(&fours(&[
        "sweep",
        SIS,
        "--set",
        "base.eta_d=6.283185307179586",
        "--vary",
        "sampling.eta_s=10:1000:3:log",
        "--metric",
        "x_s_max,x_r_max",
        "--out",
        d,
        "--name",
        "es",
    ]));
    ok(&fours(&[
        "sweep",
        SIS,
        "--set",
        "base.eta_d=6.283185307179586",
        "--vary",
        "sampling.eta_s=50:50:1",
        "--metric",
        "x_s_max,x_r_max",
        "--out",
        d,
        "--name",
        "es50",
        "--no-plot",
    ]));
    let r = rows(&dir.path().join("es.csv"));
    let r50 = rows(&dir.path().join("es50.csv"));
    let v = |r: &csv::StringRecord, c: usize| r[c].parse::<f64>().unwrap();
    let (s10, s100, s1000) = (&r[0], &r[1], &r[2]);
    for (r, eta_s) in [(s10, 10.0), (s100, 100.0), (s1000, 1000.0)] {
        assert!((v(r, 1) - eta_s).abs() < 1e-9 * eta_s, "{r:?}");
    }
    let s50 = &r50[0];
    assert!(
        v(s50, 2) < v(s10, 2) && v(s50, 2) < v(s1000, 2),
        "{r:?} {r50:?}"
    );
    assert!(v(s1000, 3) < v(s100, 3) && v(s100, 3) < v(s10, 3), "{r:?}");
}

#[test]
fn two_long_keys_draw_a_heatmap_short_ones_a_family_of_lines() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    // 10 × 9: both keys too long for a family of lines, so a heatmap per metric.
    let out = ok(&fours(&[
        "sweep",
        SIS,
        "--vary",
        "base.eta_d=0.5:4:10:log",
        "--vary",
        "initial.gamma=-0.8:0:9",
        "--metric",
        "x_s_max,x_r_max",
        "--out",
        d,
        "--name",
        "map",
    ]));
    for m in ["x_s_max", "x_r_max"] {
        for ext in ["png", "svg"] {
            let f = dir.path().join(format!("map-{m}.{ext}"));
            assert!(
                std::fs::metadata(&f).unwrap().len() > 5_000,
                "{}",
                f.display()
            );
        }
    }
    assert!(out.contains("map-x_s_max.png"), "{out}");
    // 4 × 3: γ has few values, so one line per γ; the SVG names each in its legend.
    let table = grid(dir.path(), "lines", &[]);
    let svg = std::fs::read_to_string(table.with_file_name("lines-x_s_max.svg")).unwrap();
    for g in [
        "initial.gamma = -0.5",
        "initial.gamma = -0.25",
        "initial.gamma = 0",
    ] {
        assert!(svg.contains(g), "{g} missing from the legend");
    }
}

#[test]
fn a_sweep_file_is_one_command_for_a_figure() {
    // scenes/sweeps/fig-6.7-sampling-frequency.toml: η_s from 10 to 1000 at η_d = 2π, γ = −0.5.
    let dir = tempfile::tempdir().unwrap();
    let out = ok(&fours(&[
        "sweep",
        "scenes/sweeps/fig-6.7-sampling-frequency.toml",
        "--out",
        dir.path().to_str().unwrap(),
    ]));
    assert!(out.contains("of 61 "), "{out}");
    let r = rows(&dir.path().join("fig-6.7-sampling-frequency.csv"));
    assert_eq!(r.len(), 61);
    let v = |r: &csv::StringRecord, c: usize| r[c].parse::<f64>().unwrap();
    // The same run as the scene at that point: the first row is η_s = 10.
    let (xs, xr) = {
        let o = ok(&fours(&[
            "run",
            SIS,
            "--no-record",
            "--set",
            "base.eta_d=6.283185307179586",
            "--set",
            "sampling.eta_s=10",
        ]));
        let line = o
            .lines()
            .find(|l| l.starts_with("metrics"))
            .unwrap()
            .to_string();
        let get = |name: &str| -> f64 {
            let at = line.find(&format!("{name} = ")).unwrap() + name.len() + 3;
            line[at..]
                .split(',')
                .next()
                .unwrap()
                .trim()
                .parse()
                .unwrap()
        };
        (get("x_s_max"), get("x_r_max"))
    };
    // The summary prints 7 significant digits.
    assert!(
        (v(&r[0], 2) - xs).abs() < 1e-6 * xs,
        "{} vs {xs}",
        v(&r[0], 2)
    );
    assert!(
        (v(&r[0], 3) - xr).abs() < 1e-6 * xr,
        "{} vs {xr}",
        v(&r[0], 3)
    );
    // A sweep file that names a missing scene is an input error naming the file and the key.
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "description = \"x\"\n[sweep]\nscenes = [\"nope.toml\"]\nvary = [\"base.eta_d=1:2:2\"]\n",
    )
    .unwrap();
    let o = fours(&["sweep", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("bad.toml") && e.contains("sweep.scenes") && e.contains("nope.toml"),
        "{e}"
    );
}

#[test]
fn the_rig_design_map_runs_on_the_multibody_rig() {
    // The rig-design-map sweep at 10 s on a 2 × 3 grid: the command-to-lock delay grows with
    // the air gap at both inertia ratios, as the coil model predicts (a longer stroke at a
    // weaker start force; tests/rig/clutch.rs measures 18–20 ms at 0.6–1.0 mm).
    let dir = tempfile::tempdir().unwrap();
    ok(&fours(&[
        "sweep",
        "scenes/rig/fig-4.20-harmonic.toml",
        "--set",
        "plant.m2=0",
        "--set",
        "run.t_end=10",
        "--vary",
        "rig.inertia_ratio=2:50:2:log",
        "--vary",
        "rig.air_gap=0.2e-3:1.5e-3:3",
        "--metric",
        "lock_delay,slips,stored_energy,x1_rms",
        "--out",
        dir.path().to_str().unwrap(),
        "--name",
        "map",
        "--no-plot",
    ]));
    let r = rows(&dir.path().join("map.csv"));
    assert_eq!(r.len(), 6);
    let v = |r: &csv::StringRecord, c: usize| r[c].parse::<f64>().unwrap();
    for ratio in r.chunks(3) {
        let d: Vec<f64> = ratio.iter().map(|x| v(x, 3)).collect();
        assert!(d[0] < d[1] && d[1] < d[2], "{d:?}");
        assert!(d.iter().all(|&x| (0.005..0.05).contains(&x)), "{d:?}");
    }
    // J2 = J1 / ratio reached the rig: the runs differ between the two ratios.
    assert_ne!(r[0][6], r[3][6]);
}

#[test]
fn ctrl_c_marks_the_runs_it_stopped() {
    // Two runs of 10⁶ s (about 3 s each) on one thread, interrupted during the first: its
    // row and the next say where they stopped instead of passing off partial metrics as ok.
    let dir = tempfile::tempdir().unwrap();
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_fours"))
        .args([
            "sweep",
            "scenes/thesis/fig-3.7-extended.toml",
            "--vary",
            "plant.k1=1:2:2",
            "--metric",
            "x1_rms",
            "--jobs",
            "1",
            "--no-plot",
            "--out",
            dir.path().to_str().unwrap(),
        ])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1000));
    super::common::ctrl_c(&child);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "exit 130 for an interrupt");
    // The run under way says where it stopped; the run that never started is no row
    // (issue 15: it was written as `interrupted: at t = 0`).
    let table = rows(&dir.path().join("fig-3.7-extended.csv"));
    assert_eq!(table.len(), 1, "{table:?}");
    assert!(
        table[0][3].starts_with("interrupted: at t = "),
        "{:?}",
        table[0]
    );
    assert!(
        !table[0][3].starts_with("interrupted: at t = 0.000000 s"),
        "{:?}",
        table[0]
    );
}

/// The variants of the variant tests: two of the 4S-SIS's k2 and its damping.
const VARIANTS: [&str; 4] = [
    "--variant",
    "stiff: plant.k2=3",
    "--variant",
    "soft: plant.k2=0.5; plant.damping_ratio1=0.02",
];

/// Issue 17: variants are the outermost dimension, beside the baseline: each variant row
/// equals the sweep without variants run with the variant's overrides as `--set` (the same
/// bits), and `fours run` at that point to its printed digits; `_diff` and `_ratio` are the
/// differences and ratios to the baseline's row at the same point, exactly.
#[test]
fn variant_rows_are_runs_with_the_variants_overrides() {
    let dir = tempfile::tempdir().unwrap();
    let table = grid(dir.path(), "v", &[&VARIANTS[..], &["--no-plot"]].concat());
    let rows = rows(&table);
    assert_eq!(rows.len(), 3 * 12);
    let header: Vec<String> = csv::Reader::from_path(&table)
        .unwrap()
        .headers()
        .unwrap()
        .iter()
        .map(str::to_string)
        .collect();
    assert_eq!(
        header.join(","),
        "run,variant,base.eta_d,initial.gamma,x_s_max,x_s_max_diff,x_s_max_ratio,x_r_max,x_r_max_diff,x_r_max_ratio,switches,switches_diff,switches_ratio,status"
    );
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let num = |r: &csv::StringRecord, name: &str| r[col(name)].parse::<f64>().unwrap();
    for (v, (name, set)) in [
        ("baseline", vec![]),
        ("stiff", vec!["plant.k2=3"]),
        ("soft", vec!["plant.k2=0.5", "plant.damping_ratio1=0.02"]),
    ]
    .into_iter()
    .enumerate()
    {
        let mut extra: Vec<&str> = vec!["--no-plot"];
        for s in &set {
            extra.extend(["--set", s]);
        }
        let alone = rows_of(&grid(dir.path(), &format!("alone-{name}"), &extra));
        for (p, want) in alone.iter().enumerate() {
            let got = &rows[v * 12 + p];
            assert_eq!(&got[1], name);
            for m in ["x_s_max", "x_r_max", "switches"] {
                let (g, w) = (num(got, m), want[m].parse::<f64>().unwrap());
                assert_eq!(g.to_bits(), w.to_bits(), "{name} row {p} {m}");
                let b = num(&rows[p], m);
                assert_eq!(num(got, &format!("{m}_diff")), g - b, "{name} {p} {m}_diff");
                let ratio = num(got, &format!("{m}_ratio"));
                assert!(
                    ratio == g / b || (ratio.is_nan() && (g / b).is_nan()),
                    "{name} {p} {m}_ratio"
                );
            }
        }
    }
    // A run of the stiff variant at row 5's point prints the same metrics.
    let r = &rows[12 + 5];
    let o = fours(&[
        "run",
        SIS,
        "--set",
        "plant.k2=3",
        "--set",
        &format!("base.eta_d={}", &r[2]),
        "--set",
        &format!("initial.gamma={}", &r[3]),
    ]);
    let out = ok(&o);
    let printed = |m: &str| -> f64 {
        let after = out.split(&format!("{m} = ")).nth(1).unwrap();
        after.split([',', '\n']).next().unwrap().parse().unwrap()
    };
    for m in ["x_s_max", "x_r_max"] {
        let (p, t) = (printed(m), num(r, m));
        assert!((p - t).abs() <= 1e-6 * t.abs(), "{m}: run {p}, table {t}");
    }
}

/// Rows as maps from the header, for tables of other columns.
fn rows_of(csv: &Path) -> Vec<std::collections::BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(csv).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    r.records()
        .map(|rec| {
            h.iter()
                .cloned()
                .zip(rec.unwrap().iter().map(str::to_string))
                .collect()
        })
        .collect()
}

/// Shards of a sweep with variants (some of them holding variant rows only, which run the
/// baseline they are compared with) merge into the whole table, byte for byte; the figures
/// draw one line per variant; a sweep file's `[[sweep.variants]]` are the same variants;
/// bad variants are named.
#[test]
fn variants_shard_merge_plot_and_come_from_sweep_files() {
    let dir = tempfile::tempdir().unwrap();
    let whole = grid(dir.path(), "w", &VARIANTS);
    let mut shards = vec![];
    for i in 0..4 {
        let s = format!("{i}/4");
        grid(dir.path(), "w", &[&VARIANTS[..], &["--shard", &s]].concat());
        shards.push(dir.path().join(format!("w.shard-{i}-of-4.csv")));
    }
    let merged = dir.path().join("merged.csv");
    let mut args = vec!["merge"];
    args.extend(shards.iter().map(|s| s.to_str().unwrap()));
    args.extend(["--table", merged.to_str().unwrap(), "--no-plot"]);
    ok(&fours(&args));
    assert_eq!(
        std::fs::read(&whole).unwrap(),
        std::fs::read(&merged).unwrap()
    );
    // One line per variant: the legend names them.
    let svg = std::fs::read_to_string(dir.path().join("w-x_s_max.svg")).unwrap();
    for name in ["baseline", "stiff", "soft"] {
        assert!(svg.contains(name), "{name} in the figure's legend");
    }
    // The same sweep from a file.
    let file = dir.path().join("variants.toml");
    std::fs::write(
        &file,
        format!(
            r#"description = "the variant test's sweep"
[sweep]
scenes = ["{root}/{SIS}"]
vary = ["base.eta_d=0.5:4:4:log", "initial.gamma=-0.5:0:3"]
metrics = ["x_s_max", "x_r_max", "switches"]
[[sweep.variants]]
name = "stiff"
set = ["plant.k2=3"]
[[sweep.variants]]
name = "soft"
set = ["plant.k2=0.5", "plant.damping_ratio1=0.02"]
"#,
            root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..")
        ),
    )
    .unwrap();
    let d = dir.path().to_str().unwrap();
    ok(&fours(&[
        "sweep",
        file.to_str().unwrap(),
        "--out",
        d,
        "--name",
        "f",
        "--no-plot",
    ]));
    assert_eq!(
        std::fs::read(&whole).unwrap(),
        std::fs::read(dir.path().join("f.csv")).unwrap()
    );
    for (variant, says) in [
        (
            "baseline: plant.k2=2",
            "`baseline` is the scenes as they are",
        ),
        ("no colon", "give NAME: key=value"),
        ("a b: plant.k2=2", "letters, digits"),
        ("x: plant.k2", "`plant.k2` is not key=value"),
        ("x: plant.nope=2", "--variant x: the scene rejects it"),
        ("x: base.eta_d=2", "sets base.eta_d, which the grid varies"),
    ] {
        let o = fours(&[
            "sweep",
            SIS,
            "--vary",
            "base.eta_d=0.5:4:4",
            "--variant",
            variant,
            "--out",
            d,
        ]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{variant}: {e}");
        assert!(e.contains(says), "{variant}: {e}");
    }
}

/// Φ(x) by Simpson's rule on the normal density from 0 (an independent computation: 4000
/// panels, error below 1e-13 for |x| < 6).
fn phi(x: f64) -> f64 {
    let n = 4000;
    let h = x / n as f64;
    let f = |t: f64| (-0.5 * t * t).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let mut s = f(0.0) + f(x);
    for i in 1..n {
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i as f64 * h);
    }
    0.5 + s * h / 3.0
}

/// A tolerance sweep of the Table 2.3 scene into `dir` as `name`.
fn draws(dir: &Path, name: &str, n: u32, extra: &[&str]) -> PathBuf {
    let d = dir.to_str().unwrap();
    let samples = n.to_string();
    let mut args = vec![
        "sweep",
        "scenes/thesis/table-2.3-closed-loop.toml",
        "--samples",
        &samples,
        "--seed",
        "11",
        "--dist",
        "disturbance.amplitude=normal:1:0.1",
        "--dist",
        "plant.k2=uniform:0.8:1.2",
        "--dist",
        "plant.m1=lognormal:1:1.05",
        "--set",
        "run.t_end=20",
        "--metric",
        "x1_rms,switches",
        "--out",
        d,
        "--name",
        name,
    ];
    args.extend_from_slice(extra);
    ok(&fours(&args));
    dir.join(format!("{name}.csv"))
}

/// Issue 17: Latin-hypercube draws put one draw in each of the N strata of equal probability
/// of every key, and are the same on 1 and 2 threads and across merged shards.
#[test]
fn latin_hypercube_draws_fill_every_stratum_on_any_threads_and_shards() {
    let dir = tempfile::tempdir().unwrap();
    let n = 60;
    let one = draws(dir.path(), "one", n, &["--jobs", "1", "--no-plot"]);
    let two = draws(dir.path(), "two", n, &["--jobs", "2", "--no-plot"]);
    assert_eq!(std::fs::read(&one).unwrap(), std::fs::read(&two).unwrap());
    let table = rows_of(&one);
    assert_eq!(table.len(), n as usize);
    let strata = |key: &str, u: &dyn Fn(f64) -> f64| {
        let mut s: Vec<usize> = table
            .iter()
            .map(|r| (u(r[key].parse().unwrap()) * n as f64).floor() as usize)
            .collect();
        s.sort_unstable();
        assert_eq!(
            s,
            (0..n as usize).collect::<Vec<_>>(),
            "{key}: one draw a stratum"
        );
    };
    strata("disturbance.amplitude", &|v| phi((v - 1.0) / 0.1));
    strata("plant.k2", &|v| (v - 0.8) / 0.4);
    strata("plant.m1", &|v| phi(v.ln() / 1.05f64.ln()));
    for (i, r) in table.iter().enumerate() {
        assert_eq!(r["draw"], i.to_string());
    }
    let mut shards = vec![];
    for i in 0..3 {
        let s = format!("{i}/3");
        draws(dir.path(), "one", n, &["--shard", &s]);
        shards.push(dir.path().join(format!("one.shard-{i}-of-3.csv")));
    }
    let merged = dir.path().join("merged.csv");
    let mut args = vec!["merge"];
    args.extend(shards.iter().map(|s| s.to_str().unwrap()));
    args.extend(["--table", merged.to_str().unwrap()]);
    let out = ok(&fours(&args));
    assert!(out.contains("merged.stats.csv"), "{out}");
    assert_eq!(
        std::fs::read(&one).unwrap(),
        std::fs::read(&merged).unwrap()
    );
    assert!(
        dir.path().join("merged-x1_rms-histogram.svg").exists(),
        "{out}"
    );
}

/// Issue 17: x1_rms of the Table 2.3 scene is linear in the forcing amplitude (the 4S and its
/// velocity law are homogeneous of degree 1 from rest: checked here to 1e-13), so its
/// quantiles over amplitudes drawn from N(1, 0.1²) are c·(1 + 0.1·z_p). With one draw per
/// stratum, the p-quantile of 200 draws lies within 2/200 of p in probability; the mean and
/// the standard deviation within three of their Monte Carlo standard errors. With a variant,
/// the shares of draws below and above the baseline are those of the table's differences.
#[test]
fn tolerance_quantiles_match_the_analytic_ones() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    ok(&fours(&[
        "sweep",
        "scenes/thesis/table-2.3-closed-loop.toml",
        "--vary",
        "disturbance.amplitude=0.5:1.5:3",
        "--set",
        "run.t_end=20",
        "--metric",
        "x1_rms",
        "--out",
        d,
        "--name",
        "line",
        "--no-plot",
    ]));
    let line = rows_of(&dir.path().join("line.csv"));
    let c = line[1]["x1_rms"].parse::<f64>().unwrap();
    for r in &line {
        let a: f64 = r["disturbance.amplitude"].parse().unwrap();
        let x: f64 = r["x1_rms"].parse().unwrap();
        assert!((x / (a * c) - 1.0).abs() < 1e-13, "linear: {a} {x}");
    }
    let n = 200;
    let table = {
        let d = dir.path().to_str().unwrap();
        let samples = n.to_string();
        ok(&fours(&[
            "sweep",
            "scenes/thesis/table-2.3-closed-loop.toml",
            "--samples",
            &samples,
            "--dist",
            "disturbance.amplitude=normal:1:0.1",
            "--variant",
            "stiff: plant.k2=1.3",
            "--set",
            "run.t_end=20",
            "--metric",
            "x1_rms",
            "--out",
            d,
            "--name",
            "tol",
        ]));
        dir.path().join("tol.csv")
    };
    let stats = rows_of(&dir.path().join("tol.stats.csv"));
    let base = &stats[0];
    assert_eq!(
        (base["variant"].as_str(), base["metric"].as_str()),
        ("baseline", "x1_rms")
    );
    assert_eq!(base["n"], n.to_string());
    let num =
        |r: &std::collections::BTreeMap<String, String>, k: &str| -> f64 { r[k].parse().unwrap() };
    for (col, p) in [("q05", 0.05), ("q50", 0.5), ("q95", 0.95)] {
        let a = num(base, col) / c;
        let at = phi((a - 1.0) / 0.1);
        assert!(
            (at - p).abs() <= 2.0 / n as f64,
            "{col}: amplitude {a} at {at}, not {p}"
        );
    }
    let se = 0.1 / (n as f64).sqrt();
    assert!(
        (num(base, "mean") / c - 1.0).abs() <= 3.0 * se,
        "mean {}",
        num(base, "mean")
    );
    let sd = num(base, "sd") / c;
    assert!(
        (sd - 0.1).abs() <= 3.0 * 0.1 / (2.0 * n as f64).sqrt(),
        "sd {sd}"
    );
    // The variant's shares, from its rows' differences to the baseline.
    let rows = rows_of(&table);
    let diffs: Vec<f64> = rows
        .iter()
        .filter(|r| r["variant"] == "stiff")
        .map(|r| r["x1_rms_diff"].parse().unwrap())
        .collect();
    assert_eq!(diffs.len(), n);
    let stiff = &stats[1];
    let below = diffs.iter().filter(|d| **d < 0.0).count() as f64 / n as f64;
    let above = diffs.iter().filter(|d| **d > 0.0).count() as f64 / n as f64;
    assert_eq!(num(stiff, "share_below"), below);
    assert_eq!(num(stiff, "share_above"), above);
    assert!(
        base["share_below"] == "NaN",
        "the baseline is not compared with itself"
    );
}

/// Fig. 2.6 in one command: k_eq/k from the FFT of each open-loop run lies on Eq. 2.34,
/// 2 D² − 2 D + 1, within 3 % for D = 0 … 1 in steps of 0.05 (measured: within 0.07 %).
#[test]
fn fig_2_6_equivalent_stiffness_through_the_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    ok(&fours(&[
        "sweep",
        "scenes/sweeps/fig-2.6-equivalent-stiffness.toml",
        "--out",
        d,
        "--no-plot",
    ]));
    let rows = rows_of(&dir.path().join("fig-2.6-equivalent-stiffness.csv"));
    assert_eq!(rows.len(), 21);
    let mut worst: f64 = 0.0;
    for r in &rows {
        let dk: f64 = r["law.d_k1"].parse().unwrap();
        let k: f64 = r["k_eq"].parse().unwrap();
        let eq = 2.0 * dk * dk - 2.0 * dk + 1.0;
        worst = worst.max((k - eq).abs() / eq);
        assert!(
            (k - eq).abs() < 0.03 * eq,
            "D = {dk}: k_eq/k = {k}, Eq. 2.34 {eq}"
        );
    }
    eprintln!("Fig. 2.6: worst relative error {:.3} %", 100.0 * worst);
}

/// Fig. 3.1 in one command: over x2(0) from −1000 to −1 m, left of the harvest limit
/// x2(0) = −32.1524 m (Eq. 3.34) the 4S switches at every sample and |u2| ends below where
/// it started (nothing harvested); right of it the switching fraction stays below 1 and |u2|
/// grows. At 1 % either side of the limit the same holds.
#[test]
fn fig_3_1_harvest_limit_through_the_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let limit = -32.1524;
    let check = |rows: &[std::collections::BTreeMap<String, String>]| {
        for r in rows {
            let x20: f64 = r["initial.x2"].parse().unwrap();
            let f: f64 = r["switch_fraction"].parse().unwrap();
            let u2: f64 = r["u2_end"].parse().unwrap();
            if x20 < limit {
                assert_eq!(f, 1.0, "x2(0) = {x20}: a switch at every sample");
                assert!(u2.abs() < x20.abs(), "x2(0) = {x20}: |u2| {u2} grew");
            } else {
                assert!(f < 1.0, "x2(0) = {x20}: switching fraction {f}");
                assert!(
                    u2.abs() > x20.abs(),
                    "x2(0) = {x20}: |u2| {u2} did not grow"
                );
            }
        }
    };
    ok(&fours(&[
        "sweep",
        "scenes/sweeps/fig-3.1-pre-storage.toml",
        "--out",
        d,
        "--no-plot",
    ]));
    let rows = rows_of(&dir.path().join("fig-3.1-pre-storage.csv"));
    assert_eq!(rows.len(), 31);
    check(&rows);
    let near = format!("initial.x2={}:{}:2", 1.01 * limit, 0.99 * limit);
    ok(&fours(&[
        "sweep",
        "scenes/thesis/table-2.3-closed-loop.toml",
        "--set",
        "run.t_end=1000",
        "--vary",
        &near,
        "--metric",
        "switch_fraction,u2_end",
        "--out",
        d,
        "--name",
        "near",
        "--no-plot",
    ]));
    check(&rows_of(&dir.path().join("near.csv")));
}
