//! The `fours` command line: run, check, list, sweep, solve and plot scenes. A plugin crate's binary
//! is this CLI with its plugins added: `fours::cli::main(Plugins::builtin().with_law(MyLaw))`.

use crate as fours;
use crate::Plugins;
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
    },
    /// Find the values of scene keys at which metrics take target values (the inverse of a
    /// sweep), by Levenberg–Marquardt; every run goes into a table.
    Solve {
        /// The scene file(s), the free keys set in every one; or one solve file
        /// (scenes/solves/), whose keys the options below extend.
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        #[command(flatten)]
        args: SolveArgs,
        /// The folder for the table of runs.
        #[arg(long, default_value = "recordings/solves")]
        out: PathBuf,
        /// The table's name (default: the file stem of the solve file or the first scene).
        #[arg(long)]
        name: Option<String>,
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
const EXIT_INPUT: u8 = 2;
/// The run itself failed (diverged).
const EXIT_RUN: u8 = 1;

/// Parses the command line and runs it with `plugins`: the laws scenes may name, the
/// recordings runs write.
pub fn main(plugins: Plugins) -> ExitCode {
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
        } => run(
            &scene,
            &set,
            csv,
            plot,
            (!no_record).then_some(out),
            viewer,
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
            let rotational = rotational || fours::plot::mcap_is_rotational(&csv);
            match plot(&csv, &out, &title, rotational) {
                Ok(()) => ExitCode::SUCCESS,
                Err(code) => code,
            }
        }
        Command::Sweep {
            scenes,
            vary,
            metric,
            set,
            shard,
            jobs,
            out,
            name,
            parquet,
            no_plot,
        } => sweep(
            &scenes, &vary, &metric, set, shard, jobs, &out, name, parquet, no_plot, &plugins,
        ),
        Command::Solve {
            scenes,
            args,
            out,
            name,
        } => solve(&scenes, args, &out, name, &plugins),
        Command::Merge {
            shards,
            table,
            parquet,
            no_plot,
        } => match fours::sweep::merge(&shards, &table, parquet) {
            Ok(files) => {
                for f in files {
                    println!("table      {}", f.display());
                }
                if no_plot {
                    ExitCode::SUCCESS
                } else {
                    sweep_figures(&table)
                }
            }
            Err(e) => fail(EXIT_INPUT, &e),
        },
        Command::Check { scene, set } => match scene::load(&scene, &set, &plugins) {
            Ok(s) => {
                for w in &s.warnings {
                    eprintln!("warning: {}: {w}", scene.display());
                }
                println!("ok: {}: {}", scene.display(), s.scene.description);
                ExitCode::SUCCESS
            }
            Err(e) => fail(EXIT_INPUT, &e),
        },
        Command::List { dir } => {
            let dir = dir.unwrap_or_else(fours::scenes_dir);
            let mut bad = false;
            for (path, d) in scene::list(&dir, &plugins) {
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
        Command::Laws => {
            for law in plugins.laws.iter() {
                println!("{:<12} {}", law.name(), law.summary());
                print_keys(law.keys());
            }
            // The PSSS's laws belong to its plant (Sec. 6.3.1).
            println!(
                "{:<12} PSSS open loop: k - dk until t_close, then k (plant kind psss)",
                "psss_open"
            );
            println!("  {:<10} optional  when the switch closes [s], >= 0 (default: tau of the versine base)", "t_close");
            println!(
                "{:<12} PSSS closed loop, Eq. 2.4 on z = x1 - x0 (plant kind psss)",
                "psss_closed"
            );
            ExitCode::SUCCESS
        }
        Command::Plugins => {
            let others = if plugins.engines.is_empty() {
                "; a plugin crate's binary adds others"
            } else {
                ""
            };
            println!("engines      exact (built in){others}");
            for e in &plugins.engines {
                println!("{:<12} {}", e.name(), e.summary());
                print_keys(e.keys());
            }
            if plugins.elements.is_empty() {
                println!(
                    "elements     none beyond the rig's own; a plugin crate's binary adds them"
                );
            }
            for e in &plugins.elements {
                println!("{:<12} {}", e.name(), e.summary());
                print_keys(e.keys());
            }
            let names: Vec<&str> = plugins.recorders.iter().map(|r| r.name()).collect();
            println!("recordings   {}", names.join(", "));
            ExitCode::SUCCESS
        }
    }
}

fn print_keys(keys: &[fours::keys::Key]) {
    for k in keys {
        let need = if k.required { "required" } else { "optional" };
        println!("  {:<10} {need:<9} {}", k.name, k.doc);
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
    plugins: &Plugins,
) -> ExitCode {
    let loaded = match scene::load(path, set, plugins) {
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
        recorders: plugins.recorders.clone(),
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

#[allow(clippy::too_many_arguments)]
fn sweep(
    scenes: &[PathBuf],
    vary: &[String],
    metric: &[String],
    set: Vec<String>,
    shard: Option<String>,
    jobs: Option<usize>,
    out: &Path,
    name: Option<String>,
    parquet: bool,
    no_plot: bool,
    plugins: &Plugins,
) -> ExitCode {
    use fours::sweep::{Shard, Sweep, SweepFile, Vary, PARQUET_FROM};
    if metric.iter().any(|m| m == "help") {
        for (n, d) in fours::metrics::METRICS {
            println!("{n:<18} {d}");
        }
        return ExitCode::SUCCESS;
    }
    // A sweep file gives the scenes and the first keys; the command line adds to them.
    let text = match scenes {
        [one] => std::fs::read_to_string(one).unwrap_or_default(),
        _ => String::new(),
    };
    let (scenes, vary, metric, set, name) = if SweepFile::is_sweep(&text) {
        let f = match SweepFile::load(&scenes[0]) {
            Ok(f) => f,
            Err(e) => return fail(EXIT_INPUT, &e),
        };
        let s = f.sweep;
        (
            s.scenes,
            [s.vary, vary.to_vec()].concat(),
            [s.metrics, metric.to_vec()].concat(),
            [s.set, set].concat(),
            name.or_else(|| {
                scenes[0]
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
            }),
        )
    } else {
        (scenes.to_vec(), vary.to_vec(), metric.to_vec(), set, name)
    };
    if vary.is_empty() {
        return fail(
            EXIT_INPUT,
            &"give at least one --vary key=start:stop:count[:log] (or a sweep file)",
        );
    }
    let (scenes, vary, metric) = (&scenes[..], &vary[..], &metric[..]);
    let prepared = (|| {
        let vary = vary
            .iter()
            .map(|v| Vary::parse(v))
            .collect::<Result<Vec<_>, _>>()?;
        let shard = shard.as_deref().map(Shard::parse).transpose()?;
        Ok::<_, fours::sweep::SweepError>((Sweep::new(scenes, set, vary, metric, plugins)?, shard))
    })();
    let (sweep, shard) = match prepared {
        Ok(p) => p,
        Err(e) => return fail(EXIT_INPUT, &e),
    };
    let jobs = jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let len = sweep.len();
    let range = shard.map_or(0..len, |s| s.range(len));
    let name = name.unwrap_or_else(|| match scenes {
        [one] => one
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "sweep".into()),
        _ => "sweep".into(),
    });
    let table = out.join(match shard {
        Some(s) => format!("{name}.shard-{}-of-{}.csv", s.index, s.count),
        None => format!("{name}.csv"),
    });
    let _ = ctrlc::set_handler(|| {
        runner::INTERRUPTED.store(true, std::sync::atomic::Ordering::Relaxed)
    });
    let report = match fours::sweep::execute(
        &sweep,
        range.clone(),
        jobs,
        &table,
        parquet || len >= PARQUET_FROM,
        true,
    ) {
        Ok(r) => r,
        Err(e) => return fail(EXIT_INPUT, &e),
    };
    println!(
        "sweep      runs {}…{} of {len} ({} keys, {} metrics) on {jobs} threads in {:.3} s ({:.3} ms a run)",
        range.start,
        range.end.saturating_sub(1),
        sweep.vary.len(),
        sweep.metrics.len(),
        report.wall_seconds,
        1e3 * report.wall_seconds / report.runs.max(1) as f64
    );
    for f in &report.files {
        println!("table      {}", f.display());
    }
    if report.not_ok > 0 {
        println!(
            "status     {} runs did not end ok (see the status column)",
            report.not_ok
        );
    }
    if report.interrupted {
        println!(
            "interrupted after {} runs; the table holds every finished run",
            report.runs
        );
        return ExitCode::from(EXIT_RUN);
    }
    if no_plot || shard.is_some() {
        return ExitCode::SUCCESS;
    }
    sweep_figures(&table)
}

/// `fours solve`'s arguments that a solve file can also give.
#[derive(clap::Args)]
struct SolveArgs {
    /// A key to solve for and the value to start from, e.g. plant.coulomb1=0.0087
    /// (repeatable).
    #[arg(long = "free", value_name = "KEY=GUESS")]
    free: Vec<String>,
    /// A metric and its target, e.g. coulomb_lines=0.0087; with several scenes, prefix
    /// the scene's file stem: table-4.2-free-decay-subsystem-1:x1_rms=0.12 (repeatable;
    /// at least one per free key, more make it a least-squares fit).
    #[arg(long = "target", value_name = "[SCENE:]METRIC=VALUE")]
    target: Vec<String>,
    /// Override a key in every run (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// A target is met at this relative error (absolute for a target of 0) [default: 1e-6].
    #[arg(long)]
    tol: Option<f64>,
    /// The Jacobian's difference step, relative to each key's value (at least this share of
    /// 1 % of its guess); larger for a metric that moves in steps, like the rig's lock_delay
    /// [default: 1e-4].
    #[arg(long)]
    step: Option<f64>,
    /// Stop after this many runs [default: 200].
    #[arg(long)]
    max_runs: Option<usize>,
    /// Threads (default: every core).
    #[arg(long)]
    jobs: Option<usize>,
}

fn solve(
    scenes: &[PathBuf],
    args: SolveArgs,
    out: &Path,
    name: Option<String>,
    plugins: &Plugins,
) -> ExitCode {
    use fours::solve::{Free, Solve, SolveFile, SolveOptions, Target};
    // A solve file gives the scenes, keys and targets; the command line adds to them.
    let text = match scenes {
        [one] => std::fs::read_to_string(one).unwrap_or_default(),
        _ => String::new(),
    };
    let name = name.unwrap_or_else(|| {
        scenes[0]
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "solve".into())
    });
    let scenes_arg0 = scenes[0].clone();
    let (scenes, free, target, set, file) = if SolveFile::is_solve(&text) {
        let f = match SolveFile::load(&scenes[0]) {
            Ok(f) => f.solve,
            Err(e) => return fail(EXIT_INPUT, &e),
        };
        (
            f.scenes.clone(),
            [f.free.clone(), args.free].concat(),
            [f.targets.clone(), args.target].concat(),
            [f.set.clone(), args.set].concat(),
            Some(f),
        )
    } else {
        (scenes.to_vec(), args.free, args.target, args.set, None)
    };
    let defaults = SolveOptions::default();
    let opts = SolveOptions {
        tol: args
            .tol
            .or(file.as_ref().and_then(|f| f.tol))
            .unwrap_or(defaults.tol),
        step: args
            .step
            .or(file.as_ref().and_then(|f| f.step))
            .unwrap_or(defaults.step),
        max_runs: args
            .max_runs
            .or(file.as_ref().and_then(|f| f.max_runs))
            .unwrap_or(defaults.max_runs),
        jobs: args.jobs.unwrap_or(defaults.jobs).max(1),
    };
    if !(opts.tol > 0.0 && opts.step > 0.0 && opts.step < 1.0 && opts.max_runs > 0) {
        return fail(
            EXIT_INPUT,
            &format!(
                "--tol {}, --step {}, --max-runs {}: allowed tol > 0, 0 < step < 1, max-runs >= 1",
                opts.tol, opts.step, opts.max_runs
            ),
        );
    }
    if let (Some(_), true) = (&file, free.is_empty() || target.is_empty()) {
        return fail(
            EXIT_INPUT,
            &format!(
                "{}: solve.free and solve.targets (with --free and --target) give no {}",
                scenes_arg0.display(),
                if free.is_empty() {
                    "free key"
                } else {
                    "target"
                }
            ),
        );
    }
    let prepared = (|| {
        let free = free
            .iter()
            .map(|f| Free::parse(f))
            .collect::<Result<Vec<_>, _>>()?;
        let target = target
            .iter()
            .map(|t| Target::parse(t))
            .collect::<Result<Vec<_>, _>>()?;
        Solve::new(&scenes, set, free, target, plugins)
    })();
    let problem = match prepared {
        Ok(p) => p,
        Err(e) => return fail(EXIT_INPUT, &e),
    };
    let table = out.join(format!("{name}.csv"));
    let _ = ctrlc::set_handler(|| {
        runner::INTERRUPTED.store(true, std::sync::atomic::Ordering::Relaxed)
    });
    let s = match problem.run(&opts, &table) {
        Ok(s) => s,
        Err(e) => return fail(EXIT_RUN, &e),
    };
    let count = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    println!(
        "solve      {}, {}: {} after {} in {:.3} s",
        count(problem.free.len(), "key"),
        count(problem.targets.len(), "target"),
        s.termination,
        count(s.runs, "run"),
        s.wall_seconds
    );
    for (f, v) in problem.free.iter().zip(&s.values) {
        let head = if s.met { "solved" } else { "best" };
        println!("{head:<10} {} = {v:.6e} (guess {})", f.key, f.guess);
    }
    for ((t, g), e) in problem.targets.iter().zip(&s.got).zip(&s.errors) {
        let label = match &t.scene {
            Some(sc) => format!("{sc}:{}", t.metric),
            None => t.metric.to_string(),
        };
        println!(
            "target     {label} = {g:.6e} (target {}, error {e:+.2e}{})",
            t.value,
            if e.abs() <= opts.tol { "" } else { ", not met" }
        );
    }
    println!(
        "set        {}",
        problem
            .free
            .iter()
            .zip(&s.values)
            .map(|(f, v)| format!("--set {}={v:?}", f.key))
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!("table      {}", table.display());
    if s.interrupted {
        println!("interrupted; the table holds every finished run");
        ExitCode::from(EXIT_RUN)
    } else if s.met {
        ExitCode::SUCCESS
    } else {
        eprintln!(
            "error: the targets are not all met to {} (the best point found is above)",
            opts.tol
        );
        ExitCode::from(EXIT_RUN)
    }
}

/// Draws a sweep table's figures and lists them.
fn sweep_figures(table: &Path) -> ExitCode {
    match fours::sweep_plot::plot_table(table, &folder_of(table)) {
        Ok(files) if files.is_empty() => {
            println!("figures    none (figures are drawn for one or two varied keys)");
            ExitCode::SUCCESS
        }
        Ok(files) => {
            for f in files {
                println!("figure     {}", f.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => fail(EXIT_INPUT, &e),
    }
}
