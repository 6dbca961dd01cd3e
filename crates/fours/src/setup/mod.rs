//! Setup: a validated scene resolved into the model objects its run needs. The only place
//! where scene values become a plant, a sampler, a disturbance, a base motion and a law.

mod lumped;
mod psss;
mod rig;
#[cfg(test)]
mod tests;

pub use lumped::Lumped;
pub use psss::PsssModel;

use crate::input::{self, line_of_key, LoadedScene, PlantKind, SceneError};
use crate::registry::Plugins;
use fours_model::analysis::shock::RESIDUAL_PERIOD;
use fours_model::thesis::natural_period;
use fours_model::{BaseMotion, Interpolation, ModelError, Sampler, SwitchingLaw, Table};
use fours_rig::RigConfig;
use std::path::Path;

/// A scene ready to run: what it was read from, and the model objects of its plant.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The scene as read, every `--set` applied.
    pub input: LoadedScene,
    /// ω0 of subsystem 1 [rad/s] (Eq. 2.9), the scene's time scale.
    pub omega0: f64,
    pub sampler: Sampler,
    /// Whole sampling periods to run.
    pub samples: u64,
    /// The shock of a versine base, for its criteria (Eq. 6.9, 6.10).
    pub shock: Option<Shock>,
    pub plant: PlantSetup,
}

/// The plant a scene runs, each on its own engine.
#[derive(Clone, Debug)]
pub enum PlantSetup {
    /// The lumped 4S on the exact engine (or a plugin's engine).
    Lumped(Lumped),
    /// The Parallel Stiffness Switch System on its exact engine.
    Psss(PsssModel),
    /// The multibody rig.
    Rig(Box<RigConfig>),
}

/// A versine base's shock: amplitude x̂0 [m | rad], duration τ [s] and the n of Eq. 6.10.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Shock {
    pub x_hat0: f64,
    pub tau: f64,
    pub residual_period: u32,
}

/// Reads, overrides and validates a scene ([`input::load`]) and sets it up.
pub fn load(path: &Path, overrides: &[String], plugins: &Plugins) -> Result<Setup, SceneError> {
    parse(path, &input::read(path)?, overrides, plugins)
}

/// [`load`] of a scene's text already read (a sweep reads each file once).
pub fn parse(
    path: &Path,
    raw: &str,
    overrides: &[String],
    plugins: &Plugins,
) -> Result<Setup, SceneError> {
    Setup::new(input::parse(path, raw, overrides, plugins)?)
}

impl Setup {
    /// Resolves a validated scene; an error names the file and, where one is at fault, the key.
    pub fn new(input: LoadedScene) -> Result<Self, SceneError> {
        let error = |line, key, message| SceneError {
            file: input.path.clone(),
            line,
            key,
            message,
        };
        let model = |e: ModelError| error(None, None, e.to_string());
        let setup = match input.scene.plant.kind {
            PlantKind::Psss => {
                let m = PsssModel::from_scene(&input.scene, &input.tables).map_err(model)?;
                Setup {
                    omega0: m.psss.omega0(),
                    sampler: m.sampler,
                    samples: m.samples,
                    shock: m.shock,
                    plant: PlantSetup::Psss(m),
                    input,
                }
            }
            kind => {
                let m = Lumped::from_scene(&input.scene, &input.tables).map_err(model)?;
                let (omega0, sampler, samples, shock) =
                    (m.plant.omega0(), m.sampler, m.samples, m.shock);
                let plant = if kind == PlantKind::Rig {
                    PlantSetup::Rig(Box::new(rig::config(&input.scene, &m)))
                } else {
                    // A plugin engine checks the plant against what it models when built.
                    if let Some((plugin, keys)) = &input.engine {
                        m.plugin_engine(plugin.as_ref(), keys).map_err(|e| {
                            error(line_of_key(&input.text, &e.key), Some(e.key), e.message)
                        })?;
                    }
                    PlantSetup::Lumped(m)
                };
                Setup {
                    omega0,
                    sampler,
                    samples,
                    shock,
                    plant,
                    input,
                }
            }
        };
        Ok(setup)
    }

    /// The scene's switching law, built fresh (a law keeps state: the PID's integral).
    pub fn switching_law(&self) -> Box<dyn SwitchingLaw> {
        let s = &self.input.scene;
        self.input
            .law
            .build(&s.law.keys(), &s.law_context())
            .expect("validated when the scene was loaded")
    }

    /// The scene's name: its file stem.
    pub fn name(&self) -> String {
        self.input.name()
    }

    /// The natural period T0 = 2π/ω0 [s].
    pub fn t0(&self) -> f64 {
        natural_period(self.omega0)
    }
}

/// The base motion of the scene's `[base]` and, for a versine, its shock.
fn base_of(
    scene: &input::Scene,
    tables: &input::InputTables,
    omega0: f64,
) -> (Option<BaseMotion>, Option<Shock>) {
    let Some(b) = &scene.base else {
        return (None, None);
    };
    let amplitude = b.amplitude.unwrap_or(f64::NAN);
    match b.kind {
        input::BaseKind::Harmonic => {
            let omega = b.omega.unwrap_or_else(|| b.eta_d.unwrap_or(0.0) * omega0);
            (Some(BaseMotion::harmonic(amplitude, omega)), None)
        }
        input::BaseKind::Table => {
            let column = tables.base.as_ref().expect("read with the scene");
            let table = table_of(b.table_keys(), column, 1.0);
            (Some(BaseMotion::table(table)), None)
        }
        input::BaseKind::Versine => {
            let tau = b.tau.unwrap_or_else(|| {
                fours_model::thesis::shock_duration(natural_period(omega0), b.eta_d.unwrap_or(1.0))
            });
            let shock = Shock {
                x_hat0: amplitude,
                tau,
                residual_period: b.residual_period.unwrap_or(RESIDUAL_PERIOD),
            };
            (Some(BaseMotion::versine(amplitude, tau)), Some(shock))
        }
    }
}

/// The model's table of `kind = "table"` keys and the column they name:
/// y = scale · v · per_amp + offset, `per_amp` turning a current column into torque (the rig
/// motor's K_t, Eq. 4.24) and 1 otherwise.
fn table_of(keys: input::TableKeys, column: &input::InputColumn, per_amp: f64) -> Table {
    let factor = keys.scale.unwrap_or(1.0)
        * if column.dimension == input::Dimension::Current {
            per_amp
        } else {
            1.0
        };
    let offset = keys.offset.unwrap_or(0.0);
    Table {
        t: column.t.clone(),
        y: column.values.iter().map(|v| factor * v + offset).collect(),
        interpolation: match keys.interpolation.unwrap_or_default() {
            input::TableInterpolation::Linear => Interpolation::Linear,
            input::TableInterpolation::Hold => Interpolation::Hold,
        },
    }
}
