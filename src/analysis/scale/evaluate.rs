//! The per-row results of a scale table: the tare row, each row's scale payload with
//! its standard uncertainty (the scale's accuracy a limit, rectangular: a / sqrt(3)
//! per reading, reading and tare in quadrature), and each estimator's raw and
//! empty-tared errors (kg, % of the reading, % of the largest scale payload).
//! docs/model.md §13. Masses in kg.

use std::collections::BTreeMap;

use anyhow::bail;
use serde::Serialize;
use serde::ser::{SerializeMap, Serializer};

use super::stats::{self, Comparison, EstimatorSummary, LevelStats};
use super::{Conventions, LogEstimate, ScaleSettings, Table, checks, is_empty_name};

/// One estimator's result on one row (kg; % of the reading or of full scale).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimatorResult {
    /// The payload it gave.
    pub payload_kg: f64,
    /// Its standard uncertainty (k = 1), where known (estimates from logs).
    pub u_kg: Option<f64>,
    /// `table` or `log`.
    pub from: &'static str,
    /// Raw error: estimate - scale payload.
    pub error_kg: f64,
    /// Its standard uncertainty: the scale payload's and the estimate's in quadrature.
    pub error_u_kg: Option<f64>,
    /// % of the scale payload; None for the empty row.
    pub error_pct: Option<f64>,
    pub error_pct_u: Option<f64>,
    /// % of the largest scale payload.
    pub error_pct_full: f64,
    pub error_pct_full_u: Option<f64>,
    /// Empty-tared: the estimate minus its own reading on the empty row (None when it
    /// has none there), and that minus the scale payload.
    pub tared_payload_kg: Option<f64>,
    pub tared_error_kg: Option<f64>,
    pub tared_error_u_kg: Option<f64>,
    pub tared_error_pct: Option<f64>,
}

impl EstimatorResult {
    /// The numbers, by key (JSON: `<estimator>_<key>`).
    fn numbers(&self) -> [(&'static str, Option<f64>); 12] {
        [
            ("payload_kg", Some(self.payload_kg)),
            ("u_kg", self.u_kg),
            ("error_kg", Some(self.error_kg)),
            ("error_u_kg", self.error_u_kg),
            ("error_pct", self.error_pct),
            ("error_pct_u", self.error_pct_u),
            ("error_pct_full", Some(self.error_pct_full)),
            ("error_pct_full_u", self.error_pct_full_u),
            ("tared_payload_kg", self.tared_payload_kg),
            ("tared_error_kg", self.tared_error_kg),
            ("tared_error_u_kg", self.tared_error_u_kg),
            ("tared_error_pct", self.tared_error_pct),
        ]
    }
}

/// One row's results. In JSON one flat object: the row's keys, then each
/// estimator's as `<estimator>_<key>` (`soa_error_pct`, `model_payload_kg`, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct RowResult {
    pub test: String,
    pub level: String,
    pub at: String,
    /// The scale reading as written (its first scale column) and its unit.
    pub scale_reading: f64,
    pub scale_unit: String,
    pub scale_reading_kg: f64,
    /// The scale's accuracy limit (+-) for this reading, where stated.
    pub scale_accuracy_kg: Option<f64>,
    /// Reading - tare reading; 0 for the tare row.
    pub scale_payload_kg: f64,
    /// sqrt(u_reading^2 + u_tare^2), u = limit / sqrt(3); 0 for the tare row; None
    /// without an accuracy.
    pub scale_payload_u_kg: Option<f64>,
    pub is_tare: bool,
    pub estimates: BTreeMap<String, EstimatorResult>,
    /// Every self-check that failed, naming the cell and what it would be.
    pub flags: Vec<String>,
}

impl Serialize for RowResult {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("test", &self.test)?;
        m.serialize_entry("level", &self.level)?;
        m.serialize_entry("at", &self.at)?;
        m.serialize_entry("is_tare", &self.is_tare)?;
        m.serialize_entry("scale_reading", &self.scale_reading)?;
        m.serialize_entry("scale_unit", &self.scale_unit)?;
        m.serialize_entry("scale_reading_kg", &self.scale_reading_kg)?;
        m.serialize_entry("scale_accuracy_kg", &self.scale_accuracy_kg)?;
        m.serialize_entry("scale_payload_kg", &self.scale_payload_kg)?;
        m.serialize_entry("scale_payload_u_kg", &self.scale_payload_u_kg)?;
        for (name, e) in &self.estimates {
            m.serialize_entry(&format!("{name}_from"), e.from)?;
            for (k, v) in e.numbers() {
                m.serialize_entry(&format!("{name}_{k}"), &v)?;
            }
        }
        m.serialize_entry("flags", &self.flags)?;
        m.end()
    }
}

