//! Figures of a sweep table (PNG and SVG): a line plot per metric for one varied key (a
//! line per variant and scene), a heatmap per metric, variant and scene for two.
//!
//! The table is read twice, streaming: the first pass finds each key's distinct values, the
//! second averages the metric into bins along each axis (at most [`LINE_BINS`] points a line,
//! [`HEAT_BINS`]² cells a map), so memory grows with the grid's edges, not with its size.
//! Key columns are those with a dot in their name (scene keys such as `base.eta_d`).

use super::{register_font, tick_format, write_error, PlotError, FONT};
use crate::registry as metrics;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::cmp::Ordering;
use std::collections::BTreeSet;
use std::error::Error;
use std::path::{Path, PathBuf};

/// Most points of one line.
pub const LINE_BINS: usize = 4096;
/// Most cells along each axis of a heatmap.
pub const HEAT_BINS: usize = 256;

const LINE_SIZE: (u32, u32) = (1000, 650);
const HEAT_SIZE: (u32, u32) = (1000, 800);

/// An f64 ordered by `total_cmp`, for the sets of distinct key values.
#[derive(Copy, Clone, Debug, PartialEq)]
struct Key(f64);
impl Eq for Key {}
impl PartialOrd for Key {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Key {
    fn cmp(&self, o: &Self) -> Ordering {
        self.0.total_cmp(&o.0)
    }
}

/// One axis: the key's distinct values and their bins. A key of negative values spaced
/// evenly on a log scale (what `:log` makes of a negative range) is drawn as its magnitude,
/// on a log axis named `−key`.
struct Axis {
    name: String,
    values: Vec<f64>,
    bins: usize,
    log: bool,
    /// −1 for a key drawn as its magnitude.
    sign: f64,
}

impl Axis {
    fn new(name: String, set: BTreeSet<Key>, cap: usize) -> Self {
        let mut values: Vec<f64> = set.into_iter().map(|k| k.0).collect();
        let negative = values.last().is_some_and(|v| *v < 0.0);
        let sign = if negative { -1.0 } else { 1.0 };
        if negative {
            values = values.into_iter().rev().map(|v| -v).collect();
        }
        // Log spacing: values of one sign with a constant ratio (what `:log` makes).
        let log = values.len() >= 3
            && values[0] > 0.0
            && values.windows(3).all(|w| {
                let (a, b) = (w[1] / w[0], w[2] / w[1]);
                (a - b).abs() <= 1e-9 * a
            })
            && values[values.len() - 1] / values[0] > 10.0;
        if negative && !log {
            values = values.into_iter().rev().map(|v| -v).collect();
        }
        let sign = if log { sign } else { 1.0 };
        Axis {
            name: if sign < 0.0 {
                format!("−{name}")
            } else {
                name
            },
            bins: values.len().min(cap).max(1),
            values,
            log,
            sign,
        }
    }
    fn bin(&self, v: f64) -> Option<usize> {
        let v = self.sign * v;
        let i = self.values.binary_search_by(|x| x.total_cmp(&v)).ok()?;
        Some(i * self.bins / self.values.len())
    }
    /// The position of each bin: the mean of its values (geometric on a log axis).
    fn centres(&self) -> Vec<f64> {
        let mut sum = vec![0.0; self.bins];
        let mut n = vec![0usize; self.bins];
        for (i, v) in self.values.iter().enumerate() {
            let b = i * self.bins / self.values.len();
            sum[b] += if self.log { v.ln() } else { *v };
            n[b] += 1;
        }
        sum.iter()
            .zip(&n)
            .map(|(s, &k)| {
                let m = s / k.max(1) as f64;
                if self.log {
                    m.exp()
                } else {
                    m
                }
            })
            .collect()
    }
    /// Cell edges halfway between centres (geometrically on a log axis).
    fn edges(&self) -> Vec<f64> {
        let c = self.centres();
        let mid = |a: f64, b: f64| {
            if self.log {
                (a * b).sqrt()
            } else {
                0.5 * (a + b)
            }
        };
        let mut e = Vec::with_capacity(c.len() + 1);
        if c.len() == 1 {
            let w = if self.log {
                2.0
            } else {
                0.5 * c[0].abs().max(1.0)
            };
            return if self.log {
                vec![c[0] / w, c[0] * w]
            } else {
                vec![c[0] - w, c[0] + w]
            };
        }
        let first = if self.log {
            c[0] * c[0] / c[1]
        } else {
            2.0 * c[0] - c[1]
        };
        e.push(mid(first, c[0]));
        for w in c.windows(2) {
            e.push(mid(w[0], w[1]));
        }
        let n = c.len();
        let last = if self.log {
            c[n - 1] * c[n - 1] / c[n - 2]
        } else {
            2.0 * c[n - 1] - c[n - 2]
        };
        e.push(mid(c[n - 1], last));
        e
    }
}

/// Mean of the finite values per cell.
#[derive(Clone)]
struct Cells {
    sum: Vec<f64>,
    n: Vec<u32>,
}
impl Cells {
    fn new(len: usize) -> Self {
        Cells {
            sum: vec![0.0; len],
            n: vec![0; len],
        }
    }
    fn push(&mut self, i: usize, v: f64) {
        if v.is_finite() {
            self.sum[i] += v;
            self.n[i] += 1;
        }
    }
    fn mean(&self, i: usize) -> Option<f64> {
        (self.n[i] > 0).then(|| self.sum[i] / self.n[i] as f64)
    }
}

struct Columns {
    /// The `variant` and `scene` columns: together they tell a table's groups apart.
    group: Vec<usize>,
    keys: Vec<(usize, String)>,
    metrics: Vec<(usize, String)>,
}

fn table_error(path: &Path, m: impl std::fmt::Display) -> PlotError {
    PlotError::Table {
        path: path.to_path_buf(),
        message: m.to_string(),
    }
}

fn reader(path: &Path) -> Result<csv::Reader<std::fs::File>, PlotError> {
    csv::Reader::from_path(path).map_err(|e| match e.into_kind() {
        csv::ErrorKind::Io(source) => PlotError::Read {
            path: path.to_path_buf(),
            source,
        },
        other => table_error(path, format!("{other:?}")),
    })
}

fn columns(path: &Path, r: &mut csv::Reader<std::fs::File>) -> Result<Columns, PlotError> {
    let h = r.headers().map_err(|e| table_error(path, e))?.clone();
    if h.get(0) != Some("run") {
        return Err(table_error(path, "its first column is not `run`"));
    }
    let mut c = Columns {
        group: vec![],
        keys: vec![],
        metrics: vec![],
    };
    for (i, name) in h.iter().enumerate().skip(1) {
        match name {
            "variant" | "scene" => c.group.push(i),
            "status" => {}
            n if n.contains('.') => c.keys.push((i, n.to_string())),
            n => c.metrics.push((i, n.to_string())),
        }
    }
    Ok(c)
}

/// The row's group: its variant and scene, as the figures label them.
fn group_of(cols: &Columns, rec: &csv::StringRecord) -> String {
    let parts: Vec<&str> = cols.group.iter().filter_map(|&i| rec.get(i)).collect();
    parts.join(", ")
}

fn number(rec: &csv::StringRecord, i: usize) -> f64 {
    rec.get(i)
        .and_then(|s| s.parse::<f64>().ok())
        .unwrap_or(f64::NAN)
}

/// Most values a key may have to be drawn as a family of lines rather than an axis.
const SERIES_VALUES: usize = 8;
/// Most lines in one line plot.
const MAX_LINES: usize = 16;

/// How a table is drawn: which key is the x axis (and the y axis of a heatmap); every
/// other key, and the scene, tells the lines (or the maps) apart.
struct Layout {
    x: usize,
    y: Option<usize>,
    series: Vec<usize>,
}

fn layout(sets: &[BTreeSet<Key>], scenes: usize) -> Option<Layout> {
    let x = (0..sets.len()).max_by_key(|&k| (sets[k].len(), std::cmp::Reverse(k)))?;
    let series: Vec<usize> = (0..sets.len()).filter(|&k| k != x).collect();
    let lines = scenes * series.iter().map(|&k| sets[k].len()).product::<usize>();
    if series.iter().all(|&k| sets[k].len() <= SERIES_VALUES) && lines <= MAX_LINES {
        return Some(Layout { x, y: None, series });
    }
    (sets.len() == 2).then(|| Layout {
        x: 0,
        y: Some(1),
        series: vec![],
    })
}

/// Draws the sweep table's figures into `out_dir`: for each metric a line plot over the
/// key with the most values (a line per scene and per value of the other keys, when they
/// have few), else a heatmap per scene for two keys; none otherwise. Returns the files.
pub fn plot_table(table: &Path, out_dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    register_font();
    let mut r = reader(table)?;
    let cols = columns(table, &mut r)?;
    if cols.keys.is_empty() || cols.metrics.is_empty() {
        return Ok(vec![]);
    }
    // Pass 1: distinct values per key, scenes in order of appearance.
    let mut sets = vec![BTreeSet::new(); cols.keys.len()];
    let mut scenes: Vec<String> = vec![];
    for rec in r.records() {
        let rec = rec.map_err(|e| table_error(table, e))?;
        for (k, (i, _)) in cols.keys.iter().enumerate() {
            sets[k].insert(Key(number(&rec, *i)));
        }
        let s = group_of(&cols, &rec);
        if !scenes.contains(&s) {
            scenes.push(s);
        }
    }
    let Some(lay) = layout(&sets, scenes.len()) else {
        return Ok(vec![]);
    };
    let cap = if lay.y.is_some() {
        HEAT_BINS
    } else {
        LINE_BINS
    };
    let axes: Vec<Axis> = cols
        .keys
        .iter()
        .zip(sets)
        .map(|((_, n), s)| Axis::new(n.clone(), s, cap))
        .collect();
    let plane: Vec<usize> = std::iter::once(lay.x).chain(lay.y).collect();
    let cells_len = plane.iter().map(|&k| axes[k].bins).product::<usize>();
    // A group per scene and combination of the series keys' values.
    let per_scene = lay
        .series
        .iter()
        .map(|&k| axes[k].values.len())
        .product::<usize>();
    let groups = scenes.len() * per_scene;
    let label = |g: usize| {
        let mut parts = vec![];
        if !scenes[g / per_scene].is_empty() {
            parts.push(scenes[g / per_scene].clone());
        }
        let mut rest = g % per_scene;
        let mut keys = vec![];
        for &k in lay.series.iter().rev() {
            let n = axes[k].values.len();
            keys.push(format!("{} = {}", axes[k].name, axes[k].values[rest % n]));
            rest /= n;
        }
        parts.extend(keys.into_iter().rev());
        parts.join(", ")
    };
    // Pass 2: per group and metric, the mean per cell.
    let mut cells = vec![vec![Cells::new(cells_len); cols.metrics.len()]; groups];
    let mut r = reader(table)?;
    for rec in r.records() {
        let rec = rec.map_err(|e| table_error(table, e))?;
        let s = group_of(&cols, &rec);
        let Some(si) = scenes.iter().position(|x| *x == s) else {
            continue;
        };
        let bin = |k: usize| axes[k].bin(number(&rec, cols.keys[k].0));
        let mut group = si;
        let mut cell = 0;
        let mut ok = true;
        for &k in &lay.series {
            match bin(k) {
                Some(b) => group = group * axes[k].values.len() + b,
                None => ok = false,
            }
        }
        for &k in &plane {
            match bin(k) {
                Some(b) => cell = cell * axes[k].bins + b,
                None => ok = false,
            }
        }
        if !ok {
            continue;
        }
        for (m, (i, _)) in cols.metrics.iter().enumerate() {
            cells[group][m].push(cell, number(&rec, *i));
        }
    }
    std::fs::create_dir_all(out_dir).map_err(|e| PlotError::Write {
        path: out_dir.to_path_buf(),
        message: e.to_string(),
    })?;
    let stem = table
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sweep".into());
    let mut written = vec![];
    for (m, (_, metric)) in cols.metrics.iter().enumerate() {
        match lay.y {
            None => {
                let x = &axes[lay.x];
                let series: Vec<(String, Vec<(f64, f64)>)> = (0..groups)
                    .map(|g| {
                        let pts = x
                            .centres()
                            .into_iter()
                            .enumerate()
                            .filter_map(|(b, xv)| cells[g][m].mean(b).map(|y| (xv, y)))
                            .collect();
                        (label(g), pts)
                    })
                    .collect();
                let fig = Figure::Lines {
                    caption: format!("{stem}: {metric}"),
                    metric,
                    y: metric_label(metric),
                    axis: x,
                    series,
                };
                written.extend(fig.write(&out_dir.join(format!("{stem}-{metric}")), LINE_SIZE)?);
            }
            Some(_) => {
                for (g, c) in cells.iter().enumerate() {
                    let s = &scenes[g];
                    let name = if scenes.len() > 1 {
                        format!("{stem}-{}-{metric}", s.replace(", ", "-"))
                    } else {
                        format!("{stem}-{metric}")
                    };
                    let fig = Figure::Heatmap {
                        title: if s.is_empty() {
                            stem.clone()
                        } else {
                            format!("{stem}: {s}")
                        },
                        metric,
                        axes: &axes,
                        cells: &c[m],
                    };
                    written.extend(fig.write(&out_dir.join(name), HEAT_SIZE)?);
                }
            }
        }
    }
    Ok(written)
}

type DrawResult = Result<(), Box<dyn Error>>;

/// One figure, drawn on either backend.
enum Figure<'a> {
    /// Lines over an axis: a metric per variant and scene, or its distribution per group
    /// (step lines of probability density), as `y` says.
    Lines {
        caption: String,
        metric: &'a str,
        y: String,
        axis: &'a Axis,
        series: Vec<(String, Vec<(f64, f64)>)>,
    },
    Heatmap {
        title: String,
        metric: &'a str,
        axes: &'a [Axis],
        cells: &'a Cells,
    },
}

