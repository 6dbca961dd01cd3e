//! Chapter 3: the energy-harvesting limit (Eq. 3.32–3.34) and the steady chattering
//! solution beyond it (Eq. 3.17–3.28), Table 3.1, Fig. 3.5–3.6.

use super::{run, ts_of};
use fours_model::analysis::closed_form::{self, SteadyChattering};
use fours_model::analysis::metrics::SwitchCounter;
use fours_model::{Disturbance, Plant, State, VelocityZeroCrossing};
use std::f64::consts::TAU;

// Table 3.1 (= Table 2.3): F̂ = 1 N, m1 = 1 kg, k = 1 N/m, η_d = 10, η_s = 1000.
const F_HAT: f64 = 1.0;
const M1: f64 = 1.0;
const K: f64 = 1.0;
const ETA_D: f64 = 10.0;
const ETA_S: f64 = 1000.0;

#[test]
fn limits_match_the_printed_values() {
    let from_rest = closed_form::harvest_limit_from_rest(F_HAT, K, ETA_D, ETA_S);
    let general = closed_form::harvest_limit(0.2, 0.35, F_HAT, K, 1.0, ETA_D, ETA_S);
    println!("|u2,critical| from rest {from_rest:.6} m, from (0.2 m, 0.35 m/s) {general:.6} m");
    // The thesis prints 32.1524 and 96.951: agreement to the last printed digit.
    assert!((from_rest - 32.1524).abs() < 5e-5, "{from_rest}");
    assert!((general - 96.951).abs() < 5e-4, "{general}");
}

struct Run {
    /// Switching fraction over t ≥ 10 T0.
    late_fraction: f64,
    u2_min: f64,
    u2_max: f64,
    /// Mean |u2| over the first and the second half of the run.
    u2_halves: (f64, f64),
    x1: Vec<(f64, f64)>,
}

