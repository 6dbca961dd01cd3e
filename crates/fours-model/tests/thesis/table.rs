//! A measured table driving the exact engine (issue 16): a forcing or base displacement
//! given at knots, piecewise linear (or held) between them, solved exactly between knots.

use fours_model::{
    simulate, BaseMotion, Disturbance, ExactEngine, Fixed, Interpolation, Plant, State,
    SwitchState, Table,
};

/// x1 at every sample of a run of the 4S held at S = [1, 0] (spring 1 alone).
fn x1_samples(
    plant: Plant,
    disturbance: Disturbance,
    base: Option<BaseMotion>,
    ts: f64,
    samples: u64,
) -> Vec<f64> {
    let mut e = ExactEngine::with_base(plant, disturbance, base, ts, State::default(), true)
        .expect("valid parameters");
    let mut x = vec![];
    simulate(&mut e, &mut Fixed(SwitchState::K1), samples, |s, _| {
        x.push(s.state.x1);
        true
    })
    .expect("finite");
    x
}

fn plant(damping_ratio: f64) -> Plant {
    Plant {
        m1: 1.0,
        m2: 0.0,
        k1: 1.0,
        k2: 1.0,
        d1: 2.0 * damping_ratio,
        d2: 0.0,
        coulomb1: 0.0,
        coulomb2: 0.0,
    }
}

/// F = sin(10 t) sampled at 1 kHz and interpolated linearly is, at the forcing frequency,
/// sin(10 t) scaled by sinc²(Ωh/2) = 1 − (Ωh)²/12 + … (linear interpolation's gain); the
/// rest sits at the images 2π/h ± Ω, which the ω0 = 1 rad/s oscillator attenuates by
/// ~(ω0 h/2π)² = 2.5e-8. So the table's run is the harmonic's to (Ωh)²/12 = 8.3e-6 of
/// its amplitude, and the harmonic run scaled by sinc² to far less.
#[test]
fn a_sine_table_at_1_khz_matches_the_harmonic_to_its_interpolation_error() {
    let (omega, h, t_end, ts) = (10.0, 1e-3, 20.0, 0.0123);
    let knots: Vec<f64> = (0..=(t_end / h) as usize + 10)
        .map(|k| k as f64 * h)
        .collect();
    let table = Table {
        y: knots.iter().map(|t| (omega * t).sin()).collect(),
        t: knots,
        interpolation: Interpolation::Linear,
    };
    let samples = (t_end / ts) as u64;
    let p = plant(0.05);
    let from_table = x1_samples(p.clone(), Disturbance::table(table), None, ts, samples);
    let harmonic = x1_samples(
        p.clone(),
        Disturbance::harmonic(1.0, omega),
        None,
        ts,
        samples,
    );
    let half = omega * h / 2.0;
    let gain = (half.sin() / half).powi(2);
    let scaled = x1_samples(p, Disturbance::harmonic(gain, omega), None, ts, samples);
    let peak = harmonic.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let max_diff = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f64, f64::max)
    };
    let against_harmonic = max_diff(&from_table, &harmonic);
    let against_scaled = max_diff(&from_table, &scaled);
    let bound = (omega * h).powi(2) / 12.0 * peak;
    println!(
        "peak {peak:.4e}: table − harmonic {against_harmonic:.3e} (bound (Ωh)²/12·peak = {bound:.3e}), table − sinc²·harmonic {against_scaled:.3e}"
    );
    assert!(peak > 1e-3);
    assert!(
        against_harmonic <= 1.05 * bound,
        "{against_harmonic} > {bound}"
    );
    assert!(
        against_harmonic >= 0.5 * bound,
        "the interpolation error is visible: {against_harmonic}"
    );
    assert!(against_scaled <= 1e-3 * bound, "{against_scaled}");
}

/// The same forcing and base motion integrated by classical RK4, segment by segment with
/// the knots and the sampling instants as step boundaries (so the inputs are smooth inside
/// each step), 64 steps a segment: m ẍ1 = −k (x1 − x2) − d (ẋ1 − ẋ0) + F with the held
/// spring 2 keeping x2 = x0 + u2(0), u2(0) = −x0(0) (the engine's initial x2 = 0).
fn rk4(p: Plant, force: Option<&Table>, base: Option<&Table>, ts: f64, samples: u64) -> Vec<f64> {
    let mut bounds: Vec<f64> = (0..=samples).map(|n| n as f64 * ts).collect();
    for tb in force.into_iter().chain(base) {
        bounds.extend(
            tb.t.iter()
                .copied()
                .filter(|&t| t > 0.0 && t < samples as f64 * ts),
        );
    }
    bounds.sort_by(f64::total_cmp);
    bounds.dedup();
    // (value, slope) of a table on the segment starting at t0, as a function of t.
    let piece = |tb: Option<&Table>, t0: f64| -> (f64, f64) {
        tb.map_or((0.0, 0.0), |tb| (tb.value(t0), tb.slope(t0)))
    };
    let (mut x, mut v) = (0.0, 0.0);
    let mut out = vec![x];
    let u2 = -base.map_or(0.0, |tb| tb.value(0.0));
    for w in bounds.windows(2) {
        let (a, b) = (w[0], w[1]);
        // A held base jumps at a knot; x1 keeps its value.
        let (f0, fs) = piece(force, a);
        let (b0, bs) = piece(base, a);
        let rhs = |t: f64, x: f64, v: f64| {
            let (x2, v0, f) = (b0 + bs * (t - a) + u2, bs, f0 + fs * (t - a));
            (v, (-p.k1 * (x - x2) - p.d1 * (v - v0) + f) / p.m1)
        };
        let n = 64;
        let dt = (b - a) / n as f64;
        for i in 0..n {
            let t = a + i as f64 * dt;
            let k1 = rhs(t, x, v);
            let k2 = rhs(t + dt / 2.0, x + dt / 2.0 * k1.0, v + dt / 2.0 * k1.1);
            let k3 = rhs(t + dt / 2.0, x + dt / 2.0 * k2.0, v + dt / 2.0 * k2.1);
            let k4 = rhs(t + dt, x + dt * k3.0, v + dt * k3.1);
            x += dt / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            v += dt / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        }
        if ((b / ts).round() * ts - b).abs() < 1e-12 {
            out.push(x);
        }
    }
    out
}

