//! The headless bevy schedule: one `app.update()` is one physics step dt, with the named
//! sets in fixed order sense → control → actuate → physics → record, single-threaded.

use std::sync::Mutex;

use bevy::app::{App, Plugin, PluginGroup, PluginGroupBuilder};
use bevy::ecs::prelude::*;
use bevy::ecs::schedule::{
    IntoScheduleConfigs, Schedule, ScheduleLabel, SingleThreadedExecutor, SystemSet,
};
use fours_model::{Decision, Observation, SwitchState, SwitchingLaw};

use crate::config::{ClutchModel, MotorModel, RigConfig, SpiralSpringConfig};
use crate::elements::clutch::{CapacityParts, ClutchPair};
use crate::elements::encoder::{quantise, VelocityEstimator};
use crate::elements::motor::DcMotor;
use crate::elements::spring;
use crate::physics::{BodyLoads, Dof, RigWorld, STICK_SPEED};

/// The schedule run by `app.update()`.
#[derive(ScheduleLabel, Clone, Debug, PartialEq, Eq, Hash)]
pub struct RigStep;

/// The named stages, chained in this order.
#[derive(SystemSet, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Advances the clock to the step about to be taken.
    Clock,
    Sense,
    Control,
    Actuate,
    Physics,
    Record,
}

/// Something the run reports.
#[derive(Clone, Debug, PartialEq)]
pub enum RigEvent {
    /// The law changed S at a sampling instant, or at the first step at or after a switch it
    /// scheduled inside a period.
    Command { t: f64, state: SwitchState },
    /// Clutch `clutch` (1: shaft–plate, 2: shaft–base) holds the relative rotation (seated and
    /// stuck) `delay` [s] after the command that asked for it.
    Locked { t: f64, clutch: u8, delay: f64 },
    /// A locked clutch started slipping (Eq. 4.15 violated: the torque through it exceeded
    /// its clamping torque); `torque` = |M_k1| + |M_k2| [N·m], `capacity` = M_c [N·m].
    SlipStart {
        t: f64,
        clutch: u8,
        torque: f64,
        capacity: f64,
    },
    /// The slipping clutch stuck again.
    SlipEnd { t: f64, clutch: u8 },
    /// |M_k| of spring `spring` exceeded M_kmax (Eq. 4.23).
    SpringOverload { t: f64, spring: u8, torque: f64 },
}

/// Energy books since t = 0 [J].
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct RigBooks {
    /// Work of the motor torque on the plate ∫ M_d θ̇1 dt.
    pub motor_work: f64,
    /// Work of a driven base on the shaft and plate ∫ M_0 θ̇0 dt, M_0 the torque it passes
    /// through spring 2, bearing 2 and clutch 2 (0 on a fixed base).
    pub base_work: f64,
    /// Kinetic energy ½ J1 θ̇1² + ½ J2 θ̇2² now.
    pub kinetic: f64,
    /// Spring potential energy now.
    pub springs: f64,
    /// Mechanical energy at t = 0.
    pub initial: f64,
    /// Viscous bearing losses ∫ d q̇² dt.
    pub viscous: f64,
    /// Coulomb bearing losses ∫ M_fc |q̇| dt.
    pub coulomb: f64,
    /// Clutch slip losses ∫ M_c |q̇| dt.
    pub slip: f64,
    /// Work of user elements' torques on the plate and the shaft ∫ (M_p θ̇1 + M_s θ̇2) dt,
    /// negative for an element that dissipates ([`BodyTorques`]).
    pub elements: f64,
}

impl RigBooks {
    /// initial + motor work − (kinetic + springs + losses) [J]: zero for closed books.
    pub fn residual(&self) -> f64 {
        self.initial + self.motor_work + self.base_work + self.elements
            - (self.kinetic + self.springs + self.viscous + self.coulomb + self.slip)
    }
}

/// Every signal at one sampling instant t_n.
#[derive(Clone, Debug, PartialEq)]
pub struct RigSample {
    pub n: u64,
    pub t: f64,
    /// Plate angle θ1 and speed θ̇1, shaft angle θ2 and speed θ̇2 [rad, rad/s].
    pub theta1: f64,
    pub omega1: f64,
    pub theta2: f64,
    pub omega2: f64,
    /// u1 = θ1 − θ2, u2 = θ2 − θ0 [rad] (Eq. 4.2, 6.4).
    pub u1: f64,
    pub u2: f64,
    /// Base angle θ0 [rad] (0 on a fixed base).
    pub theta0: f64,
    /// The commanded switch state in force before t_n (its bits [s1, s2]: `state.bits()`).
    pub state: SwitchState,
    /// Coil currents i_em1, i_em2 [A] (0 for ideal clutches).
    pub coil_currents: [f64; 2],
    /// Ring position from plate 1 [m] (ideal clutches: 0 or the gap).
    pub ring_x: f64,
    /// Clamping capacity of clutch 1 and 2 [N·m].
    pub clutch_capacity: [f64; 2],
    /// Spring torques M_k1, M_k2 [N·m] (Eq. 4.3).
    pub spring_torques: [f64; 2],
    /// Spring energies V1, V2 [J], the housing contact's included.
    pub spring_energies: [f64; 2],
    /// Motor torque M_d [N·m] and current [A].
    pub motor_torque: f64,
    pub motor_current: f64,
    pub books: RigBooks,
}

/// The rig's parameters, for the systems that need them while it runs.
#[derive(Resource)]
pub(crate) struct Rig(pub(crate) RigConfig);

#[derive(Resource)]
pub struct Physics(pub RigWorld);

