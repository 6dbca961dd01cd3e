//! Chapter 6: base excitation and shock isolation (Eq. 6.1–6.10, Tables 6.2–6.3,
//! Fig. 6.6–6.7), with independent checks of the base-excitation engine (a closed form and
//! an RK4 of Eq. 6.1–6.3).

use super::ts_of;
use fours_model::analysis::shock::{ShockCriteria, RESIDUAL_PERIOD};
use fours_model::{
    simulate, BaseMotion, Decision, Disturbance, ExactEngine, Fixed, Harmonic, Observation, Pid,
    Plant, Psss, PsssClosedLoop, PsssEngine, PsssOpenLoop, PsssState, Sample, State, SwitchState,
    SwitchingLaw,
};
use proptest::prelude::*;
use std::f64::consts::TAU as TWO_PI;

/// Table 6.2: x̂0 = 1 m, τ = 1 s, m1 = 1 kg.
pub(super) const X_HAT0: f64 = 1.0;
pub(super) const TAU: f64 = 1.0;
pub(super) const M1: f64 = 1.0;

/// Runs the exact engine with a base motion and hands every sample to `f`.
#[allow(clippy::too_many_arguments)]
fn run_base(
    plant: Plant,
    base: BaseMotion,
    ts: f64,
    initial: State,
    track_energy: bool,
    law: &mut dyn SwitchingLaw,
    samples: u64,
    mut f: impl FnMut(&Sample, &Decision),
) {
    let mut e = ExactEngine::with_base(
        plant,
        Disturbance::none(),
        Some(base),
        ts,
        initial,
        track_energy,
    )
    .expect("valid parameters");
    simulate(&mut e, law, samples, |s, d| {
        f(s, d);
        true
    })
    .expect("run stays finite");
}

/// ω0 at constant τ: τ/T0 = 1/η_d (Eq. 6.7), so T0 = η_d τ and k = m1 (2π/(η_d τ))².
pub(super) fn omega0(eta_d: f64) -> f64 {
    TWO_PI / (eta_d * TAU)
}

#[derive(Copy, Clone, Debug)]
pub(super) enum Sis {
    /// Passive damped system: spring k, viscous d = 2 D √(k m1) on ẋ1 − ẋ0.
    Pds { d: f64 },
    /// 4S-SIS with the PID law of Table 6.2 and the pre-storage γ = x2(0)/x̂0 (Eq. 6.8).
    FourS { gamma: f64, eta_s: f64 },
    /// PSSS of Table 6.2 (κ = 0.5, Δd = 1), open loop (s closes at τ) or closed loop (Eq. 2.4
    /// sampled at η_s = 1000), from rest with the switched spring relaxed.
    Psss { open: bool },
}

/// The criteria of Eq. 6.9 and 6.10 for one system under the versine shock of Eq. 6.6.
/// `residual` extends the run to the end of the window of Eq. 6.10.
pub(super) fn criteria(sis: Sis, eta_d: f64, residual: bool) -> ShockCriteria {
    let w0 = omega0(eta_d);
    let k = M1 * w0 * w0;
    let mut c = ShockCriteria::new(X_HAT0, TAU, eta_d * TAU, RESIDUAL_PERIOD);
    let end = if residual { c.end() } else { c.shock_end() };
    let (plant, ts, initial, mut law): (Plant, f64, State, Box<dyn SwitchingLaw>) = match sis {
        Sis::Psss { open } => {
            let ts = ts_of(1000.0, w0);
            let mut law: Box<dyn SwitchingLaw> = if open {
                Box::new(PsssOpenLoop { t_close: TAU })
            } else {
                Box::new(PsssClosedLoop)
            };
            let mut e = PsssEngine::new(
                Psss::table_6_2(M1, k),
                BaseMotion::versine(X_HAT0, TAU),
                ts,
                PsssState::default(),
                false,
            )
            .expect("valid parameters");
            simulate(&mut e, &mut *law, (end / ts).ceil() as u64 + 1, |s, _| {
                c.push(s.t, s.state.x1);
                true
            })
            .expect("run stays finite");
            return c;
        }
        Sis::Pds { d } => (
            Plant::ideal(M1, k).with_damping_ratios(d, d),
            // The passive system is not sampled: T_s only sets the resolution of the maxima.
            ts_of(1000.0, w0),
            State::default(),
            Box::new(Fixed(SwitchState::K1)),
        ),
        Sis::FourS { gamma, eta_s } => {
            let ts = ts_of(eta_s, w0);
            (
                Plant::ideal(M1, k),
                ts,
                State {
                    x1: 0.0,
                    v1: 0.0,
                    x2: gamma * X_HAT0,
                },
                Box::new(Pid::new(1.0, 0.05, 1.0, 0.0, ts)),
            )
        }
    };
    let samples = (end / ts).ceil() as u64 + 1;
    run_base(
        plant,
        BaseMotion::versine(X_HAT0, TAU),
        ts,
        initial,
        false,
        law.as_mut(),
        samples,
        |s, _| c.push(s.t, s.state.x1),
    );
    c
}

