//! What `loadercal report` prints on stdout: the summary's checks as a table (text),
//! or report.json's totals and checks (JSON); and the summary's first line when a run
//! could not run; on stderr, each run that did not run and the checks that failed.
//! Nothing here reads or writes a file.

use std::fmt::Write as _;

use super::Report;
use super::checks::Verdict;
use super::index::shown;

/// report.json's campaign, synthetic flag, totals and checks.
pub fn json(r: &Report) -> String {
    crate::output::to_json(&serde_json::json!({
        "campaign": r.campaign,
        "synthetic": r.synthetic,
        "totals": r.totals,
        "checks": r.checks,
    }))
}

/// The checks as a table (step, check, value, tolerance, unit, result; the numbers
/// through the one number formatter, as the index page shows them) and the totals,
/// after the INCOMPLETE line when a run could not run.
pub fn text(r: &Report) -> String {
    let mut s = String::new();
    if let Some(line) = incomplete(r) {
        let _ = writeln!(s, "{line}");
    }
    if r.synthetic {
        s.push_str("SYNTHETIC campaign (generated inputs, not measurements)\n");
    }
    let (sw, cw) = r.checks.iter().fold((4, 5), |(a, b), ch| {
        (
            a.max(ch.step.chars().count()),
            b.max(ch.label.chars().count()),
        )
    });
    let _ = writeln!(
        s,
        "{:<sw$} {:<cw$} {:>12} {:>12} {:<4} result",
        "step", "check", "value", "tolerance", "unit"
    );
    for ch in &r.checks {
        // Through the one number formatter, as the index page shows them.
        let unit = ch
            .value
            .or(ch.tolerance)
            .map_or(ch.unit.as_str(), |x| shown(x, &ch.unit).1);
        let v = ch
            .value
            .map_or_else(|| "-".into(), |x| shown(x, &ch.unit).0);
        let t = ch
            .tolerance
            .map_or_else(|| "-".into(), |x| shown(x, &ch.unit).0);
        let verdict = match ch.verdict {
            Verdict::Pass => "pass",
            Verdict::Fail => "FAIL",
            Verdict::Info => "info",
            Verdict::NotRun => "not run",
        };
        let _ = writeln!(
            s,
            "{:<sw$} {:<cw$} {v:>12} {t:>12} {unit:<4} {verdict}",
            ch.step, ch.label
        );
    }
    let t = &r.totals;
    let _ = writeln!(
        s,
        "runs: {} ran, {} failed, {} skipped; checks: {} passed, {} failed",
        t.runs_ok, t.runs_failed, t.runs_skipped, t.checks_passed, t.checks_failed
    );
    s
}

/// The summary's first line when some run could not run (exit status 2).
pub fn incomplete(r: &Report) -> Option<String> {
    let t = &r.totals;
    let not_run: Vec<String> = r
        .steps
        .iter()
        .flat_map(|st| st.runs.iter().map(move |run| (st, run)))
        .filter(|(_, run)| !run.ran())
        .map(|(st, run)| format!("{} {}", st.step, run.spec.label))
        .collect();
    (!not_run.is_empty()).then(|| {
        format!(
            "INCOMPLETE: {} of {} runs could not run ({} failed, {} skipped: {}); the others ran and are in the report",
            not_run.len(),
            t.runs,
            t.runs_failed,
            t.runs_skipped,
            not_run.join("; ")
        )
    })
}

/// The messages on stderr for each run that did not run, naming its page in the
/// report folder `out`.
pub fn not_run(r: &Report, out: &std::path::Path) -> Vec<String> {
    let mut lines = Vec::new();
    for st in &r.steps {
        for run in st.runs.iter().filter(|run| !run.ran()) {
            lines.push(format!(
                "loadercal: step {} ({}) did not run: see {}",
                st.step,
                run.spec.label,
                out.join(&st.page).display()
            ));
        }
    }
    lines
}

/// The message on stderr when every run ran but a check failed (exit status 1).
pub fn checks_failed(r: &Report) -> Option<String> {
    (r.totals.exit_status == 1).then(|| {
        format!(
            "loadercal: every run ran, but {} checks failed their tolerance and {} runs their own check",
            r.totals.checks_failed, r.totals.runs_check_failed
        )
    })
}
