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
