//! Switching-law plugins: what a scene's `[law] kind` can name.
//!
//! The built-in laws are registered the way a user's are: a plugin crate implements
//! [`LawPlugin`] for its law, adds it with [`crate::Plugins::with_law`] and runs the CLI
//! through [`crate::main`] (plugins/deadband-law is one). Every engine that samples a law (the
//! exact engine, the multibody rig) takes the [`SwitchingLaw`] the plugin builds, so a new law
//! runs everywhere without touching the rest.

use super::keys::{check, Key, KeyError, KeyKind, Keys};
use fours_model::{
    DutyCycle, Fixed, ModelError, Pid, PsssClosedLoop, PsssOpenLoop, SwitchState, SwitchingLaw,
    SwitchingSurface, VelocityZeroCrossing,
};
use std::fmt;
use std::sync::Arc;

/// The scene's facts a law is built from.
#[derive(Copy, Clone, Debug)]
pub struct LawContext {
    /// ω0 = √(k1/m1) [rad/s] (Eq. 2.21; the rig: √(kθ1/J1)).
    pub omega0: f64,
    /// η_s = ω_s/ω0 [-] (Eq. 2.51).
    pub eta_s: f64,
    /// T_s = 2π/(η_s ω0) [s].
    pub ts: f64,
    /// The duration τ of a versine base's shock [s] (Eq. 6.6), if the scene has one.
    pub shock_duration: Option<f64>,
}

/// A switching law a scene can name.
pub trait LawPlugin: Send + Sync {
    /// The name scenes give as `[law] kind`.
    fn name(&self) -> &'static str;
    /// One line: what the law does and its equation.
    fn summary(&self) -> &'static str;
    /// The keys it takes; any other key is an error.
    fn keys(&self) -> &'static [Key] {
        &[]
    }
    /// Builds the law from keys already checked against [`LawPlugin::keys`]; an error names
    /// the key (a [`ModelError::Range`] converts with its field as the key).
    fn build(&self, keys: &Keys, ctx: &LawContext) -> Result<Box<dyn SwitchingLaw>, KeyError>;
}

impl fmt::Debug for dyn LawPlugin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "LawPlugin({})", self.name())
    }
}

/// The laws scenes can name, in the order `fours laws` lists them.
#[derive(Clone)]
pub struct Laws(Vec<Arc<dyn LawPlugin>>);

impl Default for Laws {
    fn default() -> Self {
        Laws::builtin()
    }
}

impl Laws {
    /// The thesis's laws: velocity, surface, pid, duty_cycle, fixed, and the PSSS's
    /// psss_open and psss_closed (Sec. 6.3.1).
    pub fn builtin() -> Self {
        Laws(vec![
            Arc::new(Velocity),
            Arc::new(Surface),
            Arc::new(PidLaw),
            Arc::new(DutyCycleLaw),
            Arc::new(FixedLaw),
            Arc::new(PsssOpen),
            Arc::new(PsssClosed),
        ])
    }

    /// Adds a law.
    ///
    /// # Panics
    /// If its name is already taken (by a built-in or another plugin): a scene's `kind` must
    /// mean one law.
    pub fn with(mut self, law: impl LawPlugin + 'static) -> Self {
        let name = law.name();
        super::register(&mut self.0, Arc::new(law), name, |l| l.name(), "a law");
        self
    }

    pub fn get(&self, name: &str) -> Option<&Arc<dyn LawPlugin>> {
        self.0.iter().find(|l| l.name() == name)
    }

    pub fn iter(&self) -> impl Iterator<Item = &Arc<dyn LawPlugin>> {
        self.0.iter()
    }

