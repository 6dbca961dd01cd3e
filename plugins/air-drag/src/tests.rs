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
    Plugins::builtin().with_element(AirDragPlugin)
}

fn load(rel: &str, set: &[&str], plugins: &Plugins) -> Result<fours::Setup, String> {
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    fours::load(&repo(rel), &set, plugins).map_err(|e| e.to_string())
}

/// Runs a rig scene with the plugin; the summary and the CSV rows (t, x1).
fn run(rel: &str, set: &[&str]) -> (Summary, Vec<(f64, f64)>) {
    let dir = tempfile::tempdir().unwrap();
    let loaded = load(rel, set, &plugins()).unwrap();
    let (summary, rows) = fours::run_csv(&loaded, &dir.path().join("run.csv")).unwrap();
    (summary, rows.iter().map(|r| (r[0], r[1])).collect())
}

/// The positive peaks of x1 over rows (t, x1).
fn peaks(rows: &[(f64, f64)]) -> Vec<f64> {
    rows.windows(3)
        .filter(|w| w[1].1 > w[0].1 && w[1].1 >= w[2].1 && w[1].1 > 0.0)
        .map(|w| w[1].1)
        .collect()
}

/// J θ̈ = −k θ − c θ̇|θ̇| from (θ0, 0) by RK4 at step h; the positive peaks of θ.
fn rk4_peaks(j: f64, k: f64, c: f64, theta0: f64, h: f64, t_end: f64) -> Vec<f64> {
    let f = |x: [f64; 2]| [x[1], (-k * x[0] + AirDrag::torque(c, x[1])) / j];
    let (mut x, mut out, mut last_v) = ([theta0, 0.0], vec![], 0.0);
    for _ in 0..(t_end / h) as usize {
        let k1 = f(x);
        let k2 = f([x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]]);
        let k3 = f([x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]]);
        let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]]);
        for i in 0..2 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if last_v > 0.0 && x[1] <= 0.0 {
            out.push(x[0]);
        }
        last_v = x[1];
    }
    out
}

/// The free decay of subsystem 1 (Table 4.2's scene, bearings frictionless) under air drag
/// alone, c = 1.8e-3 N·m·s²/rad² (2 % of amplitude lost per cycle at 0.5 rad): its peaks follow
/// an RK4 solution of J1 θ̈ = −kθ1 θ − c θ̇|θ̇| (h = 1e-4 s) over 20 periods within 0.1 %
/// (measured 6e-7: η_s = 100 puts the peaks on the samples). The bound is the peak's sampling
/// error had it fallen between samples, 1 − cos(ω0 T_s/2) = 5e-4, twice. The averaged closed
/// form 1/A_n = 1/A_0 + (8/3)(c/J1) n is not used: its error is second order in the 2 %.
#[test]
fn free_decay_under_air_drag_follows_its_ode() {
    let c = 1.8e-3;
    let t_end = 20.0 * 5.643;
    let (_, rows) = run(
        "scenes/rig/table-4.2-free-decay-spring1.toml",
        &[
            "plant.damping_ratio1=0",
            "plant.damping_ratio2=0",
            "plant.coulomb1=0",
            "plant.coulomb2=0",
            &format!("run.t_end={t_end}"),
            &format!("elements.air_drag.plate={c}"),
        ],
    );
    let rig = peaks(&rows);
    let ode = rk4_peaks(0.121, 0.15, c, 0.5, 1e-4, t_end);
    assert!(rig.len() >= 19, "{} peaks", rig.len());
    let mut worst: f64 = 0.0;
    for (n, (a, b)) in rig.iter().zip(&ode).enumerate() {
        worst = worst.max((a / b - 1.0).abs());
        if n % 5 == 0 {
            eprintln!("peak {n}: rig {a:.5} rad, ODE {b:.5} rad");
        }
    }
    eprintln!("worst peak error {:.3e}", worst);
    assert!(worst < 1e-3, "{worst}");
    // The decay is the element's: frictionless, the rig keeps its amplitude (energy test).
    assert!(rig.last().unwrap() < &(0.8 * 0.5));
}

/// The energy books take the drag's work: on the Fig. 4.20 scene (120 s, full rig) they close
/// within issue 3's 1 % of the motor work, and the drag's work is negative.
#[test]
fn energy_books_close_with_air_drag_fig_4_20() {
    let (summary, _) = run(
        "scenes/rig/fig-4.20-harmonic.toml",
        &[
            "elements.air_drag.plate=1e-3",
            "elements.air_drag.shaft=1e-4",
        ],
    );
    let residual = summary.metrics.get("energy_residual").unwrap();
    let books = summary
        .notes
        .iter()
        .find(|n| n.starts_with("books"))
        .unwrap();
    eprintln!("{books}; residual / motor work {residual:.3e}");
    assert!(residual.abs() < 0.01, "{residual}");
    let work: f64 = books
        .rsplit("the elements' work ")
        .next()
        .unwrap()
        .trim_end_matches(" J")
        .parse()
        .unwrap();
    assert!(work < 0.0, "{work}");
}

