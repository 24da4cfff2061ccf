//! The outputs of compare-models ([`Comparison`]): the JSON summary (its struct), the
//! summary for a person (text) and differences.csv. `loadercal compare-models` writes
//! them beside the figures and the curves' CSVs; nothing here reads or writes a file.

use std::path::PathBuf;

use crate::analysis::compare::{Comparison, Difference};
use crate::machine::Machine;

/// The summary as printed in JSON.
#[derive(Debug, serde::Serialize)]
pub struct Out<'a> {
    machine: &'a str,
    n: usize,
    l2ex_fixed_m: f64,
    l1ex_fixed_m: &'a [f64],
    /// Grid points where one model calls the pose reachable and the other does not.
    reach_disagreements: usize,
    files: Vec<String>,
    differences: Vec<Difference>,
}

impl<'a> Out<'a> {
    /// The summary of a comparison on `m` and the files written.
    pub fn new(m: &'a Machine, c: &'a Comparison, files: &[PathBuf]) -> Out<'a> {
        Out {
            machine: &m.name,
            n: c.plan.n,
            l2ex_fixed_m: c.plan.l2ex_fixed,
            l1ex_fixed_m: &c.plan.l1ex_fixed,
            reach_disagreements: c.bucket.reach_disagreements,
            files: files.iter().map(|f| f.display().to_string()).collect(),
            differences: c.differences(),
        }
    }
}

/// differences.csv: one row per quantity and model pair.
pub fn differences_csv(d: &[Difference]) -> String {
    let mut s =
        String::from("quantity,models,unit,min,max,max_abs,at l1ex [m],at l2ex [m],points\n");
    for r in d {
        let f = |v: f64| {
            if v.is_finite() {
                v.to_string()
            } else {
                String::new()
            }
        };
        s += &format!(
            "{},{},{},{},{},{},{},{},{}\n",
            r.quantity,
            r.models,
            r.unit,
            f(r.min),
            f(r.max),
            f(r.max_abs),
            f(r.at_l1ex_m),
            f(r.at_l2ex_m),
            r.points
        );
    }
    s
}

/// The summary for a person: the grid, the largest differences, the files.
pub fn text(m: &Machine, c: &Comparison, files: &[PathBuf]) -> String {
    let mut s = format!("machine: {}\n", m.name);
    s += &format!(
        "grid: {n} points per stroke ({n} x {n} for the surfaces); reachability disagreements: {}\n",
        c.bucket.reach_disagreements,
        n = c.plan.n
    );
    s += "largest differences (no external load):\n";
    s += &format!(
        "{:<38} {:<42} {:>13} {:>13} {:>13}  at L1ex, L2ex [m]\n",
        "quantity", "models", "min", "max", "max |diff|"
    );
    for r in c.differences() {
        let at = if r.at_l2ex_m.is_finite() {
            format!("{:.4}, {:.4}", r.at_l1ex_m, r.at_l2ex_m)
        } else {
            format!("{:.4}, -", r.at_l1ex_m)
        };
        s += &format!(
            "{:<38} {:<42} {:>13} {:>13} {:>13}  {at}\n",
            format!("{} [{}]", r.quantity, r.unit),
            r.models,
            sig(r.min),
            sig(r.max),
            sig(r.max_abs)
        );
    }
    s += "files:\n";
    for f in files {
        s += &format!("  {}\n", f.display());
    }
    s
}

/// A number in a table: fixed point for ordinary magnitudes, exponent for round-off.
fn sig(v: f64) -> String {
    if !v.is_finite() {
        "-".into()
    } else if v == 0.0 || (1e-2..1e7).contains(&v.abs()) {
        format!("{v:.3}")
    } else {
        format!("{v:.3e}")
    }
}
