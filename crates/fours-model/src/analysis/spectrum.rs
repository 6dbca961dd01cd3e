//! Dominant frequencies of a uniformly sampled signal by FFT (Fig. 2.6, 3.1).

use rustfft::{num_complex::Complex, FftPlanner};
use std::f64::consts::TAU;

/// One spectral peak: angular frequency [rad/s] and single-sided amplitude [signal unit].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Peak {
    pub omega: f64,
    pub amplitude: f64,
}

/// The `count` largest local maxima of the Hann-windowed amplitude spectrum of `x`
/// (sampled every `dt` seconds, mean removed) with ω in [omega_min, omega_max], largest
/// first. Each peak's frequency is refined by a parabola through the log-magnitudes of its
/// bin and the two neighbours (error well below a tenth of a bin for a clean tone).
pub fn dominant_frequencies(
    x: &[f64],
    dt: f64,
    count: usize,
    omega_min: f64,
    omega_max: f64,
) -> Vec<Peak> {
    let n = x.len();
    if n < 8 {
        return vec![];
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let window = |i: usize| 0.5 - 0.5 * (TAU * i as f64 / (n - 1) as f64).cos();
    let mut buf: Vec<Complex<f64>> = x
        .iter()
        .enumerate()
        .map(|(i, v)| Complex::new((v - mean) * window(i), 0.0))
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    // Hann coherent gain 0.5: single-sided amplitude = 2|X| / (0.5 n).
    let mag: Vec<f64> = buf[..=n / 2]
        .iter()
        .map(|c| 4.0 * c.norm() / n as f64)
        .collect();
    let d_omega = TAU / (n as f64 * dt);
    let last = mag.len() - 1;
    // The Nyquist bin counts too: chattering at every sample sits exactly there (and has no
    // mirror image, hence half the single-sided factor).
    let nyquist = (mag[last] > mag[last - 1]).then(|| Peak {
        omega: last as f64 * d_omega,
        amplitude: mag[last] / 2.0,
    });
    let mut peaks: Vec<Peak> = (1..last)
        .filter(|&i| mag[i] > mag[i - 1] && mag[i] >= mag[i + 1])
        .filter_map(|i| {
            let (a, b, c) = (
                mag[i - 1].max(1e-300).ln(),
                mag[i].ln(),
                mag[i + 1].max(1e-300).ln(),
            );
            let den = a - 2.0 * b + c;
            let delta = if den != 0.0 { 0.5 * (a - c) / den } else { 0.0 };
            let omega = (i as f64 + delta) * d_omega;
            (omega >= omega_min && omega <= omega_max).then_some(Peak {
                omega,
                amplitude: mag[i],
            })
        })
        .chain(nyquist.filter(|p| p.omega >= omega_min && p.omega <= omega_max))
        .collect();
    peaks.sort_by(|p, q| q.amplitude.total_cmp(&p.amplitude));
    peaks.truncate(count);
    peaks
}

/// k_eq/k of Eq. 2.34 as Fig. 2.6 measures it: from the dominant line of `x1` (sampled every
/// `dt` [s]) between 0.2 ω0 and 5 ω0 [rad/s], ω_eq = ω0 √(k_eq/k) (Eq. 2.35); `None` without
/// a line there. The free response under regular switching sits in that band; a forcing
/// frequency inside it would be taken instead.
pub fn equivalent_stiffness_ratio(x1: &[f64], dt: f64, omega0: f64) -> Option<f64> {
    dominant_frequencies(x1, dt, 1, 0.2 * omega0, 5.0 * omega0)
        .first()
        .map(|p| (p.omega / omega0).powi(2))
}
