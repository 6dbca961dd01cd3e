//! `fours fit`: the scene keys at which a run reproduces a measured log, by `solve`'s
//! Levenberg–Marquardt on the time-series residual (MATLAB's parameter estimation, the
//! thesis's Sec. 4.4.1 by hand), with the estimates' standard errors and correlations from
//! the Jacobian at the optimum, and the calibrated scene written out.

use super::solve::{LogGoal, Solution, Solve, SolveError, SolveOptions};
use super::SceneSet;
use crate::input::{Free, SpecError};
use crate::registry::Plugins;
use crate::run::Interrupt;
use nalgebra::DMatrix;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// A checked fit: the solve behind it.
pub struct Fit {
    solve: Solve,
    path: PathBuf,
    /// The scene's text with the `--set` overrides applied: what the fitted scene starts from.
    text: String,
}

/// What a fit found.
#[derive(Clone, Debug)]
pub struct Fitted {
    pub solution: Solution,
    /// Each key's fit percentage per signal at the guesses, and at the estimates.
    pub fit_before: Vec<f64>,
    pub fit_after: Vec<f64>,
    /// Standard errors σ̂ √((JᵀJ)⁻¹)_jj of the estimates, in the keys' units (NaN where
    /// JᵀJ is singular).
    pub standard_errors: Vec<f64>,
    /// Their correlation matrix.
    pub correlation: DMatrix<f64>,
    /// σ̂² = Σ r² / (m − p), the residual variance the errors rest on.
    pub residual_variance: f64,
    /// Residuals per signal and in all.
    pub residuals: usize,
}

impl Fitted {
    /// The keys the signals do not determine: a standard error above the estimate's size,
    /// or a correlation above 0.99 with another key; with why.
    pub fn unidentified(&self, free: &[Free]) -> Vec<(String, String)> {
        let mut out = vec![];
        for (j, f) in free.iter().enumerate() {
            let v = self.solution.values[j];
            let se = self.standard_errors[j];
            if !se.is_finite() || se > v.abs() {
                out.push((
                    f.key.clone(),
                    format!("standard error {se:.3e} above its value {v:.3e}"),
                ));
                continue;
            }
            for (k, g) in free.iter().enumerate() {
                let r = self.correlation[(j, k)];
                if k != j && r.abs() > 0.99 {
                    out.push((f.key.clone(), format!("correlation {r:.4} with {}", g.key)));
                    break;
                }
            }
        }
        out
    }
}

