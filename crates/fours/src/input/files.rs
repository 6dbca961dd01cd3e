//! Sweep and solve files: an experiment or a question over many runs as one file, its scene
//! paths relative to it.

use super::{Free, SceneError, Target, Variant, Vary};
use std::path::{Path, PathBuf};

/// A sweep file: an experiment of chapter 6 (or a design study) as a whole sweep, so a
/// figure is one command, `fours sweep FILE`. Scene paths are relative to the file.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// What the sweep reproduces (shown by `fours list`).
    pub description: String,
    pub sweep: SweepSpec,
}

/// `[sweep]`: the same as the command line's arguments.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    pub scenes: Vec<PathBuf>,
    #[serde(default)]
    pub set: Vec<String>,
    #[serde(default)]
    pub vary: Vec<String>,
    #[serde(default)]
    pub metrics: Vec<String>,
    /// `[[sweep.variants]]`: named variants of the scenes, beside them.
    #[serde(default)]
    pub variants: Vec<VariantSpec>,
    /// Latin-hypercube draws of `dists` (`--samples`, `--seed`, `--dist`).
    pub samples: Option<u64>,
    pub seed: Option<u64>,
    #[serde(default)]
    pub dists: Vec<String>,
}

/// `[[sweep.variants]]`: a variant's name and its overrides (`key=value`).
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantSpec {
    pub name: String,
    pub set: Vec<String>,
}

impl SweepSpec {
    /// The file's variants, checked.
    pub fn variants(&self) -> Result<Vec<Variant>, super::SpecError> {
        self.variants
            .iter()
            .map(|v| Variant::new(&v.name, v.set.clone()))
            .collect()
    }
}

impl SweepFile {
    /// Whether a TOML text is a sweep file (it has a `[sweep]` table) rather than a scene.
    pub fn is_sweep(text: &str) -> bool {
        has_table(text, "sweep")
    }

    /// Reads a sweep file; its scene paths come back relative to the current directory,
    /// and each must exist and every `vary` must parse.
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let mut f: SweepFile = load_toml(path, "sweep")?;
        resolve_scenes(path, &mut f.sweep.scenes, "sweep.scenes")?;
        if f.sweep.vary.is_empty() && f.sweep.samples.is_none() {
            return Err(file_error(
                path,
                Some("sweep.vary"),
                "give at least one vary (or samples and dists)",
            ));
        }
        for v in &f.sweep.vary {
            Vary::parse(v).map_err(|e| file_error(path, Some("sweep.vary"), e.to_string()))?;
        }
        for d in &f.sweep.dists {
            super::Dist::parse(d)
                .map_err(|e| file_error(path, Some("sweep.dists"), e.to_string()))?;
        }
        f.sweep
            .variants()
            .map_err(|e| file_error(path, Some("sweep.variants"), e.to_string()))?;
        Ok(f)
    }
}

/// Whether a TOML text has the table `[name]`.
pub(crate) fn has_table(text: &str, name: &str) -> bool {
    text.parse::<toml::Table>()
        .is_ok_and(|t| t.get(name).is_some_and(toml::Value::is_table))
}

/// An error in a sweep or solve file, at `key`.
pub(crate) fn file_error(path: &Path, key: Option<&str>, message: impl Into<String>) -> SceneError {
    SceneError {
        file: path.to_path_buf(),
        line: None,
        key: key.map(str::to_string),
        message: message.into(),
    }
}

/// Reads a TOML file of `what` (sweep, solve) into `T`; a parse error names its line.
pub(crate) fn load_toml<T: serde::de::DeserializeOwned>(
    path: &Path,
    what: &str,
) -> Result<T, SceneError> {
    let text = super::read_text(path)
        .map_err(|e| file_error(path, None, format!("cannot read the {what}: {e}")))?;
    toml::from_str(&text).map_err(|e| SceneError {
        line: e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1),
        ..file_error(path, None, e.message().trim())
    })
}

/// Makes a file's scene paths relative to the current directory; each must exist, and there
/// must be one at least.
pub(crate) fn resolve_scenes(
    path: &Path,
    scenes: &mut [PathBuf],
    key: &str,
) -> Result<(), SceneError> {
    let dir = path.parent().unwrap_or(Path::new(""));
    if scenes.is_empty() {
        return Err(file_error(path, Some(key), "give at least one scene"));
    }
    for s in scenes {
        *s = dir.join(&*s);
        if !s.is_file() {
            return Err(file_error(
                path,
                Some(key),
                format!("{} is not a file", s.display()),
            ));
        }
    }
    Ok(())
}

/// A solve file: a calibration or a design question as one command, `fours solve FILE`.
/// Scene paths are relative to the file.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolveFile {
    /// What the solve finds (shown by `fours list`).
    pub description: String,
    pub solve: SolveSpec,
}

/// `[solve]`: the same as the command line's arguments.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolveSpec {
    pub scenes: Vec<PathBuf>,
    #[serde(default)]
    pub set: Vec<String>,
    pub free: Vec<String>,
    pub targets: Vec<String>,
    pub tol: Option<f64>,
    pub step: Option<f64>,
    pub max_runs: Option<usize>,
}

