//! Chapter 5, Table 5.1, Fig. 5.1 and 5.8: settling after an initial velocity, the velocity
//! law against the switching surface s = θ̇1 + ω0 θ1 (Eq. 5.11, 5.18).

use super::{run, ts_of};
use fours_model::analysis::metrics::SettlingTime;
use fours_model::{
    Disturbance, Plant, State, SwitchingLaw, SwitchingSurface, VelocityZeroCrossing,
};

/// Settling time of θ1 into 5 % of the passive peak |θ̇1(0)|/ω0, over a 300 s run.
fn settling(law: &mut dyn SwitchingLaw) -> f64 {
    // Table 5.1: J1 = 0.121 kg·m², kθ = 0.15 N·m/rad, J2 and damping neglected, η_s = 100.
    let plant = Plant::ideal(0.121, 0.15);
    let w0 = plant.omega0();
    let ts = ts_of(100.0, w0);
    let v0: f64 = -1.75;
    let mut st = SettlingTime::new(0.05 * v0.abs() / w0);
    run(
        plant,
        Disturbance::none(),
        ts,
        State {
            x1: 0.0,
            v1: v0,
            x2: 0.0,
        },
        false,
        law,
        (300.0 / ts).round() as u64,
        |s, _| st.push(s.t, s.state.x1),
    );
    st.time().expect("the plate leaves the band")
}

#[test]
fn switching_surface_settles_far_sooner_than_the_velocity_law() {
    let w0 = (0.15f64 / 0.121).sqrt();
    let t_velocity = settling(&mut VelocityZeroCrossing);
    let t_surface = settling(&mut SwitchingSurface { lambda: w0 });
    println!("settling (5 % band): velocity law {t_velocity:.3} s, surface law {t_surface:.3} s, ratio {:.1}", t_velocity / t_surface);
    // Read off Fig. 5.1 as ≈ 120 s; ±25 % covers reading a settling time off a plot.
    assert!(
        (t_velocity - 120.0).abs() <= 0.25 * 120.0,
        "velocity law {t_velocity} s"
    );
    // Fig. 5.8 marks ≈ 6 s.
    assert!(t_surface <= 8.0, "surface law {t_surface} s");
    // The thesis claims a factor of about 20 (Sec. 1, contributions).
    assert!(
        t_velocity / t_surface >= 15.0,
        "ratio {}",
        t_velocity / t_surface
    );
}
