//! A step's JSON (its stdout, kept verbatim in `json/`) as labelled tables for its
//! page: every key's unit comes from its suffix (`_n` newtons, shown in kN; `_kg`,
//! `_m`, `_s`, `_deg`, `_bar`, `_pct`, `_v`, `_kg_m`), its label from the rest
//! (`payload_u_kg` reads `payload u [kg]`). Scalars are grouped by the object that
//! holds them, one small table each; an array of objects is one table with a column
//! per scalar key, and each nested object column (e.g. a cycle's uncertainty
//! budget) becomes its own small table in a `<details>` element below it. A number
//! with a sibling uncertainty (`x_kg` beside `x_u_kg`) is shown to the digits that
//! uncertainty supports, others to 4 significant digits. Tables go through
//! [`crate::table`], so the page's numbers are the JSON's, rounded for reading.

use serde_json::{Map, Value as Json};

use crate::format::{Digits, Unit};
use crate::table::{Cell, Table, esc};

/// One table of a page, and the details element it sits in (None: shown open).
#[derive(Debug, Clone)]
pub struct Part {
    pub table: Table,
    pub details: Option<String>,
}

/// Largest number of rows shown of one JSON array (the rest is in report.json).
const MAX_ROWS: usize = 200;

/// Unit suffixes, longest first: (suffix, display unit).
const SUFFIXES: [(&str, Unit); 9] = [
    ("_kg_m", Unit::KgM),
    ("_pct", Unit::Pct),
    ("_deg", Unit::Deg),
    ("_bar", Unit::Bar),
    ("_kg", Unit::Kg),
    ("_n", Unit::KN),
    ("_m", Unit::M),
    ("_s", Unit::S),
    ("_v", Unit::V),
];

/// A key's label (underscores as spaces, the unit suffix off), its unit and its base
/// (the key without the suffix).
pub fn label_of(key: &str) -> (String, Unit, &str) {
    for (suffix, unit) in SUFFIXES {
        // "_per_s" is a rate ("max_extension_rate_m_per_s"): no unit suffix here.
        if let Some(base) = key.strip_suffix(suffix)
            && !base.is_empty()
            && !base.ends_with("_per")
        {
            return (base.replace('_', " "), unit, base);
        }
    }
    (key.replace('_', " "), Unit::One, key)
}

/// The unit's column label ("kN" for newtons).
fn unit_label(u: Unit) -> &'static str {
    u.label()
}

/// The uncertainty beside `key` in `obj`: `<base>_u<suffix>` (`payload_u_kg`).
fn sibling_u(obj: &Map<String, Json>, key: &str) -> Option<f64> {
    let (_, _, base) = label_of(key);
    let suffix = &key[base.len()..];
    obj.get(&format!("{base}_u{suffix}"))
        .and_then(Json::as_f64)
        .filter(|u| u.is_finite() && *u > 0.0)
}

fn text_of(v: &Json) -> String {
    match v {
        Json::Null => "–".into(),
        Json::Bool(b) => if *b { "yes" } else { "no" }.into(),
        Json::String(s) => s.clone(),
        Json::Number(n) => n.to_string(),
        Json::Array(a) if a.is_empty() => "none".into(),
        Json::Array(a) if a.len() <= 12 && a.iter().all(|x| !x.is_object() && !x.is_array()) => {
            a.iter().map(short).collect::<Vec<_>>().join(", ")
        }
        Json::Array(a) => format!("[{} values: report.json]", a.len()),
        Json::Object(m) => m
            .iter()
            .map(|(k, v)| format!("{}: {}", k.replace('_', " "), short(v)))
            .collect::<Vec<_>>()
            .join("; "),
    }
}

fn short(v: &Json) -> String {
    match v {
        Json::Number(n) if n.is_f64() => crate::format::sig(n.as_f64().unwrap_or(f64::NAN), 4),
        Json::Object(_) | Json::Array(_) => "…".into(),
        other => text_of(other),
    }
}

