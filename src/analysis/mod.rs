//! Analyses over calibrated logs: steady-state windows, validation against the models.

pub mod pile;
pub mod steady;
