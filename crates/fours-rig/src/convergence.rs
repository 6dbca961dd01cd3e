//! Step-size-independent measures of a rig run, for the physics step's convergence study.
//!
//! Pointwise trajectories of a switching law do not converge in dt: a sampled decision near a
//! tie flips between step sizes and the runs part by a switching period. What Fig. 4.20 shows
//! does converge: how the energy builds up in the two springs (window means of u1 and u2), the
//! energy stored at the end and how much the plate moves (θ1 RMS and peak), once the decisions
//! are the same: a run at a coarser step [`Replay`]s the switching sequence a finer run's law
//! chose ([`Recording`]), so that the comparison isolates the physics step's error.

use std::sync::{Arc, Mutex};

use fours_model::{Decision, Observation, SwitchState, SwitchingLaw};

use crate::app::{RigError, RigSample};
use crate::config::RigConfig;
use crate::elements::spring;

/// The measures of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunMeasures {
    /// Mean of u1 over each window [rad].
    pub u1_means: Vec<f64>,
    /// Mean of u2 over each window [rad].
    pub u2_means: Vec<f64>,
    /// Spring potential energy at the last sample [J].
    pub spring_energy_end: f64,
    /// RMS of θ1 over the run [rad].
    pub theta1_rms: f64,
    /// max |θ1| over the run [rad].
    pub theta1_max: f64,
}

/// Accumulates [`RunMeasures`] from the samples of a run, windows of `window` [s] from t = 0
/// (a last, incomplete window is dropped).
#[derive(Clone, Debug)]
pub struct MeasureAccumulator {
    window: f64,
    /// Window sums of u1, u2 and their sample count.
    sums: Vec<(f64, f64, u64)>,
    squares: f64,
    count: u64,
    peak: f64,
    last: Option<[f64; 2]>,
}

impl MeasureAccumulator {
    pub fn new(window: f64) -> Self {
        MeasureAccumulator {
            window,
            sums: vec![],
            squares: 0.0,
            count: 0,
            peak: 0.0,
            last: None,
        }
    }

    pub fn push(&mut self, s: &RigSample) {
        let w = (s.t / self.window * (1.0 + 1e-12)).floor() as usize;
        if self.sums.len() <= w {
            self.sums.resize(w + 1, (0.0, 0.0, 0));
        }
        let e = &mut self.sums[w];
        e.0 += s.u1;
        e.1 += s.u2;
        e.2 += 1;
        self.squares += s.theta1 * s.theta1;
        self.count += 1;
        self.peak = self.peak.max(s.theta1.abs());
        self.last = Some([s.u1, s.u2]);
    }

    /// The measures, with the spring energy of `scene`'s springs; `end` [s] is the run's
    /// length, so that only complete windows count.
    pub fn finish(&self, scene: &RigConfig, end: f64) -> RunMeasures {
        let full = (end / self.window * (1.0 + 1e-9)).floor() as usize;
        let means = |f: fn(&(f64, f64, u64)) -> f64| {
            self.sums
                .iter()
                .take(full)
                .map(|e| f(e) / e.2.max(1) as f64)
                .collect()
        };
        let [u1, u2] = self.last.unwrap_or([0.0; 2]);
        RunMeasures {
            u1_means: means(|e| e.0),
            u2_means: means(|e| e.1),
            spring_energy_end: spring::energy(&scene.springs[0], u1)
                + spring::energy(&scene.springs[1], u2),
            theta1_rms: (self.squares / self.count.max(1) as f64).sqrt(),
            theta1_max: self.peak,
        }
    }
}

impl RunMeasures {
    /// Every measure with its name.
    pub fn named(&self) -> Vec<(String, f64)> {
        let mut v = vec![];
        for (i, m) in self.u1_means.iter().enumerate() {
            v.push((format!("u1 mean w{i}"), *m));
        }
        for (i, m) in self.u2_means.iter().enumerate() {
            v.push((format!("u2 mean w{i}"), *m));
        }
        v.push(("spring energy end".into(), self.spring_energy_end));
        v.push(("theta1 rms".into(), self.theta1_rms));
        v.push(("theta1 max".into(), self.theta1_max));
        v
    }

