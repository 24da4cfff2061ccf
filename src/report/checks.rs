//! The summary's checks: numbers read from the steps' own JSON (by JSON pointer, so
//! anyone can find them again), each against its tolerance from `[tolerances]`. A
//! check passes when its value is at most the tolerance; without a tolerance it is
//! shown for information. Units are in each check's `unit`.

use serde::Serialize;
use serde_json::Value as Json;

use super::campaign::Tolerances;
use super::run::{PUSH_RUN, RunOutcome, StepOutcome};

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

/// The largest of the numbers at `pointers` (None when any is missing).
fn value_at(json: &Json, pointers: &[String]) -> Option<f64> {
    let mut best: Option<f64> = None;
    for p in pointers {
        let v = json.pointer(p)?.as_f64()?;
        best = Some(best.map_or(v, |b: f64| b.max(v)));
    }
    best
}

fn check(
    step: &StepOutcome,
    run: &RunOutcome,
    label: String,
    unit: &str,
    pointers: Vec<String>,
    tolerance: Option<f64>,
) -> Check {
    let mut note = None;
    let (value, verdict) = if !run.ran() || run.json.is_null() {
        (None, Verdict::NotRun)
    } else {
        let v = value_at(&run.json, &pointers);
        let verdict = match (v, tolerance) {
            (Some(v), Some(t)) if v <= t => Verdict::Pass,
            (Some(_), Some(_)) => Verdict::Fail,
            (None, Some(_)) => {
                note = Some("the step's JSON holds no such number".to_string());
                Verdict::Fail
            }
            (_, None) => Verdict::Info,
        };
        (v, verdict)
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

fn names_at(json: &Json, pointer: &str) -> Vec<String> {
    match json.pointer(pointer) {
        Some(Json::Object(m)) => m.keys().cloned().collect(),
        _ => vec![],
    }
}

/// Every check of the campaign, in step order.
pub fn checks(steps: &[StepOutcome], t: &Tolerances) -> Vec<Check> {
    let mut out = Vec::new();
    for s in steps {
        for r in &s.runs {
            match s.step {
                "fit-sensors" => {
                    let mut angles: Vec<String> = ["boom_angle", "bellcrank_angle"]
                        .iter()
                        .filter(|a| r.json.pointer(&format!("/calibration/{a}")).is_some())
                        .map(|a| a.to_string())
                        .collect();
                    if angles.is_empty() {
                        angles = vec!["boom_angle".into(), "bellcrank_angle".into()];
                    }
                    for a in angles {
                        out.push(check(
                            s,
                            r,
                            format!("{} fit: RMS residual", a.replace('_', " ")),
                            "deg",
                            vec![format!("/calibration/{a}/rms_residual_deg")],
                            t.sensor_fit_rms_deg,
                        ));
                    }
                }
                "validate" | "validate-corrected" => {
                    let corrected = s.step == "validate-corrected";
                    let (tn, tp) = if corrected {
                        (&t.validate_corrected_rms_n, &t.validate_corrected_rms_pct)
                    } else {
                        (&t.validate_rms_n, &t.validate_rms_pct)
                    };
                    let mut models = names_at(&r.json, "/models");
                    for k in tn.keys().chain(tp.keys()) {
                        if !models.contains(k) {
                            models.push(k.clone());
                        }
                    }
                    if models.is_empty() {
                        models = vec!["analytical".into(), "numerical".into()];
                    }
                    for m in models {
                        out.push(check(
                            s,
                            r,
                            format!("{}: {m} RMS (measured - model)", r.spec.label),
                            "N",
                            vec![format!("/models/{m}/rms_n")],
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
                            vec![format!("/models/{m}/rms_pct")],
                            tp.get(&m).copied(),
                        ));
                    }
                }
                "fit-masses" => {
                    for (what, key) in [("lift", "lift_rms_n"), ("tilt", "tilt_rms_n")] {
                        out.push(check(
                            s,
                            r,
                            format!("{what} RMS residual after the correction"),
                            "N",
                            vec![format!("/after/{key}")],
                            t.fit_masses_after_rms_n,
                        ));
                    }
                }
                "scale-test" => {
                    let mut names: Vec<String> = match r.json.pointer("/summary/estimators") {
                        Some(Json::Array(a)) => a
                            .iter()
                            .filter_map(|e| e.get("estimator")?.as_str().map(String::from))
                            .collect(),
                        _ => vec![],
                    };
                    for k in t.scale_test_max_abs_error_pct.keys() {
                        if !names.contains(k) {
                            names.push(k.clone());
                        }
                    }
                    for name in names {
                        let idx = match r.json.pointer("/summary/estimators") {
                            Some(Json::Array(a)) => a.iter().position(|e| {
                                e.get("estimator").and_then(Json::as_str) == Some(name.as_str())
                            }),
                            _ => None,
                        };
                        let pointer = match idx {
                            Some(i) => format!("/summary/estimators/{i}/max_abs_error_pct"),
                            None => format!("/summary/estimators/{name}/max_abs_error_pct"),
                        };
                        let mut c = check(
                            s,
                            r,
                            format!("estimator {name}: largest |error| of the loaded rows"),
                            "%",
                            vec![pointer],
                            t.scale_test_max_abs_error_pct.get(&name).copied(),
                        );
                        if idx.is_none() && c.verdict == Verdict::Fail {
                            c.note = Some(format!("the scale table has no estimator {name:?}"));
                        }
                        out.push(c);
                    }
                }
                "payload" if r.json.pointer("/peaks/count").is_some() || !r.ran() => {
                    // A push test is about its peaks; continuous cycles about the
                    // loads they carry (their Fx "peaks" may be friction read near
                    // the singular curve, see the run's page).
                    let (what, pointer) = if r.spec.label.ends_with(&format!("({PUSH_RUN})")) {
                        ("contact peaks of Fx", "/peaks/count")
                    } else {
                        ("loading cycles found", "/cycle_count")
                    };
                    out.push(check(
                        s,
                        r,
                        format!("{}: {what}", r.spec.label),
                        "",
                        vec![pointer.into()],
                        None,
                    ));
                }
                "compare-models" => {
                    let diffs = match r.json.pointer("/differences") {
                        Some(Json::Array(a)) => a.clone(),
                        _ => vec![],
                    };
                    for (unit, tol, what) in [
                        ("deg", t.compare_models_max_abs_deg, "angles"),
                        ("N", t.compare_models_max_abs_n, "forces, minor masses off"),
                    ] {
                        let pointers: Vec<String> = diffs
                            .iter()
                            .enumerate()
                            .filter(|(_, d)| {
                                d.get("unit").and_then(Json::as_str) == Some(unit)
                                    && !d
                                        .get("models")
                                        .and_then(Json::as_str)
                                        .unwrap_or("")
                                        .contains("with minor masses")
                            })
                            .map(|(i, _)| format!("/differences/{i}/max_abs"))
                            .collect();
                        if pointers.is_empty() && r.ran() && tol.is_none() {
                            continue;
                        }
                        out.push(check(
                            s,
                            r,
                            format!("largest |numerical - analytical|, {what}"),
                            unit,
                            pointers,
                            tol,
                        ));
                    }
                }
                "pile" => {
                    out.push(check(
                        s,
                        r,
                        "payload check: |F3 - rho g V| / (rho g V) at the end".into(),
                        "",
                        vec!["/payload_check_rel_diff".into()],
                        t.pile_payload_check_rel,
                    ));
                }
                _ => {}
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn the_value_is_the_largest_pointed_number_and_missing_ones_give_none() {
        let j = json!({"d": [{"max_abs": 1.5}, {"max_abs": 2.5}]});
        let p = vec!["/d/0/max_abs".to_string(), "/d/1/max_abs".to_string()];
        assert_eq!(value_at(&j, &p), Some(2.5));
        assert_eq!(value_at(&j, &["/d/2/max_abs".to_string()]), None);
    }
}
