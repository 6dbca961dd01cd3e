//! The distributions of a tolerance study's metrics, from its table: per group (variant,
//! scene and varied values) and metric, the draws' mean, standard deviation and 5/50/95 %
//! quantiles; with variants, the share of draws in which the variant's metric is below and
//! above the baseline's at the same draw. Written as `<table>.stats.csv`.

use super::table::{cell, table_error, TableError, TableWriter};
use std::path::{Path, PathBuf};

/// The values of one metric over the draws of one group, finite ones only.
#[derive(Clone, Debug)]
pub struct Series {
    /// The group: its variant, scene and varied values as `key = value`, comma-separated
    /// (empty for a table of draws alone).
    pub group: String,
    pub metric: String,
    pub values: Vec<f64>,
}

/// What [`summarize`] wrote and the series it summarized (for the histograms).
pub struct Distributions {
    pub file: PathBuf,
    pub series: Vec<Series>,
}

/// The p-quantile of sorted values, interpolated linearly between order statistics (the
/// definition of NumPy's and R's default, type 7).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * p;
            let (i, f) = (h.floor() as usize, h - h.floor());
            let j = (i + 1).min(n - 1);
            sorted[i] + f * (sorted[j] - sorted[i])
        }
    }
}

/// Where `table.csv`'s statistics go: `table.stats.csv`.
pub fn stats_path(table: &Path) -> PathBuf {
    table.with_extension("stats.csv")
}

/// Summarizes a sweep table of draws (one with a `draw` column) into `<table>.stats.csv`;
/// `None` for a table without draws.
pub fn summarize(table: &Path) -> Result<Option<Distributions>, TableError> {
    let mut r = csv::Reader::from_path(table).map_err(|e| table_error(table, e))?;
    let header: Vec<String> = r
        .headers()
        .map_err(|e| table_error(table, e))?
        .iter()
        .map(str::to_string)
        .collect();
    let Some(draw) = header.iter().position(|h| h == "draw") else {
        return Ok(None);
    };
    // Group columns: variant, scene and the varied keys (before `draw`); the drawn keys come
    // after it; metrics are the other columns, each with its _diff beside it with variants.
    let group_cols: Vec<usize> = (1..draw)
        .filter(|&i| header[i] == "variant" || header[i] == "scene" || header[i].contains('.'))
        .collect();
    let variant = header.iter().position(|h| h == "variant");
    let metrics: Vec<usize> = (draw + 1..header.len())
        .filter(|&i| {
            let h = &header[i];
            !h.contains('.') && h != "status" && !h.ends_with("_diff") && !h.ends_with("_ratio")
        })
        .collect();
    // Each metric's `_diff` column, found once.
    let diffs: Vec<Option<usize>> = metrics
        .iter()
        .map(|&m| {
            let name = format!("{}_diff", header[m]);
            header.iter().position(|h| *h == name)
        })
        .collect();
    // Per group, in order of appearance: per metric the values and the signs of the
    // differences.
    let mut groups: Vec<(Vec<String>, Vec<Vec<f64>>, Vec<[u64; 3]>)> = vec![];
    let mut index: std::collections::HashMap<Vec<String>, usize> = Default::default();
    for rec in r.records() {
        let rec = rec.map_err(|e| table_error(table, e))?;
        let key: Vec<String> = group_cols.iter().map(|&i| rec[i].to_string()).collect();
        let g = *index.entry(key.clone()).or_insert_with(|| {
            groups.push((
                key,
                vec![vec![]; metrics.len()],
                vec![[0; 3]; metrics.len()],
            ));
            groups.len() - 1
        });
        for (k, &m) in metrics.iter().enumerate() {
            let v: f64 = rec[m].parse().unwrap_or(f64::NAN);
            if v.is_finite() {
                groups[g].1[k].push(v);
            }
            if let Some(d) = diffs[k].and_then(|d| rec[d].parse::<f64>().ok()) {
                let sign = &mut groups[g].2[k];
                match d {
                    d if d < 0.0 => sign[0] += 1,
                    d if d > 0.0 => sign[2] += 1,
                    d if d == 0.0 => sign[1] += 1,
                    _ => {}
                }
            }
        }
    }
    let mut out_header: Vec<String> = group_cols.iter().map(|&i| header[i].clone()).collect();
    out_header.extend(
        ["metric", "n", "mean", "sd", "q05", "q50", "q95"]
            .iter()
            .map(|s| s.to_string()),
    );
    if variant.is_some() {
        out_header.extend(["share_below", "share_above"].map(String::from));
    }
    let path = stats_path(table);
    let mut w = TableWriter::create(&path, &out_header, false)?;
    let mut records = vec![];
    let mut series = vec![];
    for (key, values, signs) in groups {
        let label = group_cols
            .iter()
            .zip(&key)
            .map(|(&i, v)| match header[i].as_str() {
                "variant" | "scene" => v.clone(),
                k => format!("{k} = {v}"),
            })
            .collect::<Vec<_>>()
            .join(", ");
        let is_baseline =
            variant.is_some_and(|_| key.first().map(String::as_str) == Some("baseline"));
        for ((&m, mut v), s) in metrics.iter().zip(values).zip(signs) {
            v.sort_by(f64::total_cmp);
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
            let mut rec = key.clone();
            rec.push(header[m].clone());
            rec.push(v.len().to_string());
            rec.extend([mean, sd].map(cell));
            rec.extend([0.05, 0.5, 0.95].map(|p| cell(quantile(&v, p))));
            if variant.is_some() {
                let all = (s[0] + s[1] + s[2]) as f64;
                let share = |c: u64| {
                    if is_baseline {
                        f64::NAN
                    } else {
                        c as f64 / all
                    }
                };
                rec.extend([share(s[0]), share(s[2])].map(cell));
            }
            records.push(rec);
            series.push(Series {
                group: label.clone(),
                metric: header[m].clone(),
                values: v,
            });
        }
    }
    w.write(&records)?;
    let file = w.finish()?.remove(0);
    Ok(Some(Distributions { file, series }))
}

#[cfg(test)]
mod tests {
    use super::quantile;

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 5.0);
        assert!((quantile(&v, 0.05) - 1.2).abs() < 1e-15);
        assert!(quantile(&[], 0.5).is_nan());
    }
}
