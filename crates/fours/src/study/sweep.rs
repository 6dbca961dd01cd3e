//! `fours sweep`: scenes run over a grid of parameter values, in parallel, into one table
//! with a row per run (the varied values and the run's metrics), and `fours merge` of the
//! tables of a sweep split into shards.
//!
//! The grid's order is fixed: scenes outermost, then the `--vary` keys in the order given,
//! the last varying fastest. Run `i` of the grid is always the same run, so the table does
//! not depend on the thread count, and shard `i/N` is the contiguous slice
//! [⌊i·len/N⌋, ⌊(i+1)·len/N⌋) of it. Runs go in chunks: a chunk runs in parallel, its rows
//! are written in order, so memory holds one chunk, not the grid.

use crate::metrics::{self, Metrics, METRICS};
use crate::runner::{self, RunOptions, INTERRUPTED};
use crate::scene::{self, BaseKind, LoadedScene, PlantKind, SceneError};
use crate::Plugins;
use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use rayon::prelude::*;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Instant;

/// Runs per chunk: enough to keep every thread busy past the slowest run of the chunk.
const CHUNK: u64 = 512;
/// Grids from this many runs on also get a Parquet table.
pub const PARQUET_FROM: u64 = 10_000;

/// Why a sweep or a merge cannot go on; each names what is at fault.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("--vary {spec}: {message}")]
    Vary { spec: String, message: String },
    #[error("--metric {name}: {message}")]
    Metric { name: String, message: String },
    #[error("--shard {spec}: {message}")]
    Shard { spec: String, message: String },
    #[error("{0}")]
    Scene(#[from] SceneError),
    #[error("{}: {message}", path.display())]
    Table { path: PathBuf, message: String },
}

fn vary_error(spec: &str, message: impl Into<String>) -> SweepError {
    SweepError::Vary {
        spec: spec.into(),
        message: message.into(),
    }
}

/// A sweep file: an experiment of chapter 6 (or a design study) as a whole sweep, so a
/// figure is one command, `fours sweep FILE`. Scene paths are relative to the file.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// What the sweep reproduces (shown by `fours list`).
    pub description: String,
    pub sweep: SweepSpec,
}

/// `[sweep]`: the same as the command line's arguments.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    pub scenes: Vec<PathBuf>,
    #[serde(default)]
    pub set: Vec<String>,
    pub vary: Vec<String>,
    #[serde(default)]
    pub metrics: Vec<String>,
}

impl SweepFile {
    /// Whether a TOML text is a sweep file (it has a `[sweep]` table) rather than a scene.
    pub fn is_sweep(text: &str) -> bool {
        has_table(text, "sweep")
    }

    /// Reads a sweep file; its scene paths come back relative to the current directory,
    /// and each must exist and every `vary` must parse.
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let mut f: SweepFile = load_toml(path, "sweep")?;
        resolve_scenes(path, &mut f.sweep.scenes, "sweep.scenes")?;
        if f.sweep.vary.is_empty() {
            return Err(file_error(
                path,
                Some("sweep.vary"),
                "give at least one vary",
            ));
        }
        for v in &f.sweep.vary {
            Vary::parse(v).map_err(|e| file_error(path, Some("sweep.vary"), e.to_string()))?;
        }
        Ok(f)
    }
}

/// Whether a TOML text has the table `[name]`.
pub(crate) fn has_table(text: &str, name: &str) -> bool {
    text.parse::<toml::Table>()
        .is_ok_and(|t| t.get(name).is_some_and(toml::Value::is_table))
}

/// An error in a sweep or solve file, at `key`.
pub(crate) fn file_error(path: &Path, key: Option<&str>, message: impl Into<String>) -> SceneError {
    SceneError {
        file: path.to_path_buf(),
        line: None,
        key: key.map(str::to_string),
        message: message.into(),
    }
}

