//! Free decay of each subsystem on the rig's bearings (ideal clutch holding the other).

use fours_model::{Fixed, State, SubsystemFriction, SwitchState};
use fours_rig::{ClutchModel, MotorModel, RigConfig};

/// The rig's damping ratios D1, D2 (on J1 and J1 + J2 = 0.129 kg·m²).
const D: [f64; 2] = SubsystemFriction::SEC_4_4_1_INVERTED.damping_ratio;

/// Mean period between the maxima of θ1 (θ̇1 crossing zero downward, linear interpolation)
/// [s]: with viscous and Coulomb friction each half cycle is half a damped period about a
/// shifted centre, so the maxima are T_d apart.
fn period(state: SwitchState, x: State, j2: f64) -> (f64, usize) {
    period_with(state, x, |c| c.j2 = j2)
}

fn period_with(state: SwitchState, x: State, set: impl FnOnce(&mut RigConfig)) -> (f64, usize) {
    let mut cfg = RigConfig::thesis_rig();
    set(&mut cfg);
    cfg.clutch = ClutchModel::Ideal { capacity: 1e9 };
    cfg.motor = MotorModel::Ideal;
    cfg.encoders = None;
    cfg.duration = 40.0;
    cfg.initial = x;
    let mut prev: Option<(f64, f64)> = None;
    let mut ups = vec![];
    fours_rig::run_rig(
        cfg,
        Box::new(Fixed(state)),
        |s| {
            if let Some((t0, y0)) = prev {
                if y0 > 0.0 && s.omega1 <= 0.0 {
                    ups.push(t0 + (s.t - t0) * y0 / (y0 - s.omega1));
                }
            }
            prev = Some((s.t, s.omega1));
        },
        |_| {},
    )
    .unwrap();
    let n = ups.len();
    ((ups[n - 1] - ups[0]) / (n - 1) as f64, n)
}

fn damped(k: f64, j: f64, d: f64) -> f64 {
    2.0 * std::f64::consts::PI / ((k / j).sqrt() * (1.0 - d * d).sqrt())
}

/// Table 4.2's damped periods: simulated 5.7 s (J1–kθ1) and 5.57 s ((J1 + J2)–kθ2), measured
/// 5.624 s and 5.699 s. With Table 4.1's J2 = 0.008 kg·m² the rig is within 2 % of both
/// measured periods (+0.42 % and +0.33 %) and of the formula within 0.5 %; subsystem 1 is
/// within 2 % of its simulated period too (−0.92 %). Subsystem 2 is +2.65 % from the simulated 5.57 s:
/// the thesis's simulation neglects J2 (next test).
#[test]
fn free_decay_periods_table_4_2() {
    let x = State {
        x1: 0.0,
        v1: 2.0,
        x2: 0.0,
    };
    let (t1, n1) = period(SwitchState::K1, x, 0.008);
    let (t2, n2) = period(SwitchState::K2, x, 0.008);
    let (f1, f2) = (damped(0.15, 0.121, D[0]), damped(0.156, 0.129, D[1]));
    let pct = |t: f64, r: f64| 100.0 * (t / r - 1.0);
    eprintln!(
        "free decay: subsystem 1 T_d = {t1:.4} s ({n1} crossings; formula {f1:.4} s; Table 4.2 simulated 5.7 s: {:+.2} %, measured 5.624 s: {:+.2} %), \
         subsystem 2 T_d = {t2:.4} s ({n2} crossings; formula {f2:.4} s; simulated 5.57 s: {:+.2} %, measured 5.699 s: {:+.2} %)",
        pct(t1, 5.7),
        pct(t1, 5.624),
        pct(t2, 5.57),
        pct(t2, 5.699)
    );
    assert!(pct(t1, 5.7).abs() < 2.0, "subsystem 1: {t1}");
    assert!(
        pct(t1, f1).abs() < 0.5 && pct(t2, f2).abs() < 0.5,
        "{t1} {t2}"
    );
    assert!(
        pct(t1, 5.624).abs() < 2.0 && pct(t2, 5.699).abs() < 2.0,
        "measured: {t1} {t2}"
    );
}

