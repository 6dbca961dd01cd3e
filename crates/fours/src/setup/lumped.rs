//! The lumped 4S of a scene: the plant of chapters 2 and 4, its forcing and initial state.

use super::{base_of, table_of, Shock};
use crate::input::{DisturbanceKind, InputTables, PlantKind, Scene};
use crate::registry::{EngineContext, EnginePlugin, KeyError, Keys};
use fours_model::{
    BaseMotion, Disturbance, Engine, Harmonic, ModelError, Plant, Sampler, State, Step,
};

/// The model objects of a lumped scene (and of a rig scene, whose rig is built from them).
#[derive(Clone, Debug)]
pub struct Lumped {
    pub plant: Plant,
    pub sampler: Sampler,
    pub disturbance: Disturbance,
    pub initial: State,
    /// Whole sampling periods to run.
    pub samples: u64,
    /// Base excitation, if any.
    pub base: Option<BaseMotion>,
    pub shock: Option<Shock>,
}

impl Lumped {
    pub fn from_scene(scene: &Scene, tables: &InputTables) -> Result<Self, ModelError> {
        let p = &scene.plant;
        let plant = Plant {
            m1: scene.m1(),
            m2: scene.m2(),
            k1: scene.k1(),
            k2: p.k2.unwrap_or(scene.k1()),
            d1: 0.0,
            d2: 0.0,
            coulomb1: p.coulombs()[0],
            coulomb2: p.coulombs()[1],
        }
        .with_damping_ratios(p.damping_ratios()[0], p.damping_ratios()[1]);
        plant.validate()?;
        let omega0 = plant.omega0();
        let sampler = scene.sampler(omega0)?;
        let harmonics = scene
            .harmonics()
            .iter()
            .map(|h| Harmonic {
                amplitude: h.amplitude,
                omega: h.omega.unwrap_or_else(|| h.eta_d.unwrap_or(0.0) * omega0),
                phase: h.phase,
            })
            .collect();
        let d = &scene.disturbance;
        let step = (d.kind == DisturbanceKind::Step).then(|| Step {
            amplitude: d.amplitude.unwrap_or(0.0),
            t_on: d.t_on.unwrap_or(0.0),
        });
        // A current drives the rig's motor: M_d = K_t i (Eq. 4.24).
        let per_amp = if scene.plant.kind == PlantKind::Rig {
            super::rig::motor_constant(scene)
        } else {
            f64::NAN
        };
        let table = tables
            .disturbance
            .as_ref()
            .filter(|_| d.kind == DisturbanceKind::Table)
            .map(|column| table_of(d.table_keys(), column, per_amp));
        let initial = State {
            x1: scene.initial.x1,
            v1: scene.initial.v1,
            x2: scene.x2_initial(),
        };
        let (base, shock) = base_of(scene, tables, omega0);
        Ok(Lumped {
            plant,
            sampler,
            disturbance: Disturbance {
                step,
                harmonics,
                table,
            },
            initial,
            samples: sampler.periods_in(scene.t_end()),
            base,
            shock,
        })
    }

    /// The plugin engine of a lumped scene's `[engine]`; an error names the key
    /// `plant.NAME` or `engine.NAME`.
    pub fn plugin_engine(
        &self,
        plugin: &dyn EnginePlugin,
        keys: &Keys,
    ) -> Result<Box<dyn Engine>, KeyError> {
        let ctx = EngineContext {
            plant: &self.plant,
            disturbance: &self.disturbance,
            base: self.base.as_ref(),
            ts: self.sampler.ts,
            initial: self.initial,
        };
        plugin.build(keys, &ctx).map_err(|e| {
            let key = if e.key.starts_with("plant.") {
                e.key
            } else {
                format!("engine.{}", e.key)
            };
            KeyError {
                key,
                message: e.message,
            }
        })
    }
}
