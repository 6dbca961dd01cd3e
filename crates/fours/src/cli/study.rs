//! `fours sweep`, `fours merge` and `fours solve`: many runs into one table.

use super::{
    fail, file_name, folder_of, interrupt_on_ctrl_c, EXIT_INPUT, EXIT_INTERRUPTED, EXIT_NOT_OK,
    EXIT_RUN,
};
use crate::input::{Dist, Free, Shard, SolveFile, SpecError, SweepFile, Target, Variant, Vary};
use crate::plot;
use crate::registry::{Plugins, METRICS};
use crate::study::cluster::{self, ClusterJob, Kubernetes, Slurm};
use crate::study::draws::{self, Draws};
use crate::study::fit::Fit;
use crate::study::solve::{Solve, SolveError, SolveOptions};
use crate::study::sweep::{self, Sweep, SweepError, PARQUET_FROM};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[allow(clippy::too_many_arguments)]
/// What a sweep's grid is made of, as the command line gives it.
pub(super) struct Design<'a> {
    pub variants: &'a [String],
    pub vary: &'a [String],
    pub samples: Option<u64>,
    pub seed: u64,
    pub dists: &'a [String],
}

pub(super) fn sweep(
    scenes: &[PathBuf],
    design: Design,
    metric: &[String],
    set: Vec<String>,
    shard: Option<String>,
    jobs: Option<usize>,
    out: &Path,
    name: Option<String>,
    parquet: bool,
    no_plot: bool,
    force: bool,
    cluster: ClusterArgs,
    plugins: &Plugins,
) -> ExitCode {
    if metric.iter().any(|m| m == "help") {
        for (n, d) in METRICS {
            println!("{n:<18} {d}");
        }
        return ExitCode::SUCCESS;
    }
    // A cluster's tasks repeat the command line as given, the sweep file still read by each.
    let task_args = {
        let mut a: Vec<String> = scenes.iter().map(|p| p.display().to_string()).collect();
        let mut opt = |flag: &str, values: &[String]| {
            for v in values {
                a.extend([flag.to_string(), v.clone()]);
            }
        };
        opt("--vary", design.vary);
        opt("--variant", design.variants);
        opt("--dist", design.dists);
        opt("--metric", metric);
        opt("--set", &set);
        if let Some(n) = design.samples {
            a.extend(["--samples".into(), n.to_string()]);
        }
        if design.seed != 1 {
            a.extend(["--seed".into(), design.seed.to_string()]);
        }
        if parquet {
            a.push("--parquet".into());
        }
        if force {
            a.push("--force".into());
        }
        a
    };
    // A sweep file gives the scenes and the first keys; the command line adds to them.
    let text = match scenes {
        [one] => crate::input::read_text(one).unwrap_or_default(),
        _ => String::new(),
    };
    let Design {
        variants,
        vary,
        mut samples,
        mut seed,
        dists,
    } = design;
    let mut dists = dists.to_vec();
    let mut file_variants = vec![];
    let (scenes, vary, metric, set, name) = if SweepFile::is_sweep(&text) {
        let f = match SweepFile::load(&scenes[0]) {
            Ok(f) => f,
            Err(e) => return fail(EXIT_INPUT, &e),
        };
        file_variants = f.sweep.variants().expect("checked by SweepFile::load");
        samples = samples.or(f.sweep.samples);
        seed = f.sweep.seed.unwrap_or(seed);
        dists = [f.sweep.dists.clone(), dists].concat();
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
    if vary.is_empty() && samples.is_none() {
        // A file that is no sweep file says what is wrong with it as a scene (it may not
        // exist, or not parse) before the sweep asks for keys to vary.
        if let [one] = &scenes[..] {
            if let Err(e) = crate::setup::load(one, &set, plugins) {
                return fail(EXIT_INPUT, &e);
            }
        }
        return fail(
            EXIT_INPUT,
            &"give at least one --vary key=start:stop:count[:log], or --samples N with --dist keys (or a sweep file)",
        );
    }
    let (scenes, vary, metric) = (&scenes[..], &vary[..], &metric[..]);
    let interrupt = interrupt_on_ctrl_c();
    let prepared = (|| {
        let vary = vary
            .iter()
            .map(|v| Vary::parse(v).map_err(SweepError::from))
            .collect::<Result<Vec<_>, _>>()?;
        let shard = shard.as_deref().map(Shard::parse).transpose()?;
        let mut all_variants = file_variants;
        for v in variants {
            all_variants.push(Variant::parse(v)?);
        }
        let dists = dists
            .iter()
            .map(|d| Dist::parse(d))
            .collect::<Result<Vec<_>, _>>()?;
        let draws = match (samples, dists.is_empty()) {
            (None, true) => None,
            (None, false) => {
                return Err(SpecError::new("--dist", &dists[0].key, "give --samples N: how many points to draw").into())
            }
            (Some(_), true) => {
                return Err(SpecError::new("--samples", "", "give the keys to draw with --dist key=normal:mean:sd (or uniform:lo:hi, lognormal:median:factor)").into())
            }
            (Some(n), false) if n < 1 || n > draws::MAX_DRAWS => {
                return Err(SpecError::new("--samples", &n.to_string(), format!("draw 1 to {} points", draws::MAX_DRAWS)).into())
            }
            (Some(n), false) => Some((n, dists)),
        };
        // The grid's size from the counts, before any value or row is made.
        let variants_count = all_variants.len() as u128 + u128::from(!all_variants.is_empty());
        let draws_count = draws.as_ref().map_or(1, |(n, _)| *n as u128);
        let runs = vary.iter().fold(
            scenes.len() as u128 * variants_count.max(1) * draws_count,
            |n, v| n.saturating_mul(v.values.len() as u128),
        );
        if runs > sweep::MAX_RUNS as u128 && !force {
            return Err(SweepError::Spec(SpecError::new(
                "--vary",
                &vary
                    .iter()
                    .map(|v| v.key.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                format!(
                    "the grid has {runs} runs, above {}: give --force to run it",
                    sweep::MAX_RUNS
                ),
            )));
        }
        Ok::<_, SweepError>((
            Sweep::new(
                scenes,
                set,
                all_variants,
                vary,
                draws.map(|(n, d)| Draws::new(n, seed, d)),
                metric,
                plugins,
                &interrupt,
            )?,
            shard,
        ))
    })();
    let (sweep, shard) = match prepared {
        Ok(p) => p,
        Err(e) => return fail(EXIT_INPUT, &e),
    };
    let jobs_given = jobs;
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
    if let Err(e) = file_name(&name) {
        return fail(EXIT_INPUT, &e);
    }
    if cluster.slurm.is_some() || cluster.kubernetes.is_some() {
        let job = ClusterJob {
            args: [task_args, vec!["--name".into(), name.clone()]].concat(),
            name,
            shards: 0,
            cpus: jobs_given.unwrap_or(1).max(1),
            merge_options: vec![],
        };
        return match write_cluster_jobs(&cluster, job, out, len, parquet, no_plot) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => fail(EXIT_INPUT, &e),
        };
    }
    let table = out.join(match shard {
        Some(s) => format!("{name}.shard-{}-of-{}.csv", s.index, s.count),
        None => format!("{name}.csv"),
    });
    let report = match sweep::execute(
        &sweep,
        shard,
        jobs,
        &table,
        parquet || len >= PARQUET_FROM,
        true,
    ) {
        Ok(r) => r,
        Err(e) => return fail(EXIT_INPUT, &e),
    };
    let variants = match sweep.variants() {
        [_] => String::new(),
        v => format!("{} variants, ", v.len()),
    };
    println!(
        "sweep      runs {}…{} of {len} ({variants}{} keys, {} metrics) on {jobs} threads in {:.3} s ({:.3} ms a run)",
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
            "interrupted after {} runs; the table holds every run that started",
            report.runs
        );
        return ExitCode::from(EXIT_INTERRUPTED);
    }
    let figures = if shard.is_some() {
        ExitCode::SUCCESS
    } else {
        sweep_figures(&table, no_plot)
    };
    if report.not_ok > 0 && figures == ExitCode::SUCCESS {
        ExitCode::from(EXIT_NOT_OK)
    } else {
        figures
    }
}

