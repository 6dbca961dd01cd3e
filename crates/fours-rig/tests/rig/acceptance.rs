//! The thesis's rig runs on the multibody model: step (Fig. 4.18, 4.19) and harmonic
//! (Fig. 4.20) torque under the velocity law, on `RigConfig::thesis_rig` with every element on.

use fours_model::{Disturbance, SubsystemFriction, VelocityZeroCrossing};
use fours_rig::{ClutchModel, RigConfig, RigSample};

fn omega01() -> f64 {
    (0.15f64 / 0.121).sqrt()
}

fn rig_run(disturbance: Disturbance) -> Vec<RigSample> {
    let mut cfg = RigConfig::thesis_rig();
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

/// Fig. 4.18: step M_d = 0.0585 N·m on the full rig. θ1 reaches its first peak within half a
/// damped period and never falls more than 2 % below it (measured: 0.6416 rad at 2.822 s =
/// T_d/2, lowest after it 0.6408 rad).
#[test]
fn step_torque_has_no_overshoot_fig_4_18() {
    StepMeasures::of(&rig_run(Disturbance::step(0.0585, 0.0))).assert_no_overshoot();
}

/// Fig. 4.19 on the full rig: u1 peaks between 25 and 45 s.
///
/// Fails (default step, 56 steps × 2 solver iterations): u1 peaks at the first θ1 peak, 2.82 s,
/// and ends at 0.444 rad (u2 0.230 rad; 0 slips; the mechanism's figures below were measured
/// with Table 4.2's friction, where u1 peaks at 2.82 s as well). The late peak is the thesis's ideal-switch lumped simulation (Fig. 4.19 a);
/// the rig experiment of Fig. 4.18 was stopped early (Sec. 4.4.2).
///
/// Mechanism (measured at 10 s, before the restart at clamp jumps of `RigWorld::restart_at_jump`,
/// which moved the ideal-switch peak from 28.95 to 29.18 s): with exact velocities and ideal
/// clutches the law locks into a 2-cycle K1, K2, K1, …: each K1 period starts at θ̇1 = +0.0165
/// rad/s and ends at −0.0046 rad/s, so its mean speed is positive and u1 gains 0.29 mrad; each K2
/// period winds u2 by 0.37 mrad. The K1-start speed settles where K1's speed drop equals K2's rise;
/// u1 rises along the cycle until u2 has cut the K2 acceleration. At that deceleration (0.373
/// rad/s²) the plate reverses only 12 ms before each K2 decision, so a delay of the switch into K2
/// (clutch 1 engaging) beyond a few ms keeps K1 on into negative speed: spring 1 gives back energy,
/// a second K1 period follows and the cycle breaks. `examples/step_delay.rs` (lumped exact engine,
/// decisions applied late): u1 peaks at 28.16 / 26.35 / 23.53 / 10.44 / 2.82 s for 2 / 4 / 6 / 10 /
/// 15 ms delay into K2; a delay into K1 prolongs the rise (38.7 s at 5 ms, 48.3 s at 10 ms) and
/// offsets a delay into K2 only up to ≈ 10 ms each way; at 20 ms into K2 every delay into K1 of
/// 0–30 ms gives 2.82 or 10.89 s. The thesis measured 21 ms into K2 and 24 ms into K1 (Fig. 4.16);
/// our electromagnetic clutches lock 20.1 ms after the command (mean of 1957 locks, exact
/// velocities), and while both are free the shaft is pulled toward the plate by spring 1, so u1
/// also drops 0.30–0.46 mrad in a K2 period instead of being held (pattern 121121211212…, as the
/// lumped engine with a 14 ms delay). The encoders' backward difference lags θ̇1 by T_s/2 = 28 ms
/// (lumped: 11.91 s; rig with ideal clutches: 2.82 s); a second-order difference, exact for
/// constant acceleration, errs by T_s (a_n − a_(n−1)) / 4 ≈ 0.011 rad/s when the acceleration flips
/// every period (lumped: 2.82 s unquantised, 20.94 s at 16384 counts). Finally, at 0.373 rad/s² a
/// K1 period's forward travel is 3.7e-4 rad, one count of the plate encoder (3.8e-4 rad), and the
/// reversal before the sample is 0.07 counts, so an estimate from this encoder cannot resolve it in
/// time. No clutch model that keeps the measured ≈ 21 ms switching delay (and the 15–30 ms
/// lock-delay test) can show the late peak, whatever the velocity estimate (the lumped runs above
/// use exact velocities).
#[test]
#[ignore = "u1 peaks at 2.8 s: the late peak needs a switch into K2 within ~5 ms (see doc)"]
fn step_torque_on_the_full_rig_has_u1_peak_late_fig_4_19() {
    StepMeasures::of(&rig_run(Disturbance::step(0.0585, 0.0))).assert_u1_peaks_late();
}

/// Fig. 4.19 is the thesis's long simulation of the Fig. 4.18 step, with ideal switches and
/// the controller seeing θ̇1 itself (Sec. 4.2.2: the clamping device "simplified to be an
/// ideal switch"): the rig with those two elements so and Table 4.2's friction as the thesis
/// simulated (`scenes/rig/fig-4.19-step-ideal-switches.toml`), the rest as the rig (motor
/// current loop), meets all three criteria (measured: u1 peaks at 29.18 s, the lumped
/// engine's 29.6 s in the model crate's `reduced_rig`).
#[test]
fn step_torque_with_ideal_switches_has_u1_peak_late_fig_4_19() {
    let mut cfg = RigConfig::thesis_rig().with_friction(SubsystemFriction::TABLE_4_2);
    cfg.duration = 120.0;
    cfg.disturbance = Disturbance::step(0.0585, 0.0);
    cfg.clutch = ClutchModel::Ideal { capacity: 1.85 };
    cfg.encoders = None;
    let m = StepMeasures::of(&super::run(cfg, Box::new(VelocityZeroCrossing)).0);
    m.assert_no_overshoot();
    m.assert_u1_peaks_late();
}

/// What the step criteria look at: θ1's first peak and its lowest value after it, u1's peak.
struct StepMeasures {
    first: RigSample,
    lowest: f64,
    u1_peak: RigSample,
}

impl StepMeasures {
    fn of(s: &[RigSample]) -> Self {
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
        let u1_peak = s
            .iter()
            .max_by(|a, b| a.u1.total_cmp(&b.u1))
            .unwrap()
            .clone();
        let m = StepMeasures {
            first,
            lowest,
            u1_peak,
        };
        eprintln!(
            "first peak {:.4} rad at {:.3} s (T_d/2 = {:.3} s), lowest after {:.4}, u1 peak {:.4} at {:.2} s",
            m.first.theta1, m.first.t, 0.5 * damped_period(), m.lowest, m.u1_peak.u1, m.u1_peak.t
        );
        m
    }

    /// θ1 reaches its first peak within half a damped period (one sampling period of slack:
    /// the peak is seen at the samples) and never falls more than 2 % below it.
    fn assert_no_overshoot(&self) {
        assert!(
            self.first.t <= 0.5 * damped_period() + 0.06,
            "first peak at {}",
            self.first.t
        );
        assert!(
            self.lowest >= 0.98 * self.first.theta1,
            "{} vs {}",
            self.lowest,
            self.first.theta1
        );
    }

    /// u1 peaks between 25 and 45 s.
    fn assert_u1_peaks_late(&self) {
        assert!(
            (25.0..=45.0).contains(&self.u1_peak.t),
            "u1 peaks at {} s",
            self.u1_peak.t
        );
    }
}

/// T_d of subsystem 1 [s] at Table 4.2's D1 = 0.023 (the rig's 0.0303 lengthens it by 0.02 %).
fn damped_period() -> f64 {
    std::f64::consts::TAU / (omega01() * (1.0f64 - 0.023 * 0.023).sqrt())
}
