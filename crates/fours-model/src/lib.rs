//! The model of the Serial-Stiffness-Switch-System (4S): what every engine shares.
//!
//! Equation, table and figure numbers refer to the thesis (TU Ilmenau, 2018). Units are SI;
//! the rotational rig reads kg as kg·m², m as rad and N as N·m.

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
pub use disturbance::{BaseMotion, Disturbance, Harmonic, Step};
pub use engine::{simulate, EnergyBooks, Engine, ExactEngine, Sample};
pub use law::{
    Decision, DutyCycle, Fixed, Observation, Pid, SwitchingLaw, SwitchingSurface,
    VelocityZeroCrossing,
};
pub use plant::{Oscillator, Plant, State, SubsystemFriction, SwitchState};
pub use psss::{Psss, PsssBooks, PsssEngine, PsssLaw, PsssSample, PsssState};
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
}
