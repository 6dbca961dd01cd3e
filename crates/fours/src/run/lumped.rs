//! The lumped 4S's adapter: the exact engine (or a plugin's) under the scene's law, its
//! samples into the driver.

use super::driver::{Driver, Ending};
use super::metrics::Collector;
use super::outputs::Outputs;
use super::signals::{sig, values, SignalDef, SignalTable, Unit};
use super::{identification, shock_criteria, spectrum, RunError, RunOptions, Summary};
use crate::setup::{Lumped, Setup};
use fours_model::analysis::power::{MeanPowers, PowerAverages};
use fours_model::{Decision, Engine, ExactEngine, LawDispatch, Observer, Sample, SwitchState};
use fours_record::{Body, Pose, Spring, View};

/// One sample offered to the decimator: the state and the law's decision at it.
#[derive(Clone, Copy)]
struct Row {
    s: Sample,
    state: SwitchState,
    decision: f64,
}

/// A kept row as recorded: with the active stiffness and the moving averages of the powers
/// over T0, computed only for the rows kept.
struct Recorded {
    s: Sample,
    state: SwitchState,
    decision: f64,
    /// k of the active subsystem [N/m | N·m/rad].
    k_active: f64,
    mean: MeanPowers,
}

const SIGNALS: &[SignalDef<Recorded>] = &[
    sig("displacement", "x1", Unit::Length, |r| r.s.state.x1),
    sig("displacement", "x2", Unit::Length, |r| r.s.state.x2),
    sig("displacement", "u1", Unit::Length, |r| r.s.u1),
    sig("displacement", "u2", Unit::Length, |r| r.s.u2),
    sig("velocity", "v1", Unit::Velocity, |r| r.s.state.v1),
    sig("switch", "s1", Unit::Fixed("-"), |r| {
        r.state.bits()[0] as f64
    }),
    sig("switch", "s2", Unit::Fixed("-"), |r| {
        r.state.bits()[1] as f64
    }),
    sig("switch", "decision", Unit::Fixed("-"), |r| r.decision),
    sig("force", "disturbance", Unit::Force, |r| r.s.force),
    // F_p = k (x1 − x0) − F_k (Eq. 2.17, 6.1)
    sig("force", "process", Unit::Force, |r| {
        r.k_active * (r.s.state.x1 - r.s.x0) - r.s.spring_force
    }),
    sig("force", "spring", Unit::Force, |r| r.s.spring_force),
    sig("force", "resultant", Unit::Force, |r| {
        r.s.force - r.s.spring_force
    }),
    sig("energy", "kinetic", Unit::Fixed("J"), |r| r.s.kinetic),
    sig("energy", "spring1", Unit::Fixed("J"), |r| r.s.spring1),
    sig("energy", "spring2", Unit::Fixed("J"), |r| r.s.spring2),
    sig("energy", "work_disturbance", Unit::Fixed("J"), |r| {
        r.s.books.work_disturbance
    }),
    sig("energy", "dissipated", Unit::Fixed("J"), |r| {
        r.s.books.viscous + r.s.books.coulomb + r.s.books.clutch
    }),
    sig("power", "P_k", Unit::Fixed("W"), |r| r.s.power_springs()),
    sig("power", "P_F", Unit::Fixed("W"), |r| {
        r.s.power_disturbance()
    }),
    sig("power", "P_res", Unit::Fixed("W"), |r| {
        r.s.power_resultant()
    }),
    sig("power_mean", "P_k", Unit::Fixed("W"), |r| r.mean.springs),
    sig("power_mean", "P_F", Unit::Fixed("W"), |r| {
        r.mean.disturbance
    }),
    sig("power_mean", "P_res", Unit::Fixed("W"), |r| {
        r.mean.resultant
    }),
    sig("displacement", "x0", Unit::Length, |r| r.s.x0),
];

fn table() -> SignalTable<Recorded> {
    SignalTable {
        signals: SIGNALS,
        bodies: vec![
            Body::new("connection_point", [0.05, 0.2, 0.2], [120, 120, 120]),
            Body::new("payload", [0.2, 0.3, 0.3], [40, 110, 200]),
            Body::new("base", [0.05, 0.4, 0.4], [90, 90, 90]),
        ],
        views: vec![
            View::new("Displacement and spring deformations", &["displacement"]),
            View::new("Velocity", &["velocity"]),
            View::new("Switch state", &["switch"]),
            View::new("Forces", &["force"]),
            View::new("Powers and their moving averages", &["power", "power_mean"]),
            View::new("Energies", &["energy"]),
        ],
        springs: vec![
            Spring {
                name: "spring2",
                from: Some(2),
                to: 0,
                color: [60, 160, 80],
            },
            Spring {
                name: "spring1",
                from: Some(0),
                to: 1,
                color: [200, 60, 60],
            },
        ],
    }
}

