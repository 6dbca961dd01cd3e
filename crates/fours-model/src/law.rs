//! Switching laws: each decides the switch state S for the next sampling period from the
//! sampled plant outputs; the decision is held over the period (zero-order hold, Eq. 2.39).

use crate::plant::SwitchState;
use crate::ModelError;

/// What a law sees at the sampling instant t_n = n T_s (the zero-order-hold samples).
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Observation {
    /// Sample index n.
    pub n: u64,
    /// Sampling instant t_n [s].
    pub t: f64,
    /// Payload displacement x1(t_n) [m], absolute (x1 = u1 + u2 + x0 under base motion).
    pub x1: f64,
    /// Payload velocity ẋ1(t_n) [m/s], absolute.
    pub v1: f64,
    /// Connection-point displacement x2(t_n) [m], absolute (x2 = u2 + x0); the PSSS's
    /// deformation y of its switched spring.
    pub x2: f64,
    /// Base displacement x0(t_n) [m] (0 without base motion).
    pub x0: f64,
    /// Base velocity ẋ0(t_n) [m/s].
    pub v0: f64,
}

/// A law's output for one sampling period.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Decision {
    /// The switch state held until the next sampling instant.
    pub state: SwitchState,
    /// The law's decision variable (ẋ1z, s_z, f(x1)_z, or the duty-cycle phase).
    pub variable: f64,
    /// A switch the law fixes in advance (an open-loop schedule) inside the coming period:
    /// the engine splits the period there. A time outside (t_n, t_n + T_s) is ignored; the
    /// law decides again at t_n + T_s.
    pub scheduled: Option<ScheduledSwitch>,
}

impl Decision {
    /// `state` held over the whole period (zero-order hold, Eq. 2.39).
    pub fn held(state: SwitchState, variable: f64) -> Self {
        Decision {
            state,
            variable,
            scheduled: None,
        }
    }
}

/// From `t` on, the switch state is `state`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ScheduledSwitch {
    /// The switching instant [s].
    pub t: f64,
    pub state: SwitchState,
}

/// A switching law, written once and used by every engine.
/// A law is `Any`, so that the run loop can be compiled for a built-in law's own type.
pub trait SwitchingLaw: Send + std::any::Any {
    /// The law's scene name.
    fn name(&self) -> &'static str;
    /// Decides S for [t_n, t_n + T_s) from the samples at t_n.
    fn decide(&mut self, obs: &Observation) -> Decision;
}

/// Velocity zero-crossing law (Eq. 2.38 with the sampled velocity of Eq. 2.39–2.40):
/// S = [1, 0] if ẋ1z ≥ 0, else [0, 1].
#[derive(Clone, Debug, Default)]
pub struct VelocityZeroCrossing;

impl SwitchingLaw for VelocityZeroCrossing {
    fn name(&self) -> &'static str {
        "velocity"
    }
    #[inline]
    fn decide(&mut self, obs: &Observation) -> Decision {
        Decision::held(by_sign(obs.v1), obs.v1)
    }
}

/// A scene's law sorted once for the run loop: the thesis's velocity law as its own type, for
/// which the loop is compiled apart and decides with no call; any other through its vtable.
pub enum LawDispatch {
    Velocity(VelocityZeroCrossing),
    Dynamic(Box<dyn SwitchingLaw>),
}

impl From<Box<dyn SwitchingLaw>> for LawDispatch {
    fn from(law: Box<dyn SwitchingLaw>) -> Self {
        use std::any::Any;
        if (law.as_ref() as &dyn Any).is::<VelocityZeroCrossing>() {
            let law: Box<dyn Any> = law;
            LawDispatch::Velocity(*law.downcast().expect("a velocity law"))
        } else {
            LawDispatch::Dynamic(law)
        }
    }
}

fn by_sign(s: f64) -> SwitchState {
    if s >= 0.0 {
        SwitchState::K1
    } else {
        SwitchState::K2
    }
}

/// Switching-surface law s = ẋ1 + λ x1 (Eq. 5.11, λ = ω0 in the thesis), sampled
/// (Eq. 5.16–5.18): S = [1, 0] if s_z ≥ 0, else [0, 1] (Eq. 5.15).
#[derive(Clone, Debug)]
pub struct SwitchingSurface {
    /// Slope λ of the surface [1/s].
    pub lambda: f64,
}

