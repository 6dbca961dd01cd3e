//! A measured log: a CSV of a rig's (or a logger's) time stamps and signals, the `[measured]`
//! section that maps its columns onto the run's signals, the column a `kind = "table"`
//! disturbance or base follows, and the checks that make a bad log an error naming the file,
//! the line and the column.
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
    /// Each signal's log value at the model's zero, subtracted from the log (an encoder's
    /// offset) [the scene's units] (default 0).
    #[serde(default)]
    pub offsets: BTreeMap<String, f64>,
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
    Force,
    Torque,
    /// A motor current, the rig's motor turning it into torque.
    Current,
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
            Dimension::Force => "a force (N, kN)",
            Dimension::Torque => "a torque (N·m, Nm, mN·m)",
            Dimension::Current => "a current (A, mA)",
        }
    }
}

/// The units a header may name: each one's dimension and factor to the scene's unit.
const UNITS: &[(&str, Dimension, f64)] = &[
    ("s", Dimension::Time, 1.0),
    ("ms", Dimension::Time, 1e-3),
    ("us", Dimension::Time, 1e-6),
    ("ns", Dimension::Time, 1e-9),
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
    ("N", Dimension::Force, 1.0),
    ("kN", Dimension::Force, 1e3),
    ("N·m", Dimension::Torque, 1.0),
    ("Nm", Dimension::Torque, 1.0),
    ("N*m", Dimension::Torque, 1.0),
    ("mN·m", Dimension::Torque, 1e-3),
    ("mNm", Dimension::Torque, 1e-3),
    ("A", Dimension::Current, 1.0),
    ("mA", Dimension::Current, 1e-3),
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
        let csv = Log::open(file)?;
        let mapping: Vec<(String, String)> = if section.signals.is_empty() {
            COMPARABLE
                .iter()
                .filter(|s| csv.find(s).is_some())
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
            return Err(csv.fail(
                csv.header_line,
                None,
                format!(
                    "no column to compare: name one in [measured] signals (x1 = \"theta1\"), or give the log columns named {}",
                    COMPARABLE.join(", ")
                ),
            ));
        }
        let wanted: Vec<(&str, Vec<Dimension>)> = mapping
            .iter()
            .map(|(s, c)| (c.as_str(), vec![Dimension::of_signal(s, rotational)]))
            .collect();
        let (t, columns) = csv.read(&section.time, &wanted)?;
        let start = section.start.unwrap_or(t[0]);
        if start > t[t.len() - 1] {
            return Err(LogError {
                file: file.to_path_buf(),
                line: None,
                column: Some(section.time.clone()),
                message: format!(
                    "[measured] start = {start} s is after the log's last time stamp {} s",
                    t[t.len() - 1]
                ),
            });
        }
        // The run starts at t = 0: stamps before `start` are not compared.
        let first = t.partition_point(|&x| x < start);
        let t: Vec<f64> = t[first..].iter().map(|x| x - start).collect();
        let signals = mapping
            .into_iter()
            .zip(columns)
            .map(|((signal, column), (v, _))| {
                let offset = section.offsets.get(&signal).copied().unwrap_or(0.0);
                MeasuredSignal {
                    values: v[first..].iter().map(|x| x - offset).collect(),
                    signal,
                    column,
                }
            })
            .collect();
        Ok(MeasuredLog {
            path: file.to_path_buf(),
            t,
            signals,
        })
    }
}

/// Columns of a log (CSV, Parquet or MCAP) against its time column: the stamps [s] and each
/// wanted column's values in the scene's units with the dimension its header gave, each
/// column any of its `Dimension`s (the first for a header without a unit).
#[allow(clippy::type_complexity)]
pub fn read_columns(
    file: &Path,
    time: &str,
    wanted: &[(&str, Vec<Dimension>)],
) -> Result<(Vec<f64>, Vec<(Vec<f64>, Dimension)>), LogError> {
    Log::open(file)?.read(time, wanted)
}

/// One column of a log as a run's input (`[disturbance]` or `[base] kind = "table"`): its
/// time stamps and its values in the scene's units.
#[derive(Clone, Debug, PartialEq)]
pub struct InputColumn {
    pub path: PathBuf,
    /// Time stamps [s], strictly increasing: the log's, then (`on_run_clock`) the run's.
    pub t: Vec<f64>,
    pub values: Vec<f64>,
    /// What the header's unit says the values are (the first allowed one without a unit).
    pub dimension: Dimension,
}

