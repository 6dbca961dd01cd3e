//! The controller clock and its zero-order hold (Eq. 2.39–2.40, 2.51).

use crate::plant::positive;
use crate::ModelError;
use std::f64::consts::TAU;

/// Samples at t_n = n T_s and holds each sample until t_{n+1}:
/// ẋ1z(t) = ẋ1(n T_s) for n T_s ≤ t < (n+1) T_s (Eq. 2.40).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Sampler {
    /// Sampling period T_s [s].
    pub ts: f64,
}

impl Sampler {
    /// T_s = 2π / ω_s with ω_s = η_s ω0 (Eq. 2.51). η_s must be at least 2 (Nyquist, Eq. 2.41).
    pub fn from_eta_s(eta_s: f64, omega0: f64) -> Result<Self, ModelError> {
        if !(eta_s.is_finite() && eta_s >= 2.0) {
            return Err(ModelError::Range {
                field: "eta_s",
                value: eta_s,
                allowed: "a finite number >= 2",
            });
        }
        positive("omega0", omega0)?;
        Ok(Sampler {
            ts: Self::period(eta_s, omega0),
        })
    }

    /// A fixed period T_s [s], > 0 (a controller's clock, whatever the plant's ω0).
    pub fn from_period(ts: f64) -> Result<Self, ModelError> {
        positive("ts", ts)?;
        Ok(Sampler { ts })
    }

    /// The sampling period T_s = 2π / (η_s ω0) [s] (Eq. 2.51), unchecked.
    #[inline]
    pub fn period(eta_s: f64, omega0: f64) -> f64 {
        TAU / (eta_s * omega0)
    }

    /// The sampling instant t_n = n T_s [s], computed without accumulation.
    pub fn instant(&self, n: u64) -> f64 {
        n as f64 * self.ts
    }

    /// Number of whole sampling periods in [0, t_end].
    pub fn periods_in(&self, t_end: f64) -> u64 {
        (t_end / self.ts * (1.0 + 1e-12)).floor() as u64
    }
}
