//! The physical elements, each one small component with its equations (Modelica Rotational
//! style: each element knows only its own flanges). The bevy plugins in [`crate::app`]
//! wire them to the rapier bodies.

pub mod clutch;
pub mod encoder;
pub mod motor;
pub mod spring;