impl InputColumn {
    /// Reads `column` of `file` against the time column `time`; the column may be any of
    /// `dimensions`, the first being the scene's unit for a header without one.
    pub fn read(
        file: &Path,
        time: &str,
        column: &str,
        dimensions: &[Dimension],
    ) -> Result<Self, LogError> {
        let (t, mut columns) = read_columns(file, time, &[(column, dimensions.to_vec())])?;
        let (values, dimension) = columns.remove(0);
        Ok(InputColumn {
            path: file.to_path_buf(),
            t,
            values,
            dimension,
        })
    }

    /// The stamps on the run's clock: t = log time − start + delay.
    pub fn on_run_clock(mut self, start: Option<f64>, delay: f64) -> Self {
        let start = start.unwrap_or(self.t[0]);
        for t in &mut self.t {
            *t = *t - start + delay;
        }
        self
    }

    /// The run's time its last sample is at [s].
    pub fn end(&self) -> f64 {
        self.t.last().copied().unwrap_or(0.0)
    }
}

/// A log in memory, whatever its format: its header and its rows, each with its place in
/// the file (a CSV line; a Parquet row, an MCAP time stamp counted from 1) and its cells.
struct Log {
    head: Head,
    rows: Vec<(usize, Vec<Cell>)>,
}

/// One value of a log as it was written.
enum Cell {
    /// A CSV field, parsed when read.
    Text(String),
    Number(f64),
    /// No value here: a Parquet null, an MCAP topic without a message at this time.
    Missing,
}

/// A log's header: the file, each column's name and its unit as written, and its line
/// (a CSV's; 0 for the formats without one).
struct Head {
    file: PathBuf,
    columns: Vec<(String, Option<String>)>,
    header_line: Option<usize>,
    /// "line" for a CSV, "row" for Parquet and MCAP.
    place: &'static str,
}

impl std::ops::Deref for Log {
    type Target = Head;
    fn deref(&self) -> &Head {
        &self.head
    }
}

impl Log {
    /// Reads a log by its extension: `.parquet`, `.mcap` (JSON channels: a column is
    /// `topic/field`, or `field` where one topic has it; `t` is each message's log time),
    /// else CSV.
    fn open(file: &Path) -> Result<Self, LogError> {
        let fail = |message: String| LogError {
            file: file.to_path_buf(),
            line: None,
            column: None,
            message,
        };
        match file.extension().and_then(|e| e.to_str()) {
            Some("parquet") => {
                Self::parquet(file).map_err(|e| fail(format!("cannot read the Parquet log: {e}")))
            }
            Some("mcap") => {
                Self::mcap(file).map_err(|e| fail(format!("cannot read the MCAP log: {e}")))
            }
            _ => Self::csv(file),
        }
    }

    /// A log of a format without lines (Parquet, MCAP): errors name the row.
    fn of_rows(
        file: &Path,
        columns: Vec<(String, Option<String>)>,
        rows: Vec<(usize, Vec<Cell>)>,
    ) -> Self {
        Log {
            head: Head {
                file: file.to_path_buf(),
                columns,
                header_line: None,
                place: "row",
            },
            rows,
        }
    }

    fn csv(file: &Path) -> Result<Self, LogError> {
        let fail = |line: Option<usize>, message: String| LogError {
            file: file.to_path_buf(),
            line,
            column: None,
            message,
        };
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_path(file)
            .map_err(|e| fail(None, format!("cannot read the log: {e}")))?;
        let header = reader
            .headers()
            .map_err(|e| fail(None, format!("cannot read the log's header: {e}")))?
            .clone();
        let columns = header.iter().map(split_unit).collect();
        // The reader stands at the line after the header.
        let header_line = (reader.position().line() as usize).saturating_sub(1).max(1);
        let mut rows = vec![];
        for record in reader.records() {
            let record =
                record.map_err(|e| fail(e.position().map(|p| p.line() as usize), e.to_string()))?;
            let line = record.position().map_or(0, |p| p.line() as usize);
            rows.push((
                line,
                record.iter().map(|f| Cell::Text(f.to_string())).collect(),
            ));
        }
        Ok(Log {
            head: Head {
                file: file.to_path_buf(),
                columns,
                header_line: Some(header_line),
                place: "line",
            },
            rows,
        })
    }

