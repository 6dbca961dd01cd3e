//! What a physics step of the rig's coaxial chain costs in rapier, modelled two ways: the
//! rig's multibody (base → shaft → plate revolute about y, the ring a fixed link, per-DoF dry
//! friction), and two rotors with locked axes whose dry friction is a velocity motor bounded by
//! the friction torque on a joint with no locked axes. The same loads each step (the springs'
//! torques −k q, a harmonic motor torque), the same dt and solver iterations. Prints the wall
//! time a step and the end angles, so that the two can be seen to move alike.
//!
//! `cargo run --release -p fours-rig --example joint_cost`

use parry3d_f64::mass_properties::MassProperties;
use rapier3d_f64::prelude::*;
use std::time::Instant;

const J1: f64 = 0.121;
const J2: f64 = 0.008;
const J_RING: f64 = 1.22e-3;
const K1: f64 = 0.15;
const K2: f64 = 0.156;
/// Dry friction: the plate's bearing and the shaft's clamp (the velocity law's S = [1, 0]).
const BOUND: [f64; 2] = [1.85, 0.00809];
const DT: f64 = 0.0564322 / 56.0;
const STEPS: usize = 200_000;

fn rotor(j: f64) -> MassProperties {
    MassProperties::new(Vector::ZERO, 1.0, Vector::new(0.5 * j, j, 0.5 * j))
}

fn world() -> PhysicsWorld {
    let mut w = PhysicsWorld::new();
    w.gravity = Vector::ZERO;
    w.integration_parameters.dt = DT;
    w.integration_parameters.num_solver_iterations = 2;
    w.integration_parameters.max_ccd_substeps = 0;
    w
}

fn motor(n: usize) -> f64 {
    0.05 * (3.0 * 1.113 * n as f64 * DT).sin()
}

/// STEPS steps under the springs' and the motor's torques: the wall time [s] and the end
/// angles θ1, θ2 [rad].
fn drive(mut w: PhysicsWorld, plate: RigidBodyHandle, shaft: RigidBodyHandle) -> (f64, [f64; 2]) {
    let angle = |w: &PhysicsWorld, h: RigidBodyHandle| w.bodies[h].rotation().to_scaled_axis().y;
    let t = Instant::now();
    for n in 0..STEPS {
        let (th1, th2) = (angle(&w, plate), angle(&w, shaft));
        let (m1, m2) = (-K1 * (th1 - th2), -K2 * th2);
        let m = motor(n);
        for (h, torque) in [(plate, m1 + m), (shaft, m2 - m1)] {
            let rb = &mut w.bodies[h];
            rb.reset_torques(false);
            rb.add_torque(Vector::Y * torque, true);
        }
        w.step();
    }
    (
        t.elapsed().as_secs_f64(),
        [angle(&w, plate), angle(&w, shaft)],
    )
}

/// The rig's model: q = (θ2, θ1 − θ2) as the multibody's coordinates.
fn multibody(ring_link: bool) -> (f64, [f64; 2]) {
    let mut w = world();
    let body = |j| {
        RigidBodyBuilder::dynamic()
            .additional_mass_properties(rotor(j))
            .can_sleep(false)
    };
    let base = w.insert_body(RigidBodyBuilder::fixed());
    let shaft = w.insert_body(body(if ring_link { J2 - J_RING } else { J2 }));
    let plate = w.insert_body(body(J1));
    let js = w
        .insert_multibody_joint(base, shaft, RevoluteJointBuilder::new(Vector::Y))
        .unwrap();
    let jp = w
        .insert_multibody_joint(shaft, plate, RevoluteJointBuilder::new(Vector::Y))
        .unwrap();
    if ring_link {
        let ring = w.insert_body(body(J_RING));
        w.insert_multibody_joint(shaft, ring, FixedJointBuilder::new())
            .unwrap();
    }
    for (h, bound) in [(js, BOUND[0]), (jp, BOUND[1])] {
        let (mb, id) = w.multibody_joints.get_mut(h).unwrap();
        let i = mb.link(id).unwrap().assembly_id();
        mb.damping_mut()[i] = 0.0;
        mb.frictions_mut()[i] = bound;
    }
    drive(w, plate, shaft)
}

/// Two rotors about y with every other axis locked; each dry friction a velocity motor on a
/// joint that locks nothing.
fn locked_rotors() -> (f64, [f64; 2]) {
    let mut w = world();
    let axes = LockedAxes::TRANSLATION_LOCKED
        | LockedAxes::ROTATION_LOCKED_X
        | LockedAxes::ROTATION_LOCKED_Z;
    let body = |j| {
        RigidBodyBuilder::dynamic()
            .additional_mass_properties(rotor(j))
            .locked_axes(axes)
            .can_sleep(false)
    };
    let base = w.insert_body(RigidBodyBuilder::fixed());
    let shaft = w.insert_body(body(J2));
    let plate = w.insert_body(body(J1));
    let friction = |bound: f64| {
        GenericJointBuilder::new(JointAxesMask::empty())
            .motor_velocity(JointAxis::AngY, 0.0, 1e6)
            .motor_max_force(JointAxis::AngY, bound)
    };
    w.insert_impulse_joint(base, shaft, friction(BOUND[0]));
    w.insert_impulse_joint(shaft, plate, friction(BOUND[1]));
    drive(w, plate, shaft)
}

fn main() {
    for round in 0..3 {
        let (a, qa) = multibody(true);
        let (c, qc) = multibody(false);
        let (b, qb) = locked_rotors();
        let us = |s: f64| 1e6 * s / STEPS as f64;
        println!(
            "round {round}: µs a step: multibody with the ring's link {:.3}, without {:.3}, locked rotors {:.3} ({:.2}×, {:.2}×); end θ1, θ2: {:.5}, {:.5} / {:.5}, {:.5} / {:.5}, {:.5}",
            us(a), us(c), us(b), a / b, c / b, qa[0], qa[1], qc[0], qc[1], qb[0], qb[1]
        );
    }
}
