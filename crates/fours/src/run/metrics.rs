//! The named figures a run ends with: printed by `fours run`, one column each in a
//! `fours sweep` table. Every engine fills in the ones that mean something for it.

use crate::registry::{describe, METRICS};
use fours_model::analysis::identification::Sweep;
use fours_model::analysis::metrics::{Extremes, Rms, SwitchCounter};
use fours_model::analysis::shock::ShockCriteria;
use fours_model::{Sample, SwitchState};

/// One value per metric name, in the order of [`METRICS`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Metrics(pub Vec<(&'static str, f64)>);

impl Metrics {
    pub fn get(&self, name: &str) -> Option<f64> {
        self.0.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
    }

    /// fit_SIGNAL [%] and nrmse_SIGNAL [-] of a comparison with a log.
    pub(super) fn set_fit(&mut self, signal: &str, fit: f64, nrmse: f64) {
        let name = |prefix: &str| {
            METRICS
                .iter()
                .map(|(n, _)| *n)
                .find(|n| n.strip_prefix(prefix) == Some(signal))
        };
        if let (Some(f), Some(e)) = (name("fit_"), name("nrmse_")) {
            self.set(f, fit);
            self.set(e, nrmse);
        }
    }

    fn set(&mut self, name: &'static str, v: f64) {
        debug_assert!(describe(name).is_some(), "{name} is not in METRICS");
        self.0.push((name, v));
        self.0
            .sort_by_key(|(n, _)| METRICS.iter().position(|(m, _)| m == n));
    }
}

/// The figures every engine collects over its samples, with constant memory; `S` is the
/// engine's switch state (the 4S's S, the PSSS's s).
pub struct Collector<S = SwitchState> {
    switches: SwitchCounter<S>,
    /// x1's extremes before and from `late_from`, the run's last tenth: each sample updates
    /// one of the two, and the whole run's are both merged.
    early: Extremes,
    late: Extremes,
    late_from: f64,
    rms: Rms,
    /// Whether any of the three analyses below is on: one test a sample while none is.
    analyses: bool,
    shock: Option<ShockCriteria>,
    /// Sec. 4.4.1's identification of the run (`[analysis] identification`).
    identification: Option<Sweep>,
    /// Whether the plant is rotational, for the identification's symbols and units.
    rotational: bool,
    /// x1 kept for the spectrum of `[analysis] equivalent_stiffness`.
    spectrum: Option<Spectrum>,
}

/// x1 at every `stride`-th sample, at most [`Spectrum::MAX`] of them, for k_eq (Fig. 2.6).
pub struct Spectrum {
    x1: Vec<f64>,
    stride: u64,
    n: u64,
    /// The time between kept samples [s].
    dt: f64,
    omega0: f64,
}

impl Spectrum {
    /// Samples kept at most: 32 MB.
    pub const MAX: u64 = 1 << 22;

    /// For a run of `samples` periods `ts` [s] of a plant of ω0 [rad/s].
    pub fn new(samples: u64, ts: f64, omega0: f64) -> Self {
        let stride = (samples + 1).div_ceil(Self::MAX).max(1);
        Spectrum {
            x1: Vec::with_capacity(((samples + 1) / stride + 1) as usize),
            stride,
            n: 0,
            dt: ts * stride as f64,
            omega0,
        }
    }

    #[inline]
    fn push(&mut self, x1: f64) {
        if self.n % self.stride == 0 {
            self.x1.push(x1);
        }
        self.n += 1;
    }

    /// k_eq/k from the kept samples (Eq. 2.34, 2.35), NaN without a line.
    fn k_eq(&self) -> f64 {
        fours_model::analysis::spectrum::equivalent_stiffness_ratio(&self.x1, self.dt, self.omega0)
            .unwrap_or(f64::NAN)
    }
}