    /// A Parquet file's numeric columns (floats and integers), a header `name [unit]` as in
    /// a CSV.
    fn parquet(file: &Path) -> Result<Self, Box<dyn std::error::Error>> {
        use arrow_array::{cast::AsArray, types, Array};
        let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(
            std::fs::File::open(file)?,
        )?
        .build()?;
        let mut columns = vec![];
        let mut rows: Vec<(usize, Vec<Cell>)> = vec![];
        for batch in reader {
            let batch = batch?;
            if columns.is_empty() {
                columns = batch
                    .schema()
                    .fields()
                    .iter()
                    .map(|f| split_unit(f.name()))
                    .collect();
            }
            let first = rows.len();
            rows.extend((0..batch.num_rows()).map(|r| (first + r + 1, vec![])));
            for col in batch.columns() {
                let value = |r: usize| -> Option<f64> {
                    if col.is_null(r) {
                        return None;
                    }
                    match col.data_type() {
                        arrow_schema::DataType::Float64 => {
                            Some(col.as_primitive::<types::Float64Type>().value(r))
                        }
                        arrow_schema::DataType::Float32 => {
                            Some(col.as_primitive::<types::Float32Type>().value(r) as f64)
                        }
                        arrow_schema::DataType::Int64 => {
                            Some(col.as_primitive::<types::Int64Type>().value(r) as f64)
                        }
                        arrow_schema::DataType::Int32 => {
                            Some(col.as_primitive::<types::Int32Type>().value(r) as f64)
                        }
                        arrow_schema::DataType::UInt64 => {
                            Some(col.as_primitive::<types::UInt64Type>().value(r) as f64)
                        }
                        arrow_schema::DataType::UInt32 => {
                            Some(col.as_primitive::<types::UInt32Type>().value(r) as f64)
                        }
                        _ => None,
                    }
                };
                for r in 0..batch.num_rows() {
                    rows[first + r]
                        .1
                        .push(value(r).map_or(Cell::Missing, Cell::Number));
                }
            }
        }
        Ok(Log::of_rows(file, columns, rows))
    }

    /// An MCAP file's JSON channels: a column per topic and top-level number field,
    /// `topic/field`, and `t`, the log time [ns]; one row per log time, the messages of
    /// every topic at it together.
    fn mcap(file: &Path) -> Result<Self, Box<dyn std::error::Error>> {
        let bytes = std::fs::read(file)?;
        let mut columns: Vec<(String, Option<String>)> = vec![("t".into(), Some("ns".into()))];
        let mut index = std::collections::HashMap::new();
        let mut by_time: BTreeMap<u64, Vec<(usize, f64)>> = BTreeMap::new();
        for m in mcap::MessageStream::new(&bytes)? {
            let m = m?;
            if m.channel.message_encoding != "json" {
                continue;
            }
            let Ok(serde_json::Value::Object(o)) = serde_json::from_slice(&m.data) else {
                continue;
            };
            let cells = by_time.entry(m.log_time).or_default();
            for (key, v) in o {
                let Some(v) = v.as_f64() else { continue };
                let name = format!("{}/{key}", m.channel.topic);
                let n = columns.len();
                let i = *index.entry(name.clone()).or_insert_with(|| {
                    columns.push(split_unit(&name));
                    n
                });
                cells.push((i, v));
            }
        }
        let rows = by_time
            .into_iter()
            .enumerate()
            .map(|(r, (t, cells))| {
                let mut row: Vec<Cell> = (0..columns.len()).map(|_| Cell::Missing).collect();
                row[0] = Cell::Number(t as f64);
                for (i, v) in cells {
                    row[i] = Cell::Number(v);
                }
                (r + 1, row)
            })
            .collect();
        Ok(Log::of_rows(file, columns, rows))
    }
}

impl Head {
    /// An error at a row's place: a CSV's line, or "row k" in the message.
    fn at(&self, place: usize, column: Option<&str>, message: String) -> LogError {
        if self.place == "line" {
            self.fail(Some(place), column, message)
        } else {
            self.fail(None, column, format!("row {place}: {message}"))
        }
    }

    fn fail(&self, line: Option<usize>, column: Option<&str>, message: String) -> LogError {
        LogError {
            file: self.file.clone(),
            line,
            column: column.map(str::to_string),
            message,
        }
    }

