//! Metrics of a run, each computed on the fly with constant memory.

use crate::plant::SwitchState;

/// Counts switches and the samples at which the law changed the state (the 4S's S, or any
/// other switch state such as the PSSS's s).
#[derive(Clone, Debug)]
pub struct SwitchCounter<S = SwitchState> {
    last: Option<S>,
    /// Number of state changes.
    pub switches: u64,
    /// Number of decisions seen.
    pub decisions: u64,
}

impl<S> Default for SwitchCounter<S> {
    fn default() -> Self {
        SwitchCounter {
            last: None,
            switches: 0,
            decisions: 0,
        }
    }
}

impl<S: Copy + PartialEq> SwitchCounter<S> {
    #[inline]
    pub fn push(&mut self, state: S) {
        if self.last.is_some_and(|l| l != state) {
            self.switches += 1;
        }
        self.last = Some(state);
        self.decisions += 1;
    }
    /// Fraction of sampling instants with a switch (1 when the 4S chatters at every sample).
    pub fn fraction(&self) -> f64 {
        if self.decisions < 2 {
            0.0
        } else {
            self.switches as f64 / (self.decisions - 1) as f64
        }
    }
}

/// Extremes of a signal over a time window [t0, t1].
#[derive(Copy, Clone, Debug)]
pub struct WindowExtremes {
    pub t0: f64,
    pub t1: f64,
    pub min: f64,
    pub max: f64,
}

impl WindowExtremes {
    pub fn new(t0: f64, t1: f64) -> Self {
        WindowExtremes {
            t0,
            t1,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
    #[inline]
    pub fn push(&mut self, t: f64, x: f64) {
        if t >= self.t0 && t <= self.t1 {
            // A NaN is passed over, as by f64::min, in one instruction each.
            if x < self.min {
                self.min = x;
            }
            if x > self.max {
                self.max = x;
            }
        }
    }
    /// Peak amplitude max |x| over the window.
    pub fn peak(&self) -> f64 {
        self.max.abs().max(self.min.abs())
    }
    /// Half the peak-to-peak value over the window.
    pub fn half_range(&self) -> f64 {
        0.5 * (self.max - self.min)
    }
}

/// Settling time: the earliest t_s after which |x(t)| ≤ `band` for every later sample of
/// the run, i.e. the last instant at which |x| was outside the band. `None` while the signal
/// has never left the band.
#[derive(Copy, Clone, Debug)]
pub struct SettlingTime {
    pub band: f64,
    last_outside: Option<f64>,
}

impl SettlingTime {
    pub fn new(band: f64) -> Self {
        SettlingTime {
            band,
            last_outside: None,
        }
    }
    #[inline]
    pub fn push(&mut self, t: f64, x: f64) {
        if x.abs() > self.band {
            self.last_outside = Some(t);
        }
    }
    pub fn time(&self) -> Option<f64> {
        self.last_outside
    }
}

/// Root mean square of a signal over the samples pushed.
#[derive(Copy, Clone, Debug, Default)]
pub struct Rms {
    sum_sq: f64,
    n: u64,
}

impl Rms {
    #[inline]
    pub fn push(&mut self, x: f64) {
        self.sum_sq += x * x;
        self.n += 1;
    }
    /// √(Σ x² / n); 0 before the first sample.
    pub fn value(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            (self.sum_sq / self.n as f64).sqrt()
        }
    }
}