#[test]
fn a_scene_names_an_element_only_where_it_is_registered() {
    let rel = "scenes/rig/fig-4.20-harmonic.toml";
    let on = ["elements.air_drag.plate=1e-3"];
    let e = load(rel, &on, &Plugins::builtin()).unwrap_err();
    assert!(
        e.contains("elements.air_drag: unknown element `air_drag`: the elements are none"),
        "{e}"
    );
    assert!(load(rel, &on, &plugins()).is_ok());
    for (set, want) in [
        (
            "elements.air_drag.plate=-1",
            "elements.air_drag.plate: -1 is out of range: allowed a finite number >= 0",
        ),
        (
            "elements.air_drag.ring=1",
            "elements.air_drag.ring: is not a key of element air_drag (its keys: plate, shaft)",
        ),
        (
            "elements.fan.plate=1",
            "elements.fan: unknown element `fan`: the elements are air_drag",
        ),
    ] {
        let e = load(rel, &[set], &plugins()).unwrap_err();
        assert!(e.contains(want), "{set}: {e}");
    }
    // The shipped scene carries the drag of the hypothesis test below, for spring 1.
    let scene = load(
        "plugins/air-drag/scenes/sec-4.4.1-identification-spring1-air-drag.toml",
        &[],
        &plugins(),
    )
    .unwrap();
    let c = scene.input.elements[0].1.number("plate").unwrap();
    let d1 = 2.0 * 0.023 * (0.15f64 * 0.121).sqrt();
    let c_eq = 3.0 * std::f64::consts::PI * d1 / (8.0 * (0.15f64 / 0.121).sqrt() * 0.5);
    assert!((c / c_eq - 1.0).abs() < 5e-4, "{c} vs {c_eq}");
    let e = load("scenes/thesis/table-5.1-velocity-law.toml", &on, &plugins()).unwrap_err();
    assert!(e.contains("elements are for plant kind rig"), "{e}");
}

/// On a rig with Table 4.2's friction as printed, the thesis's regression lines overstate
/// M_fc by 6.15 / 5.57 % (fours-rig's `identification` tests), under a hypothesis this element
/// can state: that the rig's damping is air drag, not viscous. The drag here loses per cycle
/// what the viscous damping d of Table 4.2 loses at the free decay's 0.5 rad
/// (π d ω A² = (8/3) c ω² A³, so c = 3π d/(8 ω A)); with it the regression of the Sec. 4.4.1
/// sweep gives M_fc within 3 % (measured +2.72 / +2.71 %, the same as a Python fit of the
/// run's MCAP). The rig's default keeps viscous bearings: a drag this large would need a
/// paddle of ≈ 0.65 m² at 0.3 m.
#[test]
fn with_air_drag_for_its_viscous_damping_the_regression_recovers_the_coulomb_torques() {
    use fours_model::analysis::identification::QuasiStatic;
    use fours_model::{Disturbance, Fixed, SubsystemFriction, SwitchState};
    use fours_rig::RigConfig;
    for (state, i, k, fc) in [
        (SwitchState::K1, 0, 0.15, 0.0087),
        (SwitchState::K2, 1, 0.156, 0.0092),
    ] {
        let mut cfg = RigConfig::thesis_rig().with_friction(SubsystemFriction::TABLE_4_2);
        let (kt, i_hat, omega) = (0.0585, 1.5, 0.11);
        cfg.disturbance = Disturbance::harmonic(kt * i_hat, omega);
        cfg.duration = 3.0 * std::f64::consts::TAU / omega;
        let inertia = if i == 0 { cfg.j1 } else { cfg.j1 + cfg.j2 };
        let omega0 = (cfg.springs[i].k / inertia).sqrt();
        let c = 3.0 * std::f64::consts::PI * cfg.bearings[i].viscous / (8.0 * omega0 * 0.5);
        cfg.bearings[i].viscous = 0.0;
        let mut app = fours_rig::build_app(cfg, Box::new(Fixed(state))).unwrap();
        app.add_plugins(AirDrag {
            plate: c,
            shaft: 0.0,
        });
        let mut pts = vec![];
        fours_rig::run_app_while(
            app,
            |s| {
                // At rest (stuck) below 1e-3 rad/s, as the fours-rig identification test.
                let v = if s.omega1.abs() < 1e-3 { 0.0 } else { s.omega1 };
                pts.push((s.theta1, v, s.motor_torque));
                true
            },
            |_| {},
        )
        .unwrap();
        let fit = QuasiStatic::fit(&pts).unwrap();
        let pct = |got: f64, want: f64| 100.0 * (got / want - 1.0);
        eprintln!(
            "{state:?}, c = {c:.5}: kθ {:.5} ({:+.2} %), M_fc {:.5} ({:+.2} %)",
            fit.stiffness(),
            pct(fit.stiffness(), k),
            fit.coulomb(),
            pct(fit.coulomb(), fc)
        );
        assert!((fit.stiffness() / k - 1.0).abs() < 0.03);
        assert!((fit.coulomb() / fc - 1.0).abs() < 0.03);
    }
}
