//! `fours compare`'s figure: each compared signal, measured and simulated, on one time axis,
//! with its error below.

use super::{range, register_font, tick_format, write_error, DrawResult, PlotError, FONT};
use crate::run::Comparison;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

const MEASURED: RGBColor = RGBColor(0, 0, 0);
const SIMULATED: RGBColor = RGBColor(0, 70, 200);
const ERROR: RGBColor = RGBColor(210, 30, 30);

/// Draws `<stem>-compare` as PNG and SVG into `out_dir` and returns the files written.
pub fn plot_comparison(
    c: &Comparison,
    out_dir: &Path,
    stem: &str,
    title: &str,
) -> Result<Vec<PathBuf>, PlotError> {
    register_font();
    std::fs::create_dir_all(out_dir).map_err(|e| PlotError::Write {
        path: out_dir.to_path_buf(),
        message: e.to_string(),
    })?;
    let size = (1200, 300 + 360 * c.signals.len() as u32);
    let png = out_dir.join(format!("{stem}-compare.png"));
    let svg = out_dir.join(format!("{stem}-compare.svg"));
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        draw(&root, c, title).map_err(|e| write_error(&png, e))?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw(&root, c, title).map_err(|e| write_error(&svg, e))?;
    }
    Ok(vec![png, svg])
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &Comparison,
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let area = root.titled(title, (FONT, 22))?;
    let (t0, t1) = (
        c.t.first().copied().unwrap_or(0.0),
        c.t.last().copied().unwrap_or(1.0),
    );
    let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
    let ft = tick_format(t0, t1);
    let panels = area.split_evenly((2 * c.signals.len(), 1));
    for (k, f) in c.signals.iter().enumerate() {
        let y: Vec<(f64, f64)> =
            c.t.iter()
                .copied()
                .zip(f.measured.iter().copied())
                .collect();
        let yhat: Vec<(f64, f64)> =
            c.t.iter()
                .copied()
                .zip(f.simulated.iter().copied())
                .collect();
        let err: Vec<(f64, f64)> =
            c.t.iter()
                .zip(f.measured.iter().zip(&f.simulated))
                .map(|(t, (a, b))| (*t, b - a))
                .collect();
        for (panel, series, desc) in [
            (
                &panels[2 * k],
                vec![
                    (&y, MEASURED, format!("measured {}", f.column)),
                    (&yhat, SIMULATED, format!("simulated {}", f.signal)),
                ],
                format!("{} (fit {:.2} %)", f.signal, f.fit_percent),
            ),
            (
                &panels[2 * k + 1],
                vec![(&err, ERROR, "simulated − measured".to_string())],
                format!("error of {}", f.signal),
            ),
        ] {
            let (y0, y1) = range(series.iter().map(|s| &s.0[..]), true);
            let fy = tick_format(y0, y1);
            let mut chart = ChartBuilder::on(panel)
                .margin(8)
                .margin_right(24)
                .x_label_area_size(40)
                .y_label_area_size(90)
                .build_cartesian_2d(t0..t1, y0..y1)?;
            chart
                .configure_mesh()
                .x_desc("t [s]")
                .y_desc(desc)
                .x_label_formatter(&ft)
                .y_label_formatter(&fy)
                .label_style((FONT, 15))
                .axis_desc_style((FONT, 16))
                .light_line_style(WHITE.mix(0.0))
                .draw()?;
            for (points, color, label) in series {
                chart
                    .draw_series(LineSeries::new(points.iter().copied(), color))?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 24, y)], color.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((FONT, 15))
                .draw()?;
        }
    }
    root.present()?;
    Ok(())
}
