//! The plugin registry: the laws, engines, rig elements and recordings a binary offers, and
//! the keys of a plugin's own scene table. The bottom of the crate: it imports nothing of it.

mod elements;
mod engines;
mod keys;
mod laws;
mod metrics;

pub use elements::ElementPlugin;
pub use engines::{EngineContext, EnginePlugin};
pub use keys::number_text;
pub use keys::{check, Key, KeyError, KeyKind, Keys};
pub use laws::{LawContext, LawPlugin, Laws};
pub use metrics::{describe, metric_named, metric_names, METRICS};

use std::sync::Arc;

/// What a binary offers: the laws its scenes may name, the engines and rig elements they may
/// switch on, and the recordings its runs write. A plugin crate's binary is
/// `cli::main(Plugins::builtin().with_law(...).with_engine(...).with_element(...).with_recorder(...))`.
#[derive(Clone)]
pub struct Plugins {
    pub laws: Laws,
    /// Engines besides the exact one, none built in.
    pub engines: Vec<Arc<dyn EnginePlugin>>,
    /// Elements beyond the rig's own, none built in.
    pub elements: Vec<Arc<dyn ElementPlugin>>,
    pub recorders: Vec<Arc<dyn fours_record::RecorderPlugin>>,
}

impl Plugins {
    /// The thesis's laws and the `.rrd` and `.mcap` recordings.
    pub fn builtin() -> Self {
        Plugins {
            laws: Laws::builtin(),
            engines: vec![],
            elements: vec![],
            recorders: fours_record::builtin(),
        }
    }

    /// Adds an engine, named by a lumped scene's `[engine] kind`.
    ///
    /// # Panics
    /// If its name is already taken.
    pub fn with_engine(mut self, engine: impl EnginePlugin + 'static) -> Self {
        let name = engine.name();
        register(
            &mut self.engines,
            Arc::new(engine),
            name,
            |e| e.name(),
            "an engine",
        );
        self
    }

    pub fn engine(&self, name: &str) -> Option<&Arc<dyn EnginePlugin>> {
        self.engines.iter().find(|e| e.name() == name)
    }

    /// Adds a rig element, switched on by a scene's `[elements.NAME]` table.
    ///
    /// # Panics
    /// If its name is already taken.
    pub fn with_element(mut self, element: impl ElementPlugin + 'static) -> Self {
        let name = element.name();
        register(
            &mut self.elements,
            Arc::new(element),
            name,
            |e| e.name(),
            "an element",
        );
        self
    }

    pub fn element(&self, name: &str) -> Option<&Arc<dyn ElementPlugin>> {
        self.elements.iter().find(|e| e.name() == name)
    }

    /// Adds a law (see [`Laws::with`]).
    pub fn with_law(mut self, law: impl laws::LawPlugin + 'static) -> Self {
        self.laws = self.laws.with(law);
        self
    }

    /// Adds a recording, written beside the others into the recordings folder.
    ///
    /// # Panics
    /// If its name is already taken.
    pub fn with_recorder(mut self, recorder: impl fours_record::RecorderPlugin + 'static) -> Self {
        let name = recorder.name();
        register(
            &mut self.recorders,
            Arc::new(recorder),
            name,
            |r| r.name(),
            "a recorder",
        );
        self
    }
}

/// Adds a plugin to its list unless one of that name is there: a name in a scene (or a
/// recording's file) must mean one plugin.
pub(super) fn register<T: ?Sized>(
    list: &mut Vec<Arc<T>>,
    plugin: Arc<T>,
    name: &str,
    name_of: impl Fn(&T) -> &str,
    what: &str,
) {
    assert!(
        list.iter().all(|p| name_of(p) != name),
        "{what} named `{name}` is already registered"
    );
    list.push(plugin);
}
