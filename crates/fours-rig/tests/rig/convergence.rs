//! The physics step's convergence on the Fig. 4.20 scene (issue 3).

use fours_model::VelocityZeroCrossing;
use fours_rig::convergence::{measure, measure_recorded, Replay};
use fours_rig::RigConfig;

/// At the default step (T_s / 56 ≈ 1 ms, `RigConfig::thesis_rig`) the Fig. 4.20 measures (20 s
/// window means of u1 and u2, end spring energy, θ1 RMS and peak) are within 1 % of a run at a
/// 4× finer step. The coarse run replays the fine run's switching decisions: under its own law
/// a sampled decision near a tie flips between step sizes and the runs part by a switching
/// period (measured with 4 solver iterations: 2–17 % apart at every step size up to 448 per
/// sample against 896), which is the law's sensitivity, not the step's error. 1 % is the issue's
/// criterion; measured at the default 2 solver iterations: worst 0.252 % (end spring energy),
/// θ1 RMS 0.172 %, θ1 peak 0.183 %, the window means ≤ 0.161 % (with Table 4.2's friction
/// 0.211 %; at 3 iterations 0.302 %, and 0.54 % on θ1 RMS before `RigWorld::restart_at_jump`).
#[test]
fn default_step_converged_to_one_percent_fig_4_20() {
    let coarse = RigConfig::fig_4_20();
    let mut fine = coarse.clone();
    fine.steps_per_sample *= 4;
    let (reference, decisions) =
        measure_recorded(fine, Box::new(VelocityZeroCrossing), 20.0).expect("fine run");
    let run = measure(coarse, Box::new(Replay(decisions)), 20.0).expect("coarse run");
    let d = run.relative_differences(&reference);
    let worst = d.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    eprintln!(
        "default step vs 4x finer, relative differences in %: {:?}",
        d.iter()
            .map(|(n, x)| format!("{n} {:.3}", 100.0 * x))
            .collect::<Vec<_>>()
    );
    assert_eq!(reference.u1_means.len(), 6, "{reference:?}");
    assert!(worst.1 < 0.01, "{worst:?}");
}
