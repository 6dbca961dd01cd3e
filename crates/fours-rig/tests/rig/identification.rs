//! Sec. 4.4.1 on the multibody rig: the quasi-static sweep M_d = K_t î sin(Ω t), K_t =
//! 0.0585 N·m/A, î = 1.5 A, Ω = 0.11 rad/s, one subsystem at a time (the other clutch
//! locked), and the thesis's regression lines (Eq. 4.31, 4.32) against Table 4.2.

use fours_model::analysis::identification::{DynamicFit, QuasiStatic};
use fours_model::{Disturbance, Fixed, SubsystemFriction, SwitchState};
use fours_rig::RigConfig;

/// Below this plate speed [rad/s] a sample counts as stuck (at rest), as the regression
/// leaves samples at rest out: the sweep moves at up to ≈ 0.06 rad/s, a stuck clutch or bearing
/// creeps at ≈ 1e-6 rad/s through the solver's compliance.
const AT_REST: f64 = 1e-3;

/// The sweep's samples (θ1, θ̇1, M_d) and T_s; `state` K1: plate 2 powered, spring 1 active;
/// K2: plate 1 powered, spring 2 active. Three cycles of 2π/Ω as in the model-level scene.
fn sweep_samples(cfg: RigConfig, state: SwitchState) -> (Vec<(f64, f64, f64)>, f64) {
    let (kt, i_hat, omega) = (0.0585, 1.5, 0.11);
    let mut cfg = cfg;
    cfg.disturbance = Disturbance::harmonic(kt * i_hat, omega);
    cfg.duration = 3.0 * std::f64::consts::TAU / omega;
    let ts = cfg.ts;
    let (s, _, _) = super::run(cfg, Box::new(Fixed(state)));
    let pts = s
        .iter()
        .map(|x| {
            let v = if x.omega1.abs() < AT_REST {
                0.0
            } else {
                x.omega1
            };
            (x.theta1, v, x.motor_torque)
        })
        .collect();
    (pts, ts)
}

/// Regression lines of the sweep and the mean viscous torque d |θ̇1| over the moving samples.
fn sweep(cfg: RigConfig, state: SwitchState) -> (QuasiStatic, f64, DynamicFit) {
    let d = match state {
        SwitchState::K1 => cfg.bearings[0].viscous,
        _ => cfg.bearings[1].viscous,
    };
    let (pts, ts) = sweep_samples(cfg, state);
    let moving: Vec<f64> = pts
        .iter()
        .filter(|p| p.1 != 0.0)
        .map(|p| d * p.1.abs())
        .collect();
    let viscous = moving.iter().sum::<f64>() / moving.len() as f64;
    (
        QuasiStatic::fit(&pts).expect("both directions present"),
        viscous,
        DynamicFit::fit(&pts, ts).expect("enough moving samples"),
    )
}

/// Table 4.2: (state, kθ, M_fc) of subsystem 1 and 2.
const TABLE_4_2: [(SwitchState, f64, f64); 2] = [
    (SwitchState::K1, 0.15, 0.0087),
    (SwitchState::K2, 0.156, 0.0092),
];

fn pct(got: f64, want: f64) -> f64 {
    100.0 * (got / want - 1.0)
}

/// The regression lines on the full rig (electromagnetic clutches, current-loop motor,
/// encoders, [`SubsystemFriction::SEC_4_4_1_INVERTED`] bearings) recover kθ1 and kθ2 within
/// the 3 % of issue 3 (measured 0.14666, −2.22 %; 0.15244, −2.28 %). The dynamic fit of the
/// model crate, which also regresses on θ̈1 and θ̇1, gives the rig's own kθ and bearing M_fc
/// (+0.00 % and −0.01 % both).
#[test]
fn sweep_regression_recovers_the_stiffnesses_of_table_4_2() {
    for (i, (state, k, fc)) in TABLE_4_2.into_iter().enumerate() {
        let rig = RigConfig::thesis_rig();
        let bearing = rig.bearings[i].coulomb;
        let (fit, viscous, dynamic) = sweep(rig, state);
        eprintln!(
            "{state:?}: lines of Eq. 4.31/4.32: kθ = {:.5} N·m/rad ({:+.2} %), M_fc = {:.5} N·m ({:+.2} % of Table 4.2, {:+.2} % of the bearing), mean viscous torque {viscous:.3e} N·m; dynamic fit kθ {:.5} ({:+.2} %), M_fc {:.5} ({:+.2} % of the bearing), J {:.4}, d {:.4e}",
            fit.stiffness(),
            pct(fit.stiffness(), k),
            fit.coulomb(),
            pct(fit.coulomb(), fc),
            pct(fit.coulomb(), bearing),
            dynamic.stiffness,
            pct(dynamic.stiffness, k),
            dynamic.coulomb,
            pct(dynamic.coulomb, bearing),
            dynamic.inertia,
            dynamic.viscous,
        );
        assert!(
            (fit.stiffness() / k - 1.0).abs() < 0.03,
            "{state:?}: kθ {}",
            fit.stiffness()
        );
        for (name, got, want) in [
            ("kθ", dynamic.stiffness, k),
            ("M_fc", dynamic.coulomb, bearing),
        ] {
            assert!(
                (got / want - 1.0).abs() < 0.03,
                "{state:?}: dynamic {name} {got}"
            );
        }
    }
}