    /// The registered names, comma-separated.
    pub fn names(&self) -> String {
        self.0
            .iter()
            .map(|l| l.name())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The error for a `kind` no law has: the names that do exist.
    pub fn unknown(&self, kind: &str) -> String {
        format!("unknown law `{kind}`: the laws are {}", self.names())
    }

    /// Checks a `[law]` table (`kind` and `keys`) and builds its law; an error names the
    /// dotted key (`law.eta_sw`).
    pub fn build(
        &self,
        kind: &str,
        keys: &Keys,
        ctx: &LawContext,
    ) -> Result<Box<dyn SwitchingLaw>, KeyError> {
        let fail = |key: &str, message: String| KeyError {
            key: format!("law.{key}"),
            message,
        };
        let Some(law) = self.get(kind) else {
            return Err(fail("kind", self.unknown(kind)));
        };
        check(&format!("law {kind}"), law.keys(), keys).map_err(|e| fail(&e.key, e.message))?;
        law.build(keys, ctx).map_err(|e| fail(&e.key, e.message))
    }
}

/// Velocity zero crossing (Eq. 2.38).
struct Velocity;

impl LawPlugin for Velocity {
    fn name(&self) -> &'static str {
        "velocity"
    }
    fn summary(&self) -> &'static str {
        "velocity zero crossing: S = [1,0] if the sampled velocity >= 0, else [0,1] (Eq. 2.38)"
    }
    fn build(&self, _: &Keys, _: &LawContext) -> Result<Box<dyn SwitchingLaw>, KeyError> {
        Ok(Box::new(VelocityZeroCrossing))
    }
}

/// Switching surface (Eq. 5.11, 5.15).
struct Surface;

impl LawPlugin for Surface {
    fn name(&self) -> &'static str {
        "surface"
    }
    fn summary(&self) -> &'static str {
        "switching surface s = v1 + lambda x1: S = [1,0] if s_z >= 0, else [0,1] (Eq. 5.11, 5.15)"
    }
    fn keys(&self) -> &'static [Key] {
        const KEYS: &[Key] = &[Key::number(
            "lambda",
            "slope of the surface [1/s] (default: omega0)",
        )];
        KEYS
    }
    fn build(&self, k: &Keys, ctx: &LawContext) -> Result<Box<dyn SwitchingLaw>, KeyError> {
        Ok(Box::new(SwitchingSurface {
            lambda: k.number("lambda").unwrap_or(ctx.omega0),
        }))
    }
}

/// PID law (Eq. 5.20–5.23).
struct PidLaw;

impl LawPlugin for PidLaw {
    fn name(&self) -> &'static str {
        "pid"
    }
    fn summary(&self) -> &'static str {
        "PID law on e = x_ref - x1, S = [1,0] if f_z <= 0 (Eq. 5.20-5.23, sign as in fours-model)"
    }
    fn keys(&self) -> &'static [Key] {
        const KEYS: &[Key] = &[
            Key::number("kp", "proportional gain Kp [1/s] (default 0)"),
            Key::number("ki", "integral gain Ki [1/s^2] (default 0)"),
            Key::number("kd", "derivative gain Kd [-] (default 0)"),
            Key::number("x_ref", "reference x1ref [m | rad] (default 0)"),
        ];
        KEYS
    }
    fn build(&self, k: &Keys, ctx: &LawContext) -> Result<Box<dyn SwitchingLaw>, KeyError> {
        let gain = |key| k.number(key).unwrap_or(0.0);
        Ok(Box::new(Pid::new(
            gain("kp"),
            gain("ki"),
            gain("kd"),
            gain("x_ref"),
            ctx.ts,
        )))
    }
}

/// Open-loop regular switching (Eq. 2.19–2.20).
struct DutyCycleLaw;

