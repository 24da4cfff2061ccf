//! The compare-models page's table: numerical against analytical over the grid.

use serde_json::Value as Json;

use super::{M3, arr, f, s};
use crate::format::{Digits, Unit};
use crate::table::{Cell, Table};

pub(super) fn tables(j: &Json) -> Vec<Table> {
    let d = arr(j, "/differences");
    if d.is_empty() {
        return Vec::new();
    }
    let mut t = Table::new("Numerical against analytical model over the reachable grid")
        .col("quantity", "")
        .col("models", "")
        .col("unit", "")
        .col("smallest difference", "")
        .col("largest difference", "")
        .col("largest |difference|", "")
        .col("at L1ex", "m")
        .col("at L2ex", "m")
        .col("poses compared", "");
    for x in d {
        // Forces in the JSON are in N: shown in kN, as on every page.
        let (unit, label) = match s(x, "/unit") {
            "N" => (Unit::KN, "kN"),
            "deg" => (Unit::Deg, "deg"),
            _ => (Unit::One, s(x, "/unit")),
        };
        let g = |k: &str| Cell::opt(f(x, &format!("/{k}")), unit, Digits::Sig(2));
        t.push(vec![
            Cell::text(s(x, "/quantity")),
            Cell::text(s(x, "/models")),
            Cell::text(label),
            g("min"),
            g("max"),
            g("max_abs"),
            Cell::opt(f(x, "/at_l1ex_m"), Unit::M, M3),
            Cell::opt(f(x, "/at_l2ex_m"), Unit::M, M3),
            Cell::opt(f(x, "/points"), Unit::One, Digits::Decimals(0)),
        ]);
    }
    vec![t.with_note(
        "Differences numerical - analytical; the rows without minor masses compare the same physics by two methods (a difference near 1e-13 is rounding); the rows with minor masses show what the link and cylinder masses add. Forces in kN as the quantity says (total or per cylinder).",
    )]
}