/// Runs a lumped scene on the exact engine, or on the plugin engine its `[engine]` names.
pub(super) fn run(setup: &Setup, m: &Lumped, opts: &RunOptions) -> Result<Summary, RunError> {
    match &setup.input.engine {
        None => {
            let engine = ExactEngine::with_base(
                m.plant.clone(),
                m.disturbance.clone(),
                m.base.clone(),
                m.sampler.ts,
                m.initial,
                true,
            )?;
            drive(engine, setup, m, opts)
        }
        Some((plugin, keys)) => {
            let engine = m
                .plugin_engine(plugin.as_ref(), keys)
                .map_err(RunError::Plugin)?;
            drive(engine, setup, m, opts)
        }
    }
}

/// The run on `engine`: compiled once per engine type, so the exact engine's loop stays
/// inlined.
fn drive(
    mut engine: impl Engine,
    setup: &Setup,
    m: &Lumped,
    opts: &RunOptions,
) -> Result<Summary, RunError> {
    let rotational = setup.input.scene.plant.rotational;
    let collector = Collector::new(m.sampler.instant(setup.samples), shock_criteria(setup))
        .identifying(identification(setup, 0.0), rotational)
        .spectral(spectrum(setup));
    let mut d: Driver<Row, SwitchState> =
        Driver::open(setup, opts, &table().layout(rotational), collector, 0xFFFF)?;
    let mut powers = PowerAverages::new(setup.t0());
    let mut buf = Vec::with_capacity(SIGNALS.len());
    let plant = &m.plant;
    let mut keep = |out: &mut Outputs, r: &Row| {
        let s = &r.s;
        let csv = [s.t, s.state.x1, s.state.v1, s.state.x2, s.u1, s.u2];
        let nan = f64::NAN;
        let mean = powers.push(s).unwrap_or(MeanPowers {
            springs: nan,
            disturbance: nan,
            resultant: nan,
        });
        if out.records() {
            let rec = Recorded {
                s: r.s,
                state: r.state,
                decision: r.decision,
                k_active: plant.subsystem(r.state).stiffness,
                mean,
            };
            values(SIGNALS, &rec, &mut buf);
        }
        let bodies = [s.state.x2, s.state.x1, s.x0].map(|x| Pose {
            translation: [x, 0.0, 0.0],
            angle: 0.0,
        });
        out.row(s.n, csv, r.state.bits(), &buf, &bodies);
    };
    // A run that writes nothing has a loop of its own, which computes only the signals that
    // the metrics read; the thesis's velocity law has one too, which decides with no call.
    let samples = setup.samples;
    macro_rules! run_as {
        ($writes:literal) => {{
            let watch = Watch::<_, $writes> {
                d: &mut d,
                keep: &mut keep,
            };
            match LawDispatch::from(setup.switching_law()) {
                LawDispatch::Velocity(mut law) => engine.run(&mut law, samples, watch),
                LawDispatch::Dynamic(mut law) => engine.run(law.as_mut(), samples, watch),
            }
        }};
    }
    let result = if d.writes() {
        run_as!(true)
    } else {
        run_as!(false)
    };
    d.finish(keep, engine.sample(), Ending::of(result), vec![], |_| {})
}

/// What the run loop does with a sample: the metrics, the comparison with a measured log and,
/// if `WRITES`, the outputs (its switch event, its row for the decimator). Compiled into the
/// loop, one function with no call per sample: the whole sample is built only for a row the
/// decimator takes, so that a sample that is no new extreme costs a few comparisons.
struct Watch<'a, K, const WRITES: bool> {
    d: &'a mut Driver<Row, SwitchState>,
    keep: &'a mut K,
}

impl<K: FnMut(&mut Outputs, &Row), const WRITES: bool> Observer for Watch<'_, K, WRITES> {
    #[inline(always)]
    fn on_sample(&mut self, sample: impl Fn() -> Sample, dec: &Decision) -> bool {
        let Watch { d, keep } = self;
        // What every sample reads; the rest is built again where it is read, so that the
        // compiler computes it only there.
        let s = sample();
        d.collector.push(s.t, s.state.x1, dec.state, || {
            let s = sample();
            (s.state.v1, s.force)
        });
        if d.compares() {
            std::hint::cold_path();
            let s = sample();
            d.compare(s.t, [s.state.x1, s.state.v1, s.state.x2, s.u1, s.u2]);
        }
        if WRITES {
            d.state(s.n, s.t, dec.state, |state| {
                let [s1, s2] = state.bits();
                format!("switch to S = [{s1}, {s2}]")
            });
            let row = || Row {
                s: sample(),
                state: dec.state,
                decision: dec.variable,
            };
            d.keep(s.state.x1, row, &mut **keep);
        }
        d.go_on::<WRITES>(s.n)
    }
}
