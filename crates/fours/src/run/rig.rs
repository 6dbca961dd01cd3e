//! The multibody rig's adapter: `fours-rig`'s headless app under the scene's law, with the
//! scene's element plugins added; its samples and events into the driver.

use super::driver::{Driver, Ending};
use super::metrics::{add_rig, Collector};
use super::outputs::Outputs;
use super::signals::{sig, values, SignalDef, SignalTable, Unit};
use super::{identification, shock_criteria, spectrum, RunError, RunOptions, Summary};
use crate::setup::Setup;
use fours_model::{EnergyBooks, ModelError, Sample, State, SwitchState};
use fours_record::{Body, Level, Mesh, Pose, View};
use fours_rig::{MotorModel, RigConfig, RigEvent, RigSample};
use std::cell::RefCell;

/// Saturation starts and ends logged one by one.
const MAX_SATURATION_EVENTS: u32 = 1000;

const RAD: Unit = Unit::Fixed("rad");
const RAD_S: Unit = Unit::Fixed("rad/s");
const NM: Unit = Unit::Fixed("N·m");
const J: Unit = Unit::Fixed("J");

const SIGNALS: &[SignalDef<RigSample>] = &[
    sig("displacement", "x1", RAD, |s| s.theta1),
    sig("displacement", "x2", RAD, |s| s.theta2),
    sig("displacement", "u1", RAD, |s| s.u1),
    sig("displacement", "u2", RAD, |s| s.u2),
    sig("velocity", "v1", RAD_S, |s| s.omega1),
    sig("velocity", "v2", RAD_S, |s| s.omega2),
    sig("switch", "s1", Unit::Fixed("-"), |s| {
        s.state.bits()[0] as f64
    }),
    sig("switch", "s2", Unit::Fixed("-"), |s| {
        s.state.bits()[1] as f64
    }),
    sig("clutch", "i_em1", Unit::Fixed("A"), |s| s.coil_currents[0]),
    sig("clutch", "i_em2", Unit::Fixed("A"), |s| s.coil_currents[1]),
    sig("clutch", "ring_x", Unit::Fixed("m"), |s| s.ring_x),
    sig("clutch", "capacity1", NM, |s| s.clutch_capacity[0]),
    sig("clutch", "capacity2", NM, |s| s.clutch_capacity[1]),
    // The torque the engaged clutch holds on the shaft, M_k2 − M_k1 (J2 θ̈2 neglected).
    sig("clutch", "held", NM, |s| {
        s.spring_torques[1] - s.spring_torques[0]
    }),
    sig("torque", "M_k1", NM, |s| s.spring_torques[0]),
    sig("torque", "M_k2", NM, |s| s.spring_torques[1]),
    sig("torque", "M_d", NM, |s| s.motor_torque),
    sig("torque", "i_m", Unit::Fixed("A"), |s| s.motor_current),
    sig("energy", "kinetic", J, |s| s.books.kinetic),
    sig("energy", "springs", J, |s| s.books.springs),
    sig("energy", "motor_work", J, |s| s.books.motor_work),
    sig("energy", "viscous", J, |s| s.books.viscous),
    sig("energy", "coulomb", J, |s| s.books.coulomb),
    sig("energy", "slip", J, |s| s.books.slip),
];

fn table() -> SignalTable<RigSample> {
    SignalTable {
        signals: SIGNALS,
        bodies: fours_rig::body_meshes()
            .into_iter()
            // Base, shaft, ring, plate: each its own colour.
            .zip([[80, 80, 95], [60, 160, 90], [225, 130, 30], [40, 110, 200]])
            .zip(HEIGHTS)
            .map(|(((name, vertices, triangles), color), y)| {
                Body::new(name, [0.0; 3], color)
                    .with_mesh(Mesh {
                        vertices,
                        triangles,
                    })
                    .at([0.0, y as f32, 0.0])
            })
            .collect(),
        views: vec![
            View::new("Plate angle and spring deformations", &["displacement"]),
            View::new("Velocities", &["velocity"]),
            View::new("Switch state", &["switch"]),
            View::new(
                "Clutches: coil currents, ring position, clamping capacity, held torque",
                &["clutch"],
            ),
            View::new("Torques", &["torque"]),
            View::new("Energies", &["energy"]),
        ],
        springs: vec![],
    }
}

