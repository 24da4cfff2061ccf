//! Analyses over calibrated logs: steady-state windows, validation against the models.

pub mod compare;
pub mod payload;
pub mod pile;
pub mod scale;
pub mod steady;
pub mod validate;