/// The summary of a scale test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub tare_test: String,
    /// How the tare row was chosen: `named empty` or `lightest scale reading`.
    pub tare_rule: String,
    pub tare_reading_kg: f64,
    /// The largest scale payload: the "full scale" of the `_error_pct_full` values.
    pub full_scale_payload_kg: f64,
    pub conventions: Conventions,
    /// How the scale's accuracy enters: a limit with a rectangular distribution.
    pub scale_accuracy_distribution: &'static str,
    /// Coverage factor of every uncertainty (`_u_`) value.
    pub coverage_k: f64,
    pub estimators: Vec<EstimatorSummary>,
    /// Levels weighed more than once.
    pub levels: Vec<LevelStats>,
    /// Every pair of estimators: their differences and whether they are resolvable.
    pub comparisons: Vec<Comparison>,
    /// Rows with at least one flag.
    pub flagged_rows: usize,
}

/// Results of a scale test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScaleResult {
    pub estimators: Vec<String>,
    pub rows: Vec<RowResult>,
    pub summary: Summary,
}

/// An estimator's value on a row: payload (kg), its u, where it came from.
pub(crate) type Estimate = (f64, Option<f64>, &'static str);

/// The readings and estimates in kg, before the tare.
pub(crate) struct Inputs<'a> {
    pub t: &'a Table,
    pub conv: Conventions,
    pub reading_kg: Vec<f64>,
    /// u of each reading: the accuracy limit / sqrt(3).
    pub reading_u_kg: Vec<Option<f64>>,
    logs: &'a BTreeMap<usize, LogEstimate>,
}

impl Inputs<'_> {
    /// The estimator's value on row i (the log's estimate wins over a model cell).
    pub fn estimate(&self, i: usize, name: &str) -> Option<Estimate> {
        if name == "model"
            && let Some(l) = self.logs.get(&i)
        {
            return Some((l.kg, Some(l.u_kg), "log"));
        }
        self.t.rows[i]
            .estimates
            .get(name)
            .and_then(|v| v.first())
            .map(|v| (self.conv.to_kg(v.value, v.unit), None, "table"))
    }
}

/// The tare row and the rule that chose it; refuses a table whose lightest row is loaded.
fn tare_of(x: &Inputs, settings: &ScaleSettings) -> anyhow::Result<(usize, &'static str)> {
    let t = x.t;
    let src = &t.source;
    if t.rows.len() < 2 {
        bail!(
            "{src}: one row only (\"{}\"): a scale test needs the empty-bucket weighing and at least one loaded one, since the scale weighs the whole machine and the payload is the difference",
            t.rows[0].test
        );
    }
    if let Some(i) = (0..t.rows.len()).find(|&i| is_empty_name(&t.rows[i].test)) {
        return Ok((i, "named empty"));
    }
    let tare = (0..t.rows.len())
        .min_by(|&a, &b| x.reading_kg[a].total_cmp(&x.reading_kg[b]))
        .unwrap_or(0);
    // The lightest row is the empty row only if the estimators do not call it loaded.
    let mut loaded = Vec::new();
    let mut checked = 0;
    for name in &t.estimators {
        let Some((v, _, _)) = x.estimate(tare, name) else {
            continue;
        };
        let max = (0..t.rows.len())
            .filter_map(|i| x.estimate(i, name))
            .map(|e| e.0)
            .fold(f64::NEG_INFINITY, f64::max);
        checked += 1;
        if max > 0.0 && v > settings.empty_fraction * max {
            loaded.push(format!(
                "{name} says {v:.0} kg ({:.0} % of its largest, {max:.0} kg)",
                100.0 * v / max
            ));
        }
    }
    if checked > 0 && loaded.len() == checked {
        bail!(
            "{src}: no empty row: no test is named \"empty\" and the lightest row, \"{}\" ({}), carries a load: {}; add the empty-bucket weighing (the scale weighs the whole machine, so the payload is the difference from it) or name the empty row \"empty\"",
            t.rows[tare].test,
            t.rows[tare].at,
            loaded.join(", ")
        );
    }
    if checked == 0 {
        bail!(
            "{src}: no empty row: no test is named \"empty\" and no estimator value on the lightest row, \"{}\" ({}), confirms it is empty; name the empty-bucket weighing \"empty\"",
            t.rows[tare].test,
            t.rows[tare].at
        );
    }
    Ok((tare, "lightest scale reading"))
}

