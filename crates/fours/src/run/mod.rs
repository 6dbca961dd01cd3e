//! Run: one driver for every plant. [`run`] takes a [`Setup`] and [`RunOptions`] and returns
//! the [`Summary`]; each plant is a small adapter (its samples into signal values, metrics
//! and events) over the shared [`driver`], which owns the outputs, the progress bar, the
//! decimator, the metrics collector and the interrupt check.

mod compare;
mod driver;
mod lumped;
mod metrics;
pub(crate) use metrics::identification_note;
mod outputs;
mod psss;
mod repair;
mod rig;
mod signals;
mod summary;

pub use compare::{Comparison, Fit};
pub use metrics::Metrics;
pub use outputs::{partial, OutputLock};
pub use repair::repair;
pub use signals::{comparable_unit, csv_units, CSV_COLUMNS};
pub use summary::print_summary;

use crate::registry::KeyError;
use crate::setup::{PlantSetup, Setup};
use fours_model::{ModelError, Sample};
use fours_record::{Cause, RecordError, RecorderPlugin};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

/// The caller's handle on running work: stops it at its next check (from a Ctrl-C handler or
/// another thread) and, when watched, tells how far it has come. Clones share it.
#[derive(Clone, Debug, Default)]
pub struct Interrupt(Arc<Control>);

#[derive(Debug, Default)]
struct Control {
    stop: AtomicBool,
    /// The work reports its progress here instead of drawing a bar.
    watched: bool,
    done: AtomicU64,
    total: AtomicU64,
}

impl Interrupt {
    /// A handle whose work draws no progress bar but reports its progress to
    /// [`Interrupt::progress`] (the Python package's tqdm bar).
    pub fn watched() -> Self {
        Interrupt(Arc::new(Control {
            watched: true,
            ..Control::default()
        }))
    }

    /// Asks every run holding this flag to stop and finish its outputs.
    pub fn trigger(&self) {
        self.0.stop.store(true, Ordering::Relaxed);
    }

    pub fn is_set(&self) -> bool {
        self.0.stop.load(Ordering::Relaxed)
    }

    pub fn is_watched(&self) -> bool {
        self.0.watched
    }

    /// `done` of `total`: a run's samples or a sweep's runs.
    pub(crate) fn report(&self, done: u64, total: u64) {
        if self.0.watched {
            self.0.total.store(total, Ordering::Relaxed);
            self.0.done.store(done, Ordering::Relaxed);
        }
    }

