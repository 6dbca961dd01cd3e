//! A measured log: a CSV of a rig's (or a logger's) time stamps and signals, the `[measured]`
//! section that maps its columns onto the run's signals, and the checks that make a bad log
//! an error naming the file, the line and the column.
//!
//! A header may carry a unit as `name [unit]` (`theta1 [deg]`, `t [ms]`); values are
//! converted to the scene's units (SI; rad, rad/s on a rotational plant). A column without a
//! unit is read in the scene's units. Lines starting with `#` are comments (a log says there
//! where it comes from).

use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The signals a log can be compared with: the run's CSV columns but t, s1, s2.
pub const COMPARABLE: [&str; 5] = ["x1", "v1", "x2", "u1", "u2"];

/// `[measured]`: a log of the run's signals.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasuredSection {
    /// The log's path, relative to the scene file.
    pub file: PathBuf,
    /// The column of the time stamps (default `t`).
    #[serde(default = "default_time")]
    pub time: String,
    /// Each compared signal (x1, v1, x2, u1, u2) and the log's column of it; empty: every
    /// signal the log has a column of the same name for.
    #[serde(default)]
    pub signals: BTreeMap<String, String>,
    /// The log's time stamp that is the run's t = 0 [s, in the log's time unit converted]
    /// (default: its first).
    pub start: Option<f64>,
}

fn default_time() -> String {
    "t".into()
}

/// What a signal's values are: the units a header may give for it.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Dimension {
    Time,
    Length,
    Angle,
    Velocity,
    AngularVelocity,
}

impl Dimension {
    /// The dimension of a compared signal on a translational or rotational plant.
    pub fn of_signal(signal: &str, rotational: bool) -> Self {
        match (signal, rotational) {
            ("v1", false) => Dimension::Velocity,
            ("v1", true) => Dimension::AngularVelocity,
            (_, false) => Dimension::Length,
            (_, true) => Dimension::Angle,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Dimension::Time => "a time (s, ms)",
            Dimension::Length => "a length (m, mm)",
            Dimension::Angle => "an angle (rad, deg)",
            Dimension::Velocity => "a velocity (m/s, mm/s)",
            Dimension::AngularVelocity => "an angular velocity (rad/s, deg/s, rpm)",
        }
    }
}

/// The units a header may name: each one's dimension and factor to the scene's unit.
const UNITS: &[(&str, Dimension, f64)] = &[
    ("s", Dimension::Time, 1.0),
    ("ms", Dimension::Time, 1e-3),
    ("m", Dimension::Length, 1.0),
    ("mm", Dimension::Length, 1e-3),
    ("rad", Dimension::Angle, 1.0),
    ("deg", Dimension::Angle, std::f64::consts::PI / 180.0),
    ("m/s", Dimension::Velocity, 1.0),
    ("mm/s", Dimension::Velocity, 1e-3),
    ("rad/s", Dimension::AngularVelocity, 1.0),
    (
        "deg/s",
        Dimension::AngularVelocity,
        std::f64::consts::PI / 180.0,
    ),
    (
        "rpm",
        Dimension::AngularVelocity,
        std::f64::consts::TAU / 60.0,
    ),
];

/// A bad log: the file, where in it, and what is wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}{}{}: {message}", file.display(), line.map(|l| format!(":{l}")).unwrap_or_default(), column.as_ref().map(|c| format!(": column `{c}`")).unwrap_or_default())]
pub struct LogError {
    pub file: PathBuf,
    pub line: Option<usize>,
    pub column: Option<String>,
    pub message: String,
}

/// One compared signal of a log, in the scene's units, at the run's times.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasuredSignal {
    /// The run's signal (x1, v1, …).
    pub signal: String,
    /// The log's column.
    pub column: String,
    pub values: Vec<f64>,
}

/// A log read and checked: its time stamps on the run's clock (t = log time − start) and
/// its compared signals.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasuredLog {
    pub path: PathBuf,
    /// Time stamps [s], strictly increasing, the first at or after t = 0.
    pub t: Vec<f64>,
    pub signals: Vec<MeasuredSignal>,
}

impl MeasuredLog {
    /// The run's time the log ends at [s].
    pub fn end(&self) -> f64 {
        self.t.last().copied().unwrap_or(0.0)
    }