/// The step being taken: k, from t = k dt to (k + 1) dt. [`Stage::Clock`] advances it; an
/// element reads it for its time.
#[derive(Resource)]
pub struct Clock {
    pub(crate) k: u64,
    /// The step the next update takes.
    next: u64,
    /// The physics step dt [s].
    dt: f64,
}

impl Clock {
    /// The step k being taken.
    pub fn step(&self) -> u64 {
        self.k
    }
    /// Its start t = k dt [s].
    pub fn time(&self) -> f64 {
        self.k as f64 * self.dt
    }
}

fn advance_clock(mut clock: ResMut<Clock>) {
    clock.k = clock.next;
    clock.next += 1;
}

/// The clock, and the rig's parameters as the resource [`Rig`].
pub struct ClockPlugin {
    pub config: RigConfig,
}
impl Plugin for ClockPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(Rig(self.config.clone()))
            .insert_resource(Clock {
                k: 0,
                next: 0,
                dt: self.config.dt(),
            })
            .add_systems(RigStep, advance_clock.in_set(Stage::Clock));
    }
}

#[derive(Resource)]
pub(crate) struct Law(pub(crate) Mutex<Box<dyn SwitchingLaw>>);

/// What the controller sampled at the last sampling instant.
#[derive(Resource, Default)]
pub(crate) struct Measured(pub(crate) Observation);

/// The law's output held over the sampling period.
#[derive(Resource)]
pub(crate) struct Command {
    pub(crate) decision: Decision,
    pub(crate) since: f64,
}

/// Torques and clamp bounds the actuators produced for this step.
#[derive(Resource, Default)]
pub(crate) struct Actuation {
    pub(crate) motor_torque: f64,
    pub(crate) motor_current: f64,
    /// Clamping capacity of clutch 1 (plate DoF) and clutch 2 (shaft DoF) [N·m], the mean
    /// over the step, and its means over the step's equal parts.
    pub(crate) capacity: [f64; 2],
    pub(crate) capacity_parts: CapacityParts,
}

#[derive(Resource, Default)]
pub(crate) struct Books(pub(crate) RigBooks);

/// Torques that user elements (bevy plugins added to the app, e.g. plugins/air-drag) apply
/// to the plate and the shaft over the next step [N·m], about the rig axis. Each element adds
/// its share in [`Stage::Actuate`], reading [`Physics`]; the physics stage applies the sum,
/// books its work in [`RigBooks::elements`] and clears it. Its step-to-step changes are
/// restarted as the motor's are ([`RigWorld::restart_at_jump`]).
#[derive(Resource, Default, Copy, Clone, Debug, PartialEq)]
pub struct BodyTorques {
    pub plate: f64,
    pub shaft: f64,
}

#[derive(Resource, Default)]
pub(crate) struct Outbox {
    pub(crate) samples: Vec<RigSample>,
    pub(crate) events: Vec<RigEvent>,
}

/// Element: spiral spring on one DoF.
#[derive(Component)]
pub(crate) struct SpiralSpring {
    pub(crate) index: u8,
    pub(crate) dof: Dof,
    pub(crate) cfg: SpiralSpringConfig,
    pub(crate) overloaded: bool,
}

/// Element: bearing friction on one DoF.
#[derive(Component)]
pub(crate) struct Bearing {
    pub(crate) dof: Dof,
    pub(crate) viscous: f64,
    pub(crate) coulomb: f64,
}

/// Element: the clutch pair (ideal or electromagnetic) and its lock/slip tracking.
#[derive(Component)]
pub(crate) struct Clutches {
    pub(crate) model: ClutchModel,
    pub(crate) pair: Option<ClutchPair>,
    /// Per clutch: locked (seated and stuck), slipping.
    pub(crate) locked: [bool; 2],
    pub(crate) slipping: [bool; 2],
}

/// Element: the DC motor (None: ideal torque source).
#[derive(Component)]
pub(crate) struct Motor(pub(crate) Option<(crate::elements::motor::DcMotorConfig, DcMotor)>);

/// Element: the encoders with the controller's velocity estimator.
#[derive(Component)]
pub(crate) struct Encoders {
    pub(crate) cfg: Option<crate::config::EncoderConfig>,
    pub(crate) plate: VelocityEstimator,
}

/// Where an ideal clutch's ring is drawn on plate 2 [m]: the thesis's working air gap.
const IDEAL_RING_TRAVEL: f64 = fours_model::thesis::table_4_1::AIR_GAP;

fn dt(scene: &RigConfig) -> f64 {
    scene.dt()
}

/// Whether step `k` starts (or ends) at a sampling instant.
fn at_sample(k: u64, rig: &RigConfig) -> bool {
    k.is_multiple_of(rig.steps_per_sample as u64)
}

/// Which clutch the state asks for: S = [1, 0] clamps the shaft to the base (clutch 2),
/// S = [0, 1] to the plate (clutch 1); S = [1, 1] releases both (Sec. 4.2.2).
fn powered(state: SwitchState) -> [bool; 2] {
    match state {
        SwitchState::K1 => [false, true],
        SwitchState::K2 => [true, false],
        SwitchState::Both => [false, false],
    }
}

// ---------------------------------------------------------------- sense

