//! The rig in rapier3d-f64: three coaxial rigid bodies turning about the rig axis y, the base
//! (fixed, or driven along θ0(t)), the armature shaft (J2) and the primary plate (J1), each a
//! rotor with every other axis locked (rapier's `LockedAxes`), and the rows between them. The
//! generalized coordinates are those of Eq. 4.2: the shaft DoF q = θ2 − θ0 = u2 and the plate DoF
//! q = θ1 − θ2 = u1, read from the bodies' poses (their angles unwound across turns).
//!
//! Each element of Eq. 4.2–4.5 acts on one DoF, as one small component (Modelica's
//! Rotational library): spring 1, bearing 1 (d1 (θ̇1 − θ̇2), M_fc1) and clutch 1 on the plate
//! DoF; spring 2, bearing 2 (d2 θ̇2, M_fc2) and clutch 2 on the shaft DoF.
//! - Dry friction, the bearings' Coulomb torque and the clutch's clamp on top of it, is one row
//!   per DoF between its two bodies: a velocity motor toward zero relative speed, bounded by the
//!   friction torque ([`friction_row`]), which sticks below the bound and slides with the bound
//!   above it.
//! - The springs and the viscous damping are body torques held over the step: the springs
//!   taken ahead by [`RigWorld::held_torque_lead`] (so that they can stiffen at the housing), the
//!   damping explicit ([`RigWorld::step`]).
//! - Where a clamp's bound or the motor's torque jumps between steps the velocities are
//!   restarted ([`RigWorld::restart_at_jump`]).
//!
//! Locked rotors with one row per DoF, not a multibody of two revolute joints: the chain's
//! hinges share one axis, so a multibody's mass matrix is constant, yet rapier rebuilds it and
//! its kinematics every substep (16.8 % and 8.2 % of a step). The rotors cost 0.57 of the
//! multibody's instructions on a design-map run, and converge to the same runs (BENCHMARKS.md).
//!
//! The armature ring (mass m2) is a kinematic body placed on the shaft: turned with it, at its
//! axial position x from electromagnet plate 1 across the working air gap
//! ([`RigWorld::set_ring`]), its axial inertia part of the shaft's J2. The ring's axial motion
//! (Eq. 4.12) is the clutch element's, integrated with the coils on a 10 µs substep
//! (crate::elements::clutch), far below the rigid-body step; it does not couple to the
//! rotations.
//!
//! With a prescribed base rotation θ0(t) (issue 5, Sec. 7.2) the base is a rotor of inertia
//! 1e6 (J1 + J2), torque-driven along θ0(t) (see [`RigWorld::drive_base`]): spring 2, bearing 2
//! and clutch 2 act on θ2 − θ0, and the rows carry the base's motion into the shaft and plate.

use parry3d_f64::mass_properties::MassProperties;
use rapier3d_f64::prelude::*;

/// External torques about the rig axis on the plate and the shaft [N·m].
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct BodyLoads {
    pub plate: f64,
    pub shaft: f64,
}

impl BodyLoads {
    /// The generalized torques on the DoFs (θ2 − θ0, θ1 − θ2): δW = M_s δθ2 + M_p δθ1.
    pub fn generalized(self) -> [f64; 2] {
        [self.shaft + self.plate, self.plate]
    }
}

/// Which generalized coordinate.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Dof {
    /// J2: base → shaft, q = θ2 = u2.
    Shaft,
    /// J1: shaft → plate, q = θ1 − θ2 = u1.
    Plate,
}

impl Dof {
    /// Its index in (shaft, plate) arrays.
    pub(crate) fn index(self) -> usize {
        match self {
            Dof::Shaft => 0,
            Dof::Plate => 1,
        }
    }
}

