//! Electromagnetic clutch pair (Sec. 4.2.2, 4.3.1–4.3.2): two coils, each an RL circuit
//! with the gap-dependent inductance L(δ) (Eq. 4.19) driven by an H-bridge under hysteresis
//! current control (Fig. 4.10); the armature ring of mass m2 moving axially between the two
//! electromagnet plates (Eq. 4.12) on the triangle spring F_d (Fig. 4.6c); and the clamp:
//! a seated ring holds the relative rotation up to M_c (Eq. 4.15, 4.16).
//!
//! Coordinates: the ring position x ∈ [0, s] is measured from electromagnet plate 1 (x = 0:
//! seated on plate 1, clutch 1 couples shaft and plate, S = [0, 1]) toward plate 2 (x = s:
//! seated on plate 2, clutch 2 couples shaft and base, S = [1, 0]); s is the working air gap
//! δ (0.6 mm). The magnetic gap of plate j is δ_j = distance + δ_r with a residual gap δ_r
//! standing for the iron path and the contact faces (the thesis neglects them, Eq. 4.18; with
//! δ_r = 0 a seated magnet's force would be infinite).
//!
//! The coil, the ring and the clamp run on their own substep h (default 10 µs) inside one
//! physics step while anything moves: the ring crosses the gap in ≈ 5 ms (Eq. 4.21), far
//! below a 1 ms rigid-body step. Each substep solves the RL circuit exactly for its held
//! voltage and gap and ends early where the hysteresis comparator switches, so the current
//! ripple is exact. While the ring sits held on a plate its gaps are fixed and the circuits
//! linear, so a substep spans the rest of the physics step, cut at each comparator switch and
//! at the release of the ring (located by bisection).
//!
//! The rigid-body step sees the clamps as mean capacities. While the pair is in transit (the
//! ring released, flying or just seated, a coil's current short of its band or decaying) a
//! physics step comes in [`EmClutchConfig::transit_splits`] parts, each with its own mean and
//! its own rapier step ([`ClutchPair::advance_parts`]): one mean over the step would move by
//! up to a step the instant a releasing clamp falls through the torque holding its DoF, and
//! this, not the springs, is what limited the step (BENCHMARKS.md).
//!
//! ## How N, R and A_em are chosen (F_em = 35 N at 1 A and 0.6 mm)
//! With B = μ0 N i / (2δ) (Eq. 4.18) and F_em = n B² A_em / (2 μ0) (Eq. 4.17),
//! F_em = n μ0 N² A_em i² / (8 δ²). We pick N = 500 turns (a coil of 0.5 mm copper wire on
//! the ring-arranged plate), then A_em = 8 δ² F_em / (n μ0 N² i²) = 4.01e-5 m² = 40 mm² per
//! U-magnet (two poles of 20 mm²) gives 35 N at i = 1 A, δ = 0.6 mm ([`EmClutchConfig::design`]).
//! R = 8 Ω is ≈ 500 turns × 0.17 m mean turn of 0.5 mm wire (ρ_Cu = 1.7e-8 Ω·m), so 1 A needs
//! 8 V of the 12 V supply. The inductance follows from the same magnetic circuit (each U-magnet
//! a reluctance 4δ/(μ0 A_em), eight in parallel on one coil): L(δ) = n N² μ0 A_em / (4δ), which
//! makes Eq. 4.17 the virtual-work force ½ i² |dL/dδ| — one magnetic model, no free constant.

use fours_model::thesis::table_4_1;
use std::f64::consts::PI;

/// Vacuum permeability μ0 [H/m].
pub const MU0: f64 = 4.0e-7 * PI;

/// Triangle spring F_d(y) = k_a y + k_c y³ (Fig. 4.6c), y the ring's deflection from the
/// spring's neutral position [m], F_d [N] restoring. The default passes through the two values
/// the thesis reads off Fig. 4.6c: 15 N at 0.6 mm and 45 N at 1 mm.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct TriangleSpring {
    /// Linear coefficient k_a [N/m].
    pub k_lin: f64,
    /// Cubic coefficient k_c [N/m³].
    pub k_cubic: f64,
    /// Neutral position x_n in the gap [m] (default: the middle, Sec. 4.2.2 "the armature lies
    /// in the middle of air gap").
    pub neutral: f64,
}

