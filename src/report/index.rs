//! The report's `index.html`, an executive summary in the order a sponsor reads it:
//! the headline results (each body's mass and CoG correction with its uncertainty,
//! in kg and m; payload accuracy per estimator on the truck scale, in kg and % of
//! reading; the loading cycles weighed against their truth when the log is
//! synthetic), the verdict of the field checks, the field checks with failures
//! first, then the self-consistency checks (model against model, the pile's own
//! identity) in their own short section, then the steps. Numbers go through
//! [`crate::format`] (to the digits their uncertainty supports), tables through
//! [`crate::table`]; forces are in kN and every force label says per cylinder or
//! total (docs/model.md §3); payload in kg.

use std::fmt::Write as _;

use serde_json::Value as Json;

use crate::format::{self, Digits, Unit};
use crate::table::{Cell, Table, esc};

use super::Report;
use super::checks::{Check, Verdict};
use super::html::{href, page, status_badge, verdict_badge};
use super::run::RunOutcome;
use super::steps::StepResult;

/// Steps whose checks test the tool against itself, not the machine: the two
/// independent models against each other, the pile's payload identity.
pub const SELF_CONSISTENCY_STEPS: [&str; 2] = ["compare-models", "pile"];

/// Whether a check is a self-consistency check.
pub fn is_self_consistency(c: &Check) -> bool {
    SELF_CONSISTENCY_STEPS.contains(&c.step.as_str())
}

fn runs<'a>(r: &'a Report, step: &str) -> impl Iterator<Item = &'a RunOutcome> {
    r.steps
        .iter()
        .filter(move |s| s.step == step)
        .flat_map(|s| &s.runs)
        .filter(|run| run.ran())
}

fn f(v: &Json) -> Option<f64> {
    v.as_f64().filter(|x| x.is_finite())
}

/// Each fitted body's mass and CoG, nominal and fitted, from fit-masses' `cog` rows.
pub fn masses_table(r: &Report) -> Option<Table> {
    let run = runs(r, "fit-masses").next()?;
    let rows = run.json.get("cog")?.as_array()?;
    let mut t = Table::new("Mass and centre of gravity (fit-masses)")
        .col("body", "")
        .col("nominal mass", "kg")
        .col("fitted mass", "kg")
        .col("correction", "kg")
        .col("nominal CoG x, z", "m")
        .col("fitted CoG x", "m")
        .col("fitted CoG z", "m")
        .with_note("CoG in the body's frame (as the machine file's `cog`); ± is the standard uncertainty (k = 1) from the fit. The corrected machine is corrected-machine.toml.");
    for b in rows {
        let num = |k: &str| b.get(k).and_then(f).unwrap_or(f64::NAN);
        let pair = |k: &str, i: usize| {
            b.get(k)
                .and_then(|v| v.get(i))
                .and_then(f)
                .unwrap_or(f64::NAN)
        };
        let (m0, m) = (num("nominal_mass_kg"), num("mass_kg"));
        let mu = b.get("mass_u_kg").and_then(f);
        let mass = match mu {
            Some(u) => Cell::with_u(m, u, Unit::Kg),
            None => Cell::Html {
                html: format!("{} (held)", esc(&format::sig(m, 4))),
                text: format!("{} (held)", format::sig(m, 4)),
            },
        };
        let nominal_cog = format!(
            "{}, {}",
            format::decimals(pair("nominal_cog_m", 0), 4),
            format::decimals(pair("nominal_cog_m", 1), 4)
        );
        t.push(vec![
            Cell::text(b.get("body").and_then(Json::as_str).unwrap_or("?")),
            Cell::num(m0, Unit::Kg, Digits::Sig(4)),
            mass,
            Cell::num(m - m0, Unit::Kg, Digits::Uncertainty(mu.unwrap_or(0.0))),
            Cell::text(nominal_cog),
            Cell::with_u(pair("cog_m", 0), pair("cog_u_m", 0), Unit::M),
            Cell::with_u(pair("cog_m", 1), pair("cog_u_m", 1), Unit::M),
        ]);
    }
    (!t.rows.is_empty()).then_some(t)
}

