//! The options that name keys and values of many runs (`--vary`, `--shard`, `--free`,
//! `--target`), as the command line and the sweep and solve files write them.

use crate::registry::{metric_named, metric_names};

/// An option's text that does not parse, and why: shown as `--vary SPEC: why`.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{option} {spec}: {message}")]
pub struct SpecError {
    pub option: &'static str,
    pub spec: String,
    pub message: String,
}

impl SpecError {
    pub(crate) fn new(option: &'static str, spec: &str, message: impl Into<String>) -> Self {
        SpecError {
            option,
            spec: spec.into(),
            message: message.into(),
        }
    }

    fn vary(spec: &str, message: impl Into<String>) -> Self {
        Self::new("--vary", spec, message)
    }
}

/// A named variant of a sweep's scenes, run beside them (the baseline) as the outermost
/// dimension of the grid: `--variant "NAME: key=value; key=value"`, or a
/// `[[sweep.variants]]` table with `name` and `set`.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    pub name: String,
    /// Overrides on top of the sweep's `--set`, as `key=value`.
    pub set: Vec<String>,
}

impl Variant {
    /// The name of the scenes as they are, when variants are given.
    pub const BASELINE: &'static str = "baseline";

    /// A variant of this name and these overrides, checked: a name of letters, digits and
    /// `.-_+`, not `baseline`; at least one `key=value`.
    pub fn new(name: &str, set: Vec<String>) -> Result<Self, SpecError> {
        let name = name.trim();
        let bad = |m: String| SpecError::new("--variant", name, m);
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || ".-_+".contains(c))
        {
            return Err(bad(format!(
                "`{name}`: a variant's name is letters, digits and . - _ + (e.g. gap-0.4)"
            )));
        }
        if name == Self::BASELINE {
            return Err(bad(
                "`baseline` is the scenes as they are; name the variant otherwise".into(),
            ));
        }
        if set.is_empty() {
            return Err(bad("give at least one key=value".into()));
        }
        let mut out = vec![];
        for o in set {
            let o = o.trim();
            match o.split_once('=') {
                Some((k, v)) if !k.trim().is_empty() && !v.trim().is_empty() => {
                    out.push(format!("{}={}", k.trim(), v.trim()))
                }
                _ => return Err(bad(format!("`{o}` is not key=value"))),
            }
        }
        Ok(Variant {
            name: name.into(),
            set: out,
        })
    }

    /// `NAME: key=value; key=value`.
    pub fn parse(spec: &str) -> Result<Self, SpecError> {
        let Some((name, set)) = spec.split_once(':') else {
            return Err(SpecError::new(
                "--variant",
                spec,
                "give NAME: key=value[; key=value], e.g. \"gap-0.4: rig.air_gap=0.4e-3\"",
            ));
        };
        let set = set
            .split(';')
            .filter(|o| !o.trim().is_empty())
            .map(str::to_string)
            .collect();
        Self::new(name, set)
    }
}

/// A drawn key and its distribution, for a sweep of Latin-hypercube draws: `--dist
/// key=normal:mean:sd`, `key=uniform:lo:hi` or `key=lognormal:median:factor` (the factor is
/// the geometric standard deviation, e^σ).
#[derive(Clone, Debug, PartialEq)]
pub struct Dist {
    pub key: String,
    pub law: Law,
}

/// The distributions a key can be drawn from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    Normal { mean: f64, sd: f64 },
    Uniform { lo: f64, hi: f64 },
    LogNormal { median: f64, factor: f64 },
}