pub(super) const PDS0: Sis = Sis::Pds { d: 0.0 };
pub(super) const PDS1: Sis = Sis::Pds { d: 1.0 };
pub(super) const S4_G0: Sis = Sis::FourS {
    gamma: 0.0,
    eta_s: 1000.0,
};
pub(super) const S4_G05: Sis = Sis::FourS {
    gamma: -0.5,
    eta_s: 1000.0,
};
pub(super) const PSSS_OPEN: Sis = Sis::Psss { open: true };
pub(super) const PSSS_CLOSED: Sis = Sis::Psss { open: false };

/// x_S,max/x̂0 and x_R,max/x̂0 (n = 10) of each system (columns) at η_d = 4, 1, 0.5 (rows).
pub(super) fn criteria_table<const N: usize>(
    systems: &[(&str, Sis); N],
) -> ([[f64; N]; 3], [[f64; N]; 3]) {
    let mut x = [[0.0; N]; 3];
    let mut r = [[0.0; N]; 3];
    for (i, eta_d) in [4.0, 1.0, 0.5].into_iter().enumerate() {
        for (j, (name, sis)) in systems.iter().enumerate() {
            let c = criteria(*sis, eta_d, true);
            x[i][j] = c.shock_ratio();
            r[i][j] = c.residual_ratio();
            println!(
                "eta_d = {eta_d}: {name:12} x_S,max/x0 = {:.4}  x_R,max/x0 (n = 10) = {:.4}",
                x[i][j], r[i][j]
            );
        }
    }
    (x, r)
}

#[test]
fn table_6_3_isolation_only_under_supercritical_shock_without_pre_storage() {
    let systems = [
        ("PDS D=0", PDS0),
        ("PDS D=1", PDS1),
        ("4S g=0", S4_G0),
        ("4S g=-0.5", S4_G05),
    ];
    let (x, _) = criteria_table(&systems);
    // Sec. 6.3.2, Fig. 6.4(a): at η_d = 4 the three systems isolate. The margins are far
    // beyond the sampling error of a maximum at η_s = 1000 (~1e-5 relative).
    for j in 0..3 {
        assert!(x[0][j] < 1.0, "{}: {}", systems[j].0, x[0][j]);
    }
    // Fig. 6.4(c), (e): amplification at η_d = 1 and 0.5 for the 4S without pre-storage and
    // the undamped PDS.
    for (i, row) in x.iter().enumerate().skip(1) {
        for j in [0, 2] {
            assert!(row[j] > 1.0, "{} at row {i}: {}", systems[j].0, row[j]);
        }
    }
}

