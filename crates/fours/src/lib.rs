//! The `fours` simulator: scenes, runs and their outputs. The binary is a thin CLI over this.

pub mod cli;
pub mod laws;
pub mod metrics;
pub mod plot;
pub mod rig;
pub mod runner;
pub mod scene;
pub mod sweep;
pub mod sweep_plot;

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
