//! The pile page's tables: the digging forces' peaks, the phases, the simulation.

use serde_json::Value as Json;

use super::{KG0, KN2, M3, f, facts, s};
use crate::format::{Digits, Unit};
use crate::table::{Cell, Table};

pub(super) fn tables(j: &Json) -> Vec<Table> {
    let mut out = Vec::new();
    let mut t = Table::new("Digging forces: peaks")
        .col("force", "")
        .col("peak", "kN")
        .col("at", "s");
    for (label, v, at) in [
        (
            "F1 penetration, Bekker",
            "f1_bekker_peak_n",
            "f1_bekker_peak_t_s",
        ),
        (
            "F1 penetration, empirical",
            "f1_empirical_peak_n",
            "f1_empirical_peak_t_s",
        ),
        (
            "F4 friction of the material on the floor",
            "f4_peak_n",
            "f4_peak_t_s",
        ),
        (
            "F5 passive earth pressure ahead of the bucket",
            "f5_peak_n",
            "f5_peak_t_s",
        ),
        ("F3 payload weight, at the end", "f3_final_n", "exit_t_s"),
    ] {
        if f(j, &format!("/{v}")).is_none() {
            continue;
        }
        t.push(vec![
            Cell::text(label),
            Cell::opt(f(j, &format!("/{v}")), Unit::KN, KN2),
            Cell::opt(f(j, &format!("/{at}")), Unit::S, Digits::Decimals(3)),
        ]);
    }
    if !t.rows.is_empty() {
        out.push(t.with_note(
            "Magnitudes of the forces the pile puts on the bucket (docs/model.md §15), over the bucket's whole width; F1 empirical is scaled so that its peak equals Bekker's; F4 acts while the material slides on the floor (edge in the pile and moving), so it ends with a step when the edge leaves the pile at the end of the rollback.",
        ));
    }
    if let Some(Json::Object(ph)) = j.get("phases") {
        let mut p = Table::new("Phases of the dig")
            .col("phase", "")
            .col("from", "s")
            .col("to", "s");
        for (k, v) in ph {
            p.push(vec![
                Cell::text(k.clone()),
                Cell::opt(f(v, "/start_s"), Unit::S, Digits::Decimals(3)),
                Cell::opt(f(v, "/end_s"), Unit::S, Digits::Decimals(3)),
            ]);
        }
        out.push(p);
    }
    out.extend(facts(
        "The simulation",
        vec![
            (
                "duration [s]".into(),
                Cell::opt(f(j, "/duration_s"), Unit::S, Digits::Decimals(3)),
            ),
            (
                "largest sinkage depth H (pile surface above the edge) [m]".into(),
                Cell::opt(f(j, "/h_max_m"), Unit::M, M3),
            ),
            (
                "passive earth pressure coefficient K_p".into(),
                Cell::opt(f(j, "/k_p"), Unit::One, Digits::Sig(4)),
            ),
            (
                "area between the pile surface and the edge path [m^2]".into(),
                Cell::opt(f(j, "/area_m2"), Unit::One, Digits::Sig(4)),
            ),
            (
                "payload volume [m^3]".into(),
                Cell::opt(f(j, "/volume_m3"), Unit::One, Digits::Sig(4)),
            ),
            (
                "payload mass at the end [kg]".into(),
                Cell::opt(f(j, "/mass_final_kg"), Unit::Kg, KG0),
            ),
            (
                "payload check |F3 - rho g V| / (rho g V)".into(),
                Cell::opt(f(j, "/payload_check_rel_diff"), Unit::One, Digits::Sig(2)),
            ),
            ("parameters".into(), Cell::text(s(j, "/params"))),
            ("edge path".into(), Cell::text(s(j, "/trajectory"))),
        ],
    ));
    out
}
