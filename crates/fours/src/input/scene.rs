//! The scene file's sections: one TOML file per experiment, typed, and its checks.
//!
//! Every key's unit and allowed range are in its doc comment and checked by
//! [`Scene::validate`]; an error names the file, the line, the key and the range. The keys
//! of `[law]`, `[engine]` and `[elements.NAME]` belong to their plugins (`fours laws`,
//! `fours plugins`).

use crate::registry::{KeyError, Keys, LawContext, Laws, Plugins};
use fours_model::thesis::table_4_1;
use serde::Deserialize;
use std::path::PathBuf;

/// A whole scene.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// One line saying what the scene reproduces (shown by `fours list`).
    pub description: String,
    pub plant: PlantSection,
    #[serde(default)]
    pub initial: Initial,
    pub sampling: Sampling,
    pub law: LawSection,
    #[serde(default)]
    pub disturbance: DisturbanceSection,
    #[serde(default)]
    pub run: RunSection,
    #[serde(default)]
    pub record: RecordSection,
    /// The rig's elements, for `plant.kind = "rig"` only.
    pub rig: Option<RigSection>,
    /// Base excitation x0(t) (Sec. 6.2–6.3), for every plant kind; on the rig a prescribed
    /// base rotation θ0(t) [rad] (issue 5, Sec. 7.2).
    pub base: Option<BaseSection>,
    /// Rig elements of plugins, `[elements.NAME]` with each element's keys (plant kind rig).
    #[serde(default)]
    pub elements: toml::Table,
    /// The engine of a lumped plant, if not the exact one (plant kind ideal).
    pub engine: Option<EngineSection>,
    #[serde(default)]
    pub analysis: AnalysisSection,
    /// A measured log the run is compared with (`fours compare`, `fours fit`).
    pub measured: Option<super::measured::MeasuredSection>,
}

/// `[analysis]`: figures a run computes beside its metrics.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSection {
    /// Identify the plate's subsystem from the run as Sec. 4.4.1 does (θ1, θ̇1 and the
    /// driving torque at every sample): the regression lines of Eq. 4.31 and the dynamic fit,
    /// printed and as the metrics k_lines … coulomb_dynamic (plant kinds ideal and rig).
    #[serde(default)]
    pub identification: bool,
    /// k_eq/k from the spectrum of x1, as Fig. 2.6 measures Eq. 2.34: the dominant line
    /// between 0.2 ω0 and 5 ω0 (the metric k_eq; x1 is kept at up to 4·10⁶ samples).
    #[serde(default)]
    pub equivalent_stiffness: bool,
}

/// `[engine]`: a plugin's engine by name, with its own keys.
#[derive(Clone, Debug, Deserialize)]
pub struct EngineSection {
    pub kind: String,
    #[serde(flatten)]
    pub keys: toml::Table,
}

/// `[base] kind`.
#[derive(Copy, Clone, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum BaseKind {
    /// x0 = x̂0 sin Ω t (Eq. 6.5). Keys: amplitude, eta_d or omega.
    Harmonic,
    /// x0 = x̂0/2 (1 − cos 2πt/τ) for t ≤ τ, 0 after (Eq. 6.6). Keys: amplitude, eta_d or tau,
    /// residual_period.
    Versine,
    /// x0 follows a column of a log (a measured base motion). Keys: the table keys
    /// ([`TableKeys`]).
    Table,
}

/// `interpolation` of a table.
#[derive(Copy, Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum TableInterpolation {
    /// Straight lines between the log's samples.
    #[default]
    Linear,
    /// Each sample held until the next (a zero-order hold).
    Hold,
}

/// The keys of a `kind = "table"` disturbance or base, whichever section they are in.
#[derive(Clone, Copy, Debug)]
pub struct TableKeys<'a> {
    /// `disturbance` or `base`.
    pub section: &'static str,
    pub file: Option<&'a PathBuf>,
    pub column: Option<&'a String>,
    pub time: Option<&'a String>,
    pub scale: Option<f64>,
    pub offset: Option<f64>,
    pub interpolation: Option<TableInterpolation>,
    pub start: Option<f64>,
    pub delay: Option<f64>,
}

impl TableKeys<'_> {
    /// The key names present, for the other kinds' `only_keys`.
    fn present(&self) -> [(&'static str, bool); 8] {
        [
            ("file", self.file.is_some()),
            ("column", self.column.is_some()),
            ("time", self.time.is_some()),
            ("scale", self.scale.is_some()),
            ("offset", self.offset.is_some()),
            ("interpolation", self.interpolation.is_some()),
            ("start", self.start.is_some()),
            ("delay", self.delay.is_some()),
        ]
    }
    const NAMES: [&'static str; 8] = [
        "file",
        "column",
        "time",
        "scale",
        "offset",
        "interpolation",
        "start",
        "delay",
    ];

    fn validate(&self, c: &mut Checker, measured: bool) {
        let s = self.section;
        if self.file.is_none() && !measured {
            c.fail(
                &format!("{s}.file"),
                "is required for kind table (or a [measured] log, whose column it then follows)"
                    .into(),
            );
        }
        c.required(&format!("{s}.column"), self.column);
        c.finite(&format!("{s}.scale"), self.scale.unwrap_or(1.0));
        c.finite(&format!("{s}.offset"), self.offset.unwrap_or(0.0));
        c.finite(&format!("{s}.start"), self.start.unwrap_or(0.0));
        c.finite(&format!("{s}.delay"), self.delay.unwrap_or(0.0));
    }
}

/// `[base]`: the base moves, the springs are measured from it: u2 = x2 − x0 (Eq. 6.4); the
/// initial x2 is the pre-storage γ x̂0 (Eq. 6.8).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseSection {
    pub kind: BaseKind,
    /// x̂0 [m], finite > 0 (kinds harmonic and versine).
    pub amplitude: Option<f64>,
    /// η_d: Ω = η_d ω0 (harmonic), τ = T0/η_d (versine, Eq. 6.7) [-], > 0.
    pub eta_d: Option<f64>,
    /// Ω [rad/s], > 0 (harmonic; instead of eta_d).
    pub omega: Option<f64>,
    /// τ [s], > 0 (versine; instead of eta_d).
    pub tau: Option<f64>,
    /// n of Eq. 6.10 (versine), 1 ≤ n ≤ 10⁶ (default 10).
    pub residual_period: Option<u32>,
    /// Kind table: the log (relative to the scene; default: the `[measured]` log).
    pub file: Option<PathBuf>,
    /// Kind table: the column x0 follows [m | rad; a unit in its header is converted].
    pub column: Option<String>,
    /// Kind table: the log's time column (default: the `[measured]` one, else `t`).
    pub time: Option<String>,
    /// Kind table: x0 = scale · column + offset (default 1).
    pub scale: Option<f64>,
    /// Kind table: [m | rad] (default 0).
    pub offset: Option<f64>,
    /// Kind table: "linear" or "hold" between the log's samples (default linear).
    pub interpolation: Option<TableInterpolation>,
    /// Kind table: the log's time stamp that is the run's t = 0 [s] (default: the
    /// `[measured]` start for its log, else the first stamp).
    pub start: Option<f64>,
    /// Kind table: the table acts this much later [s], any sign (default 0).
    pub delay: Option<f64>,
}

