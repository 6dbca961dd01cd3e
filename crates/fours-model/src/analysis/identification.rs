//! Quasi-static identification of stiffness and Coulomb friction (Sec. 4.4.1, Eq. 4.31–4.32).

/// A straight line y = slope x + intercept fitted by least squares.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Line {
    pub slope: f64,
    pub intercept: f64,
}

/// Running sums of an ordinary least-squares line of y on x, constant memory.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct LineSums {
    n: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
}

impl LineSums {
    pub fn push(&mut self, x: f64, y: f64) {
        self.n += 1.0;
        self.sx += x;
        self.sy += y;
        self.sxx += x * x;
        self.sxy += x * y;
    }

    /// The line, if there are two distinct x.
    pub fn line(&self) -> Option<Line> {
        if self.n < 2.0 {
            return None;
        }
        let (mx, my) = (self.sx / self.n, self.sy / self.n);
        let sxx = self.sxx - self.n * mx * mx;
        if sxx <= 1e-14 * self.sxx.max(f64::MIN_POSITIVE) {
            return None;
        }
        let slope = (self.sxy - self.n * mx * my) / sxx;
        Some(Line {
            slope,
            intercept: my - slope * mx,
        })
    }
}

/// Ordinary least squares of y on x.
pub fn fit_line(points: &[(f64, f64)]) -> Option<Line> {
    let mut sums = LineSums::default();
    for &(x, y) in points {
        sums.push(x, y);
    }
    sums.line()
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
    /// Fits both lines from samples (angle θ1, velocity θ̇1, torque M_d); samples at rest
    /// (θ̇1 = 0) are left out, as they belong to neither direction.
    pub fn fit(samples: &[(f64, f64, f64)]) -> Option<Self> {
        let mut sweep = Sweep::new(1.0, 0.0);
        samples.iter().for_each(|&(th, v, m)| sweep.push(th, v, m));
        sweep.lines()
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
    /// From samples (θ1, θ̇1, M_d) taken every `ts` seconds, θ̇1 = 0 at rest.
    pub fn fit(samples: &[(f64, f64, f64)], ts: f64) -> Option<Self> {
        let mut sweep = Sweep::new(ts, 0.0);
        samples.iter().for_each(|&(th, v, m)| sweep.push(th, v, m));
        sweep.dynamic()
    }
}

/// Both identifications of a sweep sampled every T_s, on the fly with constant memory: the
/// regression lines of Eq. 4.31 ([`QuasiStatic`]) and the [`DynamicFit`] by its normal
/// equations. A sample whose |θ̇1| is below `at_rest` [rad/s] counts as at rest (a simulated
/// stick creeps through a solver's compliance; a measured one through encoder noise).
#[derive(Clone, Debug)]
pub struct Sweep {
    ts: f64,
    at_rest: f64,
    rising: LineSums,
    falling: LineSums,
    /// Normal equations AᵀA x = Aᵀy of the dynamic fit over its rows (θ1, θ̈1, θ̇1, sgn θ̇1, 1).
    ata: nalgebra::SMatrix<f64, 5, 5>,
    aty: nalgebra::SVector<f64, 5>,
    rows: usize,
    /// The two samples before the newest: the central difference needs both neighbours.
    last: [Option<(f64, f64, f64)>; 2],
}

impl Sweep {
    pub fn new(ts: f64, at_rest: f64) -> Self {
        Sweep {
            ts,
            at_rest,
            rising: LineSums::default(),
            falling: LineSums::default(),
            ata: nalgebra::SMatrix::zeros(),
            aty: nalgebra::SVector::zeros(),
            rows: 0,
            last: [None, None],
        }
    }

    /// One sample: angle θ1 [rad], velocity θ̇1 [rad/s], driving torque M_d [N·m].
    pub fn push(&mut self, theta: f64, omega: f64, torque: f64) {
        let v = if omega.abs() <= self.at_rest {
            0.0
        } else {
            omega
        };
        if v > 0.0 {
            self.rising.push(theta, torque);
        } else if v < 0.0 {
            self.falling.push(theta, torque);
        }
        // The middle sample of three slipping ones in one direction gets a row, θ̈1 by the
        // central difference of its neighbours' velocities.
        if let [Some(a), Some(b)] = self.last {
            if a.1 != 0.0 && b.1 != 0.0 && v != 0.0 && a.1.signum() == v.signum() {
                let (th, w, m) = b;
                let row = nalgebra::SVector::<f64, 5>::from([
                    th,
                    (v - a.1) / (2.0 * self.ts),
                    w,
                    w.signum(),
                    1.0,
                ]);
                self.ata += row * row.transpose();
                self.aty += row * m;
                self.rows += 1;
            }
        }
        self.last = [self.last[1], Some((theta, v, torque))];
    }

    /// The regression lines of Eq. 4.31, once both directions have two samples.
    pub fn lines(&self) -> Option<QuasiStatic> {
        Some(QuasiStatic {
            rising: self.rising.line()?,
            falling: self.falling.line()?,
        })
    }

    /// The dynamic fit, once it has five rows and they determine it.
    pub fn dynamic(&self) -> Option<DynamicFit> {
        if self.rows < 5 {
            return None;
        }
        // Columns of very different size (θ̈1 ≈ 1e-2, sgn = 1): scale them before solving.
        let d = nalgebra::SVector::<f64, 5>::from_fn(|i, _| {
            self.ata[(i, i)].sqrt().max(f64::MIN_POSITIVE)
        });
        let scaled =
            nalgebra::SMatrix::<f64, 5, 5>::from_fn(|i, j| self.ata[(i, j)] / (d[i] * d[j]));
        let rhs = self.aty.component_div(&d);
        let x = scaled.cholesky()?.solve(&rhs).component_div(&d);
        Some(DynamicFit {
            stiffness: x[0],
            inertia: x[1],
            viscous: x[2],
            coulomb: x[3],
            offset: x[4],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// θ1 = A sin(Ω t) + a sin(ω t), a sweep with ringing (on one sinusoid θ̈1 ∝ θ1, and J is
    /// not separable from kθ), sampled every `ts`; M_d from the dynamic fit's own model.
    fn sweep(ts: f64, k: f64, j: f64, d: f64, fc: f64, b: f64) -> Sweep {
        let [(a1, w1), (a2, w2)] = [(0.5, 0.11), (0.02, 1.1)];
        let mut s = Sweep::new(ts, 0.0);
        for n in 0..(3.0 * std::f64::consts::TAU / w1 / ts) as usize {
            let t = n as f64 * ts;
            let th = a1 * (w1 * t).sin() + a2 * (w2 * t).sin();
            let v = a1 * w1 * (w1 * t).cos() + a2 * w2 * (w2 * t).cos();
            let acc = -a1 * w1 * w1 * (w1 * t).sin() - a2 * w2 * w2 * (w2 * t).sin();
            s.push(th, v, k * th + j * acc + d * v + fc * v.signum() + b);
        }
        s
    }

    #[test]
    fn lines_are_exact_on_a_static_hysteresis() {
        let mut s = Sweep::new(0.05645, 0.0);
        for n in 0..3037 {
            let t = n as f64 * 0.05645;
            let (th, v) = (0.5 * (0.11 * t).sin(), (0.11 * t).cos());
            s.push(th, v, 0.15 * th + 0.0087 * v.signum() + 0.002);
        }
        let q = s.lines().unwrap();
        assert!((q.stiffness() - 0.15).abs() < 1e-12, "{q:?}");
        assert!((q.coulomb() - 0.0087).abs() < 1e-12, "{q:?}");
    }

    /// The central difference errs by (ω T_s)²/6 ≈ 2e-5 of the ringing's θ̈1 at T_s = 10 ms.
    #[test]
    fn dynamic_fit_recovers_every_term_of_its_model() {
        let f = sweep(0.01, 0.15, 0.121, 0.0062, 0.0087, 0.002)
            .dynamic()
            .unwrap();
        for (got, want) in [
            (f.stiffness, 0.15),
            (f.inertia, 0.121),
            (f.viscous, 0.0062),
            (f.coulomb, 0.0087),
            (f.offset, 0.002),
        ] {
            assert!((got / want - 1.0).abs() < 1e-4, "{f:?}");
        }
    }

    #[test]
    fn one_direction_gives_no_lines_and_no_fit() {
        let mut s = Sweep::new(0.05, 0.0);
        (0..100).for_each(|n| s.push(n as f64 * 0.01, 0.2, 0.1));
        assert!(s.lines().is_none() && s.dynamic().is_none());
    }
}
