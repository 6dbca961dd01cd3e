//! The scene of one rig run: every parameter with its thesis source and SI unit.

use fours_model::thesis::{table_4_1, table_4_2};
use fours_model::{BaseMotion, Disturbance, Plant, Sampler, State, SubsystemFriction};

use crate::elements::clutch::EmClutchConfig;
use crate::elements::motor::DcMotorConfig;

/// Spiral spring (Sec. 4.3.1, Eq. 4.3, 4.22, 4.23).
#[derive(Clone, Debug, PartialEq)]
pub struct SpiralSpringConfig {
    /// Rotational stiffness kθ [N·m/rad] (Eq. 4.3; Table 4.2: 0.15 and 0.156).
    pub k: f64,
    /// Maximum acceptable torque M_kmax [N·m] (Eq. 4.23; Table 4.1: 0.677); exceeding it is
    /// reported as an event, the spring keeps working.
    pub m_kmax: f64,
    /// Optional housing contact: beyond |u| > `angle` [rad] the coils touch the housing and
    /// the stiffness grows by `extra_k` [N·m/rad] (Sec. 4.4, Fig. 4.23).
    pub housing: Option<HousingContact>,
}

/// Stiffening when the spiral spring touches its housing.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct HousingContact {
    /// Deflection where contact begins [rad].
    pub angle: f64,
    /// Additional stiffness beyond it [N·m/rad].
    pub extra_k: f64,
}

/// Bearing friction of one subsystem (Eq. 4.4, 4.5, Table 4.2).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct BearingConfig {
    /// Viscous coefficient d [N·m·s/rad].
    pub viscous: f64,
    /// Coulomb torque M_fc [N·m].
    pub coulomb: f64,
}

impl BearingConfig {
    /// A frictionless bearing.
    pub const FREE: Self = BearingConfig {
        viscous: 0.0,
        coulomb: 0.0,
    };
}

/// How the two clutches are modelled.
#[derive(Clone, Debug, PartialEq)]
pub enum ClutchModel {
    /// Ideal instant switch (Sec. 4.2.2: "simplified to be an ideal switch"): the commanded
    /// clutch holds up to `capacity` [N·m] from the sampling instant on, the other is free.
    Ideal { capacity: f64 },
    /// Coil (RL, Eq. 4.19) + H-bridge hysteresis driver + armature ring (Eq. 4.12) +
    /// friction clamp (Eq. 4.15, 4.16).
    Electromagnetic(EmClutchConfig),
}

/// How the disturbance torque M_d reaches the plate.
#[derive(Clone, Debug, PartialEq)]
pub enum MotorModel {
    /// M_d(t) exactly as the disturbance demands (the lumped model's input).
    Ideal,
    /// DC motor with current PI + feed-forward (Eq. 4.24, 4.25, Fig. 4.11).
    CurrentLoop(DcMotorConfig),
}

/// Incremental encoders (Sec. 4.3.1): plate 16384, shaft 10000 pulses per turn.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct EncoderConfig {
    /// Counts per turn of the plate encoder θ1.
    pub counts_plate: u32,
    /// Counts per turn of the shaft encoder θ2.
    pub counts_shaft: u32,
}

impl Default for EncoderConfig {
    fn default() -> Self {
        EncoderConfig {
            counts_plate: 16384,
            counts_shaft: 10000,
        }
    }
}

/// The armature ring's radii (Sec. 4.3.2: a hollow ring of structural steel, its inner
/// radius set by the spiral spring's outer one). The thesis gives its mass (0.33 kg), not its
/// size: the defaults are plausible for the 0.008 kg·m² shaft, and give the ring
/// 0.33 (0.05² + 0.07²)/2 = 1.22e-3 kg·m² of J2.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct RingGeometry {
    pub inner_radius: f64,
    pub outer_radius: f64,
}

impl Default for RingGeometry {
    fn default() -> Self {
        RingGeometry {
            inner_radius: 0.05,
            outer_radius: 0.07,
        }
    }
}

/// The phase ω dt [rad] per physics step of the rig's fastest frequency that the automatic step
/// keeps to (`steps_per_sample = "auto"`): over the design map's J1/J2 = 2 … 50 and air gaps
/// 0.2 … 1.5 mm, the Fig. 4.20 scene's measures are then within 1 % of a 4× finer step (worst
/// 0.91 % at J1/J2 = 11.96; BENCHMARKS.md), and at J1/J2 = 50 0.0227 rad is 1.54 % off.
pub const AUTO_STEP_PHASE: f64 = 0.016;

/// The fewest steps per sample of the automatic step: T_s/20, the coarsest step measured within
/// 1 % on the design map (at J1/J2 ≤ 11.96, where the phase alone would allow fewer).
pub const AUTO_MIN_STEPS: u32 = 20;

