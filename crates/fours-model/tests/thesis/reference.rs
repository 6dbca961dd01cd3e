//! The exact engine against an independent RK4 integration of the hybrid model
//! (Eq. 2.7–2.9 with the reduced-rig clutch semantics of Sec. 4.2), written from the
//! equations and sharing no code with the engine.

use fours_model::{
    simulate, Decision, Disturbance, ExactEngine, Fixed, Harmonic, Pid, Plant, Sample, State, Step,
    SwitchState, SwitchingLaw, SwitchingSurface, VelocityZeroCrossing,
};
use proptest::prelude::*;
use std::f64::consts::TAU;

const SAMPLES: usize = 1000;
/// RK4 steps per sampling period (per piece when a step of F splits the period).
const SUBSTEPS: usize = 1000;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    K1,
    K2,
    Both,
}

#[derive(Clone, Copy, Debug)]
enum LawKind {
    Velocity,
    Surface {
        lambda: f64,
    },
    Pid {
        kp: f64,
        ki: f64,
        kd: f64,
        x_ref: f64,
    },
    Fixed(Mode),
}

#[derive(Clone, Debug)]
struct Case {
    m1: f64,
    m2: f64,
    k1: f64,
    k2: f64,
    d1: f64,
    d2: f64,
    /// Harmonic F̂ sin(Ω t + φ).
    f_hat: f64,
    omega: f64,
    phase: f64,
    /// Step F0 from t_on.
    f0: f64,
    t_on: f64,
    ts: f64,
    x1: f64,
    v1: f64,
    x2: f64,
    law: LawKind,
}

/// The reference: state (x1, v1, x2), the mode held over each sampling period.
struct Reference<'a> {
    c: &'a Case,
    mode: Mode,
    y: [f64; 3],
    integral: f64,
}

impl Reference<'_> {
    fn force(&self, t: f64, step_on: bool) -> f64 {
        let step = if step_on { self.c.f0 } else { 0.0 };
        step + self.c.f_hat * (self.c.omega * t + self.c.phase).sin()
    }

    /// ẏ of the active subsystem: K1 holds x2 (Eq. 2.7), K2 holds u1 = x1 − x2 and moves
    /// m1 + m2 (Eq. 2.8, 4.11), Both is the series spring with a massless joint (Eq. 2.9).
    fn deriv(&self, t: f64, y: [f64; 3], step_on: bool) -> [f64; 3] {
        let c = self.c;
        let [x1, v, x2] = y;
        let f = self.force(t, step_on);
        match self.mode {
            Mode::K1 => [v, (f - c.k1 * (x1 - x2) - c.d1 * v) / c.m1, 0.0],
            Mode::K2 => [v, (f - c.k2 * x2 - c.d2 * v) / (c.m1 + c.m2), v],
            Mode::Both => {
                let ks = c.k1 * c.k2 / (c.k1 + c.k2);
                [v, (f - ks * x1 - c.d1 * v) / c.m1, c.k1 / (c.k1 + c.k2) * v]
            }
        }
    }

    fn rk4(&mut self, t0: f64, t1: f64, step_on: bool) {
        let h = (t1 - t0) / SUBSTEPS as f64;
        let add =
            |y: [f64; 3], k: [f64; 3], a: f64| [y[0] + a * k[0], y[1] + a * k[1], y[2] + a * k[2]];
        for i in 0..SUBSTEPS {
            let t = t0 + i as f64 * h;
            let y = self.y;
            let k1 = self.deriv(t, y, step_on);
            let k2 = self.deriv(t + h / 2.0, add(y, k1, h / 2.0), step_on);
            let k3 = self.deriv(t + h / 2.0, add(y, k2, h / 2.0), step_on);
            let k4 = self.deriv(t + h, add(y, k3, h), step_on);
            for j in 0..3 {
                self.y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
        }
    }

    /// The law on the sampled state: (mode, decision variable, its scale).
    fn decide(&mut self) -> (Mode, f64, f64) {
        let [x1, v, _] = self.y;
        let sign = |s: f64| if s >= 0.0 { Mode::K1 } else { Mode::K2 };
        match self.c.law {
            LawKind::Velocity => (sign(v), v, 1.0 + v.abs()),
            LawKind::Surface { lambda } => {
                let s = v + lambda * x1;
                (sign(s), s, 1.0 + v.abs() + (lambda * x1).abs())
            }
            LawKind::Pid { kp, ki, kd, x_ref } => {
                // Kd alone must reduce to Eq. 2.38, so [1, 0] for f ≤ 0 (see law.rs).
                let e = x_ref - x1;
                let f = kp * e + ki * self.integral - kd * v;
                let scale = 1.0 + (kp * e).abs() + (ki * self.integral).abs() + (kd * v).abs();
                self.integral += e * self.c.ts;
                (if f <= 0.0 { Mode::K1 } else { Mode::K2 }, f, scale)
            }
            LawKind::Fixed(m) => (m, f64::INFINITY, 1.0),
        }
    }

    /// The clutch events at a sampling instant.
    fn switch_to(&mut self, to: Mode) {
        let c = self.c;
        let a = c.k1 / (c.k1 + c.k2);
        match (self.mode, to) {
            // The shaft at rest is picked up: momentum is conserved, energy is not.
            (Mode::K1, Mode::K2) => self.y[1] *= c.m1 / (c.m1 + c.m2),
            (Mode::Both, Mode::K2) => {
                let v = self.y[1];
                self.y[1] = (c.m1 * v + c.m2 * a * v) / (c.m1 + c.m2);
            }
            _ => {}
        }
        if to == Mode::Both && self.mode != Mode::Both {
            // The massless joint snaps to the series equilibrium k1 u1 = k2 u2.
            self.y[2] = a * self.y[0];
        }
        self.mode = to;
    }

    /// One sampling period from t_n, split where the step of F switches on.
    fn period(&mut self, n: usize) {
        let t0 = n as f64 * self.c.ts;
        let t1 = t0 + self.c.ts;
        let t_on = self.c.t_on;
        if t_on > t0 && t_on < t1 {
            self.rk4(t0, t_on, false);
            self.rk4(t_on, t1, true);
        } else {
            self.rk4(t0, t1, t0 >= t_on);
        }
    }
}

