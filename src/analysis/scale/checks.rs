//! The table checks itself (docs/model.md §13): every value it gives twice, and every
//! result it publishes, is recomputed from the readings and the conventions, and each
//! disagreement beyond the rounding of the values as written (half a unit of the last
//! digit of each) is flagged: the cell (row and column), its value, what it would be,
//! and a likely cause where one fits (another pound or g, another unit, the error in
//! % of full scale or with the other sign). Plausibility flags too: a reading at or
//! below zero or below the empty machine's, a second empty row, an estimator calling
//! the empty row loaded. Masses in kg inside; messages in the cell's unit.

use super::evaluate::{Estimate, Inputs, RowResult};
use super::{Conventions, Published, ScaleSettings, Value, fmt_num, is_empty_name};
use crate::units::Unit;

/// Flags every further column of a quantity (`alts`) that disagrees with the first
/// one converted into its unit, saying what it would be (and whether a common other
/// convention explains the difference).
fn check_alts(conv: &Conventions, first: &Value, alts: &[Value], flags: &mut Vec<String>) {
    for alt in alts {
        let convert = |c: &Conventions| c.from_kg(c.to_kg(first.value, first.unit), alt.unit);
        let want = convert(conv);
        // Both values are rounded as written: half a last digit of each.
        let first_rounding = conv
            .from_kg(conv.to_kg(first.rounding(), first.unit), alt.unit)
            .abs();
        let tol = alt.rounding() + first_rounding + 1e-9 * want.abs().max(1.0);
        if (want - alt.value).abs() <= tol {
            continue;
        }
        let shown = alt.decimals.or(Some(2));
        let mut msg = format!(
            "{} (`{}`): {} disagrees with `{}` {}: it would be {} {} ({} kg/lb, g {} m/s^2)",
            alt.at,
            alt.column,
            fmt_num(alt.value, alt.decimals),
            first.column,
            fmt_num(first.value, first.decimals),
            fmt_num(want, shown),
            alt.unit,
            conv.kg_per_lb,
            conv.g
        );
        for (kpl, g, what) in [
            (0.453_592_37, conv.g, "the exact pound, 0.45359237 kg/lb"),
            (0.4536, conv.g, "the thesis's pound, 0.4536 kg/lb"),
            (conv.kg_per_lb, 9.806_65, "standard gravity, 9.80665 m/s^2"),
            (
                0.453_592_37,
                9.806_65,
                "the exact pound and standard gravity",
            ),
        ] {
            let c2 = Conventions { kg_per_lb: kpl, g };
            if c2 != *conv && (convert(&c2) - alt.value).abs() <= tol {
                msg += &format!("; it agrees with {what}");
                break;
            }
        }
        // A value off by a factor of a unit conversion was probably written in the wrong unit.
        for u in [Unit::Lb, Unit::Kg, Unit::N, Unit::KN] {
            if u != alt.unit {
                let other = conv.from_kg(conv.to_kg(first.value, first.unit), u);
                if (other - alt.value).abs() <= tol.max(1e-3 * other.abs()) {
                    msg +=
                        &format!("; it matches the reading in {u}, so it may be in the wrong unit");
                    break;
                }
            }
        }
        flags.push(msg);
    }
}

/// Rounding of a reading as written, in kg.
fn rounding_kg(conv: &Conventions, v: &Value) -> f64 {
    conv.to_kg(v.rounding(), v.unit).abs()
}

/// What a published value is recomputed against, all in kg.
struct Truth {
    /// Scale payload and its rounding (reading's + tare's as written).
    s: f64,
    s_round: f64,
    full: f64,
    /// The estimator's value and its rounding (or the log's u times the sigmas).
    e: Option<(f64, f64)>,
    /// The estimator's own empty-row value (for the tared hint).
    e0: Option<f64>,
}

fn disagreement(
    p: &Published,
    want: f64,
    tol: f64,
    unit: &str,
    hints: &[(f64, &str)],
) -> Option<String> {
    let tol = tol + p.rounding() + 1e-9 * want.abs().max(1.0);
    if (want - p.value).abs() <= tol {
        return None;
    }
    let mut msg = format!(
        "{} (`{}`): {} disagrees with the table's readings: it would be {}{unit}",
        p.at,
        p.column,
        fmt_num(p.value, p.decimals),
        fmt_num(want, p.decimals.or(Some(2)))
    );
    if let Some((_, what)) = hints.iter().find(|(v, _)| (v - p.value).abs() <= tol) {
        msg += &format!("; it matches {what}");
    }
    Some(msg)
}