impl BaseSection {
    /// The table keys of kind table.
    pub fn table_keys(&self) -> TableKeys<'_> {
        TableKeys {
            section: "base",
            file: self.file.as_ref(),
            column: self.column.as_ref(),
            time: self.time.as_ref(),
            scale: self.scale,
            offset: self.offset,
            interpolation: self.interpolation,
            start: self.start,
            delay: self.delay,
        }
    }
}

/// `[rig]`: how the multibody rig models its elements (Sec. 4.2–4.3).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigSection {
    /// "electromagnetic" (coil, H-bridge, armature ring, friction clamp) or "ideal" (instant
    /// lock) (default electromagnetic).
    #[serde(default)]
    pub clutch: RigClutch,
    /// Clamping torque M_c of a seated clutch [N·m], > 0 (Table 4.1: 1.85, the default).
    #[serde(default = "default_clamping")]
    pub clamping_torque: f64,
    /// Working air gap δ [m], 0 < δ ≤ 5e-3 (default 0.6e-3, Sec. 4.3.1).
    #[serde(default = "default_gap")]
    pub air_gap: f64,
    /// Residual magnetic gap δ_r of a seated clutch [m], 0 < δ_r ≤ 1e-3 (default: the
    /// design's 0.1e-3).
    pub residual_gap: Option<f64>,
    /// "current_loop" (DC motor with PI current control, Eq. 4.24–4.25) or "ideal" (M_d as
    /// demanded) (default current_loop).
    #[serde(default)]
    pub motor: RigMotor,
    /// The motor's K_t = K_e [N·m/A] (Eq. 4.24), 0 < K_t ≤ 10 (default: the DCX32L's
    /// 0.0585); it also turns a current table into torque.
    pub motor_constant: Option<f64>,
    /// Quantised encoders (16384 and 10000 counts per turn) (default true); false: the exact
    /// angles and θ̇1, a speed below the rig's stick speed of 1e-6 rad/s read as 0.
    #[serde(default = "yes")]
    pub encoders: bool,
    /// Physics steps per sampling period, 1 ≤ n ≤ 10000 (default 56: dt ≈ 1 ms at η_s = 100),
    /// or "auto": the rig's own step rule (`RigConfig::auto_steps_per_sample`: its fastest
    /// frequency ω resolved with ω dt ≤ 0.016, at least 20), for a study whose points change J2
    /// or the springs.
    #[serde(default = "default_steps")]
    pub steps_per_sample: StepsPerSample,
    /// Equal parts a physics step comes in while an electromagnetic clutch is in transit, each
    /// with its own mean clamping capacity and rapier step, 1 ≤ n ≤ 16 (default 2: at J1/J2 =
    /// 50 and 56 steps a sample, 0.50 % off a finer run, 1.69 % with 1; BENCHMARKS.md).
    pub transit_splits: Option<u32>,
    /// Rapier solver iterations per step, 1 ≤ n ≤ 100 (default 2: the Fig. 4.20 scene has
    /// converged to 1 % at 56 steps a sample with it, `fours-rig`'s convergence test).
    #[serde(default = "default_iterations")]
    pub solver_iterations: u32,
    /// Inertia ratio J1/J2 [-], 1 ≤ ratio ≤ 10⁴, instead of `plant.m2`: J2 = J1/ratio (the
    /// rig designer's knob; the thesis's rig has 15.37 with its auxiliary block).
    pub inertia_ratio: Option<f64>,
    /// J1 from the plate's geometry instead of `plant.m1`.
    pub plate: Option<RotorGeometry>,
    /// J2 from the armature shaft's (with its ring) geometry instead of `plant.m2`.
    pub shaft: Option<RotorGeometry>,
    /// The armature ring as a body of its own (mass m2 = 0.33 kg, its inertia part of J2;
    /// electromagnetic clutches only); false lumps it into the shaft (default true).
    #[serde(default = "yes")]
    pub ring_body: bool,
    /// The ring's inner and outer radius [m], 0 ≤ inner < outer ≤ 1 (defaults 0.05 and
    /// 0.07: the thesis gives the mass, not the size); its inertia m2 (r_in² + r_out²)/2 must
    /// stay below J2.
    #[serde(default = "default_ring_inner")]
    pub ring_inner_radius: f64,
    #[serde(default = "default_ring_outer")]
    pub ring_outer_radius: f64,
    /// Deflection where a spiral spring's coils touch its housing (Sec. 4.4.2, Fig. 4.8)
    /// [rad], > 0; both springs; give it with housing_stiffness (default: no contact).
    pub housing_angle: Option<f64>,
    /// Stiffness the housing adds beyond housing_angle [N·m/rad], > 0.
    pub housing_stiffness: Option<f64>,
}

/// A rotor's axial inertia from its geometry, a (hollow) cylinder through parry3d's mass
/// properties, plus what the shape leaves out: J = J_cylinder + extra_inertia [kg·m²].
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorGeometry {
    /// ρ [kg/m³], > 0 (steel ≈ 7850, aluminium ≈ 2700).
    pub density: f64,
    /// Outer radius [m], > 0.
    pub outer_radius: f64,
    /// Inner radius [m], 0 ≤ r_in < outer_radius (default 0: a disc).
    #[serde(default)]
    pub inner_radius: f64,
    /// Axial thickness [m], > 0.
    pub thickness: f64,
    /// Inertia the shape leaves out (motor rotor, auxiliary block, hub) [kg·m²], ≥ 0
    /// (default 0).
    #[serde(default)]
    pub extra_inertia: f64,
}

impl RotorGeometry {
    /// J [kg·m²].
    pub fn inertia(&self) -> f64 {
        fours_rig::rotor_inertia(
            self.density,
            self.inner_radius,
            self.outer_radius,
            self.thickness,
        ) + self.extra_inertia
    }

    fn validate(&self, c: &mut Checker, key: &str) {
        c.positive(&format!("{key}.density"), self.density);
        c.positive(&format!("{key}.outer_radius"), self.outer_radius);
        c.positive(&format!("{key}.thickness"), self.thickness);
        c.non_negative(&format!("{key}.extra_inertia"), self.extra_inertia);
        c.check(
            &format!("{key}.inner_radius"),
            self.inner_radius,
            self.inner_radius >= 0.0 && self.inner_radius < self.outer_radius,
            "0 <= inner_radius < outer_radius",
        );
    }
}

#[derive(Copy, Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum RigClutch {
    #[default]
    Electromagnetic,
    Ideal,
}

#[derive(Copy, Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum RigMotor {
    #[default]
    CurrentLoop,
    Ideal,
}

fn default_clamping() -> f64 {
    table_4_1::CLAMPING_TORQUE
}
fn default_gap() -> f64 {
    table_4_1::AIR_GAP
}
fn yes() -> bool {
    true
}
fn default_ring_inner() -> f64 {
    fours_rig::RingGeometry::default().inner_radius
}
fn default_ring_outer() -> f64 {
    fours_rig::RingGeometry::default().outer_radius
}
fn default_steps() -> StepsPerSample {
    StepsPerSample::Fixed(56)
}