/// Reads a TOML file of `what` (sweep, solve) into `T`; a parse error names its line.
pub(crate) fn load_toml<T: serde::de::DeserializeOwned>(
    path: &Path,
    what: &str,
) -> Result<T, SceneError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| file_error(path, None, format!("cannot read the {what}: {e}")))?;
    toml::from_str(&text).map_err(|e| SceneError {
        line: e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1),
        ..file_error(path, None, e.message().trim())
    })
}

/// Makes a file's scene paths relative to the current directory; each must exist, and there
/// must be one at least.
pub(crate) fn resolve_scenes(
    path: &Path,
    scenes: &mut [PathBuf],
    key: &str,
) -> Result<(), SceneError> {
    let dir = path.parent().unwrap_or(Path::new(""));
    if scenes.is_empty() {
        return Err(file_error(path, Some(key), "give at least one scene"));
    }
    for s in scenes {
        *s = dir.join(&*s);
        if !s.is_file() {
            return Err(file_error(
                path,
                Some(key),
                format!("{} is not a file", s.display()),
            ));
        }
    }
    Ok(())
}

/// One varied key and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    /// Dotted scene key, e.g. `base.eta_d`.
    pub key: String,
    pub values: Vec<f64>,
}

impl Vary {
    /// Parses `key=start:stop:count[:log]`: `count` values from `start` to `stop`
    /// (both included), evenly spaced, or evenly on a log scale with `:log`.
    pub fn parse(spec: &str) -> Result<Self, SweepError> {
        const FORM: &str = "write key=start:stop:count or key=start:stop:count:log";
        let (key, range) = spec.split_once('=').ok_or_else(|| vary_error(spec, FORM))?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(str::is_empty) {
            return Err(vary_error(
                spec,
                format!("`{key}` is not a dotted scene key such as sampling.eta_s ({FORM})"),
            ));
        }
        let parts: Vec<&str> = range.split(':').map(str::trim).collect();
        let log = match parts.get(3) {
            None => false,
            Some(&"log") => true,
            Some(other) => {
                return Err(vary_error(
                    spec,
                    format!("`{other}` is not a spacing: the fourth field is `log` or nothing"),
                ))
            }
        };
        if !(3..=4).contains(&parts.len()) {
            return Err(vary_error(spec, FORM));
        }
        let number = |name: &str, s: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    vary_error(spec, format!("{key}: {name} `{s}` is not a finite number"))
                })
        };
        let start = number("start", parts[0])?;
        let stop = number("stop", parts[1])?;
        let count: u64 = parts[2].parse().map_err(|_| {
            vary_error(
                spec,
                format!("{key}: count `{}` is not a whole number >= 1", parts[2]),
            )
        })?;
        if count < 1 {
            return Err(vary_error(
                spec,
                format!("{key}: count {count} is below 1 (count >= 1)"),
            ));
        }
        if start > stop {
            return Err(vary_error(
                spec,
                format!("{key}: start {start} is after stop {stop} (start <= stop)"),
            ));
        }
        if count == 1 && start != stop {
            return Err(vary_error(
                spec,
                format!("{key}: one value between {start} and {stop} is ambiguous (count 1 needs start = stop)"),
            ));
        }
        if log && start <= 0.0 {
            return Err(vary_error(
                spec,
                format!("{key}: a log range needs 0 < start <= stop, got {start}:{stop}"),
            ));
        }
        let values = (0..count)
            .map(|i| {
                if i == 0 {
                    start
                } else if i == count - 1 {
                    stop
                } else {
                    let f = i as f64 / (count - 1) as f64;
                    if log {
                        start * (stop / start).powf(f)
                    } else {
                        start + f * (stop - start)
                    }
                }
            })
            .collect();
        Ok(Vary {
            key: key.to_string(),
            values,
        })
    }
}

