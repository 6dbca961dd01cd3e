//! The Parallel Stiffness Switch System (PSSS, Fig. 2.2, Eq. 2.4, Sec. 6.3.1), the
//! semi-active system chapter 6 compares the 4S with, under the same base motion x0(t).
//!
//! Spring k − Δk joins the payload to the base for good. Spring Δk has its base end on the
//! base; with the switch s closed its other end is clamped to the payload at its current
//! deformation y, so ẏ = ẋ1 − ẋ0 (k_eff = k); with s open it is released onto the damper
//! Δd, which relaxes it, Δd ẏ = −Δk y (k_eff = k − Δk, Fig. 2.2(b)). With z = x1 − x0:
//!
//! - closed: m1 ẍ1 = −(k − Δk) z − Δk y = −k (z − κ c), c = z − y constant while closed;
//! - open: m1 ẍ1 = −(k − Δk) z, and y(t) = y(t_a) e^{−Δk (t − t_a)/Δd}.
//!
//! Both are the oscillator of [`crate::linear`] with the base as exosystem: stiffness k on
//! u = z − κ c, or k − Δk on u = z. The base's work is that oscillator's Van Loan integral
//! (k u = (k − Δk) z + Δk y when closed); the damper's loss over an open stretch is the drop
//! of ½ Δk y². Switching moves no spring end, so it costs no energy.

use crate::disturbance::BaseMotion;
use crate::linear::{self, Exo, Propagator, ONE, U, V};
use crate::plant::{non_negative, positive, Oscillator};
use crate::ModelError;

/// Parameters of the PSSS (Table 6.2), SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct Psss {
    /// Payload mass m1 [kg].
    pub m1: f64,
    /// Stiffness with s closed, k = (k − Δk) + Δk [N/m].
    pub k: f64,
    /// κ = Δk / k [-], 0 < κ < 1 (Table 6.2: 0.5).
    pub kappa: f64,
    /// Damper Δd of the released spring [N·s/m], ≥ 0 (Table 6.2: 1); 0 relaxes it at once.
    pub delta_d: f64,
}

impl Psss {
    /// Table 6.2: κ = 0.5, Δd = 1 N·s/m.
    pub fn table_6_2(m1: f64, k: f64) -> Self {
        Psss {
            m1,
            k,
            kappa: 0.5,
            delta_d: 1.0,
        }
    }

    /// The switched stiffness Δk = κ k [N/m].
    pub fn delta_k(&self) -> f64 {
        self.kappa * self.k
    }

    /// ω0 = √(k/m1) [rad/s], the frequency η_d and η_s refer to (Eq. 6.7, 2.51).
    pub fn omega0(&self) -> f64 {
        (self.k / self.m1).sqrt()
    }

    /// The stiffness acting on the payload, k_eff = k (s closed) or k − Δk (Eq. 2.4) [N/m].
    pub fn k_eff(&self, closed: bool) -> f64 {
        if closed {
            self.k
        } else {
            self.k - self.delta_k()
        }
    }

    pub fn validate(&self) -> Result<(), ModelError> {
        positive("m1", self.m1)?;
        positive("k", self.k)?;
        if !(self.kappa > 0.0 && self.kappa < 1.0) {
            return Err(ModelError::Range {
                field: "kappa",
                value: self.kappa,
                allowed: "0 < kappa < 1",
            });
        }
        non_negative("delta_d", self.delta_d)
    }

    /// The payload oscillator with s closed or open.
    fn oscillator(&self, closed: bool) -> Oscillator {
        Oscillator {
            mass: self.m1,
            damping: 0.0,
            stiffness: self.k_eff(closed),
            coulomb: 0.0,
        }
    }
}

/// When the switch s is closed.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum PsssLaw {
    /// The open loop of [19]: s open (k − Δk) for t < `t_close`, closed (k) from then on; the
    /// switch acts exactly at `t_close`, inside a sampling period if need be. Chapter 6 closes
    /// it at the end of the shock, t_close = τ.
    OpenLoop { t_close: f64 },
    /// The closed loop of Eq. 2.4, k_eff = k if z ż > 0, else k − Δk, with the relative
    /// z = x1 − x0: Eq. 2.4 comes from dU/dt of the springs, whose deformation under base
    /// motion is x1 − x0 (the thesis does not say which x1 it means in chapter 6). Like the
    /// 4S laws it is sampled at t_n = n T_s and held over the period (zero-order hold,
    /// Eq. 2.39–2.40), at the 4S's η_s of Table 6.2.
    ClosedLoop,
}

