//! External disturbances: forces F(t) acting on the payload (Eq. 2.18, 4.30) and the base
//! motion x0(t) of chapter 6 (Eq. 6.5, 6.6).

use crate::plant::non_negative;
use crate::ModelError;

/// One harmonic F̂ sin(Ω t + φ) (Eq. 2.18).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Harmonic {
    /// Amplitude F̂ [N].
    pub amplitude: f64,
    /// Angular frequency Ω [rad/s] (Ω = η_d ω0, Eq. 2.22).
    pub omega: f64,
    /// Phase φ [rad].
    pub phase: f64,
}

/// A step F0 switched on at t_on.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Step {
    /// Level F0 [N].
    pub amplitude: f64,
    /// Switch-on time t_on [s].
    pub t_on: f64,
}

/// F(t) = step(t) + Σ harmonics: none, step, harmonic and sums of harmonics are special cases.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Disturbance {
    pub step: Option<Step>,
    pub harmonics: Vec<Harmonic>,
}

impl Disturbance {
    pub fn none() -> Self {
        Disturbance::default()
    }
    pub fn step(amplitude: f64, t_on: f64) -> Self {
        Disturbance {
            step: Some(Step { amplitude, t_on }),
            harmonics: vec![],
        }
    }
    pub fn harmonic(amplitude: f64, omega: f64) -> Self {
        Disturbance {
            step: None,
            harmonics: vec![Harmonic {
                amplitude,
                omega,
                phase: 0.0,
            }],
        }
    }

    /// The step level at time t (the step is on from t_on inclusive).
    pub fn step_level(&self, t: f64) -> f64 {
        match self.step {
            Some(s) if t >= s.t_on => s.amplitude,
            _ => 0.0,
        }
    }

    /// F(t) [N].
    pub fn force(&self, t: f64) -> f64 {
        self.step_level(t)
            + self
                .harmonics
                .iter()
                .map(|h| h.amplitude * (h.omega * t + h.phase).sin())
                .sum::<f64>()
    }

    pub fn validate(&self) -> Result<(), ModelError> {
        if let Some(s) = self.step {
            finite("disturbance.amplitude", s.amplitude)?;
            non_negative("disturbance.t_on", s.t_on)?;
        }
        for h in &self.harmonics {
            finite("disturbance.amplitude", h.amplitude)?;
            non_negative("disturbance.omega", h.omega)?;
            finite("disturbance.phase", h.phase)?;
        }
        Ok(())
    }
}

pub(crate) fn finite(field: &'static str, v: f64) -> Result<(), ModelError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ModelError::Range {
            field,
            value: v,
            allowed: "a finite number",
        })
    }
}

/// A prescribed base displacement x0(t) (Fig. 6.1): a constant plus harmonics while
/// t < `t_off`, x0 = 0 from `t_off` on. The harmonic base of Eq. 6.5 and the versine shock of
/// Eq. 6.6 are special cases. It enters the plant through the deformations of Eq. 6.4,
/// u1 = x1 − x2 and u2 = x2 − x0; the damper acts on the relative velocity ẋ1 − ẋ0.
#[derive(Clone, Debug, PartialEq)]
pub struct BaseMotion {
    /// Constant part c0 [m] while the motion is on.
    pub offset: f64,
    /// Harmonics x̂_j sin(Ω_j t + φ_j); `amplitude` in m.
    pub harmonics: Vec<Harmonic>,
    /// Switch-off time t_off [s] (+∞: never). A breakpoint inside a sampling period is
    /// handled exactly; if x0 jumps there, the active deformation jumps with it.
    pub t_off: f64,
}

impl BaseMotion {
    /// x0 = x̂0 sin Ω t (Eq. 6.5).
    pub fn harmonic(amplitude: f64, omega: f64) -> Self {
        BaseMotion {
            offset: 0.0,
            harmonics: vec![Harmonic {
                amplitude,
                omega,
                phase: 0.0,
            }],
            t_off: f64::INFINITY,
        }
    }

    /// The versine shock x0 = x̂0/2 (1 − cos 2πt/τ) for 0 ≤ t ≤ τ, 0 after (Eq. 6.6), with
    /// Ω = 2π/τ; τ/T0 = 1/η_d (Eq. 6.7).
    pub fn versine(amplitude: f64, tau: f64) -> Self {
        BaseMotion {
            offset: 0.5 * amplitude,
            harmonics: vec![Harmonic {
                amplitude: 0.5 * amplitude,
                omega: std::f64::consts::TAU / tau,
                // sin(Ωt − π/2) = −cos Ωt
                phase: -std::f64::consts::FRAC_PI_2,
            }],
            t_off: tau,
        }
    }

    /// Whether the motion is on at t (on for t < t_off).
    pub fn is_on(&self, t: f64) -> bool {
        t < self.t_off
    }

    /// x0(t) [m].
    pub fn displacement(&self, t: f64) -> f64 {
        if !self.is_on(t) {
            return 0.0;
        }
        self.offset
            + self
                .harmonics
                .iter()
                .map(|h| h.amplitude * (h.omega * t + h.phase).sin())
                .sum::<f64>()
    }

    /// ẋ0(t) [m/s].
    pub fn velocity(&self, t: f64) -> f64 {
        if !self.is_on(t) {
            return 0.0;
        }
        self.harmonics
            .iter()
            .map(|h| h.amplitude * h.omega * (h.omega * t + h.phase).cos())
            .sum()
    }

    pub fn validate(&self) -> Result<(), ModelError> {
        finite("base.offset", self.offset)?;
        for h in &self.harmonics {
            finite("base.amplitude", h.amplitude)?;
            non_negative("base.omega", h.omega)?;
            finite("base.phase", h.phase)?;
        }
        if self.t_off.is_nan() || self.t_off < 0.0 {
            return Err(ModelError::Range {
                field: "base.t_off",
                value: self.t_off,
                allowed: "a number >= 0 or +inf",
            });
        }
        Ok(())
    }
}
