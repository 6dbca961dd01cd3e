//! The validation rules against scene text, through the whole load (input and setup): each
//! error names the line, the key and what is allowed. The CLI's tests keep the end-to-end
//! checks (exit codes, files left, messages).

use crate::registry::Plugins;
use std::path::Path;

/// The CLI tests' small valid scene: Table 2.3's plant for 2 s.
const GOOD: &str = include_str!("../../tests/suite/small-scene.toml");

fn shipped(rel: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(rel);
    std::fs::read_to_string(path).expect("a shipped scene")
}

/// The error of `text` with `set` applied, as the CLI prints it.
fn error(text: &str, set: &[&str]) -> String {
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    match crate::setup::parse(Path::new("s.toml"), text, &set, &Plugins::builtin()) {
        Ok(_) => panic!("accepted with {set:?}"),
        Err(e) => {
            let shown = e.to_string();
            assert!(shown.starts_with("s.toml"), "names the file: {shown}");
            shown
        }
    }
}

fn rejects(text: &str, set: &[&str], expect: &[&str]) {
    let e = error(text, set);
    for want in expect {
        assert!(e.contains(want), "expected {want:?} in {e}");
    }
}

#[test]
fn the_good_scene_is_accepted_and_overrides_apply() {
    let set = [
        "sampling.eta_s=500".to_string(),
        "law.kind=\"surface\"".into(),
    ];
    let s = crate::setup::parse(Path::new("s.toml"), GOOD, &set, &Plugins::builtin()).unwrap();
    assert_eq!(s.input.scene.sampling.eta_s, Some(500.0));
    assert_eq!(s.input.scene.law.kind, "surface");
    // T_s = 2π / (η_s ω0) (Eq. 2.51) with ω0 = 1 rad/s.
    assert!((s.sampler.ts - std::f64::consts::TAU / 500.0).abs() < 1e-15);
    assert_eq!(s.samples, 159, "whole periods in 2 s");
}

#[test]
fn syntax_and_types_name_the_line() {
    rejects(
        &GOOD.replace("k1 = 1.0", "k1 = 1.0\nmass = 3"),
        &[],
        &["s.toml:7:", "unknown field `mass`"],
    );
    rejects(
        &GOOD.replace("m1 = 1.0", "m1 = \"heavy\""),
        &[],
        &[":5:", "invalid type"],
    );
}

#[test]
fn ranges_name_the_line_the_key_and_the_range() {
    rejects(
        &GOOD.replace("m1 = 1.0", "m1 = -1.0"),
        &[],
        &[":5:", "plant.m1", "> 0"],
    );
    rejects(
        &GOOD.replace("k1 = 1.0", "k1 = 0.0"),
        &[],
        &[":6:", "plant.k1", "> 0"],
    );
    rejects(
        GOOD,
        &["sampling.eta_s=1.5"],
        &[":9:", "sampling.eta_s", "2 <= eta_s", "(set by --set)"],
    );
    rejects(
        &GOOD.replace("t_end = 2.0", "t_end = 0.0"),
        &[],
        &[":20:", "run.t_end"],
    );
    rejects(
        &GOOD.replace("amplitude = 1.0", "amplitude = nan"),
        &[],
        &[":16:", "disturbance.amplitude", "finite"],
    );
    rejects(
        &GOOD.replace("m1 = 1.0", "m1 = inf"),
        &[],
        &["plant.m1", "finite"],
    );
}

#[test]
fn plugin_names_and_keys_are_checked_by_their_plugins() {
    rejects(
        &GOOD.replace("kind = \"velocity\"", "kind = \"bangbang\""),
        &[],
        &[
            "law.kind",
            "velocity",
            "surface",
            "pid",
            "duty_cycle",
            "fixed",
        ],
    );
    rejects(
        &GOOD.replace("kind = \"velocity\"", "kind = \"surface\"\nkp = 1"),
        &[],
        &["law.kp", "is not a key of law surface (its keys: lambda)"],
    );
    rejects(
        &GOOD.replace(
            "kind = \"velocity\"",
            "kind = \"duty_cycle\"\neta_sw = 300\nd_k1 = 0.5",
        ),
        &[],
        &["law.eta_sw", "whole number"],
    );
    rejects(
        GOOD,
        &["elements.fan.c=1"],
        &["elements.fan", "elements are for plant kind rig"],
    );
    rejects(
        GOOD,
        &["engine.kind=\"rk4\""],
        &[
            "engine.kind",
            "unknown engine `rk4`: the engines are none besides the exact one",
        ],
    );
}