fn sense(
    rig: Res<Rig>,
    clock: Res<Clock>,
    phys: Res<Physics>,
    applied: Res<Applied>,
    act: Res<Actuation>,
    mut enc: Query<&mut Encoders>,
    mut measured: ResMut<Measured>,
) {
    let s = &rig.0;
    if !at_sample(clock.k, s) {
        return;
    }
    let (th1, w1, th2, _) = phys.0.angles();
    // The ideal sensor's velocity at t_n: rapier's velocity after a step lags its angles by
    // half a substep (second order after the extrapolation; exact at t = 0).
    let w1 = if clock.k == 0 {
        w1
    } else {
        w1 + phys
            .0
            .velocity_extrapolation(act.capacity_parts.as_slice().len())
            * (w1 - applied.omega1_0)
    };
    // A plate stuck on its dry friction creeps through the solver (≈ 1e-8 rad/s): the ideal
    // sensor reads it at rest, as the lumped model's θ̇1 = 0.
    let w1 = if w1.abs() < STICK_SPEED { 0.0 } else { w1 };
    let n = clock.k / s.steps_per_sample as u64;
    let t = n as f64 * s.ts;
    // The base motion is prescribed, so the controller knows it exactly.
    let (x0, v0) = phys.0.base();
    for mut e in &mut enc {
        let obs = match e.cfg {
            None => Observation {
                n,
                t,
                x1: th1,
                v1: w1,
                x2: th2,
                x0,
                v0,
            },
            Some(c) => {
                let q1 = quantise(th1, c.counts_plate);
                let v1 = e.plate.update(q1, s.ts);
                Observation {
                    n,
                    t,
                    x1: q1,
                    v1,
                    x2: quantise(th2, c.counts_shaft),
                    x0,
                    v0,
                }
            }
        };
        measured.0 = obs;
    }
}

/// The encoders (none: ideal sensors) and the controller's sampling of them.
pub struct SensePlugin {
    pub encoders: Option<crate::config::EncoderConfig>,
}
impl Plugin for SensePlugin {
    fn build(&self, app: &mut App) {
        app.world_mut().spawn(Encoders {
            cfg: self.encoders,
            plate: VelocityEstimator::default(),
        });
        app.init_resource::<Measured>()
            .init_resource::<Actuation>()
            .add_systems(RigStep, sense.in_set(Stage::Sense));
    }
}

// ---------------------------------------------------------------- control

fn control(
    rig: Res<Rig>,
    clock: Res<Clock>,
    law: Res<Law>,
    measured: Res<Measured>,
    mut cmd: ResMut<Command>,
    mut out: ResMut<Outbox>,
) {
    // A switch the law scheduled inside the period acts at the first step at or after it.
    let t = clock.k as f64 * dt(&rig.0);
    if let Some(sw) = cmd.decision.scheduled.filter(|sw| sw.t <= t) {
        cmd.decision.scheduled = None;
        if sw.state != cmd.decision.state {
            cmd.since = t;
            out.events.push(RigEvent::Command { t, state: sw.state });
            cmd.decision.state = sw.state;
        }
    }
    if !at_sample(clock.k, &rig.0) {
        return;
    }
    let d = law.0.lock().expect("law").decide(&measured.0);
    if d.state != cmd.decision.state || clock.k == 0 {
        cmd.since = measured.0.t;
        out.events.push(RigEvent::Command {
            t: measured.0.t,
            state: d.state,
        });
    }
    cmd.decision = d;
}

/// The switching law, deciding at each sampling instant; S = [1, 0] until its first decision.
pub struct ControlPlugin {
    /// Taken by `build`: a law keeps state, so one app has its own.
    pub law: Mutex<Option<Box<dyn SwitchingLaw>>>,
}
impl Plugin for ControlPlugin {
    fn build(&self, app: &mut App) {
        let law = self.law.lock().expect("law").take().expect("a law, once");
        app.insert_resource(Law(Mutex::new(law)))
            .insert_resource(Command {
                decision: Decision::held(SwitchState::K1, 0.0),
                since: 0.0,
            })
            .add_systems(RigStep, control.in_set(Stage::Control));
    }
}

// ---------------------------------------------------------------- actuate

fn actuate_clutches(
    rig: Res<Rig>,
    cmd: Res<Command>,
    mut q: Query<&mut Clutches>,
    mut act: ResMut<Actuation>,
    mut phys: ResMut<Physics>,
) {
    let h = dt(&rig.0);
    let want = powered(cmd.decision.state);
    for mut c in &mut q {
        let c = &mut *c;
        act.capacity_parts = match (&c.model, c.pair.as_mut()) {
            (ClutchModel::Ideal { capacity }, _) => {
                CapacityParts::whole(want.map(|p| if p { *capacity } else { 0.0 }))
            }
            (ClutchModel::Electromagnetic(cfg), Some(pair)) => {
                let parts = pair.advance_parts(cfg, want, h);
                phys.0.set_ring(pair.x);
                parts
            }
            _ => CapacityParts::default(),
        };
        act.capacity = act.capacity_parts.mean();
    }
}

fn actuate_motor(
    rig: Res<Rig>,
    clock: Res<Clock>,
    phys: Res<Physics>,
    mut q: Query<&mut Motor>,
    mut act: ResMut<Actuation>,
) {
    let s = &rig.0;
    let h = s.dt();
    let t0 = clock.k as f64 * h;
    for mut m in &mut q {
        match m.0.as_mut() {
            // Ideal: the mean of M_d over the step (midpoint).
            None => {
                act.motor_torque = s.disturbance.force(t0 + 0.5 * h);
                act.motor_current = 0.0;
            }
            Some((cfg, motor)) => {
                // The back-emf follows the plate's speed relative to the stator on the base.
                let (_, w1, _, _) = phys.0.angles();
                let w_rel = w1 - phys.0.base().1;
                act.motor_torque = motor.advance(cfg, t0, h, w_rel, |t| s.disturbance.force(t));
                act.motor_current = motor.current;
            }
        }
    }
}