/// The largest |error| of an estimator over the loaded rows with its standard
/// uncertainty (k = 1): in kg (`pct` false) or in % of the reading.
fn largest_error(
    rows: &[crate::analysis::scale::RowResult],
    name: &str,
    pct: bool,
) -> Option<(f64, Option<f64>)> {
    rows.iter()
        .filter(|x| !x.is_tare)
        .filter_map(|x| x.estimates.get(name))
        .filter_map(|e| {
            if pct {
                e.error_pct.map(|v| (v.abs(), e.error_pct_u))
            } else {
                Some((e.error_kg.abs(), e.error_u_kg))
            }
        })
        .filter(|(e, _)| e.is_finite())
        .fold(None, |a: Option<(f64, Option<f64>)>, e| match a {
            Some(b) if b.0 >= e.0 => Some(b),
            _ => Some(e),
        })
}

/// `v ± u` to the digits of u when u is known and positive, else `v` to `d`.
fn with_u(v: Option<(f64, Option<f64>)>, unit: Unit, d: Digits) -> Cell {
    match v {
        Some((v, Some(u))) if u.is_finite() && u > 0.0 => Cell::with_u(v, u, unit),
        Some((v, _)) => Cell::num(v, unit, d),
        None => Cell::Blank,
    }
}

/// Each estimator's accuracy on the truck scale.
fn scale_table(r: &Report) -> Option<Table> {
    let run = runs(r, "scale-test").next()?;
    let Some(StepResult::ScaleTest(s)) = &run.result else {
        return None;
    };
    let mut t = Table::new("Payload accuracy on the truck scale (scale-test)")
        .col("estimator", "")
        .col("loaded rows", "")
        .col("largest |error| ± u (k = 1)", "kg")
        .col("largest |error| ± u (k = 1)", "% of reading")
        .col("RMS error", "kg")
        .col("mean error", "% of reading")
        .col("offset ± SE", "kg")
        .col("gain ± SE", "")
        .with_note("error = estimate - scale payload (raw, not tared), ± its standard uncertainty (the scale's accuracy and the estimate's own u in quadrature; none where neither is known); offset and gain: the least-squares line estimate = offset + gain x scale payload, ± its standard error. `model` is loadercal's CoG-independent estimate from the logs, the others the table's columns (e.g. soa: the machine's own payload system).");
    for e in &s.summary.estimators {
        let fit = e.fit.as_ref();
        t.push(vec![
            Cell::text(e.estimator.clone()),
            Cell::count(e.n),
            with_u(
                largest_error(&s.rows, &e.estimator, false),
                Unit::Kg,
                Digits::Sig(3),
            ),
            with_u(
                largest_error(&s.rows, &e.estimator, true),
                Unit::Pct,
                Digits::Decimals(2),
            ),
            Cell::opt(e.rms_error_kg, Unit::Kg, Digits::Sig(3)),
            Cell::opt(e.mean_error_pct, Unit::Pct, Digits::Decimals(2)),
            with_u(
                fit.map(|f| (f.offset_kg, f.offset_se_kg)),
                Unit::Kg,
                Digits::Decimals(0),
            ),
            with_u(
                fit.map(|f| (f.gain, f.gain_se)),
                Unit::One,
                Digits::Decimals(4),
            ),
        ]);
    }
    (!t.rows.is_empty()).then_some(t)
}