/// A rig scene.
#[derive(Clone, Debug, PartialEq)]
pub struct RigConfig {
    /// Primary plate (with motor rotor and auxiliary block) J1 [kg·m²] (Table 4.1: 0.121).
    pub j1: f64,
    /// Armature shaft with the armature ring J2 [kg·m²] (Table 4.1: 0.008).
    pub j2: f64,
    /// With electromagnetic clutches, the armature ring is a body of its own (mass m2 of the
    /// clutch, these radii), its inertia part of J2; `None`, or ideal clutches: no ring body.
    pub ring: Option<RingGeometry>,
    /// Spiral spring 1 (shaft–plate, u1 = θ1 − θ2) and 2 (base–shaft, u2 = θ2) (Eq. 4.2).
    pub springs: [SpiralSpringConfig; 2],
    /// Bearing friction of subsystem 1 (on θ̇1 − θ̇2, Eq. 4.4) and 2 (on θ̇2, Eq. 4.5).
    pub bearings: [BearingConfig; 2],
    pub clutch: ClutchModel,
    pub motor: MotorModel,
    /// `None`: the controller sees the exact angles and velocity (the lumped model's view; a
    /// plate speed below the stick speed of 1e-6 rad/s, a stuck plate's solver creep, reads 0).
    pub encoders: Option<EncoderConfig>,
    /// Sampling period of the controller T_s [s] (Eq. 2.51, 4.33).
    pub ts: f64,
    /// Physics steps per sampling period: dt = T_s / steps_per_sample.
    pub steps_per_sample: u32,
    /// Run length [s].
    pub duration: f64,
    /// Reference disturbance torque M_d,ref(t) [N·m] (Eq. 4.30).
    pub disturbance: Disturbance,
    /// Prescribed base rotation θ0(t) [rad] (issue 5: the versine shock of Eq. 6.6 on the
    /// rig); `None`: the base is fixed.
    pub base: Option<BaseMotion>,
    /// Initial absolute (θ1, θ̇1, θ2) [rad, rad/s, rad]; the shaft starts at rest relative to
    /// the base.
    pub initial: State,
    /// Rapier solver iterations per step: each is a substep of dt for the rotors and their
    /// friction rows.
    pub solver_iterations: usize,
}

/// Sampling period of Sec. 4.4.1: η_s = 100 on ω01 = √(kθ1/J1) (T_s ≈ 56.45 ms).
pub fn ts_eta(eta_s: f64, k1: f64, j1: f64) -> f64 {
    Sampler::from_eta_s(eta_s, (k1 / j1).sqrt())
        .expect("eta_s >= 2")
        .ts
}

impl RigConfig {
    /// The rig of chapter 4: Table 4.1's inertias, Table 4.2's springs, the bearings of
    /// [`SubsystemFriction::SEC_4_4_1_INVERTED`], the electromagnetic clutches and the
    /// current-controlled motor, η_s = 100, encoders on.
    pub fn thesis_rig() -> Self {
        let (j1, j2) = (table_4_1::J1, table_4_1::J2);
        let (k1, k2) = (table_4_2::K1, table_4_2::K2);
        let spring = |k| SpiralSpringConfig {
            k,
            m_kmax: table_4_1::M_KMAX,
            housing: None,
        };
        RigConfig {
            j1,
            j2,
            ring: Some(RingGeometry::default()),
            springs: [spring(k1), spring(k2)],
            bearings: [BearingConfig::FREE; 2],
            clutch: ClutchModel::Electromagnetic(EmClutchConfig::thesis()),
            motor: MotorModel::CurrentLoop(DcMotorConfig::dcx32l()),
            encoders: Some(EncoderConfig::default()),
            ts: ts_eta(100.0, k1, j1),
            // With 2 solver iterations and the clutches' transit splits, Fig. 4.20 is converged
            // to 0.03 % here and to 0.40 % at T_s/20, which its scene runs (examples/convergence.rs,
            // BENCHMARKS.md); T_s/56 stays the default for the rig's other plants and scenes.
            steps_per_sample: 56,
            duration: 20.0,
            disturbance: Disturbance::none(),
            base: None,
            initial: State::default(),
            solver_iterations: 2,
        }
        .with_friction(SubsystemFriction::SEC_4_4_1_INVERTED)
    }

    /// The same rig with other bearing friction (e.g. [`SubsystemFriction::TABLE_4_2`]).
    pub fn with_friction(mut self, f: SubsystemFriction) -> Self {
        let p = f.applied_to(self.lumped_plant());
        self.bearings = [
            BearingConfig {
                viscous: p.d1,
                coulomb: p.coulomb1,
            },
            BearingConfig {
                viscous: p.d2,
                coulomb: p.coulomb2,
            },
        ];
        self
    }

