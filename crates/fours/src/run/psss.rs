//! The PSSS's adapter: its exact engine under the scene's law, its samples into the driver
//! (the engine reports them in the 4S's terms: x2 = u2 = y, u1 = x1 − x0; s = s1, s2 = 0:
//! there is no second switch).

use super::driver::{Driver, Ending};
use super::metrics::Collector;
use super::outputs::Outputs;
use super::signals::{sig, values, SignalDef, SignalTable, Unit};
use super::{shock_criteria, spectrum, RunError, RunOptions, Summary};
use crate::setup::{PsssModel, Setup};
use fours_model::{simulate, Engine, PsssEngine, Sample};
use fours_record::{Body, Pose, Spring, View};

/// A sample as recorded: the engine's, with the state of s over the period from it.
#[derive(Clone, Copy)]
struct Row {
    s: Sample,
    closed: bool,
    /// k_eff over the period from the sample [N/m] (Eq. 2.4).
    k_eff: f64,
}

const SIGNALS: &[SignalDef<Row>] = &[
    sig("displacement", "x1", Unit::Fixed("m"), |r| r.s.state.x1),
    sig("displacement", "u1", Unit::Fixed("m"), |r| r.s.u1),
    sig("displacement", "u2", Unit::Fixed("m"), |r| r.s.u2),
    sig("displacement", "x0", Unit::Fixed("m"), |r| r.s.x0),
    sig("velocity", "v1", Unit::Fixed("m/s"), |r| r.s.state.v1),
    sig("switch", "s1", Unit::Fixed("-"), |r| r.closed as u8 as f64),
    sig("stiffness", "k_eff", Unit::Fixed("N/m"), |r| r.k_eff),
    sig("force", "spring", Unit::Fixed("N"), |r| r.s.spring_force),
    sig("energy", "kinetic", Unit::Fixed("J"), |r| r.s.kinetic),
    sig("energy", "spring_fixed", Unit::Fixed("J"), |r| r.s.spring1),
    sig("energy", "spring_switched", Unit::Fixed("J"), |r| {
        r.s.spring2
    }),
    sig("energy", "work_base", Unit::Fixed("J"), |r| {
        r.s.books.work_base
    }),
    sig("energy", "dissipated", Unit::Fixed("J"), |r| {
        r.s.books.viscous
    }),
];

/// The names the 4S plots read carry the PSSS's counterparts: u1 = x1 − x0 (spring k − Δk),
/// u2 = y (spring Δk), s1 = s (1: closed, k_eff = k).
fn table() -> SignalTable<Row> {
    SignalTable {
        signals: SIGNALS,
        bodies: vec![
            Body::new("spring_end", [0.05, 0.2, 0.2], [120, 120, 120]),
            Body::new("payload", [0.2, 0.3, 0.3], [40, 110, 200]),
            Body::new("base", [0.05, 0.4, 0.4], [90, 90, 90]),
        ],
        views: vec![
            View::new("Displacement and spring deformations", &["displacement"]),
            View::new("Velocity", &["velocity"]),
            View::new("Switch state and stiffness", &["switch", "stiffness"]),
            View::new("Spring force", &["force"]),
            View::new("Energies", &["energy"]),
        ],
        springs: vec![
            Spring {
                name: "spring_fixed",
                from: Some(2),
                to: 1,
                color: [200, 60, 60],
            },
            Spring {
                name: "spring_switched",
                from: Some(2),
                to: 0,
                color: [60, 160, 80],
            },
        ],
    }
}

pub(super) fn run(setup: &Setup, m: &PsssModel, opts: &RunOptions) -> Result<Summary, RunError> {
    let collector = Collector::new(m.sampler.instant(setup.samples), shock_criteria(setup))
        .spectral(spectrum(setup));
    let mut d: Driver<Row, bool> =
        Driver::open(setup, opts, &table().layout(false), collector, 0xFFFF)?;
    let mut engine = PsssEngine::new(
        m.psss.clone(),
        m.base.clone(),
        m.sampler.ts,
        m.initial,
        true,
    )?;
    let mut buf = Vec::with_capacity(SIGNALS.len());
    let mut keep = |out: &mut Outputs, r: &Row| {
        let s = &r.s;
        let y = s.state.x2;
        let csv = [s.t, s.state.x1, s.state.v1, y, s.u1, y];
        values(SIGNALS, r, &mut buf);
        let bodies = [s.x0 + y, s.state.x1, s.x0].map(|x| Pose {
            translation: [x, 0.0, 0.0],
            angle: 0.0,
        });
        out.row(s.n, csv, [r.closed as u8, 0], &buf, &bodies);
    };
    let writes = d.writes();
    let mut law = setup.switching_law();
    let psss = &m.psss;
    let result = simulate(&mut engine, law.as_mut(), setup.samples, |s, dec| {
        // s is s1 of the 4S's S.
        let closed = dec.state.bits()[0] == 1;
        d.collector
            .push(s.t, s.state.x1, closed, || (s.state.v1, s.force));
        if d.compares() {
            d.compare(s.t, [s.state.x1, s.state.v1, s.state.x2, s.u1, s.u2]);
        }
        if writes {
            let k_eff = psss.k_eff(closed);
            d.state(s.n, s.t, closed, |closed| {
                let what = if closed { "closes" } else { "opens" };
                format!("switch s {what}: k_eff = {k_eff} N/m")
            });
            let row = || Row {
                s: *s,
                closed,
                k_eff,
            };
            d.keep(s.state.x1, row, &mut keep);
        }
        d.go_on::<true>(s.n)
    });
    d.finish(keep, engine.sample(), Ending::of(result), vec![], |_| {})
}