/// Where base, shaft, ring and plate stand on the rig axis y at rest, as drawn [m].
const HEIGHTS: [f64; 4] = [0.0, 0.15, 0.2, 0.3];

/// The bodies as the viewers draw them: base turning with θ0, shaft with θ2, the ring with θ2
/// at its axial position, the plate with θ1 [m, rad].
fn bodies(s: &RigSample) -> [Pose; 4] {
    let at = |y: f64, angle: f64| Pose {
        translation: [0.0, y, 0.0],
        angle,
    };
    let [base, shaft, ring, plate] = HEIGHTS;
    [
        at(base, s.theta0),
        at(shaft, s.theta2),
        at(ring + s.ring_x, s.theta2),
        at(plate, s.theta1),
    ]
}

/// The summary's view of a rig sample, in the lumped model's terms (the springs' energies
/// with their housing contact; the slip loss books as the clutch loss).
fn as_sample(s: &RigSample) -> Sample {
    let b = &s.books;
    Sample {
        n: s.n,
        t: s.t,
        state: State {
            x1: s.theta1,
            v1: s.omega1,
            x2: s.theta2,
        },
        u1: s.u1,
        u2: s.u2,
        force: s.motor_torque,
        spring_force: s.spring_torques[0],
        kinetic: b.kinetic,
        spring1: s.spring_energies[0],
        spring2: s.spring_energies[1],
        books: EnergyBooks {
            work_disturbance: b.motor_work,
            viscous: b.viscous,
            coulomb: b.coulomb,
            clutch: b.slip,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// A rig event waiting for the next sample's output: time, level, text and, for a command, the
/// switch state.
type QueuedEvent = (f64, Level, String, Option<SwitchState>);

/// What the rig's events add up to over a run.
#[derive(Default)]
struct Counts {
    locks: u64,
    delay_sum: f64,
    slips: u64,
    overloads: u64,
}

impl Counts {
    /// Counts a rig event and says what to log of it.
    fn event(&mut self, e: &RigEvent) -> QueuedEvent {
        match *e {
            RigEvent::Command { t, state } => (t, Level::Info, String::new(), Some(state)),
            RigEvent::Locked { t, clutch, delay } => {
                self.locks += 1;
                self.delay_sum += delay;
                let text = format!(
                    "clutch {clutch} locked {:.2} ms after its command",
                    delay * 1e3
                );
                (t, Level::Info, text, None)
            }
            RigEvent::SlipStart {
                t,
                clutch,
                torque,
                capacity,
            } => {
                self.slips += 1;
                let text = format!("clutch {clutch} slips: |M_k1| + |M_k2| = {torque:.4} N·m above its clamping torque {capacity:.4} N·m (Eq. 4.15)");
                (t, Level::Warning, text, None)
            }
            RigEvent::SlipEnd { t, clutch } => {
                (t, Level::Info, format!("clutch {clutch} holds again"), None)
            }
            RigEvent::SpringOverload { t, spring, torque } => {
                self.overloads += 1;
                let text =
                    format!("spring {spring} torque {torque:.4} N·m above M_kmax (Eq. 4.23)");
                (t, Level::Warning, text, None)
            }
        }
    }
}

/// The motor's saturation at M_dmax (Table 4.1), logged where it starts and ends.
struct Saturation {
    m_max: Option<f64>,
    saturated: bool,
    events: u32,
}

impl Saturation {
    fn push(&mut self, out: &mut Outputs, s: &RigSample) {
        // The current loop settles onto the clamped reference, so "at the limit" is within 0.1 %.
        let at_limit = self
            .m_max
            .is_some_and(|m| s.motor_torque.abs() >= m * (1.0 - 1e-3));
        if at_limit != self.saturated && self.events < MAX_SATURATION_EVENTS {
            self.events += 1;
            let (level, text) = if at_limit {
                (
                    Level::Warning,
                    format!(
                        "the motor saturates at M_dmax = {} N·m",
                        self.m_max.unwrap_or_default()
                    ),
                )
            } else {
                (
                    Level::Info,
                    "the motor is back within its limit".to_string(),
                )
            };
            out.event(s.n, s.t, level, text);
        }
        self.saturated = at_limit;
    }
}

pub(super) fn run(
    setup: &Setup,
    config: &RigConfig,
    opts: &RunOptions,
) -> Result<Summary, RunError> {
    // A stuck plate creeps at ≈ 1e-6 rad/s through the solver's compliance; the sweeps of
    // Sec. 4.4.1 move at up to ≈ 0.06 rad/s.
    let collector = Collector::new(setup.sampler.instant(setup.samples), shock_criteria(setup))
        .identifying(identification(setup, 1e-3), true)
        .spectral(spectrum(setup));
    let mut d: Driver<RigSample, SwitchState> =
        Driver::open(setup, opts, &table().layout(true), collector, 0)?;
    let mut buf = Vec::with_capacity(SIGNALS.len());
    let mut keep = |out: &mut Outputs, s: &RigSample| {
        let csv = [s.t, s.theta1, s.omega1, s.theta2, s.u1, s.u2];
        if out.records() {
            values(SIGNALS, s, &mut buf);
        }
        out.row(s.n, csv, s.state.bits(), &buf, &bodies(s));
    };
    let mut saturation = Saturation {
        m_max: match &config.motor {
            MotorModel::CurrentLoop(m) => Some(m.m_max),
            MotorModel::Ideal => None,
        },
        saturated: false,
        events: 0,
    };
    let counts = RefCell::new(Counts::default());
    let queued: RefCell<Vec<QueuedEvent>> = Default::default();
    let mut last: Option<RigSample> = None;
    let mut diverged: Option<ModelError> = None;
    let ts = setup.sampler.ts;
    let result = fours_rig::build_app(config.clone(), setup.switching_law()).and_then(|mut app| {
        for (element, keys) in &setup.input.elements {
            element.build(keys, &mut app);
        }
        fours_rig::run_app_while(
            app,
            |s| {
                for (t, level, text, switch) in queued.borrow_mut().drain(..) {
                    let n = (t / ts).round() as u64;
                    match switch {
                        Some(state) => d.out.switch(n, t, state),
                        None => d.out.event(n, t, level, text),
                    }
                }
                if !(s.theta1.is_finite() && s.omega1.is_finite() && s.theta2.is_finite()) {
                    diverged.get_or_insert(ModelError::Diverged {
                        t: s.t,
                        x1: s.theta1,
                        v1: s.omega1,
                        x2: s.theta2,
                    });
                    return false;
                }
                saturation.push(&mut d.out, s);
                d.collector
                    .push(s.t, s.theta1, s.state, || (s.omega1, s.motor_torque));
                if d.compares() {
                    d.compare(s.t, [s.theta1, s.omega1, s.theta2, s.u1, s.u2]);
                }
                if d.writes() {
                    d.keep(s.theta1, || s.clone(), &mut keep);
                }
                last = Some(s.clone());
                d.go_on::<true>(s.n)
            },
            |e| {
                let q = counts.borrow_mut().event(e);
                queued.borrow_mut().push(q);
            },
        )
    });
    let last = last.map(|s| as_sample(&s)).unwrap_or_default();
    let c = counts.into_inner();
    let mut notes = vec![format!(
        "rig        dt = {:.4e} s ({} steps a sample); {} clutch locks{}, {} slips, {} spring overloads",
        config.dt(),
        config.steps_per_sample,
        c.locks,
        if c.locks > 0 { format!(" ({:.2} ms after the command on average)", 1e3 * c.delay_sum / c.locks as f64) } else { String::new() },
        c.slips,
        c.overloads,
    )];
    if let Ok(books) = &result {
        notes.push(format!(
            "books      energy residual {:.3e} J of motor work {:.6e} J and base work {:.6e} J{}",
            books.residual(),
            books.motor_work,
            books.base_work,
            if setup.input.elements.is_empty() {
                String::new()
            } else {
                format!(", the elements' work {:.6e} J", books.elements)
            }
        ));
    }
    let books = result.as_ref().ok().copied();
    let ending = match (result, diverged) {
        (Ok(_), Some(e)) => Ending::Diverged(e),
        (Ok(_), None) => Ending::Completed,
        (Err(e), _) => Ending::Failed(e.to_string(), RunError::Rig(e)),
    };
    d.finish(keep, last, ending, notes, |m| {
        add_rig(
            m,
            c.locks,
            c.delay_sum,
            c.slips,
            c.overloads,
            books.as_ref(),
        )
    })
}
