//! Chapter 4, Sec. 4.4.1, Table 4.2: the reduced rotary rig (θ read as x, torque as force).

use super::{run, ts_of};
use fours_model::analysis::closed_form;
use fours_model::analysis::identification::{DynamicFit, QuasiStatic};
use fours_model::{Disturbance, Fixed, Plant, State, SwitchState};

/// Subsystem 1 of Table 4.2 with the shaft of Table 4.1: kθ1 = 0.15, D1 = 0.023,
/// M_fc1 = 0.0087 (subsystem 2 is never engaged under Fixed(K1)).
fn rig() -> Plant {
    let mut p = Plant {
        m1: 0.121,
        m2: 0.008,
        k1: 0.15,
        k2: 0.156,
        d1: 0.0,
        d2: 0.0,
        coulomb1: 0.0,
        coulomb2: 0.0,
    }
    .with_damping_ratios(0.023, 0.02);
    p.coulomb1 = 0.0087;
    p.coulomb2 = 0.0092;
    p
}

/// Free decay from θ1(0) = 0.5 rad (Fig. 4.14 b): the damped period T_dsim.
#[test]
fn free_decay_has_the_damped_period_of_table_4_2() {
    let ts = 1e-3;
    // (t, θ̇1) of the last three samples, to extrapolate across each reversal.
    let mut hist: Vec<(f64, f64)> = vec![];
    let mut reversals = vec![0.0]; // it starts at rest
    run(
        rig(),
        Disturbance::none(),
        ts,
        State {
            x1: 0.5,
            v1: 0.0,
            x2: 0.0,
        },
        false,
        &mut Fixed(SwitchState::K1),
        (40.0 / ts) as u64,
        |s, _| {
            let v = s.state.v1;
            if let Some(&(_, vp)) = hist.last() {
                if vp != 0.0 && (v == 0.0 || v.signum() != vp.signum()) && hist.len() >= 3 {
                    // The acceleration jumps at a reversal (the friction flips), so only
                    // samples of the ending slip are used: a quadratic through the last three.
                    reversals.push(quadratic_root(&hist[hist.len() - 3..]));
                }
            }
            hist.push((s.t, v));
            if hist.len() > 3 {
                hist.remove(0);
            }
        },
    );
    let expected = closed_form::damped_period(0.121, 0.15, 0.023);
    println!("velocity reversals at {reversals:.6?} s; T_d(closed form) = {expected:.7} s");
    assert!(
        reversals.len() >= 4,
        "too few reversals before sticking: {reversals:?}"
    );
    for w in reversals.windows(3) {
        let period = w[2] - w[0];
        println!(
            "period {period:.9} s: {:.2e} from the closed form, {:.2} % from 5.7 s",
            (period - expected).abs() / expected,
            100.0 * (period - 5.7).abs() / 5.7
        );
        // Coulomb friction shifts the equilibrium but not the period; the reversals are
        // located to 1e-12 s, the extrapolation is good to ~1e-10 s.
        assert!(
            (period - expected).abs() < 1e-6 * expected,
            "{period} vs {expected}"
        );
        // Table 4.2 gives T_dsim = 5.7 s to two digits.
        assert!((period - 5.7).abs() < 0.02 * 5.7, "{period} vs 5.7 s");
    }
}

/// The root after the last point of the parabola through three (t, v) points.
fn quadratic_root(p: &[(f64, f64)]) -> f64 {
    let (t0, v0) = p[2];
    let (t1, v1) = p[1];
    let (t2, v2) = p[0];
    // Newton's divided differences around t0.
    let d01 = (v0 - v1) / (t0 - t1);
    let d12 = (v1 - v2) / (t1 - t2);
    let c = (d01 - d12) / (t0 - t2);
    // v(t0 + τ) = v0 + b τ + c τ², b = d01 + c (t0 − t1).
    let b = d01 + c * (t0 - t1);
    let mut tau = -v0 / b;
    for _ in 0..5 {
        tau -= (v0 + b * tau + c * tau * tau) / (b + 2.0 * c * tau);
    }
    t0 + tau
}

