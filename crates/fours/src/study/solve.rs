//! `fours solve`: the values of scene keys at which runs' metrics hit targets, the inverse
//! of a sweep. E.g. the bearing friction at which the thesis's regression (Eq. 4.31) of a
//! simulated Sec. 4.4.1 sweep gives Table 4.2, or the air gap at which the clutch locks
//! 21 ms after the command.
//!
//! MINPACK's Levenberg–Marquardt (the `levenberg-marquardt` crate) minimises the targets'
//! relative errors over the free keys, each scaled by its guess, with a forward-difference
//! Jacobian whose runs go in parallel. Every run is a row of a table written as it goes, so
//! a solve that fails or is interrupted keeps what it tried.

use super::sweep::reported_by;
use super::table::{cell, TableError, TableWriter};
use super::SceneSet;
use crate::input::{Free, SceneError, SpecError, Target};
use crate::registry::{describe, Plugins};
use crate::run::Interrupt;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt, TerminationReason};

/// A fit stops once a step changes its cost, or its estimates, by less than this fraction:
/// the log's noise makes further digits meaningless (standard errors are rarely below 1e-5
/// of the values), and MINPACK's default, 30 ε, costs a rig fit twice the runs for them.
const FIT_TOL: f64 = 1e-7;
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use rayon::prelude::*;
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Why a solve cannot start; each names the argument at fault.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    #[error("{0}")]
    Spec(#[from] SpecError),
    #[error("{0}")]
    Scene(#[from] SceneError),
    #[error("{0}")]
    Table(#[from] TableError),
    #[error("{0}")]
    Usage(String),
}

/// How hard to search.
#[derive(Clone, Debug)]
pub struct SolveOptions {
    /// A target is met when its relative error (absolute for a target of 0) is at most this.
    pub tol: f64,
    /// The Jacobian's difference step, relative to each key's value (and at least that
    /// share of 1 % of its guess; of 1 for a guess of 0).
    pub step: f64,
    /// Stop after this many runs.
    pub max_runs: usize,
    pub jobs: usize,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            tol: 1e-6,
            step: 1e-4,
            max_runs: 200,
            jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
        }
    }
}

/// A checked problem: scenes, free keys, and what their runs should do.
pub struct Solve {
    pub(super) scenes: SceneSet,
    pub free: Vec<Free>,
    pub targets: Vec<Target>,
    /// The scene of each target.
    target_scene: Vec<usize>,
    /// Instead of targets: fit one scene's run to its `[measured]` log.
    pub(super) log: Option<LogGoal>,
}

/// A fit's goal: the run's signals against the log's, each residual ŷ − y divided by the
/// signal's spread about its mean and weighted, so that the sum of squares is
/// Σ w² NRMSE² over the signals, on at most [`LogGoal::MAX_STAMPS`] stamps each.
#[derive(Clone, Debug)]
pub(super) struct LogGoal {
    pub signals: Vec<String>,
    pub weights: Vec<f64>,
    /// ‖y − ȳ‖ of each signal over the stamps used.
    pub spreads: Vec<f64>,
    /// Every `stride`-th of the first `reached` stamps is used.
    pub stride: usize,
    pub reached: usize,
    /// Stamps used per signal.
    pub stamps: usize,
}

impl LogGoal {
    pub const MAX_STAMPS: usize = 5000;

    /// The residuals of a run's comparison; None when it did not reach every stamp.
    pub fn residuals(&self, c: &crate::run::Comparison) -> Option<Vec<f64>> {
        let mut r = Vec::with_capacity(self.signals.len() * self.stamps);
        for ((s, w), spread) in self.signals.iter().zip(&self.weights).zip(&self.spreads) {
            let f = c.fit(s)?;
            if f.measured.len() < self.reached {
                return None;
            }
            for i in (0..self.reached).step_by(self.stride) {
                r.push(w * (f.simulated[i] - f.measured[i]) / spread);
            }
        }
        Some(r)
    }
}

