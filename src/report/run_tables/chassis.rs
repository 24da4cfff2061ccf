//! The chassis page's tables: pin-load peaks, rainflow and DELs, the carries' balance.

use serde_json::Value as Json;

use super::{KN2, M3, S2, arr, f, facts, s};
use crate::format::{Digits, Unit};
use crate::table::{Cell, Table};

pub(super) fn tables(j: &Json) -> Vec<Table> {
    let mut out = pins(j);
    out.extend(fatigue(j));
    out.extend(carry(arr(j, "/carry")));
    out.extend(the_log(j));
    out
}

/// Peaks and percentiles of each pin's load (none when the run has none).
fn pins(j: &Json) -> Vec<Table> {
    let mut out = Vec::new();
    let rows: Vec<&Json> = arr(j, "/pins")
        .iter()
        .chain(arr(j, "/front_frame"))
        .collect();
    if !rows.is_empty() {
        let mut t = Table::new("Pin loads: peaks and percentiles of |F|")
            .col("pin", "")
            .col("peak |F|", "kN")
            .col("Fx at the peak", "kN")
            .col("Fz at the peak", "kN")
            .col("direction at the peak", "deg")
            .col("at", "s")
            .col("state", "")
            .col("L1ex", "m")
            .col("L2ex", "m")
            .col("median |F|", "kN")
            .col("95th percentile", "kN")
            .col("99th percentile", "kN")
            .col("mean direction", "deg");
        for p in rows {
            t.push(vec![
                Cell::text(s(p, "/pin")),
                Cell::opt(f(p, "/peak/magnitude_n"), Unit::KN, KN2),
                Cell::opt(f(p, "/peak/x_n"), Unit::KN, KN2),
                Cell::opt(f(p, "/peak/z_n"), Unit::KN, KN2),
                Cell::opt(f(p, "/peak/direction_deg"), Unit::Deg, Digits::Decimals(1)),
                Cell::opt(f(p, "/peak/time_s"), Unit::S, S2),
                Cell::text(s(p, "/peak/state")),
                Cell::opt(f(p, "/peak/l1ex_m"), Unit::M, M3),
                Cell::opt(f(p, "/peak/l2ex_m"), Unit::M, M3),
                Cell::opt(f(p, "/magnitude/p50_n"), Unit::KN, KN2),
                Cell::opt(f(p, "/magnitude/p95_n"), Unit::KN, KN2),
                Cell::opt(f(p, "/magnitude/p99_n"), Unit::KN, KN2),
                Cell::opt(f(p, "/mean_direction_deg"), Unit::Deg, Digits::Decimals(1)),
            ]);
        }
        out.push(t.with_note(
            "The reaction at each pin of the side view (docs/model.md §6): the force the body on the chassis side applies to the body on the bucket side, at A and B the sum over the lift cylinders; directions counter-clockwise from +x (forward); the front frame carries -(O + A + C).",
        ));
    }
    out
}

/// Rainflow counts and damage-equivalent load ranges of each signal.
fn fatigue(j: &Json) -> Option<Table> {
    let fatigue = arr(j, "/fatigue");
    if fatigue.is_empty() {
        return None;
    }
    let mut t = Table::new("Rainflow counts and damage-equivalent load ranges")
        .col("signal", "")
        .col("cycles", "")
        .col("largest range", "kN")
        .col("DEL, S-N slope 3", "kN")
        .col("DEL, slope 5", "kN")
        .col("DEL, slope 10", "kN");
    for x in fatigue {
        t.push(vec![
            Cell::text(s(x, "/signal")),
            Cell::opt(f(x, "/cycles"), Unit::One, Digits::Decimals(1)),
            Cell::opt(f(x, "/max_range_n"), Unit::KN, KN2),
            Cell::opt(f(x, "/del_m3_n"), Unit::KN, KN2),
            Cell::opt(f(x, "/del_m5_n"), Unit::KN, KN2),
            Cell::opt(f(x, "/del_m10_n"), Unit::KN, KN2),
        ]);
    }
    let refs = f(j, "/reference_cycles").map_or(String::new(), |n| {
        format!(" over {} reference cycles", crate::format::sig(n, 6))
    });
    Some(t.with_note(format!(
            "ASTM E1049-85 rainflow counts (half cycles count 0.5); damage-equivalent constant-amplitude ranges{refs}."
        )))
}

/// The balance of the chassis pins over each weighed carry.
fn carry(carry: &[Json]) -> Option<Table> {
    if carry.is_empty() {
        return None;
    }
    let mut t = Table::new("Weighed carries: the pins' balance")
        .col("cycle", "")
        .col("from", "s")
        .col("to", "s")
        .col("mean Fx of O + A + C", "kN")
        .col("mean Fz of O + A + C", "kN")
        .col("mass carried", "kg")
        .col("payload (carried - implement)", "kg")
        .col("payload weighed", "kg");
    for c in carry {
        t.push(vec![
            Cell::opt(f(c, "/cycle"), Unit::One, Digits::Decimals(0)),
            Cell::opt(f(c, "/start_s"), Unit::S, S2),
            Cell::opt(f(c, "/end_s"), Unit::S, S2),
            Cell::opt(f(c, "/sum_x_n"), Unit::KN, KN2),
            Cell::opt(f(c, "/sum_z_n"), Unit::KN, KN2),
            Cell::opt(f(c, "/carried_kg"), Unit::Kg, Digits::Decimals(1)),
            Cell::opt(f(c, "/payload_kg"), Unit::Kg, Digits::Decimals(1)),
            Cell::opt(f(c, "/weighed_payload_kg"), Unit::Kg, Digits::Decimals(1)),
        ]);
    }
    Some(t.with_note(
            "Out of contact the chassis pins carry the implement and its load: (O + A + C) z / g is the mass carried; less the implement's mass it is the payload, which matches the payload step's weighing.",
        ))
}

/// The log's counts by load state and the front frame's peaks.
fn the_log(j: &Json) -> Option<Table> {
    let st = |k: &str| f(j, &format!("/states/{k}"));
    facts(
        "The log",
        vec![
            (
                "samples".into(),
                Cell::opt(f(j, "/samples"), Unit::One, Digits::Decimals(0)),
            ),
            (
                "duration [s]".into(),
                Cell::opt(f(j, "/duration_s"), Unit::S, S2),
            ),
            (
                "samples carry / contact / rest / moving / blank".into(),
                match (
                    st("carry"),
                    st("contact"),
                    st("rest"),
                    st("moving"),
                    st("blank"),
                ) {
                    (Some(a), Some(b), Some(c), Some(d), Some(e)) => {
                        Cell::text(format!("{a} / {b} / {c} / {d} / {e}"))
                    }
                    _ => Cell::Blank,
                },
            ),
            (
                "implement mass [kg]".into(),
                Cell::opt(f(j, "/implement_mass_kg"), Unit::Kg, Digits::Decimals(1)),
            ),
            (
                "peak front-frame moment about O [kN m]".into(),
                Cell::opt(f(j, "/front_my_peak_nm"), Unit::KN, KN2),
            ),
            (
                "at [s]".into(),
                Cell::opt(f(j, "/front_my_peak_s"), Unit::S, S2),
            ),
            (
                "peak moment about the front axle [kN m]".into(),
                Cell::opt(f(j, "/axle_my_peak_nm"), Unit::KN, KN2),
            ),
            ("contact point".into(), Cell::text(s(j, "/contact_point"))),
        ],
    )
}
