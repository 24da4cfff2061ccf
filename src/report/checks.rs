//! The summary's checks: numbers read from the steps' typed results (struct fields,
//! so a renamed field is a compile error), each against its tolerance from
//! `[tolerances]`. Each check also names the JSON pointers of the same numbers in the
//! step's JSON (its stdout), so anyone can find them again. A check passes when its
//! value is at most the tolerance; without a tolerance it is shown for information.
//! Units are in each check's `unit`.

use serde::Serialize;

use super::campaign::Tolerances;
use super::run::{RunOutcome, StepOutcome};
use super::steps::{
    compare_models, dynamics, fit_masses, fit_sensors, payload, pile, scale_test, validate,
};

/// The verdict of one check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    Pass,
    Fail,
    /// No tolerance: shown for information.
    Info,
    /// The step did not run (or printed no JSON).
    NotRun,
}

/// One line of the summary.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    pub step: String,
    pub run: String,
    pub label: String,
    pub unit: String,
    pub value: Option<f64>,
    pub tolerance: Option<f64>,
    pub verdict: Verdict,
    /// The step's JSON (its stdout, verbatim) and the pointers the value is the
    /// largest of.
    pub json_file: Option<String>,
    pub pointers: Vec<String>,
    pub note: Option<String>,
}

/// The largest of `values`: None when there is none or one is not finite (the
/// JSON writes those as null).
pub(super) fn largest(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let mut best: Option<f64> = None;
    for v in values {
        if !v.is_finite() {
            return None;
        }
        best = Some(best.map_or(v, |b: f64| b.max(v)));
    }
    best
}

/// `v` when finite (the JSON's null otherwise).
pub(super) fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// A check of run `r` of step `s`: its value (with the JSON pointers it is read
/// from) against its tolerance.
pub(super) fn check(
    step: &StepOutcome,
    run: &RunOutcome,
    label: String,
    unit: &str,
    (value, pointers): (Option<f64>, Vec<String>),
    tolerance: Option<f64>,
) -> Check {
    let mut note = None;
    let (value, verdict) = if !run.ran() || run.result.is_none() {
        // A check with a tolerance whose step never ran has failed, not passed.
        if tolerance.is_some() {
            note = Some("its step did not run (see its page)".to_string());
            (None, Verdict::Fail)
        } else {
            (None, Verdict::NotRun)
        }
    } else {
        let verdict = match (value, tolerance) {
            (Some(v), Some(t)) if v <= t => Verdict::Pass,
            (Some(_), Some(_)) => Verdict::Fail,
            (None, Some(_)) => {
                note = Some("the step's JSON holds no such number".to_string());
                Verdict::Fail
            }
            (_, None) => Verdict::Info,
        };
        (value, verdict)
    };
    Check {
        step: step.step.to_string(),
        run: run.spec.key.clone(),
        label,
        unit: unit.to_string(),
        value,
        tolerance,
        verdict,
        json_file: run.json_file.clone(),
        pointers,
        note,
    }
}

/// `names`, then every tolerance key not among them; `fallback` when that is empty.
pub(super) fn with_keys<'a>(
    mut names: Vec<String>,
    keys: impl IntoIterator<Item = &'a String>,
    fallback: &[&str],
) -> Vec<String> {
    for k in keys {
        if !names.contains(k) {
            names.push(k.clone());
        }
    }
    if names.is_empty() {
        names = fallback.iter().map(|s| s.to_string()).collect();
    }
    names
}

/// Every check of the campaign, in step order.
pub fn checks(steps: &[StepOutcome], t: &Tolerances) -> Vec<Check> {
    let mut out = Vec::new();
    for s in steps {
        for r in &s.runs {
            match s.step {
                fit_sensors::ID => fit_sensors::checks(s, r, t, &mut out),
                validate::ID | validate::CORRECTED_ID => validate::checks(s, r, t, &mut out),
                fit_masses::ID => fit_masses::checks(s, r, t, &mut out),
                scale_test::ID => scale_test::checks(s, r, t, &mut out),
                payload::ID => payload::checks(s, r, t, &mut out),
                dynamics::ID => dynamics::checks(s, r, t, &mut out),
                compare_models::ID => compare_models::checks(s, r, t, &mut out),
                pile::ID => pile::checks(s, r, t, &mut out),
                // No summary check of its own (chassis: its page shows the loads).
                _ => {}
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_value_is_the_largest_and_a_blank_or_none_gives_none() {
        assert_eq!(largest([1.5, 2.5]), Some(2.5));
        assert_eq!(largest([1.5, f64::NAN]), None);
        assert_eq!(largest([]), None);
    }
}