/// `rig.steps_per_sample`: a number of physics steps per sampling period, or "auto".
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum StepsPerSample {
    Fixed(u32),
    /// The rig's step rule, resolved with the rig's parameters.
    Auto,
}

impl<'de> Deserialize<'de> for StepsPerSample {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Steps;
        impl serde::de::Visitor<'_> for Steps {
            type Value = StepsPerSample;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a whole number of steps, 1 <= steps_per_sample <= 10000, or \"auto\"")
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
                u32::try_from(v)
                    .map(StepsPerSample::Fixed)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Signed(v), &self))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
                u32::try_from(v)
                    .map(StepsPerSample::Fixed)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Unsigned(v), &self))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
                match v {
                    "auto" => Ok(StepsPerSample::Auto),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Str(v), &self)),
                }
            }
        }
        d.deserialize_any(Steps)
    }
}
fn default_iterations() -> u32 {
    2
}

impl Default for RigSection {
    fn default() -> Self {
        toml::from_str("").expect("every key has a default")
    }
}

/// `[plant] kind`: which engine runs the scene.
#[derive(Copy, Clone, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum PlantKind {
    /// The lumped model run by the exact engine: the ideal 4S of chapter 2 and the reduced
    /// rig of chapter 4 (connection-point inertia, damping and friction per subsystem).
    Ideal,
    /// The rotary rig as a multibody model (rapier3d-f64 bodies and joints, clutches, motor and
    /// encoders in a headless bevy schedule); the plant keys give J1, J2, kθ1, kθ2, D1, D2 and
    /// the Coulomb torques, `[rig]` the elements.
    Rig,
    /// The Parallel Stiffness Switch System of chapter 6 (Fig. 2.2) on its exact engine: k1 is
    /// the stiffness k with the switch closed, keys kappa and delta_d, laws psss_open and
    /// psss_closed; `initial.x2` is the deformation y of the switched spring Δk.
    Psss,
}

/// `[plant] friction`: a named set of the rotary rig's friction per subsystem.
#[derive(Copy, Clone, Debug, Deserialize, PartialEq)]
pub enum FrictionSet {
    /// Table 4.2 as printed (the thesis's simulations): D = 0.023 / 0.02, M_fc = 0.0087 /
    /// 0.0092 N·m.
    #[serde(rename = "table_4_2")]
    Table42,
    /// The rig's bearings, at which Sec. 4.4.1's identifications return Table 4.2:
    /// D = 0.0303 / 0.0267, M_fc = 0.00809 / 0.00862 N·m.
    #[serde(rename = "sec_4_4_1_inverted")]
    Sec441Inverted,
}

impl FrictionSet {
    pub fn values(self) -> fours_model::SubsystemFriction {
        match self {
            FrictionSet::Table42 => fours_model::SubsystemFriction::TABLE_4_2,
            FrictionSet::Sec441Inverted => fours_model::SubsystemFriction::SEC_4_4_1_INVERTED,
        }
    }
}

/// Parameters of the lumped plant; rotational scenes read kg as kg·m², m as rad, N as N·m.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSection {
    pub kind: PlantKind,
    /// Payload mass m1 or plate inertia J1 [kg | kg·m²], > 0. Required, except on the rig
    /// with `[rig] plate` (J1 from geometry).
    pub m1: Option<f64>,
    /// Connection-point mass m2 or shaft inertia J2 [kg | kg·m²], ≥ 0 (default 0).
    #[serde(default)]
    pub m2: f64,
    /// Stiffness of spring 1 [N/m | N·m/rad], > 0. Required, except with a versine `[base]`
    /// that gives both `tau` and `eta_d`: then T0 = η_d τ and k1 = m1 (2π/T0)² (Eq. 6.7 at
    /// constant τ, as chapter 6 varies η_d).
    pub k1: Option<f64>,
    /// Stiffness of spring 2 [N/m | N·m/rad], > 0 (default k1).
    pub k2: Option<f64>,
    /// A named friction set of the rotary rig (rotational plants only): `table_4_2` or
    /// `sec_4_4_1_inverted`. It gives the four keys below that the scene leaves out.
    pub friction: Option<FrictionSet>,
    /// Damping ratio D1 of subsystem 1 (Sec. 4.4.1) [-], 0 ≤ D1 < 10 (default: the friction
    /// set's, else 0).
    damping_ratio1: Option<f64>,
    /// Damping ratio D2 of subsystem 2 [-], 0 ≤ D2 < 10 (default as D1).
    damping_ratio2: Option<f64>,
    /// Coulomb friction of subsystem 1 [N | N·m], ≥ 0 (default as D1).
    coulomb1: Option<f64>,
    /// Coulomb friction of subsystem 2 [N | N·m], ≥ 0 (default as D1).
    coulomb2: Option<f64>,
    /// Rotational rig (angles in rad) rather than translational (default false).
    #[serde(default)]
    pub rotational: bool,
    /// PSSS κ = Δk/k [-], 0 < κ < 1 (Table 6.2: 0.5). Kind psss only, required.
    pub kappa: Option<f64>,
    /// PSSS damper Δd of the released spring [N·s/m], ≥ 0 (Table 6.2: 1). Kind psss only,
    /// required.
    pub delta_d: Option<f64>,
}

impl PlantSection {
    fn friction_set(&self) -> fours_model::SubsystemFriction {
        self.friction
            .map_or(fours_model::SubsystemFriction::NONE, FrictionSet::values)
    }

    /// D1, D2 [-]: the scene's keys, else its friction set's, else 0.
    pub fn damping_ratios(&self) -> [f64; 2] {
        let f = self.friction_set().damping_ratio;
        [
            self.damping_ratio1.unwrap_or(f[0]),
            self.damping_ratio2.unwrap_or(f[1]),
        ]
    }

    /// M_fc1, M_fc2 [N | N·m]: the scene's keys, else its friction set's, else 0.
    pub fn coulombs(&self) -> [f64; 2] {
        let f = self.friction_set().coulomb;
        [self.coulomb1.unwrap_or(f[0]), self.coulomb2.unwrap_or(f[1])]
    }
}

/// `[initial]`: the state at t = 0.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// x1(0) [m | rad], finite.
    #[serde(default)]
    pub x1: f64,
    /// ẋ1(0) [m/s | rad/s], finite.
    #[serde(default)]
    pub v1: f64,
    /// x2(0) = u2(0), the pre-storage [m | rad], finite.
    #[serde(default)]
    pub x2: f64,
    /// Pre-storage γ = x2(0)/x̂0 (Eq. 6.8) [-], finite; with a `[base]` only, instead of x2.
    pub gamma: Option<f64>,
}

/// `[sampling]`: the controller clock, relative to the plant or absolute (one of the two).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sampling {
    /// η_s = ω_s/ω0 (Eq. 2.51) [-], 2 ≤ η_s ≤ 10⁷: T_s follows ω0.
    pub eta_s: Option<f64>,
    /// T_s [s], > 0, with η_s = 2π/(T_s ω0) ≥ 2: a controller's fixed period, which stays
    /// put when a fit or a sweep moves ω0 (a rig's 56.45 ms, Sec. 4.4.1).
    pub ts: Option<f64>,
}

