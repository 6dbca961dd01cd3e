//! The `fours` simulator: scenes, runs and their outputs. The binary is a thin CLI over this.
//!
//! One way through: `input` reads a scene's TOML into typed data, `setup` resolves it into
//! model objects ([`load`] → [`Setup`]), `run` drives any plant through one loop into its
//! outputs ([`run()`] → [`Summary`]), `study` runs many (sweeps, merges, solves), and `cli`
//! parses the command line. Plugins (laws, engines, rig elements, recordings) come from the
//! registry ([`Plugins`]). ARCHITECTURE.md draws it.
//!
//! ```no_run
//! let plugins = fours::Plugins::builtin();
//! let scene = fours::load("scenes/thesis/table-2.3-closed-loop.toml".as_ref(), &[], &plugins)?;
//! let summary = fours::run(&scene, &fours::RunOptions::default())?;
//! println!("x1_rms = {:?}", summary.metrics.get("x1_rms"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod cli;
mod input;
mod plot;
mod registry;
mod run;
mod setup;
mod study;

pub use cli::{describe_all, main, run_embedded};
pub use input::{
    LoadedScene, LogError, MeasuredLog, MeasuredSection, MeasuredSignal, Scene, SceneError,
};
pub use registry::{
    check as check_keys, ElementPlugin, EngineContext, EnginePlugin, Key, KeyError, KeyKind, Keys,
    LawContext, LawPlugin, Laws, Plugins, METRICS,
};
pub use run::{
    csv_units, estimate, print_summary, run, run_csv, Comparison, Estimate, Fit, Interrupt,
    Metrics, RunError, RunOptions, Summary, CSV_COLUMNS,
};
pub use setup::{load, parse, PlantSetup, Setup};

use std::path::PathBuf;

/// The scenes folder: `scenes/` under the current directory, else the one in this checkout.
pub fn scenes_dir() -> PathBuf {
    let here = PathBuf::from("scenes");
    if here.is_dir() {
        here
    } else {
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes"))
    }
}

/// The git revision this binary was built from (set by build.rs; "unknown" outside a checkout).
pub const GIT_REVISION: &str = env!("FOURS_GIT_REVISION");

/// The scene `cargo run --release` runs when given no arguments.
pub const DEFAULT_SCENE: &str = "rig/fig-4.20-harmonic.toml";
