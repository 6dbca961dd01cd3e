//! The keys of a plugin's own scene table (`[law]`, `[engine]`, `[elements.NAME]`): what each holds, and
//! the check that names the key and the range.

use fours_model::ModelError;

/// What a key holds.
#[derive(Copy, Clone, Debug)]
pub enum KeyKind {
    /// A number for which `ok` holds; `allowed` says which, in the words of an error.
    Number {
        ok: fn(f64) -> bool,
        allowed: &'static str,
    },
    /// One of these words.
    Word(&'static [&'static str]),
}

/// One key a plugin takes.
#[derive(Copy, Clone, Debug)]
pub struct Key {
    pub name: &'static str,
    /// Meaning, unit and default, shown by `fours laws` and `fours plugins`.
    pub doc: &'static str,
    pub required: bool,
    pub kind: KeyKind,
}

impl Key {
    /// An optional finite number.
    pub const fn number(name: &'static str, doc: &'static str) -> Self {
        Key {
            name,
            doc,
            required: false,
            kind: KeyKind::Number {
                ok: |_| true,
                allowed: "a finite number",
            },
        }
    }
}

/// A plugin's table as the scene gives it (for a law: every key but `kind`).
#[derive(Clone, Debug, Default)]
pub struct Keys(pub toml::Table);

impl Keys {
    /// A number (TOML float or integer).
    pub fn number(&self, key: &str) -> Option<f64> {
        match self.0.get(key)? {
            toml::Value::Float(v) => Some(*v),
            toml::Value::Integer(v) => Some(*v as f64),
            _ => None,
        }
    }
    pub fn word(&self, key: &str) -> Option<&str> {
        self.0.get(key)?.as_str()
    }
}

/// A key of a plugin's table (without the table's prefix) and what is wrong with it.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyError {
    pub key: String,
    pub message: String,
}

impl From<ModelError> for KeyError {
    fn from(e: ModelError) -> Self {
        match e {
            ModelError::Range {
                field,
                value,
                allowed,
            } => KeyError {
                key: field.to_string(),
                message: format!("{} is out of range: allowed {allowed}", number_text(value)),
            },
            e => KeyError {
                key: "kind".to_string(),
                message: e.to_string(),
            },
        }
    }
}

/// A number as messages and tables print it: whole numbers below 10¹⁵ without a point, the
/// rest in Rust's shortest round-trip form (`1e300`, not 301 digits; `0.1`, `NaN`, `inf`).
pub fn number_text(v: f64) -> String {
    if v.is_finite() && v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v:?}")
    }
}

/// Checks `keys` against what a plugin (`what`, e.g. "law pid") takes: no other key, every
/// required one, each of the right kind and in its range.
pub fn check(what: &str, own: &[Key], keys: &Keys) -> Result<(), KeyError> {
    let fail = |key: &str, message: String| KeyError {
        key: key.to_string(),
        message,
    };
    for name in keys.0.keys() {
        if !own.iter().any(|k| k.name == name) {
            let allowed = match own {
                [] => "none".to_string(),
                _ => own.iter().map(|k| k.name).collect::<Vec<_>>().join(", "),
            };
            return Err(fail(
                name,
                format!("is not a key of {what} (its keys: {allowed})"),
            ));
        }
    }
    for k in own {
        let Some(value) = keys.0.get(k.name) else {
            if k.required {
                return Err(fail(k.name, format!("is required for {what}")));
            }
            continue;
        };
        match k.kind {
            KeyKind::Number { ok, allowed } => match keys.number(k.name) {
                Some(v) if v.is_finite() && ok(v) => {}
                Some(v) => {
                    return Err(fail(
                        k.name,
                        format!("{} is out of range: allowed {allowed}", number_text(v)),
                    ))
                }
                None => return Err(fail(k.name, format!("{value} is not a number"))),
            },
            KeyKind::Word(words) => {
                if !keys.word(k.name).is_some_and(|w| words.contains(&w)) {
                    return Err(fail(
                        k.name,
                        format!("{value} is not one of {}", words.join(", ")),
                    ));
                }
            }
        }
    }
    Ok(())
}
