//! The design map's points against a 4× finer step: for each J1/J2, air gap and steps per
//! sample, the Fig. 4.20 scene on the rig (the map's `plant.m2=0`) through
//! `fours_rig::convergence::against_finer` (20 s window means of u1 and u2, end spring energy,
//! θ1 RMS and peak; the coarse run replays the fine run's decisions), and the worst measure.
//! The automatic step's phase (`fours_rig::AUTO_STEP_PHASE`) rests on this table.
//!
//! `cargo run --release -p fours --example design_map_convergence -- RATIOS GAPS STEPS`, each a
//! comma-separated list, a step `auto` for the rule's own, e.g. `-- 2,11.96,50 0.2e-3,1.5e-3
//! 20,28,auto`.

use fours::{load, PlantSetup, Plugins};
use fours_rig::convergence::against_finer;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let list = |i: usize| -> Vec<String> {
        args.get(i)
            .expect("RATIOS GAPS STEPS")
            .split(',')
            .map(str::to_string)
            .collect()
    };
    let scene = Path::new("scenes/rig/fig-4.20-harmonic.toml");
    for ratio in list(0) {
        for gap in list(1) {
            for steps in list(2) {
                let set = [
                    "plant.m2=0".to_string(),
                    format!("rig.inertia_ratio={ratio}"),
                    format!("rig.air_gap={gap}"),
                    format!("rig.steps_per_sample={steps}"),
                ];
                let setup = load(scene, &set, &Plugins::builtin()).expect("the scene");
                let PlantSetup::Rig(c) = &setup.plant else {
                    panic!("a rig scene")
                };
                let n = c.steps_per_sample;
                let cmp =
                    against_finer((**c).clone(), setup.switching_law(), 4, 20.0).expect("runs");
                let (measure, worst) = cmp.worst();
                println!(
                    "J1/J2 {ratio} gap {gap} m, T_s/{n}: worst {measure} {:.2} %",
                    100.0 * worst
                );
            }
        }
    }
}
