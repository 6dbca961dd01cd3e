//! The exact piecewise-analytic engine for the ideal 4S and the reduced rig model.
//!
//! The law's decision is held over each sampling period (Eq. 2.39–2.43), so the plant is
//! linear between sampling instants: across each period the state advances by the exact
//! solution of the active subsystem (Eq. 2.7–2.9, 4.6–4.7), see [`crate::linear`]. Coulomb
//! friction splits a period at the velocity reversals and break-aways, located by a
//! bracketed root solver to 1e-12 s.

use crate::disturbance::Disturbance;
use crate::law::{Decision, Observation, SwitchingLaw};
use crate::linear::{self, p_index, Propagator, ONE, STEP, U, V};
use crate::plant::{positive, Oscillator, Plant, State, SwitchState};
use crate::ModelError;

/// Exact state of the loss and work books since t = 0 [J].
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct EnergyBooks {
    /// Work done by the disturbance, ∫ F ẋ1 dt.
    pub work_disturbance: f64,
    /// Energy dissipated by viscous damping, ∫ d ẋ1² dt.
    pub viscous: f64,
    /// Energy dissipated by Coulomb friction, ∫ F_c |ẋ1| dt.
    pub coulomb: f64,
    /// Energy lost when a clutch engages the moving connection-point mass (plastic impact)
    /// or releases it, and when both springs are joined (the connection point snaps to the
    /// equilibrium of Eq. 2.9).
    pub clutch: f64,
}

/// Everything the engine knows at one instant, for recorders and metrics.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Sample {
    pub n: u64,
    /// Time t [s].
    pub t: f64,
    pub state: State,
    /// u1 = x1 − x2 [m] (Eq. 2.13).
    pub u1: f64,
    /// u2 = x2 [m] (Eq. 2.13).
    pub u2: f64,
    /// Disturbance F(t) [N].
    pub force: f64,
    /// Spring force on the payload F_k [N] (Eq. 2.17, 2.47).
    pub spring_force: f64,
    /// Kinetic energy of the moving masses [J].
    pub kinetic: f64,
    /// ½ k1 u1² [J].
    pub spring1: f64,
    /// ½ k2 u2² [J].
    pub spring2: f64,
    pub books: EnergyBooks,
}

impl Sample {
    /// Kinetic plus potential energy [J].
    pub fn mechanical_energy(&self) -> f64 {
        self.kinetic + self.spring1 + self.spring2
    }
    /// P_F = F ẋ1 [W].
    pub fn power_disturbance(&self) -> f64 {
        self.force * self.state.v1
    }
    /// P_k = F_k ẋ1 (Eq. 2.50) [W].
    pub fn power_springs(&self) -> f64 {
        self.spring_force * self.state.v1
    }
    /// P_res = P_F − P_k (Eq. 2.49) [W].
    pub fn power_resultant(&self) -> f64 {
        self.power_disturbance() - self.power_springs()
    }
}

/// Slip sign index: σ = −1, +1 (σ = 0 is the frictionless case).
fn sigma_slot(sigma: f64) -> usize {
    if sigma < 0.0 {
        0
    } else if sigma > 0.0 {
        2
    } else {
        1
    }
}

const RESYNC_EVERY: u64 = 1024;
const ROOT_TOL: f64 = 1e-12;

/// The exact engine. Build it with [`ExactEngine::new`], drive it with [`simulate`].
pub struct ExactEngine {
    plant: Plant,
    disturbance: Disturbance,
    ts: f64,
    track_energy: bool,
    omegas: Vec<f64>,
    /// Full-period propagators per [state][σ slot], built on first use.
    props: [[Option<Propagator>; 3]; 3],
    n: u64,
    active: SwitchState,
    /// w = [u_active, ẋ1, 1, F0, p_1, q_1, …]; u_active is u1 (K1), u2 (K2) or x1 (Both).
    w: Vec<f64>,
    /// The held deformation: u2 while K1 is active, u1 while K2 is active.
    held: f64,
    books: EnergyBooks,
}

impl ExactEngine {
    /// `ts` is the sampling period [s]; the initial switch state is S = [1, 0] until the
    /// law's first decision at t = 0.
    pub fn new(
        plant: Plant,
        disturbance: Disturbance,
        ts: f64,
        initial: State,
        track_energy: bool,
    ) -> Result<Self, ModelError> {
        plant.validate()?;
        disturbance.validate()?;
        positive("ts", ts)?;
        for (field, v) in [("x1", initial.x1), ("v1", initial.v1), ("x2", initial.x2)] {
            if !v.is_finite() {
                return Err(ModelError::Range {
                    field,
                    value: v,
                    allowed: "a finite number",
                });
            }
        }
        let omegas: Vec<f64> = disturbance.harmonics.iter().map(|h| h.omega).collect();
        let mut w = vec![0.0; linear::dim(omegas.len())];
        w[U] = initial.u1();
        w[V] = initial.v1;
        w[ONE] = 1.0;
        let mut e = ExactEngine {
            plant,
            disturbance,
            ts,
            track_energy,
            omegas,
            props: Default::default(),
            n: 0,
            active: SwitchState::K1,
            w,
            held: initial.u2(),
            books: EnergyBooks::default(),
        };
        e.sync_exosystem();
        Ok(e)
    }

