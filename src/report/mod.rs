//! A field campaign's report: `CAMPAIGN.toml` ([`campaign`]) names the inputs; each
//! step runs in-process from a typed input, with its outputs inside the report folder
//! ([`steps`] plans them, [`run`] runs them); the summary checks the steps' own numbers against the campaign's
//! tolerances ([`checks`]); [`html`] writes `index.html`, one page per step and
//! `report.json`. The pages need no network (figures are files beside them, CSS is
//! inline) and hold relative paths only; the same inputs give the same bytes.

pub mod campaign;
pub mod checks;
pub mod folder;
pub mod html;
pub mod index;
pub mod json_tables;
pub mod manifest;
pub mod run;
pub mod run_tables;
pub mod settings;
pub mod stdout;
pub mod step_tables;
pub mod steps;
pub mod xlsx;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::bail;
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
    /// The command line's commands (the CLI's clap tree): the pages' settings tables
    /// compare a run's flags with their defaults there.
    pub commands: clap::Command,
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
    /// Runs that ran but whose own check failed (their exit status 1).
    pub runs_check_failed: usize,
    /// 0 every run ran and every check passed; 1 every run ran but a check failed
    /// (a summary check or a step's own); 2 a run failed or was skipped (the
    /// others ran and are in the report).
    pub exit_status: u8,
}

/// The whole report (also `report.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub campaign: String,
    pub title: String,
    pub description: Option<String>,
    pub synthetic: bool,
    /// The tested machine's serial number, who ran the tests, where.
    pub machine_serial: Option<String>,
    pub operator: Option<String>,
    pub site: Option<String>,
    /// The copy of the campaign file, relative to the report folder.
    pub campaign_file: String,
    /// The campaign's folder relative to the report folder (the pages print the
    /// command lines with `$CAMPAIGN` for it, so they do not depend on where the
    /// report was written).
    #[serde(skip)]
    pub campaign_dir: String,
    pub totals: Totals,
    pub tolerances: campaign::Tolerances,
    pub checks: Vec<Check>,
    pub steps: Vec<StepOutcome>,
    /// The command line's commands ([`Options::commands`]).
    #[serde(skip)]
    pub commands: clap::Command,
}

/// `p` absolute with every existing ancestor's symlinks resolved.
fn resolved(p: &Path) -> PathBuf {
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let mut tail = Vec::new();
    let mut head = abs.as_path();
    loop {
        if let Ok(c) = head.canonicalize() {
            return tail.iter().rev().fold(c, |acc: PathBuf, n| acc.join(n));
        }
        match (head.parent(), head.file_name()) {
            (Some(parent), Some(name)) => {
                tail.push(name.to_os_string());
                head = parent;
            }
            _ => return abs,
        }
    }
}

/// Refuses an output folder that is or holds an input of the campaign (the report
/// replaces its whole folder), before any step runs.
fn refuse_inputs_inside(c: &Campaign, out: &Path, machine: Option<&Path>) -> anyhow::Result<()> {
    let o = resolved(out);
    let mut named = c.named_inputs();
    if let Some(m) = machine {
        named.push((
            "machine",
            campaign::Input {
                written: m.display().to_string(),
                path: m.to_path_buf(),
            },
        ));
    }
    let table_logs = c.scale_table_logs();
    named.extend(table_logs.into_iter().map(|i| ("scale table's log", i)));
    for (role, i) in named {
        if resolved(&i.path).starts_with(&o) {
            bail!(
                "{}: --out {} holds the campaign's {role} {:?}; the report replaces its whole folder, so give an --out outside the inputs' folders",
                c.file.display(),
                out.display(),
                i.written
            );
        }
    }
    Ok(())
}

/// Runs every step of `c` with `runner` and writes the report into `o.out`.
pub fn build(c: &Campaign, o: &Options, runner: &run::Runner) -> anyhow::Result<Report> {
    refuse_inputs_inside(c, &o.out, o.machine.as_deref())?;
    let date = manifest::run_date()?;
    // Built in a temporary sibling, swapped in whole at the end (see [`folder`]).
    let staging = folder::Staging::begin(&o.out)?;
    let out = &staging.path().to_path_buf();
    let steps = steps::plan(c, out, o.machine.as_deref())?;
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
    let mut dynamics_ok = false;
    for s in &steps {
        let mut runs = Vec::new();
        for r in &s.runs {
            bar.set_message(format!("{} {}", s.id, r.label));
            let missing = run::missing_need(r, [calibration_ok, corrected_ok, dynamics_ok]);
            let outcome = run::run_one(runner, out, s.id, r, missing)?;
            bar.inc(1);
            runs.push(outcome);
        }
        let ok = runs.iter().all(|r| r.ran());
        match s.id {
            steps::fit_sensors::ID => calibration_ok = ok && out.join(run::CALIBRATION).is_file(),
            steps::fit_masses::ID => corrected_ok = ok && out.join(run::CORRECTED).is_file(),
            steps::dynamics::ID => {
                dynamics_ok = ok && out.join(steps::dynamics::DYNAMICS).is_file();
            }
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
    let runs_check_failed = count(RunStatus::CheckFailed);
    let checks_failed = checks.iter().filter(|c| c.verdict == Verdict::Fail).count();
    let totals = Totals {
        runs: total,
        runs_ok,
        runs_failed: count(RunStatus::Failed),
        runs_skipped: count(RunStatus::Skipped),
        checks: checks.len(),
        checks_passed: checks.iter().filter(|c| c.verdict == Verdict::Pass).count(),
        checks_failed,
        runs_check_failed,
        exit_status: if runs_ok < total {
            2
        } else if checks_failed > 0 || runs_check_failed > 0 {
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
    let copies = manifest::copy_inputs(c, o.machine.as_deref(), out)?;
    let report = Report {
        campaign: c.name.clone(),
        title: c.title.clone(),
        description: c.description.clone(),
        synthetic,
        machine_serial: c.raw.machine_serial.clone(),
        operator: c.raw.operator.clone(),
        site: c.raw.site.clone(),
        campaign_file: copies[0].to.clone(),
        campaign_dir: run::slash(&run::relative_to(
            c.file
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .unwrap_or(Path::new(".")),
            out,
        )),
        totals,
        tolerances: c.tolerances.clone(),
        checks,
        steps: done,
        commands: o.commands.clone(),
    };
    html::write_all(&report, out)?;
    crate::output::write_atomic(
        &out.join("report.json"),
        crate::output::to_json(&report).as_bytes(),
    )?;
    manifest::write(c, date, &copies, out)?;
    staging.commit()?;
    Ok(report)
}