/// `[law]`: the law's name and its own keys (`fours laws` lists both); keys of other laws
/// are rejected.
#[derive(Clone, Debug, Deserialize)]
pub struct LawSection {
    /// A registered law ([`Laws`]).
    pub kind: String,
    /// Every other key of the table, checked by the law's plugin.
    #[serde(flatten)]
    pub keys: toml::Table,
}

impl LawSection {
    pub fn keys(&self) -> Keys {
        Keys(self.keys.clone())
    }
}

/// `[disturbance] kind`.
#[derive(Copy, Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum DisturbanceKind {
    /// No disturbance. No keys.
    #[default]
    None,
    /// A step of `amplitude` from `t_on`. Keys: amplitude, t_on.
    Step,
    /// F̂ sin(Ω t + φ) (Eq. 2.18). Keys: amplitude, eta_d or omega, phase.
    Harmonic,
    /// A sum of harmonics. Keys: components (an array of tables with the harmonic's keys).
    Harmonics,
    /// F or M_d follows a column of a log (a measured motor reference). Keys: the table keys
    /// ([`TableKeys`]).
    Table,
}

/// `[disturbance]`: F(t) or M_d(t), the kind and its keys.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSection {
    #[serde(default)]
    pub kind: DisturbanceKind,
    /// Step level F0 or harmonic amplitude F̂ [N | N·m], finite. Required.
    pub amplitude: Option<f64>,
    /// Step switch-on time [s], ≥ 0 (default 0).
    pub t_on: Option<f64>,
    /// η_d = Ω/ω0 (Eq. 2.22) [-], ≥ 0; give either eta_d or omega.
    pub eta_d: Option<f64>,
    /// Ω [rad/s], ≥ 0; give either eta_d or omega.
    pub omega: Option<f64>,
    /// φ [rad], finite (default 0).
    pub phase: Option<f64>,
    /// The harmonics of kind = "harmonics".
    pub components: Option<Vec<HarmonicSpec>>,
    /// Kind table: the log (relative to the scene; default: the `[measured]` log).
    pub file: Option<PathBuf>,
    /// Kind table: the column F follows [N | N·m; a unit in its header is converted, a
    /// current `[A]` on the rig by its motor's K_t].
    pub column: Option<String>,
    /// Kind table: the log's time column (default: the `[measured]` one, else `t`).
    pub time: Option<String>,
    /// Kind table: F = scale · column + offset (default 1).
    pub scale: Option<f64>,
    /// Kind table: [N | N·m] (default 0).
    pub offset: Option<f64>,
    /// Kind table: "linear" or "hold" between the log's samples (default linear).
    pub interpolation: Option<TableInterpolation>,
    /// Kind table: the log's time stamp that is the run's t = 0 [s] (default: the
    /// `[measured]` start for its log, else the first stamp).
    pub start: Option<f64>,
    /// Kind table: the table acts this much later [s], any sign (default 0).
    pub delay: Option<f64>,
}

impl DisturbanceSection {
    /// The table keys of kind table.
    pub fn table_keys(&self) -> TableKeys<'_> {
        TableKeys {
            section: "disturbance",
            file: self.file.as_ref(),
            column: self.column.as_ref(),
            time: self.time.as_ref(),
            scale: self.scale,
            offset: self.offset,
            interpolation: self.interpolation,
            start: self.start,
            delay: self.delay,
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HarmonicSpec {
    /// F̂ [N | N·m], finite.
    pub amplitude: f64,
    /// η_d = Ω/ω0 (Eq. 2.22) [-], ≥ 0; give either eta_d or omega.
    pub eta_d: Option<f64>,
    /// Ω [rad/s], ≥ 0; give either eta_d or omega.
    pub omega: Option<f64>,
    /// φ [rad], finite (default 0).
    #[serde(default)]
    pub phase: f64,
}

/// `[run]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    /// Simulated duration [s], 0 < t_end, at most 10¹¹ sampling periods. Optional with a
    /// versine `[base]`: the run then ends with the residual window of Eq. 6.10; and with a
    /// `[measured]` log: the run then ends with the log.
    pub t_end: Option<f64>,
}

/// `[record]`: what the outputs keep.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordSection {
    /// Rows per simulated second [1/s], ≥ 0; 0 keeps every sample. Rows come from buckets
    /// that keep each bucket's extremes of x1, so chattering is not aliased away.
    #[serde(default = "default_rate")]
    pub rate: f64,
    /// Most rows a run keeps, ≥ 0 (default 200 000; 0: no limit). Longer runs get larger
    /// buckets, so a 10⁶ s run stays small.
    #[serde(default = "default_max_rows")]
    pub max_rows: u64,
}

fn default_max_rows() -> u64 {
    200_000
}

fn default_rate() -> f64 {
    200.0
}

impl Default for RecordSection {
    fn default() -> Self {
        RecordSection {
            rate: default_rate(),
            max_rows: default_max_rows(),
        }
    }
}

struct Checker(Vec<KeyError>);

impl Checker {
    fn check(&mut self, key: &str, v: f64, ok: bool, allowed: &str) {
        if !(v.is_finite() && ok) {
            self.0.push(KeyError {
                key: key.into(),
                message: format!(
                    "{} is out of range: allowed {allowed}",
                    crate::registry::number_text(v)
                ),
            });
        }
    }
    fn positive(&mut self, key: &str, v: f64) {
        self.check(key, v, v > 0.0, "a finite number > 0");
    }
    fn non_negative(&mut self, key: &str, v: f64) {
        self.check(key, v, v >= 0.0, "a finite number >= 0");
    }
    fn finite(&mut self, key: &str, v: f64) {
        self.check(key, v, true, "a finite number");
    }
    fn fail(&mut self, key: &str, message: String) {
        self.0.push(KeyError {
            key: key.into(),
            message,
        });
    }
    fn required<T>(&mut self, key: &str, v: Option<T>) -> Option<T> {
        if v.is_none() {
            self.fail(key, "is required for this kind".into());
        }
        v
    }
    /// Rejects keys that belong to another kind of the section.
    fn only_keys(&mut self, section: &str, kind: &str, keys: &[(&str, bool)], own: &[&str]) {
        for (k, present) in keys {
            if *present && !own.contains(k) {
                let allowed = if own.is_empty() {
                    "none".to_string()
                } else {
                    own.join(", ")
                };
                self.fail(
                    &format!("{section}.{k}"),
                    format!("is not a key of {section} kind {kind} (its keys: {allowed})"),
                );
            }
        }
    }
}

/// Most sampling periods one run may take (10¹¹, about an hour and a half at 20 M/s).
const MAX_SAMPLES: f64 = 1e11;

