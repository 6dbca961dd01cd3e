//! Issue 5: a prescribed base rotation θ0(t) on the rig (the versine shock of Eq. 6.6), so
//! spring 2 and clutch 2 act relative to the moving base. In the ideal limit (ideal clutches,
//! frictionless bearings, J2 → small) the rig's response matches the exact engine's.

use fours_model::analysis::shock::{ShockCriteria, RESIDUAL_PERIOD};
use fours_model::{simulate, BaseMotion, ExactEngine, Fixed, State, SwitchState};
use fours_rig::RigConfig;

/// x̂0 = 0.1 rad, η_d = 1 (τ = T0, Eq. 6.7), from rest, through the residual window of
/// Eq. 6.10, with `iterations` rapier substeps; returns the worst |θ1 error| / peak |θ1| and
/// both runs' shock criteria.
fn compare(state: SwitchState, iterations: usize) -> (f64, [ShockCriteria; 2]) {
    let mut cfg = RigConfig::ideal_table_5_1();
    cfg.initial = State::default();
    cfg.solver_iterations = iterations;
    let t0 = std::f64::consts::TAU / (0.15f64 / 0.121).sqrt();
    let (x_hat0, tau) = (0.1, t0);
    cfg.base = Some(BaseMotion::versine(x_hat0, tau));
    let criteria = || ShockCriteria::new(x_hat0, tau, t0, RESIDUAL_PERIOD);
    cfg.duration = criteria().end() + cfg.ts;
    let mut plant = cfg.lumped_plant();
    // The exact engine's base excitation needs a massless connection point (J2 = 1e-6 here).
    plant.m2 = 0.0;
    let mut engine = ExactEngine::with_base(
        plant,
        cfg.disturbance.clone(),
        cfg.base.clone(),
        cfg.ts,
        cfg.initial,
        false,
    )
    .unwrap();
    let n = (cfg.duration / cfg.ts).floor() as u64;
    let (mut exact, mut c_exact) = (vec![], criteria());
    simulate(&mut engine, &mut Fixed(state), n, |s, _| {
        exact.push((s.t, s.state.x1, s.u2));
        c_exact.push(s.t, s.state.x1);
        true
    })
    .unwrap();
    let (rig, _, books) = super::run(cfg, Box::new(Fixed(state)));
    let mut c_rig = criteria();
    for r in &rig {
        c_rig.push(r.t, r.theta1);
    }
    let peak = exact.iter().map(|e| e.1.abs()).fold(0.0, f64::max);
    let worst = exact
        .iter()
        .zip(&rig)
        .map(|(e, r)| {
            assert!((e.0 - r.t).abs() < 1e-9, "{} vs {}", e.0, r.t);
            (e.1 - r.theta1).abs() / peak
        })
        .fold(0.0, f64::max);
    let rel = books.residual() / (books.initial + books.base_work.abs());
    eprintln!(
        "{state:?}, {iterations} solver iterations: versine base x̂0 = {x_hat0} rad, τ = T0: max |θ1 error| / peak = {:.4} % (peak {peak:.5} rad, {} samples); \
         x_S,max/x̂0 exact {:.5} rig {:.5}, x_R,max/x̂0 exact {:.5} rig {:.5}; base work {:.4e} J, books residual {:.2e} of it",
        100.0 * worst,
        exact.len().min(rig.len()),
        c_exact.shock_ratio(),
        c_rig.shock_ratio(),
        c_exact.residual_ratio(),
        c_rig.residual_ratio(),
        books.base_work,
        rel
    );
    // The books with the base's work close (measured 6e-5 with one iteration and −6.5e-6 with
    // four; with four, before dry friction was booked at the torque it transmits, the ideal
    // clutch's 1e9 N·m bound times the clamped shaft's creep gave −4.3e7).
    assert!(rel.abs() < 1e-3, "books residual {rel}: {books:?}");
    assert!(
        rig.len() >= exact.len(),
        "{} rig, {} exact",
        rig.len(),
        exact.len()
    );
    (worst, [c_exact, c_rig])
}

/// Spring 1 active (shaft clamped to the moving base) and spring 2 active (plate clamped to
/// the shaft): θ1 within 2 % of its peak of the exact engine's, like the ideal-limit tests.
///
/// Measured: 0.05 % with one solver iteration; 1.22 % with the default four, which is not the
/// base: the spring torques are held over rapier's substeps, which lets an undamped
/// oscillation gain ≈ 1.3 % amplitude in 56 s on a fixed base as well
/// (`energy::free_oscillation_keeps_its_amplitude`).
#[test]
fn versine_base_matches_the_exact_engine_in_the_ideal_limit() {
    for (state, iterations) in [
        (SwitchState::K1, 1),
        (SwitchState::K2, 1),
        (SwitchState::K1, 4),
        (SwitchState::K2, 4),
    ] {
        let (worst, [e, r]) = compare(state, iterations);
        assert!(worst < 0.02, "{state:?}: {worst}");
        // The shock criterion is a peak of the same θ1: within the same 2 % (of x̂0 here).
        assert!(
            (e.shock_ratio() - r.shock_ratio()).abs() < 0.02 * e.shock_ratio(),
            "{state:?}: {} vs {}",
            e.shock_ratio(),
            r.shock_ratio()
        );
    }
}
