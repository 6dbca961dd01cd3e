//! `fours._native`: the Python package's thin layer over the library. A run is `fours::load`
//! (or `parse`) and `fours::run`, the other commands are the CLI's own (`run_embedded`); each
//! runs on a thread of its own with the GIL released, and Ctrl-C stops it as it stops the CLI.
//! The package's Python side (`fours/__init__.py`) turns what comes back into DataFrames.

use fours::{Interrupt, Plugins, RunError, RunOptions, SceneError, Setup, Summary};
use fours_record::{Level, Memory};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

create_exception!(
    _native,
    NativeError,
    PyException,
    "(kind, message, file, line, key, rule): the Python side raises fours.SceneError or fours.RunError"
);

fn scene_error(e: &SceneError) -> PyErr {
    NativeError::new_err((
        "scene",
        e.to_string(),
        Some(e.file.display().to_string()),
        e.line,
        e.key.clone(),
        e.message.clone(),
    ))
}

fn run_error(message: String) -> PyErr {
    NativeError::new_err((
        "run",
        message.clone(),
        None::<String>,
        None::<usize>,
        None::<String>,
        message,
    ))
}

/// Says so when the work ends, returned or panicked: a panic that never said so would leave
/// its caller waiting for ever.
struct Finished<'a>(&'a (Mutex<bool>, Condvar));

impl Drop for Finished<'_> {
    fn drop(&mut self) {
        *self.0 .0.lock().unwrap_or_else(|p| p.into_inner()) = true;
        self.0 .1.notify_all();
    }
}

/// Runs `work` on a thread of its own while this one waits without the GIL; a signal's
/// exception in the meantime (Ctrl-C's KeyboardInterrupt) triggers `interrupt`, and is returned
/// with the work's result once the work has stopped, so nothing it wrote is lost.
fn detached<T: Send>(
    py: Python<'_>,
    interrupt: &Interrupt,
    progress: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce() -> T + Send,
) -> (std::thread::Result<T>, Option<PyErr>) {
    let done = (Mutex::new(false), Condvar::new());
    std::thread::scope(|s| {
        let worker = s.spawn(|| {
            let _done = Finished(&done);
            work()
        });
        let mut signal = None;
        loop {
            let finished = py.detach(|| {
                let guard = done.0.lock().unwrap_or_else(|p| p.into_inner());
                let (guard, _) = done
                    .1
                    .wait_timeout_while(guard, Duration::from_millis(50), |d| !*d)
                    .unwrap_or_else(|p| p.into_inner());
                *guard
            });
            if finished {
                break;
            }
            if signal.is_none() {
                // Python code (the progress callback) runs the signal handlers too: its
                // KeyboardInterrupt stops the work as check_signals' does.
                let checked = py.check_signals().and_then(|()| match progress {
                    Some(p) => p.call1(interrupt.progress()).map(drop),
                    None => Ok(()),
                });
                if let Err(e) = checked {
                    interrupt.trigger();
                    signal = Some(e);
                }
            }
        }
        (worker.join(), signal)
    })
}