fn quad(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (None, None) => None,
        _ => Some(a.unwrap_or(0.0).hypot(b.unwrap_or(0.0))),
    }
}

/// One estimator's errors on a row with scale payload s (u `us`), given its reading
/// on the tare row.
fn estimator_result(
    e: Estimate,
    s: f64,
    us: Option<f64>,
    full: f64,
    is_tare: bool,
    at_tare: Option<Estimate>,
) -> EstimatorResult {
    let (v, ue, from) = e;
    let err = v - s;
    let err_u = quad(us, ue);
    let (pct, pct_u) = if is_tare || s <= 0.0 {
        (None, None)
    } else {
        // d/dS (E - S)/S = -E / S^2; d/dE = 1/S.
        let u =
            err_u.map(|_| 100.0 * (ue.unwrap_or(0.0) / s).hypot(v * us.unwrap_or(0.0) / (s * s)));
        (Some(100.0 * err / s), u)
    };
    let tared = at_tare.map(|(v0, u0, _)| (v - v0, if is_tare { None } else { u0 }));
    let tared_err = tared.map(|(p, _)| p - s);
    EstimatorResult {
        payload_kg: v,
        u_kg: ue,
        from,
        error_kg: err,
        error_u_kg: err_u,
        error_pct: pct,
        error_pct_u: pct_u,
        error_pct_full: 100.0 * err / full,
        error_pct_full_u: err_u.map(|u| 100.0 * u / full),
        tared_payload_kg: tared.map(|t| t.0),
        tared_error_kg: tared_err,
        tared_error_u_kg: tared.and_then(
            |(_, u0)| {
                if is_tare { Some(0.0) } else { quad(err_u, u0) }
            },
        ),
        tared_error_pct: tared_err
            .filter(|_| !is_tare && s > 0.0)
            .map(|e| 100.0 * e / s),
    }
}

/// Evaluates a parsed table. `logs` holds the payload estimated from a row's log (by row index).
pub fn evaluate(
    t: &Table,
    logs: &BTreeMap<usize, LogEstimate>,
    conv: Conventions,
    settings: &ScaleSettings,
) -> anyhow::Result<ScaleResult> {
    let src = &t.source;
    if !(conv.kg_per_lb.is_finite() && conv.kg_per_lb > 0.0 && conv.g.is_finite() && conv.g > 0.0) {
        bail!(
            "--kg-per-lb {} and --g {} must be positive numbers",
            conv.kg_per_lb,
            conv.g
        );
    }
    let to_kg = |v: &super::Value| conv.to_kg(v.value, v.unit);
    let x = Inputs {
        t,
        conv,
        reading_kg: t.rows.iter().map(|r| to_kg(&r.scale[0])).collect(),
        reading_u_kg: t
            .rows
            .iter()
            .map(|r| r.accuracy.as_ref().map(|a| to_kg(a).abs() / 3f64.sqrt()))
            .collect(),
        logs,
    };
    let (tare, rule) = tare_of(&x, settings)?;
    let tare_kg = x.reading_kg[tare];
    let payload: Vec<f64> = x.reading_kg.iter().map(|r| r - tare_kg).collect();
    let full = payload.iter().copied().fold(0.0, f64::max);
    if full <= 0.0 {
        bail!(
            "{src}: no loaded row: every scale reading is at or below the tare row's (\"{}\", {:.0} kg)",
            t.rows[tare].test,
            tare_kg
        );
    }
    let mut rows = Vec::new();
    for (i, r) in t.rows.iter().enumerate() {
        let is_tare = i == tare;
        let us = if is_tare {
            Some(0.0)
        } else {
            x.reading_u_kg[i]
                .zip(x.reading_u_kg[tare])
                .map(|(a, b)| a.hypot(b))
        };
        let mut estimates = BTreeMap::new();
        for name in &t.estimators {
            if let Some(e) = x.estimate(i, name) {
                let at_tare = x.estimate(tare, name);
                estimates.insert(
                    name.clone(),
                    estimator_result(e, payload[i], us, full, is_tare, at_tare),
                );
            }
        }
        rows.push(RowResult {
            test: r.test.clone(),
            level: r.level.clone(),
            at: r.at.clone(),
            scale_reading: r.scale[0].value,
            scale_unit: r.scale[0].unit.to_string(),
            scale_reading_kg: x.reading_kg[i],
            scale_accuracy_kg: r.accuracy.as_ref().map(|a| to_kg(a).abs()),
            scale_payload_kg: payload[i],
            scale_payload_u_kg: us,
            is_tare,
            estimates,
            flags: Vec::new(),
        });
    }
    checks::flag_rows(&x, tare, settings, &mut rows);
    let summary = Summary {
        tare_test: t.rows[tare].test.clone(),
        tare_rule: rule.to_string(),
        tare_reading_kg: tare_kg,
        full_scale_payload_kg: full,
        conventions: conv,
        scale_accuracy_distribution: "rectangular (u = limit / sqrt(3))",
        coverage_k: 1.0,
        estimators: stats::estimator_summaries(&t.estimators, &rows, tare),
        levels: stats::level_stats(&t.estimators, &rows),
        comparisons: stats::comparisons(&t.estimators, &rows),
        flagged_rows: rows.iter().filter(|r| !r.flags.is_empty()).count(),
    };
    Ok(ScaleResult {
        estimators: t.estimators.clone(),
        rows,
        summary,
    })
}