fn mode_of(s: SwitchState) -> Mode {
    match s {
        SwitchState::K1 => Mode::K1,
        SwitchState::K2 => Mode::K2,
        SwitchState::Both => Mode::Both,
    }
}

fn engine_run(c: &Case) -> Vec<(Sample, Decision)> {
    let plant = Plant {
        m1: c.m1,
        m2: c.m2,
        k1: c.k1,
        k2: c.k2,
        d1: c.d1,
        d2: c.d2,
        coulomb1: 0.0,
        coulomb2: 0.0,
    };
    let disturbance = Disturbance {
        step: Some(Step {
            amplitude: c.f0,
            t_on: c.t_on,
        }),
        harmonics: vec![Harmonic {
            amplitude: c.f_hat,
            omega: c.omega,
            phase: c.phase,
        }],
        table: None,
    };
    let init = State {
        x1: c.x1,
        v1: c.v1,
        x2: c.x2,
    };
    let mut law: Box<dyn SwitchingLaw> = match c.law {
        LawKind::Velocity => Box::new(VelocityZeroCrossing),
        LawKind::Surface { lambda } => Box::new(SwitchingSurface { lambda }),
        LawKind::Pid { kp, ki, kd, x_ref } => Box::new(Pid::new(kp, ki, kd, x_ref, c.ts)),
        LawKind::Fixed(m) => Box::new(Fixed(match m {
            Mode::K1 => SwitchState::K1,
            Mode::K2 => SwitchState::K2,
            Mode::Both => SwitchState::Both,
        })),
    };
    let mut e = ExactEngine::new(plant, disturbance, c.ts, init, false).expect("valid case");
    let mut out = Vec::with_capacity(SAMPLES + 1);
    simulate(&mut e, law.as_mut(), SAMPLES as u64, |s, d| {
        out.push((*s, *d));
        true
    })
    .expect("finite run");
    out
}

fn law_strategy() -> impl Strategy<Value = LawKind> {
    prop_oneof![
        Just(LawKind::Velocity),
        (0.1..3.0f64).prop_map(|lambda| LawKind::Surface { lambda }),
        (0.0..3.0f64, 0.0..0.5f64, 0.2..2.0f64, -0.5..0.5f64)
            .prop_map(|(kp, ki, kd, x_ref)| LawKind::Pid { kp, ki, kd, x_ref }),
        prop_oneof![Just(Mode::K1), Just(Mode::K2), Just(Mode::Both)].prop_map(LawKind::Fixed),
    ]
}