/// `--shard i/N`: the i-th of N contiguous slices of the grid, 0 ≤ i < N.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    pub fn parse(spec: &str) -> Result<Self, SweepError> {
        let bad = |m: String| SweepError::Shard {
            spec: spec.into(),
            message: m,
        };
        let (i, n) = spec
            .split_once('/')
            .ok_or_else(|| bad("write i/N, e.g. 0/4 for the first of four".into()))?;
        let (i, n): (u64, u64) = match (i.trim().parse(), n.trim().parse()) {
            (Ok(i), Ok(n)) => (i, n),
            _ => return Err(bad("i and N are whole numbers".into())),
        };
        if n < 1 || i >= n {
            return Err(bad(format!("needs 0 <= i < N and N >= 1, got {i}/{n}")));
        }
        Ok(Shard { index: i, count: n })
    }

    /// The runs of this shard in a grid of `len` runs.
    pub fn range(&self, len: u64) -> std::ops::Range<u64> {
        let at = |k: u64| ((len as u128 * k as u128) / self.count as u128) as u64;
        at(self.index)..at(self.index + 1)
    }
}

/// A scene file read once, and its name in the table.
#[derive(Clone, Debug)]
struct SceneFile {
    path: PathBuf,
    text: String,
    name: String,
}

/// Scene files read once, the `--set` overrides of every run and the plugins: what a sweep
/// and a solve run their points with.
#[derive(Clone)]
pub(crate) struct SceneSet {
    files: Vec<SceneFile>,
    set: Vec<String>,
    plugins: Plugins,
}

impl SceneSet {
    pub(crate) fn read(
        paths: &[PathBuf],
        set: Vec<String>,
        plugins: &Plugins,
    ) -> Result<Self, SceneError> {
        let mut files = vec![];
        for path in paths {
            let text = crate::scene::read(path)?;
            let name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scene".into());
            files.push(SceneFile {
                path: path.clone(),
                text,
                name,
            });
        }
        Ok(SceneSet {
            files,
            set,
            plugins: plugins.clone(),
        })
    }

    pub(crate) fn len(&self) -> usize {
        self.files.len()
    }

    /// Scene `i`'s file stem.
    pub(crate) fn name(&self, i: usize) -> &str {
        &self.files[i].name
    }

    /// Scene `i` with `keys` set to `values` (after the `--set` overrides).
    pub(crate) fn load(
        &self,
        i: usize,
        keys: &[&str],
        values: &[f64],
    ) -> Result<LoadedScene, SceneError> {
        let f = &self.files[i];
        let mut overrides = self.set.clone();
        overrides.extend(
            keys.iter()
                .zip(values)
                .map(|(k, x)| format!("{k}={}", toml_number(*x))),
        );
        scene::parse(&f.path, &f.text, &overrides, &self.plugins)
    }

    /// Runs scene `i` at `values` of `keys`: its metrics (none when it could not run) and
    /// status (`ok`, `diverged: …`, `interrupted: …`, `invalid: …`, `failed: …`).
    pub(crate) fn run(&self, i: usize, keys: &[&str], values: &[f64]) -> (Option<Metrics>, String) {
        match self.load(i, keys, values) {
            Err(e) => (None, format!("invalid: {e}")),
            Ok(loaded) => match runner::run(&loaded, &RunOptions::default()) {
                Err(e) => (None, format!("failed: {e}")),
                Ok(s) => {
                    let status = match &s.diverged {
                        Some(e) => format!("diverged: {e}"),
                        None if s.interrupted => {
                            format!("interrupted: at t = {:.6} s", s.last.t)
                        }
                        None => "ok".into(),
                    };
                    (Some(s.metrics), status)
                }
            },
        }
    }
}

/// A sweep: scenes × the grid of the varied keys, and the metrics to tabulate.
pub struct Sweep {
    scenes: SceneSet,
    pub vary: Vec<Vary>,
    pub metrics: Vec<&'static str>,
}

/// TOML for a value: whole numbers without a point (integer keys accept them, float keys
/// too), the rest in Rust's shortest round-trip form.
fn toml_number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v:?}")
    }
}