impl<S: Copy + PartialEq> Collector<S> {
    /// `t_end` [s] sets the late window (its last tenth).
    pub fn new(t_end: f64, shock: Option<ShockCriteria>) -> Self {
        Collector {
            switches: SwitchCounter::default(),
            early: Extremes::default(),
            late: Extremes::default(),
            late_from: 0.9 * t_end,
            rms: Rms::default(),
            analyses: shock.is_some(),
            shock,
            identification: None,
            rotational: false,
            spectrum: None,
        }
    }

    /// Keeps x1 for the spectrum of `[analysis] equivalent_stiffness`.
    pub fn spectral(mut self, spectrum: Option<Spectrum>) -> Self {
        self.spectrum = spectrum;
        self.analyses |= self.spectrum.is_some();
        self
    }

    /// Identifies the run from its samples (x1, ẋ1, driving force; θ1, θ̇1, M_d on a
    /// `rotational` plant), `sweep` set up with T_s and the engine's speed at rest.
    pub fn identifying(mut self, sweep: Option<Sweep>, rotational: bool) -> Self {
        self.identification = sweep;
        self.rotational = rotational;
        self.analyses |= self.identification.is_some();
        self
    }

    /// The sample at t: x1 for every metric; `identified` gives (ẋ1, the driving force) to
    /// the identification and is called only while it is on.
    #[inline(always)]
    pub fn push(&mut self, t: f64, x1: f64, state: S, identified: impl FnOnce() -> (f64, f64)) {
        self.switches.push(state);
        if t >= self.late_from {
            self.late.push(x1);
        } else {
            self.early.push(x1);
        }
        self.rms.push(x1);
        if self.analyses {
            // Off in most runs: marked rare, so that the run loop's values are saved around
            // the analyses' calls only here.
            std::hint::cold_path();
            // Called here, not inside `analyse`: a closure handed to a call would pass the
            // run loop's state by address, which keeps that state in memory on every sample.
            let identified = self.identification.is_some().then(identified);
            self.analyse(t, x1, identified);
        }
    }

    #[inline]
    fn analyse(&mut self, t: f64, x1: f64, identified: Option<(f64, f64)>) {
        if let Some(s) = &mut self.spectrum {
            s.push(x1);
        }
        if let Some(c) = &mut self.shock {
            c.push(t, x1);
        }
        if let (Some(s), Some((v1, force))) = (&mut self.identification, identified) {
            s.push(x1, v1, force);
        }
    }

    /// The metrics of a run that ended at `last`.
    pub fn finish(&self, last: &Sample) -> Metrics {
        let b = &last.books;
        let mut m = Metrics::default();
        for (name, v) in [
            ("x1_max", self.early.merged(&self.late).peak()),
            ("x1_rms", self.rms.value()),
            // A run that stopped before its last tenth has no late peak: NaN, not inf.
            ("x1_late_peak", finite_or_nan(self.late.peak())),
            ("u1_end", last.u1),
            ("u2_end", last.u2),
            ("stored_energy", last.spring1 + last.spring2),
            ("kinetic_energy", last.kinetic),
            ("work_disturbance", b.work_disturbance),
            ("work_base", b.work_base),
            ("dissipated", b.viscous + b.coulomb + b.clutch),
            ("switches", self.switches.switches() as f64),
            ("switch_fraction", self.switches.fraction()),
        ] {
            m.set(name, v);
        }
        if let Some(lines) = self.identification.as_ref().and_then(Sweep::lines) {
            m.set("k_lines", lines.stiffness());
            m.set("coulomb_lines", lines.coulomb());
        }
        if let Some(f) = self.identification.as_ref().and_then(Sweep::dynamic) {
            m.set("k_dynamic", f.stiffness);
            m.set("inertia_dynamic", f.inertia);
            m.set("viscous_dynamic", f.viscous);
            m.set("coulomb_dynamic", f.coulomb);
        }
        if let Some(s) = &self.spectrum {
            m.set("k_eq", s.k_eq());
        }
        if let Some(c) = &self.shock {
            m.set("x_s_max", c.shock_ratio());
            m.set("x_r_max", c.residual_ratio());
            m.set("x_r_peak", c.residual_peak_ratio());
        }
        m
    }
}

