//! Energy books: motor work = kinetic + spring energy + viscous, Coulomb and slip losses.

use fours_model::{Disturbance, VelocityZeroCrossing};
use fours_rig::RigConfig;

#[test]
fn energy_books_close_fig_4_20_scene() {
    let mut cfg = RigConfig::table_4_2();
    cfg.duration = 30.0;
    let omega0 = (0.15f64 / 0.121).sqrt();
    cfg.disturbance = Disturbance::harmonic(0.05, 3.0 * omega0);
    let (_, _, b) = super::run(cfg, Box::new(VelocityZeroCrossing));
    let rel = b.residual() / (b.initial + b.motor_work);
    eprintln!(
        "energy books after 30 s: {b:?}; residual {:.3} % of the input",
        100.0 * rel
    );
    assert!(rel.abs() < 0.01, "{b:?}");
}
