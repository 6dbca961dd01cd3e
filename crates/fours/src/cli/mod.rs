//! The `fours` command line: run, check, list, sweep, solve and plot scenes. A plugin crate's binary
//! is this CLI with its plugins added: `fours::main(Plugins::builtin().with_law(MyLaw))`.

mod lists;
pub use lists::describe_all;
mod run;
mod study;

use crate::registry::Plugins;
use crate::run::Interrupt;
use clap::{Parser, Subcommand};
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
        /// Run even when the estimate is over an hour or 10 GB of outputs.
        #[arg(long)]
        force: bool,
    },
    /// Run a scene beside a measured log (its `[measured]`, or --measured): per compared
    /// signal the RMS and largest error, the NRMSE, MATLAB's fit percentage 100 (1 - NRMSE)
    /// and the lag of largest cross-correlation; the figure <out>/<scene>-compare.
    Compare {
        /// The scene file.
        scene: PathBuf,
        /// The log (CSV), instead of the scene's `[measured] file`; relative to the
        /// current folder. Without a `[measured]` section its columns named x1, v1, x2,
        /// u1, u2 are compared, with the time in column t.
        #[arg(long)]
        measured: Option<PathBuf>,
        /// Compare with another run instead of the log: a run's CSV (`run --csv`), its
        /// .mcap recording, or a scene, run first (its CSV goes to <out>/<name>.against.csv).
        /// Every signal both have is compared.
        #[arg(
            long,
            conflicts_with = "measured",
            value_name = "RUN.csv|RUN.mcap|SCENE.toml"
        )]
        against: Option<PathBuf>,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// The folder for the figure and the recordings.
        #[arg(long, default_value = "recordings")]
        out: PathBuf,
        /// Write no recordings.
        #[arg(long)]
        no_record: bool,
        /// Draw no figure.
        #[arg(long)]
        no_plot: bool,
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
    /// Answer a design question: run a study file (scenes/studies/) — its cases once per
    /// variant, its operating-range sweeps and its tolerances — into one self-contained HTML
    /// report (and its Markdown twin) beside the tables and figures.
    Report {
        /// The study file.
        study: PathBuf,
        /// The folder for the report (default: recordings/studies/<study name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Threads (default: every core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Record none of the cases' runs (by default each is recorded into
        /// <out>/recordings/<case>-<variant>.rrd and .mcap).
        #[arg(long)]
        no_record: bool,
    },
    /// Rewrite what a killed run left (SIGKILL, a crash) into finished files: an .rrd gets its
    /// footer, an MCAP its summary, each holding every whole record; a CSV (or a table's
    /// .partial) loses its partial last row and takes its own name.
    Repair {
        /// The .rrd, .mcap, .csv or .partial files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Validate a scene without running it.
    Check {
        scene: PathBuf,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Run scenes over a grid of parameter values, in parallel, into one table (a row per
    /// run: the varied values and the metrics) with line plots (one key) or heatmaps (two).
    Sweep {
        /// The scene file(s), several making the scene the outermost dimension of the grid;
        /// or one sweep file (scenes/sweeps/), whose keys the options below extend.
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        /// key=start:stop:count[:log], e.g. base.eta_d=0.05:20:100:log (repeatable: a full
        /// grid, the last key varying fastest).
        #[arg(long = "vary", value_name = "KEY=START:STOP:COUNT[:log]")]
        vary: Vec<String>,
        /// A named variant of the scenes, run beside them (the baseline) as the outermost
        /// dimension of the grid: "NAME: key=value[; key=value]", e.g. "gap-0.4:
        /// rig.air_gap=0.4e-3" (repeatable). The table gets a `variant` column and, per
        /// metric, its difference (_diff) and ratio (_ratio) to the baseline at that point.
        #[arg(long = "variant", value_name = "NAME: KEY=VALUE[; KEY=VALUE]")]
        variant: Vec<String>,
        /// Draw this many points of the --dist keys (a Latin hypercube: one draw per stratum
        /// of each key), the innermost dimension of the grid; the sweep then also writes
        /// <name>.stats.csv (mean, standard deviation, 5/50/95 % quantiles per metric) and a
        /// histogram per metric.
        #[arg(long, value_name = "N")]
        samples: Option<u64>,
        /// The draws' seed: the same draws for the same seed on any thread count and shard.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// A drawn key: key=normal:mean:sd, key=uniform:lo:hi or key=lognormal:median:factor
        /// (repeatable).
        #[arg(long = "dist", value_name = "KEY=LAW:A:B")]
        dist: Vec<String>,
        /// A metric to tabulate (repeatable or comma-separated; default: all the scene
        /// reports). `fours sweep --vary x=0:0:1 --metric help` lists them.
        #[arg(long = "metric", value_name = "NAME")]
        metric: Vec<String>,
        /// Override a key in every run, e.g. --set run.t_end=50 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Run only slice i of N of the grid (0 <= i < N), e.g. a job array's task index.
        #[arg(long, value_name = "i/N")]
        shard: Option<String>,
        /// Threads (default: every core). The table does not depend on it.
        #[arg(long)]
        jobs: Option<usize>,
        /// The folder for the table and figures.
        #[arg(long, default_value = "recordings/sweeps")]
        out: PathBuf,
        /// The table's name (default: the scene's file stem, or "sweep" for several scenes);
        /// a shard adds ".shard-i-of-N".
        #[arg(long)]
        name: Option<String>,
        /// Also write the table as Parquet (always from 10 000 runs on).
        #[arg(long)]
        parquet: bool,
        /// Draw no figures.
        #[arg(long)]
        no_plot: bool,
        /// Run a grid above 10⁷ runs.
        #[arg(long)]
        force: bool,
        #[command(flatten)]
        cluster: study::ClusterArgs,
    },
    /// Find the values of scene keys at which metrics take target values (the inverse of a
    /// sweep), by Levenberg–Marquardt; every run goes into a table.
    Solve {
        /// The scene file(s), the free keys set in every one; or one solve file
        /// (scenes/solves/), whose keys the options below extend.
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        #[command(flatten)]
        args: study::SolveArgs,
        /// The folder for the table of runs.
        #[arg(long, default_value = "recordings/solves")]
        out: PathBuf,
        /// The table's name (default: the file stem of the solve file or the first scene).
        #[arg(long)]
        name: Option<String>,
    },
    /// Fit scene keys to the scene's `[measured]` log: Levenberg–Marquardt on the residual
    /// of the compared signals, each divided by its spread; prints the estimates with their
    /// standard errors and correlations and writes <out>/<name>.fitted.toml and the table of
    /// runs <out>/<name>.csv.
    Fit {
        /// The scene file.
        scene: PathBuf,
        #[command(flatten)]
        args: study::FitArgs,
        /// The folder for the fitted scene and the table of runs.
        #[arg(long, default_value = "recordings/fits")]
        out: PathBuf,
        /// Their name (default: the scene's file stem).
        #[arg(long)]
        name: Option<String>,
    },
    /// Identify a plate's subsystem from a measured log as Sec. 4.4.1 does: the regression
    /// lines of Eq. 4.31 (torque on angle, one line per direction: kθ, M_fc) and the dynamic
    /// fit M_d = kθ θ1 + J θ̈1 + d θ̇1 + M_fc sgn θ̇1 + b. Units as in a [measured] log.
    Identify {
        /// The log: CSV, Parquet or MCAP.
        log: PathBuf,
        /// The angle θ1 (or x1) column.
        #[arg(long)]
        angle: String,
        /// The driving torque M_d (or force) column, or the motor current (A).
        #[arg(long)]
        torque: String,
        /// The velocity column (default: central differences of the angle).
        #[arg(long)]
        velocity: Option<String>,
        #[arg(long, default_value = "t")]
        time: String,
        /// K_t [N·m/A] for a current column (the DCX32L of Eq. 4.24).
        #[arg(long, default_value_t = 0.0585)]
        kt: f64,
        /// Below this |velocity| a sample is at rest [rad/s | m/s] (encoder noise).
        #[arg(long, default_value_t = 0.0)]
        at_rest: f64,
    },
    /// Join the tables of a sweep's shards (any order) into one, and draw its figures.
    Merge {
        /// The shards' CSV tables.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// The merged table (CSV; with --parquet also beside it as .parquet).
        #[arg(long)]
        table: PathBuf,
        #[arg(long)]
        parquet: bool,
        #[arg(long)]
        no_plot: bool,
    },
    /// List the scenes with their descriptions.
    List {
        /// The folder to list (default: scenes/).
        dir: Option<PathBuf>,
    },
    /// List the switching laws a scene's `[law] kind` can name, with their keys.
    Laws,
    /// List the plugins besides the laws: the engines a lumped scene's `[engine] kind` can
    /// name and the rig elements `[elements.NAME]` can switch on, with their keys, and the
    /// recordings a run writes.
    Plugins,
}

/// Bad input: the scene, an override or an output path.
pub(crate) const EXIT_INPUT: u8 = 2;
/// The run itself failed (diverged).
pub(crate) const EXIT_RUN: u8 = 1;
/// Stopped by Ctrl-C (SIGINT, 128 + 2); the outputs hold everything up to there.
pub(crate) const EXIT_INTERRUPTED: u8 = 130;
/// A sweep ran, but some of its points were invalid, diverged or failed (their status says).
pub(crate) const EXIT_NOT_OK: u8 = 3;

/// Parses the command line and runs it with `plugins`: the laws scenes may name, the
/// recordings runs write.
pub fn main(plugins: Plugins) -> ExitCode {
    // A closed pipe (`fours list | head -1`) ends the program as it ends other Unix tools,
    // by SIGPIPE, not by a panic in println!.
    #[cfg(unix)]
    // SAFETY: set once at start, before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    dispatch(Cli::parse(), plugins)
}

/// A command run by another program on its own thread (the Python package): its interrupt in
/// place of the Ctrl-C handler, its error messages kept in place of written to stderr.
struct Embedded {
    interrupt: Interrupt,
    errors: Vec<String>,
}

thread_local! {
    static EMBEDDED: std::cell::RefCell<Option<Embedded>> = const { std::cell::RefCell::new(None) };
}

/// Runs the command line `args` (the program's name left out) on this thread as `fours`
/// would, `interrupt` in place of Ctrl-C: its exit code and its error messages.
pub fn run_embedded(args: &[String], plugins: Plugins, interrupt: Interrupt) -> (u8, Vec<String>) {
    let words = std::iter::once("fours".to_string()).chain(args.iter().cloned());
    let cli = match Cli::try_parse_from(words) {
        Ok(c) => c,
        Err(e) => return (e.exit_code() as u8, vec![e.render().to_string()]),
    };
    EMBEDDED.with(|e| {
        *e.borrow_mut() = Some(Embedded {
            interrupt,
            errors: vec![],
        })
    });
    let code = dispatch(cli, plugins);
    let errors = EMBEDDED
        .with(|e| e.borrow_mut().take())
        .map_or(vec![], |e| e.errors);
    let code = (0..=u8::MAX)
        .find(|n| ExitCode::from(*n) == code)
        .unwrap_or(1);
    (code, errors)
}

fn dispatch(cli: Cli, plugins: Plugins) -> ExitCode {
    let command = cli.command.unwrap_or_else(|| Command::Run {
        scene: crate::scenes_dir().join(crate::DEFAULT_SCENE),
        set: vec![],
        csv: None,
        plot: false,
        out: PathBuf::from("recordings"),
        no_record: false,
        viewer: None,
        force: false,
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
            force,
        } => run::run(
            &scene, &set, csv, plot, out, !no_record, viewer, force, &plugins,
        ),
        Command::Compare {
            scene,
            measured,
            against,
            set,
            out,
            no_record,
            no_plot,
        } => run::compare(
            &scene,
            run::Against::of(measured, against),
            set,
            &out,
            !no_record,
            !no_plot,
            &plugins,
        ),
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
            let rotational = rotational || crate::plot::mcap_is_rotational(&csv);
            match run::plot(&csv, &out, &title, rotational) {
                Ok(()) => ExitCode::SUCCESS,
                Err(code) => code,
            }
        }
        Command::Sweep {
            scenes,
            variant,
            samples,
            seed,
            dist,
            vary,
            metric,
            set,
            shard,
            jobs,
            out,
            name,
            parquet,
            no_plot,
            force,
            cluster,
        } => study::sweep(
            &scenes,
            study::Design {
                variants: &variant,
                vary: &vary,
                samples,
                seed,
                dists: &dist,
            },
            &metric,
            set,
            shard,
            jobs,
            &out,
            name,
            parquet,
            no_plot,
            force,
            cluster,
            &plugins,
        ),
        Command::Solve {
            scenes,
            args,
            out,
            name,
        } => study::solve(&scenes, args, &out, name, &plugins),
        Command::Fit {
            scene,
            args,
            out,
            name,
        } => study::fit(&scene, args, &out, name, &plugins),
        Command::Identify {
            log,
            angle,
            torque,
            velocity,
            time,
            kt,
            at_rest,
        } => study::identify(
            &log,
            &crate::study::identify::Columns {
                time: &time,
                angle: &angle,
                velocity: velocity.as_deref(),
                torque: &torque,
                kt,
                at_rest,
            },
        ),
        Command::Merge {
            shards,
            table,
            parquet,
            no_plot,
        } => match crate::study::sweep::merge(&shards, &table, parquet) {
            Ok(files) => {
                for f in files {
                    println!("table      {}", f.display());
                }
                study::sweep_figures(&table, no_plot)
            }
            Err(e) => fail(EXIT_INPUT, &e),
        },
        Command::Report {
            study: file,
            out,
            jobs,
            no_record,
        } => study::report(&file, out, jobs, !no_record, &plugins),
        Command::Repair { files } => run::repair(&files),
        Command::Check { scene, set } => lists::check(&scene, &set, &plugins),
        Command::List { dir } => lists::list(dir, &plugins),
        Command::Laws => lists::laws(&plugins),
        Command::Plugins => lists::plugins(&plugins),
    }
}

pub(crate) fn fail(code: u8, e: &dyn std::fmt::Display) -> ExitCode {
    let kept = EMBEDDED.with(|m| match m.borrow_mut().as_mut() {
        Some(m) => {
            m.errors.push(e.to_string());
            true
        }
        None => false,
    });
    if !kept {
        eprintln!("error: {e}");
    }
    ExitCode::from(code)
}

/// The folder a file is in (empty, i.e. the current one, for a bare file name).
pub(crate) fn folder_of(file: &Path) -> PathBuf {
    file.parent().map(Path::to_path_buf).unwrap_or_default()
}

/// `--measured FILE` as the override of the scene's `[measured] file`: the scene reads its
/// log relative to itself, so the one given on the command line goes in absolute.
pub(crate) fn measured_override(log: &Path) -> String {
    let log = std::env::current_dir().map_or(log.to_path_buf(), |d| d.join(log));
    let text = toml_edit::Value::from(log.to_string_lossy().into_owned());
    format!("measured.file={text}")
}

/// `--name NAME` names a file in the output folder: a file name, not a path.
fn file_name(name: &str) -> Result<(), String> {
    let mut parts = Path::new(name).components();
    match (parts.next(), parts.next()) {
        (Some(std::path::Component::Normal(_)), None) => Ok(()),
        _ => Err(format!(
            "--name {name}: a file name is needed, not a path (no `/`, `.` or `..`)"
        )),
    }
}

/// The interrupt that Ctrl-C triggers: the one handler of the program, installed by the
/// commands that stop cleanly on it (run, sweep, solve).
fn interrupt_on_ctrl_c() -> Interrupt {
    if let Some(given) = EMBEDDED.with(|m| m.borrow().as_ref().map(|m| m.interrupt.clone())) {
        return given;
    }
    let interrupt = Interrupt::default();
    let flag = interrupt.clone();
    let _ = ctrlc::set_handler(move || flag.trigger());
    interrupt
}
