//! `fours sweep`: scenes run over a grid of parameter values, in parallel, into one table
//! with a row per run (the varied values and the run's metrics), and `fours merge` of the
//! tables of a sweep split into shards.
//!
//! The grid's order is fixed: variants outermost (the baseline first), then scenes, then the
//! `--vary` keys in the order given, then the Latin-hypercube draws, the last varying fastest. Run `i` of the grid is always the same run, so the table does
//! not depend on the thread count, and shard `i/N` is the contiguous slice
//! [⌊i·len/N⌋, ⌊(i+1)·len/N⌋) of it. Runs go in chunks: a chunk runs in parallel, its rows
//! are written in order, so memory holds one chunk, not the grid (with variants, also the
//! baseline's metrics at each point, which the variants' rows are compared with).

use super::draws::Draws;
use super::table::{cell, table_error, TableError, TableWriter};
use super::{RunStatus, SceneSet};
use crate::input::{BaseKind, LoadedScene, PlantKind, SceneError, Shard, SpecError, Variant, Vary};
use crate::registry::{describe, metric_named, metric_names, Plugins, METRICS};
use crate::run::Interrupt;
use crate::setup::Setup;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Runs per chunk: enough to keep every thread busy past the slowest run of the chunk.
const CHUNK: u64 = 512;
/// Grids from this many runs on also get a Parquet table.
pub const PARQUET_FROM: u64 = 10_000;

/// Why a sweep or a merge cannot go on; each names what is at fault.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("{0}")]
    Spec(#[from] SpecError),
    #[error("--metric {name}: {message}")]
    Metric { name: String, message: String },
    #[error("{0}")]
    Scene(#[from] SceneError),
    #[error("{0}")]
    Table(#[from] TableError),
}

/// A sweep: variants × scenes × the grid of the varied keys, and the metrics to tabulate.
pub struct Sweep {
    scenes: SceneSet,
    /// The baseline (no overrides) and the named variants; just the baseline without them.
    variants: Vec<Variant>,
    pub vary: Vec<Vary>,
    /// Latin-hypercube draws of tolerances: the innermost dimension.
    draws: Option<Draws>,
    /// Record every run into this folder, as `<scene>-<variant>` (a study's cases).
    record: Option<PathBuf>,
    pub metrics: Vec<&'static str>,
}

/// The largest grid a sweep runs without `--force` (its table is about 10 GB at 10⁷ rows of
/// a scene's twenty metrics).
pub const MAX_RUNS: u64 = 10_000_000;

/// What a shard of a sweep says of itself, beside its table (`<table>.json`): which sweep it
/// belongs to, which of its shards it is, and whether it finished.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShardRecord {
    /// The sweep's identity: a hash of the program, its scenes' texts, the overrides, the
    /// grid and the metrics.
    pub sweep: String,
    pub shard: u64,
    pub of: u64,
    /// Its runs, first..end, of `total`.
    pub first: u64,
    pub end: u64,
    pub total: u64,
    /// Every run of the shard ran (not interrupted, no write error).
    pub finished: bool,
}

impl ShardRecord {
    /// Where the record of the table `table` is.
    pub fn path(table: &Path) -> PathBuf {
        table.with_extension("json")
    }

    fn write(&self, table: &Path) -> Result<(), TableError> {
        let path = Self::path(table);
        let text = serde_json::to_string_pretty(self).map_err(|e| table_error(&path, e))?;
        std::fs::write(&path, text).map_err(|e| table_error(&path, e))
    }

    fn read(table: &Path) -> Result<Self, TableError> {
        let path = Self::path(table);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            table_error(
                table,
                format!(
                    "has no shard record {} ({e}): not a shard of `fours sweep --shard`",
                    path.display()
                ),
            )
        })?;
        serde_json::from_str(&text).map_err(|e| table_error(&path, e))
    }
}