fn from_rest(x20: f64, t_end: f64) -> Run {
    let omega0 = (K / M1).sqrt();
    let ts = ts_of(ETA_S, omega0);
    let t_late = 10.0 * TAU / omega0;
    let mut sc = SwitchCounter::default();
    let (mut u2_min, mut u2_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut halves = [(0.0, 0u64); 2];
    let mut x1 = vec![];
    run(
        Plant::ideal(M1, K),
        Disturbance::harmonic(F_HAT, ETA_D * omega0),
        ts,
        State {
            x1: 0.0,
            v1: 0.0,
            x2: x20,
        },
        false,
        &mut VelocityZeroCrossing,
        (t_end / ts).round() as u64,
        |s, d| {
            if s.t >= t_late {
                sc.push(d.state);
            }
            u2_min = u2_min.min(s.u2.abs());
            u2_max = u2_max.max(s.u2.abs());
            let h = &mut halves[usize::from(s.t >= 0.5 * t_end)];
            h.0 += s.u2.abs();
            h.1 += 1;
            x1.push((s.t, s.state.x1));
        },
    );
    Run {
        late_fraction: sc.fraction(),
        u2_min,
        u2_max,
        u2_halves: (
            halves[0].0 / halves[0].1 as f64,
            halves[1].0 / halves[1].1 as f64,
        ),
        x1,
    }
}

/// Beyond the limit (|x2(0)| = 50 > 32.15) the 4S chatters at every sample and harvests
/// nothing; below it (10) it keeps harvesting.
#[test]
fn beyond_the_limit_it_chatters_and_stops_harvesting() {
    let r = from_rest(-50.0, 100.0);
    println!(
        "x2(0) = −50: late switching fraction {}, |u2| in [{:.4}, {:.4}]",
        r.late_fraction, r.u2_min, r.u2_max
    );
    assert_eq!(r.late_fraction, 1.0, "a switch at every sample after 10 T0");
    assert!(
        r.u2_min > 49.5 && r.u2_max < 50.5,
        "|u2| in [{}, {}]",
        r.u2_min,
        r.u2_max
    );

    let r = from_rest(-10.0, 100.0);
    println!(
        "x2(0) = −10: late switching fraction {:.4}, mean |u2| over 0–50 s {:.5}, 50–100 s {:.5}",
        r.late_fraction, r.u2_halves.0, r.u2_halves.1
    );
    assert!(r.late_fraction < 1.0, "fraction {}", r.late_fraction);
    // Halves, not short windows: the slow swing of x1 moves u2 by ±5 mm, the harvest by
    // about 1 cm per 100 s.
    assert!(
        r.u2_halves.1 > r.u2_halves.0,
        "no harvesting: {:?}",
        r.u2_halves
    );
}

/// Fig. 3.6 (d): the closed loop from rest with x2(0) = −50 follows Eq. 3.26.
#[test]
fn steady_chattering_solution_matches_the_closed_loop() {
    let r = from_rest(-50.0, 50.0);
    let sol = SteadyChattering::new(0.0, 0.0, -50.0, F_HAT, M1, K, ETA_D, ETA_S);
    let amplitude =
        r.x1.iter()
            .fold(0.0f64, |a, &(t, _)| a.max(sol.x1(t).abs()));
    let (worst_t, worst) =
        r.x1.iter()
            .map(|&(t, x)| (t, (x - sol.x1(t)).abs()))
            .fold((0.0, 0.0f64), |a, b| if b.1 > a.1 { b } else { a });
    let sim_amp = r.x1.iter().fold(0.0f64, |a, &(_, x)| a.max(x.abs()));
    println!(
        "Eq. 3.26 amplitude {amplitude:.5} m, simulated {sim_amp:.5} m; max |Δx1| {worst:.3e} m at t = {worst_t:.3} s ({:.2} %)",
        100.0 * worst / amplitude
    );
    assert!(
        worst < 0.02 * amplitude,
        "max |Δx1| = {worst} m at t = {worst_t} s, amplitude {amplitude} m"
    );
}

/// Fig. 3.1: the spectrum over 1000 s against x2(0). Right of the limit (|x2(0)| above
/// 32.1524 m) x1 holds the free response at ω_eq = 0.707 rad/s (Eq. 3.16) and the disturbance
/// at Ω = 10 rad/s, and the 4S chatters at Ω_sw = ω_s/2 = 500 rad/s. The chattering part of
/// x1 vanishes at every sampling instant (Eq. 3.19–3.20), so at the samples its line shows in
/// the velocity, whose sign alternates each sample. Left of the limit (x2(0) = −10 m) the run
/// keeps harvesting and neither the ω_eq nor the 500 rad/s line is there.
#[test]
fn spectrum_against_the_pre_storage_of_fig_3_1() {
    use fours_model::analysis::spectrum::{dominant_frequencies, Peak};
    let peaks = |x20: f64| {
        let omega0 = (K / M1).sqrt();
        let ts = ts_of(ETA_S, omega0);
        let (mut x1, mut v1) = (vec![], vec![]);
        run(
            Plant::ideal(M1, K),
            Disturbance::harmonic(F_HAT, ETA_D * omega0),
            ts,
            State {
                x1: 0.0,
                v1: 0.0,
                x2: x20,
            },
            false,
            &mut VelocityZeroCrossing,
            (1000.0 / ts).round() as u64,
            |s, _| {
                x1.push(s.state.x1);
                v1.push(s.state.v1);
            },
        );
        (
            dominant_frequencies(&x1, ts, 2, 0.1, 600.0),
            dominant_frequencies(&v1, ts, 1, 0.1, 600.0),
        )
    };
    // 2 %: a tenth of the distance between the neighbouring lines at 0.707 and 1 rad/s.
    let near = |p: &[Peak], w: f64| p.iter().any(|q| (q.omega - w).abs() < 0.02 * w);
    for x20 in [-50.0, -200.0, -1000.0] {
        let (px, pv) = peaks(x20);
        println!("x2(0) = {x20}: x1 {px:?}, v1 {pv:?}");
        for w in [0.5f64.sqrt(), ETA_D] {
            assert!(
                near(&px, w),
                "x2(0) = {x20}: no line at {w} rad/s in {px:?}"
            );
        }
        assert!(
            near(&pv, ETA_S / 2.0),
            "x2(0) = {x20}: no chattering line in {pv:?}"
        );
    }
    let (px, pv) = peaks(-10.0);
    println!("x2(0) = -10: x1 {px:?}, v1 {pv:?}");
    assert!(
        !near(&px, 0.5f64.sqrt()),
        "left of the limit there is no ω_eq line: {px:?}"
    );
    assert!(
        !near(&pv, ETA_S / 2.0),
        "left of the limit the 4S does not chatter at every sample: {pv:?}"
    );
}
