//! Streaming decimation that keeps each bucket's extremes, so chattering at the sampling
//! rate stays visible in a plot of a 10⁸-sample run while memory stays constant.

/// Splits a stream of samples into buckets of `every` samples and passes on, per bucket,
/// the sample where the key signal is smallest and the one where it is largest, in time
/// order (one sample if they coincide). The rows passed on are real samples, so every
/// column of a row belongs to the same instant. `every = 1` passes every sample.
#[derive(Clone, Debug)]
pub struct MinMaxDecimator<T: Clone> {
    every: u64,
    count: u64,
    min: Option<(u64, f64, T)>,
    max: Option<(u64, f64, T)>,
    seq: u64,
}

impl<T: Clone> MinMaxDecimator<T> {
    pub fn new(every: u64) -> Self {
        MinMaxDecimator {
            every: every.max(1),
            count: 0,
            min: None,
            max: None,
            seq: 0,
        }
    }

    /// The bucket size that gives about `rows_per_second` rows per simulated second for a
    /// sampling period `ts` (two rows a bucket).
    pub fn every_for_rate(rows_per_second: f64, ts: f64) -> u64 {
        if rows_per_second <= 0.0 {
            return 1;
        }
        ((2.0 / rows_per_second) / ts).floor().max(1.0) as u64
    }

    /// Feeds one sample with its key value; emits finished buckets' rows to `out`.
    #[inline]
    pub fn push(&mut self, key: f64, item: &T, mut out: impl FnMut(&T)) {
        if self.every == 1 {
            out(item);
            return;
        }
        self.push_with(key, || item.clone(), out);
    }

    /// [`MinMaxDecimator::push`] of the sample `item` makes, made only when it is a new
    /// extreme of its bucket so far (twice for a bucket's first sample), or passed on
    /// (`every = 1`).
    #[inline]
    pub fn push_with(&mut self, key: f64, item: impl Fn() -> T, mut out: impl FnMut(&T)) {
        if self.every == 1 {
            out(&item());
            return;
        }
        let seq = self.seq;
        self.seq += 1;
        if self.min.as_ref().is_none_or(|m| key < m.1) {
            self.min = Some((seq, key, item()));
        }
        if self.max.as_ref().is_none_or(|m| key > m.1) {
            self.max = Some((seq, key, item()));
        }
        self.count += 1;
        if self.count == self.every {
            self.flush(out);
        }
    }

    /// Emits the partial bucket, if any.
    pub fn flush(&mut self, mut out: impl FnMut(&T)) {
        if let (Some(a), Some(b)) = (self.min.take(), self.max.take()) {
            let (first, second) = if a.0 <= b.0 { (a, b) } else { (b, a) };
            out(&first.2);
            if second.0 != first.0 {
                out(&second.2);
            }
        }
        self.count = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_extremes_in_time_order() {
        let mut d = MinMaxDecimator::new(4);
        let mut got = vec![];
        for (i, x) in [0.0, 3.0, -1.0, 1.0, 5.0, 5.0, 2.0].iter().enumerate() {
            d.push(*x, &(i, *x), |r| got.push(*r));
        }
        d.flush(|r| got.push(*r));
        assert_eq!(got, vec![(1, 3.0), (2, -1.0), (4, 5.0), (6, 2.0)]);
    }
}