#[test]
fn fig_6_6_pre_stored_4s_isolates_over_the_whole_spectrum() {
    let points = 120;
    let (lo, hi): (f64, f64) = (0.05, 20.0);
    let mut worst_4s = (0.0f64, 0.0);
    let mut worst_pds = (0.0f64, 0.0);
    let mut rows = vec![];
    for i in 0..points {
        let tau_t0 = lo * (hi / lo).powf(i as f64 / (points - 1) as f64);
        let eta_d = 1.0 / tau_t0;
        let s4 = criteria(S4_G05, eta_d, false).shock_ratio();
        let pds = criteria(PDS1, eta_d, false).shock_ratio();
        let psss = [PSSS_OPEN, PSSS_CLOSED].map(|p| criteria(p, eta_d, false).shock_ratio());
        if s4 > worst_4s.0 {
            worst_4s = (s4, tau_t0);
        }
        if pds > worst_pds.0 && eta_d < 1.0 {
            worst_pds = (pds, tau_t0);
        }
        rows.push((tau_t0, s4, pds, psss));
    }
    for (t, s4, pds, [po, pc]) in rows.iter().step_by(10) {
        println!(
            "tau/T0 = {t:8.4}: 4S(g=-0.5) {s4:.4}  PDS(D=1) {pds:.4}  PSSS open {po:.4} closed {pc:.4}"
        );
    }
    println!(
        "max 4S {:.4} at tau/T0 = {:.3}; max PDS(D=1) below eta_d = 1: {:.4} at tau/T0 = {:.3}",
        worst_4s.0, worst_4s.1, worst_pds.0, worst_pds.1
    );
    // Sec. 6.3.3: the pre-stored 4S isolates at every point (x_S,max/x̂0 < 1) ...
    assert!(worst_4s.0 < 1.0, "4S: {worst_4s:?}");
    // ... while the critically damped PDS does not in the low-frequency region (η_d < 1).
    assert!(worst_pds.0 > 1.0, "PDS: {worst_pds:?}");
}

#[test]
fn fig_6_7_sampling_frequency_minimum_in_shock_and_monotone_residual() {
    let eta_d = TWO_PI;
    let at = |eta_s: f64| criteria(Sis::FourS { gamma: -0.5, eta_s }, eta_d, true);
    let mut xs = vec![];
    for eta_s in [
        10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 100.0, 200.0, 500.0, 1000.0,
    ] {
        let c = at(eta_s);
        println!(
            "eta_s = {eta_s:6}: x_S,max/x0 = {:.4}  x_R,max/x0 = {:.5}  (peak {:.5})",
            c.shock_ratio(),
            c.residual_ratio(),
            c.residual_peak_ratio()
        );
        xs.push((eta_s, c.shock_ratio(), c.residual_ratio()));
    }
    let get = |e: f64| *xs.iter().find(|r| r.0 == e).expect("swept");
    let (s10, s50, s100, s1000) = (get(10.0), get(50.0), get(100.0), get(1000.0));
    // Sec. 6.4.1: in the shock phase a minimum of x_S,max near η_s = 50 ...
    assert!(s50.1 < s10.1 && s50.1 < s1000.1, "x_S: {xs:?}");
    // ... and a higher sampling frequency suppresses the residual vibration (Fig. 6.7).
    assert!(s1000.2 < s100.2 && s100.2 < s10.2, "x_R: {xs:?}");
}

/// Replays a recorded decision sequence.
struct Replay(Vec<SwitchState>);
impl SwitchingLaw for Replay {
    fn name(&self) -> &'static str {
        "replay"
    }
    fn decide(&mut self, obs: &Observation) -> Decision {
        Decision::held(self.0[(obs.n as usize).min(self.0.len() - 1)], 0.0)
    }
}