    /// One more of the total done.
    pub(crate) fn advance(&self) {
        if self.0.watched {
            self.0.done.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// How far the work has come: (done, total), (0, 0) before it reports.
    pub fn progress(&self) -> (u64, u64) {
        (
            self.0.done.load(Ordering::Relaxed),
            self.0.total.load(Ordering::Relaxed),
        )
    }
}

/// What the run's user asked for besides the summary.
#[derive(Clone)]
pub struct RunOptions {
    /// Write the CSV here.
    pub csv: Option<PathBuf>,
    /// Write a recording of each of `recorders` (`<scene>.rrd`, `<scene>.mcap`) into this
    /// folder.
    pub record_dir: Option<PathBuf>,
    /// The recordings to write into `record_dir` (default: the built-in `.rrd` and `.mcap`).
    pub recorders: Vec<Arc<dyn RecorderPlugin>>,
    /// Show a progress bar (only drawn on a terminal), or with a watched interrupt report the
    /// progress to it.
    pub progress: bool,
    /// Stream the Rerun recording live to this viewer (gRPC proxy URL) as well.
    pub viewer: Option<String>,
    /// Stops the run at its next check, keeping its outputs complete.
    pub interrupt: Interrupt,
    /// A study's variant the run is of: its recordings are `<scene>-<variant>.*`, their
    /// application the scene and their recording name the variant.
    pub variant: Option<String>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            csv: None,
            record_dir: None,
            recorders: fours_record::builtin(),
            progress: false,
            viewer: None,
            interrupt: Interrupt::default(),
            variant: None,
        }
    }
}

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{0}")]
    Model(#[from] ModelError),
    /// An output that cannot be written, with the error underneath.
    #[error("{}: {source}", path.display())]
    Output { path: PathBuf, source: Cause },
    /// An output that failed while the run wrote it (a full disk): the run stopped at `t` [s]
    /// and closed every output, the one that failed up to its last whole record.
    #[error("{}: {source}; the run stopped at t = {t:.3} s and closed its outputs", path.display())]
    Stopped {
        path: PathBuf,
        source: Cause,
        t: f64,
    },
    #[error("the rig: {0}")]
    Rig(#[from] fours_rig::RigError),
    /// A plugin rejected its keys.
    #[error("{}: {}", .0.key, .0.message)]
    Plugin(KeyError),
}

impl RunError {
    pub(crate) fn output(path: &Path, e: impl Into<Cause>) -> Self {
        RunError::Output {
            path: path.to_path_buf(),
            source: e.into(),
        }
    }
}

impl From<RecordError> for RunError {
    fn from(e: RecordError) -> Self {
        match e {
            RecordError::Open { path, source } | RecordError::Write { path, source } => {
                RunError::Output { path, source }
            }
        }
    }
}

/// The figures a run ends with.
#[derive(Clone, Debug)]
pub struct Summary {
    pub samples_run: u64,
    pub ts: f64,
    pub omega0: f64,
    pub last: Sample,
    /// The named figures of [`crate::registry::METRICS`] this engine reports.
    pub metrics: Metrics,
    pub rows_written: u64,
    pub recordings: Vec<PathBuf>,
    pub wall_seconds: f64,
    pub interrupted: bool,
    /// Set when the state diverged: the rest of the summary is up to that point.
    pub diverged: Option<ModelError>,
    /// Engine-specific lines for the summary.
    pub notes: Vec<String>,
    /// The run against the scene's `[measured]` log.
    pub comparison: Option<Comparison>,
}

/// What a run will cost, before it starts: the figures `fours run` prints for long work and
/// refuses beyond [`Estimate::too_much`] without `--force`.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// Sampling periods.
    pub samples: u64,
    /// Its duration at the engine's rate measured on the project's 2-core machines
    /// (BENCHMARKS.md): the exact engines 2·10⁷ samples/s, the rig 8·10⁴ physics steps/s [s].
    pub seconds: f64,
    /// Rows of the CSV (every sample, or two per bucket of `[record] rate`).
    pub rows: u64,
    /// The outputs asked for: about 110 B a CSV row and 1 kB a row of both recordings [B].
    pub bytes: f64,
    /// The least free space of the folders written into, with that folder, less the reserve
    /// a recording run holds back to close its recordings on a full disk [B].
    pub free: Option<(PathBuf, f64)>,
}

impl Estimate {
    /// Work that is worth saying: over 30 s or 1 GB.
    pub fn worth_saying(&self) -> bool {
        self.seconds > 30.0 || self.bytes > 1e9
    }
    /// Work refused without `--force`: over an hour or 10 GB; why, if so.
    pub fn too_much(&self) -> Option<String> {
        if let Some((dir, free)) = self.free.as_ref().filter(|(_, f)| self.bytes > *f) {
            return Some(format!(
                "the run would write about {} ({} rows) but {} has {} free: give --force to run it anyway (a full disk stops the run, keeping what it wrote), or free space, choose another --out, or lower record.rate",
                human_bytes(self.bytes),
                self.rows,
                dir.display(),
                human_bytes(*free)
            ));
        }
        (self.seconds > 3600.0 || self.bytes > 1e10).then(|| {
            format!(
                "the run would take about {} at the engine's usual rate and write about {} ({} samples, {} rows): give --force to run it, or shorten run.t_end, lower sampling.eta_s or record.rate",
                human_seconds(self.seconds),
                human_bytes(self.bytes),
                self.samples,
                self.rows
            )
        })
    }
}

pub fn human_seconds(s: f64) -> String {
    match s {
        s if s < 120.0 => format!("{s:.0} s"),
        s if s < 7200.0 => format!("{:.0} min", s / 60.0),
        s if s < 172_800.0 => format!("{:.1} h", s / 3600.0),
        s => format!("{:.0} days", s / 86_400.0),
    }
}

pub fn human_bytes(b: f64) -> String {
    match b {
        b if b < 1e6 => format!("{:.0} kB", b / 1e3),
        b if b < 1e9 => format!("{:.0} MB", b / 1e6),
        b => format!("{:.1} GB", b / 1e9),
    }
}

