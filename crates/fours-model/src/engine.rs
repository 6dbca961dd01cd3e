//! The exact piecewise-analytic engine for the ideal 4S and the reduced rig model.
//!
//! The law's decision is held over each sampling period (Eq. 2.39–2.43), so the plant is
//! linear between sampling instants: across each period the state advances by the exact
//! solution of the active subsystem (Eq. 2.7–2.9, 4.6–4.7), see [`crate::linear`]. Coulomb
//! friction splits a period at the velocity reversals and break-aways, located by a
//! bracketed root solver to 1e-12 s.
//!
//! A base motion x0(t) (chapter 6, Eq. 6.1–6.6) joins the exosystem: the held deformation
//! moves with the base (S = [1, 0]: x2 = x0 + u2, Eq. 6.2) or with the payload
//! (S = [0, 1]: x2 = x1 − u1), the active deformation obeys u̇ = ẋ1 − ẋ0, and every
//! position reported is absolute, x1 = u1 + u2 + x0, x2 = u2 + x0.

use crate::disturbance::{BaseMotion, Disturbance};
use crate::law::{Decision, Observation, ScheduledSwitch, SwitchingLaw};
use crate::linear::{self, p_index, Augmented, Exo, Propagator, ONE, STEP, U, V};
use crate::plant::{positive, Oscillator, Plant, State, SwitchState};
use crate::ModelError;

/// Exact state of the loss and work books since t = 0 [J].
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct EnergyBooks {
    /// Work done by the disturbance, ∫ F ẋ1 dt.
    pub work_disturbance: f64,
    /// Work done by the base on the plant, −∫ (k u + d (ẋ1 − ẋ0)) ẋ0 dt over the active
    /// spring–damper (zero without base motion).
    pub work_base: f64,
    /// Energy dissipated by viscous damping, ∫ d (ẋ1 − ẋ0)² dt.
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
    /// Absolute positions (x1, ẋ1, x2).
    pub state: State,
    /// u1 = x1 − x2 [m] (Eq. 2.13, 6.4).
    pub u1: f64,
    /// u2 = x2 − x0 [m] (Eq. 2.13 with x0 = 0, Eq. 6.4).
    pub u2: f64,
    /// Base displacement x0 [m] (Eq. 6.5, 6.6; 0 without base motion).
    pub x0: f64,
    /// Base velocity ẋ0 [m/s].
    pub v0: f64,
    /// Disturbance F(t) [N].
    pub force: f64,
    /// Spring force on the payload F_k [N] (Eq. 2.17, 2.47).
    pub spring_force: f64,
    /// Kinetic energy of the moving masses [J].
    pub kinetic: f64,
    /// Potential energy of spring 1, ½ k1 u1² for a linear spring [J].
    pub spring1: f64,
    /// Potential energy of spring 2, ½ k2 u2² for a linear spring [J].
    pub spring2: f64,
    pub books: EnergyBooks,
}

impl Sample {
    /// The payload displacement relative to the base, x1 − x0 [m].
    pub fn relative_x1(&self) -> f64 {
        self.state.x1 - self.x0
    }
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

    /// The first signal or energy that is not finite, by name (none: every one is).
    pub fn non_finite(&self) -> Option<&'static str> {
        let b = &self.books;
        [
            ("x1", self.state.x1),
            ("v1", self.state.v1),
            ("x2", self.state.x2),
            ("u1", self.u1),
            ("u2", self.u2),
            ("x0", self.x0),
            ("v0", self.v0),
            ("disturbance", self.force),
            ("spring force", self.spring_force),
            ("kinetic energy", self.kinetic),
            ("energy of spring 1", self.spring1),
            ("energy of spring 2", self.spring2),
            ("work of the disturbance", b.work_disturbance),
            ("work of the base", b.work_base),
            ("viscous loss", b.viscous),
            ("Coulomb loss", b.coulomb),
            ("clutch loss", b.clutch),
        ]
        .into_iter()
        .find(|(_, v)| !v.is_finite())
        .map(|(name, _)| name)
    }

    /// [`ModelError::NotFinite`] for the quantity `what` of this sample.
    #[cold]
    pub fn diverged(&self, what: &'static str) -> ModelError {
        ModelError::NotFinite {
            t: self.t,
            what,
            x1: self.state.x1,
            v1: self.state.v1,
            x2: self.state.x2,
        }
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
pub struct ExactEngine(Cores);

/// The engine over the storage of w that fits the disturbance (see [`Augmented`]).
#[allow(clippy::large_enum_variant)] // one per run; boxing would add a pointer chase
enum Cores {
    H0(Core<[f64; 4]>),
    H1(Core<[f64; 6]>),
    Any(Core<Vec<f64>>),
}

/// Evaluates `$body` with `$c` bound to the engine's core, whatever its storage.
macro_rules! with_core {
    ($cores:expr, $c:ident => $body:expr) => {
        match $cores {
            Cores::H0($c) => $body,
            Cores::H1($c) => $body,
            Cores::Any($c) => $body,
        }
    };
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
        Self::with_base(plant, disturbance, None, ts, initial, track_energy)
    }

    /// [`ExactEngine::new`] with a base motion x0(t) (chapter 6). `initial` holds absolute
    /// positions at t = 0, so u2(0) = x2(0) − x0(0) (the pre-storage γ x̂0 of Eq. 6.8 when
    /// x0(0) = 0). Base motion needs a massless connection point and no Coulomb friction.
    pub fn with_base(
        plant: Plant,
        disturbance: Disturbance,
        base: Option<BaseMotion>,
        ts: f64,
        initial: State,
        track_energy: bool,
    ) -> Result<Self, ModelError> {
        plant.validate()?;
        disturbance.validate()?;
        positive("ts", ts)?;
        if let Some(b) = &base {
            b.validate()?;
            for (field, v) in [
                ("m2", plant.m2),
                ("coulomb1", plant.coulomb1),
                ("coulomb2", plant.coulomb2),
            ] {
                if v != 0.0 {
                    return Err(ModelError::Range {
                        field,
                        value: v,
                        allowed: "0 under base excitation",
                    });
                }
            }
        }
        for (field, v) in [("x1", initial.x1), ("v1", initial.v1), ("x2", initial.x2)] {
            if !v.is_finite() {
                return Err(ModelError::Range {
                    field,
                    value: v,
                    allowed: "a finite number",
                });
            }
        }
        let pairs = disturbance.harmonics.len() + base.as_ref().map_or(0, |b| b.harmonics.len());
        let tables =
            disturbance.table.is_some() || base.as_ref().is_some_and(|b| b.table.is_some());
        let args = (plant, disturbance, base, ts, initial, track_energy);
        Ok(ExactEngine(match (pairs, tables) {
            (0, false) => Cores::H0(Core::new(args)),
            (1, false) => Cores::H1(Core::new(args)),
            _ => Cores::Any(Core::new(args)),
        }))
    }

    pub fn plant(&self) -> &Plant {
        with_core!(&self.0, c => &c.plant)
    }
    pub fn disturbance(&self) -> &Disturbance {
        with_core!(&self.0, c => &c.disturbance)
    }
    /// The base motion, if any.
    pub fn base(&self) -> Option<&BaseMotion> {
        with_core!(&self.0, c => c.base.as_ref())
    }
    /// Base displacement x0 at the current instant [m].
    pub fn base_displacement(&self) -> f64 {
        with_core!(&self.0, c => c.base_displacement())
    }
    /// Sampling period T_s [s].
    pub fn ts(&self) -> f64 {
        with_core!(&self.0, c => c.ts)
    }
    /// Index of the current sampling instant.
    #[inline]
    pub fn n(&self) -> u64 {
        with_core!(&self.0, c => c.hot.n)
    }
    /// Current time t_n = n T_s [s].
    #[inline]
    pub fn time(&self) -> f64 {
        with_core!(&self.0, c => c.hot.t)
    }
    /// The switch state currently applied.
    pub fn active(&self) -> SwitchState {
        with_core!(&self.0, c => c.hot.active)
    }
    /// The thesis state (x1, ẋ1, x2).
    #[inline]
    pub fn state(&self) -> State {
        with_core!(&self.0, c => c.state())
    }
    /// What a law samples at t_n.
    #[inline]
    pub fn observe(&self) -> Observation {
        with_core!(&self.0, c => c.observe())
    }
    /// Every signal at the current instant.
    #[inline]
    pub fn sample(&self) -> Sample {
        with_core!(&self.0, c => c.sample())
    }
    /// Applies the law's command and advances one sampling period.
    #[inline]
    pub fn step(&mut self, command: SwitchState) -> Result<(), ModelError> {
        with_core!(&mut self.0, c => c.step(command))
    }
}