/// The clutch pair: ideal, or electromagnetic with its ring seated on clutch 2 (S = [1, 0]).
pub struct ClutchPlugin {
    pub model: ClutchModel,
    pub pair: Option<ClutchPair>,
}
impl Plugin for ClutchPlugin {
    fn build(&self, app: &mut App) {
        app.world_mut().spawn(Clutches {
            model: self.model.clone(),
            pair: self.pair.clone(),
            locked: [false; 2],
            slipping: [false; 2],
        });
        app.init_resource::<Actuation>()
            .add_systems(RigStep, actuate_clutches.in_set(Stage::Actuate));
    }
}

/// The motor: an ideal torque source, or the DC motor with its current loop.
pub struct MotorPlugin {
    pub model: MotorModel,
}
impl Plugin for MotorPlugin {
    fn build(&self, app: &mut App) {
        let motor = match &self.model {
            MotorModel::Ideal => None,
            MotorModel::CurrentLoop(c) => Some((c.clone(), DcMotor::default())),
        };
        app.world_mut().spawn(Motor(motor));
        app.init_resource::<Actuation>()
            .add_systems(RigStep, actuate_motor.in_set(Stage::Actuate));
    }
}

// ---------------------------------------------------------------- physics

/// Per-step record of what the physics stage applied, for the books.
#[derive(Resource, Default)]
pub(crate) struct Applied {
    /// Dry-friction bound per DoF [shaft, plate] and its clutch share, over the part of the
    /// step being taken (see [`CapacityParts`]), and the bearings' share.
    pub(crate) bound: [f64; 2],
    pub(crate) coulomb: [f64; 2],
    /// The bound rose at this part's start (a clamp engaging).
    pub(crate) rose: [bool; 2],
    pub(crate) clutch: [f64; 2],
    pub(crate) damping: [f64; 2],
    /// q and q̇ before the step's part being taken [shaft, plate].
    pub(crate) q0: [f64; 2],
    pub(crate) qd0: [f64; 2],
    pub(crate) theta1_0: f64,
    /// θ̇1 before the step.
    pub(crate) omega1_0: f64,
    /// Angular momentum J1 θ̇1 + J2 θ̇2 and base angle θ0 before the step.
    pub(crate) momentum_0: f64,
    /// |Torque| [N·m] each DoF's dry-friction row transmitted over the step's last part.
    pub(crate) transmitted: [f64; 2],
    pub(crate) base_0: f64,
    /// Motor torque M_d held over the step [N·m].
    pub(crate) motor: f64,
    /// The user elements' torques held over the step, and θ2 before it.
    pub(crate) elements: BodyTorques,
    pub(crate) theta2_0: f64,
}

// a bevy system: one parameter per resource it reads
#[allow(clippy::too_many_arguments)]
fn apply_loads(
    rig: Res<Rig>,
    clock: Res<Clock>,
    mut phys: ResMut<Physics>,
    act: Res<Actuation>,
    mut springs: Query<&mut SpiralSpring>,
    bearings: Query<&Bearing>,
    mut applied: ResMut<Applied>,
    mut elements: ResMut<BodyTorques>,
    mut out: ResMut<Outbox>,
) {
    let w = &mut phys.0;
    let h = rig.0.dt();
    let el = std::mem::take(&mut *elements);
    let t = clock.k as f64 * h;
    if let Some(b) = &rig.0.base {
        w.drive_base(b.velocity(t + h));
    }
    applied.base_0 = w.base().0;
    // Spring torques, held over the step and so taken at the lead deflection: M_k on the DoF
    // acts −M_k on the child flange, +M_k on the parent.
    let lead = w.held_torque_lead(act.capacity_parts.as_slice().len());
    let (mut plate, mut shaft) = (act.motor_torque + el.plate, el.shaft);
    for mut sp in &mut springs {
        let (q, qd) = w.dof(sp.dof);
        let m = spring::torque(&sp.cfg, q + lead * qd);
        if m.abs() > sp.cfg.m_kmax {
            if !sp.overloaded {
                out.events.push(RigEvent::SpringOverload {
                    t,
                    spring: sp.index,
                    torque: m,
                });
            }
            sp.overloaded = true;
        } else {
            sp.overloaded = false;
        }
        match sp.dof {
            Dof::Plate => {
                plate -= m;
                shaft += m;
            }
            Dof::Shaft => shaft -= m,
        }
    }
    w.set_torques(plate, shaft);
    applied.coulomb = [0.0; 2];
    applied.damping = [0.0; 2];
    for b in &bearings {
        applied.coulomb[b.dof.index()] += b.coulomb;
        applied.damping[b.dof.index()] += b.viscous;
    }
    for d in [Dof::Shaft, Dof::Plate] {
        w.set_damping(d, applied.damping[d.index()]);
    }
    // The step's first part is rapier's next step ([`step_physics`]); the clamps' and the
    // motor's jumps since the last step act from its start.
    w.world.integration_parameters.dt = h / act.capacity_parts.as_slice().len() as f64;
    let jump = (clock.k > 0).then(|| BodyLoads {
        plate: act.motor_torque + el.plate - (applied.motor + applied.elements.plate),
        shaft: el.shaft - applied.elements.shaft,
    });
    applied.begin_part(w, act.capacity_parts.as_slice()[0], jump);
    applied.motor = act.motor_torque;
    applied.elements = el;
    let (th1, w1, th2, w2) = w.angles();
    applied.theta1_0 = th1;
    applied.theta2_0 = th2;
    applied.omega1_0 = w1;
    applied.momentum_0 = rig.0.j1 * w1 + rig.0.j2 * w2;
}