/// FNV-1a, 64 bits: a stable hash (the same on every machine and build) for identities.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The metrics a scene's engine reports (see [`METRICS`]).
pub fn reported_by(input: &LoadedScene) -> Vec<&'static str> {
    let s = &input.scene;
    let shock = s.base.as_ref().is_some_and(|b| b.kind == BaseKind::Versine);
    let rig = s.plant.kind == PlantKind::Rig;
    let identification = s.analysis.identification;
    let spectrum = s.analysis.equivalent_stiffness;
    let compared = |signal: &str| {
        input
            .measured
            .as_ref()
            .is_some_and(|m| m.signals.iter().any(|c| c.signal == signal))
    };
    METRICS
        .iter()
        .map(|(n, _)| *n)
        .filter(|n| match *n {
            "x_s_max" | "x_r_max" | "x_r_peak" => shock,
            "locks" | "lock_delay" | "slips" | "overloads" | "motor_work" | "energy_residual" => {
                rig
            }
            "k_lines" | "coulomb_lines" | "k_dynamic" | "inertia_dynamic" | "viscous_dynamic"
            | "coulomb_dynamic" => identification,
            "k_eq" => spectrum,
            n => match n.strip_prefix("fit_").or(n.strip_prefix("nrmse_")) {
                Some(signal) => compared(signal),
                None => true,
            },
        })
        .collect()
}