/// `v` if finite, else NaN: the peak of a window no sample reached.
fn finite_or_nan(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        f64::NAN
    }
}

impl<S> Collector<S> {
    /// The summary lines of the run's analyses: shock criteria, identification.
    pub fn notes(&self, t_end: f64) -> Vec<String> {
        let shock = self.shock.as_ref().map(|c| shock_note(c, t_end));
        let identification = self
            .identification
            .as_ref()
            .map(|s| identification_note(s, self.rotational));
        shock.into_iter().chain(identification).collect()
    }
}

/// The shock criteria of a versine-base run, and whether the run covered their windows.
fn shock_note(c: &ShockCriteria, t_end: f64) -> String {
    let short = if t_end < c.end() {
        format!(
            " (the run ends at {t_end:.3} s, before the residual window ends at {:.3} s)",
            c.end()
        )
    } else {
        String::new()
    };
    format!(
        "shock      x_S,max/x̂0 = {:.4} over 0…{:.3} s (Eq. 6.9), x_R,max/x̂0 = {:.4e} (Eq. 6.10){short}",
        c.shock_ratio(),
        c.shock_end(),
        c.residual_ratio()
    )
}

/// Both identifications in SI units, in the thesis's symbols on a rotational plant (M_d, θ1:
/// N·m, rad) and the translational ones otherwise (F, x1: N, m).
pub(crate) fn identification_note(s: &Sweep, rotational: bool) -> String {
    let [f, x, v, k, fc, m] = if rotational {
        ["M_d", "θ1", "θ̇1", "kθ", "M_fc", "J"]
    } else {
        ["F", "x1", "ẋ1", "k", "F_c", "m"]
    };
    let lines = match s.lines() {
        Some(q) => format!(
            "lines of Eq. 4.31 {f} = {:.5} {x} {:+.5} ({v} > 0) and {:.5} {x} {:+.5} ({v} < 0): {k} = {:.5}, {fc} = {:.5}",
            q.rising.slope,
            q.rising.intercept,
            q.falling.slope,
            q.falling.intercept,
            q.stiffness(),
            q.coulomb()
        ),
        None => "no regression lines: the run does not move both ways".into(),
    };
    let dynamic = match s.dynamic() {
        Some(d) => format!(
            "dynamic fit {k} = {:.5}, {m} = {:.5}, d = {:.4e}, {fc} = {:.5}",
            d.stiffness, d.inertia, d.viscous, d.coulomb
        ),
        None => "no dynamic fit: too few slipping samples".into(),
    };
    format!("identify   {lines}; {dynamic}")
}

/// The rig's own figures, added to the collector's; `books` the run's energy books.
pub fn add_rig(
    m: &mut Metrics,
    locks: u64,
    delay_sum: f64,
    slips: u64,
    overloads: u64,
    books: Option<&fours_rig::RigBooks>,
) {
    m.set("locks", locks as f64);
    m.set(
        "lock_delay",
        if locks > 0 {
            delay_sum / locks as f64
        } else {
            f64::NAN
        },
    );
    m.set("slips", slips as f64);
    m.set("overloads", overloads as f64);
    if let Some(b) = books {
        m.set("motor_work", b.motor_work);
        // A free decay's energy comes from its initial state, a forced run's from the work.
        let input = (b.initial + b.motor_work.abs() + b.base_work.abs()).max(f64::MIN_POSITIVE);
        m.set("energy_residual", b.residual() / input);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_keep_the_order_of_the_table() {
        let mut m = Metrics::default();
        m.set("slips", 2.0);
        m.set("x1_max", 1.0);
        assert_eq!(m.0, vec![("x1_max", 1.0), ("slips", 2.0)]);
        assert_eq!(m.get("slips"), Some(2.0));
        assert!(describe("x_s_max").is_some() && describe("nope").is_none());
    }
}