    pub fn plant(&self) -> &Plant {
        &self.plant
    }
    pub fn disturbance(&self) -> &Disturbance {
        &self.disturbance
    }
    /// Sampling period T_s [s].
    pub fn ts(&self) -> f64 {
        self.ts
    }
    /// Index of the current sampling instant.
    pub fn n(&self) -> u64 {
        self.n
    }
    /// Current time t_n = n T_s [s].
    pub fn time(&self) -> f64 {
        self.n as f64 * self.ts
    }
    /// The switch state currently applied.
    pub fn active(&self) -> SwitchState {
        self.active
    }

    /// Deformations (u1, u2).
    fn deformations(&self) -> (f64, f64) {
        match self.active {
            SwitchState::K1 => (self.w[U], self.held),
            SwitchState::K2 => (self.held, self.w[U]),
            SwitchState::Both => {
                let p = &self.plant;
                let x1 = self.w[U];
                (x1 * p.k2 / (p.k1 + p.k2), x1 * p.k1 / (p.k1 + p.k2))
            }
        }
    }

    /// The thesis state (x1, ẋ1, x2).
    pub fn state(&self) -> State {
        let (u1, u2) = self.deformations();
        State {
            x1: u1 + u2,
            v1: self.w[V],
            x2: u2,
        }
    }

    /// What a law samples at t_n.
    pub fn observe(&self) -> Observation {
        let s = self.state();
        Observation {
            n: self.n,
            t: self.time(),
            x1: s.x1,
            v1: s.v1,
            x2: s.x2,
        }
    }

    fn forcing_now(&self) -> f64 {
        self.w[STEP]
            + (0..self.omegas.len())
                .map(|j| self.w[p_index(j)])
                .sum::<f64>()
    }

    /// Every signal at the current instant.
    pub fn sample(&self) -> Sample {
        let (u1, u2) = self.deformations();
        let p = &self.plant;
        let osc = p.subsystem(self.active);
        let v = self.w[V];
        Sample {
            n: self.n,
            t: self.time(),
            state: State {
                x1: u1 + u2,
                v1: v,
                x2: u2,
            },
            u1,
            u2,
            force: self.forcing_now(),
            spring_force: osc.stiffness * self.w[U],
            kinetic: 0.5 * osc.mass * v * v,
            spring1: 0.5 * p.k1 * u1 * u1,
            spring2: 0.5 * p.k2 * u2 * u2,
            books: self.books,
        }
    }

    /// Sets the exosystem states from the disturbance at the current time.
    fn sync_exosystem(&mut self) {
        let t = self.time();
        self.w[STEP] = self.disturbance.step_level(t);
        for (j, h) in self.disturbance.harmonics.iter().enumerate() {
            let (s, c) = (h.omega * t + h.phase).sin_cos();
            self.w[p_index(j)] = h.amplitude * s;
            self.w[p_index(j) + 1] = h.amplitude * c;
        }
    }

    /// Applies the law's command at a sampling instant: the clutch events of Sec. 4.2.
    fn switch_to(&mut self, to: SwitchState) {
        let from = self.active;
        if from == to {
            return;
        }
        let p = self.plant.clone();
        let (u1, u2) = self.deformations();
        let mut v = self.w[V];
        let ke = |m: f64, v: f64| 0.5 * m * v * v;
        match (from, to) {
            // A massless connection point carries no momentum.
            _ if p.m2 == 0.0 && to != SwitchState::Both => {}
            // Clutch 1 engages the shaft at rest: plastic impact (Eq. 4.11 inertia).
            (SwitchState::K1, SwitchState::K2) => {
                let v_new = p.m1 * v / (p.m1 + p.m2);
                self.books.clutch += ke(p.m1, v) - ke(p.m1 + p.m2, v_new);
                v = v_new;
            }
            // Released from clutch 1 (shaft clamped to the base or left massless): its
            // kinetic energy is lost.
            (SwitchState::K2, _) => self.books.clutch += ke(p.m2, v),
            // The shaft moved with the massless connection point at ẋ2 = k1/(k1+k2) ẋ1.
            (SwitchState::Both, SwitchState::K2) => {
                let vs = v * p.k1 / (p.k1 + p.k2);
                let v_new = (p.m1 * v + p.m2 * vs) / (p.m1 + p.m2);
                self.books.clutch += ke(p.m1, v) + ke(p.m2, vs) - ke(p.m1 + p.m2, v_new);
                v = v_new;
            }
            _ => {}
        }
        self.w[V] = v;
        self.active = to;
        match to {
            SwitchState::K1 => {
                self.w[U] = u1;
                self.held = u2;
            }
            SwitchState::K2 => {
                self.w[U] = u2;
                self.held = u1;
            }
            SwitchState::Both => {
                let before = 0.5 * (p.k1 * u1 * u1 + p.k2 * u2 * u2);
                self.w[U] = u1 + u2;
                self.held = 0.0;
                let (n1, n2) = self.deformations();
                self.books.clutch += before - 0.5 * (p.k1 * n1 * n1 + p.k2 * n2 * n2);
            }
        }
    }

