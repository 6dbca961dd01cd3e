//! Rig element plugins: what a rig scene's `[elements.NAME]` tables switch on.
//!
//! An element is a bevy plugin added to the rig's headless app beside the built-in ones
//! (springs, bearings, clutches, motor, encoders). Its systems run in
//! [`fours_rig::Stage::Actuate`], read the rig's state ([`fours_rig::Physics`]) and add
//! their torques to [`fours_rig::BodyTorques`], whose work the energy books take
//! ([`fours_rig::RigBooks::elements`]). plugins/air-drag is one.

use super::keys::{Key, Keys};
use bevy::app::App;

/// A rig element a scene can switch on with an `[elements.NAME]` table of its keys.
pub trait ElementPlugin: Send + Sync {
    /// The table's name under `[elements]`.
    fn name(&self) -> &'static str;
    /// One line: what the element models.
    fn summary(&self) -> &'static str;
    /// The keys it takes; any other key is an error.
    fn keys(&self) -> &'static [Key] {
        &[]
    }
    /// Adds the element to the rig's app, from keys already checked against
    /// [`ElementPlugin::keys`].
    fn build(&self, keys: &Keys, app: &mut App);
}

impl std::fmt::Debug for dyn ElementPlugin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ElementPlugin({})", self.name())
    }
}
