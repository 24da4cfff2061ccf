//! `loadercal report CAMPAIGN.toml`: the whole field campaign in one command. Runs
//! every step the campaign names (each as a subprocess of this binary, outputs inside
//! the report folder; nothing under calibrations/ changes) and writes index.html, one
//! page per step and report.json. Prints the summary's checks on stdout.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;

use crate::cli::Global;
use crate::output::{Format, print_stdout, to_json};
use crate::report::checks::Verdict;
use crate::report::{self, campaign::Campaign, html::num};

/// Run a whole field campaign and write its report pages.
///
/// CAMPAIGN.toml (schema 1; paths relative to it) names the machine, the channel
/// maps, the calibration session, the lift and tilt logs, continuous cycles, the
/// scale table, the push-test log and the pile parameters (each optional), and the
/// `[tolerances]` of the summary (see data/demo/campaign.toml for every key). Steps:
/// fit-sensors, validate, fit-masses, validate with the corrected machine,
/// scale-test, payload, compare-models, pile. A step that fails gets a page with its
/// error. Exit status: 0 ok, 1 a summary check failed its tolerance, 2 nothing could
/// run (or the campaign is bad).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The campaign file (TOML, schema 1).
    pub campaign: PathBuf,
    /// Report folder. Default: reports/<campaign>/ (<campaign>: its `name` key, else
    /// the file stem). An existing folder must be empty or an earlier report.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// What stdout carries: the checks as a table, or report.json's totals and checks.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<ExitCode> {
    let c = Campaign::load(&args.campaign)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("reports").join(&c.name));
    let exe =
        std::env::current_exe().context("cannot find the loadercal binary to run the steps")?;
    let r = report::build(
        &c,
        &report::Options {
            out: out.clone(),
            exe,
            machine: g.machine.clone(),
            quiet: g.quiet,
        },
    )?;
    match args.format {
        Format::Json => print_stdout(&to_json(&serde_json::json!({
            "campaign": r.campaign,
            "synthetic": r.synthetic,
            "totals": r.totals,
            "checks": r.checks,
        })))?,
        Format::Text => {
            let mut s = String::new();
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
                let v = ch.value.map(num).unwrap_or_else(|| "-".into());
                let t = ch.tolerance.map(num).unwrap_or_else(|| "-".into());
                let verdict = match ch.verdict {
                    Verdict::Pass => "pass",
                    Verdict::Fail => "FAIL",
                    Verdict::Info => "info",
                    Verdict::NotRun => "not run",
                };
                let _ = writeln!(
                    s,
                    "{:<sw$} {:<cw$} {v:>12} {t:>12} {:<4} {verdict}",
                    ch.step, ch.label, ch.unit
                );
            }
            let t = &r.totals;
            let _ = writeln!(
                s,
                "runs: {} ran, {} failed, {} skipped; checks: {} passed, {} failed",
                t.runs_ok, t.runs_failed, t.runs_skipped, t.checks_passed, t.checks_failed
            );
            print_stdout(&s)?;
        }
    }
    if !g.quiet {
        eprintln!("loadercal: wrote {}", out.join("index.html").display());
        for st in &r.steps {
            for run in &st.runs {
                if !run.ran() {
                    eprintln!(
                        "loadercal: step {} ({}) did not run: see {}",
                        st.step,
                        run.spec.label,
                        out.join(&st.page).display()
                    );
                }
            }
        }
    }
    if r.totals.exit_status == 2 {
        anyhow::bail!(
            "no step of {} could run (see {})",
            args.campaign.display(),
            out.join("index.html").display()
        );
    }
    Ok(ExitCode::from(r.totals.exit_status))
}