impl Fit {
    /// Reads the scene (it must have a `[measured]` log), checks that it takes the free keys
    /// at their guesses, and that the log has each of `signals` (default: every compared one)
    /// and `weights` name only those.
    pub fn new(
        scene: &Path,
        set: Vec<String>,
        free: Vec<Free>,
        signals: Vec<String>,
        weights: Vec<(String, f64)>,
        plugins: &Plugins,
        interrupt: &Interrupt,
    ) -> Result<Self, SolveError> {
        if free.is_empty() {
            return Err(SolveError::Usage(
                "give at least one --free key=guess[:min:max]".into(),
            ));
        }
        for (i, f) in free.iter().enumerate() {
            if free[..i].iter().any(|g| g.key == f.key) {
                return Err(SpecError::new("--free", &f.key, "is free twice").into());
            }
        }
        let scenes = SceneSet::read(&[scene.to_path_buf()], set, plugins, interrupt)?;
        let setup = scenes.load(0, &[], &[])?;
        let keys: Vec<&str> = free.iter().map(|f| f.key.as_str()).collect();
        let guesses: Vec<f64> = free.iter().map(|f| f.guess).collect();
        scenes.load(0, &keys, &guesses).map_err(|e| {
            let f = free
                .iter()
                .find(|f| e.key.as_deref() == Some(f.key.as_str()));
            let spec = f.map_or_else(|| keys.join(", "), |f| format!("{}={}", f.key, f.guess));
            SolveError::from(SpecError::new(
                "--free",
                &spec,
                format!("the scene rejects the guess: {e}"),
            ))
        })?;
        let Some(log) = setup.input.measured.clone() else {
            return Err(SolveError::Usage(format!(
                "{}: has no [measured] log to fit to: name one there or give --measured FILE",
                scene.display()
            )));
        };
        let have: Vec<&str> = log.signals.iter().map(|s| s.signal.as_str()).collect();
        let signals = if signals.is_empty() {
            have.iter().map(|s| s.to_string()).collect()
        } else {
            signals
        };
        for s in &signals {
            if !have.contains(&s.as_str()) {
                return Err(SpecError::new(
                    "--signal",
                    s,
                    format!(
                        "the log {} maps no column to it (its signals: {})",
                        log.path.display(),
                        have.join(", ")
                    ),
                )
                .into());
            }
        }
        for (s, w) in &weights {
            if !signals.contains(s) {
                return Err(SpecError::new(
                    "--weight",
                    s,
                    format!("is not a fitted signal ({})", signals.join(", ")),
                )
                .into());
            }
            if !(w.is_finite() && *w > 0.0) {
                return Err(SpecError::new("--weight", s, "a weight is > 0").into());
            }
        }
        // The stamps every run reaches: up to its last sample, less two sampling periods,
        // for a key that sets ω0 moves T_s = 2π/(η_s ω0) and with it the last sample.
        let t_last = setup.sampler.instant(setup.samples) - 2.0 * setup.sampler.ts;
        let reached = log.t.partition_point(|&t| t <= t_last);
        let stride = reached.div_ceil(LogGoal::MAX_STAMPS).max(1);
        let stamps = reached.div_ceil(stride);
        let mut spreads = vec![];
        for s in &signals {
            let m = log
                .signals
                .iter()
                .find(|m| &m.signal == s)
                .expect("checked");
            let y: Vec<f64> = m.values[..reached]
                .iter()
                .step_by(stride)
                .copied()
                .collect();
            let mean = y.iter().sum::<f64>() / y.len() as f64;
            let spread = y
                .iter()
                .map(|v| (v - mean) * (v - mean))
                .sum::<f64>()
                .sqrt();
            if !(spread > 0.0) {
                return Err(SpecError::new(
                    "--signal",
                    s,
                    "the log's column is constant over the run: nothing to fit",
                )
                .into());
            }
            spreads.push(spread);
        }
        let weights = signals
            .iter()
            .map(|s| weights.iter().find(|(n, _)| n == s).map_or(1.0, |w| w.1))
            .collect();
        let solve = Solve::with_log(
            scenes,
            free,
            LogGoal {
                signals,
                weights,
                spreads,
                stride,
                reached,
                stamps,
            },
        );
        Ok(Fit {
            solve,
            path: scene.to_path_buf(),
            text: setup.input.text.clone(),
        })
    }

    pub fn free(&self) -> &[Free] {
        &self.solve.free
    }

    pub fn signals(&self) -> &[String] {
        &self.solve.log.as_ref().expect("a fit").signals
    }

    /// Fits from the guesses (the table of runs to `table`), then the statistics at the
    /// estimates.
    pub fn run(&self, opts: &SolveOptions, table: &Path) -> Result<Fitted, SolveError> {
        let guesses: Vec<f64> = self.solve.free.iter().map(|f| f.guess).collect();
        let before = self.solve.evaluate(&guesses).got;
        let solution = self.solve.run(opts, table)?;
        let (standard_errors, correlation, residual_variance, residuals) =
            self.statistics(&solution, opts);
        let after = self.solve.evaluate(&solution.values).got;
        Ok(Fitted {
            fit_before: before,
            fit_after: after,
            standard_errors,
            correlation,
            residual_variance,
            residuals,
            solution,
        })
    }

