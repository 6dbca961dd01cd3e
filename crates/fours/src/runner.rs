//! Runs a scene on the exact engine: builds the plant, law and disturbance from the scene,
//! streams samples into the outputs and the summary metrics.

use crate::scene::{DisturbanceKind, FixedState, LawKind, LoadedScene, Scene};
use fours_model::analysis::metrics::{SwitchCounter, WindowExtremes};
use fours_model::decimate::MinMaxDecimator;
use fours_model::{
    simulate, Disturbance, DutyCycle, ExactEngine, Fixed, Harmonic, ModelError, Pid, Plant, Sample,
    Sampler, State, Step, SwitchState, SwitchingLaw, SwitchingSurface, VelocityZeroCrossing,
};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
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
}

impl Model {
    pub fn from_scene(scene: &Scene) -> Result<Self, ModelError> {
        let p = &scene.plant;
        let plant = Plant {
            m1: p.m1,
            m2: p.m2,
            k1: p.k1,
            k2: p.k2.unwrap_or(p.k1),
            d1: 0.0,
            d2: 0.0,
            coulomb1: p.coulomb1,
            coulomb2: p.coulomb2,
        }
        .with_damping_ratios(p.damping_ratio1, p.damping_ratio2);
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
        let ts = sampler.ts;
        let l = &scene.law;
        let law: Box<dyn SwitchingLaw> = match l.kind {
            LawKind::Velocity => Box::new(VelocityZeroCrossing),
            LawKind::Surface => Box::new(SwitchingSurface {
                lambda: l.lambda.unwrap_or(omega0),
            }),
            LawKind::Pid => Box::new(Pid::new(
                l.kp.unwrap_or(0.0),
                l.ki.unwrap_or(0.0),
                l.kd.unwrap_or(0.0),
                l.x_ref.unwrap_or(0.0),
                ts,
            )),
            LawKind::DutyCycle => Box::new(DutyCycle::new(
                std::f64::consts::TAU / (l.eta_sw.unwrap_or(f64::NAN) * omega0),
                l.d_k1.unwrap_or(f64::NAN),
                ts,
            )?),
            LawKind::Fixed => Box::new(Fixed(match l.state.unwrap_or(FixedState::K1) {
                FixedState::K1 => SwitchState::K1,
                FixedState::K2 => SwitchState::K2,
                FixedState::Series => SwitchState::Both,
            })),
        };
        let initial = State {
            x1: scene.initial.x1,
            v1: scene.initial.v1,
            x2: scene.initial.x2,
        };
        Ok(Model {
            plant,
            sampler,
            disturbance,
            initial,
            law,
            samples: sampler.periods_in(scene.run.t_end),
        })
    }
}

