//! The Parallel Stiffness Switch System of a scene (Fig. 2.2, Sec. 6.3.1).

use super::{base_of, Shock};
use crate::input::{InputTables, Scene};
use fours_model::{BaseMotion, ModelError, Psss, PsssState, Sampler};

/// The model objects a `plant.kind = "psss"` scene describes.
#[derive(Clone, Debug)]
pub struct PsssModel {
    pub psss: Psss,
    pub sampler: Sampler,
    /// (x1, ẋ1, y) at t = 0, y from `initial.x2`.
    pub initial: PsssState,
    /// Whole sampling periods to run.
    pub samples: u64,
    /// The base motion (at rest without a `[base]`).
    pub base: BaseMotion,
    pub shock: Option<Shock>,
}

impl PsssModel {
    pub fn from_scene(scene: &Scene, tables: &InputTables) -> Result<Self, ModelError> {
        let p = &scene.plant;
        let psss = Psss {
            m1: scene.m1(),
            k: scene.k1(),
            kappa: p.kappa.unwrap_or(f64::NAN),
            delta_d: p.delta_d.unwrap_or(f64::NAN),
        };
        psss.validate()?;
        let sampler = scene.sampler(psss.omega0())?;
        let (base, shock) = base_of(scene, tables, psss.omega0());
        Ok(PsssModel {
            psss,
            sampler,
            initial: PsssState {
                x1: scene.initial.x1,
                v1: scene.initial.v1,
                y: scene.initial.x2,
            },
            samples: sampler.periods_in(scene.t_end()),
            base: base.unwrap_or(BaseMotion {
                offset: 0.0,
                harmonics: vec![],
                t_off: f64::INFINITY,
                table: None,
            }),
            shock,
        })
    }
}