/// What every period changes: the run loop's stretch works on a local copy of it.
#[derive(Clone)]
struct Hot<W> {
    /// w = [u_active, ẋ1, 1, F0, p_1, q_1, …, base pairs, ramps]; u_active is u1 (K1), u2
    /// (K2) or u1 + u2 = x1 − x0 (Both).
    w: W,
    books: EnergyBooks,
    n: u64,
    /// t_n = n T_s, kept beside n because every sample reads it.
    t: f64,
    active: SwitchState,
    /// The held deformation: u2 while K1 is active, u1 while K2 is active.
    held: f64,
}

impl<W: Augmented> Hot<W> {
    /// Deformations (u1, u2) of `p`.
    #[inline(always)]
    fn deformations(&self, p: &Plant) -> (f64, f64) {
        let u = self.w.as_ref()[U];
        match self.active {
            SwitchState::K1 => (u, self.held),
            SwitchState::K2 => (self.held, u),
            SwitchState::Both => series_split(p, u),
        }
    }

    /// The clutch events of Sec. 4.2 when the law's command `to` differs from the active
    /// state of `p`. The new active deformation.
    #[inline(always)]
    fn switch(&mut self, p: &Plant, to: SwitchState) -> f64 {
        let from = self.active;
        let (u1, u2) = self.deformations(p);
        // A massless connection point carries no momentum.
        if p.m2 > 0.0 {
            std::hint::cold_path();
            if let Some((v, loss)) = impact(p, from, to, self.w.as_ref()[V]) {
                self.books.clutch += loss;
                self.w.as_mut()[V] = v;
            }
        }
        self.active = to;
        let u = match to {
            SwitchState::K1 => {
                self.held = u2;
                u1
            }
            SwitchState::K2 => {
                self.held = u1;
                u2
            }
            SwitchState::Both => {
                self.held = 0.0;
                let (u, loss) = join_springs(p, u1, u2);
                self.books.clutch += loss;
                u
            }
        };
        self.w.as_mut()[U] = u;
        u
    }
    /// The common period: w over T_s by the kernel `k`, the step's integrals into the books
    /// if `books` (`damping` of the active subsystem [N·s/m]).
    #[inline(always)]
    fn lean_step<const LOSSLESS: bool>(
        &mut self,
        k: &W::Kernel,
        books: bool,
        damping: f64,
        u: f64,
    ) {
        let integrals = W::apply::<LOSSLESS>(k, &mut self.w, u);
        if books {
            book(&mut self.books, damping, integrals);
        }
    }

    /// n and t_n after a period of `ts` [s].
    #[inline(always)]
    fn tick(&mut self, ts: f64) {
        self.n += 1;
        // n < 2⁶³, and the signed conversion is a single instruction.
        self.t = self.n as i64 as f64 * ts;
    }
}

/// The velocity jump when the connection-point mass m2 is engaged or released at ẋ1 = `v`:
/// (the new ẋ1, the kinetic energy lost), or `None` where the switch moves no mass.
#[inline(never)]
fn impact(p: &Plant, from: SwitchState, to: SwitchState, v: f64) -> Option<(f64, f64)> {
    let ke = |m: f64, v: f64| 0.5 * m * v * v;
    Some(match (from, to) {
        // Clutch 1 engages the shaft at rest: plastic impact (Eq. 4.11 inertia).
        (SwitchState::K1, SwitchState::K2) => {
            let v_new = p.m1 * v / (p.m1 + p.m2);
            (v_new, ke(p.m1, v) - ke(p.m1 + p.m2, v_new))
        }
        // Released from clutch 1 (shaft clamped to the base or left massless): its
        // kinetic energy is lost.
        (SwitchState::K2, _) => (v, ke(p.m2, v)),
        // The shaft moved with the massless connection point at ẋ2 = k1/(k1+k2) ẋ1.
        (SwitchState::Both, SwitchState::K2) => {
            let vs = v * p.k1 / (p.k1 + p.k2);
            let v_new = (p.m1 * v + p.m2 * vs) / (p.m1 + p.m2);
            (v_new, ke(p.m1, v) + ke(p.m2, vs) - ke(p.m1 + p.m2, v_new))
        }
        _ => return None,
    })
}

/// S = [1, 1]: (u1, u2) of the joined deformation u = u1 + u2 at the connection point's
/// equilibrium (Eq. 2.9), k1 u1 = k2 u2.
#[inline(always)]
fn series_split(p: &Plant, u: f64) -> (f64, f64) {
    (u * p.k2 / (p.k1 + p.k2), u * p.k1 / (p.k1 + p.k2))
}

/// S = [1, 1]: the connection point snaps to the equilibrium of Eq. 2.9. The joined
/// deformation u = u1 + u2 and the spring energy lost.
#[inline(never)]
fn join_springs(p: &Plant, u1: f64, u2: f64) -> (f64, f64) {
    let (k1, k2) = (p.k1, p.k2);
    let before = 0.5 * (k1 * u1 * u1 + k2 * u2 * u2);
    let u = u1 + u2;
    let (n1, n2) = series_split(p, u);
    (u, before - 0.5 * (k1 * n1 * n1 + k2 * n2 * n2))
}

/// The engine proper, generic over the storage of w so that the per-sample path is
/// compiled once per dimension.
struct Core<W: Augmented> {
    plant: Plant,
    disturbance: Disturbance,
    base: Option<BaseMotion>,
    ts: f64,
    track_energy: bool,
    /// Frequencies of the exosystem pairs: force harmonics, then base harmonics.
    exo: Exo,
    /// The active subsystem per state (indexed by `SwitchState::index`).
    oscs: [Oscillator; 3],
    /// Full-period propagators of the frictionless subsystems per state, built on first use.
    kernels: [Option<W::Kernel>; 3],
    /// Full-period propagators per [state][σ slot] for friction, built on first use.
    props: [[Option<Propagator>; 3]; 3],
    /// What every period changes.
    hot: Hot<W>,
    /// t_on while the step is still off, else +∞.
    step_on: f64,
    /// t_off while the base motion is on, else +∞.
    base_off: f64,
    /// The constant part of x0 now (c0 while the base motion is on, else 0).
    base_offset: f64,
    /// A law's switch inside the current period: its instant (∞: none) and state.
    switch_at: f64,
    switch_state: SwitchState,
    /// The next knot of a table after t (∞: none).
    knot_at: f64,
    /// min(step_on, base_off, switch_at, knot_at): the next breakpoint, where a period is
    /// split.
    next_break: f64,
    /// Whether there is a base motion (else x0 = ẋ0 = 0 without reading w).
    has_base: bool,
    /// (max(k1, k2), m1 + m2): the bound of the energies checked finite each step.
    energy_scale: (f64, f64),
}

impl<W: Augmented> Core<W> {
    /// From validated arguments (plant, disturbance, base, ts, initial, track_energy).
    fn new(
        (plant, disturbance, base, ts, initial, track_energy): (
            Plant,
            Disturbance,
            Option<BaseMotion>,
            f64,
            State,
            bool,
        ),
    ) -> Self {
        let exo = Exo {
            force: disturbance.harmonics.iter().map(|h| h.omega).collect(),
            base: base
                .iter()
                .flat_map(|b| b.harmonics.iter().map(|h| h.omega))
                .collect(),
            force_ramp: disturbance.table.is_some(),
            base_ramp: base.as_ref().is_some_and(|b| b.table.is_some()),
        };
        let mut w = W::zeros(exo.dim());
        w.as_mut()[U] = initial.u1();
        w.as_mut()[V] = initial.v1;
        w.as_mut()[ONE] = 1.0;
        let oscs =
            [SwitchState::K1, SwitchState::K2, SwitchState::Both].map(|s| plant.subsystem(s));
        let energy_scale = (plant.k1.max(plant.k2), plant.m1 + plant.m2);
        let step_on = match disturbance.step {
            Some(s) if s.t_on > 0.0 => s.t_on,
            _ => f64::INFINITY,
        };
        let (base_off, base_offset) = match &base {
            Some(b) if b.is_on(0.0) => (b.t_off, b.offset),
            _ => (f64::INFINITY, 0.0),
        };
        let x0 = base.as_ref().map_or(0.0, |b| b.displacement(0.0));
        let mut e = Core {
            plant,
            disturbance,
            base,
            ts,
            track_energy,
            exo,
            oscs,
            kernels: Default::default(),
            props: Default::default(),
            hot: Hot {
                w,
                books: EnergyBooks::default(),
                n: 0,
                t: 0.0,
                active: SwitchState::K1,
                held: initial.x2 - x0,
            },
            step_on,
            base_off,
            base_offset,
            switch_at: f64::INFINITY,
            switch_state: SwitchState::K1,
            knot_at: f64::INFINITY,
            next_break: f64::INFINITY,
            has_base: false,
            energy_scale,
        };
        e.has_base = e.base.is_some();
        e.knot_at = e.next_knot(0.0);
        e.next_break = e.breakpoint();
        e.sync_exosystem();
        e.build_kernel();
        e
    }