impl Sweep {
    /// Reads the scenes, checks the keys, every corner of the grid and the metrics (all of
    /// them reported by the first scene when `metrics` is empty).
    pub fn new(
        scenes: &[PathBuf],
        set: Vec<String>,
        variants: Vec<Variant>,
        vary: Vec<Vary>,
        draws: Option<Draws>,
        metrics: &[String],
        plugins: &Plugins,
        interrupt: &Interrupt,
    ) -> Result<Self, SweepError> {
        if let Some(d) = &draws {
            for (i, x) in d.dists.iter().enumerate() {
                let twice = d.dists[..i].iter().any(|y| y.key == x.key);
                if twice || vary.iter().any(|v| v.key == x.key) {
                    return Err(SpecError::new(
                        "--dist",
                        &x.key,
                        format!("{} is drawn twice, or drawn and varied", x.key),
                    )
                    .into());
                }
            }
        }
        for (i, v) in variants.iter().enumerate() {
            if variants[..i].iter().any(|w| w.name == v.name) {
                return Err(SpecError::new(
                    "--variant",
                    &v.name,
                    format!("{} is named twice", v.name),
                )
                .into());
            }
        }
        let baseline = Variant {
            name: Variant::BASELINE.into(),
            set: vec![],
        };
        let variants = std::iter::once(baseline).chain(variants).collect();
        for (i, v) in vary.iter().enumerate() {
            if vary[..i].iter().any(|w| w.key == v.key) {
                return Err(
                    SpecError::new("--vary", &v.key, format!("{} is varied twice", v.key)).into(),
                );
            }
        }
        let mut sweep = Sweep {
            scenes: SceneSet::read(scenes, set, plugins, interrupt)?,
            variants,
            vary,
            draws,
            record: None,
            metrics: vec![],
        };
        // A variant's key the scene does not have, or a value it rejects, or one the grid
        // varies (which would silently win over the variant's).
        // At the grid's first point: a scene may need a varied key to be whole.
        let (keys, first) = (sweep.keys(), sweep.point(0).2);
        for v in &sweep.variants[1..] {
            let set_keys = v
                .set
                .iter()
                .filter_map(|o| o.split_once('='))
                .map(|(k, _)| k);
            if let Some(k) = set_keys.into_iter().find(|k| keys.contains(k)) {
                return Err(SpecError::new(
                    "--variant",
                    &v.name,
                    format!("sets {k}, which the grid varies: vary it, or set it in the variant, not both"),
                )
                .into());
            }
            for s in 0..sweep.scenes.len() {
                if let Err(e) = sweep.scenes.load_with(s, &v.set, &keys, &first) {
                    return Err(SpecError::new(
                        "--variant",
                        &v.name,
                        format!("the scene rejects it: {e}"),
                    )
                    .into());
                }
            }
        }
        // A key the scene does not have, or a range its validation rejects, shows at a corner
        // of the grid (and of the draws' outer strata).
        let mut dims: Vec<(&'static str, String, f64, f64)> = sweep
            .vary
            .iter()
            .map(|v| {
                (
                    "--vary",
                    v.key.clone(),
                    v.values[0],
                    v.values[v.values.len() - 1],
                )
            })
            .collect();
        if let Some(d) = &sweep.draws {
            for (x, (lo, hi)) in d.dists.iter().zip(d.extremes()) {
                dims.push(("--dist", x.key.clone(), lo, hi));
            }
        }
        for s in 0..sweep.scenes.len() {
            for corner in 0..(1u64 << dims.len().min(16)) {
                let values: Vec<f64> = dims
                    .iter()
                    .enumerate()
                    .map(|(k, d)| if corner >> k & 1 == 1 { d.3 } else { d.2 })
                    .collect();
                if let Err(e) = sweep.load(s, &values) {
                    let culprit = dims
                        .iter()
                        .find(|d| e.key.as_deref() == Some(d.1.as_str()))
                        .or(dims.first());
                    return Err(match culprit {
                        Some(d) => SpecError::new(
                            d.0,
                            &d.1,
                            format!("the scene rejects this grid point: {e}"),
                        )
                        .into(),
                        None => e.into(),
                    });
                }
            }
        }
        let first = sweep.load(0, &sweep.point(0).2)?;
        sweep.metrics = if metrics.is_empty() {
            reported_by(&first.input)
        } else {
            let mut chosen = vec![];
            for m in metrics.iter().flat_map(|m| m.split(',')).map(str::trim) {
                let Some(name) = metric_named(m) else {
                    return Err(SweepError::Metric {
                        name: m.into(),
                        message: format!("no such metric; the metrics are: {}", metric_names()),
                    });
                };
                for s in 0..sweep.scenes.len() {
                    let loaded = sweep.load(s, &sweep.point(0).2)?;
                    if !reported_by(&loaded.input).contains(&name) {
                        return Err(SweepError::Metric {
                            name: m.into(),
                            message: format!(
                                "{} does not report it ({})",
                                loaded.input.path.display(),
                                describe(name).unwrap_or_default()
                            ),
                        });
                    }
                }
                if !chosen.contains(&name) {
                    chosen.push(name);
                }
            }
            chosen
        };
        Ok(sweep)
    }

    /// Runs in the grid.
    pub fn len(&self) -> u64 {
        self.variants.len() as u64 * self.points()
    }

    /// Points of one variant's grid: scenes × the varied keys' values × the draws.
    fn points(&self) -> u64 {
        self.scenes.len() as u64
            * self
                .vary
                .iter()
                .map(|v| v.values.len() as u64)
                .product::<u64>()
            * self.draws.as_ref().map_or(1, |d| d.n)
    }

    /// The sweep's work at the engines' usual rates on one thread [s] (see
    /// [`crate::run::estimate`]): each scene and variant's first point times its points.
    pub fn estimate_seconds(&self) -> f64 {
        let per = (self.points() / self.scenes.len() as u64) as f64;
        let (_, _, first) = self.point(0);
        let mut total = 0.0;
        for v in &self.variants {
            for s in 0..self.scenes.len() {
                if let Ok(setup) = self.scenes.load_with(s, &v.set, &self.keys(), &first) {
                    let opts = crate::run::RunOptions::default();
                    total += crate::run::estimate(&setup, &opts).seconds * per;
                }
            }
        }
        total
    }

    /// Records every run into `dir`: `<scene>-<variant>.rrd` and `.mcap`, each run its own
    /// recording named after its variant under its scene as the application, so the viewer
    /// lists a case's variants side by side.
    pub fn recording_into(mut self, dir: &Path) -> Self {
        self.record = Some(dir.to_path_buf());
        self
    }

    /// The scene files, in the grid's order.
    pub fn scene_paths(&self) -> impl Iterator<Item = &PathBuf> {
        self.scenes.paths()
    }

    /// The baseline and the variants, in the grid's order.
    pub fn variants(&self) -> &[Variant] {
        &self.variants
    }

    /// Whether the sweep has variants beside the baseline.
    pub fn has_variants(&self) -> bool {
        self.variants.len() > 1
    }

    /// The variant, the scene and the values of [`Sweep::keys`] of run `i`.
    fn point(&self, i: u64) -> (usize, usize, Vec<f64>) {
        let mut rest = i % self.points();
        let drawn = self.draws.as_ref().map(|d| {
            let v = d.values(rest % d.n);
            rest /= d.n;
            v
        });
        let mut values = vec![0.0; self.vary.len()];
        for (k, v) in self.vary.iter().enumerate().rev() {
            let n = v.values.len() as u64;
            values[k] = v.values[(rest % n) as usize];
            rest /= n;
        }
        values.extend(drawn.into_iter().flatten());
        ((i / self.points()) as usize, rest as usize, values)
    }

    /// The draw of run `i`, with draws.
    fn draw(&self, i: u64) -> Option<u64> {
        self.draws.as_ref().map(|d| i % self.points() % d.n)
    }

    /// The baseline's scene at `values` (variants are checked in [`Sweep::new`]).
    fn load(&self, scene: usize, values: &[f64]) -> Result<Setup, SceneError> {
        self.scenes.load(scene, &self.keys(), values)
    }

    /// The varied keys, then the drawn ones.
    fn keys(&self) -> Vec<&str> {
        let drawn = self.draws.iter().flat_map(|d| &d.dists);
        self.vary
            .iter()
            .map(|v| v.key.as_str())
            .chain(drawn.map(|d| d.key.as_str()))
            .collect()
    }

    /// The sweep's identity, which its shards carry: a hash of the program and its revision,
    /// the scenes' texts, the overrides, the grid (keys and every value's bits) and the
    /// metrics, as 16 hex digits.
    pub fn identity(&self) -> String {
        let mut s = format!(
            "fours {} {}\n{}",
            env!("CARGO_PKG_VERSION"),
            crate::GIT_REVISION,
            self.scenes.identity_text()
        );
        for v in &self.variants[1..] {
            s += &format!("--variant {}: {}\n", v.name, v.set.join("; "));
        }
        for v in &self.vary {
            s += &format!("--vary {}", v.key);
            for x in &v.values {
                s += &format!(" {:016x}", x.to_bits());
            }
            s.push('\n');
        }
        if let Some(d) = &self.draws {
            s += &format!("--samples {} --seed {}\n", d.n, d.seed);
            for x in &d.dists {
                s += &format!("--dist {} {:?}\n", x.key, x.law);
            }
        }
        s += &self.metrics.join(",");
        format!("{:016x}", fnv1a(s.as_bytes()))
    }

    /// The table's columns: `run`, `variant` (with variants), `scene` (with several
    /// scenes), the varied keys, `draw` and the drawn keys (with draws), the metrics (with variants each followed by `<metric>_diff`, its
    /// difference to the baseline at the same point, and `<metric>_ratio`, its ratio to it),
    /// `status`.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["run".to_string()];
        if self.has_variants() {
            h.push("variant".into());
        }
        if self.scenes.len() > 1 {
            h.push("scene".into());
        }
        h.extend(self.vary.iter().map(|v| v.key.clone()));
        if let Some(d) = &self.draws {
            h.push("draw".into());
            h.extend(d.dists.iter().map(|x| x.key.clone()));
        }
        for m in &self.metrics {
            h.push(m.to_string());
            if self.has_variants() {
                h.push(format!("{m}_diff"));
                h.push(format!("{m}_ratio"));
            }
        }
        h.push("status".into());
        h
    }

