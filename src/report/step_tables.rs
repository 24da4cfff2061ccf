//! Tables a step's page leads with, made from the step's typed result (before the
//! tables of its JSON, [`super::json_tables`]): fit-sensors' curves as polynomials in
//! the raw sensor output, ready for a DAQ's scaling; fit-masses' masses and CoG in
//! metres (the index's headline table); scale-test's rows, each estimator's payload
//! and error beside the scale's (the content of `scale-test.md`).

use crate::analysis::scale::ScaleResult;
use crate::calibrate::Calibration;
use crate::format::{self, Unit};
use crate::table::{Cell, Table};

use super::Report;
use super::run::StepOutcome;
use super::steps::StepResult;

/// Significant digits of a DAQ coefficient: rounding each to 10 digits moves the
/// angle by under 1e-7 deg over the valid range, far below any fit's residual.
const DAQ_DIGITS: u8 = 10;

/// Each angle curve as `angle [deg] = d0 + d1 x + d2 x^2 + ...`, x the raw output.
fn sensor_polynomials(c: &Calibration) -> Option<Table> {
    let fits: Vec<_> = [&c.boom_angle, &c.bellcrank_angle]
        .into_iter()
        .flatten()
        .collect();
    let n = fits.iter().map(|f| f.coefficients_deg.len()).max()?;
    let mut t = Table::new("Sensor curves in the raw output (for a DAQ's scaling)")
        .col("angle", "")
        .col("output x", "")
        .col("valid x from", "")
        .col("to", "");
    let unit = match fits
        .iter()
        .map(|f| f.input_unit.as_str())
        .collect::<Vec<_>>()[..]
    {
        [u] => u.to_string(),
        [u, v] if u == v => u.to_string(),
        _ => "unit".to_string(),
    };
    for j in 0..n {
        let per = match j {
            0 => "deg".to_string(),
            1 => format!("deg / {unit}"),
            _ => format!("deg / {unit}^{j}"),
        };
        t = t.col(format!("d{j}"), per);
    }
    for f in fits {
        let d = f.raw_coefficients_deg();
        let mut cells = vec![
            Cell::text(f.angle.clone()),
            Cell::text(format!("[{}]", f.input_unit)),
            Cell::num(f.valid_min, Unit::One, format::Digits::Sig(6)),
            Cell::num(f.valid_max, Unit::One, format::Digits::Sig(6)),
        ];
        cells.extend(
            d.iter()
                .map(|v| Cell::num(*v, Unit::One, format::Digits::Sig(DAQ_DIGITS))),
        );
        cells.resize(4 + n, Cell::Blank);
        t.push(cells);
    }
    Some(t.with_note(
        "angle [deg] = d0 + d1 x + d2 x^2 + d3 x^3, x the sensor's output in its unit (V or mA), the same curve as calibration.toml's normalised form (u = (x - centre) / scale), expanded; 10 significant digits.",
    ))
}

/// The scale test as read: per row, the scale payload and each estimator's payload
/// and error in % of the reading, each with its standard uncertainty (k = 1) where
/// known; payloads in kg.
fn scale_rows(s: &ScaleResult) -> Option<Table> {
    use format::Digits;
    if s.rows.is_empty() {
        return None;
    }
    let mut t = Table::new("Scale test: each estimator against the truck scale")
        .col("test", "")
        .col("scale payload", "kg");
    for e in &s.estimators {
        t = t
            .col(format!("{e} payload"), "kg")
            .col(format!("{e} error"), "% of reading");
    }
    for r in &s.rows {
        let mut cells = vec![
            Cell::text(r.test.clone()),
            match r.scale_payload_u_kg {
                Some(u) if u > 0.0 => Cell::with_u(r.scale_payload_kg, u, Unit::Kg),
                _ => Cell::num(r.scale_payload_kg, Unit::Kg, Digits::Decimals(0)),
            },
        ];
        for e in &s.estimators {
            let Some(x) = r.estimates.get(e) else {
                cells.extend([Cell::Blank, Cell::Blank]);
                continue;
            };
            cells.push(match x.u_kg {
                Some(u) => Cell::with_u(x.payload_kg, u, Unit::Kg),
                None => Cell::num(x.payload_kg, Unit::Kg, Digits::Decimals(0)),
            });
            cells.push(match (x.error_pct, x.error_pct_u) {
                (Some(p), Some(u)) => Cell::with_u(p, u, Unit::Pct),
                (Some(p), None) => Cell::num(p, Unit::Pct, Digits::Decimals(2)),
                _ => Cell::Blank,
            });
        }
        t.push(cells);
    }
    Some(t.with_note(
        "scale payload = reading - empty (tare) reading; error = estimate - scale payload, in % of the scale payload (none for the empty row); ± one standard uncertainty (k = 1): the scale's accuracy limit taken as rectangular, the estimate's from its log.",
    ))
}

/// The lead tables of a step's page.
pub fn tables(r: &Report, st: &StepOutcome) -> Vec<Table> {
    let mut out = Vec::new();
    for run in &st.runs {
        match &run.result {
            Some(StepResult::FitSensors(c)) => out.extend(sensor_polynomials(c)),
            Some(StepResult::FitMasses(_)) => out.extend(super::index::masses_table(r)),
            Some(StepResult::ScaleTest(s)) => out.extend(scale_rows(s)),
            _ => {}
        }
    }
    out
}