/// The rapier world and the rig's handles.
pub struct RigWorld {
    pub world: PhysicsWorld,
    /// The body the rig stands on: fixed, or driven along θ0(t).
    pub base: RigidBodyHandle,
    pub shaft: RigidBodyHandle,
    pub plate: RigidBodyHandle,
    /// The dry-friction rows: base–shaft (bearing 2, clutch 2) and shaft–plate (bearing 1,
    /// clutch 1).
    rows: [ImpulseJointHandle; 2],
    /// The armature ring's kinematic body and its position x from plate 1 [m].
    ring: Option<(RigidBodyHandle, f64)>,
    /// The driven base's inertia [kg·m²].
    base_inertia: Option<f64>,
    /// J1 and J2 [kg·m²].
    j1: f64,
    j2: f64,
    /// The angles [rad] and speeds [rad/s] of the base, the shaft and the plate, read from the
    /// bodies (the angles unwound from their poses) after each change.
    state: [(f64, f64); 3],
    /// Per-DoF viscous coefficient [N·m·s/rad] and dry-friction bound [N·m] (shaft, plate).
    damping: [f64; 2],
    friction: [f64; 2],
    /// The external torques of the last [`RigWorld::set_torques`] on the bodies, and the viscous
    /// torques held over the last step on the DoFs [N·m].
    loads: BodyLoads,
    viscous: [f64; 2],
    /// The driven base's acceleration of the coming step [rad/s²].
    base_acceleration: f64,
}

/// The armature ring as a body: mass m2 [kg] (Eq. 4.12: 0.33) and axial inertia [kg·m²],
/// part of J2.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct RingBody {
    pub mass: f64,
    pub inertia: f64,
}

impl RingBody {
    /// A flat ring of mass `mass` [kg] between radii `r_in` < `r_out` [m]: its axial inertia
    /// m (r_in² + r_out²)/2 through [`rotor_inertia`] (independent of the thickness for a
    /// given mass).
    pub fn flat(mass: f64, r_in: f64, r_out: f64) -> Self {
        let rho = mass / (std::f64::consts::PI * (r_out * r_out - r_in * r_in));
        RingBody {
            mass,
            inertia: rotor_inertia(rho, r_in, r_out, 1.0),
        }
    }
}

/// Speed [rad/s] below which a DoF with dry friction counts as at rest.
pub const STICK_SPEED: f64 = 1e-6;

/// Inertia of a driven base relative to J1 + J2: the torque through clutch 2 and bearing 2
/// changes its acceleration within a step by at most 1e-6 of that torque's effect on the
/// shaft.
const DRIVEN_BASE_INERTIA: f64 = 1e6;

/// Projected Gauss–Seidel passes over the dry-friction rows per substep while both DoFs may
/// stick (see [`RigWorld::set_both_may_stick`]). Two stuck DoFs are coupled through the plate's
/// row, and each pass only cuts the error of their rows by J1/(J1 + J2) (0.938 for Table 4.2;
/// rapier starts each substep from zero impulses): a shaft clamped beside a stuck plate creeps
/// 9.7e-4 rad in 10 s with 1 pass, 2.1e-6 with 64, 2.7e-7 with 96 (3 solver iterations). Each
/// pass costs ≈ 0.04 µs per substep (BENCHMARKS.md).
const PGS_PASSES_STUCK: usize = 96;

/// Passes otherwise: with one DoF sliding, its row sits at its bound from the first pass on
/// and the second pass settles the other row (rapier's default is one; at 3 solver iterations
/// the 120 s Fig. 4.20 books close to 0.031 % with two as to 0.034 % with 96 everywhere, to
/// 1.21 % with one).
const PGS_PASSES_SLIDING: usize = 2;

/// The rig axis y's rotations only: every other axis of a rotor is locked.
fn rotor_axes() -> LockedAxes {
    LockedAxes::TRANSLATION_LOCKED | LockedAxes::ROTATION_LOCKED_X | LockedAxes::ROTATION_LOCKED_Z
}

/// A rotor about y of inertia `j` [kg·m²] (the unit mass is immaterial: the translations are
/// locked).
fn rotor(j: f64) -> RigidBodyBuilder {
    RigidBodyBuilder::dynamic()
        .additional_mass_properties(MassProperties::new(Vector::ZERO, 1.0, Vector::new(j, j, j)))
        .locked_axes(rotor_axes())
        .can_sleep(false)
}

/// A dry-friction row between two coaxial rotors (Modelica's bearing friction): a velocity
/// motor on their relative rotation about y toward zero, stiff (no compliance: a row within
/// its bound holds the relative speed at zero) and bounded by the friction torque, so that it
/// sticks below the bound and slides with the bound above it. It locks no axis.
fn friction_row() -> GenericJointBuilder {
    GenericJointBuilder::new(JointAxesMask::empty())
        .motor_model(JointAxis::AngY, MotorModel::ForceBased)
        .motor_velocity(JointAxis::AngY, 0.0, f64::MAX)
        .motor_max_force(JointAxis::AngY, 0.0)
}

