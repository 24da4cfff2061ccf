//! Calibration: sensor curves (fit-sensors) and mass/CoG corrections (fit-masses).

pub mod masses;
