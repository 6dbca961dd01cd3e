//! Multibody model of the rotary 4S test rig (thesis ch. 4, Fig. 4.1, 4.9): rapier3d-f64
//! bodies and joints in a headless bevy schedule, with the switching laws, sampler and
//! disturbances of `fours-model`.
//!
//! Entry point: [`run_rig`] with a [`RigConfig`] (presets [`RigConfig::thesis_rig`] and
//! [`RigConfig::ideal_table_5_1`]) and any `fours_model::SwitchingLaw`.

pub mod app;
pub mod config;
pub mod convergence;
pub mod elements;
pub mod physics;

pub use app::{
    build_app, run_app_while, run_rig, run_rig_while, BodyTorques, RigBooks, RigError, RigEvent,
    RigPlugins, RigSample, Stage,
};
pub use config::{
    ts_eta, BearingConfig, ClutchModel, EncoderConfig, HousingContact, MotorModel, RigConfig,
    RingGeometry, SpiralSpringConfig,
};
pub use elements::clutch::{ClutchPair, EmClutchConfig, TriangleSpring};
pub use elements::motor::DcMotorConfig;
pub use physics::{body_meshes, rotor_inertia, BodyLoads, Dof, RigWorld, RingBody};
