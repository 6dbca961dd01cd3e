//! The model of the Serial-Stiffness-Switch-System (4S): what every engine shares.
//!
//! Equation, table and figure numbers refer to the thesis (TU Ilmenau, 2018). Units are SI;
//! the rotational rig reads kg as kg·m², m as rad and N as N·m.
//!
//! Table 2.3's closed loop (m1 = 1 kg, k = 1 N/m, F = sin(10 t) N, η_s = 1000, the velocity
//! law) for 100 s on the exact engine:
//!
//! ```
//! use fours_model::{simulate, Disturbance, ExactEngine, Plant, Sampler, State};
//! use fours_model::VelocityZeroCrossing;
//! let plant = Plant::ideal(1.0, 1.0);
//! let sampler = Sampler::from_eta_s(1000.0, plant.omega0())?;
//! let forcing = Disturbance::harmonic(1.0, 10.0);
//! let mut engine = ExactEngine::new(plant, forcing, sampler.ts, State::default(), true)?;
//! let mut peak = 0.0f64;
//! simulate(&mut engine, &mut VelocityZeroCrossing, sampler.periods_in(100.0), |s, _| {
//!     peak = peak.max(s.state.x1.abs());
//!     true
//! })?;
//! assert!((peak - 0.12577).abs() < 1e-5, "max |x1| of Table 2.3's scene: {peak}");
//! # Ok::<(), fours_model::ModelError>(())
//! ```

pub mod analysis;
mod decimate;
mod disturbance;
mod engine;
mod law;
mod linear;
mod plant;
mod psss;
mod sampler;
pub mod thesis;

pub use decimate::MinMaxDecimator;
pub use disturbance::{BaseMotion, Disturbance, Harmonic, Interpolation, Step, Table};
pub use engine::{simulate, EnergyBooks, Engine, EverySample, ExactEngine, Observer, Sample};
pub use law::{
    Decision, DutyCycle, Fixed, LawDispatch, Observation, Pid, PsssClosedLoop, PsssOpenLoop,
    ScheduledSwitch, SwitchingLaw, SwitchingSurface, VelocityZeroCrossing,
};
pub use plant::{Oscillator, Plant, State, SubsystemFriction, SwitchState};
pub use psss::{Psss, PsssEngine, PsssState};
pub use sampler::Sampler;

/// What can go wrong in the model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A parameter outside its physical range.
    #[error("{field} = {value}: must be {allowed}")]
    Range {
        field: &'static str,
        value: f64,
        allowed: &'static str,
    },
    /// The state stopped being finite.
    #[error("the state diverged at t = {t} s: x1 = {x1}, v1 = {v1}, x2 = {x2}")]
    Diverged { t: f64, x1: f64, v1: f64, x2: f64 },
    /// A signal or energy of a sample stopped being finite (the state may still be: 1e308²).
    #[error("the run diverged at t = {t} s: its {what} is not finite (x1 = {x1:e}, v1 = {v1:e}, x2 = {x2:e})")]
    NotFinite {
        t: f64,
        what: &'static str,
        x1: f64,
        v1: f64,
        x2: f64,
    },
    /// An engine asked for something it cannot do.
    #[error("this engine cannot {0}")]
    Unsupported(&'static str),
}
