//! Figures of a run's CSV without a viewer: PNG and SVG files laid out like the thesis's
//! time-response figures (stacked x1/u1/u2, v1 and s1 over t) and its phase plane (v1 over x1).
//!
//! The CSV is read twice, streaming: the first pass validates it and finds the time span, the
//! second keeps per time bucket the extremes of each series, so a few million rows cost a
//! few hundred kB and chattering stays visible as a filled band instead of being aliased away.

use crate::run::CSV_COLUMNS;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::error::Error;
use std::path::{Path, PathBuf};

pub mod compare;
pub mod sweep;

/// Time buckets per signal; each keeps its min and max, so at most 2 · BUCKETS points drawn.
const BUCKETS: usize = 5000;
/// Time buckets of the phase plane; each keeps the extremes of x1 and of v1 (four points).
const PHASE_BUCKETS: usize = 2500;
/// Up to this many rows every row is drawn.
const KEEP_ALL: u64 = 2 * BUCKETS as u64;

/// The columns of [`CSV_COLUMNS`] the figures need, in the order of [`Row`]'s fields.
const NEEDED: [&str; 6] = ["t", "x1", "v1", "u1", "u2", "s1"];

const SIGNALS_SIZE: (u32, u32) = (1200, 1000);
const PHASE_SIZE: (u32, u32) = (900, 800);
pub(crate) const FONT: &str = "sans-serif";

/// Why a figure could not be made; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("cannot read {}: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}{}: not a fours run CSV (columns {}): {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default(), CSV_COLUMNS.join(","))]
    Format {
        path: PathBuf,
        line: Option<u64>,
        message: String,
    },
    #[error("cannot write {}: {message}", path.display())]
    Write { path: PathBuf, message: String },
    #[error("{}: not a sweep table: {message}", path.display())]
    Table { path: PathBuf, message: String },
}

/// One CSV row: t, x1, v1, u1, u2, s1.
type Row = [f64; 6];

struct CsvRows {
    path: PathBuf,
    reader: csv::Reader<std::io::Take<std::fs::File>>,
    columns: [usize; 6],
    record: csv::StringRecord,
}

impl CsvRows {
    fn open(path: &Path) -> Result<Self, PlotError> {
        let format = |line, message| PlotError::Format {
            path: path.to_path_buf(),
            line,
            message,
        };
        let read = |source| PlotError::Read {
            path: path.to_path_buf(),
            source,
        };
        let mut file = std::fs::File::open(path).map_err(read)?;
        let (whole, _) = whole_lines(&mut file).map_err(read)?;
        let mut reader = csv::ReaderBuilder::new().from_reader(std::io::Read::take(file, whole));
        let headers = reader
            .headers()
            .map_err(|e| format(Some(1), e.to_string()))?
            .clone();
        let find = |name: &str| headers.iter().position(|h| h.trim() == name);
        let missing: Vec<&str> = NEEDED.into_iter().filter(|n| find(n).is_none()).collect();
        if !missing.is_empty() {
            return Err(format(
                Some(1),
                format!("missing column(s) {}", missing.join(", ")),
            ));
        }
        Ok(CsvRows {
            path: path.to_path_buf(),
            reader,
            columns: NEEDED.map(|n| find(n).expect("checked above")),
            record: csv::StringRecord::new(),
        })
    }

    /// The next row, or None at the end of the file.
    fn next_row(&mut self) -> Result<Option<Row>, PlotError> {
        let format = |line, message| PlotError::Format {
            path: self.path.clone(),
            line,
            message,
        };
        let more = self.reader.read_record(&mut self.record).map_err(|e| {
            let line = e.position().map(|p| p.line());
            format(line, e.to_string())
        })?;
        if !more {
            return Ok(None);
        }
        let line = self.record.position().map(|p| p.line());
        let mut row = [0.0; 6];
        for (k, &c) in self.columns.iter().enumerate() {
            let cell = self.record.get(c).unwrap_or("").trim();
            row[k] = cell.parse().map_err(|_| {
                format(
                    line,
                    format!("column `{}`: `{cell}` is not a number", NEEDED[k]),
                )
            })?;
        }
        Ok(Some(row))
    }
}

