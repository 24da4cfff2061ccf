//! Analyses over calibrated logs (steady-state windows, validation, payload, scale
//! test) and over the models (sweep, model comparison, pile).

pub mod carry;
pub mod chassis;
pub mod compare;
pub mod compare_summary;
pub mod cycle_truth;
pub mod defaults;
pub mod lift_truth;
pub mod lifts;
pub mod loading;
pub mod payload;
pub mod payload_summary;
pub mod pile;
pub mod rainflow;
pub mod scale;
pub mod steady;
pub mod sweep;
pub mod validate;
pub mod validate_input;
pub mod validate_summary;
pub mod weighing;