impl PsssLaw {
    /// Eq. 2.4: whether s is closed after a sample of z = x1 − x0 and ż = ẋ1 − ẋ0.
    pub fn closes(z: f64, z_dot: f64) -> bool {
        z * z_dot > 0.0
    }
}

/// The PSSS state (x1, ẋ1, y) [m, m/s, m].
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct PsssState {
    /// Absolute payload displacement x1 [m].
    pub x1: f64,
    /// Absolute payload velocity ẋ1 [m/s].
    pub v1: f64,
    /// Deformation y of the switched spring Δk, measured from the base [m].
    pub y: f64,
}

/// The PSSS's books since t = 0 [J].
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct PsssBooks {
    /// Work of the base, −∫ ((k − Δk) z + s Δk y) ẋ0 dt.
    pub work_base: f64,
    /// Heat in the damper, ∫ Δd ẏ² dt over the open stretches.
    pub damper: f64,
}

/// Everything the PSSS engine knows at one instant.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct PsssSample {
    pub n: u64,
    /// Time t [s].
    pub t: f64,
    pub state: PsssState,
    /// Base displacement x0 [m].
    pub x0: f64,
    /// Base velocity ẋ0 [m/s].
    pub v0: f64,
    /// Whether s is closed over the period from t on.
    pub closed: bool,
    /// k_eff over the period from t on [N/m] (Eq. 2.4).
    pub k_eff: f64,
    /// Spring force on the payload F_k = (k − Δk) z + s Δk y [N] (restoring: m1 ẍ1 = −F_k).
    pub spring_force: f64,
    /// ½ m1 ẋ1² [J].
    pub kinetic: f64,
    /// ½ (k − Δk) z² [J].
    pub spring_fixed: f64,
    /// ½ Δk y² [J].
    pub spring_switched: f64,
    pub books: PsssBooks,
}

impl PsssSample {
    /// z = x1 − x0 [m].
    pub fn relative_x1(&self) -> f64 {
        self.state.x1 - self.x0
    }
    /// Kinetic plus potential energy [J].
    pub fn mechanical_energy(&self) -> f64 {
        self.kinetic + self.spring_fixed + self.spring_switched
    }
}

/// The exact PSSS engine: the same propagators as [`crate::ExactEngine`], the base motion
/// split at its end like there, and the open-loop switch split at `t_close`.
pub struct PsssEngine {
    psss: Psss,
    base: BaseMotion,
    law: PsssLaw,
    ts: f64,
    track_energy: bool,
    exo: Exo,
    /// Full-period propagators, [open, closed], built on first use.
    kernels: [Option<Propagator>; 2],
    n: u64,
    t: f64,
    closed: bool,
    /// w = [u, ẋ1, 1, 0, base pairs]: u = z (open) or z − κ c (closed).
    w: Vec<f64>,
    /// c = z − y while closed.
    offset: f64,
    /// y while open.
    y: f64,
    base_on: bool,
    books: PsssBooks,
}

impl PsssEngine {
    /// `ts` is the sampling period [s]; `initial` holds absolute positions at t = 0.
    pub fn new(
        psss: Psss,
        base: BaseMotion,
        law: PsssLaw,
        ts: f64,
        initial: PsssState,
        track_energy: bool,
    ) -> Result<Self, ModelError> {
        psss.validate()?;
        base.validate()?;
        positive("ts", ts)?;
        if let PsssLaw::OpenLoop { t_close } = law {
            non_negative("t_close", t_close)?;
        }
        for (field, v) in [("x1", initial.x1), ("v1", initial.v1), ("y", initial.y)] {
            if !v.is_finite() {
                return Err(ModelError::Range {
                    field,
                    value: v,
                    allowed: "a finite number",
                });
            }
        }
        let exo = Exo {
            force: vec![],
            base: base.harmonics.iter().map(|h| h.omega).collect(),
        };
        let mut w = vec![0.0; linear::dim(exo.len())];
        w[U] = initial.x1 - base.displacement(0.0);
        w[V] = initial.v1;
        w[ONE] = 1.0;
        let mut e = PsssEngine {
            psss,
            base_on: base.is_on(0.0),
            base,
            law,
            ts,
            track_energy,
            exo,
            kernels: [None, None],
            n: 0,
            t: 0.0,
            closed: false,
            w,
            offset: 0.0,
            y: initial.y,
            books: PsssBooks::default(),
        };
        e.sync_base();
        e.apply_breaks(0.0);
        e.decide();
        Ok(e)
    }

