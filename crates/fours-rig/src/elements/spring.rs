//! Spiral spring: a joint-torque element between two flanges (Eq. 4.3, 4.22, 4.23).

use crate::config::SpiralSpringConfig;

/// Spring torque M_k(u) [N·m] at deflection u [rad]: M_k = kθ u (Eq. 4.3), plus the housing
/// contact kc (|u| − u_c) sign(u) beyond u_c when configured.
pub fn torque(cfg: &SpiralSpringConfig, u: f64) -> f64 {
    let mut m = cfg.k * u;
    if let Some(h) = cfg.housing {
        let over = u.abs() - h.angle;
        if over > 0.0 {
            m += h.extra_k * over * u.signum();
        }
    }
    m
}

/// Potential energy V(u) = ∫ M_k du [J].
pub fn energy(cfg: &SpiralSpringConfig, u: f64) -> f64 {
    let mut v = 0.5 * cfg.k * u * u;
    if let Some(h) = cfg.housing {
        let over = u.abs() - h.angle;
        if over > 0.0 {
            v += 0.5 * h.extra_k * over * over;
        }
    }
    v
}

/// kθ = E b t³ / (12 l), l = π n (R_o + R_i) (Eq. 4.22): E [Pa], b, t, R_o, R_i [m], n turns.
pub fn stiffness_from_geometry(e: f64, b: f64, t: f64, n: f64, r_o: f64, r_i: f64) -> f64 {
    let l = std::f64::consts::PI * n * (r_o + r_i);
    e * b * t.powi(3) / (12.0 * l)
}

/// M_kmax = σ b t² / 6 (Eq. 4.23): yield strength σ [Pa], width b and thickness t [m].
pub fn max_torque(sigma: f64, b: f64, t: f64) -> f64 {
    sigma * b * t * t / 6.0
}