/// `fours sweep`'s cluster options: the job scripts of a sharded sweep, instead of its runs.
#[derive(clap::Args)]
#[command(next_help_heading = "Cluster (writes job files, runs nothing)")]
pub(super) struct ClusterArgs {
    /// Write <out>/<name>.slurm.sh, a Slurm job array of N shards (each `--jobs` threads,
    /// default 1) whose task 0 submits the `fours merge` to run after it, and print the
    /// `sbatch` command. <out> must be on a file system every node sees.
    #[arg(long, value_name = "N", conflicts_with_all = ["shard", "kubernetes"])]
    pub slurm: Option<u64>,
    /// The Slurm partition (default: the cluster's).
    #[arg(long, value_name = "P", requires = "slurm")]
    pub partition: Option<String>,
    /// Slurm's time limit per task: minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS.
    #[arg(long, value_name = "T", requires = "slurm")]
    pub time: Option<String>,
    /// Write <out>/<name>.k8s.yaml, a Kubernetes indexed Job of N shards, and
    /// <out>/<name>.merge.k8s.yaml, the merge Job to apply once it has completed, and print
    /// the kubectl commands.
    #[arg(long, value_name = "N", conflicts_with = "shard")]
    pub kubernetes: Option<u64>,
    /// The container image with `fours` on its PATH and the scene files.
    #[arg(long, value_name = "IMAGE", requires = "kubernetes", default_value = concat!("fours:", env!("CARGO_PKG_VERSION")))]
    pub image: String,
    /// The folder in the image that the scene paths are relative to.
    #[arg(
        long,
        value_name = "DIR",
        requires = "kubernetes",
        default_value = "/fours"
    )]
    pub workdir: String,
    /// The PersistentVolumeClaim the shards and the table go to, mounted at /out (default:
    /// <name>-out).
    #[arg(long, value_name = "NAME", requires = "kubernetes")]
    pub claim: Option<String>,
}