    pub fn psss(&self) -> &Psss {
        &self.psss
    }
    pub fn law(&self) -> PsssLaw {
        self.law
    }
    /// Sampling period T_s [s].
    pub fn ts(&self) -> f64 {
        self.ts
    }

    /// x0 now [m].
    fn x0(&self) -> f64 {
        let c0 = if self.base_on { self.base.offset } else { 0.0 };
        c0 + self.exo.base_oscillation(&self.w)
    }

    /// (z, y) now.
    fn deformations(&self) -> (f64, f64) {
        if self.closed {
            let z = self.w[U] + self.psss.kappa * self.offset;
            (z, z - self.offset)
        } else {
            (self.w[U], self.y)
        }
    }

    /// Every signal at the current instant.
    pub fn sample(&self) -> PsssSample {
        let (z, y) = self.deformations();
        let x0 = self.x0();
        let v = self.w[V];
        let k_fixed = self.psss.k_eff(false);
        let dk = self.psss.delta_k();
        let s = if self.closed { 1.0 } else { 0.0 };
        PsssSample {
            n: self.n,
            t: self.t,
            state: PsssState {
                x1: z + x0,
                v1: v,
                y,
            },
            x0,
            v0: self.exo.base_velocity(&self.w),
            closed: self.closed,
            k_eff: self.psss.k_eff(self.closed),
            spring_force: k_fixed * z + s * dk * y,
            kinetic: 0.5 * self.psss.m1 * v * v,
            spring_fixed: 0.5 * k_fixed * z * z,
            spring_switched: 0.5 * dk * y * y,
            books: self.books,
        }
    }

    /// Opens or closes s; neither moves a spring end.
    fn set_switch(&mut self, closed: bool) {
        if closed == self.closed {
            return;
        }
        let (z, y) = self.deformations();
        self.closed = closed;
        if closed {
            self.offset = z - y;
            self.w[U] = z - self.psss.kappa * self.offset;
        } else {
            self.w[U] = z;
            self.y = y;
        }
    }

    /// The switch state for the period from t_n: Eq. 2.4 on the samples, or the open loop's
    /// schedule (its switching instant is a breakpoint).
    fn decide(&mut self) {
        if self.law == PsssLaw::ClosedLoop {
            let (z, _) = self.deformations();
            let z_dot = self.w[V] - self.exo.base_velocity(&self.w);
            self.set_switch(PsssLaw::closes(z, z_dot));
        }
    }

    /// The base pairs from their closed form at t (no drift of the rotations).
    fn sync_base(&mut self) {
        linear::set_pairs(&mut self.w, 0, &self.base.harmonics, self.t, self.base_on);
    }

    /// The next breakpoint after the current instant: the end of the base motion, the
    /// open loop's switching instant.
    fn next_break(&self) -> f64 {
        let off = if self.base_on {
            self.base.t_off
        } else {
            f64::INFINITY
        };
        match self.law {
            PsssLaw::OpenLoop { t_close } if !self.closed => off.min(t_close),
            _ => off,
        }
    }

    /// Applies every breakpoint at or before t. When the base motion ends, x0 → 0 and the
    /// payload and the free spring end keep their absolute positions, so z and y take up any
    /// jump of x0.
    fn apply_breaks(&mut self, t: f64) {
        if self.base_on && self.base.t_off <= t {
            let before = self.x0();
            self.base_on = false;
            linear::set_pairs(&mut self.w, 0, &self.base.harmonics, t, false);
            // Closed, u = z − κ c with c = z − y unchanged; open, u = z.
            self.w[U] += before;
            if !self.closed {
                self.y += before;
            }
        }
        if let PsssLaw::OpenLoop { t_close } = self.law {
            if t_close <= t {
                self.set_switch(true);
            }
        }
    }

    /// Advances by τ ≤ T_s with the switch held.
    fn advance(&mut self, tau: f64) {
        if tau <= 0.0 {
            return;
        }
        let i = self.closed as usize;
        let osc = self.psss.oscillator(self.closed);
        let integrals = if tau == self.ts {
            let (exo, ts, energy) = (&self.exo, self.ts, self.track_energy);
            self.kernels[i]
                .get_or_insert_with(|| Propagator::new(&osc, 0.0, exo, ts, energy))
                .apply(&mut self.w)
        } else {
            Propagator::new(&osc, 0.0, &self.exo, tau, self.track_energy).apply(&mut self.w)
        };
        self.books.work_base += integrals.work_base;
        if !self.closed {
            let y0 = self.y;
            self.y = if self.psss.delta_d > 0.0 {
                y0 * (-self.psss.delta_k() * tau / self.psss.delta_d).exp()
            } else {
                0.0
            };
            self.books.damper += 0.5 * self.psss.delta_k() * (y0 * y0 - self.y * self.y);
        }
    }