/// The loading cycles weighed per log, and against synth's truth where there is one.
fn cycles_table(r: &Report) -> Option<Table> {
    let mut t = Table::new("Loading cycles weighed (payload)")
        .col("log", "")
        .col("cycles weighed", "")
        .col("payloads", "kg")
        .col("largest u (k = 1)", "kg")
        .col("largest |error| vs truth", "kg")
        .col("largest |error| vs truth", "% of reading")
        .col("truth within 2u", "")
        .with_note(
            "Truth columns only for a SYNTHETIC log with synth's <stem>.truth.toml beside it.",
        );
    for run in runs(r, "payload") {
        let Some(StepResult::Payload(a)) = &run.result else {
            continue;
        };
        if a.cycles.is_empty() {
            continue;
        }
        let (lo, hi, umax) = a.cycles.iter().fold(
            (f64::INFINITY, f64::NEG_INFINITY, 0.0f64),
            |(lo, hi, u), c| {
                (
                    lo.min(c.payload_kg),
                    hi.max(c.payload_kg),
                    u.max(c.uncertainty.total_kg),
                )
            },
        );
        let truth = run.json.get("synthetic_truth");
        let rows = truth.and_then(|x| x.get("rows")).and_then(Json::as_array);
        let worst = |k: &str| {
            rows.and_then(|rs| {
                rs.iter()
                    .filter_map(|x| x.get(k).and_then(f))
                    .map(f64::abs)
                    .fold(None, |a: Option<f64>, e| Some(a.map_or(e, |a| a.max(e))))
            })
        };
        let within = truth.and_then(|x| {
            Some(format!(
                "{} of {}",
                x.get("within_2u")?.as_u64()?,
                x.get("cycles")?.as_u64()?
            ))
        });
        t.push(vec![
            Cell::text(run.spec.label.clone()),
            Cell::count(a.cycles.len()),
            Cell::text(format!(
                "{} to {}",
                format::number(lo, Unit::Kg, Digits::Uncertainty(umax)),
                format::number(hi, Unit::Kg, Digits::Uncertainty(umax))
            )),
            Cell::num(umax, Unit::Kg, Digits::Sig(2)),
            Cell::opt(worst("error_kg"), Unit::Kg, Digits::Sig(2)),
            Cell::opt(
                worst("error_pct_of_reading"),
                Unit::Pct,
                Digits::Decimals(2),
            ),
            within.map_or(Cell::Blank, Cell::Text),
        ]);
    }
    (!t.rows.is_empty()).then_some(t)
}

/// A check's value or tolerance as the page (and `report`'s text on stdout) shows
/// it, with the unit shown: 3 significant digits, forces in kN.
pub fn shown(v: f64, unit: &str) -> (String, &str) {
    match unit {
        "N" => (format::number(v, Unit::KN, Digits::Sig(3)), "kN"),
        // A count (of nothing, or of lifts, cycles, ...): an integer.
        u if is_count(u) && v.fract() == 0.0 && v.abs() < 1e15 => (format!("{v:.0}"), u),
        u => (format::sig(v, 3), u),
    }
}

/// Whether a check's unit counts things (no unit, or lifts, cycles, rows, ...).
fn is_count(unit: &str) -> bool {
    matches!(
        unit,
        "" | "lifts" | "cycles" | "rows" | "windows" | "samples" | "peaks" | "logs"
    )
}

/// The checks as a table: step (linked), check, value, tolerance, unit, result.
pub fn checks_table(r: &Report, checks: &[&Check], title: &str) -> Table {
    let mut t = Table::new(title)
        .col("step", "")
        .col("check", "")
        .col("value", "")
        .col("tolerance", "")
        .col("unit", "")
        .col("result", "");
    for c in checks {
        let page = r
            .steps
            .iter()
            .find(|st| st.step == c.step)
            .map(|st| st.page.clone())
            .unwrap_or_default();
        let mut label = esc(&c.label);
        if let Some(n) = &c.note {
            let _ = write!(label, " <span class=\"note\">({})</span>", esc(n));
        }
        let (value, unit) = c
            .value
            .map_or(("–".into(), c.unit.as_str()), |v| shown(v, &c.unit));
        let tol = c.tolerance.map(|v| format!("≤ {}", shown(v, &c.unit).0));
        let class = match c.verdict {
            Verdict::Fail => Some("fail"),
            Verdict::Pass => Some("pass"),
            _ => None,
        };
        let verdict = format!("{:?}", c.verdict).to_lowercase();
        t.push_class(
            vec![
                Cell::Html {
                    html: format!("<a href=\"{}\">{}</a>", href(&page), esc(&c.step)),
                    text: c.step.clone(),
                },
                Cell::Html {
                    html: label,
                    text: c.label.clone(),
                },
                match c.value {
                    Some(v) => Cell::Titled {
                        value: if c.unit == "N" { Unit::KN.of(v) } else { v },
                        shown: value,
                        title: format!("{v} {}", c.unit).trim_end().to_string(),
                    },
                    None => Cell::Blank,
                },
                tol.map_or(Cell::Blank, Cell::Text),
                Cell::text(unit),
                Cell::Html {
                    html: verdict_badge(c.verdict).into(),
                    text: verdict,
                },
            ],
            class,
        );
    }
    t
}

