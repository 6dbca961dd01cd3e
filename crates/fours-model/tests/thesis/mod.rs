//! Tests against figures of the thesis (TU Ilmenau, 2018) and independent computations.

mod closed_loop;
mod energy;
mod harvest_limit;
mod new_law;
mod open_loop;
mod psss;
mod reduced_rig;
mod reference;
mod shock;
mod table;

use fours_model::{
    simulate, Decision, Disturbance, ExactEngine, Plant, Sample, State, SwitchingLaw,
};

/// Runs `samples` sampling periods with the exact engine and hands every sample to `f`.
#[allow(clippy::too_many_arguments)]
pub fn run(
    plant: Plant,
    disturbance: Disturbance,
    ts: f64,
    initial: State,
    track_energy: bool,
    law: &mut dyn SwitchingLaw,
    samples: u64,
    mut f: impl FnMut(&Sample, &Decision),
) {
    let mut e =
        ExactEngine::new(plant, disturbance, ts, initial, track_energy).expect("valid parameters");
    simulate(&mut e, law, samples, |s, d| {
        f(s, d);
        true
    })
    .expect("run stays finite");
}

/// Sampling period T_s = 2π / (η_s ω0) (Eq. 2.51).
pub fn ts_of(eta_s: f64, omega0: f64) -> f64 {
    fours_model::Sampler::from_eta_s(eta_s, omega0)
        .expect("valid eta_s")
        .ts
}
