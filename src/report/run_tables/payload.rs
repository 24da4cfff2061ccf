//! The payload page's tables: loading cycles, their budgets, the stretches not weighed, contacts, the SYNTHETIC truth.

use serde_json::Value as Json;

use super::{KG0, KN2, M3, S2, arr, f, facts, s, with_u, yes_no};
use crate::format::{Digits, Unit};
use crate::table::{Cell, Table};

/// Tables of a `payload` run without `--dynamics` (continuous cycles or the push
/// test).
pub(super) fn tables(j: &Json) -> Vec<Table> {
    let mut out = cycles(arr(j, "/cycles"));
    out.extend(rejected(arr(j, "/rejected_cycles")));
    out.extend(contacts(arr(j, "/peaks/contacts")));
    out.extend(truth(j));
    out.extend(the_log(j));
    out
}

/// The weighed cycles and their uncertainty budgets (none when no cycle was weighed).
fn cycles(cycles: &[Json]) -> Vec<Table> {
    let mut out = Vec::new();
    if !cycles.is_empty() {
        let mut t = Table::new("Loading cycles weighed")
            .col("cycle", "")
            .col("dig from", "s")
            .col("carry from", "s")
            .col("carry to", "s")
            .col("dump at", "s")
            .col("payload ± u (k = 1)", "kg")
            .col("load offset dx from P", "m")
            .col("L1ex", "m")
            .col("L2ex", "m")
            .col("external Fx at P", "kN")
            .col("external Fz at P", "kN")
            .col("samples", "");
        for (i, c) in cycles.iter().enumerate() {
            t.push(vec![
                Cell::count(i + 1),
                Cell::opt(f(c, "/dig_start_s"), Unit::S, S2),
                Cell::opt(f(c, "/start_s"), Unit::S, S2),
                Cell::opt(f(c, "/end_s"), Unit::S, S2),
                Cell::opt(f(c, "/dump_s"), Unit::S, S2),
                with_u(f(c, "/payload_kg"), f(c, "/payload_u_kg"), Unit::Kg, KG0),
                Cell::opt(f(c, "/load_dx_m"), Unit::M, M3),
                Cell::opt(f(c, "/l1ex_m"), Unit::M, M3),
                Cell::opt(f(c, "/l2ex_m"), Unit::M, M3),
                Cell::opt(f(c, "/fx_at_p_n"), Unit::KN, KN2),
                Cell::opt(f(c, "/fz_at_p_n"), Unit::KN, KN2),
                Cell::opt(f(c, "/samples"), Unit::One, Digits::Decimals(0)),
            ]);
        }
        out.push(t.with_note(
            "Each cycle weighed over its longest carry (carry from .. to); payload = the mass in the bucket beyond the empty bucket, ± its standard uncertainty (k = 1, the budget below); dx = where the load's CoG sits ahead of the bucket's CoG P (+ = forward); Fx, Fz = the external force on the bucket at P (+ = forward, up), not a cylinder force.",
        ));
        let mut b = Table::new("Uncertainty budget of each cycle (k = 1)")
            .col("cycle", "")
            .col("pressure accuracy", "kg")
            .col("holding friction", "kg")
            .col("pressure noise", "kg")
            .col("angle calibration", "kg")
            .col("load CoG", "kg")
            .col("total u", "kg");
        for (i, c) in cycles.iter().enumerate() {
            let d = f(c, "/payload_u_kg").map_or(Digits::Decimals(1), Digits::Uncertainty);
            let part = |k: &str| Cell::opt(f(c, &format!("/payload_budget/{k}")), Unit::Kg, d);
            b.push(vec![
                Cell::count(i + 1),
                part("pressure_accuracy_kg"),
                part("holding_friction_kg"),
                part("noise_kg"),
                part("angle_calibration_kg"),
                part("load_cog_kg"),
                Cell::opt(f(c, "/payload_u_kg"), Unit::Kg, d),
            ]);
        }
        out.push(b.with_note(
            "Standard uncertainties of the payload by source; the total is their root sum of squares (docs/model.md §17).",
        ));
    }
    out
}

/// The loaded stretches not weighed, each with its reason.
fn rejected(rejected: &[Json]) -> Option<Table> {
    if rejected.is_empty() {
        return None;
    }
    let mut t = Table::new("Loaded stretches not weighed")
        .col("#", "")
        .col("dig from", "s")
        .col("loaded from", "s")
        .col("loaded to", "s")
        .col("dump at", "s")
        .col("why not weighed", "");
    for (i, c) in rejected.iter().enumerate() {
        let why = match c.get("rejected") {
            Some(Json::String(r)) => r.replace('_', " "),
            Some(Json::Null) | None => String::new(),
            Some(other) => other.to_string(),
        };
        t.push(vec![
            Cell::count(i + 1),
            Cell::opt(f(c, "/dig_start_s"), Unit::S, S2),
            Cell::opt(f(c, "/loaded_start_s"), Unit::S, S2),
            Cell::opt(f(c, "/loaded_end_s"), Unit::S, S2),
            Cell::opt(f(c, "/dump_s"), Unit::S, S2),
            Cell::text(why),
        ]);
    }
    Some(t)
}

