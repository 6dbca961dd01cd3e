//! Input: a scene's TOML (and the sweep and solve files around scenes) into typed data, and
//! nothing else. Overrides (`--set`) are applied to the text, every value is checked against
//! its range, and an error names the file, the line, the key and what is allowed. It builds
//! no model object: that is [`crate::setup`].

mod files;
mod measured;
mod scene;
mod specs;
mod text;

pub(crate) use files::has_table;
pub use files::{SolveFile, StudyFile, SweepFile};
pub use measured::{
    read_columns, Dimension, InputColumn, LogError, MeasuredLog, MeasuredSection, MeasuredSignal,
    COMPARABLE,
};
pub use scene::*;
pub use specs::{Dist, Free, Law, Shard, SpecError, Target, Variant, Vary};
pub(crate) use text::line_of_key;

use crate::registry::{ElementPlugin, EnginePlugin, Keys, LawPlugin, Plugins};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use text::{apply_overrides, line_of_offset};

/// A scene error: where, what, and what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    pub file: PathBuf,
    /// 1-based line, when the key is in the file.
    pub line: Option<usize>,
    /// Dotted key, e.g. `plant.m1`, when one key is at fault.
    pub key: Option<String>,
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        write!(f, ": ")?;
        if let Some(k) = &self.key {
            write!(f, "{k}: ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for SceneError {}

/// A parsed scene with the text it was parsed from (overrides applied).
#[derive(Clone, Debug)]
pub struct LoadedScene {
    pub path: PathBuf,
    /// The TOML as run, with every `--set` applied.
    pub text: String,
    pub scene: Scene,
    /// The plugin of `[law] kind`.
    pub law: Arc<dyn LawPlugin>,
    /// The rig elements of `[elements]`, with their keys.
    pub elements: Vec<(Arc<dyn ElementPlugin>, Keys)>,
    /// The `[measured]` log, read and checked.
    pub measured: Option<Arc<MeasuredLog>>,
    /// The columns a `kind = "table"` disturbance and base follow, on the run's clock.
    pub tables: InputTables,
    /// The engine of `[engine]`, with its keys (none: the exact engine).
    pub engine: Option<(Arc<dyn EnginePlugin>, Keys)>,
    /// Things that are allowed but probably not meant, to print before running.
    pub warnings: Vec<String>,
}

impl LoadedScene {
    /// The scene's name: its file stem.
    pub fn name(&self) -> String {
        self.path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into())
    }
}

/// The text of the scene file `path`, or an error naming it.
pub fn read(path: &Path) -> Result<String, SceneError> {
    let fail = |line, message| SceneError {
        file: path.to_path_buf(),
        line,
        key: None,
        message,
    };
    let bytes =
        read_bounded(path).map_err(|e| fail(None, format!("cannot read the scene: {e}")))?;
    String::from_utf8(bytes).map_err(|e| {
        let good = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..good].iter().filter(|&&b| b == b'\n').count() + 1;
        fail(
            Some(line),
            "is not UTF-8 text (an invalid byte on this line)".into(),
        )
    })
}

/// A text file of at most [`MAX_FILE_BYTES`], as UTF-8.
pub(crate) fn read_text(path: &Path) -> std::io::Result<String> {
    String::from_utf8(read_bounded(path)?).map_err(std::io::Error::other)
}

/// The largest scene, sweep or solve file read [bytes]: a scene is a few kB; this refuses a
/// device or a wrong file before it fills memory.
pub const MAX_FILE_BYTES: u64 = 10 << 20;

/// A file's bytes, refused beyond [`MAX_FILE_BYTES`] (read with a bound, for files such as
/// /dev/zero whose size says nothing).
pub(crate) fn read_bounded(path: &Path) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let mut bytes = vec![];
    std::fs::File::open(path)?
        .take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(std::io::Error::other(format!(
            "larger than {} MB: not a scene file",
            MAX_FILE_BYTES >> 20
        )));
    }
    Ok(bytes)
}

