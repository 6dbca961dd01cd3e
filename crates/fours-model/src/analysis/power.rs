//! Moving averages of the powers P_k, P_F, P_res (Fig. 2.10 l), exact from the energy books.

use crate::engine::Sample;
use std::collections::VecDeque;

/// Window means over the last `window` seconds, taken from the exact books: mean P_F is the
/// disturbance's work over the window, mean P_k the change of the springs' energy
/// (P_k = dU/dt, Eq. 2.50), mean P_res = P̄_F − P̄_k (Eq. 2.49).
/// Memory: one entry per sample in the window.
#[derive(Clone, Debug)]
pub struct PowerAverages {
    window: f64,
    history: VecDeque<(f64, f64, f64)>,
}

/// Mean powers over a window [W].
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct MeanPowers {
    pub springs: f64,
    pub disturbance: f64,
    pub resultant: f64,
}

impl PowerAverages {
    pub fn new(window: f64) -> Self {
        PowerAverages {
            window,
            history: VecDeque::new(),
        }
    }

    /// Feeds the sample; returns the means over the window once the window is full.
    pub fn push(&mut self, s: &Sample) -> Option<MeanPowers> {
        let entry = (s.t, s.books.work_disturbance, s.spring1 + s.spring2);
        self.history.push_back(entry);
        while self.history.len() > 2 && s.t - self.history[1].0 >= self.window {
            self.history.pop_front();
        }
        let first = self.history[0];
        let dt = s.t - first.0;
        if dt + 1e-9 * self.window < self.window {
            return None;
        }
        let disturbance = (entry.1 - first.1) / dt;
        let springs = (entry.2 - first.2) / dt;
        Some(MeanPowers {
            springs,
            disturbance,
            resultant: disturbance - springs,
        })
    }
}
