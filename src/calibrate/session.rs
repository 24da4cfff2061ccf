//! A calibration session (one log with hand-measured L1ex, L2ex and the angle
//! sensors' outputs) fitted into a [`Calibration`]: poses grouped, angles from the
//! model, a polynomial per angle sensor, pressure maps from the spec.

use std::collections::BTreeMap;

use anyhow::bail;

use super::file::{AngleCalibration, Calibration, MachineRef, PointRecord, SCHEMA, geometry_hash};
use super::pressure::{PressureMap, PressureSpec, ROLES};
use super::sensors::{self, AngleSensor, STUDENTIZED_LIMIT};
use crate::console::Note;
use crate::log::{Column, Frame, Role};
use crate::machine::Machine;
use crate::math::Real;
use crate::units::Quantity;

/// A residual smaller than this (deg) never stands out, whatever its studentized
/// value (a noise-free session has residuals of round-off only).
pub const ROUND_OFF_DEG: Real = 1e-6;

/// How to fit a session.
#[derive(Debug, Clone)]
pub struct SessionOptions {
    /// Polynomial degree; None: chosen by leave-one-out error.
    pub degree: Option<usize>,
    /// Standard error of one hand-measured extension (m).
    pub tape_error_m: Real,
    pub pressure_spec: PressureSpec,
    /// The session's name in the file (file name only).
    pub session_name: String,
    /// The channel map's name in the file.
    pub map_name: String,
}

/// Fits every angle sensor the session maps in V/mV/mA and the pressure maps.
/// Returns the calibration and notes for stderr.
pub fn fit_session(
    frame: &Frame,
    m: &Machine,
    opts: &SessionOptions,
) -> anyhow::Result<(Calibration, Vec<Note>)> {
    let src = &frame.source;
    let mut notes = Vec::new();
    let groups = hand_measured_poses(frame, &mut notes)?;
    let mut fits: BTreeMap<AngleSensor, AngleCalibration> = BTreeMap::new();
    for sensor in AngleSensor::ALL {
        let Some(col) = sensor_column(frame, sensor, &mut notes)? else {
            continue;
        };
        let fit = fit_angle_sensor(m, sensor, &groups, col, opts, src, &mut notes)?;
        fits.insert(sensor, fit);
    }
    if fits.is_empty() {
        bail!(
            "{src}: no angle sensor to fit: the session needs boom_angle or bellcrank_angle as a sensor output (V, mV, mA)"
        );
    }
    let mut pressure = BTreeMap::new();
    for role in ROLES {
        let map = PressureMap::from_spec(&opts.pressure_spec.sensors[role]);
        if let Some(w) = map.zero_warning(role) {
            notes.push(Note::warning(format!("{}: {w}", opts.pressure_spec.source)));
        }
        pressure.insert(role.to_string(), map);
    }
    let cal = Calibration {
        schema: SCHEMA,
        session: opts.session_name.clone(),
        channel_map: opts.map_name.clone(),
        tape_error_mm: opts.tape_error_m * 1e3,
        machine: MachineRef {
            name: m.name.clone(),
            geometry_sha256: geometry_hash(m),
        },
        boom_angle: fits.remove(&AngleSensor::BoomAngle),
        bellcrank_angle: fits.remove(&AngleSensor::BellcrankAngle),
        pressure_spec: opts.pressure_spec.source.clone(),
        pressure,
    };
    Ok((cal, notes))
}

/// The session's poses: samples grouped by their hand-measured extensions (m),
/// which must be lengths; samples without both are skipped with a note.
fn hand_measured_poses(
    frame: &Frame,
    notes: &mut Vec<Note>,
) -> anyhow::Result<Vec<sensors::PoseGroup>> {
    let src = &frame.source;
    let mut ext = Vec::new();
    for role in [Role::L1ex, Role::L2ex] {
        let col = frame.require(&role)?;
        if col.unit.quantity() != Quantity::Length {
            bail!(
                "{src}: {role} (column \"{}\") is in {}: a calibration session needs the hand-measured extensions in m or mm",
                col.column,
                col.unit
            );
        }
        ext.push(&col.values);
    }
    let (groups, skipped) = sensors::group_poses(ext[0], ext[1]);
    if skipped > 0 {
        notes.push(Note::info(format!(
            "{src}: {skipped} samples without both hand-measured extensions skipped"
        )));
    }
    if groups.is_empty() {
        bail!("{src}: no sample has both hand-measured extensions (l1ex, l2ex)");
    }
    Ok(groups)
}