    /// |self − reference| / |reference| of every measure, with its name.
    pub fn relative_differences(&self, reference: &RunMeasures) -> Vec<(String, f64)> {
        self.named()
            .into_iter()
            .zip(reference.named())
            .map(|((name, a), (_, b))| (name, ((a - b) / b).abs()))
            .collect()
    }
}

/// A law that records the decisions of another, one per sampling instant.
pub struct Recording {
    pub inner: Box<dyn SwitchingLaw>,
    pub log: Arc<Mutex<Vec<SwitchState>>>,
}

impl SwitchingLaw for Recording {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn decide(&mut self, obs: &Observation) -> Decision {
        let d = self.inner.decide(obs);
        self.log.lock().expect("log").push(d.state);
        d
    }
}

/// A law that replays a recorded sequence: decision n at sampling instant n, the last one held
/// beyond the record.
pub struct Replay(pub Vec<SwitchState>);

impl SwitchingLaw for Replay {
    fn name(&self) -> &'static str {
        "replay"
    }
    fn decide(&mut self, obs: &Observation) -> Decision {
        let n = (obs.n as usize).min(self.0.len().saturating_sub(1));
        Decision::held(self.0.get(n).copied().unwrap_or(SwitchState::K1), 0.0)
    }
}

/// Runs `scene` under `law` and returns its measures over windows of `window` [s] and the
/// decisions the law took.
pub fn measure_recorded(
    scene: RigConfig,
    law: Box<dyn SwitchingLaw>,
    window: f64,
) -> Result<(RunMeasures, Vec<SwitchState>), RigError> {
    let log = Arc::new(Mutex::new(vec![]));
    let rec = Recording {
        inner: law,
        log: log.clone(),
    };
    let m = measure(scene, Box::new(rec), window)?;
    let decisions = std::mem::take(&mut *log.lock().expect("log"));
    Ok((m, decisions))
}

/// Runs `scene` under `law` and returns its measures over windows of `window` [s].
pub fn measure(
    scene: RigConfig,
    law: Box<dyn SwitchingLaw>,
    window: f64,
) -> Result<RunMeasures, RigError> {
    let mut acc = MeasureAccumulator::new(window);
    let end = scene.duration;
    let keep = scene.clone();
    crate::app::run_rig(scene, law, |s| acc.push(s), |_| {})?;
    Ok(acc.finish(&keep, end))
}

/// A run's measures against a finer run's, the coarse run replaying the fine run's decisions.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// The fine run's measures.
    pub reference: RunMeasures,
    /// Each measure's relative difference from the reference's.
    pub differences: Vec<(String, f64)>,
}

impl Comparison {
    /// The largest relative difference and its measure.
    pub fn worst(&self) -> (&str, f64) {
        self.differences
            .iter()
            .map(|(n, d)| (n.as_str(), *d))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .expect("measures")
    }
}

impl std::fmt::Display for Comparison {
    /// The relative differences in %.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let cells: Vec<String> = self
            .differences
            .iter()
            .map(|(n, d)| format!("{n} {:.3}", 100.0 * d))
            .collect();
        write!(f, "{} %", cells.join(", "))
    }
}

/// `coarse` against the same scene at `factor`× its steps per sample under `law`, the coarse
/// run replaying the fine run's decisions (windows of `window` [s]).
pub fn against_finer(
    coarse: RigConfig,
    law: Box<dyn SwitchingLaw>,
    factor: u32,
    window: f64,
) -> Result<Comparison, RigError> {
    let mut fine = coarse.clone();
    fine.steps_per_sample *= factor;
    let (reference, decisions) = measure_recorded(fine, law, window)?;
    let run = measure(coarse, Box::new(Replay(decisions)), window)?;
    let differences = run.relative_differences(&reference);
    Ok(Comparison {
        reference,
        differences,
    })
}