/// The length of the file's whole lines (up to its last newline, or all of a file without
/// one) and the bytes after them: a killed run's partial last row. Leaves the file at its start.
fn whole_lines(file: &mut std::fs::File) -> std::io::Result<(u64, u64)> {
    use std::io::{Read, Seek, SeekFrom};
    const TAIL: u64 = 1 << 16;
    let len = file.metadata()?.len();
    let from = len.saturating_sub(TAIL);
    file.seek(SeekFrom::Start(from))?;
    let mut tail = vec![];
    file.read_to_end(&mut tail)?;
    file.seek(SeekFrom::Start(0))?;
    Ok(match tail.iter().rposition(|&b| b == b'\n') {
        Some(i) => (from + i as u64 + 1, len - from - i as u64 - 1),
        None => (len, 0),
    })
}

/// The extremes of one series within one time bucket, as (t, value).
#[derive(Clone, Copy)]
struct Extremes {
    min: (f64, f64),
    max: (f64, f64),
}

impl Extremes {
    const EMPTY: Extremes = Extremes {
        min: (f64::NAN, f64::INFINITY),
        max: (f64::NAN, f64::NEG_INFINITY),
    };

    fn push(&mut self, t: f64, v: f64) {
        if v < self.min.1 {
            self.min = (t, v);
        }
        if v > self.max.1 {
            self.max = (t, v);
        }
    }
}

/// One series, either every point or the extremes per time bucket.
struct Series {
    all: Option<Vec<(f64, f64)>>,
    buckets: Vec<Extremes>,
}

impl Series {
    fn new(keep_all: bool) -> Self {
        Series {
            all: keep_all.then(Vec::new),
            buckets: if keep_all {
                vec![]
            } else {
                vec![Extremes::EMPTY; BUCKETS]
            },
        }
    }

    fn push(&mut self, bucket: usize, t: f64, v: f64) {
        if !v.is_finite() {
            return;
        }
        match &mut self.all {
            Some(all) => all.push((t, v)),
            None => self.buckets[bucket].push(t, v),
        }
    }

    /// The kept points in time order.
    fn points(self) -> Vec<(f64, f64)> {
        if let Some(all) = self.all {
            return all;
        }
        let mut out = Vec::with_capacity(2 * self.buckets.len());
        for b in self.buckets {
            if b.min.0.is_nan() {
                continue;
            }
            let (first, second) = if b.min.0 <= b.max.0 {
                (b.min, b.max)
            } else {
                (b.max, b.min)
            };
            out.push(first);
            if second != first {
                out.push(second);
            }
        }
        out
    }
}

/// The phase plane per time bucket: the points where x1 and v1 are extreme.
struct Phase {
    all: Option<Vec<(f64, f64)>>,
    /// Per bucket: (t, x1, v1) at min x1, max x1, min v1, max v1.
    buckets: Vec<[(f64, f64, f64); 4]>,
}

impl Phase {
    const EMPTY: [(f64, f64, f64); 4] = [
        (f64::NAN, f64::INFINITY, 0.0),
        (f64::NAN, f64::NEG_INFINITY, 0.0),
        (f64::NAN, 0.0, f64::INFINITY),
        (f64::NAN, 0.0, f64::NEG_INFINITY),
    ];

    fn new(keep_all: bool) -> Self {
        Phase {
            all: keep_all.then(Vec::new),
            buckets: if keep_all {
                vec![]
            } else {
                vec![Self::EMPTY; PHASE_BUCKETS]
            },
        }
    }

    fn push(&mut self, bucket: usize, t: f64, x: f64, v: f64) {
        if !(x.is_finite() && v.is_finite()) {
            return;
        }
        let Some(b) = self.buckets.get_mut(bucket) else {
            if let Some(all) = &mut self.all {
                all.push((x, v));
            }
            return;
        };
        let p = (t, x, v);
        if x < b[0].1 {
            b[0] = p;
        }
        if x > b[1].1 {
            b[1] = p;
        }
        if v < b[2].2 {
            b[2] = p;
        }
        if v > b[3].2 {
            b[3] = p;
        }
    }

