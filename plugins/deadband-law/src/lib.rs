//! A switching-law plugin: the velocity law (Eq. 2.38) with a deadband.
//!
//! The velocity law toggles whenever the sampled velocity changes sign, also on the rig's
//! encoder quantisation: the rig's velocity estimate moves in steps of one plate-encoder count
//! per sample, 6.79e-3 rad/s, and the thesis reports a chattering start (Sec. 4.4.2). This law holds its last state while the
//! sampled velocity is inside the band −w ≤ ẋ1z < w:
//!
//! S = [1, 0] if ẋ1z ≥ w, [0, 1] if ẋ1z < −w, else the previous S,
//!
//! which is Eq. 2.38 for w = 0. It is written as a user would write one, against the public
//! API only: [`fours_model::SwitchingLaw`] for the law, [`fours::LawPlugin`] for its
//! scene keys, and `fours::main` for the command line (examples/fours-deadband.rs).

use fours::{Key, KeyError, KeyKind, Keys};
use fours::{LawContext, LawPlugin};
use fours_model::{Decision, Observation};
use fours_model::{SwitchState, SwitchingLaw};

/// The velocity law with a deadband of half-width `width` [m/s | rad/s].
#[derive(Clone, Debug)]
pub struct Deadband {
    pub width: f64,
    state: Option<SwitchState>,
}

impl Deadband {
    pub fn new(width: f64) -> Self {
        Deadband { width, state: None }
    }
}

impl SwitchingLaw for Deadband {
    fn name(&self) -> &'static str {
        "deadband"
    }
    fn decide(&mut self, obs: &Observation) -> Decision {
        let v = obs.v1;
        let state = if v >= self.width {
            SwitchState::K1
        } else if v < -self.width {
            SwitchState::K2
        } else {
            // Inside the band: hold; the first decision falls back to Eq. 2.38.
            self.state.unwrap_or(if v >= 0.0 {
                SwitchState::K1
            } else {
                SwitchState::K2
            })
        };
        self.state = Some(state);
        Decision::held(state, v)
    }
}

/// `[law] kind = "deadband"`, key `width`.
pub struct DeadbandPlugin;

impl LawPlugin for DeadbandPlugin {
    fn name(&self) -> &'static str {
        "deadband"
    }
    fn summary(&self) -> &'static str {
        "velocity law with a deadband: holds S while -width <= v1z < width (plugins/deadband-law)"
    }
    fn keys(&self) -> &'static [Key] {
        const KEYS: &[Key] = &[Key {
            name: "width",
            doc: "half-width w of the band [m/s | rad/s], >= 0 (0: the velocity law)",
            required: true,
            kind: KeyKind::Number {
                ok: |w| w >= 0.0,
                allowed: "a finite number >= 0",
            },
        }];
        KEYS
    }
    fn build(&self, keys: &Keys, _: &LawContext) -> Result<Box<dyn SwitchingLaw>, KeyError> {
        Ok(Box::new(Deadband::new(keys.number("width").unwrap_or(0.0))))
    }
}

#[cfg(test)]
mod tests;
