//! Sec. 2.4, Table 2.3, Fig. 2.10: the velocity zero-crossing law under harmonic forcing.

use super::{run, ts_of};
use fours_model::analysis::closed_form;
use fours_model::analysis::metrics::WindowExtremes;
use fours_model::analysis::power::PowerAverages;
use fours_model::{Disturbance, Plant, State, VelocityZeroCrossing};

#[test]
fn table_2_3_payload_decays_while_the_springs_store_energy() {
    let (f_hat, m1, k, eta_d, eta_s): (f64, f64, f64, f64, f64) = (1.0, 1.0, 1.0, 10.0, 1000.0);
    let omega0 = (k / m1).sqrt();
    let ts = ts_of(eta_s, omega0);
    let window = std::f64::consts::TAU; // the 6.283 s moving-average window of Fig. 2.10 l
    let t_end = 10.0 * window;
    let samples = (t_end / ts).ceil() as u64;
    let mut peak = WindowExtremes::new(10.0, 20.0);
    let mut means = vec![(0.0, 0.0, 0u64); 10]; // Σu1, Σu2, count per window
    let (mut late_x1, mut late_u1) = (0.0f64, f64::INFINITY);
    let mut power = PowerAverages::new(window);
    let mut min_mean_pk = f64::INFINITY;
    run(
        Plant::ideal(m1, k),
        Disturbance::harmonic(f_hat, eta_d * omega0),
        ts,
        State::default(),
        true,
        &mut VelocityZeroCrossing,
        samples,
        |s, _| {
            peak.push(s.t, s.state.x1);
            let w = ((s.t / window) as usize).min(9);
            means[w].0 += s.u1;
            means[w].1 += s.u2;
            means[w].2 += 1;
            if s.t >= t_end - window {
                late_x1 = late_x1.max(s.state.x1.abs());
                late_u1 = late_u1.min(s.u1.abs());
            }
            if let Some(p) = power.push(s) {
                min_mean_pk = min_mean_pk.min(p.springs);
            }
        },
    );
    let passive = closed_form::passive_amplitude(f_hat, k, eta_d);
    println!(
        "passive amplitude {passive:.5} m, 4S peak over 10–20 s {:.5} m ({:.3} of passive)",
        peak.peak(),
        peak.peak() / passive
    );
    // Eq. 2.52: 1/9 m, the ≈ 11 cm of the thesis.
    assert!((passive - 1.0 / 9.0).abs() < 1e-15);
    // The thesis shows ≈ 1 cm against 11 cm; 0.15 leaves room for the chattering ripple.
    assert!(
        peak.peak() < 0.15 * passive,
        "peak {} vs passive {passive}",
        peak.peak()
    );

    // u1 + u2 = x1 stays at the cm level while |u1| grows to tens of cm: u1 ≈ −u2.
    println!("last window: max |x1| = {late_x1:.5} m, min |u1| = {late_u1:.5} m");
    assert!(
        late_x1 < 0.1 * late_u1,
        "|u1 + u2| = {late_x1} vs |u1| ≥ {late_u1}"
    );

    let m: Vec<(f64, f64)> = means
        .iter()
        .map(|&(a, b, n)| (a / n as f64, b / n as f64))
        .collect();
    println!("window means (u1, u2): {m:.4?}");
    println!("min moving mean of P_k over {window} s: {min_mean_pk:.3e} W");
    for w in m.windows(2) {
        // Energy is harvested every cycle of the forcing: u1 up, u2 down, window by window.
        assert!(w[1].0 > w[0].0 && w[1].1 < w[0].1, "window means {m:?}");
    }
    // Eq. 2.50: the springs only take energy in, so their mean power stays non-negative.
    assert!(min_mean_pk >= 0.0, "mean P_k {min_mean_pk}");
}
