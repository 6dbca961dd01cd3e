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
use crate::engine::{EnergyBooks, Engine, Sample};
use crate::law::{Observation, ScheduledSwitch};
use crate::linear::{self, Exo, Propagator, ONE, U, V};
use crate::plant::{non_negative, positive, Oscillator, State, SwitchState};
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

/// The exact PSSS engine, an [`Engine`] like the 4S's: the same propagators as
/// [`crate::ExactEngine`], the base motion split at its end like there, and a law's scheduled
/// switch (the open loop's t_close) split at its instant.
///
/// In the 4S's terms the single switch s is s1: a command S = [1, 0] (or [1, 1]) closes it
/// (k_eff = k), S = [0, 1] opens it (k − Δk). A [`Sample`] reports x2 = u2 = y, the
/// deformation of the switched spring measured from the base, u1 = z = x1 − x0, spring1 and
/// spring2 the energies of k − Δk and Δk; its books hold the base's work as `work_base` and
/// the damper's heat, ∫ Δd ẏ² dt over the open stretches, as `viscous`.
pub struct PsssEngine {
    psss: Psss,
    base: BaseMotion,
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
    /// A law's switch inside the current period.
    scheduled: Option<ScheduledSwitch>,
    /// The next knot of a base table (∞: none).
    knot_at: f64,
    books: EnergyBooks,
}