impl Dist {
    pub fn parse(spec: &str) -> Result<Self, SpecError> {
        const FORM: &str =
            "write key=normal:mean:sd, key=uniform:lo:hi or key=lognormal:median:factor";
        let bad = |m: String| SpecError::new("--dist", spec, m);
        let (key, law) = spec.split_once('=').ok_or_else(|| bad(FORM.into()))?;
        let key = key.trim();
        if key.is_empty() || !key.contains('.') || key.split('.').any(str::is_empty) {
            return Err(bad(format!(
                "`{key}` is not a dotted scene key such as rig.air_gap ({FORM})"
            )));
        }
        let parts: Vec<&str> = law.split(':').map(str::trim).collect();
        if parts.len() != 3 {
            return Err(bad(FORM.into()));
        }
        let number = |name: &str, s: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(format!("{key}: {name} `{s}` is not a finite number")))
        };
        let (a, b) = (
            number("the first parameter", parts[1])?,
            number("the second parameter", parts[2])?,
        );
        let law = match parts[0] {
            "normal" if b > 0.0 => Law::Normal { mean: a, sd: b },
            "normal" => return Err(bad(format!("{key}: the standard deviation {b} is not > 0"))),
            "uniform" if a < b => Law::Uniform { lo: a, hi: b },
            "uniform" => return Err(bad(format!("{key}: lo {a} is not below hi {b}"))),
            "lognormal" if a > 0.0 && b > 1.0 => Law::LogNormal {
                median: a,
                factor: b,
            },
            "lognormal" => {
                return Err(bad(format!(
                    "{key}: a lognormal needs median > 0 and factor > 1, got {a} and {b}"
                )))
            }
            other => {
                return Err(bad(format!(
                    "{key}: `{other}` is not a distribution: normal, uniform or lognormal"
                )))
            }
        };
        Ok(Dist {
            key: key.into(),
            law,
        })
    }
}

/// One varied key and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    /// Dotted scene key, e.g. `base.eta_d`.
    pub key: String,
    pub values: Vec<f64>,
}

/// The most values one `--vary` key takes: its values are held in memory (80 MB here).
pub const MAX_VALUES: u64 = 10_000_000;

impl Vary {
    /// Parses `key=start:stop:count[:log]`: `count` values from `start` to `stop`
    /// (both included), evenly spaced, or evenly on a log scale with `:log`.
    pub fn parse(spec: &str) -> Result<Self, SpecError> {
        const FORM: &str = "write key=start:stop:count or key=start:stop:count:log";
        let (key, range) = spec
            .split_once('=')
            .ok_or_else(|| SpecError::vary(spec, FORM))?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(str::is_empty) {
            return Err(SpecError::vary(
                spec,
                format!("`{key}` is not a dotted scene key such as sampling.eta_s ({FORM})"),
            ));
        }
        let parts: Vec<&str> = range.split(':').map(str::trim).collect();
        let log = match parts.get(3) {
            None => false,
            Some(&"log") => true,
            Some(other) => {
                return Err(SpecError::vary(
                    spec,
                    format!("`{other}` is not a spacing: the fourth field is `log` or nothing"),
                ))
            }
        };
        if !(3..=4).contains(&parts.len()) {
            return Err(SpecError::vary(spec, FORM));
        }
        let number = |name: &str, s: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    SpecError::vary(spec, format!("{key}: {name} `{s}` is not a finite number"))
                })
        };
        let start = number("start", parts[0])?;
        let stop = number("stop", parts[1])?;
        let count: u64 = parts[2].parse().map_err(|_| {
            SpecError::vary(
                spec,
                format!("{key}: count `{}` is not a whole number >= 1", parts[2]),
            )
        })?;
        if count < 1 {
            return Err(SpecError::vary(
                spec,
                format!("{key}: count {count} is below 1 (count >= 1)"),
            ));
        }
        if count > MAX_VALUES {
            return Err(SpecError::vary(
                spec,
                format!("{key}: count {count} is above {MAX_VALUES} values a key"),
            ));
        }
        if start > stop {
            return Err(SpecError::vary(
                spec,
                format!("{key}: start {start} is after stop {stop} (start <= stop)"),
            ));
        }
        if count == 1 && start != stop {
            return Err(SpecError::vary(
                spec,
                format!("{key}: one value between {start} and {stop} is ambiguous (count 1 needs start = stop)"),
            ));
        }
        if log && start * stop <= 0.0 {
            return Err(SpecError::vary(
                spec,
                format!("{key}: a log range needs start and stop of one sign, neither 0, got {start}:{stop}"),
            ));
        }
        let values = (0..count)
            .map(|i| {
                if i == 0 {
                    start
                } else if i == count - 1 {
                    stop
                } else {
                    let f = i as f64 / (count - 1) as f64;
                    if log {
                        start * (stop / start).powf(f)
                    } else {
                        start + f * (stop - start)
                    }
                }
            })
            .collect();
        Ok(Vary {
            key: key.to_string(),
            values,
        })
    }
}

