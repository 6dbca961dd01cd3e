//! Parameters and state of the 4S plant (Sec. 2.2.3, Sec. 4.2.2), SI units.
//!
//! One model serves the translational theory of chapter 2 (m1, k, F) and the reduced
//! rotational rig of chapter 4 (J1, J2, kθ1, kθ2, M_d): read kg as kg·m², m as rad, N as N·m.

use crate::ModelError;

/// Which springs act on the payload, S = [s1, s2] (Eq. 2.6, Table 2.1).
/// S = [0, 0] is not allowed and therefore not representable.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum SwitchState {
    /// S = [1, 0]: spring 1 active, the connection point x2 is held (Eq. 2.7).
    K1,
    /// S = [0, 1]: spring 2 active, the deformation u1 is held (Eq. 2.8).
    K2,
    /// S = [1, 1]: both springs in series, massless connection point (Eq. 2.9).
    Both,
}

impl SwitchState {
    /// The switch bits [s1, s2] of Eq. 2.6.
    pub fn bits(self) -> [u8; 2] {
        match self {
            SwitchState::K1 => [1, 0],
            SwitchState::K2 => [0, 1],
            SwitchState::Both => [1, 1],
        }
    }
    pub(crate) fn index(self) -> usize {
        match self {
            SwitchState::K1 => 0,
            SwitchState::K2 => 1,
            SwitchState::Both => 2,
        }
    }
}

/// Lumped parameters of the plant.
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    /// Payload mass m1 [kg] (primary plate J1 [kg·m²]).
    pub m1: f64,
    /// Connection-point mass m2 [kg] (armature shaft J2 [kg·m²]); it moves with the
    /// payload while S = [0, 1] (Eq. 4.11) and is clamped to the base while S = [1, 0].
    pub m2: f64,
    /// Stiffness of spring 1, k1 [N/m] (kθ1 [N·m/rad]).
    pub k1: f64,
    /// Stiffness of spring 2, k2 [N/m] (kθ2 [N·m/rad]).
    pub k2: f64,
    /// Viscous damping of subsystem 1, d1 [N·s/m] (Eq. 4.4).
    pub d1: f64,
    /// Viscous damping of subsystem 2, d2 [N·s/m] (Eq. 4.5).
    pub d2: f64,
    /// Coulomb friction of subsystem 1, M_fc1 [N] (Table 4.2).
    pub coulomb1: f64,
    /// Coulomb friction of subsystem 2, M_fc2 [N] (Table 4.2).
    pub coulomb2: f64,
}

/// The friction of the rotary rig's two subsystems in the terms of Table 4.2: Coulomb torques
/// M_fc [N·m] and damping ratios D1 = d1 / (2 √(kθ1 J1)), D2 = d2 / (2 √(kθ2 (J1 + J2))) [-].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SubsystemFriction {
    pub coulomb: [f64; 2],
    pub damping_ratio: [f64; 2],
}

impl SubsystemFriction {
    /// No friction.
    pub const NONE: Self = SubsystemFriction {
        coulomb: [0.0; 2],
        damping_ratio: [0.0; 2],
    };

    /// Table 4.2 as printed: what the thesis's identification (Sec. 4.4.1) returned from the
    /// real rig, and the friction of the thesis's simulations.
    pub const TABLE_4_2: Self = SubsystemFriction {
        coulomb: [0.0087, 0.0092],
        damping_ratio: [0.023, 0.02],
    };

    /// The rig's bearings: the friction at which both of Sec. 4.4.1's identifications, run on a
    /// plant, return Table 4.2. At Ω = 0.11 rad/s the regression lines (Eq. 4.31) put the mean
    /// viscous torque into the intercepts and overstate M_fc (on the rig by 7.8 / 7.0 %), and a
    /// lower M_fc needs a larger D to decay as the thesis's fitted model does. Solved on the
    /// exact engine by `scenes/solves/sec-4.4.1-inverted-subsystem-{1,2}.toml` (lines: Table
    /// 4.2's M_fc; amplitude after one free period: the thesis's model's). M_fc1 is Table 4.1's
    /// bearing friction M_b = 0.008 N·m within 1.2 %.
    pub const SEC_4_4_1_INVERTED: Self = SubsystemFriction {
        coulomb: [0.00809, 0.00862],
        damping_ratio: [0.0303, 0.0267],
    };

    /// `plant` with this friction (its d1, d2 from the damping ratios on its own k and m).
    pub fn applied_to(&self, plant: Plant) -> Plant {
        let mut p = plant.with_damping_ratios(self.damping_ratio[0], self.damping_ratio[1]);
        p.coulomb1 = self.coulomb[0];
        p.coulomb2 = self.coulomb[1];
        p
    }
}