/// Recomputes one published value.
fn check_published(conv: &Conventions, p: &Published, t: &Truth, is_tare: bool) -> Option<String> {
    let in_unit = |kg: f64, u: Unit| conv.from_kg(kg, u);
    if p.of == "scale" {
        let u = p.unit?;
        return disagreement(
            p,
            in_unit(t.s, u),
            in_unit(t.s_round, u).abs(),
            &format!(" {u}"),
            &[],
        );
    }
    let (e, e_round) = t.e?;
    let err = e - t.s;
    match p.unit {
        Some(u) => {
            let tol = in_unit(e_round + t.s_round, u).abs();
            let hints = [(
                -in_unit(err, u),
                "the error with the other sign (scale - estimate)",
            )];
            disagreement(p, in_unit(err, u), tol, &format!(" {u}"), &hints)
        }
        None if is_tare || t.s <= 0.0 => None,
        None => {
            let s = t.s;
            let tol = 100.0 * (e_round + t.s_round) / s + 100.0 * e.abs() * t.s_round / (s * s);
            let mut hints = vec![
                (
                    100.0 * err / t.full,
                    "the error in % of full scale (the largest payload)".to_string(),
                ),
                (
                    -100.0 * err / s,
                    "the error with the other sign (scale - estimate)".to_string(),
                ),
            ];
            if e != 0.0 {
                hints.push((
                    100.0 * err / e,
                    "the error in % of the estimate, not of the scale reading".to_string(),
                ));
            }
            if let Some(e0) = t.e0 {
                hints.push((
                    100.0 * (e - e0 - s) / s,
                    "the empty-tared error".to_string(),
                ));
            }
            let hints: Vec<(f64, &str)> = hints.iter().map(|(v, w)| (*v, w.as_str())).collect();
            disagreement(p, 100.0 * err / s, tol, " %", &hints)
        }
    }
}

/// The flags of an estimator's values on one row.
fn estimator_flags(
    x: &Inputs,
    i: usize,
    name: &str,
    e: Estimate,
    settings: &ScaleSettings,
    flags: &mut Vec<String>,
) {
    let r = &x.t.rows[i];
    let conv = &x.conv;
    let values = r.estimates.get(name).map(|v| v.as_slice()).unwrap_or(&[]);
    let (kg, ue, from) = e;
    if from == "log" {
        // A model value in the table is checked against the log's estimate.
        for v in values {
            let want = conv.from_kg(kg, v.unit);
            let u = conv.from_kg(ue.unwrap_or(0.0), v.unit);
            if (want - v.value).abs()
                > settings.disagree_sigmas * u + v.rounding() + 1e-9 * want.abs().max(1.0)
            {
                flags.push(format!(
                    "{} (`{}`): {} disagrees with the estimate from the log {}: it would be {} {} (+- {} {})",
                    v.at,
                    v.column,
                    fmt_num(v.value, v.decimals),
                    r.log.as_deref().unwrap_or(""),
                    fmt_num(want, v.decimals.or(Some(2))),
                    v.unit,
                    fmt_num(u, v.decimals.or(Some(2))),
                    v.unit
                ));
            }
        }
    } else if let Some(first) = values.first() {
        check_alts(conv, first, &values[1..], flags);
    }
}

/// Flags every row of `rows` (see the module doc).
pub(crate) fn flag_rows(x: &Inputs, tare: usize, settings: &ScaleSettings, rows: &mut [RowResult]) {
    let t = x.t;
    let conv = &x.conv;
    let full = rows.iter().map(|r| r.scale_payload_kg).fold(0.0, f64::max);
    let tare_round = rounding_kg(conv, &t.rows[tare].scale[0]);
    for (i, (r, out)) in t.rows.iter().zip(rows.iter_mut()).enumerate() {
        let flags = &mut out.flags;
        let s = out.scale_payload_kg;
        check_alts(conv, &r.scale[0], &r.scale[1..], flags);
        plausibility(x, i, tare, s, full, flags);
        for name in &t.estimators {
            let Some(e) = x.estimate(i, name) else {
                continue;
            };
            estimator_flags(x, i, name, e, settings, flags);
            if i != tare && e.0 < 0.0 {
                flags.push(format!(
                    "{name} payload {:.0} kg is negative: a load in the bucket weighs down",
                    e.0
                ));
            }
            if i == tare && e.0.abs() > settings.empty_fraction * full {
                flags.push(format!(
                    "{name} says {:.0} kg on the empty row, {:.0} % of the largest scale payload",
                    e.0,
                    100.0 * e.0.abs() / full
                ));
            }
        }
        let s_round = if i == tare {
            0.0
        } else {
            rounding_kg(conv, &r.scale[0]) + tare_round
        };
        for p in &r.published {
            let e = (p.of != "scale").then(|| x.estimate(i, &p.of)).flatten();
            let e_round = |e: Estimate| match e.2 {
                "log" => settings.disagree_sigmas * e.1.unwrap_or(0.0),
                _ => r
                    .estimates
                    .get(&p.of)
                    .and_then(|v| v.first())
                    .map(|v| rounding_kg(conv, v))
                    .unwrap_or(0.0),
            };
            let truth = Truth {
                s,
                s_round,
                full,
                e: e.map(|e| (e.0, e_round(e))),
                e0: x.estimate(tare, &p.of).map(|e| e.0),
            };
            match check_published(conv, p, &truth, i == tare) {
                Some(msg) => flags.push(msg),
                None if p.of != "scale" && e.is_none() => flags.push(format!(
                    "{} (`{}`): a published {} error without a {} value on the row: nothing to check it against",
                    p.at, p.column, p.of, p.of
                )),
                None => {}
            }
        }
    }
}

