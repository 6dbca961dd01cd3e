//! The physics step's convergence on the Fig. 4.20 scene (issue 3).

use fours_model::VelocityZeroCrossing;
use fours_rig::convergence::against_finer;
use fours_rig::RigConfig;

/// At `RigConfig::thesis_rig`'s step (T_s / 56 ≈ 1 ms) the Fig. 4.20 measures (20 s
/// window means of u1 and u2, end spring energy, θ1 RMS and peak) are within 1 % of a run at a
/// 4× finer step. The coarse run replays the fine run's switching decisions: under its own law
/// a sampled decision near a tie flips between step sizes and the runs part by a switching
/// period (measured with 4 solver iterations: 2–17 % apart at every step size up to 448 per
/// sample against 896), which is the law's sensitivity, not the step's error. 1 % is the issue's
/// criterion; measured at the default 2 solver iterations with the clutches' transit splits:
/// worst 0.030 % (u1's first window mean), θ1 RMS 0.021 %, θ1 peak 0.029 % (0.252 % on the end
/// spring energy before the splits; 0.54 % on θ1 RMS before `RigWorld::restart_at_jump`). The
/// Fig. 4.20 scene runs T_s/20: the CLI's `suite::rig` test holds that step to the same 1 %.
#[test]
fn default_step_converged_to_one_percent_fig_4_20() {
    let c = against_finer(
        RigConfig::fig_4_20(),
        Box::new(VelocityZeroCrossing),
        4,
        20.0,
    )
    .expect("runs");
    eprintln!("default step vs 4x finer, relative differences: {c}");
    assert_eq!(c.reference.u1_means.len(), 6, "{:?}", c.reference);
    assert!(c.worst().1 < 0.01, "{:?}", c.worst());
}
