//! Step-size convergence of the rig (issue 3), two studies:
//! 1. the ideal limit against ExactEngine (Table 5.1), pointwise: max |error| / peak;
//! 2. the Fig. 4.20 scene (`RigConfig::fig_4_20`) through the measures of
//!    `fours_rig::convergence` (20 s window means of u1 and u2, end spring energy, θ1 RMS and
//!    peak) against a fine reference, at each steps_per_sample, twice: closed loop (each run's
//!    law decides; decisions near ties flip between step sizes) and with the reference's
//!    decisions replayed (the physics step's own error). The coarsest step at which every
//!    measure is within 1 % there and at every finer step is the converged one.
//!
//! 3. with `--elements`: which element limits the step, the same-decisions worst measure at
//!    T_s/14 … T_s/56 against T_s/224 with the clutches, the motor, the encoders or the bearings'
//!    dry friction made ideal in turn.
//!
//! `cargo run --release -p fours-rig --example convergence [-- --iterations N --reference M
//! --splits K --elements]` (rapier solver iterations, default the scene's; reference steps per
//! sample, default 896; the clutches' transit splits of the compared runs, default 2).

use fours_model::{
    simulate, Disturbance, ExactEngine, SwitchingLaw, SwitchingSurface, VelocityZeroCrossing,
};
use fours_rig::convergence::{measure, measure_recorded, Replay, RunMeasures};
use fours_rig::{run_rig, ClutchModel, MotorModel, RigConfig};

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

fn arg(name: &str) -> Option<u32> {
    let a: Vec<String> = std::env::args().collect();
    a.iter()
        .position(|x| x == name)
        .and_then(|i| a.get(i + 1)?.parse().ok())
}

/// The clutches' transit splits, if electromagnetic.
fn set_splits(c: &mut RigConfig, k: usize) {
    if let ClutchModel::Electromagnetic(e) = &mut c.clutch {
        e.transit_splits = k;
    }
}

/// The same-decisions worst measure of Fig. 4.20 per element made ideal.
fn elements_table() {
    type Variant = (&'static str, fn(&mut RigConfig));
    let variants: [Variant; 5] = [
        ("every element on", |_| {}),
        ("ideal clutches", |c| {
            c.clutch = ClutchModel::Ideal { capacity: 1.85 };
            c.ring = None;
        }),
        ("ideal motor", |c| c.motor = MotorModel::Ideal),
        ("no encoders", |c| c.encoders = None),
        ("no bearing dry friction", |c| {
            for b in &mut c.bearings {
                b.coulomb = 0.0;
            }
        }),
    ];
    let ms = [14u32, 20, 28, 56];
    println!("\nWhich element limits the step: same decisions, worst measure against 224 steps/sample, in %");
    println!(
        "| | {} |",
        ms.map(|m| format!("{m} steps/sample")).join(" | ")
    );
    println!("|---|{}", "---|".repeat(ms.len()));
    for (name, f) in variants {
        let scene = |m: u32| {
            let mut c = RigConfig::fig_4_20();
            f(&mut c);
            c.steps_per_sample = m;
            c
        };
        let (reference, decisions) =
            measure_recorded(scene(224), Box::new(VelocityZeroCrossing), 20.0).unwrap();
        let cells = ms.map(|m| {
            let r = measure(scene(m), Box::new(Replay(decisions.clone())), 20.0).unwrap();
            let worst = r
                .relative_differences(&reference)
                .iter()
                .map(|x| x.1)
                .fold(0.0, f64::max);
            format!("{:.2}", 100.0 * worst)
        });
        println!("| {name} | {} |", cells.join(" | "));
    }
}

fn main() {
    if std::env::args().any(|a| a == "--elements") {
        elements_table();
        return;
    }
    let iterations = arg("--iterations").map(|n| n as usize);
    let splits = arg("--splits").map(|n| n as usize);
    let reference_m = arg("--reference").unwrap_or(896);
    let om = (0.15f64 / 0.121).sqrt();
    println!("ideal limit vs ExactEngine, 20 s, max |error| / peak [theta1, u1, u2] in %");
    for m in [14u32, 28, 56, 112, 224] {
        let v = ideal_error(m, &|| Box::new(VelocityZeroCrossing));
        let s = ideal_error(m, &|| Box::new(SwitchingSurface { lambda: om }));
        println!(
            "  steps/sample {m:4}: velocity law {:.3} {:.3} {:.3}   surface law {:.3} {:.3} {:.3}",
            100.0 * v[0],
            100.0 * v[1],
            100.0 * v[2],
            100.0 * s[0],
            100.0 * s[1],
            100.0 * s[2]
        );
    }
    // The reference keeps the scene's solver iterations; `--iterations` sets the compared runs'.
    let reference_scene = {
        let mut c = RigConfig::fig_4_20();
        c.steps_per_sample = reference_m;
        c
    };
    let scene = |m: u32| {
        let mut c = RigConfig::fig_4_20();
        c.steps_per_sample = m;
        if let Some(n) = iterations {
            c.solver_iterations = n;
        }
        if let Some(k) = splits {
            set_splits(&mut c, k);
        }
        c
    };
    println!(
        "\nFig. 4.20 scene, 120 s, {} solver iterations: measures against {reference_m} steps/sample, {} iterations",
        scene(1).solver_iterations,
        reference_scene.solver_iterations
    );
    let (reference, decisions) =
        measure_recorded(reference_scene, Box::new(VelocityZeroCrossing), 20.0).unwrap();
    for (name, v) in reference.named() {
        println!("  reference {name:18} {v:+.6}");
    }
    for replay in [false, true] {
        println!(
            "\n{}",
            if replay {
                "Same decisions: each run replays the reference's switching sequence"
            } else {
                "Closed loop: each run's velocity law decides for itself"
            }
        );
        table(
            &reference,
            |m| {
                let law: Box<dyn SwitchingLaw> = if replay {
                    Box::new(Replay(decisions.clone()))
                } else {
                    Box::new(VelocityZeroCrossing)
                };
                let cfg = scene(m);
                (cfg.dt(), measure(cfg, law, 20.0).unwrap())
            },
            reference_m,
        );
    }
}

/// Prints the relative differences of every measure against the reference per step size and
/// the coarsest step that is within 1 % there and at every finer step.
fn table(reference: &RunMeasures, run: impl Fn(u32) -> (f64, RunMeasures), reference_m: u32) {
    let names: Vec<String> = reference.named().into_iter().map(|(n, _)| n).collect();
    println!("| steps/sample | dt [ms] | worst | {} |", names.join(" | "));
    println!("|---|---|---|{}", "---|".repeat(names.len()));
    let mut converged = None;
    for m in [7u32, 14, 20, 28, 56, 112, 224, 448] {
        if m >= reference_m {
            break;
        }
        let (dt, measures) = run(m);
        let d = measures.relative_differences(reference);
        let worst = d.iter().map(|x| x.1).fold(0.0, f64::max);
        let cells: Vec<String> = d.iter().map(|x| format!("{:.2}", 100.0 * x.1)).collect();
        println!(
            "| {m} | {:.3} | {:.2} % | {} |",
            dt * 1e3,
            100.0 * worst,
            cells.join(" | ")
        );
        if worst >= 0.01 {
            converged = None;
        } else if converged.is_none() {
            converged = Some(m);
        }
    }
    match converged {
        Some(m) => println!(
            "coarsest step with every measure within 1 % there and at every finer step: {m} steps/sample"
        ),
        None => println!("no step has every measure within 1 %"),
    }
}