    fn propagator(&mut self, sigma: f64) -> &Propagator {
        let osc = self.plant.subsystem(self.active);
        let slot = &mut self.props[self.active.index()][sigma_slot(sigma)];
        if slot.is_none() {
            *slot = Some(Propagator::new(
                &osc,
                sigma,
                &self.omegas,
                self.ts,
                self.track_energy,
            ));
        }
        slot.as_ref().expect("built above")
    }

    /// Applies the law's command and advances one sampling period.
    pub fn step(&mut self, command: SwitchState) -> Result<(), ModelError> {
        self.switch_to(command);
        let t0 = self.time();
        let step_on = self
            .disturbance
            .step
            .map(|s| s.t_on)
            .filter(|&t| t > t0 && t < t0 + self.ts);
        match step_on {
            Some(t_on) => {
                self.advance(t_on - t0);
                self.w[STEP] = self.disturbance.step_level(t_on);
                self.advance(t0 + self.ts - t_on);
            }
            None => self.advance(self.ts),
        }
        self.n += 1;
        if self.n % RESYNC_EVERY == 0 {
            self.sync_exosystem();
        }
        if !(self.w[U].is_finite() && self.w[V].is_finite() && self.held.is_finite()) {
            let s = self.state();
            return Err(ModelError::Diverged {
                t: self.time(),
                x1: s.x1,
                v1: s.v1,
                x2: s.x2,
            });
        }
        Ok(())
    }

    /// Advances by τ ≤ T_s inside one sampling period.
    fn advance(&mut self, tau: f64) {
        let osc = self.plant.subsystem(self.active);
        if osc.coulomb > 0.0 {
            self.advance_with_friction(&osc, tau);
        } else if tau == self.ts {
            let track = self.track_energy;
            let mut w = std::mem::take(&mut self.w);
            let i = self.propagator(0.0).apply(&mut w);
            self.w = w;
            if track {
                self.book(&osc, i);
            }
        } else {
            self.propagate_segment(&osc, 0.0, tau);
        }
    }

    fn book(&mut self, osc: &Oscillator, i: linear::StepIntegrals) {
        self.books.work_disturbance += i.work;
        self.books.viscous += osc.damping * i.vsq;
    }

    /// Propagates with slip sign σ over τ (any τ), booking work and losses.
    fn propagate_segment(&mut self, osc: &Oscillator, sigma: f64, tau: f64) {
        if tau <= 0.0 {
            return;
        }
        let u0 = self.w[U];
        let i = if tau == self.ts {
            let mut w = std::mem::take(&mut self.w);
            let i = self.propagator(sigma).apply(&mut w);
            self.w = w;
            i
        } else {
            Propagator::new(osc, sigma, &self.omegas, tau, self.track_energy).apply(&mut self.w)
        };
        if self.track_energy {
            self.book(osc, i);
            self.books.coulomb += sigma * osc.coulomb * (self.w[U] - u0);
        }
    }

    /// Net non-friction force on the payload at rest, τ from now: F(t+τ) − k u.
    fn net_force_at_rest(&self, osc: &Oscillator, tau: f64) -> f64 {
        let mut f = self.w[STEP];
        for (j, om) in self.omegas.iter().enumerate() {
            let (s, c) = (om * tau).sin_cos();
            f += self.w[p_index(j)] * c + self.w[p_index(j) + 1] * s;
        }
        f - osc.stiffness * self.w[U]
    }

    /// Scan step that cannot step over two sign changes: an eighth of the shortest period.
    fn scan_step(&self, osc: &Oscillator) -> f64 {
        let w0 = (osc.stiffness / osc.mass)
            .sqrt()
            .max(osc.damping / (2.0 * osc.mass));
        let wmax = self.omegas.iter().fold(w0, |a, &b| a.max(b));
        std::f64::consts::PI / 4.0 / wmax
    }