/// One value as a cell, in `unit`, to the digits `u` supports.
fn value_cell(v: &Json, unit: Unit, u: Option<f64>) -> Cell {
    match v {
        Json::Number(n) if n.is_f64() => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            match u {
                Some(u) => Cell::num(x, unit, Digits::Uncertainty(u)),
                None => Cell::num(x, unit, Digits::Sig(4)),
            }
        }
        Json::Number(n) => match n.as_f64() {
            Some(x) if unit != Unit::One => Cell::num(x, unit, Digits::Sig(4)),
            _ => Cell::text(n.to_string()),
        },
        Json::Null => Cell::Blank,
        other => Cell::text(text_of(other)),
    }
}

fn title_of(path: &[&str]) -> String {
    if path.is_empty() {
        "Results".into()
    } else {
        path.iter()
            .map(|p| p.replace('_', " "))
            .collect::<Vec<_>>()
            .join(" · ")
    }
}

fn is_table(v: &Json) -> bool {
    matches!(v, Json::Array(a) if !a.is_empty() && a.iter().all(|x| x.is_object()))
}

fn is_matrix(v: &Json) -> bool {
    matches!(v, Json::Array(a) if !a.is_empty() && a.iter().all(|x| x.is_array()))
}

/// The scalars of `obj` as one table, then its objects and arrays, recursively.
fn object(path: &mut Vec<String>, obj: &Map<String, Json>, out: &mut Vec<Part>) {
    let p: Vec<&str> = path.iter().map(String::as_str).collect();
    let mut t = Table::new(title_of(&p))
        .col("quantity", "")
        .col("value", "")
        .col("unit", "");
    for (k, v) in obj {
        if v.is_object() || is_table(v) || is_matrix(v) {
            continue;
        }
        let (label, unit, _) = label_of(k);
        t.push(vec![
            Cell::text(label),
            value_cell(v, unit, sibling_u(obj, k)),
            Cell::text(unit_label(unit)),
        ]);
    }
    if !t.rows.is_empty() {
        out.push(Part {
            table: t,
            details: None,
        });
    }
    for (k, v) in obj {
        path.push(k.clone());
        match v {
            Json::Object(m) => object(path, m, out),
            Json::Array(a) if is_table(v) => array(path, a, out),
            Json::Array(a) if is_matrix(v) => matrix(path, a, out),
            _ => {}
        }
        path.pop();
    }
}

/// A matrix (e.g. correlations) without headers.
fn matrix(path: &[String], a: &[Json], out: &mut Vec<Part>) {
    let p: Vec<&str> = path.iter().map(String::as_str).collect();
    let n = a
        .iter()
        .filter_map(Json::as_array)
        .map(Vec::len)
        .max()
        .unwrap_or(0);
    let mut t = Table::new(title_of(&p));
    for j in 0..n {
        t = t.col(format!("{}", j + 1), "");
    }
    for row in a.iter().take(MAX_ROWS).filter_map(Json::as_array) {
        let mut cells: Vec<Cell> = row.iter().map(|x| value_cell(x, Unit::One, None)).collect();
        cells.resize(n, Cell::Blank);
        t.push(cells);
    }
    out.push(Part {
        table: t,
        details: None,
    });
}

