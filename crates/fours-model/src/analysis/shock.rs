//! Shock-isolation criteria of chapter 6 (Eq. 6.9, 6.10), computed on the fly from the
//! samples of a run with constant memory.

use super::metrics::WindowExtremes;

/// End of the shock window of Eq. 6.9, max{τ, T0} = τ · max{1, η_d} [s] (T0 = η_d τ, Eq. 6.7).
pub fn shock_window_end(tau: f64, t0: f64) -> f64 {
    tau.max(t0)
}

/// The n-th natural period after the shock, (n − 1) T0 + τ ≤ t ≤ n T0 + τ (Eq. 6.10) [s].
pub fn residual_window(tau: f64, t0: f64, n: u32) -> (f64, f64) {
    let n = n as f64;
    ((n - 1.0) * t0 + tau, n * t0 + tau)
}

/// The thesis's choice of n in Eq. 6.10 (Sec. 6.4.2).
pub const RESIDUAL_PERIOD: u32 = 10;

/// x_S,max and x_R,max of one run, fed with (t, x1) where x1 is the absolute payload
/// displacement; both criteria are scaled by the shock amplitude x̂0.
#[derive(Copy, Clone, Debug)]
pub struct ShockCriteria {
    /// Shock amplitude x̂0 [m].
    pub x_hat0: f64,
    shock: WindowExtremes,
    residual: WindowExtremes,
}

impl ShockCriteria {
    /// Shock amplitude x̂0 [m], duration τ [s], natural period T0 = 2π/ω0 [s], and n of
    /// Eq. 6.10 ([`RESIDUAL_PERIOD`] in the thesis).
    pub fn new(x_hat0: f64, tau: f64, t0: f64, n: u32) -> Self {
        let (r0, r1) = residual_window(tau, t0, n);
        ShockCriteria {
            x_hat0,
            shock: WindowExtremes::new(0.0, shock_window_end(tau, t0)),
            residual: WindowExtremes::new(r0, r1),
        }
    }

    /// The last instant either criterion needs [s].
    pub fn end(&self) -> f64 {
        self.shock.t1.max(self.residual.t1)
    }

    /// The end of the shock window of Eq. 6.9 [s].
    pub fn shock_end(&self) -> f64 {
        self.shock.t1
    }

    /// Feeds the payload displacement x1 [m] at time t [s].
    #[inline]
    pub fn push(&mut self, t: f64, x1: f64) {
        self.shock.push(t, x1);
        self.residual.push(t, x1);
    }

    /// Shock isolation criterion x_S,max / x̂0, x_S,max = max |x1| over
    /// 0 ≤ t ≤ τ · max{1, η_d} (Eq. 6.9). Below 1: isolation; above 1: amplification.
    pub fn shock_ratio(&self) -> f64 {
        self.shock.peak() / self.x_hat0
    }

    /// Residual vibration criterion x_R,max / x̂0, x_R,max = ½ (max x1 − min x1) over
    /// (n − 1) T0 + τ ≤ t ≤ n T0 + τ (Eq. 6.10).
    pub fn residual_ratio(&self) -> f64 {
        self.residual.half_range() / self.x_hat0
    }

    /// max |x1| / x̂0 over the window of Eq. 6.10 (the peak instead of the half range).
    pub fn residual_peak_ratio(&self) -> f64 {
        self.residual.peak() / self.x_hat0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_follow_eq_6_9_and_6_10() {
        // η_d = 4: T0 = 4 τ; η_d = 0.5: T0 = τ / 2.
        assert_eq!(shock_window_end(1.0, 4.0), 4.0);
        assert_eq!(shock_window_end(1.0, 0.5), 1.0);
        assert_eq!(residual_window(1.0, 0.5, 10), (5.5, 6.0));
        let mut c = ShockCriteria::new(2.0, 1.0, 0.5, 10);
        for (t, x) in [(0.5, -3.0), (1.0, 1.0), (1.1, 9.0), (5.6, 0.4), (5.9, -0.2)] {
            c.push(t, x);
        }
        assert_eq!(c.end(), 6.0);
        assert_eq!(c.shock_ratio(), 1.5);
        assert!((c.residual_ratio() - 0.15).abs() < 1e-15);
        assert_eq!(c.residual_peak_ratio(), 0.2);
    }
}
