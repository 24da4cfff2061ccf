//! The validate pages' tables: measured against each model, the steady-state windows.

use serde_json::Value as Json;

use super::{KN2, M3, S2, arr, f, s, yes_no};
use crate::format::{Digits, Unit};
use crate::table::{Cell, Table};

/// The validate run's force label: "lift force per cylinder (2 cylinders)".
fn basis(j: &Json) -> String {
    let b = s(j, "/force_basis");
    if b.is_empty() {
        "cylinder force".into()
    } else {
        b.into()
    }
}

/// The unit of a validate force column, saying what the force is of: "kN per
/// cylinder" (the lift force of one of two), else "kN (1 cylinder)".
fn force_unit(basis: &str) -> &'static str {
    if basis.contains("per cylinder") {
        "kN per cylinder"
    } else if basis.contains("total") {
        "kN total"
    } else {
        "kN (1 cylinder)"
    }
}

pub(super) fn tables(j: &Json) -> Vec<Table> {
    let mut out = Vec::new();
    let b = basis(j);
    let u = force_unit(&b);
    let mut m = Table::new(format!("Measured against each model: {b}"))
        .col("model", "")
        .col("windows", "")
        .col("mean of measured - model", u)
        .col("RMS of measured - model", u)
        .col("RMS difference", "% of RMS measured")
        .col("largest |measured - model|", u)
        .col("link and cylinder masses", "");
    for k in ["analytical", "numerical"] {
        let p = |x: &str| format!("/models/{k}/{x}");
        if j.pointer(&format!("/models/{k}")).is_none() {
            continue;
        }
        m.push(vec![
            Cell::text(k),
            Cell::opt(f(j, &p("windows")), Unit::One, Digits::Decimals(0)),
            Cell::opt(f(j, &p("mean_n")), Unit::KN, KN2),
            Cell::opt(f(j, &p("rms_n")), Unit::KN, KN2),
            Cell::opt(f(j, &p("rms_pct")), Unit::Pct, S2),
            Cell::opt(f(j, &p("max_abs_n")), Unit::KN, KN2),
            yes_no(j, &p("minor_masses")),
        ]);
    }
    if !m.rows.is_empty() {
        out.push(m.with_note(format!(
            "{} machine; differences over the steady-state windows in the statistics; the closer model: {}.",
            s(j, "/machine_state"),
            s(j, "/closer")
        )));
    }
    let windows = arr(j, "/windows");
    if !windows.is_empty() {
        let mut t = Table::new(format!("Steady-state windows: {b}"))
            .col("window", "")
            .col("from", "s")
            .col("to", "s")
            .col("samples", "")
            .col("L1ex", "m")
            .col("L2ex", "m")
            .col("measured", u)
            .col("its spread (std)", u)
            .col("analytical", u)
            .col("numerical", u)
            .col("measured - analytical", u)
            .col("measured - numerical", u)
            .col("in the statistics", "");
        for (i, w) in windows.iter().enumerate() {
            let row = vec![
                Cell::count(i + 1),
                Cell::opt(f(w, "/start_s"), Unit::S, S2),
                Cell::opt(f(w, "/end_s"), Unit::S, S2),
                Cell::opt(f(w, "/samples"), Unit::One, Digits::Decimals(0)),
                Cell::opt(f(w, "/l1ex_m"), Unit::M, M3),
                Cell::opt(f(w, "/l2ex_m"), Unit::M, M3),
                Cell::opt(f(w, "/measured_n"), Unit::KN, KN2),
                Cell::opt(f(w, "/measured_std_n"), Unit::KN, KN2),
                Cell::opt(f(w, "/analytical_n"), Unit::KN, KN2),
                Cell::opt(f(w, "/numerical_n"), Unit::KN, KN2),
                Cell::opt(f(w, "/measured_minus_analytical_n"), Unit::KN, KN2),
                Cell::opt(f(w, "/measured_minus_numerical_n"), Unit::KN, KN2),
                match w.get("in_statistics").and_then(Json::as_bool) {
                    Some(true) => Cell::text("yes"),
                    Some(false) => Cell::text("no: below --min-l1ex"),
                    None => Cell::Blank,
                },
            ];
            let class = (w.get("in_statistics") == Some(&Json::Bool(false))).then_some("muted");
            t.push_class(row, class);
        }
        out.push(t.with_note(
            "Each window's mean; + = pushing (piston side loaded); the differences in % of the measured force are in windows.csv and the JSON below.",
        ));
    }
    out
}