    /// σ̂² (JᵀJ)⁻¹ at the estimates, J by central differences in the keys' units (its runs
    /// in parallel).
    fn statistics(
        &self,
        s: &Solution,
        opts: &SolveOptions,
    ) -> (Vec<f64>, DMatrix<f64>, f64, usize) {
        let p = s.values.len();
        let m = s.errors.len();
        let h: Vec<f64> = self
            .solve
            .free
            .iter()
            .zip(&s.values)
            .map(|(f, v)| opts.step * v.abs().max(1e-2 * f.scale()))
            .collect();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(opts.jobs.max(1))
            .build()
            .ok();
        let shifted: Vec<(usize, f64)> = (0..p).flat_map(|j| [(j, 1.0), (j, -1.0)]).collect();
        let eval = |&(j, sign): &(usize, f64)| {
            let mut v = s.values.clone();
            v[j] += sign * h[j];
            self.solve.evaluate(&v).errors
        };
        let runs: Vec<Vec<f64>> = match &pool {
            Some(pool) => pool.install(|| shifted.par_iter().map(eval).collect()),
            None => shifted.iter().map(eval).collect(),
        };
        let mut jac = DMatrix::zeros(m, p);
        for j in 0..p {
            for i in 0..m {
                jac[(i, j)] = (runs[2 * j][i] - runs[2 * j + 1][i]) / (2.0 * h[j]);
            }
        }
        // A key nothing moves with (a zero column) has an infinite error; the others' come
        // from the rest of the Jacobian.
        let norms: Vec<f64> = (0..p).map(|j| jac.column(j).norm()).collect();
        let largest = norms.iter().copied().fold(0.0, f64::max);
        let moving: Vec<usize> = (0..p).filter(|&j| norms[j] > 1e-12 * largest).collect();
        let sub = DMatrix::from_fn(m, moving.len(), |i, k| jac[(i, moving[k])]);
        let sigma2 = s.cost / (m.saturating_sub(moving.len())).max(1) as f64;
        let mut cov = DMatrix::from_element(p, p, f64::NAN);
        for j in (0..p).filter(|j| !moving.contains(j)) {
            cov[(j, j)] = f64::INFINITY;
        }
        if let Some(inv) = (sub.transpose() * &sub).try_inverse() {
            for (a, &ja) in moving.iter().enumerate() {
                for (b, &jb) in moving.iter().enumerate() {
                    cov[(ja, jb)] = inv[(a, b)] * sigma2;
                }
            }
        }
        let se: Vec<f64> = (0..p).map(|j| cov[(j, j)].sqrt()).collect();
        let corr = DMatrix::from_fn(p, p, |a, b| cov[(a, b)] / (se[a] * se[b]));
        (se, corr, sigma2, m)
    }

    /// The scene as fitted (its `--set` overrides applied) with the estimates written in,
    /// the log's path made absolute (the file may live elsewhere than the scene) and a
    /// comment saying where the values come from, at `out`.
    pub fn write_scene(&self, f: &Fitted, out: &Path, date: &str) -> Result<PathBuf, String> {
        let mut doc: toml_edit::DocumentMut = self
            .text
            .parse()
            .map_err(|e| format!("{}: {e}", self.path.display()))?;
        if let Some(log) = self.solve.scenes.measured_path(0) {
            doc["measured"]["file"] = toml_edit::value(log.to_string_lossy().into_owned());
        }
        for (free, v) in self.solve.free.iter().zip(&f.solution.values) {
            let parts: Vec<&str> = free.key.split('.').collect();
            let mut item = doc.as_item_mut();
            for part in &parts[..parts.len() - 1] {
                item = &mut item[part];
            }
            let last = parts[parts.len() - 1];
            item[last] = toml_edit::value(*v);
        }
        let log = self
            .solve
            .log
            .as_ref()
            .map(|g| g.signals.join(", "))
            .unwrap_or_default();
        let mut head = format!(
            "# Fitted by `fours fit` on {date} to the [measured] log ({log}) of {}.\n",
            self.path.display()
        );
        for ((free, v), se) in self
            .solve
            .free
            .iter()
            .zip(&f.solution.values)
            .zip(&f.standard_errors)
        {
            head += &format!(
                "#   {} = {v:e} ± {se:.3e} (guess {})\n",
                free.key, free.guess
            );
        }
        for ((s, b), a) in self.signals().iter().zip(&f.fit_before).zip(&f.fit_after) {
            head += &format!("#   fit_{s}: {b:.3} % at the guesses, {a:.3} % fitted\n");
        }
        let body = doc.to_string();
        std::fs::write(out, head + &body).map_err(|e| format!("{}: {e}", out.display()))?;
        Ok(out.to_path_buf())
    }
}