impl TriangleSpring {
    /// Through (y1, F1) and (y2, F2).
    pub fn through(y1: f64, f1: f64, y2: f64, f2: f64, neutral: f64) -> Self {
        // k_a y + k_c y³ = F at both points.
        let det = y1 * y2.powi(3) - y2 * y1.powi(3);
        let k_lin = (f1 * y2.powi(3) - f2 * y1.powi(3)) / det;
        let k_cubic = (y1 * f2 - y2 * f1) / det;
        TriangleSpring {
            k_lin,
            k_cubic,
            neutral,
        }
    }
    /// Restoring force magnitude F_d(y) [N] at deflection y [m] (odd in y).
    pub fn force(&self, y: f64) -> f64 {
        self.k_lin * y + self.k_cubic * y.powi(3)
    }
}

/// Parameters of the clutch pair (both plates alike).
#[derive(Clone, Debug, PartialEq)]
pub struct EmClutchConfig {
    /// Number of U-magnets per plate n (Eq. 4.17: 8).
    pub magnets: f64,
    /// Coil turns N (Eq. 4.18).
    pub turns: f64,
    /// Pole area A_em per magnet [m²] (Eq. 4.17).
    pub pole_area: f64,
    /// Coil resistance R [Ω] (Eq. 4.19).
    pub resistance: f64,
    /// H-bridge supply voltage U_s [V]: the bridge applies ±U_s (Fig. 4.10).
    pub supply: f64,
    /// Reference current i_em,ref [A] (Sec. 4.4.1: 1 A).
    pub i_ref: f64,
    /// Full width of the hysteresis band [A].
    pub band: f64,
    /// Working air gap s = δ [m] (0.6 mm).
    pub gap: f64,
    /// Residual magnetic gap δ_r [m] of a seated ring.
    pub residual_gap: f64,
    /// Armature ring mass m2 [kg] (Eq. 4.21: 0.33).
    pub ring_mass: f64,
    pub spring: TriangleSpring,
    /// Clamping torque M_c [N·m] of a ring seated by the reference current with the other coil
    /// off (Table 4.1: 1.85). It fixes the product μ r_em of Eq. 4.16 written for the normal
    /// force: M_c = μ r_em F_n; a weaker normal force (a decaying current) clamps less.
    pub clamp_torque: f64,
    /// Substep h [s] while the ring is not held on a plate.
    pub substep: f64,
    /// Equal parts into which a physics step is split while the pair is in transit (not
    /// [`ClutchPair::settled`]), each with its own mean clamping capacity and rapier step
    /// (1 to [`MAX_TRANSIT_SPLITS`]): within a step the capacity of a releasing clamp falls
    /// through the torque that holds its DoF and a seating clamp's rises under a sliding DoF,
    /// and one mean over the step moves those instants by up to a step (BENCHMARKS.md).
    pub transit_splits: usize,
}

/// The most parts [`EmClutchConfig::transit_splits`] may ask for.
pub const MAX_TRANSIT_SPLITS: usize = 16;

/// Mean clamping capacities of clutch 1 and 2 [N·m] over the equal parts of a physics step.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct CapacityParts {
    parts: [[f64; 2]; MAX_TRANSIT_SPLITS],
    len: usize,
}

impl CapacityParts {
    /// The whole step at one capacity.
    pub fn whole(capacity: [f64; 2]) -> Self {
        let mut parts = [[0.0; 2]; MAX_TRANSIT_SPLITS];
        parts[0] = capacity;
        CapacityParts { parts, len: 1 }
    }

    pub fn as_slice(&self) -> &[[f64; 2]] {
        &self.parts[..self.len]
    }

    /// The mean over the step [N·m].
    pub fn mean(&self) -> [f64; 2] {
        let n = self.len as f64;
        [0, 1].map(|j| self.as_slice().iter().map(|c| c[j]).sum::<f64>() / n)
    }
}

impl Default for CapacityParts {
    fn default() -> Self {
        Self::whole([0.0; 2])
    }
}

impl EmClutchConfig {
    /// The thesis's clutch with the design of the module doc.
    pub fn thesis() -> Self {
        Self::design(table_4_1::AIR_GAP, table_4_1::DESIGN_FORCE)
    }