impl Solve {
    /// Reads the scenes and checks that every scene takes the free keys at their guesses,
    /// every target names a scene and a metric that scene reports, and every scene has a
    /// target.
    pub fn new(
        scenes: &[PathBuf],
        set: Vec<String>,
        free: Vec<Free>,
        targets: Vec<Target>,
        plugins: &Plugins,
        interrupt: &Interrupt,
    ) -> Result<Self, SolveError> {
        for (i, f) in free.iter().enumerate() {
            if free[..i].iter().any(|g| g.key == f.key) {
                return Err(SpecError::new("--free", &f.key, "is free twice").into());
            }
        }
        if free.is_empty() || targets.is_empty() {
            return Err(SolveError::Usage(
                "give at least one --free key=guess and one --target [scene:]metric=value".into(),
            ));
        }
        if targets.len() < free.len() {
            return Err(SolveError::Usage(format!(
                "{} free keys need at least as many targets, not {}",
                free.len(),
                targets.len()
            )));
        }
        let set = SceneSet::read(scenes, set, plugins, interrupt)?;
        let keys: Vec<&str> = free.iter().map(|f| f.key.as_str()).collect();
        let guesses: Vec<f64> = free.iter().map(|f| f.guess).collect();
        let mut reports = vec![];
        for s in 0..set.len() {
            set.load(s, &[], &[])?;
            match set.load(s, &keys, &guesses) {
                Ok(l) => reports.push(reported_by(&l.input)),
                Err(e) => {
                    let f = free
                        .iter()
                        .find(|f| e.key.as_deref() == Some(f.key.as_str()));
                    let spec =
                        f.map_or_else(|| keys.join(", "), |f| format!("{}={}", f.key, f.guess));
                    let message = format!("the scene rejects the guess: {e}");
                    return Err(SpecError::new("--free", &spec, message).into());
                }
            }
        }
        let names: Vec<&str> = (0..set.len()).map(|s| set.name(s)).collect();
        if let Some((i, n)) = names
            .iter()
            .enumerate()
            .find(|(i, n)| names[..*i].contains(n))
        {
            return Err(SolveError::Usage(format!(
                "{} and {} have the same file stem {n}, which targets name a scene by",
                scenes[names.iter().position(|m| m == n).unwrap_or(0)].display(),
                scenes[i].display()
            )));
        }
        let mut target_scene = vec![];
        for t in &targets {
            let spec = format!("{}={}", t.label(), t.value);
            let err = |m: String| SolveError::from(SpecError::new("--target", &spec, m));
            let s = match (&t.scene, names.len()) {
                (None, 1) => 0,
                (None, _) => {
                    return Err(err(format!("name its scene, one of: {}", names.join(", "))))
                }
                (Some(n), _) => names.iter().position(|m| m == n).ok_or_else(|| {
                    err(format!(
                        "no scene {n}; the scenes are: {}",
                        names.join(", ")
                    ))
                })?,
            };
            if !reports[s].contains(&t.metric) {
                return Err(err(format!(
                    "{} does not report it ({})",
                    names[s],
                    describe(t.metric).unwrap_or_default()
                )));
            }
            target_scene.push(s);
        }
        if let Some(s) = (0..set.len()).find(|s| !target_scene.contains(s)) {
            return Err(SolveError::Usage(format!(
                "scene {} has no target: name it in a --target {}:metric=value",
                names[s], names[s]
            )));
        }
        Ok(Solve {
            scenes: set,
            free,
            targets,
            target_scene,
            log: None,
        })
    }

    /// A fit of scene 0 of `scenes` to its log (checked by [`super::fit::Fit::new`]).
    pub(super) fn with_log(scenes: SceneSet, free: Vec<Free>, goal: LogGoal) -> Self {
        Solve {
            scenes,
            free,
            targets: vec![],
            target_scene: vec![],
            log: Some(goal),
        }
    }

