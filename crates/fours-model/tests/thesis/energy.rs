//! Energy balance of the exact engine: what the springs and masses hold changes only by the
//! work of F and the booked losses (Sec. 2.4.2, Eq. 2.44–2.50).

use super::{run, ts_of};
use fours_model::{Disturbance, Plant, State, VelocityZeroCrossing};

const SAMPLES: u64 = 100_000;

/// Table 2.3 with the velocity law: E − W_F is constant (the 4S harvests only F's work).
#[test]
fn undamped_forced_energy_minus_work_is_constant() {
    let ts = ts_of(1000.0, 1.0);
    let (mut first, mut worst, mut e_max) = (None, 0.0f64, 0.0f64);
    run(
        Plant::ideal(1.0, 1.0),
        Disturbance::harmonic(1.0, 10.0),
        ts,
        State::default(),
        true,
        &mut VelocityZeroCrossing,
        SAMPLES,
        |s, _| {
            let e = s.mechanical_energy();
            let c = e - s.books.work_disturbance;
            let c0 = *first.get_or_insert(c);
            worst = worst.max((c - c0).abs());
            e_max = e_max.max(e);
        },
    );
    println!(
        "forced: max |Δ(E − W_F)| = {worst:.3e} J, max E = {e_max:.4} J, ratio {:.3e}",
        worst / e_max
    );
    // The books are exact quadratic forms per step; only rounding accumulates.
    assert!(e_max > 1.0, "the 4S stored energy: {e_max}");
    assert!(worst <= 1e-9 * e_max, "drift {worst} J of {e_max} J");
}

/// No forcing: the ideal 4S is conservative, E stays at its initial value.
#[test]
fn unforced_undamped_energy_is_conserved() {
    let ts = ts_of(1000.0, 1.0);
    let init = State {
        x1: 0.3,
        v1: 1.0,
        x2: -0.7,
    };
    let (mut e0, mut worst, mut e_max, mut switches, mut last) = (None, 0.0f64, 0.0f64, 0u64, None);
    run(
        Plant::ideal(1.0, 1.0),
        Disturbance::none(),
        ts,
        init,
        true,
        &mut VelocityZeroCrossing,
        SAMPLES,
        |s, d| {
            let e = s.mechanical_energy();
            let e0 = *e0.get_or_insert(e);
            worst = worst.max((e - e0).abs());
            e_max = e_max.max(e);
            if last.is_some_and(|l| l != d.state) {
                switches += 1;
            }
            last = Some(d.state);
        },
    );
    println!(
        "unforced: max |ΔE| = {worst:.3e} J of {e_max:.4} J ({:.3e}), {switches} switches",
        worst / e_max
    );
    assert!(switches > 100, "the law must actually switch: {switches}");
    // Symplectic free transition and exact hand-over of the deformations: rounding only.
    assert!(worst <= 1e-12 * e_max, "drift {worst} J of {e_max} J");
}

/// The reduced rig (Table 4.1/4.2 with m2 > 0, viscous and Coulomb friction), harmonic
/// torque: E(t) − E(0) = W_F − viscous − Coulomb − clutch losses.
#[test]
fn damped_rig_with_coulomb_and_shaft_mass_balances_its_books() {
    let mut plant = Plant {
        m1: 0.121,
        m2: 0.008,
        k1: 0.15,
        k2: 0.156,
        ..Plant::ideal(0.121, 0.15)
    }
    .with_damping_ratios(0.023, 0.02);
    plant.coulomb1 = 0.0087;
    plant.coulomb2 = 0.0092;
    let w0 = plant.omega0();
    let ts = ts_of(100.0, w0);
    let (mut e0, mut worst, mut e_max, mut last) = (None, 0.0f64, 0.0f64, None);
    run(
        plant,
        Disturbance::harmonic(0.05, 3.0 * w0),
        ts,
        State {
            x1: 0.0,
            v1: 0.0,
            x2: -0.08,
        },
        true,
        &mut VelocityZeroCrossing,
        SAMPLES,
        |s, _| {
            let e = s.mechanical_energy();
            let e0 = *e0.get_or_insert(e);
            let b = s.books;
            let residual = (e - e0) - (b.work_disturbance - b.viscous - b.coulomb - b.clutch);
            worst = worst.max(residual.abs());
            e_max = e_max.max(e);
            last = Some(b);
        },
    );
    let b = last.unwrap();
    println!(
        "rig: max residual {worst:.3e} J, max E {e_max:.4e} J ({:.3e}); books {b:?}",
        worst / e_max
    );
    // Every loss channel must be exercised, or the balance proves nothing about it.
    assert!(b.viscous > 0.0 && b.coulomb > 0.0 && b.clutch > 0.0 && b.work_disturbance > 0.0);
    assert!(worst <= 1e-9 * e_max, "residual {worst} J of {e_max} J");
}