    /// N = 500, R = 8 Ω, U_s = 12 V, and A_em chosen for `force` [N] at 1 A and a magnetic gap
    /// of 0.6 mm; working gap `gap` [m].
    pub fn design(gap: f64, force: f64) -> Self {
        let (n, turns, i, delta) = (8.0, 500.0, 1.0, table_4_1::AIR_GAP);
        let pole_area = 8.0 * delta * delta * force / (n * MU0 * turns * turns * i * i);
        EmClutchConfig {
            magnets: n,
            turns,
            pole_area,
            resistance: 8.0,
            supply: 12.0,
            i_ref: i,
            band: 0.05,
            gap,
            residual_gap: 0.1e-3,
            ring_mass: 0.33,
            spring: TriangleSpring::through(0.6e-3, 15.0, 1.0e-3, 45.0, gap / 2.0),
            clamp_torque: table_4_1::CLAMPING_TORQUE,
            substep: 1.0e-5,
            transit_splits: 2,
        }
    }

    /// Inductance L(δ) = n N² μ0 A_em / (4δ) [H] at magnetic gap δ [m] (Eq. 4.19).
    pub fn inductance(&self, delta: f64) -> f64 {
        self.magnets * self.turns * self.turns * MU0 * self.pole_area / (4.0 * delta)
    }

    /// Flux density B = μ0 N i / (2δ) [T] (Eq. 4.18).
    pub fn flux_density(&self, i: f64, delta: f64) -> f64 {
        MU0 * self.turns * i / (2.0 * delta)
    }

    /// Magnet force F_em = n B² A_em / (2 μ0) [N] (Eq. 4.17).
    pub fn force(&self, i: f64, delta: f64) -> f64 {
        let b = self.flux_density(i, delta);
        self.magnets * b * b * self.pole_area / (2.0 * MU0)
    }

    /// Normal force of the ring seated on one plate at the reference current, the other coil
    /// off [N]: F_em(i_ref, δ_r) minus the triangle spring's pull at that seat.
    pub fn nominal_normal_force(&self) -> f64 {
        let y = (self.gap - self.spring.neutral)
            .abs()
            .max(self.spring.neutral.abs());
        self.force(self.i_ref, self.residual_gap) - self.spring.force(y)
    }

    /// μ r_em [m]: M_c = μ r_em F_n (Eq. 4.16 with the normal force).
    pub fn clamp_coefficient(&self) -> f64 {
        self.clamp_torque / self.nominal_normal_force()
    }
}

/// One coil with its H-bridge driver. State: the flux linkage ψ = L(δ) i, so that
/// dψ/dt = U − R i is Eq. 4.19 including the motional term i dL/dδ δ̇.
#[derive(Clone, Debug, Default)]
pub struct Coil {
    /// Flux linkage ψ [Wb].
    pub psi: f64,
    /// Current i [A].
    pub current: f64,
    /// Bridge voltage U [V].
    pub voltage: f64,
    /// Hysteresis comparator output (true: +U_s).
    high: bool,
}

impl Coil {
    /// Hysteresis control (Fig. 4.10): powered, the bridge applies +U_s until i rises to
    /// i_ref + band/2 and −U_s until it falls to i_ref − band/2; unpowered, it applies −U_s
    /// while current flows (fast decay), then opens (i ≥ 0).
    fn drive(&mut self, cfg: &EmClutchConfig, powered: bool) -> f64 {
        if powered {
            if self.current < cfg.i_ref - 0.5 * cfg.band {
                self.high = true;
            } else if self.current > cfg.i_ref + 0.5 * cfg.band {
                self.high = false;
            }
            if self.high {
                cfg.supply
            } else {
                -cfg.supply
            }
        } else {
            self.high = false;
            if self.current > 0.0 {
                -cfg.supply
            } else {
                0.0
            }
        }
    }

    /// The current at which the comparator switches next under `voltage` (an edge of the band,
    /// or 0 A where fast decay ends), if the current heads for one.
    fn switch_current(&self, cfg: &EmClutchConfig, powered: bool, voltage: f64) -> Option<f64> {
        match (powered, voltage > 0.0) {
            (true, true) => Some(cfg.i_ref + 0.5 * cfg.band),
            (true, false) => Some(cfg.i_ref - 0.5 * cfg.band),
            (false, _) if voltage < 0.0 => Some(0.0),
            _ => None,
        }
    }

    /// Time [s] until the current reaches `target` under `voltage` with the inductance `l`
    /// held: i(t) = i∞ + (i0 − i∞) e^(−t/τ), i∞ = U/R, τ = L/R (Eq. 4.19 at a fixed gap).
    fn time_to(&self, cfg: &EmClutchConfig, voltage: f64, l: f64, target: f64) -> f64 {
        let i_inf = voltage / cfg.resistance;
        let r = (target - i_inf) / (self.current - i_inf);
        if r > 0.0 && r <= 1.0 {
            -l / cfg.resistance * r.ln()
        } else {
            f64::INFINITY
        }
    }