    /// The table's columns: `run`, `kind` (start, step or jacobian), the free keys, the
    /// targets' metrics and `max_error` (a fit: each signal's fit_* and the `cost`, the sum
    /// of squared residuals), `status`.
    fn header(&self) -> Vec<String> {
        let mut h = vec!["run".to_string(), "kind".into()];
        h.extend(self.free.iter().map(|f| f.key.clone()));
        match &self.log {
            None => {
                h.extend(self.targets.iter().map(Target::label));
                h.push("max_error".into());
            }
            Some(g) => {
                h.extend(g.signals.iter().map(|s| format!("fit_{s}")));
                h.push("cost".into());
            }
        }
        h.push("status".into());
        h
    }

    /// The number of residuals.
    fn residual_count(&self) -> usize {
        match &self.log {
            None => self.targets.len(),
            Some(g) => g.signals.len() * g.stamps,
        }
    }

    /// Whether a point is done: every target met. A fit is never done this way: it stops at
    /// a least-squares minimum.
    fn meets(&self, p: &Point, tol: f64) -> bool {
        self.log.is_none() && p.max_error() <= tol
    }

    /// Runs every scene at the free keys' `values`.
    pub(super) fn evaluate(&self, values: &[f64]) -> Point {
        if let Some(g) = &self.log {
            let keys: Vec<&str> = self.free.iter().map(|f| f.key.as_str()).collect();
            let (summary, status) = self.scenes.run(0, &keys, values);
            let comparison = summary.and_then(|s| s.comparison);
            let got = g
                .signals
                .iter()
                .map(|s| {
                    comparison
                        .as_ref()
                        .and_then(|c| c.fit(s))
                        .map_or(f64::NAN, |f| f.fit_percent)
                })
                .collect();
            let errors = comparison.as_ref().and_then(|c| g.residuals(c));
            let failure = match (&errors, status.is_ok()) {
                (_, false) => Some(format!("{}: {status}", self.scenes.name(0))),
                (None, true) => Some(format!(
                    "{}: the run did not reach every stamp of the log",
                    self.scenes.name(0)
                )),
                _ => None,
            };
            return Point {
                values: values.to_vec(),
                got,
                errors: errors.unwrap_or_else(|| vec![f64::NAN; self.residual_count()]),
                failure,
                fit: true,
            };
        }
        let keys: Vec<&str> = self.free.iter().map(|f| f.key.as_str()).collect();
        let runs: Vec<_> = (0..self.scenes.len())
            .map(|s| self.scenes.run(s, &keys, values))
            .collect();
        let got: Vec<f64> = self
            .targets
            .iter()
            .zip(&self.target_scene)
            .map(|(t, &s)| {
                runs[s]
                    .0
                    .as_ref()
                    .and_then(|m| m.metrics.get(t.metric))
                    .unwrap_or(f64::NAN)
            })
            .collect();
        let failure = runs
            .iter()
            .enumerate()
            .find(|(_, (_, st))| !st.is_ok())
            .map(|(s, (_, st))| format!("{}: {st}", self.scenes.name(s)));
        let errors: Vec<f64> = self
            .targets
            .iter()
            .zip(&got)
            .map(|(t, g)| t.error(*g))
            .collect();
        Point {
            values: values.to_vec(),
            got,
            errors,
            failure,
            fit: false,
        }
    }

