//! A plant engine plugin: the ideal 4S (massless connection point, Sec. 2.2) whose springs
//! harden, F_i = k_i u (1 + β_i u²), as a spiral spring does when its coils close up (the
//! housing contact of Fig. 4.23, here smooth). The exact engine needs linear springs; this one
//! integrates each sampling period by RK4 and runs every law, metric and recording the same.
//!
//! With the connection point massless (Eq. 2.13–2.16 with m2 = 0):
//! - S = [1, 0]: x2 is held, m1 ẍ1 = F − F_1(x1 − x2);
//! - S = [0, 1]: u1 is held, m1 ẍ1 = F − F_2(x1 − u1);
//! - S = [1, 1]: the springs are in series, F_1(u1) = F_2(u2) with u1 + u2 = x1, and
//!   m1 ẍ1 = F − F_1(u1); entering it the connection point snaps to that balance and the
//!   potential energy it loses is booked as the clutch loss, as the exact engine does.
//!
//! Written against the public API only: a [`fours_model::Engine`], and a
//! [`fours::EnginePlugin`] for the scene's `[engine]` table.

use fours::{EngineContext, EnginePlugin};
use fours::{Key, KeyError, KeyKind, Keys};
use fours_model::Observation;
use fours_model::{Disturbance, EnergyBooks, Engine, ModelError, Sample, State, SwitchState};

/// A hardening spring: F(u) = k u (1 + β u²) [N], V(u) = ½ k u² + ¼ k β u⁴ [J].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Spring {
    /// k [N/m].
    pub k: f64,
    /// β [1/m²].
    pub beta: f64,
}

impl Spring {
    pub fn force(&self, u: f64) -> f64 {
        self.k * u * (1.0 + self.beta * u * u)
    }
    /// dF/du [N/m].
    pub fn stiffness(&self, u: f64) -> f64 {
        self.k * (1.0 + 3.0 * self.beta * u * u)
    }
    pub fn energy(&self, u: f64) -> f64 {
        0.5 * self.k * u * u * (1.0 + 0.5 * self.beta * u * u)
    }
}

/// The engine: state (x1, ẋ1, x2) at t_n, the held state and the books.
pub struct Hardening {
    m1: f64,
    springs: [Spring; 2],
    disturbance: Disturbance,
    ts: f64,
    substeps: u32,
    n: u64,
    active: SwitchState,
    x1: f64,
    v1: f64,
    x2: f64,
    /// u1 held while spring 1 is locked (S = [0, 1]).
    u1_held: f64,
    books: EnergyBooks,
}

impl Hardening {
    /// Starts at `initial` with S = [1, 0] until the law's first command, as the exact engine.
    pub fn new(
        m1: f64,
        springs: [Spring; 2],
        disturbance: Disturbance,
        ts: f64,
        substeps: u32,
        initial: State,
    ) -> Self {
        Hardening {
            m1,
            springs,
            disturbance,
            ts,
            substeps,
            n: 0,
            active: SwitchState::K1,
            x1: initial.x1,
            v1: initial.v1,
            x2: initial.x2,
            u1_held: initial.x1 - initial.x2,
            books: EnergyBooks::default(),
        }
    }

    fn t(&self) -> f64 {
        self.n as f64 * self.ts
    }

    /// The connection point at the series balance F_1(x1 − x2) = F_2(x2), by Newton from
    /// `guess` (the balance is monotone in x2: one root).
    fn balance(&self, x1: f64, guess: f64) -> f64 {
        let [s1, s2] = self.springs;
        let mut x2 = guess;
        for _ in 0..50 {
            let g = s1.force(x1 - x2) - s2.force(x2);
            let dx = g / (s1.stiffness(x1 - x2) + s2.stiffness(x2));
            x2 += dx;
            if dx.abs() <= 1e-15 * (1.0 + x2.abs()) {
                break;
            }
        }
        x2
    }

    /// x2 for the payload at x1 in the held state.
    fn connection(&self, x1: f64) -> f64 {
        match self.active {
            SwitchState::K1 => self.x2,
            SwitchState::K2 => x1 - self.u1_held,
            SwitchState::Both => self.balance(x1, self.x2),
        }
    }

    /// (ẋ1, ẍ1, Ẇ) at time t.
    fn rate(&self, t: f64, x1: f64, v1: f64) -> [f64; 3] {
        let f = self.disturbance.force(t);
        let x2 = self.connection(x1);
        let spring = match self.active {
            SwitchState::K2 => self.springs[1].force(x2),
            _ => self.springs[0].force(x1 - x2),
        };
        [v1, (f - spring) / self.m1, f * v1]
    }

    fn potential(&self) -> f64 {
        self.springs[0].energy(self.x1 - self.x2) + self.springs[1].energy(self.x2)
    }
}

impl Engine for Hardening {
    fn observe(&self) -> Observation {
        Observation {
            n: self.n,
            t: self.t(),
            x1: self.x1,
            v1: self.v1,
            x2: self.x2,
            // No base motion: x0 = ẋ0 = 0.
            ..Observation::default()
        }
    }

