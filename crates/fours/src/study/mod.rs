//! Studies: many runs of scenes at chosen key values. [`sweep`] runs a grid and merges the
//! shards of one, [`solve`] finds the key values at which metrics hit targets; both run
//! their points through [`SceneSet`] and write one [`table`] each.

pub mod cluster;
pub mod draws;
pub mod fit;
pub mod identify;
pub mod report;
pub mod solve;
pub mod stats;
pub mod sweep;
pub mod table;

use crate::input::{self, SceneError};
use crate::registry::Plugins;
use crate::run::{self, Interrupt, RunOptions, Summary};
use crate::setup::{self, Setup};
use std::fmt;
use std::path::PathBuf;

/// How one run of a study ended, as its table's `status` column says it.
#[derive(Clone, Debug, PartialEq)]
pub enum RunStatus {
    Ok,
    /// The state diverged (the model's message).
    Diverged(String),
    /// Ctrl-C stopped the run at time `t` [s].
    Interrupted {
        t: f64,
    },
    /// The point's scene is invalid (the scene error).
    Invalid(String),
    /// The run failed (the run's error).
    Failed(String),
}

impl RunStatus {
    pub fn is_ok(&self) -> bool {
        *self == RunStatus::Ok
    }
}

impl fmt::Display for RunStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunStatus::Ok => write!(f, "ok"),
            RunStatus::Diverged(e) => write!(f, "diverged: {e}"),
            RunStatus::Interrupted { t } => write!(f, "interrupted: at t = {t:.6} s"),
            RunStatus::Invalid(e) => write!(f, "invalid: {e}"),
            RunStatus::Failed(e) => write!(f, "failed: {e}"),
        }
    }
}

/// A scene file read once, and its name in the table.
#[derive(Clone, Debug)]
struct SceneFile {
    path: PathBuf,
    text: String,
    name: String,
}

/// Scene files read once, the `--set` overrides of every run and the plugins: what a sweep
/// and a solve run their points with.
#[derive(Clone)]
pub(crate) struct SceneSet {
    files: Vec<SceneFile>,
    set: Vec<String>,
    plugins: Plugins,
    /// Stops the runs under way and the study between runs.
    pub(crate) interrupt: Interrupt,
}

impl SceneSet {
    pub(crate) fn read(
        paths: &[PathBuf],
        set: Vec<String>,
        plugins: &Plugins,
        interrupt: &Interrupt,
    ) -> Result<Self, SceneError> {
        let mut files = vec![];
        for path in paths {
            let text = input::read(path)?;
            let name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scene".into());
            files.push(SceneFile {
                path: path.clone(),
                text,
                name,
            });
        }
        Ok(SceneSet {
            files,
            set,
            plugins: plugins.clone(),
            interrupt: interrupt.clone(),
        })
    }

    pub(crate) fn len(&self) -> usize {
        self.files.len()
    }

    /// The scene files, in order.
    pub(crate) fn paths(&self) -> impl Iterator<Item = &PathBuf> {
        self.files.iter().map(|f| &f.path)
    }

    /// What makes the runs what they are: each scene's name and text, and the overrides.
    pub(crate) fn identity_text(&self) -> String {
        let mut s = String::new();
        for f in &self.files {
            s += &format!("{}\n{}\n", f.name, f.text);
        }
        for o in &self.set {
            s += &format!("--set {o}\n");
        }
        s
    }

    /// Scene `i`'s `[measured]` log, its path absolute.
    pub(crate) fn measured_path(&self, i: usize) -> Option<PathBuf> {
        let setup = self.load(i, &[], &[]).ok()?;
        let log = setup.input.measured.as_ref()?;
        std::fs::canonicalize(&log.path).ok()
    }

    /// Scene `i`'s file stem.
    pub(crate) fn name(&self, i: usize) -> &str {
        &self.files[i].name
    }

    /// Scene `i` with `keys` set to `values` (after the `--set` overrides).
    pub(crate) fn load(
        &self,
        i: usize,
        keys: &[&str],
        values: &[f64],
    ) -> Result<Setup, SceneError> {
        self.load_with(i, &[], keys, values)
    }

    /// Scene `i` with the `--set` overrides, then `extra` (a variant's), then `keys` set to
    /// `values`.
    pub(crate) fn load_with(
        &self,
        i: usize,
        extra: &[String],
        keys: &[&str],
        values: &[f64],
    ) -> Result<Setup, SceneError> {
        let f = &self.files[i];
        let mut overrides = self.set.clone();
        overrides.extend_from_slice(extra);
        overrides.extend(
            keys.iter()
                .zip(values)
                .map(|(k, x)| format!("{k}={}", toml_number(*x))),
        );
        setup::parse(&f.path, &f.text, &overrides, &self.plugins)
    }

    /// Runs scene `i` at `values` of `keys`: its summary (none when it could not run) and
    /// status.
    pub(crate) fn run(
        &self,
        i: usize,
        keys: &[&str],
        values: &[f64],
    ) -> (Option<Summary>, RunStatus) {
        self.run_with(i, &[], keys, values, None)
    }

    /// [`SceneSet::run`] with a variant's overrides `extra`, recorded into `record` (a folder
    /// and the variant's name) when given.
    pub(crate) fn run_with(
        &self,
        i: usize,
        extra: &[String],
        keys: &[&str],
        values: &[f64],
        record: Option<(&std::path::Path, &str)>,
    ) -> (Option<Summary>, RunStatus) {
        let opts = RunOptions {
            interrupt: self.interrupt.clone(),
            record_dir: record.map(|(dir, _)| dir.to_path_buf()),
            recorders: self.plugins.recorders.clone(),
            variant: record.map(|(_, v)| v.to_string()),
            ..RunOptions::default()
        };
        match self.load_with(i, extra, keys, values) {
            Err(e) => (None, RunStatus::Invalid(e.to_string())),
            Ok(setup) => match run::run(&setup, &opts) {
                Err(e) => (None, RunStatus::Failed(e.to_string())),
                Ok(s) => {
                    let status = match &s.diverged {
                        Some(e) => RunStatus::Diverged(e.to_string()),
                        None if s.interrupted => RunStatus::Interrupted { t: s.last.t },
                        None => RunStatus::Ok,
                    };
                    (Some(s), status)
                }
            },
        }
    }
}

/// TOML for a value: as a table cell (whole numbers without a point, which integer keys
/// accept and float keys too; the rest in Rust's shortest round-trip form), TOML's own
/// words for the non-finite.
fn toml_number(v: f64) -> String {
    match v {
        v if v.is_nan() => "nan".into(),
        v if v.is_infinite() => if v > 0.0 { "inf" } else { "-inf" }.into(),
        v => table::cell(v),
    }
}

#[cfg(test)]
mod tests {
    use super::table::cell;
    use super::toml_number;

    #[test]
    fn cells_print_one_way() {
        assert_eq!(cell(3.0), "3");
        assert_eq!(cell(0.1), "0.1");
        assert_eq!(cell(1e-7), "1e-7");
        assert_eq!(cell(f64::NAN), "NaN");
        assert_eq!(toml_number(1000.0), "1000");
        assert_eq!(toml_number(0.05), "0.05");
        assert_eq!(toml_number(f64::NEG_INFINITY), "-inf");
    }
}