/// RK4 of Eq. 6.1–6.3 in absolute coordinates, m1 ẍ1 + k x1 = F_p + k x0 − d (ẋ1 − ẋ0) with
/// F_p = k u_held, for the decisions `cmd[n]` held over [t_n, t_{n+1}); each period is split
/// at the base motion's switch-off. Returns (x1, ẋ1, x2) at every t_n.
fn rk4_reference(
    plant: &Plant,
    base: &BaseMotion,
    ts: f64,
    initial: State,
    cmd: &[SwitchState],
    substeps: usize,
) -> Vec<[f64; 3]> {
    let (mut x1, mut v1) = (initial.x1, initial.v1);
    // u2 while S = [1, 0], u1 while S = [0, 1].
    let mut held = initial.x2 - base.displacement(0.0);
    let mut s = SwitchState::K1;
    let mut out = vec![[x1, v1, initial.x2]];
    for (n, &c) in cmd.iter().enumerate() {
        let t0 = n as f64 * ts;
        let t1 = (n + 1) as f64 * ts;
        if c != s {
            let x0 = base.displacement(t0);
            held = match (s, c) {
                (SwitchState::K1, SwitchState::K2) => x1 - (x0 + held), // u1 = x1 − x2
                (SwitchState::K2, SwitchState::K1) => (x1 - held) - x0, // u2 = x2 − x0
                _ => unreachable!("K1 and K2 only"),
            };
            s = c;
        }
        let (k, d) = match s {
            SwitchState::K1 => (plant.k1, plant.d1),
            _ => (plant.k2, plant.d2),
        };
        let acc = |t: f64, x: f64, v: f64| {
            (-k * x + k * held + k * base.displacement(t) - d * (v - base.velocity(t))) / plant.m1
        };
        let mut cuts = vec![t0];
        if base.t_off > t0 && base.t_off < t1 {
            cuts.push(base.t_off);
        }
        cuts.push(t1);
        for seg in cuts.windows(2) {
            let h = (seg[1] - seg[0]) / substeps as f64;
            for i in 0..substeps {
                let t = seg[0] + i as f64 * h;
                let (k1x, k1v) = (v1, acc(t, x1, v1));
                let (k2x, k2v) = (
                    v1 + 0.5 * h * k1v,
                    acc(t + 0.5 * h, x1 + 0.5 * h * k1x, v1 + 0.5 * h * k1v),
                );
                let (k3x, k3v) = (
                    v1 + 0.5 * h * k2v,
                    acc(t + 0.5 * h, x1 + 0.5 * h * k2x, v1 + 0.5 * h * k2v),
                );
                let (k4x, k4v) = (v1 + h * k3v, acc(t + h, x1 + h * k3x, v1 + h * k3v));
                x1 += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
                v1 += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
            }
        }
        let x2 = match s {
            SwitchState::K1 => base.displacement(t1) + held,
            _ => x1 - held,
        };
        out.push([x1, v1, x2]);
    }
    out
}

/// The engine's samples (x1, ẋ1, x2, x0) and decisions for `law`.
fn engine_run(
    plant: &Plant,
    base: &BaseMotion,
    ts: f64,
    initial: State,
    law: &mut dyn SwitchingLaw,
    samples: u64,
) -> (Vec<[f64; 4]>, Vec<SwitchState>) {
    let (mut xs, mut cmd) = (vec![], vec![]);
    run_base(
        plant.clone(),
        base.clone(),
        ts,
        initial,
        false,
        law,
        samples,
        |s, d| {
            xs.push([s.state.x1, s.state.v1, s.state.x2, s.x0]);
            cmd.push(d.state);
        },
    );
    cmd.pop(); // the decision at t_N is not applied
    (xs, cmd)
}

/// Largest difference between the engine and the RK4 over every sample, velocity scaled by
/// 1/max(1, ω0).
fn max_error(
    plant: &Plant,
    base: &BaseMotion,
    ts: f64,
    initial: State,
    law: &mut dyn SwitchingLaw,
    samples: u64,
) -> f64 {
    let (xs, cmd) = engine_run(plant, base, ts, initial, law, samples);
    let reference = rk4_reference(plant, base, ts, initial, &cmd, 1000);
    let vscale = plant.omega0().max(1.0);
    let mut err = 0.0f64;
    for (n, (a, b)) in xs.iter().zip(&reference).enumerate() {
        assert!(
            (a[3] - base.displacement(n as f64 * ts)).abs() < 1e-12,
            "x0 at n = {n}"
        );
        err = err
            .max((a[0] - b[0]).abs())
            .max((a[1] - b[1]).abs() / vscale)
            .max((a[2] - b[2]).abs());
    }
    err
}