/// One active subsystem between switching instants: m ü + d u̇ + k u = F ∓ F_c.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Oscillator {
    /// Moving mass [kg].
    pub mass: f64,
    /// Viscous damping [N·s/m].
    pub damping: f64,
    /// Stiffness [N/m].
    pub stiffness: f64,
    /// Coulomb friction force [N].
    pub coulomb: f64,
}

impl Plant {
    /// The ideal 4S of chapter 2: equal springs, massless connection point, no damping.
    pub fn ideal(m1: f64, k: f64) -> Self {
        Plant {
            m1,
            m2: 0.0,
            k1: k,
            k2: k,
            d1: 0.0,
            d2: 0.0,
            coulomb1: 0.0,
            coulomb2: 0.0,
        }
    }

    /// Sets the viscous damping from the damping ratios of Sec. 4.4.1:
    /// D1 = d1 / (2 √(kθ1 J1)), D2 = d2 / (2 √(kθ2 (J1 + J2))).
    pub fn with_damping_ratios(mut self, d_ratio1: f64, d_ratio2: f64) -> Self {
        self.d1 = 2.0 * d_ratio1 * (self.k1 * self.m1).sqrt();
        self.d2 = 2.0 * d_ratio2 * (self.k2 * (self.m1 + self.m2)).sqrt();
        self
    }

    /// Natural frequency ω0 = √(k1/m1) [rad/s] (Eq. 2.21; ω01 of Eq. 4.11). The
    /// dimensionless frequencies η_d, η_s and η_sw are taken relative to it (Eq. 4.33).
    pub fn omega0(&self) -> f64 {
        (self.k1 / self.m1).sqrt()
    }

    /// ω02 = √(k2 / (m1 + m2)) [rad/s] (Eq. 4.11).
    pub fn omega02(&self) -> f64 {
        (self.k2 / (self.m1 + self.m2)).sqrt()
    }

    /// Stiffness of both springs in series, k1 k2 / (k1 + k2) [N/m] (from Eq. 2.9).
    pub fn series_stiffness(&self) -> f64 {
        self.k1 * self.k2 / (self.k1 + self.k2)
    }

    /// The subsystem active in `state`. With S = [1, 1] the connection point is massless
    /// (Eq. 2.9) and the payload sees the damping and friction of subsystem 1.
    pub fn subsystem(&self, state: SwitchState) -> Oscillator {
        match state {
            SwitchState::K1 => Oscillator {
                mass: self.m1,
                damping: self.d1,
                stiffness: self.k1,
                coulomb: self.coulomb1,
            },
            SwitchState::K2 => Oscillator {
                mass: self.m1 + self.m2,
                damping: self.d2,
                stiffness: self.k2,
                coulomb: self.coulomb2,
            },
            SwitchState::Both => Oscillator {
                mass: self.m1,
                damping: self.d1,
                stiffness: self.series_stiffness(),
                coulomb: self.coulomb1,
            },
        }
    }

    /// Checks every parameter against its physical range.
    pub fn validate(&self) -> Result<(), ModelError> {
        positive("m1", self.m1)?;
        non_negative("m2", self.m2)?;
        positive("k1", self.k1)?;
        positive("k2", self.k2)?;
        non_negative("d1", self.d1)?;
        non_negative("d2", self.d2)?;
        non_negative("coulomb1", self.coulomb1)?;
        non_negative("coulomb2", self.coulomb2)
    }
}

pub(crate) fn positive(field: &'static str, v: f64) -> Result<(), ModelError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ModelError::Range {
            field,
            value: v,
            allowed: "a finite number > 0",
        })
    }
}

pub(crate) fn non_negative(field: &'static str, v: f64) -> Result<(), ModelError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ModelError::Range {
            field,
            value: v,
            allowed: "a finite number >= 0",
        })
    }
}

/// The thesis's state (x1, ẋ1, x2) [m, m/s, m] with the deformations of Eq. 2.13.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct State {
    /// Payload displacement x1 [m].
    pub x1: f64,
    /// Payload velocity ẋ1 [m/s].
    pub v1: f64,
    /// Connection-point displacement x2 [m]; x2(0) is the pre-storage of Chapter 3 and 6.
    pub x2: f64,
}

impl State {
    /// Deformation of spring 1, u1 = x1 − x2 (Eq. 2.13).
    pub fn u1(&self) -> f64 {
        self.x1 - self.x2
    }
    /// Deformation of spring 2, u2 = x2 (Eq. 2.13) on a fixed base; under base motion
    /// u2 = x2 − x0 (Eq. 6.4), see [`crate::engine::Sample::u2`].
    pub fn u2(&self) -> f64 {
        self.x2
    }
}