impl Scene {
    /// Checks every value against its range and every key against its section's kind;
    /// the first violation is returned.
    pub fn validate(&self, plugins: &Plugins) -> Result<(), KeyError> {
        let laws = &plugins.laws;
        let mut c = Checker(vec![]);
        let p = &self.plant;
        let plate = self.rig.as_ref().and_then(|r| r.plate.as_ref());
        match (p.m1, plate) {
            (Some(m1), None) => c.positive("plant.m1", m1),
            (None, Some(g)) => g.validate(&mut c, "rig.plate"),
            (None, None) => c.fail(
                "plant.m1",
                "is required (on the rig, [rig] plate can give J1 from geometry instead)".into(),
            ),
            (Some(_), Some(_)) => c.fail(
                "rig.plate",
                "give either plant.m1 (J1) or rig.plate (J1 from geometry)".into(),
            ),
        }
        c.non_negative("plant.m2", p.m2);
        match (p.k1, self.shock_period()) {
            (Some(k1), None) => c.positive("plant.k1", k1),
            (None, Some(_)) => {}
            (None, None) => c.fail(
                "plant.k1",
                "is required (a versine [base] with both tau and eta_d derives it instead)".into(),
            ),
            (Some(_), Some(_)) => c.fail(
                "plant.k1",
                "is derived from base.tau and base.eta_d (k1 = m1 (2π/(η_d τ))², Eq. 6.7): give either k1 or both of them".into(),
            ),
        }
        if let Some(k2) = p.k2 {
            c.positive("plant.k2", k2);
        }
        let ([d1, d2], [fc1, fc2]) = (p.damping_ratios(), p.coulombs());
        c.check(
            "plant.damping_ratio1",
            d1,
            (0.0..10.0).contains(&d1),
            "0 <= D1 < 10",
        );
        c.check(
            "plant.damping_ratio2",
            d2,
            (0.0..10.0).contains(&d2),
            "0 <= D2 < 10",
        );
        c.non_negative("plant.coulomb1", fc1);
        c.non_negative("plant.coulomb2", fc2);
        if p.friction.is_some() && !p.rotational {
            c.fail(
                "plant.friction",
                "names a set of the rotary rig (N·m): for rotational plants only (plant.rotational = true)".into(),
            );
        }
        c.finite("initial.x1", self.initial.x1);
        c.finite("initial.v1", self.initial.v1);
        c.finite("initial.x2", self.initial.x2);
        if let Some(g) = self.initial.gamma {
            c.finite("initial.gamma", g);
            if self.base.is_none() {
                c.fail(
                    "initial.gamma",
                    "is only for scenes with a [base] (γ = x2(0)/x̂0, Eq. 6.8)".into(),
                );
            } else if self.initial.x2 != 0.0 {
                c.fail(
                    "initial.gamma",
                    "give either initial.x2 or initial.gamma".into(),
                );
            }
        }
        let eta_s = self.eta_s();
        match (self.sampling.eta_s, self.sampling.ts) {
            (Some(e), None) => c.check(
                "sampling.eta_s",
                e,
                (2.0..=1e7).contains(&e),
                "2 <= eta_s <= 1e7",
            ),
            (None, Some(ts)) => c.check(
                "sampling.ts",
                ts,
                ts > 0.0 && (2.0..=1e7).contains(&eta_s),
                "ts > 0 with eta_s = 2π/(ts ω0) in 2 ..= 1e7",
            ),
            (Some(_), Some(_)) => c.fail(
                "sampling.ts",
                "give either sampling.eta_s or sampling.ts, not both".into(),
            ),
            (None, None) => c.fail(
                "sampling.eta_s",
                "is required (or sampling.ts, the period in s)".into(),
            ),
        }
        match self.run.t_end {
            Some(t) => c.positive("run.t_end", t),
            None if self.shock_window_end().is_none() => c.fail(
                "run.t_end",
                "is required (only a versine [base] ends by itself, with the window of Eq. 6.10, and a [measured] log, with the log)"
                    .into(),
            ),
            None => {}
        }
        c.non_negative("record.rate", self.record.rate);
        if let Some(m) = &self.measured {
            for (signal, v) in &m.offsets {
                if !super::measured::COMPARABLE.contains(&signal.as_str()) {
                    c.fail(
                        &format!("measured.offsets.{signal}"),
                        format!(
                            "is not a signal a log can be compared with: {}",
                            super::measured::COMPARABLE.join(", ")
                        ),
                    );
                }
                c.finite(&format!("measured.offsets.{signal}"), *v);
            }
            for signal in m.signals.keys() {
                if !super::measured::COMPARABLE.contains(&signal.as_str()) {
                    c.fail(
                        &format!("measured.signals.{signal}"),
                        format!(
                            "is not a signal a log can be compared with: {}",
                            super::measured::COMPARABLE.join(", ")
                        ),
                    );
                }
            }
        }
        if laws.get(&self.law.kind).is_none() {
            c.fail("law.kind", laws.unknown(&self.law.kind));
        }
        self.validate_disturbance(&mut c);
        self.validate_rig(&mut c);
        self.validate_base(&mut c);
        self.validate_psss(&mut c);
        self.validate_law(laws, &mut c);
        self.validate_elements(plugins, &mut c);
        self.validate_engine(plugins, &mut c);
        if c.0.is_empty() {
            let samples = self.t_end() / self.ts();
            if samples > MAX_SAMPLES {
                c.fail(
                    "run.t_end",
                    format!(
                        "{} s needs {samples:.3e} sampling periods of T_s = {:e} s (from η_s = {} and ω0 = √(k1/m1) = {:e} rad/s): allowed at most {MAX_SAMPLES:e}",
                        crate::registry::number_text(self.t_end()),
                        self.ts(),
                        crate::registry::number_text(self.eta_s()),
                        self.omega0()
                    ),
                );
            } else if samples < 1.0 {
                let ts = self.ts();
                c.fail(
                    "run.t_end",
                    format!(
                        "{} s is shorter than one sampling period T_s = 2π/(η_s ω0) = {ts:e} s (ω0 = √(k1/m1) = {:e} rad/s): the run would not take one step",
                        self.t_end(),
                        self.omega0()
                    ),
                );
            }
        }
        c.0.into_iter().next().map_or(Ok(()), Err)
    }

    /// What a law is built from: ω0 of subsystem 1, the sampling and a shock's duration.
    pub fn law_context(&self) -> LawContext {
        LawContext {
            omega0: self.omega0(),
            eta_s: self.eta_s(),
            ts: self.sampler(self.omega0()).map_or(f64::NAN, |s| s.ts),
            shock_duration: self.shock_duration(),
        }
    }

    /// η_s = ω_s/ω0 [-]: `sampling.eta_s`, or 2π/(T_s ω0) from `sampling.ts`.
    pub fn eta_s(&self) -> f64 {
        match (self.sampling.eta_s, self.sampling.ts) {
            (Some(e), _) => e,
            (None, Some(ts)) => std::f64::consts::TAU / (ts * self.omega0()),
            (None, None) => f64::NAN,
        }
    }

    /// The sampling period T_s [s] (Eq. 2.51 from η_s, or `sampling.ts`), unchecked.
    pub fn ts(&self) -> f64 {
        match self.sampling.ts {
            Some(ts) => ts,
            None => fours_model::Sampler::period(self.eta_s(), self.omega0()),
        }
    }

    /// The controller clock of a plant whose ω0 is `omega0` [rad/s].
    pub fn sampler(&self, omega0: f64) -> Result<fours_model::Sampler, fours_model::ModelError> {
        match self.sampling.ts {
            Some(ts) => fours_model::Sampler::from_period(ts),
            None => fours_model::Sampler::from_eta_s(self.eta_s(), omega0),
        }
    }

