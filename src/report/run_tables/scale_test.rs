//! The scale-test page's tables: each estimator's errors and line, the comparisons, the test.

use serde_json::Value as Json;

use super::{KG0, S2, arr, f, facts, s, with_u};
use crate::format::{Digits, Unit};
use crate::table::{Cell, Table};

pub(super) fn tables(j: &Json) -> Vec<Table> {
    let mut out = Vec::new();
    let est = arr(j, "/summary/estimators");
    if !est.is_empty() {
        let mut t = Table::new("Each estimator's errors and its offset and gain")
            .col("estimator", "")
            .col("loaded rows", "")
            .col("error from", "% of reading")
            .col("to", "% of reading")
            .col("mean error", "% of reading")
            .col("RMS error", "% of reading")
            .col("RMS error", "kg")
            .col("largest |error|", "% of full scale")
            .col("empty-tared RMS error", "% of reading")
            .col("offset ± SE", "kg")
            .col("gain ± SE", "")
            .col("residual RMS of the line", "kg");
        for e in est {
            t.push(vec![
                Cell::text(s(e, "/estimator")),
                Cell::opt(f(e, "/n"), Unit::One, Digits::Decimals(0)),
                Cell::opt(f(e, "/min_error_pct"), Unit::Pct, S2),
                Cell::opt(f(e, "/max_error_pct"), Unit::Pct, S2),
                Cell::opt(f(e, "/mean_error_pct"), Unit::Pct, S2),
                Cell::opt(f(e, "/rms_error_pct"), Unit::Pct, S2),
                Cell::opt(f(e, "/rms_error_kg"), Unit::Kg, Digits::Decimals(1)),
                Cell::opt(f(e, "/max_abs_error_pct_full"), Unit::Pct, S2),
                Cell::opt(f(e, "/tared/rms_error_pct"), Unit::Pct, S2),
                with_u(
                    f(e, "/fit/offset_kg"),
                    f(e, "/fit/offset_se_kg"),
                    Unit::Kg,
                    KG0,
                ),
                with_u(
                    f(e, "/fit/gain"),
                    f(e, "/fit/gain_se"),
                    Unit::One,
                    Digits::Decimals(4),
                ),
                Cell::opt(f(e, "/fit/residual_rms_kg"), Unit::Kg, Digits::Decimals(1)),
            ]);
        }
        out.push(t.with_note(
            "error = estimate - scale payload (raw, not tared), over the loaded rows; offset and gain: the least-squares line estimate = offset + gain x scale payload over every row, ± its standard error (the scale's own uncertainty is in the JSON's offset_u, gain_u).",
        ));
    }
    let cmp = arr(j, "/summary/comparisons");
    if !cmp.is_empty() {
        let mut t = Table::new("Can two estimators be told apart?")
            .col("estimators", "")
            .col("mean difference", "kg")
            .col("what the data say", "");
        for c in cmp {
            t.push(vec![
                Cell::text(format!("{} - {}", s(c, "/a"), s(c, "/b"))),
                Cell::opt(f(c, "/mean_difference_kg"), Unit::Kg, KG0),
                Cell::text(s(c, "/statement")),
            ]);
        }
        out.push(t);
    }
    out.extend(facts(
        "The test",
        vec![
            ("tare row".into(), Cell::text(s(j, "/summary/tare_test"))),
            (
                "tare reading [kg]".into(),
                Cell::opt(f(j, "/summary/tare_reading_kg"), Unit::Kg, KG0),
            ),
            (
                "full scale (largest payload) [kg]".into(),
                Cell::opt(f(j, "/summary/full_scale_payload_kg"), Unit::Kg, KG0),
            ),
            (
                "scale accuracy taken as".into(),
                Cell::text(s(j, "/summary/scale_accuracy_distribution")),
            ),
            (
                "flagged rows".into(),
                Cell::opt(
                    f(j, "/summary/flagged_rows"),
                    Unit::One,
                    Digits::Decimals(0),
                ),
            ),
            ("model".into(), Cell::text(s(j, "/model"))),
        ],
    ));
    out
}