#[test]
fn rig_keys_name_the_key_and_the_range() {
    let text = shipped("rig/fig-4.20-harmonic.toml");
    for (set, expect) in [
        ("plant.m1=0", ["plant.m1", "> 0"]),
        ("plant.m1=-0.121", ["plant.m1", "> 0"]),
        ("plant.m2=0", ["plant.m2", "> 0"]),
        ("plant.m2=-0.008", ["plant.m2", "out of range"]),
        ("plant.k1=0", ["plant.k1", "> 0"]),
        ("plant.k2=-0.156", ["plant.k2", "> 0"]),
        ("rig.air_gap=0", ["rig.air_gap", "0 < air_gap"]),
        ("rig.air_gap=-6e-4", ["rig.air_gap", "0 < air_gap"]),
        (
            "rig.residual_gap=2e-3",
            ["rig.residual_gap", "0 < residual_gap <= 1e-3"],
        ),
        (
            "rig.motor_constant=0",
            ["rig.motor_constant", "0 < motor_constant"],
        ),
        ("rig.clamping_torque=0", ["rig.clamping_torque", "> 0"]),
        // dt = T_s / steps_per_sample: fewer than one step a sample would make dt > T_s.
        (
            "rig.steps_per_sample=0",
            ["rig.steps_per_sample", "1 <= steps_per_sample"],
        ),
        (
            "rig.solver_iterations=0",
            ["rig.solver_iterations", "1 <= solver_iterations"],
        ),
        (
            "rig.transit_splits=0",
            ["rig.transit_splits", "1 <= transit_splits <= 16"],
        ),
        (
            "rig.transit_splits=17",
            ["rig.transit_splits", "1 <= transit_splits <= 16"],
        ),
        (
            "rig.housing_angle=0.5",
            ["rig.housing_angle", "together with rig.housing_stiffness"],
        ),
        (
            "rig.ring_inner_radius=0.08",
            [
                "rig.ring_inner_radius",
                "0 <= ring_inner_radius < ring_outer_radius",
            ],
        ),
        // 0.33 kg at 0.05…0.3 m: 1.53e-2 kg·m², more than the whole J2 = 0.008.
        (
            "rig.ring_outer_radius=0.3",
            ["rig.ring_outer_radius", "below J2 = 8.0000e-3"],
        ),
    ] {
        rejects(&text, &[set], &expect);
    }
    rejects(
        &text,
        &["rig.housing_angle=-0.5", "rig.housing_stiffness=0.15"],
        &["rig.housing_angle", "> 0"],
    );
    rejects(
        &text,
        &["rig.housing_angle=0.5", "rig.housing_stiffness=0"],
        &["rig.housing_stiffness", "> 0"],
    );
    rejects(
        &text,
        &["rig.clutch=\"ideal\"", "rig.transit_splits=4"],
        &["rig.transit_splits", "an ideal clutch has none"],
    );
    // Names that do not exist list those that do.
    rejects(
        &text,
        &["rig.clutch=\"magic\""],
        &["electromagnetic", "ideal"],
    );
    rejects(&text, &["rig.motor=\"magic\""], &["current_loop", "ideal"]);
    rejects(
        &text,
        &["law.kind=\"magic\""],
        &["velocity", "surface", "pid", "duty_cycle", "fixed"],
    );
    rejects(&text, &["plant.kind=\"magic\""], &["ideal", "rig"]);
    rejects(
        &text,
        &["base.kind=\"magic\"", "base.amplitude=0.1", "base.eta_d=4"],
        &["harmonic", "versine"],
    );
    rejects(
        &GOOD.replace("[run]", "[rig]\nclutch = \"ideal\"\n\n[run]"),
        &[],
        &["rig", "only for plant kind rig"],
    );
}

