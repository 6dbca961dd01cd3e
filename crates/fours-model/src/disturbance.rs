//! External disturbances F(t) acting on the payload (Eq. 2.18, 4.30).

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