    fn points(self) -> Vec<(f64, f64)> {
        if let Some(all) = self.all {
            return all;
        }
        let mut out = Vec::with_capacity(4 * self.buckets.len());
        for mut b in self.buckets {
            if b[0].0.is_nan() {
                continue;
            }
            b.sort_by(|p, q| p.0.total_cmp(&q.0));
            let mut last = None;
            for p in b {
                if last != Some(p.0) {
                    out.push((p.1, p.2));
                    last = Some(p.0);
                }
            }
        }
        out
    }
}

/// What the figures draw, reduced from the whole CSV.
struct Data {
    t: (f64, f64),
    x1: Vec<(f64, f64)>,
    u1: Vec<(f64, f64)>,
    u2: Vec<(f64, f64)>,
    v1: Vec<(f64, f64)>,
    s1: Vec<(f64, f64)>,
    phase: Vec<(f64, f64)>,
    start: Option<(f64, f64)>,
    /// What was left out of a killed run's file.
    cut: Option<String>,
}

/// The rows of a run's CSV, or of its MCAP recording (the `/signals/displacement`,
/// `velocity` and `switch` channels joined by sample index).
enum Source {
    Csv(PathBuf),
    Rows(Vec<Row>),
}

/// A source's rows and what was cut off its end (a killed run's unfinished tail).
struct Opened {
    source: Source,
    cut: Option<String>,
}

impl Source {
    fn open(path: &Path) -> Result<Opened, PlotError> {
        let rows = |(rows, cut)| Opened {
            source: Source::Rows(rows),
            cut,
        };
        if path.extension().is_some_and(|e| e == "mcap") {
            return mcap_rows(path).map(rows);
        }
        if path.extension().is_some_and(|e| e == "rrd") {
            return rrd_rows(path).map(rows);
        }
        let mut file = std::fs::File::open(path).map_err(|source| PlotError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let (_, tail) = whole_lines(&mut file).map_err(|source| PlotError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Opened {
            source: Source::Csv(path.to_path_buf()),
            cut: (tail > 0).then(|| format!("a partial last row of {tail} bytes")),
        })
    }

    /// One pass over the rows.
    fn rows(&self) -> Result<Box<dyn Iterator<Item = Result<Row, PlotError>> + '_>, PlotError> {
        match self {
            Source::Csv(path) => {
                let mut rows = CsvRows::open(path)?;
                Ok(Box::new(std::iter::from_fn(move || {
                    rows.next_row().transpose()
                })))
            }
            Source::Rows(rows) => Ok(Box::new(rows.iter().map(|r| Ok(*r)))),
        }
    }
}

/// The rows of an .rrd recording: the scalar entities joined on the `sample` timeline; and
/// the decoding error a killed run's tail stopped it at.
fn rrd_rows(path: &Path) -> Result<(Vec<Row>, Option<String>), PlotError> {
    let format = |message: String| PlotError::Format {
        path: path.to_path_buf(),
        line: None,
        message,
    };
    let mut rows: std::collections::BTreeMap<i64, Row> = Default::default();
    let mut cut = None;
    for (k, entity) in [
        "displacement/x1",
        "velocity/v1",
        "displacement/u1",
        "displacement/u2",
        "switch/s1",
    ]
    .iter()
    .enumerate()
    {
        let (values, err) = fours_record::read::rrd_scalars(path, &format!("signals/{entity}"));
        match (err, values.is_empty()) {
            (Some(e), true) => return Err(format(e.source.to_string())),
            (Some(e), false) => cut = Some(e.source.to_string()),
            (None, _) => {}
        }
        for (n, v) in values {
            rows.entry(n).or_insert([f64::NAN; 6])[k + 1] = v;
        }
    }
    let (times, _) = fours_record::read::rrd_times(path);
    for (n, t) in times {
        if let Some(r) = rows.get_mut(&n) {
            r[0] = t;
        }
    }
    if rows.is_empty() {
        return Err(format(
            "no /signals/displacement/x1 entity: not a recording of fours".into(),
        ));
    }
    Ok((rows.into_values().collect(), cut))
}