impl PsssEngine {
    /// `ts` is the sampling period [s]; `initial` holds absolute positions at t = 0. The
    /// switch s starts open.
    pub fn new(
        psss: Psss,
        base: BaseMotion,
        ts: f64,
        initial: PsssState,
        track_energy: bool,
    ) -> Result<Self, ModelError> {
        psss.validate()?;
        base.validate()?;
        positive("ts", ts)?;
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
            base_ramp: base.table.is_some(),
            ..Default::default()
        };
        let mut w = vec![0.0; exo.dim()];
        w[U] = initial.x1 - base.displacement(0.0);
        w[V] = initial.v1;
        w[ONE] = 1.0;
        let mut e = PsssEngine {
            psss,
            base_on: base.is_on(0.0),
            base,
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
            scheduled: None,
            knot_at: f64::INFINITY,
            books: EnergyBooks::default(),
        };
        e.knot_at = e
            .base
            .table
            .as_ref()
            .map_or(f64::INFINITY, |tb| tb.next_knot(0.0));
        e.sync_base();
        e.apply_breaks(0.0);
        Ok(e)
    }

    pub fn psss(&self) -> &Psss {
        &self.psss
    }
    /// Sampling period T_s [s].
    pub fn ts(&self) -> f64 {
        self.ts
    }
    /// Whether s is closed now.
    pub fn closed(&self) -> bool {
        self.closed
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

    /// The base pairs from their closed form at t (no drift of the rotations), and a table's
    /// ramp from the table.
    fn sync_base(&mut self) {
        linear::set_pairs(&mut self.w, 0, &self.base.harmonics, self.t, self.base_on);
        self.set_ramp(self.t);
    }

    /// A base table's ramp (r, ṙ) at t, zero once the motion is off.
    fn set_ramp(&mut self, t: f64) {
        if let (Some(r), Some(tb)) = (self.exo.base_ramp(), &self.base.table) {
            (self.w[r], self.w[r + 1]) = if self.base_on {
                (tb.value(t), tb.slope(t))
            } else {
                (0.0, 0.0)
            };
        }
    }

    /// The next breakpoint after the current instant: the end of the base motion, a base
    /// table's knot, the law's scheduled switch.
    fn next_break(&self) -> f64 {
        let off = if self.base_on {
            self.base.t_off.min(self.knot_at)
        } else {
            f64::INFINITY
        };
        self.scheduled.map_or(off, |s| off.min(s.t))
    }

    /// Applies every breakpoint at or before t. When the base motion ends, x0 → 0 and the
    /// payload and the free spring end keep their absolute positions, so z and y take up any
    /// jump of x0.
    fn apply_breaks(&mut self, t: f64) {
        if self.base_on && self.base.t_off <= t {
            let before = self.x0();
            self.base_on = false;
            linear::set_pairs(&mut self.w, 0, &self.base.harmonics, t, false);
            self.set_ramp(t);
            // Closed, u = z − κ c with c = z − y unchanged; open, u = z.
            self.w[U] += before;
            if !self.closed {
                self.y += before;
            }
        }
        if self.base_on && self.knot_at <= t {
            // A table's knot: its ramp restarts from the table; a held table's jump of x0 is
            // taken up as at the motion's end.
            let before = self.x0();
            self.set_ramp(t);
            let jump = before - self.x0();
            self.w[U] += jump;
            if !self.closed {
                self.y += jump;
            }
            self.knot_at = self
                .base
                .table
                .as_ref()
                .map_or(f64::INFINITY, |tb| tb.next_knot(t));
        }
        if let Some(s) = self.scheduled.filter(|s| s.t <= t) {
            self.scheduled = None;
            self.set_switch(is_closed(s.state));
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
        // None without a base: skipped, which leaves the book as adding a zero would.
        if let Some(w) = integrals.work_base {
            self.books.work_base += w;
        }
        if !self.closed {
            let y0 = self.y;
            self.y = if self.psss.delta_d > 0.0 {
                y0 * (-self.psss.delta_k() * tau / self.psss.delta_d).exp()
            } else {
                0.0
            };
            self.books.viscous += 0.5 * self.psss.delta_k() * (y0 * y0 - self.y * self.y);
        }
    }

    /// Advances one sampling period, split at the breakpoints inside it.
    fn advance_period(&mut self) -> Result<(), ModelError> {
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
        // A switch scheduled after t_{n+1} is the law's to decide again.
        self.scheduled = None;
        self.sync_base();
        if !(self.w[U].is_finite() && self.w[V].is_finite() && self.y.is_finite()) {
            let s = self.sample();
            return Err(ModelError::Diverged {
                t: s.t,
                x1: s.state.x1,
                v1: s.state.v1,
                x2: s.state.x2,
            });
        }
        Ok(())
    }
}

/// s is closed under S = [1, 0] and [1, 1].
fn is_closed(state: SwitchState) -> bool {
    state.bits()[0] == 1
}

impl Engine for PsssEngine {
    fn observe(&self) -> Observation {
        let s = self.sample();
        Observation {
            n: s.n,
            t: s.t,
            x1: s.state.x1,
            v1: s.state.v1,
            x2: s.state.x2,
            x0: s.x0,
            v0: s.v0,
        }
    }

    fn sample(&self) -> Sample {
        let (z, y) = self.deformations();
        let x0 = self.x0();
        let v = self.w[V];
        let k_fixed = self.psss.k_eff(false);
        let dk = self.psss.delta_k();
        let s = if self.closed { 1.0 } else { 0.0 };
        let x1 = z + x0;
        Sample {
            n: self.n,
            t: self.t,
            state: State { x1, v1: v, x2: y },
            u1: x1 - x0,
            u2: y,
            x0,
            v0: self.exo.base_velocity(&self.w),
            force: 0.0,
            spring_force: k_fixed * z + s * dk * y,
            kinetic: 0.5 * self.psss.m1 * v * v,
            spring1: 0.5 * k_fixed * z * z,
            spring2: 0.5 * dk * y * y,
            books: self.books,
        }
    }

    fn step(&mut self, command: SwitchState) -> Result<(), ModelError> {
        self.set_switch(is_closed(command));
        self.advance_period()
    }

    fn step_scheduled(
        &mut self,
        command: SwitchState,
        switch: ScheduledSwitch,
    ) -> Result<(), ModelError> {
        self.set_switch(is_closed(command));
        if switch.t > self.t {
            self.scheduled = Some(switch);
        }
        self.advance_period()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::{PsssOpenLoop, SwitchingLaw};

    fn at_rest() -> BaseMotion {
        BaseMotion {
            offset: 0.0,
            harmonics: vec![],
            t_off: f64::INFINITY,
            table: None,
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
            -0.1,
            PsssState::default(),
            false,
        );
        assert!(matches!(e, Err(ModelError::Range { field: "ts", .. })));
    }

    #[test]
    fn without_a_damper_the_released_spring_relaxes_at_once() {
        // Δd = 0: the first open stretch turns ½ Δk y² into heat; the payload, at rest at
        // z = 0, stays there.
        let p = Psss {
            delta_d: 0.0,
            ..Psss::table_6_2(1.0, 2.0)
        };
        let initial = PsssState {
            x1: 0.0,
            v1: 0.0,
            y: 0.3,
        };
        let mut e = PsssEngine::new(p, at_rest(), 0.1, initial, true).unwrap();
        e.step(SwitchState::K2).unwrap();
        let s = e.sample();
        assert_eq!((s.state.x2, s.state.x1, e.closed()), (0.0, 0.0, false));
        assert!((s.books.viscous - 0.5 * 1.0 * 0.09).abs() < 1e-15);
    }

    #[test]
    fn closing_clamps_the_spring_at_its_deformation() {
        // s closes at t = 0 with y = 0.2 and the payload at rest at z = 0: the clamped spring
        // pulls it, m1 ẍ1 = −k z − Δk y with c = −0.2, so z oscillates about κ c = −0.1 with
        // ω0 = 1: z = −0.1 (1 − cos t), y = z + 0.2.
        let initial = PsssState {
            x1: 0.0,
            v1: 0.0,
            y: 0.2,
        };
        let mut e =
            PsssEngine::new(Psss::table_6_2(1.0, 1.0), at_rest(), 0.25, initial, false).unwrap();
        let mut law = PsssOpenLoop { t_close: 0.0 };
        for _ in 0..8 {
            let d = law.decide(&e.observe());
            e.step(d.state).unwrap();
        }
        let s = e.sample();
        let z = -0.1 * (1.0 - 2.0f64.cos());
        assert!(e.closed() && e.psss().k_eff(e.closed()) == 1.0);
        assert!((s.state.x1 - z).abs() < 1e-15 && (s.state.x2 - (z + 0.2)).abs() < 1e-15);
    }
}
