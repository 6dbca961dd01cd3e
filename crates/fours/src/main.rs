//! `fours`: run, check and list 4S scenes.

use clap::{Parser, Subcommand};
use fours::runner::{self, RunOptions};
use fours::scene;
use std::path::PathBuf;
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
    });
    match command {
        Command::Run { scene, set, csv } => run(&scene, &set, csv),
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

fn run(path: &std::path::Path, set: &[String], csv: Option<PathBuf>) -> ExitCode {
    let loaded = match scene::load(path, set) {
        Ok(s) => s,
        Err(e) => return fail(EXIT_INPUT, &e),
    };
    let _ = ctrlc::set_handler(|| {
        runner::INTERRUPTED.store(true, std::sync::atomic::Ordering::Relaxed)
    });
    let opts = RunOptions {
        csv,
        progress: true,
    };
    match runner::run(&loaded, &opts) {
        Ok(summary) => {
            let _ = runner::print_summary(&mut std::io::stdout().lock(), &loaded, &summary);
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
        Err(runner::RunError::Output { path, source }) => fail(
            EXIT_INPUT,
            &format!("cannot write {}: {source}", path.display()),
        ),
        Err(e) => fail(EXIT_INPUT, &format!("{}: {e}", path.display())),
    }
}