/// What the run's user asked for besides the summary.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Write the CSV here.
    pub csv: Option<PathBuf>,
    /// Show a progress bar (only drawn on a terminal).
    pub progress: bool,
}

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{0}")]
    Model(#[from] ModelError),
    #[error("{path}: {source}")]
    Output {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// The figures a run ends with.
#[derive(Clone, Debug)]
pub struct Summary {
    pub samples_run: u64,
    pub ts: f64,
    pub omega0: f64,
    pub last: Sample,
    pub switches: u64,
    pub switch_fraction: f64,
    /// Peak |x1| over the last tenth of the run [m].
    pub late_peak_x1: f64,
    pub rows_written: u64,
    pub wall_seconds: f64,
    pub interrupted: bool,
    /// Set when the state diverged: the rest of the summary is up to that point.
    pub diverged: Option<ModelError>,
}

/// Set by Ctrl-C; the run stops at the next check and finishes its outputs.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

const CSV_HEADER: [&str; 8] = ["t", "x1", "v1", "x2", "u1", "u2", "s1", "s2"];

/// Opens the CSV for writing before the run starts, so an unwritable path fails first.
fn open_csv(path: &Path) -> Result<csv::Writer<std::fs::File>, RunError> {
    let out = |source| RunError::Output {
        path: path.to_path_buf(),
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(out)?;
    }
    let file = std::fs::File::create(path).map_err(out)?;
    let mut w = csv::Writer::from_writer(file);
    w.write_record(CSV_HEADER).map_err(|e| out(e.into()))?;
    Ok(w)
}

/// One CSV row: a sample and the switch state decided at it.
#[derive(Clone, Copy)]
struct Row {
    s: Sample,
    state: SwitchState,
}

fn write_row(w: &mut csv::Writer<std::fs::File>, r: &Row) -> csv::Result<()> {
    let [s1, s2] = r.state.bits();
    let s = &r.s;
    w.write_record([
        format!("{}", s.t),
        format!("{}", s.state.x1),
        format!("{}", s.state.v1),
        format!("{}", s.state.x2),
        format!("{}", s.u1),
        format!("{}", s.u2),
        s1.to_string(),
        s2.to_string(),
    ])
}

/// Runs the scene; the outputs are complete and flushed whether it ends, diverges or is
/// interrupted.
pub fn run(loaded: &LoadedScene, opts: &RunOptions) -> Result<Summary, RunError> {
    let mut model = Model::from_scene(&loaded.scene)?;
    let mut csv = opts.csv.as_deref().map(open_csv).transpose()?;
    let ts = model.sampler.ts;
    let mut engine = ExactEngine::new(
        model.plant.clone(),
        model.disturbance.clone(),
        ts,
        model.initial,
        true,
    )?;
    let total = model.samples;
    let bar = if opts.progress && total > 2_000_000 {
        let b = indicatif::ProgressBar::new(total);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {percent:>3}% {human_pos}/{human_len} samples, eta {eta}",
            )
            .expect("a valid template"),
        );
        Some(b)
    } else {
        None
    };
    let every = MinMaxDecimator::<Row>::every_for_rate(loaded.scene.record.rate, ts);
    let mut decimator = MinMaxDecimator::new(every);
    let mut switches = SwitchCounter::default();
    let late_from = model.sampler.instant(total) * 0.9;
    let mut late = WindowExtremes::new(late_from, f64::INFINITY);
    let mut rows = 0u64;
    let mut write_err: Option<csv::Error> = None;
    let mut interrupted = false;
    let start = Instant::now();
    let result = simulate(&mut engine, model.law.as_mut(), total, |s, d| {
        switches.push(d.state);
        late.push(s.t, s.state.x1);
        if let Some(w) = csv.as_mut() {
            decimator.push(
                s.state.x1,
                &Row {
                    s: *s,
                    state: d.state,
                },
                |r| {
                    if write_err.is_none() {
                        if let Err(e) = write_row(w, r) {
                            write_err = Some(e);
                        }
                        rows += 1;
                    }
                },
            );
        }
        if s.n & 0xFFFF == 0 {
            if let Some(b) = &bar {
                b.set_position(s.n);
            }
            if INTERRUPTED.load(Ordering::Relaxed) {
                interrupted = true;
                return false;
            }
        }
        write_err.is_none()
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if let Some(w) = csv.as_mut() {
        decimator.flush(|r| {
            if write_err.is_none() {
                if let Err(e) = write_row(w, r) {
                    write_err = Some(e);
                }
                rows += 1;
            }
        });
        let path = opts.csv.clone().unwrap_or_default();
        if let Some(e) = write_err {
            return Err(RunError::Output {
                path,
                source: e.into(),
            });
        }
        w.flush()
            .map_err(|source| RunError::Output { path, source })?;
    }
    let last = engine.sample();
    Ok(Summary {
        samples_run: last.n,
        ts,
        omega0: model.plant.omega0(),
        last,
        switches: switches.switches,
        switch_fraction: switches.fraction(),
        late_peak_x1: late.peak(),
        rows_written: rows,
        wall_seconds: start.elapsed().as_secs_f64(),
        interrupted,
        diverged: result.err(),
    })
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
        "clock      ω0 = {:.6} rad/s, T_s = {:.6e} s, {} samples to t = {:.6} s in {:.3} s ({:.1} M samples/s)",
        s.omega0,
        s.ts,
        s.samples_run,
        l.t,
        s.wall_seconds,
        s.samples_run as f64 / s.wall_seconds.max(1e-9) / 1e6
    )?;
    writeln!(
        out,
        "switching  {} switches, at {:.2} % of the samples",
        s.switches,
        100.0 * s.switch_fraction
    )?;
    writeln!(
        out,
        "final      x1 = {:.6e} {len}, v1 = {:.6e} {vel}, u1 = {:.6e} {len}, u2 = {:.6e} {len}",
        l.state.x1, l.state.v1, l.u1, l.u2
    )?;
    writeln!(
        out,
        "late peak  max |x1| over the last tenth of the run = {:.6e} {len}",
        s.late_peak_x1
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
    if s.interrupted {
        writeln!(
            out,
            "interrupted at t = {:.6} s; the outputs hold everything up to there",
            l.t
        )?;
    }
    Ok(())
}
