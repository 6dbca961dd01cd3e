//! Incremental encoders and the controller's velocity estimate (Sec. 4.3.1).

use std::f64::consts::TAU;

/// The angle an incremental encoder with `counts` pulses per turn reports [rad]: the true
/// angle truncated toward −∞ to a whole count (quantum 2π / counts).
pub fn quantise(theta: f64, counts: u32) -> f64 {
    let q = TAU / counts as f64;
    (theta / q).floor() * q
}

/// The controller's velocity estimate at t_n: the backward difference of the quantised
/// angle over one sampling period, (θq(t_n) − θq(t_{n−1})) / T_s [rad/s]. At n = 0 there is
/// no previous sample and the estimate is 0.
#[derive(Clone, Debug, Default)]
pub struct VelocityEstimator {
    last: Option<f64>,
}

impl VelocityEstimator {
    pub fn update(&mut self, theta_q: f64, ts: f64) -> f64 {
        let v = match self.last {
            Some(prev) => (theta_q - prev) / ts,
            None => 0.0,
        };
        self.last = Some(theta_q);
        v
    }
}