    #[inline(always)]
    fn w(&self) -> &[f64] {
        self.hot.w.as_ref()
    }
    #[inline(always)]
    fn w_mut(&mut self) -> &mut [f64] {
        self.hot.w.as_mut()
    }

    /// Deformations (u1, u2).
    #[inline]
    fn deformations(&self) -> (f64, f64) {
        self.hot.deformations(&self.plant)
    }

    /// x0 = c0 + Σ p_j over the base pairs.
    #[inline(always)]
    fn base_displacement(&self) -> f64 {
        self.base_displacement_at::<true>(&self.hot)
    }
    /// `B`: whether the engine may have a base motion; without (`false`) the signals of one
    /// are compiled out, and w is read at constant indices only.
    #[inline(always)]
    fn base_displacement_at<const B: bool>(&self, h: &Hot<W>) -> f64 {
        if !(B && self.has_base) {
            return 0.0;
        }
        self.base_offset + self.exo.base_oscillation(h.w.as_ref())
    }

    /// ẋ0 = Σ Ω_j q_j over the base pairs.
    #[inline(always)]
    fn base_velocity_at<const B: bool>(&self, h: &Hot<W>) -> f64 {
        if !(B && self.has_base) {
            return 0.0;
        }
        self.exo.base_velocity(h.w.as_ref())
    }

    #[inline]
    fn state(&self) -> State {
        let (u1, u2) = self.deformations();
        let x0 = self.base_displacement();
        State {
            x1: u1 + u2 + x0,
            v1: self.w()[V],
            x2: u2 + x0,
        }
    }

    #[inline(always)]
    fn observe(&self) -> Observation {
        self.observe_at::<true>(&self.hot)
    }
    #[inline(always)]
    fn observe_at<const B: bool>(&self, h: &Hot<W>) -> Observation {
        let (u1, u2) = h.deformations(&self.plant);
        let (x0, v0) = if B && self.has_base {
            (
                self.base_displacement_at::<B>(h),
                self.base_velocity_at::<B>(h),
            )
        } else {
            (0.0, 0.0)
        };
        Observation {
            n: h.n,
            t: h.t,
            x1: u1 + u2 + x0,
            v1: h.w.as_ref()[V],
            x2: u2 + x0,
            x0,
            v0,
        }
    }

    /// F = F0 + Σ p_j over the force pairs (+ the force ramp's r).
    #[inline]
    fn forcing_at<const B: bool>(&self, h: &Hot<W>) -> f64 {
        let w = h.w.as_ref();
        // Without base pairs or ramps every pair is a force pair (a constant for array
        // storage).
        if (B && self.has_base) || (W::RAMPS && self.exo.force_ramp) {
            let ramp = self.exo.force_ramp().map_or(0.0, |r| w[r]);
            let pairs = self.exo.force.len();
            return ramp + w[STEP] + (0..pairs).map(|j| w[p_index(j)]).sum::<f64>();
        }
        let pairs = (w.len() - p_index(0)) / 2;
        w[STEP] + (0..pairs).map(|j| w[p_index(j)]).sum::<f64>()
    }

    #[inline(always)]
    fn sample(&self) -> Sample {
        self.sample_at::<true>(&self.hot)
    }
    /// Inlined into the run loop, which is then one function with no call per sample: the
    /// observer's builder computes only the fields it reads, where it reads them.
    #[inline(always)]
    fn sample_at<const B: bool>(&self, h: &Hot<W>) -> Sample {
        let (u1, u2) = h.deformations(&self.plant);
        let p = &self.plant;
        let osc = &self.oscs[h.active.index()];
        let w = h.w.as_ref();
        let v = w[V];
        let x0 = self.base_displacement_at::<B>(h);
        Sample {
            n: h.n,
            t: h.t,
            state: State {
                x1: u1 + u2 + x0,
                v1: v,
                x2: u2 + x0,
            },
            u1,
            u2,
            x0,
            v0: self.base_velocity_at::<B>(h),
            force: self.forcing_at::<B>(h),
            spring_force: osc.stiffness * w[U],
            kinetic: 0.5 * osc.mass * v * v,
            spring1: 0.5 * p.k1 * u1 * u1,
            spring2: 0.5 * p.k2 * u2 * u2,
            books: h.books,
        }
    }

    /// Sets the exosystem states from the disturbance at the current time.
    #[inline(never)]
    fn sync_exosystem(&mut self) {
        let t = self.hot.t;
        let level = self.disturbance.step_level(t);
        let on = self.base_is_on();
        let w = self.hot.w.as_mut();
        w[STEP] = level;
        linear::set_pairs(w, 0, &self.disturbance.harmonics, t, true);
        if let Some(b) = &self.base {
            linear::set_pairs(w, self.exo.force.len(), &b.harmonics, t, on);
        }
        self.set_ramps(t);
    }

    /// Whether the base motion is still on (it switches off at t_off).
    fn base_is_on(&self) -> bool {
        self.base_off.is_finite() || self.base.as_ref().is_some_and(|b| b.t_off.is_infinite())
    }

    /// The tables' ramps (r, ṙ) at t from the tables; a base's is zero once it is off.
    fn set_ramps(&mut self, t: f64) {
        let on = self.base_is_on();
        let w = self.hot.w.as_mut();
        if let (Some(r), Some(tb)) = (self.exo.force_ramp(), &self.disturbance.table) {
            (w[r], w[r + 1]) = (tb.value(t), tb.slope(t));
        }
        if let (Some(r), Some(tb)) = (
            self.exo.base_ramp(),
            self.base.as_ref().and_then(|b| b.table.as_ref()),
        ) {
            (w[r], w[r + 1]) = if on {
                (tb.value(t), tb.slope(t))
            } else {
                (0.0, 0.0)
            };
        }
    }

    /// The first knot of either table after t (∞: none).
    fn next_knot(&self, t: f64) -> f64 {
        let force = self.disturbance.table.as_ref().map(|tb| tb.next_knot(t));
        let base = self
            .base
            .as_ref()
            .and_then(|b| b.table.as_ref())
            .map(|tb| tb.next_knot(t));
        force.into_iter().chain(base).fold(f64::INFINITY, f64::min)
    }

    /// The next breakpoint: min(step_on, base_off, switch_at, knot_at).
    fn breakpoint(&self) -> f64 {
        self.step_on
            .min(self.base_off)
            .min(self.switch_at)
            .min(self.knot_at)
    }

    /// Applies every breakpoint at or before t: the step switches on, the base motion
    /// switches off (x0 → 0; the active deformation takes up any jump of x0).
    #[inline(never)]
    fn apply_breaks(&mut self, t: f64) {
        if self.step_on <= t {
            self.step_on = f64::INFINITY;
            self.w_mut()[STEP] = self.disturbance.step_level(t);
        }
        if self.base_off <= t {
            let before = self.base_displacement();
            self.base_off = f64::INFINITY;
            self.base_offset = 0.0;
            let nf = self.exo.force.len();
            for j in 0..self.exo.base.len() {
                let i = p_index(nf + j);
                self.w_mut()[i] = 0.0;
                self.w_mut()[i + 1] = 0.0;
            }
            if let Some(r) = self.exo.base_ramp() {
                (self.w_mut()[r], self.w_mut()[r + 1]) = (0.0, 0.0);
            }
            self.w_mut()[U] += before;
        }
        if self.knot_at <= t {
            // A table's knot: its ramps restart from the table (a held base's jump of x0
            // is taken up by the active deformation, as at t_off).
            let before = self.base_displacement();
            self.set_ramps(t);
            let after = self.base_displacement();
            self.w_mut()[U] += before - after;
            self.knot_at = self.next_knot(t);
        }
        if self.switch_at <= t {
            self.switch_at = f64::INFINITY;
            if self.switch_state != self.hot.active {
                self.switch_to(self.switch_state);
            }
        }
        self.next_break = self.breakpoint();
    }

    /// Applies the law's command at a sampling instant ([`Hot::switch`]), building the new
    /// subsystem's kernel on its first use. The new active deformation.
    #[inline]
    fn switch_to(&mut self, to: SwitchState) -> f64 {
        let u = self.hot.switch(&self.plant, to);
        if self.kernels[to.index()].is_none() {
            self.build_kernel();
        }
        u
    }

