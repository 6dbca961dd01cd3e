//! The one run loop's machinery, shared by every plant: the outputs, one progress bar, one
//! decimator, one metrics collector, one switch-event throttle and one interrupt check. A
//! plant's adapter feeds it samples; it ends the run into a [`Summary`].

use super::compare::Comparator;
use super::metrics::{Collector, Metrics};
use super::outputs::Outputs;
use super::{RunError, RunOptions, Summary};
use crate::setup::Setup;
use fours_model::MinMaxDecimator;
use fours_model::{ModelError, Sample};
use fours_record::{Layout, Level};
use std::time::Instant;

/// How a plant's run ended, besides an interruption.
pub(super) enum Ending {
    Completed,
    /// The state diverged: the summary holds the run up to there.
    Diverged(ModelError),
    /// The engine failed (its message, as the recording logs it): the outputs are closed,
    /// and the run is an error.
    Failed(String, RunError),
}

impl Ending {
    /// How an engine's run ended: a divergence keeps what ran; anything else the engine
    /// refuses fails the run.
    pub fn of(result: Result<(), ModelError>) -> Self {
        match result {
            Ok(()) => Ending::Completed,
            Err(e @ (ModelError::Diverged { .. } | ModelError::NotFinite { .. })) => {
                Ending::Diverged(e)
            }
            Err(e) => Ending::Failed(e.to_string(), RunError::Model(e)),
        }
    }
}

/// The driver of one run over rows `R` (what the outputs record of a sample) and switch
/// states `S` (the 4S's S, the PSSS's s).
pub(super) struct Driver<R: Clone, S> {
    pub out: Outputs,
    pub collector: Collector<S>,
    /// The run against the scene's `[measured]` log.
    comparator: Option<Comparator>,
    decimator: MinMaxDecimator<R>,
    bar: Option<indicatif::ProgressBar>,
    /// Samples to report to a watched interrupt: the run's total, 0 for none.
    report: u64,
    interrupt: super::Interrupt,
    /// The interrupt is looked at when `n & check_mask == 0`.
    check_mask: u64,
    interrupted: bool,
    previous: Option<S>,
    /// Whether the outputs still log switches one by one.
    logs_switches: bool,
    csv: bool,
    ts: f64,
    omega0: f64,
    /// Angles and torques (the rig, a rotational plant): the units of a measured series.
    rotational: bool,
    start: Instant,
}

impl<R: Clone, S: Copy + PartialEq> Driver<R, S> {
    /// Opens the outputs for `layout`; `check_mask` sets how often the progress bar moves and
    /// the interrupt is looked at (every sample for 0).
    pub fn open(
        setup: &Setup,
        opts: &RunOptions,
        layout: &Layout,
        collector: Collector<S>,
        check_mask: u64,
    ) -> Result<Self, RunError> {
        let out = Outputs::open(setup, opts, layout)?;
        let total = setup.samples;
        let ts = setup.sampler.ts;
        Ok(Driver {
            out,
            collector,
            comparator: setup.input.measured.clone().map(Comparator::new),
            decimator: MinMaxDecimator::new(bucket(setup, ts, total)),
            bar: progress(opts, total),
            report: if opts.progress { total } else { 0 },
            interrupt: opts.interrupt.clone(),
            check_mask,
            interrupted: false,
            previous: None,
            logs_switches: true,
            csv: opts.csv.is_some(),
            ts,
            omega0: setup.omega0,
            rotational: setup.input.scene.rotational(),
            start: Instant::now(),
        })
    }

    /// Whether the run is compared with a log (else [`Driver::compare`] need not be called).
    #[inline]
    pub fn compares(&self) -> bool {
        self.comparator.is_some()
    }

    /// The sample at `t` with x1, v1, x2, u1, u2, for the comparison with the log.
    #[inline]
    pub fn compare(&mut self, t: f64, values: [f64; 5]) {
        if let Some(c) = &mut self.comparator {
            c.push(t, values);
        }
    }

    /// Whether anything is written at all (else rows need not be computed).
    #[inline]
    pub fn writes(&self) -> bool {
        self.out.writes()
    }

    /// Offers the row `make_row` makes to the decimator, keyed by x1 (made only when it is a
    /// new extreme of its bucket so far); `keep` writes the rows it keeps.
    #[inline]
    pub fn keep(
        &mut self,
        x1: f64,
        make_row: impl FnOnce() -> R,
        mut keep: impl FnMut(&mut Outputs, &R),
    ) {
        let out = &mut self.out;
        self.decimator.push_with(x1, make_row, |r| keep(out, r));
    }