/// Failures, then passes, then the rest (values without a tolerance, not run), each
/// in step order.
pub fn failing_first<'a>(checks: impl Iterator<Item = &'a Check>) -> Vec<&'a Check> {
    let mut v: Vec<&Check> = checks.collect();
    v.sort_by_key(|c| match c.verdict {
        Verdict::Fail => 0,
        Verdict::Pass => 1,
        Verdict::Info => 2,
        Verdict::NotRun => 3,
    });
    v
}

/// The campaign's identity and the verdict line.
fn heading(r: &Report) -> String {
    let mut b = String::new();
    if let Some(d) = &r.description {
        let _ = writeln!(b, "<p>{}</p>", esc(d));
    }
    let ids: Vec<String> = [
        ("Machine serial", &r.machine_serial),
        ("Operator", &r.operator),
        ("Site", &r.site),
    ]
    .iter()
    .filter_map(|(k, v)| v.as_ref().map(|v| format!("{k}: {}", esc(v))))
    .collect();
    if !ids.is_empty() {
        let _ = writeln!(b, "<p>{}.</p>", ids.join(" · "));
    }
    b
}

fn verdict_line(r: &Report) -> String {
    let t = &r.totals;
    let field: Vec<&Check> = r
        .checks
        .iter()
        .filter(|c| !is_self_consistency(c))
        .collect();
    let passed = field.iter().filter(|c| c.verdict == Verdict::Pass).count();
    let failed = field.iter().filter(|c| c.verdict == Verdict::Fail).count();
    let not_run = t.runs_failed + t.runs_skipped;
    let mut b = String::new();
    if not_run > 0 {
        let _ = writeln!(
            b,
            "<p class=\"overall\"><span class=\"badge fail\">INCOMPLETE</span> {not_run} of {} runs could not run ({} failed, {} skipped; see the steps below): the report is incomplete (exit status 2).</p>",
            t.runs, t.runs_failed, t.runs_skipped
        );
    }
    let overall = if t.checks_failed > 0 || not_run > 0 || t.runs_check_failed > 0 {
        "<span class=\"badge fail\">FAIL</span>"
    } else {
        "<span class=\"badge pass\">PASS</span>"
    };
    let failures: Vec<String> = field
        .iter()
        .filter(|c| c.verdict == Verdict::Fail)
        .map(|c| esc(&c.label))
        .collect();
    let _ = write!(
        b,
        "<p class=\"overall\" id=\"verdict\">{overall} Field checks: {passed} of {} passed, {failed} failed",
        passed + failed
    );
    if failures.is_empty() {
        b.push_str(".</p>\n");
    } else {
        let _ = writeln!(b, ": {}.</p>", failures.join("; "));
    }
    b
}

/// The headline tables (for report.xlsx).
pub fn headline_tables(r: &Report) -> Vec<Table> {
    [masses_table(r), scale_table(r), cycles_table(r)]
        .into_iter()
        .flatten()
        .collect()
}

/// The first figure of a run, full width (its text readable: docs in
/// `templates/style.css`), linking to the step's page.
fn headline_figure(run: &RunOutcome) -> Option<String> {
    let png = run.files.iter().find(|f| f.ends_with(".png"))?;
    Some(format!(
        "<figure class=\"headline\"><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>\n",
        href(png),
        esc(png),
        esc(png)
    ))
}

