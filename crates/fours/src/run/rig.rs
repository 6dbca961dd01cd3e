//! Runs a `plant.kind = "rig"` scene on the multibody rig of `fours-rig`: the scene's plant
//! keys give the lumped parameters, `[rig]` the elements; the law, sampler and disturbance
//! are the same as for the exact engine.

use crate::metrics::{add_rig, Collector};
use crate::runner::{
    bucket, close, identification, progress, Model, Outputs, RunError, RunOptions, Summary,
    INTERRUPTED,
};
use crate::scene::{LoadedScene, RigClutch, RigMotor};
use fours_model::analysis::shock::ShockCriteria;
use fours_model::decimate::MinMaxDecimator;
use fours_model::{EnergyBooks, Sample, State, SwitchState};
use fours_record::{Body, Layout, Level, Mesh, Pose, Signal, View};
use fours_rig::{
    ClutchModel, DcMotorConfig, EmClutchConfig, EncoderConfig, HousingContact, MotorModel,
    RigConfig, RigEvent, RigSample, RingGeometry,
};
use std::sync::atomic::Ordering;
use std::time::Instant;

/// Saturation starts and ends logged one by one.
const MAX_SATURATION_EVENTS: u32 = 1000;

/// The magnet force the clutch design is sized for at 1 A (Eq. 4.21: 35 N at 0.6 mm).
const DESIGN_FORCE: f64 = 35.0;

/// The rig the scene describes.
pub fn config(loaded: &LoadedScene, model: &Model) -> RigConfig {
    let scene = &loaded.scene;
    let r = scene.rig.clone().unwrap_or_default();
    let p = &model.plant;
    let mut c = RigConfig::thesis_rig();
    c.j1 = p.m1;
    c.j2 = p.m2;
    c.springs[0].k = p.k1;
    c.springs[1].k = p.k2;
    c.bearings[0].viscous = p.d1;
    c.bearings[1].viscous = p.d2;
    c.bearings[0].coulomb = p.coulomb1;
    c.bearings[1].coulomb = p.coulomb2;
    if let (Some(angle), Some(extra_k)) = (r.housing_angle, r.housing_stiffness) {
        for sp in &mut c.springs {
            sp.housing = Some(HousingContact { angle, extra_k });
        }
    }
    c.clutch = match r.clutch {
        RigClutch::Ideal => ClutchModel::Ideal {
            capacity: r.clamping_torque,
        },
        RigClutch::Electromagnetic => {
            let mut e = EmClutchConfig::design(r.air_gap, DESIGN_FORCE);
            e.clamp_torque = r.clamping_torque;
            ClutchModel::Electromagnetic(e)
        }
    };
    c.ring = r.ring_body.then_some(RingGeometry {
        inner_radius: r.ring_inner_radius,
        outer_radius: r.ring_outer_radius,
    });
    c.motor = match r.motor {
        RigMotor::Ideal => MotorModel::Ideal,
        RigMotor::CurrentLoop => MotorModel::CurrentLoop(DcMotorConfig::dcx32l()),
    };
    c.encoders = r.encoders.then(EncoderConfig::default);
    c.ts = model.sampler.ts;
    c.steps_per_sample = r.steps_per_sample;
    c.solver_iterations = r.solver_iterations as usize;
    c.duration = model.sampler.instant(model.samples);
    c.disturbance = model.disturbance.clone();
    c.base = model.base.clone();
    c.initial = model.initial;
    c
}