impl SwitchingLaw for SwitchingSurface {
    fn name(&self) -> &'static str {
        "surface"
    }
    fn decide(&mut self, obs: &Observation) -> Decision {
        let s = obs.v1 + self.lambda * obs.x1;
        Decision::held(by_sign(s), s)
    }
}

/// PID law on the error e = x1ref − x1 (Eq. 5.20–5.22), evaluated at the samples.
///
/// Sign: Eq. 5.23 as printed selects [1, 0] for f ≥ 0, which with Kp = Ki = 0 (f = −Kd ẋ1)
/// is the opposite of Eq. 2.38. We select S = [1, 0] for f_z ≤ 0 and [0, 1] for f_z > 0,
/// so that Kd alone reduces to the velocity law (2.38) and Kp = ω0 Kd to the surface law
/// (5.15), with the same tie-breaking at zero as both.
///
/// The integral is the controller's left-rectangle sum I_n = Σ_{i<n} e_i T_s; the derivative
/// of the error is −ẋ1 (x1ref is constant).
#[derive(Clone, Debug)]
pub struct Pid {
    /// Proportional gain Kp [1/s] (relative to Kd = 1 the gains are rates).
    pub kp: f64,
    /// Integral gain Ki [1/s²].
    pub ki: f64,
    /// Derivative gain Kd [-].
    pub kd: f64,
    /// Reference position x1ref [m].
    pub x_ref: f64,
    ts: f64,
    integral: f64,
}

impl Pid {
    pub fn new(kp: f64, ki: f64, kd: f64, x_ref: f64, ts: f64) -> Self {
        Pid {
            kp,
            ki,
            kd,
            x_ref,
            ts,
            integral: 0.0,
        }
    }
}

impl SwitchingLaw for Pid {
    fn name(&self) -> &'static str {
        "pid"
    }
    fn decide(&mut self, obs: &Observation) -> Decision {
        let e = self.x_ref - obs.x1;
        let f = self.kp * e + self.ki * self.integral - self.kd * obs.v1;
        self.integral += e * self.ts;
        let state = if f <= 0.0 {
            SwitchState::K1
        } else {
            SwitchState::K2
        };
        Decision::held(state, f)
    }
}

/// Open-loop regular switching (Sec. 2.3): period T_sw = 2π/Ω_sw (Eq. 2.19), spring 1 for
/// the first D_k1 T_sw of each period (Eq. 2.20), spring 2 for the rest. It runs on the
/// controller clock, so T_sw and D_k1 T_sw must be whole numbers of sampling periods.
#[derive(Clone, Debug)]
pub struct DutyCycle {
    samples_per_period: u64,
    samples_k1: u64,
}

impl DutyCycle {
    /// `t_sw` [s], `d_k1` ∈ [0, 1], sampling period `ts` [s].
    pub fn new(t_sw: f64, d_k1: f64, ts: f64) -> Result<Self, ModelError> {
        if !(0.0..=1.0).contains(&d_k1) {
            return Err(ModelError::Range {
                field: "d_k1",
                value: d_k1,
                allowed: "0 <= d_k1 <= 1",
            });
        }
        let per = whole(t_sw / ts, "eta_sw", t_sw / ts)?;
        if per < 1 {
            return Err(ModelError::Range {
                field: "eta_sw",
                value: t_sw,
                allowed: "a switching period of at least one sampling period (eta_sw <= eta_s)",
            });
        }
        let k1 = whole(d_k1 * per as f64, "d_k1", d_k1)?;
        Ok(DutyCycle {
            samples_per_period: per,
            samples_k1: k1,
        })
    }
}

fn whole(x: f64, field: &'static str, value: f64) -> Result<u64, ModelError> {
    let r = x.round();
    if (x - r).abs() > 1e-6 * x.abs().max(1.0) {
        return Err(ModelError::Range {
            field,
            value,
            allowed: "a value that puts every switching instant on the sampling grid \
                      (T_sw / T_s and D_k1 T_sw / T_s whole numbers)",
        });
    }
    Ok(r as u64)
}