    /// Runs run `i`: its varied values, metrics (NaN where the run could not give one) and
    /// status (`ok`, `diverged: …`, `invalid: …`, `failed: …`, `interrupted: …`); none if
    /// the sweep was interrupted before it started (a run that never started is no row).
    pub fn run(&self, i: u64) -> Option<RunRow> {
        if self.scenes.interrupt.is_set() {
            return None;
        }
        let (variant, scene, values) = self.point(i);
        let v = &self.variants[variant];
        let record = self.record.as_deref().map(|dir| (dir, v.name.as_str()));
        let (summary, status) = self
            .scenes
            .run_with(scene, &v.set, &self.keys(), &values, record);
        let metrics = self
            .metrics
            .iter()
            .map(|m| {
                summary
                    .as_ref()
                    .and_then(|s| s.metrics.get(m))
                    .unwrap_or(f64::NAN)
            })
            .collect();
        Some(RunRow {
            run: i,
            variant,
            scene,
            values,
            metrics,
            baseline: None,
            status,
        })
    }
}

/// One row of the table.
#[derive(Clone, Debug)]
pub struct RunRow {
    pub run: u64,
    variant: usize,
    scene: usize,
    pub values: Vec<f64>,
    pub metrics: Vec<f64>,
    /// The baseline's metrics at the same point (with variants).
    baseline: Option<Vec<f64>>,
    pub status: RunStatus,
}