    /// `[engine]`: a registered engine, for a lumped plant, with its keys.
    fn validate_engine(&self, plugins: &Plugins, c: &mut Checker) {
        let Some(e) = &self.engine else {
            return;
        };
        if self.plant.kind != PlantKind::Ideal {
            return c.fail("engine.kind", "an engine is for plant kind ideal".into());
        }
        let Some(p) = plugins.engine(&e.kind) else {
            let names: Vec<&str> = plugins.engines.iter().map(|e| e.name()).collect();
            let known = match names.as_slice() {
                [] => "none besides the exact one (a plugin crate's binary adds them)".to_string(),
                n => n.join(", "),
            };
            return c.fail(
                "engine.kind",
                format!("unknown engine `{}`: the engines are {known}", e.kind),
            );
        };
        let keys = Keys(e.keys.clone());
        if let Err(err) = crate::registry::check(&format!("engine {}", e.kind), p.keys(), &keys) {
            c.fail(&format!("engine.{}", err.key), err.message);
        }
    }

    /// Each `[elements.NAME]`: a registered element, for the rig, with its keys.
    fn validate_elements(&self, plugins: &Plugins, c: &mut Checker) {
        for (name, table) in &self.elements {
            let key = format!("elements.{name}");
            if self.plant.kind != PlantKind::Rig {
                return c.fail(&key, "elements are for plant kind rig".into());
            }
            let Some(e) = plugins.element(name) else {
                let names: Vec<&str> = plugins.elements.iter().map(|e| e.name()).collect();
                let known = match names.as_slice() {
                    [] => "none (a plugin crate's binary adds them)".to_string(),
                    n => n.join(", "),
                };
                return c.fail(
                    &key,
                    format!("unknown element `{name}`: the elements are {known}"),
                );
            };
            let Some(table) = table.as_table() else {
                return c.fail(&key, "is a table of the element's keys".into());
            };
            let keys = Keys(table.clone());
            if let Err(err) = crate::registry::check(&format!("element {name}"), e.keys(), &keys) {
                return c.fail(&format!("{key}.{}", err.key), err.message);
            }
        }
    }

    /// The law's keys through its plugin.
    fn validate_law(&self, laws: &Laws, c: &mut Checker) {
        if !c.0.is_empty() {
            return;
        }
        if let Err(e) = laws.build(&self.law.kind, &self.law.keys(), &self.law_context()) {
            c.fail(&e.key, e.message);
        }
    }

    /// The PSSS's keys.
    fn validate_psss(&self, c: &mut Checker) {
        let p = &self.plant;
        if p.kind == PlantKind::Psss && self.analysis.identification {
            c.fail(
                "analysis.identification",
                "is only for plant kinds ideal and rig (it identifies the 4S's plate)".into(),
            );
        }
        if p.kind != PlantKind::Psss {
            for (key, present) in [
                ("kappa", p.kappa.is_some()),
                ("delta_d", p.delta_d.is_some()),
            ] {
                if present {
                    c.fail(
                        &format!("plant.{key}"),
                        "is only for plant kind psss".into(),
                    );
                }
            }
            return;
        }
        if let Some(k) = c.required("plant.kappa", p.kappa) {
            c.check("plant.kappa", k, k > 0.0 && k < 1.0, "0 < kappa < 1");
        }
        if let Some(d) = c.required("plant.delta_d", p.delta_d) {
            c.non_negative("plant.delta_d", d);
        }
        let only = "0 for plant kind psss (its springs are k1 − Δk and Δk, its damper delta_d)";
        let ([d1, d2], [fc1, fc2]) = (p.damping_ratios(), p.coulombs());
        for (key, v) in [
            ("plant.m2", p.m2),
            ("plant.damping_ratio1", d1),
            ("plant.damping_ratio2", d2),
            ("plant.coulomb1", fc1),
            ("plant.coulomb2", fc2),
        ] {
            c.check(key, v, v == 0.0, only);
        }
        if p.k2.is_some() {
            c.fail(
                "plant.k2",
                "is not a key of plant kind psss (k1 is its k)".into(),
            );
        }
        if p.rotational {
            c.fail("plant.rotational", "is not for plant kind psss".into());
        }
        if self.disturbance.kind != DisturbanceKind::None {
            c.fail(
                "disturbance.kind",
                "is none for plant kind psss: its input is the [base]".into(),
            );
        }
    }

    fn validate_disturbance(&self, c: &mut Checker) {
        let d = &self.disturbance;
        let mut keys = vec![
            ("amplitude", d.amplitude.is_some()),
            ("t_on", d.t_on.is_some()),
            ("eta_d", d.eta_d.is_some()),
            ("omega", d.omega.is_some()),
            ("phase", d.phase.is_some()),
            ("components", d.components.is_some()),
        ];
        keys.extend(d.table_keys().present());
        let own: &[&str] = match d.kind {
            DisturbanceKind::None => &[],
            DisturbanceKind::Step => &["amplitude", "t_on"],
            DisturbanceKind::Harmonic => &["amplitude", "eta_d", "omega", "phase"],
            DisturbanceKind::Harmonics => &["components"],
            DisturbanceKind::Table => &TableKeys::NAMES,
        };
        c.only_keys(
            "disturbance",
            &format!("{:?}", d.kind).to_lowercase(),
            &keys,
            own,
        );
        match d.kind {
            DisturbanceKind::None => {}
            DisturbanceKind::Table => d.table_keys().validate(c, self.measured.is_some()),
            DisturbanceKind::Step => {
                if let Some(a) = c.required("disturbance.amplitude", d.amplitude) {
                    c.finite("disturbance.amplitude", a);
                }
                c.non_negative("disturbance.t_on", d.t_on.unwrap_or(0.0));
            }
            DisturbanceKind::Harmonic => {
                let h = HarmonicSpec {
                    amplitude: d.amplitude.unwrap_or(f64::NAN),
                    eta_d: d.eta_d,
                    omega: d.omega,
                    phase: d.phase.unwrap_or(0.0),
                };
                c.required("disturbance.amplitude", d.amplitude);
                check_harmonic(c, "disturbance", &h);
            }
            DisturbanceKind::Harmonics => {
                let Some(components) = c.required("disturbance.components", d.components.as_ref())
                else {
                    return;
                };
                if components.is_empty() {
                    c.fail(
                        "disturbance.components",
                        "give at least one component".into(),
                    );
                }
                for (i, h) in components.iter().enumerate() {
                    check_harmonic(c, &format!("disturbance.components.{i}"), h);
                }
            }
        }
    }