/// An array of objects: scalar columns in one table, each object column its own
/// table (by row) in a details element.
fn array(path: &[String], a: &[Json], out: &mut Vec<Part>) {
    let p: Vec<&str> = path.iter().map(String::as_str).collect();
    let mut scalar: Vec<&str> = Vec::new();
    let mut nested: Vec<&str> = Vec::new();
    for x in a {
        for (k, v) in x.as_object().into_iter().flatten() {
            if scalar.contains(&k.as_str()) || nested.contains(&k.as_str()) {
                continue;
            }
            if v.is_object() || is_table(v) {
                nested.push(k);
            } else {
                scalar.push(k);
            }
        }
    }
    let mut t = Table::new(title_of(&p)).col("#", "");
    let units: Vec<Unit> = scalar.iter().map(|k| label_of(k).1).collect();
    for (k, u) in scalar.iter().zip(&units) {
        t = t.col(label_of(k).0, unit_label(*u));
    }
    for (i, x) in a.iter().take(MAX_ROWS).enumerate() {
        let m = x.as_object().cloned().unwrap_or_default();
        let mut cells = vec![Cell::count(i + 1)];
        for (k, u) in scalar.iter().zip(&units) {
            cells.push(
                m.get(*k)
                    .map_or(Cell::Blank, |v| value_cell(v, *u, sibling_u(&m, k))),
            );
        }
        t.push(cells);
    }
    if a.len() > MAX_ROWS {
        t.note = Some(format!("{} more rows in report.json.", a.len() - MAX_ROWS));
    }
    out.push(Part {
        table: t,
        details: None,
    });
    for k in nested {
        let summary = format!("{} of each row of {}", k.replace('_', " "), title_of(&p));
        for (i, x) in a.iter().take(MAX_ROWS).enumerate() {
            if let Some(Json::Object(m)) = x.get(k) {
                let mut path = path.to_vec();
                path.push(format!("{} {}", k, i + 1));
                let mut sub = Vec::new();
                object(&mut path, m, &mut sub);
                out.extend(sub.into_iter().map(|s| Part {
                    table: s.table,
                    details: Some(summary.clone()),
                }));
            }
        }
    }
}

/// The tables of one run's JSON.
pub fn parts(v: &Json) -> Vec<Part> {
    let mut out = Vec::new();
    match v {
        Json::Object(m) => object(&mut Vec::new(), m, &mut out),
        Json::Array(a) if is_table(v) => array(&[], a, &mut out),
        _ => {}
    }
    out
}

/// The parts as HTML, consecutive parts of one details element inside it.
pub fn to_html(parts: &[Part]) -> String {
    let mut out = String::new();
    let mut open: Option<&str> = None;
    for p in parts {
        if open != p.details.as_deref() {
            if open.is_some() {
                out.push_str("</details>\n");
            }
            if let Some(d) = &p.details {
                out.push_str(&format!("<details><summary>{}</summary>\n", esc(d)));
            }
            open = p.details.as_deref();
        }
        out.push_str(&p.table.to_html());
    }
    if open.is_some() {
        out.push_str("</details>\n");
    }
    out
}

/// The tables of one run's JSON as HTML.
pub fn json_tables(v: &Json) -> String {
    to_html(&parts(v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_give_labels_and_units() {
        assert_eq!(label_of("payload_u_kg").0, "payload u");
        assert_eq!(label_of("payload_u_kg").1, Unit::Kg);
        assert_eq!(label_of("fx_n").1, Unit::KN);
        assert_eq!(label_of("first_moment_kg_m").1, Unit::KgM);
        assert_eq!(label_of("samples").1, Unit::One);
        assert_eq!(label_of("max_rate_m_per_s").0, "max rate m per s");
    }

    #[test]
    fn a_cycle_table_has_units_its_uncertainty_digits_and_the_budget_apart() {
        let j = serde_json::json!({
            "cycles": [
                {"payload_kg": 1180.44, "payload_u_kg": 12.3, "fz_n": -11580.0,
                 "budget": {"noise_kg": 3.2, "friction_kg": 11.0}}
            ]
        });
        let h = json_tables(&j);
        assert!(
            h.contains("<th>payload <span class=\"unit\">[kg]</span></th>"),
            "{h}"
        );
        assert!(
            h.contains("<th>fz <span class=\"unit\">[kN]</span></th>"),
            "{h}"
        );
        // 1180.44 kg with u = 12.3 kg: "1180"; -11580 N: "-11.58" kN.
        assert!(h.contains("<td class=\"num\">1180</td>"), "{h}");
        assert!(h.contains("<td class=\"num\">-11.58</td>"), "{h}");
        assert!(
            h.contains("<details><summary>budget of each row of cycles</summary>"),
            "{h}"
        );
        assert!(
            h.contains("<td>noise</td><td class=\"num\">3.200</td><td>kg</td>"),
            "{h}"
        );
    }
}
