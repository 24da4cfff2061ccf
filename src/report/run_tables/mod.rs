//! Purpose-built tables of one run for its step page (payload and the push test,
//! validate, fit-masses, compare-models, pile, chassis): labelled columns with
//! their units, forces in kN saying per cylinder, total or at which point, numbers
//! to the digits their uncertainty supports (a payload beside its u) or to a stated
//! resolution. They are read from the run's JSON (its stdout, kept in `json/`), so a
//! page's number is the step's number, rounded; every other number of the run stays
//! in the generic tables of [`super::json_tables`] below them, folded.
//!
//! A run whose JSON lacks a table's keys gets no such table (an older or a failed
//! run); the generic tables still show what it printed. One file per step kind; the
//! JSON readers and the shared resolutions (digits) are here.

mod chassis;
mod compare_models;
mod fit_masses;
mod fit_sensors;
mod payload;
mod pile;
mod scale_test;
mod validate;

use serde_json::Value as Json;

use crate::format::{Digits, Unit};
use crate::table::{Cell, Table};

/// A number at a JSON pointer.
fn f(j: &Json, p: &str) -> Option<f64> {
    j.pointer(p).and_then(Json::as_f64)
}

/// Text at a JSON pointer ("" when absent).
fn s<'a>(j: &'a Json, p: &str) -> &'a str {
    j.pointer(p).and_then(Json::as_str).unwrap_or("")
}

/// An array at a JSON pointer (empty when absent).
fn arr<'a>(j: &'a Json, p: &str) -> &'a [Json] {
    j.pointer(p)
        .and_then(Json::as_array)
        .map_or(&[], Vec::as_slice)
}

fn yes_no(j: &Json, p: &str) -> Cell {
    match j.pointer(p).and_then(Json::as_bool) {
        Some(true) => Cell::text("yes"),
        Some(false) => Cell::text("no"),
        None => Cell::Blank,
    }
}

/// `v ± u` when both are there, the value alone to `d` otherwise.
fn with_u(v: Option<f64>, u: Option<f64>, unit: Unit, d: Digits) -> Cell {
    match (v, u) {
        (Some(v), Some(u)) if u.is_finite() && u > 0.0 => Cell::with_u(v, u, unit),
        (v, _) => Cell::opt(v, unit, d),
    }
}

const S2: Digits = Digits::Decimals(2);
const M3: Digits = Digits::Decimals(3);
/// Forces in kN to 10 N: finer than the pressure transducers resolve on a
/// cylinder (0.1 bar on 100 cm^2 is 100 N), so no digit shown is noise-free
/// pretence and none the data support is lost.
const KN2: Digits = Digits::Decimals(2);
const KG0: Digits = Digits::Decimals(0);

/// A two-column table of labelled quantities (label with its unit, value).
fn facts(title: &str, rows: Vec<(String, Cell)>) -> Option<Table> {
    let rows: Vec<_> = rows
        .into_iter()
        .filter(|(_, c)| *c != Cell::Blank && *c != Cell::Text(String::new()))
        .collect();
    if rows.is_empty() {
        return None;
    }
    let mut t = Table::new(title).col("quantity", "").col("value", "");
    for (k, v) in rows {
        t.push(vec![Cell::text(k), v]);
    }
    Some(t)
}

