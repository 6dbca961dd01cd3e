//! Plant engine plugins: what a lumped scene's `[engine] kind` can name.
//!
//! Scenes with `[plant] kind = "ideal"` run on the exact engine unless an `[engine]` table
//! names another: a [`fours_model::Engine`] that a plugin builds from the same plant, forcing
//! and sampling period (plugins/hardening-springs is one). The runner, the laws, the metrics,
//! the CSV and the recordings are the same for every engine.

use super::keys::{Key, KeyError, Keys};
use fours_model::{BaseMotion, Disturbance, Engine, Plant, State};

/// What an engine is built from: the scene's lumped plant and the rest of its model.
#[derive(Copy, Clone, Debug)]
pub struct EngineContext<'a> {
    /// The `[plant]` keys as the thesis's parameters (masses, stiffnesses, damping, friction).
    pub plant: &'a Plant,
    pub disturbance: &'a Disturbance,
    /// The `[base]` motion, if any.
    pub base: Option<&'a BaseMotion>,
    /// The sampling period T_s [s].
    pub ts: f64,
    /// (x1, ẋ1, x2) at t = 0.
    pub initial: State,
}

/// An engine a scene can name with `[engine] kind`.
pub trait EnginePlugin: Send + Sync {
    fn name(&self) -> &'static str;
    /// One line: what the engine models.
    fn summary(&self) -> &'static str;
    /// The keys it takes besides `kind`; any other key is an error.
    fn keys(&self) -> &'static [Key] {
        &[]
    }
    /// Builds the engine from keys already checked against [`EnginePlugin::keys`]; an error
    /// names the key (a key of `[plant]` as `plant.NAME`). Loading a scene calls it once to
    /// check the scene (so `fours check` reports it), each run once more.
    fn build(&self, keys: &Keys, ctx: &EngineContext) -> Result<Box<dyn Engine>, KeyError>;
}

impl std::fmt::Debug for dyn EnginePlugin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "EnginePlugin({})", self.name())
    }
}