    fn sample(&self) -> Sample {
        let (u1, u2) = (self.x1 - self.x2, self.x2);
        let spring_force = match self.active {
            SwitchState::K2 => self.springs[1].force(u2),
            _ => self.springs[0].force(u1),
        };
        Sample {
            n: self.n,
            t: self.t(),
            state: State {
                x1: self.x1,
                v1: self.v1,
                x2: self.x2,
            },
            u1,
            u2,
            force: self.disturbance.force(self.t()),
            spring_force,
            kinetic: 0.5 * self.m1 * self.v1 * self.v1,
            spring1: self.springs[0].energy(u1),
            spring2: self.springs[1].energy(u2),
            books: self.books,
            ..Default::default()
        }
    }

    fn step(&mut self, command: SwitchState) -> Result<(), ModelError> {
        if command != self.active {
            self.active = command;
            match command {
                SwitchState::K2 => self.u1_held = self.x1 - self.x2,
                SwitchState::Both => {
                    let before = self.potential();
                    self.x2 = self.balance(self.x1, self.x2);
                    self.books.clutch += before - self.potential();
                }
                SwitchState::K1 => {}
            }
        }
        let h = self.ts / self.substeps as f64;
        let (mut x, mut v, mut w) = (self.x1, self.v1, 0.0);
        let t0 = self.t();
        for i in 0..self.substeps {
            let t = t0 + i as f64 * h;
            let k1 = self.rate(t, x, v);
            let k2 = self.rate(t + 0.5 * h, x + 0.5 * h * k1[0], v + 0.5 * h * k1[1]);
            let k3 = self.rate(t + 0.5 * h, x + 0.5 * h * k2[0], v + 0.5 * h * k2[1]);
            let k4 = self.rate(t + h, x + h * k3[0], v + h * k3[1]);
            x += h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]);
            v += h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]);
            w += h / 6.0 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]);
        }
        self.x2 = self.connection(x);
        self.x1 = x;
        self.v1 = v;
        self.books.work_disturbance += w;
        self.n += 1;
        if !(x.is_finite() && v.is_finite() && self.x2.is_finite()) {
            return Err(ModelError::Diverged {
                t: self.t(),
                x1: x,
                v1: v,
                x2: self.x2,
            });
        }
        Ok(())
    }
}

/// `[engine] kind = "hardening_springs"`, keys beta1, beta2, substeps.
pub struct HardeningPlugin;

const BETA: KeyKind = KeyKind::Number {
    ok: |b| b >= 0.0,
    allowed: "a finite number >= 0",
};

impl EnginePlugin for HardeningPlugin {
    fn name(&self) -> &'static str {
        "hardening_springs"
    }
    fn summary(&self) -> &'static str {
        "the ideal 4S with springs F = k u (1 + beta u^2), RK4 per sampling period (plugins/hardening-springs)"
    }
    fn keys(&self) -> &'static [Key] {
        const KEYS: &[Key] = &[
            Key {
                name: "beta1",
                doc: "beta of spring 1 [1/m² | 1/rad²], >= 0 (default 0)",
                required: false,
                kind: BETA,
            },
            Key {
                name: "beta2",
                doc: "beta of spring 2 [1/m² | 1/rad²], >= 0 (default 0)",
                required: false,
                kind: BETA,
            },
            Key {
                name: "substeps",
                doc: "RK4 steps per sampling period, a whole number 1..=10000 (default 16)",
                required: false,
                kind: KeyKind::Number {
                    ok: |n| (1.0..=1e4).contains(&n) && n.fract() == 0.0,
                    allowed: "a whole number from 1 to 10000",
                },
            },
        ];
        KEYS
    }
    fn build(&self, keys: &Keys, ctx: &EngineContext) -> Result<Box<dyn Engine>, KeyError> {
        let p = ctx.plant;
        for (key, v) in [
            ("plant.m2", p.m2),
            ("plant.damping_ratio1", p.d1),
            ("plant.damping_ratio2", p.d2),
            ("plant.coulomb1", p.coulomb1),
            ("plant.coulomb2", p.coulomb2),
        ] {
            if v != 0.0 {
                return Err(KeyError {
                    key: key.into(),
                    message: format!(
                        "{v}: engine hardening_springs models the ideal 4S, allowed 0"
                    ),
                });
            }
        }
        if ctx.base.is_some() {
            return Err(KeyError {
                key: "kind".into(),
                message: "engine hardening_springs has no base excitation: remove [base]".into(),
            });
        }
        let spring = |k, beta: &str| Spring {
            k,
            beta: keys.number(beta).unwrap_or(0.0),
        };
        Ok(Box::new(Hardening::new(
            p.m1,
            [spring(p.k1, "beta1"), spring(p.k2, "beta2")],
            ctx.disturbance.clone(),
            ctx.ts,
            keys.number("substeps").unwrap_or(16.0) as u32,
            ctx.initial,
        )))
    }
}

#[cfg(test)]
mod tests;