/// `--shard i/N`: the i-th of N contiguous slices of the grid, 0 ≤ i < N.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    pub fn parse(spec: &str) -> Result<Self, SpecError> {
        let bad = |m: String| SpecError::new("--shard", spec, m);
        let (i, n) = spec
            .split_once('/')
            .ok_or_else(|| bad("write i/N, e.g. 0/4 for the first of four".into()))?;
        let (i, n): (u64, u64) = match (i.trim().parse(), n.trim().parse()) {
            (Ok(i), Ok(n)) => (i, n),
            _ => return Err(bad("i and N are whole numbers".into())),
        };
        if n < 1 || i >= n {
            return Err(bad(format!("needs 0 <= i < N and N >= 1, got {i}/{n}")));
        }
        Ok(Shard { index: i, count: n })
    }

    /// The runs of this shard in a grid of `len` runs.
    pub fn range(&self, len: u64) -> std::ops::Range<u64> {
        let at = |k: u64| ((len as u128 * k as u128) / self.count as u128) as u64;
        at(self.index)..at(self.index + 1)
    }
}

/// A free key, the value the search starts from, and optional bounds it stays within.
#[derive(Clone, Debug, PartialEq)]
pub struct Free {
    /// Dotted scene key, e.g. `plant.coulomb1`.
    pub key: String,
    pub guess: f64,
    /// The smallest value the search may try (default: none).
    pub min: f64,
    /// The largest (default: none).
    pub max: f64,
}

impl Free {
    /// Parses `key=guess` or `key=guess:min:max` (either bound may be left empty).
    pub fn parse(spec: &str) -> Result<Self, SpecError> {
        let err = |m: &str| SpecError::new("--free", spec, m);
        let (key, rest) = spec.split_once('=').ok_or_else(|| {
            err("write key=guess[:min:max], e.g. plant.coulomb1=0.0087 or plant.k1=0.15:0.1:0.2")
        })?;
        let parts: Vec<&str> = rest.split(':').map(str::trim).collect();
        if !(parts.len() == 1 || parts.len() == 3) {
            return Err(err("write key=guess or key=guess:min:max"));
        }
        let number = |s: &str, what: &str, default: f64| -> Result<f64, SpecError> {
            if s.is_empty() && what != "guess" {
                return Ok(default);
            }
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(err(&format!("the {what} must be finite"))),
                Err(_) => Err(err(&format!("the {what} is not a number"))),
            }
        };
        let guess = number(parts[0], "guess", f64::NAN)?;
        let (min, max) = match parts.as_slice() {
            [_, lo, hi] => (
                number(lo, "min", f64::NEG_INFINITY)?,
                number(hi, "max", f64::INFINITY)?,
            ),
            _ => (f64::NEG_INFINITY, f64::INFINITY),
        };
        if !(min <= guess && guess <= max) {
            return Err(err(&format!(
                "the guess {guess} is outside its bounds [{min}, {max}]"
            )));
        }
        Ok(Free {
            key: key.trim().into(),
            guess,
            min,
            max,
        })
    }

    /// `v` held within the bounds.
    pub(crate) fn bounded(&self, v: f64) -> f64 {
        v.clamp(self.min, self.max)
    }

    /// The key's value per unit of the search's variable: the guess's size, so every key
    /// moves on the same relative scale.
    pub(crate) fn scale(&self) -> f64 {
        if self.guess == 0.0 {
            1.0
        } else {
            self.guess.abs()
        }
    }
}

/// A metric of one scene and the value it should take.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// The scene's file stem; optional with one scene.
    pub scene: Option<String>,
    pub metric: &'static str,
    pub value: f64,
}