impl LawPlugin for DutyCycleLaw {
    fn name(&self) -> &'static str {
        "duty_cycle"
    }
    fn summary(&self) -> &'static str {
        "open-loop regular switching: spring 1 for d_k1 of each period 2 pi/(eta_sw omega0) (Eq. 2.19-2.20)"
    }
    fn keys(&self) -> &'static [Key] {
        &[
            Key {
                name: "eta_sw",
                doc:
                    "eta_sw = Omega_sw/omega0 [-], 0 < eta_sw <= sampling.eta_s, eta_s/eta_sw whole",
                required: true,
                kind: KeyKind::Number {
                    ok: |v| v > 0.0,
                    allowed: "0 < eta_sw <= sampling.eta_s",
                },
            },
            Key {
                name: "d_k1",
                doc: "D_k1, the share of spring 1 [-], 0 <= d_k1 <= 1, d_k1 eta_s/eta_sw whole",
                required: true,
                kind: KeyKind::Number {
                    ok: |v| (0.0..=1.0).contains(&v),
                    allowed: "0 <= d_k1 <= 1",
                },
            },
        ]
    }
    fn build(&self, k: &Keys, ctx: &LawContext) -> Result<Box<dyn SwitchingLaw>, KeyError> {
        let (eta_sw, d_k1) = (
            k.number("eta_sw").unwrap_or(f64::NAN),
            k.number("d_k1").unwrap_or(f64::NAN),
        );
        let per = ctx.eta_s / eta_sw;
        let law = DutyCycle::new(std::f64::consts::TAU / (eta_sw * ctx.omega0), d_k1, ctx.ts)
            .map_err(|e| match e {
                ModelError::Range { field: "eta_sw", .. } => KeyError {
                    key: "eta_sw".into(),
                    message: format!("{eta_sw} puts switching instants off the sampling grid: sampling.eta_s / eta_sw = {per} must be a whole number >= 1"),
                },
                ModelError::Range { field: "d_k1", .. } => KeyError {
                    key: "d_k1".into(),
                    message: format!("{d_k1} puts switching instants off the sampling grid: d_k1 * sampling.eta_s / eta_sw = {} must be a whole number", d_k1 * per),
                },
                e => e.into(),
            })?;
        Ok(Box::new(law))
    }
}

/// A fixed state: the passive systems.
struct FixedLaw;

impl LawPlugin for FixedLaw {
    fn name(&self) -> &'static str {
        "fixed"
    }
    fn summary(&self) -> &'static str {
        "a fixed state: one spring (k1, k2) or both in series, the passive systems"
    }
    fn keys(&self) -> &'static [Key] {
        &[Key {
            name: "state",
            doc: "k1 (S = [1,0]), k2 (S = [0,1]) or series (S = [1,1])",
            required: true,
            kind: KeyKind::Word(&["k1", "k2", "series"]),
        }]
    }
    fn build(&self, k: &Keys, _: &LawContext) -> Result<Box<dyn SwitchingLaw>, KeyError> {
        Ok(Box::new(Fixed(match k.word("state") {
            Some("k2") => SwitchState::K2,
            Some("series") => SwitchState::Both,
            _ => SwitchState::K1,
        })))
    }
}

/// The PSSS's open loop (Sec. 6.3.1): its switch closes once, at t_close.
struct PsssOpen;

impl LawPlugin for PsssOpen {
    fn name(&self) -> &'static str {
        "psss_open"
    }
    fn summary(&self) -> &'static str {
        "open loop of the PSSS: S = [0,1] (k - dk) until t_close, then [1,0] (k), switching inside a period (Sec. 6.3.1)"
    }
    fn keys(&self) -> &'static [Key] {
        &[Key {
            name: "t_close",
            doc: "when the switch closes [s], >= 0 (default: tau of the versine base)",
            required: false,
            kind: KeyKind::Number {
                ok: |v| v >= 0.0,
                allowed: ">= 0",
            },
        }]
    }
    fn build(&self, k: &Keys, ctx: &LawContext) -> Result<Box<dyn SwitchingLaw>, KeyError> {
        let t_close = k.number("t_close").or(ctx.shock_duration).ok_or(KeyError {
            key: "t_close".into(),
            message: "is required without a versine [base]".into(),
        })?;
        Ok(Box::new(PsssOpenLoop { t_close }))
    }
}

/// The PSSS's closed loop (Eq. 2.4).
struct PsssClosed;

impl LawPlugin for PsssClosed {
    fn name(&self) -> &'static str {
        "psss_closed"
    }
    fn summary(&self) -> &'static str {
        "closed loop of the PSSS: S = [1,0] (k) if z z' > 0 on z = x1 - x0, else [0,1] (k - dk) (Eq. 2.4)"
    }
    fn build(&self, _: &Keys, _: &LawContext) -> Result<Box<dyn SwitchingLaw>, KeyError> {
        Ok(Box::new(PsssClosedLoop))
    }
}
