//! Streaming decimation that keeps each bucket's extremes, so chattering at the sampling
//! rate stays visible in a plot of a 10⁸-sample run while memory stays constant.

/// Splits a stream of samples into buckets of `every` samples and passes on, per bucket,
/// the sample where the key signal is smallest and the one where it is largest, in time
/// order (one sample if they coincide). The rows passed on are real samples, so every
/// column of a row belongs to the same instant. `every = 1` passes every sample.
#[derive(Clone, Debug)]
pub struct MinMaxDecimator<T: Clone> {
    every: u64,
    /// Samples still to come in the bucket: at 0 the next sample opens a bucket, after
    /// emitting the full one before it. One test a sample, where a count would need two.
    left: u64,
    /// The bucket's extremes so far, apart from their rows so that a sample that is no new
    /// extreme compares two numbers.
    lo: f64,
    hi: f64,
    /// The rows at them, with their positions in the bucket (which order the two rows).
    min: Option<(u64, T)>,
    max: Option<(u64, T)>,
}

impl<T: Clone> MinMaxDecimator<T> {
    pub fn new(every: u64) -> Self {
        MinMaxDecimator {
            every: every.max(1),
            left: 0,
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

    /// Feeds one sample with its key value. A full bucket's rows go to `out` at the next
    /// bucket's first sample, the last bucket's at [`MinMaxDecimator::flush`].
    #[inline]
    pub fn push(&mut self, key: f64, item: &T, out: impl FnMut(&T)) {
        self.push_with(key, || item.clone(), out);
    }

    /// [`MinMaxDecimator::push`] of the sample `item` makes, made only when it is a new
    /// extreme of its bucket so far (once at a bucket's first sample, which is both).
    #[inline]
    pub fn push_with(&mut self, key: f64, item: impl FnOnce() -> T, out: impl FnMut(&T)) {
        if self.left == 0 {
            self.open(key, item(), out);
            return;
        }
        self.left -= 1;
        // lo ≤ hi, so a sample is at most one new extreme; a NaN key (or NaN bounds, from a
        // first sample's NaN) is none.
        if key < self.lo {
            self.lo = key;
            self.min = Some((self.position(), item()));
        } else if key > self.hi {
            self.hi = key;
            self.max = Some((self.position(), item()));
        }
    }

    /// The position in its bucket of the sample just counted.
    #[inline]
    fn position(&self) -> u64 {
        self.every - 1 - self.left
    }

    /// Emits the full bucket and opens the next at `row`: a bucket's first sample is both
    /// extremes, whatever its key (a NaN too).
    #[inline]
    fn open(&mut self, key: f64, row: T, out: impl FnMut(&T)) {
        self.flush(out);
        (self.lo, self.hi) = (key, key);
        self.min = Some((0, row.clone()));
        self.max = Some((0, row));
        self.left = self.every - 1;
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
        self.left = 0;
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
                d.push_with(k, || i, |r| got.push(*r));
            }
            d.flush(|r| got.push(*r));
            proptest::prop_assert_eq!(got, by_definition(&keys, every as usize));
        }
    }
}
