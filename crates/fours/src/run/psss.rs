//! The PSSS's adapter: its exact engine under its own law, its samples into the driver in the
//! 4S's terms (x2 = u2 = y, u1 = x1 − x0, s1 = s, s2 = 0: there is no second switch).

use super::driver::{Driver, Ending};
use super::metrics::Collector;
use super::outputs::Outputs;
use super::signals::{sig, values, SignalDef, SignalTable, Unit};
use super::{shock_criteria, RunError, RunOptions, Summary};
use crate::setup::{PsssModel, Setup};
use fours_model::{EnergyBooks, PsssEngine, PsssSample, Sample, State};
use fours_record::{Body, Pose, Spring, View};

const SIGNALS: &[SignalDef<PsssSample>] = &[
    sig("displacement", "x1", Unit::Fixed("m"), |s| s.state.x1),
    sig("displacement", "u1", Unit::Fixed("m"), |s| s.relative_x1()),
    sig("displacement", "u2", Unit::Fixed("m"), |s| s.state.y),
    sig("displacement", "x0", Unit::Fixed("m"), |s| s.x0),
    sig("velocity", "v1", Unit::Fixed("m/s"), |s| s.state.v1),
    sig("switch", "s1", Unit::Fixed("-"), |s| s.closed as u8 as f64),
    sig("stiffness", "k_eff", Unit::Fixed("N/m"), |s| s.k_eff),
    sig("force", "spring", Unit::Fixed("N"), |s| s.spring_force),
    sig("energy", "kinetic", Unit::Fixed("J"), |s| s.kinetic),
    sig("energy", "spring_fixed", Unit::Fixed("J"), |s| {
        s.spring_fixed
    }),
    sig("energy", "spring_switched", Unit::Fixed("J"), |s| {
        s.spring_switched
    }),
    sig("energy", "work_base", Unit::Fixed("J"), |s| {
        s.books.work_base
    }),
    sig("energy", "dissipated", Unit::Fixed("J"), |s| s.books.damper),
];

/// The names the 4S plots read carry the PSSS's counterparts: u1 = x1 − x0 (spring k − Δk),
/// u2 = y (spring Δk), s1 = s (1: closed, k_eff = k).
fn table() -> SignalTable<PsssSample> {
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

/// A PSSS sample in the 4S summary's terms: x2 = u2 = y, u1 = x1 − x0, spring1 and spring2
/// the springs k − Δk and Δk, the damper's heat as viscous loss.
fn as_sample(s: &PsssSample) -> Sample {
    Sample {
        n: s.n,
        t: s.t,
        state: State {
            x1: s.state.x1,
            v1: s.state.v1,
            x2: s.state.y,
        },
        u1: s.relative_x1(),
        u2: s.state.y,
        x0: s.x0,
        v0: s.v0,
        force: 0.0,
        spring_force: s.spring_force,
        kinetic: s.kinetic,
        spring1: s.spring_fixed,
        spring2: s.spring_switched,
        books: EnergyBooks {
            work_base: s.books.work_base,
            viscous: s.books.damper,
            ..EnergyBooks::default()
        },
    }
}

pub(super) fn run(setup: &Setup, m: &PsssModel, opts: &RunOptions) -> Result<Summary, RunError> {
    let collector = Collector::new(m.sampler.instant(setup.samples), shock_criteria(setup));
    let mut d: Driver<PsssSample, bool> =
        Driver::open(setup, opts, &table().layout(false), collector, 0xFFFF)?;
    let mut engine = PsssEngine::new(
        m.psss.clone(),
        m.base.clone(),
        m.law,
        m.sampler.ts,
        m.initial,
        true,
    )?;
    let mut buf = Vec::with_capacity(SIGNALS.len());
    let mut keep = |out: &mut Outputs, s: &PsssSample| {
        let y = s.state.y;
        let csv = [s.t, s.state.x1, s.state.v1, y, s.relative_x1(), y];
        values(SIGNALS, s, &mut buf);
        let bodies = [s.x0 + y, s.state.x1, s.x0].map(|x| Pose {
            translation: [x, 0.0, 0.0],
            angle: 0.0,
        });
        out.row(s.n, csv, [s.closed as u8, 0], &buf, &bodies);
    };
    let writes = d.writes();
    let result = engine.run(setup.samples, |s| {
        d.collector.push(s.t, s.state.x1, s.closed);
        if writes {
            let k_eff = s.k_eff;
            d.state(s.n, s.t, s.closed, |closed| {
                let what = if closed { "closes" } else { "opens" };
                format!("switch s {what}: k_eff = {k_eff} N/m")
            });
            d.keep(s.state.x1, s, &mut keep);
        }
        d.go_on(s.n)
    });
    let ending = match result {
        Ok(()) => Ending::Completed,
        Err(e) => Ending::Diverged(e),
    };
    d.finish(keep, as_sample(&engine.sample()), ending, vec![], |_| {})
}
