//! Energy books: motor work = kinetic + spring energy + viscous, Coulomb and slip losses.

use fours_model::{Disturbance, Fixed, State, SwitchState, VelocityZeroCrossing};
use fours_rig::RigConfig;

/// Motor work against kinetic + spring energy + losses over the first `seconds` of the
/// Fig. 4.20 scene, relative to the input.
fn fig_4_20_residual(seconds: f64) -> f64 {
    books_residual(RigConfig::thesis_rig(), seconds)
}

fn books_residual(cfg: RigConfig, seconds: f64) -> f64 {
    let mut cfg = cfg;
    cfg.duration = seconds;
    let omega0 = (0.15f64 / 0.121).sqrt();
    cfg.disturbance = Disturbance::harmonic(0.05, 3.0 * omega0);
    let (_, _, b) = super::run(cfg, Box::new(VelocityZeroCrossing));
    let rel = b.residual() / (b.initial + b.motor_work);
    eprintln!(
        "energy books after {seconds} s: {b:?}; residual {:.3} % of the input",
        100.0 * rel
    );
    rel
}

#[test]
fn energy_books_close_fig_4_20_scene() {
    let rel = fig_4_20_residual(30.0);
    assert!(rel.abs() < 0.01, "{rel}");
}

/// The whole 120 s scene. Measured at the default 2 solver iterations: 0.040 % (2.7e-5 J of
/// 6.68e-2 J; 0.023 % after 30 s). The figures that follow were measured with Table 4.2's
/// friction: 0.012 % (7.4e-6 J of 6.03e-2 J), 0.016 / 0.040 / 0.026 / 0.012 % after 30 / 60 /
/// 90 / 120 s, and 0.18 / 0.012 / 0.014 / 0.004 % at 28 / 56 / 112 / 224 steps a sample. Before the impulsive stops were
/// booked (see `energy_books_close_with_ideal_clutches`) +0.074 %, and +0.38 / +0.074 /
/// +0.017 / +0.004 % (at 3 iterations 0.128 / 0.031 / 0.009 / 0.002 %).
/// At 3 iterations it was 2.29 %, growing
/// linearly in time and first order in the step (4.3 / 2.29 / 1.22 / 0.60 %), before the
/// velocities were restarted
/// where the held loads jump between steps (`RigWorld::restart_at_jump`): an engaging clamp
/// acted on rapier's staggered velocity half a substep early and took (h/2) ΔM_c |q̇| more
/// energy than its work (that sum predicted 1.419e-3 of the 1.449e-3 J); the motor's
/// step-to-step changes likewise left 0.23 % under a fixed S = [1, 0] (0.001 % restarted).
#[test]
fn energy_books_close_over_the_whole_fig_4_20_scene() {
    let rel = fig_4_20_residual(120.0);
    assert!(rel.abs() < 0.01, "{rel}");
}

/// The same 120 s with ideal clutches: each engages at once on a moving shaft or plate, and
/// rapier's friction row stops it in its first substep with no slide, so the books take the
/// stop's kinetic energy ½ J_stop q̇² as the clamp's work. Measured 0.128 % (with Table 4.2's
/// friction, the scene file with `rig.clutch = "ideal"`: 0.27 / 0.13 / 0.08 / 0.30 % at 28 /
/// 56 / 112 / 224 steps a sample); booked as bound × slide only it was 3.66 %.
#[test]
fn energy_books_close_with_ideal_clutches() {
    let mut cfg = RigConfig::thesis_rig();
    cfg.clutch = fours_rig::ClutchModel::Ideal { capacity: 1.85 };
    let omega0 = (0.15f64 / 0.121).sqrt();
    cfg.disturbance = Disturbance::harmonic(0.05, 3.0 * omega0);
    let rel = books_residual(cfg, 120.0);
    assert!(rel.abs() < 0.01, "{rel}");
}

