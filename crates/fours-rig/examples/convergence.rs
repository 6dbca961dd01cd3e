//! Step-size convergence of the rig: the ideal limit against ExactEngine (Table 5.1) and the
//! Fig. 4.20 scene against a fine reference, plus the wall-clock speed per scene.
//! `cargo run --release -p fours-rig --example convergence`

use std::time::Instant;

use fours_model::{
    simulate, Disturbance, ExactEngine, SwitchingLaw, SwitchingSurface, VelocityZeroCrossing,
};
use fours_rig::{run_rig, RigConfig};

fn ideal_error(m: u32, law: &dyn Fn() -> Box<dyn SwitchingLaw>) -> [f64; 3] {
    let mut cfg = RigConfig::ideal_table_5_1();
    cfg.steps_per_sample = m;
    let mut engine = ExactEngine::new(
        cfg.lumped_plant(),
        Disturbance::none(),
        cfg.ts,
        cfg.initial,
        false,
    )
    .unwrap();
    let n = (cfg.duration / cfg.ts).floor() as u64;
    let mut exact = vec![];
    simulate(&mut engine, &mut *law(), n, |s, _| {
        exact.push([s.state.x1, s.u1, s.u2]);
        true
    })
    .unwrap();
    let mut rig = vec![];
    run_rig(cfg, law(), |s| rig.push([s.theta1, s.u1, s.u2]), |_| {}).unwrap();
    let mut w = [0.0f64; 3];
    for i in 0..3 {
        let peak = exact.iter().map(|e| e[i].abs()).fold(0.0, f64::max);
        for (e, r) in exact.iter().zip(&rig) {
            w[i] = w[i].max((e[i] - r[i]).abs() / peak);
        }
    }
    w
}

fn fig_4_20(m: u32) -> (Vec<[f64; 3]>, f64) {
    let mut cfg = RigConfig::table_4_2();
    cfg.steps_per_sample = m;
    cfg.duration = 120.0;
    let omega0 = (0.15f64 / 0.121).sqrt();
    cfg.disturbance = Disturbance::harmonic(0.05, 3.0 * omega0);
    let mut out = vec![];
    let t0 = Instant::now();
    run_rig(
        cfg,
        Box::new(VelocityZeroCrossing),
        |s| out.push([s.theta1, s.u1, s.u2]),
        |_| {},
    )
    .unwrap();
    (out, t0.elapsed().as_secs_f64())
}

fn main() {
    println!("ideal limit vs ExactEngine, 20 s, max |error| / peak [theta1, u1, u2] in %");
    for m in [14u32, 28, 56, 112, 224] {
        let v = ideal_error(m, &|| Box::new(VelocityZeroCrossing));
        let om = (0.15f64 / 0.121).sqrt();
        let s = ideal_error(m, &|| Box::new(SwitchingSurface { lambda: om }));
        println!(
            "  steps/sample {m:4} (dt {:.3} ms): velocity law {:.3} {:.3} {:.3}   surface law {:.3} {:.3} {:.3}",
            56.43 / m as f64, 100.0 * v[0], 100.0 * v[1], 100.0 * v[2], 100.0 * s[0], 100.0 * s[1], 100.0 * s[2]
        );
    }
    println!("Fig. 4.20 scene (M_d = 0.05 N·m, eta_d = 3, eta_s = 100, 120 s, EM clutches, motor loop, encoders)");
    let (reference, _) = fig_4_20(448);
    let peak: Vec<f64> = (0..3)
        .map(|i| reference.iter().map(|r| r[i].abs()).fold(0.0, f64::max))
        .collect();
    for m in [7u32, 14, 28, 56, 112, 224] {
        let (run, wall) = fig_4_20(m);
        let mut w = [0.0f64; 3];
        for (a, b) in run.iter().zip(&reference) {
            for i in 0..3 {
                w[i] = w[i].max((a[i] - b[i]).abs() / peak[i]);
            }
        }
        println!(
            "  steps/sample {m:4} (dt {:.3} ms): error vs 448 steps/sample [theta1 u1 u2] {:.3} {:.3} {:.3} %, wall {:.3} s = {:.0}x real time",
            56.45 / m as f64, 100.0 * w[0], 100.0 * w[1], 100.0 * w[2], wall, 120.0 / wall
        );
    }
}