impl Figure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        match self {
            Figure::Lines {
                caption,
                metric,
                y,
                axis,
                series,
            } => draw_lines(root, caption, metric, y, axis, series)?,
            Figure::Heatmap {
                title,
                metric,
                axes,
                cells,
            } => draw_heatmap(root, title, metric, axes, cells)?,
        }
        root.present()?;
        Ok(())
    }

    /// Writes `<base>.png` and `<base>.svg`.
    fn write(&self, base: &Path, size: (u32, u32)) -> Result<Vec<PathBuf>, PlotError> {
        // Not `with_extension`: names such as `fig-6.6-x_s_max` have dots of their own.
        let with = |ext: &str| PathBuf::from(format!("{}.{ext}", base.display()));
        let png = with("png");
        self.draw(&BitMapBackend::new(&png, size).into_drawing_area())
            .map_err(|e| write_error(&png, e))?;
        let svg = with("svg");
        self.draw(&SVGBackend::new(&svg, size).into_drawing_area())
            .map_err(|e| write_error(&svg, e))?;
        Ok(vec![png, svg])
    }
}

fn metric_label(metric: &str) -> String {
    match metrics::describe(metric) {
        Some(d) => format!("{metric}: {d}"),
        None => metric.to_string(),
    }
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 70, 200),
    RGBColor(210, 30, 30),
    RGBColor(0, 140, 60),
    RGBColor(230, 140, 0),
    RGBColor(120, 50, 170),
    RGBColor(0, 160, 170),
    RGBColor(90, 90, 90),
    RGBColor(200, 60, 150),
];

