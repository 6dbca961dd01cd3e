//! The thesis's closed-form results and the metrics computed from runs.

pub mod closed_form;
pub mod identification;
pub mod metrics;
pub mod power;
pub mod shock;
pub mod spectrum;