/// The rig's recorded signals, in the order of [`values`].
fn layout() -> Layout {
    let sig = |group, name, unit| Signal { group, name, unit };
    Layout {
        signals: vec![
            sig("displacement", "x1", "rad"),
            sig("displacement", "x2", "rad"),
            sig("displacement", "u1", "rad"),
            sig("displacement", "u2", "rad"),
            sig("velocity", "v1", "rad/s"),
            sig("velocity", "v2", "rad/s"),
            sig("switch", "s1", "-"),
            sig("switch", "s2", "-"),
            sig("clutch", "i_em1", "A"),
            sig("clutch", "i_em2", "A"),
            sig("clutch", "ring_x", "m"),
            sig("clutch", "capacity1", "N·m"),
            sig("clutch", "capacity2", "N·m"),
            sig("clutch", "held", "N·m"),
            sig("torque", "M_k1", "N·m"),
            sig("torque", "M_k2", "N·m"),
            sig("torque", "M_d", "N·m"),
            sig("torque", "i_m", "A"),
            sig("energy", "kinetic", "J"),
            sig("energy", "springs", "J"),
            sig("energy", "motor_work", "J"),
            sig("energy", "viscous", "J"),
            sig("energy", "coulomb", "J"),
            sig("energy", "slip", "J"),
        ],
        bodies: fours_rig::body_meshes()
            .into_iter()
            .zip([
                [90, 90, 90],
                [150, 150, 150],
                [200, 120, 40],
                [40, 110, 200],
            ])
            .map(|((name, vertices, triangles), color)| {
                Body::new(name, [0.0; 3], color).with_mesh(Mesh {
                    vertices,
                    triangles,
                })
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
        phase_plane: Some((0, 4)),
        springs: vec![],
    }
}

fn values(s: &RigSample) -> [f64; 24] {
    let b = &s.books;
    [
        s.theta1,
        s.theta2,
        s.u1,
        s.u2,
        s.omega1,
        s.omega2,
        s.s[0] as f64,
        s.s[1] as f64,
        s.coil_currents[0],
        s.coil_currents[1],
        s.ring_x,
        s.clutch_capacity[0],
        s.clutch_capacity[1],
        // The torque the engaged clutch holds on the shaft, M_k2 − M_k1 (J2 θ̈2 neglected).
        s.spring_torques[1] - s.spring_torques[0],
        s.spring_torques[0],
        s.spring_torques[1],
        s.motor_torque,
        s.motor_current,
        b.kinetic,
        b.springs,
        b.motor_work,
        b.viscous,
        b.coulomb,
        b.slip,
    ]
}

/// The bodies as the viewers draw them: base turning with θ0, shaft with θ2, the ring with θ2
/// at its axial position, the plate with θ1 [m, rad].
fn bodies(s: &RigSample) -> [Pose; 4] {
    let at = |y: f64, angle: f64| Pose {
        translation: [0.0, y, 0.0],
        angle,
    };
    [
        at(0.0, s.theta0),
        at(0.15, s.theta2),
        at(0.2 + s.ring_x, s.theta2),
        at(0.3, s.theta1),
    ]
}

fn state(s: &RigSample) -> SwitchState {
    match s.s {
        [0, 1] => SwitchState::K2,
        [1, 1] => SwitchState::Both,
        _ => SwitchState::K1,
    }
}

/// The summary's view of a rig sample, in the lumped model's terms (spring energies of the
/// linear springs; the slip loss books as the clutch loss).
fn as_sample(s: &RigSample, c: &RigConfig) -> Sample {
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
        spring1: 0.5 * c.springs[0].k * s.u1 * s.u1,
        spring2: 0.5 * c.springs[1].k * s.u2 * s.u2,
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

pub fn run(loaded: &LoadedScene, opts: &RunOptions) -> Result<Summary, RunError> {
    let model = Model::from_scene(loaded)?;
    let config = config(loaded, &model);
    let mut out = Outputs::open(loaded, opts, &layout())?;
    let ts = model.sampler.ts;
    let total = model.samples;
    let bar = progress(opts, total);
    let mut decimator = MinMaxDecimator::new(bucket(loaded, ts, total));
    let keep = |out: &mut Outputs, s: &RigSample| {
        let csv = [s.t, s.theta1, s.omega1, s.theta2, s.u1, s.u2];
        out.row(s.n, csv, s.s, &values(s), &bodies(s));
    };
    let shock = model.shock.map(|(x_hat0, tau, n)| {
        ShockCriteria::new(x_hat0, tau, std::f64::consts::TAU / model.plant.omega0(), n)
    });
    // A stuck plate creeps at ≈ 1e-6 rad/s through the solver's compliance; the sweeps of
    // Sec. 4.4.1 move at up to ≈ 0.06 rad/s.
    let mut collector = Collector::new(model.sampler.instant(total), shock)
        .identifying(identification(loaded, ts, 1e-3), true);
    let (mut locks, mut delay_sum, mut slips, mut overloads) = (0u64, 0.0, 0u64, 0u64);
    let mut interrupted = false;
    let m_max = match &config.motor {
        MotorModel::CurrentLoop(m) => Some(m.m_max),
        MotorModel::Ideal => None,
    };
    let (mut saturated, mut saturation_events) = (false, 0u32);
    let mut last: Option<RigSample> = None;
    let events: std::cell::RefCell<Vec<QueuedEvent>> = Default::default();
    let start = Instant::now();
    let result = fours_rig::build_app(config.clone(), model.law).and_then(|mut app| {
        for (element, keys) in &loaded.elements {
            element.build(keys, &mut app);
        }
        fours_rig::run_app_while(app, |s| {
            for (t, level, text, switch) in events.borrow_mut().drain(..) {
                let n = (t / ts).round() as u64;
                match switch {
                    Some(state) => out.switch(n, t, state),
                    None => out.event(n, t, level, text),
                }
            }
            // Saturation of the motor at M_dmax (Table 4.1), logged where it starts and ends.
            // The current loop settles onto the clamped reference, so "at the limit" is within 0.1 %.
            let at_limit = m_max.is_some_and(|m| s.motor_torque.abs() >= m * (1.0 - 1e-3));
            if at_limit != saturated && saturation_events < MAX_SATURATION_EVENTS {
                saturation_events += 1;
                let text = if at_limit {
                    format!(
                        "the motor saturates at M_dmax = {} N·m",
                        m_max.unwrap_or_default()
                    )
                } else {
                    "the motor is back within its limit".to_string()
                };
                out.event(
                    s.n,
                    s.t,
                    if at_limit {
                        Level::Warning
                    } else {
                        Level::Info
                    },
                    text,
                );
            }
            saturated = at_limit;
            collector.push(s.t, s.theta1, state(s));
            collector.identify(s.theta1, s.omega1, s.motor_torque);
            decimator.push(s.theta1, s, |r| keep(&mut out, r));
            if let Some(b) = &bar {
                b.set_position(s.n);
            }
            last = Some(s.clone());
            if INTERRUPTED.load(Ordering::Relaxed) {
                interrupted = true;
                return false;
            }
            out.error.is_none()
        },
        |e| match *e {
            RigEvent::Command { t, state } => {
                events
                    .borrow_mut()
                    .push((t, Level::Info, String::new(), Some(state)))
            }
            RigEvent::Locked { t, clutch, delay } => {
                locks += 1;
                delay_sum += delay;
                events.borrow_mut().push((
                    t,
                    Level::Info,
                    format!(
                        "clutch {clutch} locked {:.2} ms after its command",
                        delay * 1e3
                    ),
                    None,
                ));
            }
            RigEvent::SlipStart {
                t,
                clutch,
                torque,
                capacity,
            } => {
                slips += 1;
                events.borrow_mut().push((
                    t,
                    Level::Warning,
                    format!("clutch {clutch} slips: |M_k1| + |M_k2| = {torque:.4} N·m above its clamping torque {capacity:.4} N·m (Eq. 4.15)"),
                    None,
                ));
            }
            RigEvent::SlipEnd { t, clutch } => events.borrow_mut().push((
                t,
                Level::Info,
                format!("clutch {clutch} holds again"),
                None,
            )),
            RigEvent::SpringOverload { t, spring, torque } => {
                overloads += 1;
                events.borrow_mut().push((
                    t,
                    Level::Warning,
                    format!("spring {spring} torque {torque:.4} N·m above M_kmax (Eq. 4.23)"),
                    None,
                ));
            }
        })
    });
    decimator.flush(|r| keep(&mut out, r));
    let last = last.map(|s| as_sample(&s, &config)).unwrap_or_default();
    let error = result.as_ref().err().map(|e| e.to_string());
    let mut notes = vec![format!(
        "rig        dt = {:.4e} s ({} steps a sample); {locks} clutch locks{}, {slips} slips, {overloads} spring overloads",
        config.dt(),
        config.steps_per_sample,
        if locks > 0 { format!(" ({:.2} ms after the command on average)", 1e3 * delay_sum / locks as f64) } else { String::new() },
    )];
    if let Ok(books) = &result {
        notes.push(format!(
            "books      energy residual {:.3e} J of motor work {:.6e} J and base work {:.6e} J{}",
            books.residual(),
            books.motor_work,
            books.base_work,
            if loaded.elements.is_empty() {
                String::new()
            } else {
                format!(", the elements' work {:.6e} J", books.elements)
            }
        ));
    }
    let mut metrics = collector.finish(&last);
    add_rig(
        &mut metrics,
        locks,
        delay_sum,
        slips,
        overloads,
        result.as_ref().ok(),
    );
    notes.extend(collector.notes(last.t));
    let (rows, recordings) = close(out, bar, last.n, last.t, error, interrupted, &notes)?;
    Ok(Summary {
        samples_run: last.n,
        ts,
        omega0: model.plant.omega0(),
        last,
        metrics,
        rows_written: if opts.csv.is_some() { rows } else { 0 },
        recordings,
        wall_seconds: start.elapsed().as_secs_f64(),
        interrupted,
        diverged: None,
        notes,
    })
    .and_then(|s| match result {
        Err(e) => Err(RunError::Rig(e.to_string())),
        Ok(_) => Ok(s),
    })
}