/// The column of `sensor`'s output (V, mV, mA) to fit; `None`, with a note, when
/// the session has none or logs the angle itself.
fn sensor_column<'a>(
    frame: &'a Frame,
    sensor: AngleSensor,
    notes: &mut Vec<Note>,
) -> anyhow::Result<Option<&'a Column>> {
    let src = &frame.source;
    let role = super::apply::role_of(sensor);
    let Some(col) = frame.get(&role) else {
        notes.push(Note::info(format!(
            "{src}: no {role} channel: that sensor is not fitted"
        )));
        return Ok(None);
    };
    match col.unit.quantity() {
        Quantity::Voltage | Quantity::Current => Ok(Some(col)),
        Quantity::Angle => {
            notes.push(Note::info(format!(
                "{src}: {role} is logged as an angle ({}) already: nothing to fit",
                col.unit
            )));
            Ok(None)
        }
        _ => bail!(
            "{src}: {role} is in {}: expected a sensor output (V, mV, mA)",
            col.unit
        ),
    }
}

/// One angle sensor's curve (deg from its output in `col`'s unit) over the
/// session's poses, with every pose's record; a pose that stands out is a warning.
fn fit_angle_sensor(
    m: &Machine,
    sensor: AngleSensor,
    groups: &[sensors::PoseGroup],
    col: &Column,
    opts: &SessionOptions,
    src: &str,
    notes: &mut Vec<Note>,
) -> anyhow::Result<AngleCalibration> {
    let role = super::apply::role_of(sensor);
    let unit = col.unit;
    let outputs: Vec<Real> = col.values.iter().map(|v| v / unit.to_si()).collect();
    let points = sensors::fit_points(m, sensor, groups, &outputs, opts.tape_error_m)
        .map_err(|e| anyhow::anyhow!("{src}: {role}: {e}"))?;
    let chosen = sensors::fit_sensor(sensor, &points, opts.degree, unit.label())
        .map_err(|e| anyhow::anyhow!("{src}: {e}"))?;
    let fit = &chosen.fit;
    let noise = sensors::pooled_std(&points);
    let (lo, hi) = sensors::range(points.iter().map(|p| p.output));
    let records = point_records(&points, fit);
    for r in records.iter().filter(|r| r.stands_out) {
        notes.push(Note::warning(format!(
            "{src}: {role}: the pose at sample {} (L1ex {:.4} m, L2ex {:.4} m) stands out: residual {:.3} deg, studentized {:.2} (|t| > {STUDENTIZED_LIMIT}); re-measure it",
            r.first_sample,
            r.l1ex_m,
            r.l2ex_m,
            r.residual_deg,
            r.studentized.unwrap_or(Real::NAN)
        )));
    }
    let tape_rms = (points
        .iter()
        .map(|p| p.tape_angle_std_deg.powi(2))
        .sum::<Real>()
        / points.len() as Real)
        .sqrt();
    Ok(AngleCalibration {
        angle: sensor.describes().to_string(),
        input_unit: unit.label().to_string(),
        degree: fit.degree,
        degree_chosen_by: chosen.choice,
        centre: fit.centre,
        scale: fit.scale,
        coefficients_deg: fit.coefficients.clone(),
        covariance_deg2: fit.covariance.clone(),
        valid_min: lo,
        valid_max: hi,
        tolerance: 3.0 * noise,
        poses: points.len(),
        samples: points.iter().map(|p| p.samples).sum(),
        r_squared: fit.r_squared,
        residual_std_deg: fit.sigma,
        rms_residual_deg: fit.rms,
        max_residual_deg: fit.max_abs,
        loo_rms_deg: chosen.loo_rms_by_degree.clone(),
        tape_angle_rms_deg: tape_rms,
        output_noise: noise,
        points: records,
    })
}

