//! Quasi-static identification of stiffness and Coulomb friction (Sec. 4.4.1, Eq. 4.31–4.32).

/// A straight line y = slope x + intercept fitted by least squares.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Line {
    pub slope: f64,
    pub intercept: f64,
}

/// Ordinary least squares of y on x.
pub fn fit_line(points: &[(f64, f64)]) -> Option<Line> {
    let n = points.len() as f64;
    if points.len() < 2 {
        return None;
    }
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let (sxx, sxy) = points.iter().fold((0.0, 0.0), |(a, b), (x, y)| {
        (a + (x - mx).powi(2), b + (x - mx) * (y - my))
    });
    if sxx == 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    Some(Line {
        slope,
        intercept: my - slope * mx,
    })
}

/// Result of the regression of driving torque on angle, one line per direction.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct QuasiStatic {
    /// Line through the points moving in the positive direction (the upper line of 4.31).
    pub rising: Line,
    /// Line through the points moving in the negative direction (the lower line).
    pub falling: Line,
}

impl QuasiStatic {
    /// Fits both lines from samples (angle θ1, velocity θ̇1, torque M_d); samples at rest are
    /// left out, as they belong to neither direction.
    pub fn fit(samples: &[(f64, f64, f64)]) -> Option<Self> {
        let rising: Vec<(f64, f64)> = samples
            .iter()
            .filter(|s| s.1 > 0.0)
            .map(|s| (s.0, s.2))
            .collect();
        let falling: Vec<(f64, f64)> = samples
            .iter()
            .filter(|s| s.1 < 0.0)
            .map(|s| (s.0, s.2))
            .collect();
        Some(QuasiStatic {
            rising: fit_line(&rising)?,
            falling: fit_line(&falling)?,
        })
    }
    /// Stiffness: the mean slope, (0.1513 + 0.1489)/2 ≈ 0.15 N·m/rad in the thesis.
    pub fn stiffness(&self) -> f64 {
        0.5 * (self.rising.slope + self.falling.slope)
    }
    /// Coulomb torque: half the gap between the intercepts, (0.0109 + 0.0065)/2 = 0.0087 N·m.
    pub fn coulomb(&self) -> f64 {
        0.5 * (self.rising.intercept - self.falling.intercept)
    }
}

/// Identification that accounts for the sweep not being quite quasi-static: least squares of
/// M_d = kθ θ1 + J θ̈1 + d θ̇1 + M_fc sgn θ̇1 + b over the slipping samples, θ̈1 by central
/// differences of the sampled velocity. At the thesis's Ω = 0.11 rad/s the regression lines of
/// Eq. 4.31 are biased by the inertia ((Ω/ω0)² ≈ 1 %) and by the viscous torque (≈ 4 % of M_fc);
/// this fit separates them.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct DynamicFit {
    /// kθ [N·m/rad].
    pub stiffness: f64,
    /// J [kg·m²].
    pub inertia: f64,
    /// d [N·m·s/rad].
    pub viscous: f64,
    /// M_fc [N·m].
    pub coulomb: f64,
    /// Torque offset b [N·m].
    pub offset: f64,
}

impl DynamicFit {
    /// From samples (θ1, θ̇1, M_d) taken every `ts` seconds.
    pub fn fit(samples: &[(f64, f64, f64)], ts: f64) -> Option<Self> {
        let rows: Vec<[f64; 6]> = samples
            .windows(3)
            .filter(|w| w.iter().all(|s| s.1 != 0.0) && w[0].1.signum() == w[2].1.signum())
            .map(|w| {
                let (th, v, m) = w[1];
                [th, (w[2].1 - w[0].1) / (2.0 * ts), v, v.signum(), 1.0, m]
            })
            .collect();
        if rows.len() < 5 {
            return None;
        }
        let a = nalgebra::DMatrix::from_fn(rows.len(), 5, |r, c| rows[r][c]);
        let y = nalgebra::DVector::from_fn(rows.len(), |r, _| rows[r][5]);
        let x = a.svd(true, true).solve(&y, 1e-14).ok()?;
        Some(DynamicFit {
            stiffness: x[0],
            inertia: x[1],
            viscous: x[2],
            coulomb: x[3],
            offset: x[4],
        })
    }
}
