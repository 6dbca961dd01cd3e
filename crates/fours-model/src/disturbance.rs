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

/// How a [`Table`] runs between its knots.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub enum Interpolation {
    /// The straight line between neighbouring knots.
    #[default]
    Linear,
    /// Each knot's value until the next knot (a zero-order hold).
    Hold,
}

/// A signal given at knots (t_k, y_k): a measured motor reference or base motion. Between
/// knots it is linear or held, before the first knot y_0, after the last y_last. Piecewise
/// linear, it is the output of the ramp exosystem ẏ = s, ṡ = 0 between knots, so the exact
/// engine solves it exactly and splits sampling periods at its knots.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// Knot times t_k [s], strictly increasing.
    pub t: Vec<f64>,
    /// Values y_k at the knots [N | m].
    pub y: Vec<f64>,
    pub interpolation: Interpolation,
}

impl Table {
    /// The index k of the segment [t_k, t_{k+1}) holding t (0 before the first knot's
    /// segment ends, the last knot's index from it on).
    fn segment(&self, t: f64) -> usize {
        self.t.partition_point(|&x| x <= t).saturating_sub(1)
    }

    /// y(t), right-continuous at the knots.
    pub fn value(&self, t: f64) -> f64 {
        let k = self.segment(t);
        if t <= self.t[0] || k + 1 == self.t.len() {
            return self.y[k];
        }
        self.y[k] + self.slope(t) * (t - self.t[k])
    }

    /// ẏ on the segment holding t (its right derivative) [N/s | m/s].
    pub fn slope(&self, t: f64) -> f64 {
        let k = self.segment(t);
        if self.interpolation == Interpolation::Hold || t < self.t[0] || k + 1 == self.t.len() {
            return 0.0;
        }
        (self.y[k + 1] - self.y[k]) / (self.t[k + 1] - self.t[k])
    }

    /// The first knot after t (+∞: none).
    pub fn next_knot(&self, t: f64) -> f64 {
        let i = self.t.partition_point(|&x| x <= t);
        self.t.get(i).copied().unwrap_or(f64::INFINITY)
    }

    pub fn validate(&self, field: &'static str) -> Result<(), ModelError> {
        if self.t.is_empty() || self.t.len() != self.y.len() {
            return Err(ModelError::Range {
                field,
                value: self.t.len() as f64,
                allowed: "knots with one value each, at least one",
            });
        }
        for (&t, &y) in self.t.iter().zip(&self.y) {
            finite(field, t)?;
            finite(field, y)?;
        }
        if let Some(w) = self.t.windows(2).find(|w| w[1] <= w[0]) {
            return Err(ModelError::Range {
                field,
                value: w[1],
                allowed: "knot times that increase",
            });
        }
        Ok(())
    }
}

/// F(t) = step(t) + Σ harmonics + table(t): none, step, harmonic, sums of harmonics and a
/// measured table are special cases.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Disturbance {
    pub step: Option<Step>,
    pub harmonics: Vec<Harmonic>,
    /// A forcing given at knots (`[disturbance] kind = "table"`).
    pub table: Option<Table>,
}

impl Disturbance {
    pub fn none() -> Self {
        Disturbance::default()
    }
    pub fn step(amplitude: f64, t_on: f64) -> Self {
        Disturbance {
            step: Some(Step { amplitude, t_on }),
            ..Default::default()
        }
    }
    pub fn harmonic(amplitude: f64, omega: f64) -> Self {
        Disturbance {
            harmonics: vec![Harmonic {
                amplitude,
                omega,
                phase: 0.0,
            }],
            ..Default::default()
        }
    }

    /// F(t) following a table.
    pub fn table(table: Table) -> Self {
        Disturbance {
            table: Some(table),
            ..Default::default()
        }
    }

    /// The step and the table at t: the slow part of F(t) the exact engine holds in its
    /// step and ramp states [N].
    pub fn level(&self, t: f64) -> f64 {
        self.step_level(t) + self.table.as_ref().map_or(0.0, |tb| tb.value(t))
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
        self.level(t)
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
        if let Some(tb) = &self.table {
            tb.validate("disturbance.table")?;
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
    /// A measured base displacement [m] added while the motion is on (`[base] kind =
    /// "table"`); at a held table's knots x0 jumps as at t_off.
    pub table: Option<Table>,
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
            table: None,
        }
    }

    /// x0(t) following a table of displacements.
    pub fn table(table: Table) -> Self {
        BaseMotion {
            offset: 0.0,
            harmonics: vec![],
            t_off: f64::INFINITY,
            table: Some(table),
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
            table: None,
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
            + self.table.as_ref().map_or(0.0, |tb| tb.value(t))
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
        self.table.as_ref().map_or(0.0, |tb| tb.slope(t))
            + self
                .harmonics
                .iter()
                .map(|h| h.amplitude * h.omega * (h.omega * t + h.phase).cos())
                .sum::<f64>()
    }

    pub fn validate(&self) -> Result<(), ModelError> {
        finite("base.offset", self.offset)?;
        for h in &self.harmonics {
            finite("base.amplitude", h.amplitude)?;
            non_negative("base.omega", h.omega)?;
            finite("base.phase", h.phase)?;
        }
        if let Some(tb) = &self.table {
            tb.validate("base.table")?;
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