/// The rows of an MCAP recording, and the error a killed run's tail stopped reading at.
fn mcap_rows(path: &Path) -> Result<(Vec<Row>, Option<String>), PlotError> {
    let format = |message: String| PlotError::Format {
        path: path.to_path_buf(),
        line: None,
        message,
    };
    let (messages, err) = fours_record::read::mcap_signals(path);
    let cut = match (err, messages.is_empty()) {
        (Some(e), true) => return Err(format(e.source.to_string())),
        (e, _) => e.map(|e| e.source.to_string()),
    };
    let mut rows: std::collections::BTreeMap<u64, Row> = Default::default();
    let num = |m: &serde_json::Map<String, serde_json::Value>, k: &str| {
        m.get(k).and_then(|v| v.as_f64()).unwrap_or(f64::NAN)
    };
    for (group, _, m) in &messages {
        let n = m.get("n").and_then(|v| v.as_u64()).unwrap_or(0);
        let row = rows.entry(n).or_insert([f64::NAN; 6]);
        row[0] = num(m, "t");
        match group.as_str() {
            "displacement" => {
                row[1] = num(m, "x1");
                row[3] = num(m, "u1");
                row[4] = num(m, "u2");
            }
            "velocity" => row[2] = num(m, "v1"),
            "switch" => row[5] = num(m, "s1"),
            _ => {}
        }
    }
    if rows.is_empty() {
        return Err(format(
            "no /signals/displacement messages: not a recording of fours".into(),
        ));
    }
    Ok((rows.into_values().collect(), cut))
}

/// Whether an MCAP recording is of a rotational scene (from the scene it carries).
pub fn mcap_is_rotational(path: &Path) -> bool {
    let Ok(bytes) = std::fs::read(path) else {
        return false;
    };
    let Ok(Some(summary)) = mcap::Summary::read(&bytes) else {
        return false;
    };
    summary.attachment_indexes.iter().any(|a| {
        mcap::read::attachment(&bytes, a)
            .ok()
            .and_then(|a| String::from_utf8(a.data.into_owned()).ok())
            .and_then(|t| t.parse::<toml::Table>().ok())
            .and_then(|t| t.get("plant").and_then(|p| p.as_table()).cloned())
            .is_some_and(|p| {
                p.get("rotational").and_then(|r| r.as_bool()) == Some(true)
                    || p.get("kind").and_then(|k| k.as_str()) == Some("rig")
            })
    })
}

fn read(path: &Path) -> Result<Data, PlotError> {
    let csv = path;
    let Opened { source, cut } = Source::open(path)?;
    // Pass 1: validate every row and find the time span.
    let (mut n, mut t0, mut t1) = (0u64, f64::INFINITY, f64::NEG_INFINITY);
    for r in source.rows()? {
        let r = r?;
        n += 1;
        if r[0].is_finite() {
            t0 = t0.min(r[0]);
            t1 = t1.max(r[0]);
        }
    }
    if n == 0 || t0 > t1 {
        return Err(PlotError::Format {
            path: csv.to_path_buf(),
            line: None,
            message: "no rows with a finite time".into(),
        });
    }
    // Pass 2: keep every row, or the extremes per time bucket.
    let keep_all = n <= KEEP_ALL;
    let [mut x1, mut v1, mut u1, mut u2, mut s1] = std::array::from_fn(|_| Series::new(keep_all));
    let mut phase = Phase::new(keep_all);
    let mut start = None;
    let span = (t1 - t0).max(f64::MIN_POSITIVE);
    for r in source.rows()? {
        let [t, x, v, a, b, s] = r?;
        if !t.is_finite() {
            continue;
        }
        if start.is_none() && x.is_finite() && v.is_finite() {
            start = Some((x, v));
        }
        let f = (t - t0) / span;
        let bucket = ((f * BUCKETS as f64) as usize).min(BUCKETS - 1);
        x1.push(bucket, t, x);
        v1.push(bucket, t, v);
        u1.push(bucket, t, a);
        u2.push(bucket, t, b);
        s1.push(bucket, t, s);
        let pb = if keep_all {
            usize::MAX
        } else {
            ((f * PHASE_BUCKETS as f64) as usize).min(PHASE_BUCKETS - 1)
        };
        phase.push(pb, t, x, v);
    }
    Ok(Data {
        t: (t0, t1),
        x1: x1.points(),
        u1: u1.points(),
        u2: u2.points(),
        v1: v1.points(),
        s1: steps(&s1.points()),
        phase: phase.points(),
        start,
        cut,
    })
}