fn value_range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        (0.0, 1.0)
    } else if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5 * lo.abs().max(1.0), hi + 0.5 * hi.abs().max(1.0))
    }
}

/// Lines over `axis`; `metric` names a line without a name of its own and marks the figures
/// of x_S,max and x_R,max with their line at 1.
fn draw_lines<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    caption: &str,
    metric: &str,
    y_desc: &str,
    axis: &Axis,
    series: &[(String, Vec<(f64, f64)>)],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (y0, y1) = value_range(series.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)));
    let pad = 0.05 * (y1 - y0);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let (x0, x1) = (axis.values[0], axis.values[axis.values.len() - 1]);
    let (x0, x1) = if x1 > x0 {
        (x0, x1)
    } else {
        (x0 - 1.0, x1 + 1.0)
    };
    let yfmt = tick_format(y0, y1);
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(axis.name.as_str())
                .y_desc(y_desc)
                .y_label_formatter(&yfmt)
                .label_style((FONT, 15))
                .draw()?;
            if metric == "x_s_max" || metric == "x_r_max" {
                // x/x̂0 = 1: the line between isolation and amplification (Sec. 6.3).
                chart.draw_series(DashedLineSeries::new(
                    [(x0, 1.0), (x1, 1.0)],
                    6,
                    4,
                    BLACK.mix(0.5).stroke_width(1),
                ))?;
            }
            for (k, (name, pts)) in series.iter().enumerate() {
                let c = PALETTE[k % PALETTE.len()];
                let label = if name.is_empty() {
                    metric
                } else {
                    name.as_str()
                };
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2))
                    });
                if pts.len() <= 200 {
                    chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))?;
                }
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((FONT, 14))
                .draw()?;
        }};
    }
    let mut b = ChartBuilder::on(root);
    b.caption(caption, (FONT, 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80);
    if axis.log {
        body!(b.build_cartesian_2d((x0..x1).log_scale(), y0..y1)?);
    } else {
        body!(b.build_cartesian_2d(x0..x1, y0..y1)?);
    }
    Ok(())
}