/// Knots at irregular times, some inside sampling periods, some on the grid, one before
/// t = 0's first sample ends; values of either sign.
fn irregular(interpolation: Interpolation, scale: f64) -> Table {
    let mut t = vec![0.0];
    let mut y = vec![0.3 * scale];
    let mut s = 12345u64;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    while *t.last().unwrap() < 12.0 {
        let dt = if next() < 0.2 {
            0.25
        } else {
            0.01 + 0.4 * next()
        };
        t.push(t.last().unwrap() + dt);
        y.push(scale * (2.0 * next() - 1.0));
    }
    Table {
        t,
        y,
        interpolation,
    }
}

#[test]
fn a_piecewise_linear_table_matches_rk4_to_1e_9() {
    let (ts, samples) = (0.25, 40u64);
    let p = plant(0.1);
    for interpolation in [Interpolation::Linear, Interpolation::Hold] {
        let force = irregular(interpolation, 1.0);
        let exact = x1_samples(
            p.clone(),
            Disturbance::table(force.clone()),
            None,
            ts,
            samples,
        );
        let reference = rk4(p.clone(), Some(&force), None, ts, samples);
        let base = irregular(interpolation, 0.2);
        let exact_b = x1_samples(
            p.clone(),
            Disturbance::none(),
            Some(BaseMotion::table(base.clone())),
            ts,
            samples,
        );
        let reference_b = rk4(p.clone(), None, Some(&base), ts, samples);
        for (what, a, b) in [
            ("force", &exact, &reference),
            ("base", &exact_b, &reference_b),
        ] {
            assert_eq!(a.len(), b.len());
            let worst = a
                .iter()
                .zip(b.iter())
                .map(|(x, y)| (x - y).abs())
                .fold(0.0f64, f64::max);
            let peak = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            println!("{interpolation:?} {what}: max |exact − RK4| = {worst:.2e} (peak {peak:.3})");
            assert!(peak > 0.05, "{what} moves the payload: {peak}");
            assert!(worst <= 1e-9, "{interpolation:?} {what}: {worst}");
        }
    }
}

/// The books stay exact with a table: E(t) − E(0) = W_F − W_viscous to rounding.
#[test]
fn a_table_s_work_is_booked_exactly() {
    let p = plant(0.1);
    let force = irregular(Interpolation::Linear, 1.0);
    let mut e = ExactEngine::new(p, Disturbance::table(force), 0.0371, State::default(), true)
        .expect("valid");
    let mut worst = 0.0f64;
    let mut e_max = 0.0f64;
    simulate(&mut e, &mut Fixed(SwitchState::K1), 320, |s, _| {
        let balance = s.mechanical_energy() - s.books.work_disturbance + s.books.viscous;
        worst = worst.max(balance.abs());
        e_max = e_max.max(s.mechanical_energy());
        true
    })
    .expect("finite");
    println!("max |E − W_F + W_d| = {worst:.2e} J, max E = {e_max:.3} J");
    assert!(e_max > 0.01);
    assert!(worst <= 1e-12, "{worst}");
}

/// With Coulomb friction (the reduced rig's stick–slip), a constant table is the step at
/// t = 0, and a ramp does not change when collinear knots are added inside it: the knots
/// only split the periods, the forcing between them is the same line.
#[test]
fn with_friction_a_table_splits_periods_without_changing_the_forcing() {
    let mut p = plant(0.02);
    p.coulomb1 = 0.05;
    let ts = 0.173;
    let constant = Table {
        t: vec![0.0, 30.0],
        y: vec![0.4, 0.4],
        interpolation: Interpolation::Linear,
    };
    let a = x1_samples(p.clone(), Disturbance::table(constant), None, ts, 150);
    let b = x1_samples(p.clone(), Disturbance::step(0.4, 0.0), None, ts, 150);
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f64, f64::max);
    println!("constant table vs step with friction: {worst:.2e}");
    assert!(worst <= 1e-12, "{worst}");
    // 0.6 sin-like triangle: up to 0.6 at 5 s, down to -0.6 at 15 s, up to 0 at 20 s.
    let coarse = Table {
        t: vec![0.0, 5.0, 15.0, 20.0],
        y: vec![0.0, 0.6, -0.6, 0.0],
        interpolation: Interpolation::Linear,
    };
    let mut fine = Table {
        t: vec![],
        y: vec![],
        interpolation: Interpolation::Linear,
    };
    for k in 0..=400 {
        let t = k as f64 * 0.05
            + if k % 3 == 1 && k % 100 != 0 {
                0.013
            } else {
                0.0
            };
        fine.t.push(t);
        fine.y.push(coarse.value(t));
    }
    let a = x1_samples(p.clone(), Disturbance::table(coarse), None, ts, 110);
    let b = x1_samples(p, Disturbance::table(fine), None, ts, 110);
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f64, f64::max);
    let peak = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    println!("ramp with and without collinear knots, with friction: {worst:.2e} (peak {peak:.3})");
    assert!(peak > 0.1);
    // The stick–slip instants are located to 1e-12 s on either side.
    assert!(worst <= 1e-9, "{worst}");
}