/// Writes the cluster's job files for a sweep of `len` runs and prints how to submit them.
fn write_cluster_jobs(
    c: &ClusterArgs,
    mut job: ClusterJob,
    out: &Path,
    len: u64,
    parquet: bool,
    no_plot: bool,
) -> Result<(), SpecError> {
    let (flag, n, most) = match (c.slurm, c.kubernetes) {
        (Some(n), _) => ("--slurm", n, len.min(cluster::MAX_SLURM_TASKS)),
        (_, Some(n)) => ("--kubernetes", n, len),
        _ => unreachable!("called for --slurm or --kubernetes"),
    };
    if n < 1 || n > most {
        return Err(SpecError::new(
            flag,
            &n.to_string(),
            format!("give 1 to {most} shards for the grid's {len} runs"),
        ));
    }
    job.shards = n;
    if parquet {
        job.merge_options.push("--parquet".into());
    }
    if no_plot {
        job.merge_options.push("--no-plot".into());
    }
    let io = |e: std::io::Error, p: &Path| {
        SpecError::new(
            "--out",
            &p.display().to_string(),
            format!("cannot write the job files: {e}"),
        )
    };
    std::fs::create_dir_all(out).map_err(|e| io(e, out))?;
    let abs = out.canonicalize().map_err(|e| io(e, out))?;
    let runs = match (len / n, len.div_ceil(n)) {
        (a, b) if a == b => format!("{a}"),
        (a, b) => format!("{a}…{b}"),
    };
    let per = format!(
        "{} tasks of {runs} runs, {} thread{} each",
        n,
        job.cpus,
        if job.cpus == 1 { "" } else { "s" }
    );
    if c.slurm.is_some() {
        let here = std::env::current_dir().map_err(|e| io(e, Path::new(".")))?;
        for (key, v) in [("--out", &abs), ("the current folder", &here)] {
            if v.to_string_lossy().contains(char::is_whitespace) {
                return Err(SpecError::new(
                    key,
                    &v.display().to_string(),
                    "Slurm's #SBATCH lines take no blanks: use a path without them",
                ));
            }
        }
        if let Some(t) = &c.time {
            let ok = !t.is_empty()
                && t.chars()
                    .all(|ch| ch.is_ascii_digit() || ch == ':' || ch == '-');
            if !ok {
                return Err(SpecError::new(
                    "--time",
                    t,
                    "minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS",
                ));
            }
        }
        if let Some(p) = &c.partition {
            let ok = !p.is_empty()
                && p.chars()
                    .all(|ch| ch.is_ascii_alphanumeric() || "-_.,".contains(ch));
            if !ok {
                return Err(SpecError::new(
                    "--partition",
                    p,
                    "a partition's name: letters, digits, '-', '_', '.' (',' between several)",
                ));
            }
        }
        let slurm = Slurm {
            program: std::env::current_exe()
                .and_then(|p| p.canonicalize())
                .unwrap_or_else(|_| PathBuf::from("fours")),
            chdir: here,
            out: abs.clone(),
            partition: c.partition.clone(),
            time: c.time.clone(),
        };
        let file = abs.join(format!("{}.slurm.sh", job.name));
        std::fs::write(&file, job.slurm_script(&slurm)).map_err(|e| io(e, &file))?;
        println!("slurm      {} ({per})", file.display());
        println!(
            "submit     sbatch {}",
            cluster::quote(&file.display().to_string())
        );
        println!(
            "merged     {} (by the job {}-merge, once every task has ended well)",
            abs.join(format!("{}.csv", job.name)).display(),
            job.name
        );
    } else {
        let k = Kubernetes {
            image: c.image.clone(),
            workdir: c.workdir.clone(),
            claim: c
                .claim
                .clone()
                .unwrap_or_else(|| cluster::k8s_name(&format!("{}-out", job.name))),
        };
        let (sweep, merge) = job.kubernetes_jobs(&k);
        let files = [
            (out.join(format!("{}.k8s.yaml", job.name)), sweep),
            (out.join(format!("{}.merge.k8s.yaml", job.name)), merge),
        ];
        for (f, text) in &files {
            std::fs::write(f, text).map_err(|e| io(e, f))?;
        }
        println!("kubernetes {} ({per})", files[0].0.display());
        println!("kubernetes {} (the merge)", files[1].0.display());
        let name = cluster::k8s_name(&job.name);
        println!(
            "submit     kubectl apply -f {} && kubectl wait --for=condition=complete --timeout=-1s job/{name} && kubectl apply -f {}",
            cluster::quote(&files[0].0.display().to_string()),
            cluster::quote(&files[1].0.display().to_string())
        );
        println!(
            "merged     {}/{}.csv on the claim {}",
            cluster::K8S_OUT,
            job.name,
            k.claim
        );
    }
    Ok(())
}

