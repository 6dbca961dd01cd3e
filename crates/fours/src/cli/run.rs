//! `fours run` and `fours plot`.

use super::{fail, folder_of, interrupt_on_ctrl_c, EXIT_INPUT, EXIT_INTERRUPTED, EXIT_RUN};
use crate::registry::Plugins;
use crate::run::{self, RunError, RunOptions};
use crate::{plot, setup};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Draws the figures and lists them; bad input or an unwritable folder exits with 2.
pub(super) fn plot(csv: &Path, out: &Path, title: &str, rotational: bool) -> Result<(), ExitCode> {
    match plot::plot_csv(csv, out, title, rotational) {
        Ok(files) => {
            for f in files {
                println!("figure     {}", f.display());
            }
            Ok(())
        }
        Err(e) => Err(fail(EXIT_INPUT, &e)),
    }
}

pub(super) fn run(
    path: &Path,
    set: &[String],
    csv: Option<PathBuf>,
    with_plot: bool,
    out: PathBuf,
    record: bool,
    viewer: Option<String>,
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
    };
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
        Err(e @ RunError::Rig(_)) => fail(EXIT_RUN, &format!("{}: {e}", path.display())),
        Err(e) => fail(EXIT_INPUT, &format!("{}: {e}", path.display())),
    }
}