    /// Builds the full-period kernel of the active subsystem if it is frictionless.
    #[inline(never)]
    fn build_kernel(&mut self) {
        let i = self.hot.active.index();
        let osc = self.oscs[i];
        if osc.coulomb == 0.0 && self.kernels[i].is_none() {
            let p = Propagator::new(&osc, 0.0, &self.exo, self.ts, self.track_energy);
            self.kernels[i] = Some(W::kernel(p, self.disturbance.step.is_none()));
        }
    }

    /// The full-period propagator with slip sign σ, built on first use.
    fn propagator(&mut self, sigma: f64) -> &Propagator {
        let osc = self.oscs[self.hot.active.index()];
        let slot = &mut self.props[self.hot.active.index()][sigma_slot(sigma)];
        slot.get_or_insert_with(|| {
            Propagator::new(&osc, sigma, &self.exo, self.ts, self.track_energy)
        })
    }

    /// [`ExactEngine::step`].
    #[inline(always)]
    fn step(&mut self, command: SwitchState) -> Result<(), ModelError> {
        // The kernel is handed the switch's new deformation as a value, not by reloading it.
        let u = if command != self.hot.active {
            self.switch_to(command)
        } else {
            self.w()[U]
        };
        let i = self.hot.active.index();
        match &self.kernels[i] {
            // The common case, kept free of the friction and breakpoint branches.
            Some(k) if self.hot.t + self.ts <= self.next_break => {
                self.hot
                    .lean_step::<false>(k, self.track_energy, self.oscs[i].damping, u);
            }
            _ => self.step_general(),
        }
        self.hot.tick(self.ts);
        if self.due_at(&self.hot) {
            self.catch_up();
        }
        self.check_bound()
    }

    /// Whether every kernel built so far is [`Augmented::lossless`].
    fn kernels_lossless(&self) -> bool {
        self.kernels.iter().flatten().all(W::lossless)
    }

    /// Whether the next period is one full-period kernel step: the active subsystem is
    /// frictionless and no breakpoint falls inside the period (where the stretch starts).
    #[inline(always)]
    fn lean_fits(&self) -> bool {
        self.kernels[self.hot.active.index()].is_some() && self.hot.t + self.ts <= self.next_break
    }

    /// Whether the exosystem is due for its resync or a breakpoint on the sampling grid is
    /// reached ([`Core::catch_up`]).
    #[inline(always)]
    fn due_at(&self, h: &Hot<W>) -> bool {
        h.n.is_multiple_of(RESYNC_EVERY) || self.next_break <= h.t
    }

    #[inline(never)]
    fn catch_up(&mut self) {
        if self.hot.n.is_multiple_of(RESYNC_EVERY) {
            self.sync_exosystem();
        }
        if self.next_break <= self.hot.t {
            // A breakpoint on the sampling grid acts at the sample (none inside the period).
            self.apply_breaks(self.hot.t);
        }
    }

    /// Whether the sample's energies are finite: k_max (u² + held²) + m_max v² bounds twice
    /// every energy of the sample, so while it is finite they are; the books are sums of
    /// the same.
    #[inline(always)]
    fn bounded_at(&self, h: &Hot<W>) -> bool {
        let w = h.w.as_ref();
        let (k, m) = self.energy_scale;
        let b = &h.books;
        let books = b.work_disturbance + b.work_base + b.viscous + b.coulomb + b.clutch;
        let bound = k * (w[U] * w[U] + h.held * h.held) + m * w[V] * w[V] + books;
        bound.is_finite()
    }

    #[inline(always)]
    fn check_bound(&self) -> Result<(), ModelError> {
        if self.bounded_at(&self.hot) {
            Ok(())
        } else {
            Err(self.diverged())
        }
    }

    /// The state's divergence, or the first signal or energy that overflowed.
    #[cold]
    fn diverged(&self) -> ModelError {
        let s = self.state();
        if s.x1.is_finite() && s.v1.is_finite() && s.x2.is_finite() {
            let sample = self.sample();
            if let Some(what) = sample.non_finite() {
                return sample.diverged(what);
            }
        }
        ModelError::Diverged {
            t: self.hot.t,
            x1: s.x1,
            v1: s.v1,
            x2: s.x2,
        }
    }

    /// [`Engine::step_scheduled`]: the switch joins the period's breakpoints. Kept out of
    /// line so that the common path's loop inlines only [`Core::step`].
    #[inline(never)]
    fn step_scheduled(
        &mut self,
        command: SwitchState,
        switch: ScheduledSwitch,
    ) -> Result<(), ModelError> {
        if switch.t > self.hot.t && switch.t <= self.hot.t + self.ts {
            self.switch_at = switch.t;
            self.switch_state = switch.state;
            self.next_break = self.next_break.min(switch.t);
        }
        let r = self.step(command);
        // A switch after t_{n+1} (by rounding of t_n + T_s) is the law's to decide again.
        if self.switch_at.is_finite() {
            self.switch_at = f64::INFINITY;
            self.next_break = self.breakpoint();
        }
        r
    }

    /// One period with friction or with breakpoints inside it (the step switching on, the
    /// base motion switching off, a table's knots), split at each.
    #[inline(never)]
    fn step_general(&mut self) {
        let (t0, t1) = (self.hot.t, self.hot.t + self.ts);
        let mut at = t0;
        while self.next_break > at && self.next_break < t1 {
            let tb = self.next_break;
            self.advance(tb - at);
            self.apply_breaks(tb);
            at = tb;
        }
        if at == t0 {
            self.advance(self.ts);
        } else {
            self.advance(t1 - at);
        }
    }

    /// Advances by τ ≤ T_s inside one sampling period.
    fn advance(&mut self, tau: f64) {
        let i = self.hot.active.index();
        let osc = self.oscs[i];
        if osc.coulomb > 0.0 {
            self.advance_with_friction(&osc, tau);
        } else if tau == self.ts {
            let k = self.kernels[i].as_ref().expect("built on switching");
            let u = self.w()[U];
            let integrals = W::apply::<false>(k, &mut self.hot.w, u);
            if self.track_energy {
                self.book(&osc, integrals);
            }
        } else {
            self.propagate_segment(&osc, 0.0, tau);
        }
    }

    #[inline]
    fn book(&mut self, osc: &Oscillator, i: linear::StepIntegrals) {
        book(&mut self.hot.books, osc.damping, i);
    }

    /// Propagates with slip sign σ over τ (any τ), booking work and losses.
    fn propagate_segment(&mut self, osc: &Oscillator, sigma: f64, tau: f64) {
        if tau <= 0.0 {
            return;
        }
        let u0 = self.w()[U];
        let i = if tau == self.ts {
            self.propagator(sigma);
            let slot = &self.props[self.hot.active.index()][sigma_slot(sigma)];
            slot.as_ref()
                .expect("built above")
                .apply(self.hot.w.as_mut())
        } else {
            Propagator::new(osc, sigma, &self.exo, tau, self.track_energy)
                .apply(self.hot.w.as_mut())
        };
        if self.track_energy {
            self.book(osc, i);
            self.hot.books.coulomb += sigma * osc.coulomb * (self.w()[U] - u0);
        }
    }

    /// Net non-friction force on the payload at rest, τ from now: F(t+τ) − k u.
    fn net_force_at_rest(&self, osc: &Oscillator, tau: f64) -> f64 {
        let w = self.w();
        let mut f = w[STEP];
        if let Some(r) = self.exo.force_ramp() {
            f += w[r] + w[r + 1] * tau;
        }
        for (j, om) in self.exo.force.iter().enumerate() {
            let (s, c) = (om * tau).sin_cos();
            f += w[p_index(j)] * c + w[p_index(j) + 1] * s;
        }
        f - osc.stiffness * w[U]
    }