/// Axial moment of inertia [kg·m²] of a rotor from its geometry through parry's mass
/// properties: a hollow cylinder of density `rho` [kg/m³], radii `r_in` < `r_out` and
/// thickness `h` [m] (`r_in` = 0: a disc). For a scene's plate or shaft, and the armature ring.
pub fn rotor_inertia(rho: f64, r_in: f64, r_out: f64, h: f64) -> f64 {
    let axial = |r: f64| {
        MassProperties::from_cylinder(rho, 0.5 * h, r)
            .principal_inertia()
            .y
    };
    // Coaxial, so the axial inertias subtract. (parry's `MassProperties - MassProperties`
    // gives half the hollow cylinder's here: measured 7.55e-4 for 1.50e-3 kg·m².)
    if r_in <= 0.0 {
        axial(r_out)
    } else {
        axial(r_out) - axial(r_in)
    }
}

/// The longest step [s] over which the viscous damping `d` [N·m·s/rad] of bearing 1 (the plate
/// DoF) and 2 (the shaft DoF), taken explicitly, does not reverse its DoF's speed: d dt / J ≤ 1,
/// J the DoF's inertia with the other DoF free (J1 J2/(J1 + J2) for the plate, J2 for the
/// shaft) [kg·m²].
pub fn max_viscous_step(j1: f64, j2: f64, d: [f64; 2]) -> f64 {
    let j = [j1 * j2 / (j1 + j2), j2];
    (0..2).map(|i| j[i] / d[i]).fold(f64::INFINITY, f64::min)
}

/// `a` [rad] moved by whole turns to within half a turn of `near` [rad] (exactly `a` when it
/// is within half a turn already).
fn unwind(a: f64, near: f64) -> f64 {
    use std::f64::consts::TAU;
    a - TAU * ((a - near) / TAU).round()
}