/// A step line through the points: the value holds until the next point (zero-order hold).
fn steps(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(2 * points.len());
    for (i, &p) in points.iter().enumerate() {
        if i > 0 {
            out.push((p.0, points[i - 1].1));
        }
        out.push(p);
    }
    out
}

/// The axis range of some values with a margin; a flat series gets a visible band.
fn range<'a>(series: impl IntoIterator<Item = &'a [(f64, f64)]>, y: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for p in s {
            let v = if y { p.1 } else { p.0 };
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo > hi {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else if hi != 0.0 {
        0.1 * hi.abs()
    } else {
        1.0
    };
    (lo - pad, hi + pad)
}

/// The corner of the plot with the fewest points, for the legend (upper right on a tie).
fn emptiest_corner(
    series: &[&[(f64, f64)]],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> SeriesLabelPosition {
    use SeriesLabelPosition::*;
    let mut count = [0usize; 4];
    for p in series.iter().flat_map(|s| s.iter()) {
        let fx = (p.0 - x0) / (x1 - x0);
        let fy = (p.1 - y0) / (y1 - y0);
        // About the legend's size: a sixth of the width, a quarter of the height.
        let (left, right) = (fx < 1.0 / 6.0, fx > 5.0 / 6.0);
        let (low, high) = (fy < 0.25, fy > 0.75);
        for (k, inside) in [high && right, high && left, low && right, low && left]
            .into_iter()
            .enumerate()
        {
            count[k] += inside as usize;
        }
    }
    let best = (0..4).min_by_key(|&k| count[k]).unwrap_or(0);
    [UpperRight, UpperLeft, LowerRight, LowerLeft][best].clone()
}

/// Tick labels for an axis from `lo` to `hi`: as few digits as the span needs ("10", not
/// "10.0"), exponents for very small or large numbers, and no "-0".
pub(crate) fn tick_format(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let span = (hi - lo).abs().max(f64::MIN_POSITIVE);
    let big = lo.abs().max(hi.abs());
    let exponent = big >= 1e6 || span < 1e-4;
    let decimals = (3.0 - span.log10().floor()).clamp(0.0, 12.0) as usize;
    move |&v| {
        if v.abs() < 1e-9 * span {
            return "0".into();
        }
        if exponent {
            let s = format!("{v:.3e}");
            let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
            return format!("{}e{exp}", trim_zeros(mantissa));
        }
        trim_zeros(&format!("{v:.decimals$}")).to_string()
    }
}

fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// Symbols and units of a translational or a rotational scene.
struct Names {
    x1: &'static str,
    v1: &'static str,
    len: &'static str,
    vel: &'static str,
}

impl Names {
    fn new(rotational: bool) -> Self {
        if rotational {
            Names {
                x1: "θ₁",
                // ab_glyph does not place a combining dot (θ̇) over the glyph.
                v1: "dθ₁/dt",
                len: "rad",
                vel: "rad/s",
            }
        } else {
            Names {
                x1: "x₁",
                v1: "v₁",
                len: "m",
                vel: "m/s",
            }
        }
    }
}

type DrawResult = Result<(), Box<dyn Error>>;

const X1_COLOR: RGBColor = RGBColor(0, 70, 200);
const U1_COLOR: RGBColor = RGBColor(210, 30, 30);
const U2_COLOR: RGBColor = RGBColor(0, 140, 60);

fn draw_signals<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    d: &Data,
    title: &str,
    names: &Names,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let area = root.titled(title, (FONT, 22))?;
    let h = area.dim_in_pixel().1 as i32;
    // The bottom panel also holds the time axis, so it gets the extra height.
    let (top, rest) = area.split_vertically(h * 44 / 100);
    let (mid, bottom) = rest.split_vertically(h * 28 / 100);
    let (t0, t1) = d.t;
    let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
    let label_style = (FONT, 16);
    let ft = tick_format(t0, t1);

    let (y0, y1) = range([&d.x1[..], &d.u1[..], &d.u2[..]], true);
    let fy = tick_format(y0, y1);
    let mut c = ChartBuilder::on(&top)
        .margin(8)
        .margin_right(24)
        .x_label_area_size(24)
        .y_label_area_size(90)
        .build_cartesian_2d(t0..t1, y0..y1)?;
    c.configure_mesh()
        .y_desc(format!("{}, u₁, u₂ [{}]", names.x1, names.len))
        .y_labels(7)
        .x_label_formatter(&ft)
        .y_label_formatter(&fy)
        .label_style(label_style)
        .axis_desc_style((FONT, 18))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    for (points, color, label) in [
        (&d.x1, X1_COLOR, names.x1),
        (&d.u1, U1_COLOR, "u₁"),
        (&d.u2, U2_COLOR, "u₂"),
    ] {
        c.draw_series(LineSeries::new(points.iter().copied(), color))?
            .label(label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], color.stroke_width(2)));
    }
    c.configure_series_labels()
        .position(emptiest_corner(&[&d.x1, &d.u1, &d.u2], (t0, t1), (y0, y1)))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 16))
        .draw()?;

    let (y0, y1) = range([&d.v1[..]], true);
    let fy = tick_format(y0, y1);
    let mut c = ChartBuilder::on(&mid)
        .margin(8)
        .margin_right(24)
        .x_label_area_size(24)
        .y_label_area_size(90)
        .build_cartesian_2d(t0..t1, y0..y1)?;
    c.configure_mesh()
        .y_desc(format!("{} [{}]", names.v1, names.vel))
        .y_labels(6)
        .x_label_formatter(&ft)
        .y_label_formatter(&fy)
        .label_style(label_style)
        .axis_desc_style((FONT, 18))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    c.draw_series(LineSeries::new(d.v1.iter().copied(), X1_COLOR))?;

    let mut c = ChartBuilder::on(&bottom)
        .margin(8)
        .margin_right(24)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(t0..t1, -0.25f64..1.25f64)?;
    c.configure_mesh()
        .x_desc("t [s]")
        .y_desc("s₁")
        .label_style(label_style)
        .axis_desc_style((FONT, 18))
        // Two labels fall on 0 and 1, the only values of s1.
        .y_labels(2)
        .y_label_formatter(&|v| format!("{v:.0}"))
        .x_label_formatter(&ft)
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    c.draw_series(LineSeries::new(d.s1.iter().copied(), BLACK))?;
    Ok(())
}

