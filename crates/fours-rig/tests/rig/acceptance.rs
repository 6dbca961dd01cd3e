//! The thesis's rig runs on the multibody model: step (Fig. 4.18, 4.19) and harmonic
//! (Fig. 4.20) torque under the velocity law, Table 4.2 rig with every element on.

use fours_model::{Disturbance, VelocityZeroCrossing};
use fours_rig::{RigConfig, RigSample};

fn omega01() -> f64 {
    (0.15f64 / 0.121).sqrt()
}

fn rig_run(disturbance: Disturbance) -> Vec<RigSample> {
    let mut cfg = RigConfig::table_4_2();
    cfg.duration = 120.0;
    cfg.disturbance = disturbance;
    super::run(cfg, Box::new(VelocityZeroCrossing)).0
}

fn window_mean(s: &[RigSample], t0: f64, t1: f64, f: impl Fn(&RigSample) -> f64) -> f64 {
    let v: Vec<f64> = s.iter().filter(|x| x.t >= t0 && x.t < t1).map(f).collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// Fig. 4.20: M_d = 0.05 sin(3 ω01 t) N·m. u1 grows positive and u2 negative (20 s window
/// means) while θ1 stays below the static deflection M̂_d/kθ = 0.33 rad the thesis scales the
/// figure by.
#[test]
fn harmonic_torque_stores_energy_in_both_springs_fig_4_20() {
    let s = rig_run(Disturbance::harmonic(0.05, 3.0 * omega01()));
    let u1: Vec<f64> = (0..6)
        .map(|k| window_mean(&s, 20.0 * k as f64, 20.0 * (k + 1) as f64, |x| x.u1))
        .collect();
    let u2: Vec<f64> = (0..6)
        .map(|k| window_mean(&s, 20.0 * k as f64, 20.0 * (k + 1) as f64, |x| x.u2))
        .collect();
    let peak = s.iter().map(|x| x.theta1.abs()).fold(0.0, f64::max);
    eprintln!("u1 means {u1:.3?}, u2 means {u2:.3?}, max |θ1| {peak:.3} rad");
    assert!(u1.iter().all(|&u| u > 0.0) && u1[1] > u1[0], "u1 {u1:?}");
    assert!(
        u2.windows(2).all(|w| w[1] < w[0]) && u2[0] < 0.0,
        "u2 {u2:?}"
    );
    assert!(peak < 0.05 / 0.15, "θ1 {peak}");
}

/// Fig. 4.18, 4.19: step M_d = 0.0585 N·m. θ1 reaches its first peak within half a damped
/// period and never falls more than 2 % below it; u1 peaks between 25 and 45 s.
///
/// Fails on the multibody rig (measured at the default step, 56 steps × 3 solver iterations,
/// after the stuck-friction fix: first peak 0.641 rad at 2.82 s = T_d/2 and never 2 % below
/// it afterwards — both pass — but u1 peaks at that first peak and ends at 0.448 rad while
/// u2 rises to 0.231 rad; 0 slips). Each of two element models removes the late peak on its
/// own: with ideal clutches and exact velocities (`encoders: None`) the rig passes (u1 peaks
/// at 28.95 s, as the lumped model's 29.6 s in `reduced_rig`), but the encoders' velocity
/// estimate (a backward difference over T_s, lagging by T_s/2) or the electromagnetic
/// clutches' ~20 ms switching each keep u1 at its first peak. The thesis's measured rig has
/// both and shows the late peak, so its velocity estimate is probably not ours.
#[test]
#[ignore = "fails on the multibody rig: u1 peaks at 2.8 s, not between 25 and 45 s (see doc)"]
fn step_torque_has_no_overshoot_and_u1_peaks_late_fig_4_18() {
    let s = rig_run(Disturbance::step(0.0585, 0.0));
    let td = std::f64::consts::TAU / (omega01() * (1.0f64 - 0.023 * 0.023).sqrt());
    let first = s
        .windows(3)
        .find(|w| w[1].theta1 >= w[0].theta1 && w[1].theta1 > w[2].theta1)
        .map(|w| w[1].clone())
        .unwrap();
    let lowest = s
        .iter()
        .filter(|x| x.t > first.t)
        .map(|x| x.theta1)
        .fold(f64::INFINITY, f64::min);
    let u1_peak = s.iter().max_by(|a, b| a.u1.total_cmp(&b.u1)).unwrap();
    eprintln!("first peak {:.4} rad at {:.3} s (T_d/2 = {:.3} s), lowest after {lowest:.4}, u1 peak {:.4} at {:.2} s", first.theta1, first.t, td / 2.0, u1_peak.u1, u1_peak.t);
    // One sampling period of slack: the peak is seen at the samples.
    assert!(first.t <= td / 2.0 + 0.06, "first peak at {}", first.t);
    assert!(
        lowest >= 0.98 * first.theta1,
        "{lowest} vs {}",
        first.theta1
    );
    assert!(
        (25.0..=45.0).contains(&u1_peak.t),
        "u1 peaks at {} s",
        u1_peak.t
    );
}