    fn validate_base(&self, c: &mut Checker) {
        let Some(b) = &self.base else { return };
        // The exact engine measures the springs from the base for a massless connection point
        // and without Coulomb friction; the rig's driven base takes both.
        if self.plant.kind == PlantKind::Ideal {
            for (key, v) in [
                ("plant.m2", self.plant.m2),
                ("plant.coulomb1", self.plant.coulombs()[0]),
                ("plant.coulomb2", self.plant.coulombs()[1]),
            ] {
                c.check(key, v, v == 0.0, "0 with a [base] (base excitation needs a massless connection point and no Coulomb friction)");
            }
        }
        if b.kind == BaseKind::Table {
            let keys = [
                ("amplitude", b.amplitude.is_some()),
                ("eta_d", b.eta_d.is_some()),
                ("omega", b.omega.is_some()),
                ("tau", b.tau.is_some()),
                ("residual_period", b.residual_period.is_some()),
            ];
            c.only_keys("base", "table", &keys, &[]);
            return b.table_keys().validate(c, self.measured.is_some());
        }
        c.only_keys(
            "base",
            &format!("{:?}", b.kind).to_lowercase(),
            &b.table_keys().present(),
            &[],
        );
        if let Some(a) = c.required("base.amplitude", b.amplitude) {
            c.positive("base.amplitude", a);
        }
        let other = match b.kind {
            BaseKind::Harmonic => ("omega", b.omega, b.tau.map(|_| "tau")),
            BaseKind::Versine | BaseKind::Table => ("tau", b.tau, b.omega.map(|_| "omega")),
        };
        if let Some(wrong) = other.2 {
            c.fail(
                &format!("base.{wrong}"),
                format!("is not a key of base kind {:?}", b.kind),
            );
        }
        match (b.kind, b.eta_d, other.1) {
            (_, Some(e), None) => c.positive("base.eta_d", e),
            (_, None, Some(v)) => c.positive(&format!("base.{}", other.0), v),
            (BaseKind::Versine, Some(e), Some(tau)) => {
                c.positive("base.eta_d", e);
                c.positive("base.tau", tau);
            }
            (BaseKind::Versine, None, None) => c.fail(
                "base.eta_d",
                "give eta_d, tau, or both (then k1 follows from them, Eq. 6.7)".into(),
            ),
            _ => c.fail(
                "base.eta_d",
                format!("give exactly one of eta_d and {}", other.0),
            ),
        }
        if let Some(n) = b.residual_period {
            c.check(
                "base.residual_period",
                n as f64,
                (1..=1_000_000).contains(&n),
                "1 <= residual_period <= 1e6",
            );
            if b.kind == BaseKind::Harmonic {
                c.fail(
                    "base.residual_period",
                    "is only for base kind versine".into(),
                );
            }
        }
    }

    fn validate_rig(&self, c: &mut Checker) {
        match (self.plant.kind, &self.rig) {
            (PlantKind::Ideal | PlantKind::Psss, Some(_)) => {
                c.fail("rig", "is only for plant kind rig".into())
            }
            (PlantKind::Rig, rig) => {
                let r = rig.clone().unwrap_or_default();
                if let Some(g) = &r.shaft {
                    g.validate(c, "rig.shaft");
                    if self.plant.m2 != 0.0 || r.inertia_ratio.is_some() {
                        c.fail(
                            "rig.shaft",
                            "give one of plant.m2, rig.inertia_ratio and rig.shaft for J2".into(),
                        );
                    }
                }
                match r.inertia_ratio {
                    None if r.shaft.is_some() => {}
                    None if self.plant.m2 == 0.0 => c.fail(
                        "plant.m2",
                        "is required for plant kind rig: J2 > 0 (or rig.inertia_ratio, or rig.shaft)"
                            .into(),
                    ),
                    None => c.positive("plant.m2", self.plant.m2),
                    Some(q) => {
                        c.check(
                            "rig.inertia_ratio",
                            q,
                            (1.0..=1e4).contains(&q),
                            "1 <= inertia_ratio <= 1e4",
                        );
                        if self.plant.m2 != 0.0 {
                            c.fail(
                                "rig.inertia_ratio",
                                "give either plant.m2 (J2) or rig.inertia_ratio (J2 = J1/ratio)"
                                    .into(),
                            );
                        }
                    }
                }
                c.positive("rig.clamping_torque", r.clamping_torque);
                let (ri, ro) = (r.ring_inner_radius, r.ring_outer_radius);
                c.check(
                    "rig.ring_inner_radius",
                    ri,
                    ri >= 0.0 && ri < ro,
                    "0 <= ring_inner_radius < ring_outer_radius",
                );
                c.check(
                    "rig.ring_outer_radius",
                    ro,
                    ro > 0.0 && ro <= 1.0,
                    "0 < ring_outer_radius <= 1 m",
                );
                if r.ring_body && r.clutch == RigClutch::Electromagnetic && ri < ro {
                    let (j_ring, j2) = (
                        fours_rig::RingBody::flat(
                            fours_rig::EmClutchConfig::thesis().ring_mass,
                            ri,
                            ro,
                        )
                        .inertia,
                        self.m2(),
                    );
                    c.check(
                        "rig.ring_outer_radius",
                        ro,
                        j_ring < j2,
                        &format!("a ring inertia m2 (r_in² + r_out²)/2 = {j_ring:.4e} kg·m² below J2 = {j2:.4e} kg·m², which includes it (or rig.ring_body = false)"),
                    );
                }
                c.check(
                    "rig.air_gap",
                    r.air_gap,
                    r.air_gap > 0.0 && r.air_gap <= 5e-3,
                    "0 < air_gap <= 5e-3 m",
                );
                if let Some(g) = r.residual_gap {
                    c.check(
                        "rig.residual_gap",
                        g,
                        g > 0.0 && g <= 1e-3,
                        "0 < residual_gap <= 1e-3 m",
                    );
                }
                if let Some(k) = r.motor_constant {
                    c.check(
                        "rig.motor_constant",
                        k,
                        k > 0.0 && k <= 10.0,
                        "0 < motor_constant <= 10 N·m/A",
                    );
                }
                if let StepsPerSample::Fixed(n) = r.steps_per_sample {
                    let s = n as f64;
                    c.check(
                        "rig.steps_per_sample",
                        s,
                        (1.0..=1e4).contains(&s),
                        "1 <= steps_per_sample <= 10000, or \"auto\"",
                    );
                }
                let i = r.solver_iterations as f64;
                c.check(
                    "rig.solver_iterations",
                    i,
                    (1.0..=100.0).contains(&i),
                    "1 <= solver_iterations <= 100",
                );
                if let Some(n) = r.transit_splits {
                    let most = fours_rig::MAX_TRANSIT_SPLITS as u32;
                    c.check(
                        "rig.transit_splits",
                        n as f64,
                        (1..=most).contains(&n),
                        &format!("1 <= transit_splits <= {most}"),
                    );
                    if r.clutch == RigClutch::Ideal {
                        c.fail(
                            "rig.transit_splits",
                            "splits the steps of an electromagnetic clutch's transit: an ideal clutch has none (clutch = \"electromagnetic\")".into(),
                        );
                    }
                }
                match (r.housing_angle, r.housing_stiffness) {
                    (Some(a), Some(k)) => {
                        c.positive("rig.housing_angle", a);
                        c.positive("rig.housing_stiffness", k);
                    }
                    (None, None) => {}
                    (Some(_), None) => c.fail(
                        "rig.housing_angle",
                        "give it together with rig.housing_stiffness".into(),
                    ),
                    (None, Some(_)) => c.fail(
                        "rig.housing_stiffness",
                        "give it together with rig.housing_angle".into(),
                    ),
                }
            }
            _ => {}
        }
    }