fn draw_heatmap<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    metric: &str,
    axes: &[Axis],
    cells: &Cells,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    use plotters::style::colors::colormaps::ViridisRGB;
    root.fill(&WHITE)?;
    let (ax, ay) = (&axes[0], &axes[1]);
    let (ex, ey) = (ax.edges(), ay.edges());
    let (lo, hi) = value_range((0..cells.n.len()).filter_map(|i| cells.mean(i)));
    let w = root.dim_in_pixel().0 as i32;
    let (map, bar) = root.split_horizontally(w - 130);
    let (x0, x1) = (ex[0], ex[ex.len() - 1]);
    let (y0, y1) = (ey[0], ey[ey.len() - 1]);
    let colour = |v: Option<f64>| match v {
        Some(v) => ViridisRGB.get_color_normalized(v, lo, hi),
        None => RGBColor(215, 215, 215),
    };
    let (ex, ey) = (&ex, &ey);
    let rects = || {
        (0..ax.bins).flat_map(move |i| {
            (0..ay.bins).map(move |j| {
                Rectangle::new(
                    [(ex[i], ey[j]), (ex[i + 1], ey[j + 1])],
                    colour(cells.mean(i * ay.bins + j)).filled(),
                )
            })
        })
    };
    let caption = format!("{title}: {metric}");
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc(ax.name.as_str())
                .y_desc(ay.name.as_str())
                .label_style((FONT, 15))
                .draw()?;
            chart.draw_series(rects())?;
        }};
    }
    let mut b = ChartBuilder::on(&map);
    b.caption(caption, (FONT, 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70);
    match (ax.log, ay.log) {
        (false, false) => body!(b.build_cartesian_2d(x0..x1, y0..y1)?),
        (true, false) => body!(b.build_cartesian_2d((x0..x1).log_scale(), y0..y1)?),
        (false, true) => body!(b.build_cartesian_2d(x0..x1, (y0..y1).log_scale())?),
        (true, true) => body!(b.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?),
    }
    // The colour bar: the metric's range bottom to top.
    let yfmt = tick_format(lo, hi);
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(52)
        .margin_bottom(60)
        .margin_right(10)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_label_formatter(&yfmt)
        .label_style((FONT, 13))
        .draw()?;
    let steps = 200;
    cb.draw_series((0..steps).map(|k| {
        let a = lo + (hi - lo) * k as f64 / steps as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], colour(Some(0.5 * (a + b))).filled())
    }))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_bin_and_find_their_spacing() {
        let set: BTreeSet<Key> = (0..100)
            .map(|i| Key(0.05 * 400f64.powf(i as f64 / 99.0)))
            .collect();
        let a = Axis::new("base.eta_d".into(), set, 10);
        assert!(a.log);
        assert_eq!(a.bins, 10);
        assert_eq!(a.bin(a.values[99]), Some(9));
        assert_eq!(a.bin(a.values[0]), Some(0));
        assert_eq!(a.edges().len(), 11);
        let lin: BTreeSet<Key> = (0..5).map(|i| Key(i as f64)).collect();
        let b = Axis::new("law.kp".into(), lin, 256);
        assert!(!b.log);
        assert_eq!(b.centres(), vec![0.0, 1.0, 2.0, 3.0, 4.0]);
        assert_eq!(b.edges(), vec![-0.5, 0.5, 1.5, 2.5, 3.5, 4.5]);
    }
}