    /// The Fig. 4.20 experiment on the [`Self::thesis_rig`]: M_d = 0.05 sin(3 ω01 t) N·m
    /// (Eq. 4.30, η_d = 3 on ω01 = √(kθ1/J1)) for 120 s.
    pub fn fig_4_20() -> Self {
        let mut c = Self::thesis_rig();
        let omega01 = (c.springs[0].k / c.j1).sqrt();
        c.disturbance = Disturbance::harmonic(0.05, 3.0 * omega01);
        c.duration = 120.0;
        c
    }

    /// The ideal limit of Table 5.1: J1 = 0.121, kθ = 0.15 both, no friction, J2 → small,
    /// ideal instant clutches, ideal motor and sensors, θ̇1(0) = −1.75 rad/s, η_s = 100.
    pub fn ideal_table_5_1() -> Self {
        let (j1, k) = (table_4_1::J1, table_4_2::K1);
        let spring = SpiralSpringConfig {
            k,
            m_kmax: f64::INFINITY,
            housing: None,
        };
        RigConfig {
            j1,
            j2: 1e-6,
            ring: None,
            springs: [spring.clone(), spring],
            bearings: [BearingConfig::FREE; 2],
            clutch: ClutchModel::Ideal { capacity: 1e9 },
            motor: MotorModel::Ideal,
            encoders: None,
            ts: ts_eta(100.0, k, j1),
            steps_per_sample: 56,
            duration: 20.0,
            disturbance: Disturbance::none(),
            base: None,
            initial: State {
                x1: 0.0,
                v1: -1.75,
                x2: 0.0,
            },
            solver_iterations: 4,
        }
    }

    /// The ring body of [`Self::ring`], if the clutches are electromagnetic.
    pub fn ring_body(&self) -> Option<crate::RingBody> {
        match (&self.clutch, self.ring) {
            (ClutchModel::Electromagnetic(c), Some(g)) => Some(crate::RingBody::flat(
                c.ring_mass,
                g.inner_radius,
                g.outer_radius,
            )),
            _ => None,
        }
    }

    /// Physics step dt = T_s / steps_per_sample [s].
    pub fn dt(&self) -> f64 {
        self.ts / self.steps_per_sample as f64
    }

    /// The fastest natural frequency of the two rotors on their springs [rad/s], both clutches
    /// open: the larger root ω² of det(K − ω² M) = 0 with M = diag(J1, J2) and
    /// K = [[k1, −k1], [−k1, k1 + k2]] (the springs' base stiffness, the housing left out). A
    /// light shaft sets it: ω² → (k1 + k2)/J2 as J2/J1 → 0.
    pub fn fastest_frequency(&self) -> f64 {
        let (k1, k2) = (self.springs[0].k, self.springs[1].k);
        let (a, b) = (k1 / self.j1, (k1 + k2) / self.j2);
        let det = k1 * k2 / (self.j1 * self.j2);
        (0.5 * ((a + b) + ((a + b) * (a + b) - 4.0 * det).max(0.0).sqrt())).sqrt()
    }

    /// The longest step [s] the bearings' explicit viscous damping allows
    /// ([`crate::physics::max_viscous_step`]).
    pub fn longest_viscous_step(&self) -> f64 {
        let d = [self.bearings[0].viscous, self.bearings[1].viscous];
        crate::physics::max_viscous_step(self.j1, self.j2, d)
    }

    /// Steps per sample that resolve the fastest frequency ω ([`Self::fastest_frequency`]) with
    /// ω dt ≤ [`AUTO_STEP_PHASE`], at least [`AUTO_MIN_STEPS`], and at least those that the
    /// explicit viscous damping needs ([`Self::longest_viscous_step`]).
    pub fn auto_steps_per_sample(&self) -> u32 {
        let longest = self.longest_viscous_step();
        let by_phase = (self.fastest_frequency() * self.ts / AUTO_STEP_PHASE).ceil();
        let by_damping = (self.ts / longest).ceil();
        by_phase
            .max(by_damping)
            .clamp(AUTO_MIN_STEPS as f64, u32::MAX as f64) as u32
    }

    /// The lumped plant this scene reduces to (for the model crate's engines).
    pub fn lumped_plant(&self) -> Plant {
        Plant {
            m1: self.j1,
            m2: self.j2,
            k1: self.springs[0].k,
            k2: self.springs[1].k,
            d1: self.bearings[0].viscous,
            d2: self.bearings[1].viscous,
            coulomb1: self.bearings[0].coulomb,
            coulomb2: self.bearings[1].coulomb,
        }
    }
}
