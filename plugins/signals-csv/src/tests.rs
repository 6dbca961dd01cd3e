use super::*;
use fours::Plugins;
use fours::RunOptions;
use std::path::Path;

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

/// The column of `header` in a CSV's text, parsed.
fn column(text: &str, header: &str) -> Vec<f64> {
    let mut lines = text.lines();
    let i = lines
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == header)
        .unwrap_or_else(|| panic!("no column {header}"));
    lines
        .map(|l| l.split(',').nth(i).unwrap().parse().unwrap())
        .collect()
}

/// On both engines the signals CSV has a row per recorded frame, a column per signal, and its
/// x1 and v1 equal the `--csv` output's, which is written from the same rows: to the bit.
#[test]
fn every_signal_of_a_run_in_one_csv_on_both_engines() {
    let dir = tempfile::tempdir().unwrap();
    let plugins = Plugins::builtin().with_recorder(SignalsCsv);
    for (rel, unit, rig_signal) in [
        ("scenes/thesis/table-5.1-velocity-law.toml", "rad", None),
        (
            "scenes/rig/fig-4.20-harmonic.toml",
            "rad",
            Some("torque/M_d [N·m]"),
        ),
    ] {
        let loaded = fours::load(&repo(rel), &["run.t_end=20".into()], &plugins).unwrap();
        let csv = dir.path().join(format!("{}.csv", loaded.name()));
        let opts = RunOptions {
            csv: Some(csv.clone()),
            record_dir: Some(dir.path().into()),
            recorders: plugins.recorders.clone(),
            ..Default::default()
        };
        let summary = fours::run(&loaded, &opts).unwrap();
        let written: Vec<String> = summary
            .recordings
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        let name = loaded.name();
        assert_eq!(
            written,
            [
                format!("{name}.rrd"),
                format!("{name}.mcap"),
                format!("{name}.signals.csv")
            ]
        );
        let signals = std::fs::read_to_string(dir.path().join(&written[2])).unwrap();
        let plain = std::fs::read_to_string(&csv).unwrap();
        assert_eq!(
            column(&signals, "t [s]"),
            column(&plain, "t"),
            "{rel}: the same rows"
        );
        assert_eq!(
            column(&signals, &format!("displacement/x1 [{unit}]")),
            column(&plain, "x1")
        );
        assert_eq!(
            column(&signals, &format!("velocity/v1 [{unit}/s]")),
            column(&plain, "v1")
        );
        let columns = signals.lines().next().unwrap().split(',').count();
        assert!(columns > 20, "{rel}: {columns} columns");
        if let Some(s) = rig_signal {
            assert!(!column(&signals, s).is_empty(), "{rel}: {s}");
        }
    }
}

#[test]
#[should_panic(expected = "a recorder named `mcap` is already registered")]
fn a_name_means_one_recording() {
    struct Twin;
    impl RecorderPlugin for Twin {
        fn name(&self) -> &'static str {
            "mcap"
        }
        fn create(&self, _: &Target) -> Result<Box<dyn Recorder>, RecordError> {
            unreachable!()
        }
    }
    let _ = Plugins::builtin().with_recorder(Twin);
}