fn draw_phase<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    d: &Data,
    title: &str,
    names: &Names,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let area = root.titled(title, (FONT, 20))?;
    let (x0, x1) = range([&d.phase[..]], false);
    let (y0, y1) = range([&d.phase[..]], true);
    let (fx, fy) = (tick_format(x0, x1), tick_format(y0, y1));
    let mut c = ChartBuilder::on(&area)
        .margin(10)
        .margin_right(30)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    c.configure_mesh()
        .x_desc(format!("{} [{}]", names.x1, names.len))
        .y_desc(format!("{} [{}]", names.v1, names.vel))
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    c.draw_series(LineSeries::new(d.phase.iter().copied(), X1_COLOR))?
        .label("trajectory")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 24, y)], X1_COLOR.stroke_width(2)));
    if let Some(s) = d.start {
        c.draw_series([Circle::new(s, 5, U1_COLOR.filled())])?
            .label("start")
            .legend(|(x, y)| Circle::new((x + 12, y), 5, U1_COLOR.filled()));
    }
    c.configure_series_labels()
        .position(emptiest_corner(&[&d.phase], (x0, x1), (y0, y1)))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 16))
        .draw()?;
    Ok(())
}

#[derive(Clone, Copy)]
enum Figure {
    Signals,
    Phase,
}