/// A reading at or below zero, below the empty machine's (with a unit that would
/// explain it), or a second empty row.
fn plausibility(x: &Inputs, i: usize, tare: usize, s: f64, full: f64, flags: &mut Vec<String>) {
    let t = x.t;
    let conv = &x.conv;
    let v = &t.rows[i].scale[0];
    if v.value <= 0.0 {
        flags.push(format!(
            "{} (`{}`): scale reading {} {} is not positive: the scale weighs the whole machine",
            v.at,
            v.column,
            fmt_num(v.value, v.decimals),
            v.unit
        ));
    }
    if i != tare && s < 0.0 {
        let mut msg = format!(
            "{} (`{}`): scale payload {s:.0} kg is negative: the reading is below the empty row's (\"{}\")",
            v.at, v.column, t.rows[tare].test
        );
        // A reading written in another unit than its column's?
        let tare_kg = x.reading_kg[tare];
        for u in [Unit::Lb, Unit::Kg, Unit::KN, Unit::N] {
            let p = conv.to_kg(v.value, u) - tare_kg;
            if u != v.unit && p >= 0.0 && p <= 1.5 * full {
                msg += &format!(
                    "; read as {u} ({} {u}) it would be a payload of {p:.0} kg",
                    fmt_num(v.value, v.decimals)
                );
                break;
            }
        }
        flags.push(msg);
    }
    if i != tare && is_empty_name(&t.rows[i].test) {
        flags.push(format!(
            "a second empty row: the tare is \"{}\" ({}); this one's payload {s:.0} kg shows the drift between the two",
            t.rows[tare].test, t.rows[tare].at
        ));
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::super::table::tests::grid;
    use super::super::{Conventions, ScaleResult, evaluate, parse};

    fn run(text: &str) -> ScaleResult {
        let t = parse(&grid(text)).unwrap();
        let st = crate::analysis::payload::Defaults::bundled().scale;
        evaluate(&t, &BTreeMap::new(), Conventions::default(), &st).unwrap()
    }

    #[test]
    fn impossible_values_are_flagged() {
        // "low" weighs less than the empty machine: its payload would be negative.
        let r = run("test,scale [lb],soa [lb]\nempty,35000,0\nlow,34900,-50\nfull,44900,9900\n");
        let f = r.rows[1].flags.join(" | ");
        assert!(f.contains("scale payload") && f.contains("negative"), "{f}");
        assert!(f.contains("soa payload") && f.contains("negative"), "{f}");
        assert!(r.rows[2].flags.is_empty());
        // 20000 written in a lb column for a machine of 35000 lb: as kg it is a payload
        // of 20000 - 35000 x 0.45359237 = 4124.27 kg.
        let r = run("test,scale [lb]\nempty,35000\nkg,20000\nfull,44900\n");
        let f = r.rows[1].flags.join(" | ");
        assert!(
            f.contains("row 3, column 2")
                && f.contains("read as kg (20000 kg) it would be a payload of 4124 kg"),
            "{f}"
        );
    }

    #[test]
    fn published_values_within_their_rounding_pass_and_others_say_what_they_would_be() {
        // empty 16000 kg, full 20000 kg: payload 4000 kg; soa 4040: +1.00 % of reading,
        // +40 kg; written 1.0 (rounding 0.05 %) passes, 1.2 fails and would be 1.00.
        let r = run(
            "test,scale [kg],soa [kg],scale_payload [kg],soa_error [%],soa_error [kg]\nempty,16000,0,0,,0\nfull,20000,4040,4000,1.0,40\n",
        );
        assert!(r.rows.iter().all(|x| x.flags.is_empty()), "{:?}", r.rows);
        let r =
            run("test,scale [kg],soa [kg],soa_error [%]\nempty,16000,0,\nfull,20000,4040,1.2\n");
        let f = r.rows[1].flags.join(" | ");
        assert!(
            f.contains("row 3, column 4 (`soa_error [%]`): 1.2 disagrees")
                && f.contains("it would be 1.0 %"),
            "{f}"
        );
        // -1.00 is the error with the other sign.
        let r =
            run("test,scale [kg],soa [kg],soa_error [%]\nempty,16000,0,\nfull,20000,4040,-1.00\n");
        assert!(
            r.rows[1].flags[0].contains("other sign"),
            "{:?}",
            r.rows[1].flags
        );
    }
}
