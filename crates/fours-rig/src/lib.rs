//! Multibody model of the rotary 4S test rig (thesis ch. 4, Fig. 4.1, 4.9): rapier3d-f64
//! bodies and joints in a headless bevy schedule, with the switching laws, sampler and
//! disturbances of `fours-model`.
//!
//! Entry point: [`run_rig`] with a [`RigConfig`] (presets [`RigConfig::thesis_rig`] and
//! [`RigConfig::ideal_table_5_1`]) and any `fours_model::SwitchingLaw`; or [`build_app`] to
//! add element plugins of one's own to the standard rig ([`RigPlugins`]) first.
//!
//! ```no_run
//! use fours_model::{Disturbance, VelocityZeroCrossing};
//! let mut rig = fours_rig::RigConfig::thesis_rig();
//! rig.disturbance = Disturbance::harmonic(0.1, 5.0 * (0.15f64 / 0.121).sqrt());
//! rig.duration = 20.0;
//! let mut stored = 0.0;
//! let books = fours_rig::run_rig(rig, Box::new(VelocityZeroCrossing), |s| {
//!     stored = s.spring_energies[0] + s.spring_energies[1];
//! }, |_event| {})?;
//! println!("stored {stored} J of the motor's {} J", books.motor_work);
//! # Ok::<(), fours_rig::RigError>(())
//! ```

mod app;
mod config;
pub mod convergence;
mod elements;
mod physics;

pub use app::{
    build_app, run_app_while, run_rig, run_rig_while, BearingPlugin, BodyTorques, Clock,
    ClockPlugin, ClutchPlugin, ControlPlugin, MotorPlugin, Physics, PhysicsPlugin, RecordPlugin,
    RigBooks, RigError, RigEvent, RigPlugins, RigSample, RigStep, SensePlugin, SpringPlugin, Stage,
};
pub use config::{
    ts_eta, BearingConfig, ClutchModel, EncoderConfig, HousingContact, MotorModel, RigConfig,
    RingGeometry, SpiralSpringConfig, AUTO_MIN_STEPS, AUTO_STEP_PHASE,
};
pub use elements::clutch::{
    CapacityParts, ClutchPair, EmClutchConfig, TriangleSpring, MAX_TRANSIT_SPLITS,
};
pub use elements::motor::DcMotorConfig;
pub use physics::{body_meshes, rotor_inertia, BodyLoads, Dof, RigWorld, RingBody};
