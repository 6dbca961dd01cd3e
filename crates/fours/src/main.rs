//! `fours`: run, check, list and plot 4S scenes.

use clap::{Parser, Subcommand};
use fours::runner::{self, RunOptions};
use fours::scene;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "fours",
    version,
    about = "Simulator of the Serial-Stiffness-Switch-System (4S)"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene and print its summary.
    Run {
        /// The scene file.
        scene: PathBuf,
        /// Override a key, e.g. --set sampling.eta_s=500 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Write the samples as CSV (columns t,x1,v1,x2,u1,u2,s1,s2, SI units).
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Draw the figures (PNG and SVG) beside the CSV; without --csv the CSV goes to
        /// <out>/<scene name>.csv (recordings/ by default).
        #[arg(long)]
        plot: bool,
        /// The folder for the recordings <scene>.rrd and <scene>.mcap.
        #[arg(long, default_value = "recordings")]
        out: PathBuf,
        /// Write no recordings.
        #[arg(long)]
        no_record: bool,
        /// Also stream the run live into an open Rerun viewer (default URL: the viewer's
        /// default gRPC proxy on this machine).
        #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = "rerun+http://127.0.0.1:9876/proxy")]
        viewer: Option<String>,
    },
    /// Draw a run's CSV or recording (.mcap, .rrd) as PNG and SVG figures: <stem>-signals and <stem>-phase.
    Plot {
        /// The CSV written by `run --csv`, or the .mcap recording of a run.
        csv: PathBuf,
        /// The folder for the figures (default: the CSV's folder).
        #[arg(long)]
        out: Option<PathBuf>,
        /// The figures' title (default: the CSV's file name).
        #[arg(long)]
        title: Option<String>,
        /// Label the axes in rad and rad/s (a scene with `rotational = true`).
        #[arg(long)]
        rotational: bool,
    },
    /// Validate a scene without running it.
    Check {
        scene: PathBuf,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// List the scenes with their descriptions.
    List {
        /// The folder to list (default: scenes/).
        dir: Option<PathBuf>,
    },
}

/// Bad input: the scene, an override or an output path.
const EXIT_INPUT: u8 = 2;
/// The run itself failed (diverged).
const EXIT_RUN: u8 = 1;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let command = cli.command.unwrap_or_else(|| Command::Run {
        scene: fours::scenes_dir().join(fours::DEFAULT_SCENE),
        set: vec![],
        csv: None,
        plot: false,
        out: PathBuf::from("recordings"),
        no_record: false,
        viewer: None,
    });
    match command {
        Command::Run {
            scene,
            set,
            csv,
            plot,
            out,
            no_record,
            viewer,
        } => run(&scene, &set, csv, plot, (!no_record).then_some(out), viewer),
        Command::Plot {
            csv,
            out,
            title,
            rotational,
        } => {
            let out = out.unwrap_or_else(|| folder_of(&csv));
            let title = title.unwrap_or_else(|| {
                csv.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default()
            });
            let rotational = rotational || fours::plot::mcap_is_rotational(&csv);
            match plot(&csv, &out, &title, rotational) {
                Ok(()) => ExitCode::SUCCESS,
                Err(code) => code,
            }
        }
        Command::Check { scene, set } => match scene::load(&scene, &set) {
            Ok(s) => {
                println!("ok: {}: {}", scene.display(), s.scene.description);
                ExitCode::SUCCESS
            }
            Err(e) => fail(EXIT_INPUT, &e),
        },
        Command::List { dir } => {
            let dir = dir.unwrap_or_else(fours::scenes_dir);
            let mut bad = false;
            for (path, d) in scene::list(&dir) {
                let rel = path
                    .strip_prefix(&dir)
                    .unwrap_or(&path)
                    .display()
                    .to_string();
                match d {
                    Ok(d) => println!("{rel:<48} {d}"),
                    Err(e) => {
                        bad = true;
                        println!("{rel:<48} INVALID: {e}");
                    }
                }
            }
            if bad {
                ExitCode::from(EXIT_INPUT)
            } else {
                ExitCode::SUCCESS
            }
        }
    }
}

fn fail(code: u8, e: &dyn std::fmt::Display) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(code)
}

/// The folder a file is in (empty, i.e. the current one, for a bare file name).
fn folder_of(file: &Path) -> PathBuf {
    file.parent().map(Path::to_path_buf).unwrap_or_default()
}

/// Draws the figures and lists them; bad input or an unwritable folder exits with 2.
fn plot(csv: &Path, out: &Path, title: &str, rotational: bool) -> Result<(), ExitCode> {
    match fours::plot::plot_csv(csv, out, title, rotational) {
        Ok(files) => {
            for f in files {
                println!("figure     {}", f.display());
            }
            Ok(())
        }
        Err(e) => Err(fail(EXIT_INPUT, &e)),
    }
}

fn run(
    path: &Path,
    set: &[String],
    csv: Option<PathBuf>,
    with_plot: bool,
    record_dir: Option<PathBuf>,
    viewer: Option<String>,
) -> ExitCode {
    let loaded = match scene::load(path, set) {
        Ok(s) => s,
        Err(e) => return fail(EXIT_INPUT, &e),
    };
    for w in &loaded.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    // --plot needs a CSV: without --csv it goes beside the recordings (recordings/ by default).
    let csv = match csv {
        None if with_plot => Some(
            record_dir
                .clone()
                .unwrap_or_else(|| PathBuf::from("recordings"))
                .join(format!("{}.csv", loaded.name())),
        ),
        csv => csv,
    };
    let _ = ctrlc::set_handler(|| {
        runner::INTERRUPTED.store(true, std::sync::atomic::Ordering::Relaxed)
    });
    let opts = RunOptions {
        csv: csv.clone(),
        record_dir,
        progress: true,
        viewer,
    };
    match runner::run(&loaded, &opts) {
        Ok(summary) => {
            let _ = runner::print_summary(&mut std::io::stdout().lock(), &loaded, &summary);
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
                None => ExitCode::SUCCESS,
            }
        }
        Err(runner::RunError::Output { path, message }) => fail(
            EXIT_INPUT,
            &format!("cannot write {}: {message}", path.display()),
        ),
        Err(e @ runner::RunError::Rig(_)) => fail(EXIT_RUN, &format!("{}: {e}", path.display())),
        Err(e) => fail(EXIT_INPUT, &format!("{}: {e}", path.display())),
    }
}