impl RigWorld {
    /// The rig: plate J1 and shaft J2 [kg·m²], J2 including the `ring`'s inertia if it is
    /// given; on a fixed base, or with `driven_base` on a base driven by
    /// [`RigWorld::drive_base`].
    pub fn new(
        j1: f64,
        j2: f64,
        ring: Option<RingBody>,
        dt: f64,
        solver_iterations: usize,
        driven_base: bool,
    ) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters.dt = dt;
        world.integration_parameters.num_solver_iterations = solver_iterations.max(1);
        // No colliders: continuous collision detection has nothing to sweep.
        world.integration_parameters.max_ccd_substeps = 0;
        let (base, base_inertia) = if driven_base {
            let jb = DRIVEN_BASE_INERTIA * (j1 + j2);
            (world.insert_body(rotor(jb)), Some(jb))
        } else {
            (world.insert_body(RigidBodyBuilder::fixed()), None)
        };
        let shaft = world.insert_body(rotor(j2));
        let plate = world.insert_body(rotor(j1));
        let rows = [
            world.insert_impulse_joint(base, shaft, friction_row()),
            world.insert_impulse_joint(shaft, plate, friction_row()),
        ];
        // Kinematic: its pose follows the shaft; its inertia is in the shaft's J2.
        let ring = ring.map(|_| {
            let body = RigidBodyBuilder::kinematic_position_based();
            (world.insert_body(body), 0.0)
        });
        let mut rig = RigWorld {
            world,
            base,
            shaft,
            plate,
            rows,
            ring,
            base_inertia,
            j1,
            j2,
            state: [(0.0, 0.0); 3],
            damping: [0.0; 2],
            friction: [0.0; 2],
            loads: BodyLoads::default(),
            viscous: [0.0; 2],
            base_acceleration: 0.0,
        };
        rig.place_ring();
        rig
    }

    /// Reads the bodies' angles and speeds into `state`, each angle unwound near its last. A
    /// body whose state went non-finite in the step is held and disabled by rapier (its
    /// quarantine): the rig's state then reads NaN, so that the run stops as diverged.
    fn read_bodies(&mut self) {
        if !self.world.quarantine().is_empty() {
            self.state = [(f64::NAN, f64::NAN); 3];
            return;
        }
        let handles = [self.base, self.shaft, self.plate];
        for (k, h) in handles.into_iter().enumerate() {
            let rb = &self.world.bodies[h];
            // A rotation about y alone: the quaternion (0, sin(θ/2), 0, cos(θ/2)).
            let r = rb.rotation();
            let theta = 2.0 * r.y.atan2(r.w);
            self.state[k] = (unwind(theta, self.state[k].0), rb.angvel().y);
        }
    }

    /// (q, q̇) of one DoF [rad, rad/s].
    pub fn dof(&self, d: Dof) -> (f64, f64) {
        let [b, s, p] = self.state;
        match d {
            Dof::Shaft => (s.0 - b.0, s.1 - b.1),
            Dof::Plate => (p.0 - s.0, p.1 - s.1),
        }
    }

    /// Puts the bodies at the base's (θ0, θ̇0) and the DoFs' `q` = (q, q̇) [shaft, plate].
    fn place(&mut self, base: (f64, f64), q: [(f64, f64); 2]) {
        let shaft = (base.0 + q[0].0, base.1 + q[0].1);
        let plate = (shaft.0 + q[1].0, shaft.1 + q[1].1);
        let mut bodies = vec![(self.shaft, shaft), (self.plate, plate)];
        if self.base_inertia.is_some() {
            bodies.push((self.base, base));
        }
        for (h, (theta, omega)) in bodies {
            let rb = &mut self.world.bodies[h];
            rb.set_rotation(Rotation::from_rotation_y(theta), false);
            rb.set_angvel(Vector::Y * omega, false);
        }
        self.state = [base, shaft, plate];
        self.read_bodies();
        self.place_ring();
    }

    /// The ring's body on the shaft: turned with it, at x from plate 1 along the axis.
    fn place_ring(&mut self) {
        if let Some((h, x)) = self.ring {
            let rotation = *self.world.bodies[self.shaft].rotation();
            self.world.bodies[h]
                .set_position(Pose::from_parts(Vector::new(0.0, x, 0.0), rotation), false);
        }
    }

    /// Per-DoF viscous coefficient [N·m·s/rad].
    pub fn set_damping(&mut self, d: Dof, c: f64) {
        self.damping[d.index()] = c;
    }

    /// Solves the dry-friction rows with [`PGS_PASSES_STUCK`] passes per substep when both DoFs
    /// may stick, else with [`PGS_PASSES_SLIDING`].
    pub fn set_both_may_stick(&mut self, both: bool) {
        self.world
            .integration_parameters
            .num_internal_pgs_iterations = if both {
            PGS_PASSES_STUCK
        } else {
            PGS_PASSES_SLIDING
        };
    }

    /// Per-DoF dry-friction bound [N·m].
    pub fn set_friction(&mut self, d: Dof, m: f64) {
        let i = d.index();
        if self.friction[i] != m {
            self.friction[i] = m;
            let row = self
                .world
                .impulse_joints
                .get_mut(self.rows[i], false)
                .expect("row");
            row.data.set_motor_max_force(JointAxis::AngY, m);
        }
    }

    /// Sets q and q̇ of one DoF; the other DoF's (q, q̇) stay.
    pub fn set_state(&mut self, d: Dof, q: f64, qd: f64) {
        let mut dofs = [self.dof(Dof::Shaft), self.dof(Dof::Plate)];
        dofs[d.index()] = (q, qd);
        self.place(self.base(), dofs);
    }

    /// Places the armature ring at `x` [m] from electromagnet plate 1 (the clutch element's
    /// ring position). A no-op without a ring body.
    pub fn set_ring(&mut self, x: f64) {
        if let Some((_, at)) = &mut self.ring {
            if *at != x {
                *at = x;
                self.place_ring();
            }
        }
    }

    /// The ring body's position from plate 1 [m] and its twist against the shaft [rad] (0:
    /// it turns with the shaft), read from the bodies' poses; `None` without a ring body.
    pub fn ring(&self) -> Option<(f64, f64)> {
        let (b, _) = self.ring?;
        let pose = self.world.bodies[b].position();
        let twist = self.world.bodies[self.shaft].rotation().inverse() * pose.rotation;
        Some((pose.translation.y, twist.to_axis_angle().1))
    }

    /// Absolute rig angles and speeds (θ1, θ̇1, θ2, θ̇2).
    pub fn angles(&self) -> (f64, f64, f64, f64) {
        let [_, s, p] = self.state;
        (p.0, p.1, s.0, s.1)
    }

    /// Base angle and speed (θ0, θ̇0) [rad, rad/s]; (0, 0) on a fixed base.
    pub fn base(&self) -> (f64, f64) {
        self.state[0]
    }

    /// Places a driven base at θ0 with speed θ̇0 (the initial state), the DoFs' (q, q̇) kept. A
    /// no-op on a fixed base.
    pub fn set_base(&mut self, theta0: f64, omega0: f64) {
        if self.base_inertia.is_some() {
            let dofs = [self.dof(Dof::Shaft), self.dof(Dof::Plate)];
            self.place((theta0, omega0), dofs);
        }
    }

    /// Drives the base through the coming step toward the speed `omega_next` [rad/s] at its
    /// end: the torque J_b (ω_next − θ̇0)/dt, constant over rapier's substeps, gives the base
    /// the step's mean acceleration of the prescribed motion, and the shaft and plate feel it
    /// through their rows. The speed is corrected every step; the angle is integrated by
    /// rapier like the shaft's and plate's (no reset, which would drag them without their
    /// inertia), within dt/(2 n_substeps) · |θ̇0| of θ0(t). A no-op on a fixed base.
    pub fn drive_base(&mut self, omega_next: f64) {
        let Some(jb) = self.base_inertia else {
            return;
        };
        let dt = self.world.integration_parameters.dt;
        self.base_acceleration = (omega_next - self.base().1) / dt;
        let torque = jb * self.base_acceleration;
        let rb = &mut self.world.bodies[self.base];
        rb.reset_torques(false);
        rb.add_torque(Vector::Y * torque, false);
    }
    /// Lead τ [s] at which a state-dependent torque held over the step is evaluated, at
    /// q + τ q̇: rapier's n substeps (one per solver iteration, times the step's `parts`)
    /// move q by dt q̇ + dt² a (n + 1)/(2n) under a held acceleration a, so τ = dt (n − 1)/(2n)
    /// makes the step's map of a linear spring area-preserving (determinant 1, like symplectic
    /// Euler's at n = 1, τ = 0), where the torque at q gains 0.375 (ω0 dt)² of the energy per
    /// step at n = 4.
    pub fn held_torque_lead(&self, parts: usize) -> f64 {
        let p = &self.world.integration_parameters;
        let n = (p.num_solver_iterations * parts) as f64;
        p.dt * (n - 1.0) / (2.0 * n)
    }

    /// Fraction of the last step's velocity change by which a step's end velocity is
    /// extrapolated to the step's end time: rapier's n substeps leave q̇ at the middle of the
    /// last substep, dt/(2n) behind q (measured on a linear spring with the held torque's
    /// lead: −dt a/(2n), and 1e-7 rad/s after this correction at ω0 dt = 1.1e-3), so
    /// q̇(t_k) ≈ q̇_k + (q̇_k − q̇_(k−1))/(2n), with n the substeps of the step's `parts`.
    pub fn velocity_extrapolation(&self, parts: usize) -> f64 {
        0.5 / (self.world.integration_parameters.num_solver_iterations * parts) as f64
    }

    /// Generalized mass matrix M of (θ2 − θ0, θ1 − θ2) [kg·m²], from T = ½ J2 θ̇2² + ½ J1 θ̇1²
    /// with the base held.
    fn mass_matrix(&self) -> [[f64; 2]; 2] {
        [[self.j1 + self.j2, self.j1], [self.j1, self.j1]]
    }

    /// Generalized accelerations [rad/s²] of the shaft and plate DoFs, M q̈ = Q + F, at the
    /// present velocities under the set torques with `offset` [N·m] more on the plate and the
    /// shaft,
    /// the viscous damping, the base's acceleration and the dry-friction bounds `bound` [N·m]:
    /// a sliding DoF's F is −bound sign(q̇); a DoF at rest is held (q̈ = 0) while the torque
    /// holding it is within its bound, else it breaks away against its bound (the two rows'
    /// Coulomb problem, by enumeration). A sliding DoF that this q̈ stops within a substep
    /// counts as at rest.
    fn friction_accelerations(&self, bound: [f64; 2], offset: BodyLoads) -> [f64; 2] {
        let m = self.mass_matrix();
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let damping = self.damping;
        let v = [self.dof(Dof::Shaft).1, self.dof(Dof::Plate).1];
        let (torques, offset) = (self.loads.generalized(), offset.generalized());
        let q = [0, 1]
            .map(|i| torques[i] + offset[i] - damping[i] * v[i] - m[i][0] * self.base_acceleration);
        let solve = |free: [bool; 2], f: [f64; 2]| {
            let r = [q[0] + f[0], q[1] + f[1]];
            match free {
                [true, true] => [
                    (m[1][1] * r[0] - m[0][1] * r[1]) / det,
                    (m[0][0] * r[1] - m[1][0] * r[0]) / det,
                ],
                [true, false] => [r[0] / m[0][0], 0.0],
                [false, true] => [0.0, r[1] / m[1][1]],
                [false, false] => [0.0, 0.0],
            }
        };
        // λ_i = (M q̈)_i − Q_i: the torque that holds DoF i.
        let holding = |a: [f64; 2], i: usize| m[i][0] * a[0] + m[i][1] * a[1] - q[i];
        // The Coulomb problem with the DoFs `rest` at rest: hold all, one or none of them; one
        // that breaks away moves against λ.
        let coulomb = |rest: [bool; 2]| {
            let sliding = [0, 1].map(|i| {
                if rest[i] {
                    0.0
                } else {
                    -bound[i] * v[i].signum()
                }
            });
            let held = solve(rest.map(|r| !r), sliding);
            let lambda = [holding(held, 0), holding(held, 1)];
            let mut a = held;
            for hold in [rest, [rest[0], false], [false, rest[1]], [false; 2]] {
                let mut f = sliding;
                for i in 0..2 {
                    if rest[i] && !hold[i] {
                        f[i] = bound[i] * lambda[i].signum();
                    }
                }
                a = solve(hold.map(|h| !h), f);
                let consistent = (0..2).all(|i| {
                    !rest[i]
                        || (hold[i] && holding(a, i).abs() <= bound[i])
                        || (!hold[i] && a[i] * lambda[i] < 0.0)
                });
                if consistent {
                    break;
                }
            }
            a
        };
        let rest = v.map(|x| x.abs() < STICK_SPEED);
        let a = coulomb(rest);
        // A DoF that stops within a substep is at rest, as rapier's friction row holds it
        // then: the forces do not stay put over that substep.
        let h = self.substep();
        let stops = [0, 1].map(|i| rest[i] || (v[i] * a[i] < 0.0 && v[i].abs() < h * a[i].abs()));
        if stops == rest {
            return a;
        }
        coulomb(stops)
    }

    /// Generalized impulse [N·m·s] the dry-friction rows (bearings and clamps) gave the shaft
    /// and plate DoFs over the step just taken, from their momentum balance: M Δq̇ less the
    /// held torques (the external and the viscous ones) and the base's drive, over dt; `qd0`
    /// the DoFs' speeds at the step's start [rad/s].
    pub fn dry_friction_impulse(&self, qd0: [f64; 2]) -> [f64; 2] {
        let m = self.mass_matrix();
        let dt = self.world.integration_parameters.dt;
        let v = [self.dof(Dof::Shaft).1, self.dof(Dof::Plate).1];
        let torques = self.loads.generalized();
        [0, 1].map(|i| {
            let momentum = m[i][0] * (v[0] - qd0[0]) + m[i][1] * (v[1] - qd0[1]);
            momentum - dt * (torques[i] + self.viscous[i] - m[i][0] * self.base_acceleration)
        })
    }

    /// Inertia [kg·m²] a dry-friction row meets when it stops its DoF at once: J2 for the shaft
    /// and the reduced J1 J2/(J1 + J2) for the plate while the other DoF is free (1/(M⁻¹)_ii),
    /// J1 + J2 and J1 while the other is held (M_ii).
    pub fn stopping_inertia(&self, d: Dof, other_held: bool) -> f64 {
        let m = self.mass_matrix();
        let i = match d {
            Dof::Shaft => 0,
            Dof::Plate => 1,
        };
        if other_held {
            m[i][i]
        } else {
            let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
            det / m[1 - i][1 - i]
        }
    }

    /// Substep h = dt / n [s].
    pub fn substep(&self) -> f64 {
        let p = &self.world.integration_parameters;
        p.dt / p.num_solver_iterations as f64
    }

    /// Restarts the velocities where the held external loads jump at the step's start: the
    /// dry-friction bounds from `last` to `bound` [N·m] (per DoF: shaft, plate) and the torques
    /// on the bodies (the motor's, the elements') by `jump` [N·m]. Rapier's substeps are symplectic
    /// Euler, so q̇ lags q by half a substep h = dt/n and a load changed at the step acts on q̇
    /// from h/2 before it: a clamp engaging on a sliding DoF took (h/2) ΔM_c |q̇| more energy
    /// than it did work, a clutch released its DoF h/2 early, and the motor's step-to-step
    /// changes did (h/2) Σ ΔM_d θ̇1 more work than M_d Δθ1. The leapfrog's restart,
    ///
    /// q̇ ← q̇ + (h/2) (q̈_last − q̈),
    ///
    /// with q̈_last and q̈ the accelerations under the last and the new loads
    /// ([`RigWorld::friction_accelerations`]), makes the jump act at the step's start. The
    /// springs' held torques are not restarted: their lead ([`RigWorld::held_torque_lead`])
    /// already makes their map area-preserving.
    pub fn restart_at_jump(&mut self, last: [f64; 2], bound: [f64; 2], jump: BodyLoads) {
        if last == bound && jump == BodyLoads::default() {
            return;
        }
        let back = BodyLoads {
            plate: -jump.plate,
            shaft: -jump.shaft,
        };
        let (a_last, a) = (
            self.friction_accelerations(last, back),
            self.friction_accelerations(bound, BodyLoads::default()),
        );
        let half = 0.5 * self.substep();
        let dv = [0, 1].map(|i| half * (a_last[i] - a[i]));
        // The poses stay: only the speeds change, the plate's with the shaft's.
        for (k, h, dv) in [(1, self.shaft, dv[0]), (2, self.plate, dv[0] + dv[1])] {
            let omega = self.state[k].1 + dv;
            self.world.bodies[h].set_angvel(Vector::Y * omega, false);
            self.state[k].1 = omega;
        }
    }

    /// Replaces the external torques about y: `plate` and `shaft` [N·m].
    pub fn set_torques(&mut self, plate: f64, shaft: f64) {
        self.loads = BodyLoads { plate, shaft };
    }

    /// One rapier step under the external torques and the viscous ones, −d q̇ on each DoF at
    /// the step's start, held over the step like the springs' (explicit: the config keeps
    /// d dt / J ≤ 1 with J the DoF's inertia with the other DoF free, [`max_viscous_step`], so
    /// that a damper never reverses its DoF's speed within a step). The plate DoF's acts +Q on
    /// the plate and −Q on the shaft; the shaft DoF's on the shaft (its reaction on a driven
    /// base, like spring 2's, is left out: the base's inertia is 1e6 (J1 + J2)).
    pub fn step(&mut self) {
        let v = [self.dof(Dof::Shaft).1, self.dof(Dof::Plate).1];
        self.viscous = [0, 1].map(|i| -self.damping[i] * v[i]);
        let [qs, qp] = self.viscous;
        for (h, m) in [
            (self.plate, self.loads.plate + qp),
            (self.shaft, self.loads.shaft + qs - qp),
        ] {
            let rb = &mut self.world.bodies[h];
            rb.reset_torques(false);
            rb.add_torque(Vector::Y * m, false);
        }
        self.world.step();
        self.read_bodies();
        self.place_ring();
    }
}