/// `fours solve`'s arguments that a solve file can also give.
#[derive(clap::Args)]
pub(super) struct SolveArgs {
    /// A key to solve for and the value to start from, e.g. plant.coulomb1=0.0087
    /// (repeatable).
    #[arg(long = "free", value_name = "KEY=GUESS")]
    pub free: Vec<String>,
    /// A metric and its target, e.g. coulomb_lines=0.0087; with several scenes, prefix
    /// the scene's file stem: table-4.2-free-decay-subsystem-1:x1_rms=0.12 (repeatable;
    /// at least one per free key, more make it a least-squares fit).
    #[arg(long = "target", value_name = "[SCENE:]METRIC=VALUE")]
    pub target: Vec<String>,
    /// A target is met at this relative error (absolute for a target of 0) [default: 1e-6].
    #[arg(long)]
    pub tol: Option<f64>,
    #[command(flatten)]
    pub search: SearchArgs,
}

/// The search's arguments, `solve`'s and `fit`'s alike.
#[derive(clap::Args)]
pub(super) struct SearchArgs {
    /// Override a key in every run (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The Jacobian's difference step, relative to each key's value (at least this share of
    /// 1 % of its guess); larger for a metric that moves in steps, like the rig's lock_delay
    /// [default: 1e-4].
    #[arg(long)]
    pub step: Option<f64>,
    /// Stop after this many runs [default: 200].
    #[arg(long)]
    pub max_runs: Option<usize>,
    /// Threads (default: every core).
    #[arg(long)]
    pub jobs: Option<usize>,
}

