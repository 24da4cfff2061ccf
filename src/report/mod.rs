//! A field campaign's report: `CAMPAIGN.toml` ([`campaign`]) names the inputs; each
//! step runs in-process from a typed input, with its outputs inside the report folder
//! ([`run`]); the summary checks the steps' own numbers against the campaign's
//! tolerances ([`checks`]); [`html`] writes `index.html`, one page per step and
//! `report.json`. The pages need no network (figures are files beside them, CSS is
//! inline) and hold relative paths only; the same inputs give the same bytes.

pub mod campaign;
pub mod checks;
pub mod html;
pub mod run;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde::Serialize;

use campaign::Campaign;
use checks::{Check, Verdict};
use run::{RunStatus, StepOutcome};

/// Where the report goes and how loud it is.
#[derive(Debug, Clone)]
pub struct Options {
    /// The report folder.
    pub out: PathBuf,
    /// Replaces the campaign's machine.
    pub machine: Option<PathBuf>,
    /// No progress bar.
    pub quiet: bool,
}

/// Counts for the summary and the exit status.
#[derive(Debug, Clone, Serialize)]
pub struct Totals {
    pub runs: usize,
    pub runs_ok: usize,
    pub runs_failed: usize,
    pub runs_skipped: usize,
    pub checks: usize,
    pub checks_passed: usize,
    pub checks_failed: usize,
    /// 0 ok, 1 a check failed its tolerance, 2 nothing could run.
    pub exit_status: u8,
}

/// The whole report (also `report.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub campaign: String,
    pub title: String,
    pub description: Option<String>,
    pub synthetic: bool,
    /// The campaign file, relative to the report folder.
    pub campaign_file: String,
    pub totals: Totals,
    pub tolerances: campaign::Tolerances,
    pub checks: Vec<Check>,
    pub steps: Vec<StepOutcome>,
}

/// The names a report writes at the top of its folder (removed before a new run).
fn owned_names() -> Vec<String> {
    let mut v: Vec<String> = run::STEPS.iter().map(|s| s.0.to_string()).collect();
    v.extend(run::STEPS.iter().map(|s| format!("{}.html", s.0)));
    v.extend(
        [
            run::JSON_DIR,
            run::CALIBRATION,
            run::CORRECTED,
            "index.html",
            "report.json",
        ]
        .map(String::from),
    );
    v
}

/// Makes `out` ready: new, empty, or an earlier report (whose files are removed).
fn prepare(out: &Path) -> anyhow::Result<()> {
    if out.exists() {
        let entries: Vec<_> = std::fs::read_dir(out)
            .with_context(|| format!("cannot read the folder '{}'", out.display()))?
            .flatten()
            .collect();
        if !entries.is_empty() && !out.join("report.json").exists() {
            bail!(
                "{} is not empty and holds no report.json (not a loadercal report folder); pick another --out",
                out.display()
            );
        }
        for name in owned_names() {
            let p = out.join(&name);
            if p.is_dir() {
                std::fs::remove_dir_all(&p)
                    .with_context(|| format!("cannot remove '{}'", p.display()))?;
            } else if p.exists() {
                std::fs::remove_file(&p)
                    .with_context(|| format!("cannot remove '{}'", p.display()))?;
            }
        }
    }
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create the folder '{}'", out.display()))?;
    Ok(())
}

/// Runs every step of `c` with `runner` and writes the report into `o.out`.
pub fn build(c: &Campaign, o: &Options, runner: &run::Runner) -> anyhow::Result<Report> {
    prepare(&o.out)?;
    let out = &o.out;
    let steps = run::plan(c, out, o.machine.as_deref())?;
    if steps.is_empty() {
        bail!(
            "{}: the campaign names no step; add e.g. [validate] logs = [...] or [pile]",
            c.file.display()
        );
    }
    let total: usize = steps.iter().map(|s| s.runs.len()).sum();
    let bar = if o.quiet || !std::io::stderr().is_terminal() {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(total as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} report [{bar:30}] {pos}/{len} {wide_msg}",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        b.enable_steady_tick(std::time::Duration::from_millis(120));
        b
    };
    let mut done: Vec<StepOutcome> = Vec::new();
    let mut calibration_ok = false;
    let mut corrected_ok = false;
    for s in &steps {
        let mut runs = Vec::new();
        for r in &s.runs {
            bar.set_message(format!("{} {}", s.id, r.label));
            let missing = run::missing_need(r, calibration_ok, corrected_ok);
            let outcome = run::run_one(runner, out, s.id, r, missing)?;
            bar.inc(1);
            runs.push(outcome);
        }
        let ok = runs.iter().all(|r| r.ran());
        match s.id {
            "fit-sensors" => calibration_ok = ok && out.join(run::CALIBRATION).is_file(),
            "fit-masses" => corrected_ok = ok && out.join(run::CORRECTED).is_file(),
            _ => {}
        }
        done.push(StepOutcome {
            step: s.id,
            title: s.title,
            page: format!("{}.html", s.id),
            runs,
        });
    }
    bar.finish_and_clear();

    let checks = checks::checks(&done, &c.tolerances);
    let all_runs = done.iter().flat_map(|s| &s.runs);
    let count = |st: RunStatus| all_runs.clone().filter(|r| r.status == st).count();
    let runs_ok = count(RunStatus::Ok) + count(RunStatus::CheckFailed);
    let checks_failed = checks.iter().filter(|c| c.verdict == Verdict::Fail).count();
    let totals = Totals {
        runs: total,
        runs_ok,
        runs_failed: count(RunStatus::Failed),
        runs_skipped: count(RunStatus::Skipped),
        checks: checks.len(),
        checks_passed: checks.iter().filter(|c| c.verdict == Verdict::Pass).count(),
        checks_failed,
        exit_status: if runs_ok == 0 {
            2
        } else if checks_failed > 0 {
            1
        } else {
            0
        },
    };
    // Synthetic when the campaign says so or any step found its inputs synthetic.
    let synthetic = c.synthetic
        || done
            .iter()
            .flat_map(|s| &s.runs)
            .any(|r| r.json.pointer("/synthetic") == Some(&serde_json::Value::Bool(true)));
    let report = Report {
        campaign: c.name.clone(),
        title: c.title.clone(),
        description: c.description.clone(),
        synthetic,
        campaign_file: run::slash(&run::relative_to(&c.file, out)),
        totals,
        tolerances: c.tolerances.clone(),
        checks,
        steps: done,
    };
    html::write_all(&report, out)?;
    crate::output::write_atomic(
        &out.join("report.json"),
        crate::output::to_json(&report).as_bytes(),
    )?;
    Ok(report)
}
