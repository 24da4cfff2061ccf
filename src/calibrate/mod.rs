//! Calibrations: least-squares fits that turn raw sensor outputs into physics, and
//! applying them to every log.
//!
//! - [`sensors`]: angle sensors (docs/model.md §10): hand-measured poses -> model angles ->
//!   a polynomial from output (V, mA) to angle (deg), with its statistics.
//! - [`pressure`]: pressure sensors: output range onto pressure range, zero offset.
//! - [`session`]: a whole calibration session (a log) -> a [`Calibration`].
//! - [`file`](mod@file): the calibration file (TOML) and the machine's geometry hash.
//! - [`apply`]: a log through a calibration into angles (rad), extensions (m) and
//!   pressures (Pa): [`load_calibrated`], the one path every command uses.
//! - [`samples`]: a calibrated log as [`Samples`] in SI, with its uncertainties:
//!   what the stages after calibration read.
//! - [`masses`]: mass and CoG corrections (fit-masses, docs/model.md §12).
//! - [`motion`]: the poses over time: rates and accelerations of the extensions
//!   (Savitzky-Golay, or the gyro channels), for fit-dynamics and the in-motion weighing.
//! - [`dynamics`](mod@dynamics): inertia and friction from calibration lifts (fit-dynamics, docs/model.md §18).

pub mod apply;
pub mod dynamics;
pub mod dynamics_file;
pub mod dynamics_report;
pub mod dynamics_solve;
pub mod file;
pub mod frame_table;
pub mod masses;
pub mod motion;
pub mod pressure;
mod raw;
pub mod samples;
pub mod sensors;
pub mod sensors_summary;
pub mod session;

pub use apply::{
    ApplyOptions, Calibrated, RangeFlag, calibrate_frame, calibrate_loaded, find_calibration,
    load_calibrated,
};
pub use file::{AngleCalibration, Calibration, MachineRef, geometry_hash};
pub use pressure::{PressureMap, PressureSpec};
pub use samples::Samples;
pub use sensors::AngleSensor;
