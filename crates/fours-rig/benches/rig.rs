//! Speed of the Fig. 4.20 scene (M̂_d = 0.05 N·m, η_d = 3, η_s = 100, 120 s) with the full
//! rig (electromagnetic clutches, motor current loop, encoders): real-time factor per step size.
//! `cargo bench -p fours-rig` (release profile).

use std::time::Instant;

use fours_model::{Disturbance, VelocityZeroCrossing};
use fours_rig::{run_rig, RigConfig};

fn main() {
    let omega0 = (0.15f64 / 0.121).sqrt();
    for m in [14u32, 28, 56] {
        let mut cfg = RigConfig::table_4_2();
        cfg.duration = 120.0;
        cfg.steps_per_sample = m;
        cfg.disturbance = Disturbance::harmonic(0.05, 3.0 * omega0);
        let steps = (cfg.duration / cfg.dt()) as f64;
        let t0 = Instant::now();
        run_rig(cfg, Box::new(VelocityZeroCrossing), |_| {}, |_| {}).unwrap();
        let wall = t0.elapsed().as_secs_f64();
        println!(
            "fig_4_20 steps/sample {m}: {wall:.3} s wall, {:.2} us/step, {:.0}x real time",
            wall / steps * 1e6,
            120.0 / wall
        );
    }
}