/// The rig config the shipped Fig. 4.20 rig scene sets up with the overrides `set`.
fn fig_4_20_rig(set: &[&str]) -> fours_rig::RigConfig {
    let text = shipped("rig/fig-4.20-harmonic.toml");
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    let s = crate::setup::parse(Path::new("s.toml"), &text, &set, &Plugins::builtin()).unwrap();
    let crate::setup::PlantSetup::Rig(c) = &s.plant else {
        panic!("a rig scene")
    };
    (**c).clone()
}

#[test]
fn transit_splits_reach_the_electromagnetic_clutch() {
    let splits = |set: &[&str]| {
        let fours_rig::ClutchModel::Electromagnetic(e) = fig_4_20_rig(set).clutch else {
            panic!("electromagnetic clutches")
        };
        e.transit_splits
    };
    assert_eq!(splits(&[]), 2, "the default");
    assert_eq!(splits(&["rig.transit_splits=5"]), 5);
}

#[test]
fn auto_steps_are_the_rigs_rule_for_the_points_parameters() {
    let config = fig_4_20_rig;
    assert_eq!(config(&[]).steps_per_sample, 20, "the scene's own");
    for ratio in ["2", "50"] {
        let c = config(&[
            "plant.m2=0",
            &format!("rig.inertia_ratio={ratio}"),
            "rig.steps_per_sample=\"auto\"",
        ]);
        assert_eq!(
            c.steps_per_sample,
            c.auto_steps_per_sample(),
            "J1/J2 = {ratio}"
        );
    }
    // From --set the word needs no quotes.
    let c = config(&[
        "plant.m2=0",
        "rig.inertia_ratio=50",
        "rig.steps_per_sample=auto",
    ]);
    assert_eq!(c.steps_per_sample, 40);
    rejects(
        &shipped("rig/fig-4.20-harmonic.toml"),
        &["rig.steps_per_sample=fast"],
        &[
            "rig.steps_per_sample",
            "1 <= steps_per_sample <= 10000, or \"auto\"",
        ],
    );
}

#[test]
fn base_keys_follow_eq_6_7() {
    let text = shipped("thesis/fig-6.5-eta4-4s-sis.toml");
    rejects(&text, &["base.amplitude=0"], &["base.amplitude", "> 0"]);
    rejects(
        &text,
        &["base.omega=3"],
        &["base.omega", "not a key of base kind Versine"],
    );
    rejects(
        &text,
        &["plant.m2=0.1"],
        &["plant.m2", "massless connection point"],
    );
    // With both τ and η_d the stiffness follows from them (Eq. 6.7), so k1 must go.
    rejects(
        &text,
        &["base.eta_d=4"],
        &["plant.k1", "derived from base.tau and base.eta_d"],
    );
    rejects(
        &text,
        &["initial.gamma=-0.5"],
        &["initial.gamma", "either initial.x2 or initial.gamma"],
    );
}

#[test]
fn a_spectrum_scene_derives_k1_and_its_end_from_eq_6_7() {
    // T0 = η_d τ and k1 = m1 (2π/T0)² (Eq. 6.7 at constant τ); the run ends with the residual
    // window of Eq. 6.10 plus one sampling period.
    let text = shipped("thesis/fig-6.5-eta4-4s-sis.toml").replace("k1 = ", "# k1 = ");
    let set = ["base.eta_d=4".to_string()];
    let s = crate::setup::parse(Path::new("s.toml"), &text, &set, &Plugins::builtin()).unwrap();
    let scene = &s.input.scene;
    let (m1, tau) = (scene.m1(), scene.base.as_ref().unwrap().tau.unwrap());
    let t0 = 4.0 * tau;
    let k1 = m1 * (std::f64::consts::TAU / t0).powi(2);
    assert!(
        (scene.k1() - k1).abs() <= 1e-15 * k1,
        "{} vs {k1}",
        scene.k1()
    );
    assert!((s.t0() - t0).abs() <= 1e-12 * t0);
    assert_eq!(s.shock.map(|sh| sh.tau), Some(tau));
}
