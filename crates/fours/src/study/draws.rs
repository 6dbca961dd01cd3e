//! Latin-hypercube draws for tolerance studies (`fours sweep --samples N --seed S --dist …`):
//! each drawn key's range is cut into N strata of equal probability, each stratum is drawn
//! once, and the strata are paired across keys by a random permutation per key. Draw `i` is
//! a pure function of (seed, key, i), so the draws are the same on any thread count and in
//! any shard.

use crate::input::{Dist, Law};

/// SplitMix64: a stable, seedable 64-bit generator (the same numbers on every machine).
fn splitmix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A number in [0, 1) from 64 random bits (53 of them).
fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 / (1u64 << 53) as f64
}

/// Φ(x), the standard normal distribution function.
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

/// Φ⁻¹(p) for 0 < p < 1: Acklam's rational approximation (relative error 1.2e-9), refined by
/// one Halley step on erfc to full double precision.
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383577518672690e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    const LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    let x = if p < LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p <= 1.0 - LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    };
    // Halley: e = Φ(x) − p, u = e·√(2π)·e^{x²/2}.
    let e = normal_cdf(x) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (0.5 * x * x).exp();
    x - u / (1.0 + 0.5 * x * u)
}

/// The value of a key at probability `u` of its distribution (its quantile function).
pub fn quantile(law: Law, u: f64) -> f64 {
    match law {
        Law::Uniform { lo, hi } => lo + u * (hi - lo),
        Law::Normal { mean, sd } => mean + sd * normal_quantile(u),
        Law::LogNormal { median, factor } => median * factor.powf(normal_quantile(u)),
    }
}

/// N Latin-hypercube draws of the keys of `dists`.
#[derive(Clone, Debug)]
pub struct Draws {
    pub n: u64,
    pub seed: u64,
    pub dists: Vec<Dist>,
    /// Per key, the stratum of each draw: a permutation of 0..n.
    strata: Vec<Vec<u32>>,
}

/// The most draws a study takes (their strata are held in memory, 4 bytes a key and draw).
pub const MAX_DRAWS: u64 = 10_000_000;

impl Draws {
    pub fn new(n: u64, seed: u64, dists: Vec<Dist>) -> Self {
        let strata = (0..dists.len() as u64)
            .map(|k| {
                // Fisher–Yates, from the key's own stream.
                let mut perm: Vec<u32> = (0..n as u32).collect();
                let mut state = splitmix(seed ^ splitmix(k + 1));
                for i in (1..perm.len()).rev() {
                    state = splitmix(state);
                    let j = (state % (i as u64 + 1)) as usize;
                    perm.swap(i, j);
                }
                perm
            })
            .collect();
        Draws {
            n,
            seed,
            dists,
            strata,
        }
    }

    /// The stratum of key `k` that draw `i` falls in.
    pub fn stratum(&self, k: usize, i: u64) -> u32 {
        self.strata[k][i as usize]
    }

    /// Draw `i`: one value per key, at a uniform place inside its stratum.
    pub fn values(&self, i: u64) -> Vec<f64> {
        (0..self.dists.len())
            .map(|k| {
                let bits = splitmix(self.seed ^ splitmix((k as u64 + 1) << 40 ^ (i + 1)));
                let u = (self.stratum(k, i) as f64 + unit(bits)) / self.n as f64;
                // Strictly inside (0, 1): the normal quantile is finite.
                let u = u.clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0);
                quantile(self.dists[k].law, u)
            })
            .collect()
    }

    /// The smallest and largest value each key can take in these draws (the midpoints of its
    /// outer strata), for validating the scenes before anything runs.
    pub fn extremes(&self) -> Vec<(f64, f64)> {
        let n = self.n as f64;
        self.dists
            .iter()
            .map(|d| (quantile(d.law, 0.5 / n), quantile(d.law, 1.0 - 0.5 / n)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_quantiles_invert_the_distribution_function() {
        for p in [
            1e-12,
            1e-6,
            0.01,
            0.02425,
            0.05,
            0.3,
            0.5,
            0.8,
            0.95,
            0.999,
            1.0 - 1e-9,
        ] {
            let x = normal_quantile(p);
            assert!((normal_cdf(x) - p).abs() <= 1e-15 * p.max(1e-3), "{p}: {x}");
        }
        // Known values: Φ⁻¹(0.975) = 1.959963984540054, Φ⁻¹(0.05) = −1.6448536269514729.
        assert!((normal_quantile(0.975) - 1.959963984540054).abs() < 1e-14);
        assert!((normal_quantile(0.05) + 1.6448536269514729).abs() < 1e-14);
    }
}
