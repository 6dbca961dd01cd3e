//! The multibody rig of a scene: its lumped parameters from the plant keys, its elements from
//! `[rig]`; the law, sampler and disturbance are the lumped model's.

use super::Lumped;
use crate::input::{RigClutch, RigMotor, Scene, StepsPerSample};
use fours_model::thesis::table_4_1;
use fours_rig::{
    ClutchModel, DcMotorConfig, EmClutchConfig, EncoderConfig, HousingContact, MotorModel,
    RigConfig, RingGeometry,
};

/// The rig the scene describes.
pub(super) fn config(scene: &Scene, model: &Lumped) -> RigConfig {
    let r = scene.rig.clone().unwrap_or_default();
    let p = &model.plant;
    let mut c = RigConfig::thesis_rig();
    c.j1 = p.m1;
    c.j2 = p.m2;
    c.springs[0].k = p.k1;
    c.springs[1].k = p.k2;
    c.bearings[0].viscous = p.d1;
    c.bearings[1].viscous = p.d2;
    c.bearings[0].coulomb = p.coulomb1;
    c.bearings[1].coulomb = p.coulomb2;
    if let (Some(angle), Some(extra_k)) = (r.housing_angle, r.housing_stiffness) {
        for sp in &mut c.springs {
            sp.housing = Some(HousingContact { angle, extra_k });
        }
    }
    c.clutch = match r.clutch {
        RigClutch::Ideal => ClutchModel::Ideal {
            capacity: r.clamping_torque,
        },
        RigClutch::Electromagnetic => {
            let mut e = EmClutchConfig::design(r.air_gap, table_4_1::DESIGN_FORCE);
            e.clamp_torque = r.clamping_torque;
            e.residual_gap = r.residual_gap.unwrap_or(e.residual_gap);
            e.transit_splits = r.transit_splits.map_or(e.transit_splits, |n| n as usize);
            ClutchModel::Electromagnetic(e)
        }
    };
    c.ring = r.ring_body.then_some(RingGeometry {
        inner_radius: r.ring_inner_radius,
        outer_radius: r.ring_outer_radius,
    });
    c.motor = match r.motor {
        RigMotor::Ideal => MotorModel::Ideal,
        RigMotor::CurrentLoop => MotorModel::CurrentLoop(DcMotorConfig {
            kt: motor_constant(scene),
            ke: motor_constant(scene),
            ..DcMotorConfig::dcx32l()
        }),
    };
    c.encoders = r.encoders.then(EncoderConfig::default);
    c.ts = model.sampler.ts;
    c.solver_iterations = r.solver_iterations as usize;
    c.duration = model.sampler.instant(model.samples);
    c.disturbance = model.disturbance.clone();
    c.base = model.base.clone();
    c.initial = model.initial;
    c.steps_per_sample = match r.steps_per_sample {
        StepsPerSample::Fixed(n) => n,
        StepsPerSample::Auto => c.auto_steps_per_sample(),
    };
    c
}

/// The motor's K_t = K_e [N·m/A] (Eq. 4.24): `rig.motor_constant`, or the DCX32L's.
pub(super) fn motor_constant(scene: &Scene) -> f64 {
    scene
        .rig
        .as_ref()
        .and_then(|r| r.motor_constant)
        .unwrap_or(DcMotorConfig::dcx32l().kt)
}