/// Overrides and validates the text `raw` of the scene file `path` (a sweep reads each file
/// once).
pub fn parse(
    path: &Path,
    raw: &str,
    overrides: &[String],
    plugins: &Plugins,
) -> Result<LoadedScene, SceneError> {
    let err = |line, key: Option<String>, message: String| SceneError {
        file: path.to_path_buf(),
        line,
        key,
        message,
    };
    let text = apply_overrides(raw, overrides).map_err(|e| err(None, Some(e.key), e.message))?;
    let scene: Scene = toml::from_str(&text).map_err(|e| {
        let line = e.span().map(|s| line_of_offset(&text, s.start));
        // An error in what --set wrote names the override, not a line of the overridden text.
        if let Some(o) = line.and_then(|l| override_at(raw, &text, overrides, l)) {
            let key = o.split('=').next().unwrap_or(o).trim().to_string();
            return err(
                None,
                Some(key),
                format!("{} (set by --set {o})", e.message().trim()),
            );
        }
        // A sweep or solve file given where a scene belongs: say which command runs it.
        let other = ["sweep", "solve"].into_iter().find(|t| has_table(&text, t));
        let message = match other {
            Some(t) => format!(
                "has a [{t}] table: a {t} file, not a scene (run it with `fours {t} {}`)",
                path.display()
            ),
            None => e.message().trim().to_string(),
        };
        err(line, None, message)
    })?;
    let mut scene = scene;
    let measured = read_measured(path, &mut scene).map_err(|e| match e {
        Measured::Log(e) => err(None, Some("measured.file".into()), e.to_string()),
        Measured::Short(message) => err(
            line_of_key(&text, "run.t_end"),
            Some("run.t_end".into()),
            message,
        ),
    })?;
    let tables = read_tables(path, &mut scene)
        .map_err(|(key, message)| err(line_of_key(&text, &key), Some(key), message))?;
    scene.validate(plugins).map_err(|v| {
        let line = line_of_key(&text, &v.key);
        let from_set = overrides
            .iter()
            .any(|o| o.split('=').next().map(str::trim) == Some(v.key.as_str()));
        let message = if from_set {
            format!("{} (set by --set)", v.message)
        } else {
            v.message
        };
        err(line, Some(v.key), message)
    })?;
    let warnings = scene.warnings();
    Ok(LoadedScene {
        path: path.to_path_buf(),
        text,
        law: plugins
            .laws
            .get(&scene.law.kind)
            .expect("validated: a registered law")
            .clone(),
        elements: scene
            .elements
            .iter()
            .filter_map(|(name, keys)| {
                let keys = Keys(keys.as_table()?.clone());
                Some((plugins.element(name)?.clone(), keys))
            })
            .collect(),
        engine: scene
            .engine
            .as_ref()
            .and_then(|e| Some((plugins.engine(&e.kind)?.clone(), Keys(e.keys.clone())))),
        scene,
        warnings,
        measured,
        tables,
    })
}

/// The override that wrote line `line` of the overridden `text`: one whose key is on it, or,
/// for a line past the file's end, the first that adds a key the file does not have.
fn override_at<'a>(raw: &str, text: &str, overrides: &'a [String], line: usize) -> Option<&'a str> {
    let key = |o: &'a String| o.split('=').next().unwrap_or(o).trim();
    overrides
        .iter()
        .find(|o| line_of_key(text, key(o)) == Some(line))
        .or_else(|| {
            (line > raw.lines().count())
                .then(|| {
                    overrides
                        .iter()
                        .find(|o| line_of_key(raw, key(o)).is_none())
                })
                .flatten()
        })
        .map(String::as_str)
}

/// The columns of a scene's `kind = "table"` disturbance and base.
#[derive(Clone, Debug, Default)]
pub struct InputTables {
    pub disturbance: Option<Arc<InputColumn>>,
    pub base: Option<Arc<InputColumn>>,
}