    /// Reads `file` as `section` maps it, converting to the units of a translational or
    /// `rotational` plant.
    pub fn read(
        file: &Path,
        section: &MeasuredSection,
        rotational: bool,
    ) -> Result<Self, LogError> {
        let fail = |line: Option<usize>, column: Option<&str>, message: String| LogError {
            file: file.to_path_buf(),
            line,
            column: column.map(str::to_string),
            message,
        };
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_path(file)
            .map_err(|e| fail(None, None, format!("cannot read the log: {e}")))?;
        let header = reader
            .headers()
            .map_err(|e| fail(None, None, format!("cannot read the log's header: {e}")))?
            .clone();
        // name → (index, unit as written).
        let columns: Vec<(String, Option<String>)> = header.iter().map(split_unit).collect();
        let header_line = reader.position().line() as usize;
        let find = |name: &str| columns.iter().position(|(n, _)| n == name);
        let mapping: Vec<(String, String)> = if section.signals.is_empty() {
            COMPARABLE
                .iter()
                .filter(|s| find(s).is_some())
                .map(|s| (s.to_string(), s.to_string()))
                .collect()
        } else {
            section
                .signals
                .iter()
                .map(|(s, c)| (s.clone(), c.clone()))
                .collect()
        };
        if mapping.is_empty() {
            return Err(fail(
                Some(header_line),
                None,
                format!(
                    "no column to compare: name one in [measured] signals (x1 = \"theta1\"), or give the log columns named {}",
                    COMPARABLE.join(", ")
                ),
            ));
        }
        let unit_of = |i: usize, dim: Dimension| -> Result<f64, LogError> {
            let (name, unit) = &columns[i];
            let Some(u) = unit else { return Ok(1.0) };
            match UNITS.iter().find(|(n, _, _)| n == u) {
                Some((_, d, f)) if *d == dim => Ok(*f),
                Some(_) => Err(fail(
                    Some(header_line),
                    Some(name),
                    format!("unit `{u}` is not {}", dim.name()),
                )),
                None => Err(fail(
                    Some(header_line),
                    Some(name),
                    format!(
                        "unknown unit `{u}`: the units are {}",
                        UNITS.iter().map(|u| u.0).collect::<Vec<_>>().join(", ")
                    ),
                )),
            }
        };
        let column = |name: &str| {
            find(name).ok_or_else(|| {
                fail(
                    Some(header_line),
                    Some(name),
                    format!(
                        "is not a column of the log (its columns: {})",
                        columns
                            .iter()
                            .map(|c| c.0.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })
        };
        let ti = column(&section.time)?;
        let t_factor = unit_of(ti, Dimension::Time)?;
        let mut picked = vec![];
        for (signal, col) in &mapping {
            let i = column(col)?;
            picked.push((
                signal.clone(),
                col.clone(),
                i,
                unit_of(i, Dimension::of_signal(signal, rotational))?,
            ));
        }
        let mut t = vec![];
        let mut values: Vec<Vec<f64>> = vec![vec![]; picked.len()];
        for record in reader.records() {
            let record = record.map_err(|e| {
                let line = e.position().map(|p| p.line() as usize);
                fail(line, None, e.to_string())
            })?;
            let line = record.position().map(|p| p.line() as usize);
            let number = |i: usize, name: &str| -> Result<f64, LogError> {
                let text = record.get(i).unwrap_or("");
                match text.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(fail(
                        line,
                        Some(name),
                        format!("`{text}` is not a finite number"),
                    )),
                }
            };
            let stamp = number(ti, &section.time)? * t_factor;
            if let Some(&prev) = t.last() {
                if stamp <= prev {
                    return Err(fail(
                        line,
                        Some(&section.time),
                        format!("time {stamp} s is not after the line before's {prev} s: time stamps must increase"),
                    ));
                }
            }
            t.push(stamp);
            for (k, (_, col, i, f)) in picked.iter().enumerate() {
                values[k].push(number(*i, col)? * f);
            }
        }
        if t.len() < 2 {
            return Err(fail(
                None,
                None,
                format!("has {} rows of data: a log needs at least 2", t.len()),
            ));
        }
        let start = section.start.unwrap_or(t[0]);
        if start > t[t.len() - 1] {
            return Err(fail(
                None,
                Some(&section.time),
                format!(
                    "[measured] start = {start} s is after the log's last time stamp {} s",
                    t[t.len() - 1]
                ),
            ));
        }
        // The run starts at t = 0: stamps before `start` are not compared.
        let first = t.partition_point(|&x| x < start);
        let t: Vec<f64> = t[first..].iter().map(|x| x - start).collect();
        let signals = picked
            .into_iter()
            .zip(values)
            .map(|((signal, column, _, _), v)| MeasuredSignal {
                signal,
                column,
                values: v[first..].to_vec(),
            })
            .collect();
        Ok(MeasuredLog {
            path: file.to_path_buf(),
            t,
            signals,
        })
    }
}

/// `theta1 [deg]` → (`theta1`, Some(`deg`)).
fn split_unit(header: &str) -> (String, Option<String>) {
    match header.trim().split_once('[') {
        Some((name, rest)) if rest.trim_end().ends_with(']') => {
            let unit = rest.trim_end().trim_end_matches(']').trim();
            (name.trim().to_string(), Some(unit.to_string()))
        }
        _ => (header.trim().to_string(), None),
    }
}
