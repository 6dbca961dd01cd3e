use super::*;
use fours::Plugins;
use fours::Summary;
use fours::{SceneError, Setup};
use std::path::{Path, PathBuf};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn plugins() -> Plugins {
    Plugins::builtin().with_law(DeadbandPlugin)
}

fn load(rel: &str, set: &[&str], plugins: &Plugins) -> Result<Setup, SceneError> {
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    fours::load(&repo(rel), &set, plugins)
}

/// Runs a scene into a CSV in `dir`: the summary and the CSV's rows.
fn run(rel: &str, set: &[&str], dir: &Path, name: &str) -> (Summary, Vec<[f64; 8]>) {
    let loaded = load(rel, set, &plugins()).expect("scene loads");
    fours::run_csv(&loaded, &dir.join(format!("{name}.csv"))).expect("runs")
}

fn obs(v1: f64) -> Observation {
    Observation {
        v1,
        ..Default::default()
    }
}

#[test]
fn inside_the_band_the_state_holds() {
    let mut law = Deadband::new(0.0068);
    let states: Vec<SwitchState> = [0.003, 0.01, 0.005, -0.005, -0.0069, 0.0, 0.0068, -0.0068]
        .iter()
        .map(|&v| law.decide(&obs(v)).state)
        .collect();
    use SwitchState::{K1, K2};
    // First sample in the band: Eq. 2.38's sign; then hold until |v| leaves the band.
    assert_eq!(states, [K1, K1, K1, K1, K2, K2, K1, K1]);
}

/// w = 0 decides as Eq. 2.38 at every sample, so both engines give the built-in velocity
/// law's run to the last digit of the CSV.
#[test]
fn zero_width_is_the_velocity_law_on_both_engines() {
    let dir = tempfile::tempdir().unwrap();
    for (rel, t_end) in [
        ("scenes/thesis/table-5.1-velocity-law.toml", "run.t_end=20"),
        ("scenes/rig/fig-4.20-harmonic.toml", "run.t_end=20"),
    ] {
        let (a, velocity) = run(rel, &[t_end], dir.path(), "velocity");
        let (b, deadband) = run(
            rel,
            &[t_end, "law.kind=\"deadband\"", "law.width=0"],
            dir.path(),
            "deadband",
        );
        assert!(velocity.len() > 100, "{rel}: a run's worth of rows");
        assert!(velocity == deadband, "{rel}: the CSVs differ");
        assert_eq!(a.metrics.get("switches"), b.metrics.get("switches"));
    }
}

#[test]
fn a_scene_names_the_law_only_where_it_is_registered() {
    let rel = "plugins/deadband-law/scenes/fig-4.18-step-deadband.toml";
    let e = load(rel, &[], &Plugins::builtin()).unwrap_err().to_string();
    assert!(
        e.contains("law.kind") && e.contains("unknown law `deadband`") && e.contains("velocity"),
        "{e}"
    );
    assert!(load(rel, &[], &plugins()).is_ok());
    for (set, want) in [
        (
            "law.width=-1",
            "law.width: -1 is out of range: allowed a finite number >= 0",
        ),
        (
            "law.lambda=1",
            "law.lambda: is not a key of law deadband (its keys: width)",
        ),
    ] {
        let e = load(rel, &[set], &plugins()).unwrap_err().to_string();
        assert!(e.contains(want), "{set}: {e}");
    }
    let e = load(
        "scenes/rig/fig-4.18-step.toml",
        &["law.kind=\"deadband\""],
        &plugins(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("law.width: is required for law deadband"), "{e}");
}

#[test]
#[should_panic(expected = "a law named `velocity` is already registered")]
fn a_name_means_one_law() {
    struct Twin;
    impl LawPlugin for Twin {
        fn name(&self) -> &'static str {
            "velocity"
        }
        fn summary(&self) -> &'static str {
            ""
        }
        fn build(&self, _: &Keys, _: &LawContext) -> Result<Box<dyn SwitchingLaw>, KeyError> {
            unreachable!()
        }
    }
    let _ = Plugins::builtin().with_law(Twin);
}

/// A band just above one plate-encoder count per sample (2π/16384 rad per T_s = 6.79e-3
/// rad/s; w = 6.8e-3 holds the state on readings of 0 and ±1 count) on the Fig. 4.18 step: the clutches switch less than under the velocity law (measured over 120 s:
/// 358 against 828 switches), and θ1 still never falls more than 2 % below its first peak
/// (the Fig. 4.18 criterion of issue 3).
#[test]
fn one_encoder_count_of_deadband_switches_less_on_the_fig_4_18_step() {
    let dir = tempfile::tempdir().unwrap();
    let rel = "plugins/deadband-law/scenes/fig-4.18-step-deadband.toml";
    let (velocity, _) = run(rel, &["law.width=0"], dir.path(), "w0");
    let (deadband, rows) = run(rel, &[], dir.path(), "deadband");
    let switches = |s: &Summary| s.metrics.get("switches").unwrap();
    eprintln!(
        "switches over 120 s: velocity law {}, deadband {}",
        switches(&velocity),
        switches(&deadband)
    );
    assert!(switches(&deadband) < switches(&velocity));
    let rows: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[1])).collect();
    let first = rows
        .windows(3)
        .find(|w| w[1].1 >= w[0].1 && w[1].1 > w[2].1)
        .map(|w| w[1])
        .unwrap();
    let lowest = rows
        .iter()
        .filter(|r| r.0 > first.0)
        .map(|r| r.1)
        .fold(f64::INFINITY, f64::min);
    eprintln!(
        "first peak {:.4} rad at {:.3} s, lowest after it {lowest:.4} rad",
        first.1, first.0
    );
    // T_d/2 of subsystem 1 is 2.822 s (Table 4.2); one sampling period of slack.
    assert!(first.0 < 2.822 + 0.06, "first peak at {} s", first.0);
    assert!(lowest >= 0.98 * first.1);
}