/// The headline section: results first.
fn headline(r: &Report) -> String {
    let mut b = String::from("<section id=\"headline\">\n<h2>Headline results</h2>\n");
    b.push_str(&verdict_line(r));
    let tables = [
        (masses_table(r), "fit-masses"),
        (scale_table(r), "scale-test"),
        (cycles_table(r), ""),
    ];
    let mut any = false;
    for (t, step) in tables {
        let Some(t) = t else { continue };
        b.push_str(&t.to_html());
        if let Some(fig) = runs(r, step).next().and_then(headline_figure) {
            b.push_str(&fig);
        }
        any = true;
    }
    if !any {
        b.push_str("<p class=\"note\">The campaign ran no step with a headline result (fit-masses, scale-test, payload cycles).</p>\n");
    }
    b.push_str("</section>\n");
    b
}

/// The index page.
pub fn index_page(r: &Report) -> String {
    let mut b = heading(r);
    b.push_str(&headline(r));
    let field = failing_first(r.checks.iter().filter(|c| !is_self_consistency(c)));
    let (judged, info): (Vec<&Check>, Vec<&Check>) = field
        .into_iter()
        .partition(|c| matches!(c.verdict, Verdict::Fail | Verdict::Pass));
    b.push_str("<section id=\"field-checks\">\n<h2>Field checks</h2>\n<p class=\"note\">Each value against its tolerance from the campaign's [tolerances]; failures first.</p>\n");
    b.push_str(&checks_table(r, &judged, "").to_html());
    if !info.is_empty() {
        let _ = writeln!(
            b,
            "<details><summary>{} values without a tolerance (for information)</summary>",
            info.len()
        );
        b.push_str(&checks_table(r, &info, "").to_html());
        b.push_str("</details>\n");
    }
    b.push_str("</section>\n");
    let own = failing_first(r.checks.iter().filter(|c| is_self_consistency(c)));
    if !own.is_empty() {
        b.push_str("<section id=\"self-consistency\">\n<h2>Self-consistency checks</h2>\n<p class=\"note\">The tool against itself (the analytical and the numerical model, the pile's payload identity): they test the code, not the machine.</p>\n");
        b.push_str(&checks_table(r, &own, "").to_html());
        b.push_str("</section>\n");
    }
    b.push_str(&steps_table(r));
    let _ = writeln!(
        b,
        "<p class=\"note\">Campaign file (a copy): <a href=\"{}\">{}</a>; every input with its SHA-256, the log start times and the run date: <a href=\"manifest.json\">manifest.json</a>; every number: <a href=\"report.json\">report.json</a>; the tables as a workbook: <a href=\"report.xlsx\">report.xlsx</a>.</p>",
        href(&r.campaign_file),
        esc(&r.campaign_file)
    );
    page(r, "index.html", &r.title, &b)
}

fn steps_table(r: &Report) -> String {
    let mut b = String::from(
        "<h2>Steps</h2>\n<table>\n<tr><th>step</th><th>run</th><th>status</th></tr>\n",
    );
    for st in &r.steps {
        for run in &st.runs {
            let _ = writeln!(
                b,
                "<tr><td><a href=\"{}\">{}</a></td><td>{}</td><td>{}</td></tr>",
                href(&st.page),
                esc(st.title),
                esc(&run.spec.label),
                status_badge(&run.status)
            );
        }
    }
    b.push_str("</table>\n");
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_print_as_integers_and_forces_in_kn() {
        // 12 lifts within 2 u: a count, not "12.0".
        assert_eq!(shown(12.0, "lifts"), ("12".to_string(), "lifts"));
        assert_eq!(shown(8.0, ""), ("8".to_string(), ""));
        // A mass is not a count: three significant digits.
        assert_eq!(shown(12.0, "kg"), ("12.0".to_string(), "kg"));
        // 3238.4 N = 3.24 kN.
        assert_eq!(shown(3238.4, "N"), ("3.24".to_string(), "kN"));
    }
}