pub(super) fn solve(
    scenes: &[PathBuf],
    args: SolveArgs,
    out: &Path,
    name: Option<String>,
    plugins: &Plugins,
) -> ExitCode {
    // A solve file gives the scenes, keys and targets; the command line adds to them.
    let text = match scenes {
        [one] => crate::input::read_text(one).unwrap_or_default(),
        _ => String::new(),
    };
    let name = name.unwrap_or_else(|| {
        scenes[0]
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "solve".into())
    });
    if let Err(e) = file_name(&name) {
        return fail(EXIT_INPUT, &e);
    }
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
            [f.set.clone(), args.search.set].concat(),
            Some(f),
        )
    } else {
        (
            scenes.to_vec(),
            args.free,
            args.target,
            args.search.set,
            None,
        )
    };
    let defaults = SolveOptions::default();
    let opts = SolveOptions {
        tol: args
            .tol
            .or(file.as_ref().and_then(|f| f.tol))
            .unwrap_or(defaults.tol),
        step: args
            .search
            .step
            .or(file.as_ref().and_then(|f| f.step))
            .unwrap_or(defaults.step),
        max_runs: args
            .search
            .max_runs
            .or(file.as_ref().and_then(|f| f.max_runs))
            .unwrap_or(defaults.max_runs),
        jobs: args.search.jobs.unwrap_or(defaults.jobs).max(1),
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
    let interrupt = interrupt_on_ctrl_c();
    let prepared = (|| {
        let free = free
            .iter()
            .map(|f| Free::parse(f).map_err(SolveError::from))
            .collect::<Result<Vec<_>, _>>()?;
        let target = target
            .iter()
            .map(|t| Target::parse(t).map_err(SolveError::from))
            .collect::<Result<Vec<_>, _>>()?;
        Solve::new(&scenes, set, free, target, plugins, &interrupt)
    })();
    let problem = match prepared {
        Ok(p) => p,
        Err(e) => return fail(EXIT_INPUT, &e),
    };
    let table = out.join(format!("{name}.csv"));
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

/// `fours fit`'s arguments besides the scene and the outputs.
#[derive(clap::Args)]
pub(super) struct FitArgs {
    /// The log (CSV), instead of the scene's `[measured] file`.
    #[arg(long)]
    pub measured: Option<PathBuf>,
    /// key=guess[:min:max], e.g. plant.k1=0.15:0.1:0.2 (repeatable).
    #[arg(long = "free", value_name = "KEY=GUESS[:MIN:MAX]", required = true)]
    pub free: Vec<String>,
    /// A signal to fit (repeatable; default: every one the log maps).
    #[arg(long = "signal", value_name = "NAME")]
    pub signal: Vec<String>,
    /// A signal's weight, e.g. x1=2 (repeatable; default 1).
    #[arg(long = "weight", value_name = "SIGNAL=W")]
    pub weight: Vec<String>,
    #[command(flatten)]
    pub search: SearchArgs,
}

pub(super) fn fit(
    scene: &Path,
    args: FitArgs,
    out: &Path,
    name: Option<String>,
    plugins: &Plugins,
) -> ExitCode {
    let name = name.unwrap_or_else(|| {
        scene
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "fit".into())
    });
    if let Err(e) = file_name(&name) {
        return fail(EXIT_INPUT, &e);
    }
    let defaults = SolveOptions::default();
    let opts = SolveOptions {
        tol: defaults.tol,
        step: args.search.step.unwrap_or(defaults.step),
        max_runs: args.search.max_runs.unwrap_or(defaults.max_runs),
        jobs: args.search.jobs.unwrap_or(defaults.jobs).max(1),
    };
    if !(opts.step > 0.0 && opts.step < 1.0 && opts.max_runs > 0) {
        return fail(
            EXIT_INPUT,
            &format!(
                "--step {}, --max-runs {}: allowed 0 < step < 1, max-runs >= 1",
                opts.step, opts.max_runs
            ),
        );
    }
    let mut set = args.search.set;
    set.extend(args.measured.as_deref().map(super::measured_override));
    let interrupt = interrupt_on_ctrl_c();
    let prepared = (|| {
        let free = args
            .free
            .iter()
            .map(|f| Free::parse(f).map_err(SolveError::from))
            .collect::<Result<Vec<_>, _>>()?;
        let weights = args
            .weight
            .iter()
            .map(|w| {
                let bad = || SpecError::new("--weight", w, "write signal=weight, e.g. x1=2");
                let (s, v) = w.split_once('=').ok_or_else(bad)?;
                let v: f64 = v.trim().parse().map_err(|_| bad())?;
                Ok((s.trim().to_string(), v))
            })
            .collect::<Result<Vec<_>, SolveError>>()?;
        Fit::new(scene, set, free, args.signal, weights, plugins, &interrupt)
    })();
    let fit = match prepared {
        Ok(f) => f,
        Err(e) => return fail(EXIT_INPUT, &e),
    };
    let table = out.join(format!("{name}.csv"));
    let f = match fit.run(&opts, &table) {
        Ok(f) => f,
        Err(e) => return fail(EXIT_RUN, &e),
    };
    let s = &f.solution;
    let count = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    println!(
        "fit        {} to {} ({} residuals): {} after {} in {:.3} s",
        count(fit.free().len(), "key"),
        fit.signals().join(", "),
        f.residuals,
        s.termination,
        count(s.runs, "run"),
        s.wall_seconds
    );
    for ((k, v), se) in fit.free().iter().zip(&s.values).zip(&f.standard_errors) {
        println!(
            "estimate   {} = {v:.6e} ± {se:.2e} (relative {:.1e}; guess {})",
            k.key,
            se / v.abs(),
            k.guess
        );
    }
    if fit.free().len() > 1 {
        println!("correlation");
        for (j, k) in fit.free().iter().enumerate() {
            let row: Vec<String> = (0..fit.free().len())
                .map(|i| format!("{:>7.3}", f.correlation[(j, i)]))
                .collect();
            println!("  {:<28} {}", k.key, row.join(" "));
        }
    }
    for ((sig, b), a) in fit.signals().iter().zip(&f.fit_before).zip(&f.fit_after) {
        println!("fit_{sig:<6} {b:.3} % at the guesses, {a:.3} % fitted");
    }
    println!("sigma^2    {:.3e} (residual variance)", f.residual_variance);
    for (key, why) in f.unidentified(fit.free()) {
        println!("warning    {key} is not determined by the signals fitted: {why}");
    }
    println!(
        "set        {}",
        fit.free()
            .iter()
            .zip(&s.values)
            .map(|(f, v)| format!("--set {}={v:?}", f.key))
            .collect::<Vec<_>>()
            .join(" ")
    );
    let scene_out = out.join(format!("{name}.fitted.toml"));
    match fit.write_scene(&f, &scene_out, &today()) {
        Ok(p) => println!("scene      {}", p.display()),
        Err(e) => return fail(EXIT_INPUT, &e),
    }
    println!("table      {}", table.display());
    if s.interrupted {
        println!("interrupted; the table holds every finished run");
        return ExitCode::from(EXIT_INTERRUPTED);
    }
    ExitCode::SUCCESS
}

