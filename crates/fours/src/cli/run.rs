//! `fours run` and `fours plot`.

use super::{
    fail, folder_of, interrupt_on_ctrl_c, measured_override, EXIT_INPUT, EXIT_INTERRUPTED, EXIT_RUN,
};
use crate::input::{MeasuredLog, MeasuredSection};
use crate::registry::Plugins;
use crate::run::{self, Interrupt, RunError, RunOptions};
use crate::{plot, setup};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Draws the figures and lists them; bad input or an unwritable folder exits with 2.
pub(super) fn plot(csv: &Path, out: &Path, title: &str, rotational: bool) -> Result<(), ExitCode> {
    match plot::plot_csv(csv, out, title, rotational) {
        Ok(plotted) => {
            if let Some(cut) = plotted.cut {
                eprintln!(
                    "warning: {}: drawn up to its last whole record; left out: {cut} (a killed run's file: `fours repair` closes it)",
                    csv.display()
                );
            }
            for f in plotted.files {
                println!("figure     {}", f.display());
            }
            Ok(())
        }
        Err(e) => Err(fail(EXIT_INPUT, &e)),
    }
}

/// Repairs each file and says what it kept; a file that cannot be repaired exits with 2
/// (after the others are done).
pub(super) fn repair(files: &[PathBuf]) -> ExitCode {
    let mut code = ExitCode::SUCCESS;
    for f in files {
        match run::repair(f) {
            Ok(r) => {
                let cut = r
                    .cut
                    .map_or("read to its end".into(), |c| format!("cut off: {c}"));
                println!(
                    "repaired   {}: {} {} kept; {cut}",
                    r.file.display(),
                    r.kept,
                    r.what
                );
            }
            Err(e) => code = fail(EXIT_INPUT, &format!("cannot repair {e}")),
        }
    }
    code
}

pub(super) fn run(
    path: &Path,
    set: &[String],
    csv: Option<PathBuf>,
    with_plot: bool,
    out: PathBuf,
    record: bool,
    viewer: Option<String>,
    force: bool,
    plugins: &Plugins,
) -> ExitCode {
    if viewer.is_some() && !record {
        return fail(
            EXIT_INPUT,
            &"--viewer streams the run's recording: it cannot go with --no-record",
        );
    }
    let record_dir = record.then(|| out.clone());
    let setup = match setup::load(path, set, plugins) {
        Ok(s) => s,
        Err(e) => return fail(EXIT_INPUT, &e),
    };
    let loaded = &setup.input;
    for w in &loaded.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    // --plot needs a CSV: without --csv it goes into the --out folder (recordings/ by default).
    let csv = match csv {
        None if with_plot => Some(out.join(format!("{}.csv", loaded.name()))),
        csv => csv,
    };
    let opts = RunOptions {
        csv: csv.clone(),
        record_dir,
        recorders: plugins.recorders.clone(),
        progress: true,
        viewer,
        interrupt: interrupt_on_ctrl_c(),
        variant: None,
    };
    let estimate = run::estimate(&setup, &opts);
    if let (Some(why), false) = (estimate.too_much(), force) {
        return fail(EXIT_INPUT, &format!("{}: {why}", path.display()));
    }
    if estimate.worth_saying() {
        eprintln!(
            "estimate   {} samples: about {}, {} of outputs",
            estimate.samples,
            run::human_seconds(estimate.seconds),
            run::human_bytes(estimate.bytes)
        );
    }
    match run::run(&setup, &opts) {
        Ok(summary) => {
            let _ = run::print_summary(&mut std::io::stdout().lock(), &setup, &summary);
            // A diverged or interrupted run is plotted too: the figure shows how it ended.
            if let (true, Some(csv)) = (with_plot, &csv) {
                let s = &loaded.scene;
                let rotational = s.plant.rotational;
                if let Err(code) = plot(csv, &folder_of(csv), &s.description, rotational) {
                    return code;
                }
            }
            match &summary.diverged {
                Some(e) => fail(
                    EXIT_RUN,
                    &format!(
                        "{}: {e}; the outputs hold everything up to there",
                        path.display()
                    ),
                ),
                None if summary.interrupted => ExitCode::from(EXIT_INTERRUPTED),
                None => ExitCode::SUCCESS,
            }
        }
        Err(RunError::Output { path, source }) => fail(
            EXIT_INPUT,
            &format!("cannot write {}: {source}", path.display()),
        ),
        Err(e @ RunError::Stopped { .. }) => fail(EXIT_RUN, &format!("cannot write {e}")),
        Err(e @ RunError::Rig(_)) => fail(EXIT_RUN, &format!("{}: {e}", path.display())),
        Err(e) => fail(EXIT_INPUT, &format!("{}: {e}", path.display())),
    }
}

/// What `fours compare` compares the run with.
pub(crate) enum Against {
    /// The scene's `[measured]` log.
    Log,
    /// `--measured FILE`: another log in the scene's `[measured]` mapping.
    Measured(PathBuf),
    /// `--against`: a run's CSV or recording, or a scene to run first.
    Run(PathBuf),
}