/// Draws one figure and writes its file.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: Figure,
    d: &Data,
    title: &str,
    names: &Names,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    match fig {
        Figure::Signals => draw_signals(root, d, title, names)?,
        Figure::Phase => draw_phase(root, d, title, names)?,
    }
    root.present()?;
    Ok(())
}

pub(crate) fn write_error(path: &Path, e: Box<dyn Error>) -> PlotError {
    PlotError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// The font is bundled so figures look the same on a machine without system fonts.
pub(crate) fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

/// The figures drawn, and what was left out of a killed run's file (its partial last row,
/// or its recording's unfinished tail): everything before it is drawn.
pub struct Plotted {
    pub files: Vec<PathBuf>,
    pub cut: Option<String>,
}

/// Draws `<stem>-signals` and `<stem>-phase` as PNG and SVG into `out_dir` (created if
/// missing) and returns the files written.
pub fn plot_csv(
    csv: &Path,
    out_dir: &Path,
    title: &str,
    rotational: bool,
) -> Result<Plotted, PlotError> {
    register_font();
    let data = read(csv)?;
    let names = Names::new(rotational);
    std::fs::create_dir_all(out_dir).map_err(|e| PlotError::Write {
        path: out_dir.to_path_buf(),
        message: e.to_string(),
    })?;
    // A killed run's `<name>.csv.partial` draws as `<name>`.
    let name = csv
        .file_name()
        .map_or("run".into(), |n| n.to_string_lossy().into_owned());
    let name = name.strip_suffix(".partial").unwrap_or(&name);
    let stem = Path::new(name)
        .file_stem()
        .map_or("run".into(), |s| s.to_string_lossy().into_owned());
    let mut written = vec![];
    for (fig, size) in [(Figure::Signals, SIGNALS_SIZE), (Figure::Phase, PHASE_SIZE)] {
        let kind = match fig {
            Figure::Signals => "signals",
            Figure::Phase => "phase",
        };
        let png = out_dir.join(format!("{stem}-{kind}.png"));
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        draw(&root, fig, &data, title, &names).map_err(|e| write_error(&png, e))?;
        drop(root);
        written.push(png);
        let svg = out_dir.join(format!("{stem}-{kind}.svg"));
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw(&root, fig, &data, title, &names).map_err(|e| write_error(&svg, e))?;
        drop(root);
        written.push(svg);
    }
    Ok(Plotted {
        files: written,
        cut: data.cut,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_keep_the_extremes_in_time_order() {
        let mut s = Series::new(false);
        s.push(0, 0.0, 1.0);
        s.push(0, 1.0, -2.0);
        s.push(0, 2.0, 0.5);
        s.push(3, 3.0, 4.0);
        s.push(3, 4.0, f64::NAN);
        assert_eq!(s.points(), vec![(0.0, 1.0), (1.0, -2.0), (3.0, 4.0)]);
    }

    #[test]
    fn steps_hold_the_value_until_the_next_point() {
        let p = steps(&[(0.0, 1.0), (1.0, 0.0), (2.0, 1.0)]);
        assert_eq!(
            p,
            vec![(0.0, 1.0), (1.0, 1.0), (1.0, 0.0), (2.0, 0.0), (2.0, 1.0)]
        );
    }

    #[test]
    fn ticks_have_no_needless_digits() {
        let f = tick_format(0.0, 100.0);
        assert_eq!(
            (f(&10.0), f(&0.0), f(&-0.0)),
            ("10".into(), "0".into(), "0".into())
        );
        let f = tick_format(-0.15, 0.2);
        assert_eq!(
            (f(&0.15000000000000002), f(&-0.05)),
            ("0.15".into(), "-0.05".into())
        );
        let f = tick_format(0.0, 1e-5);
        assert_eq!(f(&2.5e-6), "2.5e-6");
        let f = tick_format(0.0, 1e6);
        assert_eq!(f(&5e5), "5e5");
    }

    #[test]
    fn flat_series_get_a_visible_range() {
        assert_eq!(range([&[(0.0, 0.0)][..]], true), (-1.0, 1.0));
        let (lo, hi) = range([&[(0.0, 2.0), (1.0, 2.0)][..]], true);
        assert!(lo < 2.0 && hi > 2.0);
    }
}
