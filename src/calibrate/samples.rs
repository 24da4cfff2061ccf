//! A calibrated log as samples in SI (s, m, Pa, rad), with the uncertainties its
//! calibration gives: what every stage after calibration reads a log as (the payload
//! pipeline, the scale test, the chassis loads, the motion of fit-dynamics and of the
//! in-motion weighing).

use std::path::Path;

use crate::calibrate::sensors::AngleSensor;
use crate::calibrate::{ApplyOptions, Calibrated, Calibration, load_calibrated};
use crate::console::Note;
use crate::log::Role;
use crate::machine::Machine;
use crate::units::{Quantity, Unit};

/// The four pressures in their fixed order.
pub const PRESSURES: [&str; 4] = ["p_lift_piston", "p_lift_rod", "p_tilt_piston", "p_tilt_rod"];

/// A calibrated log: time (s), extensions (m), pressures (Pa, [`PRESSURES`] order).
/// NaN = blank. The lift pressures are those of ONE lift cylinder.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Samples {
    pub time: Vec<f64>,
    pub l1ex: Vec<f64>,
    pub l2ex: Vec<f64>,
    pub p: [Vec<f64>; 4],
    /// Boom angle and bellcrank angle relative to the boom (rad), if known.
    pub angles: Option<[Vec<f64>; 2]>,
    /// Standard uncertainty (rad) of each angle from its calibration fit (the fit's
    /// coefficient covariance at the sample's sensor output), if the calibration has one.
    pub angle_u: Option<[Vec<f64>; 2]>,
    /// Standard uncertainty (Pa, k = 1) of each pressure sensor from the calibration's
    /// pressure spec `accuracy`, if it gives one for all four.
    pub pressure_u: Option<[f64; 4]>,
}

/// Reads a log into [`Samples`] (calibrated; angle uncertainties from the calibration's
/// covariance where it fitted the angles). Returns the notes for stderr.
pub fn load_samples(
    path: &Path,
    map: Option<&Path>,
    calibration: Option<&Path>,
    m: &Machine,
    allow_extrapolation: bool,
) -> anyhow::Result<(Samples, Vec<Note>)> {
    let (s, notes, _) = load_samples_timed(path, map, calibration, m, allow_extrapolation)?;
    Ok((s, notes))
}

/// [`load_samples`], with the log's start time stamp (ISO 8601, the logger's clock) if
/// it has one (the fleet batch dates its rows by it).
pub fn load_samples_timed(
    path: &Path,
    map: Option<&Path>,
    calibration: Option<&Path>,
    m: &Machine,
    allow_extrapolation: bool,
) -> anyhow::Result<(Samples, Vec<Note>, Option<String>)> {
    let (s, notes, start, _) = load_samples_framed(path, map, calibration, m, allow_extrapolation)?;
    Ok((s, notes, start))
}

/// [`load_samples_timed`], with the mapped log (its extra roles: gyro channels, the
/// `event` labels) for `payload --dynamics` and `fit-dynamics`.
pub fn load_samples_framed(
    path: &Path,
    map: Option<&Path>,
    calibration: Option<&Path>,
    m: &Machine,
    allow_extrapolation: bool,
) -> anyhow::Result<(Samples, Vec<Note>, Option<String>, crate::log::Frame)> {
    let opts = ApplyOptions {
        allow_extrapolation,
        ..Default::default()
    };
    let (c, notes) = load_calibrated(path, map, calibration, m, &opts)?;
    let (s, start, frame) = from_calibrated(c)?;
    Ok((s, notes, start, frame))
}

/// The samples of a calibrated log (angle uncertainties from the calibration's
/// covariance where it fitted the angles, pressure uncertainties from its pressure
/// specs), with the log's start time stamp and the mapped log.
pub fn from_calibrated(
    c: Calibrated,
) -> anyhow::Result<(Samples, Option<String>, crate::log::Frame)> {
    let p = c.pressures()?;
    let mut angle_u = None;
    let mut pressure_u = None;
    if let Some(cp) = &c.calibration {
        let cal = Calibration::load(cp)?;
        let u: Vec<Option<f64>> = PRESSURES
            .iter()
            .map(|r| {
                cal.pressure
                    .get(*r)
                    .and_then(|p| p.accuracy_u_bar)
                    .map(|b| b * 1e5)
            })
            .collect();
        if u.iter().all(|v| v.is_some()) {
            pressure_u = Some([0, 1, 2, 3].map(|k| u[k].unwrap_or(0.0)));
        }
        let mut u = [vec![0.0; c.len()], vec![0.0; c.len()]];
        let mut any = false;
        for (k, (sensor, role)) in [
            (AngleSensor::BoomAngle, Role::BoomAngle),
            (AngleSensor::BellcrankAngle, Role::BellcrankAngle),
        ]
        .into_iter()
        .enumerate()
        {
            let (Some(fit), Some(col)) = (cal.angle(sensor), c.frame.get(&role)) else {
                continue;
            };
            if !matches!(col.unit.quantity(), Quantity::Voltage | Quantity::Current) {
                continue;
            }
            let unit: Unit = fit.unit()?;
            for (i, v) in col.values.iter().enumerate() {
                u[k][i] = fit.angle_std_deg(v / unit.to_si()).to_radians();
            }
            any = true;
        }
        if any {
            angle_u = Some(u);
        }
    }
    Ok((
        Samples {
            time: c.time.clone(),
            l1ex: c.l1ex.clone(),
            l2ex: c.l2ex.clone(),
            p: p.map(|v| v.to_vec()),
            angles: Some([c.boom_angle.clone(), c.bellcrank_angle.clone()]),
            angle_u,
            pressure_u,
        },
        c.start_time.clone(),
        c.frame,
    ))
}
