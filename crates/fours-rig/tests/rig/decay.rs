//! Free decay of each subsystem with Table 4.2's friction (ideal clutch holding the other).

use fours_model::{Fixed, State, SwitchState};
use fours_rig::{ClutchModel, MotorModel, RigConfig};

/// Mean period between the maxima of θ1 (θ̇1 crossing zero downward, linear interpolation)
/// [s]: with viscous and Coulomb friction each half cycle is half a damped period about a
/// shifted centre, so the maxima are T_d apart.
fn period(state: SwitchState, x: State) -> (f64, usize) {
    let mut cfg = RigConfig::table_4_2();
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

#[test]
fn free_decay_periods_table_4_2() {
    let (t1, n1) = period(
        SwitchState::K1,
        State {
            x1: 0.0,
            v1: 2.0,
            x2: 0.0,
        },
    );
    let (t2, n2) = period(
        SwitchState::K2,
        State {
            x1: 0.0,
            v1: 2.0,
            x2: 0.0,
        },
    );
    let (f1, f2) = (damped(0.15, 0.121, 0.023), damped(0.156, 0.129, 0.02));
    eprintln!(
        "free decay: subsystem 1 T_d = {t1:.4} s ({n1} crossings; formula {f1:.4} s, Table 4.2 5.7 s: {:+.2} %), \
         subsystem 2 T_d = {t2:.4} s ({n2} crossings; formula {f2:.4} s, Table 4.2 5.57 s: {:+.2} %)",
        100.0 * (t1 / 5.7 - 1.0),
        100.0 * (t2 / 5.57 - 1.0)
    );
    assert!((t1 / 5.7 - 1.0).abs() < 0.02, "subsystem 1: {t1}");
    // The model's own period: J1 + J2 = 0.129 gives 5.714 s, 2.6 % above Table 4.2's 5.57 s.
    assert!(
        (t1 / f1 - 1.0).abs() < 0.005 && (t2 / f2 - 1.0).abs() < 0.005,
        "{t1} {t2}"
    );
}