/// Quasi-static sweep (Sec. 4.4.1): M_d = K_t î sin(Ω t), K_t = 0.0585 N·m/A, î = 1.5 A,
/// Ω = 0.11 rad/s, three cycles, sampled at η_s = 100; the samples (θ1, θ̇1, M_d) and T_s.
fn sweep_samples(plant: Plant) -> (Vec<(f64, f64, f64)>, f64) {
    let (kt, i_hat, omega) = (0.0585, 1.5, 0.11);
    let ts = ts_of(100.0, plant.omega0());
    let t_end = 3.0 * std::f64::consts::TAU / omega;
    let mut pts = vec![];
    run(
        plant,
        Disturbance::harmonic(kt * i_hat, omega),
        ts,
        State::default(),
        false,
        &mut Fixed(SwitchState::K1),
        (t_end / ts).round() as u64,
        |s, _| pts.push((s.state.x1, s.state.v1, s.force)),
    );
    (pts, ts)
}

/// The regression lines of the sweep and the mean viscous torque d1 |θ̇1| over the slipping
/// samples.
fn sweep(plant: Plant) -> (QuasiStatic, f64) {
    let d1 = plant.d1;
    let (pts, _) = sweep_samples(plant);
    let moving: Vec<f64> = pts
        .iter()
        .filter(|p| p.1 != 0.0)
        .map(|p| d1 * p.1.abs())
        .collect();
    let viscous = moving.iter().sum::<f64>() / moving.len() as f64;
    (
        QuasiStatic::fit(&pts).expect("both directions present"),
        viscous,
    )
}

/// Sec. 4.4.1 on the rig model: the identification recovers kθ1 and M_fc1 of Table 4.2.
///
/// The thesis's regression lines (Eq. 4.31) alone do not (measured: kθ −2.2 %, M_fc +5.9 %):
/// at Ω = 0.11 rad/s the sweep is not quite quasi-static. The viscous torque d1 |θ̇1| (≈ 3.1e-4
/// N·m on average, 3.6 % of M_fc) adds to the intercepts; the inertia ((Ω/ω0)² ≈ 1 %) and the
/// free oscillation excited at every break-away lower the slope. The two tests below isolate
/// both effects; the dynamic fit, which regresses on θ̈1 and θ̇1 as well, removes them.
#[test]
fn quasi_static_sweep_recovers_stiffness_and_coulomb_torque() {
    let (fit, viscous) = sweep(rig());
    let (k, fc) = (fit.stiffness(), fit.coulomb());
    println!(
        "lines of Eq. 4.31: kθ = {k:.5} N·m/rad ({:+.2} %), M_fc = {fc:.5} N·m ({:+.2} %), mean viscous torque {viscous:.3e} N·m",
        100.0 * (k / 0.15 - 1.0),
        100.0 * (fc / 0.0087 - 1.0)
    );
    let p = rig();
    let dynamic = sweep_dynamic(p.clone());
    println!("dynamic fit: {dynamic:?}");
    // Table 4.2 to the 2 % at which the thesis quotes its own sim-vs-experiment errors.
    for (name, got, want) in [
        ("kθ", dynamic.stiffness, 0.15),
        ("M_fc", dynamic.coulomb, 0.0087),
    ] {
        assert!(
            (got - want).abs() < 0.02 * want,
            "{name} = {got} ({:+.2} %)",
            100.0 * (got / want - 1.0)
        );
    }
    // The other terms come out as the model's own J1 and d1 (10 %: θ̈1 from differences).
    assert!(
        (dynamic.inertia - p.m1).abs() < 0.1 * p.m1,
        "J1 = {}",
        dynamic.inertia
    );
    assert!(
        (dynamic.viscous - p.d1).abs() < 0.1 * p.d1,
        "d1 = {} vs {}",
        dynamic.viscous,
        p.d1
    );
}

/// The sweep identified by [`DynamicFit`].
fn sweep_dynamic(plant: Plant) -> DynamicFit {
    let (pts, ts) = sweep_samples(plant);
    DynamicFit::fit(&pts, ts).expect("enough slipping samples")
}

