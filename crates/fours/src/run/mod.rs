//! Runs a scene on the exact engine: builds the plant, law and disturbance from the scene,
//! streams samples into the outputs and the summary metrics.

use crate::engines::{EngineContext, EnginePlugin};
use crate::keys::Keys;
use crate::metrics::{Collector, Metrics};
use crate::scene::{BaseKind, DisturbanceKind, LoadedScene, PlantKind, Scene};
use fours_model::analysis::identification::Sweep;
use fours_model::analysis::power::{MeanPowers, PowerAverages};
use fours_model::analysis::shock::{ShockCriteria, RESIDUAL_PERIOD};
use fours_model::decimate::MinMaxDecimator;
use fours_model::{
    simulate, BaseMotion, Disturbance, EnergyBooks, Engine, ExactEngine, Harmonic, ModelError,
    Plant, Psss, PsssEngine, PsssLaw, PsssSample, PsssState, Sample, Sampler, State, Step,
    SwitchState, SwitchingLaw,
};
use fours_record::{
    Body, Event, Frame, Layout, Level, Pose, RecordError, RecorderPlugin, Recorders, RunInfo,
    Signal, Spring, Target, View,
};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// The model objects a scene describes.
pub struct Model {
    pub plant: Plant,
    pub sampler: Sampler,
    pub disturbance: Disturbance,
    pub initial: State,
    pub law: Box<dyn SwitchingLaw>,
    /// Whole sampling periods to run.
    pub samples: u64,
    /// Base excitation, if any.
    pub base: Option<BaseMotion>,
    /// Shock duration τ [s] and n of Eq. 6.10 for a versine base.
    pub shock: Option<(f64, f64, u32)>,
}

impl Model {
    pub fn from_scene(loaded: &LoadedScene) -> Result<Self, ModelError> {
        let scene = &loaded.scene;
        let p = &scene.plant;
        let plant = Plant {
            m1: scene.m1(),
            m2: scene.m2(),
            k1: scene.k1(),
            k2: p.k2.unwrap_or(scene.k1()),
            d1: 0.0,
            d2: 0.0,
            coulomb1: p.coulombs()[0],
            coulomb2: p.coulombs()[1],
        }
        .with_damping_ratios(p.damping_ratios()[0], p.damping_ratios()[1]);
        plant.validate()?;
        let omega0 = plant.omega0();
        let sampler = Sampler::from_eta_s(scene.sampling.eta_s, omega0)?;
        let harmonics = scene
            .harmonics()
            .iter()
            .map(|h| Harmonic {
                amplitude: h.amplitude,
                omega: h.omega.unwrap_or_else(|| h.eta_d.unwrap_or(0.0) * omega0),
                phase: h.phase,
            })
            .collect();
        let d = &scene.disturbance;
        let step = (d.kind == DisturbanceKind::Step).then(|| Step {
            amplitude: d.amplitude.unwrap_or(0.0),
            t_on: d.t_on.unwrap_or(0.0),
        });
        let disturbance = Disturbance { step, harmonics };
        let law = loaded.switching_law();
        let initial = State {
            x1: scene.initial.x1,
            v1: scene.initial.v1,
            x2: scene.x2_initial(),
        };
        let (base, shock) = base_of(scene, omega0);
        Ok(Model {
            plant,
            sampler,
            disturbance,
            initial,
            law,
            samples: sampler.periods_in(scene.t_end()),
            base,
            shock,
        })
    }
}

/// The base motion of the scene's `[base]` and, for a versine, (x̂0, τ, n of Eq. 6.10).
fn base_of(scene: &Scene, omega0: f64) -> (Option<BaseMotion>, Option<(f64, f64, u32)>) {
    let Some(b) = &scene.base else {
        return (None, None);
    };
    match b.kind {
        BaseKind::Harmonic => {
            let omega = b.omega.unwrap_or_else(|| b.eta_d.unwrap_or(0.0) * omega0);
            (Some(BaseMotion::harmonic(b.amplitude, omega)), None)
        }
        BaseKind::Versine => {
            let t0 = std::f64::consts::TAU / omega0;
            let tau = b.tau.unwrap_or_else(|| t0 / b.eta_d.unwrap_or(1.0)); // Eq. 6.7
            let n = b.residual_period.unwrap_or(RESIDUAL_PERIOD);
            (
                Some(BaseMotion::versine(b.amplitude, tau)),
                Some((b.amplitude, tau, n)),
            )
        }
    }
}