/// Each pose's record: its extensions, output, model and fitted angles (deg),
/// residual, leverage and studentized residual, and whether it stands out.
fn point_records(points: &[sensors::FitPoint], fit: &sensors::PolyFit) -> Vec<PointRecord> {
    points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let t = fit.studentized[i];
            PointRecord {
                l1ex_m: p.l1ex_m,
                l2ex_m: p.l2ex_m,
                first_sample: p.first_row + 1,
                samples: p.samples,
                output: p.output,
                output_std: p.output_std,
                angle_deg: p.angle_deg,
                fitted_deg: fit.eval(p.output),
                residual_deg: fit.residuals[i],
                leverage: fit.leverage[i],
                studentized: t,
                stands_out: t.is_some_and(|t| t.abs() > STUDENTIZED_LIMIT)
                    && fit.residuals[i].abs() > ROUND_OFF_DEG,
                tape_angle_std_deg: p.tape_angle_std_deg,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::apply::{ApplyOptions, calibrate_frame};
    use crate::log::Column;
    use crate::math::deg;
    use crate::model::kinematics;
    use crate::units::Unit;
    use approx::assert_relative_eq;

    /// A noise-free session: a grid of poses, 3 samples each, voltages from linear
    /// sensor curves V = 2.5 + 0.02 a (a in deg) for the boom and 2.4 - 0.021 a for
    /// the bellcrank, so the exact inverse is a line.
    pub(crate) fn session(m: &Machine) -> Frame {
        let mut cols: BTreeMap<Role, Vec<Real>> = BTreeMap::new();
        let mut time = Vec::new();
        for &l1 in &[0.05, 0.25, 0.45, 0.65] {
            for &l2 in &[0.15, 0.3, 0.45] {
                let p = kinematics::forward(m, l1, l2).unwrap();
                for _ in 0..3 {
                    time.push(time.len() as Real * 0.05);
                    cols.entry(Role::L1ex).or_default().push(l1);
                    cols.entry(Role::L2ex).or_default().push(l2);
                    cols.entry(Role::BoomAngle)
                        .or_default()
                        .push(2.5 + 0.02 * deg(p.theta_boom));
                    cols.entry(Role::BellcrankAngle)
                        .or_default()
                        .push(2.4 - 0.021 * deg(p.bellcrank_rel()));
                }
            }
        }
        let unit = |r: &Role| {
            if matches!(r, Role::L1ex | Role::L2ex) {
                Unit::M
            } else {
                Unit::V
            }
        };
        Frame {
            source: "session-synthetic.csv".into(),
            time,
            start_time: None,
            columns: cols
                .into_iter()
                .map(|(r, values)| {
                    let c = Column {
                        values,
                        unit: unit(&r),
                        column: r.as_str().to_string(),
                    };
                    (r, c)
                })
                .collect(),
            labels: Default::default(),
            map_used: "header names".into(),
            synthetic: crate::log::synthetic::Synthetic::FileName,
        }
    }

    fn opts() -> SessionOptions {
        SessionOptions {
            degree: None,
            tape_error_m: 0.002,
            pressure_spec: PressureSpec::bundled(),
            session_name: "session-synthetic.csv".into(),
            map_name: "header names".into(),
        }
    }

    #[test]
    fn a_linear_sensor_is_recovered_and_the_file_round_trips() {
        let m = Machine::reference();
        let (cal, _) = fit_session(&session(&m), &m, &opts()).unwrap();
        let b = cal.boom_angle.as_ref().unwrap();
        // The exact inverse of V = 2.5 + 0.02 a is a = (V - 2.5) / 0.02: a line, so
        // leave-one-out keeps degree 1 and the angle at 3.0 V is 25 deg.
        assert_eq!(b.degree, 1);
        assert_relative_eq!(b.angle_deg(3.0), 25.0, epsilon = 1e-9);
        assert!(b.max_residual_deg < 1e-9 && b.points.iter().all(|p| !p.stands_out));
        let text = cal.to_toml();
        let again = Calibration::from_toml(&text, "cal.toml").unwrap();
        assert_eq!(again, cal);
        assert_eq!(again.to_toml(), text);
    }

    #[test]
    fn applying_the_fit_to_its_own_session_gives_back_the_poses() {
        let m = Machine::reference();
        let mut frame = session(&m);
        let (cal, _) = fit_session(&frame, &m, &opts()).unwrap();
        // Drop the extensions so they come from inverse kinematics; push one boom
        // output below the calibrated range.
        frame.columns.remove(&Role::L1ex);
        frame.columns.remove(&Role::L2ex);
        let lo = cal.boom_angle.as_ref().unwrap().valid_min;
        frame.columns.get_mut(&Role::BoomAngle).unwrap().values[4] = lo - 0.5;
        let path = std::path::Path::new("cal.toml");
        let (c, notes) = calibrate_frame(
            frame.clone(),
            Some((&cal, path)),
            &m,
            &ApplyOptions::default(),
        )
        .unwrap();
        assert!(c.l1ex[4].is_nan() && c.boom_angle[4].is_nan());
        assert_eq!(c.flags.len(), 1);
        assert_eq!((c.flags[0].count, c.flags[0].first_sample), (1, 4));
        assert!(
            notes.iter().any(|n| n.text.contains("sample 5")),
            "{notes:?}"
        );
        // Sample 0 is the pose (0.05, 0.15) (the first of the grid).
        assert_relative_eq!(c.l1ex[0], 0.05, epsilon = 1e-9);
        assert_relative_eq!(c.l2ex[0], 0.15, epsilon = 1e-9);
        let allow = ApplyOptions {
            allow_extrapolation: true,
            ..Default::default()
        };
        let (c, _) = calibrate_frame(frame, Some((&cal, path)), &m, &allow).unwrap();
        // Extrapolated along the line: 0.5 V below the range is 25 deg below its end.
        let (lo_angle, _) = sensors::range(
            cal.boom_angle
                .as_ref()
                .unwrap()
                .points
                .iter()
                .map(|p| p.angle_deg),
        );
        assert_relative_eq!(deg(c.boom_angle[4]), lo_angle - 25.0, epsilon = 1e-7);
    }

    #[test]
    fn degenerate_sessions_say_why() {
        let m = Machine::reference();
        let mut f = session(&m);
        for r in [Role::L1ex, Role::L2ex] {
            let c = f.columns.get_mut(&r).unwrap();
            let v0 = c.values[0];
            c.values.iter_mut().for_each(|v| *v = v0);
        }
        let e = format!("{:#}", fit_session(&f, &m, &opts()).unwrap_err());
        assert!(e.contains("every sample is one pose"), "{e}");

        let mut f = session(&m);
        f.columns
            .get_mut(&Role::L1ex)
            .unwrap()
            .values
            .iter_mut()
            .for_each(|v| *v = 0.3);
        let e = format!("{:#}", fit_session(&f, &m, &opts()).unwrap_err());
        assert!(
            e.contains("boom_angle") && e.contains("depends on L1ex only"),
            "{e}"
        );

        let mut f = session(&m);
        f.columns
            .get_mut(&Role::BoomAngle)
            .unwrap()
            .values
            .iter_mut()
            .for_each(|v| *v = 2.5);
        let e = format!("{:#}", fit_session(&f, &m, &opts()).unwrap_err());
        assert!(e.contains("boom_angle") && e.contains("stays at"), "{e}");

        let f = session(&m);
        let o = SessionOptions {
            degree: Some(3),
            ..opts()
        };
        let mut few = f.clone();
        for c in few.columns.values_mut() {
            c.values.truncate(12);
        }
        few.time.truncate(12);
        let e = format!("{:#}", fit_session(&few, &m, &o).unwrap_err());
        assert!(
            e.contains("degree 3 needs at least 5 poses") && e.contains("has 4"),
            "{e}"
        );
    }
}
