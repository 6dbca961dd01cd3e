//! Sec. 4.4.1's identification on a measured log: the regression lines of Eq. 4.31 and the
//! dynamic fit, from a log's angle, velocity (or its central differences) and driving torque,
//! as a run's `[analysis] identification` computes them from its samples.

use crate::input::{self, Dimension, LogError};
use fours_model::analysis::identification::Sweep;
use std::path::Path;

/// What `fours identify` reads: the log's columns.
#[derive(Clone, Debug)]
pub struct Columns<'a> {
    pub time: &'a str,
    /// θ1 [rad, deg] (or x1 [m, mm]).
    pub angle: &'a str,
    /// θ̇1 [rad/s, deg/s, rpm] (or ẋ1); none: central differences of the angle.
    pub velocity: Option<&'a str>,
    /// M_d [N·m] (or F [N]), or the motor current [A], turned into torque by `kt`.
    pub torque: &'a str,
    /// K_t [N·m/A] for a current column (the DCX32L's 0.0585 of Eq. 4.24 by default).
    pub kt: f64,
    /// Below this |velocity| a sample is at rest [rad/s | m/s].
    pub at_rest: f64,
}

/// A log identified: the sweep of its samples, the plant's kind, the period and what was
/// noticed on the way.
pub struct Identified {
    pub sweep: Sweep,
    pub rotational: bool,
    pub samples: usize,
    /// The median stamp interval, the dynamic fit's T_s [s].
    pub ts: f64,
    pub warnings: Vec<String>,
}

pub fn identify(file: &Path, c: &Columns) -> Result<Identified, LogError> {
    use Dimension::*;
    let mut wanted = vec![
        (c.angle, vec![Angle, Length]),
        (c.torque, vec![Torque, Current, Force]),
    ];
    if let Some(v) = c.velocity {
        wanted.push((v, vec![AngularVelocity, Velocity]));
    }
    let (t, columns) = input::read_columns(file, c.time, &wanted)?;
    let (theta, dim) = &columns[0];
    let rotational = *dim == Angle;
    let (torque, tdim) = &columns[1];
    let factor = if *tdim == Current { c.kt } else { 1.0 };
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    dt.sort_by(f64::total_cmp);
    let ts = dt[dt.len() / 2];
    let mut warnings = vec![];
    if dt[dt.len() - 1] > 1.01 * ts || dt[0] < 0.99 * ts {
        warnings.push(format!(
            "the stamps are not uniform ({:.4e} .. {:.4e} s): the dynamic fit's θ̈1 takes their median {ts:.4e} s",
            dt[0],
            dt[dt.len() - 1]
        ));
    }
    let n = t.len();
    let velocity: Vec<f64> = match columns.get(2) {
        Some((v, _)) => v.clone(),
        // Central differences inside, one-sided at the ends.
        None => (0..n)
            .map(|i| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                (theta[b] - theta[a]) / (t[b] - t[a])
            })
            .collect(),
    };
    let mut sweep = Sweep::new(ts, c.at_rest);
    for i in 0..n {
        sweep.push(theta[i], velocity[i], factor * torque[i]);
    }
    Ok(Identified {
        sweep,
        rotational,
        samples: n,
        ts,
        warnings,
    })
}
