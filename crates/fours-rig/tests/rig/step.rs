//! The automatic step (`RigConfig::auto_steps_per_sample`) and the bound the explicit viscous
//! damping puts on the step.

use fours_rig::{RigConfig, AUTO_MIN_STEPS, AUTO_STEP_PHASE};

/// The fastest frequency is the larger root of det(K − ω² M) = 0: for equal rotors J and equal
/// springs k, ω² = (3 + √5)/2 · k/J (the golden ratio's square); for a light shaft it tends to
/// √((k1 + k2)/J2).
#[test]
fn fastest_frequency_is_the_chains_larger_root() {
    let mut c = RigConfig::fig_4_20();
    (c.j1, c.j2) = (0.1, 0.1);
    c.springs[0].k = 0.2;
    c.springs[1].k = 0.2;
    let exact = ((3.0 + 5f64.sqrt()) / 2.0 * 0.2 / 0.1).sqrt();
    assert!(
        (c.fastest_frequency() / exact - 1.0).abs() < 1e-14,
        "{}",
        c.fastest_frequency()
    );
    // J1/J2 = 1e6: within J2/J1 of the shaft alone between its springs.
    let mut light = RigConfig::fig_4_20();
    light.j2 = light.j1 * 1e-6;
    let shaft = ((light.springs[0].k + light.springs[1].k) / light.j2).sqrt();
    assert!((light.fastest_frequency() / shaft - 1.0).abs() < 1e-6);
}

/// The design map's ends: at J1/J2 = 50 the phase sets the step, ⌈ω T_s / 0.016⌉ = 40 (ω =
/// 11.272 rad/s); at J1/J2 = 2 (ω = 2.396 rad/s, 9 steps by the phase) the floor of 20; a
/// damper too stiff for the phase's step sets it by d dt / J ≤ 1.
#[test]
fn auto_steps_follow_the_phase_the_floor_and_the_damping() {
    let at = |ratio: f64| {
        let mut c = RigConfig::fig_4_20();
        c.j2 = c.j1 / ratio;
        c
    };
    let c = at(50.0);
    let by_phase = (c.fastest_frequency() * c.ts / AUTO_STEP_PHASE).ceil() as u32;
    assert_eq!((by_phase, c.auto_steps_per_sample()), (40, 40));
    assert_eq!(at(2.0).auto_steps_per_sample(), AUTO_MIN_STEPS);
    let mut stiff = at(50.0);
    stiff.bearings[1].viscous = 5.0;
    // The shaft DoF: dt ≤ J2 / d2.
    let need = (stiff.ts / (stiff.j2 / 5.0)).ceil() as u32;
    assert!(need > 40);
    assert_eq!(stiff.auto_steps_per_sample(), need);
    stiff.steps_per_sample = need;
    assert!(
        fours_rig::build_app(stiff.clone(), Box::new(fours_model::VelocityZeroCrossing)).is_ok()
    );
    stiff.steps_per_sample = need - 1;
    let Err(err) = fours_rig::build_app(stiff, Box::new(fours_model::VelocityZeroCrossing)) else {
        panic!("a step the damping does not allow is refused")
    };
    let err = err.to_string();
    assert!(
        err.contains(&format!("take steps_per_sample >= {need}")),
        "{err}"
    );
}
