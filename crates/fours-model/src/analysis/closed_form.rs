//! Closed-form results of chapters 2 and 3.

use std::f64::consts::{PI, TAU};

/// Equivalent stiffness ratio under regular switching, k_eq/k = 2 D² − 2 D + 1 (Eq. 2.34).
pub fn equivalent_stiffness_ratio(d_k1: f64) -> f64 {
    2.0 * d_k1 * d_k1 - 2.0 * d_k1 + 1.0
}

/// Equivalent natural frequency ω_eq = ω0 √(2 D² − 2 D + 1) [rad/s] (Eq. 2.35).
pub fn equivalent_frequency(omega0: f64, d_k1: f64) -> f64 {
    omega0 * equivalent_stiffness_ratio(d_k1).sqrt()
}

/// Amplitudes of the passive undamped m1–k system from rest under F̂ sin(η_d ω0 t)
/// (Eq. 2.52): the free part x̂1h = F̂/k · η_d/(1 − η_d²) and the forced part
/// x̂1p = F̂/k · 1/(1 − η_d²) [m].
pub fn passive_amplitudes(f_hat: f64, k: f64, eta_d: f64) -> (f64, f64) {
    let r = 1.0 - eta_d * eta_d;
    (f_hat / k * eta_d / r, f_hat / k / r)
}

/// Bound on the passive displacement, |x̂1h| + |x̂1p| [m] (≈ 11 cm for Table 2.3).
pub fn passive_amplitude(f_hat: f64, k: f64, eta_d: f64) -> f64 {
    let (h, p) = passive_amplitudes(f_hat, k, eta_d);
    h.abs() + p.abs()
}

/// The common factor of Eq. 3.32–3.34, (1 + cos(2π/η_s)) / sin(2π/η_s) = cot(π/η_s).
fn chatter_factor(eta_s: f64) -> f64 {
    let a = TAU / eta_s;
    (1.0 + a.cos()) / a.sin()
}

/// Energy-harvesting limit |u2,critical| [m] for a general initial state (Eq. 3.32).
/// As printed, the first term x10²/(4 ω0 ẋ10) is not dimensionally homogeneous; it is the
/// thesis's value for its ω0 = 1 rad/s (96.951 m for x10 = 0.2 m, ẋ10 = 0.35 m/s).
pub fn harvest_limit(
    x10: f64,
    v10: f64,
    f_hat: f64,
    k: f64,
    omega0: f64,
    eta_d: f64,
    eta_s: f64,
) -> f64 {
    chatter_factor(eta_s)
        * (x10 * x10 / (4.0 * omega0 * v10)
            + v10 / (2.0 * omega0)
            + eta_d * f_hat / (k * (eta_d * eta_d - 1.0)))
}

/// The bound of Eq. 3.33 with ω_eq/ω0 = √2/2 (Eq. 3.16) [m].
pub fn harvest_limit_bound(x10: f64, f_hat: f64, k: f64, eta_d: f64, eta_s: f64) -> f64 {
    chatter_factor(eta_s)
        * (0.5f64.sqrt() * x10.abs() + eta_d * f_hat / (k * (eta_d * eta_d - 1.0)))
}

/// The limit from rest (Eq. 3.34) [m]: 32.1524 m for Table 3.1.
pub fn harvest_limit_from_rest(f_hat: f64, k: f64, eta_d: f64, eta_s: f64) -> f64 {
    chatter_factor(eta_s) * eta_d / (eta_d * eta_d - 1.0) * f_hat / k
}

/// The steady chattering solution of Sec. 3.3 (Eq. 3.17–3.28): beyond the harvesting limit
/// the 4S switches at every sample and x1 is the sum of a free response at ω_eq, the
/// forced response and the periodic chattering of period 2 T_s.
#[derive(Copy, Clone, Debug)]
pub struct SteadyChattering {
    pub omega0: f64,
    pub omega_eq: f64,
    pub eta_d: f64,
    pub ts: f64,
    /// Stored deformation u1s = −u2s [m].
    pub u1s: f64,
    pub k1: f64,
    pub k2: f64,
    pub k1h: f64,
    pub k2h: f64,
    pub k1f: f64,
}

impl SteadyChattering {
    /// From the initial state (x10, ẋ10, x20 = u2s) of Eq. 3.27 and the disturbance
    /// F̂ sin(η_d ω0 t) acting on m1–k, sampled at η_s.
    // The thesis's parameters of Eq. 3.27 and the disturbance, each by its own name.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        x10: f64,
        v10: f64,
        x20: f64,
        f_hat: f64,
        m1: f64,
        k: f64,
        eta_d: f64,
        eta_s: f64,
    ) -> Self {
        let omega0 = (k / m1).sqrt();
        let omega_eq = omega0 * 0.5f64.sqrt(); // Eq. 3.16
        let ts = TAU / (eta_s * omega0);
        let u1s = -x20;
        let th = omega0 * ts;
        let k1 = u1s; // Eq. 3.23
        let k2 = th.sin() / (1.0 + th.cos()) * u1s; // Eq. 3.23
        let k1f = 2.0 * f_hat / (k * (1.0 - 2.0 * eta_d * eta_d)); // Eq. 3.25
        let k1h = x10; // Eq. 3.28
        let k2h = v10 / omega_eq - omega0 * eta_d / omega_eq * k1f - omega0 / omega_eq * k2; // Eq. 3.28
        SteadyChattering {
            omega0,
            omega_eq,
            eta_d,
            ts,
            u1s,
            k1,
            k2,
            k1h,
            k2h,
            k1f,
        }
    }

    /// The periodic chattering part x_1Fp,chat,p (Eq. 3.18–3.20), τ ∈ [0, 2 T_s).
    pub fn chattering(&self, tau: f64) -> f64 {
        let tau = tau.rem_euclid(2.0 * self.ts);
        let w = self.omega0;
        if tau < self.ts {
            self.k1 * (w * tau).cos() + self.k2 * (w * tau).sin() - self.u1s // Eq. 3.19, u2s = −u1s
        } else {
            let r = tau - self.ts;
            -self.k1 * (w * r).cos() - self.k2 * (w * r).sin() + self.u1s // Eq. 3.20, K3 = −K1, K4 = −K2
        }
    }

    /// x1(t) of Eq. 3.26 [m] with t_sw,2j = 0.
    pub fn x1(&self, t: f64) -> f64 {
        let we = self.omega_eq * t;
        self.k1h * we.cos()
            + self.k2h * we.sin()
            + self.k1f * (self.eta_d * self.omega0 * t).sin()
            + self.chattering(t)
    }

    /// Velocity amplitudes of Eq. 3.30–3.31: (chattering x̂1Fp, free x̂1h, forced x̂1F).
    /// The necessary condition for the steady state is x̂1Fp > x̂1h + x̂1F (Eq. 3.31).
    pub fn velocity_amplitudes(&self) -> (f64, f64, f64) {
        (
            self.omega0 * self.k2,
            self.omega_eq * self.k1h.hypot(self.k2h),
            self.eta_d * self.omega0 * self.k1f.abs(),
        )
    }
}

/// Damped natural period of m–k–d, T_d = 2π / (ω √(1 − D²)) [s].
pub fn damped_period(mass: f64, stiffness: f64, damping_ratio: f64) -> f64 {
    2.0 * PI / ((stiffness / mass).sqrt() * (1.0 - damping_ratio * damping_ratio).sqrt())
}
