//! Electromagnetic clutch: the command-to-lock delay emerges from coil, ring and clamp;
//! a spring torque above the clamping torque makes a locked clutch slip.

use fours_model::{Fixed, State, SwitchState};
use fours_rig::{ClutchModel, ClutchPair, EmClutchConfig, MotorModel, RigConfig, RigEvent};

fn delay(gap: f64) -> f64 {
    let mut cfg = RigConfig::thesis_rig();
    cfg.clutch = ClutchModel::Electromagnetic(EmClutchConfig::design(gap, 35.0));
    cfg.motor = MotorModel::Ideal;
    cfg.duration = 0.2;
    // The ring starts seated on plate 2 (S = [1, 0]); the law asks for S = [0, 1] at t = 0.
    let (_, events, _) = super::run(cfg, Box::new(Fixed(SwitchState::K2)));
    events
        .iter()
        .find_map(|e| match e {
            RigEvent::Locked {
                clutch: 1, delay, ..
            } => Some(*delay),
            _ => None,
        })
        .expect("clutch 1 locks")
}

#[test]
fn command_to_lock_delay_grows_with_gap() {
    let d: Vec<(f64, f64)> = [0.6e-3, 0.8e-3, 1.0e-3]
        .iter()
        .map(|&g| (g, delay(g)))
        .collect();
    for (g, t) in &d {
        eprintln!(
            "clutch 1 command-to-lock delay at gap {:.1} mm: {:.2} ms",
            g * 1e3,
            t * 1e3
        );
    }
    assert!((0.015..=0.030).contains(&d[0].1), "{d:?}");
    assert!(d[1].1 > d[0].1 && d[2].1 > d[1].1, "{d:?}");
}

#[test]
fn spring_torque_above_clamping_torque_slips() {
    let mut cfg = RigConfig::thesis_rig();
    cfg.motor = MotorModel::Ideal;
    cfg.duration = 3.0;
    // Clutch 2 holds the shaft; spring 1 wound to 1.8 N·m and the plate moving on: the torque
    // through the clutch passes M_c = 1.85 N·m.
    cfg.initial = State {
        x1: 12.0,
        v1: 1.0,
        x2: 0.0,
    };
    let (_, events, _) = super::run(cfg, Box::new(Fixed(SwitchState::K1)));
    let slip = events
        .iter()
        .find(|e| matches!(e, RigEvent::SlipStart { clutch: 2, .. }));
    eprintln!("slip event: {slip:?}");
    match slip {
        Some(RigEvent::SlipStart {
            torque, capacity, ..
        }) => assert!(torque > capacity),
        _ => panic!("no slip reported: {events:?}"),
    }
}

/// A clamped shaft holds still while the plate sticks in its bearing: spring 2 pre-stored
/// (θ2 = −0.05 rad, 7.8e-3 N·m), spring 1 at u1 = 0.03 rad (4.5e-3 N·m, below M_fc1 = 0.00809
/// N·m, so the plate never moves), clutch 2 holding with 1.85 N·m. The shaft should not move
/// (1e-6 rad over 10 s: the creep the books treat as stuck, 1e-6 rad/s, for a tenth of a
/// second).
///
/// Measured at the default 2 solver iterations: u2 drifts −3.99e-7 rad in 10 s, the plate
/// stays within 3.0e-10 rad (3 iterations: −2.66e-7 and 4.5e-10). The two stuck DoFs are
/// coupled through the multibody's mass matrix, and each projected Gauss–Seidel pass over
/// their dry-friction rows cuts the error only by J1/(J1 + J2) = 0.938; with rapier's one pass
/// per substep the shaft crept −9.7e-4 rad (64 passes: −2.1e-6, 96: −2.7e-7, at 3 iterations;
/// see `PGS_PASSES_STUCK` in physics.rs).
#[test]
fn clamped_shaft_holds_beside_a_stuck_plate() {
    let mut cfg = RigConfig::thesis_rig();
    cfg.motor = MotorModel::Ideal;
    cfg.duration = 10.0;
    cfg.initial = State {
        x1: -0.02,
        v1: 0.0,
        x2: -0.05,
    };
    let (s, _, _) = super::run(cfg, Box::new(Fixed(SwitchState::K1)));
    let drift = s.last().unwrap().u2 - s[0].u2;
    let plate = s.iter().map(|x| (x.u1 - 0.03).abs()).fold(0.0, f64::max);
    eprintln!("u2 drift over 10 s: {drift:.3e} rad; plate moves at most {plate:.3e} rad");
    assert!(drift.abs() < 1e-6, "u2 drifts {drift}");
}