/// The contacts (pushes, digs) with their horizontal-force peaks.
fn contacts(contacts: &[Json]) -> Option<Table> {
    if contacts.is_empty() {
        return None;
    }
    let mut t = Table::new("Contacts: horizontal-force peaks (pushes, digs)")
        .col("#", "")
        .col("from", "s")
        .col("to", "s")
        .col("duration", "s")
        .col("peak at", "s")
        .col("peak external Fx at P", "kN")
        .col("peak push (Fx out of contact - Fx)", "kN")
        .col("smallest |obs|", "");
    for (i, c) in contacts.iter().enumerate() {
        t.push(vec![
            Cell::count(i + 1),
            Cell::opt(f(c, "/start_s"), Unit::S, S2),
            Cell::opt(f(c, "/end_s"), Unit::S, S2),
            Cell::opt(f(c, "/duration_s"), Unit::S, S2),
            Cell::opt(f(c, "/peak_s"), Unit::S, S2),
            Cell::opt(f(c, "/peak_fx_n"), Unit::KN, KN2),
            Cell::opt(f(c, "/peak_push_n"), Unit::KN, KN2),
            Cell::opt(f(c, "/min_abs_obs"), Unit::One, S2),
        ]);
    }
    Some(t.with_note(
            "Fx = the external horizontal force on the bucket at P (+ = forward: a push into a pile or wall is negative); push = the machine's push, Fx out of contact less Fx; obs = the estimate's conditioning (docs/model.md §9).",
        ))
}

/// Each cycle against the SYNTHETIC truth, when synth's truth lay beside the log.
fn truth(j: &Json) -> Option<Table> {
    let truth = arr(j, "/synthetic_truth/rows");
    if truth.is_empty() {
        return None;
    }
    let mut t = Table::new("Cycles against the SYNTHETIC truth")
        .col("cycle", "")
        .col("truth", "kg")
        .col("weighed ± u (k = 1)", "kg")
        .col("error", "kg")
        .col("error", "% of reading")
        .col("truth dx", "m")
        .col("weighed dx", "m")
        .col("within 2 u", "")
        .col("status", "");
    for r in truth {
        let u = f(r, "/payload_u_kg");
        let d = u.map_or(KG0, Digits::Uncertainty);
        t.push(vec![
            Cell::opt(f(r, "/cycle"), Unit::One, Digits::Decimals(0)),
            Cell::opt(f(r, "/truth_kg"), Unit::Kg, Digits::Sig(4)),
            with_u(f(r, "/payload_kg"), u, Unit::Kg, KG0),
            Cell::opt(f(r, "/error_kg"), Unit::Kg, d),
            Cell::opt(f(r, "/error_pct_of_reading"), Unit::Pct, S2),
            Cell::opt(f(r, "/truth_load_dx_m"), Unit::M, M3),
            Cell::opt(f(r, "/load_dx_m"), Unit::M, M3),
            yes_no(r, "/within_2u"),
            Cell::text(s(r, "/status")),
        ]);
    }
    Some(t.with_note(format!(
        "{}. Error = weighed - truth, in kg and in % of the weighed payload (the reading).",
        s(j, "/synthetic_truth/note").trim_end_matches('.')
    )))
}

/// The log's counts and the model used.
fn the_log(j: &Json) -> Option<Table> {
    let count = |p: &str| f(j, p).map(|v| Cell::num(v, Unit::One, Digits::Decimals(0)));
    facts(
        "The log",
        vec![
            ("samples".into(), count("/samples").unwrap_or(Cell::Blank)),
            (
                "duration [s]".into(),
                Cell::opt(f(j, "/duration_s"), Unit::S, S2),
            ),
            (
                "blank samples (a channel missing)".into(),
                count("/blank_samples").unwrap_or(Cell::Blank),
            ),
            (
                "near-singular samples (|obs| below min_obs)".into(),
                count("/near_singular_samples").unwrap_or(Cell::Blank),
            ),
            (
                "ill-conditioned samples (payload u above max_u_kg)".into(),
                count("/ill_conditioned_samples").unwrap_or(Cell::Blank),
            ),
            (
                "samples in contact".into(),
                count("/contact_samples").unwrap_or(Cell::Blank),
            ),
            (
                "steady windows / carry windows".into(),
                match (f(j, "/steady_windows"), f(j, "/carry_windows")) {
                    (Some(a), Some(b)) => Cell::text(format!("{a} / {b}")),
                    _ => Cell::Blank,
                },
            ),
            (
                "loading cycles weighed".into(),
                count("/cycle_count").unwrap_or(Cell::Blank),
            ),
            (
                "external Fx at P out of contact (median of steady windows) [kN]".into(),
                Cell::opt(f(j, "/fx_baseline_n"), Unit::KN, KN2),
            ),
            (
                "model".into(),
                Cell::text(format!(
                    "{}{}",
                    s(j, "/model"),
                    match j.get("minor_masses").and_then(Json::as_bool) {
                        Some(true) => ", with link and cylinder masses",
                        Some(false) => ", massless links",
                        None => "",
                    }
                )),
            ),
        ],
    )
}