/// One run of a scene file (`text` None) or of a scene's TOML `text` read as if from `path`.
/// The samples go to `csv`, the recordings (with `record`) into `record_dir`; every recorded
/// frame's signals (with `all_signals`) and the events come back in memory. `progress(done, total)` is called now
/// and then with the samples run.
#[pyfunction]
#[pyo3(signature = (path, text, set, csv, record_dir, record, all_signals, force, progress=None))]
#[allow(clippy::too_many_arguments)]
fn run<'py>(
    py: Python<'py>,
    path: PathBuf,
    text: Option<String>,
    set: Vec<String>,
    csv: PathBuf,
    record_dir: PathBuf,
    record: bool,
    all_signals: bool,
    force: bool,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let plugins = Plugins::builtin();
    let setup = load(&path, text.as_deref(), &set, &plugins)?;
    let memory = Memory::default();
    let mut recorders = if record {
        plugins.recorders.clone()
    } else {
        vec![]
    };
    recorders.push(std::sync::Arc::new(memory.clone()));
    let interrupt = Interrupt::watched();
    let opts = RunOptions {
        csv: Some(csv),
        record_dir: Some(record_dir),
        recorders,
        progress: true,
        viewer: None,
        interrupt: interrupt.clone(),
        variant: None,
    };
    if let (Some(why), false) = (fours::estimate(&setup, &opts).too_much(), force) {
        return Err(run_error(format!(
            "{}: {why} (force=True runs it)",
            path.display()
        )));
    }
    let (summary, signal) = execute(py, &setup, &opts, progress.as_ref())?;
    let d = PyDict::new(py);
    let mut text = vec![];
    let _ = fours::print_summary(&mut text, &setup, &summary);
    d.set_item("summary", String::from_utf8_lossy(&text))?;
    let metrics = PyDict::new(py);
    for (name, value) in &summary.metrics.0 {
        metrics.set_item(name, value)?;
    }
    d.set_item("metrics", metrics)?;
    d.set_item("recordings", summary.recordings.clone())?;
    d.set_item("interrupted", summary.interrupted)?;
    d.set_item("diverged", summary.diverged.as_ref().map(|e| e.to_string()))?;
    d.set_item(
        "csv_units",
        fours::csv_units(setup.input.scene.plant.rotational),
    )?;
    let recorded = memory.take();
    let level = |l: Level| match l {
        Level::Info => "info",
        Level::Warning => "warning",
        Level::Error => "error",
    };
    let events: Vec<(u64, f64, &str, &str)> = recorded
        .events
        .iter()
        .map(|e| (e.n, e.t, level(e.level), e.text.as_str()))
        .collect();
    d.set_item("events", events)?;
    let names: Vec<String> = recorded
        .signals
        .iter()
        .map(|s| format!("{}/{}", s.group, s.name))
        .collect();
    let units: Vec<&str> = recorded.signals.iter().map(|s| s.unit).collect();
    d.set_item("signal_names", names)?;
    d.set_item("signal_units", units)?;
    if all_signals {
        d.set_item("frame_n", &recorded.n)?;
        d.set_item("frame_t", &recorded.t)?;
        d.set_item("frame_columns", &recorded.columns)?;
    }
    if let Some(e) = signal {
        // Ctrl-C: the run stopped at its next check and closed its outputs; the exception
        // carries what it did.
        e.value(py).setattr("fours_run", &d)?;
        return Err(e);
    }
    Ok(d)
}

fn load(path: &Path, text: Option<&str>, set: &[String], plugins: &Plugins) -> PyResult<Setup> {
    match text {
        Some(t) => fours::parse(path, t, set, plugins),
        None => fours::load(path, set, plugins),
    }
    .map_err(|e| scene_error(&e))
}

/// `fours::run` without the GIL: the summary, and the signal that stopped it.
fn execute(
    py: Python<'_>,
    setup: &Setup,
    opts: &RunOptions,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Summary, Option<PyErr>)> {
    let (out, signal) = detached(py, &opts.interrupt, progress, || fours::run(setup, opts));
    match out {
        Ok(Ok(s)) => Ok((s, signal)),
        Ok(Err(RunError::Output { path, source })) => Err(run_error(format!(
            "cannot write {}: {source}",
            path.display()
        ))),
        Ok(Err(e)) => Err(run_error(format!("{}: {e}", setup.input.path.display()))),
        Err(_) => Err(run_error("the run panicked".into())),
    }
}

/// The run of a scene against its `[measured]` log, as `fours compare` makes it: the log, the
/// stamps compared and per signal (signal, column, rms, max_error, nrmse, fit [%], lag [s]).
#[pyfunction]
fn compare<'py>(
    py: Python<'py>,
    path: PathBuf,
    text: Option<String>,
    set: Vec<String>,
    csv: PathBuf,
) -> PyResult<Bound<'py, PyDict>> {
    let setup = load(&path, text.as_deref(), &set, &Plugins::builtin())?;
    if setup.input.measured.is_none() {
        return Err(scene_error(&SceneError {
            file: path,
            line: None,
            key: Some("measured".into()),
            message: "has no [measured] log to compare with: name one there or give measured=FILE"
                .into(),
        }));
    }
    let opts = RunOptions {
        csv: Some(csv),
        record_dir: None,
        ..RunOptions::default()
    };
    let (summary, signal) = execute(py, &setup, &opts, None)?;
    if let Some(e) = signal {
        return Err(e);
    }
    let Some(c) = summary.comparison else {
        return Err(run_error("the run made no comparison".into()));
    };
    let d = PyDict::new(py);
    d.set_item("log", c.log.display().to_string())?;
    d.set_item("compared", c.compared)?;
    let signals: Vec<_> = c
        .signals
        .iter()
        .map(|f| {
            (
                f.signal.clone(),
                f.column.clone(),
                f.rms,
                f.max_error,
                f.nrmse,
                f.fit_percent,
                f.lag(c.dt),
            )
        })
        .collect();
    d.set_item("signals", signals)?;
    Ok(d)
}

