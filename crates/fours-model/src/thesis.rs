//! The thesis's tables and its time scales, each in one place: every crate reads them here.

use std::f64::consts::TAU;

/// The natural period T0 = 2π/ω0 [s] of a natural frequency ω0 [rad/s] (Eq. 2.21).
#[inline]
pub fn natural_period(omega0: f64) -> f64 {
    TAU / omega0
}

/// The versine shock's duration τ = T0/η_d [s] (Eq. 6.7), T0 [s] the natural period.
#[inline]
pub fn shock_duration(t0: f64, eta_d: f64) -> f64 {
    t0 / eta_d
}

/// The stiffness k1 = m1 (2π/T0)² [N/m | N·m/rad] that gives mass m1 [kg | kg·m²] the
/// natural period T0 = η_d τ [s] (Eq. 6.7 at constant τ, as chapter 6 varies η_d).
#[inline]
pub fn stiffness_for_period(m1: f64, t0: f64) -> f64 {
    m1 * (TAU / t0).powi(2)
}

/// Table 4.1: the rotary rig's design figures (and Sec. 4.3.1's clutch design point).
pub mod table_4_1 {
    /// Plate inertia J1 [kg·m²].
    pub const J1: f64 = 0.121;
    /// Shaft inertia J2 [kg·m²].
    pub const J2: f64 = 0.008;
    /// Bearing friction M_b [N·m].
    pub const BEARING_FRICTION: f64 = 0.008;
    /// Maximum acceptable spring torque M_kmax [N·m] (Eq. 4.23).
    pub const M_KMAX: f64 = 0.677;
    /// Clamping torque M_c of a seated clutch [N·m] (Eq. 4.15).
    pub const CLAMPING_TORQUE: f64 = 1.85;
    /// Maximum motor torque M_dmax [N·m].
    pub const M_DMAX: f64 = 0.1;
    /// The clutches' working air gap δ [m] (Sec. 4.3.1).
    pub const AIR_GAP: f64 = 0.6e-3;
    /// The magnet force the clutch is designed for at 1 A across [`AIR_GAP`] [N] (Eq. 4.21).
    pub const DESIGN_FORCE: f64 = 35.0;
}

/// Table 4.2: the identified spiral springs' stiffnesses kθ1, kθ2 [N·m/rad]; the friction
/// per subsystem is [`crate::SubsystemFriction::TABLE_4_2`].
pub mod table_4_2 {
    pub const K1: f64 = 0.15;
    pub const K2: f64 = 0.156;
}