/// Ideal limit, spring 1 alone, no losses: the free oscillation θ1 = 0.1/ω0 sin ω0 t keeps its
/// amplitude (the lumped model's exact solution does; 0.1 %: a few times the −0.011 % measured
/// with one solver iteration, where rapier's step is symplectic Euler).
///
/// Measured at the scene's four iterations: 0.089815 → 0.089777 rad from the first to the
/// tenth period, −0.042 %. With the spring torque taken at q (held over the four substeps) it
/// was +1.29 %: see `RigWorld::held_torque_lead`.
#[test]
fn free_oscillation_keeps_its_amplitude() {
    let mut cfg = RigConfig::ideal_table_5_1();
    cfg.initial = State {
        x1: 0.0,
        v1: 0.1,
        x2: 0.0,
    };
    cfg.duration = 62.0;
    let (s, _, _) = super::run(cfg, Box::new(Fixed(SwitchState::K1)));
    let peak = |t0: f64, t1: f64| {
        s.iter()
            .filter(|r| r.t >= t0 && r.t < t1)
            .map(|r| r.theta1.abs())
            .fold(0.0, f64::max)
    };
    let (first, last) = (peak(0.0, 6.0), peak(56.0, 62.0));
    eprintln!(
        "free oscillation: amplitude {first:.6} -> {last:.6} rad ({:+.3} %)",
        100.0 * (last / first - 1.0)
    );
    assert!((last / first - 1.0).abs() < 1e-3, "{first} -> {last}");
}

/// A user element's harmonic torque M̂ sin(Ω t), Ω = 3 ω0, on the plate and the shaft.
#[derive(bevy::prelude::Resource, Copy, Clone)]
struct Shake {
    plate: f64,
    shaft: f64,
}

impl bevy::app::Plugin for Shake {
    fn build(&self, app: &mut bevy::app::App) {
        use bevy::ecs::schedule::IntoScheduleConfigs;
        app.insert_resource(*self)
            .add_systems(fours_rig::RigStep, shake.in_set(fours_rig::Stage::Actuate));
    }
}

fn shake(
    s: bevy::prelude::Res<Shake>,
    clock: bevy::prelude::Res<fours_rig::Clock>,
    mut torques: bevy::prelude::ResMut<fours_rig::BodyTorques>,
) {
    let omega = 3.0 * (0.15f64 / 0.121).sqrt();
    let m = (omega * clock.time()).sin();
    torques.plate += s.plate * m;
    torques.shaft += s.shaft * m;
}

/// Books with an element's torque that changes every step, under a fixed S = [0, 1] (plate
/// and shaft clutched, spring 2), relative to the element's work.
fn element_books(shake: Shake) -> f64 {
    let mut cfg = RigConfig::thesis_rig();
    cfg.duration = 30.0;
    let mut app = fours_rig::build_app(cfg, Box::new(Fixed(SwitchState::K2))).unwrap();
    app.add_plugins(shake);
    let b = fours_rig::run_app_while(app, |_| true, |_| {}).unwrap();
    let rel = b.residual() / b.elements.abs();
    eprintln!(
        "element books: {b:?}; residual {:.4} % of its work",
        100.0 * rel
    );
    rel
}

/// An element's torque is restarted at its step-to-step changes on either body, as the
/// motor's is. Measured: 0.0023 % on the plate, 0.0022 % on the shaft (clutched to the plate,
/// so the same run); the shaft's was 0.31 % before it was restarted too. 0.1 %: ten times
/// under issue 3's 1 %, forty times the measured.
#[test]
fn element_torques_that_change_every_step_keep_the_books_closed() {
    for shake in [
        Shake {
            plate: 0.05,
            shaft: 0.0,
        },
        Shake {
            plate: 0.0,
            shaft: 0.05,
        },
    ] {
        let rel = element_books(shake);
        assert!(rel.abs() < 1e-3, "{rel}");
    }
}
