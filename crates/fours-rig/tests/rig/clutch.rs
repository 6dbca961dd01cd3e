//! Electromagnetic clutch: the command-to-lock delay emerges from coil, ring and clamp;
//! a spring torque above the clamping torque makes a locked clutch slip.

use fours_model::{Fixed, State, SwitchState};
use fours_rig::{ClutchModel, EmClutchConfig, MotorModel, RigConfig, RigEvent};

fn delay(gap: f64) -> f64 {
    let mut cfg = RigConfig::table_4_2();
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
    let mut cfg = RigConfig::table_4_2();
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