/// A `fours` command line, run on a thread of its own: (exit code, error messages).
/// `progress(done, total)` is called now and then while it runs (a sweep's runs).
#[pyfunction]
#[pyo3(signature = (args, progress=None))]
fn cli(
    py: Python<'_>,
    args: Vec<String>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<(u8, Vec<String>)> {
    let interrupt = Interrupt::watched();
    let (out, signal) = detached(py, &interrupt, progress.as_ref(), || {
        fours::run_embedded(&args, Plugins::builtin(), interrupt.clone())
    });
    let out = out.map_err(|_| run_error(format!("fours {} panicked", args.join(" "))))?;
    match signal {
        Some(e) => {
            e.value(py).setattr("fours_exit", out.0)?;
            Err(e)
        }
        None => Ok(out),
    }
}

/// Every scene, sweep, solve and study file under `dir`: (path, description, error).
#[pyfunction]
fn scenes(dir: PathBuf) -> Vec<(String, Option<String>, Option<String>)> {
    fours::describe_all(&dir, &Plugins::builtin())
        .into_iter()
        .map(|(p, d)| {
            let p = p.strip_prefix(&dir).unwrap_or(&p).display().to_string();
            match d {
                Ok(d) => (p, Some(d), None),
                Err(e) => (p, None, Some(e.to_string())),
            }
        })
        .collect()
}

/// The switching laws a scene's `[law] kind` can name: (name, summary).
#[pyfunction]
fn laws() -> Vec<(String, String)> {
    Plugins::builtin()
        .laws
        .iter()
        .map(|l| (l.name().to_string(), l.summary().to_string()))
        .collect()
}

/// The metrics runs report: (name, description).
#[pyfunction]
fn metrics() -> Vec<(&'static str, &'static str)> {
    fours::METRICS.to_vec()
}

/// The scene file's TOML as JSON (the Python side makes a dict of it).
#[pyfunction]
fn scene_json(path: PathBuf) -> PyResult<String> {
    let bad = |message: String| {
        scene_error(&SceneError {
            file: path.clone(),
            line: None,
            key: None,
            message,
        })
    };
    let text = std::fs::read_to_string(&path).map_err(|e| bad(e.to_string()))?;
    let value: toml::Table = toml::from_str(&text).map_err(|e| bad(e.to_string()))?;
    serde_json::to_string(&value).map_err(|e| bad(e.to_string()))
}

/// A scene given as JSON (from a dict) as TOML text, for `path` in error messages.
#[pyfunction]
fn scene_toml(json: &str, path: &str) -> PyResult<String> {
    let bad = |message: String| {
        scene_error(&SceneError {
            file: Path::new(path).to_path_buf(),
            line: None,
            key: None,
            message,
        })
    };
    let value: toml::Table = serde_json::from_str(json).map_err(|e| {
        bad(format!(
            "not a scene: {e} (values are numbers, strings, booleans, lists and dicts; no None)"
        ))
    })?;
    toml::to_string(&value).map_err(|e| bad(e.to_string()))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("NativeError", m.py().get_type::<NativeError>())?;
    m.add("DEFAULT_SCENE", fours::DEFAULT_SCENE)?;
    m.add("SCENES_DIR", fours::scenes_dir().display().to_string())?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(cli, m)?)?;
    m.add_function(wrap_pyfunction!(scenes, m)?)?;
    m.add_function(wrap_pyfunction!(laws, m)?)?;
    m.add_function(wrap_pyfunction!(metrics, m)?)?;
    m.add_function(wrap_pyfunction!(scene_json, m)?)?;
    m.add_function(wrap_pyfunction!(scene_toml, m)?)?;
    Ok(())
}
