//! A rig element plugin: quadratic air drag, M = −c θ̇ |θ̇| on the plate and on the shaft.
//!
//! The thesis models the rig's damping as viscous (D1, D2 of Table 4.2, "such as air
//! damping", Sec. 4.4.1). Drag that grows with the square of the speed is the other common
//! model; with it a designer can ask how much of Table 4.2's damping a slow identification
//! sweep would see. Written against the public API only: a bevy plugin whose system adds its
//! torques to [`fours_rig::BodyTorques`] in [`fours_rig::Stage::Actuate`] (the energy books
//! take their work), and a [`fours::ElementPlugin`] for its scene table
//! `[elements.air_drag]`.

use bevy::app::{App, Plugin};
use bevy::ecs::prelude::*;
use fours::ElementPlugin;
use fours::{Key, KeyKind, Keys};
use fours_rig::{BodyTorques, Physics, RigStep, Stage};

/// Drag coefficients c [N·m·s²/rad²] of the plate and the shaft.
#[derive(Resource, Copy, Clone, Debug, PartialEq)]
pub struct AirDrag {
    pub plate: f64,
    pub shaft: f64,
}

impl AirDrag {
    /// The drag torque −c ω|ω| [N·m] at speed ω [rad/s].
    pub fn torque(c: f64, omega: f64) -> f64 {
        -c * omega * omega.abs()
    }
}

impl Plugin for AirDrag {
    fn build(&self, app: &mut App) {
        app.insert_resource(*self)
            .add_systems(RigStep, drag.in_set(Stage::Actuate));
    }
}

fn drag(c: Res<AirDrag>, phys: Res<Physics>, mut torques: ResMut<BodyTorques>) {
    let (_, w1, _, w2) = phys.0.angles();
    torques.plate += AirDrag::torque(c.plate, w1);
    torques.shaft += AirDrag::torque(c.shaft, w2);
}

/// `[elements.air_drag]`, keys `plate` and `shaft`.
pub struct AirDragPlugin;

const COEFFICIENT: KeyKind = KeyKind::Number {
    ok: |c| c >= 0.0,
    allowed: "a finite number >= 0",
};

impl ElementPlugin for AirDragPlugin {
    fn name(&self) -> &'static str {
        "air_drag"
    }
    fn summary(&self) -> &'static str {
        "quadratic air drag M = -c w|w| on the plate and the shaft (plugins/air-drag)"
    }
    fn keys(&self) -> &'static [Key] {
        const KEYS: &[Key] = &[
            Key {
                name: "plate",
                doc: "c of the plate [N·m·s²/rad²], >= 0 (default 0)",
                required: false,
                kind: COEFFICIENT,
            },
            Key {
                name: "shaft",
                doc: "c of the shaft [N·m·s²/rad²], >= 0 (default 0)",
                required: false,
                kind: COEFFICIENT,
            },
        ];
        KEYS
    }
    fn build(&self, keys: &Keys, app: &mut App) {
        app.add_plugins(AirDrag {
            plate: keys.number("plate").unwrap_or(0.0),
            shaft: keys.number("shaft").unwrap_or(0.0),
        });
    }
}

#[cfg(test)]
mod tests;