    /// Advances one sampling period, split at the breakpoints inside it, then decides the
    /// switch for the next.
    pub fn step(&mut self) -> Result<(), ModelError> {
        let t1 = (self.n + 1) as f64 * self.ts;
        let mut at = self.t;
        loop {
            let tb = self.next_break();
            if tb >= t1 {
                break;
            }
            self.advance(tb - at);
            self.apply_breaks(tb);
            at = tb;
        }
        self.advance(if at == self.t { self.ts } else { t1 - at });
        self.n += 1;
        self.t = t1;
        self.apply_breaks(t1);
        self.sync_base();
        self.decide();
        if !(self.w[U].is_finite() && self.w[V].is_finite() && self.y.is_finite()) {
            let s = self.sample();
            return Err(ModelError::Diverged {
                t: s.t,
                x1: s.state.x1,
                v1: s.state.v1,
                x2: s.state.y,
            });
        }
        Ok(())
    }

    /// Runs `samples` sampling periods; `on_sample` sees every instant t_0 … t_N with the
    /// switch state for the period that follows, and returns false to stop early.
    pub fn run(
        &mut self,
        samples: u64,
        mut on_sample: impl FnMut(&PsssSample) -> bool,
    ) -> Result<(), ModelError> {
        for k in 0..=samples {
            if !on_sample(&self.sample()) || k == samples {
                break;
            }
            self.step()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at_rest() -> BaseMotion {
        BaseMotion {
            offset: 0.0,
            harmonics: vec![],
            t_off: f64::INFINITY,
        }
    }

    #[test]
    fn parameters_out_of_range_are_named() {
        for kappa in [0.0, 1.0, f64::NAN] {
            let e = Psss {
                kappa,
                ..Psss::table_6_2(1.0, 1.0)
            }
            .validate();
            assert!(
                matches!(e, Err(ModelError::Range { field: "kappa", .. })),
                "{e:?}"
            );
        }
        let e = PsssEngine::new(
            Psss::table_6_2(1.0, 1.0),
            at_rest(),
            PsssLaw::OpenLoop { t_close: -1.0 },
            0.1,
            PsssState::default(),
            false,
        );
        assert!(matches!(
            e,
            Err(ModelError::Range {
                field: "t_close",
                ..
            })
        ));
    }

    #[test]
    fn without_a_damper_the_released_spring_relaxes_at_once() {
        // Δd = 0: the first open stretch turns ½ Δk y² into heat; the payload, at rest at
        // z = 0, stays there.
        let p = Psss {
            delta_d: 0.0,
            ..Psss::table_6_2(1.0, 2.0)
        };
        let mut e = PsssEngine::new(
            p,
            at_rest(),
            PsssLaw::OpenLoop { t_close: 10.0 },
            0.1,
            PsssState {
                x1: 0.0,
                v1: 0.0,
                y: 0.3,
            },
            true,
        )
        .unwrap();
        e.step().unwrap();
        let s = e.sample();
        assert_eq!((s.state.y, s.state.x1, s.closed), (0.0, 0.0, false));
        assert!((s.books.damper - 0.5 * 1.0 * 0.09).abs() < 1e-15);
    }

    #[test]
    fn closing_clamps_the_spring_at_its_deformation() {
        // s closes at t = 0 with y = 0.2 and the payload at rest at z = 0: the clamped spring
        // pulls it, m1 ẍ1 = −k z − Δk y with c = −0.2, so z oscillates about κ c = −0.1 with
        // ω0 = 1: z = −0.1 (1 − cos t), y = z + 0.2.
        let mut e = PsssEngine::new(
            Psss::table_6_2(1.0, 1.0),
            at_rest(),
            PsssLaw::OpenLoop { t_close: 0.0 },
            0.25,
            PsssState {
                x1: 0.0,
                v1: 0.0,
                y: 0.2,
            },
            false,
        )
        .unwrap();
        for _ in 0..8 {
            e.step().unwrap();
        }
        let s = e.sample();
        let z = -0.1 * (1.0 - 2.0f64.cos());
        assert!(s.closed && s.k_eff == 1.0);
        assert!((s.state.x1 - z).abs() < 1e-15 && (s.state.y - (z + 0.2)).abs() < 1e-15);
    }
}