    /// Stick–slip over τ: slip segments end at velocity reversals, stick segments at
    /// break-away (|F − k u| > F_c), both located to 1e-12 s.
    fn advance_with_friction(&mut self, osc: &Oscillator, tau: f64) {
        let mut remaining = tau;
        let h = self.scan_step(osc);
        for _ in 0..10_000 {
            if remaining <= 0.0 {
                return;
            }
            let v = self.w[V];
            let sigma = if v != 0.0 {
                v.signum()
            } else {
                let net = self.net_force_at_rest(osc, 0.0);
                if net.abs() > osc.coulomb {
                    net.signum()
                } else {
                    let g = |t: f64| self.net_force_at_rest(osc, t).abs() - osc.coulomb;
                    let t_break = first_root(|t| g(t) > 0.0, &g, remaining, h);
                    let dt = t_break.unwrap_or(remaining);
                    self.rest(dt);
                    remaining -= dt;
                    continue;
                }
            };
            remaining -= self.slip(osc, sigma, remaining, h);
        }
        // A Zeno sequence of reversals: the payload is at rest in all but name.
        self.w[V] = 0.0;
        self.rest(remaining);
    }

    /// At rest for τ: only the exosystem moves, the disturbance does no work.
    fn rest(&mut self, tau: f64) {
        let rot: Vec<(f64, f64)> = self
            .omegas
            .iter()
            .map(|om| ((om * tau).cos(), (om * tau).sin()))
            .collect();
        linear::rotate(&rot, &mut self.w);
    }

    /// Slips with sign σ until the velocity reverses (then ẋ1 = 0) or for `total`;
    /// returns the time advanced.
    fn slip(&mut self, osc: &Oscillator, sigma: f64, total: f64, h: f64) -> f64 {
        self.propagator(sigma);
        let full = self.props[self.active.index()][sigma_slot(sigma)]
            .as_ref()
            .expect("built above");
        let w0 = &self.w;
        let v_at = |t: f64| -> f64 {
            if t == full.tau {
                full.velocity_after(w0)
            } else {
                Propagator::new(osc, sigma, &self.omegas, t, false).velocity_after(w0)
            }
        };
        let g = |t: f64| -sigma * v_at(t);
        match first_root(|t| g(t) >= 0.0, &g, total, h) {
            Some(t_rev) => {
                self.propagate_segment(osc, sigma, t_rev);
                self.w[V] = 0.0;
                t_rev
            }
            None => {
                self.propagate_segment(osc, sigma, total);
                total
            }
        }
    }
}

/// The first t in (0, total] where `hit(t)` holds, scanning in steps of at most `h` and
/// refining the bracket by the Illinois method on the continuous `g` (g ≤ 0 before, > 0
/// after) to 1e-12 s. `None` if it never holds.
fn first_root(
    hit: impl Fn(f64) -> bool,
    g: impl Fn(f64) -> f64,
    total: f64,
    h: f64,
) -> Option<f64> {
    let steps = (total / h).ceil().max(1.0) as usize;
    let mut a = 0.0;
    for k in 1..=steps {
        let b = if k == steps {
            total
        } else {
            total * k as f64 / steps as f64
        };
        if hit(b) {
            return Some(refine(&g, a, b));
        }
        a = b;
    }
    None
}

fn refine(g: &impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let (mut ga, mut gb) = (g(a), g(b));
    if ga > 0.0 {
        return a;
    }
    let mut side = 0;
    for _ in 0..200 {
        if b - a <= ROOT_TOL {
            break;
        }
        let mut c = (a * gb - b * ga) / (gb - ga);
        if !(c > a && c < b) {
            c = 0.5 * (a + b);
        }
        let gc = g(c);
        if gc > 0.0 {
            b = c;
            gb = gc;
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        } else {
            a = c;
            ga = gc;
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        }
    }
    b
}

/// Runs `samples` sampling periods: at each t_n the law decides from the sampled state,
/// `on_sample` sees the state at t_n with that decision, and the engine advances. The final
/// state at t_N is reported too. `on_sample` returns false to stop early.
pub fn simulate(
    engine: &mut ExactEngine,
    law: &mut dyn SwitchingLaw,
    samples: u64,
    mut on_sample: impl FnMut(&Sample, &Decision) -> bool,
) -> Result<(), ModelError> {
    for k in 0..=samples {
        let decision = law.decide(&engine.observe());
        if !on_sample(&engine.sample(), &decision) || k == samples {
            break;
        }
        engine.step(decision.state)?;
    }
    Ok(())
}