/// Bins of a histogram.
const HISTOGRAM_BINS: usize = 30;

/// Draws `<stem>-<metric>-histogram` (PNG and SVG) into `out_dir` for each metric of
/// `series` (group, metric, values): the probability density per group over common bins, a
/// step line per group (at most 16). Returns the files.
pub fn plot_histograms(
    stem: &str,
    out_dir: &Path,
    series: &[(&str, &str, &[f64])],
) -> Result<Vec<PathBuf>, PlotError> {
    register_font();
    let mut metrics: Vec<&str> = vec![];
    for (_, m, _) in series {
        if !metrics.contains(m) {
            metrics.push(m);
        }
    }
    let mut written = vec![];
    for metric in metrics {
        let groups: Vec<&(&str, &str, &[f64])> = series
            .iter()
            .filter(|(_, m, v)| *m == metric && !v.is_empty())
            .take(MAX_LINES)
            .collect();
        let (lo, hi) = value_range(groups.iter().flat_map(|(_, _, v)| v.iter().copied()));
        let width = (hi - lo) / HISTOGRAM_BINS as f64;
        let lines: Vec<(String, Vec<(f64, f64)>)> = groups
            .iter()
            .map(|(g, _, v)| {
                let mut counts = [0usize; HISTOGRAM_BINS];
                for x in v.iter() {
                    let b = (((x - lo) / width) as usize).min(HISTOGRAM_BINS - 1);
                    counts[b] += 1;
                }
                let density = |c: usize| c as f64 / (v.len() as f64 * width);
                let mut pts = vec![(lo, 0.0)];
                for (b, &c) in counts.iter().enumerate() {
                    let x = lo + b as f64 * width;
                    pts.push((x, density(c)));
                    pts.push((x + width, density(c)));
                }
                pts.push((hi, 0.0));
                (g.to_string(), pts)
            })
            .collect();
        let axis = Axis {
            name: metric_label(metric),
            values: vec![lo, hi],
            bins: 1,
            log: false,
            sign: 1.0,
        };
        let fig = Figure::Lines {
            caption: format!("{stem}: distribution of {metric} over the draws"),
            metric: "",
            y: format!("probability density of {metric}"),
            axis: &axis,
            series: lines,
        };
        let base = out_dir.join(format!("{stem}-{metric}-histogram"));
        written.extend(fig.write(&base, LINE_SIZE)?);
    }
    Ok(written)
}