#[cfg(test)]
mod tests {
    use super::super::table::tests::grid;
    use super::super::{Conventions, parse};
    use super::*;
    use crate::units::Unit;

    fn settings() -> ScaleSettings {
        crate::analysis::payload::Defaults::bundled().scale
    }

    fn run(text: &str) -> ScaleResult {
        let t = parse(&grid(text)).unwrap();
        evaluate(&t, &BTreeMap::new(), Conventions::default(), &settings()).unwrap()
    }

    #[test]
    fn the_lightest_row_tares_when_the_estimators_call_it_empty() {
        // No row named empty; "tare" is the lightest and its soa reading 0.
        let r = run("test,scale [kg],soa [kg]\nload,17000,1010\ntare,16000,0\n");
        assert_eq!(r.summary.tare_test, "tare");
        assert_eq!(r.summary.tare_rule, "lightest scale reading");
        // 1000 kg payload, soa 1010 kg: +1 % of reading.
        let e = &r.rows[0].estimates["soa"];
        assert!((e.error_pct.unwrap() - 1.0).abs() < 1e-12);
        assert!(r.rows[1].estimates["soa"].error_pct.is_none());
    }

    #[test]
    fn a_rectangular_limit_gives_a_over_root_3() {
        // +-60 kg per reading, rectangular: u = 60 / sqrt(3) = 34.641016 kg per reading;
        // the payload (reading - tare) u = 34.641016 x sqrt(2) = 48.989795 kg.
        let r = run(
            "test,scale [kg],soa [kg],scale_accuracy [kg]\nempty,16000,0,60\nfull,20000,4040,60\n",
        );
        let u = r.rows[1].scale_payload_u_kg.unwrap();
        assert!((u - 48.989_794_855_663_56).abs() < 1e-9, "{u}");
        assert_eq!(r.rows[0].scale_payload_u_kg, Some(0.0));
        // Its error in % of reading: E = 4040, S = 4000: u = 100 x 4040 x 48.99 / 4000^2.
        let e = &r.rows[1].estimates["soa"];
        assert!((e.error_pct_u.unwrap() - 100.0 * 4040.0 * u / 16e6).abs() < 1e-12);
    }

    #[test]
    fn the_empty_tared_error_takes_the_estimators_own_empty_reading_off() {
        // soa reads 30 kg empty and 4050 kg at a 4000 kg payload: raw +50 kg (+1.25 %),
        // tared 4020 - 4000 = +20 kg (+0.5 %).
        let r = run("test,scale [kg],soa [kg]\nempty,16000,30\nfull,20000,4050\n");
        let e = &r.rows[1].estimates["soa"];
        assert_eq!(e.error_kg, 50.0);
        assert_eq!(e.tared_error_kg, Some(20.0));
        assert!((e.tared_error_pct.unwrap() - 0.5).abs() < 1e-12);
        assert_eq!(r.rows[0].estimates["soa"].tared_error_kg, Some(0.0));
    }

    #[test]
    fn one_row_is_not_a_scale_test() {
        let t = parse(&grid("test,scale [lb]\nempty,35000\n")).unwrap();
        let e = evaluate(&t, &BTreeMap::new(), Conventions::default(), &settings())
            .unwrap_err()
            .to_string();
        assert!(e.contains("one row only"), "{e}");
    }

    #[test]
    fn lb_and_kn_convert_through_the_conventions() {
        let c = Conventions {
            kg_per_lb: 0.45359237,
            g: 9.81,
        };
        assert!((c.to_kg(1000.0, Unit::Lb) - 453.59237).abs() < 1e-9);
        assert!((c.to_kg(9.81, Unit::KN) - 1000.0).abs() < 1e-9);
        assert!((c.from_kg(c.to_kg(123.0, Unit::Lb), Unit::Lb) - 123.0).abs() < 1e-12);
    }
}