    /// Allowed values that are probably not meant: a clamping torque below what the two
    /// springs can reach together (Eq. 4.15 with M_kmax of Eq. 4.23, Table 4.1: 0.677 N·m);
    /// a shaft so light against the plate that the rig's step loses accuracy (fours-rig's
    /// `free_decay_follows_the_formula_up_to_inertia_ratio_500`).
    pub fn warnings(&self) -> Vec<String> {
        const M_KMAX: f64 = table_4_1::M_KMAX;
        const VERIFIED_RATIO: f64 = 500.0;
        if self.plant.kind != PlantKind::Rig {
            return vec![];
        }
        let r = self.rig.clone().unwrap_or_default();
        let mut w = vec![];
        if r.clamping_torque < 2.0 * M_KMAX {
            w.push(format!(
                "rig.clamping_torque = {} N·m is below the springs' reachable torque 2 M_kmax = {} N·m (Eq. 4.15): the clutches will slip before the springs are full",
                r.clamping_torque,
                2.0 * M_KMAX
            ));
        }
        let ratio = self.m1() / self.m2();
        if ratio > VERIFIED_RATIO {
            w.push(format!(
                "J1/J2 = {ratio:.1} is above {VERIFIED_RATIO}, where the rig's step is verified (free decay within 0.5 %): at 1210 the period is off by +2.18 % with 2 solver iterations, +0.07 % with 8 (rig.solver_iterations = {})",
                r.solver_iterations
            ));
        }
        w
    }

    /// T0 = η_d τ [s] of a versine base that gives both (Eq. 6.7), which then sets k1.
    fn shock_period(&self) -> Option<f64> {
        let b = self.base.as_ref().filter(|b| b.kind == BaseKind::Versine)?;
        Some(b.eta_d? * b.tau?)
    }

    /// Stiffness of spring 1 [N/m | N·m/rad]: `plant.k1`, or m1 (2π/T0)² with T0 = η_d τ
    /// (Eq. 6.7) when a versine base gives both.
    pub fn k1(&self) -> f64 {
        match (self.plant.k1, self.shock_period()) {
            (Some(k1), _) => k1,
            (None, Some(t0)) => fours_model::thesis::stiffness_for_period(self.m1(), t0),
            (None, None) => f64::NAN,
        }
    }

    /// m2 or J2 [kg | kg·m²]: `plant.m2`, J1 / `rig.inertia_ratio`, or the inertia of
    /// `rig.shaft`.
    pub fn m2(&self) -> f64 {
        match self.rig.as_ref().and_then(|r| r.inertia_ratio) {
            Some(q) => self.m1() / q,
            None => match self.rig.as_ref().and_then(|r| r.shaft.as_ref()) {
                Some(g) => g.inertia(),
                None => self.plant.m2,
            },
        }
    }

    /// m1 or J1 [kg | kg·m²]: `plant.m1`, or the inertia of `rig.plate`.
    pub fn m1(&self) -> f64 {
        match (
            self.plant.m1,
            self.rig.as_ref().and_then(|r| r.plate.as_ref()),
        ) {
            (Some(m1), _) => m1,
            (None, Some(g)) => g.inertia(),
            (None, None) => f64::NAN,
        }
    }

    /// x2(0) [m | rad]: `initial.x2`, or γ x̂0 (Eq. 6.8).
    pub fn x2_initial(&self) -> f64 {
        match (self.initial.gamma, &self.base) {
            (Some(g), Some(b)) => g * b.amplitude.unwrap_or(0.0),
            _ => self.initial.x2,
        }
    }

    /// ω0 = √(k1/m1) of subsystem 1 [rad/s] (Eq. 2.21; the rig: √(kθ1/J1)).
    pub fn omega0(&self) -> f64 {
        (self.k1() / self.m1()).sqrt()
    }

    /// End of the window of Eq. 6.10, n T0 + τ [s], of a versine base (T0 = 2π/ω0 with ω0
    /// from k1 and m1).
    pub fn shock_window_end(&self) -> Option<f64> {
        let b = self.base.as_ref()?;
        let t0 = fours_model::thesis::natural_period(self.omega0());
        let tau = self.shock_duration()?;
        let n = b
            .residual_period
            .unwrap_or(fours_model::analysis::shock::RESIDUAL_PERIOD);
        Some(fours_model::analysis::shock::residual_window(tau, t0, n).1)
    }

    /// Whether angles, angular velocities and torques are the units: `plant.rotational`, and
    /// the rig always.
    pub fn rotational(&self) -> bool {
        self.plant.rotational || self.plant.kind == PlantKind::Rig
    }

    /// The duration τ of a versine base's shock [s]: `base.tau`, or Eq. 6.7 from `base.eta_d`.
    pub fn shock_duration(&self) -> Option<f64> {
        let b = self.base.as_ref().filter(|b| b.kind == BaseKind::Versine)?;
        let t0 = fours_model::thesis::natural_period(self.omega0());
        b.tau
            .or(b.eta_d.map(|e| fours_model::thesis::shock_duration(t0, e)))
    }

    /// Simulated duration [s]: `run.t_end`, or one sampling period past the end of the
    /// window of Eq. 6.10 (so its last instant is sampled).
    pub fn t_end(&self) -> f64 {
        let ts = self.ts();
        self.run
            .t_end
            .or_else(|| self.shock_window_end().map(|e| e + ts))
            .unwrap_or(f64::NAN)
    }

    /// The harmonics of the disturbance (empty for none and step).
    pub fn harmonics(&self) -> Vec<HarmonicSpec> {
        let d = &self.disturbance;
        match d.kind {
            DisturbanceKind::Harmonic => vec![HarmonicSpec {
                amplitude: d.amplitude.unwrap_or(0.0),
                eta_d: d.eta_d,
                omega: d.omega,
                phase: d.phase.unwrap_or(0.0),
            }],
            DisturbanceKind::Harmonics => d.components.clone().unwrap_or_default(),
            _ => vec![],
        }
    }
}

fn check_harmonic(c: &mut Checker, prefix: &str, h: &HarmonicSpec) {
    c.finite(&format!("{prefix}.amplitude"), h.amplitude);
    c.finite(&format!("{prefix}.phase"), h.phase);
    match (h.eta_d, h.omega) {
        (Some(e), None) => c.non_negative(&format!("{prefix}.eta_d"), e),
        (None, Some(w)) => c.non_negative(&format!("{prefix}.omega"), w),
        _ => c.fail(
            &format!("{prefix}.eta_d"),
            "give exactly one of eta_d and omega".into(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotor_inertia_from_geometry_is_the_cylinders() {
        // J = ½ ρ π h (r_o⁴ − r_i⁴) for a hollow cylinder about its axis, plus the extra.
        let g = RotorGeometry {
            density: 7850.0,
            outer_radius: 0.06,
            inner_radius: 0.03,
            thickness: 0.01,
            extra_inertia: 2e-3,
        };
        let closed =
            0.5 * 7850.0 * std::f64::consts::PI * 0.01 * (0.06f64.powi(4) - 0.03f64.powi(4));
        assert!(
            (g.inertia() - (closed + 2e-3)).abs() < 1e-12 * closed,
            "{}",
            g.inertia()
        );
        let disc = RotorGeometry {
            inner_radius: 0.0,
            extra_inertia: 0.0,
            ..g
        };
        let closed = 0.5 * 7850.0 * std::f64::consts::PI * 0.01 * 0.06f64.powi(4);
        assert!((disc.inertia() - closed).abs() < 1e-12 * closed);
    }
}
