//! Sec. 2.3, Table 2.2, Fig. 2.6: regular switching with duty cycle D_k1 gives the
//! equivalent stiffness k_eq/k = 2 D² − 2 D + 1 (Eq. 2.34).

use super::{run, ts_of};
use fours_model::analysis::{closed_form, spectrum};
use fours_model::{Disturbance, DutyCycle, Plant, State};
use std::f64::consts::TAU;

#[test]
fn equivalent_stiffness_from_the_spectrum_follows_eq_2_34() {
    let (m1, k, eta_d, eta_sw): (f64, f64, f64, f64) = (1.0, 1.0, 10.0, 500.0);
    let omega0 = (k / m1).sqrt();
    // T_s = T_sw / 20, so T_sw and every D_k1 T_sw (D in steps of 0.05) are on the grid.
    let per_sw = 20u64;
    let ts = ts_of(eta_sw * per_sw as f64, omega0);
    let t_sw = TAU / (eta_sw * omega0);
    // 2^15 switching periods ≈ 412 s: a bin of 0.015 rad/s, and the parabolic refinement
    // is good to well under a tenth of that, ≪ the 1.5 % in ω that 3 % in k allows.
    let periods = 1u64 << 15;
    let mut worst: f64 = 0.0;
    for i in 0..=20u32 {
        let d = i as f64 / 20.0;
        let mut law = DutyCycle::new(t_sw, d, ts).expect("D T_sw on the sampling grid");
        let mut x1 = Vec::with_capacity(periods as usize + 1);
        // One sample per switching period, always at the same phase: the 500 rad/s ripple
        // aliases to DC instead of folding onto the band searched.
        run(
            Plant::ideal(m1, k),
            Disturbance::harmonic(1.0, eta_d * omega0),
            ts,
            State::default(),
            false,
            &mut law,
            periods * per_sw,
            |s, _| {
                if s.n % per_sw == 0 {
                    x1.push(s.state.x1);
                }
            },
        );
        // Below the forcing at Ω = 10 and the switching at 500 rad/s.
        let peaks = spectrum::dominant_frequencies(&x1, t_sw, 1, 0.3, 5.0);
        let w_eq = peaks.first().expect("a peak in [0.3, 5] rad/s").omega;
        let k_eq = (w_eq / omega0).powi(2);
        let expected = closed_form::equivalent_stiffness_ratio(d);
        assert!((expected - (2.0 * d * d - 2.0 * d + 1.0)).abs() < 1e-15);
        let rel = (k_eq - expected).abs() / expected;
        println!(
            "D = {d:.2}: ω_eq = {w_eq:.5} rad/s, k_eq/k = {k_eq:.5} vs {expected:.5} ({:.3} %)",
            100.0 * rel
        );
        worst = worst.max(rel);
        assert!(
            rel < 0.03,
            "D = {d}: k_eq/k = {k_eq}, Eq. 2.34 gives {expected}"
        );
    }
    println!("worst relative error of k_eq: {:.3} %", 100.0 * worst);
}