/// A table cell: the same value always prints the same way, so tables compare byte for byte.
fn cell(v: f64) -> String {
    if v.is_finite() && v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v:?}")
    }
}

/// The metrics a scene's engine reports (see [`METRICS`]).
pub fn reported_by(s: &scene::Scene) -> Vec<&'static str> {
    let shock = s.base.as_ref().is_some_and(|b| b.kind == BaseKind::Versine);
    let rig = s.plant.kind == PlantKind::Rig;
    let identification = s.analysis.identification;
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
            _ => true,
        })
        .collect()
}

impl Sweep {
    /// Reads the scenes, checks the keys, every corner of the grid and the metrics (all of
    /// them reported by the first scene when `metrics` is empty).
    pub fn new(
        scenes: &[PathBuf],
        set: Vec<String>,
        vary: Vec<Vary>,
        metrics: &[String],
        plugins: &Plugins,
    ) -> Result<Self, SweepError> {
        for (i, v) in vary.iter().enumerate() {
            if vary[..i].iter().any(|w| w.key == v.key) {
                return Err(vary_error(&v.key, format!("{} is varied twice", v.key)));
            }
        }
        let mut sweep = Sweep {
            scenes: SceneSet::read(scenes, set, plugins)?,
            vary,
            metrics: vec![],
        };
        // A key the scene does not have, or a range its validation rejects, shows at a corner.
        for s in 0..sweep.scenes.len() {
            for corner in 0..(1u64 << sweep.vary.len().min(16)) {
                let values: Vec<f64> = sweep
                    .vary
                    .iter()
                    .enumerate()
                    .map(|(k, v)| {
                        if corner >> k & 1 == 1 {
                            v.values[v.values.len() - 1]
                        } else {
                            v.values[0]
                        }
                    })
                    .collect();
                if let Err(e) = sweep.load(s, &values) {
                    let culprit = sweep
                        .vary
                        .iter()
                        .find(|v| e.key.as_deref() == Some(v.key.as_str()))
                        .or(sweep.vary.first());
                    return Err(match culprit {
                        Some(v) => {
                            vary_error(&v.key, format!("the scene rejects this grid point: {e}"))
                        }
                        None => e.into(),
                    });
                }
            }
        }
        let first = sweep.load(
            0,
            &sweep.vary.iter().map(|v| v.values[0]).collect::<Vec<_>>(),
        )?;
        sweep.metrics = if metrics.is_empty() {
            reported_by(&first.scene)
        } else {
            let mut chosen = vec![];
            for m in metrics.iter().flat_map(|m| m.split(',')).map(str::trim) {
                let Some(&(name, _)) = METRICS.iter().find(|(n, _)| *n == m) else {
                    return Err(SweepError::Metric {
                        name: m.into(),
                        message: format!(
                            "no such metric; the metrics are: {}",
                            METRICS
                                .iter()
                                .map(|(n, _)| *n)
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    });
                };
                for s in 0..sweep.scenes.len() {
                    let loaded = sweep.load(
                        s,
                        &sweep.vary.iter().map(|v| v.values[0]).collect::<Vec<_>>(),
                    )?;
                    if !reported_by(&loaded.scene).contains(&name) {
                        return Err(SweepError::Metric {
                            name: m.into(),
                            message: format!(
                                "{} does not report it ({})",
                                loaded.path.display(),
                                metrics::describe(name).unwrap_or_default()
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
        self.scenes.len() as u64
            * self
                .vary
                .iter()
                .map(|v| v.values.len() as u64)
                .product::<u64>()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The scene and the varied values of run `i`.
    fn point(&self, i: u64) -> (usize, Vec<f64>) {
        let mut rest = i;
        let mut values = vec![0.0; self.vary.len()];
        for (k, v) in self.vary.iter().enumerate().rev() {
            let n = v.values.len() as u64;
            values[k] = v.values[(rest % n) as usize];
            rest /= n;
        }
        (rest as usize, values)
    }

    fn load(&self, scene: usize, values: &[f64]) -> Result<LoadedScene, SceneError> {
        self.scenes.load(scene, &self.keys(), values)
    }

    fn keys(&self) -> Vec<&str> {
        self.vary.iter().map(|v| v.key.as_str()).collect()
    }

    /// The table's columns: `run`, `scene` (with several scenes), the keys, the metrics,
    /// `status`.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["run".to_string()];
        if self.scenes.len() > 1 {
            h.push("scene".into());
        }
        h.extend(self.vary.iter().map(|v| v.key.clone()));
        h.extend(self.metrics.iter().map(|m| m.to_string()));
        h.push("status".into());
        h
    }

    /// Runs run `i`: its varied values, metrics (NaN where the run could not give one) and
    /// status (`ok`, `diverged: …`, `invalid: …`, `failed: …`).
    pub fn run(&self, i: u64) -> RunRow {
        let (scene, values) = self.point(i);
        let (metrics, status) = self.scenes.run(scene, &self.keys(), &values);
        let metrics = self
            .metrics
            .iter()
            .map(|m| metrics.as_ref().and_then(|s| s.get(m)).unwrap_or(f64::NAN))
            .collect();
        RunRow {
            run: i,
            scene,
            values,
            metrics,
            status,
        }
    }
}

/// One row of the table.
#[derive(Clone, Debug)]
pub struct RunRow {
    pub run: u64,
    scene: usize,
    pub values: Vec<f64>,
    pub metrics: Vec<f64>,
    pub status: String,
}

/// The CSV table and, optionally, the same rows as Parquet, written chunk by chunk.
pub struct TableWriter {
    path: PathBuf,
    csv: csv::Writer<File>,
    parquet: Option<(PathBuf, ArrowWriter<File>, Arc<Schema>)>,
    header: Vec<String>,
}

fn table_error(path: &Path, e: impl std::fmt::Display) -> SweepError {
    SweepError::Table {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

impl TableWriter {
    /// Creates `path` (and `path` with extension `.parquet` when `parquet`).
    pub fn create(path: &Path, header: &[String], parquet: bool) -> Result<Self, SweepError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| table_error(dir, e))?;
        }
        let file = File::create(path).map_err(|e| table_error(path, e))?;
        let mut csv = csv::Writer::from_writer(file);
        csv.write_record(header).map_err(|e| table_error(path, e))?;
        csv.flush().map_err(|e| table_error(path, e))?;
        let parquet = if parquet {
            let p = path.with_extension("parquet");
            let fields: Vec<Field> = header
                .iter()
                .map(|h| match h.as_str() {
                    "run" => Field::new(h, DataType::UInt64, false),
                    "scene" | "status" => Field::new(h, DataType::Utf8, false),
                    _ => Field::new(h, DataType::Float64, false),
                })
                .collect();
            let schema = Arc::new(Schema::new(fields));
            let props = WriterProperties::builder()
                .set_compression(Compression::SNAPPY)
                // Row groups of a bounded size: the writer buffers one in memory.
                .set_max_row_group_row_count(Some(8192))
                .build();
            let file = File::create(&p).map_err(|e| table_error(&p, e))?;
            let w = ArrowWriter::try_new(file, schema.clone(), Some(props))
                .map_err(|e| table_error(&p, e))?;
            Some((p, w, schema))
        } else {
            None
        };
        Ok(TableWriter {
            path: path.to_path_buf(),
            csv,
            parquet,
            header: header.to_vec(),
        })
    }

    /// Appends records (every cell as text, in header order) and flushes the CSV.
    pub fn write(&mut self, records: &[Vec<String>]) -> Result<(), SweepError> {
        for r in records {
            self.csv
                .write_record(r)
                .map_err(|e| table_error(&self.path, e))?;
        }
        self.csv.flush().map_err(|e| table_error(&self.path, e))?;
        if let Some((p, w, schema)) = &mut self.parquet {
            if records.is_empty() {
                return Ok(());
            }
            let columns: Vec<ArrayRef> = self
                .header
                .iter()
                .enumerate()
                .map(|(c, h)| -> ArrayRef {
                    let col = records.iter().map(|r| r[c].as_str());
                    match h.as_str() {
                        "run" => Arc::new(UInt64Array::from_iter_values(
                            col.map(|s| s.parse::<u64>().unwrap_or(u64::MAX)),
                        )),
                        "scene" | "status" => Arc::new(StringArray::from_iter_values(col)),
                        _ => Arc::new(Float64Array::from_iter_values(
                            col.map(|s| s.parse::<f64>().unwrap_or(f64::NAN)),
                        )),
                    }
                })
                .collect();
            let batch =
                RecordBatch::try_new(schema.clone(), columns).map_err(|e| table_error(p, e))?;
            w.write(&batch).map_err(|e| table_error(p, e))?;
        }
        Ok(())
    }

    /// Closes both files; the Parquet file gets its footer (it is unreadable without one).
    pub fn finish(self) -> Result<Vec<PathBuf>, SweepError> {
        let mut written = vec![self.path.clone()];
        if let Some((p, w, _)) = self.parquet {
            w.close().map_err(|e| table_error(&p, e))?;
            written.push(p);
        }
        Ok(written)
    }
}

impl RunRow {
    fn record(&self, sweep: &Sweep) -> Vec<String> {
        let mut r = vec![self.run.to_string()];
        if sweep.scenes.len() > 1 {
            r.push(sweep.scenes.name(self.scene).to_string());
        }
        r.extend(self.values.iter().map(|v| cell(*v)));
        r.extend(self.metrics.iter().map(|v| cell(*v)));
        r.push(self.status.clone());
        r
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
    range: std::ops::Range<u64>,
    jobs: usize,
    table: &Path,
    parquet: bool,
    progress: bool,
) -> Result<SweepReport, SweepError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| table_error(table, e))?;
    let mut out = TableWriter::create(table, &sweep.header(), parquet)?;
    let total = range.end - range.start;
    let bar = (progress && total > 1).then(|| {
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
    let (mut runs, mut not_ok, mut interrupted) = (0u64, 0u64, false);
    let mut at = range.start;
    while at < range.end {
        if INTERRUPTED.load(Ordering::Relaxed) {
            interrupted = true;
            break;
        }
        let end = (at + CHUNK).min(range.end);
        let rows: Vec<RunRow> = pool.install(|| {
            (at..end)
                .into_par_iter()
                .map(|i| {
                    let r = sweep.run(i);
                    if let Some(b) = &bar {
                        b.inc(1);
                    }
                    r
                })
                .collect()
        });
        runs += rows.len() as u64;
        not_ok += rows.iter().filter(|r| r.status != "ok").count() as u64;
        let records: Vec<Vec<String>> = rows.iter().map(|r| r.record(sweep)).collect();
        out.write(&records)?;
        at = end;
    }
    // Ctrl-C during the last chunk stopped its runs too.
    interrupted |= INTERRUPTED.load(Ordering::Relaxed);
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Ok(SweepReport {
        runs,
        not_ok,
        files: out.finish()?,
        wall_seconds: start.elapsed().as_secs_f64(),
        interrupted,
    })
}

/// Joins the tables of a sharded sweep into `out`: same columns, and together the runs
/// 0, 1, 2, … each exactly once (the shards may come in any order). Streams the rows.
pub fn merge(shards: &[PathBuf], out: &Path, parquet: bool) -> Result<Vec<PathBuf>, SweepError> {
    let mut readers = vec![];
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
        let mut records = r.into_records().peekable();
        let first_run = match records.peek() {
            Some(Ok(rec)) => rec.get(0).and_then(|s| s.parse::<u64>().ok()),
            _ => None,
        };
        readers.push((first_run.unwrap_or(u64::MAX), path.clone(), records));
    }
    let Some((_, header)) = header else {
        return Err(table_error(out, "no shard tables given"));
    };
    readers.sort_by_key(|(first, _, _)| *first);
    let mut w = TableWriter::create(out, &header, parquet)?;
    let mut next = 0u64;
    for (_, path, records) in readers {
        let mut batch = vec![];
        for rec in records {
            let rec = rec.map_err(|e| table_error(&path, e))?;
            let run: Option<u64> = rec.get(0).and_then(|s| s.parse().ok());
            if run != Some(next) {
                return Err(table_error(
                    &path,
                    match run {
                        Some(r) if r < next => format!("run {r} is in more than one shard"),
                        Some(r) => format!("runs {next}…{} are in no shard given", r - 1),
                        None => format!("a row without a run number after run {next}"),
                    },
                ));
            }
            next += 1;
            batch.push(rec.iter().map(str::to_string).collect());
            if batch.len() as u64 >= CHUNK {
                w.write(&batch)?;
                batch.clear();
            }
        }
        w.write(&batch)?;
    }
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_include_both_ends() {
        let v = Vary::parse("base.eta_d=0.05:20:5:log").unwrap();
        assert_eq!(v.values.len(), 5);
        assert_eq!((v.values[0], v.values[4]), (0.05, 20.0));
        // Geometric: each step multiplies by (20/0.05)^(1/4).
        let r = (20.0f64 / 0.05).powf(0.25);
        for w in v.values.windows(2) {
            assert!((w[1] / w[0] - r).abs() < 1e-12);
        }
        let v = Vary::parse("sampling.eta_s=10:1000:100").unwrap();
        assert_eq!(v.values[99], 1000.0);
        assert!((v.values[1] - 20.0).abs() < 1e-12);
        assert_eq!(Vary::parse("a.b=3:3:1").unwrap().values, vec![3.0]);
    }

    #[test]
    fn bad_ranges_name_the_key_and_the_rule() {
        for (spec, rule) in [
            (
                "base.eta_d=2:1:5",
                "start 2 is after stop 1 (start <= stop)",
            ),
            ("base.eta_d=1:2:0", "count 0 is below 1"),
            (
                "base.eta_d=0:2:5:log",
                "a log range needs 0 < start <= stop",
            ),
            (
                "base.eta_d=-1:2:5:log",
                "a log range needs 0 < start <= stop",
            ),
            ("base.eta_d=1:2:x", "count `x` is not a whole number >= 1"),
            ("base.eta_d=1:2:3:lin", "`lin` is not a spacing"),
            ("eta_d", "write key=start:stop:count"),
            ("base.eta_d=a:2:3", "start `a` is not a finite number"),
        ] {
            let e = Vary::parse(spec).unwrap_err().to_string();
            assert!(e.contains(rule), "{spec}: {e}");
            if !rule.starts_with("write") {
                assert!(e.contains("base.eta_d"), "{spec}: {e}");
            }
        }
    }

    #[test]
    fn shards_tile_the_grid() {
        for len in [0u64, 1, 2, 7, 100, 1001] {
            for n in 1..=5 {
                let mut next = 0;
                for i in 0..n {
                    let r = Shard { index: i, count: n }.range(len);
                    assert_eq!(r.start, next);
                    next = r.end;
                }
                assert_eq!(next, len);
            }
        }
        assert!(Shard::parse("3/3").is_err() && Shard::parse("1/0").is_err());
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
    }

    #[test]
    fn cells_print_one_way() {
        assert_eq!(cell(3.0), "3");
        assert_eq!(cell(0.1), "0.1");
        assert_eq!(cell(1e-7), "1e-7");
        assert_eq!(cell(f64::NAN), "NaN");
        assert_eq!(toml_number(1000.0), "1000");
        assert_eq!(toml_number(0.05), "0.05");
    }
}