/// The estimate of `setup`'s run with `opts`' outputs.
pub fn estimate(setup: &Setup, opts: &RunOptions) -> Estimate {
    let samples = setup.samples;
    let seconds = match &setup.plant {
        PlantSetup::Rig(c) => samples as f64 * c.steps_per_sample as f64 / 8e4,
        _ => samples as f64 / 2e7,
    };
    let every = driver::bucket(setup, setup.sampler.ts, samples);
    let rows = if every == 1 {
        samples + 1
    } else {
        2 * (samples + 1).div_ceil(every)
    };
    let per_row = if opts.csv.is_some() { 110.0 } else { 0.0 }
        + if opts.record_dir.is_some() {
            1000.0
        } else {
            0.0
        };
    let folders = opts
        .csv
        .iter()
        .map(|c| c.parent().unwrap_or(Path::new("")).to_path_buf())
        .chain(opts.record_dir.clone());
    let reserve = if opts.record_dir.is_some() {
        outputs::RESERVE_BYTES as f64
    } else {
        0.0
    };
    let free = folders
        .filter_map(|d| free_bytes(&d).map(|f| (d, (f - reserve).max(0.0))))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    Estimate {
        samples,
        seconds,
        rows,
        bytes: rows as f64 * per_row,
        free,
    }
}

/// The space free to this user on the disk of `dir` (or of its nearest existing ancestor,
/// for a folder the run will create) [B].
fn free_bytes(dir: &Path) -> Option<f64> {
    #[cfg(unix)]
    {
        let abs = std::path::absolute(dir).ok()?;
        let existing = abs.ancestors().find(|a| a.is_dir())?;
        let c = std::ffi::CString::new(existing.as_os_str().as_encoded_bytes()).ok()?;
        // SAFETY: a NUL-terminated path and a zeroed out-struct the call fills.
        let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
        (unsafe { libc::statvfs(c.as_ptr(), &mut st) } == 0)
            .then(|| st.f_bavail as f64 * st.f_frsize as f64)
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        None
    }
}

/// Runs the scene on the engine its plant asks for; the outputs are complete and flushed
/// whether it ends, diverges or is interrupted.
pub fn run(setup: &Setup, opts: &RunOptions) -> Result<Summary, RunError> {
    match &setup.plant {
        PlantSetup::Lumped(m) => lumped::run(setup, m, opts),
        PlantSetup::Psss(m) => psss::run(setup, m, opts),
        PlantSetup::Rig(config) => rig::run(setup, config, opts),
    }
}

/// Runs a scene with only its CSV written, to `csv`, and reads it back: the summary and each
/// row's columns t, x1, v1, x2, u1, u2, s1, s2 as numbers (for plugins' tests and scripts).
pub fn run_csv(setup: &Setup, csv: &Path) -> Result<(Summary, Vec<[f64; 8]>), RunError> {
    let opts = RunOptions {
        csv: Some(csv.to_path_buf()),
        ..Default::default()
    };
    let summary = run(setup, &opts)?;
    let bad = |message: String| RunError::output(csv, message);
    let text = std::fs::read_to_string(csv).map_err(|e| bad(e.to_string()))?;
    let rows = text
        .lines()
        .skip(1)
        .map(|l| {
            let mut row = [0.0; 8];
            for (x, c) in row.iter_mut().zip(l.split(',')) {
                *x = c.parse().map_err(|e| bad(format!("{l}: {e}")))?;
            }
            Ok(row)
        })
        .collect::<Result<_, RunError>>()?;
    Ok((summary, rows))
}

/// The scene's `[analysis] identification`, sampled every T_s; below `at_rest`
/// [m/s | rad/s] the engine is at rest.
fn identification(
    setup: &Setup,
    at_rest: f64,
) -> Option<fours_model::analysis::identification::Sweep> {
    setup
        .input
        .scene
        .analysis
        .identification
        .then(|| fours_model::analysis::identification::Sweep::new(setup.sampler.ts, at_rest))
}

/// The scene's `[analysis] equivalent_stiffness`: x1 kept for its spectrum.
fn spectrum(setup: &Setup) -> Option<metrics::Spectrum> {
    setup
        .input
        .scene
        .analysis
        .equivalent_stiffness
        .then(|| metrics::Spectrum::new(setup.samples, setup.sampler.ts, setup.omega0))
}

/// The shock criteria of a versine base (Eq. 6.9, 6.10).
fn shock_criteria(setup: &Setup) -> Option<fours_model::analysis::shock::ShockCriteria> {
    setup.shock.map(|s| {
        fours_model::analysis::shock::ShockCriteria::new(
            s.x_hat0,
            s.tau,
            setup.t0(),
            s.residual_period,
        )
    })
}