/// The armature ring is a body of its own, on a prismatic joint of the shaft: it turns with
/// the shaft, sits where the clutch's ring model puts it, and carries its share of J2 without
/// changing the rig's motion (the same 20 s of Fig. 4.20 with the ring's inertia lumped into
/// the shaft body instead).
#[test]
fn armature_ring_is_a_body_turning_with_the_shaft() {
    use fours_model::VelocityZeroCrossing;
    use fours_rig::build_app;
    use fours_rig::Physics;
    let mut cfg = RigConfig::fig_4_20();
    cfg.duration = 20.0;
    let ring = cfg.ring_body().expect("a ring body");
    let mut app = build_app(cfg.clone(), Box::new(VelocityZeroCrossing)).unwrap();
    let gap = match &cfg.clutch {
        ClutchModel::Electromagnetic(c) => c.gap,
        _ => unreachable!(),
    };
    let (mut twist, mut seen) = (0.0f64, [false; 2]);
    let steps = (cfg.duration / cfg.dt()) as usize;
    for _ in 0..steps {
        app.update();
        let w = &app.world().resource::<Physics>().0;
        let (x, tw) = w.ring().expect("ring");
        twist = twist.max(tw.abs());
        assert!((-1e-12..=gap + 1e-12).contains(&x), "ring at {x}");
        seen[0] |= x < 1e-9;
        seen[1] |= x > gap - 1e-9;
    }
    let with_ring = super::run(cfg.clone(), Box::new(VelocityZeroCrossing)).0;
    let mut lumped = cfg;
    lumped.ring = None;
    let without = super::run(lumped, Box::new(VelocityZeroCrossing)).0;
    let diff = with_ring
        .iter()
        .zip(&without)
        .map(|(a, b)| (a.theta1 - b.theta1).abs().max((a.theta2 - b.theta2).abs()))
        .fold(0.0, f64::max);
    eprintln!(
        "ring body: {:.3e} kg·m² of J2, twist against the shaft {twist:.1e} rad, seated on both plates {seen:?}; θ1, θ2 against the lumped shaft within {diff:.2e} rad",
        ring.inertia
    );
    assert!(twist < 1e-9, "twist {twist}");
    assert!(seen == [true, true], "{seen:?}");
    assert!(diff < 1e-6, "{diff}");
}

/// A physics step is split while the pair is in transit. Seated on plate 2 with its coil
/// powered, the pair is settled and takes a 1 ms step whole. Commanded over to plate 1, its
/// coil 2 decays while the ring is still held: the step comes in `transit_splits` parts, the
/// later part clamping less. Their mean is the step's mean capacity more closely than the whole
/// step's trapezoid (against the mean of 64 parts: the trapezoid's error falls 4× a halving;
/// 2× asked).
#[test]
fn a_step_in_transit_comes_in_parts_with_the_steps_mean() {
    let cfg = EmClutchConfig::thesis();
    let dt = 1e-3;
    let mut pair = ClutchPair::seated(&cfg, 1);
    let hold = [false, true];
    assert!(pair.settled(&cfg, hold));
    let whole = pair.clone().advance(&cfg, hold, dt);
    assert_eq!(
        pair.clone().advance_parts(&cfg, hold, dt).as_slice(),
        &[whole]
    );
    let command = [true, false];
    assert!(!pair.settled(&cfg, command));
    let whole = pair.clone().advance(&cfg, command, dt);
    let mut fine_pair = pair.clone();
    let fine = (0..64)
        .map(|_| fine_pair.advance(&cfg, command, dt / 64.0)[1])
        .sum::<f64>()
        / 64.0;
    let parts = pair.advance_parts(&cfg, command, dt);
    let p = parts.as_slice();
    eprintln!("whole {whole:?}, parts {p:?}, 64 parts' mean {fine}");
    assert_eq!(p.len(), cfg.transit_splits);
    assert!(p[1][1] < p[0][1] && p[1][1] > 0.0, "{p:?}");
    assert!(
        (parts.mean()[1] - fine).abs() < 0.5 * (whole[1] - fine).abs(),
        "{:?} {whole:?} {fine}",
        parts.mean()
    );
}

/// Fig. 4.20 at T_s/20: the springs load a clamp with at most |M_k1| + |M_k2| (≈ 0.1 N·m), far
/// below its clamping torque, so by Eq. 4.15 no clutch slips. A clamped DoF still creeps
/// through the solver, above `SLIP` = 1e-4 rad/s at this step; that is not reported as a slip
/// (it was, 61 times, before a slip asked for the DoF's friction row at its bound).
#[test]
fn a_clamped_dofs_creep_is_no_slip() {
    let mut cfg = RigConfig::fig_4_20();
    cfg.steps_per_sample = 20;
    let (samples, events, _) = super::run(cfg, Box::new(fours_model::VelocityZeroCrossing));
    let load = samples
        .iter()
        .map(|s| s.spring_torques[0].abs() + s.spring_torques[1].abs())
        .fold(0.0, f64::max);
    eprintln!("largest |M_k1| + |M_k2|: {load:.4} N·m");
    assert!(
        load < 0.5 * fours_model::thesis::table_4_1::CLAMPING_TORQUE,
        "{load}"
    );
    let slips = events
        .iter()
        .filter(|e| matches!(e, RigEvent::SlipStart { .. }))
        .count();
    assert_eq!(slips, 0);
}
