//! The fit-sensors page's tables: angle-sensor fits, calibration poses, pressure maps.

use serde_json::Value as Json;

use super::{M3, S2, arr, f, s, yes_no};
use crate::format::{Digits, Unit};
use crate::table::{Cell, Table};

pub(super) fn tables(j: &Json) -> Vec<Table> {
    let mut out = angle_fits(j);
    out.extend(pressure_maps(j));
    out
}

/// The angle-sensor fits and each one's calibration poses.
fn angle_fits(j: &Json) -> Vec<Table> {
    let mut out = Vec::new();
    let fits: Vec<(&str, &Json)> = ["boom_angle", "bellcrank_angle"]
        .into_iter()
        .filter_map(|k| j.pointer(&format!("/calibration/{k}")).map(|v| (k, v)))
        .collect();
    if !fits.is_empty() {
        let mut t = Table::new("Angle-sensor fits")
            .col("angle", "")
            .col("output", "")
            .col("degree", "")
            .col("poses / samples", "")
            .col("RMS residual", "deg")
            .col("largest |residual|", "deg")
            .col("leave-one-out RMS by degree 1, 2, ...", "deg")
            .col("from the tape's error alone, RMS", "deg")
            .col("output noise", "sensor unit")
            .col("R²", "");
        for (_, c) in &fits {
            let loo = arr(c, "/loo_rms_deg")
                .iter()
                .filter_map(Json::as_f64)
                .map(|v| crate::format::decimals(v, 3))
                .collect::<Vec<_>>()
                .join(", ");
            t.push(vec![
                Cell::text(s(c, "/angle")),
                Cell::text(s(c, "/input_unit")),
                Cell::text(format!(
                    "{} ({})",
                    f(c, "/degree").map_or(String::new(), |d| d.to_string()),
                    s(c, "/degree_chosen_by")
                )),
                Cell::text(format!(
                    "{} / {}",
                    f(c, "/poses").unwrap_or(f64::NAN),
                    f(c, "/samples").unwrap_or(f64::NAN)
                )),
                Cell::opt(f(c, "/rms_residual_deg"), Unit::Deg, M3),
                Cell::opt(f(c, "/max_residual_deg"), Unit::Deg, M3),
                Cell::text(loo),
                Cell::opt(f(c, "/tape_angle_rms_deg"), Unit::Deg, M3),
                Cell::opt(f(c, "/output_noise"), Unit::One, Digits::Sig(2)),
                Cell::opt(f(c, "/r_squared"), Unit::One, Digits::Decimals(5)),
            ]);
        }
        out.push(t.with_note(
            "Residual = angle from the tape-measured pose - fitted angle; the degree is the one with the smallest leave-one-out RMS; the tape column is the angle error the tape's own error (tape_error_mm) gives, the floor of any fit.",
        ));
        out.extend(fits.iter().filter_map(|(_, c)| poses(c)));
    }
    out
}

/// The calibration poses of one angle fit with their residuals.
fn poses(c: &Json) -> Option<Table> {
    let pts = arr(c, "/points");
    if pts.is_empty() {
        return None;
    }
    let unit = s(c, "/input_unit");
    let mut t = Table::new(format!("Calibration poses: {}", s(c, "/angle")))
        .col("pose", "")
        .col("L1ex", "m")
        .col("L2ex", "m")
        .col("samples", "")
        .col("output", unit)
        .col("its spread (std)", unit)
        .col("angle from the pose", "deg")
        .col("fitted", "deg")
        .col("residual", "deg")
        .col("leverage", "")
        .col("studentized residual", "")
        .col("stands out", "");
    for (i, x) in pts.iter().enumerate() {
        t.push(vec![
            Cell::count(i + 1),
            Cell::opt(f(x, "/l1ex_m"), Unit::M, M3),
            Cell::opt(f(x, "/l2ex_m"), Unit::M, M3),
            Cell::opt(f(x, "/samples"), Unit::One, Digits::Decimals(0)),
            Cell::opt(f(x, "/output"), Unit::One, Digits::Decimals(4)),
            Cell::opt(f(x, "/output_std"), Unit::One, Digits::Sig(2)),
            Cell::opt(f(x, "/angle_deg"), Unit::Deg, M3),
            Cell::opt(f(x, "/fitted_deg"), Unit::Deg, M3),
            Cell::opt(f(x, "/residual_deg"), Unit::Deg, M3),
            Cell::opt(f(x, "/leverage"), Unit::One, S2),
            Cell::opt(f(x, "/studentized"), Unit::One, S2),
            yes_no(x, "/stands_out"),
        ]);
    }
    Some(t)
}

/// The pressure maps: gain, offset, ranges, accuracy.
fn pressure_maps(j: &Json) -> Option<Table> {
    let Some(Json::Object(p)) = j.pointer("/calibration/pressure") else {
        return None;
    };
    let mut t = Table::new("Pressure maps")
        .col("channel", "")
        .col("output", "")
        .col("gain", "bar per output unit")
        .col("offset", "bar")
        .col("offset correction", "bar")
        .col("output range", "")
        .col("pressure range", "bar")
        .col("accuracy, standard uncertainty", "bar");
    let pair = |v: &Json, k: &str| {
        let a: Vec<String> = arr(v, k)
            .iter()
            .filter_map(Json::as_f64)
            .map(|x| crate::format::sig(x, 4))
            .collect();
        a.join(" .. ")
    };
    for (k, v) in p {
        t.push(vec![
            Cell::text(k.clone()),
            Cell::text(s(v, "/input_unit")),
            Cell::opt(f(v, "/gain_bar_per_unit"), Unit::One, Digits::Sig(6)),
            Cell::opt(f(v, "/offset_bar"), Unit::Bar, Digits::Sig(6)),
            Cell::opt(f(v, "/offset_correction_bar"), Unit::Bar, M3),
            Cell::text(pair(v, "/output_range")),
            Cell::text(pair(v, "/pressure_range_bar")),
            Cell::opt(f(v, "/accuracy_u_bar"), Unit::Bar, Digits::Sig(2)),
        ]);
    }
    Some(t.with_note(format!(
        "pressure [bar] = gain x output + offset + offset correction; from {}.",
        s(j, "/calibration/pressure_spec")
    )))
}