/// The purpose-built tables of a run of step `step` from its JSON; None when the
/// step has none (its generic tables are then shown open).
pub fn tables(step: &str, j: &Json) -> Option<Vec<Table>> {
    if !j.is_object() {
        return None;
    }
    let t = match step {
        "payload" => payload::tables(j),
        "validate" | "validate-corrected" => validate::tables(j),
        "fit-masses" => fit_masses::tables(j),
        "fit-sensors" => fit_sensors::tables(j),
        "scale-test" => scale_test::tables(j),
        "compare-models" => compare_models::tables(j),
        "pile" => pile::tables(j),
        "chassis" => chassis::tables(j),
        _ => return None,
    };
    (!t.is_empty()).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cycle_row_shows_its_payload_to_its_uncertainty_and_forces_in_kn() {
        let j = serde_json::json!({
            "cycles": [{
                "start_s": 11.3, "end_s": 18.548, "dig_start_s": 2.101, "dump_s": 22.553,
                "payload_kg": 2816.88, "payload_u_kg": 90.89, "load_dx_m": 0.07068,
                "l1ex_m": 0.51388, "l2ex_m": 0.38657, "fx_at_p_n": 5264.33,
                "fz_at_p_n": -26668.27, "samples": 146,
                "payload_budget": {"pressure_accuracy_kg": 48.137, "holding_friction_kg": 77.01,
                    "noise_kg": 3.519, "angle_calibration_kg": 1.173, "load_cog_kg": 0.0}
            }]
        });
        let t = tables("payload", &j).unwrap();
        let h = t[0].to_html();
        // u = 90.89 kg: two significant digits of u, 91; the value to the same place.
        assert!(h.contains("<td class=\"num\">2817 ± 91</td>"), "{h}");
        // -26668.27 N is -26.67 kN (to 10 N).
        assert!(h.contains("<td class=\"num\">-26.67</td>"), "{h}");
        assert!(
            h.contains("external Fz at P <span class=\"unit\">[kN]</span>"),
            "{h}"
        );
        // The budget to the place of the total's second digit (1 kg): 77.01 -> 77.
        let b = t[1].to_html();
        assert!(b.contains("<td class=\"num\">77</td>"), "{b}");
        assert!(b.contains("<td class=\"num\">91</td>"), "{b}");
    }

    #[test]
    fn validate_labels_say_per_cylinder_and_compare_models_shows_kn() {
        let j = serde_json::json!({
            "force_basis": "lift force per cylinder (2 cylinders)",
            "models": {"analytical": {"windows": 8, "mean_n": -3227.85, "rms_n": 3238.40,
                "rms_pct": 6.463, "max_abs_n": 3609.91, "minor_masses": true}},
            "windows": [{"start_s": 0.0, "end_s": 5.099, "samples": 103, "l1ex_m": 0.0214,
                "l2ex_m": 0.3704, "measured_n": 29045.61, "in_statistics": false}]
        });
        let t = tables("validate", &j).unwrap();
        let h = t[0].to_html();
        assert!(
            h.contains(
                "<h3>Measured against each model: lift force per cylinder (2 cylinders)</h3>"
            ),
            "{h}"
        );
        assert!(
            h.contains("RMS of measured - model <span class=\"unit\">[kN per cylinder]</span>"),
            "{h}"
        );
        assert!(h.contains("<td class=\"num\">3.24</td>"), "{h}");
        let w = t[1].to_html();
        assert!(w.contains("<td class=\"num\">29.05</td>"), "{w}");
        assert!(w.contains("no: below --min-l1ex"), "{w}");
        let c = serde_json::json!({"differences": [{"quantity": "lift force (total)",
            "models": "numerical - analytical", "unit": "N", "min": -2.0e-10,
            "max": 2.04e-10, "max_abs": 2.04e-10, "at_l1ex_m": 0.5, "at_l2ex_m": null,
            "points": 60}]});
        let h = tables("compare-models", &c).unwrap()[0].to_html();
        // 2.04e-10 N = 2.04e-13 kN, two significant digits.
        assert!(h.contains("<td class=\"num\">2.0e-13</td>"), "{h}");
        assert!(h.contains("<td>kN</td>"), "{h}");
    }

    #[test]
    fn a_step_without_purpose_built_tables_gets_none() {
        assert!(tables("fleet", &serde_json::json!({"rows": []})).is_none());
        assert!(tables("payload", &Json::Null).is_none());
    }

    #[test]
    fn scale_test_lines_and_sensor_fits_read_as_the_uncertainty_allows() {
        let j = serde_json::json!({"summary": {"estimators": [{"estimator": "soa", "n": 3,
            "fit": {"offset_kg": -6.636916, "offset_se_kg": 1.858477,
                    "gain": 0.9915418, "gain_se": 0.00066451}}]}});
        let h = tables("scale-test", &j).unwrap()[0].to_html();
        // SE 1.86 kg: to 0.1 kg; SE 0.00066: to 1e-5 (GUM: two digits of the SE).
        assert!(h.contains("<td class=\"num\">-6.6 ± 1.9</td>"), "{h}");
        assert!(
            h.contains("<td class=\"num\">0.99154 ± 0.00066</td>"),
            "{h}"
        );
        let c = serde_json::json!({"calibration": {"boom_angle": {"angle": "boom angle",
            "input_unit": "V", "degree": 1, "degree_chosen_by": "leave-one-out",
            "poses": 19, "samples": 151, "rms_residual_deg": 0.2048217,
            "loo_rms_deg": [0.23886, 0.26271]}}});
        let h = tables("fit-sensors", &c).unwrap()[0].to_html();
        assert!(
            h.contains("<td>1 (leave-one-out)</td><td>19 / 151</td><td class=\"num\">0.205</td>"),
            "{h}"
        );
        assert!(h.contains("<td>0.239, 0.263</td>"), "{h}");
    }
}