    /// Scan step that cannot step over two sign changes: an eighth of the shortest period.
    fn scan_step(&self, osc: &Oscillator) -> f64 {
        let w0 = (osc.stiffness / osc.mass)
            .sqrt()
            .max(osc.damping / (2.0 * osc.mass));
        let wmax = self.exo.omegas().fold(w0, f64::max);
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
            let v = self.w()[V];
            let sigma = if v != 0.0 {
                v.signum()
            } else {
                let net = self.net_force_at_rest(osc, 0.0);
                if net.abs() > osc.coulomb {
                    net.signum()
                } else {
                    let g = |t: f64| self.net_force_at_rest(osc, t).abs() - osc.coulomb;
                    let t_break = first_root(|t| g(t) > 0.0, g, remaining, h);
                    let dt = t_break.unwrap_or(remaining);
                    self.rest(dt);
                    remaining -= dt;
                    continue;
                }
            };
            remaining -= self.slip(osc, sigma, remaining, h);
        }
        // A Zeno sequence of reversals: the payload is at rest in all but name.
        self.w_mut()[V] = 0.0;
        self.rest(remaining);
    }

    /// At rest for τ: only the exosystem moves, the disturbance does no work.
    fn rest(&mut self, tau: f64) {
        let rot: Vec<(f64, f64)> = self
            .exo
            .omegas()
            .map(|om| ((om * tau).cos(), (om * tau).sin()))
            .collect();
        linear::rotate(&rot, self.hot.w.as_mut());
        self.exo.slide_ramps(self.hot.w.as_mut(), tau);
    }

    /// Slips with sign σ until the velocity reverses (then ẋ1 = 0) or for `total`;
    /// returns the time advanced.
    fn slip(&mut self, osc: &Oscillator, sigma: f64, total: f64, h: f64) -> f64 {
        self.propagator(sigma);
        let full = self.props[self.hot.active.index()][sigma_slot(sigma)]
            .as_ref()
            .expect("built above");
        let w0 = self.hot.w.as_ref();
        let v_at = |t: f64| -> f64 {
            if t == full.tau {
                full.velocity_after(w0)
            } else {
                Propagator::new(osc, sigma, &self.exo, t, false).velocity_after(w0)
            }
        };
        let g = |t: f64| -sigma * v_at(t);
        match first_root(|t| g(t) >= 0.0, g, total, h) {
            Some(t_rev) => {
                self.propagate_segment(osc, sigma, t_rev);
                self.w_mut()[V] = 0.0;
                t_rev
            }
            None => {
                self.propagate_segment(osc, sigma, total);
                total
            }
        }
    }
}

/// A step's work and losses into the books; `damping` of the active subsystem [N·s/m].
/// A form the step lacks is skipped, which leaves its book as adding its zero would: a book
/// starts at +0 and a sum is −0 only if both terms are, so no book is ever −0.
#[inline(always)]
fn book(books: &mut EnergyBooks, damping: f64, i: linear::StepIntegrals) {
    if let Some(w) = i.work {
        books.work_disturbance += w;
    }
    if let Some(w) = i.work_base {
        books.work_base += w;
    }
    if let Some(v) = i.vsq {
        books.viscous += damping * v;
    }
}

/// The core as an engine: [`Engine::run`]'s loop compiled once per storage, with observe,
/// sample and step inlined.
impl<W: Augmented> Engine for Core<W>
where
    Core<W>: Send,
{
    #[inline(always)]
    fn observe(&self) -> Observation {
        Core::observe(self)
    }
    #[inline(always)]
    fn sample(&self) -> Sample {
        Core::sample(self)
    }
    #[inline(always)]
    fn step(&mut self, command: SwitchState) -> Result<(), ModelError> {
        Core::step(self, command)
    }
    fn guards_its_signals(&self) -> bool {
        true
    }
    fn step_scheduled(
        &mut self,
        command: SwitchState,
        switch: ScheduledSwitch,
    ) -> Result<(), ModelError> {
        Core::step_scheduled(self, command, switch)
    }
    /// [`Engine::run`]: the loop of [`run_loop`], with the common period (one full-period
    /// kernel step, after a switch between built kernels or not, nothing due) in a stretch of
    /// its own over a local copy of the core's [`Hot`] state: no call out of line and no
    /// store into the core per period. Every other period is [`Core::step`]'s.
    #[inline(always)]
    fn run<L: SwitchingLaw + ?Sized>(
        &mut self,
        law: &mut L,
        samples: u64,
        mut observer: impl Observer,
    ) -> Result<(), ModelError> {
        let first = self.sample();
        if let Some(what) = first.non_finite() {
            return Err(first.diverged(what));
        }
        let mut k = 0;
        loop {
            let decision = law.decide(&self.observe());
            if !observer.on_sample(
                #[inline(always)]
                || self.sample(),
                &decision,
            ) || k == samples
            {
                return Ok(());
            }
            Engine::apply(self, &decision)?;
            k += 1;
            if !W::CHEAP_COPY || !self.lean_fits() {
                continue;
            }
            let n = self.hot.n;
            let stops = Stops::new(self, n, n + (samples - k));
            // Compiled apart without a base motion, where w is read at constant indices only,
            // and for kernels that are all lossless (no shape tested per period): a kernel is
            // built only outside a stretch, so those it may use are the ones here now. Each
            // version has a copy of its own, which the compiler keeps in registers; one copy
            // shared with the version that reads w at run-time indices would stay in memory.
            macro_rules! stretch_as {
                ($b:literal, $lossless:literal) => {{
                    let mut h = self.hot.clone();
                    let exit = self.stretch::<$b, $lossless, _>(
                        &mut h,
                        law,
                        &mut observer,
                        &mut k,
                        samples,
                        &stops,
                    );
                    self.hot = h;
                    exit
                }};
            }
            let exit = if self.has_base {
                stretch_as!(true, false)
            } else if self.kernels_lossless() {
                stretch_as!(false, true)
            } else {
                stretch_as!(false, false)
            };
            match exit {
                Exit::Done => return Ok(()),
                Exit::Apply(decision) => {
                    Engine::apply(self, &decision)?;
                    k += 1;
                }
                Exit::CatchUp => {
                    self.catch_up();
                    self.check_bound()?;
                }
                Exit::Diverged => return Err(self.diverged()),
            }
        }
    }
}

/// Why a stretch of [`Core::run`] ended.
enum Exit {
    Done,
    Apply(Decision),
    CatchUp,
    Diverged,
}

impl<W: Augmented> Core<W> {
    /// The common periods from the copy `h` on until `stops` or a period the stretch does not
    /// take; `k` samples of `samples` done. `B`: whether the engine may have a base motion;
    /// `LOSSLESS`: whether every built kernel is [`Augmented::lossless`].
    #[inline(always)]
    fn stretch<const B: bool, const LOSSLESS: bool, L: SwitchingLaw + ?Sized>(
        &self,
        h: &mut Hot<W>,
        law: &mut L,
        observer: &mut impl Observer,
        k: &mut u64,
        samples: u64,
        stops: &Stops,
    ) -> Exit {
        let (ts, books) = (self.ts, self.track_energy);
        loop {
            let decision = law.decide(&self.observe_at::<B>(h));
            if !observer.on_sample(
                #[inline(always)]
                || self.sample_at::<B>(h),
                &decision,
            ) {
                return Exit::Done;
            }
            if h.n == stops.before {
                // The run's last sample, or a period that would cross the breakpoint.
                return if *k == samples {
                    Exit::Done
                } else {
                    Exit::Apply(decision)
                };
            }
            if decision.scheduled.is_some() {
                return Exit::Apply(decision);
            }
            // One arm a state, each with its kernel at a constant place: the period's loads
            // wait for the predicted branch, not for the law's decision to be computed.
            macro_rules! period_in {
                ($to:expr) => {{
                    let Some(kernel) = &self.kernels[$to.index()] else {
                        return Exit::Apply(decision);
                    };
                    let u = if $to != h.active {
                        h.switch(&self.plant, $to)
                    } else {
                        h.w.as_ref()[U]
                    };
                    h.lean_step::<LOSSLESS>(kernel, books, self.oscs[$to.index()].damping, u);
                }};
            }
            match decision.state {
                SwitchState::K1 => period_in!(SwitchState::K1),
                SwitchState::K2 => period_in!(SwitchState::K2),
                SwitchState::Both => period_in!(SwitchState::Both),
            }
            h.tick(ts);
            *k += 1;
            if h.n == stops.due {
                return Exit::CatchUp;
            }
            if !self.bounded_at(h) {
                return Exit::Diverged;
            }
        }
    }
}

/// Where the run loop's stretch (from sample `n0`, k and n advancing together) stops, found
/// once at its start so that a period tests n against two numbers: exactly where the tests of
/// [`Core::step`] would stop it, since t_n = n T_s and both tests are monotone in n.
struct Stops {
    /// The first n ≥ n0 not stepped in the stretch: the run's last sample, or the first whose
    /// period would cross the next breakpoint (t_n + T_s > the breakpoint).
    before: u64,
    /// The first n > n0 at which [`Core::due_at`] holds (the resync, a breakpoint reached).
    due: u64,
}

impl Stops {
    fn new<W: Augmented>(core: &Core<W>, n0: u64, last: u64) -> Self {
        let (ts, b) = (core.ts, core.next_break);
        let t = |n: u64| n as i64 as f64 * ts;
        let guess = b / ts;
        let crossing = first_where(n0, last, guess - 1.0, |n| t(n) + ts > b);
        let reached = first_where(n0, last, guess, |n| b <= t(n));
        let resync = (n0 / RESYNC_EVERY + 1) * RESYNC_EVERY;
        Stops {
            before: crossing.min(last),
            due: reached.min(resync),
        }
    }
}

