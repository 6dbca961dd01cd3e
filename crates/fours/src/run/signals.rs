//! Signals, declared once per plant as a table of (group, name, unit, accessor): the
//! recorders' layout, the values of each recorded row and the viewers' labels all come
//! from it, so a name and its value cannot drift apart.

use fours_record::{Body, Layout, Signal, Spring, View};

/// The CSV's columns, the same for every plant: time, the plate's displacement and
/// velocity, the connection point, both deformations and the two switch bits.
pub const CSV_COLUMNS: [&str; 8] = ["t", "x1", "v1", "x2", "u1", "u2", "s1", "s2"];

/// The units of [`CSV_COLUMNS`]: seconds, the plant's lengths and velocity, the switch bits'
/// "1".
pub fn csv_units(rotational: bool) -> [&'static str; 8] {
    CSV_COLUMNS.map(|c| match c {
        "t" => "s",
        "s1" | "s2" => "1",
        signal => comparable_unit(signal, rotational),
    })
}

/// The unit of a signal a log is compared with (x1, v1, x2, u1, u2).
pub fn comparable_unit(signal: &str, rotational: bool) -> &'static str {
    let unit = if signal == "v1" {
        Unit::Velocity
    } else {
        Unit::Length
    };
    unit.symbol(rotational)
}

/// A signal's unit: lengths, velocities and forces read as angles, angular velocities and
/// torques on a rotational plant.
#[derive(Copy, Clone, Debug, PartialEq)]
pub(crate) enum Unit {
    /// m | rad
    Length,
    /// m/s | rad/s
    Velocity,
    /// N | N·m
    Force,
    /// The same on every plant.
    Fixed(&'static str),
}

impl Unit {
    fn symbol(self, rotational: bool) -> &'static str {
        match (self, rotational) {
            (Unit::Length, false) => "m",
            (Unit::Length, true) => "rad",
            (Unit::Velocity, false) => "m/s",
            (Unit::Velocity, true) => "rad/s",
            (Unit::Force, false) => "N",
            (Unit::Force, true) => "N·m",
            (Unit::Fixed(u), _) => u,
        }
    }
}

/// One recorded signal of a plant whose recorded rows are `R`.
pub(crate) struct SignalDef<R> {
    pub group: &'static str,
    pub name: &'static str,
    pub unit: Unit,
    pub value: fn(&R) -> f64,
}

/// Shorthand for a table entry.
pub(crate) const fn sig<R>(
    group: &'static str,
    name: &'static str,
    unit: Unit,
    value: fn(&R) -> f64,
) -> SignalDef<R> {
    SignalDef {
        group,
        name,
        unit,
        value,
    }
}

/// A plant's signals, bodies, views and springs: what its recordings show.
pub(crate) struct SignalTable<R: 'static> {
    pub signals: &'static [SignalDef<R>],
    pub bodies: Vec<Body>,
    pub views: Vec<View>,
    pub springs: Vec<Spring>,
}

impl<R> SignalTable<R> {
    /// The recorders' layout, the phase plane x1 over v1.
    pub fn layout(self, rotational: bool) -> Layout {
        let index = |name| self.signals.iter().position(|s| s.name == name);
        let phase_plane = index("x1").zip(index("v1"));
        Layout {
            signals: self
                .signals
                .iter()
                .map(|s| Signal {
                    group: s.group,
                    name: s.name,
                    unit: s.unit.symbol(rotational),
                })
                .collect(),
            bodies: self.bodies,
            views: self.views,
            phase_plane,
            springs: self.springs,
        }
    }
}

/// Every signal's value for the recorded row `r`, in the table's order.
#[inline]
pub(crate) fn values<R>(signals: &[SignalDef<R>], r: &R, into: &mut Vec<f64>) {
    into.clear();
    into.extend(signals.iter().map(|s| (s.value)(r)));
}
