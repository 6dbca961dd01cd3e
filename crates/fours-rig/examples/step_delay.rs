//! Why the late u1 peak of Fig. 4.19 needs a near-ideal switch: the Fig. 4.18 step
//! (M_d = 0.0585 N·m, velocity law, η_s = 100, Table 4.2 lumped plant) on the exact engine at
//! T_s / 56, with the law deciding every T_s and its decision taking effect a delay later,
//! one delay per direction (into K2: clutch 1 engages; into K1: clutch 2 engages), and with
//! the encoder's backward-difference velocity. Prints the u1 peak and its time per case.
//!
//! `cargo run --release -p fours-rig --example step_delay`

use fours_model::{
    simulate, Decision, Disturbance, ExactEngine, Observation, SwitchState, SwitchingLaw,
};
use fours_rig::RigConfig;

const M: u64 = 56;

/// The velocity law at every M-th fine sample; its decision applies `delay[K2, K1]` fine
/// samples later. `backward`: the velocity is (θ(t_n) − θ(t_n − T_s)) / T_s.
struct Delayed {
    delay: [u64; 2],
    backward: bool,
    ts: f64,
    x_prev: Option<f64>,
    pending: Vec<(u64, SwitchState)>,
    current: SwitchState,
}

impl SwitchingLaw for Delayed {
    fn name(&self) -> &'static str {
        "delayed velocity"
    }
    fn decide(&mut self, o: &Observation) -> Decision {
        if o.n.is_multiple_of(M) {
            let v = match (self.backward, self.x_prev) {
                (false, _) => o.v1,
                (true, Some(x)) => (o.x1 - x) / self.ts,
                (true, None) => 0.0,
            };
            self.x_prev = Some(o.x1);
            let s = if v >= 0.0 {
                SwitchState::K1
            } else {
                SwitchState::K2
            };
            let d = if s == SwitchState::K2 { 0 } else { 1 };
            self.pending.push((o.n + self.delay[d], s));
        }
        self.pending.sort_by_key(|p| p.0);
        while self.pending.first().is_some_and(|p| p.0 <= o.n) {
            self.current = self.pending.remove(0).1;
        }
        Decision::held(self.current, 0.0)
    }
}

/// (u1 peak [rad], its time [s]) over 120 s.
fn peak(delay: [u64; 2], backward: bool) -> (f64, f64) {
    let cfg = RigConfig::thesis_rig();
    let h = cfg.ts / M as f64;
    let mut engine = ExactEngine::new(
        cfg.lumped_plant(),
        Disturbance::step(0.0585, 0.0),
        h,
        cfg.initial,
        false,
    )
    .expect("engine");
    let mut law = Delayed {
        delay,
        backward,
        ts: cfg.ts,
        x_prev: None,
        pending: vec![],
        current: SwitchState::K1,
    };
    let mut best = (f64::MIN, 0.0);
    simulate(&mut engine, &mut law, (120.0 / h) as u64, |s, _| {
        if s.n % M == 0 && s.u1 > best.0 {
            best = (s.u1, s.t);
        }
        true
    })
    .expect("run");
    best
}

fn main() {
    let h_ms = RigConfig::thesis_rig().ts / M as f64 * 1e3;
    let (p, t) = peak([0, 0], true);
    println!("backward difference, no delay: u1 peak {p:.4} rad at {t:.2} s");
    println!("exact velocity; u1 peak [rad] at [s] by delay into K2 (rows), into K1 (columns):");
    let cols = [0u64, 5, 10, 20, 30];
    print!("{:>9}", "");
    for c in cols {
        print!("{:>18}", format!("{:.0} ms", c as f64 * h_ms));
    }
    println!();
    for r in [0u64, 2, 4, 6, 10, 15, 20] {
        print!("{:>9}", format!("{:.0} ms", r as f64 * h_ms));
        for c in cols {
            let (p, t) = peak([r, c], false);
            print!("{:>18}", format!("{p:.4} {t:6.2}"));
        }
        println!();
    }
}
