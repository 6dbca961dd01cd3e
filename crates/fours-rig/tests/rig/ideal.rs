//! Ideal limit: frictionless, equal springs, tiny J2, ideal instant clutches, ideal motor
//! and sensors reproduce the model crate's ExactEngine on Table 5.1.

use std::sync::{Arc, Mutex};

use fours_model::{
    simulate, Decision, ExactEngine, Observation, PsssOpenLoop, SwitchState, SwitchingLaw,
    SwitchingSurface, VelocityZeroCrossing,
};
use fours_rig::{RigConfig, RigEvent};

/// Plays back the exact engine's decisions on the rig, and asks `shadow` (the same law) what
/// it would decide from the rig's own samples.
struct Replay {
    decisions: Vec<SwitchState>,
    shadow: Box<dyn SwitchingLaw>,
    /// (n, the shadow's state, the rig's sampled θ̇1).
    seen: Arc<Mutex<Vec<(u64, SwitchState, f64)>>>,
}

impl SwitchingLaw for Replay {
    fn name(&self) -> &'static str {
        "replay"
    }
    fn decide(&mut self, obs: &Observation) -> Decision {
        let own = self.shadow.decide(obs);
        self.seen.lock().unwrap().push((obs.n, own.state, obs.v1));
        let state = self.decisions[(obs.n as usize).min(self.decisions.len() - 1)];
        Decision::held(state, own.variable)
    }
}

/// The exact engine's decisions over the ideal Table 5.1 scene, and the sampled θ̇1 it made
/// them from.
fn exact_decisions(law: &mut dyn SwitchingLaw) -> Vec<(SwitchState, f64)> {
    let cfg = RigConfig::ideal_table_5_1();
    let mut engine = ExactEngine::new(
        cfg.lumped_plant(),
        cfg.disturbance.clone(),
        cfg.ts,
        cfg.initial,
        false,
    )
    .unwrap();
    let n = (cfg.duration / cfg.ts).floor() as u64 + 1;
    let mut out = vec![];
    simulate(&mut engine, law, n, |s, d| {
        out.push((d.state, s.state.v1));
        true
    })
    .unwrap();
    out
}

/// An exact-engine sample as compared with the rig's: x1, u1, u2, the switch bits it was
/// reached under, v1.
type ExactSample = (f64, f64, f64, [u8; 2], f64);

fn compare(law: impl Fn() -> Box<dyn SwitchingLaw>, label: &str) {
    let cfg = RigConfig::ideal_table_5_1();
    let plant = cfg.lumped_plant();
    let mut engine =
        ExactEngine::new(plant, cfg.disturbance.clone(), cfg.ts, cfg.initial, false).unwrap();
    let n = (cfg.duration / cfg.ts).floor() as u64;
    let mut exact = vec![];
    let mut prev = [1u8, 0u8];
    simulate(&mut engine, &mut *law(), n, |s, d| {
        exact.push((s.state.x1, s.u1, s.u2, prev, s.state.v1));
        prev = d.state.bits();
        true
    })
    .unwrap();
    let (rig, _, _) = super::run(cfg, law());
    assert!(
        rig.len() >= exact.len(),
        "{} rig samples, {} exact",
        rig.len(),
        exact.len()
    );
    let peak =
        |f: &dyn Fn(&ExactSample) -> f64| exact.iter().map(|e| f(e).abs()).fold(0.0, f64::max);
    let (p1, pu1, pu2) = (peak(&|e| e.0), peak(&|e| e.1), peak(&|e| e.2));
    let mut worst = [0.0f64; 3];
    let mut first = None;
    for (i, (e, r)) in exact.iter().zip(&rig).enumerate() {
        if first.is_none() && (e.3 != r.state.bits()) {
            first = Some((i, e.3, r.state.bits(), e.4, r.omega1));
        }
        worst[0] = worst[0].max((e.0 - r.theta1).abs() / p1);
        worst[1] = worst[1].max((e.1 - r.u1).abs() / pu1);
        worst[2] = worst[2].max((e.2 - r.u2).abs() / pu2);
    }
    eprintln!(
        "ideal limit [{label}]: max error / peak over 20 s: theta1 {:.3} %, u1 {:.3} %, u2 {:.3} % (peaks {p1:.4}, {pu1:.4}, {pu2:.4} rad)",
        100.0 * worst[0], 100.0 * worst[1], 100.0 * worst[2]
    );
    if std::env::var("RIG_DEBUG").is_ok() {
        for (i, (e, r)) in exact.iter().zip(&rig).enumerate().take(60) {
            eprintln!(
                "{i} exact S {:?} v {:.5} u1 {:.5} u2 {:.5} | rig S {:?} v {:.5} u1 {:.5} u2 {:.5}",
                e.3,
                e.4,
                e.1,
                e.2,
                r.state.bits(),
                r.omega1,
                r.u1,
                r.u2
            );
        }
    }
    eprintln!("  first sample where the applied S differs (n, exact S, rig S, exact v1, rig v1): {first:?}");
    for w in worst {
        assert!(w < 0.02, "{label}: {worst:?}");
    }
}