impl RunRow {
    fn record(&self, sweep: &Sweep) -> Vec<String> {
        let mut r = vec![self.run.to_string()];
        if sweep.has_variants() {
            r.push(sweep.variants[self.variant].name.clone());
        }
        if sweep.scenes.len() > 1 {
            r.push(sweep.scenes.name(self.scene).to_string());
        }
        let varied = sweep.vary.len();
        r.extend(self.values[..varied].iter().map(|v| cell(*v)));
        if let Some(d) = sweep.draw(self.run) {
            r.push(d.to_string());
            r.extend(self.values[varied..].iter().map(|v| cell(*v)));
        }
        for (k, m) in self.metrics.iter().enumerate() {
            r.push(cell(*m));
            if sweep.has_variants() {
                let b = self.baseline.as_ref().map_or(f64::NAN, |b| b[k]);
                r.push(cell(m - b));
                r.push(cell(m / b));
            }
        }
        r.push(self.status.to_string());
        r
    }
}

/// The baseline's metrics at each point a sweep's variant rows are compared with: from the
/// baseline's own rows, or run for that when a shard holds variant rows only.
#[derive(Default)]
struct Baselines(std::collections::HashMap<u64, Vec<f64>>);

impl Baselines {
    /// Gives each row of the chunk the baseline at its point.
    fn attach(&mut self, sweep: &Sweep, pool: &rayon::ThreadPool, rows: &mut [RunRow]) {
        if !sweep.has_variants() {
            return;
        }
        let points = sweep.points();
        for r in rows.iter().filter(|r| r.variant == 0) {
            self.0.insert(r.run, r.metrics.clone());
        }
        let mut missing: Vec<u64> = rows
            .iter()
            .map(|r| r.run % points)
            .filter(|p| !self.0.contains_key(p))
            .collect();
        missing.sort_unstable();
        missing.dedup();
        let ran: Vec<(u64, Vec<f64>)> = pool.install(|| {
            missing
                .into_par_iter()
                .filter_map(|p| sweep.run(p).map(|r| (p, r.metrics)))
                .collect()
        });
        self.0.extend(ran);
        for r in rows {
            r.baseline = self.0.get(&(r.run % points)).cloned();
        }
    }
}

/// What a sweep did.
#[derive(Clone, Debug)]
pub struct SweepReport {
    pub runs: u64,
    /// Runs whose status is not `ok`.
    pub not_ok: u64,
    pub files: Vec<PathBuf>,
    pub wall_seconds: f64,
    pub interrupted: bool,
}

