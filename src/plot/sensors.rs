//! The figure of `fit-sensors`, built from the fitted [`Calibration`]: per angle
//! sensor a fit panel (the poses with their tape-error bars, the fitted curve over the
//! valid range, dashed outside it) over a residual panel (per pose, in session
//! order, the poses that stand out marked), and the data behind it as CSV
//! (`points.csv`, `curve.csv`). Outputs in the sensor's unit, angles in deg.

use std::fmt::Write as _;

use crate::calibrate::file::{AngleCalibration, Calibration};
use crate::calibrate::sensors::{AngleSensor, STUDENTIZED_LIMIT};
use crate::plot::{Legend, LineChart, Panel, Series, SeriesStyle, color};

/// Points of the fitted curve over the valid range (the figure's line, `curve.csv`).
const CURVE_POINTS: usize = 200;

/// The report page: a fit panel and a residual panel per fitted angle sensor.
pub fn chart(cal: &Calibration) -> LineChart {
    let synthetic = crate::log::synthetic::of_name(&cal.session).is_synthetic();
    let mut panels = Vec::new();
    for sensor in AngleSensor::ALL {
        let Some(a) = cal.angle(sensor) else { continue };
        panels.push(fit_panel(sensor, a));
        panels.push(residual_panel(sensor, a, cal.tape_error_mm));
    }
    let title = format!(
        "Angle-sensor calibration: {}{}",
        cal.session,
        if synthetic { " (SYNTHETIC data)" } else { "" }
    );
    let height = 60 + 330 * panels.len() as u32;
    LineChart::stacked(title, panels).with_size((1100, height))
}

/// The fitted curve at `CURVE_POINTS + 1` outputs over the valid range.
fn curve(a: &AngleCalibration) -> Vec<(f64, f64)> {
    let span = a.valid_max - a.valid_min;
    (0..=CURVE_POINTS)
        .map(|i| {
            let x = a.valid_min + span * i as f64 / CURVE_POINTS as f64;
            (x, a.angle_deg(x))
        })
        .collect()
}

/// The range shown: the valid range and 6 % of it on either side.
fn x_range(a: &AngleCalibration) -> (f64, f64) {
    let span = a.valid_max - a.valid_min;
    (a.valid_min - 0.06 * span, a.valid_max + 0.06 * span)
}

fn fit_panel(sensor: AngleSensor, a: &AngleCalibration) -> Panel {
    let u = &a.input_unit;
    let (xlo, xhi) = x_range(a);
    let beside = |from: f64, to: f64| -> Vec<(f64, f64)> {
        (0..=10)
            .map(|i| {
                let x = from + (to - from) * i as f64 / 10.0;
                (x, a.angle_deg(x))
            })
            .collect()
    };
    let poses: Vec<(f64, f64)> = a.points.iter().map(|p| (p.output, p.angle_deg)).collect();
    let tape: Vec<f64> = a.points.iter().map(|p| p.tape_angle_std_deg).collect();
    let mut fit_panel = Panel::new(
        format!("{} sensor output [{u}]", sensor.name()),
        format!("{} [deg]", short(sensor)),
        vec![
            Series::points("poses (model angle, +-1 sigma tape error)", poses)
                .with_error_bars(tape),
            Series::line(format!("fit, degree {}", a.degree), curve(a)).with_color(color(1)),
            Series::line("outside the valid range", beside(xlo, a.valid_min))
                .with_style(SeriesStyle::Dashed)
                .with_color(color(7)),
            Series::line("", beside(a.valid_max, xhi))
                .with_style(SeriesStyle::Dashed)
                .with_color(color(7)),
        ],
    );
    fit_panel.x_range = Some((xlo, xhi));
    fit_panel.title = Some(format!(
        "{}: degree {} fit, R^2 {:.6}, RMS {:.3} deg, valid {} .. {} {u}",
        sensor.name(),
        a.degree,
        a.r_squared,
        a.rms_residual_deg,
        sig7(a.valid_min),
        sig7(a.valid_max)
    ));
    fit_panel.weight = 2;
    // Keep the legend off the data: rising curves leave the upper left free,
    // falling ones the lower left.
    fit_panel.legend = if a.angle_deg(a.valid_max) >= a.angle_deg(a.valid_min) {
        Legend::UpperLeft
    } else {
        Legend::LowerLeft
    };
    fit_panel
}