    /// Searches from the guesses; the table goes to `table`.
    pub fn run(&self, opts: &SolveOptions, table: &Path) -> Result<Solution, SolveError> {
        let start = Instant::now();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(opts.jobs.max(1))
            .build()
            .map_err(|e| SolveError::Usage(e.to_string()))?;
        let p0 = DVector::from_iterator(
            self.free.len(),
            self.free.iter().map(|f| f.guess / f.scale()),
        );
        let problem = Problem {
            solve: self,
            opts,
            pool,
            p: p0,
            book: RefCell::new(Book {
                points: vec![],
                table: TableWriter::create(table, &self.header(), false)?,
                failure: None,
                interrupted: false,
                out_of_runs: false,
                failed_jacobian: None,
                flat: None,
                worst_norm: 0.0,
                bar: indicatif::ProgressBar::new_spinner().with_style(
                    indicatif::ProgressStyle::with_template("{spinner} {msg} ({elapsed})")
                        .expect("a valid template"),
                ),
            }),
        };
        problem
            .book
            .borrow()
            .bar
            .enable_steady_tick(std::time::Duration::from_millis(200));
        // The run budget is kept by the book; MINPACK's own count of residual evaluations
        // (a Jacobian counts as none) only has to stay out of its way.
        let mut lm = LevenbergMarquardt::new()
            .with_patience(opts.max_runs.max(1))
            .with_stepbound(1.0);
        if self.log.is_some() {
            lm = lm.with_ftol(FIT_TOL).with_xtol(FIT_TOL);
        }
        let (problem, report) = lm.minimize(problem);
        let mut book = problem.book.into_inner();
        book.bar.finish_and_clear();
        // Ctrl-C during the last trial stopped its run without the search asking again.
        book.interrupted |= self.scenes.interrupt.is_set();
        if let Some(e) = book.failure {
            return Err(e);
        }
        let runs = book.points.len();
        // The best run: one that meets every target if any does, then by the sum of squared
        // errors; only runs that ended ok with every metric finite count.
        let best = book
            .points
            .into_iter()
            .filter(|p| p.is_ok() && p.errors.iter().all(|e| e.is_finite()))
            .min_by(|a, b| {
                let met = |p: &Point| !self.meets(p, opts.tol);
                met(a).cmp(&met(b)).then(a.norm().total_cmp(&b.norm()))
            });
        book.table.finish()?;
        let Some(best) = best else {
            return Err(SolveError::Usage(format!(
                "{} before any run ended ok with every target's metric: the table {} holds every run with its status",
                if book.interrupted {
                    "interrupted"
                } else {
                    "stopped"
                },
                table.display()
            )));
        };
        let met = self.meets(&best, opts.tol);
        let termination = if met {
            "every target met".to_string()
        } else if book.interrupted {
            "interrupted".into()
        } else if book.out_of_runs {
            format!("stopped at --max-runs {}", opts.max_runs)
        } else if let Some(why) = book.failed_jacobian {
            why
        } else if let (Some(flat), None) = (book.flat, &self.log) {
            // A fit names the keys nothing moves with among its undetermined ones.
            flat
        } else {
            match report.termination {
                TerminationReason::Converged { .. } | TerminationReason::Orthogonal => {
                    "at a least-squares minimum: the steps no longer reduce the errors".into()
                }
                TerminationReason::NoImprovementPossible(_) => {
                    "no step reduces the errors any more at machine precision".into()
                }
                TerminationReason::LostPatience => {
                    format!("stopped at --max-runs {}", opts.max_runs)
                }
                TerminationReason::Numerical(what) => format!("a non-finite {what} in the search"),
                t => format!("stopped ({t:?})"),
            }
        };
        Ok(Solution {
            cost: best.norm(),
            values: best.values,
            got: best.got,
            errors: best.errors,
            met,
            runs,
            termination,
            interrupted: book.interrupted,
            wall_seconds: start.elapsed().as_secs_f64(),
        })
    }
}

/// What a solve found: the best point of its runs.
#[derive(Clone, Debug)]
pub struct Solution {
    /// The sum of the squared errors there.
    pub cost: f64,
    /// The free keys' values, in the order given.
    pub values: Vec<f64>,
    /// The targets' metrics there.
    pub got: Vec<f64>,
    /// Their errors: relative (absolute for a target of 0).
    pub errors: Vec<f64>,
    /// Whether every target is met to the tolerance.
    pub met: bool,
    pub runs: usize,
    /// Why the search stopped.
    pub termination: String,
    pub interrupted: bool,
    pub wall_seconds: f64,
}

/// One evaluation: every scene run once.
#[derive(Clone, Debug)]
pub(super) struct Point {
    pub values: Vec<f64>,
    /// The targets' metrics, or a fit's fit_* per signal.
    pub got: Vec<f64>,
    /// The targets' errors, or a fit's residuals.
    pub errors: Vec<f64>,
    /// The first scene's status that is not `ok`, with the scene's name.
    pub failure: Option<String>,
    /// A fit's point: its table row ends with the cost, not the largest error.
    fit: bool,
}