impl SolveFile {
    /// Whether a TOML text is a solve file (it has a `[solve]` table).
    pub fn is_solve(text: &str) -> bool {
        has_table(text, "solve")
    }

    /// Reads a solve file; its scene paths come back relative to the current directory, and
    /// each must exist and every free key and target must parse.
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let mut f: SolveFile = load_toml(path, "solve")?;
        resolve_scenes(path, &mut f.solve.scenes, "solve.scenes")?;
        for v in &f.solve.free {
            Free::parse(v).map_err(|e| file_error(path, Some("solve.free"), e.to_string()))?;
        }
        for t in &f.solve.targets {
            Target::parse(t).map_err(|e| file_error(path, Some("solve.targets"), e.to_string()))?;
        }
        let s = &f.solve;
        let bad = |key: &str, v: String, allowed: &str| {
            Err(file_error(
                path,
                Some(key),
                format!("{v}: allowed {allowed}"),
            ))
        };
        if let Some(t) = s.tol.filter(|t| t.is_nan() || *t <= 0.0) {
            return bad("solve.tol", t.to_string(), "> 0");
        }
        if let Some(h) = s.step.filter(|h| !(*h > 0.0 && *h < 1.0)) {
            return bad("solve.step", h.to_string(), "0 < step < 1");
        }
        if s.max_runs == Some(0) {
            return bad("solve.max_runs", "0".into(), ">= 1");
        }
        Ok(f)
    }
}

/// A study file: one design question as one command, `fours report FILE`. Scene paths are
/// relative to the file.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// What the study is (shown by `fours list`).
    pub description: String,
    /// The design question the report answers.
    pub question: String,
    pub study: StudySpec,
}

/// `[study]`: the cases every variant runs, the variants, the operating-range sweeps and the
/// tolerances.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    /// Scenes run once per variant: the headline table.
    pub cases: Vec<PathBuf>,
    /// The metrics of every table.
    pub metrics: Vec<String>,
    /// Overrides of every run.
    #[serde(default)]
    pub set: Vec<String>,
    pub variants: Vec<VariantSpec>,
    #[serde(default)]
    pub sweeps: Vec<StudySweep>,
    pub tolerances: Option<StudyTolerances>,
}

/// `[[study.sweeps]]`: a scene over an operating range, a line per variant.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySweep {
    pub title: String,
    pub scene: PathBuf,
    pub vary: Vec<String>,
    #[serde(default)]
    pub set: Vec<String>,
}

/// `[study.tolerances]`: Latin-hypercube draws of a scene, for every variant.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyTolerances {
    pub scene: PathBuf,
    pub samples: u64,
    #[serde(default = "one")]
    pub seed: u64,
    pub dists: Vec<String>,
    #[serde(default)]
    pub set: Vec<String>,
}

fn one() -> u64 {
    1
}

impl StudyFile {
    /// Whether a TOML text is a study file (it has a `[study]` table).
    pub fn is_study(text: &str) -> bool {
        has_table(text, "study")
    }

    /// Reads a study file; its scene paths come back relative to the current directory, and
    /// every variant, range and distribution must parse.
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let mut f: StudyFile = load_toml(path, "study")?;
        let s = &mut f.study;
        resolve_scenes(path, &mut s.cases, "study.cases")?;
        for (i, w) in s.sweeps.iter_mut().enumerate() {
            resolve_scenes(
                path,
                std::slice::from_mut(&mut w.scene),
                "study.sweeps.scene",
            )?;
            if w.vary.is_empty() {
                return Err(file_error(
                    path,
                    Some("study.sweeps.vary"),
                    format!("sweep {} ({}): give at least one vary", i + 1, w.title),
                ));
            }
            for v in &w.vary {
                Vary::parse(v)
                    .map_err(|e| file_error(path, Some("study.sweeps.vary"), e.to_string()))?;
            }
        }
        if let Some(t) = &mut s.tolerances {
            resolve_scenes(
                path,
                std::slice::from_mut(&mut t.scene),
                "study.tolerances.scene",
            )?;
            for d in &t.dists {
                super::Dist::parse(d)
                    .map_err(|e| file_error(path, Some("study.tolerances.dists"), e.to_string()))?;
            }
        }
        if s.variants.is_empty() {
            return Err(file_error(
                path,
                Some("study.variants"),
                "give at least one variant to compare with the baseline",
            ));
        }
        for v in &s.variants {
            Variant::new(&v.name, v.set.clone())
                .map_err(|e| file_error(path, Some("study.variants"), e.to_string()))?;
        }
        Ok(f)
    }

    /// The study's variants, checked.
    pub fn variants(&self) -> Vec<Variant> {
        self.study
            .variants
            .iter()
            .map(|v| Variant::new(&v.name, v.set.clone()).expect("checked by load"))
            .collect()
    }
}