/// Today's date, UTC, as YYYY-MM-DD (the civil calendar from days since 1970, H. Hinnant's
/// algorithm).
fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let z = secs.div_euclid(86_400) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

/// A whole sweep table's statistics (for draws: `<table>.stats.csv` and a histogram per
/// metric) and figures, listed; `no_plot` draws none.
pub(super) fn sweep_figures(table: &Path, no_plot: bool) -> ExitCode {
    let dists = match crate::study::stats::summarize(table) {
        Ok(d) => d,
        Err(e) => return fail(EXIT_INPUT, &e),
    };
    if let Some(d) = &dists {
        println!("stats      {}", d.file.display());
    }
    if no_plot {
        return ExitCode::SUCCESS;
    }
    if let Some(d) = dists {
        let stem = table
            .file_stem()
            .map_or("sweep".into(), |s| s.to_string_lossy().into_owned());
        let series: Vec<(&str, &str, &[f64])> = d
            .series
            .iter()
            .map(|s| (s.group.as_str(), s.metric.as_str(), &s.values[..]))
            .collect();
        return match plot::sweep::plot_histograms(&stem, &folder_of(table), &series) {
            Ok(files) => {
                for f in files {
                    println!("figure     {}", f.display());
                }
                ExitCode::SUCCESS
            }
            Err(e) => fail(EXIT_INPUT, &e),
        };
    }
    match plot::sweep::plot_table(table, &folder_of(table)) {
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

/// `fours identify`: Sec. 4.4.1 on a log; bad input exits with 2.
pub(super) fn identify(log: &Path, columns: &crate::study::identify::Columns) -> ExitCode {
    let id = match crate::study::identify::identify(log, columns) {
        Ok(id) => id,
        Err(e) => return fail(EXIT_INPUT, &e),
    };
    for w in &id.warnings {
        println!("warning    {w}");
    }
    println!(
        "log        {}: {} samples, T_s = {:.6e} s",
        log.display(),
        id.samples,
        id.ts
    );
    println!(
        "{}",
        crate::run::identification_note(&id.sweep, id.rotational)
    );
    if id.sweep.lines().is_none() && id.sweep.dynamic().is_none() {
        return fail(
            EXIT_INPUT,
            &format!(
                "{}: identifies nothing (it must move both ways)",
                log.display()
            ),
        );
    }
    ExitCode::SUCCESS
}

/// `fours report`: says the estimate, runs the study and lists what it wrote; exits 3 when
/// some runs did not end ok, 130 on Ctrl-C (the report then covers the parts that ran).
pub(super) fn report(
    file: &Path,
    out: Option<PathBuf>,
    jobs: Option<usize>,
    record: bool,
    plugins: &Plugins,
) -> ExitCode {
    let interrupt = interrupt_on_ctrl_c();
    let out = out.unwrap_or_else(|| {
        let name = file
            .file_stem()
            .map_or("study".into(), |s| s.to_string_lossy().into_owned());
        PathBuf::from("recordings/studies").join(name)
    });
    let recordings = record.then(|| out.join("recordings"));
    let study =
        match crate::study::report::Study::new(file, recordings.as_deref(), plugins, &interrupt) {
            Ok(s) => s,
            Err(e) => return fail(EXIT_INPUT, &e),
        };
    let jobs = jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let e = study.estimate(jobs);
    println!(
        "estimate   {} runs, about {} on {jobs} threads",
        e.runs,
        crate::run::human_seconds(e.seconds)
    );
    if let Err(e) = std::fs::create_dir_all(&out) {
        return fail(EXIT_INPUT, &format!("{}: {e}", out.display()));
    }
    let r = match study.run(&out, jobs) {
        Ok(r) => r,
        Err(e) => return fail(EXIT_INPUT, &e),
    };
    println!("study      {} runs in {:.1} s", r.runs, r.wall_seconds);
    for f in &r.files {
        println!("file       {}", f.display());
    }
    println!("report     {}", r.html.display());
    println!("report     {}", r.markdown.display());
    if r.interrupted {
        return ExitCode::from(EXIT_INTERRUPTED);
    }
    if r.not_ok > 0 {
        println!(
            "status     {} runs did not end ok (see the tables' status)",
            r.not_ok
        );
        return ExitCode::from(EXIT_NOT_OK);
    }
    ExitCode::SUCCESS
}