impl Applied {
    /// Whether both DoFs may stick over the coming part: a DoF may when it has dry friction and
    /// its clutch holds it or it is slow, slower than 1e-3 rad/s, well above the speed of a
    /// stuck DoF (3e-10 rad in 10 s for the plate beside the clamped shaft) and passed within a
    /// few steps at a reversal.
    fn both_may_stick(&self) -> bool {
        let may_stick =
            |i: usize| self.bound[i] > 0.0 && (self.clutch[i] > 0.0 || self.qd0[i].abs() < 1e-3);
        may_stick(0) && may_stick(1)
    }

    /// Readies the coming part of the step: the clamps' capacities `capacity` [N·m] (clutch 1
    /// on the plate DoF, clutch 2 on the shaft DoF) on top of the bearings' dry friction, the
    /// velocities restarted where the bounds or the body torques (`jump` [N·m], `None`: no
    /// restart) change, and the state before the part.
    fn begin_part(&mut self, w: &mut RigWorld, capacity: [f64; 2], jump: Option<BodyLoads>) {
        let last = self.bound;
        self.clutch = [capacity[1], capacity[0]];
        self.bound = [0, 1].map(|i| self.clutch[i] + self.coulomb[i]);
        self.rose = [0, 1].map(|i| self.bound[i] > last[i]);
        for d in [Dof::Shaft, Dof::Plate] {
            w.set_friction(d, self.bound[d.index()]);
        }
        if let Some(jump) = jump {
            w.restart_at_jump(last, self.bound, jump);
        }
        for d in [Dof::Shaft, Dof::Plate] {
            (self.q0[d.index()], self.qd0[d.index()]) = w.dof(d);
        }
        w.set_both_may_stick(self.both_may_stick());
    }
}

/// The rapier step, in the clutches' parts of it ([`CapacityParts`]): each part with its own
/// clamp bounds, restarted where they change ([`RigWorld::restart_at_jump`]), and its own
/// dry-friction work.
fn step_physics(
    rig: Res<Rig>,
    mut phys: ResMut<Physics>,
    act: Res<Actuation>,
    mut applied: ResMut<Applied>,
    mut books: ResMut<Books>,
) {
    let w = &mut phys.0;
    let parts = act.capacity_parts.as_slice();
    let h = rig.0.dt();
    let hp = h / parts.len() as f64;
    for (n, &capacity) in parts.iter().enumerate() {
        if n > 0 {
            applied.begin_part(w, capacity, Some(BodyLoads::default()));
        }
        w.step();
        applied.transmitted = book_dry_friction(w, &applied, hp, &mut books.0);
    }
    w.world.integration_parameters.dt = h;
}

/// Books the work of the dry-friction rows (bearings and clamps) over the part `h` [s] of a
/// step just taken, from the state before it in `applied`; returns the |torque| [N·m] each
/// row transmitted.
fn book_dry_friction(w: &RigWorld, applied: &Applied, h: f64, b: &mut RigBooks) -> [f64; 2] {
    let stuck = |i: usize, qd: f64| qd.abs() < STICK_SPEED && applied.qd0[i].abs() < STICK_SPEED;
    let held = [Dof::Shaft, Dof::Plate].map(|d| stuck(d.index(), w.dof(d).1));
    let impulse = w.dry_friction_impulse(applied.qd0);
    for d in [Dof::Shaft, Dof::Plate] {
        let i = d.index();
        let (q, qd) = w.dof(d);
        let bound = applied.bound[i];
        if !(bound > 0.0 && bound.is_finite()) || held[i] {
            // A DoF stuck through the step (|q̇| below the stick threshold before and after)
            // only creeps through the solver's compliance and transmits less than the bound,
            // so its creep is not booked as friction work.
            continue;
        }
        // Dry friction works with the torque it transmits over the slide: its bound while
        // sliding, less where a clamp far stronger than the load creeps through the solver's
        // compliance (the torque from the DoFs' momentum balance). A clamp that engages and
        // stops its DoF in rapier's first substep (an ideal clutch, or a ring seating on a
        // slow DoF) leaves no slide to show: its work is then the kinetic energy of the stop,
        // ½ J_stop q̇², as for an impulsive stop.
        let v0 = applied.qd0[i];
        let j_stop = w.stopping_inertia(d, held[1 - i]);
        let slide = (q - applied.q0[i]).abs();
        let impulsive = applied.rose[i] && slide < 1e-3 * v0.abs() * w.substep();
        let work = if qd.abs() < STICK_SPEED && impulsive {
            0.5 * j_stop * v0 * v0
        } else {
            bound.min(impulse[i].abs() / h) * slide
        };
        let clutch_share = applied.clutch[i] / bound;
        b.slip += clutch_share * work;
        b.coulomb += (1.0 - clutch_share) * work;
    }
    impulse.map(|x| x.abs() / h)
}