/// Issue 3: the identification run recovers the Coulomb torques of Table 4.2 within 3 % by
/// the thesis's regression. It does on the rig's bearings, which are what the thesis's
/// identifications measured (Table 4.2) mapped back onto the bearings
/// ([`SubsystemFriction::SEC_4_4_1_INVERTED`], solved on the exact engine, which shares no
/// dynamics code with the rig): measured +0.21 / +0.22 %. The lines do not return the
/// bearing's own M_fc: at Ω = 0.11 rad/s they overstate it by 7.77 / 6.96 %, as they overstate
/// Table 4.2's friction put into the rig by 6.15 / 5.57 % (next test).
#[test]
fn sweep_regression_recovers_the_coulomb_torques_of_table_4_2() {
    for (state, _, fc) in TABLE_4_2 {
        let (fit, _, _) = sweep(RigConfig::thesis_rig(), state);
        eprintln!(
            "{state:?}: M_fc = {:.5} ({:+.2} %)",
            fit.coulomb(),
            pct(fit.coulomb(), fc)
        );
        assert!(
            (fit.coulomb() / fc - 1.0).abs() < 0.03,
            "{state:?}: M_fc {}",
            fit.coulomb()
        );
    }
}

/// With Table 4.2's friction as printed in the bearings, the lines overstate its M_fc by the
/// same bias as the exact engine's lumped model (+5.91 / +5.36 %, `reduced_rig` in the model
/// crate): the intercepts take the mean viscous torque d |θ̇1| (3.2e-4 / 2.8e-4 N·m, 3–4 % of
/// M_fc), and the inertia ((Ω/ω0)² ≈ 1 %) with the free oscillation excited at every
/// break-away lowers the slope. Not the solver: 16 instead of 4 iterations moves the figures
/// by at most 0.35 points. The two tests below show both effects on the rig.
#[test]
fn with_table_4_2s_friction_the_lines_overstate_its_coulomb_torques() {
    for (state, _, fc) in TABLE_4_2 {
        let rig = RigConfig::thesis_rig().with_friction(SubsystemFriction::TABLE_4_2);
        let (fit, _, _) = sweep(rig, state);
        let bias = pct(fit.coulomb(), fc);
        eprintln!("{state:?}: M_fc = {:.5} ({bias:+.2} %)", fit.coulomb());
        // Measured +6.15 / +5.57 %; the exact engine's lines give +5.91 / +5.36 %: within
        // one point, the rig's clutches, motor loop and encoders included.
        let exact = match state {
            SwitchState::K1 => 5.91,
            _ => 5.36,
        };
        assert!((bias - exact).abs() < 1.0, "{state:?}: {bias:+.2} %");
    }
}

/// The rig's quasi-static limit: J1 / 100 ((Ω/ω01)² ≈ 1e-4 on spring 1, 7e-4 with J2 on
/// spring 2) and no viscous damping; the regression then recovers kθ and M_fc of the rig's
/// elements. 16 solver iterations: at the default 4 the dry-friction constraint of the light
/// plate leaves −0.53 % on kθ1 and +1.05 % on M_fc1 (measured), at 16 (or at dt / 4) ≈ 0.2 %.
fn quasi_static_rig() -> RigConfig {
    let mut c = RigConfig::thesis_rig().with_friction(SubsystemFriction::TABLE_4_2);
    c.j1 /= 100.0;
    c.solver_iterations = 16;
    c.bearings[0].viscous = 0.0;
    c.bearings[1].viscous = 0.0;
    c
}

#[test]
fn regression_is_unbiased_on_a_quasi_static_rig() {
    for (state, k, fc) in TABLE_4_2 {
        let (fit, _, _) = sweep(quasi_static_rig(), state);
        eprintln!(
            "{state:?}, J/100, d = 0: kθ = {:.6} ({:+.3} %), M_fc = {:.6} ({:+.3} %)",
            fit.stiffness(),
            pct(fit.stiffness(), k),
            fit.coulomb(),
            pct(fit.coulomb(), fc)
        );
        // 0.5 %: a few times the ≈ 0.2 % the friction constraint leaves at 16 iterations (the
        // lumped model's exact stick-slip gets 0.1 %), and six times below issue 3's 3 %.
        assert!(
            (fit.stiffness() / k - 1.0).abs() < 5e-3,
            "kθ {}",
            fit.stiffness()
        );
        assert!(
            (fit.coulomb() / fc - 1.0).abs() < 5e-3,
            "M_fc {}",
            fit.coulomb()
        );
    }
}

/// With the rig's viscous damping back on the quasi-static rig, the Coulomb estimate is M_fc
/// plus the mean viscous torque: the bias above is d |θ̇1|.
#[test]
fn viscous_damping_adds_its_mean_torque_to_the_rigs_coulomb_estimate() {
    for (state, _, fc) in TABLE_4_2 {
        let mut c = quasi_static_rig();
        c.bearings = RigConfig::thesis_rig()
            .with_friction(SubsystemFriction::TABLE_4_2)
            .bearings;
        let (fit, viscous, _) = sweep(c, state);
        eprintln!(
            "{state:?}, J/100, rig d: M_fc = {:.6} = {fc} + {:.3e} (mean d|θ̇1| {viscous:.3e})",
            fit.coulomb(),
            fit.coulomb() - fc
        );
        // As in the model crate: the intercept takes d|θ̇1| to ~10 % of itself, 0.5 % of M_fc.
        assert!(
            (fit.coulomb() - (fc + viscous)).abs() < 5e-3 * fc,
            "M_fc = {}, {fc} + {viscous}",
            fit.coulomb()
        );
    }
}