    /// Advances by h under `voltage` at inductance `l` (exact for a held gap, Eq. 4.19):
    /// returns ∫ i dt and ∫ i² dt over h.
    fn step(&mut self, cfg: &EmClutchConfig, voltage: f64, l: f64, h: f64) -> (f64, f64) {
        self.voltage = voltage;
        let tau = l / cfg.resistance;
        let a = voltage / cfg.resistance;
        let b = self.current - a;
        let e = (-h / tau).exp();
        self.current = a + b * e;
        self.psi = l * self.current;
        let int_i = a * h + b * tau * (1.0 - e);
        let int_i2 = a * a * h + 2.0 * a * b * tau * (1.0 - e) + 0.5 * b * b * tau * (1.0 - e * e);
        (int_i, int_i2)
    }
}

/// The armature ring's axial state and the two coils.
#[derive(Clone, Debug)]
pub struct ClutchPair {
    pub coils: [Coil; 2],
    /// Ring position x from plate 1 [m].
    pub x: f64,
    /// Ring velocity ẋ [m/s].
    pub v: f64,
    /// Normal force pressing the ring on plate 1 / plate 2 [N] (0 when not seated).
    pub normal: [f64; 2],
    /// Energy drawn from the supplies ∫ U i dt [J] and lost in the coil resistances [J].
    pub electrical_in: f64,
    pub ohmic: f64,
}

impl ClutchPair {
    /// At rest, seated on the plate of `seated` (0 or 1) with that coil at the reference current.
    pub fn seated(cfg: &EmClutchConfig, seated: usize) -> Self {
        let x = if seated == 0 { 0.0 } else { cfg.gap };
        let mut p = ClutchPair {
            coils: [Coil::default(), Coil::default()],
            x,
            v: 0.0,
            normal: [0.0; 2],
            electrical_in: 0.0,
            ohmic: 0.0,
        };
        let d = p.gaps(cfg)[seated];
        p.coils[seated].current = cfg.i_ref;
        p.coils[seated].psi = cfg.inductance(d) * cfg.i_ref;
        p.update_normal(cfg);
        p
    }

    /// Magnetic gaps (δ1, δ2) [m].
    pub fn gaps(&self, cfg: &EmClutchConfig) -> [f64; 2] {
        [
            self.x + cfg.residual_gap,
            cfg.gap - self.x + cfg.residual_gap,
        ]
    }

    /// Net axial force toward plate 2 [N]: F_em2 − F_em1 − F_d(x − x_n) (Eq. 4.12, 4.21).
    pub fn axial_force(&self, cfg: &EmClutchConfig) -> f64 {
        let [d1, d2] = self.gaps(cfg);
        cfg.force(self.coils[1].current, d2)
            - cfg.force(self.coils[0].current, d1)
            - cfg.spring.force(self.x - cfg.spring.neutral)
    }

    fn update_normal(&mut self, cfg: &EmClutchConfig) {
        let f = self.axial_force(cfg);
        self.normal = [0.0; 2];
        if self.x <= 0.0 && f < 0.0 {
            self.normal[0] = -f;
        } else if self.x >= cfg.gap && f > 0.0 {
            self.normal[1] = f;
        }
    }

    /// Clamping capacity of each clutch M_c,j = μ r_em F_n,j [N·m] (Eq. 4.16).
    pub fn capacity(&self, cfg: &EmClutchConfig) -> [f64; 2] {
        let c = cfg.clamp_coefficient();
        [c * self.normal[0], c * self.normal[1]]
    }

    /// Whether the ring is held on a plate: seated there and pressed onto it.
    fn held(&self, cfg: &EmClutchConfig) -> bool {
        let f = self.axial_force(cfg);
        (self.x <= 0.0 && f <= 0.0) || (self.x >= cfg.gap && f >= 0.0)
    }

    /// Whether nothing is in transit: the ring held on a plate, a powered coil's current in
    /// or above its hysteresis band and an unpowered coil's at 0 A. Then the capacities only
    /// ripple with the band over a step.
    pub fn settled(&self, cfg: &EmClutchConfig, powered: [bool; 2]) -> bool {
        self.held(cfg)
            && (0..2).all(|j| {
                let i = self.coils[j].current;
                if powered[j] {
                    i >= cfg.i_ref - 0.5 * cfg.band
                } else {
                    i <= 0.0
                }
            })
    }