impl SwitchingLaw for DutyCycle {
    fn name(&self) -> &'static str {
        "duty_cycle"
    }
    fn decide(&mut self, obs: &Observation) -> Decision {
        let phase = obs.n % self.samples_per_period;
        let state = if phase < self.samples_k1 {
            SwitchState::K1
        } else {
            SwitchState::K2
        };
        Decision::held(state, phase as f64 / self.samples_per_period as f64)
    }
}

/// A fixed state: the passive systems (one spring, or both in series).
#[derive(Clone, Debug)]
pub struct Fixed(pub SwitchState);

impl SwitchingLaw for Fixed {
    fn name(&self) -> &'static str {
        "fixed"
    }
    fn decide(&mut self, _obs: &Observation) -> Decision {
        Decision::held(self.0, 0.0)
    }
}

/// The PSSS's open loop of [19] (Sec. 6.3.1): S = [0, 1] (its switch s open, k − Δk) for
/// t < `t_close`, S = [1, 0] (s closed, k) from then on, switching exactly at `t_close`,
/// inside a sampling period if need be. Chapter 6 closes it at the end of the shock, t_close = τ.
#[derive(Clone, Debug)]
pub struct PsssOpenLoop {
    /// The switching instant [s], ≥ 0.
    pub t_close: f64,
}

impl SwitchingLaw for PsssOpenLoop {
    fn name(&self) -> &'static str {
        "psss_open"
    }
    fn decide(&mut self, obs: &Observation) -> Decision {
        if self.t_close <= obs.t {
            return Decision::held(SwitchState::K1, 1.0);
        }
        Decision {
            state: SwitchState::K2,
            variable: 0.0,
            scheduled: Some(ScheduledSwitch {
                t: self.t_close,
                state: SwitchState::K1,
            }),
        }
    }
}

/// The closed loop of Eq. 2.4: S = [1, 0] (the PSSS's s closed, k_eff = k) if z ż > 0, else
/// [0, 1] (k − Δk), on the relative z = x1 − x0 sampled at t_n: Eq. 2.4 comes from dU/dt of
/// the springs, whose deformation under base motion is x1 − x0 (the thesis does not say
/// which x1 it means in chapter 6). The decision variable is z ż.
#[derive(Clone, Debug, Default)]
pub struct PsssClosedLoop;

impl PsssClosedLoop {
    /// Eq. 2.4: whether the stiff state follows a sample of z and ż.
    pub fn stiff(z: f64, z_dot: f64) -> bool {
        z * z_dot > 0.0
    }
}

impl SwitchingLaw for PsssClosedLoop {
    fn name(&self) -> &'static str {
        "psss_closed"
    }
    fn decide(&mut self, obs: &Observation) -> Decision {
        let (z, z_dot) = (obs.x1 - obs.x0, obs.v1 - obs.v0);
        let state = if Self::stiff(z, z_dot) {
            SwitchState::K1
        } else {
            SwitchState::K2
        };
        Decision::held(state, z * z_dot)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The velocity law is compiled in, any other law is kept, and both decide as the law
    /// they were made of.
    #[test]
    fn a_dispatched_law_decides_as_its_law() {
        let obs = |v1: f64, x1: f64| Observation {
            v1,
            x1,
            ..Default::default()
        };
        let make = |velocity: bool| -> Box<dyn SwitchingLaw> {
            if velocity {
                Box::new(VelocityZeroCrossing)
            } else {
                Box::new(SwitchingSurface { lambda: 2.0 })
            }
        };
        for velocity in [true, false] {
            let (mut law, mut dispatched) = (make(velocity), LawDispatch::from(make(velocity)));
            assert_eq!(matches!(dispatched, LawDispatch::Velocity(_)), velocity);
            let inner: &mut dyn SwitchingLaw = match &mut dispatched {
                LawDispatch::Velocity(l) => l,
                LawDispatch::Dynamic(l) => l.as_mut(),
            };
            assert_eq!(inner.name(), law.name());
            for (v1, x1) in [(0.5, -1.0), (-0.5, 1.0), (0.0, -0.1), (-1e-300, 0.0)] {
                assert_eq!(inner.decide(&obs(v1, x1)), law.decide(&obs(v1, x1)));
            }
        }
    }
}