/// Energy books and the clutches' lock/slip state after the step.
// a bevy system: one parameter per resource it reads
#[allow(clippy::too_many_arguments)]
fn account(
    rig: Res<Rig>,
    clock: Res<Clock>,
    phys: Res<Physics>,
    act: Res<Actuation>,
    applied: Res<Applied>,
    cmd: Res<Command>,
    springs: Query<&SpiralSpring>,
    mut clutches: Query<&mut Clutches>,
    mut books: ResMut<Books>,
    mut out: ResMut<Outbox>,
) {
    let s = &rig.0;
    let h = s.dt();
    let w = &phys.0;
    let t = (clock.k + 1) as f64 * h;
    let b = &mut books.0;
    let (th1, w1, th2, w2) = w.angles();
    b.motor_work += act.motor_torque * (th1 - applied.theta1_0);
    let el = applied.elements;
    b.elements += el.plate * (th1 - applied.theta1_0) + el.shaft * (th2 - applied.theta2_0);
    // The base's torque on the shaft and plate: the change of their angular momentum less
    // the motor's and the elements' shares.
    let base_torque =
        (s.j1 * w1 + s.j2 * w2 - applied.momentum_0) / h - act.motor_torque - el.plate - el.shaft;
    b.base_work += base_torque * (w.base().0 - applied.base_0);
    let mut mk = [0.0; 2];
    let mut pot = 0.0;
    for sp in &springs {
        let (q, _) = w.dof(sp.dof);
        pot += spring::energy(&sp.cfg, q);
        mk[(sp.index - 1) as usize] = spring::torque(&sp.cfg, q);
    }
    b.springs = pot;
    b.kinetic = 0.5 * s.j1 * w1 * w1 + 0.5 * s.j2 * w2 * w2;
    let mut rel = [0.0; 2];
    for d in [Dof::Shaft, Dof::Plate] {
        let i = d.index();
        let qd = w.dof(d).1;
        rel[i] = qd;
        b.viscous += applied.damping[i] * qd * qd * h;
    }
    // Clutch j (1: plate DoF, 2: shaft DoF): locked once its ring is seated by command and the
    // DoF has stuck; slipping when a locked clutch's DoF moves again with its friction row at
    // the row's bound (Eq. 4.15). A clamped DoF that moves below it creeps through the solver
    // (above SLIP at T_s/20, with 0.02–0.06 N·m through a 1.83 N·m clamp): no slip.
    const SLIP: f64 = 1e-4;
    let want = powered(cmd.decision.state);
    for mut c in &mut clutches {
        for (j, &wanted) in want.iter().enumerate() {
            let dof_i = if j == 0 { 1 } else { 0 };
            let cap = act.capacity[j];
            let v = rel[dof_i].abs();
            if !wanted || cap <= 0.0 {
                c.locked[j] = false;
                c.slipping[j] = false;
                continue;
            }
            if !c.locked[j] {
                if v < STICK_SPEED {
                    c.locked[j] = true;
                    out.events.push(RigEvent::Locked {
                        t,
                        clutch: (j + 1) as u8,
                        delay: t - cmd.since,
                    });
                }
            } else if !c.slipping[j]
                && v > SLIP
                && applied.transmitted[dof_i] >= 0.999 * applied.bound[dof_i]
            {
                c.slipping[j] = true;
                out.events.push(RigEvent::SlipStart {
                    t,
                    clutch: (j + 1) as u8,
                    torque: mk[0].abs() + mk[1].abs(),
                    capacity: cap,
                });
            } else if c.slipping[j] && v < STICK_SPEED {
                c.slipping[j] = false;
                out.events.push(RigEvent::SlipEnd {
                    t,
                    clutch: (j + 1) as u8,
                });
            }
        }
    }
}

/// The rapier world of the rig's bodies and joints, at the initial state; `ring_x` places an
/// electromagnetic clutch's ring [m].
pub struct PhysicsPlugin {
    pub config: RigConfig,
    pub ring_x: Option<f64>,
}
impl Plugin for PhysicsPlugin {
    fn build(&self, app: &mut App) {
        let c = &self.config;
        let init = c.initial;
        let (th0, w0) = base_state(c);
        let mut rig = RigWorld::new(
            c.j1,
            c.j2,
            c.ring_body(),
            c.dt(),
            c.solver_iterations,
            c.base.is_some(),
        );
        rig.set_base(th0, w0);
        rig.set_state(Dof::Shaft, init.x2 - th0, 0.0);
        rig.set_state(Dof::Plate, init.x1 - init.x2, init.v1 - w0);
        if let Some(x) = self.ring_x {
            rig.set_ring(x);
        }
        app.insert_resource(Physics(rig))
            .init_resource::<Applied>()
            .init_resource::<BodyTorques>()
            .add_systems(
                RigStep,
                (apply_loads, step_physics, account)
                    .chain()
                    .in_set(Stage::Physics),
            );
    }
}

/// The two spiral springs: 1 on the plate's DoF, 2 on the shaft's.
pub struct SpringPlugin {
    pub springs: [SpiralSpringConfig; 2],
}
impl Plugin for SpringPlugin {
    fn build(&self, app: &mut App) {
        let cfg = &self.springs;
        app.world_mut().spawn(SpiralSpring {
            index: 1,
            dof: Dof::Plate,
            cfg: cfg[0].clone(),
            overloaded: false,
        });
        app.world_mut().spawn(SpiralSpring {
            index: 2,
            dof: Dof::Shaft,
            cfg: cfg[1].clone(),
            overloaded: false,
        });
    }
}

/// The two bearings' viscous and Coulomb friction.
pub struct BearingPlugin {
    pub bearings: [crate::config::BearingConfig; 2],
}
impl Plugin for BearingPlugin {
    fn build(&self, app: &mut App) {
        let b = self.bearings;
        app.world_mut().spawn(Bearing {
            dof: Dof::Plate,
            viscous: b[0].viscous,
            coulomb: b[0].coulomb,
        });
        app.world_mut().spawn(Bearing {
            dof: Dof::Shaft,
            viscous: b[1].viscous,
            coulomb: b[1].coulomb,
        });
    }
}

// ---------------------------------------------------------------- record