    /// [`ClutchPair::advance`] over a physics step `dt` [s], in [`EmClutchConfig::transit_splits`]
    /// equal parts if the pair is in transit at the step's start, else whole.
    pub fn advance_parts(
        &mut self,
        cfg: &EmClutchConfig,
        powered: [bool; 2],
        dt: f64,
    ) -> CapacityParts {
        let n = cfg.transit_splits.clamp(1, MAX_TRANSIT_SPLITS);
        if n == 1 || self.settled(cfg, powered) {
            return CapacityParts::whole(self.advance(cfg, powered, dt));
        }
        let mut parts = [[0.0; 2]; MAX_TRANSIT_SPLITS];
        for p in &mut parts[..n] {
            *p = self.advance(cfg, powered, dt / n as f64);
        }
        CapacityParts { parts, len: n }
    }

    /// Advances coils and ring by `dt` with coil j powered if `powered[j]`; returns the
    /// time-mean clamping capacities over `dt` [N·m] (trapezoid over the substeps).
    pub fn advance(&mut self, cfg: &EmClutchConfig, powered: [bool; 2], dt: f64) -> [f64; 2] {
        let mut cap = [0.0; 2];
        let mut c0 = self.capacity(cfg);
        let mut t = 0.0;
        while dt - t > 1e-12 * dt {
            let gaps = self.gaps(cfg);
            let f = self.axial_force(cfg);
            let held = self.held(cfg);
            let rest = dt - t;
            let mut h = if held { rest } else { cfg.substep.min(rest) };
            // The flux is the state: at the present gap i = ψ / L(δ) (the motional term).
            let mut volts = [0.0; 2];
            let mut l = [0.0; 2];
            let mut switch = [None; 2];
            for j in 0..2 {
                l[j] = cfg.inductance(gaps[j]);
                let coil = &mut self.coils[j];
                coil.current = coil.psi / l[j];
                volts[j] = coil.drive(cfg, powered[j]);
                switch[j] = coil.switch_current(cfg, powered[j], volts[j]);
            }
            // End the substep where the first comparator switches.
            let mut event = None;
            for j in 0..2 {
                if let Some(target) = switch[j] {
                    let te = self.coils[j].time_to(cfg, volts[j], l[j], target);
                    if te < h {
                        h = te;
                        event = Some((j, target));
                    }
                }
            }
            if held {
                // Released within h: bisect for the first instant the ring is no longer held.
                let start = self.coils.clone();
                let trial = |pair: &mut Self, h: f64| {
                    pair.coils = start.clone();
                    for j in 0..2 {
                        pair.coils[j].step(cfg, volts[j], l[j], h);
                    }
                    pair.held(cfg)
                };
                if !trial(self, h) {
                    let (mut lo, mut hi) = (0.0, h);
                    while hi - lo > 1e-9 {
                        let mid = 0.5 * (lo + hi);
                        if trial(self, mid) {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    h = hi;
                    event = None;
                }
                self.coils = start;
            }
            for j in 0..2 {
                let (int_i, int_i2) = self.coils[j].step(cfg, volts[j], l[j], h);
                self.electrical_in += volts[j] * int_i;
                self.ohmic += cfg.resistance * int_i2;
            }
            if let Some((j, target)) = event {
                let c = &mut self.coils[j];
                c.current = target;
                c.psi = l[j] * target;
                // At the band's edge the comparator flips; at 0 A the bridge opens.
                c.high = powered[j] && target < cfg.i_ref;
            }
            // m2 ẍ = F (Eq. 4.12), semi-implicit Euler; the plates are plastic stops.
            if held {
                self.v = 0.0;
            } else {
                self.v += f / cfg.ring_mass * h;
                self.x += self.v * h;
                if self.x <= 0.0 {
                    self.x = 0.0;
                    self.v = 0.0;
                } else if self.x >= cfg.gap {
                    self.x = cfg.gap;
                    self.v = 0.0;
                }
            }
            self.update_normal(cfg);
            let c1 = self.capacity(cfg);
            for j in 0..2 {
                cap[j] += 0.5 * (c0[j] + c1[j]) * h / dt;
            }
            c0 = c1;
            t += h;
        }
        cap
    }
}