/// Reads the columns of the scene's tables (paths relative to the scene; no `file`: the
/// `[measured]` log, its time column and start). A run without `run.t_end` (nor a
/// `[measured]` log) ends with the table, and one with must not outlast it. An error is the
/// key at fault and the message.
fn read_tables(path: &Path, scene: &mut Scene) -> Result<InputTables, (String, String)> {
    let folder = path.parent().unwrap_or(Path::new(""));
    let rotational = scene.rotational();
    let rig = scene.plant.kind == PlantKind::Rig;
    let force = if !rotational {
        vec![Dimension::Force]
    } else if rig {
        vec![Dimension::Torque, Dimension::Current]
    } else {
        vec![Dimension::Torque]
    };
    let length = vec![if rotational {
        Dimension::Angle
    } else {
        Dimension::Length
    }];
    let keys = [
        (scene.disturbance.kind == DisturbanceKind::Table).then(|| scene.disturbance.table_keys()),
        scene
            .base
            .as_ref()
            .filter(|b| b.kind == BaseKind::Table)
            .map(BaseSection::table_keys),
    ];
    let mut columns = vec![];
    for (keys, dims) in keys.into_iter().zip([force, length]) {
        let Some(k) = keys else {
            columns.push(None);
            continue;
        };
        let measured = scene.measured.as_ref().filter(|_| k.file.is_none());
        let (Some(file), Some(column)) = (k.file.or(measured.map(|m| &m.file)), k.column) else {
            // Validation names what is missing.
            columns.push(None);
            continue;
        };
        let time = k
            .time
            .or(measured.map(|m| &m.time))
            .map_or("t", |s| s.as_str());
        let start = k.start.or(measured.and_then(|m| m.start));
        let table = InputColumn::read(&folder.join(file), time, column, &dims)
            .map_err(|e| {
                let at_fault = if e.column.as_ref() == Some(column) || k.file.is_none() {
                    "column"
                } else {
                    "file"
                };
                (format!("{}.{at_fault}", k.section), e.to_string())
            })?
            .on_run_clock(start, k.delay.unwrap_or(0.0));
        let ts = scene.ts();
        match scene.run.t_end {
            None if scene.shock_window_end().is_none() => scene.run.t_end = Some(table.end()),
            Some(t) if t > table.end() + ts => {
                return Err((
                    "run.t_end".into(),
                    format!(
                        "{t} s is longer than the table {} ({}), which ends at t = {} s on the run's clock",
                        table.path.display(),
                        k.section,
                        table.end()
                    ),
                ))
            }
            _ => {}
        }
        columns.push(Some(Arc::new(table)));
    }
    Ok(InputTables {
        disturbance: columns[0].take(),
        base: columns[1].take(),
    })
}

enum Measured {
    Log(LogError),
    Short(String),
}

/// The scene's `[measured]` log, its path relative to the scene file; a run without
/// `run.t_end` ends with it, and one with must not outlast it.
fn read_measured(path: &Path, scene: &mut Scene) -> Result<Option<Arc<MeasuredLog>>, Measured> {
    let Some(m) = &scene.measured else {
        return Ok(None);
    };
    let file = path.parent().unwrap_or(Path::new("")).join(&m.file);
    let log = MeasuredLog::read(&file, m, scene.rotational()).map_err(Measured::Log)?;
    // A log that ends within the run's last sampling period covers it (a fit moves T_s
    // with ω0); one that ends earlier is short.
    let ts = scene.ts();
    match scene.run.t_end {
        None => scene.run.t_end = Some(log.end()),
        Some(t) if t > log.end() + ts => {
            return Err(Measured::Short(format!(
                "{t} s is longer than the log {}, which ends at t = {} s on the run's clock",
                file.display(),
                log.end()
            )))
        }
        Some(_) => {}
    }
    Ok(Some(Arc::new(log)))
}
