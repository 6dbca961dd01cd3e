//! Chapter 6's PSSS (Fig. 2.2, Eq. 2.4, Sec. 6.3.1–6.3.2): the exact engine against an RK4
//! of its equations, its energy books, and the thesis's comparison with the 4S and the PDS.

use super::shock::{
    criteria_table, omega0, M1, PDS0, PDS1, PSSS_CLOSED, PSSS_OPEN, S4_G0, S4_G05, TAU, X_HAT0,
};
use super::ts_of;
use fours_model::{
    simulate, BaseMotion, Engine, Harmonic, Psss, PsssClosedLoop, PsssEngine, PsssOpenLoop,
    PsssState, Sample, SwitchState, SwitchingLaw,
};
use proptest::prelude::*;
use std::f64::consts::TAU as TWO_PI;

/// The PSSS's two laws: the open loop closing s at `t_close`, or Eq. 2.4.
#[derive(Copy, Clone, Debug)]
enum Law {
    Open { t_close: f64 },
    Closed,
}

impl Law {
    fn build(self) -> Box<dyn SwitchingLaw> {
        match self {
            Law::Open { t_close } => Box::new(PsssOpenLoop { t_close }),
            Law::Closed => Box::new(PsssClosedLoop),
        }
    }
}

/// A PSSS sample and whether s is closed over the period from it.
struct At {
    s: Sample,
    closed: bool,
}

fn engine_samples(
    psss: &Psss,
    base: &BaseMotion,
    law: Law,
    ts: f64,
    initial: PsssState,
    track_energy: bool,
    samples: u64,
) -> Vec<At> {
    let mut e = PsssEngine::new(psss.clone(), base.clone(), ts, initial, track_energy)
        .expect("valid parameters");
    let mut out = vec![];
    simulate(&mut e, &mut *law.build(), samples, |s, d| {
        out.push(At {
            s: *s,
            closed: d.state == SwitchState::K1,
        });
        true
    })
    .expect("run stays finite");
    out
}