/// The model objects a `plant.kind = "psss"` scene describes.
pub struct PsssModel {
    pub psss: Psss,
    pub law: PsssLaw,
    pub sampler: Sampler,
    /// (x1, ẋ1, y) at t = 0, y from `initial.x2`.
    pub initial: PsssState,
    /// Whole sampling periods to run.
    pub samples: u64,
    /// The base motion (at rest without a `[base]`).
    pub base: BaseMotion,
    /// Shock amplitude x̂0, duration τ [s] and n of Eq. 6.10 for a versine base.
    pub shock: Option<(f64, f64, u32)>,
}

impl PsssModel {
    pub fn from_scene(scene: &Scene) -> Result<Self, ModelError> {
        let p = &scene.plant;
        let psss = Psss {
            m1: scene.m1(),
            k: scene.k1(),
            kappa: p.kappa.unwrap_or(f64::NAN),
            delta_d: p.delta_d.unwrap_or(f64::NAN),
        };
        psss.validate()?;
        let sampler = Sampler::from_eta_s(scene.sampling.eta_s, psss.omega0())?;
        let (base, shock) = base_of(scene, psss.omega0());
        let law = match scene.law.kind.as_str() {
            "psss_closed" => PsssLaw::ClosedLoop,
            _ => PsssLaw::OpenLoop {
                t_close: scene
                    .psss_t_close()
                    .or(shock.map(|(_, tau, _)| tau))
                    .unwrap_or(f64::NAN),
            },
        };
        Ok(PsssModel {
            psss,
            law,
            sampler,
            initial: PsssState {
                x1: scene.initial.x1,
                v1: scene.initial.v1,
                y: scene.initial.x2,
            },
            samples: sampler.periods_in(scene.t_end()),
            base: base.unwrap_or(BaseMotion {
                offset: 0.0,
                harmonics: vec![],
                t_off: f64::INFINITY,
            }),
            shock,
        })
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
    /// Show a progress bar (only drawn on a terminal).
    pub progress: bool,
    /// Stream the Rerun recording live to this viewer (gRPC proxy URL) as well.
    pub viewer: Option<String>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            csv: None,
            record_dir: None,
            recorders: fours_record::builtin(),
            progress: false,
            viewer: None,
        }
    }
}

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{0}")]
    Model(#[from] ModelError),
    #[error("{path}: {message}")]
    Output { path: PathBuf, message: String },
    #[error("the rig: {0}")]
    Rig(String),
    /// A plugin rejected its keys.
    #[error("{key}: {message}")]
    Plugin { key: String, message: String },
}

