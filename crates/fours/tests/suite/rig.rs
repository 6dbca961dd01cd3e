//! The physics step of the shipped rig scenes.

use fours::{load, PlantSetup, Plugins};
use fours_rig::convergence::against_finer;
use std::path::Path;

/// The Fig. 4.20 scene runs at T_s/20 (≈ 2.8 ms), its clutches' steps split in two while they
/// are in transit (`EmClutchConfig::transit_splits`). Its measures (20 s window means of u1
/// and u2, end spring energy, θ1 RMS and peak: `fours_rig::convergence`) are within 1 % of the
/// same scene at a 4× finer step, the coarse run replaying the fine run's decisions, as the
/// rig crate's convergence test asks of T_s/56. Measured: worst 0.40 % (θ1 RMS), the window
/// means ≤ 0.12 %; without the splits T_s/20 is not converged (BENCHMARKS.md).
#[test]
fn the_fig_4_20_scenes_step_is_converged_to_one_percent() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/rig/fig-4.20-harmonic.toml");
    let setup = load(&path, &[], &Plugins::builtin()).expect("the shipped scene loads");
    let PlantSetup::Rig(coarse) = &setup.plant else {
        panic!("a rig scene");
    };
    assert_eq!(coarse.steps_per_sample, 20);
    let c = against_finer((**coarse).clone(), setup.switching_law(), 4, 20.0).expect("runs");
    eprintln!("T_s/20 against T_s/80, relative differences: {c}");
    // The scene's 2126 samples end at 119.98 s: five whole windows.
    assert_eq!(c.reference.u1_means.len(), 5, "{:?}", c.reference);
    assert!(c.worst().1 < 0.01, "{:?}", c.worst());
}