/// Table 4.2's simulated periods as the thesis modelled the rig: Sec. 4.3.1 adds a block to the
/// plate so that J1/J2 = 15.37 and "the moment of inertia of the armature-shaft can be
/// neglected in modeling". With J2 neglected (J1/500, the lightest shaft the rig resolves;
/// 8 solver iterations for that mass ratio) subsystem 2's damped period is within 2 % of the
/// simulated 5.57 s (measured 5.5427 s, −0.49 %; formula 5.5403 s, +0.04 %), subsystem 1 of 5.7 s (−0.95 %).
/// With J2 = 0.008 it is 5.715 s, +2.6 %: the thesis's 5.57 s is J2-free, its 2.32 % error to
/// the measured 5.699 s is J2's.
#[test]
fn with_j2_neglected_as_the_thesis_modelled_it_the_rig_has_the_simulated_periods() {
    let x = State {
        x1: 0.0,
        v1: 2.0,
        x2: 0.0,
    };
    let light = |c: &mut RigConfig| {
        c.j2 = c.j1 / 500.0;
        c.solver_iterations = 8;
    };
    let (t1, _) = period_with(SwitchState::K1, x, light);
    let (t2, n2) = period_with(SwitchState::K2, x, light);
    // d2 stays the rig's (D2 on J1 + J2 = 0.129), as in the next test.
    let j = 0.121 * (1.0 + 1.0 / 500.0);
    let f2 = damped(0.156, j, D[1] * (0.129 / j).sqrt());
    let pct = |t: f64, r: f64| 100.0 * (t / r - 1.0);
    eprintln!(
        "J2 neglected: subsystem 1 T_d = {t1:.4} s (simulated 5.7 s: {:+.2} %), subsystem 2 T_d = {t2:.4} s ({n2} crossings; formula {f2:.4} s: {:+.2} %; simulated 5.57 s: {:+.2} %)",
        pct(t1, 5.7),
        pct(t2, f2),
        pct(t2, 5.57)
    );
    assert!(pct(t1, 5.7).abs() < 2.0, "subsystem 1: {t1}");
    assert!(pct(t2, 5.57).abs() < 2.0, "subsystem 2: {t2}");
    assert!(pct(t2, f2).abs() < 0.5, "formula: {t2} vs {f2}");
}

/// A light shaft (the rig designer's J1/J2 knob, `rig.inertia_ratio`): subsystem 2's free decay
/// follows the damped-oscillator formula within 0.5 % up to J1/J2 = 500 at the default
/// solver iterations (measured +0.03 / +0.05 / +0.11 % at 15 / 200 / 500). Beyond that the
/// clamp and the bearing's dry-friction rows on a shaft J1/J2 times lighter than the plate
/// need more substeps: at 1210, +2.18 / +0.96 / +0.07 % with 2 / 4 / 8 iterations, and at
/// 1.2e5 (J2 = 1e-6) +9.0 / +11.2 / +5.0 %; the scene check warns above 500.
#[test]
fn free_decay_follows_the_formula_up_to_inertia_ratio_500() {
    let x = State {
        x1: 0.0,
        v1: 2.0,
        x2: 0.0,
    };
    for ratio in [15.125, 200.0, 500.0] {
        let j2 = 0.121 / ratio;
        let (t, _) = period(SwitchState::K2, x, j2);
        // d2 stays the rig's (D2 on J1 + J2 = 0.129).
        let d2 = 2.0 * D[1] * (0.156f64 * 0.129).sqrt();
        let f = damped(
            0.156,
            0.121 + j2,
            d2 / (2.0 * (0.156 * (0.121 + j2)).sqrt()),
        );
        eprintln!(
            "J1/J2 = {ratio}: T_d = {t:.4} s, formula {f:.4} s ({:+.2} %)",
            100.0 * (t / f - 1.0)
        );
        assert!((t / f - 1.0).abs() < 5e-3, "J1/J2 = {ratio}: {t} vs {f}");
    }
}