/// Runs the runs `range` of `sweep` on `jobs` threads into `table` (and its Parquet twin
/// when `parquet`). Rows are written chunk by chunk, so an error or Ctrl-C leaves every
/// finished chunk in the table.
pub fn execute(
    sweep: &Sweep,
    shard: Option<Shard>,
    jobs: usize,
    table: &Path,
    parquet: bool,
    progress: bool,
) -> Result<SweepReport, SweepError> {
    let range = shard.map_or(0..sweep.len(), |s| s.range(sweep.len()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| table_error(table, e))?;
    let mut out = TableWriter::create(table, &sweep.header(), parquet)?;
    let mut record = shard.map(|s| ShardRecord {
        sweep: sweep.identity(),
        shard: s.index,
        of: s.count,
        first: range.start,
        end: range.end,
        total: sweep.len(),
        finished: false,
    });
    if let Some(r) = &record {
        r.write(table)?;
    }
    let total = range.end - range.start;
    let interrupt = &sweep.scenes.interrupt;
    if progress {
        interrupt.report(0, total);
    }
    let bar = (progress && total > 1 && !interrupt.is_watched()).then(|| {
        let b = indicatif::ProgressBar::new(total);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} runs, {per_sec}, eta {eta}",
            )
            .expect("a valid template"),
        );
        b
    });
    let start = Instant::now();
    let mut baselines = Baselines::default();
    let (mut runs, mut not_ok, mut interrupted) = (0u64, 0u64, false);
    let mut at = range.start;
    while at < range.end {
        if sweep.scenes.interrupt.is_set() {
            interrupted = true;
            break;
        }
        let end = (at + CHUNK).min(range.end);
        let mut rows: Vec<RunRow> = pool.install(|| {
            (at..end)
                .into_par_iter()
                .filter_map(|i| {
                    let r = sweep.run(i);
                    if let Some(b) = &bar {
                        b.inc(1);
                    }
                    if progress {
                        interrupt.advance();
                    }
                    r
                })
                .collect()
        });
        baselines.attach(sweep, &pool, &mut rows);
        runs += rows.len() as u64;
        not_ok += rows.iter().filter(|r| !r.status.is_ok()).count() as u64;
        let records: Vec<Vec<String>> = rows.iter().map(|r| r.record(sweep)).collect();
        out.write(&records)?;
        at = end;
    }
    // Ctrl-C during the last chunk stopped its runs too.
    interrupted |= sweep.scenes.interrupt.is_set();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let files = out.finish()?;
    if let Some(r) = &mut record {
        r.finished = !interrupted;
        r.write(table)?;
    }
    Ok(SweepReport {
        runs,
        not_ok,
        files,
        wall_seconds: start.elapsed().as_secs_f64(),
        interrupted,
    })
}

/// Joins the tables of a sharded sweep into `out`: exactly one sweep's complete set of
/// finished shards (by their records, [`ShardRecord`]), in any order, each cell a number
/// where the header says so. Streams the rows into `out.partial` and renames it when the
/// whole table is written; on an error nothing is left.
pub fn merge(shards: &[PathBuf], out: &Path, parquet: bool) -> Result<Vec<PathBuf>, TableError> {
    let (header, readers) = check_shards(shards)?;
    let mut w = TableWriter::create(out, &header, parquet)?;
    match copy_rows(&header, readers, &mut w) {
        Ok(()) => w.finish(),
        Err(e) => {
            w.abandon();
            Err(e)
        }
    }
}

type Rows = csv::StringRecordsIntoIter<std::fs::File>;