    /// Logs a switch when the state differs from the last sample's, described by `text`;
    /// once the outputs log no more of them, one test.
    #[inline]
    pub fn state(&mut self, n: u64, t: f64, state: S, text: impl FnOnce(S) -> String) {
        if self.logs_switches {
            if self.previous.is_some_and(|p| p != state) {
                self.logs_switches = self.out.switch_to(n, t, || text(state));
            }
            self.previous = Some(state);
        }
    }

    /// After sample `n`: moves the progress bar and looks at the interrupt (every
    /// `check_mask + 1` samples). Whether the run goes on. `WRITES`: whether the loop writes
    /// to the outputs; one that does not meets no write error, so only the interrupt stops it.
    #[inline]
    pub fn go_on<const WRITES: bool>(&mut self, n: u64) -> bool {
        if n & self.check_mask == 0 {
            // Rare: so that the loop's values are spilled around these calls only here.
            std::hint::cold_path();
            if let Some(b) = &self.bar {
                b.set_position(n);
            }
            if self.report > 0 {
                self.interrupt.report(n, self.report);
            }
            self.interrupted |= self.interrupt.is_set();
        }
        !self.interrupted && !(WRITES && self.out.error.is_some())
    }

    /// Flushes the decimator into `keep` and closes the outputs: the ending's error and an
    /// interruption become events, then `notes` (the engine's) and the collector's analyses.
    /// `metrics` adds the engine's own figures to the collector's.
    pub fn finish(
        mut self,
        mut keep: impl FnMut(&mut Outputs, &R),
        last: Sample,
        ending: Ending,
        mut notes: Vec<String>,
        metrics: impl FnOnce(&mut Metrics),
    ) -> Result<Summary, RunError> {
        let out = &mut self.out;
        self.decimator.flush(|r| keep(out, r));
        let diverged = matches!(ending, Ending::Diverged(_));
        let mut m = self.collector.finish(&last);
        metrics(&mut m);
        if diverged {
            // What overflowed is not a number, not a figure of the run.
            for (_, v) in &mut m.0 {
                if v.is_infinite() {
                    *v = f64::NAN;
                }
            }
        }
        let comparison = self.comparator.take().map(Comparator::finish);
        if let Some(c) = &comparison {
            for f in &c.signals {
                m.set_fit(&f.signal, f.fit_percent, f.nrmse);
                // Beside the run's signal of the same name, in its view.
                self.out.series(&fours_record::Series {
                    group: if f.signal == "v1" {
                        "velocity"
                    } else {
                        "displacement"
                    },
                    name: &f.signal,
                    unit: super::comparable_unit(&f.signal, self.rotational),
                    t: &c.t,
                    values: &f.measured,
                });
            }
        }
        notes.extend(self.collector.notes(last.t));
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
        let (n, t) = (last.n, last.t);
        let (diverged, failed, error) = match ending {
            Ending::Completed => (None, None, None),
            Ending::Diverged(e) => (Some(e.clone()), None, Some(e.to_string())),
            Ending::Failed(message, e) => (None, Some(e), Some(message)),
        };
        if let Some(e) = error {
            self.out.event(n, t, Level::Error, e);
        }
        if self.interrupted {
            self.out.event(n, t, Level::Warning, "interrupted".into());
        }
        // The summary's analyses (books, shock criteria, identification) end the recording's log.
        for note in &notes {
            self.out.event(n, t, Level::Info, note.clone());
        }
        let rows = self.out.rows;
        let recordings = self.out.finish().map_err(|e| match e {
            RunError::Output { path, source } => RunError::Stopped { path, source, t },
            e => e,
        })?;
        if let Some(e) = failed {
            return Err(e);
        }
        Ok(Summary {
            samples_run: n,
            ts: self.ts,
            omega0: self.omega0,
            metrics: m,
            last,
            rows_written: if self.csv { rows } else { 0 },
            recordings,
            wall_seconds: self.start.elapsed().as_secs_f64(),
            interrupted: self.interrupted,
            diverged,
            notes,
            comparison,
        })
    }
}

/// The bucket size for the scene's `[record]` rate and row cap.
pub(super) fn bucket(setup: &Setup, ts: f64, total: u64) -> u64 {
    let record = &setup.input.scene.record;
    let every = MinMaxDecimator::<()>::every_for_rate(record.rate, ts);
    if record.max_rows > 0 {
        every.max((2 * (total + 1)).div_ceil(record.max_rows))
    } else {
        every
    }
}

/// The progress bar of a long run (drawn only on a terminal).
fn progress(opts: &RunOptions, total: u64) -> Option<indicatif::ProgressBar> {
    (opts.progress && total > 2_000_000 && !opts.interrupt.is_watched()).then(|| {
        let b = indicatif::ProgressBar::new(total);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {percent:>3}% {human_pos}/{human_len} samples, eta {eta}",
            )
            .expect("a valid template"),
        );
        b
    })
}