fn case_strategy() -> impl Strategy<Value = Case> {
    let masses = (0.1..5.0f64, prop_oneof![Just(0.0), 0.0..2.0f64]);
    let springs = (0.1..5.0f64, 0.1..5.0f64, 0.0..0.5f64, 0.0..0.5f64);
    // Ω relative to ω0, phase, step level, t_on in sampling periods (also exactly on the
    // sampling grid, where it must act from that sample on), η_s.
    let forcing = (
        -2.0..2.0f64,
        0.1..5.0f64,
        0.0..TAU,
        -2.0..2.0f64,
        prop_oneof![0.0..1000.0f64, (0..1000u32).prop_map(f64::from)],
        20.0..200.0f64,
    );
    let init = (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64);
    (masses, springs, forcing, init, law_strategy()).prop_map(
        |(
            (m1, m2),
            (k1, k2, z1, z2),
            (f_hat, eta_d, phase, f0, n_on, eta_s),
            (x1, v1, x2),
            law,
        )| {
            let w01 = (k1 / m1).sqrt();
            let w02 = (k2 / (m1 + m2)).sqrt();
            let omega = eta_d * w01;
            // η_s relative to the fastest frequency in play, so no substep is coarse.
            let ts = TAU / (eta_s * w01.max(w02).max(omega));
            Case {
                m1,
                m2,
                k1,
                k2,
                d1: 2.0 * z1 * (k1 * m1).sqrt(),
                d2: 2.0 * z2 * (k2 * (m1 + m2)).sqrt(),
                f_hat,
                omega,
                phase,
                f0,
                t_on: n_on * ts,
                ts,
                x1,
                v1,
                x2,
                law: match law {
                    LawKind::Surface { lambda } => LawKind::Surface {
                        lambda: lambda * w01,
                    },
                    other => other,
                },
            }
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn exact_engine_agrees_with_independent_rk4(c in case_strategy()) {
        let engine = engine_run(&c);
        let mut r = Reference { c: &c, mode: Mode::K1, y: [c.x1, c.v1, c.x2], integral: 0.0 };
        let (x_scale, v_scale) = engine.iter().fold((1.0f64, 1.0f64), |(a, b), (s, _)| {
            (a.max(s.state.x1.abs()).max(s.state.x2.abs()), b.max(s.state.v1.abs()))
        });
        let mut compared = 0;
        for (n, (s, d)) in engine.iter().enumerate() {
            // 1e-8 absolute at unit scale, relative once the 4S has stored more.
            let (ex, ev) = (1e-8 * x_scale, 1e-8 * v_scale);
            prop_assert!((s.state.x1 - r.y[0]).abs() <= ex, "n={} x1 {} vs {}", n, s.state.x1, r.y[0]);
            prop_assert!((s.state.v1 - r.y[1]).abs() <= ev, "n={} v1 {} vs {}", n, s.state.v1, r.y[1]);
            prop_assert!((s.state.x2 - r.y[2]).abs() <= ex, "n={} x2 {} vs {}", n, s.state.x2, r.y[2]);
            compared = n;
            if n == SAMPLES {
                break;
            }
            let (mode, var, scale) = r.decide();
            // Within ~1e-7 of the switching surface the two integrations, each right to
            // ~1e-12, may legitimately branch apart: stop comparing there.
            if n > 0 && var.abs() < 1e-7 * scale {
                break;
            }
            prop_assert_eq!(mode, mode_of(d.state), "n={} decision variable {} vs {}", n, var, d.variable);
            r.switch_to(mode);
            r.period(n);
        }
        // A case that branches off within its first 100 samples says little: draw another. A
        // tie comes early by chance: in the case kept in proptest-regressions/, a velocity zero
        // crossing lands on the 50th sampling instant (v1 = -1.8e-9). None in 2000 other cases.
        prop_assume!(compared >= 100 || compared == SAMPLES, "only {} samples compared", compared);
    }
}

/// A step of F switched on exactly at a sampling instant t_n (n ≥ 1) must act from t_n
/// on, as Disturbance::step_level says (on from t_on inclusive).
#[test]
fn step_on_a_sampling_instant_acts_from_that_instant() {
    let ts = 0.01;
    let t_on = 100.0 * ts; // the sampling instant t_100, exactly representable as n·T_s
    assert_eq!(t_on, 100.0 * ts);
    let mut e = ExactEngine::new(
        Plant::ideal(1.0, 1.0),
        Disturbance::step(1.0, t_on),
        ts,
        State::default(),
        false,
    )
    .unwrap();
    let mut x1_at = vec![];
    simulate(&mut e, &mut Fixed(SwitchState::K1), 300, |s, _| {
        x1_at.push((s.t, s.state.x1, s.force));
        true
    })
    .unwrap();
    // x1 = F0/k (1 − cos ω0 (t − t_on)) after the step: 1 − cos 2 at t = 3 s.
    let (t, x1, force) = x1_at[300];
    let expected = 1.0 - (t - t_on).cos();
    println!("t = {t}: x1 = {x1:.6e}, F = {force}, expected x1 = {expected:.6}");
    assert!(
        (x1 - expected).abs() < 1e-9,
        "x1({t}) = {x1}, expected {expected}; F = {force}"
    );
}