    /// Column `name`, or the one column `topic/name` (an MCAP field one topic has).
    fn find(&self, name: &str) -> Option<usize> {
        let exact = self.columns.iter().position(|(n, _)| n == name);
        let suffix = format!("/{name}");
        let mut by_field =
            (0..self.columns.len()).filter(|&i| self.columns[i].0.ends_with(&suffix));
        exact.or_else(|| match (by_field.next(), by_field.next()) {
            (Some(i), None) => Some(i),
            _ => None,
        })
    }

    /// The index of column `name`, or an error listing the log's columns.
    fn column(&self, name: &str) -> Result<usize, LogError> {
        self.find(name).ok_or_else(|| {
            self.fail(
                self.header_line,
                Some(name),
                format!(
                    "is not a column of the log (its columns: {})",
                    self.columns
                        .iter()
                        .map(|c| c.0.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        })
    }

    /// The factor from column i's unit to the scene's, and its dimension: one of `dims`.
    fn unit(&self, i: usize, dims: &[Dimension]) -> Result<(f64, Dimension), LogError> {
        let (name, unit) = &self.columns[i];
        let Some(u) = unit else {
            return Ok((1.0, dims[0]));
        };
        match UNITS.iter().find(|(n, _, _)| n == u) {
            Some((_, d, f)) if dims.contains(d) => Ok((*f, *d)),
            Some(_) => Err(self.fail(
                self.header_line,
                Some(name),
                format!(
                    "unit `{u}` is not {}",
                    dims.iter()
                        .map(|d| d.name())
                        .collect::<Vec<_>>()
                        .join(" or ")
                ),
            )),
            None => Err(self.fail(
                self.header_line,
                Some(name),
                format!(
                    "unknown unit `{u}`: the units are {}",
                    UNITS.iter().map(|u| u.0).collect::<Vec<_>>().join(", ")
                ),
            )),
        }
    }
}

impl Log {
    /// The time stamps [s] (strictly increasing, at least two) and each wanted column's
    /// values in the scene's units, with the dimension its unit gave.
    #[allow(clippy::type_complexity)]
    fn read(
        &self,
        time: &str,
        wanted: &[(&str, Vec<Dimension>)],
    ) -> Result<(Vec<f64>, Vec<(Vec<f64>, Dimension)>), LogError> {
        let ti = self.column(time)?;
        let (t_factor, _) = self.unit(ti, &[Dimension::Time])?;
        let mut picked = vec![];
        for (col, dims) in wanted {
            let i = self.column(col)?;
            let (f, d) = self.unit(i, dims)?;
            picked.push((*col, i, f, d));
        }
        let mut t = vec![];
        let mut values: Vec<Vec<f64>> = vec![vec![]; picked.len()];
        for (place, cells) in &self.rows {
            let number = |i: usize, name: &str| -> Result<f64, LogError> {
                let (v, text) = match cells.get(i) {
                    Some(Cell::Text(text)) => (text.parse::<f64>().ok(), format!("`{text}`")),
                    Some(Cell::Number(v)) => (Some(*v), format!("{v}")),
                    Some(Cell::Missing) | None => {
                        let why =
                            "has no value here (a null, or no message of its topic at this time)";
                        return Err(self.at(*place, Some(name), why.into()));
                    }
                };
                match v {
                    Some(v) if v.is_finite() => Ok(v),
                    _ => Err(self.at(*place, Some(name), format!("{text} is not a finite number"))),
                }
            };
            let stamp = number(ti, time)? * t_factor;
            if let Some(&prev) = t.last() {
                if stamp <= prev {
                    return Err(self.at(
                        *place,
                        Some(time),
                        format!("time {stamp} s is not after the {} before's {prev} s: time stamps must increase", self.place),
                    ));
                }
            }
            t.push(stamp);
            for (k, (col, i, f, _)) in picked.iter().enumerate() {
                values[k].push(number(*i, col)? * f);
            }
        }
        if t.len() < 2 {
            return Err(self.fail(
                None,
                None,
                format!("has {} rows of data: a log needs at least 2", t.len()),
            ));
        }
        let dims = picked.iter().map(|p| p.3);
        Ok((t, values.into_iter().zip(dims).collect()))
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