/// The shards' common header and their readers in run order, after their records say they
/// are one sweep's complete set of finished shards.
fn check_shards(
    shards: &[PathBuf],
) -> Result<(Vec<String>, Vec<(PathBuf, ShardRecord, Rows)>), TableError> {
    let mut readers: Vec<(PathBuf, ShardRecord, Rows)> = vec![];
    let mut header: Option<(PathBuf, Vec<String>)> = None;
    for path in shards {
        let mut r = csv::Reader::from_path(path).map_err(|e| table_error(path, e))?;
        let h: Vec<String> = r
            .headers()
            .map_err(|e| table_error(path, e))?
            .iter()
            .map(str::to_string)
            .collect();
        if h.first().map(String::as_str) != Some("run") {
            return Err(table_error(
                path,
                "not a sweep table: its first column is not `run`",
            ));
        }
        match &header {
            None => header = Some((path.clone(), h)),
            Some((first, h0)) if *h0 != h => {
                return Err(table_error(
                    path,
                    format!(
                        "its columns ({}) differ from those of {} ({}): not shards of one sweep",
                        h.join(","),
                        first.display(),
                        h0.join(",")
                    ),
                ))
            }
            _ => {}
        }
        let record = ShardRecord::read(path)?;
        if let Some((p, first, _)) = readers.first() {
            if record.sweep != first.sweep || record.of != first.of {
                return Err(table_error(
                    path,
                    format!(
                        "is shard {} of {} of sweep {}, but {} is of sweep {} ({} shards): not shards of one sweep (another scene, --set, grid or program)",
                        record.shard, record.of, record.sweep, p.display(), first.sweep, first.of
                    ),
                ));
            }
        }
        if let Some((p, _, _)) = readers.iter().find(|(_, r, _)| r.shard == record.shard) {
            return Err(table_error(
                path,
                format!("is shard {} again (so is {})", record.shard, p.display()),
            ));
        }
        if !record.finished {
            return Err(table_error(
                path,
                format!(
                    "shard {} of {} did not finish (interrupted or failed): run it again",
                    record.shard, record.of
                ),
            ));
        }
        readers.push((path.clone(), record, r.into_records()));
    }
    let Some((_, header)) = header else {
        return Err(table_error(Path::new("."), "no shard tables given"));
    };
    let of = readers[0].1.of;
    let missing: Vec<String> = (0..of)
        .filter(|i| !readers.iter().any(|(_, r, _)| r.shard == *i))
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(table_error(
            &readers[0].0,
            format!(
                "the sweep has {of} shards: shard {} {} missing",
                missing.join(", "),
                if missing.len() == 1 { "is" } else { "are" }
            ),
        ));
    }
    readers.sort_by_key(|(_, r, _)| r.shard);
    Ok((header, readers))
}

/// Copies every shard's rows, checking that they are its runs in order and that each cell a
/// number belongs in parses as one.
fn copy_rows(
    header: &[String],
    readers: Vec<(PathBuf, ShardRecord, Rows)>,
    w: &mut TableWriter,
) -> Result<(), TableError> {
    let text_columns = ["run", "variant", "scene", "draw", "status"];
    for (path, record, records) in readers {
        let mut batch = vec![];
        let mut next = record.first;
        for rec in records {
            let rec = rec.map_err(|e| table_error(&path, e))?;
            let line = rec.position().map_or(0, |p| p.line());
            let at = |m: String| table_error(&path, format!("line {line}: {m}"));
            let run: Option<u64> = rec.get(0).and_then(|s| s.parse().ok());
            if run != Some(next) || next >= record.end {
                return Err(at(match run {
                    Some(r) if r < next => format!("run {r} is there twice"),
                    Some(r) if r >= record.end => {
                        format!(
                            "run {r} is past the shard's runs {}…{}",
                            record.first,
                            record.end - 1
                        )
                    }
                    Some(r) => format!("runs {next}…{} are missing", r - 1),
                    None => format!("a row without a run number after run {next}"),
                }));
            }
            for (h, cell) in header.iter().zip(rec.iter()) {
                if !text_columns.contains(&h.as_str()) && cell.parse::<f64>().is_err() {
                    return Err(at(format!("column {h}: `{cell}` is not a number")));
                }
            }
            next += 1;
            batch.push(rec.iter().map(str::to_string).collect());
            if batch.len() as u64 >= CHUNK {
                w.write(&batch)?;
                batch.clear();
            }
        }
        if next != record.end {
            return Err(table_error(
                &path,
                format!(
                    "ends at run {} of the shard's {}…{}: truncated",
                    next as i64 - 1,
                    record.first,
                    record.end - 1
                ),
            ));
        }
        w.write(&batch)?;
    }
    Ok(())
}