// a bevy system: one parameter per resource it reads
#[allow(clippy::too_many_arguments)]
fn record(
    rig: Res<Rig>,
    clock: Res<Clock>,
    phys: Res<Physics>,
    act: Res<Actuation>,
    cmd: Res<Command>,
    springs: Query<&SpiralSpring>,
    clutches: Query<&Clutches>,
    books: Res<Books>,
    mut out: ResMut<Outbox>,
) {
    // The sample at the step's end.
    let end = clock.k + 1;
    let s = &rig.0;
    if !at_sample(end, s) {
        return;
    }
    let n = end / s.steps_per_sample as u64;
    let sample = snapshot(
        s,
        n,
        &phys.0,
        &act,
        cmd.decision.state,
        &springs,
        &clutches,
        books.0,
    );
    out.samples.push(sample);
}

#[allow(clippy::too_many_arguments)]
fn snapshot(
    s: &RigConfig,
    n: u64,
    w: &RigWorld,
    act: &Actuation,
    state: SwitchState,
    springs: &Query<&SpiralSpring>,
    clutches: &Query<&Clutches>,
    books: RigBooks,
) -> RigSample {
    let (th1, w1, th2, w2) = w.angles();
    let th0 = w.base().0;
    // The deformations as the summary reports them, u1 = θ1 − θ2 and u2 = θ2 − θ0 (Eq. 4.2).
    let u = [th1 - th2, th2 - th0];
    let (mut mk, mut energies) = ([0.0; 2], [0.0; 2]);
    for sp in springs {
        let i = (sp.index - 1) as usize;
        mk[i] = spring::torque(&sp.cfg, w.dof(sp.dof).0);
        energies[i] = spring::energy(&sp.cfg, u[i]);
    }
    let (mut currents, mut ring_x) = ([0.0; 2], 0.0);
    for c in clutches {
        match (&c.model, &c.pair) {
            (_, Some(p)) => {
                currents = [p.coils[0].current, p.coils[1].current];
                ring_x = w.ring().map_or(p.x, |r| r.0);
            }
            _ => {
                ring_x = if powered(state)[0] {
                    0.0
                } else {
                    IDEAL_RING_TRAVEL
                }
            }
        }
    }
    RigSample {
        n,
        t: n as f64 * s.ts,
        theta1: th1,
        omega1: w1,
        theta2: th2,
        omega2: w2,
        u1: u[0],
        u2: u[1],
        theta0: th0,
        state,
        coil_currents: currents,
        ring_x,
        clutch_capacity: act.capacity,
        spring_torques: mk,
        spring_energies: energies,
        motor_torque: act.motor_torque,
        motor_current: act.motor_current,
        books,
    }
}

/// The energy books from the initial state, and the samples and events of each step.
pub struct RecordPlugin {
    pub config: RigConfig,
}
impl Plugin for RecordPlugin {
    fn build(&self, app: &mut App) {
        let c = &self.config;
        let init = c.initial;
        let (th0, w0) = base_state(c);
        let mut b = RigBooks::default();
        let kinetic = 0.5 * c.j1 * init.v1 * init.v1 + 0.5 * c.j2 * w0 * w0;
        let e0 = kinetic
            + spring::energy(&c.springs[0], init.x1 - init.x2)
            + spring::energy(&c.springs[1], init.x2 - th0);
        b.initial = e0;
        b.kinetic = kinetic;
        b.springs = e0 - b.kinetic;
        app.init_resource::<Outbox>()
            .insert_resource(Books(b))
            .add_systems(RigStep, record.in_set(Stage::Record));
    }
}

/// The base's angle and speed at t = 0 [rad, rad/s] (at rest without a base motion).
fn base_state(c: &RigConfig) -> (f64, f64) {
    c.base
        .as_ref()
        .map_or((0.0, 0.0), |b| (b.displacement(0.0), b.velocity(0.0)))
}

/// The standard rig in its stage order: clock, sensors, law, clutches, motor, springs,
/// bearings, physics, recording. User elements are added beside it (in [`Stage::Actuate`]).
pub struct RigPlugins {
    pub config: RigConfig,
    pub law: Box<dyn SwitchingLaw>,
}

impl PluginGroup for RigPlugins {
    fn build(self) -> PluginGroupBuilder {
        let c = self.config;
        let pair = match &c.clutch {
            ClutchModel::Electromagnetic(e) => Some(ClutchPair::seated(e, 1)),
            ClutchModel::Ideal { .. } => None,
        };
        PluginGroupBuilder::start::<Self>()
            .add(ClockPlugin { config: c.clone() })
            .add(SensePlugin {
                encoders: c.encoders,
            })
            .add(ControlPlugin {
                law: Mutex::new(Some(self.law)),
            })
            .add(ClutchPlugin {
                model: c.clutch.clone(),
                pair: pair.clone(),
            })
            .add(MotorPlugin {
                model: c.motor.clone(),
            })
            .add(SpringPlugin {
                springs: c.springs.clone(),
            })
            .add(BearingPlugin {
                bearings: c.bearings,
            })
            .add(PhysicsPlugin {
                config: c.clone(),
                ring_x: pair.map(|p| p.x),
            })
            .add(RecordPlugin { config: c })
    }
}

/// What can go wrong building a rig.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigError {
    #[error("{0}")]
    Config(String),
    #[error(transparent)]
    Model(#[from] fours_model::ModelError),
}

