//! Streaming decimation that keeps each bucket's extremes, so chattering at the sampling
//! rate stays visible in a plot of a 10⁸-sample run while memory stays constant.

/// Splits a stream of samples into buckets of `every` samples and passes on, per bucket,
/// the sample where the key signal is smallest and the one where it is largest, in time
/// order (one sample if they coincide). The rows passed on are real samples, so every
/// column of a row belongs to the same instant. `every = 1` passes every sample.
#[derive(Clone, Debug)]
pub struct MinMaxDecimator<T: Clone> {
    every: u64,
    /// Samples in the bucket so far; a sample's position in it orders the two rows.
    count: u64,
    /// The bucket's extremes so far (valid while `count > 0`), apart from their rows so that
    /// a sample that is no new extreme compares two numbers.
    lo: f64,
    hi: f64,
    /// The rows at them, with their positions.
    min: Option<(u64, T)>,
    max: Option<(u64, T)>,
}

impl<T: Clone> MinMaxDecimator<T> {
    pub fn new(every: u64) -> Self {
        MinMaxDecimator {
            every: every.max(1),
            count: 0,
            lo: 0.0,
            hi: 0.0,
            min: None,
            max: None,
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
    /// extreme of its bucket so far (once, if it is both), or passed on (`every = 1`).
    #[inline]
    pub fn push_with(&mut self, key: f64, item: impl FnOnce() -> T, mut out: impl FnMut(&T)) {
        if self.every == 1 {
            out(&item());
            return;
        }
        let pos = self.count;
        // A bucket's first sample is both extremes, whatever its key (a NaN too).
        let lowest = pos == 0 || key < self.lo;
        let highest = pos == 0 || key > self.hi;
        if lowest || highest {
            let row = item();
            // Both only at a bucket's first sample: the row is copied only there.
            match (lowest, highest) {
                (true, true) => {
                    (self.lo, self.hi) = (key, key);
                    self.min = Some((pos, row.clone()));
                    self.max = Some((pos, row));
                }
                (true, false) => {
                    self.lo = key;
                    self.min = Some((pos, row));
                }
                _ => {
                    self.hi = key;
                    self.max = Some((pos, row));
                }
            }
        }
        self.count = pos + 1;
        if self.count == self.every {
            self.flush(out);
        }
    }

    /// Emits the partial bucket, if any.
    pub fn flush(&mut self, mut out: impl FnMut(&T)) {
        if let (Some(a), Some(b)) = (self.min.take(), self.max.take()) {
            let (first, second) = if a.0 <= b.0 { (a, b) } else { (b, a) };
            out(&first.1);
            if second.0 != first.0 {
                out(&second.1);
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

    /// Each bucket's rows as defined: the first sample where the key is smallest (`<` over the
    /// samples after the bucket's first, so a NaN key is never a new extreme but a first
    /// sample is kept whatever its key), the first where it is largest, in time order, once if
    /// they are the same sample.
    fn by_definition(keys: &[f64], every: usize) -> Vec<usize> {
        let mut rows = vec![];
        for (b, bucket) in keys.chunks(every).enumerate() {
            let (mut lo, mut hi) = (0, 0);
            for (i, &k) in bucket.iter().enumerate().skip(1) {
                if k < bucket[lo] {
                    lo = i;
                }
                if k > bucket[hi] {
                    hi = i;
                }
            }
            let (a, z) = (lo.min(hi), lo.max(hi));
            rows.push(b * every + a);
            if z != a {
                rows.push(b * every + z);
            }
        }
        rows
    }

    proptest::proptest! {
        #[test]
        fn keeps_each_buckets_extremes_by_definition(
            keys in proptest::collection::vec(
                proptest::prop_oneof![
                    8 => -10.0..10.0f64,
                    1 => proptest::strategy::Just(f64::NAN),
                    1 => proptest::strategy::Just(f64::INFINITY),
                    1 => proptest::strategy::Just(f64::NEG_INFINITY),
                ],
                0..200,
            ),
            every in 1u64..12,
        ) {
            let mut d = MinMaxDecimator::new(every);
            let mut got = vec![];
            for (i, &k) in keys.iter().enumerate() {
                d.push(k, &i, |r| got.push(*r));
            }
            d.flush(|r| got.push(*r));
            proptest::prop_assert_eq!(got, by_definition(&keys, every as usize));
        }
    }
}