/// The regression itself is unbiased on a truly quasi-static plant: J1/100 puts the sweep at
/// (Ω/ω0)² = 1e-4, and no viscous damping.
#[test]
fn quasi_static_fit_is_exact_without_inertia_and_viscous_damping() {
    let mut p = rig();
    p.m1 /= 100.0;
    p.d1 = 0.0;
    let (fit, _) = sweep(p);
    let (k, fc) = (fit.stiffness(), fit.coulomb());
    println!(
        "J1/100, d1 = 0: kθ = {k:.6} ({:+.3} %), M_fc = {fc:.6} ({:+.3} %)",
        100.0 * (k / 0.15 - 1.0),
        100.0 * (fc / 0.0087 - 1.0)
    );
    // 0.1 %: ten times the residual inertia term, and a few times the deviation seen.
    assert!((k - 0.15).abs() < 1e-3 * 0.15, "kθ = {k}");
    assert!((fc - 0.0087).abs() < 1e-3 * 0.0087, "M_fc = {fc}");
}

/// With the rig's viscous damping the Coulomb estimate is M_fc plus the mean viscous torque:
/// the bias of the test above is d1 |θ̇1|, not a flaw in the friction model.
#[test]
fn viscous_damping_adds_its_mean_torque_to_the_coulomb_estimate() {
    let mut p = rig();
    p.m1 /= 100.0;
    p.d1 = rig().d1; // the rig's d1, not rescaled with J1
    let (fit, viscous) = sweep(p);
    let fc = fit.coulomb();
    println!(
        "J1/100, rig d1: M_fc = {fc:.6} N·m = 0.0087 + {:.3e} (mean d1|θ̇1| {viscous:.3e})",
        fc - 0.0087
    );
    // θ̇1 is nearly uncorrelated with θ1 on a branch, so the intercept takes d1|θ̇1| to
    // within ~10 % of itself: 0.5 % of M_fc.
    assert!(
        (fc - (0.0087 + viscous)).abs() < 5e-3 * 0.0087,
        "M_fc = {fc}, 0.0087 + {viscous}"
    );
}

/// Fig. 4.18, 4.19 on the reduced rig (Table 4.2 damping and friction, J2 = 0.008, ideal
/// clutches, velocity law, η_s = 100): step M_d = 0.0585 N·m. θ1 reaches its first peak
/// within half a damped period and never falls more than 2 % below it; u1 peaks between 25
/// and 45 s (the thesis: near 35 s).
#[test]
fn step_torque_has_no_overshoot_and_u1_peaks_late_fig_4_18() {
    let p = rig();
    let ts = ts_of(100.0, p.omega0());
    let td = closed_form::damped_period(p.m1, p.k1, 0.023);
    let mut s = vec![];
    run(
        p,
        Disturbance::step(0.0585, 0.0),
        ts,
        State::default(),
        false,
        &mut fours_model::VelocityZeroCrossing,
        (120.0 / ts).round() as u64,
        |x, _| s.push((x.t, x.state.x1, x.u1)),
    );
    let first = s
        .windows(3)
        .find(|w| w[1].1 >= w[0].1 && w[1].1 > w[2].1)
        .map(|w| w[1])
        .unwrap();
    let lowest = s
        .iter()
        .filter(|x| x.0 > first.0)
        .map(|x| x.1)
        .fold(f64::INFINITY, f64::min);
    let u1_peak = s
        .iter()
        .cloned()
        .max_by(|a, b| a.2.total_cmp(&b.2))
        .unwrap();
    println!("first peak {:.4} rad at {:.3} s (T_d/2 = {:.3} s), lowest after {lowest:.4}, u1 peak {:.4} rad at {:.2} s", first.1, first.0, td / 2.0, u1_peak.2, u1_peak.0);
    // One sampling period of slack: the peak is seen at the samples.
    assert!(first.0 <= td / 2.0 + ts, "first peak at {}", first.0);
    assert!(lowest >= 0.98 * first.1, "{lowest} vs {}", first.1);
    assert!(
        (25.0..=45.0).contains(&u1_peak.0),
        "u1 peaks at {} s",
        u1_peak.0
    );
}
