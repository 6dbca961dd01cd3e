use super::*;
use fours::Plugins;
use fours::Summary;
use std::path::{Path, PathBuf};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn plugins() -> Plugins {
    Plugins::builtin().with_engine(HardeningPlugin)
}

/// Runs a scene file with the plugin: the summary and the CSV rows (t, x1).
fn run(path: &Path, set: &[&str], dir: &Path) -> (Summary, Vec<(f64, f64)>) {
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    let loaded = fours::load(path, &set, &plugins()).unwrap();
    let csv = dir.join(format!("{}.csv", loaded.name()));
    let (summary, rows) = fours::run_csv(&loaded, &csv).unwrap();
    (summary, rows.iter().map(|r| (r[0], r[1])).collect())
}

/// β = 0 is the linear 4S: on Table 2.3's closed loop (velocity law, F = sin 10t, η_s = 1000,
/// 20 s) the engine takes the exact engine's decisions and its x1 agrees to 1e-9 of the peak.
/// RK4 at 16 steps a period has h = T_s/16 = 3.9e-4 s, so its error over 20 s is of order
/// 20 s × Ω⁵ h⁴ / 120 ≈ 6e-11 m for the Ω = 10 rad/s forcing (measured below).
#[test]
fn linear_springs_are_the_exact_engines_run() {
    let dir = tempfile::tempdir().unwrap();
    let scene = repo("scenes/thesis/table-2.3-closed-loop.toml");
    let (exact, a) = run(&scene, &["run.t_end=20"], dir.path());
    let (rk4, b) = run(
        &scene,
        &["run.t_end=20", "engine.kind=\"hardening_springs\""],
        dir.path(),
    );
    assert_eq!(a.len(), b.len());
    let peak = a.iter().map(|r| r.1.abs()).fold(0.0, f64::max);
    let worst = a
        .iter()
        .zip(&b)
        .map(|(p, q)| (p.1 - q.1).abs())
        .fold(0.0, f64::max);
    eprintln!("max |Δx1| = {worst:.3e} m of a peak {peak:.4} m");
    assert!(worst < 1e-9 * peak, "{worst}");
    assert_eq!(exact.metrics.get("switches"), rk4.metrics.get("switches"));
}

/// The free oscillation in S = [1, 0] from x1 = A = 1 m with β1 = 1 /m²: its period is the
/// Duffing oscillator's, T = 4 √(m1/k1) ∫_0^{π/2} dφ / √(1 + (β A²/2)(1 + sin² φ)) (from the
/// energy integral with x = A sin φ), here by Simpson's rule on 2000 intervals. The run's period
/// from its upward zero crossings (linear between samples, where ẍ1 ≈ 0) over 20 periods agrees
/// within 1e-6.
#[test]
fn free_oscillation_has_the_duffing_period() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("duffing.toml");
    std::fs::write(
        &scene,
        r#"description = "free oscillation on a hardening spring"
[plant]
kind = "ideal"
m1 = 1.0
k1 = 1.0
[initial]
x1 = 1.0
[sampling]
eta_s = 1000
[law]
kind = "fixed"
state = "k1"
[engine]
kind = "hardening_springs"
beta1 = 1.0
[run]
t_end = 110.0
[record]
rate = 0
"#,
    )
    .unwrap();
    let (summary, rows) = run(&scene, &[], dir.path());
    let crossings: Vec<f64> = rows
        .windows(2)
        .filter(|w| w[0].1 < 0.0 && w[1].1 >= 0.0)
        .map(|w| w[0].0 + (w[1].0 - w[0].0) * (-w[0].1) / (w[1].1 - w[0].1))
        .collect();
    let periods = crossings.len() - 1;
    let measured = (crossings[periods] - crossings[0]) / periods as f64;
    let (beta, a, n) = (1.0, 1.0, 2000);
    let f = |phi: f64| 1.0 / (1.0 + 0.5 * beta * a * a * (1.0 + phi.sin().powi(2))).sqrt();
    let h = std::f64::consts::FRAC_PI_2 / n as f64;
    let simpson: f64 = (0..=n)
        .map(|i| {
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            w * f(i as f64 * h)
        })
        .sum::<f64>()
        * h
        / 3.0;
    let expected = 4.0 * simpson;
    eprintln!(
        "period over {periods} periods: {measured:.9} s, Duffing {expected:.9} s ({:+.2e}); linear 2π = {:.6} s",
        measured / expected - 1.0,
        std::f64::consts::TAU
    );
    assert!(periods >= 19);
    assert!((measured / expected - 1.0).abs() < 1e-6);
    // Nothing forces or dissipates it: the energy stays V(A) = 0.75 J.
    let e = summary.last.kinetic + summary.last.spring1;
    assert!((e - 0.75).abs() < 1e-9, "{e}");
}

/// The books close: the disturbance's work goes into kinetic and spring energy and the snaps
/// into series. Table 2.3's forcing with β = 1 /m² under the velocity law, then the series
/// state from a stretched spring 1 (the connection point snaps once).
#[test]
fn energy_books_close_with_hardening_springs() {
    let dir = tempfile::tempdir().unwrap();
    let scene = repo("plugins/hardening-springs/scenes/table-2.3-hardening.toml");
    for (set, snaps) in [
        (&["run.t_end=50"][..], false),
        (
            &[
                "run.t_end=50",
                "law.kind=\"fixed\"",
                "law.state=\"series\"",
                "initial.x1=0.5",
            ][..],
            true,
        ),
    ] {
        let (s, _) = run(&scene, set, dir.path());
        let l = &s.last;
        let initial = if snaps {
            Spring { k: 1.0, beta: 1.0 }.energy(0.5)
        } else {
            0.0
        };
        let residual = initial + l.books.work_disturbance
            - (l.kinetic + l.spring1 + l.spring2 + l.books.clutch);
        eprintln!(
            "{set:?}: work {:.6e} J, clutch {:.6e} J, residual {residual:.3e} J",
            l.books.work_disturbance, l.books.clutch
        );
        assert!(residual.abs() < 1e-9 * l.books.work_disturbance.abs().max(1.0));
        assert_eq!(l.books.clutch > 0.0, snaps);
    }
}

#[test]
fn the_engine_says_what_it_cannot_model() {
    let scene = repo("plugins/hardening-springs/scenes/table-2.3-hardening.toml");
    let load = |set: &[&str], p: &Plugins| {
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        fours::load(&scene, &set, p).map_err(|e| e.to_string())
    };
    let e = load(&[], &Plugins::builtin()).unwrap_err();
    assert!(
        e.contains("engine.kind: unknown engine `hardening_springs`"),
        "{e}"
    );
    let e = load(&["engine.beta1=-1"], &plugins()).unwrap_err();
    assert!(
        e.contains("engine.beta1: -1 is out of range: allowed a finite number >= 0"),
        "{e}"
    );
    let e = load(&["engine.substeps=2.5"], &plugins()).unwrap_err();
    assert!(e.contains("engine.substeps"), "{e}");
    // A plant it does not model is refused when the scene loads (`fours check`), naming the
    // plant's key and its line.
    let e = load(&["plant.m2=0.1"], &plugins()).unwrap_err();
    assert!(
        e.contains("plant.m2: 0.1: engine hardening_springs models the ideal 4S"),
        "{e}"
    );
}