impl Point {
    pub fn is_ok(&self) -> bool {
        self.failure.is_none()
    }

    /// `ok`, or the first scene's status that is not.
    fn status(&self) -> &str {
        self.failure.as_deref().unwrap_or("ok")
    }

    pub fn norm(&self) -> f64 {
        self.errors.iter().map(|e| e * e).sum::<f64>()
    }

    /// The largest error; infinite when a metric is missing or not finite.
    fn max_error(&self) -> f64 {
        self.errors.iter().fold(0.0, |m, e| {
            if e.is_finite() {
                m.max(e.abs())
            } else {
                f64::INFINITY
            }
        })
    }

    fn record(&self, run: usize, kind: &str) -> Vec<String> {
        let mut r = vec![run.to_string(), kind.to_string()];
        r.extend(self.values.iter().map(|v| cell(*v)));
        r.extend(self.got.iter().map(|v| cell(*v)));
        r.push(cell(if self.fit {
            self.norm()
        } else {
            self.max_error()
        }));
        r.push(self.status().to_string());
        r
    }
}

/// Every run so far, and the table they go to.
struct Book {
    points: Vec<Point>,
    table: TableWriter,
    failure: Option<SolveError>,
    interrupted: bool,
    /// The search asked for more runs than `--max-runs`.
    out_of_runs: bool,
    /// Why the last Jacobian could not be formed (its runs failed both ways).
    failed_jacobian: Option<String>,
    /// A free key no target moved with, over the last Jacobian's step.
    flat: Option<String>,
    /// The largest norm of the errors of a run that ended ok: a failed run must look worse.
    worst_norm: f64,
    /// Runs so far and the best error, drawn only on a terminal.
    bar: indicatif::ProgressBar,
}

/// The search's view of a solve: variables p = value / guess's size.
struct Problem<'a> {
    solve: &'a Solve,
    opts: &'a SolveOptions,
    pool: rayon::ThreadPool,
    p: DVector<f64>,
    book: RefCell<Book>,
}

/// The residual of a run that failed, at the least: MINPACK rejects a trial whose errors
/// are ten times those of the point it stands on, so the trust region shrinks away from it.
const FAILED: f64 = 1e6;