/// RK4 of the PSSS in (x1, ẋ1, y): s closed, m1 ẍ1 = −(k − Δk)(x1 − x0) − Δk y and
/// ẏ = ẋ1 − ẋ0; s open, m1 ẍ1 = −(k − Δk)(x1 − x0) and Δd ẏ = −Δk y. The switch over
/// [t_n, t_{n+1}) is `closed[n]`, except that it closes at `t_close` if given (open loop);
/// periods are split there and at the end of the base motion. Returns the state at every t_n.
fn rk4_reference(
    p: &Psss,
    base: &BaseMotion,
    ts: f64,
    initial: PsssState,
    closed: &[bool],
    t_close: Option<f64>,
    substeps: usize,
) -> Vec<[f64; 3]> {
    let (k, dk, m) = (p.k, p.delta_k(), p.m1);
    let mut x = [initial.x1, initial.v1, initial.y];
    let mut out = vec![x];
    for (n, &c) in closed.iter().enumerate() {
        let (t0, t1) = (n as f64 * ts, (n + 1) as f64 * ts);
        let mut cuts = vec![t0];
        for tb in [Some(base.t_off), t_close].into_iter().flatten() {
            if tb > t0 && tb < t1 {
                cuts.push(tb);
            }
        }
        cuts.sort_by(f64::total_cmp);
        cuts.push(t1);
        for seg in cuts.windows(2) {
            let mid = 0.5 * (seg[0] + seg[1]);
            let s = t_close.map_or(c, |tc| mid >= tc);
            let f = |t: f64, x: [f64; 3]| -> [f64; 3] {
                let z = x[0] - base.displacement(t);
                if s {
                    [
                        x[1],
                        (-(k - dk) * z - dk * x[2]) / m,
                        x[1] - base.velocity(t),
                    ]
                } else {
                    [x[1], -(k - dk) * z / m, -dk * x[2] / p.delta_d]
                }
            };
            let h = (seg[1] - seg[0]) / substeps as f64;
            let add = |a: [f64; 3], b: [f64; 3], s: f64| {
                [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
            };
            for i in 0..substeps {
                let t = seg[0] + i as f64 * h;
                let k1 = f(t, x);
                let k2 = f(t + 0.5 * h, add(x, k1, 0.5 * h));
                let k3 = f(t + 0.5 * h, add(x, k2, 0.5 * h));
                let k4 = f(t + h, add(x, k3, h));
                for j in 0..3 {
                    x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
                }
            }
        }
        out.push(x);
    }
    out
}

/// Largest difference between the engine and the RK4 replaying the engine's switching,
/// velocity scaled by 1/max(1, ω0); also returns the number of switches.
fn max_error(
    p: &Psss,
    base: &BaseMotion,
    law: Law,
    ts: f64,
    initial: PsssState,
    samples: u64,
) -> (f64, usize) {
    let xs = engine_samples(p, base, law, ts, initial, false, samples);
    let closed: Vec<bool> = xs[..xs.len() - 1].iter().map(|s| s.closed).collect();
    let t_close = match law {
        Law::Open { t_close } => Some(t_close),
        Law::Closed => None,
    };
    let reference = rk4_reference(p, base, ts, initial, &closed, t_close, 1000);
    let vscale = p.omega0().max(1.0);
    let mut err = 0.0f64;
    for (a, b) in xs.iter().zip(&reference) {
        let s = &a.s.state;
        err = err
            .max((s.x1 - b[0]).abs())
            .max((s.v1 - b[1]).abs() / vscale)
            .max((s.x2 - b[2]).abs());
    }
    let switches = closed.windows(2).filter(|w| w[0] != w[1]).count();
    (err, switches)
}

#[test]
fn psss_agrees_with_rk4_in_both_loops() {
    // Table 6.2 at η_d = 1 and 0.5 (Δk/Δd up to 79/s), η_s = 100 with T_s off the grid so
    // that τ, the end of the shock and the open loop's switch, falls inside a period.
    for eta_d in [1.0, 0.5] {
        let w0 = omega0(eta_d);
        let ts = ts_of(100.0, w0) * (1.0 + 1e-3 * std::f64::consts::SQRT_2);
        assert!((TAU / ts).fract() > 0.01, "τ inside a period");
        let p = Psss::table_6_2(M1, M1 * w0 * w0);
        let base = BaseMotion::versine(X_HAT0, TAU);
        let samples = (3.0 * TAU / ts) as u64;
        let initial = PsssState {
            x1: 0.0,
            v1: 0.0,
            y: 0.1,
        };
        let (e_open, _) = max_error(&p, &base, Law::Open { t_close: TAU }, ts, initial, samples);
        let (e_closed, switches) = max_error(&p, &base, Law::Closed, ts, initial, samples);
        println!(
            "eta_d = {eta_d}: max |engine − RK4| open {e_open:.2e}, closed {e_closed:.2e} ({switches} switches)"
        );
        assert!(switches > 4, "the closed loop switches");
        // RK4 at h = T_s/1000 (h Δk/Δd ≤ 4e-4) is accurate to ~1e-13; 1e-8 is the brief's bound.
        assert!(e_open < 1e-8 && e_closed < 1e-8, "{e_open} {e_closed}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]
    #[test]
    fn any_psss_run_agrees_with_rk4(
        w0 in 0.5f64..8.0,
        kappa in 0.05f64..0.95,
        delta_d in 0.3f64..3.0,
        amp in 0.1f64..2.0,
        tau in 0.3f64..3.0,
        versine in any::<bool>(),
        phase in -3.0f64..3.0,
        x1 in -1.0f64..1.0,
        v1 in -1.0f64..1.0,
        y in -1.0f64..1.0,
        open in any::<bool>(),
        t_close in 0.0f64..2.0,
    ) {
        let p = Psss { m1: 1.0, k: w0 * w0, kappa, delta_d };
        let base = if versine {
            BaseMotion::versine(amp, tau)
        } else {
            BaseMotion {
                offset: 0.0,
                harmonics: vec![Harmonic { amplitude: amp, omega: TWO_PI / tau, phase }],
                t_off: f64::INFINITY,
                table: None,
            }
        };
        // 120 periods over 2τ, τ inside period 60 (not on the grid).
        let ts = 2.0 * tau / 119.63;
        let law = if open {
            Law::Open { t_close: t_close * tau }
        } else {
            Law::Closed
        };
        let x0 = base.displacement(0.0);
        let initial = PsssState { x1: x1 + x0, v1, y };
        let (e, _) = max_error(&p, &base, law, ts, initial, 119);
        // h Δk/Δd ≤ 0.05 · 64 · 0.95/0.3 / 1000 ≈ 1e-2: RK4 to ~1e-11 over 120 periods.
        prop_assert!(e < 1e-8, "error {}", e);
    }
}

#[test]
fn closed_loop_decides_on_the_relative_displacement() {
    // Base x0 = sin 2t: at t = 0, x0 = 0 and ẋ0 = 2 m/s. With x1 = 0.1 m, ẋ1 = 0.5 m/s the
    // absolute x1 ẋ1 = 0.05 > 0 would close s; the relative z ż = 0.1 · (0.5 − 2) < 0 opens
    // it. With x1 = −0.1 m the absolute x1 ẋ1 < 0 would open s; z ż = 0.15 > 0 closes it.
    let p = Psss::table_6_2(1.0, 1.0);
    let first = |x1: f64, v1: f64| {
        let e = PsssEngine::new(
            p.clone(),
            BaseMotion::harmonic(1.0, 2.0),
            0.01,
            PsssState { x1, v1, y: 0.0 },
            false,
        )
        .expect("valid");
        PsssClosedLoop.decide(&e.observe())
    };
    let d = first(0.1, 0.5);
    assert!(d.state == SwitchState::K2 && p.k_eff(false) == 0.5, "{d:?}");
    let d = first(-0.1, 0.5);
    assert!(d.state == SwitchState::K1 && p.k_eff(true) == 1.0, "{d:?}");
    // Without base motion the two readings agree.
    assert!(PsssClosedLoop::stiff(0.1, 0.5) && !PsssClosedLoop::stiff(0.1, -0.5));
}

#[test]
fn energy_is_conserved_open_and_booked_closed() {
    // E = ½ m1 ẋ1² + ½ (k − Δk) z² + ½ Δk y². Open loop: no damper acts once s is closed,
    // and after τ the base rests, so E is constant after τ. Closed loop: E − E0 = W_base − Q
    // with Q the damper's heat. T_s off the grid so that τ falls inside a period.
    let w0 = omega0(1.0);
    let ts = ts_of(100.0, w0) * 1.0007;
    let p = Psss::table_6_2(M1, M1 * w0 * w0);
    let base = BaseMotion::versine(X_HAT0, TAU);
    let open = engine_samples(
        &p,
        &base,
        Law::Open { t_close: TAU },
        ts,
        PsssState::default(),
        true,
        4000,
    );
    let after: Vec<&Sample> = open.iter().map(|a| &a.s).filter(|s| s.t > TAU).collect();
    let e1 = after[0].mechanical_energy();
    let drift = after
        .iter()
        .map(|s| (s.mechanical_energy() - e1).abs())
        .fold(0.0, f64::max);
    println!(
        "open loop: E after τ = {e1:.6} J, drift over {} samples {drift:.2e} J",
        after.len()
    );
    // Undamped, symplectic free block: rounding only.
    assert!(drift < 1e-12 * e1, "{drift}");
    assert!(e1 > 0.1, "the shock left energy");
    // From rest with y = 0 the released spring never deforms: no heat.
    assert_eq!(open.last().expect("samples").s.books.viscous, 0.0);

    let closed = engine_samples(
        &p,
        &base,
        Law::Closed,
        ts,
        PsssState {
            x1: 0.0,
            v1: 0.0,
            y: 0.2,
        },
        true,
        4000,
    );
    let e0 = closed[0].s.mechanical_energy();
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    for At { s, .. } in &closed {
        let b = s.books;
        scale = scale.max(b.work_base.abs()).max(s.mechanical_energy());
        worst = worst.max((s.mechanical_energy() - e0 - (b.work_base - b.viscous)).abs());
    }
    let last = &closed.last().expect("samples").s;
    println!(
        "closed loop: balance residual {worst:.2e} J of {scale:.3} J; W_base = {:.4} J, heat {:.4} J, E end {:.3e} J",
        last.books.work_base,
        last.books.viscous,
        last.mechanical_energy()
    );
    // Exact quadratic forms: rounding only; 1e-10 relative is the brief's bound.
    assert!(worst < 1e-10 * scale, "{worst}");
    assert!(last.books.viscous > 0.1, "the damper dissipates");
}

#[test]
fn sec_6_3_2_psss_against_the_4s_and_the_pds() {
    let systems = [
        ("PDS D=0", PDS0),
        ("PDS D=1", PDS1),
        ("PSSS open", PSSS_OPEN),
        ("PSSS closed", PSSS_CLOSED),
        ("4S g=0", S4_G0),
        ("4S g=-0.5", S4_G05),
    ];
    let (x, r) = criteria_table(&systems);
    // Measured (η_s = 1000; rows η_d = 4, 1, 0.5; x_S,max/x̂0 | x_R,max/x̂0):
    //   PDS D=0      0.7542 1.7051 1.3333 | 0.7542 1.5708 0.0000
    //   PDS D=1      0.7715 1.0838 1.0667 | 0.0000 0.0000 0.0000
    //   PSSS open    0.5006 1.5992 1.5992 | 0.3571 0.9303 0.4987
    //   PSSS closed  0.8308 1.5409 1.3237 | 0.0207 0.0053 0.0015
    //   4S γ=0       0.7542 1.7051 1.3333 | 0.0012 0.0016 0.0003
    //   4S γ=−0.5    0.0507 0.3765 0.5145 | 0.0020 0.0005 0.0007
    // The margins of every comparison below are ≥ 3 %, far beyond the sampling error of a
    // maximum at η_s = 1000 (1 − cos(π/1000) ≈ 5e-6 relative).
    let (open, closed, s4) = (2, 3, 4);
    // Fig. 6.4(a): both PSSS isolate under the supercritical shock ...
    assert!(x[0][open] < 1.0 && x[0][closed] < 1.0, "{:?}", x[0]);
    // ... and amplify at resonant and subcritical excitation (Fig. 6.4(c), (e)).
    for row in &x[1..] {
        assert!(row[open] > 1.0 && row[closed] > 1.0, "{row:?}");
    }
    // "The open-loop controlled PSSS-SIS has a better shock isolation performance at a
    // supercritical excitation due to a lower stiffness".
    assert!(
        x[0][open] < x[0][s4] && x[0][open] < x[0][closed],
        "{:?}",
        x[0]
    );
    // "4S-SIS shows a faster vibration reduction in the residual vibration phase than the
    // closed-loop controlled PSSS-SIS", at every η_d.
    for row in &r {
        assert!(row[s4] < row[closed], "{row:?}");
    }
    // "[The open-loop PSSS] lacks a residual vibration reduction": its x_R,max is at least
    // ten times that of the closed-loop PSSS and of the 4S ...
    for row in &r {
        assert!(row[open] > 10.0 * row[closed].max(row[s4]), "{row:?}");
    }
    // ... because it keeps the energy of the shock: after τ (x0 = 0, y = 0) it oscillates
    // freely with ω0 about κ x1(τ), x_R,max = √(((1 − κ) x1(τ))² + (ẋ1(τ)/ω0)²), with
    // x1(τ), ẋ1(τ) the closed form of the undamped k − Δk under Eq. 6.6 (as in shock.rs).
    // During the shock the same closed form gives x_S,max at η_d = 1 and 0.5, whose window
    // ends at τ: 1.59921 at both (measured 1.5992 twice).
    for (i, eta_d) in [4.0, 1.0, 0.5].into_iter().enumerate() {
        let w0 = omega0(eta_d);
        let kappa = 0.5;
        let w1 = w0 * (1.0f64 - kappa).sqrt();
        let om = TWO_PI / TAU;
        let a = 0.5 * X_HAT0 - 0.5 * X_HAT0 * w1 * w1 / (w1 * w1 - om * om);
        let (x_tau, v_tau) = (a * (1.0 - (w1 * TAU).cos()), a * w1 * (w1 * TAU).sin());
        let amplitude = ((1.0 - kappa) * x_tau).hypot(v_tau / w0) / X_HAT0;
        println!("eta_d = {eta_d}: open PSSS residual amplitude {amplitude:.5}");
        assert!(
            (r[i][open] - amplitude).abs() < 1e-4 * amplitude,
            "{} vs {amplitude}",
            r[i][open]
        );
        if eta_d <= 1.0 {
            let peak = (0..=200_000)
                .map(|n| {
                    let t = TAU * n as f64 / 200_000.0;
                    let x = 0.5 * X_HAT0 * (1.0 - (w1 * t).cos())
                        + (a - 0.5 * X_HAT0) * ((om * t).cos() - (w1 * t).cos());
                    x.abs()
                })
                .fold(0.0, f64::max)
                / X_HAT0;
            // The engine samples T0/1000 apart: its maximum is low by at most ½ |ẍ1| h²,
            // below 1e-4 here.
            assert!((x[i][open] - peak).abs() < 1e-4, "{} vs {peak}", x[i][open]);
        }
    }
}