fn validate(c: &RigConfig) -> Result<(), RigError> {
    let bad = |m: &str| Err(RigError::Config(m.to_string()));
    if !(c.j1 > 0.0 && c.j2 > 0.0) {
        return bad("j1 and j2 must be > 0");
    }
    if c.ts.is_nan() || c.ts <= 0.0 || c.steps_per_sample == 0 {
        return bad("ts must be > 0 and steps_per_sample >= 1");
    }
    if c.springs.iter().any(|s| s.k.is_nan() || s.k <= 0.0) {
        return bad("spring stiffness must be > 0");
    }
    if let Some(g) = c.ring {
        if !(g.inner_radius >= 0.0 && g.outer_radius > g.inner_radius) {
            return bad("ring radii must be 0 <= inner_radius < outer_radius");
        }
    }
    if let Some(r) = c.ring_body() {
        if r.inertia.is_nan() || c.j2.is_nan() || r.inertia >= c.j2 {
            return Err(RigError::Config(format!(
                "the armature ring's inertia {:.4e} kg·m² (mass {} kg, Eq. 4.12) must be below J2 = {:.4e} kg·m², which includes it",
                r.inertia, r.mass, c.j2
            )));
        }
    }
    let longest = c.longest_viscous_step();
    if c.dt() > longest {
        return Err(RigError::Config(format!(
            "the bearings' viscous damping (d1 = {:e}, d2 = {:e} N·m·s/rad, taken explicitly over a step) needs dt <= {:.4e} s with J1 = {:e}, J2 = {:e} kg·m²: steps_per_sample {} gives dt = {:.4e} s; take steps_per_sample >= {}",
            c.bearings[0].viscous, c.bearings[1].viscous, longest, c.j1, c.j2, c.steps_per_sample, c.dt(), (c.ts / longest).ceil()
        )));
    }
    if let ClutchModel::Electromagnetic(e) = &c.clutch {
        if !(1..=crate::MAX_TRANSIT_SPLITS).contains(&e.transit_splits) {
            return Err(RigError::Config(format!(
                "the clutch's transit_splits {} must be within 1 ..= {}",
                e.transit_splits,
                crate::MAX_TRANSIT_SPLITS
            )));
        }
    }
    c.disturbance.validate()?;
    if let Some(b) = &c.base {
        b.validate()?;
    }
    Ok(())
}

/// Builds the headless app for a scene and a law: the rapier world with the initial state,
/// the element entities and the plugins in order.
pub fn build_app(config: RigConfig, law: Box<dyn SwitchingLaw>) -> Result<App, RigError> {
    validate(&config)?;
    let mut app = App::empty();
    let mut schedule = Schedule::new(RigStep);
    schedule.set_executor(SingleThreadedExecutor::new());
    app.add_schedule(schedule);
    app.main_mut().update_schedule = Some(RigStep.intern());
    app.configure_sets(
        RigStep,
        (
            Stage::Clock,
            Stage::Sense,
            Stage::Control,
            Stage::Actuate,
            Stage::Physics,
            Stage::Record,
        )
            .chain(),
    );
    app.add_plugins(RigPlugins { config, law });
    Ok(app)
}

/// Runs a scene for `config.duration` under `law`, streaming one [`RigSample`] per sampling
/// instant (t_0 = 0 included) and every [`RigEvent`] as it happens (events of a step are
/// delivered before that step's sample). Returns the final energy books.
pub fn run_rig(
    config: RigConfig,
    law: Box<dyn SwitchingLaw>,
    mut on_sample: impl FnMut(&RigSample),
    on_event: impl FnMut(&RigEvent),
) -> Result<RigBooks, RigError> {
    run_rig_while(
        config,
        law,
        |s| {
            on_sample(s);
            true
        },
        on_event,
    )
}

/// [`run_rig`] that stops after the first sample for which `on_sample` returns false.
pub fn run_rig_while(
    config: RigConfig,
    law: Box<dyn SwitchingLaw>,
    on_sample: impl FnMut(&RigSample) -> bool,
    on_event: impl FnMut(&RigEvent),
) -> Result<RigBooks, RigError> {
    run_app_while(build_app(config, law)?, on_sample, on_event)
}

/// [`run_rig_while`] on an app from [`build_app`], to which element plugins may have been
/// added (they add to [`BodyTorques`] in [`Stage::Actuate`]).
pub fn run_app_while(
    mut app: App,
    mut on_sample: impl FnMut(&RigSample) -> bool,
    mut on_event: impl FnMut(&RigEvent),
) -> Result<RigBooks, RigError> {
    let config = &app.world().resource::<Rig>().0;
    let steps = (config.duration / config.dt() * (1.0 + 1e-12)).floor() as u64;
    // The sample at t = 0 (before the first decision is applied).
    {
        let world = app.world_mut();
        let mut sys = IntoSystem::into_system(initial_sample);
        sys.initialize(world);
        let _ = sys.run((), world);
    }
    for _ in 0..steps {
        app.update();
        let mut out = app.world_mut().resource_mut::<Outbox>();
        let (samples, events) = (
            std::mem::take(&mut out.samples),
            std::mem::take(&mut out.events),
        );
        for e in &events {
            on_event(e);
        }
        for s in &samples {
            if !on_sample(s) {
                return Ok(app.world().resource::<Books>().0);
            }
        }
    }
    Ok(app.world().resource::<Books>().0)
}

// a bevy system: one parameter per resource it reads
#[allow(clippy::too_many_arguments)]
fn initial_sample(
    rig: Res<Rig>,
    phys: Res<Physics>,
    act: Res<Actuation>,
    cmd: Res<Command>,
    springs: Query<&SpiralSpring>,
    clutches: Query<&Clutches>,
    books: Res<Books>,
    mut out: ResMut<Outbox>,
) {
    let s = snapshot(
        &rig.0,
        0,
        &phys.0,
        &act,
        cmd.decision.state,
        &springs,
        &clutches,
        books.0,
    );
    out.samples.push(s);
}