impl Against {
    pub(crate) fn of(measured: Option<PathBuf>, against: Option<PathBuf>) -> Self {
        match (measured, against) {
            (Some(m), _) => Against::Measured(m),
            (None, Some(a)) => Against::Run(a),
            (None, None) => Against::Log,
        }
    }
}

/// The other run of `--against`: its file, run first if it is a scene, read as a log of
/// every signal it has in common with the run (time column `t`).
fn other_run(
    other: &Path,
    rotational: bool,
    out: &Path,
    interrupt: &Interrupt,
    plugins: &Plugins,
) -> Result<MeasuredLog, (u8, String)> {
    let file = if other.extension().is_some_and(|e| e == "toml") {
        let setup = setup::load(other, &[], plugins).map_err(|e| (EXIT_INPUT, e.to_string()))?;
        std::fs::create_dir_all(out)
            .map_err(|e| (EXIT_INPUT, format!("cannot create {}: {e}", out.display())))?;
        let csv = out.join(format!("{}.against.csv", setup.name()));
        let opts = RunOptions {
            csv: Some(csv.clone()),
            progress: true,
            interrupt: interrupt.clone(),
            ..RunOptions::default()
        };
        match run::run(&setup, &opts) {
            Ok(s) if s.diverged.is_none() && !s.interrupted => {}
            Ok(_) => {
                return Err((
                    EXIT_RUN,
                    format!("{}: the run did not finish", other.display()),
                ))
            }
            Err(e) => return Err((EXIT_RUN, format!("{}: {e}", other.display()))),
        }
        println!("against    {} (csv {})", other.display(), csv.display());
        csv
    } else {
        other.to_path_buf()
    };
    let section = MeasuredSection {
        file: file.clone(),
        time: "t".into(),
        signals: Default::default(),
        start: None,
        offsets: Default::default(),
    };
    MeasuredLog::read(&file, &section, rotational).map_err(|e| (EXIT_INPUT, e.to_string()))
}

/// `fours compare`: the run, its summary, and the comparison with the log or another run.
pub(super) fn compare(
    path: &Path,
    against: Against,
    mut set: Vec<String>,
    out: &Path,
    record: bool,
    with_plot: bool,
    plugins: &Plugins,
) -> ExitCode {
    if let Against::Measured(m) = &against {
        set.push(measured_override(m));
    }
    let mut setup = match setup::load(path, &set, plugins) {
        Ok(s) => s,
        Err(e) => return fail(EXIT_INPUT, &e),
    };
    // One handler for both runs: ctrlc takes only the first one installed.
    let interrupt = interrupt_on_ctrl_c();
    if let Against::Run(other) = &against {
        let rotational = setup.input.scene.rotational();
        match other_run(other, rotational, out, &interrupt, plugins) {
            Ok(log) => setup.input.measured = Some(std::sync::Arc::new(log)),
            Err((code, e)) => return fail(code, &e),
        }
    }
    if setup.input.measured.is_none() {
        return fail(
            EXIT_INPUT,
            &format!(
                "{}: has no [measured] log to compare with: name one there or give --measured FILE",
                path.display()
            ),
        );
    }
    let opts = RunOptions {
        record_dir: record.then(|| out.to_path_buf()),
        recorders: plugins.recorders.clone(),
        progress: true,
        interrupt,
        ..RunOptions::default()
    };
    let summary = match run::run(&setup, &opts) {
        Ok(s) => s,
        Err(e) => return fail(EXIT_RUN, &format!("{}: {e}", path.display())),
    };
    let _ = run::print_summary(&mut std::io::stdout().lock(), &setup, &summary);
    let Some(c) = &summary.comparison else {
        return fail(EXIT_RUN, &"the run made no comparison");
    };
    let rotational = setup.input.scene.rotational();
    println!(
        "compare    {}: {} of {} time stamps, t = {} .. {} s",
        c.log.display(),
        c.compared,
        c.stamps,
        c.t.first().copied().unwrap_or(f64::NAN),
        c.t.last().copied().unwrap_or(f64::NAN)
    );
    println!(
        "  {:<7} {:<14} {:>12} {:>12} {:>10} {:>9} {:>11}",
        "signal", "column", "rms", "max_error", "nrmse", "fit [%]", "lag [s]"
    );
    for f in &c.signals {
        let unit = run::comparable_unit(&f.signal, rotational);
        println!(
            "  {:<7} {:<14} {:>12} {:>12} {:>10.4e} {:>9.3} {:>11.4e}",
            f.signal,
            f.column,
            format!("{:.4e} {unit}", f.rms),
            format!("{:.4e} {unit}", f.max_error),
            f.nrmse,
            f.fit_percent,
            f.lag(c.dt)
        );
    }
    if with_plot {
        let title = format!("{} against {}", setup.name(), file_label(&c.log));
        match plot::compare::plot_comparison(c, out, &setup.name(), &title) {
            Ok(files) => {
                for f in files {
                    println!("figure     {}", f.display());
                }
            }
            Err(e) => return fail(EXIT_INPUT, &e),
        }
    }
    match &summary.diverged {
        Some(e) => fail(EXIT_RUN, &format!("{}: {e}", path.display())),
        None if summary.interrupted => ExitCode::from(EXIT_INTERRUPTED),
        None => ExitCode::SUCCESS,
    }
}

fn file_label(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}
