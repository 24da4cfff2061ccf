//! The summary's checks: numbers read from the steps' typed results (struct fields,
//! so a renamed field is a compile error), each against its tolerance from
//! `[tolerances]`. Each check also names the JSON pointers of the same numbers in the
//! step's JSON (its stdout), so anyone can find them again. A check passes when its
//! value is at most the tolerance; without a tolerance it is shown for information.
//! Units are in each check's `unit`.

use serde::Serialize;

use super::campaign::Tolerances;
use super::run::{PUSH_RUN, RunOutcome, StepOutcome, StepResult};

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
fn largest(values: impl IntoIterator<Item = f64>) -> Option<f64> {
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
fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn check(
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
fn with_keys<'a>(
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

fn fit_sensors(s: &StepOutcome, r: &RunOutcome, t: &Tolerances, out: &mut Vec<Check>) {
    let cal = match &r.result {
        Some(StepResult::FitSensors(c)) => Some(c),
        _ => None,
    };
    let fits = [
        ("boom_angle", cal.and_then(|c| c.boom_angle.as_ref())),
        (
            "bellcrank_angle",
            cal.and_then(|c| c.bellcrank_angle.as_ref()),
        ),
    ];
    let present = fits.iter().any(|(_, f)| f.is_some());
    for (a, fit) in fits {
        if present && fit.is_none() {
            continue;
        }
        let value = fit.and_then(|f| finite(f.rms_residual_deg));
        out.push(check(
            s,
            r,
            format!("{} fit: RMS residual", a.replace('_', " ")),
            "deg",
            (value, vec![format!("/calibration/{a}/rms_residual_deg")]),
            t.sensor_fit_rms_deg,
        ));
    }
}

fn validate(s: &StepOutcome, r: &RunOutcome, t: &Tolerances, out: &mut Vec<Check>) {
    let (tn, tp) = if s.step == "validate-corrected" {
        (&t.validate_corrected_rms_n, &t.validate_corrected_rms_pct)
    } else {
        (&t.validate_rms_n, &t.validate_rms_pct)
    };
    let v = match &r.result {
        Some(StepResult::Validate(v)) => Some(v),
        _ => None,
    };
    let ran: Vec<String> = match v {
        Some(_) => vec!["analytical".into(), "numerical".into()],
        None => vec![],
    };
    let models = with_keys(
        ran,
        tn.keys().chain(tp.keys()),
        &["analytical", "numerical"],
    );
    for m in models {
        let summary = v.and_then(|v| match m.as_str() {
            "analytical" => Some(&v.analytical),
            "numerical" => Some(&v.numerical),
            _ => None,
        });
        out.push(check(
            s,
            r,
            format!("{}: {m} RMS (measured - model)", r.spec.label),
            "N",
            (
                summary.and_then(|x| finite(x.rms_n)),
                vec![format!("/models/{m}/rms_n")],
            ),
            tn.get(&m).copied(),
        ));
        out.push(check(
            s,
            r,
            format!(
                "{}: {m} RMS (measured - model) / RMS measured",
                r.spec.label
            ),
            "%",
            (
                summary.and_then(|x| finite(x.rms_pct)),
                vec![format!("/models/{m}/rms_pct")],
            ),
            tp.get(&m).copied(),
        ));
    }
}

fn fit_masses(s: &StepOutcome, r: &RunOutcome, t: &Tolerances, out: &mut Vec<Check>) {
    let after = match &r.result {
        Some(StepResult::FitMasses(a)) => Some(a),
        _ => None,
    };
    let rows = [
        ("lift", "lift_rms_n", after.map(|a| a.lift_rms_n)),
        ("tilt", "tilt_rms_n", after.map(|a| a.tilt_rms_n)),
    ];
    for (what, key, v) in rows {
        out.push(check(
            s,
            r,
            format!("{what} RMS residual after the correction"),
            "N",
            (v.and_then(finite), vec![format!("/after/{key}")]),
            t.fit_masses_after_rms_n,
        ));
    }
}

fn scale_test(s: &StepOutcome, r: &RunOutcome, t: &Tolerances, out: &mut Vec<Check>) {
    let est = match &r.result {
        Some(StepResult::ScaleTest(x)) => x.summary.estimators.as_slice(),
        _ => &[],
    };
    let found: Vec<String> = est.iter().map(|e| e.estimator.clone()).collect();
    for name in with_keys(found, t.scale_test_max_abs_error_pct.keys(), &[]) {
        let idx = est.iter().position(|e| e.estimator == name);
        let pointer = match idx {
            Some(i) => format!("/summary/estimators/{i}/max_abs_error_pct"),
            None => format!("/summary/estimators/{name}/max_abs_error_pct"),
        };
        let value = idx.and_then(|i| est[i].max_abs_error_pct).and_then(finite);
        let mut c = check(
            s,
            r,
            format!("estimator {name}: largest |error| of the loaded rows"),
            "%",
            (value, vec![pointer]),
            t.scale_test_max_abs_error_pct.get(&name).copied(),
        );
        if idx.is_none() && c.verdict == Verdict::Fail {
            c.note = Some(format!("the scale table has no estimator {name:?}"));
        }
        out.push(c);
    }
}

fn payload(s: &StepOutcome, r: &RunOutcome, out: &mut Vec<Check>) {
    let a = match &r.result {
        Some(StepResult::Payload(a)) => Some(a),
        _ if !r.ran() => None,
        _ => return,
    };
    // A push test is about its peaks; continuous cycles about the loads they carry
    // (their Fx "peaks" may be friction read near the singular curve, see the run's
    // page).
    let (what, pointer, v) = if r.spec.label.ends_with(&format!("({PUSH_RUN})")) {
        (
            "contact peaks of Fx",
            "/peaks/count",
            a.map(|a| a.contacts.len()),
        )
    } else {
        (
            "loading cycles found",
            "/cycle_count",
            a.map(|a| a.cycles.len()),
        )
    };
    out.push(check(
        s,
        r,
        format!("{}: {what}", r.spec.label),
        "",
        (v.map(|n| n as f64), vec![pointer.into()]),
        None,
    ));
}

fn compare_models(s: &StepOutcome, r: &RunOutcome, t: &Tolerances, out: &mut Vec<Check>) {
    let diffs = match &r.result {
        Some(StepResult::CompareModels(d)) => d.as_slice(),
        _ => &[],
    };
    for (unit, tol, what) in [
        ("deg", t.compare_models_max_abs_deg, "angles"),
        ("N", t.compare_models_max_abs_n, "forces, minor masses off"),
    ] {
        let picked: Vec<(usize, f64)> = diffs
            .iter()
            .enumerate()
            .filter(|(_, d)| d.unit == unit && !d.models.contains("with minor masses"))
            .map(|(i, d)| (i, d.max_abs))
            .collect();
        if picked.is_empty() && r.ran() && tol.is_none() {
            continue;
        }
        let pointers = picked
            .iter()
            .map(|(i, _)| format!("/differences/{i}/max_abs"))
            .collect();
        out.push(check(
            s,
            r,
            format!("largest |numerical - analytical|, {what}"),
            unit,
            (largest(picked.iter().map(|p| p.1)), pointers),
            tol,
        ));
    }
}

fn pile(s: &StepOutcome, r: &RunOutcome, t: &Tolerances, out: &mut Vec<Check>) {
    let v = match &r.result {
        Some(StepResult::Pile(Some(p))) => finite(p.payload_check_rel_diff),
        _ => None,
    };
    out.push(check(
        s,
        r,
        "payload check: |F3 - rho g V| / (rho g V) at the end".into(),
        "",
        (v, vec!["/payload_check_rel_diff".into()]),
        t.pile_payload_check_rel,
    ));
}

/// Every check of the campaign, in step order.
pub fn checks(steps: &[StepOutcome], t: &Tolerances) -> Vec<Check> {
    let mut out = Vec::new();
    for s in steps {
        for r in &s.runs {
            match s.step {
                "fit-sensors" => fit_sensors(s, r, t, &mut out),
                "validate" | "validate-corrected" => validate(s, r, t, &mut out),
                "fit-masses" => fit_masses(s, r, t, &mut out),
                "scale-test" => scale_test(s, r, t, &mut out),
                "payload" => payload(s, r, &mut out),
                "compare-models" => compare_models(s, r, t, &mut out),
                "pile" => pile(s, r, t, &mut out),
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