/// A body's name and its triangle mesh: the vertices in its frame and the triangles' indices.
pub type BodyMesh = (&'static str, Vec<[f32; 3]>, Vec<[u32; 3]>);

/// The shapes the viewers draw for the rig's bodies (base, shaft, armature ring, plate), as
/// parry3d shapes turned into triangle meshes in each body's frame, the rig axis along y.
/// The thesis gives inertias, not drawings: the sizes are only plausible, and the discs have
/// eight sides so that their rotation shows.
pub fn body_meshes() -> [BodyMesh; 4] {
    use parry3d_f64::shape::{Cuboid, Cylinder};
    let f32s = |(v, t): (Vec<Vector>, Vec<[u32; 3]>)| -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
        (
            v.iter()
                .map(|p| [p.x as f32, p.y as f32, p.z as f32])
                .collect(),
            t,
        )
    };
    let (base_v, base_t) = f32s(Cuboid::new(Vector::new(0.25, 0.02, 0.25)).to_trimesh());
    let (shaft_v, shaft_t) = f32s(Cylinder::new(0.15, 0.012).to_trimesh(8));
    let (ring_v, ring_t) = f32s(Cylinder::new(0.003, 0.08).to_trimesh(8));
    let (plate_v, plate_t) = f32s(Cylinder::new(0.01, 0.2).to_trimesh(8));
    [
        ("base", base_v, base_t),
        ("shaft", shaft_v, shaft_t),
        ("ring", ring_v, ring_t),
        ("plate", plate_v, plate_t),
    ]
}
