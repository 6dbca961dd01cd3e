//! A run beside a measured log: the simulated signals interpolated at the log's time stamps,
//! and the figures MATLAB's `compare` and `goodnessOfFit` give for them.

use crate::input::{MeasuredLog, COMPARABLE};
use std::sync::Arc;

/// Collects the run's signals at the log's time stamps as the samples stream by: between
/// two samples the simulated signal is taken as linear (its error is ⅛ |ÿ| T_s², far below
/// a sensor's at the thesis's η_s).
pub struct Comparator {
    log: Arc<MeasuredLog>,
    /// Each compared signal's index in [`COMPARABLE`].
    index: Vec<usize>,
    /// The simulated values at the log's stamps so far, per compared signal.
    simulated: Vec<Vec<f64>>,
    /// The next log stamp to fill.
    next: usize,
    previous: Option<(f64, [f64; 5])>,
}

impl Comparator {
    pub fn new(log: Arc<MeasuredLog>) -> Self {
        let index = log
            .signals
            .iter()
            .map(|s| {
                COMPARABLE
                    .iter()
                    .position(|c| *c == s.signal)
                    .expect("validated: a comparable signal")
            })
            .collect();
        let simulated = vec![Vec::with_capacity(log.t.len()); log.signals.len()];
        Comparator {
            log,
            index,
            simulated,
            next: 0,
            previous: None,
        }
    }

    /// The sample at `t` [s] with the values of x1, v1, x2, u1, u2.
    #[inline]
    pub fn push(&mut self, t: f64, values: [f64; 5]) {
        let stamps = &self.log.t;
        while self.next < stamps.len() && stamps[self.next] <= t {
            let ts = stamps[self.next];
            let w = match self.previous {
                Some((t0, _)) if t > t0 => (ts - t0) / (t - t0),
                _ => 1.0,
            };
            for (k, &i) in self.index.iter().enumerate() {
                let y1 = values[i];
                let y = match self.previous {
                    Some((_, v0)) => v0[i] + w * (y1 - v0[i]),
                    None => y1,
                };
                self.simulated[k].push(y);
            }
            self.next += 1;
        }
        self.previous = Some((t, values));
    }

    /// The figures of every compared signal over the stamps the run reached.
    pub fn finish(self) -> Comparison {
        let n = self.next;
        let signals = self
            .log
            .signals
            .iter()
            .zip(self.simulated)
            .map(|(m, sim)| Fit::of(&m.signal, &m.column, &m.values[..n], sim))
            .collect();
        Comparison {
            log: self.log.path.clone(),
            compared: n,
            stamps: self.log.t.len(),
            dt: median_step(&self.log.t),
            t: self.log.t[..n].to_vec(),
            signals,
        }
    }
}

fn median_step(t: &[f64]) -> f64 {
    let mut d: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if d.is_empty() {
        return f64::NAN;
    }
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}

/// A run against a log.
#[derive(Clone, Debug)]
pub struct Comparison {
    pub log: std::path::PathBuf,
    /// Log stamps the run reached, of `stamps`.
    pub compared: usize,
    pub stamps: usize,
    /// The log's median stamp interval [s], the step of [`Fit::lag`].
    pub dt: f64,
    /// The compared stamps on the run's clock [s].
    pub t: Vec<f64>,
    pub signals: Vec<Fit>,
}

impl Comparison {
    pub fn fit(&self, signal: &str) -> Option<&Fit> {
        self.signals.iter().find(|f| f.signal == signal)
    }
}

/// One signal of a run against its log column.
#[derive(Clone, Debug)]
pub struct Fit {
    pub signal: String,
    pub column: String,
    /// y, the measured values at the compared stamps.
    pub measured: Vec<f64>,
    /// ŷ, the simulated ones.
    pub simulated: Vec<f64>,
    /// √(mean (y − ŷ)²) [the signal's unit].
    pub rms: f64,
    /// max |y − ŷ|.
    pub max_error: f64,
    /// ‖y − ŷ‖ / ‖y − ȳ‖, MATLAB's `goodnessOfFit` NRMSE [-].
    pub nrmse: f64,
    /// 100 (1 − NRMSE), MATLAB's `compare` fit [%].
    pub fit_percent: f64,
}

impl Fit {
    fn of(signal: &str, column: &str, y: &[f64], yhat: Vec<f64>) -> Self {
        let n = y.len().min(yhat.len());
        let (y, yhat_s) = (&y[..n], &yhat[..n]);
        let mean = y.iter().sum::<f64>() / n.max(1) as f64;
        let (mut sq, mut spread, mut max) = (0.0, 0.0, 0.0f64);
        for (a, b) in y.iter().zip(yhat_s) {
            sq += (a - b) * (a - b);
            spread += (a - mean) * (a - mean);
            max = max.max((a - b).abs());
        }
        let nrmse = (sq / spread).sqrt();
        Fit {
            signal: signal.into(),
            column: column.into(),
            measured: y.to_vec(),
            simulated: yhat_s.to_vec(),
            rms: (sq / n.max(1) as f64).sqrt(),
            max_error: if n == 0 { f64::NAN } else { max },
            nrmse,
            fit_percent: 100.0 * (1.0 - nrmse),
        }
    }

    /// The shift of the simulated signal that best matches the log, by the maximum of their
    /// cross-correlation, in steps of `dt` [s]: positive when the simulation lags the log.
    pub fn lag(&self, dt: f64) -> f64 {
        best_lag(&self.measured, &self.simulated) as f64 * dt
    }
}

/// The shift k (ŷ_{i+k} against y_i) of largest cross-correlation Σ_i y_i ŷ_{i+k} of the
/// centred signals (MATLAB's `xcorr` and `finddelay`: the plain sum, so a shift loses the
/// overlap it gives up), |k| up to a tenth of the samples (at most 2000); the smallest |k|
/// of equal ones.
fn best_lag(y: &[f64], yhat: &[f64]) -> i64 {
    let n = y.len();
    if n < 4 {
        return 0;
    }
    let centred = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        v.iter().map(|x| x - m).collect::<Vec<f64>>()
    };
    let (a, b) = (centred(y), centred(yhat));
    let max = ((n / 10) as i64).min(2000);
    let mut best = (0i64, f64::NEG_INFINITY);
    // Shifts by growing |k|, so a tie (a constant signal: every sum 0) keeps the smallest.
    for k in (0..=max).flat_map(|k| [k, -k]).skip(1) {
        let mut c = 0.0;
        for i in 0..n as i64 {
            let j = i + k;
            if j >= 0 && (j as usize) < n {
                c += a[i as usize] * b[j as usize];
            }
        }
        if c > best.1 {
            best = (k, c);
        }
    }
    best.0
}