fn residual_panel(sensor: AngleSensor, a: &AngleCalibration, tape_error_mm: f64) -> Panel {
    let tape: Vec<f64> = a.points.iter().map(|p| p.tape_angle_std_deg).collect();
    let resid: Vec<(f64, f64)> = a
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| ((i + 1) as f64, p.residual_deg))
        .collect();
    let flagged: Vec<(f64, f64)> = a
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.stands_out)
        .map(|(i, p)| ((i + 1) as f64, p.residual_deg))
        .collect();
    let npts = a.points.len() as f64;
    let mut series = vec![
        Series::line("", vec![(0.5, 0.0), (npts + 0.5, 0.0)])
            .with_style(SeriesStyle::Dashed)
            .with_color(color(7)),
        Series::points("", resid)
            .with_error_bars(tape)
            .with_color(color(0)),
    ];
    let reach = a
        .points
        .iter()
        .map(|p| p.residual_deg.abs() + p.tape_angle_std_deg)
        .fold(0.0, f64::max)
        .max(1e-9);
    // A round half-range keeps the tick at zero free of round-off (-1.1e-16).
    let reach = nice_ceil(1.2 * reach) / 1.2;
    if !flagged.is_empty() {
        series.push(
            Series::points(format!("stands out (|t| > {STUDENTIZED_LIMIT})"), flagged)
                .with_color(color(3)),
        );
    }
    let mut res_panel = Panel::new("pose (in session order)", "residual [deg]", series);
    res_panel.title = Some(format!(
        "{}: residual per pose (model angle - fit), bars +-1 sigma of the {} mm tape error",
        sensor.name(),
        tape_error_mm
    ));
    res_panel.x_range = Some((0.5, npts + 0.5));
    let stands_out = a.points.iter().any(|p| p.stands_out);
    res_panel.y_range = Some(if stands_out {
        (-1.2 * reach, 1.6 * reach)
    } else {
        (-1.2 * reach, 1.2 * reach)
    });
    res_panel.legend = if stands_out {
        Legend::UpperRight
    } else {
        Legend::None
    };
    res_panel
}

/// The poses of every fitted sensor as CSV (the figure's points and residuals).
pub fn points_csv(cal: &Calibration) -> String {
    let mut s = String::from(
        "sensor,pose,l1ex [m],l2ex [m],samples,output,output_std,unit,angle [deg],fitted [deg],residual [deg],studentized,tape_angle_std [deg],stands_out\n",
    );
    for sensor in AngleSensor::ALL {
        let Some(a) = cal.angle(sensor) else { continue };
        let u = &a.input_unit;
        for (i, p) in a.points.iter().enumerate() {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{u},{},{},{},{},{},{}",
                sensor.name(),
                i + 1,
                p.l1ex_m,
                p.l2ex_m,
                p.samples,
                p.output,
                p.output_std,
                p.angle_deg,
                p.fitted_deg,
                p.residual_deg,
                p.studentized.map(|t| t.to_string()).unwrap_or_default(),
                p.tape_angle_std_deg,
                p.stands_out
            );
        }
    }
    s
}

/// The fitted curves with their standard deviation as CSV (the figure's lines).
pub fn curve_csv(cal: &Calibration) -> String {
    let mut s = String::from("sensor,output,unit,angle [deg],std [deg]\n");
    for sensor in AngleSensor::ALL {
        let Some(a) = cal.angle(sensor) else { continue };
        for (x, y) in curve(a) {
            let _ = writeln!(
                s,
                "{},{x},{},{y},{}",
                sensor.name(),
                a.input_unit,
                a.angle_std_deg(x)
            );
        }
    }
    s
}

fn short(sensor: AngleSensor) -> &'static str {
    match sensor {
        AngleSensor::BoomAngle => "boom angle theta_boom",
        AngleSensor::BellcrankAngle => "bellcrank angle to the boom",
    }
}

pub use crate::format::sig7;

/// The smallest of 1, 2, 4, 5, 8 times a power of ten that is >= v (v > 0).
fn nice_ceil(v: f64) -> f64 {
    let p = 10f64.powf(v.log10().floor());
    [1.0, 2.0, 4.0, 5.0, 8.0, 10.0]
        .iter()
        .map(|k| k * p)
        .find(|x| *x >= v * (1.0 - 1e-12))
        .unwrap_or(10.0 * p)
}

/// Writes the report page (fit curves with the poses, residuals per pose,
/// `plot::sensors`) and its data; returns the files, PNG first.
pub fn write_page(
    cal: &Calibration,
    dir: &std::path::Path,
) -> anyhow::Result<Vec<std::path::PathBuf>> {
    let mut files = crate::plot::render(&chart(cal), &dir.join("fit-sensors"))?;
    let p = dir.join("points.csv");
    crate::output::write_atomic(&p, points_csv(cal).as_bytes())?;
    files.push(p);
    let c = dir.join("curve.csv");
    crate::output::write_atomic(&c, curve_csv(cal).as_bytes())?;
    files.push(c);
    Ok(files)
}