/// The velocity law on Table 5.1, closed loop as issue 3 asks (measured: 0.68 / 1.48 / 0.26
/// % for θ1, u1, u2). That comparison is weaker than it looks: η_s = 100 puts every quarter
/// period on the sampling grid (T0/4 = 25 T_s), so a switch falls where θ̇1(t_n) = 0 to
/// rounding in the exact engine (θ̇1(t_51) = −1.5e-16 rad/s after the switch at n = 26), and
/// which side of 0 it reads is no property of the model; the rig reads it the other way and
/// runs on another switching sequence from n = 51 on. So the rig also plays the exact
/// engine's decisions back and must match within 2 % (measured 0.024 / 0.037 / 0.039 %); and
/// the law, run on the rig's own samples alongside, must decide alike except where the exact
/// θ̇1 is within the rig's sensing error of 0 (measured 7.7e-5 rad/s, 0.004 % of the 1.75
/// rad/s peak; ties at n = 51 and 239 of 710).
#[test]
fn ideal_limit_matches_exact_engine_velocity_law() {
    compare(|| Box::new(VelocityZeroCrossing), "velocity, closed loop");
    let exact = exact_decisions(&mut VelocityZeroCrossing);
    let seen = Arc::new(Mutex::new(vec![]));
    let decisions: Vec<SwitchState> = exact.iter().map(|e| e.0).collect();
    compare(
        || {
            Box::new(Replay {
                decisions: decisions.clone(),
                shadow: Box::new(VelocityZeroCrossing),
                seen: seen.clone(),
            })
        },
        "velocity, exact decisions played back",
    );
    let seen = seen.lock().unwrap();
    let error = seen
        .iter()
        .map(|&(n, _, v)| (v - exact[n as usize].1).abs())
        .fold(0.0, f64::max);
    let mut ties = vec![];
    for &(n, own, v) in seen.iter() {
        let (state, v_exact) = exact[n as usize];
        if own != state {
            assert!(
                v_exact.abs() <= error,
                "n = {n}: the law on the rig decides {own:?} (θ̇1 = {v}), the exact engine {state:?} (θ̇1 = {v_exact}), beyond the sensing error {error}"
            );
            ties.push((n, v_exact));
        }
    }
    eprintln!(
        "  {} decisions; sensed θ̇1 within {error:.2e} rad/s of the exact; read the other way at (n, exact θ̇1): {ties:?}",
        seen.len()
    );
    assert!(error < 1e-3, "sensed θ̇1 off by {error}");
}

#[test]
fn ideal_limit_matches_exact_engine_surface_law() {
    let omega0 = (0.15f64 / 0.121).sqrt();
    compare(
        move || Box::new(SwitchingSurface { lambda: omega0 }),
        "surface",
    );
}

#[test]
fn a_scheduled_switch_acts_at_the_first_step_after_it() {
    // The open loop of the PSSS: S = [0, 1] until t_c, inside the fourth sampling period,
    // then [1, 0]; the rig's controller commands it at the first physics step at or after t_c.
    let mut cfg = RigConfig::ideal_table_5_1();
    cfg.duration = 6.0 * cfg.ts;
    let (ts, h) = (cfg.ts, cfg.dt());
    let tc = 3.37 * ts;
    let (_, events, _) = super::run(cfg, Box::new(PsssOpenLoop { t_close: tc }));
    let commands: Vec<(f64, SwitchState)> = events
        .iter()
        .filter_map(|e| match e {
            RigEvent::Command { t, state } => Some((*t, *state)),
            _ => None,
        })
        .collect();
    assert_eq!(commands.len(), 2, "{commands:?}");
    assert_eq!(commands[0], (0.0, SwitchState::K2));
    let (t, state) = commands[1];
    assert_eq!(state, SwitchState::K1);
    assert!(
        t >= tc && t < tc + h * (1.0 + 1e-9),
        "{t} vs t_c = {tc}, h = {h}"
    );
}