impl Target {
    /// Parses `[scene:]metric=value`.
    pub fn parse(spec: &str) -> Result<Self, SpecError> {
        let err = |m: String| SpecError::new("--target", spec, m);
        let (name, value) = spec
            .split_once('=')
            .ok_or_else(|| err("write [scene:]metric=value, e.g. coulomb_lines=0.0087".into()))?;
        let (scene, metric) = match name.rsplit_once(':') {
            Some((s, m)) => (Some(s.trim().to_string()), m.trim()),
            None => (None, name.trim()),
        };
        let Some(metric) = metric_named(metric) else {
            return Err(err(format!(
                "no metric {metric}; the metrics are: {}",
                metric_names()
            )));
        };
        let value: f64 = value
            .trim()
            .parse()
            .map_err(|_| err("the value is not a number".into()))?;
        if !value.is_finite() {
            return Err(err("the value must be finite".into()));
        }
        Ok(Target {
            scene,
            metric,
            value,
        })
    }

    /// The error that counts: relative to the target, absolute for a target of 0.
    pub(crate) fn error(&self, got: f64) -> f64 {
        (got - self.value)
            / if self.value == 0.0 {
                1.0
            } else {
                self.value.abs()
            }
    }

    pub(crate) fn label(&self) -> String {
        match &self.scene {
            Some(s) => format!("{s}:{}", self.metric),
            None => self.metric.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_include_both_ends() {
        let v = Vary::parse("base.eta_d=0.05:20:5:log").unwrap();
        assert_eq!(v.values.len(), 5);
        assert_eq!((v.values[0], v.values[4]), (0.05, 20.0));
        // Geometric: each step multiplies by (20/0.05)^(1/4).
        let r = (20.0f64 / 0.05).powf(0.25);
        for w in v.values.windows(2) {
            assert!((w[1] / w[0] - r).abs() < 1e-12);
        }
        let v = Vary::parse("sampling.eta_s=10:1000:100").unwrap();
        assert_eq!(v.values[99], 1000.0);
        assert!((v.values[1] - 20.0).abs() < 1e-12);
        assert_eq!(Vary::parse("a.b=3:3:1").unwrap().values, vec![3.0]);
    }

    #[test]
    fn a_negative_log_range_is_log_spaced_in_magnitude() {
        let v = Vary::parse("initial.x2=-1000:-1:4:log").unwrap();
        assert_eq!(v.values[0], -1000.0);
        assert_eq!(v.values[3], -1.0);
        assert!((v.values[1] + 100.0).abs() < 1e-12 && (v.values[2] + 10.0).abs() < 1e-12);
    }

    #[test]
    fn bad_ranges_name_the_key_and_the_rule() {
        for (spec, rule) in [
            (
                "base.eta_d=2:1:5",
                "start 2 is after stop 1 (start <= stop)",
            ),
            ("base.eta_d=1:2:0", "count 0 is below 1"),
            (
                "base.eta_d=0:2:5:log",
                "a log range needs start and stop of one sign",
            ),
            (
                "base.eta_d=-1:2:5:log",
                "a log range needs start and stop of one sign",
            ),
            ("base.eta_d=1:2:x", "count `x` is not a whole number >= 1"),
            ("base.eta_d=1:2:3:lin", "`lin` is not a spacing"),
            ("eta_d", "write key=start:stop:count"),
            ("base.eta_d=a:2:3", "start `a` is not a finite number"),
        ] {
            let e = Vary::parse(spec).unwrap_err().to_string();
            assert!(e.contains(rule), "{spec}: {e}");
            if !rule.starts_with("write") {
                assert!(e.contains("base.eta_d"), "{spec}: {e}");
            }
        }
    }

    #[test]
    fn shards_tile_the_grid() {
        for len in [0u64, 1, 2, 7, 100, 1001] {
            for n in 1..=5 {
                let mut next = 0;
                for i in 0..n {
                    let r = Shard { index: i, count: n }.range(len);
                    assert_eq!(r.start, next);
                    next = r.end;
                }
                assert_eq!(next, len);
            }
        }
        assert!(Shard::parse("3/3").is_err() && Shard::parse("1/0").is_err());
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
    }
}