/// The first n in (from, to] at which the monotone `p` holds (false before, true from there
/// on), else to + 1; searched from `guess`, which t_n = n T_s puts within a step or two of it.
fn first_where(from: u64, to: u64, guess: f64, p: impl Fn(u64) -> bool) -> u64 {
    let mut n = if !(guess > (from + 1) as f64) {
        from + 1
    } else if guess >= (to + 1) as f64 {
        to + 1
    } else {
        guess as u64
    };
    while n > from + 1 && p(n - 1) {
        n -= 1;
    }
    while n <= to && !p(n) {
        n += 1;
    }
    n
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

/// A plant advanced sampling period by sampling period under a held switch state: the
/// [`ExactEngine`], or a user's engine (a plant plugin of the `fours` CLI, e.g.
/// plugins/hardening-springs). Every law runs on any engine through [`simulate`].
pub trait Engine: Send {
    /// What a law samples at t_n.
    fn observe(&self) -> Observation;
    /// Every signal at t_n.
    fn sample(&self) -> Sample;
    /// Applies the law's command and advances one sampling period to t_{n+1}.
    fn step(&mut self, command: SwitchState) -> Result<(), ModelError>;
    /// Like [`Engine::step`], switching to `switch.state` at `switch.t` if it falls inside the
    /// period (at t_{n+1}: at that sample; later: not at all). An engine that switches only at
    /// sampling instants keeps this default, which refuses.
    fn step_scheduled(
        &mut self,
        command: SwitchState,
        switch: ScheduledSwitch,
    ) -> Result<(), ModelError> {
        let _ = (command, switch);
        Err(ModelError::Unsupported(
            "switch inside a sampling period (a law that schedules its switches, such as psss_open)",
        ))
    }
    /// [`Engine::step`] or [`Engine::step_scheduled`], as the decision asks.
    #[inline(always)]
    fn apply(&mut self, decision: &Decision) -> Result<(), ModelError> {
        match decision.scheduled {
            None => self.step(decision.state),
            Some(switch) => self.step_scheduled(decision.state, switch),
        }
    }
    /// Whether [`Engine::step`] itself fails for any non-finite signal or energy of the
    /// next sample, so that [`Engine::run`] need not look at every sample's (the exact
    /// engine: its energies are bounded by its state's squares).
    fn guards_its_signals(&self) -> bool {
        false
    }
    /// [`simulate`]'s loop, compiled per engine, law and observer; an engine may run it
    /// faster.
    /// Any non-finite signal or energy ends the run at its sample, before the observer sees it.
    fn run<L: SwitchingLaw + ?Sized>(
        &mut self,
        law: &mut L,
        samples: u64,
        observer: impl Observer,
    ) -> Result<(), ModelError>
    where
        Self: Sized,
    {
        if self.guards_its_signals() {
            run_loop::<Self, L, false>(self, law, samples, observer)
        } else {
            run_loop::<Self, L, true>(self, law, samples, observer)
        }
    }
}

/// [`Engine::run`]'s loop; `CHECK` looks at every sample's signals and energies (an engine
/// that guards them itself is spared the work, and its unused signals stay uncomputed).
#[inline(always)]
fn run_loop<E: Engine + ?Sized, L: SwitchingLaw + ?Sized, const CHECK: bool>(
    engine: &mut E,
    law: &mut L,
    samples: u64,
    mut observer: impl Observer,
) -> Result<(), ModelError> {
    // The initial sample too: a guarding engine checks only what its steps make.
    let first = engine.sample();
    if let Some(what) = first.non_finite() {
        return Err(first.diverged(what));
    }
    for k in 0..=samples {
        let decision = law.decide(&engine.observe());
        let go_on = if CHECK {
            let sample = engine.sample();
            if let Some(what) = sample.non_finite() {
                return Err(sample.diverged(what));
            }
            observer.on_sample(
                #[inline(always)]
                || sample,
                &decision,
            )
        } else {
            observer.on_sample(
                #[inline(always)]
                || engine.sample(),
                &decision,
            )
        };
        if !go_on || k == samples {
            break;
        }
        engine.apply(&decision)?;
    }
    Ok(())
}

/// A plugin's engine behind a box runs like any other.
impl Engine for Box<dyn Engine> {
    fn observe(&self) -> Observation {
        (**self).observe()
    }
    fn guards_its_signals(&self) -> bool {
        (**self).guards_its_signals()
    }
    fn sample(&self) -> Sample {
        (**self).sample()
    }
    fn step(&mut self, command: SwitchState) -> Result<(), ModelError> {
        (**self).step(command)
    }
    fn step_scheduled(
        &mut self,
        command: SwitchState,
        switch: ScheduledSwitch,
    ) -> Result<(), ModelError> {
        (**self).step_scheduled(command, switch)
    }
}

impl Engine for ExactEngine {
    fn observe(&self) -> Observation {
        ExactEngine::observe(self)
    }
    fn guards_its_signals(&self) -> bool {
        true
    }
    fn sample(&self) -> Sample {
        ExactEngine::sample(self)
    }
    fn step(&mut self, command: SwitchState) -> Result<(), ModelError> {
        ExactEngine::step(self, command)
    }
    fn step_scheduled(
        &mut self,
        command: SwitchState,
        switch: ScheduledSwitch,
    ) -> Result<(), ModelError> {
        with_core!(&mut self.0, c => c.step_scheduled(command, switch))
    }
    /// The core's loop, dispatched on its storage once.
    fn run<L: SwitchingLaw + ?Sized>(
        &mut self,
        law: &mut L,
        samples: u64,
        observer: impl Observer,
    ) -> Result<(), ModelError> {
        with_core!(&mut self.0, c => c.run(law, samples, observer))
    }
}

/// Runs `samples` sampling periods: at each t_n the law decides from the sampled state,
/// `on_sample` sees the state at t_n with that decision, and the engine advances. The final
/// state at t_N is reported too. `on_sample` returns false to stop early.
/// A law of a known type (`&mut VelocityZeroCrossing`) is compiled into the loop; a
/// `&mut dyn SwitchingLaw` (a scene's or a plugin's law) is called through its vtable.
pub fn simulate<L: SwitchingLaw + ?Sized>(
    engine: &mut impl Engine,
    law: &mut L,
    samples: u64,
    on_sample: impl FnMut(&Sample, &Decision) -> bool,
) -> Result<(), ModelError> {
    engine.run(law, samples, EverySample(on_sample))
}

/// What a run hands each sample to, with the law's decision at it: [`simulate`]'s closure
/// (through [`EverySample`]), or an observer that needs the whole sample only at some instants
/// (the CLI's decimated outputs, which keep one sample in thousands).
pub trait Observer {
    /// `sample` builds the sample at t_n, the same each time it is called. Where the engine's
    /// loop is compiled with the observer (any engine but a boxed one), it computes the
    /// signals the observer reads where it reads them: a signal read only in a rare branch
    /// costs nothing elsewhere, where a `&Sample` handed over is built whole on every sample.
    /// Returns false to stop the run.
    fn on_sample(&mut self, sample: impl Fn() -> Sample, decision: &Decision) -> bool;
}

impl<O: Observer + ?Sized> Observer for &mut O {
    #[inline(always)]
    fn on_sample(&mut self, sample: impl Fn() -> Sample, decision: &Decision) -> bool {
        (**self).on_sample(sample, decision)
    }
}

/// A closure over the whole sample as an [`Observer`]: it is built on every sample.
pub struct EverySample<F>(pub F);

impl<F: FnMut(&Sample, &Decision) -> bool> Observer for EverySample<F> {
    #[inline(always)]
    fn on_sample(&mut self, sample: impl Fn() -> Sample, decision: &Decision) -> bool {
        (self.0)(&sample(), decision)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::disturbance::Harmonic;
    use crate::law::{Fixed, Pid, SwitchingSurface, VelocityZeroCrossing};
    use std::f64::consts::TAU;

    /// Cycles K1 → Both → K2 every 7 samples, so every clutch event occurs.
    struct Cycle;
    impl SwitchingLaw for Cycle {
        fn name(&self) -> &'static str {
            "cycle"
        }
        fn decide(&mut self, obs: &Observation) -> Decision {
            let state = match (obs.n / 7) % 3 {
                0 => SwitchState::K1,
                1 => SwitchState::Both,
                _ => SwitchState::K2,
            };
            Decision::held(state, 0.0)
        }
    }

    fn record(
        mut engine: ExactEngine,
        law: &mut dyn SwitchingLaw,
        samples: u64,
    ) -> Vec<(Sample, Decision)> {
        let mut out = Vec::new();
        simulate(&mut engine, law, samples, |s, d| {
            out.push((*s, *d));
            true
        })
        .unwrap();
        out
    }

    fn close(what: &str, n: u64, a: f64, b: f64) {
        assert!(
            (a - b).abs() <= 1e-12 * a.abs().max(1.0),
            "{what} at n = {n}: {a} vs {b}"
        );
    }

    /// Runs a scene on the unrolled storage and on the generic Vec storage and compares
    /// every signal of every sample.
    fn same_on_both_storages(
        plant: Plant,
        disturbance: Disturbance,
        ts: f64,
        initial: State,
        law: fn() -> Box<dyn SwitchingLaw>,
        samples: u64,
    ) {
        same_on_both_storages_with_base(plant, disturbance, None, ts, initial, law, samples)
    }

    fn same_on_both_storages_with_base(
        plant: Plant,
        disturbance: Disturbance,
        base: Option<BaseMotion>,
        ts: f64,
        initial: State,
        law: fn() -> Box<dyn SwitchingLaw>,
        samples: u64,
    ) {
        let fast = ExactEngine::with_base(
            plant.clone(),
            disturbance.clone(),
            base.clone(),
            ts,
            initial,
            true,
        )
        .unwrap();
        assert!(!matches!(fast.0, Cores::Any(_)), "the scene should unroll");
        let generic = ExactEngine(Cores::Any(Core::new((
            plant,
            disturbance,
            base,
            ts,
            initial,
            true,
        ))));
        let a = record(fast, law().as_mut(), samples);
        let b = record(generic, law().as_mut(), samples);
        assert_eq!(a.len(), b.len());
        for ((sa, da), (sb, db)) in a.iter().zip(&b) {
            let n = sa.n;
            assert_eq!((sa.n, da.state), (sb.n, db.state), "n = {n}");
            for (what, x, y) in [
                ("t", sa.t, sb.t),
                ("x1", sa.state.x1, sb.state.x1),
                ("v1", sa.state.v1, sb.state.v1),
                ("x2", sa.state.x2, sb.state.x2),
                ("x0", sa.x0, sb.x0),
                ("v0", sa.v0, sb.v0),
                ("work of the base", sa.books.work_base, sb.books.work_base),
                ("force", sa.force, sb.force),
                ("spring force", sa.spring_force, sb.spring_force),
                ("kinetic", sa.kinetic, sb.kinetic),
                ("work", sa.books.work_disturbance, sb.books.work_disturbance),
                ("viscous", sa.books.viscous, sb.books.viscous),
                ("coulomb", sa.books.coulomb, sb.books.coulomb),
                ("clutch", sa.books.clutch, sb.books.clutch),
                ("law variable", da.variable, db.variable),
            ] {
                close(what, n, x, y);
            }
        }
    }

    fn rig() -> Plant {
        Plant {
            m1: 0.121,
            m2: 0.008,
            k1: 0.15,
            k2: 0.156,
            d1: 0.0,
            d2: 0.0,
            coulomb1: 0.0,
            coulomb2: 0.0,
        }
        .with_damping_ratios(0.023, 0.02)
    }

    /// Builds the whole sample only at every 97th sample, and only x1 at the others.
    #[derive(Default)]
    struct Sparse {
        x1: Vec<f64>,
        whole: Vec<Sample>,
    }

    impl Observer for Sparse {
        fn on_sample(&mut self, sample: impl Fn() -> Sample, _: &Decision) -> bool {
            self.x1.push(sample().state.x1);
            if self.x1.len() % 97 == 1 {
                self.whole.push(sample());
            }
            true
        }
    }

    /// The run loop's samples, read sparsely, against stepping by hand: on the damped rig and
    /// on the same rig undamped, whose stretch is the one compiled for lossless kernels (the
    /// connection-point mass's impacts still book the clutch's losses).
    #[test]
    fn an_observer_that_builds_few_samples_sees_the_same_samples() {
        let ts = TAU / (100.0 * rig().omega0());
        let start = State {
            x1: 0.01,
            v1: 0.0,
            x2: 0.0,
        };
        let undamped = Plant {
            d1: 0.0,
            d2: 0.0,
            ..rig()
        };
        /// The surface law, with both springs engaged at every seventh sample: each of the
        /// stretch's three arms runs.
        struct ThreeStates(SwitchingSurface);
        impl SwitchingLaw for ThreeStates {
            fn name(&self) -> &'static str {
                "three states"
            }
            fn decide(&mut self, obs: &Observation) -> Decision {
                let d = self.0.decide(obs);
                if obs.n % 7 == 3 {
                    Decision::held(SwitchState::Both, d.variable)
                } else {
                    d
                }
            }
        }
        let surface = || SwitchingSurface { lambda: 1.1 };
        let laws: [&dyn Fn() -> Box<dyn SwitchingLaw>; 2] = [&|| Box::new(surface()), &|| {
            Box::new(ThreeStates(surface()))
        }];
        for ((plant, lossless), new_law) in [(rig(), false), (undamped, true)]
            .into_iter()
            .flat_map(|p| laws.iter().map(move |l| (p.clone(), *l)))
        {
            let engine = || {
                ExactEngine::new(
                    plant.clone(),
                    Disturbance::harmonic(0.05, 7.0),
                    ts,
                    start,
                    true,
                )
                .unwrap()
            };
            assert!(
                !matches!(engine().0, Cores::Any(_)),
                "the scene should unroll"
            );
            // The reference: step by step, no run loop.
            let (mut e, mut l, mut all, mut states) = (engine(), new_law(), vec![], [false; 3]);
            for k in 0..=5_000 {
                let d = l.decide(&e.observe());
                states[d.state.index()] = true;
                all.push(e.sample());
                if k < 5_000 {
                    e.apply(&d).unwrap();
                }
            }
            assert_eq!(states, [true, true, l.name() == "three states"]);
            let kernels_lossless = with_core!(&e.0, c => {
                c.kernels.iter().flatten().count() >= 2 && c.kernels_lossless()
            });
            assert_eq!(kernels_lossless, lossless, "{plant:?}");
            assert!(all.last().unwrap().books.clutch > 0.0, "impacts booked");
            let every: Vec<Sample> = all.iter().step_by(97).copied().collect();
            // The exact engine's own loop (its stretch), and the generic loop of a boxed engine.
            for boxed in [false, true] {
                let mut o = Sparse::default();
                if boxed {
                    let mut e: Box<dyn Engine> = Box::new(engine());
                    e.run(new_law().as_mut(), 5_000, &mut o).unwrap();
                } else {
                    engine().run(new_law().as_mut(), 5_000, &mut o).unwrap();
                }
                assert_eq!(o.x1.len(), all.len());
                assert!(o.x1.iter().zip(&all).all(|(x, s)| *x == s.state.x1));
                assert_eq!(o.whole, every);
            }
        }
    }

    proptest::proptest! {
        /// `first_where` finds what a scan of (from, to] finds, from any guess.
        #[test]
        fn first_where_finds_the_first_n_of_a_monotone_test(
            from in 0u64..1000,
            len in 0u64..1000,
            at in 0u64..2100,
            guess in -10.0..2100.0f64,
        ) {
            let to = from + len;
            let p = |n: u64| n >= at;
            let scan = (from + 1..=to).find(|&n| p(n)).unwrap_or(to + 1);
            proptest::prop_assert_eq!(first_where(from, to, guess, p), scan);
            proptest::prop_assert_eq!(first_where(from, to, f64::INFINITY, p), scan);
        }

        /// `book` skips the integrals a step lacks and leaves every book as adding their zero
        /// would, to the bit, whatever the values and their order.
        #[test]
        fn skipping_an_absent_integral_books_what_adding_its_zero_would(
            steps in proptest::collection::vec(
                [(); 3].map(|_| proptest::option::of(proptest::prop_oneof![
                    proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL,
                    proptest::strategy::Just(0.0),
                    proptest::strategy::Just(-0.0),
                ])),
                0..40,
            ),
            damping in 0.0..10.0f64,
        ) {
            let (mut skipped, mut added) = (EnergyBooks::default(), EnergyBooks::default());
            for [work, vsq, work_base] in steps {
                book(&mut skipped, damping, linear::StepIntegrals { work, vsq, work_base });
                added.work_disturbance += work.unwrap_or(0.0);
                added.work_base += work_base.unwrap_or(0.0);
                added.viscous += damping * vsq.unwrap_or(0.0);
            }
            let bits =
                |b: &EnergyBooks| [b.work_disturbance, b.work_base, b.viscous].map(f64::to_bits);
            proptest::prop_assert_eq!(bits(&skipped), bits(&added));
        }
    }

    #[test]
    fn unrolled_path_equals_generic_path() {
        // Table 2.3: one harmonic, velocity law.
        same_on_both_storages(
            Plant::ideal(1.0, 1.0),
            Disturbance::harmonic(1.0, 10.0),
            TAU / 1000.0,
            State::default(),
            || Box::new(VelocityZeroCrossing),
            20_000,
        );
        // Damped rig with a shaft mass, a step inside a period, the surface law.
        let w0 = rig().omega0();
        let ts = TAU / (100.0 * w0);
        same_on_both_storages(
            rig(),
            Disturbance::step(0.0585, 10.37 * ts),
            ts,
            State {
                x1: 0.0,
                v1: -0.3,
                x2: -0.08,
            },
            || Box::new(SwitchingSurface { lambda: 1.1 }),
            20_000,
        );
        // A step late in the run, on the sampling grid (t_on = t_5000: due at that sample) and
        // inside a period (the stretch stops before the period that crosses it).
        let fine = TAU / 1000.0;
        for t_on in [5000.0 * fine, 1500.5 * fine] {
            same_on_both_storages(
                Plant::ideal(1.0, 1.0),
                Disturbance::step(0.3, t_on),
                fine,
                State::default(),
                || Box::new(VelocityZeroCrossing),
                8_000,
            );
        }
        // A phased harmonic on top of a step, PID law.
        let mut d = Disturbance::step(0.02, 3.71 * ts);
        d.harmonics.push(Harmonic {
            amplitude: 0.05,
            omega: 3.0 * w0,
            phase: 0.3,
        });
        same_on_both_storages(
            rig(),
            d,
            ts,
            State {
                x1: 0.01,
                v1: 0.0,
                x2: 0.0,
            },
            || {
                Box::new(Pid::new(
                    1.0,
                    0.05,
                    1.0,
                    0.0,
                    TAU / (100.0 * rig().omega0()),
                ))
            },
            20_000,
        );
        // Every clutch event, no disturbance.
        let mut p = rig();
        p.d2 = 0.0;
        same_on_both_storages(
            p,
            Disturbance::none(),
            ts,
            State {
                x1: 0.2,
                v1: 0.35,
                x2: -1.0,
            },
            || Box::new(Cycle),
            5_000,
        );
        // Coulomb friction (the generic stick-slip path on the unrolled storage).
        let mut p = rig();
        p.coulomb1 = 0.0087;
        p.coulomb2 = 0.0092;
        same_on_both_storages(
            p,
            Disturbance::harmonic(0.05, 3.0 * w0),
            ts,
            State {
                x1: 0.0,
                v1: 0.0,
                x2: -0.08,
            },
            || Box::new(VelocityZeroCrossing),
            500,
        );
        // Base excitation: the versine shock of Eq. 6.6 ending inside a period, damped
        // springs, pre-storage, PID law, and the series state.
        let ts = TAU / 100.0 * 1.0013;
        same_on_both_storages_with_base(
            Plant::ideal(1.0, 1.0).with_damping_ratios(0.2, 0.1),
            Disturbance::none(),
            Some(BaseMotion::versine(1.0, 1.0)),
            ts,
            State {
                x1: 0.0,
                v1: 0.0,
                x2: -0.5,
            },
            || Box::new(Pid::new(1.0, 0.05, 1.0, 0.0, TAU / 100.0 * 1.0013)),
            20_000,
        );
        same_on_both_storages_with_base(
            Plant::ideal(1.0, 2.0).with_damping_ratios(0.2, 0.1),
            Disturbance::none(),
            Some(BaseMotion::versine(1.0, 0.37)),
            ts,
            State::default(),
            || Box::new(Cycle),
            5_000,
        );
    }

    #[test]
    fn base_motion_is_reported_absolute_and_switches_off_inside_a_period() {
        // Undamped, spring 1, at rest on a base held at 0.3 m until t_off = 1.25 s (inside the
        // third period): x0 then jumps to 0, the spring takes up the jump, x1 is continuous.
        let base = BaseMotion {
            offset: 0.3,
            harmonics: vec![],
            t_off: 1.25,
            table: None,
        };
        let e = ExactEngine::with_base(
            Plant::ideal(1.0, 1.0),
            Disturbance::none(),
            Some(base),
            0.5,
            State {
                x1: 0.3,
                v1: 0.0,
                x2: 0.3,
            },
            false,
        )
        .unwrap();
        let run = record(e, &mut Fixed(SwitchState::K1), 6);
        for (s, _) in &run {
            let t = s.t;
            let x0 = if t < 1.25 { 0.3 } else { 0.0 };
            // At rest on the base until t_off, then x1 = 0.3 cos(t − t_off).
            let x1 = if t < 1.25 {
                0.3
            } else {
                0.3 * (t - 1.25).cos()
            };
            close("x0", s.n, s.x0, x0);
            close("x1", s.n, s.state.x1, x1);
            close("x2", s.n, s.state.x2, x0);
            close("u1", s.n, s.u1, x1 - x0);
        }
    }

    #[test]
    fn a_scheduled_switch_acts_inside_its_period() {
        // Undamped, k1 = k2 = 1, m1 = 1, from x1 = 0.3, x2 = 0.1 at rest: spring 2 alone
        // (S = [0, 1], u1 = 0.2 held) until t_c = 1.3 s, inside the third period of 0.5 s,
        // then spring 1 alone with x2 held at u2(t_c). Closed form: u2 = 0.1 cos t before
        // t_c; after it u1 = 0.2 cos(t − t_c) − 0.1 sin t_c sin(t − t_c), x1 = u1 + x2.
        let tc = 1.3;
        let e = ExactEngine::new(
            Plant::ideal(1.0, 1.0),
            Disturbance::none(),
            0.5,
            State {
                x1: 0.3,
                v1: 0.0,
                x2: 0.1,
            },
            false,
        )
        .unwrap();
        let run = record(e, &mut crate::law::PsssOpenLoop { t_close: tc }, 8);
        for (s, d) in &run {
            let t = s.t;
            let (x1, x2) = if t < tc {
                (0.2 + 0.1 * t.cos(), 0.1 * t.cos())
            } else {
                let x2 = 0.1 * tc.cos();
                let u1 = 0.2 * (t - tc).cos() - 0.1 * tc.sin() * (t - tc).sin();
                (u1 + x2, x2)
            };
            close("x1", s.n, s.state.x1, x1);
            close("x2", s.n, s.state.x2, x2);
            let want = if t < tc {
                SwitchState::K2
            } else {
                SwitchState::K1
            };
            assert_eq!(d.state, want, "n = {}", s.n);
        }
        // Switched at the next sample instead (t = 1.5 s), x1 at t = 4 s would differ by
        // 1e-2: the split is what the closed form sees.
        let late = {
            let x2 = 0.1 * 1.5f64.cos();
            0.2 * 2.5f64.cos() - 0.1 * 1.5f64.sin() * 2.5f64.sin() + x2
        };
        assert!((run[8].0.state.x1 - late).abs() > 1e-2);
    }

    #[test]
    fn an_engine_without_scheduled_switches_refuses_them() {
        struct Plain(ExactEngine);
        impl Engine for Plain {
            fn observe(&self) -> Observation {
                self.0.observe()
            }
            fn sample(&self) -> Sample {
                self.0.sample()
            }
            fn step(&mut self, command: SwitchState) -> Result<(), ModelError> {
                self.0.step(command)
            }
        }
        let e = ExactEngine::new(
            Plant::ideal(1.0, 1.0),
            Disturbance::none(),
            0.5,
            State::default(),
            false,
        )
        .unwrap();
        let r = simulate(
            &mut Plain(e),
            &mut crate::law::PsssOpenLoop { t_close: 1.3 },
            8,
            |_, _| true,
        );
        assert!(matches!(r, Err(ModelError::Unsupported(_))), "{r:?}");
    }

    #[test]
    fn a_step_on_the_sampling_grid_starts_at_its_sample() {
        let e = ExactEngine::new(
            Plant::ideal(1.0, 1.0),
            Disturbance::step(2.0, 1.0),
            0.25,
            State::default(),
            true,
        )
        .unwrap();
        let run = record(e, &mut Fixed(SwitchState::K1), 8);
        let force: Vec<f64> = run.iter().map(|(s, _)| s.force).collect();
        assert_eq!(force, [0.0, 0.0, 0.0, 0.0, 2.0, 2.0, 2.0, 2.0, 2.0]);
        // From rest at t_on: x1 = F0 (1 − cos(t − t_on)) / k.
        let (s, _) = run[8];
        close("x1", 8, s.state.x1, 2.0 * (1.0 - 1.0f64.cos()));
    }
}