#[test]
fn base_excited_4s_and_pds_agree_with_rk4_of_eq_6_1_to_6_3() {
    // The PID-controlled 4S of Table 6.2 at η_d = 1, γ = −0.5, η_s = 100, with T_s chosen so
    // that τ falls inside a sampling period; and the critically damped PDS.
    let w0 = omega0(1.0);
    let ts = ts_of(100.0, w0) * (1.0 + 1e-3 * std::f64::consts::SQRT_2);
    let base = BaseMotion::versine(X_HAT0, TAU);
    assert!((TAU / ts).fract() > 0.01, "τ inside a period");
    let plant = Plant::ideal(M1, M1 * w0 * w0);
    let initial = State {
        x1: 0.0,
        v1: 0.0,
        x2: -0.5,
    };
    let samples = (3.0 * TAU / ts) as u64;
    let e4s = max_error(
        &plant,
        &base,
        ts,
        initial,
        &mut Pid::new(1.0, 0.05, 1.0, 0.0, ts),
        samples,
    );
    let pds = plant.clone().with_damping_ratios(1.0, 1.0);
    let epds = max_error(
        &pds,
        &base,
        ts,
        State::default(),
        &mut Fixed(SwitchState::K1),
        samples,
    );
    // Harmonic base (Eq. 6.5), Table 6.1 (η_d = 10, k = m1 = 1), damped PDS and 4S.
    let harmonic = BaseMotion::harmonic(X_HAT0, 10.0);
    let ts1 = ts_of(100.0, 1.0);
    let eh = max_error(
        &Plant::ideal(1.0, 1.0).with_damping_ratios(0.3, 0.3),
        &harmonic,
        ts1,
        State::default(),
        &mut Pid::new(1.0, 0.05, 1.0, 0.0, ts1),
        300,
    );
    println!("max |engine − RK4|: 4S {e4s:.2e}, PDS(D=1) {epds:.2e}, harmonic base {eh:.2e}");
    // RK4 with h = T_s/1000 is accurate to ~1e-13 here; 1e-8 is the brief's bound.
    for e in [e4s, epds, eh] {
        assert!(e < 1e-8, "{e}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]
    #[test]
    fn any_switching_sequence_agrees_with_rk4(
        w0 in 0.5f64..8.0,
        k2_ratio in 0.5f64..2.0,
        d1 in 0.0f64..1.5,
        d2 in 0.0f64..1.5,
        amp in 0.1f64..2.0,
        tau in 0.3f64..3.0,
        versine in any::<bool>(),
        phase in -3.0f64..3.0,
        gamma in -1.0f64..1.0,
        v1 in -1.0f64..1.0,
        bits in proptest::collection::vec(any::<bool>(), 120),
    ) {
        let plant = Plant { k2: k2_ratio * w0 * w0, ..Plant::ideal(1.0, w0 * w0) }
            .with_damping_ratios(d1, d2);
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
        // 120 periods over 2τ, with τ inside period 60 (not on the grid).
        let ts = 2.0 * tau / 119.63;
        let cmd: Vec<SwitchState> = bits
            .iter()
            .map(|&b| if b { SwitchState::K1 } else { SwitchState::K2 })
            .collect();
        let initial = State { x1: 0.0, v1, x2: gamma * amp };
        let e = max_error(&plant, &base, ts, initial, &mut Replay(cmd), 119);
        // RK4 at h = T_s/1000 is accurate to ~1e-12 over 120 periods; 1e-8 per the brief.
        prop_assert!(e < 1e-8, "error {}", e);
    }
}

#[test]
fn undamped_pds_follows_the_closed_form_of_the_versine_shock() {
    // m ẍ1 + k x1 = k x0 with x0 of Eq. 6.6 from rest: for t ≤ τ,
    // x1 = x̂0/2 (1 − cos ω t) + A (cos Ω t − cos ω t), A = −x̂0/2 ω²/(ω² − Ω²);
    // for t > τ the free oscillation from (x1(τ), ẋ1(τ)).
    for eta_d in [4.0, 0.5, 0.3] {
        let w = omega0(eta_d);
        let om = TWO_PI / TAU;
        let a = -0.5 * X_HAT0 * w * w / (w * w - om * om);
        let forced =
            |t: f64| 0.5 * X_HAT0 * (1.0 - (w * t).cos()) + a * ((om * t).cos() - (w * t).cos());
        let forced_v = |t: f64| {
            0.5 * X_HAT0 * w * (w * t).sin() + a * (-om * (om * t).sin() + w * (w * t).sin())
        };
        let exact = |t: f64| {
            if t <= TAU {
                forced(t)
            } else {
                let s = t - TAU;
                forced(TAU) * (w * s).cos() + forced_v(TAU) / w * (w * s).sin()
            }
        };
        let ts = ts_of(1000.0, w);
        let c = criteria(PDS0, eta_d, false);
        let mut worst = 0.0f64;
        let mut peak = 0.0f64;
        let samples = (c.shock_end() / ts).ceil() as u64 + 1;
        run_base(
            Plant::ideal(M1, M1 * w * w),
            BaseMotion::versine(X_HAT0, TAU),
            ts,
            State::default(),
            false,
            &mut Fixed(SwitchState::K1),
            samples,
            |s, _| {
                worst = worst.max((s.state.x1 - exact(s.t)).abs());
                if s.t <= c.shock_end() {
                    peak = peak.max(exact(s.t).abs());
                }
            },
        );
        println!(
            "eta_d = {eta_d}: |x1 − closed form| ≤ {worst:.2e}, x_S,max/x0 = {:.5} vs {:.5}",
            c.shock_ratio(),
            peak
        );
        // Exact transitions: rounding only (~1e-13 over ≤ 20 000 samples).
        assert!(worst < 1e-10, "{worst}");
        // The same samples, so the same maximum up to that rounding.
        assert!((c.shock_ratio() - peak / X_HAT0).abs() < 1e-10);
    }
}

#[test]
fn energy_books_balance_under_base_excitation() {
    // E(t) − E(0) = W_F + W_base − ∫ d (ẋ1 − ẋ0)² for the PDS (D = 1) and the 4S
    // (γ = −0.5, PID): the books are Van Loan integrals, E comes from the states.
    let w0 = omega0(1.0);
    let ts = ts_of(100.0, w0) * 1.0007;
    for (plant, initial, mut law) in [
        (
            Plant::ideal(M1, M1 * w0 * w0).with_damping_ratios(1.0, 1.0),
            State::default(),
            Box::new(Fixed(SwitchState::K1)) as Box<dyn SwitchingLaw>,
        ),
        (
            Plant::ideal(M1, M1 * w0 * w0).with_damping_ratios(0.05, 0.05),
            State {
                x1: 0.0,
                v1: 0.0,
                x2: -0.5,
            },
            Box::new(Pid::new(1.0, 0.05, 1.0, 0.0, ts)),
        ),
    ] {
        let mut e0 = None;
        let mut worst = 0.0f64;
        let mut scale = 0.0f64;
        run_base(
            plant,
            BaseMotion::versine(X_HAT0, TAU),
            ts,
            initial,
            true,
            law.as_mut(),
            400,
            |s, _| {
                let e = s.mechanical_energy();
                let e0 = *e0.get_or_insert(e);
                let b = s.books;
                scale = scale.max(b.work_base.abs()).max(e);
                worst = worst.max((e - e0 - (b.work_disturbance + b.work_base - b.viscous)).abs());
            },
        );
        println!("energy balance residual {worst:.2e} J of {scale:.3} J");
        // Exact quadratic forms: rounding only.
        assert!(worst < 1e-10 * scale.max(1.0), "{worst}");
        assert!(scale > 0.1, "the base did work");
    }
}