impl Problem<'_> {
    fn values(&self, p: &DVector<f64>) -> Vec<f64> {
        p.iter()
            .zip(&self.solve.free)
            .map(|(p, f)| f.bounded(p * f.scale()))
            .collect()
    }

    /// The points at `ps`, run in parallel where not run before, and booked in order.
    fn points(&self, ps: &[DVector<f64>], kind: &str) -> Option<Vec<Point>> {
        if self.solve.scenes.interrupt.is_set() {
            self.book.borrow_mut().interrupted = true;
            return None;
        }
        let values: Vec<Vec<f64>> = ps.iter().map(|p| self.values(p)).collect();
        let known = |v: &Vec<f64>| {
            self.book
                .borrow()
                .points
                .iter()
                .find(|q| &q.values == v)
                .cloned()
        };
        let cached: Vec<Option<Point>> = values.iter().map(known).collect();
        let fresh_needed = cached.iter().filter(|c| c.is_none()).count();
        if self.book.borrow().points.len() + fresh_needed > self.opts.max_runs {
            self.book.borrow_mut().out_of_runs = true;
            return None;
        }
        let solve = self.solve;
        let fresh: Vec<Point> = self.pool.install(|| {
            values
                .par_iter()
                .zip(&cached)
                .filter(|(_, c)| c.is_none())
                .map(|(v, _)| solve.evaluate(v))
                .collect()
        });
        let mut book = self.book.borrow_mut();
        for p in &fresh {
            let record = p.record(book.points.len(), kind);
            if let Err(e) = book.table.write(&[record]) {
                book.failure.get_or_insert(e.into());
                return None;
            }
            if let Some(r) = Self::residuals_of(p) {
                book.worst_norm = book.worst_norm.max(r.norm());
            }
            book.points.push(p.clone());
            let (what, measure): (&str, fn(&Point) -> f64) = if self.solve.log.is_some() {
                ("cost", Point::norm)
            } else {
                ("max error", Point::max_error)
            };
            let best = book
                .points
                .iter()
                .filter(|q| q.is_ok())
                .map(measure)
                .fold(f64::INFINITY, f64::min);
            let n = book.points.len();
            book.bar
                .set_message(format!("{n} runs, smallest {what} {best:.2e}"));
            book.bar.tick();
        }
        let mut fresh = fresh.into_iter();
        Some(
            cached
                .into_iter()
                .map(|c| c.unwrap_or_else(|| fresh.next().expect("one fresh point per gap")))
                .collect(),
        )
    }

    fn residuals_of(p: &Point) -> Option<DVector<f64>> {
        (p.is_ok() && p.errors.iter().all(|e| e.is_finite()))
            .then(|| DVector::from_column_slice(&p.errors))
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, p: &DVector<f64>) {
        self.p.copy_from(p);
    }

    fn params(&self) -> DVector<f64> {
        self.p.clone()
    }

    /// The targets' errors; all zero once every one is within the tolerance, which is how
    /// the search learns it is done.
    fn residuals(&self) -> Option<DVector<f64>> {
        let kind = if self.book.borrow().points.is_empty() {
            "start"
        } else {
            "step"
        };
        let point = self.points(std::slice::from_ref(&self.p), kind)?.remove(0);
        let m = self.solve.residual_count();
        Some(match Self::residuals_of(&point) {
            Some(_) if self.solve.meets(&point, self.opts.tol) => DVector::zeros(m),
            Some(r) => r,
            None => DVector::from_element(m, FAILED.max(10.0 * self.book.borrow().worst_norm)),
        })
    }

    /// Forward differences; a backward one where the forward run fails.
    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let (n, m) = (self.p.len(), self.solve.residual_count());
        let base = self
            .points(std::slice::from_ref(&self.p), "step")?
            .remove(0);
        let r0 = Self::residuals_of(&base)?;
        let h: Vec<f64> = self
            .p
            .iter()
            .map(|p| self.opts.step * p.abs().max(1e-2))
            .collect();
        let shifted = |sign: f64| -> Vec<DVector<f64>> {
            (0..n)
                .map(|i| {
                    let mut q = self.p.clone();
                    q[i] += sign * h[i];
                    q
                })
                .collect()
        };
        let forward = self.points(&shifted(1.0), "jacobian")?;
        let mut j = DMatrix::zeros(m, n);
        self.book.borrow_mut().flat = None;
        for i in 0..n {
            let (r, sign) = match Self::residuals_of(&forward[i]) {
                Some(r) => (r, 1.0),
                None => {
                    let back = self.points(&shifted(-1.0)[i..=i], "jacobian")?.remove(0);
                    match Self::residuals_of(&back) {
                        Some(r) => (r, -1.0),
                        None => {
                            self.book.borrow_mut().failed_jacobian = Some(format!(
                                "the runs beside {} = {:e} failed both ways ({}; {})",
                                self.solve.free[i].key,
                                self.values(&self.p)[i],
                                forward[i].status(),
                                back.status()
                            ));
                            return None;
                        }
                    }
                }
            };
            if r == r0 {
                self.book.borrow_mut().flat.get_or_insert_with(|| {
                    let f = &self.solve.free[i];
                    format!(
                        "{} with {} over a step of {:.3e}: give a larger --step \
                         (a metric that moves in steps, like the rig's lock_delay, needs one \
                         larger than its steps)",
                        if self.solve.log.is_some() {
                            "the fit's residual does not move"
                        } else {
                            "no target moves"
                        },
                        f.key,
                        h[i] * f.scale()
                    )
                });
            }
            j.set_column(i, &((r - &r0) * (sign / h[i])));
        }
        Some(j)
    }
}
