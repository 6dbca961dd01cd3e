//! Metrics of a run, each computed on the fly with constant memory.

use crate::plant::SwitchState;

/// Counts switches and the samples at which the law changed the state (the 4S's S, or any
/// other switch state such as the PSSS's s).
#[derive(Clone, Debug)]
pub struct SwitchCounter<S = SwitchState> {
    last: Option<S>,
    /// Samples whose state differs from the one before, the first sample's included: a test
    /// and an addition a sample, with no branch on whether there was one before.
    changes: u64,
    /// Number of decisions seen.
    pub decisions: u64,
}

impl<S> Default for SwitchCounter<S> {
    fn default() -> Self {
        SwitchCounter {
            last: None,
            changes: 0,
            decisions: 0,
        }
    }
}

impl<S: Copy + PartialEq> SwitchCounter<S> {
    #[inline]
    pub fn push(&mut self, state: S) {
        self.changes += u64::from(self.last != Some(state));
        self.last = Some(state);
        self.decisions += 1;
    }
    /// Number of state changes.
    pub fn switches(&self) -> u64 {
        self.changes.saturating_sub(1)
    }
    /// Fraction of sampling instants with a switch (1 when the 4S chatters at every sample).
    pub fn fraction(&self) -> f64 {
        if self.decisions < 2 {
            0.0
        } else {
            self.switches() as f64 / (self.decisions - 1) as f64
        }
    }
}

/// Extremes of a signal over every sample pushed.
#[derive(Copy, Clone, Debug)]
pub struct Extremes {
    pub min: f64,
    pub max: f64,
}

impl Default for Extremes {
    fn default() -> Self {
        Extremes {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
}

impl Extremes {
    #[inline]
    pub fn push(&mut self, x: f64) {
        // A NaN is passed over, as by f64::min, in one instruction each.
        if x < self.min {
            self.min = x;
        }
        if x > self.max {
            self.max = x;
        }
    }
    /// The extremes of these samples followed by `later`'s, as if pushed in that order.
    pub fn merged(&self, later: &Extremes) -> Extremes {
        let mut both = *self;
        if later.min < both.min {
            both.min = later.min;
        }
        if later.max > both.max {
            both.max = later.max;
        }
        both
    }
    /// Peak amplitude max |x|.
    pub fn peak(&self) -> f64 {
        self.max.abs().max(self.min.abs())
    }
    /// Half the peak-to-peak value.
    pub fn half_range(&self) -> f64 {
        0.5 * (self.max - self.min)
    }
}

/// Extremes of a signal over a time window [t0, t1].
#[derive(Copy, Clone, Debug)]
pub struct WindowExtremes {
    pub t0: f64,
    pub t1: f64,
    pub extremes: Extremes,
}

impl WindowExtremes {
    pub fn new(t0: f64, t1: f64) -> Self {
        WindowExtremes {
            t0,
            t1,
            extremes: Extremes::default(),
        }
    }
    #[inline]
    pub fn push(&mut self, t: f64, x: f64) {
        if t >= self.t0 && t <= self.t1 {
            self.extremes.push(x);
        }
    }
    /// Peak amplitude max |x| over the window.
    pub fn peak(&self) -> f64 {
        self.extremes.peak()
    }
    /// Half the peak-to-peak value over the window.
    pub fn half_range(&self) -> f64 {
        self.extremes.half_range()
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

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        /// Split anywhere and merged, the extremes are those of the whole signal pushed in
        /// order (NaN samples passed over; either part may be empty), and the counter counts
        /// the changes of a scan.
        #[test]
        fn merged_extremes_and_switch_count_match_a_scan(
            xs in proptest::collection::vec(
                proptest::prop_oneof![8 => -5.0..5.0f64, 1 => proptest::strategy::Just(f64::NAN)],
                0..60,
            ),
            at in 0usize..60,
        ) {
            let at = at.min(xs.len());
            let (mut whole, mut early, mut late) =
                (Extremes::default(), Extremes::default(), Extremes::default());
            let mut counter = SwitchCounter::default();
            for (i, &x) in xs.iter().enumerate() {
                whole.push(x);
                if i < at { early.push(x) } else { late.push(x) }
                counter.push(x > 0.0);
            }
            let both = early.merged(&late);
            proptest::prop_assert_eq!(both.min.to_bits(), whole.min.to_bits());
            proptest::prop_assert_eq!(both.max.to_bits(), whole.max.to_bits());
            let changes = xs.windows(2).filter(|w| (w[0] > 0.0) != (w[1] > 0.0)).count();
            proptest::prop_assert_eq!(counter.switches(), changes as u64);
            proptest::prop_assert_eq!(counter.decisions, xs.len() as u64);
        }
    }
}
