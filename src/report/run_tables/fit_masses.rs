//! The fit-masses page's tables: the fitted parameters, the residuals before and after.

use serde_json::Value as Json;

use super::{KN2, arr, f, facts, s, with_u};
use crate::format::{Digits, Unit};
use crate::table::{Cell, Table};

pub(super) fn tables(j: &Json) -> Vec<Table> {
    let mut out = Vec::new();
    let params = arr(j, "/params");
    if !params.is_empty() {
        let mut t = Table::new("Fitted parameters")
            .col("parameter", "")
            .col("unit", "")
            .col("nominal", "")
            .col("fitted ± standard error", "")
            .col("correction", "")
            .col("without the bounds", "");
        for p in params {
            let se = f(p, "/std_error");
            let d = se.map_or(Digits::Sig(4), Digits::Uncertainty);
            t.push(vec![
                Cell::text(s(p, "/name")),
                Cell::text(s(p, "/unit")),
                Cell::opt(f(p, "/nominal"), Unit::One, d),
                with_u(f(p, "/fitted"), se, Unit::One, Digits::Sig(4)),
                Cell::opt(f(p, "/correction"), Unit::One, d),
                Cell::opt(f(p, "/unbounded"), Unit::One, d),
            ]);
        }
        out.push(t.with_note(s(j, "/parameterisation").to_string()));
    }
    let mut r = Table::new("Residuals of the steady-state windows, measured - model")
        .col("force", "")
        .col("RMS before (nominal)", "kN")
        .col("largest |residual| before", "kN")
        .col("RMS after (corrected)", "kN")
        .col("largest |residual| after", "kN");
    for (k, label) in [
        ("lift", "lift force, total of the lift cylinders"),
        ("tilt", "tilt force, total of the tilt cylinders"),
    ] {
        let g = |w: &str, x: &str| f(j, &format!("/{w}/{k}_{x}_n"));
        if g("before", "rms").is_none() {
            continue;
        }
        r.push(vec![
            Cell::text(label),
            Cell::opt(g("before", "rms"), Unit::KN, KN2),
            Cell::opt(g("before", "max_abs"), Unit::KN, KN2),
            Cell::opt(g("after", "rms"), Unit::KN, KN2),
            Cell::opt(g("after", "max_abs"), Unit::KN, KN2),
        ]);
    }
    if !r.rows.is_empty() {
        out.push(r);
    }
    out.extend(facts(
        "The fit",
        vec![
            (
                "windows used / excluded".into(),
                match (f(j, "/windows_used"), f(j, "/windows_excluded")) {
                    (Some(a), Some(b)) => Cell::text(format!("{a} / {b}")),
                    _ => Cell::Blank,
                },
            ),
            (
                "distinct poses".into(),
                Cell::opt(f(j, "/distinct_poses"), Unit::One, Digits::Decimals(0)),
            ),
            (
                "rank of the regression".into(),
                Cell::opt(f(j, "/rank"), Unit::One, Digits::Decimals(0)),
            ),
            (
                "condition number".into(),
                Cell::opt(f(j, "/condition_number"), Unit::One, Digits::Sig(3)),
            ),
            (
                "weighted residual sigma (1 = as the noise predicts)".into(),
                Cell::opt(f(j, "/weighted_residual_sigma"), Unit::One, Digits::Sig(3)),
            ),
            (
                "bounds active".into(),
                Cell::opt(f(j, "/bounds_active"), Unit::One, Digits::Decimals(0)),
            ),
        ],
    ));
    out
}