impl From<RecordError> for RunError {
    fn from(e: RecordError) -> Self {
        match e {
            RecordError::Open { path, message } | RecordError::Write { path, message } => {
                RunError::Output { path, message }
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
    /// The named figures of [`crate::metrics::METRICS`] this engine reports.
    pub metrics: Metrics,
    pub rows_written: u64,
    pub recordings: Vec<PathBuf>,
    pub wall_seconds: f64,
    pub interrupted: bool,
    /// Set when the state diverged: the rest of the summary is up to that point.
    pub diverged: Option<ModelError>,
    /// Engine-specific lines for the summary.
    pub notes: Vec<String>,
}

/// Set by Ctrl-C; the run stops at the next check and finishes its outputs.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

pub(crate) const CSV_HEADER: [&str; 8] = ["t", "x1", "v1", "x2", "u1", "u2", "s1", "s2"];

/// Switch events logged one by one; past this a run logs that it stopped logging them.
const MAX_SWITCH_EVENTS: u64 = 10_000;

/// One kept sample: the state and the law's decision at it.
#[derive(Clone, Copy)]
struct Row {
    s: Sample,
    state: SwitchState,
    decision: f64,
}

/// The recorded signals of a lumped-model run, in the order of [`values`].
fn layout(rotational: bool) -> Layout {
    let (len, vel, force, power) = if rotational {
        ("rad", "rad/s", "N·m", "W")
    } else {
        ("m", "m/s", "N", "W")
    };
    let sig = |group, name, unit| Signal { group, name, unit };
    Layout {
        signals: vec![
            sig("displacement", "x1", len),
            sig("displacement", "x2", len),
            sig("displacement", "u1", len),
            sig("displacement", "u2", len),
            sig("velocity", "v1", vel),
            sig("switch", "s1", "-"),
            sig("switch", "s2", "-"),
            sig("switch", "decision", "-"),
            sig("force", "disturbance", force),
            sig("force", "process", force),
            sig("force", "spring", force),
            sig("force", "resultant", force),
            sig("energy", "kinetic", "J"),
            sig("energy", "spring1", "J"),
            sig("energy", "spring2", "J"),
            sig("energy", "work_disturbance", "J"),
            sig("energy", "dissipated", "J"),
            sig("power", "P_k", power),
            sig("power", "P_F", power),
            sig("power", "P_res", power),
            sig("power_mean", "P_k", power),
            sig("power_mean", "P_F", power),
            sig("power_mean", "P_res", power),
            sig("displacement", "x0", len),
        ],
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
        phase_plane: Some((0, 4)),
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

fn values(r: &Row, k_active: f64, mean: Option<MeanPowers>) -> [f64; 24] {
    let s = &r.s;
    let [s1, s2] = r.state.bits();
    let process = k_active * (s.state.x1 - s.x0) - s.spring_force; // F_p = k (x1 − x0) − F_k (Eq. 2.17, 6.1)
    let nan = f64::NAN;
    let m = mean.unwrap_or(MeanPowers {
        springs: nan,
        disturbance: nan,
        resultant: nan,
    });
    let b = &s.books;
    [
        s.state.x1,
        s.state.x2,
        s.u1,
        s.u2,
        s.state.v1,
        s1 as f64,
        s2 as f64,
        r.decision,
        s.force,
        process,
        s.spring_force,
        s.force - s.spring_force,
        s.kinetic,
        s.spring1,
        s.spring2,
        b.work_disturbance,
        b.viscous + b.coulomb + b.clutch,
        s.power_springs(),
        s.power_disturbance(),
        s.power_resultant(),
        m.springs,
        m.disturbance,
        m.resultant,
        s.x0,
    ]
}

/// Everything a run writes: the CSV, the recordings, and their first error.
pub(crate) struct Outputs {
    csv: Option<(PathBuf, csv::Writer<std::fs::File>)>,
    recorders: Option<Recorders>,
    pub(crate) rows: u64,
    switch_events: u64,
    pub(crate) error: Option<RunError>,
}

impl Outputs {
    /// Opens every output before the run starts, so an unwritable path fails first.
    pub(crate) fn open(
        loaded: &LoadedScene,
        opts: &RunOptions,
        layout: &Layout,
    ) -> Result<Self, RunError> {
        let csv = match &opts.csv {
            None => None,
            Some(path) => {
                let out = |e: &dyn std::fmt::Display| RunError::Output {
                    path: path.clone(),
                    message: e.to_string(),
                };
                if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(dir).map_err(|e| out(&e))?;
                }
                let file = std::fs::File::create(path).map_err(|e| out(&e))?;
                let mut w = csv::Writer::from_writer(file);
                w.write_record(CSV_HEADER).map_err(|e| out(&e))?;
                Some((path.clone(), w))
            }
        };
        let recorders = match &opts.record_dir {
            None => None,
            Some(dir) => {
                let info = RunInfo {
                    scene_name: loaded.name(),
                    description: loaded.scene.description.clone(),
                    scene_toml: loaded.text.clone(),
                    program: format!("fours {}", env!("CARGO_PKG_VERSION")),
                    git_revision: crate::GIT_REVISION.to_string(),
                };
                let target = Target {
                    dir,
                    info: &info,
                    layout,
                    viewer: opts.viewer.as_deref(),
                };
                Some(Recorders::create(&opts.recorders, &target)?)
            }
        };
        let mut out = Outputs {
            csv,
            recorders,
            rows: 0,
            switch_events: 0,
            error: None,
        };
        for w in &loaded.warnings {
            out.event(0, 0.0, Level::Warning, w.clone());
        }
        Ok(out)
    }

    /// Whether anything is written at all (else rows need not be computed).
    pub(crate) fn writes(&self) -> bool {
        self.csv.is_some() || self.recorders.is_some()
    }

    /// Whether the recorders want the layout's values.
    pub(crate) fn records(&self) -> bool {
        self.recorders.is_some()
    }

    /// One kept row: the CSV's columns `t,x1,v1,x2,u1,u2` and switch bits, and the layout's
    /// values and body poses for the recorders.
    pub(crate) fn row(
        &mut self,
        n: u64,
        csv: [f64; 6],
        bits: [u8; 2],
        values: &[f64],
        bodies: &[Pose],
    ) {
        if self.error.is_some() {
            return;
        }
        self.rows += 1;
        if let Some((path, w)) = &mut self.csv {
            let rec = csv.map(|v| v.to_string());
            let [s1, s2] = bits.map(|b| b.to_string());
            if let Err(e) = w.write_record(
                rec.iter()
                    .map(String::as_str)
                    .chain([s1.as_str(), s2.as_str()]),
            ) {
                self.error = Some(RunError::Output {
                    path: path.clone(),
                    message: e.to_string(),
                });
            }
        }
        if let Some(rec) = &mut self.recorders {
            if let Err(e) = rec.frame(&Frame {
                n,
                t: csv[0],
                values,
                bodies,
            }) {
                self.error = Some(e.into());
            }
        }
    }

    pub(crate) fn event(&mut self, n: u64, t: f64, level: Level, text: String) {
        if let (Some(rec), None) = (&mut self.recorders, &self.error) {
            if let Err(e) = rec.event(&Event { n, t, level, text }) {
                self.error = Some(e.into());
            }
        }
    }

    pub(crate) fn switch(&mut self, n: u64, t: f64, state: SwitchState) {
        let [s1, s2] = state.bits();
        self.switch_to(n, t, || format!("switch to S = [{s1}, {s2}]"));
    }

    /// Logs a switch event described by `text`, up to [`MAX_SWITCH_EVENTS`] of them.
    fn switch_to(&mut self, n: u64, t: f64, text: impl FnOnce() -> String) {
        self.switch_events += 1;
        if self.switch_events <= MAX_SWITCH_EVENTS {
            self.event(n, t, Level::Info, text());
        } else if self.switch_events == MAX_SWITCH_EVENTS + 1 {
            self.event(
                n,
                t,
                Level::Warning,
                format!(
                    "more than {MAX_SWITCH_EVENTS} switches: the rest are not logged one by one"
                ),
            );
        }
    }

    pub(crate) fn finish(self) -> Result<Vec<PathBuf>, RunError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        if let Some((path, mut w)) = self.csv {
            w.flush().map_err(|e| RunError::Output {
                path,
                message: e.to_string(),
            })?;
        }
        match self.recorders {
            Some(r) => Ok(r.finish()?),
            None => Ok(vec![]),
        }
    }
}

/// Runs a scene with only its CSV written, to `csv`, and reads it back: the summary and each
/// row's columns t, x1, v1, x2, u1, u2, s1, s2 as numbers (for plugins' tests and scripts).
pub fn run_csv(loaded: &LoadedScene, csv: &Path) -> Result<(Summary, Vec<[f64; 8]>), RunError> {
    let opts = RunOptions {
        csv: Some(csv.to_path_buf()),
        ..Default::default()
    };
    let summary = run(loaded, &opts)?;
    let bad = |message: String| RunError::Output {
        path: csv.to_path_buf(),
        message,
    };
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

/// Runs the scene on the engine its plant asks for; the outputs are complete and flushed
/// whether it ends, diverges or is interrupted.
pub fn run(loaded: &LoadedScene, opts: &RunOptions) -> Result<Summary, RunError> {
    match loaded.scene.plant.kind {
        PlantKind::Ideal => run_exact(loaded, opts),
        PlantKind::Rig => crate::rig::run(loaded, opts),
        PlantKind::Psss => run_psss(loaded, opts),
    }
}

/// The progress bar of a long run (drawn only on a terminal).
pub(crate) fn progress(opts: &RunOptions, total: u64) -> Option<indicatif::ProgressBar> {
    (opts.progress && total > 2_000_000).then(|| {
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

/// Every 65 536 samples: moves the progress bar and sees whether Ctrl-C was pressed.
pub(crate) fn interrupt_check(
    n: u64,
    bar: &Option<indicatif::ProgressBar>,
    interrupted: &mut bool,
) -> bool {
    if n & 0xFFFF == 0 {
        if let Some(b) = bar {
            b.set_position(n);
        }
        *interrupted |= INTERRUPTED.load(Ordering::Relaxed);
    }
    *interrupted
}

/// Ends a run's outputs at sample `n`, time `t` [s]: its error and an interruption become
/// events, then every file is closed. Returns the rows written and the recordings.
pub(crate) fn close(
    mut out: Outputs,
    bar: Option<indicatif::ProgressBar>,
    n: u64,
    t: f64,
    error: Option<String>,
    interrupted: bool,
    notes: &[String],
) -> Result<(u64, Vec<PathBuf>), RunError> {
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if let Some(e) = error {
        out.event(n, t, Level::Error, e);
    }
    if interrupted {
        out.event(n, t, Level::Warning, "interrupted".into());
    }
    // The summary's analyses (books, shock criteria, identification) end the recording's log.
    for note in notes {
        out.event(n, t, Level::Info, note.clone());
    }
    let rows = out.rows;
    Ok((rows, out.finish()?))
}

/// The bucket size for the scene's `[record]` rate and row cap.
pub(crate) fn bucket(loaded: &LoadedScene, ts: f64, total: u64) -> u64 {
    let record = &loaded.scene.record;
    let every = MinMaxDecimator::<()>::every_for_rate(record.rate, ts);
    if record.max_rows > 0 {
        every.max((2 * (total + 1)).div_ceil(record.max_rows))
    } else {
        every
    }
}

/// Runs a lumped scene on the exact engine, or on the plugin engine its `[engine]` names.
fn run_exact(loaded: &LoadedScene, opts: &RunOptions) -> Result<Summary, RunError> {
    let model = Model::from_scene(loaded)?;
    let ts = model.sampler.ts;
    match &loaded.engine {
        None => {
            let engine = ExactEngine::with_base(
                model.plant.clone(),
                model.disturbance.clone(),
                model.base.clone(),
                ts,
                model.initial,
                true,
            )?;
            run_lumped(engine, model, loaded, opts)
        }
        Some((plugin, keys)) => {
            let engine = plugin_engine(plugin.as_ref(), keys, &model)
                .map_err(|(key, message)| RunError::Plugin { key, message })?;
            run_lumped(engine, model, loaded, opts)
        }
    }
}

/// The plugin engine of a lumped scene's `[engine]`; an error as (key, message), the key
/// `plant.NAME` or `engine.NAME`. Loading a scene builds it once to check it.
pub(crate) fn plugin_engine(
    plugin: &dyn EnginePlugin,
    keys: &Keys,
    model: &Model,
) -> Result<Box<dyn Engine>, (String, String)> {
    let ctx = EngineContext {
        plant: &model.plant,
        disturbance: &model.disturbance,
        base: model.base.as_ref(),
        ts: model.sampler.ts,
        initial: model.initial,
    };
    plugin.build(keys, &ctx).map_err(|e| {
        let key = if e.key.starts_with("plant.") {
            e.key
        } else {
            format!("engine.{}", e.key)
        };
        (key, e.message)
    })
}

/// The run of a lumped scene on `engine`: compiled once per engine type, so the exact
/// engine's loop stays inlined.
fn run_lumped(
    mut engine: impl Engine,
    mut model: Model,
    loaded: &LoadedScene,
    opts: &RunOptions,
) -> Result<Summary, RunError> {
    let mut out = Outputs::open(loaded, opts, &layout(loaded.scene.plant.rotational))?;
    let ts = model.sampler.ts;
    let total = model.samples;
    let bar = progress(opts, total);
    let mut decimator = MinMaxDecimator::new(bucket(loaded, ts, total));
    let writes = out.writes();
    let mut powers = PowerAverages::new(std::f64::consts::TAU / model.plant.omega0());
    let plant = model.plant.clone();
    let mut keep = |out: &mut Outputs, r: &Row| {
        let s = &r.s;
        let csv = [s.t, s.state.x1, s.state.v1, s.state.x2, s.u1, s.u2];
        let mean = powers.push(s);
        let v = if out.records() {
            values(r, plant.subsystem(r.state).stiffness, mean)
        } else {
            [0.0; 24]
        };
        let bodies = [s.state.x2, s.state.x1, s.x0].map(|x| Pose {
            translation: [x, 0.0, 0.0],
            angle: 0.0,
        });
        out.row(s.n, csv, r.state.bits(), &v, &bodies);
    };
    let shock = model.shock.map(|(x_hat0, tau, n)| {
        ShockCriteria::new(x_hat0, tau, std::f64::consts::TAU / model.plant.omega0(), n)
    });
    let mut collector = Collector::new(model.sampler.instant(total), shock).identifying(
        identification(loaded, ts, 0.0),
        loaded.scene.plant.rotational,
    );
    let mut interrupted = false;
    let mut previous: Option<SwitchState> = None;
    let start = Instant::now();
    let result = simulate(&mut engine, model.law.as_mut(), total, |s, d| {
        collector.push(s.t, s.state.x1, d.state);
        collector.identify(s.state.x1, s.state.v1, s.force);
        if writes {
            if previous != Some(d.state) {
                if previous.is_some() {
                    out.switch(s.n, s.t, d.state);
                }
                previous = Some(d.state);
            }
            decimator.push(
                s.state.x1,
                &Row {
                    s: *s,
                    state: d.state,
                    decision: d.variable,
                },
                |r| keep(&mut out, r),
            );
        }
        !interrupt_check(s.n, &bar, &mut interrupted) && out.error.is_none()
    });
    decimator.flush(|r| keep(&mut out, r));
    let end = RunEnd {
        last: engine.sample(),
        ts,
        omega0: model.plant.omega0(),
        interrupted,
        start,
    };
    end.summarise(out, bar, opts, &collector, result)
}

/// The scene's `[analysis] identification`, sampled every `ts` [s]; below `at_rest` [m/s | rad/s]
/// the engine is at rest.
pub(crate) fn identification(loaded: &LoadedScene, ts: f64, at_rest: f64) -> Option<Sweep> {
    loaded
        .scene
        .analysis
        .identification
        .then(|| Sweep::new(ts, at_rest))
}

/// Where an engine's run ended, for [`RunEnd::summarise`].
struct RunEnd {
    last: Sample,
    ts: f64,
    omega0: f64,
    interrupted: bool,
    start: Instant,
}

impl RunEnd {
    /// Closes the run's outputs (its error and an interruption become events) and sums it up.
    fn summarise<S: Copy + PartialEq>(
        self,
        out: Outputs,
        bar: Option<indicatif::ProgressBar>,
        opts: &RunOptions,
        collector: &Collector<S>,
        result: Result<(), ModelError>,
    ) -> Result<Summary, RunError> {
        let last = self.last;
        let error = result.as_ref().err().map(|e| e.to_string());
        let notes = collector.notes(last.t);
        let (rows, recordings) = close(out, bar, last.n, last.t, error, self.interrupted, &notes)?;
        Ok(Summary {
            samples_run: last.n,
            ts: self.ts,
            omega0: self.omega0,
            metrics: collector.finish(&last),
            last,
            rows_written: if opts.csv.is_some() { rows } else { 0 },
            recordings,
            wall_seconds: self.start.elapsed().as_secs_f64(),
            interrupted: self.interrupted,
            diverged: result.err(),
            notes,
        })
    }
}

/// The recorded signals of a PSSS run, in the order of [`psss_values`]. The names the 4S
/// plots read carry the PSSS's counterparts: u1 = x1 − x0 (spring k − Δk), u2 = y (spring
/// Δk), s1 = s (1: closed, k_eff = k).
fn psss_layout() -> Layout {
    let sig = |group, name, unit| Signal { group, name, unit };
    Layout {
        signals: vec![
            sig("displacement", "x1", "m"),
            sig("displacement", "u1", "m"),
            sig("displacement", "u2", "m"),
            sig("displacement", "x0", "m"),
            sig("velocity", "v1", "m/s"),
            sig("switch", "s1", "-"),
            sig("stiffness", "k_eff", "N/m"),
            sig("force", "spring", "N"),
            sig("energy", "kinetic", "J"),
            sig("energy", "spring_fixed", "J"),
            sig("energy", "spring_switched", "J"),
            sig("energy", "work_base", "J"),
            sig("energy", "dissipated", "J"),
        ],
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
        phase_plane: Some((0, 4)),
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

fn psss_values(s: &PsssSample) -> [f64; 13] {
    [
        s.state.x1,
        s.relative_x1(),
        s.state.y,
        s.x0,
        s.state.v1,
        s.closed as u8 as f64,
        s.k_eff,
        s.spring_force,
        s.kinetic,
        s.spring_fixed,
        s.spring_switched,
        s.books.work_base,
        s.books.damper,
    ]
}

/// A PSSS sample in the 4S summary's terms: x2 = u2 = y, u1 = x1 − x0, spring1 and spring2
/// the springs k − Δk and Δk, the damper's heat as viscous loss.
fn psss_as_sample(s: &PsssSample) -> Sample {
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

/// Runs a PSSS scene: the same outputs as the 4S, the CSV with x2 = u2 = y, u1 = x1 − x0,
/// s1 = s and s2 = 0 (there is no second switch).
fn run_psss(loaded: &LoadedScene, opts: &RunOptions) -> Result<Summary, RunError> {
    let model = PsssModel::from_scene(&loaded.scene)?;
    let mut out = Outputs::open(loaded, opts, &psss_layout())?;
    let ts = model.sampler.ts;
    let omega0 = model.psss.omega0();
    let mut engine = PsssEngine::new(
        model.psss.clone(),
        model.base.clone(),
        model.law,
        ts,
        model.initial,
        true,
    )?;
    let total = model.samples;
    let bar = progress(opts, total);
    let mut decimator = MinMaxDecimator::new(bucket(loaded, ts, total));
    let writes = out.writes();
    let keep = |out: &mut Outputs, s: &PsssSample| {
        let csv = [
            s.t,
            s.state.x1,
            s.state.v1,
            s.state.y,
            s.relative_x1(),
            s.state.y,
        ];
        let v = psss_values(s);
        let bodies = [s.x0 + s.state.y, s.state.x1, s.x0].map(|x| Pose {
            translation: [x, 0.0, 0.0],
            angle: 0.0,
        });
        out.row(s.n, csv, [s.closed as u8, 0], &v, &bodies);
    };
    let shock = model
        .shock
        .map(|(x_hat0, tau, n)| ShockCriteria::new(x_hat0, tau, std::f64::consts::TAU / omega0, n));
    let mut collector = Collector::new(model.sampler.instant(total), shock);
    let mut interrupted = false;
    let mut previous: Option<bool> = None;
    let start = Instant::now();
    let result = engine.run(total, |s| {
        collector.push(s.t, s.state.x1, s.closed);
        if writes {
            if previous.is_some_and(|p| p != s.closed) {
                let k_eff = s.k_eff;
                let what = if s.closed { "closes" } else { "opens" };
                out.switch_to(s.n, s.t, || format!("switch s {what}: k_eff = {k_eff} N/m"));
            }
            previous = Some(s.closed);
            decimator.push(s.state.x1, s, |r| keep(&mut out, r));
        }
        !interrupt_check(s.n, &bar, &mut interrupted) && out.error.is_none()
    });
    decimator.flush(|r| keep(&mut out, r));
    let end = RunEnd {
        last: psss_as_sample(&engine.sample()),
        ts,
        omega0,
        interrupted,
        start,
    };
    end.summarise(out, bar, opts, &collector, result)
}

/// Writes the human summary of a run.
pub fn print_summary(
    out: &mut impl Write,
    loaded: &LoadedScene,
    s: &Summary,
) -> std::io::Result<()> {
    let p = &loaded.scene.plant;
    let (len, vel) = if p.rotational {
        ("rad", "rad/s")
    } else {
        ("m", "m/s")
    };
    let l = &s.last;
    writeln!(
        out,
        "scene      {} — {}",
        loaded.path.display(),
        loaded.scene.description
    )?;
    writeln!(
        out,
        "clock      ω0 = {:.6} rad/s, T_s = {:.6e} s, {} samples to t = {:.6} s in {:.3} s ({:.3e} samples/s)",
        s.omega0,
        s.ts,
        s.samples_run,
        l.t,
        s.wall_seconds,
        s.samples_run as f64 / s.wall_seconds.max(1e-9)
    )?;
    let metric = |name| s.metrics.get(name).unwrap_or(f64::NAN);
    writeln!(
        out,
        "switching  {} switches, at {:.2} % of the samples",
        metric("switches"),
        100.0 * metric("switch_fraction")
    )?;
    writeln!(
        out,
        "final      x1 = {:.6e} {len}, v1 = {:.6e} {vel}, u1 = {:.6e} {len}, u2 = {:.6e} {len}",
        l.state.x1, l.state.v1, l.u1, l.u2
    )?;
    writeln!(
        out,
        "late peak  max |x1| over the last tenth of the run = {:.6e} {len}",
        metric("x1_late_peak")
    )?;
    let b = &l.books;
    writeln!(
        out,
        "energy     springs {:.6e} J, kinetic {:.6e} J; work of the disturbance {:.6e} J; lost: viscous {:.3e}, Coulomb {:.3e}, clutch {:.3e} J",
        l.spring1 + l.spring2,
        l.kinetic,
        b.work_disturbance,
        b.viscous,
        b.coulomb,
        b.clutch
    )?;
    if s.rows_written > 0 {
        writeln!(out, "csv        {} rows", s.rows_written)?;
    }
    for n in &s.notes {
        writeln!(out, "{n}")?;
    }
    let metrics: Vec<String> = s
        .metrics
        .0
        .iter()
        .map(|(n, v)| format!("{n} = {v:.6e}"))
        .collect();
    writeln!(out, "metrics    {}", metrics.join(", "))?;
    for r in &s.recordings {
        writeln!(out, "recording  {}", r.display())?;
    }
    if s.interrupted {
        writeln!(
            out,
            "interrupted at t = {:.6} s; the outputs hold everything up to there",
            l.t
        )?;
    }
    Ok(())
}
